"""``prtv_bench.results.compare``: the tests, Holm's adjustment, the verdicts and the formats,
on hand-made runs (deterministic values, no planner runs)."""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from prtv_bench.errors import ConfigError
from prtv_bench.results.compare import (
    CSV_COLUMNS,
    CellKey,
    compare_folders,
    compare_runs,
    failure_message,
    fisher_test,
    format_comparison,
    holm,
    mann_whitney,
    parse_fail_on,
    parse_format,
)
from prtv_bench.results.folder import write_results_folder
from prtv_bench.results.meta import Meta
from prtv_bench.results.tables import summarize

PLANNERS = ("prt-v", "prt")
WORKSPACES = ("ws1", "ws2")


def make_rows(*, planners: tuple[str, ...] = PLANNERS,
              workspaces: tuple[str, ...] = WORKSPACES, grid: tuple[str, ...] = ("",),
              n: int = 20, solved: int = 20, steps: int = 100, time_s: float = 1.0,
              simulate: bool = True,
              cells: dict[tuple, dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """``n`` runs per planner x workspace (x grid point): the first ``solved`` of them solved
    with steps ``steps + i`` and plan time ``time_s (1 + i / n)``; a solved run is
    locomotion-feasible unless i is a multiple of 5. ``cells`` overrides ``solved``,
    ``steps`` and ``time_s`` for a ``(planner, workspace)`` or ``(planner, workspace,
    grid_point)`` cell."""
    rows: list[dict[str, Any]] = []
    for gp in grid:
        for p in planners:
            for w in workspaces:
                c = {"solved": solved, "steps": steps, "time_s": time_s}
                c.update((cells or {}).get((p, w), {}))
                c.update((cells or {}).get((p, w, gp), {}))
                for i in range(n):
                    ok = i < c["solved"]
                    rows.append({
                        "planner": p, "planner_label": p.upper(), "workspace": w,
                        "grid_point": gp, "condition": 0, "seed": i,
                        "status": "solved" if ok else "timeout", "success": ok,
                        "plan_time_s": c["time_s"] * (1 + i / n) if ok else 60.0,
                        "steps": c["steps"] + i if ok else 0,
                        "locomotion_feasible": (i % 5 != 0) if ok and simulate else None,
                        "run_index": len(rows)})
    return rows


def frame(**kw: Any) -> pd.DataFrame:
    return pd.DataFrame(make_rows(**kw))


def write_folder(path: Path, **kw: Any) -> Path:
    """A results folder of :func:`make_rows` (runs.parquet, runs.csv, meta.json, Table I)."""
    write_results_folder(path, make_rows(**kw), Meta(), figures=False)
    return path


def by(comp, metric: str, planner: str = "prt-v", workspace: str = "ws1"):
    (t,) = [t for t in comp.tests if t.metric == metric and t.key.planner == planner
            and t.key.workspace == workspace]
    return t


# ---------------------------------------------------------------------------- the tests
def test_fisher_and_mann_whitney_match_scipy():
    from scipy.stats import fisher_exact, mannwhitneyu

    assert fisher_test(20, 20, 14, 20) == pytest.approx(
        fisher_exact([[20, 0], [14, 6]]).pvalue)
    assert fisher_test(5, 5, 5, 5) == 1.0
    assert math.isnan(fisher_test(0, 0, 3, 5))
    base, cand = [1.0, 2.0, 3.0, 4.0], [3.0, 4.0, 5.0, 6.0, 7.0]
    p, effect = mann_whitney(base, cand)
    ref = mannwhitneyu(cand, base, alternative="two-sided")
    assert p == pytest.approx(ref.pvalue)
    assert effect == pytest.approx(ref.statistic / 20)   # P(cand > base) + ties / 2
    assert effect > 0.5
    assert mann_whitney([2.0, 2.0], [2.0, 2.0]) == (1.0, 0.5)   # all tied: no difference
    assert all(math.isnan(x) for x in mann_whitney([], [1.0]))


def test_holm_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 -> 4x, 3x, 2x, 1x, then made monotone
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    out = holm([0.5, math.nan, 0.9])          # NaN: not tested, not in the family (m = 2)
    assert out[0] == pytest.approx(1.0) and math.isnan(out[1]) and out[2] == pytest.approx(1.0)
    assert holm([0.01]) == [0.01] and holm([]) == []


# ---------------------------------------------------------------------------- comparing
def test_a_folder_against_itself_has_no_difference():
    comp = compare_runs(frame(), frame())
    assert len(comp.tests) == 4 * 4 and comp.n_tests == 16
    assert all(t.p_value == 1.0 and t.verdict(0.05) == "n.s." for t in comp.tests)
    assert comp.failures(("success", "time", "steps", "locomotion")) == []
    assert failure_message(comp, ("success", "steps")) is None
    assert not comp.only_baseline and not comp.only_candidate


def test_medians_and_ratios_are_table1s():
    base, cand = frame(), frame(steps=300, time_s=2.0)
    comp = compare_runs(base, cand)
    s = summarize(base).set_index(["workspace", "planner"]).loc[("ws1", "prt-v")]
    steps = by(comp, "steps")
    assert steps.baseline == s["steps_median"] == 109.5
    assert steps.candidate == 309.5 and steps.ratio == pytest.approx(309.5 / 109.5)
    assert steps.direction == "worse" and steps.worse(0.05)
    assert by(comp, "time").ratio == pytest.approx(2.0) and by(comp, "time").worse(0.05)
    success = by(comp, "success")
    assert (success.baseline_k, success.baseline_n) == (20, 20)
    loco = by(comp, "locomotion")
    assert (loco.baseline_k, loco.baseline_n) == (16, 20)     # feasible among the solved


def test_more_steps_fails_on_steps_only():
    comp = compare_runs(frame(), frame(cells={("prt-v", "ws2"): {"steps": 400}}))
    failed = comp.failures(("success", "steps"))
    assert [(t.metric, t.key) for t in failed] == [("steps", CellKey("prt-v", "ws2"))]
    msg = failure_message(comp, ("success", "steps"))
    assert msg.startswith("FAILED:") and "steps: prt-v@ws2" in msg and "success" not in msg
    assert "\n" not in msg
    assert failure_message(comp, ("time",)) is None


def test_lower_success_fails_on_success():
    comp = compare_runs(frame(), frame(cells={("prt", "ws1"): {"solved": 4}}))
    (t,) = comp.failures(("success", "steps"))
    assert t.metric == "success" and t.key == CellKey("prt", "ws1")
    assert t.candidate == 0.2 and t.direction == "worse"
    assert "success: prt@ws1 (100% -> 20%" in failure_message(comp, ("success",))


def test_better_candidate_does_not_fail():
    comp = compare_runs(frame(), frame(steps=40, time_s=0.2))
    assert by(comp, "steps").verdict(0.05) == "better"
    assert comp.failures(("success", "time", "steps", "locomotion")) == []


def test_holm_turns_a_raw_p_below_alpha_into_no_failure():
    """20/20 against 14/20: Fisher p = 0.020 < 0.05, but one of 16 tests: Holm 16 x p."""
    comp = compare_runs(frame(), frame(cells={("prt-v", "ws1"): {"solved": 14}}))
    success = by(comp, "success")
    assert success.p_value == pytest.approx(0.0202, abs=1e-4) and success.p_value < 0.05
    assert success.direction == "worse"
    assert comp.n_tests == 16
    assert success.p_holm == pytest.approx(16 * success.p_value)   # the smallest p
    assert success.p_holm > 0.05 and not success.worse(0.05)
    assert comp.failures(("success", "steps")) == []
    # with a laxer alpha the same cell fails
    lax = compare_runs(frame(), frame(cells={("prt-v", "ws1"): {"solved": 14}}), alpha=0.5)
    assert [t.metric for t in lax.failures(("success",))] == ["success"]


def test_untestable_metrics_are_left_out_of_the_family():
    comp = compare_runs(frame(simulate=False), frame(simulate=False))
    loco = by(comp, "locomotion")
    assert not loco.tested and math.isnan(loco.p_holm) and loco.verdict(0.05) == "not tested"
    assert comp.n_tests == 12
    none_solved = compare_runs(frame(), frame(cells={("prt", "ws2"): {"solved": 0}}))
    steps = by(none_solved, "steps", "prt", "ws2")
    assert not steps.tested and steps.candidate_n == 0
    assert by(none_solved, "success", "prt", "ws2").worse(0.05)


def test_cells_of_one_folder_only_are_listed():
    base = frame()
    cand = pd.concat([frame(planners=("prt-v",)), frame(planners=("new",), workspaces=("ws1",))])
    comp = compare_runs(base, cand)
    assert comp.only_baseline == [CellKey("prt", "ws1"), CellKey("prt", "ws2")]
    assert comp.only_candidate == [CellKey("new", "ws1")]
    assert {t.key.planner for t in comp.tests} == {"prt-v"}
    md = format_comparison(comp, "markdown")
    assert "Only in the baseline: prt@ws1, prt@ws2." in md
    assert "Only in the candidate: new@ws1." in md


def test_no_common_cell_is_bad_input():
    with pytest.raises(ConfigError, match="share no planner x workspace"):
        compare_runs(frame(planners=("prt",)), frame(planners=("prt-v",)))


def test_sweeps_compare_per_grid_point():
    grid = ("alpha=0.3", "alpha=0.5")
    comp = compare_runs(frame(grid=grid),
                        frame(grid=grid, cells={("prt", "ws1", "alpha=0.5"): {"steps": 500}}))
    assert comp.sweep and len(comp.tests) == 2 * 2 * 2 * 4
    (t,) = comp.failures(("steps",))
    assert t.key == CellKey("prt", "ws1", "alpha=0.5")
    assert "prt@ws1[alpha=0.5]" in failure_message(comp, ("steps",))
    md = format_comparison(comp, "markdown")
    assert "| grid point | workspace | planner |" in md and "| alpha=0.5 | ws1 | prt |" in md
    plain_vs_sweep = pytest.raises(ConfigError, match="x grid point")
    with plain_vs_sweep:
        compare_runs(frame(), frame(grid=grid))


# ---------------------------------------------------------------------------- options
def test_parse_fail_on():
    assert parse_fail_on("success,steps") == ("success", "steps")
    assert parse_fail_on(" Time , time,locomotion") == ("time", "locomotion")
    with pytest.raises(ConfigError, match="did you mean 'success'") as err:
        parse_fail_on("success,sucess")
    assert str(err.value).startswith("--fail-on: unknown metric 'sucess'")
    with pytest.raises(ConfigError, match="at least one"):
        parse_fail_on(" , ")


def test_parse_format():
    assert parse_format("MD") == "markdown" and parse_format("tex") == "latex"
    with pytest.raises(ConfigError, match="did you mean 'latex'"):
        parse_format("latx")


def test_alpha_must_be_a_level():
    with pytest.raises(ConfigError, match="--alpha"):
        compare_runs(frame(), frame(), alpha=1.5)


# ---------------------------------------------------------------------------- formats
@pytest.fixture(scope="module")
def worse():
    return compare_runs(frame(), frame(cells={("prt-v", "ws2"): {"steps": 400, "solved": 5}}))


def test_markdown_has_one_row_per_cell_and_metric(worse):
    md = format_comparison(worse, "markdown")
    rows = [line for line in md.splitlines() if line.startswith("| ")]
    header = [c.strip() for c in rows[0].strip("|").split("|")]
    assert header == ["workspace", "planner", "metric", "baseline", "candidate", "change",
                      "test", "p", "p (Holm)", "verdict"]
    body = [[c.strip() for c in r.strip("|").split("|")] for r in rows[1:]]
    assert len(body) == 16 and all(len(r) == len(header) for r in body)
    cell = {(r[0], r[1], r[2]): r for r in body}
    success = cell[("ws2", "prt-v", "success ratio")]
    assert success[3:6] == ["100% (20/20)", "25% (5/20)", "-75 pp"]
    assert success[6] == "Fisher exact" and success[-1] == "worse"
    steps = cell[("ws2", "prt-v", "total steps, median")]
    assert steps[3:6] == ["109.5 (n=20)", "402.0 (n=5)", "×3.67"]
    assert steps[6] == "Mann-Whitney U" and steps[-1] == "worse"
    assert cell[("ws1", "prt", "total steps, median")][-1] == "n.s."
    assert "16 tests, Holm-adjusted together at alpha 0.05" in md
    assert "Gate (--fail-on success, steps): FAILED on success prt-v@ws2, steps prt-v@ws2" \
        in md


def test_csv_parses_with_every_column(worse):
    df = pd.read_csv(io.StringIO(format_comparison(worse, "csv")), keep_default_na=True)
    assert list(df.columns) == CSV_COLUMNS and len(df) == 16
    row = df[(df.planner == "prt-v") & (df.workspace == "ws2") & (df.metric == "steps")].iloc[0]
    assert row.baseline_value == 109.5 and row.candidate_value == 402
    assert row.baseline_n == 20 and row.candidate_n == 5
    assert row.p_value < row.p_holm < 0.05 and bool(row.significant)
    assert row.direction == "worse" and row.test == "mannwhitneyu"
    success = df[(df.planner == "prt-v") & (df.workspace == "ws2")
                 & (df.metric == "success")].iloc[0]
    assert (success.candidate_k, success.candidate_n) == (5, 20)
    assert success.candidate_ci_low < 0.25 < success.candidate_ci_high
    assert set(df.present) == {"both"}


def test_csv_lists_cells_of_one_folder_only():
    comp = compare_runs(frame(), frame(planners=("prt-v",)))
    df = pd.read_csv(io.StringIO(format_comparison(comp, "csv")))
    only = df[df.present == "baseline only"]
    assert sorted(only.workspace) == ["ws1", "ws2"] and set(only.planner) == {"prt"}


def test_latex_is_one_booktabs_table(worse):
    tex = format_comparison(worse, "latex")
    assert "\\begin{tabular}{lllrrrlrrl}" in tex and "\\toprule" in tex
    assert tex.count("\\\\\n") == 1 + 16                       # header + rows
    assert "100\\,\\% (20/20) & 25\\,\\% (5/20) & -75 pp & Fisher exact" in tex
    assert "$\\times$3.67" in tex and "prt-v" in tex and "\\caption{" in tex
    assert "×" not in tex


# ---------------------------------------------------------------------------- folders
def test_compare_folders_reads_results_folders(tmp_path):
    a = write_folder(tmp_path / "a")
    b = write_folder(tmp_path / "b", cells={("prt", "ws1"): {"steps": 300}})
    comp = compare_folders(a, b)
    assert comp.baseline == str(a) and comp.candidate == str(b)
    assert [(t.metric, t.key.name) for t in comp.failures(("steps",))] == [("steps", "prt@ws1")]


def test_compare_folders_refuses_what_is_not_a_results_folder(tmp_path):
    a = write_folder(tmp_path / "a")
    with pytest.raises(ConfigError, match="not a results folder"):
        compare_folders(a, tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="not a results folder"):
        compare_folders(tmp_path / "empty", a)
    write_results_folder(tmp_path / "none", [], Meta(), figures=False)
    with pytest.raises(ConfigError, match="no runs"):
        compare_folders(a, tmp_path / "none")
