"""The live explorers work in JupyterLab: moving a slider redraws the picture.

Starts JupyterLab headless on 127.0.0.1 (see ``lab_server.py``), opens in Debian's Chromium
the explorer cells of the kinematics chapter, of the first chapter with a grasp explorer and
of the design chapter (each chapter's explorer cells and the cells they need, not the whole
chapter: nbmake runs the chapters), runs them (with ``GRASPBOOK_TEST=1``), drags a slider of
each explorer and checks that the explorer's picture (an ``ipywidgets.Image``,
``.jupyter-widgets img``) changes.

Needs ``/usr/bin/chromium``: skipped without it, failed when ``CI=true``.
"""

from __future__ import annotations

import contextlib

import lab_server
import pytest

RUN_TIMEOUT_S = 120  # per notebook, all cells
REDRAW_TIMEOUT_MS = 30_000  # a grasp-explorer parameter change re-simulates first

# notebook -> (slider description, drag in px) in order (labels from grasplib/widgets.py).
# The grasp moves keep the object inside the finger's reach: past about phi1 = 60 deg it
# meets the outside of the finger, nothing is simulated and every picture looks the same.
EXPLORERS = {
    "01_kinematics.ipynb": [("φ1 (deg)", 60), ("θ2 (deg)", 60)],
    "02_tip_contact.ipynb": [("k1/k2", 60), ("φ1 (deg)", -30)],
}


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    with lab_server.jupyter_lab(tmp_path_factory.mktemp("lab")) as url:
        yield url


@contextlib.contextmanager
def _notebook_page(browser, lab, notebook: str):
    """A desktop page of JupyterLab with ``notebook`` open and all its cells run; on exit,
    no JavaScript error and no request outside JupyterLab may have happened."""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    try:
        page = context.new_page()
        foreign = lab_server.record_foreign_requests(page, lab)
        errors: list[str] = []
        page.on("pageerror", lambda exc: errors.append(str(exc)))
        lab_server.open_and_run_all(page, lab, lab_server.explorer_name(notebook),
                                    RUN_TIMEOUT_S)
        yield page
        assert errors == [], f"{notebook}: JavaScript errors in JupyterLab: {errors}"
        assert foreign == [], f"{notebook}: JupyterLab tried to reach {foreign}"
    finally:
        context.close()


def _wait_for_redraw(page, picture, before: str | None, timeout_ms: int,
                     condition: str = "img.src !== src") -> str | None:
    """The picture's ``src`` once ``condition`` holds (or the timeout passes)."""
    try:
        page.wait_for_function(f"([img, src]) => {condition}",
                               arg=[picture.element_handle(), before], timeout=timeout_ms)
    except Exception:  # noqa: BLE001 - the caller asserts on the returned src
        pass
    return picture.get_attribute("src")


def _grasp_explorer(page):
    """The first explorer with sliders in the open notebook, and its picture (both shown)."""
    explorer = page.locator(f"{lab_server.CURRENT_NOTEBOOK} .jp-OutputArea-output "
                            ".jupyter-widgets.widget-vbox",
                            has=page.locator(".widget-slider")).first
    explorer.wait_for(timeout=30_000)
    picture = explorer.locator("img").first
    picture.wait_for(timeout=30_000)
    return explorer, picture


@pytest.mark.parametrize("notebook", list(EXPLORERS))
def test_explorer_redraws_when_a_slider_moves(browser, lab, notebook):
    with _notebook_page(browser, lab, notebook) as page:
        explorer, picture = _grasp_explorer(page)
        for label, dx in EXPLORERS[notebook]:
            before = picture.get_attribute("src")
            assert before, f"{notebook}: the explorer shows no picture"
            value = lab_server.slider_value(page, explorer, label)
            lab_server.drag_slider(page, explorer, label, dx)
            assert lab_server.slider_value(page, explorer, label) != value, (
                f"{notebook}: dragging {label!r} did not move the slider"
            )
            after = _wait_for_redraw(page, picture, before, REDRAW_TIMEOUT_MS)
            assert after != before, f"{notebook}: dragging {label!r} did not redraw the picture"


def test_explorer_object_selector_switches_to_an_ellipse(browser, lab):
    """Chapter 2: choose *ellipse* in the explorer's object menu: the aspect slider appears
    and the picture is redrawn with the new object."""
    with _notebook_page(browser, lab, "02_tip_contact.ipynb") as page:
        explorer, picture = _grasp_explorer(page)
        aspect = explorer.locator(".widget-slider", has_text="b / a").first
        assert not aspect.is_visible(), "the aspect slider shows for a circle"
        before = picture.get_attribute("src")
        explorer.locator(".widget-dropdown", has_text="object").locator("select").first \
            .select_option("ellipse")
        aspect.wait_for(state="visible", timeout=10_000)
        after = _wait_for_redraw(page, picture, before, REDRAW_TIMEOUT_MS)
        assert after != before, "choosing an ellipse did not redraw the picture"


def test_design_explorer_reoptimises_on_demand(browser, lab):
    """Chapter 13: change the task with a slider, press *Optimise*: the picture is redrawn."""
    with _notebook_page(browser, lab, "13_design.ipynb") as page:
        button = page.locator(f"{lab_server.CURRENT_NOTEBOOK} .jp-OutputArea-output "
                              "button", has_text="Optimise").first
        button.wait_for(timeout=30_000)
        explorer = page.locator(f"{lab_server.CURRENT_NOTEBOOK} .jp-OutputArea-output "
                                ".jupyter-widgets.widget-vbox",
                                has=page.locator("button", has_text="Optimise")).first
        picture = explorer.locator("img").first
        before = picture.get_attribute("src")
        value = lab_server.slider_value(page, explorer, "μ")
        lab_server.drag_slider(page, explorer, "μ", -40)
        assert lab_server.slider_value(page, explorer, "μ") != value, "μ did not move"
        button.click()
        # the picture is a blob: URL (not a long data: URL): wait until a new one has loaded
        after = _wait_for_redraw(page, picture, before, 120_000,
                                 "img.src && img.src !== src && img.complete && "
                                 "img.naturalWidth > 0")
        assert after != before, "Optimise did not redraw the picture"
