"""The analysis of the chapter "Beyond circles" (grasplib.shape_study)."""

from __future__ import annotations

import numpy as np
import pytest

from grasplib import Finger, grasp_range
from grasplib import shape_study as ss
from grasplib.shapes import Ellipse, Superellipse


def test_families_keep_area_or_width():
    r = 0.5
    for v, e in zip((1 / 3, 1.0, 3.0), ss.family_objects("ellipse_area", (1 / 3, 1.0, 3.0), r),
                    strict=True):
        assert float(e.area) == pytest.approx(np.pi * r * r)
        assert float(e.b / e.a) == pytest.approx(v)
    for v, e in zip((0.5, 2.0), ss.family_objects("ellipse_width", (0.5, 2.0), r), strict=True):
        assert float(e.a) == r and float(e.b) == pytest.approx(v * r)
    s4 = ss.family_objects("superellipse", (4.0,), r)[0]
    assert isinstance(s4, Superellipse) and float(s4.n) == 4.0 and float(s4.a) == r
    with pytest.raises(ValueError, match="family"):
        ss.family_objects("square", (1.0,))


def test_plateau_centre_picks_the_middle_of_ties():
    g = np.zeros((5, 5))
    g[1:4, 2:5] = 1.0
    g[0, 0] = np.nan
    assert ss.plateau_centre(g) == (2, 3)
    g[4, 0] = 2.0
    assert ss.plateau_centre(g) == (4, 0)


def test_range_grid_equals_single_ranges():
    designs = [(25.0, 45.0), (45.0, 0.0)]
    objects = [0.5, Ellipse(0.5, 0.25), Ellipse(0.4, 0.6)]
    x = ss.range_grid(designs, objects, dx=0.05)
    for i, (p1, p2) in enumerate(designs):
        for j, obj in enumerate(objects):
            assert x[i, j] == grasp_range(Finger(p1, p2, 0.1, 2.0), obj, dx=0.05).x_c_max


def test_verdicts_are_consistent():
    rows = ss.shape_verdicts("ellipse_area", (0.5, 1.0), phi_step=45.0, dx=0.1,
                             designs={"A": (25.0, 45.0), "F": (45.0, 0.0)})
    assert len(rows) == 4
    for v in rows:
        assert v.gap >= 0.0 and v.best >= v.x_c_max
        assert v.near == (v.gap <= 0.05 + 1e-9)
    # the best of an object is shared by its rows and is at least each design's range
    for value in (0.5, 1.0):
        same = [v for v in rows if v.value == value]
        assert len({v.best for v in same}) == 1
        assert same[0].best >= max(v.x_c_max for v in same)


def test_optima_on_family_use_their_own_panel():
    opt = [ss.PanelOptimum(0.1, 0.5, 25.0, 45.0, 0.8), ss.PanelOptimum(10.0, 0.1, 45.0, 0.0, 0.9)]
    x = ss.optima_on_family(opt, "ellipse_width", (1.0,), dx=0.1)
    assert x[0, 0] == grasp_range(Finger(25, 45, 0.1, 2.0), Ellipse(0.5, 0.5), dx=0.1).x_c_max
    assert x[1, 0] == grasp_range(Finger(45, 0, 10.0, 2.0), Ellipse(0.1, 0.1), dx=0.1).x_c_max
