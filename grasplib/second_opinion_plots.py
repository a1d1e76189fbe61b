"""Figures of the chapter "A second opinion": drawing only.

Draws what :mod:`grasplib.second_opinion` and :mod:`grasplib.engines` computed, in the style of
:mod:`grasplib.plots` (its colours, 100 dpi, fonts of at least 9 pt at a width of at most
7.5 in). The readings keep one colour each in every figure (:data:`READING_STYLE`).

What it draws:

* :func:`plot_trace_pair` -- deflections and contact forces of one grasp against the travel,
  grasplib and each engine overlaid;
* :func:`plot_example_traces` -- one row of :func:`plot_trace_pair` per example;
* :func:`plot_design_ranges` -- ``(x_c)_max`` per design cell, one marker per reading;
* :func:`plot_stuck_tip` -- a stuck tip's friction use and the tip's travel over the object.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from .plots import COLORS
from .second_opinion import DesignMeasures, friction_use

__all__ = ["READING_STYLE", "READING_LABELS", "plot_trace_pair", "plot_example_traces",
           "plot_design_ranges", "plot_stuck_tip"]

#: Colour, line width and marker of each reading (grasplib's two readings, the engines, and
#: MuJoCo with the first probe's mocap base).
READING_STYLE = {
    "grasplib": {"color": COLORS["link"], "lw": 3.2, "marker": "o"},
    "grasplib_continue": {"color": "#7f8c8d", "lw": 1.6, "marker": "s"},
    "pymunk": {"color": "#d35400", "lw": 1.6, "marker": "^"},
    "mujoco": {"color": "#16a085", "lw": 1.6, "marker": "v"},
    "mujoco_mocap": {"color": "#8e44ad", "lw": 1.4, "marker": "x"},
    "slide": {"color": "#b42318", "lw": 1.2, "marker": "+"},
}
#: How the readings are named in legends.
READING_LABELS = {"grasplib": "grasplib", "grasplib_continue": "grasplib, continue",
                  "pymunk": "pymunk", "mujoco": "MuJoCo", "mujoco_mocap": "MuJoCo, mocap base",
                  "slide": "sliding equilibrium"}


def _style(name: str) -> dict:
    st = READING_STYLE.get(name, {"color": "k", "lw": 1.2})
    return {"color": st["color"], "lw": st["lw"]}


def plot_trace_pair(axes: Sequence[Axes], traces: Mapping[str, object], *,
                    legend: bool = True, force_clip: float | None = 1.5) -> None:
    """Deflections (left axis) and contact forces (right axis) of one grasp against the travel.

    ``traces`` maps a reading (a key of :data:`READING_STYLE`) to its history (a
    :class:`grasplib.History` or an engine's trace). In the first axes ``theta1`` is solid and
    ``theta2`` dashed; in the second ``f_N`` solid and ``f_T`` dashed; a colour per reading.
    ``force_clip``: the force axis ends at that multiple of grasplib's largest ``|f|`` (an
    engine's impact spikes would flatten the rest; None: no limit).
    """
    ax_t, ax_f = axes
    for name, h in traces.items():
        st = _style(name)
        ax_t.plot(h.y, h.theta1, **st, label=READING_LABELS.get(name, name))
        ax_t.plot(h.y, h.theta2, **st, ls="--")
        ax_f.plot(h.y, h.f_N, **st, label=READING_LABELS.get(name, name))
        ax_f.plot(h.y, h.f_T, **st, ls="--")
    ref = traces.get("grasplib")
    if force_clip is not None and ref is not None and len(ref.y):
        top = float(np.nanmax(np.abs(np.concatenate([ref.f_N, ref.f_T]))))
        if top > 0:
            lo = min(0.0, float(np.nanmin(np.concatenate([ref.f_N, ref.f_T]))))
            ax_f.set_ylim(lo * force_clip - 0.05 * top, top * force_clip)
    ax_t.set_ylabel(r"$\theta_1$ —, $\theta_2$ -- (deg)")
    ax_f.set_ylabel(r"$f_N$ —, $f_T$ -- ($f\,l/k_T$)")
    for ax in axes:
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.tick_params(labelsize=9)
    if legend:
        ax_t.legend(fontsize=9, frameon=False, loc="best", handlelength=1.6)


def plot_example_traces(examples: Sequence[tuple[str, Mapping[str, object]]], *,
                        width: float = 7.4, row_height: float = 2.1) -> Figure:
    """One row per example: its title and :func:`plot_trace_pair`; the travel shared per
    row, the legend in the first row only."""
    n = len(examples)
    fig, axes = plt.subplots(n, 2, figsize=(width, row_height * n + 0.3), squeeze=False,
                             layout="constrained")
    for i, (title, traces) in enumerate(examples):
        plot_trace_pair(axes[i], traces, legend=i == 0)
        axes[i, 0].set_title(title, fontsize=9, loc="left")
        axes[i, 1].sharex(axes[i, 0])
    for ax in axes[-1]:
        ax.set_xlabel("travel since first contact, y / l", fontsize=9)
    return fig


def plot_design_ranges(ax: Axes, measures: Sequence[DesignMeasures],
                       names: Sequence[str] = ("grasplib", "pymunk", "mujoco")) -> None:
    """``(x_c)_max`` of each design cell (x axis: the cells, labelled design, ``k1/k2`` where
    not 0.1, and ``r``), one marker per reading, side by side."""
    x = np.arange(len(measures))
    width = 0.8 / max(len(names), 1)
    for j, name in enumerate(names):
        st = READING_STYLE.get(name, {"color": "k", "marker": "o"})
        ax.plot(x + (j - (len(names) - 1) / 2) * width, [m.x_c_max[name] for m in measures],
                ls="none", marker=st["marker"], color=st["color"], ms=6,
                label=READING_LABELS.get(name, name))
    ax.set_xticks(x, [f"{m.r:g}" for m in measures], fontsize=8)
    groups: list[list[int]] = []
    for i, m in enumerate(measures):
        if i and (m.design, m.k_ratio) == (measures[i - 1].design, measures[i - 1].k_ratio):
            groups[-1].append(i)
        else:
            groups.append([i])
            if i:
                ax.axvline(i - 0.5, color="0.85", lw=0.8)
    for g in groups:
        m = measures[g[0]]
        label = m.design if m.k_ratio == 0.1 else f"{m.design}, k1/k2 {m.k_ratio:g}"
        ax.text(float(np.mean(g)), -0.13, label, transform=ax.get_xaxis_transform(),
                ha="center", va="top", fontsize=9)
    ax.set_xlim(-0.6, len(measures) - 0.4)
    ax.set_ylabel(r"$(x_c)_{max}\,/\,l$")
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("object radius r / l, by design (k1/k2 = 0.1 unless given)", fontsize=9,
                  labelpad=18)
    ax.legend(fontsize=9, frameon=False, ncol=len(names), loc="lower left",
              bbox_to_anchor=(0.0, 1.0), borderaxespad=0.2)
    ax.tick_params(axis="y", labelsize=9)


def plot_stuck_tip(traces: Mapping[str, tuple[object, np.ndarray | None]], mu: float, *,
                   branches: Sequence[object] = (), y_max: float | None = None,
                   width: float = 7.4) -> Figure:
    """A stuck tip in each reading: friction use ``|f_T|/f_N`` against the friction
    coefficient (top), the tip's travel over the object (middle; grasplib's stuck tip does not
    move) and ``theta2`` (bottom), against the base's travel.

    ``traces`` maps a reading to ``(history, tip_world)`` (``tip_world`` None for grasplib);
    ``branches`` are :class:`grasplib.second_opinion.SlideBranch` results, drawn in the bottom
    panel where they converge (dotted where the slide is not a consistent Coulomb slide).
    ``y_max`` ends the travel axis.
    """
    fig, axes = plt.subplots(3, 1, figsize=(width, 6.2), sharex=True, layout="constrained")
    for name, (h, tip) in traces.items():
        st = _style(name)
        label = READING_LABELS.get(name, name)
        axes[0].plot(h.y, friction_use(h), **st, label=label)
        moved = (np.zeros(len(h.y)) if tip is None
                 else np.hypot(*(np.asarray(tip) - np.asarray(tip)[0]).T))
        axes[1].plot(h.y, moved, **st, label=label)
        axes[2].plot(h.y, h.theta2, **st, label=label)
    for b in branches:
        ok = b.converged
        st = _style("slide")
        sign = "+" if b.sigma > 0 else "−"
        if np.any(b.consistent[ok]):
            axes[2].plot(b.y[ok], np.where(b.consistent[ok], b.theta2[ok], np.nan), **st,
                         label=f"sliding equilibrium, σ = {sign}1, a Coulomb slide")
        axes[2].plot(b.y[ok], b.theta2[ok], **{**st, "lw": 1.0}, ls=":" if b.sigma > 0 else "-.",
                     label=f"sliding equilibrium, σ = {sign}1")
    axes[0].axhline(mu, color="k", ls=":", lw=1.2, label=r"$\mu$")
    axes[0].set_ylim(0.0, 1.25 * mu)
    if y_max is not None:
        axes[0].set_xlim(0.0, y_max)
    axes[0].set_ylabel(r"$|f_T|\,/\,f_N$")
    axes[1].set_ylabel("tip's travel over\nthe object (l)")
    axes[2].set_ylabel(r"$\theta_2$ (deg)")
    axes[2].set_xlabel("travel since first contact, y / l", fontsize=9)
    axes[0].legend(fontsize=9, frameon=False, ncol=3, loc="center left",
                   bbox_to_anchor=(0.0, 0.55))
    axes[2].legend(fontsize=8, frameon=False, ncol=2, loc="best")
    for ax in axes:
        ax.tick_params(labelsize=9)
    return fig
