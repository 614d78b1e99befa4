"""One planner registry: the polygon planners, the OMPL peers and plugins are all entries of
it; the peers are added lazily (no OMPL import with the registry) and ``planners`` and
``peers`` import each other only inside functions."""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from prtv_bench import planners
from prtv_bench.errors import ConfigError
from prtv_bench.params import PlannerParams
from prtv_bench.peers.ompl import OMPL_PLANNERS
from prtv_bench.plan import SOLVED, Plan
from prtv_bench.planners import (
    OWN_PLANNERS,
    PAPER_PLANNERS,
    PlannerEntry,
    planner_entry,
    planner_names,
    register_planner,
    run_planner,
    takes_ompl_params,
)

PACKAGE = Path(planners.__file__).resolve().parent


def test_polygon_planners_and_ompl_peers_are_entries_of_the_one_registry():
    names = planner_names()
    assert len(names) == len(set(names))
    for name in [*PAPER_PLANNERS, "prt-va"]:
        entry = planner_entry(name)
        assert isinstance(entry, PlannerEntry) and entry.name == name
        assert entry.kind == "polygon" and entry.param_set == "planner"
        assert not takes_ompl_params(name)
    assert set(OWN_PLANNERS) == {"prt-va"}
    for name in OMPL_PLANNERS:
        entry = planner_entry(name)
        assert isinstance(entry, PlannerEntry) and entry.name == name
        assert entry.kind == "peer" and entry.param_set == "ompl"
        # the registry's description of a peer adds the disk robot it plans for
        assert entry.description.startswith(OMPL_PLANNERS[name].description)
        assert "disk robot of radius" in entry.description
        assert takes_ompl_params(name)
    assert planner_names("polygon") == ["prt", "prt-stopover", "prt-v", "prt-va"]
    assert planner_names("peer") == list(OMPL_PLANNERS)
    assert names[:len(PAPER_PLANNERS) + 1 + len(OMPL_PLANNERS)] == [
        *PAPER_PLANNERS, "prt-va", *OMPL_PLANNERS]


def test_a_plugin_registered_at_runtime_is_an_ordinary_entry(empty_world):
    calls = []

    def plugin(workspace, params, rng, *, seed=None, time_limit_s=None):
        calls.append((seed, time_limit_s))
        return Plan(planner="test-registry-plugin", workspace=workspace.name, seed=seed,
                    success=True, status=SOLVED, plan_time_s=0.0,
                    workspace_spec=workspace.to_spec(), parameters=params.to_dict())

    assert "test-registry-plugin" not in planner_names()
    register_planner("test-registry-plugin", plugin, description="a test plugin")
    try:
        entry = planner_entry("test-registry-plugin")
        assert isinstance(entry, PlannerEntry)
        assert (entry.kind, entry.param_set, entry.description) == ("plugin", "planner",
                                                                   "a test plugin")
        assert planner_names()[-1] == "test-registry-plugin"
        assert planner_names("plugin")[-1] == "test-registry-plugin"
        assert not takes_ompl_params("test-registry-plugin")
        # run_planner's options (ompl_params, locomotion) do not reach a plugin
        plan = run_planner(empty_world, "test-registry-plugin", PlannerParams(),
                           np.random.default_rng(0), seed=4, time_limit_s=2.0,
                           ompl_params=object(), locomotion=object())
        assert plan.status == SOLVED and calls == [(4, 2.0)]
    finally:
        planners._REGISTRY.pop("test-registry-plugin", None)


def test_unknown_names_are_a_config_error_listing_the_registry():
    with pytest.raises(ConfigError) as err:
        planner_entry("nope")
    assert err.value.field == "planner"
    assert err.value.reason == f"unknown planner 'nope' (known: {', '.join(planner_names())})"
    assert not takes_ompl_params("nope") and not takes_ompl_params("ompl-nope")


def test_importing_the_registry_imports_neither_peers_nor_ompl():
    code = textwrap.dedent("""
        import json, sys
        import prtv_bench.planners as planners
        def loaded(prefix):
            return sorted(m for m in sys.modules if m == prefix or m.startswith(prefix + "."))
        after_import = {"ompl": loaded("ompl"), "peers": loaded("prtv_bench.peers")}
        planners.planner_entry("prt-v")
        after_lookup = {"ompl": loaded("ompl"), "peers": loaded("prtv_bench.peers")}
        names = planners.planner_names()
        after_listing = {"ompl": loaded("ompl"), "peers": loaded("prtv_bench.peers")}
        print(json.dumps([after_import, after_lookup, after_listing, names]))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    import json

    after_import, after_lookup, after_listing, names = json.loads(
        out.stdout.strip().splitlines()[-1])
    assert after_import == {"ompl": [], "peers": []}
    assert after_lookup == {"ompl": [], "peers": []}  # a polygon planner needs no peers
    assert after_listing["ompl"] == []              # listing the peers: still no bindings
    assert "prtv_bench.peers.ompl" in after_listing["peers"]
    assert set(OMPL_PLANNERS) <= set(names)


# ---------------------------------------------------------------- module-level imports
def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _top_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """Imports executed when the module is imported: top level, and inside top-level
    ``if`` / ``try`` blocks, except ``if TYPE_CHECKING:``."""
    out: list[ast.Import | ast.ImportFrom] = []
    todo = list(tree.body)
    while todo:
        node = todo.pop(0)
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.append(node)
        elif isinstance(node, ast.If):
            if "TYPE_CHECKING" not in ast.unparse(node.test):
                todo.extend(node.body + node.orelse)
        elif isinstance(node, ast.Try):
            todo.extend(node.body + node.orelse + node.finalbody
                        + [n for h in node.handlers for n in h.body])
    return out


def _module_level_import_graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    packages = {_module_name(p) for p in PACKAGE.rglob("__init__.py")}

    def with_parents(name: str) -> set[str]:
        parts = name.split(".")
        return {".".join(parts[:i]) for i in range(1, len(parts) + 1)} & files.keys()

    graph: dict[str, set[str]] = {}
    for module, path in files.items():
        deps: set[str] = set()
        for node in _top_level_imports(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    deps |= with_parents(alias.name)
                continue
            base = node.module or ""
            if node.level:
                anchor = module if module in packages else module.rpartition(".")[0]
                for _ in range(node.level - 1):
                    anchor = anchor.rpartition(".")[0]
                base = f"{anchor}.{base}" if base else anchor
            deps |= with_parents(base)
            for alias in node.names:
                deps |= with_parents(f"{base}.{alias.name}")
        graph[module] = deps - {module}
    return graph


def _reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for dep in graph.get(todo.pop(), ()):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return seen


def test_no_module_level_import_cycle_between_planners_and_peers():
    graph = _module_level_import_graph()
    peers = sorted(m for m in graph if m == "prtv_bench.peers" or
                   m.startswith("prtv_bench.peers."))
    assert "prtv_bench.planners" in graph and "prtv_bench.peers.ompl.solve" in peers
    from_planners = _reachable(graph, "prtv_bench.planners")
    cycles = [m for m in peers
              if m in from_planners and "prtv_bench.planners" in _reachable(graph, m)]
    assert cycles == [], f"module-level import cycle planners <-> {cycles}"
    # stronger: the registry's module-level imports reach no peer module at all (lazy)
    assert not from_planners & set(peers)


def test_a_misspelt_planner_name_gets_a_did_you_mean():
    from prtv_bench.errors import ConfigError
    from prtv_bench.planners import planner_entry

    with pytest.raises(ConfigError, match=r"unknown planner 'prtv' .*; did you mean 'prt-v'\?"):
        planner_entry("prtv")
    with pytest.raises(ConfigError) as info:
        planner_entry("zzzz")
    assert "did you mean" not in str(info.value)
