"""Table I statistics, formats and the check bars, on hand-made runs."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from prtv_bench.errors import ConfigError
from prtv_bench.results.tables import (
    check_results,
    format_summary,
    grid_values,
    parse_requirement,
    summarize,
    tex_escape,
    wilson_interval,
)


def runs(sweep: bool = False) -> pd.DataFrame:
    rows = []
    grid = ["alpha=0.3", "alpha=0.5"] if sweep else [""]
    for gp in grid:
        for planner, label, n_ok, t, steps in (("prt", "prt", 8, 10.0, 550),
                                               ("prt-v", "prt-v (x_1 & 50%)", 10, 1.0, 90)):
            for i in range(10):
                ok = i < n_ok
                rows.append({"planner": planner, "planner_label": label, "workspace": "ws1",
                             "grid_point": gp, "condition": i // 5, "seed": i % 5,
                             "status": "solved" if ok else ("timeout" if i == 8 else "error"),
                             "plan_time_s": t + i if ok else 1200.0,
                             "steps": steps + i if ok else 0,
                             "locomotion_feasible": ok and i % 2 == 0,
                             "locomotion_time_s": 100.0 if ok else math.nan})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("k, n", [(0, 10), (10, 10), (5, 10), (98, 100), (89, 100), (1, 3)])
def test_wilson_interval_matches_scipy(k, n):
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson_interval(k, n) == pytest.approx((ci.low, ci.high), abs=1e-9)


def test_wilson_interval_edge_cases():
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0
    assert all(math.isnan(x) for x in wilson_interval(0, 0))


def test_summary_statistics():
    s = summarize(runs())
    assert list(s["planner"]) == ["prt", "prt-v"]
    prt = s.iloc[0]
    assert (prt["runs"], prt["solved"], prt["timeouts"], prt["errors"]) == (10, 8, 1, 1)
    assert prt["success_ratio"] == 0.8
    ok_times = np.arange(8) + 10.0
    assert prt["time_mean_s"] == pytest.approx(ok_times.mean())           # solved runs only
    assert prt["time_std_s"] == pytest.approx(ok_times.std(ddof=1))
    assert prt["time_median_s"] == pytest.approx(np.median(ok_times))
    assert prt["steps_mean"] == pytest.approx(553.5)
    assert prt["time_mean_all_s"] == pytest.approx((ok_times.sum() + 2400) / 10)
    assert prt["locomotion_feasible_ratio"] == 0.5
    assert (prt["success_ci_low"], prt["success_ci_high"]) == \
        pytest.approx(wilson_interval(8, 10))


def test_markdown_is_in_the_papers_layout():
    md = format_summary(summarize(runs()), "markdown", time_limit_s=1200)
    lines = md.splitlines()
    assert lines[0].startswith("**Table I: ws1** (10 runs per planner, time limit 1200 s)")
    assert lines[2] == "|  | prt | prt-v (x_1 & 50%) |"
    body = "\n".join(lines)
    assert "| Success ratio | 80% | 100% |" in body
    assert "| Running time (sec) | 13.5(2.4) | 5.50(3.03) |" in body
    assert "| Total steps | 553.5(2.4) | 94.5(3.0) |" in body
    assert "Wilson" in body and "Median running time" in body
    assert any("solved runs" in line for line in lines[-3:])


def test_csv_has_one_row_per_planner():
    csv = format_summary(summarize(runs()), "csv")
    df = pd.read_csv(pd.io.common.StringIO(csv))
    assert list(df["planner"]) == ["prt", "prt-v"]
    assert {"success_ratio", "success_ci_low", "success_ci_high", "time_mean_s", "time_std_s",
            "time_median_s", "steps_mean", "steps_std"} <= set(df.columns)


def test_latex_is_ready_for_a_paper():
    tex = format_summary(summarize(runs()), "latex", time_limit_s=1200)
    assert "\\usepackage{booktabs}" in tex and "\\toprule" in tex and "\\bottomrule" in tex
    assert "\\begin{tabular}{lrr}" in tex
    assert "PRT & prt-v (x\\_1 \\& 50\\%)" in tex        # paper name, escaped label
    assert "Success ratio & 80\\,\\% & 100\\,\\%" in tex
    assert tex.count("\\begin{table}") == tex.count("\\end{table}") == 1
    assert tex_escape("a_b%c&d#e$f{g}~^\\") == \
        "a\\_b\\%c\\&d\\#e\\$f\\{g\\}\\textasciitilde{}\\textasciicircum{}\\textbackslash{}"


def test_sweep_has_one_row_per_grid_point_and_planner():
    s = summarize(runs(sweep=True))
    assert list(zip(s["grid_point"], s["planner"], strict=True)) == [
        ("alpha=0.3", "prt"), ("alpha=0.3", "prt-v"), ("alpha=0.5", "prt"),
        ("alpha=0.5", "prt-v")]
    md = format_summary(s, "markdown")
    assert "| alpha | planner | runs |" in md and "| 0.3 | prt | 10 | 80% |" in md
    table = [line for line in md.splitlines() if line.startswith("|")]
    assert len({line.count(" | ") for line in table if "--" not in line}) == 1
    assert table[1] == "|--:|:--|--:|--:|--:|--:|--:|--:|"         # one per column
    assert "\\begin{tabular}{rlrrrrrr}" in format_summary(s, "latex")
    assert grid_values("alpha=0.3,ratio_band=[0.7,1.3],prune_narrow=false") == \
        {"alpha": 0.3, "ratio_band": [0.7, 1.3], "prune_narrow": False}


def test_check_bars():
    df = runs()
    reqs = [parse_requirement("prt=0.9", "success"), parse_requirement("prt-v=100%", "success"),
            parse_requirement("prt-v (x_1 & 50%)=2", "mean_time"),
            parse_requirement("prt@ws1=600", "mean_steps")]
    out = check_results(df, reqs)
    assert [o.ok for o in out] == [False, True, False, True]
    assert out[0].message == "prt: success ratio 80% (8/10) < required 90%"
    assert "mean running time (s) 5.5 > required 2" in out[2].message
    assert out[3].message.startswith("prt on ws1: mean total steps 553.5 <= required 600")


@pytest.mark.parametrize("text, metric, words", [
    ("prt", "success", "expected PLANNER=VALUE"),
    ("prt=abc", "success", "not a number"),
    ("prt=1.5", "success", "ratio in [0, 1]"),
    ("prt=-1", "mean_time", "non-negative"),
])
def test_bad_requirements(text, metric, words):
    with pytest.raises(ConfigError, match=words.replace("[", r"\[").replace("]", r"\]")):
        parse_requirement(text, metric)


def test_check_names_unknown_planner():
    with pytest.raises(ConfigError, match="no runs of planner 'rrt'.*prt, prt-v"):
        check_results(runs(), [parse_requirement("rrt=0.5", "success")])


def test_check_in_a_sweep_folder_takes_each_grid_point_on_its_own():
    """A pooled mean passed a steps bar that two of four grid points missed."""
    df = runs(sweep=True)
    df.loc[df["grid_point"].eq("alpha=0.5") & df["planner"].eq("prt-v"), "steps"] += 100
    out = check_results(df, [parse_requirement("prt-v=150", "mean_steps")])
    assert [o.ok for o in out] == [True, False]
    assert out[0].message.startswith("prt-v at alpha=0.3: mean total steps 94.5 <= required")
    assert out[1].message.startswith("prt-v at alpha=0.5: mean total steps 194.5 > required")


def test_check_names_the_missing_workspace_not_the_planner():
    with pytest.raises(ConfigError, match=r"no runs of planner 'prt' on workspace 'ws9' in the "
                                          r"results \(workspaces: ws1\)"):
        check_results(runs(), [parse_requirement("prt@ws9=0.5", "success")])


def test_a_sweep_table_notes_only_the_rows_it_has():
    """Its footnote described executable-success and locomotion rows, which a sweep table
    does not have."""
    text = format_summary(summarize(runs(sweep=True)), "markdown")
    assert text.startswith("**Sweep: one row per grid point and planner**")
    assert text.rstrip().endswith("_Success ratio over all runs; running time and total "
                                  "steps: mean (std), and the median time, over the solved "
                                  "runs._")
    assert "Executable success" not in text and "Locomotion-feasible" not in text
