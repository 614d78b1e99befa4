"""Planner parameters: one frozen dataclass, validated once at the edge.

Every field has the paper's value (or, where the paper is silent, the default of
``docs/planner.md``) as its default. Field names carry their unit (``_m`` metres,
``_ratio`` a fraction of the current nominal length L̂). The core never sees raw dicts:
:meth:`PlannerParams.with_overrides` is the only way a YAML mapping becomes parameters.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from prtv_bench.errors import ConfigError
from prtv_bench.overrides import Overridable


@dataclass(frozen=True)
class PlannerParams(Overridable):
    """Parameters of Algorithms 1-4 and eqs. (5)-(7).

    Roadmap (Algorithm 1 lines 1-3, Algorithm 2, eq. 5):

    - ``boundary_spacing_m``: spacing of Voronoi reference points on obstacle boundaries.
    - ``border_margin_m``: padding of the obstacles' bounding box for the virtual border.
    - ``resample_spacing_m``: spacing at which the Voronoi path is resampled before
      Algorithm 2 looks for sign changes of Δd_min.
    - ``profile_smoothing_m``: width of the moving average applied to the d_min profile
      before Algorithm 2 looks for sign changes (0 disables). The Voronoi path of sampled
      boundaries zigzags, and its d_min jitters by centimetres every few samples; each jitter
      would move V_Temp and hide the real extremum behind it.
    - ``stopover_threshold_factor`` / ``stopover_threshold_min_m``: Algorithm 2 line 6
      threshold = max(factor · d_min(V_i), min).
    - ``alpha``, ``max_nominal_length_m`` (L̂_max), ``min_nominal_length_m`` (L̂_min): eq. (5),
      clamped from below by L̂_min.
    - ``prune_narrow``: drop Voronoi edges whose clearance is below the one L̂_min needs
      (L̂_min / (α·√3)); off reproduces the paper literally.

    Polygon search (Algorithms 3 and 4, eqs. 6 and 7):

    - ``initial_nominal_length_m``: edge of the initial polygon of PRT-V (paper: 1.25 m).
    - ``fixed_nominal_length_m``: the fixed L̂ of ``prt`` and ``prt-stopover`` (paper: 0.2 m).
    - ``mixing_factor``: probability that the objective point is the next stopover (0.3).
    - ``distortion_margin_ratio``: radius of the distortion disc, as a fraction of L̂.
    - ``clearance_margin_ratio``: the footprint is the triangle grown by this fraction of L̂.
    - ``n_step_initial``, ``ratio_band``: eq. (6), N_step grows until r is inside the band.
    - ``threshold_margin_k``: d_thr = k · d_C, eq. (7).
    - ``max_iterations_min`` / ``max_iterations_per_length``: iteration limit of one segment,
      max(min, per_length · D / L̂) with D the straight distance to the segment's stopover.
    - ``max_resets``: resets of a segment before stepping back to the previous stopover.
    - ``max_backtracks``: steps back to a previous stopover before the run fails.
    - ``max_total_iterations``: iteration budget of the whole run (caps a runaway search).
    - ``max_tree_size``: polygon budget of one segment tree.

    Executable plans (beyond the paper; ``docs/planner.md``):

    - ``executable_steps``: on (default), the planner only makes steps the keyframe gait
      can roll with the robot's limits (``locomotion:`` of the run config): no outward
      distortion (at most ``max_inward_distortion_ratio``·L̂ inward), size changes within
      the ratios the gait rolls at each size and L̂_max no larger than the member limit
      allows (:mod:`prtv_bench.locomotion.step_limits`), and a footprint that covers the
      whole roll (the hull of parent and child, grown by the clearance). Off: the paper's
      rules literally.
    - ``max_inward_distortion_ratio``: how far (·L̂) a distorted foot may come toward the
      shared edge with ``executable_steps``.

    Robustness (beyond the paper; ``docs/planner.md``), every planner:

    - ``check_reachability``: on (default), a run whose goal is not connected to the start
      in the free space for the smallest robot fails at once with reason "goal unreachable"
      (:mod:`prtv_bench.workspace.reachability`) instead of searching until its time limit.
    - ``first_segment_restarts``: on (default), a variable-size planner whose first segment
      exhausts its resets restarts it from smaller sizes (the smallest eq. (5) size along the
      first segment of the Voronoi path, then L̂_min) and then fails with reason "no way out
      of the start"; off: the paper's loop (retry until the iteration budget or time limit).

    ``prt-va`` only (:mod:`prtv_bench.search.adaptive`):

    - ``va_step_advance_ratio``: travel along the path per step (·L̂) assumed when limiting
      how fast the size profile may change.
    - ``va_guide_spacing_ratio``: largest distance between guide targets (·L̂ of the profile).
    - ``va_turn_angle_deg`` / ``va_turn_window_m``: a guide at every turn of the Voronoi path
      sharper than this angle, measured between points this far before and after.
    - ``va_in_place_steps``: a polygon may roll back over the edge it came in by when that
      changes its size (size changes where there is no room to move).
    - ``va_max_step_ratio``: largest size change per step prt-va plans (×, and ÷ for
      shrinking), within the ratio band; below the gait's ×1.15 growth limit, which holds
      for canonical steps only.
    - ``va_sampling_margin_ratio``: random objective points are drawn in the bounding box of
      the segment's stretch of the Voronoi path grown by this many L̂ (the largest of the
      profile there), not over the whole workspace; 0: the whole workspace, as PRT-V.
    """

    override_where = "parameters"

    # roadmap
    boundary_spacing_m: float = 0.5
    border_margin_m: float = 2.0
    resample_spacing_m: float = 0.25
    profile_smoothing_m: float = 1.0
    stopover_threshold_factor: float = 2.0
    stopover_threshold_min_m: float = 1.0
    alpha: float = 0.5
    max_nominal_length_m: float = 2.5
    min_nominal_length_m: float = 0.2
    prune_narrow: bool = True
    # polygon search
    initial_nominal_length_m: float = 1.25
    fixed_nominal_length_m: float = 0.2
    mixing_factor: float = 0.3
    distortion_margin_ratio: float = 0.12
    clearance_margin_ratio: float = 0.1
    n_step_initial: int = 6
    ratio_band: tuple[float, float] = field(default=(0.75, 1.25))
    threshold_margin_k: float = 1.5
    max_iterations_min: int = 2000
    max_iterations_per_length: float = 100.0
    max_resets: int = 3
    max_backtracks: int = 10
    max_total_iterations: int = 500_000
    max_tree_size: int = 200_000
    # executable plans
    executable_steps: bool = True
    max_inward_distortion_ratio: float = 0.03
    # robustness
    check_reachability: bool = True
    first_segment_restarts: bool = True
    # prt-va
    va_step_advance_ratio: float = 0.5
    va_guide_spacing_ratio: float = 3.0
    va_turn_angle_deg: float = 30.0
    va_turn_window_m: float = 1.0
    va_in_place_steps: bool = True
    va_sampling_margin_ratio: float = 4.0
    va_max_step_ratio: float = 1.1

    def __post_init__(self) -> None:
        positive = [
            "boundary_spacing_m", "resample_spacing_m", "stopover_threshold_factor",
            "alpha", "max_nominal_length_m", "min_nominal_length_m",
            "initial_nominal_length_m", "fixed_nominal_length_m", "threshold_margin_k",
            "max_iterations_per_length", "n_step_initial", "max_iterations_min",
            "max_total_iterations", "max_tree_size", "va_step_advance_ratio",
            "va_guide_spacing_ratio", "va_turn_window_m",
        ]
        non_negative_va = ["va_sampling_margin_ratio"]
        non_negative = [
            "border_margin_m", "stopover_threshold_min_m", "profile_smoothing_m",
            "distortion_margin_ratio",
            "clearance_margin_ratio", "max_resets", "max_backtracks",
            "max_inward_distortion_ratio", *non_negative_va,
        ]
        self._check_signs(positive, non_negative)
        # lengths far beyond any workspace (MAX_COORD_M) overflow the geometry, and
        # spacings far below a millimetre ask for billions of reference points
        for name in ("border_margin_m", "profile_smoothing_m", "stopover_threshold_min_m",
                     "max_nominal_length_m", "initial_nominal_length_m",
                     "fixed_nominal_length_m", "boundary_spacing_m", "resample_spacing_m"):
            if getattr(self, name) > 1.0e6:
                raise ConfigError(f"must be <= 1e6 m, got {getattr(self, name)!r}", field=name)
        for name in ("boundary_spacing_m", "resample_spacing_m"):
            if getattr(self, name) < 1.0e-3:
                raise ConfigError(f"must be >= 0.001 m, got {getattr(self, name)!r}",
                                  field=name)
        if not self.va_max_step_ratio > 1.0:
            raise ConfigError(f"must be > 1, got {self.va_max_step_ratio!r}",
                              field="va_max_step_ratio")
        if not 0.0 < self.va_turn_angle_deg < 180.0:
            raise ConfigError(f"must be in (0, 180) degrees, got {self.va_turn_angle_deg!r}",
                              field="va_turn_angle_deg")
        if not 0.0 <= self.mixing_factor <= 1.0:
            raise ConfigError(f"must be in [0, 1], got {self.mixing_factor!r}",
                              field="mixing_factor")
        lo, hi = self.ratio_band
        if not 0.0 < lo < 1.0 < hi:
            raise ConfigError(f"must satisfy 0 < low < 1 < high, got {list(self.ratio_band)}",
                              field="ratio_band")
        if self.min_nominal_length_m > self.max_nominal_length_m:
            raise ConfigError("min_nominal_length_m must not exceed max_nominal_length_m",
                              field="min_nominal_length_m")
        if self.distortion_margin_ratio >= 0.5:
            raise ConfigError("must be < 0.5 (a larger disc lets a foot cross its edge)",
                              field="distortion_margin_ratio")
