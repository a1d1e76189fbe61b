"""The finger against the object, for one grasp: kinematics, clearances and the grasp rules.

Compiled scalar functions (:func:`grasplib._jit.jit`) shared by the contact cases
(:mod:`grasplib.engine.cases`), the travel loop (:mod:`grasplib.engine.travel`) and, mapped over
arrays, the public helpers of :mod:`grasplib.contact`. Conventions of :mod:`grasplib.geometry`:
radians, lengths in the link length ``l`` or any one unit; the object is a shape tuple
``sh = (kind, a, b, n)`` of :mod:`grasplib.engine.objects` (a circle of radius ``r`` is
``(0, r, r, 2)``, for which the closed forms are used).

Scalar forms of numpy's elementwise rules (``_max`` is ``np.maximum``: NaN if either is NaN,
..., from :mod:`grasplib.engine.objects`) keep the results those of the array formulas.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from .objects import (
    CIRCLE,
    _clip,
    _fmin,
    _max,
    distance,
    normal_angle,
    param_of_normal,
    param_of_point,
    point,
    ring_angle,
    support,
    tangent_from,
)

__all__ = ["HALF_PI", "TWO_POINT_TOL", "wrap", "tip_ik", "limit_margin", "at_limit",
           "boundary_param", "normal_of", "normal_at", "line_contact_param", "link1_margin",
           "link1_gap", "link2_penetrates", "encloses", "enclosure_angle", "wrap_pose",
           "wrap_test", "elbow_branch", "elbow_angle", "seg_dist", "segment_clearance"]

HALF_PI = 0.5 * np.pi
#: Two-point contact counts from a clearance of ``-TWO_POINT_TOL l`` (round-off of a tangency).
TWO_POINT_TOL = 1e-10
_NAN = np.nan
#: True as a numpy boolean: numba compiles a callee once for it, not once per literal.
_YES = np.bool_(True)


# -- angles ------------------------------------------------------------------------------

@jit
def wrap(a):
    """:func:`grasplib.geometry.wrap_angle`: ``a`` reduced to ``(-pi, pi]``.

    ``np.mod(x, 2 pi)`` is ``x`` itself for ``0 < x < 2 pi`` and ``x + 2 pi`` for
    ``-2 pi < x < 0`` (numpy's rule: the remainder of ``fmod``, exact there, takes the
    divisor's sign), ``+0`` for ``x = 0``: those cases, nearly all of them, skip the call."""
    x = np.pi - a
    m = 2.0 * np.pi
    if 0.0 < x < m:
        return np.pi - x
    if -m < x < 0.0:
        return np.pi - (x + m)
    if x == 0.0:
        return np.pi - 0.0
    return np.pi - np.mod(x, m)


# -- the finger ------------------------------------------------------------------------------

@jit
def tip_ik(x2, y2, l, elbow):
    """:func:`grasplib.geometry.tip_inverse_kinematics`: ``(q1, q2, reachable)``."""
    cg = (x2 * x2 + y2 * y2) / (2.0 * l * l) - 1.0
    ok = (cg <= 1.0) and (cg >= -1.0)
    gamma = elbow * np.arccos(_clip(cg, -1.0, 1.0))
    q1 = np.arctan2(y2, x2) - 0.5 * gamma
    return q1, q1 + gamma, ok


@jit
def limit_margin(q1, q2, face):
    """Signed clearance from the deflection limit (negative beyond it): ``q1``, and with the
    rule ``face`` also the tip height over the face and ``pi/2 - q1`` (a NaN part left out)."""
    m = q1
    if face:
        m = _fmin(_fmin(m, np.sin(q1) + np.sin(q2)), HALF_PI - q1)
    return m


@jit
def at_limit(q1, q2, face):
    """True beyond the deflection limit (:func:`limit_margin` below 0)."""
    return limit_margin(q1, q2, face) < 0.0


@jit
def elbow_branch(q1, xc, cy):
    """Branch sign (+1 or -1) of :func:`elbow_angle` that contains the link-1 angle ``q1``."""
    return 1.0 if q1 >= np.arctan2(cy, xc) else -1.0


@jit
def elbow_angle(xc, l, cy, dist, branch):
    """Link-1 angle that puts joint 2 at distance ``dist`` from the point ``(xc, cy)``."""
    rc = np.hypot(xc, cy)
    m = (rc * rc + l * l - dist * dist) / (2.0 * l * rc)
    return np.arctan2(cy, xc) + branch * np.arccos(m)


# -- the object as the finger meets it --------------------------------------------------------

@jit
def boundary_param(sh, px, py, cx, cy):
    """Boundary parameter on the ray from the centre through ``P`` (the circle's contact
    angle ``arctan2(px - cx, cy - py)``)."""
    if sh[0] == CIRCLE:
        return np.arctan2(px - cx, cy - py)
    return param_of_point(sh, px, py, cx, cy)


@jit
def normal_of(sh, t):
    """Outward normal angle at boundary parameter ``t`` (``t`` itself on a circle)."""
    if sh[0] == CIRCLE:
        return t
    return normal_angle(sh, t)


@jit
def normal_at(sh, px, py, cx, cy):
    """Outward normal angle of the boundary point on the ray from the centre through ``P``."""
    return normal_of(sh, boundary_param(sh, px, py, cx, cy))


@jit
def line_contact_param(sh, q):
    """Boundary parameter where a line of direction ``q`` (object on its left) touches it."""
    if sh[0] == CIRCLE:
        return q
    return param_of_normal(sh, q)


@jit
def _line_offsets(sh, jx, jy, q, cx, cy):
    """For the line through ``J`` of direction ``q``: the object's clearance from it and the
    position along the line of the object's point nearest to it (any shape)."""
    c, sn = np.cos(q), np.sin(q)
    d = -(cx - jx) * sn + (cy - jy) * c
    nu = q if d >= 0.0 else q + np.pi
    px, py = point(sh, param_of_normal(sh, nu), cx, cy)
    return abs(d) - support(sh, nu), (px - jx) * c + (py - jy) * sn


@jit
def segment_clearance(sh, jx, jy, q, cx, cy, l):
    """The object against the segment from ``J`` along angle ``q`` (length ``l``):
    ``(gap, foot, side)``, the clearance from the segment's interior (``inf`` where the foot
    of the object's nearest point lies outside it), that foot's position along the segment,
    and ``side`` +1 with the object on the segment's left (the finger's inner side), else -1."""
    d = -(cx - jx) * np.sin(q) + (cy - jy) * np.cos(q)
    gap, foot = _line_offsets(sh, jx, jy, q, cx, cy)
    inside = foot > 0.0 and foot < l
    return (gap if inside else np.inf), foot, (1.0 if d >= 0.0 else -1.0)


@jit
def link1_margin(q1, cx, cy, sh, l):
    """Signed clearance of the object from the interior of link 1 in units of ``l`` (negative:
    two-point contact; 1 where the nearest point's foot lies outside the link)."""
    if sh[0] != CIRCLE:
        gap, foot = _line_offsets(sh, 0.0, 0.0, q1, cx, cy)
        if foot >= 0.0 and foot <= l:
            return (gap + TWO_POINT_TOL * l) / l
        return 1.0
    r = sh[1]
    d = -cx * np.sin(q1) + cy * np.cos(q1)
    t = cx * np.cos(q1) + cy * np.sin(q1)
    if t >= 0.0 and t <= l:
        return (abs(d) - (r - TWO_POINT_TOL * l)) / l
    return 1.0


@jit
def link1_gap(q1, cx, cy, sh, l):
    """Clearance between the object and the interior of link 1 (``inf`` where the foot of its
    nearest point lies outside the link)."""
    if sh[0] != CIRCLE:
        gap, foot = _line_offsets(sh, 0.0, 0.0, q1, cx, cy)
        return gap if (foot >= 0.0 and foot <= l) else np.inf
    d = -cx * np.sin(q1) + cy * np.cos(q1)
    t = cx * np.cos(q1) + cy * np.sin(q1)
    return abs(d) - sh[1] if (t >= 0.0 and t <= l) else np.inf


@jit
def link2_penetrates(q1, q2, cx, cy, sh, l):
    """True where the object overlaps link 2 away from joint 2."""
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    if sh[0] != CIRCLE:
        gap, foot = _line_offsets(sh, j2x, j2y, q2, cx, cy)
        tx, ty = j2x + l * np.cos(q2), j2y + l * np.sin(q2)
        tip_in = distance(sh, tx, ty, cx, cy) < -TWO_POINT_TOL * l
        return ((foot > 0.0 and foot <= l and gap < -TWO_POINT_TOL * l)
                or (foot > l and tip_in))
    r = sh[1]
    dx, dy = cx - j2x, cy - j2y
    t = dx * np.cos(q2) + dy * np.sin(q2)
    d = -dx * np.sin(q2) + dy * np.cos(q2)
    tip_d = np.hypot(cx - j2x - l * np.cos(q2), cy - j2y - l * np.sin(q2))
    inner = t > 0.0 and t <= l and abs(d) < r - TWO_POINT_TOL * l
    return inner or (t > l and tip_d < r - TWO_POINT_TOL * l)


@jit
def enclosure_angle(q1, tx, ty, cx, cy, sh, by_normal):
    """Angle ``alpha_T`` of the second point of the enclosure test, unwrapped
    counter-clockwise from ``alpha_1 = q1`` (the normal at the boundary point on the ray
    from the centre if ``by_normal``, else the circle's contact angle)."""
    if by_normal:
        a_t = normal_at(sh, tx, ty, cx, cy)
    else:
        a_t = np.arctan2(tx - cx, cy - ty)
    return q1 + np.mod(a_t - q1, 2.0 * np.pi)


@jit
def encloses(q1, tx, ty, cx, cy, sh):
    """Enclosure test at two-point contact: ``alpha_1 < 90 deg < alpha_T`` (mirror symmetry)."""
    a_t = enclosure_angle(q1, tx, ty, cx, cy, sh, _YES)
    return q1 < HALF_PI and a_t > HALF_PI


@jit
def wrap_pose(q1, cx, cy, sh, l):
    """Where link 2 stops when joint 2 is actuated with link 1 held at ``q1``:
    ``(q2, reaches, tangent, tangent_len)`` (see :func:`grasplib.contact.wrap_pose`)."""
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    if sh[0] != CIRCLE:
        q_tan, tangent_len, _ = tangent_from(sh, j2x, j2y, cx, cy)
        q_tip = ring_angle(sh, j2x, j2y, l, cx, cy, -1.0)
        reach = distance(sh, j2x, j2y, cx, cy) <= l
        tangent = tangent_len <= l
        return (q_tan if tangent else q_tip), reach, tangent, tangent_len
    r = sh[1]
    dx, dy = cx - j2x, cy - j2y
    dist = np.hypot(dx, dy)
    beta = np.arctan2(dy, dx)
    reach = dist - r <= l
    tangent_len = np.sqrt(_max(dist * dist - r * r, 0.0))
    q_tan = beta - np.arcsin(_clip(r / dist, -1.0, 1.0))
    q_tip = beta - np.arccos(_clip((l * l + dist * dist - r * r) / (2 * l * dist), -1.0, 1.0))
    tangent = tangent_len <= l
    return (q_tan if tangent else q_tip), reach, tangent, tangent_len


@jit
def wrap_test(q1, cx, cy, sh, l, at_tip):
    """Link-1 contact rule: actuate joint 2 until link 2 meets the object, then the enclosure
    test with the tip of link 2 (``at_tip``) or the point where it touches."""
    q2, reach, tangent, tangent_len = wrap_pose(q1, cx, cy, sh, l)
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    if at_tip:
        px, py = j2x + l * np.cos(q2), j2y + l * np.sin(q2)
    else:
        s = tangent_len if tangent else l
        px, py = j2x + s * np.cos(q2), j2y + s * np.sin(q2)
    return reach and encloses(q1, px, py, cx, cy, sh)


@jit
def seg_dist(px, py, ax, ay, bx, by):
    """Distance from the point P to the segment AB."""
    dx, dy = bx - ax, by - ay
    t = _clip(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    return np.hypot(px - ax - t * dx, py - ay - t * dy)
