"""Planner parameters are inputs too (``--set`` on the command line, ``parameters:`` in a
run config): an absurd value is refused in one line (exit 2) or the plan ends with a clear
status within its time limit; it never crashes the planner or exhausts memory."""

from __future__ import annotations

import pytest

from .test_workspace_files import SHIPPED_TEXTS, check_plan_cli

WS3 = SHIPPED_TEXTS["ws3_two_passages.yaml"]
BIG = "1" + "0" * 400

#: refused at once, or (today) crashing at once: cheap enough for CI
SETTINGS = [
    f"alpha={BIG}",                       # an int no float can hold
    f"max_iterations_min={BIG}",
    "alpha=.nan",
    "alpha=-.inf",
    "boundary_spacing_m=1.0e-9",          # 1e11 reference points
    "resample_spacing_m=1.0e-9",          # 1e10 path samples
    "border_margin_m=1.0e+300",           # an infinite virtual border
    "profile_smoothing_m=1.0e+300",       # a window of 1e300 samples
    "alpha=1e3",                          # YAML 1.1 text: refused with a hint
    "alpha=[1, 2]",
    "alpha=!!timestamp x",                # PyYAML raises AttributeError, not YAMLError
    "alpha=" + "9" * 5000,                # more digits than int() may parse
    "alpha=!!python/object/apply:os.system [true]",
    "nonexistent=1",
    "=1",
    "alpha",
]
#: accepted and planned with until the time limit: slow
PLANNED_SETTINGS = [
    "initial_nominal_length_m=1.0e+300",
    "fixed_nominal_length_m=1.0e-300",
    "max_nominal_length_m=1.0e+300",
    "ratio_band=[1.0e-300, 1.0e+300]",
    "n_step_initial=1000000000000",
    "max_tree_size=1",
    "mixing_factor=1",
    "distortion_margin_ratio=0.49",
]


PRT_SETTINGS = ["fixed_nominal_length_m=1.0e-300", "max_tree_size=1",
                "ratio_band=[1.0e-300, 1.0e+300]", "distortion_margin_ratio=0.49"]


def _cases(pairs: list[tuple[str, str]]):
    return pytest.mark.parametrize(
        "planner,setting", pairs,
        ids=[f"{p}:{s if len(s) <= 40 else s[:12] + '...'}" for p, s in pairs])


@_cases([("prt-v", s) for s in SETTINGS] + [("prt", f"alpha={BIG}")])
def test_absurd_parameter_is_refused_or_harmless(setting, planner):
    check_plan_cli(WS3, planner, extra_args=("--set", setting), names_file=False)


@pytest.mark.slow
@_cases([("prt-v", s) for s in PLANNED_SETTINGS] + [("prt", s) for s in PRT_SETTINGS])
def test_absurd_parameter_that_plans_stays_in_time(setting, planner):
    check_plan_cli(WS3, planner, extra_args=("--set", setting), names_file=False)
