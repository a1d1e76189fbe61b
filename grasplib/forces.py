"""The force half of the reproduction: readings of the peak force, the friction lock and the
grasps the engine cannot finish. Analysis only (no plotting); the chapter "Forces" draws it.

Three questions are answered here, each from runs of :mod:`grasplib`:

* **Which reading of the peak force?** The paper averages, over the grasp range, the peak
  resultant contact force of each grasp. Where the tip sticks, the peak comes just before
  breakaway; :func:`force_readings` puts the whole-grasp peak (the default) and the peak after
  breakaway (the stuck phase left out) beside the published numbers.
* **Does the physical path reach the friction lock?** :func:`lock_scan` follows grasps and
  measures how close their link-2 contacts near joint 2 come to the locking joint-2 angle
  (:func:`lock_gamma_deg`).
* **Why do grasps end in solver failure?** :func:`failure_causes` re-runs them and sorts them
  by the state the engine could not continue.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence

import numpy as np

from .geometry import Finger, n_offsets
from .simulate import O_SOLVER_FAILURE, OUTCOMES, Options, simulate_batch
from .sweep import Sweep, batch_ranges
from .tables import CONFIGURATIONS, PUBLISHED, RADII

__all__ = [
    "READINGS",
    "force_readings",
    "reading_scores",
    "static_friction_scan",
    "reference_agreement",
    "lock_gamma_deg",
    "lock_scan",
    "FAILURE_CAUSES",
    "failure_causes",
    "sticking_share",
    "outcome_count",
]

#: Readings of the per-grasp peak force compared with the paper.
READINGS = {
    "whole": "peak over the whole grasp, stuck tip included (default)",
    "free": "peak after breakaway (stuck-tip states left out)",
}


def force_readings(tables: Sequence[str] = ("table4",),
                   options: Options | None = None) -> list[dict]:
    """Mean forces of the published table cells under every reading, beside the paper's.

    Table 4 (designs A-F; its rows A and B repeat Table 3) is normalised by the link length
    (``k1/k2 = 0.1``, ``mu = 2``): 18 cells. Returns one
    dict per cell: ``table, config, phi1, phi2, r, x_c_max, paper`` and one entry per key of
    :data:`READINGS` (``f_R l / k_T``).
    """
    cells = [(t, name, r) for t in tables for name in PUBLISHED.get(t, {}) for r in RADII]
    fingers = [Finger(*CONFIGURATIONS[name], k_ratio=0.1, mu=2.0) for _, name, _ in cells]
    ranges = batch_ranges(fingers, [r for *_, r in cells], options=options)
    rows = []
    for (table, name, r), gr in zip(cells, ranges, strict=True):
        paper = PUBLISHED[table][name][1][RADII.index(r)]
        rows.append({"table": table, "config": name, "phi1": gr.finger.phi1,
                     "phi2": gr.finger.phi2, "r": r, "x_c_max": gr.x_c_max, "paper": paper,
                     "whole": gr.mean_force, "free": gr.mean_force_free})
    return rows


def reading_scores(rows: Sequence[dict]) -> dict[str, float]:
    """Mean ``|ours - paper|`` of every reading over the cells with a published value.

    Our values are rounded to two decimals first, as the paper prints them.
    """
    out = {}
    for key in READINGS:
        d = [abs(round(row[key], 2) - row["paper"]) for row in rows
             if row["paper"] is not None and math.isfinite(row[key])]
        out[key] = float(np.mean(d)) if d else math.nan
    return out


def static_friction_scan(ratios: Sequence[float] = (1.0, 1.25, 1.5, 2.0, 3.0),
                         tables: Sequence[str] = ("table4",)) -> list[dict]:
    """The Table 4 comparison with a stuck tip that holds more than the sliding friction.

    For each ratio ``mu_s / mu`` (``Options.static_friction``) the cells are recomputed and
    scored: ``ratio``, ``whole`` and ``free`` (mean ``|ours - paper|`` of the force readings,
    as :func:`reading_scores`), ``range`` (the same for ``x_c_max``) and ``rows`` (the cells,
    as :func:`force_readings`).
    """
    out = []
    for ratio in ratios:
        rows = force_readings(tables, options=Options(static_friction=float(ratio)))
        scores = reading_scores(rows)
        ranges = [abs(round(row["x_c_max"], 2) - PUBLISHED[row["table"]][row["config"]][0][
            RADII.index(row["r"])]) for row in rows]
        out.append({"ratio": float(ratio), **scores, "range": float(np.mean(ranges)),
                    "rows": rows})
    return out


def reference_agreement(phi1: Sequence[float], phi2: Sequence[float],
                        k_ratios: Sequence[float] = (0.1, 1.0, 10.0),
                        radii: Sequence[float] = RADII, *, mu: float = 2.0, dx: float = 0.1,
                        dy: float = 0.0005, rel: float = 0.01,
                        extrapolate: bool = True) -> dict:
    """Every grasp of a design grid run by the engine and by :mod:`grasplib.reference`.

    The grid is ``phi1 x phi2 x k_ratios x radii`` (degrees, ``l = 1``), each design at the
    offsets ``x_c = 0, dx, ...`` up to ``x_box + r``; the reference steps the travel by ``dy``.
    Its peak force has an error of order ``dy`` (it oversteps the events); with
    ``extrapolate`` the reference force is the Richardson extrapolation from ``dy`` and
    ``4 dy`` (``f(dy) + (f(dy) - f(4 dy)) / 3``), which removes that first-order error.

    Returns
    -------
    dict
        ``n`` grasps; ``differ``: one dict per grasp whose success verdicts differ
        (``phi1, phi2, k_ratio, r, x_c, engine, reference``: outcome names); ``judged``: grasps
        both call successes with a peak force above 1e-3; ``off``: those whose peak forces
        differ by more than ``rel`` (relative), as dicts with both forces; ``max_rel``: the
        largest relative force difference among ``judged``.
    """
    from .reference import reference_simulate

    rows = []
    for p1 in phi1:
        for p2 in phi2:
            x_box = math.cos(math.radians(p1)) + math.cos(math.radians(p1 + p2))
            for k in k_ratios:
                for r in radii:
                    n = int(n_offsets(max(x_box, 0.0), r, dx))
                    rows += [(p1, p2, k, r, round(i * dx, 12)) for i in range(n)]
    a = np.array(rows, dtype=float).reshape(-1, 5)
    res = simulate_batch(a[:, 0], a[:, 1], a[:, 2], mu, a[:, 3], a[:, 4])
    names = res.outcome_names()
    ref = [reference_simulate(*row[:3], mu, row[3], row[4], dy=dy) for row in rows]
    r_success = np.array([d["success"] for d in ref], dtype=bool)
    r_force = np.array([d["max_force"] for d in ref], dtype=float)
    if extrapolate:
        # the fixed-step peak converges linearly in dy: Richardson from dy and 4 dy
        for i in np.nonzero(res.success & r_success)[0]:
            coarse = reference_simulate(*rows[i][:3], mu, rows[i][3], rows[i][4], dy=4 * dy)
            r_force[i] += (r_force[i] - coarse["max_force"]) / 3.0

    def grasp(i):
        return dict(zip(("phi1", "phi2", "k_ratio", "r", "x_c"), rows[i], strict=True))

    differ = [{**grasp(i), "engine": str(names[i]), "reference": ref[i]["outcome"]}
              for i in np.nonzero(res.success != r_success)[0]]
    both = res.success & r_success
    judged = both & (np.maximum(res.max_force, r_force) > 1e-3)
    with np.errstate(invalid="ignore", divide="ignore"):
        d = np.abs(res.max_force - r_force) / np.maximum(r_force, 1e-3)
    off = [{**grasp(i), "engine": float(res.max_force[i]), "reference": float(r_force[i])}
           for i in np.nonzero(judged & (d > rel))[0]]
    return {"n": len(rows), "differ": differ, "judged": int(judged.sum()), "off": off,
            "max_rel": float(d[judged].max(initial=0.0))}


def lock_gamma_deg(mu: float) -> float:
    """Joint-2 angle ``gamma`` (degrees) at which a link-2 contact at joint 2 locks.

    With kinetic friction along link 2 towards joint 2, a contact at distance ``s`` from it
    needs ``f_N = -k2 theta2 / s`` and ``k1 theta1 = -f_N (l (cos gamma + mu sin gamma) + s)``.
    As ``s -> 0`` with ``theta2 != 0`` the normal force diverges, which joint 1 can balance only
    if ``cos gamma + mu sin gamma -> 0``: the resultant then runs along link 1 through the base.
    That is ``gamma = -atan(1 / mu)``.
    """
    return -math.degrees(math.atan(1.0 / mu))


def lock_scan(phi1: Sequence[float], phi2: Sequence[float], k_ratio: Sequence[float],
              radii: Sequence[float], *, mu: float = 2.0, dx: float = 0.02,
              near: float = 0.05, options: Options | None = None) -> dict:
    """How close do link-2 contacts near joint 2 come to the friction lock?

    Simulates every grasp of the grid (offsets ``0, dx, ... <= x_box + r``) with its history
    and, over all recorded link-2 states whose contact lies within ``near`` (link lengths) of
    joint 2, takes the distance ``|gamma - gamma_lock|`` in degrees. Returns ``n_grasps``,
    ``n_states`` (such states), ``min_distance_deg``, ``reached`` (grasps closer than 1 deg)
    and ``closest`` (``phi1, phi2, k_ratio, r, x_c`` of the closest approach).
    """
    g_lock = lock_gamma_deg(mu)
    best, closest, n_grasps, n_states, reached = math.inf, None, 0, 0, 0
    for k in k_ratio:
        for r in radii:
            grid = [(p1, p2) for p1 in phi1 for p2 in phi2]
            p1s, p2s, xs = [], [], []
            for p1, p2 in grid:
                f = Finger(p1, p2, k, mu)
                n = int(n_offsets(f.x_box, r, dx))
                p1s += [p1] * n
                p2s += [p2] * n
                xs += list(np.arange(n) * dx)
            res = simulate_batch(p1s, p2s, k, mu, r, xs, options=options, record=True)
            n_grasps += len(xs)
            for i, h in enumerate(res.history):
                on2 = h.case == "link2"
                if not on2.any():
                    continue
                q1 = np.radians(p1s[i] + h.theta1[on2])
                s = np.hypot(h.contact[on2, 0] - np.cos(q1), h.contact[on2, 1] - np.sin(q1))
                gamma = p2s[i] + h.theta2[on2]
                d = np.abs(gamma - g_lock)[s < near]
                if d.size:
                    n_states += d.size
                    reached += bool(d.min() < 1.0)
                    if d.min() < best:
                        best, closest = float(d.min()), (p1s[i], p2s[i], k, r, xs[i])
    return {"n_grasps": n_grasps, "n_states": n_states, "min_distance_deg": best,
            "reached": reached, "closest": closest, "gamma_lock_deg": g_lock}


#: Causes of a solver failure, by the state the engine could not continue from.
FAILURE_CAUSES = {
    "fold": "a fold of the equilibrium branch after which the snap finds no state",
    "cycle": "the contact keeps changing between states with no travel in between",
    "other": "an equilibrium lost for another reason",
}


def failure_causes(sweep: Sweep, options: Options | None = None) -> dict:
    """Re-run every grasp of a sweep that ended in ``solver_failure`` and sort it by cause.

    Returns ``total`` (grasps in the sweep), ``failures``, ``by_cause`` (counts, keys of
    :data:`FAILURE_CAUSES`) and ``by_k_ratio`` (counts).
    """
    ax, out = sweep.axes, sweep.data["outcome"]
    second = "phi2" if "phi2" in ax else "aspect"
    idx = np.argwhere(out == O_SOLVER_FAILURE)
    total = int((out >= 0).sum())
    causes: Counter = Counter()
    by_k: Counter = Counter(float(ax["k_ratio"][i]) for i in idx[:, 0])
    if idx.size:
        k = ax["k_ratio"][idx[:, 0]]
        r = ax["r"][idx[:, 1]]
        p1 = ax["phi1"][idx[:, 2]]
        p2 = sweep.data["phi2"][idx[:, 2], idx[:, 3]] if second == "aspect" \
            else ax["phi2"][idx[:, 3]]
        length = 1.0 if second == "phi2" else sweep.data["length"][idx[:, 2], idx[:, 3]]
        x = ax["x_c"][idx[:, 4]]
        mu = float(sweep.meta.get("inputs", {}).get("mu", 2.0))
        res = simulate_batch(p1, p2, k, mu, r, x, length=length, options=options,
                             record=True)
        for h in res.history:
            events = [e for e in h.event if e != "none"]
            if len(events) > 40:
                causes["cycle"] += 1
            elif events and events[-1] == "fold":
                causes["fold"] += 1
            else:
                causes["other"] += 1
    return {"total": total, "failures": int(len(idx)), "by_cause": dict(causes),
            "by_k_ratio": dict(by_k)}


def sticking_share(sweep: Sweep, factor: float = 2.0) -> np.ndarray:
    """Configurations whose mean force is set by the stuck tip.

    True where the whole-grasp mean force exceeds ``factor`` times the after-breakaway mean
    (shape ``(k_ratio, r, phi1, second)``; False where there is no grasp range).
    """
    whole, free = sweep["mean_force"], sweep["mean_force_free"]
    with np.errstate(invalid="ignore"):
        return np.isfinite(whole) & (whole > factor * np.maximum(free, 1e-12))


def outcome_count(sweep: Sweep, outcome: str) -> int:
    """Number of grasps of a sweep that ended with ``outcome`` (a name of
    :data:`grasplib.simulate.OUTCOMES`)."""
    if outcome not in OUTCOMES:
        raise ValueError(f"outcome must be one of {OUTCOMES}, got {outcome!r}")
    return int((sweep.data["outcome"] == OUTCOMES.index(outcome)).sum())
