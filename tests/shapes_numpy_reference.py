"""Frozen copy of the numpy implementation of the object primitives and the first contact.

The reference of ``tests/test_engine_objects.py``: ``grasplib/shapes.py`` and
``grasplib.geometry.first_contact`` (with the helpers it uses) as they were before their
primitives were moved into the compiled ``grasplib.engine.objects`` and
``grasplib.engine.approach`` (git ae77a5f), verbatim except for the imports. Nothing here
imports the engine: this stays the numpy implementation the compiled one is checked against.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasplib._checks import broadcast_named, check_array_range, check_real_array
from grasplib.codes import ContactKind

__all__ = ["Shape", "Circle", "Ellipse", "Superellipse", "as_shape", "ShapeFamily", "FAMILIES"]


class Shape:
    """Interface of a convex, mirror-symmetric object (see the module docstring).

    Subclasses are frozen dataclasses whose fields are the shape's size parameters (floats
    or arrays). Arguments ``cx, cy`` are the centre; points ``(px, py)``, ``(jx, jy)`` and
    ``(ox, oy)`` are in the same (absolute) frame.
    """

    # -- bookkeeping ---------------------------------------------------------------------
    def take(self, idx) -> Shape:
        """The shapes of the sub-batch ``idx`` (integer indices or a boolean mask); scalar
        parameters are kept as they are."""
        return type(self).unchecked(**{k: (v[idx] if np.ndim(v) else v)
                                       for k, v in self._params()})

    def scaled(self, factor) -> Shape:
        """The same shape with every length multiplied by ``factor`` (broadcast)."""
        raise NotImplementedError

    def broadcast(self, shape) -> Shape:
        """The shape with every parameter broadcast to the array shape ``shape`` and
        flattened (a batch)."""
        return type(self).unchecked(**{k: np.broadcast_to(np.asarray(v, dtype=float), shape)
                                       .ravel().copy() for k, v in self._params()})

    def _params(self):
        return ((k, getattr(self, k)) for k in self.__dataclass_fields__)

    @classmethod
    def unchecked(cls, **params) -> Shape:
        """A shape built without validating its parameters (the engine's working copies,
        which may hold placeholders for grasps that never touch the object)."""
        obj = object.__new__(cls)
        for k, v in params.items():
            object.__setattr__(obj, k, v)
        return obj

    @property
    def half_width(self):
        """Half the horizontal extent (the support in the direction ``+x``)."""
        raise NotImplementedError

    @property
    def half_height(self):
        """Half the vertical extent."""
        raise NotImplementedError

    # -- the boundary --------------------------------------------------------------------
    def point(self, t, cx=0.0, cy=0.0):
        """Boundary point ``(px, py)`` of parameter ``t``."""
        raise NotImplementedError

    def tangent(self, t):
        """Derivative ``(d px / dt, d py / dt)`` of :meth:`point`."""
        raise NotImplementedError

    def normal_angle(self, t):
        """Angle ``nu`` of the outward normal at parameter ``t``."""
        raise NotImplementedError

    def param_of_normal(self, nu):
        """Parameter of the boundary point whose outward normal has angle ``nu`` (the
        support point in that direction)."""
        raise NotImplementedError

    def param_of_point(self, px, py, cx=0.0, cy=0.0):
        """Parameter of the boundary point on the ray from ``C`` through ``P`` (so that a
        point on the boundary gets its own parameter)."""
        raise NotImplementedError

    def support(self, nu):
        """Support function: ``max (P - C) . (sin nu, -cos nu)`` over the shape."""
        raise NotImplementedError

    def gauge(self, px, py, cx=0.0, cy=0.0):
        """Scale about ``C`` that puts ``P`` on the boundary: ``< 1`` inside, ``1`` on the
        boundary, ``> 1`` outside (dimensionless)."""
        raise NotImplementedError

    def distance(self, px, py, cx=0.0, cy=0.0):
        """Signed Euclidean distance from ``P`` to the boundary (negative inside)."""
        raise NotImplementedError

    def lower_boundary(self, x):
        """Height of the lower boundary relative to the centre at horizontal offset ``x``
        (``<= 0``; NaN where ``|x| > half_width``)."""
        raise NotImplementedError

    # -- lines and rings -----------------------------------------------------------------
    def tangent_from(self, jx, jy, cx, cy):
        """The line from ``J`` tangent to the shape with the shape on its left.

        Returns ``(q, s, t)``: the direction angle of the line (counter-clockwise from
        ``+x``), the distance from ``J`` to the point of tangency and that point's
        parameter. NaN where ``J`` is inside the shape.
        """
        raise NotImplementedError

    def ring_angle(self, ox, oy, radius, cx, cy, branch):
        """Boundary points at distance ``radius`` from ``O``, as their angle about ``O``
        (counter-clockwise from ``+x``): ``branch = +1`` the one counter-clockwise of the
        direction from ``O`` to ``C``, ``-1`` the other. NaN where the ring misses the
        boundary."""
        raise NotImplementedError

    def drop_height(self, px, py, cx):
        """Centre height at which the shape, descending along ``x = cx``, first touches the
        point ``P`` (``-inf`` where it passes beside it)."""
        dx = px - cx
        y = py - self.lower_boundary(dx)
        return np.where(np.abs(dx) <= self.half_width, y, -np.inf)


def _positive_array(name, value):
    a = check_real_array(name, value)
    if np.any(~(a > 0.0)) or np.any(~np.isfinite(a)):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return a if a.ndim else float(a)


@dataclass(frozen=True)
class Circle(Shape):
    """The paper's object: a circle of radius ``r``. Its parameter is the contact angle,
    ``P = C + r (sin t, -cos t)``, and every primitive is a closed form (the formulas the
    contact cases used before shapes existed, operation for operation)."""

    r: float | np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "r", _positive_array("r (object radius)", self.r))

    def take(self, idx) -> Circle:  # the engine's hot path: no dict of parameters
        obj = object.__new__(type(self))
        object.__setattr__(obj, "r", self.r[idx] if np.ndim(self.r) else self.r)
        return obj

    def scaled(self, factor) -> Circle:
        return type(self).unchecked(r=self.r * np.asarray(factor, dtype=float))

    @property
    def area(self):
        """Area ``pi r^2`` (length squared)."""
        return np.pi * self.r ** 2

    @property
    def half_width(self):
        return self.r

    @property
    def half_height(self):
        return self.r

    def point(self, t, cx=0.0, cy=0.0):
        return cx + self.r * np.sin(t), cy - self.r * np.cos(t)

    def tangent(self, t):
        return self.r * np.cos(t), self.r * np.sin(t)

    def normal_angle(self, t):
        return np.asarray(t, dtype=float)

    def param_of_normal(self, nu):
        return np.asarray(nu, dtype=float)

    def param_of_point(self, px, py, cx=0.0, cy=0.0):
        return np.arctan2(px - cx, cy - py)

    def support(self, nu):
        return np.broadcast_to(self.r, np.shape(nu)) if np.ndim(nu) else self.r

    def gauge(self, px, py, cx=0.0, cy=0.0):
        return np.hypot(px - cx, py - cy) / self.r

    def distance(self, px, py, cx=0.0, cy=0.0):
        return np.hypot(px - cx, py - cy) - self.r

    def lower_boundary(self, x):
        with np.errstate(invalid="ignore"):
            return -np.sqrt(self.r * self.r - x * x)

    def drop_height(self, px, py, cx):
        dx = cx - px
        with np.errstate(invalid="ignore"):
            y = py + np.sqrt(self.r * self.r - dx * dx)
        return np.where(np.abs(dx) <= self.r, y, -np.inf)

    def tangent_from(self, jx, jy, cx, cy):
        dx, dy = cx - jx, cy - jy
        dist = np.hypot(dx, dy)
        with np.errstate(invalid="ignore"):
            q = np.arctan2(dy, dx) - np.arcsin(self.r / dist)
            s = np.sqrt(dist * dist - self.r * self.r)
        return q, s, q  # the tangent point's contact angle is the line's angle

    def ring_angle(self, ox, oy, radius, cx, cy, branch):
        dx, dy = cx - ox, cy - oy
        rc = np.hypot(dx, dy)
        m = (rc * rc + radius * radius - self.r * self.r) / (2.0 * radius * rc)
        with np.errstate(invalid="ignore"):
            return np.arctan2(dy, dx) + branch * np.arccos(m)


# -- helpers of the non-circular shapes -------------------------------------------------------
_TWO_PI = 2.0 * np.pi
_INV_PHI = 0.5 * (np.sqrt(5.0) - 1.0)

#: Limits of the shape parameters (anything outside is refused with a message).
ASPECT_RANGE = (0.2, 5.0)   # b / a
EXPONENT_RANGE = (2.0, 10.0)  # superellipse exponent n

#: Maximum iterations of the bracketed root finder (Ridders; each at least halves the bracket
#: and converges quadratically near a simple root, so a few are used in practice).
ROOT_ITERATIONS = 60
#: Samples of the whole boundary searched for the ring crossings (:meth:`ring_angle`).
RING_SAMPLES = 64
#: Samples of a quarter of the boundary searched for the nearest point (superellipse).
DISTANCE_SAMPLES = 32
#: Golden-section steps refining a sampled minimum (each shrinks the bracket by 0.618).
GOLDEN_ITERATIONS = 70


def _near(angle, ref):
    """``angle`` plus the multiple of ``2 pi`` that brings it nearest to ``ref``."""
    return angle + _TWO_PI * np.round((ref - angle) / _TWO_PI)


def _wrap(angle):
    """``angle`` reduced to ``[-pi, pi)``."""
    return (angle + np.pi) % _TWO_PI - np.pi


def _ridders(f, a, b, fa, fb, atol=0.0, rtol=4e-16, iterations=ROOT_ITERATIONS):
    """Root of ``f`` between the ends ``a`` and ``b`` (any order; ``fa * fb <= 0``).

    Vectorised Ridders' method: every step evaluates ``f`` at the midpoint and at an
    exponential interpolation inside the bracket and keeps a sign change, so the bracket at
    least halves; near a simple root the estimates converge quadratically. An element stops
    (and is frozen) when two successive estimates, or its bracket ends, are within
    ``atol + rtol (|a| + |b|)``, when ``f`` vanishes, or when it holds NaN; the loop stops
    when every element has. Returns the estimate or bracket end with the smallest ``|f|``.
    """
    with np.errstate(all="ignore"):
        x_best, f_best = np.where(np.abs(fa) <= np.abs(fb), a, b), np.minimum(np.abs(fa),
                                                                              np.abs(fb))
        x_prev = np.full(np.shape(x_best), np.nan)
        done = np.isnan(x_best) | (f_best == 0.0)
        for _ in range(iterations):
            if np.all(done):
                break
            m = 0.5 * (a + b)
            fm = f(m)
            root = np.sqrt(fm * fm - fa * fb)
            x = m + np.where(root > 0.0, (m - a) * np.sign(fa - fb) * fm / root, 0.0)
            fx = f(x)
            between = np.sign(fm) != np.sign(fx)          # root between m and x
            low = ~between & (np.sign(fa) != np.sign(fx))  # between a and x, else x and b
            na, nfa = np.where(between, m, np.where(low, a, x)), np.where(
                between, fm, np.where(low, fa, fx))
            nb, nfb = np.where(between | low, x, b), np.where(between | low, fx, fb)
            keep = done
            a, fa = np.where(keep, a, na), np.where(keep, fa, nfa)
            b, fb = np.where(keep, b, nb), np.where(keep, fb, nfb)
            better = ~keep & (np.abs(fx) <= f_best)
            x_best, f_best = np.where(better, x, x_best), np.where(better, np.abs(fx), f_best)
            tol = atol + rtol * (np.abs(a) + np.abs(b))
            done = (keep | (np.abs(x - x_prev) <= tol) | (np.abs(b - a) <= tol) | (fx == 0.0)
                    | np.isnan(x))
            x_prev = np.where(keep, x_prev, x)
        ends = np.where(np.abs(fa) <= np.abs(fb), a, b)
        return np.where(f_best <= np.minimum(np.abs(fa), np.abs(fb)), x_best, ends)


def _golden_min(f, lo, hi, iterations=GOLDEN_ITERATIONS):
    """A local minimum of ``f`` in ``[lo, hi]`` by vectorised golden-section search.

    Returns ``(x, f(x))``, the best point found (never worse than the first two probes).
    """
    with np.errstate(all="ignore"):
        x1, x2 = hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo)
        f1, f2 = f(x1), f(x2)
        for _ in range(iterations):
            left = f1 <= f2  # the minimum is in [lo, x2]
            lo, hi = np.where(left, lo, x1), np.where(left, x2, hi)
            xn = np.where(left, hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo))
            fn = f(xn)
            x1, f1, x2, f2 = (np.where(left, xn, x2), np.where(left, fn, f2),
                              np.where(left, x1, xn), np.where(left, f1, fn))
        best = f1 <= f2
        return np.where(best, x1, x2), np.where(best, f1, f2)


def _param_array(name, value):
    """A size parameter: finite and > 0 (``TypeError`` for non-numbers)."""
    return _positive_array(name, value)


def _check_aspect(a, b):
    """``ValueError`` unless ``b / a`` is in :data:`ASPECT_RANGE` (and ``a``, ``b`` broadcast)."""
    aa, bb = broadcast_named(**{"a (half-width)": a, "b (half-height)": b})
    lo, hi = ASPECT_RANGE
    ratio = bb / aa
    bad = ~((ratio >= lo * (1.0 - 1e-12)) & (ratio <= hi * (1.0 + 1e-12)))
    if np.any(bad):
        k = int(np.argmax(bad.ravel()))
        raise ValueError(f"aspect b/a (half-height / half-width) must be in [{lo:g}, {hi:g}], "
                         f"got {float(ratio.ravel()[k])!r} (a = {float(aa.ravel()[k])!r}, "
                         f"b = {float(bb.ravel()[k])!r})")


def _scalar_or_array(a):
    return a if a.ndim else float(a)


def _superellipse_k(n):
    """``Gamma(1 + 1/n)^2 / Gamma(1 + 2/n)``: the area of ``|x|^n + |y|^n <= 1`` over 4."""
    from scipy.special import gamma

    return gamma(1.0 + 1.0 / n) ** 2 / gamma(1.0 + 2.0 / n)


class _Oval(Shape):
    """What the ellipse and the superellipse share: half-axes ``a`` (horizontal) and ``b``
    (vertical), the scaled polar parameter and the sampled ring search."""

    a: float | np.ndarray
    b: float | np.ndarray

    @property
    def half_width(self):
        """The horizontal half-axis ``a``."""
        return self.a

    @property
    def half_height(self):
        """The vertical half-axis ``b``."""
        return self.b

    def param_of_point(self, px, py, cx=0.0, cy=0.0):
        """``arctan2((px - cx) / a, -(py - cy) / b)`` (both arguments multiplied by ``a b``)."""
        return np.arctan2(self.b * (px - cx), self.a * (cy - py))

    def drop_height(self, px, py, cx):
        """As :meth:`Shape.drop_height`, and NaN where an argument is NaN."""
        dx = px - cx
        y = py - self.lower_boundary(dx)
        out = np.where(np.abs(dx) <= self.half_width, y, -np.inf)
        return np.where(np.isnan(dx + py + self.b), np.nan, out)

    # -- batch plumbing ------------------------------------------------------------------
    def _flatten(self, *args):
        """``(shape, flat_shape, flat_args)``: every argument and parameter broadcast to one
        array shape and flattened (the iterative methods work on flat batches)."""
        arrays = [np.asarray(x, dtype=float) for x in args]
        shp = np.broadcast_shapes(*(x.shape for x in arrays),
                                  *(np.shape(v) for _, v in self._params()))
        flat = [np.broadcast_to(x, shp).ravel() for x in arrays]
        return shp, self.broadcast(shp), flat

    def _column(self):
        """The (flat) batch with its parameters as columns, to broadcast against samples."""
        return type(self)(**{k: np.asarray(v)[:, None] for k, v in self._params()})

    @staticmethod
    def _unflatten(out, shp):
        out = out.reshape(shp)
        return out[()] if out.ndim == 0 else out

    def _sample_points(self, tk, cx=0.0, cy=0.0):
        """Boundary points of the (flat) batch at the sample parameters ``tk`` (a row), as
        arrays of shape ``(batch, samples)``; ``cx``, ``cy`` are scalars or per-element."""
        return self._column().point(tk[None, :], np.asarray(cx)[..., None],
                                    np.asarray(cy)[..., None])

    def _nan_in(self, *flat):
        bad = np.zeros(flat[0].shape, dtype=bool)
        for x in (*flat, *(v for _, v in self._params())):
            bad |= np.isnan(x)
        return bad

    # -- the ring ------------------------------------------------------------------------
    def ring_angle(self, ox, oy, radius, cx, cy, branch):
        """Boundary points at distance ``radius`` from ``O``, as their angle about ``O``.

        The crossings are found by sampling ``|P(t) - O| - radius`` at
        :data:`RING_SAMPLES` parameters, refining every sign change (Ridders) and every
        sampled near-zero minimum or maximum (golden section, for two crossings closer than
        the sample spacing), so up to four crossings are found. ``branch = +1`` returns the
        most counter-clockwise crossing as seen from ``O``, ``-1`` the most clockwise one,
        angles measured from the direction ``O -> C`` in ``[-pi, pi)``; where the ring
        crosses the boundary twice (always for the circle) these are the crossing
        counter-clockwise of the other, and the other, as in :meth:`Circle.ring_angle`. For
        a ring about an ``O`` outside the shape they are the points a radius turning
        clockwise (``+1``) or counter-clockwise (``-1``) about ``O`` meets first. Returns
        ``arctan2(cy - oy, cx - ox) + psi``, so the values are in ``(-2 pi, 2 pi)`` like the
        circle's. NaN where the ring misses the boundary.
        """
        shp, fs, (ox, oy, rr, cx, cy, br) = self._flatten(ox, oy, radius, cx, cy, branch)
        base = np.arctan2(cy - oy, cx - ox)
        h = _TWO_PI / RING_SAMPLES
        tk = -np.pi + h * np.arange(RING_SAMPLES)

        def residual(idx):
            sub, x0, y0, r0, xc, yc = fs.take(idx), ox[idx], oy[idx], rr[idx], cx[idx], cy[idx]

            def f(t):
                px, py = sub.point(t, xc, yc)
                return np.hypot(px - x0, py - y0) - r0
            return f

        with np.errstate(all="ignore"):
            px, py = fs._sample_points(tk, cx, cy)
            fk = np.hypot(px - ox[:, None], py - oy[:, None]) - rr[:, None]
            f_next, f_prev = np.roll(fk, -1, axis=1), np.roll(fk, 1, axis=1)
            # sign changes between neighbouring samples
            ie, ke = np.nonzero((fk > 0.0) != (f_next > 0.0))
            los, his, flos, fhis, elems = ([tk[ke]], [tk[ke] + h], [fk[ie, ke]],
                                           [f_next[ie, ke]], [ie])
            # a sampled minimum above zero (maximum below) that may hide two crossings
            spread = np.abs(f_prev - fk) + np.abs(f_next - fk)
            for sgn in (1.0, -1.0):
                g = sgn * fk
                dip = ((g > 0.0) & (g <= sgn * f_prev) & (g <= sgn * f_next) & (g <= spread))
                i, k = np.nonzero(dip)
                if i.size == 0:
                    continue
                f = residual(i)
                tm, gm = _golden_min(lambda t, f=f, sgn=sgn: sgn * f(t), tk[k] - h, tk[k] + h,
                                     iterations=40)
                cut = gm <= 0.0
                i, k, tm, fm = i[cut], k[cut], tm[cut], sgn * gm[cut]
                los += [tk[k] - h, tm]
                his += [tm, tk[k] + h]
                flos += [f_prev[i, k], fm]
                fhis += [fm, f_next[i, k]]
                elems += [i, i]
            elem = np.concatenate(elems)
            lo, hi = np.concatenate(los), np.concatenate(his)
            t = _ridders(residual(elem), lo, hi, np.concatenate(flos), np.concatenate(fhis),
                         atol=1e-15)
            qx, qy = fs.take(elem).point(t, cx[elem], cy[elem])
            psi = _wrap(np.arctan2(qy - oy[elem], qx - ox[elem]) - base[elem])
            hi_psi = np.full(base.shape, -np.inf)
            lo_psi = np.full(base.shape, np.inf)
            np.maximum.at(hi_psi, elem, psi)
            np.minimum.at(lo_psi, elem, psi)
            psi = np.where(br > 0, hi_psi, lo_psi)
            out = np.where(np.isfinite(psi), base + psi, np.nan)
        out = np.where(fs._nan_in(ox, oy, rr, cx, cy, br), np.nan, out)
        return self._unflatten(out, shp)


@dataclass(frozen=True)
class Ellipse(_Oval):
    """An ellipse with horizontal half-axis ``a`` and vertical half-axis ``b``.

    Parameters
    ----------
    a, b : float or array
        Half-width and half-height (lengths, finite, ``> 0``) with aspect ``b / a`` in
        ``[0.2, 5]``. Arrays (broadcasting with each other) give one ellipse per grasp.

    Notes
    -----
    The parameter is the eccentric anomaly measured from the lowest point,
    ``P = C + (a sin t, -b cos t)``: the polar angle of ``P - C`` after scaling ``x`` by
    ``1/a`` and ``y`` by ``1/b``, which maps the ellipse on the unit circle (where ``t`` is
    the circle's contact angle). The outward normal has angle
    ``nu = arctan2(b sin t, a cos t)``, its inverse is ``t = arctan2(a sin nu, b cos nu)``
    (each continued from its argument, see the module docstring) and the support is
    ``sqrt(a^2 sin^2 nu + b^2 cos^2 nu)``. The tangent from a point is the circle's after
    the scaling (tangency and the side of a line are affine invariants); the ring crossings
    are searched for numerically (:meth:`_Oval.ring_angle`) and the distance is Eberly's
    (robust root of a monotone function of one variable, here by Ridders' method).
    ``Ellipse(r, r)`` is :class:`Circle` ``(r)`` to round-off.
    """

    a: float | np.ndarray
    b: float | np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _param_array("a (half-width)", self.a))
        object.__setattr__(self, "b", _param_array("b (half-height)", self.b))
        _check_aspect(self.a, self.b)

    @classmethod
    def with_area(cls, area, aspect) -> Ellipse:
        """The ellipse of area ``area`` (length squared) and aspect ``b / a``."""
        area = _positive_array("area", area)
        aspect = _scalar_or_array(check_array_range("aspect (b/a)", aspect, *ASPECT_RANGE))
        a = np.sqrt(area / (np.pi * aspect))
        return cls(a, aspect * a)

    @classmethod
    def with_width(cls, width, aspect) -> Ellipse:
        """The ellipse of width ``2 a = width`` (length) and aspect ``b / a``."""
        width = _positive_array("width (2 a)", width)
        aspect = _scalar_or_array(check_array_range("aspect (b/a)", aspect, *ASPECT_RANGE))
        return cls(0.5 * width, aspect * (0.5 * width))

    def scaled(self, factor) -> Ellipse:
        f = np.asarray(factor, dtype=float)
        return Ellipse(self.a * f, self.b * f)

    @property
    def area(self):
        """Area ``pi a b`` (length squared)."""
        return np.pi * self.a * self.b

    def point(self, t, cx=0.0, cy=0.0):
        return cx + self.a * np.sin(t), cy - self.b * np.cos(t)

    def tangent(self, t):
        return self.a * np.cos(t), self.b * np.sin(t)

    def normal_angle(self, t):
        return _near(np.arctan2(self.b * np.sin(t), self.a * np.cos(t)), t)

    def param_of_normal(self, nu):
        return _near(np.arctan2(self.a * np.sin(nu), self.b * np.cos(nu)), nu)

    def support(self, nu):
        return np.hypot(self.a * np.sin(nu), self.b * np.cos(nu))

    def curvature_radius(self, t):
        """Radius of curvature at parameter ``t`` (length):
        ``(a^2 cos^2 t + b^2 sin^2 t)^(3/2) / (a b)``."""
        return np.hypot(self.a * np.cos(t), self.b * np.sin(t)) ** 3 / (self.a * self.b)

    def gauge(self, px, py, cx=0.0, cy=0.0):
        return np.hypot((px - cx) / self.a, (py - cy) / self.b)

    def lower_boundary(self, x):
        u = x / self.a
        with np.errstate(invalid="ignore"):
            return -self.b * np.sqrt((1.0 - u) * (1.0 + u))

    def tangent_from(self, jx, jy, cx, cy):
        """The circle's closed form in the frame scaled by ``1/a``, ``1/b``: the tangency
        parameter is the scaled line's angle; the line's angle is the normal angle there and
        the distance is ``sqrt(d'^2 - 1) hypot(a cos t, b sin t)``, ``d'`` the scaled
        distance ``|J - C|``."""
        dx, dy = (cx - jx) / self.a, (cy - jy) / self.b
        dist = np.hypot(dx, dy)
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.arctan2(dy, dx) - np.arcsin(1.0 / dist)
            s = np.sqrt(dist * dist - 1.0) * np.hypot(self.a * np.cos(t), self.b * np.sin(t))
        return self.normal_angle(t), s, t

    def distance(self, px, py, cx=0.0, cy=0.0):
        """Signed Euclidean distance by Eberly's method ("Distance from a point to an
        ellipse", Geometric Tools, 2013): in the quadrant of ``P`` with the major axis
        first, the foot is ``x_i = y_i / (1 + s / e_i^2)`` with ``s`` the root of a
        decreasing convex function in a known bracket (found here by Ridders' method, in
        the variable ``u = 1 + s / e_1^2`` so that the small ``u`` of points near the major
        axis keep their relative precision); points on an axis are closed forms."""
        shp, fs, (px, py, cx, cy) = self._flatten(px, py, cx, cy)
        a, b = fs.a, fs.b
        wide = a >= b
        e0, e1 = np.where(wide, a, b), np.where(wide, b, a)
        dx, dy = np.abs(px - cx), np.abs(py - cy)
        y0, y1 = np.where(wide, dx, dy), np.where(wide, dy, dx)
        with np.errstate(all="ignore"):
            z0, z1 = y0 / e0, y1 / e1
            g = z0 * z0 + z1 * z1 - 1.0
            r0 = (e0 / e1) ** 2
            n0 = r0 * z0

            def f(u):
                return (n0 / (u + (r0 - 1.0))) ** 2 + (z1 / u) ** 2 - 1.0

            u_lo = z1
            u_hi = np.where(g < 0.0, 1.0, np.hypot(n0, z1))
            u = _ridders(f, u_lo, u_hi, np.maximum(f(u_lo), 0.0), np.minimum(f(u_hi), 0.0))
            x0, x1 = r0 * y0 / (u + (r0 - 1.0)), y1 / u
            d_gen = np.hypot(x0 - y0, x1 - y1)
            # on the major axis: the foot leaves the axis inside the evolute
            numer, denom = e0 * y0, e0 * e0 - e1 * e1
            xde = numer / denom
            d_major = np.where(numer < denom,
                               np.hypot(e0 * xde - y0, e1 * np.sqrt(1.0 - xde * xde)),
                               np.abs(y0 - e0))
            d = np.where(y1 > 0.0, np.where(y0 > 0.0, d_gen, np.abs(y1 - e1)), d_major)
            d = np.where(g < 0.0, -d, d)
        d = np.where(fs._nan_in(px, py, cx, cy), np.nan, d)
        return self._unflatten(d, shp)


def _spow(x, p):
    """``sign(x) |x|^p`` (for ``p > 0``; as ``copysign``, one operation fewer)."""
    return np.copysign(np.abs(x) ** p, x)


#: Maximum iterations of the safeguarded Newton solve of :meth:`Superellipse.tangent_from`
#: (about 4 are used from the ellipse's closed form; the bracket halves on any other step).
TANGENT_ITERATIONS = 60


@dataclass(frozen=True)
class Superellipse(_Oval):
    """The superellipse ``|x/a|^n + |y/b|^n = 1`` about ``C``.

    Parameters
    ----------
    a, b : float or array
        Half-width and half-height (lengths, finite, ``> 0``) with aspect ``b / a`` in
        ``[0.2, 5]``.
    n : float or array
        Exponent in ``[2, 10]``: ``2`` is the ellipse, ``10`` nearly a rectangle with
        rounded corners. ``a``, ``b`` and ``n`` broadcast (one shape per grasp).

    Notes
    -----
    The parameter is the scaled polar angle, ``P = C + g(t) (a sin t, -b cos t)`` with
    ``g(t) = (|sin t|^n + |cos t|^n)^(-1/n)``: the polar angle of ``P - C`` after scaling
    ``x`` by ``1/a`` and ``y`` by ``1/b`` (for ``n = 2`` the ellipse's parameter). It is a
    regular parameter for every ``n >= 2`` (``P'`` never vanishes). The normal angle is
    not: for ``n > 2`` the curvature vanishes at the four axis points, where
    ``nu - nu_axis ~ (t - t_axis)^(n-1)``, so ``d nu / d t = 0`` there and the inverse
    ``t(nu)`` has an infinite slope; a parameter by normal angle would crowd no points into
    the flat sides. :meth:`param_of_normal` is still a closed form, but near an axis point
    it is ill conditioned (a round-off ``e`` in ``nu`` moves ``t`` by about
    ``e^(1/(n-1))``, along a nearly flat stretch of boundary, so the support value and the
    line are hardly affected).

    The outward normal is the gradient ``(sgn(x) |x/a|^(n-1) / a, sgn(y) |y/b|^(n-1) / b)``;
    the point with a given normal follows from it in closed form and the support is the
    dual norm ``(|a sin nu|^m + |b cos nu|^m)^(1/m)``, ``m = n / (n - 1)`` (the dot product
    of the support point with the normal, simplified). The tangent from a point, the ring
    crossings and the distance are iterative (see each method).
    """

    a: float | np.ndarray
    b: float | np.ndarray
    n: float | np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _param_array("a (half-width)", self.a))
        object.__setattr__(self, "b", _param_array("b (half-height)", self.b))
        n = check_array_range("n (superellipse exponent)", self.n, *EXPONENT_RANGE)
        object.__setattr__(self, "n", _scalar_or_array(n))
        _check_aspect(self.a, self.b)
        broadcast_named(**{"a (half-width)": self.a, "b (half-height)": self.b,
                           "n (superellipse exponent)": self.n})

    @classmethod
    def with_area(cls, area, aspect, n) -> Superellipse:
        """The superellipse of area ``area`` (length squared), aspect ``b / a`` and
        exponent ``n``."""
        area = _positive_array("area", area)
        aspect = _scalar_or_array(check_array_range("aspect (b/a)", aspect, *ASPECT_RANGE))
        n = _scalar_or_array(check_array_range("n (superellipse exponent)", n,
                                               *EXPONENT_RANGE))
        a = np.sqrt(area / (4.0 * aspect * _superellipse_k(n)))
        return cls(a, aspect * a, n)

    @classmethod
    def with_width(cls, width, aspect, n) -> Superellipse:
        """The superellipse of width ``2 a = width`` (length), aspect ``b / a`` and
        exponent ``n``."""
        width = _positive_array("width (2 a)", width)
        aspect = _scalar_or_array(check_array_range("aspect (b/a)", aspect, *ASPECT_RANGE))
        return cls(0.5 * width, aspect * (0.5 * width), n)

    def scaled(self, factor) -> Superellipse:
        f = np.asarray(factor, dtype=float)
        return Superellipse(self.a * f, self.b * f, self.n)

    def take(self, idx) -> Superellipse:  # the engine's hot path: no dict of parameters
        obj = object.__new__(type(self))
        for k in ("a", "b", "n"):
            v = getattr(self, k)
            object.__setattr__(obj, k, v[idx] if np.ndim(v) else v)
        return obj

    @property
    def area(self):
        """Area ``4 a b Gamma(1 + 1/n)^2 / Gamma(1 + 2/n)`` (length squared)."""
        return 4.0 * self.a * self.b * _superellipse_k(self.n)

    def _g(self, s, c):
        return (np.abs(s) ** self.n + np.abs(c) ** self.n) ** (-1.0 / self.n)

    def point(self, t, cx=0.0, cy=0.0):
        s, c = np.sin(t), np.cos(t)
        g = self._g(s, c)
        return cx + self.a * g * s, cy - self.b * g * c

    def _sample_points(self, tk, cx=0.0, cy=0.0):
        """As :meth:`_Oval._sample_points`; where the batch has one exponent ``n`` the
        factor ``g`` is computed once per sample, not once per element and sample (the same
        numbers: the products are formed in the order of :meth:`point`)."""
        n = np.asarray(self.n)
        if n.size == 0 or not np.all(n == n.flat[0]):
            return super()._sample_points(tk, cx, cy)
        n = float(n.flat[0])
        s, c = np.sin(tk), np.cos(tk)
        g = (np.abs(s) ** n + np.abs(c) ** n) ** (-1.0 / n)
        a, b = np.asarray(self.a)[..., None], np.asarray(self.b)[..., None]
        return (np.asarray(cx)[..., None] + a * g * s, np.asarray(cy)[..., None] - b * g * c)

    def tangent(self, t):
        """``g' = -g^(n+1) sin t cos t (|sin t|^(n-2) - |cos t|^(n-2))``, then the product
        rule; ``|sin t|^n = |sin t|^(n-2) sin^2 t`` and ``g^(n+1) = g / (|sin t|^n +
        |cos t|^n)``, so three powers in all."""
        s, c, n = np.sin(t), np.cos(t), self.n
        ps, pc = np.abs(s) ** (n - 2.0), np.abs(c) ** (n - 2.0)
        sum_n = ps * (s * s) + pc * (c * c)
        g = sum_n ** (-1.0 / n)
        dg = -(g / sum_n) * s * c * (ps - pc)
        return self.a * (dg * s + g * c), self.b * (g * s - dg * c)

    def normal_angle(self, t):
        s, c, n = np.sin(t), np.cos(t), self.n
        return _near(np.arctan2(self.b * _spow(s, n - 1.0), self.a * _spow(c, n - 1.0)), t)

    def param_of_normal(self, nu):
        s, c, m = np.sin(nu), np.cos(nu), 1.0 / (self.n - 1.0)
        return _near(np.arctan2(_spow(self.a * s, m), _spow(self.b * c, m)), nu)

    def support(self, nu):
        m = self.n / (self.n - 1.0)
        return (np.abs(self.a * np.sin(nu)) ** m
                + np.abs(self.b * np.cos(nu)) ** m) ** (1.0 / m)

    def gauge(self, px, py, cx=0.0, cy=0.0):
        """``(|x/a|^n + |y/b|^n)^(1/n)``, evaluated as ``M (1 + (m/M)^n)^(1/n)`` with ``M``,
        ``m`` the larger and smaller term (no overflow or underflow)."""
        u, v = np.abs((px - cx) / self.a), np.abs((py - cy) / self.b)
        hi, lo = np.maximum(u, v), np.minimum(u, v)
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.where(hi > 0.0, lo / hi, 0.0)
        return hi * (1.0 + r ** self.n) ** (1.0 / self.n)

    def lower_boundary(self, x):
        with np.errstate(invalid="ignore"):
            return -self.b * (1.0 - np.abs(x / self.a) ** self.n) ** (1.0 / self.n)

    def tangent_from(self, jx, jy, cx, cy):
        """Root in the line's normal angle ``q`` of the support condition
        ``H(q) = h(q) - (J - C) . n(q)`` (``h`` the support function, ``n = (sin q, -cos q)``):
        the line through ``J`` with normal ``n`` touches the shape where it vanishes. Its
        derivative is ``H'(q) = (P*(q) - J) . (cos q, sin q)``, the signed distance from
        ``J`` to the support point ``P*`` along the line, so Newton's step is closed form
        (the support point and value by :meth:`_support_parts`). For ``J`` outside, with
        ``nu0`` the normal angle at the boundary point on the ray from ``C`` through ``J``,
        ``H(nu0) = (1 - gauge(J)) h(nu0) <= 0`` and ``H(nu0 + pi) > 0``, and ``H`` changes
        sign once in between, at the tangency with the shape on the left. Newton starts
        from the tangent of the ellipse with the same ``a``, ``b`` (the midpoint where that
        is undefined) and keeps the sign-change bracket: a step that would leave it is
        replaced by bisection. An element stops when the step is within ``1e-15 + 4e-16
        |q|``, when ``H`` is at its round-off level, or when its bracket is that small
        (:data:`TANGENT_ITERATIONS` at most; about 4 in practice). The parameter is the
        support point's, taken on the ellipse's branch (within ``pi/2`` of the scaled
        direction ``J -> C``), and ``q`` is recomputed from it as the normal angle there."""
        shp, fs, (jx, jy, cx, cy) = self._flatten(jx, jy, cx, cy)
        a, b = fs.a, fs.b
        with np.errstate(all="ignore"):
            dx, dy = jx - cx, jy - cy
            outside = fs.gauge(jx, jy, cx, cy) >= 1.0
            lo = fs.normal_angle(np.where(outside, fs.param_of_point(jx, jy, cx, cy), np.nan))
            hi = lo + np.pi
            # the ellipse's tangent (Ellipse.tangent_from) as the first estimate
            ex, ey = -dx / a, -dy / b
            te = np.arctan2(ey, ex) - np.arcsin(1.0 / np.hypot(ex, ey))
            q = _near(np.arctan2(b * np.sin(te), a * np.cos(te)), lo + 0.5 * np.pi)
            q = np.where((q > lo) & (q < hi), q, 0.5 * (lo + hi))
            done = np.isnan(q)
            for _ in range(TANGENT_ITERATIONS):
                c, sn = np.cos(q), np.sin(q)
                x, y, h = fs._support_parts(sn, c)
                dot = dx * sn - dy * c
                res = h - dot
                slope = (x - dx) * c + (y - dy) * sn
                neg = res < 0.0
                lo, hi = np.where(neg, q, lo), np.where(neg, hi, q)
                qn = q - res / slope
                qn = np.where((qn >= lo) & (qn <= hi), qn, 0.5 * (lo + hi))
                tol = 1e-15 + 4e-16 * np.abs(q)
                noise = np.abs(res) <= 4e-16 * (h + np.abs(dx * sn) + np.abs(dy * c))
                stop = noise | (np.abs(qn - q) <= tol) | (hi - lo <= tol)
                q = np.where(done | noise, q, qn)
                done |= stop
                if done.all():
                    break
            ref = np.arctan2(-dy / b, -dx / a)
            t = np.where(outside, _near(fs.param_of_normal(q), ref), np.nan)
            px, py = fs.point(t, cx, cy)
            s = np.hypot(px - jx, py - jy)
            q = fs.normal_angle(t)
        return tuple(self._unflatten(x, shp) for x in (q, s, t))

    def _second_derivs(self, t):
        """``(X, Y, X', Y', X'', Y'')``: :meth:`point` relative to ``C``, :meth:`tangent` and
        the second derivative. With ``P = |sin t|^n + |cos t|^n``, ``w = sin t cos t
        (|sin t|^(n-2) - |cos t|^(n-2))`` (so ``P' = n w`` and ``g' = -g w / P``),
        ``w' = (cos^2 t - sin^2 t)(|sin t|^(n-2) - |cos t|^(n-2)) + (n - 2)(|sin t|^(n-2)
        cos^2 t + |cos t|^(n-2) sin^2 t)`` and ``g'' = (n + 1) g w^2 / P^2 - g w' / P``
        (every term bounded for ``n >= 2``)."""
        s, c, n = np.sin(t), np.cos(t), self.n
        ps, pc = np.abs(s) ** (n - 2.0), np.abs(c) ** (n - 2.0)
        ss, cc = s * s, c * c
        total = ps * ss + pc * cc
        g = total ** (-1.0 / n)
        w = s * c * (ps - pc)
        dw = (cc - ss) * (ps - pc) + (n - 2.0) * (ps * cc + pc * ss)
        r = w / total
        dg = -g * r
        d2g = g * ((n + 1.0) * r * r - dw / total)
        a, b = self.a, self.b
        return (a * g * s, -b * g * c, a * (dg * s + g * c), b * (g * s - dg * c),
                a * (d2g * s + 2.0 * dg * c - g * s), b * (2.0 * dg * s + g * c - d2g * c))

    def _nearest_d2(self, x0, y0, t0, h, iterations=TANGENT_ITERATIONS):
        """Smallest ``|Q(t) - P|^2`` near ``t0`` (``P = C + (x0, y0)``, ``t`` in ``[t0 - h,
        t0 + h]``, a sampled local minimum): the root of ``f = (Q - P) . Q'`` where it turns
        from negative to positive, by Newton's method (``f' = |Q'|^2 + (Q - P) . Q''``)
        kept inside the sign-change bracket (bisection otherwise), stopped as
        :meth:`tangent_from` is; golden section (:data:`GOLDEN_ITERATIONS`) for the elements
        whose interval ends do not bracket a sign change. Returns the value there."""
        lo, hi = t0 - h, t0 + h

        def fdf(t):
            x, y, dx, dy, ddx, ddy = self._second_derivs(t)
            ex, ey = x - x0, y - y0
            f = ex * dx + ey * dy
            scale = (np.abs(x) + x0) * np.abs(dx) + (np.abs(y) + y0) * np.abs(dy)
            return f, dx * dx + dy * dy + ex * ddx + ey * ddy, ex * ex + ey * ey, scale

        f_lo, f_hi = fdf(lo)[0], fdf(hi)[0]
        bracket = (f_lo <= 0.0) & (f_hi >= 0.0)
        t = np.where(bracket, t0, np.nan)
        done = ~bracket
        for _ in range(iterations):
            f, df, _, scale = fdf(t)
            neg = f < 0.0
            lo, hi = np.where(neg, t, lo), np.where(neg, hi, t)
            tn = t - f / df
            tn = np.where((tn >= lo) & (tn <= hi), tn, 0.5 * (lo + hi))
            noise = np.abs(f) <= 4e-16 * scale
            tol = 4e-16 * np.abs(t)
            stop = noise | (np.abs(tn - t) <= tol) | (hi - lo <= tol)
            t = np.where(done | noise, t, tn)
            done |= stop
            if done.all():
                break
        d2 = fdf(t)[2]
        if not bracket.all():
            i = np.nonzero(~bracket)[0]
            sub, xs, ys = self.take(i), x0[i], y0[i]

            def dist2(tt):
                x, y = sub.point(tt)
                return (x - xs) ** 2 + (y - ys) ** 2

            d2[i] = _golden_min(dist2, t0[i] - h, t0[i] + h)[1]
        return d2

    def _support_parts(self, sin_nu, cos_nu):
        """``(x, y, h)``: the support point ``P* - C`` of normal ``(sin nu, -cos nu)`` and
        the support value ``h``. With ``A = (a |sin
        nu|)^(1/(n-1))``, ``B = (b |cos nu|)^(1/(n-1))`` and ``S = A^n + B^n = a |sin nu| A +
        b |cos nu| B``: ``P* - C = S^(-1/n) (a A sgn(sin nu), -b B sgn(cos nu))`` and
        ``h = S^(1 - 1/n)`` (the point of :meth:`param_of_normal` and :meth:`support`)."""
        n = self.n
        au, bv = self.a * np.abs(sin_nu), self.b * np.abs(cos_nu)
        m = 1.0 / (n - 1.0)
        pa, pb = au ** m, bv ** m
        total = pa * au + pb * bv
        g = total ** (-1.0 / n)
        h = total * g
        return np.copysign(self.a * g * pa, sin_nu), -np.copysign(self.b * g * pb, cos_nu), h

    def distance(self, px, py, cx=0.0, cy=0.0):
        """Signed Euclidean distance. By the two mirror symmetries the nearest point is in
        the quadrant of ``P``; that quarter of the boundary is sampled at
        :data:`DISTANCE_SAMPLES` parameters (plus one beyond each axis) and every sampled
        local minimum of ``|Q - P|^2`` is refined within its two sample intervals
        (:meth:`_nearest_d2`: a safeguarded Newton root of ``(Q - P) . Q'``, golden section
        where the ends do not bracket it); the smallest is kept. Outside the shape the
        quarter has a single critical point; inside there may be up to three (near the
        corners' centres of curvature), all refined."""
        shp, fs, (px, py, cx, cy) = self._flatten(px, py, cx, cy)
        x0, y0 = np.abs(px - cx), np.abs(py - cy)
        h = 0.5 * np.pi / DISTANCE_SAMPLES
        tk = 0.5 * np.pi + h * np.arange(-1, DISTANCE_SAMPLES + 2)
        with np.errstate(all="ignore"):
            qx, qy = fs._sample_points(tk)
            d2 = (qx - x0[:, None]) ** 2 + (qy - y0[:, None]) ** 2
            mid = d2[:, 1:-1]
            i, k = np.nonzero((mid <= d2[:, :-2]) & (mid <= d2[:, 2:]))
            k = k + 1
            sub, xs, ys = fs.take(i), x0[i], y0[i]

            fmin = sub._nearest_d2(xs, ys, tk[k], h)
            best = np.full(x0.shape, np.inf)
            np.minimum.at(best, i, np.minimum(fmin, d2[i, k]))
            d = np.sqrt(best)
            d = np.where(fs.gauge(px, py, cx, cy) < 1.0, -d, d)
        d = np.where(fs._nan_in(px, py, cx, cy), np.nan, d)
        return self._unflatten(d, shp)


def as_shape(obj) -> Shape:
    """``obj`` if it is a :class:`Shape`, else a :class:`Circle` of radius ``obj`` (a float or
    an array: the meaning of ``r`` everywhere before shapes existed), not validated."""
    if isinstance(obj, Shape):
        return obj
    return Circle.unchecked(r=np.asarray(obj, dtype=float) if np.ndim(obj) else float(obj))


#: Kinds of :class:`ShapeFamily`.
FAMILIES = ("ellipse_area", "ellipse_width", "superellipse")


@dataclass(frozen=True)
class ShapeFamily:
    """Objects of one kind derived from circles of radius ``r`` (a sweep's object axis).

    ``kind='ellipse_area'``: ellipses of aspect ``value = b/a`` with the circle's area
    (``a b = r^2``); ``'ellipse_width'``: aspect ``value`` with the circle's width (``a = r``);
    ``'superellipse'``: ``|x/r|^n + |y/r|^n = 1`` with exponent ``n = value`` (the circle's
    width). Aspect 1 and exponent 2 give the circle (as a general shape).
    """

    kind: str
    value: float

    def __post_init__(self) -> None:
        if self.kind not in FAMILIES:
            raise ValueError(f"kind must be one of {', '.join(FAMILIES)}, got {self.kind!r}")
        lo, hi = EXPONENT_RANGE if self.kind == "superellipse" else ASPECT_RANGE
        what = "value (exponent n)" if self.kind == "superellipse" else "value (aspect b/a)"
        object.__setattr__(self, "value", float(check_array_range(what, self.value, lo, hi)))

    @property
    def width_factor(self) -> float:
        """Half-width of the object per unit of ``r``."""
        return 1.0 / np.sqrt(self.value) if self.kind == "ellipse_area" else 1.0

    def make(self, r) -> Shape:
        """The object derived from the circle of radius ``r`` (float or array)."""
        r = _positive_array("r", r)
        if self.kind == "ellipse_area":
            return Ellipse(r / np.sqrt(self.value), r * np.sqrt(self.value))
        if self.kind == "ellipse_width":
            return Ellipse(r, self.value * r)
        return Superellipse(r, r, self.value)

    def spec(self) -> dict:
        """JSON-ready description (part of a sweep's inputs)."""
        return {"kind": self.kind, "value": self.value}


# -- grasplib.geometry (first_contact and the helpers it uses) ------------------------------------
K_NONE, K_LINK1, K_TIP, K_LINK2, K_JOINT2, K_OUTSIDE = ContactKind


def forward_kinematics(q1, q2, l=1.0):
    """Joint-2 and tip positions for absolute link angles ``q1, q2`` (radians).

    Returns ``(j2x, j2y, tx, ty)`` as arrays broadcast from the inputs (eq. 3 of the paper).
    """
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    return j2x, j2y, j2x + l * np.cos(q2), j2y + l * np.sin(q2)


def _segment_candidates(ax, ay, q, xc, r, l):
    """Highest centre heights at which the object on the line ``x = xc`` is tangent to the
    interior of the segment from ``A`` along angle ``q``; inner side (centre on the side of the
    inner normal) and outer side. Returns ``(y_inner, y_outer)``, ``-inf`` where not tangent
    inside the segment.

    ``r`` is a radius (a circle) or a :class:`~grasplib.shapes.Shape`. The object touches the
    line from the inner side with its support point of outward normal angle ``q`` (the normal
    points at the link) and from the outer side with that of ``q + pi``; the centre's signed
    distance from the line is then ``+support(q)`` or ``-support(q + pi)``, and the touching
    point (for a circle: the foot of the centre) must lie within the segment."""
    c, s = np.cos(q), np.sin(q)
    out = []
    for side in (1.0, -1.0):
        if isinstance(r, Shape):
            nu = q if side > 0 else q + np.pi
            h = r.support(nu)
            with np.errstate(divide="ignore", invalid="ignore"):
                y = ay + (side * h + (xc - ax) * s) / c
            px, py = r.point(r.param_of_normal(nu), xc, y)
            with np.errstate(invalid="ignore"):
                foot = (px - ax) * c + (py - ay) * s
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                y = ay + (side * r + (xc - ax) * s) / c
            foot = (xc - ax) * c + (y - ay) * s
        valid = (np.abs(c) > 1e-12) & (foot >= 0.0) & (foot <= l) & np.isfinite(y)
        out.append(np.where(valid, y, -np.inf))
    return out


def _vertex_candidate(px, py, xc, r):
    """Centre height at which the object descending along ``x = xc`` touches the point ``P``
    (``-inf`` where it passes beside it); ``r`` a radius or a shape."""
    if isinstance(r, Shape):
        with np.errstate(invalid="ignore"):
            return r.drop_height(px, py, xc)
    dx = xc - px
    with np.errstate(invalid="ignore"):
        y = py + np.sqrt(r * r - dx * dx)
    return np.where(np.abs(dx) <= r, y, -np.inf)


def _presses_inner_face(shape, q, vx, vy, xc, y0):
    """Whether the object (centre ``(xc, y0)``), touching the vertex ``V`` of a link of angle
    ``q``, presses the link's inner face there: its outward normal at ``V`` is within 90
    degrees of ``q`` (the normal of an inner-side contact with the link). The boundary points
    with such normals form the open arc between the extreme points along the link direction
    (normals ``q -+ pi/2``), which the chord between them cuts off: ``V`` must lie strictly on
    the arc's side of it. For a circle the chord is the diameter parallel to the link, and the
    test is "the centre lies on the inner side of the link"."""
    ex0, ey0 = shape.point(shape.param_of_normal(q - 0.5 * np.pi), xc, y0)
    ex1, ey1 = shape.point(shape.param_of_normal(q + 0.5 * np.pi), xc, y0)
    with np.errstate(invalid="ignore"):
        return (ex1 - ex0) * (vy - ey0) - (ey1 - ey0) * (vx - ex0) < 0.0


def first_contact(phi1, phi2, r, xc, l=1.0, below=np.inf):
    """Where an object descending along ``x = xc`` first meets the rest finger.

    Parameters
    ----------
    phi1, phi2 : array_like
        Rest angles in radians.
    r : array_like or Shape
        Object radius (a circle), or a :class:`~grasplib.shapes.Shape` whose parameters
        broadcast with the other arguments. A :class:`~grasplib.shapes.Circle` is its radius
        (same operations, bit-identical results).
    xc : array_like
        Lateral offset of the object's centre (same unit as ``l``).
    below : array_like
        Only contacts with centre height ``<= below`` are considered (used after a separation).

    Returns
    -------
    y0 : ndarray
        Centre height at first contact (``-inf`` where there is none).
    kind : ndarray of int
        Index into :data:`CONTACT_KINDS`. ``outside`` means the object meets the outer face of
        a link, the base point, or the back of the elbow: it cannot be grasped.

    Notes
    -----
    The first contact is the highest centre height among the candidates: tangency with the
    interior of link 1 or link 2 on its inner or outer side (the shape's support point in the
    direction of the link's normal within the segment), the tip, joint 2 and the base point
    (the shape's drop height onto each). A tip contact is graspable only where the object
    presses the inner face of link 2 there, a joint-2 contact only where it presses the inner
    faces of both links: its outward normal at the vertex within 90 degrees of the inner-contact
    normal of the link (:func:`_presses_inner_face`). At the tip this says that the object's
    push, along its outward normal ``n``, has an opening (clockwise) moment
    ``(T - J2) x n = -l cos(nu - q2) < 0`` about joint 2, as a push on the inner face has. For a
    circle it is the old test, the centre on the inner side of the link's line; for other
    shapes the normal, not the centre, decides: a flat object lying on top of the tip can have
    its centre on the inner side of link 2's line, a tall one pressing the tip sideways on the
    outer side.
    """
    if type(r) is Circle:  # a circle is its radius (a subclass takes the general path)
        r = r.r
    shape = r if isinstance(r, Shape) else None
    if shape is None:
        phi1, phi2, r, xc, below = np.broadcast_arrays(
            *(np.asarray(a, dtype=float) for a in (phi1, phi2, r, xc, below))
        )
    else:
        probe = shape.support(np.zeros(()))
        phi1, phi2, xc, below, _ = np.broadcast_arrays(
            *(np.asarray(a, dtype=float) for a in (phi1, phi2, xc, below, probe))
        )
    q1, q2 = phi1, phi1 + phi2
    j2x, j2y, tx, ty = forward_kinematics(q1, q2, l)
    zero = np.zeros_like(q1)
    l1_in, l1_out = _segment_candidates(zero, zero, q1, xc, r, l)
    l2_in, l2_out = _segment_candidates(j2x, j2y, q2, xc, r, l)
    v_tip = _vertex_candidate(tx, ty, xc, r)
    v_j2 = _vertex_candidate(j2x, j2y, xc, r)
    v_o = _vertex_candidate(zero, zero, xc, r)
    # order matters only for exact ties: interior tangency first
    cands = np.stack(np.broadcast_arrays(l1_in, v_tip, l2_in, v_j2, l1_out, l2_out, v_o))
    cands = np.where(cands <= below + 1e-12, cands, -np.inf)
    which = np.argmax(cands, axis=0)
    y0 = np.take_along_axis(cands, which[None], axis=0)[0]
    kind = np.array([K_LINK1, K_TIP, K_LINK2, K_JOINT2, K_OUTSIDE, K_OUTSIDE, K_OUTSIDE])[which]
    # a tip or elbow contact is graspable only with the object pressing the links' inner faces
    if shape is None:  # the circle: the centre on the inner side of the link's line
        n2_side = -(xc - j2x) * np.sin(q2) + (y0 - j2y) * np.cos(q2)
        n1_side = -xc * np.sin(q1) + y0 * np.cos(q1)
        tip_out = n2_side <= 0.0
        j2_out = (n1_side <= 0.0) | (n2_side <= 0.0)
    else:
        tip_out = ~_presses_inner_face(shape, q2, tx, ty, xc, y0)
        j2_out = ~(_presses_inner_face(shape, q1, j2x, j2y, xc, y0)
                   & _presses_inner_face(shape, q2, j2x, j2y, xc, y0))
    kind = np.where((kind == K_TIP) & tip_out, K_OUTSIDE, kind)
    kind = np.where((kind == K_JOINT2) & j2_out, K_OUTSIDE, kind)
    kind = np.where(np.isfinite(y0), kind, K_NONE)
    return y0, kind
