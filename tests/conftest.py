"""Fixtures shared by the browser tests (built book and JupyterLab)."""

from __future__ import annotations

import os

import browser_check
import pytest


@pytest.fixture(scope="session")
def browser():
    """Debian's headless Chromium; skipped without it, failed when ``CI=true``."""
    if not browser_check.chromium_available():
        reason = f"{browser_check.CHROMIUM} not found (apt-get install chromium)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"CI=true but {reason}", pytrace=False)
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = browser_check.launch(p)
        yield b
        b.close()


#: Under pytest-xdist (``--dist loadgroup``) the browser checks of one page go to one worker,
#: so each page is loaded once per kind of check (the per-page report caches), and the
#: pages are shared out over the workers (each launches its own Chromium, about a second);
#: every JupyterLab check goes to one worker, so the server starts once.
_PAGE_FIXTURES = {"reports", "phone_reports", "served_book"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        names = set(getattr(item, "fixturenames", ()))
        if "lab" in names:
            item.add_marker(pytest.mark.xdist_group("jupyterlab"))
        elif names & _PAGE_FIXTURES:
            page = getattr(item, "callspec", None) and item.callspec.params.get("page")
            item.add_marker(pytest.mark.xdist_group(f"page:{page or 'all'}"))
