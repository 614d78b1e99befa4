"""Locomotion parameters: one frozen dataclass, validated once at the edge.

The constraint limits are the defaults of ``LOCOMOTION.md``; the rolling-gait settings are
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


@dataclass(frozen=True)
class LocomotionParams(Overridable):
    """Limits checked at every simulated instant, the mass model and the gait settings.

    Constraints (LOCOMOTION.md, "Constraints"):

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

    Gait (see :mod:`prtv_bench.locomotion.rolling`):

    - ``time_step_ratio``: dt = ratio·L̂/v_max, i.e. no member changes by more than
      ratio·L̂ in one time step (1 s at L̂ = 1.25 m, 0.16 s at 0.2 m).
    - ``com_speed_m_s``: nominal speed of x_C along its reference path in the moving phase;
      in the transfer (two free nodes) it is scaled by their share of the mass relative to
      half the mass (2/3 with equal masses), so that the free nodes keep the same speed.
    - ``node_speed_m_s``: nominal speed of the landing front node and the lifting rear node.
    - ``shape_gain``: Δx_des = −gain·Rᵀ(L − L̂) (free-node columns).
    - ``shape_speed_fraction``: Δx_des is scaled so that it alone changes no member by
      more than this fraction of v_max·dt.
    - ``speed_safety``: the QP bounds |RΔx| by safety·v_max·dt, leaving room for the
      second-order length change that the linearisation misses.
    - ``switch_margin_ratio``: moving → landing when x_C is this close (·L̂) to the edge.
    - ``transfer_margin_ratio``: the rear node lifts when x_C is this deep (·L̂) inside the
      new triangle.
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
    time_step_ratio: float = 0.04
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
