"""The report in words: the verdict lines the command prints, and ``report.md``."""
from __future__ import annotations

import math
from typing import Any

from cnn.columns import COMPONENTS

from .attribution import CANDIDATE_EFFECTS, COMPS, Attribution
from .convergence import ConvergenceDisagreement, Where
from .cost import Cost
from .distribution import DistributionShift, auc_label
from .paired import ColumnDiff, Drivers, PairedDifferences
from .report import Gate, Report
from .sources import FEATURES

__all__ = ["verdict_lines", "markdown_report"]



def _g(v: Any, fmt: str = ".4g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, fmt)


def _follows(dr: Drivers) -> str:
    return ", ".join(f"{n} ({'+' if dr.coef_per_sigma[n] >= 0 else '-'})" for n in dr.top)


def _explain(f: str, st: ColumnDiff | None, attr: Attribution | None) -> str:
    """One line on an input's paired difference: size, what it follows, what it costs."""
    if st is None:
        return "-"
    if st.max_abs == 0:
        return "identical"
    eff = st.bulk_rms_over_std_a if st.bulk_rms_over_std_a is not None else st.rms_over_std_a
    parts = [f"bulk rms {_g(eff, '.2g')} sigma_A"]
    if st.n_outliers:
        parts.append(f"{st.n_outliers} outlier pairs (max |d| {_g(st.max_abs, '.2g')})")
    dr = st.drivers
    if dr is not None and dr.r2 is not None and dr.top:
        parts.append(f"bulk follows {_follows(dr)}, R2 {dr.r2:.2f}")
    if attr is not None and not attr.per_feature[f].identical:
        parts.append(f"closes {attr.per_feature[f].closed_mps['all']:.3g} m/s of the gap")
    return "; ".join(parts)


# --------------------------------------------------------------------------- verdict lines

def _where_line(w: Where, lab: str) -> str | None:
    if not w.n or not w.most_concentrated_in:
        return None
    rk = sorted((v for v in w.ranges if w.ranges[v].ks_vs_all is not None),
                key=lambda v: -w.ranges[v].ks_vs_all)[:2]
    return f"  {lab}-trimmed specs differ most from all specs in " + "; ".join(
        f"{v} (median {w.ranges[v].median:.3g}, 5-95 % {w.ranges[v].p05:.3g}.."
        f"{w.ranges[v].p95:.3g}; all {w.ranges[v].all_min:.3g}.."
        f"{w.ranges[v].all_max:.3g}; KS {w.ranges[v].ks_vs_all:.2f})" for v in rk)


def _convergence_lines(cd: ConvergenceDisagreement) -> list[str]:
    lines = [f"trims: both {cd.both}/{cd.n_specs}, only A {cd.only_a} "
             f"({100 * cd.fraction_only_a:.1f} %), only B {cd.only_b} "
             f"({100 * cd.fraction_only_b:.1f} %), neither {cd.neither}"]
    for w, lab in ((cd.only_a_where, "only A"), (cd.only_b_where, "only B")):
        line = _where_line(w, lab)
        if line:
            lines.append(line)
    return lines


def _paired_lines(pdiff: PairedDifferences) -> list[str]:
    lines = []
    moved = [(f, s) for f, s in pdiff.features.items() if s.max_abs > 0]
    moved.sort(key=lambda t: -(t[1].bulk_rms_over_std_a or 0))
    if moved:
        lines.append("paired B - A (mean, bulk rms in sigma_A): " + ", ".join(
            f"{f} {s.mean:+.3g} ({_g(s.bulk_rms_over_std_a, '.2g')})" for f, s in moved[:4]))
    out_f = [(f, s) for f, s in pdiff.features.items() if s.n_outliers]
    if out_f:
        lines.append("  outlier pairs (another trim branch?): " + ", ".join(
            f"{f} {s.n_outliers} (bulk rms {_g(s.bulk.rms, '.2g')}, max |d| "
            f"{_g(s.max_abs, '.2g')})" for f, s in out_f))
    return lines


def _cost_lines(cost: Cost) -> list[str]:
    r = cost.rmse_mps
    t = cost.gate_ratio_test
    lines = [f"RMSE all [m/s]: A-model on A {r['A->A']['all']:.3f}, on B {r['A->B']['all']:.3f} "
             f"(ratio {cost.gate_ratio:.2f}, p = {t.pvalue:.2g}); B-model on B "
             f"{r['B->B']['all']:.3f}, on A {r['B->A']['all']:.3f} "
             f"(ratio {cost.ratio['B_model_A_over_B']['all']:.2f})"]
    at = cost.attribution
    if at and not at.attributable:
        lines.append(f"gap {at.gap_mps['all']:+.4f} m/s: below 1 % of the in-domain error, "
                     f"nothing to attribute")
    elif at:
        f = at.blamed
        pf = at.per_feature[f]
        lines.append(f"gap {at.gap_mps['all']:+.3f} m/s; setting {f} back to A's value closes "
                     f"{pf.closed_mps['all']:.3f} m/s ({100 * (pf.closed_fraction or 0):.0f} %)")
        wo = at.without_outlier_specs
        if wo:
            lines.append(f"  without the {wo.n_test_outlier_specs} outlier test specs: gap "
                         f"{wo.gap_mps['all']:+.3f} m/s, {f} closes {wo.closed_by_blamed_mps['all']:.3f}; "
                         f"on the outlier specs A-model RMSE on B "
                         f"{wo.rmse_a_model_on_b_outlier_specs['all']:.2f} m/s")
    return lines


def _verdict_line(rep: Report) -> str:
    fl, th = rep.flags, rep.flags.thresholds
    if not fl.shift_detected:
        small = "; ".join(fl.below_minimum_effect)
        return "verdict: no shift detected" + (f" (significant but below the minimum effect: {small})"
                                               if small else "")
    why = []
    if fl.paired_shift:
        why.append("paired differences in " + ", ".join(fl.paired_shifted_inputs))
    if fl.distribution_shift:
        clf = rep.distribution.classifier
        why.append(f"input distribution (domain AUC {fl.auc:.3f}, {fl.auc_label}, p = "
                   f"{clf.pvalue:.2g}; KS D >= {th.ks_d}: {', '.join(fl.ks_shifted_inputs) or 'none'})")
    if fl.cost_shift:
        why.append(f"CNN cost (RMSE ratio {rep.cost.gate_ratio:.2f} >= {th.cost_ratio}, "
                   f"p = {rep.cost.gate_ratio_test.pvalue:.2g})")
    blamed = fl.blamed or ("not identified (no paired attribution"
                           + (")" if rep.paired_differences is not None else "; unpaired data)"))
    return f"verdict: SHIFT DETECTED ({'; '.join(why)}); most to blame: {blamed}"


def verdict_lines(rep: Report) -> list[str]:
    a, b = rep.sources["A"], rep.sources["B"]
    lines = [f"A = {a.name} ({a.path}), B = {b.name} ({b.path}); "
             f"{'paired' if rep.paired else 'unpaired'}"]
    if rep.convergence:
        lines += _convergence_lines(rep.convergence)
    if rep.paired_differences and rep.paired_differences.features:
        lines += _paired_lines(rep.paired_differences)
    clf, ks = rep.distribution.classifier, rep.distribution.ks
    sig = ks.significant
    lines.append(f"domain classifier AUC {clf.auc:.3f} +- {clf.auc_std:.3f} "
                 f"({clf.headline}, {auc_label(clf.auc)}; p = {clf.pvalue:.2g} for the best of "
                 f"{len(clf.classifiers)}); blames "
                 f"{clf.blamed}; KS significant (Bonferroni, {ks.alpha}): "
                 f"{', '.join(f'{c} (D {ks.per_feature[c].statistic:.3f})' for c in sig) if sig else 'none'}")
    if rep.cost:
        lines += _cost_lines(rep.cost)
    lines.append(_verdict_line(rep))
    return lines


# --------------------------------------------------------------------------- report.md

def _paired_md(pdiff: PairedDifferences) -> list[str]:
    L = ["## 1. Paired differences B - A", "",
         f"Over the {pdiff.n_both} specs both sources trimmed. 'shifted': Wilcoxon signed-rank "
         f"p (Bonferroni x8) < {pdiff.alpha} and bulk rms >= {pdiff.min_effect_sigma} sigma_A. "
         "sigma_A = std of the input "
         "in A; 'follows' = the spec variables with the largest coefficients of a linear fit "
         "of the difference on the standardised spec variables (sign), with its R^2.", "",
         "Outliers: pairs with |d - median| > 10 robust sigma (1.4826 MAD) and > 1 % of sigma_A "
         "(typically another trim branch); 'bulk' statistics and the fit leave them out.", "",
         "| input | mean | std | max abs | p99 abs | p1 .. p99 | rms / sigma_A | outliers | "
         "bulk mean / rms | follows (R^2, bulk) | Wilcoxon p (Bonf.) | shifted |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for group in (pdiff.features, pdiff.other_states):
        if group is pdiff.other_states and group:
            L.append("| *other trim states* | | | | | | | | | | | |")
        for f, s in group.items():
            dr = s.drivers
            fol = "-" if dr is None or dr.r2 is None else f"{_follows(dr)} ({dr.r2:.2f})"
            bk = s.bulk_or_all
            L.append(f"| {f} | {_g(s.mean)} | {_g(s.std)} | {_g(s.max_abs)} | "
                     f"{_g(s.p99_abs)} | {_g(s.p01)} .. {_g(s.p99)} | "
                     f"{_g(s.rms_over_std_a, '.3g')} | {s.n_outliers} | "
                     f"{_g(bk.mean)} / {_g(bk.rms)} | {fol} | "
                     + (f"{_g(s.wilcoxon_pvalue_bonferroni, '.3g')} | {'yes' if s.shifted else 'no'} |"
                        if s.shifted is not None else "| |"))
    L.append("")
    worst = [(f, s) for f, s in pdiff.features.items() if s.n_outliers]
    for f, s in worst:
        L.append(f"- {f}: {s.n_outliers} outlier pairs; largest at sample_id "
                 + ", ".join(f"{w.sample_id} (A {w.a:.4g}, B {w.b:.4g})" for w in s.worst))
    if worst:
        L.append("")
    return L


def _convergence_md(cd: ConvergenceDisagreement) -> list[str]:
    L = ["### Specs only one source trimmed", "",
         f"both {cd.both}, only A {cd.only_a} ({100 * cd.fraction_only_a:.2f} %), "
         f"only B {cd.only_b} ({100 * cd.fraction_only_b:.2f} %), neither {cd.neither}, "
         f"of {cd.n_specs} specs ({100 * cd.fraction_only_one:.2f} % trimmed by only one).", ""]
    for w, lab, reasons in ((cd.only_a_where, "only A", cd.only_a_b_fail_reasons),
                            (cd.only_b_where, "only B", cd.only_b_a_fail_reasons)):
        if not w.n:
            continue
        L += [f"**{lab}** ({w.n} specs), spec ranges (5-95 % of them; all specs):", "",
              "| spec variable | p05 .. p95 | median | all specs | KS vs all |", "|---|---|---|---|---|"]
        for v, r in w.ranges.items():
            L.append(f"| {v} | {r.p05:.4g} .. {r.p95:.4g} | {r.median:.4g} | "
                     f"{r.all_min:.4g} .. {r.all_max:.4g} | {_g(r.ks_vs_all, '.3f')} |")
        other = "B" if lab == "only A" else "A"
        if reasons:
            L += ["", f"why {other} failed: " + "; ".join(f"{r} ({n})" for r, n in reasons)]
        L.append("")
    bt = cd.by_gamma_and_wind
    we = bt.wind_h_edges_mps
    L += ["only A / only B per bin of gamma [deg] (rows) x horizontal wind [m/s] (columns):", "",
          "| gamma \\ wind | " + " | ".join(f"{we[j]:.1f}-{we[j + 1]:.1f}" for j in range(bt.n_wind)) + " |",
          "|---|" + "---|" * bt.n_wind]
    for row in bt.rows():
        g = row[0].gamma_deg
        L.append(f"| {g[0]:+.1f}..{g[1]:+.1f} | " + " | ".join(
            f"{r.only_a} / {r.only_b} (of {r.n})" for r in row) + " |")
    L.append("")
    return L


def _distribution_md(dist: DistributionShift) -> list[str]:
    ks, clf = dist.ks, dist.classifier
    L = ["## 2. Distribution shift of the CNN's inputs", "",
         f"Rows: {dist.rows.how}; A {dist.rows.n_a}, B {dist.rows.n_b}.", "",
         "| input | KS D | p | p (Bonferroni x8) | significant at "
         f"{ks.alpha} | classifier importance (AUC drop) |", "|---|---|---|---|---|---|"]
    imp = clf.classifiers[clf.headline].permutation_importance_auc
    for f, r in ks.per_feature.items():
        L.append(f"| {f} | {r.statistic:.4f} | {r.pvalue:.3g} | {r.pvalue_bonferroni:.3g} | "
                 f"{'yes' if r.significant else 'no'} | {imp[f]:+.4f} |")
    L += ["", "Domain classifier (B vs A), stratified "
          f"{clf.folds}-fold cross-validated ROC AUC (0.5 = indistinguishable):", "",
          "| classifier | AUC mean +- std | out-of-fold AUC | Mann-Whitney p | blames |",
          "|---|---|---|---|---|"]
    for n, c in clf.classifiers.items():
        L.append(f"| {n}{' (headline)' if n == clf.headline else ''} | {c.auc_mean:.4f} +- "
                 f"{c.auc_std:.4f} | {c.auc_out_of_fold:.4f} | {c.mannwhitney_pvalue:.3g} | {c.blamed} |")
    L.append("")
    return L


def _attribution_md(at: Attribution, pdiff: PairedDifferences | None) -> list[str]:
    L = ["### Which inputs drive the gap (A-trained model, test specs)", "",
         f"Gap = RMSE on B - RMSE on A = {at.gap_mps['all']:+.4f} m/s (all; "
         + ", ".join(f"{c} {at.gap_mps[c]:+.4f}" for c in COMPONENTS) + "). "
         "'closed' = RMSE drop when this input of B's rows is set back to A's paired "
         "value; 'alone' = RMSE rise on A's rows when only this input takes B's value.", "",
         "| input | closed all [m/s] | closed fraction | closed N / E / D | alone all [m/s] | "
         "candidate effects | evidence |", "|---|---|---|---|---|---|---|"]
    for f in FEATURES:
        pf = at.per_feature[f]
        st = pdiff.features.get(f) if pdiff is not None else None
        L.append(f"| {f} | {pf.closed_mps['all']:+.4f} | {_g(pf.closed_fraction, '.2f')} | "
                 + " / ".join(f"{pf.closed_mps[c]:+.3f}" for c in COMPONENTS)
                 + f" | {pf.alone_mps['all']:+.4f} | {CANDIDATE_EFFECTS.get(f, '')} | "
                 f"{_explain(f, st, at)} |")
    wo = at.without_outlier_specs
    if wo:
        L += [f"Without the {wo.n_test_outlier_specs} test specs whose paired difference is an "
              f"outlier: gap {wo.gap_mps['all']:+.4f} m/s, of which {at.blamed} closes "
              f"{wo.closed_by_blamed_mps['all']:+.4f} m/s; on those specs alone the A-trained model's "
              f"RMSE is {wo.rmse_a_model_on_b_outlier_specs['all']:.3f} m/s on B and "
              f"{wo.rmse_a_model_on_a_outlier_specs['all']:.3f} m/s on A.", ""]
    return L


def _cost_md(cost: Cost, pdiff: PairedDifferences | None) -> list[str]:
    cfg, t = cost.config, cost.gate_ratio_test
    L = ["## 3. What the shift costs the CNN", "",
         f"The CNN (arch {cfg.arch}, outputs {cfg.outputs}; cnn.train defaults unless set), "
         f"{cfg.epochs} epochs, batch "
         f"{cfg.batch_size}, lr {cfg.lr}, seed {cfg.seed}; split {cfg.split} "
         f"({cfg.split_from}); test rows A {cost.n_test['A']}, B {cost.n_test['B']}. "
         f"Model A: {cost.models['A'].origin}; model B: {cost.models['B'].origin}.", "",
         "RMSE [m/s] (rows: trained on; columns: tested on):", "",
         "| trained on \\ tested on | component | A | B | cross / in-domain |", "|---|---|---|---|---|"]
    r = cost.rmse_mps
    for m in ("A", "B"):
        key = "A_model_B_over_A" if m == "A" else "B_model_A_over_B"
        for c in COMPS:
            L.append(f"| {m} | {c} | {r[f'{m}->A'][c]:.3f} | {r[f'{m}->B'][c]:.3f} | "
                     f"{cost.ratio[key][c]:.2f} |")
    L += ["", f"A-trained model on B / B-trained model on B (all): "
          f"{cost.ratio['A_model_on_B_over_B_model_on_B']['all']:.2f}. A-trained model on B / on A: "
          f"{cost.gate_ratio:.3f} (bootstrap 95 % interval {t.ci95[0]:.3f} .. {t.ci95[1]:.3f}, "
          f"{t.resamples} resamples); errors larger on B: p = {t.pvalue:.2g} ({t.test} on the "
          "per-row squared errors).", ""]
    if cost.attribution:
        L += _attribution_md(cost.attribution, pdiff)
    for n in cost.notes:
        L.append(f"> note: {n}")
    L.append("")
    return L


def _verdict_md(rep: Report) -> list[str]:
    th = rep.flags.thresholds
    return (["## Verdict", ""] + [f"- {s}" for s in rep.verdict] + [
        "", f"A test counts when it is significant at {th.alpha} / {rep.flags.criteria} criteria = "
        f"{rep.flags.alpha_per_criterion:.3g} and its effect reaches the minimum: paired bulk rms >= "
        f"{th.paired_sigma} sigma_A, KS D >= {th.ks_d}, domain AUC >= {th.auc}, RMSE ratio >= "
        f"{th.cost_ratio} (reasoning in shift/verdict.py).", ""])


def _gate_text(g: Gate) -> str:
    if isinstance(g.value, bool):
        return f"{g.what}: {'shift' if g.value else 'no shift'}"
    return f"{g.what} {_g(g.value, '.4f')}, threshold {_g(g.threshold)}"


def markdown_report(rep: Report) -> str:
    a, b = rep.sources["A"], rep.sources["B"]
    L: list[str] = ["# Domain shift report", "",
                    f"- A: **{a.name}** `{a.path}` ({a.rows} rows, {a.usable} usable)",
                    f"- B: **{b.name}** `{b.path}` ({b.rows} rows, {b.usable} usable)",
                    "- mode: " + ("paired (same specs, compared row by row on sample_id)" if rep.paired
                                  else "unpaired"),
                    f"- seed {rep.seed}; created {rep.created_utc}", ""]
    L += _verdict_md(rep)
    L += [f"> note: {n}" for n in rep.notes] + ([""] if rep.notes else [])
    if rep.paired_differences:
        L += _paired_md(rep.paired_differences)
    if rep.convergence:
        L += _convergence_md(rep.convergence)
    L += _distribution_md(rep.distribution)
    if rep.cost:
        L += _cost_md(rep.cost, rep.paired_differences)
    if rep.gates:
        L += ["## Gates", ""] + [f"- {k} ({g.option}): {_gate_text(g)}, {'FAILED' if g.failed else 'passed'}"
                                 for k, g in rep.gates.items()] + [""]
    if rep.figures:
        L += ["## Figures", ""] + [f"![{p}]({p})" for p in rep.figures] + [""]
    return "\n".join(L)
