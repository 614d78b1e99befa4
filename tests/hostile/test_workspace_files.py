"""Every workspace file, however wrong, loads into a valid Workspace or raises the project's
own WorkspaceError (one line naming the file); through ``prtv-bench plan`` it exits 0 with a
plan or 2 with one line, never a traceback, never a hang, never code run from a YAML tag.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import strategies as st

from prtv_bench.cli import cli
from prtv_bench.errors import WorkspaceError
from prtv_bench.plan import read_plan
from prtv_bench.workspace.loader import load_workspace, workspace_from_spec

from . import strategies as hs
from .common import (
    SHIPPED_FILES,
    SHIPPED_SPECS,
    assert_clean_exit,
    assert_valid_plan,
    assert_valid_workspace,
    cli_summary,
    twin,
)
from .isolate import run_forked

SHIPPED_TEXTS = {p.name: p.read_text(encoding="utf-8") for p in SHIPPED_FILES}
PLAN_TIME_LIMIT_S = 0.5
#: loading (validating, generating) one small file must never take longer than this
LOAD_BUDGET_S = 5.0

#: top-level mappings with the real keys, values anything: reaches deeper validation than
#: a random document would
workspace_like = st.fixed_dictionaries({}, optional={
    k: hs.values for k in ("name", "bounds", "start", "goal", "obstacles", "generate")})
documents = st.one_of(hs.values, workspace_like)


def _load_checked(path: Path, sentinel: Path, condition=None) -> None:
    t0 = time.perf_counter()
    try:
        ws = load_workspace(path, condition=condition)
    except WorkspaceError as err:
        msg = str(err)
        assert "\n" not in msg and "\r" not in msg, f"multi-line message: {msg!r}"
        assert msg.startswith(str(path)), msg
        assert err.reason, msg
    else:
        assert_valid_workspace(ws)
    finally:
        took = time.perf_counter() - t0
    assert not sentinel.exists(), "a YAML tag ran code"
    assert took <= LOAD_BUDGET_S, f"loading {path.stat().st_size} bytes took {took:.1f} s"


def _write(folder: str, text: str | bytes, sentinel: Path, name: str = "ws.yaml") -> Path:
    path = Path(folder) / name
    data = hs.with_sentinel(text, str(sentinel))
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data, encoding="utf-8", errors="surrogatepass")
    return path


# ------------------------------------------------------------------ arbitrary documents
def _arbitrary_document(doc, flow):
    text = hs.dump_yaml(doc, flow)
    with tempfile.TemporaryDirectory() as d:
        sentinel = Path(d) / "pwned"
        _load_checked(_write(d, text, sentinel), sentinel)


test_arbitrary_yaml_documents, test_arbitrary_yaml_documents_soak = twin(
    _arbitrary_document, ci=60, slow=400, doc=documents, flow=st.sampled_from([None, True]))


def _arbitrary_text(raw):
    with tempfile.TemporaryDirectory() as d:
        sentinel = Path(d) / "pwned"
        _load_checked(_write(d, raw, sentinel), sentinel)


test_arbitrary_bytes_and_text, test_arbitrary_bytes_and_text_soak = twin(
    _arbitrary_text, ci=30, slow=200,
    raw=st.one_of(st.binary(max_size=200), st.text(max_size=200),
                  st.lists(st.sampled_from(hs.CHARS + ["a", "1", "x: ", "- ", "\n", "  "]
                                           + hs.TAGGED_VALUES), max_size=40).map("".join)))


# ------------------------------------------------------------------ mutated shipped files
conditions = st.one_of(st.none(), st.none(), st.integers(0, 30),
                       st.sampled_from([-1, 2**63, 2**64, 10**30, True, 1.5, "3"]))


@st.composite
def spec_mutants(draw):
    name = draw(st.sampled_from(sorted(SHIPPED_SPECS)))
    return name, draw(hs.mutated(SHIPPED_SPECS[name]))


def _mutated_spec(case, condition):
    name, doc = case
    t0 = time.perf_counter()
    try:
        ws = workspace_from_spec(doc, source=name, condition=condition)
    except WorkspaceError as err:
        msg = str(err)
        assert "\n" not in msg and "\r" not in msg, f"multi-line message: {msg!r}"
        assert msg.startswith(name), msg
    else:
        assert_valid_workspace(ws)
    finally:
        took = time.perf_counter() - t0
    assert took <= LOAD_BUDGET_S, f"validating took {took:.1f} s"


test_mutated_workspace_specs, test_mutated_workspace_specs_soak = twin(
    _mutated_spec, ci=100, slow=500, case=spec_mutants(), condition=conditions)


@st.composite
def text_mutants(draw):
    """A shipped file's text (comments and all) or a structural mutant's YAML, then
    text-level mutations (tags, duplicate keys, bombs, nesting, encodings...)."""
    name = draw(st.sampled_from(sorted(SHIPPED_TEXTS)))
    if draw(st.booleans()):
        text = SHIPPED_TEXTS[name]
    else:
        doc = draw(hs.mutated(SHIPPED_SPECS[name], max_mutations=2))
        text = hs.dump_yaml(doc, draw(st.sampled_from([None, True, False])))
    return draw(hs.mutated_text(text))


def _mutated_text(text, condition):
    with tempfile.TemporaryDirectory() as d:
        sentinel = Path(d) / "pwned"
        _load_checked(_write(d, text, sentinel), sentinel, condition)


test_mutated_workspace_texts, test_mutated_workspace_texts_soak = twin(
    _mutated_text, ci=100, slow=500, text=text_mutants(),
    condition=st.one_of(st.none(), st.integers(0, 30)))


# ------------------------------------------------------------------ through the CLI
def _invoke_in(folder: str, args: list[str]) -> dict:
    os.chdir(folder)  # a forked child: stray relative writes land here and are seen
    return cli_summary(CliRunner().invoke(cli, args, catch_exceptions=True))


def _files_under(folder: str) -> set[str]:
    return {str(p.relative_to(folder)) for p in Path(folder).rglob("*")}


def check_plan_cli(text: str | bytes, planner: str, time_limit_s: float = PLAN_TIME_LIMIT_S,
                   *, extra_args: tuple[str, ...] = (), names_file: bool = True) -> dict:
    """``prtv-bench plan FILE --out OUT`` in a forked child; asserts the whole contract and
    returns the CLI summary."""
    with tempfile.TemporaryDirectory() as d:
        sentinel = Path(d) / "pwned"
        inp, outd, cwd = Path(d, "in"), Path(d, "out"), Path(d, "cwd")
        for p in (inp, outd, cwd):
            p.mkdir()
        path = _write(str(inp), text, sentinel)
        out = outd / "plan.json"
        before = _files_under(d)
        args = ["plan", str(path), "--out", str(out), "--planner", planner,
                "--time-limit", str(time_limit_s), *extra_args]
        budget = time_limit_s + 1.0
        t0 = time.perf_counter()
        outcome = run_forked(_invoke_in, str(cwd), args, timeout_s=budget + 9.0)
        wall = time.perf_counter() - t0
        assert outcome.kind == "returned", f"plan {planner}: {outcome.describe()}"
        summary = outcome.value
        assert_clean_exit(summary, mention=str(path) if names_file else None)
        assert not sentinel.exists(), "a YAML tag ran code"
        created = _files_under(d) - before
        if summary["exit_code"] == 0:
            assert created == {"out/plan.json"}, f"wrote {sorted(created)}"
            plan = read_plan(out)
            assert_valid_plan(plan)
            assert plan.status in ("solved", "failed", "timeout"), plan.status
            if not plan.success:
                assert plan.reason, f"status {plan.status} without a reason"
            assert plan.plan_time_s <= budget, (
                f"{planner} planned {plan.plan_time_s:.2f} s with --time-limit "
                f"{time_limit_s}: {plan.status} {plan.reason}")
            assert wall <= budget + 6.0, f"CLI took {wall:.1f} s"
        else:
            assert created == set(), f"a failed command wrote {sorted(created)}"
        return summary


@st.composite
def cli_cases(draw):
    name = draw(st.sampled_from(sorted(SHIPPED_TEXTS)))
    how = draw(st.sampled_from(["text", "spec", "both"]))
    text: str | bytes = SHIPPED_TEXTS[name]
    if how in ("spec", "both"):
        doc = draw(hs.mutated(SHIPPED_SPECS[name], max_mutations=2))
        text = hs.dump_yaml(doc)
    if how in ("text", "both"):
        text = draw(hs.mutated_text(text))
    return text


def _plan_cli(text, planner):
    check_plan_cli(text, planner)


test_plan_cli_on_mutated_files, test_plan_cli_on_mutated_files_soak = twin(
    _plan_cli, ci=20, slow=300, text=cli_cases(),
    planner=st.sampled_from(["prt-v", "prt-v", "prt-stopover", "prt"]))


# ------------------------------------------------------------------ explicit cases
@pytest.mark.parametrize("tagged", [t for t in hs.TAGGED_VALUES if "python" in t])
@pytest.mark.parametrize("where", ["root", "value", "key", "nested"])
def test_python_tags_never_run_and_exit_2(tagged, where):
    shipped = SHIPPED_TEXTS["ws3_two_passages.yaml"]
    if where == "root":
        text = f"{tagged}\n"
    elif where == "value":
        text = shipped.replace("start: [2, 1]", f"start: {tagged}")
    elif where == "key":
        text = f"? {tagged}\n: 1\n" + shipped
    else:
        text = shipped.replace("goal: [36, 38]", f"goal: [36, {tagged}]")
    summary = check_plan_cli(text, "prt-v")
    assert summary["exit_code"] == 2, summary


def test_alias_bomb_is_refused_quickly():
    text = SHIPPED_TEXTS["ws3_two_passages.yaml"].replace("start: [2, 1]", "start: *l8")
    text = hs.BILLION_LAUGHS.lstrip("\n") + text
    summary = check_plan_cli(text, "prt-v")
    assert summary["exit_code"] == 2


@pytest.mark.parametrize("depth", [100, 5000, 100_000])
def test_deep_nesting_is_one_line(depth):
    text = SHIPPED_TEXTS["ws3_two_passages.yaml"].replace(
        "start: [2, 1]", "start: " + "[" * depth + "]" * depth)
    summary = check_plan_cli(text, "prt-v")
    assert summary["exit_code"] == 2


def test_key_with_a_newline_gives_one_line():
    """An unknown key is echoed in the message; a key holding a line break must not split
    the one-line error."""
    text = SHIPPED_TEXTS["ws3_two_passages.yaml"] + '"bad\\nkey": 1\n'
    summary = check_plan_cli(text, "prt-v")
    assert summary["exit_code"] == 2


#: plain-looking scalars PyYAML's safe constructors choke on (not YAMLError subclasses)
BAD_SCALARS = {
    "timestamp_tag_on_text": "name: !!timestamp x",
    "impossible_date": "name: 2001-13-45",
    "impossible_time": "name: 2001-12-14 25:61:61",
    "int_tag_on_text": "name: !!int x",
    "float_tag_on_text": "name: !!float x",
    "bool_tag_on_text": "name: !!bool maybe",
    "int_of_5000_digits": "seed_like: " + "9" * 5000,
    "hex_of_5000_digits": "name: 0x" + "f" * 5000,
}


@pytest.mark.parametrize("key", sorted(BAD_SCALARS))
def test_bad_scalars_are_one_line_and_exit_2(key):
    text = BAD_SCALARS[key] + "\n" + SHIPPED_TEXTS["ws3_two_passages.yaml"].replace(
        "name: ws3_two_passages\n", "")
    summary = check_plan_cli(text, "prt-v")
    assert summary["exit_code"] == 2


def _load_only(path: str) -> str:
    try:
        load_workspace(path)
    except WorkspaceError as err:
        return str(err)
    return "loaded"


def test_alias_bomb_in_a_type_tag_is_refused_quickly(tmp_path):
    """A 900-byte file whose obstacle ``type`` is an alias expanding to 9**9 items: the
    message shows a repr of that tag, which takes about a minute and gigabytes."""
    text = SHIPPED_TEXTS["ws3_two_passages.yaml"].replace("type: rectangle", "type: *l8", 1)
    path = tmp_path / "bomb.yaml"
    path.write_text(hs.BILLION_LAUGHS.lstrip("\n") + text, encoding="utf-8")
    outcome = run_forked(_load_only, str(path), timeout_s=3.0)
    assert outcome.kind == "returned", f"loading {path.stat().st_size} bytes: " \
                                       f"{outcome.describe()}"
    assert outcome.value != "loaded"


def test_lone_surrogate_in_a_name(tmp_path):
    """YAML's \\ud800 escape gives a lone surrogate; the plan file and the summary line
    must still be written (or the name refused in one line)."""
    text = SHIPPED_TEXTS["ws3_two_passages.yaml"].replace(
        "name: ws3_two_passages", 'name: "ws\\ud800x"')
    check_plan_cli(text, "prt-v")


@pytest.mark.parametrize("alias", ["[*l]", "{x: *l}", "[1, [2, *l]]"])
def test_an_alias_inside_its_own_anchor_is_refused_not_a_hang(tmp_path, alias):
    """``start: &l [*l]`` expands without end: refused in one line, not looped on."""
    text = SHIPPED_TEXTS["ws3_two_passages.yaml"].replace("start: [2, 1]",
                                                          f"start: &l {alias}")
    path = tmp_path / "recursive.yaml"
    path.write_text(text, encoding="utf-8")
    outcome = run_forked(_load_only, str(path), timeout_s=10.0)
    assert outcome.kind == "returned", outcome.describe()
    assert "aliases expand" in str(outcome.value)
