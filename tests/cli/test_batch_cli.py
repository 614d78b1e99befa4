"""``prtv-bench run | sweep | table | check`` end to end on tiny configs."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner
from runner.batch_testkit import write_config  # tests/ is on sys.path (tests/conftest.py)

from prtv_bench.cli import cli


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """One small results folder: fake (some failures) and fake-error (errors on seed 1)."""
    tmp = tmp_path_factory.mktemp("batch-cli")
    cfg = write_config(tmp, planners=["fake", {"name": "fake-error", "label": "erring"}],
                       seeds=[0, 1, 2, 3])
    out = tmp / "out"
    res = invoke("run", cfg, "--out", out, "--jobs", 2)
    assert res.exit_code == 0, res.output
    return cfg, out, res.output


def test_run_writes_the_results_folder_and_prints_table1(results):
    _cfg, out, output = results
    assert "**Table I: open**" in output and "| Success ratio |" in output
    for name in ("runs.parquet", "runs.csv", "runs.jsonl", "meta.json", "table1.csv",
                 "table1.md"):
        assert (out / name).is_file(), name
    figures = {p.name for p in (out / "figures").iterdir()}
    assert {"table1_comparison.png", "distributions.png", "success_vs_time.png",
            "plan_open.png", "plan_dots.png"} <= figures
    df = pd.read_parquet(out / "runs.parquet")
    assert len(df) == 2 * 3 * 4 and df["run_id"].is_unique
    formats_columns = ["planner", "workspace", "condition", "seed", "status", "success",
                       "plan_time_s", "steps", "iterations", "tree_size", "resets",
                       "backtracks", "n_stopovers", "min_nominal_length",
                       "max_nominal_length", "path_length_m", "locomotion_time_s",
                       "locomotion_feasible", "error"]
    assert list(df.columns[: len(formats_columns)]) == formats_columns
    assert {"param_alpha", "param_mixing_factor", "run_id", "spawn_key", "seed_entropy",
            "grid_point", "reason"} <= set(df.columns)
    meta = json.loads((out / "meta.json").read_text())
    assert meta["complete"] and meta["runs_expected"] == 24 and meta["fingerprint"]
    assert meta["machine"]["cpu_count"] and meta["prtv_bench_version"]
    assert (out / "table1.md").read_text().startswith("**Table I: open**")


def test_rerun_resumes_and_a_smaller_config_reuses_the_records(results, tmp_path):
    cfg, out, _ = results
    again = invoke("run", cfg, "--out", out)
    assert again.exit_code == 0 and "0 runs this time, 24 already recorded" in again.output
    other = write_config(tmp_path, seeds=[0])
    res = invoke("run", other, "--out", out, "--no-figures")
    assert res.exit_code == 0 and "0 runs this time, 3 already recorded" in res.output
    invoke("run", cfg, "--out", out, "-q")        # the module's folder as it was


@pytest.mark.parametrize("fmt, expect", [
    ("markdown", "| Success ratio |"),
    ("csv", "grid_point,workspace,planner,label,runs,solved"),
    ("latex", "\\begin{tabular}"),
])
def test_table_formats(results, fmt, expect):
    res = invoke("table", results[1], "--format", fmt)
    assert res.exit_code == 0, res.output
    assert expect in res.output


def test_table_several_formats_and_errors(results, tmp_path):
    res = invoke("table", results[1], "--format", "md,tex", "--output", tmp_path / "t.txt")
    assert res.exit_code == 0
    text = (tmp_path / "t.txt").read_text()
    assert "| Success ratio |" in text and "\\toprule" in text
    assert invoke("table", results[1], "--format", "html").exit_code == 2
    res = invoke("table", tmp_path / "nothing-here")
    assert res.exit_code == 2 and "not a results folder" in res.output


def test_check_exits_1_naming_each_bar_missed(results):
    out = results[1]
    res = invoke("check", out, "--min-success", "erring=0.9", "--min-success", "fake=0.1",
                 "--max-mean-steps", "fake=1")
    assert res.exit_code == 1, res.output
    lines = res.output.splitlines()
    assert any(line.startswith("FAILED: erring: success ratio") and "< required 90%" in line
               for line in lines)
    assert any(line.startswith("ok:     fake: success ratio") for line in lines)
    assert any(line.startswith("FAILED: fake: mean total steps") and "> required 1" in line
               for line in lines)
    assert "2 of 3 bars missed" in res.output


def test_check_exits_0_when_every_bar_is_met(results):
    res = invoke("check", results[1], "--min-success", "fake=0%", "--max-mean-time",
                 "fake=60", "--max-mean-steps", "fake-error=100")
    assert res.exit_code == 0, res.output
    assert res.output.count("ok:") == 3


def test_check_bad_input_exits_2(results):
    assert invoke("check", results[1], "--min-success", "nobody=0.5").exit_code == 2
    assert invoke("check", results[1]).exit_code == 2
    assert invoke("check", results[1], "--min-success", "fake").exit_code == 2


def test_sweep_over_a_grid(tmp_path):
    cfg = write_config(tmp_path, planners=["fake"], workspaces=["open.yaml"], seeds=[0, 1])
    out = tmp_path / "sweep"
    res = invoke("sweep", cfg, "--out", out, "--grid", "alpha=0.3,0.6",
                 "--grid", "mixing_factor=[0.1, 0.5]")
    assert res.exit_code == 0, res.output
    summary = pd.read_csv(out / "table1.csv")
    assert list(summary["grid_point"]) == ["alpha=0.3,mixing_factor=0.1",
                                           "alpha=0.3,mixing_factor=0.5",
                                           "alpha=0.6,mixing_factor=0.1",
                                           "alpha=0.6,mixing_factor=0.5"]
    assert (summary["runs"] == 2).all()
    assert "| alpha | mixing_factor | planner |" in (out / "table1.md").read_text()
    assert (out / "figures" / "sweep_fake.png").is_file()
    df = pd.read_parquet(out / "runs.parquet")
    assert sorted(set(zip(df["param_alpha"], df["param_mixing_factor"], strict=True))) == \
        [(0.3, 0.1), (0.3, 0.5), (0.6, 0.1), (0.6, 0.5)]
    res = invoke("sweep", cfg, "--out", tmp_path / "x")
    assert res.exit_code == 2 and "no sweep grid" in res.output
    res = invoke("sweep", cfg, "--out", tmp_path / "x", "--grid", "alpha=0.3,-1")
    assert res.exit_code == 2 and "--grid.alpha[1]" in res.output


def test_run_without_config_runs_the_packaged_quick_config(tmp_path):
    """The README's main command on a fresh machine: no CONFIG, no checkout paths. A tiny
    time limit keeps it short (most runs time out); what matters is that it runs."""
    out = tmp_path / "quick"
    res = invoke("run", "--out", out, "--time-limit", "0.05", "--no-figures", "-q")
    assert res.exit_code == 0, res.output
    df = pd.read_parquet(out / "runs.parquet")
    assert len(df) == 48 and set(df["planner"]) == {"prt", "prt-stopover", "prt-v"}
    assert set(df["workspace"]) == {"ws1_random_circles", "ws2_zigzag", "ws3_two_passages"}
    timeouts = df[df["status"] == "timeout"]
    assert len(timeouts) and (timeouts["plan_time_s"] < 0.05 + 1.0).all()
    assert json.loads((out / "meta.json").read_text())["config"]["name"] == "quick"


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_backend_options_in_help(command):
    res = invoke(command, "--help")
    assert res.exit_code == 0
    assert "--backend [local|dask]" in res.output and "--scheduler ADDRESS" in res.output


def test_backend_option_contradiction_exits_2(tmp_path):
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0])
    res = invoke("run", cfg, "--out", tmp_path / "o", "--backend", "local", "--scheduler",
                 "tcp://127.0.0.1:8786")
    assert res.exit_code == 2 and "only for --backend dask" in res.output
    assert not (tmp_path / "o").exists()


def test_relative_out_folder_with_figures(tmp_path, monkeypatch):
    """`--out results/x` (relative, as in the README) with figures: the plan pictures come
    back as resolved paths, the others relative; meta.json lists them all relative."""
    cfg = write_config(tmp_path, planners=["fake"], seeds=[0])
    monkeypatch.chdir(tmp_path)
    res = invoke("run", cfg, "--out", "results/rel", "-q")
    assert res.exit_code == 0, res.output
    meta = json.loads((tmp_path / "results" / "rel" / "meta.json").read_text())
    assert meta["complete"] and "figures/table1_comparison.png" in meta["figures"]
    assert any(f.startswith("figures/plan_") for f in meta["figures"])
    assert all(not f.startswith("/") for f in meta["figures"])


def test_ctrl_c_before_a_batch_starts_is_exit_130(tmp_path, monkeypatch):
    """Ctrl-C while a command still loads was click's 'Aborted!' with exit 1 (a failed
    check); it is 130, as for a stopped batch."""
    import prtv_bench.runner.config as config_module

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(config_module, "load_run_config", interrupted)
    cfg = write_config(tmp_path)
    res = CliRunner().invoke(cli, ["run", str(cfg), "--out", str(tmp_path / "o"), "-q"])
    assert res.exit_code == 130, res.output
    assert "interrupted" in res.output and not (tmp_path / "o").exists()
