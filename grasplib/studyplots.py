"""Figures of the design-study chapters (Figs 5-13 of the paper): drawing only.

Everything here draws results computed elsewhere (:mod:`grasplib.studies`,
:class:`grasplib.Sweep`) and never changes them. The style follows :mod:`grasplib.plots` (its
colours, unit links, 100 dpi and fonts of at least 9 pt at a width of at most 7.5 in).

Contents
--------
* :func:`plot_panels` -- a 3 x 3 grid of contour maps over ``(phi1, phi2)`` or
  ``(phi1, y_box / x_box)``, one per stiffness ratio and object size;
* :func:`plot_value_grid` -- a coarse grid of values drawn as annotated cells (Figs 9, 10);
* :func:`plot_matrix` -- a labelled matrix of values (model variants against cases);
* :func:`plot_configurations` -- drawings of rest configurations (Figs 11-13);
* :func:`overlay_experiment` -- a reader's measurements (:func:`grasplib.studies.load_experiment`)
  drawn over the simulation;
* :func:`plot_design_front`, :func:`plot_design_fingers`, :func:`plot_design_variants` -- the
  gripper optimiser's results (:mod:`grasplib.design`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from .geometry import Finger
from .plots import COLORS
from .studies import Experiment
from .sweep import Sweep

__all__ = [
    "MARK_STYLE",
    "panel_levels",
    "plot_panels",
    "plot_value_grid",
    "plot_matrix",
    "draw_configuration",
    "plot_configurations",
    "overlay_experiment",
    "DESIGN_MARKS",
    "plot_design_front",
    "plot_design_fingers",
    "plot_design_variants",
    "draw_design_summary",
    "plot_family_ranges",
    "plot_shape_maps",
]

#: Marker style of the optimum configurations drawn on the maps.
MARK_STYLE = {"marker": "o", "ms": 7, "mfc": "white", "mec": "k", "mew": 1.5, "ls": "none"}


# --------------------------------------------------------------------------- maps


def panel_levels(step: float, top: float) -> np.ndarray:
    """Contour levels ``0, step, 2 step, ... top`` (inclusive)."""
    return np.round(np.arange(0.0, top + 0.5 * step, step), 10)


def _second_axis(sweep: Sweep) -> tuple[str, str]:
    if "phi2" in sweep.axes:
        return "phi2", r"$\varphi_2$ (deg)"
    return "aspect", r"$y_{box}/x_{box}$"


def plot_panels(sweep: Sweep, values: np.ndarray | str, levels: Sequence[float], *,
                label: str, cmap: str = "viridis", extend: str = "neither",
                marks: Mapping[str, tuple[float, float]] | None = None,
                mark_panel: tuple[float, float] | None = None,
                mark_offsets: Mapping[str, tuple[float, float]] | None = None,
                log: bool = False, dots: np.ndarray | None = None,
                figsize: tuple[float, float] = (7.4, 7.0)) -> Figure:
    """3 x 3 filled contour maps of one measure: rows = object radius, columns = ``k1/k2``.

    The stiffness ratio is written above each column and the object size at the left of
    each row (instead of a title on every panel), so that the panels can be large.

    Parameters
    ----------
    sweep : Sweep
        A length or width sweep (axes ``k_ratio, r, phi1`` and ``phi2`` or ``aspect``).
    values : ndarray or str
        Array over ``(k_ratio, r, phi1, second)`` or the name of a sweep measure.
    levels : sequence of float
        Contour levels (shared by all panels, one colour bar).
    label : str
        Colour-bar label.
    cmap : str
        Colour map.
    extend : {'neither', 'max', 'min', 'both'}
        Colour-bar extension for values outside ``levels``.
    marks : mapping of str to (float, float), optional
        Points ``(phi1, second)`` to mark and label (e.g. the optimum configurations).
    mark_panel : (k_ratio, r), optional
        The panel that carries the marks (default: every panel).
    mark_offsets : mapping of str to (float, float), optional
        Offset of a mark's label in points (default ``(5, 4)``: above right), to separate
        labels of nearby marks.
    log : bool
        Logarithmic colour scale (``levels`` then spaced in the logarithm, all positive);
        values below and above the levels take the end colours (``extend``).
    dots : ndarray of bool, optional
        Cells to mark with a small blue dot, over ``(k_ratio, r, phi1, second)`` (e.g. the
        configurations whose mean force is set by a stuck tip).
    figsize : (float, float)
        Figure size in inches.

    Returns
    -------
    Figure
    """
    z = sweep[values] if isinstance(values, str) else np.asarray(values, dtype=float)
    second, ylabel = _second_axis(sweep)
    ks, rs = sweep.axes["k_ratio"], sweep.axes["r"]
    x, y = sweep.axes["phi1"], sweep.axes[second]
    unit = "l" if second == "phi2" else r"x_{box}"
    fig, axes = plt.subplots(len(rs), len(ks), figsize=figsize, sharex=True, sharey=True,
                             constrained_layout=True, squeeze=False)
    offsets = dict(mark_offsets or {})
    norm = LogNorm(vmin=levels[0], vmax=levels[-1]) if log else None
    cs = None
    for i, r in enumerate(rs):
        for j, k in enumerate(ks):
            ax = axes[i, j]
            zz = z[j, i]
            if log:  # keep the cells at or below the scale visible in the lowest colour
                zz = np.where(np.isfinite(zz), np.maximum(zz, levels[0]), np.nan)
            zz = np.ma.masked_invalid(zz)
            cs = ax.contourf(x, y, zz.T, levels=levels, cmap=cmap, extend=extend, norm=norm)
            ax.contour(x, y, zz.T, levels=levels, colors="k", linewidths=0.3, alpha=0.5,
                       norm=norm)
            if dots is not None:
                di = np.argwhere(dots[j, i])
                ax.plot(np.asarray(x)[di[:, 0]], np.asarray(y)[di[:, 1]], "o", ms=2.5,
                        mfc="#2e86c1", mec="white", mew=0.4, ls="none")
            if i == 0:
                ax.set_title(f"$k_1/k_2$ = {k:g}", fontsize=10)
            if i == len(rs) - 1:
                ax.set_xlabel(r"$\varphi_1$ (deg)", fontsize=10)
            if j == 0:
                ax.set_ylabel(f"$r/{unit}$ = {r:g}\n" + ylabel, fontsize=10)
            ax.tick_params(labelsize=9)
            on = mark_panel is None or (np.isclose(k, mark_panel[0])
                                        and np.isclose(r, mark_panel[1]))
            if marks and on:
                for name, (mx, my) in marks.items():
                    ax.plot([mx], [my], **MARK_STYLE)
                    ax.annotate(name, (mx, my), xytext=offsets.get(name, (5, 4)),
                                textcoords="offset points", fontsize=10, fontweight="bold",
                                color="k", bbox={"boxstyle": "round,pad=0.1", "fc": "white",
                                                 "ec": "none", "alpha": 0.75})
    if second == "phi2":
        for ax in axes.flat:
            ax.set_xticks(np.arange(0, 91, 30))
            ax.set_yticks(np.arange(0, 91, 30))
    cb = fig.colorbar(cs, ax=axes, shrink=0.6, pad=0.02)
    if log:  # decades, written plainly
        ticks = 10.0 ** np.arange(np.ceil(np.log10(levels[0])),
                                  np.floor(np.log10(levels[-1])) + 1)
        cb.set_ticks(ticks, labels=[f"{t:g}" for t in ticks])
        cb.minorticks_off()
    cb.set_label(label, fontsize=10)
    cb.ax.tick_params(labelsize=9)
    return fig


def plot_value_grid(ax: Axes, x: Sequence[float], y: Sequence[float], z: np.ndarray, *,
                    vmin: float, vmax: float, cmap: str = "viridis", fmt: str | None = "{:.2f}",
                    xlabel: str = r"$\varphi_1$ (deg)", ylabel: str = r"$\varphi_2$ (deg)",
                    highlight: Sequence[tuple[float, float]] = (), fontsize: float = 9):
    """A coarse grid of values (``z[i, j]`` at ``x[i], y[j]``) as coloured, annotated cells.

    ``fmt`` formats the annotation of each cell (None: no annotations), at ``fontsize``
    points; give each cell at least 0.4 in of width for 9-pt numbers of four characters.
    ``highlight`` lists cells ``(x, y)`` to outline. Returns the ``QuadMesh`` (for a colour
    bar). NaN cells are left blank.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    z = np.asarray(z, dtype=float)
    dxs, dys = np.diff(x).mean() if len(x) > 1 else 1.0, np.diff(y).mean() if len(y) > 1 else 1.0
    xe = np.concatenate([x - dxs / 2, [x[-1] + dxs / 2]])
    ye = np.concatenate([y - dys / 2, [y[-1] + dys / 2]])
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(z).T, cmap=cmap, vmin=vmin, vmax=vmax)
    norm = mesh.norm
    cm = plt.get_cmap(cmap)
    for i, xi in enumerate(x):
        for j, yj in enumerate(y):
            v = z[i, j]
            if fmt is None or not np.isfinite(v):
                continue
            lum = np.dot(cm(norm(v))[:3], (0.299, 0.587, 0.114))
            ax.text(xi, yj, fmt.format(v), ha="center", va="center", fontsize=fontsize,
                    color="k" if lum > 0.5 else "w")
    for hx, hy in highlight:
        ax.add_patch(Rectangle((hx - dxs / 2, hy - dys / 2), dxs, dys, fc="none", ec="#c0392b",
                               lw=2, zorder=5))
    ax.set_xticks(x)
    ax.set_yticks(y)
    ax.tick_params(labelsize=9)
    ax.set_xlabel(xlabel, fontsize=10)
    ax.set_ylabel(ylabel, fontsize=10)
    ax.set_aspect("auto")
    return mesh


def plot_matrix(ax: Axes, values: np.ndarray, colour: np.ndarray, rows: Sequence[str],
                cols: Sequence[str], *, vmin: float, vmax: float, cmap: str = "RdBu",
                fmt: str = "{:.2f}", fontsize: float = 9):
    """A labelled matrix: cell text from ``values``, cell colour from ``colour`` (same shape).

    Used to show how a quantity changes across model variants (rows) and cases (columns), e.g.
    the grasp range annotated and its change from the default reading as the colour. Column
    labels may contain line breaks (they are not rotated). Keep about 0.45 in per column
    for 9-pt numbers. Returns the image (for a colour bar).
    """
    values = np.asarray(values, dtype=float)
    colour = np.asarray(colour, dtype=float)
    im = ax.imshow(np.ma.masked_invalid(colour), cmap=cmap, vmin=vmin, vmax=vmax,
                   aspect="auto")
    cm = plt.get_cmap(cmap)
    for i in range(values.shape[0]):
        for j in range(values.shape[1]):
            v, c = values[i, j], colour[i, j]
            if not np.isfinite(v):
                continue
            lum = (np.dot(cm(im.norm(c))[:3], (0.299, 0.587, 0.114)) if np.isfinite(c)
                   else 1.0)
            ax.text(j, i, fmt.format(v), ha="center", va="center", fontsize=fontsize,
                    color="k" if lum > 0.5 else "w")
    ax.set_xticks(range(len(cols)), cols, fontsize=9)
    ax.set_yticks(range(len(rows)), rows, fontsize=9)
    ax.xaxis.tick_top()
    ax.set_xticks(np.arange(len(cols) + 1) - 0.5, minor=True)
    ax.set_yticks(np.arange(len(rows) + 1) - 0.5, minor=True)
    ax.grid(which="minor", color="white", lw=1)
    ax.tick_params(which="minor", length=0)
    ax.tick_params(length=0)
    return im


# --------------------------------------------------------------------------- drawings


def draw_configuration(ax: Axes, phi1: float, phi2: float, *, scale: float = 1.0,
                       color: str | None = None, box: bool = True, label: str | None = None,
                       objects: Sequence[float] = ()) -> None:
    """Draw both fingers of a grasper at rest (links of length ``scale``) and its bounding box.

    ``objects`` lists radii (same unit) of circles drawn just above the grasper on its
    centreline, for a sense of scale.
    """
    color = color or COLORS["link"]
    p1, p2 = math.radians(phi1), math.radians(phi1 + phi2)
    j = scale * np.array([math.cos(p1), math.sin(p1)])
    t = j + scale * np.array([math.cos(p2), math.sin(p2)])
    pts = np.array([[0.0, 0.0], j, t])
    for sgn in (1.0, -1.0):
        ax.plot(sgn * pts[:, 0], pts[:, 1], "-", color=color if sgn > 0 else COLORS["rest"],
                lw=3.5, solid_capstyle="round", zorder=3)
        ax.plot(sgn * pts[:2, 0], pts[:2, 1], "o", ms=6, mfc="white",
                mec=color if sgn > 0 else COLORS["rest"], mew=1.4, zorder=4)
    if box:
        ax.add_patch(Rectangle((0, 0), t[0], t[1], fc="none", ec=COLORS["box"], ls=":", lw=1))
    for r in objects:
        ax.add_patch(plt.Circle((0.0, max(t[1], j[1], 0.0) + r + 0.05 * scale), r,
                                fc=COLORS["object"], ec=COLORS["object_edge"], alpha=0.35,
                                lw=1, zorder=1))
    ax.axhline(0.0, color=COLORS["robot"], lw=1.0, zorder=1)
    ax.axvline(0.0, color=COLORS["robot"], lw=0.6, ls=":", zorder=1)
    if label:
        ax.set_title(label, fontsize=10)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)


def _frame_panels(axes, n: int, extent) -> None:
    """Hide the panels after the first ``n`` and give every panel the limits of ``extent``
    (half-width, height) of the drawings, with a small margin."""
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
        ax.set_xlim(-extent[0] - 0.1, extent[0] + 0.1)
        ax.set_ylim(-0.15, extent[1] + 0.1)


def plot_configurations(configs: Mapping[str, tuple[float, float]], *, normalise: str = "l",
                        ncols: int | None = None, objects: Sequence[float] = (),
                        panel_size: float = 2.6) -> Figure:
    """Rest drawings of several configurations on common axes limits.

    ``normalise='l'`` draws every grasper with unit links; ``'x_box'`` scales each one to unit
    half-width (the links then differ in length). Each title gives the rest angles and the
    bounding box in the chosen unit; ``objects`` are radii in that unit.
    """
    if normalise not in ("l", "x_box"):
        raise ValueError(f"normalise must be 'l' or 'x_box', got {normalise!r}")
    n = len(configs)
    ncols = ncols or n
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(panel_size * ncols, panel_size * nrows),
                             constrained_layout=True, squeeze=False)
    unit = "l" if normalise == "l" else "x_{box}"
    extent = [0.0, 0.0]
    for ax, (name, (p1, p2)) in zip(axes.flat, configs.items(), strict=False):
        f = Finger(p1, p2)
        s = 1.0 if normalise == "l" else 1.0 / f.x_box
        draw_configuration(ax, p1, p2, scale=s, objects=objects,
                           label=f"{name}: ({p1:g}°, {p2:.4g}°)\n"
                                 f"$x_{{box}}, y_{{box}}$ = {s * f.x_box:.2f}, "
                                 f"{s * f.y_box:.2f} ${unit}$")
        top = max(s * f.y_box, s * math.sin(math.radians(p1)), 0.0)
        if objects:
            top += 2 * max(objects) + 0.05 * s
        extent[0] = max(extent[0], s * max(f.x_box, math.cos(math.radians(p1))))
        extent[1] = max(extent[1], top)
    _frame_panels(axes, n, extent)
    return fig


# --------------------------------------------------------------------------- experiment


def overlay_experiment(ax: Axes, exp: Experiment, measure: str = "x_c_max", *,
                       fmt: str = "{:.2f}") -> int:
    """Draw measured values over a simulation map as labelled diamonds; returns how many.

    ``measure`` is ``'x_c_max'`` (``(x_c)_max / l``) or ``'force'`` (``f_R l / k_T``). Select
    the rows of one panel first with :meth:`Experiment.select`.
    """
    values = exp.x_c_max_over_l if measure == "x_c_max" else exp.force_norm
    for x, y, v in zip(exp.phi1, exp.phi2, values, strict=True):
        ax.plot([x], [y], "D", ms=6, mfc="#c0392b", mec="white", mew=1.0, zorder=6)
        if math.isfinite(v):
            ax.annotate(fmt.format(v), (x, y), xytext=(0, -9), textcoords="offset points",
                        ha="center", fontsize=9, color="#c0392b", zorder=6)
    return len(exp)



# --------------------------------------------------------------------------- design optimiser

#: How the optimiser's figures mark the designs (optimum, paper's A, best 5-degree grid cell).
DESIGN_MARKS = {
    "optimum": {"marker": "*", "ms": 14, "mfc": "#c0392b", "mec": "k", "mew": 0.8},
    "A": {"marker": "o", "ms": 8, "mfc": "white", "mec": "k", "mew": 1.5},
    "grid": {"marker": "s", "ms": 7, "mfc": "#f4d03f", "mec": "k", "mew": 1.0},
}
_DESIGN_NAMES = {"optimum": "optimum", "A": "paper's A", "grid": "best 5° cell"}


def plot_design_front(res, ax: Axes | None = None, *, legend: bool = True,
                      window: float | None = None) -> Axes:
    """Success rate against mean force of every feasible design a search evaluated, its Pareto
    set (the staircase), the optimum, design A and the best grid cell, all on the search's
    points (the optimum was chosen on the re-score sample: its rate there, with its interval,
    is ``res.success_rate`` and ``res.success_ci``).

    ``res`` is a :class:`grasplib.design.DesignResult`; forces as ``f_R l / k_T``. ``window``
    (percentage points) shows only the designs within that much of the best success rate.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 3.8), constrained_layout=True)
    a = res.evaluated
    f = a["feasible"] & np.isfinite(a["mean_force"]) & (a["success_rate"] > 0)
    if window is not None and f.any():
        top = 100 * a["success_rate"][f].max()
        f &= 100 * a["success_rate"] >= top - window
        ax.set_xlim(max(top - window, 0.0) - 0.5, top + 0.02 * window + 0.5)
    ax.plot(100 * a["success_rate"][f], a["mean_force"][f], ".", color=COLORS["rest"], ms=4,
            label="designs evaluated", zorder=1)
    if res.pareto:
        sr = 100 * np.array([p.success_rate for p in res.pareto])
        mf = np.array([p.mean_force for p in res.pareto])
        ax.step(sr, mf, where="post", color=COLORS["link"], lw=1.6, zorder=2)
        ax.plot(sr, mf, "o", color=COLORS["link"], ms=4, label="Pareto set", zorder=3)
    marks = [("optimum", res.best)] + [(k, v) for k, v in res.baseline.items()]
    for key, d in marks:
        if d is None:
            continue
        # on the search's points, as the cloud (the re-scored rates are in the result)
        hit = ((a["phi1"] == d.phi1) & (a["phi2"] == d.phi2) & (a["k_ratio"] == d.k_ratio))
        if not hit.any() or not np.isfinite(a["mean_force"][hit][0]):
            continue
        name = _DESIGN_NAMES.get(key, key) + ("" if d.feasible else " (infeasible)")
        ax.plot(100 * a["success_rate"][hit][0], a["mean_force"][hit][0], ls="none",
                label=name, zorder=5, **DESIGN_MARKS.get(key, DESIGN_MARKS["A"]))
    ax.set_xlabel("grasps that succeed (% of the task)")
    ax.set_ylabel(r"mean peak force $f_R\,l/k_T$")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.grid(True, alpha=0.3)
    if legend:
        ax.legend(loc="upper left", fontsize=9, framealpha=0.9)
    return ax


def _design_title(label: str, d, res) -> str:
    text = (f"{label}: ({d.phi1:.3g}°, {d.phi2:.3g}°), $k_1/k_2$ = {d.k_ratio:.2g}\n"
            f"success {100 * d.success_rate:.1f} %")
    if np.isfinite(d.ci_low) and d.ci_high > d.ci_low:
        text += f" ±{50 * (d.ci_high - d.ci_low):.1f}"
    ph = res.physical(d)
    if ph:
        text += f", {ph['width_mm']:.0f} mm wide"
    elif not d.feasible:
        text += " (infeasible)"
    return text


def plot_design_fingers(res, *, objects: Sequence[float] = (), panel_size: float = 2.45,
                        ncols: int = 3) -> Figure:
    """The optimum drawn at rest beside the paper's A and the best cell of the 5-degree grid
    (unit links, common limits). ``objects`` are radii in ``l`` drawn above for scale."""
    designs = [("optimum", res.best)] + list(res.baseline.items())
    designs = [(k, d) for k, d in designs if d is not None]
    return _fingers_figure([(_design_title(_DESIGN_NAMES.get(k, k), d, res), d)
                            for k, d in designs], objects=objects, panel_size=panel_size,
                           ncols=ncols)


def _fingers_figure(items, *, objects: Sequence[float], panel_size: float,
                    ncols: int) -> Figure:
    n = len(items)
    ncols = max(min(ncols, n), 1)
    nrows = math.ceil(n / ncols)
    extent = [0.3, 0.3]
    for _, d in items:
        extent[0] = max(extent[0], d.width)
        extent[1] = max(extent[1], max(d.height, 0.0)
                        + (2 * max(objects) + 0.05 if objects else 0.0))
    # panels as tall as the drawings need (equal aspect), plus room for a 3-line title
    height = panel_size * (extent[1] + 0.25) / (2 * extent[0] + 0.2) + 0.6
    fig, axes = plt.subplots(nrows, ncols, figsize=(panel_size * ncols, height * nrows),
                             constrained_layout=True, squeeze=False)
    for ax, (title, d) in zip(axes.flat, items, strict=False):
        draw_configuration(ax, d.phi1, d.phi2, objects=objects)
        ax.set_title(title, fontsize=9)
    _frame_panels(axes, n, extent)
    return fig


def plot_design_variants(variants: Mapping[str, object], *, objects: Sequence[float] = (),
                         panel_size: float = 2.45, ncols: int = 3) -> Figure:
    """The optimum of each task variant drawn at rest (``variants``: label -> DesignResult)."""
    items = []
    for label, res in variants.items():
        d = res.best
        if d is None:
            continue
        # the optimum minus A on the validation's fresh points (paired)
        v = res.validation
        gain = (100 * v.difference["A"][0] if v is not None and "A" in v.difference
                else float("nan"))
        items.append((f"{label}\n({d.phi1:.3g}°, {d.phi2:.3g}°), $k_1/k_2$ = {d.k_ratio:.2g}"
                      f"\n{100 * d.success_rate:.0f} % (A {gain:+.0f} pts)", d))
    return _fingers_figure(items, objects=objects, panel_size=panel_size, ncols=ncols)


def draw_design_summary(fig: Figure, res, *, objects: Sequence[float] = ()) -> None:
    """Fill ``fig`` with the Pareto plot of a search (left; designs within 30 percentage points
    of the best) and its optimum at rest (right): the picture of the design explorers (live and
    precomputed)."""
    gs = fig.add_gridspec(1, 5)
    ax = fig.add_subplot(gs[0, :3])
    plot_design_front(res, ax, legend=True, window=30)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    ax2 = fig.add_subplot(gs[0, 3:])
    d = res.best
    if d is None:
        ax2.set_axis_off()
        ax2.text(0.5, 0.5, "no feasible design", ha="center", va="center",
                 transform=ax2.transAxes)
        return
    draw_configuration(ax2, d.phi1, d.phi2, objects=objects)
    ax2.set_title(_design_title("optimum", d, res), fontsize=9)
    top = max(d.height, 0.0) + (2 * max(objects) + 0.05 if objects else 0.0)
    ax2.set_xlim(-max(d.width, 0.3) - 0.1, max(d.width, 0.3) + 0.1)
    ax2.set_ylim(-0.15, max(top, 0.5) + 0.1)


# --------------------------------------------------------------------------- other objects


def plot_family_ranges(ax: Axes, values: Sequence[float], ranges: np.ndarray,
                       labels: Sequence[str], *, best: Sequence[float] | None = None,
                       xlabel: str, log: bool = False, highlight: str = "A") -> Axes:
    """Grasp range of several designs against a shape parameter (aspect or exponent).

    ``ranges`` has shape ``(designs, values)``; ``best`` (optional) is the best range found
    on each object, drawn dashed; the design ``highlight`` is drawn thicker.
    """
    for row, name in zip(ranges, labels, strict=True):
        thick = name == highlight
        ax.plot(values, row, marker="o", ms=4 if thick else 3, lw=2.4 if thick else 1.2,
                label=name, zorder=3 if thick else 2)
    if best is not None:
        ax.plot(values, best, "k--", lw=1.2, label="best on grid")
    if log:
        ax.set_xscale("log")
        ax.set_xticks(values, labels=[f"{v:.2g}" for v in values])
        ax.minorticks_off()
    ax.set_xlabel(xlabel, fontsize=10)
    ax.set_ylabel(r"$(x_c)_{max}/l$", fontsize=10)
    ax.tick_params(labelsize=9)
    ax.grid(alpha=0.3)
    return ax


def plot_shape_maps(maps: Sequence[tuple[str, np.ndarray, np.ndarray]], *,
                    marks: Mapping[str, tuple[float, float]] | None = None,
                    step: float = 0.05, panel_size: float = 2.4) -> Figure:
    """Grasp-range maps over ``(phi1, phi2)`` side by side (Fig. 5 style, one colour bar):
    ``maps`` holds ``(title, phi, grid)`` with ``grid[i, j]`` at ``(phi[i], phi[j])``."""
    top = max(float(np.nanmax(g)) for _, _, g in maps)
    levels = panel_levels(step, step * math.ceil(top / step))
    fig, axes = plt.subplots(1, len(maps), figsize=(panel_size * len(maps) + 0.9, panel_size),
                             sharex=True, sharey=True, constrained_layout=True, squeeze=False)
    cs = None
    for ax, (title, phi, grid) in zip(axes[0], maps, strict=True):
        zz = np.ma.masked_invalid(np.asarray(grid, dtype=float))
        cs = ax.contourf(phi, phi, zz.T, levels=levels, cmap="viridis")
        ax.contour(phi, phi, zz.T, levels=levels, colors="k", linewidths=0.3, alpha=0.5)
        for name, (mx, my) in (marks or {}).items():
            ax.plot([mx], [my], **MARK_STYLE)
            ax.annotate(name, (mx, my), xytext=(5, 4), textcoords="offset points",
                        fontsize=9, fontweight="bold")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(r"$\varphi_1$ (deg)", fontsize=10)
        ax.set_xticks(np.arange(0, 91, 30))
        ax.set_yticks(np.arange(0, 91, 30))
        ax.tick_params(labelsize=9)
    axes[0, 0].set_ylabel(r"$\varphi_2$ (deg)", fontsize=10)
    cb = fig.colorbar(cs, ax=axes, shrink=0.85, pad=0.02)
    cb.set_label(r"$(x_c)_{max}/l$", fontsize=10)
    cb.ax.tick_params(labelsize=9)
    return fig
