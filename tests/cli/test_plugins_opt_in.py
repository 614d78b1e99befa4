"""A run config's ``plugins:`` import and run code: ``run``/``sweep`` refuse them unless the
user opts in with --allow-plugins or PRTV_BENCH_ALLOW_PLUGINS=1."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from runner.batch_testkit import write_config  # tests/ is on sys.path (tests/conftest.py)

from prtv_bench.cli import cli


@pytest.fixture
def cfg(tmp_path, monkeypatch):
    monkeypatch.delenv("PRTV_BENCH_ALLOW_PLUGINS", raising=False)
    return write_config(tmp_path, planners=["fake"], seeds=[0], workspaces=["open.yaml"])


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_a_config_with_plugins_is_refused_without_opting_in(cfg, tmp_path, command):
    extra = ["--grid", "alpha=0.3,0.5"] if command == "sweep" else []
    res = CliRunner().invoke(cli, [command, str(cfg), "--out", str(tmp_path / "o"), *extra])
    assert res.exit_code == 2
    assert "plugins: loads plugins (" in res.output and "--allow-plugins" in res.output
    assert "PRTV_BENCH_ALLOW_PLUGINS=1" in res.output
    assert len(res.output.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_allow_plugins_runs_it(cfg, tmp_path):
    res = CliRunner().invoke(cli, ["run", str(cfg), "--out", str(tmp_path / "o"), "-q",
                                   "--no-figures", "--allow-plugins"])
    assert res.exit_code == 0, res.output


def test_the_environment_variable_runs_it(cfg, tmp_path, monkeypatch):
    monkeypatch.setenv("PRTV_BENCH_ALLOW_PLUGINS", "1")
    res = CliRunner().invoke(cli, ["run", str(cfg), "--out", str(tmp_path / "o"), "-q",
                                   "--no-figures"])
    assert res.exit_code == 0, res.output
