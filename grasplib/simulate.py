"""Quasi-static travel of the robot into the object: one grasp, or many grasps as arrays.

Every grasp runs through one compiled engine, :mod:`grasplib.engine` (the shapes'
primitives, the finger against the object, the contact cases and the travel loop with its
events, each written once as numba-compiled scalar code; see :mod:`grasplib.engine.travel`
for how a grasp is stepped). This module is its Python face: the modelling choices
(:class:`Options`), the checks of the inputs, the conversion to engine units (lengths in the
link length, stiffnesses in ``k2``: every reported quantity is normalised by them, so their
magnitudes cannot change a result) and the results (:class:`BatchResult`, :class:`Grasp`,
:class:`History`).

A batch of grasps without histories runs in parallel over numba's threads (``prange``); see
:func:`grasplib.engine.threads` for when it runs on one thread instead (inside a process
pool's worker, or while another thread of this process runs a parallel batch).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import contact as C
from . import engine as E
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
from ._jit import jit
from .codes import Breakaway, Enclosure, Event, Link1Force, Link1Rule, Lock, Outcome, labels
from .engine import cases as EC
from .engine import finger as EF
from .geometry import (
    CONTACT_KINDS,
    Finger,
    series_stiffness,
    wrap_angle,
)
from .shapes import Circle, Shape

__all__ = [
    "Options",
    "REFINABLE",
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
_E_TO_L2 = int(Event.TO_LINK2)

#: The choices of each option (those the engine takes as codes are its enumerations' labels,
#: in the order of their codes).
_CHOICES = {
    "enclosure": labels(Enclosure),
    "link1": labels(Link1Rule),
    "breakaway": labels(Breakaway),
    "eq5": ("derived", "printed"),
    "link1_force": labels(Link1Force),
    "limit": ("face", "link1"),
    "lock": labels(Lock),
}

#: Upper bounds of the numerical settings of :class:`Options` (larger can only be a mistake).
_NUMERIC_BOUNDS = {"max_travel": 100.0, "max_step": 0.5, "event_tol": 1e-4,
                   "max_turn_deg": 180.0, "first_step": 0.5, "max_force_change": 1.0}
#: The continuation's numerical settings, each finer when smaller (:meth:`Options.refined`).
REFINABLE = ("max_step", "event_tol", "max_turn_deg", "first_step", "max_force_change")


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
        When a stuck tip breaks away: release the stored spring energy (the finger relaxes
        towards its rest shape, the object an obstacle, and the first contact state it comes
        to rest in or meets is the new one: a sliding tip, link 2, joint 2, link 1, two-point
        contact, or none), or continue the sliding branch from the stuck state.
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
    first_step : float
        The first continuation step when a contact begins and after every event (link
        lengths, at most 0.5; a larger value than ``max_step`` is taken as ``max_step``).
    max_force_change : float
        The step doubles (up to ``max_step``) only while the contact force changes by less
        than this fraction in one step (at most 1); small steps at a bend keep the
        continuation on its branch. A stuck tip, whose state has a closed form, does not
        use this rule.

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
    first_step: float = 1e-3
    max_force_change: float = 0.05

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

    def refined(self, factor: float = 4.0) -> Options:
        """These options with every numerical setting of the continuation
        (:data:`REFINABLE`) divided by ``factor`` (at least 1); the convergence checks use 4."""
        check_range("factor", factor, 1.0, 1e6)
        return replace(self, **{name: getattr(self, name) / factor for name in REFINABLE})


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


# -- the engine's tables --------------------------------------------------------------------

#: Choices of :class:`Options` as the engine's codes: the value of the option's enumeration
#: of :mod:`grasplib.codes` (the index of its label in :data:`_CHOICES`).
_CODED = {"enclosure": Enclosure, "link1": Link1Rule, "breakaway": Breakaway,
          "link1_force": Link1Force, "lock": Lock}
#: History rows start with room for this many states (a grasp that records more runs again
#: with room for all of them).
_HISTORY_ROWS = 256


def _config(opts: Options) -> np.ndarray:
    """The options row of the engine (:data:`grasplib.engine.cases.CFG_FIELDS`)."""
    max_iter = 200_000
    values = {
        "max_steps": max_iter // 4, "max_turn": np.radians(opts.max_turn_deg),
        "max_travel": opts.max_travel, "static_friction": opts.static_friction,
        "eq5_derived": opts.eq5 == "derived", "limit_face": opts.limit == "face",
        "max_stalls": 40, "event_tol": opts.event_tol, "max_step": opts.max_step,
        "h0": min(opts.first_step, opts.max_step), "force_change": opts.max_force_change,
        "max_events": 60, "max_iter": max_iter,
        **{k: int(code[getattr(opts, k).upper()]) for k, code in _CODED.items()},
    }
    return np.array([float(values[k]) for k in E.CFG_FIELDS])


def _shape_rows(shape: Shape | None, r: np.ndarray) -> np.ndarray:
    """The object's ``(kind, a, b, n)`` per grasp (engine units): a circle of radius ``r``
    where ``shape`` is None."""
    n = r.size
    if shape is None:
        return np.stack([np.full(n, E.CIRCLE), r, r, np.full(n, 2.0)], axis=1)
    return E.shape_rows(shape, n)


def _history(H: np.ndarray, y0: float, phi1: float, phi2: float, kt: float) -> History:
    """One grasp's recorded rows (:data:`grasplib.engine.HISTORY_FIELDS`, engine units) as a
    :class:`History`, in order of travel."""
    y, q1, q2, case, px, py, alpha, fN, fT, fR, ev = H[np.argsort(H[:, 0], kind="stable")].T
    scale = 1.0 / kt
    return History(
        y=y, theta1=np.degrees(q1 - phi1), theta2=np.degrees(wrap_angle(q2 - q1) - phi2),
        case=np.array(C.CASES, dtype=object)[case.astype(int)],
        contact=np.stack([px, py], axis=1), alpha=np.degrees(alpha), center_y=y0 - y,
        f_N=fN * scale, f_T=fT * scale, f_R=fR * scale,
        event=np.array(C.EVENTS, dtype=object)[ev.astype(int)])


def _run(P: np.ndarray, cfg: np.ndarray, record: bool):
    """Run the grasps of the table ``P``; returns the state arrays and, if ``record``, each
    grasp's history rows."""
    n = P.shape[0]
    if not record:
        S, N, A, W, H = E.new_state(n)
        E.run_batch(P, cfg, S, N, A, W, H)
        return S, N, None
    S, N, A, W, _ = E.new_state(n)
    rows = []
    for i in range(n):  # one at a time: each with its own history buffer
        cap = _HISTORY_ROWS
        while True:
            s, nn, a, w, h = E.new_state(1, cap)
            p = P[i:i + 1].copy()
            E.run_batch(p, cfg, s, nn, a, w, h)
            used = int(nn[0, E.N_ROWS.index("n_rec")])
            if used <= cap:
                break
            cap = used
        P[i] = p[0]
        S[i], N[i] = s[0], nn[0]
        rows.append(h[0, :used])
    return S, N, rows


def simulate_batch(phi1, phi2, k_ratio, mu, r, x_c, *, length=1.0, k1=None,
                   options: Options | None = None, record: bool = False) -> BatchResult:
    """Simulate many grasps at once (the core behind every study).

    All arguments broadcast to one shape and are flattened. Angles in degrees; ``r`` and
    ``x_c`` in the unit of ``length``; ``k1`` the absolute base stiffness (any unit; default
    ``k_ratio`` with ``k2 = 1``). ``r`` is the circle's radius or a
    :class:`grasplib.shapes.Shape` (its parameters broadcast with the other arguments).
    ``record`` keeps each grasp's :class:`History` (``BatchResult.history``). Returns a
    :class:`BatchResult` in flattened order.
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
    # engine units: lengths in the link length, stiffnesses in k2
    n = phi1.size
    ones, zeros = np.ones(n), np.zeros(n)
    P = np.column_stack([np.radians(phi1), np.radians(phi2), k_ratio, ones, mu, r / length,
                         x_c / length, ones, zeros, ones, _shape_rows(shape, r / length)])
    S, N, rows = _run(P, _config(opts), record)
    col = {k: i for i, k in enumerate(E.S_ROWS)}
    kt = series_stiffness(k_ratio, 1.0)
    q1, q2 = S[:, col["q1"]], S[:, col["q2"]]
    p1, p2 = P[:, 0], P[:, 1]
    hist = None
    if record:
        hist = [_history(rows[i], P[i, 8], p1[i], p2[i], kt[i]) for i in range(n)]
    return BatchResult(
        outcome=N[:, E.N_ROWS.index("outcome")].astype(np.int8),
        first_contact=N[:, E.N_ROWS.index("first")].astype(np.int8),
        max_force=S[:, col["fmax"]] / kt,
        max_force_free=S[:, col["fmax_free"]] / kt,
        y_end=S[:, col["y"]].copy(),
        theta1=np.degrees(q1 - p1),
        theta2=np.degrees(wrap_angle(q2 - q1) - p2),
        n_steps=N[:, E.N_ROWS.index("steps")].copy(),
        history=hist,
    )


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


# the rows of the parameter column and the fields of a solved state that continue_travel reads
_P_XC, _P_Y0 = E.PARAM_ROWS.index("xc"), E.PARAM_ROWS.index("y0")
_V_OK, _V_Q1, _V_Q2, _V_FN, _V_EVENT = (E.EVAL_FIELDS.index(n)
                                        for n in ("ok", "q1", "q2", "fN", "event"))


@jit
def _continued(p, cfg, y):
    """The states of :func:`continue_travel` at the travels ``y`` (engine units, the grasp's
    column ``p``): link 1 alone (its contact case), link 2 at its rest angle unless it then
    overlaps the object, where it touches too (tangent, or its tip on the object). Returns
    ``(q1, q2, fN1, fN2, ok, enclosed)``."""
    n = y.size
    q1, q2, fn1, fn2 = np.empty(n), np.empty(n), np.empty(n), np.zeros(n)
    ok, enclosed = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
    sh = EC.shape_of(p)
    xc = p[_P_XC]
    for i in range(n):
        cy = p[_P_Y0] - y[i]
        ev = EC._eval_link1(p, y[i], 0.0, 0.0, cfg)
        a, b = ev[_V_Q1], ev[_V_Q2]
        q1[i], q2[i], fn1[i] = a, b, ev[_V_FN]
        ok[i] = ev[_V_OK] and ev[_V_EVENT] != _E_TO_L2
        if EF.link2_penetrates(a, b, xc, cy, sh, 1.0):
            foot = (xc - np.cos(a)) * np.cos(b) + (cy - np.sin(a)) * np.sin(b)
            _, q2[i], fn1[i], fn2[i], good = EC.two_point_state(p, y[i], foot < 1.0, b)
            ok[i] = ok[i] and good and fn2[i] >= -1e-12
        j2x, j2y = np.cos(a), np.sin(a)
        tx, ty = j2x + np.cos(q2[i]), j2y + np.sin(q2[i])
        enclosed[i] = EF.encloses(a, tx, ty, xc, cy, sh)
    return q1, q2, fn1, fn2, ok, enclosed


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
    # the grasp's parameter column in engine units (lengths in l, stiffnesses in k2)
    shape = grasp.r.scaled(1.0 / f.length) if isinstance(grasp.r, Shape) else grasp.r / f.length
    r = shape.half_width if isinstance(shape, Shape) else shape
    y0 = h.center_y[-1] + h.y[-1]
    k1, k2 = f.k_ratio, 1.0
    p = np.concatenate([[np.radians(f.phi1), np.radians(f.phi2), k1, k2, f.mu, r,
                         grasp.x_c / f.length, 1.0, y0, 1.0], E.shape_rows(shape, 1)[0]])
    y = h.y[-1] + np.linspace(0.0, distance, n)
    q1, q2, fn1, fn2, ok, enclosed = _continued(p, _config(grasp.options), y)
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
