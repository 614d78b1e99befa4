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
#: counters, feet that differed in the last bits
PINNED: dict[tuple, tuple] = {
    (WS1, 0, "prt", 0):
        ("solved", 3311, 2230, 0, 0,
         "099af8ad086169ed41b8d927aee1c8f5c03fcef46e1695cb008782c655f975a5"),
    (WS1, 0, "prt", 1):
        ("solved", 13441, 5708, 0, 0,
         "50df1e69c38ed817297201fdb61210813878e2b625df06b5c18139813edb443c"),
    (WS1, 0, "prt-stopover", 0):
        ("solved", 1261, 1164, 0, 0,
         "2512af5acb453a96decd7b971554b1b59e48528b2877f02b2f0c8f840525ec45"),
    (WS1, 0, "prt-stopover", 1):
        ("solved", 1324, 1103, 0, 0,
         "9b0a0a3a0051d609ec3c387e2126a357c77662c4944e6a22af2c48d0397cfa0d"),
    (WS1, 0, "prt-v", 0):
        ("solved", 185, 142, 0, 0,
         "f279c6ca0f997eb430f23d56c195524ef77d4e70b93a3d948db81739e215e6c1"),
    (WS1, 0, "prt-v", 1):
        ("solved", 141, 116, 0, 0,
         "55f9e935dd966277158d3ca579095568c630064ce418ed2a56740f5ed934d6d6"),
    (WS1, 0, "prt-va", 0):
        ("solved", 115, 118, 0, 0,
         "44cba55236a8d7adb770f2a883f7b55d5f0a11dd95561cb6fe530aba21acf752"),
    (WS1, 0, "prt-va", 1):
        ("solved", 880, 320, 0, 0,
         "623d33537e63e2fe302d526ef23f1048734401085cb500236d22c6632d4a6e22"),
    (WS2, None, "prt", 0):
        ("solved", 2355, 1298, 0, 0,
         "45c37184ea38a7ccec091aa30a8aeb4970d3c9c383d6cacddf2551a39864a359"),
    (WS2, None, "prt", 1):
        ("solved", 2408, 1161, 0, 0,
         "9e92c18eb2d10bc9ff1fb91f172e556b54b4ad3b56d58be1b46cd8e0cdc5c032"),
    (WS2, None, "prt-stopover", 0):
        ("solved", 1447, 1148, 0, 0,
         "b2caed1296055687b5895e12a1e43c3d1504e5168a3eec4a8349989a7bdb29a2"),
    (WS2, None, "prt-stopover", 1):
        ("solved", 1536, 1205, 0, 0,
         "e2a8276af305417fa18efc7a1647d75447611f75c665b8006c43243d5bf127f7"),
    (WS2, None, "prt-v", 0):
        ("solved", 412, 186, 0, 0,
         "0075149fdd8030441546cc66c075e43a2658fabda714f1c8470d6f0b766f0a84"),
    (WS2, None, "prt-v", 1):
        ("solved", 333, 172, 0, 0,
         "95a2c2ac1c6b82fad32c378f66bee8f4ed48374773a792ed5fc59bdc91c8d4ab"),
    (WS2, None, "prt-va", 0):
        ("solved", 471, 274, 0, 0,
         "13a0458899c56a225781d07c9f8badc0a2525bfa6072c8ea937c69db571ea323"),
    (WS2, None, "prt-va", 1):
        ("solved", 201, 177, 0, 0,
         "c0bb6827f165e466b4c1669927918f37ae5a068a19a64812ddea8b8a54df2a76"),
    (WS3, None, "prt", 2):
        ("solved", 8924, 3767, 0, 0,
         "d3c9d430dcac568b1c432a37a223103694c4d7f0fe50d42a7ec32665216b94d3"),
    (WS3, None, "prt-v", 0):
        ("solved", 796, 309, 0, 0,
         "7db5e4b58d23e788ab19c1b916f57c362044fe8ae4a4ba806aea7b88000bbb01"),
    ("mixed", None, "prt", 0):
        ("solved", 1112, 856, 0, 0,
         "d88636953ca679fe79a7e841080bee23d25fb5766b31b20823ac5e489e703231"),
    ("mixed", None, "prt-v", 0):
        ("solved", 87, 69, 0, 0,
         "0a99ba8b3a166f91b1953605bcfcc42e866c04e038a3252bbd6be28eb89573ba"),
    ("mixed", None, "prt", 0, False):
        ("solved", 2061, 1371, 0, 0,
         "20ff21974a58d12c7c9a0d263dd7564501e11dfc53362c61338589b0bcb9a23f"),
    ("mixed", None, "prt-v", 0, False):
        ("solved", 188, 98, 0, 0,
         "7e27a9b4d0c284e1dce574fe84804217f7fdc4441f1e221fdf1de9b0ee7878f7"),
    (WS1, 0, "prt", 0, False):
        ("solved", 5831, 3019, 0, 0,
         "c99ebef19d854500de8ffaedc544e50b414ed502a98bcfc17f984dbe933357d1"),
    (WS2, None, "prt-v", 0, False):
        ("solved", 255, 149, 0, 0,
         "f0d840671b411ae98c36ba9e164ba645e47100bb6fb1b68297f6f545b68e17c5"),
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
