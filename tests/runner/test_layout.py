"""The layout of ``prtv_bench/runner/``: who imports whom (parsed with ``ast``, nothing is
imported), and how long a module may grow.

An import inside a function is an edge too, marked *lazy*: it runs only when the
function does, so it cannot make an import cycle, but it still says who depends on whom.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

RUNNER = Path(__file__).resolve().parents[2] / "prtv_bench" / "runner"
PACKAGE = "prtv_bench.runner"
MAX_LINES = 600
#: modules that the batch and the local pool own; the Dask backend needs neither
PARENT_ONLY = {"batch", "pool"}
#: what a runner module must not import at module level (drawing, reports, the CLI)
UPSTREAM = ("prtv_bench.plots", "prtv_bench.report", "prtv_bench.cli")

#: runner modules that import an UPSTREAM package at module level today; each case is
#: a strict xfail, so that it fails (and asks for its entry to go) once the import moves
KNOWN_UPSTREAM_IMPORTS: dict[str, str] = {}
#: runner modules longer than MAX_LINES today (same strict-xfail contract)
KNOWN_LONG: dict[str, str] = {}


@dataclass(frozen=True)
class Edge:
    source: str           # runner module, e.g. "batch" ("__init__" for the package)
    target: str           # full dotted name of what is imported
    lazy: bool            # inside a function: runs only when the function does
    line: int

    @property
    def runner_target(self) -> str | None:
        """The runner module imported (``__init__`` for the package itself), else None."""
        if self.target == PACKAGE:
            return "__init__"
        if self.target.startswith(PACKAGE + "."):
            return self.target[len(PACKAGE) + 1:].split(".")[0]
        return None


def _module_names() -> list[str]:
    return sorted(p.stem for p in RUNNER.glob("*.py"))


def _resolve(node: ast.ImportFrom) -> str:
    """The absolute module of ``from X import ...`` (relative to PACKAGE, the package of
    every runner module and of ``__init__``)."""
    if not node.level:
        return node.module or ""
    base = PACKAGE.split(".")
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


class _Imports(ast.NodeVisitor):
    def __init__(self, source: str, runner_modules: set[str]):
        self.source = source
        self.runner_modules = runner_modules
        self.depth = 0
        self.edges: list[Edge] = []

    def _function(self, node: ast.AST) -> None:
        self.depth += 1
        self.generic_visit(node)
        self.depth -= 1

    visit_FunctionDef = visit_AsyncFunctionDef = _function

    def _add(self, target: str, node: ast.stmt) -> None:
        self.edges.append(Edge(self.source, target, self.depth > 0, node.lineno))

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self._add(alias.name, node)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        module = _resolve(node)
        for alias in node.names:
            # ``from prtv_bench.runner import worker`` imports the module worker
            if module == PACKAGE and alias.name in self.runner_modules:
                self._add(f"{module}.{alias.name}", node)
            elif module == "prtv_bench" and f"prtv_bench.{alias.name}" in UPSTREAM:
                self._add(f"prtv_bench.{alias.name}", node)
            else:
                self._add(module, node)


def import_edges() -> list[Edge]:
    names = set(_module_names())
    edges: list[Edge] = []
    for name in sorted(names):
        visitor = _Imports(name, names)
        visitor.visit(ast.parse((RUNNER / f"{name}.py").read_text(encoding="utf-8")))
        edges += visitor.edges
    return edges


def runner_graph(*, lazy: bool) -> dict[str, set[str]]:
    """Runner module -> the runner modules it imports (module level only unless lazy)."""
    graph: dict[str, set[str]] = {name: set() for name in _module_names()}
    for e in import_edges():
        if e.runner_target is not None and e.runner_target != e.source \
                and (lazy or not e.lazy):
            graph[e.source].add(e.runner_target)
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}          # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_parser_sees_the_runner_layout():
    """A guard for the checks below: the graph is the one the code has."""
    names = set(_module_names())
    assert {"runs", "watchdog", "worker", "pool", "batch", "dask_backend"} <= names
    assert "runner" not in names               # no prtv_bench.runner.runner
    graph = runner_graph(lazy=False)
    assert {"runs", "pool", "watchdog"} <= graph["batch"]
    assert "dask_backend" in runner_graph(lazy=True)["batch"]
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_among_runner_modules():
    assert _cycle(runner_graph(lazy=False)) is None


def test_the_dask_backend_needs_neither_the_batch_nor_the_pool():
    graph = runner_graph(lazy=True)
    assert not graph["dask_backend"] & PARENT_ONLY, graph["dask_backend"]
    assert {"runs", "worker"} <= graph["dask_backend"]


def test_the_dask_backend_is_imported_only_where_it_is_used():
    eager = [e for e in import_edges()
             if e.runner_target == "dask_backend" and not e.lazy]
    assert not eager, eager


def _upstream_cases() -> list:
    cases = []
    for name in _module_names():
        reason = KNOWN_UPSTREAM_IMPORTS.get(name)
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        cases.append(pytest.param(name, marks=marks, id=name))
    return cases


@pytest.mark.parametrize("name", _upstream_cases())
def test_no_module_level_import_of_drawing_reports_or_the_cli(name):
    upstream = [e for e in import_edges() if e.source == name and not e.lazy
                and any(e.target == u or e.target.startswith(u + ".") for u in UPSTREAM)]
    assert not upstream, upstream


def _length_cases() -> list:
    cases = []
    for path in sorted(RUNNER.rglob("*.py")):
        rel = path.relative_to(RUNNER).as_posix()
        reason = KNOWN_LONG.get(rel)
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        cases.append(pytest.param(path, marks=marks, id=rel))
    return cases


@pytest.mark.parametrize("path", _length_cases())
def test_no_runner_module_is_longer_than_600_lines(path):
    n = len(path.read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"{path.name}: {n} lines"
