"""Input validation shared by the public entry points."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_range", "check_positive", "check_array_range"]


def check_range(name: str, value: float, lo: float, hi: float) -> float:
    """Return ``float(value)`` if it is finite and in ``[lo, hi]``, else raise ``ValueError``."""
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number in [{lo}, {hi}], got {value!r}") from exc
    if not math.isfinite(v) or v < lo or v > hi:
        raise ValueError(f"{name} must be a finite number in [{lo}, {hi}], got {value!r}")
    return v


def check_positive(name: str, value: float, allow_zero: bool = False) -> float:
    """Return ``float(value)`` if it is finite and positive (or zero when allowed)."""
    bound = "[0, inf)" if allow_zero else "(0, inf)"
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number in {bound}, got {value!r}") from exc
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{name} must be a finite number in {bound}, got {value!r}")
    return v


def check_array_range(name: str, value, lo: float, hi: float) -> np.ndarray:
    """Array version of :func:`check_range` (``hi`` may be ``inf``)."""
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a < lo) or np.any(a > hi):
        raise ValueError(f"{name} must be finite and in [{lo}, {hi}], got {value!r}")
    return a
