"""The robustness report (issue 13): what airframe randomisation costs in-domain and buys
across models.

    wf-robustness --train-randomised R.parquet --train-nominal N.parquet \\
        --jsbsim-full J.parquet --held-out H.parquet --neighbour B.parquet \\
        [--out-of-support O.parquet] [--inputs paper autopilot] [--epochs 100] [--seed 0] \\
        [--results results/robustness.json] [--strict] --out reports/robustness

For each input set (`cnn.inputs`: ``paper`` and ``autopilot``) two CNNs are trained the
same way (`cnn.train.run`, Table-2 network, split by ``sample_id``, no noise): one on the
randomised in-house data (``build_dataset --randomise``), one on the nominal in-house data
beside it. Each is scored, per component (north, east, down, all pooled), on

- ``in_domain``: its own test split (disjoint by sample from what it was trained on);
- ``jsbsim_full``: JSBSim at the full level, nominal airframe (another seed: disjoint);
- ``held_out``: held-out randomised in-house draws (another seed: other samples and other
  airframes);
- ``neighbour``: a neighbour airframe on JSBSim full (Maraal +15 % mass, CG moved);
- ``out_of_support`` (optional): an airframe beyond the randomisation's support on JSBSim
  full (`wind_factory.randomise.support`: every parameter past its support's upper edge by
  half its width, clipped to its physical range; ``aircraft/maraal/out_of_support.toml``),
  reported beside the in-support sets with the model inversion on the nominal model, with
  and without sensor noise (`evaluation.support`).

Nothing is tuned on any of these (the epochs, network and split are `cnn.train`'s defaults;
the training data's own validation split picks the best epoch). Then:

- the goals: randomised-trained on JSBSim full RMSE(all) <= 0.5 m/s and <= 1.5 x its own
  in-domain RMSE; its in-domain RMSE <= 2 x the nominal-trained one's; met or missed with
  the numbers;
- the per-parameter sensitivity table on the held-out randomised draws: for each drawn
  parameter, each model's RMSE(all) over the rows whose value is in the parameter's lowest
  and highest third, their ratio, and the Spearman rank correlation of the per-row squared
  error with the value (the parameters are drawn independently, so each row of the table is
  that parameter's marginal effect);
- the model inversion (`wind_factory.estimation.inversion`) on the JSBSim full rows: with the
  paper level's thrust law (throttle left out, today's behaviour) and with the thrust
  family's full-level member (throttle used).

Writes ``report.json`` (`RobustnessReport` as a dict) and ``report.md``; the runs under
``OUT/runs/``. ``--skip-training`` reuses runs already there. ``--results`` also writes the
small result file (`results_dict`: datasets, scores, goals, the support section, the
inversion) for ``results/``; ``--strict`` exits 1 when a goal is missed.
"""
from __future__ import annotations

import json
import math
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import polars as pl

from cnn.columns import COMPONENTS
from wind_factory.cliargs import Parser, command
from wind_factory.dataset import PARAM_PREFIX, read_metadata
from wind_factory.errors import InputError
from wind_factory.fileio import atomic_write_text, read_toml

PROG = "wf-robustness"
WIND = ("wind_n_mps", "wind_e_mps", "wind_d_mps")
TESTS = ("jsbsim_full", "held_out", "neighbour")
MODELS = ("randomised", "nominal")
GOAL_RMSE_MPS = 0.5
GOAL_RATIO_TO_IN_DOMAIN = 1.5
GOAL_IN_DOMAIN_COST = 2.0


class RobustnessError(InputError):
    """Bad input (one line)."""


@dataclass
class DataInfo:
    role: str
    path: str
    rows: int
    converged: int
    backend: str
    fidelity: str
    seed: int | None
    randomise_sha256: str | None
    randomise_description: str | None


@dataclass
class Run:
    model: str              # 'randomised' or 'nominal': what it was trained on
    inputs: str
    path: str
    n_train: int
    n_val: int
    n_test: int
    epochs: int
    best_epoch: dict
    train_s: float


@dataclass
class Score:
    model: str
    inputs: str
    test: str               # 'in_domain' or one of TESTS
    n: int
    rmse_mps: dict


@dataclass
class Goal:
    inputs: str
    goal: str
    value: float
    target: float
    met: bool


@dataclass
class Sensitivity:
    parameter: str
    model: str
    inputs: str
    low_third: tuple[float, float]      # parameter range of the rows
    high_third: tuple[float, float]
    rmse_low_mps: float
    rmse_high_mps: float
    ratio_high_to_low: float
    spearman_sq_error: float


@dataclass
class InversionScore:
    test: str
    thrust_law: str          # 'paper (T = throttle T_max)' or 'full (propeller)'
    uses_throttle: bool
    n: int
    converged: int
    rmse_mps: dict


@dataclass
class RobustnessReport:
    datasets: list[DataInfo]
    runs: list[Run]
    scores: list[Score]
    goals: list[Goal]
    sensitivity: list[Sensitivity]
    inversion: list[InversionScore]
    notes: list[str] = field(default_factory=list)
    support: list = field(default_factory=list)     # `evaluation.support.SupportScore`s

    def score(self, model: str, inputs: str, test: str) -> Score:
        return next(s for s in self.scores if (s.model, s.inputs, s.test) == (model, inputs, test))


def rmse(y: np.ndarray, p: np.ndarray) -> dict:
    e = p - y
    out = {c: float(np.sqrt(np.mean(e[:, k] ** 2))) for k, c in enumerate(COMPONENTS)}
    out["all"] = float(np.sqrt(np.mean(e ** 2)))
    return out


def _converged(path: str) -> pl.DataFrame:
    df = pl.read_parquet(path)
    return df.filter(pl.col("converged"))


def _info(role: str, path: str) -> DataInfo:
    p = Path(path)
    if not p.is_file():
        raise RobustnessError(f"--{role.replace('_', '-')}: no such file {p}")
    try:
        meta = read_metadata(p)
        df = pl.read_parquet(p, columns=["converged", "backend", "fidelity"])
    except Exception as e:  # noqa: BLE001 - one line for any unreadable file
        raise RobustnessError(f"--{role.replace('_', '-')}: cannot read {p}: "
                              f"{str(e).splitlines()[0]}") from None
    rnd = meta.get("randomise") or {}
    return DataInfo(role=role, path=str(p), rows=df.height, converged=int(df["converged"].sum()),
                    backend=",".join(sorted(set(df["backend"].to_list()))),
                    fidelity=",".join(sorted(set(df["fidelity"].to_list()))), seed=meta.get("seed"),
                    randomise_sha256=rnd.get("sha256"),
                    randomise_description=_description(rnd.get("contents")))


def _description(text: str | None) -> str | None:
    if not text:
        return None
    try:
        return read_toml(text=text, error=InputError, where="randomise contents").get("description")
    except InputError:
        return None


def _train(model: str, inputs: str, data: str, out: Path, epochs: int, seed: int, skip: bool) -> Run:
    from cnn.train import TrainConfig
    from cnn.train import run as train_run

    run_dir = out / "runs" / f"{model}_{inputs}"
    if skip and (run_dir / "metrics.json").is_file() and (run_dir / "model.onnx").is_file():
        m = json.loads((run_dir / "metrics.json").read_text())
    else:
        m = train_run(TrainConfig(data=data, out=str(run_dir), epochs=epochs, seed=seed, inputs=inputs,
                                  figures=False, progress=False))
    return Run(model=model, inputs=inputs, path=str(run_dir), n_train=m["n_train"], n_val=m["n_val"],
               n_test=m["n_test"], epochs=m["train"]["epochs"], best_epoch=m["best_epoch"],
               train_s=m["timing"]["train_s"])


def _predict(run: Run, frame: pl.DataFrame) -> np.ndarray:
    from cnn.export import load_exported

    model = load_exported(Path(run.path) / "model.onnx")
    x = frame.select([pl.col(c).cast(pl.Float64) for c in model.input_columns]).to_numpy().astype(np.float32)
    return np.concatenate([model.predict(x[a:a + 65536]) for a in range(0, len(x), 65536)]).astype(float)


def _terciles(values: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    lo, hi = np.quantile(values, [1 / 3, 2 / 3])
    if not hi > lo:
        return None
    return values <= lo, values >= hi


def sensitivity_rows(frame: pl.DataFrame, sq_error: np.ndarray, model: str, inputs: str) -> list[Sensitivity]:
    """The per-parameter sensitivity of one model on one randomised set (module docstring)."""
    from scipy.stats import spearmanr

    out = []
    for c in [c for c in frame.columns if c.startswith(PARAM_PREFIX)]:
        v = frame.get_column(c).to_numpy()
        t = _terciles(v)
        if t is None:
            continue
        low, high = t
        r_lo, r_hi = float(np.sqrt(sq_error[low].mean())), float(np.sqrt(sq_error[high].mean()))
        rho = float(spearmanr(v, sq_error).statistic)
        out.append(Sensitivity(parameter=c[len(PARAM_PREFIX):], model=model, inputs=inputs,
                               low_third=(float(v[low].min()), float(v[low].max())),
                               high_third=(float(v[high].min()), float(v[high].max())),
                               rmse_low_mps=r_lo, rmse_high_mps=r_hi, ratio_high_to_low=r_hi / r_lo,
                               spearman_sq_error=rho))
    return out


def inversion_scores(frame: pl.DataFrame, test: str) -> list[InversionScore]:
    """The model inversion on noise-free rows with each thrust law of the family."""
    from wind_factory.estimation.inversion import airframe_for_rows, model_inversion
    from wind_factory.model.airframe import load_airframe

    name = frame.get_column("aircraft")[0]
    out = []
    y = frame.select(list(WIND)).to_numpy()
    for label, af in (("paper (T = throttle T_max)", load_airframe(name, fidelity="paper")),
                      ("full (propeller)", airframe_for_rows(name, frame))):
        r = model_inversion(frame, "typical", airframe=af)
        ok = r.converged & np.all(np.isfinite(r.wind), axis=1)
        out.append(InversionScore(test=test, thrust_law=label, uses_throttle="throttle" in r.columns,
                                  n=frame.height, converged=int(ok.sum()), rmse_mps=rmse(y[ok], r.wind[ok])))
    return out


def goals_for(rep: RobustnessReport, inputs: str) -> list[Goal]:
    ind = rep.score("randomised", inputs, "in_domain").rmse_mps["all"]
    full = rep.score("randomised", inputs, "jsbsim_full").rmse_mps["all"]
    nom = rep.score("nominal", inputs, "in_domain").rmse_mps["all"]
    return [Goal(inputs, "randomised-trained on JSBSim full: RMSE(all) [m/s]", full, GOAL_RMSE_MPS,
                 full <= GOAL_RMSE_MPS),
            Goal(inputs, "randomised-trained: JSBSim full / own in-domain RMSE", full / ind,
                 GOAL_RATIO_TO_IN_DOMAIN, full / ind <= GOAL_RATIO_TO_IN_DOMAIN),
            Goal(inputs, "in-domain cost: randomised / nominal-trained in-domain RMSE", ind / nom,
                 GOAL_IN_DOMAIN_COST, ind / nom <= GOAL_IN_DOMAIN_COST)]


def build_report(paths: dict[str, str], inputs: Sequence[str], out: Path, *, epochs: int, seed: int,
                 skip_training: bool = False) -> RobustnessReport:
    from .support import support_scores

    datasets = [_info(role, p) for role, p in paths.items()]
    tests = [*TESTS, *(["out_of_support"] if paths.get("out_of_support") else [])]
    frames = {t: _converged(paths[t]) for t in tests}
    runs, scores, sens, predictors = [], [], [], {}
    for iset in inputs:
        for model in MODELS:
            run = _train(model, iset, paths[f"train_{model}"], out, epochs, seed, skip_training)
            runs.append(run)
            m = json.loads((Path(run.path) / "metrics.json").read_text())
            scores.append(Score(model, iset, "in_domain", m["n_test"],
                                {k: float(v) for k, v in m["test"]["rmse_mps"].items()}))
            predictors[(model, iset)] = lambda f, run=run: _predict(run, f)
            for t in tests:
                f = frames[t]
                p = _predict(run, f)
                y = f.select(list(WIND)).to_numpy()
                scores.append(Score(model, iset, t, f.height, rmse(y, p)))
                if t == "held_out":
                    sens += sensitivity_rows(f, np.mean((p - y) ** 2, axis=1), model, iset)
    rep = RobustnessReport(datasets=datasets, runs=runs, scores=scores, goals=[], sensitivity=sens,
                           inversion=inversion_scores(frames["jsbsim_full"], "jsbsim_full"))
    for iset in inputs:
        rep.goals += goals_for(rep, iset)
    if "out_of_support" in frames:
        rep.support = support_scores(frames, predictors)
    rep.notes.append("Train and test disjoint: in_domain is each run's own test split (by sample_id); "
                     "the other test sets are other seeds (other samples, other airframe draws). "
                     "Nothing tuned on any test set (cnn.train defaults; best epoch on the training "
                     "data's validation split). Noise-free inputs, except the support section's "
                     "'typical' rows (the CNNs here are trained noise-free).")
    return rep


def _f(x: float) -> str:
    return "nan" if not math.isfinite(x) else (f"{x:.3f}" if abs(x) >= 0.01 else f"{x:.2e}")


def to_markdown(rep: RobustnessReport) -> str:
    lines = ["# Robustness to the airframe: randomised vs nominal training", ""]
    lines += ["| role | file | rows | converged | backend | fidelity | seed | randomisation |",
              "|---" * 8 + "|"]
    for d in rep.datasets:
        lines.append(f"| {d.role} | `{Path(d.path).name}` | {d.rows} | {d.converged} | {d.backend} | "
                     f"{d.fidelity} | {d.seed} | {d.randomise_description or '-'} |")
    lines += ["", "## RMSE per component [m/s]", "",
              "| inputs | trained on | tested on | n | north | east | down | all |", "|---" * 8 + "|"]
    for s in rep.scores:
        r = s.rmse_mps
        lines.append(f"| {s.inputs} | {s.model} | {s.test} | {s.n} | " +
                     " | ".join(_f(r[c]) for c in (*COMPONENTS, "all")) + " |")
    lines += ["", "## Goals", "", "| inputs | goal | value | target | |", "|---" * 5 + "|"]
    for g in rep.goals:
        lines.append(f"| {g.inputs} | {g.goal} | {_f(g.value)} | <= {g.target:g} | "
                     f"{'met' if g.met else 'MISSED'} |")
    lines += ["", "## Per-parameter sensitivity (held-out randomised draws)", "",
              "RMSE(all) of the rows whose parameter lies in its lowest / highest third, and the "
              "Spearman correlation of the per-row squared error with the value; sorted by the "
              "nominal-trained model's |log ratio| per input set.", ""]
    for iset in dict.fromkeys(s.inputs for s in rep.sensitivity):
        lines += [f"### {iset} inputs", "",
                  "| parameter | nominal-trained low / high third | ratio | rho "
                  "| randomised-trained low / high | ratio | rho |",
                  "|---" * 7 + "|"]
        nom = {s.parameter: s for s in rep.sensitivity if s.inputs == iset and s.model == "nominal"}
        rnd = {s.parameter: s for s in rep.sensitivity if s.inputs == iset and s.model == "randomised"}
        for p in sorted(nom, key=lambda k: -abs(math.log(nom[k].ratio_high_to_low))):
            a, b = nom[p], rnd.get(p)
            cell_b = (f"{_f(b.rmse_low_mps)} / {_f(b.rmse_high_mps)} | {b.ratio_high_to_low:.2f} | "
                      f"{b.spearman_sq_error:+.2f}") if b else "- | - | -"
            lines.append(f"| `{p}` | {_f(a.rmse_low_mps)} / {_f(a.rmse_high_mps)} | "
                         f"{a.ratio_high_to_low:.2f} | {a.spearman_sq_error:+.2f} | {cell_b} |")
        lines.append("")
    lines += ["## Model inversion on the JSBSim full rows (noise-free)", "",
              "| thrust law | throttle used | converged | north | east | down | all |", "|---" * 7 + "|"]
    for i in rep.inversion:
        r = i.rmse_mps
        lines.append(f"| {i.thrust_law} | {'yes' if i.uses_throttle else 'no'} | {i.converged}/{i.n} | " +
                     " | ".join(_f(r[c]) for c in (*COMPONENTS, "all")) + " |")
    from .support import markdown as support_markdown

    lines += ["", *support_markdown(rep.support, _f)]
    lines += ["", *[f"- {n}" for n in rep.notes], ""]
    return "\n".join(lines)


def results_dict(rep: RobustnessReport, command: str | None = None) -> dict:
    """The small result file: what README's robustness figures are checked against."""
    d = asdict(rep)
    keep = ("role", "rows", "converged", "backend", "fidelity", "seed", "randomise_description")
    return {"command": command, "datasets": [{k: x[k] for k in keep} for x in d["datasets"]],
            "epochs": sorted({r["epochs"] for r in d["runs"]}), "scores": d["scores"], "goals": d["goals"],
            "support": d["support"], "inversion": d["inversion"]}


def write_report(rep: RobustnessReport, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "report.json", json.dumps(asdict(rep), indent=2))
    atomic_write_text(out / "report.md", to_markdown(rep))


@command(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    from cnn.inputs import INPUT_SETS

    ap = Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    for role, what in (("train-randomised", "randomised in-house training data"),
                       ("train-nominal", "nominal in-house training data"),
                       ("jsbsim-full", "JSBSim full-level test data, nominal airframe"),
                       ("held-out", "held-out randomised in-house test data (another seed)"),
                       ("neighbour", "test data of a neighbour airframe (e.g. JSBSim full, "
                                     "--randomise aircraft/maraal/neighbour.toml)")):
        ap.add_argument(f"--{role}", required=True, metavar="PATH", help=what)
    ap.add_argument("--out-of-support", default=None, metavar="PATH",
                    help="test data of the out-of-support airframe (JSBSim full, --randomise "
                         "aircraft/maraal/out_of_support.toml); optional")
    ap.add_argument("--results", default=None, metavar="PATH", help="also write the small result file here")
    ap.add_argument("--strict", action="store_true", help="exit 1 when a goal is missed")
    ap.add_argument("--inputs", nargs="+", default=["paper", "autopilot"], choices=sorted(INPUT_SETS),
                    help="input sets (default: paper autopilot)")
    ap.add_argument("--epochs", type=int, default=100, help="training epochs (default 100, cnn.train's)")
    ap.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    ap.add_argument("--out", default="reports/robustness", help="output folder (default reports/robustness)")
    ap.add_argument("--skip-training", action="store_true", help="reuse the runs in OUT/runs when present")
    args = ap.parse_args(argv)
    if args.epochs <= 0:
        print(f"{PROG}: error: --epochs must be > 0", file=sys.stderr)
        return 2
    paths = {"train_randomised": args.train_randomised, "train_nominal": args.train_nominal,
             "jsbsim_full": args.jsbsim_full, "held_out": args.held_out, "neighbour": args.neighbour}
    if args.out_of_support:
        paths["out_of_support"] = args.out_of_support
    out = Path(args.out)
    try:
        for role, p in paths.items():
            _info(role, p)
        rep = build_report(paths, args.inputs, out, epochs=args.epochs, seed=args.seed,
                           skip_training=args.skip_training)
    except InputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    write_report(rep, out)
    if args.results:
        command = "python scripts/robustness.py " + " ".join(sys.argv[1:] if argv is None else argv)
        res = Path(args.results)
        res.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(res, json.dumps(results_dict(rep, command), indent=1) + "\n")
    print(to_markdown(rep))
    print(f"{PROG}: wrote {out / 'report.json'}, {out / 'report.md'}")
    missed = [g for g in rep.goals if not g.met]
    if args.strict and missed:
        print(f"{PROG}: {len(missed)} goal(s) missed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
