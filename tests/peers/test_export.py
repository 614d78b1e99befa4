"""``prtv-bench export RESULTS --ompl-log FILE``, checked with OMPL's own parser."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from prtv_bench.cli import GuardedGroup
from prtv_bench.cli.export import COMMANDS
from prtv_bench.errors import ConfigError
from prtv_bench.export.ompl_log import (
    OMPL_STATUS_ENUM,
    RUN_PROPERTIES,
    export_ompl_log,
    ompl_status_index,
)
from prtv_bench.results.folder import load_results

CLI = GuardedGroup(commands={c.name: c for c in COMMANDS})


def query(db: Path, sql: str) -> list[tuple]:
    with sqlite3.connect(db) as con:
        return con.execute(sql).fetchall()


def test_one_experiment_log_is_accepted_by_ompl_benchmark_statistics(
        tmp_path, results_dir, ompl_benchmark_statistics):
    """Exactly the documented check: ompl_benchmark_statistics -d db.sqlite FILE."""
    runs = pd.read_parquet(results_dir / "runs.parquet")
    log = tmp_path / "arena.log"
    result = CliRunner().invoke(CLI, ["export", str(results_dir), "--ompl-log", str(log),
                                      "--experiments", "all"])
    assert result.exit_code == 0, result.output
    assert f"ompl_benchmark_statistics -d db.sqlite {log}" in result.output
    db = tmp_path / "db.sqlite"
    done = ompl_benchmark_statistics(db, log)
    assert done.returncode == 0, done.stderr
    assert query(db, "SELECT count(*) FROM runs") == [(len(runs),)]
    assert query(db, "SELECT count(*) FROM experiments") == [(1,)]
    per_planner = dict(query(db, "SELECT p.name, count(*) FROM runs r JOIN plannerConfigs p "
                                 "ON r.plannerid = p.id GROUP BY p.name"))
    assert per_planner == runs.groupby("planner").size().to_dict()
    # every run property became a column; values survive the trip
    columns = {row[1] for row in query(db, "PRAGMA table_info(runs)")}
    assert {p.name.replace(" ", "_") for p in RUN_PROPERTIES} <= columns
    assert query(db, "SELECT sum(solved) FROM runs") == [(int(runs.success.sum()),)]
    total = query(db, "SELECT sum(time) FROM runs")[0][0]
    assert total == pytest.approx(runs.plan_time_s.sum())
    timeouts = query(db, "SELECT e.description FROM runs r JOIN enums e ON e.name = 'status' "
                         "AND e.value = r.status WHERE r.run_status = 1")
    assert timeouts == [("Timeout",)] * int((runs.status == "timeout").sum())
    nulls = query(db, "SELECT count(*) FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id "
                      "WHERE p.name = 'ompl-rrtconnect' AND r.min_nominal_length IS NULL")
    assert nulls == [(int((runs.planner == "ompl-rrtconnect").sum()),)]
    settings = dict(query(db, "SELECT name, settings FROM plannerConfigs"))
    assert "alpha = 0.5" in settings["prt-v"] and "disk_radius_m" in settings["ompl-rrtconnect"]
    exp = query(db, "SELECT name, timelimit, runcount, hostname, date FROM experiments")[0]
    assert exp == ("tiny", 60.0, 9, "test_host", "2025-01-02 03:04:05")


def test_one_experiment_per_condition_fills_one_row_per_run(
        tmp_path, results_dir, ompl_benchmark_statistics):
    runs = pd.read_parquet(results_dir / "runs.parquet")
    logs = export_ompl_log(results_dir, tmp_path / "arena.log")
    assert [e.experiment for e in logs] == ["ws1_random_circles-c0", "ws1_random_circles-c1",
                                            "ws2_zigzag"]
    assert [e.path.name for e in logs] == ["arena-ws1_random_circles-c0.log",
                                           "arena-ws1_random_circles-c1.log",
                                           "arena-ws2_zigzag.log"]
    assert not (tmp_path / "arena.log").exists()
    db = tmp_path / "db.sqlite"
    done = ompl_benchmark_statistics(db, *(e.path for e in logs))
    assert done.returncode == 0, done.stderr
    assert query(db, "SELECT count(*) FROM runs") == [(len(runs),)]
    rows = query(db, "SELECT name, workspace, condition, runcount FROM experiments ORDER BY id")
    assert rows == [("ws1_random_circles-c0", "ws1_random_circles", 0, 3),
                    ("ws1_random_circles-c1", "ws1_random_circles", 1, 3),
                    ("ws2_zigzag", "ws2_zigzag", None, 3)]
    # each experiment: 3 planners x 3 seeds, and the planner configs are shared
    assert query(db, "SELECT experimentid, count(*) FROM runs GROUP BY experimentid") == \
        [(1, 9), (2, 9), (3, 9)]
    assert query(db, "SELECT count(*) FROM plannerConfigs") == [(3,)]


def test_a_single_instance_folder_writes_exactly_file(tmp_path, build_results,
                                                      ompl_benchmark_statistics):
    folder = build_results(tmp_path / "one", figures=False)
    runs = pd.read_parquet(folder / "runs.parquet")
    runs[runs.workspace == "ws2_zigzag"].to_parquet(folder / "runs.parquet")
    log = tmp_path / "one.log"
    (written,) = export_ompl_log(folder, log)
    assert written.path == log and written.runs == 9
    db = tmp_path / "db.sqlite"
    assert ompl_benchmark_statistics(db, log).returncode == 0
    assert query(db, "SELECT count(*) FROM runs") == [(9,)]


def test_sweep_grid_points_are_planner_blocks(tmp_path, sweep_results_dir,
                                              ompl_benchmark_statistics):
    logs = export_ompl_log(sweep_results_dir, tmp_path / "sweep.log", experiments="workspace")
    assert [e.planners for e in logs] == [6, 6]
    db = tmp_path / "db.sqlite"
    assert ompl_benchmark_statistics(db, *(e.path for e in logs)).returncode == 0
    names = sorted(n for (n,) in query(db, "SELECT name FROM plannerConfigs"))
    assert "prt-v [alpha=0.3]" in names and "prt-v [alpha=0.5]" in names
    assert query(db, "SELECT count(*) FROM runs") == [(54,)]


def test_log_text_follows_ompls_layout(results_dir, tmp_path):
    (log,) = export_ompl_log(results_dir, tmp_path / "a.log", experiments="all")
    lines = log.path.read_text().splitlines()
    assert lines[0] == "prtv-bench version 0.1.0"
    assert lines[1] == "Experiment tiny"
    assert "3 planners" in lines
    assert "|".join(("status", *OMPL_STATUS_ENUM)) in lines
    assert "run_status|solved|timeout|failed|error" in lines
    assert f"{len(RUN_PROPERTIES)} properties for each run" in lines
    assert lines[-1] == "."
    runs = [ln for ln in lines if ln.endswith("; ")]
    assert len(runs) == 27 and all(ln.count("; ") == len(RUN_PROPERTIES) for ln in runs)


def test_status_mapping_to_ompls_enum():
    assert OMPL_STATUS_ENUM[ompl_status_index("solved")] == "Exact solution"
    assert OMPL_STATUS_ENUM[ompl_status_index("timeout", "time limit exceeded")] == "Timeout"
    assert OMPL_STATUS_ENUM[ompl_status_index("error", "boom")] == "Crash"
    assert OMPL_STATUS_ENUM[ompl_status_index("failed", "no roadmap path")] == "Unknown status"
    assert OMPL_STATUS_ENUM[ompl_status_index(
        "failed", "start [2.0, 1.0] is not free for a disk")] == "Invalid start"


def test_csv_and_jsonl_fallbacks(tmp_path, build_results):
    folder = build_results(tmp_path / "csv", csv_only=True, figures=False)
    res = load_results(folder)
    assert res.source == "runs.csv" and len(res.runs) == 27
    # an interrupted batch: only the runner's runs.jsonl
    jl = tmp_path / "jsonl"
    jl.mkdir()
    rows = res.runs.head(4).astype(object).where(res.runs.head(4).notna(), None)
    lines = [json.dumps({"kind": "header", "format": "prtv-bench-runs/1", "fingerprint": "x"})]
    lines += [json.dumps({"kind": "run", **r}, default=str) for r in rows.to_dict("records")]
    (jl / "runs.jsonl").write_text("\n".join(lines) + "\n")
    res = load_results(jl)
    assert res.source == "runs.jsonl" and len(res.runs) == 4
    (log,) = export_ompl_log(jl, tmp_path / "j.log", experiments="all")
    assert log.runs == 4


def test_bad_results_folders_exit_2_with_one_line(tmp_path, results_dir):
    runner = CliRunner()
    cases = {
        "missing": tmp_path / "nope",
        "file": results_dir / "meta.json",
        "empty": tmp_path,
    }
    for what, path in cases.items():
        result = runner.invoke(CLI, ["export", str(path), "--ompl-log", str(tmp_path / "x")])
        assert result.exit_code == 2, what
        assert result.output.startswith(f"error: {path}"), result.output
        assert "Traceback" not in result.output
    bad = tmp_path / "badcols"
    bad.mkdir()
    pd.DataFrame({"planner": ["prt"], "seed": [0]}).to_csv(bad / "runs.csv", index=False)
    with pytest.raises(ConfigError, match="missing column"):
        load_results(bad)
    empty = tmp_path / "norows"
    empty.mkdir()
    pd.DataFrame(columns=["planner", "workspace", "status"]).to_csv(empty / "runs.csv",
                                                                     index=False)
    with pytest.raises(ConfigError, match="holds no runs"):
        export_ompl_log(empty, tmp_path / "e.log")
    (results_dir / "meta.json").write_text("{not json")
    with pytest.raises(ConfigError) as err:
        load_results(results_dir)
    assert err.value.file.endswith("meta.json")
    result = runner.invoke(CLI, ["export", str(tmp_path)])
    assert result.exit_code == 2 and "--ompl-log" in result.output
