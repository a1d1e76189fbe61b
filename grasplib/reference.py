"""Scalar reference implementation of the default reading (MODEL.md sections 1-8).

This module is a deliberately plain, slow, self-contained re-implementation of the grasp
simulation of Dollar & Howe (2005) exactly as the project's modelling notes describe it:
the robot advances in fixed travel steps ``dy``; at every step the current contact state is
solved (closed forms for link-1 tangency and the stuck tip, one ``scipy.optimize.root`` solve
for link-2 contact, the sliding tip and the joint-2 vertex), then the events and transitions
of MODEL.md section 6 are checked in the stated order.  At a stick -> slip breakaway the
release of MODEL.md 5.4 is followed at the fixed travel of that step (the tip sliding along
the object, a free flight towards the rest shape, sampled with bisection at their ends) to
the state the finger lands in.

It exists as a baseline for benchmarks and as an independent cross-check of the fast solver.
It imports nothing from the rest of :mod:`grasplib`.

Units: link length l = 1, k2 = 1, k1 = ``k_ratio``; forces are reported as f_R l / k_T with
k_T = k1 k2 / (k1 + k2).  Angles are in degrees in the public API, radians inside.

Contact-state names used in ``cases``:

``"L1"``  inner face of link 1 (link 2 unloaded),
``"L2"``  inner face of link 2,
``"TS"``  tip sticking (static friction),
``"TK"``  tip sliding (kinetic friction),
``"J2"``  joint-2 vertex,
``"free"`` finger back at rest after a separation, object moving towards the next contact,
``"flight"`` the finger released at a breakaway, clear of the object (MODEL.md 5.4),
``"L1+L2"``, ``"L1+tip"``, ``"L2+L1"``, ``"tip+L1"``  the final two-point contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import root

from .codes import Outcome
from .geometry import offsets, series_stiffness

__all__ = ["reference_simulate", "reference_grasp_range", "OUTCOMES", "FIRST_CONTACTS"]

#: Outcomes this implementation reports (labels of :class:`grasplib.codes.Outcome`; a
#: successful link-1 wrap is reported as ``enveloping``).
OUTCOMES = tuple(o.label for o in (
    Outcome.ENVELOPING, Outcome.NOT_ENVELOPING, Outcome.LINK1_WRAP_FAILED,
    Outcome.DEFLECTION_LIMIT, Outcome.NO_CONTACT, Outcome.OUTSIDE, Outcome.SLID_OFF,
    Outcome.ESCAPED, Outcome.MAX_TRAVEL, Outcome.SOLVER_FAILURE))
FIRST_CONTACTS = ("tip", "link2", "link1", "joint2", "none")

L = 1.0  # link length
K2 = 1.0  # stiffness of joint 2
PEN_TOL = 1e-10  # penetration tolerance for two-point detection (MODEL.md section 6)
RES_TOL = 1e-9  # accepted residual of a root solve
HALF_PI = 0.5 * math.pi
TWO_PI = 2.0 * math.pi


class _SolverFailure(Exception):
    """Raised when a mandatory root solve does not converge."""


# ---------------------------------------------------------------------------------------------
# Geometry helpers
# ---------------------------------------------------------------------------------------------


def _unit(q: float) -> tuple[float, float]:
    """Unit vector at angle ``q`` (rad) from +x."""
    return math.cos(q), math.sin(q)


def _normal(q: float) -> tuple[float, float]:
    """Inner normal (-sin q, cos q) of a link at angle ``q``."""
    return -math.sin(q), math.cos(q)


def _dot(a: tuple[float, float], b: tuple[float, float]) -> float:
    return a[0] * b[0] + a[1] * b[1]


def _cross(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Scalar cross product of two plane vectors, a_x b_y - a_y b_x (counter-clockwise > 0)."""
    return a[0] * b[1] - a[1] * b[0]


def _sub(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    return a[0] - b[0], a[1] - b[1]


def _kinematics(
    th1: float, th2: float, phi1: float, phi2: float
) -> tuple[float, float, tuple[float, float], tuple[float, float]]:
    """Forward kinematics (eq. 3): absolute angles q1, q2, joint 2 and tip positions."""
    q1 = phi1 + th1
    q2 = q1 + phi2 + th2
    j2 = (L * math.cos(q1), L * math.sin(q1))
    tip = (j2[0] + L * math.cos(q2), j2[1] + L * math.sin(q2))
    return q1, q2, j2, tip


def _alpha_of(p: tuple[float, float], c: tuple[float, float]) -> float:
    """Contact angle of point ``p`` about centre ``c``: p - c ~ (sin a, -cos a) (MODEL.md 2)."""
    return math.atan2(p[0] - c[0], -(p[1] - c[1]))


def _segment_distance(
    c: tuple[float, float], a: tuple[float, float], q: float
) -> tuple[float, float]:
    """Distance from ``c`` to the segment a -> a + l u(q) and the unclamped foot parameter."""
    u = _unit(q)
    t = _dot(_sub(c, a), u)
    tc = min(max(t, 0.0), L)
    p = (a[0] + tc * u[0], a[1] + tc * u[1])
    return math.hypot(c[0] - p[0], c[1] - p[1]), t


def _unwrap_ccw(alpha: float, ref: float) -> float:
    """Angle ``alpha`` unwrapped counter-clockwise from ``ref``: ref + ((alpha - ref) mod 2 pi)."""
    return ref + (alpha - ref) % TWO_PI


def _enclosure_ok(alpha1: float, alpha_t: float) -> bool:
    """Enclosure test alpha_1 < 90 deg < alpha_T* (MODEL.md 7.1, 7.2)."""
    return alpha1 < HALF_PI < _unwrap_ccw(alpha_t, alpha1)


def _link1_test(q1: float, j2: tuple[float, float], c: tuple[float, float], r: float) -> bool:
    """Joint-2 actuation test at the instant a link-1 contact begins (MODEL.md 7.1)."""
    d_vec = _sub(c, j2)
    d = math.hypot(*d_vec)
    if d <= r or d - r > L:
        return False  # J2 inside the object, or link 2 cannot reach it
    base = math.atan2(d_vec[1], d_vec[0])
    if math.sqrt(d * d - r * r) <= L:
        q2p = base - math.asin(r / d)  # far tangent: link 2 touches with its side
    else:
        cos_arg = (L * L + d * d - r * r) / (2.0 * L * d)
        q2p = base - math.acos(min(1.0, max(-1.0, cos_arg)))  # link 2 touches with its tip
    tip_p = (j2[0] + L * math.cos(q2p), j2[1] + L * math.sin(q2p))
    return _enclosure_ok(q1, _alpha_of(tip_p, c))


def _rest_overlaps(phi1: float, phi2: float, c: tuple[float, float], r: float) -> bool:
    """Whether the undeflected finger intersects the open disc at ``c``."""
    q1, q2, j2, _ = _kinematics(0.0, 0.0, phi1, phi2)
    d1, _ = _segment_distance(c, (0.0, 0.0), q1)
    d2, _ = _segment_distance(c, j2, q2)
    return min(d1, d2) < r - PEN_TOL


# ---------------------------------------------------------------------------------------------
# First contact (MODEL.md section 4)
# ---------------------------------------------------------------------------------------------


@dataclass
class _Contact:
    """A first-contact candidate: centre height and the touched feature."""

    y: float
    feature: str  # "L1", "L1_outer", "L2", "L2_outer", "O", "J2", "tip"


def _first_contact(
    phi1: float, phi2: float, r: float, x_c: float, y_max: float = math.inf
) -> _Contact | None:
    """Highest centre height <= ``y_max`` at which the circle on x = x_c touches the rest finger."""
    q1, q2, j2, tip = _kinematics(0.0, 0.0, phi1, phi2)
    cands: list[_Contact] = []
    for a, q, name in (((0.0, 0.0), q1, "L1"), (j2, q2, "L2")):
        cq, sq = math.cos(q), math.sin(q)
        if abs(cq) < 1e-12:
            continue
        for s, suffix in ((1.0, ""), (-1.0, "_outer")):
            y = a[1] + (s * r + (x_c - a[0]) * sq) / cq
            t = (x_c - a[0]) * cq + (y - a[1]) * sq
            if 0.0 <= t <= L:
                cands.append(_Contact(y, name + suffix))
    for p, name in (((0.0, 0.0), "O"), (j2, "J2"), (tip, "tip")):
        dx = x_c - p[0]
        if abs(dx) <= r:
            cands.append(_Contact(p[1] + math.sqrt(r * r - dx * dx), name))
    cands = [cd for cd in cands if cd.y <= y_max]
    if not cands:
        return None
    return max(cands, key=lambda cd: cd.y)


# ---------------------------------------------------------------------------------------------
# Contact-state solutions (MODEL.md section 5)
# ---------------------------------------------------------------------------------------------


@dataclass
class _Sol:
    """A solved finger configuration in one contact state."""

    case: str
    th1: float
    th2: float
    fn: float  # normal force
    ft: float = 0.0  # tangential force (tip states; positive pushes the tip to smaller alpha)
    alpha: float = 0.0  # contact angle on the object
    s: float = 0.0  # contact position along the link (a1 for L1, s for L2)
    sigma: float = 1.0  # slip direction of a sliding tip
    p_stuck: tuple[float, float] = (0.0, 0.0)  # stuck material point at travel y_s (TS)
    y_stuck: float = 0.0

    def force(self, mu: float) -> float:
        """Resultant contact force f_R (not normalised)."""
        if self.case == "TS":
            return math.hypot(self.fn, self.ft)
        return max(self.fn, 0.0) * math.sqrt(1.0 + mu * mu)


def _solve(fun, x0: list[float]) -> np.ndarray | None:
    """One root solve; returns the solution or None if it did not converge."""
    with np.errstate(all="ignore"):
        sol = root(fun, np.asarray(x0, dtype=float), method="hybr", options={"xtol": 1e-13})
        if not np.all(np.isfinite(sol.x)):
            return None
        res = np.max(np.abs(fun(sol.x)))
    if not np.isfinite(res) or res > RES_TOL:
        return None
    return sol.x


def _solve_l1(x_c: float, yc: float, r: float, q1_prev: float, phi1: float, k1: float) -> _Sol:
    """Link-1 tangency (closed form, root nearest the previous q1)."""
    rho = math.hypot(x_c, yc)
    if rho < r:
        raise _SolverFailure("L1: centre closer to the base than r")
    delta = math.atan2(x_c, yc)
    a = math.acos(r / rho)
    roots = (a - delta, -a - delta)

    def dist(q: float) -> float:
        return abs((q - q1_prev + math.pi) % TWO_PI - math.pi)

    q1 = min(roots, key=dist)
    a1 = x_c * math.cos(q1) + yc * math.sin(q1)
    th1 = q1 - phi1
    fn = -k1 * th1 / a1 if a1 != 0.0 else math.inf
    return _Sol("L1", th1, 0.0, fn, alpha=q1, s=a1)


def _l2_residual(x, c, r, phi1, phi2, k1, mu):
    th1, th2, fn = x
    q1, q2, j2, _ = _kinematics(th1, th2, phi1, phi2)
    d = _sub(c, j2)
    s = _dot(d, _unit(q2))
    gamma = phi2 + th2
    return [
        _dot(d, _normal(q2)) - r,
        K2 * th2 + fn * s,
        k1 * th1 + fn * (L * math.cos(gamma) + s) + mu * fn * L * math.sin(gamma),
    ]


def _solve_l2(prev: _Sol, c, r, phi1, phi2, k1, mu) -> _Sol:
    """Link-2 contact: Newton (hybr) from the previous step."""
    x = _solve(lambda v: _l2_residual(v, c, r, phi1, phi2, k1, mu), [prev.th1, prev.th2, prev.fn])
    if x is None:
        raise _SolverFailure("L2 solve did not converge")
    th1, th2, fn = (float(v) for v in x)
    q1, q2, j2, _ = _kinematics(th1, th2, phi1, phi2)
    s = _dot(_sub(c, j2), _unit(q2))
    return _Sol("L2", th1, th2, fn, alpha=q2, s=s)


def _solve_ts(prev: _Sol, y: float, phi1, phi2, k1) -> _Sol:
    """Stuck tip: closed-form inverse kinematics (eq. 1) and the 2x2 force balance."""
    px, py = prev.p_stuck[0], prev.p_stuck[1] - (y - prev.y_stuck)
    rho2 = px * px + py * py
    cos_g = rho2 / (2.0 * L * L) - 1.0
    if not -1.0 <= cos_g <= 1.0:
        raise _SolverFailure("TS: stuck point out of reach")
    gamma = math.acos(cos_g)
    th2 = gamma - phi2
    th1 = math.atan2(py, px) - 0.5 * gamma - phi1
    q1, q2, _, _ = _kinematics(th1, th2, phi1, phi2)
    rho = math.sqrt(rho2)
    psi = math.atan2(py, px)
    al = prev.alpha
    # -k2 th2 = l [fN cos(q2-a) - fT sin(q2-a)];  -k1 th1 = rho [fN cos(psi-a) - fT sin(psi-a)]
    m = np.array(
        [
            [L * math.cos(q2 - al), -L * math.sin(q2 - al)],
            [rho * math.cos(psi - al), -rho * math.sin(psi - al)],
        ]
    )
    rhs = np.array([-K2 * th2, -k1 * th1])
    try:
        fn, ft = (float(v) for v in np.linalg.solve(m, rhs))
    except np.linalg.LinAlgError as exc:
        raise _SolverFailure("TS: singular force balance") from exc
    return _Sol("TS", th1, th2, fn, ft=ft, alpha=al, p_stuck=prev.p_stuck, y_stuck=prev.y_stuck)


def _tk_residual(x, c, r, phi1, phi2, k1, mu, sigma):
    th1, th2, al, fn = x
    q1, q2, _, tip = _kinematics(th1, th2, phi1, phi2)
    rho = math.hypot(*tip)
    psi = math.atan2(tip[1], tip[0])
    return [
        tip[0] - (c[0] + r * math.sin(al)),
        tip[1] - (c[1] - r * math.cos(al)),
        K2 * th2 + L * fn * (math.cos(q2 - al) - sigma * mu * math.sin(q2 - al)),
        k1 * th1 + rho * fn * (math.cos(psi - al) - sigma * mu * math.sin(psi - al)),
    ]


def _try_tk(x0, c, r, phi1, phi2, k1, mu, sigma) -> _Sol | None:
    """Sliding-tip solve from ``x0``; None if it does not converge."""
    x = _solve(lambda v: _tk_residual(v, c, r, phi1, phi2, k1, mu, sigma), x0)
    if x is None:
        return None
    th1, th2, al, fn = (float(v) for v in x)
    return _Sol("TK", th1, th2, fn, ft=sigma * mu * fn, alpha=al, sigma=sigma)


def _tk_valid(sol: _Sol | None, phi1: float, phi2: float) -> bool:
    """Validity of a (snapped) sliding tip: f_N > 0, q1 >= 0, 0 <= q2 - alpha < 90 deg."""
    if sol is None:
        return False
    q1, q2, _, _ = _kinematics(sol.th1, sol.th2, phi1, phi2)
    d = q2 - sol.alpha
    return sol.fn > 0.0 and q1 >= 0.0 and math.sin(d) >= 0.0 and math.cos(d) > 0.0


def _solve_tk(prev: _Sol, c, r, phi1, phi2, k1, mu) -> _Sol:
    """Sliding tip: Newton continuation from the previous step."""
    sol = _try_tk([prev.th1, prev.th2, prev.alpha, prev.fn], c, r, phi1, phi2, k1, mu, prev.sigma)
    if sol is None:
        raise _SolverFailure("TK solve did not converge")
    return sol


def _j2_residual(x, c, r, phi1, k1, mu):
    th1, al, fn = x
    q1 = phi1 + th1
    j2 = (L * math.cos(q1), L * math.sin(q1))
    nf = (math.sin(al), -math.cos(al))
    t = (math.cos(al), math.sin(al))
    return [
        j2[0] - (c[0] + r * math.sin(al)),
        j2[1] - (c[1] - r * math.cos(al)),
        k1 * th1 - fn * (_cross(j2, nf) - mu * _cross(j2, t)),
    ]


def _solve_j2(prev: _Sol, c, r, phi1, k1, mu) -> _Sol:
    """Joint-2 vertex contact (th2 = 0): Newton from the previous step."""
    x = _solve(lambda v: _j2_residual(v, c, r, phi1, k1, mu), [prev.th1, prev.alpha, prev.fn])
    if x is None:
        raise _SolverFailure("J2 solve did not converge")
    th1, al, fn = (float(v) for v in x)
    return _Sol("J2", th1, 0.0, fn, alpha=al)


# ---------------------------------------------------------------------------------------------
# The release at a breakaway (MODEL.md 5.4)
#
# The released finger descends in its spring potential with the same damping at both joints,
# theta' = -K theta + J^T f (K = diag(k1, k2), J the tip's Jacobian with respect to
# (theta1, theta2), f the contact force on the finger at the tip), the object an obstacle at the
# fixed travel of the breakaway.  The tip slides along the circle while the descent presses it
# there; where it lifts off the finger flies free until a part of it meets the object.
# ---------------------------------------------------------------------------------------------

RELEASE_SAMPLES = 720  # samples of a release slide over a quarter turn of the contact angle
RELEASE_BISECTIONS = 50  # bisection steps that locate a stop, a departure or a touch
FLIGHT_TURN = 0.002  # largest turn of a joint per sample of the free flight (rad)
AT_REST = 1e-9  # deflections (rad) below which the flying finger is back at rest
RELEASE_LEGS = 8  # hand-overs between slide and flight within one release, at most


def _tip_pose(
    c: tuple[float, float], r: float, al: float, elbow: float, phi1: float, phi2: float
) -> tuple[float, float] | None:
    """Deflections (th1, th2) with the tip on the circle at contact angle ``al``.

    Inverse kinematics (eq. 1) on the elbow branch ``elbow`` (+1: gamma >= 0); None where the
    point is out of reach.
    """
    px, py = c[0] + r * math.sin(al), c[1] - r * math.cos(al)
    cos_g = (px * px + py * py) / (2.0 * L * L) - 1.0
    if not -1.0 <= cos_g <= 1.0:
        return None
    gamma = elbow * math.acos(cos_g)
    th1 = math.atan2(py, px) - 0.5 * gamma - phi1
    return th1, gamma - phi2


def _release_drive(
    th1: float, th2: float, al: float, sigma: float, phi1: float, phi2: float, k1: float,
    mu: float,
) -> tuple[float, float, float]:
    """Descent of the released finger with its tip sliding on the circle: (lam, v, den).

    The contact force on the finger is f = lam (n - mu u) (n the outward normal at ``al``,
    u = sigma t the sliding direction, kinetic friction against it).  With g = -K theta and
    the tip velocity without contact vg = J g, the tip velocity is vg + lam w with
    w = J J^T (n - mu u); ``lam`` keeps its normal component zero, ``v`` is its component
    along u and ``den`` = n . w (``den <= 0``: friction turns the normal force against the
    motion, a slide is unstable).
    """
    q1, q2, _, _ = _kinematics(th1, th2, phi1, phi2)
    n = (math.sin(al), -math.cos(al))
    u = (sigma * math.cos(al), sigma * math.sin(al))
    ja = (-L * (math.sin(q1) + math.sin(q2)), L * (math.cos(q1) + math.cos(q2)))  # dP/dth1
    jb = (-L * math.sin(q2), L * math.cos(q2))  # dP/dth2
    g1, g2 = -k1 * th1, -K2 * th2
    vg = (ja[0] * g1 + jb[0] * g2, ja[1] * g1 + jb[1] * g2)
    f = (n[0] - mu * u[0], n[1] - mu * u[1])
    t1, t2 = _dot(ja, f), _dot(jb, f)  # J^T f per unit lam
    w = (ja[0] * t1 + jb[0] * t2, ja[1] * t1 + jb[1] * t2)
    den = _dot(n, w)
    nv = _dot(n, vg)
    if den != 0.0:
        lam = -nv / den
    else:
        lam = math.copysign(math.inf, -nv) if nv != 0.0 else math.nan
    v = _dot(u, vg) + lam * _dot(u, w) if math.isfinite(lam) else math.nan
    return lam, v, den


def _release_stop(
    c: tuple[float, float], r: float, al: float, sigma: float, elbow: float, phi1: float,
    phi2: float, k1: float, mu: float,
) -> int:
    """State of the release slide at contact angle ``al``.

    Returns 0 the slide goes on, 1 it stops there (a sliding equilibrium, or friction jams
    the tip), 2 the finger leaves the object (or the tip cannot reach it).
    """
    pose = _tip_pose(c, r, al, elbow, phi1, phi2)
    if pose is None:
        return 2
    lam, v, den = _release_drive(pose[0], pose[1], al, sigma, phi1, phi2, k1, mu)
    if den <= 0.0:
        return 2 if lam > 0.0 else 1
    if lam <= 0.0:
        return 2
    return 1 if v <= 0.0 else 0


def _release_slide(
    c: tuple[float, float], r: float, al0: float, sigma: float, elbow: float, phi1: float,
    phi2: float, k1: float, mu: float,
) -> tuple[str | None, float, float, float, float]:
    """Slide of the released tip from contact angle ``al0`` in the direction ``sigma``.

    The contact angle is sampled at al0 + sigma j (pi/2) / 720, j = 1..720.  At each sample
    the slide is first tested for a stop or a departure (:func:`_release_stop`, located
    between samples by bisection), then the pose for link 1 penetrating the circle, link 2
    turning past the tip's tangent (sin(q2 - alpha) < 0), the tip sliding off
    (cos(q2 - alpha) < 0) and the deflection limit (q1 < 0).

    Returns
    -------
    tuple
        ``(kind, th1, th2, alpha, lam)`` with kind ``"stop"`` (a sliding equilibrium, ``lam``
        its normal force), ``"leave"`` (the finger lifts off there), ``"tip+L1"``, ``"L2"``,
        ``"slid_off"``, ``"limit"``, or None (nothing within a quarter turn).
    """
    def stop_at(al: float) -> int:
        return _release_stop(c, r, al, sigma, elbow, phi1, phi2, k1, mu)

    al_prev = al0
    for j in range(1, RELEASE_SAMPLES + 1):
        al = al0 + sigma * j * HALF_PI / RELEASE_SAMPLES
        stop = stop_at(al)
        if stop != 0:
            lo, hi = al_prev, al
            for _ in range(RELEASE_BISECTIONS):
                mid = 0.5 * (lo + hi)
                if stop_at(mid) == stop:
                    hi = mid
                else:
                    lo = mid
            # a stop is an equilibrium (either end); a departure leaves from where it must
            al = lo if stop == 1 else hi
            pose = _tip_pose(c, r, al, elbow, phi1, phi2)
            if pose is None:  # out of reach: leave from the last reachable point
                al = lo
                pose = _tip_pose(c, r, al, elbow, phi1, phi2)
            lam = _release_drive(pose[0], pose[1], al, sigma, phi1, phi2, k1, mu)[0]
            return ("stop" if stop == 1 else "leave"), pose[0], pose[1], al, lam
        th1, th2 = _tip_pose(c, r, al, elbow, phi1, phi2)
        q1, q2, _, _ = _kinematics(th1, th2, phi1, phi2)
        d1, _ = _segment_distance(c, (0.0, 0.0), q1)
        kind = None
        if d1 < r - PEN_TOL:
            kind = "tip+L1"
        elif math.sin(q2 - al) < 0.0:
            kind = "L2"
        elif math.cos(q2 - al) < 0.0:
            kind = "slid_off"
        elif q1 < 0.0:
            kind = "limit"
        if kind is not None:
            return kind, th1, th2, al, math.nan
        al_prev = al
    return None, math.nan, math.nan, math.nan, math.nan


def _flight_pose(th1: float, th2: float, s: float, k1: float) -> tuple[float, float]:
    """Deflections of the free flight, theta_i(s) = theta_i(0) exp(-k_i s / max(k1, k2))."""
    k_max = max(k1, K2)
    return th1 * math.exp(-k1 / k_max * s), th2 * math.exp(-K2 / k_max * s)


def _touch(
    th1: float, th2: float, c: tuple[float, float], r: float, phi1: float, phi2: float
) -> tuple[str, float, float]:
    """The part of the finger nearest to meeting the circle: (kind, clearance, foot).

    Kinds: ``"L1"`` / ``"L2"`` the interior of link 1 / link 2 with the circle on its inner
    side (``foot``: the contact position along link 2), ``"J2"`` joint 2, ``"tip"`` the tip
    with the centre on the inner side of link 2's line, ``"outside"`` a link (or the tip)
    with the circle on its outer side.
    """
    q1, q2, j2, tip = _kinematics(th1, th2, phi1, phi2)
    d1, t1 = _segment_distance(c, (0.0, 0.0), q1)
    d2, t2 = _segment_distance(c, j2, q2)
    g1 = d1 - r if 0.0 < t1 < L else math.inf
    g2 = d2 - r if 0.0 < t2 < L else math.inf
    inner1 = _dot(c, _normal(q1)) >= 0.0
    inner2 = _dot(_sub(c, j2), _normal(q2)) >= 0.0
    gt = math.hypot(*_sub(tip, c)) - r
    gj = math.hypot(*_sub(j2, c)) - r
    kind, gap = ("L1" if inner1 else "outside"), g1
    if gt < gap:
        kind, gap = ("tip" if inner2 else "outside"), gt
    if g2 < gap:
        kind, gap = ("L2" if inner2 else "outside"), g2
    if gj < gap:
        kind, gap = "J2", gj
    return kind, gap, t2


def _release_flight(
    th1: float, th2: float, c: tuple[float, float], r: float, phi1: float, phi2: float,
    k1: float,
) -> tuple[str | None, float, float, float]:
    """Free flight of the released finger from deflections (th1, th2), clear of the circle.

    The descent without contact (:func:`_flight_pose`) is sampled so that no joint turns by
    more than :data:`FLIGHT_TURN` per sample, until a part of the finger penetrates the
    circle by more than ``PEN_TOL`` l; the touching pose is then located by bisection.

    Returns
    -------
    tuple
        ``(kind, th1, th2, foot)``: kind and foot as :func:`_touch` at the first touch (the
        pose just before it), or kind None and the rest pose if the finger comes back to rest
        without meeting the circle.
    """
    k_max = max(k1, K2)
    c1, c2 = k1 / k_max, K2 / k_max
    s = 0.0
    while True:
        e1, e2 = abs(th1) * math.exp(-c1 * s), abs(th2) * math.exp(-c2 * s)
        if max(e1, e2) < AT_REST:
            return None, 0.0, 0.0, math.nan
        s_new = s + min(FLIGHT_TURN / max(c1 * e1, c2 * e2), 0.5 / min(c1, c2))
        if _touch(*_flight_pose(th1, th2, s_new, k1), c, r, phi1, phi2)[1] < -PEN_TOL * L:
            lo, hi = s, s_new
            for _ in range(RELEASE_BISECTIONS):
                mid = 0.5 * (lo + hi)
                if _touch(*_flight_pose(th1, th2, mid, k1), c, r, phi1, phi2)[1] < -PEN_TOL * L:
                    hi = mid
                else:
                    lo = mid
            kind, _, foot = _touch(*_flight_pose(th1, th2, hi, k1), c, r, phi1, phi2)
            return (kind, *_flight_pose(th1, th2, lo, k1), foot)
        s = s_new


# ---------------------------------------------------------------------------------------------
# The grasp simulation
# ---------------------------------------------------------------------------------------------


@dataclass
class _Grasp:
    """Mutable bookkeeping of one simulated grasp."""

    phi1: float
    phi2: float
    k1: float
    mu: float
    r: float
    x_c: float
    dy: float
    max_travel: float
    y: float = 0.0  # travel since the first contact
    yc: float = 0.0  # current centre height
    sol: _Sol | None = None
    outcome: str | None = None
    first_contact: str = "none"
    f_max: float = 0.0
    n_steps: int = 0
    cases: list[str] = field(default_factory=list)

    # -- helpers ---------------------------------------------------------------------------

    @property
    def c(self) -> tuple[float, float]:
        return (self.x_c, self.yc)

    def _enter(self, sol: _Sol) -> None:
        self.sol = sol
        if not self.cases or self.cases[-1] != sol.case:
            self.cases.append(sol.case)

    def _record(self, sol: _Sol) -> None:
        self.f_max = max(self.f_max, sol.force(self.mu))

    def _finish_two_point(self, name: str) -> None:
        """Two-point contact: travel stops, enclosure test with the tip of link 2 (7.2)."""
        q1, _, _, tip = _kinematics(self.sol.th1, self.sol.th2, self.phi1, self.phi2)
        self.cases.append(name)
        ok = _enclosure_ok(q1, _alpha_of(tip, self.c))
        self.outcome = Outcome.ENVELOPING.label if ok else Outcome.NOT_ENVELOPING.label

    # -- contact start (first contact and re-contact after separation) --------------------

    def _start_contact(self, initial: bool) -> None:
        """Place the rest finger at the next contact below the current height (4, 6.6)."""
        y_max = math.inf if initial else self.yc
        cand = _first_contact(self.phi1, self.phi2, self.r, self.x_c, y_max)
        if cand is None:
            self.outcome = Outcome.NO_CONTACT.label if initial else Outcome.ESCAPED.label
            return
        if not initial:
            self.y += self.yc - cand.y
            if self.y > self.max_travel:
                self.outcome = Outcome.MAX_TRAVEL.label
                return
        self.yc = cand.y
        q1, q2, j2, tip = _kinematics(0.0, 0.0, self.phi1, self.phi2)
        c = self.c
        f = cand.feature
        names = {
            "L1": "link1",
            "L1_outer": "link1",
            "O": "link1",
            "L2": "link2",
            "L2_outer": "link2",
            "J2": "joint2",
            "tip": "tip",
        }
        if initial:
            self.first_contact = names[f]
        if f in ("L1_outer", "L2_outer", "O"):
            self.outcome = Outcome.OUTSIDE.label
            return
        if f == "tip" and _dot(_sub(c, j2), _normal(q2)) <= 0.0:
            self.outcome = Outcome.OUTSIDE.label
            return
        if f == "J2" and (_dot(c, _normal(q1)) <= 0.0 or _dot(_sub(c, j2), _normal(q2)) <= 0.0):
            self.outcome = Outcome.OUTSIDE.label
            return
        if f == "L1":
            sol = _Sol("L1", 0.0, 0.0, 0.0, alpha=q1, s=_dot(c, _unit(q1)))
        elif f == "L2":
            sol = _Sol("L2", 0.0, 0.0, 0.0, alpha=q2, s=_dot(_sub(c, j2), _unit(q2)))
        elif f == "J2":
            sol = _Sol("J2", 0.0, 0.0, 0.0, alpha=_alpha_of(j2, c))
        else:
            sol = _Sol("TS", 0.0, 0.0, 0.0, alpha=_alpha_of(tip, c), p_stuck=tip, y_stuck=self.y)
        self._enter(sol)
        self._events(sol, contact_start=True)

    def _separate(self) -> None:
        """Separation (6.6): finger back to rest, search the next contact below."""
        if _rest_overlaps(self.phi1, self.phi2, self.c, self.r):
            self.outcome = Outcome.OUTSIDE.label
            return
        self.cases.append("free")
        self.sol = None
        self._start_contact(initial=False)

    # -- events (section 6, in the stated order) ------------------------------------------

    def _events(self, sol: _Sol, contact_start: bool = False) -> None:
        getattr(self, "_events_" + sol.case)(sol, contact_start)

    def _events_L1(self, sol: _Sol, contact_start: bool) -> None:  # noqa: N802
        c = self.c
        q1, q2, j2, _ = _kinematics(sol.th1, sol.th2, self.phi1, self.phi2)
        if sol.th1 > 0.0:
            self._separate()
            return
        self._record(sol)
        if q1 < 0.0:
            self.outcome = Outcome.DEFLECTION_LIMIT.label
            return
        a1 = sol.s
        if a1 <= L:
            d2, t2 = _segment_distance(c, j2, q2)
            if t2 > 0.0 and d2 < self.r - PEN_TOL:
                self._finish_two_point("L1+tip" if t2 >= L else "L1+L2")
                return
        if a1 > L:
            self._enter(_Sol("L2", sol.th1, 0.0, max(sol.fn, 0.0), alpha=q2, s=0.0))
            return
        if a1 < 0.0:
            self.outcome = Outcome.OUTSIDE.label
            return
        # An L1 state always begins here (it never survives its first step): test 7.1.
        wraps = _link1_test(q1, j2, c, self.r)
        self.outcome = (Outcome.ENVELOPING if wraps else Outcome.LINK1_WRAP_FAILED).label

    def _events_L2(self, sol: _Sol, contact_start: bool) -> None:  # noqa: N802
        c = self.c
        if sol.fn < 0.0:
            self._separate()
            return
        self._record(sol)
        q1, q2, j2, _ = _kinematics(sol.th1, sol.th2, self.phi1, self.phi2)
        if q1 < 0.0:
            self.outcome = Outcome.DEFLECTION_LIMIT.label
            return
        if sol.s < 0.0:
            self._enter(_Sol("J2", sol.th1, 0.0, sol.fn, alpha=_alpha_of(j2, c)))
            return
        d1, t1 = _segment_distance(c, (0.0, 0.0), q1)
        if 0.0 <= t1 <= L and d1 < self.r - PEN_TOL:
            self._finish_two_point("L2+L1")
            return
        if sol.s > L:
            self._enter(_Sol("TK", sol.th1, sol.th2, sol.fn, alpha=q2, sigma=1.0))

    def _events_J2(self, sol: _Sol, contact_start: bool) -> None:  # noqa: N802
        c = self.c
        if sol.fn < 0.0:
            self._separate()
            return
        self._record(sol)
        q1, q2, j2, _ = _kinematics(sol.th1, 0.0, self.phi1, self.phi2)
        if q1 < 0.0:
            self.outcome = Outcome.DEFLECTION_LIMIT.label
            return
        d = _sub(c, j2)
        if _dot(d, _unit(q1)) < 0.0:
            if _dot(c, _normal(q1)) <= 0.0:
                self.outcome = Outcome.OUTSIDE.label
                return
            self._enter(_Sol("L1", sol.th1, 0.0, sol.fn, alpha=q1, s=_dot(c, _unit(q1))))
            return
        if _dot(d, _unit(q2)) > 0.0:
            if _dot(d, _normal(q2)) <= 0.0:
                self.outcome = Outcome.OUTSIDE.label
                return
            self._enter(_Sol("L2", sol.th1, 0.0, sol.fn, alpha=q2, s=0.0))

    def _stick_slip(self, sol: _Sol) -> str:
        """Stick/slip decision of 5.3: ``"pull"``, ``"slip"`` (breakaway) or ``"stick"``."""
        fn, ft, mu = sol.fn, sol.ft, self.mu
        if fn < 0.0 and abs(ft) <= mu * abs(fn):
            return "pull"
        if abs(ft) > mu * fn:
            return "slip"
        return "stick"

    def _pull(self, sol: _Sol) -> _Sol | None:
        """Sticking would need a pulling normal force: a sliding state, or None (separation)."""
        args = (self.c, self.r, self.phi1, self.phi2, self.k1, self.mu)
        for sigma in (1.0, -1.0):
            for x0 in (
                [0.0, 0.0, sol.alpha, 1e-3],
                [sol.th1, sol.th2, sol.alpha, max(abs(sol.fn), 1e-3)],
            ):
                cand = _try_tk(x0, *args, sigma)
                if _tk_valid(cand, self.phi1, self.phi2):
                    return cand
        return None

    @staticmethod
    def _pose(case: str, th1: float, th2: float, alpha: float = 0.0) -> _Sol:
        """A finger pose without a solved force (for the record and the end-of-grasp tests)."""
        return _Sol(case, th1, th2, 0.0, alpha=alpha)

    def _land_link2(self, th1: float, th2: float, s: float) -> None:
        """The released finger meets the object with link 2 at ``s``: the L2 state begins.

        The normal force of the next solve's initial guess is the joint-1 balance of 5.2 (the
        pose is not yet an equilibrium; joint 1, the softer, still holds its deflection).
        """
        q1, q2, _, _ = _kinematics(th1, th2, self.phi1, self.phi2)
        gamma = self.phi2 + th2
        lever = L * math.cos(gamma) + s + self.mu * L * math.sin(gamma)
        fn = max(-self.k1 * th1 / lever, 0.0) if lever > 0.0 else 0.0
        self._enter(_Sol("L2", th1, th2, fn, alpha=q2, s=s))

    def _land_joint2(self, th1: float, th2: float) -> None:
        """The released finger meets the object with joint 2: the J2 state begins (th2 = 0;
        the normal force guess from the joint-1 balance of 5.5)."""
        q1, _, j2, _ = _kinematics(th1, th2, self.phi1, self.phi2)
        al = _alpha_of(j2, self.c)
        nf, t = (math.sin(al), -math.cos(al)), (math.cos(al), math.sin(al))
        lever = _cross(j2, nf) - self.mu * _cross(j2, t)
        fn = max(self.k1 * th1 / lever, 0.0) if lever != 0.0 else 0.0
        self._enter(_Sol("J2", th1, 0.0, fn, alpha=al))

    def _release(self, sol: _Sol) -> None:
        """The release at a breakaway (MODEL.md 5.4): the stored spring energy is released.

        The finger relaxes from the stuck pose ``sol`` towards its rest shape, the object (at
        the current travel) an obstacle, and the first contact state it comes to rest in or
        meets becomes the current state (or the grasp ends).  Phases, at most
        :data:`RELEASE_LEGS` of them:

        * the tip slides along the circle in the direction of ``sol.ft``
          (:func:`_release_slide`): a stop is a sliding tip (TK, polished by the TK solve),
          link 1 reaching the circle is two-point contact ``tip+L1``, link 2 reaching it at
          the tip begins L2 (s = l); sliding off and the deflection limit end the grasp;
        * where the descent lifts the tip off, the finger flies free
          (:func:`_release_flight`): link 1 begins the L1 state (and its link-1 test), link 2
          L2 at its foot, joint 2 J2; the tip sticks where the stuck-tip forces lie in the
          friction cone, slides again where they do not, and is handled as a pulling stuck tip
          where it would pull; a circle on a link's outer side is ``outside``; a finger back
          at rest without contact separates (:meth:`_separate`).

        More hand-overs than that are reported as a solver failure (a jammed finger: not one
        of :data:`OUTCOMES`).
        """
        c, r, p1, p2, k1, mu = self.c, self.r, self.phi1, self.phi2, self.k1, self.mu
        th1, th2, al = sol.th1, sol.th2, sol.alpha
        sigma = 1.0 if sol.ft > 0.0 else -1.0
        elbow = 1.0 if p2 + th2 >= 0.0 else -1.0
        sliding = True
        for _ in range(RELEASE_LEGS):
            if sliding:
                al0 = al
                kind, th1, th2, al, lam = _release_slide(c, r, al0, sigma, elbow, p1, p2, k1, mu)
                if kind is None:
                    self.outcome = Outcome.SOLVER_FAILURE.label
                    return
                if kind == "stop":
                    cand = _try_tk([th1, th2, al, lam], c, r, p1, p2, k1, mu, sigma)
                    if not _tk_valid(cand, p1, p2):
                        cand = _Sol("TK", th1, th2, lam, ft=sigma * mu * lam, alpha=al,
                                    sigma=sigma)
                    self._enter(cand)
                    return
                if abs(al - al0) > 1e-9:  # the tip slid before what ends the slide
                    self._enter(self._pose("TK", th1, th2, al))
                else:
                    self.sol = self._pose("TK", th1, th2, al)
                if kind == "leave":
                    sliding = False
                    self.cases.append("flight")
                elif kind == "tip+L1":
                    self._finish_two_point("tip+L1")
                    return
                elif kind == "L2":
                    self._land_link2(th1, th2, L)
                    return
                else:
                    label = Outcome.SLID_OFF if kind == "slid_off" else Outcome.DEFLECTION_LIMIT
                    self.outcome = label.label
                    return
                continue
            kind, th1, th2, foot = _release_flight(th1, th2, c, r, p1, p2, k1)
            self.sol = self._pose("flight", th1, th2)
            if kind is None:
                self._separate()
                return
            if kind == "outside":
                self.outcome = Outcome.OUTSIDE.label
                return
            if kind == "L2":
                self._land_link2(th1, th2, foot)
                return
            if kind == "J2":
                self._land_joint2(th1, th2)
                return
            if kind == "L1":
                q1 = p1 + th1
                try:
                    new = _solve_l1(c[0], c[1], r, q1, p1, k1)
                except _SolverFailure:
                    self.outcome = Outcome.SOLVER_FAILURE.label
                    return
                self._enter(new)
                self._events_L1(new, True)
                return
            # the tip: stuck where it touches, with the stuck-tip forces of this pose
            _, _, _, tip = _kinematics(th1, th2, p1, p2)
            touch = _Sol("TS", th1, th2, 0.0, alpha=_alpha_of(tip, c), p_stuck=tip,
                         y_stuck=self.y)
            try:
                ts = _solve_ts(touch, self.y, p1, p2, k1)
            except _SolverFailure:
                self.outcome = Outcome.SOLVER_FAILURE.label
                return
            decision = self._stick_slip(ts)
            if decision == "slip":
                th1, th2, al = ts.th1, ts.th2, ts.alpha
                sigma = 1.0 if ts.ft > 0.0 else -1.0
                sliding = True
                continue
            if decision == "pull":
                new = self._pull(ts)
                if new is None:
                    self._separate()
                    return
                self._enter(new)
                self._events_TK(new, True)
                return
            self._enter(ts)
            self._events_TS(ts, contact_start=True)
            return
        self.outcome = Outcome.SOLVER_FAILURE.label  # jammed: no state after 8 hand-overs

    def _events_TS(self, sol: _Sol, contact_start: bool) -> None:  # noqa: N802
        c = self.c
        if not contact_start:
            decision = self._stick_slip(sol)
            if decision == "slip" and self.y - sol.y_stuck <= self.dy * (1.0 + 1e-9):
                # a tip that slips at its first step has stored (next to) no energy: it
                # slides from the start, on the sliding state found from the finger at rest
                sigma = 1.0 if sol.ft > 0.0 else -1.0
                cand = _try_tk([0.0, 0.0, sol.alpha, 1e-3], self.c, self.r, self.phi1,
                               self.phi2, self.k1, self.mu, sigma)
                if _tk_valid(cand, self.phi1, self.phi2):
                    self._enter(cand)
                    self._events_TK(cand, False)
                    return
            if decision == "slip":
                self._release(sol)
                return
            if decision == "pull":
                new = self._pull(sol)
                if new is None:
                    self._separate()
                    return
                self._enter(new)
                sol = new
        self._record(sol)
        q1, q2, _, _ = _kinematics(sol.th1, sol.th2, self.phi1, self.phi2)
        if q1 < 0.0:
            self.outcome = Outcome.DEFLECTION_LIMIT.label
            return
        d1, _ = _segment_distance(c, (0.0, 0.0), q1)
        if d1 < self.r - PEN_TOL:
            self._finish_two_point("tip+L1")
            return
        if math.sin(q2 - sol.alpha) < 0.0:
            self._enter(_Sol("L2", sol.th1, sol.th2, abs(sol.fn), alpha=q2, s=L))

    def _events_TK(self, sol: _Sol, contact_start: bool) -> None:  # noqa: N802
        c = self.c
        if sol.fn < 0.0:
            self._separate()
            return
        self._record(sol)
        q1, q2, _, _ = _kinematics(sol.th1, sol.th2, self.phi1, self.phi2)
        if q1 < 0.0:
            self.outcome = Outcome.DEFLECTION_LIMIT.label
            return
        d1, _ = _segment_distance(c, (0.0, 0.0), q1)
        if d1 < self.r - PEN_TOL:
            self._finish_two_point("tip+L1")
            return
        if math.sin(q2 - sol.alpha) < 0.0:
            self._enter(_Sol("L2", sol.th1, sol.th2, sol.fn, alpha=q2, s=L))
            return
        if math.cos(q2 - sol.alpha) < 0.0:
            self.outcome = Outcome.SLID_OFF.label

    # -- one travel step ------------------------------------------------------------------

    def _solve_current(self) -> _Sol:
        """Solve the current contact state at the current travel."""
        prev = self.sol
        c, r, p1, p2, k1, mu = self.c, self.r, self.phi1, self.phi2, self.k1, self.mu
        if prev.case == "L1":
            q1_prev = p1 + prev.th1
            return _solve_l1(c[0], c[1], r, q1_prev, p1, k1)
        if prev.case == "L2":
            return _solve_l2(prev, c, r, p1, p2, k1, mu)
        if prev.case == "TS":
            return _solve_ts(prev, self.y, p1, p2, k1)
        if prev.case == "TK":
            return _solve_tk(prev, c, r, p1, p2, k1, mu)
        return _solve_j2(prev, c, r, p1, k1, mu)

    def run(self) -> None:
        self._start_contact(initial=True)
        while self.outcome is None:
            if self.y + self.dy > self.max_travel:
                self.outcome = Outcome.MAX_TRAVEL.label
                break
            self.y += self.dy
            self.yc -= self.dy
            self.n_steps += 1
            try:
                sol = self._solve_current()
            except _SolverFailure:
                self.outcome = Outcome.SOLVER_FAILURE.label
                break
            self.sol = sol
            self._events(sol)


def reference_simulate(
    phi1: float,
    phi2: float,
    k_ratio: float,
    mu: float,
    r: float,
    x_c: float,
    dy: float = 0.002,
    max_travel: float = 6.0,
) -> dict:
    """Simulate one grasp with fixed travel steps (default reading of MODEL.md).

    Parameters
    ----------
    phi1, phi2 : float
        Rest angles of joint 1 and joint 2 (degrees).
    k_ratio : float
        Stiffness ratio k1 / k2 (k2 = 1).
    mu : float
        Coulomb friction coefficient (static = kinetic).
    r : float
        Object radius (units of the link length l = 1).
    x_c : float
        Distance of the object centre from the grasper centreline (>= 0).
    dy : float, optional
        Travel increment.
    max_travel : float, optional
        Travel after first contact at which the grasp is declared a failure.

    Returns
    -------
    dict
        ``success`` (bool), ``outcome`` (str, one of :data:`OUTCOMES`), ``first_contact``
        (str, one of :data:`FIRST_CONTACTS`), ``max_force`` (max f_R l / k_T over the whole
        grasp, sticking included), ``y_end`` (travel at the end), ``theta1``, ``theta2``
        (deflections at the end, degrees), ``n_steps`` (solved travel steps), ``cases``
        (contact-state names visited, in order).
    """
    g = _Grasp(
        math.radians(phi1),
        math.radians(phi2),
        float(k_ratio),
        float(mu),
        float(r),
        float(x_c),
        float(dy),
        float(max_travel),
    )
    g.run()
    k_t = series_stiffness(g.k1, K2)
    sol = g.sol
    th1 = math.degrees(sol.th1) if sol is not None else 0.0
    th2 = math.degrees(sol.th2) if sol is not None else 0.0
    return {
        "success": g.outcome == Outcome.ENVELOPING.label,
        "outcome": g.outcome,
        "first_contact": g.first_contact,
        "max_force": g.f_max * L / k_t,
        "y_end": g.y,
        "theta1": th1,
        "theta2": th2,
        "n_steps": g.n_steps,
        "cases": list(g.cases),
    }


def reference_grasp_range(
    phi1: float,
    phi2: float,
    k_ratio: float,
    mu: float,
    r: float,
    dx: float = 0.01,
    dy: float = 0.002,
) -> dict:
    """Grasp range and mean force of one configuration and radius (MODEL.md section 8).

    Parameters
    ----------
    phi1, phi2 : float
        Rest angles (degrees).
    k_ratio, mu, r : float
        Stiffness ratio k1/k2, friction coefficient, object radius (l = 1).
    dx : float, optional
        Spacing of the object positions x_c = 0, dx, 2 dx, ... up to x_box + r.
    dy : float, optional
        Travel increment of each simulated grasp.

    Returns
    -------
    dict
        ``x_c`` (array), ``success`` (bool array), ``max_force`` (array of f_R l / k_T),
        ``outcome`` (list of str), ``x_c_max`` (largest successful x_c, 0 if none) and
        ``mean_force`` (mean of max_force over the successful x_c <= x_c_max, nan if none).
    """
    p1, p2 = math.radians(phi1), math.radians(phi2)
    x_box = L * math.cos(p1) + L * math.cos(p1 + p2)
    xs = offsets(x_box, r, dx)
    runs = [reference_simulate(phi1, phi2, k_ratio, mu, r, float(x), dy=dy) for x in xs]
    success = np.array([run["success"] for run in runs], dtype=bool)
    force = np.array([run["max_force"] for run in runs], dtype=float)
    x_c_max = float(xs[success].max()) if success.any() else 0.0
    sel = success & (xs <= x_c_max + 1e-12)
    mean_force = float(force[sel].mean()) if sel.any() else float("nan")
    return {
        "x_c": xs,
        "success": success,
        "max_force": force,
        "outcome": [run["outcome"] for run in runs],
        "x_c_max": x_c_max,
        "mean_force": mean_force,
    }
