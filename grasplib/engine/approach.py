"""Where an object descending onto the rest finger first meets it, as compiled scalar code.

:func:`first_contact` is one element of :func:`grasplib.geometry.first_contact` (which is a
loop over it, :func:`map_first_contact`): the highest centre height among the candidates,
tangency with the interior of link 1 or link 2 on its inner or outer side, the tip, joint 2
and the base point, with the same candidate order (an exact tie goes to the first) and the
same tests of a tip or joint-2 contact pressing the links' inner faces (see
:func:`grasplib.geometry.first_contact` for the geometry). The circle follows the radius
formulas operation for operation; the other shapes go through the primitives of
:mod:`grasplib.engine.objects`.

Compiled with numba through :func:`grasplib._jit.jit` (``error_model='numpy'``).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from ..codes import ContactKind
from .objects import CIRCLE, drop_height, param_of_normal, point, support

__all__ = ["first_contact", "map_first_contact"]

_K_NONE, _K_LINK1, _K_TIP, _K_LINK2, _K_JOINT2, _K_OUTSIDE = (int(k) for k in ContactKind)
_INF = np.inf


@jit
def _segment_candidate(sh, ax, ay, q, xc, l, side):
    """Highest centre height at which the object on the line ``x = xc`` is tangent to the
    interior of the segment from ``A`` along angle ``q`` (length ``l``) on its inner
    (``side = 1``) or outer (``side = -1``) side; ``-inf`` where not tangent inside it.

    The object touches the line from the inner side with its support point of outward normal
    angle ``q`` and from the outer side with that of ``q + pi``; the centre's signed distance
    from the line is then ``+support(q)`` or ``-support(q + pi)``, and the touching point (for
    a circle the foot of the centre) must lie within the segment."""
    c, s = np.cos(q), np.sin(q)
    if sh[0] == CIRCLE:
        y = ay + (side * sh[1] + (xc - ax) * s) / c
        foot = (xc - ax) * c + (y - ay) * s
    else:
        nu = q if side > 0 else q + np.pi
        h = support(sh, nu)
        y = ay + (side * h + (xc - ax) * s) / c
        px, py = point(sh, param_of_normal(sh, nu), xc, y)
        foot = (px - ax) * c + (py - ay) * s
    if np.abs(c) > 1e-12 and foot >= 0.0 and foot <= l and np.isfinite(y):
        return y
    return -_INF


@jit
def _vertex_candidate(sh, px, py, xc):
    """Centre height at which the object descending along ``x = xc`` touches ``P``
    (``-inf`` where it passes beside it)."""
    if sh[0] == CIRCLE:
        r = sh[1]
        dx = xc - px
        y = py + np.sqrt(r * r - dx * dx)
        return y if np.abs(dx) <= r else -_INF
    return drop_height(sh, px, py, xc)


@jit
def _presses_inner_face(sh, q, vx, vy, xc, y0):
    """Whether the object (centre ``(xc, y0)``), touching the vertex ``V`` of a link of angle
    ``q``, presses the link's inner face there: ``V`` lies strictly on the side of the chord
    between the extreme points along the link direction (normals ``q -+ pi/2``) where the
    boundary's normals are within 90 degrees of ``q``."""
    ex0, ey0 = point(sh, param_of_normal(sh, q - 0.5 * np.pi), xc, y0)
    ex1, ey1 = point(sh, param_of_normal(sh, q + 0.5 * np.pi), xc, y0)
    return (ex1 - ex0) * (vy - ey0) - (ey1 - ey0) * (vx - ex0) < 0.0


@jit
def first_contact(phi1, phi2, sh, xc, l, below):
    """Where the object ``sh`` descending along ``x = xc`` first meets the rest finger.

    ``phi1``, ``phi2`` are the rest angles (radians), ``l`` the link length; only contacts
    with centre height ``<= below + 1e-12`` count. Returns ``(y0, kind)``: the centre height
    at first contact (``-inf`` where there is none) and its
    :class:`grasplib.codes.ContactKind` code (an int).
    """
    q1, q2 = phi1, phi1 + phi2
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    tx, ty = j2x + l * np.cos(q2), j2y + l * np.sin(q2)
    lim = below + 1e-12
    # order matters only for exact ties: interior tangency first
    y0, kind = -_INF, _K_LINK1
    for j in range(7):
        if j == 0:
            y, k = _segment_candidate(sh, 0.0, 0.0, q1, xc, l, 1.0), _K_LINK1
        elif j == 1:
            y, k = _vertex_candidate(sh, tx, ty, xc), _K_TIP
        elif j == 2:
            y, k = _segment_candidate(sh, j2x, j2y, q2, xc, l, 1.0), _K_LINK2
        elif j == 3:
            y, k = _vertex_candidate(sh, j2x, j2y, xc), _K_JOINT2
        elif j == 4:
            y, k = _segment_candidate(sh, 0.0, 0.0, q1, xc, l, -1.0), _K_OUTSIDE
        elif j == 5:
            y, k = _segment_candidate(sh, j2x, j2y, q2, xc, l, -1.0), _K_OUTSIDE
        else:
            y, k = _vertex_candidate(sh, 0.0, 0.0, xc), _K_OUTSIDE
        if not y <= lim:
            y = -_INF
        if j == 0 or y > y0:  # argmax: the first maximum
            y0, kind = y, k
    # a tip or elbow contact is graspable only with the object pressing the links' inner faces
    if kind == _K_TIP or kind == _K_JOINT2:
        if sh[0] == CIRCLE:  # the centre on the inner side of the link's line
            n2_side = -(xc - j2x) * np.sin(q2) + (y0 - j2y) * np.cos(q2)
            if kind == _K_TIP:
                out = n2_side <= 0.0
            else:
                n1_side = -xc * np.sin(q1) + y0 * np.cos(q1)
                out = n1_side <= 0.0 or n2_side <= 0.0
        elif kind == _K_TIP:
            out = not _presses_inner_face(sh, q2, tx, ty, xc, y0)
        else:
            out = not (_presses_inner_face(sh, q1, j2x, j2y, xc, y0)
                       and _presses_inner_face(sh, q2, j2x, j2y, xc, y0))
        if out:
            kind = _K_OUTSIDE
    if not np.isfinite(y0):
        kind = _K_NONE
    return y0, kind


@jit
def map_first_contact(Z, y0, kind):
    """:func:`first_contact` over the columns of ``Z`` (rows: phi1, phi2, the shape's kind,
    a, b, n, xc, l, below), into ``y0`` (float) and ``kind`` (an integer array)."""
    for i in range(Z.shape[1]):
        y0[i], kind[i] = first_contact(Z[0, i], Z[1, i], (Z[2, i], Z[3, i], Z[4, i], Z[5, i]),
                                       Z[6, i], Z[7, i], Z[8, i])
