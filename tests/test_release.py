"""The release after a stuck tip breaks away (``Options(breakaway='snap')``, MODEL.md §5.4).

At a breakaway the finger relaxes towards its rest shape with the object as an obstacle:
its tip slides while the relaxation presses it onto the object, the finger flies free where
it would pull, and the first contact state it stops in or meets is the new state. Each test
can fail: the landings are checked against the physics engines' ends, against the contact
cases' own equilibrium conditions, and against the numerical settings divided by 4.
"""

from __future__ import annotations

import numpy as np
import pytest

from grasplib import Finger, Options, simulate
from grasplib.codes import ContactKind
from grasplib.contact import torque_residuals
from grasplib.engine import travel
from grasplib.engine.cases import PARAM_ROWS

MU = 2.0

#: The grasps of chapter 15 on which both engines (pymunk and MuJoCo, their default settings,
#: and again with half the time step and half the base speed) envelop where the old snap
#: kept the deflection and failed at the deflection limit: (phi1, phi2, r, x_c) with
#: k1/k2 = 0.1, and the engines' travel to two-point contact (the same in both to 0.002 l).
ENGINE_ENDS = [
    ((40, 45), 0.1, 0.80, 1.188),
    ((45, 45), 0.1, 0.65, 1.078),
    ((45, 45), 0.5, 0.45, 1.314),
    ((60, 15), 0.5, 0.50, 1.326),
]

#: Grasps (phi1, phi2, k1/k2, r, x_c) whose release lands in each state, found on random
#: designs and objects: the first state after the breakaway, or the outcome decided there.
LANDINGS = {
    "sliding tip": (30.98, 53.13, 2.3301, 0.384, 0.623),
    "link 2": (36.55, 50.25, 0.6197, 0.695, 0.457),
    "tip stuck again": (22.17, 62.07, 0.1086, 0.792, 0.681),
    "no contact, then link 1": (63.87, 30.65, 0.3642, 0.27, 0.15),
    "slid off": (88.1, 0.73, 4.4411, 0.802, 0.052),
}


def _landing(g, options: Options | None = None) -> tuple[str, int]:
    """What the release of the first breakaway lands in, and the history row of the first
    state after it (-1 where the grasp ends at the breakaway). A state further on than the
    first step of the travel, with the finger near rest, is a new contact after none."""
    h = g.history
    i = int(np.flatnonzero(h.event == "slip")[0])
    assert h.case[i] == "tip_stick"
    if i + 1 == len(h):
        return "end: " + g.outcome, -1
    j = i + 1
    step = (options or Options()).first_step
    if h.y[j] - h.y[i] > 1.5 * step and max(abs(h.theta1[j]), abs(h.theta2[j])) < 0.5:
        return "no contact, then " + h.case[j].replace("link", "link "), j
    name = {"tip_slide": "sliding tip", "link2": "link 2", "tip_stick": "tip stuck again",
            "joint2": "joint 2", "link1": "link 1"}[h.case[j]]
    return name, j


@pytest.mark.parametrize(("angles", "r", "x_c", "y_engines"), ENGINE_ENDS)
def test_released_finger_lands_where_the_engines_land_it(angles, r, x_c, y_engines):
    f = Finger(*angles, 0.1, MU)
    g = simulate(f, r, x_c)
    assert g.outcome == "enveloping"
    assert abs(g.y_end - y_engines) < 0.01
    landing, j = _landing(g)
    assert landing == "link 2"
    # the finger springs back: joint 2 lets go of nearly all of its deflection
    i = j - 1
    assert abs(g.history.theta2[j]) < 0.1 * abs(g.history.theta2[i])
    # the other reading keeps the deflection and fails, as the old snap did
    assert simulate(f, r, x_c, Options(breakaway="continue")).outcome == "deflection_limit"


@pytest.mark.parametrize("expected", list(LANDINGS))
def test_landing_cases(expected):
    g = simulate(Finger(*LANDINGS[expected][:3], MU), *LANDINGS[expected][3:])
    landing, _ = _landing(g)
    assert landing == ("end: slid_off" if expected == "slid off" else expected)


def _raw(g, f):
    return f * g.finger.k_ratio / (1.0 + g.finger.k_ratio)


@pytest.mark.parametrize("name", [n for n in LANDINGS if n != "slid off"])
def test_released_state_is_an_equilibrium_of_its_case(name):
    """Torque residuals, the friction cone and no penetration at the first state after the
    release, and over the rest of the grasp."""
    g = simulate(Finger(*LANDINGS[name][:3], MU), *LANDINGS[name][3:])
    _, j = _landing(g)
    h, f = g.history, g.finger
    rows = np.arange(j, len(h))
    rows = rows[(h.event[rows] == "none") | (rows == j)]  # the landing may be an event's state
    q1 = np.radians(f.phi1 + h.theta1[rows])
    q2 = q1 + np.radians(f.phi2 + h.theta2[rows])
    on2 = np.isin(h.case[rows], ["tip_stick", "tip_slide", "link2"])
    r1, r2 = torque_residuals(q1, q2, h.contact[rows, 0], h.contact[rows, 1],
                              np.radians(h.alpha[rows]), _raw(g, h.f_N[rows]),
                              _raw(g, h.f_T[rows]), on2, f.k_ratio, 1.0,
                              np.radians(f.phi1), np.radians(f.phi2))
    assert max(np.abs(r1).max(), np.abs(r2).max()) < 1e-9
    fn, ft = h.f_N[rows], h.f_T[rows]
    assert np.all(fn >= -1e-12)
    assert np.all(np.abs(ft) <= MU * fn + 1e-9)
    j2x, j2y, tx, ty = f.forward(h.theta1[rows], h.theta2[rows])
    cx, cy = g.x_c, h.center_y[rows]

    def seg(ax, ay, bx, by):
        dx, dy = bx - ax, by - ay
        t = np.clip(((cx - ax) * dx + (cy - ay) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
        return np.hypot(cx - ax - t * dx, cy - ay - t * dy)

    d = np.minimum(seg(0.0 * j2x, 0.0 * j2y, j2x, j2y), seg(j2x, j2y, tx, ty))
    assert np.all(d >= g.r - 1e-9)


@pytest.mark.parametrize("name", list(LANDINGS) + ["engines 0", "engines 3"])
def test_landing_does_not_depend_on_the_step_settings(name):
    if name.startswith("engines"):
        angles, r, x_c, _ = ENGINE_ENDS[int(name[-1])]
        args = (Finger(*angles, 0.1, MU), r, x_c)
    else:
        args = (Finger(*LANDINGS[name][:3], MU), *LANDINGS[name][3:])
    refined = Options().refined(4.0)
    g, fine = simulate(*args), simulate(*args, refined)
    assert fine.outcome == g.outcome
    (a, i), (b, k) = _landing(g), _landing(fine, refined)
    assert a == b
    if i >= 0:  # the landed branch, compared at the default's first state on it
        h, hf = g.history, fine.history
        same = np.arange(k, len(hf))
        same = same[np.cumprod(hf.case[same] == hf.case[k]) > 0]
        assert h.case[i] == hf.case[k] and hf.y[same[-1]] >= h.y[i]
        for name in ("theta1", "theta2"):
            ours = getattr(h, name)[i]
            assert abs(np.interp(h.y[i], hf.y[same], getattr(hf, name)[same]) - ours) < 0.05
    assert abs(g.y_end - fine.y_end) < 0.01


# -- the free flight, part by part: a circle placed where one part of the relaxing finger
# will be, on the side that leads (hand-built geometry, rest angles phi1 = 45 deg)

def _params(phi2, r, xc, cy):
    p = np.zeros(len(PARAM_ROWS))
    p[:10] = np.radians(45.0), np.radians(phi2), 1.0, 1.0, MU, r, xc, 1.0, cy, 1.0
    p[10:] = 0.0, r, r, 0.0
    return p


def _unit(a):
    return np.array([np.cos(a), np.sin(a)])


FLIGHTS = {  # part: (phi2, theta1, theta2 at the start (deg), side of the circle, expected)
    "link 1": (45.0, -30.0, 0.0, ContactKind.LINK1),
    "link 2": (45.0, -30.0, 0.0, ContactKind.LINK2),
    "joint 2": (0.0, -30.0, -20.0, ContactKind.JOINT2),  # a straight finger bent backwards
    "tip": (45.0, -30.0, 0.0, ContactKind.TIP),
    "outer side of link 2": (45.0, 0.0, 30.0, ContactKind.OUTSIDE),
    "nothing": (45.0, -30.0, 0.0, ContactKind.NONE),
}


@pytest.mark.parametrize("part", list(FLIGHTS))
def test_free_flight_meets_the_part_in_its_way(part):
    phi2, th1, th2, expected = FLIGHTS[part]
    r, s_hit = 0.05, 0.3
    t1, t2 = np.radians(th1), np.radians(th2)
    q1, q2 = travel._flight_pose(_params(phi2, r, 0.0, 0.0), t1, t2, s_hit)
    j2, tip = _unit(q1), _unit(q1) + _unit(q2)
    n1, n2 = _unit(q1 + np.pi / 2), _unit(q2 + np.pi / 2)  # the inner sides' normals
    c = {"link 1": 0.5 * j2 + r * n1, "link 2": j2 + 0.5 * _unit(q2) + r * n2,
         "joint 2": j2 + r * (n1 + n2) / np.hypot(*(n1 + n2)),
         "tip": tip + r * _unit(q2 + 0.5), "outer side of link 2": j2 + 0.5 * _unit(q2) - r * n2,
         "nothing": np.array([3.0, 3.0])}[part]
    q1s = np.radians(45.0 + th1)
    kind, qa, qb, foot, moved = travel._release_flight(_params(phi2, r, *c), 0.0, q1s,
                                                       q1s + np.radians(phi2 + th2))
    assert ContactKind(kind) == expected
    assert moved
    if expected == ContactKind.NONE:
        assert (qa, qb) == (np.radians(45.0), np.radians(45.0 + phi2))
    else:  # it stops where the part touches the circle (the bisection's clear end)
        assert np.degrees(abs(qa - q1)) < 1e-6 and np.degrees(abs(qb - q2)) < 1e-6
    if expected == ContactKind.LINK2:
        assert foot == pytest.approx(0.5, abs=1e-6)


# -- the slide, by what ends it: the tip on a circle through it at contact angle alpha, the
# finger deflected by (theta1, theta2), found by sampling such poses

SLIDES = {  # what ends it: (phi1, phi2, theta1, theta2 (deg), k1/k2, r, alpha, direction)
    "a sliding equilibrium": ((57.327, 24.281, -38.361, 0.992), 4.2319, 0.9171, 0.335006, -1.0),
    "the finger leaving the object": ((11.185, 60.356, -14.112, 36.923), 0.5853, 0.9973,
                                      1.510589, 1.0),
    "link 2 tangent at the tip": ((64.73, 1.439, -9.682, 30.766), 7.2145, 0.1128, 1.07228,
                                  1.0),
    "the deflection limit": ((6.539, 1.61, -16.801, 11.467), 8.9344, 0.1521, -0.150518, 1.0),
    "the finger straight at its reach": ((57.327, 24.281, -38.361, 0.992), 4.2319, 0.9171,
                                         0.335006, 1.0),
}
SLIDE_KINDS = dict(zip(SLIDES, (0, 5, 2, 4, 6), strict=True))


@pytest.mark.parametrize("end", list(SLIDES))
def test_slide_ends(end):
    from grasplib.simulate import _config

    (phi1, phi2, th1, th2), k1, r, alpha, sig = SLIDES[end]
    q1 = np.radians(phi1 + th1)
    q2 = q1 + np.radians(phi2 + th2)
    tip = _unit(q1) + _unit(q2)
    c = tip - r * np.array([np.sin(alpha), -np.cos(alpha)])
    p = np.zeros(len(PARAM_ROWS))
    p[:10] = np.radians(phi1), np.radians(phi2), k1, 1.0, MU, r, c[0], 1.0, c[1], 1.0
    p[10:] = 0.0, r, r, 0.0
    kind, qa, qb, a, lam = travel._release_slide(p, _config(Options()), 0.0, alpha, sig)
    assert kind == SLIDE_KINDS[end]
    if kind in (0, 5):  # a located stop or departure: the tip still on the circle
        t = _unit(qa) + _unit(qb)
        assert np.hypot(*(t - c)) == pytest.approx(r, abs=1e-9)
        assert sig * (a - alpha) >= 0.0  # (here both at once, at alpha)
    if kind == 0:  # the slide stops where a pushing normal force balances the springs
        assert lam > 0.0
