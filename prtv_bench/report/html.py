"""``prtv-bench report RESULTS --out report.html``: one self-contained HTML page.

Sections (each an ``<section id=...>``, linked from the page's navigation bar):

- ``config``: the resolved config of ``meta.json`` (:class:`~prtv_bench.results.meta.Meta`),
  package version, status, seeds, time stamps, machine;
- ``table1``: Table I in the paper's layout (metrics as rows, planners as columns, one
  table per workspace; one row per grid point and planner in a sweep), made by the code
  that writes ``table1.md`` (:mod:`prtv_bench.results.tables`), with every column of
  ``table1.csv`` folded away below it, and a per-planner summary computed from the runs
  with Table I's statistics (success, median / mean time, steps, path length:
  :func:`~prtv_bench.results.tables.run_stats`); then its ``locomotion`` part
  (``id="locomotion"``: feasibility and violations by constraint per planner, and the GIF
  and snapshot strip of a representative solved run, rolled again from its plan file:
  :mod:`.locomotion`);
- ``peers``: PRT-V beside OMPL RRT-Connect on the same (workspace, condition, seed) runs:
  median plan time of each and their ratio (only when both planners are in the folder);
- ``figures``: every PNG of ``figures/`` except the sweep's, embedded as data URIs;
- ``sweep``: the sweep heat maps (figures whose name has ``heat`` or ``sweep``, or that lie
  in ``figures/sweep/``) and the sweep grid, only when present;
- ``failures``: every run that did not succeed, with its status and reason;
- ``runs`` (when the folder has plan files): every run, per workspace, with links to its
  plan file and, for the pictured run, its plan picture.

Everything but those links is inline (CSS, images, the animation): the file can be mailed
or archived on its own; the links work beside the results folder. All text from the
results folder is HTML-escaped. The page fits a 1,280 px wide window: no table is wider
than the page (a wide one scrolls inside its box).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd

from prtv_bench import __version__
from prtv_bench.export import (
    as_bool,
    as_float,
    condition_of,
    failure_reason,
    is_missing,
    parameter_columns,
    write_output,
)
from prtv_bench.report.common import _e, _figure, _fmt, _section, _short, _table_html
from prtv_bench.report.parts import (
    locomotion_part,
    paper_tables_html,
    raw_table_html,
    runs_section,
)
from prtv_bench.results.folder import Results, load_results
from prtv_bench.results.layout import FIGURES_DIR, META_FILE, TABLE_CSV_FILE, TABLE_MD_FILE
from prtv_bench.results.tables import (
    NOTE,
    run_stats,
    summarize,
)

#: at most this many failed runs are listed one by one (all are counted)
MAX_FAILURE_ROWS = 500

SECTIONS = (("config", "Config"), ("table1", "Table I"), ("peers", "PRT-V vs OMPL"),
            ("figures", "Figures"), ("sweep", "Sweep"), ("failures", "Failed runs"))
#: the navigation bar: the sections, plus the locomotion part of Table I and the runs
NAV = (("config", "Config"), ("table1", "Table I"), ("locomotion", "Locomotion"),
       ("peers", "PRT-V vs OMPL"), ("figures", "Figures"), ("sweep", "Sweep"),
       ("failures", "Failed runs"), ("runs", "Runs"))

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:0;
color:#1d2330;background:#f6f7f9;line-height:1.4}
header{background:#1f3b5a;color:#fff;padding:18px 28px}
header h1{margin:0 0 4px;font-size:1.5em}
header p{margin:2px 0;opacity:.9}
nav{position:sticky;top:0;background:#274b72;padding:6px 28px;z-index:2}
nav a{color:#fff;text-decoration:none;margin-right:18px;font-weight:600}
main{padding:8px 28px 40px;max-width:1280px;box-sizing:border-box}
code{word-break:break-all}
h3{margin:16px 0 6px}
.part{border-top:1px solid #dde1e7;margin-top:18px}
section{background:#fff;border:1px solid #dde1e7;border-radius:6px;margin:18px 0;
padding:12px 20px 18px}
h2{border-bottom:2px solid #274b72;padding-bottom:4px;margin-top:6px}
.scroll{overflow-x:auto;max-width:100%}
table{border-collapse:collapse;margin:8px 0;font-size:.9em}
th,td{border:1px solid #cfd5dd;padding:4px 8px;text-align:right}
th{background:#eef1f5}
td.t,th.t{text-align:left}
table.paper caption{text-align:left;font-weight:600;padding:4px 0}
table.paper td{white-space:nowrap}
table.paper th{max-width:11em;white-space:normal}
table.paper td.t{white-space:normal;min-width:14em}
table.paper td.wrap{white-space:normal;min-width:8em;max-width:14em;text-align:left;
font-size:.9em}
details{margin:8px 0}
summary{cursor:pointer;color:#274b72;font-weight:600}
pre{background:#f0f2f5;padding:10px;overflow:auto;max-height:420px;font-size:.85em;
white-space:pre-wrap;word-break:break-word}
figure{display:inline-block;margin:10px 14px 10px 0;vertical-align:top;max-width:100%}
figure.wide{display:block}
figure img{max-width:100%;border:1px solid #dde1e7}
figcaption{font-size:.9em;color:#4a5568;text-align:center}
.ratio{font-size:1.5em;font-weight:700;color:#1f3b5a}
.note{color:#4a5568;font-size:.92em}
.bad{color:#a02020;font-weight:600}
"""


@dataclass(frozen=True)
class PlannerComparison:
    """Median plan time of planner ``a`` over that of ``b`` on the instances both ran."""

    a: str
    b: str
    matched_runs: int      # (workspace, condition, seed) keys both planners ran
    runs_a: int            # runs of a on those keys (more than matched_runs in a sweep)
    runs_b: int
    median_a_s: float
    median_b_s: float
    solved_a: int
    solved_b: int

    @property
    def ratio(self) -> float:
        return self.median_a_s / self.median_b_s if self.median_b_s > 0 else math.inf


def _keyed(runs: pd.DataFrame, planner: str) -> pd.DataFrame:
    part = runs[runs["planner"] == planner]
    return pd.DataFrame({
        "key": [(str(w), condition_of(c), as_float(s))
                for w, c, s in zip(part["workspace"], part["condition"], part["seed"],
                                   strict=True)],
        "t": [as_float(v) for v in part["plan_time_s"]],
        "ok": [bool(as_bool(v)) for v in part["success"]],
    }).dropna(subset=["t"])


def compare_planners(runs: pd.DataFrame, a: str = "prt-v", b: str = "ompl-rrtconnect", *,
                     workspace: str | None = None) -> PlannerComparison | None:
    """Compare ``a`` and ``b`` on the (workspace, condition, seed) keys both ran: the median
    of each over all its runs on those keys, whatever their status (a timeout counts with
    its time; in a sweep every grid point counts). None when they share no key."""
    df = runs if workspace is None else runs[runs["workspace"] == workspace]
    ka, kb = _keyed(df, a), _keyed(df, b)
    common = set(ka["key"]) & set(kb["key"])
    if not common:
        return None
    ka, kb = ka[ka["key"].isin(common)], kb[kb["key"].isin(common)]
    return PlannerComparison(a, b, len(common), len(ka), len(kb), float(ka["t"].median()),
                             float(kb["t"].median()), int(ka["ok"].sum()), int(kb["ok"].sum()))


def planner_summary(runs: pd.DataFrame) -> pd.DataFrame:
    """Per planner (over all its workspaces and grid points): runs, solved, success ratio,
    plan time median / mean (std), steps mean (std) and median path length, with Table I's
    definitions (:func:`prtv_bench.results.tables.run_stats`: solved = status ``solved``;
    times, steps and path length over the solved runs)."""
    out = []
    for planner in dict.fromkeys(runs["planner"]):
        s = run_stats(runs[runs["planner"] == planner])
        out.append({
            "planner": planner, "runs": s["runs"], "solved": s["solved"],
            "success": f"{s['success_ratio']:.0%}" if s["runs"] else "",
            "median time (s)": _fmt(s["time_median_s"]),
            "time mean (std) (s)": f"{_fmt(s['time_mean_s'])} ({_fmt(s['time_std_s'])})",
            "steps mean (std)": f"{_fmt(s['steps_mean'], 1)} ({_fmt(s['steps_std'], 1)})",
            "median path length (m)": _fmt(s["path_length_median_m"], 2),
        })
    return pd.DataFrame(out)


# ---------------------------------------------------------------------------- the page
def write_report(results: str | Path | Results, out: str | Path, *,
                 animation: bool = True) -> Path:
    """Write the report of ``results`` to ``out``; ConfigError for a bad folder or an
    unwritable ``out``. The links to plan files and pictures are relative to ``out``.
    ``animation``: roll a representative run again for the locomotion GIF and strip (a few
    seconds; see :mod:`.locomotion`)."""
    res = results if isinstance(results, Results) else load_results(results)
    return write_output(out, render_report(res, link_base=link_base(res.folder, out),
                                           animation=animation))


def link_base(folder: Path, out: str | Path) -> str:
    """The results folder as seen from the page at ``out``: ``""`` when the page is in it,
    else a relative path ending in ``/``."""
    rel = os.path.relpath(Path(folder).resolve(), Path(out).resolve().parent)
    return "" if rel == "." else rel.replace(os.sep, "/") + "/"


def render_report(res: Results, *, link_base: str = "", animation: bool = True) -> str:
    """The page. ``link_base``: the results folder relative to the page (default: the page
    is inside it)."""
    runs = res.runs
    figures = [f for f in res.figures if not _is_media(f, res.folder)]
    sweep_figs = [f for f in figures if _is_sweep_figure(f, res.folder)]
    other_figs = [f for f in figures if f not in sweep_figs]
    has_sweep = bool(sweep_figs) or bool(res.config.get("sweep"))
    has_runs = "plan_file" in runs and bool(
        runs["plan_file"].astype(object).where(runs["plan_file"].notna(), "").astype(str)
        .ne("").any())
    sections = [_config_section(res), _table1_section(res, animation=animation),
                _peers_section(runs), _figures_section(other_figs, res.folder)]
    if has_sweep:
        sections.append(_sweep_section(res, sweep_figs))
    sections.append(_failures_section(runs))
    if has_runs:
        sections.append(runs_section(res, link_base))
    nav = "".join(f'<a href="#{sid}">{title}</a>' for sid, title in NAV
                  if (sid != "sweep" or has_sweep) and (sid != "runs" or has_runs))
    planners = ", ".join(dict.fromkeys(runs["planner"])) or "none"
    workspaces = ", ".join(sorted(set(runs["workspace"]))) or "none"
    name = res.config.get("name") or res.folder.resolve().name
    now = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>prtv-bench report: {_e(name)}</title>
<style>{CSS}</style></head>
<body>
<header><h1>prtv-bench report: {_e(name)}</h1>
<p>Results folder <code>{_e(str(res.folder))}</code> ({_e(res.source)}), {len(runs)} runs;
planners {_e(planners)}; workspaces {_e(workspaces)}.</p>
<p>Generated {now} by prtv-bench {_e(__version__)}.</p></header>
<nav>{nav}</nav>
<main>
{"".join(sections)}
</main></body></html>
"""


def _config_section(res: Results) -> str:
    meta = res.meta
    if not res.has_meta:
        body = f'<p class="note">No {META_FILE} in this folder.</p>'
    else:
        facts = [(label, value) for label, value in (
            ("package version", meta.prtv_bench_version), ("status", meta.status),
            ("seeds", meta.seeds), ("config fingerprint", meta.fingerprint),
            ("started", meta.started), ("updated", meta.updated),
            ("runs recorded", meta.runs_recorded), ("runs expected", meta.runs_expected),
            ("wall time (s)", meta.wall_time_s)) if value not in (None, "", [], {})]
        cfg = res.config
        for key in ("time_limit_s", "jobs", "seeds", "out"):
            if key in cfg:
                facts.append((f"config {key}", cfg[key]))
        rows = "".join(f'<tr><th class="t">{_e(k)}</th><td class="t">{_e(_short(v))}</td></tr>'
                       for k, v in facts)
        body = (f"<table>{rows}</table>" if rows else "")
        body += ("<details><summary>Resolved config</summary><pre>"
                 + _e(json.dumps(cfg if cfg else meta.to_dict(), indent=2, sort_keys=True,
                                 default=str))
                 + "</pre></details>")
        if meta.machine:
            body += ("<details><summary>Machine</summary><pre>"
                     + _e(json.dumps(meta.machine, indent=2, sort_keys=True, default=str))
                     + "</pre></details>")
    return _section("config", "Config", body)


def _table1_section(res: Results, *, animation: bool = True) -> str:
    table_csv = res.folder / TABLE_CSV_FILE
    table_md = res.folder / TABLE_MD_FILE
    summary = summarize(res.runs)
    body = ""
    if len(res.runs):
        body += paper_tables_html(summary, time_limit_s=res.time_limit_s)
        body += f'<p class="note">{_e(NOTE)} Same layout as {TABLE_MD_FILE}.</p>'
    else:
        body += '<p class="note">No runs recorded.</p>'
    if table_csv.is_file():
        try:
            table = pd.read_csv(table_csv)
            body += (f"<details><summary>All columns of Table I ({TABLE_CSV_FILE}), "
                     f"per workspace</summary>{raw_table_html(table)}</details>")
        except (OSError, ValueError, pd.errors.ParserError) as err:
            body += f'<p class="bad">{TABLE_CSV_FILE} unreadable: {_e(str(err))}</p>'
    elif table_md.is_file():
        body += (f"<details><summary>Table I ({TABLE_MD_FILE})</summary><pre>"
                 + _e(table_md.read_text("utf-8")) + "</pre></details>")
    else:
        body += (f'<p class="note">No {TABLE_CSV_FILE} in this folder; the tables here are '
                 "computed from the runs.</p>")
    body += "<h3>Summary by planner (computed from the runs)</h3>"
    body += _table_html(planner_summary(res.runs)) if len(res.runs) else \
        '<p class="note">No runs recorded.</p>'
    body += ('<p class="note">Steps are support polygons for prt / prt-stopover / prt-v and '
             "waypoints of the disk robot's path for ompl-* planners. As in Table I, a run "
             "is solved when its status is solved, and times, steps and path length are over "
             "the solved runs.</p>")
    if "locomotion_feasible" in res.runs and res.runs["locomotion_feasible"].notna().any():
        from prtv_bench.results.tables import locomotion_note

        body += f'<p class="note">{_e(locomotion_note(res.locomotion))}</p>'
    body += locomotion_part(res, animation=animation)
    return _section("table1", "Table I", body)


def _peers_section(runs: pd.DataFrame) -> str:
    overall = compare_planners(runs)
    if overall is None:
        have = set(runs["planner"])
        missing = [p for p in ("prt-v", "ompl-rrtconnect") if p not in have]
        text = ("this folder has no run of " + " or ".join(missing) if missing
                else "prt-v and ompl-rrtconnect share no (workspace, condition, seed)")
        return _section("peers", "PRT-V vs OMPL RRT-Connect",
                        f'<p class="note">No comparison: {_e(text)}.</p>')
    rows = []
    for ws in sorted(set(runs["workspace"])):
        c = compare_planners(runs, workspace=ws)
        if c is not None:
            rows.append({"workspace": ws, "instances x seeds": c.matched_runs,
                         "PRT-V runs": c.runs_a, "RRT-Connect runs": c.runs_b,
                         "PRT-V median (s)": _fmt(c.median_a_s),
                         "RRT-Connect median (s)": _fmt(c.median_b_s),
                         "ratio": _fmt(c.ratio, 3), "PRT-V solved": c.solved_a,
                         "RRT-Connect solved": c.solved_b})
    body = (f'<p>Median plan time of PRT-V / median plan time of OMPL RRT-Connect, over the '
            f"{overall.matched_runs} (workspace, condition, seed) keys both planners ran "
            f"({overall.runs_a} and {overall.runs_b} runs):</p>"
            f'<p class="ratio">{_fmt(overall.median_a_s)} s / {_fmt(overall.median_b_s)} s = '
            f"{_fmt(overall.ratio, 3)}</p>" + _table_html(pd.DataFrame(rows))
            + '<p class="note">Every run on those keys counts, whatever its status (a timeout '
              "with its time; in a sweep, every grid point). RRT-Connect plans the centre of "
              f"a disk robot ({_e(_disk_radius_text(runs))}); PRT-V plans support "
              "polygons.</p>")
    return _section("peers", "PRT-V vs OMPL RRT-Connect", body)


def _disk_radius_text(runs: pd.DataFrame) -> str:
    cols = [c for c, name in parameter_columns(runs.columns).items() if name == "disk_radius_m"]
    rows = runs[runs["planner"] == "ompl-rrtconnect"]
    values = [v for c in cols for v in (as_float(x) for x in rows[c]) if v is not None]
    if not values:
        return "radius not recorded in the runs; default 0.1355 m: L_min/sqrt(3) + 0.1 L_min"
    lo, hi = min(values), max(values)
    return f"radius {lo:.4f} m" if hi - lo < 1e-12 else f"radius {lo:.4f}-{hi:.4f} m"


def _figures_section(figures: list[Path], folder: Path) -> str:
    if not figures:
        return _section("figures", "Figures",
                        f'<p class="note">No figures in this folder ({FIGURES_DIR}/*.png).</p>')
    return _section("figures", "Figures",
                    "".join(_figure(f, folder) for f in sorted(figures, key=_figure_rank)))


#: the Figures section's order: Table I, distributions, success vs time, plan pictures
_FIGURE_ORDER = ("table1", "distributions", "success_vs_time", "plan_")


def _figure_rank(path: Path) -> tuple[int, str]:
    name = path.stem
    rank = next((k for k, p in enumerate(_FIGURE_ORDER) if name.startswith(p)),
                len(_FIGURE_ORDER))
    return rank, str(path)


def _sweep_section(res: Results, figures: list[Path]) -> str:
    body = ""
    grid = res.config.get("sweep")
    if grid:
        body += "<h3>Grid</h3><pre>" + _e(json.dumps(grid, indent=2, default=str)) + "</pre>"
    body += "".join(_figure(f, res.folder) for f in figures) if figures else \
        f'<p class="note">No sweep heat maps in {FIGURES_DIR}/.</p>'
    return _section("sweep", "Sweep heat maps", body)


def _failures_section(runs: pd.DataFrame) -> str:
    ok = runs["success"].map(lambda v: bool(as_bool(v))) & (runs["status"] == "solved")
    bad = runs[~ok]
    if bad.empty:
        body = f"<p>All {len(runs)} runs solved.</p>" if len(runs) else \
            '<p class="note">No runs recorded.</p>'
        return _section("failures", "Failed runs", body)
    counts = (bad.groupby(["planner", "status"], sort=False).size()
              .rename("runs").reset_index())
    table = pd.DataFrame({
        "planner": bad["planner"], "workspace": bad["workspace"],
        "condition": [condition_of(v) if condition_of(v) is not None else ""
                      for v in bad["condition"]],
        "seed": ["" if is_missing(v) else v for v in bad["seed"]],
        "status": bad["status"],
        "plan time (s)": [_fmt(as_float(v)) for v in bad["plan_time_s"]],
        "reason": [failure_reason(r) for _, r in bad.iterrows()],
    })
    body = (f"<p>{len(bad)} of {len(runs)} runs did not succeed.</p>"
            + _table_html(counts))
    shown = table.head(MAX_FAILURE_ROWS)
    body += _table_html(shown)
    if len(table) > len(shown):
        body += f'<p class="note">First {len(shown)} of {len(table)} listed.</p>'
    return _section("failures", "Failed runs", body)


# ---------------------------------------------------------------------------- helpers
def _is_media(path: Path, folder: Path) -> bool:
    """Animation frames or strips kept under ``figures/locomotion/`` are not figures of
    the Figures section."""
    return path.is_relative_to(folder) and "locomotion" in path.relative_to(folder).parts[:-1]


def _is_sweep_figure(path: Path, folder: Path) -> bool:
    name = path.stem.lower()
    parts = [p.lower() for p in path.relative_to(folder).parts[:-1]] \
        if path.is_relative_to(folder) else []
    return "heat" in name or "sweep" in name or "sweep" in parts


__all__ = ["NAV", "PlannerComparison", "SECTIONS", "compare_planners", "link_base",
           "paper_tables_html", "planner_summary", "render_report", "write_report"]
