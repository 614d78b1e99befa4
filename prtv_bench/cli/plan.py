"""``prtv-bench plan``: one planner run on one workspace, written as a plan file."""

from __future__ import annotations

import math
from contextlib import contextmanager
from pathlib import Path

import click

from prtv_bench.cli._options import parse_set_options
from prtv_bench.errors import InputError


@contextmanager
def writing(path: str):
    """An OSError (or matplotlib's ValueError for an unknown format) while writing
    ``path`` is bad input: one line, exit 2."""
    try:
        yield
    except OSError as err:
        raise InputError(f"cannot write: {err.strerror or err}", file=path) from None
    except ValueError as err:
        raise InputError(f"cannot write: {err}", file=path) from None


@click.command("plan")
@click.argument("workspace_file", metavar="WORKSPACE", type=click.Path(dir_okay=False))
@click.option("--planner", default="prt-v", show_default=True,
              help="prt, prt-stopover, prt-v, prt-va, or a planner a plugin registers.")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Planner seed, as in a run config's seeds.")
@click.option("--root-seed", type=int, default=0, show_default=True,
              help="A run config's root_seed: with it, planner, workspace, --condition and "
                   "--seed, the plan is the one the batch records for that run.")
@click.option("--condition", type=int, default=None,
              help="Generator seed of a generated workspace (default 0).")
@click.option("--time-limit", type=click.FloatRange(min=0, min_open=True), default=1200.0,
              show_default=True, help="Seconds before the run stops as 'timeout'.")
@click.option("--set", "overrides", multiple=True, metavar="NAME=VALUE",
              help="Override a planner parameter, e.g. --set alpha=0.4 (repeatable).")
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="Plan file (JSON) to write.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Also draw the plan and its d_min profile (PNG).")
def plan_command(workspace_file: str, planner: str, seed: int, root_seed: int,
                 condition: int | None,
                 time_limit: float, overrides: tuple[str, ...], out: str,
                 plot: str | None) -> None:
    """Plan one support-polygon trajectory from start to goal of WORKSPACE.

    Exit code 0 also when no path was found: the plan file then has success false and a
    status saying why (timeout, no roadmap path, iteration budget).
    """
    from prtv_bench.fileio import check_figure_file, check_output_file
    from prtv_bench.params import PlannerParams
    from prtv_bench.plan import write_plan
    from prtv_bench.planners import run_planner
    from prtv_bench.seeding import run_generator, spawn_key_for
    from prtv_bench.workspace.loader import load_workspace

    for name, value in (("--seed", seed), ("--root-seed", root_seed),
                        ("--condition", condition)):
        if value is not None and value < 0:     # numpy's SeedSequence takes none below 0
            raise InputError(f"must be a non-negative integer, got {value}", field=name)
    if not math.isfinite(time_limit):           # NaN would turn the deadline off
        raise InputError(f"must be a finite number of seconds, got {time_limit}",
                         field="--time-limit")
    check_output_file(out)                # before the planning, not after it
    if plot:
        check_figure_file(plot)
    workspace = load_workspace(workspace_file, condition=condition)
    params = PlannerParams().with_overrides(parse_set_options(overrides), where="--set")
    rng = run_generator(root_seed, spawn_key_for(planner, workspace.name, workspace.condition,
                                                 seed))
    result = run_planner(workspace, planner, params, rng, seed=seed, time_limit_s=time_limit)
    with writing(out):
        write_plan(result, out)
    lengths = result.nominal_lengths
    summary = f"{result.planner} on {result.workspace}: {result.status}"
    if result.reason:
        summary += f" ({result.reason})"
    summary += f" in {result.plan_time_s:.2f} s"
    if result.success:
        summary += f", {result.steps} steps"
        if len(lengths):    # a disk-robot (OMPL) plan has waypoints, not polygons
            summary += (f", L̂ {lengths.min():.2f}-{lengths.max():.2f} m,"
                        f" {len(result.stopovers)} stopovers")
    click.echo(summary)
    click.echo(f"plan written to {out}")
    if plot:
        from prtv_bench.plots.roadmap import plan_figure

        fig = plan_figure(result, workspace)
        with writing(plot):
            Path(plot).parent.mkdir(parents=True, exist_ok=True)
            fig.savefig(plot, dpi=130)
        click.echo(f"figure written to {plot}")


COMMANDS = [plan_command]
