"""The contact cases of one finger against the fixed object: equilibrium, forces, events.

Each case solves the quasi-static equilibrium of one grasp at travel ``y`` and reports the
event it triggers with its clearance from the nearest event (``margin``, dimensionless,
positive where none is triggered, continuous for the continuous events so that the travel
loop can locate them by regula falsi):

* ``tip_stick``: no unknown, the tip fixed to a material point of the object; closed form
  (the tip's inverse kinematics, then a 2x2 solve for the forces).
* ``tip_slide``: ``(theta1, theta2, alpha, f_N)`` by a 4-D Newton iteration from the last
  state (analytic Jacobian), regular for a straight finger too.
* ``link2``: link 2 tangent to the object. On a circle the unknown is ``q1`` (Newton with an
  analytic slope), or near joint 2 the contact position ``s`` (each form is regular where the
  other is singular); on another shape ``(s, t)``, a 2-D Newton iteration.
* ``joint2``: no unknown, joint 2 on the boundary and ``theta2 = 0``; closed form (a ring
  crossing on another shape).
* ``link1``: no unknown, link 1 tangent to the object and ``theta2 = 0``.

The object pushes the finger along its outward normal ``n_f = (sin nu, -cos nu)``; friction on
the finger is ``-f_T t``, ``t = (cos nu, sin nu)``. Spring torques are ``-k_i theta_i``, so
equilibrium means *contact torque about joint i = k_i theta_i*.

Engine units: lengths in ``l``, forces in ``k2 / l``, radians. A grasp's constants are one
column ``p`` of the parameter table (rows :data:`PARAM_ROWS`); its options one row ``cfg``
(entries :data:`CFG_FIELDS`). A new case is a function here, a :class:`grasplib.codes.Case`
entry and a line in :func:`evaluate`.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit, jit_inline
from ..codes import Case, Event, Link1Force, Link1Rule
from .finger import (
    HALF_PI,
    boundary_param,
    elbow_angle,
    elbow_branch,
    limit_margin,
    link1_margin,
    link2_penetrates,
    normal_of,
    tip_ik,
    wrap,
    wrap_test,
)
from .objects import (
    CIRCLE,
    _clip,
    _max,
    _min,
    frame,
    normal_angle,
    param_of_normal,
    point,
    ring_angle,
    tangent_from,
)

__all__ = ["PARAM_ROWS", "CFG_FIELDS", "EVAL_FIELDS", "evaluate", "solve_tip_slide",
           "solve_tip_slide_from_rest", "tip_slide_state", "tip_slide_valid",
           "link2_at_angle", "link2_normal_force", "shape_of", "two_point_state"]

#: Rows of the parameter table: one column per grasp (``elbow`` +-1: the sign of the joint-2
#: angle of a tip contact; ``y0`` the centre height at first contact; the object's shape
#: tuple ``(kind, a, b, n)``, see :mod:`grasplib.engine.objects`).
PARAM_ROWS = ("phi1", "phi2", "k1", "k2", "mu", "r", "xc", "l", "y0", "elbow",
              "kind", "a", "b", "n")
#: Entries of the options row (choices as the codes of their enumerations in
#: :mod:`grasplib.codes`).
CFG_FIELDS = ("max_steps", "max_turn", "max_travel", "static_friction", "eq5_derived",
              "limit_face", "max_stalls", "enclosure", "link1", "breakaway", "link1_force",
              "lock", "event_tol", "max_step", "h0", "force_change", "max_events", "max_iter")
#: The fields of a solved state, in the order the cases return them.
EVAL_FIELDS = ("ok", "u", "q1", "q2", "px", "py", "alpha", "fN", "fT", "fR", "event",
               "branch", "margin")

(C_MAX_STEPS, C_MAX_TURN, C_MAX_TRAVEL, C_STATIC, C_DERIVED, C_FACE, C_MAX_STALLS,
 C_ENCLOSURE, C_LINK1, C_BREAKAWAY, C_LINK1_FORCE, C_LOCK, C_EVENT_TOL, C_MAX_STEP, C_H0,
 C_FORCE_CHANGE, C_MAX_EVENTS, C_MAX_ITER) = range(len(CFG_FIELDS))
#: Newton iterations of the sliding tip from the last state and from rest (numpy integers,
#: as every integer constant passed to a compiled function here: numba compiles a callee once
#: for them, not once per literal value)
SLIDE_ITERATIONS, SNAP_ITERATIONS = np.int64(40), np.int64(60)
_TS, _TK, _L2, _J2, _L1 = (int(c) for c in Case)
# the options' codes, by name (as floats: the options row is a float array)
_KINETIC = float(Link1Force.KINETIC)
_L1_REPEAT = float(Link1Rule.REPEAT)
(_E_NONE, _E_SLIP, _E_PULL, _E_SEPARATE, _E_LIMIT, _E_TWO_POINT, _E_TO_L2, _E_TO_J2,
 _E_TO_TK, _E_SLID_OFF, _E_TO_L1, _E_WRAP_OK) = (int(e) for e in list(Event)[:12])
_STALL_ITERATIONS = 5
_NAN = np.nan
# the rows of the parameter column, by name
(_PHI1, _PHI2, _K1, _K2, _MU, _R, _XC, _L, _Y0, _ELBOW, _KIND, _A, _B, _N) = (
    PARAM_ROWS.index(n) for n in ("phi1", "phi2", "k1", "k2", "mu", "r", "xc", "l", "y0",
                                  "elbow", "kind", "a", "b", "n"))


@jit
def _params(p):
    """phi1, phi2, k1, k2, mu, r, xc, l, y0, elbow of the grasp's column ``p``."""
    return (p[_PHI1], p[_PHI2], p[_K1], p[_K2], p[_MU], p[_R], p[_XC], p[_L], p[_Y0],
            p[_ELBOW])


@jit
def shape_of(p):
    """The object's shape tuple ``(kind, a, b, n)`` of the grasp's column ``p``."""
    return (p[_KIND], p[_A], p[_B], p[_N])


@jit
def _margin4(a, b, c, d):
    """Smallest of four clearances, clipped to [-1, 1] (NaN stays NaN)."""
    return _clip(_min(_min(_min(a, b), c), d), -1.0, 1.0)


@jit
def _margin5(a, b, c, d, e):
    """Smallest of five clearances, clipped to [-1, 1] (NaN stays NaN)."""
    return _clip(_min(_min(_min(_min(a, b), c), d), e), -1.0, 1.0)


@jit
def _stalled(best, since, fabs, full):
    """Newton gives up on a residual that has not halved in ``_STALL_ITERATIONS`` iterations
    (``full`` weighs an iteration: 1 for a full step, less for a clipped one): it circles a
    fold with no root nearby. Returns ``(best, since, stalled)``."""
    if fabs < 0.5 * best:
        return fabs, 0.0, False
    since = since + full
    return best, since, since >= _STALL_ITERATIONS


# -- tip stick ----------------------------------------------------------------------------

@jit
def _eval_tip_stick(p, y, u, sigma, psx, psy, ys, alpha_s, cfg):
    phi1, phi2, k1, k2, mu, r, xc, l, y0, elbow = _params(p)
    sh = shape_of(p)
    cy = y0 - y
    px = psx
    py = psy - (y - ys)
    alpha = alpha_s
    nu = normal_of(sh, alpha)
    rho = np.hypot(px, py)
    q1, q2, ok = tip_ik(px, py, l, elbow)
    gamma = q2 - q1
    psi = np.arctan2(py, px)
    th1, th2 = q1 - phi1, gamma - phi2
    c2, s2 = np.cos(q2 - nu), np.sin(q2 - nu)
    c1, s1 = np.cos(psi - nu), np.sin(psi - nu)
    det = l * rho * (s2 * c1 - c2 * s1)
    fN = (rho * s1 * k2 * th2 - l * s2 * k1 * th1) / det
    fT = (-l * c2 * k1 * th1 + rho * c1 * k2 * th2) / det
    if th1 == 0.0 and th2 == 0.0:
        fN = 0.0
        fT = 0.0
    ok = ok and math.isfinite(fN) and math.isfinite(fT)
    m = mu * cfg[C_STATIC]  # the stuck tip holds up to the static coefficient
    ev = _E_NONE
    two, lim = link1_margin(q1, xc, cy, sh, l), limit_margin(q1, q2, cfg[C_FACE] != 0.0)
    if s2 < 0.0:
        ev = _E_TO_L2
    if two < 0.0:
        ev = _E_TWO_POINT
    if abs(fT) > m * fN:
        ev = _E_SLIP
    if fN < 0.0 and abs(fT) <= m * abs(fN):
        ev = _E_PULL
    if lim < 0.0:
        ev = _E_LIMIT
    fR = np.hypot(fN, fT)
    cone = (m * fN - abs(fT)) * l / k2
    return (ok, u, q1, q2, px, py, alpha, fN, fT, fR, ev, sigma,
            _margin4(s2, two, lim, cone))


# -- tip slide ----------------------------------------------------------------------------

@jit
def _tip_slide_parts(p, y, z, sigma, derived):
    """Residuals of the sliding tip in ``z = (theta1, theta2, alpha, f_N)``: the tip on the
    object at parameter ``alpha`` (two, in ``l``) and the two torque balances (in ``k2``);
    then the trigonometry the Jacobian shares with them (:func:`_tip_slide_jac`).

    The angles ``q2 + nu`` (``q2 - nu`` if ``derived``) and ``psi - nu`` (``psi`` the
    direction of the tip from the base) enter through their cosines and sines, formed from
    those of ``q2``, of ``nu`` (:func:`~grasplib.engine.objects.frame`) and the tip's
    coordinates: four sines and cosines of the joint angles and the shape's own, no
    arctangent."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(p)
    sh = shape_of(p)
    th1, th2, al, fn = z[0], z[1], z[2], z[3]
    cy = y0 - y
    q1 = phi1 + th1
    q2 = q1 + phi2 + th2
    cq1, sq1, cq2, sq2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
    tx = l * (cq1 + cq2)
    ty = l * (sq1 + sq2)
    rho = np.sqrt(tx * tx + ty * ty)
    bx, by, dpx, dpy, ddx, ddy, cn, sn = frame(sh, al)
    sb = -sn if derived else sn  # sin(+-nu)
    c2, s2 = cq2 * cn - sq2 * sb, sq2 * cn + cq2 * sb
    c1, s1 = (tx * cn + ty * sn) / rho, (ty * cn - tx * sn) / rho
    a2 = c2 - sigma * mu * s2
    a1 = c1 - sigma * mu * s1
    ex, ey = tx - xc - bx, ty - cy - by
    f = (ex / l, ey / l, (k2 * th2 + l * fn * a2) / k2, (k1 * th1 + rho * fn * a1) / k2)
    return f, (sq2, cq2, tx, ty, rho, c2, s2, c1, s1, dpx, dpy, ddx, ddy)


@jit
def _tip_slide_residual(p, y, z, sigma, derived):
    """The residuals of :func:`_tip_slide_parts` as an array."""
    f = _tip_slide_parts(p, y, z, sigma, derived)[0]
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = f
    return out


@jit
def _tip_slide_jac(p, z, sigma, derived, parts, jac):
    """Jacobian of the sliding-tip residuals (rows: residuals; columns: theta1, theta2,
    alpha, f_N) into the (4, 4) array ``jac``, from the trigonometry ``parts`` of
    :func:`_tip_slide_parts` at ``z`` (Newton's loop fills one array, allocating none)."""
    _, _, k1, k2, mu, _, _, l, _, _ = _params(p)
    sh = shape_of(p)
    fn = z[3]
    sq2, cq2, tx, ty, rho, c2, s2, c1, s1, dpx, dpy, ddx, ddy = parts
    rho2 = tx * tx + ty * ty
    # the tip moves by (-ty, tx) per theta1 and by l (-sin q2, cos q2) per theta2
    dtx2, dty2 = -l * sq2, l * cq2
    dpsi2 = (tx * dty2 - ty * dtx2) / rho2
    drho2 = (tx * dtx2 + ty * dty2) / rho
    sb = -1.0 if derived else 1.0
    # the normal turns with the tangent: d nu / dt = (X' Y'' - Y' X'') / |P'|^2 (1 on a circle)
    dnu = 1.0 if sh[0] == CIRCLE else (dpx * ddy - dpy * ddx) / (dpx * dpx + dpy * dpy)
    a2 = c2 - sigma * mu * s2
    da2 = -s2 - sigma * mu * c2
    a1 = c1 - sigma * mu * s1
    da1 = -s1 - sigma * mu * c1
    jac[0, 0], jac[0, 1], jac[0, 2], jac[0, 3] = -ty / l, dtx2 / l, -dpx / l, 0.0
    jac[1, 0], jac[1, 1], jac[1, 2], jac[1, 3] = tx / l, dty2 / l, -dpy / l, 0.0
    jac[2, 0] = l * fn * da2 / k2
    jac[2, 1] = 1.0 + l * fn * da2 / k2
    jac[2, 2] = sb * l * fn * da2 * dnu / k2
    jac[2, 3] = l * a2 / k2
    jac[3, 0] = (k1 + rho * fn * da1) / k2
    jac[3, 1] = fn * (drho2 * a1 + rho * da1 * dpsi2) / k2
    jac[3, 2] = -rho * fn * da1 * dnu / k2
    jac[3, 3] = rho * a1 / k2


@jit
def _tip_slide_jacobian(p, z, sigma, derived):
    """Jacobian of :func:`_tip_slide_residual` with respect to ``z``."""
    jac = np.empty((4, 4))
    _tip_slide_jac(p, z, sigma, derived, _tip_slide_parts(p, 0.0, z, sigma, derived)[1], jac)
    return jac


@jit
def solve_small(a, b):
    """Solve ``a x = b`` for a small square system in place (``a`` becomes its LU factors,
    ``b`` the solution) by Gaussian elimination with partial pivoting, as LAPACK's
    ``dgesv``; returns the determinant of ``a`` (0 where a pivot is 0; NaN propagates).

    Written out rather than ``np.linalg.solve``: for the engine's 2 x 2 and 4 x 4 Newton
    systems the LAPACK call, its array copies and the BLAS threads it wakes cost more than
    the arithmetic.
    """
    n = b.shape[0]
    det = 1.0
    for k in range(n):
        piv, big = k, abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                piv, big = i, abs(a[i, k])
        if piv != k:
            for j in range(n):
                a[k, j], a[piv, j] = a[piv, j], a[k, j]
            b[k], b[piv] = b[piv], b[k]
            det = -det
        d = a[k, k]
        det *= d
        if d == 0.0:
            return 0.0
        for i in range(k + 1, n):
            m = a[i, k] / d
            a[i, k] = m
            for j in range(k + 1, n):
                a[i, j] -= m * a[k, j]
            b[i] -= m * b[k]
    for k in range(n - 1, -1, -1):
        acc = b[k]
        for j in range(k + 1, n):
            acc -= a[k, j] * b[j]
        b[k] = acc / a[k, k]
    return det


@jit
def solve_tip_slide(p, y, z0, sigma, derived, maxit, tol=1e-12):
    """Sliding-tip equilibrium by Newton from ``z0 = (theta1, theta2, alpha, f_N)``, steps
    clipped to 0.5; returns ``(z, converged)`` (validity: :func:`tip_slide_valid`)."""
    z = z0.copy()
    step = np.empty(4)
    jac = np.empty((4, 4))
    ok = False
    best, since = np.inf, 0.0
    full = 1.0
    for _ in range(maxit):
        f, parts = _tip_slide_parts(p, y, z, sigma, derived)
        fabs = _max(_max(_max(abs(f[0]), abs(f[1])), abs(f[2])), abs(f[3]))
        conv = abs(f[0]) < tol and abs(f[1]) < tol and abs(f[2]) < tol and abs(f[3]) < tol
        if conv:
            ok = True
        best, since, stalled = _stalled(best, since, fabs, full)
        finite = (math.isfinite(f[0]) and math.isfinite(f[1]) and math.isfinite(f[2])
                  and math.isfinite(f[3]))
        if conv or not finite or stalled:
            break
        _tip_slide_jac(p, z, sigma, derived, parts, jac)
        step[0], step[1], step[2], step[3] = -f[0], -f[1], -f[2], -f[3]
        det = solve_small(jac, step) if np.all(np.isfinite(jac)) else _NAN
        if not (math.isfinite(det) and abs(det) > 1e-300):
            step[:] = _NAN
        full = 1.0
        for k in range(4):
            if not abs(step[k]) <= 0.5:
                full = 0.0
        for k in range(4):
            z[k] = z[k] + _clip(step[k], -0.5, 0.5)
    return z, ok


@jit
def tip_slide_valid(sh, alpha, q1, q2, fN):
    """A sliding-tip state is a contact: ``f_N > 0``, link 1 not flat, link 2's line outside
    the object with its centre on the inner side (``0 <= q2 - nu < 90 deg``)."""
    rel = wrap(q2 - normal_of(sh, alpha))
    return math.isfinite(fN) and fN > 0.0 and q1 >= 0.0 and rel >= 0.0 and rel < HALF_PI


@jit
def solve_tip_slide_from_rest(p, y, alpha0, sigma, derived):
    """Sliding-tip equilibrium found by Newton from the undeflected finger (the snap after a
    breakaway); ``ok`` also needs a valid contact on the tip's elbow branch."""
    k2, l, elbow = p[_K2], p[_L], p[_ELBOW]
    z0 = np.zeros(4)
    z0[2] = alpha0
    z0[3] = 1e-3 * k2 / l
    z, conv = solve_tip_slide(p, y, z0, sigma, derived, SNAP_ITERATIONS)
    q1 = p[_PHI1] + z[0]
    q2 = q1 + p[_PHI2] + z[1]
    gamma = q2 - q1
    ok = conv and elbow * gamma >= -1e-12 and abs(gamma) <= np.pi
    ok = ok and tip_slide_valid(shape_of(p), z[2], q1, q2, z[3])
    return z, ok


@jit
def tip_slide_state(p, y, alpha, sigma, derived):
    """The finger with its tip on the object at parameter ``alpha``, sliding in direction
    ``sigma``: ``(q1, q2, theta1, theta2, rho, a1, a2, res)`` (``res`` the joint-1 torque
    balance with ``f_N`` eliminated, NaN out of reach)."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, elbow = _params(p)
    sh = shape_of(p)
    cy = y0 - y
    if sh[0] == CIRCLE:
        px = xc + r * np.sin(alpha)
        py = cy - r * np.cos(alpha)
    else:
        px, py = point(sh, alpha, xc, cy)
    nu = normal_of(sh, alpha)
    rho = np.hypot(px, py)
    q1, q2, reach = tip_ik(px, py, l, elbow)
    if not reach:
        q1, q2 = _NAN, _NAN
    psi = np.arctan2(py, px)
    th1, th2 = q1 - phi1, q2 - q1 - phi2
    b2 = -nu if derived else nu
    a2 = np.cos(q2 + b2) - sigma * mu * np.sin(q2 + b2)
    a1 = np.cos(psi - nu) - sigma * mu * np.sin(psi - nu)
    res = (k2 * th2 * rho * a1 - k1 * th1 * l * a2) / (k2 * l)
    return q1, q2, th1, th2, rho, a1, a2, res


@jit
def _eval_tip_slide(p, y, u, sigma, q1_last, q2_last, fn_last, cfg):
    phi1, phi2, _, k2, mu, r, xc, l, y0, _ = _params(p)
    sh = shape_of(p)
    z0 = np.empty(4)
    z0[0] = q1_last - phi1
    z0[1] = wrap(q2_last - q1_last) - phi2
    z0[2] = u
    z0[3] = fn_last
    z, ok = solve_tip_slide(p, y, z0, sigma, cfg[C_DERIVED] != 0.0, SLIDE_ITERATIONS)
    th1, th2, alpha, fN = z[0], z[1], z[2], z[3]
    q1 = phi1 + th1
    q2 = q1 + phi2 + th2
    px = l * (np.cos(q1) + np.cos(q2))
    py = l * (np.sin(q1) + np.sin(q2))
    ok = ok and math.isfinite(fN) and math.isfinite(q1) and math.isfinite(q2)
    fT = sigma * mu * fN
    rel = wrap(q2 - normal_of(sh, alpha))
    off, back = np.cos(rel), np.sin(rel)
    two = link1_margin(q1, xc, y0 - y, sh, l)
    lim = limit_margin(q1, q2, cfg[C_FACE] != 0.0)
    ev = _E_NONE
    if off < 0.0:
        ev = _E_SLID_OFF
    if back < 0.0:
        ev = _E_TO_L2
    if two < 0.0:
        ev = _E_TWO_POINT
    if lim < 0.0:
        ev = _E_LIMIT
    if fN < 0.0:
        ev = _E_SEPARATE
    margin = _margin5(off, back, two, lim, fN * l / k2)
    fR = abs(fN) * np.hypot(1.0, mu)
    return (ok, alpha, q1, q2, px, py, alpha, fN, fT, fR, ev, sigma, margin)


# -- link 2 -------------------------------------------------------------------------------

@jit_inline
def link2_normal_force(p, q1, q2, s):
    """Normal force of a link-2 contact at ``s`` from joint 2, from the torque balance with
    the longer lever (``-k2 theta2 / s`` or ``-k1 theta1 / lever``; each is 0/0 where its
    lever vanishes)."""
    phi1, phi2, k1, k2, mu, _, _, l, _, _ = _params(p)
    gamma = wrap(q2 - q1)
    lever = l * (np.cos(gamma) + mu * np.sin(gamma)) + s
    th1, th2 = q1 - phi1, gamma - phi2
    return -k2 * th2 / s if abs(s) >= abs(lever) else -k1 * th1 / lever


@jit_inline
def _link2_events(p, cy, q1, q2, s, fN, cfg):
    """Events of a link-2 contact (any shape): ``(event, px, py, fR, margin)``."""
    _, _, _, k2, mu, _, xc, l, _, _ = _params(p)
    ev = _E_NONE
    two = link1_margin(q1, xc, cy, shape_of(p), l)
    lim = limit_margin(q1, q2, cfg[C_FACE] != 0.0)
    if s > l:
        ev = _E_TO_TK
    if two < 0.0:
        ev = _E_TWO_POINT
    if s < 0.0:
        ev = _E_TO_J2
    if lim < 0.0:
        ev = _E_LIMIT
    if fN < 0.0:
        ev = _E_SEPARATE
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    px, py = j2x + s * np.cos(q2), j2y + s * np.sin(q2)
    fR = abs(fN) * np.hypot(1.0, mu)
    margin = _margin5((l - s) / l, s / l, two, lim, fN * l / k2)
    return ev, px, py, fR, margin


@jit
def _link2_state(p, y, s, branch):
    """Link 2 tangent to the circle with the contact at ``s`` from joint 2 (closed form,
    elbow branch ``branch``): ``(q1, q2, res)``, ``res`` the joint-1 balance times ``s``."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(p)
    cy = y0 - y
    q1 = elbow_angle(xc, l, cy, np.hypot(s, r), branch)
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    q2 = np.arctan2(cy - j2y, xc - j2x) - np.arctan2(r, s)
    gamma = wrap(q2 - q1)
    th1, th2 = q1 - phi1, gamma - phi2
    lever = l * np.cos(gamma) + s + mu * l * np.sin(gamma)
    res = (s * k1 * th1 - k2 * th2 * lever) / k2
    return q1, q2, res


@jit
def _newton_s(p, y, branch, u0, tol=1e-12, maxit=25, du_max=0.25, backtracks=4):
    """Newton in ``s`` on :func:`_link2_state`'s residual (forward-difference slope,
    backtracking): ``(s, ok)``."""
    u = u0
    ok = False
    f = _link2_state(p, y, u, branch)[2]
    best, since = np.inf, 0.0
    eps = 1e-7
    live = True
    for _ in range(maxit):
        conv = abs(f) < tol
        if conv:
            ok = True
        best, since, stalled = _stalled(best, since, abs(f), 1.0)
        if conv or not math.isfinite(f) or stalled:
            live = False
            break
        df = _link2_state(p, y, u + eps, branch)[2] - f
        if not math.isfinite(df):
            df = f - _link2_state(p, y, u - eps, branch)[2]
        step = _clip(-f * eps / df, -du_max, du_max)
        flat = (abs(step) <= 1e-12 * _max(1.0, abs(u))) and (abs(f) < 1e-10)
        if flat:
            ok = True
        if not math.isfinite(step) or flat:
            live = False
            break
        fn = _link2_state(p, y, u + step, branch)[2]
        for _ in range(backtracks):
            if abs(fn) <= 2.0 * abs(f) + 1e-12:
                break
            step *= 0.5
            fn = _link2_state(p, y, u + step, branch)[2]
        u = u + step
        f = fn
    if live and abs(f) < tol:
        ok = True
    return u, ok


@jit
def _link2_residual_slope(p, y, q1):
    """The joint-1 residual of link 2 tangent to the circle at link-1 angle ``q1`` and its
    derivative in ``q1`` (``k2`` units; NaN where joint 2 is inside the circle).

    Link 2's direction is the direction from joint 2 to the centre turned by the tangent's
    angle ``beta`` (``sin beta = r / dist``, ``cos beta = s / dist``), so one arctangent
    gives the angle between the links; Newton's inner loop calls this."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(p)
    cy = y0 - y
    c1, s1 = np.cos(q1), np.sin(q1)
    dx, dy = xc - l * c1, cy - l * s1
    ddx, ddy = l * s1, -l * c1
    dist2 = dx * dx + dy * dy
    s = np.sqrt(dist2 - r * r)
    cq2, sq2 = (dx * s + dy * r) / dist2, (dy * s - dx * r) / dist2
    cg, sg = cq2 * c1 + sq2 * s1, sq2 * c1 - cq2 * s1
    radial = dx * ddx + dy * ddy
    dq2 = (dx * ddy - dy * ddx) / dist2 + r * radial / (dist2 * s)
    ds = radial / s
    gamma = np.arctan2(sg, cg)
    dgamma = dq2 - 1.0
    th1, th2 = q1 - phi1, gamma - phi2
    lever = l * cg + s + mu * l * sg
    dlever = l * (mu * cg - sg) * dgamma + ds
    fN = -k2 * th2 / s
    dfN = -k2 * (dgamma * s - th2 * ds) / (s * s)
    return (k1 * th1 + fN * lever) / k2, (k1 + dfN * lever + fN * dlever) / k2


@jit
def _newton_q(p, y, u0, tol=1e-12, maxit=25, du_max=0.25, backtracks=4):
    """Newton in ``q1`` with the analytic slope of :func:`_link2_residual_slope`."""
    u = u0
    ok = False
    f, df = _link2_residual_slope(p, y, u)
    best, since = np.inf, 0.0
    live = True
    for _ in range(maxit):
        conv = abs(f) < tol
        if conv:
            ok = True
        best, since, stalled = _stalled(best, since, abs(f), 1.0)
        step = _clip(-f / df, -du_max, du_max)
        flat = (abs(step) <= 1e-12 * _max(1.0, abs(u))) and (abs(f) < 1e-10)
        if flat:
            ok = True
        if conv or flat or not math.isfinite(f) or not math.isfinite(step) or stalled:
            live = False
            break
        fn, dfn = _link2_residual_slope(p, y, u + step)
        for _ in range(backtracks):
            if abs(fn) <= 2.0 * abs(f) + 1e-12:
                break
            step *= 0.5
            fn, dfn = _link2_residual_slope(p, y, u + step)
        u = u + step
        f, df = fn, dfn
    if live and abs(f) < tol:
        ok = True
    return u, ok


@jit_inline
def link2_at_angle(p, y, q1):
    """Link 2 tangent to the object for the link-1 angle ``q1``: ``(s, q2, res)``, the
    contact's distance from joint 2 (NaN where joint 2 is inside), the link-2 angle and the
    joint-1 torque residual (``k2`` units)."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(p)
    sh = shape_of(p)
    cy = y0 - y
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    if sh[0] == CIRCLE:
        dx, dy = xc - j2x, cy - j2y
        dist = np.hypot(dx, dy)
        q2 = np.arctan2(dy, dx) - np.arcsin(r / dist)
        s = np.sqrt(dist * dist - r * r)
    else:
        q2, s, _ = tangent_from(sh, j2x, j2y, xc, cy)
    gamma = wrap(q2 - q1)
    th1, th2 = q1 - phi1, gamma - phi2
    fN = -k2 * th2 / s
    res = (k1 * th1 + fN * (l * np.cos(gamma) + s + mu * l * np.sin(gamma))) / k2
    return s, q2, res


@jit
def _link2_shape_at(p, y, t):
    """The boundary point of parameter ``t``, the cosine and sine of its normal angle (link
    2's angle when it is tangent there), the boundary's first and second derivatives there
    and ``t`` (:func:`grasplib.engine.objects.frame`: one sine and cosine of ``t``)."""
    x, yy, dx, dy, ddx, ddy, c2, s2 = frame(shape_of(p), t)
    return p[_XC] + x, p[_Y0] - y + yy, c2, s2, dx, dy, ddx, ddy, t


@jit
def _link2_shape_core(p, s, at):
    """Joint 2 and the residuals of link 2 tangent at ``at`` with the contact at ``s`` from
    joint 2: ``(f0, f1, q1, th1, th2, cg, sg, lever, j2x, j2y, rho)``. The link-2 angle
    relative to link 1, ``gamma``, and its cosine and sine come from the unit vectors of the
    two links; two square roots and one arctangent in all."""
    phi1, phi2, k1, k2, mu, _, _, l, _, _ = _params(p)
    tx, ty, c2, s2 = at[0], at[1], at[2], at[3]
    j2x, j2y = tx - s * c2, ty - s * s2
    q1 = np.arctan2(j2y, j2x)
    rho = np.sqrt(j2x * j2x + j2y * j2y)
    c1, s1 = j2x / rho, j2y / rho
    cg, sg = c2 * c1 + s2 * s1, s2 * c1 - c2 * s1
    th1, th2 = q1 - phi1, np.arctan2(sg, cg) - phi2
    lever = l * cg + s + mu * l * sg
    f0, f1 = (rho - l) / l, (s * k1 * th1 - k2 * th2 * lever) / k2
    return f0, f1, q1, th1, th2, cg, sg, lever, j2x, j2y, rho


@jit
def _link2_shape_res(p, s, at):
    """Residuals ``(|J2| - l) / l`` and the joint-1 balance times ``s`` of link 2 tangent at
    the boundary point ``at`` (:func:`_link2_shape_at`) with the contact at ``s`` from joint
    2, and ``(q1, q2)``."""
    f0, f1, q1 = _link2_shape_core(p, s, at)[:3]
    return f0, f1, q1, normal_angle(shape_of(p), at[8])


@jit
def _link2_shape_state(p, y, s, t):
    """Link 2 tangent to a general shape at boundary parameter ``t``, the contact at ``s``
    from joint 2: residuals ``(|J2| - l) / l`` and the joint-1 balance times ``s``, and
    ``(q1, q2)``."""
    return _link2_shape_res(p, s, _link2_shape_at(p, y, t))


@jit
def _link2_shape_res_jac(p, s, t, at):
    """The residuals of :func:`_link2_shape_res` at ``(s, t)`` (``at`` from
    :func:`_link2_shape_at` at ``t``) and their Jacobian in ``(s, t)``, sharing the
    trigonometry: ``(f0, f1, j00, j01, j10, j11)``. Along ``s`` joint 2 moves back along link
    2; along ``t`` the boundary point moves by the tangent and link 2 turns with the normal,
    at the rate ``(X' Y'' - Y' X'') / (X'^2 + Y'^2)``."""
    phi1, phi2, k1, k2, mu, _, _, l, _, _ = _params(p)
    c2, s2, dx, dy, ddx, ddy = at[2], at[3], at[4], at[5], at[6], at[7]
    f0, f1, q1, th1, th2, cg, sg, lever, j2x, j2y, rho = _link2_shape_core(p, s, at)
    dq2 = (dx * ddy - dy * ddx) / (dx * dx + dy * dy)
    rho2 = j2x * j2x + j2y * j2y
    dlever = l * (mu * cg - sg)  # d lever / d gamma
    # d/ds: J2 moves by -(cos q2, sin q2)
    ax, ay = -c2, -s2
    dq1 = (j2x * ay - j2y * ax) / rho2
    j00 = (j2x * ax + j2y * ay) / rho / l
    j10 = (k1 * th1 + s * k1 * dq1 - k2 * (-dq1 * lever + th2 * (1.0 - dlever * dq1))) / k2
    # d/dt: J2 moves by P' + s (sin q2, -cos q2) dq2
    bx, by = dx + s * s2 * dq2, dy - s * c2 * dq2
    dq1 = (j2x * by - j2y * bx) / rho2
    dg = dq2 - dq1
    j01 = (j2x * bx + j2y * by) / rho / l
    j11 = (s * k1 * dq1 - k2 * (dg * lever + th2 * dlever * dg)) / k2
    return f0, f1, j00, j01, j10, j11


@jit
def _solve2(a00, a01, a10, a11, b0, b1):
    """:func:`solve_small` for a 2 x 2 system in scalars (the same operations in the same
    order, no arrays): ``(x0, x1, det)``."""
    if abs(a10) > abs(a00):
        a00, a01, a10, a11, b0, b1 = a10, a11, a00, a01, b1, b0
        det = -1.0
    else:
        det = 1.0
    det *= a00
    if a00 == 0.0:
        return _NAN, _NAN, 0.0
    m = a10 / a00
    a11 -= m * a01
    b1 -= m * b0
    det *= a11
    if a11 == 0.0:
        return _NAN, _NAN, 0.0
    x1 = b1 / a11
    return (b0 - a01 * x1) / a00, x1, det


@jit
def _newton_link2_shape(p, y, s0, t0, tol=1e-12, maxit=40, dz_max=0.25):
    """2-D Newton in ``(s, t)`` with the analytic Jacobian (:func:`_link2_shape_res_jac`),
    clipped steps and the stall rule (a clipped step counts half): ``(s, t, ok)``."""
    zs, zt = s0, t0
    ok = False
    best, since = np.inf, 0.0
    full = True
    for _ in range(maxit):
        f0, f1, j00, j01, j10, j11 = _link2_shape_res_jac(p, zs, zt, _link2_shape_at(p, y, zt))
        conv = abs(f0) < tol and abs(f1) < tol
        if conv:
            ok = True
        best, since, stalled = _stalled(best, since, _max(abs(f0), abs(f1)),
                                        1.0 if full else 0.5)
        if conv or not (math.isfinite(f0) and math.isfinite(f1)) or stalled:
            break
        finite = (math.isfinite(j00) and math.isfinite(j01) and math.isfinite(j10)
                  and math.isfinite(j11))
        ds, dt, det = _solve2(j00, j01, j10, j11, -f0, -f1) if finite else (_NAN, _NAN,
                                                                              _NAN)
        if not (math.isfinite(det) and abs(det) > 1e-300):
            ds, dt = _NAN, _NAN
        full = abs(ds) <= dz_max and abs(dt) <= dz_max
        zs = zs + _clip(ds, -dz_max, dz_max)
        zt = zt + _clip(dt, -dz_max, dz_max)
    return zs, zt, ok


@jit
def _eval_link2(p, y, u, sigma, q2_last, cfg):
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(p)
    cy = y0 - y
    if p[_KIND] != CIRCLE:
        # 2-D Newton in (s, t) from the last state; on entering link 2 and near joint 2
        # (sigma +-1) the solution keeps joint 2 on its side of the line from the base to
        # the object centre (the other side is another equilibrium)
        s, t, ok = _newton_link2_shape(p, y, u, param_of_normal(shape_of(p), q2_last))
        _, _, q1, q2 = _link2_shape_state(p, y, s, t)
        br = elbow_branch(q1, xc, cy)
        other = sigma != 0.0 and br != sigma
        if other:
            s, q1, q2, t = _NAN, _NAN, _NAN, _NAN
        fN = link2_normal_force(p, q1, q2, s)
        ok = (ok and not other and math.isfinite(q1) and math.isfinite(q2)
              and (math.isfinite(fN) or s <= 0.0))
        ev, px, py, fR, margin = _link2_events(p, cy, q1, q2, s, fN, cfg)
        return (ok, s, q1, q2, px, py, t, fN, mu * fN, fR, ev,
                br if s < 0.05 * l else 0.0, margin)
    if sigma != 0.0:  # near joint 2: the unknown is s
        s, ok = _newton_s(p, y, sigma, u)
        q1, q2, _ = _link2_state(p, y, s, sigma)
    else:
        q1, ok = _newton_q(p, y, u)
        s, q2, _ = link2_at_angle(p, y, q1)
    fN = link2_normal_force(p, q1, q2, s)
    ok = ok and math.isfinite(q1) and math.isfinite(q2) and (math.isfinite(fN) or s <= 0.0)
    ev, px, py, fR, margin = _link2_events(p, cy, q1, q2, s, fN, cfg)
    near = s < 0.05 * l
    branch = elbow_branch(q1, xc, cy) if near else 0.0
    uu = s if near else q1
    return (ok, uu, q1, q2, px, py, q2, fN, mu * fN, fR, ev, branch, margin)


# -- joint 2 ------------------------------------------------------------------------------

@jit
def _eval_joint2(p, y, u, sigma, cfg):
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(p)
    sh = shape_of(p)
    cy = y0 - y
    if sh[0] == CIRCLE:
        q1 = elbow_angle(xc, l, cy, r, sigma)
    else:
        q1 = ring_angle(sh, 0.0, 0.0, l, xc, cy, sigma)
    ok = math.isfinite(q1)
    q2 = q1 + phi2
    th1 = q1 - phi1
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    alpha = boundary_param(sh, j2x, j2y, xc, cy)
    nu = normal_of(sh, alpha)
    fN = -k1 * th1 / (l * (np.cos(q1 - nu) - mu * np.sin(q1 - nu)))
    ok = ok and math.isfinite(fN)
    dx, dy = xc - j2x, cy - j2y
    # a small dead band at the vertex keeps a contact arriving from one link from bouncing
    # straight back onto it (a straight joint, where both tests meet)
    band = 1e-6 * l
    if sh[0] == CIRCLE:  # where the centre lies along each link from joint 2
        along2 = dx * np.cos(q2) + dy * np.sin(q2)
        along1 = dx * np.cos(q1) + dy * np.sin(q1)
    else:  # the same for the normal at joint 2
        dist = np.hypot(dx, dy)
        along2, along1 = dist * np.sin(q2 - nu), dist * np.sin(q1 - nu)
    ev = _E_NONE
    if along2 > band:
        ev = _E_TO_L2
    if along1 < -band:
        ev = _E_TO_L1
    lim = limit_margin(q1, q2, cfg[C_FACE] != 0.0)
    if lim < 0.0:
        ev = _E_LIMIT
    if fN < 0.0:
        ev = _E_SEPARATE
    fR = abs(fN) * np.hypot(1.0, mu)
    margin = _margin4((band - along2) / l, (along1 + band) / l, lim, fN * l / k2)
    return (ok, u, q1, q2, j2x, j2y, alpha, fN, mu * fN, fR, ev, sigma, margin)


# -- link 1 -------------------------------------------------------------------------------

@jit
def _eval_link1(p, y, u, sigma, cfg):
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(p)
    sh = shape_of(p)
    cy = y0 - y
    if sh[0] == CIRCLE:
        rc = np.hypot(xc, cy)
        delta = np.arctan2(xc, cy)
        ok = rc >= r
        q1 = np.arccos(_clip(r / rc, -1.0, 1.0)) - delta
        a1 = np.sqrt(_max(rc * rc - r * r, 0.0))
        alpha = q1
    else:
        q1, a1, alpha = tangent_from(sh, 0.0, 0.0, xc, cy)
        ok = math.isfinite(q1)
    th1 = q1 - phi1
    q2 = q1 + phi2
    fN = -k1 * th1 / a1
    ok = ok and math.isfinite(fN)
    fR = abs(fN) * (np.hypot(1.0, mu) if cfg[C_LINK1_FORCE] == _KINETIC else 1.0)
    ev = _E_NONE
    # the wrap test and link 2 meeting the object are yes/no tests: clearance -1 or 1
    discrete = False
    if cfg[C_LINK1] == _L1_REPEAT:  # the wrap test at every step
        if wrap_test(q1, xc, cy, sh, l, np.bool_(True)):
            ev = _E_WRAP_OK
            discrete = True
    if a1 > l:
        ev = _E_TO_L2
    if link2_penetrates(q1, q2, xc, cy, sh, l) and a1 <= l:
        ev = _E_TWO_POINT
        discrete = True
    lim = limit_margin(q1, q2, cfg[C_FACE] != 0.0)
    if lim < 0.0:
        ev = _E_LIMIT
    if th1 > 0.0:
        ev = _E_SEPARATE
    px, py = a1 * np.cos(q1), a1 * np.sin(q1)
    margin = _margin4(-1.0 if discrete else 1.0, (l - a1) / l, lim, -th1)
    return (ok, u, q1, q2, px, py, alpha, fN, mu * fN, fR, ev, sigma, margin)


@jit_inline
def evaluate(case, p, y, A, q1_last, q2_last, fn_last, cfg):
    """Solve contact case ``case`` for the grasp of column ``p`` at travel ``y``.

    ``A`` holds the grasp's case data ``(u, sigma, psx, psy, ys, alpha_s)``: ``u`` the
    unknown's guess (``alpha`` for the sliding tip, ``s`` or ``q1`` on link 2), ``sigma``
    the slip direction or elbow branch, ``psx, psy, ys, alpha_s`` where and when the tip
    stuck; ``q1_last, q2_last, fn_last`` the last equilibrium. Returns the
    :data:`EVAL_FIELDS`.
    """
    u, sigma = A[0], A[1]
    if case == _TS:
        return _eval_tip_stick(p, y, u, sigma, A[2], A[3], A[4], A[5], cfg)
    if case == _TK:
        return _eval_tip_slide(p, y, u, sigma, q1_last, q2_last, fn_last, cfg)
    if case == _L2:
        return _eval_link2(p, y, u, sigma, q2_last, cfg)
    if case == _J2:
        return _eval_joint2(p, y, u, sigma, cfg)
    return _eval_link1(p, y, u, sigma, cfg)


# -- two contacts (the travel continued after two-point contact) -----------------------------

@jit
def _two_point_forces(p, cy, q1, a1, j2x, j2y, q2, s, sigma, on_link2):
    """Normal forces of a two-point state: link 1 tangent at distance ``a1`` from the base;
    link 2 tangent at ``s`` from joint 2 (``on_link2``) or its tip on the object (``s``
    unused, the force along the object's normal there). Returns ``(q1, q2, fN1, fN2, ok)``."""
    phi1, phi2, k1, k2, mu, _, xc, l, _, _ = _params(p)
    th1 = q1 - phi1
    if on_link2:
        gamma = wrap(q2 - q1)
        th2 = gamma - phi2
        fN2 = -k2 * th2 / s
        lever2 = fN2 * (l * np.cos(gamma) + s + mu * l * np.sin(gamma))
        ok = (s <= l) and (s >= 0.0)
    else:
        tx, ty = j2x + l * np.cos(q2), j2y + l * np.sin(q2)
        sh = shape_of(p)
        nu = normal_of(sh, boundary_param(sh, tx, ty, xc, cy))
        psi, rho = np.arctan2(ty, tx), np.hypot(tx, ty)
        th2 = wrap(q2 - q1) - phi2
        a2 = np.cos(q2 - nu) - sigma * mu * np.sin(q2 - nu)
        fN2 = -k2 * th2 / (l * a2)
        lever2 = rho * fN2 * (np.cos(psi - nu) - sigma * mu * np.sin(psi - nu))
        ok = math.isfinite(q2)
    fN1 = -(k1 * th1 + lever2) / a1
    ok = ok and math.isfinite(fN1) and math.isfinite(fN2) and a1 <= l
    return q1, q2, fN1, fN2, ok


@jit
def two_point_state(p, y, on_link2, q2_prev, sigma=1.0):
    """Equilibrium with two contacts: link 1 and link 2 (``on_link2``) or the tip.

    Used to continue the travel after two-point contact. Link 1 stays tangent to the object
    (closed form on a circle, the shape's tangent otherwise); link 2 is tangent to it, or its
    tip lies on it (the crossing nearest ``q2_prev``). The two normal forces follow from the
    two torque balances, with kinetic friction at both contacts (along link 2 towards joint
    2; at a sliding tip with slip direction ``sigma``). Returns ``(q1, q2, fN1, fN2, ok)``;
    ``ok`` is False where the geometry has no solution (contact beyond a link's end, joint 2
    inside the object).
    """
    _, _, _, _, _, r, xc, l, y0, _ = _params(p)
    sh = shape_of(p)
    cy = y0 - y
    q2, s = _NAN, _NAN
    c0, c1 = _NAN, _NAN
    if sh[0] == CIRCLE:
        rc = np.hypot(xc, cy)
        q1 = np.arccos(r / rc) - np.arctan2(xc, cy)
        a1 = np.sqrt(rc * rc - r * r)
        j2x, j2y = l * np.cos(q1), l * np.sin(q1)
        dx, dy = xc - j2x, cy - j2y
        dist = np.hypot(dx, dy)
        beta = np.arctan2(dy, dx)
        if on_link2:
            q2 = beta - np.arcsin(r / dist)
            s = np.sqrt(dist * dist - r * r)
        else:
            half = np.arccos((l * l + dist * dist - r * r) / (2.0 * l * dist))
            c0, c1 = beta - half, beta + half
    else:  # the same geometry from the shape's tangents and ring points
        q1, a1, _ = tangent_from(sh, 0.0, 0.0, xc, cy)
        j2x, j2y = l * np.cos(q1), l * np.sin(q1)
        if on_link2:
            q2, s, _ = tangent_from(sh, j2x, j2y, xc, cy)
        else:
            c0 = ring_angle(sh, j2x, j2y, l, xc, cy, -1.0)
            c1 = ring_angle(sh, j2x, j2y, l, xc, cy, 1.0)
    if not on_link2:  # the tip on the object: the crossing nearest the last link 2
        d0, d1 = abs(wrap(c0 - q2_prev)), abs(wrap(c1 - q2_prev))
        # np.argmin over (d0, d1): the first NaN, else the first smallest
        pick0 = (d0 != d0) or (d1 == d1 and d0 <= d1)
        q2 = c0 if pick0 else c1
    return _two_point_forces(p, cy, q1, a1, j2x, j2y, q2, s, sigma, on_link2)
