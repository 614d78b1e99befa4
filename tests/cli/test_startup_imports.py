"""What a command imports is what its start-up costs: `prtv-bench --help` must answer without
numpy, pydantic or any planning library, and a PRT-V `plan` run must not load the plotting,
table, batch or peer-planner libraries (matplotlib, pandas, dask, joblib, OMPL, numba) nor
scipy (the simulation's optimiser and the statistics of `compare` need it, a plan does not),
each of which adds from a tenth of a second to a second to every run.

Each case runs the real entry point (:func:`prtv_bench.cli.main`) in a fresh interpreter
and reads ``sys.modules`` at its end; no wall time is asserted (that is
``benchmarks/startup.py``'s job).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from wallclock import wall_slack  # tests/ is on sys.path (tests/conftest.py)

ROOT = Path(__file__).resolve().parents[2]

#: runs the command line given after ``-c`` and writes the names in sys.modules at its end,
#: one per line, to the file named by $PRTV_TEST_MODULES
PROBE = """\
import os, sys
from prtv_bench.cli import main
sys.argv = ["prtv-bench", *sys.argv[1:]]
try:
    main()
    code = 0
except SystemExit as stop:
    code = stop.code
with open(os.environ["PRTV_TEST_MODULES"], "w", encoding="utf-8") as out:
    out.write("\\n".join(sorted(sys.modules)))
sys.exit(code)
"""

#: heavy libraries that no command below needs: plots, tables, the dask and joblib
#: backends of a batch, the OMPL peers, the compiled locomotion kernels; networkx, which the
#: roadmap's Dijkstra used before scipy's (0.1-0.15 s of import in every plan); scipy, whose
#: Voronoi diagram, KD-tree and Dijkstra the roadmap used before GEOS's triangulation,
#: pykdtree and its own Dijkstra (scipy.spatial loads scipy.sparse and scipy.linalg: 0.3-0.6 s
#: of every plan)
NEVER = ("matplotlib", "pandas", "dask", "distributed", "joblib", "ompl", "numba",
         "llvmlite", "PIL", "networkx", "scipy")
#: what only planning, loading or validating needs: `--help` imports none of it
PLANNING = ("numpy", "pykdtree", "shapely", "pydantic", "pydantic_core", "yaml")
#: the layers above a single plan: a `plan` run loads none of them
BATCH_LAYERS = ("prtv_bench.runner", "prtv_bench.results", "prtv_bench.plots",
                "prtv_bench.report", "prtv_bench.export", "prtv_bench.study",
                "prtv_bench.peers")

#: PRT-V plans this 12 x 12 m world in ~0.04 s (also the world of benchmarks/startup.py)
SMALL_WORLD = ROOT / "benchmarks" / "worlds" / "startup_small.yaml"


def modules_after(args: list[str], tmp_path: Path) -> tuple[subprocess.CompletedProcess,
                                                            set[str]]:
    """Run ``prtv-bench ARGS`` in a fresh interpreter; its result and the modules it had
    imported when it ended."""
    listing = tmp_path / "modules.txt"
    env = dict(os.environ, PRTV_TEST_MODULES=str(listing))
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    # a guard against a hang, not a timing: the plan run takes ~1 s of CPU idle
    proc = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=10 + wall_slack(2.0))
    assert listing.exists(), proc.stderr
    return proc, set(listing.read_text(encoding="utf-8").split())


def loaded(modules: set[str], packages: tuple[str, ...]) -> list[str]:
    """The packages of ``packages`` of which ``modules`` holds the package or a submodule."""
    return [p for p in packages if any(m == p or m.startswith(p + ".") for m in modules)]


@pytest.mark.parametrize("args", [["--help"], ["plan", "--help"], ["--version"]],
                         ids=["help", "plan-help", "version"])
def test_help_loads_no_planning_library(args, tmp_path):
    proc, modules = modules_after(args, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip()
    assert loaded(modules, NEVER + PLANNING) == []
    # of the package itself only the command line, its errors and the version
    own = sorted(m for m in modules if m.startswith("prtv_bench."))
    assert [m for m in own if not m.startswith(("prtv_bench.cli", "prtv_bench.errors"))] == []


def test_a_prtv_plan_loads_no_plotting_table_batch_or_peer_library(tmp_path):
    proc, modules = modules_after(["plan", str(SMALL_WORLD), "--out", "plan.json"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("prt-v on startup_small: solved"), proc.stdout
    assert (tmp_path / "plan.json").exists()
    # the probe sees what a plan needs (it really planned) ...
    assert loaded(modules, ("numpy", "pykdtree", "shapely", "pydantic", "yaml")) == [
        "numpy", "pykdtree", "shapely", "pydantic", "yaml"]
    # ... and none of what only plots, tables, batches or other planners need
    assert loaded(modules, NEVER) == []
    assert loaded(modules, BATCH_LAYERS) == []
    # numpy's masked arrays (10 ms), which numpy >= 2.3 imports on a plain np.unique call
    assert loaded(modules, ("numpy.ma",)) == []
    # the step limits need the locomotion parameters, not the gait, checks or kernels
    assert loaded(modules, ("prtv_bench.locomotion.checks", "prtv_bench.locomotion.rolling",
                            "prtv_bench.locomotion.gait", "prtv_bench.locomotion.kernels")) == []


def test_help_imports_no_command_module(tmp_path):
    """`prtv-bench --help` lists the commands without importing their modules."""
    proc, modules = modules_after(["--help"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "simulate" in proc.stdout
    commands = ("batch", "compare", "export", "plan", "report", "show", "simulate")
    assert [m for m in commands if f"prtv_bench.cli.{m}" in modules] == []
