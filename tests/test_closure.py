"""Frictionless closure of the mirrored grasp (grasplib.closure)."""

from __future__ import annotations

import numpy as np
import pytest

from grasplib.closure import (
    force_elevation,
    mirror_wrenches,
    translation_closure,
    wrench_closure,
)
from grasplib.contact import contact_angle, enclosure_angles
from grasplib.shapes import Circle

D = np.pi / 180.0


def _forces(nu):
    """Force directions (angles) of the contacts and their mirror images."""
    nu = np.stack(np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in nu)))
    return np.concatenate([np.pi / 2 + nu, np.pi / 2 - nu])


def _max_gap(theta):
    """Largest circular gap between the angles ``theta`` (axis 0), computed directly."""
    t = np.sort(np.mod(theta, 2 * np.pi), axis=0)
    gaps = np.concatenate([np.diff(t, axis=0), (t[:1] + 2 * np.pi - t[-1:])])
    return gaps.max(axis=0)


@pytest.mark.parametrize(
    ("nu_deg", "expected"),
    [
        ((30.0, 120.0), True),  # one normal below the horizontal, one above
        ((30.0, 60.0), False),  # both below: nothing pushes the object down
        ((120.0, 150.0), False),  # both above
        ((-30.0, 200.0), True),  # sign of nu does not matter (mirror)
        ((10.0,), False),  # one contact and its mirror: only the lower half
        ((90.0, 30.0), False),  # horizontal normal: pushes sideways only
        ((-90.0, 150.0), False),
        ((90.0, 30.0, 170.0), True),
        ((0.0, 180.0), False),  # all vertical: cannot stop a sideways slide
        ((0.0, 179.0), True),
        ((0.0, 90.0, 180.0), True),  # ...unless something pushes sideways
    ],
)
def test_known_spanning_and_non_spanning_sets(nu_deg, expected):
    ok, margin = translation_closure([np.radians(a) for a in nu_deg])
    assert bool(ok) is expected
    assert (margin > 0) == expected
    assert margin == pytest.approx(np.pi - _max_gap(_forces([np.radians(a) for a in nu_deg])),
                                   abs=1e-12)


def test_exactly_horizontal_normal_gives_zero_margin():
    for nu in ([np.pi / 2, 0.3], [-np.pi / 2, 0.3], [np.pi / 2, 2.5], [np.pi / 2, -np.pi / 2]):
        ok, margin = translation_closure(nu)
        assert not ok and margin == 0.0
    assert force_elevation(np.pi / 2) == 0.0 and force_elevation(-np.pi / 2) == 0.0


def test_margin_against_brute_force_directions():
    """``sin(margin / 2)`` is the worst displacement's best push, ``min_u max_i u . f_i``,
    over a dense set of displacements ``u``; the verdict is its sign."""
    rng = np.random.default_rng(11)
    u = np.linspace(0.0, 2 * np.pi, 20001)[:-1]
    for k in (1, 2, 3, 4):
        nu = [rng.uniform(-4.0, 4.0, 400) for _ in range(k)]
        ok, margin = translation_closure(nu)
        theta = _forces(nu)  # (2k, n)
        best = np.cos(u[:, None, None] - theta[None]).max(axis=1).min(axis=0)
        np.testing.assert_allclose(np.sin(margin / 2), best, atol=2e-4)
        clear = np.abs(best) > 1e-3
        assert np.array_equal(ok[clear], best[clear] > 0)
        np.testing.assert_allclose(margin, np.pi - _max_gap(theta), atol=1e-12)
        if k == 2:  # the reduction: one normal below the horizontal, one above
            c = np.cos(np.stack(nu))
            assert np.array_equal(ok, (c.max(axis=0) > 0) & (c.min(axis=0) < 0))


def test_margin_is_continuous():
    """Across the boundary of closure the margin passes through zero without a jump."""
    a = np.linspace(0.0, np.pi, 100001)
    _, m = translation_closure([0.4, a])
    assert np.max(np.abs(np.diff(m))) < 3 * (a[1] - a[0])
    # sign change at a = 90 deg: closure once the second normal points above the horizontal
    _, m = translation_closure([0.4, np.array([np.pi / 2 - 1e-6, np.pi / 2 + 1e-6])])
    assert m[0] < 0 < m[1]
    # near the all-vertical degenerate set the margin goes to zero continuously
    eps = np.array([1e-1, 1e-3, 1e-6])
    ok, m = translation_closure([eps, np.pi - eps])
    assert ok.all()
    np.testing.assert_allclose(m, 2 * eps, rtol=1e-6)


def test_invariant_only_under_mirror_compatible_maps():
    rng = np.random.default_rng(12)
    n = 2000
    nu = [rng.uniform(-np.pi, np.pi, n) for _ in range(3)]
    ok, m = translation_closure(nu)
    maps = {
        "mirror one contact": lambda v: [-v[0], v[1], v[2]],
        "mirror all": lambda v: [-a for a in v],
        "half turn": lambda v: [a + np.pi for a in v],
        "flip up-down": lambda v: [np.pi - a for a in v],
        "whole turns": lambda v: [a + 2 * np.pi * k for a, k in zip(v, (1, -2, 3), strict=True)],
        "permutation": lambda v: [v[2], v[0], v[1]],
    }
    for name, f in maps.items():
        ok2, m2 = translation_closure(f(nu))
        assert np.array_equal(ok, ok2), name
        np.testing.assert_allclose(m2, m, atol=1e-12, err_msg=name)
    # a general rotation of the set does not commute with the mirror: verdicts change
    for turn in (0.3, np.pi / 2, 1.0):
        ok2, _ = translation_closure([a + turn for a in nu])
        assert np.any(ok2 != ok)


def test_nan_contacts():
    ok, m = translation_closure([np.array([0.3, np.nan, 0.3]), np.array([2.0, 2.0, np.nan])])
    assert ok.tolist() == [True, False, False]
    assert np.isfinite(m[0]) and np.isnan(m[1:]).all()
    ok, m = wrench_closure([(1.0, np.nan), (1.0, 0.5)], [1.5, 2.0], 0.0, 0.0)
    assert not ok and np.isnan(m)
    with pytest.raises(ValueError):
        translation_closure([])
    with pytest.raises(ValueError):
        wrench_closure([(1.0, 0.0)], [1.0], 0.0, 0.0)


def _circle_two_point(rng, n):
    """Two-point contacts on circles generated from angles: link 1 (angle ``q1``) tangent at
    ``alpha_1 = q1``, the second contact at ``alpha_T = alpha_1 + d``, ``0 < d <= 180 deg``."""
    q1 = rng.uniform(-np.pi / 2 + 1e-9, np.pi / 2, n)
    d = rng.uniform(1e-6, np.pi, n)
    d[: n // 20] = np.pi
    r = rng.uniform(0.05, 2.0, n)
    cx, cy = rng.uniform(-1.0, 3.0, n), rng.uniform(-1.0, 3.0, n)
    tx, ty = Circle(r).point(q1 + d, cx, cy)
    return q1, tx, ty, cx, cy


def _circle_from_finger(rng, n, l=1.0):
    """Two-point contacts built from a finger: the circle tangent to link 1 at a random foot
    and link 2 (length ``l``) on the far tangent from joint 2, touching within its length."""
    q1 = rng.uniform(0.0, np.pi / 2, n)
    foot = rng.uniform(0.0, l, n)
    r = rng.uniform(0.02, 1.5, n)
    circle = Circle(r)
    cx, cy = foot * np.cos(q1) - r * np.sin(q1), foot * np.sin(q1) + r * np.cos(q1)
    jx, jy = l * np.cos(q1), l * np.sin(q1)
    q2, s, alpha_2 = circle.tangent_from(jx, jy, cx, cy)
    keep = s <= l
    tx, ty = circle.point(alpha_2, cx, cy)  # the link-2 contact
    return q1[keep], tx[keep], ty[keep], cx[keep], cy[keep]


@pytest.mark.parametrize("sample", [_circle_two_point, _circle_from_finger])
def test_circle_reduces_to_the_paper_enclosure_test(sample):
    rng = np.random.default_rng(13)
    q1, tx, ty, cx, cy = sample(rng, 200_000)
    assert q1.size > 50_000
    a1, a_t, paper = enclosure_angles(q1, tx, ty, cx, cy)
    assert np.all(a_t - a1 <= np.pi + 1e-9)  # the domain of the reduction
    nu_t = Circle(1.0).normal_angle(contact_angle(tx, ty, cx, cy))  # circle: nu = alpha
    ok, margin = translation_closure([a1, nu_t])
    assert 0.2 < paper.mean() < 0.8
    assert np.array_equal(ok, paper)
    assert np.array_equal(margin > 0, paper)


def test_default_tip_proxy_is_more_lenient_than_closure():
    """The engine's default enclosure test uses the *tip position* of link 2, which lies beyond
    the link-2 contact (further counter-clockwise about C): it accepts every grasp that is
    closed, and some whose two actual contacts both have normals below the horizontal."""
    rng = np.random.default_rng(17)
    n, l = 100_000, 1.0
    q1 = rng.uniform(0.0, np.pi / 2, n)
    foot, r = rng.uniform(0.0, l, n), rng.uniform(0.02, 1.5, n)
    cx, cy = foot * np.cos(q1) - r * np.sin(q1), foot * np.sin(q1) + r * np.cos(q1)
    jx, jy = l * np.cos(q1), l * np.sin(q1)
    q2, s, alpha_2 = Circle(r).tangent_from(jx, jy, cx, cy)
    keep = s <= l
    tx, ty = jx + l * np.cos(q2), jy + l * np.sin(q2)
    paper_tip = enclosure_angles(q1, tx, ty, cx, cy)[2][keep]
    closed = translation_closure([q1, alpha_2])[0][keep]
    assert np.all(paper_tip >= closed)
    assert np.any(paper_tip & ~closed)


def test_paper_inequality_outside_its_domain_is_not_closure():
    """``alpha_T - alpha_1 > 180 deg`` is unreachable, and there the inequality misleads."""
    tx, ty = Circle(1.0).point(300 * D)
    _, _, paper = enclosure_angles(80 * D, tx, ty, 0.0, 0.0)
    ok, _ = translation_closure([80 * D, 300 * D])
    assert paper and not ok
    # the degenerate bottom-and-top pair: the paper says yes, a sideways slide is free
    tx, ty = Circle(1.0).point(np.pi)
    assert enclosure_angles(0.0, tx, ty, 0.0, 0.0)[2]
    assert not translation_closure([0.0, np.pi])[0]


# -- wrench closure -------------------------------------------------------------------------


def _ellipse(a, b, t, cx=0.0, cy=0.0):
    """Point and outward normal angle of an ellipse: ``P = C + (a sin t, -b cos t)``."""
    return (cx + a * np.sin(t), cy - b * np.cos(t)), np.arctan2(b * np.sin(t), a * np.cos(t))


def _superellipse(a, b, n, t, cx=0.0, cy=0.0):
    """Point and outward normal angle of ``|x/a|^n + |y/b|^n = 1``,
    ``x = a sgn(sin t) |sin t|^(2/n)``, ``y = -b sgn(cos t) |cos t|^(2/n)``."""
    s, c = np.sin(t), np.cos(t)
    x = a * np.sign(s) * np.abs(s) ** (2 / n)
    y = -b * np.sign(c) * np.abs(c) ** (2 / n)
    gx = np.sign(x) * np.abs(x / a) ** (n - 1) / a
    gy = np.sign(y) * np.abs(y / b) ** (n - 1) / b
    return (cx + x, cy + y), np.arctan2(gx, -gy)


def _closed_form(points, nu, cx, cy):
    """The mirror pair's reduction: normals below and above, and the normal lines crossing the
    symmetry axis at different heights (``s_1 m_2 != s_2 m_1``)."""
    (p1x, p1y), (p2x, p2y) = points
    s1, c1, s2, c2 = np.sin(nu[0]), np.cos(nu[0]), np.sin(nu[1]), np.cos(nu[1])
    m1 = (p1x - cx) * c1 + (p1y - cy) * s1
    m2 = (p2x - cx) * c2 + (p2y - cy) * s2
    return c1 * c2 < 0, s1 * m2 - s2 * m1


def _lp_spans(w):
    """Positive spanning of R^3 by the columns of ``w`` by linear programming: rank 3 and
    some ``lambda >= 1`` with ``w lambda = 0``."""
    from scipy.optimize import linprog

    if np.linalg.matrix_rank(w, tol=1e-9) < 3:
        return False
    res = linprog(np.zeros(w.shape[1]), A_eq=w, b_eq=np.zeros(3), bounds=[(1.0, None)] * 4)
    return res.status == 0


def test_mirror_wrenches_are_mirror_images():
    (p, nu) = _ellipse(1.3, 0.7, np.array([0.4, 2.2]), 0.5, 1.0)
    w = mirror_wrenches([(p[0][0], p[1][0]), (p[0][1], p[1][1])], nu, 0.5, 1.0)
    assert w.shape == (3, 4)
    np.testing.assert_allclose(w[0, :2], -w[0, 2:])  # f_x flips
    np.testing.assert_allclose(w[1, :2], w[1, 2:])  # f_y stays
    np.testing.assert_allclose(w[2, :2], -w[2, 2:])  # the moment flips


def test_circle_never_resists_rotation():
    rng = np.random.default_rng(14)
    n = 20000
    r = rng.uniform(0.05, 3.0, n)
    cx, cy = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)
    t1, t2 = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    circle = Circle(r)
    pts = [circle.point(t1, cx, cy), circle.point(t2, cx, cy)]
    ok, margin = wrench_closure(pts, [t1, t2], cx, cy)
    assert not ok.any()
    assert np.max(margin) < 1e-12
    assert translation_closure([t1, t2])[0].mean() > 0.3  # many of them are translation-closed


def test_wrench_closure_against_closed_form_and_linear_programming():
    rng = np.random.default_rng(15)
    n = 4000
    a, b = rng.uniform(0.2, 2.0, n), rng.uniform(0.2, 2.0, n)
    cx, cy = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    t1, t2 = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    shapes = [_ellipse(a, b, t, cx, cy) for t in (t1, t2)]
    shapes2 = [_superellipse(a, b, 4.0, t, cx, cy) for t in (t1, t2)]
    for (p1, n1), (p2, n2) in (shapes, shapes2):
        ok, margin = wrench_closure([p1, p2], [n1, n2], cx, cy)
        trans, det = _closed_form([p1, p2], [n1, n2], cx, cy)
        clear = np.abs(det) > 1e-6
        assert np.array_equal(ok[clear], (trans & (det != 0))[clear])
        assert np.all(ok <= translation_closure([n1, n2])[0])  # stricter verdict
        assert 0.1 < ok.mean() < 0.6
        w = mirror_wrenches([p1, p2], [n1, n2], cx, cy)
        for i in range(150):
            assert _lp_spans(w[i]) == ok[i], i


def test_square_like_superellipse_held_at_flat_sides_resists_rotation():
    a = b = 1.0
    n = 12.0  # nearly a square
    # the right flat side (and, mirrored, the left one): one contact below, one above centre
    (p1, nu1), (p2, nu2) = (_superellipse(a, b, n, t) for t in (np.pi / 2 - 0.05, np.pi / 2 + 0.05))
    assert abs(nu1 - np.pi / 2) < 0.15 and abs(nu2 - np.pi / 2) < 0.15  # nearly flat
    assert translation_closure([nu1, nu2])[0]
    assert wrench_closure([p1, p2], [nu1, nu2], 0.0, 0.0)[0]
    # the bottom side near the corner and the right side above the centre
    (p3, nu3) = _superellipse(a, b, n, 0.5)
    assert wrench_closure([p3, p2], [nu3, nu2], 0.0, 0.0)[0]
    # a circle pushed along the same normals is translation-closed but cannot resist rotation
    circle = Circle(1.0)
    pts = [circle.point(nu1), circle.point(nu2)]
    assert translation_closure([nu1, nu2])[0] and not wrench_closure(pts, [nu1, nu2], 0, 0)[0]
    # the lowest point is its own mirror image: three contacts cannot form-close the plane
    (p0, nu0) = _superellipse(a, b, n, 0.0)
    assert translation_closure([nu0, nu2])[0]
    assert not wrench_closure([p0, p2], [nu0, nu2], 0.0, 0.0)[0]


def test_wrench_closure_is_scale_and_translation_invariant():
    rng = np.random.default_rng(16)
    n = 3000
    t1, t2 = rng.uniform(-np.pi, np.pi, n), rng.uniform(-np.pi, np.pi, n)
    (p1, n1), (p2, n2) = (_ellipse(1.5, 0.6, t) for t in (t1, t2))
    ok, m = wrench_closure([p1, p2], [n1, n2], 0.0, 0.0)
    for k, (dx, dy) in ((1e-3, (5.0, -2.0)), (1e3, (-0.3, 0.7))):
        q1 = (k * p1[0] + dx, k * p1[1] + dy)
        q2 = (k * p2[0] + dx, k * p2[1] + dy)
        ok2, m2 = wrench_closure([q1, q2], [n1, n2], dx, dy)
        assert np.array_equal(ok, ok2)
        np.testing.assert_allclose(m2, m, atol=1e-9)
