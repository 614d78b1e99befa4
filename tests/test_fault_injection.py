"""The short form of ``benchmarks/fault_injection.py``: every fault twice, one injection per
trial, on a 12-run study with 1 job (2 trials at a time; ~30 s of CPU per core). Every run
must end up recorded exactly once, no resume may need ``--force``. The long form (20 trials
per fault, 1-3 injections each, the 30-run study with 2 jobs) is marked slow; the README
quotes its figures."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "fault_injection.py"


def _bench():
    name = "prtv_fault_injection_bench"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, BENCH)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def _assert_clean(results, skipped):
    fi = _bench()
    bad = [t for trials in results.values() for t in trials if t.bad]
    assert not bad, "\n".join(fi.report(results))
    for fault, trials in results.items():
        if fault not in skipped:
            assert trials and all(t.injections + t.missed >= 1 for t in trials), fault


def test_every_fault_twice_records_every_run_once():
    fi = _bench()
    results, skipped = fi.run_faults(list(fi.FAULTS), 2, seed=0, max_injections=1,
                                     seeds=(0, 1), parallel=2, jobs=1, echo=False)
    _assert_clean(results, skipped)
    assert set(results) == set(fi.FAULTS)
    assert set(skipped) <= {"disk-full-tmpfs"}       # the only one that needs a mount


def test_the_checks_see_a_lost_and_a_duplicated_run(tmp_path):
    """The checks themselves: a folder with a record cut away and one written twice."""
    fi = _bench()
    study = fi.make_study(tmp_path, seeds=(0,))
    import subprocess

    subprocess.run([sys.executable, "-m", "prtv_bench", *study.argv(), "-q"], check=True,
                   cwd=fi.ROOT, capture_output=True)
    trial = fi.Trial("by-hand", 0)
    runner = fi.TrialRunner(study, trial, fi.trial_rng(0, "by-hand", 0))
    path = study.out / "runs.jsonl"
    lines = path.read_bytes().split(b"\n")[:-1]
    path.write_bytes(b"\n".join([lines[0], *lines[2:], lines[3]]) + b"\n")  # 1 lost, 1 twice
    runner.check()
    assert len(trial.lost) == 1 and trial.duplicated == 1 and trial.bad


@pytest.mark.slow
def test_twenty_trials_of_every_fault():
    fi = _bench()
    results, skipped = fi.run_faults(list(fi.FAULTS), 20, seed=0, parallel=2, echo=False)
    _assert_clean(results, skipped)
