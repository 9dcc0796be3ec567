"""Frozen-state evaluation with the reset discipline: impose a full state (attitude,
velocity, rates, position, wind, commands) and read JSBSim's six body accelerations, the
result depending on that state alone, never on the cases evaluated before (see
docs/jsbsim-behaviour.md §3).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import engines as eng
from .fdmexec import DONT_EXECUTE_RUN_IC, suspended
from .properties import ACCELERATIONS, P, get, has

#: The canonical IC (`load_canonical_ic`): an initialisation file (format 2), zero position and
#: attitude, no <velocity>: Load_v2 zeroes ground and air velocity (short: parsed every trim)
CANONICAL_IC = Path(__file__).with_name("zero_ic.xml")


def load_canonical_ic(fdm) -> None:
    """FGInitialCondition back to a canonical state: position, attitude, ground and air
    velocity exactly zero, hence an exactly zero IC wind (`CANONICAL_IC`, ~30-40 us).
    FGInitialCondition holds the IC wind implicitly (air less ground velocity); every IC
    setter re-derives it with ~1e-14 ft/s of round-off and no IC property zeroes its vertical
    part, so it random-walks over the cases an FDM has seen (2.9e-12 ft/s after 3,750 trims).
    run_ic()'s first pass flies in it, and on ~1 trim in 50 the bit-exact fixed point `settle`
    reaches moved by an ulp: a dataset depended on what each worker solved before (issue 10,
    item 11). Loading a file without a velocity (FGInitialCondition::Load_v2) zeroes both."""
    if not fdm.load_ic(str(CANONICAL_IC), False):
        raise RuntimeError(f"JSBSim could not load the canonical IC {CANONICAL_IC}")


@dataclass(frozen=True)
class InitialState:
    """An initial condition to write (SI, radians): position, attitude, body rates and the
    earth-relative velocity, in body axes (``u_b_mps``, ``v_b_mps``, ``w_b_mps``) or, when
    ``v_ned_mps`` is given, NED."""
    altitude_m: float
    latitude_deg: float
    longitude_deg: float
    phi_rad: float
    theta_rad: float
    psi_rad: float
    p_radps: float = 0.0
    q_radps: float = 0.0
    r_radps: float = 0.0
    u_b_mps: float | None = None
    v_b_mps: float | None = None
    w_b_mps: float | None = None
    v_ned_mps: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Commands:
    """JSBSim's normalised commands: surfaces (-1..1) and throttle (0..1, every engine)."""
    elevator_cmd: float = 0.0
    aileron_cmd: float = 0.0
    rudder_cmd: float = 0.0
    throttle: float = 0.0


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

    def initial_state(self) -> InitialState:
        """The IC items of this state (body-axis velocity)."""
        return InitialState(self.altitude_m, self.latitude_deg, self.longitude_deg, self.phi_rad,
                            self.theta_rad, self.psi_rad, self.p_radps, self.q_radps, self.r_radps,
                            self.u_b_mps, self.v_b_mps, self.w_b_mps)


def set_controls(fdm, *, elevator_cmd: float, aileron_cmd: float, rudder_cmd: float, throttle: float,
                 advance: float = eng.PROPELLER_ADVANCE) -> None:
    """Set every command, trim commands included (they leak between cases otherwise).
    ``throttle`` drives every engine (`Frozen.set_controls`)."""
    Frozen(fdm).set_controls(elevator_cmd=elevator_cmd, aileron_cmd=aileron_cmd, rudder_cmd=rudder_cmd,
                             throttle=throttle, advance=advance)


def set_wind(fdm, wind_ned) -> None:
    """The steady wind, carried in the gust properties (the IC wind is unusable)."""
    Frozen(fdm).set_wind(wind_ned)


def set_ic(fdm, ic: InitialState, *, canonical: bool = True,
           params: tuple[tuple[str, float], ...] = ()) -> None:
    """Every IC item, every time (`Frozen.set_ic`)."""
    Frozen(fdm).set_ic(ic, canonical=canonical, params=params)


def evaluate(fdm, state: FrozenState, *, max_passes: int = 40, steady_engines: bool = False,
             engines: list[eng.EngineInfo] | None = None, canonical: bool = True) -> np.ndarray:
    """The six body accelerations at a frozen state (`Frozen.evaluate`)."""
    return Frozen(fdm, engines).evaluate(state, max_passes=max_passes, steady_engines=steady_engines,
                                         canonical=canonical)


#: the IC items `Frozen.set_ic` writes, in its order (a zero baseline first, then the case)
_IC_BASELINE = (P.ic_lat, P.ic_lon, P.ic_h, P.ic_phi, P.ic_theta, P.ic_psi, P.ic_vn, P.ic_ve,
                P.ic_vd, P.ic_p, P.ic_q, P.ic_r, P.ic_wind_mag, P.ic_wind_dir)
_IC_HEAD = (P.ic_lat, P.ic_lon, P.ic_h, P.ic_phi, P.ic_theta, P.ic_psi)
_IC_TAIL = (P.ic_p, P.ic_q, P.ic_r)
_LAGS = (P.alphadot, P.betadot)


class Frozen:
    """One FDM's frozen-state writes and reads through its property nodes, looked up once
    (a node write costs ~0.1 us, ``fdm[name] = value`` ~1 us: an evaluation writes ~40).
    Every write goes to the same property with the same value (SI divided by the
    registry's factor, as `properties.put`) in the same order as the name-based
    functions did, so the results are the same bit for bit.

    ``engines``: `engines.propulsion_info` of the FDM (read when needed, if None)."""

    def __init__(self, fdm, engines: list[eng.EngineInfo] | None = None) -> None:
        self.fdm = fdm
        self._engines = engines
        self._pm = fdm.get_property_manager()
        self._nodes: dict[str, object] = {}
        self._engine_cmds = None
        self._plan = None
        self._start_writes = None
        self._acc_reads = None
        self._param_setters: dict[str, tuple] = {}

    # -- nodes ---------------------------------------------------------------------------
    def node(self, prop):
        """The property node of ``prop`` (cached; raises KeyError for a property the model
        lacks)."""
        n = self._nodes.get(prop.name)
        if n is None:
            n = self._pm.get_node(prop.name, False)
            if n is None:
                raise KeyError(f"JSBSim property {prop.name!r} does not exist in this model")
            self._nodes[prop.name] = n
        return n

    def put(self, prop, value_si: float) -> None:
        self.node(prop).set_double_value(value_si / prop.to_si)

    def _setter(self, prop):
        """(the node's setter, the registry's factor): ``setter(value_si / factor)`` is `put`."""
        return self.node(prop).set_double_value, prop.to_si

    def _writes(self):
        """The setters of every write `set_ic`, `set_controls` and `set_wind` make, in their
        order, looked up once."""
        if self._plan is None:
            w = self._setter
            per, magneto = self._commands()
            self._plan = {
                "ic_zero": [w(p)[0] for p in _IC_BASELINE],
                "ic_head": [w(p) for p in _IC_HEAD],
                "ic_ned": [w(p) for p in (P.ic_vn, P.ic_ve, P.ic_vd)],
                "ic_body": [w(p) for p in (P.ic_u, P.ic_v, P.ic_w)],
                "ic_tail": [w(p) for p in _IC_TAIL],
                "surfaces": [w(p) for p in (P.elevator_cmd, P.aileron_cmd, P.rudder_cmd)],
                "trims": [w(p) for p in (P.pitch_trim_cmd, P.roll_trim_cmd, P.yaw_trim_cmd)],
                "engines": [(w(thr), [(w(prop), which) for prop, which in others]) for thr, others in per],
                "magneto": None if magneto is None else w(magneto),
                "gusts": [w(p) for p in (P.gust_n, P.gust_e, P.gust_d)],
                "accelerations": [(self.node(p).get_double_value, p.to_si) for p in ACCELERATIONS],
                "thrust": [(self.node(p).get_double_value, p.to_si) for p in (P.fx_ext, P.fx_prop)],
                "wind_ic": [w(p)[0] for p in (P.wind_n_ic, P.wind_e_ic, P.wind_d_ic)],
                "lags": [self.node(p).get_double_value for p in _LAGS],
                "start_engines": self._engine_start_plan(),
            }
        return self._plan

    def get(self, prop) -> float:
        return self.node(prop).get_double_value() * prop.to_si

    def reader(self, prop):
        """(the node's getter, the registry's factor): ``getter() * factor`` is `get`."""
        return self.node(prop).get_double_value, prop.to_si

    def _write_parameters(self, params) -> None:
        """`parameters.write_parameters` through nodes looked up once per parameter (the same
        writes, values and order; `parameters.parameters_set` has checked that they exist)."""
        setters = self._param_setters
        for path, value in params:
            s = setters.get(path)
            if s is None:
                prop = P.parameter(path)
                s = setters[path] = (self.node(prop).set_double_value, prop.to_si)
            s[0](value / s[1])

    def _engine_start_plan(self):
        """`engines.start_engines`'s writes as (setter, raw value) pairs before and after
        ``propulsion/set-running``, and its setter; None for a model without engines."""
        if not self.fdm.get_propulsion().get_num_engines():
            return None
        gov = [e for e in self.engines if e.governed]

        def raw(prop, value_si):
            return self.node(prop).set_double_value, value_si / prop.to_si

        before = [w for e in gov for w in (raw(P.engine(e.index, "constant-speed-mode"), 0),
                                           raw(P.engine(e.index, "blade-angle"), e.min_pitch_deg))]
        after = [raw(P.engine(e.index, "constant-speed-mode"), 1) for e in gov]
        return before, self.node(P.set_running).set_double_value, after

    @property
    def engines(self) -> list[eng.EngineInfo]:
        if self._engines is None:
            self._engines = eng.propulsion_info(self.fdm)
        return self._engines

    def _commands(self):
        """Per engine the command properties set_controls writes, and the magneto command
        (None where the model lacks it)."""
        if self._engine_cmds is None:
            pm = self._pm
            n = self.fdm.get_propulsion().get_num_engines()
            per = [(P.engine_fcs(i, "throttle-cmd-norm"),
                    [(prop, value) for prop, value in ((P.engine_fcs(i, "mixture-cmd-norm"), "mixture"),
                                                       (P.engine_fcs(i, "advance-cmd-norm"), "advance"))
                     if has(self.fdm, prop, manager=pm)]) for i in range(n)]
            magneto = P.magneto_cmd if n and has(self.fdm, P.magneto_cmd, manager=pm) else None
            self._engine_cmds = (per, magneto)
        return self._engine_cmds

    # -- writes --------------------------------------------------------------------------
    def set_controls(self, *, elevator_cmd: float, aileron_cmd: float, rudder_cmd: float, throttle: float,
                     advance: float = eng.PROPELLER_ADVANCE) -> None:
        """Set every command, trim commands included (they leak between cases otherwise).
        ``throttle`` drives every engine. Piston and turboprop engines: rich mixture (see
        engines.MIXTURE; an airframe's own mixture control overwrites it at run()). The
        propeller lever: see PROPELLER_ADVANCE and engines.steady_state()."""
        plan = self._writes()
        for (set_, f), v in zip(plan["surfaces"], (elevator_cmd, aileron_cmd, rudder_cmd), strict=True):
            set_(v / f)
        for set_, f in plan["trims"]:
            set_(0.0 / f)
        for (set_, f), others in plan["engines"]:
            set_(throttle / f)
            for (set2, f2), which in others:
                set2((eng.MIXTURE if which == "mixture" else advance) / f2)
        if plan["magneto"] is not None:
            set_, f = plan["magneto"]
            set_(eng.MAGNETOS / f)

    def set_wind(self, wind_ned) -> None:
        """The steady wind, carried in the gust properties (the IC wind is unusable)."""
        for (set_, f), v in zip(self._writes()["gusts"], wind_ned, strict=True):
            set_(float(v) / f)

    def set_ic(self, ic: InitialState, *, canonical: bool = True,
               params: tuple[tuple[str, float], ...] = ()) -> None:
        """Every IC item of ``ic``, every time. Attitude before velocity; the IC wind zeroed. Resets the
        FDM (commands and gusts included): set controls and wind after this.

        ``canonical`` (default): start from `load_canonical_ic`, so that the IC depends on this
        case alone. False keeps the IC wind's round-off of the cases set since the last
        canonical start: a caller that evaluates a fixed sequence of states from one canonical
        start (a trim) gets results that depend on that sequence alone, ~15 % cheaper.
        ``params``: the case's airframe parameters (`parameters.write_parameters`)."""
        if ic.v_ned_mps is not None:
            velocity, v = "ic_ned", ic.v_ned_mps
        else:
            velocity, v = "ic_body", (ic.u_b_mps, ic.v_b_mps, ic.w_b_mps)
        head = (ic.latitude_deg, ic.longitude_deg, ic.altitude_m, ic.phi_rad, ic.theta_rad, ic.psi_rad)
        self._write_ic(head, velocity, v, (ic.p_radps, ic.q_radps, ic.r_radps), canonical, params)

    def _write_ic(self, head, velocity: str, v, pqr, canonical: bool, params) -> None:
        """`set_ic` on plain values: ``head`` (latitude, longitude [deg], altitude [m], phi,
        theta, psi [rad]), the velocity ``v`` [m/s] in ``velocity`` ("ic_ned" or "ic_body"
        axes), the body rates ``pqr`` [rad/s]."""
        fdm = self.fdm
        # Re-initialise every model (this zeroes the accelerations that one-frame lags such as
        # alpha-dot read) without running the previous case's IC (mode flag 2,
        # DONT_EXECUTE_RUN_IC): nothing of the case before survives.
        fdm.reset_to_initial_conditions(DONT_EXECUTE_RUN_IC)
        # the reset put the declared properties back: this case's airframe parameters again
        if params:
            self._write_parameters(params)
        if canonical:
            load_canonical_ic(fdm)
        # FGInitialCondition derives each item from the ones already set (Euler angles
        # round-trip through its quaternion, position through geodetic conversions, velocities
        # through the body frame), so writing a case over the previous one keeps round-off of
        # the previous one. A zero baseline first (exact in every representation) makes the
        # case depend on its own values only.
        plan = self._writes()
        for set_ in plan["ic_zero"]:
            set_(0.0)
        for (set_, f), x in zip(plan["ic_head"], head, strict=True):
            set_(x / f)
        for (set_, f), x in zip(plan[velocity], v, strict=True):
            set_(x / f)
        for (set_, f), x in zip(plan["ic_tail"], pqr, strict=True):
            set_(x / f)

    # -- reads ---------------------------------------------------------------------------
    def read_accelerations(self) -> list[float]:
        """(udot, vdot, wdot [m/s^2], pdot, qdot, rdot [rad/s^2]), earth-relative, body axes."""
        return [g() * f for g, f in self._writes()["accelerations"]]

    # -- evaluation ----------------------------------------------------------------------
    def start(self, state: FrozenState, *, canonical: bool = True) -> None:
        """Impose ``state`` (IC, commands, wind), run_ic(), engines started: everything of
        `evaluate` before its frozen passes."""
        self.start_values((state.latitude_deg, state.longitude_deg, state.altitude_m, state.phi_rad,
                           state.theta_rad, state.psi_rad), (state.u_b_mps, state.v_b_mps, state.w_b_mps),
                          (state.p_radps, state.q_radps, state.r_radps),
                          (state.elevator_cmd, state.aileron_cmd, state.rudder_cmd), state.throttle,
                          state.wind_ned_mps, state.params, canonical=canonical)

    def start_values(self, head, uvw, pqr, surfaces, throttle: float, wind_ned, params=(), *,
                     canonical: bool = True) -> None:
        """`start` on plain values, no `FrozenState` (what a root-finder's inner loop can
        afford): ``head`` (latitude, longitude [deg], altitude [m], phi, theta, psi [rad]), the
        earth-relative body velocity ``uvw`` [m/s], body rates ``pqr`` [rad/s], the surface
        commands ``surfaces`` (elevator, aileron, rudder), ``throttle``, the wind (NED,
        blowing toward) [m/s], the airframe parameters. The same JSBSim calls with the same
        values in the same order as `set_ic`, `set_controls`, `set_wind`, run_ic(),
        `set_wind` and `engines.start_engines`, through the nodes looked up once, in one
        flat sequence (`_start_plan`: the constant writes' values computed once)."""
        fdm = self.fdm
        fdm.reset_to_initial_conditions(DONT_EXECUTE_RUN_IC)   # (as `_write_ic`)
        if params:
            self._write_parameters(params)
        if canonical:
            load_canonical_ic(fdm)
        self.write_values(head, uvw, pqr, surfaces, throttle, wind_ned)
        for set_, v in self._start_plan()[6]:
            set_(v)

    def write_values(self, head, uvw, pqr, surfaces, throttle: float, wind_ned) -> None:
        """`start_values`' writes after its reset, up to its engine start (run_ic() included),
        as `set_ic`, `set_controls`, `set_wind`, run_ic(), `set_wind` (`carried` uses it too)."""
        zero, varied, _consts, _engines, _magneto, gusts, _after = self._start_plan()
        for set_ in zero:
            set_(0.0)
        for (set_, f), x in zip(varied, (*head, *uvw, *pqr, *surfaces), strict=True):
            set_(x / f)
        self.write_commands(throttle)
        gust = [(set_, float(x) / f) for (set_, f), x in zip(gusts, wind_ned, strict=True)]
        for set_, v in gust:
            set_(v)
        self.fdm.run_ic()
        for set_, v in gust:
            set_(v)

    def write_commands(self, throttle: float) -> None:
        """`set_controls`' writes after the surfaces (`_start_plan`): the trim commands, each
        engine's throttle and levers, then the magneto (after every engine's)."""
        _zero, _varied, consts, engines, magneto, _gusts, _after = self._start_plan()
        for set_, v in consts:
            set_(v)
        for set_, f, others in engines:
            set_(throttle / f)
            for set2, v in others:
                set2(v)
        for set_, v in magneto:
            set_(v)

    def _start_plan(self):
        """`start_values`' writes in its order, looked up once: the zero baseline's setters;
        (setter, factor) of the head, body velocity, rates and surface commands; (setter,
        value) of the trim commands; per engine (throttle setter, factor, (setter, value) of
        its mixture and propeller lever); the magneto's (setter, value), if any; the gusts'
        (setter, factor); the (setter, value) writes after run_ic() (the IC wind zeroed,
        `engines.start_engines`'s, its plan `_engine_start_plan`). Each value is the one
        `set_controls` and `engines.start_engines` compute (the same division)."""
        if self._start_writes is None:
            plan = self._writes()
            consts = [(set_, 0.0 / f) for set_, f in plan["trims"]]
            engines = [(set_, f, [(set2, (eng.MIXTURE if which == "mixture" else eng.PROPELLER_ADVANCE) / f2)
                                  for (set2, f2), which in others])
                       for (set_, f), others in plan["engines"]]
            magneto = []
            if plan["magneto"] is not None:
                set_, f = plan["magneto"]
                magneto = [(set_, eng.MAGNETOS / f)]
            after = [(set_, 0.0) for set_ in plan["wind_ic"]]
            starts = plan["start_engines"]
            if starts is not None:
                before, running, post = starts
                after += [*before, (running, -1.0 / P.set_running.to_si), *post]
            self._start_writes = (plan["ic_zero"], plan["ic_head"] + plan["ic_body"] + plan["ic_tail"]
                                  + plan["surfaces"], consts, engines, magneto, plan["gusts"], after)
        return self._start_writes

    def evaluate(self, state: FrozenState, *, max_passes: int = 40, steady_engines: bool = False,
                 canonical: bool = True) -> np.ndarray:
        """The six body accelerations at a frozen state (integration suspended, trim status
        on so actuators follow at dt = 0). ``steady_engines``: bring engines with a state of
        their own (propeller RPM, spools) to steady state first, as JSBSim's trim does.
        ``canonical``: see `set_ic` (default: the result depends on ``state`` alone).

        One-frame lags (alpha-dot and beta-dot read the accelerations of the pass before, and
        run_ic() starts from forces of the case before) contract by ~1e-2 a pass for Maraal:
        ``run()`` is repeated until the accelerations and alpha-dot, beta-dot repeat bit for
        bit, so nothing of the previous case survives."""
        self.start(state, canonical=canonical)
        with suspended(self.fdm):
            if steady_engines:
                eng.steady_state(self.fdm, self.engines)
            self.settle(max_passes=max_passes)
            acc = self.read_accelerations()
        return np.array(acc)

    def one_pass(self, state: FrozenState, *, canonical: bool = False) -> list[float]:
        """The six accelerations after run_ic() and ONE frozen pass (`evaluate` repeats the
        pass until it repeats bit for bit): the root-finder's residual for airframes without
        engine states. The lagged terms (alpha-dot, beta-dot from the pass before) scale
        with the accelerations themselves, so this residual has the settled one's root and
        differs from it near the root by ~1e-2 of itself (a pass contracts the lag by
        ~1e-2); a trim is always verified on the settled accelerations (`evaluate`)."""
        self.start(state, canonical=canonical)
        return self.pass_accelerations()

    def pass_accelerations(self) -> list[float]:
        """One frozen pass (integration suspended, trim status on) at the state `start` or
        `start_values` imposed, and the six accelerations after it (`one_pass`'s)."""
        fdm = self.fdm
        reads = self._acc_reads or self._reads()
        fdm.suspend_integration()       # (`suspended`, inline: it runs at every evaluation)
        fdm.set_trim_status(True)
        try:
            fdm.run()
            return [g() * f for g, f in reads]
        finally:
            fdm.set_trim_status(False)
            fdm.resume_integration()

    def _reads(self):
        """The accelerations' (getter, factor) pairs (`read_accelerations`), kept."""
        self._acc_reads = self._writes()["accelerations"]
        return self._acc_reads

    def thrust(self) -> float:
        """Body-x force of the thrusters [N] (external reactions plus propulsion) as the
        last pass left it."""
        (ge, fe), (gp, fp) = self._writes()["thrust"]
        return ge() * fe + gp() * fp

    def thrust_at(self, throttle: float) -> float:
        """`thrust` at the state `start` imposed with every engine's throttle command at
        ``throttle``: one frozen pass (no time passes, actuators follow)."""
        for (set_, f), _others in self._writes()["engines"]:
            set_(throttle / f)
        with suspended(self.fdm):
            self.fdm.run()
        return self.thrust()

    def settle(self, *, max_passes: int = 40) -> int:
        """run() (integration suspended) until accelerations, alpha-dot and beta-dot repeat
        exactly; returns the passes made.

        Where they enter a two-pass cycle instead, bit for bit (the lags' round-off: 8 of
        250 Maraal full-level build trims, measured), the FDM is left as ``max_passes``
        passes would leave it: the cycle's state of that parity (one pass more where the
        parity differs), without the passes between."""
        fdm = self.fdm
        adot, bdot = self._writes()["lags"]
        reads = self._acc_reads or self._reads()
        prev = prev2 = None
        for k in range(1, max_passes + 1):
            fdm.run()
            cur = ([g() * f for g, f in reads], adot(), bdot())
            if cur == prev:
                return k
            if cur == prev2:
                if (max_passes - k) % 2:
                    fdm.run()
                    return k + 1
                return k
            prev2, prev = prev, cur
        return max_passes


def snapshot(fdm, props) -> dict[str, float]:
    """Read several properties in SI, keyed by the Prop attribute name."""
    return {name: get(fdm, prop) for name, prop in props.items()}
