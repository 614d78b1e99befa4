"""``prtv-bench compare BASELINE CANDIDATE`` through click, on hand-made results folders."""

from __future__ import annotations

import io

import pandas as pd
import pytest
from click.testing import CliRunner
from results.test_compare import write_folder  # tests/ is on sys.path (tests/conftest.py)

from prtv_bench.cli import cli


def invoke(*args):
    return CliRunner().invoke(cli, [str(a) for a in args])


def stderr_lines(result) -> list[str]:
    return [line for line in result.stderr.splitlines() if line.strip()]


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("compare-cli")
    return {
        "base": write_folder(tmp / "base"),
        # prt-v capped far smaller: its plans take 4x the steps
        "steps": write_folder(tmp / "steps", cells={("prt-v", "ws1"): {"steps": 400}}),
        "success": write_folder(tmp / "success", cells={("prt", "ws2"): {"solved": 6}}),
        "slow": write_folder(tmp / "slow", time_s=5.0),
        # 20/20 -> 14/20: raw Fisher p = 0.020, Holm-adjusted over 16 tests 0.32
        "holm": write_folder(tmp / "holm", cells={("prt-v", "ws1"): {"solved": 14}}),
    }


def test_a_folder_against_itself_exits_0(folders):
    res = invoke("compare", folders["base"], folders["base"])
    assert res.exit_code == 0, res.output
    assert res.stderr == ""
    assert "| ws1 | prt-v | success ratio | 100% (20/20) | 100% (20/20) |" in res.stdout
    assert "Gate (--fail-on success, steps): passed." in res.stdout


def test_many_more_steps_exits_1_naming_steps(folders):
    res = invoke("compare", folders["base"], folders["steps"])
    assert res.exit_code == 1, res.output
    (line,) = stderr_lines(res)
    assert line.startswith("FAILED:") and "steps: prt-v@ws1" in line
    assert "success:" not in line


def test_much_lower_success_exits_1_naming_success(folders):
    res = invoke("compare", folders["base"], folders["success"])
    assert res.exit_code == 1, res.output
    (line,) = stderr_lines(res)
    assert "success: prt@ws2 (100% -> 30%" in line and "steps:" not in line


def test_fail_on_time_fails_on_time_only(folders):
    more_steps = invoke("compare", folders["base"], folders["steps"], "--fail-on", "time")
    assert more_steps.exit_code == 0, more_steps.output
    assert "| ws1 | prt-v | total steps, median |" in more_steps.stdout   # still reported
    slow = invoke("compare", folders["base"], folders["slow"], "--fail-on", "time")
    assert slow.exit_code == 1, slow.output
    (line,) = stderr_lines(slow)
    assert "on time: " in line and "steps:" not in line and "success:" not in line
    assert "prt-v@ws1" in line and "prt@ws2" in line
    # the default gate (success, steps) does not look at time
    assert invoke("compare", folders["base"], folders["slow"]).exit_code == 0


def test_holm_correction_is_applied(folders):
    res = invoke("compare", folders["base"], folders["holm"], "--format", "csv")
    assert res.exit_code == 0, res.output
    df = pd.read_csv(io.StringIO(res.stdout))
    row = df[(df.planner == "prt-v") & (df.workspace == "ws1") & (df.metric == "success")]
    raw, adjusted = float(row.p_value.iloc[0]), float(row.p_holm.iloc[0])
    assert raw < 0.05 < adjusted
    assert row.direction.iloc[0] == "worse" and row.verdict.iloc[0] == "n.s."
    lax = invoke("compare", folders["base"], folders["holm"], "--alpha", "0.5")
    assert lax.exit_code == 1 and "success: prt-v@ws1" in lax.stderr


def test_formats_and_output_file(folders, tmp_path):
    md = invoke("compare", folders["base"], folders["steps"])
    rows = [r for r in md.stdout.splitlines() if r.startswith("| ")]
    assert len(rows) == 1 + 16 and rows[0].startswith("| workspace | planner | metric |")
    assert "| ws1 | prt-v | total steps, median | 109.5 (n=20) | 409.5 (n=20) | ×3.74 |" \
        in md.stdout
    out = tmp_path / "sub" / "cmp.csv"
    res = invoke("compare", folders["base"], folders["steps"], "--format", "csv",
                 "--output", out)
    assert res.exit_code == 1 and res.stdout == ""          # the gate still applies
    assert "steps: prt-v@ws1" in res.stderr and f"wrote {out}" in res.stderr
    df = pd.read_csv(out)
    assert len(df) == 16 and {"p_value", "p_holm", "verdict"} <= set(df.columns)
    assert df[(df.metric == "steps") & (df.planner == "prt-v")
              & (df.workspace == "ws1")].verdict.iloc[0] == "worse"
    tex = invoke("compare", folders["base"], folders["steps"], "--format", "latex")
    assert "\\begin{tabular}" in tex.stdout and "\\bottomrule" in tex.stdout
    assert "$\\times$3.74" in tex.stdout


def _one_line_exit_2(res) -> str:
    assert res.exit_code == 2, res.output
    lines = stderr_lines(res)
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit)
    return lines[0]


def test_unknown_fail_on_metric_exits_2_with_a_suggestion(folders):
    line = _one_line_exit_2(invoke("compare", folders["base"], folders["base"],
                                   "--fail-on", "success,step"))
    assert line == ("error: --fail-on: unknown metric 'step' (known: success, time, steps, "
                    "locomotion); did you mean 'steps'?")


def test_not_a_results_folder_exits_2(folders, tmp_path):
    line = _one_line_exit_2(invoke("compare", folders["base"], tmp_path / "nope"))
    assert "nope" in line and "not a results folder" in line
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "notes.txt").write_text("x")
    line = _one_line_exit_2(invoke("compare", tmp_path / "plain", folders["base"]))
    assert "plain" in line and "not a results folder" in line


def test_unwritable_output_exits_2_before_any_work(folders, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    # the folders are not even read: a missing baseline does not get a say
    line = _one_line_exit_2(invoke("compare", tmp_path / "missing", folders["base"],
                                   "--output", blocker / "cmp.md"))
    assert "cmp.md" in line and "cannot write" in line and "a-file is not a folder" in line
    line = _one_line_exit_2(invoke("compare", folders["base"], folders["base"],
                                   "--output", tmp_path))
    assert "is a folder" in line


def test_bad_alpha_and_format_exit_2(folders):
    line = _one_line_exit_2(invoke("compare", folders["base"], folders["base"],
                                   "--alpha", "2"))
    assert "--alpha" in line
    line = _one_line_exit_2(invoke("compare", folders["base"], folders["base"],
                                   "--format", "htm"))
    assert "--format" in line


def test_help_lists_compare():
    res = invoke("--help")
    assert res.exit_code == 0 and "compare" in res.stdout
