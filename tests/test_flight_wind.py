"""The whole flight's wind from its pieces (issue 20 item 5), on hand-made pieces whose mean,
spread and direction are known by construction."""

import math

import numpy as np
import polars as pl
import pytest

from evaluation.flight_wind import flight_winds, markdown, pieces_figure


def pieces(kind=True):
    n = np.array([4.0, 5.0, 6.0])
    cols = {"flight_id": [0, 0, 0], "t_start_s": [0.0, 30.0, 60.0], "t_end_s": [30.0, 60.0, 90.0],
            "wind_n_mps_a": n, "wind_e_mps_a": [0.0, 0.0, 0.0], "wind_d_mps_a": [0.1, 0.2, 0.3],
            "wind_n_mps_b": [0.0, 0.0, math.nan], "wind_e_mps_b": [5.0, 5.0, 5.0],
            "wind_d_mps_b": [math.nan] * 3,
            "airspeed_scale_b": [1.2, 1.3, math.nan]}
    if kind:
        cols["kind"] = ["straight", "orbit", "orbit"]
    return pl.DataFrame(cols)


def test_mean_spread_direction_and_airspeed_scale():
    """Method a: north 4, 5, 6 -> mean 5, sample sd 1, standard error 1/sqrt(3); blowing toward
    north, so from 180 deg. Method b: a NaN piece is left out (2 pieces), blowing toward east
    (from 270 deg), no vertical estimate (NaN), its airspeed scale the mean of 1.2 and 1.3 with
    sd 0.0707. A wrong sign of the 'from' direction would give 0 and 90 deg."""
    w = {x.method: x for x in flight_winds(pieces())}
    a, b = w["a"], w["b"]
    assert a.pieces == 3 and a.wind_mps["north"] == pytest.approx(5.0)
    assert a.spread_mps["north"] == pytest.approx(1.0)
    assert a.standard_error_mps["north"] == pytest.approx(1 / math.sqrt(3))
    assert a.wind_mps["down"] == pytest.approx(0.2) and a.from_deg == pytest.approx(180.0)
    assert a.airspeed_scale is None
    assert b.pieces == 2 and b.from_deg == pytest.approx(270.0) and b.speed_mps == pytest.approx(5.0)
    assert math.isnan(b.wind_mps["down"])
    assert b.airspeed_scale == pytest.approx(1.25)
    assert b.airspeed_scale_spread == pytest.approx(0.05 * math.sqrt(2))
    md = markdown(list(w.values()))
    assert "| 0 | a | 3 | 5.00 +- 1.00 |" in md and "1.250 +- 0.071" in md


@pytest.mark.parametrize("kind", [True, False])
def test_the_pieces_figure_is_written_with_or_without_kinds(tmp_path, kind):
    pieces_figure(tmp_path / "p.png", pieces(kind), 0)
    assert (tmp_path / "p.png").stat().st_size > 10_000
