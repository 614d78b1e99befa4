"""Planner parameters: one strict, frozen pydantic model, validated once at the edge.

Every field has the paper's value (or, where the paper is silent, the default of
``docs/planner.md``) as its default and says what it is in its description (also the text
of ``prtv-bench schema config``). Field names carry their unit (``_m`` metres, ``_ratio`` a
fraction of the current nominal length L̂, ``_deg`` degrees). The core never sees raw
dicts: :meth:`PlannerParams.with_overrides` is the only way a YAML mapping becomes
parameters (:mod:`prtv_bench.overrides` has the coercion rules).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from prtv_bench.messages import problem
from prtv_bench.overrides import (
    NON_NEGATIVE,
    POSITIVE,
    Bool,
    Float,
    Floats,
    Int,
    ParamsModel,
    Rule,
    at_least,
    at_most,
    below,
    greater_than,
    within,
)

#: lengths far beyond any workspace (MAX_COORD_M) overflow the geometry
_WORLD_SIZE = at_most(1.0e6, "1e6 m")
#: spacings far below a millimetre ask for billions of reference points
_MILLIMETRE = at_least(1.0e-3, "0.001 m")
_BAND = Rule(lambda v: 0.0 < v[0] < 1.0 < v[1],
             lambda v: f"must satisfy 0 < low < 1 < high, got {list(v)}")

Positive = Annotated[Float, POSITIVE]
NonNegative = Annotated[Float, NON_NEGATIVE]
Length = Annotated[Float, POSITIVE, _WORLD_SIZE]
Spacing = Annotated[Float, POSITIVE, _WORLD_SIZE, _MILLIMETRE]
Count = Annotated[Int, POSITIVE]
Limit = Annotated[Int, NON_NEGATIVE]


class PlannerParams(ParamsModel):
    """Parameters of Algorithms 1-4 and eqs. (5)-(7) (roadmap: Algorithm 1 lines 1-3,
    Algorithm 2, eq. 5; polygon search: Algorithms 3 and 4, eqs. 6 and 7), and of what this
    project adds beyond the paper: executable plans, robustness and ``prt-va``
    (``docs/planner.md``). Each field's description says what it does."""

    override_where = "parameters"

    # ---------------------------------------------------------------- roadmap
    boundary_spacing_m: Spacing = Field(
        0.5, description="Spacing of the Voronoi reference points on obstacle boundaries "
        "(Algorithm 1 line 1).")
    border_margin_m: Annotated[NonNegative, _WORLD_SIZE] = Field(
        2.0, description="Padding of the obstacles' bounding box for the virtual border.")
    resample_spacing_m: Spacing = Field(
        0.25, description="Spacing at which the Voronoi path is resampled before "
        "Algorithm 2 looks for sign changes of Δd_min.")
    profile_smoothing_m: Annotated[NonNegative, _WORLD_SIZE] = Field(
        1.0, description="Width of the moving average applied to the d_min profile before "
        "Algorithm 2 looks for sign changes (0 disables). The Voronoi path of sampled "
        "boundaries zigzags, and its d_min jitters by centimetres every few samples; each "
        "jitter would move V_Temp and hide the real extremum behind it.")
    stopover_threshold_factor: Positive = Field(
        2.0, description="Algorithm 2 line 6: threshold = max(factor · d_min(V_i), "
        "stopover_threshold_min_m).")
    stopover_threshold_min_m: Annotated[NonNegative, _WORLD_SIZE] = Field(
        1.0, description="Algorithm 2 line 6: threshold = max(stopover_threshold_factor · "
        "d_min(V_i), min).")
    alpha: Positive = Field(
        0.5, description="α of eq. (5): the nominal length at a stopover from its "
        "clearance, clamped to [L̂_min, L̂_max].")
    max_nominal_length_m: Length = Field(
        2.5, description="L̂_max of eq. (5), the largest nominal length.")
    min_nominal_length_m: Positive = Field(
        0.2, description="L̂_min: eq. (5) is clamped from below by it.")
    prune_narrow: Bool = Field(
        True, description="Drop Voronoi edges whose clearance is below the one L̂_min "
        "needs (L̂_min / (α·√3)); off reproduces the paper literally.")
    # ---------------------------------------------------------------- polygon search
    initial_nominal_length_m: Length = Field(
        1.25, description="Edge of the initial polygon of PRT-V (paper: 1.25 m).")
    fixed_nominal_length_m: Length = Field(
        0.2, description="The fixed L̂ of prt and prt-stopover (paper: 0.2 m).")
    mixing_factor: Annotated[Float, within("[0, 1]")] = Field(
        0.3, description="Probability that the objective point is the next stopover "
        "(Algorithm 3; paper: 0.3).")
    distortion_margin_ratio: Annotated[NonNegative, below(
        0.5, "must be < 0.5 (a larger disc lets a foot cross its edge)")] = Field(
        0.12, description="Radius of the distortion disc (MakeFoots), as a fraction of L̂.")
    clearance_margin_ratio: NonNegative = Field(
        0.1, description="The footprint is the triangle grown by this fraction of L̂.")
    n_step_initial: Count = Field(
        6, description="Eq. (6): the initial N_step; it grows until the ratio r is "
        "inside ratio_band.")
    ratio_band: Annotated[Floats(2), _BAND] = Field(
        (0.75, 1.25), description="Eq. (6): the open band (low, high) of the ratio of "
        "consecutive nominal lengths.")
    threshold_margin_k: Positive = Field(
        1.5, description="Eq. (7): d_thr = k · d_C.")
    max_iterations_min: Count = Field(
        2000, description="Iteration limit of one segment: max(max_iterations_min, "
        "max_iterations_per_length · D / L̂), D the straight distance to the segment's "
        "stopover.")
    max_iterations_per_length: Positive = Field(
        100.0, description="Iteration limit of one segment: max(max_iterations_min, "
        "per_length · D / L̂), D the straight distance to the segment's stopover.")
    max_resets: Limit = Field(
        3, description="Resets of a segment before stepping back to the previous stopover.")
    max_backtracks: Limit = Field(
        10, description="Steps back to a previous stopover before the run fails.")
    max_total_iterations: Count = Field(
        500_000, description="Iteration budget of the whole run (caps a runaway search).")
    max_tree_size: Count = Field(
        200_000, description="Polygon budget of one segment tree.")
    # ---------------------------------------------------------------- executable plans
    executable_steps: Bool = Field(
        True, description="On (default), the planner only makes steps the keyframe gait "
        "can roll with the robot's limits (locomotion: of the run config): no outward "
        "distortion (at most max_inward_distortion_ratio·L̂ inward), size changes within "
        "the ratios the gait rolls at each size and L̂_max no larger than the member limit "
        "allows (prtv_bench.locomotion.step_limits), and a footprint that covers the whole "
        "roll (the hull of parent and child, grown by the clearance). Off: the paper's "
        "rules literally.")
    max_inward_distortion_ratio: NonNegative = Field(
        0.03, description="How far (·L̂) a distorted foot may come toward the shared edge "
        "with executable_steps.")
    # ---------------------------------------------------------------- robustness
    check_reachability: Bool = Field(
        True, description="On (default), a run whose goal is not connected to the start "
        "in the free space for the smallest robot fails at once with reason \"goal "
        "unreachable\" (prtv_bench.workspace.reachability) instead of searching until its "
        "time limit.")
    first_segment_restarts: Bool = Field(
        True, description="On (default), a variable-size planner whose first segment "
        "exhausts its resets restarts it from smaller sizes (the smallest eq. (5) size "
        "along the first segment of the Voronoi path, then L̂_min) and then fails with "
        "reason \"no way out of the start\"; off: the paper's loop (retry until the "
        "iteration budget or time limit).")
    # ---------------------------------------------------------------- prt-va
    va_step_advance_ratio: Positive = Field(
        0.5, description="prt-va: travel along the path per step (·L̂) assumed when "
        "limiting how fast the size profile may change.")
    va_guide_spacing_ratio: Positive = Field(
        3.0, description="prt-va: largest distance between guide targets (·L̂ of the "
        "profile).")
    va_turn_angle_deg: Annotated[Float, within("(0, 180)", unit=" degrees")] = Field(
        30.0, description="prt-va: a guide at every turn of the Voronoi path sharper than "
        "this angle, measured between points va_turn_window_m before and after.")
    va_turn_window_m: Positive = Field(
        1.0, description="prt-va: turns of the Voronoi path sharper than va_turn_angle_deg "
        "are measured between points this far before and after.")
    va_in_place_steps: Bool = Field(
        True, description="prt-va: a polygon may roll back over the edge it came in by "
        "when that changes its size (size changes where there is no room to move).")
    va_sampling_margin_ratio: NonNegative = Field(
        4.0, description="prt-va: random objective points are drawn in the bounding box of "
        "the segment's stretch of the Voronoi path grown by this many L̂ (the largest of "
        "the profile there), not over the whole workspace; 0: the whole workspace, as "
        "PRT-V.")
    va_max_step_ratio: Annotated[Float, greater_than(1.0, "1")] = Field(
        1.1, description="prt-va: largest size change per step it plans (×, and ÷ for "
        "shrinking), within the ratio band; below the gait's ×1.15 growth limit, which "
        "holds for canonical steps only.")

    @model_validator(mode="after")
    def _lengths_in_order(self) -> PlannerParams:
        if self.min_nominal_length_m > self.max_nominal_length_m:
            raise problem("min_nominal_length_m must not exceed max_nominal_length_m",
                          loc=("min_nominal_length_m",), phase=2)
        return self
