"""Architecture rules over the import graph of all of ``prtv_bench`` (read with ast, nothing
imported).

- A *module-level* import runs when its module is imported: at the top level, in a class
  body, or inside a top-level ``if`` / ``try`` (``if TYPE_CHECKING:`` excluded). Those are
  the edges of the import graph, and that graph has no cycle.
- A *lazy* import runs later: inside a function, or under ``if TYPE_CHECKING:`` (a type-only
  dependency). Lazy imports may close a cycle, but not break layering.
- The core (``workspace``, ``roadmap``, ``search``, ``locomotion``) imports none of the
  outer layers (``runner``, ``results``, ``plots``, ``report``, ``export``, ``cli``), lazily
  or not.
- The runner only runs: ``runner`` imports none of ``plots``, ``report``, ``cli`` or
  ``study`` (the layer that writes the results folder after a batch), lazily or not.
- No module of ``prtv_bench`` is longer than :data:`MAX_LINES` lines.

An import ``from a.b import c`` depends on ``a.b`` and, when ``a.b.c`` is a module, on
``a.b.c``; importing a package's module does not count as depending on the package's
``__init__`` (Python runs it first, but a partly initialised package is no cycle).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "prtv_bench"
ROOT = PACKAGE.name
CORE = ("workspace", "roadmap", "search", "locomotion")
OUTER = ("runner", "results", "plots", "report", "export", "cli")
#: what the runner must not import: it records runs; drawing and printing happen above it
ABOVE_RUNNER = ("plots", "report", "cli", "study")
MAX_LINES = 600


@dataclass
class ImportGraph:
    """``eager[m]``: modules ``m`` imports at module level; ``lazy[m]``: in functions or
    under ``if TYPE_CHECKING:``."""

    modules: dict[str, Path]
    eager: dict[str, set[str]] = field(default_factory=dict)
    lazy: dict[str, set[str]] = field(default_factory=dict)


def module_name(path: Path, package: Path) -> str:
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


class _Collector(ast.NodeVisitor):
    """Sorts the imports of one module into module-level and lazy ones."""

    def __init__(self) -> None:
        self.eager: list[ast.Import | ast.ImportFrom] = []
        self.lazy: list[ast.Import | ast.ImportFrom] = []
        self._depth = 0          # functions we are inside
        self._type_only = 0      # ``if TYPE_CHECKING:`` blocks we are inside

    def _record(self, node: ast.Import | ast.ImportFrom) -> None:
        (self.lazy if self._depth or self._type_only else self.eager).append(node)

    visit_Import = _record
    visit_ImportFrom = _record

    def _function(self, node: ast.AST) -> None:
        self._depth += 1
        self.generic_visit(node)
        self._depth -= 1

    visit_FunctionDef = visit_AsyncFunctionDef = visit_Lambda = _function

    def visit_If(self, node: ast.If) -> None:
        if "TYPE_CHECKING" in ast.unparse(node.test):
            self._type_only += 1
            for child in node.body:
                self.visit(child)
            self._type_only -= 1
            for child in node.orelse:
                self.visit(child)
        else:
            self.generic_visit(node)


def _targets(node: ast.Import | ast.ImportFrom, module: str, is_package: bool,
             modules: dict[str, Path]) -> set[str]:
    """The ``prtv_bench`` modules ``node`` (in ``module``) imports."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
        return {_deepest_module(name, modules) for name in names} - {None}
    base = node.module or ""
    if node.level:
        anchor = module if is_package else module.rpartition(".")[0]
        for _ in range(node.level - 1):
            anchor = anchor.rpartition(".")[0]
        base = f"{anchor}.{base}" if base else anchor
    out = {_deepest_module(base, modules)}
    out |= {f"{base}.{alias.name}" for alias in node.names} & modules.keys()
    return out - {None}


def _deepest_module(name: str, modules: dict[str, Path]) -> str | None:
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        candidate = ".".join(parts[:i])
        if candidate in modules:
            return candidate
    return None


def import_graph(package: Path = PACKAGE) -> ImportGraph:
    modules = {module_name(p, package): p for p in sorted(package.rglob("*.py"))}
    graph = ImportGraph(modules)
    for module, path in modules.items():
        collector = _Collector()
        collector.visit(ast.parse(path.read_text(encoding="utf-8"), filename=str(path)))
        is_package = path.name == "__init__.py"
        for kind, nodes in (("eager", collector.eager), ("lazy", collector.lazy)):
            deps: set[str] = set()
            for node in nodes:
                deps |= _targets(node, module, is_package, modules)
            getattr(graph, kind)[module] = deps - {module}
    return graph


def import_cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted
    (a module's import of itself is no edge: :func:`import_graph` drops it)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return sorted(out)


def _in(module: str, layer: str) -> bool:
    prefix = f"{ROOT}.{layer}"
    return module == prefix or module.startswith(prefix + ".")


def forbidden_imports(graph: ImportGraph, importers: tuple[str, ...],
                      forbidden: tuple[str, ...]) -> list[tuple[str, str, str]]:
    """(importer, imported, ``eager``/``lazy``) for every import, lazy or not, of a module
    of a ``forbidden`` layer by a module of an ``importers`` layer."""
    out = []
    for kind in ("eager", "lazy"):
        for module, deps in getattr(graph, kind).items():
            if any(_in(module, layer) for layer in importers):
                out += [(module, dep, kind) for dep in sorted(deps)
                        if any(_in(dep, layer) for layer in forbidden)]
    return sorted(out)


def layering_violations(graph: ImportGraph, importer_layer: str | None = None
                        ) -> list[tuple[str, str, str]]:
    """Every import of an outer layer by a core module (of ``importer_layer`` only, when
    given)."""
    return forbidden_imports(graph, CORE if importer_layer is None else (importer_layer,),
                             OUTER)


def runner_violations(graph: ImportGraph) -> list[tuple[str, str, str]]:
    """Every import of a layer above the runner (:data:`ABOVE_RUNNER`) by the runner."""
    return forbidden_imports(graph, ("runner",), ABOVE_RUNNER)


def _within(graph: ImportGraph, layer: str, *, lazy: bool = False) -> dict[str, set[str]]:
    """The edges among the modules of ``layer`` (lazy imports too, with ``lazy``)."""
    inside = {m for m in graph.modules if _in(m, layer)}
    return {m: {d for d in graph.eager[m] | (graph.lazy[m] if lazy else set()) if d in inside}
            for m in inside}


def long_modules(graph: ImportGraph, limit: int = MAX_LINES) -> dict[str, int]:
    out = {}
    for module, path in graph.modules.items():
        lines = len(path.read_text(encoding="utf-8").splitlines())
        if lines > limit:
            out[module] = lines
    return out


# ------------------------------------------------------------------------------ the rules
#: Rule breaches of work under way elsewhere: (rule, offender) → reason. Each is an xfail
#: (strict: the test fails once the offender is fixed, so the entry is then removed).
KNOWN: dict[tuple[str, str], str] = {}


@pytest.fixture(scope="module")
def graph() -> ImportGraph:
    return import_graph()


def test_the_graph_sees_the_package(graph):
    assert f"{ROOT}.planners" in graph.modules and f"{ROOT}.search.prtv" in graph.modules
    assert f"{ROOT}.search.prtv" in graph.eager[f"{ROOT}.planners"]
    # planners imports the reachability check and the peers in functions only
    assert f"{ROOT}.workspace.reachability" in graph.lazy[f"{ROOT}.planners"]


def test_no_module_level_import_cycle(graph):
    cycles = import_cycles(graph.eager)
    assert cycles == [], f"module-level import cycles: {cycles}"


def test_locomotion_has_no_cycle_even_lazily(graph):
    """The checks and the gaits share the trajectory (:mod:`.locomotion.trajectory`), so no
    function-level import closes a loop inside the package either (it once did:
    report ⇄ rolling)."""
    assert import_cycles(_within(graph, "locomotion", lazy=True)) == []


@pytest.mark.parametrize("layer", CORE)
def test_core_imports_no_outer_layer(graph, layer):
    violations = layering_violations(graph, layer)
    assert violations == [], f"{layer}/ imports outer layers: {violations}"


def test_the_runner_draws_and_prints_nothing(graph):
    assert runner_violations(graph) == []


def test_the_dask_backend_imports_only_the_run_and_worker_modules_of_the_runner(graph):
    """(and the watchdog, which the worker module imports too, and type-only imports under
    ``if TYPE_CHECKING:``, which are lazy edges of their own kind here: they do not run)."""
    dask = f"{ROOT}.runner.dask_backend"
    runner_deps = {d for d in graph.eager[dask] if _in(d, "runner")}
    assert runner_deps <= {f"{ROOT}.runner.runs", f"{ROOT}.runner.worker",
                           f"{ROOT}.runner.watchdog"}, runner_deps
    assert f"{ROOT}.runner.batch" not in graph.lazy[dask]


@pytest.mark.parametrize("line", [
    "\n\ndef _late():\n    from prtv_bench.plots import results  # noqa\n",
    "\nfrom prtv_bench.cli.progress import Progress  # noqa\n",
    "\n\ndef _late():\n    from prtv_bench import study  # noqa\n",
])
def test_a_runner_import_of_plots_or_cli_is_caught(tmp_path, line):
    graph = _graph_with(tmp_path, "runner/worker.py", line)
    assert [v for v in runner_violations(graph) if v[0] == f"{ROOT}.runner.worker"]


@pytest.mark.parametrize("layer", [
    pytest.param(layer, marks=pytest.mark.xfail(strict=True, reason=KNOWN[("lines", layer)]))
    if ("lines", layer) in KNOWN else layer
    for layer in sorted({"(top)", *(p.name for p in PACKAGE.iterdir() if p.is_dir()
                                      and (p / "__init__.py").exists())})])
def test_no_module_over_the_line_limit(graph, layer):
    def of_layer(module: str) -> bool:
        if layer == "(top)":
            return graph.modules[module].parent == PACKAGE
        return _in(module, layer)

    too_long = {m: n for m, n in long_modules(graph).items() if of_layer(m)}
    assert too_long == {}, f"modules over {MAX_LINES} lines: {too_long}"


# ---------------------------------------------------------------- the rules catch breaches
def _package_copy(tmp_path: Path) -> Path:
    import shutil

    copy = tmp_path / ROOT
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return copy


def _graph_with(tmp_path: Path, module: str, line: str) -> ImportGraph:
    """The import graph of a copy of the package with ``line`` appended to ``module``."""
    copy = _package_copy(tmp_path)
    target = copy / module
    target.write_text(target.read_text() + line)
    return import_graph(copy)


def test_a_module_level_cycle_is_caught(tmp_path):
    copy = _package_copy(tmp_path)
    target = copy / "roadmap" / "stopovers.py"
    target.write_text(target.read_text() + "\nfrom prtv_bench.search import prtv  # noqa\n")
    cycles = import_cycles(import_graph(copy).eager)
    assert any(f"{ROOT}.roadmap.stopovers" in c and f"{ROOT}.search.prtv" in c
               for c in cycles), cycles


def test_a_lazy_import_closes_no_cycle(tmp_path):
    copy = _package_copy(tmp_path)
    target = copy / "roadmap" / "stopovers.py"
    target.write_text(target.read_text()
                      + "\n\ndef _late():\n    from prtv_bench.search import prtv  # noqa\n")
    graph = import_graph(copy)
    assert f"{ROOT}.search.prtv" in graph.lazy[f"{ROOT}.roadmap.stopovers"]
    assert import_cycles(graph.eager) == import_cycles(import_graph(PACKAGE).eager)


@pytest.mark.parametrize("line", [
    "from prtv_bench.runner.store import ResultStore  # noqa\n",
    "\n\ndef _late():\n    from prtv_bench.plots import results  # noqa\n",
    "\nfrom typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import prtv_bench.cli  # noqa\n",
    "\nfrom ..report import html  # noqa\n",
])
def test_a_core_import_of_an_outer_layer_is_caught(tmp_path, line):
    found = layering_violations(_graph_with(tmp_path, "search/nominal.py", line), "search")
    assert [v for v in found if v[0] == f"{ROOT}.search.nominal"], found


def test_a_long_module_is_caught(tmp_path):
    copy = _package_copy(tmp_path)
    target = copy / "roadmap" / "voronoi.py"
    target.write_text(target.read_text() + "\n" * (MAX_LINES + 1))
    assert f"{ROOT}.roadmap.voronoi" in long_modules(import_graph(copy))


def test_a_lazy_cycle_in_locomotion_is_caught(tmp_path):
    copy = _package_copy(tmp_path)
    target = copy / "locomotion" / "checks.py"
    target.write_text(target.read_text()
                      + "\n\ndef _late():\n"
                      "    from prtv_bench.locomotion.rolling import roll  # noqa\n")
    both = _within(import_graph(copy), "locomotion", lazy=True)
    assert [f"{ROOT}.locomotion.checks", f"{ROOT}.locomotion.rolling"] in import_cycles(both)
