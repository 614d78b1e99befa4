"""Click's own usage errors (an unknown command or option, a missing argument, a value its
types refuse) are one line on stderr and exit 2, like every other bad input: the command,
click's message and where its options are listed."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from prtv_bench.cli import cli


@pytest.mark.parametrize("args, where, needle", [
    (["tabel"], "prtv-bench", "No such command 'tabel'"),
    (["--bogus"], "prtv-bench", "No such option '--bogus'"),
    (["plan"], "prtv-bench plan", "Missing argument 'WORKSPACE'"),
    (["plan", "ws.yaml", "-q"], "prtv-bench plan", "No such option '-q'"),
    (["run", "--jobs", "x"], "prtv-bench run", "'x' is not a valid integer"),
    (["table"], "prtv-bench table", "Missing argument 'RESULTS'"),
    (["simulate", "."], "prtv-bench simulate", "is a directory"),
    # click raises these two without a context: the command is the one being invoked
    (["plan", "ws.yaml", "--out"], "prtv-bench plan", "Option '--out' requires an argument"),
    (["run", "x", "--no-figures=1"], "prtv-bench run",
     "Option '--no-figures' does not take a value"),
])
def test_a_usage_error_is_one_line_and_exit_2(args, where, needle, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(cli, args, prog_name="prtv-bench")
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"error: {where}: "), lines[0]
    assert needle in lines[0]
    assert lines[0].endswith(f"(see '{where} --help')")
    assert result.stdout == ""


def test_no_arguments_still_shows_the_help():
    result = CliRunner().invoke(cli, [], prog_name="prtv-bench")
    assert "Usage: prtv-bench [OPTIONS] COMMAND" in result.output
    assert "Commands:" in result.output
