"""Table I and distribution figures: error bars that never go below zero and sweeps shown
per grid point, not pooled into one planner."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from prtv_bench.plots.results import (
    mean_std_bars,
    plot_distributions,
    plot_success_vs_time,
    plot_table1,
)
from prtv_bench.results.tables import summarize


def _runs(spread: bool) -> pd.DataFrame:
    """Skewed times (a few slow runs): the std exceeds the mean, so mean - std < 0."""
    slow = [0.01, 0.02, 3.0, 0.05, 0.01, 2.5]
    fast = [0.2, 0.3, 0.25, 0.22, 0.5, 0.01]
    rows = []
    for ws in ("ws1", "ws2"):
        for planner, times in (("PRT", [t * (20 if spread else 1) for t in slow]),
                               ("PRT-V", fast)):
            for t, steps in zip(times, (1, 2, 600, 3, 1, 500), strict=True):
                rows.append({"planner": planner, "planner_label": planner, "workspace": ws,
                             "status": "solved", "plan_time_s": t, "steps": steps})
    return pd.DataFrame(rows)


def test_mean_std_bars_stop_at_the_floor():
    bars = mean_std_bars(np.array([1.0, 0.2, np.nan]), np.array([0.5, 0.6, 1.0]))
    np.testing.assert_allclose(bars, [[0.5, 0.2, 0.0], [0.5, 0.6, 0.0]])
    assert (np.array([1.0, 0.2]) - bars[0, :2] >= 0).all()


@pytest.mark.parametrize("spread", [False, True])
def test_no_error_bar_extends_below_zero(spread):
    summary = summarize(_runs(spread))
    assert (summary["time_mean_s"] < summary["time_std_s"]).any()    # would go below 0
    assert (summary["steps_mean"] < summary["steps_std"]).any()
    fig = plot_table1(summary)
    ax_t, ax_n = fig.axes[1], fig.axes[2]
    assert (ax_t.get_yscale() == "log") is spread     # PRT's seconds beside PRT-V's tenths
    for ax in (ax_t, ax_n):
        lows = [seg[:, 1].min() for c in ax.containers if hasattr(c, "lines")
                for col in c.lines[2] for seg in col.get_segments()]
        assert lows and min(lows) >= 0.0
        assert ax.get_ylim()[0] >= 0.0
    for ax in fig.axes[:3]:                              # nothing clipped: short labels
        assert len(ax.get_ylabel()) <= 30


def _sweep(planners=("prt-v",)) -> pd.DataFrame:
    rng = np.random.default_rng(1)
    rows = []
    for planner in planners:
        for alpha in (0.3, 0.5):
            for mix in (0.1, 0.3):
                for _seed in range(3):
                    rows.append({"planner": planner, "planner_label": planner,
                                 "workspace": "ws1", "status": "solved",
                                 "grid_point": f"alpha={alpha},mixing_factor={mix}",
                                 "plan_time_s": float(rng.uniform(0.1, 1.0)),
                                 "steps": int(rng.integers(50, 120)), "time_limit_s": 10.0})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("planners", [("prt-v",), ("prt-v", "prt-va")])
def test_sweep_plots_have_one_group_per_grid_point(planners):
    df = _sweep(planners)
    n_groups = 4 * len(planners)
    fig = plot_distributions(df)
    for ax in fig.axes:
        labels = [t.get_text() for t in ax.get_xticklabels()]
        assert len(labels) == n_groups == len(set(labels))
        assert any("alpha=0.3" in lab and "mixing_factor=0.1" in lab for lab in labels)
        if len(planners) > 1:
            assert any("prt-va" in lab for lab in labels)
    fig = plot_success_vs_time(df)
    curves = [line for line in fig.axes[0].get_lines() if line.get_label()[:1] != "_"]
    assert len(curves) == n_groups
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert len(set(legend)) == n_groups
    # a plain run keeps one group per planner
    plain = df.drop(columns="grid_point")
    labels = [t.get_text() for t in plot_distributions(plain).axes[0].get_xticklabels()]
    assert labels == list(dict.fromkeys(planners))
