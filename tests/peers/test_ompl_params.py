"""OMPL peers without OMPL: parameters, plan type, geometry helpers, availability."""

from __future__ import annotations

import json
import logging
import math
import sys

import numpy as np
import pytest

from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams
from prtv_bench.peers import ompl as peers
from prtv_bench.peers.ompl import (
    OMPL_PLANNERS,
    DiskValidity,
    OmplParams,
    OmplPlan,
    disk_radius_for,
    resample_polyline,
    shortcut_path,
)
from prtv_bench.workspace import Bounds, Circle, Rectangle, Workspace


def box_world() -> Workspace:
    """10 x 10 m, one wall x in [4, 6], y in [0, 8]: the way goes over its top."""
    return Workspace(name="box", bounds=Bounds(0, 10, 0, 10), start=(1.0, 1.0), goal=(9.0, 1.0),
                     obstacles=(Rectangle((4.0, 0.0), (6.0, 8.0)), Circle((8.0, 6.0), 0.5)))


def test_default_disk_radius_is_the_smallest_polygon_plus_clearance():
    assert disk_radius_for(0.2, 0.1) == pytest.approx(0.2 / math.sqrt(3) + 0.02)
    assert OmplParams().resolve_disk_radius(PlannerParams()) == pytest.approx(0.135470, abs=1e-6)
    params = PlannerParams(min_nominal_length_m=0.5, clearance_margin_ratio=0.2)
    assert OmplParams().resolve_disk_radius(params) == pytest.approx(0.5 / math.sqrt(3) + 0.1)
    assert OmplParams(disk_radius_m=0.4).resolve_disk_radius(params) == 0.4


@pytest.mark.parametrize("field, value", [("disk_radius_m", -1.0), ("disk_radius_m", math.inf),
                                          ("range_m", 0), ("check_resolution_m", 0.0),
                                          ("max_time_s", "10"), ("simplify", "smooth")])
def test_bad_values_name_their_field(field, value):
    with pytest.raises(ConfigError) as err:
        OmplParams(**{field: value})
    assert err.value.field == field


def test_overrides_from_a_config_mapping():
    op = OmplParams.from_mapping({"disk_radius_m": 1, "simplify": False, "range_m": None},
                                 where="planners[3].ompl")
    assert op == OmplParams(disk_radius_m=1.0, simplify="none")
    assert OmplParams(simplify=True).simplify == "shortcut"
    with pytest.raises(ConfigError) as err:
        OmplParams.from_mapping({"radius": 1}, where="planners[3].ompl")
    assert err.value.field == "planners[3].ompl.radius"
    with pytest.raises(ConfigError) as err:
        OmplParams.from_mapping({"disk_radius_m": -2}, where="p")
    assert err.value.field == "p.disk_radius_m"
    planner, ompl = OmplParams.split_overrides({"alpha": 0.4, "disk_radius_m": 0.3})
    assert planner == {"alpha": 0.4} and ompl == {"disk_radius_m": 0.3}
    assert json.dumps(OmplParams().to_dict())


def test_unknown_ompl_planner_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown OMPL planner 'ompl-nope'"):
        peers.ompl_planner_info("ompl-nope")
    with pytest.raises(ConfigError):
        peers.OmplPlannerFunc("ompl-nope")
    assert all(name.startswith("ompl-") for name in OMPL_PLANNERS)


def test_without_ompl_registration_is_a_logged_no_op(monkeypatch, caplog):
    from prtv_bench import planners

    monkeypatch.setattr(peers, "ompl_available", lambda: False)
    before = dict(planners._EXTRA)
    with caplog.at_level(logging.WARNING, logger="prtv_bench.peers.ompl"):
        assert peers.register_ompl_planners() == []
    assert planners._EXTRA == before
    assert "pip install 'prtv-bench[ompl]'" in caplog.text
    with pytest.raises(ConfigError, match="needs the optional 'ompl' package"):
        peers.check_ompl_planner("ompl-rrtconnect")


def test_without_ompl_plan_ompl_raises_config_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "ompl", None)  # makes `import ompl` fail
    with pytest.raises(ConfigError, match=r"pip install 'prtv-bench\[ompl\]'"):
        peers.plan_ompl(box_world(), "ompl-rrtconnect", PlannerParams(),
                        np.random.default_rng(0), seed=0, time_limit_s=1)


def test_ompl_plan_counts_waypoints_and_round_trips():
    plan = OmplPlan(planner="ompl-rrt", workspace="box", seed=3, success=True, status="solved",
                    plan_time_s=0.1, workspace_spec=box_world().to_spec(), parameters={},
                    waypoints=np.array([[1.0, 1.0], [1.0, 9.0], [9.0, 9.0], [9.0, 1.0]]),
                    disk_radius_m=0.2, ompl_seed=17)
    assert plan.steps == 4
    assert plan.path_length_m == pytest.approx(24.0)
    data = json.loads(json.dumps(plan.to_dict()))
    assert data["steps"] == 4 and data["path_length_m"] == pytest.approx(24.0)
    assert data["robot"] == {"model": "disk", "radius_m": 0.2}
    assert data["polygons"] == [] and data["min_nominal_length"] is None
    back = OmplPlan.from_dict(data)
    assert back.steps == 4 and back.ompl_seed == 17 and back.disk_radius_m == 0.2


def test_disk_validity_keeps_radius_and_margin_from_obstacles_and_bounds():
    v = DiskValidity(box_world(), radius_m=0.5, margin_m=0.1)
    assert v.point_valid(1.0, 1.0)
    assert not v.point_valid(0.4, 5.0)          # disk would leave the bounds
    assert not v.point_valid(3.45, 2.0)         # 0.55 m from the wall: < 0.6
    assert v.point_valid(3.35, 2.0)             # 0.65 m
    assert not v.point_valid(5.0, 5.0)          # inside the wall


def test_shortcut_path_stays_clear_and_gets_shorter():
    ws = box_world()
    v = DiskValidity(ws, radius_m=0.3, margin_m=0.025)
    raw = np.array([[1, 1], [1, 5], [2, 9], [3, 9.2], [5, 9.3], [7, 9.2], [8.5, 8],
                    [9.2, 4], [9, 1]], dtype=float)
    assert all(v.segment_valid(a, b, 0.05) for a, b in zip(raw[:-1], raw[1:], strict=True))
    short = shortcut_path(raw, v, 0.05)
    assert (short[0] == raw[0]).all() and (short[-1] == raw[-1]).all()
    assert len(short) < len(raw)
    length = lambda p: np.linalg.norm(np.diff(p, axis=0), axis=1).sum()  # noqa: E731
    assert length(short) < length(raw)
    dense = resample_polyline(short, 0.01)
    assert ws.distance_to_obstacles(dense).min() > 0.3
    assert v.inside_bounds(dense).all()


def test_resample_polyline_keeps_vertices_and_spacing():
    pts = resample_polyline(np.array([[0, 0], [1, 0], [1, 2]], dtype=float), 0.3)
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert steps.max() <= 0.3 + 1e-12
    assert any((pts == [1, 0]).all(axis=1)) and (pts[-1] == [1, 2]).all()
