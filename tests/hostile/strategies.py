"""Hypothesis strategies for hostile inputs: arbitrary YAML/JSON values, structural
mutations of a valid document, and text-level mutations of its serialised form.

Nothing here knows what is valid; the tests decide what a result must satisfy.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import yaml
from hypothesis import strategies as st

# ------------------------------------------------------------------ leaves
#: numbers at the edges: zero, signs, subnormals, the loader's ±1e6 cap and just past it,
#: int64 limits, an int that does not fit a float, and non-finite values
EDGE_NUMBERS: list[Any] = [
    0, -0.0, 1, -1, 0.5, -0.5, 2, 3, 1e-300, -1e-300, 5e-324, 1e-9, 1e6, 1e6 + 1, -1e6 - 1,
    1e300, -1e300, 2**31, 2**53 + 1, 2**63 - 1, 2**63, -(2**63) - 1, 2**64, 10**400,
    -(10**400), float("nan"), float("inf"), float("-inf"),
]

#: strings that mean something somewhere: paths, YAML 1.1 lookalikes, tags, names, unicode
EDGE_TEXT: list[str] = [
    "", " ", "  x  ", "../../x", "../x", "a/b", "a\\b", "/etc/passwd", "..", ".", "~",
    "\x00", "\x1b[31m", "\u202e", "\ufeff", "名前", "🤖", "é", "x" * 300, "1.5", "1e3",
    "1.0e+3", ".nan", ".inf", "null", "true", "no", "0x10", "0o7", "1_000", "circle",
    "rectangle", "polygon", "random_circles", "prt", "prt-v", "auto", "{}", "[]",
    "!!python/object/apply:os.system", "%s%n", "${HOME}", "$(touch x)",
]

#: the keys of the real formats, so that additions and replacements hit real fields
KNOWN_KEYS: list[str] = [
    "name", "bounds", "x", "y", "start", "goal", "obstacles", "generate", "type", "center",
    "radius", "min", "max", "points", "count", "center_x", "center_y", "seed", "keep_out",
    "workspaces", "planners", "path", "spec", "conditions", "parameters", "seeds",
    "root_seed", "time_limit_s", "jobs", "out", "simulate", "sweep", "grid", "base", "label",
    "locomotion", "save_plans", "description", "alpha", "mixing_factor", "planner",
    "workspace_spec", "polygons", "feet", "nominal_length", "stopovers", "point",
    "desired_nominal_length", "voronoi_path", "success", "status", "plan_time_s",
    "iterations", "condition", "tree_size", "resets", "backtracks",
]

text = st.text(st.characters(exclude_categories=("Cs",)), max_size=12)
numbers = st.one_of(
    st.sampled_from(EDGE_NUMBERS),
    st.floats(),
    st.integers(),
    st.integers(-(2**70), 2**70),
    st.floats(-50, 50),
)
strings = st.one_of(st.sampled_from(EDGE_TEXT), text)
scalars = st.one_of(st.none(), st.booleans(), numbers, strings)
keys = st.one_of(st.sampled_from(KNOWN_KEYS), strings, st.integers(-3, 3), st.booleans())


def _nest(value: Any, depth: int, as_dict: bool) -> Any:
    for _ in range(depth):
        value = {"a": value} if as_dict else [value]
    return value


deep = st.builds(_nest, scalars, st.sampled_from([30, 200, 1500]), st.booleans())

#: arbitrary YAML-representable data (also JSON-representable when keys are strings)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=5),
                            st.dictionaries(keys, inner, max_size=5)),
    max_leaves=25,
)
#: replacement values for a mutation: odd scalars, wrong shapes, deep nesting
replacements = st.one_of(
    scalars, scalars, values, deep,
    st.just([]), st.just({}), st.lists(numbers, min_size=0, max_size=4),
    st.lists(st.lists(numbers, max_size=3), max_size=4),
)


# ------------------------------------------------------------------ structural mutation
def paths(doc: Any, max_depth: int = 40) -> list[tuple[Any, ...]]:
    """Every path (tuple of keys / indices) to a node below ``doc``, breadth first, not
    below ``max_depth`` (deeply nested mutants must not overflow the test's own stack)."""
    out: list[tuple[Any, ...]] = []
    todo: list[tuple[tuple[Any, ...], Any]] = [((), doc)]
    while todo:
        prefix, node = todo.pop(0)
        if len(prefix) >= max_depth:
            continue
        items = node.items() if isinstance(node, dict) else \
            enumerate(node) if isinstance(node, list) else ()
        for k, v in items:
            out.append((*prefix, k))
            todo.append(((*prefix, k), v))
    return out


def _copy(node: Any) -> Any:
    try:
        return copy.deepcopy(node)
    except RecursionError:
        return node


def _get(doc: Any, path: tuple[Any, ...]) -> Any:
    for k in path:
        doc = doc[k]
    return doc


def _scaled(value: Any, factor: Any) -> Any:
    try:
        return value * factor
    except (TypeError, OverflowError):
        return factor


OPERATIONS = ("drop", "replace", "replace", "scale", "add_key", "duplicate", "empty", "swap",
              "retype")


@st.composite
def mutated(draw, base: Any, *, max_mutations: int = 3) -> Any:
    """``base`` (a parsed document) after 1-``max_mutations`` random structural mutations:
    dropped keys, wrong types, NaN/inf, huge/negative/tiny numbers, unicode, deep nesting,
    unknown keys, duplicated or emptied lists, swapped values, changed type tags."""
    doc = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, max_mutations))):
        all_paths = paths(doc)
        op = draw(st.sampled_from(OPERATIONS))
        if not all_paths or draw(st.integers(0, 30)) == 0:
            doc = draw(replacements)          # the whole document
            continue
        path = draw(st.sampled_from(all_paths))
        parent, key = _get(doc, path[:-1]), path[-1]
        node = parent[key]
        if op == "drop":
            del parent[key]
        elif op == "replace":
            parent[key] = draw(replacements)
        elif op == "scale":
            factor = draw(st.sampled_from([-1, 0, 1e-12, 1e-3, 1.5, 1e3, 1e6, 1e12, 10**30,
                                           float("nan"), float("inf")]))
            parent[key] = _scaled(node, factor) if isinstance(node, (int, float)) else factor
        elif op == "add_key":
            target = node if isinstance(node, dict) else parent
            if isinstance(target, dict):
                target[draw(keys)] = draw(replacements)
            else:
                target.append(draw(replacements))
        elif op == "duplicate":
            if isinstance(parent, list):
                parent.insert(draw(st.integers(0, len(parent))), _copy(node))
            elif isinstance(node, list):
                node.extend(_copy(node) * draw(st.sampled_from([1, 2, 50])))
            else:
                parent[key] = [node, node]
        elif op == "empty":
            parent[key] = type(node)() if isinstance(node, (list, dict, str)) else None
        elif op == "swap":
            other = draw(st.sampled_from(all_paths))
            try:
                other_parent, other_key = _get(doc, other[:-1]), other[-1]
                a, b = _copy(node), _copy(other_parent[other_key])
                parent[key], other_parent[other_key] = b, a
            except (KeyError, IndexError, TypeError):
                parent[key] = draw(replacements)
        elif op == "retype":
            if isinstance(node, dict):
                node["type"] = draw(st.one_of(st.sampled_from(
                    ["circle", "rectangle", "polygon", "random_circles", "Circle", "ellipse",
                     ""]), strings, scalars))
            else:
                parent[key] = draw(st.sampled_from([str(node), [node], {"v": node}, True]))
    return doc


# ------------------------------------------------------------------ text mutation
SENTINEL_PLACEHOLDER = "@SENTINEL@"

#: values with YAML tags: the python/* ones would run code under an unsafe loader and must
#: be refused; the standard ones are plain data a safe loader may accept
TAGGED_VALUES: list[str] = [
    f'!!python/object/apply:os.system ["touch {SENTINEL_PLACEHOLDER}"]',
    f'!!python/object/apply:subprocess.check_call [["touch", "{SENTINEL_PLACEHOLDER}"]]',
    f'!!python/object/new:os.system ["touch {SENTINEL_PLACEHOLDER}"]',
    f'!!python/object/apply:builtins.exec ["open(\'{SENTINEL_PLACEHOLDER}\', \'w\')"]',
    f'!<tag:yaml.org,2002:python/object/apply:os.system> ["touch {SENTINEL_PLACEHOLDER}"]',
    "!!python/name:os.system", "!!python/module:os", "!!python/object:builtins.dict {a: 1}",
    "!!python/tuple [1, 2]", "!!python/complex 1+2j", "!!python/bytes aGk=",
    "!!binary aGVsbG8=", "!!set {a, b}", "!!omap [a: 1, b: 2]", "!!pairs [a: 1]",
    "!!timestamp 2001-12-14", "!!float 1e3", "!!float .nan", "!!int '12'", "!!str 5",
    "!!null ''", "!!bool yes", "!!seq [1, 2]", "!!map {a: 1}", "!custom 1", "!local [1, 2]",
    "!!merge <<", "*undefined_alias", "&anchor [1, 2]",
]

BILLION_LAUGHS = (
    "\nlol0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"
    + "".join(f"\nlol{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, 9))
    + "\n"
)

CHARS = list(":-[]{},#&*!|>'\"%@`?\t\n\r\x00\x7f\ufeff\u2028\u00a0 \\")


def _lines_with_values(lines: list[str]) -> list[int]:
    return [i for i, ln in enumerate(lines) if ": " in ln and not ln.lstrip().startswith("#")]


@st.composite
def mutated_text(draw, text: str) -> str | bytes:
    """``text`` (a YAML or JSON document) after 1-3 text-level mutations: tags, duplicate
    keys, alias bombs, deep nesting, stray characters, truncation, odd encodings,
    extra documents."""
    out: str | bytes = text
    for _ in range(draw(st.integers(1, 3))):
        if isinstance(out, bytes):
            break
        lines = out.split("\n")
        valued = _lines_with_values(lines)
        op = draw(st.sampled_from(["tag", "tag", "duplicate_line", "bomb", "nest", "char",
                                   "char", "delete", "truncate", "encoding", "document",
                                   "indent"]))
        if op == "tag":
            tagged = draw(st.sampled_from(TAGGED_VALUES))
            where = draw(st.sampled_from(["value", "root", "extra"])) if valued else "root"
            if where == "value":
                i = draw(st.sampled_from(valued))
                head = lines[i].split(": ", 1)[0]
                lines[i] = f"{head}: {tagged}"
                out = "\n".join(lines)
            elif where == "root":
                out = f"--- {tagged}\n" if draw(st.booleans()) else f"{tagged}\n"
            else:
                out = out.rstrip("\n") + f"\nextra_key: {tagged}\n"
        elif op == "duplicate_line" and valued:
            i = draw(st.sampled_from(valued))
            lines.insert(i + 1, lines[i])
            out = "\n".join(lines)
        elif op == "bomb":
            if valued and draw(st.booleans()):
                i = draw(st.sampled_from(valued))
                head = lines[i].split(": ", 1)[0]
                lines[i] = f"{head}: *l8"
                out = BILLION_LAUGHS.lstrip("\n") + "\n".join(lines)
            else:
                out = out.rstrip("\n") + BILLION_LAUGHS
        elif op == "nest" and valued:
            i = draw(st.sampled_from(valued))
            n = draw(st.sampled_from([50, 1000, 20000]))
            head = lines[i].split(": ", 1)[0]
            nested = "[" * n + "1" + "]" * n if draw(st.booleans()) else \
                "{a: " * n + "1" + "}" * n
            lines[i] = f"{head}: {nested}"
            out = "\n".join(lines)
        elif op == "char":
            pos = draw(st.integers(0, len(out)))
            out = out[:pos] + draw(st.sampled_from(CHARS)) + out[pos:]
        elif op == "delete" and out:
            pos = draw(st.integers(0, len(out) - 1))
            n = draw(st.integers(1, 5))
            out = out[:pos] + out[pos + n:]
        elif op == "truncate":
            out = out[:draw(st.integers(0, len(out)))]
        elif op == "encoding":
            how = draw(st.sampled_from(["bom", "utf16", "latin1", "nul", "crlf", "invalid"]))
            if how == "bom":
                out = "\ufeff" + out
            elif how == "utf16":
                out = out.encode("utf-16")
            elif how == "latin1":
                out = ("name: caf\xe9\n" + out).encode("latin-1", errors="replace")
            elif how == "nul":
                out = out.encode() + b"\x00\x00"
            elif how == "crlf":
                out = out.replace("\n", "\r\n")
            else:
                out = out.encode() + b"\n\xff\xfe\xc3("
        elif op == "document":
            out = out + draw(st.sampled_from(["\n---\n" + out, "\n...\n", "\n---\n",
                                              "%YAML 1.1\n---\n", "\n%TAG ! tag:x,1:\n"]))
        elif op == "indent" and valued:
            i = draw(st.sampled_from(valued))
            lines[i] = draw(st.sampled_from(["\t", "   ", " "])) + lines[i]
            out = "\n".join(lines)
    return out


def _scalar_yaml(value: Any) -> str:
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)   # a YAML double-quoted scalar
    text = yaml.safe_dump(value, default_flow_style=True, width=10**9)
    return text.rstrip("\n").removesuffix("\n...").strip()


def flow_yaml(doc: Any) -> str:
    """Flow-style YAML of ``doc`` built without recursion (for nesting PyYAML's own
    representer cannot dump)."""
    out: list[str] = []
    stack: list[tuple[bool, Any]] = [(False, doc)]
    while stack:
        literal, x = stack.pop()
        if literal:
            out.append(x)
            continue
        if isinstance(x, dict):
            seq: list[tuple[bool, Any]] = [(True, "{")]
            for i, (k, v) in enumerate(x.items()):
                if i:
                    seq.append((True, ", "))
                seq += [(False, k), (True, ": "), (False, v)]
            seq.append((True, "}"))
            stack.extend(reversed(seq))
        elif isinstance(x, (list, tuple)):
            seq = [(True, "[")]
            for i, v in enumerate(x):
                if i:
                    seq.append((True, ", "))
                seq.append((False, v))
            seq.append((True, "]"))
            stack.extend(reversed(seq))
        else:
            out.append(_scalar_yaml(x))
    return "".join(out) + "\n"


def dump_yaml(doc: Any, flow: bool | None = None) -> str:
    """YAML text of ``doc``; nesting too deep for PyYAML's representer is written by
    :func:`flow_yaml`."""
    try:
        return yaml.safe_dump(doc, default_flow_style=flow, allow_unicode=True,
                              sort_keys=False, width=100)
    except RecursionError:
        return flow_yaml(doc)


def dump_json(doc: Any) -> str:
    """JSON text of ``doc`` (non-finite floats as NaN/Infinity, as Python writes them);
    keys that JSON cannot hold become strings. Nesting too deep for the json module is
    written as flow YAML, which is JSON-like enough to be a hostile JSON input."""
    try:
        return json.dumps(doc, allow_nan=True, default=str, ensure_ascii=False, indent=1)
    except RecursionError:
        return flow_yaml(doc)


def with_sentinel(text: str | bytes, sentinel: str) -> str | bytes:
    if isinstance(text, bytes):
        return text.replace(SENTINEL_PLACEHOLDER.encode(), sentinel.encode())
    return text.replace(SENTINEL_PLACEHOLDER, sentinel)
