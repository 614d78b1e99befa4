"""HTML helpers of the report pages: escaping, number formatting, sections, tables and
embedded PNG figures (shared by :mod:`.html` and :mod:`.parts`)."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

import pandas as pd

from prtv_bench.export import as_float, is_missing

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _section(sid: str, title: str, body: str) -> str:
    return f'<section id="{sid}"><h2>{_e(title)}</h2>\n{body}\n</section>\n'


def _figure(path: Path, folder: Path) -> str:
    rel = path.relative_to(folder) if path.is_relative_to(folder) else path
    try:
        data = path.read_bytes()
    except OSError as err:
        return f'<p class="bad">{_e(str(rel))}: unreadable ({_e(str(err))})</p>'
    if not data.startswith(PNG_MAGIC):
        return f'<p class="bad">{_e(str(rel))}: not a PNG file</p>'
    b64 = base64.b64encode(data).decode("ascii")
    caption = path.stem.replace("_", " ")
    return (f'<figure><img alt="{_e(caption)}" src="data:image/png;base64,{b64}">'
            f"<figcaption>{_e(caption)} <span class=\"note\">({_e(str(rel))})</span>"
            f"</figcaption></figure>")


def _table_html(df: pd.DataFrame) -> str:
    if df.empty:
        return '<p class="note">(empty)</p>'
    cols = list(df.columns)
    head = "".join(f'<th class="t">{_e(str(c))}</th>' for c in cols)
    body = []
    for _, row in df.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            text = "" if is_missing(v) else (_fmt(v) if isinstance(v, float) else str(v))
            cls = "" if isinstance(v, (int, float)) and not isinstance(v, bool) else ' class="t"'
            cells.append(f"<td{cls}>{_e(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return (f'<div class="scroll"><table><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(body)}</tbody></table></div>")


def _fmt(value: Any, digits: int = 3) -> str:
    f = as_float(value)
    if f is None:
        return "–"
    if digits == 3 and abs(f) >= 100:
        return f"{f:.1f}"
    return f"{f:.{digits}f}"


def _short(value: Any, limit: int = 200) -> str:
    text = json.dumps(value, default=str) if not isinstance(value, str) else value
    return text if len(text) <= limit else text[:limit] + "…"


def _e(text: str) -> str:
    return html.escape(str(text), quote=True)
