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


#: fixtures built once per test run: under pytest-xdist every test that uses one goes to the
#: same worker (``--dist loadgroup``), so Chromium, the built book's server and JupyterLab
#: start once, not once per worker
_SHARED = {"browser", "book_html", "reports", "phone_reports", "served_book", "lab"}


def pytest_collection_modifyitems(config, items):
    for item in items:
        if _SHARED & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.xdist_group("browser"))
