"""One-time cost of the compiled kernels: what the first run after an install or an upgrade
pays (numba compiles them), and what every later process pays (it loads them).

Usage: python benchmarks/compile_time.py [--repeats 1]

Each measurement is a fresh subprocess with ``NUMBA_CACHE_DIR`` set to a temporary folder
(numba then caches there instead of the per-user folder of
:func:`prtv_bench.numba_support.cache_dir`, which stays untouched):

- **cold**: an empty folder, as after an install or a change of a compiled module: the
  search's grid index (``grid_index._functions()``) and the first roll of a plan compile
  everything; a Table I worker pays this once, in its first run;
- **warm**: the folder the cold run filled, in a new process: the same calls load the
  compiled code from it.

The plan is simulate_speed.py's: PRT-V on workspace 1, the first condition whose plan has
at least 100 polygons, seed 0. Printed per kind: the grid index's compile (or load), the
first roll (compile or load included) and a second roll (the roll alone), medians over
``--repeats`` rounds; a cold round takes about 35-40 s on this machine.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from simulate_speed import prtv_plan

from prtv_bench.plan import write_plan

ROOT = Path(__file__).resolve().parents[1]

#: the child: the grid index, then two rolls of the plan, each timed
_CHILD = """
import json, sys, time
t0 = time.perf_counter()
from prtv_bench.search import grid_index
grid_index._functions()
t1 = time.perf_counter()
from prtv_bench.locomotion import LocomotionParams, simulate_plan, workspace_of
from prtv_bench.plan import read_plan
plan = read_plan(sys.argv[1]); ws = workspace_of(plan, source=sys.argv[1])
params = LocomotionParams()
t2 = time.perf_counter()
simulate_plan(plan, params, ws)
t3 = time.perf_counter()
simulate_plan(plan, params, ws)
t4 = time.perf_counter()
print(json.dumps({"grid": t1 - t0, "first": t3 - t2, "second": t4 - t3,
                  "state": grid_index._state}))
"""


def child(plan_file: Path, cache: Path) -> dict:
    """One fresh process with numba's cache in ``cache``: its timings."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    env.pop("PRTV_BENCH_NUMBA", None)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    done = subprocess.run([sys.executable, "-c", _CHILD, str(plan_file)], env=env,
                          capture_output=True, text=True, check=True)
    row = json.loads(done.stdout.strip().splitlines()[-1])
    if row["state"] != "numba":
        raise SystemExit(f"numba is not in use (grid index state {row['state']!r})")
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args(argv)
    plan, _ws, label = prtv_plan(100)
    rows: dict[str, list[dict]] = {"cold": [], "warm": []}
    with tempfile.TemporaryDirectory(prefix="compile-time-") as tmp:
        plan_file = Path(tmp) / "plan.json"
        write_plan(plan, plan_file)
        for r in range(args.repeats):
            cache = Path(tmp) / f"cache{r}"
            cache.mkdir()
            rows["cold"].append(child(plan_file, cache))
            rows["warm"].append(child(plan_file, cache))
    print(f"plan: {label}, {len(plan.polygons)} polygons; {args.repeats} round(s); "
          f"load average {os.getloadavg()[0]:.2f}")
    for kind, what in (("cold", "empty cache: compiled"), ("warm", "filled cache: loaded")):
        med = {key: statistics.median(row[key] for row in rows[kind])
               for key in ("grid", "first", "second")}
        print(f"{kind} ({what}): grid index {med['grid']:.2f} s, first roll "
              f"{med['first']:.2f} s, second roll {med['second']:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
