"""The compiled object primitives (grasplib.engine.objects) and first contact
(grasplib.engine.approach) against the numpy implementation they replace.

The reference is ``tests/shapes_numpy_reference.py``, a frozen copy of the numpy classes of
``grasplib/shapes.py`` and of ``grasplib.geometry.first_contact`` as they were before they were
made to call the compiled code (so this comparison stays meaningful afterwards).

Round-off: numpy picks SIMD kernels for ``arctan2``, ``arcsin``, ``arccos`` and ``power`` at
run time; on AVX-512 CPUs they differ from libm's (which the compiled code calls) in the last
bit, and the iterations carry such a difference on. ``sin``, ``cos``, ``hypot``, ``sqrt`` and
the arithmetic agree bit for bit. The error of a result is ``|compiled - numpy| / max(1,
|numpy|)`` (absolute for angles and the unit-sized lengths here, relative beyond), and each
primitive's tolerance is :data:`FACTOR` times the largest error measured on this sample
(:data:`MEASURED`, on an AVX-512 CPU), rounded up to a power of ten. NaN, ``inf`` and the
first-contact kinds must agree exactly (but at last-bit ties); no test asks for bit equality,
since numpy's kernels differ by CPU.

Left out where the problem itself is ill-posed, so that round-off decides (both
implementations are equally right): the tangent from a point on the boundary (the line's
angle is a double root, and for the superellipse the flat sides make it worse) and rings that
exactly touch the boundary (a double crossing, found or not by a last-bit difference); for
both only the agreement of what is well defined is checked.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import shapes_numpy_reference as ref

from grasplib.codes import ContactKind
from grasplib.engine import approach, objects

K = ContactKind
CX, CY = 0.3, -0.2  # a centre off the origin

#: the tolerance is this many times the largest error measured, rounded up to a power of ten
FACTOR = 100
#: the largest error ``|compiled - numpy| / max(1, |numpy|)`` measured on this module's sample
#: (numpy 2.4 on an AVX-512 CPU; 0.0: bit for bit)
MEASURED = {
    "point": 4.5e-16, "tangent": 4.9e-16, "second_derivs": 3.2e-15, "normal_angle": 2.3e-16,
    "param_of_normal": 2.3e-16, "support": 3.9e-16, "param_of_point": 2.2e-16,
    "gauge": 3.7e-16, "distance": 1.9e-15, "lower_boundary": 5.6e-16, "drop_height": 5.6e-16,
    "curvature_radius": 3.2e-16, "tangent_from": 3.2e-15, "tangent_from_near": 7.1e-12,
    "ring_angle": 4.1e-14, "first_contact": 3.8e-15,
}
TOL = {k: 10.0 ** np.ceil(np.log10(FACTOR * v)) for k, v in MEASURED.items()}


# -- the sample ---------------------------------------------------------------------------------

def _shapes():
    """``(reference shape, (kind, a, b, n))`` pairs: systematic and seeded random sizes,
    aspects b/a in [0.2, 5] and exponents in [2, 10]."""
    rng = np.random.default_rng(41)
    out = [(ref.Circle(r), (0.0, r, r, 2.0)) for r in (0.05, 0.7, 1.3)]
    out += [(ref.Circle(r), (0.0, r, r, 2.0)) for r in rng.uniform(0.1, 1.5, 3)]
    sizes = [(0.6, asp) for asp in (0.2, 0.5, 1.0, 2.0, 5.0)]
    sizes += list(zip(rng.uniform(0.1, 1.5, 4), np.exp(rng.uniform(np.log(0.2), np.log(5), 4)),
                      strict=True))
    for s, asp in sizes:
        a, b = s / np.sqrt(asp), s * np.sqrt(asp)
        out.append((ref.Ellipse(a, b), (1.0, a, b, 2.0)))
    cases = [(0.6, asp, n) for asp in (0.2, 1.0, 5.0) for n in (2.0, 3.0, 6.0, 10.0)]
    cases += list(zip(rng.uniform(0.1, 1.5, 6), np.exp(rng.uniform(np.log(0.2), np.log(5), 6)),
                      rng.uniform(2.0, 10.0, 6), strict=True))
    for s, asp, n in cases:
        a, b = s / np.sqrt(asp), s * np.sqrt(asp)
        out.append((ref.Superellipse(a, b, n), (2.0, a, b, n)))
    return out


SHAPES = _shapes()
IDS = [f"{type(s).__name__}-{i}" for i, (s, _) in enumerate(SHAPES)]


def _columns(sh, size):
    return np.repeat(np.asarray(sh, dtype=float)[:, None], size, axis=1)


def _run(mapped, sh, *args):
    """A ``map_*`` loop of :mod:`grasplib.engine.objects` for one shape over the arguments
    (broadcast): its result rows."""
    args = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in args))
    flat = [x.ravel() for x in args]
    return mapped(np.vstack([_columns(sh, flat[0].size), *flat]))


def _params(rng, m=200):
    """Parameters: a grid over several turns, random ones, the axis points, NaN."""
    special = np.array([0.0, 0.5 * np.pi, -0.5 * np.pi, np.pi, -np.pi, 2 * np.pi, 1e-9,
                        np.pi / 4, np.nan])
    return np.concatenate([np.linspace(-7.0, 7.0, m), rng.uniform(-4.0, 4.0, m), special])


@functools.cache
def _points(i):
    """Points for shape ``i``: ``C + rho (P(t) - C)`` for ``rho`` = 0 (the centre), inside,
    on the boundary, outside and far; points on the axes through ``C``; NaN coordinates.
    Returns ``(px, py, on_boundary)``."""
    shape = SHAPES[i][0]
    rng = np.random.default_rng(100 + i)
    t = rng.uniform(-np.pi, np.pi, 240)
    rho = np.concatenate([[0.0] * 4, rng.uniform(0.05, 0.95, 60), [1.0] * 60,
                          rng.uniform(1.05, 3.0, 96), [0.999999, 1.000001] * 10])
    bx, by = shape.point(t, CX, CY)
    px, py = CX + rho * (bx - CX), CY + rho * (by - CY)
    on = rho == 1.0
    # on the axes: inside, on the boundary and outside
    w, h = float(shape.half_width), float(shape.half_height)
    f = np.array([0.0, 0.3, 1.0, 1.7, -0.3, -1.0, -1.7])
    ax = np.concatenate([CX + w * f, np.full(7, CX)])
    ay = np.concatenate([np.full(7, CY), CY + h * f])
    on_axis = np.abs(np.abs(np.concatenate([f, f])) - 1.0) == 0.0
    nan = np.array([np.nan, 0.1, np.nan]), np.array([0.2, np.nan, np.nan])
    return (np.concatenate([px, ax, nan[0]]), np.concatenate([py, ay, nan[1]]),
            np.concatenate([on, on_axis, [False] * 3]))


def _error(name, comp, want, keep=None):
    """Largest ``|comp - want| / max(1, |want|)`` after checking that NaN and infinities
    agree (only where ``keep``)."""
    comp = np.asarray(comp, dtype=float)
    want = np.broadcast_to(np.asarray(want, dtype=float), comp.shape)
    if keep is not None:
        comp, want = comp[..., keep], want[..., keep]
    nan_c, nan_w = np.isnan(comp), np.isnan(want)
    assert np.array_equal(nan_c, nan_w), (name, np.nonzero(nan_c != nan_w))
    fin = np.isfinite(want)
    assert np.array_equal(comp[~fin & ~nan_w], want[~fin & ~nan_w]), name
    if not fin.any():
        return 0.0
    return float(np.max(np.abs(comp[fin] - want[fin]) / np.maximum(1.0, np.abs(want[fin]))))


# -- the comparisons ---------------------------------------------------------------------------

def _primitive_errors(i):
    """``{primitive: largest error}`` for shape ``i`` (every primitive of the class)."""
    shape, sh = SHAPES[i]
    rng = np.random.default_rng(200 + i)
    t = _params(rng)
    px, py, on = _points(i)
    err = {}

    def put(name, comp, want, keep=None):
        want = want if isinstance(want, tuple) else (want,)
        e = max(_error(name, c, w, keep) for c, w in zip(comp, want, strict=True))
        err[name] = max(err.get(name, 0.0), e)

    with np.errstate(all="ignore"):
        put("point", _run(objects.map_point, sh, t, CX, CY), shape.point(t, CX, CY))
        put("tangent", _run(objects.map_tangent, sh, t), shape.tangent(t))
        put("normal_angle", _run(objects.map_normal_angle, sh, t), shape.normal_angle(t))
        put("param_of_normal", _run(objects.map_param_of_normal, sh, t),
            shape.param_of_normal(t))
        put("support", _run(objects.map_support, sh, t), shape.support(t))
        put("param_of_point", _run(objects.map_param_of_point, sh, px, py, CX, CY),
            shape.param_of_point(px, py, CX, CY))
        put("gauge", _run(objects.map_gauge, sh, px, py, CX, CY), shape.gauge(px, py, CX, CY))
        put("distance", _run(objects.map_distance, sh, px, py, CX, CY),
            shape.distance(px, py, CX, CY))
        x = np.concatenate([np.linspace(-1.2, 1.2, 241), [-1.0, 1.0, 0.0, np.nan]])
        x = x * shape.half_width
        put("lower_boundary", _run(objects.map_lower_boundary, sh, x), shape.lower_boundary(x))
        qx, qy = CX + x, np.resize(py, x.size)
        put("drop_height", _run(objects.map_drop_height, sh, qx, qy, CX),
            shape.drop_height(qx, qy, CX))
        put("drop_height", _run(objects.map_drop_height, sh, qx, np.nan, CX),
            shape.drop_height(qx, np.nan, CX))
        if isinstance(shape, ref.Ellipse):
            put("curvature_radius", _run(objects.map_curvature_radius, sh, t),
                shape.curvature_radius(t))
        if isinstance(shape, ref.Superellipse):
            put("second_derivs", _run(objects.map_second_derivs, sh, t),
                shape._second_derivs(t))
        # the tangent from a point: apart within 1e-3 of the boundary (where the line's angle
        # is nearly a double root: round-off grows as 1/sqrt(gauge - 1)), not from points on
        # the boundary (ill-posed)
        gap = np.abs(shape.gauge(px, py, CX, CY) - 1.0)
        comp = _run(objects.map_tangent_from, sh, px, py, CX, CY)
        want = shape.tangent_from(px, py, CX, CY)
        put("tangent_from", comp, want, ~on & ~(gap <= 1e-3))
        put("tangent_from_near", comp, want, ~on & (gap > 1e-9) & (gap <= 1e-3))
        # from a point on the boundary (inside or outside by round-off) the line is the
        # tangent there to about sqrt(round-off); the distance to the point of tangency is
        # not determined along the flat stretches of a superellipse (measured: up to 0.16 b)
        comp = _run(objects.map_tangent_from, sh, px[on], py[on], CX, CY)
        want = shape.tangent_from(px[on], py[on], CX, CY)
        found = np.isfinite(comp[0]) & np.isfinite(want[0])
        assert np.all(np.abs(comp[0] - want[0])[found] < 1e-6)  # measured: 9.2e-8
        assert np.all(comp[1][found] < 0.2 * max(shape.half_width, shape.half_height))
    return err


def _ring_errors(i):
    """Largest error of ``ring_angle`` (both branches) for shape ``i``: centres ``O``
    inside, on and outside the shape, rings that miss (smaller than the distance to the
    boundary, larger than the farthest point), cross it, and touch it (checked apart)."""
    shape, sh = SHAPES[i]
    rng = np.random.default_rng(300 + i)
    px, py, on = _points(i)
    ok = np.isfinite(px) & np.isfinite(py)
    ox, oy = px[ok], py[ok]
    with np.errstate(all="ignore"):
        d = np.abs(shape.distance(ox, oy, CX, CY))
    far = np.hypot(ox - CX, oy - CY) + np.maximum(shape.half_width, shape.half_height)
    crossing = d + rng.uniform(0.02, 0.98, ox.size) * (far - d)
    radii = [0.5 * d, far * 1.05, crossing, rng.uniform(0.0, 3.0, ox.size)]
    err = 0.0
    for br in (1.0, -1.0):
        for r in radii:
            with np.errstate(all="ignore"):
                comp = _run(objects.map_ring_angle, sh, ox, oy, r, CX, CY, br)[0]
                want = shape.ring_angle(ox, oy, r, CX, CY, br)
            err = max(err, _error("ring_angle", comp, want))
        # NaN anywhere gives NaN
        comp = _run(objects.map_ring_angle, sh, [np.nan, 2.0, 2.0, 2.0], [2.0, 2.0, 2.0, 2.0],
                    [2.5, np.nan, 2.5, 2.5], [0.0, 0.0, np.nan, 0.0], 0.0,
                    [br, br, br, np.nan])[0]
        if not isinstance(shape, ref.Circle):
            assert np.all(np.isnan(comp))
        # touching rings: where both find crossings they agree to sqrt(round-off)
        with np.errstate(all="ignore"):
            comp = _run(objects.map_ring_angle, sh, ox, oy, d, CX, CY, br)[0]
            want = shape.ring_angle(ox, oy, d, CX, CY, br)
        both = np.isfinite(comp) & np.isfinite(want)
        assert np.all(np.abs(comp[both] - want[both]) < 1e-5)
        assert np.mean(np.isfinite(comp) != np.isfinite(want)) < 0.05
    return err


@pytest.mark.parametrize("i", range(len(SHAPES)), ids=IDS)
def test_primitives_match_numpy(i):
    err = _primitive_errors(i)
    err["ring_angle"] = _ring_errors(i)
    bad = {k: v for k, v in err.items() if v > TOL[k]}
    assert not bad, (bad, {k: TOL[k] for k in bad})


def test_per_element_shapes_match_numpy():
    """A batch of mixed ellipses and superellipses, one per element (the reference's
    per-element paths, e.g. the superellipse sampled with one exponent per row)."""
    rng = np.random.default_rng(7)
    m = 300
    a = rng.uniform(0.1, 1.5, m)
    b = a * np.exp(rng.uniform(np.log(0.2), np.log(5.0), m))
    n = rng.uniform(2.0, 10.0, m)
    px, py = rng.uniform(-3, 3, m), rng.uniform(-3, 3, m)
    for shape, kind in ((ref.Ellipse(a, b), 1.0), (ref.Superellipse(a, b, n), 2.0)):
        cols = np.vstack([np.full(m, kind), a, b, n if kind == 2.0 else np.full(m, 2.0)])
        z = np.vstack([cols, px, py, np.full(m, CX), np.full(m, CY)])
        assert _error("distance", objects.map_distance(z)[0],
                      shape.distance(px, py, CX, CY)) <= TOL["distance"]
        with np.errstate(all="ignore"):
            assert _error("tangent_from", objects.map_tangent_from(z),
                          np.array(shape.tangent_from(px, py, CX, CY))) <= TOL["tangent_from"]
        r = rng.uniform(0.0, 3.0, m)
        for br in (1.0, -1.0):
            z = np.vstack([cols, px, py, r, np.full(m, CX), np.full(m, CY), np.full(m, br)])
            assert _error("ring_angle", objects.map_ring_angle(z)[0],
                          shape.ring_angle(px, py, r, CX, CY, br)) <= TOL["ring_angle"]


def test_scalar_functions_are_the_loops():
    """Called from Python one element at a time, the scalar functions give the loops'
    numbers exactly (the same compiled code)."""
    rng = np.random.default_rng(8)
    for _, sh in SHAPES[::4]:
        t, px, py, r = rng.uniform(-3, 3), rng.uniform(-2, 2), rng.uniform(-2, 2), 1.3
        got = [objects.point(sh, t, CX, CY), objects.tangent(sh, t),
               objects.normal_angle(sh, t), objects.param_of_normal(sh, t),
               objects.param_of_point(sh, px, py, CX, CY), objects.support(sh, t),
               objects.gauge(sh, px, py, CX, CY), objects.distance(sh, px, py, CX, CY),
               objects.lower_boundary(sh, 0.1), objects.drop_height(sh, px, py, CX),
               objects.tangent_from(sh, px, py, CX, CY),
               objects.ring_angle(sh, px, py, r, CX, CY, 1.0)]
        loops = [(objects.map_point, (t, CX, CY)), (objects.map_tangent, (t,)),
                 (objects.map_normal_angle, (t,)), (objects.map_param_of_normal, (t,)),
                 (objects.map_param_of_point, (px, py, CX, CY)), (objects.map_support, (t,)),
                 (objects.map_gauge, (px, py, CX, CY)), (objects.map_distance, (px, py, CX, CY)),
                 (objects.map_lower_boundary, (0.1,)), (objects.map_drop_height, (px, py, CX)),
                 (objects.map_tangent_from, (px, py, CX, CY)),
                 (objects.map_ring_angle, (px, py, r, CX, CY, 1.0))]
        for g, (loop, args) in zip(got, loops, strict=True):
            want = _run(loop, sh, *args)[:, 0]
            np.testing.assert_array_equal(np.atleast_1d(np.asarray(g, dtype=float)), want)
        assert objects.half_width(sh) == sh[1]
        assert objects.half_height(sh) == (sh[1] if sh[0] == objects.CIRCLE else sh[2])


def test_shape_tuple_columns():
    from grasplib.shapes import Circle, Ellipse, Superellipse

    np.testing.assert_array_equal(objects.shape_tuple_columns(0.5, 2),
                                  [[0, 0], [0.5, 0.5], [0.5, 0.5], [2, 2]])
    np.testing.assert_array_equal(objects.shape_tuple_columns(Circle(np.array([1.0, 2.0])), 2),
                                  [[0, 0], [1, 2], [1, 2], [2, 2]])
    np.testing.assert_array_equal(objects.shape_tuple_columns(Ellipse(1.0, 2.0), 3)[:, 0],
                                  [1, 1, 2, 2])
    cols = objects.shape_tuple_columns(Superellipse(np.array([1.0, 2.0]), 1.5, 4.0), 2)
    np.testing.assert_array_equal(cols, [[2, 2], [1, 2], [1.5, 1.5], [4, 4]])
    with pytest.raises(TypeError):
        objects.shape_tuple_columns(object(), 1)


# -- first contact ------------------------------------------------------------------------------

def _finger_grid(rng):
    """Rest angles over [0, 90] deg (both ends included), offsets from the centreline to
    beyond the finger, and a ``below`` that is infinite or cuts the heights."""
    p = np.radians(np.linspace(0.0, 90.0, 7))
    p1, p2, xc = (v.ravel() for v in np.meshgrid(p, p, np.linspace(0.0, 2.2, 12),
                                                    indexing="ij"))
    m = 400
    p1 = np.concatenate([p1, np.radians(rng.uniform(0, 90, m)), [np.nan, 0.3, 0.3]])
    p2 = np.concatenate([p2, np.radians(rng.uniform(0, 90, m)), [0.5, np.nan, 0.5]])
    xc = np.concatenate([xc, rng.uniform(0.0, 2.5, m), [0.5, 0.5, np.nan]])
    below = np.where(rng.uniform(size=p1.size) < 0.5, np.inf, rng.uniform(-0.5, 2.0, p1.size))
    return p1, p2, xc, below


def _compiled_first_contact(p1, p2, sh, xc, l, below):
    z = np.vstack([p1, p2, _columns(sh, p1.size), np.broadcast_to(xc, p1.shape),
                   np.broadcast_to(l, p1.shape), np.broadcast_to(below, p1.shape)])
    y0, kind = np.empty(p1.size), np.empty(p1.size, dtype=np.int64)
    approach.map_first_contact(z, y0, kind)
    return y0, kind


def _ref_ties(p1, p2, shape, xc, l, below):
    """Where the reference's two highest candidates (in :func:`ref.first_contact`'s order)
    are within round-off (``1e-13``) of each other: a tie that a last-bit difference
    decides."""
    q1, q2 = p1, p1 + p2
    j2x, j2y, tx, ty = ref.forward_kinematics(q1, q2, l)
    zero = np.zeros_like(q1)
    with np.errstate(all="ignore"):
        l1_in, l1_out = ref._segment_candidates(zero, zero, q1, xc, shape, l)
        l2_in, l2_out = ref._segment_candidates(j2x, j2y, q2, xc, shape, l)
        cands = np.stack(np.broadcast_arrays(
            l1_in, ref._vertex_candidate(tx, ty, xc, shape), l2_in,
            ref._vertex_candidate(j2x, j2y, xc, shape), l1_out, l2_out,
            ref._vertex_candidate(zero, zero, xc, shape)))
    cands = np.where(cands <= below + 1e-12, cands, -np.inf)
    lo, hi = np.sort(cands, axis=0)[-2:]
    with np.errstate(invalid="ignore"):
        return np.isfinite(lo) & (hi - lo <= 1e-13 * np.maximum(1.0, np.abs(hi)))


def test_first_contact_matches_numpy():
    """Heights within round-off (the circle's were bit for bit on an AVX-512 CPU); the same
    kinds, except at exact
    ties between two candidates that the reference's last bits decide (measured: 11 of
    about 70,000, all with link 1 horizontal and the flat underside of a superellipse on its
    interior and on the base point or joint 2, where the reference's support
    ``(b^m)^(1/m)`` is ``b`` less an ulp and the compiled one ``b``, as in exact
    arithmetic)."""
    rng = np.random.default_rng(9)
    p1, p2, xc, below = _finger_grid(rng)
    kinds, err, ties, total = set(), 0.0, 0, 0
    for shape, sh in SHAPES:
        for l, bel in ((1.0, np.inf), (1.3, below)):
            with np.errstate(all="ignore"):
                y_ref, k_ref = ref.first_contact(p1, p2, shape, xc, l, bel)
            y0, kind = _compiled_first_contact(p1, p2, sh, xc, l, bel)
            kinds |= set(np.unique(k_ref))
            differ = kind != k_ref
            if differ.any():
                tie = _ref_ties(p1, p2, shape, xc, l, bel)
                assert np.all(tie[differ]), np.nonzero(differ & ~tie)
                ties += int(differ.sum())
            total += kind.size
            err = max(err, _error("first_contact", y0, y_ref))
    assert kinds == set(K)
    assert ties <= 5e-4 * total, ties
    assert err <= TOL["first_contact"], err


def test_first_contact_scalar():
    sh = (1.0, 0.4, 0.7, 2.0)
    y, k = approach.first_contact(0.5, 0.9, sh, 0.4, 1.0, np.inf)
    y_ref, k_ref = ref.first_contact(0.5, 0.9, ref.Ellipse(0.4, 0.7), 0.4)
    assert k == k_ref and abs(y - y_ref) <= TOL["first_contact"]
    y, k = approach.first_contact(0.5, 0.9, (0.0, 0.4, 0.4, 2.0), 0.4, 1.0, np.inf)
    y_ref, k_ref = ref.first_contact(0.5, 0.9, 0.4, 0.4)
    assert k == k_ref and abs(y - y_ref) <= TOL["first_contact"]
