"""Trim-consistency regression: every backend reproduces the committed reference cases
(tests/data/trim_reference_cases.json, written by make_trim_reference.py only when three
solvers on two models agreed) within the trim issue's tolerances."""

import json
import math
from pathlib import Path

import pytest

from wind_factory.trim import TrimSpec, make_solver
from wind_factory.trim.crosscheck import TOLERANCE, abs_difference

DATA = json.loads((Path(__file__).parent / "data" / "trim_reference_cases.json").read_text())
METHODS = [("inhouse", "root"), ("inhouse", "batched"), ("inhouse", "slsqp"), ("jsbsim", "jsbsim"),
           ("jsbsim", "root")]


def _spec(d):
    d = dict(d)
    d["wind_ned_mps"] = tuple(d["wind_ned_mps"])
    return TrimSpec(**d)


@pytest.fixture(scope="module", params=METHODS, ids=lambda m: "-".join(m))
def results(request):
    backend, method = request.param
    solver = make_solver(backend=backend, fidelity="paper", method=method)
    return solver.solve_many([_spec(c["spec"]) for c in DATA["cases"]])


def test_reference_cases_cover_the_envelope():
    specs = [_spec(c["spec"]) for c in DATA["cases"]]
    assert {s.lateral for s in specs} == {"sideslip", "crab"}
    assert min(s.gamma_rad for s in specs) < -0.17 and max(s.gamma_rad for s in specs) > 0.17
    assert len({round(s.track_rad, 3) for s in specs}) >= 5
    assert any(s.wind_ned_mps[2] > 0 for s in specs) and any(s.wind_ned_mps[2] < 0 for s in specs)
    assert sum(not c["converged"] for c in DATA["cases"]) >= 2


def test_the_cases_were_checked_with_todays_tolerances():
    """The file records the tolerances its three solvers agreed within: none looser than
    `crosscheck.TOLERANCE` (else regenerate it with tests/data/make_trim_reference.py)."""
    assert all(t <= TOLERANCE[k] for k, t in DATA["tolerance"].items())


def test_every_backend_reproduces_the_reference(results):
    for case, r in zip(DATA["cases"], results, strict=True):
        assert r.converged == case["converged"], (case["name"], r.fail_reason)
        if not case["converged"]:
            assert r.fail_reason
            if r.method.startswith("inhouse"):
                assert r.fail_reason.split(" (")[0] == case["fail_reason"].split(" (")[0]
            continue
        exp = case["expected"]
        for k, t in TOLERANCE.items():
            assert abs_difference(k, getattr(r, k), exp[k]) <= t, (case["name"], r.method, k, getattr(r, k),
                                                                   exp[k])
        assert r.ground_speed_mps == pytest.approx(exp["ground_speed_mps"], rel=1e-6)
        assert r.throttle == pytest.approx(exp["throttle"], abs=1e-5)
        assert not math.isnan(r.residual_max)
