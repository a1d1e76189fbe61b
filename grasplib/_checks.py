"""Input validation shared by the public entry points.

Every check names the parameter and its valid range. Wrong *types* raise ``TypeError``
(booleans and strings are not numbers, even though ``float()`` accepts them); wrong *values*
raise ``ValueError``.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = [
    "check_real",
    "check_range",
    "check_positive",
    "check_int",
    "check_real_array",
    "check_array_range",
    "check_choice",
    "check_instance",
    "broadcast_named",
    "check_count",
    "K_RATIO_RANGE",
    "MU_MAX",
    "LENGTH_RANGE",
    "K1_RANGE",
    "R_OVER_L_MAX",
    "ASPECT_MAX",
    "valid_aspects",
]


def _fmt(x: float) -> str:
    """A bound as printed in messages (``inf`` for infinity)."""
    return "inf" if x == math.inf else f"{x:g}"


def _interval(lo: float, hi: float, open_lo: bool = False) -> str:
    """``[lo, hi]``, ``(lo, hi]`` or ``[lo, inf)`` as printed in messages."""
    return f"{'(' if open_lo else '['}{_fmt(lo)}, {_fmt(hi)}{')' if hi == math.inf else ']'}"


def check_real(name: str, value) -> float:
    """Return ``float(value)`` if ``value`` is a real number, else raise ``TypeError``.

    Python and numpy integers and floats (and 0-d numeric arrays) are accepted; ``bool``,
    ``str``, ``bytes``, ``None`` and everything else are not.

    Parameters
    ----------
    name : str
        Parameter name used in the message.
    value : object
        The value to check.

    Returns
    -------
    float
        The value as a Python float (it may still be NaN or infinite).
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    return float(value)


def check_range(name: str, value, lo: float, hi: float) -> float:
    """Return ``float(value)`` if it is a finite real number in ``[lo, hi]``.

    Raises ``TypeError`` for a non-number and ``ValueError`` for a value out of range.
    """
    v = check_real(name, value)
    if not math.isfinite(v) or v < lo or v > hi:
        raise ValueError(f"{name} must be a finite number in [{_fmt(lo)}, {_fmt(hi)}], "
                         f"got {value!r}")
    return v


def check_positive(name: str, value, allow_zero: bool = False, hi: float = math.inf) -> float:
    """Return ``float(value)`` if it is finite, positive (or zero when allowed) and ``<= hi``.

    Raises ``TypeError`` for a non-number and ``ValueError`` for a value out of range.
    """
    bound = _interval(0.0, hi, open_lo=not allow_zero)
    v = check_real(name, value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero) or v > hi:
        raise ValueError(f"{name} must be a finite number in {bound}, got {value!r}")
    return v


def check_int(name: str, value, lo: int, hi: int) -> int:
    """Return ``int(value)`` if it is an integer (not a bool) in ``[lo, hi]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    if value < lo or value > hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


def check_real_array(name: str, value) -> np.ndarray:
    """``value`` as a float array; ``TypeError`` unless its elements are real numbers.

    Boolean, string, bytes and object arrays (and ``None``) are rejected.
    """
    if value is None or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a real number or an array of them, got {value!r}")
    a = np.asarray(value)
    if a.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers, got an array of dtype {a.dtype} "
                        f"({value!r})")
    return a.astype(float)


def check_array_range(name: str, value, lo: float, hi: float,
                      open_lo: bool = False) -> np.ndarray:
    """Array version of :func:`check_range` (``hi`` may be ``inf``; ``open_lo`` excludes ``lo``).

    Returns the values as a float array; raises ``TypeError`` for non-numeric input and
    ``ValueError`` (naming the first offending value) for anything not finite or out of range.
    """
    a = check_real_array(name, value)
    low_bad = (a <= lo) if open_lo else (a < lo)
    bad = ~np.isfinite(a) | low_bad | (a > hi)
    if np.any(bad):
        first = float(a.ravel()[int(np.argmax(bad.ravel()))])
        raise ValueError(f"{name} must be finite and in {_interval(lo, hi, open_lo)}, "
                         f"got {first!r}"
                         + (f" (one of {a.size} values)" if a.size > 1 else ""))
    return a


def check_choice(name: str, value, allowed: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of the strings ``allowed``.

    Raises ``TypeError`` for a non-string and ``ValueError`` for an unknown string.
    """
    if not isinstance(value, str):
        raise TypeError(f"{name} must be one of {allowed}, got {type(value).__name__} "
                        f"{value!r}")
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    return value


def check_instance(name: str, value, cls: type, allow_none: bool = False):
    """Return ``value`` if it is an instance of ``cls`` (or ``None`` when allowed)."""
    if (value is None and allow_none) or isinstance(value, cls):
        return value
    expected = f"a {cls.__module__.split('.')[0]}.{cls.__name__}" + (" or None" if allow_none
                                                                     else "")
    raise TypeError(f"{name} must be {expected}, got {type(value).__name__} {value!r}")


def broadcast_named(**arrays: np.ndarray) -> list[np.ndarray]:
    """``np.broadcast_arrays`` of the keyword arrays, with their names in the error.

    Raises ``ValueError`` listing every parameter with its shape when they do not broadcast.
    """
    try:
        return list(np.broadcast_arrays(*arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{k} {np.shape(v)}" for k, v in arrays.items() if np.ndim(v))
        raise ValueError(f"array arguments must broadcast to one shape, got {shapes}") from None


def check_count(what: str, n: float, limit: int, fix: str) -> int:
    """Refuse a computation of ``n`` items above ``limit`` (a grid that can only be a mistake).

    Parameters
    ----------
    what : str
        What is counted (e.g. ``"object positions (x_c_max / dx + 1)"``).
    n : float
        The count (may be a float, possibly huge or infinite, computed before allocating).
    limit : int
        Largest accepted count.
    fix : str
        How to bring the count down (names the parameter, e.g. ``"use a larger dx"``).
    """
    if not n <= limit:  # also catches NaN
        raise ValueError(f"{what} would be {n:.3g}, more than the limit {limit:,}: {fix}")
    return int(n)


#: Accepted ranges of the physical parameters (anything outside can only be a mistake).
K_RATIO_RANGE = (1e-6, 1e6)   # k1 / k2
MU_MAX = 1e3                  # friction coefficient
LENGTH_RANGE = (1e-9, 1e9)    # link length or rest width, any unit
K1_RANGE = (1e-12, 1e12)      # base stiffness, N m / rad (keeps forces in newtons finite)
R_OVER_L_MAX = 1e3            # object radius and offset, in link lengths
ASPECT_MAX = 1e3              # y_box / x_box of the width parameterisation


def valid_aspects(phi1: float) -> str:
    """The aspects ``y_box / x_box`` that give ``phi2`` in [0, 90] deg for ``phi1`` (text)."""
    if phi1 >= 90.0:
        return "no aspect is valid for phi1 = 90 deg (the finger lies on the centreline)"
    lo = math.tan(math.radians(phi1))
    if phi1 + 45.0 >= 90.0:
        return (f"valid aspects for phi1 = {phi1:g} deg are >= tan(phi1) = {lo:.4g} "
                f"(up to {ASPECT_MAX:g})")
    hi = math.tan(math.radians(phi1 + 45.0))
    return (f"valid aspects for phi1 = {phi1:g} deg are tan(phi1) .. tan(phi1 + 45 deg) = "
            f"{lo:.4g} .. {hi:.4g}")
