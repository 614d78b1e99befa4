"""The exit codes of every ``prtv-bench`` command (docs/formats.md lists them)."""

EXIT_OK = 0
#: a ``check`` bar missed, or ``compare`` found the candidate significantly worse
EXIT_CHECK_FAILED = 1
#: bad input: a config, workspace or plan file, an option value, an unwritable output
EXIT_BAD_INPUT = 2
#: Ctrl-C or SIGTERM stopped a batch (every finished run is recorded)
EXIT_INTERRUPTED = 130
