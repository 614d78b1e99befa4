"""Parts of the report page (:mod:`.html`): Table I in the paper's layout, the locomotion
part (tables, representative animation and strip) and the per-run links."""

from __future__ import annotations

import base64
from urllib.parse import quote

import pandas as pd

from prtv_bench.export import as_bool, as_float, condition_of, is_missing
from prtv_bench.report.common import _e, _fmt, _section, _table_html
from prtv_bench.results.folder import Results
from prtv_bench.results.store import saved_plan_path
from prtv_bench.results.tables import (
    _paper_rows,
    _sweep_align,
    _sweep_rows,
    is_sweep,
    runs_per_planner,
)

#: at most this many runs are listed with their links (all are counted)
MAX_RUN_ROWS = 3000


def paper_tables_html(summary: pd.DataFrame, *, time_limit_s: float | None = None) -> str:
    """Table I as in ``table1.md``: one table per workspace, metrics as rows and planners
    as columns (:func:`prtv_bench.results.tables._paper_rows`); a sweep's one table with a
    row per grid point and planner (``_sweep_rows``)."""
    if summary.empty:
        return '<p class="note">(empty)</p>'
    if is_sweep(summary):
        header, rows = _sweep_rows(summary)
        align = _sweep_align(header)
        return _grid_html("Sweep: one row per grid point and planner", header, rows, align)
    out = []
    limit = f", time limit {time_limit_s:g} s" if time_limit_s else ""
    for ws in dict.fromkeys(summary["workspace"]):
        block = summary[summary["workspace"] == ws]
        runs = sorted(set(block["runs"]))
        runs_txt = (runs_per_planner(runs[0]) if len(runs) == 1
                    else "runs: " + ", ".join(map(str, block["runs"])))
        header = ["", *block["label"].astype(str)]
        rows = [[name, *vals] for name, vals in _paper_rows(block)]
        out.append(_grid_html(f"Table I: {ws} ({runs_txt}{limit})", header, rows,
                              ["l"] + ["r"] * len(block)))
    return "".join(out)


def raw_table_html(table: pd.DataFrame) -> str:
    """``table1.csv`` as it is, but turned so that it fits the page: one table per
    workspace (per grid point in a sweep) with its columns as rows and a column per
    planner. A CSV of another layout (no ``label`` column) is shown as it is."""
    if table.empty or "label" not in table:
        return _table_html(table)
    gp = (table["grid_point"].astype(object).where(table["grid_point"].notna(), "")
          .astype(str) if "grid_point" in table
          else pd.Series([""] * len(table), index=table.index))
    keys = gp if gp.ne("").any() else table.get("workspace", gp).astype(str)
    out = []
    for key in dict.fromkeys(keys):
        block = table[keys == key].set_index("label")
        turned = block.drop(columns=[c for c in ("grid_point", "workspace") if c in block
                                     and block[c].astype(str).nunique() <= 1]).T
        turned.index.name = str(key) or "column"
        turned.columns = [str(c) for c in turned.columns]
        out.append(_table_html(turned.reset_index()))
    return "".join(out)


#: a Table I cell longer than this wraps (the numbers never are)
WRAP_CHARS = 24


def _grid_html(caption: str, header: list[str], rows: list[list[str]],
               align: list[str]) -> str:
    def cls(a: str) -> str:
        return ' class="t"' if a == "l" else ""

    head = "".join(f"<th{cls(a)}>{_e(h)}</th>" for h, a in zip(header, align, strict=True))
    def cell(j: int, c: str, a: str) -> str:
        # long text (violations by constraint) wraps inside its planner's column instead
        # of widening the table past the page (the metric names of column 0 wrap anyway)
        wide = ' class="wrap"' if j > 0 and len(str(c)) > WRAP_CHARS else cls(a)
        return f"<td{wide}>{_e(c)}</td>"

    body = "".join("<tr>" + "".join(cell(j, c, a) for j, (c, a) in
                                    enumerate(zip(row, align, strict=True))) + "</tr>"
                   for row in rows)
    return (f'<div class="scroll"><table class="paper"><caption>{_e(caption)}</caption>'
            f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>")


def locomotion_part(res: Results, *, animation: bool) -> str:
    from prtv_bench.report.locomotion import locomotion_media, locomotion_tables

    body = "<h3>Locomotion: can the truss roll the plans?</h3>"
    tables = locomotion_tables(res.runs)
    if not tables:
        body += ('<p class="note">No run of this folder was simulated (<code>simulate:</code> '
                 "in the run config), so locomotion feasibility is unknown.</p>")
        return f'<div class="part" id="locomotion">{body}</div>'
    body += ('<p class="note">Over the solved runs that were rolled by the keyframe gait: '
             "how many were locomotion-feasible, and how many runs broke each robot limit "
             "(a run counts once per constraint).</p>")
    for ws, table in tables:
        body += f"<h4>{_e(ws)}</h4>" + _table_html(table)
    if animation:
        media = locomotion_media(res.folder, res.runs, res.locomotion)
        body += _media_html(media)
    return f'<div class="part" id="locomotion">{body}</div>'


def _media_html(media) -> str:
    if media.run is None:
        return f'<p class="note">No animation: {_e(media.note)}.</p>'
    row = media.run
    cond = condition_of(row.get("condition"))
    who = (f"{row.get('planner_label') or row['planner']} on {row['workspace']}, condition "
           f"{'–' if cond is None else cond}, seed "
           f"{'' if is_missing(row.get('seed')) else row.get('seed')}")
    command = f"prtv-bench simulate {row['plan_file']} --animate run.gif --plot run.png"
    out = (f"<h4>A representative run: {_e(who)}</h4>"
           f'<p class="note">The run with the median number of steps of its planner'
           f"{', locomotion-feasible' if media.feasible else ''}; rolled again from "
           f"<code>{_e(str(row['plan_file']))}</code>. Reproduce (from the results folder):"
           f" <code>{_e(command)}</code></p>")
    if media.gif is None:
        return out + f'<p class="note">No animation: {_e(media.note)}.</p>'
    gif = base64.b64encode(media.gif).decode("ascii")
    strip = base64.b64encode(media.strip or b"").decode("ascii")
    out += (f'<figure class="wide"><img alt="locomotion animation" '
            f'src="data:image/gif;base64,{gif}"><figcaption>animation: overview, top view and '
            "perspective following the truss; red marks a violated limit</figcaption></figure>")
    if media.strip:
        out += (f'<figure class="wide"><img alt="locomotion snapshots" '
                f'src="data:image/png;base64,{strip}"><figcaption>snapshot strip (Fig. 7 '
                "style)</figcaption></figure>")
    return out


def runs_section(res: Results, base: str) -> str:
    from prtv_bench.plots.plan_pictures import designated_runs, picture_path

    runs = res.runs
    pictured = {str(r.get("run_id", "")) or str(r["plan_file"]): ws
                for ws, r in designated_runs(runs).items()}
    sweep = is_sweep(runs)
    body = (f'<p class="note">Every run with links to its plan file (docs/formats.md §4) '
            f"and, for the pictured run of each workspace, its plan picture. The links are "
            f"relative to this page{' (results folder ' + _e(base) + ')' if base else ''}."
            "</p>")
    shown = 0
    for ws in dict.fromkeys(runs["workspace"]):
        part = runs[runs["workspace"] == ws]
        rows = []
        for _, r in part.iterrows():
            if shown >= MAX_RUN_ROWS:
                break
            shown += 1
            key = str(r.get("run_id", "")) or str(r.get("plan_file", ""))
            links = []
            plan_file = "" if is_missing(r.get("plan_file")) else str(r.get("plan_file"))
            if saved_plan_path(res.folder, plan_file) is None:
                plan_file = ""          # a link only to a plans/*.json file of the folder
            if plan_file:
                links.append(f'<a href="{_e(base + quote(plan_file))}">plan</a>')
            if key in pictured and plan_file:
                pic = picture_path(res.folder, pictured[key]).relative_to(res.folder.resolve())
                links.append(f'<a href="{_e(base + quote(pic.as_posix()))}">picture</a>')
            feasible = r.get("locomotion_feasible")
            loco = "–" if is_missing(feasible) else ("feasible" if as_bool(feasible)
                                                      else "infeasible")
            cells = [str(r.get("planner_label") or r["planner"]),
                     "–" if condition_of(r.get("condition")) is None
                     else str(condition_of(r.get("condition"))),
                     "" if is_missing(r.get("seed")) else str(r.get("seed"))]
            if sweep:
                cells.append(str(r.get("grid_point") or ""))
            cells += [str(r["status"]), _fmt(as_float(r.get("plan_time_s"))),
                      "" if is_missing(r.get("steps")) else str(r.get("steps")), loco]
            rows.append("<tr>" + "".join(f'<td class="t">{_e(c)}</td>' for c in cells)
                        + f'<td class="t">{" ".join(links) or "–"}</td></tr>')
        head = ["planner", "condition", "seed"] + (["grid point"] if sweep else []) + \
            ["status", "time (s)", "steps", "locomotion", "files"]
        body += (f"<details><summary>{_e(ws)}: {len(part)} runs</summary>"
                 '<div class="scroll"><table><thead><tr>'
                 + "".join(f'<th class="t">{h}</th>' for h in head)
                 + f"</tr></thead><tbody>{''.join(rows)}</tbody></table></div></details>")
    if shown < len(runs):
        body += f'<p class="note">First {shown} of {len(runs)} runs listed.</p>'
    return _section("runs", "Runs: plan files and pictures", body)
