"""Tests of the drawing helpers (grasplib.plots) and the notebook explorers (grasplib.widgets).

Everything runs headless with matplotlib's Agg backend; no browser is needed.
"""

from __future__ import annotations

import base64
import re
import subprocess
import sys

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

from grasplib import Finger, grasp_range, plots, simulate, studies
from grasplib.contact import wrap_test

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
