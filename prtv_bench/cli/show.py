"""``prtv-bench show``: one run of a results folder."""

from __future__ import annotations

import click


@click.command("show")
@click.argument("results", type=click.Path(file_okay=False))
@click.argument("run_id")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Draw the run's saved plan (workspace, polygons, stopovers) to this PNG.")
@click.option("--animate", "gif_path", type=click.Path(dir_okay=False), default=None,
              help="Roll the run's saved plan with the folder's robot and write the GIF "
                   "(and NAME_strip.png, a row of snapshots, beside it).")
def show_command(results: str, run_id: str, plot_path: str | None,
                 gif_path: str | None) -> None:
    """Show one run of RESULTS: status and reason, seed and spawn key, parameters,
    locomotion violations by constraint, its files; optionally draw or animate its plan.

    RUN_ID is PLANNER|WORKSPACE|cCONDITION|sSEED (quote it: | is a shell pipe), as in the
    run_id column of runs.csv.
    """
    from prtv_bench.errors import InputError
    from prtv_bench.fileio import check_figure_file, check_output_file
    from prtv_bench.results.folder import load_results
    from prtv_bench.results.run_view import describe_run, find_run, plan_path, value_of
    from prtv_bench.results.store import saved_plan_path

    if plot_path:
        check_figure_file(plot_path, only=(".png",))    # save_figure writes PNG
    if gif_path:
        check_figure_file(gif_path, animated=True)
        from prtv_bench.plots.animation import strip_path

        check_output_file(strip_path(gif_path))
    res = load_results(results, current_only=False)   # any recorded run
    row = find_run(res, run_id)
    for line in describe_run(res, row):
        click.echo(line)
    if res.meta.run_ids is not None and run_id not in set(res.meta.run_ids):
        click.echo("  not in the folder's last config: its tables leave this run out")
    if not (plot_path or gif_path):
        return
    saved = plan_path(res, row)
    recorded = value_of(row, "plan_file")
    if saved is None and recorded and saved_plan_path(res.folder, recorded) is None:
        raise InputError(f"run {run_id}: its plan_file {recorded!r} is not a plans/*.json file "
                         "of this folder (not read)", file=results)
    if saved is None and recorded:
        raise InputError(f"run {run_id}: its plan file {recorded} is missing from the folder "
                         "(deleted?); running the folder's config again runs it again",
                         file=results)
    if saved is None:
        raise InputError(f"run {run_id} has no saved plan file (only solved runs of a config "
                         "with save_plans keep one)", file=results)
    from prtv_bench.plots.plan_pictures import load_plan_for_picture

    plan, workspace = load_plan_for_picture(saved)
    import matplotlib.pyplot as plt

    if plot_path:
        from prtv_bench.plots.results import plan_picture, save_figure

        save_figure(plan_picture(plan, workspace, label=value_of(row, "planner_label"),
                                 grid_point=value_of(row, "grid_point") or None), plot_path)
        click.echo(f"plan figure written to {plot_path}")
    if gif_path:
        from prtv_bench.locomotion import LocomotionParams, simulate_plan
        from prtv_bench.plots.locomotion import animate

        if not plan.polygons:
            raise InputError("a disk-robot plan (OMPL peer) has no truss locomotion to "
                             "animate", file=str(saved))
        from prtv_bench.plots.animation import strip_path, write_strip

        params = LocomotionParams().with_overrides(res.locomotion or {}, where="locomotion")
        result = simulate_plan(plan, params, workspace)
        title = f"{run_id} ({len(plan.polygons)} support polygons)"
        fig = animate(result, gif_path, title=title)
        plt.close(fig)
        click.echo(f"animation written to {gif_path}")
        strip = strip_path(gif_path)
        write_strip(result, strip, title=title)
        click.echo(f"snapshot strip written to {strip}")


COMMANDS = [show_command]
