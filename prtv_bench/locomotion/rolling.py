"""Quasi-static non-impact rolling of the octahedron along a support-polygon plan.

:func:`roll` dispatches on ``LocomotionParams.gait``: the default ``keyframe`` gait of
:mod:`.gait` (explicit poses under every limit, :func:`roll_keyframes`), or the first gait,
``shape_pull`` (:mod:`.shape_pull`), which pulls every member toward L̂ and checks the
limits afterwards; on the planner's polygons at L̂ = 2.5 m it stretches the roll-over
members to 1.5-1.8·L̂, so it is kept only to compare against. :func:`simulate_plan` rolls a
plan and checks every instant (:mod:`.checks`).
"""

from __future__ import annotations

import logging
import time

import numpy as np

from prtv_bench.errors import PlanFileError, SimulationError
from prtv_bench.locomotion.checks import LocomotionResult, evaluate
from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.locomotion.steps import _node_weights, step_labels
from prtv_bench.locomotion.trajectory import (
    Trajectory,
)
from prtv_bench.locomotion.truss import (
    MEMBERS,
)
from prtv_bench.plan import Plan, SupportPolygon
from prtv_bench.workspace.model import Workspace
from prtv_bench.workspace.schema import MAX_COORD_M

log = logging.getLogger(__name__)

#: the smallest nominal length (m) simulate_plan rolls: the gait's instants, limits and
#: tolerances are ratios of L̂, and at sizes like 1e-320 m (a hostile plan file) they
#: underflow; no truss the limits describe comes near it (members of at least 0.1 m)
MIN_NOMINAL_LENGTH_M = 1e-6


def roll(polygons: list[SupportPolygon], params: LocomotionParams) -> Trajectory:
    """Simulate the rolling along ``polygons`` with the gait ``params.gait``."""
    if params.gait == "shape_pull":
        from prtv_bench.locomotion.shape_pull import roll_shape_pull

        return roll_shape_pull(polygons, params)
    return roll_keyframes(polygons, params)


def roll_keyframes(polygons: list[SupportPolygon], params: LocomotionParams) -> Trajectory:
    """The keyframe gait of :mod:`.gait`, paced so the fastest member runs at
    ``pace_fraction``·v_max between any two instants."""
    from prtv_bench.locomotion.gait import KeyframeGait

    p = params
    weights = _node_weights(polygons, p)
    nodes0, labels = step_labels(polygons)
    out = KeyframeGait(list(polygons), p, weights, labels).run(nodes0)
    retried = _retry_deeper(out, polygons, p, weights, labels, nodes0)
    if retried is not None:
        out = retried
    poses = np.concatenate(out.poses)
    if not np.isfinite(poses).all():
        raise SimulationError("non-finite pose in the keyframe gait")
    vec = poses[:, MEMBERS[:, 1]] - poses[:, MEMBERS[:, 0]]
    lengths = np.sqrt(np.einsum("tij,tij->ti", vec, vec))
    change = np.abs(np.diff(lengths, axis=0)).max(axis=1) if len(poses) > 1 else np.zeros(0)
    dt = np.maximum(change / (p.pace_fraction * p.max_member_speed_m_s), 1e-9)
    times = np.concatenate([[0.0], np.cumsum(dt)])
    if not (np.isfinite(lengths).all() and np.isfinite(times).all()):
        raise SimulationError("member lengths or times overflow (coordinates too large)")
    counts = np.array(out.counts, dtype=np.int64)       # the blocks' values, per instant
    manip = np.concatenate(out.manip)
    return Trajectory(
        time_s=times, poses=poses, phase=np.repeat(np.array(out.phase, dtype=np.int8), counts),
        step=np.repeat(np.array(out.step, dtype=np.int32), counts),
        ground=out.ground_mask(),
        support_length_m=np.repeat(np.array(out.support, dtype=float), counts),
        target_length_m=np.repeat(np.array(out.target, dtype=float), counts),
        weights=weights, landings=len(labels), landing_errors_m=np.zeros(len(labels)),
        infeasible_steps=out.infeasible_steps,
        manipulability=manip if len(manip) == len(poses) else None,
        gait_stats={"keyframes_solved": out.keyframes_solved,
                    "keyframes_reused": out.keyframes_reused, "repairs": out.repairs,
                    "direct_lifts": out.direct, "arched_moves": out.arches,
                    "liftoffs_replaced": out.liftoffs_replaced,
                    "deeper_margin_roll": int(retried is not None),
                    "unguarded_keyframes": len(out.unguarded_steps)})


def _retry_deeper(out, polygons: list[SupportPolygon], p: LocomotionParams, weights,
                  labels, nodes0):
    """The roll of the whole plan at x_C margins of at least ``retry_margin_ratio``, when
    ``out`` failed at 1 to ``retry_max_steps`` steps and that roll fails at fewer; else
    None.

    Why the whole plan: the poses of a step are first guesses for the later ones, so one
    step cannot be rolled again alone without changing all that follow. Why it helps: the
    gait's poses are chosen step after step from carried-over solutions, and a step whose
    moves run into a limit under one chain of poses often rolls under another; the deeper
    margins (0.09, the earlier default) give that other chain. PRT-V on workspace 1,
    condition 3 seed 1 fails at two steps with 0.0816 and rolls with 0.09.
    """
    from prtv_bench.locomotion.gait import KeyframeGait

    failed = {item["step"] for item in out.infeasible_steps}
    deeper = {"touchdown_margin_ratio": max(p.touchdown_margin_ratio, p.retry_margin_ratio),
              "liftoff_margin_ratio": max(p.liftoff_margin_ratio, p.retry_margin_ratio)}
    if (not failed or len(failed) > p.retry_max_steps
            or deeper == {name: getattr(p, name) for name in deeper}):
        return None     # nothing failed, too much failed, or the same roll again
    q = p.model_copy(update=deeper)
    again = KeyframeGait(list(polygons), q, weights, labels).run(nodes0)
    if len({item["step"] for item in again.infeasible_steps}) < len(failed):
        return again
    return None


#: a support polygon's edges over its nominal length, at the most, for a roll: the
#: planners' polygons are 0.71-1.49 L̂ (every plan of the Table I study, paper rules
#: included; 0.81-1.33 over the hard corpus); far outside, the nominal length does not
#: describe the polygon and the gait would roll it at the wrong size (0.3 m for a
#: 1.6-1.9 m triangle was reported locomotion-feasible)
EDGE_RATIO_LIMITS = (1.0 / 3.0, 3.0)


#: the largest foot coordinate (m, either axis) a roll takes: 1000 times the largest
#: coordinate of a workspace (``workspace.schema.MAX_COORD_M``), so no plan of a valid world
#: comes near it, and still far from where squared member lengths overflow; feet near 1e300
#: rolled for a while, printed a dozen numpy overflow warnings and only then ended in a
#: numerical breakdown
MAX_COORDINATE_M = 1000 * MAX_COORD_M


def _check_coordinates(polygon: SupportPolygon, k: int) -> None:
    feet = np.asarray(polygon.feet, dtype=float)
    if not np.isfinite(feet).all():
        raise PlanFileError("coordinates must be finite", field=f"polygons[{k}].feet")
    if not (np.abs(feet) <= MAX_COORDINATE_M).all():
        raise PlanFileError(f"coordinates beyond {MAX_COORDINATE_M:g} m cannot be rolled",
                            field=f"polygons[{k}].feet")


def _polygons_to_check(polygons) -> range:
    """The polygons simulate_plan checks one by one (in order, so a plan with several bad
    polygons is told about the first): from the first that one numpy pass over all of them
    finds failing a check, else none. The pass applies the same tests to the same floats
    (0.24 against 9.5 ms one polygon at a time, on a 547-polygon plan, before its roll)."""
    try:
        feet = np.array([p.feet for p in polygons], dtype=float)
        length = np.array([p.nominal_length_m for p in polygons], dtype=float)
    except (TypeError, ValueError):
        return range(len(polygons))      # feet of other shapes: one at a time, as before
    if feet.ndim != 3 or feet.shape[1:] != (3, 2):
        return range(len(polygons))
    with np.errstate(all="ignore"):
        edges = np.linalg.norm(feet - np.roll(feet, 1, axis=1), axis=2) / length[:, None]
        low, high = EDGE_RATIO_LIMITS
        measured = np.isfinite(edges).all(axis=1) & (edges.min(axis=1) > 0)
        bad = (~(length >= MIN_NOMINAL_LENGTH_M) | ~np.isfinite(feet).all(axis=(1, 2))
               | ~(np.abs(feet) <= MAX_COORDINATE_M).all(axis=(1, 2))
               | (measured & ((edges.max(axis=1) > high) | (edges.min(axis=1) < low))))
    first = np.flatnonzero(bad)
    return range(int(first[0]) if len(first) else len(polygons), len(polygons))


def _check_size_describes(polygon: SupportPolygon, k: int) -> None:
    feet = np.asarray(polygon.feet, dtype=float)
    length = polygon.nominal_length_m
    with np.errstate(all="ignore"):
        edges = np.linalg.norm(feet - np.roll(feet, 1, axis=0), axis=1) / length
    low, high = EDGE_RATIO_LIMITS
    if np.isfinite(edges).all() and edges.min() > 0 \
            and (edges.max() > high or edges.min() < low):
        raise PlanFileError(f"{length:.6g} m, but the polygon's edges are "
                            f"{edges.min() * length:.6g}-{edges.max() * length:.6g} m (more "
                            f"than {high:g}x apart from it): the roll would be at the wrong "
                            "size", field=f"polygons[{k}].nominal_length")


def simulate_plan(plan: Plan, params: LocomotionParams | None = None,
                  workspace: Workspace | None = None, record_every: int = 1) -> LocomotionResult:
    """Roll the octahedron along ``plan.polygons`` and check every instant.

    ``workspace`` defaults to the one in ``plan.workspace_spec`` (obstacle constraint).
    ``record_every`` thins the stored time series (plots, animation); the constraints are
    checked at every instant regardless, so a batch runner that only needs
    :meth:`LocomotionResult.report` or :meth:`LocomotionResult.row` can pass e.g. 50 to keep
    the result small (a 500-polygon plan has ~40 000 instants).

    Raises :class:`PlanFileError` (an InputError) for a plan that cannot be simulated (no
    polygons, consecutive polygons not sharing two feet, a foot beyond
    :data:`MAX_COORDINATE_M`, a nominal length below ``MIN_NOMINAL_LENGTH_M`` or outside
    :data:`EDGE_RATIO_LIMITS` of its edges), the
    loader's WorkspaceError for a bad ``workspace_spec`` and :class:`SimulationError` when
    the simulation breaks down numerically. An infeasible plan is not an error: see
    ``result.feasible``.
    """
    params = params or LocomotionParams()
    if record_every < 1:
        raise ValueError("record_every must be >= 1")
    for k in _polygons_to_check(plan.polygons):
        polygon = plan.polygons[k]
        if not polygon.nominal_length_m >= MIN_NOMINAL_LENGTH_M:
            raise PlanFileError(
                f"{polygon.nominal_length_m:g} m is below {MIN_NOMINAL_LENGTH_M:g} m, the "
                "smallest size the simulation rolls (it works in units of L̂)",
                field=f"polygons[{k}].nominal_length")
        _check_coordinates(polygon, k)
        _check_size_describes(polygon, k)
    if workspace is None:
        workspace = workspace_of(plan)
    started = time.perf_counter()
    try:
        traj = roll(list(plan.polygons), params)
        rolled = time.perf_counter()
        result = evaluate(traj, params, list(plan.polygons), workspace,
                          record_every=record_every)
    except (OverflowError, FloatingPointError, ZeroDivisionError,
            np.linalg.LinAlgError) as err:
        raise SimulationError(f"numerical breakdown ({type(err).__name__}: {err})") from None
    done = time.perf_counter()
    result.metrics["simulation_time_s"] = done - started
    result.metrics["check_time_s"] = done - rolled
    log.info("simulated %d polygons (%d instants) in %.2f s: %s", len(plan.polygons),
             len(traj.time_s), done - started,
             "feasible" if result.feasible else
             ", ".join(f"{k} {v}" for k, v in result.violations.items() if v))
    return result


def workspace_of(plan: Plan, source: str = "plan") -> Workspace | None:
    """The Workspace of ``plan.workspace_spec`` (None when the plan has no spec).

    Built by :func:`prtv_bench.workspace.loader.workspace_from_spec`; a bad spec raises its
    WorkspaceError (an InputError) naming ``source`` and ``workspace_spec.<field>``.
    """
    from prtv_bench.workspace.loader import workspace_from_spec

    spec = plan.workspace_spec
    if not spec:
        return None
    return workspace_from_spec(spec, source=source, condition=plan.condition,
                               default_name=plan.workspace or None,
                               field_prefix="workspace_spec")
