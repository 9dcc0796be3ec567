"""A small deterministic fake Solver for testing the dataset factory's machinery, and a
test of the fake itself. Worker processes import this module by name (tests/ is on
sys.path under pytest; CLI subprocess tests put it on PYTHONPATH and pass
``--solver-factory test_factory_fakes:make_fake_solver``).

Environment knobs (read when the solver is built, i.e. in each worker):
  WF_FAKE_DELAY_S     seconds to sleep per solve (default 0)
  WF_FAKE_FAIL_WIND   horizontal wind speed above which trims "fail" (default 8 m/s)
  WF_FAKE_INTERRUPT_AT_CALL  raise KeyboardInterrupt on this solve call of a worker's
                      solver (simulates Ctrl-C reaching the build; default never)
"""

from __future__ import annotations

import math
import os
import time
from typing import Sequence

from wind_factory.trim.spec import TrimResult, TrimSpec


class FakeSolver:
    backend = "fake"

    def __init__(self, *, backend: str = "fake", fidelity: str = "full", aircraft: str = "fake",
                 method: str | None = None, time_limit_s: float | None = None,
                 delay_s: float | None = None, fail_wind_mps: float | None = None,
                 raise_above_mps: float | None = None, leak: float = 0.0):
        if aircraft == "explode":
            raise ValueError("fake: cannot load aircraft 'explode'")
        self.method = method or "fake"
        self.fidelity = fidelity
        self.delay_s = float(os.environ.get("WF_FAKE_DELAY_S", "0")) if delay_s is None else delay_s
        self.fail_wind = (float(os.environ.get("WF_FAKE_FAIL_WIND", "8"))
                          if fail_wind_mps is None else fail_wind_mps)
        self.raise_above = raise_above_mps
        self.leak = leak
        self.interrupt_at = int(os.environ.get("WF_FAKE_INTERRUPT_AT_CALL", "0"))
        self.calls = 0

    def solve(self, spec: TrimSpec) -> TrimResult:
        self.calls += 1
        if self.calls == self.interrupt_at:
            raise KeyboardInterrupt
        if self.delay_s:
            time.sleep(self.delay_s)
        t0 = time.perf_counter()
        wn, we, wd = spec.wind_ned_mps
        wh = math.hypot(wn, we)
        if self.raise_above is not None and wh > self.raise_above:
            raise RuntimeError(f"fake: blew up at wind {wh:.2f}")
        v, g = spec.airspeed_mps, spec.gamma_rad
        q = 0.5 * 1.225 * math.exp(-spec.altitude_m / 8500.0) * v * v
        alpha = 0.05 + 120.0 / q + 0.3 * g + 0.01 * wd
        beta = 0.0 if spec.lateral == "crab" else math.atan2(we, v)
        r = TrimResult(
            spec=spec, method=self.method, converged=wh <= self.fail_wind,
            fail_reason=None if wh <= self.fail_wind else "fake: horizontal wind too strong",
            elevator_rad=-0.02 - 0.5 * alpha + self.leak * self.calls, aileron_rad=0.01 * we,
            rudder_rad=-0.2 * beta, throttle=min(1.0, 0.3 + 2.0 * math.sin(g) + 0.002 * v),
            elevator_cmd=-0.1 - alpha, aileron_cmd=0.04 * we, rudder_cmd=-0.6 * beta, alpha_rad=alpha,
            beta_rad=beta, theta_rad=alpha + g, phi_rad=0.001 * we, psi_rad=spec.track_rad - beta,
            u_b_mps=v * math.cos(alpha) * math.cos(beta), v_b_mps=v * math.sin(beta),
            w_b_mps=v * math.sin(alpha), ground_speed_mps=math.hypot(v + wn, we),
            residuals=(1e-9 * v, 0.0, -1e-9, 0.0, 1e-10, 0.0) if wh <= self.fail_wind
            else (0.5, 0.1, 0.0, 0.0, 0.0, math.nan),
            iterations=int(5 + wh),
        )
        r.solve_time_s = time.perf_counter() - t0
        return r

    def solve_many(self, specs: Sequence[TrimSpec]) -> list[TrimResult]:
        return [self.solve(s) for s in specs]


def make_fake_solver(**kwargs) -> FakeSolver:
    """make_solver-compatible builder of the fake."""
    return FakeSolver(**kwargs)


def make_slow_fake_solver(**kwargs) -> FakeSolver:
    """The fake taking 0.1 s per trim (same rows): a chunk is in progress long enough for a
    test to kill its worker."""
    return FakeSolver(delay_s=0.1, **kwargs)


def make_slower_fake_solver(**kwargs) -> FakeSolver:
    """The fake taking 0.3 s per trim (same rows): a chunk of 7 lasts ~2 s, so a worker seen
    running one is still running it when a test's SIGKILL lands (at 0.1 s a trim the chunk
    could finish in between on a busy machine, and nothing was left to run again)."""
    return FakeSolver(delay_s=0.3, **kwargs)


def make_leaky_solver(**kwargs) -> FakeSolver:
    """A fake whose results depend (at round-off) on how many trims it solved before, like
    a solver that leaks state between solves."""
    return FakeSolver(leak=1e-15, **kwargs)


def make_raising_solver(**kwargs) -> FakeSolver:
    """A fake whose solve raises for horizontal wind > 9 m/s (tests the exception path)."""
    return FakeSolver(raise_above_mps=9.0, **kwargs)


def make_fake_zero_arg() -> FakeSolver:
    """A zero-argument builder (the factory calls it with no keywords)."""
    return FakeSolver(method="fake0")


def make_unloadable(**kwargs) -> FakeSolver:
    """Fails like make_solver does for an aircraft it cannot load."""
    raise ValueError("fake: aircraft file x.xml: JSBSim could not load it")


_PROBE_BUILT: list[int] = []


def make_probe_only_solver(**kwargs) -> FakeSolver:
    """Builds once per process (the factory's probe when the config is resolved), then fails."""
    if _PROBE_BUILT:
        raise RuntimeError("fake: second solver")
    _PROBE_BUILT.append(1)
    return FakeSolver(**kwargs)


def make_broken_in_worker(**kwargs) -> FakeSolver:
    """Builds fine in the main process, fails in every worker (spawned child)."""
    import multiprocessing
    if multiprocessing.parent_process() is not None:
        raise RuntimeError("fake: no solver in workers")
    return FakeSolver(**kwargs)


def test_fake_solver_is_deterministic_and_fails_in_strong_wind():
    s = FakeSolver()
    calm = TrimSpec(airspeed_mps=25.0, altitude_m=500.0, wind_ned_mps=(1.0, 2.0, 0.5))
    windy = TrimSpec(airspeed_mps=25.0, altitude_m=500.0, wind_ned_mps=(9.0, 2.0, 0.5))
    a, b = s.solve(calm), FakeSolver().solve(calm)
    assert a.converged and a.fail_reason is None
    ra, rb = a.as_row(), b.as_row()
    ra.pop("solve_time_s"), rb.pop("solve_time_s")
    assert ra == rb
    w = s.solve(windy)
    assert not w.converged and w.as_row()["fail_reason"] == "fake: horizontal wind too strong"
    assert [r.spec for r in s.solve_many([calm, windy])] == [calm, windy]


class _Liar(FakeSolver):
    def solve_many(self, specs):
        return list(reversed(super().solve_many(specs)))


def make_order_breaking_solver(**kwargs) -> FakeSolver:
    """Breaks the contract: solve_many returns the results in reverse order."""
    return _Liar(**kwargs)
