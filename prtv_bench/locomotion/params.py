"""Locomotion parameters: one strict, frozen pydantic model, validated once at the edge.

The constraint limits are the defaults of ``docs/locomotion.md`` (assumptions of this
project); the rolling-gait settings are the choices of :mod:`prtv_bench.locomotion.gait` and
:mod:`prtv_bench.locomotion.shape_pull`
(their reasons are written there). Each field says what it is in its description (also the
text of ``prtv-bench schema config``). Field names carry their unit: ``_m`` metres, ``_m_s``
metres per second, ``_deg`` degrees, ``_kg`` kilograms, ``_ratio`` a fraction of the
nominal length L̂ of the current support polygon. :meth:`LocomotionParams.with_overrides`
is the only way a YAML mapping becomes parameters (:mod:`prtv_bench.overrides` has the
coercion rules).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from prtv_bench.messages import problem
from prtv_bench.overrides import (
    NON_NEGATIVE,
    POSITIVE,
    Float,
    Floats,
    Int,
    ParamsModel,
    Rule,
    Text,
    below,
    one_of,
    within,
)

MASS_MODELS = ("nodes", "members")
#: ``keyframe``: the default gait of :mod:`.gait` (explicit poses under every limit);
#: ``shape_pull``: the first gait (:func:`prtv_bench.locomotion.shape_pull.roll_shape_pull`),
#: which pulls every member toward L̂ and only records the limits it breaks.
GAITS = ("keyframe", "shape_pull")

Positive = Annotated[Float, POSITIVE]
NonNegative = Annotated[Float, NON_NEGATIVE]
Fraction = Annotated[Float, within("(0, 1]")]
Height = Annotated[Float, within("(0, 1)")]


def _masses(count: int):
    return Annotated[Floats(count), Rule(lambda v: all(m >= 0 for m in v),
                                         f"must be {count} non-negative numbers",
                                         items={"type": "number", "minimum": 0})]


class LocomotionParams(ParamsModel):
    """Limits checked at every simulated instant (docs/locomotion.md, "The limits
    (assumptions)"), the mass model (eq. 2, x_C = M x) and the gait settings
    (:mod:`prtv_bench.locomotion.gait`, :mod:`prtv_bench.locomotion.shape_pull`). Each field's
    description says what it does."""

    override_where = "locomotion"

    # ---------------------------------------------------------------- constraints
    min_member_length_m: Positive = Field(
        0.1, description="Every member length at least this (below max_member_length_m).")
    max_member_length_m: Positive = Field(
        3.5, description="Every member length at most this.")
    max_member_speed_m_s: Positive = Field(
        0.05, description="‖L̇‖∞ bound v_max (also the bound of every time step's QP).")
    min_node_angle_deg: Positive = Field(
        25.0, description="Smallest angle between any two members meeting at a node "
        "(below 60).")
    max_face_angle_deg: Positive = Field(
        155.0, description="Largest interior angle of each of the eight triangular faces "
        "(between 60 and 180).")
    min_manipulability: Annotated[NonNegative, below(1.0, "must be < 1")] = Field(
        0.2, description="Smallest σ_min/σ_max of the 12 non-zero singular values of R.")
    min_member_distance_ratio: NonNegative = Field(
        0.08, description="Distance between non-adjacent members ≥ ratio·L̂.")
    stability_margin_ratio: NonNegative = Field(
        0.08, description="Distance of x_C to every support edge ≥ ratio·L̂.")
    min_obstacle_clearance_m: NonNegative = Field(
        0.0, description="Violated when the distance of a member's ground projection to an "
        "obstacle is ≤ this (0: touching or crossing an obstacle).")
    ground_tolerance_m: NonNegative = Field(
        0.001, description="A node off the support polygon below -tolerance is in the "
        "ground (the QP has no ground constraint, so it is checked).")
    # ---------------------------------------------------------------- mass model
    mass_model: Annotated[Text, one_of(MASS_MODELS)] = Field(
        "nodes", description="nodes (default: point masses node_masses_kg at the nodes; "
        "equal masses make x_C the node average) or members (the node masses plus each "
        "member's mass member_masses_kg at its midpoint). With equal member masses both "
        "models give the same x_C, since every node carries four members.")
    node_masses_kg: _masses(6) = Field(
        (1.0,) * 6, description="The six node masses (kg).")
    member_masses_kg: _masses(12) = Field(
        (1.0,) * 12, description="The twelve member masses (kg; mass_model members only).")
    # ---------------------------------------------------------------- gait
    gait: Annotated[Text, one_of(GAITS)] = Field(
        "keyframe", description="keyframe (default: explicit poses under every limit) or "
        "shape_pull (the first gait, which pulls every member toward L̂ and only records "
        "the limits it breaks; kept to compare).")
    # The two x_C margins of the keyframes default to the stability limit 0.08 tightened by
    # keyframe_margin_fraction (2 %), the margin every other keyframe limit gets. They were
    # 0.09 (12.5 % over the limit): the transfer carries x_C from one margin to the other,
    # so the extra depth cost time on every step (3 % of the locomotion time of 10 PRT and
    # 10 PRT-V plans on workspace 1, same feasibility; docs/locomotion.md, "Pace").
    touchdown_margin_ratio: Float = Field(
        0.0816, description="x_C this deep (·L̂) inside the old polygon when the front node "
        "touches down (keyframe gait; at least stability_margin_ratio; default: 0.08 "
        "tightened by keyframe_margin_fraction).")
    liftoff_margin_ratio: Float = Field(
        0.0816, description="x_C this deep (·L̂) inside the new polygon when the rear node "
        "lifts and in stand poses (keyframe gait; at least stability_margin_ratio; default: "
        "0.08 tightened by keyframe_margin_fraction).")
    retry_margin_ratio: NonNegative = Field(
        0.09, description="A plan that the keyframe gait cannot roll at the x_C margins "
        "above (at most retry_max_steps steps failing) is rolled once more with both "
        "margins at least this deep (·L̂), and the roll with fewer failing steps is kept "
        "(0: never).")
    retry_max_steps: Annotated[Int, NON_NEGATIVE] = Field(
        3, description="The retry with deeper margins is made only when at most this many "
        "steps failed (a plan whose steps fail everywhere is not rescued by margins, and "
        "rolling it twice costs time).")
    pace_fraction: Fraction = Field(
        0.999, description="The keyframe gait times every move so the fastest member runs "
        "at this fraction of v_max between any two instants.")
    time_step_ratio: Positive = Field(
        0.04, description="Resolution of the simulated instants: no node moves and no "
        "member changes by more than ratio·L̂ between two instants (keyframe gait); "
        "dt = ratio·L̂/v_max (shape-pull gait).")
    keyframe_margin_fraction: Annotated[Float, within("[0, 0.5)")] = Field(
        0.02, description="The keyframe gait solves its poses with every limit tightened "
        "by this fraction of its value (3.5 m → 3.43 m, 25° → 25.5°, ...), so a straight "
        "move between two poses has room before a limit.")
    keyframe_min_height_ratio: Height = Field(
        0.1, description="Free nodes of a keyframe at least this high (·L̂).")
    keyframe_min_member_ratio: Annotated[Float, within("[0, 1)")] = Field(
        0.5, description="Members with a free end at least this long (·L̂) in a keyframe "
        "(the gait's choice, not a robot limit, like keyframe_min_height_ratio): without it "
        "the pose solver tucks a top node next to a foot (0.45·L̂) and every move between "
        "poses is longer; 0 leaves only min_member_length_m.")
    hover_height_ratio: Height = Field(
        0.05, description="The front node stops this high (·L̂) above its foot at the end "
        "of the moving phase, then comes straight down (landing).")
    shadow_margin_ratio: Height = Field(
        0.05, description="The keyframe gait keeps every node's ground projection inside "
        "the hull of the support triangles in use, or at most this far (·L̂) outside it; "
        "the planner's footprint (clearance_margin_ratio, 0.1·L̂) covers that band with "
        "room to spare, so members stay clear of obstacles.")
    lift_height_ratio: Height = Field(
        0.3, description="After the transfer the rear node first rises straight up by h·L̂, "
        "then the truss moves straight to the next hover pose when that move keeps every "
        "limit; h is the fastest of 0, 0.1, 0.2, 0.3 and this value whose move does (0.3: "
        "measured on workspace 2, 0.05-0.5 tried, 0.3-0.4 rolled the most steps without a "
        "stand pose).")
    max_repair_depth: Annotated[Int, within("[0, 10]")] = Field(
        6, description="A straight move that would miss a non-convex limit (an angle, "
        "manipulability, member distance) is split at a pose solved at its worst instant, "
        "at most this many times in a row; a violation left after that is reported as an "
        "infeasible step.")
    com_speed_m_s: Positive = Field(
        0.025, description="Nominal speed of x_C along its reference path in the moving "
        "phase; in the transfer (two free nodes) it is scaled by their share of the mass "
        "relative to half the mass (2/3 with equal masses), so that the free nodes keep "
        "the same speed.")
    node_speed_m_s: Positive = Field(
        0.04, description="Nominal speed of the landing front node and the lifting rear "
        "node.")
    shape_gain: Positive = Field(
        0.25, description="Shape-pull gait: Δx_des = −gain·Rᵀ(L − L̂) (free-node columns).")
    shape_speed_fraction: Fraction = Field(
        0.5, description="Shape-pull gait: Δx_des is scaled so that it alone changes no "
        "member by more than this fraction of v_max·dt.")
    speed_safety: Fraction = Field(
        0.95, description="The QP bounds |RΔx| by safety·v_max·dt, leaving room for the "
        "second-order length change that the linearisation misses.")
    switch_margin_ratio: Positive = Field(
        0.1, description="x_C is this deep (·L̂) inside the old polygon when the front node "
        "touches down (shape-pull gait: moving → landing at this distance to the edge; at "
        "least stability_margin_ratio).")
    transfer_margin_ratio: Positive = Field(
        0.1, description="x_C is this deep (·L̂) inside the new triangle when the rear node "
        "lifts, and in the stand pose after the lift (at least stability_margin_ratio).")
    landing_tolerance_m: Positive = Field(
        0.005, description="A front node has landed when its height and its xy error are "
        "both below this.")
    max_phase_steps: Annotated[Int, POSITIVE] = Field(
        2000, description="A phase that has not finished after this many time steps is "
        "recorded as a stall and forced to its end.")
    max_violation_events: Annotated[Int, NON_NEGATIVE] = Field(
        100, description="How many violation events the report lists (all are counted).")

    @model_validator(mode="after")
    def _consistent(self) -> LocomotionParams:
        """The rules across fields, in this order."""
        stability = self.stability_margin_ratio
        checks = [
            (self.min_member_length_m < self.max_member_length_m, "min_member_length_m",
             "must be below max_member_length_m"),
            (self.min_node_angle_deg < 60.0 < self.max_face_angle_deg < 180.0,
             "min_node_angle_deg", "need min_node_angle_deg < 60 < max_face_angle_deg < 180 "
             "(a regular octahedron must be admissible)"),
            (self.touchdown_margin_ratio >= stability, "touchdown_margin_ratio",
             "must be >= stability_margin_ratio"),
            (self.liftoff_margin_ratio >= stability, "liftoff_margin_ratio",
             "must be >= stability_margin_ratio"),
            (sum(self.node_masses_kg) + (sum(self.member_masses_kg)
                                         if self.mass_model == "members" else 0.0) > 0,
             "node_masses_kg", "the truss needs a positive total mass"),
            (self.switch_margin_ratio >= stability, "switch_margin_ratio",
             "must be >= stability_margin_ratio (the landing would start with x_C inside "
             "the forbidden band)"),
            (self.transfer_margin_ratio >= stability, "transfer_margin_ratio",
             "must be >= stability_margin_ratio"),
        ]
        for ok, name, reason in checks:
            if not ok:
                raise problem(reason, loc=(name,), phase=2)
        return self
