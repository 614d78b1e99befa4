"""The ``prtv-bench`` command line: thin click glue over library calls.

Only this package prints. Every :class:`~prtv_bench.errors.InputError` (bad config,
workspace or plan file, bad option value) becomes one line on stderr and exit code 2;
no traceback reaches the user for bad input.
"""

from __future__ import annotations

import sys

import click

from prtv_bench import __version__
from prtv_bench.cli.exit_codes import EXIT_BAD_INPUT
from prtv_bench.errors import InputError


class GuardedGroup(click.Group):
    """A click group that turns the project's input errors into exit code 2, and so an
    output that cannot be written (a read-only folder, a full disk): every command checks
    its output paths before long work (:func:`prtv_bench.fileio.check_output_file`), and
    an OSError that still escapes is one line naming the file, never a traceback."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except InputError as err:
            click.echo(f"error: {err}", err=True)
            ctx.exit(EXIT_BAD_INPUT)
        except OSError as err:
            where = f"{err.filename}: " if err.filename else ""
            click.echo(f"error: {where}cannot write or read: {err.strerror or err}", err=True)
            ctx.exit(EXIT_BAD_INPUT)


@click.group(cls=GuardedGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="prtv-bench")
@click.option("-v", "--verbose", count=True, help="Log more (-v info, -vv debug).")
def cli(verbose: int) -> None:
    """Benchmark PRT, PRT with stopovers and PRT-V path planning for the VTT robot."""
    import logging  # here, not at the top: `prtv-bench --help` never configures logging

    level = logging.WARNING - 10 * min(verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s",
                        stream=sys.stderr)


def _register() -> None:
    from prtv_bench.cli import batch, compare, export, plan, report, show, simulate

    for module in (plan, simulate, batch, export, report, compare, show):
        for command in module.COMMANDS:
            cli.add_command(command)


_register()


def main() -> None:
    """Console-script entry point."""
    cli(prog_name="prtv-bench")
