"""Tests of grasplib.studyplots (drawing) and of the study helpers it draws from."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from grasplib import (  # noqa: E402
    Finger,
    grasp_range,
    simulate,
    studies,  # noqa: E402
)
from grasplib import studyplots as sp  # noqa: E402
from grasplib.sweep import GraspRange  # noqa: E402
from grasplib.tables import Row  # noqa: E402


def test_batch_ranges_match_grasp_range():
    cells = [(Finger(25, 45), 0.5), (Finger(40, 45, k_ratio=10.0), 0.9),
             (Finger(5, 0, mu=0.5), 0.1)]
    batched = studies.batch_ranges([f for f, _ in cells], [r for _, r in cells], dx=0.05)
    for (f, r), b in zip(cells, batched, strict=True):
        one = grasp_range(f, r, dx=0.05)
        assert isinstance(b, GraspRange)
        np.testing.assert_array_equal(b.x_c, one.x_c)
        np.testing.assert_array_equal(b.outcome, one.outcome)
        assert b.x_c_max == one.x_c_max
        assert (math.isnan(b.mean_force) and math.isnan(one.mean_force)) or \
            b.mean_force == pytest.approx(one.mean_force, rel=1e-9)


def test_batch_ranges_width_normalisation_matches():
    """In width units (x_box = 0.85 l here) every offset and force of the batch equals the
    single grasp simulated in link units and converted by hand."""
    f = Finger(40.0, 45.0, 0.1)
    b = studies.batch_ranges([f], [0.5 * f.x_box], dx=0.1, normalise="x_box")[0]
    assert b.x_c[1] == pytest.approx(0.1) and b.success.any() and not b.success.all()
    for x, ok, force in zip(b.x_c, b.success, b.max_force, strict=True):
        g = simulate(f, 0.5 * f.x_box, x * f.x_box)
        assert g.success == ok, x
        assert force == pytest.approx(g.max_force * f.x_box / f.length, rel=1e-9, abs=1e-12)


def test_batch_ranges_validates():
    with pytest.raises(ValueError):
        studies.batch_ranges([Finger(25, 45)], [0.5, 0.9])
    with pytest.raises(ValueError):
        studies.batch_ranges([Finger(25, 45)], [0.5], normalise="width")


def test_table_rows_batch_attaches_published_values():
    rows = studies.table_rows_batch("table3", ["A*"], dx=0.05, radii=(0.1, 0.5, 0.9))
    assert {r.measure for r in rows} == {"x_c_max", "mean_force"}
    assert [r.paper for r in rows if r.measure == "x_c_max"] == [0.96, 0.81, 0.44]
    rows4 = studies.table_rows_batch("table4", ["C"], dx=0.1)
    assert [r.paper for r in rows4 if r.measure == "x_c_max"] == [0.98, 0.86, 0.42]
    with pytest.raises(ValueError):
        studies.table_rows_batch("table5", ["A"])


def test_comparison_table_one_measure_per_table():
    rows = [Row("table4", "C", 5.0, 0.0, r, m, 0.5, 0.4)
            for r in (0.1, 0.5, 0.9) for m in ("x_c_max", "mean_force")]
    rows += [Row("table4", "A", 25.0, 45.0, r, m, 0.4, 0.5)
             for r in (0.1, 0.5, 0.9) for m in ("x_c_max", "mean_force")]
    html = studies.comparison_table(rows, measure="x_c_max")
    assert "withheld" not in html
    assert html.count("-0.10") == 3 and html.count("+0.10") == 3
    assert "mean force" not in html and html.startswith("<table")
    with pytest.raises(ValueError):
        studies.comparison_table(rows, measure="force")


def test_html_table_escapes():
    html = studies.html_table(["a<b"], [["<script>"]], caption="x & y")
    assert "<script>" not in html and "&lt;script&gt;" in html and "x &amp; y" in html


def test_plot_panels_and_grids(tmp_path):
    sweep = studies.study_sweep("length", fast=True)
    fig = sp.plot_panels(sweep, "x_c_max", sp.panel_levels(0.05, 1.0), label="x",
                         marks={"A": (25.0, 45.0), "A*": (25.0, 40.0)}, mark_panel=(0.1, 0.9),
                         mark_offsets={"A*": (6, -14)})
    assert len(fig.axes) == 10  # 9 panels and a colour bar
    assert fig.get_figwidth() <= 7.5  # shown at natural size in the text column
    texts = [t for ax in fig.axes for t in ax.texts]
    assert {t.get_text() for t in texts} == {"A", "A*"}
    assert all(t.get_fontsize() >= 9 for t in texts)
    a, a_star = sorted(texts, key=lambda t: t.get_text())
    assert a.xyann[1] > 0 > a_star.xyann[1]  # the two labels go to opposite sides
    plt.close(fig)
    fig, ax = plt.subplots()
    mesh = sp.plot_value_grid(ax, [0, 15, 30], [0, 15], np.array([[0.1, np.nan], [0.2, 0.3],
                                                                 [0.4, 0.5]]), vmin=0, vmax=1)
    assert mesh is not None
    sp.plot_matrix(ax, np.ones((2, 3)), np.zeros((2, 3)), ["a", "b"], ["x", "y", "z"],
                   vmin=-1, vmax=1)
    plt.close(fig)
    fig = sp.plot_configurations({"A": (25, 45), "B": (40, 45)}, normalise="x_box",
                                 objects=[0.5])
    fig.savefig(tmp_path / "c.png")
    plt.close(fig)
    with pytest.raises(ValueError):
        sp.plot_configurations({"A": (25, 45)}, normalise="width")


def test_panel_levels():
    lv = sp.panel_levels(0.05, 1.0)
    assert lv[0] == 0.0 and lv[-1] == 1.0 and len(lv) == 21


def test_experiment_template_is_empty_and_loads():
    exp = studies.load_experiment()
    assert len(exp) == 0
    header = [ln for ln in studies.EXPERIMENT_TEMPLATE.read_text().splitlines()
              if ln and not ln.startswith("#")][0]
    assert header.split(",") == list(studies.EXPERIMENT_COLUMNS)


def test_experiment_roundtrip_and_overlay(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text(",".join(studies.EXPERIMENT_COLUMNS) + "\n"
                    "30,45,0.45,4.5,0.127,0.0635,0.1016,0.05,5,made up for the test\n"
                    "60,15,4.5,0.45,0.127,0.1143,,,1,\n")
    exp = studies.load_experiment(path)
    assert len(exp) == 2
    assert exp.k_ratio[0] == pytest.approx(0.1)
    assert exp.r_over_l[0] == pytest.approx(0.5)
    assert exp.x_c_max_over_l[0] == pytest.approx(0.8)
    k1 = 0.45e-3 * 180 / math.pi
    kt = k1 * 10 * k1 / (k1 + 10 * k1)
    assert exp.force_norm[0] == pytest.approx(0.05 * 0.127 / kt)
    assert math.isnan(exp.x_c_max_over_l[1])
    sel = exp.select(0.1, 0.5)
    assert len(sel) == 1
    fig, ax = plt.subplots()
    assert sp.overlay_experiment(ax, sel) == 1
    plt.close(fig)


def test_experiment_missing_columns(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("phi1_deg,phi2_deg\n1,2\n")
    with pytest.raises(ValueError, match="missing columns"):
        studies.load_experiment(path)
