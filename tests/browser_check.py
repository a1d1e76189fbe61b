"""Open pages of the built book in headless Debian Chromium and report what a reader would see.

Used by ``tests/test_book_build.py``; also a small CLI for screenshots::

    .venv/bin/python tests/browser_check.py _build/html/book/intro.html /tmp/intro.png

Chromium comes from Debian (``apt-get install chromium``) and is driven by the PyPI
``playwright`` package; ``playwright install`` (which downloads browsers) is never needed.
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-quic",
    "--no-first-run",
    "--disable-sync",
]
LOCAL_SCHEMES = ("file:", "data:", "blob:", "about:")
# JavaScript errors every page of a Jupyter Book 1.x build raises and that are harmless:
# sphinx-thebe adds its inline `const THEBE_JS_URL = ...` configuration script twice.
KNOWN_PAGE_ERRORS = ("Identifier 'THEBE_JS_URL' has already been declared",)
MATHJAX_TIMEOUT_MS = 15_000

# Text nodes outside code and MathJax output, joined; raw TeX delimiters there mean that
# MathJax did not typeset the page.
_VISIBLE_TEXT_JS = """() => {
  const skip = 'pre, code, script, style, textarea, mjx-container, .highlight';
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  const parts = [];
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    if (!n.parentElement || n.parentElement.closest(skip)) continue;
    parts.push(n.textContent);
  }
  return parts.join(' ');
}"""

_IMAGES_JS = """async () => {
  const imgs = Array.from(document.images);
  for (const img of imgs) { if (img.loading === 'lazy') img.loading = 'eager'; }
  await Promise.all(imgs.map(img => img.complete ? null : new Promise(resolve => {
    img.addEventListener('load', resolve, {once: true});
    img.addEventListener('error', resolve, {once: true});
    setTimeout(resolve, 10000);
  })));
  return imgs.map(img => ({
    src: (img.currentSrc || img.src || img.id || '(no src)').slice(0, 120),
    ok: img.complete && img.naturalWidth > 0,
  }));
}"""


@dataclass
class PageReport:
    """What one page did in the browser."""

    url: str
    external_requests: list[str] = field(default_factory=list)
    failed_requests: list[str] = field(default_factory=list)
    page_errors: list[str] = field(default_factory=list)
    math_nodes: int = 0  # elements Sphinx marked as math (span.math / div.math)
    mjx_containers: int = 0  # elements MathJax produced
    mathjax_error: str | None = None
    visible_text: str = ""
    images: list[dict] = field(default_factory=list)
    # one entry per to_jshtml animation: (id, frame before, frame after clicking "next")
    animations: list[tuple[str, str, str]] = field(default_factory=list)
    animation_icons_drawn: list[bool] = field(default_factory=list)


def chromium_available() -> bool:
    return CHROMIUM.is_file()


def launch(playwright):
    """Launch Debian's Chromium through an already started ``sync_playwright()``."""
    return playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)


def _guard_network(context, report: PageReport) -> None:
    """Abort every request that is not local, recording its URL."""

    def handle(route):
        url = route.request.url
        if url.startswith(LOCAL_SCHEMES):
            route.continue_()
        else:
            if url not in report.external_requests:
                report.external_requests.append(url)
            route.abort()

    context.route("**/*", handle)


def _meta_refresh_target(path: Path) -> str | None:
    """Absolute file:// URL a ``<meta http-equiv="refresh">`` page redirects to, if any."""
    match = re.search(
        r'<meta[^>]+http-equiv="refresh"[^>]+content="[^"]*url=([^"]+)"',
        path.read_text(encoding="utf-8", errors="replace"),
        flags=re.IGNORECASE,
    )
    if not match:
        return None
    return (path.resolve().parent / match.group(1).strip()).resolve().as_uri()


def inspect_page(browser, path: Path) -> PageReport:
    """Load ``path`` (an HTML file), wait for MathJax, click animations, and report."""
    url = path.resolve().as_uri()
    report = PageReport(url=url)
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    try:
        _guard_network(context, report)
        page = context.new_page()
        def record_request(request) -> None:
            url = request.url
            if not url.startswith(LOCAL_SCHEMES) and url not in report.external_requests:
                report.external_requests.append(url)

        page.on("request", record_request)
        page.on("websocket", lambda ws: report.external_requests.append(ws.url))
        page.on(
            "requestfailed",
            lambda r: (
                report.failed_requests.append(f"{r.url} ({r.failure})")
                if r.url.startswith("file:") else None
            ),
        )
        page.on(
            "pageerror",
            lambda exc: (
                None if str(exc) in KNOWN_PAGE_ERRORS else report.page_errors.append(str(exc))
            ),
        )
        page.goto(url, wait_until="load")
        redirect = _meta_refresh_target(path)
        if redirect:  # e.g. index.html -> book/intro.html; inspect where the reader lands
            page.wait_for_url(redirect, wait_until="load", timeout=10_000)

        report.math_nodes = page.locator("span.math, div.math").count()
        if report.math_nodes:
            try:
                page.wait_for_function(
                    "() => window.MathJax && MathJax.startup && MathJax.startup.promise",
                    timeout=MATHJAX_TIMEOUT_MS,
                )
                page.evaluate("() => MathJax.startup.promise")
            except Exception as exc:  # noqa: BLE001 - reported, asserted by the caller
                report.mathjax_error = f"{type(exc).__name__}: {exc}"
        report.mjx_containers = page.locator("mjx-container").count()
        report.visible_text = page.evaluate(_VISIBLE_TEXT_JS)
        report.images = page.evaluate(_IMAGES_JS)

        for img in page.locator('img[id^="_anim_img"]').all():
            anim_id = img.get_attribute("id").removeprefix("_anim_img")
            button = page.locator(f'button[onclick="anim{anim_id}.next_frame()"]')
            before = img.get_attribute("src") or ""
            button.scroll_into_view_if_needed()
            button.click()
            try:
                page.wait_for_function(
                    "([id, before]) => document.getElementById('_anim_img' + id).src !== before",
                    arg=[anim_id, before],
                    timeout=5_000,
                )
            except Exception:  # noqa: BLE001 - an unchanged frame is asserted by the caller
                pass
            after = img.get_attribute("src") or ""
            report.animations.append((anim_id, before, after))
            report.animation_icons_drawn.append(button.locator("svg").count() > 0)
    finally:
        context.close()
    return report


def screenshot(path: Path, out: Path, full_page: bool = False) -> PageReport:
    """Save a screenshot of ``path`` (after MathJax) to ``out`` and return the page report."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = launch(p)
        try:
            report = inspect_page(browser, path)
            context = browser.new_context(viewport={"width": 1280, "height": 900})
            context.route(
                "**/*",
                lambda r: r.continue_() if r.request.url.startswith(LOCAL_SCHEMES) else r.abort(),
            )
            page = context.new_page()
            page.goto(path.resolve().as_uri(), wait_until="load")
            if report.math_nodes:
                page.wait_for_function(
                    "() => window.MathJax && MathJax.startup && MathJax.startup.promise",
                    timeout=MATHJAX_TIMEOUT_MS,
                )
                page.evaluate("() => MathJax.startup.promise")
            page.screenshot(path=str(out), full_page=full_page)
            context.close()
        finally:
            browser.close()
    return report


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit("usage: browser_check.py PAGE.html OUT.png [--full]")
    rep = screenshot(Path(sys.argv[1]), Path(sys.argv[2]), full_page=len(sys.argv) == 4)
    print(f"saved {sys.argv[2]}; math nodes {rep.math_nodes}, mjx {rep.mjx_containers}, "
          f"external {rep.external_requests}, images {rep.images}, anims {len(rep.animations)}")
