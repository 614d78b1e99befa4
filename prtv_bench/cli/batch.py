"""``prtv-bench run | sweep | table | check | schema``: thin click glue over
:mod:`prtv_bench.runner` and :mod:`prtv_bench.results`."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from prtv_bench.cli._options import echo_notes, parse_grid_options, parse_set_options
from prtv_bench.cli.exit_codes import EXIT_BAD_INPUT, EXIT_CHECK_FAILED, EXIT_INTERRUPTED
from prtv_bench.errors import ConfigError

#: the environment variable that allows a config's plugins, like --allow-plugins
ALLOW_PLUGINS_ENV = "PRTV_BENCH_ALLOW_PLUGINS"


def _check_plugins(config, allow: bool) -> None:
    """A config's ``plugins:`` import modules or ``.py`` files: code runs. A config from
    someone else must not run code unasked, so it needs --allow-plugins (or the variable)."""
    import os

    if not config.plugins or allow:
        return
    if os.environ.get(ALLOW_PLUGINS_ENV, "").strip().lower() in ("1", "true", "yes"):
        return
    names = ", ".join(config.plugins)
    raise ConfigError(f"loads plugins ({names}), which import and run code; run only "
                      f"configs you trust, with --allow-plugins or {ALLOW_PLUGINS_ENV}=1",
                      file=config.source, field="plugins")


def _batch_options(func):
    options = [
        click.option("--jobs", "-j", type=click.IntRange(min=1), default=None,
                     help="Worker processes (default: the config's jobs; auto = all cores)."),
        click.option("--out", "-o", type=click.Path(file_okay=False), default=None,
                     help="Results folder (default: the config's out, else results/NAME)."),
        click.option("--time-limit", type=click.FloatRange(min=0, min_open=True),
                     default=None, help="Per-run time limit in seconds (overrides the "
                     "config)."),
        click.option("--backend", type=click.Choice(["local", "dask"]), default=None,
                     help="Where the runs execute: local (this machine's process pool) or "
                     "dask (an existing Dask cluster; needs the 'dask' extra). Default: "
                     "the config's backend, else local."),
        click.option("--scheduler", metavar="ADDRESS", default=None,
                     help="Address of the Dask scheduler, e.g. tcp://10.0.0.5:8786 "
                     "(implies --backend dask; default: the config's, else "
                     "DASK_SCHEDULER_ADDRESS). With dask, --jobs caps the runs in flight "
                     "(default: all the cluster's worker threads)."),
        click.option("--force", is_flag=True,
                     help="Discard every result recorded in the folder and start over."),
        click.option("--rerun", "rerun", multiple=True, metavar="failed|timeout|error|stale",
                     help="Run these recorded runs again (comma list or repeated): by status, "
                     "or stale (recorded under other parameters, workspace, seed, robot "
                     "or time limit; without it a batch with stale runs is refused)."),
        click.option("--only", "only", default=None, metavar="planner=NAME,workspace=NAME",
                     help="Run only these planners / workspaces (a key may repeat); the "
                     "other runs are neither run nor discarded."),
        click.option("--dry-run", is_flag=True,
                     help="Print the run matrix (per planner and workspace: runs, "
                     "recorded, stale, to run) and exit without running anything."),
        click.option("--set", "overrides", multiple=True, metavar="NAME=VALUE",
                     help="Set a planner parameter of every planner (--set alpha=0.4) or a "
                     "robot setting (--set locomotion.max_member_length_m=3.0); "
                     "repeatable. Runs recorded under other values become stale."),
        click.option("--allow-plugins", is_flag=True,
                     help="Let the config's plugins: import and run their code (refused "
                     f"without it, or without {ALLOW_PLUGINS_ENV}=1)."),
        click.option("--no-figures", is_flag=True, help="Skip the figures/ folder."),
        click.option("-q", "--quiet", is_flag=True, help="No progress bar, no table."),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def _resume_hint(out_dir: Path) -> str:
    import shlex

    args = list(sys.argv[1:])
    if "--out" not in args and "-o" not in args:
        args += ["--out", str(out_dir)]
    args = [a for a in args if a != "--force"]
    return "prtv-bench " + shlex.join(args)


def _run(config_file: str | None, *, jobs, out, time_limit, force, no_figures, quiet,
         backend=None, scheduler=None, grid: dict | None = None,
         require_grid: bool = False, rerun=(), only=None, dry_run=False,
         allow_plugins: bool = False, overrides=()) -> None:
    from prtv_bench.cli.progress import Progress
    from prtv_bench.results.layout import CSV_FILE
    from prtv_bench.results.tables import format_summary, summarize
    from prtv_bench.runner.config import load_run_config
    from prtv_bench.study import run_study

    config = load_run_config(config_file)
    config = config.with_overrides(time_limit_s=time_limit, jobs=jobs, out=out, grid=grid,
                                   backend=backend, scheduler=scheduler,
                                   parameters=parse_set_options(overrides))
    _check_plugins(config, allow_plugins)
    if require_grid and not config.sweep:
        raise ConfigError("no sweep grid: add `sweep: {grid: {alpha: [...], ...}}` to the "
                          "config or give --grid NAME=V1,V2,...", file=config.source)
    from prtv_bench.runner.runs import expand_runs
    from prtv_bench.runner.triage import parse_only, parse_rerun

    rerun_set = parse_rerun(rerun)
    only_sets = parse_only(only, expand_runs(config)) if only else None
    if dry_run:
        from prtv_bench.runner.batch import dry_run as plan_batch

        out_dir = config.out_dir()
        sorted_runs = plan_batch(config, out=out_dir, rerun=rerun_set, only=only_sets,
                                 force=force)
        click.echo(_matrix(config.name, out_dir, sorted_runs), nl=False)
        return
    if config.backend.name == "dask" and not config.backend.scheduler:
        import dataclasses

        from prtv_bench.runner.dask_backend import scheduler_address

        config = dataclasses.replace(config, backend=dataclasses.replace(
            config.backend, scheduler=scheduler_address(config.backend)))
    progress = Progress(quiet=quiet)
    out_dir = config.out_dir()
    if not quiet:
        where = f"{config.resolved_jobs()} jobs" if config.backend.name == "local" else (
            config.backend.describe() + (f", {config.jobs} in flight at most"
                                         if config.jobs else ""))
        click.echo(f"{config.name}: {config.n_runs()} runs, {where}, "
                   f"time limit {config.time_limit_s:g} s -> {out_dir}", err=True)
    result = run_study(config, out=out_dir, force=force, progress=progress,
                       figures=not no_figures, rerun=rerun_set, only=only_sets)
    if result.io_error:
        click.echo(f"stopped: {result.io_error}: {len(result.rows)} of {result.total} runs are "
                   f"recorded in {out_dir}; free some space and run the same command again "
                   f"to resume:\n  {_resume_hint(out_dir)}", err=True)
        click.get_current_context().exit(EXIT_BAD_INPUT)
    if result.unwritten:
        click.echo(f"warning: {result.unwritten}: every run is recorded, but the tables "
                   f"and figures of {out_dir} are not up to date; run the same command again "
                   "(nothing is re-run) to write them", err=True)
    if result.stopped:
        click.echo(f"error: {result.stopped}", err=True)
    if result.interrupted:
        click.echo(f"interrupted: {len(result.rows)} of {result.total} runs are recorded in "
                   f"{out_dir}; run the same command again to resume:\n  "
                   f"{_resume_hint(out_dir)}", err=True)
        click.get_current_context().exit(EXIT_INTERRUPTED)
    counts = result.counts()
    if not quiet:
        summary = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
        recorded = {r["run_id"] for r in result.rows}
        left = [s for s in (result.triage.excluded if result.triage else [])
                if s.run_id not in recorded]
        done = (f"{result.ran} run{'' if result.ran == 1 else 's'} this time"
                + (f", {result.skipped} already recorded" if result.skipped else "")
                + (f", {len(left)} not selected by --only (not run)" if left else ""))
        click.echo(f"done in {result.wall_time_s:.1f} s ({done}): {summary}", err=True)
        for line in _unsolved_lines(result.rows):
            click.echo(line, err=True)
        if counts.get("error"):
            click.echo(f"warning: {counts['error']} run(s) ended in an error; see the error "
                       f"column of {out_dir / CSV_FILE}", err=True)
        summary_df = summarize(_frame(result.rows))
        click.echo(format_summary(summary_df, "markdown", time_limit_s=config.time_limit_s,
                                  locomotion=config.locomotion), nl=False)


#: how many unsolved runs the end-of-run summary names per status
NAMED_RUNS = 3


def _unsolved_lines(rows) -> list[str]:
    """``"timeout (2): prt|ws3|c0|s1 (time limit), ..."``: the runs that did not solve,
    by status, a few named with their reason (``prtv-bench show`` tells the rest)."""
    lines = []
    for status in ("timeout", "failed", "error"):
        runs = [r for r in rows if r.get("status") == status]
        if not runs:
            continue
        named = ", ".join(f"{r['run_id']} ({(r.get('reason') or r.get('error') or '?')[:60]})"
                          for r in runs[:NAMED_RUNS])
        more = f" and {len(runs) - NAMED_RUNS} more" if len(runs) > NAMED_RUNS else ""
        lines.append(f"{status} ({len(runs)}): {named}{more}")
    return lines


def _matrix(name: str, out_dir: Path, sorted_runs) -> str:
    """The ``--dry-run`` table: per planner and workspace, how many runs the config has,
    how many are recorded and valid, stale, left out by --only, and would run now."""
    columns = ("runs", "recorded", "stale", "not selected", "to run")
    cells: dict[tuple[str, str], list[int]] = {}

    def add(specs, column: int) -> None:
        for spec in specs:
            cells.setdefault((spec.planner, spec.workspace), [0] * len(columns))
            cells[(spec.planner, spec.workspace)][column] += 1

    add(sorted_runs.valid + sorted_runs.rerun + [s for s, _ in sorted_runs.stale]
        + sorted_runs.new + sorted_runs.excluded, 0)
    add(sorted_runs.valid + sorted_runs.rerun, 1)
    add([s for s, _ in sorted_runs.stale], 2)
    add(sorted_runs.excluded, 3)
    add(sorted_runs.pending, 4)
    lines = [f"{name} -> {out_dir} (dry run: nothing is run)", "",
             "| planner | workspace | " + " | ".join(columns) + " |",
             "|:--|:--|" + "--:|" * len(columns)]
    total = [0] * len(columns)
    for (planner, ws), c in sorted(cells.items()):
        lines.append(f"| {planner} | {ws} | " + " | ".join(map(str, c)) + " |")
        total = [a + b for a, b in zip(total, c, strict=True)]
    lines.append("| **all** | | " + " | ".join(map(str, total)) + " |")
    if sorted_runs.stale and not sorted_runs.rerun_stale:
        lines += ["", f"note: {sorted_runs.stale_summary()}; run refuses to start until "
                  "--rerun stale is given"]
    return "\n".join(lines) + "\n"


def _frame(rows):
    from prtv_bench.results.folder import rows_to_frame

    return rows_to_frame(rows)


@click.command("run")
@click.argument("config_file", metavar="[CONFIG]", required=False,
                type=click.Path(dir_okay=False))
@_batch_options
def run_command(config_file, jobs, out, time_limit, backend, scheduler, force, rerun, only,
                dry_run, overrides, allow_plugins, no_figures, quiet):
    """Run every (planner, workspace, condition, seed) of CONFIG in parallel.

    Without CONFIG the packaged quick config runs (all three planners, a few conditions
    of workspace 1, workspaces 2 and 3). Writes the results folder (runs.parquet,
    runs.csv, meta.json, table1.csv, table1.md, figures/) and prints Table I.

    Every finished run is recorded at once: re-running the same command on the same
    folder resumes (runs already recorded are skipped), also after a crash or Ctrl-C,
    and also on the other backend (--backend dask --scheduler ADDRESS runs the batch on
    an existing Dask cluster; this process still writes every result).

    A study grows: add seeds, conditions, planners or workspaces to CONFIG and run it
    on the same folder, and only the new runs run. Runs recorded under other parameters,
    another workspace, seed, robot or time limit are stale: run says how many and why,
    and runs them again with --rerun stale.
    """
    _run(config_file, jobs=jobs, out=out, time_limit=time_limit, force=force,
         no_figures=no_figures, quiet=quiet, backend=backend, scheduler=scheduler,
         rerun=rerun, only=only, dry_run=dry_run, allow_plugins=allow_plugins,
         overrides=overrides)


@click.command("sweep")
@click.argument("config_file", metavar="[CONFIG]", required=False,
                type=click.Path(dir_okay=False))
@click.option("--grid", "grid", multiple=True, metavar="NAME=V1,V2,...",
              help="Sweep a planner parameter over these values (repeatable; replaces the "
              "config's grid), e.g. --grid alpha=0.3,0.5 --grid mixing_factor=0.1,0.3.")
@_batch_options
def sweep_command(config_file, grid, jobs, out, time_limit, backend, scheduler, force,
                  rerun, only, dry_run, overrides, allow_plugins, no_figures, quiet):
    """Run CONFIG over a grid of planner parameter values (its sweep: section or --grid).

    One table row per grid point and planner; heat maps of success ratio, mean time and
    mean steps over the grid in figures/. Resumes like run.
    """
    _run(config_file, jobs=jobs, out=out, time_limit=time_limit, force=force,
         no_figures=no_figures, quiet=quiet, backend=backend, scheduler=scheduler,
         grid=parse_grid_options(grid) or None, require_grid=True, rerun=rerun, only=only,
         dry_run=dry_run, allow_plugins=allow_plugins, overrides=overrides)


@click.command("table")
@click.argument("results", type=click.Path(file_okay=False))
@click.option("--format", "formats", default="markdown", show_default=True,
              metavar="markdown|csv|latex",
              help="Output format; several separated by commas.")
@click.option("--output", "output", type=click.Path(dir_okay=False), default=None,
              help="Write to this file instead of stdout.")
def table_command(results, formats, output):
    """Print Table I of a results folder (markdown, csv or LaTeX)."""
    from prtv_bench.results.folder import load_results
    from prtv_bench.results.tables import FORMATS, format_summary, summarize

    if output:
        from prtv_bench.fileio import check_output_file

        check_output_file(output)
    fmts = [f.strip().lower() for f in formats.split(",") if f.strip()]
    aliases = {"md": "markdown", "tex": "latex"}
    fmts = [aliases.get(f, f) for f in fmts]
    for f in fmts:
        if f not in FORMATS:
            raise ConfigError(f"unknown format {f!r} (known: {', '.join(FORMATS)})",
                              field="--format")
    res = load_results(results)
    echo_notes(res)
    summary = summarize(res.runs)
    text = "\n".join(format_summary(summary, f, time_limit_s=res.time_limit_s,
                                    locomotion=res.locomotion) for f in fmts)
    if output:
        from prtv_bench.fileio import atomic_write_text

        atomic_write_text(output, text)
    else:
        click.echo(text, nl=False)


@click.command("check")
@click.argument("results", type=click.Path(file_okay=False))
@click.option("--min-success", multiple=True, metavar="PLANNER=RATIO",
              help="Fail when PLANNER's success ratio is below RATIO (0.9 or 90%).")
@click.option("--max-mean-time", multiple=True, metavar="PLANNER=S",
              help="Fail when PLANNER's mean running time (solved runs) exceeds S seconds.")
@click.option("--max-mean-steps", multiple=True, metavar="PLANNER=N",
              help="Fail when PLANNER's mean total steps (solved runs) exceed N.")
@click.option("-q", "--quiet", is_flag=True, help="Print only the bars that are missed.")
def check_command(results, min_success, max_mean_time, max_mean_steps, quiet):
    """Check a results folder against bars, for CI: exit 1 naming each bar missed.

    PLANNER is a planner name or label (PLANNER@WORKSPACE limits it to one workspace).
    """
    from prtv_bench.results.folder import load_results
    from prtv_bench.results.tables import check_results, parse_requirement

    reqs = ([parse_requirement(t, "success") for t in min_success]
            + [parse_requirement(t, "mean_time") for t in max_mean_time]
            + [parse_requirement(t, "mean_steps") for t in max_mean_steps])
    if not reqs:
        raise ConfigError("give at least one bar (--min-success, --max-mean-time or "
                          "--max-mean-steps)", field="check")
    res = load_results(results)
    echo_notes(res)
    outcomes = check_results(res.runs, reqs)
    failed = [o for o in outcomes if not o.ok]
    for o in outcomes:
        if o.ok and not quiet:
            click.echo(f"ok:     {o.message}")
        elif not o.ok:
            click.echo(f"FAILED: {o.message}")
    if failed:
        click.echo(f"{len(failed)} of {len(outcomes)} bars missed", err=True)
        click.get_current_context().exit(EXIT_CHECK_FAILED)


@click.command("schema")
@click.argument("kind", type=click.Choice(["workspace", "config"]))
@click.option("--output", type=click.Path(dir_okay=False), default=None,
              help="Write to this file instead of stdout.")
def schema_command(kind, output):
    """Print the JSON Schema of a workspace file or a run config (for editors).

    With the YAML language server, start a file with
    `# yaml-language-server: $schema=config.schema.json` (the file `prtv-bench schema config
    --output config.schema.json` writes; `configs/` ships it).
    """
    import json

    if output:
        from prtv_bench.fileio import check_output_file

        check_output_file(output)
    if kind == "workspace":
        from prtv_bench.workspace.loader import workspace_json_schema

        schema = workspace_json_schema()
    else:
        from prtv_bench.runner.config import config_json_schema

        schema = config_json_schema()
    text = json.dumps(schema, indent=2) + "\n"
    if output:
        from prtv_bench.fileio import atomic_write_text

        atomic_write_text(output, text)
    else:
        click.echo(text, nl=False)


COMMANDS = [run_command, sweep_command, table_command, check_command, schema_command]
