"""Steady coordinated turns (lateral 'coordinated', `wind_factory.trim.turning`).

References, each independent of the trim's own residual:
- the in-house 6-DOF integrated in time (`dynamics.derivatives`, RK4) from a trimmed turn in
  wind: a steady turn relative to the air mass holds airspeed, alpha, beta, bank and pitch
  and turns the heading at omega; a trim solved with the straight condition (zero body
  accelerations) instead of the turn's drifts off it;
- JSBSim at the paper-equivalent level, on >= 200 sampled specs: <= 1e-5 rad (angles and
  deflections), throttle <= 1e-5;
- JSBSim's own turn trim (tTurn), in calm level air only (what it assumes): its body rates
  are omega (-sin theta, sin phi cos theta, cos phi cos theta); at its turn rate our alpha
  and throttle agree, the bank within what its non-zero sideslip moves it;
- straight trims: the bits stored by tests/data/make_straight_trim_bits.py with the code
  before turns existed;
- stored rows replayed in plain JSBSim, time-domain: heading at the turn rate, airspeed,
  alpha and bank held.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import jsbsim
import numpy as np
import pytest
from trim_helpers import frozen_accelerations

from wind_factory import dataset as ds
from wind_factory.factory import BuildConfig, build_dataset
from wind_factory.factory.sampling import SamplingConfig, sample_specs
from wind_factory.jsbsim import fdmexec
from wind_factory.jsbsim.properties import P, get, put
from wind_factory.jsbsim.units import FT_TO_M
from wind_factory.model.airframe import load_airframe
from wind_factory.model.dynamics import BodyState, Controls, body_accelerations_components, derivatives
from wind_factory.model.frames import wrap_angle
from wind_factory.trim import TrimSpec, make_solver, turning
from wind_factory.trim.jsbsim_trim import JSBSIM_ACC_TOL, KINEMATIC_TOL, WIND_TOL_MPS, JSBSimSolver
from wind_factory.trim.turning_jsbsim import verify

REPO = Path(__file__).resolve().parents[1]
RAD_QUANTITIES = ("elevator_rad", "aileron_rad", "rudder_rad", "alpha_rad", "beta_rad", "phi_rad",
                  "theta_rad", "psi_rad")
TURNS = SamplingConfig(lateral="coordinated", turn_rate_range_degps=(-25.0, 25.0), track_mode="uniform",
                       wind_h_max_mps=8.0, airspeed_range_mps=(22.0, 35.0), gamma_range_deg=(-4.0, 8.0))


def turn(omega=0.15, heading=1.0, wind=(5.0, -3.0, 1.0), V=25.0, gamma_air=0.03, h=500.0):
    if gamma_air == "level":   # the ground path level: the air-relative climb the sinking air takes
        gamma_air = math.asin(wind[2] / V)
    return TrimSpec(airspeed_mps=V, altitude_m=h, lateral="coordinated", turn_rate_radps=omega,
                    gamma_air_rad=gamma_air, heading_rad=heading, wind_ned_mps=wind)


@pytest.fixture(scope="module")
def inhouse():
    return make_solver(backend="inhouse")


@pytest.fixture(scope="module")
def jsb_paper():
    return make_solver(backend="jsbsim", fidelity="paper")


@pytest.fixture(scope="module")
def jsb_full():
    return make_solver(backend="jsbsim", fidelity="full")


# -- in-house: the trim is a steady turn of the equations of motion ---------------------
#: How far 3 s of JSBSim flight from a stored turn trim in wind may leave the steady
#: air-relative turn: JSBSim takes alpha-dot and beta-dot from the earth-relative
#: accelerations, which rotate with the heading, so the trim itself moves with the heading
#: (docs/turning-trims.md) and the flight follows it slowly. Measured over 12 sampled turns
#: (<= 8 m/s of wind, |omega| <= 0.33 rad/s, 22-32 m/s): airspeed <= 1.7e-2 m/s, alpha
#: <= 3.0e-4 rad, bank <= 7.7e-4 rad, heading <= 2.6e-3 rad (0.26 % of the 1 rad turned).
#: The heading's: 1 % of the angle turned in 3 s, plus 2e-4 rad.
DRIFT_TOL = {"airspeed": 0.05, "alpha": 1e-3, "beta": 1e-3, "phi": 2e-3, "theta": 3e-3}


def heading_tol(omega: float, seconds: float = 3.0) -> float:
    return 0.01 * abs(omega) * seconds + 2e-4


def _airframe(lags: bool):
    af = load_airframe("maraal", fidelity="paper")
    if lags:
        return af
    return replace(af, aero=replace(af.aero, CLalphadot=0.0, Cmalphadot=0.0, CYbetadot=0.0))


def _solver(lags: bool):
    s = make_solver(backend="inhouse")
    s.airframe = _airframe(lags)
    return s


def _fly_inhouse(r, af, seconds=2.0, dt=0.02):
    """RK4 of the in-house 6-DOF from a trim's state, controls held; returns (t, states)."""
    x = np.array([r.u_b_mps, r.v_b_mps, r.w_b_mps, r.p_radps, r.q_radps, r.r_radps, r.phi_rad, r.theta_rad,
                  r.psi_rad, 0.0, 0.0, -r.spec.altitude_m])
    ctrl = np.array([r.elevator_rad, r.aileron_rad, r.rudder_rad, r.throttle])
    wind = np.array(r.spec.wind_ned_mps)

    def f(s):
        return derivatives(s, ctrl, wind, af)[:12]

    out = [x]
    for _ in range(int(round(seconds / dt))):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return dt * np.arange(len(out)), np.array(out)


def _drift(r, af, seconds=2.0) -> dict:
    """Largest departure over the flight from the steady turn (airspeed [m/s], alpha, beta,
    phi, theta, heading - omega t [rad])."""
    from wind_factory.model.frames import air_relative_body, airdata
    t, xs = _fly_inhouse(r, af, seconds)
    V, alpha, beta = airdata(air_relative_body(xs[:, 0:3], np.array(r.spec.wind_ned_mps), xs[:, 6], xs[:, 7],
                                               xs[:, 8]))
    return {"airspeed": np.max(np.abs(V - r.spec.airspeed_mps)), "alpha": np.max(np.abs(alpha - r.alpha_rad)),
            "beta": np.max(np.abs(beta)), "phi": np.max(np.abs(xs[:, 6] - r.phi_rad)),
            "theta": np.max(np.abs(xs[:, 7] - r.theta_rad)),
            "heading": np.max(np.abs(wrap_angle(xs[:, 8] - r.psi_rad - r.spec.turn_rate_radps * t)))}


CASES = [(0.15, (5.0, -3.0, 1.0)), (-0.3, (-6.0, 4.0, -1.5)), (0.0, (4.0, 4.0, 0.5))]


@pytest.mark.parametrize("omega,wind", CASES)
def test_inhouse_turn_trim_is_an_exactly_steady_turn_without_the_lag_terms(omega, wind):
    """Without the alpha-dot and beta-dot terms nothing in the model sees the heading, so a
    turn trim in wind must be an exact steady turn: 2 s of the in-house equations of motion
    (RK4, 50 Hz: its error at these rates is ~(omega dt)^5, 1e-12) from it (ground path
    level: a climb would change the density) stay on it to 1e-8 (a trim error of 1e-10
    m/s^2 moves nothing measurably in 2 s; a wrong condition moves ~1e-2, next test)."""
    s = _solver(lags=False)
    r = s.solve(turn(omega=omega, wind=wind, gamma_air="level"))
    assert r.converged, r.fail_reason
    assert r.beta_rad == 0.0
    assert (r.p_radps, r.q_radps, r.r_radps) == turning.body_rates(omega, r.phi_rad, r.theta_rad)
    d = _drift(r, s.airframe)
    assert max(d.values()) < 1e-8, d


def test_the_straight_condition_in_a_turn_in_wind_is_not_steady(monkeypatch):
    """The check above fails when it should: trimmed with zero body accelerations (v_b' = 0,
    the straight trims' condition) instead of -omega_b x W_b, the same turn in 6 m/s of wind
    leaves the steady turn by more than the drift tolerances of the full model."""
    s = _solver(lags=False)
    monkeypatch.setattr(turning, "turn_accelerations", lambda p, q, r, wx, wy, wz: (0.0, 0.0, 0.0))
    r = s.solve(turn(omega=0.2, wind=(6.0, 0.0, 0.0), gamma_air="level"))
    assert r.converged
    d = _drift(r, s.airframe)
    tol = {**DRIFT_TOL, "heading": heading_tol(0.2, 2.0)}
    assert any(d[k] > tol[k] for k in d), d


def test_coordinated_at_turn_rate_zero_is_the_crab_trim(inhouse):
    """At omega = 0 a coordinated trim is straight with beta = 0 and bank free; Maraal is
    symmetric (no lateral force at beta = 0), so bank is 0 and it is the crab trim (wings
    level, beta = 0) of the same air-relative flight: same controls, alpha and heading to the
    solvers' tolerance (two parametrisations, so not bit for bit)."""
    wind = (4.0, -5.0, 1.0)
    c = inhouse.solve(turn(omega=0.0, heading=0.6, wind=wind))
    assert c.converged and c.phi_rad == 0.0
    ground = np.array([c.u_b_mps, c.v_b_mps, c.w_b_mps])   # phi = 0: the track from C_nb v_b
    row = c.as_row()
    crab = inhouse.solve(TrimSpec(airspeed_mps=25.0, altitude_m=500.0, gamma_rad=row["gamma_rad"],
                                  track_rad=row["track_rad"], wind_ned_mps=wind, lateral="crab"))
    assert crab.converged and np.linalg.norm(ground) == pytest.approx(crab.ground_speed_mps, rel=1e-12)
    for k in ("elevator_rad", "aileron_rad", "rudder_rad", "throttle", "alpha_rad", "theta_rad", "psi_rad"):
        assert getattr(c, k) == pytest.approx(getattr(crab, k), abs=1e-9), k


# -- straight trims unchanged --------------------------------------------------------------
def test_straight_trims_are_bit_identical_to_before_turns():
    """Straight specs keep the exact code path: the bits written with the code before turning
    trims existed (tests/data/straight_trim_bits.json) come out again. The JSBSim root-finder's
    warm start and Newton Jacobian changed since (issue 23: computed for the batch at once,
    with the level's thrust law), which moves its converged trims within the Newton's
    tolerance (1e-11 of scaled residual): there its values within 1e-8 relative (absolute
    below 1e-9; measured 8.0e-9), the in-house rows bit for bit."""
    doc = json.loads((REPO / "tests" / "data" / "straight_trim_bits.json").read_text())
    specs = [TrimSpec(**{**d, "wind_ned_mps": tuple(d["wind_ned_mps"])}) for d in doc["specs"]]
    for name, rows in doc["rows"].items():
        backend, method = name.split("-")
        got = make_solver(backend=backend, method=method).solve_many(specs)
        for r, want in zip(got, rows, strict=True):
            row = r.as_row()
            if backend == "inhouse":
                assert [float(row[k]).hex() for k in doc["keys"]] == want, name
                continue
            for k, w in zip(doc["keys"], want, strict=True):
                old = float.fromhex(w)
                d = abs(float(row[k]) - old)
                assert (d / abs(old) if abs(old) >= 1e-9 else d) <= 1e-8, (name, k)
            assert (row["turn_rate_radps"], row["p_radps"], row["q_radps"], row["r_radps"]) == (0.0,) * 4


def test_turn_sampling_keeps_the_straight_draws():
    """A turn's sample i draws the same airspeed, altitude, flight-path angle, wind and
    heading as the straight sample i (the turn rate is an eighth draw): the default
    turn-rate range 0 0 leaves straight datasets as they were."""
    straight_cfg = replace(TURNS, lateral="sideslip", turn_rate_range_degps=(0.0, 0.0))
    straight = sample_specs(straight_cfg, 7, range(20))
    turns = sample_specs(TURNS, 7, range(20))
    for s, t in zip(straight, turns, strict=True):
        assert (s.airspeed_mps, s.altitude_m, s.gamma_rad, s.track_rad, s.wind_ned_mps) == \
            (t.airspeed_mps, t.altitude_m, t.gamma_air_rad, t.heading_rad, t.wind_ned_mps)
    rates = [math.degrees(t.turn_rate_radps) for t in turns]
    assert min(rates) < -10 and max(rates) > 10 and all(-25 <= x <= 25 for x in rates)


def test_a_build_of_turns_is_refused_for_an_airframe_the_turn_solver_cannot_fly():
    """c172x has no in-house model (and engine states): the build is refused before anything
    is written, one line naming the mode."""
    from wind_factory.factory.config import FactoryError
    sampling = SamplingConfig(lateral="coordinated", turn_rate_range_degps=(-10.0, 10.0),
                              airspeed_range_mps=(45.0, 50.0))
    with pytest.raises(FactoryError, match="lateral 'coordinated'.*cannot trim turns"):
        BuildConfig(aircraft="c172x", samples=4, sampling=sampling).resolve()
    BuildConfig(aircraft="c172x", samples=4, sampling=replace(sampling, lateral="sideslip",
                                                              turn_rate_range_degps=(0.0, 0.0))).resolve()


def test_turn_rates_need_the_coordinated_mode():
    with pytest.raises(ValueError, match="coordinated"):
        SamplingConfig(turn_rate_range_degps=(-10, 10))
    with pytest.raises(ValueError, match="coordinated"):
        TrimSpec(airspeed_mps=25, altitude_m=500, turn_rate_radps=0.1)
    with pytest.raises(ValueError, match="not inputs of a coordinated turn"):
        TrimSpec(airspeed_mps=25, altitude_m=500, lateral="coordinated", gamma_rad=0.1)


# -- JSBSim ---------------------------------------------------------------------------------
def test_jsbsim_agrees_with_inhouse_on_200_turn_specs(inhouse, jsb_paper):
    """The paper-equivalent JSBSim model against the in-house model on 200 sampled turns in
    3-D wind (+-25 deg/s, up to 8 m/s): every angle and deflection within 1e-5 rad, throttle
    1e-5, same verdict, every JSBSim row verified on its settled accelerations."""
    specs = sample_specs(TURNS, 19, range(200))
    a, b = inhouse.solve_many(specs), jsb_paper.solve_many(specs)
    assert sum(r.converged for r in b) >= 190
    assert [r.converged for r in a] == [r.converged for r in b]
    worst = {k: 0.0 for k in (*RAD_QUANTITIES, "throttle")}
    for x, y in zip(a, b, strict=True):
        if x.converged:
            for k in worst:
                d = getattr(x, k) - getattr(y, k)
                d = abs(wrap_angle(d) if k == "psi_rad" else d)
                worst[k] = max(worst[k], d)
    assert max(worst.values()) <= 1e-5, worst


@pytest.mark.parametrize("method", ["root", "batched", "slsqp"])
def test_every_inhouse_method_takes_turns_alone_or_mixed(method):
    """A batch of turns only, and turns mixed with straight specs: every in-house method
    keeps the order and solves each kind by its own path (the straight ones as alone)."""
    s = make_solver(backend="inhouse", method=method)
    turns = sample_specs(TURNS, 3, range(3))
    straight = sample_specs(replace(TURNS, lateral="sideslip", turn_rate_range_degps=(0.0, 0.0)), 3, range(3))
    mixed = [turns[0], straight[0], straight[1], turns[1], turns[2], straight[2]]
    alone_t, alone_s, got = s.solve_many(turns), s.solve_many(straight), s.solve_many(mixed)
    assert [r.spec for r in got] == mixed
    want = [alone_t[0], alone_s[0], alone_s[1], alone_t[1], alone_t[2], alone_s[2]]
    assert [r.controls_rad.tolist() for r in got] == [r.controls_rad.tolist() for r in want]


def test_jsbsim_full_level_turns_converge_and_verify(jsb_full):
    specs = sample_specs(TURNS, 5, range(30))
    res = jsb_full.solve_many(specs)
    assert sum(r.converged for r in res) >= 28
    for r in res:
        if r.converged:
            assert np.all(np.abs(r.residuals) <= JSBSIM_ACC_TOL)
            assert abs(r.beta_rad) <= 1e-7 and abs(wrap_angle(r.psi_rad - r.spec.heading_rad)) <= 1e-7


def test_verification_refuses_a_turn_off_its_accelerations(jsb_paper):
    """`turning_jsbsim.verify` re-reads JSBSim at the trimmed state: the same state with the
    bank 1e-3 rad off (still a turn at omega, sideslip 0) leaves accelerations over JSBSim's
    tolerance against the turn's, and is refused."""
    spec = turn()
    r = jsb_paper.solve(spec)
    assert r.converged
    tol = (JSBSIM_ACC_TOL, KINEMATIC_TOL, WIND_TOL_MPS)
    z = jsb_paper.unknowns(r)
    z = [r.alpha_rad, r.phi_rad, *z[2:]]
    fz = jsb_paper.fast_path.frozen
    from wind_factory.trim.turning_jsbsim import frozen_state
    for dphi, ok in ((0.0, True), (1e-3, False)):
        zz = [z[0], z[1] + dphi, *z[2:]]
        fz.evaluate(frozen_state(jsb_paper, spec, zz)[0])
        out = verify(jsb_paper, spec, zz, 0.0, None, tol, iterations=0)
        assert out.converged is ok, out.fail_reason
    assert "residual accelerations" in out.fail_reason


def test_jsbsim_own_turn_trim_in_calm_level_air():
    """JSBSim's tTurn (do_simple_trim 5 with a bank; calm air, level flight: what it assumes)
    as a reference: its body rates are omega (-sin theta, sin phi cos theta, cos phi cos theta)
    (1e-12); at its turn rate our coordinated trim has its alpha and throttle (1e-6: both
    trims meet JSBSim's tolerances, 1e-3 ft/s^2) and its bank within 1e-3 rad (tTurn
    solves the sideslip at a given bank, ~0.02-0.03 deg here, which moves the bank)."""
    js = JSBSimSolver(fidelity="paper")
    ih = make_solver(backend="inhouse")
    fdm = js.fdm
    g = lambda p: get(fdm, p)  # noqa: E731
    for phi_deg in (15.0, -25.0, 30.0):
        spec = TrimSpec(airspeed_mps=25.0, altitude_m=500.0, track_rad=0.7)
        js._start(spec, np.array([25 * math.cos(0.7), 25 * math.sin(0.7), 0.0]),
                  phi_rad=math.radians(phi_deg), theta_rad=0.05, psi_rad=0.7)
        assert fdmexec.simple_trim(fdm, 5) is None
        phi, th = g(P.phi), g(P.theta)
        omega = (g(P.q) * math.sin(phi) + g(P.r) * math.cos(phi)) / math.cos(th)
        assert (g(P.p), g(P.q), g(P.r)) == pytest.approx(turning.body_rates(omega, phi, th), abs=1e-12)
        ours = ih.solve(TrimSpec(airspeed_mps=g(P.vt), altitude_m=500.0, lateral="coordinated",
                                 turn_rate_radps=omega, gamma_air_rad=g(P.gamma), heading_rad=g(P.psi)))
        assert ours.converged
        assert ours.alpha_rad == pytest.approx(g(P.alpha), abs=1e-6)
        assert ours.throttle == pytest.approx(g(P.throttle_pos), abs=1e-6)
        assert ours.phi_rad == pytest.approx(phi, abs=1e-3)
        # and the in-house model at tTurn's own state (its sideslip, its rates) is a trim
        af = load_airframe("maraal", fidelity="paper")
        acc = body_accelerations_components(
            af, BodyState(u_b_mps=g(P.u), v_b_mps=g(P.v), w_b_mps=g(P.w), p_radps=g(P.p), q_radps=g(P.q),
                          r_radps=g(P.r), phi_rad=phi, theta_rad=th, psi_rad=g(P.psi), altitude_m=500.0),
            Controls(elevator_rad=g(P.elevator_pos), aileron_rad=g(P.aileron_pos),
                     rudder_rad=g(P.rudder_pos), throttle=g(P.throttle_pos)), (0.0, 0.0, 0.0))
        assert np.all(np.abs(acc[:6]) <= 10 * JSBSIM_ACC_TOL), acc[:6]


# -- time-domain replay of stored rows in plain JSBSim -----------------------------------
def _plain_fdm():
    fdm = jsbsim.FGFDMExec(str(REPO))
    fdm.set_debug_level(0)
    fdm.set_output_path("/dev/null")
    assert fdm.load_model("maraal")
    fdm.disable_output()
    fdm.set_dt(1.0 / 120.0)
    return fdm


def _write_row(fdm, row, rates=True):
    """IC from the row (attitude, body velocities, body rates unless ``rates`` is False), its
    commands, its wind in the gusts before run_ic (which leaves them: its pass computes the
    accelerations the first time step integrates, in this wind) and after."""
    for prop, value in ((P.ic_h, row["altitude_m"] / FT_TO_M), (P.ic_lat, row["latitude_deg"]),
                        (P.ic_lon, row["longitude_deg"]), (P.ic_phi, row["phi_rad"]),
                        (P.ic_theta, row["theta_rad"]), (P.ic_psi, row["psi_rad"]),
                        (P.ic_u, row["u_b_mps"] / FT_TO_M), (P.ic_v, row["v_b_mps"] / FT_TO_M),
                        (P.ic_w, row["w_b_mps"] / FT_TO_M), (P.ic_p, row["p_radps"] * rates),
                        (P.ic_q, row["q_radps"] * rates), (P.ic_r, row["r_radps"] * rates)):
        fdm[prop.name] = value
    for prop, col in ((P.elevator_cmd, "elevator_cmd"), (P.aileron_cmd, "aileron_cmd"),
                      (P.rudder_cmd, "rudder_cmd"), (P.engine_fcs(0, "throttle-cmd-norm"), "throttle")):
        fdm[prop.name] = row[col]
    for k in range(2):
        for prop, col in ((P.gust_n, "wind_n_mps"), (P.gust_e, "wind_e_mps"), (P.gust_d, "wind_d_mps")):
            put(fdm, prop, row[col])
        if k == 0:
            fdm.run_ic()


def _replay(row, seconds=3.0, rates=True):
    """A stored row flown in a plain FGFDMExec (Maraal's full level), the commands held;
    (t, heading, airspeed, alpha, bank) per step at 120 Hz."""
    fdm = _plain_fdm()
    _write_row(fdm, row, rates)
    out = []
    for _ in range(int(round(seconds * 120))):
        fdm.run()
        out.append([get(fdm, p) for p in (P.sim_time, P.psi, P.vt, P.alpha, P.phi)])
    return np.array(out)


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A small turning dataset as the factory writes it (build_dataset, JSBSim full level):
    turns of +-20 deg/s in up to 8 m/s of horizontal wind, ground paths level (in a climb the
    density, and so the trim, changes along the replay)."""
    out = tmp_path_factory.mktemp("turns") / "turns.parquet"
    sampling = SamplingConfig(lateral="coordinated", turn_rate_range_degps=(-20.0, 20.0),
                              track_mode="uniform", gamma_range_deg=(0.0, 0.0), wind_v_max_mps=0.0,
                              wind_h_max_mps=8.0,
                              airspeed_range_mps=(22.0, 32.0), altitude_range_m=(300.0, 1500.0))
    build_dataset(BuildConfig(samples=8, chunk_size=8, workers=1, seed=11, sampling=sampling), out,
                  progress=False)
    return ds.read_dataset(out), ds.read_metadata(out)


@pytest.fixture(scope="module")
def stored_rows(stored):
    rows = list(stored[0].iter_rows(named=True))
    assert all(r["converged"] for r in rows)
    return rows


def test_stored_rows_hold_the_turn(stored, stored_rows):
    """The columns of a stored turn, checked from the row alone: body rates omega (-sin theta,
    sin phi cos theta, cos phi cos theta), sideslip 0, the asked air-relative flight-path
    angle (here 0) against the row's ground velocity less its wind, the ground gamma and
    track as the ground velocity gives them; schema version 4."""
    assert stored[1]["schema_version"] == ds.SCHEMA_VERSION == 4
    for r in stored_rows:
        om, ph, th = r["turn_rate_radps"], r["phi_rad"], r["theta_rad"]
        assert r["lateral_mode"] == "coordinated" and abs(math.degrees(om)) <= 20.0
        want = (-om * math.sin(th), om * math.sin(ph) * math.cos(th), om * math.cos(ph) * math.cos(th))
        assert (r["p_radps"], r["q_radps"], r["r_radps"]) == pytest.approx(want, abs=1e-12)
        assert abs(r["beta_rad"]) <= 1e-9
        an, ae, ad = (r[f"v_{k}_mps"] - r[f"wind_{k}_mps"] for k in "ned")
        assert math.atan2(-ad, math.hypot(an, ae)) == pytest.approx(r["gamma_air_rad"], abs=1e-9)
        assert r["gamma_air_rad"] == 0.0
        ground = math.atan2(-r["v_d_mps"], math.hypot(r["v_n_mps"], r["v_e_mps"]))
        assert r["gamma_rad"] == pytest.approx(ground, abs=1e-12)
        assert r["track_rad"] == pytest.approx(math.atan2(r["v_e_mps"], r["v_n_mps"]), abs=1e-12)


def _frozen_replay(row, rates=True):
    """README's replay of a stored row, frozen, in plain JSBSim: the IC with the row's body
    rates, its commands and its wind, run until the accelerations repeat."""
    fdm = _plain_fdm()
    _write_row(fdm, row, rates)
    return frozen_accelerations(fdm, 40)


def _expected_turn_accelerations(row):
    """(udot, vdot, wdot, 0, 0, 0) of a steady turn, from the row's columns alone: the body
    velocity turns with the body, so v_b' = -omega_b x (C_bn W)."""
    from wind_factory.model.frames import ned_to_body
    w_b = ned_to_body(np.array([row["wind_n_mps"], row["wind_e_mps"], row["wind_d_mps"]]), row["phi_rad"],
                      row["theta_rad"], row["psi_rad"])
    om_b = np.array([row["p_radps"], row["q_radps"], row["r_radps"]])
    return np.concatenate([-np.cross(om_b, w_b), np.zeros(3)])


def test_every_stored_turn_row_rechecks_in_plain_jsbsim(stored_rows):
    """Every stored row, replayed frozen in a plain FGFDMExec, gives the accelerations of the
    steady turn (not zero: up to omega |W| ~ 2.8 m/s^2 here) within JSBSim's trim tolerance
    (measured ~1e-10); with the rates left out (a straight trim's replay) it does not."""
    for row in stored_rows:
        want = _expected_turn_accelerations(row)
        assert np.all(np.abs(_frozen_replay(row) - want) <= JSBSIM_ACC_TOL)
        assert not np.all(np.abs(_frozen_replay(row, rates=False) - want) <= JSBSIM_ACC_TOL)


def _departures(row, traj) -> dict:
    t, psi, V, alpha, phi = traj.T
    return {"heading": np.abs(wrap_angle(psi - row["psi_rad"] - row["turn_rate_radps"] * t)).max(),
            "airspeed": np.abs(V - row["airspeed_mps"]).max(),
            "alpha": np.abs(alpha - row["alpha_rad"]).max(),
            "phi": np.abs(phi - row["phi_rad"]).max()}


def test_stored_turn_rows_replay_as_steady_turns_in_plain_jsbsim(stored_rows):
    """3 s of JSBSim time-domain flight from each stored row (plain FGFDMExec, controls held):
    the heading turns at the row's turn rate (within 1 % of the angle turned, `heading_tol`),
    airspeed, alpha and bank hold, within DRIFT_TOL (the heading effect of JSBSim's
    alpha-dot; the round earth's transport rate, V/R ~ 4e-6 rad/s, is far below)."""
    for row in stored_rows:
        d = _departures(row, _replay(row))
        tol = {**DRIFT_TOL, "heading": heading_tol(row["turn_rate_radps"])}
        assert all(d[k] <= tol[k] for k in d), d


def test_the_replay_check_fails_without_the_body_rates(stored_rows):
    """The replay above can fail: the same rows started with zero body rates (a straight
    trim's IC) leave the turn by more than DRIFT_TOL within 3 s."""
    for row in stored_rows:
        d = _departures(row, _replay(row, rates=False))
        tol = {**DRIFT_TOL, "heading": heading_tol(row["turn_rate_radps"])}
        assert any(d[k] > tol[k] for k in d), d


# -- the heading effect (docs/turning-trims.md, results/turning_heading_sensitivity.json) ----
def test_the_committed_heading_sensitivity_is_what_the_code_gives():
    """The committed spreads (max - min over 36 headings) come out again for the in-house
    model and JSBSim's paper level (1e-9 relative: same code, same specs); the controls hold:
    no spread without the alpha-dot terms or in calm air at the paper level, and a spread in
    wind (so the effect the docs describe is there)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("hs", REPO / "benchmarks" / "turn_heading_sensitivity.py")
    hs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hs)
    doc = json.loads((REPO / "results" / "turning_heading_sensitivity.json").read_text())
    solvers = {"inhouse": make_solver(backend="inhouse"),
               "inhouse_without_alphadot_terms": hs.lag_free(make_solver(backend="inhouse")),
               "jsbsim_paper": make_solver(backend="jsbsim", fidelity="paper")}
    for case in doc["cases"]:
        calm = not any(case["wind_ned_mps"])
        for name, s in solvers.items():
            V, om, wind = case["airspeed_mps"], case["turn_rate_radps"], tuple(case["wind_ned_mps"])
            spread, ok = hs.sweep(s, V, om, wind)
            assert ok and case[name]["all_converged"]
            for q, v in spread.items():
                assert v == pytest.approx(case[name]["spread"][q], rel=1e-9, abs=1e-14), (name, q)
            if name == "inhouse_without_alphadot_terms" or calm:
                assert max(spread.values()) < 1e-14
        if not calm:
            assert case["inhouse"]["spread"]["elevator_rad"] > 1e-4
