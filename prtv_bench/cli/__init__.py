"""The ``prtv-bench`` command line: thin click glue over library calls.

Only this package prints. Every :class:`~prtv_bench.errors.InputError` (bad config,
workspace or plan file, bad option value) becomes one line on stderr and exit code 2;
no traceback reaches the user for bad input.
"""

from __future__ import annotations

import gc
import importlib
import sys

import click

from prtv_bench import __version__
from prtv_bench.cli.exit_codes import EXIT_BAD_INPUT, EXIT_INTERRUPTED
from prtv_bench.errors import InputError


class OneLineUsageError(click.UsageError):
    """A usage error (an unknown option or command, a missing argument, a value click's
    types refuse) shown as one line, the project's rule for bad input: the command
    (``where``), click's own message and where the options are listed. Click's default is
    four lines (usage, hint, a blank line, the message)."""

    def __init__(self, message: str, ctx: click.Context | None, where: str) -> None:
        super().__init__(message, ctx)
        self.where = where

    def show(self, file=None) -> None:
        message = self.format_message().rstrip(".")
        click.echo(f"error: {self.where}: {message} (see '{self.where} --help')",
                   file=file, err=file is None)


def _one_line(err: click.UsageError, group: click.Context | None = None) -> click.UsageError:
    """``err`` as a :class:`OneLineUsageError`; the "no arguments: show the help" signal
    of click stays as it is (click >= 8.2, which pyproject requires). Some parser errors
    ("requires an argument", "does not take a value") come without a context: the command
    is then the one ``group`` was invoking."""
    if isinstance(err, (OneLineUsageError, click.exceptions.NoArgsIsHelpError)):
        return err
    if err.ctx is not None:
        where = err.ctx.command_path
    elif group is not None:
        where = " ".join(filter(None, [group.command_path, group.invoked_subcommand]))
    else:
        where = "prtv-bench"
    return OneLineUsageError(err.format_message(), err.ctx, where)


class GuardedGroup(click.Group):
    """A click group that turns the project's input errors into exit code 2, and so an
    output that cannot be written (a read-only folder, a full disk): every command checks
    its output paths before long work (:func:`prtv_bench.fileio.check_output_file`), and
    an OSError that still escapes is one line naming the file, never a traceback."""

    def make_context(self, info_name, args, parent=None, **extra) -> click.Context:
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click.UsageError as err:         # the group's own options
            raise _one_line(err) from None

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except click.UsageError as err:         # a command's name, options or arguments
            raise _one_line(err, ctx) from None
        except InputError as err:
            click.echo(f"error: {err}", err=True)
            ctx.exit(EXIT_BAD_INPUT)
        except OSError as err:
            where = f"{err.filename}: " if err.filename else ""
            click.echo(f"error: {where}cannot write or read: {err.strerror or err}", err=True)
            ctx.exit(EXIT_BAD_INPUT)
        except KeyboardInterrupt:
            # Ctrl-C before a command's own handling (imports, config loading): exit 130
            # as a stopped batch does, not click's "Aborted!" with 1 (a failed check)
            click.echo("interrupted", err=True)
            ctx.exit(EXIT_INTERRUPTED)


#: command -> (module of prtv_bench.cli, attribute, first sentence of its help). A command's
#: module is imported when the command runs, not for ``prtv-bench --help``: importing all
#: seven modules (their click decorators) was a fifth of the start-up of ``--help``. The
#: sentences are the commands' own (tests/cli/test_lazy_commands.py checks that they agree).
LAZY_COMMANDS: dict[str, tuple[str, str, str]] = {
    "check": ("batch", "check_command",
              "Check a results folder against bars, for CI: exit 1 naming each bar missed."),
    "compare": ("compare", "compare_command",
                "Compare the results folder CANDIDATE against BASELINE, per planner x "
                "workspace (x grid point of a sweep): success ratio and locomotion-feasible "
                "ratio (Fisher exact), median plan time and total steps (Mann-Whitney U), "
                "all p values Holm-adjusted together."),
    "export": ("export", "export_command",
               "Export the runs of the results folder RESULTS as OMPL benchmark logs."),
    "plan": ("plan", "plan_command",
             "Plan one support-polygon trajectory from start to goal of WORKSPACE."),
    "report": ("report", "report_command",
               "Write one self-contained HTML report of the results folder RESULTS: config, "
               "Table I, PRT-V vs OMPL, figures, sweep heat maps, failed runs."),
    "run": ("batch", "run_command",
            "Run every (planner, workspace, condition, seed) of CONFIG in parallel."),
    "schema": ("batch", "schema_command",
               "Print the JSON Schema of a workspace file or a run config (for editors)."),
    "show": ("show", "show_command",
             "Show one run of RESULTS: status and reason, seed and spawn key, parameters, "
             "locomotion violations by constraint, its files; optionally draw or animate "
             "its plan."),
    "simulate": ("simulate", "simulate",
                 "Roll the octahedron along the support polygons of PLAN and check every "
                 "constraint."),
    "sweep": ("batch", "sweep_command",
              "Run CONFIG over a grid of planner parameter values (its sweep: section or "
              "--grid)."),
    "table": ("batch", "table_command",
              "Print Table I of a results folder (markdown, csv or LaTeX)."),
}


class LazyGroup(GuardedGroup):
    """A :class:`GuardedGroup` whose commands are imported on first use (click's lazy
    subcommand pattern); ``--help`` lists them from :data:`LAZY_COMMANDS`."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*self.commands, *LAZY_COMMANDS})

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name in self.commands:
            return self.commands[cmd_name]
        entry = LAZY_COMMANDS.get(cmd_name)
        if entry is None:
            return None
        module, attribute, _ = entry
        command = getattr(importlib.import_module(f"prtv_bench.cli.{module}"), attribute)
        self.add_command(command, cmd_name)
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The "Commands" section as click writes it, from the table (no imports)."""
        names = self.list_commands(ctx)
        limit = formatter.width - 6 - max(len(name) for name in names)
        rows = []
        for name in names:
            command = self.commands.get(name) or click.Command(name,
                                                               help=LAZY_COMMANDS[name][2])
            if not command.hidden:
                rows.append((name, command.get_short_help_str(limit)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="prtv-bench")
@click.option("-v", "--verbose", count=True, help="Log more (-v info, -vv debug).")
def cli(verbose: int) -> None:
    """Benchmark PRT, PRT with stopovers and PRT-V path planning for the VTT robot."""
    import logging  # here, not at the top: `prtv-bench --help` never configures logging

    level = logging.WARNING - 10 * min(verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s",
                        stream=sys.stderr)


def main() -> None:
    """Console-script entry point.

    Once the command is done (click ends it with ``sys.exit``), everything the process
    still holds goes to the garbage collector's permanent generation (:func:`gc.freeze`),
    so the interpreter's shutdown does not traverse it in one last collection: the
    numpy, shapely and pydantic objects of a ``plan`` made that collection about a fifth
    of the command's wall time (0.458 against 0.363 s, medians of 21 runs alternating,
    ``startup_small.yaml``). The operating system reclaims the memory either way; what
    must happen at exit does not wait for the collector: files are closed by ``with``
    blocks, the results store writes through its own descriptors, logging flushes from
    ``atexit``, and the loky pool and the dask session are shut down by the batch itself.
    ``main`` is meant to be the last thing a process does: what it leaves behind is never
    collected.
    """
    try:
        cli(prog_name="prtv-bench")
    finally:
        gc.freeze()
