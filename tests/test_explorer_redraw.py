"""GraspExplorer redraws in place: its figures and artists are made once, a slider move
updates them (grasplib.widgets).

No timing here (``benchmarks/bench_explorer.py`` times a move). The pictures are compared
as decoded PNG arrays: an explorer moved to a state and one built at that state draw the
same artists with the same renderer, so their pixels must agree exactly (tolerance 0); the
comparison with the figures that ``grasplib.plots`` draws from scratch allows the few
pixels where the explorer draws a thing differently on purpose (see there).
"""

from __future__ import annotations

import gc
import io

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402
from PIL import Image  # noqa: E402

from grasplib import plots  # noqa: E402
from grasplib.shapes import Ellipse  # noqa: E402

widgets = pytest.importorskip("grasplib.widgets")
pytest.importorskip("ipywidgets")

#: an enveloping grasp of about 100 recorded states (chapter 2's explorer starts near it)
START = {"phi1": 40.0, "phi2": 45.0, "k_ratio": 0.1, "r": 0.5, "x_c": 0.5, "mu": 2.0}


def _pixels(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def _finger_points(e) -> np.ndarray:
    """Base, joint 2 and tip of the state on display, from the finger's forward kinematics
    (units of ``l``)."""
    f, h, i = e.grasp.finger, e.grasp.history, e.index
    j2x, j2y, tx, ty = f.forward(h.theta1[i], h.theta2[i])
    return np.array([[0.0, 0.0], [j2x, j2y], [tx, ty]]) / f.length


def _children(e) -> list[int]:
    figs = [e.figure] + ([e.trace_figure] if e.trace_figure is not None else [])
    return [len(fig.axes) for fig in figs] + [len(ax.get_children())
                                             for fig in figs for ax in fig.axes]


def _travel(e, frac: float) -> None:
    """Move the travel slider to ``frac`` of the recorded travel (as a reader does)."""
    e.sliders["y"].value = frac * e.sliders["y"].max


@pytest.fixture
def explorer():
    e = widgets.GraspExplorer(**START)
    assert e.grasp.outcome == "enveloping" and len(e.grasp.history) > 20
    return e


def test_artists_show_the_state_after_moves(explorer):
    e = explorer
    scene, traces = e._scene, e._trace_view
    h = e.grasp.history
    # the last state at first: finger, contact, travel marker, label
    np.testing.assert_allclose(np.column_stack(scene.finger.get_data()), _finger_points(e),
                               atol=1e-12)
    _travel(e, 0.4)
    i = e.index
    assert 0 < i < len(h) - 1 and h.y[i] <= 0.4 * h.y[-1] + 1e-9
    np.testing.assert_allclose(np.column_stack(scene.finger.get_data()), _finger_points(e),
                               atol=1e-12)
    np.testing.assert_allclose(np.column_stack(scene.joints.get_data()),
                               _finger_points(e)[:2], atol=1e-12)
    np.testing.assert_allclose(np.column_stack(scene.contact.get_data())[0], h.contact[i])
    assert scene.circle.get_visible() and not scene.outline.get_visible()
    assert scene.circle.center == pytest.approx((e.grasp.x_c, h.center_y[i]))
    for m in traces.markers:
        assert m.get_visible() and list(m.get_xdata()) == pytest.approx([h.y[i]] * 2)
    assert f"y = {h.y[i]:.3f} l" in scene.label.get_text()
    assert plots.CASE_LABELS[h.case[i]] in scene.label.get_text()
    # the enclosure marks only on the last state of an enveloping grasp
    assert not scene.marks.get_visible()
    _travel(e, 1.0)
    assert e.index == len(h) - 1 and scene.marks.get_visible()
    assert all(g.get_visible() for g in scene.gaps)

    # a parameter: a new simulation, the rest finger and the curves follow
    e.sliders["phi1"].value = 35
    f, h = e.grasp.finger, e.grasp.history
    assert f.phi1 == 35 and e.index == len(h) - 1
    rest = np.column_stack(scene.rest.get_data())
    j2x, j2y, tx, ty = f.forward()
    np.testing.assert_allclose(rest, np.array([[0, 0], [j2x, j2y], [tx, ty]]) / f.length,
                               atol=1e-12)
    np.testing.assert_allclose(np.column_stack(scene.finger.get_data()), _finger_points(e),
                               atol=1e-12)
    np.testing.assert_array_equal(traces.lines["theta1"].get_xdata(), h.y)
    np.testing.assert_array_equal(traces.lines["f_T"].get_ydata(), np.abs(h.f_T))
    x_lo, x_hi = traces.axes[1].get_xlim()
    assert x_lo < h.y[0] and x_hi > h.y[-1]
    _travel(e, 0.5)
    for m in traces.markers:
        assert list(m.get_xdata()) == pytest.approx([h.y[e.index]] * 2)

    # the object's size and shape
    e.sliders["r"].value = 0.45
    assert scene.circle.get_radius() == pytest.approx(0.45 / e.grasp.finger.length)
    e.set(shape="ellipse", aspect=0.5)
    assert e.grasp.r == Ellipse(0.45, 0.225)
    assert scene.outline.get_visible() and not scene.circle.get_visible()
    xy = scene.outline.get_xy()
    cy = e.grasp.history.center_y[e.index]
    assert xy[:, 0].max() - xy[:, 0].min() == pytest.approx(0.9, rel=1e-3)
    assert xy[:, 1].max() - xy[:, 1].min() == pytest.approx(0.45, rel=1e-3)
    assert xy[:, 1].mean() == pytest.approx(cy, abs=0.02)
    before = xy.copy()
    e.sliders["aspect"].value = 1.0
    assert not np.allclose(scene.outline.get_xy(), before)


def test_no_contact_shows_the_object_alone():
    e = widgets.GraspExplorer(phi1=25, phi2=45, r=0.2, x_c=2.4)
    scene, traces = e._scene, e._trace_view
    assert e.grasp.outcome == "no_contact"
    assert scene.circle.get_visible() and scene.circle.center[0] == pytest.approx(2.4)
    hidden = (scene.finger, scene.joints, scene.contact, scene.label, scene.marks,
              *scene.gaps, *scene.arrows.values(), *traces.markers, *traces.legends)
    assert not any(a.get_visible() for a in hidden)
    assert e.image.value[:4] == b"\x89PNG" and e.trace_image.value[:4] == b"\x89PNG"
    # back to a grasp: everything shows again
    e.set(x_c=0.5, r=0.5, phi1=40)
    assert e.grasp.outcome == "enveloping"
    assert all(a.get_visible() for a in (scene.finger, scene.label, *traces.markers,
                                         *traces.legends))


def _count_figures() -> int:
    """Figures alive in this process. By the object's type, not ``isinstance``: the garbage
    collector's list can hold a weak proxy whose referent is gone, and ``isinstance`` on it
    raises ``ReferenceError``."""
    return sum(issubclass(type(o), Figure) for o in gc.get_objects())


def test_moves_do_not_add_figures_or_artists(explorer):
    e = explorer
    _travel(e, 0.3)  # every kind of artist has been shown once
    gc.collect()
    n_figures = _count_figures()
    figures = (e.figure, e.trace_figure)
    counts = _children(e)
    n_arrows = len(e._scene.arrows)
    for k in range(12):
        e.sliders["phi1"].value = 40 + (k % 3)
        _travel(e, (k % 5) / 4)
        e.sliders["mu"].value = 2.0 - 0.05 * (k % 2)
        e.sliders["shape"].value = ("circle", "ellipse", "superellipse")[k % 3]
        e.sliders["x_c"].value = 2.4 if k == 5 else 0.5  # once a miss
    assert (e.figure, e.trace_figure) == figures
    assert _children(e) == counts and len(e._scene.arrows) == n_arrows
    gc.collect()
    assert _count_figures() == n_figures


STATES = [  # (controls, travel fraction) visited in order by one explorer
    ({"phi1": 38}, 0.5),
    ({"shape": "ellipse", "aspect": 0.6}, 1.0),  # the enclosure marks on an ellipse
    ({"x_c": 2.4, "r": 0.2}, None),  # a miss
    ({"shape": "superellipse", "n": 5.0, "x_c": 0.5, "r": 0.5}, 0.3),
    ({"shape": "circle", "phi1": 40, "k_ratio": 0.2}, 1.0),  # the marks on a circle
    ({"mu": 1.5}, 0.6),
]


def _state_of(e) -> dict:
    names = ("phi1", "phi2", "k_ratio", "r", "x_c", "mu", "shape", "aspect", "n")
    return {k: e.sliders[k].value for k in names}


def test_a_moved_explorer_draws_what_a_fresh_one_draws(explorer):
    e = explorer
    for controls, frac in STATES:
        for name, value in controls.items():  # one slider at a time, as a reader moves them
            e.sliders[name].value = value
        if frac is not None:
            _travel(e, frac)
        fresh = widgets.GraspExplorer(**_state_of(e))
        if frac is not None:
            fresh.set(y=e.sliders["y"].value)
        assert fresh.index == e.index and fresh.grasp.outcome == e.grasp.outcome
        for a, b in ((e.image, fresh.image), (e.trace_image, fresh.trace_image)):
            pa, pb = _pixels(a.value), _pixels(b.value)
            assert pa.shape == pb.shape
            assert np.abs(pa - pb).max() == 0, f"{controls}: the pictures differ"


def _scene_from_scratch(g, i: int, dpi: int) -> bytes:
    """The scene as the explorer drew it before (a new figure per move)."""
    fig = Figure(figsize=widgets._SceneFigure.FIGSIZE)
    ax = fig.add_subplot(1, 1, 1)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.99)
    plots.draw_state(ax, g, i)
    return widgets._render(fig, dpi)


def _traces_from_scratch(g, y: float, dpi: int) -> bytes:
    fig = Figure(figsize=widgets._TraceFigure.FIGSIZE)
    axt = [fig.add_subplot(2, 1, 1)]
    axt.append(fig.add_subplot(2, 1, 2, sharex=axt[0]))
    fig.subplots_adjust(left=0.17, right=0.97, bottom=0.13, top=0.97, hspace=0.1)
    plots.plot_traces(g, axt, marker_y=y)
    axt[0].tick_params(labelbottom=False)
    axt[0].set_xlabel("")
    return widgets._render(fig, dpi)


@pytest.mark.parametrize("controls", [{}, {"shape": "ellipse", "aspect": 0.5},
                                      {"shape": "superellipse", "n": 6.0, "aspect": 1.5}])
@pytest.mark.parametrize("frac", [0.5, 1.0])
def test_pictures_match_the_plots_module(controls, frac):
    """What the reader sees is what ``plots.draw_state`` and ``plots.plot_traces`` draw.

    Tolerance: at most 0.2 % of the pixels differ by more than 8 of 255 levels. Measured: 0
    in the scene except on the last state of an enveloping grasp on a circle (about 60
    pixels, max 12 levels: the gap arcs of the enclosure test are sampled polylines, not
    matplotlib ``Arc`` patches), and in the traces a few pixels where the travel marker
    crosses the legend (drawn above it, not below)."""
    e = widgets.GraspExplorer(**{**START, **controls})
    _travel(e, frac)
    g, y = e.grasp, float(e.grasp.history.y[e.index])
    for mine, theirs in ((e.image.value, _scene_from_scratch(g, e.index, e.dpi)),
                         (e.trace_image.value, _traces_from_scratch(g, y, e.dpi))):
        pa, pb = _pixels(mine), _pixels(theirs)
        assert pa.shape == pb.shape
        differ = (np.abs(pa - pb).max(axis=2) > 8).mean()
        assert differ < 0.002, f"{controls}, travel {frac}: {differ:.2%} of pixels differ"


def test_a_travel_move_within_one_recorded_step_keeps_the_picture(explorer):
    e = explorer
    h = e.grasp.history
    e.set(y=float(h.y[10]))
    png = e.image.value
    e.set(y=float(0.5 * (h.y[10] + h.y[11])))  # between two recorded states
    assert e.index == 10 and e.image.value is png
    e.set(y=float(h.y[11]))
    assert e.index == 11 and e.image.value != png
