"""Quasi-static travel of one grasp: continuation, event location and the events themselves.

:func:`run_grasp` advances one grasp from its first contact until it is decided, as compiled
scalar code; :func:`run_serial` and :func:`run_parallel` run many (on this thread, or over
numba's threads with ``prange``; :func:`grasplib.engine.run_batch` chooses). Each grasp is
in one contact case (:class:`grasplib.codes.Case`, solved by
:func:`grasplib.engine.cases.evaluate`) and one mode: *stepping* (advance ``y`` by ``h``),
*bracketing* an event, or *firing* it. Each trial (:func:`_trial`):

* a solve continues the previous equilibrium only if no link angle and not the contact point
  on the object moved by more than ``Options.max_turn_deg`` and, for a step, its joint angles
  did not bend away from the secant prediction of the last step by more than half their
  change (near a fold such a step would cross onto the unstable half of the branch); a step
  without such a solve is shortened fourfold and retried; steps grow (doubling, up to
  ``Options.max_step``) only where state and force change little;
* every solve reports the event it triggers and its clearance from the nearest event; a step
  that triggers one opens a bracket, narrowed by regula falsi (Illinois) on the clearance, or
  by bisection where the far end has no equilibrium, down to ``Options.event_tol``;
* :func:`_fire` takes the state at the event and hands it to the event's handler (events
  that end the grasp outright give their outcome at once); a branch without equilibrium
  however short the step is a fold: :func:`_branch_end` snaps the finger (link 2 turning
  about its tangency, a sliding tip slipping along the object) to the next state, recorded
  as a ``fold`` event.

The peak force between steps is located by parabolic interpolation (:func:`_peak`), so it
does not depend on where the steps fall.

A grasp's state lives in four small arrays (rows ``S``, ``N``, ``A``, ``W`` below); its
constants in its column ``p`` of the parameter table and its options in ``cfg``
(:mod:`grasplib.engine.cases`). A new event is a code in :class:`grasplib.codes.Event`, its
test and clearance in the case that raises it, and a branch in :func:`_handle`.

Engine units: lengths in ``l``, forces in ``k2 / l``, radians.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .._jit import _borrow, jit, jit_inline, jit_parallel
from ..codes import Breakaway, Case, ContactKind, Enclosure, Event, Link1Rule, Lock, Outcome
from .approach import first_contact
from .cases import (
    C_BREAKAWAY,
    C_DERIVED,
    C_ENCLOSURE,
    C_EVENT_TOL,
    C_FACE,
    C_FORCE_CHANGE,
    C_H0,
    C_LINK1,
    C_LOCK,
    C_MAX_EVENTS,
    C_MAX_ITER,
    C_MAX_STALLS,
    C_MAX_STEP,
    C_MAX_STEPS,
    C_MAX_TRAVEL,
    C_MAX_TURN,
    EVAL_FIELDS,
    PARAM_ROWS,
    SLIDE_ITERATIONS,
    evaluate,
    link2_at_angle,
    link2_normal_force,
    shape_of,
    solve_tip_slide,
    solve_tip_slide_from_rest,
    tip_slide_state,
    tip_slide_valid,
)
from .finger import (
    TWO_POINT_TOL,
    at_limit,
    boundary_param,
    elbow_branch,
    encloses,
    line_contact_param,
    link1_gap,
    link1_margin,
    link2_penetrates,
    normal_at,
    normal_of,
    seg_dist,
    segment_clearance,
    wrap,
    wrap_test,
)
from .objects import (
    CIRCLE,
    _clip,
    _max,
    _min,
    _sign,
    distance,
    frame,
    param_of_normal,
    point,
)

__all__ = ["S_ROWS", "N_ROWS", "HISTORY_FIELDS", "new_state", "run_grasp", "run_serial",
           "run_parallel"]

#: Float state of a grasp: travel, step, link angles, contact angle, secant rates, event
#: bracket (far end, clearances at both ends), peak forces, last force and normal force,
#: travel of the last tip/link-2 hand-over, of the first event of a cluster, of the last
#: attempt to resolve a corner by sticking and of the first of a run of corners, and the last
#: stuck tip that met link 2 (travel, link angles).
S_ROWS = ("y", "h", "q1", "q2", "alpha", "rate0", "rate1", "yb", "ga", "gb", "fmax",
          "fmax_free", "f_last", "fn_last", "y_handover", "y_cluster", "y_corner",
          "y_corner_first", "y_touch", "q_touch1", "q_touch2")
#: Integer state: case, mode, outcome, accepted steps, steps without progress, the bracket
#: end that moved last and whether the next trial bisects, first-contact kind, events,
#: events in the current cluster, corners in a run, recorded history rows.
N_ROWS = ("case", "mode", "outcome", "steps", "stalls", "side", "bisect", "first", "events",
          "n_cluster", "n_corner", "n_rec")
#: Columns of a recorded history row (engine units).
HISTORY_FIELDS = ("y", "q1", "q2", "case", "px", "py", "alpha", "fN", "fT", "fR", "event")

(_Y, _H, _Q1, _Q2, _ALPHA, _RATE0, _RATE1, _YB, _GA, _GB, _FMAX, _FMAX_FREE, _FLAST,
 _FNLAST, _Y_HANDOVER, _Y_CLUSTER, _Y_CORNER, _Y_CORNER_FIRST, _Y_TOUCH, _QT1,
 _QT2) = range(len(S_ROWS))
(_CASE, _MODE, _OUTCOME, _STEPS, _STALLS, _SIDE, _BISECT, _FIRST, _EVENTS, _N_CLUSTER,
 _N_CORNER, _N_REC) = range(len(N_ROWS))
# entries of a solved state (cases.EVAL_FIELDS), then the travel
_ROW = (*EVAL_FIELDS, "y")
(_R_OK, _R_U, _R_Q1, _R_Q2, _R_PX, _R_PY, _R_ALPHA, _R_FN, _R_FT, _R_FR, _R_EVENT, _R_BRANCH,
 _R_MARGIN, _R_Y) = (_ROW.index(n) for n in ("ok", "u", "q1", "q2", "px", "py", "alpha", "fN",
                                             "fT", "fR", "event", "branch", "margin", "y"))
_N_ROW = len(_ROW)
# rows of the parameter column
_PHI1, _PHI2, _K1, _K2, _MU, _R, _XC, _L, _Y0, _ELBOW = (
    PARAM_ROWS.index(n) for n in ("phi1", "phi2", "k1", "k2", "mu", "r", "xc", "l", "y0",
                                  "elbow"))
# the case data A
_U, _SIGMA, _PSX, _PSY, _YS, _ALPHA_S = range(6)

# codes as numpy integers (and flags as numpy booleans): numba compiles a function once for
# them, where it would compile it once per value of a literal int or bool argument
_TS, _TK, _L2, _J2, _L1 = (np.int64(c) for c in Case)
(_E_NONE, _E_SLIP, _E_PULL, _E_SEPARATE, _E_LIMIT, _E_TWO_POINT, _E_TO_L2, _E_TO_J2, _E_TO_TK,
 _E_SLID_OFF, _E_TO_L1, _E_WRAP_OK, _E_FOLD, _E_LOCK) = (np.int64(e) for e in Event)
_NO, _YES = np.bool_(False), np.bool_(True)
# the options' codes, by name (as floats: the options row is a float array)
_ENC_CONTACT, _ENC_NONE = float(Enclosure.CONTACT), float(Enclosure.NONE)
_L1_ALWAYS, _L1_CONTACT_POINT = float(Link1Rule.ALWAYS), float(Link1Rule.CONTACT_POINT)
_L1_REPEAT = float(Link1Rule.REPEAT)
_SNAP, _LOCK_STALL = float(Breakaway.SNAP), float(Lock.STALL)
#: A tip stuck for at most this many ``event_tol`` of travel slipped at its onset (the probe
#: of :func:`_start_contact` lies 4 ``event_tol`` past it) ...
_ONSET_HOLD = 16.0
#: ... as did one stuck for less than this travel (``l``; near a straight finger's reach a
#: tiny travel bends the joints by a milliradian, and a release would land the finger back
#: at rest on the same tip contact, over and over).
_HOLD_TRAVEL = 1e-4
(_RUNNING, _ENVELOPING, _LINK1_WRAP, _NOT_ENVELOPING, _WRAP_FAILED, _LIMIT, _NO_CONTACT,
 _OUTSIDE, _SLID_OFF, _ESCAPED, _MAX_TRAVEL, _JAMMED, _LOCKED,
 _SOLVER_FAILURE) = (int(o) for o in Outcome)
_K_NONE, _K_LINK1, _K_TIP, _K_LINK2, _K_JOINT2, _K_OUTSIDE = (int(k) for k in ContactKind)
_STEP, _BRACKET, _FIRE = 0, 1, 2
_NAN = np.nan
#: The samples of a snap's scan: 720 contact angles (tip slip) or 900 link-1 angles (link-2
#: turn) over a quarter turn, the first left out.
_SLIP_SAMPLES = np.linspace(0.0, 0.5 * np.pi, 721)[1:]
_TURN_SAMPLES = np.linspace(0.0, 0.5 * np.pi, 901)[1:]


def new_state(n: int, cap: int = 0):
    """Zeroed state arrays for ``n`` grasps (rows ``S``, ``N``, ``A``, ``W`` per grasp, see
    :data:`S_ROWS`, :data:`N_ROWS`) and history buffers of ``cap`` rows each."""
    S = np.zeros((n, len(S_ROWS)))
    N = np.zeros((n, len(N_ROWS)), dtype=np.int64)
    A = np.zeros((n, 6))
    W = np.zeros((n, 4))
    H = np.zeros((n, cap, len(HISTORY_FIELDS)))
    return S, N, A, W, H


# -- bookkeeping ----------------------------------------------------------------------------

@jit
def _log(H, N, y, case, ev, event):
    """Record a state (where a history buffer was given; rows beyond it are counted only)."""
    k = N[_N_REC]
    if k < H.shape[0]:
        H[k, 0], H[k, 1], H[k, 2], H[k, 3] = y, ev[_R_Q1], ev[_R_Q2], case
        H[k, 4], H[k, 5], H[k, 6] = ev[_R_PX], ev[_R_PY], ev[_R_ALPHA]
        H[k, 7], H[k, 8], H[k, 9], H[k, 10] = ev[_R_FN], ev[_R_FT], ev[_R_FR], event
    N[_N_REC] = k + 1


@jit_inline
def _record_force(S, N, f):
    """Raise the peak forces to ``f`` (the one without the stuck tip only off a stuck tip)."""
    S[_FMAX] = _max(S[_FMAX], f)
    if N[_CASE] != _TS:
        S[_FMAX_FREE] = _max(S[_FMAX_FREE], f)


@jit_inline
def _peak(S, N, W, y2, f2):
    """Peak force between accepted steps: where the force rose and fell, the vertex of the
    parabola through the last three states (third order in the step)."""
    y0, y1, f0, f1 = W[0], W[1], W[2], W[3]
    d1 = (f1 - f0) / (y1 - y0)
    a = ((f2 - f1) / (y2 - y1) - d1) / (y2 - y0)
    top = (f1 >= f0) and (f1 >= f2) and (a < 0.0)
    ys = _clip(0.5 * (y0 + y1) - d1 / (2.0 * a), y0, y2)
    fs = f0 + d1 * (ys - y0) + a * (ys - y0) * (ys - y1)
    fs = _min(fs, f1 + abs(f1 - f0) + abs(f2 - f1))
    if top and math.isfinite(fs):
        _record_force(S, N, fs)
    W[0], W[1], W[2], W[3] = y1, y2, f1, f2


@jit
def _new_stretch(S, W):
    """A discontinuity or a case change: the force is not one smooth curve across it."""
    W[:] = _NAN
    S[_RATE0] = _NAN
    S[_RATE1] = _NAN


@jit
def _count_event(p, S, N):
    """Count an event; events that follow each other without travel form a cluster."""
    N[_EVENTS] += 1
    if S[_Y] - S[_Y_CLUSTER] > 1e-6 * p[_L]:
        S[_Y_CLUSTER] = S[_Y]
        N[_N_CLUSTER] = 0
    N[_N_CLUSTER] += 1


@jit
def _restart(p, cfg, S, N, W, y):
    """Go on stepping from a new state (an event, a snap) at travel ``y``: a new smooth
    stretch, counted as an event."""
    S[_Y] = y
    N[_MODE] = _STEP
    S[_H] = cfg[C_H0] * p[_L]
    _count_event(p, S, N)
    _new_stretch(S, W)


@jit
def _z(p, q1, q2, alpha, fn):
    """Sliding-tip state ``(theta1, theta2, alpha, f_N)`` of link angles ``q1, q2``."""
    z = np.empty(4)
    z[0] = q1 - p[_PHI1]
    z[1] = wrap(q2 - q1) - p[_PHI2]
    z[2] = alpha
    z[3] = fn
    return z


@jit
def _tip(q1, q2, l):
    """The tip position of link angles ``q1, q2``."""
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    return j2x + l * np.cos(q2), j2y + l * np.sin(q2)


# -- entering a case --------------------------------------------------------------------------

@jit
def _stick(p, S, N, A, tx, ty):
    """The tip at ``(tx, ty)`` sticks to the material point of the object it touches now."""
    N[_CASE] = _TS
    A[_PSX], A[_PSY] = tx, ty
    A[_YS] = S[_Y]
    A[_ALPHA_S] = boundary_param(shape_of(p), tx, ty, p[_XC], p[_Y0] - S[_Y])


@jit
def _enter_joint2(p, S, N, A, q1_now):
    N[_CASE] = _J2
    A[_SIGMA] = elbow_branch(q1_now, p[_XC], p[_Y0] - S[_Y])


@jit
def _enter_link2(p, S, N, A, q1_now, s):
    N[_CASE] = _L2
    A[_U] = s
    A[_SIGMA] = elbow_branch(q1_now, p[_XC], p[_Y0] - S[_Y])


@jit
def _to_tip_slide(p, S, N, A, z, sigma):
    """Sliding tip from the state ``z = (theta1, theta2, alpha, f_N)``."""
    N[_CASE] = _TK
    A[_U] = z[2]
    A[_SIGMA] = sigma
    S[_Q1] = p[_PHI1] + z[0]
    S[_Q2] = S[_Q1] + p[_PHI2] + z[1]
    S[_ALPHA], S[_FNLAST] = z[2], z[3]


@jit
def _enter_link1(p, cfg, S, N, A, H):
    """Link-1 contact begins: apply the joint-2 actuation rule (``Options.link1``)."""
    y = S[_Y]
    row = np.empty(_N_ROW)
    _store(evaluate(_L1, p, y, A, S[_Q1], S[_Q2], S[_FNLAST], cfg), y, row)
    _record_force(S, N, row[_R_FR] if row[_R_OK] != 0.0 else 0.0)
    _log(H, N, y, _L1, row, _E_TO_L1)
    rule = cfg[C_LINK1]
    if rule == _L1_ALWAYS:
        passed = True
    else:
        passed = wrap_test(row[_R_Q1], p[_XC], p[_Y0] - y, shape_of(p), p[_L],
                           rule != _L1_CONTACT_POINT)
    if passed:
        N[_OUTCOME] = _LINK1_WRAP
    elif rule == _L1_REPEAT:
        N[_CASE] = _L1
    else:
        N[_OUTCOME] = _WRAP_FAILED


@jit
def _start_contact(p, cfg, S, N, A, W, H, kind, y_at, after_separation):
    """Begin the contact of kind ``kind`` (:func:`grasplib.engine.approach.first_contact`)
    at travel ``y_at``."""
    S[_Y] = y_at
    _new_stretch(S, W)
    N[_MODE] = _STEP
    S[_H] = cfg[C_H0] * p[_L]
    l = p[_L]
    if kind == _K_NONE:
        N[_OUTCOME] = _ESCAPED if after_separation else _NO_CONTACT
    elif kind == _K_OUTSIDE:
        N[_OUTCOME] = _OUTSIDE
    elif kind == _K_TIP:
        q1, q2 = p[_PHI1], p[_PHI1] + p[_PHI2]
        tx, ty = _tip(q1, q2, l)
        _stick(p, S, N, A, tx, ty)
        # a straight finger bends at joint 2 the way the contact normal turns link 2
        alpha = normal_of(shape_of(p), A[_ALPHA_S])
        j2x, j2y = l * np.cos(q1), l * np.sin(q1)
        tau2 = (tx - j2x) * -np.cos(alpha) - (ty - j2y) * np.sin(alpha)
        p[_ELBOW] = -1.0 if (p[_PHI2] == 0.0 and tau2 < 0.0) else 1.0
        # the force's direction at the onset decides stick or slip, not the state one first
        # step later (the friction ratio can fall back inside the cone within it): where a
        # probe just past the onset slips, the first step is that short
        probe = y_at + 4.0 * cfg[C_EVENT_TOL] * l
        if evaluate(_TS, p, probe, A, q1, q2, 0.0, cfg)[_R_EVENT] == _E_SLIP:
            S[_H] = probe - y_at
    elif kind == _K_LINK2:
        q1, q2 = p[_PHI1], p[_PHI1] + p[_PHI2]
        cy = p[_Y0] - S[_Y]
        cx = p[_XC]
        sh = shape_of(p)
        if sh[0] != CIRCLE:  # the contact point, where the circle has its centre's foot
            cx, cy = _point_of_normal(sh, q2, cx, cy)
        s_rest = (cx - l * np.cos(q1)) * np.cos(q2) + (cy - l * np.sin(q1)) * np.sin(q2)
        _enter_link2(p, S, N, A, q1, s_rest)
    elif kind == _K_JOINT2:
        _enter_joint2(p, S, N, A, p[_PHI1])
    elif kind == _K_LINK1:
        _enter_link1(p, cfg, S, N, A, H)


@jit
def _point_of_normal(sh, q, cx, cy):
    """The boundary point whose outward normal has angle ``q``."""
    return point(sh, param_of_normal(sh, q), cx, cy)


# -- the events ---------------------------------------------------------------------------

@jit_inline
def _store(sol, y, row):
    """A case's solved state (a tuple in the order of ``EVAL_FIELDS``) into the row ``row``
    (:data:`_ROW`: the same fields, then the travel)."""
    row[0] = 1.0 if sol[0] else 0.0
    row[1], row[2], row[3], row[4], row[5] = sol[1], sol[2], sol[3], sol[4], sol[5]
    row[6], row[7], row[8], row[9] = sol[6], sol[7], sol[8], sol[9]
    row[10], row[11], row[12], row[13] = float(sol[10]), sol[11], sol[12], y


@jit
def _two_point(p, cfg, N, q1, q2, px, py, cy, on_link2, alpha1):
    """Two-point contact ends the travel: enveloping or not (``Options.enclosure``).
    ``(px, py)`` is the contact on the second link (``enclosure='contact'``), ``alpha1`` the
    angle of the first contact on the object (``q1``: link 1 tangent to it)."""
    tx, ty = _tip(q1, q2, p[_L])
    rule = cfg[C_ENCLOSURE]
    if rule == _ENC_CONTACT and on_link2:
        tx, ty = px, py
    ok = True if rule == _ENC_NONE else encloses(alpha1, tx, ty, p[_XC], cy, shape_of(p))
    N[_OUTCOME] = _ENVELOPING if ok else _NOT_ENVELOPING


@jit
def _corner(p, S, N, A, y, q1, q2):
    """The contact went from link 2 to the tip and straight back (or the reverse): the one
    state left is a tip stuck where it is; if that fails at once too, or the corner comes back
    a third time within 0.001 l, the finger is jammed (the robot stalls)."""
    l = p[_L]
    # a corner reached from a stuck tip that met link 2 is that stuck state
    if y - S[_Y_TOUCH] < 1e-4 * l:
        q1, q2 = S[_QT1], S[_QT2]
    if y - S[_Y_CORNER_FIRST] < 1e-3 * l:
        N[_N_CORNER] += 1
    else:
        N[_N_CORNER] = 1
        S[_Y_CORNER_FIRST] = y
    if y - S[_Y_CORNER] < 1e-4 * l or N[_N_CORNER] >= 3:
        N[_OUTCOME] = _JAMMED
        return
    tx, ty = _tip(q1, q2, l)
    S[_Y_CORNER] = y
    _stick(p, S, N, A, tx, ty)


@jit
def _arrive(p, cfg, S, N, W, y, ev):
    """Take the state at an event as the current one (a new smooth stretch starts)."""
    S[_Y] = y
    S[_Q1], S[_Q2] = ev[_R_Q1], ev[_R_Q2]
    ok = ev[_R_OK] != 0.0
    S[_ALPHA], S[_FLAST] = ev[_R_ALPHA], (ev[_R_FR] if ok else 0.0)
    S[_FNLAST] = ev[_R_FN]
    # a stuck tip found outside its friction cone (slip, pull) is not a state the finger
    # takes: its force is not counted (the last admissible stuck state was)
    e = ev[_R_EVENT]
    counted = ok and e != _E_SLIP and e != _E_PULL
    _record_force(S, N, ev[_R_FR] if counted else 0.0)
    _restart(p, cfg, S, N, W, y)


@jit
def _classify(p, cfg, S, N, A, H, y, ev):
    """The event as it is handled: a link-2 separation through infinity is the friction
    lock; a link-2/tip hand-over straight back is a corner (handled here, no event)."""
    case = N[_CASE]
    code = int(ev[_R_EVENT])
    if (code == _E_SEPARATE and case == _L2 and abs(ev[_R_FN]) * p[_L] > p[_K2]
            and cfg[C_LOCK] == _LOCK_STALL):
        code = _E_LOCK
    _log(H, N, y, case, ev, code)
    if code == _E_TO_L2 and case == _TS:
        S[_Y_TOUCH] = y
        S[_QT1], S[_QT2] = ev[_R_Q1], ev[_R_Q2]
    handover = (code == _E_TO_L2 and case == _TK) or (code == _E_TO_TK and case == _L2)
    if handover:
        back = y - S[_Y_HANDOVER] < 1e-6 * p[_L]
        S[_Y_HANDOVER] = y
        if back:
            _corner(p, S, N, A, y, ev[_R_Q1], ev[_R_Q2])
            code = _E_NONE
    return code


@jit
def _fire(p, cfg, S, N, A, W, H, y, ev):
    """Apply the event ``ev[event]`` found at travel ``y`` (state ``ev``)."""
    _arrive(p, cfg, S, N, W, y, ev)
    code = _classify(p, cfg, S, N, A, H, y, ev)
    _handle(p, cfg, S, N, A, W, H, y, ev, code, N[_CASE], p[_Y0] - y)


@jit
def _handle(p, cfg, S, N, A, W, H, y, ev, code, case, cy):
    """The handler of each event (events that end the grasp give their outcome)."""
    q1, q2 = ev[_R_Q1], ev[_R_Q2]
    if code == _E_LIMIT:
        N[_OUTCOME] = _LIMIT
    elif code == _E_SLID_OFF:
        N[_OUTCOME] = _SLID_OFF
    elif code == _E_WRAP_OK:
        N[_OUTCOME] = _LINK1_WRAP
    elif code == _E_TWO_POINT:
        _two_point(p, cfg, N, q1, q2, ev[_R_PX], ev[_R_PY], cy, case == _L2, q1)
    elif code == _E_SLIP:  # the stuck tip breaks away: the release, or slide from here
        sigma = 1.0 if ev[_R_FT] >= 0.0 else -1.0
        z = _z(p, q1, q2, ev[_R_ALPHA], ev[_R_FN])
        # a tip that slips at the onset of its contact (see _start_contact's probe) held no
        # spring energy to release: it slides from the start, on the sliding state found
        # from the finger at rest
        snap = cfg[C_BREAKAWAY] == _SNAP
        held = y - A[_YS] > _max(_ONSET_HOLD * cfg[C_EVENT_TOL], _HOLD_TRAVEL) * p[_L]
        released = snap and held and _release(p, cfg, S, N, A, W, H, y, q1, q2, ev[_R_ALPHA],
                                               sigma)
        if snap and not held:
            z_rest, ok = solve_tip_slide_from_rest(p, y, ev[_R_ALPHA], sigma,
                                                   cfg[C_DERIVED] != 0.0)
            if ok:
                z = z_rest
        if not released:
            _to_tip_slide(p, S, N, A, z, sigma)
    elif code == _E_PULL:
        _pull(p, cfg, S, N, A, W, H, y, ev)
    elif code == _E_TO_L2:  # onto link 2, from the tip or from the joint-2 vertex
        if case == _J2:
            # off the vertex onto the outer side of link 2: the object is outside the finger
            dx = p[_XC] - p[_L] * np.cos(q1)
            dy = cy - p[_L] * np.sin(q1)
            if -dx * np.sin(q2) + dy * np.cos(q2) <= 0.0:
                N[_OUTCOME] = _OUTSIDE
        if N[_OUTCOME] == _RUNNING:
            _enter_link2(p, S, N, A, q1, p[_L] if (case == _TS or case == _TK) else 0.0)
    elif code == _E_TO_J2:
        _enter_joint2(p, S, N, A, q1)
    elif code == _E_TO_TK:
        at = line_contact_param(shape_of(p), q2)  # link 2 tangent at the tip
        _to_tip_slide(p, S, N, A, _z(p, q1, q2, at, ev[_R_FN]), 1.0)
    elif code == _E_TO_L1:
        if -p[_XC] * np.sin(q1) + cy * np.cos(q1) <= 0.0:
            N[_OUTCOME] = _OUTSIDE
        else:
            _enter_link1(p, cfg, S, N, A, H)
    elif code == _E_LOCK:
        N[_OUTCOME] = _LOCKED
        S[_FMAX] = _NAN
        S[_FMAX_FREE] = _NAN
    elif code == _E_SEPARATE:
        _separate(p, cfg, S, N, A, W, H, y)


@jit
def _pull(p, cfg, S, N, A, W, H, y, ev):
    """A stuck tip would need a pulling force: find a sliding contact, else separate."""
    derived = cfg[C_DERIVED] != 0.0
    z = _z(p, ev[_R_Q1], ev[_R_Q2], ev[_R_ALPHA], abs(ev[_R_FN]))
    sh = shape_of(p)
    for sigma in (1.0, -1.0):
        z_rest, ok_rest = solve_tip_slide_from_rest(p, y, ev[_R_ALPHA], sigma, derived)
        z_cur, ok_cur = solve_tip_slide(p, y, z, sigma, derived, SLIDE_ITERATIONS)
        q1 = p[_PHI1] + z_cur[0]
        ok_cur = ok_cur and tip_slide_valid(sh, z_cur[2], q1, q1 + p[_PHI2] + z_cur[1],
                                            z_cur[3])
        if ok_rest:
            _to_tip_slide(p, S, N, A, z_rest, sigma)
            return
        if ok_cur:
            _to_tip_slide(p, S, N, A, z_cur, sigma)
            return
    _separate(p, cfg, S, N, A, W, H, y)


@jit
def _separate(p, cfg, S, N, A, W, H, y):
    """The contact force vanished: the finger springs back to rest; look for a new contact."""
    sh = shape_of(p)
    l, xc = p[_L], p[_XC]
    cy = p[_Y0] - y
    q1, q2 = p[_PHI1], p[_PHI1] + p[_PHI2]
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    if sh[0] == CIRCLE:
        r = p[_R]
        overlap = (seg_dist(xc, cy, 0.0 * j2x, 0.0 * j2y, j2x, j2y) < r - 1e-9 * l
                   or seg_dist(xc, cy, j2x, j2y, j2x + l * np.cos(q2), j2y + l * np.sin(q2))
                   < r - 1e-9 * l)
    else:
        overlap = (link1_gap(q1, xc, cy, sh, l) < -1e-9 * l
                   or link2_penetrates(q1, q2, xc, cy, sh, l)
                   or distance(sh, j2x, j2y, xc, cy) < -1e-9 * l)
    if overlap:
        N[_OUTCOME] = _OUTSIDE
        return
    ynew, kind = first_contact(p[_PHI1], p[_PHI2], sh, xc, l, p[_Y0] - y)
    y_at = p[_Y0] - ynew if math.isfinite(ynew) else y
    S[_Q1], S[_Q2] = q1, q2
    S[_ALPHA] = _NAN
    _start_contact(p, cfg, S, N, A, W, H, kind, y_at, _YES)


# -- the end of a branch ---------------------------------------------------------------------

@jit
def _branch_end(p, cfg, S, N, A, W, H):
    """Continuation cannot proceed past ``y``: the equilibrium branch ends (a fold).

    A branch that ends with the object touching link 1 is a two-point contact; a link-2
    contact or a sliding tip snaps to its next state (:func:`_snap_link2`,
    :func:`_snap_tip`); a finger already flat is at the deflection limit; anything else is a
    solver failure.
    """
    case = N[_CASE]
    y = S[_Y]
    l = p[_L]
    row = np.empty(_N_ROW)
    _store(evaluate(case, p, y, A, S[_Q1], S[_Q2], S[_FNLAST], cfg), y, row)
    gap = link1_gap(row[_R_Q1], p[_XC], p[_Y0] - y, shape_of(p), l)
    if row[_R_OK] != 0.0 and gap < 1e-4 * l and case != _L1:
        row[_R_EVENT] = _E_TWO_POINT
        _fire(p, cfg, S, N, A, W, H, y, row)
        return
    if S[_Q1] <= 1e-12:
        N[_OUTCOME] = _LIMIT
        return
    if case == _TS and y - S[_Y_CORNER] < 1e-6 * l:
        # the stuck tip tried at a corner (see _corner) has no state either: jammed
        N[_OUTCOME] = _JAMMED
        return
    if case == _L2:
        _log(H, N, y, case, row, _E_FOLD)
        _snap_link2(p, cfg, S, N, A, W, H, row[_R_Q1])
    elif case == _TK:
        _log(H, N, y, case, row, _E_FOLD)
        _snap_tip(p, cfg, S, N, A, W, H)
    else:
        N[_OUTCOME] = _SOLVER_FAILURE


@jit_inline
def _tip_path_end(sh, a, q1, q2, xc, cy, l, face):
    """What ends a tip's path along the object at parameter ``a`` (link angles ``q1, q2``),
    in this order: 1 link 1 touching the object (two-point contact), 2 link 2 tangent at the
    tip, 3 the tip sliding off, 4 the deflection limit; -1 none (the scans of a slip and of a
    release)."""
    rel = wrap(q2 - normal_of(sh, a))
    if link1_margin(q1, xc, cy, sh, l) < 0.0:
        return 1
    if np.sin(rel) < 0.0:
        return 2
    if np.cos(rel) < 0.0:
        return 3
    if at_limit(q1, q2, face):
        return 4
    return -1


@jit
def _land_tip_path_end(p, cfg, S, N, A, kind, q1, q2, cy):
    """Go on from an end of a tip's path along the object (:func:`_tip_path_end`, kind 1 to
    4) at link angles ``q1, q2``: two-point contact, link 2 tangent at the tip, slid off, or
    the deflection limit."""
    if kind == 1:
        tx, ty = _tip(q1, q2, p[_L])
        _two_point(p, cfg, N, q1, q2, tx, ty, cy, _NO, q1)
    elif kind == 2:
        S[_Q1], S[_Q2] = q1, q2
        _enter_link2(p, S, N, A, q1, p[_L])
    else:
        N[_OUTCOME] = _SLID_OFF if kind == 3 else _LIMIT


@jit
def _scan_tip_slip(p, cfg, y, a0, sig):
    """Slip of a sliding tip along the fixed object from contact parameter ``a0`` in its
    sliding direction ``sig``, sampled over a quarter turn (:data:`_SLIP_SAMPLES`).

    Returns ``(kind, q1, q2, alpha, f_N)`` at the first sample with: 0 a new sliding
    equilibrium, 1 link 1 touching the object (two-point contact), 2 link 2 tangent at the
    tip, 3 the tip sliding off, 4 the deflection limit, 5 the object out of reach; kind -1
    (a solver failure) where none occurs.
    """
    derived, face = cfg[C_DERIVED] != 0.0, cfg[C_FACE] != 0.0
    k1, k2, l, xc = p[_K1], p[_K2], p[_L], p[_XC]
    sh = shape_of(p)
    cy = p[_Y0] - y
    s0 = _sign(tip_slide_state(p, y, a0, sig, derived)[7])
    for j in range(_SLIP_SAMPLES.size):
        a = a0 + sig * _SLIP_SAMPLES[j]
        q1, q2, th1, th2, rho, a1, a2, res = tip_slide_state(p, y, a, sig, derived)
        fn = -(k1 * th1 * rho * a1 + k2 * th2 * l * a2) / ((rho * a1) ** 2 + (l * a2) ** 2)
        kind = -1
        if _sign(res) == -s0 and fn > 0.0:
            kind = 0
        else:
            kind = _tip_path_end(sh, a, q1, q2, xc, cy, l, face)
        if kind < 0 and math.isnan(res):
            kind = 5
        if kind >= 0:
            return kind, q1, q2, a, fn
    return -1, _NAN, _NAN, _NAN, _NAN


@jit
def _snap_tip(p, cfg, S, N, A, W, H):
    """Follow a sliding tip past a fold of its branch and go on from where the slip ends."""
    l = p[_L]
    y = S[_Y] + 10 * cfg[C_EVENT_TOL] * l
    sig = A[_SIGMA]
    kind, qf, q2f, af, ff = _scan_tip_slip(p, cfg, y, S[_ALPHA], sig)
    cy = p[_Y0] - y
    _restart(p, cfg, S, N, W, y)
    if kind < 0:
        N[_OUTCOME] = _SOLVER_FAILURE
    elif kind == 0:
        _to_tip_slide(p, S, N, A, _z(p, qf, q2f, af, ff), sig)
    elif kind <= 4:
        _land_tip_path_end(p, cfg, S, N, A, kind, qf, q2f, cy)
    else:
        _separate(p, cfg, S, N, A, W, H, y)


@jit
def _scan_link2_turn(p, cfg, y, q0, q2_now):
    """Turn of link 1 from ``q0`` in the direction of its net torque, link 2 kept tangent to
    the fixed object, sampled over a quarter turn (:data:`_TURN_SAMPLES`).

    Returns ``(kind, q1, s, q2)`` at the first sample with: 0 a new equilibrium, 1 link 1
    meeting the object, 2 joint 2 meeting it with link 2 still on it (the wedge; ``q2`` the
    last link-2 angle before, ``q2_now`` if none), 3 the contact reaching joint 2, 4 the
    contact reaching the tip, 5 the deflection limit; kind -1 where none occurs.
    """
    face = cfg[C_FACE] != 0.0
    l, xc = p[_L], p[_XC]
    sh = shape_of(p)
    cy = p[_Y0] - y
    r0 = link2_at_angle(p, y, q0 + 0.0)[2]
    rp = link2_at_angle(p, y, q0 + 1e-4)[2]
    rm = link2_at_angle(p, y, q0 + -1e-4)[2]
    # at a fold the residual has an extremum in q1 that just left zero: the net torque has
    # the sign of its curvature there, whatever the round-off sign of r0
    sgn = _sign(rp + rm - 2.0 * r0) if (rp - r0) * (rm - r0) > 0.0 else _sign(r0)
    q2_prev = q2_now
    for j in range(_TURN_SAMPLES.size):
        q = q0 - sgn * _TURN_SAMPLES[j]
        s, q2, res = link2_at_angle(p, y, q)
        kind = -1
        if _sign(res) == -sgn:
            kind = 0
        elif link1_gap(q, xc, cy, sh, l) <= 0.0:
            kind = 1
        elif math.isnan(s):
            kind = 2
        elif s <= 0.0:
            kind = 3
        elif s >= l:
            kind = 4
        elif at_limit(q, q2, face):
            kind = 5
        if kind >= 0:
            return kind, q, s, (q2_prev if kind == 2 else q2)
        q2_prev = q2
    return -1, _NAN, _NAN, _NAN


@jit
def _snap_link2(p, cfg, S, N, A, W, H, q0):
    """Follow the unbalanced link-1 torque past a fold of the link-2 branch and go on from
    where the turn ends."""
    l = p[_L]
    sh = shape_of(p)
    y = S[_Y] + 10 * cfg[C_EVENT_TOL] * l
    kind, qf, sf, q2f = _scan_link2_turn(p, cfg, y, q0, S[_Q2])
    cy = p[_Y0] - y
    _restart(p, cfg, S, N, W, y)
    S[_Q1], S[_Q2] = qf, q2f
    S[_ALPHA] = line_contact_param(sh, q2f)
    j2x, j2y = l * np.cos(qf), l * np.sin(qf)
    if kind < 0:
        N[_OUTCOME] = _SOLVER_FAILURE
    elif kind == 5:
        N[_OUTCOME] = _LIMIT
    elif kind == 2:  # the object in the crook: on joint 2 and on link 2
        _two_point(p, cfg, N, qf, q2f, j2x, j2y, cy, _NO,
                   normal_at(sh, j2x, j2y, p[_XC], cy))
    elif kind == 0:
        _enter_link2(p, S, N, A, qf, sf)
    elif kind == 1:
        _two_point(p, cfg, N, qf, q2f, j2x + sf * np.cos(q2f), j2y + sf * np.sin(q2f), cy,
                   _YES, qf)
    elif kind == 3:
        _enter_joint2(p, S, N, A, qf)
    else:
        fn = link2_normal_force(p, qf, q2f, sf)
        at = line_contact_param(sh, q2f)
        _to_tip_slide(p, S, N, A, _z(p, qf, q2f, at, fn), 1.0)


# -- the release after a breakaway ------------------------------------------------------

#: The release's free flight: the largest turn of a joint per sample (radians); a finger whose
#: deflections are all below ``_AT_REST`` (radians) is back at rest.
_FLIGHT_TURN = 0.002
_AT_REST = 1e-9
#: Hand-overs between a sliding tip and the free flight within one release, at most.
_RELEASE_LEGS = 8
#: Bisection steps that locate where a release's slide stops or leaves the object, or where
#: its flight meets it.
_RELEASE_BISECTIONS = 50


@jit_inline
def _release_drive(p, sh, a, sig, q1, q2):
    """The released finger with its tip on the object at parameter ``a``, sliding in the
    direction ``sig`` of ``a``: ``(lam, v, den)``.

    The finger descends in its spring potential, ``theta' = -K theta + J^T f`` (the same
    damping at both joints; ``J`` the tip's Jacobian), with the contact force
    ``f = lam (n - mu u)``: ``n`` the object's outward normal, ``u`` the sliding direction,
    the kinetic friction opposing the slide. ``lam`` keeps the tip on the object (its normal
    speed zero), ``v`` is the tip's speed along ``u``; ``den`` is ``n . J J^T (n - mu u)``,
    negative where friction is strong enough to turn the normal force against the motion
    (then a slide is unstable: the tip leaves or jams).
    """
    k1, k2, mu, l = p[_K1], p[_K2], p[_MU], p[_L]
    cn, sn = frame(sh, a)[6:8]
    nx, ny = sn, -cn
    ux, uy = sig * cn, sig * sn
    s1, c1, s2, c2 = np.sin(q1), np.cos(q1), np.sin(q2), np.cos(q2)
    jax, jay = -l * (s1 + s2), l * (c1 + c2)  # the tip per unit theta1
    jbx, jby = -l * s2, l * c2  # per unit theta2
    th1, th2 = q1 - p[_PHI1], wrap(q2 - q1) - p[_PHI2]
    g1, g2 = -k1 * th1, -k2 * th2
    vx, vy = jax * g1 + jbx * g2, jay * g1 + jby * g2  # the tip's velocity without contact
    fx, fy = nx - mu * ux, ny - mu * uy
    t1, t2 = jax * fx + jay * fy, jbx * fx + jby * fy
    wx, wy = jax * t1 + jbx * t2, jay * t1 + jby * t2  # per unit lam
    den = nx * wx + ny * wy
    lam = -(nx * vx + ny * vy) / den
    v = ux * (vx + lam * wx) + uy * (vy + lam * wy)
    return lam, v, den


@jit
def _release_stop(p, sh, y, a, sig, derived):
    """The slide of :func:`_release_drive` at parameter ``a``: ``(stop, q1, q2)``, the pose
    there and 0 it goes on, 1 it stops there (or friction jams it), 2 the finger leaves the
    object (or the tip cannot reach it: NaN angles)."""
    q1, q2 = tip_slide_state(p, y, a, sig, derived)[:2]
    if math.isnan(q1):
        return 2, q1, q2
    lam, v, den = _release_drive(p, sh, a, sig, q1, q2)
    if den <= 0.0:
        # friction this strong makes a slide unstable: the finger leaves where the descent
        # without contact moves the tip off the object (lam > 0 then), else the tip jams
        return (2 if lam > 0.0 else 1), q1, q2
    if lam <= 0.0:
        return 2, q1, q2
    return (1 if v <= 0.0 else 0), q1, q2


@jit
def _release_slide(p, cfg, y, a0, sig):
    """The tip of the released finger slides along the object from parameter ``a0`` in the
    direction ``sig``, sampled as :func:`_scan_tip_slip` samples.

    Returns ``(kind, q1, q2, alpha, lam)`` at the first sample with: 0 the slide stopping
    (a sliding equilibrium, located by bisection), 1 link 1 touching the object (two-point
    contact), 2 link 2 tangent at the tip, 3 the tip sliding off, 4 the deflection limit,
    5 the finger leaving the object (where it does, located by bisection), 6 the finger
    straight at its reach with the tip on the object; kind -1 where none occurs within a
    quarter turn.
    """
    derived, face = cfg[C_DERIVED] != 0.0, cfg[C_FACE] != 0.0
    l, xc = p[_L], p[_XC]
    sh = shape_of(p)
    cy = p[_Y0] - y
    a_prev = a0
    for j in range(_SLIP_SAMPLES.size):
        a = a0 + sig * _SLIP_SAMPLES[j]
        stop, q1, q2 = _release_stop(p, sh, y, a, sig, derived)
        if stop != 0:
            lo, hi = a_prev, a
            for _ in range(_RELEASE_BISECTIONS):
                mid = 0.5 * (lo + hi)
                if _release_stop(p, sh, y, mid, sig, derived)[0] == stop:
                    hi = mid
                else:
                    lo = mid
            # a stop is an equilibrium: either end; a departure leaves from where it must
            a = lo if stop == 1 else hi
            q1, q2 = tip_slide_state(p, y, a, sig, derived)[:2]
            if math.isnan(q1):  # the finger straightened at its reach: no way on
                return 6, _NAN, _NAN, lo, _NAN
            lam = _release_drive(p, sh, a, sig, q1, q2)[0]
            return (0 if stop == 1 else 5), q1, q2, a, lam
        kind = _tip_path_end(sh, a, q1, q2, xc, cy, l, face)
        if kind >= 0:
            return kind, q1, q2, a, _NAN
        a_prev = a
    return -1, _NAN, _NAN, _NAN, _NAN


@jit_inline
def _flight_pose(p, th1, th2, s):
    """Link angles of the free flight ``theta_i(s) = theta_i(0) exp(-k_i s / k_max)``."""
    kmax = _max(p[_K1], p[_K2])
    q1 = p[_PHI1] + th1 * np.exp(-p[_K1] / kmax * s)
    return q1, q1 + p[_PHI2] + th2 * np.exp(-p[_K2] / kmax * s)


@jit
def _touch(p, sh, cy, q1, q2):
    """The part of the finger (link angles ``q1, q2``) nearest to meeting the object:
    ``(kind, clearance, foot)``, kind a :class:`grasplib.codes.ContactKind` (``OUTSIDE``
    where the object is on a link's outer side, or on link 2's outer side at the tip), foot
    the position along link 2."""
    l, xc = p[_L], p[_XC]
    j2x, j2y = l * np.cos(q1), l * np.sin(q1)
    tx, ty = j2x + l * np.cos(q2), j2y + l * np.sin(q2)
    g1, _, side1 = segment_clearance(sh, 0.0, 0.0, q1, xc, cy, l)
    g2, foot, side2 = segment_clearance(sh, j2x, j2y, q2, xc, cy, l)
    gt = distance(sh, tx, ty, xc, cy)
    gj = distance(sh, j2x, j2y, xc, cy)
    kind, gap = (_K_LINK1 if side1 > 0.0 else _K_OUTSIDE), g1
    if gt < gap:
        kind, gap = (_K_TIP if side2 > 0.0 else _K_OUTSIDE), gt
    if g2 < gap:
        kind, gap = (_K_LINK2 if side2 > 0.0 else _K_OUTSIDE), g2
    if gj < gap:
        kind, gap = _K_JOINT2, gj
    return kind, gap, foot


@jit
def _release_flight(p, y, q1, q2):
    """The released finger, clear of the object, relaxes from link angles ``q1, q2``
    towards its rest shape along the descent of :func:`_release_drive` without contact,
    :func:`_flight_pose`, sampled so that no joint turns more than :data:`_FLIGHT_TURN`.

    Returns ``(kind, q1, q2, foot, moved)`` where a part first meets the object (the pose
    just before, located by bisection; kind and foot as :func:`_touch`; ``moved`` False
    where it meets it at once), or kind ``NONE`` and the rest pose."""
    sh = shape_of(p)
    cy = p[_Y0] - y
    tol = TWO_POINT_TOL * p[_L]
    kmax = _max(p[_K1], p[_K2])
    c1, c2 = p[_K1] / kmax, p[_K2] / kmax
    th1, th2 = q1 - p[_PHI1], wrap(q2 - q1) - p[_PHI2]
    s = 0.0
    for _ in range(100000):
        e1, e2 = abs(th1) * np.exp(-c1 * s), abs(th2) * np.exp(-c2 * s)
        if _max(e1, e2) < _AT_REST:
            break
        s_new = s + _min(_FLIGHT_TURN / _max(c1 * e1, c2 * e2), 0.5 / _min(c1, c2))
        qa, qb = _flight_pose(p, th1, th2, s_new)
        kind, gap, foot = _touch(p, sh, cy, qa, qb)
        if gap < -tol:
            lo, hi = s, s_new
            for _ in range(_RELEASE_BISECTIONS):
                mid = 0.5 * (lo + hi)
                qa, qb = _flight_pose(p, th1, th2, mid)
                if _touch(p, sh, cy, qa, qb)[1] < -tol:
                    hi = mid
                else:
                    lo = mid
            qa, qb = _flight_pose(p, th1, th2, hi)
            kind, gap, foot = _touch(p, sh, cy, qa, qb)
            qa, qb = _flight_pose(p, th1, th2, lo)
            return kind, qa, qb, foot, lo > 0.0
        s = s_new
    return _K_NONE, p[_PHI1], p[_PHI1] + p[_PHI2], _NAN, _YES


@jit
def _release(p, cfg, S, N, A, W, H, y, q1, q2, alpha, sig):
    """The snap at a breakaway (``Options.breakaway='snap'``): the stored spring energy is
    released and the finger relaxes from its stuck pose towards its rest shape, the object
    an obstacle; the first contact state it comes to rest in, or meets, is the new state.

    The tip slides on the object while the descent presses it there (:func:`_release_slide`):
    the slide stopping is a sliding tip (the ``'continue'`` reading's state where the slide
    is stable at once), link 1 or link 2 reaching the object are two-point or link-2
    contact. Where the descent lifts the tip off, the finger flies free
    (:func:`_release_flight`) to the first part that meets the object: link 2, joint 2 or
    link 1 begin that contact, the tip sticks where the friction cone holds it and slides on
    where it does not; a finger back at rest without a contact goes on to the next one.

    A finger that straightens with its tip on the object snaps through: its elbow bends
    the other way and the tip slides back (further on the object is out of reach).

    Returns False where the descent has no direction: the finger meets the object with its
    tip where the flight begins, or the release hands over more than :data:`_RELEASE_LEGS`
    times; the tip then slides on from the breakaway as in the ``'continue'`` reading (the
    caller's state is then set again).
    """
    l = p[_L]
    sh = shape_of(p)
    cy = p[_Y0] - y
    derived = cfg[C_DERIVED] != 0.0
    elbow = p[_ELBOW]
    sliding = True
    for _ in range(_RELEASE_LEGS):
        if sliding:
            kind, q1, q2, alpha, lam = _release_slide(p, cfg, y, alpha, sig)
            S[_Q1], S[_Q2], S[_ALPHA] = q1, q2, alpha
            if kind == 6:  # through the straight pose: the elbow bends the other way, and the
                # tip, out of reach further on, slides back
                p[_ELBOW] = -p[_ELBOW]
                sig = -sig
                continue
            if kind == 5:
                sliding = False
            elif kind < 0:
                N[_OUTCOME] = _SOLVER_FAILURE
                return True
            elif kind == 0:
                z = _z(p, q1, q2, alpha, lam)
                z_eq, ok = solve_tip_slide(p, y, z, sig, derived, SLIDE_ITERATIONS)
                qe = p[_PHI1] + z_eq[0]
                if ok and tip_slide_valid(sh, z_eq[2], qe, qe + p[_PHI2] + z_eq[1], z_eq[3]):
                    z = z_eq
                _to_tip_slide(p, S, N, A, z, sig)
                return True
            else:
                _land_tip_path_end(p, cfg, S, N, A, kind, q1, q2, cy)
                return True
            continue
        kind, q1, q2, foot, moved = _release_flight(p, y, q1, q2)
        if kind == _K_TIP and not moved:
            break
        S[_Q1], S[_Q2] = q1, q2
        S[_ALPHA] = _NAN
        if kind == _K_TIP:
            p[_ELBOW] = 1.0 if wrap(q2 - q1) >= 0.0 else -1.0
            tx, ty = _tip(q1, q2, l)
            _stick(p, S, N, A, tx, ty)
            row = np.empty(_N_ROW)
            _store(evaluate(_TS, p, y, A, q1, q2, 0.0, cfg), y, row)
            if row[_R_EVENT] == _E_SLIP:
                sig = 1.0 if row[_R_FT] >= 0.0 else -1.0
                alpha = A[_ALPHA_S]
                sliding = True
                continue
            if row[_R_EVENT] == _E_PULL:
                _pull(p, cfg, S, N, A, W, H, y, row)
            return True
        if kind == _K_LINK2:
            _enter_link2(p, S, N, A, q1, foot)
        elif kind == _K_JOINT2:
            _enter_joint2(p, S, N, A, q1)
        elif kind == _K_LINK1:
            _enter_link1(p, cfg, S, N, A, H)
        elif kind == _K_OUTSIDE:
            N[_OUTCOME] = _OUTSIDE
        else:
            _separate(p, cfg, S, N, A, W, H, y)
        return True
    p[_ELBOW] = elbow
    return False


# -- one trial ------------------------------------------------------------------------------

@jit_inline
def _trial_travel(S, N, tol):
    """The next trial travel: a step, a bracket trial (regula falsi with the Illinois
    weighting, kept ``tol / 2`` inside; bisection where an end has no clearance or the last
    secant step did not halve the bracket) or the far end itself. ``(ytry, secant)``."""
    y, yb, ga, gb = S[_Y], S[_YB], S[_GA], S[_GB]
    w = yb - y
    t = ga / (ga - gb)
    secant = (ga > 0.0) and (gb < 0.0) and math.isfinite(t) and N[_BISECT] == 0
    edge = _min(0.5 * tol, 0.25 * w)
    mode = N[_MODE]
    if mode == _STEP:
        return y + S[_H], secant
    if mode == _BRACKET:
        return (_clip(y + t * w, y + edge, yb - edge) if secant else y + 0.5 * w), secant
    return yb, secant


@jit_inline
def _continues(S, y, ytry, ev, stepping, max_turn):
    """Whether the solve ``ev`` continues the last equilibrium: ``(ok, turn, rate0, rate1)``,
    its largest turn (radians) and joint-angle rates."""
    q1, q2 = ev[_R_Q1], ev[_R_Q2]
    d1 = wrap(q1 - S[_Q1])
    turn = _max(abs(d1), abs(wrap(q2 - S[_Q2])))
    d_alpha = abs(wrap(ev[_R_ALPHA] - S[_ALPHA]))
    if not math.isnan(d_alpha):
        turn = _max(turn, d_alpha)
    dy = ytry - y
    d2 = wrap(q2 - q1 - S[_Q2] + S[_Q1])
    dev = _max(abs(d1 - S[_RATE0] * dy), abs(d2 - S[_RATE1] * dy))
    bent = dev > _max(0.5 * _max(abs(d1), abs(d2)), 0.1 * max_turn)
    ok = ev[_R_OK] != 0.0 and (turn <= max_turn) and not (bent and stepping)
    return ok, turn, d1 / dy, d2 / dy


@jit_inline
def _accept(p, cfg, S, N, A, W, H, ytry, ev):
    """Take the solve ``ev`` at travel ``ytry`` as the new equilibrium."""
    S[_Y] = ytry
    A[_U], A[_SIGMA] = ev[_R_U], ev[_R_BRANCH]
    S[_Q1], S[_Q2] = ev[_R_Q1], ev[_R_Q2]
    S[_ALPHA], S[_FLAST] = ev[_R_ALPHA], ev[_R_FR]
    S[_FNLAST] = ev[_R_FN]
    S[_GA] = ev[_R_MARGIN]
    _record_force(S, N, ev[_R_FR])
    _peak(S, N, W, ytry, ev[_R_FR])
    N[_STEPS] += 1
    _log(H, N, ytry, N[_CASE], ev, _E_NONE)
    if S[_Y] > cfg[C_MAX_TRAVEL]:
        N[_OUTCOME] = _MAX_TRAVEL


@jit_inline
def _advance(p, cfg, S, N, A, W, H, mode, y, ytry, ev, good, turn, rate0, rate1, hmax):
    """Accept a good solve and adapt the step; True where the branch ends in a run of steps
    without progress (a fold approached without end)."""
    max_turn = cfg[C_MAX_TURN]
    small = good and (ytry - y < 1e-6 * p[_L])
    if small:
        N[_STALLS] += 1
    elif good:
        N[_STALLS] = 0
    fold = small and N[_STALLS] >= cfg[C_MAX_STALLS]
    f_old = S[_FLAST]
    if good:
        _accept(p, cfg, S, N, A, W, H, ytry, ev)
        S[_RATE0], S[_RATE1] = rate0, rate1
    # longer steps only where the state and the force change little
    # (a stuck tip's state is closed form: no Newton iterate to carry onto another branch)
    calm = (N[_CASE] == _TS or abs(ev[_R_FR] - f_old)
            <= cfg[C_FORCE_CHANGE] * _max(abs(ev[_R_FR]), f_old) + 1e-12)
    if mode == _STEP and good and (turn < 0.5 * max_turn) and calm:
        S[_H] = _min(2.0 * S[_H], hmax)
    # a bracket closed on a point that is fine when reached from nearby: the long step had
    # jumped to another branch, so shorten the steps
    if mode == _FIRE and good:
        N[_MODE] = _STEP
        S[_H] *= 0.125
    return fold


@jit_inline
def _narrow(S, N, mode, ytry, margin, ok, trig, good, secant, width, tol):
    """Open, narrow and close the event bracket. A step without a continuing solve is
    shortened fourfold; once it is down to ``4 tol`` its end is bracketed like an event."""
    stepping, bracket = mode == _STEP, mode == _BRACKET
    shorten = stepping and not ok and (S[_H] > 4.0 * tol)
    if shorten:
        S[_H] *= 0.25
    start = stepping and (trig or not ok) and not shorten
    if start:
        N[_MODE] = _BRACKET
    if start or (bracket and not good):
        S[_YB] = ytry
        S[_GB] = margin if ok else _NAN
    if start:
        N[_SIDE] = 0
        N[_BISECT] = 0
    if bracket:  # Illinois: an end kept twice in a row has its clearance halved
        side = N[_SIDE]
        if good and side == -1:
            S[_GB] *= 0.5
        if not good and ok and side == 1:
            S[_GA] *= 0.5
        N[_SIDE] = -1 if good else 1
        N[_BISECT] = 1 if (secant and S[_YB] - S[_Y] > 0.5 * width) else 0
    if (start or bracket) and (S[_YB] - S[_Y] <= tol):
        N[_MODE] = _FIRE


@jit_inline
def _trial(p, cfg, S, N, A, W, H, tol, hmax, ev):
    """One trial: returns 1 to fire (the state at the event in ``ev``), 2 if the branch
    ends, 0 to go on."""
    case, mode, y = N[_CASE], N[_MODE], S[_Y]
    width = S[_YB] - y
    ytry, secant = _trial_travel(S, N, tol)
    _store(evaluate(case, p, ytry, A, S[_Q1], S[_Q2], S[_FNLAST], cfg), ytry, ev)
    ok, turn, rate0, rate1 = _continues(S, y, ytry, ev, mode == _STEP, cfg[C_MAX_TURN])
    trig = ev[_R_EVENT] != 0.0
    good = ok and not trig
    fold = _advance(p, cfg, S, N, A, W, H, mode, y, ytry, ev, good, turn, rate0, rate1, hmax)
    _narrow(S, N, mode, ytry, ev[_R_MARGIN], ok, trig, good, secant, width, tol)
    if mode == _FIRE and ok and trig:
        return 1
    if (mode == _FIRE and not ok) or fold:
        return 2
    return 0


@jit_inline
def _watchdog(p, cfg, S, N, A):
    """Corners handed back and forth, chattering and grasps that make no progress."""
    case = N[_CASE]
    if N[_N_CLUSTER] >= 6 and N[_OUTCOME] == _RUNNING and (case == _L2 or case == _TK):
        N[_N_CLUSTER] = 0
        _corner(p, S, N, A, S[_Y], S[_Q1], S[_Q2])
    if ((N[_EVENTS] > cfg[C_MAX_EVENTS] or N[_STEPS] > cfg[C_MAX_STEPS])
            and N[_OUTCOME] == _RUNNING):
        N[_OUTCOME] = _SOLVER_FAILURE


# -- a grasp and a batch --------------------------------------------------------------------

@jit
def run_grasp(p, cfg, S, N, A, W, H):
    """Advance one grasp from first contact until it is decided.

    Parameters
    ----------
    p : (14,) float array
        The grasp's constants (:data:`grasplib.engine.cases.PARAM_ROWS`); ``y0`` and
        ``elbow`` are set here.
    cfg : float array
        The options (:data:`grasplib.engine.cases.CFG_FIELDS`).
    S, N, A, W : arrays
        The grasp's state (zeros on entry; :data:`S_ROWS`, :data:`N_ROWS`), changed in place:
        on return ``N[outcome]``, ``S[fmax]``, ... are the result.
    H : (cap, 11) float array
        History buffer (:data:`HISTORY_FIELDS`); ``N[n_rec]`` rows were recorded (more than
        ``cap`` means it overflowed: run again with a larger one).
    """
    S[_H] = cfg[C_H0] * p[_L]
    S[_Q1] = p[_PHI1]
    S[_Q2] = p[_PHI1] + p[_PHI2]
    S[_ALPHA] = _NAN
    S[_RATE0], S[_RATE1] = _NAN, _NAN
    S[_GA], S[_GB] = _NAN, _NAN
    for k in (_Y_HANDOVER, _Y_CLUSTER, _Y_CORNER, _Y_CORNER_FIRST, _Y_TOUCH):
        S[k] = -np.inf
    W[:] = _NAN
    y0, kind = first_contact(p[_PHI1], p[_PHI2], shape_of(p), p[_XC], p[_L], np.inf)
    p[_Y0] = y0 if math.isfinite(y0) else 0.0
    N[_FIRST] = kind
    _start_contact(p, cfg, S, N, A, W, H, kind, 0.0, _NO)
    tol = cfg[C_EVENT_TOL] * p[_L]
    hmax = cfg[C_MAX_STEP] * p[_L]
    ev = np.empty(_N_ROW)
    for _ in range(int(cfg[C_MAX_ITER])):
        if N[_OUTCOME] != _RUNNING:
            return
        res = _trial(p, cfg, S, N, A, W, H, tol, hmax, ev)
        if res == 1:
            _fire(p, cfg, S, N, A, W, H, ev[_R_Y], ev)
        elif res == 2:
            _branch_end(p, cfg, S, N, A, W, H)
        _watchdog(p, cfg, S, N, A)
    if N[_OUTCOME] == _RUNNING:
        N[_OUTCOME] = _SOLVER_FAILURE


@jit
def run_serial(P, cfg, S, N, A, W, H):
    """:func:`run_grasp` for every row of the parameter table ``P`` (one per grasp), on
    this thread. The state arrays have one row per grasp (:func:`new_state`); each grasp
    gets borrowed views of its rows (:func:`grasplib._jit._borrow`: no reference counting in
    the calls below, the caller holds the arrays)."""
    c = _borrow(cfg)
    for i in range(P.shape[0]):
        run_grasp(_borrow(P[i]), c, _borrow(S[i]), _borrow(N[i]), _borrow(A[i]), _borrow(W[i]),
                  _borrow(H[i]))


@jit_parallel
def run_parallel(P, cfg, S, N, A, W, H, order):
    """:func:`run_serial` with the grasps spread over numba's threads (``prange``), taken in
    the order ``order`` (a permutation of the rows: numba's default threading layer gives
    each thread one contiguous share of the loop, so the order decides the balance; see
    :func:`grasplib.engine.run_batch`)."""
    c = _borrow(cfg)
    for k in prange(order.shape[0]):
        i = order[k]
        run_grasp(_borrow(P[i]), c, _borrow(S[i]), _borrow(N[i]), _borrow(A[i]), _borrow(W[i]),
                  _borrow(H[i]))

