"""Design your own gripper: the rest angles and stiffness ratio that suit a grasping task.

A *task* is a distribution of objects the gripper must pick up: a range (or samples) of object
radii ``r`` and of lateral offsets ``x_c`` of the object from the grasper centreline, both in
units of the link length ``l``, and the friction coefficient ``mu``. :func:`optimise` searches
the rest angles ``phi1, phi2`` (degrees, each in [0, 90]) and the stiffness ratio ``k1/k2`` (log
scale) for the design that grasps the largest share of the task, subject to a designer's
constraints, and compares it with the paper's design A and with the best cell of the shipped
5-degree grid.

How the objective is evaluated
------------------------------
The search runs on a fixed set of ``(r, x_c)`` points: the first ``points`` of a scrambled
Sobol sequence (``scipy.stats.qmc.Sobol``, seeded by ``seed``) mapped onto the ranges, or the
samples the task gives. Every design is simulated at the same points (common random numbers),
so two designs are compared on identical objects and the search is deterministic for a seed.
All designs of a search stage and all points are solved in one call of
:func:`grasplib.simulate_batch`. Sobol points are not independent, so no binomial interval
applies to a rate on them; the rates that are reported come from independent random points
(:meth:`Task.sample`, one stream for the re-score and another for the validation, both apart
from the Sobol set), with 95 % Wilson intervals (:mod:`grasplib.stats`).

* ``success_rate``: the (weighted) share of points whose grasp succeeds (an enveloping grasp or
  a link-1 wrap; a solver failure counts as a failure and is counted in the result).
* ``mean_force``: the (weighted) mean, over the successful points, of the peak contact force of
  each grasp, ``f_R l / k_T`` (the paper's normalisation, ``k_T = k1 k2 / (k1 + k2)``).
* ``travel``: the *reaction travel*, the least robot travel after first contact, over the
  task's points, before a finger reaches the deflection limit (pressed against the robot's
  face or the other finger), in ``l``. Two things bound it, both read from the engine's
  results: (a) a grasp that ends at the limit (outcome ``deflection_limit``) travelled
  ``BatchResult.y_end`` since first contact; (b) a grasp whose first contact is on link 1
  (``first_contact == 'link1'``) is decided at once (``y_end = 0``) and the robot must stop
  there: pushed on, link 1 lies flat after at most the height of joint 2 above the face,
  ``l sin(phi1)``. The travel is the smallest of these (``inf`` when neither occurs). It is
  the least warning the robot gets before a finger hits the face: the paper's objection to its
  flat configuration C (travel about ``0.09 l``), and it rules out fingers lying flat.

How the search works
--------------------
Success rate on a fixed point set is piecewise constant in the design (it only changes when a
point changes outcome), so gradients are zero almost everywhere and a gradient-based local
optimiser stalls on the first plateau. The search is therefore derivative-free:

1. a coarse grid, ``phi1, phi2`` in steps of 15 deg and 5 values of ``log10(k1/k2)`` across the
   allowed range;
2. design A and the shortlisted cells of the 5-degree grid (the baselines) join the candidates;
3. a multi-start pattern search: around each centre, the 26 neighbours of the
   ``(phi1, phi2, log10 k)`` cube at the current step are evaluated, then the step halves
   (7.5, 3.75, 1.875, 0.94 deg; a quarter of the coarse log-step for ``k``). The centres are
   the best 3 feasible designs so far by success rate and the 3 of lowest mean force within
   :data:`SEARCH_TIE` of the best rate;
4. the leading candidates (the best 16 by success rate on the search's points, the 4 gentlest
   within :data:`SEARCH_TIE` of the best, the best grid cells and the baselines) are re-scored
   on ``rescore_points`` iid points (default 16 times ``points``), on common random numbers;
5. the final rule, on that sample: the feasible candidate of highest rate is the top; a
   candidate whose rate cannot be told from the top's (the 95 % paired interval of the
   difference includes zero) ties with it, and among the tied the lowest mean force wins (then
   the longer reaction travel). Where that is not the top, the top is named as the runner-up.
   A fixed ``tie`` (a share) replaces the interval by a tolerance;
6. validation: the optimum, design A and the grid cell are scored on ``validation_points``
   fresh iid points (another stream), with the optimum's paired differences; the result says
   whether another of them grasps significantly more.

The result also names the constraints that decide the answer (:attr:`DesignResult.binding`).
A finite task (samples and fixed values only) is scored exactly on its own points at every
stage: its rates have no sampling error. The Pareto set is every feasible design that no
other evaluated feasible design beats in both success rate and mean force on the search's
points.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ._checks import (
    K1_RANGE,
    K_RATIO_RANGE,
    LENGTH_RANGE,
    MU_MAX,
    R_OVER_L_MAX,
    check_array_range,
    check_instance,
    check_int,
    check_positive,
    check_range,
    check_real,
)
from .geometry import K_LINK1, Finger
from .simulate import O_LIMIT, O_SOLVER_FAILURE, Options, simulate_batch

__all__ = [
    "Task",
    "Design",
    "DesignResult",
    "optimise",
    "evaluate",
    "pareto_front",
    "grid_designs",
    "rest_extent",
    "PAPER_A",
    "DEFAULT_MIN_TRAVEL",
    "DEFAULT_TIE",
    "SEARCH_TIE",
    "RESCORE_FACTOR",
    "STREAM_RESCORE",
    "STREAM_VALIDATION",
    "Validation",
]

#: The paper's optimum design A (length parameterisation): phi1, phi2 (deg), k1/k2.
PAPER_A = (25.0, 45.0, 0.1)
#: Default smallest reaction travel (link lengths): about 32 mm at the 127 mm prototype.
DEFAULT_MIN_TRAVEL = 0.25
#: Default tie rule of the final choice: None, success rates count as equal when their paired
#: difference on the re-score sample is within its 95 % interval (a share, e.g. 0.01, makes it
#: a fixed tolerance instead).
DEFAULT_TIE = None
#: The tolerance that steers the pattern search on the search's points (the centres are the
#: best designs by success rate and by the lowest force within this much of the best).
SEARCH_TIE = 0.01
#: Independent random streams of :meth:`Task.sample` (the search's Sobol set is seeded apart).
STREAM_RESCORE, STREAM_VALIDATION = 1, 2
#: Default size of the re-score and validation samples, as a multiple of ``points``.
RESCORE_FACTOR = 16
#: Designs re-scored: the best by success rate on the search's points, and a few by force.
_N_RESCORE, _N_RESCORE_FORCE, _N_RESCORE_GRID = 16, 4, 4
_MAX_POINTS = 100_000
_MAX_IID_POINTS = 1_000_000
_COARSE_STEP = 15.0  # deg
_N_STARTS = 3
_N_LEVELS = 4
_N_GRID_SHORTLIST = 16
_N_GRID_BATCHES = 6
_KEY_DIGITS = 6


# -- the task --------------------------------------------------------------------------------

def _coordinate(name: str, value, lo: float, open_lo: bool):
    """One task coordinate as ``('fixed', v)``, ``('range', lo, hi)`` or ``('samples', a)``."""
    if isinstance(value, tuple):
        if len(value) != 2:
            raise ValueError(f"{name} as a tuple must be a range (low, high), got {value!r}")
        a, b = (check_real(f"{name}[{i}]", v) for i, v in enumerate(value))
        check_array_range(name, np.array([a, b]), lo, R_OVER_L_MAX, open_lo=open_lo)
        if b < a:
            raise ValueError(f"{name} range must have low <= high, got {value!r}")
        return ("range", a, b) if b > a else ("fixed", a)
    if isinstance(value, (list, np.ndarray)):
        arr = check_array_range(name, value, lo, R_OVER_L_MAX, open_lo=open_lo)
        if arr.ndim != 1 or arr.size == 0:
            raise ValueError(f"{name} samples must be a non-empty 1-d array, got shape "
                             f"{arr.shape}")
        return ("samples", arr)
    v = check_real(name, value)
    check_array_range(name, np.array([v]), lo, R_OVER_L_MAX, open_lo=open_lo)
    return ("fixed", v)


@dataclass(frozen=True, eq=False)
class Task:
    """What the gripper has to grasp: object radii and offsets (in link lengths) and friction.

    Parameters
    ----------
    radius : float, (low, high) tuple, or 1-d array
        Object radius ``r / l``: one value, a uniform range (a tuple), or samples (a list or
        array). Every radius must be in ``(0, 1000]``.
    offset : float, (low, high) tuple, or 1-d array
        Lateral offset ``x_c / l`` of the object centre from the grasper centreline (the
        position error), in ``[0, 1000]``; same forms as ``radius``. Offsets are one-sided, as
        in the paper: the gripper is symmetric, so ``x_c`` in ``[0, 1.2]`` stands for a position
        error of +-1.2 l.
    mu : float
        Friction coefficient between finger and object, in ``[0, 1000]``.
    weights : 1-d array, optional
        Non-negative weights of the samples (only with sample arrays; same length).
    length_mm : float, optional
        Link length in millimetres, set by :meth:`from_physical`; results are then also
        reported in millimetres.
    k1 : float, optional
        Absolute base-joint stiffness in N m / rad; mean forces are then also reported in
        newtons (``k2 = k1 / (k1/k2)`` follows the design's ratio).

    Notes
    -----
    When both coordinates are sample arrays they are paired (same length). When only one is,
    each sample is paired with a Sobol draw of the other. Ranges are sampled by a 2-d scrambled
    Sobol sequence (see :meth:`points`).

    Raises
    ------
    TypeError
        If a value is not a real number (or array of them).
    ValueError
        If a value is out of range, a range has low > high, or samples and weights do not match.
    """

    radius: object
    offset: object
    mu: float = 2.0
    weights: object = None
    length_mm: float | None = None
    k1: float | None = None
    _r: tuple = field(init=False, repr=False)
    _x: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "_r", _coordinate("radius", self.radius, 0.0, open_lo=True))
        set_(self, "_x", _coordinate("offset", self.offset, 0.0, open_lo=False))
        set_(self, "mu", check_positive("mu", self.mu, allow_zero=True, hi=MU_MAX))
        if self.length_mm is not None:
            set_(self, "length_mm", check_range("length_mm", self.length_mm, *LENGTH_RANGE))
        if self.k1 is not None:
            set_(self, "k1", check_range("k1 (N m/rad)", self.k1, *K1_RANGE))
        sizes = [c[1].size for c in (self._r, self._x) if c[0] == "samples"]
        if len(sizes) == 2 and sizes[0] != sizes[1]:
            raise ValueError(f"radius and offset samples are paired and must have the same "
                             f"length, got {sizes[0]} and {sizes[1]}")
        if self.weights is not None:
            if not sizes:
                raise ValueError("weights need sample arrays of radius or offset (ranges are "
                                 "sampled uniformly)")
            w = check_array_range("weights", self.weights, 0.0, math.inf)
            if w.shape != (sizes[0],):
                raise ValueError(f"weights must have one value per sample ({sizes[0]}), got "
                                 f"shape {w.shape}")
            if not w.sum() > 0:
                raise ValueError("weights must not all be zero")
            set_(self, "weights", w)

    @classmethod
    def from_physical(cls, radius_mm, offset_mm, link_mm: float, mu: float = 2.0,
                      k1: float | None = None, weights=None) -> Task:
        """A task given in millimetres (``k1`` in N m / rad for forces in newtons).

        ``radius_mm`` and ``offset_mm`` take the same forms as ``radius`` and ``offset`` (a
        value, a ``(low, high)`` tuple, or samples) and are divided by ``link_mm``.

        >>> t = Task.from_physical(radius_mm=(10, 30), offset_mm=(0, 40), link_mm=60)
        >>> t.radius, t.offset
        ((0.16666666666666666, 0.5), (0.0, 0.6666666666666666))
        """
        link_mm = check_range("link_mm", link_mm, *LENGTH_RANGE)

        def scale(name, v):
            if isinstance(v, tuple):
                return tuple(check_real(f"{name}[{i}]", a) / link_mm for i, a in enumerate(v))
            if isinstance(v, (list, np.ndarray)):
                return check_array_range(name, v, -math.inf, math.inf) / link_mm
            return check_real(name, v) / link_mm

        return cls(scale("radius_mm", radius_mm), scale("offset_mm", offset_mm), mu=mu,
                   weights=weights, length_mm=link_mm, k1=k1)

    # -- unit conversion --------------------------------------------------------------------
    def to_l(self, mm) -> float:
        """A length in millimetres in units of the link length (needs ``length_mm``)."""
        return check_real("mm", mm) / self._need_mm()

    def to_mm(self, lengths):
        """Lengths in link lengths as millimetres (needs ``length_mm``)."""
        return np.asarray(lengths, dtype=float) * self._need_mm()

    def _need_mm(self) -> float:
        if self.length_mm is None:
            raise ValueError("this task has no link length: build it with Task.from_physical "
                             "(or pass length_mm)")
        return self.length_mm

    def force_newtons(self, force, k_ratio):
        """Normalised forces ``f_R l / k_T`` in newtons (needs ``k1`` and ``length_mm``).

        ``k_T = k1 / (1 + k1/k2)``; ``force * k_T / l`` with ``l`` in metres.
        """
        if self.k1 is None:
            raise ValueError("this task has no k1: pass k1 (N m/rad) for forces in newtons")
        k_t = self.k1 / (1.0 + np.asarray(k_ratio, dtype=float))
        return np.asarray(force, dtype=float) * k_t / (self._need_mm() / 1000.0)

    # -- sampling -----------------------------------------------------------------------------
    @property
    def n_samples(self) -> int | None:
        """Number of given samples (None when both coordinates are ranges or values)."""
        for c in (self._r, self._x):
            if c[0] == "samples":
                return int(c[1].size)
        return None

    def points(self, n: int = 256, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The fixed point set ``(r, x_c, w)`` on which designs are compared.

        Ranges are mapped from the first ``n`` points of a scrambled 2-d Sobol sequence
        (``scipy.stats.qmc.Sobol(d=2, scramble=True, seed=seed)``; ``n`` a power of two keeps
        its balance); with sample arrays the points are the samples (``n`` is then ignored) and
        ``w`` their normalised weights. Weights ``w`` sum to 1.

        Raises ``ValueError`` if ``n`` is not an integer in ``[1, 100000]``.
        """
        from scipy.stats import qmc

        n = check_int("n (points)", n, 1, _MAX_POINTS)
        seed = check_int("seed", seed, 0, 2**63 - 1)
        m = self.n_samples or n
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # Sobol balance for n not 2**k
            u = qmc.Sobol(d=2, scramble=True, seed=seed).random(m)
        cols = []
        for c, uu in zip((self._r, self._x), u.T, strict=True):
            if c[0] == "samples":
                cols.append(c[1].copy())
            elif c[0] == "range":
                cols.append(c[1] + (c[2] - c[1]) * uu)
            else:
                cols.append(np.full(m, c[1]))
        w = (np.full(m, 1.0) if self.weights is None else np.asarray(self.weights, float))
        return cols[0], cols[1], w / w.sum()

    @property
    def is_finite(self) -> bool:
        """True when the task is a finite set of points (samples and fixed values, no range):
        its success rate is then computed exactly on those points, without sampling."""
        return all(c[0] != "range" for c in (self._r, self._x))

    def sample(self, n: int, seed: int = 0, stream: int = STREAM_RESCORE
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``n`` independent random points ``(r, x_c, w)`` of the task (``w = 1/n`` each).

        Ranges are drawn uniformly, samples with their weights (with replacement), from
        ``numpy.random.default_rng(SeedSequence(seed, spawn_key=(stream,)))``: each ``stream``
        (:data:`STREAM_RESCORE`, :data:`STREAM_VALIDATION`, ...) is independent of the others
        and of the Sobol set of :meth:`points`, which ``scipy`` seeds with ``seed`` itself.
        Paired samples are drawn as pairs.

        Raises ``ValueError`` if ``n`` is not an integer in ``[1, 1000000]`` or ``stream`` not
        a positive integer.
        """
        n = check_int("n (points)", n, 1, _MAX_IID_POINTS)
        seed = check_int("seed", seed, 0, 2**63 - 1)
        stream = check_int("stream", stream, 1, 2**31)
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(stream,)))
        m = self.n_samples
        pick = None
        if m is not None:
            p = None if self.weights is None else self.weights / self.weights.sum()
            pick = rng.choice(m, size=n, p=p)
        cols = []
        for c in (self._r, self._x):
            if c[0] == "samples":
                cols.append(c[1][pick])
            elif c[0] == "range":
                cols.append(rng.uniform(c[1], c[2], n))
            else:
                cols.append(np.full(n, c[1]))
        return cols[0], cols[1], np.full(n, 1.0 / n)

    def describe(self) -> str:
        """One line: the task in link lengths (and millimetres when known)."""
        def fmt(c, scale=1.0, unit=""):
            if c[0] == "range":
                return f"{c[1] * scale:.3g}..{c[2] * scale:.3g}{unit}"
            if c[0] == "fixed":
                return f"{c[1] * scale:.3g}{unit}"
            return f"{c[1].size} samples ({c[1].min() * scale:.3g}..{c[1].max() * scale:.3g}" \
                   f"{unit})"

        text = f"r/l = {fmt(self._r)}, x_c/l = {fmt(self._x)}, mu = {self.mu:g}"
        if self.length_mm is not None:
            s = self.length_mm
            text += (f" (l = {s:g} mm: r = {fmt(self._r, s, ' mm')}, "
                     f"x_c = {fmt(self._x, s, ' mm')})")
        return text


# -- one design, its measures ----------------------------------------------------------------

def rest_extent(phi1, phi2):
    """Width and height of the rest finger from the base joint, in link lengths.

    The outermost point of the finger (joint 2 or the tip) from the centreline, and the highest
    above the robot's face: ``max(cos phi1, x_box)`` and ``max(sin phi1, y_box)``. They equal
    the paper's bounding box ``(x_box, y_box)`` whenever the tip is the outermost and highest
    point (as for A); the gripper is twice as wide (two mirrored fingers).
    """
    p1 = np.radians(np.asarray(phi1, dtype=float))
    q2 = p1 + np.radians(np.asarray(phi2, dtype=float))
    j2x, j2y = np.cos(p1), np.sin(p1)
    return np.maximum(j2x, j2x + np.cos(q2)), np.maximum(j2y, j2y + np.sin(q2))


@dataclass(frozen=True)
class Design:
    """One evaluated design and its measures on the task's points.

    ``phi1, phi2`` in degrees, ``k_ratio = k1/k2``; ``success_rate`` in [0, 1];
    ``mean_force`` mean peak ``f_R l / k_T`` over the successes (NaN if none); ``travel`` the
    reaction travel in ``l`` (``inf`` if no point reaches the deflection limit); ``width`` and
    ``height`` the rest extent in ``l`` (see :func:`rest_extent`); ``feasible`` whether it meets
    the constraints of the search; ``label`` says where it comes from. ``ci_low, ci_high``:
    the 95 % Wilson interval of ``success_rate`` where it was estimated on ``n_points``
    independent points (equal to the rate on a finite task, computed exactly; NaN on the
    search's Sobol points, which are not independent).
    """

    phi1: float
    phi2: float
    k_ratio: float
    success_rate: float
    mean_force: float
    travel: float
    width: float
    height: float
    feasible: bool
    label: str = ""
    n_solver_failures: int = 0
    ci_low: float = math.nan  #: 95 % interval of ``success_rate`` (NaN: not an iid estimate)
    ci_high: float = math.nan
    n_points: int = 0  #: points ``success_rate`` was estimated on

    def finger(self, mu: float = 2.0, length: float = 1.0, k1: float | None = None) -> Finger:
        """The design as a :class:`grasplib.Finger`."""
        return Finger(self.phi1, self.phi2, self.k_ratio, mu, length=length, k1=k1)

    def as_dict(self) -> dict:
        """JSON-ready fields (``inf`` and NaN as None)."""
        out = {}
        for k, v in self.__dict__.items():
            if isinstance(v, float) and not math.isfinite(v):
                v = None
            out[k] = v
        return out


def _key(p1: float, p2: float, lk: float) -> tuple[float, float, float]:
    return (round(p1, _KEY_DIGITS), round(p2, _KEY_DIGITS), round(lk, _KEY_DIGITS))


def evaluate(designs, task: Task, *, points: int = 256, seed: int = 0,
             options: Options | None = None, stream: int | None = None
             ) -> dict[str, np.ndarray]:
    """Measures of many designs on the task's points, in one batch.

    Parameters
    ----------
    designs : array_like, shape (n, 3)
        Rows ``(phi1, phi2, k_ratio)``, angles in degrees.
    task : Task
        The task.
    points, seed : int
        Size of the point set and its seed.
    options : Options, optional
        Modelling choices of the engine.
    stream : int, optional
        None (default): the Sobol set of :meth:`Task.points`. An integer: ``points``
        independent random points of that stream (:meth:`Task.sample`), and the result also
        has each rate's 95 % Wilson interval (``ci_low``, ``ci_high``) and ``success``, each
        design's outcome at each point (shape ``(n, points)``), for paired comparisons
        (:func:`grasplib.stats.paired_difference`).

    Returns
    -------
    dict of ndarray
        ``success_rate``, ``mean_force`` (NaN without successes), ``travel`` (``inf`` when no
        point reaches the deflection limit), ``n_solver_failures``; one entry per design.
    """
    from .stats import wilson_interval

    check_instance("task", task, Task)
    d = _check_designs(designs)
    if stream is None:
        r, x, w = task.points(points, seed)
        return _evaluate(d, task.mu, r, x, w, options)
    r, x, w = task.sample(points, seed, stream)
    out = _outcomes(d, task.mu, r, x, options)
    m = _measures(out, w)
    ci = np.array([wilson_interval(int(k), len(r)) for k in out["success"].sum(axis=1)])
    return {**m, "ci_low": ci[:, 0], "ci_high": ci[:, 1], "success": out["success"]}


def _check_designs(designs) -> np.ndarray:
    """``designs`` as an ``(n, 3)`` float array of ``(phi1, phi2, k_ratio)``, checked."""
    from ._checks import check_real_array

    d = check_real_array("designs", designs)
    if d.ndim != 2 or d.shape[1] != 3:
        raise ValueError(f"designs must have shape (n, 3) (phi1, phi2, k_ratio), got {d.shape}")
    check_array_range("designs phi1 (degrees)", d[:, 0], 0.0, 90.0)
    check_array_range("designs phi2 (degrees)", d[:, 1], 0.0, 90.0)
    check_array_range("designs k_ratio (k1/k2)", d[:, 2], *K_RATIO_RANGE)
    return d


def _outcomes(d: np.ndarray, mu: float, r: np.ndarray, x: np.ndarray,
              options: Options | None) -> dict[str, np.ndarray]:
    """Every design of ``d`` at every point ``(r, x)``, one :func:`simulate_batch` call:
    ``success`` and ``force`` (peak ``f_R l / k_T``, 0 where it fails) per design and point,
    ``travel`` and ``n_solver_failures`` per design."""
    n, m = len(d), len(r)
    res = simulate_batch(np.repeat(d[:, 0], m), np.repeat(d[:, 1], m), np.repeat(d[:, 2], m),
                         mu, np.tile(r, n), np.tile(x, n), options=options)
    ok = res.success.reshape(n, m)
    force = np.where(ok, np.nan_to_num(res.max_force.reshape(n, m)), 0.0)
    limit = res.outcome.reshape(n, m) == O_LIMIT
    travel = np.where(limit, res.y_end.reshape(n, m), np.inf).min(axis=1)
    on_link1 = (res.first_contact.reshape(n, m) == K_LINK1).any(axis=1)
    travel = np.where(on_link1, np.minimum(travel, np.sin(np.radians(d[:, 0]))), travel)
    fails = (res.outcome.reshape(n, m) == O_SOLVER_FAILURE).sum(axis=1)
    return {"success": ok, "force": force, "travel": travel, "n_solver_failures": fails}


def _measures(out: dict[str, np.ndarray], w: np.ndarray) -> dict[str, np.ndarray]:
    """Success rate and mean force (weights ``w``) from :func:`_outcomes`."""
    ok, force = out["success"], out["force"]
    wsum = (ok * w).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(wsum > 0, (force * w).sum(axis=1) / np.where(wsum > 0, wsum, 1.0),
                        np.nan)
    return {"success_rate": wsum, "mean_force": mean, "travel": out["travel"],
            "n_solver_failures": out["n_solver_failures"]}


def _evaluate(d: np.ndarray, mu: float, r: np.ndarray, x: np.ndarray, w: np.ndarray,
              options: Options | None) -> dict[str, np.ndarray]:
    """Every design of ``d`` at every point ``(r, x)``: one :func:`simulate_batch` call."""
    if len(d) == 0:
        empty = np.zeros(0)
        return {"success_rate": empty, "mean_force": empty, "travel": empty,
                "n_solver_failures": np.zeros(0, dtype=int)}
    return _measures(_outcomes(d, mu, r, x, options), w)


# -- ranking ---------------------------------------------------------------------------------

def _order(sr: np.ndarray, mf: np.ndarray, tr: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Indices best first: success rate, then lower mean force, then longer travel, then the
    design's coordinates (so that ties break deterministically)."""
    f = np.where(np.isfinite(mf), mf, np.inf)
    return np.lexsort((d[:, 2], d[:, 1], d[:, 0], -np.minimum(tr, 1e9), np.round(f, 9),
                       -np.round(sr, 12)))


def _select(sr: np.ndarray, mf: np.ndarray, tr: np.ndarray, d: np.ndarray,
            candidates: np.ndarray, tie: float) -> np.ndarray:
    """``candidates`` (indices) ordered by the optimiser's rule: the designs whose success rate
    is within ``tie`` of the best candidate's come first, lowest mean force first (then longer
    travel, then the coordinates); the others follow in :func:`_order`."""
    candidates = np.asarray(candidates, dtype=int)
    if candidates.size == 0:
        return candidates
    order = candidates[_order(sr[candidates], mf[candidates], tr[candidates], d[candidates])]
    top = sr[order[0]]
    near = order[sr[order] >= top - tie - 1e-12]
    f = np.where(np.isfinite(mf[near]), mf[near], np.inf)
    near = near[np.lexsort((d[near, 2], d[near, 1], d[near, 0], -np.minimum(tr[near], 1e9),
                            -np.round(sr[near], 12), np.round(f, 9)))]
    rest = order[sr[order] < top - tie - 1e-12]
    return np.concatenate([near, rest])


def pareto_front(success_rate, mean_force) -> np.ndarray:
    """Indices of the non-dominated designs (higher success rate, lower mean force).

    A design is dominated when another has a success rate at least as high and a mean force at
    least as low, one of them strictly. Designs without successes (NaN force) are left out.
    Returned in order of increasing success rate.
    """
    sr = np.asarray(success_rate, dtype=float)
    mf = np.asarray(mean_force, dtype=float)
    idx = np.nonzero(np.isfinite(mf) & (sr > 0))[0]
    # sort by success rate descending, then force ascending; sweep keeping the running minimum
    idx = idx[np.lexsort((mf[idx], -sr[idx]))]
    keep, best = [], math.inf
    for i in idx:
        if mf[i] < best:
            keep.append(i)
            best = mf[i]
    return np.array(keep[::-1], dtype=int)


# -- the result ------------------------------------------------------------------------------

@dataclass
class Validation:
    """The optimum, design A and the best grid cell re-scored on a fresh sample.

    Attributes
    ----------
    designs : dict of str to Design
        ``'optimum'``, ``'A'``, ``'grid'`` (those present) with their measures and 95 %
        intervals on the validation sample.
    difference : dict of str to (float, float, float)
        For ``'A'`` and ``'grid'``: the optimum's success rate minus theirs on the same points,
        ``(mean, low, high)``, the 95 % paired interval (:func:`grasplib.stats.paired_difference`).
    n_points, seed, stream : int
        The sample: ``Task.sample(n_points, seed, stream)``, a stream the search and the
        re-score never drew from (a finite task is scored exactly on its own points: then
        ``exact``).
    best : str
        ``'optimum'``, or the design that grasps significantly more (its interval above zero).
    ok : bool
        True when no other design is significantly better than the optimum.
    message : str
        One sentence: the verdict.
    exact : bool
    """

    designs: dict[str, Design]
    difference: dict[str, tuple[float, float, float]]
    n_points: int
    seed: int
    stream: int
    best: str
    ok: bool
    message: str
    exact: bool = False

    def as_dict(self) -> dict:
        """JSON-ready fields."""
        return {"designs": {k: v.as_dict() for k, v in self.designs.items()},
                "difference": {k: list(v) for k, v in self.difference.items()},
                "n_points": self.n_points, "seed": self.seed, "stream": self.stream,
                "best": self.best, "ok": self.ok, "message": self.message,
                "exact": self.exact}


@dataclass
class DesignResult:
    """What :func:`optimise` found.

    Attributes
    ----------
    finger : Finger or None
        The best feasible design (with the task's ``mu``; ``None`` if no design evaluated was
        feasible: ``ok`` is then False and ``message`` says why).
    success_rate, mean_force, travel : float
        Its measures (see :func:`evaluate`; travel in ``l``).
    best : Design or None
        The same as a :class:`Design` (with width and height).
    pareto : list of Design
        Feasible designs trading success rate against mean force (non-dominated), in order of
        increasing success rate.
    baseline : dict of str to Design
        ``'A'``: the paper's design A; ``'grid'``: the best feasible cell of the shipped
        5-degree grid for this task (missing if the cache could not be read); both evaluated on
        the same points (flagged infeasible when they break a constraint).
    evaluated : dict of str to ndarray
        Every design evaluated (``phi1``, ``phi2``, ``k_ratio``, ``success_rate``,
        ``mean_force``, ``travel``, ``width``, ``height``, ``feasible``, ``stage``).
    task : Task
    constraints : dict
        ``max_width``, ``max_height``, ``min_travel`` (``l``) and ``k_ratio`` bounds.
    n_points, seed : int
        The point set.
    n_grasps : int
        Grasps simulated.
    n_solver_failures : int
        Grasps whose equilibrium could not be followed (counted as failures).
    seconds : float
        Wall time of the search.
    ok : bool
    message : str
    success_ci : (float, float)
        95 % interval of the optimum's success rate on the re-score sample.
    runner_up : Design or None
        The candidate with the highest success rate on the re-score sample, where the tie rule
        chose a gentler design whose rate it cannot tell from it; None when the optimum is
        that design.
    rescored : dict of str to ndarray
        The candidates re-scored (``phi1``, ``phi2``, ``k_ratio``, ``success_rate``,
        ``ci_low``, ``ci_high``, ``mean_force``, ``travel``, ``feasible``, and ``diff_low``,
        ``diff_high``: the 95 % paired interval of the highest rate minus each).
    rescore_points, validation_points : int
        Sizes of the re-score and validation samples.
    validation : Validation or None
        The optimum, A and the grid cell on a fresh sample (None without a feasible design).
    binding : list of str
        The constraints that decide the answer: each bound of the search box the optimum sits
        on, and each constraint that a design one final search step away breaks.
    """

    finger: Finger | None
    success_rate: float
    mean_force: float
    travel: float
    best: Design | None
    pareto: list[Design]
    baseline: dict[str, Design]
    evaluated: dict[str, np.ndarray]
    task: Task
    constraints: dict
    n_points: int
    seed: int
    n_grasps: int
    n_solver_failures: int
    seconds: float
    ok: bool = True
    message: str = ""
    success_ci: tuple[float, float] = (math.nan, math.nan)
    runner_up: Design | None = None
    rescored: dict[str, np.ndarray] = field(default_factory=dict)
    rescore_points: int = 0
    validation_points: int = 0
    validation: Validation | None = None
    binding: list[str] = field(default_factory=list)

    # -- physical units ---------------------------------------------------------------------
    def physical(self, design: Design | None = None) -> dict:
        """Lengths of a design (default the optimum) in mm and its mean force in N, when the
        task knows them (``length_mm``, ``k1``); an empty dict otherwise."""
        d = self.best if design is None else design
        out: dict = {}
        if d is None or self.task.length_mm is None:
            return out
        s = self.task.length_mm
        out["link_mm"] = s
        out["width_mm"] = d.width * s
        out["height_mm"] = d.height * s
        out["travel_mm"] = d.travel * s if math.isfinite(d.travel) else None
        if self.task.k1 is not None and math.isfinite(d.mean_force):
            out["mean_force_N"] = float(self.task.force_newtons(d.mean_force, d.k_ratio))
            out["k1_Nm_per_rad"] = self.task.k1
            out["k2_Nm_per_rad"] = self.task.k1 / d.k_ratio
        return out

    def as_dict(self) -> dict:
        """JSON-ready summary (no per-design arrays)."""
        return {
            "ok": self.ok, "message": self.message, "task": self.task.describe(),
            "best": None if self.best is None else self.best.as_dict(),
            "physical": self.physical(),
            "baseline": {k: {**v.as_dict(), "physical": self.physical(v)}
                         for k, v in self.baseline.items()},
            "pareto": [p.as_dict() for p in self.pareto],
            "constraints": {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                            for k, v in self.constraints.items()},
            "n_points": self.n_points, "seed": self.seed, "n_designs":
            int(self.evaluated["phi1"].size), "n_grasps": self.n_grasps,
            "n_solver_failures": self.n_solver_failures, "seconds": self.seconds,
            "success_ci": _json_floats(self.success_ci),
            "runner_up": None if self.runner_up is None else self.runner_up.as_dict(),
            "rescore_points": self.rescore_points,
            "validation_points": self.validation_points,
            "validation": None if self.validation is None else self.validation.as_dict(),
            "binding": list(self.binding),
        }

    def summary(self) -> str:
        """A few lines of text: the optimum, its measures, the baselines, the time taken."""
        lines = [f"task: {self.task.describe()}"]
        if not self.ok:
            lines.append(f"no design found: {self.message}")
        rows = ([("optimum", self.best)] if self.best is not None else []) + [
            (f"baseline {k}", v) for k, v in self.baseline.items()]
        if self.runner_up is not None:
            rows.insert(1, ("higher rate", self.runner_up))
        for name, d in rows:
            travel = "inf" if not math.isfinite(d.travel) else f"{d.travel:.3f}"
            text = (f"{name:<12} phi1 = {d.phi1:6.2f} deg, phi2 = {d.phi2:6.2f} deg, "
                    f"k1/k2 = {d.k_ratio:.3g}: success {_rate_text(d)}, mean "
                    f"force {d.mean_force:.3f} f_R l/k_T, travel {travel} l"
                    + ("" if d.feasible else " (infeasible)"))
            ph = self.physical(d)
            if ph:
                text += (f"; {ph['width_mm']:.0f} mm wide, {ph['height_mm']:.0f} mm high"
                         + (f", {ph['mean_force_N']:.3g} N" if "mean_force_N" in ph else ""))
            lines.append(text)
        if self.binding:
            lines.append("decided by: " + "; ".join(self.binding))
        v = self.validation
        if v is not None:
            lines.append(f"validation on {v.n_points:,} fresh points (stream {v.stream}"
                         + (", exact" if v.exact else "") + "):")
            for name, d in v.designs.items():
                diff = v.difference.get(name)
                lines.append(f"  {name:<8} success {_rate_text(d)}" + (
                    "" if diff is None else f"; optimum minus it {100 * diff[0]:+.2f} "
                    f"[{100 * diff[1]:+.2f}, {100 * diff[2]:+.2f}] points"))
            lines.append(f"  {v.message}")
        lines.append(f"{self.evaluated['phi1'].size} designs x {self.n_points} points "
                     f"(seed {self.seed}), {len(self.rescored.get('phi1', []))} re-scored on "
                     f"{self.rescore_points:,} = {self.n_grasps:,} grasps, "
                     f"{self.n_solver_failures} solver failures, {self.seconds:.1f} s")
        return "\n".join(lines)


def _rate_text(d: Design) -> str:
    """``'61.2 % [60.4, 62.0]'``: a rate and its 95 % interval when it has one."""
    text = f"{100 * d.success_rate:5.1f} %"
    if math.isfinite(d.ci_low) and d.ci_high > d.ci_low:
        text += f" [{100 * d.ci_low:.1f}, {100 * d.ci_high:.1f}]"
    return text


def _json_floats(values) -> list:
    return [None if not math.isfinite(v) else float(v) for v in values]


# -- the search ------------------------------------------------------------------------------

class _Pool:
    """Every design evaluated so far (deduplicated) and its measures."""

    def __init__(self, task, r, x, w, options, limits, progress):
        self.task, self.r, self.x, self.w, self.options = task, r, x, w, options
        self.max_width, self.max_height, self.min_travel = limits
        self.progress = progress
        self.keys: dict[tuple, int] = {}
        self.rows: list[list[float]] = []
        self.stage: list[str] = []
        self.measures: dict[str, list] = {k: [] for k in ("success_rate", "mean_force",
                                                          "travel", "n_solver_failures")}
        self.n_grasps = 0

    def geometric_ok(self, d: np.ndarray) -> np.ndarray:
        wd, ht = rest_extent(d[:, 0], d[:, 1])
        return (wd <= self.max_width + 1e-12) & (ht <= self.max_height + 1e-12)

    def add(self, designs: np.ndarray, stage: str, keep_infeasible: bool = False) -> None:
        """Evaluate the designs not seen before (geometrically infeasible ones are skipped
        unless ``keep_infeasible``: baselines are reported whatever they break)."""
        new, seen = [], set()
        for p1, p2, k in designs:
            key = _key(p1, p2, math.log10(k))
            if key in self.keys or key in seen:
                continue
            seen.add(key)
            new.append((p1, p2, k))
        d = np.array(new, dtype=float).reshape(-1, 3)
        if not keep_infeasible and len(d):
            d = d[self.geometric_ok(d)]
        if self.progress is not None:
            self.progress(f"{stage}: {len(d)} designs x {len(self.r)} points")
        m = _evaluate(d, self.task.mu, self.r, self.x, self.w, self.options)
        self.n_grasps += len(d) * len(self.r)
        for i, row in enumerate(d):
            self.keys[_key(row[0], row[1], math.log10(row[2]))] = len(self.rows)
            self.rows.append(list(row))
            self.stage.append(stage)
            for k in self.measures:
                self.measures[k].append(m[k][i])

    def arrays(self) -> dict[str, np.ndarray]:
        d = np.array(self.rows, dtype=float).reshape(-1, 3)
        out = {"phi1": d[:, 0], "phi2": d[:, 1], "k_ratio": d[:, 2]}
        out.update({k: np.array(v, dtype=float) for k, v in self.measures.items()})
        out["n_solver_failures"] = out["n_solver_failures"].astype(int)
        out["width"], out["height"] = rest_extent(d[:, 0], d[:, 1])
        out["feasible"] = self.geometric_ok(d) & (out["travel"] >= self.min_travel)
        out["stage"] = np.array(self.stage, dtype=object)
        return out

    def design(self, i: int, label: str = "") -> Design:
        a = self.arrays()
        return Design(float(a["phi1"][i]), float(a["phi2"][i]), float(a["k_ratio"][i]),
                      float(a["success_rate"][i]), float(a["mean_force"][i]),
                      float(a["travel"][i]), float(a["width"][i]), float(a["height"][i]),
                      bool(a["feasible"][i]), label or str(a["stage"][i]),
                      int(a["n_solver_failures"][i]))

    def index(self, p1: float, p2: float, k: float) -> int:
        return self.keys[_key(p1, p2, math.log10(k))]

    def ranked_feasible(self, tie: float = 0.0, among=None) -> np.ndarray:
        """Feasible designs (of ``among``, default all) best first by :func:`_select`."""
        a = self.arrays()
        d = np.c_[a["phi1"], a["phi2"], a["k_ratio"]]
        cand = np.nonzero(a["feasible"])[0]
        if among is not None:
            cand = np.intersect1d(cand, np.asarray(list(among), dtype=int))
        return _select(a["success_rate"], a["mean_force"], a["travel"], d, cand, tie)


def _grid_shortlist(task: Task, r: np.ndarray, x: np.ndarray, w: np.ndarray,
                    k_bounds: tuple[float, float], pool: _Pool) -> np.ndarray:
    """The cells of the shipped 5-degree length sweep most likely to suit the task.

    Each cell's success rate on the points is estimated from the cached outcomes at the
    nearest cached radius and offset; the geometrically feasible cells (with ``k1/k2``
    within bounds) are returned as ``(phi1, phi2, k_ratio)`` rows, best estimate first, to be
    re-simulated on the task's points with the task's ``mu``. Empty if no cache can be read.
    """
    from .simulate import OUTCOMES as names
    from .simulate import SUCCESS_OUTCOMES
    from .sweep import cache_paths, read_sweep

    path = next((p for p in cache_paths("length") if p.is_file()), None)
    if path is None:
        return np.zeros((0, 3))
    try:
        sw = read_sweep(path)
    except Exception:  # noqa: BLE001 - a baseline is optional; a bad cache is reported by load_sweep
        return np.zeros((0, 3))
    ax = sw.axes
    i_r = np.abs(ax["r"][:, None] - r[None, :]).argmin(axis=0)
    i_x = np.rint(x / (ax["x_c"][1] - ax["x_c"][0])).astype(int)
    inside = i_x < ax["x_c"].size
    i_x = np.minimum(i_x, ax["x_c"].size - 1)
    ok_codes = [names.index(o) for o in SUCCESS_OUTCOMES]
    code = sw.data["outcome"][:, i_r, :, :, i_x]  # (points, k, phi1, phi2) after fancy index
    ok = np.isin(code, ok_codes) & inside[:, None, None, None]
    est = np.tensordot(w, ok.astype(float), axes=(0, 0))  # (k, phi1, phi2)
    kk, p1, p2 = np.meshgrid(ax["k_ratio"], ax["phi1"], ax["phi2"], indexing="ij")
    cells = np.c_[p1.ravel(), p2.ravel(), kk.ravel()]
    allowed = ((cells[:, 2] >= k_bounds[0] * (1 - 1e-9)) & (cells[:, 2] <= k_bounds[1] *
               (1 + 1e-9)) & pool.geometric_ok(cells))
    est = est.ravel()
    order = np.lexsort((cells[:, 2], cells[:, 1], cells[:, 0], -est))
    return cells[order[allowed[order]]]


def _neighbours(centre: np.ndarray, step: np.ndarray, lo: np.ndarray,
                hi: np.ndarray) -> np.ndarray:
    """The 3 x 3 x 3 cube around ``centre`` (in ``(phi1, phi2, log10 k)``), clipped."""
    offs = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"))
    pts = centre + offs.reshape(3, -1).T * step
    return np.clip(pts, lo, hi)


def optimise(task: Task, *, k_ratio: tuple[float, float] = (0.01, 100.0),
             max_width: float | None = None, max_height: float | None = None,
             min_travel: float = DEFAULT_MIN_TRAVEL, points: int = 256, seed: int = 0,
             tie: float | None = DEFAULT_TIE, options: Options | None = None,
             baselines: bool = True, rescore_points: int | None = None,
             validation_points: int | None = None,
             progress: Callable[[str], None] | None = None) -> DesignResult:
    """The rest angles and stiffness ratio that grasp the largest share of a task.

    Parameters
    ----------
    task : Task
        Object radii and offsets (in link lengths) and friction.
    k_ratio : (float, float)
        Bounds of ``k1/k2``, searched on a log scale (each in ``[1e-6, 1e6]``; equal bounds fix
        the ratio).
    max_width : float, optional
        Largest rest width of one finger from the centreline, in ``l`` (the paper's ``x_box``
        when the tip is the outermost point; see :func:`rest_extent`). None: no limit.
    max_height : float, optional
        Largest rest height above the robot's face, in ``l`` (``y_box``). None: no limit.
    min_travel : float
        Smallest reaction travel, in ``l`` (see the module docstring): every grasp of the task
        that runs into the deflection limit must have travelled at least this far after first
        contact. 0 switches the constraint off. Default :data:`DEFAULT_MIN_TRAVEL`.
    points : int
        Size of the Sobol point set the search runs on (ignored for finite tasks).
    seed : int
        Seed of the Sobol set and of the re-score and validation samples: the same seed gives
        the same result.
    tie : float or None
        How the final choice treats close success rates. None (default): a candidate whose
        rate the re-score sample cannot tell from the highest (the 95 % paired interval of
        the difference includes zero) counts as equal, and among those the lowest mean force
        wins (the paper's "largest range, then lowest force"); the design with the highest
        rate is then named in ``runner_up``. A share (e.g. 0.01) is a fixed tolerance
        instead; 0 ranks by success rate alone.
    options : Options, optional
        Modelling choices of the engine.
    baselines : bool
        Also evaluate design A and the shortlisted 5-degree grid cells (they join the
        candidates).
    rescore_points : int, optional
        Size of the iid sample on which the leading candidates are re-scored and the optimum
        chosen (default ``RESCORE_FACTOR * points``).
    validation_points : int, optional
        Size of the fresh iid sample on which the optimum, A and the grid cell are compared at
        the end (default ``RESCORE_FACTOR * points``).
    progress : callable, optional
        Called with one line of text before each stage.

    Returns
    -------
    DesignResult
        The optimum, its measures and interval, the Pareto set, the baselines, the validation
        and every design evaluated. If no evaluated design meets the constraints, ``ok`` is
        False, ``finger`` None and ``message`` says which constraint to relax.

    Raises
    ------
    TypeError
        If ``task`` is not a :class:`Task`, or a number is not a real number.
    ValueError
        If a bound or setting is out of range (the message names it).
    """
    t0 = time.perf_counter()
    check_instance("task", task, Task)
    check_instance("options", options, Options, allow_none=True)
    if not isinstance(k_ratio, (tuple, list)) or len(k_ratio) != 2:
        raise TypeError(f"k_ratio must be a (low, high) pair, got {k_ratio!r}")
    k_lo = check_range("k_ratio[0] (k1/k2)", k_ratio[0], *K_RATIO_RANGE)
    k_hi = check_range("k_ratio[1] (k1/k2)", k_ratio[1], *K_RATIO_RANGE)
    if k_hi < k_lo:
        raise ValueError(f"k_ratio must have low <= high, got {tuple(k_ratio)!r}")
    w_max = math.inf if max_width is None else check_positive("max_width", max_width, hi=2.0)
    h_max = math.inf if max_height is None else check_positive("max_height", max_height,
                                                               hi=2.0)
    t_min = check_positive("min_travel", min_travel, allow_zero=True, hi=100.0)
    points = check_int("points", points, 1, _MAX_POINTS)
    seed = check_int("seed", seed, 0, 2**63 - 1)
    if tie is not None:
        tie = check_range("tie", tie, 0.0, 1.0)
    if not isinstance(baselines, bool):
        raise TypeError(f"baselines must be True or False, got {baselines!r}")
    n_rescore = check_int("rescore_points", RESCORE_FACTOR * points if rescore_points is None
                          else rescore_points, 2, _MAX_IID_POINTS)
    n_valid = check_int("validation_points", RESCORE_FACTOR * points
                        if validation_points is None else validation_points, 2,
                        _MAX_IID_POINTS)
    r, x, w = task.points(points, seed)
    pool = _Pool(task, r, x, w, options, (w_max, h_max, t_min), progress)

    # 1. coarse grid
    lk_lo, lk_hi = math.log10(k_lo), math.log10(k_hi)
    angles = np.arange(0.0, 90.0 + 1e-9, _COARSE_STEP)
    logs = np.linspace(lk_lo, lk_hi, 5) if lk_hi > lk_lo else np.array([lk_lo])
    g1, g2, g3 = np.meshgrid(angles, angles, logs, indexing="ij")
    pool.add(np.c_[g1.ravel(), g2.ravel(), 10 ** g3.ravel()], "coarse grid")

    # 2. baselines (candidates too)
    base_rows: dict[str, int] = {}
    grid_rows: list[int] = []
    if baselines:
        a = np.array([PAPER_A], dtype=float)
        pool.add(a, "baseline A", keep_infeasible=True)
        base_rows["A"] = pool.index(*PAPER_A)
        cells = _grid_shortlist(task, r, x, w, (k_lo, k_hi), pool)
        # in order of the cache's estimate, batches of cells until one meets the constraints;
        # the grid baseline is the best of them by success rate on the search's points
        for start in range(0, min(len(cells), _N_GRID_BATCHES * _N_GRID_SHORTLIST),
                           _N_GRID_SHORTLIST):
            batch = cells[start:start + _N_GRID_SHORTLIST]
            pool.add(batch, "5-deg grid")
            grid_rows = [pool.index(*c) for c in cells[:start + _N_GRID_SHORTLIST]]
            ranked = pool.ranked_feasible(0.0, among=grid_rows)
            if len(ranked):
                base_rows["grid"] = int(ranked[0])
                grid_rows = ranked.tolist()
                break

    # 3. multi-start pattern search in (phi1, phi2, log10 k)
    lo = np.array([0.0, 0.0, lk_lo])
    hi = np.array([90.0, 90.0, lk_hi])
    dlog = (lk_hi - lk_lo) / 4 if lk_hi > lk_lo else 0.0
    step = np.array([_COARSE_STEP / 2, _COARSE_STEP / 2, dlog / 2])
    last_step = step
    for level in range(_N_LEVELS):
        # the best by success rate, and the gentlest within SEARCH_TIE of the best
        centres = list(dict.fromkeys([*pool.ranked_feasible()[:_N_STARTS].tolist(),
                                      *pool.ranked_feasible(SEARCH_TIE)[:_N_STARTS].tolist()]))
        if not centres:
            break
        a = pool.arrays()
        cand = np.concatenate([_neighbours(np.array([a["phi1"][i], a["phi2"][i],
                                                      math.log10(a["k_ratio"][i])]),
                                           step, lo, hi) for i in centres])
        cand[:, 2] = 10 ** cand[:, 2]
        pool.add(cand, f"pattern search {level + 1} (step {step[0]:g} deg)")
        last_step = step
        step = step / 2

    # 4. the leading candidates re-scored on a large iid sample; the choice is made there
    arr = pool.arrays()
    feas = np.nonzero(arr["feasible"])[0]
    front = feas[pareto_front(arr["success_rate"][feas], arr["mean_force"][feas])]
    pareto = [pool.design(int(i)) for i in front]
    constraints = {"max_width": w_max, "max_height": h_max, "min_travel": t_min,
                   "k_ratio_min": k_lo, "k_ratio_max": k_hi, "tie": tie}
    cand = list(dict.fromkeys([*pool.ranked_feasible()[:_N_RESCORE].tolist(),
                               *pool.ranked_feasible(SEARCH_TIE)[:_N_RESCORE_FORCE].tolist(),
                               *grid_rows[:_N_RESCORE_GRID], *base_rows.values()]))
    if not any(arr["feasible"][i] for i in cand):
        common = _common(pool, pareto, {k: pool.design(i, label=k) for k, i in
                                        base_rows.items()}, task, constraints, r, seed)
        return DesignResult(finger=None, success_rate=math.nan, mean_force=math.nan,
                            travel=math.nan, best=None, ok=False,
                            message=("no design evaluated meets the constraints (max_width, "
                                     "max_height, min_travel): relax one of them"),
                            seconds=time.perf_counter() - t0, **common)
    if progress is not None:
        progress(f"re-score: {len(cand)} designs x {n_rescore} points")
    rs = _score(pool, [_row(arr, i) for i in cand], task, seed, STREAM_RESCORE, n_rescore,
                [arr["travel"][i] for i in cand])
    i_best, i_top, rs["diff_low"], rs["diff_high"] = _choose(rs, tie)
    best = _design(rs, i_best, "optimum")
    runner_up = None if i_top == i_best else _design(rs, i_top, "higher rate")
    baseline = {k: _design(rs, cand.index(i), k) for k, i in base_rows.items()}

    # 5. what decides the answer, and the check on a fresh sample
    binding = _binding(pool, best, last_step, lo, hi, (k_lo, k_hi))
    if progress is not None:
        progress(f"validation: {1 + len(baseline)} designs x {n_valid} points")
    validation = _validate(pool, task, seed, n_valid, {"optimum": best, **baseline})
    common = _common(pool, pareto, baseline, task, constraints, r, seed)
    message = ("" if best.success_rate > 0 else "no feasible design grasps any point of the "
               "task: the constraints leave only designs that always fail")
    if not validation.ok:
        message = (message + " " if message else "") + validation.message
    return DesignResult(finger=best.finger(task.mu), success_rate=best.success_rate,
                        mean_force=best.mean_force, travel=best.travel, best=best,
                        seconds=time.perf_counter() - t0, message=message,
                        success_ci=(best.ci_low, best.ci_high), runner_up=runner_up,
                        rescored={k: v for k, v in rs.items() if k != "success"},
                        rescore_points=rs["n_points"], validation_points=validation.n_points,
                        validation=validation, binding=binding, **common)


def _row(arr: dict[str, np.ndarray], i: int) -> tuple[float, float, float]:
    """``(phi1, phi2, k_ratio)`` of design ``i`` of an evaluated-designs table."""
    return float(arr["phi1"][i]), float(arr["phi2"][i]), float(arr["k_ratio"][i])


def _common(pool: _Pool, pareto, baseline, task, constraints, r, seed) -> dict:
    """The fields every :class:`DesignResult` has (filled in at the end of the search)."""
    arr = pool.arrays()
    return dict(pareto=pareto, baseline=baseline, evaluated=arr, task=task,
                constraints=constraints, n_points=len(r), seed=seed,
                n_grasps=pool.n_grasps, n_solver_failures=int(arr["n_solver_failures"].sum()))


def _score(pool: _Pool, rows, task: Task, seed: int, stream: int, n: int,
           travel_before) -> dict[str, np.ndarray]:
    """Designs ``rows`` on ``n`` iid points of the stream (a finite task: exactly, on its own
    points): rates with their 95 % intervals, mean forces, reaction travel (the least over
    these points and ``travel_before``), feasibility, and each point's ``success``."""
    from .stats import wilson_interval

    exact = task.is_finite
    r, x, w = (pool.r, pool.x, pool.w) if exact else task.sample(n, seed, stream)
    d = np.array(rows, dtype=float).reshape(-1, 3)
    out = _outcomes(d, task.mu, r, x, pool.options)
    pool.n_grasps += d.shape[0] * len(r)
    m = _measures(out, w)
    travel = np.minimum(m["travel"], np.asarray(travel_before, dtype=float))
    if exact:
        ci_lo = ci_hi = m["success_rate"]
    else:
        ci = np.array([wilson_interval(int(k), len(r)) for k in out["success"].sum(axis=1)])
        ci_lo, ci_hi = ci[:, 0], ci[:, 1]
    wd, ht = rest_extent(d[:, 0], d[:, 1])
    return {"phi1": d[:, 0], "phi2": d[:, 1], "k_ratio": d[:, 2],
            "success_rate": m["success_rate"], "ci_low": ci_lo, "ci_high": ci_hi,
            "mean_force": m["mean_force"], "travel": travel, "width": wd, "height": ht,
            "feasible": pool.geometric_ok(d) & (travel >= pool.min_travel),
            "n_solver_failures": m["n_solver_failures"], "success": out["success"],
            "weights": w, "n_points": len(r), "exact": exact, "stream": stream}


def _design(sc: dict, i: int, label: str) -> Design:
    """Row ``i`` of a :func:`_score` table as a :class:`Design`."""
    return Design(float(sc["phi1"][i]), float(sc["phi2"][i]), float(sc["k_ratio"][i]),
                  float(sc["success_rate"][i]), float(sc["mean_force"][i]),
                  float(sc["travel"][i]), float(sc["width"][i]), float(sc["height"][i]),
                  bool(sc["feasible"][i]), label, int(sc["n_solver_failures"][i]),
                  float(sc["ci_low"][i]), float(sc["ci_high"][i]), int(sc["n_points"]))


def _differences(sc: dict, i: int) -> np.ndarray:
    """``(mean, low, high)`` of design ``i``'s success minus each design's, per design (an
    exact task: the rate difference, zero width)."""
    from .stats import paired_difference

    ok = sc["success"].astype(float)
    if sc["exact"]:
        dr = sc["success_rate"][i] - sc["success_rate"]
        return np.c_[dr, dr, dr]
    return np.array([paired_difference(ok[i], ok[j]) for j in range(ok.shape[0])])


def _choose(sc: dict, tie: float | None) -> tuple[int, int, np.ndarray, np.ndarray]:
    """The optimum of the re-scored candidates and the candidate of highest rate, with the
    paired interval of the highest rate minus each candidate's.

    The top is the feasible candidate of highest rate (then lower force, longer travel, the
    coordinates). A feasible candidate ties with it when the interval of the difference
    includes zero (``tie`` None) or the difference is at most ``tie``; the optimum is the tied
    candidate of lowest mean force.
    """
    d = np.c_[sc["phi1"], sc["phi2"], sc["k_ratio"]]
    feas = np.nonzero(sc["feasible"])[0]
    sr, mf, tr = sc["success_rate"], sc["mean_force"], sc["travel"]
    i_top = int(feas[_order(sr[feas], mf[feas], tr[feas], d[feas])[0]])
    diff = _differences(sc, i_top)
    if tie is None:
        tied = feas[(diff[feas, 1] <= 1e-12) | (diff[feas, 0] <= 1e-12)]
    else:
        tied = feas[diff[feas, 0] <= tie + 1e-12]
    f = np.where(np.isfinite(mf[tied]), mf[tied], np.inf)
    order = np.lexsort((d[tied, 2], d[tied, 1], d[tied, 0], -np.minimum(tr[tied], 1e9),
                        -np.round(sr[tied], 12), np.round(f, 9)))
    return int(tied[order[0]]), i_top, diff[:, 1], diff[:, 2]


def _binding(pool: _Pool, best: Design, step: np.ndarray, lo: np.ndarray, hi: np.ndarray,
             k_bounds: tuple[float, float]) -> list[str]:
    """The constraints that decide ``best``: the bounds of the search box it sits on; a width
    or height limit that a design one final search step away breaks; the reaction travel when
    an evaluated design with less travel grasps more (by over :data:`SEARCH_TIE`, on the
    search's points)."""
    out = []
    centre = np.array([best.phi1, best.phi2, math.log10(best.k_ratio)])
    names = ("phi1", "phi2", "k1/k2")
    for j, (name, v) in enumerate(zip(names, centre, strict=True)):
        if lo[j] == hi[j]:
            continue
        for end, bound in (("lower", lo[j]), ("upper", hi[j])):
            if abs(v - bound) < 1e-9:
                shown = f"{10 ** bound:g}" if j == 2 else f"{bound:g} deg"
                out.append(f"{name} at the {end} bound of the search ({shown})")
    nb = _neighbours(centre, step, lo, hi)
    nb[:, 2] = 10 ** nb[:, 2]
    wd, ht = rest_extent(nb[:, 0], nb[:, 1])
    if np.any(wd > pool.max_width + 1e-12):
        out.append(f"max_width ({pool.max_width:g} l; the optimum's width {best.width:.3f} l)")
    if np.any(ht > pool.max_height + 1e-12):
        out.append(f"max_height ({pool.max_height:g} l; the optimum's height "
                   f"{best.height:.3f} l)")
    if pool.min_travel > 0:  # designs with less travel that grasp more
        a = pool.arrays()
        own = a["success_rate"][pool.index(best.phi1, best.phi2, best.k_ratio)]
        short = (a["travel"] < pool.min_travel) & pool.geometric_ok(
            np.c_[a["phi1"], a["phi2"], a["k_ratio"]])
        if np.any(short & (a["success_rate"] > own + SEARCH_TIE)):
            j = int(np.flatnonzero(short)[np.argmax(a["success_rate"][short])])
            out.append(f"min_travel ({pool.min_travel:g} l; the optimum's reaction travel "
                       f"{best.travel:.3f} l): designs with less travel grasp more, up to "
                       f"{100 * a['success_rate'][j]:.1f} % against "
                       f"{100 * own:.1f} % on the search's points (phi1 "
                       f"{a['phi1'][j]:g} deg, phi2 {a['phi2'][j]:g} deg, k1/k2 "
                       f"{a['k_ratio'][j]:.2g}, travel {a['travel'][j]:.3f} l)")
    return out


def _validate(pool: _Pool, task: Task, seed: int, n: int, designs: dict[str, Design]
              ) -> Validation:
    """The designs on a fresh sample (:data:`STREAM_VALIDATION`), the optimum first, with
    the paired interval of the optimum's rate minus each other's."""
    rows = [(d.phi1, d.phi2, d.k_ratio) for d in designs.values()]
    sc = _score(pool, rows, task, seed, STREAM_VALIDATION, n, [d.travel for d in
                                                                designs.values()])
    names = list(designs)
    out = {k: _design(sc, j, k) for j, k in enumerate(names)}
    diff = _differences(sc, 0)
    difference = {k: tuple(float(v) for v in diff[j]) for j, k in enumerate(names) if j}
    better = [k for k, v in difference.items() if v[2] < 0]
    how = "exactly, on the task's points" if sc["exact"] else (
        f"on {sc['n_points']:,} fresh points")
    if better:
        k = min(better, key=lambda b: difference[b][0])
        lo_, hi_ = -difference[k][2], -difference[k][1]
        message = (f"{_NAMES.get(k, k)} grasps more than the optimum {how}: by "
                   f"{100 * -difference[k][0]:.1f} percentage points (95 % interval "
                   f"{100 * lo_:.1f} to {100 * hi_:.1f})")
        best = k
    else:
        message = (f"{how}, no other design compared grasps significantly more than the "
                   "optimum")
        best = "optimum"
    return Validation(designs=out, difference=difference, n_points=int(sc["n_points"]),
                      seed=seed, stream=STREAM_VALIDATION, best=best, ok=not better,
                      message=message[0].upper() + message[1:], exact=bool(sc["exact"]))


_NAMES = {"A": "design A", "grid": "the best grid cell"}


def grid_designs(step: float = 5.0, k_ratios: Sequence[float] = (0.1, 1.0, 10.0)) -> np.ndarray:
    """All ``(phi1, phi2, k_ratio)`` cells of a regular grid (``step`` in degrees)."""
    step = check_positive("step", step, hi=90.0)
    ang = np.round(np.arange(0.0, 90.0 + 1e-9, step), 10)
    g1, g2, g3 = np.meshgrid(ang, ang, np.asarray(k_ratios, dtype=float), indexing="ij")
    return np.c_[g1.ravel(), g2.ravel(), g3.ravel()]
