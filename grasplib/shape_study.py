"""Beyond circles: do the optimum configurations hold for other convex objects?

The paper closes (section 4.5) with the remark that, on preliminary consideration, its optimum
configurations also suit a range of convex objects. This module answers it with the engine:
grasp ranges of named designs and of the best designs of the circle (the optima of the Fig. 5
panels) on ellipses and superellipses, and a search for the best design on each shape, so
that a design's *gap* to the best one on the same object can be read off.

Objects come in families of one parameter, all derived from a circle of radius ``r`` (units
of the link length):

* ``'ellipse_area'``: ellipses of aspect ``v = b/a`` with the circle's area (``a b = r^2``);
* ``'ellipse_width'``: ellipses of aspect ``v`` with the circle's width (``a = r``, ``b = v r``);
* ``'superellipse'``: ``|x/r|^v + |y/r|^v = 1``, exponent ``v`` (2 is the circle; 8 a rounded
  square of the circle's width).

Pure analysis (no drawing): the chapter plots what these functions return.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ._checks import check_choice, check_positive
from .geometry import Finger
from .shapes import FAMILIES, Shape, ShapeFamily
from .simulate import Options
from .sweep import Sweep, batch_ranges
from .tables import CONFIGURATIONS

__all__ = ["FAMILIES", "NAMED", "family_objects", "PanelOptimum",
           "plateau_centre", "panel_optima", "optima_on_family", "range_grid", "BestDesign",
           "best_design", "ShapeVerdict", "shape_verdicts"]

#: The paper's named designs (phi1, phi2) in degrees, Tables 3 and 4.
NAMED = {k: CONFIGURATIONS[k] for k in ("A", "B", "C", "D", "E", "F")}


def family_objects(family: str, values: Sequence[float], r: float = 0.5) -> list[Shape]:
    """The objects of ``family`` for parameter ``values``, derived from a circle of radius
    ``r`` (:class:`grasplib.shapes.ShapeFamily`). Aspect 1 and exponent 2 give the circle
    itself (as an ellipse or superellipse: the engine's general path)."""
    check_choice("family", family, FAMILIES)
    r = check_positive("r", r)
    return [ShapeFamily(family, v).make(r) for v in values]


@dataclass(frozen=True)
class PanelOptimum:
    """The best design of one Fig. 5 panel (link-length normalisation)."""

    k_ratio: float
    r: float
    phi1: float
    phi2: float
    x_c_max: float


def plateau_centre(grid: np.ndarray) -> tuple[int, int]:
    """Index of the cell that stands for the maximum of ``grid``: of the cells that reach it
    (to 1e-9), the one nearest their centroid (NaN cells never count)."""
    g = np.where(np.isfinite(grid), grid, -np.inf)
    ties = np.argwhere(g >= g.max() - 1e-9)
    centre = ties.mean(axis=0)
    i, j = ties[int(np.argmin(((ties - centre) ** 2).sum(axis=1)))]
    return int(i), int(j)


def panel_optima(sweep: Sweep) -> list[PanelOptimum]:
    """The best configuration of each ``(k_ratio, r)`` panel of the length sweep.

    The largest grasp range of a panel is usually reached on a plateau of 10-25 grid cells
    (the range moves in steps of ``dx``); the cell nearest the plateau's centroid in
    ``(phi1, phi2)`` stands for it (the first cell in grid order would always pick the
    flat finger at the plateau's corner).
    """
    x = sweep["x_c_max"]
    ax = sweep.axes
    out = []
    for i_k, k in enumerate(ax["k_ratio"]):
        for i_r, r in enumerate(ax["r"]):
            panel = np.where(np.isfinite(x[i_k, i_r]), x[i_k, i_r], -np.inf)
            i, j = plateau_centre(panel)
            out.append(PanelOptimum(float(k), float(r), float(ax["phi1"][i]),
                                    float(ax["phi2"][j]), float(panel[i, j])))
    return out


def optima_on_family(optima: Sequence[PanelOptimum], family: str, values: Sequence[float], *,
                     mu: float = 2.0, dx: float = 0.01) -> np.ndarray:
    """Grasp range of each panel optimum on the family's objects derived from *its own*
    panel's radius, at its panel's stiffness ratio: shape ``(optima, values)``."""
    fingers, objects, cells = [], [], []
    for i, o in enumerate(optima):
        for j, obj in enumerate(family_objects(family, values, o.r)):
            fingers.append(Finger(o.phi1, o.phi2, o.k_ratio, mu))
            objects.append(obj)
            cells.append((i, j))
    out = np.full((len(optima), len(values)), np.nan)
    for (i, j), g in zip(cells, batch_ranges(fingers, objects, dx=dx), strict=True):
        out[i, j] = g.x_c_max
    return out


def range_grid(designs: Sequence[tuple[float, float]], objects: Sequence, *,
               k_ratio: float = 0.1, mu: float = 2.0, dx: float = 0.01,
               measure: str = "x_c_max", options: Options | None = None) -> np.ndarray:
    """Grasp-range measure of every design on every object, shape ``(designs, objects)``.

    ``designs`` are ``(phi1, phi2)`` in degrees; ``objects`` are radii or shapes (one class
    per call besides plain radii: each class is solved as one batch); ``options`` as for
    :func:`grasplib.grasp_range`.
    """
    check_choice("measure", measure, ("x_c_max", "mean_force", "mean_force_free"))
    fingers = [Finger(p1, p2, k_ratio, mu) for p1, p2 in designs]
    out = np.full((len(designs), len(objects)), np.nan)
    groups: dict[type, list[int]] = {}
    for j, obj in enumerate(objects):
        groups.setdefault(type(obj) if isinstance(obj, Shape) else float, []).append(j)
    for cols in groups.values():
        cells = [(i, j) for j in cols for i in range(len(designs))]
        res = batch_ranges([fingers[i] for i, _ in cells], [objects[j] for _, j in cells],
                           dx=dx, options=options)
        for (i, j), g in zip(cells, res, strict=True):
            out[i, j] = getattr(g, measure)
    return out


@dataclass(frozen=True)
class BestDesign:
    """The best design on a grid of rest angles for one object."""

    phi1: float
    phi2: float
    x_c_max: float
    grid_phi: np.ndarray  #: the rest angles of the grid (degrees, both axes)
    grid: np.ndarray  #: x_c_max over (phi1, phi2)


def _grid_search(objects: Sequence, extra: Sequence[tuple[float, float]], *, phi_step: float,
                 k_ratio: float, mu: float, dx: float) -> tuple[list[BestDesign], np.ndarray]:
    """The best design of each object on the rest-angle grid, and the ranges of the ``extra``
    designs ``(len(extra), objects)``, all solved in one batch per object class."""
    phi = np.arange(0.0, 90.0 + 1e-9, check_positive("phi_step", phi_step, hi=90.0))
    grid = [(float(a), float(b)) for a in phi for b in phi]
    x = range_grid(grid + list(extra), objects, k_ratio=k_ratio, mu=mu, dx=dx)
    best = []
    for j in range(len(objects)):
        g = x[:len(grid), j].reshape(phi.size, phi.size)
        i, k = plateau_centre(g)
        best.append(BestDesign(float(phi[i]), float(phi[k]), float(g[i, k]), phi, g))
    return best, x[len(grid):]


def best_design(objects: Sequence, *, phi_step: float = 10.0, k_ratio: float = 0.1,
                mu: float = 2.0, dx: float = 0.01) -> list[BestDesign]:
    """For each object, the grasp range over the grid ``phi1, phi2 = 0, phi_step, ..., 90``
    degrees and its best design (the centre of the best plateau, :func:`plateau_centre`)."""
    return _grid_search(objects, (), phi_step=phi_step, k_ratio=k_ratio, mu=mu, dx=dx)[0]


@dataclass(frozen=True)
class ShapeVerdict:
    """How close a design comes to the best design on one object."""

    family: str
    value: float
    design: str
    x_c_max: float  #: the design's grasp range on the object (l)
    best: float  #: the best grasp range found on the grid (or by the design itself)
    best_phi: tuple[float, float]
    gap: float  #: best - x_c_max (l), >= 0

    @property
    def near(self) -> bool:
        """Within one Fig. 5 contour (0.05 l) of the best."""
        return self.gap <= 0.05 + 1e-9


def shape_verdicts(family: str, values: Sequence[float], *, r: float = 0.5,
                   designs: Mapping[str, tuple[float, float]] | None = None,
                   phi_step: float = 10.0, k_ratio: float = 0.1, mu: float = 2.0,
                   dx: float = 0.01) -> list[ShapeVerdict]:
    """For each object of the family and each design, its gap to the best design on that
    object (the best of the ``phi_step`` grid and of the designs themselves)."""
    designs = dict(NAMED if designs is None else designs)
    objects = family_objects(family, values, r)
    best, x = _grid_search(objects, list(designs.values()), phi_step=phi_step, k_ratio=k_ratio,
                           mu=mu, dx=dx)
    out = []
    for j, (v, b) in enumerate(zip(values, best, strict=True)):
        top, top_phi = b.x_c_max, (b.phi1, b.phi2)
        i_best = int(np.nanargmax(x[:, j]))
        if x[i_best, j] > top:  # a named design beats the grid
            top, top_phi = float(x[i_best, j]), tuple(designs.values())[i_best]
        for i, name in enumerate(designs):
            out.append(ShapeVerdict(family, float(v), name, float(x[i, j]), top, top_phi,
                                    top - float(x[i, j])))
    return out
