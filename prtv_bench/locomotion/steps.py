"""The roles of the octahedron's nodes in each step of a support-polygon plan, and the x_C
weights of the mass model: what every gait needs before it rolls anything."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from prtv_bench.errors import PlanFileError
from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.locomotion.truss import ANTIPODE, node_weights
from prtv_bench.plan import SupportPolygon

log = logging.getLogger(__name__)


@dataclass
class StepLabels:
    """Node labels of one support-polygon step (0-based node numbers)."""

    a: int
    b: int
    rear: int
    front: int
    new_foot: np.ndarray  # planned (x, y) of the front node


def step_labels(polygons: list[SupportPolygon]) -> tuple[np.ndarray, list[StepLabels]]:
    """Node labelling from the shared feet: (nodes of polygon 0's feet, labels per step).

    Polygon 0's feet carry nodes 1, 2, 3 (0, 1, 2 here). Rolling over the shared edge (a, b)
    brings down antipode(rear) onto the new foot. Raises :class:`PlanFileError` when two
    consecutive polygons do not share exactly two feet.
    """
    nodes = np.array([0, 1, 2])
    labels = []
    for k in range(len(polygons) - 1):
        old = np.asarray(polygons[k].feet, dtype=float)
        new = np.asarray(polygons[k + 1].feet, dtype=float)
        match = _shared_feet(old, new)
        if match is None:
            raise PlanFileError("does not share exactly two feet with the previous polygon",
                                field=f"polygons[{k + 1}]")
        (i1, j1), (i2, j2) = match
        rear_i = 3 - i1 - i2
        new_j = 3 - j1 - j2
        a, b, rear = int(nodes[i1]), int(nodes[i2]), int(nodes[rear_i])
        front = int(ANTIPODE[rear])
        nxt = np.empty(3, dtype=int)
        nxt[j1], nxt[j2], nxt[new_j] = a, b, front
        side_rear = _side(old[i1], old[i2], old[rear_i])
        side_new = _side(old[i1], old[i2], new[new_j])
        if side_rear * side_new >= 0:
            log.warning("polygons[%d]: the new foot is not beyond the shared edge", k + 1)
        labels.append(StepLabels(a, b, rear, front, new[new_j].copy()))
        nodes = nxt
    return np.array([0, 1, 2]), labels


def _shared_feet(old: np.ndarray, new: np.ndarray) -> list[tuple[int, int]] | None:
    for tol in (0.0, 1e-9 * max(1.0, float(np.abs(old).max()))):
        d = np.abs(old[:, None, :] - new[None, :, :]).max(axis=2)
        pairs = [(int(i), int(j)) for i, j in zip(*np.nonzero(d <= tol), strict=True)]
        if len(pairs) == 2 and len({i for i, _ in pairs}) == 2 and len({j for _, j in pairs}) == 2:
            return pairs
    return None


def _side(p: np.ndarray, q: np.ndarray, x: np.ndarray) -> float:
    return float((q[0] - p[0]) * (x[1] - p[1]) - (q[1] - p[1]) * (x[0] - p[0]))


def _node_weights(polygons: list[SupportPolygon], params: LocomotionParams) -> np.ndarray:
    """The x_C weights of ``params``' mass model; refuses a plan without polygons."""
    if not polygons:
        raise PlanFileError("the plan holds no support polygons to simulate", field="polygons")
    return node_weights(params.mass_model, np.array(params.node_masses_kg),
                        np.array(params.member_masses_kg))
