"""Segment kinds (wind_factory.flight.segments.detect_kinds, score_kinds, split_orbits).

References: synthetic logs built piece by piece with their kind known by construction
(straight wings-level legs, steady coordinated turns at bank phi with heading rate
g tan(phi) / V, roll-ins at 10 deg/s), in a steady wind so the track rate differs from the
heading rate; the detector must label each piece's interior correctly (per-kind precision
and recall >= 0.9; the window edges, 2 s of each, are the tolerance) and a loiter flight's
log must yield orbit pieces.
"""

import math

import numpy as np
import polars as pl
import pytest

from wind_factory.flight.segments import detect_kinds, score_kinds, split_orbits

G = 9.80665
RATE = 50.0


def _log(plan, wind=(6.0, -4.0), V=25.0, flight_id=0):
    """plan: (kind, duration_s, bank_deg at the end); banks move linearly over 'roll'
    pieces, are held otherwise. Returns the log frame and the truth kind per sample."""
    phis, kinds = [], []
    phi = 0.0
    for kind, dur, bank in plan:
        n = int(round(dur * RATE))
        if kind == "roll":
            phis.append(np.linspace(phi, math.radians(bank), n, endpoint=False))
            kinds += ["manoeuvre"] * n
            phi = math.radians(bank)
        else:
            phis.append(np.full(n, phi))
            kinds += [kind] * n
    phi = np.concatenate(phis)
    t = np.arange(1, phi.size + 1) / RATE
    psi = 0.3 + np.cumsum(G * np.tan(phi) / V) / RATE          # coordinated: heading rate g tan(phi) / V
    vn, ve = wind[0] + V * np.cos(psi), wind[1] + V * np.sin(psi)
    df = pl.DataFrame({"flight_id": np.full(t.size, flight_id), "time_s": t, "v_n_mps": vn, "v_e_mps": ve,
                       "v_d_mps": np.zeros_like(t), "phi_rad": phi, "theta_rad": np.full_like(t, 0.05),
                       "psi_rad": (psi + math.pi) % (2 * math.pi) - math.pi,
                       "airspeed_mps": np.full_like(t, V), "throttle": np.full_like(t, 0.5)})
    return df, np.array(kinds)


def _interior(truth, edge_s=2.0):
    """Samples more than edge_s from a change of truth kind."""
    n = int(edge_s * RATE)
    change = np.flatnonzero(truth[1:] != truth[:-1]) + 1
    keep = np.ones(truth.size, bool)
    for c in change:
        keep[max(0, c - n):c + n] = False
    return keep


def test_kinds_on_a_synthetic_log():
    """straight 40 s, roll in, a 20-deg turn of 35 s (heading rate 8.2 deg/s: 287 deg), roll
    out, straight 30 s, roll in, a 20-deg orbit of 60 s (491 deg), roll out, straight 20 s."""
    plan = [("straight", 40, 0), ("roll", 2, 20), ("turn", 35, 20), ("roll", 2, 0), ("straight", 30, 0),
            ("roll", 2, -20), ("orbit", 60, -20), ("roll", 2, 0), ("straight", 20, 0)]
    df, truth = _log(plan)
    pieces, labels = detect_kinds(df)
    keep = _interior(truth)
    sc = score_kinds(labels[keep], truth[keep], 1 / RATE)
    for kind in ("orbit", "turn"):
        assert sc[kind].precision >= 0.9 and sc[kind].recall >= 0.9, (kind, sc[kind])
    # straight: precision 1; recall lower by the detector's 10-s guard after each turn
    assert sc["straight"].precision >= 0.99
    kinds = [p.kind for p in pieces]
    assert kinds.count("orbit") == 1 and kinds.count("turn") == 1
    orbit = next(p for p in pieces if p.kind == "orbit")
    whole = split_orbits(df, pieces)
    assert len(whole) == 1 and whole[0].i_start == orbit.i_start
    swept = np.unwrap(df["psi_rad"].to_numpy())[[whole[0].i_start, whole[0].i_end]]
    assert abs(swept[1] - swept[0]) >= 2 * math.pi


def test_heading_rate_not_track_rate():
    """In 12 m/s of wind at 25 m/s the ground track of an orbit turns at a rate varying by a
    factor of about (V + w) / (V - w) = 2.8 around the circle (the heading's is constant);
    the detector, reading the heading, still sees one steady orbit. S-turns (bank reversing
    at 10 deg/s) are a manoeuvre, not a turn: the labels can fail."""
    df, truth = _log([("roll", 2, 25), ("orbit", 80, 25)], wind=(12.0, 0.0))
    track_rate = np.degrees(np.gradient(np.unwrap(np.arctan2(df["v_e_mps"], df["v_n_mps"])), 1 / RATE))
    steady = truth == "orbit"
    assert track_rate[steady].max() / track_rate[steady].min() > 2.5
    pieces, labels = detect_kinds(df)
    assert [p.kind for p in pieces] == ["orbit"]
    plan = [("straight", 10, 0)] + [("roll", 4, 20), ("roll", 4, -20)] * 6
    df, _ = _log(plan)
    _, labels = detect_kinds(df)
    assert not np.any(np.isin(labels, ["turn", "orbit"]))


@pytest.mark.slow
def test_a_loiter_flight_yields_orbit_pieces():
    """A 90-s loiter (one orbit of ~77 s in 7.8 m/s of wind) flown on JSBSim: one orbit
    piece, one whole orbit, and the detector agrees with the log's truth label."""
    from wind_factory.flight.mission import loiter_mission
    from wind_factory.flight.simulate import FlightConfig, Simulator

    df, _ = Simulator().fly(FlightConfig(mission=loiter_mission(90.0), wind_ned_mps=(5.0, -6.0, 0.0)))
    pieces, labels = detect_kinds(df)
    assert [p.kind for p in pieces] == ["orbit"]
    assert len(split_orbits(df, pieces)) == 1
    sc = score_kinds(labels, df["mission_kind"].to_numpy(), 1 / RATE)
    assert sc["orbit"].precision >= 0.95 and sc["orbit"].recall >= 0.95
