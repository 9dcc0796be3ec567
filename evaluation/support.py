"""In support and out of support side by side (the robustness report's section; issue 21).

The randomisation file's support contains the JSBSim full test domain by construction (the
propeller fraction is uniform over [0, 1], which holds the full level's f = 1), so the
nominal and neighbour test sets lie inside the randomised training distribution. The
out-of-support test set flies one airframe beyond every parameter's support
(`wind_factory.randomise.support`, built from the file itself). On each set, side by side:
the two CNNs (randomised- and nominal-trained) and the model inversion on the *nominal*
in-house model (the full level's thrust law, throttle measured: what a user with the
nominal model can do), noise-free and under the ``typical`` sensor profile (one seeded
draw per set, the same noisy rows for every method). Where the nominal model is right the
inversion and a good network should tie under noise; the randomised CNN's worth is where
the model is wrong.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import polars as pl

WIND = ("wind_n_mps", "wind_e_mps", "wind_d_mps")
#: the test sets of the section and whether they lie in the randomisation's support
SETS = {"jsbsim_full": True, "neighbour": True, "out_of_support": False}
NOISES = ("none", "typical")
NOISE_SEED = 21


@dataclass
class SupportScore:
    test: str
    in_support: bool
    method: str          # 'cnn randomised', 'cnn nominal', 'model inversion (nominal model)'
    inputs: str | None   # the CNN's input set (None for the inversion)
    noise: str           # 'none' or 'typical'
    n: int
    scored: int          # rows with a finite estimate (the inversion may not converge)
    rmse_mps: dict


def _rmse(y: np.ndarray, p: np.ndarray) -> dict:
    e = p - y
    out = {c: float(np.sqrt(np.mean(e[:, k] ** 2))) for k, c in enumerate(("north", "east", "down"))}
    out["all"] = float(np.sqrt(np.mean(e ** 2)))
    return out


def support_scores(frames: dict[str, pl.DataFrame],
                   predictors: dict[tuple[str, str], Callable]) -> list[SupportScore]:
    """``frames``: test set -> converged rows (only `SETS` present are scored);
    ``predictors``: (model, inputs) -> function of a frame returning (N, 3) NED wind."""
    from wind_factory.estimation.inversion import airframe_for_rows, model_inversion
    from wind_factory.sensors import apply_noise

    out = []
    for test, inside in SETS.items():
        frame = frames.get(test)
        if frame is None:
            continue
        y, n = frame.select(list(WIND)).to_numpy(), frame.height
        nominal = airframe_for_rows(frame.get_column("aircraft")[0], frame)
        for noise in NOISES:
            rows = frame if noise == "none" else apply_noise(frame, noise, NOISE_SEED)
            for (model, inputs), predict in predictors.items():
                p = predict(rows)
                out.append(SupportScore(test, inside, f"cnn {model}", inputs, noise, n, n, _rmse(y, p)))
            r = model_inversion(rows, "typical", airframe=nominal)
            ok = r.converged & np.all(np.isfinite(r.wind), axis=1)
            out.append(SupportScore(test, inside, "model inversion (nominal model)", None, noise, n,
                                    int(ok.sum()), _rmse(y[ok], r.wind[ok])))
    return out


def markdown(scores: list[SupportScore], fmt: Callable[[float], str]) -> list[str]:
    if not scores:
        return []
    lines = ["## In support and out of support", "",
             "RMSE [m/s]; in support: inside the randomisation file's support (the JSBSim full "
             "nominal and neighbour airframes), out of support: every parameter past its support's upper "
             "edge by half its width (`wind_factory/randomise/support.py`). Model inversion on the "
             "nominal in-house model (full-level thrust law, throttle measured).", "",
             "| test set | in support | method | inputs | noise | scored | north | east | down | all |",
             "|---" * 10 + "|"]
    for s in scores:
        r = s.rmse_mps
        cells = " | ".join(fmt(r[c]) for c in ("north", "east", "down", "all"))
        lines.append(f"| {s.test} | {'yes' if s.in_support else 'no'} | {s.method} | {s.inputs or '-'} | "
                     f"{s.noise} | {s.scored}/{s.n} | {cells} |")
    return lines + [""]
