"""Confidence intervals for success rates estimated on random points.

A success rate estimated on ``n`` independent, identically distributed points is a binomial
proportion; two designs scored on the *same* points (common random numbers) differ by the mean
of paired differences, whose spread is far smaller than either rate's when the two designs
succeed on mostly the same points. These intervals need independent points: they do not apply
to a scrambled Sobol set (its points are not independent), which is why
:func:`grasplib.design.optimise` re-scores its candidates on iid points.

* :func:`wilson_interval` -- the Wilson score interval of a proportion (good coverage near 0
  and 1, unlike the normal interval);
* :func:`paired_difference` -- the mean paired difference of two 0/1 (or real) outcome arrays
  and its normal-approximation interval.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Z95", "wilson_interval", "paired_difference"]

#: The two-sided 95 % quantile of the standard normal distribution.
Z95 = 1.959963984540054


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``successes / n``.

    Parameters
    ----------
    successes, n : int
        Number of successes and of independent trials (``0 <= successes <= n``, ``n >= 1``).
    z : float
        Standard normal quantile of the two-sided level (default 95 %).

    Returns
    -------
    (float, float)
        Lower and upper bound, in [0, 1].
    """
    if n < 1 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n and n >= 1, got {successes} of {n}")
    p = successes / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def paired_difference(a, b, z: float = Z95) -> tuple[float, float, float]:
    """Mean of ``a - b`` over paired observations and its interval ``mean +- z * se``.

    ``a`` and ``b`` are the outcomes (1 success, 0 failure, or any real measure) of two
    designs on the same independent points; ``se`` is the sample standard deviation of the
    differences over ``sqrt(n)``. Where every difference is the same the interval has zero
    width.

    Returns
    -------
    (float, float, float)
        ``(mean, low, high)``.
    """
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if d.ndim != 1 or d.size < 2:
        raise ValueError(f"need two 1-d arrays of equal length >= 2, got shape {d.shape}")
    mean = float(d.mean())
    half = z * float(d.std(ddof=1)) / math.sqrt(d.size)
    return mean, mean - half, mean + half
