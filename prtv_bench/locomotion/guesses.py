"""The edge frame the keyframe gait keeps its templates in (:mod:`.gait`), the templates
themselves, the shape key that says which steps share a template, and the first guesses
keyframes are solved from."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from prtv_bench.locomotion.truss import ANTIPODE, N_NODES


@dataclass
class EdgeFrame:
    """The frame of a shared edge: origin at its midpoint, u along a→b, n toward the new
    foot, lengths divided by ``scale``."""

    origin: np.ndarray
    u: np.ndarray
    n: np.ndarray
    scale: float

    def __post_init__(self):
        # the maps as one affine 3×3 each (two numpy calls per transform, not seven: they
        # run for every keyframe and template)
        self._offset = np.array([self.origin[0], self.origin[1], 0.0])
        self._to_local = np.array([[self.u[0], self.n[0], 0.0], [self.u[1], self.n[1], 0.0],
                                   [0.0, 0.0, 1.0]]) / self.scale
        self._to_world = np.array([[self.u[0], self.u[1], 0.0], [self.n[0], self.n[1], 0.0],
                                   [0.0, 0.0, 1.0]]) * self.scale

    @classmethod
    def of_edge(cls, pa: np.ndarray, pb: np.ndarray, toward: np.ndarray,
                scale: float) -> EdgeFrame:
        u = (pb - pa) / max(float(np.linalg.norm(pb - pa)), 1e-300)
        n = np.array([-u[1], u[0]])
        mid = 0.5 * (pa + pb)
        if (toward - mid) @ n < 0:
            n = -n
        return cls(mid, u, n, float(scale))

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """(k, 3) world points in the frame: (along u, along n, height), over the scale."""
        return (np.asarray(points, dtype=float) - self._offset) @ self._to_local

    def to_world(self, local: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`to_local`."""
        return np.asarray(local, dtype=float) @ self._to_world + self._offset


def balanced_guess(pose: np.ndarray, free: tuple[int, int], weights: np.ndarray,
                   com_target: np.ndarray, spread: np.ndarray, height: float) -> np.ndarray:
    """Positions of the two free nodes that put x_C exactly on ``com_target``: their
    weighted midpoint is solved from eq. (2), and they sit ±``spread`` about it at
    ``height``."""
    i, j = free
    others = [n for n in range(N_NODES) if n not in free]
    rest = weights[others] @ pose[others, :2]
    wi, wj = weights[i], weights[j]
    mid = (com_target - rest - wi * spread - wj * (-spread)) / (wi + wj)
    out = np.zeros((2, 3))
    out[0, :2], out[1, :2] = mid + spread, mid - spread
    out[:, 2] = height
    return out


def compact_stand_guess(feet: np.ndarray, ground: list[int], shrink: float = 0.45,
                        height: float = 0.6, scale: float = 1.0) -> dict[int, np.ndarray]:
    """Top-node guesses over a support triangle: each antipode above the point reflection of
    its foot through the centroid scaled by ``shrink``, at ``height``·scale."""
    feet = np.asarray(feet, dtype=float)
    centre = feet.mean(axis=0)
    out = {}
    for foot, node in zip(feet, ground, strict=True):
        xy = centre + shrink * (centre - foot)
        out[int(ANTIPODE[node])] = np.array([xy[0], xy[1], height * scale])
    return out


#: resolution of the shape key, in units of L̂
_SHAPE_STEP = 0.02


def shape_key(frame: EdgeFrame, rear_and_foot: np.ndarray, pa: np.ndarray, l_old: float,
               l_new: float) -> tuple:
    """Quantised step geometry in the edge frame: rear foot, new foot, edge half-length and
    the two sizes (all over the frame's scale)."""
    pts = np.column_stack([rear_and_foot, np.zeros(2)])
    local = frame.to_local(pts)[:, :2].ravel()
    half = float(np.linalg.norm(pa - frame.origin)) / frame.scale
    values = np.append(local, [half, l_old / frame.scale, l_new / frame.scale])
    return tuple(np.round(values / _SHAPE_STEP).astype(int).tolist())


class Templates:
    """Solved keyframes kept in the frame of their shared edge, first guesses for later
    keyframes: the last solution of each kind (``touchdown``, ``liftoff``) and the
    solutions by step shape (:func:`shape_key`). ``weights`` are the x_C weights."""

    def __init__(self, weights: np.ndarray):
        self.w = weights
        self.templates: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.shapes: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def last(self, key: str, frame: EdgeFrame, base: np.ndarray,
             free: list[int]) -> list[np.ndarray]:
        """The last solution of ``key``, placed in this step's ``frame`` (see place)."""
        return self.place(self.templates.get(key), frame, base, free)

    def same_shape(self, key: str, shape: tuple, frame: EdgeFrame, base: np.ndarray,
                   free: list[int]) -> list[np.ndarray]:
        """A pose solved earlier in this plan for a step of the same shape."""
        return self.place(self.shapes.get((key, shape)), frame, base, free)[:1]

    def guesses(self, key: str, shape: tuple, frame: EdgeFrame, base: np.ndarray,
                free: list[int], fallback: Callable[[], np.ndarray]) -> LazyGuesses:
        """The first guesses of a keyframe of kind ``key``: the pose kept for steps of
        ``shape``, then (built only when that one is not taken) the last solution of the
        kind and ``fallback()``."""
        return LazyGuesses(self.same_shape(key, shape, frame, base, free),
                           lambda: self.last(key, frame, base, free) + [fallback()])

    def place(self, kept, frame: EdgeFrame, base: np.ndarray,
              free: list[int]) -> list[np.ndarray]:
        """A kept solution in ``frame``: shifted so that x_C sits where it sat in the
        solution's own frame (so its distance to the shared edge, the binding stability
        margin, carries over), and as it is."""
        if kept is None:
            return []
        local, com_local = kept
        guess = frame.to_world(local)
        pose = base.copy()
        pose[free] = guess
        target = frame.to_world(np.array([[com_local[0], com_local[1], 0.0]]))[0, :2]
        shift = (target - self.w @ pose[:, :2]) / max(float(self.w[free].sum()), 1e-12)
        moved = guess.copy()
        moved[:, :2] += shift
        return [moved, guess]

    def keep(self, key: str, frame: EdgeFrame, pose: np.ndarray, free: list[int],
             shape: tuple | None = None) -> None:
        """Keep ``pose``'s free nodes (and x_C) as the last solution of ``key`` and, with
        ``shape``, as the solution for steps of that shape."""
        com = self.w @ pose[:, :2]
        com_local = frame.to_local(np.array([[com[0], com[1], 0.0]]))[0, :2]
        self.templates[key] = (frame.to_local(pose[free]), com_local)
        if shape is not None:
            self.shapes[(key, shape)] = self.templates[key]


@dataclass
class LazyGuesses:
    """The first guesses of a keyframe in two groups: ``first`` (the pose kept for a step
    of the same shape, when there is one) and ``rest()``, built only when no pose of
    ``first`` is taken as it is. Most keyframes take the first guess (PRT on workspace 1,
    condition 0: 1,118 of 1,217 template checks), and placing the other templates and the
    balanced guess was about a tenth of the time of rolling such a plan; a keyframe sees
    the same guesses in the same order either way, so it gets the same pose."""

    first: list[np.ndarray]
    rest: Callable[[], list[np.ndarray]]


def guess_groups(guesses: LazyGuesses | list[np.ndarray]) -> Iterator[list[np.ndarray]]:
    """The groups of ``guesses`` in order, each built when it is asked for (a plain list is
    one group)."""
    if isinstance(guesses, LazyGuesses):
        yield guesses.first
        yield guesses.rest()
    else:
        yield guesses


def placed(base: np.ndarray, free: list[int], guess: np.ndarray) -> np.ndarray:
    """``base`` with the free nodes at ``guess``."""
    pose = base.copy()
    pose[free] = guess
    return pose


def cross2(u: np.ndarray, v: np.ndarray) -> float:
    """The z component of u × v for 2-vectors."""
    return float(u[0] * v[1] - u[1] * v[0])


def foot_index(feet: np.ndarray, xy: np.ndarray) -> int:
    """The row of ``feet`` (n, 2) nearest to ``xy`` (L1)."""
    return int(np.argmin(np.abs(feet - xy).sum(axis=1)))
