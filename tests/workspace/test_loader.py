"""Loading and validating workspace files (docs/formats.md §1): good files, every bad case,
safety."""

from __future__ import annotations

import json
import os

import pytest
import yaml

from prtv_bench.errors import WorkspaceError
from prtv_bench.workspace import Bounds, Circle, PolygonObstacle, Rectangle
from prtv_bench.workspace.loader import (
    StrictSafeLoader,
    load_workspace,
    read_yaml,
    workspace_conditions_required,
    workspace_from_spec,
    workspace_json_schema,
)

from .helpers import SHIPPED, WORKSPACES, load_text

FORMATS_EXAMPLE = """\
name: zigzag                      # optional; defaults to the file stem
bounds: {x: [0, 40], y: [0, 40]}  # axis-aligned limits of the ground
start: [2, 1]                     # centre of the initial support polygon
goal: [36, 38]
obstacles:                        # any mix, in any order; may be empty
  - {type: circle, center: [10, 20], radius: 1.5}
  - {type: rectangle, min: [4, 4], max: [6, 9]}
  - {type: polygon, points: [[10, 10], [22, 10], [22, 22], [10, 22]]}   # simple, may be non-convex
"""

HEAD = """\
bounds: {x: [0, 40], y: [0, 40]}
start: [2, 1]
goal: [36, 38]
"""


def obstacles(*items: str) -> str:
    """HEAD plus an ``obstacles:`` list of the given flow mappings."""
    return HEAD + "obstacles:\n" + "".join(f"  - {item}\n" for item in items)


def gen(item: str) -> str:
    return HEAD + f"generate:\n  - {item}\n"


RC = "type: random_circles, count: 5, center_x: [0, 40], center_y: [15, 25], radius: [1, 2]"


# ------------------------------------------------------------------ good files
def test_formats_example_loads_exactly_as_written(write_ws):
    path = write_ws(FORMATS_EXAMPLE, "anything.yaml")
    ws = load_workspace(path)
    assert ws.name == "zigzag"
    assert ws.bounds == Bounds(0.0, 40.0, 0.0, 40.0)
    assert ws.start == (2.0, 1.0) and ws.goal == (36.0, 38.0)
    assert ws.obstacles == (
        Circle(center=(10.0, 20.0), radius_m=1.5),
        Rectangle(min=(4.0, 4.0), max=(6.0, 9.0)),
        PolygonObstacle(points=((10.0, 10.0), (22.0, 10.0), (22.0, 22.0), (10.0, 22.0))),
    )
    assert ws.condition is None
    assert ws.source == str(path)
    assert all(isinstance(v, float) for v in ws.start + ws.goal)


def test_name_defaults_to_file_stem(write_ws):
    ws = load_workspace(write_ws(HEAD, "my_world.yaml"))
    assert ws.name == "my_world"
    assert ws.obstacles == ()


def test_spec_name_defaults(write_ws):
    data = yaml.safe_load(HEAD)
    assert workspace_from_spec(data, source="x", default_name="given").name == "given"
    assert workspace_from_spec(data, source="x").name == "workspace"


def test_empty_obstacles_and_null_values_for_lists():
    assert load_text(HEAD + "obstacles: []\ngenerate: []\n").obstacles == ()


def test_exponent_without_dot_is_yaml_11_text_with_a_hint():
    ws = load_text(obstacles("{type: circle, center: [1.0e+1, 2.E+1], radius: 15.0e-1}"))
    assert ws.obstacles == (Circle(center=(10.0, 20.0), radius_m=1.5),)
    with pytest.raises(WorkspaceError) as info:
        load_text(obstacles("{type: circle, center: [10, 20], radius: 15e-1}"))
    assert info.value.field == "obstacles[0].radius"
    assert info.value.reason == ("must be a number, got '15e-1' (a string); write the "
                                 "number as 1.5, unquoted")


def test_merge_keys_are_allowed():
    text = HEAD + """\
obstacles:
  - &c {type: circle, center: [10, 10], radius: 1}
  - {<<: *c, center: [20, 20]}
"""
    ws = load_text(text)
    assert ws.obstacles[1] == Circle(center=(20.0, 20.0), radius_m=1.0)


def test_polygon_may_be_non_convex_and_closed():
    ws = load_text(obstacles(
        "{type: polygon, points: [[10, 10], [20, 10], [15, 12], [20, 20], [10, 20], [10, 10]]}"))
    assert len(ws.obstacles[0].points) == 6


def test_start_on_the_bounds_is_allowed():
    ws = load_text("bounds: {x: [0, 40], y: [0, 40]}\nstart: [0, 0]\ngoal: [40, 40]\n")
    assert ws.start == (0.0, 0.0)


def test_generate_may_be_a_single_mapping():
    ws = load_text(HEAD + "generate: {" + RC + ", seed: 3}\n", condition=2)
    assert len(ws.obstacles) == 5 and ws.condition == 2


def test_json_schema_is_a_schema_for_the_shipped_files():
    schema = workspace_json_schema()
    json.dumps(schema)  # JSON-ready
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert {"bounds", "start", "goal", "obstacles", "generate"} <= set(schema["properties"])
    assert set(schema["required"]) == {"bounds", "start", "goal"}
    jsonschema = pytest.importorskip("jsonschema")
    for path in SHIPPED:
        jsonschema.validate(yaml.safe_load(path.read_text()), schema)


def test_shipped_json_schema_file_is_current():
    path = WORKSPACES / "workspace.schema.json"
    assert json.loads(path.read_text()) == workspace_json_schema(), (
        "regenerate: python -m prtv_bench.workspace.schema > workspaces/workspace.schema.json")


# ------------------------------------------------------------------ bad files
BAD = [
    # missing / unknown keys
    (HEAD.replace("start: [2, 1]\n", ""), "start", "missing required key"),
    ("start: [2, 1]\ngoal: [3, 3]\n", "bounds", "missing required key"),
    (HEAD.replace("y: [0, 40]", "z: [0, 40]"), "bounds.y", "missing required key"),
    (HEAD + "obstacels: []\n", "obstacels", "unknown key (allowed: name, bounds"),
    (HEAD.replace("{x: [0, 40]", "{x: [0, 40], w: 3"), "bounds.w", "unknown key"),
    (obstacles("{type: circle, center: [10, 20], radius: 1, colour: red}"),
     "obstacles[0].colour", "unknown key (allowed: type, center, radius)"),
    (obstacles("{type: circle, center: [10, 20], radius: 1}", "{type: triangle}"),
     "obstacles[1].type", "unknown type 'triangle'"),
    (obstacles("{center: [10, 20], radius: 1}"), "obstacles[0].type", "missing required key"),
    (obstacles("{type: random_circles, count: 3}"), "obstacles[0].type",
     "'random_circles' belongs under 'generate:'"),
    (gen("{type: circle, center: [1, 2], radius: 1}"), "generate[0].type",
     "'circle' belongs under 'obstacles:'"),
    (obstacles("{type: circle, center: [10, 20]}"), "obstacles[0].radius", "missing"),
    (obstacles("{type: rectangle, min: [1, 1]}"), "obstacles[0].max", "missing"),
    (obstacles("{type: polygon}"), "obstacles[0].points", "missing"),
    # wrong types
    (obstacles("{type: circle, center: [10, 20], radius: '1.5'}"),
     "obstacles[0].radius", "must be a number, got '1.5' (a string); write the number as 1.5"),
    (obstacles("{type: circle, center: [10, 20], radius: 1.5m}"),
     "obstacles[0].radius", "must be a number"),
    (obstacles("{type: circle, center: [10, 20], radius: true}"),
     "obstacles[0].radius", "got true (a boolean)"),
    (obstacles("{type: circle, center: [10, 20], radius: null}"),
     "obstacles[0].radius", "must be a number"),
    (obstacles("{type: circle, center: [10, 20], radius: [1]}"),
     "obstacles[0].radius", "must be a number"),
    (obstacles("{type: circle, center: 10, radius: 1}"), "obstacles[0].center", "must be a list"),
    (obstacles("{type: circle, center: [10, yes], radius: 1}"),
     "obstacles[0].center[1]", "boolean"),
    (obstacles("{type: circle, center: [10, 20, 3], radius: 1}"),
     "obstacles[0].center", "must be a point [x, y] (2 numbers), got 3 items"),
    (obstacles("{type: circle, center: [10], radius: 1}"), "obstacles[0].center", "got 1 item"),
    (obstacles("{type: polygon, points: [[1, 1], [2, 1], [2]]}"),
     "obstacles[0].points[2]", "must be a point [x, y]"),
    (obstacles("circle"), "obstacles[0]", "must be a mapping, got 'circle'"),
    (obstacles("[circle, 1]"), "obstacles[0]", "must be a mapping"),
    (HEAD + "obstacles: {type: circle}\n", "obstacles", "must be a list"),
    (HEAD + "obstacles:\n", "obstacles", "must be a list, got nothing (null)"),
    (HEAD.replace("start: [2, 1]", "start: '2, 1'"), "start", "must be a list"),
    (HEAD.replace("start: [2, 1]", "start: {x: 2, y: 1}"), "start", "must be a list"),
    (HEAD.replace("{x: [0, 40], y: [0, 40]}", "[0, 40, 0, 40]"), "bounds", "must be a mapping"),
    ("name: 42\n" + HEAD, "name", "must be a string"),
    ("name: ''\n" + HEAD, "name", "must be a non-empty name"),
    ("name: a/b\n" + HEAD, "name", "no '/'"),
    ("name: ' padded'\n" + HEAD, "name", "surrounding spaces"),
    # non-finite numbers
    (obstacles("{type: circle, center: [10, 20], radius: .nan}"),
     "obstacles[0].radius", "must be a finite number, got .nan"),
    (obstacles("{type: circle, center: [.inf, 20], radius: 1}"),
     "obstacles[0].center[0]", "finite"),
    (HEAD.replace("goal: [36, 38]", "goal: [36, -.inf]"), "goal[1]", "finite"),
    (HEAD.replace("x: [0, 40]", "x: [0, .NaN]"), "bounds.x[1]", "finite"),
    (obstacles("{type: circle, center: [1.0e+300, 20], radius: 1}"), "obstacles[0].center[0]",
     "must be <= 1e+06"),
    # zero or negative sizes, inverted ranges
    (obstacles("{type: circle, center: [10, 20], radius: 0}"),
     "obstacles[0].radius", "must be > 0, got 0"),
    (obstacles("{type: circle, center: [10, 20], radius: -1.5}"),
     "obstacles[0].radius", "must be > 0, got -1.5"),
    (obstacles("{type: rectangle, min: [4, 4], max: [4, 9]}"), "obstacles[0].max", "zero width"),
    (obstacles("{type: rectangle, min: [4, 4], max: [6, 4]}"),
     "obstacles[0].max", "zero height"),
    (obstacles("{type: rectangle, min: [6, 4], max: [4, 9]}"),
     "obstacles[0].max", "inverted: min x 6 > max x 4"),
    (obstacles("{type: rectangle, min: [4, 9], max: [6, 4]}"), "obstacles[0].max", "inverted"),
    (HEAD.replace("x: [0, 40]", "x: [40, 0]"), "bounds.x", "inverted: min 40 > max 0"),
    (HEAD.replace("y: [0, 40]", "y: [5, 5]"), "bounds.y", "zero height"),
    (HEAD.replace("x: [0, 40]", "x: [0]"), "bounds.x", "must be [min, max] (2 numbers)"),
    # polygons
    (obstacles("{type: polygon, points: [[1, 1], [2, 1]]}"),
     "obstacles[0].points", "a polygon needs at least 3 points, got 2 points"),
    (obstacles("{type: polygon, points: [[1, 1], [2, 2], [3, 3]]}"),
     "obstacles[0].points", "zero area"),
    (obstacles("{type: polygon, points: [[1, 1], [1, 1], [1, 1], [1, 1]]}"),
     "obstacles[0].points", "zero area"),
    (obstacles("{type: polygon, points: [[10, 10], [20, 20], [20, 10], [10, 20]]}"),
     "obstacles[0].points", "not a simple polygon: self-intersection at [15, 15]"),
    (obstacles("{type: polygon, points: [[10, 10], [20, 10], [20, 20], [10, 20]]}",
               "{type: polygon, points: [[10, 10], [20, 10], [10, 20], [20, 20], [15, 5]]}"),
     "obstacles[1].points", "not a simple polygon"),
    # start / goal placement
    (HEAD.replace("start: [2, 1]", "start: [41, 1]"), "start",
     "[41, 1] is outside the bounds x [0, 40], y [0, 40]"),
    (HEAD.replace("goal: [36, 38]", "goal: [36, -0.5]"), "goal", "outside the bounds"),
    (obstacles("{type: circle, center: [36, 37], radius: 1.5}"), "goal",
     "[36, 38] is inside obstacles[0] (circle centre [36, 37] radius 1.5)"),
    (obstacles("{type: circle, center: [2, 2], radius: 1}"), "start", "inside obstacles[0]"),
    (obstacles("{type: rectangle, min: [0, 0], max: [5, 1]}"), "start", "inside obstacles[0]"),
    (obstacles("{type: circle, center: [10, 20], radius: 1}",
               "{type: polygon, points: [[0, 0], [5, 0], [0, 5]]}"),
     "start", "inside obstacles[1] (polygon of 3 points)"),
    # generators
    (gen(f"{{{RC}}}"), "generate[0].seed", "missing required key"),
    (gen("{type: random_walls, seed: 1}"), "generate[0].type", "unknown type 'random_walls'"),
    (gen(f"{{{RC}, seed: 1, colour: red}}"), "generate[0].colour", "unknown key"),
    (gen(f"{{{RC.replace('count: 5', 'count: 0')}, seed: 1}}"), "generate[0].count",
     "must be >= 1, got 0"),
    (gen(f"{{{RC.replace('count: 5', 'count: 2.5')}, seed: 1}}"), "generate[0].count",
     "must be an integer, got 2.5"),
    (gen(f"{{{RC.replace('count: 5', 'count: true')}, seed: 1}}"), "generate[0].count",
     "must be an integer, got true"),
    (gen(f"{{{RC.replace('count: 5', 'count: 1000000')}, seed: 1}}"), "generate[0].count",
     "must be <= 100000"),
    (gen(f"{{{RC}, seed: -1}}"), "generate[0].seed", "must be >= 0"),
    (gen(f"{{{RC}, seed: 1, keep_out: -1}}"), "generate[0].keep_out", "must be >= 0"),
    (gen(f"{{{RC}, seed: 1, keep_out: .nan}}"), "generate[0].keep_out", "finite"),
    (gen(f"{{{RC.replace('radius: [1, 2]', 'radius: [0, 2]')}, seed: 1}}"),
     "generate[0].radius[0]", "must be > 0"),
    (gen(f"{{{RC.replace('radius: [1, 2]', 'radius: [2, 1]')}, seed: 1}}"),
     "generate[0].radius", "inverted: low 2 > high 1"),
    (gen(f"{{{RC.replace('center_x: [0, 40]', 'center_x: [40, 0]')}, seed: 1}}"),
     "generate[0].center_x", "inverted"),
    (gen(f"{{{RC.replace('center_y: [15, 25]', 'center_y: [15]')}, seed: 1}}"),
     "generate[0].center_y", "must be [low, high] (2 numbers), got 1 item"),
    (gen(f"{{{RC}, seed: 1}}") + f"  - {{{RC}, seed: 1}}\n", "generate[1].seed",
     "also the seed of generate[0]"),
    (gen("{type: random_circles, count: 5, center_x: [2, 2], center_y: [1, 1], radius: [1, 2],"
         " seed: 1}"), "generate[0]", "placed only 0 of 5 circles"),
    (HEAD + "generate: {" + RC + ", seed: 1, count: 0}\n", None, "duplicate key"),
    (HEAD + "generate: {" + RC.replace("count: 5", "count: 0") + ", seed: 1}\n",
     "generate.count", "must be >= 1"),
    (HEAD + "generate: 3\n", "generate", "must be a list"),
    # duplicates
    (HEAD + "start: [3, 3]\n", "start",
     "duplicate key at line 4, column 1 (first at line 2, column 1)"),
    (obstacles("{type: circle, center: [10, 20], radius: 1, radius: 2}"),
     "obstacles[0].radius", "duplicate key"),
    (HEAD.replace("y: [0, 40]", "x: [0, 40]"), "bounds.x", "duplicate key"),
    # YAML syntax and document shape
    (HEAD + "obstacles: [\n", "line 5", "YAML syntax error"),
    ("bounds: {x: [0, 40], y: [0, 40]\nstart: [2, 1]\n", "line 2", "YAML syntax error"),
    ("bounds:\n  x: [0, 40]\n y: [0, 40]\n", "line 3", "YAML syntax error"),
    ("bounds: {x: [0, 40]}\n\tstart: [2, 1]\n", "line 2", "YAML syntax error"),
    (HEAD + "---\n" + HEAD, "line 4", "more than one YAML document"),
    ("", None, "empty file"),
    ("# only a comment\n\n", None, "empty file"),
    ("- [2, 1]\n- [36, 38]\n", None, "the top level must be a mapping"),
    ("just a string\n", None, "the top level must be a mapping"),
    ("42\n", None, "the top level must be a mapping"),
    ("[" * 5000 + "]" * 5000 + "\n", None, "too deeply"),
    # unsafe tags never construct anything
    (HEAD + "obstacles: !!python/object/apply:os.system ['true']\n", "line 4",
     "unsupported YAML tag '!!python/object/apply:os.system'"),
    (HEAD + "name: !!python/name:os.system\n", "line 4", "unsupported YAML tag"),
    (HEAD + "name: !!binary aGVsbG8=\n", "name", "must be a string"),
    (HEAD + "name: 2024-01-01\n", "name", "must be a string"),
    (HEAD + "name: !custom x\n", "line 4", "unsupported YAML tag '!custom'"),
]


@pytest.mark.parametrize(("text", "field", "reason"), BAD,
                         ids=[f"{i}-{f}" for i, (_, f, _) in enumerate(BAD)])
def test_bad_file_gives_one_line_naming_file_and_field(write_ws, text, field, reason):
    path = write_ws(text)
    with pytest.raises(WorkspaceError) as info:
        load_workspace(path)
    err = info.value
    message = str(err)
    assert "\n" not in message
    assert err.file == str(path)
    if field is not None:
        assert err.field == field, message
        assert message.startswith(f"{path}: {field}: "), message
    else:
        assert message.startswith(f"{path}: "), message
    assert reason in err.reason, message


def test_several_problems_are_all_reported_in_one_line():
    with pytest.raises(WorkspaceError) as info:
        load_text(obstacles("{type: circle, center: [10, 20], radius: -1}",
                            "{type: circle, center: [10, 20], radius: -2}"))
    assert info.value.field == "obstacles[0].radius"
    assert "(and 1 more problem: obstacles[1].radius: " in info.value.reason
    assert "\n" not in str(info.value)


def test_many_problems_name_three_and_count_the_rest():
    bad = [f"{{type: circle, center: [10, 20], radius: -{i}}}" for i in range(1, 7)]
    with pytest.raises(WorkspaceError) as info:
        load_text(obstacles(*bad))
    reason = info.value.reason
    assert "(and 5 more problems: obstacles[1].radius: " in reason
    assert "obstacles[3].radius: " in reason and "; and 2 more)" in reason
    assert "obstacles[4]" not in reason


def test_unsafe_tag_is_never_executed(write_ws, tmp_path):
    marker = tmp_path / "pwned"
    for tag in ("!!python/object/apply:os.system", "!!python/object/apply:subprocess.call"):
        text = HEAD + f"name: {tag} [['touch', '{marker}']]\n"
        if tag.endswith("os.system"):
            text = HEAD + f"name: {tag} ['touch {marker}']\n"
        with pytest.raises(WorkspaceError, match="unsupported YAML tag"):
            load_workspace(write_ws(text))
        assert not marker.exists()


def test_loader_is_a_safe_loader():
    assert issubclass(StrictSafeLoader, yaml.SafeLoader)


def test_file_problems(tmp_path):
    with pytest.raises(WorkspaceError, match="file not found") as info:
        load_workspace(tmp_path / "missing.yaml")
    assert str(info.value) == f"{tmp_path / 'missing.yaml'}: file not found"
    with pytest.raises(WorkspaceError, match="is a directory"):
        load_workspace(tmp_path)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs a non-root POSIX user to make a file unreadable")
def test_unreadable_file(write_ws):
    path = write_ws(HEAD)
    path.chmod(0)
    try:
        with pytest.raises(WorkspaceError, match="cannot read"):
            load_workspace(path)
    finally:
        path.chmod(0o600)


@pytest.mark.parametrize("raw", [b"\x00\x01bounds", b"name: \xff\xfe\xfa\n", b"\x80abc"])
def test_binary_or_non_utf8_file(write_ws, raw):
    with pytest.raises(WorkspaceError) as info:
        load_workspace(write_ws(raw))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("condition", [-1, True, 1.5, "3", 2**64])
def test_bad_condition(write_ws, condition):
    with pytest.raises(WorkspaceError) as info:
        load_workspace(write_ws(gen(f"{{{RC}, seed: 1}}")), condition=condition)
    assert info.value.field == "condition"


def test_field_prefix_for_embedded_specs():
    data = yaml.safe_load(obstacles("{type: circle, center: [10, 20], radius: -1}"))
    with pytest.raises(WorkspaceError) as info:
        workspace_from_spec(data, source="plan.json", field_prefix="workspace_spec")
    assert str(info.value) == ("plan.json: workspace_spec.obstacles[0].radius: "
                               "must be > 0, got -1")
    with pytest.raises(WorkspaceError) as info:
        workspace_from_spec([1, 2], source="cfg.yaml", field_prefix="workspaces[0]")
    assert str(info.value).startswith("cfg.yaml: workspaces[0]: the top level must be")


def test_conditions_required(write_ws):
    assert workspace_conditions_required(SHIPPED[0])
    assert not workspace_conditions_required(SHIPPED[1])
    assert not workspace_conditions_required(yaml.safe_load(HEAD))
    assert workspace_conditions_required(yaml.safe_load(gen(f"{{{RC}, seed: 1}}")))
    with pytest.raises(WorkspaceError, match="missing required key"):
        workspace_conditions_required(write_ws("start: [1, 1]\n"))


def test_read_yaml_generic_error_class(tmp_path):
    from prtv_bench.errors import ConfigError

    path = tmp_path / "c.yaml"
    path.write_text("a: 1\na: 2\n")
    with pytest.raises(ConfigError, match="c.yaml: a: duplicate key"):
        read_yaml(path, error_cls=ConfigError)
    empty = tmp_path / "e.yaml"
    empty.write_text("")
    assert read_yaml(empty, error_cls=ConfigError) is None
