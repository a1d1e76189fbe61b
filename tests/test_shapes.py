"""Object shapes (grasplib.shapes): every primitive against a densely sampled boundary."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from grasplib.shapes import Circle, Ellipse, Superellipse

pytestmark = pytest.mark.filterwarnings("error")  # no warning may escape a primitive

CX, CY = 0.3, -0.2  # a centre off the origin
M = 200_000  # boundary samples of the brute-force references

SHAPES = {
    "circle": Circle(0.7),
    "ellipse-1/3": Ellipse(0.9, 0.3),
    "ellipse-1": Ellipse(0.6, 0.6),
    "ellipse-3": Ellipse(0.3, 0.9),
    "super-2": Superellipse(0.8, 0.5, 2.0),
    "super-4": Superellipse(0.9, 0.45, 4.0),
    "super-8": Superellipse(0.4, 0.9, 8.0),
    "super-10-1/5": Superellipse(1.0, 0.2, 10.0),
}
NEW = [k for k in SHAPES if k != "circle"]


def params(shape):
    return {k: np.asarray(v, dtype=float) for k, v in shape._params()}


def implicit(shape, x, y):
    """Left-hand side of the shape's implicit equation (1 on the boundary), written out
    independently of the class."""
    p, x, y = params(shape), x - CX, y - CY
    if isinstance(shape, Circle):
        return (x * x + y * y) / p["r"] ** 2
    if isinstance(shape, Ellipse):
        return (x / p["a"]) ** 2 + (y / p["b"]) ** 2
    return np.abs(x / p["a"]) ** p["n"] + np.abs(y / p["b"]) ** p["n"]


@functools.cache
def sampled(name):
    """``(x, y, spacing, kappa)``: M boundary points of ``point(t)`` about ``(CX, CY)``, the
    largest distance between neighbours and a bound on the curvature."""
    shape = SHAPES[name]
    t = np.linspace(-np.pi, np.pi, M, endpoint=False)
    x, y = shape.point(t, CX, CY)
    seg = np.hypot(np.diff(x, append=x[0]), np.diff(y, append=y[0]))
    turn = np.abs(np.diff(np.unwrap(np.arctan2(np.diff(y, append=y[0]),
                                               np.diff(x, append=x[0]))), append=0.0))
    return x, y, seg.max(), float(np.max(turn[:-1] / seg[:-1]))


def rows(n, chunk=25):
    return (slice(i, min(i + chunk, n)) for i in range(0, n, chunk))


def brute_distance(name, px, py):
    x, y = sampled(name)[:2]
    out = np.empty(px.shape)
    for sl in rows(px.size):
        out[sl] = np.min(np.hypot(x - px[sl, None], y - py[sl, None]), axis=1)
    return out


def queries(seed, n, span=2.2):
    rng = np.random.default_rng(seed)
    return CX + rng.uniform(-span, span, n), CY + rng.uniform(-span, span, n)


# -- the boundary ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", SHAPES)
def test_point_tangent_normal(name):
    shape = SHAPES[name]
    t = np.linspace(-3 * np.pi, 3 * np.pi, 2001)
    px, py = shape.point(t, CX, CY)
    np.testing.assert_allclose(implicit(shape, px, py), 1.0, atol=1e-13)
    np.testing.assert_allclose(shape.gauge(px, py, CX, CY), 1.0, atol=1e-13)
    # tangent against central differences
    h = 1e-6
    (xp, yp), (xm, ym) = shape.point(t + h), shape.point(t - h)
    tx, ty = shape.tangent(t)
    np.testing.assert_allclose(tx, (xp - xm) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(ty, (yp - ym) / (2 * h), atol=1e-8)
    # counter-clockwise: (P - C) x P' > 0
    assert np.all((px - CX) * ty - (py - CY) * tx > 0.0)
    # the normal is perpendicular to the tangent and points outwards
    nu = shape.normal_angle(t)
    nx, ny = np.sin(nu), -np.cos(nu)
    np.testing.assert_allclose((nx * tx + ny * ty) / np.hypot(tx, ty), 0.0, atol=1e-13)
    assert np.all(nx * (px - CX) + ny * (py - CY) > 0.0)
    # the normal angle is continued from t (the circle's nu = t)
    assert np.all(np.abs(nu - t) < np.pi / 2 + 1e-12)


@pytest.mark.parametrize("name", SHAPES)
def test_parameter_round_trips(name):
    shape = SHAPES[name]
    t = np.linspace(-3 * np.pi, 3 * np.pi, 3001)
    px, py = shape.point(t, CX, CY)
    wrapped = (t + np.pi) % (2 * np.pi) - np.pi
    back = shape.param_of_point(px, py, CX, CY)
    np.testing.assert_allclose(np.sin(back - wrapped), 0.0, atol=1e-13)
    assert np.all(np.abs(back) <= np.pi)
    # the ray from C: scaled points keep their parameter
    for lam in (0.25, 3.0):
        q = shape.param_of_point(CX + lam * (px - CX), CY + lam * (py - CY), CX, CY)
        np.testing.assert_allclose(np.sin(q - wrapped), 0.0, atol=1e-13)
    nu = shape.normal_angle(t)
    np.testing.assert_allclose(shape.normal_angle(shape.param_of_normal(nu)), nu, atol=1e-12)
    back = shape.param_of_normal(nu)
    n = float(params(shape).get("n", 2.0))
    if n == 2.0:
        np.testing.assert_allclose(back, t, atol=1e-12)
    else:
        # t(nu) is singular at the axis points (zero curvature): exact away from them,
        # and everywhere the same support line
        away = np.abs(np.sin(2 * t)) > 0.3
        np.testing.assert_allclose(back[away], t[away], atol=1e-9)
        assert np.all(np.abs(back - t) < 0.05)
    qx, qy = shape.point(back, CX, CY)
    h = np.sin(nu) * (qx - CX) - np.cos(nu) * (qy - CY)
    np.testing.assert_allclose(h, shape.support(nu), atol=1e-12)


@pytest.mark.parametrize("name", SHAPES)
def test_support_is_the_max_over_the_boundary(name):
    shape = SHAPES[name]
    x, y, gap, kappa = sampled(name)
    nu = np.linspace(-np.pi, np.pi, 73)
    brute = np.array([np.max(np.sin(v) * (x - CX) - np.cos(v) * (y - CY)) for v in nu])
    h = shape.support(nu)
    assert np.all(h >= brute - 1e-13)
    assert np.all(h - brute <= kappa * gap * gap + 1e-13)
    # the support point is the point of param_of_normal(nu) and has normal nu
    px, py = shape.point(shape.param_of_normal(nu), CX, CY)
    np.testing.assert_allclose(np.sin(nu) * (px - CX) - np.cos(nu) * (py - CY), h, atol=1e-12)


@pytest.mark.parametrize("name", SHAPES)
def test_gauge_and_distance(name):
    shape = SHAPES[name]
    _, _, gap, kappa = sampled(name)
    px, py = queries(1, 150)
    g = shape.gauge(px, py, CX, CY)
    d = shape.distance(px, py, CX, CY)
    brute = brute_distance(name, px, py)
    assert np.all((d < 0) == (g < 1)) and np.any(d < 0) and np.any(d > 0)
    assert np.all(brute >= np.abs(d) - 1e-12)  # a sample is never nearer than the boundary
    assert np.all(brute - np.abs(d) <= gap * gap / 8 * (1 / np.abs(d) + kappa) + 1e-12)
    # gauge: scale about C that puts a point on the boundary
    t = np.linspace(-np.pi, np.pi, 101)
    bx, by = shape.point(t, CX, CY)
    for lam in (0.5, 1.0, 2.0):
        np.testing.assert_allclose(
            shape.gauge(CX + lam * (bx - CX), CY + lam * (by - CY), CX, CY), lam, rtol=1e-13)
    # exact: on the boundary 0, and a point pushed out along the normal is at that distance
    np.testing.assert_allclose(shape.distance(bx, by, CX, CY), 0.0, atol=1e-12)
    nu = shape.normal_angle(t)
    for delta in (1e-6, 0.1, 3.0):
        qx, qy = bx + delta * np.sin(nu), by - delta * np.cos(nu)
        np.testing.assert_allclose(shape.distance(qx, qy, CX, CY), delta, rtol=1e-10,
                                   atol=1e-12)
    # the centre is at minus the smaller half-axis
    np.testing.assert_allclose(shape.distance(CX, CY, CX, CY),
                               -min(shape.half_width, shape.half_height), rtol=1e-12)


@pytest.mark.parametrize("name", SHAPES)
def test_lower_boundary_and_drop_height(name):
    shape = SHAPES[name]
    x, y = sampled(name)[:2]
    low = y < CY
    order = np.argsort(x[low])
    xs, ys = x[low][order] - CX, y[low][order] - CY
    w = shape.half_width
    u = np.linspace(-0.999 * w, 0.999 * w, 501)
    np.testing.assert_allclose(shape.lower_boundary(u), np.interp(u, xs, ys), atol=1e-8)
    np.testing.assert_allclose(shape.lower_boundary(np.array([-w, w])), 0.0, atol=1e-7)
    assert np.all(np.isnan(shape.lower_boundary(np.array([-1.01 * w, 1.01 * w]))))
    # drop height: the descending shape touches P from above with its lower half
    rng = np.random.default_rng(2)
    px, py = CX + rng.uniform(-1.5 * w, 1.5 * w, 200), rng.uniform(-1.0, 1.0, 200)
    yc = shape.drop_height(px, py, CX)
    beside = np.abs(px - CX) > w
    assert np.all(yc[beside] == -np.inf) and np.all(np.isfinite(yc[~beside]))
    np.testing.assert_allclose(shape.gauge(px[~beside], py[~beside], CX, yc[~beside]), 1.0,
                               atol=1e-6)
    assert np.all(py[~beside] <= yc[~beside] + 1e-12)
    np.testing.assert_allclose(yc[~beside], py[~beside] - np.interp(px[~beside] - CX, xs, ys),
                               atol=1e-8)


# -- lines and rings ------------------------------------------------------------------------
@pytest.mark.parametrize("name", SHAPES)
def test_tangent_from(name):
    shape = SHAPES[name]
    x, y, gap, kappa = sampled(name)
    jx, jy = queries(3, 120, span=3.0)
    out = shape.gauge(jx, jy, CX, CY) > 1.0
    q, s, t = shape.tangent_from(jx, jy, CX, CY)
    assert np.all(np.isnan(q[~out]) & np.isnan(s[~out]) & np.isnan(t[~out]))
    q, s, t, jx, jy = q[out], s[out], t[out], jx[out], jy[out]
    assert np.all(s > 0)
    px, py = shape.point(t, CX, CY)
    np.testing.assert_allclose(jx + s * np.cos(q), px, atol=1e-12)
    np.testing.assert_allclose(jy + s * np.sin(q), py, atol=1e-12)
    np.testing.assert_allclose(np.sin(shape.normal_angle(t) - q), 0.0, atol=1e-12)
    for sl in rows(q.size):
        left = (np.cos(q[sl, None]) * (y - jy[sl, None])
                - np.sin(q[sl, None]) * (x - jx[sl, None])).min(axis=1)
        assert np.all(left >= -1e-12)  # every sample on the left of the line
        assert np.all(left <= kappa * gap * gap)  # and the line touches
    # from just outside a boundary point: nearly the tangent there, of length nearly 0 (the
    # length grows like delta^(1/n) at the flat axis points of a superellipse)
    tb = np.linspace(-3.0, 3.0, 13)
    bx, by = shape.point(tb, CX, CY)
    jx, jy = bx + 1e-13 * np.sin(tb), by - 1e-13 * np.cos(tb)
    q, s, t = shape.tangent_from(jx, jy, CX, CY)
    p = params(shape)
    n, big, small = float(p.get("n", 2.0)), max(shape.half_width, shape.half_height), min(
        shape.half_width, shape.half_height)
    bound = 3.0 * big * (n * 1e-13 / small) ** (1.0 / n)
    assert np.all(s <= bound) and np.all(np.abs(np.sin(t - tb)) <= bound / small)
    px, py = shape.point(t, CX, CY)
    np.testing.assert_allclose(jx + s * np.cos(q), px, atol=1e-12)
    np.testing.assert_allclose(jy + s * np.sin(q), py, atol=1e-12)


def brute_ring(name, ox, oy, radius):
    """Extreme crossing angles (about O, from the direction O -> C) of the sampled boundary
    with the ring, by linear interpolation between samples; NaN where none."""
    x, y = sampled(name)[:2]
    hi, lo = np.full(ox.size, np.nan), np.full(ox.size, np.nan)
    for i in range(ox.size):
        f = np.hypot(x - ox[i], y - oy[i]) - radius[i]
        k = np.nonzero((f > 0) != (np.roll(f, -1) > 0))[0]
        if k.size == 0:
            continue
        k1 = (k + 1) % x.size
        w = f[k] / (f[k] - f[k1])
        cx, cy = x[k] + w * (x[k1] - x[k]), y[k] + w * (y[k1] - y[k])
        base = np.arctan2(CY - oy[i], CX - ox[i])
        psi = (np.arctan2(cy - oy[i], cx - ox[i]) - base + np.pi) % (2 * np.pi) - np.pi
        hi[i], lo[i] = base + psi.max(), base + psi.min()
    return hi, lo


@pytest.mark.parametrize("name", SHAPES)
def test_ring_angle(name):
    shape = SHAPES[name]
    rng = np.random.default_rng(4)
    ox, oy = queries(5, 60, span=2.5)
    radius = rng.uniform(0.05, 3.0, ox.size)
    a_hi = shape.ring_angle(ox, oy, radius, CX, CY, 1)
    a_lo = shape.ring_angle(ox, oy, radius, CX, CY, -1)
    b_hi, b_lo = brute_ring(name, ox, oy, radius)
    assert np.array_equal(np.isnan(a_hi), np.isnan(b_hi))
    assert np.array_equal(np.isnan(a_lo), np.isnan(b_lo))
    assert 10 < np.sum(np.isnan(a_hi)) < 50
    np.testing.assert_allclose(a_hi, b_hi, atol=1e-6)
    np.testing.assert_allclose(a_lo, b_lo, atol=1e-6)
    # the points are on the boundary at distance R from O
    hit = ~np.isnan(a_hi)
    for ang in (a_hi[hit], a_lo[hit]):
        px, py = ox[hit] + radius[hit] * np.cos(ang), oy[hit] + radius[hit] * np.sin(ang)
        np.testing.assert_allclose(shape.gauge(px, py, CX, CY), 1.0, atol=1e-12)
    # branch +1 counter-clockwise of branch -1, within pi of the direction O -> C
    base = np.arctan2(CY - oy, CX - ox)
    assert np.all(a_hi[hit] >= a_lo[hit])
    assert np.all(np.abs(a_hi[hit] - base[hit]) <= np.pi)
    assert np.all(np.abs(a_lo[hit] - base[hit]) <= np.pi)
    # an array of branches picks per element
    br = np.where(np.arange(ox.size) % 2 == 0, 1.0, -1.0)
    np.testing.assert_array_equal(shape.ring_angle(ox, oy, radius, CX, CY, br),
                                  np.where(br > 0, a_hi, a_lo))


def test_ring_angle_finds_close_crossings():
    # a ring about a point below a flat ellipse, nearly tangent at two symmetric points: four
    # crossings, two pairs closer together than the sample spacing
    shape = Ellipse(1.0, 0.2)
    t = np.linspace(0.3, 1.2, 10)
    # O on the normal at P(t), so P is its nearest point: the ring of radius |OP| (1 + eps)
    # crosses twice near P, |OP| (1 - eps) nowhere
    px, py = shape.point(t)
    nu = shape.normal_angle(t)
    ox, oy = px + 0.5 * np.sin(nu), py - 0.5 * np.cos(nu)
    for eps in (1e-3, 1e-6, 1e-9):
        r = 0.5 * (1.0 + eps)
        a = shape.ring_angle(ox, oy, r, 0.0, 0.0, 1)
        b = shape.ring_angle(ox, oy, r, 0.0, 0.0, -1)
        assert np.all(a > b)
        for ang in (a, b):
            np.testing.assert_allclose(shape.gauge(ox + r * np.cos(ang), oy + r * np.sin(ang)),
                                       1.0, atol=1e-12)
        assert np.all(a - b < 0.2)  # both crossings near P: closer than two sample spacings
    assert np.all(np.isnan(shape.ring_angle(ox, oy, 0.5 * (1 - 1e-9), 0.0, 0.0, 1)))


# -- symmetry and special cases -------------------------------------------------------------
@pytest.mark.parametrize("name", SHAPES)
def test_mirror_symmetry(name):
    shape = SHAPES[name]
    t = np.linspace(-np.pi, np.pi, 401)
    (x1, y1), (x2, y2) = shape.point(t, CX, CY), shape.point(-t, CX, CY)
    np.testing.assert_allclose(x2, 2 * CX - x1, atol=1e-15)
    np.testing.assert_allclose(y2, y1, atol=1e-15)
    (tx1, ty1), (tx2, ty2) = shape.tangent(t), shape.tangent(-t)
    np.testing.assert_allclose((tx2, ty2), (tx1, -ty1), atol=1e-14)
    np.testing.assert_allclose(shape.normal_angle(-t), -shape.normal_angle(t), atol=1e-14)
    np.testing.assert_allclose(shape.param_of_normal(-t), -shape.param_of_normal(t),
                               atol=1e-14)
    np.testing.assert_allclose(shape.support(-t), shape.support(t), atol=1e-15)
    px, py = queries(6, 50)
    np.testing.assert_allclose(shape.distance(2 * CX - px, py, CX, CY),
                               shape.distance(px, py, CX, CY), atol=1e-14)
    radius = np.full(px.size, 1.2)
    a = shape.ring_angle(px, py, radius, CX, CY, 1)
    b = shape.ring_angle(2 * CX - px, py, radius, CX, CY, -1)
    hit = ~np.isnan(a)
    assert np.array_equal(hit, ~np.isnan(b))
    np.testing.assert_allclose(np.sin(a[hit] + b[hit]), 0.0, atol=1e-12)  # b = pi - a
    np.testing.assert_allclose(np.cos(a[hit] + b[hit]), -1.0, atol=1e-12)


def all_primitives(shape, seed):
    """Every primitive on random arguments (a dict of arrays, NaN where undefined)."""
    rng = np.random.default_rng(seed)
    n = 400
    t = rng.uniform(-7.0, 7.0, n)
    px, py = queries(seed, n, span=2.0)
    jx, jy = queries(seed + 1, n, span=2.5)
    r = rng.uniform(0.1, 3.0, n)
    out = {"point": shape.point(t, CX, CY), "tangent": shape.tangent(t),
           "normal_angle": shape.normal_angle(t), "param_of_normal": shape.param_of_normal(t),
           "param_of_point": shape.param_of_point(px, py, CX, CY),
           "support": shape.support(t), "gauge": shape.gauge(px, py, CX, CY),
           "distance": shape.distance(px, py, CX, CY),
           "lower_boundary": shape.lower_boundary(px - CX),
           "drop_height": shape.drop_height(px, py, CX),
           "tangent_from": shape.tangent_from(jx, jy, CX, CY),
           "ring+": shape.ring_angle(jx, jy, r, CX, CY, 1),
           "ring-": shape.ring_angle(jx, jy, r, CX, CY, -1),
           "half": (shape.half_width, shape.half_height), "area": shape.area}
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def assert_same(p, q, atol):
    assert p.keys() == q.keys()
    for k in p:
        assert p[k].shape == q[k].shape, k
        same = (p[k] == q[k]) | (np.isnan(p[k]) & np.isnan(q[k]))
        assert np.array_equal(np.isnan(p[k]), np.isnan(q[k])), k
        diff = np.abs(np.where(same, 0.0, p[k]) - np.where(same, 0.0, q[k]))
        assert diff.max(initial=0.0) <= atol, (k, diff.max())


@pytest.mark.parametrize("a, b", [(0.8, 0.5), (0.3, 0.9), (0.6, 0.6)])
def test_superellipse_2_is_the_ellipse(a, b):
    assert_same(all_primitives(Superellipse(a, b, 2), 7), all_primitives(Ellipse(a, b), 7),
                atol=1e-12)


@pytest.mark.parametrize("r", [0.4, 1.3])
def test_round_ellipse_is_the_circle(r):
    assert_same(all_primitives(Ellipse(r, r), 8), all_primitives(Circle(r), 8), atol=1e-12)


@pytest.mark.parametrize("cls", [Ellipse, Superellipse])
def test_batches_are_per_element(cls):
    a, b = np.array([0.9, 0.5, 0.3, 0.7]), np.array([0.3, 0.5, 0.9, 0.8])
    n = np.array([2.0, 3.5, 8.0, 10.0])
    batch = cls(a, b) if cls is Ellipse else cls(a, b, n)
    rng = np.random.default_rng(9)
    t, r = rng.uniform(-4, 4, 4), rng.uniform(0.2, 2.0, 4)
    px, py = rng.uniform(-2, 2, 4), rng.uniform(-2, 2, 4)
    calls = [("point", (t, CX, CY)), ("tangent", (t,)), ("normal_angle", (t,)),
             ("param_of_normal", (t,)), ("support", (t,)), ("param_of_point", (px, py)),
             ("gauge", (px, py, CX, CY)), ("distance", (px, py, CX, CY)),
             ("lower_boundary", (px / 3,)), ("drop_height", (px / 3, py, 0.0)),
             ("tangent_from", (px * 2, py * 2, CX, CY)),
             ("ring_angle", (px, py, r, CX, CY, 1)), ("ring_angle", (px, py, r, CX, CY, -1))]
    for name, args in calls:
        whole = np.asarray(getattr(batch, name)(*args), dtype=float)
        for i in range(4):
            one = batch.take(i)
            assert np.ndim(one.a) == 0
            part = np.asarray(getattr(one, name)(*(np.asarray(x)[i] if np.ndim(x) else x
                                                   for x in args)), dtype=float)
            np.testing.assert_allclose(whole[..., i], part, atol=1e-13, err_msg=name)
    # 2-D arguments broadcast against the parameter arrays
    grid = np.linspace(-1.5, 1.5, 12).reshape(3, 4)
    assert batch.distance(grid, grid[::-1], CX, CY).shape == (3, 4)
    assert np.shape(batch.ring_angle(grid, -grid, 1.0, 0.0, 0.0, 1)) == (3, 4)
    assert all(np.shape(x) == (3, 4) for x in batch.tangent_from(grid, -1.5, 0.0, 0.0))
    # scalar in, scalar out
    one = batch.take(1)
    assert np.ndim(one.distance(0.1, 0.2)) == 0 and np.ndim(one.tangent_from(2, 2, 0, 0)[0]) == 0


@pytest.mark.parametrize("name", NEW)
def test_nan_in_nan_out(name):
    shape = SHAPES[name]
    v = np.array([0.4, np.nan, 2.0])
    res = [shape.point(v), shape.tangent(v), shape.normal_angle(v), shape.param_of_normal(v),
           shape.support(v), shape.param_of_point(v, 1.0), shape.param_of_point(1.0, v),
           shape.gauge(v, 1.0), shape.distance(v, 0.1), shape.distance(0.1, v),
           shape.distance(0.0, 0.0, v, 0.0), shape.lower_boundary(v * 0.1),
           shape.drop_height(v * 0.1, 0.0, 0.0), shape.drop_height(0.0, v, 0.0),
           shape.tangent_from(v, 2.0, 0.0, 0.0), shape.tangent_from(2.0, v, 0.0, 0.0),
           shape.ring_angle(v, 2.0, 2.0, 0.0, 0.0, 1),
           shape.ring_angle(2.0, 2.0, 2.5 + 0.1 * v, 0, 0, 1),
           shape.ring_angle(2.0, 2.0, 2.5, 0.1 * v, 0.0, -1)]
    for i, r in enumerate(res):
        for x in (r if isinstance(r, tuple) else (r,)):
            assert np.isnan(x[1]) and not np.isnan(x[0]), (i, x)


# -- bookkeeping, constructors and validation -----------------------------------------------
def test_take_broadcast_scaled():
    s = Superellipse(np.array([0.5, 0.6, 0.7]), np.array([0.4, 0.5, 0.6]), 4.0)
    sub = s.take(np.array([True, False, True]))
    np.testing.assert_array_equal(sub.a, [0.5, 0.7])
    assert sub.n == 4.0
    assert s.take(1).a == 0.6
    wide = Ellipse(np.array([0.5, 0.6]), 0.5).broadcast((3, 2))
    assert wide.a.shape == wide.b.shape == (6,)
    np.testing.assert_array_equal(wide.a, [0.5, 0.6] * 3)
    for shape in (Circle(0.5), Ellipse(0.9, 0.3), s):
        big = shape.scaled(2.0)
        t = np.linspace(-3, 3, 50)[:, None]
        np.testing.assert_allclose(big.point(t), 2.0 * np.asarray(shape.point(t)),
                                   rtol=1e-14)
        np.testing.assert_allclose(big.area, 4.0 * shape.area, rtol=1e-14)
    assert s.scaled(2.0).n == 4.0


@pytest.mark.parametrize("name", SHAPES)
def test_area_against_the_sampled_polygon(name):
    x, y = sampled(name)[:2]
    polygon = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    np.testing.assert_allclose(SHAPES[name].area, polygon, rtol=1e-8)


def test_constructors():
    np.testing.assert_allclose(Circle(0.5).area, np.pi * 0.25)
    e = Ellipse.with_area(2.0, 3.0)
    np.testing.assert_allclose([e.area, e.b / e.a], [2.0, 3.0])
    e = Ellipse.with_width(np.array([1.0, 2.0]), 0.2)
    np.testing.assert_allclose(2 * e.half_width, [1.0, 2.0])
    np.testing.assert_allclose(e.half_height, [0.1, 0.2])
    s = Superellipse.with_area(1.5, 0.5, np.array([2.0, 4.0, 10.0]))
    np.testing.assert_allclose(s.area, 1.5)
    np.testing.assert_allclose(s.b / s.a, 0.5)
    np.testing.assert_allclose(Superellipse.with_area(1.5, 0.5, 2.0).a,
                               Ellipse.with_area(1.5, 0.5).a, rtol=1e-14)
    s = Superellipse.with_width(0.8, 5.0, 6)
    assert (s.half_width, s.half_height, s.n) == (0.4, 2.0, 6.0)
    # the area of n = 10 approaches the rectangle's
    assert 0.97 * 4.0 < Superellipse(1.0, 1.0, 10.0).area < 4.0


@pytest.mark.parametrize("call, error, match", [
    (lambda: Ellipse("1", 1.0), TypeError, r"a \(half-width\)"),
    (lambda: Ellipse(1.0, True), TypeError, r"b \(half-height\)"),
    (lambda: Ellipse(None, 1.0), TypeError, r"a \(half-width\)"),
    (lambda: Ellipse(-1.0, 1.0), ValueError, r"a \(half-width\) must be finite and > 0"),
    (lambda: Ellipse(1.0, np.nan), ValueError, r"b \(half-height\)"),
    (lambda: Ellipse(np.inf, 1.0), ValueError, r"a \(half-width\)"),
    (lambda: Ellipse(1.0, 5.5), ValueError, r"aspect b/a .* \[0.2, 5\]"),
    (lambda: Ellipse(np.array([1.0, 1.0]), np.array([1.0, 0.1])), ValueError, r"aspect b/a"),
    (lambda: Ellipse(np.ones(2), np.ones(3)), ValueError, r"must broadcast"),
    (lambda: Superellipse(1.0, 1.0, 1.5), ValueError, r"n \(superellipse exponent\).*\[2, 10\]"),
    (lambda: Superellipse(1.0, 1.0, 11), ValueError, r"n \(superellipse exponent\)"),
    (lambda: Superellipse(1.0, 1.0, "4"), TypeError, r"n \(superellipse exponent\)"),
    (lambda: Superellipse(1.0, 0.1, 4), ValueError, r"aspect b/a"),
    (lambda: Superellipse(np.ones(2), 1.0, np.full(3, 4.0)), ValueError, r"must broadcast"),
    (lambda: Ellipse.with_area(-1.0, 1.0), ValueError, r"area"),
    (lambda: Ellipse.with_area(1.0, 6.0), ValueError, r"aspect \(b/a\)"),
    (lambda: Ellipse.with_width(0.0, 1.0), ValueError, r"width"),
    (lambda: Superellipse.with_area(1.0, 1.0, 12.0), ValueError, r"n \(superellipse"),
    (lambda: Superellipse.with_width(1.0, 0.1, 4.0), ValueError, r"aspect \(b/a\)"),
    (lambda: Circle(-1.0), ValueError, r"r \(object radius\)"),
])
def test_bad_input_names_the_parameter(call, error, match):
    with pytest.raises(error, match=match):
        call()


@pytest.mark.parametrize("n", [2.0, 3.0, 6.0, 10.0])
def test_superellipse_second_derivatives(n):
    # the distance's Newton refinement uses P'' (closed form) with point and tangent
    shape = Superellipse(0.7, 0.4, n)
    t = np.linspace(-3.1, 3.1, 801)
    x, y, dx, dy, ddx, ddy = shape._second_derivs(t)
    np.testing.assert_allclose((x, y), shape.point(t), atol=1e-15)
    np.testing.assert_allclose((dx, dy), shape.tangent(t), atol=1e-15)
    h = 1e-6
    (xp, yp), (xm, ym) = shape.tangent(t + h), shape.tangent(t - h)
    np.testing.assert_allclose(ddx, (xp - xm) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(ddy, (yp - ym) / (2 * h), atol=1e-6)
