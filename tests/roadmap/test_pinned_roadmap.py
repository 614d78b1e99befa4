"""PRT-V plans pinned bit for bit: a faster roadmap (KD-tree clearance, pruned Voronoi input)
must not change a single foot.

The digests were recorded with the code of commit 97e6fda (brute-force clearance, every
reference point into Qhull), before the roadmap was made faster; the ws1 condition 0 plan
was re-recorded when the search's geometry stopped using numpy's ``@`` (same path, feet that
differed in the last bits on a CPU whose BLAS fuses a multiply-add). Two digests per case:

- ``plan``: sha256 of the polygons' feet and nominal lengths, in order, as little-endian
  float64 (``feet`` row-major, then ``nominal_length_m``, polygon after polygon);
- ``path``: sha256 of the Voronoi path (the roadmap's own output, before any search).

If only ``plan`` changes, the polygon search (prtv_bench/search/) changed the plans, not the
roadmap: re-record with the printed digests once that change is intended. If ``path``
changes, the roadmap changed its answer.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from plan_checks import SHIPPED_WORKSPACES

from prtv_bench.params import PlannerParams
from prtv_bench.plan import Plan
from prtv_bench.planners import run_planner
from prtv_bench.workspace.loader import load_workspace

#: (file, condition, seed) -> (polygons, sha256 of plan, Voronoi path nodes, sha256 of path)
PINNED = {
    ("ws1_random_circles.yaml", 0, 0): (
        68, "f279c6ca0f997eb430f23d56c195524ef77d4e70b93a3d948db81739e215e6c1",
        134, "550a02ef9e64570ec2b77647179f6b1550fa7c18c46d9c8d94806ca45e051386"),
    ("ws1_random_circles.yaml", 1, 0): (
        56, "a9f0d2f23fc5d777636807d4584505becb6244bb4c6120e2acdb6de1682e8952",
        124, "ed044256114cafc36c958db780c943a42ed865dd4885f708b002221b792e412f"),
    ("ws1_random_circles.yaml", 2, 0): (
        117, "3c2171792b278adf12d7b6fc757379c5ffdda293d9809507a93d63bf1e01c282",
        137, "a1a115d0ed975c64f8c385d6e6c7ee50c60de6b49fdab4694e68acec0920bd75"),
    # ws3 has no generator, hence no condition: its rng stream is [seed, 0]
    ("ws3_two_passages.yaml", None, 0): (
        153, "7db5e4b58d23e788ab19c1b916f57c362044fe8ae4a4ba806aea7b88000bbb01",
        115, "2f0b9419e1bef18ebb008a02345472f1488ce3cb64c96de03e4a1f22f568e0e6"),
}


def plan_digest(plan: Plan) -> str:
    """sha256 of the feet and nominal lengths of every polygon, in order."""
    h = hashlib.sha256()
    for poly in plan.polygons:
        h.update(np.ascontiguousarray(poly.feet, dtype="<f8").tobytes())
        h.update(np.float64(poly.nominal_length_m).astype("<f8").tobytes())
    return h.hexdigest()


def array_digest(values: np.ndarray) -> str:
    """sha256 of a float array as little-endian float64, row-major."""
    return hashlib.sha256(np.ascontiguousarray(values, dtype="<f8").tobytes()).hexdigest()


@pytest.mark.parametrize("name, condition, seed", list(PINNED))
def test_prtv_plan_is_bit_for_bit_the_recorded_one(name, condition, seed):
    ws = load_workspace(SHIPPED_WORKSPACES / name, condition=condition)
    plan = run_planner(ws, "prt-v", PlannerParams(),
                       np.random.default_rng([seed, 0 if condition is None else condition]),
                       seed=seed)
    n_poly, want_plan, n_path, want_path = PINNED[(name, condition, seed)]
    assert plan.status == "solved"
    got_path = array_digest(plan.voronoi_path)
    assert (len(plan.voronoi_path), got_path) == (n_path, want_path), \
        "the roadmap's Voronoi path changed"
    assert (len(plan.polygons), plan_digest(plan)) == (n_poly, want_plan), \
        "same Voronoi path, different polygons: the search changed the plan"
