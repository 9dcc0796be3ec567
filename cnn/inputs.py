"""Named input sets: which logged columns a wind estimator takes, defined in one place.

============================  =============================================================
``paper`` (default)           the paper's 8 (Section 3.2, Fig. 3), unchanged: elevator,
                              aileron, rudder, throttle, airspeed, altitude, ground
                              flight-path angle, ground velocity on the body x axis
``autopilot``                 what a fixed-wing autopilot logs: true airspeed, GNSS ground
                              velocity north/east/down, roll, pitch, heading, altitude and
                              the four controls (PX4 ``airspeed_validated``,
                              ``vehicle_local_position``, ``vehicle_attitude``,
                              ``actuator_outputs``; ArduPilot ARSP, GPS, ATT, RCOU)
``autopilot_no_airspeed``     the same without a pitot (ArduPilot #29113: 70 m/s of wind
                              estimated without an airspeed sensor)
``autopilot_no_heading``      the same without a magnetometer heading: only the GNSS track
                              orients the estimate
``autopilot_turning``         ``autopilot`` plus the gyro body rates p, q, r (PX4
                              ``vehicle_angular_velocity``, ArduPilot IMU): in a steady
                              coordinated turn they are omega (-sin theta, sin phi cos theta,
                              cos phi cos theta), 0 on a straight trim; for a trim CNN trained
                              on straight and turning trims (``--lateral coordinated``)
============================  =============================================================

The controls are the deflection columns ``*_rad`` (command x nominal gain: what the
autopilot's mixer knows); the noise profiles bias them (`wind_factory.sensors`).

Each set has a default *frame* (`FRAMES`), the axes the network estimates the wind in
(`cnn.framing` rotates into them and back, inside the exported model):

- ``ned``: the columns as they are, the heading (if any) as (sin psi, cos psi), a continuous
  encoding without the 0/360 deg jump; the network must learn the rotation itself.
- ``heading``: ground velocity rotated into the heading frame (along the nose's horizontal
  projection, to its right), heading dropped: a steady trim does not depend on the heading
  once the wind turns with it (on a non-rotating Earth), so the estimate is heading-invariant
  by construction; the wind estimated in that frame is rotated back to NED.
- ``track``: the same with the GNSS ground track in place of the heading (needs no
  magnetometer); the heading, if present, enters as sin/cos of (heading - track).

This module imports neither torch nor polars.
"""
from __future__ import annotations

from dataclasses import dataclass

from cnn.columns import INPUT_COLUMNS
from wind_factory.errors import InputError

__all__ = ["InputSet", "INPUT_SETS", "DEFAULT_INPUT_SET", "FRAMES", "get_input_set", "resolve_frame",
           "feature_names", "InputSetError"]

FRAMES: tuple[str, ...] = ("ned", "heading", "track")
DEFAULT_INPUT_SET = "paper"

_CONTROLS = ("elevator_rad", "aileron_rad", "rudder_rad", "throttle")
_AUTOPILOT = ("airspeed_mps", "v_n_mps", "v_e_mps", "v_d_mps", "phi_rad", "theta_rad", "psi_rad",
              "altitude_m", *_CONTROLS)
_RATES = ("p_radps", "q_radps", "r_radps")


class InputSetError(InputError):
    """An unknown input set or frame, or a frame the columns cannot support (one line)."""


@dataclass(frozen=True)
class InputSet:
    name: str
    columns: tuple[str, ...]
    frame: str          # default frame
    description: str

    def to_dict(self) -> dict:
        return {"name": self.name, "columns": list(self.columns), "default_frame": self.frame,
                "description": self.description}


INPUT_SETS: dict[str, InputSet] = {s.name: s for s in (
    InputSet("paper", tuple(INPUT_COLUMNS), "ned",
             "the paper's 8 inputs (controls, airspeed, altitude, ground flight-path angle, u_b); "
             "no heading"),
    InputSet("autopilot", _AUTOPILOT, "heading",
             "what a fixed-wing autopilot logs: TAS, GNSS velocity NED, roll, pitch, heading, altitude, "
             "controls"),
    InputSet("autopilot_no_airspeed", tuple(c for c in _AUTOPILOT if c != "airspeed_mps"), "heading",
             "autopilot without an airspeed sensor"),
    InputSet("autopilot_no_heading", tuple(c for c in _AUTOPILOT if c != "psi_rad"), "track",
             "autopilot without a magnetometer heading (GNSS track only)"),
    InputSet("autopilot_turning", _AUTOPILOT + _RATES, "heading",
             "autopilot plus the gyro body rates p, q, r (straight and turning trims)"),
)}


def get_input_set(name: str) -> InputSet:
    try:
        return INPUT_SETS[name]
    except KeyError:
        raise InputSetError(f"unknown input set {name!r} (known: {', '.join(INPUT_SETS)})") from None


def resolve_frame(columns, frame: str | None) -> str:
    """Check that ``columns`` support ``frame`` (None: ``ned``); returns the frame."""
    frame = frame or "ned"
    if frame not in FRAMES:
        raise InputSetError(f"unknown frame {frame!r} (known: {', '.join(FRAMES)})")
    need = {"heading": ("v_n_mps", "v_e_mps", "psi_rad"), "track": ("v_n_mps", "v_e_mps")}.get(frame, ())
    missing = [c for c in need if c not in columns]
    if missing:
        raise InputSetError(f"frame {frame!r} needs column(s) {', '.join(missing)} in the inputs")
    return frame


def feature_names(columns, frame: str) -> list[str]:
    """The network's features, in order: the columns the frame leaves as they are, then the
    computed ones (see the module docstring); `cnn.framing.FramedEstimator` builds them."""
    frame = resolve_frame(columns, frame)
    replaced = {"ned": ("psi_rad",), "heading": ("v_n_mps", "v_e_mps", "psi_rad"),
                "track": ("v_n_mps", "v_e_mps", "psi_rad")}[frame]
    kept = [c for c in columns if c not in replaced]
    has_psi = "psi_rad" in columns
    extra = {"ned": ["sin_psi", "cos_psi"] if has_psi else [],
             "heading": ["v_fwd_mps", "v_right_mps"],
             "track": ["v_h_mps"]
             + (["sin_psi_minus_track", "cos_psi_minus_track"] if has_psi else [])}[frame]
    return kept + extra
