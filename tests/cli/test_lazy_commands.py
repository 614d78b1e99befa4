"""The command list of ``prtv-bench --help`` comes from a table (the commands' modules are
imported only when a command runs): it must say what the commands themselves say, and
every command of the table must run."""

from __future__ import annotations

import importlib

import click
import pytest
from click.testing import CliRunner

from prtv_bench.cli import LAZY_COMMANDS, cli


@pytest.mark.parametrize("name", sorted(LAZY_COMMANDS))
def test_the_help_table_says_what_each_command_says(name):
    module, attribute, sentence = LAZY_COMMANDS[name]
    command = getattr(importlib.import_module(f"prtv_bench.cli.{module}"), attribute)
    assert isinstance(command, click.Command)
    assert command.name == name
    stub = click.Command(name, help=sentence)
    for limit in (30, 45, 80, 10_000):  # any terminal width
        assert stub.get_short_help_str(limit) == command.get_short_help_str(limit)


def test_help_lists_every_command_once_and_each_one_answers_its_own_help():
    runner = CliRunner()
    listing = runner.invoke(cli, ["--help"])
    assert listing.exit_code == 0, listing.output
    section = listing.output.split("Commands:", 1)[1].splitlines()
    listed = [line.split()[0] for line in section if line.strip()]
    assert listed == sorted(LAZY_COMMANDS)
    for name in listed:
        result = runner.invoke(cli, [name, "--help"])
        assert result.exit_code == 0, (name, result.output)
        assert result.output.startswith(f"Usage: cli {name}"), result.output


def test_an_unknown_command_is_a_usage_error_naming_it():
    result = CliRunner().invoke(cli, ["tabel"])
    assert result.exit_code == 2
    assert "No such command 'tabel'" in result.output
