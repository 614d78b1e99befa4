"""The plan file (docs/formats.md §4): write_plan / read_plan round trip and one-line errors."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest
from plan_checks import assert_valid_plan, comparable, make_sealed_goal, make_ws1_like

from prtv_bench.errors import PlanFileError
from prtv_bench.params import PlannerParams
from prtv_bench.plan import Plan, read_plan, write_plan
from prtv_bench.planners import run_planner
from prtv_bench.workspace.loader import workspace_from_spec

P = PlannerParams()


@pytest.fixture(scope="module")
def solved_plan() -> Plan:
    ws = make_ws1_like(1)
    return run_planner(ws, "prt-v", P, np.random.default_rng(2), seed=2, time_limit_s=60)


@pytest.fixture
def plan_path(tmp_path, solved_plan):
    path = tmp_path / "plan.json"
    write_plan(solved_plan, path)
    return path


def test_file_has_the_documented_keys(plan_path):
    data = json.loads(plan_path.read_text(encoding="utf-8"))
    for key in ("planner", "workspace", "seed", "success", "status", "plan_time_s",
                "workspace_spec", "parameters", "voronoi_path", "stopovers", "polygons"):
        assert key in data, key
    assert data["planner"] == "prt-v" and data["seed"] == 2 and data["success"] is True
    assert data["status"] == "solved"
    assert set(data["workspace_spec"]) >= {"bounds", "start", "goal", "obstacles"}
    assert len(data["workspace_spec"]["obstacles"]) == 40
    assert data["parameters"]["alpha"] == 0.5 and data["parameters"]["mixing_factor"] == 0.3
    poly = data["polygons"][0]
    assert set(poly) == {"feet", "nominal_length"} and len(poly["feet"]) == 3
    assert set(data["stopovers"][0]) == {"point", "desired_nominal_length"}
    assert data["steps"] == len(data["polygons"])
    lengths = [p["nominal_length"] for p in data["polygons"]]
    assert data["min_nominal_length"] == min(lengths)
    assert data["max_nominal_length"] == max(lengths)


def test_round_trip_is_exact(plan_path, solved_plan):
    back = read_plan(plan_path)
    assert comparable(back.to_dict()) == comparable(solved_plan.to_dict())
    # feet survive bit for bit, so the shared feet are still bit-identical
    for a, b in zip(solved_plan.polygons, back.polygons, strict=True):
        assert a.feet.tobytes() == b.feet.tobytes()
        assert a.nominal_length_m == b.nominal_length_m
    assert back.plan_time_s == solved_plan.plan_time_s


def test_round_trip_keeps_stage_times(plan_path, solved_plan):
    # write -> read -> write must give the same file; stage_times_s is written...
    assert json.loads(plan_path.read_text())["stage_times_s"] == solved_plan.stage_times_s
    # ... and must come back
    back = read_plan(plan_path)
    assert back.stage_times_s == solved_plan.stage_times_s


def test_plan_file_can_be_checked_on_its_own(plan_path):
    """The file alone (workspace_spec + parameters) is enough to re-check every invariant."""
    back = read_plan(plan_path)
    ws = workspace_from_spec(back.workspace_spec, source=str(plan_path))
    params = PlannerParams().with_overrides(back.parameters)
    assert params == P
    assert_valid_plan(back, ws, params)


def test_failed_plan_round_trip(tmp_path):
    ws = make_sealed_goal()
    plan = run_planner(ws, "prt-v", P, np.random.default_rng(0), seed=0)
    path = tmp_path / "failed.json"
    write_plan(plan, path)
    data = json.loads(path.read_text())
    assert data["success"] is False and data["status"] == "failed"
    assert data["reason"] == "goal unreachable" and data["polygons"] == []
    back = read_plan(path)
    assert back.success is False and back.status == "failed" and back.polygons == []
    assert back.reason == "goal unreachable"


def test_write_replaces_an_existing_file_and_leaves_no_temporaries(tmp_path, solved_plan):
    path = tmp_path / "sub" / "plan.json"
    write_plan(solved_plan, path)               # creates the folder
    path.write_text("old")
    write_plan(solved_plan, path)
    assert json.loads(path.read_text())["planner"] == "prt-v"
    assert sorted(p.name for p in path.parent.iterdir()) == ["plan.json"]


def test_written_file_has_ordinary_permissions(tmp_path, solved_plan):
    # a plan file is a normal output file: its mode follows the umask like any file the user
    # creates (others can read it), not the 0600 of a private temporary file
    reference = tmp_path / "reference.txt"
    reference.write_text("x")
    path = tmp_path / "plan.json"
    write_plan(solved_plan, path)
    assert stat.S_IMODE(os.stat(path).st_mode) == stat.S_IMODE(os.stat(reference).st_mode)


# ---------------------------------------------------------------- bad files
def edited(plan_path, tmp_path, edit) -> str:
    data = json.loads(plan_path.read_text())
    edit(data)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    return str(bad)


def assert_one_line_error(path: str, field: str | None, reason_part: str = ""):
    with pytest.raises(PlanFileError) as info:
        read_plan(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert path in msg, msg
    if field is not None:
        assert field in msg, msg
        assert info.value.field == field
    assert reason_part in msg
    return msg


def test_bad_json_names_file_and_line(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"planner": "prt-v",\n "polygons": [\n')
    msg = assert_one_line_error(str(path), None, "invalid JSON")
    assert "line" in msg


def test_empty_and_missing_files(tmp_path):
    empty = tmp_path / "empty.json"
    empty.write_text("")
    assert_one_line_error(str(empty), None, "invalid JSON")
    assert_one_line_error(str(tmp_path / "nope.json"), None, "cannot read")


def test_not_an_object(tmp_path):
    path = tmp_path / "list.json"
    path.write_text("[1, 2, 3]")
    assert_one_line_error(str(path), None, "JSON object")


@pytest.mark.parametrize("key", ["planner", "workspace_spec", "polygons"])
def test_missing_required_key(plan_path, tmp_path, key):
    path = edited(plan_path, tmp_path, lambda d: d.pop(key))
    assert_one_line_error(path, key, "missing")


@pytest.mark.parametrize("edit, field", [
    (lambda d: d.__setitem__("polygons", {"a": 1}), "polygons"),
    (lambda d: d["polygons"][1].pop("nominal_length"), "polygons[1]"),
    (lambda d: d["polygons"][2].__setitem__("feet", [[0, 0], [1, 1]]), "polygons[2].feet"),
    (lambda d: d["polygons"][0].__setitem__("feet", [[0, 0], [1, "x"], [2, 2]]),
     "polygons[0].feet"),
    (lambda d: d["polygons"][0].__setitem__("nominal_length", -1.0),
     "polygons[0].nominal_length"),
    (lambda d: d["polygons"][0].__setitem__("nominal_length", 0), "polygons[0].nominal_length"),
    (lambda d: d["stopovers"][1].pop("point"), "stopovers[1]"),
    (lambda d: d.__setitem__("voronoi_path", [[0, 0], [1]]), "voronoi_path"),
])
def test_bad_field_names_it(plan_path, tmp_path, edit, field):
    assert_one_line_error(edited(plan_path, tmp_path, edit), field)


@pytest.mark.parametrize("edit, field, needle", [
    # strings and booleans are not numbers (they were coerced and rolled "feasibly")
    (lambda d: d["polygons"][0].__setitem__("feet", [["1.3", "2.1"], [0, 0], [1, 1]]),
     "polygons[0].feet", "points of numbers"),
    (lambda d: d["polygons"][0].__setitem__("feet", [[True, False], [False, True],
                                                     [True, True]]),
     "polygons[0].feet", "points of numbers"),
    (lambda d: d["polygons"][0].__setitem__("nominal_length", "1.25"),
     "polygons[0].nominal_length", "positive number"),
    (lambda d: d["polygons"][0].__setitem__("colour", "red"), "polygons[0]", "unknown key"),
    (lambda d: d.__setitem__("planner", 5), "planner", "must be a string"),
    (lambda d: d.__setitem__("status", "bogus"), "status", "must be one of"),
    (lambda d: d.__setitem__("success", False), "success", "contradicts status"),
])
def test_a_plan_prtv_bench_cannot_have_written_is_refused(plan_path, tmp_path, edit, field,
                                                          needle):
    assert_one_line_error(edited(plan_path, tmp_path, edit), field, needle)


def test_a_duplicate_key_is_refused(plan_path, tmp_path):
    text = plan_path.read_text()
    path = tmp_path / "dup.json"
    path.write_text(text.replace('"planner":', '"planner": "prt", "planner":', 1))
    assert_one_line_error(str(path), None, "duplicate key 'planner'")


def test_non_finite_feet_are_refused(plan_path, tmp_path):
    data = json.loads(plan_path.read_text())
    data["polygons"][0]["feet"][0][0] = float("nan")
    path = tmp_path / "nan.json"
    path.write_text(json.dumps(data))              # Python writes NaN as a bare token
    assert_one_line_error(str(path), "polygons[0].feet", "finite")


@pytest.mark.parametrize("field, value", [
    ("plan_time_s", "fast"),
    ("iterations", "many"),
    ("tree_size", [1]),
    ("stopovers", 5),
    ("parameters", [1, 2]),
])
def test_wrong_typed_field_is_a_plan_file_error(plan_path, tmp_path, field, value):
    # any problem of a plan file must be a one-line PlanFileError naming the field (the CLI
    # turns only those into exit code 2; anything else is a traceback for the user)
    path = edited(plan_path, tmp_path, lambda d: d.__setitem__(field, value))
    assert_one_line_error(path, field)
