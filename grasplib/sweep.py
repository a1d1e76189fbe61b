"""Grasp ranges and design studies built on :func:`grasplib.simulate.simulate_batch`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import check_positive
from .geometry import CONTACT_KINDS, Finger
from .simulate import OUTCOMES, Options, simulate_batch

__all__ = ["GraspRange", "grasp_range", "range_measures"]


def range_measures(x_c, success, max_force, rule="largest"):
    """The paper's two measures from per-position results along the last axis.

    ``rule='largest'``: ``(x_c)_max`` is the largest successful ``x_c``; ``'contiguous'``: the
    last success of the unbroken run starting at ``x_c = 0``. The mean force is the mean of the
    per-position peak forces over the successes with ``x_c <= (x_c)_max`` (NaN if none).
    Returns ``(x_c_max, mean_force)``; ``x_c_max`` is 0 where nothing succeeds.
    """
    x_c = np.asarray(x_c, dtype=float)
    success = np.asarray(success, dtype=bool)
    if rule == "contiguous":
        success = np.cumprod(success, axis=-1).astype(bool)
    elif rule != "largest":
        raise ValueError(f"rule must be 'largest' or 'contiguous', got {rule!r}")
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
    ``f_R L / k_T``.
    """

    finger: Finger
    r: float
    normalise: str
    x_c: np.ndarray
    success: np.ndarray
    max_force: np.ndarray
    outcome: np.ndarray
    first_contact: np.ndarray
    x_c_max: float
    mean_force: float


def grasp_range(finger: Finger, r: float, dx: float = 0.01, normalise: str = "l",
                options: Options | None = None, rule: str = "largest") -> GraspRange:
    """Simulate grasps across object offsets and return the paper's range and force measures.

    Parameters
    ----------
    finger : Finger
        The design; ``r`` is in the unit of ``finger.length``.
    r : float
        Object radius.
    dx : float
        Step of ``x_c`` in units of the normalising length (0.01 in the paper).
    normalise : {'l', 'x_box'}
        Normalising length ``L``: the link length (Tables 3, 4) or the rest width (Table 2).
        Offsets run from 0 to ``x_box + r``.
    options : Options, optional
        Modelling choices (see :class:`grasplib.Options`).
    rule : {'largest', 'contiguous'}
        How ``(x_c)_max`` is read from the successes (see :func:`range_measures`).
    """
    r = check_positive("r (object radius)", r)
    dx = check_positive("dx", dx)
    if normalise not in ("l", "x_box"):
        raise ValueError(f"normalise must be 'l' or 'x_box', got {normalise!r}")
    unit = finger.length if normalise == "l" else finger.x_box
    n = max(int(np.floor((finger.x_box + r) / unit / dx + 1e-9)) + 1, 1)
    xn = np.round(np.arange(n) * dx, 10)
    res = simulate_batch(finger.phi1, finger.phi2, finger.k_ratio, finger.mu, r, xn * unit,
                         length=finger.length, k1=finger.k1, options=options)
    force = res.max_force * unit / finger.length
    x_max, mean = range_measures(xn, res.success, force, rule)
    return GraspRange(
        finger=finger, r=r, normalise=normalise, x_c=xn, success=res.success,
        max_force=force,
        outcome=np.array(OUTCOMES, dtype=object)[res.outcome],
        first_contact=np.array(CONTACT_KINDS, dtype=object)[res.first_contact],
        x_c_max=float(x_max), mean_force=float(mean),
    )
