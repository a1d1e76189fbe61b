"""Numerical trust in the reported forces: continuity, convergence, reference agreement.

Each test draws a fixed random sample of grasps (seeded) and runs it as one batch. A failure
lists every offending grasp as ``(phi1, phi2, k_ratio, r, x_c)``, which
``simulate(Finger(phi1, phi2, k_ratio), r, x_c)`` reproduces.
"""

from __future__ import annotations

import numpy as np
import pytest

from grasplib import Finger, Options, grasp_range, simulate, simulate_batch
from grasplib.reference import reference_simulate
from grasplib.simulate import OUTCOMES
from grasplib.sweep import batch_ranges

MU = 2.0
DEFAULT = Options()
#: every numerical setting four times finer
REFINED = DEFAULT.refined(4)


def _sample(seed: int, n_any: int, n_straight: int = 0, n_stick: int = 0) -> dict:
    """Random grasps: ``n_any`` with phi1, phi2 uniform in [0, 90] deg, ``n_straight`` with
    phi2 in [0, 15] deg (nearly straight fingers), ``n_stick`` with k_ratio 0.1 and phi2 in
    [45, 90] deg (the tip sticks); k_ratio in {0.1, 1, 10}, r in {0.1, 0.5, 0.9}, x_c uniform
    in [0, x_box + r] (in [0, r] where the finger's rest tip lies further back than that)."""
    rng = np.random.default_rng(seed)
    n = n_any + n_straight + n_stick
    p1 = rng.uniform(0.0, 90.0, n)
    p2 = np.concatenate([rng.uniform(0.0, 90.0, n_any), rng.uniform(0.0, 15.0, n_straight),
                         rng.uniform(45.0, 90.0, n_stick)])
    k = np.concatenate([rng.choice([0.1, 1.0, 10.0], n_any + n_straight), np.full(n_stick, 0.1)])
    r = rng.choice([0.1, 0.5, 0.9], n)
    x_box = np.cos(np.radians(p1)) + np.cos(np.radians(p1 + p2))
    x = rng.uniform(0.0, 1.0, n) * np.maximum(x_box + r, r)
    return {"p1": p1, "p2": p2, "k": k, "r": r, "x": x}


def _run(s: dict, **kw):
    return simulate_batch(s["p1"], s["p2"], s["k"], MU, s["r"], s["x"], **kw)


def _label(s: dict, i: int) -> str:
    return (f"({s['p1'][i]!r}, {s['p2'][i]!r}, {s['k'][i]!r}, {s['r'][i]!r}, "
            f"{s['x'][i]!r})")


def _close(a, b, rel, floor):
    """Elementwise |a - b| <= max(rel |b|, floor); two NaNs count as equal."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    with np.errstate(invalid="ignore"):
        ok = np.abs(a - b) <= np.maximum(rel * np.abs(b), floor)
    return ok | (np.isnan(a) & np.isnan(b))


# -- 1 and 6: the recorded histories of a broad sample ----------------------------------------


@pytest.fixture(scope="module")
def recorded():
    s = _sample(0, 300, 200)
    return s, _run(s, record=True)


def test_ordinary_steps_stay_on_the_branch(recorded):
    """Between two ordinary steps of one contact case the state moves by at most the
    continuation guard: a larger move is a jump to another equilibrium branch, which must be
    rejected (or, if it persists, located and logged as an event).

    The guard (``Options.max_turn_deg``) bounds the change of each *link* angle,
    ``q1 = phi1 + theta1`` and ``q2 = q1 + phi2 + theta2``, and of the contact angle on the
    object; the joint-2 deflection ``theta2 = q2 - q1 - phi2`` may therefore change by up to
    twice the guard in one step (it does: a stuck tip turns the two links in opposite senses).
    """
    s, res = recorded
    turn = DEFAULT.max_turn_deg
    bad, n_pairs = [], 0
    worst = dict.fromkeys(("theta1", "q2", "alpha", "theta2"), 0.0)
    for i, h in enumerate(res.history):
        ordinary = (h.event[1:] == "none") & (h.event[:-1] == "none") & (h.case[1:] == h.case[:-1])
        if not ordinary.any():
            continue
        n_pairs += int(ordinary.sum())
        q1 = s["p1"][i] + h.theta1
        q2 = q1 + s["p2"][i] + h.theta2
        da = np.abs((np.diff(h.alpha) + 180.0) % 360.0 - 180.0)
        moves = {
            "theta1": np.abs(np.diff(q1))[ordinary],
            "q2": np.abs(np.diff(q2))[ordinary],
            "alpha": np.nan_to_num(da[ordinary], nan=0.0),
            "theta2": np.abs(np.diff(h.theta2))[ordinary],
        }
        for key, m in moves.items():
            worst[key] = max(worst[key], float(m.max()))
        limits = {"theta1": turn, "q2": turn, "alpha": turn, "theta2": 2.0 * turn}
        over = {k: float(m.max()) for k, m in moves.items() if m.max() > limits[k] + 1e-9}
        if over:
            bad.append(f"{_label(s, i)}: {over}")
    assert n_pairs > 10_000  # the sample exercises the continuation
    assert not bad, (f"{len(bad)} grasps leave their branch in an ordinary step (largest "
                     f"moves {worst}):\n" + "\n".join(bad))


def test_every_fold_is_followed_by_a_recorded_state(recorded):
    s, res = recorded
    names = res.outcome_names()
    n_folds, bad = 0, []
    for i, h in enumerate(res.history):
        for key in ("theta1", "theta2", "f_R"):
            if not np.all(np.isfinite(getattr(h, key))):
                bad.append(f"{_label(s, i)}: non-finite {key} in the history")
        for j in np.nonzero(h.event == "fold")[0]:
            n_folds += 1
            if names[i] == "running":
                bad.append(f"{_label(s, i)}: fold at y={h.y[j]:.6f} left the grasp undecided")
            if j + 1 < len(h) and not h.y[j + 1] >= h.y[j]:
                bad.append(f"{_label(s, i)}: the state after the fold goes back in travel")
    assert n_folds >= 1  # the sample contains folds of the link-2 branch
    assert not bad, "\n".join(bad)
    live = (names != "solver_failure") & (names != "friction_lock")  # no peak there, by design
    for key in ("max_force", "max_force_free"):
        f = getattr(res, key)
        nf = np.nonzero(live & ~np.isfinite(f))[0]
        assert nf.size == 0, f"non-finite {key}:\n" + "\n".join(
            f"{_label(s, i)} {names[i]}: {f[i]}" for i in nf)
        assert np.all(f[live] >= 0.0)


# -- 2: the straight finger that used to switch branch ---------------------------------------


def test_straight_finger_small_object_keeps_its_branch():
    # 0.2403: the same reading computed by an independent fixed-step implementation (fine step)
    gr = grasp_range(Finger(45, 0, 0.1, MU), 0.1)
    assert gr.mean_force < 1.0
    assert gr.mean_force == pytest.approx(0.2403, rel=0.03)
    g = simulate(Finger(45, 0, 0.1, MU), 0.1, 0.96)
    assert np.max(np.abs(g.history.theta2)) < 1.0
    assert g.max_force < 2.0


# -- 3: convergence in the numerical settings ----------------------------------------------------

TABLE_DESIGNS = [(25, 45), (40, 45), (5, 0), (45, 45), (5, 85), (45, 0), (25, 40), (40, 43.86)]
RADII = (0.1, 0.5, 0.9)


def test_grasp_ranges_converged_in_the_numerical_settings():
    fingers = [Finger(p1, p2, 0.1, MU) for p1, p2 in TABLE_DESIGNS for _ in RADII]
    radii = [r for _ in TABLE_DESIGNS for r in RADII]
    coarse = batch_ranges(fingers, radii)
    fine = batch_ranges(fingers, radii, options=REFINED)
    bad = []
    for f, r, a, b in zip(fingers, radii, coarse, fine, strict=True):
        cell = f"({f.phi1}, {f.phi2}) r={r}"
        if a.x_c_max != b.x_c_max:
            bad.append(f"{cell}: x_c_max {a.x_c_max} vs refined {b.x_c_max}")
        for key in ("mean_force", "mean_force_free"):
            va, vb = getattr(a, key), getattr(b, key)
            if not _close(va, vb, 0.01, 0.005):
                bad.append(f"{cell}: {key} {va:.6g} vs refined {vb:.6g}")
    assert not bad, "\n".join(bad)


def test_single_grasps_converged_in_the_numerical_settings():
    s = _sample(1, 150, 75, 75)
    a, b = _run(s), _run(s, options=REFINED)
    na, nb = a.outcome_names(), b.outcome_names()
    # the sample visits the stuck tip (its peak differs from the after-breakaway peak)
    assert np.sum(a.max_force > 1.001 * a.max_force_free) >= 30
    same = na == nb
    close = _close(a.max_force, b.max_force, 0.01, 1e-3)
    close_free = _close(a.max_force_free, b.max_force_free, 0.01, 1e-3)
    bad = [f"{_label(s, i)}: {na[i]} {a.max_force[i]:.6g} (free {a.max_force_free[i]:.6g})"
           f" vs refined {nb[i]} {b.max_force[i]:.6g} (free {b.max_force_free[i]:.6g})"
           for i in np.nonzero(~(same & close & close_free))[0]]
    assert not bad, (f"{len(bad)} of {na.size} grasps change with refined settings:\n"
                     + "\n".join(bad))


# -- 4: agreement with the independent fixed-step implementation -------------------------------

# Thresholds: on this sample the engine agrees with reference_simulate(dy=0.0005) on every
# success decision, and on every peak force above the 1e-3 floor to 0.83 % (the reference
# oversteps events, an O(dy) force error of up to about 1 %; the engine's own settings error
# is below 0.02 %). Most successes are link-1 wraps of a centred object with zero peak force,
# so the force rate is taken over the grasps whose force is above the floor: forces off by a
# few per cent, or a mis-classified family of grasps, fail.
REF_DY = 0.0005
MIN_OUTCOME_AGREEMENT = 0.98
MIN_FORCE_AGREEMENT = 0.97


def test_agreement_with_the_reference_implementation():
    s = _sample(2, 180, 120)
    res = _run(s)
    names = res.outcome_names()
    ref = [reference_simulate(s["p1"][i], s["p2"][i], s["k"][i], MU, s["r"][i], s["x"][i],
                              dy=REF_DY) for i in range(names.size)]
    r_success = np.array([d["success"] for d in ref])
    r_force = np.array([d["max_force"] for d in ref])
    differs = res.success != r_success
    both = res.success & r_success
    # where both forces are below the floor they agree by definition: not counted
    judged = both & (np.maximum(res.max_force, r_force) > 1e-3)
    off = both & ~_close(res.max_force, r_force, 0.01, 1e-3)
    lines = [f"{_label(s, i)}: engine {names[i]} {res.max_force[i]:.6g}, reference "
             f"{ref[i]['outcome']} {r_force[i]:.6g} {ref[i]['cases']}"
             for i in np.nonzero(differs | off)[0]]
    rel = np.abs(res.max_force - r_force)[judged] / r_force[judged]
    outcome_rate = 1.0 - differs.mean()
    force_rate = 1.0 - off.sum() / max(judged.sum(), 1)
    report = (f"success agreement {outcome_rate:.3f} ({differs.sum()} of {names.size} differ); "
              f"force agreement {force_rate:.3f} ({off.sum()} of {judged.sum()} successes with "
              f"a force above 1e-3 off by > 1 %, largest relative difference "
              f"{rel.max(initial=0.0):.2%}):\n" + "\n".join(lines))
    print(report)
    assert judged.sum() >= 15, report  # enough loaded successes to judge the forces
    assert outcome_rate >= MIN_OUTCOME_AGREEMENT, report
    assert force_rate >= MIN_FORCE_AGREEMENT, report


# -- 5: the magnitude of the stiffnesses is normalised out --------------------------------------


#: grasps (phi1, phi2, k_ratio, r, x_c) whose default steps once crossed a fold: onto the
#: unstable half of a link-2 branch (a peak 17 % high), or onto a friction-locked branch (a
#: lock that the finer settings do not find)
FOLD_CROSSINGS = [(45.0, 0.0, 1.0, 0.1, 1.34), (45.0, 5.0, 10.0, 0.1, 0.89),
                  (75.0, 0.0, 10.0, 0.1, 0.37), (30.0, 10.0, 10.0, 0.5, 1.05)]


def test_default_steps_do_not_cross_folds():
    """A step that bends away from the secant prediction is no continuation: with the default
    settings these grasps end as with settings four times finer, with the same peak force."""
    s = {k: np.array(v) for k, v in zip(("p1", "p2", "k", "r", "x"), zip(*FOLD_CROSSINGS,
                                                                     strict=True), strict=True)}
    a, b = _run(s), _run(s, options=REFINED)
    names_a, names_b = a.outcome_names(), b.outcome_names()
    bad = [_label(s, i) for i in range(len(FOLD_CROSSINGS)) if names_a[i] != names_b[i]
           or not _close(a.max_force[i], b.max_force[i], 1e-3, 1e-9)]
    assert not bad, f"default and refined differ on {bad}"
    assert "friction_lock" not in set(names_a)


def test_the_onset_decides_whether_the_tip_sticks():
    """The stuck tip's friction ratio starts at 2.01 > mu here and is back inside the cone,
    1.99, a first step (1e-3 l) later: the tip slips at the onset whatever the first step, and
    the peak is that of the slipped finger (9.069; sticking to the limit gave 12.25)."""
    f = Finger(55.04217573346393, 8.078916801506384, 10.0, MU)
    runs = [simulate(f, 0.5, 0.7343548346349449, options=Options(first_step=h))
            for h in (1e-3, 2.5e-4, 1e-4)]
    for g in runs:
        assert g.history.event[0] == "slip" and g.history.y[0] < 1e-7
        assert g.max_force == pytest.approx(runs[-1].max_force, rel=1e-6)
        assert g.max_force == pytest.approx(g.max_force_free)  # nothing while stuck
    # a tip pulled off at the onset is not probed: it leaves the object as before
    g = simulate(Finger(20.0, 76.7849955075022, 0.1, MU, length=1.2172133064636186), 0.9, 0.1)
    assert g.outcome == "link1_wrap" and g.max_force < 1e-12


def test_flat_finger_pushed_down_at_the_tip_is_at_the_limit():
    """phi1 = 0: link 1 starts flat, so a tip contact that turns it down (the stuck tip would
    pull, or slip) ends at the deflection limit at once, whatever the event tolerance. (Before,
    the pull won over the limit and the outcome, 'outside' or a link-1 wrap, depended on
    whether the located event lay below 1e-9 l.)"""
    s = {"p1": np.zeros(3), "p2": np.array([75.0, 85.0, 90.0]), "k": np.full(3, 0.1),
         "r": np.full(3, 0.5), "x": np.array([0.8, 0.7, 0.6])}
    for opts in (DEFAULT, REFINED):
        names = _run(s, options=opts).outcome_names()
        assert list(names) == ["deflection_limit"] * 3, (opts, names)
    flat = [Finger(0.0, b, 0.1, MU) for b in (75.0, 85.0, 90.0)]
    assert ([g.x_c_max for g in batch_ranges(flat, [0.5] * 3)]
            == [g.x_c_max for g in batch_ranges(flat, [0.5] * 3, options=REFINED)])


def test_stiffness_magnitude_changes_nothing():
    s = _sample(3, 150, 50)
    base = _run(s)
    bad = []
    for k1 in (1e-3, 1.0, 10.0, 1e3):
        other = _run(s, k1=k1)
        for i in np.nonzero(other.outcome != base.outcome)[0]:
            bad.append(f"k1={k1} {_label(s, i)}: {other.outcome_names()[i]} "
                       f"vs {base.outcome_names()[i]}")
        for key in ("max_force", "max_force_free"):
            fa, fb = getattr(other, key), getattr(base, key)
            for i in np.nonzero(~_close(fa, fb, 1e-6, 1e-12))[0]:
                bad.append(f"k1={k1} {_label(s, i)}: {key} {fa[i]!r} vs {fb[i]!r}")
    assert not bad, "\n".join(bad)
    # the former bug case: an absolute k1 changed the peak force
    a = simulate(Finger(25, 60, 0.1, MU, k1=10), 0.5, 0.75)
    b = simulate(Finger(25, 60, 0.1, MU), 0.5, 0.75)
    assert a.outcome == b.outcome
    assert a.max_force == pytest.approx(b.max_force, rel=1e-6)


def test_table2_forces_converged_in_the_numerical_settings():
    """Table 2 (lengths and forces in units of x_box): the same cells with refined numerics."""
    from grasplib.studies import table_rows_batch

    names = ["A", "B", "A*", "B*"]
    coarse = table_rows_batch("table2", names)
    fine = table_rows_batch("table2", names, options=REFINED)
    bad = [(a.config, a.r, a.measure, a.ours, b.ours) for a, b in zip(coarse, fine, strict=True)
           if not (np.isnan(a.ours) and np.isnan(b.ours))
           and not abs(a.ours - b.ours) <= 0.01 * max(abs(b.ours), 0.5)]
    assert not bad, bad


def test_friction_lock_is_an_outcome_not_a_force():
    """A straight finger whose link-2 contact runs into joint 2 with joint 2 opened to the lock
    angle -atan(1/mu): the normal force diverges; the grasp stalls and reports no peak."""
    g = simulate(Finger(60, 0, 0.1), 0.1, 0.95)
    assert g.outcome == "friction_lock"
    assert np.isnan(g.max_force)
    i = int(np.nonzero(g.history.event == "lock")[0][0])
    gamma = g.history.theta2[i]  # phi2 = 0
    assert abs(gamma - np.degrees(-np.arctan(1.0 / MU))) < 0.1
    old = simulate(Finger(60, 0, 0.1), 0.1, 0.95, Options(lock="separate"))
    assert old.outcome != "friction_lock"


def test_static_friction_holds_the_tip_longer():
    """A stuck tip that may hold up to 1.5 mu breaks away later; the default (1) is the
    single-coefficient model; a static coefficient below the kinetic one is refused."""
    f = Finger(40, 45, 0.1)
    base = simulate(f, 0.9, 0.42)
    assert simulate(f, 0.9, 0.42, Options(static_friction=1.0)).max_force == base.max_force

    def stuck_until(g):
        return g.history.y[g.history.case == "tip_stick"].max()

    held = simulate(f, 0.9, 0.42, Options(static_friction=1.5))
    assert stuck_until(held) > stuck_until(base) + 0.01
    assert held.max_force > base.max_force
    with pytest.raises(ValueError, match="static_friction"):
        Options(static_friction=0.5)


def test_shipped_sweeps_have_almost_no_solver_failures():
    """At most 0.01 % of the grasps of each shipped sweep end in solver failure."""
    from grasplib.sweep import load_sweep

    for name in ("length", "width"):
        sw = load_sweep(name, recompute=False)
        played = sw["outcome"] >= 0
        share = (sw["outcome"] == OUTCOMES.index("solver_failure")).sum() / played.sum()
        assert share <= 1e-4, f"{name}: {100 * share:.3f} % solver failures"


def test_reference_agreement_on_a_straight_design():
    """The book's independent check on a small grid: every verdict agrees and the extrapolated
    reference forces lie within 1 % (without extrapolation they do not: O(dy) error)."""
    from grasplib.forces import reference_agreement

    a = reference_agreement((45,), (0,), (0.1,), (0.5, 0.9), dx=0.1)
    assert a["n"] == 20 + 24  # x_c = 0 .. x_box + r with x_box = 2 cos 45 deg
    assert not a["differ"], a["differ"]
    assert a["judged"] >= 4 and not a["off"], a["off"]
    raw = reference_agreement((45,), (0,), (0.1,), (0.5, 0.9), dx=0.1, extrapolate=False)
    assert raw["max_rel"] > a["max_rel"]
