"""Property-based tests: exact round trips, and robustness against arbitrary mutations."""

from __future__ import annotations

import copy
import json
import math
import os

import shapely
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prtv_bench.errors import WorkspaceError
from prtv_bench.workspace import Workspace
from prtv_bench.workspace.loader import parse_yaml_text, workspace_from_spec

from .helpers import SHIPPED, WORKSPACES

#: examples per property; raise it for a soak run: PRTV_WS_EXAMPLES=5000 pytest tests/workspace
EXAMPLES = int(os.environ.get("PRTV_WS_EXAMPLES", "100"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

coord = st.floats(-500, 500, allow_nan=False, allow_infinity=False)
size = st.floats(1e-3, 50, allow_nan=False, allow_infinity=False)
frac = st.floats(0, 1)


@st.composite
def polygon_points(draw):
    cx, cy = draw(coord), draw(coord)
    n = draw(st.integers(3, 8))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi, exclude_max=True), min_size=n,
                                  max_size=n, unique=True)))
    radii = draw(st.lists(st.floats(0.05, 20), min_size=n, max_size=n))
    pts = [[cx + r * math.cos(a), cy + r * math.sin(a)] for a, r in zip(angles, radii,
                                                                        strict=True)]
    poly = shapely.Polygon(pts)
    if not (poly.is_valid and poly.area > 0):
        from hypothesis import reject

        reject()
    return pts


obstacle = st.one_of(
    st.builds(lambda c, r: {"type": "circle", "center": c, "radius": r},
              st.lists(coord, min_size=2, max_size=2), size),
    st.builds(lambda lo, w, h: {"type": "rectangle", "min": lo,
                                "max": [lo[0] + w, lo[1] + h]},
              st.lists(coord, min_size=2, max_size=2), size, size),
    st.builds(lambda p: {"type": "polygon", "points": p}, polygon_points()),
)


def covers(ob: dict, p: list[float]) -> bool:
    if ob["type"] == "circle":
        return math.dist(ob["center"], p) <= ob["radius"] * (1 + 1e-9) + 1e-9
    if ob["type"] == "rectangle":
        return all(ob["min"][i] - 1e-9 <= p[i] <= ob["max"][i] + 1e-9 for i in (0, 1))
    return shapely.Polygon(ob["points"]).buffer(1e-9).covers(shapely.Point(p))


@st.composite
def valid_specs(draw):
    x0, y0 = draw(coord), draw(coord)
    w, h = draw(size), draw(size)
    x1, y1 = x0 + w, y0 + h
    if not (x1 > x0 and y1 > y0):
        from hypothesis import reject

        reject()

    def inside():
        return [min(x0 + draw(frac) * w, x1), min(y0 + draw(frac) * h, y1)]

    start, goal = inside(), inside()
    obs = [o for o in draw(st.lists(obstacle, max_size=8))
           if not covers(o, start) and not covers(o, goal)]
    spec = {"bounds": {"x": [x0, x1], "y": [y0, y1]}, "start": start, "goal": goal,
            "obstacles": obs}
    if draw(st.booleans()):
        spec["name"] = draw(st.text(st.characters(categories=["L", "N", "P", "S"],
                                                  exclude_characters="/\\"),
                                    min_size=1, max_size=20))
    # YAML's own integers are fine too
    if draw(st.booleans()):
        spec["start"] = [int(v) if float(v).is_integer() else v for v in spec["start"]]
    return spec


def same_world(a: Workspace, b: Workspace) -> None:
    assert (a.name, a.bounds, a.start, a.goal, a.obstacles) == \
        (b.name, b.bounds, b.start, b.goal, b.obstacles)


@SETTINGS
@given(valid_specs())
def test_round_trip_through_to_spec_json_and_yaml(spec):
    ws = workspace_from_spec(spec, source="spec")
    assert len(ws.obstacles) == len(spec["obstacles"])
    again = workspace_from_spec(ws.to_spec(), source="again")
    same_world(ws, again)
    same_world(ws, workspace_from_spec(json.loads(json.dumps(ws.to_spec())), source="json"))
    text = yaml.safe_dump(ws.to_spec(), sort_keys=False)
    same_world(ws, workspace_from_spec(parse_yaml_text(text, source="y"), source="y"))
    # the values are exactly those of the input
    assert ws.to_spec()["obstacles"] == json.loads(json.dumps(spec["obstacles"]))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31))
def test_generated_round_trip_is_explicit(condition):
    path = SHIPPED[0]
    data = parse_yaml_text(path.read_bytes(), source=str(path))
    ws = workspace_from_spec(data, source=str(path), condition=condition)
    again = workspace_from_spec(ws.to_spec(), source="plan.json", condition=condition)
    same_world(ws, again)
    assert ws.condition == condition and again.condition is None
    assert "generate" not in ws.to_spec()


# ------------------------------------------------------------------ mutations
SOURCES = [*SHIPPED, *sorted((WORKSPACES / "examples").glob("*.yaml"))]
TEXTS = [p.read_text() for p in SOURCES]
DATA = [parse_yaml_text(t, source="x") for t in TEXTS]
KEYS = ["name", "bounds", "start", "goal", "obstacles", "generate", "type", "center",
        "radius", "min", "max", "points", "x", "y", "count", "center_x", "center_y", "seed",
        "keep_out", "circle", "rectangle", "polygon", "random_circles", "junk"]

junk = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70),
              st.floats(), st.text(max_size=8), st.sampled_from(KEYS),
              st.integers(-3, 50), st.floats(-50, 50)),
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.sampled_from(KEYS), inner, max_size=4)),
    max_leaves=8,
)


def _mutate(data, draw):
    """Apply one random edit somewhere in ``data`` (a nested dict/list), in place."""
    node = data
    while True:
        children = list(node.keys()) if isinstance(node, dict) else list(range(len(node)))
        if not children:
            break
        key = draw(st.sampled_from(children))
        child = node[key]
        if isinstance(child, (dict, list)) and child and draw(st.booleans()):
            node = child
            continue
        op = draw(st.sampled_from(["replace", "delete", "insert", "duplicate", "nudge"]))
        if op == "replace":
            node[key] = draw(junk)
        elif op == "delete":
            del node[key]
        elif op == "insert":
            if isinstance(node, dict):
                node[draw(st.sampled_from(KEYS))] = draw(junk)
            else:
                node.insert(key, draw(junk))
        elif op == "duplicate" and isinstance(node, list):
            node.insert(key, copy.deepcopy(child))
        elif isinstance(child, (int, float)) and not isinstance(child, bool):
            node[key] = child + draw(st.sampled_from([-100, -40, -1, -0.5, 0.5, 1, 40]))
        else:
            node[key] = draw(junk)
        return


@SETTINGS
@given(st.data())
def test_mutated_specs_load_or_raise_workspace_error(data):
    index = data.draw(st.integers(0, len(DATA) - 1))
    spec = copy.deepcopy(DATA[index])
    for _ in range(data.draw(st.integers(1, 3))):
        _mutate(spec, data.draw)
    condition = data.draw(st.one_of(st.none(), st.integers(0, 2**32)))
    try:
        ws = workspace_from_spec(spec, source=str(SOURCES[index]), condition=condition)
    except WorkspaceError as err:
        assert "\n" not in str(err) and str(err).startswith(str(SOURCES[index]))
        return
    assert ws.point_free(ws.start) and ws.point_free(ws.goal)


alphabet = st.one_of(st.sampled_from(list("[]{}:,-#&*!|>'\"\n\t .0123456789-+eE") +
                                     ["!!python/object/apply:os.system ", ": ", "\n  - ",
                                      ".nan", ".inf", "<<: ", "---\n", "~"]),
                     st.characters())


@SETTINGS
@given(st.data())
def test_mutated_texts_load_or_raise_workspace_error(data):
    index = data.draw(st.integers(0, len(TEXTS) - 1))
    text = TEXTS[index]
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(text)))
        j = data.draw(st.integers(i, min(len(text), i + 12)))
        text = text[:i] + "".join(data.draw(st.lists(alphabet, max_size=4))) + text[j:]
    source = str(SOURCES[index])
    try:
        workspace_from_spec(parse_yaml_text(text, source=source), source=source)
    except WorkspaceError as err:
        assert "\n" not in str(err) and str(err).startswith(source)
