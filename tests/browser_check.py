"""Open pages of the built book in headless Debian Chromium and report what a reader would see.

Used by ``tests/test_book_build.py``; also a small CLI for screenshots::

    .venv/bin/python tests/browser_check.py _build/html/book/intro.html /tmp/intro.png
    .venv/bin/python tests/browser_check.py _build/html/book/intro.html /tmp/menu.png --phone

Chromium comes from Debian (``apt-get install chromium``) and is driven by the PyPI
``playwright`` package; ``playwright install`` (which downloads browsers) is never needed.
"""

from __future__ import annotations

import argparse
import re
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple
from urllib.parse import urljoin, urlsplit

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
DESKTOP = {"width": 1280, "height": 900}
PHONE = {"width": 390, "height": 844}
MATHJAX_TIMEOUT_MS = 15_000
# The one failure a file:// page cannot avoid: Chromium gives file:// pages the origin 'null'
# and refuses them the theme's Font Awesome web fonts (fonts are always fetched with CORS);
# the icons are still drawn, as SVG, by the theme's fontawesome script. Ignored for file://
# pages only, matched on the font's URL; inspect_page() with a URL checks pages over http,
# where nothing may fail.
_FILE_FONT = re.compile(r"file://\S*/_static/vendor/fontawesome/\S*\.(?:woff2?|ttf)")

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
    console_errors: list[str] = field(default_factory=list)  # console.error and failed loads
    # outputs, tables and displayed equations wider than the content column (see _OVERFLOW_JS)
    overflows: list[dict] = field(default_factory=list)
    # the page's <link rel="icon"> targets: {"href": absolute URL, "status": HTTP status of the
    # browser's request for it, or None if it was never requested or failed}
    icons: list[dict] = field(default_factory=list)


@dataclass
class MenuReport:
    """The primary sidebar (chapter list) at phone width, before and after the menu click."""

    url: str
    links: int = 0  # chapter-list links on the page
    visible_before: int = 0
    visible_after: int = 0
    button: str | None = None  # the menu button that was clicked


# Elements of the main column (outputs, tables, displayed math) whose content is wider than
# they are (they scroll or clip) or that reach past the column's right edge, innermost only.
_OVERFLOW_JS = """() => {
  const main = document.querySelector('article.bd-article') || document.querySelector('main');
  if (!main) return [];
  const right = main.getBoundingClientRect().right;
  const sel = ['.cell_output', '.cell_output .output', '.cell_output pre', 'table',
               '.pst-scrollable-table-container', '.table-wrapper', 'div.math',
               'mjx-container[display="true"]'].join(', ');
  const name = el => el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') +
    Array.from(el.classList).slice(0, 4).map(c => '.' + c).join('');
  const flagged = [];
  for (const el of main.querySelectorAll(sel)) {
    const r = el.getBoundingClientRect();
    if (r.width === 0 || r.height === 0) continue;  // not displayed (e.g. collapsed)
    const scroll = el.scrollWidth - el.clientWidth;
    const past = r.right - right;
    if (scroll > 1 || past > 1) flagged.push({el, scroll, past, width: r.width});
  }
  return flagged
    .filter(f => !flagged.some(g => g !== f && f.el.contains(g.el)))
    .map(f => {
      let widest = null, w = 0;
      for (const c of f.el.querySelectorAll('*')) {
        const cw = c.getBoundingClientRect().right;
        if (cw > w) { w = cw; widest = c; }
      }
      const section = f.el.closest('section[id]');
      return {
        element: name(f.el),
        widest_child: widest ? name(widest) : null,
        section: section ? section.id : null,
        width: Math.round(f.width),
        content_width: Math.round(f.el.scrollWidth),
        past_column: Math.round(f.past),
        text: f.el.textContent.trim().replace(/\\s+/g, ' ').slice(0, 80),
      };
    });
}"""

# Chapter-list links visible on screen (displayed, not hidden, inside the viewport).
_VISIBLE_LINKS_JS = """() => Array.from(document.querySelectorAll('nav.bd-links a.reference'))
  .filter(a => {
    const r = a.getBoundingClientRect();
    return a.checkVisibility({checkOpacity: true, checkVisibilityCSS: true}) &&
      r.width > 0 && r.right > 0 && r.left < window.innerWidth &&
      r.bottom > 0 && r.top < window.innerHeight;
  }).length"""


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


def _watch_requests(page, report: PageReport, local: tuple[str, ...] = LOCAL_SCHEMES) -> None:
    """Record in ``report`` every request and websocket of ``page`` whose URL does not start
    with one of ``local``."""

    def record(url: str) -> None:
        if not url.startswith(local) and url not in report.external_requests:
            report.external_requests.append(url)

    page.on("request", lambda request: record(request.url))
    page.on("websocket", lambda ws: record(ws.url))


def _meta_refresh_target(path: Path, url: str | None = None) -> str | None:
    """Absolute URL a ``<meta http-equiv="refresh">`` page redirects to, if any: a file://
    URL, or relative to ``url`` where the page was loaded from there."""
    match = re.search(
        r'<meta[^>]+http-equiv="refresh"[^>]+content="[^"]*url=([^"]+)"',
        path.read_text(encoding="utf-8", errors="replace"),
        flags=re.IGNORECASE,
    )
    if not match:
        return None
    if url is not None:
        return urljoin(url, match.group(1).strip())
    return (path.resolve().parent / match.group(1).strip()).resolve().as_uri()


def _record_errors(page, report: PageReport, ignore: re.Pattern | None = None) -> dict:
    """Collect console errors, failed loads of local files (including HTTP error statuses
    from the loopback server) and uncaught JavaScript errors, except messages and URLs that
    match ``ignore``. Returns a dict, filled as the page loads, of the status of every
    response by URL."""
    statuses: dict[str, int] = {}

    def skip(*texts: str) -> bool:
        return bool(ignore) and any(ignore.search(s) for s in texts if s)

    def on_console(msg) -> None:
        where = (msg.location or {}).get("url", "")
        if msg.type == "error" and not skip(msg.text, where):
            report.console_errors.append(f"{msg.text} ({where})" if where else msg.text)

    def on_failed(request) -> None:
        if not request.url.startswith(("data:", "blob:")) and not skip(request.url):
            local = request.url.startswith(("file:", "http://127.0.0.1"))
            if local:
                report.failed_requests.append(f"{request.url} ({request.failure})")

    def on_response(response) -> None:
        statuses[response.url] = response.status
        if response.status >= 400 and response.url.startswith("http://127.0.0.1") and not skip(
            response.url
        ):
            report.failed_requests.append(f"{response.url} (HTTP {response.status})")

    page.on("console", on_console)
    page.on("requestfailed", on_failed)
    page.on("response", on_response)
    page.on("pageerror", lambda exc: report.page_errors.append(str(exc)))
    return statuses


# The targets of the page's icon links. With one, Chromium fetches it (a request the page
# sees); without, it asks the server for /favicon.ico on its own (not a page request: only the
# console error of a 404 shows it, which inspect_page over http does not ignore).
_ICON_LINKS_JS = """() => Array.from(document.querySelectorAll('link[rel~="icon"]'))
  .map(l => l.href)"""


def _icons(page, statuses: dict) -> list[dict]:
    return [{"href": href, "status": statuses.get(href)}
            for href in page.evaluate(_ICON_LINKS_JS)]


def _wait_for_mathjax(page, report: PageReport) -> None:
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


def inspect_page(browser, path: Path, url: str | None = None) -> PageReport:
    """Load the page ``path`` (an HTML file of the build) at desktop width, wait for MathJax,
    measure overflowing outputs, click every animation's 'Next frame', and report.

    Without ``url`` the file itself is opened (file://; the Font Awesome fonts' CORS failure,
    which no file:// page can avoid, is ignored). With ``url``, the page's address on a
    loopback server of the build, it is loaded from there: nothing is ignored (a missing icon
    is a 404 there), requests to other origins are recorded, and the report waits until the
    network is idle, so that the icon's request and late errors are in it. (Served pages are
    not routed through Playwright: with a route, Chromium never asks for ``/favicon.ico``, the
    request that shows a page without an icon link; file:// pages are, and other requests are
    aborted there.)
    """
    served = url is not None
    url = url if served else path.resolve().as_uri()
    report = PageReport(url=url)
    local = LOCAL_SCHEMES
    if served:
        parts = urlsplit(url)
        local = (*LOCAL_SCHEMES, f"{parts.scheme}://{parts.netloc}/")
    context = browser.new_context(viewport=DESKTOP)
    try:
        if not served:
            _guard_network(context, report)
        page = context.new_page()
        _watch_requests(page, report, local)
        statuses = _record_errors(page, report, ignore=None if served else _FILE_FONT)
        page.goto(url, wait_until="load")
        redirect = _meta_refresh_target(path, url if served else None)
        if redirect:  # e.g. index.html -> book/intro.html; inspect where the reader lands
            page.wait_for_url(redirect, wait_until="load", timeout=10_000)
        if served:
            page.wait_for_load_state("networkidle", timeout=10_000)

        _wait_for_mathjax(page, report)
        report.visible_text = page.evaluate(_VISIBLE_TEXT_JS)
        report.images = page.evaluate(_IMAGES_JS)
        report.overflows = page.evaluate(_OVERFLOW_JS)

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
        if served:
            page.wait_for_timeout(200)  # a console message that arrives late
        report.icons = _icons(page, statuses)
    finally:
        context.close()
    return report


@contextmanager
def _phone_page(browser, path: Path, report: PageReport):
    """``path`` opened at 390x844 (local files only, meta refresh followed); the page. What
    :func:`inspect_page` records of a file:// page is recorded in ``report`` (requests
    elsewhere, console and JavaScript errors, failed loads)."""
    context = browser.new_context(viewport=PHONE)
    try:
        _guard_network(context, report)
        page = context.new_page()
        _watch_requests(page, report)
        _record_errors(page, report, ignore=_FILE_FONT)
        page.goto(path.resolve().as_uri(), wait_until="load")
        redirect = _meta_refresh_target(path)
        if redirect:
            page.wait_for_url(redirect, wait_until="load", timeout=10_000)
        yield page
    finally:
        context.close()


def _menu(page, report: MenuReport) -> None:
    """Click the visible menu button of ``page`` and count the chapters it shows."""
    report.links = page.locator("nav.bd-links a.reference").count()
    report.visible_before = page.evaluate(_VISIBLE_LINKS_JS)
    for button in page.locator(".primary-toggle").all():
        if button.is_visible():
            report.button = button.get_attribute("class")
            button.click()
            try:
                page.wait_for_function(f"() => ({_VISIBLE_LINKS_JS})() > 0", timeout=5_000)
            except Exception:  # noqa: BLE001 - a menu that stays shut is asserted later
                pass
            page.wait_for_timeout(300)  # let the slide-in transition finish
            report.visible_after = page.evaluate(_VISIBLE_LINKS_JS)
            break


@dataclass
class PhoneReport:
    """How one page fits a phone (390 px): the document's width and the elements too wide."""

    url: str
    document_width: int = 0  # scrollWidth of the page: more than 390 means sideways scrolling
    overflows: list[dict] = field(default_factory=list)  # as PageReport.overflows


class PhoneCheck(NamedTuple):
    """What :func:`phone_check` saw in its one page load."""

    fit: PhoneReport
    menu: MenuReport
    offline: PageReport  # what the page did opened from disk (file://)


def phone_check(browser, path: Path) -> PhoneCheck:
    """Open the file ``path`` at 390x844, wait for MathJax, measure what does not fit; then
    click the menu button and count the chapters it shows. One page load for both, which
    also reports what the page did opened from disk (file://: requests elsewhere, errors,
    MathJax), as :func:`inspect_page` does without a URL."""
    url = path.resolve().as_uri()
    fit, menu, offline = PhoneReport(url=url), MenuReport(url=url), PageReport(url=url)
    with _phone_page(browser, path, offline) as page:
        _wait_for_mathjax(page, offline)
        offline.visible_text = page.evaluate(_VISIBLE_TEXT_JS)
        fit.document_width = page.evaluate("() => document.documentElement.scrollWidth")
        fit.overflows = page.evaluate(_OVERFLOW_JS)
        _menu(page, menu)
    return PhoneCheck(fit, menu, offline)


def screenshot(path: Path, out: Path, full_page: bool = False, phone: bool = False) -> None:
    """Save a screenshot of ``path`` (after MathJax) to ``out``; at phone width, with the
    menu opened."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = launch(p)
        try:
            context = browser.new_context(viewport=PHONE if phone else DESKTOP)
            context.route(
                "**/*",
                lambda r: r.continue_() if r.request.url.startswith(LOCAL_SCHEMES) else r.abort(),
            )
            page = context.new_page()
            page.goto(path.resolve().as_uri(), wait_until="load")
            _wait_for_mathjax(page, PageReport(url=""))
            if phone:
                page.locator(".primary-toggle").filter(visible=True).first.click()
                page.wait_for_timeout(500)
            page.screenshot(path=str(out), full_page=full_page)
            context.close()
        finally:
            browser.close()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Screenshot a page of the built book.")
    parser.add_argument("page", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--full", action="store_true", help="the whole page, not the viewport")
    parser.add_argument("--phone", action="store_true", help="390x844 with the menu opened")
    args = parser.parse_args()
    screenshot(args.page, args.out, full_page=args.full, phone=args.phone)
    print(f"saved {args.out}")
