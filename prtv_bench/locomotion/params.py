"""Locomotion parameters: one frozen dataclass, validated once at the edge.

The constraint limits are the defaults of ``docs/locomotion.md`` (assumptions of this
project); the rolling-gait settings are
the choices of :mod:`prtv_bench.locomotion.rolling` (their reasons are written there).
Field names carry their unit: ``_m`` metres, ``_m_s`` metres per second, ``_deg`` degrees,
``_kg`` kilograms, ``_ratio`` a fraction of the nominal length L̂ of the current support
polygon. :meth:`LocomotionParams.with_overrides` is the only way a YAML mapping becomes
parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from prtv_bench.errors import ConfigError
from prtv_bench.overrides import Overridable

MASS_MODELS = ("nodes", "members")
#: ``keyframe``: the default gait of :mod:`.gait` (explicit poses under every limit);
#: ``shape_pull``: the first gait (:func:`prtv_bench.locomotion.rolling.roll_shape_pull`),
#: which pulls every member toward L̂ and only records the limits it breaks.
GAITS = ("keyframe", "shape_pull")


@dataclass(frozen=True)
class LocomotionParams(Overridable):
    """Limits checked at every simulated instant, the mass model and the gait settings.

    Constraints (docs/locomotion.md, "Constraints"):

    - ``min_member_length_m`` / ``max_member_length_m``: every member length in this range.
    - ``max_member_speed_m_s``: ‖L̇‖∞ bound v_max (also the bound of every time step's QP).
    - ``min_node_angle_deg``: angle between any two members meeting at a node.
    - ``max_face_angle_deg``: largest interior angle of each of the eight triangular faces.
    - ``min_manipulability``: σ_min/σ_max of the 12 non-zero singular values of R.
    - ``min_member_distance_ratio``: distance between non-adjacent members ≥ ratio·L̂.
    - ``stability_margin_ratio``: distance of x_C to every support edge ≥ ratio·L̂.
    - ``min_obstacle_clearance_m``: violated when the distance of a member's ground
      projection to an obstacle is ≤ this (0: touching or crossing an obstacle).
    - ``ground_tolerance_m``: a node off the support polygon below ``-tolerance`` is in the
      ground (not in the spec's table; the QP has no ground constraint, so it is checked).

    Mass model (eq. 2, x_C = M x):

    - ``mass_model``: ``nodes`` (default: point masses ``node_masses_kg`` at the nodes; equal
      masses make x_C the node average) or ``members`` (the node masses plus each member's
      mass ``member_masses_kg`` at its midpoint). With equal member masses both models give
      the same x_C, since every node carries four members.

    Gait (see :mod:`prtv_bench.locomotion.gait` and :mod:`prtv_bench.locomotion.rolling`):

    - ``gait``: ``keyframe`` (default) or ``shape_pull`` (the first gait, kept to compare).
    - ``time_step_ratio``: resolution of the simulated instants: no node moves and no member
      changes by more than ratio·L̂ between two instants (keyframe gait); dt = ratio·L̂/v_max
      (shape-pull gait).
    - ``touchdown_margin_ratio`` / ``liftoff_margin_ratio``: x_C this deep (·L̂) inside the
      old polygon when the front node touches down, and inside the new one when the rear
      node lifts and in stand poses (keyframe gait; at least ``stability_margin_ratio``).
    - ``pace_fraction``: the keyframe gait times every move so the fastest member runs at
      this fraction of v_max between any two instants.
    - ``keyframe_margin_fraction``: the keyframe gait solves its poses with every limit
      tightened by this fraction of its value (3.5 m → 3.43 m, 25° → 25.5°, ...), so a
      straight move between two poses has room before a limit.
    - ``keyframe_min_height_ratio``: free nodes of a keyframe at least this high (·L̂).
    - ``lift_height_ratio``: after the transfer the rear node first rises straight up by
      this much (·L̂), then the truss moves straight to the next hover pose when that move
      keeps every limit (0.3: measured on workspace 2, 0.05-0.5 tried, 0.3-0.4 rolled the
      most steps without a stand pose and gave the shortest locomotion time).
    - ``shadow_margin_ratio``: the keyframe gait keeps every node's ground projection inside
      the hull of the support triangles in use, or at most this far (·L̂) outside it; the
      planner's footprint (``clearance_margin_ratio``, 0.1·L̂) covers that band with room
      to spare, so members stay clear of obstacles.
    - ``hover_height_ratio``: the front node stops this high (·L̂) above its foot at the end
      of the moving phase, then comes straight down (landing).
    - ``max_repair_depth``: a straight move that would miss a non-convex limit (an angle,
      manipulability, member distance) is split at a pose solved at its worst instant, at
      most this many times in a row; a violation left after that is reported as an
      infeasible step.
    - ``com_speed_m_s``: nominal speed of x_C along its reference path in the moving phase;
      in the transfer (two free nodes) it is scaled by their share of the mass relative to
      half the mass (2/3 with equal masses), so that the free nodes keep the same speed.
    - ``node_speed_m_s``: nominal speed of the landing front node and the lifting rear node.
    - ``shape_gain``: Δx_des = −gain·Rᵀ(L − L̂) (free-node columns).
    - ``shape_speed_fraction``: Δx_des is scaled so that it alone changes no member by
      more than this fraction of v_max·dt.
    - ``speed_safety``: the QP bounds |RΔx| by safety·v_max·dt, leaving room for the
      second-order length change that the linearisation misses.
    - ``switch_margin_ratio``: x_C is this deep (·L̂) inside the old polygon when the front
      node touches down (shape-pull gait: moving → landing at this distance to the edge).
    - ``transfer_margin_ratio``: x_C is this deep (·L̂) inside the new triangle when the rear
      node lifts, and in the stand pose after the lift.
    - ``landing_tolerance_m``: a front node has landed when its height and its xy error
      are both below this.
    - ``max_phase_steps``: a phase that has not finished after this many time steps is
      recorded as a ``stall`` and forced to its end.
    - ``max_violation_events``: how many violation events the report lists (all are counted).
    """

    override_where = "locomotion"

    # constraints
    min_member_length_m: float = 0.1
    max_member_length_m: float = 3.5
    max_member_speed_m_s: float = 0.05
    min_node_angle_deg: float = 25.0
    max_face_angle_deg: float = 155.0
    min_manipulability: float = 0.2
    min_member_distance_ratio: float = 0.08
    stability_margin_ratio: float = 0.08
    min_obstacle_clearance_m: float = 0.0
    ground_tolerance_m: float = 0.001
    # mass model
    mass_model: str = "nodes"
    node_masses_kg: tuple[float, ...] = (1.0,) * 6
    member_masses_kg: tuple[float, ...] = (1.0,) * 12
    # gait
    gait: str = "keyframe"
    touchdown_margin_ratio: float = 0.09
    liftoff_margin_ratio: float = 0.09
    pace_fraction: float = 0.999
    time_step_ratio: float = 0.04
    keyframe_margin_fraction: float = 0.02
    keyframe_min_height_ratio: float = 0.1
    hover_height_ratio: float = 0.05
    shadow_margin_ratio: float = 0.05
    lift_height_ratio: float = 0.3
    max_repair_depth: int = 6
    com_speed_m_s: float = 0.025
    node_speed_m_s: float = 0.04
    shape_gain: float = 0.25
    shape_speed_fraction: float = 0.5
    speed_safety: float = 0.95
    switch_margin_ratio: float = 0.1
    transfer_margin_ratio: float = 0.1
    landing_tolerance_m: float = 0.005
    max_phase_steps: int = 2000
    max_violation_events: int = 100

    def __post_init__(self) -> None:
        positive = [
            "min_member_length_m", "max_member_length_m", "max_member_speed_m_s",
            "min_node_angle_deg", "max_face_angle_deg", "time_step_ratio", "com_speed_m_s",
            "node_speed_m_s", "shape_gain", "landing_tolerance_m", "max_phase_steps",
            "switch_margin_ratio", "transfer_margin_ratio",
        ]
        non_negative = [
            "min_manipulability", "min_member_distance_ratio", "stability_margin_ratio",
            "min_obstacle_clearance_m", "ground_tolerance_m", "max_violation_events",
        ]
        self._check_signs(positive, non_negative)
        if self.min_member_length_m >= self.max_member_length_m:
            raise ConfigError("must be below max_member_length_m", field="min_member_length_m")
        if not self.min_node_angle_deg < 60.0 < self.max_face_angle_deg < 180.0:
            raise ConfigError("need min_node_angle_deg < 60 < max_face_angle_deg < 180 "
                              "(a regular octahedron must be admissible)",
                              field="min_node_angle_deg")
        if not self.min_manipulability < 1.0:
            raise ConfigError("must be < 1", field="min_manipulability")
        for name in ("shape_speed_fraction", "speed_safety"):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise ConfigError(f"must be in (0, 1], got {getattr(self, name)!r}", field=name)
        for name in ("touchdown_margin_ratio", "liftoff_margin_ratio"):
            if getattr(self, name) < self.stability_margin_ratio:
                raise ConfigError("must be >= stability_margin_ratio", field=name)
        if not 0.0 < self.pace_fraction <= 1.0:
            raise ConfigError(f"must be in (0, 1], got {self.pace_fraction!r}",
                              field="pace_fraction")
        if self.gait not in GAITS:
            raise ConfigError(f"must be one of {', '.join(GAITS)}, got {self.gait!r}",
                              field="gait")
        if not 0.0 <= self.keyframe_margin_fraction < 0.5:
            raise ConfigError(f"must be in [0, 0.5), got {self.keyframe_margin_fraction!r}",
                              field="keyframe_margin_fraction")
        for name in ("keyframe_min_height_ratio", "hover_height_ratio", "shadow_margin_ratio",
                     "lift_height_ratio"):
            if not 0.0 < getattr(self, name) < 1.0:
                raise ConfigError(f"must be in (0, 1), got {getattr(self, name)!r}", field=name)
        if not 0 <= self.max_repair_depth <= 10:
            raise ConfigError(f"must be in [0, 10], got {self.max_repair_depth!r}",
                              field="max_repair_depth")
        if self.mass_model not in MASS_MODELS:
            raise ConfigError(f"must be one of {', '.join(MASS_MODELS)}, got "
                              f"{self.mass_model!r}", field="mass_model")
        for name, count in (("node_masses_kg", 6), ("member_masses_kg", 12)):
            masses = getattr(self, name)
            if len(masses) != count or not all(math.isfinite(m) and m >= 0 for m in masses):
                raise ConfigError(f"must be {count} non-negative numbers", field=name)
        if sum(self.node_masses_kg) + (sum(self.member_masses_kg)
                                       if self.mass_model == "members" else 0.0) <= 0:
            raise ConfigError("the truss needs a positive total mass", field="node_masses_kg")
        if self.switch_margin_ratio < self.stability_margin_ratio:
            raise ConfigError("must be >= stability_margin_ratio (the landing would start "
                              "with x_C inside the forbidden band)", field="switch_margin_ratio")
        if self.transfer_margin_ratio < self.stability_margin_ratio:
            raise ConfigError("must be >= stability_margin_ratio",
                              field="transfer_margin_ratio")
