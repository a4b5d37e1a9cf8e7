"""A report as data (sections of text, tables and pictures), rendered to Markdown and to one HTML file.

Pictures are embedded in the HTML as base64 PNG, so the file is self-contained; the Markdown links
them by a path relative to the report.
"""

from __future__ import annotations

import base64
import html
import os
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]
    align_right_from: int = 1  # columns from this index on are numbers


@dataclass
class Section:
    title: str
    text: str = ""
    tables: list[Table] = field(default_factory=list)
    images: list[tuple[str, Path]] = field(default_factory=list)  # (caption, PNG path)


def fmt(v: float | None, digits: int = 3) -> str:
    """A number for a table cell; '–' where there is none."""
    return "–" if v is None else f"{v:.{digits}f}"


def table_markdown(t: Table) -> str:
    """One table as Markdown (header, alignment row, rows; numbers right-aligned)."""
    lines = ["| " + " | ".join(t.header) + " |",
             "|" + "|".join("---" if i < t.align_right_from else "---:" for i in range(len(t.header))) + "|"]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in t.rows]
    return "\n".join(lines) + "\n"


def to_markdown(title: str, intro: str, sections: list[Section], base: Path) -> str:
    lines = [f"# {title}", "", intro, ""]
    for s in sections:
        lines += [f"## {s.title}", ""]
        if s.text:
            lines += [s.text, ""]
        for t in s.tables:
            lines += [table_markdown(t)]
        for cap, path in s.images:
            lines += [f"![{cap}]({os.path.relpath(path, base)})", "", f"*{cap}*", ""]
    return "\n".join(lines).rstrip() + "\n"


_CSS = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px}"
        "th{background:#eee}td.n{text-align:right;font-variant-numeric:tabular-nums}"
        "img{max-width:100%;border:1px solid #ddd}figcaption{font-style:italic;margin-bottom:1.5em}")


def to_html(title: str, intro: str, sections: list[Section]) -> str:
    e = html.escape
    out = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{e(title)}</title><style>{_CSS}</style>"
           f"</head><body><h1>{e(title)}</h1><p>{e(intro)}</p>"]
    for s in sections:
        out.append(f"<h2>{e(s.title)}</h2>")
        if s.text:
            out += [f"<p>{e(p)}</p>" for p in s.text.split("\n\n")]
        for t in s.tables:
            out.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in t.header) + "</tr>")
            for r in t.rows:
                cells = "".join(f"<td class='n'>{e(c)}</td>" if i >= t.align_right_from else f"<td>{e(c)}</td>"
                                for i, c in enumerate(r))
                out.append(f"<tr>{cells}</tr>")
            out.append("</table>")
        for cap, path in s.images:
            data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
            out.append(f"<figure><img alt='{e(cap)}' src='data:image/png;base64,{data}'>"
                       f"<figcaption>{e(cap)}</figcaption></figure>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
