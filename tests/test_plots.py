"""Tests of the drawing helpers (grasplib.plots) and the notebook explorers (grasplib.widgets).

Everything runs headless with matplotlib's Agg backend; no browser is needed.
"""

from __future__ import annotations

import base64
import dataclasses
import io
import re
import subprocess
import sys
from types import SimpleNamespace

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.animation import FuncAnimation

from grasplib import Finger, grasp_range, plots, simulate, studies
from grasplib import contact as C
from grasplib.contact import wrap_test
from grasplib.shapes import Circle, Ellipse, Superellipse

matplotlib.use("Agg")  # headless; pyplot resolves its backend lazily

URL = re.compile(r"""(?:https?:)?//[a-z0-9.-]+\.[a-z]{2,}[^\s"'<>]*""", re.IGNORECASE)
FRAME = re.compile(r"frames\[(\d+)\]\s*=")


@pytest.fixture(scope="module")
def grasps():
    """A few grasps of design A with different contact sequences and outcomes."""
    f = Finger(25, 45, 0.1, 2.0)
    return {
        "tip_then_link2": simulate(f, 0.5, 0.8),
        "link1": simulate(f, 0.5, 0.3),
        "link2_enveloping": simulate(f, 0.5, 0.7),
        "sticking": simulate(Finger(40, 45, 0.1, 2.0), 0.5, 0.6),
    }


def test_plots_does_not_pull_in_widgets():
    code = "import grasplib, grasplib.plots, sys; print('ipywidgets' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_grasplib_import_stays_light():
    code = ("import grasplib, sys; "
            "print(any(m in sys.modules for m in ('matplotlib', 'ipywidgets')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_state_at_matches_history(grasps):
    g = grasps["tip_then_link2"]
    h = g.history
    s = plots.state_at(g, 5)
    assert s.case == h.case[5]
    assert np.isclose(np.degrees(s.q1), g.finger.phi1 + h.theta1[5])
    assert np.isclose(s.cy, h.center_y[5]) and np.isclose(s.cx, g.x_c)
    # the tip from the angles equals the recorded contact while the tip is in contact
    i = int(np.nonzero(h.case == "tip_slide")[0][0])
    s = plots.state_at(g, i)
    tip = (np.cos(s.q1) + np.cos(s.q2), np.sin(s.q1) + np.sin(s.q2))
    assert np.allclose(tip, (s.px, s.py), atol=1e-12)


@pytest.mark.parametrize("name", ["tip_then_link2", "link1", "link2_enveloping", "sticking"])
def test_draw_state_every_step(grasps, name):
    g = grasps[name]
    fig, ax = plt.subplots()
    for i in range(len(g.history)):
        ax.clear()
        s = plots.draw_state(ax, g, i)
        assert s.case in plots.CASE_LABELS
    assert ax.get_xlim()[0] < 0 < ax.get_xlim()[1]
    fig.canvas.draw()
    plt.close(fig)


def test_scene_limits_contain_the_deflected_finger(grasps):
    g = grasps["tip_then_link2"]
    (x_lo, x_hi), (y_lo, y_hi) = plots.scene_limits(g.finger, g.r, g.x_c, g.history.center_y,
                                                     True, g.history)
    h = g.history
    q1 = np.radians(g.finger.phi1 + h.theta1)
    q2 = q1 + np.radians(g.finger.phi2 + h.theta2)
    assert (np.cos(q1) + np.cos(q2)).max() < x_hi
    assert (h.center_y + g.r).max() < y_hi and y_lo < 0


def test_frame_indices_cover_the_grasp(grasps):
    h = grasps["tip_then_link2"].history
    idx = plots.frame_indices(h, 10)
    assert idx[0] == 0 and idx[-1] == len(h) - 1
    assert np.all(np.diff(idx) > 0)
    events = np.nonzero(h.event != "none")[0]
    assert set(events) <= set(idx)
    assert 10 <= len(idx) <= 10 + len(events) + 2


def test_grasp_frames_link1_adds_actuation(grasps):
    g = grasps["link1"]
    assert g.outcome in ("link1_wrap", "link1_wrap_failed")
    frames = plots.grasp_frames(g, 8, n_wrap=5)
    assert len(frames) >= 2
    overrides = [q for _, q in frames if q is not None]
    assert len(overrides) == 4
    assert np.all(np.diff(overrides) > 0)  # link 2 turns counter-clockwise


def test_wrap_pose_agrees_with_wrap_test():
    rng = np.random.default_rng(3)
    n_ok = 0
    for _ in range(300):
        q1 = rng.uniform(0, np.pi / 2)
        r = rng.uniform(0.05, 1.0)
        # centre tangent to the inner face of link 1, at a random point of the link
        a = rng.uniform(0.05, 1.0)
        cx = a * np.cos(q1) - r * np.sin(q1)
        cy = a * np.sin(q1) + r * np.cos(q1)
        q2, reaches, _ = plots.wrap_pose(q1, cx, cy, r)
        tx, ty = np.cos(q1) + np.cos(q2), np.sin(q1) + np.sin(q2)
        a_t = np.arctan2(tx - cx, cy - ty)
        a_t = q1 + (a_t - q1) % (2 * np.pi)
        ours = reaches and q1 < np.pi / 2 < a_t
        lib = bool(wrap_test(np.array([q1]), cx, cy, r, 1.0)[0])
        assert ours == lib
        n_ok += ours
    assert 0 < n_ok < 300  # both verdicts occur


def test_animation_html_is_offline_and_has_frames(grasps):
    g = grasps["tip_then_link2"]
    html = plots.animation_html(g, 6, dpi=40)
    assert URL.findall(html) == []
    assert "font-awesome" not in html.lower()
    frames = {int(k) for k in FRAME.findall(html)}
    assert len(frames) == len(plots.grasp_frames(g, 6))
    assert 'id="_anim_img' in html and ".next_frame()" in html
    # frames are palette PNGs that decode
    data = re.search(r"data:image/png;base64,([A-Za-z0-9+/=]+)", html).group(1)
    assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"


def _frame_pixels(html: str) -> list[np.ndarray]:
    from PIL import Image

    found = plots._PNG_FRAME.findall(html)  # the pattern animation_html's palette step reads
    return [np.asarray(Image.open(io.BytesIO(base64.b64decode(f.replace("\\\n", "")
                                                             .replace("\n", ""))))
                       .convert("RGB")).astype(int) for f in found]


@pytest.mark.parametrize("name", ["tip_then_link2", "link1"])
def test_animation_frames_equal_a_full_redraw(grasps, name):
    """animation_html draws the unchanging panels once and only the scene and the travel
    markers per frame; the frames must be those of drawing every frame in full (matplotlib's
    own to_jshtml of the same animation). Only the order of the marker and the trace panels'
    ticks, drawn just after it in a full draw, may move a few antialiased edge pixels: measured
    16 of 6.8 million pixels by one level of 255."""
    g = grasps[name]
    anim = plots.animate_grasp(g, 6, dpi=40)
    fast = _frame_pixels(plots.animation_html(anim, colors=None))
    full = _frame_pixels(FuncAnimation.to_jshtml(anim, default_mode="once"))
    assert len(fast) == len(full) == len(plots.grasp_frames(g, 6))
    for a, b in zip(fast, full, strict=True):
        assert a.shape == b.shape
        diff = np.abs(a - b).max(axis=-1)
        assert np.count_nonzero(diff) <= 1e-3 * diff.size and diff.max() <= 32


def test_animation_of_single_state_grasp_steps(grasps):
    g = grasps["link1"]
    html = plots.animation_html(g, 4, dpi=40)
    assert len(set(FRAME.findall(html))) >= 2
    assert URL.findall(html) == []


def test_strip_remote_links():
    html = ('<link rel="stylesheet"\nhref="https://maxcdn.example.com/fa.css">'
            '<link rel="stylesheet" href="_static/local.css"><p>x</p>')
    out = plots.strip_remote_links(html)
    assert "maxcdn" not in out and "_static/local.css" in out and "<p>x</p>" in out


def test_quantize_png_shrinks():
    fig, ax = plt.subplots(figsize=(3, 3))
    ax.plot(np.linspace(0, 1, 50), np.sin(np.linspace(0, 9, 50)))
    raw = plots.figure_png(fig, dpi=60, colors=None)
    small = plots.quantize_png(raw, 32)
    assert small[:8] == b"\x89PNG\r\n\x1a\n" and len(small) < len(raw)


def test_explorer_html_grid():
    calls = []

    def render(a, b):
        calls.append((a, b))
        fig, ax = plt.subplots(figsize=(1, 1))
        ax.set_title(f"{a},{b}")
        return plots.figure_png(fig, dpi=30)

    html = plots.explorer_html([("a", [1, 2], "u"), ("b", [10, 20, 30], "v")], render)
    assert calls == [(1, 10), (1, 20), (1, 30), (2, 10), (2, 20), (2, 30)]
    assert html.count('type="range"') == 2
    assert html.count("data:image/png;base64,") == 6 + 1  # frames + initial src
    assert URL.findall(html) == []


def test_kinematics_explorer_html():
    html = plots.kinematics_explorer_html([0, 90], [0, 45], dpi=30)
    assert html.count("data:image/png;base64,") == 5
    assert URL.findall(html) == []


def test_grasp_explorer_html_small():
    html = plots.grasp_explorer_html(studies.grasp_explorer_cases([25], [45], r=0.5), dpi=30)
    assert html.count("data:image/png;base64,") == 2
    assert URL.findall(html) == []


def test_static_figures_run(grasps):
    plots.plot_finger_diagram()
    plots.plot_parameterisations([("A", 25, 45), ("B", 40, 45)])
    plots.plot_traces(grasps["sticking"], quantities=("theta", "force", "ratio", "alpha"))
    gr = grasp_range(Finger(25, 45), 0.5, dx=0.05)
    ax = plots.plot_grasp_range(gr)
    assert len(ax.patches) >= len(gr.x_c)  # one coloured cell per offset
    fig = plots.plot_gallery(list(grasps.values()))
    assert sum(a.get_visible() for a in fig.axes) == len(grasps)
    with pytest.raises(ValueError):
        plots.plot_traces(grasps["sticking"], quantities=("nonsense",))
    plt.close("all")


def test_draw_enclosure_verdict(grasps):
    g = grasps["link2_enveloping"]
    assert g.outcome == "enveloping"
    s = plots.state_at(g, -1)
    tip = (np.cos(s.q1) + np.cos(s.q2), np.sin(s.q1) + np.sin(s.q2))
    fig, ax = plt.subplots()
    assert plots.draw_enclosure(ax, s, np.arctan2(tip[0] - s.cx, s.cy - tip[1]))
    plt.close(fig)


# ------------------------------------------------------------------------------ shapes


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=40)
    plt.close(fig)
    return buf.getvalue()


@pytest.fixture(scope="module")
def shape_grasps():
    """Grasps of non-circular objects with design A (outcomes checked where they are used)."""
    f = Finger(25, 45, 0.1, 2.0)
    return {
        "ellipse_enveloping": simulate(f, Ellipse(0.5, 0.25), 0.5),
        "ellipse_link1": simulate(f, Ellipse(0.5, 0.25), 0.2),
        "tall_enveloping": simulate(f, Ellipse(0.25, 0.6), 0.8),
        "superellipse_limit": simulate(f, Superellipse(0.5, 0.5, 4.0), 0.8),
        # a finger of length 0.1: the drawing is in link lengths
        "short_finger": simulate(Finger(25, 45, 0.1, 2.0, length=0.1), Ellipse(0.05, 0.025),
                                 0.05),
    }


def _object_outline(ax):
    """Vertices of the one polygon patch (the object) of ``ax``."""
    polys = [p for p in ax.patches if isinstance(p, matplotlib.patches.Polygon)]
    assert len(polys) == 1
    return polys[0].get_xy()


@pytest.mark.parametrize("shape", [Ellipse(0.5, 0.25), Ellipse(0.2, 0.6),
                                   Superellipse(0.4, 0.3, 6.0)])
def test_draw_object_outline_is_on_the_boundary(shape):
    cx, cy = 0.3, 0.7
    fig, ax = plt.subplots()
    plots.draw_object(ax, cx, cy, shape)
    xy = _object_outline(ax)
    plt.close(fig)
    assert len(xy) >= 300
    assert np.allclose(shape.gauge(xy[:, 0], xy[:, 1], cx, cy), 1.0, atol=1e-12)
    a, b = shape.half_width, shape.half_height
    assert xy[:, 0].min() == pytest.approx(cx - a, abs=1e-12)
    assert xy[:, 0].max() == pytest.approx(cx + a, abs=1e-12)
    assert xy[:, 1].min() == pytest.approx(cy - b, abs=1e-12)
    assert xy[:, 1].max() == pytest.approx(cy + b, abs=1e-12)
    # densely sampled: no chord longer than 2 % of the perimeter's scale
    assert np.hypot(*np.diff(xy, axis=0).T).max() < 0.02 * 2 * np.pi * max(a, b)
    assert plots.object_extents(shape) == (a, b)


def test_float_circle_draws_as_before():
    """``draw_object`` with a float radius is the circle patch drawn before shapes existed
    (the old code, inlined), and a :class:`Circle` is the same picture byte for byte."""
    def picture(draw):
        fig, ax = plt.subplots(figsize=(2, 2))
        draw(ax)
        ax.set_xlim(-1, 1)
        ax.set_ylim(-0.5, 1.5)
        return _png(fig)

    def old(ax):
        ax.add_patch(matplotlib.patches.Circle(
            (0.2, 0.5), 0.45, fc=plots.COLORS["object"], ec=plots.COLORS["object_edge"],
            lw=1.2, alpha=0.85, zorder=2))
        ax.plot([0.2], [0.5], "+", color=plots.COLORS["object_edge"], ms=6, zorder=3)

    before = picture(old)
    assert picture(lambda ax: plots.draw_object(ax, 0.2, 0.5, 0.45)) == before
    assert picture(lambda ax: plots.draw_object(ax, 0.2, 0.5, Circle(0.45))) == before
    assert picture(lambda ax: plots.draw_object(ax, 0.2, 0.5, Ellipse(0.45, 0.3))) != before


@pytest.mark.parametrize("name", ["link2_enveloping", "link1"])
def test_circle_shape_grasp_draws_as_the_float(grasps, name):
    """A grasp whose object is ``Circle(r)`` draws (state, enclosure, wrap frames, title)
    exactly as the grasp with the float ``r``."""
    g = grasps[name]
    gc = dataclasses.replace(g, r=Circle(g.r))

    def picture(grasp):
        fig, ax = plt.subplots(figsize=(3, 3))
        i, q2 = plots.grasp_frames(grasp, 4)[-1]
        plots.draw_state(ax, grasp, i, q2=q2, enclosure=True)
        if q2 is not None:
            plots._draw_wrap_verdict(ax, grasp, q2)
        fig.suptitle(plots._grasp_title(grasp))
        return _png(fig)

    assert plots.grasp_frames(gc, 4) == plots.grasp_frames(g, 4)
    assert plots._grasp_title(gc) == plots._grasp_title(g)
    assert picture(gc) == picture(g)


def test_state_of_an_ellipse_grasp(shape_grasps):
    for g in shape_grasps.values():
        ln = g.finger.length
        for i in (0, len(g.history) // 2, -1):
            s = plots.state_at(g, i)
            assert isinstance(s.r, type(g.r))
            assert s.r.half_width == pytest.approx(g.r.half_width / ln)
            # the contact is the boundary point of parameter alpha; nu is its outward normal
            px, py = s.r.point(s.alpha, s.cx, s.cy)
            assert (px, py) == pytest.approx((s.px, s.py), abs=1e-9)
            tx, ty = s.r.tangent(s.alpha)
            assert np.sin(s.nu) * tx - np.cos(s.nu) * ty == pytest.approx(0.0, abs=1e-9)
            # outward: the normal points away from the centre
            assert np.sin(s.nu) * (px - s.cx) - np.cos(s.nu) * (py - s.cy) > 0
            # the drawn normal force is along that normal (the first arrow from the contact)
            if s.f_N > 1e-9:
                fig, ax = plt.subplots()
                plots.draw_forces(ax, s, 1.0)
                arrow = ax.texts[0]
                d = np.subtract(arrow.xy, arrow.xyann)
                plt.close(fig)
                assert arrow.xyann == pytest.approx((s.px, s.py))
                assert d / np.hypot(*d) == pytest.approx((np.sin(s.nu), -np.cos(s.nu)))


def test_ellipse_grasp_renders_inside_its_limits(shape_grasps):
    fig, ax = plt.subplots()
    for name, g in shape_grasps.items():
        h = g.history
        assert len(h), name
        (x_lo, x_hi), (y_lo, y_hi) = plots.scene_limits(g.finger, g.r, g.x_c, h.center_y,
                                                         True, h)
        obj = g.r.scaled(1.0 / g.finger.length)
        for i in sorted({0, len(h) // 2, len(h) - 1}):
            ax.clear()
            s = plots.draw_state(ax, g, i)
            assert s.case in plots.CASE_LABELS
            xy = _object_outline(ax)
            # the drawn outline is the object at the recorded centre ...
            assert np.allclose(obj.gauge(xy[:, 0], xy[:, 1], s.cx, h.center_y[i]), 1.0,
                               atol=1e-9)
            # ... and lies inside the scene, with some margin
            assert ax.get_xlim() == (x_lo, x_hi) and ax.get_ylim() == (y_lo, y_hi)
            assert x_lo < xy[:, 0].min() and xy[:, 0].max() < x_hi, name
            assert y_lo < xy[:, 1].min() and xy[:, 1].max() < y_hi, name
        fig.canvas.draw()
    plt.close(fig)


def test_scene_limits_use_the_half_sizes():
    f = Finger(25, 45)
    tall, wide = Ellipse(0.3, 1.2), Ellipse(1.2, 0.3)
    (_, x_hi), (_, y_hi) = plots.scene_limits(f, tall, 0.5, [2.0], False)
    assert y_hi == pytest.approx(2.0 + 1.2 + 0.15) and x_hi < 0.5 + 1.2
    (_, x_hi), (_, y_hi) = plots.scene_limits(f, wide, 0.5, [0.5], False)
    assert x_hi == pytest.approx(0.5 + 1.2 + 0.15) and y_hi < 0.5 + 1.2
    # a circle of radius r and Circle(r) give the same limits
    assert plots.scene_limits(f, 0.4, 0.5, [1.0]) == plots.scene_limits(f, Circle(0.4), 0.5,
                                                                        [1.0])


def test_enclosure_on_an_ellipse_uses_the_normals(shape_grasps):
    for name in ("ellipse_enveloping", "tall_enveloping"):
        g = shape_grasps[name]
        assert g.outcome == "enveloping", name
        s = plots.state_at(g, -1)
        tip = (np.cos(s.q1) + np.cos(s.q2), np.sin(s.q1) + np.sin(s.q2))
        fig, ax = plt.subplots()
        n_lines = len(ax.lines)
        assert plots.draw_enclosure(ax, s, np.arctan2(tip[0] - s.cx, s.cy - tip[1]))
        marks = [ln_ for ln_ in ax.lines[n_lines:] if ln_.get_marker() == "o"]
        pts = np.array([np.ravel(m.get_data()) for m in marks], dtype=float)
        plt.close(fig)
        assert pts.shape == (4, 2)
        # on the boundary, mirrored in pairs about the vertical through the centre
        assert np.allclose(s.r.gauge(pts[:, 0], pts[:, 1], s.cx, s.cy), 1.0, atol=1e-9)
        assert np.allclose(pts[2:, 0] - s.cx, -(pts[:2, 0] - s.cx))
        assert np.allclose(pts[2:, 1], pts[:2, 1])
        # the first is the support point of normal q1 (link 1's side), not the point at
        # angle q1 about the centre
        t1 = s.r.param_of_point(pts[0, 0], pts[0, 1], s.cx, s.cy)
        assert float(s.r.normal_angle(t1)) == pytest.approx(s.q1, abs=1e-9)
        assert not np.isclose(np.arctan2(pts[0, 0] - s.cx, s.cy - pts[0, 1]), s.q1)


def test_ellipse_wrap_frames_end_at_the_wrap_pose(shape_grasps):
    g = shape_grasps["ellipse_link1"]
    assert g.outcome in ("link1_wrap", "link1_wrap_failed")
    s = plots.state_at(g, -1)
    frames = plots.grasp_frames(g, 6, n_wrap=4)
    overrides = [q for _, q in frames if q is not None]
    assert len(overrides) == 3 and np.all(np.diff(overrides) > 0)
    q2, reaches, _ = plots.wrap_pose(s.q1, s.cx, s.cy, s.r)
    assert reaches and (q2, reaches) == (float(C.wrap_pose(s.q1, s.cx, s.cy, s.r)[0]), True)
    assert overrides[-1] == pytest.approx(s.q2 + (q2 - s.q2) % (2 * np.pi))
    # the turned link 2 touches the ellipse (tangent or with its tip), it does not cut it
    j = np.array([np.cos(s.q1), np.sin(s.q1)])
    u = np.linspace(0.0, 1.0, 2001)
    xs, ys = j[0] + u * np.cos(q2), j[1] + u * np.sin(q2)
    assert s.r.distance(xs, ys, s.cx, s.cy).min() == pytest.approx(0.0, abs=1e-6)


def test_ellipse_titles_name_the_object(shape_grasps):
    g = shape_grasps["ellipse_enveloping"]
    assert "ellipse $a$ = 0.50 $l$, $b$ = 0.25 $l$" in plots._grasp_title(g)
    assert (plots.object_label(shape_grasps["short_finger"].r, 0.1, tex=False)
            == "ellipse a = 0.50 l, b = 0.25 l")
    assert (plots.object_label(Superellipse(0.5, 0.5, 4.0))
            == "superellipse $a$ = 0.50 $l$, $b$ = 0.50 $l$, $n$ = 4")
    assert plots.object_label(0.5) == "$r$ = 0.5 $l$"


@pytest.mark.parametrize("name", ["ellipse_enveloping", "ellipse_link1"])
def test_ellipse_animation_html(shape_grasps, name):
    g = shape_grasps[name]
    html = plots.animation_html(g, 3, dpi=30, traces=name == "ellipse_enveloping")
    assert URL.findall(html) == []
    assert len({int(k) for k in FRAME.findall(html)}) == len(plots.grasp_frames(g, 3))


def test_shape_gallery_traces_and_explorer_frame(shape_grasps):
    fig = plots.plot_gallery(list(shape_grasps.values()))
    assert sum(a.get_visible() for a in fig.axes) == len(shape_grasps)
    fig.canvas.draw()
    axes = plots.plot_traces(shape_grasps["ellipse_enveloping"], quantities=("alpha",))
    assert axes[0].get_ylabel() == "$t$ (deg)"
    plt.close("all")
    f, obj = Finger(25, 45), Ellipse(0.5, 0.25)
    gr = grasp_range(f, obj, dx=0.1)
    case = SimpleNamespace(finger=f, r=obj, grasp_range=gr, x_show=0.5,
                           shown=shape_grasps["ellipse_enveloping"])
    png = plots._grasp_explorer_frame(case, 30)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    case = SimpleNamespace(**{**vars(case), "x_show": 2.4, "shown": simulate(f, obj, 2.4)})
    assert case.shown.outcome == "no_contact"
    assert plots._grasp_explorer_frame(case, 30)[:4] == b"\x89PNG"


# ------------------------------------------------------------------------------ widgets


def test_grasp_explorer_simulates_once_per_parameter_change():
    from grasplib.widgets import GraspExplorer

    e = GraspExplorer(phi1=25, phi2=45, r=0.5, x_c=0.8)
    assert e.n_simulations == 1
    img0 = e.image.value
    assert img0[:8] == b"\x89PNG\r\n\x1a\n" and e.trace_image.value[:4] == b"\x89PNG"
    h = e.grasp.history
    assert e.index == len(h) - 1
    assert e.sliders["y"].max == pytest.approx(h.y[-1])

    # the travel slider only indexes the recorded history
    e.sliders["y"].value = 0.5 * h.y[-1]
    assert e.n_simulations == 1
    assert h.y[e.index] <= 0.5 * h.y[-1] + 1e-9 < h.y[min(e.index + 1, len(h) - 1)] + 1e-9
    assert e.image.value != img0

    # a parameter change re-simulates exactly once
    e.sliders["phi1"].value = 40
    assert e.n_simulations == 2
    assert e.grasp.finger.phi1 == 40
    e.set(phi2=30, x_c=0.4)
    assert e.n_simulations == 3
    assert (e.grasp.finger.phi2, e.grasp.x_c) == (30, 0.4)
    assert plots.OUTCOME_LABELS[e.grasp.outcome] in e.status.value


def test_grasp_explorer_handles_no_contact():
    from grasplib.widgets import GraspExplorer

    e = GraspExplorer(phi1=25, phi2=45, r=0.2, x_c=2.4)
    assert e.grasp.outcome == "no_contact"
    assert e.image.value[:4] == b"\x89PNG"


def test_kinematics_explorer_reads_back_deflections():
    from grasplib.widgets import KinematicsExplorer

    k = KinematicsExplorer(phi1=30, phi2=40, theta1=-15, theta2=25)
    assert "θ1 = -15.00°" in k.status.value and "θ2 = 25.00°" in k.status.value
    before = k.image.value
    k.sliders["theta2"].value = 5
    assert "θ2 = 5.00°" in k.status.value and k.image.value != before


def test_grasp_explorer_shape_selector():
    from grasplib.widgets import GraspExplorer

    e = GraspExplorer(phi1=25, phi2=45, r=0.5, x_c=0.5)
    sl = e.sliders
    assert sl["shape"].value == "circle" and isinstance(e.grasp.r, float)
    # the aspect and exponent do not apply to the circle: hidden, disabled, no simulation
    for k in ("aspect", "n"):
        assert sl[k].layout.display == "none" and sl[k].disabled
    e.set(aspect=0.8)
    assert e.n_simulations == 1
    e.set(shape="ellipse", aspect=0.5)
    assert e.n_simulations == 2
    assert e.grasp.r == Ellipse(0.5, 0.25)  # r keeps the half-width, b = aspect * r
    assert sl["aspect"].layout.display != "none" and not sl["aspect"].disabled
    assert sl["n"].layout.display == "none" and sl["n"].disabled
    assert "ellipse a = 0.50 l, b = 0.25 l" in e.status.value
    assert e.sliders["y"].max == pytest.approx(e.grasp.history.y[-1])
    e.sliders["shape"].value = "superellipse"
    assert e.n_simulations == 3 and isinstance(e.grasp.r, Superellipse)
    assert sl["n"].layout.display != "none" and not sl["n"].disabled
    e.set(n=6.0, r=0.4)
    assert e.grasp.r == Superellipse(0.4, 0.2, 6.0) and e.n_simulations == 4
    e.set(shape="circle")
    assert e.grasp.r == 0.4 and sl["aspect"].layout.display == "none"
    # an ellipse that misses the finger still draws
    e.set(shape="ellipse", x_c=2.4, r=0.2)
    assert e.grasp.outcome == "no_contact" and e.image.value[:4] == b"\x89PNG"
    e2 = GraspExplorer(shape="superellipse", aspect=2.0, n=3.0, r=0.3, x_c=0.6, traces=False)
    assert e2.grasp.r == Superellipse(0.3, 0.6, 3.0)
