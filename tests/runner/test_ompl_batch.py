"""OMPL peers in the batch: parameters from the config and a sweep, result columns, no
locomotion simulation, and `simulate` refusing a disk-robot plan file."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest
from click.testing import CliRunner

from prtv_bench.cli import cli
from prtv_bench.errors import ConfigError
from prtv_bench.runner import expand_runs
from prtv_bench.runner.config import load_run_config
from prtv_bench.study import run_study

from .batch_testkit import ROOT, write_config

pytest.importorskip("ompl")

ZIGZAG = str(ROOT / "workspaces" / "ws2_zigzag.yaml")
PLANNERS = [
    {"name": "prt-v", "label": "PRT-V"},
    {"name": "ompl-rrtconnect", "label": "OMPL RRT-Connect"},
    {"name": "rrt-wide", "base": "ompl-rrt", "label": "OMPL RRT (r 0.3 m)",
     "parameters": {"disk_radius_m": 0.3, "range_m": 2, "min_nominal_length_m": 0.25}},
]


def _config(tmp_path, **fields):
    fields = {"planners": PLANNERS, "workspaces": ["open.yaml", ZIGZAG], "seeds": [0, 1],
              "time_limit_s": 30, "simulate": True, "plugins": [], **fields}
    return load_run_config(write_config(tmp_path, **fields))


def test_config_carries_validated_ompl_parameters(tmp_path):
    cfg = _config(tmp_path, parameters={"alpha": 0.4, "check_resolution_m": 0.04})
    prtv, rrtc, wide = cfg.planners
    assert prtv.ompl_params is None and prtv.params.alpha == 0.4
    assert rrtc.ompl_params.check_resolution_m == 0.04 and rrtc.ompl_params.disk_radius_m is None
    assert (wide.ompl_params.disk_radius_m, wide.ompl_params.range_m) == (0.3, 2.0)
    assert wide.params.min_nominal_length_m == 0.25 and wide.params.alpha == 0.4
    specs = expand_runs(cfg)
    assert {s.ompl_params for s in specs if s.planner == "rrt-wide"} == {wide.ompl_params}
    assert all(s.ompl_params is None for s in specs if s.planner == "prt-v")
    # an OMPL planner's plans are never simulated, even with simulate: true
    assert {s.planner for s in specs if s.simulate} == {"prt-v"}
    assert "ompl_parameters" in wide.to_dict() and "ompl_parameters" not in prtv.to_dict()


@pytest.mark.parametrize("planner, field, words", [
    ({"name": "x", "base": "ompl-rrt", "parameters": {"disk_radius_m": -1}},
     "planners[0].parameters.disk_radius_m", ["positive number"]),
    ({"name": "x", "base": "ompl-rrt", "parameters": {"simplify": "maybe"}},
     "planners[0].parameters.simplify", ["shortcut, ompl, none"]),
    ({"name": "x", "base": "ompl-rrt", "parameters": {"alfa": 1}},
     "planners[0].parameters.alfa", ["unknown parameter"]),
    ({"name": "prt", "parameters": {"disk_radius_m": 0.2}},
     "planners[0].parameters.disk_radius_m", ["only ompl-* planners"]),
])
def test_bad_ompl_parameters_are_one_line_naming_file_and_field(tmp_path, planner, field,
                                                                 words):
    path = write_config(tmp_path, planners=[planner], workspaces=["open.yaml"], plugins=[])
    with pytest.raises(ConfigError) as info:
        load_run_config(path)
    err = info.value
    assert err.file == str(path) and err.field == field, str(err)
    assert "\n" not in str(err) and all(w in str(err) for w in words), str(err)


def test_batch_rows_of_ompl_runs(tmp_path):
    cfg = _config(tmp_path)
    res = run_study(cfg, out=tmp_path / "o", jobs=2, figures=True)
    assert res.complete and res.total == 3 * 2 * 2
    df = pd.read_parquet(tmp_path / "o" / "runs.parquet")
    assert set(df["status"]) == {"solved"}
    ompl = df[df["planner"] != "prt-v"]
    # steps = waypoints, path_length_m = the disk path's length (not NaN)
    assert (ompl["steps"] >= 2).all() and (ompl["path_length_m"] > 10).all()
    assert ompl["min_nominal_length"].isna().all()
    # OMPL parameters as param_ columns; disk radius resolved
    wide = df[df["planner"] == "rrt-wide"]
    assert (wide["param_disk_radius_m"] == 0.3).all()
    assert (wide["param_ompl_range_m"] == 2.0).all()
    assert (wide["param_min_nominal_length_m"] == 0.25).all()
    assert set(wide["param_ompl_planner"]) == {"RRT"}
    rrtc = df[df["planner"] == "ompl-rrtconnect"]
    assert rrtc["param_disk_radius_m"].between(0.135, 0.136).all()
    assert rrtc["param_ompl_disk_radius_m"].isna().all()
    assert set(rrtc["param_ompl_simplify"]) == {"ompl"}
    assert df.loc[df.planner == "prt-v", "param_disk_radius_m"].isna().all()
    # no simulation for the disk robot, and no error for it either
    assert ompl["locomotion_feasible"].isna().all() and (ompl["locomotion_error"] == "").all()
    assert (ompl["error"] == "").all()
    assert df.loc[df.planner == "prt-v", "locomotion_feasible"].notna().all()
    # plan files: waypoints of the disk robot; the pictures are PRT-V's
    plan = json.loads((tmp_path / "o" / wide["plan_file"].iloc[0]).read_text())
    assert plan["robot"] == {"model": "disk", "radius_m": 0.3} and len(plan["waypoints"]) >= 2
    assert (tmp_path / "o" / "figures" / "plan_ws2_zigzag.png").is_file()
    # Table I: the OMPL rows beside PRT-V
    table = (tmp_path / "o" / "table1.md").read_text()
    # a peer's column names the disk radius it planned for (the user's label is kept)
    assert ("| PRT-V | OMPL RRT-Connect (disk r = 0.1355 m) | OMPL RRT (r 0.3 m) (disk r = "
            "0.3000 m) |") in table


def test_sweep_over_the_disk_radius(tmp_path):
    cfg = _config(tmp_path, workspaces=["open.yaml"], seeds=[0], simulate=False,
                  sweep={"grid": {"disk_radius_m": [0.15, 0.4]}})
    assert [p.id for p in cfg.grid_points()] == ["disk_radius_m=0.15", "disk_radius_m=0.4"]
    res = run_study(cfg, out=tmp_path / "o", jobs=2, figures=False)
    assert res.complete and res.total == 2 * 3
    df = pd.read_parquet(tmp_path / "o" / "runs.parquet")
    for point, radius in (("disk_radius_m=0.15", 0.15), ("disk_radius_m=0.4", 0.4)):
        at = df[df["grid_point"] == point]
        assert set(at["planner"]) == {"prt-v", "ompl-rrtconnect", "rrt-wide"}
        # the grid point wins over the planner's own disk_radius_m (0.3)
        assert (at.loc[at.planner != "prt-v", "param_disk_radius_m"] == radius).all()
        assert at.loc[at.planner == "prt-v", "param_disk_radius_m"].isna().all()
    summary = pd.read_csv(tmp_path / "o" / "table1.csv")
    assert len(summary) == 2 * 3


def test_cli_grid_over_an_ompl_parameter_is_validated(tmp_path):
    path = write_config(tmp_path, planners=PLANNERS, workspaces=["open.yaml"], plugins=[])
    res = CliRunner().invoke(cli, ["sweep", str(path), "--out", str(tmp_path / "x"), "--grid",
                                   "disk_radius_m=0.2,-1"])
    assert res.exit_code == 2 and "--grid.disk_radius_m[1]" in res.output, res.output
    only_truss = write_config(tmp_path, name="t.yaml", planners=["prt-v"],
                              workspaces=["open.yaml"], plugins=[])
    res = CliRunner().invoke(cli, ["sweep", str(only_truss), "--out", str(tmp_path / "y"),
                                   "--grid", "disk_radius_m=0.2"])
    assert res.exit_code == 2 and "no planner of this config is an ompl-*" in res.output


def test_simulate_refuses_an_ompl_plan_file(tmp_path):
    runner = CliRunner()
    plan = tmp_path / "disk.json"
    res = runner.invoke(cli, ["plan", ZIGZAG, "--planner", "ompl-rrtconnect", "--seed", "0",
                              "--out", str(plan)])
    assert plan.is_file(), res.output
    res = runner.invoke(cli, ["simulate", str(plan), "--report", str(tmp_path / "r.json")])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and "disk-robot plan" in lines[0] and str(plan) in lines[0]
    assert "Traceback" not in res.output and not (tmp_path / "r.json").exists()


def test_shipped_peers_config_loads():
    cfg = load_run_config(ROOT / "configs" / "peers.yaml")
    ompl = [p for p in cfg.planners if p.is_ompl]
    assert [p.name for p in ompl] == ["ompl-rrtconnect", "ompl-rrt", "ompl-prm",
                                      "ompl-kpiece1"]
    assert all(p.ompl_params is not None for p in ompl)
    assert cfg.n_runs() == 7 * 100
    radius = ompl[0].ompl_params.resolve_disk_radius(ompl[0].params)
    assert math.isclose(radius, 0.2 / math.sqrt(3) + 0.02)
    assert [p.name for p in cfg.planners if cfg.simulates(p.name)] == [
        "prt", "prt-stopover", "prt-v"]
