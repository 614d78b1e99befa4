"""The parameter models (PlannerParams, LocomotionParams, OmplParams): one system of strict,
frozen pydantic models. What a value becomes, the one line an invalid value gives, the
public API (with_overrides, replace, to_dict, names, hashing, pickling) and the JSON Schema
built from the fields; ``--set`` / ``--grid`` read by the hardened YAML reader."""

from __future__ import annotations

import functools
import json
import math
import pickle
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prtv_bench.cli._options import parse_grid_options, parse_set_options
from prtv_bench.errors import ConfigError
from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OmplParams

ROOT = Path(__file__).resolve().parents[1]
MODELS = (PlannerParams, LocomotionParams, OmplParams)
FIELDS = [(cls, name) for cls in MODELS for name in cls.names()]
SETTINGS = settings(max_examples=25, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))

#: bounds a single override must keep so that the rules across fields hold for the other
#: fields' defaults (e.g. L̂_min <= the default L̂_max of 2.5 m)
CROSS = {
    (PlannerParams, "min_nominal_length_m"): (None, 2.5),
    (PlannerParams, "max_nominal_length_m"): (0.2, None),
    (LocomotionParams, "min_member_length_m"): (None, 3.4),
    (LocomotionParams, "max_member_length_m"): (0.2, None),
    (LocomotionParams, "min_node_angle_deg"): (None, 59.0),
    (LocomotionParams, "max_face_angle_deg"): (61.0, 179.0),
    (LocomotionParams, "stability_margin_ratio"): (None, 0.0816),
    (LocomotionParams, "touchdown_margin_ratio"): (0.08, None),
    (LocomotionParams, "liftoff_margin_ratio"): (0.08, None),
    (LocomotionParams, "switch_margin_ratio"): (0.08, None),
    (LocomotionParams, "transfer_margin_ratio"): (0.08, None),
}


@functools.cache
def _properties(cls: type) -> dict[str, Any]:
    return cls.model_json_schema()["properties"]


def _schema(cls: type, name: str) -> dict[str, Any]:
    return _properties(cls)[name]


def _bounds(s: dict[str, Any], cross: tuple[float | None, float | None]):
    """(low, high, low excluded, high excluded) of a number field's valid values."""
    lo, lo_open = s.get("minimum", s.get("exclusiveMinimum", -1.0e6)), "exclusiveMinimum" in s
    hi, hi_open = s.get("maximum", s.get("exclusiveMaximum", 1.0e6)), "exclusiveMaximum" in s
    if cross[0] is not None and cross[0] > lo:
        lo, lo_open = cross[0], False
    if cross[1] is not None and cross[1] < hi:
        hi, hi_open = cross[1], False
    return lo, hi, lo_open, hi_open


def _numbers(s: dict[str, Any], cross: tuple[float | None, float | None]):
    """Floats, and ints where the range holds some, of a number field's valid values."""
    lo, hi, lo_open, hi_open = _bounds(s, cross)
    floats = st.floats(lo, hi, exclude_min=lo_open, exclude_max=hi_open, allow_nan=False)
    first = math.floor(lo) + 1 if lo_open or lo != math.floor(lo) else int(lo)
    last = math.ceil(hi) - 1 if hi_open or hi != math.ceil(hi) else int(hi)
    if first > last:
        return floats
    return st.one_of(floats, st.integers(first, last))


def valid_values(cls: type, name: str) -> st.SearchStrategy:
    """Values the schema of field ``name`` allows (and the cross rules, for the defaults)."""
    s = _schema(cls, name)
    cross = CROSS.get((cls, name), (None, None))
    kind = s.get("type")
    if "enum" in s:
        return st.sampled_from(s["enum"])
    if "anyOf" in s:                      # OmplParams.simplify: a mode or a boolean
        return st.one_of(st.sampled_from(s["anyOf"][0]["enum"]), st.booleans())
    if kind == "boolean":
        return st.booleans()
    if kind == "integer":
        lo = s["minimum"] if "minimum" in s else s["exclusiveMinimum"] + 1
        hi = s.get("maximum", 10**9)
        ints = st.integers(lo, hi)
        return st.one_of(ints, ints.map(float))       # an integral float is an integer
    if kind == "number":
        return _numbers(s, cross)
    if kind == ["number", "null"]:
        return st.one_of(st.none(), _numbers(s, cross))
    if kind == "array":
        item = s["items"]
        low = item.get("minimum", 0.01)
        if name == "ratio_band":
            return st.tuples(st.floats(0.01, 0.99), st.floats(1.01, 10.0)).map(list)
        return st.lists(st.floats(low, 100.0), min_size=s["minItems"],
                        max_size=s["maxItems"]).filter(lambda v: sum(v) > 0)
    raise AssertionError(f"no strategy for {cls.__name__}.{name}: {s}")


def invalid_values(cls: type, name: str) -> st.SearchStrategy:
    """Values field ``name`` must refuse: the wrong type, non-finite, huge, out of range."""
    s = _schema(cls, name)
    kind = s.get("type")
    wrong = [st.just("x"), st.just({"a": 1}), st.just([[1]]), st.just(math.nan),
             st.just(math.inf), st.just(10**400)]
    if kind != "boolean" and "anyOf" not in s:
        wrong.append(st.booleans())
    if kind != ["number", "null"]:
        wrong.append(st.none())
    if kind == "boolean":
        wrong += [st.just(0), st.just(1), st.just(1.0)]
    if kind == "integer":
        wrong += [st.floats(0.1, 0.9).map(lambda x: 3 + x), st.just(2**63)]
    if kind in ("number", "integer", ["number", "null"]):
        if "minimum" in s:
            wrong.append(st.floats(-1e6, s["minimum"], exclude_max=True))
        if "exclusiveMinimum" in s:
            wrong.append(st.floats(-1e6, s["exclusiveMinimum"]))
        if "maximum" in s:
            wrong.append(st.floats(s["maximum"], 1e300, exclude_min=True))
        if "exclusiveMaximum" in s:
            wrong.append(st.floats(s["exclusiveMaximum"], 1e300))
    if "enum" in s:
        wrong.append(st.text(max_size=5).filter(lambda t: t not in s["enum"]))
    if kind == "array":
        n = s["minItems"]
        wrong += [st.lists(st.floats(0.5, 2.0), min_size=n + 1, max_size=n + 2),
                  st.just([1.0] * (n - 1)), st.just(["a"] * n), st.just([math.inf] * n)]
    return st.one_of(wrong)


@pytest.mark.parametrize("cls, name", FIELDS, ids=[f"{c.__name__}.{n}" for c, n in FIELDS])
@SETTINGS
@given(data=st.data())
def test_any_valid_override_round_trips(cls, name, data):
    value = data.draw(valid_values(cls, name))
    p = cls().with_overrides({name: value}, where="w")
    d = p.to_dict()
    assert list(d) == cls.names()
    assert json.loads(json.dumps(d)) == d
    again = cls().with_overrides(d, where="w")
    assert again == p and hash(again) == hash(p)
    assert pickle.loads(pickle.dumps(p)) == p
    assert p.replace(**{name: getattr(p, name)}) == p
    expected = tuple(value) if isinstance(value, list) else value
    if name == "simplify" and isinstance(value, bool):
        expected = "shortcut" if value else "none"
    assert getattr(p, name) == expected
    if isinstance(cls.model_fields[name].default, float):
        assert type(getattr(p, name)) is float


@pytest.mark.parametrize("cls, name", FIELDS, ids=[f"{c.__name__}.{n}" for c, n in FIELDS])
@SETTINGS
@given(data=st.data())
def test_any_invalid_value_names_its_field(cls, name, data):
    value = data.draw(invalid_values(cls, name))
    with pytest.raises(ConfigError) as info:
        cls().with_overrides({name: value}, where="planners[2].parameters")
    err = info.value
    assert err.field == f"planners[2].parameters.{name}" or \
        err.field.startswith(f"planners[2].parameters.{name}["), (err.field, str(err))
    assert "\n" not in str(err) and err.reason
    with pytest.raises(ConfigError) as direct:           # construction says the same
        cls(**{name: value})
    assert direct.value.reason == err.reason
    assert direct.value.field == err.field.removeprefix("planners[2].parameters.")


@SETTINGS
@given(st.dictionaries(st.sampled_from(PlannerParams.names()),
                       st.one_of(st.floats(0.01, 0.99), st.integers(1, 5), st.booleans()),
                       max_size=6))
def test_many_overrides_load_or_fail_in_one_line(overrides):
    try:
        p = PlannerParams().with_overrides(overrides)
    except ConfigError as err:
        assert err.field.split(".")[0] == "parameters" and "\n" not in str(err)
        # the field of a bad value, or the one a rule across fields blames
        blamed = err.field.removeprefix("parameters.").split("[")[0]
        assert blamed in overrides or blamed == "min_nominal_length_m"
    else:
        assert PlannerParams().with_overrides(p.to_dict()) == p


# ------------------------------------------------------------------ the messages
@pytest.mark.parametrize("cls, overrides, field, reason", [
    (PlannerParams, {"alpha": -1}, "alpha", "must be > 0, got -1.0"),
    (PlannerParams, {"alpha": True}, "alpha", "must be a number, got True"),
    (PlannerParams, {"alpha": 10**400}, "alpha",
     "must be a finite number, got an integer of 401 digits"),
    (PlannerParams, {"alpha": math.inf}, "alpha", "must be finite, got inf"),
    (PlannerParams, {"n_step_initial": 2.5}, "n_step_initial", "must be an integer, got 2.5"),
    (PlannerParams, {"max_resets": 2**63}, "max_resets",
     "must be an integer within ±2**63, got one of 19 digits"),
    (PlannerParams, {"prune_narrow": 1}, "prune_narrow", "must be true or false, got 1"),
    (PlannerParams, {"ratio_band": [1.2, 0.8]}, "ratio_band",
     "must satisfy 0 < low < 1 < high, got [1.2, 0.8]"),
    (PlannerParams, {"ratio_band": [1, "a"]}, "ratio_band[1]", "must be a number, got 'a'"),
    (PlannerParams, {"ratio_band": 3}, "ratio_band", "must be a list of 2 numbers, got 3"),
    (PlannerParams, {"boundary_spacing_m": 1e-9}, "boundary_spacing_m",
     "must be >= 0.001 m, got 1e-09"),
    (PlannerParams, {"border_margin_m": 1e300}, "border_margin_m",
     "must be <= 1e6 m, got 1e+300"),
    (PlannerParams, {"mixing_factor": 1.5}, "mixing_factor", "must be in [0, 1], got 1.5"),
    (PlannerParams, {"va_turn_angle_deg": 180}, "va_turn_angle_deg",
     "must be in (0, 180) degrees, got 180.0"),
    (PlannerParams, {"va_max_step_ratio": 1}, "va_max_step_ratio", "must be > 1, got 1.0"),
    (PlannerParams, {"distortion_margin_ratio": 0.5}, "distortion_margin_ratio",
     "must be < 0.5 (a larger disc lets a foot cross its edge)"),
    (PlannerParams, {"min_nominal_length_m": 3}, "min_nominal_length_m",
     "min_nominal_length_m must not exceed max_nominal_length_m"),
    (PlannerParams, {"alfa": 1}, "alfa", "unknown parameter (known: alpha, "),
    # the first problem in the order given: a wrong type before a value out of range
    (PlannerParams, {"alpha": -1, "mixing_factor": "x"}, "mixing_factor",
     "must be a number, got 'x'"),
    (PlannerParams, {"alpha": "x", "nope": 1}, "alpha", "must be a number, got 'x'"),
    (LocomotionParams, {"gait": "walk"}, "gait",
     "must be one of keyframe, shape_pull, got 'walk'"),
    (LocomotionParams, {"mass_model": 3}, "mass_model", "must be a string, got 3"),
    (LocomotionParams, {"node_masses_kg": [1, 2]}, "node_masses_kg",
     "must be a list of 6 numbers, got [1, 2]"),
    (LocomotionParams, {"node_masses_kg": [-1] * 6}, "node_masses_kg",
     "must be 6 non-negative numbers"),
    (LocomotionParams, {"node_masses_kg": [0] * 6}, "node_masses_kg",
     "the truss needs a positive total mass"),
    (LocomotionParams, {"max_face_angle_deg": 50}, "min_node_angle_deg",
     "need min_node_angle_deg < 60 < max_face_angle_deg < 180 (a regular octahedron must "
     "be admissible)"),
    (LocomotionParams, {"touchdown_margin_ratio": 0.01}, "touchdown_margin_ratio",
     "must be >= stability_margin_ratio"),
    (LocomotionParams, {"max_repair_depth": 11}, "max_repair_depth",
     "must be in [0, 10], got 11"),
    (OmplParams, {"range_m": 0}, "range_m", "must be a positive number or null, got 0.0"),
    (OmplParams, {"max_time_s": "10"}, "max_time_s", "must be a positive number, got '10'"),
    (OmplParams, {"max_time_s": 10**400}, "max_time_s",
     "must be a positive number, got an integer of 401 digits"),
    (OmplParams, {"simplify": "smooth"}, "simplify",
     "must be one of shortcut, ompl, none (or true / false), got 'smooth'"),
    (OmplParams, {"radius": 1}, "radius", "unknown OMPL parameter (known: check_resolution_m"),
])
def test_messages(cls, overrides, field, reason):
    with pytest.raises(ConfigError) as info:
        cls().with_overrides(overrides, where="w")
    assert info.value.field == f"w.{field}"
    assert info.value.reason.startswith(reason), info.value.reason


def test_a_mapping_is_required():
    with pytest.raises(ConfigError, match="must be a mapping of parameter names") as info:
        PlannerParams().with_overrides([1], where="parameters")
    assert info.value.field == "parameters"
    with pytest.raises(ConfigError, match="must be a mapping of OMPL parameter names"):
        OmplParams().with_overrides("x")


# ------------------------------------------------------------------ the API
def test_replace_validates_and_names_the_bare_field():
    p = PlannerParams()
    assert p.replace() is p
    q = p.replace(alpha=0.4, ratio_band=[0.8, 1.2])
    assert (q.alpha, q.ratio_band) == (0.4, (0.8, 1.2)) and p.alpha == 0.5
    with pytest.raises(ConfigError) as info:
        p.replace(alpha=-1.0)
    assert (info.value.field, info.value.reason) == ("alpha", "must be > 0, got -1.0")
    with pytest.raises(ConfigError, match="unknown parameter") as info:
        p.replace(alhpa=1.0)
    assert info.value.field == "alhpa"


def test_models_are_frozen_hashable_and_equal_by_value():
    from pydantic import ValidationError

    p = PlannerParams()
    with pytest.raises(ValidationError):
        p.alpha = 0.3  # type: ignore[misc]
    assert {p: 1}[PlannerParams()] == 1
    assert PlannerParams(alpha=0.4) != p
    assert LocomotionParams().with_overrides({"max_phase_steps": 100.0}).max_phase_steps == 100


def test_to_dict_keeps_the_fingerprinted_form():
    """Same keys in the same order as the dataclasses had, tuples as lists: the config
    fingerprints of tests/runner/test_run_config.py depend on it."""
    d = PlannerParams().to_dict()
    assert list(d)[:3] == ["boundary_spacing_m", "border_margin_m", "resample_spacing_m"]
    assert list(d)[-1] == "va_max_step_ratio" and len(d) == 35
    assert d["ratio_band"] == [0.75, 1.25]
    assert LocomotionParams().to_dict()["member_masses_kg"] == [1.0] * 12
    assert OmplParams().to_dict() == {"disk_radius_m": None, "range_m": None,
                                      "check_resolution_m": 0.05, "simplify": "ompl",
                                      "max_time_s": 1200.0, "checker": "field",
                                      "field_cell_m": 0.1}


def test_every_field_is_described():
    for cls in MODELS:
        for name, info in cls.model_fields.items():
            assert info.description and len(info.description) > 10, f"{cls.__name__}.{name}"


# ------------------------------------------------------------------ the JSON Schema
def test_schema_takes_the_fields():
    from prtv_bench.runner.config import config_json_schema

    defs = config_json_schema()["$defs"]
    for key, cls in (("PlannerParameters", PlannerParams),
                     ("LocomotionParameters", LocomotionParams),
                     ("OmplParameters", OmplParams)):
        props = defs[key]["properties"]
        assert list(props) == cls.names()
        assert {k: v["default"] for k, v in props.items()} == cls().to_dict()
        for name, info in cls.model_fields.items():       # OMPL's: prefixed, lower case
            assert info.description[1:] in props[name]["description"]
    assert defs["PlannerParameters"]["properties"]["alpha"]["exclusiveMinimum"] == 0
    assert defs["LocomotionParameters"]["properties"]["gait"]["enum"] == ["keyframe",
                                                                          "shape_pull"]


def test_shipped_configs_validate_against_the_schema():
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((ROOT / "configs" / "config.schema.json").read_text())
    for path in sorted((ROOT / "configs").glob("*.yaml")):
        jsonschema.validate(yaml.safe_load(path.read_text()), schema)
    bad = {"workspaces": ["w.yaml"], "planners": ["prt"], "parameters": {"alpha": -1}}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)


# ------------------------------------------------------------------ --set and --grid
def test_set_values_are_yaml():
    assert parse_set_options(("alpha=0.4", "prune_narrow=false", "ratio_band=[0.8, 1.2]",
                              "gait=keyframe", "x=")) == {
        "alpha": 0.4, "prune_narrow": False, "ratio_band": [0.8, 1.2], "gait": "keyframe",
        "x": None}


@pytest.mark.parametrize("setting, words", [
    ("alpha=!!python/object/apply:os.system [true]", ["unsupported YAML tag"]),
    ("alpha={a: 1, a: 2}", ["duplicate key"]),
    ("alpha=[1, 2", ["YAML syntax error"]),
    ("alpha=&a [*a]", ["alias"]),
    ("alpha=" + "[" * 1000 + "]" * 1000, ["nested too deeply"]),
    ("alpha=" + "9" * 5000, ["cannot read"]),
    ("alpha=a: [&x [1,1,1,1,1,1,1,1,1], &y [*x,*x,*x,*x,*x,*x,*x,*x,*x], "
     "&z [*y,*y,*y,*y,*y,*y,*y,*y,*y], &u [*z,*z,*z,*z,*z,*z,*z,*z,*z], "
     "&v [*u,*u,*u,*u,*u,*u,*u,*u,*u], &w [*v,*v,*v,*v,*v,*v,*v,*v,*v], "
     "[*w,*w,*w,*w,*w,*w,*w,*w,*w]]", ["aliases expand"]),
])
def test_set_uses_the_hardened_reader(setting, words):
    with pytest.raises(ConfigError) as info:
        parse_set_options((setting,))
    err = info.value
    assert err.field == "--set alpha" and "cannot parse value" in err.reason
    for w in words:
        assert w in err.reason, err.reason
    assert "\n" not in str(err)


@pytest.mark.parametrize("setting", ["alpha", "=1"])
def test_set_needs_name_and_value(setting):
    with pytest.raises(ConfigError, match="expected NAME=VALUE") as info:
        parse_set_options((setting,))
    assert info.value.field == "--set"


def test_grid_options():
    assert parse_grid_options(("alpha=0.3,0.5", "ratio_band=[[0.7,1.3],[0.8,1.2]]")) == {
        "alpha": [0.3, 0.5], "ratio_band": [[0.7, 1.3], [0.8, 1.2]]}
    assert parse_grid_options(()) == {}
    for item, field, words in [("alpha", "--grid", "expected NAME=V1,V2,..., got 'alpha'"),
                               ("alpha= ", "--grid", "expected NAME=V1,V2"),
                               ("alpha=[", "--grid alpha", "cannot parse values '['"),
                               ("alpha=[]", "--grid alpha", "needs a list of values, got '[]'"),
                               ("alpha=!!python/name:os.system x", "--grid alpha",
                                "unsupported YAML tag")]:
        with pytest.raises(ConfigError) as info:
            parse_grid_options((item,))
        assert info.value.field == field and words in info.value.reason, str(info.value)


def test_a_name_given_twice_on_the_command_line_is_refused():
    """``--grid alpha=0.3 --grid alpha=0.5`` ran alpha 0.5 alone (the last one won, silently);
    ``--set`` the same."""
    with pytest.raises(ConfigError) as info:
        parse_grid_options(("alpha=0.3", "mixing_factor=0.1", "alpha=0.5"))
    assert info.value.field == "--grid alpha"
    assert "alpha is given twice; give all its values in one --grid alpha=V1,V2" in str(
        info.value)
    with pytest.raises(ConfigError) as info:
        parse_set_options(("alpha=0.3", " alpha=0.5"))
    assert info.value.field == "--set alpha" and "given twice" in info.value.reason
