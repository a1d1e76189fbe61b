"""The success rule for a convex, mirror-symmetric object: frictionless closure.

The paper calls a grasp successful when the object is held regardless of friction against
infinitesimal displacements in the plane. Without friction a contact can only push, along the
inward normal of the object there, so the question is whether the contact forces of the two
fingers can resist every small motion. This module states that test for any shape of
:mod:`grasplib.shapes`, in two strengths, from the contacts of the simulated finger alone (the
other finger is its mirror image about the vertical through the object's centre ``C``).

Conventions are those of :mod:`grasplib.shapes`: a contact is named by the angle ``nu`` of the
object's outward normal there, ``n(nu) = (sin nu, -cos nu)`` (``nu = 0``: the normal points
straight down, towards the grasper). The finger pushes along ``f(nu) = -n(nu) = (-sin nu,
cos nu)``, and the mirrored contact of the other finger has ``nu -> -nu``, i.e. pushes along
``(sin nu, cos nu)``.

Closure against translations (:func:`translation_closure`)
----------------------------------------------------------
A set of directions ``f_1 .. f_m`` resists every translation iff it *positively spans* the
plane: every direction ``u`` has some ``f_i`` with ``u . f_i > 0`` (a displacement ``u`` is
blocked by a contact it pushes into). Equivalently no closed half-plane contains all ``f_i``,
i.e. the largest angular gap between consecutive directions is ``< pi``.

*Reduction for a mirror-symmetric set.* Write the elevation of a force above the horizontal
as ``e`` (``sin e = cos nu``; ``e = pi/2 - |nu|`` with ``nu`` wrapped to ``(-pi, pi]``). The
set holds each force ``(-sin nu, cos nu)`` with its mirror ``(sin nu, cos nu)``; both have the
same elevation, at the angles ``e`` and ``pi - e``. Going round the circle of directions the
gaps are: across the top ``pi - 2 e_max``, across the bottom ``pi + 2 e_min``, and the gaps
``g`` between consecutive elevations on each side (the same on both sides). So

    margin = pi - (largest gap) = min(2 e_max, -2 e_min, pi - g_max)

and the set spans iff ``margin > 0``, i.e. iff ``e_max > 0``, ``e_min < 0`` and
``g_max < pi``. The last condition fails only when every force is exactly vertical
(``e = +-pi/2`` and nothing in between: contacts only at the lowest and highest points, which
cannot stop a sideways slide); otherwise ``g_max <= e_max - e_min < pi``. A force points
upwards (``e > 0``, ``cos nu > 0``) exactly when the outward normal points below the
horizontal through the contact. Hence:

    **a mirror-symmetric set of frictionless contacts resists every translation iff some
    contact normal points below the horizontal and some above** (not all vertical).

Nothing depends on where the contacts are, only on the normals.

*The circle.* On a circle the normal angle is the contact angle, ``nu = alpha``. The two
contacts of the paper's two-point grasp are the link-1 contact ``alpha_1 = q1`` and the tip
``alpha_T``; the paper's test (:func:`grasplib.contact.enclosure_angles`) unwraps ``alpha_T``
counter-clockwise from ``alpha_1`` and asks ``alpha_1 < 90 deg < alpha_T``. In a real grasp
``-90 deg < alpha_1 < 90 deg`` (link 1 rises to the right of the centreline and the object
touches its inner face, so its normal there points below the horizontal, ``cos alpha_1 > 0``)
and ``0 <= alpha_T - alpha_1 <= 180 deg``: link 1 is tangent at ``alpha_1`` with joint 2
beyond the contact, at distance ``s >= 0`` along the tangent, and link 2 reaches the tip
point without cutting the circle only if ``r (1 - cos d) <= s sin d`` with
``d = alpha_T - alpha_1``, which needs ``sin d >= 0``. On that domain ``alpha_T < 270 deg``,
so "some normal above the horizontal" (``cos alpha_T < 0``, ``90 < alpha_T < 270 deg``) is
exactly ``alpha_T > 90 deg``, and "some below" is ``alpha_1 < 90 deg``: the two tests agree.
(The only exception is the degenerate, measure-zero pair ``alpha_1 = 0``, ``alpha_T = 180
deg``, where the paper's test says yes and the object can in fact slide sideways.) Outside
that domain the paper's inequality is not a closure test: e.g. ``alpha_1 = 80``,
``alpha_T = 300 deg`` passes it although all four contacts lie on the lower half. (Nor at
``alpha_T = alpha_1`` up to round-off, where the unwrapping can add a full turn.)

The reduction is about *contacts*. The engine's default enclosure test
(``Options.enclosure = 'tip'``) puts the tip *position* of link 2 in place of ``alpha_T``;
where link 2 touches along its length the tip lies beyond the contact, further
counter-clockwise about ``C``, so that test accepts every closed grasp and also some whose two
contacts both have normals below the horizontal. ``enclosure = 'contact'`` is the closure
test.

The margin is continuous in the normals and is twice the angle by which every force may turn
(independently) without losing closure; it changes sign where closure is lost, so a root
finder can locate the boundary of a grasp range on it.

Closure including rotation (:func:`wrench_closure`)
---------------------------------------------------
A contact at ``P`` with force ``f`` applies the wrench ``w = (f_x, f_y, m)``,
``m = (P - C) x f``. The fingers hold the object against every small rigid motion (frictionless
form closure) iff the wrenches positively span ``R^3``. For four wrenches this is the case iff
the ``3 x 4`` wrench matrix has rank 3 and its one-dimensional null space is spanned by a
vector with all components of one strict sign (then ``sum lambda_j w_j = 0`` with all
``lambda_j > 0``, and every wrench is a positive combination). The null vector is computed in
closed form from the four ``3 x 3`` minors (the generalised cross product), so the test is
vectorised over any batch.

For the mirror-symmetric pair ``(nu_1, P_1), (nu_2, P_2)`` the test reduces further: with
``s_i = sin nu_i``, ``c_i = cos nu_i``, ``m_i = (P_i - C) x f_i``, a contact and its mirror image
sum to ``(0, 2 c_i, 0)`` and differ by ``(-2 s_i, 0, 2 m_i)``, and the four wrenches positively
span iff ``c_1 c_2 < 0`` (translation closure) and ``s_1 m_2 != s_2 m_1``. Since
``m_i / s_i`` is the height above ``C`` at which the normal line of contact ``i`` crosses the
symmetry axis, the second condition says: *the two normal lines meet the axis at different
points*. On a circle every normal passes through ``C`` (``m_i = 0``), so no set of
frictionless contacts resists rotation about ``C``, and it does not need to: turning a circle
about its centre does not move the object. The paper's test, and :func:`translation_closure`,
is therefore the right verdict for the circle; for non-circular shapes :func:`wrench_closure`
is a second, stricter verdict (a rotation does move such an object).
"""

from __future__ import annotations

import numpy as np

__all__ = ["translation_closure", "wrench_closure", "mirror_wrenches", "force_elevation"]

HALF_PI = 0.5 * np.pi
TWO_PI = 2.0 * np.pi


def _wrap(nu):
    """``nu`` wrapped to ``[-pi, pi]`` by subtracting a whole number of turns (exact for
    angles already in that range, so ``+-pi/2`` stays exactly horizontal)."""
    return nu - TWO_PI * np.round(nu / TWO_PI)


def force_elevation(nu):
    """Elevation above the horizontal of the force pushing along the inward normal at a
    contact of outward normal angle ``nu``: ``e = pi/2 - |nu|`` (``nu`` wrapped to
    ``[-pi, pi]``), in ``[-pi/2, pi/2]``. The mirrored contact (``-nu``) has the same ``e``.
    ``e > 0`` (force up) iff the outward normal points below the horizontal."""
    return HALF_PI - np.abs(_wrap(np.asarray(nu, dtype=float)))


def translation_closure(nu):
    """Frictionless closure against translations of the mirrored grasp.

    Parameters
    ----------
    nu : sequence of array_like
        Outward normal angles (radians) of the simulated finger's contacts, one array per
        contact, broadcast together (a batch). The mirrored contacts ``-nu`` are added here.

    Returns
    -------
    ok : ndarray of bool
        Where the inward normals of the contacts and of their mirror images positively span the
        plane: some normal points below the horizontal and some above (module docstring).
    margin : ndarray
        ``pi`` minus the largest angular gap between the force directions (radians): ``> 0``
        exactly where ``ok``, continuous in the normals; every force may turn by up to
        ``margin / 2`` without losing closure.

    Edge cases: a normal exactly horizontal (``nu = +-pi/2``) pushes sideways only and
    counts neither as below nor above (margin ``0`` if it is the only candidate); a set of only
    vertical normals has margin ``0`` (it cannot stop a sideways slide). A NaN normal (a
    contact that does not exist) gives ``ok = False`` and ``margin = NaN`` for that entry.
    """
    if len(nu) == 0:
        raise ValueError("translation_closure needs at least one contact")
    e = np.stack(np.broadcast_arrays(*(force_elevation(a) for a in nu)))
    bad = np.isnan(e).any(axis=0)
    e = np.sort(np.where(np.isnan(e), 0.0, e), axis=0)
    e_min, e_max = e[0], e[-1]
    g_max = np.max(np.diff(e, axis=0), axis=0) if e.shape[0] > 1 else np.zeros_like(e_min)
    margin = np.minimum(np.minimum(2.0 * e_max, -2.0 * e_min), np.pi - g_max)
    margin = np.where(bad, np.nan, margin)
    ok = np.where(bad, False, margin > 0.0)
    return ok, margin


def mirror_wrenches(points, nu, cx, cy):
    """The wrench matrix of the contacts and their mirror images.

    ``points`` is a sequence of ``(px, py)`` pairs and ``nu`` the matching outward normal
    angles (radians), broadcast with ``cx, cy``. Each contact pushes along ``(-sin nu, cos nu)``
    with moment ``(P - C) x f`` about ``C``; its mirror image is at ``(2 cx - px, py)`` with
    ``nu -> -nu``. Returns an array of shape ``batch + (3, 2 k)``: rows ``f_x, f_y, m``, columns
    the ``k`` contacts followed by their mirror images.
    """
    cols = []
    for mirror in (1.0, -1.0):
        for (px, py), a in zip(points, nu, strict=True):
            px, py, a = (np.asarray(v, dtype=float) for v in (px, py, a))
            dx, dy = mirror * (px - cx), py - cy
            fx, fy = -mirror * np.sin(a), np.cos(a)
            cols.append(np.stack(np.broadcast_arrays(fx, fy, dx * fy - dy * fx), axis=-1))
    return np.stack(np.broadcast_arrays(*cols), axis=-1)


def _null_vector(w):
    """Null vector of a batch of ``3 x 4`` matrices from the ``3 x 3`` minors:
    ``n_j = (-1)^j det(W without column j)`` (zero where the rank is below 3)."""
    cols = range(w.shape[-1])
    return np.stack(
        [(-1.0) ** j * np.linalg.det(w[..., [i for i in cols if i != j]]) for j in cols],
        axis=-1,
    )


def wrench_closure(points, nu, cx, cy, tol=1e-9):
    """Frictionless form closure (translations and rotation) of the mirrored two-point grasp.

    Parameters
    ----------
    points : sequence of two ``(px, py)`` pairs
        The simulated finger's two contact points (absolute frame), arrays broadcast together.
    nu : sequence of two array_like
        The object's outward normal angles at those points (radians).
    cx, cy : array_like
        The object's centre (the moment reference; the mirror line is ``x = cx``).
    tol : float
        Threshold on the null-vector components, after the moments are divided by the largest
        contact distance from ``C`` (so the wrench matrix is dimensionless and of order one).
        Moments that are zero in exact arithmetic (a circle) are not taken for a rotation
        resistance.

    Returns
    -------
    ok : ndarray of bool
        Where the four wrenches (two contacts and their mirror images) positively span the
        3-D wrench space: the null space of the wrench matrix is one-dimensional and spanned by
        a vector with all components of one strict sign.
    margin : ndarray
        The smallest component of that null vector, signed so that it is ``> tol`` exactly
        where ``ok`` (dimensionless; NaN where an input is NaN). Not continuous where the
        rank drops; use :func:`translation_closure` for root finding.

    For a circle every normal passes through ``C``, so ``ok`` is always False (see the module
    docstring: a circle needs no rotation resistance). For the mirror pair it equals
    ``c_1 c_2 < 0`` and ``s_1 m_2 != s_2 m_1`` (the normal lines meet the symmetry axis at
    different heights).
    """
    if len(points) != 2 or len(nu) != 2:
        raise ValueError("wrench_closure takes exactly two contacts (four with the mirror)")
    w = mirror_wrenches(points, nu, cx, cy)
    # dimensionless moments: divide by the largest contact distance from C
    dist = [np.hypot(np.asarray(px, dtype=float) - cx, np.asarray(py, dtype=float) - cy)
            for px, py in points]
    scale = np.maximum(*np.broadcast_arrays(*dist))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(scale > 0.0, scale, 1.0)
    w = w.copy()
    w[..., 2, :] /= scale[..., None]
    bad = np.isnan(w).any(axis=(-2, -1))
    n = _null_vector(np.where(bad[..., None, None], 0.0, w))
    sign = np.where(n.sum(axis=-1) >= 0.0, 1.0, -1.0)
    margin = np.min(sign[..., None] * n, axis=-1)
    margin = np.where(bad, np.nan, margin)
    ok = np.where(bad, False, margin > tol)
    return ok, margin
