"""The engine on non-circular objects: invariants that can fail if the generalised contact
mechanics is wrong, and the circle as a special case of the ellipse and the superellipse."""

from __future__ import annotations

import numpy as np
import pytest

from grasplib import Finger, grasp_range, simulate, simulate_batch
from grasplib.contact import torque_residuals
from grasplib.shapes import Ellipse, Superellipse
from grasplib.tables import CONFIGURATIONS, RADII

MU = 2.0

#: non-circular objects of about the paper's middle size (units of l)
SHAPES = {
    "flat ellipse": Ellipse(0.5, 0.25),
    "tall ellipse": Ellipse(0.35, 0.7),
    "superellipse n=4": Superellipse(0.5, 0.5, 4.0),
    "rounded box n=8": Superellipse(0.45, 0.3, 8.0),
}
#: (phi1, phi2, k_ratio, x_c): designs and offsets that visit the contact cases
DESIGNS = [(25, 45, 0.1, 0.3), (25, 45, 0.1, 0.75), (40, 45, 0.1, 0.6), (45, 0, 0.1, 0.4),
           (20, 90, 0.1, 0.3), (60, 15, 1.0, 0.5), (10, 80, 10.0, 0.3), (45, 45, 0.1, 0.9),
           (5, 0, 0.1, 0.7), (30, 30, 1.0, 1.0)]


@pytest.fixture(scope="module")
def grasps():
    return [(name, simulate(Finger(p1, p2, k, MU), shape, xc))
            for name, shape in SHAPES.items() for p1, p2, k, xc in DESIGNS]


def _normals(g):
    """Outward normal angles (radians) of the recorded contacts: the history's ``alpha`` is
    the boundary parameter on a general shape."""
    return g.r.normal_angle(np.radians(g.history.alpha))


def test_the_cases_are_visited(grasps):
    seen = set()
    for _, g in grasps:
        seen |= set(g.history.case)
    assert seen == {"tip_stick", "tip_slide", "link2", "joint2", "link1"}


def test_torque_balance_residuals(grasps):
    for name, g in grasps:
        h, f = g.history, g.finger
        q1 = np.radians(f.phi1 + h.theta1)
        q2 = q1 + np.radians(f.phi2 + h.theta2)
        on2 = np.isin(h.case, ["tip_stick", "tip_slide", "link2"])
        k_t = f.k_ratio / (1.0 + f.k_ratio)
        r1, r2 = torque_residuals(q1, q2, h.contact[:, 0], h.contact[:, 1], _normals(g),
                                  h.f_N * k_t, h.f_T * k_t, on2, f.k_ratio, 1.0,
                                  np.radians(f.phi1), np.radians(f.phi2))
        assert np.max(np.abs(r1), initial=0) < 1e-8, (name, f, g.x_c)
        assert np.max(np.abs(r2), initial=0) < 1e-8, (name, f, g.x_c)


def test_contact_point_lies_on_the_boundary(grasps):
    for name, g in grasps:
        h = g.history
        gauge = g.r.gauge(h.contact[:, 0], h.contact[:, 1], g.x_c, h.center_y)
        assert np.allclose(gauge, 1.0, atol=1e-8), (name, g.finger, g.x_c)
        # and it is the boundary point the recorded parameter names
        px, py = g.r.point(np.radians(h.alpha), g.x_c, h.center_y)
        assert np.allclose(px, h.contact[:, 0], atol=1e-8)
        assert np.allclose(py, h.contact[:, 1], atol=1e-8)


def test_friction_cone(grasps):
    for _, g in grasps:
        h = g.history
        stick, ordinary = h.case == "tip_stick", h.event == "none"
        assert np.all(h.f_N[ordinary] >= -1e-12)
        inside = stick & ordinary
        assert np.all(np.abs(h.f_T[inside]) <= MU * h.f_N[inside] + 1e-9)
        assert np.allclose(np.abs(h.f_T[~stick]), MU * np.abs(h.f_N[~stick]), rtol=1e-12,
                           atol=1e-15)


def test_no_penetration(grasps):
    """No point of either link lies inside the object (the shape's own boundary, not a
    distance from its centre)."""
    s = np.linspace(0.0, 1.0, 201)[None, :]
    for name, g in grasps:
        h = g.history
        j2x, j2y, tx, ty = g.finger.forward(h.theta1, h.theta2)
        cy = h.center_y[:, None]
        ordinary = h.event == "none"
        for ax, ay, bx, by in ((0 * j2x, 0 * j2y, j2x, j2y), (j2x, j2y, tx, ty)):
            px = ax[:, None] + s * (bx - ax)[:, None]
            py = ay[:, None] + s * (by - ay)[:, None]
            d = g.r.distance(px, py, g.x_c, cy).min(axis=1)
            assert np.all(d[ordinary] >= -1e-8), (name, g.finger, g.x_c, d.min())
            assert np.all(d >= -1e-5), (name, g.finger, g.x_c)


def test_round_ellipse_and_superellipse_are_the_circle():
    """An ellipse with a = b and a superellipse with n = 2 reproduce the circle's outcomes
    and forces on a random sample of grasps at the three sizes."""
    rng = np.random.default_rng(11)
    n = 1500
    args = (rng.uniform(0, 90, n), rng.uniform(0, 90, n), rng.choice([0.1, 1.0, 10.0], n), MU)
    r, x = rng.choice(RADII, n), rng.uniform(0, 1.8, n)
    circle = simulate_batch(*args, r, x)
    fin = np.isfinite(circle.max_force)
    for obj in (Ellipse(r, r), Superellipse(r, r, 2.0)):
        other = simulate_batch(*args, obj, x)
        assert np.array_equal(other.outcome, circle.outcome), type(obj).__name__
        np.testing.assert_array_equal(np.isfinite(other.max_force), fin)
        np.testing.assert_allclose(other.max_force[fin], circle.max_force[fin], rtol=2e-3,
                                   atol=1e-9)


def test_round_ellipse_gives_the_table_rows():
    """Tables 3 and 4 rows (grasp range and mean force) of A-F at r = 0.1, 0.5, 0.9 are the
    same for the circle and for the round ellipse (each solved as one batch)."""
    from grasplib.sweep import batch_ranges

    cells = [(name, r) for name in "ABCDEF" for r in RADII]
    fingers = [Finger(*CONFIGURATIONS[name], 0.1, MU) for name, _ in cells]
    circles = batch_ranges(fingers, [r for _, r in cells])
    ellipses = batch_ranges(fingers, [Ellipse(r, r) for _, r in cells])
    for cell, c, e in zip(cells, circles, ellipses, strict=True):
        assert e.x_c_max == c.x_c_max, cell
        assert np.array_equal(e.success, c.success), cell
        assert e.mean_force == pytest.approx(c.mean_force, rel=1e-3, abs=1e-9), cell
        # failures may differ in kind where the straight finger jams at its tip
        assert np.count_nonzero(e.outcome != c.outcome) <= 2, cell


def test_superellipse_n2_is_the_ellipse():
    rng = np.random.default_rng(5)
    n = 800
    args = (rng.uniform(0, 90, n), rng.uniform(0, 90, n), rng.choice([0.1, 1.0, 10.0], n), MU)
    a, b = rng.uniform(0.2, 0.8, n), rng.uniform(0.2, 0.8, n)
    b = np.clip(b, a / 3, 3 * a)
    x = rng.uniform(0, 1.6, n)
    e = simulate_batch(*args, Ellipse(a, b), x)
    s = simulate_batch(*args, Superellipse(a, b, 2.0), x)
    assert np.array_equal(e.outcome, s.outcome)
    fin = np.isfinite(e.max_force)
    np.testing.assert_allclose(s.max_force[fin], e.max_force[fin], rtol=2e-3, atol=1e-9)


def test_scale_invariance_of_a_shape():
    """Scaling the finger and the object together changes nothing normalised."""
    f1, f2 = Finger(25, 45, 0.1, MU), Finger(25, 45, 0.1, MU, length=3.0)
    g1 = grasp_range(f1, Ellipse(0.5, 0.3))
    g2 = grasp_range(f2, Ellipse(1.5, 0.9))
    assert g1.x_c_max == g2.x_c_max
    np.testing.assert_array_equal(g1.outcome, g2.outcome)
    np.testing.assert_allclose(g1.max_force, g2.max_force, rtol=1e-9, atol=1e-12,
                               equal_nan=True)


def test_shapes_of_mixed_classes_are_refused():
    from grasplib.sweep import batch_ranges
    f = Finger(25, 45, 0.1, MU)
    with pytest.raises(TypeError, match="one class"):
        batch_ranges([f, f], [Ellipse(0.5, 0.3), 0.5])


def test_sweeps_take_a_shape_family():
    """Each cell of a sweep over a family equals grasp_range on the family's object (the
    length and the width normalisation); the family is part of the sweep's inputs."""
    from grasplib import sweep_length, sweep_width
    from grasplib.shapes import ShapeFamily

    fam = ShapeFamily("ellipse_area", 0.5)
    s = sweep_length(phi1=(25.0, 45.0), phi2=(0.0, 45.0), k_ratio=(0.1,), r=(0.3, 0.6), dx=0.05,
                     jobs=1, progress=False, shape=fam)
    for i_r, r in enumerate((0.3, 0.6)):
        for i, p1 in enumerate((25.0, 45.0)):
            for j, p2 in enumerate((0.0, 45.0)):
                g = grasp_range(Finger(p1, p2, 0.1, MU), fam.make(r), dx=0.05)
                assert s["x_c_max"][0, i_r, i, j] == g.x_c_max
                np.testing.assert_allclose(s["mean_force"][0, i_r, i, j], g.mean_force,
                                           rtol=1e-12, equal_nan=True)
    assert s.meta["inputs"]["shape"] == {"kind": "ellipse_area", "value": 0.5}
    box = ShapeFamily("superellipse", 4.0)
    w = sweep_width(phi1=(25.0,), aspect=(1.0,), k_ratio=(0.1,), r=(0.5,), dx=0.05, jobs=1,
                    progress=False, shape=box)
    f = Finger.from_width(25.0, 1.0, 0.1, MU)
    g = grasp_range(f, box.make(0.5 * f.x_box), dx=0.05, normalise="x_box")
    assert w["x_c_max"][0, 0, 0, 0] == g.x_c_max
    circle = sweep_length(phi1=(25.0,), phi2=(45.0,), k_ratio=(0.1,), r=(0.5,), dx=0.05, jobs=1,
                          progress=False)
    assert "shape" not in circle.meta["inputs"]
    with pytest.raises(ValueError, match="aspect"):
        ShapeFamily("ellipse_width", 9.0)
    with pytest.raises(TypeError, match="shape"):
        sweep_length(phi1=(25.0,), phi2=(45.0,), shape="ellipse")
