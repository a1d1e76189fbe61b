"""The second opinion's analysis (grasplib/second_opinion.py) on small sets with known answers.

The sets are built here, field by field as :func:`grasplib.engines.run_set` writes them, so
that no engine is needed; one test checks the per-design measures against
:func:`grasplib.grasp_range` itself, and one the sliding-tip branch against grasplib's slide.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from grasplib import Finger, Options, grasp_range, simulate
from grasplib import second_opinion as so
from grasplib.codes import ContactKind, Outcome
from grasplib.sweep import range_measures

READINGS = so.READINGS


def make_set(rows):
    """A set from rows ``(design, k, r, x_c, {reading: (outcome, first, y_end, force, free,
    stuck_y, tip_moved_half)})``; readings left out of a row copy grasplib's entry."""
    out = {"design": np.array([r[0] for r in rows]),
           **{k: np.array([r[j] for r in rows], dtype=float)
              for j, k in ((1, "k_ratio"), (2, "r"), (3, "x_c"))},
           "phi1": np.full(len(rows), 25.0), "phi2": np.full(len(rows), 45.0)}
    for name in READINGS:
        vals = [r[4].get(name, r[4]["grasplib"]) for r in rows]
        oc = [int(Outcome[v[0].upper()]) for v in vals]
        out[f"{name}_outcome"] = np.array(oc, dtype=np.int8)
        out[f"{name}_first"] = np.array([int(ContactKind[v[1].upper()]) for v in vals],
                                        dtype=np.int8)
        out[f"{name}_success"] = np.array([Outcome(c).label in ("enveloping", "link1_wrap")
                                           for c in oc])
        for j, fld in enumerate(("y_end", "max_force", "max_force_free", "stuck_y",
                                 "tip_moved_half"), start=2):
            out[f"{name}_{fld}"] = np.array([v[j] for v in vals], dtype=float)
        out[f"{name}_cpu"] = np.zeros(len(rows))
    return out


NAN = math.nan
ENV = ("enveloping", "link2", 0.3, 1.0, 1.0, NAN, NAN)
LIM = ("deflection_limit", "link2", 0.5, 2.0, 2.0, NAN, NAN)


@pytest.fixture
def small():
    """Eight grasps: four link-2, two stuck tips, one link-1, one that misses the finger."""
    stuck_ok = ("enveloping", "tip", 0.4, 3.0, 1.0, 0.2, NAN)
    stuck_lim = ("deflection_limit", "tip", 0.6, 5.0, 0.0, 0.6, NAN)
    rows = [
        ("A", 0.1, 0.5, 0.00, {"grasplib": ENV}),
        ("A", 0.1, 0.5, 0.05, {"grasplib": ENV, "mujoco": LIM}),
        ("A", 0.1, 0.5, 0.10, {"grasplib": ENV, "pymunk": ("enveloping", "link2", 0.3, 1.5,
                                                           1.5, NAN, NAN)}),
        ("A", 0.1, 0.5, 0.15, {"grasplib": LIM, "pymunk": ENV, "mujoco": ENV}),
        ("A", 0.1, 0.5, 0.20, {"grasplib": stuck_ok,
                               "grasplib_continue": ("deflection_limit", "tip", 0.7, 3.0, 4.0,
                                                     0.2, NAN),
                               "pymunk": stuck_ok[:6] + (0.001,),
                               "mujoco": ("deflection_limit", "tip", 0.7, 3.0, 3.5, 0.01,
                                          0.01)}),
        ("A", 0.1, 0.5, 0.25, {"grasplib": stuck_lim,
                               "mujoco": ("enveloping", "tip", 0.3, 2.0, 1.0, 0.01, 0.02)}),
        ("B", 0.1, 0.5, 0.00, {"grasplib": ("link1_wrap", "link1", 0.0, 0.0, 0.0, NAN, NAN)}),
        ("B", 0.1, 0.5, 0.05, {"grasplib": ("no_contact", "none", 0.0, 0.0, 0.0, NAN, NAN)}),
    ]
    return make_set(rows)


def test_contact_kind(small):
    assert list(so.contact_kind(small)) == ["link2"] * 4 + ["tip_stick"] * 2 + ["link1", "none"]
    assert list(so.engine_ran(small)) == [True] * 7 + [False]
    s = dict(small)  # a tip whose stuck travel is zero slides from the start
    s["grasplib_stuck_y"] = np.where(np.arange(8) == 4, 1e-8, s["grasplib_stuck_y"])
    assert so.contact_kind(s)[4] == "tip_slide"


def test_agreement_arithmetic(small):
    rows = {a.kind: a for a in so.agreement(small)}
    assert list(rows) == ["link1", "link2", "tip_stick", "all"]
    l2, tip, every = rows["link2"], rows["tip_stick"], rows["all"]
    assert (l2.n, tip.n, every.n) == (4, 2, 7)  # the miss is left out
    assert l2.same_outcome == {"pymunk": 3, "mujoco": 2}
    assert l2.same_success == {"pymunk": 3, "mujoco": 2}
    assert tip.same_outcome == {"pymunk": 2, "mujoco": 0}
    assert tip.same_success == {"pymunk": 2, "mujoco": 0}
    assert every.same_success == {"pymunk": 6, "mujoco": 3}
    assert every.percent("pymunk") == pytest.approx(600 / 7)
    assert l2.percent("mujoco", "outcome") == 50.0
    assert so.success_agreement(small, "pymunk") == (6, 7)
    assert tip.label == "tip, stuck first"


def test_outcome_pairs(small):
    assert so.outcome_pairs(small, "pymunk") == [("link2", "deflection_limit", "enveloping", 1)]
    mj = so.outcome_pairs(small, "mujoco")
    assert sum(n for *_, n in mj) == 4
    assert ("tip_stick", "enveloping", "deflection_limit", 1) in mj


def test_design_measures_rule(small):
    cells = so.design_measures(small)
    assert [(c.design, c.n) for c in cells] == [("A", 6), ("B", 2)]
    a = cells[0]
    # grasplib succeeds at 0, 0.05, 0.1 and 0.2: the largest success is 0.2
    assert a.x_c_max["grasplib"] == pytest.approx(0.2)
    assert a.mean_force["grasplib"] == pytest.approx((1 + 1 + 1 + 3) / 4)
    assert a.mean_force_free["grasplib"] == pytest.approx((1 + 1 + 1 + 1) / 4)
    # mujoco: successes at 0, 0.1, 0.15 and 0.25
    assert a.x_c_max["mujoco"] == pytest.approx(0.25)
    assert a.n_success["mujoco"] == 4
    assert cells[1].x_c_max["grasplib"] == 0.0
    # the common successes of MuJoCo and grasplib: 0 and 0.1 (forces 1 and 1)
    assert a.n_common["mujoco"] == 2 and a.mean_force_common["mujoco"] == pytest.approx(1.0)
    assert a.n_common["pymunk"] == 4  # pymunk: 0, 0.05, 0.1 (force 1.5), 0.2
    assert a.mean_force_common["pymunk"] == pytest.approx((1 + 1 + 1.5 + 3) / 4)
    # the same as range_measures on the success vector, with either rule
    ok = small["grasplib_success"][:6]
    for rule in ("largest", "contiguous"):
        want = range_measures(small["x_c"][:6], ok, small["grasplib_max_force"][:6], rule)
        got = so.design_measures(small, rule=rule)[0]
        assert got.x_c_max["grasplib"] == pytest.approx(float(want[0]))
        assert got.mean_force["grasplib"] == pytest.approx(float(want[1]))
    assert so.design_measures(small, rule="contiguous")[0].x_c_max["grasplib"] == 0.1


def test_design_measures_as_grasp_range():
    """A set cell filled from grasplib's own grasp range gives that range's measures."""
    f = Finger(25, 45, 0.1, 2.0)
    gr = grasp_range(f, 0.5, dx=0.05)
    n = gr.x_c.size
    order = np.random.default_rng(1).permutation(n)  # the cell's order must not matter
    s = {"design": np.full(n, "A"), "k_ratio": np.full(n, 0.1), "r": np.full(n, 0.5),
         "x_c": gr.x_c[order]}
    for name in READINGS:
        s[f"{name}_success"] = gr.success[order]
        s[f"{name}_max_force"] = gr.max_force[order]
        s[f"{name}_max_force_free"] = gr.max_force_free[order]
    cell = so.design_measures(s)[0]
    assert cell.x_c_max["grasplib"] == pytest.approx(gr.x_c_max, abs=1e-12)
    assert cell.mean_force["grasplib"] == pytest.approx(gr.mean_force, rel=1e-12)
    assert cell.mean_force_free["grasplib"] == pytest.approx(gr.mean_force_free, rel=1e-12)


def test_breakaway_reading(small):
    mj = so.breakaway_reading(small, "mujoco")
    # grasplib's two readings differ on grasp 4 only; MuJoCo ends as 'continue' there
    assert (mj.n, mj.as_snap, mj.as_continue) == (1, 0, 1)
    assert (mj.n_success, mj.as_snap_success, mj.as_continue_success) == (1, 0, 1)
    assert mj.follows == "continue"
    assert mj.n_free == 0  # MuJoCo fails where grasplib breaks away and succeeds
    pm = so.breakaway_reading(small, "pymunk")
    assert (pm.as_snap, pm.as_continue, pm.follows) == (1, 0, "snap")
    # grasp 4 sticks 0.2 l, breaks away and succeeds in both: peak 3, after breakaway 1
    assert pm.n_free == 1
    assert pm.free_share_snap == pytest.approx(1 / 3)
    assert pm.free_share_engine == pytest.approx(1 / 3)


def test_stuck_tips(small):
    pm = so.stuck_tips(small, "pymunk")
    assert (pm.n, pm.kept) == (1, 1) and list(pm.index) == [4]
    mj = so.stuck_tips(small, "mujoco")  # moved 0.01 and 0.02 l
    assert (mj.n, mj.kept) == (2, 0) and list(mj.index) == [4, 5]
    assert so.stuck_tips(small, "mujoco", min_stuck=0.5).n == 1
    assert so.stuck_tips(small, "pymunk", min_stuck=0.5).n == 0


def test_disagreements(small):
    mj = {d.index: d.reason for d in so.disagreements(small, "mujoco")}
    # 1 and 3: neither the 'continue' reading nor a slipped tip: 'other' (their traces tell)
    # 4: MuJoCo ends as 'continue': 'breakaway'; 5: the tip moved 0.02 l: 'tip slipped'
    assert mj == {1: "other", 3: "other", 4: "breakaway", 5: "tip slipped"}
    d = next(d for d in so.disagreements(small, "mujoco") if d.index == 5)
    assert (d.grasplib, d.engine_outcome, d.kind) == ("deflection_limit", "enveloping",
                                                      "tip_stick")
    assert [d.index for d in so.disagreements(small, "pymunk")] == [3]


def test_pick_examples():
    ys = [0.5, 0.1, 0.3, 0.2, 0.9]
    rows = [("A", 0.1, 0.5, 0.05 * i, {"grasplib": ("enveloping", "link2", y, 1, 1, NAN, NAN)})
            for i, y in enumerate(ys)]
    rows.append(("A", 0.1, 0.5, 0.3, {"grasplib": ("enveloping", "link1", 0.05, 0, 0, NAN,
                                                    NAN)}))
    # decided at first touch: no trace, never picked
    rows.append(("A", 0.1, 0.5, 0.32, {"grasplib": ("link1_wrap", "link1", 0.0, 0, 0, NAN,
                                                     NAN)}))
    # two stuck tips: the one that never breaks away (stuck to its end) is passed over
    rows.append(("A", 0.1, 0.5, 0.35, {"grasplib": ("deflection_limit", "tip", 0.4, 1, 0, 0.4,
                                                     NAN)}))
    rows.append(("A", 0.1, 0.5, 0.4, {"grasplib": ("enveloping", "tip", 0.6, 1, 1, 0.2, NAN)}))
    s = make_set(rows)
    # link 2: travels 0.5, 0.1, 0.3, 0.2, 0.9 -> median 0.3 (grasp 2)
    assert so.pick_examples(s) == {"link1": 5, "link2": 2, "tip_stick": 8}
    assert so.pick_examples(s, min_travel=0.0)["link1"] == 6  # travels 0 and 0.05: lower
    # an even count takes the lower middle one
    s4 = make_set(rows[:4])
    assert so.pick_examples(s4)["link2"] == 3  # travels 0.1, 0.2, 0.3, 0.5 -> 0.2


def test_pick_link1_repeat():
    rows = [("C", 0.1, 0.9, 0.05 * i, {"grasplib": ("link1_wrap_failed", "link1", 0.0, 0, 0,
                                                     NAN, NAN)}) for i in range(3)]
    rows.append(("C", 0.1, 0.9, 0.2, {"grasplib": ("link1_wrap", "link1", 0.0, 0, 0, NAN,
                                                    NAN)}))
    assert so.pick_link1_repeat(make_set(rows)) == 1  # offsets 0, 0.05, 0.1: the middle
    assert so.pick_link1_repeat(make_set(rows[3:])) is None


def test_pick_breakaway(small):
    assert so.pick_breakaway(small) == 4  # the only grasp whose two readings end differently
    same = make_set([("A", 0.1, 0.5, 0.0, {"grasplib": ENV})])
    assert so.pick_breakaway(same) is None


def test_scorecard_claims(small):
    claims = so.scorecard_claims(small)
    assert [c.status for c in claims] == ["differs", "differs"]
    assert claims[0].ours.startswith("on 6 of 7 grasps")
    assert "MuJoCo" in claims[1].statement and claims[1].where == "sec-so-agreement"
    same = make_set([("A", 0.1, 0.5, 0.05 * i, {"grasplib": ENV}) for i in range(50)])
    assert {c.status for c in so.scorecard_claims(same)} == {"reproduced"}
    assert {c.status for c in so.scorecard_claims(None)} == {"no data"}


def test_friction_use():
    class H:
        f_N = np.array([0.0, 1.0, 2.0, -1.0])
        f_T = np.array([1.0, -1.5, 1.0, 1.0])

    r = so.friction_use(H)
    assert np.isnan(r[0]) and np.isnan(r[3])
    assert r[1:3].tolist() == [1.5, 0.5]
    H.case = np.array(["tip_slide", "tip_slide", "tip_stick", "tip_slide"])
    assert so.slipping_friction_use(H).tolist() == [1.5]


def test_until():
    g = simulate(Finger(25, 45, 0.1, 2.0), 0.5, 0.6)
    h = so.until(g.history, 0.1)
    assert 0 < len(h) < len(g.history) and h.y.max() <= 0.1
    assert h.contact.shape == (len(h), 2) and h.case.size == len(h)


def test_slide_branch_is_grasplibs_slide():
    """With little friction grasplib's tip slides from the first step: the branch followed
    from first contact with the friction of grasplib's slide is that slide."""
    f, r, x_c = Finger(25, 45, 0.1, 0.1), 0.5, 1.0
    g = simulate(f, r, x_c)
    h = g.history
    slide = np.flatnonzero(h.case == "tip_slide")
    assert slide.size > 10 and slide[0] == 1
    sigma = int(np.sign(h.f_T[slide[0]]))
    y_max = float(h.y[slide[-1]])
    b = so.slide_branch(f, r, x_c, y_max, sigma)
    assert b.converged.all()
    assert b.consistent[1:].all()
    assert b.consistent_travel == pytest.approx(b.y[-1] - b.y[1])
    assert b.travel == pytest.approx(b.y[-1])
    for fld in ("theta1", "theta2", "alpha", "f_N", "f_T"):
        want = getattr(h, fld)[slide]
        got = np.interp(h.y[slide], b.y, getattr(b, fld))
        assert np.max(np.abs(got - want)) < 1e-3 * max(1.0, np.max(np.abs(want))), fld
    with pytest.raises(ValueError):
        so.slide_branch(f, r, x_c, 0.1, 0)


def test_no_consistent_slide_for_the_stuck_example():
    """Design B on the large circle (the stuck-tip example of the engines' tests): neither
    direction of slide is a Coulomb slide, so the stuck tip is the only quasi-static state."""
    f, r, x_c = Finger(40, 45, 0.1, 2.0), 0.9, 0.5
    g = simulate(f, r, x_c, Options())
    assert set(g.history.case) == {"tip_stick"}
    for sigma in (1, -1):
        b = so.slide_branch(f, r, x_c, 0.2, sigma)
        assert not b.consistent.any() and b.consistent_travel == 0.0


def test_convergence_table_and_load(tmp_path):
    from grasplib import engines as E

    grasps = [("A", 25.0, 45.0, 0.1, 0.5, 0.1 * i) for i in range(3)]

    def fields(outcome, y_end, force, cpu):
        return {"outcome": np.array(outcome), "first": np.ones(3, int),
                "success": np.array(outcome) == 1, "y_end": np.array(y_end),
                "max_force": np.array(force), "max_force_free": np.array(force),
                "stuck_y": np.full(3, np.nan), "tip_moved_half": np.array([np.nan, 0.001, 0.0]),
                "cpu": np.array(cpu), "grasps": grasps}

    res = {("pymunk", "default"): fields([1, 1, 5], [0.3, 0.4, 0.5], [1.0, 2.0, 0.0],
                                         [1, 1, 1]),
           ("pymunk", "slower base"): fields([1, 5, 5], [0.3, 0.45, 0.5], [1.1, 2.0, 0.5],
                                             [2, 2, 2])}
    res["pymunk", "slower base"]["tip_moved_half"] = np.array([np.nan, 0.004, 0.0])
    path = tmp_path / "conv.npz"
    E.save_convergence(res, path)
    conv, meta = so.load_convergence(path)
    assert set(conv) == {("pymunk", "default"), ("pymunk", "slower base"), ("grasps", "")}
    assert conv["grasps", ""]["x_c"].tolist() == [0.0, 0.1, 0.2]
    assert "versions" in meta
    (row,) = so.convergence_table(conv)
    assert (row.engine, row.variant, row.n) == ("pymunk", "slower base", 3)
    assert (row.outcome_changed, row.success_changed) == (1, 1)
    assert row.max_dy_end == pytest.approx(0.05)
    assert row.max_rel_force == pytest.approx(0.1)  # 0 -> 0.5 is left out
    # the grasps that succeed in both: only the first (1.0 -> 1.1)
    assert row.med_rel_force_success == pytest.approx(0.1)
    assert row.max_rel_force_success == pytest.approx(0.1)
    assert row.max_tip_moved == pytest.approx(0.003)
    assert row.kept_changed == 1  # 0.001 (kept) -> 0.004 (let go)
    assert row.cpu_ratio == pytest.approx(2.0)


def _trace(y, case, theta1, theta2, outcome):
    from types import SimpleNamespace

    h = SimpleNamespace(y=np.asarray(y, float), case=np.asarray(case),
                        theta1=np.asarray(theta1, float), theta2=np.asarray(theta2, float))
    return SimpleNamespace(history=h, outcome=outcome, y_end=float(h.y[-1]))


def test_parting():
    y = np.arange(0.0, 0.1, 0.002)
    g = _trace(y, np.where(y < 0.05, "link2", "link1"), -10 * y, 0 * y, "link1_wrap_failed")
    # the engine reads joint 2 from 0.05 to 0.06 and its angles are 0.01 deg off
    e = _trace(y, np.select([y < 0.05, y < 0.06], ["link2", "joint2"], "link1"),
               -10 * y + 0.01, 0 * y, "link1_wrap")
    flicker = _trace(y, np.where(np.isclose(y, 0.02), "joint2", g.history.case), -10 * y,
                     0 * y, "link1_wrap_failed")
    p = so.parting({"grasplib": g, "pymunk": e, "mujoco": flicker})
    assert p.parted and p.y == pytest.approx(0.05)  # the one-row flicker does not count
    assert p.states["grasplib"][0] == "link1" and p.states["pymunk"][0] == "joint2"
    assert p.ends["pymunk"] == ("link1_wrap", pytest.approx(0.098))
    assert p.apart["pymunk"] == pytest.approx(0.01) and p.apart["mujoco"] == 0.0
    same = so.parting({"grasplib": g, "mujoco": flicker})
    assert not same.parted and same.y == pytest.approx(g.y_end)
