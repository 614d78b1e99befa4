"""Every plan file, however wrong, reads into a valid Plan or raises PlanFileError (one line
naming the file); ``prtv-bench simulate BADPLAN`` exits 0 or 2 with one line, never a
traceback, never a hang."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import strategies as st

from prtv_bench.cli import cli
from prtv_bench.errors import PlanFileError
from prtv_bench.params import PlannerParams
from prtv_bench.plan import read_plan
from prtv_bench.planners import run_planner
from prtv_bench.workspace.loader import workspace_from_spec

from . import strategies as hs
from .common import assert_clean_exit, assert_valid_plan, cli_summary, twin
from .isolate import run_forked

READ_BUDGET_S = 5.0
SIMULATE_BUDGET_S = 60.0


def _plan_dict(spec: dict, planner: str) -> dict:
    ws = workspace_from_spec(spec, source="base")
    plan = run_planner(ws, planner, PlannerParams(), np.random.default_rng(0), seed=0,
                       time_limit_s=10)
    return plan.to_dict()


SMALL_WORLD = {"name": "small", "bounds": {"x": [0, 10], "y": [0, 10]}, "start": [2, 2],
               "goal": [6, 5], "obstacles": [{"type": "circle", "center": [4, 7], "radius": 1}]}
SEALED_WORLD = {"name": "sealed", "bounds": {"x": [0, 20], "y": [0, 20]}, "start": [2, 2],
                "goal": [15, 15], "obstacles": [
                    {"type": "rectangle", "min": [12, 12], "max": [18, 13]},
                    {"type": "rectangle", "min": [12, 17], "max": [18, 18]},
                    {"type": "rectangle", "min": [12, 12], "max": [13, 18]},
                    {"type": "rectangle", "min": [17, 12], "max": [18, 18]}]}
BASE_PLANS = {
    "prt-v": _plan_dict(SMALL_WORLD, "prt-v"),
    "prt-stopover": _plan_dict(SMALL_WORLD, "prt-stopover"),
    "failed": _plan_dict(SEALED_WORLD, "prt-stopover"),
}
assert BASE_PLANS["prt-v"]["success"] and not BASE_PLANS["failed"]["success"]


def _read_checked(path: Path) -> None:
    t0 = time.perf_counter()
    try:
        plan = read_plan(path)
    except PlanFileError as err:
        msg = str(err)
        assert "\n" not in msg and "\r" not in msg, f"multi-line message: {msg!r}"
        assert msg.startswith(str(path)), msg
    else:
        assert_valid_plan(plan)
    finally:
        took = time.perf_counter() - t0
    assert took <= READ_BUDGET_S, f"reading took {took:.1f} s"


def _write(folder: str, text: str | bytes, name: str = "plan.json") -> Path:
    path = Path(folder) / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
    return path


@st.composite
def plan_texts(draw, bases=tuple(BASE_PLANS)):
    base = BASE_PLANS[draw(st.sampled_from(sorted(bases)))]
    how = draw(st.sampled_from(["spec", "spec", "text", "both"]))
    text: str | bytes = json.dumps(base)
    if how in ("spec", "both"):
        text = hs.dump_json(draw(hs.mutated(base)))
    if how in ("text", "both"):
        text = draw(hs.mutated_text(text))
    return text


def _read_mutant(text):
    with tempfile.TemporaryDirectory() as d:
        _read_checked(_write(d, text))


test_read_plan_on_mutated_plans, test_read_plan_on_mutated_plans_soak = twin(
    _read_mutant, ci=100, slow=500, text=plan_texts())


def _read_arbitrary(doc):
    with tempfile.TemporaryDirectory() as d:
        _read_checked(_write(d, hs.dump_json(doc)))


test_read_plan_on_arbitrary_json, test_read_plan_on_arbitrary_json_soak = twin(
    _read_arbitrary, ci=40, slow=200,
    doc=st.one_of(hs.values, st.fixed_dictionaries(
        {"planner": hs.values, "workspace_spec": hs.values, "polygons": hs.values},
        optional={k: hs.values for k in ("stopovers", "voronoi_path", "plan_time_s", "seed",
                                         "iterations", "parameters", "condition")})))


# ------------------------------------------------------------------ simulate BADPLAN
def _simulate_in(folder: str, args: list[str]) -> dict:
    import os

    os.chdir(folder)
    return cli_summary(CliRunner().invoke(cli, args, catch_exceptions=True))


def check_simulate_cli(text: str | bytes) -> dict:
    with tempfile.TemporaryDirectory() as d:
        path = _write(d, text)
        report = Path(d) / "report.json"
        outcome = run_forked(_simulate_in, d, ["simulate", str(path), "--report", str(report)],
                             timeout_s=SIMULATE_BUDGET_S)
        assert outcome.kind == "returned", f"simulate: {outcome.describe()}"
        summary = outcome.value
        assert_clean_exit(summary, mention=str(path))
        if summary["exit_code"] == 0:
            data = json.loads(report.read_text(encoding="utf-8"))
            assert isinstance(data.get("feasible"), bool)
        return summary


def _simulate_mutant(text):
    check_simulate_cli(text)


test_simulate_cli_on_mutated_plans, test_simulate_cli_on_mutated_plans_soak = twin(
    _simulate_mutant, ci=8, slow=100, text=plan_texts(bases=("prt-v", "failed")))


# ------------------------------------------------------------------ explicit cases
_BASE = {"planner": "prt", "workspace_spec": {}, "polygons": []}
_FEET = "[[0,0],[1,0],[0,1]]"
BIG = "1" + "0" * 400
EXPLICIT_PLANS = {
    "plan_time_is_text": json.dumps({**_BASE, "plan_time_s": "abc"}),
    "plan_time_is_null": json.dumps({**_BASE, "plan_time_s": None}),
    "plan_time_is_huge_int": f'{{"planner":"prt","workspace_spec":{{}},"polygons":[],'
                             f'"plan_time_s":{BIG}}}',
    "iterations_is_infinity": '{"planner":"prt","workspace_spec":{},"polygons":[],'
                              '"iterations":Infinity}',
    "iterations_is_text": json.dumps({**_BASE, "iterations": "x"}),
    "parameters_is_text": json.dumps({**_BASE, "parameters": "ab"}),
    "parameters_is_list": json.dumps({**_BASE, "parameters": [1, 2]}),
    "stopovers_is_a_number": json.dumps({**_BASE, "stopovers": 5}),
    "stopover_point_of_3": json.dumps({**_BASE, "stopovers": [
        {"point": [1, 2, 3], "desired_nominal_length": 1}]}),
    "stopover_length_nan": '{"planner":"prt","workspace_spec":{},"polygons":[],'
                           '"stopovers":[{"point":[1,2],"desired_nominal_length":NaN}]}',
    "workspace_spec_is_text": json.dumps({**_BASE, "workspace_spec": "x"}),
    "voronoi_path_3d": json.dumps({**_BASE, "voronoi_path": [[[1, 2]]]}),
    "voronoi_path_nan": '{"planner":"prt","workspace_spec":{},"polygons":[],'
                        '"voronoi_path":[[NaN,1]]}',
    "voronoi_path_huge_int": f'{{"planner":"prt","workspace_spec":{{}},"polygons":[],'
                             f'"voronoi_path":[[{BIG},2]]}}',
    "nominal_length_huge_int": f'{{"planner":"prt","workspace_spec":{{}},"polygons":'
                               f'[{{"feet":{_FEET},"nominal_length":{BIG}}}]}}',
    "foot_huge_int": f'{{"planner":"prt","workspace_spec":{{}},"polygons":'
                     f'[{{"feet":[[0,0],[1,0],[0,{BIG}]],"nominal_length":1}}]}}',
    "seed_of_5000_digits": '{"planner":"prt","workspace_spec":{},"polygons":[],"seed":'
                           + "9" * 5000 + "}",
    "seed_is_text": json.dumps({**_BASE, "seed": "three"}),
    "nested_100000_deep": "[" * 100_000 + "]" * 100_000,
    "not_utf8": b'{"planner":"\xff\xfe"}',
    "utf16": json.dumps(_BASE).encode("utf-16"),
}


@pytest.mark.parametrize("name", sorted(EXPLICIT_PLANS))
def test_read_plan_explicit(name, tmp_path):
    _read_checked(_write(str(tmp_path), EXPLICIT_PLANS[name]))


def _plan_with(**changes) -> str:
    d = json.loads(json.dumps(BASE_PLANS["prt-v"]))
    for key, fn in changes.items():
        for poly in d["polygons"]:
            poly[key] = fn(poly[key])
    return json.dumps(d)


EXPLICIT_SIMULATE = {
    "feet_1e300": _plan_with(feet=lambda f: [[x * 1e300 for x in p] for p in f]),
    "nominal_length_1e300": _plan_with(nominal_length=lambda _: 1e300),
    "nominal_length_1e-3": _plan_with(nominal_length=lambda _: 1e-3),
    "nominal_length_1e-320": _plan_with(nominal_length=lambda _: 1e-320),
    "stopovers_is_a_number": json.dumps({**BASE_PLANS["prt-v"], "stopovers": 5}),
    "plan_time_is_text": json.dumps({**BASE_PLANS["prt-v"], "plan_time_s": "abc"}),
    "workspace_spec_empty": json.dumps({**BASE_PLANS["prt-v"], "workspace_spec": {}}),
    "condition_is_text": json.dumps({**BASE_PLANS["prt-v"], "condition": "x"}),
}


@pytest.mark.parametrize("name", sorted(set(EXPLICIT_SIMULATE) - {"nominal_length_1e-3"}))
def test_simulate_explicit(name):
    check_simulate_cli(EXPLICIT_SIMULATE[name])


@pytest.mark.slow
def test_simulate_stalls_are_bounded():
    """Nominal lengths 1000 times smaller than the feet: every phase stalls to
    max_phase_steps; 13 polygons take ~10 s (bounded, but ~1 s per polygon)."""
    t0 = time.perf_counter()
    check_simulate_cli(EXPLICIT_SIMULATE["nominal_length_1e-3"])
    assert time.perf_counter() - t0 < SIMULATE_BUDGET_S


def test_simulate_a_directory_is_a_usage_error(tmp_path):
    summary = run_forked(_simulate_in, str(tmp_path), ["simulate", str(tmp_path)],
                         timeout_s=30).value
    assert summary["exit_code"] == 2 and summary["exception"] is None


def test_simulate_missing_file_is_one_line(tmp_path):
    summary = run_forked(_simulate_in, str(tmp_path), ["simulate", str(tmp_path / "nope.json")],
                         timeout_s=30).value
    assert_clean_exit(summary, ok_codes=(2,), mention="nope.json")
