"""Grasp ranges and design studies built on :func:`grasplib.simulate.simulate_batch`."""

from __future__ import annotations

import errno
import functools
import hashlib
import inspect
import itertools
import json
import math
import multiprocessing
import os
import shutil
import signal
import sys
import tempfile
import threading
import time
import warnings
import zipfile
import zlib
from collections.abc import Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from . import engine
from ._checks import (
    R_OVER_L_MAX,
    check_array_range,
    check_choice,
    check_count,
    check_instance,
    check_int,
    check_positive,
)
from .geometry import CONTACT_KINDS, Finger, n_offsets, offset_axis
from .shapes import Circle, Shape, ShapeFamily
from .simulate import O_SOLVER_FAILURE, OUTCOMES, SUCCESS_OUTCOMES, Options, simulate_batch

__all__ = [
    "batch_ranges",
    "GraspRange",
    "grasp_range",
    "range_measures",
    "Sweep",
    "StaleSweepError",
    "CorruptSweepError",
    "SweepCacheWarning",
    "SweepWriteWarning",
    "cache_paths",
    "user_cache_dir",
    "sweep_length",
    "sweep_width",
    "stale_inputs",
    "load_sweep",
    "save_sweep",
    "read_sweep",
    "default_path",
    "fingerprint_differences",
    "read_npz_cache",
    "cache_fingerprint",
    "MINI_SWEEPS",
    "SWEEP_KINDS",
]


_RULES = ("largest", "contiguous")
_NORMALISE = ("l", "x_box")
#: Largest number of grasps one call may simulate (grid sizes above it can only be a mistake).
MAX_GRASPS = 20_000_000
_MAX_CELLS = 1_000_000  # configurations of one sweep
_MAX_POSITIONS = 50_000_000  # configurations x offsets of one sweep (about 10 bytes each)


def range_measures(x_c, success, max_force, rule="largest"):
    """The paper's two measures from per-position results along the last axis.

    ``rule='largest'``: ``(x_c)_max`` is the largest successful ``x_c``; ``'contiguous'``: the
    last success of the unbroken run starting at ``x_c = 0``. The mean force is the mean of the
    per-position peak forces over the successes with ``x_c <= (x_c)_max`` (NaN if none).
    Returns ``(x_c_max, mean_force)``; ``x_c_max`` is 0 where nothing succeeds.
    """
    check_choice("rule", rule, _RULES)
    x_c = np.asarray(x_c, dtype=float)
    success = np.asarray(success, dtype=bool)
    if rule == "contiguous":
        success = np.cumprod(success, axis=-1).astype(bool)
    xs = np.where(success, x_c, -np.inf)
    x_max = xs.max(axis=-1)
    within = success & (x_c <= x_max[..., None])
    n = within.sum(axis=-1)
    with np.errstate(invalid="ignore"):
        mean = np.where(n > 0, np.where(within, max_force, 0.0).sum(axis=-1) / np.maximum(n, 1),
                        np.nan)
    return np.where(np.isfinite(x_max), x_max, 0.0), mean


@dataclass
class GraspRange:
    """Grasp outcomes across object positions ``x_c = 0, dx, 2 dx, ...`` for one design.

    Lengths are normalised by the chosen length ``L`` (``l`` or ``x_box``) and forces as
    ``f_R L / k_T``. ``max_force`` is the peak over the whole grasp (the default reading),
    ``max_force_free`` the peak over the states other than a stuck tip ("after breakaway");
    ``mean_force`` and ``mean_force_free`` are their means over the grasp range.
    """

    finger: Finger
    r: float | Shape  #: the object: a circle's radius, or a shape
    normalise: str
    x_c: np.ndarray
    success: np.ndarray
    max_force: np.ndarray
    outcome: np.ndarray
    first_contact: np.ndarray
    x_c_max: float
    mean_force: float
    max_force_free: np.ndarray | None = None
    mean_force_free: float = float("nan")


def grasp_range(finger: Finger, r: float | Shape, dx: float = 0.01, normalise: str = "l",
                options: Options | None = None, rule: str = "largest") -> GraspRange:
    """Simulate grasps across object offsets and return the paper's range and force measures.

    Parameters
    ----------
    finger : Finger
        The design; ``r`` is in the unit of ``finger.length``.
    r : float or Shape
        Object radius, or the object (a :class:`grasplib.shapes.Shape`, e.g. an ellipse).
        Offsets run to ``x_box`` plus the object's half-width.
    dx : float
        Step of ``x_c`` in units of the normalising length (0.01 in the paper).
    normalise : {'l', 'x_box'}
        Normalising length ``L``: the link length (Tables 3, 4) or the rest width (Table 2).
        Offsets run from 0 to ``x_box + r``.
    options : Options, optional
        Modelling choices (see :class:`grasplib.Options`).
    rule : {'largest', 'contiguous'}
        How ``(x_c)_max`` is read from the successes (see :func:`range_measures`).

    Raises
    ------
    TypeError
        If ``finger`` is not a :class:`Finger`, ``options`` not an :class:`Options`, or a
        number is not a real number.
    ValueError
        If a value is out of range, or ``dx`` so small that the offsets exceed
        :data:`MAX_GRASPS`.
    """
    check_instance("finger", finger, Finger)
    if not isinstance(r, Shape):
        r = check_positive("r (object radius)", r)
    dx = check_positive("dx", dx, hi=1.0)
    return batch_ranges([finger], [r], dx=dx, normalise=normalise, options=options,
                        rule=rule)[0]


def batch_ranges(fingers: Sequence[Finger], radii: Sequence[float], *, dx: float = 0.01,
                 normalise: str = "l", options: Options | None = None,
                 rule: str = "largest") -> list[GraspRange]:
    """Grasp ranges of many designs, solved as one batch.

    Cell ``i`` is ``grasp_range(fingers[i], radii[i], dx, normalise, options, rule)``: the same
    offsets, outcomes and measures, but all grasps of all cells advance together in one call of
    :func:`grasplib.simulate_batch`, which is several times faster than a loop. ``mu`` and the
    stiffness ratio may differ between cells; ``options`` is shared.

    Parameters
    ----------
    fingers : sequence of Finger
        The designs (their ``length`` sets the unit of ``radii``).
    radii : sequence of float or of Shape
        Object radius of each cell, in the unit of its finger's ``length``; or its object
        (all cells then hold shapes of one class, e.g. ellipses of several sizes).
    dx : float
        Offset step in units of the normalising length.
    normalise : {'l', 'x_box'}
        Normalising length of offsets and forces.
    options : Options, optional
        Modelling choices.
    rule : {'largest', 'contiguous'}
        How ``(x_c)_max`` is read from the successes.

    Returns
    -------
    list of GraspRange
        One per cell, in order.
    """
    fingers, radii = list(fingers), list(radii)
    if len(fingers) != len(radii):
        raise ValueError(f"fingers and radii must have the same length, got {len(fingers)} "
                         f"and {len(radii)}")
    dx = check_positive("dx", dx, hi=1.0)
    check_choice("normalise", normalise, _NORMALISE)
    check_choice("rule", rule, _RULES)
    check_instance("options", options, Options, allow_none=True)
    radii = [r.r if type(r) is Circle else r for r in radii]  # a circle is its radius
    family = _shape_family(radii)
    for i, (f, r) in enumerate(zip(fingers, radii, strict=True)):
        check_instance(f"fingers[{i}]", f, Finger)
        for what, size in ((("half-width", r.half_width), ("half-height", r.half_height))
                           if family else (("object radius", r),)):
            check_positive(f"radii[{i}] ({what})", size, hi=R_OVER_L_MAX * f.length)
    half = [r.half_width if family else r for r in radii]
    n_total = sum(_n_estimate(f, w, f.length if normalise == "l" else f.x_box, dx)
                  for f, w in zip(fingers, half, strict=True))
    check_count("the number of grasps (offsets 0, dx, ... <= x_box + r)", n_total, MAX_GRASPS,
                "use a larger dx")
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("p1", "p2", "k", "mu", "r", "x", "ln")}
    offsets, units = [], []
    sizes: dict[str, list[np.ndarray]] = {k: [] for k in (family.__dataclass_fields__
                                                          if family else ())}
    for f, r, w in zip(fingers, radii, half, strict=True):
        unit = f.length if normalise == "l" else f.x_box
        n = _n_positions(f, w, unit, dx)
        xn = offset_axis(n, dx)
        offsets.append(xn)
        units.append(unit)
        for key, val in (("p1", f.phi1), ("p2", f.phi2), ("k", f.k_ratio), ("mu", f.mu),
                         ("r", w), ("ln", f.length)):
            cols[key].append(np.full(n, float(val)))
        for key in sizes:
            sizes[key].append(np.full(n, float(getattr(r, key))))
        cols["x"].append(xn * unit)
    flat = {k: np.concatenate(v) for k, v in cols.items()}
    obj = family(**{k: np.concatenate(v) for k, v in sizes.items()}) if family else flat["r"]
    res = simulate_batch(flat["p1"], flat["p2"], flat["k"], flat["mu"], obj, flat["x"],
                         length=flat["ln"], options=options)
    out, start = [], 0
    names, kinds = np.array(OUTCOMES, dtype=object), np.array(CONTACT_KINDS, dtype=object)
    success = res.success  # a property: computed once, not per range
    for f, r, xn, unit in zip(fingers, radii, offsets, units, strict=True):
        sl = slice(start, start + len(xn))
        start += len(xn)
        force = res.max_force[sl] * unit / f.length
        free = res.max_force_free[sl] * unit / f.length
        x_max, (mean, mean_free) = range_measures(xn, success[sl], np.stack([force, free]), rule)
        out.append(GraspRange(finger=f, r=r if family else float(r), normalise=normalise,
                              x_c=xn,
                              success=success[sl], max_force=force,
                              outcome=names[res.outcome[sl]],
                              first_contact=kinds[res.first_contact[sl]],
                              x_c_max=float(x_max), mean_force=float(mean),
                              max_force_free=free, mean_force_free=float(mean_free)))
    return out


# -- design-space sweeps (Figs 5-8) -----------------------------------------------------------
#
# A sweep is a grid of configurations (k_ratio, r, phi1, phi2 or aspect), each simulated at the
# object positions x_c = 0, dx, 2 dx, ... <= x_box + r exactly as :func:`grasp_range` does. The
# work is split into chunks (one k_ratio value and a run of consecutive phi1 values holding about
# ``chunk_grasps`` grasps, all radii and all values of the second angle axis: one big
# :func:`simulate_batch` call per chunk, large enough that numpy's per-call cost is spread over
# many grasps), run on an executor and, when an output file is given, saved chunk by chunk so
# that an interrupted run resumes.

SWEEP_KINDS = ("length", "width")
FORMAT_VERSION = 2  # 2: meta carries data_sha256, a digest of every array
_PACKAGE_DIR = Path(__file__).resolve().parent
#: ``data/`` of a source checkout (read and written when grasplib runs from the project).
DATA_DIR = _PACKAGE_DIR.parent / "data"
#: Default upper size of a chunk (grasps): the unit of progress, of resuming an interrupted run
#: and of the tasks given to an executor (each default sweep is 6 chunks).
CHUNK_GRASPS = 65_000
#: Caches shipped inside an installed package (``grasplib/data/`` in the wheel; read only).
SHIPPED_DATA_DIR = _PACKAGE_DIR / "data"
_CODE_FILL = -1
_PER_X = ("outcome", "first_contact", "max_force", "max_force_free")
_PER_CONFIG = ("x_c_max", "mean_force", "mean_force_free", "n_success", "n_solver_failures",
               "n_x")
_GEOMETRY = ("phi2", "length", "x_box", "y_box", "valid")
_PHI_GRID = tuple(float(v) for v in np.arange(0, 91, 5))  # degrees
_ASPECT_GRID = tuple(float(v) for v in np.arange(0.5, 3.0001, 0.125))  # y_box / x_box


class StaleSweepError(RuntimeError):
    """A cached sweep is missing or was made with other inputs (grid, mu, options, source)."""


class CorruptSweepError(StaleSweepError):
    """A cache file that cannot be used: unreadable, incomplete, or with impossible values."""


class SweepCacheWarning(UserWarning):
    """A cache problem that was worked around (corrupt file recomputed, file not written)."""


class SweepWriteWarning(SweepCacheWarning):
    """The sweep was computed but could not be written to :attr:`path` (:attr:`cause`, the
    ``OSError``); the result is returned uncached. The command line turns it into an error."""

    def __init__(self, message: str, path: Path, cause: OSError):
        super().__init__(message)
        self.path, self.cause = Path(path), cause


@dataclass
class Sweep:
    """Labelled result of :func:`sweep_length` or :func:`sweep_width`.

    Attributes
    ----------
    axes : dict of str to ndarray
        Coordinates: ``k_ratio`` (k1/k2), ``r`` (object radius in units of ``L``), ``phi1``
        (deg), then ``phi2`` (deg, length sweep) or ``aspect`` (``y_box / x_box``, width sweep),
        and ``x_c`` (object offset in units of ``L``, ``0, dx, 2 dx, ...``). ``L`` is the link
        length ``l`` (length sweep) or the rest width ``x_box`` (width sweep).
    data : dict of str to ndarray
        Arrays labelled by ``meta['dims'][name]`` (a list of axis names):

        * per configuration ``(k_ratio, r, phi1, second)``: ``x_c_max`` (largest successful
          ``x_c / L``, 0 if none), ``mean_force`` (mean peak ``f_R L / k_T`` over the successes
          up to ``x_c_max``, NaN if none), ``n_success``, ``n_solver_failures`` (grasps whose
          equilibrium could not be followed: counted, never hidden), ``n_x`` (positions
          simulated, 0 for unrealisable cells);
        * per position ``(k_ratio, r, phi1, second, x_c)``: ``outcome`` (int8 code into
          :data:`grasplib.OUTCOMES`), ``first_contact`` (int8 code into
          :data:`grasplib.geometry.CONTACT_KINDS`), ``max_force`` (float32 peak ``f_R L / k_T``);
          positions beyond ``x_box + r`` are padding: code -1, force NaN;
        * geometry ``(phi1, second)``: ``phi2`` (deg), ``length`` (link length / ``L``), ``x_box``
          and ``y_box`` (rest bounding box / ``L``), ``valid`` (False where the width
          parameterisation needs ``phi2`` outside [0, 90] deg: those cells hold NaN / -1).
    meta : dict
        ``inputs`` (everything the numbers depend on, compared by :func:`load_sweep`), ``dims``,
        ``timing`` and, after :meth:`sel`, ``selection``.
    """

    axes: dict[str, np.ndarray]
    data: dict[str, np.ndarray]
    meta: dict

    @property
    def kind(self) -> str:
        """``'length'`` or ``'width'``."""
        return self.meta["inputs"]["kind"]

    def dims(self, name: str) -> list[str]:
        """Axis names of ``data[name]``."""
        return list(self.meta["dims"][name])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[name]

    def sel(self, **coords: float) -> Sweep:
        """Select one value along some axes (matched with ``np.isclose``); those axes are dropped.

        >>> panel = sweep.sel(k_ratio=0.1, r=0.5)   # doctest: +SKIP
        """
        index = {}
        for axis, value in coords.items():
            if axis not in self.axes:
                raise KeyError(f"no axis {axis!r}; axes are {list(self.axes)}")
            hit = np.nonzero(np.isclose(self.axes[axis], value, rtol=0.0, atol=1e-9))[0]
            if hit.size == 0:
                raise KeyError(f"{axis} = {value} is not on the grid {self.axes[axis].tolist()}")
            index[axis] = int(hit[0])
        data, dims = {}, {}
        for name, arr in self.data.items():
            names = self.dims(name)
            take = tuple(index.get(a, slice(None)) for a in names)
            data[name] = arr[take]
            dims[name] = [a for a in names if a not in index]
        meta = dict(self.meta, dims=dims,
                    selection={**self.meta.get("selection", {}),
                               **{a: float(self.axes[a][i]) for a, i in index.items()}})
        axes = {a: v for a, v in self.axes.items() if a not in index}
        return Sweep(axes, data, meta)

    def panel(self, k_ratio: float, r: float) -> Sweep:
        """One plot of Figs 5-8: the ``(phi1, second)`` maps for one stiffness ratio and radius."""
        return self.sel(k_ratio=k_ratio, r=r)

    def measures(self, rule: str = "largest") -> tuple[np.ndarray, np.ndarray]:
        """``(x_c_max, mean_force)`` recomputed from the per-position data with another ``rule``.

        Forces are stored as float32, so means agree with ``data['mean_force']`` to ~1e-7
        relative. Unrealisable cells give NaN.
        """
        code = self.data["outcome"]
        success = np.isin(code, [OUTCOMES.index(o) for o in SUCCESS_OUTCOMES])
        force = np.nan_to_num(self.data["max_force"].astype(float))
        x_max, mean = range_measures(self.axes["x_c"], success, force, rule)
        valid = self.data["n_x"] > 0
        return np.where(valid, x_max, np.nan), np.where(valid, mean, np.nan)


@dataclass(frozen=True)
class _Chunk:
    """One unit of work: one ``k_ratio`` and the consecutive ``phi1`` values from index
    ``i_phi1``, all radii and second-axis values."""

    kind: str
    i_k: int
    i_phi1: int
    k_ratio: float
    phi1: tuple[float, ...]
    r: tuple[float, ...]
    second: tuple[float, ...]
    mu: float
    dx: float
    n_x: int
    options: Options
    family: ShapeFamily | None = None  #: the object: circles of radius r, or derived shapes

    def spec(self) -> dict:
        """JSON-ready description (hashed into the chunk's file name)."""
        out = {"kind": self.kind, "i_k": self.i_k, "i_phi1": self.i_phi1,
               "k_ratio": self.k_ratio, "phi1": list(self.phi1), "r": list(self.r),
               "second": list(self.second), "n_x": self.n_x}
        return out if self.family is None else out | {"shape": self.family.spec()}


def _finger(kind: str, phi1: float, second: float, k_ratio: float, mu: float) -> Finger | None:
    """The design of one cell (``None`` if the width cell needs ``phi2`` outside [0, 90])."""
    if kind == "length":
        return Finger(phi1, second, k_ratio, mu)
    try:
        return Finger.from_width(phi1, second, k_ratio, mu)
    except ValueError:
        return None


def _unit(kind: str, finger: Finger) -> float:
    """Normalising length ``L`` in the finger's unit (``l`` or ``x_box``)."""
    return finger.length if kind == "length" else finger.x_box


def _shape_family(radii) -> type | None:
    """The shape class of ``radii`` if they are shapes (one class for all), else None (all
    radii, or circles, which count as their radii)."""
    kinds = {type(r) for r in radii if isinstance(r, Shape) and type(r) is not Circle}
    if not kinds:
        return None
    if len(kinds) > 1 or len(kinds) < len({type(r) for r in radii}):
        raise TypeError("radii must be all numbers (circles) or all shapes of one class, got "
                        + ", ".join(sorted({type(r).__name__ for r in radii})))
    return kinds.pop()


def _n_positions(finger: Finger, r_abs: float, unit: float, dx: float) -> int:
    """Number of offsets ``x_c = 0, dx, ... <= x_box + r`` (as in :func:`grasp_range`)."""
    return int(n_offsets(finger.x_box / unit, r_abs / unit, dx))


def _n_estimate(finger: Finger, r_abs: float, unit: float, dx: float) -> float:
    """:func:`_n_positions` as a float, computed without allocating (for the size check)."""
    return (finger.x_box + r_abs) / unit / dx + 1.0 if unit > 0 else 1.0


def _simulate_chunk(chunk: _Chunk) -> dict[str, np.ndarray]:
    """Simulate every grasp of a chunk in one :func:`simulate_batch` call.

    Returns the per-position and per-configuration arrays of shape
    ``(n_r, n_phi1, n_second[, n_x])`` plus ``seconds`` (compute time) and ``n_grasps``. Runs
    in worker processes: pure function.
    """
    if multiprocessing.parent_process() is not None:
        engine.threads(1)  # a pool's worker: the pool already uses the cores
    t0 = time.perf_counter()
    shape = (len(chunk.r), len(chunk.phi1), len(chunk.second))
    width = 1.0 if chunk.family is None else chunk.family.width_factor  # half-width per r
    cells = []  # (cell index (i_r, i_p, i_s), finger, r_abs, unit, n)
    fingers = [[_finger(chunk.kind, p1, s, chunk.k_ratio, chunk.mu) for s in chunk.second]
               for p1 in chunk.phi1]  # the same designs for every radius
    for i_r, rn in enumerate(chunk.r):
        for i_p in range(len(chunk.phi1)):
            for i_s in range(len(chunk.second)):
                f = fingers[i_p][i_s]
                if f is not None:
                    unit = _unit(chunk.kind, f)
                    r_abs = rn * (1.0 if chunk.kind == "length" else f.x_box)
                    cells.append(((i_r, i_p, i_s), f, r_abs, unit,
                                  _n_positions(f, r_abs * width, unit, chunk.dx)))
    out = _empty_chunk(shape, chunk.n_x)
    n_total = sum(c[4] for c in cells)
    if cells:
        xn = offset_axis(chunk.n_x, chunk.dx)
        counts = np.array([c[4] for c in cells])

        def column(values):
            return np.repeat(np.asarray(values, dtype=float), counts)

        phi1 = column([c[1].phi1 for c in cells])
        phi2 = column([c[1].phi2 for c in cells])
        r_abs = column([c[2] for c in cells])
        length = column([c[1].length for c in cells])
        unit = column([c[3] for c in cells])
        x_c = np.concatenate([xn[:c[4]] * c[3] for c in cells])
        obj = r_abs if chunk.family is None else chunk.family.make(r_abs)
        res = simulate_batch(phi1, phi2, chunk.k_ratio, chunk.mu, obj, x_c,
                             length=length, options=chunk.options)
        forces = np.stack([res.max_force, res.max_force_free]) * unit / length
        success = res.success  # a property: computed once, not per cell
        start = 0
        for cell, _f, _r, _u, n in cells:
            sl = slice(start, start + n)
            start += n
            ok = success[sl]
            x_max, (mean, mean_free) = range_measures(xn[:n], ok, forces[:, sl])
            out["outcome"][(*cell, slice(0, n))] = res.outcome[sl]
            out["first_contact"][(*cell, slice(0, n))] = res.first_contact[sl]
            out["max_force"][(*cell, slice(0, n))] = forces[0, sl]
            out["max_force_free"][(*cell, slice(0, n))] = forces[1, sl]
            out["x_c_max"][cell] = x_max
            out["mean_force"][cell] = mean
            out["mean_force_free"][cell] = mean_free
            out["n_success"][cell] = ok.sum()
            out["n_solver_failures"][cell] = (res.outcome[sl] == O_SOLVER_FAILURE).sum()
            out["n_x"][cell] = n
    out["n_grasps"] = np.array(n_total)
    out["seconds"] = np.array(time.perf_counter() - t0)
    return out


def _empty_chunk(shape: tuple[int, ...], n_x: int) -> dict[str, np.ndarray]:
    """Per-configuration arrays of ``shape`` (and per-position arrays of ``(*shape, n_x)``)
    filled with the padding values: -1 codes, NaN forces and measures, zero counts."""
    full = (*shape, n_x)
    return {
        "outcome": np.full(full, _CODE_FILL, dtype=np.int8),
        "first_contact": np.full(full, _CODE_FILL, dtype=np.int8),
        "max_force": np.full(full, np.nan, dtype=np.float32),
        "max_force_free": np.full(full, np.nan, dtype=np.float32),
        "x_c_max": np.full(shape, np.nan),
        "mean_force": np.full(shape, np.nan),
        "mean_force_free": np.full(shape, np.nan),
        "n_success": np.zeros(shape, dtype=np.int16),
        "n_solver_failures": np.zeros(shape, dtype=np.int16),
        "n_x": np.zeros(shape, dtype=np.int16),
    }


# -- metadata and hashing ------------------------------------------------------------------------

#: The small sweeps of the fingerprint (mu = 2, the default options): (kind, the grid and the
#: offsets' step as :func:`sweep_length` or :func:`sweep_width` take them).
MINI_SWEEPS = (
    ("length", {"phi1": (25.0, 40.0), "phi2": (45.0,), "k_ratio": (0.1,), "r": (0.1, 0.9),
                "dx": 0.05}),
    ("width", {"phi1": (30.0,), "aspect": (1.0, 2.0), "k_ratio": (1.0,), "r": (0.5,),
               "dx": 0.05}),
)


def _mini_sweeps() -> dict[str, dict[str, list]]:
    """The :data:`MINI_SWEEPS`' ranges, mean forces, successes and outcomes (JSON-ready)."""
    from .fingerprint import json_float

    out = {}
    for kind, kw in MINI_SWEEPS:
        second = kw["phi2"] if kind == "length" else kw["aspect"]
        s = _sweep(kind, kw["phi1"], second, kw["k_ratio"], kw["r"], 2.0, kw["dx"], None,
                   executor=None, jobs=1, progress=False, out=None, fingerprint=False)
        out[kind] = {name: [json_float(v) for v in np.asarray(s[name], dtype=float).ravel()]
                     for name in ("x_c_max", "mean_force", "mean_force_free", "n_success")}
        out[kind]["outcome"] = np.asarray(s["outcome"]).ravel().tolist()
    return out


@functools.lru_cache(maxsize=1)
def _cache_fingerprint() -> str:
    from .fingerprint import probe_grasps

    return json.dumps({"grasps": probe_grasps(), "sweeps": _mini_sweeps()})


def cache_fingerprint() -> dict:
    """What a cache's numbers depend on, as results (:mod:`grasplib.fingerprint`): the probe
    grasps and the :data:`MINI_SWEEPS` through this module's own pipeline, computed once a
    process (JSON-ready). A cache is stale when it differs, not when a source file does."""
    return json.loads(_cache_fingerprint())


def _fingerprint() -> dict:
    return cache_fingerprint()


def fingerprint_differences(stored, fresh) -> list[str]:
    """The entries in which a cache's recorded fingerprint differs from a fresh one
    (:func:`grasplib.fingerprint.differences`, prefixed ``fingerprint.``)."""
    from .fingerprint import differences

    return differences(stored, fresh, "fingerprint.")


def _package_version() -> str:
    from ._version import __version__

    return __version__


def _floats(values) -> list[float]:
    return [float(v) for v in np.atleast_1d(np.asarray(values, dtype=float))]


def _inputs(kind: str, grid: dict[str, list[float]], mu: float, dx: float,
            options: Options, fingerprint: bool = True) -> dict:
    """Everything the numbers of a sweep depend on (JSON-ready; compared to detect staleness):
    the grid, ``mu``, ``dx``, the options and, with ``fingerprint``, the solver's
    fingerprint (left out of the fingerprint's own sweeps)."""
    out = {
        "format": FORMAT_VERSION,
        "kind": kind,
        "grid": grid,
        "mu": float(mu),
        "dx": float(dx),
        "options": asdict(options),
        "version": _package_version(),
    }
    if fingerprint:
        out["fingerprint"] = _fingerprint()
    return out


def _digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def _differences(found: dict, expected: dict) -> list[str]:
    """Names of the input entries that differ (``grid.phi1``, ``mu``,
    ``fingerprint.grasps.y_end[3]`` ...; the fingerprint's floats within its tolerance)."""
    keys = sorted(set(found) | set(expected))
    out = []
    for k in keys:
        a, b = found.get(k), expected.get(k)
        if k == "fingerprint" and isinstance(b, dict):
            out += fingerprint_differences(a, b)
        elif isinstance(a, dict) and isinstance(b, dict):
            out += [f"{k}.{d}" for d in _differences(a, b)]
        elif a != b:
            out.append(k)
    return out


# -- files -----------------------------------------------------------------------------------

def user_cache_dir() -> Path:
    """Per-user cache directory: ``$XDG_CACHE_HOME/grasplib`` (default ``~/.cache/grasplib``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "grasplib"


def _in_checkout() -> bool:
    """True when grasplib runs from a source checkout (``pyproject.toml`` beside ``data/``)."""
    return (_PACKAGE_DIR.parent / "pyproject.toml").is_file() and DATA_DIR.is_dir()


def default_path(name: str) -> Path:
    """Where a named sweep is written: ``data/sweep_<name>.npz`` of a source checkout, else
    ``sweep_<name>.npz`` in :func:`user_cache_dir` (never inside site-packages)."""
    check_choice("name", name, SWEEP_KINDS)
    folder = DATA_DIR if _in_checkout() else user_cache_dir()
    return folder / f"sweep_{name}.npz"


def cache_paths(name: str) -> list[Path]:
    """Lookup order of a named sweep for :func:`load_sweep`.

    From a source checkout: ``data/sweep_<name>.npz``. Installed as a package: the user cache
    (:func:`user_cache_dir`), then the copy shipped in the package (read only).
    """
    first = default_path(name)
    shipped = SHIPPED_DATA_DIR / f"sweep_{name}.npz"
    return [first] if _in_checkout() or shipped == first else [first, shipped]


def _partial_dir(out: Path) -> Path:
    return out.with_name(out.name.removesuffix(".npz") + ".partial")


def _atomic_savez(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` to a temporary file in the same directory, then ``os.replace``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(fh, **arrays)
        os.chmod(tmp, 0o644)  # mkstemp creates 0600 files
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _data_digest(axes: dict[str, np.ndarray], data: dict[str, np.ndarray]) -> str:
    """SHA-256 over the names, dtypes, shapes and bytes of every axis and data array."""
    h = hashlib.sha256()
    for prefix, arrays in (("axis", axes), ("data", data)):
        for k in sorted(arrays):
            a = np.ascontiguousarray(arrays[k])
            h.update(f"{prefix}_{k}:{a.dtype.str}:{a.shape}\0".encode())
            h.update(a.tobytes())
    return h.hexdigest()


def save_sweep(sweep: Sweep, path: str | os.PathLike) -> Path:
    """Write a sweep as a compressed npz, no pickles: ``axis_*``, ``data_*``, ``meta`` (JSON,
    with ``data_sha256``, the digest that :func:`read_sweep` checks)."""
    path = Path(path)
    arrays = {f"axis_{k}": v for k, v in sweep.axes.items()}
    arrays |= {f"data_{k}": v for k, v in sweep.data.items()}
    meta = dict(sweep.meta, data_sha256=_data_digest(sweep.axes, sweep.data))
    arrays["meta"] = np.array(json.dumps(meta))
    _atomic_savez(path, arrays)
    return path


class _Bad(Exception):
    """Internal: why a file is not a valid sweep cache or chunk."""


#: What reading a damaged npz can raise (zip, zlib, npy header, JSON, missing members).
_READ_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError,
                UnicodeDecodeError)


def _load_npz(path: Path) -> dict[str, np.ndarray]:
    """Every member of an npz (pickles refused); :class:`_Bad` if the file is damaged."""
    if not zipfile.is_zipfile(path):
        raise _Bad("not a zip/npz file (truncated or overwritten?)")
    try:
        with zipfile.ZipFile(path) as zf:
            broken = zf.testzip()
        if broken is not None:
            raise _Bad(f"member {broken} fails its CRC check")
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except _Bad:
        raise
    except _READ_ERRORS as exc:
        raise _Bad(f"unreadable ({type(exc).__name__}: {exc})") from None


def read_npz_cache(path, what: str, regenerate: str) -> tuple[dict[str, np.ndarray], dict]:
    """The arrays of another cache of npz arrays with a JSON ``meta`` member (the engines'
    files), checked as a sweep's file is read (:func:`_load_npz`), and that ``meta``; a file
    that cannot be read raises ``ValueError`` naming it (``what``: the cache's name) and the
    command ``regenerate`` that makes it again."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(errno.ENOENT, "No such file", str(path))
    try:
        arrays = _load_npz(path)
        meta = json.loads(str(arrays.pop("meta")))
        if not isinstance(meta, dict):
            raise _Bad("its meta is not a JSON object")
    except (_Bad, KeyError, ValueError) as exc:
        why = "no 'meta' member" if isinstance(exc, KeyError) else str(exc)
        raise ValueError(f"{path} is not a readable {what} ({why}); make it again with "
                         f"`{regenerate}`") from None
    return arrays, meta


def _parse_meta(arrays: dict[str, np.ndarray]) -> dict:
    """The JSON ``meta`` member with the entries a sweep needs; :class:`_Bad` otherwise."""
    if "meta" not in arrays or arrays["meta"].dtype.kind != "U" or arrays["meta"].ndim != 0:
        raise _Bad("no 'meta' text member")
    try:
        meta = json.loads(str(arrays["meta"]))
    except ValueError as exc:
        raise _Bad(f"'meta' is not valid JSON ({exc})") from None
    need = ("inputs", "dims", "axis_order", "data_sha256")
    missing = [k for k in need if not isinstance(meta, dict) or k not in meta]
    if missing:
        raise _Bad(f"'meta' lacks {', '.join(missing)} (written by an older grasplib?)")
    kind = meta["inputs"].get("kind") if isinstance(meta["inputs"], dict) else None
    if kind not in SWEEP_KINDS:
        raise _Bad(f"'meta' names no sweep kind (got {kind!r})")
    return meta


def _expected_layout(kind: str, axes: dict[str, np.ndarray]) -> dict[str, tuple]:
    """``name -> (dtype, shape)`` of every data array of a sweep on these axes."""
    second = "phi2" if kind == "length" else "aspect"
    config = tuple(axes[a].size for a in ("k_ratio", "r", "phi1", second))
    chunk = _empty_chunk(config, axes["x_c"].size)
    layout = {k: (v.dtype, v.shape) for k, v in chunk.items()}
    geo = config[2:]
    layout |= {k: (np.dtype(float), geo) for k in _GEOMETRY if k != "valid"}
    layout["valid"] = (np.dtype(bool), geo)
    return layout


def _check_layout(arrays: dict[str, np.ndarray], layout: dict[str, tuple], what: str) -> None:
    """Every expected array present with its dtype and shape, nothing else."""
    missing = sorted(set(layout) - set(arrays))
    extra = sorted(set(arrays) - set(layout))
    if missing or extra:
        raise _Bad(f"{what}: " + "; ".join(
            ([f"missing {', '.join(missing)}"] if missing else [])
            + ([f"unexpected {', '.join(extra)}"] if extra else [])))
    for k, (dtype, shape) in layout.items():
        a = arrays[k]
        if a.dtype != dtype or a.shape != shape:
            raise _Bad(f"{what}: {k} is {a.dtype}{list(a.shape)}, expected "
                       f"{np.dtype(dtype)}{list(shape)}")


def _check_values(data: dict[str, np.ndarray], x_c: np.ndarray, what: str) -> None:
    """Value ranges and internal consistency of per-position and per-configuration arrays."""
    n_x_max = x_c.size
    for k, names in (("outcome", OUTCOMES), ("first_contact", CONTACT_KINDS)):
        a = data[k]
        if a.size and (a.min() < _CODE_FILL or a.max() >= len(names)):
            raise _Bad(f"{what}: {k} codes outside [{_CODE_FILL}, {len(names) - 1}]")
    n_x = data["n_x"].astype(int)
    if np.any(n_x < 0) or np.any(n_x > n_x_max):
        raise _Bad(f"{what}: n_x outside [0, {n_x_max}]")
    for k in ("n_success", "n_solver_failures"):
        if np.any(data[k] < 0) or np.any(data[k] > n_x):
            raise _Bad(f"{what}: {k} outside [0, n_x]")
    for k in ("max_force", "max_force_free", "mean_force", "mean_force_free"):
        a = data[k]
        if np.any(a < 0) or np.any(np.isinf(a)):
            raise _Bad(f"{what}: {k} has negative or infinite values")
    code = data["outcome"]
    success = np.isin(code, [OUTCOMES.index(o) for o in SUCCESS_OUTCOMES])
    if np.any(success.sum(axis=-1) != data["n_success"]):
        raise _Bad(f"{what}: n_success disagrees with the outcome codes")
    x_max = np.where(success, x_c, -np.inf).max(axis=-1, initial=-np.inf)
    x_max = np.where(np.isfinite(x_max), x_max, 0.0)
    valid = n_x > 0
    stored = data["x_c_max"]
    if np.any(valid & (stored != x_max)) or np.any(~valid & ~np.isnan(stored)):
        raise _Bad(f"{what}: x_c_max disagrees with the outcome codes (edited?)")


def _validate(arrays: dict[str, np.ndarray]) -> Sweep:
    """A :class:`Sweep` from the members of a cache file; :class:`_Bad` says what is wrong."""
    meta = _parse_meta(arrays)
    kind = meta["inputs"]["kind"]
    second = "phi2" if kind == "length" else "aspect"
    order = ["k_ratio", "r", "phi1", second, "x_c"]
    if meta["axis_order"] != order:
        raise _Bad(f"axis_order is {meta['axis_order']}, expected {order}")
    axes = {k[5:]: v for k, v in arrays.items() if k.startswith("axis_")}
    data = {k[5:]: v for k, v in arrays.items() if k.startswith("data_")}
    for k in order:
        a = axes.get(k)
        if a is None or a.dtype != np.float64 or a.ndim != 1 or a.size == 0 \
                or not np.all(np.isfinite(a)):
            raise _Bad(f"axis {k} missing or not a non-empty finite float array")
    if set(axes) != set(order):
        raise _Bad(f"unexpected axes {sorted(set(axes) - set(order))}")
    grid = meta["inputs"].get("grid", {})
    for k in order[:4]:
        if grid.get(k) != axes[k].tolist():
            raise _Bad(f"axis {k} differs from the grid recorded in 'meta'")
    _check_layout(data, _expected_layout(kind, axes), "data")
    if _data_digest(axes, data) != meta["data_sha256"]:
        raise _Bad("the arrays do not match their recorded digest data_sha256 (edited?)")
    _check_values(data, axes["x_c"], "data")
    axes = {k: axes[k] for k in order}
    return Sweep(axes, data, meta)


def _fix_hint(path: Path, kind: str | None) -> str:
    which = kind if kind in SWEEP_KINDS else "length|width"
    return (f"delete {path} and run `python -m grasplib sweep {which}` (or load_sweep"
            f"({which!r}) with recompute=True) to recompute it")


def read_sweep(path: str | os.PathLike) -> Sweep:
    """Read and validate a file written by :func:`save_sweep` (``allow_pickle=False``).

    Checked: zip integrity (CRC of every member), the ``meta`` JSON, the axes against the
    recorded grid, the name, dtype and shape of every array, the digest of the arrays, value
    ranges (codes, counts, non-negative forces) and that ``x_c_max`` and ``n_success`` agree
    with the outcome codes. Whether the inputs are current is not checked here (see
    :func:`load_sweep`).

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    CorruptSweepError
        If any check fails; the message names the file, what is wrong and the fix.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no sweep cache at {path}")
    try:
        return _validate(_load_npz(path))
    except _Bad as exc:
        raise CorruptSweepError(f"{path} is not a valid sweep cache: {exc}; "
                                f"{_fix_hint(path, path.stem.removeprefix('sweep_'))}") from None


# -- progress --------------------------------------------------------------------------------

class _Progress:
    """One carriage-return status line on stderr: chunks, grasps/s and ETA."""

    def __init__(self, label: str, n_chunks: int, n_grasps: int, enabled: bool,
                 stream: TextIO | None = None):
        self.label, self.n_chunks, self.n_grasps = label, n_chunks, n_grasps
        self.enabled, self.stream = enabled, stream or sys.stderr
        self.chunks = self.grasps = self.computed = 0
        self.t0 = time.perf_counter()

    def update(self, n_grasps: int, computed: bool = True) -> None:
        self.chunks += 1
        self.grasps += n_grasps
        self.computed += n_grasps if computed else 0
        if not self.enabled:
            return
        dt = time.perf_counter() - self.t0
        rate = self.computed / dt if dt > 0 else 0.0
        left = self.n_grasps - self.grasps
        eta = f"{left / rate:5.0f} s" if rate > 0 else "    ? s"
        self.stream.write(f"\r{self.label}: {self.chunks}/{self.n_chunks} chunks, "
                          f"{self.grasps:,}/{self.n_grasps:,} grasps, {rate:,.0f} grasps/s, "
                          f"ETA {eta}, elapsed {dt:.0f} s ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


# -- running ---------------------------------------------------------------------------------

def _watch_parent(parent: int, period: float = 0.5) -> None:
    """Exit this process as soon as process ``parent`` is gone (polled every ``period`` s)."""
    while True:
        time.sleep(period)
        try:
            os.kill(parent, 0)
            alive = os.getppid() == parent or _is_alive(parent)
        except ProcessLookupError:
            alive = False
        except PermissionError:  # exists, owned by someone else: the pid was reused
            alive = False
        if not alive:
            os._exit(1)


def _is_alive(pid: int) -> bool:
    """False for a zombie (a dead parent not yet reaped), else True (Linux ``/proc``)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True  # no /proc: rely on os.kill above
    return "\nState:\tZ" not in status


def _worker_init(parent: int) -> None:
    """Pool initializer: the worker dies with the process that created the pool.

    On Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` makes the kernel kill the worker when its
    parent exits; everywhere a daemon thread also polls the parent (a killed parent cannot
    shut its pool down, and the workers would otherwise wait on their queue forever).
    """
    if sys.platform.startswith("linux") and os.getppid() == parent:
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent and not _is_alive(parent):
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="grasplib-parent-watch").start()


def _read_chunk(f: Path, chunk: _Chunk) -> dict[str, np.ndarray] | None:
    """A finished chunk from ``<out>.partial/``, or None (with a warning, file removed) if it
    is damaged or does not have the chunk's arrays, shapes, dtypes and value ranges."""
    layout = {k: (v.dtype, v.shape) for k, v in
              _empty_chunk((len(chunk.r), len(chunk.phi1), len(chunk.second)),
                           chunk.n_x).items()}
    layout |= {"n_grasps": (np.dtype(int), ()), "seconds": (np.dtype(float), ())}
    try:
        res = _load_npz(f)
        _check_layout(res, layout, "chunk")
        _check_values(res, offset_axis(chunk.n_x, chunk.dx), "chunk")
    except _Bad as exc:
        warnings.warn(f"grasplib: discarding the damaged partial result {f} ({exc}); "
                      "recomputing that chunk", SweepCacheWarning, stacklevel=4)
        f.unlink(missing_ok=True)
        return None
    return res


def _run_chunks(chunks: list[_Chunk], inputs: dict, executor: Executor | None,
                jobs: int | None, partial: Path | None,
                progress: _Progress) -> dict[tuple[int, int], dict[str, np.ndarray]]:
    """Results of every chunk, keyed by ``(i_k, i_phi1)``; finished chunks found in
    ``partial`` are reused (damaged ones recomputed), newly finished ones are written there
    as they arrive (if ``partial`` cannot be written, with a warning, the run goes on)."""
    results: dict[tuple[int, int], dict[str, np.ndarray]] = {}
    todo = []
    for c in chunks:
        f = _chunk_file(partial, c, inputs)
        res = _read_chunk(f, c) if f is not None and f.exists() else None
        if res is not None:
            results[c.i_k, c.i_phi1] = res
            progress.update(int(res["n_grasps"]), computed=False)
        else:
            todo.append(c)
    writable = [partial is not None]

    def done(c: _Chunk, res: dict[str, np.ndarray]) -> None:
        f = _chunk_file(partial, c, inputs)
        if f is not None and writable[0]:
            try:
                _atomic_savez(f, res)
            except OSError as exc:
                writable[0] = False
                warnings.warn(f"grasplib: cannot write partial results to {partial} ({exc}); "
                              "continuing without (an interrupted run will not resume)",
                              SweepCacheWarning, stacklevel=4)
        results[c.i_k, c.i_phi1] = res
        progress.update(int(res["n_grasps"]))

    if executor is None and (jobs is None or jobs == 1):
        # this process: the engine spreads each chunk over numba's threads (one if jobs=1)
        before = engine.threads()
        engine.threads(1 if jobs == 1 else None)
        try:
            for c in todo:
                done(c, _simulate_chunk(c))
        finally:
            engine.threads(before)
        return results
    own = executor is None
    # spawned, not forked: this process may already run numba's threads (a fork would copy
    # their locks; Python 3.13 warns of it)
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_worker_init,
                               initargs=(os.getpid(),),
                               mp_context=multiprocessing.get_context("spawn")) if own else executor
    futures = {}
    try:
        futures = {pool.submit(_simulate_chunk, c): c for c in todo}
        for fut in as_completed(futures):
            done(futures[fut], fut.result())
    finally:
        for fut in futures:  # after an error or Ctrl-C: drop what has not started
            fut.cancel()
        if own:
            pool.shutdown(wait=True, cancel_futures=True)
    return results


def _chunk_file(partial: Path | None, chunk: _Chunk, inputs: dict) -> Path | None:
    if partial is None:
        return None
    return partial / f"chunk_{chunk.i_k:02d}_{chunk.i_phi1:03d}_" \
                     f"{_digest({'chunk': chunk.spec(), 'inputs': inputs})[:16]}.npz"


def _assemble(chunks: list[_Chunk], results: dict, shape: tuple[int, int, int, int],
              n_x: int) -> dict[str, np.ndarray]:
    """Place the chunk arrays into ``(k_ratio, r, phi1, second[, x_c])`` arrays."""
    data = _empty_chunk(shape, n_x)
    for c in chunks:
        res = results[c.i_k, c.i_phi1]
        block = slice(c.i_phi1, c.i_phi1 + len(c.phi1))
        for k, arr in data.items():
            arr[c.i_k, :, block] = res[k]
    return data


def _geometry(kind: str, phi1: np.ndarray, second: np.ndarray) -> dict[str, np.ndarray]:
    """Rest geometry of every ``(phi1, second)`` cell, lengths in units of ``L``."""
    shape = (phi1.size, second.size)
    geo = {"phi2": np.full(shape, np.nan), "length": np.full(shape, np.nan),
           "x_box": np.full(shape, np.nan), "y_box": np.full(shape, np.nan),
           "valid": np.zeros(shape, dtype=bool)}
    for i, p1 in enumerate(phi1):
        for j, s in enumerate(second):
            f = _finger(kind, float(p1), float(s), 1.0, 0.0)
            if f is not None:
                unit = _unit(kind, f)
                geo["phi2"][i, j], geo["length"][i, j] = f.phi2, f.length / unit
                geo["x_box"][i, j], geo["y_box"][i, j] = f.x_box / unit, f.y_box / unit
                geo["valid"][i, j] = True
    return geo


def _sweep(kind: str, phi1, second, k_ratio, r, mu: float, dx: float, options: Options | None,
           executor: Executor | None, jobs: int | None, progress: bool,
           out: str | os.PathLike | None, chunk_grasps: int = CHUNK_GRASPS,
           shape: ShapeFamily | None = None, fingerprint: bool = True) -> Sweep:
    """Shared body of :func:`sweep_length` and :func:`sweep_width` (``fingerprint`` False:
    its inputs leave out the solver's fingerprint, for the fingerprint's own sweeps)."""
    check_choice("kind", kind, SWEEP_KINDS)
    check_instance("shape", shape, ShapeFamily, allow_none=True)
    chunk_grasps = check_int("chunk_grasps", chunk_grasps, 1, MAX_GRASPS)
    dx = check_positive("dx", dx, hi=1.0)
    mu = check_positive("mu", mu, allow_zero=True, hi=1e3)
    options = check_instance("options", options, Options, allow_none=True) or Options()
    check_instance("executor", executor, Executor, allow_none=True)
    if jobs is not None:
        check_int("jobs", jobs, 1, 4096)
    second_name = "phi2" if kind == "length" else "aspect"
    axes = {"k_ratio": np.asarray(_floats(k_ratio)), "r": np.asarray(_floats(r)),
            "phi1": np.asarray(_floats(phi1)), second_name: np.asarray(_floats(second))}
    for name, values in axes.items():
        if values.size == 0 or np.unique(values).size != values.size:
            raise ValueError(f"{name} must be a non-empty grid of distinct values")
        if name in ("phi1", "phi2"):
            check_array_range(f"{name} (degrees)", values, 0.0, 90.0)
        elif not np.all(np.isfinite(values) & (values > 0)):
            raise ValueError(f"{name} must be finite and positive, got {values.tolist()}")
    n_cells = math.prod(v.size for v in axes.values())
    check_count("the number of configurations", n_cells, _MAX_CELLS, "use a coarser grid")
    check_count("the number of (phi1, second) cells", axes["phi1"].size
                * axes[second_name].size, _MAX_CELLS // 10, "use a coarser grid")
    inputs = _inputs(kind, {k: v.tolist() for k, v in axes.items()}, mu, dx, options,
                     fingerprint)
    if shape is not None:  # circles keep their inputs as they were
        inputs["shape"] = shape.spec()
    geo = _geometry(kind, axes["phi1"], axes[second_name])
    half = axes["r"] * (1.0 if shape is None else shape.width_factor)  # the offsets' reach
    r_max = float(half.max())
    ok = geo["valid"]
    if ok.any():
        check_count("the number of offsets per configuration",  # n_x is stored as int16
                    (geo["x_box"][ok].max() + r_max) / dx + 1, 30_000, "use a larger dx")
    n_x = int(n_offsets(geo["x_box"][ok].max(), r_max, dx)) if ok.any() else 1
    check_count("the size of the per-position arrays (configurations x offsets)",
                n_cells * n_x, _MAX_POSITIONS, "use a coarser grid or a larger dx")
    chunks = [_Chunk(kind, i_k, int(start), float(k), tuple(axes["phi1"][start:stop].tolist()),
                     tuple(axes["r"].tolist()), tuple(axes[second_name].tolist()), mu, dx, n_x,
                     options, shape)
              for i_k, k in enumerate(axes["k_ratio"])
              for start, stop in _phi1_blocks(geo, half, dx, chunk_grasps)]
    n_grasps = _count_grasps(geo, half, dx) * axes["k_ratio"].size
    check_count("the number of grasps", n_grasps, MAX_GRASPS, "use a coarser grid or larger dx")

    out_path = None if out is None else Path(out)
    partial = None if out_path is None else _partial_dir(out_path)
    bar = _Progress(f"sweep {kind}", len(chunks), n_grasps, progress)
    t0 = time.perf_counter()
    try:
        results = _run_chunks(chunks, inputs, executor, jobs, partial, bar)
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    shape = (axes["k_ratio"].size, axes["r"].size, axes["phi1"].size, axes[second_name].size)
    data = _assemble(chunks, results, shape, n_x) | geo
    axes["x_c"] = offset_axis(n_x, dx)
    config_dims = ["k_ratio", "r", "phi1", second_name]
    dims = {k: config_dims for k in _PER_CONFIG} | {k: [*config_dims, "x_c"] for k in _PER_X}
    dims |= {k: ["phi1", second_name] for k in _GEOMETRY}
    compute = sum(float(results[c.i_k, c.i_phi1]["seconds"]) for c in chunks)
    meta = {
        "inputs": inputs,
        "dims": dims,
        "axis_order": list(axes),
        "codes": {"outcome": list(OUTCOMES), "first_contact": list(CONTACT_KINDS),
                  "fill": _CODE_FILL},
        "units": {"L": "l" if kind == "length" else "x_box", "force": "f_R L / k_T",
                  "angles": "degrees"},
        "timing": {"wall_seconds": wall, "chunk_seconds_total": compute,
                   "executor": _executor_name(executor, jobs),
                   "n_grasps": n_grasps, "n_chunks": len(chunks)},
    }
    sweep = Sweep(axes, data, meta)
    if out_path is not None:
        try:
            save_sweep(sweep, out_path)
        except OSError as exc:
            warnings.warn(SweepWriteWarning(f"grasplib: cannot write {out_path} ({exc}); the "
                                            "result is returned but not cached", out_path, exc),
                          stacklevel=3)
        else:
            shutil.rmtree(partial, ignore_errors=True)
    return sweep


def _executor_name(executor: Executor | None, jobs: int | None) -> str:
    if executor is not None:
        return type(executor).__name__
    if jobs is None:
        return f"threads({engine.threads()})"
    if jobs == 1:
        return "serial"
    return f"ProcessPoolExecutor({jobs})"


def _phi1_blocks(geo: dict[str, np.ndarray], r: np.ndarray, dx: float,
                 target: int) -> list[tuple[int, int]]:
    """Runs ``[start, stop)`` of consecutive ``phi1`` indices (per stiffness ratio): as few as
    hold at most about ``target`` grasps each, cut where they are about equal in size."""
    per_phi1 = np.array([sum(n_offsets(geo["x_box"][i][geo["valid"][i]], rn, dx).sum()
                             for rn in r) for i in range(geo["valid"].shape[0])], dtype=float)
    total = per_phi1.sum()
    m = min(per_phi1.size, max(1, math.ceil(total / target)))
    if m == per_phi1.size:
        return [(i, i + 1) for i in range(m)]
    # cut after the phi1 whose cumulative count first reaches j / m of the total
    cum = np.cumsum(per_phi1)
    cuts = sorted({int(np.searchsorted(cum, j * total / m)) + 1 for j in range(1, m)})
    edges = [0, *[c for c in cuts if 0 < c < per_phi1.size], per_phi1.size]
    return list(itertools.pairwise(edges))


def _count_grasps(geo: dict[str, np.ndarray], r: np.ndarray, dx: float) -> int:
    """Number of grasps per stiffness ratio (for the progress bar; approximate is fine)."""
    ok = geo["valid"]
    xb = geo["x_box"][ok]
    return int(sum(n_offsets(xb, rn, dx).sum() for rn in r))


def sweep_length(phi1=_PHI_GRID, phi2=_PHI_GRID, k_ratio=(0.1, 1.0, 10.0), r=(0.1, 0.5, 0.9),
                 mu: float = 2.0, dx: float = 0.01, options: Options | None = None,
                 executor: Executor | None = None, jobs: int | None = None,
                 progress: bool = True, out: str | os.PathLike | None = None,
                 chunk_grasps: int = CHUNK_GRASPS, shape: ShapeFamily | None = None) -> Sweep:
    """The link-length study (Figs 5, 6): grasp range and mean force over ``(phi1, phi2)``.

    Every length is in units of the link length ``l``: ``r`` is ``r / l``, the offsets are
    ``x_c / l = 0, dx, 2 dx, ... <= x_box / l + r / l``, forces are ``f_R l / k_T``. Each cell
    equals :func:`grasp_range` ``(Finger(phi1, phi2, k_ratio, mu), r, dx)``.

    Parameters
    ----------
    phi1, phi2 : array_like
        Rest angles (degrees, in [0, 90]); default 0, 5, ..., 90.
    k_ratio : array_like
        Stiffness ratios ``k1 / k2``.
    r : array_like
        Object radii ``r / l``.
    mu : float
        Friction coefficient.
    dx : float
        Offset step ``x_c / l``.
    options : Options, optional
        Modelling choices (see :class:`grasplib.Options`).
    executor : concurrent.futures.Executor, optional
        Where the chunks run (it is not shut down). Any ``Executor`` works: a
        ``ThreadPoolExecutor``, a ``ProcessPoolExecutor``, or a cluster's, e.g.
        ``dask.distributed.Client(...).get_executor()``. Default: a ``ProcessPoolExecutor``
        with ``jobs`` workers.
    jobs : int, optional
        Default (None): this process, the compiled engine spreading each chunk over numba's
        threads (every core). ``jobs=1``: this process, one thread. ``jobs=N > 1``: a pool of
        ``N`` worker processes, each running the engine on one thread (one mechanism per
        level: a worker never starts threads of its own).
    progress : bool
        Print a progress line (chunks done, grasps/s, ETA) on stderr.
    out : path, optional
        Save the result as a compressed npz (see :func:`save_sweep`). Finished chunks are then
        written as they arrive to ``<out without .npz>.partial/`` (each atomically, named by a
        hash of the chunk and of the inputs), so a rerun after Ctrl-C or a crash resumes; the
        directory is removed once ``out`` is written. Without ``out`` nothing is written.
    chunk_grasps : int
        About how many grasps one chunk (one task of the executor) holds; each chunk has one
        ``k_ratio`` and at least one ``phi1``. Smaller chunks spread better over many workers,
        larger ones run faster per grasp. The results do not depend on it.
    shape : ShapeFamily, optional
        The object of every cell: the shape the family derives from the circle of radius ``r``
        (e.g. ``ShapeFamily('ellipse_area', 0.5)``); offsets then run to ``x_box`` plus its
        half-width. Default: the circle itself.

    Returns
    -------
    Sweep
        Axes ``k_ratio, r, phi1, phi2, x_c``; see :class:`Sweep` for the arrays.
    """
    return _sweep("length", phi1, phi2, k_ratio, r, mu, dx, options, executor, jobs, progress,
                  out, chunk_grasps, shape)


def sweep_width(phi1=_PHI_GRID, aspect=_ASPECT_GRID, k_ratio=(0.1, 1.0, 10.0),
                r=(0.1, 0.5, 0.9), mu: float = 2.0, dx: float = 0.01,
                options: Options | None = None, executor: Executor | None = None,
                jobs: int | None = None, progress: bool = True,
                out: str | os.PathLike | None = None, chunk_grasps: int = CHUNK_GRASPS,
                shape: ShapeFamily | None = None) -> Sweep:
    """The grasper-width study (Figs 7, 8): grasp range and mean force over ``(phi1, aspect)``.

    ``aspect = y_box / x_box`` of the rest finger; the link length follows from the width,
    ``l / x_box = 1 / (cos phi1 + cos(phi1 + phi2))`` with ``phi2 = 2 (atan(aspect) - phi1)``.
    Every length is in units of ``x_box``: ``r`` is ``r / x_box``, offsets
    ``x_c / x_box = 0, dx, ... <= 1 + r / x_box``, forces ``f_R x_box / k_T``. Each cell equals
    :func:`grasp_range` ``(Finger.from_width(phi1, aspect, k_ratio, mu), r * x_box, dx,
    normalise='x_box')``. Cells whose implied ``phi2`` is outside [0, 90] deg (aspect outside
    ``tan(phi1) .. tan(phi1 + 45 deg)``) cannot be built: ``data['valid']`` is False there and
    their measures are NaN (codes -1, ``n_x`` 0).

    Parameters are those of :func:`sweep_length`, with ``aspect`` (default 0.5, 0.625, ..., 3)
    in place of ``phi2``; the result has axes ``k_ratio, r, phi1, aspect, x_c``.
    """
    return _sweep("width", phi1, aspect, k_ratio, r, mu, dx, options, executor, jobs, progress,
                  out, chunk_grasps, shape)


def load_sweep(name: str, *, path: str | os.PathLike | None = None, recompute: bool = True,
               executor: Executor | None = None, jobs: int | None = None,
               progress: bool = True, **params) -> Sweep:
    """The cached sweep ``sweep_<name>.npz``, validated, recomputed if missing, stale or corrupt.

    Lookup order (``path`` not given, see :func:`cache_paths`): from a source checkout, the
    project's ``data/``; installed as a package, the user cache directory
    (``$XDG_CACHE_HOME/grasplib``, default ``~/.cache/grasplib``), then the caches shipped in
    the package. The first file that is valid (see :func:`read_sweep`) and current is returned.
    A recomputed sweep is written to :func:`default_path` (``data/`` of a checkout, else the
    user cache directory: never into site-packages).

    Parameters
    ----------
    name : {'length', 'width'}
        Which study.
    path : path, optional
        Cache file (only this one is looked at and written).
    recompute : bool
        If no file is usable -- missing, made with other inputs (grid, ``mu``, ``dx``,
        options, grasplib version, the solver's fingerprint) or corrupt -- recompute the
        sweep (a note on stderr, or a :class:`SweepCacheWarning` for a corrupt file, says
        why) and save it; if the file cannot be written, the result is still returned, with
        a warning. If False,
        raise :class:`StaleSweepError` (:class:`CorruptSweepError` for a corrupt file)
        instead, naming the file and the fix.
    executor, jobs, progress
        As in :func:`sweep_length`, used when recomputing.
    **params
        Grid and model parameters of :func:`sweep_length` / :func:`sweep_width` (``phi1``,
        ``phi2`` or ``aspect``, ``k_ratio``, ``r``, ``mu``, ``dx``, ``options``); the defaults
        are the paper's.
    """
    check_choice("name", name, SWEEP_KINDS)
    if not isinstance(recompute, bool):
        raise TypeError(f"recompute must be True or False, got {recompute!r}")
    func = sweep_length if name == "length" else sweep_width
    candidates = [Path(path)] if path is not None else cache_paths(name)
    target = candidates[0]
    expected = _expected_inputs(name, func, params)
    reasons, corrupt = [], False
    for p in candidates:
        if not p.exists():
            reasons.append(f"{p} does not exist")
            continue
        try:
            sweep = read_sweep(p)
        except CorruptSweepError as exc:
            corrupt = True
            reasons.append(str(exc).split("; delete ")[0])
            continue
        diff = _differences(sweep.meta.get("inputs", {}), expected)
        if not diff:
            return sweep
        reasons.append(f"{p} is stale (differs in: {', '.join(diff)})")
    reason = "; ".join(reasons)
    if not recompute:
        error = CorruptSweepError if corrupt else StaleSweepError
        raise error(f"{reason}; run `python -m grasplib sweep {name}` or call "
                    f"load_sweep({name!r}) with recompute=True")
    message = f"grasplib: {reason}; recomputing the {name} sweep into {target}"
    if corrupt:
        warnings.warn(message, SweepCacheWarning, stacklevel=2)
    else:
        print(message, file=sys.stderr)
    return func(**params, executor=executor, jobs=jobs, progress=progress, out=target)


def stale_inputs(name: str, sweep: Sweep, **params) -> list[str]:
    """Which recorded inputs of ``sweep`` differ from those :func:`load_sweep` ``(name,
    **params)`` expects (grid, ``mu``, ``dx``, options, grasplib version, the solver's
    fingerprint), as
    dotted names; empty if the sweep is current."""
    check_choice("name", name, SWEEP_KINDS)
    func = sweep_length if name == "length" else sweep_width
    return _differences(sweep.meta.get("inputs", {}), _expected_inputs(name, func, params))


def _expected_inputs(name: str, func, params: dict) -> dict:
    """The ``inputs`` metadata that ``func(**params)`` would record (JSON round-tripped)."""
    sig = inspect.signature(func)
    unknown = (set(params) - set(sig.parameters)) | ({"executor", "jobs", "progress", "out",
                                                      "chunk_grasps"}
                                                     & set(params))
    if unknown:
        raise TypeError(f"unexpected sweep parameters: {sorted(unknown)}")
    bound = sig.bind_partial(**params)
    bound.apply_defaults()
    a = bound.arguments
    second = "phi2" if name == "length" else "aspect"
    grid = {"k_ratio": _floats(a["k_ratio"]), "r": _floats(a["r"]), "phi1": _floats(a["phi1"]),
            second: _floats(a[second])}
    inputs = _inputs(name, grid, a["mu"], a["dx"], a["options"] or Options())
    return json.loads(json.dumps(inputs))


