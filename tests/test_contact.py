"""The contact primitives (grasplib.contact's array layer and the engine's case functions,
grasplib.engine.cases) against independent numerics."""

from __future__ import annotations

import numpy as np
import pytest

import grasplib.contact as C
from grasplib.engine import PARAM_ROWS, shape_rows
from grasplib.engine import cases as EC
from grasplib.engine import finger as EF
from grasplib.shapes import Circle, Ellipse, Superellipse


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


def test_array_layer_maps_the_engine_and_broadcasts():
    """Each array function is the engine's scalar function element by element, broadcast
    like numpy (radius or shape parameters included) and with numpy's return types."""
    rng = np.random.default_rng(4)
    q1 = rng.uniform(-0.2, 1.6, (3, 1))
    cx, cy = rng.uniform(0.0, 1.2, 5), rng.uniform(0.2, 1.5, 5)
    shape = Ellipse(rng.uniform(0.2, 0.6, 5), 0.3)
    gap = C.link1_gap(q1, cx, cy, shape, 1.0)
    q2, reach, tangent, tlen = C.wrap_pose(q1, cx, cy, shape)
    assert gap.shape == q2.shape == (3, 5) and reach.dtype == bool and tangent.dtype == bool
    wrap_tip = C.wrap_test(q1, cx, cy, shape, 1.0)
    wrap_contact = C.wrap_test(q1, cx, cy, shape, 1.0, "contact")
    pen = C.link2_penetrates(q1, q2, cx, cy, shape, 1.0)
    rows = shape_rows(shape, 5)
    for i in range(3):
        for j in range(5):
            sh = tuple(rows[j])
            a = float(q1[i, 0])
            got = (gap[i, j], q2[i, j], reach[i, j], tangent[i, j], tlen[i, j])
            want = (EF.link1_gap(a, cx[j], cy[j], sh, 1.0), *EF.wrap_pose(a, cx[j], cy[j], sh, 1.0))
            np.testing.assert_array_equal(np.array(got, dtype=float), np.array(want, dtype=float))
            assert wrap_tip[i, j] == EF.wrap_test(a, cx[j], cy[j], sh, 1.0, True)
            assert wrap_contact[i, j] == EF.wrap_test(a, cx[j], cy[j], sh, 1.0, False)
            assert pen[i, j] == EF.link2_penetrates(a, q2[i, j], cx[j], cy[j], sh, 1.0)
    # scalars in, numpy scalars out (as numpy's functions give)
    assert isinstance(C.limit_margin(0.3, 0.5), np.float64)
    assert isinstance(C.encloses(0.3, 1.0, 0.2, 0.0, 0.5), np.bool_)
    a1, a_t, ok = C.enclosure_angles(0.3, 1.0, 0.2, 0.0, 0.5)
    assert a1 == 0.3 and a_t == pytest.approx(0.3 + np.mod(np.arctan2(1.0, 0.3) - 0.3,
                                                           2 * np.pi))
    assert bool(ok) == (a1 < np.pi / 2 < a_t)
    # a circle given as a radius, as a Circle, and (enclosure test) as no shape at all
    r = np.array([0.3, 0.5])
    np.testing.assert_array_equal(C.link1_margin(0.4, 0.6, 0.5, r, 1.0),
                                  C.link1_margin(0.4, 0.6, 0.5, Circle(r),
                                                 1.0))
    tx, ty = rng.uniform(-1, 2, 50), rng.uniform(-1, 2, 50)
    np.testing.assert_array_equal(C.enclosure_angles(0.4, tx, ty, 0.2, 0.5)[1],
                                  C.enclosure_angles(0.4, tx, ty, 0.2, 0.5,
                                                     Circle(0.5))[1])
    np.testing.assert_allclose(C.contact_angle(tx, ty, 0.2, 0.5),
                               np.arctan2(tx - 0.2, 0.5 - ty), rtol=0, atol=1e-15)


# -- the case equations (grasplib.engine.cases) ---------------------------------------------

def _random_params(n: int, seed: int, shape=None) -> np.ndarray:
    """``n`` random grasps' parameter columns (rows :data:`PARAM_ROWS`, one column each) of
    the circle (radius ``r``) or of ``shape``."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.1, 0.9, n)
    cols = {"phi1": np.radians(rng.uniform(0, 90, n)), "phi2": np.radians(rng.uniform(0, 90, n)),
            "k1": rng.choice([0.1, 1.0, 10.0], n), "k2": np.ones(n), "mu": np.full(n, 2.0),
            "r": r, "xc": rng.uniform(0.0, 1.5, n), "l": np.ones(n),
            "y0": rng.uniform(0.5, 2.5, n), "elbow": np.ones(n)}
    rows = shape_rows(r if shape is None else shape, n)
    cols.update(zip(("kind", "a", "b", "n"), rows.T, strict=True))
    return np.ascontiguousarray(np.stack([cols[k] for k in PARAM_ROWS], axis=1))


@pytest.mark.parametrize("shape", [None, Ellipse(0.5, 0.3), Superellipse(0.5, 0.4, 4.0)],
                         ids=["circle", "ellipse", "superellipse"])
def test_analytic_derivatives_match_central_differences(shape):
    """The sliding tip's Jacobian and the link-2 slope used by the Newton solvers."""
    n = 400
    P = _random_params(n, 6, shape)
    rng = np.random.default_rng(7)
    y = rng.uniform(0.0, 0.5, n)
    Z = np.stack([rng.normal(0, 0.3, n), rng.normal(0, 0.3, n), rng.uniform(0, 3, n),
                  rng.uniform(0, 2, n)], axis=1)
    sigma = rng.choice([-1.0, 1.0], n)
    h = 1e-6
    # the non-circles' normal rate is itself a central difference (step 1e-6): looser
    tol = 1e-6 if shape is None else 1e-4
    for derived in (True, False):
        for i in range(n):
            p, z = P[i], Z[i]
            jac = EC._tip_slide_jacobian(p, z, sigma[i], derived)
            num = np.empty((4, 4))
            for j in range(4):
                dz = np.zeros(4)
                dz[j] = h
                num[:, j] = (EC._tip_slide_residual(p, y[i], z + dz, sigma[i], derived)
                             - EC._tip_slide_residual(p, y[i], z - dz, sigma[i], derived)) / (2 * h)
            np.testing.assert_allclose(jac, num, rtol=tol, atol=tol, err_msg=f"grasp {i}")
    if shape is not None:
        return  # the analytic link-2 slope is the circle's (other shapes: 2-D Newton)
    q1 = rng.uniform(0.0, 1.5, n)
    res, slope, at, num = (np.empty(n) for _ in range(4))
    for i in range(n):
        res[i], slope[i] = EC._link2_residual_slope(P[i], y[i], q1[i])
        at[i] = EC.link2_at_angle(P[i], y[i], q1[i])[2]
        num[i] = (EC.link2_at_angle(P[i], y[i], q1[i] + h)[2]
                  - EC.link2_at_angle(P[i], y[i], q1[i] - h)[2]) / (2 * h)
    np.testing.assert_allclose(res, at, atol=1e-12, equal_nan=True)
    fin = np.isfinite(num) & np.isfinite(res)
    assert fin.sum() > n // 2
    np.testing.assert_allclose(slope[fin], num[fin], rtol=1e-5, atol=1e-5)


def test_tip_slide_state_puts_the_tip_on_the_circle():
    n = 400
    P = _random_params(n, 8)
    rng = np.random.default_rng(9)
    y, alpha = rng.uniform(0.0, 0.5, n), rng.uniform(0.0, 2 * np.pi, n)
    st = np.array([EC.tip_slide_state(P[i], y[i], alpha[i], 1.0, True) for i in range(n)]).T
    q1, q2, res = st[0], st[1], st[7]
    reach = np.isfinite(q1)
    assert reach.any() and (~reach).any()
    tx = np.cos(q1) + np.cos(q2)
    ty = np.sin(q1) + np.sin(q2)
    xc, r, cy = P[:, PARAM_ROWS.index("xc")], P[:, PARAM_ROWS.index("r")], \
        P[:, PARAM_ROWS.index("y0")] - y
    # the tip is the circle's point at alpha
    np.testing.assert_allclose(tx[reach], (xc + r * np.sin(alpha))[reach], atol=1e-9)
    np.testing.assert_allclose(ty[reach], (cy - r * np.cos(alpha))[reach], atol=1e-9)
    np.testing.assert_allclose(np.hypot(tx - xc, ty - cy)[reach], r[reach], atol=1e-9)
    assert np.all(np.isnan(res[~reach]))  # out of reach: no state
