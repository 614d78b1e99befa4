"""Every run config, however wrong, loads into a RunConfig or raises the project's own
InputError (one line naming the file); ``prtv-bench run BADCONFIG`` exits 2 with that one
line, never a traceback, never a hang."""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner
from hypothesis import strategies as st

from prtv_bench.cli import cli
from prtv_bench.errors import InputError
from prtv_bench.runner.config import MAX_RUNS, RunConfig, load_run_config

from . import strategies as hs
from .common import QUICK_CONFIG, ROOT, assert_clean_exit, cli_summary, twin
from .isolate import run_forked

QUICK_TEXT = QUICK_CONFIG.read_text(encoding="utf-8")
QUICK = yaml.safe_load(QUICK_TEXT)
#: loading a config (validating it and every world it names) must not take longer
LOAD_BUDGET_S = 20.0


def _check_loaded(cfg: RunConfig) -> None:
    import json
    import math

    assert isinstance(cfg, RunConfig)
    assert 1 <= cfg.n_runs() <= MAX_RUNS
    assert math.isfinite(cfg.time_limit_s) and cfg.time_limit_s > 0
    assert cfg.seeds and all(isinstance(s, int) and s >= 0 for s in cfg.seeds)
    assert cfg.jobs is None or cfg.jobs >= 1
    json.dumps(cfg.to_dict(), allow_nan=False, default=str)
    cfg.fingerprint()


def _load_then_cli(folder: str, path: str) -> dict:
    """In a forked child: load the config; when that fails, also run ``prtv-bench run`` on
    it (it must fail the same way, with one line and exit 2). A config that loads is not
    run (that is the runner's business, and would take minutes)."""
    os.chdir(folder)
    t0 = time.perf_counter()
    try:
        cfg = load_run_config(path)
    except InputError as err:
        took = time.perf_counter() - t0
        summary = cli_summary(CliRunner().invoke(
            cli, ["run", path, "--jobs", "1", "--out", str(Path(folder) / "results"), "-q"],
            catch_exceptions=True))
        return {"loaded": False, "message": str(err), "took": took, "cli": summary}
    took = time.perf_counter() - t0
    _check_loaded(cfg)
    return {"loaded": True, "took": took}


def check_config_text(text: str | bytes, budget_s: float = LOAD_BUDGET_S) -> dict:
    with tempfile.TemporaryDirectory() as d:
        # the config's ../workspaces/ paths find copies of the shipped workspaces
        shutil.copytree(ROOT / "workspaces", Path(d) / "workspaces")
        (Path(d) / "configs").mkdir()
        path = Path(d) / "configs" / "cfg.yaml"
        sentinel = Path(d) / "pwned"
        data = hs.with_sentinel(text, str(sentinel))
        if isinstance(data, bytes):
            path.write_bytes(data)
        else:
            path.write_text(data, encoding="utf-8", errors="surrogatepass")
        outcome = run_forked(_load_then_cli, d, str(path), timeout_s=budget_s + 5)
        assert outcome.kind == "returned", f"config: {outcome.describe()}"
        res = outcome.value
        assert res["took"] <= budget_s, f"loading the config took {res['took']:.1f} s"
        assert not sentinel.exists(), "a YAML tag ran code"
        if not res["loaded"]:
            msg = res["message"]
            assert "\n" not in msg and "\r" not in msg, f"multi-line message: {msg!r}"
            assert msg.split(": ", 1)[0].endswith((".yaml", ".yml", "(packaged)")) \
                or msg.startswith("/"), f"no file named in {msg!r}"
            assert_clean_exit(res["cli"], ok_codes=(2,))
            assert not (Path(d) / "results").exists(), "a failed run wrote its folder"
        return res




@st.composite
def config_texts(draw):
    how = draw(st.sampled_from(["spec", "spec", "text", "both"]))
    text: str | bytes = QUICK_TEXT
    if how in ("spec", "both"):
        doc = draw(hs.mutated(QUICK))
        if isinstance(doc, dict):
            doc.pop("plugins", None)
        text = hs.dump_yaml(doc)
    if how in ("text", "both"):
        text = draw(hs.mutated_text(text))
    return text


def _config_mutant(text):
    check_config_text(text)


test_mutated_run_configs, test_mutated_run_configs_soak = twin(
    _config_mutant, ci=15, slow=300, text=config_texts())


# ------------------------------------------------------------------ explicit cases
def _with(**changes) -> str:
    doc = yaml.safe_load(QUICK_TEXT)
    doc.update(changes)
    return yaml.safe_dump(doc)


EXPLICIT = {
    "sweep_grid_of_8e6_points": _with(sweep={"grid": {
        "alpha": [0.1 + i * 1e-3 for i in range(200)],
        "mixing_factor": [i / 1000 for i in range(200)],
        "threshold_margin_k": [1 + i / 100 for i in range(200)]}}),
    "alpha_of_400_digits": _with(parameters={"alpha": 10**400}),
    "planner_alpha_of_400_digits": _with(planners=[{"name": "prt-v", "parameters": {
        "alpha": 10**400}}]),
    "time_limit_nan": QUICK_TEXT.replace("time_limit_s: 30", "time_limit_s: .nan"),
    "seeds_count_huge": QUICK_TEXT.replace("seeds: [0, 1]", "seeds: {count: 100000}"),
    "timestamp_tag": QUICK_TEXT.replace("root_seed: 0", "root_seed: !!timestamp x"),
    "bad_date": QUICK_TEXT.replace("root_seed: 0", "root_seed: 2001-13-45"),
    "int_of_5000_digits": QUICK_TEXT.replace("root_seed: 0", "root_seed: " + "9" * 5000),
    "python_tag": QUICK_TEXT.replace(
        "root_seed: 0", f'root_seed: !!python/object/apply:os.system ["touch '
                        f'{hs.SENTINEL_PLACEHOLDER}"]'),
    "alias_bomb": hs.BILLION_LAUGHS.lstrip("\n") + QUICK_TEXT.replace(
        "seeds: [0, 1]", "seeds: *l8"),
    "workspace_path_escapes": QUICK_TEXT.replace("../workspaces/ws2_zigzag.yaml",
                                                 "../../../../../../etc/passwd"),
    "workspace_path_is_dir": QUICK_TEXT.replace("../workspaces/ws2_zigzag.yaml",
                                                "../workspaces"),
}


@pytest.mark.parametrize("name", sorted(EXPLICIT))
def test_explicit_configs(name):
    """Each is a few kB and wrong: refused with one line within 2 s."""
    res = check_config_text(EXPLICIT[name], budget_s=2.0)
    assert not res["loaded"], f"{name} loaded"
