"""``report.html`` beside the demo's ``report.md``: the same text, tables and figures as a web page.

The markdown the report writers produce is a small subset (headings, pipe tables, bullet lists,
paragraphs; bold, code, links and images inline), turned into HTML here without a markdown
library; everything else is shown as escaped text.
"""
from __future__ import annotations

import html
import re
from pathlib import Path

from manifests import atomic

STYLE = """body { max-width: 70rem; margin: 0 auto; padding: 0 1.2rem 3rem; color: #1d2330;
  font: 15px/1.5 system-ui, -apple-system, "Segoe UI", sans-serif; }
table { border-collapse: collapse; margin: 0.6rem 0 1rem; font-size: 14px; }
th, td { border: 1px solid #d9dde5; padding: 0.25rem 0.6rem; text-align: left; }
th { background: #eef0f4; }
img { max-width: 100%; }
code { background: #eef0f4; padding: 0 0.2rem; border-radius: 3px; }
a { color: #2458d3; }"""
BLOCK_START = re.compile(r"(#{1,6} |\||- )")


def inline(text: str) -> str:
    """One line of markdown as HTML: escaped, with ``code``, **bold**, images and links."""
    out = html.escape(text)
    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", out)
    out = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", out)
    out = re.sub(r"!\[([^\]]*)\]\(([^)\s]+)\)", r'<img src="\2" alt="\1">', out)
    return re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', out)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _table(lines: list[str]) -> str:
    """A pipe table (header, ``|---|`` rule, rows) as an HTML table."""
    head = "".join(f"<th>{inline(c)}</th>" for c in _cells(lines[0]))
    rows = ["<tr>" + "".join(f"<td>{inline(c)}</td>" for c in _cells(line)) + "</tr>"
            for line in lines[1:] if not re.fullmatch(r"\|?[-:| ]+\|?", line.strip())]
    return f"<table>\n<tr>{head}</tr>\n" + "\n".join(rows) + "\n</table>"


def render(markdown: str) -> str:
    """The HTML body of ``markdown`` (the subset in the module docstring)."""
    lines, out, i = markdown.splitlines(), [], 0
    while i < len(lines):
        line = lines[i]
        if not line.strip():
            i += 1
        elif heading := re.match(r"(#{1,6}) (.*)", line):
            level = len(heading.group(1))
            out.append(f"<h{level}>{inline(heading.group(2))}</h{level}>")
            i += 1
        elif line.startswith("|"):
            start = i
            while i < len(lines) and lines[i].startswith("|"):
                i += 1
            out.append(_table(lines[start:i]))
        elif line.startswith("- "):
            items = []
            while i < len(lines) and (lines[i].startswith("- ") or (lines[i].startswith("  ") and items)):
                if lines[i].startswith("- "):
                    items.append(lines[i][2:])
                else:
                    items[-1] += " " + lines[i].strip()
                i += 1
            out.append("<ul>\n" + "\n".join(f"<li>{inline(item)}</li>" for item in items) + "\n</ul>")
        else:
            start = i
            while i < len(lines) and lines[i].strip() and (i == start or not BLOCK_START.match(lines[i])):
                i += 1
            out.append("<p>" + inline(" ".join(s.strip() for s in lines[start:i])) + "</p>")
    return "\n".join(out)


def write_html(markdown_path: Path) -> Path:
    """Write ``report.html`` beside ``markdown_path`` (figures and links keep their relative paths)."""
    text = Path(markdown_path).read_text()
    title = next((line.lstrip("# ") for line in text.splitlines() if line.startswith("# ")), "report")
    page = (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>{html.escape(title)}</title>\n<style>\n{STYLE}\n</style>\n</head>\n<body>\n"
            f"{render(text)}\n</body>\n</html>\n")
    path = Path(markdown_path).with_suffix(".html")
    atomic.write_bytes(path, page.encode())
    return path
