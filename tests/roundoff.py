"""Round-off between two correct code paths, and how to tell it from a mistake.

numpy picks its SIMD kernels at run time: on one CPU its vectorised ``sin``, ``cos``,
``arctan2``, ... return libm's numbers, on another (AVX-512) numbers that differ in the last
bit. The compiled kernel calls the scalar libm. So the two engine paths agree to round-off,
not bit for bit, and how far a last-bit difference travels through a grasp (Newton
iterations, event location, step-size control) is measured here rather than guessed:

* :func:`ulp_noise` moves a random share of the results of numpy's transcendental functions
  inside :mod:`grasplib.contact` (the numpy path's case equations) by one ulp, up or down:
  the perturbation another CPU applies, at a chosen rate.
* :data:`TOL` is the absolute tolerance of each float result field, :data:`FACTOR` times
  the largest spread (:data:`MEASURED`) that one-ulp noise caused on 1,500 random grasps
  (``tests/test_kernel.py``'s sample), rounded up to a power of ten. The largest spreads
  are in the travel and the angles at located events: round-off moves the bisection's last
  bracket, within ``Options.event_tol`` (1e-8 l).
* A grasp whose integer fields (outcome, first contact, number of steps) or floats beyond
  :data:`TOL` differ is *knife-edge* when round-off decides it (:func:`knife_edge`): all
  but its number of steps agree, which differs by one or two (a trial on the boundary of
  acceptance, taken on one path only: what the noise showed, in 3 of 1,500 grasps at 30 %),
  or the numpy path itself, run again on that grasp under one-ulp noise, moves it. At most
  :data:`MAX_KNIFE_EDGE` of a sample may be knife-edge; any other difference is a mistake.

Exact equality stays where it is guaranteed: the same path twice, batch against single.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

import numpy as np

from grasplib import contact as C

__all__ = ["FACTOR", "FLOAT_FIELDS", "INT_FIELDS", "MAX_EXTRA_STEPS", "MAX_KNIFE_EDGE",
           "MEASURED", "PERTURBED", "TOL", "close", "compare", "knife_edge", "ulp_noise"]

#: numpy functions whose results are moved by one ulp (those numpy dispatches to CPU-specific
#: SIMD code; sqrt and the arithmetic are correctly rounded everywhere)
PERTURBED = ("sin", "cos", "tan", "arctan2", "arcsin", "arccos", "hypot")

FLOAT_FIELDS = ("max_force", "max_force_free", "y_end", "theta1", "theta2")
INT_FIELDS = ("outcome", "first_contact", "n_steps")

#: the tolerance is this many times the largest spread that one-ulp noise caused, rounded up
#: to a power of ten
FACTOR = 100
#: absolute tolerance per float field, and the largest spread measured (numpy path against
#: itself, 1,500 grasps, noise at 3 %, 10 % and 30 %, three seeds each, on an AVX-512 CPU;
#: grasps whose integer fields moved left out): forces in k_T / l, travel in l, angles in
#: degrees
MEASURED = {"max_force": 1.4e-10, "max_force_free": 1.4e-10, "y_end": 3.6e-9,
            "theta1": 1.2e-7, "theta2": 4.8e-9}
TOL = {name: 10.0 ** np.ceil(np.log10(FACTOR * spread)) for name, spread in MEASURED.items()}
#: largest share of a sample allowed to be knife-edge (decided by round-off)
MAX_KNIFE_EDGE = 0.002
#: a knife-edge grasp may take this many steps more or fewer (seen: one)
MAX_EXTRA_STEPS = 2


class _UlpNumpy:
    """numpy, but for the functions of :data:`PERTURBED`, whose results move by one ulp
    (towards +inf or -inf at random) with probability ``rate`` per element."""

    def __init__(self, rate: float, rng: np.random.Generator):
        self._rate, self._rng = rate, rng
        for name in PERTURBED:
            setattr(self, name, self._wrap(getattr(np, name)))

    def __getattr__(self, name):
        return getattr(np, name)

    def _wrap(self, func: Callable) -> Callable:
        def perturbed(*args, **kwargs):
            out = func(*args, **kwargs)
            arr = np.asarray(out)
            hit = self._rng.random(arr.shape) < self._rate
            if not hit.any():
                return out
            up = self._rng.random(arr.shape) < 0.5
            moved = np.where(hit, np.nextafter(arr, np.where(up, np.inf, -np.inf)), arr)
            return moved if isinstance(out, np.ndarray) else moved.dtype.type(moved)

        return perturbed


@contextlib.contextmanager
def ulp_noise(rate: float, seed: int) -> Iterator[None]:
    """Within the block, the numpy path's case equations (:mod:`grasplib.contact`) see
    transcendental results moved by one ulp at ``rate`` (0-1), seeded."""
    real = C.np
    C.np = _UlpNumpy(rate, np.random.default_rng(seed))
    try:
        yield
    finally:
        C.np = real


def close(a, b, field: str) -> np.ndarray:
    """Mask of the entries where float field ``field`` of two results agrees within
    :data:`TOL` (NaN agrees with NaN, infinities with themselves)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    with np.errstate(invalid="ignore"):
        near = np.abs(a - b) <= TOL[field]
    return near | (a == b) | (np.isnan(a) & np.isnan(b))


def compare(got, want) -> np.ndarray:
    """Indices of the grasps where two BatchResults differ beyond round-off: an integer field
    unequal or a float field outside :data:`TOL`."""
    bad = np.zeros(np.asarray(want.outcome).shape, dtype=bool)
    for name in INT_FIELDS:
        bad |= np.asarray(getattr(got, name)) != np.asarray(getattr(want, name))
    for name in FLOAT_FIELDS:
        bad |= ~close(getattr(got, name), getattr(want, name), name)
    return np.nonzero(bad)[0]


def _steps_only(got, want, idx: np.ndarray) -> np.ndarray:
    """Mask over ``idx``: the grasps whose results agree within round-off but for the number
    of steps, by at most :data:`MAX_EXTRA_STEPS` (a trial on the boundary of acceptance or
    of the event's last bracket, taken on one path and not on the other)."""
    same = np.ones(idx.size, dtype=bool)
    for name in ("outcome", "first_contact"):
        same &= np.asarray(getattr(got, name))[idx] == np.asarray(getattr(want, name))[idx]
    for name in FLOAT_FIELDS:
        same &= close(np.asarray(getattr(got, name))[idx], np.asarray(getattr(want, name))[idx],
                      name)
    steps = np.abs(np.asarray(got.n_steps)[idx] - np.asarray(want.n_steps)[idx])
    return same & (steps <= MAX_EXTRA_STEPS)


def knife_edge(got, want, idx: np.ndarray, run: Callable[[np.ndarray], object],
               seeds: tuple[int, ...] = (11, 12, 13, 14), rate: float = 0.3) -> np.ndarray:
    """Which of the grasps ``idx`` (where ``got`` and ``want`` differ) round-off decides.

    Either only the number of steps differs (:func:`_steps_only`), or the numpy path itself,
    ``run(sub)`` on those grasps, moves them beyond round-off under one-ulp noise for one of
    ``seeds``. Returns a boolean mask over ``idx``."""
    idx = np.asarray(idx)
    edge = _steps_only(got, want, idx)
    rest = np.nonzero(~edge)[0]
    if rest.size == 0:
        return edge
    plain = run(idx[rest])
    for seed in seeds:
        with ulp_noise(rate, seed):
            noisy = run(idx[rest])
        edge[rest[compare(noisy, plain)]] = True
    return edge
