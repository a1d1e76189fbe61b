"""Physics invariants of the solver: each test can fail if the mechanics is wrong."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from grasplib import Finger, Options, grasp_range, simulate, simulate_batch
from grasplib.contact import encloses, torque_residuals
from grasplib.simulate import OUTCOMES

MU = 2.0

# (phi1, phi2, k_ratio, r, x_c) chosen to visit every contact case and outcome
CASES = [
    (25, 45, 0.1, 0.5, 0.60),   # link 2 -> two-point, enveloping
    (25, 45, 0.1, 0.5, 0.90),   # tip stick -> slide -> link 2 -> limit
    (40, 45, 0.1, 0.5, 0.60),   # tip stick -> snap -> link 2 -> two-point
    (40, 45, 0.1, 0.9, 0.80),   # long sticking
    (45, 0, 0.1, 0.5, 0.42),    # link 2 -> joint 2 -> link 1
    (20, 90, 0.1, 0.5, 0.29),   # separation and a new contact
    (25, 45, 10.0, 0.1, 0.90),  # stiff base
    (60, 15, 1.0, 0.9, 0.50),
    (10, 80, 0.1, 0.9, 0.30),
    (5, 0, 0.1, 0.5, 0.70),
]


def _grasps(options=None):
    return [simulate(Finger(p1, p2, k, MU), r, xc, options) for p1, p2, k, r, xc in CASES]


@pytest.fixture(scope="module")
def grasps():
    return _grasps()


def _raw(g, f):
    """Normalised force f l / k_T back to the solver's units (k2 = 1, l = 1)."""
    k_t = g.finger.k_ratio / (1.0 + g.finger.k_ratio)
    return f * k_t


def test_cases_visit_every_contact_state(grasps):
    seen = set()
    for g in grasps:
        seen |= set(g.history.case)
    assert seen == {"tip_stick", "tip_slide", "link2", "joint2", "link1"}


def test_torque_balance_residuals(grasps):
    for g in grasps:
        h = g.history
        f = g.finger
        q1 = np.radians(f.phi1 + h.theta1)
        q2 = q1 + np.radians(f.phi2 + h.theta2)
        on2 = np.isin(h.case, ["tip_stick", "tip_slide", "link2"])
        r1, r2 = torque_residuals(
            q1, q2, h.contact[:, 0], h.contact[:, 1], np.radians(h.alpha),
            _raw(g, h.f_N), _raw(g, h.f_T), on2, f.k_ratio, 1.0,
            np.radians(f.phi1), np.radians(f.phi2))
        assert np.max(np.abs(r1)) < 1e-9, (g.finger, g.x_c)
        assert np.max(np.abs(r2)) < 1e-9, (g.finger, g.x_c)


def test_contact_point_lies_on_the_object(grasps):
    for g in grasps:
        h = g.history
        d = np.hypot(h.contact[:, 0] - g.x_c, h.contact[:, 1] - h.center_y)
        assert np.allclose(d, g.r, atol=1e-9)
        a = np.radians(h.alpha)
        assert np.allclose(h.contact[:, 0], g.x_c + g.r * np.sin(a), atol=1e-9)


def test_friction_cone(grasps):
    for g in grasps:
        h = g.history
        stick = h.case == "tip_stick"
        ordinary = h.event == "none"
        fn, ft = h.f_N, h.f_T
        assert np.all(fn[ordinary] >= -1e-12)
        inside = stick & ordinary
        assert np.all(np.abs(ft[inside]) <= MU * fn[inside] + 1e-9)
        slide = ~stick
        assert np.allclose(np.abs(ft[slide]), MU * np.abs(fn[slide]), rtol=1e-12, atol=1e-15)
        # a stick-slip event is located on the cone boundary, unless the tip slips at once
        slip = stick & (h.event == "slip") & (h.y > 1e-6)
        assert np.allclose(np.abs(ft[slip]), MU * fn[slip], rtol=1e-5)


def _segment_distance(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    t = np.clip(((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy), 0, 1)
    return np.hypot(px - ax - t * dx, py - ay - t * dy)


def test_no_penetration(grasps):
    for g in grasps:
        h = g.history
        j2x, j2y, tx, ty = g.finger.forward(h.theta1, h.theta2)
        cx, cy = g.x_c, h.center_y
        d1 = _segment_distance(cx, cy, 0 * j2x, 0 * j2y, j2x, j2y)
        d2 = _segment_distance(cx, cy, j2x, j2y, tx, ty)
        ordinary = h.event == "none"
        assert np.all(np.minimum(d1, d2)[ordinary] >= g.r - 1e-9), (g.finger, g.x_c)
        # at a located event (two-point contact) the overlap is within the event tolerance
        assert np.all(np.minimum(d1, d2) >= g.r - 1e-6)


def test_history_is_ordered_and_named(grasps):
    for g in grasps:
        assert np.all(np.diff(g.history.y) >= 0)
        assert g.outcome in OUTCOMES
        assert g.first_contact in {"tip", "link1", "link2", "joint2", "none", "outside"}


def test_stuck_tip_follows_eq1_and_the_object(grasps):
    n_checked = 0
    for g in grasps:
        h = g.history
        f = g.finger
        stick = (h.case == "tip_stick") & (h.y > 0)
        if not stick.any():
            continue
        x2, y2 = h.contact[stick, 0], h.contact[stick, 1]
        gamma = np.arccos((x2**2 + y2**2) / 2.0 - 1.0)
        th2 = np.degrees(gamma) - f.phi2
        th1 = np.degrees(np.arccos(x2 / (2 * np.cos(gamma / 2))) - gamma / 2) - f.phi1
        assert np.allclose(h.theta2[stick], th2, atol=1e-9)
        assert np.allclose(h.theta1[stick], th1, atol=1e-9)
        # the stuck point is a material point of the object: fixed in the object's frame,
        # in each stick (a new one begins after a breakaway, where the release lands the
        # tip on the object again, or at a new tip contact)
        rel = np.stack([x2 - g.x_c, y2 - h.center_y[stick]], axis=1)
        rows = np.flatnonzero(stick)
        after_slip = np.r_[False, h.event[:-1] == "slip"][rows]
        run = np.cumsum((np.diff(rows, prepend=-2) > 1) | after_slip)
        for k in np.unique(run):
            assert np.allclose(rel[run == k], rel[run == k][0], atol=1e-12)
        n_checked += 1
    assert n_checked >= 3


def test_straight_finger_on_link1_loads_only_joint1():
    opts = Options(link1="repeat")
    for xc in (0.2, 0.4, 0.6):
        g = simulate(Finger(30, 0, 0.1, MU), 0.5, xc, opts)
        h = g.history
        on1 = h.case == "link1"
        assert on1.sum() >= 1
        assert np.all(h.theta2[on1] == 0.0)
        assert np.all(h.theta1[on1] <= 0.0)
        # the resultant passes the joint-2 torque test: zero moment about joint 2 needed
        q1 = np.radians(30 + h.theta1[on1])
        r1, r2 = torque_residuals(q1, q1, h.contact[on1, 0], h.contact[on1, 1],
                                  np.radians(h.alpha[on1]), _raw(g, h.f_N[on1]),
                                  _raw(g, h.f_T[on1]), np.zeros(on1.sum(), bool), 0.1, 1.0,
                                  np.radians(30), 0.0)
        assert np.max(np.abs(r1)) < 1e-9 and np.max(np.abs(r2)) < 1e-12


def test_geometry_depends_only_on_stiffness_ratio():
    soft = simulate(Finger(40, 45, 0.1, MU, k1=0.05), 0.5, 0.6)
    stiff = simulate(Finger(40, 45, 0.1, MU, k1=2.0), 0.5, 0.6)
    assert soft.outcome == stiff.outcome
    assert np.allclose(soft.history.theta1, stiff.history.theta1, atol=1e-9)
    assert np.allclose(soft.history.theta2, stiff.history.theta2, atol=1e-9)
    assert soft.max_force == pytest.approx(stiff.max_force, rel=1e-9)
    assert stiff.max_force_newtons == pytest.approx(40.0 * soft.max_force_newtons, rel=1e-9)
    # and the normalised force is that of the default (k2 = 1) run
    ref = simulate(Finger(40, 45, 0.1, MU), 0.5, 0.6)
    assert ref.max_force == pytest.approx(soft.max_force, rel=1e-9)


def test_stiffness_ratio_changes_the_deflection():
    a = simulate(Finger(25, 45, 0.1, MU), 0.5, 0.6)
    b = simulate(Finger(25, 45, 10.0, MU), 0.5, 0.6)
    assert abs(a.history.theta1[-1] - b.history.theta1[-1]) > 1.0


def test_scale_invariance():
    small = simulate(Finger(25, 45, 0.1, MU), 0.5, 0.9)
    big = simulate(Finger(25, 45, 0.1, MU, length=2.5), 1.25, 2.25)
    assert small.outcome == big.outcome
    assert big.y_end == pytest.approx(small.y_end, rel=1e-7)
    assert big.max_force == pytest.approx(small.max_force, rel=1e-6)
    assert np.allclose(big.history.contact[-1], small.history.contact[-1], atol=1e-7)
    gs = grasp_range(Finger(40, 45, 0.1, MU), 0.5)
    gb = grasp_range(Finger(40, 45, 0.1, MU, length=0.127), 0.5 * 0.127)
    assert gs.x_c_max == gb.x_c_max
    assert gb.mean_force == pytest.approx(gs.mean_force, rel=1e-6)


def test_batch_equals_single_grasps():
    p1, p2, k, r, xc = (np.array(c, dtype=float) for c in zip(*CASES, strict=True))
    batch = simulate_batch(p1, p2, k, MU, r, xc)
    for i, (a, b, kk, rr, x) in enumerate(CASES):
        g = simulate(Finger(a, b, kk, MU), rr, x)
        assert OUTCOMES[batch.outcome[i]] == g.outcome
        assert batch.max_force[i] == pytest.approx(g.max_force, rel=1e-9, abs=1e-12)


def test_batch_size_and_order_do_not_change_results():
    """A grasp's numbers do not depend on the batch it runs in: the whole batch, the same
    grasps in reverse order and in chunks (of 16, run in parallel, and of 7, run on one
    thread) give the same numbers exactly."""
    rng = np.random.default_rng(3)
    n = 120
    args = (rng.uniform(0, 90, n), rng.uniform(0, 90, n), rng.choice([0.1, 1.0, 10.0], n),
            rng.choice([0.1, 0.5, 0.9], n), rng.uniform(0.0, 1.5, n))
    whole = simulate_batch(*args[:3], MU, *args[3:])
    back = simulate_batch(*(a[::-1] for a in args[:3]), MU, *(a[::-1] for a in args[3:]))
    for name in ("outcome", "max_force", "y_end", "n_steps"):
        np.testing.assert_array_equal(getattr(back, name)[::-1], getattr(whole, name))
    for size in (16, 7):
        parts = [simulate_batch(*(a[i:i + size] for a in args[:3]), MU,
                                *(a[i:i + size] for a in args[3:])) for i in range(0, n, size)]
        for name in ("outcome", "max_force", "y_end", "n_steps"):
            np.testing.assert_array_equal(np.concatenate([getattr(p, name) for p in parts]),
                                          getattr(whole, name), err_msg=f"{size}: {name}")


def test_grasps_that_end_at_first_contact_do_not_stop_the_batch():
    """Grasps that end at once (no contact) between others do not end the run: every grasp
    after them is still simulated (they once stayed 'running'), as it is alone."""
    x_c = np.tile([0.3] * 4 + [2.5] * 4 + [0.3] * 4, 2)  # 24 grasps: a parallel batch
    batch = simulate_batch(25.0, 45.0, 0.1, MU, 0.5, x_c)
    assert OUTCOMES.index("running") not in batch.outcome
    assert (batch.outcome == OUTCOMES.index("no_contact")).sum() == 8
    for x in (0.3, 2.5):
        alone = simulate_batch(25.0, 45.0, 0.1, MU, 0.5, x)
        at = x_c == x
        assert np.all(batch.outcome[at] == alone.outcome[0])
        np.testing.assert_array_equal(batch.max_force[at], np.full(at.sum(), alone.max_force[0]))


def test_enclosure_is_mirror_symmetric():
    # contacts at alpha and the tip at alpha_T: > 180 deg iff alpha_1 < 90 < alpha_T
    c = np.array([0.0])
    for a1, at, expect in ((30, 120, True), (30, 80, False), (95, 150, False), (60, 91, True)):
        tx, ty = np.sin(np.radians(at)), -np.cos(np.radians(at))
        assert bool(encloses(np.radians([a1]), tx, ty, c, c)[0]) is expect


def test_far_object_misses_the_finger():
    f = Finger(25, 45, 0.1, MU)
    g = simulate(f, 0.5, f.x_box + 0.5 + 0.01)
    assert g.outcome == "no_contact" and not g.success


def test_halving_the_tolerances_changes_nothing_material():
    f = Finger(40, 45, 0.1, MU)
    a = grasp_range(f, 0.5)
    b = grasp_range(f, 0.5, options=Options(max_step=0.01, event_tol=5e-9))
    assert a.x_c_max == b.x_c_max
    assert np.array_equal(a.success, b.success)
    ok = a.success
    assert np.allclose(a.max_force[ok], b.max_force[ok], rtol=1e-4)


def test_grasp_range_measures():
    gr = grasp_range(Finger(25, 45, 0.1, MU), 0.5)
    assert gr.x_c[0] == 0 and np.allclose(np.diff(gr.x_c), 0.01)
    assert gr.x_c_max == gr.x_c[gr.success].max()
    within = gr.success & (gr.x_c <= gr.x_c_max)
    assert gr.mean_force == pytest.approx(gr.max_force[within].mean())
    c = grasp_range(Finger(25, 45, 0.1, MU), 0.5, rule="contiguous")
    assert c.x_c_max <= gr.x_c_max


def test_continued_travel_starts_where_the_grasp_stopped():
    from grasplib.simulate import continue_travel

    g = simulate(Finger(40, 45, 0.1, MU), 0.5, 0.6)
    assert g.outcome == "enveloping"
    c = continue_travel(g, 0.2, n=200)
    assert c.theta1[0] == pytest.approx(g.theta1, abs=1e-5)
    assert c.theta2[0] == pytest.approx(g.theta2, abs=1e-5)
    assert c.f_N2[0] == pytest.approx(g.history.f_N[-1], rel=1e-3)
    assert c.f_N1[0] == pytest.approx(0.0, abs=1e-4)  # link 1 only just touches
    assert np.all(np.diff(c.theta1) <= 1e-12)  # link 1 keeps opening
    assert np.all(c.f_N1 >= 0) and np.all(c.f_N2 >= 0) and c.enclosed.all()
    with pytest.raises(ValueError, match="two-point"):
        continue_travel(simulate(Finger(25, 45, 0.1, MU), 0.5, 0.3), 0.1)


#: Run in a process with ``NUMBA_DISABLE_JIT=1`` (the engine as plain Python, so that its
#: calls of the case solver can be watched): every solve of the grasps in ``argv[1]``
#: (``.npy``, rows phi1, phi2, k_ratio, r, x_c), its case, ok, event and clearance, saved in
#: ``argv[2]``.
_WATCH_SOLVES = """
import sys
import numpy as np
import grasplib.engine.travel as T
from grasplib import simulate_batch
seen = []
real = T.evaluate
def spy(case, p, y, A, q1, q2, fn, cfg):
    ev = real(case, p, y, A, q1, q2, fn, cfg)
    seen.append((case, ev[0], ev[10], ev[12]))
    return ev
T.evaluate = spy
p1, p2, k, r, x = np.load(sys.argv[1])
simulate_batch(p1, p2, k, 2.0, r, x)
np.save(sys.argv[2], np.array(seen, dtype=float))
"""


def test_event_clearance_has_the_sign_of_the_event(tmp_path):
    """Every solve reports a clearance (the case's ``margin``) that event location narrows
    on: it is positive where no event is triggered and <= 0 where one is, in every case
    solved along the grasps of a random sample (the engine's regula falsi relies on it).
    The engine runs as plain Python in a subprocess, where its calls of the case solver
    (grasplib.engine.cases.evaluate) can be watched."""
    rng = np.random.default_rng(7)
    n = 200
    fixed = np.array(CASES, dtype=float).T  # these visit the joint-2 vertex too
    grasps = np.stack([
        np.concatenate([rng.uniform(0, 90, n), fixed[0]]),
        np.concatenate([rng.uniform(0, 90, n), fixed[1]]),
        np.concatenate([rng.choice([0.1, 1.0, 10.0], n), fixed[2]]),
        np.concatenate([rng.choice([0.1, 0.5, 0.9], n), fixed[3]]),
        np.concatenate([rng.uniform(0.0, 1.5, n), fixed[4]])])
    np.save(tmp_path / "grasps.npy", grasps)
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONWARNINGS": "ignore"}
    proc = subprocess.run([sys.executable, "-c", _WATCH_SOLVES, str(tmp_path / "grasps.npy"),
                           str(tmp_path / "seen.npy")], env=env, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    case, ok, event, margin = np.load(tmp_path / "seen.npy").T
    assert case.size > 4000  # about 4,200 accepted steps, and the trials between them
    assert set(case.astype(int)) >= {0, 1, 2, 3, 4}, set(case)
    m = (ok != 0) & np.isfinite(margin)
    wrong = m & ((event != 0) != (margin <= 0.0)) & (np.abs(margin) > 1e-12)
    assert not wrong.any(), list(zip(case[wrong][:5], event[wrong][:5], margin[wrong][:5],
                                     strict=True))


def test_general_shape_path_reproduces_the_circle():
    """Every case solver for a general shape (2-D link-2 Newton, tangents and ring points
    from the shape's primitives, normals from its parameter, the general first contact) run
    on a circle (an ellipse and a superellipse of exponent 2 with equal half-axes, which take
    the general path) gives the closed-form circle's outcomes and forces on a random
    sample."""
    from grasplib.shapes import Ellipse, Superellipse

    rng = np.random.default_rng(7)
    n = 2500
    args = (rng.uniform(0, 90, n), rng.uniform(0, 90, n), rng.choice([0.1, 1.0, 10.0], n), MU)
    r, x = rng.choice([0.1, 0.5, 0.9], n), rng.uniform(0, 1.8, n)
    closed = simulate_batch(*args, r, x)
    fin = np.isfinite(closed.max_force)
    for shape in (Ellipse(r, r), Superellipse(r, r, 2.0)):
        general = simulate_batch(*args, shape, x)
        assert np.array_equal(closed.outcome, general.outcome), shape
        np.testing.assert_array_equal(fin, np.isfinite(general.max_force))
        np.testing.assert_allclose(general.max_force[fin], closed.max_force[fin], rtol=2e-3,
                                   atol=1e-9)
        assert np.median(np.abs(general.max_force[fin] - closed.max_force[fin])) < 1e-8
