"""An airframe's engines: what they are (read from its files), how they are started, and
their true steady state at a frozen flight state.

JSBSim's own ``GetSteadyState`` integrates the propeller RPM with half-second Euler steps:
for c310 and pa28 that limit-cycles, and a constant-speed governor hunts from stop to stop
(see `_propeller_steady_state` for what is done instead).
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..xmlfiles import engine_elements
from .fdmexec import DT
from .location import AircraftLocation
from .properties import P, has, put

ENGINE_KINDS = {"piston_engine": "piston", "turbine_engine": "turbine", "turboprop_engine": "turboprop",
                "electric_engine": "electric", "rocket_engine": "rocket", "brushless_dc_motor": "electric"}
THRUSTER_KINDS = {"propeller": "propeller", "direct": "direct", "nozzle": "nozzle", "rotor": "rotor"}
#: fcs/advance-cmd-norm for every propeller: a constant-speed propeller's governor asks
#: for its maximum RPM (propeller lever fully forward, the most power the engine gives)
PROPELLER_ADVANCE = 1.0
#: fcs/mixture-cmd-norm for every piston and turboprop engine: rich (bundled aircraft load
#: with 0, which starves the engine; an airframe's own mixture control overwrites it)
MIXTURE = 1.0
#: propulsion/magneto_cmd for a piston airframe: both magnetos
MAGNETOS = 3
def _any_engine(prop) -> str:
    """An engine property's name with the index as ``[i]``."""
    return prop.name.replace("[0]", "[i]")


#: How every trim flies the engines (a dataset's metadata records it, `engine_record`; a
#: replay in plain JSBSim does the same: README, "Replaying a stored trim")
ENGINE_SETTINGS: dict[str, Any] = {
    "mixture_cmd_norm": MIXTURE,
    "advance_cmd_norm": PROPELLER_ADVANCE,
    "magneto_cmd": MAGNETOS,
    "commands": (f"trim commands zeroed; {_any_engine(P.engine_fcs(0, 'throttle-cmd-norm'))} = the "
                 f"row's throttle, {_any_engine(P.engine_fcs(0, 'mixture-cmd-norm'))} = "
                 f"mixture_cmd_norm and {_any_engine(P.engine_fcs(0, 'advance-cmd-norm'))} = "
                 f"advance_cmd_norm where the engine has them, {P.magneto_cmd.name} = magneto_cmd"),
    "start": (f"after run_ic(): {P.set_running.name} = -1, with a constant-speed propeller in "
              f"manual pitch ({_any_engine(P.engine(0, 'constant-speed-mode'))} = 0) at its fine "
              f"stop ({_any_engine(P.engine(0, 'blade-angle'))} = minpitch) during the start and "
              f"its governor back on (1) after"),
    "steady_state": ("at the frozen flight state (rigid-body integrators 0, fuel frozen), time "
                     "steps on the propeller speed until it repeats; a constant-speed propeller at "
                     "the blade angle that gives its governor's speed min + (max - min) x advance, "
                     "or at a stop; turbines: JSBSim's GetSteadyState until the thrust repeats"),
}
#: longest engine step of the RPM solve: below a piston engine's manifold-pressure lag (1 s
#: by default), which a longer step skips in one go (the power then jumps)
MAX_ENGINE_STEP_S = 0.5


@dataclass(frozen=True)
class EngineInfo:
    """One engine of an airframe as its files describe it. ``kind``: piston, turbine,
    turboprop, electric, rocket or unknown; ``thruster``: propeller, direct, nozzle, rotor
    or unknown. Propeller pitch [deg] and RPM ranges (equal ends: fixed pitch / no
    governor); ``governed``: a constant-speed propeller (variable pitch, an RPM range)."""
    index: int
    name: str
    kind: str
    thruster: str
    min_pitch_deg: float = 0.0
    max_pitch_deg: float = 0.0
    min_rpm: float = 0.0
    max_rpm: float = 0.0

    @property
    def governed(self) -> bool:
        return (self.thruster == "propeller" and self.max_pitch_deg > self.min_pitch_deg
                and self.max_rpm > self.min_rpm)

    @property
    def variable_pitch(self) -> bool:
        return self.thruster == "propeller" and self.max_pitch_deg > self.min_pitch_deg

    def governor_rpm(self, advance: float) -> float:
        """The propeller RPM a constant-speed governor holds at lever ``advance``."""
        return self.min_rpm + (self.max_rpm - self.min_rpm) * advance


def _num(el, tag: str, default: float) -> float:
    x = el.find(tag) if el is not None else None
    try:
        return float(x.text) if x is not None and x.text is not None else default
    except ValueError:
        return default


def engines_of(loc: AircraftLocation) -> tuple[EngineInfo, ...]:
    """The engines of an aircraft as its files describe them (no FDM needed)."""
    return _propulsion_from_files(str(loc.xml_path.parent), str(loc.support_dir("engine")), loc.name)


def engine_record(loc: AircraftLocation) -> dict[str, Any]:
    """What a dataset's metadata records of an airframe's engines: each engine as its files
    describe it, the engine and thruster files (paths: the caller hashes and names them),
    and the settings every trim flew them with (`ENGINE_SETTINGS`)."""
    files = sorted({p for ex in engine_elements(loc.xml_path, loc.support_dir("engine"))
                    for p in (ex.engine_path, ex.thruster_path) if p is not None})
    return {"engines": [{**asdict(e), "governed": e.governed, "variable_pitch": e.variable_pitch}
                        for e in engines_of(loc)],
            "files": files, "settings": dict(ENGINE_SETTINGS)}


def propulsion_info(fdm) -> list[EngineInfo]:
    """The engines of the loaded model, read from its XML files (`wind_factory.xmlfiles`:
    the engine and thruster files are looked up the way JSBSim does). An engine whose file
    cannot be read is of kind 'unknown'."""
    info = list(_propulsion_from_files(fdm.get_full_aircraft_path(), fdm.get_engine_path(),
                                       fdm.get_model_name()))
    n = fdm.get_propulsion().get_num_engines()
    if len(info) != n:  # a layout this reader does not know: let JSBSim's count rule
        info = [EngineInfo(index=i, name=f"engine {i}", kind="unknown",
                           thruster="propeller" if has(fdm, P.engine(i, "propeller-rpm")) else "unknown")
                for i in range(n)]
    return info


@functools.lru_cache(maxsize=64)
def _propulsion_from_files(aircraft_dir: str, engine_dir: str, model: str) -> tuple[EngineInfo, ...]:
    out: list[EngineInfo] = []
    for i, ex in enumerate(engine_elements(Path(aircraft_dir) / f"{model}.xml", engine_dir)):
        e_el = ex.engine
        if e_el is None and len(ex.spec):  # inline definition
            e_el = next((c for c in ex.spec if c.tag in ENGINE_KINDS), None)
        t_el = ex.thruster
        if t_el is None and ex.thruster_spec is not None:
            t_el = next((c for c in ex.thruster_spec if c.tag in THRUSTER_KINDS), None)
        kind = ENGINE_KINDS.get(e_el.tag, "unknown") if e_el is not None else "unknown"
        thruster = THRUSTER_KINDS.get(t_el.tag, "unknown") if t_el is not None else "unknown"
        out.append(EngineInfo(
            index=i,
            name=(e_el.get("name") if e_el is not None else None) or ex.spec.get("file", f"engine {i}"),
            kind=kind, thruster=thruster,
            min_pitch_deg=_num(t_el, "minpitch", 0.0), max_pitch_deg=_num(t_el, "maxpitch", 0.0),
            min_rpm=_num(t_el, "minrpm", 0.0), max_rpm=_num(t_el, "maxrpm", 0.0)))
    return tuple(out)


def engines_need_steady_state(fdm) -> bool:
    """True when an engine has its own state (propeller RPM, spool speeds) that must be
    brought to steady state before accelerations mean a trim (piston, turboprop, turbine;
    not Maraal's electric motor on a direct thruster)."""
    for i in range(fdm.get_propulsion().get_num_engines()):
        for leaf in ("propeller-rpm", "n1", "n2", "thruster/rpm"):
            if has(fdm, P.engine(i, leaf)):
                return True
    return False


def start_engines(fdm, engines: list[EngineInfo] | None = None) -> None:
    """All engines running. After run_ic(): a reset and the IC's initialisation stop them.

    Starting an engine solves JSBSim's engine steady state at full throttle (half-second
    steps): a constant-speed propeller's governor hunts there from stop to stop and can
    stall the engine (c310, pa28 at advance 1). So constant-speed propellers are started
    in manual pitch at the fine stop, which also sets the blade angle a reset leaves as
    the case before had it."""
    if not fdm.get_propulsion().get_num_engines():
        return
    if engines is None:
        engines = propulsion_info(fdm)
    for e in engines:
        if e.governed:
            put(fdm, P.engine(e.index, "constant-speed-mode"), 0)
            put(fdm, P.engine(e.index, "blade-angle"), e.min_pitch_deg)
    put(fdm, P.set_running, -1)
    for e in engines:
        if e.governed:
            put(fdm, P.engine(e.index, "constant-speed-mode"), 1)


def steady_state(fdm, engines: list[EngineInfo] | None = None, *, max_calls: int = 8,
                 presolve: bool = False) -> bool:
    """Engines at the current commands in steady state at the frozen flight state (True
    when every engine converged). Call with integration suspended, after start_engines().

    The models are run twice first (no time passes): that loads the commanded throttle
    into the engines and lets the airframe's own systems act on the engine inputs
    (c172x's automatic mixture control overwrites ``fcs/mixture-cmd-norm``; the FCS copies
    commands to positions before the systems run, so the first pass still carries the
    mixture set_controls wrote).

    Propeller engines: `_propeller_steady_state`. Other engines (turbines): JSBSim's
    ``GetSteadyState``, called until the thrust repeats bit for bit.

    ``presolve``: propeller engines start their RPM solve from JSBSim's ``GetSteadyState``
    (`_rpm_solve`): the same steady state and the same test that it is one, ~3x cheaper."""
    if engines is None:
        engines = propulsion_info(fdm)
    fdm.run()
    fdm.run()
    ok = True
    others = [e.index for e in engines if e.thruster != "propeller"]
    props = [e for e in engines if e.thruster == "propeller"]
    if others:
        prop = fdm.get_propulsion()
        names = [P.engine(i, "thrust-lbs").name for i in others]
        names += [x.name for i in others for x in (P.engine(i, "n1"), P.engine(i, "n2")) if has(fdm, x)]
        prev = None
        ok = False
        for _ in range(max_calls):
            prop.get_steady_state()
            fdm.run()
            cur = [fdm[x] for x in names]
            if cur == prev:
                ok = True
                break
            prev = cur
    if props:
        ok = _propeller_steady_state(fdm, props, presolve=presolve) and ok
    return ok


def near_steady_state(fdm, engines: list[EngineInfo], *, load: bool = True, memo: dict | None = None) -> None:
    """The engines brought to steady state at the current commands and frozen flight state
    from a nearby steady state they hold (a root-finder's residual within one trim; a
    verification calls `steady_state`). Call with integration suspended. ``load``: run the
    models twice first (as `steady_state`: the commands into the engines; not needed after
    a run_ic, which runs them twice).

    JSBSim's ``GetSteadyState`` alone (the engines at 0.5-s Euler steps until the thrust has
    repeated to 1e-4 lbf 120 times; the airframe's forces are not run again: call a frozen
    pass after). From near a steady state of an engine whose steps contract there (fixed-pitch
    propellers, and constant-speed ones in manual pitch) the 120 repeats leave it at the
    fixed point of the Euler map, which is the steady state, to round-off; `steady_state`'s
    Newton steps in time, which test that, are left to the verification.

    A constant-speed propeller's governor hunts in GetSteadyState: it is flown in manual
    pitch (as `steady_state` does) at the blade angle that gives its governor's RPM, found by
    secant steps from the angle it holds (`_governed_near`; ``memo``: a dict the caller keeps
    over the evaluations of ONE trim, in which the last RPM-to-blade slope is kept for the
    next first step); where they do not settle within a few steps, `steady_state` itself."""
    if load:
        fdm.run()
        fdm.run()
    gov = [e for e in engines if e.governed]
    if not gov:
        fdm.get_propulsion().get_steady_state()
    elif not _governed_near(fdm, gov, memo=memo):
        steady_state(fdm, engines, presolve=True)


def _governed_near(fdm, gov: list[EngineInfo], *, max_iter: int = 8, memo: dict | None = None) -> bool:
    """`near_steady_state` for airframes with constant-speed propellers ``gov``: in manual
    pitch, secant steps on the blade angles from the ones the engines hold (first slope
    -100 rpm/deg, as `_governed_solve`), each a GetSteadyState, until every RPM is its
    governor's to 1e-12 (relative, as `_governed_solve`) or the blade is at a stop that
    cannot reach it; the governors back on after. False when that took more than
    ``max_iter`` steps. Plain floats, per engine (the arithmetic of numpy's elementwise
    clip, where and division, so the same values bit for bit; it runs at every evaluation
    of a trim, and numpy's per-call overhead on one engine cost ~2x the GetSteadyState
    calls)."""
    prop = fdm.get_propulsion()
    target = [e.governor_rpm(fdm[P.engine_fcs(e.index, "advance-pos-norm").name]) for e in gov]
    lo_p = [e.min_pitch_deg for e in gov]
    hi_p = [e.max_pitch_deg for e in gov]
    blade = [P.engine(e.index, "blade-angle").name for e in gov]
    rpm = [P.engine(e.index, "propeller-rpm").name for e in gov]
    mode = [P.engine(e.index, "constant-speed-mode").name for e in gov]
    n = len(gov)

    def g(pitch: list[float]) -> list[float]:
        for name, v in zip(blade, pitch, strict=True):
            fdm[name] = v
        prop.get_steady_state()
        return [fdm[x] - t for x, t in zip(rpm, target, strict=True)]

    def done(p: list[float], gp: list[float]) -> bool:
        return all(abs(gp[j]) <= 1e-12 * target[j] or (p[j] <= lo_p[j] and gp[j] <= 0)
                   or (p[j] >= hi_p[j] and gp[j] >= 0) for j in range(n))

    for x in mode:
        fdm[x] = 0
    try:
        p = [min(max(fdm[x], a), b) for x, a, b in zip(blade, lo_p, hi_p, strict=True)]
        gp = g(p)
        slope = [-100.0] * n if memo is None else memo.get("slope", [-100.0] * n)
        for _ in range(max_iter):
            if done(p, gp):
                if memo is not None:
                    memo["slope"] = slope
                return True
            new = [min(max(p[j] - gp[j] / slope[j], lo_p[j]), hi_p[j]) for j in range(n)]
            gn = g(new)
            dp = [a - b for a, b in zip(new, p, strict=True)]
            slope = [(gn[j] - gp[j]) / dp[j] if dp[j] != 0.0 else slope[j] for j in range(n)]
            slope = [v if v < 0.0 else -100.0 for v in slope]   # the RPM falls with the blade angle
            p, gp = new, gn
        return done(p, gp)
    finally:
        for x in mode:
            fdm[x] = 1


def _propeller_steady_state(fdm, engines: list[EngineInfo], *, presolve: bool = False) -> bool:
    """Propeller RPM (and a constant-speed propeller's blade angle) in steady state.

    The rigid body is frozen (JSBSim's integrators set to none, fuel frozen) while time
    runs for the engines: one ``run()`` of length dt moves the RPM by dt * f(RPM), f the
    RPM rate (propeller's Euler step). Choosing dt = -1 / f'(RPM) (f' from the steps
    before, secant) makes each step a Newton step on f(RPM) = 0: the RPM converges to
    the equilibrium of the engine and propeller in a few steps, to round-off.

    A constant-speed propeller is flown in manual pitch mode while its blade angle is
    found: in steady state its governor holds the RPM it is set for, min + (max - min) x
    advance, unless the blade is at a stop; the blade angle that gives that RPM is found
    by a bracketed secant (Illinois) over [min, max] pitch, each try an RPM solve.
    Afterwards the governor is switched back on (at dt = 0 it does not move the blade).
    A long time simulation from a state so found keeps RPM and blade angle.
    ``presolve``: see `_rpm_solve`.
    """
    saved = [fdm[x.name] for x in P.integrators]
    for x in P.integrators:
        fdm[x.name] = 0
    put(fdm, P.fuel_freeze, 1)
    fdm.resume_integration()
    gov = [e for e in engines if e.governed]
    try:
        if not gov:
            return _rpm_solve(fdm, [e.index for e in engines], presolve=presolve)
        for e in gov:
            put(fdm, P.engine(e.index, "constant-speed-mode"), 0)
        return _governed_solve(fdm, engines, gov, presolve=presolve)
    finally:
        for e in gov:
            put(fdm, P.engine(e.index, "constant-speed-mode"), 1)
        fdm.set_dt(DT)
        fdm.suspend_integration()
        for x, v in zip(P.integrators, saved, strict=True):
            fdm[x.name] = v
        put(fdm, P.fuel_freeze, 0)


def _rpms(fdm, idx) -> list[float]:
    return [fdm[P.engine(i, "propeller-rpm").name] for i in idx]


def _rpm_solve(fdm, idx, *, max_steps: int = 80, rtol: float = 1e-13, presolve: bool = False) -> bool:
    """Newton steps in time on the propeller RPM of engines ``idx`` at fixed blade angles
    (see _propeller_steady_state); True when the last step moved no RPM by more than
    ``rtol`` (relative). Plain floats: a handful of engines, and this runs at every
    evaluation of the accelerations.

    ``presolve``: first JSBSim's ``GetSteadyState`` (in C++: the engines alone, 0.5-s Euler
    steps until the thrust has repeated to 1e-4 lbf 120 times, ~20 us from near a steady
    state). The manifold-pressure lag (1 s) halves its error at each 0.5-s step, which is
    most of the ~45-90 steps (fdm.run(), ~10 us each) the Newton steps take alone; from
    GetSteadyState's state they take 1-3. The Newton steps still end the solve, so the test
    of a steady state is the same; where GetSteadyState does not converge (a limit cycle)
    they start from wherever it stopped."""
    if presolve:
        fdm.get_propulsion().get_steady_state()
    names = [P.engine(i, "propeller-rpm").name for i in idx]
    n = len(names)
    r = [fdm[x] for x in names]
    r_prev: list[float] | None = None
    f_prev = [0.0] * n
    slope = [math.nan] * n
    dt = DT
    for _ in range(max_steps):
        fdm.set_dt(dt)
        fdm.run()
        r_new = [fdm[x] for x in names]
        if all(abs(b - a) <= rtol * max(b, 1.0) for a, b in zip(r, r_new, strict=True)):
            return True
        f = [(b - a) / dt for a, b in zip(r, r_new, strict=True)]
        if r_prev is not None:
            for j in range(n):
                dr = r[j] - r_prev[j]
                if dr != 0.0:
                    slope[j] = (f[j] - f_prev[j]) / dr
        # the Newton step of the engine that needs the shortest one (the others then
        # contract too); without a usable slope, twice the last step
        cands = [-1.0 / slope[j] for j in range(n) if slope[j] < 0.0 and r_new[j] > 0.0]
        nxt = min(cands) if cands else 2.0 * dt
        # no step moves an RPM by more than a quarter of itself at the rate seen or
        # predicted at the new RPM (an RPM that overshoots to 0 stays there); steps are
        # at most MAX_ENGINE_STEP_S
        for j in range(n):
            pred = f[j] + (slope[j] * (r_new[j] - r[j]) if slope[j] == slope[j] else 0.0)
            rate = max(abs(f[j]), abs(pred))
            if rate > 0.0:
                nxt = min(nxt, 0.25 * max(r_new[j], 100.0) / rate)
        r_prev, f_prev, r = r, f, r_new
        dt = min(max(nxt, 1e-4), MAX_ENGINE_STEP_S)
    return False


def _div(x: float, y: float) -> float:
    """x / y as numpy divides float64 (a zero divisor gives +-inf or NaN, not an error)."""
    if y != 0.0:
        return x / y
    if x == 0.0 or x != x:
        return math.nan
    return math.copysign(math.inf, x) * math.copysign(1.0, y)


def _governed_solve(fdm, engines: list[EngineInfo], gov: list[EngineInfo], *, max_iter: int = 40,
                    presolve: bool = False) -> bool:
    """The bracketed secant (Illinois) on the governed propellers' blade angles (see
    `_propeller_steady_state`), per engine on plain floats: the elementwise arithmetic of
    numpy's where, clip and division it was written in, so the same values bit for bit
    (numpy's per-call overhead on one engine cost more than its RPM solves)."""
    all_idx = [e.index for e in engines]
    target = [e.governor_rpm(fdm[P.engine_fcs(e.index, "advance-pos-norm").name]) for e in gov]
    lo_p = [e.min_pitch_deg for e in gov]
    hi_p = [e.max_pitch_deg for e in gov]
    gidx = [all_idx.index(e.index) for e in gov]
    n = len(gov)
    rng = range(n)

    def g(pitch: list[float]) -> tuple[list[float], bool]:
        for e, p in zip(gov, pitch, strict=True):
            put(fdm, P.engine(e.index, "blade-angle"), float(p))
        ok = _rpm_solve(fdm, all_idx, presolve=presolve)
        rpms = _rpms(fdm, all_idx)
        return [rpms[gidx[j]] - target[j] for j in rng], ok

    # fine stop first (highest RPM): a governor that cannot reach its RPM there sits on it
    p = list(lo_p)
    gp, ok = g(p)
    a, ga = list(p), list(gp)                    # bracket end with g >= 0 (RPM too high)
    b, gb = list(hi_p), [math.nan] * n           # end with g < 0, not yet evaluated
    done = [v <= 0 for v in gp]                  # saturated at the fine stop
    side = [0] * n
    for _ in range(max_iter):
        if all(done):
            break
        # next pitch: secant inside the bracket (Illinois-damped); before a lower end is
        # known, a step of the size a typical slope (-100 rpm/deg) suggests
        new = []
        for j in rng:
            if done[j]:
                new.append(p[j])
                continue
            sec = a[j] + ga[j] / 100.0 if gb[j] != gb[j] else _div(a[j] * gb[j] - b[j] * ga[j], gb[j] - ga[j])
            new.append(min(max(sec, lo_p[j]), hi_p[j]))
        if all(x == y for x, y in zip(new, p, strict=True)):
            break
        p = new
        gp, ok = g(p)
        for j in rng:
            conv = abs(gp[j]) <= 1e-12 * target[j]
            at_hi = p[j] >= hi_p[j] and gp[j] > 0   # the coarse stop still turns too fast
            done[j] = done[j] or conv or at_hi
            if not done[j]:
                hi_side = gp[j] >= 0
                # Illinois: when the same end is replaced twice running, halve the other's value
                if not hi_side and side[j] == -1:
                    ga[j] = ga[j] / 2
                if hi_side and side[j] == 1:
                    gb[j] = gb[j] / 2
                if hi_side:
                    a[j], ga[j] = p[j], gp[j]
                else:
                    b[j], gb[j] = p[j], gp[j]
                side[j] = 1 if hi_side else -1
            done[j] = done[j] or abs(b[j] - a[j]) <= 1e-12 * (hi_p[j] - lo_p[j])
    return bool(ok and all(done))
