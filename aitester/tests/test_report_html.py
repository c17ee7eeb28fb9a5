"""The self-contained HTML report: every picture embedded, nothing fetched from elsewhere, sortable tables, links
to the path pictures inside the page; opened in headless Chromium (Debian's chromium, driven by Playwright)."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from aitester import report
from aitester.report_html import write_html
from report_runs import experiment

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("html")
    return report.write_report(experiment(tmp), mar_window=2).with_suffix(".html")


def test_every_picture_of_the_markdown_is_embedded_and_nothing_is_external(written):
    page = written.read_text(encoding="utf-8")
    markdown = written.with_suffix(".md").read_text(encoding="utf-8")
    shown = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)
    sources = re.findall(r'<img [^>]*src="([^"]+)"', page)
    assert len(shown) == len(sources) == 8  # 3 plots, 2 state machines, 3 test paths
    assert all(s.startswith(("data:image/png;base64,", "data:image/svg+xml;base64,")) for s in sources)
    assert not re.search(r'(src|href)="(https?:)?//', page) and "<link" not in page and "<script src" not in page
    # The shortest-path table links to the pictures in the page.
    for constraint in ("C1", "C2", "C3"):
        assert f'href="#figure-paths-{constraint}-svg"' in page and f'id="figure-paths-{constraint}-svg"' in page


def test_a_missing_picture_is_an_error_naming_the_report(tmp_path):
    md = tmp_path / "report.md"
    md.write_text("# r\n\n![gone](gone.png)\n")
    with pytest.raises(FileNotFoundError, match=r"report\.md: image 'gone\.png'"):
        write_html(md)


def test_report_opens_in_headless_chromium_with_every_image_loaded(written, tmp_path):
    if not Path(CHROMIUM).is_file():
        pytest.fail(f"{CHROMIUM} is missing: ./build.sh build installs Debian's chromium")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(str(tmp_path / "profile"), executable_path=CHROMIUM,
                                                        headless=True, args=CHROMIUM_FLAGS)
        try:
            page = context.new_page()
            requested = []
            page.on("request", lambda r: requested.append(r.url))
            page.goto(written.as_uri(), wait_until="load")
            images = page.evaluate("""Array.from(document.images).map(i => ({id: i.id, complete: i.complete,
                                                                           width: i.naturalWidth}))""")
            assert len(images) == 8
            assert all(i["complete"] and i["width"] > 0 for i in images), images
            assert {re.sub(r"[?#].*", "", u) for u in requested if not u.startswith("data:")} == {written.as_uri()}
            # Sorting the RQ1 evaluation table by AITester's violations: ascending, the Total row kept last.
            table = page.locator("table").nth(1)
            header = table.locator("th", has_text="AITester OCL violations")
            header.click()
            column = table.evaluate("(t, c) => Array.from(t.tBodies[0].rows).map(r => r.cells[c].textContent)",
                                    header.evaluate("th => th.cellIndex"))
            assert column == ["1", "4", "5", "10"]
            header.click()
            column = table.evaluate("t => Array.from(t.tBodies[0].rows).map(r => r.cells[0].textContent)")
            assert column == ["Hover", "Takeoff", "Landed", "Total"]
        finally:
            context.close()
