"""Exception hierarchy of prtv-bench.

Library code raises these; only the CLI turns them into one-line messages and exit codes
(``ConfigError``/``WorkspaceError`` -> exit 2). The runner records a ``PlanningError`` or any
other exception of one run as a row with its message and goes on.
"""

from __future__ import annotations


class PrtvBenchError(Exception):
    """Base of every error prtv-bench raises on purpose."""


class InputError(PrtvBenchError):
    """Bad user input: a file, a field of it, and why it is wrong.

    ``str(err)`` is the one line the CLI prints: ``FILE: FIELD: REASON``.
    """

    def __init__(self, reason: str, *, file: str | None = None, field: str | None = None):
        self.reason = reason
        self.file = file
        self.field = field
        super().__init__(self._format())

    def _format(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        parts.append(self.reason)
        return ": ".join(parts)

    def with_file(self, file: str) -> InputError:
        """Return the same error attributed to ``file`` (when it has no file yet)."""
        if self.file:
            return self
        return type(self)(self.reason, file=file, field=self.field)


class ConfigError(InputError):
    """A run config (or a command-line value overriding it) is invalid."""


class WorkspaceError(InputError):
    """A workspace file is invalid."""


class PlanFileError(InputError):
    """A plan file is invalid."""


class PlanningError(PrtvBenchError):
    """A planner could not run at all (as opposed to running and finding no path)."""


class PlanningTimeout(PlanningError):
    """A cooperative deadline inside a planning stage expired."""


class SimulationError(PrtvBenchError):
    """The locomotion simulation could not run on a plan."""
