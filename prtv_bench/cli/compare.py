"""``prtv-bench compare BASELINE CANDIDATE``: two results folders, cell by cell, with tests.
Thin glue over :mod:`prtv_bench.results.compare` (scipy and pandas are imported only when
the command runs, so ``prtv-bench --help`` stays fast).

Exit 0 when the candidate is not significantly worse on a ``--fail-on`` metric, 1 (one
``FAILED:`` line on stderr naming the metrics and cells) when it is, 2 for bad input.
"""

from __future__ import annotations

import os
from pathlib import Path

import click

from prtv_bench.cli.exit_codes import EXIT_CHECK_FAILED
from prtv_bench.errors import ConfigError


def check_output_path(path: Path) -> None:
    """Prove that ``path`` can be written before any work: its nearest existing folder is
    a folder in which a file can be made (nothing is created); ConfigError naming ``path``
    otherwise."""
    import tempfile

    if path.is_dir():
        raise ConfigError("is a folder; give a file name", file=str(path))
    from prtv_bench.fileio import refuse_results_file

    refuse_results_file(path)
    existing = path.parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"cannot write: {existing} is not a folder", file=str(path))
    try:
        fd, probe = tempfile.mkstemp(prefix=".prtv-bench-", suffix=".probe", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise ConfigError(f"cannot write: {err.strerror or err}", file=str(path)) from None


def _write(path: Path, text: str) -> None:
    from prtv_bench.fileio import atomic_write_text

    try:
        atomic_write_text(path, text)
    except OSError as err:
        raise ConfigError(f"cannot write: {err.strerror or err}", file=str(path)) from None


@click.command("compare")
@click.argument("baseline", type=click.Path(path_type=Path))
@click.argument("candidate", type=click.Path(path_type=Path))
@click.option("--format", "fmt", default="markdown", show_default=True,
              metavar="markdown|csv|latex", help="Output format.")
@click.option("--output", type=click.Path(path_type=Path), default=None,
              help="Write to this file instead of stdout.")
@click.option("--alpha", type=float, default=0.05, show_default=True,
              help="Significance level of the Holm-adjusted p values.")
@click.option("--fail-on", "fail_on", default="success,steps", show_default=True,
              metavar="METRICS",
              help="Exit 1 when the candidate is significantly worse on one of these "
                   "(comma list of success, steps, time, locomotion).")
def compare_command(baseline: Path, candidate: Path, fmt: str, output: Path | None,
                    alpha: float, fail_on: str) -> None:
    """Compare the results folder CANDIDATE against BASELINE, per planner x workspace (x
    grid point of a sweep): success ratio and locomotion-feasible ratio (Fisher exact),
    median plan time and total steps (Mann-Whitney U), all p values Holm-adjusted together.

    Exit 1 when the candidate is significantly worse (lower success or feasibility, more
    steps or time) on a --fail-on metric; cells only one folder has are listed.
    """
    from prtv_bench.results.compare import (
        check_alpha,
        compare_folders,
        failure_message,
        format_comparison,
        parse_fail_on,
        parse_format,
    )

    metrics = parse_fail_on(fail_on)
    alpha = check_alpha(alpha)
    fmt = parse_format(fmt)
    if output is not None:
        check_output_path(output)
    comp = compare_folders(baseline, candidate, alpha=alpha)
    for note in comp.notes:
        click.echo(f"note: {note}", err=True)
    text = format_comparison(comp, fmt, metrics)
    if output is not None:
        _write(output, text)
        click.echo(f"wrote {output}", err=True)
    else:
        click.echo(text, nl=False)
    message = failure_message(comp, metrics)
    if message:
        click.echo(message, err=True)
        click.get_current_context().exit(EXIT_CHECK_FAILED)


COMMANDS = [compare_command]
