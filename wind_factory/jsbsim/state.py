"""Frozen-state evaluation with the reset discipline: impose a full state (attitude,
velocity, rates, position, wind, commands) and read JSBSim's six body accelerations, the
result depending on that state alone, never on the cases evaluated before (see
``shared/notes/jsbsim-facts.md``, "State leaks").
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import engines as eng
from .fdmexec import DONT_EXECUTE_RUN_IC, suspended
from .parameters import write_parameters
from .properties import ACCELERATIONS, P, get, has, put


#: The canonical IC (`load_canonical_ic`): an initialisation file (format 2) with a zero
#: position and attitude and no <velocity>, so that FGInitialCondition::Load_v2 sets the
#: ground and the air velocity to exactly zero (kept short: it is parsed at every trim)
CANONICAL_IC = Path(__file__).with_name("zero_ic.xml")


def load_canonical_ic(fdm) -> None:
    """FGInitialCondition back to a canonical state: position, attitude, ground and air
    velocity exactly zero, hence an exactly zero IC wind (`CANONICAL_IC`, ~30-40 us).

    FGInitialCondition holds the IC wind only implicitly, as the air velocity (airspeed,
    alpha, beta, attitude) less the ground velocity; every IC setter re-derives it from
    them and keeps it, adding ~1e-14 ft/s of round-off. No IC property can zero its
    vertical part (``ic/vw-down-fps`` is read-only), so it random-walks over all the cases
    an FDM has seen (2.9e-12 ft/s after 3,750 trims). run_ic() flies its first pass in that
    wind (zeroed afterwards), and the one-frame lags that `settle` iterates to a bit-exact
    repeat start from that pass: on about 1 trim in 50 the floating-point fixed point they
    reach moved by an ulp or more, so a dataset depended on what each worker had solved
    before (issue 10, item 11). Loading an initialisation file without a velocity is the
    one way JSBSim offers to zero both velocities again (FGInitialCondition::Load_v2)."""
    if not fdm.load_ic(str(CANONICAL_IC), False):
        raise RuntimeError(f"JSBSim could not load the canonical IC {CANONICAL_IC}")


@dataclass(frozen=True)
class FrozenState:
    """A full state to impose (SI, radians): attitude, earth-relative body velocity,
    body rates, position; the steady wind (NED, blowing toward) and the controls as JSBSim
    normalised commands (trim commands are zeroed)."""
    phi_rad: float
    theta_rad: float
    psi_rad: float
    u_b_mps: float
    v_b_mps: float
    w_b_mps: float
    p_radps: float = 0.0
    q_radps: float = 0.0
    r_radps: float = 0.0
    altitude_m: float = 1000.0
    latitude_deg: float = 0.0
    longitude_deg: float = 0.0
    wind_ned_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    elevator_cmd: float = 0.0
    aileron_cmd: float = 0.0
    rudder_cmd: float = 0.0
    throttle: float = 0.0
    params: tuple[tuple[str, float], ...] = ()   # airframe parameters (`parameters`)


def set_controls(fdm, *, elevator_cmd: float, aileron_cmd: float, rudder_cmd: float, throttle: float,
                 advance: float = eng.PROPELLER_ADVANCE) -> None:
    """Set every command, trim commands included (they leak between cases otherwise).
    ``throttle`` drives every engine."""
    put(fdm, P.elevator_cmd, elevator_cmd)
    put(fdm, P.aileron_cmd, aileron_cmd)
    put(fdm, P.rudder_cmd, rudder_cmd)
    put(fdm, P.pitch_trim_cmd, 0.0)
    put(fdm, P.roll_trim_cmd, 0.0)
    put(fdm, P.yaw_trim_cmd, 0.0)
    n_engines = fdm.get_propulsion().get_num_engines()
    pm = fdm.get_property_manager()
    for i in range(n_engines):
        put(fdm, P.engine_fcs(i, "throttle-cmd-norm"), throttle)
        # Piston and turboprop engines: rich mixture (see engines.MIXTURE; an airframe's
        # own mixture control overwrites it at run()). The propeller lever: see
        # PROPELLER_ADVANCE and steady_state().
        for prop, value in ((P.engine_fcs(i, "mixture-cmd-norm"), eng.MIXTURE),
                            (P.engine_fcs(i, "advance-cmd-norm"), advance)):
            if has(fdm, prop, manager=pm):
                put(fdm, prop, value)
    if n_engines and has(fdm, P.magneto_cmd, manager=pm):
        put(fdm, P.magneto_cmd, eng.MAGNETOS)


def set_wind(fdm, wind_ned) -> None:
    """The steady wind, carried in the gust properties (the IC wind is unusable)."""
    put(fdm, P.gust_n, float(wind_ned[0]))
    put(fdm, P.gust_e, float(wind_ned[1]))
    put(fdm, P.gust_d, float(wind_ned[2]))


def set_ic(fdm, *, altitude_m, latitude_deg, longitude_deg, phi, theta, psi, p, q, r,
           u_b=None, v_b=None, w_b=None, v_ned=None, canonical: bool = True,
           params: tuple[tuple[str, float], ...] = ()) -> None:
    """Every IC item, every time. Attitude before velocity; the IC wind zeroed. Resets the
    FDM (commands and gusts included): set controls and wind after this.

    ``canonical`` (default): start from `load_canonical_ic`, so that the IC depends on this
    case alone. False keeps the IC wind's round-off of the cases set since the last
    canonical start: a caller that evaluates a fixed sequence of states from one canonical
    start (a trim) gets results that depend on that sequence alone, ~15 % cheaper."""
    # Re-initialise every model (this zeroes the accelerations that one-frame lags such as
    # alpha-dot read) without running the previous case's IC (mode flag 2,
    # DONT_EXECUTE_RUN_IC): nothing of the case before survives.
    fdm.reset_to_initial_conditions(DONT_EXECUTE_RUN_IC)
    # the reset put the declared properties back: this case's airframe parameters again
    write_parameters(fdm, params)
    if canonical:
        load_canonical_ic(fdm)
    # FGInitialCondition derives each item from the ones already set (Euler angles
    # round-trip through its quaternion, position through geodetic conversions, velocities
    # through the body frame), so writing a case over the previous one keeps round-off of
    # the previous one. A zero baseline first (exact in every representation) makes the
    # case depend on its own values only.
    for prop in (P.ic_lat, P.ic_lon, P.ic_h, P.ic_phi, P.ic_theta, P.ic_psi, P.ic_vn, P.ic_ve,
                 P.ic_vd, P.ic_p, P.ic_q, P.ic_r):
        put(fdm, prop, 0.0)
    put(fdm, P.ic_wind_mag, 0.0)
    put(fdm, P.ic_wind_dir, 0.0)
    velocity = (zip((P.ic_vn, P.ic_ve, P.ic_vd), v_ned) if v_ned is not None else
                ((P.ic_u, u_b), (P.ic_v, v_b), (P.ic_w, w_b)))
    for prop, value in ((P.ic_lat, latitude_deg), (P.ic_lon, longitude_deg), (P.ic_h, altitude_m),
                        (P.ic_phi, phi), (P.ic_theta, theta), (P.ic_psi, psi), *velocity,
                        (P.ic_p, p), (P.ic_q, q), (P.ic_r, r)):
        put(fdm, prop, value)


def read_accelerations(fdm) -> np.ndarray:
    """(udot, vdot, wdot [m/s^2], pdot, qdot, rdot [rad/s^2]), earth-relative, body axes."""
    return np.array([get(fdm, a) for a in ACCELERATIONS])


def evaluate(fdm, state: FrozenState, *, max_passes: int = 40, steady_engines: bool = False,
             engines: list[eng.EngineInfo] | None = None, canonical: bool = True) -> np.ndarray:
    """The six body accelerations at a frozen state (integration suspended, trim status
    on so actuators follow at dt = 0). ``steady_engines``: bring engines with a state of
    their own (propeller RPM, spools) to steady state first, as JSBSim's trim does.
    ``canonical``: see `set_ic` (default: the result depends on ``state`` alone).

    One-frame lags (alpha-dot and beta-dot read the accelerations of the pass before, and
    run_ic() starts from forces of the case before) contract by ~1e-2 a pass for Maraal:
    ``run()`` is repeated until the accelerations and alpha-dot, beta-dot repeat bit for
    bit, so nothing of the previous case survives."""
    set_ic(fdm, altitude_m=state.altitude_m, latitude_deg=state.latitude_deg,
           longitude_deg=state.longitude_deg, phi=state.phi_rad, theta=state.theta_rad, psi=state.psi_rad,
           p=state.p_radps, q=state.q_radps, r=state.r_radps, u_b=state.u_b_mps, v_b=state.v_b_mps, w_b=state.w_b_mps,
           canonical=canonical, params=state.params)
    set_controls(fdm, elevator_cmd=state.elevator_cmd, aileron_cmd=state.aileron_cmd,
                 rudder_cmd=state.rudder_cmd, throttle=state.throttle)
    set_wind(fdm, state.wind_ned_mps)
    fdm.run_ic()
    set_wind(fdm, state.wind_ned_mps)
    for prop in (P.wind_n_ic, P.wind_e_ic, P.wind_d_ic):
        put(fdm, prop, 0.0)
    eng.start_engines(fdm, engines)
    with suspended(fdm):
        if steady_engines:
            eng.steady_state(fdm, engines)
        settle(fdm, max_passes=max_passes)
        acc = read_accelerations(fdm)
    return acc


def settle(fdm, *, max_passes: int = 40) -> int:
    """run() (integration suspended) until accelerations, alpha-dot and beta-dot repeat
    exactly; returns the passes made."""
    prev = None
    for k in range(1, max_passes + 1):
        fdm.run()
        cur = (read_accelerations(fdm).tolist(), fdm[P.alphadot.name], fdm[P.betadot.name])
        if cur == prev:
            return k
        prev = cur
    return max_passes


def snapshot(fdm, props) -> dict[str, float]:
    """Read several properties in SI, keyed by the Prop attribute name."""
    return {name: get(fdm, prop) for name, prop in props.items()}
