"""Run config validation (docs/formats.md §2): what loads, and one clear line for what does not."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from prtv_bench.cli import cli
from prtv_bench.errors import ConfigError, WorkspaceError
from prtv_bench.runner import expand_runs
from prtv_bench.runner.config import config_json_schema, load_run_config

from .batch_testkit import ROOT, config_dict, write_config, write_workspaces


def _write(tmp_path: Path, text: str) -> Path:
    write_workspaces(tmp_path)
    p = tmp_path / "c.yaml"
    p.write_text(text)
    return p


def test_minimal_config_and_defaults(tmp_path):
    p = _write(tmp_path, "workspaces: [open.yaml]\nplanners: [prt-v]\n")
    cfg = load_run_config(p)
    assert cfg.name == "c"
    assert cfg.seeds == (0,)
    assert cfg.time_limit_s == 1200.0
    assert cfg.jobs is None and cfg.resolved_jobs() >= 1
    assert cfg.simulate is True
    assert cfg.workspaces[0].name == "open" and cfg.workspaces[0].conditions == (None,)
    assert cfg.planners[0].params.alpha == 0.5          # the paper's default
    assert cfg.out_dir() == Path("results") / "c"


def test_full_config_resolves(tmp_path):
    p = write_config(tmp_path, planners=[
        "fake", {"name": "v", "base": "fake", "label": "fake (alpha 0.4)",
                 "parameters": {"alpha": 0.4}}],
        parameters={"mixing_factor": 0.2}, seeds={"count": 3, "start": 5},
        sweep={"grid": {"alpha": [0.3, 0.6], "prune_narrow": [True, False]}})
    cfg = load_run_config(p)
    v = cfg.planner("v")
    assert (v.base, v.label, v.params.alpha, v.params.mixing_factor) == \
        ("fake", "fake (alpha 0.4)", 0.4, 0.2)
    assert cfg.seeds == (5, 6, 7)
    assert cfg.workspaces[1].conditions == (0, 1)
    points = cfg.grid_points()
    assert [pt.id for pt in points] == [
        "alpha=0.3,prune_narrow=true", "alpha=0.3,prune_narrow=false",
        "alpha=0.6,prune_narrow=true", "alpha=0.6,prune_narrow=false"]
    specs = expand_runs(cfg)
    assert len(specs) == cfg.n_runs() == 4 * 2 * 3 * 3
    # the grid point wins over the planner's own parameters
    assert {s.params.alpha for s in specs if s.planner == "v"} == {0.3, 0.6}


@pytest.mark.parametrize("text, field, words", [
    ("workspaces: [open.yaml]\nplanners: [prt]\ntime_limt_s: 5\n", "time_limt_s",
     ["unknown key", "time_limit_s", "line 3"]),
    ("workspaces: [open.yaml]\nplanners: [prt-q]\n", "planners[0]",
     ["unknown planner 'prt-q'", "prt-v"]),
    ("workspaces: [open.yaml]\nplanners:\n  - name: x\n    base: nope\n", "planners[0].base",
     ["unknown planner 'nope'", "line 4"]),
    ("workspaces: [open.yaml]\nplanners:\n  - name: prt-v\n    parameters: {alpha: -1}\n",
     "planners[0].parameters.alpha", ["must be > 0"]),
    ("workspaces: [open.yaml]\nplanners:\n  - name: prt-v\n    parameters: {alfa: 1}\n",
     "planners[0].parameters.alfa", ["unknown parameter"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\ntime_limit_s: fast\n", "time_limit_s",
     ["must be a number"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\ntime_limit_s: 0\n", "time_limit_s",
     ["must be > 0"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\ntime_limit_s: .inf\n", "time_limit_s",
     ["finite"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\njobs: 0\n", "jobs",
     ["positive integer or 'auto'"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\njobs: many\n", "jobs",
     ["positive integer or 'auto'"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nseeds: [1, 1]\n", "seeds", ["duplicate"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nseeds: []\n", "seeds", ["at least one seed"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nseeds: {count: 0}\n", "seeds.count",
     ["must be >= 1"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nseeds: {n: 3}\n", "seeds.n",
     ["unknown key", "count, start"]),
    ("workspaces: [{path: open.yaml, conditions: [1]}]\nplanners: [prt]\n",
     "workspaces[0].conditions", ["only for generated"]),
    ("workspaces: [missing.yaml]\nplanners: [prt]\n", "workspaces[0]", ["not found"]),
    ("workspaces: []\nplanners: [prt]\n", "workspaces", ["must not be empty"]),
    ("planners: [prt]\n", "workspaces", ["missing required key"]),
    ("workspaces: [open.yaml]\nplanners: [prt, prt]\n", "planners[1].name", ["duplicate"]),
    ("workspaces: [open.yaml]\nplanners: [{name: \"a\\nb\", base: prt}]\n",
     "planners[0].name", ["must be printable"]),
    ("workspaces: [{path: open.yaml, name: \"w\\tx\"}]\nplanners: [prt]\n",
     "workspaces[0].name", ["must be printable"]),
    ("workspaces: [open.yaml, open.yaml]\nplanners: [prt]\n", "workspaces[1]",
     ["duplicate workspace name"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nsweep: {grid: {alpha: [0.3, 0]}}\n",
     "sweep.grid.alpha[1]", ["must be > 0"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nsweep: {grid: {beta: [1]}}\n",
     "sweep.grid.beta", ["unknown parameter"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nsweep: {grid: {alpha: []}}\n",
     "sweep.grid.alpha", ["must not be empty"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nsimulate: [prt-v]\n", "simulate[0]",
     ["not a planner of this config"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nsimulate: sometimes\n", "simulate",
     ["true, false or a list"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nlocomotion: {max_member_speed_m_s: -1}\n",
     "locomotion.max_member_speed_m_s", ["must be > 0"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nplugins: [no_such_module_xyz]\n",
     "plugins[0]", ["cannot import plugin"]),
    # OMPL parameters (no ompl package needed to validate them)
    ("workspaces: [open.yaml]\nplanners: [prt]\nparameters: {disk_radius_m: 0.2}\n",
     "parameters.disk_radius_m", ["no planner of this config is an ompl-* planner", "line 3"]),
    ("workspaces: [open.yaml]\nplanners: [ompl-rrt]\nparameters: {range_m: 0}\n",
     "parameters.range_m", ["positive number"]),
    ("workspaces: [open.yaml]\nplanners: [prt, ompl-rrt]\nsimulate: [prt, ompl-rrt]\n",
     "simulate[1]", ["disk robot", "no truss locomotion"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nsweep: {grid: {simplify: [none]}}\n",
     "sweep.grid.simplify", ["no planner of this config is an ompl-* planner"]),
    ("workspaces: [open.yaml]\nplanners: [prt-v]\nsweep: {grid: {va_max_step_ratio: [1.05, "
     "1.1]}}\n", "sweep.grid.va_max_step_ratio", ["no planner of this config is prt-va"]),
    ("workspaces: [open.yaml]\nplanners:\n  - {name: fast, base: prt-v, label: prt-v}\n"
     "  - {name: prt-v, label: slow}\n", "planners[0].label",
     ["label 'prt-v' is the name of planners[1]", "line 3"]),
    ("workspaces: [open.yaml]\nplanners: [ompl-rrt]\nsweep: {grid: {disk_radius_m: [0.2, "
     "-1]}}\n", "sweep.grid.disk_radius_m[1]", ["positive number"]),
    # backend
    ("workspaces: [open.yaml]\nplanners: [prt]\nbackend: slurm\n", "backend",
     ["'local' or 'dask'", "line 3"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nbackend: {name: dask, adress: x}\n",
     "backend.adress", ["unknown key", "scheduler"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nbackend: {name: local, scheduler: "
     "\"tcp://h:1\"}\n", "backend.scheduler", ["only for the dask backend"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nbackend: {name: dask, scheduler: \"a b\"}\n",
     "backend.scheduler", ["scheduler address"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nbackend: {name: dask, connect_timeout_s: 0}\n",
     "backend.connect_timeout_s", ["must be > 0"]),
])
def test_bad_configs(tmp_path, text, field, words):
    p = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_run_config(p)
    err = info.value
    assert err.file == str(p)
    assert err.field == field, str(err)
    for w in words:
        assert w in str(err), str(err)
    assert "\n" not in str(err)


@pytest.mark.parametrize("text, words", [
    ("workspaces: [open.yaml]\nplanners: [prt]\n\"bad\\nkey\": 1\n", ["unknown key",
                                                                      "'bad\\nkey'"]),
    ("", ["empty file"]),
    ("- just\n- a list\n", ["top level must be a mapping"]),
    ("workspaces: [open.yaml\nplanners: [prt]\n", ["YAML syntax error", "line"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nplanners: [prt-v]\n", ["duplicate key"]),
    ("workspaces: [open.yaml]\nplanners: [prt]\nout: !!python/object/apply:os.system [ls]\n",
     ["unsupported YAML tag"]),
])
def test_unreadable_configs(tmp_path, text, words):
    p = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_run_config(p)
    for w in words:
        assert w in str(info.value)
    assert "\n" not in str(info.value)


def test_bad_workspace_is_named(tmp_path):
    write_workspaces(tmp_path)
    (tmp_path / "bad.yaml").write_text("bounds: {x: [0, 10], y: [10, 0]}\nstart: [1, 1]\n"
                                       "goal: [2, 2]\n")
    p = tmp_path / "c.yaml"
    p.write_text("workspaces: [bad.yaml]\nplanners: [prt]\n")
    with pytest.raises(WorkspaceError) as info:
        load_run_config(p)
    assert "bad.yaml" in str(info.value) and "bounds.y" in str(info.value)


def test_cli_bad_config_exits_2_with_one_line(tmp_path):
    p = _write(tmp_path, "workspaces: [open.yaml]\nplanners: [prt]\nseeds: [-1]\n")
    res = CliRunner().invoke(cli, ["run", str(p), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and "seeds[0]" in lines[0] and "must be >= 0" in lines[0]
    assert "Traceback" not in res.output
    assert not (tmp_path / "o").exists()


def test_cli_overrides_are_validated(tmp_path):
    cfg = load_run_config(write_config(tmp_path))
    assert cfg.with_overrides(time_limit_s=2.5, jobs=3).time_limit_s == 2.5
    with pytest.raises(ConfigError, match="--grid"):
        cfg.with_overrides(grid={"mixing_factor": [2.0]})


def test_plugins_from_environment(tmp_path, monkeypatch):
    from .batch_testkit import PLUGIN

    monkeypatch.setenv("PRTV_BENCH_PLUGINS", str(PLUGIN))
    data = config_dict(planners=["fake-slow"])
    del data["plugins"]
    write_workspaces(tmp_path)
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(data))
    cfg = load_run_config(p)
    assert str(PLUGIN) in cfg.plugins


def test_spawn_keys_depend_on_identity_not_position(tmp_path):
    small = load_run_config(write_config(tmp_path, name="a.yaml", planners=["fake"]))
    big = load_run_config(write_config(tmp_path, name="b.yaml", planners=[
        {"name": "other", "base": "fake"}, "fake"], seeds=[7, 0, 1, 2]))
    keys_small = {s.run_id: (s.entropy, s.spawn_key) for s in expand_runs(small)}
    keys_big = {s.run_id: (s.entropy, s.spawn_key) for s in expand_runs(big)}
    assert keys_small.items() <= keys_big.items()
    assert len({k for _, k in keys_big.values()}) == len(keys_big)   # all distinct


def test_fingerprint_ignores_jobs_and_out_but_not_results(tmp_path):
    cfg = load_run_config(write_config(tmp_path))
    assert cfg.with_overrides(jobs=7, out="elsewhere").fingerprint() == cfg.fingerprint()
    assert cfg.with_overrides(time_limit_s=9).fingerprint() != cfg.fingerprint()


def test_backend_section_and_overrides(tmp_path):
    cfg = load_run_config(write_config(tmp_path))
    assert cfg.backend.name == "local" and cfg.backend.scheduler is None
    dask_cfg = load_run_config(write_config(
        tmp_path, name="d.yaml", backend={"name": "dask", "scheduler": "tcp://10.0.0.5:8786",
                                          "connect_timeout_s": 5}))
    assert (dask_cfg.backend.name, dask_cfg.backend.scheduler,
            dask_cfg.backend.connect_timeout_s) == ("dask", "tcp://10.0.0.5:8786", 5.0)
    assert load_run_config(write_config(tmp_path, name="s.yaml", backend="dask")) \
        .backend.scheduler is None
    # the backend never changes the fingerprint: a batch resumes on either backend
    assert dask_cfg.fingerprint() == cfg.fingerprint()
    assert dask_cfg.to_dict()["backend"]["scheduler"] == "tcp://10.0.0.5:8786"
    # command line: --scheduler alone selects dask; --backend local drops the address
    over = cfg.with_overrides(scheduler="tcp://127.0.0.1:8786")
    assert (over.backend.name, over.backend.scheduler) == ("dask", "tcp://127.0.0.1:8786")
    assert dask_cfg.with_overrides(backend="local").backend.scheduler is None
    assert dask_cfg.with_overrides(backend="dask").backend.scheduler == "tcp://10.0.0.5:8786"
    with pytest.raises(ConfigError, match="only for --backend dask"):
        cfg.with_overrides(backend="local", scheduler="tcp://h:1")
    with pytest.raises(ConfigError, match="--scheduler"):
        cfg.with_overrides(scheduler="  ")


def test_ompl_parameters_split_per_planner(tmp_path):
    cfg = load_run_config(write_config(tmp_path, planners=[
        "prt-v", {"name": "r", "base": "ompl-rrt", "parameters": {"disk_radius_m": 0.3,
                                                                  "alpha": 0.4}}],
        parameters={"mixing_factor": 0.2, "simplify": "none"}, simulate=True))
    prtv, r = cfg.planners
    assert prtv.ompl_params is None and prtv.overrides == {"mixing_factor": 0.2}
    assert (r.ompl_params.disk_radius_m, r.ompl_params.simplify) == (0.3, "none")
    assert (r.params.alpha, r.params.mixing_factor) == (0.4, 0.2)
    assert not cfg.simulates("r") and cfg.simulates("prt-v")


#: Fingerprints of the shipped configs. A results folder is resumed only by a config with
#: its fingerprint: changing these (by changing how configs are fingerprinted) makes every
#: existing results/<config> folder refuse to resume. Change them only on purpose.
#: (Changed with executable_steps, which adds planner parameters: runs planned before it
#: used the paper's literal step rules and are not the same runs; again with the
#: robustness switches and the prt-va parameters, and table1.yaml gained prt-va.)
SHIPPED_FINGERPRINTS = {
    "table1.yaml": "e66d667aab24541d8024ae0d972f74abb4256191300c3a906a0ac5c4422b0649",
    "quick.yaml": "fcec4a65725055691294d125a810363fa7511ff1d43e8bb74e975f7eb7e02cf3",
    "hard.yaml": "40d209c10ca635ed412a68554e83afb5e33ca9c91eb55e083c693da1afe3b59a",
    "sweep_alpha_mixing.yaml":
        "bb2654807123672aca43b58cb3403a5f4dc056ff6c862763b7d7a47864448e05",
}


@pytest.mark.parametrize("name", sorted(SHIPPED_FINGERPRINTS))
def test_shipped_config_fingerprints_are_stable(name):
    assert load_run_config(ROOT / "configs" / name).fingerprint() == \
        SHIPPED_FINGERPRINTS[name]


# ------------------------------------------------------------------ shipped configs
def test_shipped_configs_load():
    quick = load_run_config(ROOT / "configs" / "quick.yaml")
    assert [p.base for p in quick.planners] == ["prt", "prt-stopover", "prt-v"]
    assert [w.name for w in quick.workspaces] == ["ws1_random_circles", "ws2_zigzag",
                                                  "ws3_two_passages"]
    t1 = load_run_config(ROOT / "configs" / "table1.yaml")
    assert [w.name for w in t1.workspaces] == ["ws1_random_circles", "ws2_zigzag",
                                               "ws3_two_passages"]
    assert t1.workspaces[0].conditions == tuple(range(20)) and len(t1.seeds) == 5
    assert t1.time_limit_s == 1200
    per_planner = {}
    for s in expand_runs(t1):
        if s.workspace == "ws1_random_circles":
            per_planner[s.planner] = per_planner.get(s.planner, 0) + 1
    assert per_planner == {"prt": 100, "prt-stopover": 100, "prt-v": 100,
                           "prt-v-paper-steps": 100, "prt-v-noprune": 100, "prt-va": 100}
    assert t1.planner("prt-v-paper-steps").params.executable_steps is False
    assert t1.planner("prt-v").params.executable_steps is True
    assert t1.planner("prt-v-noprune").params.prune_narrow is False
    hard = load_run_config(ROOT / "configs" / "hard.yaml")
    assert len(hard.workspaces) == 8 and all(len(w.conditions) == 12 for w in hard.workspaces)
    assert [p.base for p in hard.planners] == ["prt", "prt-stopover", "prt-v", "prt-va"]
    assert t1.planner("prt-v").params.prune_narrow is True
    assert t1.planner("prt").params.fixed_nominal_length_m == 0.2
    sweep = load_run_config(ROOT / "configs" / "sweep_alpha_mixing.yaml")
    assert sweep.sweep.names == ["alpha", "mixing_factor"]
    assert len(sweep.grid_points()) == 25


def test_packaged_copies_are_byte_identical():
    data = ROOT / "prtv_bench" / "data"
    assert (data / "quick.yaml").read_bytes() == (ROOT / "configs" / "quick.yaml").read_bytes()
    for name in ("ws1_random_circles.yaml", "ws2_zigzag.yaml", "ws3_two_passages.yaml"):
        assert (data / "workspaces" / name).read_bytes() == \
            (ROOT / "workspaces" / name).read_bytes(), name


def test_packaged_default_config_uses_packaged_workspaces():
    cfg = load_run_config(None)
    assert cfg.name == "quick"
    for w in cfg.workspaces:
        assert Path(w.source).parent == ROOT / "prtv_bench" / "data" / "workspaces"
    assert cfg.fingerprint() == load_run_config(ROOT / "configs" / "quick.yaml").fingerprint()


# ------------------------------------------------------------------ schemas
def test_config_schema_lists_every_parameter():
    from prtv_bench.params import PlannerParams

    schema = config_json_schema()
    json.dumps(schema)
    assert schema["additionalProperties"] is False
    params = schema["$defs"]["PlannerParameters"]["properties"]
    assert set(params) == set(PlannerParams.names())
    assert params["alpha"]["default"] == 0.5 and "eq. (5)" in params["alpha"]["description"]
    assert {"workspaces", "planners", "seeds", "time_limit_s", "jobs", "sweep", "backend"} <= \
        set(schema["properties"])
    from prtv_bench.peers.ompl import OmplParams

    ompl = schema["$defs"]["OmplParameters"]["properties"]
    assert set(ompl) == set(OmplParams.names())
    assert ompl["disk_radius_m"]["type"] == ["number", "null"]
    both = schema["$defs"]["PlannerAndOmplParameters"]["properties"]
    assert set(both) == set(PlannerParams.names()) | set(OmplParams.names())
    assert set(schema["$defs"]["SweepModel"]["properties"]["grid"]["properties"]) == set(both)
    assert set(schema["$defs"]["BackendModel"]["properties"]) == {"name", "scheduler",
                                                                  "connect_timeout_s"}


def test_schema_command(tmp_path):
    runner = CliRunner()
    for kind in ("config", "workspace"):
        res = runner.invoke(cli, ["schema", kind])
        assert res.exit_code == 0, res.output
        assert json.loads(res.output)["type"] == "object"
    res = runner.invoke(cli, ["schema", "config", "--output", str(tmp_path / "s.json")])
    assert res.exit_code == 0 and json.loads((tmp_path / "s.json").read_text())
    assert CliRunner().invoke(cli, ["schema", "plan"]).exit_code == 2


def test_shipped_config_schema_is_up_to_date():
    shipped = json.loads((ROOT / "configs" / "config.schema.json").read_text())
    assert shipped == config_json_schema(), (
        "regenerate: prtv-bench schema config --output configs/config.schema.json")
    for name in ("quick.yaml", "table1.yaml", "sweep_alpha_mixing.yaml", "peers.yaml"):
        first = (ROOT / "configs" / name).read_text().splitlines()[0]
        assert first == "# yaml-language-server: $schema=config.schema.json"


def test_inline_workspaces(tmp_path):
    from .batch_testkit import DOTS_WS, OPEN_WS

    p = write_config(tmp_path, workspaces=[
        {"spec": OPEN_WS}, {"name": "dots2", "spec": DOTS_WS, "conditions": {"count": 3}}])
    cfg = load_run_config(p)
    assert [(w.name, w.conditions) for w in cfg.workspaces] == [("open", (None,)),
                                                                ("dots2", (0, 1, 2))]
    bad = write_config(tmp_path, name="bad.yaml", workspaces=[
        {"spec": {**OPEN_WS, "goal": [50, 50]}}])
    with pytest.raises(WorkspaceError, match=r"workspaces\[0\]\.spec\.goal"):
        load_run_config(bad)
    both = write_config(tmp_path, name="both.yaml",
                        workspaces=[{"path": "open.yaml", "spec": OPEN_WS}])
    with pytest.raises(ConfigError, match="exactly one of path"):
        load_run_config(both)


@pytest.mark.parametrize("spec, field", [
    ({"goal": [50, 50]}, r"workspaces\[1\]\.spec\.goal: "),             # a semantic check
    ({"bounds": [[0, 0], [12, 12]]}, r"workspaces\[1\]\.spec\.bounds: "),   # the structure
    ({"obstacles": [{"type": "circle", "center": [6, 6], "radius_m": 1}]},
     r"workspaces\[1\]\.spec\.obstacles\[0\]\.radius: "),
])
def test_a_bad_inline_workspace_names_the_config_file_and_its_entry(tmp_path, spec, field):
    """The error of an inline ``spec:`` said ``workspace: bounds: ...`` (neither the file
    nor the entry) when the structure was wrong."""
    from .batch_testkit import OPEN_WS

    bad = write_config(tmp_path, name="inline_bad.yaml",
                       workspaces=["open.yaml", {"spec": {**OPEN_WS, **spec}}])
    with pytest.raises(WorkspaceError) as info:
        load_run_config(bad)
    message = str(info.value)
    assert message.startswith(f"{bad}: "), message
    assert re.search(field, message), message
    assert re.search(r" \(line \d+\)", message), message     # as every config error


def test_a_bad_workspace_file_names_that_file(tmp_path):
    """The structure check of the conditions step said ``workspace: bounds: ...`` for a
    workspace file too."""
    (tmp_path / "flat.yaml").write_text("name: flat\nbounds: [[0, 0], [9, 9]]\n"
                                        "start: [1, 1]\ngoal: [8, 8]\n")
    bad = write_config(tmp_path, name="file_bad.yaml", workspaces=["flat.yaml"])
    with pytest.raises(WorkspaceError) as info:
        load_run_config(bad)
    assert str(info.value).startswith(f"{tmp_path / 'flat.yaml'}: bounds: must be a mapping")


def test_every_problem_of_a_config_is_reported_at_once_with_did_you_mean(tmp_path):
    write_workspaces(tmp_path)
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nworkspaces: [open.yaml]\nplanners: [prt-v]\nseeds: [0]\n"
                    "paramters: {alpha: 0.3}\ntime_limit: 3\njobs: many\n")
    with pytest.raises(ConfigError) as info:
        load_run_config(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: paramters: unknown key (allowed: ")
    assert "did you mean 'parameters'?" in message
    assert "(and 2 more problems: jobs: must be a positive integer or 'auto'" in message
    assert "time_limit: unknown key; did you mean 'time_limit_s'?" in message
