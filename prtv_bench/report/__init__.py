"""Reports of a results folder: :mod:`.html` writes the self-contained HTML page of
``prtv-bench report``."""

from prtv_bench.report.html import (
    PlannerComparison,
    compare_planners,
    planner_summary,
    render_report,
    write_report,
)

__all__ = ["PlannerComparison", "compare_planners", "planner_summary", "render_report",
           "write_report"]
