"""The durable per-run record of a results folder, resume, and safe file writing.

Layout of a results folder (docs/formats.md §5 plus the runner's own state; the names are
:mod:`prtv_bench.results.layout`'s)::

    OUT/
      runs.jsonl          append-only durable record: a header line, then one line per run
      runs.parquet ...    derived files, rewritten atomically from runs.jsonl
      plans/              plan files of solved runs (docs/formats.md §4), one per run
      .prtv-bench/        lock file and "last will" records of workers killed by the watchdog

``runs.jsonl`` is the single source of truth. Only the batch's parent process writes it, one
``os.write`` of a whole line per finished run followed by ``fsync``: a run is either recorded
completely or not at all. A crash can at worst leave a half-written last line; :meth:`open`
detects it, cuts it off (the run is then simply re-run) and says so in :attr:`repairs`. A
line that does not parse, or a second record of an already recorded run, is dropped the same
way, so that after any crash and resume every run is recorded exactly once.

A run asked for again (``run --rerun``: stale, failed or timed-out runs) is recorded as a
new line with ``"supersedes"`` (the status it replaces); it replaces the earlier record of
that run when the file is read, and the earlier line stays in the file (the history of the
folder; nothing recorded is ever rewritten).

The header line carries the fingerprint of the config that first wrote the folder
(:attr:`ResultStore.header`). A folder grows: which recorded runs are still valid for a
config is decided run by run (:mod:`prtv_bench.runner.triage`), not by that fingerprint.
``force`` deletes the files prtv-bench wrote there (and only those).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Iterable
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from prtv_bench.errors import ConfigError
from prtv_bench.fileio import (  # noqa: F401 - re-exported for callers of the store
    _fsync_dir,
    atomic_output,
    atomic_write_bytes,
    atomic_write_text,
)
from prtv_bench.results.layout import (  # noqa: F401 - re-exported for callers of the store
    CSV_FILE,
    DERIVED_FILES,
    FIGURES_DIR,
    META_FILE,
    PARQUET_FILE,
    PLANS_DIR,
    RECORD_FORMAT,
    RECORDS_FILE,
    STATE_DIR,
    record_problem,
)

#: the figures a study draws (prtv_bench.study, plots): --force deletes these whether or not
#: meta.json lists them
FIGURE_PATTERNS = ("table1_comparison.png", "distributions.png", "success_vs_time.png",
                   "plan_*.png", "sweep_*.png")

#: the key of a record that replaces an earlier record of its run (``run --rerun``)
SUPERSEDES = "supersedes"

_SAFE_CHARS = re.compile(r"[^A-Za-z0-9._-]+|\.{2,}")


# ---------------------------------------------------------------------------- file names
def safe_filename(name: str, *, max_len: int = 80) -> str:
    """A file name derived from ``name`` that cannot leave its folder.

    Anything but ``[A-Za-z0-9._-]`` becomes ``_``; leading dots and separators are stripped,
    so ``../../x`` can never climb out. When the name had to change (or is too long) a short
    hash of the original is appended so that two different names never collide.
    """
    cleaned = re.sub(r"_{2,}", "_", _SAFE_CHARS.sub("_", str(name))).strip("._-")
    if cleaned == str(name) and 0 < len(cleaned) <= max_len:
        return cleaned
    digest = hashlib.sha1(str(name).encode("utf-8")).hexdigest()[:8]
    cleaned = cleaned[: max_len - 9] or "x"
    return f"{cleaned}-{digest}"


def path_inside(folder: str | os.PathLike[str], *dirs: str, name: str,
                suffix: str = "") -> Path:
    """``folder/dir/.../name+suffix`` with every derived part sanitised (so that a planner
    or workspace called ``../../x`` stays inside ``folder``), checked to stay inside."""
    base = Path(folder).resolve()
    target = base.joinpath(*(safe_filename(d) for d in dirs),
                           safe_filename(name, max_len=120) + suffix).resolve()
    if base not in target.parents:  # pragma: no cover - belt and braces
        raise ValueError(f"refusing to write outside {base}: {target}")
    return target


def file_in(folder: str | os.PathLike[str], rel: Any, subdirs: tuple[str, ...],
            suffix: str) -> Path | None:
    """``folder/<subdir>/<name><suffix>`` that ``rel`` names, for one of ``subdirs``, directly
    inside it after symlinks are resolved; else None (``../../etc/passwd``, an absolute path,
    a deeper path or another suffix)."""
    if not isinstance(rel, str) or not rel:
        return None
    parts = Path(rel).parts
    if len(parts) != 2 or parts[0] not in subdirs or not parts[1].endswith(suffix) \
            or (suffix and parts[1] in (suffix, "." + suffix)):     # no name before it
        return None
    base = Path(folder).resolve()
    target = (base / rel).resolve()
    return target if target.parent == base / parts[0] else None


def saved_plan_path(folder: str | os.PathLike[str], rel: Any) -> Path | None:
    """The plan file a row's ``plan_file`` names, when it is one: ``plans/<name>.json``
    directly inside ``folder`` (:func:`file_in`), else None. A row is data read from disk;
    a ``plan_file`` of ``../../etc/passwd`` is not followed by the readers (``show``, the
    report, the plan pictures)."""
    return file_in(folder, rel, (PLANS_DIR,), ".json")


def json_default(value: Any) -> Any:
    """JSON encoder fallback for numpy scalars and arrays."""
    if hasattr(value, "item") and callable(value.item):
        try:
            return value.item()
        except (TypeError, ValueError):
            pass
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, (set, frozenset, tuple)):
        return list(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def dumps_line(record: dict[str, Any]) -> bytes:
    """One JSONL line. NaN/inf become null so that every line is strict JSON."""
    clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
             for k, v in record.items()}
    return (json.dumps(clean, default=json_default, allow_nan=False,
                       separators=(",", ":")) + "\n").encode("utf-8")


# ---------------------------------------------------------------------------- the store
def check_writable(out_dir: Path) -> None:
    """Create ``out_dir`` and prove a file can be written and fsynced there, before any run
    starts. Raises ConfigError naming the folder."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"cannot create the output folder: {err.strerror or err}",
                          file=str(out_dir)) from None
    if not out_dir.is_dir():
        raise ConfigError("the output path exists and is not a folder", file=str(out_dir))
    try:
        fd, tmp = tempfile.mkstemp(prefix=".write-probe.", dir=out_dir)
        try:
            os.write(fd, b"probe")
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(tmp)
    except OSError as err:
        raise ConfigError(f"the output folder cannot be written: {err.strerror or err}",
                          file=str(out_dir)) from None


class ResultStore:
    """The append-only ``runs.jsonl`` of one results folder.

    Use as a context manager: :meth:`open` (check writability, lock, load, repair) and
    :meth:`close`. :attr:`records` maps ``run_id`` to the recorded row.
    """

    def __init__(self, out_dir: str | os.PathLike[str], fingerprint: str, *,
                 config_name: str = "", force: bool = False):
        self.out_dir = Path(out_dir)
        self.fingerprint = fingerprint
        self.config_name = config_name
        self.force = force
        self.records: dict[str, dict[str, Any]] = {}
        #: the header line of runs.jsonl (its ``fingerprint``: the config that created it)
        self.header: dict[str, Any] = {}
        self.repairs: list[str] = []
        self.resumed = False
        self._fd: int | None = None
        self._lock_fd: int | None = None

    # -------------------------------------------------------------- paths
    @property
    def records_path(self) -> Path:
        return self.out_dir / RECORDS_FILE

    @property
    def state_dir(self) -> Path:
        return self.out_dir / STATE_DIR

    @property
    def killed_dir(self) -> Path:
        """Where a worker's watchdog leaves the row of a run it had to kill."""
        return self.state_dir / "killed"

    # -------------------------------------------------------------- lifecycle
    def __enter__(self) -> ResultStore:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> ResultStore:
        check_writable(self.out_dir)
        self.state_dir.mkdir(exist_ok=True)
        self._lock()
        try:
            if self.force:
                self._clear()
            self._check_meta()
            if self.records_path.exists():
                self._load()
            else:
                self._refuse_lost_record()
            if self.records_path.exists() and self.records_path.stat().st_size > 0:
                self.resumed = True
            else:
                self._write_header()
            self._fd = os.open(self.records_path, os.O_WRONLY | os.O_APPEND)
            shutil.rmtree(self.killed_dir, ignore_errors=True)
            self.killed_dir.mkdir(parents=True, exist_ok=True)
        except BaseException:
            self.close()
            raise
        return self

    def _refuse_lost_record(self) -> None:
        """ConfigError when ``runs.jsonl`` is missing while the tables rebuilt from it still
        list runs: it was deleted (not damaged: damaged lines are repaired and their runs run
        again, as a crash can leave them), and starting afresh would re-run every run and
        overwrite the last copy of their results (``runs.parquet``)."""
        count, name = derived_run_count(self.out_dir)
        if count:
            raise ConfigError(f"{RECORDS_FILE} (the record of the runs) is missing, but {name} "
                              f"lists {count} run(s) of an earlier batch: restore "
                              f"{RECORDS_FILE}, or use --force to start over (which deletes "
                              f"{name})", file=str(self.out_dir))

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._lock_fd is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._lock_fd, fcntl.LOCK_UN)
            os.close(self._lock_fd)
            self._lock_fd = None

    # -------------------------------------------------------------- recording
    def append(self, row: dict[str, Any], *, supersede: bool = False) -> None:
        """Record one finished run durably (one write of the whole line, then fsync).
        A run already recorded is not recorded again, unless ``supersede`` (a re-run asked
        for: the line carries ``supersedes``, the status of the record it replaces)."""
        if self._fd is None:
            raise RuntimeError("store is not open")
        run_id = row["run_id"]
        if run_id in self.records:
            if not supersede:
                return  # never twice
            row = {**row, SUPERSEDES: str(self.records[run_id].get("status", ""))}
        line = dumps_line({"kind": "run", **row})
        view = memoryview(line)
        while view:  # a regular file takes it in one write; loop only for safety
            written = os.write(self._fd, view)
            view = view[written:]
        os.fsync(self._fd)
        self.records[run_id] = row

    def rows(self) -> list[dict[str, Any]]:
        return list(self.records.values())

    # -------------------------------------------------------------- internals
    def _lock(self) -> None:
        path = self.state_dir / "lock"
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno in (errno.EAGAIN, errno.EACCES):
                raise ConfigError("another prtv-bench batch is writing to this folder",
                                  file=str(self.out_dir)) from None
            raise
        self._lock_fd = fd

    def _clear(self) -> None:
        """--force: delete what prtv-bench wrote here, nothing else: the record, the files
        derived from it, the plan files its records name and the figures ``meta.json``
        lists (a ``figures/my.png`` or ``plans/mine.json`` of the user's stays)."""
        written: set[str] = set()
        with contextlib.suppress(Exception):     # a damaged record names fewer files
            written |= {r["plan_file"] for r in read_records(self.out_dir)[1]
                        if isinstance(r.get("plan_file"), str)}
        with contextlib.suppress(Exception):
            figures = json.loads((self.out_dir / META_FILE).read_text()).get("figures")
            written |= {f for f in figures or [] if isinstance(f, str)}
        for name in (RECORDS_FILE, *DERIVED_FILES):
            (self.out_dir / name).unlink(missing_ok=True)
        for rel in written:
            target = file_in(self.out_dir, rel, (PLANS_DIR, FIGURES_DIR), "")
            if target is not None:
                target.unlink(missing_ok=True)
        figures = self.out_dir / FIGURES_DIR
        if figures.is_dir():            # meta.json lists none after a --no-figures batch
            for pattern in FIGURE_PATTERNS:
                for f in figures.glob(pattern):
                    f.unlink(missing_ok=True)
        for sub in (PLANS_DIR, FIGURES_DIR):
            with contextlib.suppress(OSError):
                (self.out_dir / sub).rmdir()       # only when nothing of the user's is left
        shutil.rmtree(self.killed_dir, ignore_errors=True)

    def _refuse(self, other: str, other_name: str) -> None:
        which = f" ({other_name!r})" if other_name else ""
        raise ConfigError(
            f"holds results of a different config{which}: fingerprint {other[:12]}, this "
            f"config {self.fingerprint[:12]}; use --force to discard them or choose another "
            "--out folder", file=str(self.out_dir))

    def _check_meta(self) -> None:
        """A folder with derived files but no runs.jsonl: refuse if meta.json says it came
        from another config (results copied without their record)."""
        meta = self.out_dir / META_FILE
        if self.records_path.exists() or not meta.exists():
            return
        try:
            data = json.loads(meta.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return
        other = data.get("fingerprint") if isinstance(data, dict) else None
        if other and other != self.fingerprint:
            self._refuse(other, str(data.get("config", {}).get("name", "")))

    def _write_header(self) -> None:
        header = {"kind": "header", "format": RECORD_FORMAT, "fingerprint": self.fingerprint,
                  "config_name": self.config_name,
                  "created": datetime.now(timezone.utc).isoformat(timespec="seconds")}
        atomic_write_bytes(self.records_path, dumps_line(header))
        self.header = header

    def _load(self) -> None:
        data = self.records_path.read_bytes()
        lines = data.split(b"\n")
        tail = lines.pop()  # b"" when the file ends with a newline
        good: list[bytes] = []
        header: dict[str, Any] | None = None
        rewrite = False
        # (line, run id, problem) of the damaged records: their notes are worded once the
        # whole file is read (a record of the same run elsewhere in it may stand)
        damaged: list[tuple[int, str, str]] = []
        for n, raw in enumerate(lines, start=1):
            try:
                rec = json.loads(raw)
                if not isinstance(rec, dict):
                    raise ValueError("not an object")
            except ValueError:
                self.repairs.append(f"discarded unreadable line {n} of {RECORDS_FILE}")
                rewrite = True
                continue
            kind = rec.pop("kind", "run")
            if kind == "header":
                if header is None:
                    header = rec
                    good.append(raw)
                continue
            run_id = rec.get("run_id")
            if not isinstance(run_id, str):
                self.repairs.append(f"discarded line {n} of {RECORDS_FILE}: no run_id")
                rewrite = True
                continue
            problem = record_problem(rec)
            if problem is not None:
                damaged.append((n, run_id, problem))
                rewrite = True
                continue
            if run_id in self.records and SUPERSEDES not in rec:
                self.repairs.append(f"discarded a second record of run {run_id}")
                rewrite = True
                continue
            self.records[run_id] = rec
            good.append(raw)
        for n, run_id, problem in damaged:
            # a damaged re-run record (``supersedes``) leaves another record of its run,
            # which stands; otherwise the run has no record any more and runs again
            after = ("another record of that run stands" if run_id in self.records
                     else "that run will be re-run")
            self.repairs.append(f"discarded line {n} of {RECORDS_FILE} (run {run_id}: "
                                f"{problem}); {after}")
        if tail:
            self.repairs.append(
                f"discarded a truncated record at the end of {RECORDS_FILE} "
                f"({len(tail)} bytes); {_tail_fate(tail, self.records)}")
        if header is None:
            if self.records:
                raise ConfigError(f"{RECORDS_FILE} has no header line; use --force to start "
                                  "over", file=str(self.out_dir))
            # only a (truncated) header was ever written: start afresh
            self.records_path.unlink()
            return
        self.header = header
        if rewrite:
            atomic_write_bytes(self.records_path, b"".join(x + b"\n" for x in good))
        elif tail:
            with open(self.records_path, "rb+") as fh:
                fh.truncate(len(data) - len(tail))
                fh.flush()
                os.fsync(fh.fileno())


def _tail_fate(tail: bytes, records: dict[str, Any]) -> str:
    """What becomes of the run of a truncated last record: its run id is read from the
    bytes that were written, where they hold it whole; a run with another record stands."""
    import re

    found = re.search(rb'"run_id": ?"((?:[^"\\]|\\.)*)"', tail)
    if found is not None:
        try:
            run_id = json.loads(b'"' + found.group(1) + b'"')
        except ValueError:
            run_id = None
        if run_id in records:
            return "another record of that run stands"
    return "that run will be re-run"


def derived_run_count(out_dir: str | os.PathLike[str]) -> tuple[int, str]:
    """(runs listed, file) of the tables rebuilt from ``runs.jsonl`` (``runs.parquet``,
    else ``runs.csv``); (0, "") when there are none or they cannot be read."""
    folder = Path(out_dir)
    parquet, csv = folder / PARQUET_FILE, folder / CSV_FILE
    try:
        if parquet.is_file():
            import pyarrow.parquet as pq

            return pq.ParquetFile(parquet).metadata.num_rows, PARQUET_FILE
        if csv.is_file():
            import csv as csv_module

            with open(csv, newline="", encoding="utf-8") as fh:
                return max(0, sum(1 for _ in csv_module.reader(fh)) - 1), CSV_FILE
    except Exception:  # noqa: BLE001 - an unreadable table holds nothing to protect
        return 0, ""
    return 0, ""


def read_records(out_dir: str | os.PathLike[str]) -> tuple[dict[str, Any] | None,
                                                           list[dict[str, Any]]]:
    """Read ``runs.jsonl`` without locking or repairing: (header, rows). For ``table`` and
    ``check`` on a folder whose batch was interrupted before the derived files were written.
    A truncated last line and duplicates are skipped exactly as :meth:`ResultStore.open`
    would."""
    path = Path(out_dir) / RECORDS_FILE
    header = None
    rows: dict[str, dict[str, Any]] = {}
    for raw in _complete_lines(path.read_bytes()):
        try:
            rec = json.loads(raw)
        except ValueError:
            continue
        if not isinstance(rec, dict):
            continue
        kind = rec.pop("kind", "run")
        if kind == "header":
            header = header or rec
        elif isinstance(rec.get("run_id"), str) and record_problem(rec) is None and (
                rec["run_id"] not in rows or SUPERSEDES in rec):
            rows[rec["run_id"]] = rec
    return header, list(rows.values())


def _complete_lines(data: bytes) -> Iterable[bytes]:
    lines = data.split(b"\n")
    lines.pop()
    return lines
