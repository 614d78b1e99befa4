"""``prtv-bench simulate``: the kinematic locomotion of the octahedron along a plan file."""

from __future__ import annotations

from contextlib import contextmanager

import click

from prtv_bench.cli._options import parse_set_options


@click.command("simulate")
@click.argument("plan_file", metavar="PLAN", type=click.Path(dir_okay=False))
@click.option("--report", "report_path", type=click.Path(dir_okay=False), default=None,
              help="Write the JSON report (feasible, violations, locomotion_time_s, ...).")
@click.option("--animate", "gif_path", type=click.Path(dir_okay=False), default=None,
              help="Write an animated GIF (top views and perspective of the rolling truss) "
                   "and, beside it as NAME_strip.png, a row of snapshots for a paper.")
@click.option("--frames", type=click.IntRange(min=1), default=120, show_default=True,
              help="Frames of the animation, evenly spaced in time.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Write a PNG of member lengths, stability margin, angles and "
                   "manipulability over time.")
@click.option("--set", "overrides", multiple=True, metavar="NAME=VALUE",
              help="Override a locomotion parameter, e.g. --set max_member_length_m=3.0 "
                   "(repeatable).")
@click.option("--record-every", type=click.IntRange(min=1), default=1, show_default=True,
              help="Keep every N-th instant in the time series (plots, animation); the "
                   "constraints are checked at every instant regardless.")
def simulate(plan_file: str, report_path: str | None, gif_path: str | None, frames: int,
             plot_path: str | None, overrides: tuple[str, ...], record_every: int) -> None:
    """Roll the octahedron along the support polygons of PLAN and check every constraint.

    Exit code 0 whether or not the plan is locomotion-feasible (the report says so); 2 for
    a plan file that cannot be read or simulated.
    """
    import json

    from prtv_bench.errors import InputError, PlanFileError, SimulationError
    from prtv_bench.fileio import atomic_write_text, check_figure_file, check_output_file
    from prtv_bench.locomotion import LocomotionParams, simulate_plan, workspace_of
    from prtv_bench.plan import read_plan

    # before the simulation, not after it
    if report_path:
        check_output_file(report_path)
    if plot_path:
        check_figure_file(plot_path)
    if gif_path:
        from prtv_bench.plots.animation import strip_path

        check_figure_file(gif_path, animated=True)

        check_output_file(strip_path(gif_path))
    params = LocomotionParams().with_overrides(parse_set_options(overrides), where="--set")
    plan = read_plan(plan_file)
    _refuse_disk_robot_plan(plan, plan_file)
    try:
        workspace = workspace_of(plan, source=plan_file)
        result = simulate_plan(plan, params, workspace, record_every=record_every)
    except InputError as err:
        raise err.with_file(plan_file) from None
    except SimulationError as err:
        raise PlanFileError(f"cannot be simulated: {err}", file=plan_file) from None
    report = result.report()
    counts = ", ".join(f"{k} {v}" for k, v in report["violations"].items() if v)
    click.echo(f"{plan.planner} on {plan.workspace}: {len(plan.polygons)} polygons, "
               f"{report['landings']} landings, locomotion {report['locomotion_time_s']:.0f} s, "
               f"members {report['shortest_member_m']:.2f}-{report['longest_member_m']:.2f} m")
    click.echo("locomotion-feasible" if report["feasible"] else f"infeasible: {counts}")
    for item in (report.get("infeasible_steps") or [])[:5]:
        what = ("no via pose mends the move" if item["keyframe"].endswith(" move")
                else "no pose within the limits")
        click.echo(f"  step {item['step']} ({item['keyframe']}): {what} "
                   f"({', '.join(item['constraints'])})")
    if report_path:
        with _writing(report_path):
            atomic_write_text(report_path, json.dumps(report, indent=1) + "\n")
        click.echo(f"report written to {report_path}")
    if plot_path or gif_path:
        import matplotlib.pyplot as plt

        from prtv_bench.plots.locomotion import animate, plot_time_series

        if plot_path:
            fig = plt.figure(figsize=(9, 11), layout="constrained")
            plot_time_series(fig, result)
            with _writing(plot_path):
                fig.savefig(plot_path, dpi=110)
            plt.close(fig)
            click.echo(f"figure written to {plot_path}")
        if gif_path:
            from prtv_bench.plots.animation import strip_path, write_strip

            title = (f"{plan.planner} on {plan.workspace}, condition "
                     f"{'–' if plan.condition is None else plan.condition}, seed "
                     f"{'–' if plan.seed is None else plan.seed}")
            with _writing(gif_path):
                fig = animate(result, gif_path, frames=frames, title=title)
            plt.close(fig)
            click.echo(f"animation written to {gif_path}")
            strip = strip_path(gif_path)
            with _writing(str(strip)):
                write_strip(result, strip, title=f"{title}: the truss rolling along its "
                                                 f"{len(plan.polygons)} support polygons")
            click.echo(f"snapshot strip written to {strip}")


def _refuse_disk_robot_plan(plan, plan_file: str) -> None:
    """An OMPL peer's plan (a disk robot: waypoints, no support polygons) has no truss
    locomotion to simulate: one line, exit 2."""
    from prtv_bench.errors import PlanFileError
    from prtv_bench.peers.ompl.plan import OmplPlan
    from prtv_bench.planners import takes_ompl_params

    if isinstance(plan, OmplPlan) or takes_ompl_params(str(plan.planner)):
        raise PlanFileError(f"a disk-robot plan of the OMPL peer {plan.planner!r} (waypoints, "
                            "no support polygons): only PRT / PRT-V plans can be simulated",
                            file=plan_file)


@contextmanager
def _writing(path: str):
    """Turn an OSError while writing ``path`` into a one-line input error (exit 2)."""
    from prtv_bench.errors import InputError

    try:
        yield
    except OSError as err:
        raise InputError(f"cannot write: {err.strerror or err}", file=path) from None


COMMANDS = [simulate]
