"""Quasi-static travel of the robot into the object: one grasp, or many grasps as arrays.

How the engine works
--------------------
:func:`simulate_batch` advances every grasp of a batch together (class ``_Engine``). Each
grasp is in one contact case (:class:`grasplib.codes.Case`) and one mode: *stepping* (advance
``y`` by ``h``), *bracketing* an event, or *firing* it. One loop iteration makes, per contact
case, one vectorised call of :func:`grasplib.contact.evaluate` for all grasps in that case,
whatever their mode; ``_iterate`` then moves each grasp on:

* a solve counts as the continuation of the previous equilibrium only if no link angle and
  not the contact point on the object moved by more than ``Options.max_turn_deg`` and, for
  a step, its joint angles did not bend away from the secant prediction of the last step by
  more than half their change (near a fold such a step would cross onto the unstable half
  of the branch); a step without such a solve is shortened fourfold and retried; steps grow
  (doubling, up to ``Options.max_step``) only where state and force change little;
* every solve reports the event it triggers and its clearance from the nearest event
  (``Eval.margin``); a step that triggers one opens a bracket, narrowed by regula falsi
  (Illinois) on the clearance, or by bisection where the far end has no equilibrium (a step
  already shortened to ``4 event_tol`` without one), down to ``Options.event_tol``;
* ``fire`` takes the state at the event and dispatches it through ``_HANDLERS`` (events that
  end the grasp outright are in ``_ENDS``); a branch without equilibrium however short the
  step is a fold: ``branch_end`` snaps the finger (link 2 turning about its tangency, a
  sliding tip slipping along the object) to the next state, recorded as a ``fold`` event.

For a circle (and no recorded history) the trials of the cases tip stick, tip slide, link 2
and joint 2 run compiled, grasp after grasp (:func:`grasplib.kernel.advance`, a transcription of
``_iterate`` and of those cases that gives the same numbers to round-off: to the last bit where
numpy's vectorised sine, cosine and arc tangent round as the scalar libm does, in the last bits
on CPUs where they do not, such as AVX-512 ones; :func:`set_compiled` switches the kernel off,
as a check): each grasp is stepped
until it has an event to fire or a branch end, which ``_iterate_compiled`` then hands to
``fire`` and ``branch_end`` as above. Small batches no longer pay numpy's fixed cost per call
and per trial. The per-grasp state lives in tables (``S``, ``N``, ``A``, ``W``) whose rows are
the engine's named arrays, so both share it.

A new contact case is a function in :mod:`grasplib.contact` (its equations, events and
clearances) and an entry in :class:`grasplib.codes.Case`; the engine steps it with numpy (only
the cases in :data:`grasplib.kernel.COMPILED_CASES` are compiled; compiling a new one is an
optional second step, checked by ``tests/test_kernel.py``). A change to the equations of a
compiled case goes into its transcription in :mod:`grasplib.kernel` too (that test fails until
it does). A new event is a code in :class:`grasplib.codes.Event`, its test and clearance in
the case that raises it, and a handler in ``_HANDLERS``.

The peak force between steps is located by parabolic interpolation, so it does not depend on
where the steps fall.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import contact as C
from . import kernel as K
from ._checks import (
    K1_RANGE,
    K_RATIO_RANGE,
    LENGTH_RANGE,
    MU_MAX,
    R_OVER_L_MAX,
    broadcast_named,
    check_array_range,
    check_choice,
    check_instance,
    check_int,
    check_positive,
    check_range,
)
from .codes import Outcome, labels
from .geometry import (
    CONTACT_KINDS,
    K_JOINT2,
    K_LINK1,
    K_LINK2,
    K_NONE,
    K_OUTSIDE,
    K_TIP,
    Finger,
    first_contact,
    forward_kinematics,
    series_stiffness,
    wrap_angle,
)
from .shapes import Circle, Shape

__all__ = [
    "set_compiled",
    "Options",
    "OUTCOMES",
    "SUCCESS_OUTCOMES",
    "Grasp",
    "History",
    "BatchResult",
    "simulate",
    "simulate_batch",
    "ContinuedTravel",
    "continue_travel",
]

#: Why a grasp ended (index = code in :class:`BatchResult`; see :class:`grasplib.codes.Outcome`).
OUTCOMES = labels(Outcome)
(O_RUNNING, O_ENVELOPING, O_LINK1_WRAP, O_NOT_ENVELOPING, O_WRAP_FAILED, O_LIMIT,
 O_NO_CONTACT, O_OUTSIDE, O_SLID_OFF, O_ESCAPED, O_MAX_TRAVEL, O_JAMMED, O_LOCKED,
 O_SOLVER_FAILURE) = Outcome
SUCCESS_OUTCOMES = (Outcome.ENVELOPING.label, Outcome.LINK1_WRAP.label)

_CHOICES = {
    "enclosure": ("tip", "contact", "none"),
    "link1": ("actuate_once", "always", "contact_point", "repeat"),
    "breakaway": ("snap", "continue"),
    "eq5": ("derived", "printed"),
    "link1_force": ("kinetic", "normal"),
    "limit": ("face", "link1"),
    "lock": ("stall", "separate"),
}

#: Upper bounds of the numerical settings of :class:`Options` (larger can only be a mistake).
_NUMERIC_BOUNDS = {"max_travel": 100.0, "max_step": 0.5, "event_tol": 1e-4,
                   "max_turn_deg": 180.0}


@dataclass(frozen=True)
class Options:
    """Modelling choices the paper leaves open, and numerical settings.

    The defaults are the reading documented in the book (chapter "What the paper leaves
    open"); every alternative is a value of the same field.

    Parameters
    ----------
    enclosure : {'tip', 'contact', 'none'}
        Second point of the enclosure test at two-point contact: the tip of link 2, the actual
        link-2 contact point, or no test (every two-point contact succeeds).
    link1 : {'actuate_once', 'always', 'contact_point', 'repeat'}
        Rule for contact on link 1: actuate joint 2 once when link-1 contact begins and test
        the tip of link 2; count every link-1 contact a success; test the contact point of
        link 2 instead of its tip; or repeat the tip test while the robot keeps moving.
    breakaway : {'snap', 'continue'}
        When a stuck tip breaks away: re-solve the sliding contact from the undeflected finger
        (the stored energy is released), or continue the sliding branch from the stuck state.
    eq5 : {'derived', 'printed'}
        Joint-2 torque of the sliding tip as derived here (``q2 - alpha``) or as printed in the
        paper's eq. 5 (``q2 + alpha``).
    link1_force : {'kinetic', 'normal'}
        Resultant force reported for a link-1 contact: ``f_N sqrt(1 + mu^2)`` or ``f_N``.
    lock : {'stall', 'separate'}
        A link-2 contact that runs into the friction lock (contact at joint 2 with joint 2
        still loaded, the resultant through the base, see the book's chapter "Forces"): the
        robot stalls (outcome ``friction_lock``, a failure, peak force NaN: it diverges), or,
        as before this choice existed, the finger is taken to separate.
    limit : {'face', 'link1'}
        Deflection limit: the finger meets the robot's face (link 1 flat, or the tip behind
        the face) or the other finger (link 1 past the centreline) (default), or link 1 flat
        only (the paper's ``phi1 + theta1 = 0`` taken literally). See
        :func:`grasplib.contact.at_limit`.
    max_travel : float
        Travel (in link lengths, at most 100) after which an undecided grasp is a failure.
    max_step : float
        Largest continuation step in ``y`` (link lengths, at most 0.5).
    event_tol : float
        Events are located in ``y`` to this tolerance (link lengths, at most 1e-4 and
        smaller than ``max_step``).
    static_friction : float
        Static friction of a stuck tip as a multiple of ``mu`` (at least 1): the tip breaks
        away once ``|f_T| > static_friction * mu * f_N``; every sliding contact uses ``mu``.
        The default 1 is the paper's single coefficient.
    max_turn_deg : float
        Largest change of either link angle in one accepted continuation step (degrees). A
        solve that lands further from the previous equilibrium is not its continuation (the
        Newton iteration found another branch): the step is rejected and retried shorter. A
        change that persists down to ``event_tol`` is a genuine discontinuity (a fold) and
        becomes an event. At most 180.

    Raises
    ------
    TypeError
        If a choice is not a string or a setting not a real number.
    ValueError
        If a choice is unknown or a setting out of its range (the message names it).
    """

    enclosure: str = "tip"
    link1: str = "actuate_once"
    breakaway: str = "snap"
    eq5: str = "derived"
    link1_force: str = "kinetic"
    limit: str = "face"
    lock: str = "stall"
    max_travel: float = 6.0
    max_step: float = 0.02
    event_tol: float = 1e-8
    max_turn_deg: float = 3.0
    static_friction: float = 1.0

    def __post_init__(self) -> None:
        for name, allowed in _CHOICES.items():
            check_choice(name, getattr(self, name), allowed)
        for name, hi in _NUMERIC_BOUNDS.items():  # stored as floats: strings never get in
            object.__setattr__(self, name, check_positive(name, getattr(self, name), hi=hi))
        check_range("static_friction", self.static_friction, 1.0, 1e3)
        object.__setattr__(self, "static_friction", float(self.static_friction))
        if self.event_tol >= self.max_step:
            raise ValueError(f"event_tol ({self.event_tol:g}) must be smaller than max_step "
                             f"({self.max_step:g})")


@dataclass
class BatchResult:
    """Outcome of many grasps (arrays, one entry per grasp).

    ``max_force`` is the largest resultant contact force over each grasp, normalised as
    ``f_R l / k_T``; ``max_force_free`` the same over the states other than a stuck tip (the
    "after breakaway" reading of the peak); ``y_end`` is the travel (in link lengths) when
    the grasp was decided; ``theta1, theta2`` (degrees) the deflections then.
    """

    outcome: np.ndarray
    first_contact: np.ndarray
    max_force: np.ndarray
    y_end: np.ndarray
    theta1: np.ndarray
    theta2: np.ndarray
    n_steps: np.ndarray
    max_force_free: np.ndarray | None = None
    history: list | None = None

    @property
    def success(self) -> np.ndarray:
        """True where the grasp succeeded."""
        return (self.outcome == O_ENVELOPING) | (self.outcome == O_LINK1_WRAP)

    def outcome_names(self) -> np.ndarray:
        """Outcome codes as names (see :data:`OUTCOMES`)."""
        return np.array(OUTCOMES, dtype=object)[self.outcome]


@dataclass
class History:
    """Equilibrium states along one grasp, one entry per recorded travel step.

    Lengths in link lengths ``l``, angles in degrees, forces normalised as ``f l / k_T``.
    ``contact`` is the contact point ``(x, y)``; ``center_y`` the object-centre height;
    ``event`` names what happened at that step (``'none'`` for an ordinary step).
    """

    y: np.ndarray
    theta1: np.ndarray
    theta2: np.ndarray
    case: np.ndarray
    contact: np.ndarray
    alpha: np.ndarray
    center_y: np.ndarray
    f_N: np.ndarray
    f_T: np.ndarray
    f_R: np.ndarray
    event: np.ndarray

    def __len__(self) -> int:
        return int(self.y.size)


@dataclass
class Grasp:
    """Result of :func:`simulate` for one object position."""

    finger: Finger
    r: float | Shape  #: the object: a circle's radius, or a shape
    x_c: float
    outcome: str
    first_contact: str
    max_force: float
    y_end: float
    theta1: float
    theta2: float
    history: History
    options: Options = field(default_factory=Options)
    max_force_free: float = float("nan")

    @property
    def success(self) -> bool:
        """True for an enveloping grasp (two-point contact or link-1 actuation)."""
        return self.outcome in SUCCESS_OUTCOMES

    @property
    def max_force_newtons(self) -> float | None:
        """Peak resultant contact force in newtons (needs ``Finger.k1`` and length in m)."""
        kt = self.finger.k_total
        return None if kt is None else self.max_force * kt / self.finger.length


# -- the engine -----------------------------------------------------------------------------

_AUX = ("u", "sigma", "psx", "psy", "ys", "alpha_s")
_MODE_STEP, _MODE_BRACKET, _MODE_FIRE = 0, 1, 2


#: Events that end the grasp outright, with the outcome they give.
_ENDS = {C.E_LIMIT: O_LIMIT, C.E_SLID_OFF: O_SLID_OFF, C.E_WRAP_OK: O_LINK1_WRAP}
#: Every other event and the :class:`_Engine` method that handles it. A new event: a code in
#: :class:`grasplib.codes.Event`, its test in the contact case that raises it, a line here.
_HANDLERS = {
    C.E_TWO_POINT: "_on_two_point",
    C.E_SLIP: "_on_slip",
    C.E_PULL: "_on_pull",
    C.E_TO_L2: "_on_to_link2",
    C.E_TO_J2: "_on_to_joint2",
    C.E_TO_TK: "_on_to_tip_slide",
    C.E_TO_L1: "_on_to_link1",
    C.E_LOCK: "_on_lock",
    C.E_SEPARATE: "_on_separate",
}


def set_compiled(on: bool) -> None:
    """Step circles with the compiled kernel (``True``, the default) or with the numpy engine
    alone (``False``: the same results to round-off, slower; a check of the kernel), for
    the rest of this process."""
    if not isinstance(on, bool):
        raise TypeError(f"on must be True or False, got {on!r}")
    _Engine.compiled = on


class _Engine:
    """Vectorised quasi-static travel of a batch of grasps (internal)."""

    h0 = 1e-3
    max_iter = 200_000
    max_events = 60
    max_stalls = 40
    # a long batch is fed through a working set of at most `width` grasps, topped up when
    # fewer than `refill * width` are running: memory stays bounded and numpy calls large
    width = 65_536
    refill = 0.5
    #: step the circle's cases with the compiled kernel (False: all in numpy, as a check)
    compiled = True

    def __init__(self, p: C.Params, opts: Options, record: bool):
        self.p, self.opts, self.record = p, opts, record
        self.max_turn = np.radians(opts.max_turn_deg)
        # the settings of grasplib.kernel.advance (see its cfg)
        self.kernel_cfg = np.array([self.max_iter // 4, self.max_turn, opts.max_travel,
                                    opts.static_friction, opts.eq5 == "derived",
                                    opts.limit == "face", self.max_stalls], dtype=float)
        n = p.xc.size
        self.n = n
        self.rows: list = []
        # the per-grasp state lives in four tables (rows: the named arrays below are views
        # of them), so that the compiled kernel (grasplib.kernel) steps the same memory
        self.S = np.zeros((14, n))
        self.N = np.zeros((7, n), dtype=np.int64)
        self.A = np.zeros((len(_AUX), n))
        self.W = np.full((4, n), np.nan)
        self._init_travel(n)
        self._init_brackets(n)
        self._init_forces(n)
        self._init_corners(n)

    def _init_travel(self, n):
        """Per grasp: case, mode, travel, step, state, counters and the outcome."""
        S, N = self.S, self.N
        self.case, self.mode, self.outcome, self.steps, self.stalls = N[0], N[1], N[2], N[3], N[4]
        self.y, self.h = S[0], S[1]
        self.h[:] = self.h0
        self.aux = dict(zip(_AUX, self.A, strict=True))
        self.q1, self.q2, self.alpha = S[2], S[3], S[4]
        self.q1[:] = self.p.phi1
        self.q2[:] = self.p.phi1 + self.p.phi2
        self.alpha[:] = np.nan  # contact angle on the object (NaN: none yet)
        # rate of change of the joint angles over the last accepted step (d q1/dy, d gamma/dy),
        # the secant predictor of the next step (NaN at the start of a stretch)
        self.rate = S[5:7]
        self.rate[:] = np.nan
        self.first = np.zeros(n, dtype=np.int8)
        self.events = np.zeros(n, dtype=np.int64)

    def _init_brackets(self, n):
        """Event location: the bracket ``[y, yb]``, the event clearance (Eval.margin) at both
        ends as weighted by the Illinois rule, which end moved last (-1 y, +1 yb), and whether
        the next trial is a bisection (1: the last secant step did not halve the bracket)."""
        self.yb, self.ga, self.gb = self.S[7], self.S[8], self.S[9]
        self.ga[:] = np.nan
        self.gb[:] = np.nan
        self.side, self.bisect = self.N[5], self.N[6]

    def _init_forces(self, n):
        """Peak forces (whole grasp, and leaving out the stuck tip), the last force, and the
        last two accepted (travel, force) of the current smooth stretch (see _peak)."""
        self.fmax, self.fmax_free, self.f_last, self.fn_last = self.S[10:14]
        self.win_y, self.win_f = self.W[0:2].T, self.W[2:4].T

    def _init_corners(self, n):
        """Travel of the last hand-over between link 2 and the tip, of the first event of a
        cluster and how many it had, of the last attempt to resolve a back-and-forth by
        sticking (see _corner), and the last stuck tip that met link 2 (travel, link angles)."""
        self.y_handover = np.full(n, -np.inf)
        self.y_cluster = np.full(n, -np.inf)
        self.n_cluster = np.zeros(n, dtype=np.int64)
        self.y_corner = np.full(n, -np.inf)
        self.y_corner_first = np.full(n, -np.inf)
        self.n_corner = np.zeros(n, dtype=np.int64)
        self.y_touch = np.full(n, -np.inf)
        self.q_touch = np.zeros((2, n))

    # -- bookkeeping -----------------------------------------------------------------------
    def _aux(self, idx):
        """Per-grasp case data of grasps ``idx``, with the last equilibrium (link angles and
        normal force) that a case may start its iteration from."""
        out = {k: v[idx] for k, v in self.aux.items()}
        out["q1"], out["q2"], out["fn"] = self.q1[idx], self.q2[idx], self.fn_last[idx]
        return out

    def _z(self, idx, q1, q2, alpha, fn):
        """Sliding-tip state rows ``(theta1, theta2, alpha, f_N)`` of grasps ``idx``."""
        p = self.p
        return np.stack([q1 - p.phi1[idx], wrap_angle(q2 - q1) - p.phi2[idx], alpha, fn], axis=1)

    def _finish(self, idx, code):
        self.outcome[idx] = code

    def _log(self, idx, y, case, ev, event_codes):
        """Record states (only when a history was asked for)."""
        if not self.record or idx.size == 0:
            return
        self.rows.append(_Row(idx.copy(), y.copy(), ev.q1.copy(), ev.q2.copy(),
                              np.asarray(case), ev.px.copy(), ev.py.copy(), ev.alpha.copy(),
                              ev.fN.copy(), ev.fT.copy(), ev.fR.copy(),
                              np.asarray(event_codes)))

    def _accept(self, idx, y, ev, mask):
        sel = idx[mask]
        self.y[sel] = y[mask]
        self.aux["u"][sel] = ev.u[mask]
        self.aux["sigma"][sel] = ev.branch[mask]
        self.q1[sel], self.q2[sel] = ev.q1[mask], ev.q2[mask]
        self.alpha[sel], self.f_last[sel] = ev.alpha[mask], ev.fR[mask]
        self.fn_last[sel] = ev.fN[mask]
        self.ga[sel] = ev.margin[mask]
        self._record_force(sel, ev.fR[mask])
        self._peak(sel, y[mask], ev.fR[mask])
        self.steps[sel] += 1
        if self.record:
            self._log(sel, y[mask], self.case[sel], _take_eval(ev, mask), 0)
        over = sel[self.y[sel] > self.opts.max_travel]
        self._finish(over, O_MAX_TRAVEL)

    def _record_force(self, sel, f):
        """Raise the peak forces of grasps ``sel`` to ``f`` (the case is the current one)."""
        self.fmax[sel] = np.maximum(self.fmax[sel], f)
        free = self.case[sel] != C.TS
        self.fmax_free[sel[free]] = np.maximum(self.fmax_free[sel[free]], f[free])

    def _peak(self, sel, y2, f2):
        """Peak force between accepted steps: a parabola through the last three states.

        Where the force rose and then fell, its maximum lies between steps; the vertex of the
        interpolating parabola gives it to third order in the step, so the reported peak does
        not depend on where the steps happen to fall.
        """
        (y0, y1), (f0, f1) = self.win_y[sel].T, self.win_f[sel].T
        with np.errstate(invalid="ignore", divide="ignore"):
            d1 = (f1 - f0) / (y1 - y0)
            a = ((f2 - f1) / (y2 - y1) - d1) / (y2 - y0)
            top = (f1 >= f0) & (f1 >= f2) & (a < 0.0)
            ys = np.clip(0.5 * (y0 + y1) - d1 / (2.0 * a), y0, y2)
            fs = f0 + d1 * (ys - y0) + a * (ys - y0) * (ys - y1)
        fs = np.minimum(fs, f1 + np.abs(f1 - f0) + np.abs(f2 - f1))
        top &= np.isfinite(fs)
        self._record_force(sel[top], fs[top])
        self.win_y[sel] = np.stack([y1, y2], axis=1)
        self.win_f[sel] = np.stack([f1, f2], axis=1)

    def _new_stretch(self, idx):
        """A discontinuity or a case change: the force is not one smooth curve across it."""
        self.win_y[idx] = np.nan
        self.win_f[idx] = np.nan
        self.rate[:, idx] = np.nan

    # -- starting a contact ------------------------------------------------------------------
    def start_contact(self, idx, kind, y_at, after_separation=False):
        """Begin the contact found by :func:`first_contact` at travel ``y_at``."""
        p = self.p
        self.y[idx] = y_at
        self._new_stretch(idx)
        self.mode[idx] = _MODE_STEP
        self.h[idx] = self.h0
        none = idx[kind == K_NONE]
        self._finish(none, O_ESCAPED if after_separation else O_NO_CONTACT)
        self._finish(idx[kind == K_OUTSIDE], O_OUTSIDE)
        tip = idx[kind == K_TIP]
        if tip.size:
            q1, q2 = p.phi1[tip], p.phi1[tip] + p.phi2[tip]
            _, _, tx, ty = forward_kinematics(q1, q2, p.l[tip])
            self._stick(tip, tx, ty)
            # a straight finger bends at joint 2 the way the contact normal turns link 2
            alpha = C.normal_of(p.shape.take(tip), self.aux["alpha_s"][tip])
            j2x, j2y = p.l[tip] * np.cos(q1), p.l[tip] * np.sin(q1)
            tau2 = (tx - j2x) * -np.cos(alpha) - (ty - j2y) * np.sin(alpha)
            p.elbow[tip] = np.where((p.phi2[tip] == 0.0) & (tau2 < 0.0), -1.0, 1.0)
        link2 = idx[kind == K_LINK2]
        if link2.size:
            q1, q2 = p.phi1[link2], p.phi1[link2] + p.phi2[link2]
            cy = p.y0[link2] - self.y[link2]
            cx = p.xc[link2]
            if not p.circle:  # the contact point, where the circle has its centre's foot
                sh = p.shape.take(link2)
                cx, cy = sh.point(sh.param_of_normal(q2), cx, cy)
            s_rest = ((cx - p.l[link2] * np.cos(q1)) * np.cos(q2)
                      + (cy - p.l[link2] * np.sin(q1)) * np.sin(q2))
            self._enter_link2(link2, q1, s_rest)
        j2 = idx[kind == K_JOINT2]
        if j2.size:
            self._enter_joint2(j2, p.phi1[j2])
        link1 = idx[kind == K_LINK1]
        if link1.size:
            self._enter_link1(link1)

    def _enter_joint2(self, idx, q1_now):
        cy = self.p.y0[idx] - self.y[idx]
        self.case[idx] = C.J2
        self.aux["sigma"][idx] = C.elbow_branch(q1_now, self.p.xc[idx], cy)

    def _enter_link2(self, idx, q1_now, s):
        cy = self.p.y0[idx] - self.y[idx]
        self.case[idx] = C.L2
        self.aux["u"][idx] = s
        self.aux["sigma"][idx] = C.elbow_branch(q1_now, self.p.xc[idx], cy)

    def _enter_link1(self, idx):
        """Link-1 contact begins: apply the joint-2 actuation rule."""
        p, opts = self.p.take(idx), self.opts
        y = self.y[idx]
        ev = C.evaluate(C.L1, p, y, self._aux(idx), opts)
        self._record_force(idx, np.where(ev.ok, ev.fR, 0.0))
        self._log(idx, y, C.L1, ev, C.E_TO_L1)
        cy = p.y0 - y
        if opts.link1 == "always":
            passed = np.ones(idx.size, dtype=bool)
        else:
            point = "contact" if opts.link1 == "contact_point" else "tip"
            passed = C.wrap_test(ev.q1, p.xc, cy, p.shape, p.l, point)
        self._finish(idx[passed], O_LINK1_WRAP)
        rest = idx[~passed]
        if opts.link1 == "repeat":
            self.case[rest] = C.L1
        else:
            self._finish(rest, O_WRAP_FAILED)

    # -- events ----------------------------------------------------------------------------
    def fire(self, idx, y, ev):
        """Apply the events ``ev.event`` found at travel ``y`` (state ``ev``).

        The state at the event becomes the current one; then each event goes to its handler
        in :attr:`_HANDLERS` (events that end the grasp outright are in :data:`_ENDS`).
        """
        self._arrive(idx, y, ev)
        code = self._classify(idx, y, ev)
        case = self.case[idx]
        cy = self.p.y0[idx] - y
        for event, outcome in _ENDS.items():
            self._finish(idx[code == event], outcome)
        for event, name in _HANDLERS.items():
            m = code == event
            if m.any():
                getattr(self, name)(idx[m], y[m], _take_eval(ev, m), case[m], cy[m])

    def _arrive(self, idx, y, ev):
        """Take the state at an event as the current one (a new smooth stretch starts)."""
        self.y[idx] = y
        self.q1[idx], self.q2[idx] = ev.q1, ev.q2
        self.alpha[idx], self.f_last[idx] = ev.alpha, np.where(ev.ok, ev.fR, 0.0)
        self.fn_last[idx] = ev.fN
        # a stuck tip found outside its friction cone (slip, pull) is not a state the finger
        # takes: its force is not counted (the last admissible stuck state was)
        counted = ev.ok & (ev.event != C.E_SLIP) & (ev.event != C.E_PULL)
        self._record_force(idx, np.where(counted, ev.fR, 0.0))
        self._restart(idx, y)

    def _classify(self, idx, y, ev):
        """The events as they are handled: a separation through infinity is the friction
        lock; a link-2/tip hand-over straight back is a corner (handled here, no event)."""
        p = self.p
        # a link-2 normal force that changes sign through infinity, not through zero, is the
        # friction lock (both levers of the contact force vanish): the robot stalls
        lock = ((ev.event == C.E_SEPARATE) & (self.case[idx] == C.L2)
                & (np.abs(ev.fN) * p.l[idx] > p.k2[idx]) & (self.opts.lock == "stall"))
        ev.event = np.where(lock, C.E_LOCK, ev.event).astype(ev.event.dtype)
        self._log(idx, y, self.case[idx], ev, ev.event)
        code = ev.event
        case = self.case[idx]
        touch = (code == C.E_TO_L2) & (case == C.TS)
        self.y_touch[idx[touch]] = y[touch]
        self.q_touch[:, idx[touch]] = ev.q1[touch], ev.q2[touch]
        handover = ((code == C.E_TO_L2) & (case == C.TK)) | ((code == C.E_TO_TK) & (case == C.L2))
        back = handover & (y - self.y_handover[idx] < 1e-6 * p.l[idx])
        self.y_handover[idx[handover]] = y[handover]
        if back.any():
            self._corner(idx[back], y[back], ev.q1[back], ev.q2[back])
            code = np.where(back, C.E_NONE, code)
        return code

    # -- event handlers (see _HANDLERS): grasps idx, travel y, their states ev, cases, centre
    # heights cy -------------------------------------------------------------------------------
    def _on_two_point(self, idx, y, ev, case, cy):
        self._two_point(idx, ev.q1, ev.q2, ev.px, ev.py, cy, on_link2=case == C.L2)

    def _on_slip(self, idx, y, ev, case, cy):
        """The stuck tip breaks away: slide, from the stuck state or after the snap."""
        sigma = np.where(ev.fT >= 0.0, 1.0, -1.0)
        z = self._z(idx, ev.q1, ev.q2, ev.alpha, ev.fN)
        if self.opts.breakaway == "snap":
            z_new, ok = C.solve_tip_slide_from_rest(self.p.take(idx), y, ev.alpha, sigma,
                                                    self.opts.eq5)
            z = np.where(ok[:, None], z_new, z)
        self._to_tip_slide(idx, z, sigma)

    def _on_pull(self, idx, y, ev, case, cy):
        self._pull(idx, y, ev)

    def _on_to_link2(self, idx, y, ev, case, cy):
        """The contact moves onto link 2 (from the tip, or from the joint-2 vertex)."""
        p = self.p
        j2 = case == C.J2
        if j2.any():
            # off the vertex onto the outer side of link 2: the object is outside the finger
            sel = idx[j2]
            dx = p.xc[sel] - p.l[sel] * np.cos(ev.q1[j2])
            dy = cy[j2] - p.l[sel] * np.sin(ev.q1[j2])
            outer = -dx * np.sin(ev.q2[j2]) + dy * np.cos(ev.q2[j2]) <= 0.0
            self._finish(sel[outer], O_OUTSIDE)
        live = self.outcome[idx] == O_RUNNING
        s0 = np.where(np.isin(case, (C.TS, C.TK)), p.l[idx], 0.0)
        self._enter_link2(idx[live], ev.q1[live], s0[live])

    def _on_to_joint2(self, idx, y, ev, case, cy):
        self._enter_joint2(idx, ev.q1)

    def _on_to_tip_slide(self, idx, y, ev, case, cy):
        at = C.line_contact_param(self.p.shape.take(idx), ev.q2)  # link 2 tangent at the tip
        z = self._z(idx, ev.q1, ev.q2, at, ev.fN)
        self._to_tip_slide(idx, z, np.ones(idx.size))

    def _on_to_link1(self, idx, y, ev, case, cy):
        p = self.p
        outer = -p.xc[idx] * np.sin(ev.q1) + cy * np.cos(ev.q1) <= 0.0
        self._finish(idx[outer], O_OUTSIDE)
        if (~outer).any():
            self._enter_link1(idx[~outer])

    def _on_lock(self, idx, y, ev, case, cy):
        self._finish(idx, O_LOCKED)
        self.fmax[idx] = np.nan
        self.fmax_free[idx] = np.nan

    def _on_separate(self, idx, y, ev, case, cy):
        self._separate(idx, y)

    def _count_event(self, idx):
        """Count an event; events that follow each other without travel form a cluster."""
        self.events[idx] += 1
        new = self.y[idx] - self.y_cluster[idx] > 1e-6 * self.p.l[idx]
        self.y_cluster[idx[new]] = self.y[idx[new]]
        self.n_cluster[idx[new]] = 0
        self.n_cluster[idx] += 1

    def _corner(self, idx, y, q1, q2):
        """The contact went from link 2 to the tip and straight back (or the reverse).

        At the tip with link 2 tangent neither sliding state continues: on link 2 the contact
        would leave the link, at the sliding tip link 2 would cut into the object. The one
        state left is a tip that sticks to the object where it is; if that too fails at the
        same place (it needs more friction than the cone allows), or the corner comes back a
        third time within 0.001 l of travel, the finger is jammed against the object and the
        robot stalls (outcome ``jammed``).
        """
        p = self.p
        # a corner reached from a stuck tip that met link 2 is that stuck state (the snaps
        # in between moved the finger away from it)
        touched = y - self.y_touch[idx] < 1e-4 * p.l[idx]
        q1 = np.where(touched, self.q_touch[0, idx], q1)
        q2 = np.where(touched, self.q_touch[1, idx], q2)
        # the same corner again at once, or a third time within a short travel: jammed
        near = y - self.y_corner_first[idx] < 1e-3 * p.l[idx]
        self.n_corner[idx] = np.where(near, self.n_corner[idx] + 1, 1)
        self.y_corner_first[idx] = np.where(near, self.y_corner_first[idx], y)
        again = (y - self.y_corner[idx] < 1e-4 * p.l[idx]) | (self.n_corner[idx] >= 3)
        self._finish(idx[again], O_JAMMED)
        st = idx[~again]
        if st.size:
            _, _, tx, ty = forward_kinematics(q1[~again], q2[~again], p.l[st])
            self.y_corner[st] = y[~again]
            self._stick(st, tx, ty)

    def _stick(self, idx, tx, ty):
        """The tip at ``(tx, ty)`` sticks to the material point of the object it touches now."""
        p = self.p
        self.case[idx] = C.TS
        self.aux["psx"][idx], self.aux["psy"][idx] = tx, ty
        self.aux["ys"][idx] = self.y[idx]
        self.aux["alpha_s"][idx] = C.boundary_param(p.shape.take(idx), tx, ty, p.xc[idx],
                                                    p.y0[idx] - self.y[idx])

    def _two_point(self, idx, q1, q2, px, py, cy, on_link2, alpha1=None):
        """Two-point contact ends the travel: enveloping or not (``Options.enclosure``).

        ``(px, py)`` is the contact on the second link, used by ``enclosure='contact'`` where
        ``on_link2``; the default test uses the tip of link 2. ``alpha1`` is the contact angle
        of the first contact on the object (default ``q1``: link 1 tangent to it).
        """
        _, _, tx, ty = forward_kinematics(q1, q2, self.p.l[idx])
        if self.opts.enclosure == "contact":
            tx, ty = np.where(on_link2, px, tx), np.where(on_link2, py, ty)
        if self.opts.enclosure == "none":
            ok = np.ones(idx.size, dtype=bool)
        else:
            ok = C.encloses(q1 if alpha1 is None else alpha1, tx, ty, self.p.xc[idx], cy,
                            self.p.shape.take(idx))
        self._finish(idx[ok], O_ENVELOPING)
        self._finish(idx[~ok], O_NOT_ENVELOPING)

    def _to_tip_slide(self, idx, z, sigma):
        """Sliding tip from state rows ``z = (theta1, theta2, alpha, f_N)`` (after a snap,
        those of the new equilibrium: the start of the continuation)."""
        p = self.p
        self.case[idx] = C.TK
        self.aux["u"][idx] = z[:, 2]
        self.aux["sigma"][idx] = sigma
        self.q1[idx] = p.phi1[idx] + z[:, 0]
        self.q2[idx] = self.q1[idx] + p.phi2[idx] + z[:, 1]
        self.alpha[idx], self.fn_last[idx] = z[:, 2], z[:, 3]

    def _pull(self, idx, y, stuck):
        """A stuck tip would need a pulling force: find a sliding contact, else separate."""
        p = self.p.take(idx)
        found = np.zeros(idx.size, dtype=bool)
        z = self._z(idx, stuck.q1, stuck.q2, stuck.alpha, np.abs(stuck.fN))
        sig = np.ones(idx.size)
        for sigma in (1.0, -1.0):
            s = np.full(idx.size, sigma)
            z_rest, ok_rest = C.solve_tip_slide_from_rest(p, y, stuck.alpha, s, self.opts.eq5)
            z_cur, ok_cur = C.solve_tip_slide(p, y, z, s, self.opts.eq5)
            q1 = p.phi1 + z_cur[:, 0]
            ok_cur &= C.tip_slide_valid(p, z_cur[:, 2], q1, q1 + p.phi2 + z_cur[:, 1],
                                        z_cur[:, 3])
            for ok, zz in ((ok_rest, z_rest), (ok_cur, z_cur)):
                take = ok & ~found
                z[take], sig[take] = zz[take], sigma
                found |= take
        self._to_tip_slide(idx[found], z[found], sig[found])
        if (~found).any():
            self._separate(idx[~found], y[~found])

    def _separate(self, idx, y):
        """The contact force vanished: the finger springs back to rest; look for a new contact."""
        p = self.p.take(idx)
        cy = p.y0 - y
        q1, q2 = p.phi1, p.phi1 + p.phi2
        j2x, j2y = p.l * np.cos(q1), p.l * np.sin(q1)
        if p.circle:
            overlap = (_seg_dist(p.xc, cy, 0 * j2x, 0 * j2y, j2x, j2y) < p.r - 1e-9 * p.l) | (
                _seg_dist(p.xc, cy, j2x, j2y, j2x + p.l * np.cos(q2), j2y + p.l * np.sin(q2))
                < p.r - 1e-9 * p.l
            )
        else:
            overlap = ((C.link1_gap(q1, p.xc, cy, p.shape, p.l) < -1e-9 * p.l)
                       | C.link2_penetrates(q1, q2, p.xc, cy, p.shape, p.l)
                       | (p.shape.distance(j2x, j2y, p.xc, cy) < -1e-9 * p.l))
        self._finish(idx[overlap], O_OUTSIDE)
        rest = idx[~overlap]
        if rest.size:
            pr = self.p.take(rest)
            ynew, kind = first_contact(pr.phi1, pr.phi2, pr.shape, pr.xc, pr.l,
                                       below=pr.y0 - y[~overlap])
            y_at = np.where(np.isfinite(ynew), pr.y0 - ynew, y[~overlap])
            self.q1[rest], self.q2[rest] = pr.phi1, pr.phi1 + pr.phi2
            self.alpha[rest] = np.nan
            self.start_contact(rest, kind, y_at, after_separation=True)

    def branch_end(self, idx):
        """Continuation cannot proceed past ``y``: the equilibrium branch ends (a fold).

        A branch that ends with the object touching link 1 is a two-point contact; a
        link-2 contact snaps along its tangency constraint (:meth:`_snap_link2`); a finger
        already flat is at the deflection limit; anything else is a solver failure.
        """
        cases = self.case[idx]  # (a copy) grouped as they are now: a snap changes the case
        for case in np.unique(cases):
            sel = idx[cases == case]
            p = self.p.take(sel)
            y = self.y[sel]
            ev = C.evaluate(int(case), p, y, self._aux(sel), self.opts)
            gap = C.link1_gap(ev.q1, p.xc, p.y0 - y, p.shape, p.l)
            touching = ev.ok & (gap < 1e-4 * p.l) & (case != C.L1)
            if touching.any():
                ev.event[:] = C.E_TWO_POINT
                self.fire(sel[touching], y[touching], _take_eval(ev, touching))
            rest = ~touching
            flat = rest & (self.q1[sel] <= 1e-12)
            self._finish(sel[flat], O_LIMIT)
            rest &= ~flat
            if case == C.TS:
                # the stuck tip tried at a corner (see _corner) has no state either: jammed
                corner = rest & (y - self.y_corner[sel] < 1e-6 * p.l)
                self._finish(sel[corner], O_JAMMED)
                rest &= ~corner
            snap = {C.L2: self._snap_link2, C.TK: self._snap_tip}.get(int(case))
            if snap is not None and rest.any():
                self._log(sel[rest], y[rest], case, _take_eval(ev, rest), C.E_FOLD)
                snap(sel[rest], ev.q1[rest])
            else:
                self._finish(sel[rest], O_SOLVER_FAILURE)

    def _restart(self, idx, y):
        """Grasps ``idx`` go on stepping from a new state (an event, a snap) at travel ``y``:
        a new smooth stretch, counted as an event."""
        self.y[idx] = y
        self.mode[idx] = _MODE_STEP
        self.h[idx] = self.h0
        self._count_event(idx)
        self._new_stretch(idx)

    def _snap_tip(self, idx, _q1=None):
        """Follow a sliding tip past a fold of its branch (:meth:`_scan_tip_slip`) and go on
        from where the slip ends."""
        p = self.p.take(idx)
        y = self.y[idx] + 10 * self.opts.event_tol * p.l
        sig = self.aux["sigma"][idx]
        kind, qf, q2f, af, ff = self._scan_tip_slip(p, y, self.alpha[idx], sig)
        cy = p.y0 - y
        self._restart(idx, y)
        self._finish(idx[kind < 0], O_SOLVER_FAILURE)
        self._finish(idx[kind == 3], O_SLID_OFF)
        self._finish(idx[kind == 4], O_LIMIT)
        eq = kind == 0
        if eq.any():
            self._to_tip_slide(idx[eq], self._z(idx[eq], qf[eq], q2f[eq], af[eq], ff[eq]),
                               sig[eq])
        two = kind == 1
        if two.any():
            tx, ty = forward_kinematics(qf[two], q2f[two], p.l[two])[2:]
            self._two_point(idx[two], qf[two], q2f[two], tx, ty, cy[two],
                            on_link2=np.zeros(two.sum(), dtype=bool))
        to2 = kind == 2
        if to2.any():
            self.q1[idx[to2]], self.q2[idx[to2]] = qf[to2], q2f[to2]
            self._enter_link2(idx[to2], qf[to2], p.l[to2])
        lost = kind == 5
        if lost.any():
            self._separate(idx[lost], y[lost])

    def _scan_tip_slip(self, p, y, a0, sig, span=0.5 * np.pi, n=720):
        """Slip of a sliding tip along the fixed object, from contact angle ``a0`` in its
        sliding direction ``sig``, sampled at ``n`` angles over ``span`` radians.

        Returns ``(kind, q1, q2, alpha, f_N)`` at the first of: 0 a new sliding equilibrium,
        1 link 1 touching the object (two-point contact), 2 link 2 tangent at the tip (link-2
        contact), 3 the tip sliding off, 4 the deflection limit, 5 the object out of the
        finger's reach (contact lost); kind -1 (a solver failure) where none occurs.
        """
        m = a0.size
        res0 = C.tip_slide_state(p, y, a0, sig, self.opts.eq5).res
        a = a0[:, None] + sig[:, None] * np.linspace(0.0, span, n + 1)[None, 1:]
        pg = p.take(np.repeat(np.arange(m), n))
        st = C.tip_slide_state(pg, np.repeat(y, n), a.ravel(), np.repeat(sig, n), self.opts.eq5)
        q1, q2, th1, th2, rho, a1, a2, res = (v.reshape(m, n) for v in st[2:])
        k1, k2, l = p.k1[:, None], p.k2[:, None], p.l[:, None]
        with np.errstate(invalid="ignore", divide="ignore"):
            fn = -(k1 * th1 * rho * a1 + k2 * th2 * l * a2) / ((rho * a1) ** 2 + (l * a2) ** 2)
        column = p.shape.take(np.s_[:, None])
        rel = wrap_angle(q2 - C.normal_of(column, a))
        cy = (p.y0 - y)[:, None]
        kind, first = _first_hit([
            (np.sign(res) == -np.sign(res0)[:, None]) & (fn > 0.0),   # a new equilibrium
            C.link1_penetrates(q1, p.xc[:, None], cy, column, l),  # two-point contact
            np.sin(rel) < 0.0,                                   # link 2 tangent at the tip
            np.cos(rel) < 0.0,                                   # slid off the tip
            C.at_limit(q1, q2, l, self.opts.limit),              # the deflection limit
            np.isnan(res),                                       # the object out of reach
        ])
        rows = np.arange(m)
        return kind, q1[rows, first], q2[rows, first], a[rows, first], fn[rows, first]

    def _snap_link2(self, idx, q0):
        """Follow the unbalanced link-1 torque past a fold of the link-2 branch
        (:meth:`_scan_link2_turn`) and go on from where the turn ends."""
        p = self.p.take(idx)
        y = self.y[idx] + 10 * self.opts.event_tol * p.l
        kind, qf, sf, q2f = self._scan_link2_turn(p, y, q0, self.q2[idx])
        cy = p.y0 - y
        self._restart(idx, y)
        self.q1[idx], self.q2[idx] = qf, q2f
        self.alpha[idx] = C.line_contact_param(p.shape, q2f)
        self._finish(idx[kind < 0], O_SOLVER_FAILURE)
        self._finish(idx[kind == 5], O_LIMIT)
        wedge = kind == 2
        if wedge.any():
            # the object sits in the crook: on joint 2 and on link 2; enclosure from there
            j2x, j2y = p.l[wedge] * np.cos(qf[wedge]), p.l[wedge] * np.sin(qf[wedge])
            self._two_point(idx[wedge], qf[wedge], q2f[wedge], j2x, j2y, cy[wedge],
                            on_link2=np.zeros(wedge.sum(), dtype=bool),
                            alpha1=C.normal_at(p.shape.take(wedge), j2x, j2y, p.xc[wedge],
                                               cy[wedge]))
        eq = kind == 0
        self._enter_link2(idx[eq], qf[eq], sf[eq])
        two = kind == 1
        if two.any():
            j2x, j2y = p.l[two] * np.cos(qf[two]), p.l[two] * np.sin(qf[two])
            self._two_point(idx[two], qf[two], q2f[two], j2x + sf[two] * np.cos(q2f[two]),
                            j2y + sf[two] * np.sin(q2f[two]), cy[two], on_link2=True)
        j2 = kind == 3
        self._enter_joint2(idx[j2], qf[j2])
        tk = kind == 4
        if tk.any():
            pt = p.take(tk)
            fn = C.link2_normal_force(pt, qf[tk], q2f[tk], sf[tk])
            at = C.line_contact_param(pt.shape, q2f[tk])
            self._to_tip_slide(idx[tk], self._z(idx[tk], qf[tk], q2f[tk], at, fn),
                               np.ones(tk.sum()))

    def _scan_link2_turn(self, p, y, q0, q2_now, span=0.5 * np.pi, n=900):
        """Turn of link 1 from ``q0`` in the direction of its net torque, link 2 kept tangent
        to the fixed object, sampled at ``n`` angles over ``span`` radians.

        Returns ``(kind, q1, s, q2)`` at the first of: 0 a new equilibrium, 1 link 1 meeting
        the object (two-point contact), 2 joint 2 meeting it with link 2 still on it (the
        wedge; ``q2`` is then the last link-2 angle before, ``q2_now`` if none), 3 the contact
        reaching joint 2, 4 the contact reaching the tip, 5 the deflection limit; kind -1 (a
        solver failure) where none occurs.
        """
        r0, rp, rm = (C.link2_at_angle(p, y, q0 + d)[2] for d in (0.0, 1e-4, -1e-4))
        # at a fold the residual has an extremum in q1 that just left zero: the net torque has
        # the sign of its curvature there, whatever the round-off sign of r0
        fold = (rp - r0) * (rm - r0) > 0.0
        sgn = np.where(fold, np.sign(rp + rm - 2.0 * r0), np.sign(r0))
        m = q0.size
        q = q0[:, None] - sgn[:, None] * np.linspace(0.0, span, n + 1)[None, 1:]
        pg = p.take(np.repeat(np.arange(m), n))
        s, q2, res = (a.reshape(m, n) for a in C.link2_at_angle(pg, np.repeat(y, n), q.ravel()))
        cy = (p.y0 - y)[:, None]
        gap = C.link1_gap(q, p.xc[:, None], cy, p.shape.take(np.s_[:, None]), p.l[:, None])
        kind, first = _first_hit([
            np.sign(res) == -sgn[:, None],           # a new equilibrium
            gap <= 0.0,                               # link 1 meets the object
            np.isnan(s),                              # joint 2 meets it, link 2 still on it
            s <= 0.0,                                 # the contact reaches joint 2
            s >= p.l[:, None],                        # the contact reaches the tip
            C.at_limit(q, q2, p.l[:, None], self.opts.limit),  # the deflection limit
        ])
        rows = np.arange(m)
        qf, sf, q2f = q[rows, first], s[rows, first], q2[rows, first]
        back = np.maximum(first - 1, 0)
        q2f = np.where(kind == 2, np.where(first > 0, q2[rows, back], q2_now), q2f)
        return kind, qf, sf, q2f

    # -- the loop --------------------------------------------------------------------------
    def run(self):
        p = self.p
        y0, kind = first_contact(p.phi1, p.phi2, p.shape, p.xc, p.l)
        p.y0 = np.where(np.isfinite(y0), y0, 0.0)
        self.first[:] = kind
        tol = self.opts.event_tol * p.l
        hmax = self.opts.max_step * p.l
        # the circle's cases are stepped by the compiled kernel, the rest here (histories are
        # recorded here only)
        compiled = self.compiled and p.circle and not self.record
        started = 0  # grasps 0 .. started - 1 have begun
        for _ in range(self.max_iter):
            act = np.nonzero(self.outcome[:started] == O_RUNNING)[0]
            # top up (again, if the new grasps end at once: no contact, outside the finger)
            while started < self.n and act.size < self.refill * self.width:
                new = np.arange(started, min(self.n, started + self.width - act.size))
                started += new.size
                self.start_contact(new, kind[new], np.zeros(new.size))
                act = np.nonzero(self.outcome[:started] == O_RUNNING)[0]
            if act.size == 0:
                break
            if compiled:
                fast = np.isin(self.case[act], K.COMPILED_CASES)
                if fast.any():
                    self._iterate_compiled(act[fast], tol, hmax)
                act = act[~fast]
            for case in np.unique(self.case[act]):
                idx = act[self.case[act] == case]
                idx = idx[self.outcome[idx] == O_RUNNING]
                if idx.size:
                    self._iterate(int(case), idx, tol[idx], hmax[idx])
        else:
            self._finish(np.nonzero(self.outcome == O_RUNNING)[0], O_SOLVER_FAILURE)

    def _iterate_compiled(self, idx, tol, hmax):
        """Step grasps ``idx`` (circle, compiled cases) with :func:`grasplib.kernel.advance`
        until each has an event or a branch end, then handle those as :meth:`_iterate`
        does."""
        p = self.p
        # (y0 and elbow are set as grasps start: the table is taken now)
        table = np.stack([p.phi1, p.phi2, p.k1, p.k2, p.mu, p.r, p.xc, p.l, p.y0, p.elbow])
        out = np.empty((len(K.EVAL_FIELDS) + 1, idx.size))  # the fields, then the travel
        status = K.advance(idx, table, self.S, self.N, self.A, self.W, tol, hmax,
                           self.kernel_cfg, out)
        fire = status == K.STATUS_FIRE
        if fire.any():
            cols = dict(zip(K.EVAL_FIELDS, out[:-1, fire], strict=True))
            cols["ok"] = cols["ok"] != 0.0
            cols["event"] = cols["event"].astype(np.int8)
            self.fire(idx[fire], out[-1, fire], C.Eval(**cols))
        dead = status == K.STATUS_DEAD
        if dead.any():
            self.branch_end(idx[dead])
        self._watchdog(idx)

    def _bracket_trial(self, idx, y, tol):
        """Next trial travel inside the event brackets ``[y, yb]`` of grasps ``idx``.

        Regula falsi on the event clearance with the Illinois weighting where both ends
        carry a clearance of opposite sign, kept at least ``tol / 2`` inside the bracket;
        bisection where an end has none (no equilibrium there: a fold) or the last secant
        step did not halve the bracket.
        """
        yb, ga, gb = self.yb[idx], self.ga[idx], self.gb[idx]
        w = yb - y
        mid = y + 0.5 * w
        with np.errstate(invalid="ignore", divide="ignore"):
            t = ga / (ga - gb)
        secant = (ga > 0.0) & (gb < 0.0) & np.isfinite(t) & (self.bisect[idx] == 0)
        edge = np.minimum(0.5 * tol, 0.25 * w)
        ys = np.clip(y + t * w, y + edge, yb - edge)
        return np.where(secant, ys, mid), secant

    def _iterate(self, case, idx, tol, hmax):
        """One trial per grasp ``idx`` (all in contact case ``case``): a step, a bracket trial
        or the event itself; then each grasp moves on (see the module docstring)."""
        mode, y = self.mode[idx], self.y[idx]
        width = self.yb[idx] - y
        ymid, secant = self._bracket_trial(idx, y, tol)
        ytry = np.where(mode == _MODE_STEP, y + self.h[idx],
                        np.where(mode == _MODE_BRACKET, ymid, self.yb[idx]))
        ev = C.evaluate(case, self.p.take(idx), ytry, self._aux(idx), self.opts)
        ok, turn, rate = self._continues(idx, y, ytry, ev, mode == _MODE_STEP)
        trig = ev.event != C.E_NONE
        good = ok & ~trig
        fold = self._advance(idx, mode, y, ytry, ev, good, turn, rate, hmax)
        self._narrow(idx, mode, ytry, ev, ok, trig, good, secant, width, tol)
        fire = (mode == _MODE_FIRE) & ok & trig
        if fire.any():
            self.fire(idx[fire], ytry[fire], _take_eval(ev, fire))
        dead = ((mode == _MODE_FIRE) & ~ok) | fold
        if dead.any():
            self.branch_end(idx[dead])
        self._watchdog(idx)

    def _continues(self, idx, y, ytry, ev, stepping):
        """Which solves continue the last equilibrium of grasps ``idx``; their largest turn
        (radians) and joint-angle rates ``(d q1/dy, d gamma/dy)``.

        A solve is not the continuation if a link angle or the contact point on the object
        moved by more than the guard ``max_turn``; nor, for a step, if it bends away from the
        secant prediction (the last step's rates) by more than half its own size: near a fold
        such a step crosses onto the far (unstable) half of the branch.
        """
        d1 = wrap_angle(ev.q1 - self.q1[idx])
        turn = np.maximum(np.abs(d1), np.abs(wrap_angle(ev.q2 - self.q2[idx])))
        d_alpha = np.abs(wrap_angle(ev.alpha - self.alpha[idx]))
        turn = np.where(np.isnan(d_alpha), turn, np.maximum(turn, d_alpha))
        dy = ytry - y
        d2 = wrap_angle(ev.q2 - ev.q1 - self.q2[idx] + self.q1[idx])
        with np.errstate(invalid="ignore", divide="ignore"):
            dev = np.maximum(np.abs(d1 - self.rate[0, idx] * dy),
                             np.abs(d2 - self.rate[1, idx] * dy))
            bent = dev > np.maximum(0.5 * np.maximum(np.abs(d1), np.abs(d2)),
                                    0.1 * self.max_turn)
            rate = np.stack([d1 / dy, d2 / dy])
        ok = ev.ok & (turn <= self.max_turn) & ~(bent & stepping)
        return ok, turn, rate

    def _advance(self, idx, mode, y, ytry, ev, good, turn, rate, hmax):
        """Accept the good solves and adapt the steps; returns where the branch ends in a
        run of steps with no progress (a fold approached without end)."""
        step = mode == _MODE_STEP
        # near a fold the solvable steps shrink without end: many accepted steps in a row with
        # negligible progress mean the branch ends here
        small = good & (ytry - y < 1e-6 * self.p.l[idx])
        self.stalls[idx[small]] += 1
        self.stalls[idx[good & ~small]] = 0
        fold = small & (self.stalls[idx] >= self.max_stalls)
        f_old = self.f_last[idx]
        self._accept(idx, ytry, ev, good)
        self.rate[:, idx[good]] = rate[:, good]
        # longer steps only where the state and the force change little
        calm = np.abs(ev.fR - f_old) <= 0.05 * np.maximum(np.abs(ev.fR), f_old) + 1e-12
        grow = step & good & (turn < 0.5 * self.max_turn) & calm
        self.h[idx[grow]] = np.minimum(2.0 * self.h[idx[grow]], hmax[grow])
        # a bracket closed on a point that is fine when reached from nearby: the long step
        # had jumped to another solution branch, so shorten the steps
        again = (mode == _MODE_FIRE) & good
        self.mode[idx[again]] = _MODE_STEP
        self.h[idx[again]] *= 0.125
        return fold

    def _narrow(self, idx, mode, ytry, ev, ok, trig, good, secant, width, tol):
        """Open, narrow and close the brackets of grasps ``idx`` (see :meth:`_bracket_trial`).

        A step without a continuing solve is shortened fourfold (too long for Newton, or the
        branch ends: a fold); once it is down to ``4 tol`` its end is bracketed like an event.
        """
        step, bracket = mode == _MODE_STEP, mode == _MODE_BRACKET
        shorten = step & ~ok & (self.h[idx] > 4.0 * tol)
        self.h[idx[shorten]] *= 0.25
        start = step & (trig | ~ok) & ~shorten
        self.mode[idx[start]] = _MODE_BRACKET
        hi = start | (bracket & ~good)
        self.yb[idx[hi]] = ytry[hi]
        # the clearance at the new far end (none where there is no equilibrium)
        self.gb[idx[hi]] = np.where(ok[hi], ev.margin[hi], np.nan)
        self.side[idx[start]] = 0
        self.bisect[idx[start]] = False
        if bracket.any():
            # Illinois: an end kept twice in a row has its clearance halved
            lo = bracket & good
            side = self.side[idx]
            again_lo, again_hi = lo & (side == -1), bracket & ~good & ok & (side == 1)
            self.gb[idx[again_lo]] *= 0.5
            self.ga[idx[again_hi]] *= 0.5
            self.side[idx[bracket]] = np.where(lo[bracket], -1, 1)
            new_width = self.yb[idx] - self.y[idx]
            self.bisect[idx[bracket]] = (secant & (new_width > 0.5 * width))[bracket]
        closed = (start | bracket) & (self.yb[idx] - self.y[idx] <= tol)
        self.mode[idx[closed]] = _MODE_FIRE

    def _watchdog(self, idx):
        """Corners handed back and forth, chattering and grasps that make no progress."""
        # link 2 and the tip handing the contact back and forth without travel: the corner
        cyc = idx[(self.n_cluster[idx] >= 6) & (self.outcome[idx] == O_RUNNING)
                  & np.isin(self.case[idx], (C.L2, C.TK))]
        if cyc.size:
            self.n_cluster[cyc] = 0
            self._corner(cyc, self.y[cyc], self.q1[cyc], self.q2[cyc])
        stuck = idx[(self.events[idx] > self.max_events)
                    | (self.steps[idx] > self.max_iter // 4)]
        self._finish(stuck[self.outcome[stuck] == O_RUNNING], O_SOLVER_FAILURE)

    def result(self) -> BatchResult:
        p = self.p
        kt = series_stiffness(p.k1, p.k2)
        hist = _histories(self.rows, self.n, p) if self.record else None
        return BatchResult(
            outcome=self.outcome.astype(np.int8),
            first_contact=self.first.copy(),
            max_force=self.fmax * p.l / kt,
            max_force_free=self.fmax_free * p.l / kt,
            y_end=self.y / p.l,
            theta1=np.degrees(self.q1 - p.phi1),
            theta2=np.degrees(wrap_angle(self.q2 - self.q1) - p.phi2),
            n_steps=self.steps.copy(),
            history=hist,
        )


def _first_hit(conditions):
    """For stacked conditions ``conditions[k][i, j]`` over samples ``j`` of rows ``i``: the
    first sample where any holds and which (the first listed wins). Returns ``(kind, first)``,
    ``kind`` -1 where none holds in a row."""
    kinds = np.stack(conditions)
    hit = kinds.any(axis=0)
    rows = np.arange(kinds.shape[1])
    first = hit.argmax(axis=1)
    kind = np.where(hit.any(axis=1), kinds[:, rows, first].argmax(axis=0), -1)
    return kind, first


def _seg_dist(px, py, ax, ay, bx, by):
    """Distance from points P to segments AB."""
    dx, dy = bx - ax, by - ay
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    return np.hypot(px - ax - t * dx, py - ay - t * dy)


def _take_eval(ev: C.Eval, mask) -> C.Eval:
    return C.Eval(*(getattr(ev, f)[mask] for f in C.Eval.__dataclass_fields__))


class _Row(NamedTuple):
    """Recorded states of several grasps at once (engine units); ``case`` and ``event`` may
    be scalars shared by all of them."""

    grasp: np.ndarray
    y: np.ndarray
    q1: np.ndarray
    q2: np.ndarray
    case: np.ndarray
    px: np.ndarray
    py: np.ndarray
    alpha: np.ndarray
    fN: np.ndarray
    fT: np.ndarray
    fR: np.ndarray
    event: np.ndarray


def _histories(rows: list[_Row], n, p) -> list:
    """Split the recorded rows into one :class:`History` per grasp."""
    if not rows:
        cols = _Row(*([np.zeros(0)] * len(_Row._fields)))
    else:
        cols = _Row(*(np.concatenate([np.broadcast_to(getattr(r, k), r.grasp.shape)
                                      for r in rows]) for k in _Row._fields))
    gi, y, q1, q2, case, px, py, alpha, fN, fT, fR, evc = cols
    kt = series_stiffness(p.k1, p.k2)
    out = []
    case_names = np.array(C.CASES, dtype=object)
    event_names = np.array(C.EVENTS, dtype=object)
    for g in range(n):
        sel = np.nonzero(gi == g)[0]
        order = sel[np.argsort(y[sel], kind="stable")]
        scale = p.l[g] / kt[g]
        out.append(History(
            y=y[order] / p.l[g],
            theta1=np.degrees(q1[order] - p.phi1[g]),
            theta2=np.degrees(wrap_angle(q2[order] - q1[order]) - p.phi2[g]),
            case=case_names[case[order].astype(int)],
            contact=np.stack([px[order], py[order]], axis=1) / p.l[g],
            alpha=np.degrees(alpha[order]),
            center_y=(p.y0[g] - y[order]) / p.l[g],
            f_N=fN[order] * scale,
            f_T=fT[order] * scale,
            f_R=fR[order] * scale,
            event=event_names[evc[order].astype(int)],
        ))
    return out


def simulate_batch(phi1, phi2, k_ratio, mu, r, x_c, *, length=1.0, k1=None,
                   options: Options | None = None, record: bool = False) -> BatchResult:
    """Simulate many grasps at once (the vectorised core behind every study).

    All arguments broadcast to one shape and are flattened. Angles in degrees; ``r`` and
    ``x_c`` in the unit of ``length``; ``k1`` the absolute base stiffness (any unit; default
    ``k_ratio`` with ``k2 = 1``). ``r`` is the circle's radius or a
    :class:`grasplib.shapes.Shape` (its parameters broadcast with the other arguments).
    Returns a :class:`BatchResult` in flattened order.
    """
    opts = check_instance("options", options, Options, allow_none=True) or Options()
    shape = r if isinstance(r, Shape) and type(r) is not Circle else None
    sizes = {} if shape is None else dict(shape._params())
    if isinstance(r, Shape):
        r = r.r if shape is None else shape.half_width
    named = {"phi1": (phi1, 0.0, 90.0), "phi2": (phi2, 0.0, 90.0),
             "k_ratio": (k_ratio, *K_RATIO_RANGE), "mu": (mu, 0.0, MU_MAX),
             "r": (r, 0.0, np.inf), "x_c": (x_c, 0.0, np.inf), "length": (length, *LENGTH_RANGE),
             **({} if k1 is None else {"k1": (k1, *K1_RANGE)})}
    checked = {k: check_array_range(k, v, lo, hi, open_lo=k == "r") for k, (v, lo, hi)
               in named.items()}
    flat = [a.ravel().copy() for a in broadcast_named(
        **checked, **{f"shape {k}": np.asarray(v, dtype=float) for k, v in sizes.items()})]
    phi1, phi2, k_ratio, mu, r, x_c, length = flat[:7]
    check_array_range("r / length", r / length, 0.0, R_OVER_L_MAX, open_lo=True)
    check_array_range("x_c / length", x_c / length, 0.0, R_OVER_L_MAX)
    if shape is not None:  # the same shape, per grasp, in units of the link length
        shape = type(shape).unchecked(**dict(zip(sizes, flat[len(flat) - len(sizes):],
                                                 strict=True))).scaled(1.0 / length)
    # the engine works in units of the link length and of k2: every reported quantity is
    # normalised by them, so the magnitude of the stiffnesses cannot change a result
    ones = np.ones_like(phi1)
    p = C.Params(np.radians(phi1), np.radians(phi2), k_ratio, ones,
                 mu, r / length, x_c / length, ones, np.zeros_like(phi1), shape=shape)
    eng = _Engine(p, opts, record)
    eng.run()
    return eng.result()


def simulate(finger: Finger, r: float | Shape, x_c: float,
             options: Options | None = None) -> Grasp:
    """Simulate one grasp: the robot advances until the grasp succeeds or fails.

    Parameters
    ----------
    finger : Finger
        The finger design (its ``length`` sets the unit of ``r`` and ``x_c``).
    r : float or Shape
        Object radius (> 0), or the object (a :class:`grasplib.shapes.Shape`).
    x_c : float
        Lateral offset of the object centre from the grasper centreline (>= 0, towards the
        simulated finger).
    options : Options, optional
        Modelling choices and tolerances.

    Returns
    -------
    Grasp
        Outcome, first contact, peak force (``f_R l / k_T``) and the full history.
    """
    check_instance("finger", finger, Finger)
    opts = check_instance("options", options, Options, allow_none=True) or Options()
    if type(r) is Circle:  # a circle is its radius
        r = r.r
    if not isinstance(r, Shape):
        r = check_positive("r (object radius)", r)
    x_c = check_positive("x_c", x_c, allow_zero=True)
    k1 = None if finger.k1 is None else finger.k1
    res = simulate_batch(finger.phi1, finger.phi2, finger.k_ratio, finger.mu, r, x_c,
                         length=finger.length, k1=k1, options=opts, record=True)
    return Grasp(
        finger=finger, r=r, x_c=x_c,
        outcome=OUTCOMES[res.outcome[0]],
        first_contact=CONTACT_KINDS[res.first_contact[0]],
        max_force=float(res.max_force[0]),
        y_end=float(res.y_end[0]),
        theta1=float(res.theta1[0]),
        theta2=float(res.theta2[0]),
        history=res.history[0],
        options=opts,
        max_force_free=float(res.max_force_free[0]),
    )


@dataclass
class ContinuedTravel:
    """The robot keeps advancing after two-point contact (see :func:`continue_travel`).

    Arrays over the extra travel ``y`` (link lengths, from first contact): deflections in
    degrees, the two normal forces ``f_N1`` (link 1) and ``f_N2`` (link 2 or tip) as
    ``f l / k_T`` (``f_N2 = 0`` while link 2 is clear of the object), and whether the contacts
    still enclose more than 180 degrees. ``ended_by`` says what stopped it: ``'distance'``
    (all of it travelled), ``'enclosure_lost'``, ``'link1_lifts'``, ``'deflection_limit'`` or
    ``'geometry'`` (a contact left the end of its link, or the second contact lost its
    equilibrium).
    """

    y: np.ndarray
    theta1: np.ndarray
    theta2: np.ndarray
    f_N1: np.ndarray
    f_N2: np.ndarray
    enclosed: np.ndarray
    ended_by: str

    @property
    def survives(self) -> bool:
        """True if the grasp stayed enveloping over the whole requested distance."""
        return self.ended_by == "distance"


def continue_travel(grasp: Grasp, distance: float, n: int = 400) -> ContinuedTravel:
    """Keep advancing a grasp that ended in two-point contact.

    The paper reports that travelling on for a while after two-point contact seldom loses the
    enveloping grasp. Here link 1 stays tangent to the object; link 2 rests at its spring
    angle unless that would overlap the object, in which case it is in contact too (tangent,
    or with its tip on the object) and both normal forces follow from the torque balances.
    The travel is sampled at ``n`` points up to ``distance`` (link lengths) further and stops
    early if link 1 would need a pulling force, reaches the deflection limit or the end of
    its length, or the contacts stop enclosing the object (same test as at two-point
    contact, with the tip of link 2).
    """
    check_instance("grasp", grasp, Grasp)
    distance = check_positive("distance", distance, hi=100.0)
    n = check_int("n", n, 2, 1_000_000)
    if grasp.outcome not in ("enveloping", "not_enveloping"):
        raise ValueError(f"grasp must end in two-point contact, its outcome is {grasp.outcome!r}")
    f = grasp.finger
    h = grasp.history
    # the object in units of l, one copy per sample (a circle is its radius)
    shape = grasp.r.scaled(1.0 / f.length).broadcast((n,)) if isinstance(grasp.r, Shape) else None
    r = grasp.r / f.length if shape is None else shape.half_width
    xc = grasp.x_c / f.length
    y0 = h.center_y[-1] + h.y[-1]
    k1, k2 = f.k_ratio, 1.0
    p = C.Params(*(np.broadcast_to(v, (n,)).astype(float) for v in (
        np.radians(f.phi1), np.radians(f.phi2), k1, k2, f.mu, r, xc, 1.0, y0)), shape=shape)
    y = h.y[-1] + np.linspace(0.0, distance, n)
    cy = y0 - y
    # link 1 alone, link 2 at its rest angle
    ev = C.evaluate(C.L1, p, y, {"u": np.zeros(n), "sigma": np.zeros(n)},
                    grasp.options)
    q1, q2, fn1 = ev.q1, ev.q2, ev.fN
    fn2 = np.zeros(n)
    ok = ev.ok & ~(ev.event == C.E_TO_L2)
    touch = C.link2_penetrates(q1, q2, xc, cy, p.shape, 1.0)
    j2x, j2y = np.cos(q1), np.sin(q1)
    foot = (xc - j2x) * np.cos(q2) + (cy - j2y) * np.sin(q2)
    for second, where in (("link2", touch & (foot < 1.0)), ("tip", touch & (foot >= 1.0))):
        if where.any():
            a, b, c, d, e = C.two_point_state(p.take(where), y[where], second, q2[where])
            q2[where], fn1[where], fn2[where] = b, c, d
            ok[where] &= e & (d >= -1e-12)
    _, _, tx, ty = forward_kinematics(q1, q2)
    enclosed = C.encloses(q1, tx, ty, xc, cy, p.shape)
    stops = [("geometry", ~ok), ("link1_lifts", fn1 < -1e-12),
             ("deflection_limit", q1 < 0.0), ("enclosure_lost", ~enclosed)]
    end, ended_by = n, "distance"
    for name, bad in stops:
        if bad[1:].any():
            i = int(np.argmax(bad[1:])) + 1
            if i < end:
                end, ended_by = i, name
    kt = series_stiffness(k1, k2)
    sl = slice(0, max(end, 1))
    return ContinuedTravel(
        y=y[sl], theta1=np.degrees(q1[sl]) - f.phi1,
        theta2=np.degrees(wrap_angle(q2[sl] - q1[sl])) - f.phi2,
        f_N1=fn1[sl] / kt, f_N2=fn2[sl] / kt, enclosed=enclosed[sl], ended_by=ended_by)
