"""The durable record, safe names, atomic writes and the progress display."""

from __future__ import annotations

import io

import pytest

from prtv_bench.cli.progress import Progress
from prtv_bench.errors import ConfigError
from prtv_bench.results.store import (
    ResultStore,
    atomic_write_text,
    path_inside,
    read_records,
    safe_filename,
)


@pytest.mark.parametrize("name", ["../../x", "..", "", "/etc/passwd", "a/../../b", ".hidden",
                                  "prt-v (prune_narrow off)", "x" * 300, "c:\\evil", "\x00"])
def test_safe_filename_never_escapes(name, tmp_path):
    safe = safe_filename(name)
    assert safe and "/" not in safe and "\\" not in safe and ".." not in safe
    assert not safe.startswith(".") and len(safe) <= 80
    target = path_inside(tmp_path, "plans", name=name, suffix=".json")
    assert tmp_path.resolve() in target.parents and target.suffix == ".json"


def test_safe_filename_keeps_plain_names_and_separates_others():
    assert safe_filename("prt-v") == "prt-v"
    assert safe_filename("a/b") != safe_filename("a_b")        # no collision by cleaning


def test_atomic_write_leaves_no_temporary_files(tmp_path):
    path = tmp_path / "sub" / "f.txt"
    atomic_write_text(path, "one")
    atomic_write_text(path, "two")
    assert path.read_text() == "two"
    assert [p.name for p in path.parent.iterdir()] == ["f.txt"]


def test_store_records_once_and_locks_the_folder(tmp_path):
    with ResultStore(tmp_path, "fp", config_name="c") as store:
        store.append({"run_id": "a", "status": "solved", "x": float("nan")})
        store.append({"run_id": "a", "status": "failed"})       # never twice
        with pytest.raises(ConfigError, match="another prtv-bench batch"):
            ResultStore(tmp_path, "fp").open()
    header, rows = read_records(tmp_path)
    assert header["fingerprint"] == "fp"
    assert rows == [{"run_id": "a", "status": "solved", "x": None}]
    with ResultStore(tmp_path, "fp") as again:
        assert again.resumed and set(again.records) == {"a"}


def test_force_deletes_only_what_prtv_bench_wrote(tmp_path):
    (tmp_path / "README.md").write_text("mine")
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "notes.txt").write_text("mine too")
    (tmp_path / "figures" / "mine.png").write_bytes(b"\x89PNG user's own")
    (tmp_path / "plans").mkdir()
    (tmp_path / "plans" / "mine.json").write_text("{}")
    (tmp_path / "plans" / "a.json").write_text("{}")
    (tmp_path / "figures" / "table1_comparison.png").write_bytes(b"\x89PNG")
    with ResultStore(tmp_path, "one") as store:
        store.append({"run_id": "a", "status": "solved", "plan_file": "plans/a.json"})
    atomic_write_text(tmp_path / "table1.md", "old")
    (tmp_path / "meta.json").write_text('{"figures": ["figures/table1_comparison.png"]}')
    with ResultStore(tmp_path, "two") as store:     # another config: the folder grows
        assert set(store.records) == {"a"} and store.header["fingerprint"] == "one"
    with ResultStore(tmp_path, "two", force=True) as store:
        assert store.records == {}
    assert (tmp_path / "README.md").read_text() == "mine"
    assert (tmp_path / "figures" / "notes.txt").exists()
    assert not (tmp_path / "table1.md").exists()
    # the plan file a record named and the figure meta.json listed go; the user's stay
    assert not (tmp_path / "plans" / "a.json").exists()
    assert not (tmp_path / "figures" / "table1_comparison.png").exists()
    assert (tmp_path / "figures" / "mine.png").exists()
    assert (tmp_path / "plans" / "mine.json").exists()


def test_force_deletes_the_study_figures_meta_json_does_not_list(tmp_path):
    """After a --no-figures batch meta.json lists no figures; --force must still remove the
    figures a study draws (the report would embed the old study's)."""
    (tmp_path / "figures").mkdir()
    for name in ("table1_comparison.png", "plan_ws.png", "sweep_prt-v.png", "mine.png"):
        (tmp_path / "figures" / name).write_bytes(b"\x89PNG")
    with ResultStore(tmp_path, "one") as store:
        store.append({"run_id": "a", "status": "solved"})
    (tmp_path / "meta.json").write_text("{}")
    with ResultStore(tmp_path, "one", force=True):
        pass
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == ["mine.png"]


def test_progress_plain_when_not_a_tty():
    out = io.StringIO()
    p = Progress(stream=out, tty=False)
    p.start(20)
    for i in range(20):
        p.update({"status": "solved" if i % 4 else "timeout"})
    p.close()
    lines = out.getvalue().splitlines()
    assert lines[0] == "progress: 20 runs"
    assert "\r" not in out.getvalue() and len(lines) <= 13
    assert lines[-1].startswith("progress: 20/20 runs  solved 15  failed 5")


def test_progress_bar_on_a_tty_and_quiet():
    out = io.StringIO()
    p = Progress(stream=out, tty=True)
    p.start(4, [{"status": "solved"}])
    p.update({"status": "error"})
    p.close()
    text = out.getvalue()
    assert "\r" in text and "[" in text and "2/4 runs" in text and "(1 errors)" in text
    assert "ETA" in text
    quiet = io.StringIO()
    q = Progress(stream=quiet, quiet=True, tty=True)
    q.start(2)
    q.update({"status": "solved"})
    q.message("hello")
    q.close()
    assert quiet.getvalue() == ""
