"""Table I leads with executable success (solved and locomotion-feasible, over all runs)."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from prtv_bench.results.tables import format_summary, summarize, wilson_interval


def rows(simulated: bool = True) -> pd.DataFrame:
    out = []
    for i in range(10):
        solved = i < 8                       # 8 solved, 2 timeouts
        feasible = solved and i < 6          # 6 of the 8 solved plans roll
        out.append({
            "planner": "prt-v", "planner_label": "PRT-V", "workspace": "ws1",
            "condition": i, "seed": 0, "status": "solved" if solved else "timeout",
            "plan_time_s": 1.0 if solved else 1200.0, "steps": 90 if solved else 0,
            "path_length_m": 60.0 if solved else math.nan,
            "locomotion_feasible": (feasible if solved else None) if simulated else None,
            "locomotion_time_s": 3000.0 if solved and simulated else math.nan,
            "locomotion_time_per_m": 50.0 + i if solved and simulated else math.nan,
            "locomotion_member_travel_m": 900.0 if solved and simulated else math.nan,
            "locomotion_landings": 89 if solved and simulated else None,
            "locomotion_violated": ("node_angle:3;stability:1" if solved and not feasible
                                    and simulated else ""),
        })
    return pd.DataFrame(out)


def test_executable_ratio_counts_solved_and_feasible_over_all_runs():
    s = summarize(rows()).iloc[0]
    assert s["success_ratio"] == 0.8
    assert s["executable_ratio"] == 0.6
    assert (s["executable_ci_low"], s["executable_ci_high"]) == pytest.approx(
        wilson_interval(6, 10))
    assert s["locomotion_feasible_ratio"] == 0.75          # among the solved runs
    assert s["locomotion_time_per_m_median"] == pytest.approx(53.5)
    assert s["locomotion_landings_mean"] == 89
    assert s["locomotion_violated_runs"] == "node_angle 2, stability 2"


def test_markdown_table_starts_with_executable_success_and_explains_it():
    md = format_summary(summarize(rows()), "markdown")
    body = [line for line in md.splitlines() if line.startswith("| ")]
    assert body[1].startswith("| Executable success ratio | 60% |")
    assert body[3].startswith("| Success ratio | 80% |")
    assert "| Locomotion time per metre (s/m), median | 53.5 |" in md
    assert "| Runs with violations, by constraint | node_angle 2, stability 2 |" in md
    assert "Locomotion-feasible: the keyframe gait" in md and "assumptions" in md
    assert "3.5 m" in md or "0.1-3.5 m" in md


def test_unsimulated_runs_have_no_executable_ratio_and_no_locomotion_note():
    s = summarize(rows(simulated=False)).iloc[0]
    assert math.isnan(s["executable_ratio"])
    md = format_summary(summarize(rows(simulated=False)), "markdown")
    assert "| Executable success ratio | – |" in md
    assert "Locomotion-feasible:" not in md


def test_the_note_names_overridden_limits():
    md = format_summary(summarize(rows()), "markdown",
                        locomotion={"max_member_length_m": 4.0})
    assert "0.1-4 m" in md
