"""Start-up time of the command line (targets 0.1 s and 0.3 s): `prtv-bench --help` and a short
`prtv-bench plan` of PRT-V, each as a whole process, as a user runs them.

Usage: python benchmarks/startup.py [--repeats 7] [--top 25] [--world FILE] [--baseline REF|DIR]

Each command runs once to warm the caches (not counted), then ``--repeats`` times (>= 5) as a
subprocess; printed are the median wall time of the whole process (the targets are on it),
the median CPU time (user + sys of the child: less sensitive to other processes on a shared
machine), the target and a verdict. ``--baseline REF`` also times the package of git
revision REF (``git archive``, unpacked to a temporary folder and put first on PYTHONPATH;
or, given a folder that holds a ``prtv_bench/`` package, that one), alternating run by run
with this checkout so that both see the same load, and prints the ratios of the medians.
Then ``python -X importtime`` of the ``plan`` command (median over 3 runs per module): the
top imports by cumulative import time, and the import time by top-level package (own times
summed, so nothing counts twice). A floor line times a bare
``import`` of the third-party packages the PRT-V plan needs (numpy, pykdtree, shapely,
pydantic, yaml, click): what no change inside prtv_bench can go below.

The world (``benchmarks/worlds/startup_small.yaml`` unless ``--world`` is given) is 12 x 12
m with two circles and a rectangle; PRT-V plans it in ~0.04-0.05 s (the "solved in" figure
is printed). Bytecode: the children run with ``PYTHONPYCACHEPREFIX`` set to a temporary
folder and without ``PYTHONDONTWRITEBYTECODE``, so ``prtv_bench``'s modules load from cached
bytecode, as on an installed copy, instead of being compiled in every run.
"""

from __future__ import annotations

import argparse
import io
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: command name -> target of the median wall time (s)
TARGETS = {"--help": 0.1, "plan": 0.3}

#: the default world of the plan command (shared with tests/cli/test_startup_imports.py)
WORLD = ROOT / "benchmarks" / "worlds" / "startup_small.yaml"

#: the third-party packages a PRT-V plan imports: the floor below which prtv_bench cannot go
FLOOR_IMPORTS = "import numpy, pykdtree.kdtree, shapely, pydantic, yaml, click"

_IMPORTTIME = re.compile(r"import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)")
_PLAN_TIME = re.compile(r"in (\d+\.\d+) s")


@dataclass
class Variant:
    """One copy of the package to time: its label and the folder put first on PYTHONPATH."""

    label: str
    source: Path
    walls: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    cpus: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))
    stdout: dict[str, str] = field(default_factory=dict)


def child_env(cache_dir: Path, source: Path) -> dict[str, str]:
    """The environment of a timed child: this one with bytecode cached in ``cache_dir`` (a
    user's installed copy has its ``.pyc`` files) and ``source``'s package first."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = str(cache_dir)
    env["PYTHONPATH"] = os.pathsep.join([str(source), *filter(None, [env.get("PYTHONPATH")])])
    return env


def cli_prefix() -> list[str]:
    """How the command is started: the ``prtv-bench`` script of this interpreter's
    environment when there is one (what a user types), else ``python -m prtv_bench``."""
    script = shutil.which("prtv-bench", path=str(Path(sys.executable).parent))
    return [script] if script else [sys.executable, "-m", "prtv_bench"]


def unpack_revision(ref: str, into: Path) -> Path:
    """``prtv_bench/`` of git revision ``ref`` unpacked into ``into`` (read from the
    repository with ``git archive``; nothing in the checkout changes)."""
    proc = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", ref,
                           "prtv_bench"], capture_output=True, check=False)
    if proc.returncode:
        sys.exit(f"git archive {ref} failed: {proc.stderr.decode(errors='replace').strip()}")
    into.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(proc.stdout)) as tar:
        if hasattr(tarfile, "data_filter"):    # Python >= 3.10.12 / 3.11.4
            tar.extractall(into, filter="data")
        else:                                  # our own repository's archive
            tar.extractall(into)  # noqa: S202
    return into


def run_once(argv: list[str], env: dict[str, str]) -> tuple[float, float, str]:
    """Wall and CPU (user + sys) seconds of one run of ``argv`` and its stdout; a failing
    run stops the benchmark with the command's stderr."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        sys.exit(f"{' '.join(argv)} failed (exit {proc.returncode}):\n{proc.stderr}")
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime, \
        proc.stdout


def time_commands(commands: dict[str, list[str]], variants: list[Variant], repeats: int,
                  cache: Path) -> None:
    """Every command of every variant: one warm-up run, then ``repeats`` rounds in which
    each variant runs once in turn (so a change of load hits all of them alike)."""
    for name, argv in commands.items():
        for v in variants:
            run_once(argv, child_env(cache / v.label, v.source))
        for _ in range(repeats):
            for v in variants:
                wall, cpu, out = run_once(argv, child_env(cache / v.label, v.source))
                v.walls[name].append(wall)
                v.cpus[name].append(cpu)
                v.stdout[name] = out


def importtime_rows(argv: list[str], env: dict[str, str]) -> list[tuple[str, int, int, int]]:
    """``(module, own µs, cumulative µs, depth)`` of each import of one run of ``argv`` (a
    Python command line) under ``-X importtime``, in the order Python prints them."""
    proc = subprocess.run([argv[0], "-X", "importtime", *argv[1:]], env=env, check=True,
                          capture_output=True, text=True)
    rows = []
    for line in proc.stderr.splitlines():
        m = _IMPORTTIME.match(line)
        if m:
            rows.append((m[4], int(m[1]), int(m[2]), (len(m[3]) - 1) // 2))
    return rows


def median_importtimes(argv: list[str], env: dict[str, str], runs: int = 3
                       ) -> dict[str, tuple[float, float, int]]:
    """Per module: median own ms, median cumulative ms and its smallest depth in the
    import tree, over ``runs`` runs (a module missing from a run counts as 0 there)."""
    own: dict[str, list[float]] = defaultdict(list)
    cum: dict[str, list[float]] = defaultdict(list)
    depth: dict[str, int] = {}
    for _ in range(runs):
        # a module Python prints twice (a package's submodule imported while the package
        # is still loading) has its own times summed and the larger cumulative time kept
        run_own: dict[str, float] = defaultdict(float)
        run_cum: dict[str, float] = defaultdict(float)
        for name, o, c, d in importtime_rows(argv, env):
            run_own[name] += o / 1000
            run_cum[name] = max(run_cum[name], c / 1000)
            depth[name] = min(depth.get(name, d), d)
        for name in run_own:
            own[name].append(run_own[name])
            cum[name].append(run_cum[name])

    def med(xs: list[float]) -> float:
        return statistics.median(xs + [0.0] * (runs - len(xs)))

    return {n: (med(own[n]), med(cum[n]), depth[n]) for n in own}


def verdict(median: float, target: float) -> str:
    return "MET" if median <= target else f"MISSED ({median / target:.1f}x the target)"


def print_times(commands: dict[str, list[str]], variants: list[Variant], world: Path) -> None:
    print(f"{'command':9s} {'code':12s} {'wall median':>11s} {'wall min':>9s} "
          f"{'cpu median':>10s} {'target':>7s}  verdict")
    for name in commands:
        for v in variants:
            med = statistics.median(v.walls[name])
            line = (f"{name:9s} {v.label:12s} {med:10.3f}s {min(v.walls[name]):8.3f}s "
                    f"{statistics.median(v.cpus[name]):9.3f}s {TARGETS[name]:6.2f}s  "
                    f"{verdict(med, TARGETS[name])}")
            print(line)
        if len(variants) == 2:
            new, old = variants
            wall_ratio = statistics.median(new.walls[name]) / statistics.median(old.walls[name])
            cpu_ratio = statistics.median(new.cpus[name]) / statistics.median(old.cpus[name])
            print(f"{'':9s} {new.label} / {old.label}: wall {wall_ratio:.3f}, "
                  f"cpu {cpu_ratio:.3f}")
        if name == "plan":
            found = _PLAN_TIME.search(variants[0].stdout[name])
            print(f"{'':9s} ({world.name}: PRT-V planned in "
                  f"{found[1] if found else '?'} s inside the process)")


def print_imports(times: dict[str, tuple[float, float, int]], top: int) -> None:
    total = sum(c for _, c, d in times.values() if d == 0)
    print(f"\n`python -X importtime -m prtv_bench plan` (median of 3 runs): {total:.0f} ms of "
          "imports in all")
    print(f"top {top} imports by cumulative ms (own ms; dots: depth in the import tree):")
    for module, (own, cum, depth) in sorted(times.items(), key=lambda kv: -kv[1][1])[:top]:
        print(f"  {cum:8.1f} {own:7.1f}  {'.' * depth}{module}")
    by_package: dict[str, float] = defaultdict(float)
    for module, (own, _, _) in times.items():
        by_package[module.split(".")[0]] += own
    print("import time by top-level package (own ms summed):")
    for package, ms in sorted(by_package.items(), key=lambda kv: -kv[1])[:15]:
        print(f"  {ms:8.1f}  {package}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7, help="timed runs per command (>= 5)")
    ap.add_argument("--top", type=int, default=25, help="imports listed")
    ap.add_argument("--world", type=Path, default=None,
                    help="workspace file for the plan command (default: a 12 x 12 m world)")
    ap.add_argument("--baseline", metavar="REF|DIR", default=None,
                    help="also time git revision REF (or the prtv_bench/ in folder DIR), "
                    "alternating with this checkout")
    args = ap.parse_args()
    if args.repeats < 5:
        ap.error("--repeats must be >= 5 (medians of at least 5 runs)")

    with tempfile.TemporaryDirectory(prefix="prtv-startup-") as tmp_name:
        tmp = Path(tmp_name)
        world = args.world if args.world is not None else WORLD
        variants = [Variant("this tree", ROOT)]
        if args.baseline and (Path(args.baseline) / "prtv_bench").is_dir():
            variants.append(Variant("baseline", Path(args.baseline).resolve()))
        elif args.baseline:
            variants.append(Variant(args.baseline,
                                    unpack_revision(args.baseline, tmp / "baseline")))
        prefix = cli_prefix()
        commands = {"--help": [*prefix, "--help"],
                    "plan": [*prefix, "plan", str(world), "--out", str(tmp / "plan.json")]}
        print(f"start-up of {' '.join(prefix)}: {args.repeats} runs each after one warm-up; "
              f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
        time_commands(commands, variants, args.repeats, tmp / "pycache")
        print_times(commands, variants, world)

        env = child_env(tmp / "pycache" / variants[0].label, ROOT)
        # one BLAS thread, as prtv_bench/__init__.py sets before numpy loads
        floor_env = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1", **env}
        floor = [run_once([sys.executable, "-c", FLOOR_IMPORTS], floor_env)[:2]
                 for _ in range(args.repeats)]
        bare = [run_once([sys.executable, "-c", "pass"], env)[0] for _ in range(args.repeats)]
        print(f"floor: `python -c pass` {statistics.median(bare):.3f}s; "
              f"`python -c '{FLOOR_IMPORTS}'` wall "
              f"{statistics.median(w for w, _ in floor):.3f}s, "
              f"cpu {statistics.median(c for _, c in floor):.3f}s")
        print(f"load average at the end {os.getloadavg()[0]:.2f}")

        plan_args = commands["plan"][len(prefix):]
        print_imports(median_importtimes([sys.executable, "-m", "prtv_bench", *plan_args],
                                         env), args.top)


if __name__ == "__main__":
    main()
