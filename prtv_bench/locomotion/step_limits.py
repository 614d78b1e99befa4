"""What the gait can roll: the size-change limits the planner derives from the robot's limits.

A plan step from a polygon of nominal length L̂ to one of r·L̂ can be rolled only when the
keyframe gait (:mod:`.gait`) finds admissible poses for it. :func:`derive_step_limits`
measures that on canonical steps, in units of L̂ (every limit except the member length
scales with L̂, so one normalised measurement serves every size):

- for each ratio r of a grid it rolls three-step strips 1 → r → r² → r³ five ways: new feet
  on the apex, moved sideways by the distortion margin, and on the inner corner of the
  region the planner distorts into with ``executable_steps`` (never outward, at most
  ``max_inward`` toward the edge), to alternating sides and always to the same side;
- a ratio is *rollable* when all three roll with no violation; ``shrink_ratio`` and
  ``growth_ratio`` are the smallest and largest rollable ratios next to 1;
- ``stretch`` is the longest member the gait needed, over L̂, for each rollable ratio: the
  step from L̂ to r·L̂ needs members of stretch(r)·L̂, so the member-length limit
  L_max (tightened by ``keyframe_margin_fraction`` like every keyframe bound) caps the
  growth at size L̂ (:meth:`StepLimits.max_ratio`) and caps the nominal length itself at
  L_max / stretch(1) (:attr:`StepLimits.max_nominal_length_m`).

Deriving takes about two minutes, so the limits of the default robot are kept in
:data:`DEFAULT_TABLE` (``python -m prtv_bench.locomotion.step_limits`` prints it again);
other limits are derived on first use and cached for the process. A slow test checks that
the table asks no more than a fresh derivation allows: every ratio of its band rolls, with
members no longer than it says. The table was derived with the gait of commit 720ac39; the
later gait (x_C margins 0.0816, solved hover poses, lift heights chosen per step) rolls a
little more (shrink steps to ×0.85, 1.36·L̂ for a steady step against 1.38), and the table
was kept: the planner's band stays inside what the gait rolls, and every plan stays the
same until the table is regenerated on purpose.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from prtv_bench.locomotion.params import LocomotionParams

#: Ratios tried, each side of 1 (the paper's band is (0.75, 1.25)).
GRID = (0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25)
#: Reserve on every measured stretch (see StepLimits.reserve_fraction).
RESERVE_FRACTION = 0.05
#: The planner's default distortion margin and inward limit (fractions of L̂).
DISTORTION_RATIO = 0.12
INWARD_RATIO = 0.03


@dataclass(frozen=True)
class StepLimits:
    """Size-change limits of the gait, for the planner (see the module docstring)."""

    shrink_ratio: float
    growth_ratio: float
    stretch: tuple[tuple[float, float], ...]  # (r, longest member / L̂) for rollable r
    max_member_m: float                       # L_max tightened by the keyframe margin
    #: the canonical strips do not cover every shape the planner's distortions leave
    #: behind: every stretch is taken this much larger (with 0, 5 of 24 PRT-V plans of
    #: workspace 1 missed a node angle at lift-offs at L̂_max; see docs/locomotion.md)
    reserve_fraction: float = RESERVE_FRACTION

    @property
    def max_nominal_length_m(self) -> float:
        """The largest L̂ from which both a steady step and a shrink step by
        ``shrink_ratio`` fit the member limit (a truss at L̂_max must still be able to
        shrink before a bottleneck)."""
        return self.max_member_m / ((1.0 + self.reserve_fraction)
                                    * max(self.stretch_at(1.0), self.stretch_at(self.shrink_ratio)))

    def stretch_at(self, ratio: float) -> float:
        rs, ms = zip(*self.stretch, strict=True)
        return float(np.interp(ratio, rs, ms))

    def max_ratio(self, nominal_length_m: float) -> float:
        """The largest growth ratio a step from ``nominal_length_m`` may take: at most
        ``growth_ratio`` and no more than the member limit allows
        (stretch(r)·L̂ ≤ max_member_m); 1 when even a steady step does not fit."""
        return self._limit(nominal_length_m, [r for r, _ in self.stretch if r >= 1.0])

    def min_ratio(self, nominal_length_m: float) -> float:
        """The smallest shrink ratio a step from ``nominal_length_m`` may take (at least
        ``shrink_ratio``; shrinking stretches the rear members, so the member limit caps
        it too); 1 when even a steady step does not fit."""
        return self._limit(nominal_length_m,
                           sorted((r for r, _ in self.stretch if r <= 1.0), reverse=True))

    def _limit(self, nominal_length_m: float, ratios: list[float]) -> float:
        """Walk ``ratios`` away from 1 while stretch(r)·L̂ fits; interpolate the crossing."""
        need = self.max_member_m / ((1.0 + self.reserve_fraction) * max(nominal_length_m, 1e-12))
        best = 1.0
        for r in ratios:
            m = self.stretch_at(r)
            if m <= need:
                best = r
                continue
            m0 = self.stretch_at(best)
            if m0 <= need < m and best != r:
                best = best + (r - best) * (need - m0) / (m - m0)
            break
        return best

    def to_dict(self) -> dict:
        return {"shrink_ratio": self.shrink_ratio, "growth_ratio": self.growth_ratio,
                "stretch": [list(p) for p in self.stretch], "max_member_m": self.max_member_m,
                "max_nominal_length_m": self.max_nominal_length_m}


def _test_steps(ratio: float, distortion: float, inward: float) -> list[list]:
    """Canonical size changes by ``ratio``: three-step strips 1 → r → r² → r³ built by the
    planner's apex rule (each new foot on the edge whose apex advances most), with the new
    feet on the apex, moved sideways by the distortion margin, and on the inner corner of
    the executable distortion region, to alternating sides and always to the same side."""
    from prtv_bench.locomotion.synthetic import equilateral
    from prtv_bench.plan import SupportPolygon

    d = distortion
    i = min(inward, distortion)
    corner = math.sqrt(d * d - i * i)
    strips = []
    # (sideways, inward, alternate sides): the same side every step makes the elongated
    # triangles a run of one-sided distortions leaves behind
    for side, depth, alternate in ((0.0, 0.0, True), (d, 0.0, True), (corner, i, True),
                                   (d, 0.0, False), (corner, i, False)):
        feet = equilateral((0.0, 0.0), 1.0)
        polygons = [SupportPolygon(feet, 1.0)]
        entry = None
        length = 1.0
        for k in range(3):
            length *= ratio
            best = None
            for e in ((0, 1), (1, 2), (2, 0)):
                if entry is not None and set(e) == entry:
                    continue
                p1, p2 = feet[e[0]], feet[e[1]]
                third = feet[3 - e[0] - e[1]]
                mid = 0.5 * (p1 + p2)
                u = (p2 - p1) / np.linalg.norm(p2 - p1)
                n = np.array([-u[1], u[0]])
                if (mid - third) @ n < 0:
                    n = -n
                half = 0.5 * float(np.linalg.norm(p2 - p1))
                apex = mid + math.sqrt(max(length ** 2 - half ** 2, 0.0)) * n
                if best is None or apex[0] > best[0][0]:
                    best = (apex, e, u, n)
            apex, e, u, n = best
            sign = 1.0 if (k % 2 == 0 or not alternate) else -1.0
            foot = apex + length * (sign * side * u - depth * n)
            feet = np.array([feet[e[0]], feet[e[1]], foot])
            entry = {0, 1}
            polygons.append(SupportPolygon(feet, float(length)))
        strips.append(polygons)
    return strips


def derive_step_limits(params: LocomotionParams | None = None,
                       distortion_ratio: float = DISTORTION_RATIO,
                       inward_ratio: float = INWARD_RATIO) -> StepLimits:
    """Measure the limits on canonical steps (a few seconds; see :func:`step_limits`)."""

    p = params or LocomotionParams()
    rollable: dict[float, float] = {}
    for ratio in GRID:
        steps = _test_steps(ratio, distortion_ratio, inward_ratio)
        hi = _STRETCH_RANGE[1]
        if not _rolls(steps, p, hi):
            continue
        lo = _STRETCH_RANGE[0]
        while hi - lo > _STRETCH_TOL:   # bisection on the member limit, in units of L̂
            mid = 0.5 * (lo + hi)
            if _rolls(steps, p, mid):
                hi = mid
            else:
                lo = mid
        rollable[ratio] = hi
    if 1.0 not in rollable:
        raise ValueError("the gait cannot roll even a steady step with these limits")
    shrink = 1.0
    for r in sorted((r for r in GRID if r < 1.0), reverse=True):
        if r not in rollable:
            break
        shrink = r
    growth = 1.0
    for r in sorted(r for r in GRID if r > 1.0):
        if r not in rollable:
            break
        growth = r
    stretch = tuple((r, round(m, 4)) for r, m in sorted(rollable.items())
                    if shrink <= r <= growth)
    # a larger change never needs less: keep stretch monotone away from r = 1
    stretch = _monotone(stretch)
    return StepLimits(shrink, growth, stretch,
                      p.max_member_length_m * (1.0 - p.keyframe_margin_fraction))


#: Member limits (units of L̂) searched by the bisection, and its resolution.
_STRETCH_RANGE = (1.1, 2.3)
_STRETCH_TOL = 0.02


def _rolls(steps: list[list], params: LocomotionParams, stretch: float) -> bool:
    """True when every step rolls with the member limit at ``stretch``·L̂ (L̂ = 1 before
    the step), the tightening of the keyframe margin included."""
    from prtv_bench.locomotion.checks import evaluate
    from prtv_bench.locomotion.rolling import roll

    trial = params.replace(gait="keyframe", max_member_length_m=stretch / (
        1.0 - params.keyframe_margin_fraction))
    for polygons in steps:
        if not evaluate(roll(polygons, trial), trial, polygons).feasible:
            return False
    return True


def _monotone(stretch):
    out = dict(stretch)
    below = sorted(r for r in out if r < 1.0)
    above = sorted(r for r in out if r > 1.0)
    for seq in (list(reversed(below)), above):
        prev = out.get(1.0, 0.0)
        for r in seq:
            out[r] = max(out[r], prev)
            prev = out[r]
    return tuple(sorted(out.items()))


#: :func:`derive_step_limits` of the default LocomotionParams (regenerate with
#: ``python -m prtv_bench.locomotion.step_limits``).
DEFAULT_TABLE = StepLimits(
    shrink_ratio=0.9, growth_ratio=1.15,
    stretch=((0.9, 1.3812), (0.95, 1.3812), (1.0, 1.3812), (1.05, 1.4937), (1.1, 1.7937),
             (1.15, 2.2625)),
    max_member_m=3.43)


@functools.lru_cache(maxsize=16)
def step_limits(params: LocomotionParams | None = None,
                distortion_ratio: float = DISTORTION_RATIO,
                inward_ratio: float = INWARD_RATIO) -> StepLimits:
    """The limits for ``params`` and the planner's distortion region: the shipped table for
    the defaults, else derived (once per process and parameter set)."""
    p = params or LocomotionParams()
    if (p == LocomotionParams() and distortion_ratio == DISTORTION_RATIO
            and inward_ratio == INWARD_RATIO and DEFAULT_TABLE is not None):
        return DEFAULT_TABLE
    return derive_step_limits(p, distortion_ratio, inward_ratio)


if __name__ == "__main__":  # pragma: no cover - regenerates DEFAULT_TABLE
    import time

    t0 = time.perf_counter()
    limits = derive_step_limits()
    print(f"# derived in {time.perf_counter() - t0:.1f} s")
    print(repr(limits))
