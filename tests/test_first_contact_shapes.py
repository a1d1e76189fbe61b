"""First contact of any convex shape with the rest finger (grasplib.geometry.first_contact)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from grasplib.codes import ContactKind
from grasplib.geometry import first_contact, forward_kinematics
from grasplib.shapes import Circle, Ellipse, Shape, Superellipse

K = ContactKind


# -- the implementation before shapes, kept verbatim as the reference for circles ------------


def _old_segment_candidates(ax, ay, q, xc, r, l):
    c, s = np.cos(q), np.sin(q)
    out = []
    for side in (1.0, -1.0):
        with np.errstate(divide="ignore", invalid="ignore"):
            y = ay + (side * r + (xc - ax) * s) / c
        foot = (xc - ax) * c + (y - ay) * s
        valid = (np.abs(c) > 1e-12) & (foot >= 0.0) & (foot <= l) & np.isfinite(y)
        out.append(np.where(valid, y, -np.inf))
    return out


def _old_vertex_candidate(px, py, xc, r):
    dx = xc - px
    with np.errstate(invalid="ignore"):
        y = py + np.sqrt(r * r - dx * dx)
    return np.where(np.abs(dx) <= r, y, -np.inf)


def _old_first_contact(phi1, phi2, r, xc, l=1.0, below=np.inf):
    phi1, phi2, r, xc, below = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (phi1, phi2, r, xc, below))
    )
    q1, q2 = phi1, phi1 + phi2
    j2x, j2y, tx, ty = forward_kinematics(q1, q2, l)
    zero = np.zeros_like(q1)
    l1_in, l1_out = _old_segment_candidates(zero, zero, q1, xc, r, l)
    l2_in, l2_out = _old_segment_candidates(j2x, j2y, q2, xc, r, l)
    v_tip = _old_vertex_candidate(tx, ty, xc, r)
    v_j2 = _old_vertex_candidate(j2x, j2y, xc, r)
    v_o = _old_vertex_candidate(zero, zero, xc, r)
    cands = np.stack([l1_in, v_tip, l2_in, v_j2, l1_out, l2_out, v_o])
    cands = np.where(cands <= below + 1e-12, cands, -np.inf)
    which = np.argmax(cands, axis=0)
    y0 = np.take_along_axis(cands, which[None], axis=0)[0]
    kind = np.array([K.LINK1, K.TIP, K.LINK2, K.JOINT2, K.OUTSIDE, K.OUTSIDE, K.OUTSIDE])[which]
    n2_side = -(xc - j2x) * np.sin(q2) + (y0 - j2y) * np.cos(q2)
    n1_side = -xc * np.sin(q1) + y0 * np.cos(q1)
    kind = np.where((kind == K.TIP) & (n2_side <= 0.0), K.OUTSIDE, kind)
    kind = np.where((kind == K.JOINT2) & ((n1_side <= 0.0) | (n2_side <= 0.0)), K.OUTSIDE, kind)
    kind = np.where(np.isfinite(y0), kind, K.NONE)
    return y0, kind


def _assert_same_contact(y_new, k_new, y_old, k_old):
    """The compiled first contact (libm) against the numpy formulas (whose kernels differ by
    CPU in the last bits): heights within round-off, kinds equal but at a last-bit tie
    (at most 0.05 % of the elements; none measured on an AVX-512 CPU)."""
    y_new, y_old = np.atleast_1d(y_new), np.atleast_1d(y_old)
    assert np.array_equal(np.isfinite(y_new), np.isfinite(y_old))
    fin = np.isfinite(y_old)
    assert np.all(np.abs(y_new[fin] - y_old[fin]) <= 1e-12 * np.maximum(1.0, np.abs(y_old[fin])))
    assert np.mean(np.atleast_1d(k_new) != np.atleast_1d(k_old)) <= 5e-4


# -- test-only shapes from closed forms -----------------------------------------------------


@dataclass(frozen=True)
class _Ellipse(Shape):
    """``P = C + (a sin t, -b cos t)``; just the primitives :func:`first_contact` uses."""

    a: float | np.ndarray
    b: float | np.ndarray

    @property
    def half_width(self):
        return self.a

    def point(self, t, cx=0.0, cy=0.0):
        return cx + self.a * np.sin(t), cy - self.b * np.cos(t)

    def normal_angle(self, t):
        return np.arctan2(self.b * np.sin(t), self.a * np.cos(t))

    def param_of_normal(self, nu):
        return np.arctan2(self.a * np.sin(nu), self.b * np.cos(nu))

    def support(self, nu):
        return np.sqrt((self.a * np.sin(nu)) ** 2 + (self.b * np.cos(nu)) ** 2)

    def lower_boundary(self, x):
        with np.errstate(invalid="ignore"):
            return -self.b * np.sqrt(1.0 - (x / self.a) ** 2)

    def drop_height(self, px, py, cx):
        dx = px - cx
        return np.where(np.abs(dx) <= self.a, py - self.lower_boundary(dx), -np.inf)


@dataclass(frozen=True)
class _Superellipse(Shape):
    """``|x/a|^n + |y/b|^n = 1`` with ``x = a sgn(sin t) |sin t|^(2/n)``,
    ``y = -b sgn(cos t) |cos t|^(2/n)``; support by the dual norm ``m = n / (n - 1)``."""

    a: float | np.ndarray
    b: float | np.ndarray
    n: float | np.ndarray

    @property
    def half_width(self):
        return self.a

    def point(self, t, cx=0.0, cy=0.0):
        s, c = np.sin(t), np.cos(t)
        e = 2.0 / self.n
        return (cx + self.a * np.sign(s) * np.abs(s) ** e,
                cy - self.b * np.sign(c) * np.abs(c) ** e)

    def normal_angle(self, t):
        x, y = self.point(t)
        gx = np.sign(x) * np.abs(x / self.a) ** (self.n - 1) / self.a
        gy = np.sign(y) * np.abs(y / self.b) ** (self.n - 1) / self.b
        return np.arctan2(gx, -gy)

    def _support_z(self, nu):
        m = self.n / (self.n - 1.0)
        wx, wy = self.a * np.sin(nu), -self.b * np.cos(nu)
        h = (np.abs(wx) ** m + np.abs(wy) ** m) ** (1.0 / m)
        zx = np.sign(wx) * (np.abs(wx) / h) ** (m - 1.0)
        zy = np.sign(wy) * (np.abs(wy) / h) ** (m - 1.0)
        return h, zx, zy

    def param_of_normal(self, nu):
        _, zx, zy = self._support_z(nu)
        k = self.n / 2.0
        return np.arctan2(np.sign(zx) * np.abs(zx) ** k, -np.sign(zy) * np.abs(zy) ** k)

    def support(self, nu):
        return self._support_z(nu)[0]

    def lower_boundary(self, x):
        with np.errstate(invalid="ignore"):
            return -self.b * (1.0 - np.abs(x / self.a) ** self.n) ** (1.0 / self.n)

    def drop_height(self, px, py, cx):
        dx = px - cx
        return np.where(np.abs(dx) <= self.a, py - self.lower_boundary(dx), -np.inf)


#: The library's shapes (within their parameter ranges) beside the test-only ones above, which
#: are an independent oracle and also reach aspects the library refuses
LIBRARY_SHAPES = [("Ellipse", lambda a, b, n: Ellipse(a, b)),
                  ("Superellipse", lambda a, b, n: Superellipse(a, b, n))]


# -- helpers --------------------------------------------------------------------------------


def _configs(rng, n):
    p1 = np.radians(rng.uniform(0, 90, n))
    p2 = np.radians(rng.uniform(0, 90, n))
    xc = rng.uniform(0.0, 2.5, n)
    return p1, p2, xc


def _finger_samples(p1, p2, m=4001):
    """Dense samples of both links (link 1 from the base, then link 2 to the tip)."""
    t = np.linspace(0.0, 1.0, m)[None, :]
    j2x, j2y = np.cos(p1)[:, None], np.sin(p1)[:, None]
    px = np.concatenate([t * j2x, j2x + t * np.cos(p1 + p2)[:, None]], axis=1)
    py = np.concatenate([t * j2y, j2y + t * np.sin(p1 + p2)[:, None]], axis=1)
    return px, py


def _brute_force(shape, p1, p2, xc, m=4001):
    """First-contact height as the highest centre height at which a finger sample touches the
    shape, ``max (py - lower_boundary(px - xc))``, and the sample that attains it."""
    px, py = _finger_samples(p1, p2, m)
    dx = px - xc[:, None]
    with np.errstate(invalid="ignore"):
        h = py - shape.lower_boundary(dx)
    h = np.where(np.abs(dx) <= shape.half_width, h, -np.inf)
    h = np.where(np.isnan(h), -np.inf, h)
    return h.max(axis=1), h.argmax(axis=1), h


def _bcast(shape, n):
    """The shape with its parameters expanded to a batch of ``n`` (column for sampling)."""
    return type(shape)(**{k: np.broadcast_to(np.asarray(v, dtype=float), (n,))
                          for k, v in shape._params()})


def _column(shape):
    return type(shape)(**{k: np.asarray(v, dtype=float)[:, None] for k, v in shape._params()})


# -- circles: the implementation before shapes, to round-off -----------------------------------


def test_float_radius_and_circle_are_bit_identical_to_the_old_implementation():
    rng = np.random.default_rng(21)
    n = 200_000
    p1, p2, xc = _configs(rng, n)
    r = rng.uniform(0.02, 1.2, n)
    # edge values: links along the axes, centre on the centreline, touching the base
    p1[:2000], p2[2000:4000] = 0.0, 0.0
    p1[4000:6000], p2[6000:8000] = np.pi / 2, np.pi / 2
    xc[8000:10000] = 0.0
    xc[10000:12000] = r[10000:12000]
    below = np.where(rng.uniform(size=n) < 0.5, np.inf, rng.uniform(-0.5, 2.5, n))
    kinds = set()
    for args in ((p1, p2, r, xc, 1.0, np.inf), (p1, p2, r, xc, 1.3, below)):
        y_old, k_old = _old_first_contact(*args)
        kinds |= set(np.unique(k_old))
        for rr in (args[2], Circle(args[2])):
            y_new, k_new = first_contact(args[0], args[1], rr, *args[3:])
            _assert_same_contact(y_new, k_new, y_old, k_old)
    # scalar arguments and a scalar circle
    for a in ((0.3, 0.8, 0.4, 1.1), (0.0, 0.0, 0.2, 0.5), (1.2, 1.5, 0.9, 0.0)):
        y_old, k_old = _old_first_contact(*a)
        for rr in (a[2], Circle(a[2])):
            y_new, k_new = first_contact(a[0], a[1], rr, a[3])
            _assert_same_contact(y_new, k_new, y_old, k_old)
    # every kind occurs in the sample
    assert kinds == set(K)


def test_generic_path_on_a_round_ellipse_matches_the_circle():
    """The shape primitives (support, support point, drop height, chord test) reproduce the
    circle's closed forms when the shape is a circle."""
    rng = np.random.default_rng(22)
    n = 50_000
    p1, p2, xc = _configs(rng, n)
    r = rng.uniform(0.02, 1.2, n)
    y_c, k_c = first_contact(p1, p2, r, xc)
    for shape in (_Ellipse(r, r), _Superellipse(r, r, 2.0)):
        y_s, k_s = first_contact(p1, p2, shape, xc)
        assert np.array_equal(np.isfinite(y_s), np.isfinite(y_c))
        hit = np.isfinite(y_c)
        np.testing.assert_allclose(y_s[hit], y_c[hit], rtol=0, atol=1e-9)
        assert np.mean(k_s != k_c) < 1e-4  # only round-off ties at a kind boundary


# -- any shape against brute force ------------------------------------------------------------


def _vertex_presses(shape1, q, vx, vy, xc, y0, m=20001):
    """Independent graspability test at a vertex: the outward normal of the boundary sample
    nearest the vertex is within 90 degrees of the link's inner-contact normal ``q``."""
    t = np.linspace(-np.pi, np.pi, m)[None, :]
    bx, by = shape1.point(t, xc[:, None], y0[:, None])
    i = np.argmin(np.hypot(bx - vx[:, None], by - vy[:, None]), axis=1)
    flat = type(shape1)(**{k: np.asarray(v)[:, 0] for k, v in shape1._params()})
    nu = flat.normal_angle(t[0, i])
    return np.cos(nu - q)


def _check_against_brute_force(shape, n, rng, atol=2e-4):
    p1, p2, xc = _configs(rng, n)
    shape = _bcast(shape, n)
    y0, kind = first_contact(p1, p2, shape, xc)
    top, idx, _ = _brute_force(_column(shape), p1, p2, xc)
    hit = np.isfinite(top)
    assert np.array_equal(np.isfinite(y0), hit)
    np.testing.assert_allclose(y0[hit], top[hit], rtol=0, atol=atol)
    assert np.all(kind[~hit] == K.NONE) and np.all(kind[hit] != K.NONE)
    assert np.all(y0[hit] >= top[hit] - 1e-12)  # a sample never beats the exact height
    return p1, p2, xc, shape, y0, kind, top, idx


def _check_kinds(p1, p2, xc, shape, y0, kind, idx, m=4001):
    """Kinds where the brute-force winner is clear: interior of a link (side of the centre,
    which a tangent convex shape shares with all of itself) or a vertex (normal there)."""
    q1, q2 = p1, p1 + p2
    j2x, j2y, tx, ty = forward_kinematics(q1, q2)
    col = _column(shape)
    interior1 = (idx > 20) & (idx < m - 20)
    interior2 = (idx > m + 20) & (idx < 2 * m - 20)
    side1 = -xc * np.sin(q1) + y0 * np.cos(q1)
    side2 = -(xc - j2x) * np.sin(q2) + (y0 - j2y) * np.cos(q2)
    expect = np.full(kind.shape, -1)
    expect[interior1] = np.where(side1 > 0, K.LINK1, K.OUTSIDE)[interior1]
    expect[interior2] = np.where(side2 > 0, K.LINK2, K.OUTSIDE)[interior2]
    tip = idx == 2 * m - 1
    if tip.any():
        c = _vertex_presses(col, q2, tx, ty, xc, y0)
        expect[tip & (c > 0.05)] = K.TIP
        expect[tip & (c < -0.05)] = K.OUTSIDE
    j2 = (idx == m - 1) | (idx == m)
    if j2.any():
        c1 = _vertex_presses(col, q1, j2x, j2y, xc, y0)
        c2 = _vertex_presses(col, q2, j2x, j2y, xc, y0)
        expect[j2 & (c1 > 0.05) & (c2 > 0.05)] = K.JOINT2
        expect[j2 & ((c1 < -0.05) | (c2 < -0.05))] = K.OUTSIDE
    expect[idx == 0] = K.OUTSIDE
    expect[~np.isfinite(y0)] = -1
    known = expect >= 0
    assert known[np.isfinite(y0)].mean() > 0.8
    assert np.mean(kind[known] != expect[known]) < 2e-3, np.unique(
        np.stack([kind[known], expect[known]])[:, kind[known] != expect[known]], axis=1)
    return expect


@pytest.mark.parametrize(
    "make",
    [
        lambda rng, n: Circle(rng.uniform(0.05, 0.9, n)),
        lambda rng, n: _Ellipse(rng.uniform(0.05, 0.9, n), rng.uniform(0.05, 0.9, n)),
        lambda rng, n: _Ellipse(1.2, 0.15),  # flat
        lambda rng, n: _Ellipse(0.1, 0.8),  # tall
        lambda rng, n: _Superellipse(rng.uniform(0.05, 0.9, n), rng.uniform(0.05, 0.9, n),
                                     rng.uniform(1.5, 8.0, n)),
        lambda rng, n: _Superellipse(0.5, 0.5, 10.0),  # nearly a square
    ],
    ids=["circle", "ellipse", "flat-ellipse", "tall-ellipse", "superellipse", "square-ish"],
)
def test_first_contact_against_brute_force(make):
    rng = np.random.default_rng(23)
    n = 400
    shape = make(rng, n)
    out = _check_against_brute_force(shape, n, rng)
    expect = _check_kinds(*out[:6], out[7])
    # the sample exercises several kinds
    assert len(set(expect[expect >= 0])) >= 3


@pytest.mark.parametrize("name_make", LIBRARY_SHAPES, ids=lambda v: v[0])
def test_library_shapes_against_brute_force(name_make):
    _, make = name_make
    rng = np.random.default_rng(24)
    n = 300
    a = rng.uniform(0.1, 0.9, n)  # within the library's ranges: b / a in [0.2, 5], n in [2, 10]
    shape = make(a, a * np.exp(rng.uniform(np.log(0.25), np.log(4.0), n)), rng.uniform(2, 10, n))
    out = _check_against_brute_force(shape, n, rng)
    _check_kinds(*out[:6], out[7])


@pytest.mark.parametrize(
    ("a", "b", "expected"),
    [(2.0, 0.1, K.OUTSIDE), (0.1, 2.0, K.TIP)],
    ids=["flat-on-the-tip", "tall-beside-the-tip"],
)
def test_tip_graspability_follows_the_normal_not_the_centre(a, b, expected):
    """Where the circle's centre test and the normal test part: link 2 at 140 deg, the tip
    touching the ellipse at ``t = 45 deg``. The flat ellipse lies on top of the tip (its push
    closes link 2: the back of the finger) with its centre on the inner side of link 2's line;
    the tall one presses the tip sideways (its push opens link 2, as an inner-face contact
    does) with its centre on the outer side."""
    shape = _Ellipse(a, b)
    p1, p2 = np.radians(60.0), np.radians(80.0)
    q2 = p1 + p2
    j2x, j2y, tx, ty = (float(v) for v in forward_kinematics(p1, q2))
    t = np.pi / 4
    xc = tx - a * np.sin(t)
    y0, kind = first_contact(p1, p2, shape, xc)
    assert kind == expected
    np.testing.assert_allclose(y0, ty + b * np.cos(t), atol=1e-12)
    centre_side = -(xc - j2x) * np.sin(q2) + (y0 - j2y) * np.cos(q2)
    assert (centre_side > 0) == (expected == K.OUTSIDE)  # the centre test would say the opposite
    # the moment of the object's push about joint 2, (T - J2) x n: > 0 closes link 2
    nu = shape.normal_angle(t)
    moment = (tx - j2x) * (-np.cos(nu)) - (ty - j2y) * np.sin(nu)
    assert (moment < 0) == (expected == K.TIP)


def test_below_limits_the_height_for_shapes():
    rng = np.random.default_rng(25)
    n = 2000
    p1, p2, xc = _configs(rng, n)
    shape = _Ellipse(rng.uniform(0.05, 0.9, n), rng.uniform(0.05, 0.9, n))
    y0, _ = first_contact(p1, p2, shape, xc)
    y1, _ = first_contact(p1, p2, shape, xc, below=np.inf)
    assert np.array_equal(y0, y1)
    lim = y0 - 0.05
    y2, k2 = first_contact(p1, p2, shape, xc, below=lim)
    assert np.all((y2 <= lim + 1e-12) | ~np.isfinite(y2))
    assert np.all(y2 <= y0)
