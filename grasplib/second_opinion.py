"""The second opinion as analysis: grasplib against the physics engines over the designed set.

The chapter "A second opinion" (``book/15_second_opinion.ipynb``) compares grasplib's grasps
with the same grasps run in pymunk and MuJoCo (:mod:`grasplib.engines`, which computes and
caches them as ``data/engines_set.npz``). Everything the chapter concludes from that set is
computed here; :mod:`grasplib.second_opinion_plots` only draws. Nothing in this module imports
matplotlib or an engine (the set is read from its file; only :func:`slide_branch` solves
anything, with grasplib's own torque balance).

A *set* is the dict of arrays that :func:`grasplib.engines.load_set` returns: per grasp
``design``, ``phi1``, ``phi2``, ``k_ratio``, ``r``, ``x_c`` and, for each *reading* (``grasplib``,
``grasplib_continue``, ``pymunk``, ``mujoco``), the fields of
:data:`grasplib.engines.SET_FIELDS` as ``<reading>_<field>``.

What it computes:

* :func:`contact_kind` -- the kind of first contact of each grasp, a stuck and a sliding tip
  told apart (the grouping of every table);
* :func:`agreement`, :func:`success_agreement`, :func:`outcome_pairs` -- outcome and
  success/failure agreement with grasplib, by kind of first contact, and how outcomes differ;
* :func:`design_measures` -- ``(x_c)_max`` and the mean peak forces per design cell, for each
  reading, by the rule of :func:`grasplib.sweep.range_measures`;
* :func:`breakaway_reading` -- which of grasplib's two breakaway readings an engine follows;
* :func:`stuck_tips`, :func:`stuck_friction_use` -- whether an engine keeps grasplib's stuck
  tips stuck, and how much of the friction cone grasplib's stuck state uses;
* :func:`disagreements` -- every grasp whose success an engine judges otherwise, with the
  first explanation (a rule) that fits it;
* :func:`pick_examples`, :func:`pick_link1_repeat`, :func:`pick_breakaway` -- one grasp per
  kind of first contact, a link-1 contact to follow, and one on which the breakaway readings
  part, by stated rules;
* :func:`until`, :func:`friction_use`, :func:`slide_branch` -- a trace cut at a travel, the
  friction ratio along it, and the
  sliding-tip equilibrium followed from first contact (does a consistent slide exist?);
* :func:`load_convergence`, :func:`convergence_table` -- the engines' convergence check;
* :func:`scorecard_claims` -- the scorecard's rows "success/failure agrees with <engine>".
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .codes import ContactKind, Outcome
from .geometry import CONTACT_KINDS, Finger, first_contact
from .sweep import range_measures

__all__ = [
    "READINGS",
    "ENGINES",
    "ENGINE_NAMES",
    "KINDS",
    "KIND_LABELS",
    "AGREE_BAR",
    "MIN_STUCK",
    "STICK_EPS",
    "KEEP_TOL",
    "PART_HOLD",
    "Parting",
    "parting",
    "cache_path",
    "set_size",
    "contact_kind",
    "engine_ran",
    "Agreement",
    "agreement",
    "success_agreement",
    "outcome_pairs",
    "DesignMeasures",
    "design_measures",
    "BreakawayReading",
    "breakaway_reading",
    "StuckTips",
    "stuck_tips",
    "stuck_friction_use",
    "Disagreement",
    "disagreements",
    "pick_examples",
    "pick_breakaway",
    "pick_link1_repeat",
    "until",
    "friction_use",
    "slipping_friction_use",
    "SlideBranch",
    "slide_branch",
    "load_convergence",
    "ConvergenceRow",
    "convergence_table",
    "scorecard_claims",
]

#: The readings a set holds: grasplib (default options), grasplib with
#: ``Options(breakaway='continue')`` and the two engines.
READINGS = ("grasplib", "grasplib_continue", "pymunk", "mujoco")
#: The engines (as :data:`grasplib.engines.ENGINES`).
ENGINES = ("pymunk", "mujoco")
#: How the engines are named in text.
ENGINE_NAMES = {"pymunk": "pymunk", "mujoco": "MuJoCo"}
#: Kinds of first contact, in the order of the tables (grasplib's first contact; a tip
#: contact split by whether grasplib's tip starts stuck).
KINDS = ("link1", "link2", "joint2", "tip_stick", "tip_slide")
#: How the kinds read in the tables.
KIND_LABELS = {"link1": "link 1", "link2": "link 2", "joint2": "joint 2",
               "tip_stick": "tip, stuck first", "tip_slide": "tip, sliding first",
               "all": "all that touch"}
#: Success/failure agreement (share) below which the issue asks every disagreement shown.
AGREE_BAR = 0.98
#: Stuck travel (``l``) from which a stuck tip counts in :func:`stuck_tips` (the first probe's
#: threshold: shorter sticks end before an engine's tip could be told stuck or slipping).
MIN_STUCK = 0.02
#: Stuck travel (``l``) up to which a tip contact counts as sliding from the start (above
#: grasplib's event tolerance, 1e-8 l, at which an immediate breakaway is located).
STICK_EPS = 1e-6
#: A stuck tip is kept while it has moved less than this on the object (``l``; the value of
#: :data:`grasplib.engines.KEEP_TOL`, repeated so that this module needs no engine import).
KEEP_TOL = 0.003

_SUCCESS = (Outcome.ENVELOPING, Outcome.LINK1_WRAP)


def _outcome_label(code: int) -> str:
    return Outcome(int(code)).label


def cache_path(name: str = "engines_set.npz") -> Path:
    """The engines' cache ``name`` to read (``engines_set.npz``, ``engines_convergence.npz``):
    in a source checkout ``data/``; installed, the user cache directory's copy (written by
    ``python -m grasplib engines``) if there is one, else the copy shipped in the package
    (read only). The path is returned even where no file exists."""
    from .sweep import DATA_DIR, SHIPPED_DATA_DIR, user_cache_dir

    if (DATA_DIR.parent / "pyproject.toml").is_file() and DATA_DIR.is_dir():
        return DATA_DIR / name
    own = user_cache_dir() / name
    shipped = SHIPPED_DATA_DIR / name
    return own if own.is_file() or not shipped.is_file() else shipped


def set_size(s: Mapping[str, np.ndarray]) -> int:
    """Number of grasps in a set."""
    return int(np.asarray(s["x_c"]).size)


def contact_kind(s: Mapping[str, np.ndarray], reading: str = "grasplib") -> np.ndarray:
    """The kind of first contact of each grasp (labels of :data:`KINDS`, or ``'none'`` and
    ``'outside'`` where the object misses the finger or meets its outer side).

    Taken from ``reading``'s first contact (default grasplib's, the reference of every table);
    a tip contact is ``'tip_stick'`` where the reading's tip stays stuck over some travel (its
    ``stuck_y`` exceeds :data:`STICK_EPS`), else ``'tip_slide'`` (grasplib's first row is a
    stuck tip at zero force even where the tip breaks away at once, within its event
    tolerance).
    """
    first = np.asarray(s[f"{reading}_first"]).astype(int)
    out = np.array([CONTACT_KINDS[c] for c in first], dtype=object)
    tip = out == ContactKind.TIP.label
    stuck_y = np.asarray(s[f"{reading}_stuck_y"], dtype=float)
    stuck = np.isfinite(stuck_y) & (stuck_y > STICK_EPS)
    out[tip & stuck] = "tip_stick"
    out[tip & ~stuck] = "tip_slide"
    return out


def engine_ran(s: Mapping[str, np.ndarray]) -> np.ndarray:
    """True where the object touches the inner side of the finger at first contact (the
    engines run; elsewhere they take grasplib's first contact and agree by construction)."""
    first = np.asarray(s["grasplib_first"]).astype(int)
    return (first != ContactKind.NONE) & (first != ContactKind.OUTSIDE)


# --------------------------------------------------------------------------- agreement


@dataclass
class Agreement:
    """Agreement of readings with a reference over the grasps of one kind of first contact.

    ``same_outcome[name]`` and ``same_success[name]`` count the grasps (of ``n``) on which the
    reading ``name`` ends with the reference's outcome, and judges success or failure as it.
    """

    kind: str
    n: int
    same_outcome: dict[str, int] = field(default_factory=dict)
    same_success: dict[str, int] = field(default_factory=dict)

    def percent(self, name: str, what: str = "success") -> float:
        """Agreement in percent (``what``: ``'success'`` or ``'outcome'``; NaN if ``n == 0``)."""
        counts = self.same_success if what == "success" else self.same_outcome
        return 100.0 * counts[name] / self.n if self.n else math.nan

    @property
    def label(self) -> str:
        """The kind as the tables name it."""
        return KIND_LABELS.get(self.kind, self.kind)


def agreement(s: Mapping[str, np.ndarray], names: Sequence[str] = ENGINES,
              reference: str = "grasplib") -> list[Agreement]:
    """Outcome and success/failure agreement with ``reference``, by kind of first contact.

    One :class:`Agreement` per kind of :data:`KINDS` that occurs in the set (the reference's
    kind, :func:`contact_kind`), then one over all grasps that touch the finger (``'all'``).
    Grasps that miss the finger or meet its outside are left out: no engine runs them.
    """
    kind = contact_kind(s, reference)
    ran = engine_ran(s)
    ref_out = np.asarray(s[f"{reference}_outcome"]).astype(int)
    ref_ok = np.asarray(s[f"{reference}_success"]).astype(bool)
    groups = [(k, ran & (kind == k)) for k in KINDS if np.any(ran & (kind == k))]
    groups.append(("all", ran))
    rows = []
    for k, m in groups:
        row = Agreement(k, int(m.sum()))
        for name in names:
            out = np.asarray(s[f"{name}_outcome"]).astype(int)
            ok = np.asarray(s[f"{name}_success"]).astype(bool)
            row.same_outcome[name] = int(np.sum(m & (out == ref_out)))
            row.same_success[name] = int(np.sum(m & (ok == ref_ok)))
        rows.append(row)
    return rows


def success_agreement(s: Mapping[str, np.ndarray], name: str,
                      reference: str = "grasplib") -> tuple[int, int]:
    """``(N, M)``: ``name`` judges success or failure as ``reference`` on ``N`` of the ``M``
    grasps that touch the finger."""
    row = agreement(s, [name], reference)[-1]
    return row.same_success[name], row.n


def outcome_pairs(s: Mapping[str, np.ndarray], name: str, reference: str = "grasplib"
                  ) -> list[tuple[str, str, str, int]]:
    """How the outcomes differ: ``(kind, reference's outcome, name's outcome, count)`` for every
    pair that occurs among the grasps that touch the finger and end otherwise, most frequent
    first (then by kind and labels)."""
    kind = contact_kind(s, reference)
    ran = engine_ran(s)
    a = np.asarray(s[f"{reference}_outcome"]).astype(int)
    b = np.asarray(s[f"{name}_outcome"]).astype(int)
    counts: dict[tuple[str, str, str], int] = {}
    for i in np.flatnonzero(ran & (a != b)):
        key = (str(kind[i]), _outcome_label(a[i]), _outcome_label(b[i]))
        counts[key] = counts.get(key, 0) + 1
    return sorted(((*k, n) for k, n in counts.items()), key=lambda t: (-t[3], t[:3]))


# --------------------------------------------------------------------------- per design


@dataclass
class DesignMeasures:
    """The grasp-range measures of one design cell of the set, for each reading.

    ``x_c_max``, ``mean_force`` and ``mean_force_free`` map a reading to its value (``l`` and
    ``f_R l / k_T``), from the per-offset successes and peak forces by
    :func:`grasplib.sweep.range_measures` (rule ``'largest'``, as :func:`grasplib.grasp_range`).
    ``mean_force_common`` is the mean peak force over the ``n_common`` offsets at which both the
    reading and grasplib succeed (NaN if none): the forces of the same grasps, whatever the
    readings' ranges.
    """

    design: str
    k_ratio: float
    r: float
    n: int
    x_c_max: dict[str, float] = field(default_factory=dict)
    mean_force: dict[str, float] = field(default_factory=dict)
    mean_force_free: dict[str, float] = field(default_factory=dict)
    n_success: dict[str, int] = field(default_factory=dict)
    mean_force_common: dict[str, float] = field(default_factory=dict)
    n_common: dict[str, int] = field(default_factory=dict)


def design_measures(s: Mapping[str, np.ndarray], names: Sequence[str] = READINGS,
                    rule: str = "largest") -> list[DesignMeasures]:
    """``(x_c)_max`` and the mean peak forces (whole grasp, after breakaway) per design cell.

    A cell is one ``(design, k_ratio, r)`` of the set, in the set's order; its grasps are its
    offsets (the set's step, 0.05 l). Each reading's measures come from its own successes and
    peak forces by :func:`grasplib.sweep.range_measures`, the rule of grasplib's grasp range:
    with ``rule='largest'`` ``(x_c)_max`` is the largest successful offset, and a mean is over
    the successes up to it.
    """
    design = np.asarray(s["design"]).astype(str)
    k = np.asarray(s["k_ratio"], dtype=float)
    r = np.asarray(s["r"], dtype=float)
    x = np.asarray(s["x_c"], dtype=float)
    cells = list(dict.fromkeys(zip(design.tolist(), k.tolist(), r.tolist(), strict=True)))
    out = []
    for d, kk, rr in cells:
        m = (design == d) & (k == kk) & (r == rr)
        order = np.argsort(x[m], kind="stable")
        xs = x[m][order]
        row = DesignMeasures(d, kk, rr, int(m.sum()))
        ok_ref = np.asarray(s["grasplib_success"]).astype(bool)[m][order]
        for name in names:
            ok = np.asarray(s[f"{name}_success"]).astype(bool)[m][order]
            f = np.asarray(s[f"{name}_max_force"], dtype=float)[m][order]
            ff = np.asarray(s[f"{name}_max_force_free"], dtype=float)[m][order]
            xm, mean = range_measures(xs, ok, f, rule)
            _, mean_free = range_measures(xs, ok, ff, rule)
            row.x_c_max[name] = float(xm)
            row.mean_force[name] = float(mean)
            row.mean_force_free[name] = float(mean_free)
            row.n_success[name] = int(ok.sum())
            both = ok & ok_ref
            row.n_common[name] = int(both.sum())
            row.mean_force_common[name] = float(np.mean(f[both])) if both.any() else math.nan
        out.append(row)
    return out


# --------------------------------------------------------------------------- breakaway


@dataclass
class BreakawayReading:
    """Which of grasplib's breakaway readings an engine follows.

    Over the ``n`` grasps in which grasplib's two readings (``Options(breakaway='snap')``, the
    default, and ``'continue'``) end differently, the engine ends as ``'snap'`` in ``as_snap``,
    as ``'continue'`` in ``as_continue`` and as neither in the rest; ``*_success`` count the
    same for success/failure over the ``n_success`` grasps whose calls differ. ``n_free``
    grasps stick for at least :data:`MIN_STUCK`, break away and succeed in grasplib and in the
    engine; over them ``free_share_snap`` and ``free_share_engine`` are the medians of the peak
    force after breakaway as a share of the whole grasp's peak, in grasplib (``'snap'``) and in
    the engine (NaN without such grasps).
    """

    engine: str
    n: int
    as_snap: int
    as_continue: int
    n_success: int
    as_snap_success: int
    as_continue_success: int
    n_free: int
    free_share_snap: float
    free_share_engine: float

    @property
    def follows(self) -> str:
        """``'snap'``, ``'continue'`` or ``'undecided'``: the reading whose outcomes the
        engine's match more often where the two differ."""
        a, b = self.as_snap, self.as_continue
        return "snap" if a > b else "continue" if b > a else "undecided"


def breakaway_reading(s: Mapping[str, np.ndarray], engine: str) -> BreakawayReading:
    """Compare an engine with grasplib's ``'snap'`` and ``'continue'`` readings (see
    :class:`BreakawayReading`)."""
    snap, cont, eng = (np.asarray(s[f"{n}_outcome"]).astype(int)
                       for n in ("grasplib", "grasplib_continue", engine))
    ok_s, ok_c, ok_e = (np.asarray(s[f"{n}_success"]).astype(bool)
                        for n in ("grasplib", "grasplib_continue", engine))
    d = snap != cont
    ds = ok_s != ok_c
    y_end = np.asarray(s["grasplib_y_end"], dtype=float)
    stuck = np.asarray(s["grasplib_stuck_y"], dtype=float)
    f_s, f_e = (np.asarray(s[f"{n}_max_force"], dtype=float) for n in ("grasplib", engine))
    ff_s, ff_e = (np.asarray(s[f"{n}_max_force_free"], dtype=float)
                  for n in ("grasplib", engine))
    with np.errstate(invalid="ignore"):
        broke = (np.isfinite(stuck) & (stuck >= MIN_STUCK) & (y_end > stuck + 1e-9) & ok_s
                 & ok_e & (f_s > 0) & (f_e > 0))
    share = [float(np.median(ff[broke] / f[broke])) if broke.any() else math.nan
             for ff, f in ((ff_s, f_s), (ff_e, f_e))]
    return BreakawayReading(
        engine, int(d.sum()), int(np.sum(d & (eng == snap))), int(np.sum(d & (eng == cont))),
        int(ds.sum()), int(np.sum(ds & (ok_e == ok_s))), int(np.sum(ds & (ok_e == ok_c))),
        int(broke.sum()), *share)


# --------------------------------------------------------------------------- stuck tips


@dataclass
class StuckTips:
    """An engine on the grasps in which grasplib's tip stays stuck for at least ``min_stuck``.

    ``kept`` of the ``n`` have moved less than :data:`KEEP_TOL` on the object by half
    grasplib's stuck travel; ``moved`` holds that travel of the tip per grasp (``l``, in the
    set's order of those grasps) and ``index`` their indices in the set.
    """

    engine: str
    n: int
    kept: int
    moved: np.ndarray
    index: np.ndarray
    min_stuck: float = MIN_STUCK

    @property
    def share(self) -> float:
        """Share of the stuck tips kept (NaN without any)."""
        return self.kept / self.n if self.n else math.nan


def stuck_tips(s: Mapping[str, np.ndarray], engine: str,
               min_stuck: float = MIN_STUCK) -> StuckTips:
    """Whether ``engine`` keeps grasplib's stuck tips stuck (see :class:`StuckTips`)."""
    stuck = np.asarray(s["grasplib_stuck_y"], dtype=float)
    moved = np.asarray(s[f"{engine}_tip_moved_half"], dtype=float)
    idx = np.flatnonzero(np.isfinite(stuck) & (stuck >= min_stuck) & np.isfinite(moved))
    m = moved[idx]
    return StuckTips(engine, int(idx.size), int(np.sum(m < KEEP_TOL)), m, idx, min_stuck)


def stuck_friction_use(s: Mapping[str, np.ndarray], index: Sequence[int]) -> np.ndarray:
    """grasplib's friction use ``|f_T| / f_N`` at half the stuck travel of the grasps
    ``index`` of the set (recomputed with :func:`grasplib.simulate`, default options; NaN
    where the grasp does not start stuck): how near its stuck state is to the friction cone's
    edge where the engines are asked to hold it."""
    from .simulate import simulate

    out = np.full(len(index), np.nan)
    for j, i in enumerate(index):
        stuck = float(s["grasplib_stuck_y"][i])
        if not (np.isfinite(stuck) and stuck > STICK_EPS):
            continue
        f = Finger(float(s["phi1"][i]), float(s["phi2"][i]), float(s["k_ratio"][i]))
        h = simulate(f, float(s["r"][i]), float(s["x_c"][i])).history
        use = friction_use(h)
        out[j] = float(np.interp(0.5 * stuck, h.y, np.nan_to_num(use)))
    return out


# --------------------------------------------------------------------------- disagreements

#: The explanations of :func:`disagreements`, in the order they are tried.
REASONS = {
    "breakaway": "the engine ends as grasplib with breakaway='continue'",
    "tip slipped": "grasplib's tip sticks; the engine's tip moved on the object",
    "other": "neither: where the traces part tells (parting)",
}


@dataclass
class Disagreement:
    """One grasp whose success an engine judges otherwise than grasplib."""

    index: int
    engine: str
    design: str
    k_ratio: float
    r: float
    x_c: float
    kind: str
    grasplib: str
    engine_outcome: str
    continue_outcome: str
    reason: str


def disagreements(s: Mapping[str, np.ndarray], engine: str) -> list[Disagreement]:
    """Every grasp whose success/failure ``engine`` judges otherwise than grasplib, with the
    first explanation of :data:`REASONS` that fits it:

    * ``'breakaway'``: the engine's verdict is that of grasplib with
      ``Options(breakaway='continue')``;
    * ``'tip slipped'``: grasplib's tip starts stuck and the engine's has moved at least
      :data:`KEEP_TOL` on the object by half grasplib's stuck travel;
    * ``'other'``: the traces of the grasp say more (:func:`parting`).
    """
    ok_g = np.asarray(s["grasplib_success"]).astype(bool)
    ok_c = np.asarray(s["grasplib_continue_success"]).astype(bool)
    ok_e = np.asarray(s[f"{engine}_success"]).astype(bool)
    design = np.asarray(s["design"]).astype(str)
    k = np.asarray(s["k_ratio"], dtype=float)
    r = np.asarray(s["r"], dtype=float)
    x = np.asarray(s["x_c"], dtype=float)
    kind = contact_kind(s)
    moved = np.asarray(s[f"{engine}_tip_moved_half"], dtype=float)
    out = []
    for i in np.flatnonzero(ok_e != ok_g):
        if ok_e[i] == ok_c[i]:
            reason = "breakaway"
        elif kind[i] == "tip_stick" and np.isfinite(moved[i]) and moved[i] >= KEEP_TOL:
            reason = "tip slipped"
        else:
            reason = "other"
        out.append(Disagreement(
            int(i), engine, str(design[i]), float(k[i]), float(r[i]), float(x[i]),
            str(kind[i]), _outcome_label(s["grasplib_outcome"][i]),
            _outcome_label(s[f"{engine}_outcome"][i]),
            _outcome_label(s["grasplib_continue_outcome"][i]), reason))
    return out


#: Travel (``l``) over which two traces must stay in different contact cases to count as
#: parted (an engine's reading of a case flickers over a row or two where it changes; a
#: difference that lasts to grasplib's decision counts however short).
PART_HOLD = 0.005


@dataclass
class Parting:
    """Where the traces of one grasp part (:func:`parting`).

    ``y`` is the travel (``l``) at which the first engine's contact case leaves grasplib's for
    good (for at least :data:`PART_HOLD`), or grasplib's decision where none does before it
    (``parted`` False); ``states`` each model's ``(case, theta1, theta2)`` there (degrees),
    ``ends`` its ``(outcome, y_end)``; ``apart`` each engine's largest difference from
    grasplib in either joint angle up to ``y`` (degrees).
    """

    y: float
    parted: bool
    states: dict[str, tuple[str, float, float]]
    ends: dict[str, tuple[str, float]]
    apart: dict[str, float]


def _case_at(history, y: np.ndarray) -> np.ndarray:
    """A trace's contact case at the travels ``y``: that of its last row at or before each
    (``'none'`` before its first row, ``'end'`` after its last)."""
    hy, case = np.asarray(history.y, float), np.asarray(history.case).astype(str)
    if not hy.size:
        return np.full(y.shape, "none")
    i = np.searchsorted(hy, y, side="right") - 1
    out = np.where(i >= 0, case[np.clip(i, 0, None)], "none")
    return np.where(y > hy[-1] + 1e-9, "end", out)


def _first_lasting(y: np.ndarray, differ: np.ndarray, hold: float) -> float:
    """The first travel from which ``differ`` holds over at least ``hold`` (or to the end)."""
    start = None
    for j in range(y.size):
        if differ[j] and start is None:
            start = j
        elif not differ[j] and start is not None:
            if y[j] - y[start] >= hold:
                return float(y[start])
            start = None
    return float(y[start]) if start is not None else math.inf


def parting(grasps: Mapping[str, object], hold: float = PART_HOLD) -> Parting:
    """Where grasplib's trace of a grasp and the engines' part.

    Parameters
    ----------
    grasps : mapping
        ``{'grasplib': Grasp, engine: EngineGrasp, ...}`` for one grasp (each with a
        ``history`` whose cases are grasplib's labels, ``outcome`` and ``y_end``).
    hold : float
        Travel (``l``) over which the cases must differ.

    Returns
    -------
    Parting
        The first travel at which an engine's case differs from grasplib's for ``hold``
        (up to grasplib's decision), with every model's state there and its end.
    """
    g = grasps["grasplib"].history
    y_end = float(grasps["grasplib"].y_end)
    y_part = math.inf
    for name, run in grasps.items():
        if name == "grasplib" or not len(run.history.y):
            continue
        hy = np.asarray(run.history.y, float)
        keep = hy <= y_end
        differ = np.asarray(run.history.case).astype(str)[keep] != _case_at(g, hy[keep])
        y_part = min(y_part, _first_lasting(hy[keep], differ, hold))
    parted = math.isfinite(y_part)
    y_at = y_part if parted else y_end
    states = {}
    for name, run in grasps.items():
        h = run.history
        hy = np.asarray(h.y, float)
        if not hy.size:
            states[name] = ("none", math.nan, math.nan)
            continue
        j = max(int(np.searchsorted(hy, y_at + 1e-9, side="right")) - 1, 0)
        states[name] = (str(h.case[j]), float(h.theta1[j]), float(h.theta2[j]))
    ends = {name: (str(run.outcome), float(run.y_end)) for name, run in grasps.items()}
    apart = {}
    for name, run in grasps.items():
        hy = np.asarray(run.history.y, float)
        m = hy <= y_at
        if name == "grasplib" or not m.any() or not len(g.y):
            continue
        apart[name] = float(max(np.max(np.abs(np.asarray(run.history.theta1)[m] - np.interp(
            hy[m], g.y, g.theta1))), np.max(np.abs(np.asarray(run.history.theta2)[m]
                                                   - np.interp(hy[m], g.y, g.theta2)))))
    return Parting(float(y_at), parted, states, ends, apart)


# --------------------------------------------------------------------------- examples


def _median_pick(idx: np.ndarray, key: np.ndarray) -> int:
    """The element of ``idx`` with the median ``key`` (ties by index; lower middle)."""
    order = idx[np.lexsort((idx, key[idx]))]
    return int(order[(order.size - 1) // 2])


def pick_examples(s: Mapping[str, np.ndarray], kinds: Sequence[str] = KINDS,
                  min_travel: float = 0.02) -> dict[str, int]:
    """One grasp per kind of first contact (:func:`contact_kind`): the grasp with the median
    travel to grasplib's decision among those of its kind that travel at least ``min_travel``
    (a grasp decided at first touch has no trace to compare; sorted by travel, then by
    position in the set; the lower middle one of an even count). A tip contact must also
    break away in grasplib (stuck, then sliding or another contact) where one of its kind
    does. Kinds without such a grasp are left out. Returns ``{kind: index into the set}``."""
    kind = contact_kind(s)
    ran = engine_ran(s)
    y_end = np.asarray(s["grasplib_y_end"], dtype=float)
    stuck = np.asarray(s["grasplib_stuck_y"], dtype=float)
    out = {}
    for k in kinds:
        idx = np.flatnonzero(ran & (kind == k) & (y_end >= min_travel))
        if k == "tip_stick":
            broke = idx[y_end[idx] > stuck[idx] + 1e-9]
            idx = broke if broke.size else idx
        if not idx.size:
            continue
        out[k] = _median_pick(idx, y_end)
    return out


def pick_link1_repeat(s: Mapping[str, np.ndarray]) -> int | None:
    """A link-1 contact to follow with ``Options(link1='repeat')`` (grasplib decides a link-1
    contact at first touch by default, so it has no trace): among the grasps whose first
    contact is on link 1 and whose wrap test fails there, the one with the median offset
    (None if there is none)."""
    idx = np.flatnonzero((contact_kind(s) == "link1") & (np.asarray(s["grasplib_outcome"])
                                                          == Outcome.LINK1_WRAP_FAILED))
    return _median_pick(idx, np.asarray(s["x_c"], float)) if idx.size else None


def pick_breakaway(s: Mapping[str, np.ndarray]) -> int | None:
    """The grasp, among those on which grasplib's two breakaway readings end differently,
    with the median travel to grasplib's decision (None if there is none)."""
    idx = np.flatnonzero(np.asarray(s["grasplib_outcome"]) != np.asarray(
        s["grasplib_continue_outcome"]))
    return _median_pick(idx, np.asarray(s["grasplib_y_end"], float)) if idx.size else None


# --------------------------------------------------------------------------- mechanism


def until(history, y_max: float):
    """The rows of a trace (a :class:`grasplib.History`, as grasplib's and the engines'
    traces are) up to the travel ``y_max``."""
    from dataclasses import fields, replace

    keep = np.asarray(history.y) <= y_max
    return replace(history, **{f.name: np.asarray(getattr(history, f.name))[keep]
                               for f in fields(history)})


def friction_use(history) -> np.ndarray:
    """``|f_T| / f_N`` along a trace (a :class:`grasplib.History` or an engine's; NaN where
    ``f_N <= 0``)."""
    fn = np.asarray(history.f_N, dtype=float)
    ft = np.asarray(history.f_T, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(fn > 0, np.abs(ft) / np.where(fn > 0, fn, 1.0), np.nan)


def slipping_friction_use(history, min_force: float = 1e-3) -> np.ndarray:
    """``|f_T| / f_N`` in the rows of an engine's trace in which its tip moves over the object
    (the engine read the row as ``'tip_slide'``: see :func:`grasplib.engines.read_case`), with
    ``f_N`` above ``min_force`` (``f l / k_T``). A Coulomb contact slides only at ``mu``."""
    use = friction_use(history)
    fn = np.asarray(history.f_N, dtype=float)
    m = (np.asarray(history.case) == "tip_slide") & (fn > min_force) & np.isfinite(use)
    return use[m]


@dataclass
class SlideBranch:
    """The sliding-tip equilibrium followed in the travel from first contact.

    Arrays over ``y`` (``l``): deflections ``theta1``, ``theta2`` (degrees), the contact angle
    ``alpha`` (degrees), ``f_N`` (``f l / k_T``) and ``f_T = sigma mu f_N``. ``consistent`` is
    True where the state is one of a Coulomb slide: ``f_N > 0``, and the tip moves over the
    object in the direction whose friction ``sigma`` assumes (``sigma`` times the change of
    ``alpha`` over the travel is positive). ``converged`` is False from the first travel at
    which the equations could not be solved (the branch ends there).
    """

    sigma: int
    y: np.ndarray
    theta1: np.ndarray
    theta2: np.ndarray
    alpha: np.ndarray
    f_N: np.ndarray
    f_T: np.ndarray
    consistent: np.ndarray
    converged: np.ndarray

    @property
    def consistent_travel(self) -> float:
        """Travel (``l``) over which the branch is a Coulomb slide (the steps between two
        consistent states)."""
        both = self.consistent[1:] & self.consistent[:-1]
        return float(np.sum(np.diff(self.y)[both]))

    @property
    def travel(self) -> float:
        """Travel (``l``) over which the branch was followed."""
        ok = np.flatnonzero(self.converged)
        return float(self.y[ok[-1]]) if ok.size else 0.0


def slide_branch(finger: Finger, r: float, x_c: float, y_max: float, sigma: int,
                 dy: float = 0.002) -> SlideBranch:
    """Follow the sliding tip from first contact, ``y = 0`` to ``y_max``, by continuation.

    Unknowns ``(theta1, theta2, alpha, f_N)``; equations: the tip on the circle (centre at
    ``(x_c, y0 - y)``, ``y0`` grasplib's first-contact height) and the two joint torque
    balances of :func:`grasplib.contact.torque_residuals` with the friction at the limit of the
    cone, ``f_T = sigma mu f_N`` (``sigma`` = +1 or -1; the friction on the finger is
    ``-f_T t``, so ``sigma`` is the sign of the tip's motion over the object in ``alpha``).
    Forces in ``f l / k_T`` as :class:`grasplib.History`. Meant for a first contact at the tip.

    Returns
    -------
    SlideBranch
    """
    from scipy.optimize import root

    from .contact import torque_residuals
    from .geometry import series_stiffness

    if sigma not in (1, -1):
        raise ValueError("sigma must be +1 or -1")
    p1, p2 = math.radians(finger.phi1), math.radians(finger.phi2)
    k1, k2, mu = finger.k_ratio, 1.0, finger.mu
    kt = float(series_stiffness(k1, k2))
    y0 = float(np.asarray(first_contact(p1, p2, r, x_c)[0]))
    tip0 = np.array([math.cos(p1) + math.cos(p1 + p2), math.sin(p1) + math.sin(p1 + p2)])
    a0 = math.atan2(tip0[0] - x_c, -(tip0[1] - y0))  # P = C + r (sin a, -cos a)

    def residual(z, y):
        t1, t2, a, fn = z
        q1, q2 = p1 + t1, p1 + t1 + p2 + t2
        tx, ty = math.cos(q1) + math.cos(q2), math.sin(q1) + math.sin(q2)
        cy = y0 - y
        res1, res2 = torque_residuals(q1, q2, tx, ty, a, fn, sigma * mu * fn, True,
                                      k1, k2, p1, p2)
        return [tx - (x_c + r * math.sin(a)), ty - (cy - r * math.cos(a)), float(res1),
                float(res2)]

    ys = np.arange(0.0, y_max + 0.5 * dy, dy)
    sol = np.full((ys.size, 4), np.nan)
    z = np.array([0.0, 0.0, a0, 0.0])
    ok = np.zeros(ys.size, dtype=bool)
    for i, y in enumerate(ys):
        if i == 0:
            sol[0], ok[0] = z, True
            continue
        guess = z if i < 2 else 2 * sol[i - 1] - sol[i - 2]  # secant predictor
        res = root(residual, guess, args=(y,), tol=1e-12)
        if not res.success or np.max(np.abs(res.x - z)[:2]) > math.radians(5.0):
            break
        z = res.x
        sol[i], ok[i] = z, True
    da = np.gradient(sol[:, 2], ys) if ys.size > 1 else np.zeros(ys.size)
    fn = sol[:, 3]
    consistent = ok & (fn > 0) & (sigma * da > 0)
    consistent[0] = False  # no force at first contact
    return SlideBranch(sigma, ys, np.degrees(sol[:, 0]), np.degrees(sol[:, 1]),
                       np.degrees(sol[:, 2]), fn / kt, sigma * mu * fn / kt, consistent, ok)


# --------------------------------------------------------------------------- convergence


def load_convergence(path) -> tuple[dict[tuple[str, str], dict[str, np.ndarray]], dict]:
    """A file of :func:`grasplib.engines.save_convergence`: ``{(engine, variant): {field:
    array over grasps}}`` (variants with spaces, as :data:`grasplib.engines.VARIANTS`; the
    grasps' ``design``, ``phi1``, ... under the key ``('grasps', '')``) and the provenance."""
    from .sweep import read_npz_cache

    arrays, meta = read_npz_cache(Path(path), "convergence check",
                                  "python -m grasplib engines --convergence")
    out: dict[tuple[str, str], dict[str, np.ndarray]] = {}
    grasps = {}
    for key, value in arrays.items():
        parts = key.split("__")
        if len(parts) == 3:
            e, v, f = parts
            out.setdefault((e, v.replace("_", " ")), {})[f] = value
        else:
            grasps[key] = value
    out["grasps", ""] = grasps
    return out, meta


@dataclass
class ConvergenceRow:
    """What moved in one engine when one setting was changed, against its default settings.

    Over ``n`` grasps: outcomes changed, success/failure verdicts changed, the largest change
    of the travel to the decision (``l``), of the peak force relative to the default's (where
    both are positive: over all grasps, and the median and largest over the grasps that
    succeed in both, the ones a mean peak force is taken over) and of the tip's travel on the
    object at half grasplib's stuck travel (``l``, where both are numbers), the number of
    stuck tips whose verdict kept/let go (:data:`KEEP_TOL`) changed, and the CPU time relative
    to the default's.
    """

    engine: str
    variant: str
    n: int
    outcome_changed: int
    success_changed: int
    max_dy_end: float
    max_rel_force: float
    med_rel_force_success: float
    max_rel_force_success: float
    max_tip_moved: float
    kept_changed: int
    cpu_ratio: float


def _max_abs(a: np.ndarray) -> float:
    a = a[np.isfinite(a)]
    return float(np.max(np.abs(a))) if a.size else math.nan


def convergence_table(conv: Mapping[tuple[str, str], Mapping[str, np.ndarray]]
                      ) -> list[ConvergenceRow]:
    """One :class:`ConvergenceRow` per engine and variant of a :func:`load_convergence`
    result (or of :func:`grasplib.engines.convergence`), the default settings left out."""
    rows = []
    for (e, v), r in conv.items():
        if e == "grasps" or v == "default":
            continue
        d = conv[e, "default"]
        f0, f1 = np.asarray(d["max_force"], float), np.asarray(r["max_force"], float)
        both = (f0 > 0) & (f1 > 0)
        rel = np.where(both, (f1 - f0) / np.where(both, f0, 1.0), np.nan)
        won = both & np.asarray(d["success"], bool) & np.asarray(r["success"], bool)
        m0 = np.asarray(d["tip_moved_half"], float)
        m1 = np.asarray(r["tip_moved_half"], float)
        tips = np.isfinite(m0) & np.isfinite(m1)
        cpu0 = float(np.sum(d["cpu"]))
        rows.append(ConvergenceRow(
            e, v, int(np.asarray(d["outcome"]).size),
            int(np.sum(np.asarray(r["outcome"]) != np.asarray(d["outcome"]))),
            int(np.sum(np.asarray(r["success"]) != np.asarray(d["success"]))),
            _max_abs(np.asarray(r["y_end"], float) - np.asarray(d["y_end"], float)),
            _max_abs(rel),
            float(np.median(np.abs(rel[won]))) if won.any() else math.nan,
            _max_abs(rel[won]),
            _max_abs(m1 - m0),
            int(np.sum(tips & ((m0 < KEEP_TOL) != (m1 < KEEP_TOL)))),
            float(np.sum(r["cpu"])) / cpu0 if cpu0 > 0 else math.nan))
    return rows


# --------------------------------------------------------------------------- scorecard


def scorecard_claims(s: Mapping[str, np.ndarray] | None, names: Sequence[str] = ENGINES,
                     where: str = "sec-so-agreement"):
    """The scorecard's rows "success/failure agrees with <engine> on N of M grasps".

    One :class:`grasplib.studies.Claim` per engine: ``reproduced`` where the engine judges at
    least :data:`AGREE_BAR` of the grasps that touch the finger as grasplib does, else
    ``differs``; ``no data`` for every engine when ``s`` is None (no set file).
    """
    from .studies import Claim

    claims = []
    for name in names:
        statement = (f"success/failure agrees with {ENGINE_NAMES.get(name, name)} (physics "
                     "engine, designed set)")
        if s is None or f"{name}_success" not in s:
            claims.append(Claim("second opinion", statement, "(set not computed)", "-",
                                "no data", where))
            continue
        n, m = success_agreement(s, name)
        status = "reproduced" if m and n / m >= AGREE_BAR else "differs"
        claims.append(Claim("second opinion", statement,
                            f"on {n} of {m} grasps ({100 * n / m:.1f} %)" if m else "0 grasps",
                            "-", status, where))
    return claims
