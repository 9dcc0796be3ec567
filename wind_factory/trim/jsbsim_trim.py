"""Trims on JSBSim under a set steady 3-D wind, two ways:

- ``"jsbsim"``: JSBSim's own trim (`simulation/do_simple_trim`): full mode (1) for
  ``sideslip`` (heading held on the track, bank free), turn mode (5) with phi = 0 for
  ``crab`` (wings level, heading free). The wind is carried in the gust properties, which
  survive the trim; the requested ground velocity is written as the IC (notes, "Wind").
- ``"root"``: the in-house bounded Newton (`equations.bounded_newton`) on JSBSim's own
  accelerations at frozen states (`wind_factory.jsbsim.state.evaluate`).

After every JSBSim trim the result is re-read from JSBSim (airspeed, ground flight-path
angle, ground track, heading, wind, and all six accelerations at the trimmed state, with
integration suspended) and marked not converged if any is off: JSBSim's trim can report
success with residuals left.

Turn specs (lateral 'coordinated') go to `turning_jsbsim` (a root-finder) whatever the
method: JSBSim's own turn trim assumes calm air and level flight.
"""

from __future__ import annotations

import math
import time
from typing import Sequence

import numpy as np

from ..jsbsim import engines as jeng
from ..jsbsim import fdmexec
from ..jsbsim import parameters as jparams
from ..jsbsim import state as jst
from ..jsbsim.errors import AircraftLoadError
from ..jsbsim.fixed_wing import fixed_wing_problem
from ..jsbsim.location import locate_aircraft
from ..jsbsim.properties import P, get, put
from ..jsbsim.units import FT_TO_M
from ..model.airframe import ControlLimits, load_airframe, paper_model_name
from ..model.frames import dcm_apply, dcm_elements_trig, ground_velocity_ned, wrap_angle
from . import envelope, jsbsim_engines, turning_jsbsim
from . import equations as eq
from . import jsbsim_fast as fast
from .envelope import LevelPolar
from .jsbsim_fast import ROOT_TOL, TimeLimit, check_time
from .spec import EngineState, TrimResult, TrimSpec

# JSBSim's trim tolerances (FGTrim): 1e-3 ft/s^2 and 1e-4 rad/s^2
JSBSIM_ACC_TOL = np.array([1e-3 * FT_TO_M] * 3 + [1e-4] * 3)
KINEMATIC_TOL = 1e-7      # V [relative], gamma, track, heading [rad]
WIND_TOL_MPS = 1e-9
#: what `turning_jsbsim` verifies a turn with: accelerations, kinematic, wind (a straight trim's)
_TOLERANCES = (JSBSIM_ACC_TOL, KINEMATIC_TOL, WIND_TOL_MPS)


class JSBSimSolver:
    backend = "jsbsim"

    def __init__(self, *, aircraft: str = "maraal", fidelity: str = "full", method: str = "root",
                 time_limit_s: float | None = None, root=None) -> None:
        if method not in ("jsbsim", "root"):
            raise ValueError(f"method: JSBSim methods are 'jsbsim' and 'root', got {method!r}")
        self.aircraft = str(aircraft)
        self.fidelity = fidelity
        self.method = method
        self.time_limit_s = time_limit_s
        model = self.aircraft
        if fidelity == "paper":
            model = paper_model_name(self.aircraft)
            try:
                locate_aircraft(model, root)
            except AircraftLoadError:
                raise AircraftLoadError(
                    f"aircraft {self.aircraft!r} has no paper-equivalent model {model!r}; "
                    "use fidelity='full'") from None
        self.model = model
        self._root = root
        self.fdm = fdmexec.open_fdm(model, root)
        self._counts = {"trims": 0, "evaluations": 0, "fd_jacobians": 0}
        # what the trims need, read from the airframe: its engines (the throttle drives
        # them all; those with a state of their own are brought to steady state), its
        # controls' deflection at full command
        self.engines = jeng.propulsion_info(self.fdm)
        problem = fixed_wing_problem(self.fdm, self.engines)
        if problem is not None:
            raise AircraftLoadError(f"aircraft {model!r} is not a powered fixed-wing airplane: {problem}")
        self.n_engines = len(self.engines)
        self.steady_engines = jeng.engines_need_steady_state(self.fdm)
        self._frozen = jst.Frozen(self.fdm, self.engines)
        self.limits, self.surfaces_respond = _split_limits(_control_limits(self.fdm))
        try:  # the in-house reading of the airframe, when it has one: warm starts, Jacobians
            self._guess_airframe = load_airframe(self.aircraft, fidelity="paper", root=root)
        except (AircraftLoadError, ValueError):
            self._guess_airframe = None
        # the fast root-finder (`jsbsim_fast.newton`): an in-house model, no engine states;
        # `jsbsim_fast.FastPath` is all it is given of this solver
        self._fast = self._guess_airframe is not None and not self.steady_engines
        level = load_airframe(self.aircraft, fidelity=fidelity, root=root) if self._fast else None
        self.fast_path = fast.FastPath(
            fast.warm_airframe(self._guess_airframe, level), self._frozen, self.limits, self._state_values,
            self._counts, rotating_earth=level.planet is None) if self._fast else None
        self._polar: LevelPolar | None = None
        self._nominal_params: dict[str, float] = {}
        self._verify_reads: list | None = None

    # ---------------------------------------------------------------------------------
    def solve(self, spec: TrimSpec) -> TrimResult:
        return self.solve_many([spec])[0]

    def solve_many(self, specs: Sequence[TrimSpec]) -> list[TrimResult]:
        if any(s.turning for s in specs):   # turns: `turning_jsbsim` (a batch), whatever the method
            rest = [s for s in specs if not s.turning]
            straight = iter(self.solve_many(rest) if rest else [])
            turns = iter(turning_jsbsim.solve_many(self, [s for s in specs if s.turning], _TOLERANCES,
                                                   self._airframe_parameters))
            return [next(turns) if s.turning else next(straight) for s in specs]
        out = []
        if self.method == "root" and self._fast:
            batch = fast.prepare(self.fast_path, specs)
            for i, s in enumerate(specs):
                with self._airframe_parameters(s.params):
                    out.append(self._solve_root_fast(s, batch, i))
            return out
        for s in specs:
            with self._airframe_parameters(s.params):
                out.append(self._solve_jsbsim(s) if self.method == "jsbsim" else self._solve_root(s))
        return out

    @property
    def supports_turns(self) -> bool:
        """Whether coordinated turns trim here (`turning_jsbsim`: an in-house model, no engine states)."""
        return self._fast

    def _airframe_parameters(self, params):
        """A spec's airframe parameters (`TrimSpec.params`) set on the FDM for its trim (every
        reset writes them again: `state.set_ic`), the nominal airframe after. The fast path
        warm-starts each spec from the in-house trim of its own airframe (`jsbsim_fast.
        own_airframe`: the parameters the in-house model holds); a spec whose parameters are
        the nominal values gets the nominal airframe itself, so it trims exactly as one
        without any. The other root-finder's initial guess stays the nominal airframe's."""
        return jparams.parameters_set(self.fdm, params, self._nominal_params)

    def _start(self, spec: TrimSpec, G: np.ndarray, *, phi_rad: float, theta_rad: float, psi_rad: float,
               cmds=(0.0, 0.0, 0.0), throttle: float = 0.5) -> None:
        """Every IC item (from the canonical IC), command and the wind, explicitly (the
        reset discipline)."""
        fz = self._frozen
        fz.set_ic(jst.InitialState(spec.altitude_m, spec.latitude_deg, spec.longitude_deg, phi_rad, theta_rad,
                                   psi_rad, v_ned_mps=G), params=spec.params)
        fz.set_controls(elevator_cmd=cmds[0], aileron_cmd=cmds[1], rudder_cmd=cmds[2], throttle=throttle)
        fz.set_wind(spec.wind_ned_mps)
        self.fdm.run_ic()
        fz.set_wind(spec.wind_ned_mps)
        jeng.start_engines(self.fdm, self.engines)

    def _solve_jsbsim(self, spec: TrimSpec) -> TrimResult:
        t0 = time.perf_counter()
        # JSBSim's trim re-initialises from the IC at every iteration, so the IC wind's
        # round-off matters: _start loads the canonical IC (exactly zero wind) first, and the
        # result depends on the spec alone (until then every trim got a new FGFDMExec, ~1-2
        # ms; the results are the same bit for bit, 2 x 500 specs)
        G, gs = ground_velocity_ned(spec.airspeed_mps, spec.gamma_rad, spec.track_rad, spec.wind)
        if not np.isfinite(gs):
            return self._fail(spec, "jsbsim-trim", "wind stronger than airspeed along the flight path", t0)
        air = G - spec.wind
        theta0 = math.atan2(-air[2], math.hypot(air[0], air[1]))
        psi0 = spec.track_rad
        self._start(spec, G, phi_rad=0.0, theta_rad=theta0, psi_rad=psi0)
        mode = 1 if spec.lateral == "sideslip" else 5
        fdm = self.fdm
        why = fdmexec.simple_trim(fdm, mode)
        reason = None if why is None else f"JSBSim trim failed: {why}"
        if reason is None and self._over_time(t0):
            reason = self._time_limit_reason()
        if reason is None and self.steady_engines:
            reason = self._check_engine_steady_state(spec)
        return self._verify(spec, "jsbsim-trim", t0, reason, iterations=0)

    def _check_engine_steady_state(self, spec: TrimSpec) -> str | None:
        """JSBSim's trim brings the engines to its own steady state (half-second steps,
        which limit-cycle for some propellers): the accelerations at the trimmed state
        with the engines in their true steady state must vanish too. Leaves the FDM at
        JSBSim's trimmed state."""
        g = lambda p: get(self.fdm, p)  # noqa: E731
        cmds = [g(c) + g(t) for c, t in ((P.elevator_cmd, P.pitch_trim_cmd),
                                         (P.aileron_cmd, P.roll_trim_cmd),
                                         (P.rudder_cmd, P.yaw_trim_cmd))]
        state = jst.FrozenState(
            phi_rad=g(P.phi), theta_rad=g(P.theta), psi_rad=g(P.psi), u_b_mps=g(P.u), v_b_mps=g(P.v),
            w_b_mps=g(P.w), altitude_m=spec.altitude_m, latitude_deg=spec.latitude_deg,
            longitude_deg=spec.longitude_deg, wind_ned_mps=spec.wind_ned_mps, elevator_cmd=cmds[0],
            aileron_cmd=cmds[1], rudder_cmd=cmds[2], throttle=g(P.engine_fcs(0, "throttle-cmd-norm")),
            params=spec.params)
        probe = fdmexec.open_fdm(self.model, self._root)
        acc = jst.evaluate(probe, state, steady_engines=True, engines=self.engines)
        if np.all(np.abs(acc) <= JSBSIM_ACC_TOL):
            return None
        return (f"engines not in steady state after JSBSim's trim (in steady state: max residual "
                f"{np.max(np.abs(acc)):.2e})")

    def _engine_states(self, *, nan: bool = False) -> tuple[EngineState, ...]:
        """Each engine's state as the FDM holds it (NaN: the shape only, for a failed trim),
        for airframes whose engines have a state of their own (none for Maraal)."""
        if not self.steady_engines:
            return ()
        g = (lambda p: math.nan) if nan else self._frozen.get   # (through the nodes: `get`'s values)
        return tuple(EngineState(
            rpm=g(P.engine(e.index, "propeller-rpm")) if e.thruster == "propeller" else None,
            thrust_n=g(P.engine(e.index, "thrust-lbs")),
            blade_angle_deg=g(P.engine(e.index, "blade-angle")) if e.variable_pitch else None)
            for e in self.engines)

    def _fail(self, spec: TrimSpec, method: str, reason: str, t0: float) -> TrimResult:
        return _fail(spec, method, reason, t0, self._engine_states(nan=True))

    def flown_controls(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(surface positions [rad], NaN where a surface does not respond; the commands that
        fly this state) as the FDM holds them now. JSBSim's trim moves the trim commands, ours
        the primary ones, and the FCS sums them: a surface's position is in general not a
        linear function of its command (c172x: elevator -28..+23 deg, a bias, a clip)."""
        g = self._frozen.get
        pos = tuple(g(p) if ok else math.nan for p, ok in
                    zip((P.elevator_pos, P.aileron_pos, P.rudder_pos), self.surfaces_respond, strict=True))
        cmd = tuple(g(c) + g(t) for c, t in ((P.elevator_cmd, P.pitch_trim_cmd),
                                             (P.aileron_cmd, P.roll_trim_cmd),
                                             (P.rudder_cmd, P.yaw_trim_cmd)))
        return pos, cmd

    # -- what the turn path (`turning_jsbsim`) uses besides `fast_path` --------------------
    def failed(self, spec: TrimSpec, method: str, reason: str, t0: float) -> TrimResult:
        """The non-converged result of `spec` (engines as NaN), timed from ``t0``."""
        return self._fail(spec, method, reason, t0)

    def engine_states(self) -> tuple[EngineState, ...]:
        """The engines' states the FDM holds now (as a converged result records them)."""
        return self._engine_states()

    def _over_time(self, t0: float) -> bool:
        return self.time_limit_s is not None and time.perf_counter() - t0 > self.time_limit_s

    def _time_limit_reason(self) -> str:
        return f"time limit {self.time_limit_s:g} s reached"

    def _solve_root(self, spec: TrimSpec, z0: np.ndarray | None = None, *,
                    time_limit_s: float | None | str = "solver") -> TrimResult:
        t0 = time.perf_counter()
        limit = self.time_limit_s if time_limit_s == "solver" else time_limit_s
        lim = self.limits
        engine_branch = self.steady_engines and not self._fast
        if engine_branch:   # (on floats: `jsbsim_engines.spec_arrays_and_bounds`, the same bits)
            sa, lo, hi = jsbsim_engines.spec_arrays_and_bounds(spec, ControlLimits(*lim))
        else:
            sa = eq.SpecArrays.from_specs([spec])
        if not np.isfinite(sa.ground_speed_mps[0]):
            return self._fail(spec, "jsbsim-root", "wind stronger than airspeed along the flight path", t0)
        if not engine_branch:
            lo, hi = eq.bounds(ControlLimits(*lim), sa)
        if self._fast:
            return self._solve_root_fast(spec, fast.prepare(self.fast_path, [spec]), 0, z0,
                                         time_limit_s=time_limit_s)
        # the level polar (built once, trims of its own) before this trim's canonical start
        polar = self.level_polar() if z0 is None and self._guess_airframe is None else None
        if self.steady_engines:   # engines with a state of their own: `jsbsim_engines` (its own start)
            return jsbsim_engines.solve(self, spec, sa, z0, lo, hi, t0, limit, polar=polar)
        # a canonical IC (jst.load_canonical_ic), then this trim's own evaluations only:
        # the result depends on the spec alone, not on what the solver did before
        self._start(spec, sa.v_ground_ned_mps[0], phi_rad=0.0, theta_rad=spec.gamma_rad,
                    psi_rad=spec.track_rad)
        # initial guess: JSBSim's own atmosphere at the altitude
        rho = np.array([get(self.fdm, P.rho)])
        if z0 is not None:
            z0 = np.asarray(z0, dtype=float).reshape(1, 6)
        elif polar is None:
            z0 = eq.initial_guess(self._guess_airframe, sa, rho)
        else:
            z0 = envelope.polar_guess(polar, spec, sa, float(rho[0]))

        def fun(z, idx):
            check_time(t0, limit)
            return np.stack([self._accelerations(spec, sa, zi) / eq.RESIDUAL_SCALE for zi in z])

        try:
            nr = eq.bounded_newton(fun, z0, lo, hi, tol=ROOT_TOL, max_iter=30)
        except TimeLimit:
            return self._fail(spec, "jsbsim-root", f"time limit {limit:g} s reached", t0)
        z = nr.z[0]
        reason = eq.unconverged_reason(nr, lo[0], hi[0], eq.UNKNOWNS[spec.lateral])
        # leave the FDM at the solution, then verify like JSBSim's own trim
        self._accelerations(spec, sa, z)
        return self._verify(spec, "jsbsim-root", t0, reason, iterations=int(nr.iterations[0]))

    def _solve_root_fast(self, spec: TrimSpec, batch: fast.Batch, i: int, z0=None, *,
                         time_limit_s: float | None | str = "solver") -> TrimResult:
        """The root-finder on an airframe with an in-house model and no engine states
        (`jsbsim_fast.newton`) for spec ``i`` of ``batch`` (from ``z0``; None: the in-house trim),
        verified like JSBSim's own trim."""
        t0 = time.perf_counter()
        limit = self.time_limit_s if time_limit_s == "solver" else time_limit_s
        if not np.isfinite(batch.sa.ground_speed_mps[i]):
            return self._fail(spec, "jsbsim-root", "wind stronger than airspeed along the flight path", t0)
        lo, hi = batch.lo[i], batch.hi[i]
        try:
            nr = fast.newton(self.fast_path, spec, batch, i, z0, t0=t0, limit=limit)
        except TimeLimit:
            return self._fail(spec, "jsbsim-root", f"time limit {limit:g} s reached", t0)
        reason = eq.unconverged_reason(nr, lo, hi, eq.UNKNOWNS[spec.lateral])
        # the FDM is at the solution: run_ic and one pass there (the last evaluation), from
        # which `_verify` settles to the same fixed point as `evaluate` would
        return self._verify(spec, "jsbsim-root", t0, reason, iterations=int(nr.iterations[0]))

    # ---------------------------------------------------------------------------------
    # What envelope discovery (`envelope`) drives: the root-finder from a given guess
    def solve_from(self, spec: TrimSpec, z0: np.ndarray | None) -> TrimResult:
        """The root-finder from initial unknowns ``z0`` (None: the solver's own guess), no
        time limit."""
        return self._solve_root(spec, z0, time_limit_s=None)

    def unknowns(self, r: TrimResult) -> np.ndarray:
        """The root-finder's unknowns (`equations.UNKNOWNS`) of a result."""
        lim = self.limits
        second = r.psi_rad if r.spec.lateral == "crab" else r.phi_rad
        return np.array([r.theta_rad, second, r.elevator_cmd * lim[0], r.aileron_cmd * lim[1],
                         r.rudder_cmd * lim[2], r.throttle])

    def air_and_airframe(self, spec: TrimSpec) -> tuple[float, float, float]:
        """(air density [kg/m^3] at the spec's altitude, mass [kg], wing area [m^2]) as JSBSim
        flies them."""
        self._start(spec, np.array([spec.airspeed_mps, 0.0, 0.0]), phi_rad=0.0, theta_rad=0.0, psi_rad=0.0)
        return get(self.fdm, P.rho), get(self.fdm, P.mass), get(self.fdm, P.wing_area)

    def level_polar(self) -> LevelPolar:
        """`envelope.level_polar` of this airframe, built once per solver."""
        if self._polar is None:
            self._polar = envelope.level_polar(self)
        return self._polar

    def _state(self, spec: TrimSpec, v_ground_ned, z) -> jst.FrozenState:
        """The frozen state of unknowns z at the spec's ground velocity (`_state_values`)."""
        (lat, lon, h, phi, theta, psi), (u, v, w), (ce, ca, cr), thr = \
            self._state_values(spec, v_ground_ned, z)
        return jst.FrozenState(phi_rad=phi, theta_rad=theta, psi_rad=psi, u_b_mps=u, v_b_mps=v, w_b_mps=w,
                               altitude_m=h, latitude_deg=lat, longitude_deg=lon,
                               wind_ned_mps=spec.wind_ned_mps, elevator_cmd=ce, aileron_cmd=ca, rudder_cmd=cr,
                               throttle=thr, params=spec.params)

    def _state_values(self, spec: TrimSpec, v_ground_ned, z):
        """(position and attitude, body velocity, surface commands, throttle) of unknowns z at
        the spec's ground velocity, plain Python floats (`state.Frozen.start_values`'s; one
        spec, called per evaluation)."""
        theta, second = float(z[0]), float(z[1])
        phi, psi = (0.0, second) if spec.lateral == "crab" else (second, float(spec.track_rad))
        gn, ge, gd = v_ground_ned
        # (`frames.ned_to_body_components` on floats, its math functions called directly)
        c = dcm_elements_trig(math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi),
                              math.sin(psi))
        uvw = tuple(float(v) for v in dcm_apply(c, float(gn), float(ge), float(gd)))
        lim = self.limits
        return ((spec.latitude_deg, spec.longitude_deg, spec.altitude_m, phi, theta, psi), uvw,
                (float(z[2]) / lim[0], float(z[3]) / lim[1], float(z[4]) / lim[2]), float(z[5]))

    def _accelerations(self, spec: TrimSpec, sa: eq.SpecArrays, z: np.ndarray) -> np.ndarray:
        """The settled accelerations at unknowns z (`state.Frozen.evaluate`)."""
        return self._frozen.evaluate(self._state(spec, sa.v_ground_ned_mps[0].tolist(), z),
                                     steady_engines=self.steady_engines, canonical=False)

    def _verify(self, spec: TrimSpec, method: str, t0: float, reason: str | None, *, iterations: int,
                acc_tol: np.ndarray = JSBSIM_ACC_TOL) -> TrimResult:
        fdm = self.fdm
        # accelerations at the trimmed state, integration suspended
        with fdmexec.suspended(fdm):
            self._frozen.settle()
            acc = self._frozen.read_accelerations()
        # every property the checks and the result read, through their nodes in one list
        # (`state.Frozen.get`'s values)
        reads = self._verify_reads
        if reads is None:
            reads = self._verify_reads = [self._frozen.reader(p) for p in _VERIFY_READS]
        (V, gamma, vn, ve, vd, psi, wn, we, wd, a_min, alpha, a_max, u, v, w, throttle, beta, theta, phi,
         epos, apos, rpos, ec, et, ac, at, rc, rt) = [g() * f for g, f in reads]
        track = math.atan2(ve, vn)
        if reason is None:
            reason = _failed_check(spec, V, gamma, track, psi, (wn, we, wd), acc, acc_tol,
                                   (a_min, alpha, a_max))
        de, da, dr = (x if ok else math.nan for x, ok in
                      zip((epos, apos, rpos), self.surfaces_respond, strict=True))
        return TrimResult(
            spec=spec, method=method, converged=reason is None, fail_reason=reason,
            elevator_rad=de, aileron_rad=da, rudder_rad=dr, throttle=throttle,
            elevator_cmd=ec + et, aileron_cmd=ac + at, rudder_cmd=rc + rt,
            alpha_rad=alpha, beta_rad=beta, theta_rad=theta,
            phi_rad=phi, psi_rad=float(wrap_angle(psi)), u_b_mps=float(u), v_b_mps=float(v),
            w_b_mps=float(w), ground_speed_mps=float(math.sqrt(vn * vn + ve * ve + vd ** 2)),
            residuals=tuple(float(a) for a in acc), iterations=iterations,
            engines=self._engine_states(), solve_time_s=time.perf_counter() - t0)


#: what `JSBSimSolver._verify` reads, in its unpacking order (`flown_controls`' included)
_VERIFY_READS = (P.vt, P.gamma, P.vn, P.ve, P.vd, P.psi, P.wind_n_total, P.wind_e_total, P.wind_d_total,
                 P.alpha_min, P.alpha, P.alpha_max, P.u, P.v, P.w, P.throttle_pos, P.beta, P.theta, P.phi,
                 P.elevator_pos, P.aileron_pos, P.rudder_pos, P.elevator_cmd, P.pitch_trim_cmd,
                 P.aileron_cmd, P.roll_trim_cmd, P.rudder_cmd, P.yaw_trim_cmd)


def _failed_check(spec: TrimSpec, V: float, gamma: float, track: float, psi: float, wind, acc, acc_tol,
                  alphas) -> str | None:
    """The message of `JSBSimSolver._verify`'s first failing check (None: all pass), in
    their order, each message formatted only when its check fails. ``alphas``: (alpha_min,
    alpha, alpha_max) [rad] as JSBSim holds them."""
    if not abs(V - spec.airspeed_mps) <= KINEMATIC_TOL * spec.airspeed_mps:
        return f"airspeed off ({V:.9g} m/s)"
    if not abs(gamma - spec.gamma_rad) <= KINEMATIC_TOL:
        return f"flight-path angle off ({gamma:.9g} rad)"
    if not abs(wrap_angle(track - spec.track_rad)) <= KINEMATIC_TOL:
        return f"ground track off ({track:.9g} rad)"
    if not (spec.lateral == "crab" or abs(wrap_angle(psi - spec.track_rad)) <= KINEMATIC_TOL):
        return f"heading off the track ({psi:.9g} rad)"
    if not all(abs(w - s) <= WIND_TOL_MPS for w, s in zip(wind, spec.wind_ned_mps, strict=True)):
        return f"wind not held ({np.array(wind)})"
    if not all(abs(a) <= t for a, t in zip(acc, acc_tol, strict=True)):
        return f"residual accelerations left (max {np.max(np.abs(acc)):.2e})"
    # JSBSim's own trim can end on the post-stall branch (Maraal full level: alpha 15-18 deg,
    # past the 12 deg of <alphalimits> it was told to search); JSBSim leaves both limits at 0
    # where the airframe declares none
    a_min, alpha, a_max = alphas
    if a_max > a_min and not a_min <= alpha <= a_max:
        return (f"alpha {math.degrees(alpha):.2f} deg outside the airframe's alpha limits "
                f"({math.degrees(a_min):.1f}..{math.degrees(a_max):.1f} deg)")
    return None


def _control_limits(fdm) -> tuple[float, float, float]:
    """Surface deflection [rad] at full positive command, per axis, read from JSBSim. An
    airframe whose FCS does not drive the standard position property of an axis (T-38,
    paraglider: their own surface names) gets 1.0 there: the root-finder's unknown is then
    the command itself, and the deflection is not reported (NaN)."""
    out = []
    for cmd, pos in ((P.elevator_cmd, P.elevator_pos), (P.aileron_cmd, P.aileron_pos),
                     (P.rudder_cmd, P.rudder_pos)):
        jst.set_controls(fdm, elevator_cmd=0, aileron_cmd=0, rudder_cmd=0, throttle=0)
        put(fdm, cmd, 1.0)
        with fdmexec.suspended(fdm):
            fdm.run()
        val = abs(get(fdm, pos))
        out.append(val if val > 1e-6 else -1.0)
    jst.set_controls(fdm, elevator_cmd=0, aileron_cmd=0, rudder_cmd=0, throttle=0)
    return tuple(out)


def _split_limits(raw) -> tuple[tuple[float, float, float], tuple[bool, bool, bool]]:
    """(limits, whether each axis's position property responds) of `_control_limits`."""
    return tuple(x if x > 0 else 1.0 for x in raw), tuple(x > 0 for x in raw)


def _fail(spec: TrimSpec, method: str, reason: str, t0: float,
          engines: tuple[EngineState, ...] = ()) -> TrimResult:
    return TrimResult(spec=spec, method=method, converged=False, fail_reason=reason,
                      solve_time_s=time.perf_counter() - t0, engines=engines)
