"""Convex objects for the finger to grasp: the circle of the paper and its generalisations.

Every shape here is smooth, convex and mirror-symmetric about the vertical line through its
centre ``C``, so that the other (mirrored, not simulated) finger meets it as the simulated
finger does. A shape knows nothing of fingers: it offers the geometric primitives the contact
equations of :mod:`grasplib.contact` are built from, vectorised over arrays that broadcast
with its own parameter arrays (one shape per grasp in a batch).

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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import check_real_array

__all__ = ["Shape", "Circle", "as_shape"]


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


def as_shape(obj) -> Shape:
    """``obj`` if it is a :class:`Shape`, else a :class:`Circle` of radius ``obj`` (a float or
    an array: the meaning of ``r`` everywhere before shapes existed), not validated."""
    if isinstance(obj, Shape):
        return obj
    return Circle.unchecked(r=np.asarray(obj, dtype=float) if np.ndim(obj) else float(obj))
