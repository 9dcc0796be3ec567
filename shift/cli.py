"""``wf-domain-shift`` / ``python scripts/domain_shift.py``: how different are two trim
datasets, and what does the difference cost the wind CNN?

``wf-domain-shift --a PATH --b PATH [--model RUN] [--out reports/NAME] [--epochs N] [--seed S]
[--unpaired] [--skip-training] [--fail-if-shifted] [--fail-if-auc-above X]
[--fail-if-rmse-ratio-above Y]``

By default A and B are *paired*: built from the same specs by two sources (typically the
in-house model at the paper level and JSBSim at full fidelity); the command refuses (exit 2)
when their metadata or spec columns differ. ``--unpaired`` compares datasets of different
specs (e.g. two seeds) and skips everything that needs pairs. All on the CNN's 8 inputs,
over rows whose trim converged with finite inputs and outputs:

1. paired differences (`shift.paired`) and the specs only one source trimmed
   (`shift.convergence`);
2. distribution shift (`shift.distribution`): KS per input, a domain classifier's AUC;
3. what it costs (`shift.cost`, unless ``--skip-training``): the CNN trained on A and on B,
   the 2 x 2 RMSE table, and (paired) what each input closes of the gap;
4. the verdict (`shift.verdict`): a test counts when it is significant and its effect
   reaches a documented minimum.

Gates for CI: ``--fail-if-shifted`` (the verdict), ``--fail-if-auc-above X`` (the headline
classifier's mean fold AUC) and ``--fail-if-rmse-ratio-above Y`` (RMSE of the A-trained
model on B's test split / on A's) exit 1 with one line on stderr. Writes ``report.json``,
``report.md`` and PNG figures into ``--out`` (default ``reports/<A stem>_vs_<B stem>``).
Exit codes: 0 done (no gate failed), 1 a gate failed, 2 bad input (one line on stderr).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from wind_factory.cliargs import Parser, command, nonnegative_int, positive_float, positive_int, probability
from wind_factory.errors import InputError

from .convergence import convergence_disagreement
from .cost import shift_cost
from .distribution import DEFAULT_CV_FOLDS, DEFAULT_MAX_ROWS, distribution_shift
from .figures import write_figures
from .markdown import markdown_report, verdict_lines
from .paired import DEFAULT_MIN_EFFECT_SIGMA, paired_differences
from .report import Gate, Report, report_json
from .sources import (
    FEATURES,
    META_SPEC_KEYS,
    ShiftInputError,
    SourceInfo,
    check_same_specs,
    load_source,
    one_line,
)
from .verdict import DEFAULT_ALPHA, MIN_AUC, MIN_COST_RATIO, MIN_KS_D, Thresholds, flags

__all__ = ["run", "main", "build_parser", "options_from_args", "ShiftOptions", "Gates", "PROG"]

PROG = "wf-domain-shift"


@dataclass(frozen=True)
class Gates:
    """The CI gates (exit 1 when one fails): the verdict, the headline classifier's AUC, the
    RMSE ratio (A-trained model on B's test split / on A's); None: not gated."""
    fail_if_shifted: bool = False
    auc_above: float | None = None
    rmse_ratio_above: float | None = None


@dataclass(frozen=True)
class ShiftOptions:
    """Everything of a check but its two datasets (`run`); the CLI's options."""
    out: str | Path | None = None          # report folder (None: reports/<A stem>_vs_<B stem>)
    paired: bool = True
    skip_training: bool = False
    epochs: int | None = None               # None: cnn.train's default, or the model run's
    seed: int = 0
    model_run: str | Path | None = None     # an existing A-trained run or model file
    thresholds: Thresholds = field(default_factory=Thresholds)
    folds: int = DEFAULT_CV_FOLDS
    max_rows: int = DEFAULT_MAX_ROWS
    figures: bool = True
    outputs: str | None = None              # CNN output layout (None: the default, or the run's)
    progress: bool = False
    threads: int = 1
    gates: Gates = field(default_factory=Gates)


def _gates(rep: Report, gates: Gates) -> dict[str, Gate]:
    out: dict[str, Gate] = {}
    auc_above, ratio_above = gates.auc_above, gates.rmse_ratio_above
    if auc_above is not None:
        v = rep.distribution.classifier.auc
        out["auc"] = Gate("--fail-if-auc-above", "domain AUC", auc_above, v, bool(v > auc_above))
    if ratio_above is not None:
        v = rep.cost.gate_ratio
        out["rmse_ratio"] = Gate("--fail-if-rmse-ratio-above", "RMSE ratio (A-model on B / on A)",
                                 ratio_above, v, bool(not (v <= ratio_above)))
    if gates.fail_if_shifted:
        s = rep.flags.shift_detected
        out["shifted"] = Gate("--fail-if-shifted", "verdict", None, s, s)
    return out


def _load_sources(a_path, b_path, opt: ShiftOptions) -> tuple[object, object, list[str]]:
    """The two datasets (`load_source`), and the notes on how they are compared."""
    if opt.skip_training and opt.gates.rmse_ratio_above is not None:
        raise ShiftInputError("--fail-if-rmse-ratio-above needs the training step (drop --skip-training)")
    a, b = load_source(a_path, "A"), load_source(b_path, "B")
    if a.name == b.name:
        a.name, b.name = f"{a.name} [A]", f"{b.name} [B]"
    notes: list[str] = []
    if opt.paired:
        notes += check_same_specs(a, b)
    elif a.meta and b.meta and all(a.meta.get(k) == b.meta.get(k) for k in META_SPEC_KEYS):
        notes.append("--unpaired on datasets with the same specs: a spec may appear in both "
                     "sources' rows (drop --unpaired for the paired checks)")
    if opt.model_run is not None and opt.skip_training:
        notes.append("--model is not used with --skip-training")
    return a, b, notes


def _out_dir(opt: ShiftOptions, a, b) -> Path:
    """The report folder, created."""
    out = Path(opt.out) if opt.out is not None else Path("reports") / f"{a.path.stem}_vs_{b.path.stem}"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ShiftInputError(f"--out: cannot create {out}: {e.strerror}") from None
    return out


def _sections(rep: Report, a, b, opt: ShiftOptions, out: Path):
    """Steps 1-3 into ``rep`` (paired differences, distribution shift, cost); returns the
    distribution's marginals and the paired outliers' ids for the figures."""
    th = opt.thresholds
    oids = None
    if opt.paired:
        t = time.perf_counter()
        rep.paired_differences, oids = paired_differences(a, b, alpha=th.alpha, min_effect=th.paired_sigma)
        rep.convergence = convergence_disagreement(a, b)
        rep.timing["paired_s"] = time.perf_counter() - t
    t = time.perf_counter()
    rep.distribution, marg = distribution_shift(a, b, paired=opt.paired, seed=opt.seed, alpha=th.alpha,
                                                folds=opt.folds, max_rows=opt.max_rows, threads=opt.threads)
    rep.timing["distribution_s"] = time.perf_counter() - t
    if not opt.skip_training:
        t = time.perf_counter()
        rep.cost = shift_cost(a, b, paired=opt.paired, seed=opt.seed, epochs=opt.epochs, outlier_ids=oids,
                              model_run=Path(opt.model_run) if opt.model_run is not None else None,
                              out_dir=out, progress=opt.progress, threads=opt.threads, outputs=opt.outputs)
        rep.timing["cost_s"] = time.perf_counter() - t
    return marg, oids


def run(a_path: str | Path, b_path: str | Path, options: ShiftOptions | None = None) -> tuple[Report, Path]:
    """The whole check; writes report.json / report.md / figures into the options' ``out``
    and returns the report and that folder. Raises ShiftInputError for bad input."""
    opt = ShiftOptions() if options is None else options
    t0 = time.perf_counter()
    a, b, notes = _load_sources(a_path, b_path, opt)
    out = _out_dir(opt, a, b)
    rep = Report(tool=PROG, paired=opt.paired, seed=opt.seed,
                 created_utc=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                 sources={s.key: SourceInfo.of(s) for s in (a, b)}, features=list(FEATURES), notes=notes)
    marg, oids = _sections(rep, a, b, opt, out)
    # step 4: the verdict and the gates
    rep.flags = flags(rep.distribution, rep.paired_differences, rep.cost, opt.thresholds)
    rep.gates = _gates(rep, opt.gates)
    rep.verdict = verdict_lines(rep)
    rep.figures = write_figures(rep, out, a, b, marg, oids) if opt.figures else []
    rep.timing["total_s"] = time.perf_counter() - t0
    (out / "report.json").write_text(report_json(rep))
    (out / "report.md").write_text(markdown_report(rep) + "\n")
    return rep, out


def _add_inputs(p: argparse.ArgumentParser) -> None:
    """The datasets, the model, the report folder and the training."""
    p.add_argument("--a", required=True, type=Path, metavar="PATH", help="dataset A (the training source)")
    p.add_argument("--b", required=True, type=Path, metavar="PATH", help="dataset B (the target source)")
    p.add_argument("--model", type=Path, default=None, metavar="RUN",
                   help="an existing run folder (model.onnx/model.pt, split.json, metrics.json) or model "
                        "file to use as the A-trained model (default: train one here)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="report folder (default reports/<A stem>_vs_<B stem>)")
    p.add_argument("--epochs", type=positive_int, default=None, metavar="N",
                   help="training epochs (default 100, or the --model run's)")
    p.add_argument("--seed", type=nonnegative_int, default=0, metavar="S",
                   help="seed of the split, training, halves, cross-validation and bootstrap (default 0)")
    p.add_argument("--outputs", choices=("joint", "per-component"), default=None,
                   help="CNN output layout (default: cnn.train's default, or the --model run's)")
    p.add_argument("--unpaired", action="store_true",
                   help="the datasets have different specs (e.g. two seeds): skip the spec check and "
                        "the paired differences / attribution")
    p.add_argument("--skip-training", action="store_true", help="statistics only, no CNN training")


def _add_gates(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("gates (exit 1 when one fails)")
    g.add_argument("--fail-if-shifted", action="store_true",
                   help="exit 1 if the verdict is a shift (a significant test with at least the minimum "
                        "effect)")
    g.add_argument("--fail-if-auc-above", type=probability, default=None, metavar="X",
                   help="exit 1 if the domain classifier's AUC exceeds X")
    g.add_argument("--fail-if-rmse-ratio-above", type=positive_float, default=None, metavar="Y",
                   help="exit 1 if RMSE(A-model on B) / RMSE(A-model on A), all components, exceeds Y")


def _add_verdict(p: argparse.ArgumentParser) -> None:
    v = p.add_argument_group("verdict (significance and minimum effects; reasoning in shift/verdict.py)")
    v.add_argument("--alpha", type=probability, default=DEFAULT_ALPHA,
                   help="significance level of the verdict, split evenly over its criteria (Bonferroni), "
                        f"and of each section's own tests (default {DEFAULT_ALPHA})")
    v.add_argument("--min-effect", type=positive_float, default=DEFAULT_MIN_EFFECT_SIGMA, metavar="SIGMAS",
                   help="paired mode: an input counts as shifted when its paired difference is "
                        "significant (Wilcoxon, Bonferroni) and its bulk rms is at least this many "
                        f"standard deviations of the input in A (default {DEFAULT_MIN_EFFECT_SIGMA})")
    v.add_argument("--min-ks-d", type=probability, default=MIN_KS_D, metavar="D",
                   help="a significant KS test counts when its statistic D is at least this "
                        f"(default {MIN_KS_D})")
    v.add_argument("--min-auc", type=probability, default=MIN_AUC, metavar="AUC",
                   help="a significant domain classifier counts when its AUC is at least this "
                        f"(default {MIN_AUC})")
    v.add_argument("--min-cost-ratio", type=positive_float, default=MIN_COST_RATIO, metavar="R",
                   help="a significant RMSE ratio (A-model on B / on A) counts when it is at least this "
                        f"(default {MIN_COST_RATIO})")


def _add_compute(p: argparse.ArgumentParser) -> None:
    """Cross-validation, rows, threads, figures, progress."""
    p.add_argument("--cv-folds", type=positive_int, default=DEFAULT_CV_FOLDS, metavar="K",
                   help=f"cross-validation folds of the domain classifier (default {DEFAULT_CV_FOLDS})")
    p.add_argument("--max-rows", type=positive_int, default=DEFAULT_MAX_ROWS, metavar="N",
                   help=f"rows per source for the KS tests and classifier (default {DEFAULT_MAX_ROWS})")
    p.add_argument("--threads", type=positive_int, default=1, metavar="N",
                   help="torch and scikit-learn threads (default 1)")
    p.add_argument("--no-figures", action="store_true", help="no PNG figures")
    p.add_argument("--progress", action="store_true", help="training progress bars")


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog=PROG, description=(
        "Compare two trim datasets (by default paired: the same specs from two sources, e.g. "
        "the in-house model and JSBSim at full fidelity): paired differences, distribution "
        "shift of the CNN's 8 inputs (KS, domain classifier AUC), and what the shift costs "
        "the wind CNN in m/s. A test counts toward the verdict when it is significant and its "
        "effect reaches the --min-* floor."),
        epilog="Exit codes: 0 done, 1 a --fail-if-* gate failed, 2 bad input.")
    _add_inputs(p)
    _add_gates(p)
    _add_verdict(p)
    _add_compute(p)
    return p


def options_from_args(args: argparse.Namespace) -> ShiftOptions:
    """The `ShiftOptions` of parsed command-line arguments."""
    th = Thresholds(alpha=args.alpha, paired_sigma=args.min_effect, ks_d=args.min_ks_d, auc=args.min_auc,
                    cost_ratio=args.min_cost_ratio)
    gates = Gates(fail_if_shifted=args.fail_if_shifted, auc_above=args.fail_if_auc_above,
                  rmse_ratio_above=args.fail_if_rmse_ratio_above)
    return ShiftOptions(out=args.out, paired=not args.unpaired, skip_training=args.skip_training,
                        epochs=args.epochs, seed=args.seed, model_run=args.model, thresholds=th,
                        folds=args.cv_folds, max_rows=args.max_rows, figures=not args.no_figures,
                        outputs=args.outputs, progress=args.progress, threads=args.threads, gates=gates)


def _gate_failure(name: str, g: Gate, blamed: str | None) -> str:
    if name == "shifted":
        return f"verdict SHIFT DETECTED, most to blame {blamed} ({g.option})"
    return f"{g.what} {g.value:.4f} > {g.threshold} ({g.option})"


@command(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0) if not isinstance(e.code, str) else 2
    try:
        rep, out = run(args.a, args.b, options_from_args(args))
    except InputError as e:
        sys.stderr.write(f"{PROG}: error: {one_line(e)}\n")
        return 2
    for n in rep.notes:
        print(f"{PROG}: note: {n}", file=sys.stderr)
    for line in rep.verdict:
        print(line)
    print(f"{PROG}: wrote {out}/ (report.json, report.md"
          + (f", {len(rep.figures)} figures" if rep.figures else "") + ")")
    failed = [(k, g) for k, g in rep.gates.items() if g.failed]
    if failed:
        sys.stderr.write(f"{PROG}: shift too large: " + "; ".join(
            _gate_failure(k, g, rep.flags.blamed) for k, g in failed) + "\n")
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
