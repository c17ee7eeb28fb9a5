"""The report as one self-contained HTML file beside its Markdown, to be mailed or attached to a review.

``write_html(report_md)`` converts ``report.md`` with Python-Markdown (tables and fenced code), embeds every
image the report shows as a ``data:`` URI, points each link to an embedded picture at that picture in the page
(the "shortest path" table links to the test-path figures below it), and adds a short inline script that
sorts a table by the column whose header is clicked (numbers numerically; a bold "Total" row stays last). The
page loads nothing from elsewhere: no fonts, stylesheets or scripts.
"""
from __future__ import annotations

import base64
import html
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import markdown
from markdown.extensions import Extension
from markdown.treeprocessors import Treeprocessor

__all__ = ["MIME_TYPES", "write_html"]

MIME_TYPES = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg"}

STYLE = """
body { font-family: sans-serif; max-width: 1400px; margin: 1em auto; padding: 0 1em; line-height: 1.4; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #eef; cursor: pointer; user-select: none; }
th[aria-sort="ascending"]::after { content: " \\25B2"; }
th[aria-sort="descending"]::after { content: " \\25BC"; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.3em 0; }
pre { background: #f6f6f6; padding: 0.5em; overflow-x: auto; }
"""

SORT_SCRIPT = """
function cellValue(row, column) {
  const text = row.cells[column] ? row.cells[column].textContent.trim() : "";
  const number = parseFloat(text.replace(/,/g, ""));
  return /^[-+]?[0-9.]/.test(text) && !isNaN(number) ? number : text.toLowerCase();
}
function compareValues(a, b) {
  if (typeof a === typeof b) return a < b ? -1 : a > b ? 1 : 0;
  return typeof a === "number" ? -1 : 1;
}
function sortTable(header) {
  const table = header.closest("table");
  const body = table.tBodies[0];
  const column = header.cellIndex;
  const ascending = header.getAttribute("aria-sort") !== "ascending";
  table.querySelectorAll("th").forEach(th => th.removeAttribute("aria-sort"));
  header.setAttribute("aria-sort", ascending ? "ascending" : "descending");
  const rows = Array.from(body.rows);
  const pinned = rows.filter(r => r.cells[0] && r.cells[0].querySelector("strong"));
  const sorted = rows.filter(r => !pinned.includes(r)).sort((a, b) => {
    const order = compareValues(cellValue(a, column), cellValue(b, column));
    return ascending ? order : -order;
  });
  sorted.concat(pinned).forEach(r => body.appendChild(r));
}
document.querySelectorAll("th").forEach(th => th.addEventListener("click", () => sortTable(th)));
"""


def _anchor(source: str) -> str:
    return "figure-" + re.sub(r"[^A-Za-z0-9_-]", "-", source)


class _EmbedImages(Treeprocessor):
    """Replaces each local ``img`` source by a data URI and links to embedded images by in-page anchors."""

    def __init__(self, md: markdown.Markdown, directory: Path) -> None:
        super().__init__(md)
        self.directory = directory

    def run(self, root: ET.Element) -> None:
        embedded = set()
        for img in root.iter("img"):
            source = img.get("src", "")
            path = self.directory / source
            mime = MIME_TYPES.get(path.suffix.lower())
            if mime is None or not path.is_file():
                raise FileNotFoundError(f"{self.directory / 'report.md'}: image {source!r} is not a file "
                                        f"of type {', '.join(MIME_TYPES)}")
            img.set("src", f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}")
            img.set("id", _anchor(source))
            embedded.add(source)
        for link in root.iter("a"):
            if link.get("href") in embedded:
                link.set("href", "#" + _anchor(link.get("href")))


class _EmbedImagesExtension(Extension):
    def __init__(self, directory: Path) -> None:
        super().__init__()
        self.directory = directory

    def extendMarkdown(self, md: markdown.Markdown) -> None:  # noqa: N802 (Python-Markdown's API name)
        # Priority 5: after "inline" (20), which makes the img and a elements.
        md.treeprocessors.register(_EmbedImages(md, self.directory), "uast_embed_images", 5)


def write_html(report_md: Path) -> Path:
    """Write ``report.html`` beside ``report_md``; returns its path."""
    report_md = Path(report_md)
    text = report_md.read_text(encoding="utf-8")
    body = markdown.markdown(text, extensions=["tables", "fenced_code",
                                               _EmbedImagesExtension(report_md.parent)])
    title = next((line[2:] for line in text.splitlines() if line.startswith("# ")), report_md.stem)
    page = (f"<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}\n"
            f"<script>{SORT_SCRIPT}</script>\n</body>\n</html>\n")
    out = report_md.with_suffix(".html")
    out.write_text(page, encoding="utf-8")
    return out
