"""Interactive explorers for readers running the notebooks (ipywidgets).

The widgets need a live kernel: in the static HTML book they show nothing (the book uses the
precomputed animations of :mod:`grasplib.plots` there). ``ipywidgets`` is imported inside the
functions, so ``import grasplib`` (and this module) stays light.

Each explorer draws with matplotlib's Agg renderer into an ``ipywidgets.Image``, which works in
any Jupyter front end without extra extensions. :class:`GraspExplorer` simulates once per
change of a design or object parameter (one :func:`grasplib.simulate` call, 5-50 ms); moving
the travel slider only picks a recorded state of that simulation and redraws.
"""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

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


class GraspExplorer:
    """Sliders for ``phi1, phi2, k1/k2, r, x_c, mu``, the object's shape and the travel ``y``
    of one grasp.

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
        Show deflections and forces against travel next to the scene (redrawn once per
        simulation, not when only the travel changes).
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
        self._redraw_traces()
        self._redraw()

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
        self.index = int(np.clip(np.searchsorted(h.y, y + 1e-12, side="right") - 1,
                                 0, len(h) - 1))
        self._redraw()

    def _redraw(self) -> None:
        """Redraw the scene (every travel change) and the status line."""
        g = self.grasp
        h = g.history
        fig = Figure(figsize=(4.2, 3.6))
        ax = fig.add_subplot(1, 1, 1)
        fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.99)
        if len(h) == 0:
            plots.draw_scene(ax, g.finger)
            ln = g.finger.length
            obj = g.r / ln if not isinstance(g.r, Shape) else g.r.scaled(1.0 / ln)
            x_n = g.x_c / ln
            y_top = g.finger.y_box / ln + plots.object_extents(obj)[1]
            plots.draw_object(ax, x_n, y_top, obj)
            lim = plots.scene_limits(g.finger, g.r, g.x_c, [y_top])
            ax.set_xlim(*lim[0])
            ax.set_ylim(*lim[1])
        else:
            plots.draw_state(ax, g, self.index)
        self.image.value = _render(fig, self.dpi)
        what = "" if not isinstance(g.r, Shape) else (
            f"{plots.object_label(g.r, g.finger.length, tex=False)}: ")
        self.status.value = (
            f"{what}<b>{plots.OUTCOME_LABELS.get(g.outcome, g.outcome)}</b> &nbsp; first contact: "
            f"{g.first_contact}; peak force f<sub>R</sub> l/k<sub>T</sub> = {g.max_force:.3g}; "
            f"{len(h)} recorded states"
        )

    def _redraw_traces(self) -> None:
        """Redraw the traces against travel (once per simulation)."""
        g = self.grasp
        if not self.traces:
            return
        fig = Figure(figsize=(4.4, 3.6))
        axt = [fig.add_subplot(2, 1, 1)]
        axt.append(fig.add_subplot(2, 1, 2, sharex=axt[0]))
        fig.subplots_adjust(left=0.17, right=0.97, bottom=0.13, top=0.97, hspace=0.1)
        if len(g.history):
            plots.plot_traces(g, axt)
            axt[0].tick_params(labelbottom=False)
            axt[0].set_xlabel("")
        self.trace_image.value = _render(fig, self.dpi)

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
