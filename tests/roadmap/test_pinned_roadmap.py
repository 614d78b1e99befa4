"""PRT-V plans pinned bit for bit: a faster roadmap (KD-tree clearance, pruned Voronoi input)
must not change a single foot.

The digests were recorded with the code of commit 97e6fda (brute-force clearance, every
reference point into Qhull), before the roadmap was made faster; the ws1 condition 0 plan
was re-recorded when the search's geometry stopped using numpy's ``@`` (same path, feet that
differed in the last bits on a CPU whose BLAS fuses a multiply-add), and all four when the
diagram moved from Qhull to GEOS's triangulation (roadmap/diagram.py: the same path nodes,
vertices moved by at most 6e-14 m; tests/roadmap/test_diagram.py compares the two diagrams;
condition 2 now plans 121 polygons instead of 117). Two digests per case:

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
        68, "8cfd35fb97fa09862c98f7fc8393f72518c39e81e7a681a86ccb7abc5b251916",
        134, "143ce6e3dbd5be00a51c6b92afb645bc8943f25d5f3f223a64d2364bb2972531"),
    ("ws1_random_circles.yaml", 1, 0): (
        56, "b0fedc200f9744bba1bb45666c1168fcb7cd21e29202407a8d192b405b2a15f9",
        124, "29be4d56899207efbd0e1dc9483cba4a41cb12849e4fe4f7bc33866b401ee96d"),
    ("ws1_random_circles.yaml", 2, 0): (
        121, "efcb615b084dd1ce4024f467841e6997b0270036a2e702cbec200ed643bc2c8a",
        137, "7fb2c65ce547de518d91c6ac4edcd1ac68e243af82a3ed1f335bdd4006e8570d"),
    # ws3 has no generator, hence no condition: its rng stream is [seed, 0]
    ("ws3_two_passages.yaml", None, 0): (
        153, "b32376fe1a9e41400ae0846f05a1b118f21b912c7713df6c66b330da0b5b9e01",
        115, "f190efc3c22467f3ac7c3b9b698f747af5ef468acd8d983365412b61d1e0ed8a"),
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
