"""Interval arithmetic of grasplib.stats on cases with a known answer (simulated draws)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import binom

from grasplib.stats import Z95, paired_difference, wilson_interval

REPEATS = 4000
#: Simulated coverage against the exact one: binomial sd sqrt(0.95 * 0.05 / 4000) = 0.0034,
#: so 0.015 is more than four sd
SIM_TOL = 0.015


@pytest.mark.parametrize("p, n", [(0.6, 200), (0.05, 200), (0.97, 500), (0.62, 4096)])
def test_wilson_interval_covers_the_true_rate_95_percent_of_the_time(p, n):
    """Its exact coverage (summed over the binomial distribution) is near 95 % (within the
    discreteness of a binomial count: 93-97 %), and simulated draws cover as often."""
    ci = np.array([wilson_interval(k, n) for k in range(n + 1)])
    inside = (ci[:, 0] <= p) & (p <= ci[:, 1])
    exact = float(binom.pmf(np.arange(n + 1), n, p)[inside].sum())
    assert 0.93 <= exact <= 0.97, exact
    k = np.random.default_rng(1).binomial(n, p, REPEATS)
    assert abs(inside[k].mean() - exact) < SIM_TOL


def test_paired_difference_covers_the_true_difference_95_percent_of_the_time():
    """Two designs on the same points: B succeeds wherever A does except on 3 % of them, and
    on 1 % more: the true difference A - B is 0.02. Paired, the interval is much narrower
    than either rate's."""
    rng = np.random.default_rng(2)
    n, hits = 1000, 0
    widths = []
    for _ in range(REPEATS):
        u = rng.random(n)
        a = u < 0.60
        b = (u < 0.57) | ((u >= 0.60) & (u < 0.61))
        m, lo, hi = paired_difference(a, b)
        hits += lo <= 0.02 <= hi
        widths.append(hi - lo)
    assert abs(hits / REPEATS - 0.95) < SIM_TOL  # a normal interval on n = 1000 pairs
    lo, hi = wilson_interval(600, n)
    assert np.median(widths) < 0.5 * (hi - lo)


def test_known_values_and_edges():
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(Z95**2 / (10 + Z95**2))
    lo, hi = wilson_interval(10, 10)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(10 / (10 + Z95**2))
    assert paired_difference([1, 1, 0], [1, 1, 0]) == (0.0, 0.0, 0.0)
    m, lo, hi = paired_difference([1.0, 0.0, 1.0, 1.0], [0.0, 0.0, 1.0, 0.0])
    assert m == 0.5 and hi - m == pytest.approx(m - lo)
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(3, 2)
    with pytest.raises(ValueError, match="1-d"):
        paired_difference([1.0], [0.0])
