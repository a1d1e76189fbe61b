"""Finger kinematics and the shared geometric primitives (grasplib.geometry)."""

from __future__ import annotations

import numpy as np
import pytest

from grasplib import ContactKind, Finger, grasp_range
from grasplib.geometry import (
    bounding_box,
    first_contact,
    forward_kinematics,
    n_offsets,
    offset_axis,
    offsets,
    phi2_for_aspect,
    series_stiffness,
    tip_inverse_kinematics,
    wrap_angle,
)


def test_inverse_kinematics_inverts_forward_kinematics_on_both_elbows():
    rng = np.random.default_rng(4)
    q1, gamma = rng.uniform(-1.0, 2.0, 500), rng.uniform(0.01, 3.1, 500)
    for elbow in (1.0, -1.0):
        q2 = q1 + elbow * gamma
        tx, ty = forward_kinematics(q1, q2, 1.3)[2:]
        a1, a2, ok = tip_inverse_kinematics(tx, ty, 1.3, elbow)
        assert ok.all()
        np.testing.assert_allclose(wrap_angle(a1 - q1), 0.0, atol=1e-9)
        np.testing.assert_allclose(wrap_angle(a2 - q2), 0.0, atol=1e-9)
    # out of reach: flagged, never NaN
    a1, a2, ok = tip_inverse_kinematics(2.0 + 1e-6, 0.0)
    assert not ok and np.isfinite(a1) and np.isfinite(a2)


def test_wrap_angle_range_and_period():
    a = np.linspace(-20.0, 20.0, 4001)
    w = wrap_angle(a)
    assert np.all((w > -np.pi) & (w <= np.pi))
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert wrap_angle(np.pi) == pytest.approx(np.pi) and wrap_angle(-np.pi) == pytest.approx(np.pi)


def test_series_stiffness():
    assert series_stiffness(1.0, 1.0) == pytest.approx(0.5)
    assert series_stiffness(0.1, 1.0) == pytest.approx(0.1 / 1.1)
    assert series_stiffness(3.0, 7.0) == pytest.approx(series_stiffness(7.0, 3.0))


def test_offsets_are_the_grid_of_a_grasp_range():
    for f, r, dx in ((Finger(25, 45), 0.5, 0.05), (Finger(5, 0), 0.1, 0.02),
                     (Finger(80, 80), 0.9, 0.1)):
        xs = offsets(f.x_box, r, dx)
        assert xs.size == int(n_offsets(f.x_box, r, dx))
        np.testing.assert_array_equal(xs, grasp_range(f, r, dx=dx).x_c)
        assert xs[0] == 0.0 and xs[-1] <= f.x_box + r + 1e-9 < xs[-1] + dx
    np.testing.assert_array_equal(offset_axis(4, 0.1), [0.0, 0.1, 0.2, 0.3])
    # the tip on (or past) the centreline still has the offset 0
    assert offsets(-0.5, 0.1, 0.01).tolist() == [0.0]


def test_bounding_box_and_aspect_parameterisation_agree():
    for phi1, aspect in ((10.0, 0.75), (30.0, 1.0), (45.0, 2.0)):
        phi2 = phi2_for_aspect(phi1, aspect)
        x_box, y_box = bounding_box(phi1, phi2)
        assert y_box / x_box == pytest.approx(aspect)
    assert bounding_box(0.0, 0.0) == pytest.approx((2.0, 0.0))


def test_first_contact_height_against_a_sampled_finger():
    """The highest point of the rest finger under the object (its first contact) matches a
    dense sampling of both links."""
    rng = np.random.default_rng(5)
    n = 300
    p1, p2 = np.radians(rng.uniform(0, 90, n)), np.radians(rng.uniform(0, 90, n))
    r, xc = rng.uniform(0.05, 0.9, n), rng.uniform(0.0, 2.5, n)
    y0, kind = first_contact(p1, p2, r, xc)
    t = np.linspace(0.0, 1.0, 4001)[None, :]
    j2x, j2y = np.cos(p1)[:, None], np.sin(p1)[:, None]
    px = np.concatenate([t * j2x, j2x + t * np.cos(p1 + p2)[:, None]], axis=1)
    py = np.concatenate([t * j2y, j2y + t * np.sin(p1 + p2)[:, None]], axis=1)
    # lowest centre height at which the circle still touches a sampled point
    d = r[:, None] ** 2 - (px - xc[:, None]) ** 2
    with np.errstate(invalid="ignore"):
        top = np.where(d >= 0.0, py + np.sqrt(d), -np.inf).max(axis=1)
    hit = np.isfinite(top)
    assert np.array_equal(np.isfinite(y0), hit)
    np.testing.assert_allclose(y0[hit], top[hit], atol=2e-4)
    assert np.all(kind[hit] != ContactKind.NONE) and np.all(kind[~hit] == ContactKind.NONE)
