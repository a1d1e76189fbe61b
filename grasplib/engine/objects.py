"""The objects' geometric primitives as compiled scalar functions: the one implementation.

A shape is one argument ``sh``, a tuple of four floats ``(kind, a, b, n)``:

* ``(CIRCLE, r, r, 2.0)``: the circle of radius ``r`` (closed forms);
* ``(ELLIPSE, a, b, 2.0)``: the ellipse of half-width ``a`` and half-height ``b`` (closed
  forms except the ring crossings and the Euclidean distance);
* ``(SUPERELLIPSE, a, b, n)``: ``|x/a|^n + |y/b|^n = 1`` (iterative tangent, ring crossings
  and distance).

Every function dispatches on ``sh[0]`` and computes one element of the corresponding method
of :mod:`grasplib.shapes` (whose classes, conventions and parameters are documented there;
their array methods are compiled loops over these functions, ``map_*`` below). Angles are in
radians, lengths in any one unit; the parameter ``t`` and the normal angle ``nu`` follow the
conventions of :mod:`grasplib.shapes` (``t = 0`` the lowest point, counter-clockwise; the
outward normal of angle ``nu`` is ``(sin nu, -cos nu)``).

The iterations are those the vectorised numpy methods had, element by element and with the
same stopping rules (so the numbers are theirs to round-off): bracketed Ridders root finding
(:func:`_ridders`), golden-section minimisation (:func:`_golden_min`), a safeguarded Newton
solve (:func:`tangent_from`, :func:`_nearest_d2`), a sampled search of the whole boundary
for the crossings of a ring (:func:`ring_angle`) and of a quarter of it for the nearest
point (:func:`distance`). A NaN argument or parameter gives NaN from the iterative
primitives of the ellipse and the superellipse (and from :func:`drop_height`); the closed
forms propagate NaN as their arithmetic does.

The ``map_*`` loops evaluate a function over the columns of a 2-D array (built by the array
methods of :mod:`grasplib.shapes`; :func:`shape_tuple_columns` gives its shape rows); the
sampled searches reuse their samples of the boundary along a run of columns with the
same shape (the same numbers as sampling anew).

Compiled with numba through :func:`grasplib._jit.jit` (``error_model='numpy'``).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit

__all__ = [
    "CIRCLE", "ELLIPSE", "SUPERELLIPSE",
    "ROOT_ITERATIONS", "RING_SAMPLES", "DISTANCE_SAMPLES", "GOLDEN_ITERATIONS",
    "TANGENT_ITERATIONS",
    "point", "tangent", "normal_angle", "param_of_normal", "param_of_point", "support",
    "gauge", "distance", "lower_boundary", "drop_height", "tangent_from", "ring_angle",
    "half_width", "half_height", "curvature_radius", "second_derivs", "frame", "support_parts",
    "shape_tuple_columns",
    "map_point", "map_tangent", "map_normal_angle", "map_param_of_normal",
    "map_param_of_point", "map_support", "map_gauge", "map_distance", "map_lower_boundary",
    "map_drop_height", "map_tangent_from", "map_ring_angle", "map_curvature_radius",
    "map_second_derivs",
]

#: Codes of ``sh[0]``.
CIRCLE, ELLIPSE, SUPERELLIPSE = 0.0, 1.0, 2.0

#: Maximum iterations of the bracketed root finder (Ridders; each at least halves the bracket
#: and converges quadratically near a simple root, so a few are used in practice).
ROOT_ITERATIONS = 60
#: Samples of the whole boundary searched for the ring crossings (:func:`ring_angle`).
RING_SAMPLES = 64
#: Samples of a quarter of the boundary searched for the nearest point (superellipse).
DISTANCE_SAMPLES = 32
#: Golden-section steps refining a sampled minimum (each shrinks the bracket by 0.618).
GOLDEN_ITERATIONS = 70
#: Golden-section steps refining a sampled near-zero extremum of the ring residual.
RING_GOLDEN_ITERATIONS = 40
#: Maximum iterations of the safeguarded Newton solves of :func:`tangent_from` and
#: :func:`_nearest_d2` (about 4 are used; the bracket halves on any other step).
TANGENT_ITERATIONS = 60

_PI = np.pi
_HALF_PI = 0.5 * np.pi
_TWO_PI = 2.0 * np.pi
_INV_PHI = 0.5 * (np.sqrt(5.0) - 1.0)
_NAN = np.nan
_INF = np.inf

# residuals of the generic iterations (:func:`_residual`)
# (numpy integers: numba compiles a callee once for them, not once per literal value)
_F_EBERLY, _F_RING, _F_DIST2 = np.int64(0), np.int64(1), np.int64(2)
_ROOT_IT, _GOLDEN_IT, _RING_GOLDEN_IT = (np.int64(ROOT_ITERATIONS), np.int64(GOLDEN_ITERATIONS),
                                         np.int64(RING_GOLDEN_ITERATIONS))


# -- numpy's elementwise rules for scalars (the engine's other layers use them too) -----------

@jit
def _max(a, b):
    """``np.maximum``: NaN if either is NaN."""
    if a != a or b != b:
        return _NAN
    return a if a >= b else b


@jit
def _min(a, b):
    """``np.minimum``: NaN if either is NaN."""
    if a != a or b != b:
        return _NAN
    return a if a <= b else b


@jit
def _fmin(a, b):
    """``np.fmin``: a NaN is ignored."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a <= b else b


@jit
def _clip(a, lo, hi):
    """``np.clip``."""
    return _min(_max(a, lo), hi)


@jit
def _sign(x):
    """``np.sign`` (``0.0`` at zero, NaN at NaN)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    if x == 0.0:
        return 0.0
    return _NAN


@jit
def _near(angle, ref):
    """``angle`` plus the multiple of ``2 pi`` that brings it nearest to ``ref``."""
    return angle + _TWO_PI * np.rint((ref - angle) / _TWO_PI)


@jit
def _wrap(angle):
    """``angle`` reduced to ``[-pi, pi)``."""
    return (angle + _PI) % _TWO_PI - _PI


@jit
def _spow(x, p):
    """``sign(x) |x|^p`` (for ``p > 0``)."""
    return np.copysign(np.abs(x) ** p, x)


@jit
def _isnan4(sh):
    """Whether a parameter of the shape is NaN."""
    return np.isnan(sh[1]) or np.isnan(sh[2]) or np.isnan(sh[3])


# -- the boundary ----------------------------------------------------------------------------------

@jit
def _g(s, c, n):
    """The superellipse's radial factor ``(|sin t|^n + |cos t|^n)^(-1/n)``."""
    return (np.abs(s) ** n + np.abs(c) ** n) ** (-1.0 / n)


@jit
def _offset(sh, t):
    """``(X, Y)`` with ``P(t) = C + (X, -Y)``: circle ``r (sin t, cos t)``, ellipse ``(a sin
    t, b cos t)``, superellipse ``g(t) (a sin t, b cos t)`` with ``g = (|sin t|^n + |cos
    t|^n)^(-1/n)``."""
    kind = sh[0]
    if kind == CIRCLE:
        r = sh[1]
        return r * np.sin(t), r * np.cos(t)
    if kind == ELLIPSE:
        return sh[1] * np.sin(t), sh[2] * np.cos(t)
    s, c = np.sin(t), np.cos(t)
    g = _g(s, c, sh[3])
    return sh[1] * g * s, sh[2] * g * c


@jit
def point(sh, t, cx, cy):
    """Boundary point ``(px, py)`` of parameter ``t`` about the centre ``(cx, cy)``.

    Circle ``C + r (sin t, -cos t)``, ellipse ``C + (a sin t, -b cos t)``, superellipse
    ``C + g(t) (a sin t, -b cos t)`` with ``g = (|sin t|^n + |cos t|^n)^(-1/n)``.
    """
    x, y = _offset(sh, t)
    return cx + x, cy - y


@jit
def tangent(sh, t):
    """Derivative ``(d px / dt, d py / dt)`` of :func:`point`.

    Superellipse: ``g' = -g^(n+1) sin t cos t (|sin t|^(n-2) - |cos t|^(n-2))``, then the
    product rule; ``|sin t|^n = |sin t|^(n-2) sin^2 t`` and ``g^(n+1) = g / (|sin t|^n +
    |cos t|^n)``, so three powers in all.
    """
    kind = sh[0]
    if kind == CIRCLE:
        r = sh[1]
        return r * np.cos(t), r * np.sin(t)
    if kind == ELLIPSE:
        return sh[1] * np.cos(t), sh[2] * np.sin(t)
    a, b, n = sh[1], sh[2], sh[3]
    s, c = np.sin(t), np.cos(t)
    ps, pc = np.abs(s) ** (n - 2.0), np.abs(c) ** (n - 2.0)
    sum_n = ps * (s * s) + pc * (c * c)
    g = sum_n ** (-1.0 / n)
    dg = -(g / sum_n) * s * c * (ps - pc)
    return a * (dg * s + g * c), b * (g * s - dg * c)


@jit
def second_derivs(sh, t):
    """``(X, Y, X', Y', X'', Y'')``: :func:`point` relative to ``C``, :func:`tangent` and the
    second derivative.

    Superellipse: with ``P = |sin t|^n + |cos t|^n``, ``w = sin t cos t (|sin t|^(n-2) -
    |cos t|^(n-2))`` (so ``P' = n w`` and ``g' = -g w / P``), ``w' = (cos^2 t - sin^2 t)
    (|sin t|^(n-2) - |cos t|^(n-2)) + (n - 2)(|sin t|^(n-2) cos^2 t + |cos t|^(n-2) sin^2 t)``
    and ``g'' = (n + 1) g w^2 / P^2 - g w' / P`` (every term bounded for ``n >= 2``). The
    circle and the ellipse: the derivatives of ``(a sin t, -b cos t)``.
    """
    x, y, dx, dy, ddx, ddy, _, _ = frame(sh, t)
    return x, y, dx, dy, ddx, ddy


@jit
def frame(sh, t):
    """The boundary's point, derivatives and normal direction at parameter ``t``, sharing one
    sine and cosine and calling no other trigonometric function: ``(X, Y, X', Y', X'', Y'',
    cos nu, sin nu)``, the first six as :func:`second_derivs`, the last two the unit vector
    of the angle :func:`normal_angle` gives (equal to ``cos(nu)``, ``sin(nu)`` up to
    round-off)."""
    kind = sh[0]
    a, b = sh[1], sh[2]
    s, c = np.sin(t), np.cos(t)
    if kind == CIRCLE:
        return a * s, -b * c, a * c, b * s, -a * s, b * c, c, s
    if kind == ELLIPSE:
        vx, vy = a * c, b * s
        h = np.sqrt(vx * vx + vy * vy)
        return a * s, -b * c, vx, vy, -a * s, b * c, vx / h, vy / h
    n = sh[3]
    ps, pc = np.abs(s) ** (n - 2.0), np.abs(c) ** (n - 2.0)
    ss, cc = s * s, c * c
    total = ps * ss + pc * cc
    g = total ** (-1.0 / n)
    w = s * c * (ps - pc)
    dw = (cc - ss) * (ps - pc) + (n - 2.0) * (ps * cc + pc * ss)
    r = w / total
    dg = -g * r
    d2g = g * ((n + 1.0) * r * r - dw / total)
    vx, vy = a * (c * pc), b * (s * ps)  # the gradient: (a sgn(c)|c|^(n-1), b sgn(s)|s|^(n-1))
    h = np.sqrt(vx * vx + vy * vy)
    return (a * g * s, -b * g * c, a * (dg * s + g * c), b * (g * s - dg * c),
            a * (d2g * s + 2.0 * dg * c - g * s), b * (2.0 * dg * s + g * c - d2g * c),
            vx / h, vy / h)


@jit
def normal_angle(sh, t):
    """Angle ``nu`` of the outward normal at parameter ``t`` (within ``pi/2`` of ``t``).

    Circle ``t``; ellipse ``arctan2(b sin t, a cos t)``; superellipse the gradient's angle
    ``arctan2(b sgn(s)|s|^(n-1), a sgn(c)|c|^(n-1))`` (``s, c = sin t, cos t``); each
    continued from ``t``.
    """
    kind = sh[0]
    if kind == CIRCLE:
        return t
    if kind == ELLIPSE:
        return _near(np.arctan2(sh[2] * np.sin(t), sh[1] * np.cos(t)), t)
    n = sh[3]
    return _near(np.arctan2(sh[2] * _spow(np.sin(t), n - 1.0),
                            sh[1] * _spow(np.cos(t), n - 1.0)), t)


@jit
def param_of_normal(sh, nu):
    """Parameter of the boundary point whose outward normal has angle ``nu`` (within ``pi/2``
    of ``nu``): the inverse of :func:`normal_angle` (superellipse: ill conditioned near the
    axis points for ``n > 2``, see :class:`grasplib.shapes.Superellipse`)."""
    kind = sh[0]
    if kind == CIRCLE:
        return nu
    if kind == ELLIPSE:
        return _near(np.arctan2(sh[1] * np.sin(nu), sh[2] * np.cos(nu)), nu)
    s, c, m = np.sin(nu), np.cos(nu), 1.0 / (sh[3] - 1.0)
    return _near(np.arctan2(_spow(sh[1] * s, m), _spow(sh[2] * c, m)), nu)


@jit
def param_of_point(sh, px, py, cx, cy):
    """Parameter of the boundary point on the ray from ``C`` through ``P``: circle
    ``arctan2(px - cx, cy - py)``, ovals ``arctan2(b (px - cx), a (cy - py))``."""
    if sh[0] == CIRCLE:
        return np.arctan2(px - cx, cy - py)
    return np.arctan2(sh[2] * (px - cx), sh[1] * (cy - py))


@jit
def support(sh, nu):
    """Support function ``max (P - C) . (sin nu, -cos nu)``: circle ``r`` (for any ``nu``),
    ellipse ``hypot(a sin nu, b cos nu)``, superellipse the dual norm
    ``(|a sin nu|^m + |b cos nu|^m)^(1/m)``, ``m = n / (n - 1)``."""
    kind = sh[0]
    if kind == CIRCLE:
        return sh[1]
    if kind == ELLIPSE:
        return np.hypot(sh[1] * np.sin(nu), sh[2] * np.cos(nu))
    n = sh[3]
    m = n / (n - 1.0)
    return (np.abs(sh[1] * np.sin(nu)) ** m + np.abs(sh[2] * np.cos(nu)) ** m) ** (1.0 / m)


@jit
def support_parts(sh, sin_nu, cos_nu):
    """``(x, y, h)``: the support point ``P* - C`` of normal ``(sin nu, -cos nu)`` and the
    support value ``h``.

    Superellipse (and, with ``n = 2``, the ellipse): with ``A = (a |sin nu|)^(1/(n-1))``,
    ``B = (b |cos nu|)^(1/(n-1))`` and ``S = A^n + B^n = a |sin nu| A + b |cos nu| B``:
    ``P* - C = S^(-1/n) (a A sgn(sin nu), -b B sgn(cos nu))`` and ``h = S^(1 - 1/n)``. The
    circle: ``(r sin nu, -r cos nu, r)``.
    """
    if sh[0] == CIRCLE:
        r = sh[1]
        return r * sin_nu, -r * cos_nu, r
    a, b, n = sh[1], sh[2], sh[3]
    au, bv = a * np.abs(sin_nu), b * np.abs(cos_nu)
    m = 1.0 / (n - 1.0)
    pa, pb = au ** m, bv ** m
    total = pa * au + pb * bv
    g = total ** (-1.0 / n)
    h = total * g
    return np.copysign(a * g * pa, sin_nu), -np.copysign(b * g * pb, cos_nu), h


@jit
def gauge(sh, px, py, cx, cy):
    """Scale about ``C`` that puts ``P`` on the boundary (``< 1`` inside).

    Superellipse: ``(|x/a|^n + |y/b|^n)^(1/n)``, evaluated as ``M (1 + (m/M)^n)^(1/n)`` with
    ``M``, ``m`` the larger and smaller term (no overflow or underflow).
    """
    kind = sh[0]
    if kind == CIRCLE:
        return np.hypot(px - cx, py - cy) / sh[1]
    if kind == ELLIPSE:
        return np.hypot((px - cx) / sh[1], (py - cy) / sh[2])
    n = sh[3]
    u, v = np.abs((px - cx) / sh[1]), np.abs((py - cy) / sh[2])
    hi, lo = _max(u, v), _min(u, v)
    r = lo / hi if hi > 0.0 else 0.0
    return hi * (1.0 + r ** n) ** (1.0 / n)


@jit
def lower_boundary(sh, x):
    """Height of the lower boundary relative to the centre at horizontal offset ``x``
    (``<= 0``; NaN where ``|x|`` exceeds the half-width)."""
    kind = sh[0]
    if kind == CIRCLE:
        r = sh[1]
        return -np.sqrt(r * r - x * x)
    if kind == ELLIPSE:
        u = x / sh[1]
        return -sh[2] * np.sqrt((1.0 - u) * (1.0 + u))
    n = sh[3]
    return -sh[2] * (1.0 - np.abs(x / sh[1]) ** n) ** (1.0 / n)


@jit
def drop_height(sh, px, py, cx):
    """Centre height at which the shape, descending along ``x = cx``, first touches ``P``
    (``-inf`` where it passes beside it; for the ovals NaN where an argument is NaN, for the
    circle ``-inf``)."""
    if sh[0] == CIRCLE:
        r = sh[1]
        dx = cx - px
        y = py + np.sqrt(r * r - dx * dx)
        return y if np.abs(dx) <= r else -_INF
    dx = px - cx
    y = py - lower_boundary(sh, dx)
    out = y if np.abs(dx) <= sh[1] else -_INF
    return _NAN if np.isnan(dx + py + sh[2]) else out


@jit
def half_width(sh):
    """Half the horizontal extent (``r`` or ``a``)."""
    return sh[1]


@jit
def half_height(sh):
    """Half the vertical extent (``r`` or ``b``)."""
    return sh[1] if sh[0] == CIRCLE else sh[2]


@jit
def curvature_radius(sh, t):
    """The ellipse's radius of curvature at ``t``: ``(a^2 cos^2 t + b^2 sin^2 t)^(3/2) /
    (a b)`` (NaN for the other kinds, which have no such method)."""
    if sh[0] != ELLIPSE:
        return _NAN
    a, b = sh[1], sh[2]
    return np.hypot(a * np.cos(t), b * np.sin(t)) ** 3.0 / (a * b)


# -- the generic iterations --------------------------------------------------------------------

@jit
def _residual(mode, sh, p0, p1, p2, p3, p4, t):
    """The function an iteration works on: ``_F_EBERLY`` the ellipse distance's
    ``(n0 / (u + r0 - 1))^2 + (z1 / u)^2 - 1`` (``p0, p1, p2 = n0, r0, z1``), ``_F_RING`` the
    ring residual ``|P(t) - O| - radius`` (``O = (p0, p1)``, ``p2`` the radius, ``C = (p3,
    p4)``), ``_F_DIST2`` the squared distance ``|P(t) - C - (p0, p1)|^2``."""
    if mode == _F_EBERLY:
        w, v = p0 / (t + (p1 - 1.0)), p2 / t
        return w * w + v * v - 1.0
    if mode == _F_RING:
        px, py = point(sh, t, p3, p4)
        return np.hypot(px - p0, py - p1) - p2
    x, y = point(sh, t, 0.0, 0.0)
    ex, ey = x - p0, y - p1
    return ex * ex + ey * ey


@jit
def _ridders(mode, sh, p0, p1, p2, p3, p4, a, b, fa, fb, atol, rtol, iterations):
    """Root of :func:`_residual` between the ends ``a`` and ``b`` (any order; ``fa fb <= 0``).

    Ridders' method: every step evaluates the residual at the midpoint and at an exponential
    interpolation inside the bracket and keeps a sign change, so the bracket at least halves;
    near a simple root the estimates converge quadratically. It stops when two successive
    estimates, or the bracket ends, are within ``atol + rtol (|a| + |b|)``, when the residual
    vanishes, when it meets a NaN, or after ``iterations`` steps. Returns the estimate or
    bracket end with the smallest ``|f|``.
    """
    afa, afb = np.abs(fa), np.abs(fb)
    x_best = a if afa <= afb else b
    f_best = _min(afa, afb)
    x_prev = _NAN
    done = np.isnan(x_best) or f_best == 0.0
    for _ in range(iterations):
        if done:
            break
        m = 0.5 * (a + b)
        fm = _residual(mode, sh, p0, p1, p2, p3, p4, m)
        root = np.sqrt(fm * fm - fa * fb)
        if root > 0.0:
            x = m + (m - a) * _sign(fa - fb) * fm / root
        else:
            x = m + 0.0
        fx = _residual(mode, sh, p0, p1, p2, p3, p4, x)
        if _sign(fm) != _sign(fx):  # the root between m and x
            a, fa, b, fb = m, fm, x, fx
        elif _sign(fa) != _sign(fx):  # between a and x
            b, fb = x, fx
        else:  # between x and b
            a, fa = x, fx
        if np.abs(fx) <= f_best:
            x_best, f_best = x, np.abs(fx)
        tol = atol + rtol * (np.abs(a) + np.abs(b))
        done = (np.abs(x - x_prev) <= tol or np.abs(b - a) <= tol or fx == 0.0
                or np.isnan(x))
        x_prev = x
    afa, afb = np.abs(fa), np.abs(fb)
    ends = a if afa <= afb else b
    return x_best if f_best <= _min(afa, afb) else ends


@jit
def _golden_min(mode, sh, p0, p1, p2, p3, p4, sgn, lo, hi, iterations):
    """A local minimum of ``sgn`` times :func:`_residual` in ``[lo, hi]`` by golden-section
    search (``iterations`` steps). Returns ``(x, f(x))``, the best point found (never worse
    than the first two probes)."""
    x1, x2 = hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo)
    f1 = sgn * _residual(mode, sh, p0, p1, p2, p3, p4, x1)
    f2 = sgn * _residual(mode, sh, p0, p1, p2, p3, p4, x2)
    for _ in range(iterations):
        if f1 <= f2:  # the minimum is in [lo, x2]
            hi = x2
            xn = hi - _INV_PHI * (hi - lo)
            fn = sgn * _residual(mode, sh, p0, p1, p2, p3, p4, xn)
            x1, f1, x2, f2 = xn, fn, x1, f1
        else:
            lo = x1
            xn = lo + _INV_PHI * (hi - lo)
            fn = sgn * _residual(mode, sh, p0, p1, p2, p3, p4, xn)
            x1, f1, x2, f2 = x2, f2, xn, fn
    if f1 <= f2:
        return x1, f1
    return x2, f2


# -- distance ------------------------------------------------------------------------------------

@jit
def _ellipse_distance(a, b, px, py, cx, cy):
    """Signed distance to the ellipse by Eberly's method ("Distance from a point to an
    ellipse", Geometric Tools, 2013): in the quadrant of ``P`` with the major axis first, the
    foot is ``x_i = y_i / (1 + s / e_i^2)`` with ``s`` the root of a decreasing convex function
    in a known bracket (found by Ridders' method, in the variable ``u = 1 + s / e_1^2`` so that
    the small ``u`` of points near the major axis keep their relative precision); points on an
    axis are closed forms."""
    wide = a >= b
    e0, e1 = (a, b) if wide else (b, a)
    dx, dy = np.abs(px - cx), np.abs(py - cy)
    y0, y1 = (dx, dy) if wide else (dy, dx)
    z0, z1 = y0 / e0, y1 / e1
    g = z0 * z0 + z1 * z1 - 1.0
    w = e0 / e1
    r0 = w * w
    n0 = r0 * z0
    if y1 > 0.0:
        if y0 > 0.0:
            sh = (ELLIPSE, a, b, 2.0)
            u_lo = z1
            u_hi = 1.0 if g < 0.0 else np.hypot(n0, z1)
            f_lo = _max(_residual(_F_EBERLY, sh, n0, r0, z1, 0.0, 0.0, u_lo), 0.0)
            f_hi = _min(_residual(_F_EBERLY, sh, n0, r0, z1, 0.0, 0.0, u_hi), 0.0)
            u = _ridders(_F_EBERLY, sh, n0, r0, z1, 0.0, 0.0, u_lo, u_hi, f_lo, f_hi, 0.0,
                         4e-16, _ROOT_IT)
            x0, x1 = r0 * y0 / (u + (r0 - 1.0)), y1 / u
            d = np.hypot(x0 - y0, x1 - y1)
        else:
            d = np.abs(y1 - e1)
    else:
        # on the major axis: the foot leaves the axis inside the evolute
        numer, denom = e0 * y0, e0 * e0 - e1 * e1
        if numer < denom:
            xde = numer / denom
            d = np.hypot(e0 * xde - y0, e1 * np.sqrt(1.0 - xde * xde))
        else:
            d = np.abs(y0 - e0)
    return -d if g < 0.0 else d


@jit
def _nearest_fdf(sh, x0, y0, t):
    """``(f, f', |Q - P|^2, scale)`` of :func:`_nearest_d2` at ``t``: ``f = (Q - P) . Q'``,
    its derivative and the size of the terms of ``f`` (its round-off level)."""
    x, y, dx, dy, ddx, ddy = second_derivs(sh, t)
    ex, ey = x - x0, y - y0
    f = ex * dx + ey * dy
    scale = (np.abs(x) + x0) * np.abs(dx) + (np.abs(y) + y0) * np.abs(dy)
    return f, dx * dx + dy * dy + ex * ddx + ey * ddy, ex * ex + ey * ey, scale


@jit
def _nearest_d2(sh, x0, y0, t0, h):
    """Smallest ``|Q(t) - P|^2`` near ``t0`` (``P = C + (x0, y0)``, ``t`` in ``[t0 - h,
    t0 + h]``, a sampled local minimum): the root of ``f = (Q - P) . Q'`` where it turns from
    negative to positive, by Newton's method (``f' = |Q'|^2 + (Q - P) . Q''``) kept inside the
    sign-change bracket (bisection otherwise), stopped as :func:`tangent_from` is; golden
    section (:data:`GOLDEN_ITERATIONS`) where the interval ends do not bracket a sign change.
    Returns the value there."""
    lo, hi = t0 - h, t0 + h
    f_lo = _nearest_fdf(sh, x0, y0, lo)[0]
    f_hi = _nearest_fdf(sh, x0, y0, hi)[0]
    if not (f_lo <= 0.0 and f_hi >= 0.0):
        return _golden_min(_F_DIST2, sh, x0, y0, 0.0, 0.0, 0.0, 1.0, t0 - h, t0 + h,
                           _GOLDEN_IT)[1]
    t = t0
    for _ in range(TANGENT_ITERATIONS):
        f, df, _d2, scale = _nearest_fdf(sh, x0, y0, t)
        if f < 0.0:
            lo = t
        else:
            hi = t
        tn = t - f / df
        if not (tn >= lo and tn <= hi):
            tn = 0.5 * (lo + hi)
        noise = np.abs(f) <= 4e-16 * scale
        tol = 4e-16 * np.abs(t)
        stop = noise or np.abs(tn - t) <= tol or hi - lo <= tol
        if not noise:
            t = tn
        if stop:
            break
    return _nearest_fdf(sh, x0, y0, t)[2]


@jit
def _distance_table(sh, table):
    """The :func:`_offset` of the samples of :func:`_superellipse_distance` (rows ``k =
    0 ... DISTANCE_SAMPLES + 2`` at ``t = pi/2 + (k - 1) pi / (2 DISTANCE_SAMPLES)``)."""
    h = 0.5 * np.pi / DISTANCE_SAMPLES
    for k in range(DISTANCE_SAMPLES + 3):
        table[k, 0], table[k, 1] = _offset(sh, _HALF_PI + h * (k - 1))


@jit
def _superellipse_distance(sh, px, py, cx, cy, table):
    """Signed distance to the superellipse. By the two mirror symmetries the nearest point is
    in the quadrant of ``P``; that quarter of the boundary is sampled at
    :data:`DISTANCE_SAMPLES` parameters (plus one beyond each axis) and every sampled local
    minimum of ``|Q - P|^2`` is refined within its two sample intervals
    (:func:`_nearest_d2`); the smallest is kept. Outside the shape the quarter has a single
    critical point; inside there may be up to three (near the corners' centres of
    curvature), all refined. ``table`` holds the samples (:func:`_distance_table`)."""
    x0, y0 = np.abs(px - cx), np.abs(py - cy)
    h = 0.5 * np.pi / DISTANCE_SAMPLES
    m = DISTANCE_SAMPLES + 3
    d2 = np.empty(m)
    for k in range(m):
        ex, ey = (0.0 + table[k, 0]) - x0, (0.0 - table[k, 1]) - y0
        d2[k] = ex * ex + ey * ey
    best = _INF
    for k in range(1, m - 1):
        mid = d2[k]
        if mid <= d2[k - 1] and mid <= d2[k + 1]:
            fmin = _nearest_d2(sh, x0, y0, _HALF_PI + h * (k - 1), h)
            best = _min(best, _min(fmin, mid))
    d = np.sqrt(best)
    return -d if gauge(sh, px, py, cx, cy) < 1.0 else d


@jit
def _distance(sh, px, py, cx, cy, table):
    """:func:`distance` with the superellipse's samples in ``table``."""
    kind = sh[0]
    if kind == CIRCLE:
        return np.hypot(px - cx, py - cy) - sh[1]
    if np.isnan(px) or np.isnan(py) or np.isnan(cx) or np.isnan(cy) or _isnan4(sh):
        return _NAN
    if kind == ELLIPSE:
        return _ellipse_distance(sh[1], sh[2], px, py, cx, cy)
    return _superellipse_distance(sh, px, py, cx, cy, table)


@jit
def distance(sh, px, py, cx, cy):
    """Signed Euclidean distance from ``P`` to the boundary (negative inside): the circle's
    closed form, the ellipse's by :func:`_ellipse_distance` (Eberly), the superellipse's by
    :func:`_superellipse_distance` (sampled and refined). NaN for a NaN argument (ovals)."""
    table = np.empty((DISTANCE_SAMPLES + 3, 2))
    if sh[0] == SUPERELLIPSE:
        _distance_table(sh, table)
    return _distance(sh, px, py, cx, cy, table)


# -- lines and rings -----------------------------------------------------------------------------

@jit
def _superellipse_tangent(sh, jx, jy, cx, cy):
    """:func:`tangent_from` for the superellipse.

    Root in the line's normal angle ``q`` of the support condition ``H(q) = h(q) - (J - C) .
    n(q)`` (``h`` the support function, ``n = (sin q, -cos q)``): the line through ``J`` with
    normal ``n`` touches the shape where it vanishes. Its derivative is ``H'(q) = (P*(q) - J)
    . (cos q, sin q)``, the signed distance from ``J`` to the support point ``P*`` along the
    line, so Newton's step is closed form (the support point and value by
    :func:`support_parts`). For ``J`` outside, with ``nu0`` the normal angle at the boundary
    point on the ray from ``C`` through ``J``, ``H(nu0) = (1 - gauge(J)) h(nu0) <= 0`` and
    ``H(nu0 + pi) > 0``, and ``H`` changes sign once in between, at the tangency with the
    shape on the left. Newton starts from the tangent of the ellipse with the same ``a``,
    ``b`` (the midpoint where that is undefined) and keeps the sign-change bracket: a step
    that would leave it is replaced by bisection. It stops when the step is within ``1e-15 +
    4e-16 |q|``, when ``H`` is at its round-off level, or when its bracket is that small
    (:data:`TANGENT_ITERATIONS` at most; about 4 in practice). The parameter is the support
    point's, taken on the ellipse's branch (within ``pi/2`` of the scaled direction ``J ->
    C``), and ``q`` is recomputed from it as the normal angle there.
    """
    a, b = sh[1], sh[2]
    dx, dy = jx - cx, jy - cy
    outside = gauge(sh, jx, jy, cx, cy) >= 1.0
    lo = normal_angle(sh, param_of_point(sh, jx, jy, cx, cy) if outside else _NAN)
    hi = lo + np.pi
    # the ellipse's tangent as the first estimate
    ex, ey = -dx / a, -dy / b
    te = np.arctan2(ey, ex) - np.arcsin(1.0 / np.hypot(ex, ey))
    q = _near(np.arctan2(b * np.sin(te), a * np.cos(te)), lo + 0.5 * np.pi)
    if not (q > lo and q < hi):
        q = 0.5 * (lo + hi)
    if not np.isnan(q):
        for _ in range(TANGENT_ITERATIONS):
            c, sn = np.cos(q), np.sin(q)
            x, y, h = support_parts(sh, sn, c)
            dot = dx * sn - dy * c
            res = h - dot
            slope = (x - dx) * c + (y - dy) * sn
            if res < 0.0:
                lo = q
            else:
                hi = q
            qn = q - res / slope
            if not (qn >= lo and qn <= hi):
                qn = 0.5 * (lo + hi)
            tol = 1e-15 + 4e-16 * np.abs(q)
            noise = np.abs(res) <= 4e-16 * (h + np.abs(dx * sn) + np.abs(dy * c))
            stop = noise or np.abs(qn - q) <= tol or hi - lo <= tol
            if not noise:
                q = qn
            if stop:
                break
    ref = np.arctan2(-dy / b, -dx / a)
    t = _near(param_of_normal(sh, q), ref) if outside else _NAN
    px, py = point(sh, t, cx, cy)
    s = np.hypot(px - jx, py - jy)
    return normal_angle(sh, t), s, t


@jit
def tangent_from(sh, jx, jy, cx, cy):
    """The line from ``J`` tangent to the shape with the shape on its left.

    Returns ``(q, s, t)``: the line's direction angle (counter-clockwise from ``+x``), the
    distance from ``J`` to the point of tangency and that point's parameter; NaN where ``J``
    is inside. The circle's closed form; the ellipse's is the circle's in the frame scaled by
    ``1/a``, ``1/b`` (the tangency parameter is the scaled line's angle, the line's angle the
    normal angle there, the distance ``sqrt(d'^2 - 1) hypot(a cos t, b sin t)`` with ``d'``
    the scaled ``|J - C|``); the superellipse's by :func:`_superellipse_tangent`.
    """
    kind = sh[0]
    if kind == CIRCLE:
        r = sh[1]
        dx, dy = cx - jx, cy - jy
        dist = np.hypot(dx, dy)
        q = np.arctan2(dy, dx) - np.arcsin(r / dist)
        s = np.sqrt(dist * dist - r * r)
        return q, s, q  # the tangent point's contact angle is the line's angle
    if kind == ELLIPSE:
        a, b = sh[1], sh[2]
        dx, dy = (cx - jx) / a, (cy - jy) / b
        dist = np.hypot(dx, dy)
        t = np.arctan2(dy, dx) - np.arcsin(1.0 / dist)
        s = np.sqrt(dist * dist - 1.0) * np.hypot(a * np.cos(t), b * np.sin(t))
        return normal_angle(sh, t), s, t
    return _superellipse_tangent(sh, jx, jy, cx, cy)


@jit
def _ring_psi(sh, ox, oy, radius, cx, cy, base, lo, hi, flo, fhi):
    """The crossing in ``[lo, hi]`` (Ridders), as its angle about ``O`` from ``base``."""
    t = _ridders(_F_RING, sh, ox, oy, radius, cx, cy, lo, hi, flo, fhi, 1e-15, 4e-16,
                 _ROOT_IT)
    qx, qy = point(sh, t, cx, cy)
    return _wrap(np.arctan2(qy - oy, qx - ox) - base)


@jit
def _ring_table(sh, table):
    """The :func:`_offset` of the samples of :func:`_oval_ring_angle` (row ``k`` at ``t =
    -pi + 2 pi k / RING_SAMPLES``)."""
    h = _TWO_PI / RING_SAMPLES
    for k in range(RING_SAMPLES):
        table[k, 0], table[k, 1] = _offset(sh, -np.pi + h * k)


@jit
def _oval_ring_angle(sh, ox, oy, radius, cx, cy, branch, table):
    """:func:`ring_angle` of the ellipse and the superellipse.

    The crossings are found by sampling ``|P(t) - O| - radius`` at :data:`RING_SAMPLES`
    parameters, refining every sign change (Ridders) and every sampled near-zero minimum or
    maximum (golden section, :data:`RING_GOLDEN_ITERATIONS` steps, for two crossings closer
    than the sample spacing), so up to four crossings are found. ``branch = +1`` returns the
    most counter-clockwise crossing as seen from ``O``, ``-1`` the most clockwise one, angles
    measured from the direction ``O -> C`` in ``[-pi, pi)``; where the ring crosses the
    boundary twice (always for the circle) these are the crossing counter-clockwise of the
    other, and the other, as for the circle. For a ring about an ``O`` outside the shape they
    are the points a radius turning clockwise (``+1``) or counter-clockwise (``-1``) about
    ``O`` meets first. Returns ``arctan2(cy - oy, cx - ox) + psi``, in ``(-2 pi, 2 pi)`` like
    the circle's; NaN where the ring misses the boundary. ``table`` holds the samples
    (:func:`_ring_table`).
    """
    base = np.arctan2(cy - oy, cx - ox)
    h = _TWO_PI / RING_SAMPLES
    fk = np.empty(RING_SAMPLES)
    for k in range(RING_SAMPLES):
        fk[k] = np.hypot((cx + table[k, 0]) - ox, (cy - table[k, 1]) - oy) - radius
    hi_psi, lo_psi = -_INF, _INF
    # sign changes between neighbouring samples
    for k in range(RING_SAMPLES):
        f0, f1 = fk[k], fk[(k + 1) % RING_SAMPLES]
        if (f0 > 0.0) != (f1 > 0.0):
            tk = -np.pi + h * k
            psi = _ring_psi(sh, ox, oy, radius, cx, cy, base, tk, tk + h, f0, f1)
            hi_psi, lo_psi = _max(hi_psi, psi), _min(lo_psi, psi)
    # a sampled minimum above zero (maximum below) that may hide two crossings
    for sgn in (1.0, -1.0):
        for k in range(RING_SAMPLES):
            f0 = fk[k]
            fp, fn = fk[(k - 1) % RING_SAMPLES], fk[(k + 1) % RING_SAMPLES]
            g = sgn * f0
            spread = np.abs(fp - f0) + np.abs(fn - f0)
            if g > 0.0 and g <= sgn * fp and g <= sgn * fn and g <= spread:
                tk = -np.pi + h * k
                tm, gm = _golden_min(_F_RING, sh, ox, oy, radius, cx, cy, sgn, tk - h, tk + h,
                                     _RING_GOLDEN_IT)
                if gm <= 0.0:
                    fm = sgn * gm
                    psi = _ring_psi(sh, ox, oy, radius, cx, cy, base, tk - h, tm, fp, fm)
                    hi_psi, lo_psi = _max(hi_psi, psi), _min(lo_psi, psi)
                    psi = _ring_psi(sh, ox, oy, radius, cx, cy, base, tm, tk + h, fm, fn)
                    hi_psi, lo_psi = _max(hi_psi, psi), _min(lo_psi, psi)
    psi = hi_psi if branch > 0 else lo_psi
    return base + psi if np.isfinite(psi) else _NAN


@jit
def _ring_angle(sh, ox, oy, radius, cx, cy, branch, table):
    """:func:`ring_angle` with the ovals' samples in ``table``."""
    if sh[0] == CIRCLE:
        r = sh[1]
        dx, dy = cx - ox, cy - oy
        rc = np.hypot(dx, dy)
        m = (rc * rc + radius * radius - r * r) / (2.0 * radius * rc)
        return np.arctan2(dy, dx) + branch * np.arccos(m)
    if (np.isnan(ox) or np.isnan(oy) or np.isnan(radius) or np.isnan(cx) or np.isnan(cy)
            or np.isnan(branch) or _isnan4(sh)):
        return _NAN
    return _oval_ring_angle(sh, ox, oy, radius, cx, cy, branch, table)


@jit
def ring_angle(sh, ox, oy, radius, cx, cy, branch):
    """Boundary points at distance ``radius`` from ``O``, as their angle about ``O``
    (counter-clockwise from ``+x``): ``branch = +1`` the one counter-clockwise of the
    direction from ``O`` to ``C``, ``-1`` the other; NaN where the ring misses the boundary.
    The circle's closed form; the ovals' by :func:`_oval_ring_angle`."""
    table = np.empty((RING_SAMPLES, 2))
    if sh[0] != CIRCLE:
        _ring_table(sh, table)
    return _ring_angle(sh, ox, oy, radius, cx, cy, branch, table)


# -- loops over batches (grasplib.shapes' array methods) ----------------------------------------
# ``Z`` is a 2-D array whose columns are the elements: rows 0-3 the shape (kind, a, b, n),
# the next rows the arguments in the order of the scalar function; the result has one row per
# output.

@jit
def map_point(Z):
    """:func:`point` over the columns of ``Z`` (rows: shape, t, cx, cy)."""
    out = np.empty((2, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i], out[1, i] = point((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i], Z[5, i],
                                     Z[6, i])
    return out


@jit
def map_tangent(Z):
    """:func:`tangent` over the columns of ``Z`` (rows: shape, t)."""
    out = np.empty((2, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i], out[1, i] = tangent((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i])
    return out


@jit
def map_second_derivs(Z):
    """:func:`second_derivs` over the columns of ``Z`` (rows: shape, t)."""
    out = np.empty((6, Z.shape[1]))
    for i in range(Z.shape[1]):
        (out[0, i], out[1, i], out[2, i], out[3, i], out[4, i],
         out[5, i]) = second_derivs((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i])
    return out


@jit
def map_normal_angle(Z):
    """:func:`normal_angle` over the columns of ``Z`` (rows: shape, t)."""
    out = np.empty((1, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i] = normal_angle((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i])
    return out


@jit
def map_param_of_normal(Z):
    """:func:`param_of_normal` over the columns of ``Z`` (rows: shape, nu)."""
    out = np.empty((1, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i] = param_of_normal((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i])
    return out


@jit
def map_param_of_point(Z):
    """:func:`param_of_point` over the columns of ``Z`` (rows: shape, px, py, cx, cy)."""
    out = np.empty((1, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i] = param_of_point((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i], Z[5, i],
                                   Z[6, i], Z[7, i])
    return out


@jit
def map_support(Z):
    """:func:`support` over the columns of ``Z`` (rows: shape, nu)."""
    out = np.empty((1, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i] = support((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i])
    return out


@jit
def map_gauge(Z):
    """:func:`gauge` over the columns of ``Z`` (rows: shape, px, py, cx, cy)."""
    out = np.empty((1, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i] = gauge((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i], Z[5, i], Z[6, i],
                          Z[7, i])
    return out


@jit
def _same(sh, last):
    """Whether two shape tuples are equal (a NaN never is)."""
    return sh[0] == last[0] and sh[1] == last[1] and sh[2] == last[2] and sh[3] == last[3]


@jit
def map_distance(Z):
    """:func:`distance` over the columns of ``Z`` (rows: shape, px, py, cx, cy); the samples
    of a superellipse are computed once for a run of columns with the same shape."""
    out = np.empty((1, Z.shape[1]))
    table = np.empty((DISTANCE_SAMPLES + 3, 2))
    last = (_NAN, _NAN, _NAN, _NAN)
    for i in range(Z.shape[1]):
        sh = (Z[0, i], Z[1, i], Z[2, i], Z[3, i])
        if sh[0] == SUPERELLIPSE and not _same(sh, last):
            _distance_table(sh, table)
            last = sh
        out[0, i] = _distance(sh, Z[4, i], Z[5, i], Z[6, i], Z[7, i], table)
    return out


@jit
def map_lower_boundary(Z):
    """:func:`lower_boundary` over the columns of ``Z`` (rows: shape, x)."""
    out = np.empty((1, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i] = lower_boundary((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i])
    return out


@jit
def map_drop_height(Z):
    """:func:`drop_height` over the columns of ``Z`` (rows: shape, px, py, cx)."""
    out = np.empty((1, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i] = drop_height((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i], Z[5, i],
                                Z[6, i])
    return out


@jit
def map_curvature_radius(Z):
    """:func:`curvature_radius` over the columns of ``Z`` (rows: shape, t)."""
    out = np.empty((1, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i] = curvature_radius((Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i])
    return out


@jit
def map_tangent_from(Z):
    """:func:`tangent_from` over the columns of ``Z`` (rows: shape, jx, jy, cx, cy)."""
    out = np.empty((3, Z.shape[1]))
    for i in range(Z.shape[1]):
        out[0, i], out[1, i], out[2, i] = tangent_from(
            (Z[0, i], Z[1, i], Z[2, i], Z[3, i]), Z[4, i], Z[5, i], Z[6, i], Z[7, i])
    return out


@jit
def map_ring_angle(Z):
    """:func:`ring_angle` over the columns of ``Z`` (rows: shape, ox, oy, radius, cx, cy,
    branch); the samples of an oval are computed once for a run of columns with the same
    shape."""
    out = np.empty((1, Z.shape[1]))
    table = np.empty((RING_SAMPLES, 2))
    last = (_NAN, _NAN, _NAN, _NAN)
    for i in range(Z.shape[1]):
        sh = (Z[0, i], Z[1, i], Z[2, i], Z[3, i])
        if sh[0] != CIRCLE and not _same(sh, last):
            _ring_table(sh, table)
            last = sh
        out[0, i] = _ring_angle(sh, Z[4, i], Z[5, i], Z[6, i], Z[7, i], Z[8, i], Z[9, i], table)
    return out


# -- shapes as columns ------------------------------------------------------------------------

def shape_tuple_columns(shape, size):
    """The ``(4, size)`` float array of ``(kind, a, b, n)`` columns of ``shape``.

    ``shape`` is a radius (a float or an array: a circle) or a shape that gives its own tuple,
    ``shape.shape_tuple()`` (the compiled shapes of :mod:`grasplib.shapes`: scalar parameters
    or arrays of ``size`` elements, broadcast); this module does not import them. Column ``i``
    is the ``sh`` of element ``i`` for the functions of this module.
    """
    own = getattr(shape, "shape_tuple", None)
    if own is not None:
        parts = own()
    else:
        try:
            r = np.asarray(shape, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"no compiled primitives for {type(shape).__name__}") from None
        parts = (CIRCLE, r, r, 2.0)
    out = np.empty((4, size))
    for i, v in enumerate(parts):
        v = np.asarray(v, dtype=float)
        out[i] = np.broadcast_to(v.ravel() if v.ndim else v, (size,))
    return out
