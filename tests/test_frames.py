"""Tests of wind_factory.model.frames (the paper's Eqs. 7-9, 12-15, 18, 22, 23 plus the yaw
rotation) against independent references: scipy's rotations, the defining properties of a
direction cosine matrix, the kinematics of a body turning at constant rates (integrated with
the exact rotation exponential), and the geometry of the wind triangle.

Run: .venv/bin/python -m pytest tests/test_frames.py -q
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from wind_factory.model import frames

RNG_SEED = 20261213


def _attitudes(n, rng):
    """Random attitudes spanning the envelope and beyond: phi, theta in +-1.2 rad, psi any."""
    return (rng.uniform(-1.2, 1.2, n), rng.uniform(-1.2, 1.2, n), rng.uniform(0.0, 2 * np.pi, n))


# ----------------------------------------------------------------------------------------
# C_bn: a proper rotation, its inverse, and the same matrix as scipy's 3-2-1 Euler sequence
def test_C_bn_is_a_proper_rotation():
    rng = np.random.default_rng(RNG_SEED)
    phi, theta, psi = _attitudes(500, rng)
    C = frames.C_bn(phi, theta, psi)
    assert C.shape == (500, 3, 3)
    eye = np.broadcast_to(np.eye(3), C.shape)
    # orthonormal and det +1 to round-off (1e-14: a few ulps of products of sin/cos)
    np.testing.assert_allclose(C @ np.swapaxes(C, -1, -2), eye, rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(C), 1.0, rtol=0, atol=1e-14)


def test_body_to_ned_inverts_ned_to_body():
    rng = np.random.default_rng(RNG_SEED + 1)
    phi, theta, psi = _attitudes(500, rng)
    x = rng.normal(0.0, 20.0, (500, 3))
    back = frames.body_to_ned(frames.ned_to_body(x, phi, theta, psi), phi, theta, psi)
    # 1e-12 relative to the vector's size (values ~20: absolute 2e-11)
    np.testing.assert_allclose(back, x, rtol=0, atol=1e-12 * np.abs(x).max())
    # and the forward map really rotates (not the identity): a non-trivial attitude moves x
    assert np.abs(frames.ned_to_body(x, phi, theta, psi) - x).max() > 1.0


def test_C_bn_equals_scipy_zyx_euler():
    """Independent reference: the body->NED matrix of the intrinsic Z-Y-X (yaw, pitch, roll)
    sequence is scipy's Rotation.from_euler('ZYX', [psi, theta, phi]); C_bn is its
    transpose. Tolerance 1e-14 (round-off)."""
    rng = np.random.default_rng(RNG_SEED + 2)
    phi, theta, psi = _attitudes(300, rng)
    ref = Rotation.from_euler("ZYX", np.stack([psi, theta, phi], -1)).as_matrix().transpose(0, 2, 1)
    np.testing.assert_allclose(frames.C_bn(phi, theta, psi), ref, rtol=0, atol=1e-14)
    # scalar arguments work and give the same matrix
    np.testing.assert_allclose(frames.C_bn(phi[0], theta[0], psi[0]), ref[0], rtol=0, atol=1e-14)


def test_C_bn_known_cases():
    """Hand-checked directions: heading east maps NED east onto body x; pitch up 90 deg
    maps NED up (-down) onto body x; roll right 90 deg (right wing down) maps NED down
    onto body +y."""
    east, down = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(frames.ned_to_body(east, 0.0, 0.0, np.pi / 2), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(frames.ned_to_body(-down, 0.0, np.pi / 2, 0.0), [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(frames.ned_to_body(down, np.pi / 2, 0.0, 0.0), [0, 1, 0], atol=1e-15)


# ----------------------------------------------------------------------------------------
# C_bw (Eq. 12) and airdata (Eqs. 18, 22, 23)
def test_C_bw_maps_wind_x_onto_the_air_relative_velocity():
    rng = np.random.default_rng(RNG_SEED + 3)
    v_air = np.column_stack([rng.uniform(5, 40, 400), rng.uniform(-15, 15, 400), rng.uniform(-15, 15, 400)])
    V, alpha, beta = frames.airdata(v_air)
    np.testing.assert_allclose(V, np.linalg.norm(v_air, axis=-1), rtol=1e-15)
    C = frames.C_bw(alpha, beta)
    x_wind_in_body = C[..., :, 0]
    # the wind x axis is the air-relative velocity direction (1e-14, round-off)
    np.testing.assert_allclose(x_wind_in_body, v_air / V[:, None], rtol=0, atol=1e-14)
    # and C_bw is a proper rotation
    np.testing.assert_allclose(C @ np.swapaxes(C, -1, -2), np.broadcast_to(np.eye(3), C.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(C), 1.0, atol=1e-14)
    # independent construction: wind -> body is the active rotation R_y(-alpha) R_z(beta)
    # (scipy, intrinsic 'YZ'), i.e. the transpose of Stevens & Lewis' C_wb
    ref = Rotation.from_euler("YZ", np.stack([-alpha, beta], -1)).as_matrix()
    np.testing.assert_allclose(C, ref, atol=1e-14)


def test_airdata_signs():
    """Positive w (air from below) is positive alpha; positive v (air from the right)
    is positive beta."""
    V, a, b = frames.airdata([30.0, 0.0, 3.0])
    assert a == pytest.approx(np.arctan2(3.0, 30.0), rel=1e-15) and b == 0.0
    V, a, b = frames.airdata([30.0, 3.0, 0.0])
    assert b == pytest.approx(np.arcsin(3.0 / np.hypot(30.0, 3.0)), rel=1e-15) and a == 0.0


# ----------------------------------------------------------------------------------------
# Eqs. 18/22/23 as printed (literal_paper) vs the correct wind rotation (docs/paper-departures.md §1)
def test_literal_paper_wind_agrees_only_when_body_axes_are_ned():
    rng = np.random.default_rng(RNG_SEED + 4)
    v_b = rng.uniform(-30, 30, (200, 3))
    wind = rng.uniform(-15, 15, (200, 3))
    zero = np.zeros(200)
    correct = frames.air_relative_body(v_b, wind, zero, zero, zero)
    literal = frames.air_relative_body(v_b, wind, zero, zero, zero, literal_paper=True)
    np.testing.assert_allclose(literal, correct, rtol=0, atol=1e-13)
    # the correct form is v_b - C_bn w (independent: scipy's rotation)
    phi, theta, psi = _attitudes(200, rng)
    C = Rotation.from_euler("ZYX", np.stack([psi, theta, phi], -1)).as_matrix().transpose(0, 2, 1)
    correct = frames.air_relative_body(v_b, wind, phi, theta, psi)
    np.testing.assert_allclose(correct, v_b - np.einsum("nij,nj->ni", C, wind), rtol=0, atol=1e-12)
    literal = frames.air_relative_body(v_b, wind, phi, theta, psi, literal_paper=True)
    np.testing.assert_allclose(literal, v_b - wind, rtol=0, atol=1e-13)


def test_literal_paper_wind_is_wrong_at_a_heading():
    """Heading east (psi = 90 deg), 10 m/s wind blowing north: the air moves to the
    aircraft's left, i.e. body y = -10 m/s of wind, so v_air_b = v_b + (0, 10, 0). The paper's
    literal form subtracts 10 m/s from body x instead: |difference| = 10 sqrt(2) m/s."""
    v_b = np.array([25.0, 0.0, 1.0])
    wind = np.array([10.0, 0.0, 0.0])
    correct = frames.air_relative_body(v_b, wind, 0.0, 0.0, np.pi / 2)
    literal = frames.air_relative_body(v_b, wind, 0.0, 0.0, np.pi / 2, literal_paper=True)
    np.testing.assert_allclose(correct, [25.0, 10.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(literal, [15.0, 0.0, 1.0], atol=1e-12)
    assert np.linalg.norm(correct - literal) > 1.0          # stated: > 1 m/s
    assert np.linalg.norm(correct - literal) == pytest.approx(10 * np.sqrt(2), rel=1e-12)
    # roll and pitch alone also break it (vertical wind seen by a banked, pitched aircraft)
    d = (frames.air_relative_body(v_b, [0, 0, 3.0], 0.5, 0.3, 0.0)
         - frames.air_relative_body(v_b, [0, 0, 3.0], 0.5, 0.3, 0.0, literal_paper=True))
    assert np.linalg.norm(d) > 1.0


# ----------------------------------------------------------------------------------------
# Euler rates (Eqs. 7-9) against the attitude of a body turning at constant rates
def _euler_from_C_bn(C):
    return (np.arctan2(C[1, 2], C[2, 2]), -np.arcsin(C[0, 2]), np.arctan2(C[0, 1], C[0, 0]))


def test_euler_rates_match_finite_difference_of_integrated_attitude():
    """dC_bn/dt = -[w x] C_bn for constant body rates w: over dt the exact solution is
    C(t+dt) = expm(-[w x] dt) C(t) (scipy's rotation vector exponential). Euler angles read
    back from C(t +- dt) and differenced centrally give the Euler rates with error
    O(dt^2 |w|^3) ~ 1e-11 for dt = 1e-5 (plus round-off 1e-16/1e-5); tolerance 1e-8 rad/s."""
    rng = np.random.default_rng(RNG_SEED + 5)
    dt = 1e-5
    worst = 0.0
    for _ in range(100):
        phi, theta, psi = rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.8), rng.uniform(-3.0, 3.0)
        w = rng.uniform(-1.0, 1.0, 3)
        C0 = frames.C_bn(phi, theta, psi)
        step = Rotation.from_rotvec(-w * dt).as_matrix()
        ang_plus = np.array(_euler_from_C_bn(step @ C0))
        ang_minus = np.array(_euler_from_C_bn(step.T @ C0))
        d = ang_plus - ang_minus
        d[2] = (d[2] + np.pi) % (2 * np.pi) - np.pi            # psi wraps
        fd = d / (2 * dt)
        got = np.array(frames.euler_rates(w[0], w[1], w[2], phi, theta))
        worst = max(worst, np.abs(got - fd).max())
        np.testing.assert_allclose(got, fd, rtol=0, atol=1e-8)
    print(f"euler_rates vs finite difference: max |error| {worst:.2e} rad/s")


# ----------------------------------------------------------------------------------------
# The wind triangle
def test_ground_velocity_gives_airspeed_gamma_and_track():
    rng = np.random.default_rng(RNG_SEED + 6)
    n = 500
    V = rng.uniform(20, 35, n)
    gamma = rng.uniform(-0.18, 0.18, n)
    track = rng.uniform(-np.pi, np.pi, n)
    ang = rng.uniform(0, 2 * np.pi, n)
    spd = rng.uniform(0, 15, n)
    W = np.column_stack([spd * np.cos(ang), spd * np.sin(ang), rng.uniform(-3, 3, n)])
    G, gs = frames.ground_velocity_ned(V, gamma, track, W)
    assert np.all(np.isfinite(gs)) and np.all(gs > 0)
    np.testing.assert_allclose(np.linalg.norm(G, axis=-1), gs, rtol=1e-14)
    # |G - W| = V (1e-12 relative)
    np.testing.assert_allclose(np.linalg.norm(G - W, axis=-1), V, rtol=1e-12)
    # direction: the ground-referenced flight-path angle and track (1e-12 rad)
    np.testing.assert_allclose(np.arctan2(-G[:, 2], np.hypot(G[:, 0], G[:, 1])), gamma, rtol=0, atol=1e-12)
    dtrack = (np.arctan2(G[:, 1], G[:, 0]) - track + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(dtrack, 0.0, atol=1e-12)
    # the forward solution: the aircraft moves forward through the air along the track
    e = G / gs[:, None]
    assert np.all(np.sum((G - W) * e, -1) > 0)


def test_ground_velocity_known_cases_and_impossible_winds():
    # 10 m/s headwind along a northbound level track at 30 m/s: ground speed 20 m/s
    G, gs = frames.ground_velocity_ned(30.0, 0.0, 0.0, [-10.0, 0.0, 0.0])
    assert gs == pytest.approx(20.0, rel=1e-14)
    np.testing.assert_allclose(G, [20.0, 0.0, 0.0], atol=1e-13)
    # tailwind stronger than the airspeed is possible: 40 m/s tailwind, 30 m/s air -> 70 m/s
    _, gs = frames.ground_velocity_ned(30.0, 0.0, 0.0, [40.0, 0.0, 0.0])
    assert gs == pytest.approx(70.0, rel=1e-14)
    # 3-4-5 crosswind: 30 m/s eastward wind on a north track at 50 m/s airspeed: 40 m/s
    _, gs = frames.ground_velocity_ned(50.0, 0.0, 0.0, [0.0, 30.0, 0.0])
    assert gs == pytest.approx(40.0, rel=1e-14)
    # impossible: headwind stronger than the airspeed along the track
    _, gs = frames.ground_velocity_ned(30.0, 0.0, 0.0, [-40.0, 0.0, 0.0])
    assert np.isnan(gs)
    # impossible: crosswind stronger than the airspeed (no crab angle holds the track)
    _, gs = frames.ground_velocity_ned(30.0, 0.0, np.pi / 2, [40.0, 0.0, 0.0])
    assert np.isnan(gs)
    # impossible: a vertical climb at 20 m/s airspeed in a 25 m/s downdraft
    _, gs = frames.ground_velocity_ned(20.0, np.pi / 2, 0.0, [0.0, 0.0, 25.0])
    assert np.isnan(gs)
    # vectorised: NaN only where impossible
    _, gs = frames.ground_velocity_ned([30.0, 30.0], 0.0, 0.0, [[-10.0, 0, 0], [-40.0, 0, 0]])
    assert gs[0] == pytest.approx(20.0) and np.isnan(gs[1])
