"""Contact cases of one finger against the fixed circle: geometry, torque balance, events.

Every function here is vectorised over a batch of grasps (1-D arrays, one entry per grasp) and
works in radians with the conventions of :mod:`grasplib.geometry`. Each contact case reduces to
a closed form or to a small system per grasp, solved by a vectorised Newton iteration:

* ``tip_stick``: no unknown, the tip is fixed to a material point of the object; closed form
  (tip inverse kinematics, then a 2x2 solve for the forces).
* ``tip_slide``: ``(theta1, theta2, alpha, f_N)``; a 4-D Newton iteration from the previous
  state, regular for a straight finger too (where the tip's inverse kinematics is not).
* ``link2``: the link-1 angle ``q1`` (link 2 tangent to the circle); Newton in ``q1``, or in
  the contact position ``s`` near joint 2 (each is regular where the other is singular).
* ``joint2``: no unknown, the elbow lies on the circle and ``theta2 = 0``; closed form.
* ``link1``: no unknown, link 1 tangent to the circle and ``theta2 = 0``; closed form.

The object pushes the finger along its outward normal ``n_f = (sin alpha, -cos alpha)``; the
friction force on the finger is ``-f_T t`` with ``t = (cos alpha, sin alpha)``. Spring torques
are ``-k_i theta_i``, so equilibrium means *contact torque about joint i = k_i theta_i*.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from .codes import Case, Event, labels
from .geometry import tip_inverse_kinematics, wrap_angle
from .shapes import Circle, Shape, as_shape

__all__ = [
    "CASES",
    "EVENTS",
    "Params",
    "Eval",
    "evaluate",
    "encloses",
    "enclosure_angles",
    "wrap_pose",
    "wrap_test",
    "solve_tip_slide",
    "TipSlideState",
    "tip_slide_state",
    "contact_angle",
    "solve_tip_slide_from_rest",
    "tip_slide_valid",
    "at_limit",
    "link1_penetrates",
    "link1_gap",
    "elbow_branch",
    "link2_at_angle",
    "link2_normal_force",
    "two_point_state",
    "link2_penetrates",
    "torque_residuals",
]

#: Contact-case names (index = code used in the arrays).
CASES = labels(Case)
TS, TK, L2, J2, L1 = Case

#: Event names (index = code, see :class:`grasplib.codes.Event`); 0 means no event.
EVENTS = labels(Event)
(E_NONE, E_SLIP, E_PULL, E_SEPARATE, E_LIMIT, E_TWO_POINT,
 E_TO_L2, E_TO_J2, E_TO_TK, E_SLID_OFF, E_TO_L1, E_WRAP_OK, E_FOLD, E_LOCK) = Event

HALF_PI = 0.5 * np.pi
TWO_POINT_TOL = 1e-10


@dataclass
class Params:
    """Per-grasp constants of a batch (1-D arrays). Angles in radians.

    ``y0`` is the object-centre height at first contact, so the centre is at
    ``(xc, y0 - y)`` after a travel ``y``. ``elbow`` (+1 or -1) is the sign of the joint-2
    angle ``gamma`` of a tip contact: +1 (the finger bends inwards) unless a straight finger
    (``phi2 = 0``) is struck at its tip by a force that opens joint 2.
    """

    phi1: np.ndarray
    phi2: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    mu: np.ndarray
    r: np.ndarray
    xc: np.ndarray
    l: np.ndarray
    y0: np.ndarray
    elbow: np.ndarray | None = None
    #: the object (a :class:`grasplib.shapes.Shape` with per-grasp parameters); default a
    #: circle of radius ``r``. For other shapes ``r`` is their half-width (a size scale).
    shape: Shape | None = None

    def __post_init__(self) -> None:
        if self.elbow is None:
            self.elbow = np.ones_like(self.xc)
        if self.shape is None:
            self.shape = Circle.unchecked(r=self.r)

    def take(self, idx) -> Params:
        """The sub-batch ``idx`` (integer indices or a boolean mask)."""
        return Params(*(getattr(self, name)[idx] for name in _PARAM_FIELDS),
                      shape=self.shape.take(idx))

    @property
    def circle(self) -> bool:
        """True if the object is the paper's circle (the closed-form case solvers apply)."""
        return type(self.shape) is Circle


_PARAM_FIELDS = tuple(f.name for f in fields(Params) if f.name != "shape")


@dataclass
class Eval:
    """A solved equilibrium for a sub-batch: angles, contact point, forces, triggered event."""

    ok: np.ndarray
    u: np.ndarray
    q1: np.ndarray
    q2: np.ndarray
    px: np.ndarray
    py: np.ndarray
    alpha: np.ndarray
    fN: np.ndarray
    fT: np.ndarray
    fR: np.ndarray
    event: np.ndarray
    branch: np.ndarray
    #: distance from the nearest event, dimensionless (lengths / l, forces * l / k2, angles
    #: in rad), clipped to [-1, 1]: positive where no event is triggered, <= 0 where one is;
    #: continuous for the continuous events, so a root finder can locate them
    margin: np.ndarray


def contact_angle(px, py, cx, cy):
    """Angle ``alpha`` of a point of the circle about its centre (see module docstring)."""
    return np.arctan2(px - cx, cy - py)


# -- the object: primitives for any shape (closed forms for the circle) ---------------------

def boundary_param(shape, px, py, cx, cy):
    """Parameter ``t`` of the boundary point on the ray from the centre through ``P`` (for
    the circle its contact angle, :func:`contact_angle`)."""
    if type(shape) is Circle:
        return contact_angle(px, py, cx, cy)
    return shape.param_of_point(px, py, cx, cy)


def normal_of(shape, t):
    """Angle of the outward normal at boundary parameter ``t`` (``t`` itself for a circle)."""
    return t if type(shape) is Circle else shape.normal_angle(t)


def normal_at(shape, px, py, cx, cy):
    """Outward normal angle of the boundary point on the ray from the centre through ``P``."""
    return normal_of(shape, boundary_param(shape, px, py, cx, cy))


def line_contact_param(shape, q):
    """Boundary parameter where a line of direction ``q``, with the object on its left,
    touches it (the support point of normal angle ``q``; ``q`` itself for a circle)."""
    return q if type(shape) is Circle else shape.param_of_normal(q)


def _line_offsets(shape, jx, jy, q, cx, cy):
    """For the line through ``J`` of direction ``q``: the object's clearance from it (on the
    side of its centre) and the position, along the line from ``J``, of the object's point
    nearest to it. Any shape (the circle has the closed forms of :func:`link1_margin`)."""
    c, sn = np.cos(q), np.sin(q)
    d = -(cx - jx) * sn + (cy - jy) * c  # the centre's signed distance, left positive
    nu = np.where(d >= 0.0, q, q + np.pi)  # outward normal of the nearest point
    px, py = shape.point(shape.param_of_normal(nu), cx, cy)
    return np.abs(d) - shape.support(nu), (px - jx) * c + (py - jy) * sn


def at_limit(q1, q2, l, rule="face"):
    """The deflection limit: the finger is pushed against the robot or the other finger.

    ``rule='link1'``: link 1 lies flat on the robot's face (``q1 < 0``, the paper's
    ``phi1 + theta1 = 0``). ``rule='face'`` (default) adds the two other ways a finger whose
    middle joint is much softer than its base can run into the gripper: the tip swung behind
    the face (``y_tip < 0``), or link 1 turned past the centreline (``q1 > 90 deg``), where it
    meets its mirror image, the other finger (the model assumes the fingers never touch).
    ``l`` is not needed (the tip height is compared with 0).
    """
    return limit_margin(q1, q2, rule) < 0.0


def limit_margin(q1, q2, rule="face"):
    """Signed clearance from the deflection limit of :func:`at_limit` (negative beyond it):
    the least of ``q1`` (rad), the tip height over the face (units of ``l``) and
    ``pi/2 - q1``; a NaN part is left out, as a test that fails."""
    m = q1
    if rule == "face":
        m = np.fmin(np.fmin(m, np.sin(q1) + np.sin(q2)), HALF_PI - q1)
    return m


def link1_margin(q1, cx, cy, r, l):
    """Signed clearance of :func:`link1_penetrates` in units of ``l`` (negative: two-point
    contact; 1 where the foot of the object's nearest point lies outside the link). ``r``
    is the circle's radius or a :class:`~grasplib.shapes.Shape`."""
    shape = as_shape(r)
    if type(shape) is not Circle:
        gap, foot = _line_offsets(shape, 0.0, 0.0, q1, cx, cy)
        inside = (foot >= 0.0) & (foot <= l)
        return np.where(inside, (gap + TWO_POINT_TOL * l) / l, 1.0)
    r = shape.r
    d = -cx * np.sin(q1) + cy * np.cos(q1)
    t = cx * np.cos(q1) + cy * np.sin(q1)
    inside = (t >= 0.0) & (t <= l)
    return np.where(inside, (np.abs(d) - (r - TWO_POINT_TOL * l)) / l, 1.0)


def _margin(*parts):
    """Smallest of the event clearances, clipped to [-1, 1] (NaN stays NaN)."""
    with np.errstate(invalid="ignore"):
        return np.clip(np.minimum.reduce(np.broadcast_arrays(*parts)), -1.0, 1.0)


def link1_penetrates(q1, cx, cy, r, l):
    """True where the circle overlaps the interior of link 1 (two-point contact)."""
    return link1_margin(q1, cx, cy, r, l) < 0.0


def link1_gap(q1, cx, cy, r, l):
    """Clearance between the object and the interior of link 1 (``inf`` where the foot of
    its nearest point lies outside the link); ``r`` a radius or a shape."""
    shape = as_shape(r)
    if type(shape) is not Circle:
        gap, foot = _line_offsets(shape, 0.0, 0.0, q1, cx, cy)
        return np.where((foot >= 0.0) & (foot <= l), gap, np.inf)
    r = shape.r
    d = -cx * np.sin(q1) + cy * np.cos(q1)
    t = cx * np.cos(q1) + cy * np.sin(q1)
    return np.where((t >= 0.0) & (t <= l), np.abs(d) - r, np.inf)


def link2_penetrates(q1, q2, cx, cy, r, l):
    """True where the object overlaps link 2 away from joint 2 (used during link-1 travel);
    ``r`` a radius or a shape."""
    shape = as_shape(r)
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    if type(shape) is not Circle:
        gap, foot = _line_offsets(shape, j2x, j2y, q2, cx, cy)
        tx, ty = j2x + l * np.cos(q2), j2y + l * np.sin(q2)
        tip_in = shape.distance(tx, ty, cx, cy) < -TWO_POINT_TOL * l
        return (((foot > 0.0) & (foot <= l) & (gap < -TWO_POINT_TOL * l))
                | ((foot > l) & tip_in))
    r = shape.r
    dx, dy = cx - j2x, cy - j2y
    t = dx * np.cos(q2) + dy * np.sin(q2)
    d = -dx * np.sin(q2) + dy * np.cos(q2)
    tip_d = np.hypot(cx - j2x - l * np.cos(q2), cy - j2y - l * np.sin(q2))
    inner = (t > 0.0) & (t <= l) & (np.abs(d) < r - TWO_POINT_TOL * l)
    return inner | ((t > l) & (tip_d < r - TWO_POINT_TOL * l))


def enclosure_angles(q1, tx, ty, cx, cy, shape=None):
    """The two contact angles of the enclosure test and its verdict.

    The link-1 contact lies at angle ``alpha_1 = q1`` on the circle; the second point (tip) at
    ``alpha_T``, unwrapped counter-clockwise from ``alpha_1``. With the mirrored contacts of the
    other finger the four points span more than 180 degrees iff ``alpha_1 < 90 < alpha_T``.
    Returns ``(alpha_1, alpha_T, ok)`` (radians). For another ``shape`` the angles are those
    of the outward normals (``q1`` is the normal at a link-1 contact; the tip is taken to the
    boundary along the ray from the centre): the same test then says that the contact
    normals, mirrored, hold the object against every translation.
    """
    a_t = contact_angle(tx, ty, cx, cy) if shape is None else normal_at(shape, tx, ty, cx, cy)
    a_t = q1 + np.mod(a_t - q1, 2.0 * np.pi)
    return q1, a_t, (q1 < HALF_PI) & (a_t > HALF_PI)


def encloses(q1, tx, ty, cx, cy, shape=None):
    """Enclosure test at two-point contact (mirror symmetry about the vertical through C),
    see :func:`enclosure_angles`."""
    return enclosure_angles(q1, tx, ty, cx, cy, shape)[2]


def wrap_pose(q1, cx, cy, r, l=1.0):
    """Where link 2 stops when joint 2 is actuated with link 1 held at ``q1``.

    Link 2 turns counter-clockwise about joint 2 until it touches the circle: on the far
    tangent line from joint 2 if that tangent is no longer than the link, else with its tip.
    Returns ``(q2, reaches, tangent, tangent_len)``: the absolute angle of link 2 (radians),
    whether link 2 reaches the object at all, whether it stops on the tangent, and the
    length of that tangent (the contact's distance from joint 2 when it does). ``r`` is the
    circle's radius or a shape.
    """
    shape = as_shape(r)
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    if type(shape) is not Circle:
        q_tan, tangent_len, _ = shape.tangent_from(j2x, j2y, cx, cy)
        q_tip = shape.ring_angle(j2x, j2y, l, cx, cy, -1.0)
        reach = shape.distance(j2x, j2y, cx, cy) <= l
        tangent = tangent_len <= l
        return np.where(tangent, q_tan, q_tip), reach, tangent, tangent_len
    r = shape.r
    dx, dy = cx - j2x, cy - j2y
    dist = np.hypot(dx, dy)
    beta = np.arctan2(dy, dx)
    reach = dist - r <= l
    tangent_len = np.sqrt(np.maximum(dist * dist - r * r, 0.0))
    with np.errstate(invalid="ignore"):
        q_tan = beta - np.arcsin(np.clip(r / dist, -1.0, 1.0))
        q_tip = beta - np.arccos(np.clip((l * l + dist * dist - r * r) / (2 * l * dist), -1, 1))
    tangent = tangent_len <= l
    return np.where(tangent, q_tan, q_tip), reach, tangent, tangent_len


def wrap_test(q1, cx, cy, r, l, point="tip"):
    """Link-1 contact rule: actuate joint 2 (link 1 held) until link 2 meets the object
    (:func:`wrap_pose`) and apply the enclosure test. ``point='tip'`` tests the tip of the
    turned link (default), ``point='contact'`` the point where link 2 touches. Returns a bool
    array.
    """
    q2, reach, tangent, tangent_len = wrap_pose(q1, cx, cy, r, l)
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    if point == "tip":
        px, py = j2x + l * np.cos(q2), j2y + l * np.sin(q2)
    else:
        s = np.where(tangent, tangent_len, l)
        px, py = j2x + s * np.cos(q2), j2y + s * np.sin(q2)
    return reach & encloses(q1, px, py, cx, cy, as_shape(r))


# -- residuals and Newton -------------------------------------------------------------------

#: Newton gives up on an entry whose residual has not halved in this many iterations: it
#: circles a fold with no root nearby (converging entries halve it at every iteration)
STALL_ITERATIONS = 5


def _stalled(best, since, fabs, full=True):
    """Update each entry's best residual ``best`` and the iterations ``since`` it last halved
    for the new residual sizes ``fabs``; returns ``(best, since, stalled)``. ``full`` weighs
    each iteration: 1 where the last step was the full Newton step, less (or 0) where it was
    clipped (a clipped step need not halve the residual)."""
    halved = fabs < 0.5 * best
    best = np.where(halved, fabs, best)
    since = np.where(halved, 0, since + full)
    return best, since, since >= STALL_ITERATIONS


def _newton(fun, p, y, extra, u0, tol=1e-12, maxit=25, du_max=0.25, backtracks=4):
    """Vectorised scalar Newton iteration with a forward-difference slope and backtracking.

    ``fun(u, p, y, extra)`` returns the residuals for a sub-batch (``p`` a :class:`Params`,
    ``y`` the travel, ``extra`` the case's branch or slip-direction array); it is NaN where
    ``u`` leaves the domain of the case's geometry. A step whose residual is not finite, or
    clearly larger than the current one, is halved up to ``backtracks`` times. Converged
    entries leave the working set, so late iterations are cheap. Returns ``(u, ok)``.
    """
    u = np.array(u0, dtype=float)
    ok = np.zeros(u.shape, dtype=bool)
    live = np.arange(u.size)
    f = fun(u, p, y, extra)
    best, since = np.full(u.size, np.inf), np.zeros(u.size, dtype=int)
    eps = 1e-7
    for _ in range(maxit):
        conv = np.abs(f) < tol
        ok[live[conv]] = True
        best, since, stalled = _stalled(best, since, np.abs(f))
        keep = ~conv & np.isfinite(f) & ~stalled
        if not keep.all():
            live, f, p, y, extra = live[keep], f[keep], p.take(keep), y[keep], extra[keep]
            best, since = best[keep], since[keep]
        if live.size == 0:
            break
        ul = u[live]
        df = fun(ul + eps, p, y, extra) - f
        back = ~np.isfinite(df)  # the forward point left the case's domain
        if back.any():
            df[back] = f[back] - fun(ul[back] - eps, p.take(back), y[back], extra[back])
        with np.errstate(divide="ignore", invalid="ignore"):  # a flat slope: the full step
            step = np.clip(-f * eps / df, -du_max, du_max)
        # at round-off level a steep residual cannot get below tol, but the step vanishes
        flat = (np.abs(step) <= 1e-12 * np.maximum(1.0, np.abs(ul))) & (np.abs(f) < 1e-10)
        ok[live[flat]] = True
        keep = np.isfinite(step) & ~flat
        if not keep.all():
            live, f, p, y, extra = live[keep], f[keep], p.take(keep), y[keep], extra[keep]
            ul, step, best, since = ul[keep], step[keep], best[keep], since[keep]
        if live.size == 0:
            break
        fn = fun(ul + step, p, y, extra)
        for _ in range(backtracks):
            bad = ~(np.abs(fn) <= 2.0 * np.abs(f) + 1e-12)
            if not bad.any():
                break
            step[bad] *= 0.5
            fn[bad] = fun(ul[bad] + step[bad], p.take(bad), y[bad], extra[bad])
        u[live] = ul + step
        f = fn
    if live.size:
        ok[live[np.abs(f) < tol]] = True
    return u, ok


class TipSlideState(NamedTuple):
    """A sliding tip placed on the circle at contact angle ``alpha`` (see
    :func:`tip_slide_state`). Angles in radians, lengths in ``l``."""

    px: np.ndarray  #: tip position
    py: np.ndarray
    q1: np.ndarray  #: absolute link angles (the tip's inverse kinematics, its elbow branch)
    q2: np.ndarray
    theta1: np.ndarray  #: spring deflections
    theta2: np.ndarray
    rho: np.ndarray  #: distance of the tip from the base joint
    a1: np.ndarray  #: lever factors of the contact force about joints 1 and 2 (per f_N)
    a2: np.ndarray
    res: np.ndarray  #: joint-1 torque balance with f_N eliminated (k2 units; NaN out of reach)


def tip_slide_state(p, y, alpha, sigma, eq5="derived") -> TipSlideState:
    """The finger with its tip on the circle at angle ``alpha``, sliding in direction
    ``sigma``: link angles by inverse kinematics, lever factors and the torque residual whose
    root is a sliding equilibrium (used to follow a sliding tip past a fold)."""
    cy = p.y0 - y
    if p.circle:
        px = p.xc + p.r * np.sin(alpha)
        py = cy - p.r * np.cos(alpha)
    else:
        px, py = p.shape.point(alpha, p.xc, cy)
    nu = normal_of(p.shape, alpha)  # the force's direction (alpha itself on a circle)
    rho = np.hypot(px, py)
    q1, q2, reach = tip_inverse_kinematics(px, py, p.l, p.elbow)
    q1, q2 = np.where(reach, q1, np.nan), np.where(reach, q2, np.nan)
    psi = np.arctan2(py, px)
    th1, th2 = q1 - p.phi1, q2 - q1 - p.phi2
    b2 = -nu if eq5 == "derived" else nu
    a2 = np.cos(q2 + b2) - sigma * p.mu * np.sin(q2 + b2)
    a1 = np.cos(psi - nu) - sigma * p.mu * np.sin(psi - nu)
    res = (p.k2 * th2 * rho * a1 - p.k1 * th1 * p.l * a2) / (p.k2 * p.l)
    return TipSlideState(px, py, q1, q2, th1, th2, rho, a1, a2, res)


def elbow_branch(q1, xc, cy):
    """Branch sign (+1 or -1) of :func:`_elbow_angle` that contains the link-1 angle ``q1``."""
    return np.where(q1 >= np.arctan2(cy, xc), 1.0, -1.0)


def _elbow_angle(p, cy, dist, branch):
    """Link-1 angle that puts joint 2 at distance ``dist`` from the object centre."""
    rc = np.hypot(p.xc, cy)
    m = (rc * rc + p.l * p.l - dist * dist) / (2.0 * p.l * rc)
    with np.errstate(invalid="ignore"):
        return np.arctan2(cy, p.xc) + branch * np.arccos(m)


def _link2_state(p, y, s, branch):
    """Link 2 tangent to the circle with the contact at distance ``s`` from joint 2.

    The centre is then at ``J2 + s u2 + r n2``, so joint 2 lies at distance
    ``sqrt(s^2 + r^2)`` from it: a closed form for ``q1`` (branch ``branch``) and ``q2``.
    The residual is the joint-1 torque balance multiplied by ``s`` (``s k1 theta1 - k2
    theta2 lever``, in units of ``k2``): smooth through ``s = 0``, where the contact passes
    to the joint-2 vertex, instead of having a pole there.
    """
    cy = p.y0 - y
    q1 = _elbow_angle(p, cy, np.hypot(s, p.r), branch)
    j2x, j2y = p.l * np.cos(q1), p.l * np.sin(q1)
    q2 = np.arctan2(cy - j2y, p.xc - j2x) - np.arctan2(p.r, s)
    gamma = wrap_angle(q2 - q1)
    th1, th2 = q1 - p.phi1, gamma - p.phi2
    lever = p.l * np.cos(gamma) + s + p.mu * p.l * np.sin(gamma)
    res = (s * p.k1 * th1 - p.k2 * th2 * lever) / p.k2
    with np.errstate(divide="ignore", invalid="ignore"):
        fN = -p.k2 * th2 / s
    return j2x, j2y, q1, q2, fN, res


def link2_normal_force(p, q1, q2, s):
    """Normal force of a link-2 contact at distance ``s`` from joint 2.

    Either torque balance gives it: joint 2, ``f_N = -k2 theta2 / s``, or joint 1,
    ``f_N = -k1 theta1 / lever`` with ``lever = l (cos gamma + mu sin gamma) + s``. Each is
    0/0 where its lever vanishes (the contact at joint 2; the resultant through the base), so
    the form with the longer lever is used.
    """
    gamma = wrap_angle(q2 - q1)
    lever = p.l * (np.cos(gamma) + p.mu * np.sin(gamma)) + s
    th1, th2 = q1 - p.phi1, gamma - p.phi2
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(s) >= np.abs(lever), -p.k2 * th2 / s, -p.k1 * th1 / lever)


def _link2_residual_slope(p, y, q1):
    """The residual of :func:`link2_at_angle` and its derivative in ``q1``: ``(res, d res /
    d q1)``, both in ``k2`` units (NaN where joint 2 is inside the circle)."""
    cy = p.y0 - y
    c1, s1 = np.cos(q1), np.sin(q1)
    dx, dy = p.xc - p.l * c1, cy - p.l * s1
    ddx, ddy = p.l * s1, -p.l * c1  # d(dx, dy) / d q1
    dist2 = dx * dx + dy * dy
    dist = np.sqrt(dist2)
    ddist = (dx * ddx + dy * ddy) / dist
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.sqrt(dist2 - p.r * p.r)
        q2 = np.arctan2(dy, dx) - np.arcsin(p.r / dist)
        dq2 = (dx * ddy - dy * ddx) / dist2 + p.r * ddist / (dist * s)
        ds = dist * ddist / s
    gamma = wrap_angle(q2 - q1)
    dgamma = dq2 - 1.0
    th1, th2 = q1 - p.phi1, gamma - p.phi2
    cg, sg = np.cos(gamma), np.sin(gamma)
    lever = p.l * cg + s + p.mu * p.l * sg
    dlever = p.l * (p.mu * cg - sg) * dgamma + ds
    with np.errstate(invalid="ignore", divide="ignore"):
        fN = -p.k2 * th2 / s
        dfN = -p.k2 * (dgamma * s - th2 * ds) / (s * s)
    return (p.k1 * th1 + fN * lever) / p.k2, (p.k1 + dfN * lever + fN * dlever) / p.k2


def _newton_slope(fun, p, y, u0, tol=1e-12, maxit=25, du_max=0.25, backtracks=4):
    """:func:`_newton` with an analytic slope: ``fun(u, p, y)`` returns ``(f, df/du)``, so
    each iteration costs one evaluation (at the new point) instead of two."""
    u = np.array(u0, dtype=float)
    ok = np.zeros(u.shape, dtype=bool)
    live = np.arange(u.size)
    f, df = fun(u, p, y)
    best, since = np.full(u.size, np.inf), np.zeros(u.size, dtype=int)
    for _ in range(maxit):
        conv = np.abs(f) < tol
        ok[live[conv]] = True
        best, since, stalled = _stalled(best, since, np.abs(f))
        with np.errstate(divide="ignore", invalid="ignore"):  # a flat slope: the full step
            step = np.clip(-f / df, -du_max, du_max)
        ul = u[live]
        # at round-off level a steep residual cannot get below tol, but the step vanishes
        flat = (np.abs(step) <= 1e-12 * np.maximum(1.0, np.abs(ul))) & (np.abs(f) < 1e-10)
        ok[live[flat]] = True
        keep = ~conv & ~flat & np.isfinite(f) & np.isfinite(step) & ~stalled
        if not keep.all():
            live, f, p, y, ul, step = live[keep], f[keep], p.take(keep), y[keep], ul[keep], \
                step[keep]
            best, since = best[keep], since[keep]
        if live.size == 0:
            break
        fn, dfn = fun(ul + step, p, y)
        for _ in range(backtracks):
            bad = ~(np.abs(fn) <= 2.0 * np.abs(f) + 1e-12)
            if not bad.any():
                break
            step[bad] *= 0.5
            fn[bad], dfn[bad] = fun(ul[bad] + step[bad], p.take(bad), y[bad])
        u[live] = ul + step
        f, df = fn, dfn
    if live.size:
        ok[live[np.abs(f) < tol]] = True
    return u, ok


def link2_at_angle(p, y, q1):
    """Link 2 tangent to the circle for a given link-1 angle ``q1`` (used to follow a snap).

    Returns ``(s, q2, res)``: contact position on link 2 (NaN where joint 2 is inside the
    circle), link-2 angle and the joint-1 torque residual (``k2`` units).
    """
    cy = p.y0 - y
    j2x, j2y = p.l * np.cos(q1), p.l * np.sin(q1)
    if p.circle:
        dx, dy = p.xc - j2x, cy - j2y
        dist = np.hypot(dx, dy)
        with np.errstate(invalid="ignore"):
            q2 = np.arctan2(dy, dx) - np.arcsin(p.r / dist)
            s = np.sqrt(dist * dist - p.r * p.r)
    else:
        q2, s, _ = p.shape.tangent_from(j2x, j2y, p.xc, cy)
    gamma = wrap_angle(q2 - q1)
    th1, th2 = q1 - p.phi1, gamma - p.phi2
    fN = -p.k2 * th2 / s
    res = (p.k1 * th1 + fN * (p.l * np.cos(gamma) + s + p.mu * p.l * np.sin(gamma))) / p.k2
    return s, q2, res


# -- the cases ------------------------------------------------------------------------------

def _eval_tip_stick(p, y, aux, opts):
    cy = p.y0 - y
    px = aux["psx"]
    py = aux["psy"] - (y - aux["ys"])
    alpha = aux["alpha_s"]
    nu = normal_of(p.shape, alpha)  # the normal at the stuck point (alpha on a circle)
    rho = np.hypot(px, py)
    q1, q2, ok = tip_inverse_kinematics(px, py, p.l, p.elbow)
    gamma = q2 - q1
    psi = np.arctan2(py, px)
    th1, th2 = q1 - p.phi1, gamma - p.phi2
    c2, s2 = np.cos(q2 - nu), np.sin(q2 - nu)
    c1, s1 = np.cos(psi - nu), np.sin(psi - nu)
    det = p.l * rho * (s2 * c1 - c2 * s1)
    with np.errstate(divide="ignore", invalid="ignore"):
        fN = (rho * s1 * p.k2 * th2 - p.l * s2 * p.k1 * th1) / det
        fT = (-p.l * c2 * p.k1 * th1 + rho * c1 * p.k2 * th2) / det
    zero = (th1 == 0.0) & (th2 == 0.0)
    fN = np.where(zero, 0.0, fN)
    fT = np.where(zero, 0.0, fT)
    ok &= np.isfinite(fN) & np.isfinite(fT)
    mu = p.mu * opts.static_friction  # the stuck tip holds up to the static coefficient
    ev = np.zeros(y.shape, dtype=np.int8)
    two, lim = link1_margin(q1, p.xc, cy, p.shape, p.l), limit_margin(q1, q2, opts.limit)
    ev[s2 < 0.0] = E_TO_L2
    ev[two < 0.0] = E_TWO_POINT
    slip = np.abs(fT) > mu * fN
    pull = (fN < 0.0) & (np.abs(fT) <= mu * np.abs(fN))
    ev[slip] = E_SLIP
    ev[pull] = E_PULL
    ev[lim < 0.0] = E_LIMIT
    fR = np.hypot(fN, fT)
    with np.errstate(invalid="ignore"):  # inf - inf where the stuck state is singular
        cone = (mu * fN - np.abs(fT)) * p.l / p.k2
    return Eval(ok, aux["u"], q1, q2, px, py, alpha, fN, fT, fR, ev, aux["sigma"],
                _margin(s2, two, lim, cone))


def _tip_slide_events(p, y, q1, q2, alpha, fN, opts):
    """Events of the sliding tip and their clearance (see :class:`Eval`)."""
    rel = wrap_angle(q2 - normal_of(p.shape, alpha))
    off, back = np.cos(rel), np.sin(rel)
    two, lim = link1_margin(q1, p.xc, p.y0 - y, p.shape, p.l), limit_margin(q1, q2, opts.limit)
    ev = np.zeros(y.shape, dtype=np.int8)
    ev[off < 0.0] = E_SLID_OFF
    ev[back < 0.0] = E_TO_L2
    ev[two < 0.0] = E_TWO_POINT
    ev[lim < 0.0] = E_LIMIT
    ev[fN < 0.0] = E_SEPARATE
    return ev, _margin(off, back, two, lim, fN * p.l / p.k2)


def _eval_tip_slide(p, y, aux, opts):
    """Sliding tip: Newton in ``(theta1, theta2, alpha, f_N)`` from the previous state."""
    sigma = aux["sigma"]
    z0 = np.stack([aux["q1"] - p.phi1, wrap_angle(aux["q2"] - aux["q1"]) - p.phi2, aux["u"],
                   aux["fn"]], axis=1)
    z, ok = solve_tip_slide(p, y, z0, sigma, opts.eq5)
    th1, th2, alpha, fN = z.T
    q1 = p.phi1 + th1
    q2 = q1 + p.phi2 + th2
    px = p.l * (np.cos(q1) + np.cos(q2))
    py = p.l * (np.sin(q1) + np.sin(q2))
    ok &= np.isfinite(fN) & np.isfinite(q1) & np.isfinite(q2)
    fT = sigma * p.mu * fN
    ev, margin = _tip_slide_events(p, y, q1, q2, alpha, fN, opts)
    fR = np.abs(fN) * np.hypot(1.0, p.mu)
    return Eval(ok, alpha, q1, q2, px, py, alpha, fN, fT, fR, ev, sigma, margin)


def _eval_link2(p, y, aux, opts):
    """Link-2 contact. Near joint 2 (``s < 0.05 l``) the unknown is the contact position
    ``s`` with elbow branch ``aux['sigma'] = +-1``; elsewhere it is ``q1`` (``sigma = 0``).
    Each form is regular where the other is singular (``s -> 0``, resp. joint 2 on the line
    from the base to the object centre). Another shape: :func:`_eval_link2_shape`."""
    if not p.circle:
        return _eval_link2_shape(p, y, aux, opts)
    sig = aux["sigma"]
    n = y.size
    s, q1, q2 = (np.full(n, np.nan) for _ in range(3))
    ok = np.zeros(n, dtype=bool)
    by_s = sig != 0.0
    if by_s.any():
        ps, ys, bs = p.take(by_s), y[by_s], sig[by_s]
        si, oks = _newton(lambda u, pp, yy, bb: _link2_state(pp, yy, u, bb)[-1],
                          ps, ys, bs, aux["u"][by_s])
        _, _, q1[by_s], q2[by_s], _, _ = _link2_state(ps, ys, si, bs)
        s[by_s], ok[by_s] = si, oks
    by_q = ~by_s
    if by_q.any():
        pq, yq = p.take(by_q), y[by_q]
        qi, okq = _newton_slope(lambda u, pp, yy: _link2_residual_slope(pp, yy, u), pq, yq,
                                aux["u"][by_q])
        si, q2[by_q], _ = link2_at_angle(pq, yq, qi)
        s[by_q], q1[by_q], ok[by_q] = si, qi, okq
    fN = link2_normal_force(p, q1, q2, s)
    ok &= np.isfinite(q1) & np.isfinite(q2) & (np.isfinite(fN) | (s <= 0.0))
    cy = p.y0 - y
    ev, px, py, fR, margin = _link2_events(p, cy, q1, q2, s, fN, opts)
    near = s < 0.05 * p.l
    branch = np.where(near, elbow_branch(q1, p.xc, cy), 0.0)
    u = np.where(near, s, q1)
    return Eval(ok, u, q1, q2, px, py, q2, fN, p.mu * fN, fR, ev, branch, margin)


def _link2_events(p, cy, q1, q2, s, fN, opts):
    """Events of a link-2 contact (any shape), its contact point, resultant force and the
    events' clearance: ``(event, px, py, fR, margin)``."""
    ev = np.zeros(cy.shape, dtype=np.int8)
    two, lim = link1_margin(q1, p.xc, cy, p.shape, p.l), limit_margin(q1, q2, opts.limit)
    ev[s > p.l] = E_TO_TK
    ev[two < 0.0] = E_TWO_POINT
    ev[s < 0.0] = E_TO_J2
    ev[lim < 0.0] = E_LIMIT
    ev[fN < 0.0] = E_SEPARATE
    j2x, j2y = p.l * np.cos(q1), p.l * np.sin(q1)
    px, py = j2x + s * np.cos(q2), j2y + s * np.sin(q2)
    fR = np.abs(fN) * np.hypot(1.0, p.mu)
    margin = _margin((p.l - s) / p.l, s / p.l, two, lim, fN * p.l / p.k2)
    return ev, px, py, fR, margin


def _link2_shape_state(p, y, z):
    """Link 2 tangent to a general shape, in the unknowns ``z = (s, t)``: the contact at
    distance ``s`` from joint 2 and its boundary parameter. Link 2 is tangent there, so its
    angle is the normal angle ``q2 = nu(t)`` and joint 2 lies at ``P(t) - s u2`` (``t``, not
    ``q2``, is the unknown: on the flat side of a superellipse ``P`` hardly depends on
    ``q2``). Returns ``(res, q1, q2)`` with the residuals ``(|J2| - l) / l`` and the joint-1
    torque balance times ``s`` (``k2`` units, as in :func:`_link2_state`: smooth through
    ``s = 0``)."""
    s, t = z.T
    cy = p.y0 - y
    tx, ty = p.shape.point(t, p.xc, cy)
    q2 = p.shape.normal_angle(t)
    j2x, j2y = tx - s * np.cos(q2), ty - s * np.sin(q2)
    q1 = np.arctan2(j2y, j2x)
    gamma = wrap_angle(q2 - q1)
    th1, th2 = q1 - p.phi1, gamma - p.phi2
    lever = p.l * np.cos(gamma) + s + p.mu * p.l * np.sin(gamma)
    res = np.stack([(np.hypot(j2x, j2y) - p.l) / p.l,
                    (s * p.k1 * th1 - p.k2 * th2 * lever) / p.k2], axis=1)
    return res, q1, q2


def _eval_link2_shape(p, y, aux, opts):
    """Link-2 contact on a general shape: 2-D Newton in ``(s, t)`` from the last state
    (``aux['u']`` holds ``s``, the link-2 angle gives the start of ``t``); regular at joint 2
    (``s = 0``) and, unlike the circle's ``q1`` form, needs no second parameterisation."""
    z0 = np.stack([aux["u"], p.shape.param_of_normal(aux["q2"])], axis=1)
    z, ok = _newton_system(lambda zz, pp, yy: _link2_shape_state(pp, yy, zz)[0], p, y, z0)
    s, t = z.T
    _, q1, q2 = _link2_shape_state(p, y, z)
    cy = p.y0 - y
    # as the circle's s form: on entering link 2 and near joint 2 (aux['sigma'] = +-1) the
    # solution keeps joint 2 on its side of the line from the base to the object centre
    # (the other side is another equilibrium, not this one's continuation)
    br = elbow_branch(q1, p.xc, cy)
    other = (aux["sigma"] != 0.0) & (br != aux["sigma"])
    s, q1, q2, t = (np.where(other, np.nan, v) for v in (s, q1, q2, t))
    fN = link2_normal_force(p, q1, q2, s)
    ok &= ~other & np.isfinite(q1) & np.isfinite(q2) & (np.isfinite(fN) | (s <= 0.0))
    ev, px, py, fR, margin = _link2_events(p, cy, q1, q2, s, fN, opts)
    return Eval(ok, s, q1, q2, px, py, t, fN, p.mu * fN, fR, ev,
                np.where(s < 0.05 * p.l, br, 0.0), margin)


def _newton_system(fun, p, y, z0, tol=1e-12, maxit=40, dz_max=0.25, eps=1e-7):
    """Vectorised Newton iteration for a small system ``fun(z, p, y) -> res`` (rows: grasps),
    with a forward-difference Jacobian, steps clipped to ``dz_max`` and the stall rule of
    :func:`_newton`, where a clipped step counts half (an entry that only takes clipped
    steps without halving its residual is given up after twice the stall count). Returns
    ``(z, ok)``."""
    z = np.array(z0, dtype=float)
    n, m = z.shape
    live = np.arange(n)
    ok = np.zeros(n, dtype=bool)
    best, since = np.full(n, np.inf), np.zeros(n)
    full = np.ones(n, dtype=bool)
    for _ in range(maxit):
        pl, yl, zl = p.take(live), y[live], z[live]
        with np.errstate(all="ignore"):
            f = fun(zl, pl, yl)
        conv = np.all(np.abs(f) < tol, axis=1)
        ok[live[conv]] = True
        best, since, stalled = _stalled(best, since, np.abs(f).max(axis=1),
                                        np.where(full, 1.0, 0.5))
        keep = ~conv & np.all(np.isfinite(f), axis=1) & ~stalled
        live, f, zl, best, since = live[keep], f[keep], zl[keep], best[keep], since[keep]
        if live.size == 0:
            break
        pl, yl = p.take(live), y[live]
        jac = np.empty((live.size, m, m))
        with np.errstate(all="ignore"):
            for k in range(m):
                zk = zl.copy()
                zk[:, k] += eps
                jac[:, :, k] = (fun(zk, pl, yl) - f) / eps
            det = np.linalg.det(jac)
            good = np.isfinite(det) & (np.abs(det) > 1e-300)
            step = np.full((live.size, m), np.nan)
            if good.any():
                step[good] = np.linalg.solve(jac[good], -f[good, :, None])[..., 0]
        full = np.all(np.abs(step) <= dz_max, axis=1)
        z[live] = zl + np.clip(step, -dz_max, dz_max)
    return z, ok


def _eval_joint2(p, y, aux, opts):
    """Joint 2 on the object's boundary (branch ``aux['sigma']``), ``theta2 = 0``."""
    cy = p.y0 - y
    if p.circle:
        q1 = _elbow_angle(p, cy, p.r, aux["sigma"])
    else:
        q1 = p.shape.ring_angle(0.0, 0.0, p.l, p.xc, cy, aux["sigma"])
    ok = np.isfinite(q1)
    q2 = q1 + p.phi2
    th1 = q1 - p.phi1
    j2x, j2y = p.l * np.cos(q1), p.l * np.sin(q1)
    alpha = boundary_param(p.shape, j2x, j2y, p.xc, cy)
    nu = normal_of(p.shape, alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        fN = -p.k1 * th1 / (p.l * (np.cos(q1 - nu) - p.mu * np.sin(q1 - nu)))
    ok &= np.isfinite(fN)
    dx, dy = p.xc - j2x, cy - j2y
    ev = np.zeros(y.shape, dtype=np.int8)
    # a small dead band at the vertex keeps a contact arriving from one link from bouncing
    # straight back onto it (a straight joint, where both tests meet)
    band = 1e-6 * p.l
    if p.circle:  # where the centre lies along each link from joint 2
        along2 = dx * np.cos(q2) + dy * np.sin(q2)
        along1 = dx * np.cos(q1) + dy * np.sin(q1)
    else:  # the same for the normal at joint 2: (C - J2) . u = |C - J2| sin(q - nu) on a circle
        dist = np.hypot(dx, dy)
        along2, along1 = dist * np.sin(q2 - nu), dist * np.sin(q1 - nu)
    ev[along2 > band] = E_TO_L2
    ev[along1 < -band] = E_TO_L1
    lim = limit_margin(q1, q2, opts.limit)
    ev[lim < 0.0] = E_LIMIT
    ev[fN < 0.0] = E_SEPARATE
    fR = np.abs(fN) * np.hypot(1.0, p.mu)
    margin = _margin((band - along2) / p.l, (along1 + band) / p.l, lim, fN * p.l / p.k2)
    return Eval(ok, aux["u"], q1, q2, j2x, j2y, alpha, fN, p.mu * fN, fR, ev, aux["sigma"],
                margin)


def _eval_link1(p, y, aux, opts):
    """Link 1 tangent to the object (the line from the base), ``theta2 = 0``."""
    cy = p.y0 - y
    if p.circle:
        rc = np.hypot(p.xc, cy)
        delta = np.arctan2(p.xc, cy)
        ok = rc >= p.r
        q1 = np.arccos(np.clip(p.r / rc, -1.0, 1.0)) - delta
        a1 = np.sqrt(np.maximum(rc * rc - p.r * p.r, 0.0))
        alpha = q1
    else:
        q1, a1, alpha = p.shape.tangent_from(0.0, 0.0, p.xc, cy)
        ok = np.isfinite(q1)
    th1 = q1 - p.phi1
    q2 = q1 + p.phi2
    with np.errstate(divide="ignore", invalid="ignore"):
        fN = -p.k1 * th1 / a1
    ok &= np.isfinite(fN)
    fR = np.abs(fN) * (np.hypot(1.0, p.mu) if opts.link1_force == "kinetic" else 1.0)
    ev = np.zeros(y.shape, dtype=np.int8)
    # the wrap test and link 2 meeting the object are yes/no tests: clearance -1 or 1
    discrete = np.zeros(y.shape, dtype=bool)
    if opts.link1 == "repeat":
        wrap = wrap_test(q1, p.xc, cy, p.shape, p.l, "tip")
        ev[wrap] = E_WRAP_OK
        discrete |= wrap
    ev[a1 > p.l] = E_TO_L2
    meets = link2_penetrates(q1, q2, p.xc, cy, p.shape, p.l) & (a1 <= p.l)
    ev[meets] = E_TWO_POINT
    discrete |= meets
    lim = limit_margin(q1, q2, opts.limit)
    ev[lim < 0.0] = E_LIMIT
    ev[th1 > 0.0] = E_SEPARATE
    px, py = a1 * np.cos(q1), a1 * np.sin(q1)
    margin = _margin(np.where(discrete, -1.0, 1.0), (p.l - a1) / p.l, lim, -th1)
    return Eval(ok, aux["u"], q1, q2, px, py, alpha, fN, p.mu * fN, fR, ev, aux["sigma"],
                margin)


_EVALUATORS = (_eval_tip_stick, _eval_tip_slide, _eval_link2, _eval_joint2, _eval_link1)


def evaluate(case: int, p: Params, y: np.ndarray, aux: dict, opts) -> Eval:
    """Solve the equilibrium of contact case ``case`` at travel ``y`` for a sub-batch.

    ``aux`` holds the per-grasp case data: ``u`` the unknown's guess (``alpha`` for the
    sliding tip, the contact position ``s`` on link 2), ``sigma`` the slip direction of the
    sliding tip or the elbow branch of link-2 and joint-2 contacts, ``psx, psy, ys,
    alpha_s`` where and when the tip stuck. ``opts`` is a
    :class:`grasplib.simulate.Options`.
    """
    return _EVALUATORS[case](p, y, aux, opts)


def _tip_slide_residual(p, y, z, sigma, eq5="derived"):
    """Residuals of the sliding tip in ``z = (theta1, theta2, alpha, f_N)`` (rows of ``z``):
    the tip on the circle at angle ``alpha`` (two, in ``l``) and the two torque balances (in
    ``k2``). Regular for a straight finger too, where the tip's inverse kinematics is not."""
    th1, th2, al, fn = z.T
    cy = p.y0 - y
    q1 = p.phi1 + th1
    q2 = q1 + p.phi2 + th2
    tx = p.l * (np.cos(q1) + np.cos(q2))
    ty = p.l * (np.sin(q1) + np.sin(q2))
    psi = np.arctan2(ty, tx)
    rho = np.hypot(tx, ty)
    nu = normal_of(p.shape, al)
    b2 = -nu if eq5 == "derived" else nu
    a2 = np.cos(q2 + b2) - sigma * p.mu * np.sin(q2 + b2)
    a1 = np.cos(psi - nu) - sigma * p.mu * np.sin(psi - nu)
    if p.circle:
        ex, ey = tx - p.xc - p.r * np.sin(al), ty - cy + p.r * np.cos(al)
    else:
        bx, by = p.shape.point(al, p.xc, cy)
        ex, ey = tx - bx, ty - by
    return np.stack([
        ex / p.l,
        ey / p.l,
        (p.k2 * th2 + p.l * fn * a2) / p.k2,
        (p.k1 * th1 + rho * fn * a1) / p.k2,
    ], axis=1)


def _tip_slide_jacobian(p, y, z, sigma, eq5="derived"):
    """Jacobian of :func:`_tip_slide_residual` with respect to ``z``, shape ``(n, 4, 4)``
    (rows: the residuals; columns: ``theta1, theta2, alpha, f_N``)."""
    th1, th2, al, fn = z.T
    q1 = p.phi1 + th1
    q2 = q1 + p.phi2 + th2
    tx = p.l * (np.cos(q1) + np.cos(q2))
    ty = p.l * (np.sin(q1) + np.sin(q2))
    rho2 = tx * tx + ty * ty
    rho = np.sqrt(rho2)
    psi = np.arctan2(ty, tx)
    # the tip moves by (-ty, tx) per theta1 and by l (-sin q2, cos q2) per theta2
    dtx2, dty2 = -p.l * np.sin(q2), p.l * np.cos(q2)
    dpsi2 = (tx * dty2 - ty * dtx2) / rho2
    drho2 = (tx * dtx2 + ty * dty2) / rho
    sb = -1.0 if eq5 == "derived" else 1.0  # d(b2)/d(nu)
    if p.circle:
        nu, dnu = al, 1.0
        dpx, dpy = p.r * np.cos(al), p.r * np.sin(al)
    else:  # the normal turns at the rate d nu / dt (a central difference)
        nu = p.shape.normal_angle(al)
        dnu = wrap_angle(p.shape.normal_angle(al + 1e-6) - p.shape.normal_angle(al - 1e-6)) / 2e-6
        dpx, dpy = p.shape.tangent(al)
    b2 = sb * nu
    c2, s2 = np.cos(q2 + b2), np.sin(q2 + b2)
    a2 = c2 - sigma * p.mu * s2
    da2 = -s2 - sigma * p.mu * c2  # d a2 / d(q2 + b2)
    c1, s1 = np.cos(psi - nu), np.sin(psi - nu)
    a1 = c1 - sigma * p.mu * s1
    da1 = -s1 - sigma * p.mu * c1  # d a1 / d(psi - nu)
    k1, k2, l = p.k1, p.k2, p.l
    zero = np.zeros_like(th1)
    return np.stack([
        np.stack([-ty / l, dtx2 / l, -dpx / l, zero], axis=1),
        np.stack([tx / l, dty2 / l, -dpy / l, zero], axis=1),
        np.stack([l * fn * da2 / k2, 1.0 + l * fn * da2 / k2, sb * l * fn * da2 * dnu / k2,
                  l * a2 / k2], axis=1),
        np.stack([(k1 + rho * fn * da1) / k2, fn * (drho2 * a1 + rho * da1 * dpsi2) / k2,
                  -rho * fn * da1 * dnu / k2, rho * a1 / k2], axis=1),
    ], axis=1)


def solve_tip_slide(p, y, z0, sigma, eq5="derived", maxit=40, tol=1e-12):
    """Sliding-tip equilibrium by a vectorised 4-D Newton iteration from ``z0`` (analytic
    Jacobian, :func:`_tip_slide_jacobian`).

    ``z0`` (rows ``theta1, theta2, alpha, f_N``) is the previous state when continuing, or
    the undeflected finger for a snap. Returns ``(z, ok)``; ``ok`` means converged (it says
    nothing about the validity of the contact, see :func:`tip_slide_valid`).
    """
    z = np.array(z0, dtype=float)
    n = z.shape[0]
    live = np.arange(n)
    ok = np.zeros(n, dtype=bool)
    best, since = np.full(n, np.inf), np.zeros(n, dtype=int)
    full = np.ones(n, dtype=bool)  # the last step was not clipped
    for _ in range(maxit):
        pl, yl, sl = p.take(live), y[live], sigma[live]
        f = _tip_slide_residual(pl, yl, z[live], sl, eq5)
        conv = np.all(np.abs(f) < tol, axis=1)
        ok[live[conv]] = True
        best, since, stalled = _stalled(best, since, np.abs(f).max(axis=1), full)
        keep = ~conv & np.all(np.isfinite(f), axis=1) & ~stalled
        live, f, best, since = live[keep], f[keep], best[keep], since[keep]
        if live.size == 0:
            break
        pl, yl, sl, zl = p.take(live), y[live], sigma[live], z[live]
        jac = _tip_slide_jacobian(pl, yl, zl, sl, eq5)
        with np.errstate(all="ignore"):
            det = np.linalg.det(jac)
            good = np.isfinite(det) & (np.abs(det) > 1e-300)
            step = np.full((live.size, 4), np.nan)
            if good.any():
                step[good] = np.linalg.solve(jac[good], -f[good, :, None])[..., 0]
        full = np.all(np.abs(step) <= 0.5, axis=1)
        z[live] = zl + np.clip(step, -0.5, 0.5)
    return z, ok


def tip_slide_valid(p, alpha, q1, q2, fN):
    """A sliding-tip state is a contact: ``f_N > 0``, link 1 not flat, and the line of link 2
    outside the circle with the centre on its inner side (``0 <= q2 - alpha < 90 deg``; on
    another shape ``alpha`` is the boundary parameter and the normal angle takes its place)."""
    rel = wrap_angle(q2 - normal_of(p.shape, alpha))
    return np.isfinite(fN) & (fN > 0.0) & (q1 >= 0.0) & (rel >= 0.0) & (rel < HALF_PI)


def solve_tip_slide_from_rest(p, y, alpha0, sigma, eq5="derived"):
    """Sliding-tip equilibrium found by Newton from the undeflected finger (the "snap").

    Solves the four equations of :func:`solve_tip_slide` starting from
    ``(0, 0, alpha0, 1e-3 k2 / l)``, as happens when a stuck tip breaks away and the stored
    spring energy is released. Returns ``(z, ok)``; ``ok`` also requires a valid sliding
    contact on the tip's elbow branch (``Params.elbow``).
    """
    n = y.size
    z0 = np.zeros((n, 4))
    z0[:, 2] = alpha0
    z0[:, 3] = 1e-3 * p.k2 / p.l
    z, conv = solve_tip_slide(p, y, z0, sigma, eq5, maxit=60)
    th1, th2, al, fn = z.T
    q1 = p.phi1 + th1
    q2 = q1 + p.phi2 + th2
    gamma = q2 - q1
    ok = conv & (p.elbow * gamma >= -1e-12) & (np.abs(gamma) <= np.pi)
    ok &= tip_slide_valid(p, al, q1, q2, fn)
    return z, ok


def two_point_state(p, y, second, q2_prev, sigma=1.0):
    """Equilibrium with two contacts: link 1 and link 2 (``second='link2'``) or the tip.

    Used to continue the travel after two-point contact. Link 1 stays tangent to the object
    (closed form on a circle, the shape's tangent otherwise); link 2 is tangent to it, or its
    tip lies on it (branch nearest ``q2_prev``). The two normal forces follow from the two
    torque balances, with kinetic friction at both contacts (along link 2 towards joint 2;
    at a sliding tip with slip direction ``sigma``). Returns ``(q1, q2, fN1, fN2, ok)``;
    ``ok`` is False where the geometry has no solution (contact beyond a link's end, joint 2
    inside the object).
    """
    cy = p.y0 - y
    if p.circle:
        rc = np.hypot(p.xc, cy)
        with np.errstate(invalid="ignore"):
            q1 = np.arccos(p.r / rc) - np.arctan2(p.xc, cy)
            a1 = np.sqrt(rc * rc - p.r * p.r)
        j2x, j2y = p.l * np.cos(q1), p.l * np.sin(q1)
        dx, dy = p.xc - j2x, cy - j2y
        dist = np.hypot(dx, dy)
        beta = np.arctan2(dy, dx)
        with np.errstate(invalid="ignore", divide="ignore"):
            if second == "link2":
                q2 = beta - np.arcsin(p.r / dist)
                s = np.sqrt(dist * dist - p.r * p.r)
            else:
                half = np.arccos((p.l * p.l + dist * dist - p.r * p.r) / (2.0 * p.l * dist))
                cand = np.stack([beta - half, beta + half])
    else:  # the same geometry from the shape's tangents and ring points
        q1, a1, _ = p.shape.tangent_from(0.0, 0.0, p.xc, cy)
        j2x, j2y = p.l * np.cos(q1), p.l * np.sin(q1)
        if second == "link2":
            q2, s, _ = p.shape.tangent_from(j2x, j2y, p.xc, cy)
        else:
            cand = np.stack([p.shape.ring_angle(j2x, j2y, p.l, p.xc, cy, b)
                             for b in (-1.0, 1.0)])
    if second != "link2":  # the tip on the object: the crossing nearest the last link 2
        pick = np.argmin(np.abs(wrap_angle(cand - q2_prev)), axis=0)
        q2, s = np.where(pick == 0, cand[0], cand[1]), None
    return _two_point_forces(p, cy, q1, a1, j2x, j2y, q2, s, sigma)


def _two_point_forces(p, cy, q1, a1, j2x, j2y, q2, s, sigma):
    """Normal forces of a two-point state: link 1 tangent at distance ``a1`` from the base;
    link 2 tangent at ``s`` from joint 2 (``s`` given) or its tip on the object (``s`` None,
    the force along the object's normal there). Returns ``(q1, q2, fN1, fN2, ok)``."""
    th1 = q1 - p.phi1
    with np.errstate(invalid="ignore", divide="ignore"):
        if s is not None:
            gamma = wrap_angle(q2 - q1)
            th2 = gamma - p.phi2
            fN2 = -p.k2 * th2 / s
            lever2 = fN2 * (p.l * np.cos(gamma) + s + p.mu * p.l * np.sin(gamma))
            ok = (s <= p.l) & (s >= 0.0)
        else:
            tx, ty = j2x + p.l * np.cos(q2), j2y + p.l * np.sin(q2)
            nu = normal_at(p.shape, tx, ty, p.xc, cy)
            psi, rho = np.arctan2(ty, tx), np.hypot(tx, ty)
            th2 = wrap_angle(q2 - q1) - p.phi2
            a2 = np.cos(q2 - nu) - sigma * p.mu * np.sin(q2 - nu)
            fN2 = -p.k2 * th2 / (p.l * a2)
            lever2 = rho * fN2 * (np.cos(psi - nu) - sigma * p.mu * np.sin(psi - nu))
            ok = np.isfinite(q2)
        fN1 = -(p.k1 * th1 + lever2) / a1
    ok &= np.isfinite(fN1) & np.isfinite(fN2) & (a1 <= p.l)
    return q1, q2, fN1, fN2, ok


def torque_residuals(q1, q2, px, py, alpha, fN, fT, on_link2, k1, k2, phi1, phi2, l=1.0):
    """Joint torque-balance residuals ``J^T F - K theta`` computed from first principles.

    ``F = f_N n_f - f_T t`` acts at ``(px, py)``, on link 2 where ``on_link2`` (else on link 1,
    which does not load joint 2). Returns ``(res1, res2)`` in the unit of the torques.
    Independent of the case solvers; used by the tests.
    """
    nfx, nfy = np.sin(alpha), -np.cos(alpha)
    tx, ty = np.cos(alpha), np.sin(alpha)
    fx = fN * nfx - fT * tx
    fy = fN * nfy - fT * ty
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    tau1 = px * fy - py * fx
    tau2 = (px - j2x) * fy - (py - j2y) * fx
    tau2 = np.where(on_link2, tau2, 0.0)
    th1 = q1 - phi1
    th2 = wrap_angle(q2 - q1) - phi2
    return tau1 - k1 * th1, tau2 - k2 * th2
