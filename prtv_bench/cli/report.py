"""``prtv-bench report``: one self-contained HTML page of a results folder. Thin glue over
:mod:`prtv_bench.report.html`; a bad RESULTS folder is a ConfigError (exit 2)."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("report")
@click.argument("results", type=click.Path(path_type=Path))
@click.option("--out", "out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="The HTML file to write [default: RESULTS/report.html].")
def report_command(results: Path, out: Path | None) -> None:
    """Write one self-contained HTML report of the results folder RESULTS: config,
    Table I, PRT-V vs OMPL, figures, sweep heat maps, failed runs."""
    from prtv_bench.cli._options import echo_notes
    from prtv_bench.fileio import check_output_file
    from prtv_bench.report.html import write_report
    from prtv_bench.results.folder import load_results
    from prtv_bench.results.layout import REPORT_FILE

    res = load_results(results)  # ConfigError naming RESULTS when it is not a results folder
    echo_notes(res)
    target = check_output_file(out if out is not None else results / REPORT_FILE)
    path = write_report(res, target)
    click.echo(f"wrote {path}")


COMMANDS = [report_command]
