"""``prtv-bench export``: the runs of a results folder as OMPL benchmark logs (for Planner
Arena). Thin glue over :mod:`prtv_bench.export.ompl_log`; a bad RESULTS folder is a
ConfigError (exit 2)."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("export")
@click.argument("results", type=click.Path(path_type=Path))
@click.option("--ompl-log", "ompl_log", required=True,
              type=click.Path(dir_okay=False, path_type=Path),
              help="Write the runs as OMPL benchmark log(s) here; one file per experiment "
                   "(FILE itself when there is one, else FILE's stem + '-EXPERIMENT').")
@click.option("--experiments", type=click.Choice(["condition", "workspace", "all"]),
              default="condition", show_default=True,
              help="One OMPL experiment per (workspace, condition), per workspace, or one "
                   "for the whole folder.")
def export_command(results: Path, ompl_log: Path, experiments: str) -> None:
    """Export the runs of the results folder RESULTS as OMPL benchmark logs.

    OMPL's `ompl_benchmark_statistics -d db.sqlite LOG...` (installed with the ompl package)
    turns them into a Planner Arena database with one row per run.
    """
    import shlex

    from prtv_bench.export.ompl_log import export_ompl_log
    from prtv_bench.fileio import check_output_file

    check_output_file(ompl_log)
    logs = export_ompl_log(results, ompl_log, experiments=experiments)
    runs = sum(e.runs for e in logs)
    click.echo(f"wrote {runs} runs in {len(logs)} experiment(s):")
    for e in logs:
        click.echo(f"  {e.path}  ({e.experiment}: {e.planners} planner blocks, {e.runs} runs)")
    click.echo("load into a Planner Arena database with:")
    click.echo("  ompl_benchmark_statistics -d db.sqlite "
               + " ".join(shlex.quote(str(e.path)) for e in logs))


COMMANDS = [export_command]
