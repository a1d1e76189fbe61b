"""Drawing of fingers, objects, contact forces and whole grasps (matplotlib).

Everything here is presentation: it reads :class:`grasplib.Finger`, :class:`grasplib.Grasp` and
:class:`grasplib.History` and never changes them. The physics modules never import this one.

Lengths are drawn in units of the link length ``l`` (the unit of :class:`grasplib.History`), so
a finger built with :meth:`grasplib.Finger.from_width` is drawn with links of length 1.

The object is a circle's radius (a float, drawn as a circle patch exactly as before shapes
existed) or any :class:`grasplib.shapes.Shape` (its outline sampled densely along the boundary
parameter). Wherever an object is passed as ``r`` either is accepted; sizes are taken from
``half_width`` and ``half_height`` and contact directions from the shape's outward normals.

Two kinds of output work in a static HTML page (no kernel, no network):

* :func:`animation_html` -- a grasp as matplotlib's ``to_jshtml`` frame slider (each frame
  redraws only the panel that changes, over the rest drawn once), with the remote FontAwesome
  stylesheet that matplotlib adds removed (the book theme already ships the icons);
* :func:`explorer_html` -- a precomputed grid of pictures over ``(phi1, phi2)`` with two range
  inputs, e.g. :func:`grasp_explorer_html`.
"""

from __future__ import annotations

import base64
import html as _html
import io
import itertools
import json
import math
import re
import tempfile
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, HTMLWriter
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Arc, Circle, Polygon, Rectangle

from . import contact as C
from .geometry import Finger
from .shapes import Circle as CircleShape
from .shapes import Ellipse, Shape, Superellipse
from .simulate import Grasp, History

__all__ = [
    "COLORS",
    "CASE_LABELS",
    "CASE_COLORS",
    "OUTCOME_LABELS",
    "OUTCOME_COLORS",
    "State",
    "state_at",
    "wrap_pose",
    "draw_finger",
    "draw_object",
    "object_extents",
    "object_label",
    "draw_forces",
    "draw_enclosure",
    "draw_scene",
    "draw_state",
    "scene_limits",
    "frame_indices",
    "plot_traces",
    "plot_finger_diagram",
    "plot_parameterisations",
    "plot_gallery",
    "plot_grasp_range",
    "outcome_legend",
    "book_style",
    "BOOK_DPI",
    "grasp_frames",
    "GraspAnimation",
    "animate_grasp",
    "animation_html",
    "strip_remote_links",
    "quantize_png",
    "figure_png",
    "explorer_html",
    "grasp_explorer_html",
    "kinematics_explorer_html",
]

#: Colours used in every figure of the book.
COLORS = {
    "link": "#1f3b73",
    "rest": "#9aa5b8",
    "mirror": "#c9ced8",
    "object": "#e8a33d",
    "object_edge": "#9a5b00",
    "normal": "#c0392b",
    "friction": "#16a085",
    "resultant": "#6c3483",
    "robot": "#7f8c8d",
    "box": "#5d6d7e",
    "wrap": "#2e86c1",
}

#: Readable names of the contact cases (keys as in :data:`grasplib.contact.CASES`).
CASE_LABELS = {
    "tip_stick": "tip contact, sticking",
    "tip_slide": "tip contact, sliding",
    "link2": "contact along link 2",
    "joint2": "contact at joint 2",
    "link1": "contact on link 1",
}

CASE_COLORS = {
    "tip_stick": "#f5b7b1",
    "tip_slide": "#f9e79f",
    "link2": "#aed6f1",
    "joint2": "#d7bde2",
    "link1": "#a9dfbf",
}

#: Readable names of the outcomes (keys as in :data:`grasplib.OUTCOMES`).
OUTCOME_LABELS = {
    "running": "running",
    "enveloping": "two-point contact, encloses (success)",
    "link1_wrap": "link-1 contact, wrap encloses (success)",
    "not_enveloping": "two-point contact, does not enclose",
    "link1_wrap_failed": "link-1 contact, wrap does not enclose",
    "deflection_limit": "deflection limit (link 1 flat)",
    "no_contact": "misses the finger",
    "outside": "meets the outside of the finger",
    "slid_off": "slid off the tip",
    "escaped": "contact lost, escaped",
    "max_travel": "undecided within the travel limit",
    "jammed": "jammed at the tip (no consistent contact)",
    "friction_lock": "friction lock at joint 2 (robot stalls)",
    "solver_failure": "solver failure",
}

OUTCOME_COLORS = {
    "running": "#ffffff",
    "enveloping": "#1e8449",
    "link1_wrap": "#58d68d",
    "not_enveloping": "#e67e22",
    "link1_wrap_failed": "#f0b27a",
    "deflection_limit": "#922b21",
    "no_contact": "#d5d8dc",
    "outside": "#85929e",
    "slid_off": "#f1c40f",
    "escaped": "#af7ac5",
    "max_travel": "#34495e",
    "jammed": "#5d6d7e",
    "friction_lock": "#7b241c",
    "solver_failure": "#000000",
}


#: Resolution of the book's figures and animation frames. Figures are at most 7.5 in wide,
#: so that at 100 dpi they are shown at their natural size in the ~750 px text column and
#: 9-pt text is 12.5 px on the screen.
BOOK_DPI = 100


def book_style() -> None:
    """Figure defaults for the book's pages: 100 dpi, fonts of at least 9 pt.

    Also silences numpy's floating-point warnings raised inside grasplib, whose array code
    may evaluate a candidate branch where it is undefined and then discard it.
    """
    warnings.filterwarnings("ignore", category=RuntimeWarning, module="grasplib")
    plt.rcParams.update({
        "figure.dpi": BOOK_DPI, "savefig.dpi": BOOK_DPI, "font.size": 10,
        "axes.titlesize": 10, "axes.labelsize": 10, "xtick.labelsize": 9,
        "ytick.labelsize": 9, "legend.fontsize": 9, "figure.titlesize": 10,
    })


def outcome_legend(target, outcomes: Sequence[str], *, ncol: int = 2, **kwargs):
    """A legend of outcome colours (as in :func:`plot_grasp_range`) below a figure or axes.

    ``target`` is a :class:`~matplotlib.figure.Figure` (legend under the whole figure) or an
    :class:`~matplotlib.axes.Axes`; ``kwargs`` go to ``legend``.
    """
    handles = [Rectangle((0, 0), 1, 1, fc=OUTCOME_COLORS[o]) for o in outcomes]
    labels = [OUTCOME_LABELS[o] for o in outcomes]
    opts = {"fontsize": 9, "frameon": False, "ncol": ncol}
    if isinstance(target, Figure):
        opts.update(loc="outside lower center")
    else:
        opts.update(loc="upper center", bbox_to_anchor=(0.5, -0.45))
    opts.update(kwargs)
    return target.legend(handles, labels, **opts)


# --------------------------------------------------------------------------- states


@dataclass(frozen=True)
class State:
    """One drawable equilibrium, in units of ``l`` and radians.

    ``q1, q2`` are the absolute link angles, ``(cx, cy)`` the object centre, ``r`` the object
    (a circle's radius, or a :class:`~grasplib.shapes.Shape` in units of ``l``), ``(px, py)``
    the contact point, ``alpha`` its boundary parameter (the contact angle on a circle) and
    ``nu`` the angle of the object's outward normal there (``alpha`` on a circle); forces are
    normalised ``f l / k_T``.
    """

    q1: float
    q2: float
    cx: float
    cy: float
    r: float | Shape
    px: float
    py: float
    alpha: float
    f_N: float
    f_T: float
    f_R: float
    case: str
    event: str
    y: float
    nu: float = math.nan  #: outward normal angle at the contact; NaN: the same as ``alpha``


# --------------------------------------------------------------------------- objects


def _plain_object(r) -> float | Shape:
    """A circle (float or :class:`~grasplib.shapes.Circle`) as its radius, any other shape as
    itself."""
    if isinstance(r, CircleShape):
        return float(r.r)
    return r if isinstance(r, Shape) else float(r)


def _object_in(r, length: float) -> float | Shape:
    """The object ``r`` with lengths divided by ``length`` (a circle stays a float)."""
    r = _plain_object(r)
    return r / length if not isinstance(r, Shape) else r.scaled(1.0 / length)


def object_extents(r) -> tuple[float, float]:
    """Half-width and half-height of the object ``r`` (a circle's radius or a shape)."""
    r = _plain_object(r)
    if isinstance(r, Shape):
        return float(r.half_width), float(r.half_height)
    return r, r


def object_label(r, length: float = 1.0, *, tex: bool = True) -> str:
    """Name and size of the object ``r`` in units of ``length`` (written as ``l``), e.g.
    ``r = 0.5 l`` or ``ellipse a = 0.50 l, b = 0.25 l`` (mathtext unless ``tex=False``)."""
    r = _object_in(r, length)

    def v(name: str) -> str:
        return f"${name}$" if tex else name

    unit = v("l")
    if not isinstance(r, Shape):
        return f"{v('r')} = {r:.3g} {unit}"
    size = f"{v('a')} = {float(r.a):.2f} {unit}, {v('b')} = {float(r.b):.2f} {unit}"
    if isinstance(r, Superellipse):
        return f"superellipse {size}, {v('n')} = {float(r.n):g}"
    if isinstance(r, Ellipse):
        return f"ellipse {size}"
    hw, hh = object_extents(r)
    return f"{type(r).__name__.lower()} {hw:.2f} {unit} x {hh:.2f} {unit} (half sizes)"


def state_at(grasp: Grasp, i: int) -> State:
    """The recorded state ``i`` of ``grasp`` (negative indices count from the end)."""
    h: History = grasp.history
    f, length = grasp.finger, grasp.finger.length
    q1 = math.radians(f.phi1 + h.theta1[i])
    q2 = q1 + math.radians(f.phi2 + h.theta2[i])
    r = _object_in(grasp.r, length)
    alpha = math.radians(h.alpha[i])
    nu = float(r.normal_angle(alpha)) if isinstance(r, Shape) else alpha
    return State(
        q1=q1, q2=q2, cx=grasp.x_c / length, cy=float(h.center_y[i]), r=r,
        px=float(h.contact[i, 0]), py=float(h.contact[i, 1]), alpha=alpha,
        f_N=float(h.f_N[i]), f_T=float(h.f_T[i]), f_R=float(h.f_R[i]), case=str(h.case[i]),
        event=str(h.event[i]), y=float(h.y[i]), nu=nu,
    )


def wrap_pose(q1: float, cx: float, cy: float, r: float | Shape) -> tuple[float, bool, bool]:
    """Where link 2 stops when joint 2 is actuated with link 1 held (unit links): ``(q2,
    reaches, tangent)`` as floats, from :func:`grasplib.contact.wrap_pose` (``r`` a circle's
    radius or a shape)."""
    q2, reaches, tangent, _ = C.wrap_pose(q1, cx, cy, r)
    return float(q2), bool(reaches), bool(tangent)


# --------------------------------------------------------------------------- primitives


def _finger_xy(q1: float, q2: float) -> np.ndarray:
    j = np.array([math.cos(q1), math.sin(q1)])
    t = j + np.array([math.cos(q2), math.sin(q2)])
    return np.array([[0.0, 0.0], j, t])


def draw_finger(ax: Axes, q1: float, q2: float, *, color: str | None = None, lw: float = 4.0,
                alpha: float = 1.0, ls: str = "-", joints: bool = True, zorder: int = 3,
                label: str | None = None) -> np.ndarray:
    """Draw one finger with absolute link angles ``q1, q2`` (radians, unit links).

    Returns the three points (base, joint 2, tip) as a ``(3, 2)`` array.
    """
    pts = _finger_xy(q1, q2)
    color = color or COLORS["link"]
    ax.plot(pts[:, 0], pts[:, 1], ls, color=color, lw=lw, alpha=alpha, zorder=zorder,
            solid_capstyle="round", label=label)
    if joints:
        ax.plot(pts[:2, 0], pts[:2, 1], "o", ms=lw + 3, mfc="white", mec=color, mew=1.5,
                alpha=alpha, zorder=zorder + 1)
    return pts


#: Boundary samples of a drawn non-circular outline (the closed polygon of ``shape.point``).
OUTLINE_SAMPLES = 361


def _outline(shape: Shape, cx: float, cy: float, n: int = OUTLINE_SAMPLES) -> np.ndarray:
    """``(n, 2)`` boundary points of ``shape`` about ``(cx, cy)``, counter-clockwise from the
    lowest point (``t`` from 0 to ``2 pi``, the last point repeating the first)."""
    px, py = shape.point(np.linspace(0.0, 2.0 * np.pi, n), cx, cy)
    return np.column_stack([px, py])


def draw_object(ax: Axes, cx: float, cy: float, r: float | Shape, *, alpha: float = 0.85,
                zorder: int = 2) -> None:
    """Draw the object with its centre marked: a circle of radius ``r`` (a float or a
    :class:`~grasplib.shapes.Circle`), or the outline of any other shape sampled at
    :data:`OUTLINE_SAMPLES` boundary points (same colours and line)."""
    r = _plain_object(r)
    style = {"fc": COLORS["object"], "ec": COLORS["object_edge"], "lw": 1.2, "alpha": alpha,
             "zorder": zorder}
    if isinstance(r, Shape):
        ax.add_patch(Polygon(_outline(r, cx, cy), closed=True, **style))
    else:
        ax.add_patch(Circle((cx, cy), r, **style))
    ax.plot([cx], [cy], "+", color=COLORS["object_edge"], ms=6, zorder=zorder + 1)


def _arrow(ax: Axes, x: float, y: float, dx: float, dy: float, color: str, lw: float = 2.0):
    if math.hypot(dx, dy) < 1e-6:
        return
    ax.annotate("", xy=(x + dx, y + dy), xytext=(x, y), zorder=6,
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": lw,
                            "shrinkA": 0, "shrinkB": 0, "mutation_scale": 12})


def draw_forces(ax: Axes, s: State, scale: float, *, components: bool = True) -> None:
    """Arrows of the contact force on the finger at ``s``: normal, friction and resultant.

    The object pushes along its outward normal ``n_f = (sin nu, -cos nu)`` with ``f_N``; the
    friction force on the finger is ``-f_T t`` with ``t = (cos nu, sin nu)``. ``nu`` is the
    normal angle ``s.nu`` (on a circle the contact angle ``s.alpha``). ``scale`` converts a
    normalised force into a drawn length.
    """
    nu = s.alpha if math.isnan(s.nu) else s.nu
    nx, ny = math.sin(nu), -math.cos(nu)
    tx, ty = math.cos(nu), math.sin(nu)
    fx, fy = s.f_N * nx - s.f_T * tx, s.f_N * ny - s.f_T * ty
    if components:
        _arrow(ax, s.px, s.py, scale * s.f_N * nx, scale * s.f_N * ny, COLORS["normal"], 1.5)
        _arrow(ax, s.px, s.py, -scale * s.f_T * tx, -scale * s.f_T * ty, COLORS["friction"], 1.5)
    _arrow(ax, s.px, s.py, scale * fx, scale * fy, COLORS["resultant"], 2.2)


def draw_enclosure(ax: Axes, s: State, alpha_tip: float) -> bool:
    """Mark the four contacts of the enclosure test and the two gaps between them.

    ``alpha_tip`` is the angle (radians) of the second point of this finger on the circle. The
    other finger's contacts are the mirror images about the vertical through the centre. Returns
    whether the four points enclose more than 180 degrees (``alpha_1 < 90 < alpha_T``).

    For another shape ``s.r``, ``alpha_tip`` is the direction of the second point seen from the
    centre (``atan2(x - cx, cy - y)``, as for the circle); the test compares the outward normal
    angles instead (``q1`` at the link-1 point, the normal where that ray leaves the shape), as
    :func:`grasplib.contact.enclosure_angles` does, and the points and gaps are drawn at the
    boundary points with those normals.
    """
    # the verdict of the engine's test, from the tip's angle (a point at that angle)
    shape = _plain_object(s.r)
    a1, at, ok = C.enclosure_angles(s.q1, s.cx + math.sin(alpha_tip), s.cy - math.cos(alpha_tip),
                                    s.cx, s.cy, shape if isinstance(shape, Shape) else None)
    a1, at, ok = float(a1), float(at), bool(ok)
    if isinstance(shape, Shape):
        _draw_enclosure_shape(ax, shape, s.cx, s.cy, a1, at, ok)
        return ok
    r = shape
    pts = [a1, at, -a1, -at]
    for a in pts:
        ax.plot(s.cx + r * math.sin(a), s.cy - r * math.cos(a), "o", ms=7, mfc="white",
                mec="k", mew=1.5, zorder=7)
    # the gap at the bottom (between the two link-1 points) and at the top (between the tips)
    gap_color = "#1e8449" if ok else "#c0392b"
    d = 2.15 * r
    # matplotlib arcs are measured CCW from +x; our alpha from -y towards +x
    for lo, hi in ((-a1, a1), (at, 2 * math.pi - at)):
        t1, t2 = math.degrees(lo) - 90.0, math.degrees(hi) - 90.0
        ax.add_patch(Arc((s.cx, s.cy), d, d, theta1=t1, theta2=t2, color=gap_color, lw=3,
                         zorder=6))
    return ok


def _draw_enclosure_shape(ax: Axes, shape: Shape, cx: float, cy: float, nu1: float,
                          nu_t: float, ok: bool) -> None:
    """The enclosure marks on a shape: the four points of normal angles ``+-nu1, +-nu_t`` and
    the two gaps between them, drawn outside the boundary (offset along the normal by 7.5 % of
    the smaller half size, as the circle's arcs are)."""
    for nu in (nu1, nu_t, -nu1, -nu_t):
        px, py = shape.point(shape.param_of_normal(nu), cx, cy)
        ax.plot(float(px), float(py), "o", ms=7, mfc="white", mec="k", mew=1.5, zorder=7)
    gap_color = "#1e8449" if ok else "#c0392b"
    off = 0.075 * min(object_extents(shape))
    for lo, hi in ((-nu1, nu1), (nu_t, 2 * math.pi - nu_t)):
        t_lo, t_hi = shape.param_of_normal(lo), shape.param_of_normal(hi)
        t_hi = t_lo + (t_hi - t_lo) % (2 * math.pi)
        t = np.linspace(t_lo, t_hi, 121)
        px, py = shape.point(t, cx, cy)
        nu = shape.normal_angle(t)
        ax.plot(px + off * np.sin(nu), py - off * np.cos(nu), "-", color=gap_color, lw=3,
                zorder=6, solid_capstyle="butt")


# --------------------------------------------------------------------------- scenes


def scene_limits(finger: Finger, r: float | Shape, x_c: float, center_y: Sequence[float],
                 mirror: bool = True, history: History | None = None,
                 ) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axis limits (units of ``l``) that show the finger, its mirror and the object throughout.

    ``r`` (a circle's radius or a shape) and ``x_c`` are in the unit of ``finger.length``;
    ``center_y`` in units of ``l``. With ``history`` the deflected finger of every recorded
    state is kept in view as well.
    """
    ln = finger.length
    xb, yb = finger.x_box / ln, finger.y_box / ln
    hw, hh = object_extents(r)
    r_n, h_n, xc = hw / ln, hh / ln, x_c / ln
    cy = np.asarray(center_y, dtype=float)
    cy = cy[np.isfinite(cy)] if cy.size else np.array([yb + h_n])
    if cy.size == 0:
        cy = np.array([yb + h_n])
    x_max, y_max = max(xb, 1.0, xc + r_n), max(yb, 1.0, cy.max() + h_n)
    if history is not None and len(history):
        q1 = np.radians(finger.phi1 + history.theta1)
        q2 = q1 + np.radians(finger.phi2 + history.theta2)
        tx, ty = np.cos(q1) + np.cos(q2), np.sin(q1) + np.sin(q2)
        x_max, y_max = max(x_max, tx.max(), 1.0), max(y_max, ty.max())
    x_lo = -max(xb, 0.3) - 0.15 if mirror else min(-0.2, xc - r_n - 0.1)
    y_lo = min(-0.3, cy.min() - h_n - 0.1)
    return (x_lo, x_max + 0.15), (y_lo, y_max + 0.15)


def draw_scene(ax: Axes, finger: Finger, *, mirror: bool = True, robot: bool = True,
               rest: bool = True) -> None:
    """Background of every scene: the robot face ``y <= 0``, the centreline, the rest finger
    and (faintly) the mirrored finger that the model does not simulate."""
    p1 = math.radians(finger.phi1)
    p2 = p1 + math.radians(finger.phi2)
    if robot:
        ax.add_patch(Rectangle((-5, -1.0), 10, 1.0, fc="#e5e8ec", ec="none", zorder=0))
        ax.axhline(0.0, color=COLORS["robot"], lw=1.0, zorder=1)
    ax.axvline(0.0, color=COLORS["robot"], lw=0.8, ls=":", zorder=1)
    if mirror:
        draw_finger(ax, math.pi - p1, math.pi - p2, color=COLORS["mirror"], lw=3, joints=False,
                    zorder=1)
    if rest:
        draw_finger(ax, p1, p2, color=COLORS["rest"], lw=1.5, ls="--", joints=False, zorder=2)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)


def draw_state(ax: Axes, grasp: Grasp, i: int = -1, *, force_scale: float | None = None,
               mirror: bool = True, limits=None, title: bool = True, q2: float | None = None,
               enclosure: bool | None = None) -> State:
    """Draw step ``i`` of a grasp: finger, object, contact forces and the contact case.

    Parameters
    ----------
    ax : Axes
        Target axes (cleared by the caller if needed).
    grasp : Grasp
        A result of :func:`grasplib.simulate`.
    i : int
        History index (default: the last state).
    force_scale : float, optional
        Drawn length per unit of normalised force; default: the largest force of the grasp is
        drawn 0.45 l long.
    mirror : bool
        Also draw the (not simulated) mirrored finger at rest.
    limits : tuple, optional
        ``((x_lo, x_hi), (y_lo, y_hi))``; default from :func:`scene_limits`.
    title : bool
        Write the contact case, travel and force above the scene.
    q2 : float, optional
        Override the angle of link 2 (radians), used to show the joint-2 actuation of a link-1
        contact; then no forces are drawn.
    enclosure : bool, optional
        Draw the enclosure test; default: on the last state of a two-point or link-1 decision.
    """
    s = state_at(grasp, i)
    h = grasp.history
    if force_scale is None:
        fmax = float(np.nanmax(h.f_R)) if len(h) else 0.0
        force_scale = 0.45 / fmax if fmax > 1e-12 else 0.0
    draw_scene(ax, grasp.finger, mirror=mirror)
    draw_object(ax, s.cx, s.cy, s.r)
    q2_draw = s.q2 if q2 is None else q2
    pts = draw_finger(ax, s.q1, q2_draw)
    if q2 is None:
        ax.plot([s.px], [s.py], "o", ms=5, color="k", zorder=7)
        draw_forces(ax, s, force_scale)
    last = (i % len(h)) == len(h) - 1
    if enclosure is None:
        enclosure = last and grasp.outcome in ("enveloping", "not_enveloping") and q2 is None
    if enclosure:
        a_tip = math.atan2(pts[2, 0] - s.cx, s.cy - pts[2, 1])
        draw_enclosure(ax, s, a_tip)
    (x_lo, x_hi), (y_lo, y_hi) = limits or scene_limits(grasp.finger, grasp.r, grasp.x_c,
                                                         h.center_y, mirror, h)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(y_lo, y_hi)
    if title:
        text = CASE_LABELS.get(s.case, s.case) if q2 is None else "joint 2 actuated"
        # bottom left, over the robot face, where it never hides the object
        ax.text(0.02, 0.02, f"{text}\ny = {s.y:.3f} l,  $f_R\\,l/k_T$ = {s.f_R:.3f}",
                transform=ax.transAxes, ha="left", va="bottom", fontsize=9, zorder=8,
                bbox={"fc": "white", "ec": "none", "alpha": 0.8})
    return s


# --------------------------------------------------------------------------- traces


def frame_indices(history: History, n_frames: int = 24) -> np.ndarray:
    """History rows for an animation: evenly spaced in travel, plus every event row.

    Rows recorded at the same travel (event location) are collapsed to the last one, except
    event rows, which are kept so that jumps (e.g. the snap at breakaway) are visible.
    """
    n = len(history)
    if n == 0:
        return np.zeros(0, dtype=int)
    y = np.asarray(history.y)
    targets = np.linspace(y[0], y[-1], max(int(n_frames), 2))
    picks = np.clip(np.searchsorted(y, targets, side="right") - 1, 0, n - 1)
    events = np.nonzero(np.asarray(history.event) != "none")[0]
    idx = np.unique(np.concatenate([picks, events, [0, n - 1]]))
    return idx


def _case_spans(ax: Axes, h: History) -> None:
    if len(h) < 2:
        return
    cases = np.asarray(h.case)
    start = 0
    for k in range(1, len(h) + 1):
        if k == len(h) or cases[k] != cases[start]:
            y_end = h.y[k] if k < len(h) else h.y[-1]
            if y_end > h.y[start]:
                ax.axvspan(h.y[start], y_end, color=CASE_COLORS.get(cases[start], "#eee"),
                           alpha=0.5, lw=0)
            start = k


def plot_traces(grasp: Grasp, axes: Sequence[Axes] | None = None,
                quantities: Sequence[str] = ("theta", "force"), marker_y: float | None = None,
                legend: bool = True) -> list[Axes]:
    """Plot the history of a grasp against the travel ``y``, contact cases shaded.

    ``quantities`` picks the panels: ``'theta'`` (deflections, degrees), ``'force'``
    (``f_N``, ``|f_T|``, ``f_R``), ``'ratio'`` (``|f_T| / f_N`` against ``mu``), ``'alpha'``
    (contact angle; the boundary parameter ``t`` of a non-circular object). ``marker_y``
    draws a vertical line at that travel.
    """
    h = grasp.history
    on_circle = not isinstance(_plain_object(grasp.r), Shape)
    if axes is None:
        fig, axes = plt.subplots(len(quantities), 1, figsize=(6, 1.9 * len(quantities)),
                                 sharex=True, constrained_layout=True)
        axes = np.atleast_1d(axes)
    axes = list(axes)
    for ax, q in zip(axes, quantities, strict=True):
        _case_spans(ax, h)
        if q == "theta":
            ax.plot(h.y, h.theta1, color=COLORS["link"], label=r"$\theta_1$")
            ax.plot(h.y, h.theta2, color=COLORS["wrap"], ls="--", label=r"$\theta_2$")
            ax.set_ylabel("deflection (deg)")
        elif q == "force":
            ax.plot(h.y, h.f_N, color=COLORS["normal"], label=r"$f_N$")
            ax.plot(h.y, np.abs(h.f_T), color=COLORS["friction"], ls="--", label=r"$|f_T|$")
            ax.plot(h.y, h.f_R, color=COLORS["resultant"], lw=2, label=r"$f_R$")
            ax.set_ylabel(r"force ($f\,l/k_T$)")
        elif q == "ratio":
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(h.f_N > 0, np.abs(h.f_T) / h.f_N, np.nan)
            ax.plot(h.y, ratio, color=COLORS["friction"], label=r"$|f_T|/f_N$")
            ax.axhline(grasp.finger.mu, color="k", ls=":", label=r"$\mu$")
            ax.set_ylabel("friction use")
        elif q == "alpha":
            sym = r"$\alpha$" if on_circle else r"$t$"
            ax.plot(h.y, h.alpha, color=COLORS["object_edge"], label=sym)
            ax.set_ylabel(f"{sym} (deg)")
        else:
            raise ValueError(f"unknown quantity {q!r}")
        if marker_y is not None:
            ax.axvline(marker_y, color="k", lw=1)
        if legend:
            ax.legend(fontsize=9, loc="upper left", frameon=False, ncol=3,
                      handlelength=1.5, columnspacing=1.0)
        ax.tick_params(labelsize=9)
        ax.yaxis.label.set_size(9)
    axes[-1].set_xlabel("travel since first contact, y / l", fontsize=9)
    return axes


def plot_grasp_range(gr, ax: Axes | None = None, legend: bool = True) -> Axes:
    """Outcome of each object position of a :class:`grasplib.GraspRange` as a coloured strip."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7.2, 1.4), constrained_layout=True)
    dx = float(gr.x_c[1] - gr.x_c[0]) if len(gr.x_c) > 1 else 0.01
    seen = []
    for x, o in zip(gr.x_c, gr.outcome, strict=True):
        ax.add_patch(Rectangle((x - dx / 2, 0), dx, 1, fc=OUTCOME_COLORS[o], ec="none"))
        if o not in seen:
            seen.append(o)
    ax.axvline(gr.x_c_max, color="k", lw=1.5)
    ax.text(gr.x_c_max, 1.05, r"$(x_c)_{max}$" + f" = {gr.x_c_max:.2f}", ha="center",
            va="bottom", fontsize=9)
    ax.set_xlim(gr.x_c[0] - dx / 2, gr.x_c[-1] + dx / 2)
    ax.set_ylim(0, 1.35)
    ax.set_yticks([])
    unit = "l" if gr.normalise == "l" else r"x_{box}"
    ax.set_xlabel(f"object offset $x_c / {unit}$", fontsize=9)
    if legend:
        handles = [Rectangle((0, 0), 1, 1, fc=OUTCOME_COLORS[o]) for o in seen]
        ax.legend(handles, [OUTCOME_LABELS[o] for o in seen], fontsize=9, frameon=False,
                  loc="upper center", bbox_to_anchor=(0.5, -0.6), ncol=2)
    return ax


def _angle_arc(ax: Axes, center, r: float, a0: float, a1: float, label: str,
               color: str = "k") -> None:
    lo, hi = sorted((math.degrees(a0), math.degrees(a1)))
    ax.add_patch(Arc(center, 2 * r, 2 * r, theta1=lo, theta2=hi, color=color, lw=1))
    am = 0.5 * (a0 + a1)
    ax.text(center[0] + 1.35 * r * math.cos(am), center[1] + 1.35 * r * math.sin(am), label,
            ha="center", va="center", fontsize=10, color=color)


def plot_finger_diagram(phi1: float = 25.0, phi2: float = 45.0, theta1: float = -12.0,
                        theta2: float = 18.0, ax: Axes | None = None) -> Axes:
    """Annotated sketch of one finger: rest pose, a deflected pose, angles and bounding box."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    f = Finger(phi1, phi2)
    draw_scene(ax, f, rest=False)
    p1, p2 = math.radians(phi1), math.radians(phi1 + phi2)
    rest = draw_finger(ax, p1, p2, color=COLORS["rest"], lw=2.5, ls="-", label="rest")
    q1 = math.radians(phi1 + theta1)
    q2 = q1 + math.radians(phi2 + theta2)
    pts = draw_finger(ax, q1, q2, label="deflected")
    ax.add_patch(Rectangle((0, 0), f.x_box, f.y_box, fc="none", ec=COLORS["box"], ls=":",
                           lw=1))
    _angle_arc(ax, (0, 0), 0.35, 0.0, p1, r"$\varphi_1$", COLORS["rest"])
    _angle_arc(ax, (0, 0), 0.55, p1, q1, r"$\theta_1$", COLORS["link"])
    j = rest[1]
    ax.plot([j[0], j[0] + 0.45 * math.cos(p1)], [j[1], j[1] + 0.45 * math.sin(p1)], ":",
            color=COLORS["rest"])
    _angle_arc(ax, tuple(j), 0.3, p1, p2, r"$\varphi_2$", COLORS["rest"])
    jd = pts[1]
    ax.plot([jd[0], jd[0] + 0.45 * math.cos(q1)], [jd[1], jd[1] + 0.45 * math.sin(q1)], ":",
            color=COLORS["link"])
    _angle_arc(ax, tuple(jd), 0.3, q1, q2, r"$\gamma$", COLORS["link"])
    ax.text(pts[1, 0] + 0.05, pts[1, 1] - 0.12, "$J_2$", fontsize=10)
    ax.text(pts[2, 0] + 0.04, pts[2, 1], "$T=(x_2, y_2)$", fontsize=10)
    ax.text(-0.1, -0.15, "$O$", fontsize=10)
    ax.text(f.x_box, -0.15, r"$x_{box}$", ha="center", fontsize=10, color=COLORS["box"])
    ax.text(f.x_box + 0.05, f.y_box, r"$y_{box}$", fontsize=10, color=COLORS["box"])
    ax.annotate("", xy=(-0.75, 1.9), xytext=(-0.75, 1.4),
                arrowprops={"arrowstyle": "-|>", "color": COLORS["robot"]})
    ax.text(-0.7, 1.65, "approach (+y)", fontsize=9, color=COLORS["robot"])
    ax.text(-1.3, -0.2, "robot face", fontsize=9, color=COLORS["robot"])
    ax.set_xlim(-1.45, 1.9)
    ax.set_ylim(-0.35, 2.0)
    ax.legend(loc="upper right", fontsize=9, frameon=False)
    return ax


def plot_parameterisations(designs: Sequence[tuple[str, float, float]],
                           axes: Sequence[Axes] | None = None) -> list[Axes]:
    """The same rest shapes drawn at equal link length (left) and at equal width (right).

    ``designs`` lists ``(name, phi1, phi2)``.
    """
    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(7.4, 3.3), constrained_layout=True)
    axes = list(axes)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, mode in zip(axes, ("l", "x_box"), strict=True):
        for k, (name, p1, p2) in enumerate(designs):
            f = Finger(p1, p2)
            scale = 1.0 if mode == "l" else 1.0 / f.x_box
            pts = _finger_xy(math.radians(p1), math.radians(p1 + p2)) * scale
            c = colors[k % len(colors)]
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=c, lw=3, ms=5,
                    label=f"{name} ({p1:g}, {p2:g})")
            ax.plot(-pts[:, 0], pts[:, 1], "-", color=c, lw=1.5, alpha=0.35)
        ax.axhline(0, color=COLORS["robot"], lw=1)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_title("equal link length l = 1" if mode == "l" else "equal width x_box = 1",
                     fontsize=9)
        ax.tick_params(labelsize=9)
    axes[0].legend(fontsize=9, frameon=False, loc="upper left")
    return axes


def plot_gallery(grasps: Sequence[Grasp], titles: Sequence[str] | None = None,
                 ncols: int = 3) -> Figure:
    """Final states of several grasps side by side (one panel each)."""
    n = len(grasps)
    nrows = max(1, math.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(7.4, 7.4 / ncols * nrows),
                             constrained_layout=True, squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        g = grasps[k]
        if len(g.history):
            draw_state(ax, g, -1, title=False)
        else:
            draw_scene(ax, g.finger)
        t = titles[k] if titles else OUTCOME_LABELS.get(g.outcome, g.outcome)
        ax.set_title(t, fontsize=9)
    return fig


# --------------------------------------------------------------------------- animations


def grasp_frames(
    grasp: Grasp, n_frames: int = 24, n_wrap: int = 6
) -> list[tuple[int, float | None]]:
    """Frame list of a grasp animation: ``(history index, link-2 angle override or None)``.

    A grasp decided on link 1 ends with the joint-2 actuation: ``n_wrap`` extra frames turn
    link 2 about joint 2 until it meets the object (the wrap test). Always at least two frames.
    """
    h = grasp.history
    frames: list[tuple[int, float | None]] = [(int(i), None) for i in frame_indices(h, n_frames)]
    if grasp.outcome in ("link1_wrap", "link1_wrap_failed") and len(h):
        s = state_at(grasp, -1)
        q2_end, reaches, _ = wrap_pose(s.q1, s.cx, s.cy, s.r)
        if not reaches:
            q2_end = s.q2 + math.radians(60.0)
        q2_end = s.q2 + (q2_end - s.q2) % (2 * math.pi)
        for q in np.linspace(s.q2, q2_end, max(n_wrap, 2))[1:]:
            frames.append((len(h) - 1, float(q)))
    if len(frames) == 1:
        frames.append(frames[0])
    return frames


def animate_grasp(grasp: Grasp, n_frames: int = 24, *, dpi: int = BOOK_DPI, interval: int = 250,
                  traces: bool = True,
                  figsize: tuple[float, float] | None = None) -> GraspAnimation:
    """A :class:`GraspAnimation` of one grasp (scene, and traces).

    The left panel shows the finger, the object and the contact forces at each frame; the right
    panels (``traces=True``) show deflections and forces against travel with the current travel
    marked. The figure is closed after the animation is built (no stray inline image).
    """
    h = grasp.history
    traces = traces and len(h) >= 3
    frames = grasp_frames(grasp, n_frames)
    fmax = float(np.nanmax(h.f_R)) if len(h) else 0.0
    scale = 0.45 / fmax if fmax > 1e-12 else 0.0
    limits = scene_limits(grasp.finger, grasp.r, grasp.x_c, h.center_y, True, h)
    if figsize is None:
        figsize = (7.4, 3.7) if traces else (4.2, 4.0)
    fig = plt.figure(figsize=figsize, dpi=dpi)
    if traces:
        gs = fig.add_gridspec(2, 2, width_ratios=[1.05, 1.0], hspace=0.12, wspace=0.25,
                              left=0.02, right=0.98, top=0.84, bottom=0.13)
        ax_scene = fig.add_subplot(gs[:, 0])
        ax_t = [fig.add_subplot(gs[0, 1])]
        ax_t.append(fig.add_subplot(gs[1, 1], sharex=ax_t[0]))
    else:
        ax_scene = fig.add_subplot(1, 1, 1)
        ax_t = []
    fig.suptitle(_grasp_title(grasp, narrow=not traces), fontsize=10)
    if not traces:
        fig.subplots_adjust(left=0.02, right=0.98, top=0.8, bottom=0.02)
    markers = []
    if ax_t:  # the traces are drawn once; each frame moves their travel marker
        plot_traces(grasp, ax_t, legend=True)
        ax_t[0].tick_params(labelbottom=False)
        ax_t[0].set_xlabel("")
        markers = [ax.axvline(float(h.y[frames[0][0]]), color="k", lw=1) for ax in ax_t]

    def update(k: int):
        i, q2 = frames[k]
        _remove_artists(ax_scene)
        draw_state(ax_scene, grasp, i, force_scale=scale, limits=limits, q2=q2,
                   enclosure=(k == len(frames) - 1
                              and grasp.outcome in ("enveloping", "not_enveloping")))
        if q2 is not None and k == len(frames) - 1:
            _draw_wrap_verdict(ax_scene, grasp, q2)
        for m in markers:
            m.set_xdata([float(h.y[i])] * 2)
        return []

    # what changes from frame to frame, in drawing order: the scene, then each trace panel's
    # travel marker under its legend (the legend is drawn over the lines, as in a full draw)
    dynamic = [ax_scene, *markers, *(ax.get_legend() for ax in ax_t if ax.get_legend())]
    anim = GraspAnimation(fig, update, dynamic, frames=len(frames), interval=interval)
    plt.close(fig)
    _FrameCanvas(fig)
    return anim


def _remove_artists(ax: Axes) -> None:
    """Remove what was drawn into ``ax`` and keep its axes set up (``Axes.clear`` rebuilds the
    ticks, about half the time of an animation frame)."""
    for a in [*ax.lines, *ax.patches, *ax.texts, *ax.collections, *ax.images, *ax.artists]:
        a.remove()
    if ax.get_legend() is not None:
        ax.get_legend().remove()


class GraspAnimation(FuncAnimation):
    """A :class:`~matplotlib.animation.FuncAnimation` that knows which of its artists change.

    ``dynamic`` lists them in drawing order. :func:`animation_html` then draws the rest of the
    figure once and, for each frame, only these over a copy of it (the animation of a grasp
    redraws one panel of three); saving it in any other way draws every frame in full.
    """

    def __init__(self, fig: Figure, func: Callable, dynamic: Sequence, *, interval: int = 200,
                 **kwargs) -> None:
        super().__init__(fig, func, interval=interval, blit=False, **kwargs)
        #: the artists that change, in drawing order
        self.dynamic = list(dynamic)
        #: frames per second of the HTML player
        self.fps = 1000.0 / interval


class _BlitHTMLWriter(HTMLWriter):
    """:class:`~matplotlib.animation.HTMLWriter` (frames embedded) whose frames are the figure
    drawn once without ``dynamic`` and, per frame, that background restored and only
    ``dynamic`` drawn over it, encoded straight from the canvas (with a ``colors`` palette
    unless ``None``)."""

    def __init__(self, dynamic: Sequence, colors: int | None, **kwargs) -> None:
        super().__init__(embed_frames=True, **kwargs)
        self._dynamic, self._colors, self._background = list(dynamic), colors, None
        self._figure_dpi = None

    def grab_frame(self, **savefig_kwargs) -> None:
        if self._hit_limit:
            return
        canvas = self.fig.canvas
        if self._background is None:
            self._figure_dpi = self.fig.dpi
            self.fig.set_dpi(self.dpi)  # what savefig would draw at (restored by finish)
            for a in self._dynamic:
                a.set_visible(False)
            canvas.draw()
            self._background = canvas.copy_from_bbox(self.fig.bbox)
            for a in self._dynamic:
                a.set_visible(True)
        else:
            canvas.restore_region(self._background)
        renderer = canvas.get_renderer()
        for a in self._dynamic:
            a.draw(renderer)
        data = base64.b64encode(_canvas_png(canvas, self._colors)).decode("ascii")
        self._total_bytes += len(data)
        if self._total_bytes >= self._bytes_limit:  # as HTMLWriter: stop at its size limit
            warnings.warn("animation size has reached the limit of "
                          f"{self._bytes_limit} bytes; later frames are dropped", stacklevel=2)
            self._hit_limit = True
        else:
            self._saved_frames.append(data)

    def finish(self) -> None:
        super().finish()
        if self._figure_dpi is not None:
            self.fig.set_dpi(self._figure_dpi)


def _canvas_png(canvas: FigureCanvasAgg, colors: int | None) -> bytes:
    """PNG bytes of what an Agg canvas holds now (``colors``-colour palette unless ``None``)."""
    from PIL import Image

    im = Image.fromarray(np.asarray(canvas.buffer_rgba()))
    return _png_bytes(im, colors)


def _png_bytes(im, colors: int | None) -> bytes:
    """PNG bytes of a PIL image, with an octree palette of ``colors`` colours unless ``None``."""
    from PIL import Image

    out = io.BytesIO()
    if colors:
        im = im.convert("RGB").quantize(colors=colors, method=Image.Quantize.FASTOCTREE)
    im.save(out, format="PNG")
    return out.getvalue()


class _FrameCanvas(FigureCanvasAgg):
    """The canvas of a closed animation figure. A closed figure falls back to a bare canvas,
    on which every saved frame builds a new Agg canvas and renderer and lays out (and parses
    the mathtext of) every text afresh; this one keeps its renderer and text caches. Its
    ``draw_idle`` does nothing, as the bare canvas's: the animation calls it after each frame,
    which is drawn anyway when it is saved."""

    def draw_idle(self, *args, **kwargs) -> None:
        pass


def _draw_wrap_verdict(ax: Axes, grasp: Grasp, q2: float) -> None:
    s = state_at(grasp, -1)
    tip = _finger_xy(s.q1, q2)[2]
    a_tip = math.atan2(tip[0] - s.cx, s.cy - tip[1])
    draw_enclosure(ax, s, a_tip)


def _grasp_title(grasp: Grasp, narrow: bool = False) -> str:
    """Two lines (three if ``narrow``): design, object, outcome."""
    f = grasp.finger
    design = (rf"$\varphi_1$ = {f.phi1:g}°, $\varphi_2$ = {f.phi2:g}°, "
              rf"$k_1/k_2$ = {f.k_ratio:g}, $\mu$ = {f.mu:g}")
    obj = f"{object_label(grasp.r, f.length)}, " rf"$x_c$ = {grasp.x_c / f.length:.3g} $l$"
    outcome = f"outcome: {OUTCOME_LABELS.get(grasp.outcome, grasp.outcome)}"
    if narrow:
        return f"{design}\n{obj}\n{outcome}"
    return f"{design};  {obj}\n{outcome}"


def quantize_png(png: bytes, colors: int = 64) -> bytes:
    """Re-encode PNG bytes with a palette of ``colors`` colours (line drawings lose nothing
    visible; the file shrinks about four-fold). The fast octree palette without PNG's
    optimisation pass: as small as the median cut with it, in a fifth of the time (23 frames
    of an animation: 0.84 -> 0.18 s)."""
    from PIL import Image

    return _png_bytes(Image.open(io.BytesIO(png)), colors)


_PNG_FRAME = re.compile(r"data:image/png;base64,([A-Za-z0-9+/=\\\n]+)")


def _shrink_frames(html: str, colors: int) -> str:
    def repl(m: re.Match) -> str:
        raw = base64.b64decode(m.group(1).replace("\\\n", "").replace("\n", ""))
        return "data:image/png;base64," + base64.b64encode(quantize_png(raw, colors)).decode()

    return _PNG_FRAME.sub(repl, html)


_REMOTE_LINK = re.compile(r"<link\b[^>]*href\s*=\s*[\"']?(?:https?:)?//[^>]*>", re.IGNORECASE)


def strip_remote_links(html: str) -> str:
    """Remove ``<link ... href="http(s)://...">`` tags (to_jshtml's FontAwesome stylesheet)."""
    return _REMOTE_LINK.sub("", html)


def animation_html(anim_or_grasp, n_frames: int = 24, *, colors: int | None = 64,
                   **kwargs) -> str:
    """Offline HTML of a frame-slider animation (``to_jshtml`` without remote links).

    Accepts a :class:`~matplotlib.animation.FuncAnimation` or a :class:`grasplib.Grasp` (then
    animated with :func:`animate_grasp`, ``n_frames`` and ``kwargs``). The PNG frames are
    re-encoded with a ``colors``-colour palette (``None`` keeps them as rendered). Show the
    result in a notebook with ``IPython.display.HTML(...)``.
    """
    anim = anim_or_grasp
    if isinstance(anim_or_grasp, Grasp):
        anim = animate_grasp(anim_or_grasp, n_frames, **kwargs)
    if not isinstance(anim, GraspAnimation):
        html = strip_remote_links(anim.to_jshtml(default_mode="once"))
        return _shrink_frames(html, colors) if colors else html
    writer = _BlitHTMLWriter(anim.dynamic, colors, fps=anim.fps, default_mode="once")
    with tempfile.TemporaryDirectory() as tmp:  # HTMLWriter writes a file
        path = Path(tmp, "frames.html")
        anim.save(str(path), writer=writer)
        return strip_remote_links(path.read_text())


# --------------------------------------------------------------------------- explorers


def figure_png(fig: Figure, dpi: int = 80, colors: int | None = 64) -> bytes:
    """PNG bytes of a figure (the figure is closed), palette-reduced unless ``colors=None``."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return quantize_png(buf.getvalue(), colors) if colors else buf.getvalue()


_EXPLORER_TEMPLATE = """
<div class="grasp-explorer" id="{uid}" style="max-width:{width}px">
  <img id="{uid}-img" alt="{alt}" style="width:100%;height:auto" src="{first}">
  <div style="display:grid;grid-template-columns:auto 1fr auto;gap:0.2em 0.6em;
              align-items:center;font-size:0.9em">
    {rows}
  </div>
</div>
<script>
(function() {{
  const frames = {frames};
  const shape = {shape};
  const root = document.getElementById("{uid}");
  const inputs = Array.from(root.querySelectorAll("input[type=range]"));
  const outs = Array.from(root.querySelectorAll("output"));
  const values = {values};
  function show() {{
    let k = 0;
    inputs.forEach((inp, d) => {{
      const i = parseInt(inp.value);
      outs[d].textContent = values[d][i];
      k = k * shape[d] + i;
    }});
    document.getElementById("{uid}-img").src = frames[k];
  }}
  inputs.forEach(inp => inp.addEventListener("input", show));
  show();
}})();
</script>
"""

_uid_counter = itertools.count()


def explorer_html(axes: Sequence[tuple[str, Sequence[float], str]],
                  render: Callable[..., bytes], *, width: int = 640,
                  initial: Sequence[int] | None = None, alt: str = "precomputed explorer") -> str:
    """Self-contained HTML: one picture per grid point, chosen with one range input per axis.

    Parameters
    ----------
    axes : sequence of ``(label, values, unit)``
        The grid axes; the frames are rendered for every combination (last axis fastest).
    render : callable
        ``render(*values) -> PNG bytes`` for one grid point.
    width : int
        Maximum displayed width in CSS pixels.
    initial : sequence of int, optional
        Initial slider positions (default: the middle of each axis).
    alt : str
        Alternative text of the picture.

    Returns
    -------
    str
        HTML with the frames as ``data:`` URIs and a few lines of inline JavaScript; it needs
        neither a kernel nor a network connection.
    """
    grids = [list(v) for _, v, _ in axes]
    frames = []
    for combo in itertools.product(*grids):
        frames.append("data:image/png;base64," + base64.b64encode(render(*combo)).decode())
    uid = f"gexp{next(_uid_counter)}-{abs(hash(tuple(frames[0][-40:]))) % 10**8}"
    if initial is None:
        initial = [len(g) // 2 for g in grids]
    rows = []
    for (label, values, unit), i0 in zip(axes, initial, strict=True):
        rows.append(
            f"<label>{_html.escape(label)}</label>"
            f'<input type="range" min="0" max="{len(values) - 1}" step="1" value="{i0}" '
            f'aria-label="{_html.escape(label)}">'
            f"<span><output>{values[i0]:g}</output> {_html.escape(unit)}</span>"
        )
    k0 = 0
    for g, i0 in zip(grids, initial, strict=True):
        k0 = k0 * len(g) + i0
    value_text = [[f"{v:g}" for v in g] for g in grids]
    return _EXPLORER_TEMPLATE.format(
        uid=uid, width=width, alt=_html.escape(alt), first=frames[k0],
        rows="\n    ".join(rows), frames=json.dumps(frames),
        shape=json.dumps([len(g) for g in grids]), values=json.dumps(value_text),
    )


def _grasp_explorer_frame(case, dpi: int) -> bytes:
    """Final state of ``case.shown`` above the outcome strip of ``case.grasp_range``."""
    finger, gr, g = case.finger, case.grasp_range, case.shown
    obj = _object_in(case.r, finger.length)
    r, h = object_extents(obj)
    fig = plt.figure(figsize=(5.2, 4.8), dpi=dpi)
    gs = fig.add_gridspec(2, 1, height_ratios=[4.2, 1.0], hspace=0.4, left=0.03, right=0.97,
                          top=0.88, bottom=0.1)
    ax = fig.add_subplot(gs[0])
    ax_s = fig.add_subplot(gs[1])
    limits = ((-1.05 * (2 + r), 2.0 + 2 * r), (-0.35, 2.1 + 2 * h))
    if len(g.history):
        draw_state(ax, g, -1, limits=limits, title=False)
    else:
        draw_scene(ax, finger)
        draw_object(ax, case.x_show, finger.y_box / finger.length + h, obj)
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
    ax.set_title(rf"$\varphi_1$ = {finger.phi1:g}°, $\varphi_2$ = {finger.phi2:g}°:  "
                 rf"$(x_c)_{{max}}$ = {gr.x_c_max:.2f} $l$" "\n"
                 rf"shown: $x_c$ = {case.x_show:.2f} $l$, {OUTCOME_LABELS[g.outcome]}",
                 fontsize=10)
    plot_grasp_range(gr, ax_s, legend=False)
    ax_s.set_xlim(0, 2.0 + 2 * r)
    ax_s.tick_params(labelsize=9)
    return figure_png(fig, dpi)


def grasp_explorer_html(cases: Mapping[tuple[float, float], object], dpi: int = BOOK_DPI,
                        width: int = 520) -> str:
    """Precomputed explorer over ``(phi1, phi2)``: for each design, the final state of the grasp
    at the largest successful offset and the outcome strip over all offsets.

    ``cases`` is :func:`grasplib.studies.grasp_explorer_cases` (a full ``phi1 x phi2`` grid, one
    object radius); this function only draws.
    """
    phi1_values = list(dict.fromkeys(k[0] for k in cases))
    phi2_values = list(dict.fromkeys(k[1] for k in cases))
    case0 = next(iter(cases.values()))
    r = _plain_object(case0.r)
    what = (f"an object of radius {r:g} l" if not isinstance(r, Shape)
            else "the " + object_label(r, case0.finger.length, tex=False))
    return explorer_html(
        [("φ1", phi1_values, "deg"), ("φ2", phi2_values, "deg")],
        lambda a, b: _grasp_explorer_frame(cases[float(a), float(b)], dpi),
        width=width,
        alt=f"Final state of the grasp at the largest successful offset, and the outcome at "
            f"every offset, for {what} and the rest angles chosen with "
            f"the sliders below",
    )


def _box_title(finger: Finger) -> str:
    """Title of a rest-shape frame; says so when the tip is on or past the centreline."""
    xb, yb = finger.x_box, finger.y_box
    xb = 0.0 if abs(xb) < 5e-3 else xb
    head = rf"$x_{{box}}$ = {xb:.2f} $l$,  $y_{{box}}$ = {yb:.2f} $l$"
    if xb > 0:
        return head + rf",  $y_{{box}}/x_{{box}}$ = {yb / xb:.2f}"
    where = "on" if xb == 0 else "past"
    return head + f"\n(tip {where} the centreline: a hook, no aspect ratio)"


def _kinematics_frame(phi1: float, phi2: float, dpi: int) -> bytes:
    finger = Finger(phi1, phi2)
    fig, ax = plt.subplots(figsize=(4.2, 3.4), dpi=dpi)
    draw_scene(ax, finger, rest=False)
    pts = draw_finger(ax, math.radians(phi1), math.radians(phi1 + phi2))
    xb, yb = finger.x_box, finger.y_box
    ax.add_patch(Rectangle((0, 0), xb, yb, fc="none", ec=COLORS["box"], ls="--", lw=1))
    ax.plot([pts[2, 0]], [pts[2, 1]], "s", color=COLORS["box"], ms=5)
    ax.set_xlim(-2.1, 2.1)
    ax.set_ylim(-0.3, 2.15)
    ax.set_title(_box_title(finger), fontsize=10)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.86)
    return figure_png(fig, dpi)


def kinematics_explorer_html(phi1_values: Sequence[float], phi2_values: Sequence[float],
                             dpi: int = BOOK_DPI, width: int = 420) -> str:
    """Precomputed explorer of the rest shape and bounding box over ``(phi1, phi2)``."""
    return explorer_html(
        [("φ1", phi1_values, "deg"), ("φ2", phi2_values, "deg")],
        lambda a, b: _kinematics_frame(a, b, dpi), width=width,
        alt="Rest shape of one finger and its bounding box for the rest angles chosen with "
            "the two sliders below",
    )
