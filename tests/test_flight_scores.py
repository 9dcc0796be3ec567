"""The flight report's scores (evaluation/flight_report.py): both truths, the total wind
first; per-piece methods and filters carrying the flight's history marked apart; the
mean-wind oracle's error; goals that compare two methods can fail by any margin."""

import numpy as np
import polars as pl
import pytest

from evaluation.flight_report import Report, carries_history, goals, markdown, scores

COMPONENTS = ("n", "e", "d")


def pieces(errors: dict[str, np.ndarray], turbulence: np.ndarray, steady: np.ndarray) -> pl.DataFrame:
    """Pieces whose estimates are the steady wind plus the given errors [P, 3] per method."""
    cols = {"flight_id": np.arange(len(steady)) // 2}
    for i, c in enumerate(COMPONENTS):
        cols[f"true_wind_steady_{c}_mps"] = steady[:, i]
        cols[f"true_wind_{c}_mps"] = steady[:, i] + turbulence[:, i]
        for m, e in errors.items():
            cols[f"wind_{c}_mps_{m}"] = steady[:, i] + e[:, i]
    return pl.DataFrame(cols)


@pytest.fixture
def seg():
    g = np.random.default_rng(3)
    P = 40
    steady = g.uniform(-6, 6, (P, 3))
    turb = 0.5 * g.standard_normal((P, 3))
    errs = {"wind_triangle": turb + 0.3 * g.standard_normal((P, 3)),
            "windowed_cnn": turb + 0.2 * g.standard_normal((P, 3)),
            "ekf_ardupilot": 0.1 * g.standard_normal((P, 3)) * np.array([1, 1, np.nan])}   # no down
    return pieces(errs, turb, steady), errs, turb


def test_scores_against_both_truths_total_first(seg):
    """RMSEs against an independent computation (numpy on the error arrays the pieces were
    built from), the total wind's scores listed before the steady wind's."""
    df, errs, turb = seg
    sc, oracle = scores(df)
    assert [s.truth for s in sc][:3] == ["true_wind"] * 3 and sc[-1].truth == "true_wind_steady"
    for s in sc:
        e = errs[s.method] - (turb if s.truth == "true_wind" else 0.0)
        if s.method == "ekf_ardupilot":     # horizontal-only: down scored as an estimate of 0 m/s
            e = e.copy()
            e[:, 2] = -df[f"{s.truth}_d_mps"].to_numpy()
        rm = np.sqrt(np.mean(e ** 2, axis=0))
        assert [s.rmse_mps[k] for k in ("north", "east", "down")] == pytest.approx(rm, rel=1e-12)
    assert [oracle[k] for k in ("north", "east", "down")] == pytest.approx(np.sqrt(np.mean(turb ** 2, 0)))


def test_history_is_marked(seg):
    df, _, _ = seg
    sc, oracle = scores(df)
    hist = {s.method: s.history for s in sc}
    assert hist == {"wind_triangle": False, "windowed_cnn": False, "ekf_ardupilot": True}
    assert carries_history("windowed_cnn+flight") and not carries_history("trim_cnn")
    rep = Report(info={"log": "x", "flights": 20, "pieces": 40, "segment_s": 30, "noise": "typical",
                       "noise_seed": 0, "models": []}, methods=list(hist), scores=sc,
                 mean_wind_oracle_rmse_mps=oracle)
    md = markdown(rep)
    assert md.index("mean total wind") < md.index("against the steady wind")
    assert "| ekf_ardupilot | flight history |" in md and "| windowed_cnn | the piece |" in md
    assert "mean-wind oracle" in md and "floor" not in md


def test_goals_fail_by_any_margin(seg):
    """A windowed CNN worse than the triangle by 0.1 mm/s on north misses that goal (the old
    1 mm/s tolerance passed it); one better by as little meets it."""
    df, errs, turb = seg
    tri = errs["wind_triangle"]
    for delta, met in ((1e-4, False), (-1e-4, True)):
        scale = 1 + delta / np.sqrt(np.mean(tri[:, 0] ** 2))
        cnn = tri.copy()
        cnn[:, 0] *= scale
        sc, oracle = scores(pieces({"wind_triangle": tri, "windowed_cnn": cnn}, turb,
                                   df.select([f"true_wind_steady_{c}_mps" for c in COMPONENTS]).to_numpy()))
        g = {x.name: x for x in goals(Report({}, [], sc, oracle))}
        assert g["windowed CNN <= wind triangle, north"].met is met
        assert g["windowed CNN <= wind triangle, east"].met is True      # equal: <= holds
