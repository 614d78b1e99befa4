"""Same seed, same plan: plans pinned bit for bit across changes to the search's speed.

The digests below were recorded with the search as it was before the spatial index over the
foot alternatives and the analytic collision check (the search-speed work): a faster
``nearest_alternative`` or ``CollisionChecker.free`` must pick the same alternative, make
the same foot and reach the same verdict, so every plan stays identical to the last bit.
A digest covers every polygon's feet (float64, little endian) and nominal length, in plan
order; the counters (iterations, polygons grown, resets, backtracks) are pinned beside it,
so a change that only alters the search's path through the tree is caught even where the
final plan happens to agree.

The worlds cover each obstacle type of :mod:`prtv_bench.workspace.model` (circles on
workspace 1, polygons on workspace 2, rectangles on workspace 3 and a small mixed world),
both footprints (the rolling hull of ``executable_steps``, the default, and the plain
triangle with it off) and every paper planner plus ``prt-va``.
"""

from __future__ import annotations

import hashlib
import os
import platform
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from prtv_bench.params import PlannerParams
from prtv_bench.plan import Plan
from prtv_bench.planners import run_planner
from prtv_bench.workspace import Bounds, Circle, PolygonObstacle, Rectangle, Workspace
from prtv_bench.workspace.loader import load_workspace

WORKSPACES = Path(__file__).resolve().parents[2] / "workspaces"


def mixed_world() -> Workspace:
    """20 x 20 with one obstacle of each type between start (2, 2) and goal (18, 18)."""
    return Workspace(
        name="mixed", bounds=Bounds(0, 20, 0, 20), start=(2.0, 2.0), goal=(18.0, 18.0),
        obstacles=(Circle((7.0, 7.0), 1.5),
                   Rectangle((10.0, 4.0), (12.0, 13.0)),
                   PolygonObstacle(((13.0, 14.0), (17.0, 15.0), (15.0, 17.5), (14.5, 15.5)))))


def world(name: str, condition: int | None) -> Workspace:
    """A shipped workspace file, or ``mixed`` for :func:`mixed_world`."""
    if name == "mixed":
        return mixed_world()
    return load_workspace(WORKSPACES / name, condition=condition)


def run_case(name: str, condition: int | None, planner: str, seed: int,
             executable_steps: bool = True) -> Plan:
    """One run with default parameters (``executable_steps`` as given) and no time limit."""
    params = PlannerParams()
    if not executable_steps:
        params = params.replace(executable_steps=False)
    return run_planner(world(name, condition), planner, params,
                       np.random.default_rng(seed), seed=seed)


def plan_digest(plan: Plan) -> str:
    """sha256 of the polygons' feet and nominal lengths, in plan order."""
    h = hashlib.sha256()
    for poly in plan.polygons:
        h.update(np.ascontiguousarray(poly.feet, dtype="<f8").tobytes())
        h.update(struct.pack("<d", float(poly.nominal_length_m)))
    return h.hexdigest()


WS1, WS2, WS3 = "ws1_random_circles.yaml", "ws2_zigzag.yaml", "ws3_two_passages.yaml"

#: the keys run_case is called with; the recording script iterates over this
CASES_SPEC: list[tuple] = [
    *[(WS1, 0, planner, seed) for planner in ("prt", "prt-stopover", "prt-v", "prt-va")
      for seed in (0, 1)],
    *[(WS2, None, planner, seed) for planner in ("prt", "prt-stopover", "prt-v", "prt-va")
      for seed in (0, 1)],
    (WS3, None, "prt", 1),
    (WS3, None, "prt", 2),
    (WS3, None, "prt-v", 0),
    ("mixed", None, "prt", 0),
    ("mixed", None, "prt-v", 0),
    ("mixed", None, "prt", 0, False),
    ("mixed", None, "prt-v", 0, False),
    (WS1, 0, "prt", 0, False),
    (WS2, None, "prt-v", 0, False),
]

#: key -> (status, iterations, tree_size, resets, backtracks, sha256), recorded before the
#: speed-up (see the module docstring); four digests re-recorded when the plan geometry
#: stopped using numpy's ``@`` (test_plans_do_not_depend_on_the_cpus_blas_kernel): the same
#: counters, feet that differed in the last bits; the sixteen digests of the planners that
#: follow the roadmap (prt-stopover, prt-v, prt-va) re-recorded when the Voronoi diagram
#: moved from Qhull to GEOS's triangulation (roadmap/diagram.py): the same counters, the
#: Voronoi path moved by at most 6e-14 m and the feet by at most 9.3e-5 m (the random tree
#: carries a difference along from polygon to polygon); the plans of ``prt`` are unchanged
PINNED: dict[tuple, tuple] = {
    (WS1, 0, "prt", 0):
        ("solved", 3311, 2230, 0, 0,
         "099af8ad086169ed41b8d927aee1c8f5c03fcef46e1695cb008782c655f975a5"),
    (WS1, 0, "prt", 1):
        ("solved", 13441, 5708, 0, 0,
         "50df1e69c38ed817297201fdb61210813878e2b625df06b5c18139813edb443c"),
    (WS1, 0, "prt-stopover", 0):
        ("solved", 1261, 1164, 0, 0,
         "f965c29efd574aa5faccab877306e46cf46d85ee35095cceb9a32519e23b0fe1"),
    (WS1, 0, "prt-stopover", 1):
        ("solved", 1324, 1103, 0, 0,
         "cd43e36515274929c9835e145a29a7f949d52ef89d6044fd502571e6188bdeab"),
    (WS1, 0, "prt-v", 0):
        ("solved", 185, 142, 0, 0,
         "8cfd35fb97fa09862c98f7fc8393f72518c39e81e7a681a86ccb7abc5b251916"),
    (WS1, 0, "prt-v", 1):
        ("solved", 141, 116, 0, 0,
         "94ec86f55bcaf8c35b2b8a965322c0617233afda2c9d23aef588df65b70c2e18"),
    (WS1, 0, "prt-va", 0):
        ("solved", 115, 118, 0, 0,
         "aa183a09ef320d4587f12f9a3f35192dd4289476ba4edba7646501e19d2ed561"),
    (WS1, 0, "prt-va", 1):
        ("solved", 880, 320, 0, 0,
         "8e3ee8758fe637ee31784043502723d002516f78931ec7502503d417c7596a8a"),
    (WS2, None, "prt", 0):
        ("solved", 2355, 1298, 0, 0,
         "45c37184ea38a7ccec091aa30a8aeb4970d3c9c383d6cacddf2551a39864a359"),
    (WS2, None, "prt", 1):
        ("solved", 2408, 1161, 0, 0,
         "9e92c18eb2d10bc9ff1fb91f172e556b54b4ad3b56d58be1b46cd8e0cdc5c032"),
    (WS2, None, "prt-stopover", 0):
        ("solved", 1447, 1148, 0, 0,
         "af96a8307ffe0bebb8eaeaeb51ae947dfcab54b082d1af40b9ef9f659dc2992f"),
    (WS2, None, "prt-stopover", 1):
        ("solved", 1536, 1205, 0, 0,
         "d5685d7c968bf84ffeb6dde29dbf84e064714f93b6714da1ce49ccfefe9a90fa"),
    (WS2, None, "prt-v", 0):
        ("solved", 412, 186, 0, 0,
         "dda756365699343d13394917b3c7200df10f99659eab5650a8c37d06156dd3a5"),
    (WS2, None, "prt-v", 1):
        ("solved", 333, 172, 0, 0,
         "9580806fee66eb0a846f520b5a567ab03c6afeec8a7cb3441591220343e865d1"),
    (WS2, None, "prt-va", 0):
        ("solved", 471, 274, 0, 0,
         "9f63c3b2d48131541e6ecb04a348c0a8bd5e5d8f724c9bda14a5ac2876608062"),
    (WS2, None, "prt-va", 1):
        ("solved", 201, 177, 0, 0,
         "8ca3393dfc6b8a466de3d19f93c40883f4f66f3ff230186c85483116ff24a6d8"),
    (WS3, None, "prt", 2):
        ("solved", 8924, 3767, 0, 0,
         "d3c9d430dcac568b1c432a37a223103694c4d7f0fe50d42a7ec32665216b94d3"),
    (WS3, None, "prt-v", 0):
        ("solved", 796, 309, 0, 0,
         "b32376fe1a9e41400ae0846f05a1b118f21b912c7713df6c66b330da0b5b9e01"),
    ("mixed", None, "prt", 0):
        ("solved", 1112, 856, 0, 0,
         "d88636953ca679fe79a7e841080bee23d25fb5766b31b20823ac5e489e703231"),
    ("mixed", None, "prt-v", 0):
        ("solved", 87, 69, 0, 0,
         "1f499d0225f92902a70be221f19b5e82ac5b78e36a602c6ae1a8a2f3f4a6ff01"),
    ("mixed", None, "prt", 0, False):
        ("solved", 2061, 1371, 0, 0,
         "20ff21974a58d12c7c9a0d263dd7564501e11dfc53362c61338589b0bcb9a23f"),
    ("mixed", None, "prt-v", 0, False):
        ("solved", 188, 98, 0, 0,
         "8e0a91813fda4724a04d4f7d8fbfbb1a5bcb2fa639a94552d56b96cfef70b39a"),
    (WS1, 0, "prt", 0, False):
        ("solved", 5831, 3019, 0, 0,
         "c99ebef19d854500de8ffaedc544e50b414ed502a98bcfc17f984dbe933357d1"),
    (WS2, None, "prt-v", 0, False):
        ("solved", 255, 149, 0, 0,
         "544bcec599ec575215faff26579bc0a3d921f88174676cb9b4918dca69e8cf79"),
    (WS3, None, "prt", 1):
        ("solved", 32464, 3254, 1, 0,
         "3c5bb70227776620f1f29d76470dae3f273fc4c91148c1003d7c10d161b16485"),
}


@pytest.mark.parametrize("key", list(PINNED), ids=lambda k: "-".join(map(str, k)))
def test_plan_is_bit_identical_to_the_pinned_one(key):
    plan = run_case(*key)
    status, iterations, tree_size, resets, backtracks, digest = PINNED[key]
    assert (plan.status, plan.iterations, plan.tree_size, plan.resets, plan.backtracks) == (
        status, iterations, tree_size, resets, backtracks)
    assert plan_digest(plan) == digest


def test_every_case_is_pinned():
    assert set(PINNED) == set(CASES_SPEC)


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


@pytest.mark.skipif(platform.machine() != "x86_64" or not sys.platform.startswith("linux"),
                    reason="OpenBLAS core types are named for x86-64 CPUs")
def test_plans_do_not_depend_on_the_cpus_blas_kernel():
    """The same seed gives the same plan on every machine: run two cases with OpenBLAS
    forced to the kernels of different CPUs (Prescott: SSE3, Haswell: AVX2, SkylakeX:
    AVX-512, which fuses multiply-adds; only where this CPU can run it). Before the search
    wrote its 2-vector products out, the SkylakeX kernel gave other feet than the rest."""
    cores = ["Prescott", "Haswell"] + (["SkylakeX"] if "avx512f" in _cpu_flags() else [])
    script = (
        "import sys; sys.path.insert(0, sys.argv[1]); import test_pinned_plans as t\n"
        "for key in [(t.WS1, 0, 'prt-v', 0), (t.WS2, None, 'prt-v', 0)]:\n"
        "    print(t.plan_digest(t.run_case(*key)))\n")
    digests = {}
    for core in cores:
        env = dict(os.environ, OPENBLAS_CORETYPE=core)
        out = subprocess.run([sys.executable, "-c", script, str(Path(__file__).parent)],
                             env=env, capture_output=True, text=True, timeout=300, check=True)
        digests[core] = out.stdout.split()
    assert len({tuple(d) for d in digests.values()}) == 1, digests
    assert digests[cores[0]] == [PINNED[(WS1, 0, "prt-v", 0)][5],
                                 PINNED[(WS2, None, "prt-v", 0)][5]]
