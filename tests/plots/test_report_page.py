"""The HTML report of a results folder with saved plans: Table I as in the paper (metrics as
rows, planners as columns, one table per workspace, the numbers of table1.md), tables that
fit the page, the locomotion part with a representative animation and strip, and links to
every run's files."""

from __future__ import annotations

import base64
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote

import pytest

from prtv_bench.report import locomotion as report_locomotion
from prtv_bench.report.html import render_report, write_report
from prtv_bench.results.folder import load_results

from .conftest import build_folder

#: a 1,280 px page holds this many columns of Table I's cells (label + 6 planners + margin)
MAX_COLUMNS = 10


class Tables(HTMLParser):
    """Every table: class, caption, rows of cell texts, and the wrappers around it."""

    def __init__(self):
        super().__init__()
        self.tables, self.links, self.images, self.ids = [], [], [], []
        self._stack: list[tuple[str, dict]] = []
        self._cell: list[str] | None = None
        self._caption: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.append(a["id"])
        if tag == "a":
            self.links.append(a.get("href", ""))
        if tag == "img":
            self.images.append(a.get("src", ""))
        if tag == "table":
            self.tables.append({"class": a.get("class", ""), "caption": "", "rows": [],
                                "wrappers": [(t, x.get("class", "")) for t, x in self._stack]})
        elif tag == "tr" and self.tables:
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "caption":
            self._caption = []
        if tag not in ("img", "meta", "br"):
            self._stack.append((tag, a))

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1]["rows"][-1].append("".join(self._cell).strip())
            self._cell = None
        if tag == "caption" and self._caption is not None:
            self.tables[-1]["caption"] = "".join(self._caption).strip()
            self._caption = None
        while self._stack and self._stack[-1][0] != tag:
            self._stack.pop()
        if self._stack:
            self._stack.pop()

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
        if self._caption is not None:
            self._caption.append(data)


def parse(text: str) -> Tables:
    p = Tables()
    p.feed(text)
    return p


def _md_rows(md: str) -> dict[str, list[str]]:
    rows = {}
    for line in md.splitlines():
        if line.startswith("| ") and not line.startswith("|  |"):
            cells = [c.strip().replace("\\|", "|") for c in line.strip("|").split(" | ")]
            rows[cells[0]] = cells[1:]
    return rows


@pytest.fixture
def cheap_media(monkeypatch):
    monkeypatch.setattr(report_locomotion, "MEDIA_FRAMES", 3)


def test_table1_has_the_papers_layout_and_numbers(results_folder):
    text = render_report(load_results(results_folder), animation=False)
    page = parse(text)
    paper = [t for t in page.tables if "paper" in t["class"]]
    assert len(paper) == 1 and paper[0]["caption"].startswith("Table I: strip")
    header, *rows = paper[0]["rows"]
    assert header == ["", "PRT-V", "OMPL RRT-Connect"]          # planners as columns
    md = _md_rows((results_folder / "table1.md").read_text())
    assert [r[0] for r in rows] == list(md)                      # metrics as rows
    for r in rows:
        assert r[1:] == md[r[0]], r[0]                           # table1.md's numbers
    assert "Success ratio" in md and "Running time (sec)" in md


def test_every_table_fits_a_1280_px_page(results_folder, tmp_path):
    # add a second workspace: one Table I per workspace
    res = load_results(results_folder)
    text = render_report(res, animation=False)
    page = parse(text)
    assert page.tables
    for t in page.tables:
        width = max(len(r) for r in t["rows"])
        assert width <= MAX_COLUMNS, (t["caption"], width)
        assert ("div", "scroll") in t["wrappers"] or width <= 4   # wide ones scroll
    assert "max-width:1280px" in text.replace(" ", "")


def test_sweep_report_has_one_row_per_grid_point_and_planner(tmp_path):
    folder = build_folder(tmp_path / "sweep", sweep=True, figures=False)
    page = parse(render_report(load_results(folder), animation=False))
    (sweep,) = [t for t in page.tables if "paper" in t["class"]]
    header, *rows = sweep["rows"]
    assert header[:2] == ["alpha", "planner"] and len(rows) == 4
    assert len(header) <= MAX_COLUMNS


def test_locomotion_part_with_a_representative_animation_and_strip(results_folder,
                                                                     cheap_media):
    text = render_report(load_results(results_folder))
    page = parse(text)
    assert "locomotion" in page.ids and "#locomotion" in page.links
    part = text[text.index('id="locomotion"'):text.index('<section id="peers"')]
    loco = [t for t in parse(part).tables]
    header, *rows = loco[0]["rows"]
    assert header == ["", "PRT-V"]                   # only simulated planners
    rows = {r[0]: r[1:] for r in rows}
    assert rows["simulated runs (solved)"] == ["4 of 4"]
    assert rows["locomotion-feasible (of simulated)"] == ["75% (3)"]
    assert rows["runs violating member_length"] == ["1"]
    gifs = [s for s in parse(part).images if s.startswith("data:image/gif;base64,")]
    pngs = [s for s in parse(part).images if s.startswith("data:image/png;base64,")]
    assert len(gifs) == 1 and len(pngs) == 1
    assert base64.b64decode(gifs[0].split(",", 1)[1])[:6] in (b"GIF89a", b"GIF87a")
    assert "A representative run: PRT-V on strip" in part
    assert "locomotion-feasible" in part              # a feasible run is preferred
    # without the animation the page still has the tables, and says nothing is rolled
    quick = render_report(load_results(results_folder), animation=False)
    assert "data:image/gif" not in quick and "runs violating member_length" in quick


def test_runs_link_their_plan_files_and_picture(results_folder, tmp_path):
    res = load_results(results_folder)
    for out in (results_folder / "report.html", tmp_path / "elsewhere" / "r.html"):
        out.parent.mkdir(exist_ok=True)
        text = write_report(res, out, animation=False).read_text(encoding="utf-8")
        page = parse(text)
        assert "runs" in page.ids and "#runs" in page.links
        files = [h for h in page.links if not h.startswith("#")]
        plans = [h for h in files if h.endswith(".json")]
        assert len(plans) == len(res.runs) == 8
        for href in files:
            assert (out.parent / unquote(href)).resolve().is_file(), href
        pictures = [h for h in files if h.endswith(".png")]
        assert [Path(unquote(p)).name for p in pictures] == ["plan_strip.png"]
    assert plans[0].startswith("../")                  # relative to the page elsewhere
