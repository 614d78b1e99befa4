"""Compare a candidate results folder against a baseline one (``prtv-bench compare``).

For every cell present in both folders (planner x workspace, and x grid point for a sweep)
four metrics are compared, each with its own test:

- **success**: solved runs / all runs (as in Table I). Fisher's exact test on the 2 x 2
  table (solved, not solved) x (baseline, candidate): exact at the small run counts of a
  benchmark (5 runs per planner on workspaces 2 and 3) and at ratios of 0 or 1, where the
  chi-squared approximation is poor.
- **time** (plan time) and **steps** (total steps): over the *solved* runs, as Table I (a
  failed run has no trajectory, and its time is only the censoring limit). Medians,
  candidate/baseline median ratio, and the Mann-Whitney U test: both are skewed, heavy
  tailed and far from normal (a t-test would be dominated by the few long runs), and U needs
  no assumption on the shape, only that the runs are independent.
- **locomotion**: locomotion-feasible runs among the solved, simulated ones. Fisher's exact
  test, for the same reasons as success.

Every test is two-sided (a change either way is reported), and the p values of all the tests
of the table, whatever their metric or cell, are adjusted together with Holm's step-down
method: it controls the family-wise error rate (the chance of *any* false alarm of a CI
gate) like Bonferroni, without assuming independent tests, and is uniformly more powerful
than Bonferroni. A test that cannot be run (no solved or no simulated runs on a side) is
left out of the family and reported as not tested.

A metric is significantly *worse* when its Holm-adjusted p value is below alpha and the
candidate moved the wrong way: lower success or feasibility ratio, or more steps or time
(the Mann-Whitney probability of superiority P(candidate > baseline) + P(tie)/2 above 1/2).
"""

from __future__ import annotations

import difflib
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from prtv_bench.errors import ConfigError
from prtv_bench.results.tables import (
    _md_table,
    _num,
    _ordered_unique,
    _pct,
    _tex_cell,
    is_sweep,
    run_stats,
    tex_escape,
    wilson_interval,
    with_keys,
)

#: The metrics of a comparison, in table order.
METRICS = ("success", "time", "steps", "locomotion")
DEFAULT_FAIL_ON = ("success", "steps")
DEFAULT_ALPHA = 0.05
FORMATS = ("markdown", "csv", "latex")

METRIC_TITLES = {
    "success": "success ratio",
    "time": "plan time (s), median",
    "steps": "total steps, median",
    "locomotion": "locomotion-feasible (solved)",
}
#: ``True`` when a larger value is better.
HIGHER_IS_BETTER = {"success": True, "time": False, "steps": False, "locomotion": True}
TEST_NAMES = {"fisher": "Fisher exact", "mannwhitneyu": "Mann-Whitney U"}

CSV_COLUMNS = [
    "present", "grid_point", "workspace", "planner", "label", "metric", "test",
    "baseline_value", "baseline_k", "baseline_n", "baseline_ci_low", "baseline_ci_high",
    "candidate_value", "candidate_k", "candidate_n", "candidate_ci_low", "candidate_ci_high",
    "ratio", "difference", "effect", "p_value", "p_holm", "direction", "significant",
    "verdict",
]


# =================================================================== records
@dataclass(frozen=True, order=True)
class CellKey:
    """One cell of a comparison: a planner on a workspace (at a grid point of a sweep)."""

    planner: str
    workspace: str
    grid_point: str = ""

    @property
    def name(self) -> str:
        """``planner@workspace`` (``[grid point]`` appended for a sweep)."""
        base = f"{self.planner}@{self.workspace}"
        return f"{base}[{self.grid_point}]" if self.grid_point else base


@dataclass
class MetricTest:
    """One metric of one cell: the values of both folders and the test between them.

    ``baseline``/``candidate`` are a ratio (success, locomotion) or a median (time, steps);
    ``*_k``/``*_n`` are the counts of a ratio (k of n) or, for a median, n the sample size
    and k None. ``effect`` is the candidate - baseline difference of a ratio, or the
    Mann-Whitney probability of superiority P(candidate > baseline) + P(tie)/2.
    ``p_value`` is NaN when the test could not be run; ``p_holm`` is set by :func:`holm`
    over the whole table.
    """

    key: CellKey
    label: str
    metric: str
    test: str
    baseline: float
    candidate: float
    baseline_n: int
    candidate_n: int
    baseline_k: int | None = None
    candidate_k: int | None = None
    effect: float = math.nan
    p_value: float = math.nan
    p_holm: float = math.nan

    @property
    def tested(self) -> bool:
        return math.isfinite(self.p_value)

    @property
    def ratio(self) -> float:
        """candidate / baseline (NaN when the baseline is 0 or missing)."""
        if not (math.isfinite(self.baseline) and math.isfinite(self.candidate)) \
                or self.baseline == 0:
            return math.nan
        return self.candidate / self.baseline

    @property
    def difference(self) -> float:
        return self.candidate - self.baseline

    @property
    def direction(self) -> str:
        """``worse``, ``better`` or ``same`` for the candidate; ``""`` when not tested."""
        if not self.tested:
            return ""
        if self.test == "mannwhitneyu":  # the U statistic, not the medians, decides
            up = self.effect - 0.5
        else:
            up = self.difference
        if abs(up) < 1e-12:
            return "same"
        return "better" if (up > 0) == HIGHER_IS_BETTER[self.metric] else "worse"

    def significant(self, alpha: float) -> bool:
        return math.isfinite(self.p_holm) and self.p_holm < alpha

    def worse(self, alpha: float) -> bool:
        """Significantly worse: Holm-adjusted p < ``alpha`` in the wrong direction."""
        return self.significant(alpha) and self.direction == "worse"

    def verdict(self, alpha: float) -> str:
        if not self.tested:
            return "not tested"
        return self.direction if self.significant(alpha) and self.direction != "same" \
            else "n.s."


@dataclass
class Comparison:
    """A candidate folder against a baseline: one :class:`MetricTest` per cell and metric
    (cells in the baseline's order), and the cells only one of them has."""

    baseline: str
    candidate: str
    alpha: float
    sweep: bool
    tests: list[MetricTest] = field(default_factory=list)
    only_baseline: list[CellKey] = field(default_factory=list)
    only_candidate: list[CellKey] = field(default_factory=list)
    #: what the two folders' tables stand on (:func:`~.folder.folder_notes`)
    notes: list[str] = field(default_factory=list)

    @property
    def n_tests(self) -> int:
        """The size of the Holm family: the tests that could be run."""
        return sum(t.tested for t in self.tests)

    def failures(self, fail_on: Sequence[str]) -> list[MetricTest]:
        """The tests of the metrics ``fail_on`` on which the candidate is significantly
        worse."""
        return [t for t in self.tests if t.metric in fail_on and t.worse(self.alpha)]


# =================================================================== options
def parse_fail_on(text: str) -> tuple[str, ...]:
    """``"success,steps"`` -> ``("success", "steps")``; ConfigError (with a "did you
    mean") for an unknown metric, or for none at all."""
    names = [n.strip().lower() for n in str(text).split(",") if n.strip()]
    if not names:
        raise ConfigError(f"give at least one metric ({', '.join(METRICS)})",
                          field="--fail-on")
    for n in names:
        if n not in METRICS:
            close = difflib.get_close_matches(n, METRICS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(f"unknown metric {n!r} (known: {', '.join(METRICS)}){hint}",
                              field="--fail-on")
    return tuple(dict.fromkeys(names))


def check_alpha(alpha: float) -> float:
    """The significance level: a number in (0, 1), else ConfigError."""
    if not (isinstance(alpha, (int, float)) and 0.0 < alpha < 1.0):
        raise ConfigError(f"must be a number in (0, 1), got {alpha!r}", field="--alpha")
    return float(alpha)


def parse_format(text: str) -> str:
    """``markdown``, ``csv`` or ``latex`` (``md`` and ``tex`` too); ConfigError else."""
    fmt = {"md": "markdown", "tex": "latex"}.get(text.strip().lower(), text.strip().lower())
    if fmt not in FORMATS:
        close = difflib.get_close_matches(fmt, FORMATS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(f"unknown format {text!r} (known: {', '.join(FORMATS)}){hint}",
                          field="--format")
    return fmt


# =================================================================== tests
def fisher_test(k_base: int, n_base: int, k_cand: int, n_cand: int) -> float:
    """Two-sided p value of Fisher's exact test of k_base/n_base against k_cand/n_cand
    (``scipy.stats.fisher_exact`` on the 2 x 2 table); NaN when a side has no runs.

    Exact, so valid at any run count and at ratios of 0 and 1 (no expected-count rule)."""
    if n_base <= 0 or n_cand <= 0:
        return math.nan
    from scipy.stats import fisher_exact

    table = [[k_base, n_base - k_base], [k_cand, n_cand - k_cand]]
    return float(fisher_exact(table, alternative="two-sided").pvalue)


def mann_whitney(baseline: np.ndarray, candidate: np.ndarray) -> tuple[float, float]:
    """Two-sided Mann-Whitney U test (``scipy.stats.mannwhitneyu``) of ``candidate``
    against ``baseline``: ``(p, effect)`` with ``effect`` = U / (n_cand n_base), the
    probability that a candidate run is larger than a baseline run (ties count half).
    ``(nan, nan)`` when a side is empty.

    Rank based: no normality assumption, robust to the long tails of plan times and steps.
    """
    base = np.asarray(baseline, dtype=float)
    cand = np.asarray(candidate, dtype=float)
    if len(base) == 0 or len(cand) == 0:
        return math.nan, math.nan
    from scipy.stats import mannwhitneyu

    res = mannwhitneyu(cand, base, alternative="two-sided")
    p = float(res.pvalue)
    return (p if math.isfinite(p) else 1.0), float(res.statistic) / (len(cand) * len(base))


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of ``p_values`` (NaNs stay NaN and are not counted in
    the family): the i-th smallest of m becomes max over j <= i of min(1, (m - j + 1) p_j).

    Controls the family-wise error rate under any dependence between the tests."""
    p = [float(x) for x in p_values]
    idx = sorted((i for i, x in enumerate(p) if math.isfinite(x)), key=lambda i: p[i])
    m = len(idx)
    out = [math.nan] * len(p)
    running = 0.0
    for rank, i in enumerate(idx):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out


# =================================================================== comparing
def _keyed(runs: pd.DataFrame) -> pd.DataFrame:
    df = with_keys(runs)
    for c in ("planner", "workspace", "planner_label"):
        df[c] = df[c].astype(str)
    return df


def cell_keys(runs: pd.DataFrame) -> list[CellKey]:
    """The cells of a table of runs in the order of first appearance."""
    df = _keyed(runs)
    return [CellKey(p, w, g) for p, w, g in _ordered_unique(
        zip(df["planner"], df["workspace"], df["grid_point"], strict=True))]


def _cell(df: pd.DataFrame, key: CellKey) -> pd.DataFrame:
    return df[df["planner"].eq(key.planner) & df["workspace"].eq(key.workspace)
              & df["grid_point"].eq(key.grid_point)]


def _solved_values(sub: pd.DataFrame, column: str) -> np.ndarray:
    """``column`` over the solved runs (finite values), as :func:`run_stats` takes it."""
    solved = sub["status"].astype(str).eq("solved").to_numpy()
    x = pd.to_numeric(sub[column], errors="coerce").to_numpy(dtype=float)[solved]
    return x[np.isfinite(x)]


def _feasible_counts(sub: pd.DataFrame) -> tuple[int, int]:
    """(feasible, simulated) among the solved runs."""
    solved = sub["status"].astype(str).eq("solved").to_numpy()
    feasible = sub["locomotion_feasible"] if "locomotion_feasible" in sub \
        else pd.Series([None] * len(sub), index=sub.index)
    simulated = feasible.notna().to_numpy() & solved
    return int(feasible[simulated].astype(bool).sum()), int(simulated.sum())


def _ratio(k: int, n: int) -> float:
    return k / n if n else math.nan


def compare_cell(key: CellKey, label: str, base: pd.DataFrame,
                 cand: pd.DataFrame) -> list[MetricTest]:
    """The four metric tests of one cell (raw p values; Holm comes later)."""
    sb, sc = run_stats(base), run_stats(cand)
    out = [MetricTest(key, label, "success", "fisher", sb["success_ratio"],
                      sc["success_ratio"], sb["runs"], sc["runs"], sb["solved"], sc["solved"],
                      effect=sc["success_ratio"] - sb["success_ratio"],
                      p_value=fisher_test(sb["solved"], sb["runs"], sc["solved"], sc["runs"]))]
    for metric, column, median in (("time", "plan_time_s", "time_median_s"),
                                   ("steps", "steps", "steps_median")):
        xb, xc = _solved_values(base, column), _solved_values(cand, column)
        p, effect = mann_whitney(xb, xc)
        out.append(MetricTest(key, label, metric, "mannwhitneyu", sb[median], sc[median],
                              len(xb), len(xc), effect=effect, p_value=p))
    kb, nb = _feasible_counts(base)
    kc, nc = _feasible_counts(cand)
    out.append(MetricTest(key, label, "locomotion", "fisher", _ratio(kb, nb), _ratio(kc, nc),
                          nb, nc, kb, kc, effect=_ratio(kc, nc) - _ratio(kb, nb),
                          p_value=fisher_test(kb, nb, kc, nc)))
    return out


def compare_runs(baseline: pd.DataFrame, candidate: pd.DataFrame, *,
                 alpha: float = DEFAULT_ALPHA, baseline_name: str = "baseline",
                 candidate_name: str = "candidate") -> Comparison:
    """Compare two tables of runs (one row per run, docs/formats.md §5) cell by cell, with
    Holm's adjustment over every test of the table. ConfigError when they share no cell."""
    alpha = check_alpha(alpha)
    b, c = _keyed(baseline), _keyed(candidate)
    kb, kc = cell_keys(b), cell_keys(c)
    in_c, in_b = set(kc), set(kb)
    common = [k for k in kb if k in in_c]
    comp = Comparison(baseline_name, candidate_name, alpha, is_sweep(b) or is_sweep(c),
                      only_baseline=[k for k in kb if k not in in_c],
                      only_candidate=[k for k in kc if k not in in_b])
    if not common:
        raise ConfigError("the folders share no planner x workspace"
                          + (" x grid point" if comp.sweep else "") + ": nothing to compare",
                          file=candidate_name)
    for key in common:
        sub_b = _cell(b, key)
        comp.tests += compare_cell(key, str(sub_b["planner_label"].iloc[0]), sub_b,
                                   _cell(c, key))
    for t, p in zip(comp.tests, holm([t.p_value for t in comp.tests]), strict=True):
        t.p_holm = p
    return comp


def compare_folders(baseline: str | os.PathLike[str], candidate: str | os.PathLike[str], *,
                    alpha: float = DEFAULT_ALPHA) -> Comparison:
    """Read both results folders (:func:`~prtv_bench.results.folder.load_results`;
    ConfigError naming the folder when one is not a results folder or holds no runs) and
    compare them with :func:`compare_runs`."""
    from prtv_bench.results.folder import folder_notes, load_results

    alpha = check_alpha(alpha)
    base = load_results(baseline, allow_empty=False)
    cand = load_results(candidate, allow_empty=False)
    comp = compare_runs(base.runs, cand.runs, alpha=alpha, baseline_name=str(baseline),
                        candidate_name=str(candidate))
    comp.notes = folder_notes(base) + (folder_notes(cand) if cand.folder != base.folder
                                       else [])
    return comp


def failure_message(comp: Comparison, fail_on: Sequence[str]) -> str | None:
    """One line naming every metric of ``fail_on`` and the cells where the candidate is
    significantly worse; None when there is none."""
    failed = comp.failures(fail_on)
    if not failed:
        return None
    parts = []
    for metric in METRICS:
        cells = [f"{t.key.name} ({_value(t, t.baseline)} -> {_value(t, t.candidate)}, "
                 f"p_holm={_p(t.p_holm)})" for t in failed if t.metric == metric]
        if cells:
            parts.append(f"{metric}: " + ", ".join(cells))
    return (f"FAILED: candidate significantly worse (Holm-adjusted p < {comp.alpha:g}) on "
            + "; ".join(parts))


# =================================================================== formatting
def _p(p: float) -> str:
    if not math.isfinite(p):
        return "–"
    return f"{p:.2g}" if p < 0.001 else f"{p:.3f}"


def _value(t: MetricTest, v: float) -> str:
    return _pct(v) if t.test == "fisher" else _num(v)


def _cell_text(t: MetricTest, side: str) -> str:
    v, n, k = (t.baseline, t.baseline_n, t.baseline_k) if side == "baseline" else \
        (t.candidate, t.candidate_n, t.candidate_k)
    if t.test == "fisher":
        return f"{_pct(v)} ({k}/{n})" if n else "– (0 runs)"
    return f"{_num(v)} (n={n})"


def _change(t: MetricTest) -> str:
    if t.test == "fisher":
        d = t.difference
        return f"{100 * d:+.0f} pp" if math.isfinite(d) else "–"
    r = t.ratio
    return f"×{r:.3g}" if math.isfinite(r) else "–"


def _rows(comp: Comparison) -> tuple[list[str], list[list[str]], list[str]]:
    header = ["workspace", "planner", "metric", "baseline", "candidate", "change", "test",
              "p", "p (Holm)", "verdict"]
    align = ["l", "l", "l", "r", "r", "r", "l", "r", "r", "l"]
    if comp.sweep:
        header.insert(0, "grid point")
        align.insert(0, "l")
    rows = []
    for t in comp.tests:
        row = [t.key.workspace, t.key.planner, METRIC_TITLES[t.metric],
               _cell_text(t, "baseline"), _cell_text(t, "candidate"), _change(t),
               TEST_NAMES[t.test], _p(t.p_value), _p(t.p_holm), t.verdict(comp.alpha)]
        if comp.sweep:
            row.insert(0, t.key.grid_point)
        rows.append(row)
    return header, rows, align


def _summary_lines(comp: Comparison, fail_on: Sequence[str]) -> list[str]:
    worse = [t for t in comp.tests if t.worse(comp.alpha)]
    better = [t for t in comp.tests if t.significant(comp.alpha) and t.direction == "better"]
    lines = [f"{comp.n_tests} tests, Holm-adjusted together at alpha {comp.alpha:g}: "
             f"{len(worse)} significantly worse, {len(better)} significantly better."]
    failed = comp.failures(fail_on)
    gate = ", ".join(fail_on)
    lines.append(f"Gate (--fail-on {gate}): " + (
        "FAILED on " + ", ".join(f"{t.metric} {t.key.name}" for t in failed) + "."
        if failed else "passed."))
    if comp.only_baseline:
        lines.append("Only in the baseline: " + ", ".join(k.name for k in comp.only_baseline)
                     + ".")
    if comp.only_candidate:
        lines.append("Only in the candidate: "
                     + ", ".join(k.name for k in comp.only_candidate) + ".")
    return lines


NOTE = ("Success over all runs; plan time and total steps over the solved runs (median, "
        "change = candidate/baseline median); locomotion-feasible over the solved, simulated "
        "runs. Two-sided Fisher exact and Mann-Whitney U tests; p (Holm) adjusted over every "
        "test of the table; the verdict is for the candidate.")


def to_markdown(comp: Comparison, fail_on: Sequence[str] = DEFAULT_FAIL_ON) -> str:
    header, rows, align = _rows(comp)
    out = [f"**Comparison: candidate `{comp.candidate}` against baseline `{comp.baseline}`**",
           "", _md_table(header, rows, align), ""]
    out += [*_summary_lines(comp, fail_on), "", f"_{NOTE}_"]
    return "\n".join(out) + "\n"


def _csv_record(t: MetricTest, comp: Comparison) -> dict:
    ci_b = wilson_interval(t.baseline_k, t.baseline_n) if t.test == "fisher" \
        else (math.nan, math.nan)
    ci_c = wilson_interval(t.candidate_k, t.candidate_n) if t.test == "fisher" \
        else (math.nan, math.nan)
    return {
        "present": "both", "grid_point": t.key.grid_point, "workspace": t.key.workspace,
        "planner": t.key.planner, "label": t.label, "metric": t.metric, "test": t.test,
        "baseline_value": t.baseline, "baseline_k": t.baseline_k, "baseline_n": t.baseline_n,
        "baseline_ci_low": ci_b[0], "baseline_ci_high": ci_b[1],
        "candidate_value": t.candidate, "candidate_k": t.candidate_k,
        "candidate_n": t.candidate_n, "candidate_ci_low": ci_c[0],
        "candidate_ci_high": ci_c[1], "ratio": t.ratio, "difference": t.difference,
        "effect": t.effect, "p_value": t.p_value, "p_holm": t.p_holm,
        "direction": t.direction, "significant": t.significant(comp.alpha),
        "verdict": t.verdict(comp.alpha),
    }


def to_csv(comp: Comparison) -> str:
    """One row per cell and metric (every column of :data:`CSV_COLUMNS`), then one row per
    cell only one folder has (``present`` = ``baseline only`` / ``candidate only``)."""
    records = [_csv_record(t, comp) for t in comp.tests]
    for present, keys in (("baseline only", comp.only_baseline),
                          ("candidate only", comp.only_candidate)):
        records += [{"present": present, "grid_point": k.grid_point,
                     "workspace": k.workspace, "planner": k.planner} for k in keys]
    df = pd.DataFrame.from_records(records, columns=CSV_COLUMNS)
    for c in ("baseline_k", "baseline_n", "candidate_k", "candidate_n"):
        df[c] = df[c].astype("Int64")
    return df.to_csv(index=False, float_format="%.6g", lineterminator="\n")


def to_latex(comp: Comparison, fail_on: Sequence[str] = DEFAULT_FAIL_ON) -> str:
    """One booktabs table (``\\usepackage{booktabs}``), the summary as its caption."""
    header, rows, align = _rows(comp)
    caption = (f"Candidate {comp.candidate} against baseline {comp.baseline}. "
               + " ".join(_summary_lines(comp, fail_on)) + " " + NOTE)
    lines = ["% Comparison generated by prtv-bench compare; needs \\usepackage{booktabs}",
             "\\begin{table}[t]", "  \\centering", f"  \\caption{{{tex_escape(caption)}}}",
             "  \\label{tab:compare}", f"  \\begin{{tabular}}{{{''.join(align)}}}",
             "    \\toprule", "    " + " & ".join(_tex_cell(h) for h in header) + " \\\\",
             "    \\midrule"]
    lines += ["    " + " & ".join(_tex_cell(c).replace("×", "$\\times$") for c in r)
              + " \\\\" for r in rows]
    lines += ["    \\bottomrule", "  \\end{tabular}", "\\end{table}"]
    return "\n".join(lines) + "\n"


def format_comparison(comp: Comparison, fmt: str,
                      fail_on: Sequence[str] = DEFAULT_FAIL_ON) -> str:
    """The comparison as ``markdown``, ``csv`` or ``latex`` text."""
    fmt = parse_format(fmt)
    if fmt == "markdown":
        return to_markdown(comp, fail_on)
    if fmt == "csv":
        return to_csv(comp)
    return to_latex(comp, fail_on)


__all__ = ["CellKey", "Comparison", "DEFAULT_ALPHA", "DEFAULT_FAIL_ON", "METRICS",
           "MetricTest", "check_alpha", "compare_cell", "compare_folders", "compare_runs",
           "failure_message", "fisher_test", "format_comparison", "holm", "mann_whitney",
           "parse_fail_on", "parse_format", "to_csv", "to_latex", "to_markdown"]

