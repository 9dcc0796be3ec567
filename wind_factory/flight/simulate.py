"""One time-domain flight on JSBSim: a mission flown by the autopilot under a steady 3-D
wind plus JSBSim's Dryden turbulence, logged at the log rate.

    from wind_factory.flight import FlightConfig, Simulator
    df, meta = Simulator().fly(FlightConfig(wind_ned_mps=(3, -4, 0.3), turbulence="light"))

The flight starts trimmed (the project's JSBSim trim, crab mode: wings level, beta = 0,
what an autopilot with a yaw damper flies) on the first leg. JSBSim integrates at its own
step ``dt = 1 / (n rate_hz)`` with n the smallest integer giving dt <= 1/120 s (120 Hz
is JSBSim's default; Milspec turbulence needs dt well below 4 b / (pi V)), so that log
samples fall on steps (sample i, i = 1..N, is the state after step i n at t = i / rate_hz);
the autopilot runs at every step. Each flight gets a new
FGFDMExec: flight k depends only on its config, the seed and k.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from importlib import metadata as _im
from typing import Callable

import numpy as np
import polars as pl

from ..errors import FlightFailed, InputError
from ..jsbsim.errors import AircraftLoadError
from ..jsbsim.fdmexec import open_fdm
from ..jsbsim.flight import FlightFDM
from ..jsbsim.state import Commands, InitialState
from ..model.airframe import FIDELITIES, paper_model_name
from ..trim.spec import TrimSpec
from . import log as flog
from . import turbulence as turb
from .autopilot import Autopilot, DesignTargets, Measured, Orbit, Target, design_gains
from .linearize import linearize
from .mission import Mission, default_mission, with_orbit_radii
from .noise import check_profile, with_derived
from .seeds import flight_seeds
from .settled import kind_labels, settled_mask

MAX_DT_S = 1.0 / 120.0
#: the fraction of a leg's airspeed a steady wind may reach
MAX_WIND_FRACTION = 0.8
DEFAULT_LATITUDE_DEG = 52.07     # Cranfield, as the trim factory
DEFAULT_LONGITUDE_DEG = -0.63
DEFAULT_TARGETS = DesignTargets()


class FlightError(InputError):
    """A flight that cannot be flown as configured (one line)."""


@dataclass(frozen=True)
class FlightConfig:
    """Everything one flight depends on, with its flight index and seed."""
    aircraft: str = "maraal"
    fidelity: str = "full"
    mission: Mission = field(default_factory=default_mission)
    wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turbulence: str = "none"
    turbulence_model: str = "milspec"
    duration_s: float | None = None
    rate_hz: float = 50.0
    noise: str = "none"
    seed: int = 0
    flight_id: int = 0
    longitudinal: str = "tecs"
    latitude_deg: float = DEFAULT_LATITUDE_DEG
    longitude_deg: float = DEFAULT_LONGITUDE_DEG

    def flown_mission(self) -> Mission:
        """The mission as flown: cycled to the duration, orbit radii set for the wind (the
        default radius for the autopilot's default bank limit; `mission.with_orbit_radii`)."""
        m = self.mission.cycled(self.duration_s) if self.duration_s is not None else self.mission
        if any(leg.kind == "orbit" for leg in m.legs):
            m = with_orbit_radii(m, math.hypot(self.wind_ned_mps[0], self.wind_ned_mps[1]),
                                 DesignTargets().max_bank_rad)
        return m

    def check(self) -> None:
        if self.fidelity not in FIDELITIES:
            raise FlightError(f"fidelity must be one of {', '.join(FIDELITIES)}, got {self.fidelity!r}")
        if not (self.rate_hz > 0 and math.isfinite(self.rate_hz)) or self.rate_hz > 1000:
            raise FlightError(f"rate must be in (0, 1000] Hz, got {self.rate_hz:g}")
        w = np.asarray(self.wind_ned_mps, float)
        if w.shape != (3,) or not np.all(np.isfinite(w)):
            raise FlightError(f"wind must be three finite numbers (N E D, m/s), got {self.wind_ned_mps}")
        turb.setting(self.turbulence, self.turbulence_model)
        check_profile(self.noise)
        slowest = min(leg.airspeed_mps for leg in self.mission.legs)
        if np.linalg.norm(w) >= MAX_WIND_FRACTION * slowest:
            raise FlightError(f"wind {np.linalg.norm(w):.1f} m/s is too strong for the mission's slowest leg "
                              f"({slowest:g} m/s airspeed; at most {MAX_WIND_FRACTION:g} x airspeed)")
        if self.duration_s is not None and not self.duration_s > 0:
            raise FlightError(f"duration must be > 0 s, got {self.duration_s:g}")
        self.flown_mission()   # MissionError (an InputError) for an orbit the wind makes unflyable


def step_layout(rate_hz: float) -> tuple[int, float]:
    """(JSBSim steps per log sample, JSBSim dt [s])."""
    n = max(1, math.ceil(1.0 / (rate_hz * MAX_DT_S) - 1e-9))
    return n, 1.0 / (n * rate_hz)


def model_name(aircraft: str, fidelity: str) -> str:
    return paper_model_name(aircraft) if fidelity == "paper" else aircraft


class Simulator:
    """Flies `FlightConfig`s. Holds one trim solver per (aircraft, fidelity): build one per
    worker process (an FGFDMExec cannot be pickled)."""

    def __init__(self, targets: DesignTargets = DEFAULT_TARGETS) -> None:
        self.targets = targets
        self._solvers: dict[tuple[str, str], object] = {}

    def _solver(self, aircraft: str, fidelity: str):
        key = (aircraft, fidelity)
        if key not in self._solvers:
            from ..trim import make_solver
            try:
                self._solvers[key] = make_solver(backend="jsbsim", fidelity=fidelity, aircraft=aircraft)
            except AircraftLoadError as exc:
                raise FlightError(str(exc)) from None
        return self._solvers[key]

    def initial_trim(self, cfg: FlightConfig):
        mission = cfg.flown_mission()
        leg = mission.legs[0]
        gamma = math.asin(max(-0.9, min(0.9, leg.climb_rate_mps / leg.airspeed_mps)))
        spec = TrimSpec(airspeed_mps=leg.airspeed_mps, altitude_m=mission.start_altitude_m, gamma_rad=gamma,
                        track_rad=leg.track_rad, wind_ned_mps=tuple(cfg.wind_ned_mps), lateral="crab",
                        latitude_deg=cfg.latitude_deg, longitude_deg=cfg.longitude_deg)
        res = self._solver(cfg.aircraft, cfg.fidelity).solve(spec)
        if not res.converged:
            raise FlightFailed(f"the first leg does not trim ({leg.airspeed_mps:g} m/s at "
                              f"{mission.start_altitude_m:g} m in wind {tuple(cfg.wind_ned_mps)}): "
                              f"{res.fail_reason}")
        return res

    def fly(self, cfg: FlightConfig,
            report: Callable[[int, int], None] | None = None) -> tuple[pl.DataFrame, dict]:
        """The log (noise-free measured columns copy the truth; `fleet.fly_one` adds noise)
        and its metadata. ``report(log samples done, 0)``, if given, about once per second
        of flight and at the end (a runner's progress: `wind_factory.runner.seam`)."""
        cfg.check()
        mission = cfg.flown_mission()
        model = model_name(cfg.aircraft, cfg.fidelity)
        trim = self.initial_trim(cfg)
        lin_fdm = open_fdm(model)
        lin = linearize(lin_fdm, trim, latitude_deg=cfg.latitude_deg, longitude_deg=cfg.longitude_deg)
        del lin_fdm
        gains = design_gains(lin, self.targets)
        ap = Autopilot(gains, longitudinal=cfg.longitudinal)
        seeds = flight_seeds(cfg.seed, cfg.flight_id)
        n_sub, dt = step_layout(cfg.rate_hz)
        sim = FlightFDM(model, dt_s=dt)
        ic = InitialState(mission.start_altitude_m, cfg.latitude_deg, cfg.longitude_deg, trim.phi_rad,
                          trim.theta_rad, trim.psi_rad, u_b_mps=trim.u_b_mps, v_b_mps=trim.v_b_mps,
                          w_b_mps=trim.w_b_mps)
        commands = Commands(trim.elevator_cmd, trim.aileron_cmd, trim.rudder_cmd, trim.throttle)
        sim.start(ic, commands, cfg.wind_ned_mps, turb.setting(cfg.turbulence, cfg.turbulence_model),
                  turbulence_seed=seeds.turbulence, sim_seed=seeds.simulation)
        cols = _fly_loop(sim, ap, mission, n_sub, dt, cfg.rate_hz, trim, report)
        cols["flight_id"] = np.full(len(cols["time_s"]), cfg.flight_id, dtype=np.int64)
        for c, t in flog.TRUTH_OF.items():
            cols[c] = cols[t].copy()
        cols["mission_settled"] = settled_mask(cols["time_s"], cols["mission_leg_index"],
                                               cols["mission_track_rad"], cols["true_v_n_mps"],
                                               cols["true_v_e_mps"], cols["true_phi_rad"], cfg.rate_hz)
        cols["mission_settled"] &= ~np.isfinite(cols["mission_orbit_radius_m"])
        cols["mission_kind"] = kind_labels(cols["time_s"], cols["mission_settled"], cols["true_phi_rad"],
                                           cols["true_psi_rad"], np.isfinite(cols["mission_orbit_radius_m"]),
                                           cols["mission_leg_index"], cfg.rate_hz)
        for c in flog.DERIVED_COLUMNS:
            cols[c] = np.zeros(len(cols["time_s"]))
        df = with_derived(flog.frame(cols))
        meta = flight_metadata(cfg, mission, model, n_sub, dt, gains, seeds)
        return df, meta


def n_log_samples(mission: Mission, rate_hz: float) -> int:
    """Samples in the log of `mission` flown at `rate_hz` (sample i at t = i / rate_hz, i >= 1)."""
    return max(1, int(math.floor(mission.duration_s * rate_hz + 1e-9)))


def _fly_loop(sim: FlightFDM, ap: Autopilot, mission: Mission, n_sub: int, dt: float, rate_hz: float, trim,
              report: Callable[[int, int], None] | None = None) -> dict:
    n_samples = n_log_samples(mission, rate_hz)
    every = max(1, round(rate_hz))  # log samples between two reports: about a second
    starts = mission.leg_starts_s()
    legs = mission.legs
    rec = {c: np.empty(n_samples) for c in _RECORDED}
    leg_rec = np.empty(n_samples, dtype=np.int64)
    cmds = (trim.elevator_cmd, trim.aileron_cmd, trim.rudder_cmd, trim.throttle)
    li = 0
    i = 0
    n_steps = n_samples * n_sub
    pos_n = pos_e = 0.0
    st0 = sim.state()
    v_prev = (st0[0], st0[1])
    orbit = _orbit_at(legs[0], 0.0, 0.0, v_prev[0], v_prev[1])
    for k in range(1, n_steps + 1):
        # the commands of this step were chosen for the leg in force at its start
        sim.command(*cmds)
        sim.run()
        t = k * dt
        st = sim.state()
        pos_n += 0.5 * (v_prev[0] + st[0]) * dt     # trapezoidal: the navigation position
        pos_e += 0.5 * (v_prev[1] + st[1]) * dt
        v_prev = (st[0], st[1])
        while li + 1 < len(legs) and t >= starts[li + 1] - 1e-9:
            li += 1
            orbit = _orbit_at(legs[li], pos_n, pos_e, st[0], st[1])
        if k % n_sub == 0:
            _record(rec, i, (i + 1) / rate_hz, st, sim.airdata(), cmds, legs[li], sim.throttle_position())
            rec["true_pos_n_m"][i], rec["true_pos_e_m"][i] = pos_n, pos_e
            o = orbit if orbit is not None else Orbit(math.nan, math.nan, math.nan, 0)
            rec["mission_orbit_radius_m"][i] = o.radius_m
            rec["mission_orbit_centre_n_m"][i] = o.centre_n_m
            rec["mission_orbit_centre_e_m"][i] = o.centre_e_m
            leg_rec[i] = li
            i += 1
            if report is not None and (i % every == 0 or i == n_samples):
                report(i, 0)
        if not all(math.isfinite(c) for c in st):
            raise FlightFailed(f"the flight diverged at t = {t:.2f} s (state not finite)")
        V, fy, rho = sim.fast_airdata()
        leg = legs[li]
        meas = Measured(airspeed=V, v_n=st[0], v_e=st[1], v_d=st[2], phi=st[3], theta=st[4], psi=st[5],
                        p=st[7], q=st[8], r=st[9], h=st[6], rho=rho, f_y=fy, pos_n=pos_n, pos_e=pos_e)
        cmds = ap.update(meas, Target(leg.track_rad, leg.airspeed_mps, leg.altitude_m, leg.climb_rate_mps,
                                      orbit), dt)
    rec["mission_leg_index"] = leg_rec
    return rec


def _orbit_at(leg, pos_n: float, pos_e: float, v_n: float, v_e: float) -> Orbit | None:
    """An orbit leg's circle: centre one radius to the side of where it starts (right of the
    ground track for cw, left for ccw)."""
    if leg.kind != "orbit":
        return None
    chi = math.atan2(v_e, v_n)
    side = chi + leg.direction * math.pi / 2
    return Orbit(pos_n + leg.radius_m * math.cos(side), pos_e + leg.radius_m * math.sin(side), leg.radius_m,
                 leg.direction)


_RECORDED = (
    "time_s", "true_v_n_mps", "true_v_e_mps", "true_v_d_mps", "true_phi_rad", "true_theta_rad",
    "true_psi_rad", "true_altitude_m", "true_p_radps", "true_q_radps", "true_r_radps", "true_airspeed_mps",
    "true_alpha_rad", "true_beta_rad", "true_wind_n_mps", "true_wind_e_mps", "true_wind_d_mps",
    "true_wind_steady_n_mps", "true_wind_steady_e_mps", "true_wind_steady_d_mps", "true_elevator_rad",
    "true_aileron_rad", "true_rudder_rad", "true_specific_force_x_mps2", "true_specific_force_y_mps2",
    "true_specific_force_z_mps2",
    "true_turb_p_radps", "true_turb_q_radps", "true_turb_r_radps", "elevator_cmd", "aileron_cmd",
    "rudder_cmd", "throttle", "true_throttle_pos", "mission_track_rad", "mission_airspeed_mps",
    "mission_altitude_m", "mission_climb_rate_mps", "true_pos_n_m", "true_pos_e_m",
    "mission_orbit_radius_m", "mission_orbit_centre_n_m", "mission_orbit_centre_e_m")
_STATE_COLS = ("true_v_n_mps", "true_v_e_mps", "true_v_d_mps", "true_phi_rad", "true_theta_rad",
               "true_psi_rad", "true_altitude_m", "true_p_radps", "true_q_radps", "true_r_radps")
_AIR_COLS = ("true_airspeed_mps", "true_alpha_rad", "true_beta_rad", "true_wind_n_mps", "true_wind_e_mps",
             "true_wind_d_mps", "true_wind_steady_n_mps", "true_wind_steady_e_mps", "true_wind_steady_d_mps",
             "true_elevator_rad", "true_aileron_rad", "true_rudder_rad", "true_specific_force_x_mps2",
             "true_specific_force_y_mps2", "true_specific_force_z_mps2", "true_turb_p_radps",
             "true_turb_q_radps", "true_turb_r_radps")


def _record(rec, i, t, st, air, cmds, leg, thr_pos) -> None:
    rec["time_s"][i] = t
    for c, v in zip(_STATE_COLS, st, strict=False):
        rec[c][i] = v
    rec["true_psi_rad"][i] = (st[5] + math.pi) % (2 * math.pi) - math.pi
    for c, v in zip(_AIR_COLS, air, strict=False):
        rec[c][i] = v
    rec["elevator_cmd"][i], rec["aileron_cmd"][i], rec["rudder_cmd"][i], rec["throttle"][i] = cmds
    rec["true_throttle_pos"][i] = thr_pos
    rec["mission_track_rad"][i] = leg.track_rad
    rec["mission_airspeed_mps"][i] = leg.airspeed_mps
    rec["mission_altitude_m"][i] = leg.altitude_m if leg.altitude_m is not None else math.nan
    rec["mission_climb_rate_mps"][i] = leg.climb_rate_mps


def _version() -> str:
    try:
        return _im.version("wind-factory")
    except _im.PackageNotFoundError:
        return "unknown"


def config_sha256(cfg: FlightConfig) -> str:
    """SHA-256 of the flight's whole config (mission legs, wind, seed and flight index
    included) as canonical JSON: what `--resume` compares a file already written against."""
    text = json.dumps(asdict(cfg), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def flight_metadata(cfg: FlightConfig, mission: Mission, model: str, n_sub: int, dt: float, gains,
                    seeds) -> dict:
    t = turb.setting(cfg.turbulence, cfg.turbulence_model)
    return {
        "config_sha256": config_sha256(cfg),
        "package_version": _version(), "jsbsim_version": _im.version("jsbsim"),
        "aircraft": cfg.aircraft, "model": model, "fidelity": cfg.fidelity,
        "mission": {"name": mission.name, "start_altitude_m": mission.start_altitude_m,
                    "legs": [asdict(leg) for leg in mission.legs]},
        "wind_ned_mps": list(map(float, cfg.wind_ned_mps)),
        "turbulence": {"level": cfg.turbulence, "model": t.model, "w20_mps": t.w20_mps,
                       "severity": t.severity},
        "noise": cfg.noise, "seed": cfg.seed, "flight_id": cfg.flight_id,
        "seeds": asdict(seeds), "rate_hz": cfg.rate_hz, "sim_dt_s": dt, "sim_steps_per_sample": n_sub,
        "longitudinal": cfg.longitudinal, "autopilot_gains": gains.to_dict(),
        "latitude_deg": cfg.latitude_deg, "longitude_deg": cfg.longitude_deg,
    }
