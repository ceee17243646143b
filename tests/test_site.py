"""The documentation site as a reader sees it: one page of each kind opened in chromium at 1280 x 800, offline.

The site is built by ``make docs`` (Sphinx, its gallery executed), which then runs this file on it; in ``make test``
these tests skip when no site has been built (``out/docs``, or ``NTRAILER_SITE``). Each page kind is checked for
what a reader would notice: mathematics typeset by the bundled MathJax (its output elements present, no raw
``$``/``\\(`` left in the text), code blocks that fit their column (no sideways scroll), no empty sidebar, every
image loaded, and no request leaving the machine (the site renders offline). Screenshots go to ``out/site/``; the
landing page's and a gallery example's are the ones the docs could embed.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
SITE = Path(os.environ.get("NTRAILER_SITE", ROOT / "out" / "docs"))
SHOTS = ROOT / "out" / "site"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"]

#: one page of each kind, and whether it carries mathematics
PAGES = {
    "landing": ("index.html", False),
    "getting-started": ("getting-started.html", False),
    "model": ("model.html", True),
    "specification": ("spec.html", True),
    "guide": ("guide/units.html", False),
    "api": ("generated/ntrailer.simulate.html", False),
    "gallery-index": ("auto_examples/index.html", False),
    "gallery-example": (None, False),  # the first executed example
}

pytestmark = pytest.mark.skipif(not (SITE / "index.html").exists(),
                                reason=f"no documentation site at {SITE}: `make docs` builds it and runs this file")


def _page_path(kind: str) -> Path:
    rel, _ = PAGES[kind]
    if rel is None:
        examples = sorted((SITE / "auto_examples").glob("plot_*.html"))
        assert examples, "the gallery has no executed example"
        return examples[0]
    return SITE / rel


@pytest.fixture(scope="module")
def browser():
    if not os.path.exists(CHROMIUM):
        pytest.fail("chromium is not installed: `make test` installs Debian's chromium (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    SHOTS.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    pg = browser.new_page(viewport={"width": 1280, "height": 800})
    pg.outside = []  # every request for something not on this machine
    pg.route("**/*", lambda route: route.continue_() if route.request.url.startswith(("file:", "data:", "blob:"))
             else (pg.outside.append(route.request.url), route.abort()))
    yield pg
    pg.close()


def _open(page, kind: str) -> None:
    path = _page_path(kind)
    assert path.exists(), path
    page.goto(path.as_uri(), wait_until="load")
    if PAGES[kind][1]:  # MathJax typesets after the page loads: wait for its promise
        page.wait_for_function("window.MathJax && MathJax.startup && MathJax.startup.promise", timeout=30000)
        page.evaluate("MathJax.startup.promise")


@pytest.mark.parametrize("kind", list(PAGES))
def test_a_page_reads_well_at_1280_pixels_offline(page, kind):
    _open(page, kind)
    page.screenshot(path=str(SHOTS / f"{kind}.png"))
    assert page.outside == [], f"requests leaving the machine: {page.outside}"
    # code blocks fit their column: no sideways scroll
    wide = page.eval_on_selector_all(
        "article pre", "els => els.filter(e => e.scrollWidth > e.clientWidth + 1).map(e => e.textContent.slice(0, 80))")
    assert wide == [], f"code blocks that scroll sideways: {wide}"
    # no empty sidebar: a sidebar shown has something in it
    empty = page.eval_on_selector_all(
        ".bd-sidebar-primary, .bd-sidebar-secondary",
        "els => els.filter(e => e.offsetWidth > 0 && e.innerText.trim() === '').map(e => e.className)")
    assert empty == [], f"empty sidebars: {empty}"
    # every image loads
    broken = page.eval_on_selector_all("img", "els => els.filter(e => !(e.complete && e.naturalWidth > 0)).map(e => e.src)")
    assert broken == [], f"images that did not load: {broken}"


@pytest.mark.parametrize("kind", [k for k, (_, math) in PAGES.items() if math])
def test_mathematics_is_typeset_by_the_bundled_mathjax(page, kind):
    _open(page, kind)
    assert page.evaluate("MathJax.version").startswith("3.")
    n = page.eval_on_selector_all("mjx-container", "els => els.length")
    assert n >= 20, n
    # no mathematics left raw in the text a reader sees (code blocks aside)
    text = page.evaluate("(() => { const a = document.querySelector('article').cloneNode(true); "
                         "a.querySelectorAll('pre, code, mjx-container, script').forEach(e => e.remove()); "
                         "return a.innerText; })()")
    raw = re.findall(r"\$\$|\\\(|\\\[|\\frac|\\alpha|\\sum|\$[^$\s][^$]*\$", text)
    assert raw == [], raw[:10]


def test_a_docstrings_equation_number_links_to_the_specification(page):
    page.goto((SITE / "generated" / "ntrailer.from_torus.html").as_uri(), wait_until="load")
    links = page.eval_on_selector_all("article a[href*='spec.html#eq-']", "els => els.map(e => [e.textContent, e.href])")
    assert ["[3.25]", "[3.2]"] == [t for t, _ in links][:2], links  # the docstring cites [3.25], then [3.2]
    page.click("article a[href*='spec.html#eq-3-25']")
    page.wait_for_url("**/spec.html#eq-3-25")
    assert page.text_content("#eq-3-25") == "[3.25]"  # the anchor is the specification's own number
    assert page.eval_on_selector_all("span.equation-number", "els => els.length") >= 40


def test_the_landing_page_shows_a_convoy_the_install_line_and_four_things_to_do(page):
    _open(page, "landing")
    assert page.eval_on_selector_all("article img", "els => els.filter(e => e.naturalWidth > 0).length") >= 1
    assert "make demo" in page.text_content("article")
    cards = page.eval_on_selector_all(".nt-card", "els => els.map(e => [e.querySelector('strong').textContent, "
                                                   "e.getBoundingClientRect().width])")
    assert [c for c, _ in cards] == ["Simulate any convoy", "Plan, follow and reverse", "Watch and drive it",
                                     "Get the theory's answers"]
    assert all(w > 250 for _, w in cards)  # two by two across the column, not squeezed
