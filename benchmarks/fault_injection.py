"""Faults a long study meets: a small study run again and again while faults are injected at
random points, each followed by a resume (the same ``prtv-bench run`` command again, as a
subprocess), until the study completes; then every run must be recorded exactly once.

    python benchmarks/fault_injection.py [--trials 20] [--seed 0] [--faults a,b,...]
        [--parallel 1] [--max-injections 3] [--jobs 2]

The study: the test planners of tests/runner/plugin_planners.py (``fake``: instant,
``fake-slow``: 0.15 s) loaded as a plugin file, on the two small worlds of
tests/runner/batch_testkit.py (3 workspace/conditions), seeds 0..4: 30 runs, 2 jobs.

Faults (each trial: a fresh results folder, 1 to 3 injections drawn at random, each
followed by a resume, then a last resume that must complete):

kill-batch      SIGKILL of the batch process after a random number of newly recorded runs
                (0 .. all of them: also during start-up and while it writes the tables)
                plus a random delay of up to 0.3 s.
kill-worker     SIGKILL of one of the batch's worker processes (its children, found in
                /proc/PID/task/*/children, resource trackers left out) at such a point;
                up to 2 kills in one batch.
disk-full       the batch runs through a launcher (this file, ``--disk-full-launcher``) that
                makes ``ResultStore.append`` fail with ENOSPC after a random number of
                records, half of the time after a short write of part of the line (what a
                write to a full disk does).
disk-full-tmpfs a real full disk, where a tmpfs can be mounted (root, or an unprivileged
                user namespace; this process re-runs itself in a private mount namespace
                through ``unshare``, so no mount outlives it): the results folder is a
                tmpfs, and before an injected batch a filler file leaves a random 0-400 KiB
                free (full disk on the record, a plan file, meta.json, the tables...); it
                is deleted (space freed) before the resume. Skipped, with the reason, where
                no tmpfs can be mounted.
truncated-line  the batch is stopped (Ctrl-C to its process group, after a random number of
                records, or left to complete), then runs.jsonl is cut inside a random line
                (which drops that line and every later one) while no batch runs.
garbage-line    likewise, then a garbage line is inserted between two lines of runs.jsonl
                (NUL bytes, random bytes, a fragment of a record, text, a copy of a record,
                a record without run_id).
meta-deleted    likewise, then meta.json is deleted.

Checked after each trial, on the final folder: the effective records
(``prtv_bench.results.store.read_records``) hold every run id of the config exactly once
(``lost``: missing ones); a record that was complete before a resume is still there after it,
unchanged (``dropped``: recorded, then gone and re-run); no run id has two lines without
``supersedes`` (``dup``), and no line carries ``supersedes`` (``supersede``, nothing asks
for a re-run here; on the real full disk a solved run whose plan file could not be written is
re-run by design, so there it is counted but allowed); no resume failed or asked for
``--force``; meta.json says complete and runs.parquet has each run once.

The injection points come from ``numpy.random.default_rng([seed, crc32(fault), trial])``,
so a fault's trials do not depend on which other faults run. Prints one row per fault
(``failed``: trials whose last resume did not complete; ``errors``: runs recorded as
``error``, e.g. a run whose worker was killed twice; ``tracebk``: batches that printed a
Python traceback), the repairs the resumes reported, and the problems seen (a trial with
problems keeps its folder and names it); exit code 1 when any trial lost, dropped or
duplicated a run, needed --force or could not complete. ``--parallel N`` runs N trials at
a time (each in its own folder).
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib.util
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import zlib
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TESTKIT = ROOT / "tests" / "runner" / "batch_testkit.py"

FAULTS = ("kill-batch", "kill-worker", "disk-full", "disk-full-tmpfs", "truncated-line",
          "garbage-line", "meta-deleted")
#: planners and seeds of the study (2 x 3 workspace/conditions x 5 = 30 runs)
PLANNERS = ("fake", "fake-slow")
SEEDS = tuple(range(5))
JOBS = 2
#: the longest any one batch may take before it counts as hung (a loaded machine is slow)
LAUNCH_TIMEOUT_S = 300.0
TMPFS_SIZE = 4 << 20
TMPFS_MAX_FREE = 400 << 10


_CONFIG_LOCK = threading.Lock()


# ---------------------------------------------------------------------------- the study
def _testkit() -> Any:
    spec = importlib.util.spec_from_file_location("prtv_fault_testkit", TESTKIT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@dataclass
class Study:
    """The config of a trial and its results folder."""

    folder: Path
    config: Path
    out: Path
    run_ids: list[str]
    jobs: int = JOBS

    def argv(self) -> list[str]:
        """The ``prtv-bench`` arguments: the same command every time."""
        return ["run", str(self.config), "--out", str(self.out), "--jobs", str(self.jobs),
                "--no-figures", "--allow-plugins"]


def make_study(folder: Path, *, seeds: tuple[int, ...] = SEEDS, out: Path | None = None,
               jobs: int = JOBS) -> Study:
    """Write the config and worlds into ``folder``; the results go to ``out`` (default
    ``folder/out``)."""
    os.environ.setdefault("PRTV_BENCH_ALLOW_PLUGINS", "1")
    from prtv_bench.runner.config import load_run_config
    from prtv_bench.runner.runs import expand_runs

    kit = _testkit()
    cfg = kit.write_config(folder, planners=list(PLANNERS), seeds=list(seeds), jobs=jobs)
    with _CONFIG_LOCK:   # the first load imports the plugin file: once, not in two threads
        run_ids = [s.run_id for s in expand_runs(load_run_config(cfg))]
    return Study(folder, cfg, out if out is not None else folder / "out", run_ids, jobs)


# ---------------------------------------------------------------------------- the folder
def effective_records(out: Path) -> dict[str, dict[str, Any]]:
    """run id -> record, as a resume would read runs.jsonl (missing file: none)."""
    from prtv_bench.results.store import read_records

    try:
        _header, rows = read_records(out)
    except (FileNotFoundError, NotADirectoryError):
        return {}
    return {r["run_id"]: r for r in rows}


def raw_run_lines(out: Path) -> list[dict[str, Any]]:
    """Every complete line of runs.jsonl that parses as a run record (no de-duplication)."""
    try:
        data = (out / "runs.jsonl").read_bytes()
    except FileNotFoundError:
        return []
    recs = []
    for raw in data.split(b"\n")[:-1]:
        try:
            rec = json.loads(raw)
        except ValueError:
            continue
        if isinstance(rec, dict) and rec.get("kind", "run") == "run" \
                and isinstance(rec.get("run_id"), str):
            recs.append(rec)
    return recs


def _fingerprint(rec: dict[str, Any]) -> tuple[Any, ...]:
    return rec.get("finished_at"), rec.get("worker_pid"), rec.get("status")


# ---------------------------------------------------------------------------- processes
def _children(pid: int) -> list[int]:
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError):
            out += [int(x) for x in (task / "children").read_text().split()]
    return out


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def worker_pids(pid: int) -> list[int]:
    """The batch's worker processes (loky workers, isolated re-runs): its children but the
    resource trackers."""
    return sorted(c for c in _children(pid) if "resource_tracker" not in _cmdline(c))


def _group_members(pgid: int) -> list[int]:
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, ValueError, IndexError):
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if int(fields[2]) == pgid and fields[0] != "Z":
                pids.append(int(stat.parent.name))
    return pids


def sigint_reaches_children() -> None:
    """Batches are stopped with Ctrl-C (SIGINT to their process group). A process started
    in the background of a non-interactive shell inherits SIGINT *ignored*, and passes that
    on through exec; a handled signal is reset to the default on exec instead. So: handle
    it here (main thread only), and the batches get the default, as in a terminal."""
    if threading.current_thread() is threading.main_thread() \
            and signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


class Batch:
    """One ``prtv-bench run`` subprocess, in a process group of its own."""

    def __init__(self, study: Study, *, launcher: list[str] | None = None):
        self.study = study
        prefix = [sys.executable, str(Path(__file__).resolve()), "--disk-full-launcher",
                  *launcher] if launcher else [sys.executable, "-m", "prtv_bench"]
        self.err_path = Path(tempfile.mkstemp(prefix="stderr-", dir=study.folder)[1])
        env = {**os.environ, "PRTV_BENCH_ALLOW_PLUGINS": "1"}
        self.base = len(effective_records(study.out))
        with open(self.err_path, "wb") as err:
            self.proc = subprocess.Popen([*prefix, *study.argv()], cwd=ROOT, env=env,
                                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                         stderr=err, start_new_session=True)
        self.pid = self.proc.pid
        self.started = time.monotonic()
        self._seen: tuple[Any, ...] = ()
        self._count = self.base

    def alive(self) -> bool:
        return self.proc.poll() is None

    def new_records(self) -> int:
        """Runs recorded since this batch started (runs.jsonl is parsed again only when its
        size or time stamp changed)."""
        try:
            st = (self.study.out / "runs.jsonl").stat()
            key: tuple[Any, ...] = (st.st_size, st.st_mtime_ns, st.st_ino)
        except OSError:
            key = ()
        if key != self._seen:
            self._seen = key
            self._count = len(effective_records(self.study.out))
        return self._count - self.base

    def wait_records(self, n: int) -> bool:
        """Until ``n`` runs more are recorded (True) or the batch ended (False)."""
        while self.alive():
            if self.new_records() >= n:
                return True
            if time.monotonic() - self.started > LAUNCH_TIMEOUT_S:
                return False
            time.sleep(0.03)
        return False

    def wait(self) -> tuple[int, str]:
        """(exit code, stderr); a batch out longer than LAUNCH_TIMEOUT_S is killed: 999."""
        try:
            rc = self.proc.wait(max(1.0, LAUNCH_TIMEOUT_S - (time.monotonic() - self.started)))
        except subprocess.TimeoutExpired:
            self.kill_group()
            self.proc.wait()
            rc = 999
        return rc, self.err_path.read_text(errors="replace")

    def kill_group(self) -> None:
        """SIGKILL what is left of this batch's process group (workers of a killed batch)."""
        for pid in _group_members(self.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


# ---------------------------------------------------------------------------- a trial
@dataclass
class Trial:
    fault: str
    trial: int
    injections: int = 0
    lost: list[str] = field(default_factory=list)
    dropped: list[str] = field(default_factory=list)
    duplicated: int = 0
    superseding: int = 0
    forced: int = 0
    failed: str = ""
    errors: int = 0             # runs recorded with status error (a killed worker's run)
    tracebacks: int = 0         # batches that ended in a Python traceback
    missed: int = 0             # injections that came too late (the batch had ended)
    lock_waits: int = 0         # resumes refused because the folder was still locked
    notes: Counter = field(default_factory=Counter)
    problems: list[str] = field(default_factory=list)
    skipped: str = ""
    wall_s: float = 0.0

    @property
    def bad(self) -> bool:
        allowed_supersede = self.fault == "disk-full-tmpfs"
        return bool(self.lost or self.dropped or self.duplicated or self.forced
                    or self.failed or (self.superseding and not allowed_supersede))


_NOTE_KINDS = (("truncated record", "truncated line cut"),
               ("unreadable line", "unreadable line dropped"),
               ("second record", "duplicate dropped"),
               ("no run_id", "line without run_id dropped"),
               ("worker process died", "worker death"),
               ("disk is full", "disk full"))


class TrialRunner:
    """Runs the launches of one trial and keeps the checks' state."""

    def __init__(self, study: Study, trial: Trial, rng: np.random.Generator):
        self.study = study
        self.t = trial
        self.rng = rng
        self.launches = 0
        self.batches: list[Batch] = []
        #: run id -> fingerprint of every record complete before some resume
        self.durable: dict[str, tuple[Any, ...]] = {}

    # --------------------------------------------------------------- launches
    def launch(self, launcher: list[str] | None = None) -> Batch:
        self.snapshot()
        self.launches += 1
        batch = Batch(self.study, launcher=launcher)
        self.batches.append(batch)
        return batch

    def snapshot(self) -> None:
        """Remember the records that a resume must keep (taken while no batch runs, after a
        file fault: what the fault removed is not expected back)."""
        self.durable = {k: _fingerprint(v)
                        for k, v in effective_records(self.study.out).items()}

    def finish(self, batch: Batch, expected: tuple[int, ...]) -> int:
        rc, err = batch.wait()
        for needle, kind in _NOTE_KINDS:
            self.t.notes[kind] += sum(needle in line for line in err.splitlines()
                                      if line.startswith(("note:", "warning:", "stopped:")))
        if "Traceback (most recent call last)" in err:
            self.t.tracebacks += 1
            self.t.problems.append(f"launch {self.launches} (exit {rc}) printed a traceback: "
                                   + _exception_line(err))
        elif rc == 999:
            self.t.problems.append(f"launch {self.launches} hung (killed after "
                                   f"{LAUNCH_TIMEOUT_S:g} s)")
        elif rc not in expected:
            self.t.problems.append(f"launch {self.launches}: exit {rc}: {_last_line(err)}")
        if rc == 2 and "--force" in err:
            self.t.forced += 1
        if rc == 2 and "another prtv-bench batch" in err:
            self.t.lock_waits += 1
        self.check_durable()
        return rc

    def check_durable(self) -> None:
        now = effective_records(self.study.out)
        for run_id, fp in self.durable.items():
            rec = now.get(run_id)
            if (rec is None or _fingerprint(rec) != fp) and run_id not in self.t.dropped:
                if rec is not None and self.t.fault == "disk-full-tmpfs" \
                        and "supersedes" in rec:
                    continue  # a solved run whose plan file could not be written: re-run
                self.t.dropped.append(run_id)

    def close(self) -> None:
        for batch in self.batches:
            if batch.alive():
                batch.kill_group()
                batch.proc.wait()
            batch.kill_group()    # orphans of a killed batch

    # --------------------------------------------------------------- the end
    def final_resume(self) -> None:
        """The same command again until it completes (a folder still locked by the dying
        workers of a killed batch is waited for, a few times)."""
        for _attempt in range(5):
            batch = self.launch()
            rc = self.finish(batch, (0,))
            if rc == 0:
                return
            if self.t.forced:
                self.t.failed = "a resume asked for --force"
                return
            err = batch.err_path.read_text(errors="replace")
            if "another prtv-bench batch" not in err:
                self.t.failed = f"the last resume exited {rc}: {_last_line(err)}"
                return
            time.sleep(1.0)
        self.t.failed = "the folder stayed locked"

    def check(self) -> None:
        out = self.study.out
        now = effective_records(out)
        expected = set(self.study.run_ids)
        self.t.lost = sorted(expected - set(now))
        extra = sorted(set(now) - expected)
        if extra:
            self.t.problems.append(f"records of runs the config does not have: {extra[:3]}")
        seen: Counter = Counter()
        for rec in raw_run_lines(out):
            if "supersedes" in rec:
                self.t.superseding += 1
            else:
                seen[rec["run_id"]] += 1
        self.t.duplicated = sum(n - 1 for n in seen.values() if n > 1)
        for rec in now.values():
            if rec.get("status") == "error":
                self.t.errors += 1
                self.t.notes[f"error row ({str(rec.get('error'))[:70]})"] += 1
        if self.t.failed:
            return
        try:
            meta = json.loads((out / "meta.json").read_text())
            if meta.get("status") != "complete":
                self.t.problems.append(f"meta.json status {meta.get('status')!r}")
        except (OSError, ValueError) as err:
            self.t.problems.append(f"meta.json unreadable after the last resume: {err}")
        try:
            import pandas as pd

            ids = pd.read_parquet(out / "runs.parquet")["run_id"]
            if len(ids) != len(expected) or not ids.is_unique:
                self.t.problems.append(f"runs.parquet has {len(ids)} rows, "
                                       f"{ids.nunique()} run ids")
        except Exception as err:  # noqa: BLE001 - reported, not raised
            self.t.problems.append(f"runs.parquet unreadable: {err}")


def _last_line(text: str) -> str:
    lines = [x for x in text.strip().splitlines() if x.strip()]
    return lines[-1][:160] if lines else "(no output)"


def _exception_line(text: str) -> str:
    """``"in thread X: KeyError: 9 (at file.py:640 in run)"``: the exception a traceback in
    ``text`` ends with, where it was raised and in which thread."""
    lines = text.splitlines()
    start = next(i for i, x in enumerate(lines) if x.startswith("Traceback (most recent"))
    thread = lines[start - 1] if start and lines[start - 1].startswith("Exception in") else ""
    where = ""
    for line in lines[start + 1:]:
        if line.startswith("  File "):
            where = line.strip()
        elif line and not line.startswith(" "):
            place = re.sub(r'^File "(?:.*/)?([^/"]+)", line (\d+), in (.*)$', r"\1:\2 in \3",
                           where)
            return f"{thread.rstrip(':')}: {line} (at {place})"[:200].lstrip(": ")
    return _last_line(text)


# ---------------------------------------------------------------------------- the faults
def _remaining(runner: TrialRunner) -> int:
    return len(runner.study.run_ids) - len(effective_records(runner.study.out))


def inject_kill_batch(runner: TrialRunner) -> bool:
    """SIGKILL of the batch process. Returns True when the batch completed on its own."""
    rng = runner.rng
    n = int(rng.integers(0, _remaining(runner) + 1))
    delay = float(rng.uniform(0.0, 0.3))
    batch = runner.launch()
    batch.wait_records(n)
    time.sleep(delay)
    if batch.alive():
        batch.proc.send_signal(signal.SIGKILL)
        runner.t.injections += 1
    else:
        runner.t.missed += 1
    rc = runner.finish(batch, (0, -signal.SIGKILL))
    return rc == 0


def inject_kill_worker(runner: TrialRunner) -> bool:
    """SIGKILL of one worker process (up to twice in one batch); the batch goes on."""
    rng = runner.rng
    remaining = _remaining(runner)
    kills = int(rng.integers(1, 3))
    points = sorted(int(x) for x in rng.integers(0, max(1, remaining), size=kills))
    batch = runner.launch()
    for n in points:
        if not batch.wait_records(n):
            break
        time.sleep(float(rng.uniform(0.0, 0.3)))
        victim = None
        end = time.monotonic() + 20
        while victim is None and batch.alive() and time.monotonic() < end:
            workers = worker_pids(batch.pid)
            if workers:
                victim = int(rng.choice(workers))
            else:
                time.sleep(0.02)
        if victim is None:
            runner.t.missed += 1
            continue
        with contextlib.suppress(ProcessLookupError):
            os.kill(victim, signal.SIGKILL)
            runner.t.injections += 1
    rc = runner.finish(batch, (0,))
    return rc == 0


def inject_disk_full(runner: TrialRunner) -> bool:
    """The launcher's ENOSPC after a random number of records (a short write half of the
    time)."""
    rng = runner.rng
    remaining = _remaining(runner)
    ok = int(rng.integers(0, max(1, remaining)))
    cut = float(rng.uniform(0.01, 0.99)) if rng.random() < 0.5 else 0.0
    batch = runner.launch(launcher=[str(ok), f"{cut:.4f}"])
    runner.t.injections += 1
    rc = runner.finish(batch, (2,))
    return rc == 0


def _stop_at_random(runner: TrialRunner) -> None:
    """A batch stopped by Ctrl-C after a random number of new records (or left to end)."""
    rng = runner.rng
    remaining = _remaining(runner)
    n = int(rng.integers(1, remaining + 1)) if remaining else 0
    batch = runner.launch()
    if n < remaining and batch.wait_records(n):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(batch.pid, signal.SIGINT)
    runner.finish(batch, (0, 130))


def inject_truncated_line(runner: TrialRunner) -> bool:
    _stop_at_random(runner)
    path = runner.study.out / "runs.jsonl"
    data = path.read_bytes()
    starts = [0] + [i + 1 for i, b in enumerate(data) if b == 0x0A][:-1]
    k = int(runner.rng.integers(0, len(starts)))
    end = data.index(b"\n", starts[k])
    if end - starts[k] >= 1:
        cut = starts[k] + int(runner.rng.integers(1, end - starts[k] + 1))  # keeps >= 1 byte
        with open(path, "rb+") as fh:
            fh.truncate(cut)
        runner.t.injections += 1
    return False


def _garbage(rng: np.random.Generator, lines: list[bytes]) -> bytes:
    kind = int(rng.integers(0, 6))
    records = [x for x in lines[1:] if x]
    if kind == 0:
        return b"\0" * int(rng.integers(1, 4097))
    if kind == 1:
        return rng.bytes(int(rng.integers(1, 300))).replace(b"\n", b"\xff")
    if kind == 2 and records:
        rec = records[int(rng.integers(0, len(records)))]
        return rec[: int(rng.integers(1, len(rec)))]
    if kind == 3:
        return b"}{ not json, " + str(rng.integers(0, 10**9)).encode()
    if kind == 4 and records:
        return records[int(rng.integers(0, len(records)))]      # a second copy of a record
    return b'{"kind":"run","status":"solved","seed":0}'


def inject_garbage_line(runner: TrialRunner) -> bool:
    _stop_at_random(runner)
    path = runner.study.out / "runs.jsonl"
    lines = path.read_bytes().split(b"\n")
    tail = lines.pop()
    at = int(runner.rng.integers(1, max(2, len(lines))))
    lines.insert(at, _garbage(runner.rng, lines))
    path.write_bytes(b"".join(x + b"\n" for x in lines) + tail)
    runner.t.injections += 1
    return False


def inject_meta_deleted(runner: TrialRunner) -> bool:
    _stop_at_random(runner)
    meta = runner.study.out / "meta.json"
    if meta.exists():
        meta.unlink()
        runner.t.injections += 1
    else:
        runner.t.missed += 1
    return False


def inject_tmpfs_full(runner: TrialRunner) -> bool:
    """A real full disk: a filler file leaves a random few KiB free on the tmpfs holding the
    results folder; the space is freed after the batch ends."""
    mount = runner.study.out.parent
    filler = mount / "filler"
    filler.unlink(missing_ok=True)
    st = os.statvfs(mount)
    free = st.f_bavail * st.f_frsize
    leave = int(runner.rng.integers(0, TMPFS_MAX_FREE + 1))
    with open(filler, "wb") as fh:
        with contextlib.suppress(OSError):
            fh.write(b"\0" * max(0, free - leave))
    batch = runner.launch()
    runner.t.injections += 1
    rc = runner.finish(batch, (0, 2))
    filler.unlink(missing_ok=True)                 # space freed: the next run resumes
    return rc == 0 and _remaining(runner) == 0


INJECT = {"kill-batch": inject_kill_batch, "kill-worker": inject_kill_worker,
          "disk-full": inject_disk_full, "disk-full-tmpfs": inject_tmpfs_full,
          "truncated-line": inject_truncated_line, "garbage-line": inject_garbage_line,
          "meta-deleted": inject_meta_deleted}


def trial_rng(seed: int, fault: str, trial: int) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(fault.encode()), trial])


def run_trial(fault: str, trial: int, *, seed: int = 0, seeds: tuple[int, ...] = SEEDS,
              max_injections: int = 3, out_dir: Path | None = None, jobs: int = JOBS) \
        -> Trial:
    """One trial of ``fault`` in a fresh temporary folder (kept only on a failure, and
    named in the problems). ``out_dir``: where the results folder goes (the tmpfs)."""
    rng = trial_rng(seed, fault, trial)
    t = Trial(fault, trial)
    t0 = time.perf_counter()
    folder = Path(tempfile.mkdtemp(prefix=f"prtv-fault-{fault}-{trial}-"))
    runner = None
    try:
        study = make_study(folder, seeds=seeds, out=out_dir, jobs=jobs)
        runner = TrialRunner(study, t, rng)
        planned = int(rng.integers(1, max_injections + 1))
        for _ in range(planned):
            if INJECT[fault](runner):
                break                                  # the study completed by itself
            if t.forced:
                break
        if not t.forced:
            runner.final_resume()
        runner.check()
    finally:
        if runner is not None:
            runner.close()
        t.wall_s = time.perf_counter() - t0
        if t.bad or t.problems:
            t.problems.append(f"folder kept: {folder}")
            if out_dir is not None and out_dir.exists():
                shutil.copytree(out_dir, folder / "out-copy", dirs_exist_ok=True)
        else:
            shutil.rmtree(folder, ignore_errors=True)
    return t


# ---------------------------------------------------------------------------- tmpfs
def _unshare_prefix() -> list[str] | None:
    """The ``unshare`` command that gives this process a private mount namespace in which
    it may mount a tmpfs, or None."""
    if shutil.which("unshare") is None:
        return None
    prefixes = [["unshare", "--mount", "--propagation", "private"]] if os.geteuid() == 0 \
        else []
    prefixes.append(["unshare", "--map-root-user", "--mount", "--propagation", "private"])
    for prefix in prefixes:
        probe = subprocess.run([*prefix, sys.executable, "-c",
                                "import subprocess, sys, tempfile\n"
                                "d = tempfile.mkdtemp()\n"
                                "sys.exit(subprocess.run(['mount', '-t', 'tmpfs', '-o', "
                                "'size=64k', 'tmpfs', d]).returncode)"],
                               capture_output=True, timeout=60)
        if probe.returncode == 0:
            return prefix
    return None


def run_tmpfs_trials(trials: int, seed: int, max_injections: int = 3,
                     seeds: tuple[int, ...] = SEEDS, parallel: int = 1, jobs: int = JOBS) \
        -> tuple[list[Trial], str]:
    """The disk-full-tmpfs trials, in a child process in a private mount namespace: (the
    trials, why they were skipped or "")."""
    prefix = _unshare_prefix()
    if prefix is None:
        return [], "no tmpfs can be mounted here (needs root or user namespaces)"
    cmd = [*prefix, sys.executable, str(Path(__file__).resolve()), "--tmpfs-child",
           "--trials", str(trials), "--seed", str(seed), "--max-injections",
           str(max_injections), "--study-seeds", str(len(seeds)), "--parallel", str(parallel),
           "--jobs", str(jobs)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if proc.returncode != 0:
        return [], f"the tmpfs child failed (exit {proc.returncode}): {_last_line(proc.stderr)}"
    out = []
    for item in json.loads(proc.stdout.strip().splitlines()[-1]):
        item["notes"] = Counter(item["notes"])
        out.append(Trial(**item))
    return out, ""


@contextlib.contextmanager
def _tmpfs_out() -> Any:
    """A fresh size-limited tmpfs; yields the results folder's path on it."""
    mount = Path(tempfile.mkdtemp(prefix="prtv-fault-tmpfs-"))
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={TMPFS_SIZE}", "tmpfs", str(mount)],
                   check=True)
    try:
        yield mount / "out"
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)
        with contextlib.suppress(OSError):
            mount.rmdir()


def _tmpfs_child(trials: int, seed: int, max_injections: int, seeds: tuple[int, ...],
                 parallel: int, jobs: int) -> None:
    """Inside the private mount namespace: each trial's results folder on a fresh tmpfs;
    the trials are printed as one JSON line."""
    results = []
    for t in run_trials("disk-full-tmpfs", trials, seed, max_injections=max_injections,
                        seeds=seeds, parallel=parallel, out_dirs=_tmpfs_out, jobs=jobs):
        item = asdict(t)
        item["notes"] = dict(t.notes)
        results.append(item)
    print(json.dumps(results))


# ---------------------------------------------------------------------------- launcher
def disk_full_launcher(argv: list[str]) -> None:
    """``--disk-full-launcher OK CUT prtv-bench-args...``: the CLI, with a disk that is full
    after OK records (CUT > 0: the failing write first writes that fraction of its line)."""
    from prtv_bench.results import store as store_module

    ok, cut, cli_args = int(argv[0]), float(argv[1]), argv[2:]
    real = store_module.ResultStore.append
    state = {"written": 0, "full": False}

    def append(self, row, *, supersede=False):
        if state["full"] or state["written"] >= ok:
            if not state["full"] and cut > 0 and self._fd is not None:
                line = store_module.dumps_line({"kind": "run", **row})
                os.write(self._fd, line[: max(1, min(len(line) - 1, int(len(line) * cut)))])
            state["full"] = True
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self.records_path))
        real(self, row, supersede=supersede)
        state["written"] += 1

    store_module.ResultStore.append = append
    sys.argv = ["prtv-bench", *cli_args]
    from prtv_bench.cli import main

    main()


# ---------------------------------------------------------------------------- report
def summarize(trials: list[Trial]) -> dict[str, Any]:
    return {"trials": len(trials), "injections": sum(t.injections for t in trials),
            "lost": sum(len(t.lost) for t in trials),
            "dropped": sum(len(t.dropped) for t in trials),
            "duplicated": sum(t.duplicated for t in trials),
            "superseding": sum(t.superseding for t in trials),
            "forced": sum(t.forced for t in trials),
            "failed": sum(bool(t.failed) for t in trials),
            "errors": sum(t.errors for t in trials),
            "tracebacks": sum(t.tracebacks for t in trials),
            "wall_s": sum(t.wall_s for t in trials)}


def run_trials(fault: str, trials: int, seed: int, *, max_injections: int = 3,
               seeds: tuple[int, ...] = SEEDS, parallel: int = 1,
               out_dirs: Any = None, jobs: int = JOBS) -> list[Trial]:
    """Trials 0..trials-1 of ``fault``, ``parallel`` at a time (each in its own folder).
    ``out_dirs``: a context manager factory giving each trial its results folder."""
    from concurrent.futures import ThreadPoolExecutor

    sigint_reaches_children()

    def one(i: int) -> Trial:
        if out_dirs is None:
            return run_trial(fault, i, seed=seed, seeds=seeds, max_injections=max_injections,
                             jobs=jobs)
        with out_dirs() as out:
            return run_trial(fault, i, seed=seed, seeds=seeds, max_injections=max_injections,
                             out_dir=out, jobs=jobs)

    with ThreadPoolExecutor(max_workers=max(1, parallel)) as pool:
        return list(pool.map(one, range(trials)))


def run_faults(faults: list[str], trials: int, seed: int, *, max_injections: int = 3,
               seeds: tuple[int, ...] = SEEDS, parallel: int = 1, jobs: int = JOBS,
               echo: bool = True) \
        -> tuple[dict[str, list[Trial]], dict[str, str]]:
    """Every trial of every fault: ({fault: trials}, {fault: why skipped})."""
    results: dict[str, list[Trial]] = {}
    skipped: dict[str, str] = {}
    for fault in faults:
        if fault == "disk-full-tmpfs":
            results[fault], why = run_tmpfs_trials(trials, seed, max_injections, seeds,
                                                   parallel, jobs)
            if why:
                skipped[fault] = why
        else:
            results[fault] = run_trials(fault, trials, seed, max_injections=max_injections,
                                        seeds=seeds, parallel=parallel, jobs=jobs)
        if echo:
            print(_row(fault, results[fault], skipped.get(fault, "")), flush=True)
    return results, skipped


HEAD = (f"{'fault':16s} {'trials':>6s} {'inject':>6s} {'lost':>5s} {'dropped':>7s} "
        f"{'dup':>4s} {'supersede':>9s} {'forced':>6s} {'failed':>6s} {'errors':>6s} "
        f"{'tracebk':>7s} {'wall s':>7s}")


def _row(fault: str, trials: list[Trial], skipped: str = "") -> str:
    if skipped:
        return f"{fault:16s} skipped: {skipped}"
    s = summarize(trials)
    return (f"{fault:16s} {s['trials']:6d} {s['injections']:6d} {s['lost']:5d} "
            f"{s['dropped']:7d} {s['duplicated']:4d} {s['superseding']:9d} {s['forced']:6d} "
            f"{s['failed']:6d} {s['errors']:6d} {s['tracebacks']:7d} {s['wall_s']:7.1f}")


def report(results: dict[str, list[Trial]]) -> list[str]:
    """The repairs the resumes made and every problem seen, one line each."""
    lines = []
    for fault, trials in results.items():
        notes: Counter = Counter()
        for t in trials:
            notes.update(t.notes)
        shown = ", ".join(f"{k} {v}" for k, v in sorted(notes.items()) if v)
        missed = sum(t.missed for t in trials)
        extra = [f"{missed} injection(s) came after the batch ended"] if missed else []
        if shown or extra:
            lines.append(f"{fault}: " + "; ".join([x for x in (shown, *extra) if x]))
        for t in trials:
            what = [*(f"lost {x}" for x in t.lost), *(f"dropped {x}" for x in t.dropped)]
            if t.failed:
                what.append(t.failed)
            for p in [*what, *t.problems]:
                lines.append(f"  {fault} trial {t.trial}: {p}")
    return lines


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--disk-full-launcher":
        disk_full_launcher(sys.argv[2:])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=20, help="trials per fault (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the injection points")
    ap.add_argument("--faults", default=",".join(FAULTS),
                    help=f"comma-separated, of: {', '.join(FAULTS)} (default: all)")
    ap.add_argument("--max-injections", type=int, default=3,
                    help="faults injected per trial, at most (default 3)")
    ap.add_argument("--parallel", type=int, default=1,
                    help="trials run at the same time (default 1)")
    ap.add_argument("--jobs", type=int, default=JOBS,
                    help=f"worker processes of each batch (default {JOBS})")
    ap.add_argument("--tmpfs-child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--study-seeds", type=int, default=len(SEEDS), help=argparse.SUPPRESS)
    args = ap.parse_args()
    seeds = tuple(range(args.study_seeds))
    if args.tmpfs_child:
        _tmpfs_child(args.trials, args.seed, args.max_injections, seeds, args.parallel,
                     args.jobs)
        return
    faults = [f.strip() for f in args.faults.split(",") if f.strip()]
    unknown = sorted(set(faults) - set(FAULTS))
    if unknown:
        ap.error(f"unknown fault(s) {', '.join(unknown)}; known: {', '.join(FAULTS)}")
    runs = len(PLANNERS) * 3 * len(seeds)
    print(f"study: {runs} runs ({', '.join(PLANNERS)}; 3 workspace/conditions; "
          f"{len(seeds)} seeds), {args.jobs} jobs; {args.trials} trials per fault "
          f"({args.parallel} at a time), 1-{args.max_injections} injections each, seed "
          f"{args.seed}; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(HEAD)
    print("-" * len(HEAD))
    t0 = time.perf_counter()
    results, _skipped = run_faults(faults, args.trials, args.seed,
                                   max_injections=args.max_injections, seeds=seeds,
                                   parallel=args.parallel, jobs=args.jobs)
    print(f"total wall time {time.perf_counter() - t0:.1f} s; load average "
          f"{os.getloadavg()[0]:.2f}")
    for line in report(results):
        print(line)
    bad = [t for ts in results.values() for t in ts if t.bad]
    print(f"{len(bad)} trial(s) lost, dropped or duplicated a run, needed --force or could "
          "not complete" if bad else "every run recorded exactly once in every trial")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
