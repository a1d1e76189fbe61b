"""The finger against the object over arrays: clearances, the enclosure, wrap and limit tests.

The array face of the compiled engine's finger (:mod:`grasplib.engine.finger`): each
function here maps the engine's scalar function of the same name over its arguments,
broadcast to one shape (a compiled loop over the flattened elements), so that the book, the
plots and the tests use the very code the travel loop runs; there is no second
implementation. Radians and the conventions of :mod:`grasplib.geometry`. An object argument
``r`` is a circle's radius (a float or an array) or a :class:`grasplib.shapes.Shape` whose
parameters broadcast with the other arguments. The contact cases themselves (equilibrium,
forces, events) are :mod:`grasplib.engine.cases`; :func:`torque_residuals` is an independent
first-principles check of their torque balances.

The object pushes the finger along its outward normal ``n_f = (sin alpha, -cos alpha)``; the
friction force on the finger is ``-f_T t`` with ``t = (cos alpha, sin alpha)``. Spring torques
are ``-k_i theta_i``, so equilibrium means *contact torque about joint i = k_i theta_i*.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from .codes import Case, Event, labels
from .engine import finger as F
from .engine import shape_rows
from .geometry import wrap_angle
from .shapes import Shape

__all__ = [
    "CASES",
    "EVENTS",
    "encloses",
    "enclosure_angles",
    "wrap_pose",
    "wrap_test",
    "contact_angle",
    "at_limit",
    "limit_margin",
    "link1_penetrates",
    "link1_margin",
    "link1_gap",
    "link2_penetrates",
    "elbow_branch",
    "torque_residuals",
]

#: Contact-case names (index = code used in the arrays).
CASES = labels(Case)

#: Event names (index = code, see :class:`grasplib.codes.Event`); 0 means no event.
EVENTS = labels(Event)


# -- broadcasting ---------------------------------------------------------------------------

def _flatten(args, obj=None):
    """``args`` (and the parameters of the object ``obj``: a radius or a Shape; None for a
    unit circle) broadcast to one shape: ``(shape, flat float arrays, table)`` with the
    ``(m, 4)`` table of the objects' shape tuples ``(kind, a, b, n)``."""
    arrays = [np.asarray(a, dtype=float) for a in args]
    shapes = [a.shape for a in arrays]
    if isinstance(obj, Shape):
        shapes += [np.shape(v) for _, v in obj._params()]
    elif obj is not None:
        obj = np.asarray(obj, dtype=float)
        shapes.append(obj.shape)
    shape = np.broadcast_shapes(*shapes)
    flat = [np.ascontiguousarray(np.broadcast_to(a, shape)).ravel() for a in arrays]
    m = flat[0].size if flat else 1
    if obj is None:
        table = shape_rows(1.0, m)
    elif isinstance(obj, Shape):
        table = shape_rows(obj.broadcast(shape), m)
    else:
        table = shape_rows(np.broadcast_to(obj, shape).ravel(), m)
    return shape, flat, table


def _shaped(out, shape):
    """A mapped result in the broadcast shape (a numpy scalar for scalar arguments)."""
    return out.reshape(shape)[()]


@jit
def _sh(T, i):
    """The shape tuple of element ``i`` of the table ``T``."""
    return (T[i, 0], T[i, 1], T[i, 2], T[i, 3])


# -- compiled loops over the engine's scalar functions --------------------------------------

@jit
def _map_limit_margin(q1, q2, face):
    out = np.empty(q1.size)
    for i in range(q1.size):
        out[i] = F.limit_margin(q1[i], q2[i], face)
    return out


@jit
def _map_link1(q1, cx, cy, l, T, gap):
    out = np.empty(q1.size)
    for i in range(q1.size):
        if gap:
            out[i] = F.link1_gap(q1[i], cx[i], cy[i], _sh(T, i), l[i])
        else:
            out[i] = F.link1_margin(q1[i], cx[i], cy[i], _sh(T, i), l[i])
    return out


@jit
def _map_link2_penetrates(q1, q2, cx, cy, l, T):
    out = np.empty(q1.size, dtype=np.bool_)
    for i in range(q1.size):
        out[i] = F.link2_penetrates(q1[i], q2[i], cx[i], cy[i], _sh(T, i), l[i])
    return out


@jit
def _map_enclosure(q1, tx, ty, cx, cy, T, by_normal):
    a_t = np.empty(q1.size)
    ok = np.empty(q1.size, dtype=np.bool_)
    for i in range(q1.size):
        sh = _sh(T, i)
        a_t[i] = F.enclosure_angle(q1[i], tx[i], ty[i], cx[i], cy[i], sh, by_normal)
        ok[i] = F.encloses(q1[i], tx[i], ty[i], cx[i], cy[i], sh)
    return a_t, ok


@jit
def _map_wrap_pose(q1, cx, cy, l, T):
    q2 = np.empty(q1.size)
    reach = np.empty(q1.size, dtype=np.bool_)
    tangent = np.empty(q1.size, dtype=np.bool_)
    tangent_len = np.empty(q1.size)
    for i in range(q1.size):
        q2[i], reach[i], tangent[i], tangent_len[i] = F.wrap_pose(q1[i], cx[i], cy[i],
                                                                 _sh(T, i), l[i])
    return q2, reach, tangent, tangent_len


@jit
def _map_wrap_test(q1, cx, cy, l, T, at_tip):
    out = np.empty(q1.size, dtype=np.bool_)
    for i in range(q1.size):
        out[i] = F.wrap_test(q1[i], cx[i], cy[i], _sh(T, i), l[i], at_tip)
    return out


@jit
def _map_boundary_param(px, py, cx, cy, T):
    out = np.empty(px.size)
    for i in range(px.size):
        out[i] = F.boundary_param(_sh(T, i), px[i], py[i], cx[i], cy[i])
    return out


@jit
def _map_elbow_branch(q1, xc, cy):
    out = np.empty(q1.size)
    for i in range(q1.size):
        out[i] = F.elbow_branch(q1[i], xc[i], cy[i])
    return out


# -- the public functions -------------------------------------------------------------------

def contact_angle(px, py, cx, cy):
    """Angle ``alpha`` of a point of the circle about its centre (see module docstring)."""
    shape, (px, py, cx, cy), table = _flatten((px, py, cx, cy))
    return _shaped(_map_boundary_param(px, py, cx, cy, table), shape)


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
    shape, (q1, q2), _ = _flatten((q1, q2))
    return _shaped(_map_limit_margin(q1, q2, rule == "face"), shape)


def link1_margin(q1, cx, cy, r, l):
    """Signed clearance of :func:`link1_penetrates` in units of ``l`` (negative: two-point
    contact; 1 where the foot of the object's nearest point lies outside the link). ``r``
    is the circle's radius or a :class:`~grasplib.shapes.Shape`."""
    shape, (q1, cx, cy, l), table = _flatten((q1, cx, cy, l), r)
    return _shaped(_map_link1(q1, cx, cy, l, table, False), shape)


def link1_penetrates(q1, cx, cy, r, l):
    """True where the circle overlaps the interior of link 1 (two-point contact)."""
    return link1_margin(q1, cx, cy, r, l) < 0.0


def link1_gap(q1, cx, cy, r, l):
    """Clearance between the object and the interior of link 1 (``inf`` where the foot of
    its nearest point lies outside the link); ``r`` a radius or a shape."""
    shape, (q1, cx, cy, l), table = _flatten((q1, cx, cy, l), r)
    return _shaped(_map_link1(q1, cx, cy, l, table, True), shape)


def link2_penetrates(q1, q2, cx, cy, r, l):
    """True where the object overlaps link 2 away from joint 2 (used during link-1 travel);
    ``r`` a radius or a shape."""
    shape, (q1, q2, cx, cy, l), table = _flatten((q1, q2, cx, cy, l), r)
    return _shaped(_map_link2_penetrates(q1, q2, cx, cy, l, table), shape)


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
    out, (fq1, tx, ty, cx, cy), table = _flatten((q1, tx, ty, cx, cy), shape)
    a_t, ok = _map_enclosure(fq1, tx, ty, cx, cy, table, shape is not None)
    return q1, _shaped(a_t, out), _shaped(ok, out)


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
    shape, (q1, cx, cy, l), table = _flatten((q1, cx, cy, l), r)
    return tuple(_shaped(v, shape) for v in _map_wrap_pose(q1, cx, cy, l, table))


def wrap_test(q1, cx, cy, r, l, point="tip"):
    """Link-1 contact rule: actuate joint 2 (link 1 held) until link 2 meets the object
    (:func:`wrap_pose`) and apply the enclosure test. ``point='tip'`` tests the tip of the
    turned link (default), ``point='contact'`` the point where link 2 touches. Returns a bool
    array.
    """
    shape, (q1, cx, cy, l), table = _flatten((q1, cx, cy, l), r)
    return _shaped(_map_wrap_test(q1, cx, cy, l, table, point == "tip"), shape)


def elbow_branch(q1, xc, cy):
    """Branch sign (+1 or -1) of the link-1 angles that put joint 2 at a given distance from
    the object centre ``(xc, cy)``: the one that contains the link-1 angle ``q1``."""
    shape, (q1, xc, cy), _ = _flatten((q1, xc, cy))
    return _shaped(_map_elbow_branch(q1, xc, cy), shape)


def torque_residuals(q1, q2, px, py, alpha, fN, fT, on_link2, k1, k2, phi1, phi2, l=1.0):
    """Joint torque-balance residuals ``J^T F - K theta`` computed from first principles.

    ``F = f_N n_f - f_T t`` acts at ``(px, py)``, on link 2 where ``on_link2`` (else on link 1,
    which does not load joint 2). Returns ``(res1, res2)`` in the unit of the torques.
    Independent of the case solvers (plain numpy); used by the tests.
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
