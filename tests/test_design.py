"""The gripper optimiser (grasplib.design): search, baselines, task definitions, units, CLI.

Small point sets keep this file fast (a few seconds per search); the benchmark
(benchmarks/bench_design.py) times the full-size search.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from grasplib import Finger, simulate_batch
from grasplib.design import (
    PAPER_A,
    Design,
    DesignResult,
    Task,
    evaluate,
    grid_designs,
    optimise,
    pareto_front,
    rest_extent,
)

ROOT = Path(__file__).resolve().parents[1]
N = 16  # points of the small tasks


@pytest.fixture(scope="module")
def task() -> Task:
    return Task(radius=(0.3, 0.9), offset=(0.0, 1.2), mu=2.0)


@pytest.fixture(scope="module")
def result(task) -> DesignResult:
    return optimise(task, points=N, seed=0)


def _no_better(sr: float, mf: float, rates, forces, tie: float) -> bool:
    """The optimiser's rule: ``(sr, mf)`` is within ``tie`` of the best rate of ``rates``, and
    no design within ``tie`` of that best has a lower mean force."""
    rates, forces = np.asarray(rates), np.asarray(forces)
    top = rates.max()
    near = rates >= top - tie - 1e-12
    f = np.where(np.isfinite(forces), forces, np.inf)
    return bool(sr >= top - tie - 1e-12 and np.all(f[near] >= (mf if math.isfinite(mf)
                                                                else np.inf) - 1e-12))


def test_optimum_is_at_least_as_good_as_every_design_evaluated(result):
    a = result.evaluated
    assert result.ok and result.finger is not None
    assert a["phi1"].size > 100  # a real search happened
    feas = a["feasible"]
    assert feas.sum() > 0
    tie = result.constraints["tie"]
    assert tie == 0.01
    assert _no_better(result.success_rate, result.mean_force, a["success_rate"][feas],
                      a["mean_force"][feas], tie)
    assert result.travel >= result.constraints["min_travel"]
    assert result.n_solver_failures == 0


def test_with_no_tie_the_optimum_has_the_highest_success_rate(task):
    res = optimise(task, points=8, seed=1, tie=0.0, baselines=False)
    a = res.evaluated
    assert res.success_rate == a["success_rate"][a["feasible"]].max()
    assert _no_better(res.success_rate, res.mean_force, a["success_rate"][a["feasible"]],
                      a["mean_force"][a["feasible"]], 0.0)


def test_optimum_beats_every_cell_of_the_5_degree_grid(task, result):
    """Every cell of the shipped grid (k1/k2 = 0.1, 1, 10) recomputed on the same points,
    not just the optimiser's shortlist of them, under the same constraints."""
    cells = grid_designs(5.0, (0.1, 1.0, 10.0))
    m = evaluate(cells, task, points=N, seed=0)
    rate, travel = m["success_rate"], m["travel"]
    feasible = travel >= result.constraints["min_travel"]
    assert feasible.any()
    tie = result.constraints["tie"]
    # the optimum is within the tie of the best cell, and no better by the same rule
    assert result.success_rate >= rate[feasible].max() - tie - 1e-12
    both_r = np.r_[rate[feasible], result.success_rate]
    both_f = np.r_[m["mean_force"][feasible], result.mean_force]
    assert _no_better(result.success_rate, result.mean_force, both_r, both_f, tie)
    grid = result.baseline["grid"]
    assert _no_better(result.success_rate, result.mean_force,
                      [result.success_rate, grid.success_rate],
                      [result.mean_force, grid.mean_force], tie)
    # the baseline is a real cell of the grid, with its measures on these points
    i = int(np.nonzero((cells == [grid.phi1, grid.phi2, grid.k_ratio]).all(axis=1))[0][0])
    assert grid.success_rate == pytest.approx(rate[i])
    assert grid.feasible and feasible[i]


def test_baseline_A_is_design_A_on_the_same_points(task, result):
    a = result.baseline["A"]
    assert (a.phi1, a.phi2, a.k_ratio) == PAPER_A
    r, x, w = task.points(N, 0)
    res = simulate_batch(*PAPER_A, task.mu, r, x)
    assert a.success_rate == pytest.approx(float((res.success * w).sum()))
    assert result.success_rate >= a.success_rate - result.constraints["tie"]


def test_paper_setting_lands_in_the_paper_optimum_region():
    """One radius (the paper's r/l = 0.9, where it places A inside the optimum), offsets 0 to
    0.8 l in steps of 0.02 l (the paper's quadrature, as samples). The paper's region is phi1
    about 25-45 deg (it says phi1 can vary by some 30 deg with little effect), phi2 about
    45 deg, k1 < k2. Tolerance: phi1 in [14, 45] (the success plateau is flat in phi1 and the
    default reaction-travel bound, l sin(phi1) >= 0.25 l, allows phi1 down to 14.5 deg),
    phi2 in [35, 55], k1/k2 < 1; and the optimum grasps at least as much as A."""
    x = np.linspace(0.0, 0.8, 41)
    res = optimise(Task(radius=np.full(x.size, 0.9), offset=x), seed=0)
    f = res.finger
    assert 14.0 <= f.phi1 <= 45.0, f
    assert 35.0 <= f.phi2 <= 55.0, f
    assert f.k_ratio < 1.0, f
    assert res.success_rate >= res.baseline["A"].success_rate - res.constraints["tie"]


def test_evaluate_matches_the_engine():
    t = Task(radius=np.array([0.5, 0.5, 0.9]), offset=np.array([0.1, 0.9, 0.3]),
             weights=np.array([1.0, 1.0, 2.0]))
    m = evaluate([[25, 45, 0.1], [0, 0, 0.1]], t)
    res = simulate_batch(25, 45, 0.1, 2.0, [0.5, 0.5, 0.9], [0.1, 0.9, 0.3])
    w = np.array([0.25, 0.25, 0.5])
    assert m["success_rate"][0] == pytest.approx(float((res.success * w).sum()))
    assert m["travel"][1] == 0.0  # a flat finger is at the deflection limit at once
    if res.success.any():
        f = (res.max_force * res.success * w).sum() / (res.success * w).sum()
        assert m["mean_force"][0] == pytest.approx(f)


def test_constraints_are_met_same_seed_same_result_and_infeasible_is_reported(task):
    kw = dict(points=16, seed=3, max_width=1.6, max_height=1.3, min_travel=0.3, baselines=False)
    res = optimise(task, **kw)
    assert res.ok
    wd, ht = rest_extent(res.finger.phi1, res.finger.phi2)
    assert wd <= 1.6 + 1e-9 and ht <= 1.3 + 1e-9 and res.travel >= 0.3
    assert res.success_rate > 0
    assert all(p.width <= 1.6 + 1e-9 and p.feasible for p in res.pareto)
    again = optimise(task, **kw)
    assert again.finger == res.finger
    np.testing.assert_equal((again.success_rate, again.mean_force),
                            (res.success_rate, res.mean_force))
    for k in ("phi1", "phi2", "k_ratio", "success_rate", "travel"):
        np.testing.assert_array_equal(again.evaluated[k], res.evaluated[k])
    assert not np.array_equal(task.points(8, 3)[0], task.points(8, 4)[0])
    # no finger 0.05 l wide is also under 0.05 l high: nothing is feasible, and it says so
    none = optimise(task, points=8, max_width=0.05, max_height=0.05)
    assert not none.ok and none.finger is None and "max_width" in none.message
    assert "no design found" in none.summary()


def test_pareto_front_is_non_dominated(result):
    sr = np.array([p.success_rate for p in result.pareto])
    mf = np.array([p.mean_force for p in result.pareto])
    assert len(sr) >= 2 and np.all(np.diff(sr) > 0) and np.all(np.diff(mf) > 0)
    assert result.pareto[-1].success_rate == result.success_rate
    np.testing.assert_array_equal(pareto_front([0.5, 0.6, 0.6, 0.4], [1.0, 2.0, 0.5, 0.1]),
                                  [3, 2])


def test_rest_extent_is_the_bounding_box_for_design_A():
    f = Finger(25, 45)
    wd, ht = rest_extent(25, 45)
    assert (wd, ht) == pytest.approx((f.x_box, f.y_box))
    assert rest_extent(10, 90)[0] == pytest.approx(math.cos(math.radians(10)))  # joint 2 sticks out


def test_from_physical_converts_millimetres_and_newtons():
    t = Task.from_physical(radius_mm=(10, 30), offset_mm=(0, 40), link_mm=60, mu=1.5, k1=0.2)
    assert t.radius == pytest.approx((10 / 60, 0.5)) and t.offset == pytest.approx((0, 40 / 60))
    assert t.mu == 1.5 and t.length_mm == 60
    assert t.to_l(120) == pytest.approx(2.0) and t.to_mm(0.5) == pytest.approx(30.0)
    # f_R l / k_T = 1 with k_T = k1 / (1 + k1/k2) = 0.1 N m/rad and l = 0.06 m -> 1.667 N
    assert t.force_newtons(1.0, 1.0) == pytest.approx(0.1 / 0.06)
    s = Task.from_physical(radius_mm=np.array([12.7, 63.5]), offset_mm=np.array([0, 50.8]),
                           link_mm=127)
    np.testing.assert_allclose(s.points()[0], [0.1, 0.5])
    d = Design(25, 45, 0.1, 0.5, 0.2, 0.4, 1.2, 1.3, True)
    res = DesignResult(None, 0.5, 0.2, 0.4, d, [], {}, {"phi1": np.zeros(1)}, t, {}, 1, 0, 1, 0,
                       0.0)
    ph = res.physical()
    assert ph["width_mm"] == pytest.approx(72.0) and ph["travel_mm"] == pytest.approx(24.0)
    assert ph["mean_force_N"] == pytest.approx(0.2 * (0.2 / 1.1) / 0.06)
    assert ph["k2_Nm_per_rad"] == pytest.approx(2.0)


BAD_TASKS = [
    (dict(radius=0.0, offset=(0, 1)), ValueError, "radius"),
    (dict(radius=(0.5, 0.1), offset=(0, 1)), ValueError, "radius"),
    (dict(radius=(0.1, 0.2, 0.3), offset=(0, 1)), ValueError, "radius"),
    (dict(radius="0.5", offset=(0, 1)), TypeError, "radius"),
    (dict(radius=0.5, offset=(-0.1, 1)), ValueError, "offset"),
    (dict(radius=0.5, offset=(0, math.nan)), ValueError, "offset"),
    (dict(radius=0.5, offset=None), TypeError, "offset"),
    (dict(radius=[0.1, 0.2], offset=[0.1, 0.2, 0.3]), ValueError, "same length"),
    (dict(radius=0.5, offset=(0, 1), mu=-1), ValueError, "mu"),
    (dict(radius=0.5, offset=(0, 1), mu=True), TypeError, "mu"),
    (dict(radius=0.5, offset=(0, 1), weights=[1.0]), ValueError, "weights"),
    (dict(radius=[0.5, 0.6], offset=(0, 1), weights=[1.0, -1.0]), ValueError, "weights"),
    (dict(radius=[0.5, 0.6], offset=(0, 1), weights=[0.0, 0.0]), ValueError, "weights"),
    (dict(radius=0.5, offset=(0, 1), k1=0.0), ValueError, "k1"),
]


@pytest.mark.parametrize("kwargs, exc, name", BAD_TASKS)
def test_bad_task_definitions_name_the_parameter(kwargs, exc, name):
    with pytest.raises(exc, match=name):
        Task(**kwargs)


BAD_OPTIMISE = [
    (dict(task="task"), TypeError, "task"),
    (dict(k_ratio=(0.0, 1.0)), ValueError, r"k_ratio\[0\]"),
    (dict(k_ratio=(10.0, 1.0)), ValueError, "k_ratio"),
    (dict(k_ratio=1.0), TypeError, "k_ratio"),
    (dict(max_width=-1.0), ValueError, "max_width"),
    (dict(max_height=0.0), ValueError, "max_height"),
    (dict(min_travel=-0.1), ValueError, "min_travel"),
    (dict(points=0), ValueError, "points"),
    (dict(points=2.5), TypeError, "points"),
    (dict(seed=-1), ValueError, "seed"),
    (dict(options="fast"), TypeError, "options"),
    (dict(tie=1.5), ValueError, "tie"),
]


@pytest.mark.parametrize("kwargs, exc, name", BAD_OPTIMISE)
def test_bad_optimise_arguments_name_the_parameter(task, kwargs, exc, name):
    kwargs = dict(kwargs)
    t = kwargs.pop("task", task)
    with pytest.raises(exc, match=name):
        optimise(t, **kwargs)


def test_from_physical_rejects_bad_link_length():
    with pytest.raises(ValueError, match="link_mm"):
        Task.from_physical(radius_mm=10, offset_mm=(0, 40), link_mm=0)
    with pytest.raises(ValueError, match="length_mm|from_physical"):
        Task(radius=0.5, offset=(0, 1)).to_mm(1.0)


def _cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "grasplib", "design", *args], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=120)


def test_cli_design_json():
    p = _cli("--radius", "0.1", "0.6", "--offset", "0", "0.8", "--points", "8", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["ok"] and out["n_points"] == 8
    assert set(out["baseline"]) >= {"A"} and out["best"]["success_rate"] >= 0
    assert 0 <= out["best"]["phi1"] <= 90 and out["seconds"] > 0
    assert "done in" in p.stderr  # the progress line


def test_cli_design_text_and_bad_flag():
    p = _cli("--radius", "0.5", "--offset", "0", "0.8", "--points", "4", "--max-width", "1.5",
             "--no-progress")
    assert p.returncode == 0, p.stderr
    assert "optimum" in p.stdout and "baseline A" in p.stdout and " s" in p.stdout
    assert p.stderr == ""
    bad = _cli("--radius", "0.1", "0.2", "0.3", "--offset", "0", "1", "--points", "4")
    assert bad.returncode == 2 and "--radius" in bad.stderr
    bad = _cli("--radius", "0.1", "--offset", "0", "1", "--points", "0")
    assert bad.returncode == 2 and "--points" in bad.stderr
