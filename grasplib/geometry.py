"""Finger kinematics and the geometry of the rest finger against a circular object.

Conventions (used throughout :mod:`grasplib`)
---------------------------------------------
* Planar frame fixed to the robot. The base joint of the simulated finger is the origin, on the
  grasper centreline ``x = 0``; ``+y`` is the approach direction and ``+x`` points from the
  centreline towards the simulated finger. The other finger is its mirror image (not simulated).
* Absolute link angles, counter-clockwise from ``+x``: ``q1 = phi1 + theta1`` and
  ``q2 = q1 + phi2 + theta2``. A negative deflection ``theta`` opens the finger.
* Both links have length ``l``. :class:`Finger` and the parameterisations take angles in
  degrees; the kinematic primitives (:func:`forward_kinematics`,
  :func:`tip_inverse_kinematics`, :func:`first_contact`) and everything in
  :mod:`grasplib.contact` work in radians.
* A point of the circle with centre ``C`` is named by its angle ``alpha``:
  ``P = C + r (sin alpha, -cos alpha)``; ``alpha = 0`` is the point nearest the grasper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import (
    ASPECT_MAX,
    K1_RANGE,
    K_RATIO_RANGE,
    LENGTH_RANGE,
    MU_MAX,
    check_positive,
    check_range,
    valid_aspects,
)
from .codes import ContactKind, labels
from .engine.approach import map_first_contact
from .shapes import Circle, Ellipse, Shape, Superellipse

__all__ = [
    "Finger",
    "forward_kinematics",
    "tip_inverse_kinematics",
    "series_stiffness",
    "n_offsets",
    "offsets",
    "offset_axis",
    "bounding_box",
    "phi2_for_aspect",
    "first_contact",
    "CONTACT_KINDS",
]

#: Names of the first-contact kinds returned by :func:`first_contact` (index = code).
CONTACT_KINDS = labels(ContactKind)
K_NONE, K_LINK1, K_TIP, K_LINK2, K_JOINT2, K_OUTSIDE = ContactKind


def forward_kinematics(q1, q2, l=1.0):
    """Joint-2 and tip positions for absolute link angles ``q1, q2`` (radians).

    Returns ``(j2x, j2y, tx, ty)`` as arrays broadcast from the inputs (eq. 3 of the paper).
    """
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    return j2x, j2y, j2x + l * np.cos(q2), j2y + l * np.sin(q2)


def tip_inverse_kinematics(x2, y2, l=1.0, elbow=1.0):
    """Absolute link angles that put the tip at ``(x2, y2)``.

    ``gamma = q2 - q1`` is the relative angle of joint 2 (eq. 1 of the paper); ``elbow``
    (+1 or -1, broadcast) picks the branch ``elbow * gamma >= 0``. Returns ``(q1, q2, ok)`` in
    radians; ``ok`` is False where the point is out of reach (``|P| > 2 l``).
    """
    x2 = np.asarray(x2, dtype=float)
    y2 = np.asarray(y2, dtype=float)
    cg = (x2 * x2 + y2 * y2) / (2.0 * l * l) - 1.0
    ok = (cg <= 1.0) & (cg >= -1.0)
    gamma = elbow * np.arccos(np.clip(cg, -1.0, 1.0))
    q1 = np.arctan2(y2, x2) - 0.5 * gamma
    return q1, q1 + gamma, ok


def wrap_angle(a):
    """Angle ``a`` (radians) wrapped to ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def series_stiffness(k1, k2):
    """Stiffness ``k_T = k1 k2 / (k1 + k2)`` of the two joint springs in series (eq. 6 of the
    paper), the unit in which forces are normalised (``f l / k_T``). Any consistent unit."""
    return k1 * k2 / (k1 + k2)


def n_offsets(x_box, r, dx):
    """Number of object offsets ``x_c = 0, dx, 2 dx, ...`` up to ``x_box + r`` (at least one),
    the grid of every grasp range. All three in the same unit."""
    return np.maximum(np.floor((np.asarray(x_box) + r) / dx + 1e-9).astype(int) + 1, 1)


def offsets(x_box, r, dx):
    """The object offsets ``x_c = 0, dx, 2 dx, ... <= x_box + r`` of a grasp range (a 1-D
    array; :func:`n_offsets` of them). All three in the same unit."""
    return offset_axis(int(n_offsets(x_box, r, dx)), dx)


def offset_axis(n, dx):
    """The first ``n`` offsets ``0, dx, 2 dx, ...``, rounded to 10 decimals so that grids
    built separately (a grasp range, a sweep's axis) compare equal."""
    return np.round(np.arange(n) * dx, 10)


def bounding_box(phi1_deg, phi2_deg, l=1.0):
    """Rest bounding box ``(x_box, y_box)`` of one finger: the tip position at rest."""
    p1 = np.radians(phi1_deg)
    p2 = np.radians(phi2_deg)
    _, _, tx, ty = forward_kinematics(p1, p1 + p2, l)
    return tx, ty


def phi2_for_aspect(phi1_deg, aspect):
    """Rest angle ``phi2`` (degrees) that gives ``y_box / x_box = aspect`` for a given ``phi1``.

    With equal links the tip lies at angle ``phi1 + phi2 / 2`` from the base, so
    ``aspect = tan(phi1 + phi2 / 2)`` and ``phi2 = 2 (atan(aspect) - phi1)``. The result may fall
    outside ``[0, 90]``; callers decide what to do with such cells.
    """
    return 2.0 * (np.degrees(np.arctan(np.asarray(aspect, dtype=float))) - np.asarray(phi1_deg))


@dataclass(frozen=True)
class Finger:
    """One compliant two-link finger (the other is its mirror image).

    Parameters
    ----------
    phi1, phi2 : float
        Spring rest angles in degrees, each in ``[0, 90]``: ``phi1`` of link 1 from the
        ``+x`` axis, ``phi2`` of link 2 relative to link 1.
    k_ratio : float
        Stiffness ratio ``k1 / k2``, in ``[1e-6, 1e6]``. Only the ratio changes the deflections.
    mu : float
        Coulomb friction coefficient (static = kinetic), in ``[0, 1000]``.
    length : float
        Link length ``l``, in ``[1e-9, 1e9]``, in any unit (metres for dimensional results).
        Object radius and position passed to :func:`grasplib.simulate` are in the same unit.
    k1 : float, optional
        Absolute base-joint stiffness in N m / rad, in ``[1e-12, 1e12]``. Only needed for
        forces in newtons; then ``k2 = k1 / k_ratio``. Normalised results never depend on it.

    Raises
    ------
    TypeError
        If a parameter is not a real number (``bool`` and ``str`` are not).
    ValueError
        If a parameter is not finite or outside its range (the message names it).
    """

    phi1: float
    phi2: float
    k_ratio: float = 0.1
    mu: float = 2.0
    length: float = 1.0
    k1: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "phi1", check_range("phi1 (degrees)", self.phi1, 0.0, 90.0))
        set_(self, "phi2", check_range("phi2 (degrees)", self.phi2, 0.0, 90.0))
        set_(self, "k_ratio", check_range("k_ratio (k1/k2)", self.k_ratio, *K_RATIO_RANGE))
        set_(self, "mu", check_positive("mu", self.mu, allow_zero=True, hi=MU_MAX))
        set_(self, "length", check_range("length (l)", self.length, *LENGTH_RANGE))
        if self.k1 is not None:
            set_(self, "k1", check_range("k1 (N m/rad)", self.k1, *K1_RANGE))

    # -- constructors -----------------------------------------------------------------------
    @classmethod
    def from_width(
        cls,
        phi1: float,
        aspect: float,
        k_ratio: float = 0.1,
        mu: float = 2.0,
        x_box: float = 1.0,
        k1: float | None = None,
    ) -> Finger:
        """Finger of the width parameterisation: ``phi1`` and ``aspect = y_box / x_box``.

        The link length is chosen so that the rest width is ``x_box`` (default 1, i.e. all
        lengths normalised by ``x_box``). Raises ``ValueError`` if the implied ``phi2`` is
        outside ``[0, 90]`` degrees.
        """
        phi1 = check_range("phi1 (degrees)", phi1, 0.0, 90.0)
        aspect = check_positive("aspect (y_box/x_box)", aspect, hi=ASPECT_MAX)
        x_box = check_range("x_box", x_box, *LENGTH_RANGE)
        phi2 = float(phi2_for_aspect(phi1, aspect))
        if phi2 < -1e-9 or phi2 > 90.0 + 1e-9:
            raise ValueError(
                f"aspect (y_box/x_box) = {aspect:g} with phi1 = {phi1:g} deg needs "
                f"phi2 = {phi2:.2f} deg, outside [0, 90]; {valid_aspects(phi1)}"
            )
        phi2 = min(max(phi2, 0.0), 90.0)
        unit_width = math.cos(math.radians(phi1)) + math.cos(math.radians(phi1 + phi2))
        length = x_box / unit_width if unit_width > 0 else math.inf
        if not LENGTH_RANGE[0] <= length <= LENGTH_RANGE[1]:
            raise ValueError(
                f"aspect (y_box/x_box) = {aspect:g} with phi1 = {phi1:g} deg and x_box = "
                f"{x_box:g} implies a link length of {length:.3g}, outside "
                f"[{LENGTH_RANGE[0]:g}, {LENGTH_RANGE[1]:g}] (the rest finger has almost no "
                "width): use a smaller aspect or another x_box"
            )
        return cls(phi1, phi2, k_ratio, mu, length=length, k1=k1)

    # -- derived quantities -----------------------------------------------------------------
    @property
    def k2(self) -> float | None:
        """Absolute middle-joint stiffness (N m / rad), or None when ``k1`` is not given."""
        return None if self.k1 is None else self.k1 / self.k_ratio

    @property
    def k_total(self) -> float | None:
        """Series stiffness ``k_T = k1 k2 / (k1 + k2)`` (N m / rad), or None (eq. 6)."""
        return None if self.k1 is None else float(series_stiffness(self.k1, self.k2))

    @property
    def x_box(self) -> float:
        """Rest width of the finger (tip x at rest), in units of ``length``."""
        return float(bounding_box(self.phi1, self.phi2, self.length)[0])

    @property
    def y_box(self) -> float:
        """Rest height of the finger (tip y at rest), in units of ``length``."""
        return float(bounding_box(self.phi1, self.phi2, self.length)[1])

    @property
    def aspect(self) -> float:
        """``y_box / x_box`` of the rest finger."""
        return self.y_box / self.x_box

    def forward(self, theta1=0.0, theta2=0.0):
        """Joint-2 and tip positions for deflections in degrees: ``(j2x, j2y, tx, ty)``."""
        q1 = np.radians(self.phi1 + np.asarray(theta1, dtype=float))
        q2 = q1 + np.radians(self.phi2 + np.asarray(theta2, dtype=float))
        return forward_kinematics(q1, q2, self.length)

    def inverse_tip(self, x2, y2):
        """Deflections ``(theta1, theta2, ok)`` in degrees that put the tip at ``(x2, y2)``."""
        q1, q2, ok = tip_inverse_kinematics(x2, y2, self.length)
        th1 = np.degrees(q1) - self.phi1
        th2 = np.degrees(q2 - q1) - self.phi2
        return th1, th2, ok


def _segment_candidates(ax, ay, q, xc, shape, l):
    """Highest centre heights at which the object on the line ``x = xc`` is tangent to the
    interior of the segment from ``A`` along angle ``q``; inner side (centre on the side of the
    inner normal) and outer side. Returns ``(y_inner, y_outer)``, ``-inf`` where not tangent
    inside the segment (the generic path of :func:`first_contact`, through the methods of any
    :class:`~grasplib.shapes.Shape`; :func:`grasplib.engine.approach._segment_candidate` is
    the compiled one).

    The object touches the line from the inner side with its support point of outward normal
    angle ``q`` (the normal points at the link) and from the outer side with that of
    ``q + pi``; the centre's signed distance from the line is then ``+support(q)`` or
    ``-support(q + pi)``, and the touching point must lie within the segment."""
    c, s = np.cos(q), np.sin(q)
    out = []
    for side in (1.0, -1.0):
        nu = q if side > 0 else q + np.pi
        h = shape.support(nu)
        with np.errstate(divide="ignore", invalid="ignore"):
            y = ay + (side * h + (xc - ax) * s) / c
        px, py = shape.point(shape.param_of_normal(nu), xc, y)
        with np.errstate(invalid="ignore"):
            foot = (px - ax) * c + (py - ay) * s
        valid = (np.abs(c) > 1e-12) & (foot >= 0.0) & (foot <= l) & np.isfinite(y)
        out.append(np.where(valid, y, -np.inf))
    return out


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


def _first_contact_generic(phi1, phi2, shape, xc, l, below):
    """:func:`first_contact` for a :class:`~grasplib.shapes.Shape` of another class, through
    its methods (the algorithm of :func:`grasplib.engine.approach.first_contact`, over
    arrays)."""
    probe = shape.support(np.zeros(()))
    phi1, phi2, xc, below, _ = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (phi1, phi2, xc, below, probe))
    )
    q1, q2 = phi1, phi1 + phi2
    j2x, j2y, tx, ty = forward_kinematics(q1, q2, l)
    zero = np.zeros_like(q1)
    l1_in, l1_out = _segment_candidates(zero, zero, q1, xc, shape, l)
    l2_in, l2_out = _segment_candidates(j2x, j2y, q2, xc, shape, l)
    with np.errstate(invalid="ignore"):
        v_tip, v_j2, v_o = (shape.drop_height(px, py, xc)
                            for px, py in ((tx, ty), (j2x, j2y), (zero, zero)))
    # order matters only for exact ties: interior tangency first
    cands = np.stack(np.broadcast_arrays(l1_in, v_tip, l2_in, v_j2, l1_out, l2_out, v_o))
    cands = np.where(cands <= below + 1e-12, cands, -np.inf)
    which = np.argmax(cands, axis=0)
    y0 = np.take_along_axis(cands, which[None], axis=0)[0]
    kind = np.array([K_LINK1, K_TIP, K_LINK2, K_JOINT2, K_OUTSIDE, K_OUTSIDE, K_OUTSIDE])[which]
    # a tip or elbow contact is graspable only with the object pressing the links' inner faces
    tip_out = ~_presses_inner_face(shape, q2, tx, ty, xc, y0)
    j2_out = ~(_presses_inner_face(shape, q1, j2x, j2y, xc, y0)
               & _presses_inner_face(shape, q2, j2x, j2y, xc, y0))
    kind = np.where((kind == K_TIP) & tip_out, K_OUTSIDE, kind)
    kind = np.where((kind == K_JOINT2) & j2_out, K_OUTSIDE, kind)
    kind = np.where(np.isfinite(y0), kind, K_NONE)
    return y0, kind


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

    A radius, a :class:`~grasplib.shapes.Circle`, :class:`~grasplib.shapes.Ellipse` or
    :class:`~grasplib.shapes.Superellipse` goes through the compiled
    :func:`grasplib.engine.approach.first_contact`, element by element; a shape of another
    class (a subclass included) through its own methods, with the same algorithm over arrays.
    """
    if isinstance(r, Shape) and type(r) not in (Circle, Ellipse, Superellipse):
        return _first_contact_generic(phi1, phi2, r, xc, l, below)
    sh = r._sh() if isinstance(r, Shape) else (0.0, r, r, 2.0)
    args = (phi1, phi2, *sh, xc, l, below)
    shp = np.broadcast_shapes(*(np.shape(v) for v in args))
    z = np.empty((len(args), *shp))
    for i, v in enumerate(args):
        z[i] = v
    n = math.prod(shp)
    y0, kind = np.empty(n), np.empty(n, dtype=np.int64)
    map_first_contact(z.reshape(len(args), n), y0, kind)
    return y0.reshape(shp)[()], kind.reshape(shp)
