"""``prtv-bench report RESULTS --out report.html``: one self-contained page."""

from __future__ import annotations

import base64
import html
import re
from html.parser import HTMLParser

import pandas as pd
import pytest
from click.testing import CliRunner

from prtv_bench.cli import GuardedGroup
from prtv_bench.cli.report import COMMANDS
from prtv_bench.report.html import compare_planners, write_report
from prtv_bench.results.folder import load_results

CLI = GuardedGroup(commands={c.name: c for c in COMMANDS})


class Outline(HTMLParser):
    """Section ids, image sources, links and tag balance of a page."""

    VOID = {"meta", "img", "br", "hr", "link", "input"}

    def __init__(self):
        super().__init__()
        self.sections, self.images, self.hrefs, self.stack, self.errors = [], [], [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section":
            self.sections.append(a.get("id"))
        if tag == "img":
            self.images.append(a.get("src", ""))
        if tag in ("a", "link", "script"):
            self.hrefs.append(a.get("href") or a.get("src") or "")
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in self.VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(tag)
        else:
            self.stack.pop()


def outline(text: str) -> Outline:
    o = Outline()
    o.feed(text)
    return o


def test_report_has_every_section_inline(tmp_path, sweep_results_dir):
    out = tmp_path / "report.html"
    result = CliRunner().invoke(CLI, ["report", str(sweep_results_dir), "--out", str(out)])
    assert result.exit_code == 0, result.output
    text = out.read_text(encoding="utf-8")
    o = outline(text)
    assert o.sections == ["config", "table1", "peers", "figures", "sweep", "failures"]
    assert not o.errors and o.stack == []
    # self-contained: every image is an embedded PNG, every link an in-page anchor
    pngs = sorted((sweep_results_dir / "figures").glob("*.png"))
    assert len(o.images) == len(pngs) == 3
    for src in o.images:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]).startswith(b"\x89PNG")
    assert all(h.startswith("#") for h in o.hrefs)
    assert "http://" not in text and "https://" not in text
    sweep = text[text.index('<section id="sweep"'):text.index('<section id="failures"')]
    assert "heatmap" in sweep and "&quot;alpha&quot;" in sweep
    assert "Table I (table1.csv)" in text and '"name": "tiny"'.replace('"', "&quot;") in text


def test_failed_runs_are_listed_with_reasons(tmp_path, results_dir):
    runs = pd.read_parquet(results_dir / "runs.parquet")
    runs.loc[runs.index[-1], ["status", "success", "error"]] = \
        ["error", False, "<script>alert(1)</script>"]
    runs.to_parquet(results_dir / "runs.parquet")
    text = write_report(results_dir, tmp_path / "r.html").read_text(encoding="utf-8")
    fails = text[text.index('<section id="failures"'):]
    n_bad = int((~runs.success).sum())
    assert f"{n_bad} of {len(runs)} runs did not succeed" in fails
    for reason in ("no roadmap path", "time limit exceeded",
                   "RuntimeError: worker killed; a = b; c"):
        assert reason in fails
    assert "<script>" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in fails
    assert 'id="sweep"' not in text  # no sweep in this folder


def test_peer_ratio_is_reported_with_both_medians(tmp_path, results_dir):
    res = load_results(results_dir)
    runs = res.runs
    c = compare_planners(runs)
    a = runs[runs.planner == "prt-v"].plan_time_s.astype(float).median()
    b = runs[runs.planner == "ompl-rrtconnect"].plan_time_s.astype(float).median()
    assert c.matched_runs == 9 and c.median_a_s == pytest.approx(a)
    assert c.median_b_s == pytest.approx(b) and c.ratio == pytest.approx(a / b)
    text = write_report(res, tmp_path / "r.html").read_text(encoding="utf-8")
    peers = text[text.index('<section id="peers"'):text.index('<section id="figures"')]
    assert re.search(rf"{a:.3f} s / {b:.3f} s = {a / b:.3f}", peers)
    # only runs on shared (workspace, condition, seed) keys count
    assert compare_planners(runs[runs.planner != "prt-v"]) is None


def test_default_out_and_bad_folders(tmp_path, results_dir):
    runner = CliRunner()
    result = runner.invoke(CLI, ["report", str(results_dir)])
    assert result.exit_code == 0 and (results_dir / "report.html").is_file()
    assert (results_dir / "report.html").stat().st_mode & 0o044 == 0o044
    for bad in (tmp_path / "missing", results_dir / "runs.csv"):
        result = runner.invoke(CLI, ["report", str(bad)])
        assert result.exit_code == 2 and result.output.startswith(f"error: {bad}")
    result = runner.invoke(CLI, ["report", str(results_dir), "--out", str(tmp_path)])
    assert result.exit_code == 2 and "is a directory" in result.output  # click says so


def test_report_of_a_folder_without_meta_or_figures(tmp_path, build_results):
    folder = build_results(tmp_path / "bare", figures=False)
    (folder / "meta.json").unlink()
    (folder / "table1.csv").unlink()
    text = write_report(folder, tmp_path / "r.html").read_text(encoding="utf-8")
    assert "No meta.json" in text and "No figures" in text and "computed from the runs" in text
    assert outline(text).sections == ["config", "table1", "peers", "figures", "failures"]


# ---------------------------------------------------------------------------- paper layout
def _paper_tables(text: str) -> list[tuple[str, list[list[str]]]]:
    """``[(caption, rows of cell texts)]`` of the Table I tables (class "paper")."""
    out = []
    for chunk in text.split('<table class="paper">')[1:]:
        chunk = chunk.split("</table>")[0]
        caption = re.search(r"<caption>(.*?)</caption>", chunk).group(1)
        rows = [[html.unescape(re.sub(r"<[^>]+>", "", c)).strip()
                 for c in re.findall(r"<t[hd][^>]*>(.*?)</t[hd]>", row)]
                for row in re.findall(r"<tr>(.*?)</tr>", chunk)]
        out.append((html.unescape(caption), rows))
    return out


def test_table1_is_one_paper_table_per_workspace(tmp_path, results_dir):
    from prtv_bench.results.tables import summarize, to_markdown

    res = load_results(results_dir)
    text = write_report(res, tmp_path / "r.html", animation=False).read_text("utf-8")
    tables = _paper_tables(text)
    assert [c.split(" (")[0] for c, _ in tables] == ["Table I: ws1_random_circles",
                                                      "Table I: ws2_zigzag"]
    md = to_markdown(summarize(res.runs))
    for _caption, (header, *rows) in tables:
        assert header == ["", "prt", "prt-v", "ompl-rrtconnect"]      # planners as columns
        assert [r[0] for r in rows][:4] == [
            "Executable success ratio", "Executable success, 95 % Wilson interval",
            "Success ratio", "Success ratio, 95 % Wilson interval"]      # metrics as rows
        for r in rows:                                  # the numbers of table1.md
            assert "| " + " | ".join(x.replace("|", "\\|") for x in r) + " |" in md
    # no table wider than the page: Table I has label + planners columns; the raw
    # table1.csv is folded away in a <details>, the others are narrow
    for chunk in text.split("<table")[1:]:
        head = chunk.split("</tr>")[0]
        assert head.count("<th") + head.count("<td") <= 10
    assert 'id="locomotion"' in text and '<a href="#locomotion">' in text



def test_long_table1_cells_wrap_inside_their_column():
    """A long "violations by constraint" cell wraps (class wrap) instead of widening Table I
    past a 1280 px page; numbers and the metric names keep their cells."""
    from prtv_bench.report.parts import WRAP_CHARS, _grid_html

    long = "node_angle 100, manipulability 100, stability 93, member_length 49"
    html = _grid_html("Table I: ws", ["", "PRT", "PRT-V"], [
        ["Runs with violations, by constraint", "none", long],
        ["Median total steps", "596.0", "111.0"]], ["l", "r", "r"])
    assert len(long) > WRAP_CHARS
    assert f'<td class="wrap">{long}</td>' in html
    assert "<td>596.0</td>" in html
    assert '<td class="t">Runs with violations, by constraint</td>' in html
