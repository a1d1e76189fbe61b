"""Convex objects for the finger to grasp: the circle of the paper and its generalisations.

Every shape here is smooth, convex and mirror-symmetric about the vertical line through its
centre ``C``, so that the other (mirrored, not simulated) finger meets it as the simulated
finger does. A shape knows nothing of fingers: it offers the geometric primitives the contact
equations are built from, over arrays that broadcast with its own parameter arrays (one shape
per grasp in a batch).

Conventions (those of :mod:`grasplib.geometry`)
-----------------------------------------------
* Lengths in any one unit (the engine uses the link length); angles in radians.
* A boundary point is named by a parameter ``t``: ``t = 0`` is the lowest point (nearest the
  grasper) and ``t`` grows counter-clockwise, ``t = pi/2`` the rightmost point (towards the
  simulated finger). For the circle ``P = C + r (sin t, -cos t)``, so ``t`` is the contact
  angle ``alpha`` of the paper's figures; for the other shapes ``t`` is the polar angle of
  ``P - C`` in coordinates scaled by the half-width and half-height (see each class).
* Normal angles ``nu`` use the same convention: the outward unit normal is
  ``(sin nu, -cos nu)``. For the circle ``nu = t``.
* Mirror symmetry: ``P(-t)`` is ``P(t)`` reflected in the vertical through ``C``.
* Angles returned by :meth:`Shape.normal_angle` and :meth:`Shape.param_of_normal` are not
  reduced to ``(-pi, pi]``: each is continued from its argument (it lies within ``pi/2`` of
  it), as the circle's ``nu = t`` is, so ``param_of_normal(normal_angle(t)) == t`` for any
  real ``t``.

Shapes: :class:`Circle` (closed forms), :class:`Ellipse` (closed forms except the ring
intersection and the Euclidean distance) and :class:`Superellipse` (iterative tangent, ring
and distance). Their primitives have one implementation, the compiled scalar functions of
:mod:`grasplib.engine.objects` (where the formulas and iterations are documented: bracketed
Ridders root finding, golden-section minimisation, safeguarded Newton solves with a fixed
maximum number of steps); the methods here map them over the broadcast arguments in a
compiled loop. Other subclasses of :class:`Shape` (the interface) may implement the
primitives in any way; :func:`grasplib.geometry.first_contact` accepts them too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import broadcast_named, check_array_range, check_real_array
from .engine import objects as _obj
from .engine.objects import (  # noqa: F401 - the iterations' constants, named here as before
    DISTANCE_SAMPLES,
    GOLDEN_ITERATIONS,
    RING_SAMPLES,
    ROOT_ITERATIONS,
    TANGENT_ITERATIONS,
)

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


#: argument types that take the scalar path of :meth:`_Compiled._map` (the first compile to
#: the same machine code; integers are converted)
_FLOATS = frozenset((float, np.float64))
_SCALARS = _FLOATS | {int}


class _Compiled(Shape):
    """A shape whose primitives are the compiled functions of :mod:`grasplib.engine.objects`
    (subclasses give :meth:`_sh`, their ``(kind, a, b, n)``)."""

    def _sh(self):
        """``(kind, a, b, n)``: the shape tuple of :mod:`grasplib.engine.objects` (floats or
        arrays)."""
        raise NotImplementedError

    def shape_tuple(self):
        """``(kind, a, b, n)``, the shape as the compiled engine takes it (floats, or arrays
        of one element per grasp): what :func:`grasplib.engine.objects.shape_tuple_columns`
        reads, so that the engine needs no import of this module."""
        return self._sh()

    def _map(self, scalar, loop, *args):
        """``scalar`` (a function of :mod:`grasplib.engine.objects`) for every element of the
        broadcast of ``args`` and the shape's parameters: called directly where all are
        scalars, else by ``loop`` (its ``map_*`` loop) over the flattened broadcast. Returns
        the result (a tuple for several), scalars for scalars and arrays of the broadcast
        shape otherwise."""
        sh = self._sh()
        if _FLOATS.issuperset(map(type, sh)):
            types = set(map(type, args))
            if types <= _SCALARS:
                out = scalar(sh, *(args if types <= _FLOATS else map(float, args)))
                return tuple(map(np.float64, out)) if type(out) is tuple else np.float64(out)
        shp = np.broadcast_shapes(*(np.shape(v) for v in sh), *(np.shape(v) for v in args))
        rows = len(sh) + len(args)
        z = np.empty((rows, *shp))
        for i, v in enumerate((*sh, *args)):
            z[i] = v
        out = loop(z.reshape(rows, math.prod(shp)))
        if len(out) == 1:
            return out[0].reshape(shp)[()]
        return tuple(o.reshape(shp)[()] for o in out)

    # every primitive: the compiled function of the same name (see the Shape docstrings)
    def point(self, t, cx=0.0, cy=0.0):
        """:func:`grasplib.engine.objects.point`."""
        return self._map(_obj.point, _obj.map_point, t, cx, cy)

    def tangent(self, t):
        """:func:`grasplib.engine.objects.tangent`."""
        return self._map(_obj.tangent, _obj.map_tangent, t)

    def normal_angle(self, t):
        """:func:`grasplib.engine.objects.normal_angle`."""
        return self._map(_obj.normal_angle, _obj.map_normal_angle, t)

    def param_of_normal(self, nu):
        """:func:`grasplib.engine.objects.param_of_normal`."""
        return self._map(_obj.param_of_normal, _obj.map_param_of_normal, nu)

    def param_of_point(self, px, py, cx=0.0, cy=0.0):
        """:func:`grasplib.engine.objects.param_of_point`."""
        return self._map(_obj.param_of_point, _obj.map_param_of_point, px, py, cx, cy)

    def support(self, nu):
        """:func:`grasplib.engine.objects.support`."""
        return self._map(_obj.support, _obj.map_support, nu)

    def gauge(self, px, py, cx=0.0, cy=0.0):
        """:func:`grasplib.engine.objects.gauge`."""
        return self._map(_obj.gauge, _obj.map_gauge, px, py, cx, cy)

    def distance(self, px, py, cx=0.0, cy=0.0):
        """:func:`grasplib.engine.objects.distance` (the ellipse's by Eberly's method, the
        superellipse's sampled and refined by Newton's method)."""
        return self._map(_obj.distance, _obj.map_distance, px, py, cx, cy)

    def lower_boundary(self, x):
        """:func:`grasplib.engine.objects.lower_boundary`."""
        return self._map(_obj.lower_boundary, _obj.map_lower_boundary, x)

    def drop_height(self, px, py, cx):
        """:func:`grasplib.engine.objects.drop_height` (for the ellipse and the
        superellipse NaN where an argument is NaN)."""
        return self._map(_obj.drop_height, _obj.map_drop_height, px, py, cx)

    def tangent_from(self, jx, jy, cx, cy):
        """:func:`grasplib.engine.objects.tangent_from` (the superellipse's by a safeguarded
        Newton solve of the support condition)."""
        return self._map(_obj.tangent_from, _obj.map_tangent_from, jx, jy, cx, cy)

    def ring_angle(self, ox, oy, radius, cx, cy, branch):
        """:func:`grasplib.engine.objects.ring_angle` (the ellipse's and the superellipse's
        by a sampled search of the boundary, refined by Ridders' method)."""
        return self._map(_obj.ring_angle, _obj.map_ring_angle, ox, oy, radius, cx, cy,
                         branch)


@dataclass(frozen=True)
class Circle(_Compiled):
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

    def _sh(self):
        return (_obj.CIRCLE, self.r, self.r, 2.0)


# -- helpers of the non-circular shapes -------------------------------------------------------
#: Limits of the shape parameters (anything outside is refused with a message).
ASPECT_RANGE = (0.2, 5.0)   # b / a
EXPONENT_RANGE = (2.0, 10.0)  # superellipse exponent n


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



class _Oval(_Compiled):
    """What the ellipse and the superellipse share: half-axes ``a`` (horizontal) and ``b``
    (vertical), the scaled polar parameter (:meth:`param_of_point` is ``arctan2((px - cx) /
    a, -(py - cy) / b)``, both arguments multiplied by ``a b``) and the sampled ring search
    (:func:`grasplib.engine.objects.ring_angle`)."""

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
    are searched for numerically and the distance is Eberly's (robust root of a monotone
    function of one variable, here by Ridders' method; see
    :func:`grasplib.engine.objects.ring_angle` and :func:`~grasplib.engine.objects.distance`).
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

    def _sh(self):
        return (_obj.ELLIPSE, self.a, self.b, 2.0)

    def curvature_radius(self, t):
        """Radius of curvature at parameter ``t`` (length):
        ``(a^2 cos^2 t + b^2 sin^2 t)^(3/2) / (a b)``
        (:func:`grasplib.engine.objects.curvature_radius`)."""
        return self._map(_obj.curvature_radius, _obj.map_curvature_radius, t)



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
    crossings and the distance are iterative (:func:`grasplib.engine.objects.tangent_from`,
    :func:`~grasplib.engine.objects.ring_angle`, :func:`~grasplib.engine.objects.distance`).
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

    def _sh(self):
        return (_obj.SUPERELLIPSE, self.a, self.b, self.n)

    def _second_derivs(self, t):
        """``(X, Y, X', Y', X'', Y'')``: :meth:`point` relative to ``C``, :meth:`tangent` and
        the second derivative (:func:`grasplib.engine.objects.second_derivs`)."""
        return self._map(_obj.second_derivs, _obj.map_second_derivs, t)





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
