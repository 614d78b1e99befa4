"""A results folder written before the results-folder redesign still loads.

``data/old_folder`` was written by ``prtv-bench run`` (test planners ``fake`` and
``fake-error``, workspace ``open``, seeds 0 and 1, ``--no-figures``) with the code of that
time (runs.parquet left out to keep it small); ``data/old_folder_table.md`` is what
``prtv-bench table`` printed for it then.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from prtv_bench.cli import cli
from prtv_bench.results.folder import load_results
from prtv_bench.results.layout import CSV_FILE, FORMAT_COLUMNS, META_FILE, RECORDS_FILE
from prtv_bench.results.meta import Meta

DATA = Path(__file__).resolve().with_name("data")
OLD = DATA / "old_folder"
OLD_TABLE = (DATA / "old_folder_table.md").read_text(encoding="utf-8")


def test_load_results_reads_the_old_folder():
    res = load_results(OLD)
    assert res.source == RECORDS_FILE and len(res.runs) == 4
    assert list(res.runs.columns[: len(FORMAT_COLUMNS)]) == FORMAT_COLUMNS
    assert sorted(res.runs["status"]) == ["error", "failed", "failed", "solved"]
    assert isinstance(res.meta, Meta) and res.has_meta
    assert res.meta.status == "complete" and res.meta.runs_recorded == 4
    assert res.time_limit_s == 5.0 and res.config["name"] == "tiny"
    assert res.meta.prtv_bench_version and res.meta.started and not res.meta.extra


def test_table_prints_the_same_table_as_before(tmp_path):
    out = CliRunner().invoke(cli, ["table", str(OLD)])
    assert out.exit_code == 0, out.output
    assert out.output == OLD_TABLE == (OLD / "table1.md").read_text(encoding="utf-8")
    csv_only = tmp_path / "csv-only"      # the derived files without the durable record
    csv_only.mkdir()
    for name in (CSV_FILE, META_FILE):
        shutil.copy(OLD / name, csv_only / name)
    assert load_results(csv_only).source == CSV_FILE
    out = CliRunner().invoke(cli, ["table", str(csv_only)])
    assert out.exit_code == 0 and out.output == OLD_TABLE


def test_meta_round_trips_in_the_files_key_order():
    import json

    data = json.loads((OLD / META_FILE).read_text(encoding="utf-8"))
    meta = Meta.from_dict(data)
    assert list(meta.to_dict()) == list(data) and meta.to_dict() == data
    foreign = Meta.from_dict({"version": "0.1.0", "created": "2025-01-02"})
    assert foreign.get("created") == "2025-01-02" and foreign.prtv_bench_version == ""


@pytest.mark.parametrize("key, value, needle", [
    ("time_limit_s", "x", "time_limit_s: must be a number, got 'x'"),
    ("jobs", True, "jobs: must be an integer, got True"),
    ("runs_expected", [3], "runs_expected: must be an integer"),
    ("planners", "prt", "planners: must be a list"),
])
def test_a_wrongly_typed_meta_key_is_one_line_naming_it(tmp_path, key, value, needle):
    """`"time_limit_s": "x"` in meta.json made `table` and `report` a traceback."""
    folder = tmp_path / "f"
    shutil.copytree(OLD, folder)
    meta = json.loads((folder / META_FILE).read_text())
    meta[key] = value
    (folder / META_FILE).write_text(json.dumps(meta))
    for args in (["table", str(folder)], ["report", str(folder), "--out",
                                           str(tmp_path / "r.html")]):
        res = CliRunner().invoke(cli, args)
        assert res.exit_code == 2, res.output
        assert needle in res.output and "meta.json" in res.output
        assert len(res.output.strip().splitlines()) == 1
