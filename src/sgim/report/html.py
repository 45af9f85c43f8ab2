"""``report.html``: report.md as one self-contained page, every figure embedded as a base64 PNG (no network).

It is rendered from report.md itself, so whatever the Markdown report holds (tables, claims, details,
figures) the page holds too. Only the Markdown report.md uses is understood: ``#`` headings, pipe tables,
``- `` lists, ``![alt](figures/name.png)`` images, ``**bold**`` and ```code```, backslash escapes of
Markdown's punctuation (how report.md writes condition names), and the ``<details>``/``<summary>`` lines;
every other character is escaped. Only the report's own figures are embedded: an image line naming any other
file is shown as text.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

STYLE = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:0.9em;display:block;overflow-x:auto}
td,th{border:1px solid #ccc;padding:4px 8px}th{background:#f3f3f3}
img{max-width:100%;display:block;margin:1em 0}figure{margin:1.5em 0}
figcaption{color:#555;font-size:0.9em}code{background:#f3f3f3;padding:0 3px}"""
IMAGE = re.compile(r"^!\[([^\]]*)\]\((figures/[A-Za-z0-9_.-]+\.png)\)$")
ESCAPED = re.compile(r"\\([\\`*_\[\]()!<>#|$~])")     # what sgim.report.build.markdown_text escapes
DETAILS = re.compile(r"^<details><summary>([^<]*)</summary>$")


def _inline(text: str) -> str:
    """Escaped text with **bold**, `code` and backslash escapes (an escaped character is only itself)."""
    kept: list[str] = []

    def hold(match: re.Match) -> str:
        kept.append(match.group(1))
        return f"\x00{len(kept) - 1}\x00"

    out = html.escape(ESCAPED.sub(hold, text.replace("\x00", "")), quote=False)
    out = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", out)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    return re.sub("\x00(\\d+)\x00", lambda m: html.escape(kept[int(m.group(1))]), out)


def _cells(line: str) -> list[str]:
    """The cells of a table row, split at every ``|`` that is not escaped."""
    cells, cell, i = [], "", 0
    body = line.strip().removeprefix("|")
    while i < len(body):
        if body[i] == "\\" and i + 1 < len(body):
            cell += body[i:i + 2]
            i += 2
            continue
        if body[i] == "|":
            cells.append(cell.strip())
            cell = ""
        else:
            cell += body[i]
        i += 1
    if cell.strip():
        cells.append(cell.strip())
    return cells


def _image(alt: str, target: str, base: Path) -> str:
    path = (base / target).resolve()
    if not path.is_relative_to((base / "figures").resolve()) or not path.is_file():
        return f"<p>{_inline(f'![{alt}]({target})')}</p>"
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(alt)}</figcaption></figure>")


def markdown_to_html(markdown: str, base: Path, title: str = "sgim report") -> str:
    """The page for ``markdown`` whose image paths are relative to ``base``."""
    body: list[str] = []
    lines = markdown.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("|") and i + 1 < len(lines) and set(lines[i + 1].replace("|", "")) <= set("-: "):
            header, i = _cells(line), i + 2
            rows = []
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(_cells(lines[i]))
                i += 1
            body.append("<table><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in header) + "</tr>"
                        + "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in row) + "</tr>" for row in rows)
                        + "</table>")
            continue
        if line.startswith("- "):
            items = []
            while i < len(lines) and lines[i].startswith("- "):
                items.append(f"<li>{_inline(lines[i][2:])}</li>")
                i += 1
            body.append("<ul>" + "".join(items) + "</ul>")
            continue
        heading = re.match(r"^(#{1,6}) (.*)$", line)
        if heading:
            level = len(heading.group(1))
            body.append(f"<h{level}>{_inline(heading.group(2))}</h{level}>")
        elif IMAGE.match(line):
            body.append(_image(*IMAGE.match(line).groups(), base))
        elif DETAILS.match(line):
            body.append(f"<details><summary>{_inline(DETAILS.match(line).group(1))}</summary>")
        elif line == "</details>":
            body.append("</details>")
        elif line.strip():
            body.append(f"<p>{_inline(line)}</p>")
        i += 1
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f"<style>{STYLE}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")


def write_html(markdown_path: Path) -> Path:
    """Write ``report.html`` next to ``markdown_path`` (report.md) and return its path."""
    path = markdown_path.with_suffix(".html")
    path.write_text(markdown_to_html(markdown_path.read_text(), markdown_path.parent))
    return path
