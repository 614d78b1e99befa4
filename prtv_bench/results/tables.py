"""Table I from a table of runs: success ratio, running time mean (std), total steps
mean (std) per planner, in the paper's layout; plus the 95 % Wilson interval of each success
ratio and median times; Markdown, CSV and LaTeX; and the pass/fail bars of ``check``.

Definitions (the paper leaves them implicit):

- *success ratio* = solved runs / all runs. A run that timed out, failed (no roadmap path,
  iteration budget) or hit an error counts as not solved; errors are also listed apart.
- *running time* and *total steps*: mean (sample std, ddof 1) over the **solved** runs; a
  failed run has no trajectory, and its time is only the censoring limit. The median
  running time is over the solved runs too; ``time_mean_all_s`` (CSV) is over all runs.
  The median path length (HTML report) is over the solved runs.
- *executable success ratio* = runs that are solved **and** locomotion-feasible (the
  keyframe gait rolls the plan with no limit violated) / all runs; it leads Table I, since a
  plan the robot cannot roll is no success to the robot. NaN when the runs were not
  simulated.
- Locomotion rows (over the solved, simulated runs): feasible ratio, mean locomotion time,
  median time per metre of centre path, mean member travel Σ|ΔL|, mean landings, and how
  many runs violated each constraint.
- The 95 % interval of a ratio k/n is Wilson's score interval (good at small n and at
  ratios near 0 or 1, unlike the normal approximation).

Grouping: one row per (workspace, planner) for a plain run; a sweep has one row per
(grid point, planner), over all of its workspaces.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from prtv_bench.errors import ConfigError

Z95 = 1.959963984540054
FORMATS = ("markdown", "csv", "latex")

PAPER_NAMES = {"prt": "PRT", "prt-stopover": "PRT w/ stopover", "prt-v": "PRT-V"}

SUMMARY_COLUMNS = [
    "grid_point", "workspace", "planner", "label", "runs", "solved", "timeouts", "failed",
    "errors", "success_ratio", "success_ci_low", "success_ci_high", "time_mean_s",
    "time_std_s", "time_median_s", "time_mean_all_s", "steps_mean", "steps_std",
    "steps_median", "executable_ratio", "executable_ci_low", "executable_ci_high",
    "locomotion_feasible_ratio", "locomotion_time_mean_s", "locomotion_time_per_m_median",
    "locomotion_member_travel_mean_m", "locomotion_landings_mean", "locomotion_violated_runs",
]


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of the proportion k/n (``(nan, nan)`` for n = 0)."""
    if n <= 0:
        return math.nan, math.nan
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if k == 0 else max(0.0, centre - half)     # exact at the ends
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


# =================================================================== statistics
def run_stats(sub: pd.DataFrame) -> dict[str, Any]:
    """The summary statistics of a group of runs (the definitions of the module docstring):
    the one place that computes them, for Table I, ``check`` and the HTML report."""
    n = len(sub)
    status = sub["status"].astype(str)
    solved_mask = status.eq("solved").to_numpy()
    k = int(solved_mask.sum())
    lo, hi = wilson_interval(k, n)
    times = pd.to_numeric(sub["plan_time_s"], errors="coerce").to_numpy(dtype=float)
    steps = pd.to_numeric(sub["steps"], errors="coerce").to_numpy(dtype=float)
    t_ok = times[solved_mask]
    s_ok = steps[solved_mask]
    t_ok = t_ok[np.isfinite(t_ok)]
    s_ok = s_ok[np.isfinite(s_ok)]
    out: dict[str, Any] = {
        "runs": n, "solved": k,
        "timeouts": int(status.eq("timeout").sum()),
        "failed": int(status.eq("failed").sum()),
        "errors": int(status.eq("error").sum()),
        "success_ratio": k / n if n else math.nan,
        "success_ci_low": lo, "success_ci_high": hi,
        "time_mean_s": _mean(t_ok), "time_std_s": _std(t_ok),
        "time_median_s": float(np.median(t_ok)) if len(t_ok) else math.nan,
        "time_mean_all_s": _mean(times[np.isfinite(times)]),
        "steps_mean": _mean(s_ok), "steps_std": _std(s_ok),
        "steps_median": float(np.median(s_ok)) if len(s_ok) else math.nan,
        "path_length_median_m": _median(_column(sub, "path_length_m", solved_mask)),
    }
    out.update(_locomotion_stats(sub, solved_mask))
    return out


def _column(sub: pd.DataFrame, name: str, mask: np.ndarray) -> np.ndarray:
    if name not in sub:
        return np.zeros(0)
    x = pd.to_numeric(sub[name], errors="coerce").to_numpy(dtype=float)[mask]
    return x[np.isfinite(x)]


def _locomotion_stats(sub: pd.DataFrame, solved_mask: np.ndarray) -> dict[str, Any]:
    """Executable success and the locomotion rows (see the module docstring)."""
    n = len(sub)
    out: dict[str, Any] = {}
    feasible = (sub["locomotion_feasible"] if "locomotion_feasible" in sub
                else pd.Series([None] * n, index=sub.index))
    simulated = feasible.notna().to_numpy() & solved_mask
    f = feasible[simulated].astype(bool)
    out["locomotion_feasible_ratio"] = float(f.mean()) if len(f) else math.nan
    if simulated.any() or not solved_mask.any():
        k = int(f.sum())
        lo, hi = wilson_interval(k, n)
        out.update(executable_ratio=k / n if n else math.nan, executable_ci_low=lo,
                   executable_ci_high=hi)
    else:  # solved runs that were not simulated: executability unknown
        out.update(executable_ratio=math.nan, executable_ci_low=math.nan,
                   executable_ci_high=math.nan)
    out["locomotion_time_mean_s"] = _mean(_column(sub, "locomotion_time_s", simulated))
    per_m = _column(sub, "locomotion_time_per_m", simulated)
    out["locomotion_time_per_m_median"] = float(np.median(per_m)) if len(per_m) else math.nan
    out["locomotion_member_travel_mean_m"] = _mean(
        _column(sub, "locomotion_member_travel_m", simulated))
    out["locomotion_landings_mean"] = _mean(_column(sub, "locomotion_landings", simulated))
    counts: dict[str, int] = {}
    if "locomotion_violated" in sub:
        for text in sub["locomotion_violated"][simulated]:
            for part in str(text or "").split(";"):
                name = part.split(":")[0].strip()
                if name:
                    counts[name] = counts.get(name, 0) + 1
    out["locomotion_violated_runs"] = ", ".join(f"{k} {v}" for k, v in
                                                sorted(counts.items(), key=lambda kv: -kv[1]))
    return out


def _mean(x: np.ndarray) -> float:
    return float(np.mean(x)) if len(x) else math.nan


def _median(x: np.ndarray) -> float:
    return float(np.median(x)) if len(x) else math.nan


def _std(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if len(x) > 1 else math.nan


def _ordered_unique(values: Iterable[Any]) -> list[Any]:
    return list(dict.fromkeys(values))


def is_sweep(df: pd.DataFrame) -> bool:
    return "grid_point" in df and df["grid_point"].fillna("").astype(str).ne("").any()


def with_keys(runs: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``runs`` with the columns every table is keyed by: ``grid_point`` (text,
    "" outside sweeps) and ``planner_label`` (the planner's name when absent)."""
    df = runs.copy()
    if "grid_point" not in df:
        df["grid_point"] = ""
    df["grid_point"] = df["grid_point"].fillna("").astype(str)
    if "planner_label" not in df:
        df["planner_label"] = df["planner"]
    return df


def _peer_label(sub: pd.DataFrame) -> str:
    """The planner's label; a disk-robot peer's (an OMPL planner or a variant of one: the
    runs that record ``param_disk_radius_m``) with the disk radius it planned for, which
    the comparison with the truss planners depends on."""
    label = str(sub["planner_label"].iloc[0])
    if "param_disk_radius_m" not in sub:
        return label
    radius = pd.to_numeric(sub["param_disk_radius_m"], errors="coerce").dropna()
    if radius.empty:
        return label
    lo, hi = float(radius.min()), float(radius.max())
    if hi - lo < 1e-12:
        return f"{label} (disk r = {lo:.4f} m)"
    return f"{label} (disk r = {lo:.4f}-{hi:.4f} m)"


def summarize(df: pd.DataFrame, *, sweep: bool | None = None) -> pd.DataFrame:
    """One row per (workspace, planner), or per (grid point, planner) for a sweep, in the
    order of first appearance (the config's order when ``df`` is in canonical order)."""
    if df.empty:
        return pd.DataFrame(columns=SUMMARY_COLUMNS)
    df = with_keys(df)
    sweep = is_sweep(df) if sweep is None else sweep
    keys = ["grid_point", "planner"] if sweep else ["workspace", "planner"]
    order = _ordered_unique(zip(*(df[k] for k in keys), strict=True))
    rows = []
    for key in order:
        mask = np.logical_and.reduce([df[k].eq(v).to_numpy() for k, v in zip(keys, key,
                                                                              strict=True)])
        sub = df[mask]
        row: dict[str, Any] = dict(zip(keys, key, strict=True))
        if sweep:
            wss = _ordered_unique(sub["workspace"])
            row["workspace"] = wss[0] if len(wss) == 1 else "+".join(map(str, wss))
        else:
            row["grid_point"] = ""
        row["label"] = _peer_label(sub)
        row.update({k: v for k, v in run_stats(sub).items() if k in SUMMARY_COLUMNS})
        rows.append(row)
    return pd.DataFrame(rows, columns=SUMMARY_COLUMNS)


def grid_values(grid_point: str) -> dict[str, Any]:
    """``alpha=0.3,ratio_band=[0.7,1.3]`` -> ``{'alpha': 0.3, 'ratio_band': [0.7, 1.3]}``."""
    import json

    out: dict[str, Any] = {}
    for m in re.finditer(r"([A-Za-z_][A-Za-z0-9_]*)=(\[[^\]]*\]|[^,]*)", grid_point or ""):
        try:
            out[m.group(1)] = json.loads(m.group(2))
        except ValueError:
            out[m.group(1)] = m.group(2)
    return out


# =================================================================== formatting
def _pct(x: float) -> str:
    if not math.isfinite(x):
        return "–"
    v = 100.0 * x
    return f"{v:.0f}%" if abs(v - round(v)) < 0.05 else f"{v:.1f}%"


def _ci(lo: float, hi: float) -> str:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "–"
    return f"[{100 * lo:.0f}%, {100 * hi:.0f}%]"


def _digits(x: float) -> int:
    """One decimal as in the paper (268.3); more for small values (0.061, 5.50)."""
    return 1 if abs(x) >= 10 else 2 if abs(x) >= 1 else 3


def _num(x: float) -> str:
    if not (isinstance(x, (int, float)) and math.isfinite(x)):
        return "–"
    return f"{x:.{_digits(x)}f}"


def _mean_std(m: float, s: float) -> str:
    if not math.isfinite(m):
        return "–"
    d = _digits(m)
    return f"{m:.{d}f}({s:.{d}f})" if math.isfinite(s) else f"{m:.{d}f}"


def _paper_rows(block: pd.DataFrame) -> list[tuple[str, list[str]]]:
    r = block.to_dict("records")
    return [
        ("Executable success ratio", [_pct(x.get("executable_ratio", math.nan)) for x in r]),
        ("Executable success, 95 % Wilson interval",
         [_ci(x.get("executable_ci_low", math.nan), x.get("executable_ci_high", math.nan))
          for x in r]),
        ("Success ratio", [_pct(x["success_ratio"]) for x in r]),
        ("Success ratio, 95 % Wilson interval",
         [_ci(x["success_ci_low"], x["success_ci_high"]) for x in r]),
        ("Running time (sec)", [_mean_std(x["time_mean_s"], x["time_std_s"]) for x in r]),
        ("Median running time (sec)", [_num(x["time_median_s"]) for x in r]),
        ("Total steps", [_mean_std(x["steps_mean"], x["steps_std"]) for x in r]),
        ("Median total steps", [_num(x["steps_median"]) for x in r]),
        ("Locomotion-feasible ratio (solved runs)",
         [_pct(x.get("locomotion_feasible_ratio", math.nan)) for x in r]),
        ("Locomotion time (sec), mean",
         [_num(x.get("locomotion_time_mean_s", math.nan)) for x in r]),
        ("Locomotion time per metre (s/m), median",
         [_num(x.get("locomotion_time_per_m_median", math.nan)) for x in r]),
        ("Member travel (m), mean",
         [_num(x.get("locomotion_member_travel_mean_m", math.nan)) for x in r]),
        ("Landings, mean", [_num(x.get("locomotion_landings_mean", math.nan)) for x in r]),
        ("Runs with violations, by constraint",
         [str(x.get("locomotion_violated_runs") or ("none" if math.isfinite(
             x.get("locomotion_feasible_ratio", math.nan)) else "–")) for x in r]),
        ("Runs (solved / timeout / failed / error)",
         [f"{x['runs']} ({x['solved']} / {x['timeouts']} / {x['failed']} / {x['errors']})"
          for x in r]),
    ]


NOTE = ("Executable success: solved and locomotion-feasible, over all runs. Success ratio "
        "over all runs; running time and total steps: mean (std) and median over the solved "
        "runs; locomotion rows over the solved, simulated runs.")
#: The note under a sweep table, which has no executable-success or locomotion rows.
SWEEP_NOTE = ("Success ratio over all runs; running time and total steps: mean (std), and the "
              "median time, over the solved runs.")

#: One line on what "locomotion-feasible" means, for every place that prints the ratio.
LOCOMOTION_NOTE = (
    "Locomotion-feasible: the keyframe gait rolls the plan with no limit violated at any "
    "instant; limits (assumptions, overridable under `locomotion:`): members {min_len:g}-"
    "{max_len:g} m, speed <= {speed:g} m/s, node angles >= {angle:g} deg, face angles <= "
    "{face:g} deg, manipulability >= {manip:g}, member distance >= {dist:g} L, x_C margin >= "
    "{stab:g} L, members' ground shadows clear of obstacles.")


def locomotion_note(overrides: dict | None = None) -> str:
    """:data:`LOCOMOTION_NOTE` filled with the limits of the robot ``overrides`` (the
    ``locomotion:`` mapping of a run config) describe."""
    from prtv_bench.locomotion.params import LocomotionParams

    p = LocomotionParams().with_overrides(dict(overrides or {}), where="locomotion")
    return LOCOMOTION_NOTE.format(
        min_len=p.min_member_length_m, max_len=p.max_member_length_m,
        speed=p.max_member_speed_m_s, angle=p.min_node_angle_deg, face=p.max_face_angle_deg,
        manip=p.min_manipulability, dist=p.min_member_distance_ratio,
        stab=p.stability_margin_ratio)


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]],
              align: Sequence[str]) -> str:
    def esc(s: str) -> str:
        return str(s).replace("|", "\\|")

    lines = ["| " + " | ".join(esc(h) for h in header) + " |",
             "|" + "|".join({"l": ":--", "r": "--:", "c": ":-:"}[a] for a in align) + "|"]
    lines += ["| " + " | ".join(esc(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _sweep_header(summary: pd.DataFrame) -> list[str]:
    names: list[str] = []
    for gp in summary["grid_point"]:
        for k in grid_values(gp):
            if k not in names:
                names.append(k)
    return names


def _sweep_rows(summary: pd.DataFrame, fmt_cell=str) -> tuple[list[str], list[list[str]]]:
    names = _sweep_header(summary)
    header = [*names, "planner", "runs", "success ratio", "95 % interval",
              "running time (sec)", "median time (sec)", "total steps"]
    rows = []
    for x in summary.to_dict("records"):
        vals = grid_values(x["grid_point"])
        rows.append([*(fmt_cell(_short(vals.get(n, ""))) for n in names), fmt_cell(x["label"]),
                     str(x["runs"]), _pct(x["success_ratio"]),
                     _ci(x["success_ci_low"], x["success_ci_high"]),
                     _mean_std(x["time_mean_s"], x["time_std_s"]), _num(x["time_median_s"]),
                     _mean_std(x["steps_mean"], x["steps_std"])])
    return header, rows


def _sweep_align(header: Sequence[str]) -> list[str]:
    """Grid parameters right, planner left, the six statistics right."""
    return ["r"] * (len(header) - 7) + ["l"] + ["r"] * 6


def _short(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_short(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _has_locomotion(summary: pd.DataFrame) -> bool:
    return ("locomotion_feasible_ratio" in summary
            and np.isfinite(pd.to_numeric(summary["locomotion_feasible_ratio"],
                                          errors="coerce")).any())


def to_markdown(summary: pd.DataFrame, *, time_limit_s: float | None = None,
                locomotion: dict | None = None) -> str:
    """Table I per workspace; with simulated runs, one line on what locomotion-feasible
    means and the limits used (``locomotion``: the config's overrides)."""
    if summary.empty:
        return "_no runs recorded_\n"
    if summary["grid_point"].astype(str).ne("").any():
        header, rows = _sweep_rows(summary)
        return "\n".join(["**Sweep: one row per grid point and planner**", "",
                          _md_table(header, rows, _sweep_align(header)), "",
                          f"_{SWEEP_NOTE}_"]) + "\n"
    out = []
    for ws in _ordered_unique(summary["workspace"]):
        block = summary[summary["workspace"] == ws]
        runs = sorted(set(block["runs"]))
        runs_txt = runs_per_planner(runs[0]) if len(runs) == 1 else "runs: " + \
            ", ".join(map(str, block["runs"]))
        limit = f", time limit {time_limit_s:g} s" if time_limit_s else ""
        out += [f"**Table I: {ws}** ({runs_txt}{limit})", ""]
        header = ["", *block["label"].astype(str)]
        rows = [[name, *vals] for name, vals in _paper_rows(block)]
        out += [_md_table(header, rows, ["l"] + ["r"] * len(block)), ""]
    out.pop()
    out += ["", f"_{NOTE}_"]
    if _has_locomotion(summary):
        out += ["", f"_{locomotion_note(locomotion)}_"]
    return "\n".join(out) + "\n"


def to_csv(summary: pd.DataFrame) -> str:
    return summary.to_csv(index=False, float_format="%.6g", lineterminator="\n")


_TEX_ESC = {"&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{",
            "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
            "\\": r"\textbackslash{}"}


def tex_escape(text: str) -> str:
    return "".join(_TEX_ESC.get(c, c) for c in str(text))


def _tex_cell(s: str) -> str:
    s = tex_escape(s).replace("–", "--")
    return re.sub(r"(\d)\\%", r"\1\\,\\%", s)


def to_latex(summary: pd.DataFrame, *, time_limit_s: float | None = None) -> str:
    """booktabs tables (``\\usepackage{booktabs}``), one per workspace (paper layout) or one
    long table for a sweep. Planner labels of the paper's planners print as in the paper."""
    lines = ["% Table I generated by prtv-bench; needs \\usepackage{booktabs}"]
    if summary.empty:
        return "\n".join(lines + ["% no runs recorded"]) + "\n"
    if summary["grid_point"].astype(str).ne("").any():
        header, rows = _sweep_rows(summary)
        cols = "".join(_sweep_align(header))
        lines += ["\\begin{table}[t]", "  \\centering",
                  "  \\caption{Parameter sweep: one row per grid point and planner}",
                  "  \\label{tab:sweep}", f"  \\begin{{tabular}}{{{cols}}}", "    \\toprule",
                  "    " + " & ".join(_tex_cell(h) for h in header) + " \\\\", "    \\midrule"]
        lines += ["    " + " & ".join(_tex_cell(c) for c in r) + " \\\\" for r in rows]
        lines += ["    \\bottomrule", "  \\end{tabular}", "\\end{table}"]
        return "\n".join(lines) + "\n"
    for ws in _ordered_unique(summary["workspace"]):
        block = summary[summary["workspace"] == ws]
        labels = [PAPER_NAMES.get(lbl, lbl) for lbl in block["label"].astype(str)]
        runs = sorted(set(block["runs"]))
        what = runs_per_planner(runs[0]) if len(runs) == 1 else "runs per planner vary"
        limit = f", failure: over {time_limit_s:g}\\,s" if time_limit_s else ""
        lines += [
            "\\begin{table}[t]", "  \\centering",
            f"  \\caption{{Comparison with the previous algorithms ({tex_escape(ws)}; "
            f"{what}{limit}). Mean (standard deviation) over the solved runs.}}",
            f"  \\label{{tab:table1-{re.sub(r'[^A-Za-z0-9]+', '-', str(ws))}}}",
            f"  \\begin{{tabular}}{{l{'r' * len(labels)}}}", "    \\toprule",
            "     & " + " & ".join(tex_escape(x) for x in labels) + " \\\\", "    \\midrule"]
        for name, vals in _paper_rows(block):
            lines.append(f"    {_tex_cell(name)} & " + " & ".join(_tex_cell(v) for v in vals)
                         + " \\\\")
        lines += ["    \\bottomrule", "  \\end{tabular}", "\\end{table}", ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def format_summary(summary: pd.DataFrame, fmt: str, *,
                   time_limit_s: float | None = None, locomotion: dict | None = None) -> str:
    if fmt == "markdown":
        return to_markdown(summary, time_limit_s=time_limit_s, locomotion=locomotion)
    if fmt == "csv":
        return to_csv(summary)
    if fmt == "latex":
        return to_latex(summary, time_limit_s=time_limit_s)
    raise ConfigError(f"unknown format {fmt!r} (known: {', '.join(FORMATS)})",
                      field="--format")


# =================================================================== check
METRICS = {
    "success": ("--min-success", "success ratio", ">="),
    "mean_time": ("--max-mean-time", "mean running time (s)", "<="),
    "mean_steps": ("--max-mean-steps", "mean total steps", "<="),
}


@dataclass(frozen=True)
class Requirement:
    metric: str            # success | mean_time | mean_steps
    planner: str
    workspace: str | None
    bound: float
    text: str

    @property
    def option(self) -> str:
        return METRICS[self.metric][0]


@dataclass(frozen=True)
class CheckOutcome:
    requirement: Requirement
    ok: bool
    measured: float
    message: str


def parse_requirement(text: str, metric: str) -> Requirement:
    """``PLANNER=VALUE`` (or ``PLANNER@WORKSPACE=VALUE``); a ratio may be ``0.9`` or ``90%``.
    PLANNER is a planner name or label."""
    option = METRICS[metric][0]
    name, sep, raw = text.rpartition("=")
    if not sep or not name.strip() or not raw.strip():
        raise ConfigError(f"expected PLANNER=VALUE, got {text!r}", field=option)
    raw = raw.strip()
    try:
        value = float(raw[:-1]) / 100.0 if raw.endswith("%") else float(raw)
    except ValueError:
        raise ConfigError(f"not a number: {raw!r}", field=option) from None
    if not math.isfinite(value) or value < 0 or (metric == "success" and value > 1):
        what = "a ratio in [0, 1] (or a percentage)" if metric == "success" \
            else "a non-negative number"
        raise ConfigError(f"must be {what}, got {raw!r}", field=option)
    return Requirement(metric, name.strip(), None, value, text)


def runs_per_planner(count: int) -> str:
    """``"5 runs per planner"`` (``"1 run per planner"``): the header of a Table I block."""
    return f"{count} run{'' if count == 1 else 's'} per planner"


def _select(df: pd.DataFrame, req: Requirement) -> tuple[Requirement, pd.DataFrame]:
    planner = req.planner
    names = set(df["planner"].astype(str))
    labels = set(df.get("planner_label", df["planner"]).astype(str))
    ws = None
    if planner not in names | labels and "@" in planner:
        p, _, w = planner.rpartition("@")
        workspaces = set(df["workspace"].astype(str))
        if w in workspaces:
            planner, ws = p, w
        elif p in names | labels:       # the planner is there, the workspace is not
            have = ", ".join(_ordered_unique(df["workspace"].astype(str)))
            raise ConfigError(f"no runs of planner {p!r} on workspace {w!r} in the results "
                              f"(workspaces: {have})", field=req.option)
    if planner not in names | labels:
        have = ", ".join(_ordered_unique(df["planner"].astype(str)))
        raise ConfigError(f"no runs of planner {planner!r} in the results (planners: {have})",
                          field=req.option)
    mask = df["planner"].astype(str).eq(planner) | \
        df.get("planner_label", df["planner"]).astype(str).eq(planner)
    if ws is not None:
        mask &= df["workspace"].astype(str).eq(ws)
    return Requirement(req.metric, planner, ws, req.bound, req.text), df[mask]


def check_results(df: pd.DataFrame, requirements: Sequence[Requirement]) -> list[CheckOutcome]:
    """Evaluate every bar on the runs of its planner (all workspaces, or the one after
    ``@``), once per grid point in a sweep folder (a pooled mean passed a steps bar that
    two of four grid points missed). Unknown planners raise ConfigError (exit 2)."""
    out = []
    for req in requirements:
        req, sub = _select(df, req)
        points = (_ordered_unique(sub["grid_point"].astype(str))
                  if "grid_point" in sub else [""])
        for point in points:
            part = sub if len(points) == 1 else sub[sub["grid_point"].astype(str) == point]
            out.append(_check_one(req, part, point if len(points) > 1 else ""))
    return out


def _check_one(req: Requirement, sub: pd.DataFrame, point: str) -> CheckOutcome:
    """One bar on the runs ``sub`` (of one grid point ``point``, or all of them: "")."""
    s = run_stats(sub)
    who = req.planner + (f" on {req.workspace}" if req.workspace else "") + (
        f" at {point}" if point else "")
    if req.metric == "success":
        measured = s["success_ratio"]
        ok = measured >= req.bound - 1e-12
        msg = (f"{who}: success ratio {_pct(measured)} ({s['solved']}/{s['runs']}) "
               f"{'>=' if ok else '<'} required {_pct(req.bound)}")
    else:
        key = "time_mean_s" if req.metric == "mean_time" else "steps_mean"
        what = METRICS[req.metric][1]
        measured = s[key]
        if not math.isfinite(measured):
            ok = False
            msg = f"{who}: {what} not measurable (no solved runs); required <= " \
                  f"{req.bound:g}"
        else:
            ok = measured <= req.bound + 1e-12
            msg = (f"{who}: {what} {measured:.4g} {'<=' if ok else '>'} required "
                   f"{req.bound:g}")
    return CheckOutcome(req, bool(ok), float(measured), msg)
