"""OMPL peers: OMPL's sampling-based planners plan the centre of a disk robot in the same
workspace, with the same seeds and time limits, and fill the same result columns.

Optional: needs the ``ompl`` package (``pip install 'prtv-bench[ompl]'``). Without it
:func:`register_ompl_planners` logs why and registers nothing, and :func:`plan_ompl` raises
:class:`~prtv_bench.errors.ConfigError` with the install hint.

=====================  ===============  ====================================================
name                   OMPL class       seeded run bit-reproducible
=====================  ===============  ====================================================
``ompl-rrtconnect``    RRTConnect       yes
``ompl-rrt``           RRT              yes
``ompl-prm``           PRM              no: OMPL grows the roadmap in a second thread
``ompl-kpiece1``       KPIECE1          yes
``ompl-bkpiece1``      BKPIECE1         yes
``ompl-lbkpiece1``     LBKPIECE1        yes
``ompl-fmt``           FMT              yes
=====================  ===============  ====================================================

All of them stop at the first exact solution (none is an anytime optimiser).

The problem
-----------
The robot is a disk of radius ``r`` (:class:`OmplParams` ``disk_radius_m``). By default ``r``
is what the smallest support polygon PRT-V may use needs: the circumradius of an equilateral
triangle of edge L̂_min plus its clearance margin, ``r = L̂_min/√3 + clearance·L̂_min``
(:func:`disk_radius_for`; with the defaults L̂_min = 0.2 m and clearance 0.1·L̂,
``r = 0.1355 m``). The disk around a triangle's circumcentre covers the triangle grown by
the margin, so this disk is never smaller than that footprint. To size it from a PRT-V run
instead, pass ``disk_radius_for(row["min_nominal_length"], clearance_margin_ratio)``.

State space: R², bounds = workspace bounds shrunk by ``r`` (the disk stays inside them).
A state is valid when its centre is inside those bounds and
``Workspace.distance_to_obstacles(centre) > r + δ/2``, δ = ``check_resolution_m``.
Motions are checked by OMPL's discrete motion validator at spacing ≤ δ (state validity
checking resolution δ / maximum extent). Because the distance to the obstacles is
1-Lipschitz, every point of a checked motion lies within δ/2 of a checked state and so at
more than ``r`` from every obstacle: the continuous motion is collision-free, not just its
samples (at the price of δ/2 extra clearance; δ = 0.05 m by default). The returned path is
checked again, vectorised, at spacing δ/4 (``min_clearance_m`` of the plan).

Results
-------
``steps`` is the number of waypoints of the returned path; ``path_length_m`` the length of
the polyline through them. By default the planner's path is simplified by
:func:`shortcut_path`: candidate points every 0.5 m along it, and from each kept point a
straight, checked motion to the farthest candidate it reaches (deterministic, vectorised,
15-40 ms on the paper's worlds). OMPL's own ``simplifyMax`` (``simplify: ompl``) gives
paths 0-3 % shorter there but costs 0.2-0.3 s, ten times RRT-Connect's solve, through the
per-state Python checker; ``simplify: none`` keeps the raw path.

``tree_size`` is the number of states in the planner's tree or roadmap, ``iterations`` the
number of state-validity checks (OMPL has no common iteration counter). Nominal lengths,
stopovers, resets and backtracks do not apply (0 / null), nor does the truss locomotion
simulation: a disk-robot plan has waypoints, not support polygons. ``plan_time_s`` is the wall
time of the whole call (building the problem, solving, simplifying), the same span PRT-V's
``plan_time_s`` covers. The time limit goes to ``solve()``; without one, ``max_time_s``.

Reproducibility
---------------
OMPL has one process-global seed generator: every ``ompl::RNG`` created draws its seed from
it, and ``RNG.setSeed`` is meant to be called before the first one exists. A joblib worker
plans many runs in one process, so a seed set once at start-up would make run k depend on
all runs before it. What OMPL 2.0's ``RNG.setSeed`` does when generation has already begun
is log "Random number generation already started" and *still re-seed the generator*; only
RNGs that already exist keep their state. :func:`plan_ompl` therefore

1. derives the run's OMPL seed from the run's ``rng`` (one draw in [1, 2³¹-1), recorded in
   the plan as ``ompl_seed``),
2. calls ``RNG.setSeed(ompl_seed)`` (silencing that expected message), and
3. then creates every OMPL object of the run (space, setup, planner, samplers, simplifier)
   afresh, so that each RNG the run uses is seeded from that seed, in a fixed order.

Nothing OMPL survives between runs. A module lock serialises OMPL runs of one process, so
threads cannot interleave seed draws. The result: the same workspace, parameters and seed
give the identical path whatever ran before in the process, and the same path as in a fresh
process (tests/peers/test_ompl_planners.py checks both). Two limits: a run stopped by its
time limit depends on timing, and ``ompl-prm`` is not bit-reproducible because OMPL's PRM
grows its roadmap in a second thread while the first checks for a solution every
millisecond, so where it stops depends on scheduling (it is still seeded).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import logging
import math
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams
from prtv_bench.plan import FAILED, SOLVED, TIMEOUT, Plan
from prtv_bench.workspace import Workspace

log = logging.getLogger(__name__)

OMPL_PREFIX = "ompl-"
INSTALL_HINT = "pip install 'prtv-bench[ompl]'"
#: OMPL seeds must be positive; they are drawn from the run's generator in [1, 2**31 - 1).
_SEED_HIGH = 2**31 - 1
#: ``OmplParams.simplify``: greedy vectorised shortcutting, OMPL's simplifyMax, or none
SIMPLIFY_MODES = ("shortcut", "ompl", "none")
#: one OMPL run at a time per process: seeding + construction must not interleave
_OMPL_LOCK = threading.RLock()


@dataclass(frozen=True)
class OmplPlannerInfo:
    """One OMPL planner offered as a peer."""

    name: str
    ompl_class: str
    reproducible: bool
    has_range: bool
    description: str


OMPL_PLANNERS: dict[str, OmplPlannerInfo] = {
    info.name: info for info in (
        OmplPlannerInfo("ompl-rrtconnect", "RRTConnect", True, True,
                        "OMPL RRT-Connect (bidirectional RRT), disk robot"),
        OmplPlannerInfo("ompl-rrt", "RRT", True, True, "OMPL RRT, disk robot"),
        OmplPlannerInfo("ompl-prm", "PRM", False, False,
                        "OMPL PRM (multi-query roadmap; roadmap grown in a second thread)"),
        OmplPlannerInfo("ompl-kpiece1", "KPIECE1", True, True,
                        "OMPL KPIECE1 (projection-grid exploration), disk robot"),
        OmplPlannerInfo("ompl-bkpiece1", "BKPIECE1", True, True,
                        "OMPL bidirectional KPIECE1, disk robot"),
        OmplPlannerInfo("ompl-lbkpiece1", "LBKPIECE1", True, True,
                        "OMPL lazy bidirectional KPIECE1, disk robot"),
        OmplPlannerInfo("ompl-fmt", "FMT", True, False,
                        "OMPL FMT* (batch of 1000 samples; stops at its first solution)"),
    )
}


# ---------------------------------------------------------------------------- parameters
def disk_radius_for(nominal_length_m: float, clearance_margin_ratio: float) -> float:
    """Radius of the disk that covers the footprint of a support polygon of edge
    ``nominal_length_m``: circumradius L̂/√3 plus the clearance margin ratio·L̂."""
    return float(nominal_length_m) / math.sqrt(3.0) + float(clearance_margin_ratio) * float(
        nominal_length_m)


@dataclass(frozen=True)
class OmplParams:
    """Parameters of the OMPL peers (PlannerParams stays the paper's).

    - ``disk_radius_m``: radius of the disk robot; ``None`` = :func:`disk_radius_for` of the
      run's ``PlannerParams.min_nominal_length_m`` and ``clearance_margin_ratio``
      (0.1355 m with the defaults).
    - ``range_m``: maximum extension of one tree step (RRT, RRTConnect, KPIECE family);
      ``None`` = OMPL's default, 0.2 × the diagonal of the space.
    - ``check_resolution_m``: δ, spacing of the states checked along a motion; valid
      states keep δ/2 extra clearance, which makes every checked motion collision-free.
    - ``simplify``: ``shortcut`` (default; :func:`shortcut_path`, greedy, vectorised,
      deterministic, 15-40 ms), ``ompl`` (OMPL's ``simplifyMax``: vertex reduction and
      random shortcuts through the per-state Python checker, 0.2-0.3 s on the paper's
      worlds) or ``none`` (the raw planner path); ``true`` / ``false`` mean shortcut / none.
    - ``max_time_s``: time limit of ``solve()`` when the run has none (20 min, the
      paper's failure bound).
    """

    disk_radius_m: float | None = None
    range_m: float | None = None
    check_resolution_m: float = 0.05
    simplify: str = "shortcut"
    max_time_s: float = 1200.0

    def __post_init__(self) -> None:
        for name in ("disk_radius_m", "range_m"):
            value = getattr(self, name)
            if value is not None and not (_is_number(value) and math.isfinite(value)
                                          and value > 0):
                raise ConfigError(f"must be a positive number or null, got {value!r}",
                                  field=name)
        for name in ("check_resolution_m", "max_time_s"):
            value = getattr(self, name)
            if not (_is_number(value) and math.isfinite(value) and value > 0):
                raise ConfigError(f"must be a positive number, got {value!r}", field=name)
        if isinstance(self.simplify, bool):  # YAML true / false
            object.__setattr__(self, "simplify", "shortcut" if self.simplify else "none")
        if self.simplify not in SIMPLIFY_MODES:
            raise ConfigError(f"must be one of {', '.join(SIMPLIFY_MODES)} (or true / false), "
                              f"got {self.simplify!r}", field="simplify")

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def with_overrides(self, overrides: Mapping[str, Any] | None, *,
                       where: str = "ompl") -> OmplParams:
        """A copy with ``overrides`` applied; unknown names and bad values raise
        :class:`ConfigError` naming ``where.<name>``."""
        if not overrides:
            return self
        if not isinstance(overrides, Mapping):
            raise ConfigError("must be a mapping of OMPL parameter names to values",
                              field=where)
        known = set(self.names())
        changes: dict[str, Any] = {}
        for name, value in overrides.items():
            if name not in known:
                raise ConfigError(f"unknown OMPL parameter (known: {', '.join(sorted(known))})",
                                  field=f"{where}.{name}")
            if isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            changes[name] = value
        try:
            return dataclasses.replace(self, **changes)
        except ConfigError as err:
            raise ConfigError(err.reason, field=f"{where}.{err.field}") from None

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None, *,
                     where: str = "ompl") -> OmplParams:
        return cls().with_overrides(mapping, where=where)

    @classmethod
    def split_overrides(cls, overrides: Mapping[str, Any] | None
                        ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Split one planner's ``parameters`` mapping into (PlannerParams overrides,
        OmplParams overrides), so that a config or a sweep can set ``disk_radius_m`` beside
        ``min_nominal_length_m``."""
        own = set(cls.names())
        planner, ompl = {}, {}
        for name, value in (overrides or {}).items():
            (ompl if name in own else planner)[name] = value
        return planner, ompl

    def resolve_disk_radius(self, params: PlannerParams) -> float:
        if self.disk_radius_m is not None:
            return float(self.disk_radius_m)
        return disk_radius_for(params.min_nominal_length_m, params.clearance_margin_ratio)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


# ---------------------------------------------------------------------------- plan type
@dataclass
class OmplPlan(Plan):
    """A disk-robot plan: ``waypoints`` instead of support polygons.

    ``steps`` counts the waypoints and ``path_length_m`` measures the polyline through them,
    so the result columns mean the same thing as for PRT / PRT-V.
    """

    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    disk_radius_m: float = 0.0
    ompl_seed: int | None = None
    validity_checks: int = 0
    min_clearance_m: float | None = None

    @property
    def steps(self) -> int:
        return len(self.waypoints)

    @property
    def path_length_m(self) -> float:
        w = np.asarray(self.waypoints, dtype=float).reshape(-1, 2)
        if len(w) < 2:
            return 0.0
        return float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum())

    def to_dict(self) -> dict[str, Any]:
        out = super().to_dict()
        out["robot"] = {"model": "disk", "radius_m": float(self.disk_radius_m)}
        out["waypoints"] = np.asarray(self.waypoints, dtype=float).reshape(-1, 2).tolist()
        out["ompl_seed"] = self.ompl_seed
        out["validity_checks"] = int(self.validity_checks)
        out["min_clearance_m"] = (None if self.min_clearance_m is None
                                  else float(self.min_clearance_m))
        return out

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "plan") -> OmplPlan:
        base = Plan.from_dict(data, source=source)
        values = {f.name: getattr(base, f.name) for f in fields(Plan)}
        robot = data.get("robot") or {}
        waypoints = np.array(data.get("waypoints") or [], dtype=float).reshape(-1, 2)
        return cls(**values, waypoints=waypoints,
                   disk_radius_m=float(robot.get("radius_m", 0.0)),
                   ompl_seed=data.get("ompl_seed"),
                   validity_checks=int(data.get("validity_checks", 0)),
                   min_clearance_m=data.get("min_clearance_m"))


# ---------------------------------------------------------------------------- availability
def ompl_available() -> bool:
    """True when the ``ompl`` package can be imported (without importing it)."""
    try:
        return importlib.util.find_spec("ompl") is not None
    except (ImportError, ValueError):  # pragma: no cover - broken installs
        return False


def ompl_version() -> str | None:
    try:
        from importlib.metadata import PackageNotFoundError, version
        return version("ompl")
    except PackageNotFoundError:
        return None


def _import_ompl():
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as err:
        raise ConfigError(f"the OMPL peers need the optional 'ompl' package ({err}); install "
                          f"it with: {INSTALL_HINT}", field="planner") from None
    return ob, og, ou


def ompl_planner_info(name: str) -> OmplPlannerInfo:
    """The peer called ``name``; :class:`ConfigError` for an unknown ``ompl-*`` name."""
    try:
        return OMPL_PLANNERS[name]
    except KeyError:
        raise ConfigError(f"unknown OMPL planner {name!r} (known: {', '.join(OMPL_PLANNERS)})",
                          field="planner") from None


def check_ompl_planner(name: str) -> None:
    """Validate a configured planner name up front: known, and ompl importable."""
    ompl_planner_info(name)
    if not ompl_available():
        raise ConfigError(f"planner {name!r} needs the optional 'ompl' package; install it "
                          f"with: {INSTALL_HINT}", field="planner")


class OmplPlannerFunc:
    """A picklable ``func(workspace, params, rng, *, seed, time_limit_s)`` for one peer,
    as :func:`prtv_bench.planners.register_planner` expects (joblib workers unpickle it)."""

    def __init__(self, planner_name: str, ompl_params: OmplParams | None = None):
        ompl_planner_info(planner_name)
        self.planner_name = planner_name
        self.ompl_params = ompl_params

    def __call__(self, workspace: Workspace, params: PlannerParams, rng: np.random.Generator,
                 *, seed: int | None = None, time_limit_s: float | None = None) -> Plan:
        return plan_ompl(workspace, self.planner_name, params, rng, seed=seed,
                         time_limit_s=time_limit_s, ompl_params=self.ompl_params)

    def __repr__(self) -> str:
        return f"OmplPlannerFunc({self.planner_name!r}, {self.ompl_params!r})"


def register_ompl_planners(ompl_params: OmplParams | None = None) -> list[str]:
    """Register every ``ompl-*`` peer with :func:`prtv_bench.planners.register_planner`.

    Returns the names registered; without the ``ompl`` package it registers nothing and
    logs a warning with the install hint. Safe to call more than once, in any process.
    """
    if not ompl_available():
        log.warning("OMPL peers (%s) are not available: the 'ompl' package is not installed; "
                    "install it with: %s", ", ".join(OMPL_PLANNERS), INSTALL_HINT)
        return []
    from prtv_bench.planners import register_planner  # local: planners imports us lazily

    for name in OMPL_PLANNERS:
        register_planner(name, OmplPlannerFunc(name, ompl_params))
    return list(OMPL_PLANNERS)


# ---------------------------------------------------------------------------- geometry
class DiskValidity:
    """Validity of a disk robot's centre in ``workspace``.

    ``__call__(state)`` is OMPL's state validity checker (centre in the shrunk bounds and
    ``distance_to_obstacles > radius + margin``); :meth:`clearance` and
    :meth:`path_min_clearance` are the vectorised checks used on whole paths.
    """

    def __init__(self, workspace: Workspace, radius_m: float, margin_m: float):
        self.workspace = workspace
        self.radius_m = float(radius_m)
        self.required_m = float(radius_m) + float(margin_m)
        b = workspace.bounds
        self.low = (b.x_min + self.radius_m, b.y_min + self.radius_m)
        self.high = (b.x_max - self.radius_m, b.y_max - self.radius_m)
        self.calls = 0
        self.error: BaseException | None = None

    def point_valid(self, x: float, y: float) -> bool:
        if not (self.low[0] <= x <= self.high[0] and self.low[1] <= y <= self.high[1]):
            return False
        d = self.workspace.distance_to_obstacles(np.array([[x, y]], dtype=float))[0]
        return bool(d > self.required_m)

    def __call__(self, state: Any) -> bool:
        self.calls += 1
        try:
            return self.point_valid(state[0], state[1])
        except BaseException as err:  # never let an exception cross into OMPL's C++
            if self.error is None:
                self.error = err
            return False

    def inside_bounds(self, points: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(points)
        return ((p[:, 0] >= self.low[0]) & (p[:, 0] <= self.high[0])
                & (p[:, 1] >= self.low[1]) & (p[:, 1] <= self.high[1]))

    def path_min_clearance(self, waypoints: np.ndarray, spacing_m: float) -> tuple[float, bool]:
        """(minimum distance of the densely resampled path to the obstacles, whether every
        sample is inside the shrunk bounds), one vectorised query."""
        dense = resample_polyline(waypoints, spacing_m)
        if len(dense) == 0:
            return math.inf, True
        d = self.workspace.distance_to_obstacles(dense)
        return float(d.min()), bool(self.inside_bounds(dense).all())


    def segment_valid(self, a: np.ndarray, b: np.ndarray, spacing_m: float) -> bool:
        """The straight motion a -> b, checked as OMPL checks one (states at spacing <=
        ``spacing_m``, each with the validity margin), in one vectorised query."""
        pts = resample_polyline(np.array([a, b], dtype=float), spacing_m)
        if not self.inside_bounds(pts).all():
            return False
        return bool((self.workspace.distance_to_obstacles(pts) > self.required_m).all())


def shortcut_path(waypoints: np.ndarray, validity: DiskValidity, spacing_m: float, *,
                  candidate_spacing_m: float = 0.5, passes: int = 2) -> np.ndarray:
    """Deterministic shortcutting of a valid path.

    The path is resampled at ``candidate_spacing_m`` (candidate points along it, so that
    corners can be cut, not only skipped). From each kept point the farthest later candidate
    that a checked straight motion reaches is found by galloping then bisection over the
    candidates (reachability is nearly monotone along a path; every accepted segment is
    checked, so the result is valid either way), and the walk goes on from there. Repeated
    ``passes`` times on the result; the first and last point are kept.
    """
    w = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    for _ in range(passes):
        if len(w) <= 2:
            break
        c = resample_polyline(w, candidate_spacing_m)
        n = len(c)
        keep = [0]
        i = 0
        while i < n - 1:
            if validity.segment_valid(c[i], c[n - 1], spacing_m):
                keep.append(n - 1)
                break
            lo, step = i + 1, 1  # c[i] -> c[i + 1] lies on the (valid) path
            hi = n - 1           # known unreachable
            while lo + step < hi and validity.segment_valid(c[i], c[lo + step], spacing_m):
                lo, step = lo + step, step * 2
            hi = min(hi, lo + step)
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if validity.segment_valid(c[i], c[mid], spacing_m):
                    lo = mid
                else:
                    hi = mid
            keep.append(lo)
            i = lo
        shorter = c[keep]
        if _length(shorter) >= _length(w) - 1e-9 and len(shorter) >= len(w):
            break
        w = shorter
    return w


def _length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum()) if len(points) > 1 else 0.0


def resample_polyline(points: np.ndarray, spacing_m: float) -> np.ndarray:
    """The polyline through ``points`` sampled at spacing <= ``spacing_m`` (vertices kept)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(p) < 2:
        return p
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:], strict=True):
        n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / spacing_m)))
        t = np.arange(1, n + 1, dtype=float)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


# ---------------------------------------------------------------------------- planning
def derive_ompl_seed(rng: np.random.Generator) -> int:
    """The run's OMPL seed: one draw from the run's generator, in [1, 2**31 - 1)."""
    return int(rng.integers(1, _SEED_HIGH))


def _ompl_log_level(ou):
    if log.isEnabledFor(logging.DEBUG):
        return ou.LOG_INFO
    if log.isEnabledFor(logging.INFO):
        return ou.LOG_WARN
    return ou.LOG_ERROR


def _reseed(ou, seed: int) -> None:
    """Re-seed OMPL's global seed generator. After the first OMPL RNG of the process OMPL
    logs "Random number generation already started" but re-seeds all the same; only RNGs
    that already exist keep their state, and plan_ompl creates all of its own afterwards."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.setLogLevel(level)


def plan_ompl(workspace: Workspace, planner_name: str, params: PlannerParams,
              rng: np.random.Generator, *, seed: int | None = None,
              time_limit_s: float | None = None,
              ompl_params: OmplParams | None = None) -> OmplPlan:
    """Plan the disk robot from ``workspace.start`` to ``workspace.goal`` with the OMPL
    planner ``planner_name`` (``ompl-rrtconnect``, ...).

    Like :func:`prtv_bench.planners.run_planner` it does not raise for a run that merely
    fails: the plan says ``solved``, ``timeout`` or ``failed`` with a reason. Unknown names
    and a missing ``ompl`` package raise :class:`ConfigError`.
    """
    info = ompl_planner_info(planner_name)
    modules = _import_ompl()
    op = ompl_params if ompl_params is not None else OmplParams()
    t0 = time.perf_counter()
    radius = op.resolve_disk_radius(params)
    ompl_seed = derive_ompl_seed(rng)
    limit = op.max_time_s if time_limit_s is None else float(time_limit_s)
    parameters = {**params.to_dict(), **{f"ompl_{k}": v for k, v in op.to_dict().items()},
                  "disk_radius_m": radius, "ompl_planner": info.ompl_class,
                  "ompl_version": ompl_version()}
    plan = OmplPlan(planner=planner_name, workspace=workspace.name, seed=seed, success=False,
                    status=FAILED, plan_time_s=0.0, workspace_spec=workspace.to_spec(),
                    parameters=parameters, condition=workspace.condition,
                    disk_radius_m=radius, ompl_seed=ompl_seed)
    with _OMPL_LOCK:
        _solve(modules, info, workspace, op, radius, ompl_seed, limit, t0, plan)
    plan.plan_time_s = time.perf_counter() - t0
    plan.success = plan.status == SOLVED
    log.info("%s on %s: %s in %.3f s, %d waypoints, %.2f m (disk r=%.3f m, ompl seed %d)",
             planner_name, workspace.name, plan.status, plan.plan_time_s, plan.steps,
             plan.path_length_m, radius, ompl_seed)
    return plan


def _solve(modules, info: OmplPlannerInfo, workspace: Workspace, op: OmplParams,
           radius: float, ompl_seed: int, limit: float, t0: float, plan: OmplPlan) -> None:
    ob, og, ou = modules
    ou.setLogLevel(_ompl_log_level(ou))
    delta = op.check_resolution_m
    validity = DiskValidity(workspace, radius, delta / 2.0)
    if validity.low[0] >= validity.high[0] or validity.low[1] >= validity.high[1]:
        plan.reason = f"the workspace is too small for a disk of radius {radius:.3f} m"
        return
    for what, point in (("start", workspace.start), ("goal", workspace.goal)):
        if not validity.point_valid(*point):
            plan.reason = (f"{what} {list(point)} is not free for a disk of radius "
                           f"{radius:.3f} m (+{delta / 2:.3f} m check margin)")
            return

    _reseed(ou, ompl_seed)  # before any OMPL object of this run exists
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for i in range(2):
        bounds.setLow(i, validity.low[i])
        bounds.setHigh(i, validity.high[i])
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(validity)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(delta / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    start[0], start[1] = float(workspace.start[0]), float(workspace.start[1])
    goal[0], goal[1] = float(workspace.goal[0]), float(workspace.goal[1])
    ss.setStartAndGoalStates(start, goal)
    planner = getattr(og, info.ompl_class)(si)
    if info.has_range and op.range_m is not None:
        planner.setRange(float(op.range_m))
    ss.setPlanner(planner)
    ss.setup()
    t_setup = time.perf_counter()
    remaining = limit - (t_setup - t0)
    if remaining <= 0:
        plan.status, plan.reason = TIMEOUT, "time limit exceeded"
        return
    status = ss.solve(remaining)
    t_solve = time.perf_counter()
    plan.stage_times_s = {"setup": t_setup - t0, "solve": t_solve - t_setup}
    pd = ob.PlannerData(si)
    ss.getPlannerData(pd)
    plan.tree_size = int(pd.numVertices())
    code = status.getStatus()
    kind = ob.PlannerStatus.PlannerStatusType
    if validity.error is not None:
        raise validity.error
    if code != kind.EXACT_SOLUTION or not ss.haveExactSolutionPath():
        text = status.asString()
        if code in (kind.TIMEOUT, kind.APPROXIMATE_SOLUTION) or t_solve - t_setup >= remaining:
            plan.status = TIMEOUT
            plan.reason = "time limit exceeded" + (
                " (approximate solution only)" if code == kind.APPROXIMATE_SOLUTION else "")
        else:
            plan.status, plan.reason = FAILED, f"OMPL: {text}"
        _finish_counts(plan, validity)
        return
    if op.simplify == "ompl":
        ss.simplifySolution()  # duration 0: simplifyMax, deterministic, runs to completion
    path = ss.getSolutionPath()
    waypoints = np.array([[s[0], s[1]] for s in path.getStates()], dtype=float).reshape(-1, 2)
    if op.simplify == "shortcut":
        waypoints = shortcut_path(waypoints, validity, delta)
    if op.simplify != "none":
        plan.stage_times_s["simplify"] = time.perf_counter() - t_solve
    plan.waypoints = waypoints
    _finish_counts(plan, validity)
    if validity.error is not None:
        raise validity.error
    clearance, inside = validity.path_min_clearance(plan.waypoints, delta / 4.0)
    plan.min_clearance_m = clearance
    if clearance <= radius or not inside:  # cannot happen (see the module notes)
        plan.status = FAILED
        plan.reason = (f"path check failed: clearance {clearance:.4f} m for a disk of "
                       f"radius {radius:.4f} m" + ("" if inside else ", leaves the bounds"))
        return
    plan.status, plan.reason = SOLVED, ""


def _finish_counts(plan: OmplPlan, validity: DiskValidity) -> None:
    plan.validity_checks = validity.calls
    plan.iterations = validity.calls
