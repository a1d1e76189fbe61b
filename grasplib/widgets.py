"""Interactive explorers for readers running the notebooks (ipywidgets).

The widgets need a live kernel: in the static HTML book they show nothing (the book uses the
precomputed animations of :mod:`grasplib.plots` there). ``ipywidgets`` is imported inside the
functions, so ``import grasplib`` (and this module) stays light.

Each explorer draws with matplotlib's Agg renderer into an ``ipywidgets.Image``, which works in
any Jupyter front end without extra extensions. :class:`GraspExplorer` simulates once per
change of a design or object parameter (one :func:`grasplib.simulate` call); moving the
travel slider only picks a recorded state of that simulation. Its figures and artists are
made once and updated in place, and the parts that do not move with the travel are drawn
once per simulation (``benchmarks/bench_explorer.py`` times a move).
"""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrowPatch, Polygon, Rectangle

from . import contact as C
from . import plots
from .geometry import Finger
from .shapes import Ellipse, Shape, Superellipse
from .simulate import Options, simulate

__all__ = ["GraspExplorer", "KinematicsExplorer", "grasp_explorer", "kinematics_explorer",
           "DesignExplorer", "design_explorer"]


def _render(fig: Figure, dpi: int) -> bytes:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    # fast zlib level: the default spends most of a redraw compressing the picture
    fig.savefig(buf, format="png", dpi=dpi, pil_kwargs={"compress_level": 1})
    return buf.getvalue()


#: Objects offered by :class:`GraspExplorer` (the values of its shape selector).
SHAPES = ("circle", "ellipse", "superellipse")
#: Range of the explorer's aspect slider ``b / a`` and exponent slider ``n``.
ASPECT_RANGE = (1.0 / 3.0, 3.0)
EXPONENT_RANGE = (2.0, 8.0)


def explorer_object(shape: str, r: float, aspect: float = 1.0, n: float = 4.0) -> float | Shape:
    """The object :class:`GraspExplorer` simulates: the circle's radius ``r`` (a float), or the
    ellipse / superellipse of the same half-width, ``a = r`` and ``b = aspect * r`` (the size
    slider keeps the object's width; ``aspect`` and ``n`` are ignored where they do not
    apply)."""
    if shape == "circle":
        return float(r)
    if shape == "ellipse":
        return Ellipse(r, aspect * r)
    if shape == "superellipse":
        return Superellipse(r, aspect * r, n)
    raise ValueError(f"shape must be one of {SHAPES}, got {shape!r}")


def _png(canvas: FigureCanvasAgg) -> bytes:
    """The PNG of what ``canvas`` holds now (its pixel buffer as drawn; nothing is redrawn).

    The figures are opaque, so the picture is written as RGB (3/4 of the bytes to compress);
    the fast zlib level as in :func:`_render`."""
    from PIL import Image as PILImage

    rgba = np.asarray(canvas.buffer_rgba())
    buf = io.BytesIO()
    PILImage.fromarray(rgba[..., :3]).save(buf, format="png", compress_level=1)
    return buf.getvalue()


class _Blit:
    """A figure drawn in two layers: a background drawn by a full canvas draw when
    :meth:`invalidate` was called (the artists that change once per simulation), and the
    ``animated`` artists (those that change with the travel), drawn over a copy of that
    background by :meth:`png`, in ``zorder`` (stable) order as matplotlib draws the artists
    of an axes. Where every animated artist lies above the background ones (the scene) that
    gives the pixels of one full draw; the travel marker of the traces is drawn above the
    legend and the axis lines, where a full draw would put it below them."""

    def __init__(self, fig: Figure) -> None:
        self.fig = fig
        self.canvas = FigureCanvasAgg(fig)
        self.animated: list[Any] = []
        self._background = None

    def animate(self, artist):
        artist.set_animated(True)
        self.animated.append(artist)
        return artist

    def invalidate(self) -> None:
        """The background has changed (limits, curves, labels): draw it anew at the next
        :meth:`png`."""
        self._background = None

    def png(self) -> bytes:
        """One PNG of the figure: the background (redrawn only if invalidated) and the
        animated artists on it."""
        if self._background is None:
            self.canvas.draw()  # skips the animated artists
            self._background = self.canvas.copy_from_bbox(self.fig.bbox)
        else:
            self.canvas.restore_region(self._background)
        renderer = self.canvas.get_renderer()
        for a in sorted(self.animated, key=lambda a: a.get_zorder()):
            if a.get_visible():
                a.draw(renderer)
        return _png(self.canvas)


class _SceneFigure:
    """The scene of :class:`GraspExplorer`: the artists of :func:`grasplib.plots.draw_state`
    (same styles), made once and moved by :meth:`load` (per simulation) and :meth:`show`
    (per recorded state)."""

    FIGSIZE = (4.2, 3.6)

    def __init__(self, dpi: int) -> None:
        fig = Figure(figsize=self.FIGSIZE, dpi=dpi)
        self.blit = _Blit(fig)
        ax = self.ax = fig.add_subplot(1, 1, 1)
        fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.99)
        col = plots.COLORS
        # background (plots.draw_scene): robot face, centreline, mirrored and rest finger
        ax.add_patch(Rectangle((-5, -1.0), 10, 1.0, fc="#e5e8ec", ec="none", zorder=0))
        ax.axhline(0.0, color=col["robot"], lw=1.0, zorder=1)
        ax.axvline(0.0, color=col["robot"], lw=0.8, ls=":", zorder=1)
        (self.mirror,) = ax.plot([], [], "-", color=col["mirror"], lw=3, zorder=1,
                                 solid_capstyle="round")
        (self.rest,) = ax.plot([], [], "--", color=col["rest"], lw=1.5, zorder=2,
                               solid_capstyle="round")
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        for spine in ax.spines.values():
            spine.set_visible(False)
        # the state, in the order of plots.draw_state (equal zorders draw in this order)
        a = self.blit.animate
        obj = {"fc": col["object"], "ec": col["object_edge"], "lw": 1.2, "alpha": 0.85,
               "zorder": 2}
        self.circle = a(ax.add_patch(Circle((0.0, 0.0), 1.0, **obj)))
        self.outline = a(ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, **obj)))
        (self.centre,) = ax.plot([], [], "+", color=col["object_edge"], ms=6, zorder=3)
        (self.finger,) = ax.plot([], [], "-", color=col["link"], lw=4.0, zorder=3,
                                 solid_capstyle="round")
        (self.joints,) = ax.plot([], [], "o", ms=7.0, mfc="white", mec=col["link"], mew=1.5,
                                 zorder=4)
        (self.contact,) = ax.plot([], [], "o", ms=5, color="k", zorder=7)
        self.arrows = {}
        for name, key, lw in (("normal", "normal", 1.5), ("friction", "friction", 1.5),
                              ("resultant", "resultant", 2.2)):
            arrow = FancyArrowPatch((0.0, 0.0), (1.0, 1.0), arrowstyle="-|>",
                                    color=col[key], lw=lw, shrinkA=0, shrinkB=0,
                                    mutation_scale=12, zorder=6)
            ax.add_artist(arrow)
            arrow.set_clip_on(False)  # as an annotation's arrow
            self.arrows[name] = arrow
        (self.marks,) = ax.plot([], [], "o", ls="none", ms=7, mfc="white", mec="k", mew=1.5,
                                zorder=7)
        self.gaps = [ax.plot([], [], "-", lw=3, zorder=6, solid_capstyle="butt")[0]
                     for _ in range(2)]
        self.label = ax.text(0.02, 0.02, "", transform=ax.transAxes, ha="left", va="bottom",
                             fontsize=9, zorder=8,
                             bbox={"fc": "white", "ec": "none", "alpha": 0.8})
        for artist in (self.centre, self.finger, self.joints, self.contact,
                       *self.arrows.values(), self.marks, *self.gaps, self.label):
            a(artist)
        self.grasp = None

    @property
    def figure(self) -> Figure:
        return self.blit.fig

    def load(self, grasp) -> None:
        """Background, limits and force scale of a new simulation."""
        self.grasp = g = grasp
        f, h = g.finger, g.history
        p1 = math.radians(f.phi1)
        p2 = p1 + math.radians(f.phi2)
        self.mirror.set_data(*plots._finger_xy(math.pi - p1, math.pi - p2).T)
        self.rest.set_data(*plots._finger_xy(p1, p2).T)
        if len(h):
            fmax = float(np.nanmax(h.f_R))
            lim = plots.scene_limits(f, g.r, g.x_c, h.center_y, True, h)
        else:
            fmax = 0.0
            obj = plots._object_in(g.r, f.length)
            self._empty_y = f.y_box / f.length + plots.object_extents(obj)[1]
            lim = plots.scene_limits(f, g.r, g.x_c, [self._empty_y])
        self.force_scale = 0.45 / fmax if fmax > 1e-12 else 0.0
        self.ax.set_xlim(*lim[0])
        self.ax.set_ylim(*lim[1])
        self.blit.invalidate()

    def _object(self, cx: float, cy: float, r) -> None:
        r = plots._plain_object(r)
        if isinstance(r, Shape):
            self.outline.set_xy(plots._outline(r, cx, cy))
        else:
            self.circle.set_center((cx, cy))
            self.circle.set_radius(r)
        self.outline.set_visible(isinstance(r, Shape))
        self.circle.set_visible(not isinstance(r, Shape))
        self.centre.set_data([cx], [cy])

    def show(self, i: int) -> bytes:
        """Move the state artists to history row ``i`` and return the PNG."""
        g = self.grasp
        h = g.history
        state = (self.finger, self.joints, self.contact, self.label)
        if len(h) == 0:  # the object above the rest finger, nothing else
            f = g.finger
            self._object(g.x_c / f.length, self._empty_y, plots._object_in(g.r, f.length))
            for artist in (*state, *self.arrows.values(), self.marks, *self.gaps):
                artist.set_visible(False)
            return self.blit.png()
        s = plots.state_at(g, i)
        self._object(s.cx, s.cy, s.r)
        pts = plots._finger_xy(s.q1, s.q2)
        self.finger.set_data(pts[:, 0], pts[:, 1])
        self.joints.set_data(pts[:2, 0], pts[:2, 1])
        self.contact.set_data([s.px], [s.py])
        for artist in state:
            artist.set_visible(True)
        self._forces(s)
        enclosure = (i % len(h)) == len(h) - 1 and g.outcome in ("enveloping",
                                                                  "not_enveloping")
        self._enclosure(s, math.atan2(pts[2, 0] - s.cx, s.cy - pts[2, 1]) if enclosure
                        else None)
        self.label.set_text(f"{plots.CASE_LABELS.get(s.case, s.case)}\n"
                            f"y = {s.y:.3f} l,  $f_R\\,l/k_T$ = {s.f_R:.3f}")
        return self.blit.png()

    def _forces(self, s) -> None:
        """The arrows of :func:`grasplib.plots.draw_forces` (components on)."""
        nu = s.alpha if math.isnan(s.nu) else s.nu
        nx, ny = math.sin(nu), -math.cos(nu)
        tx, ty = math.cos(nu), math.sin(nu)
        k = self.force_scale
        vectors = {"normal": (k * s.f_N * nx, k * s.f_N * ny),
                   "friction": (-k * s.f_T * tx, -k * s.f_T * ty),
                   "resultant": (k * (s.f_N * nx - s.f_T * tx), k * (s.f_N * ny - s.f_T * ty))}
        for name, (dx, dy) in vectors.items():
            arrow = self.arrows[name]
            shown = math.hypot(dx, dy) >= 1e-6
            arrow.set_visible(shown)
            if shown:
                arrow.set_positions((s.px, s.py), (s.px + dx, s.py + dy))

    def _enclosure(self, s, alpha_tip: float | None) -> None:
        """The marks of :func:`grasplib.plots.draw_enclosure` (hidden for ``None``)."""
        for artist in (self.marks, *self.gaps):
            artist.set_visible(alpha_tip is not None)
        if alpha_tip is None:
            return
        shape = plots._plain_object(s.r)
        a1, at, ok = C.enclosure_angles(s.q1, s.cx + math.sin(alpha_tip),
                                        s.cy - math.cos(alpha_tip), s.cx, s.cy,
                                        shape if isinstance(shape, Shape) else None)
        a1, at, ok = float(a1), float(at), bool(ok)
        color = "#1e8449" if ok else "#c0392b"
        spans = ((-a1, a1), (at, 2 * math.pi - at))
        if isinstance(shape, Shape):
            px, py = shape.point(shape.param_of_normal(np.array([a1, at, -a1, -at])),
                                 s.cx, s.cy)
            self.marks.set_data(np.asarray(px, float), np.asarray(py, float))
            off = 0.075 * min(plots.object_extents(shape))
            for line, (lo, hi) in zip(self.gaps, spans, strict=True):
                t_lo, t_hi = shape.param_of_normal(lo), shape.param_of_normal(hi)
                t = np.linspace(t_lo, t_lo + (t_hi - t_lo) % (2 * math.pi), 121)
                gx, gy = shape.point(t, s.cx, s.cy)
                nu = shape.normal_angle(t)
                line.set_data(gx + off * np.sin(nu), gy - off * np.cos(nu))
                line.set_color(color)
            return
        r = shape
        a = np.array([a1, at, -a1, -at])
        self.marks.set_data(s.cx + r * np.sin(a), s.cy - r * np.cos(a))
        big = 1.075 * r  # the arcs of diameter 2.15 r
        for line, (lo, hi) in zip(self.gaps, spans, strict=True):
            span = (hi - lo) % (2 * math.pi)  # counter-clockwise, as matplotlib's Arc
            if span == 0.0 and hi != lo:
                span = 2 * math.pi
            t = lo + np.linspace(0.0, span, 121)
            line.set_data(s.cx + big * np.sin(t), s.cy - big * np.cos(t))
            line.set_color(color)


class _TraceFigure:
    """The traces of :class:`GraspExplorer` (deflections and forces against travel, as
    :func:`grasplib.plots.plot_traces` draws them) with a marker line at the travel on
    display: curves, case shading and limits change per simulation, the marker per move."""

    FIGSIZE = (4.4, 3.6)

    def __init__(self, dpi: int) -> None:
        fig = Figure(figsize=self.FIGSIZE, dpi=dpi)
        self.blit = _Blit(fig)
        axt = [fig.add_subplot(2, 1, 1)]
        axt.append(fig.add_subplot(2, 1, 2, sharex=axt[0]))
        fig.subplots_adjust(left=0.17, right=0.97, bottom=0.13, top=0.97, hspace=0.1)
        self.axes = axt
        col = plots.COLORS
        self.spans = []
        for ax in axt:
            spans = PolyCollection([], transform=ax.get_xaxis_transform(), lw=0, zorder=1)
            ax.add_collection(spans, autolim=False)
            self.spans.append(spans)
        ax0, ax1 = axt
        self.lines = {
            "theta1": ax0.plot([], [], color=col["link"], label=r"$\theta_1$")[0],
            "theta2": ax0.plot([], [], color=col["wrap"], ls="--", label=r"$\theta_2$")[0],
            "f_N": ax1.plot([], [], color=col["normal"], label=r"$f_N$")[0],
            "f_T": ax1.plot([], [], color=col["friction"], ls="--", label=r"$|f_T|$")[0],
            "f_R": ax1.plot([], [], color=col["resultant"], lw=2, label=r"$f_R$")[0],
        }
        ax0.set_ylabel("deflection (deg)")
        ax1.set_ylabel(r"force ($f\,l/k_T$)")
        self.markers = []
        self.legends = []
        for ax in axt:
            self.markers.append(self.blit.animate(ax.axvline(0.0, color="k", lw=1)))
            self.legends.append(ax.legend(fontsize=9, loc="upper left", frameon=False, ncol=3,
                                          handlelength=1.5, columnspacing=1.0))
            ax.tick_params(labelsize=9)
            ax.yaxis.label.set_size(9)
        ax0.tick_params(labelbottom=False)
        ax1.set_xlabel("travel since first contact, y / l", fontsize=9)

    @property
    def figure(self) -> Figure:
        return self.blit.fig

    def load(self, grasp) -> None:
        """Curves, case shading and limits of a new simulation."""
        h = grasp.history
        n = len(h)
        data = {"theta1": h.theta1, "theta2": h.theta2, "f_N": h.f_N,
                "f_T": np.abs(h.f_T), "f_R": h.f_R}
        for name, line in self.lines.items():
            line.set_data(h.y, data[name])
        verts, colors = self._case_spans(h)
        for spans in self.spans:
            spans.set_verts(verts)
            spans.set_facecolor(colors)
        for ax, legend, marker in zip(self.axes, self.legends, self.markers, strict=True):
            legend.set_visible(n > 0)
            if n:
                marker.set_visible(False)  # the limits are those of the curves alone
                ax.relim(visible_only=True)
                ax.autoscale_view()
            else:  # nothing to plot: the empty axes of a fresh figure (autoscale stays on)
                ax.set_xlim(0.0, 1.0, auto=None)
                ax.set_ylim(0.0, 1.0, auto=None)
        self.blit.invalidate()

    @staticmethod
    def _case_spans(h) -> tuple[list[np.ndarray], list[tuple]]:
        """The shaded travel intervals of :func:`grasplib.plots._case_spans`: one rectangle
        (``x`` in data, ``y`` in axes coordinates) and colour per run of one case."""
        from matplotlib.colors import to_rgba

        verts, colors = [], []
        if len(h) < 2:
            return verts, colors
        cases = np.asarray(h.case)
        start = 0
        for k in range(1, len(h) + 1):
            if k == len(h) or cases[k] != cases[start]:
                y0 = float(h.y[start])
                y1 = float(h.y[k] if k < len(h) else h.y[-1])
                if y1 > y0:
                    verts.append(np.array([[y0, 0.0], [y0, 1.0], [y1, 1.0], [y1, 0.0]]))
                    colors.append(to_rgba(plots.CASE_COLORS.get(cases[start], "#eee"), 0.5))
                start = k
        return verts, colors

    def show(self, y: float | None) -> bytes:
        """The marker at travel ``y`` (none for ``None``) and the PNG."""
        for m in self.markers:
            m.set_visible(y is not None)
            if y is not None:
                m.set_xdata([y, y])
        return self.blit.png()


class GraspExplorer:
    """Sliders for ``phi1, phi2, k1/k2, r, x_c, mu``, the object's shape and the travel ``y``
    of one grasp.

    The two pictures (the scene, and the traces against travel with a marker at the travel on
    display) are matplotlib figures built once: a move of a control updates their artists in
    place and renders each picture once. A parameter change re-simulates and redraws both; a
    travel move redraws only what moves with the travel (the finger, the object, the forces,
    the label and the travel marker) over the stored rest of the picture.

    Parameters
    ----------
    phi1, phi2 : float
        Initial rest angles (degrees).
    k_ratio : float
        Initial stiffness ratio ``k1 / k2``.
    r, x_c : float
        Initial object size and offset (units of ``l``): the circle's radius, or the
        half-width ``a`` of an ellipse or superellipse (see :func:`explorer_object`).
    mu : float
        Initial friction coefficient.
    shape : {'circle', 'ellipse', 'superellipse'}
        Initial object (the shape selector).
    aspect : float
        Initial aspect ``b / a`` of the ellipse and superellipse (1/3 to 3; the slider is
        shown only for those).
    n : float
        Initial superellipse exponent (2 to 8; shown only for the superellipse).
    options : Options, optional
        Modelling choices passed to :func:`grasplib.simulate`.
    traces : bool
        Show deflections and forces against travel next to the scene (curves redrawn once
        per simulation; the travel marker on every travel move).
    dpi : int
        Resolution of the drawn picture.

    Attributes
    ----------
    grasp : Grasp
        The current simulation.
    index : int
        The history row on display.
    n_simulations : int
        How many times :func:`grasplib.simulate` has been called (one per parameter change).
    sliders : dict
        The parameter controls by name: the sliders, ``'shape'`` (a dropdown), ``'aspect'``,
        ``'n'`` and ``'y'`` for the travel. :meth:`set` accepts the same names.
    image, trace_image : ipywidgets.Image
        The scene and the traces (PNG).
    figure, trace_figure : matplotlib.figure.Figure
        The figures behind them (``trace_figure`` is ``None`` without traces).
    widget : ipywidgets.Widget
        The assembled explorer (displaying the object displays it).
    """

    def __init__(self, phi1: float = 25.0, phi2: float = 45.0, k_ratio: float = 0.1,
                 r: float = 0.5, x_c: float = 0.5, mu: float = 2.0, *,
                 shape: str = "circle", aspect: float = 0.5, n: float = 4.0,
                 options: Options | None = None, traces: bool = True, dpi: int = 80) -> None:
        import ipywidgets as w

        self.options = options or Options()
        self.traces = traces
        self.dpi = dpi
        self.n_simulations = 0
        self.index = 0
        self._busy = False
        self._inputs = None
        self._scene = _SceneFigure(dpi)
        self._trace_view = _TraceFigure(dpi) if traces else None
        lay = w.Layout(width="98%")
        style = {"description_width": "70px"}

        def fs(desc, value, lo, hi, step, fmt=".2f"):
            return w.FloatSlider(value=value, min=lo, max=hi, step=step, description=desc,
                                 continuous_update=False, readout_format=fmt, layout=lay,
                                 style=style)

        self.sliders: dict[str, Any] = {
            "phi1": fs("φ1 (deg)", phi1, 0, 90, 1, ".0f"),
            "phi2": fs("φ2 (deg)", phi2, 0, 90, 1, ".0f"),
            "k_ratio": w.FloatLogSlider(value=k_ratio, base=10, min=-2, max=2, step=0.1,
                                        description="k1/k2", continuous_update=False,
                                        readout_format=".3g", layout=lay, style=style),
            "r": fs("r / l", r, 0.05, 1.5, 0.01),
            "x_c": fs("x_c / l", x_c, 0.0, 2.5, 0.01),
            "mu": fs("μ", mu, 0.0, 3.0, 0.05),
            "shape": w.Dropdown(options=list(SHAPES), value=shape, description="object",
                                layout=lay, style=style),
            "aspect": w.FloatLogSlider(value=aspect, base=10, min=math.log10(ASPECT_RANGE[0]),
                                       max=math.log10(ASPECT_RANGE[1]),
                                       step=math.log10(ASPECT_RANGE[1]) / 50,
                                       description="b / a", continuous_update=False,
                                       readout_format=".2f", layout=w.Layout(width="98%"),
                                       style=style),
            "n": fs("n", n, *EXPONENT_RANGE, 0.1, ".1f"),
            "y": w.FloatSlider(value=0.0, min=0.0, max=1.0, step=0.001, description="travel y",
                               continuous_update=True, readout_format=".3f", layout=lay,
                               style=style),
        }
        self.image = w.Image(format="png", layout=w.Layout(width="49%"))
        self.trace_image = w.Image(format="png", layout=w.Layout(width="49%"))
        self.status = w.HTML()
        self.sliders["n"].layout = w.Layout(width="98%")  # its own layout: hidden alone
        for name, s in self.sliders.items():
            s.observe(self._on_travel if name == "y" else self._on_param, names="value")
        self.sliders["shape"].observe(lambda change: self._show_shape_controls(),
                                      names="value")
        self._show_shape_controls()
        left = w.VBox([self.sliders[k] for k in ("phi1", "phi2", "k_ratio", "mu")],
                      layout=w.Layout(width="50%"))
        right = w.VBox([self.sliders[k] for k in ("r", "x_c", "shape", "aspect", "n")],
                       layout=w.Layout(width="50%"))
        pictures = [self.image, self.trace_image] if traces else [self.image]
        self.widget = w.VBox([w.HBox([left, right]), self.sliders["y"], self.status,
                              w.HBox(pictures)])
        self._simulate()

    # -- state --------------------------------------------------------------------------
    @property
    def finger(self) -> Finger:
        """The finger described by the current slider values."""
        s = self.sliders
        return Finger(s["phi1"].value, s["phi2"].value, s["k_ratio"].value, s["mu"].value)

    @property
    def object(self) -> float | Shape:
        """The object described by the current controls (see :func:`explorer_object`)."""
        s = self.sliders
        return explorer_object(s["shape"].value, s["r"].value, s["aspect"].value,
                               s["n"].value)

    @property
    def figure(self) -> Figure:
        """The scene's figure (drawn into :attr:`image`)."""
        return self._scene.figure

    @property
    def trace_figure(self) -> Figure | None:
        """The traces' figure (drawn into :attr:`trace_image`), ``None`` without traces."""
        return self._trace_view.figure if self._trace_view is not None else None

    def _show_shape_controls(self) -> None:
        """Show and enable the aspect and exponent sliders only where they apply."""
        shape = self.sliders["shape"].value
        for name, used in (("aspect", shape != "circle"), ("n", shape == "superellipse")):
            slider = self.sliders[name]
            slider.disabled = not used
            slider.layout.display = None if used else "none"

    def set(self, **values: Any) -> None:
        """Set several controls at once (one simulation), e.g. ``set(phi1=40, x_c=0.7)`` or
        ``set(shape="ellipse", aspect=0.5)``."""
        self._busy = True
        try:
            for k, v in values.items():
                self.sliders[k].value = v
        finally:
            self._busy = False
        if set(values) - {"y"}:
            self._simulate()
        else:
            self._on_travel(None)

    def _simulate(self) -> None:
        s = self.sliders
        shape = s["shape"].value
        inputs = tuple(s[k].value for k in ("phi1", "phi2", "k_ratio", "mu", "r", "x_c",
                                             "shape"))
        inputs += (s["aspect"].value if shape != "circle" else None,
                   s["n"].value if shape == "superellipse" else None)
        if inputs == self._inputs:  # e.g. the aspect of a circle: the same grasp
            return
        self.grasp = simulate(self.finger, self.object, s["x_c"].value, self.options)
        self._inputs = inputs
        self.n_simulations += 1
        h = self.grasp.history
        y_end = float(h.y[-1]) if len(h) else 0.0
        self._busy = True
        try:
            s["y"].max = max(y_end, 1e-3)
            s["y"].value = y_end
        finally:
            self._busy = False
        self.index = len(h) - 1
        self._scene.load(self.grasp)
        if self._trace_view is not None:
            self._trace_view.load(self.grasp)
        self._redraw()
        g = self.grasp
        what = "" if not isinstance(g.r, Shape) else (
            f"{plots.object_label(g.r, g.finger.length, tex=False)}: ")
        self.status.value = (
            f"{what}<b>{plots.OUTCOME_LABELS.get(g.outcome, g.outcome)}</b> &nbsp; first contact: "
            f"{g.first_contact}; peak force f<sub>R</sub> l/k<sub>T</sub> = {g.max_force:.3g}; "
            f"{len(h)} recorded states"
        )

    def _on_param(self, change) -> None:
        if not self._busy:
            self._simulate()

    def _on_travel(self, change) -> None:
        if self._busy:
            return
        h = self.grasp.history
        if len(h) == 0:
            return
        y = self.sliders["y"].value
        index = int(np.clip(np.searchsorted(h.y, y + 1e-12, side="right") - 1, 0, len(h) - 1))
        if index != self.index:  # within one recorded step the picture stays as it is
            self.index = index
            self._redraw()

    def _redraw(self) -> None:
        """Draw the state :attr:`index` into the pictures: the scene always, the traces
        (their travel marker) where traces are shown."""
        h = self.grasp.history
        self.image.value = self._scene.show(self.index)
        if self._trace_view is not None:
            y = float(h.y[self.index]) if len(h) else None
            self.trace_image.value = self._trace_view.show(y)

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self.widget)


def grasp_explorer(**kwargs: Any) -> GraspExplorer:
    """Build a :class:`GraspExplorer` (keyword arguments as its constructor); display it by
    leaving it as the last expression of a notebook cell."""
    return GraspExplorer(**kwargs)


class KinematicsExplorer:
    """Sliders for the rest angles and the deflections of one finger.

    Draws the rest finger (dashed), the deflected finger, the bounding box at rest, and the tip
    position computed by the forward kinematics; the status line repeats the deflections
    recovered from the tip by the inverse kinematics (elbow branch).
    """

    def __init__(self, phi1: float = 25.0, phi2: float = 45.0, theta1: float = -10.0,
                 theta2: float = 20.0, dpi: int = 80) -> None:
        import ipywidgets as w

        self.dpi = dpi
        lay = w.Layout(width="98%")

        def fs(desc, value, lo, hi):
            return w.FloatSlider(value=value, min=lo, max=hi, step=1, description=desc,
                                 readout_format=".0f", layout=lay)

        self.sliders = {
            "phi1": fs("φ1 (deg)", phi1, 0, 90),
            "phi2": fs("φ2 (deg)", phi2, 0, 90),
            "theta1": fs("θ1 (deg)", theta1, -90, 90),
            "theta2": fs("θ2 (deg)", theta2, -90, 90),
        }
        self.image = w.Image(format="png")
        self.status = w.HTML()
        for s in self.sliders.values():
            s.observe(lambda change: self._redraw(), names="value")
        self.widget = w.VBox([*self.sliders.values(), self.status, self.image])
        self._redraw()

    def _redraw(self) -> None:
        v = {k: s.value for k, s in self.sliders.items()}
        f = Finger(v["phi1"], v["phi2"])
        fig = Figure(figsize=(4.6, 3.6))
        ax = fig.add_subplot(1, 1, 1)
        plots.draw_scene(ax, f)
        ax.add_patch(Rectangle((0, 0), f.x_box, f.y_box, fc="none", ec=plots.COLORS["box"],
                               ls=":", lw=1))
        q1 = math.radians(v["phi1"] + v["theta1"])
        q2 = q1 + math.radians(v["phi2"] + v["theta2"])
        pts = plots.draw_finger(ax, q1, q2)
        ax.plot([pts[2, 0]], [pts[2, 1]], "o", color="k", ms=4)
        ax.set_xlim(-2.1, 2.1)
        ax.set_ylim(-2.1, 2.1)
        fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.99)
        self.image.value = _render(fig, self.dpi)
        th1, th2, ok = f.inverse_tip(pts[2, 0], pts[2, 1])
        self.status.value = (
            f"tip ({pts[2, 0]:.3f}, {pts[2, 1]:.3f}) l; rest box x_box = {f.x_box:.3f}, "
            f"y_box = {f.y_box:.3f}; inverse kinematics gives θ1 = {float(th1):.2f}°, "
            f"θ2 = {float(th2):.2f}°" + ("" if ok else " (out of reach)")
        )

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self.widget)


def kinematics_explorer(**kwargs: Any) -> KinematicsExplorer:
    """Build a :class:`KinematicsExplorer` (keyword arguments as its constructor)."""
    return KinematicsExplorer(**kwargs)


class DesignExplorer:
    """Sliders for a grasping task and a button that re-optimises the gripper for it.

    The task (object radii and offsets in link lengths, friction) and the constraints (largest
    finger width, smallest reaction travel) are set with sliders; *Optimise* runs
    :func:`grasplib.design.optimise` (a few seconds to a minute, depending on ``points``) and
    draws the Pareto set and the optimum at rest. Nothing is computed until the button is
    pressed (or :meth:`run` is called).

    Parameters
    ----------
    radius, offset : (float, float)
        Initial ranges of ``r / l`` and ``x_c / l``.
    mu : float
        Initial friction coefficient.
    points : int
        Size of the Sobol point set of each search.
    run : bool
        Optimise once at construction.
    dpi : int
        Resolution of the picture.

    Attributes
    ----------
    result : DesignResult or None
        The last search.
    n_runs : int
        Searches run so far.
    """

    def __init__(self, radius: tuple[float, float] = (0.3, 0.9),
                 offset: tuple[float, float] = (0.0, 1.2), mu: float = 2.0, *,
                 points: int = 128, run: bool = False, dpi: int = 80) -> None:
        import ipywidgets as w

        self.dpi = dpi
        self.result = None
        self.n_runs = 0
        lay = w.Layout(width="98%")
        style = {"description_width": "90px"}

        def rng(desc, value, lo, hi):
            return w.FloatRangeSlider(value=value, min=lo, max=hi, step=0.05, description=desc,
                                      continuous_update=False, readout_format=".2f",
                                      layout=lay, style=style)

        def fs(desc, value, lo, hi, step):
            return w.FloatSlider(value=value, min=lo, max=hi, step=step, description=desc,
                                 continuous_update=False, readout_format=".2f", layout=lay,
                                 style=style)

        self.sliders: dict[str, Any] = {
            "radius": rng("r / l", radius, 0.05, 1.5),
            "offset": rng("x_c / l", offset, 0.0, 2.0),
            "mu": fs("μ", mu, 0.0, 3.0, 0.05),
            "max_width": fs("width ≤ (l)", 2.0, 0.5, 2.0, 0.05),
            "min_travel": fs("travel ≥ (l)", 0.25, 0.0, 0.6, 0.05),
            "points": w.Dropdown(options=[32, 64, 128, 256, 512], value=points,
                                 description="points", layout=w.Layout(width="200px"),
                                 style=style),
        }
        self.button = w.Button(description="Optimise", button_style="primary")
        self.button.on_click(lambda _b: self.run())
        self.status = w.HTML("Set the task and press <b>Optimise</b>.")
        self.image = w.Image(format="png", layout=w.Layout(width="98%"))
        self.widget = w.VBox([*self.sliders.values(), w.HBox([self.button]), self.status,
                              self.image])
        if run:
            self.run()

    def task(self):
        """The :class:`grasplib.design.Task` of the current slider values."""
        from .design import Task

        s = self.sliders
        return Task(radius=tuple(s["radius"].value), offset=tuple(s["offset"].value),
                    mu=s["mu"].value)

    def run(self):
        """Optimise for the current task and redraw; returns the result."""
        from . import studyplots
        from .design import optimise

        s = self.sliders
        self.status.value = "optimising ..."
        width = s["max_width"].value
        res = optimise(self.task(), max_width=None if width >= 2.0 else width,
                       min_travel=s["min_travel"].value, points=int(s["points"].value),
                       progress=lambda line: setattr(self.status, "value", line))
        self.result = res
        self.n_runs += 1
        fig = Figure(figsize=(7.2, 3.4), layout="constrained")
        studyplots.draw_design_summary(fig, res)
        self.image.value = _render(fig, self.dpi)
        self.status.value = "<br>".join(_html_escape(line) for line in
                                        res.summary().splitlines())
        return res

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self.widget)


def _html_escape(text: str) -> str:
    import html

    return html.escape(text)


def design_explorer(**kwargs: Any) -> DesignExplorer:
    """Build a :class:`DesignExplorer` (keyword arguments as its constructor)."""
    return DesignExplorer(**kwargs)
