"""The JSBSim boundary for time-domain flights (issue 12): one FGFDMExec flying one flight.

Its properties are in the package's registry (`wind_factory.jsbsim.properties.P`: the
steady wind, turbulence, seeds, load factors). Everything crossing it is SI and radians (the
initial state a `state.InitialState`). What a flight needs that a trim does not:

- the steady wind in the atmosphere's own steady wind (``atmosphere/wind-*-fps``), written
  after ``run_ic()`` (which wipes it). The trims carry it in the gust properties; a flight
  must not, because the Milspec/Tustin turbulence axes follow ``psiw``, the direction of
  the *steady* wind, which JSBSim updates only from ``atmosphere/wind-*`` and only when its
  north component is non-zero (docs/jsbsim-behaviour.md §9). A pure east wind
  gets ``TINY_NORTH_FPS`` north so that psiw follows it; the log's steady-wind truth is
  read back from JSBSim, so it carries that 3e-10 m/s too.
- JSBSim's Dryden turbulence (``atmosphere/turb-type`` 3 Milspec or 4 Tustin), its
  MIL-F-8785C intensity (``windspeed_at_20ft_AGL-fps``, ``severity``) and its own random
  generator (``atmosphere/randomseed``: turbulence draws do not depend on anything else).
- reading a consistent sample: JSBSim's ``run()`` integrates first (FGPropagate is the
  first model of a frame, with the accelerations of the frame before) and then computes
  the atmosphere, the winds, the FCS, the air data, forces and accelerations at the new
  state. Everything read after a ``run()`` therefore belongs to one instant, with the
  commands written before it in effect (checked: the truth's wind triangle closes to
  1e-12 m/s only this way).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import engines as jeng
from . import state as jst
from .fdmexec import open_fdm, suspended
from .properties import P, Prop, get, put

#: north wind written with a pure east steady wind, so that JSBSim's psiw follows it [ft/s]
TINY_NORTH_FPS = 1e-9

TURBULENCE_TYPES = {"none": 0, "milspec": 3, "tustin": 4}


#: the rigid-body state: SI, in this order
STATE_PROPS: tuple[Prop, ...] = (P.vn, P.ve, P.vd, P.phi, P.theta, P.psi, P.h, P.p, P.q, P.r)
STATE_NAMES = ("v_n", "v_e", "v_d", "phi", "theta", "psi", "h", "p", "q", "r")
#: air data, winds, surfaces, specific force: SI, in this order
AIR_PROPS: tuple[Prop, ...] = (P.vt, P.alpha, P.beta, P.wind_n_total, P.wind_e_total, P.wind_d_total,
                               P.wind_n_ic, P.wind_e_ic, P.wind_d_ic, P.elevator_pos, P.aileron_pos,
                               P.rudder_pos, P.nx, P.ny, P.nz, P.turb_p, P.turb_q, P.turb_r)
AIR_NAMES = ("V", "alpha", "beta", "wn", "we", "wd", "wsn", "wse", "wsd", "de", "da", "dr",
             "fx", "fy", "fz", "pt", "qt", "rt")


@dataclass(frozen=True)
class TurbulenceSetting:
    """What JSBSim is told: model ('none', 'milspec', 'tustin'), MIL-F-8785C W20 [m/s] and
    probability-of-exceedance index (severity 0-7)."""
    model: str = "none"
    w20_mps: float = 0.0
    severity: int = 0


class FlightFDM:
    """One FGFDMExec for one flight (a new one per flight: nothing of a flight before
    survives, and opening costs ~1 ms). ``model``: the JSBSim model name or path."""

    def __init__(self, model: str, *, dt_s: float, root=None) -> None:
        self.fdm = open_fdm(model, root)
        self.fdm.set_dt(float(dt_s))
        self.dt_s = float(dt_s)
        self.engines = jeng.propulsion_info(self.fdm)
        pm = self.fdm.get_property_manager()
        node = lambda prop: pm.get_node(prop.name, False)  # noqa: E731
        self._state = [(node(p), p.to_si) for p in STATE_PROPS]
        self._air = [(node(p), p.to_si) for p in AIR_PROPS]
        self._elev = node(P.elevator_cmd)
        self._ail = node(P.aileron_cmd)
        self._rud = node(P.rudder_cmd)
        self._thr = [node(P.engine_fcs(i, "throttle-cmd-norm")) for i in range(len(self.engines))]
        self._thr_pos = node(P.engine_fcs(0, "throttle-pos-norm")) if self.engines else None
        self._fast = [(node(p), p.to_si) for p in (P.vt, P.ny, P.rho)]

    # ----------------------------------------------------------------------------------
    def start(self, ic: jst.InitialState, commands: jst.Commands, wind_ned_mps,
              turbulence: TurbulenceSetting, *, turbulence_seed: int, sim_seed: int) -> None:
        """Initial conditions ``ic`` (a trimmed state), ``commands``, steady wind and turbulence."""
        fdm = self.fdm
        put(fdm, P.sim_seed, int(sim_seed))
        # a new FGFDMExec per flight: its IC wind is exactly zero already (no canonical load)
        jst.set_ic(fdm, ic, canonical=False)
        c = commands
        jst.set_controls(fdm, elevator_cmd=c.elevator_cmd, aileron_cmd=c.aileron_cmd,
                         rudder_cmd=c.rudder_cmd, throttle=c.throttle)
        jst.set_wind(fdm, (0.0, 0.0, 0.0))
        fdm.run_ic()
        jst.set_wind(fdm, (0.0, 0.0, 0.0))
        wn, we, wd = (float(x) for x in wind_ned_mps)
        put(fdm, P.wind_n_ic, wn)
        put(fdm, P.wind_e_ic, we)
        put(fdm, P.wind_d_ic, wd)
        if wn == 0.0 and we != 0.0:
            fdm[P.wind_n_ic.name] = TINY_NORTH_FPS
        jeng.start_engines(fdm, self.engines)
        if jeng.engines_need_steady_state(fdm):
            # starting solves the engine's steady state at full throttle: a propeller would fly
            # off at full-throttle RPM (c172x: +0.35 m/s of airspeed and 1 m/s of climb in the
            # first seconds); the trim's engine state is that at the trim's throttle
            with suspended(fdm):
                jeng.steady_state(fdm, self.engines)
            fdm.set_dt(self.dt_s)
        self.set_turbulence(turbulence, turbulence_seed)

    def set_turbulence(self, t: TurbulenceSetting, seed: int) -> None:
        if t.model not in TURBULENCE_TYPES:
            raise ValueError(f"turbulence model must be one of {sorted(TURBULENCE_TYPES)}, got {t.model!r}")
        fdm = self.fdm
        # the turbulence's own generator: a fresh std::mt19937 seeded here
        put(fdm, P.turb_seed, int(seed))
        put(fdm, P.turb_type, TURBULENCE_TYPES[t.model])
        put(fdm, P.turb_w20, float(t.w20_mps))
        put(fdm, P.turb_severity, int(t.severity))

    def freeze_rigid_body(self) -> None:
        """Time runs, the rigid body does not move (its integrators set to none): for
        sampling the turbulence at a fixed airspeed and altitude."""
        for prop in P.integrators:
            put(self.fdm, prop, 0)

    # ----------------------------------------------------------------------------------
    def command(self, elevator_cmd: float, aileron_cmd: float, rudder_cmd: float, throttle: float) -> None:
        self._elev.set_double_value(elevator_cmd)
        self._ail.set_double_value(aileron_cmd)
        self._rud.set_double_value(rudder_cmd)
        for n in self._thr:
            n.set_double_value(throttle)

    def throttle_position(self) -> float:
        return self._thr_pos.get_double_value() if self._thr_pos is not None else math.nan

    def run(self) -> None:
        if not self.fdm.run():
            raise RuntimeError("JSBSim stopped the simulation")

    def state(self) -> list[float]:
        """(v_n, v_e, v_d [m/s], phi, theta, psi [rad], h [m], p, q, r [rad/s]) after the
        last run()."""
        return [n.get_double_value() * k for n, k in self._state]

    def airdata(self) -> list[float]:
        """What the last run() computed at the same instant as `state`: see `AIR_NAMES` (TAS, alpha,
        beta, total wind NED, steady wind NED, surface deflections [rad], specific force
        body [m/s^2], rotational turbulence [rad/s])."""
        return [n.get_double_value() * k for n, k in self._air]

    def fast_airdata(self) -> list[float]:
        """(TAS [m/s], lateral specific force [m/s^2], air density [kg/m^3]) of the last
        run(): what the autopilot reads at every step."""
        return [n.get_double_value() * k for n, k in self._fast]

    def time_s(self) -> float:
        return get(self.fdm, P.sim_time)

    def read(self, prop: Prop) -> float:
        return get(self.fdm, prop)
