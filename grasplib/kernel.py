"""Compiled stepping of grasps against a circle: the engine's hot loop, one grasp at a time.

:class:`grasplib.simulate._Engine` advances a batch of grasps in lockstep, one vectorised
call per contact case and trial. On small batches that costs about 1.6 ms of fixed numpy
overhead per call, whatever the number of grasps in it. This module runs the same trials
(:meth:`_Engine._iterate`: a continuation step, a bracket trial or the event itself, with the
same acceptance, step-size and bracketing rules) as compiled scalar code, grasp after grasp,
until each grasp reaches an event to fire or the end of its branch. The engine then handles
those events with its vectorised methods, as before, and calls the kernel again.

The case solvers here are the circle's closed forms and Newton iterations of
:mod:`grasplib.contact`, written operation for operation as they are there, so the results
agree to round-off (bit for bit on CPUs where numpy's transcendental functions round as
libm's do; on others, such as AVX-512 ones, in the last bits: ``tests/test_kernel.py``
checks the agreement within tolerances derived from one-ulp perturbations): the contact
equations still have one definition each, in :mod:`grasplib.contact`; this is their compiled
transcription for the circle. A change to a case's equations there must be made here too;
``tests/test_kernel.py`` fails until it is.

Only the circle and the cases tip stick, tip slide, link 2 and joint 2 are compiled (link 1
is an ordinary case only with ``Options(link1='repeat')``, and other shapes go through their
Python primitives); the engine steps everything else itself.

Compiled with numba through :func:`grasplib._jit.jit` (``error_model='numpy'``: a division
by zero gives IEEE infinities and NaNs, as numpy does; the machine code cached on disk where
a cache can be written, and reused by later processes).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .codes import Case, Event, Outcome

__all__ = ["COMPILED_CASES", "STATUS_FIRE", "STATUS_DEAD", "STATUS_DONE", "EVAL_FIELDS",
           "advance"]

#: Contact cases this kernel steps (the engine steps the others).
COMPILED_CASES = (int(Case.TIP_STICK), int(Case.TIP_SLIDE), int(Case.LINK2),
                  int(Case.JOINT2))
#: What :func:`advance` left each grasp with: an event to fire (its state in the output
#: row), a branch that ends (a fold: the engine's ``branch_end``), or decided / stopped.
STATUS_FIRE, STATUS_DEAD, STATUS_DONE = 0, 1, 2
#: Columns of the output rows: the fields of :class:`grasplib.contact.Eval`, in order.
EVAL_FIELDS = ("ok", "u", "q1", "q2", "px", "py", "alpha", "fN", "fT", "fR", "event",
               "branch", "margin")

_TS, _TK, _L2, _J2 = COMPILED_CASES
_E_SLIP, _E_PULL, _E_SEPARATE, _E_LIMIT, _E_TWO_POINT = (
    int(Event.SLIP), int(Event.PULL), int(Event.SEPARATE), int(Event.LIMIT),
    int(Event.TWO_POINT))
_E_TO_L2, _E_TO_J2, _E_TO_TK, _E_SLID_OFF, _E_TO_L1 = (
    int(Event.TO_LINK2), int(Event.TO_JOINT2), int(Event.TO_TIP_SLIDE), int(Event.SLID_OFF),
    int(Event.TO_LINK1))
_RUNNING, _MAX_TRAVEL, _SOLVER_FAILURE = (int(Outcome.RUNNING), int(Outcome.MAX_TRAVEL),
                                          int(Outcome.SOLVER_FAILURE))
_STEP, _BRACKET, _FIRE = 0, 1, 2
_HALF_PI = 0.5 * np.pi
_TWO_POINT_TOL = 1e-10
_STALL_ITERATIONS = 5
_NAN = np.nan


# -- numpy's elementwise rules for scalars -------------------------------------------------------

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
def _wrap(a):
    """:func:`grasplib.geometry.wrap_angle`."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


@jit
def _stalled(best, since, fabs, full):
    """:func:`grasplib.contact._stalled` for one entry."""
    if fabs < 0.5 * best:
        return fabs, 0, False
    since = since + full
    return best, since, since >= _STALL_ITERATIONS


@jit
def _params(P, i):
    """Column ``i`` of the parameter table: phi1, phi2, k1, k2, mu, r, xc, l, y0, elbow."""
    return (P[0, i], P[1, i], P[2, i], P[3, i], P[4, i], P[5, i], P[6, i], P[7, i], P[8, i],
            P[9, i])


# -- geometry (circle) ------------------------------------------------------------------------

@jit
def _tip_ik(x2, y2, l, elbow):
    """:func:`grasplib.geometry.tip_inverse_kinematics`."""
    cg = (x2 * x2 + y2 * y2) / (2.0 * l * l) - 1.0
    ok = (cg <= 1.0) and (cg >= -1.0)
    gamma = elbow * np.arccos(_clip(cg, -1.0, 1.0))
    q1 = np.arctan2(y2, x2) - 0.5 * gamma
    return q1, q1 + gamma, ok


@jit
def _link1_margin(q1, cx, cy, r, l):
    """:func:`grasplib.contact.link1_margin` (circle)."""
    d = -cx * np.sin(q1) + cy * np.cos(q1)
    t = cx * np.cos(q1) + cy * np.sin(q1)
    if t >= 0.0 and t <= l:
        return (abs(d) - (r - _TWO_POINT_TOL * l)) / l
    return 1.0


@jit
def _limit_margin(q1, q2, face):
    """:func:`grasplib.contact.limit_margin`."""
    m = q1
    if face:
        m = _fmin(_fmin(m, np.sin(q1) + np.sin(q2)), _HALF_PI - q1)
    return m


@jit
def _margin4(a, b, c, d):
    """:func:`grasplib.contact._margin` of four parts."""
    return _clip(_min(_min(_min(a, b), c), d), -1.0, 1.0)


@jit
def _margin5(a, b, c, d, e):
    """:func:`grasplib.contact._margin` of five parts."""
    return _clip(_min(_min(_min(_min(a, b), c), d), e), -1.0, 1.0)


@jit
def _elbow_branch(q1, xc, cy):
    return 1.0 if q1 >= np.arctan2(cy, xc) else -1.0


@jit
def _elbow_angle(xc, l, cy, dist, branch):
    """:func:`grasplib.contact._elbow_angle`."""
    rc = np.hypot(xc, cy)
    m = (rc * rc + l * l - dist * dist) / (2.0 * l * rc)
    return np.arctan2(cy, xc) + branch * np.arccos(m)


# -- the cases ------------------------------------------------------------------------------
# Each returns the Eval fields (ok, u, q1, q2, px, py, alpha, fN, fT, fR, event, branch,
# margin) for grasp i at travel y; P is the parameter table (see advance).

@jit
def _eval_tip_stick(P, i, y, u, sigma, psx, psy, ys, alpha_s, mu_static, face):
    phi1, phi2, k1, k2, mu, r, xc, l, y0, elbow = _params(P, i)
    cy = y0 - y
    px = psx
    py = psy - (y - ys)
    alpha = alpha_s
    nu = alpha
    rho = np.hypot(px, py)
    q1, q2, ok = _tip_ik(px, py, l, elbow)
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
    m = mu * mu_static
    ev = 0
    two, lim = _link1_margin(q1, xc, cy, r, l), _limit_margin(q1, q2, face)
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


@jit
def _tip_slide_residual(P, i, y, z, sigma, derived):
    """:func:`grasplib.contact._tip_slide_residual` (circle)."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(P, i)
    th1, th2, al, fn = z[0], z[1], z[2], z[3]
    cy = y0 - y
    q1 = phi1 + th1
    q2 = q1 + phi2 + th2
    tx = l * (np.cos(q1) + np.cos(q2))
    ty = l * (np.sin(q1) + np.sin(q2))
    psi = np.arctan2(ty, tx)
    rho = np.hypot(tx, ty)
    nu = al
    b2 = -nu if derived else nu
    a2 = np.cos(q2 + b2) - sigma * mu * np.sin(q2 + b2)
    a1 = np.cos(psi - nu) - sigma * mu * np.sin(psi - nu)
    ex, ey = tx - xc - r * np.sin(al), ty - cy + r * np.cos(al)
    f = np.empty(4)
    f[0] = ex / l
    f[1] = ey / l
    f[2] = (k2 * th2 + l * fn * a2) / k2
    f[3] = (k1 * th1 + rho * fn * a1) / k2
    return f


@jit
def _tip_slide_jacobian(P, i, z, sigma, derived):
    """:func:`grasplib.contact._tip_slide_jacobian` (circle)."""
    phi1, phi2, k1, k2, mu, r, _, l, _, _ = _params(P, i)
    th1, th2, al, fn = z[0], z[1], z[2], z[3]
    q1 = phi1 + th1
    q2 = q1 + phi2 + th2
    tx = l * (np.cos(q1) + np.cos(q2))
    ty = l * (np.sin(q1) + np.sin(q2))
    rho2 = tx * tx + ty * ty
    rho = np.sqrt(rho2)
    psi = np.arctan2(ty, tx)
    dtx2, dty2 = -l * np.sin(q2), l * np.cos(q2)
    dpsi2 = (tx * dty2 - ty * dtx2) / rho2
    drho2 = (tx * dtx2 + ty * dty2) / rho
    sb = -1.0 if derived else 1.0
    nu, dnu = al, 1.0
    dpx, dpy = r * np.cos(al), r * np.sin(al)
    b2 = sb * nu
    c2, s2 = np.cos(q2 + b2), np.sin(q2 + b2)
    a2 = c2 - sigma * mu * s2
    da2 = -s2 - sigma * mu * c2
    c1, s1 = np.cos(psi - nu), np.sin(psi - nu)
    a1 = c1 - sigma * mu * s1
    da1 = -s1 - sigma * mu * c1
    jac = np.empty((4, 4))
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
    return jac


@jit
def _solve_tip_slide(P, i, y, z0, sigma, derived, maxit=40, tol=1e-12):
    """:func:`grasplib.contact.solve_tip_slide` for one grasp."""
    z = z0.copy()
    ok = False
    best, since = np.inf, 0
    full = 1
    for _ in range(maxit):
        f = _tip_slide_residual(P, i, y, z, sigma, derived)
        fabs = _max(_max(_max(abs(f[0]), abs(f[1])), abs(f[2])), abs(f[3]))
        conv = abs(f[0]) < tol and abs(f[1]) < tol and abs(f[2]) < tol and abs(f[3]) < tol
        if conv:
            ok = True
        best, since, stalled = _stalled(best, since, fabs, full)
        finite = np.all(np.isfinite(f))
        if conv or not finite or stalled:
            break
        jac = _tip_slide_jacobian(P, i, z, sigma, derived)
        det = np.linalg.det(jac) if np.all(np.isfinite(jac)) else _NAN  # numba refuses NaN
        if math.isfinite(det) and abs(det) > 1e-300:
            step = np.linalg.solve(jac, -f)
        else:
            step = np.full(4, _NAN)
        full = 1
        for k in range(4):
            if not abs(step[k]) <= 0.5:
                full = 0
        for k in range(4):
            z[k] = z[k] + _clip(step[k], -0.5, 0.5)
    return z, ok


@jit
def _eval_tip_slide(P, i, y, u, sigma, q1_last, q2_last, fn_last, derived, face):
    phi1, phi2, _, k2, mu, r, xc, l, y0, _ = _params(P, i)
    z0 = np.empty(4)
    z0[0] = q1_last - phi1
    z0[1] = _wrap(q2_last - q1_last) - phi2
    z0[2] = u
    z0[3] = fn_last
    z, ok = _solve_tip_slide(P, i, y, z0, sigma, derived)
    th1, th2, alpha, fN = z[0], z[1], z[2], z[3]
    q1 = phi1 + th1
    q2 = q1 + phi2 + th2
    px = l * (np.cos(q1) + np.cos(q2))
    py = l * (np.sin(q1) + np.sin(q2))
    ok = ok and math.isfinite(fN) and math.isfinite(q1) and math.isfinite(q2)
    fT = sigma * mu * fN
    # _tip_slide_events
    rel = _wrap(q2 - alpha)
    off, back = np.cos(rel), np.sin(rel)
    two, lim = _link1_margin(q1, xc, y0 - y, r, l), _limit_margin(q1, q2, face)
    ev = 0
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


@jit
def _link2_state(P, i, y, s, branch):
    """:func:`grasplib.contact._link2_state`: ``(q1, q2, res)``."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(P, i)
    cy = y0 - y
    q1 = _elbow_angle(xc, l, cy, np.hypot(s, r), branch)
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    q2 = np.arctan2(cy - j2y, xc - j2x) - np.arctan2(r, s)
    gamma = _wrap(q2 - q1)
    th1, th2 = q1 - phi1, gamma - phi2
    lever = l * np.cos(gamma) + s + mu * l * np.sin(gamma)
    res = (s * k1 * th1 - k2 * th2 * lever) / k2
    return q1, q2, res


@jit
def _newton_s(P, i, y, branch, u0, tol=1e-12, maxit=25, du_max=0.25, backtracks=4):
    """:func:`grasplib.contact._newton` on the residual of :func:`_link2_state` in ``s``."""
    u = u0
    ok = False
    f = _link2_state(P, i, y, u, branch)[2]
    best, since = np.inf, 0
    eps = 1e-7
    live = True
    for _ in range(maxit):
        conv = abs(f) < tol
        if conv:
            ok = True
        best, since, stalled = _stalled(best, since, abs(f), 1)
        if conv or not math.isfinite(f) or stalled:
            live = False
            break
        df = _link2_state(P, i, y, u + eps, branch)[2] - f
        if not math.isfinite(df):
            df = f - _link2_state(P, i, y, u - eps, branch)[2]
        step = _clip(-f * eps / df, -du_max, du_max)
        flat = (abs(step) <= 1e-12 * _max(1.0, abs(u))) and (abs(f) < 1e-10)
        if flat:
            ok = True
        if not math.isfinite(step) or flat:
            live = False
            break
        fn = _link2_state(P, i, y, u + step, branch)[2]
        for _ in range(backtracks):
            if abs(fn) <= 2.0 * abs(f) + 1e-12:
                break
            step *= 0.5
            fn = _link2_state(P, i, y, u + step, branch)[2]
        u = u + step
        f = fn
    if live and abs(f) < tol:
        ok = True
    return u, ok


@jit
def _link2_residual_slope(P, i, y, q1):
    """:func:`grasplib.contact._link2_residual_slope`."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(P, i)
    cy = y0 - y
    c1, s1 = np.cos(q1), np.sin(q1)
    dx, dy = xc - l * c1, cy - l * s1
    ddx, ddy = l * s1, -l * c1
    dist2 = dx * dx + dy * dy
    dist = np.sqrt(dist2)
    ddist = (dx * ddx + dy * ddy) / dist
    s = np.sqrt(dist2 - r * r)
    q2 = np.arctan2(dy, dx) - np.arcsin(r / dist)
    dq2 = (dx * ddy - dy * ddx) / dist2 + r * ddist / (dist * s)
    ds = dist * ddist / s
    gamma = _wrap(q2 - q1)
    dgamma = dq2 - 1.0
    th1, th2 = q1 - phi1, gamma - phi2
    cg, sg = np.cos(gamma), np.sin(gamma)
    lever = l * cg + s + mu * l * sg
    dlever = l * (mu * cg - sg) * dgamma + ds
    fN = -k2 * th2 / s
    dfN = -k2 * (dgamma * s - th2 * ds) / (s * s)
    return (k1 * th1 + fN * lever) / k2, (k1 + dfN * lever + fN * dlever) / k2


@jit
def _newton_q(P, i, y, u0, tol=1e-12, maxit=25, du_max=0.25, backtracks=4):
    """:func:`grasplib.contact._newton_slope` on :func:`_link2_residual_slope`."""
    u = u0
    ok = False
    f, df = _link2_residual_slope(P, i, y, u)
    best, since = np.inf, 0
    live = True
    for _ in range(maxit):
        conv = abs(f) < tol
        if conv:
            ok = True
        best, since, stalled = _stalled(best, since, abs(f), 1)
        step = _clip(-f / df, -du_max, du_max)
        flat = (abs(step) <= 1e-12 * _max(1.0, abs(u))) and (abs(f) < 1e-10)
        if flat:
            ok = True
        if conv or flat or not math.isfinite(f) or not math.isfinite(step) or stalled:
            live = False
            break
        fn, dfn = _link2_residual_slope(P, i, y, u + step)
        for _ in range(backtracks):
            if abs(fn) <= 2.0 * abs(f) + 1e-12:
                break
            step *= 0.5
            fn, dfn = _link2_residual_slope(P, i, y, u + step)
        u = u + step
        f, df = fn, dfn
    if live and abs(f) < tol:
        ok = True
    return u, ok


@jit
def _link2_at_angle(P, i, y, q1):
    """:func:`grasplib.contact.link2_at_angle` (circle): ``(s, q2)``."""
    _, _, _, _, _, r, xc, l, y0, _ = _params(P, i)
    cy = y0 - y
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    dx, dy = xc - j2x, cy - j2y
    dist = np.hypot(dx, dy)
    q2 = np.arctan2(dy, dx) - np.arcsin(r / dist)
    s = np.sqrt(dist * dist - r * r)
    return s, q2


@jit
def _eval_link2(P, i, y, u, sigma, face):
    """:func:`grasplib.contact._eval_link2` (circle)."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(P, i)
    if sigma != 0.0:
        s, ok = _newton_s(P, i, y, sigma, u)
        q1, q2, _ = _link2_state(P, i, y, s, sigma)
    else:
        q1, ok = _newton_q(P, i, y, u)
        s, q2 = _link2_at_angle(P, i, y, q1)
    # link2_normal_force
    gamma = _wrap(q2 - q1)
    lever = l * (np.cos(gamma) + mu * np.sin(gamma)) + s
    th1, th2 = q1 - phi1, gamma - phi2
    fN = -k2 * th2 / s if abs(s) >= abs(lever) else -k1 * th1 / lever
    ok = ok and math.isfinite(q1) and math.isfinite(q2) and (math.isfinite(fN) or s <= 0.0)
    cy = y0 - y
    # _link2_events
    ev = 0
    two, lim = _link1_margin(q1, xc, cy, r, l), _limit_margin(q1, q2, face)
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
    near = s < 0.05 * l
    branch = _elbow_branch(q1, xc, cy) if near else 0.0
    uu = s if near else q1
    return (ok, uu, q1, q2, px, py, q2, fN, mu * fN, fR, ev, branch, margin)


@jit
def _eval_joint2(P, i, y, u, sigma, face):
    """:func:`grasplib.contact._eval_joint2` (circle)."""
    phi1, phi2, k1, k2, mu, r, xc, l, y0, _ = _params(P, i)
    cy = y0 - y
    q1 = _elbow_angle(xc, l, cy, r, sigma)
    ok = math.isfinite(q1)
    q2 = q1 + phi2
    th1 = q1 - phi1
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    alpha = np.arctan2(j2x - xc, cy - j2y)
    nu = alpha
    fN = -k1 * th1 / (l * (np.cos(q1 - nu) - mu * np.sin(q1 - nu)))
    ok = ok and math.isfinite(fN)
    dx, dy = xc - j2x, cy - j2y
    ev = 0
    band = 1e-6 * l
    along2 = dx * np.cos(q2) + dy * np.sin(q2)
    along1 = dx * np.cos(q1) + dy * np.sin(q1)
    if along2 > band:
        ev = _E_TO_L2
    if along1 < -band:
        ev = _E_TO_L1
    lim = _limit_margin(q1, q2, face)
    if lim < 0.0:
        ev = _E_LIMIT
    if fN < 0.0:
        ev = _E_SEPARATE
    fR = abs(fN) * np.hypot(1.0, mu)
    margin = _margin4((band - along2) / l, (along1 + band) / l, lim, fN * l / k2)
    return (ok, u, q1, q2, j2x, j2y, alpha, fN, mu * fN, fR, ev, sigma, margin)


@jit
def _evaluate(case, P, i, y, A, q1_last, q2_last, fn_last, mu_static, derived, face):
    """:func:`grasplib.contact.evaluate` for grasp ``i`` (a compiled case)."""
    u, sigma, psx, psy, ys, alpha_s = A[0, i], A[1, i], A[2, i], A[3, i], A[4, i], A[5, i]
    if case == _TS:
        return _eval_tip_stick(P, i, y, u, sigma, psx, psy, ys, alpha_s, mu_static, face)
    if case == _TK:
        return _eval_tip_slide(P, i, y, u, sigma, q1_last, q2_last, fn_last, derived, face)
    if case == _L2:
        return _eval_link2(P, i, y, u, sigma, face)
    return _eval_joint2(P, i, y, u, sigma, face)


# -- one trial (simulate._Engine._iterate and the methods it calls) ------------------------------

@jit
def _record_force(S, i, f, stuck):
    """``_Engine._record_force``: raise the peak forces to ``f`` (the one without the stuck
    tip only if the tip is not stuck)."""
    S[_FMAX, i] = _max(S[_FMAX, i], f)
    if not stuck:
        S[_FMAX_FREE, i] = _max(S[_FMAX_FREE, i], f)


@jit
def _peak(S, W, i, y2, f2, stuck):
    """``_Engine._peak``: the parabola through the last three accepted states."""
    y0, y1, f0, f1 = W[0, i], W[1, i], W[2, i], W[3, i]
    d1 = (f1 - f0) / (y1 - y0)
    a = ((f2 - f1) / (y2 - y1) - d1) / (y2 - y0)
    top = (f1 >= f0) and (f1 >= f2) and (a < 0.0)
    ys = _clip(0.5 * (y0 + y1) - d1 / (2.0 * a), y0, y2)
    fs = f0 + d1 * (ys - y0) + a * (ys - y0) * (ys - y1)
    fs = _min(fs, f1 + abs(f1 - f0) + abs(f2 - f1))
    if top and math.isfinite(fs):
        _record_force(S, i, fs, stuck)
    W[0, i], W[1, i], W[2, i], W[3, i] = y1, y2, f1, f2


# rows of the float state table S (see advance)
(_Y, _H, _Q1, _Q2, _ALPHA, _RATE0, _RATE1, _YB, _GA, _GB, _FMAX, _FMAX_FREE, _FLAST,
 _FNLAST) = range(14)
# entries of the row that carries a solve (EVAL_FIELDS, then the travel)
(_R_OK, _R_U, _R_Q1, _R_Q2, _R_PX, _R_PY, _R_ALPHA, _R_FN, _R_FT, _R_FR, _R_EVENT, _R_BRANCH,
 _R_MARGIN, _R_Y) = range(14)
# rows of the integer state table N
_CASE, _MODE, _OUTCOME, _STEPS, _STALLS, _SIDE, _BISECT = range(7)


@jit
def _trial_travel(S, N, i, tol):
    """``_Engine._bracket_trial`` and the choice of the trial travel: ``(ytry, secant)``."""
    y, yb, ga, gb = S[_Y, i], S[_YB, i], S[_GA, i], S[_GB, i]
    w = yb - y
    t = ga / (ga - gb)
    secant = (ga > 0.0) and (gb < 0.0) and math.isfinite(t) and N[_BISECT, i] == 0
    edge = _min(0.5 * tol, 0.25 * w)
    mode = N[_MODE, i]
    if mode == _STEP:
        return y + S[_H, i], secant
    if mode == _BRACKET:
        return (_clip(y + t * w, y + edge, yb - edge) if secant else y + 0.5 * w), secant
    return yb, secant


@jit
def _continues(S, i, y, ytry, q1, q2, alpha, ok, stepping, max_turn):
    """``_Engine._continues``: ``(ok, turn, rate0, rate1)``."""
    d1 = _wrap(q1 - S[_Q1, i])
    turn = _max(abs(d1), abs(_wrap(q2 - S[_Q2, i])))
    d_alpha = abs(_wrap(alpha - S[_ALPHA, i]))
    if not math.isnan(d_alpha):
        turn = _max(turn, d_alpha)
    dy = ytry - y
    d2 = _wrap(q2 - q1 - S[_Q2, i] + S[_Q1, i])
    dev = _max(abs(d1 - S[_RATE0, i] * dy), abs(d2 - S[_RATE1, i] * dy))
    bent = dev > _max(0.5 * _max(abs(d1), abs(d2)), 0.1 * max_turn)
    ok = ok and (turn <= max_turn) and not (bent and stepping)
    return ok, turn, d1 / dy, d2 / dy


@jit
def _accept(S, N, A, W, i, ytry, ev, stuck, max_travel):
    """``_Engine._accept`` of the solve ``ev`` (the Eval fields) at travel ``ytry``."""
    S[_Y, i] = ytry
    A[0, i], A[1, i] = ev[_R_U], ev[_R_BRANCH]
    S[_Q1, i], S[_Q2, i] = ev[_R_Q1], ev[_R_Q2]
    S[_ALPHA, i], S[_FLAST, i] = ev[_R_ALPHA], ev[_R_FR]
    S[_FNLAST, i] = ev[_R_FN]
    S[_GA, i] = ev[_R_MARGIN]
    _record_force(S, i, ev[_R_FR], stuck)
    _peak(S, W, i, ytry, ev[_R_FR], stuck)
    N[_STEPS, i] += 1
    if S[_Y, i] > max_travel:
        N[_OUTCOME, i] = _MAX_TRAVEL


@jit
def _advance(S, N, A, W, i, mode, y, ytry, ev, good, turn, rates, hmax, stuck, l, cfg):
    """``_Engine._advance``: accept a good solve, adapt the step; True where the branch ends
    in a run of steps without progress."""
    max_turn, max_travel, max_stalls = cfg[1], cfg[2], cfg[6]
    small = good and (ytry - y < 1e-6 * l)
    if small:
        N[_STALLS, i] += 1
    elif good:
        N[_STALLS, i] = 0
    fold = small and N[_STALLS, i] >= max_stalls
    f_old = S[_FLAST, i]
    if good:
        _accept(S, N, A, W, i, ytry, ev, stuck, max_travel)
        S[_RATE0, i], S[_RATE1, i] = rates
    calm = abs(ev[_R_FR] - f_old) <= 0.05 * _max(abs(ev[_R_FR]), f_old) + 1e-12
    if mode == _STEP and good and (turn < 0.5 * max_turn) and calm:
        S[_H, i] = _min(2.0 * S[_H, i], hmax)
    if mode == _FIRE and good:
        N[_MODE, i] = _STEP
        S[_H, i] *= 0.125
    return fold


@jit
def _narrow(S, N, i, mode, ytry, margin, ok, trig, good, secant, width, tol):
    """``_Engine._narrow``: open, narrow and close the event bracket."""
    stepping, bracket = mode == _STEP, mode == _BRACKET
    shorten = stepping and not ok and (S[_H, i] > 4.0 * tol)
    if shorten:
        S[_H, i] *= 0.25
    start = stepping and (trig or not ok) and not shorten
    if start:
        N[_MODE, i] = _BRACKET
    if start or (bracket and not good):
        S[_YB, i] = ytry
        S[_GB, i] = margin if ok else _NAN
    if start:
        N[_SIDE, i] = 0
        N[_BISECT, i] = 0
    if bracket:  # Illinois: an end kept twice in a row has its clearance halved
        side = N[_SIDE, i]
        if good and side == -1:
            S[_GB, i] *= 0.5
        if not good and ok and side == 1:
            S[_GA, i] *= 0.5
        N[_SIDE, i] = -1 if good else 1
        N[_BISECT, i] = 1 if (secant and S[_YB, i] - S[_Y, i] > 0.5 * width) else 0
    if (start or bracket) and (S[_YB, i] - S[_Y, i] <= tol):
        N[_MODE, i] = _FIRE


@jit
def _trial(P, S, N, A, W, i, tol, hmax, cfg, ev):
    """One ``_Engine._iterate`` trial of grasp ``i``: returns 1 to fire (the state at the
    event in ``ev``: the Eval fields and the travel), 2 if the branch ends, 0 to go on."""
    case, mode, y = N[_CASE, i], N[_MODE, i], S[_Y, i]
    width = S[_YB, i] - y
    ytry, secant = _trial_travel(S, N, i, tol)
    sol = _evaluate(case, P, i, ytry, A, S[_Q1, i], S[_Q2, i], S[_FNLAST, i], cfg[3],
                    cfg[4] != 0.0, cfg[5] != 0.0)
    ev[0], ev[1], ev[2], ev[3], ev[4], ev[5] = 1.0 if sol[0] else 0.0, sol[1], sol[2], sol[3], \
        sol[4], sol[5]
    ev[6], ev[7], ev[8], ev[9], ev[10] = sol[6], sol[7], sol[8], sol[9], float(sol[10])
    ev[11], ev[12], ev[13] = sol[11], sol[12], ytry
    ok, turn, rate0, rate1 = _continues(S, i, y, ytry, sol[2], sol[3], sol[6], sol[0],
                                        mode == _STEP, cfg[1])
    trig = sol[10] != 0
    good = ok and not trig
    fold = _advance(S, N, A, W, i, mode, y, ytry, ev, good, turn, (rate0, rate1), hmax,
                    case == _TS, P[7, i], cfg)
    _narrow(S, N, i, mode, ytry, sol[12], ok, trig, good, secant, width, tol)
    if mode == _FIRE and ok and trig:
        return 1
    if (mode == _FIRE and not ok) or fold:
        return 2
    return 0


@jit
def advance(idx: np.ndarray, P: np.ndarray, S: np.ndarray, N: np.ndarray, A: np.ndarray,
            W: np.ndarray, tol: np.ndarray, hmax: np.ndarray, cfg: np.ndarray,
            out: np.ndarray) -> np.ndarray:
    """Step grasps ``idx`` (each in a compiled case) until each has an event to fire, a
    branch that ends, or is decided.

    Engine units throughout: lengths in ``l``, forces in ``k2 / l``, angles in radians. The
    tables are the engine's state, changed in place as ``_Engine._iterate`` changes its arrays.

    Parameters
    ----------
    idx : int array
        The grasps (columns of the tables) to step.
    P : (10, n) float array
        Per grasp: phi1, phi2, k1, k2, mu, r, xc, l, y0, elbow.
    S : (14, n) float array
        y, h, q1, q2, alpha, the two rates, yb, ga, gb, fmax, fmax_free, f_last, fn_last.
    N : (7, n) int64 array
        case, mode, outcome, steps, stalls, side, bisect.
    A : (6, n) float array
        The case data u, sigma, psx, psy, ys, alpha_s.
    W : (4, n) float array
        The peak window: y0, y1, f0, f1.
    tol, hmax : (n,) float arrays
        Event tolerance and largest step per grasp.
    cfg : float array
        max_steps, max_turn, max_travel, static_friction, eq5 'derived' (1/0), limit 'face'
        (1/0), max_stalls.
    out : (14, len(idx)) float array
        Receives, for a grasp to fire, the :data:`EVAL_FIELDS` at the event and its travel.

    Returns
    -------
    int array
        Per grasp of ``idx``: :data:`STATUS_FIRE`, :data:`STATUS_DEAD` (a fold: the branch
        ends) or :data:`STATUS_DONE` (decided: maximum travel, or the step budget spent, a
        solver failure).
    """
    status = np.empty(idx.size, dtype=np.int64)
    row = np.empty(14)
    max_steps = cfg[0]
    for j in range(idx.size):
        i = idx[j]
        st = STATUS_DONE
        while True:
            res = _trial(P, S, N, A, W, i, tol[i], hmax[i], cfg, row)
            if res == 1:
                st = STATUS_FIRE
                out[:, j] = row
                break
            if res == 2:
                st = STATUS_DEAD
                break
            if N[_OUTCOME, i] != _RUNNING:
                break
            if N[_STEPS, i] > max_steps:
                N[_OUTCOME, i] = _SOLVER_FAILURE
                break
        status[j] = st
    return status
