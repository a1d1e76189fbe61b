"""The contact cases' primitives (grasplib.contact) against independent numerics."""

from __future__ import annotations

import numpy as np

import grasplib.contact as C


def test_event_clearance_helpers_agree_with_the_event_tests():
    """limit_margin < 0 exactly where at_limit holds; link1_margin < 0 exactly where
    link1_penetrates does (random poses and objects)."""
    rng = np.random.default_rng(2)
    n = 5000
    q1, q2 = rng.uniform(-0.5, 2.0, n), rng.uniform(-2.0, 3.0, n)
    for rule in ("face", "link1"):
        assert np.array_equal(C.limit_margin(q1, q2, rule) < 0.0, C.at_limit(q1, q2, 1.0, rule))
    cx, cy, r = rng.uniform(-1, 2, n), rng.uniform(-1, 2, n), rng.uniform(0.05, 1.0, n)
    assert np.array_equal(C.link1_margin(q1, cx, cy, r, 1.0) < 0.0,
                          C.link1_penetrates(q1, cx, cy, r, 1.0))


def _random_params(n: int, seed: int) -> C.Params:
    rng = np.random.default_rng(seed)
    return C.Params(np.radians(rng.uniform(0, 90, n)), np.radians(rng.uniform(0, 90, n)),
                    rng.choice([0.1, 1.0, 10.0], n), np.ones(n), np.full(n, 2.0),
                    rng.uniform(0.1, 0.9, n), rng.uniform(0.0, 1.5, n), np.ones(n),
                    rng.uniform(0.5, 2.5, n))


def test_analytic_derivatives_match_central_differences():
    """The sliding tip's Jacobian and the link-2 slope used by the Newton solvers."""
    n = 400
    p = _random_params(n, 6)
    rng = np.random.default_rng(7)
    y = rng.uniform(0.0, 0.5, n)
    z = np.stack([rng.normal(0, 0.3, n), rng.normal(0, 0.3, n), rng.uniform(0, 3, n),
                  rng.uniform(0, 2, n)], axis=1)
    sigma = rng.choice([-1.0, 1.0], n)
    h = 1e-6
    for eq5 in ("derived", "printed"):
        jac = C._tip_slide_jacobian(p, y, z, sigma, eq5)
        for j in range(4):
            dz = np.zeros_like(z)
            dz[:, j] = h
            num = (C._tip_slide_residual(p, y, z + dz, sigma, eq5)
                   - C._tip_slide_residual(p, y, z - dz, sigma, eq5)) / (2 * h)
            np.testing.assert_allclose(jac[:, :, j], num, rtol=1e-6, atol=1e-6)
    q1 = rng.uniform(0.0, 1.5, n)
    res, slope = C._link2_residual_slope(p, y, q1)
    np.testing.assert_allclose(res, C.link2_at_angle(p, y, q1)[2], atol=1e-12, equal_nan=True)
    num = (C.link2_at_angle(p, y, q1 + h)[2] - C.link2_at_angle(p, y, q1 - h)[2]) / (2 * h)
    fin = np.isfinite(num) & np.isfinite(res)
    assert fin.sum() > n // 2
    np.testing.assert_allclose(slope[fin], num[fin], rtol=1e-5, atol=1e-5)


def test_tip_slide_state_puts_the_tip_on_the_circle():
    n = 400
    p = _random_params(n, 8)
    rng = np.random.default_rng(9)
    y, alpha = rng.uniform(0.0, 0.5, n), rng.uniform(0.0, 2 * np.pi, n)
    st = C.tip_slide_state(p, y, alpha, np.ones(n))
    reach = np.isfinite(st.q1)
    assert reach.any() and (~reach).any()
    tx = np.cos(st.q1) + np.cos(st.q2)
    ty = np.sin(st.q1) + np.sin(st.q2)
    np.testing.assert_allclose(tx[reach], st.px[reach], atol=1e-9)
    np.testing.assert_allclose(ty[reach], st.py[reach], atol=1e-9)
    cy = p.y0 - y
    np.testing.assert_allclose(np.hypot(st.px - p.xc, st.py - cy), p.r, atol=1e-12)
    assert np.all(np.isnan(st.res[~reach]))  # out of reach: no state
