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
from scipy.stats import norm

from grasplib import Finger, simulate_batch
from grasplib.design import (
    PAPER_A,
    STREAM_RESCORE,
    STREAM_VALIDATION,
    Design,
    DesignResult,
    Task,
    evaluate,
    grid_designs,
    optimise,
    pareto_front,
    rest_extent,
)
from grasplib.stats import paired_difference, wilson_interval

ROOT = Path(__file__).resolve().parents[1]
N = 16  # points of the small tasks


@pytest.fixture(scope="module")
def task() -> Task:
    return Task(radius=(0.3, 0.9), offset=(0.0, 1.2), mu=2.0)


@pytest.fixture(scope="module")
def result(task) -> DesignResult:
    return optimise(task, points=N, seed=0)


def _no_better(sr: float, mf: float, rates, forces, tie: float) -> bool:
    """The fixed-tolerance rule: ``(sr, mf)`` is within ``tie`` of the best rate of ``rates``,
    and no design within ``tie`` of that best has a lower mean force."""
    rates, forces = np.asarray(rates), np.asarray(forces)
    top = rates.max()
    near = rates >= top - tie - 1e-12
    f = np.where(np.isfinite(forces), forces, np.inf)
    return bool(sr >= top - tie - 1e-12 and np.all(f[near] >= (mf if math.isfinite(mf)
                                                                else np.inf) - 1e-12))


def _rescore_sample(task, res):
    return task.sample(res.rescore_points, res.seed, STREAM_RESCORE)


def test_optimum_is_the_gentlest_of_the_candidates_tied_with_the_best(task, result):
    """The choice on the re-score sample: the optimum's rate cannot be told from the highest
    (the paired interval of the difference includes 0), no candidate tied so has a lower mean
    force, and the candidate of highest rate is named when it is another."""
    a = result.evaluated
    assert result.ok and result.finger is not None
    assert a["phi1"].size > 100  # a real search happened
    assert result.constraints["tie"] is None
    rs = result.rescored
    assert result.rescore_points == 16 * N and rs["phi1"].size >= 10
    feas = rs["feasible"]
    top = int(np.flatnonzero(feas)[np.argmax(rs["success_rate"][feas])])
    r, x, _ = _rescore_sample(task, result)
    ok = simulate_batch(result.finger.phi1, result.finger.phi2, result.finger.k_ratio,
                        task.mu, r, x).success
    assert result.success_rate == pytest.approx(ok.mean())  # re-scored on the iid stream
    top_ok = simulate_batch(rs["phi1"][top], rs["phi2"][top], rs["k_ratio"][top], task.mu,
                            r, x).success
    m, lo, hi = paired_difference(top_ok, ok)
    assert lo <= 1e-12 and m >= -1e-12
    tied = feas & (rs["diff_low"] <= 1e-12)
    assert np.all(rs["mean_force"][tied] >= result.mean_force - 1e-12)
    if rs["success_rate"][top] > result.success_rate:
        u = result.runner_up
        assert (u.phi1, u.phi2, u.k_ratio) == (rs["phi1"][top], rs["phi2"][top],
                                               rs["k_ratio"][top])
    else:
        assert result.runner_up is None
    lo, hi = result.success_ci
    assert (lo, hi) == pytest.approx(wilson_interval(int(ok.sum()), ok.size))
    assert result.travel >= result.constraints["min_travel"]
    assert result.n_solver_failures == 0


def test_with_no_tie_the_optimum_has_the_highest_success_rate(task):
    res = optimise(task, points=8, seed=1, tie=0.0, baselines=False)
    rs = res.rescored
    assert res.success_rate == rs["success_rate"][rs["feasible"]].max()
    assert res.runner_up is None
    assert _no_better(res.success_rate, res.mean_force, rs["success_rate"][rs["feasible"]],
                      rs["mean_force"][rs["feasible"]], 0.0)


def test_no_cell_of_the_5_degree_grid_grasps_significantly_more(task, result):
    """Every cell of the shipped grid (k1/k2 = 0.1, 1, 10), not just the optimiser's
    shortlist, on the re-score sample under the same constraints: none grasps more than the
    optimum beyond the paired interval at a Bonferroni-corrected level (95 % over all
    cells)."""
    cells = grid_designs(5.0, (0.1, 1.0, 10.0))
    m = evaluate(cells, task, points=result.rescore_points, seed=0, stream=STREAM_RESCORE)
    feasible = m["travel"] >= result.constraints["min_travel"]
    assert feasible.any()
    opt = evaluate([[result.best.phi1, result.best.phi2, result.best.k_ratio]], task,
                   points=result.rescore_points, seed=0, stream=STREAM_RESCORE)
    assert opt["success_rate"][0] == pytest.approx(result.success_rate)
    z = norm.ppf(1 - 0.025 / len(cells))
    for i in np.flatnonzero(feasible):
        _, lo, _ = paired_difference(m["success"][i], opt["success"][0], z=z)
        assert lo <= 0, cells[i]
    # the grid baseline is a real cell of the grid, chosen by rate on the search's points,
    # with its measures on the re-score sample
    grid = result.baseline["grid"]
    i = int(np.nonzero((cells == [grid.phi1, grid.phi2, grid.k_ratio]).all(axis=1))[0][0])
    assert grid.success_rate == pytest.approx(m["success_rate"][i])
    assert grid.feasible and feasible[i]


def test_baseline_A_is_design_A_on_the_same_points(task, result):
    a = result.baseline["A"]
    assert (a.phi1, a.phi2, a.k_ratio) == PAPER_A
    r, x, _ = _rescore_sample(task, result)
    res = simulate_batch(*PAPER_A, task.mu, r, x)
    assert a.success_rate == pytest.approx(float(res.success.mean()))
    assert a.n_points == result.rescore_points and a.ci_low <= a.success_rate <= a.ci_high


def test_validation_draws_from_a_stream_the_search_never_used(task, result):
    """The optimum, A and the grid cell on the validation sample, which is
    ``Task.sample(n, seed, STREAM_VALIDATION)`` and shares no point with the search's Sobol set
    or the re-score sample; the differences are the paired ones on it."""
    v = result.validation
    assert v.stream == STREAM_VALIDATION != STREAM_RESCORE
    assert v.n_points == result.validation_points == 16 * N and not v.exact
    rv, xv, _ = task.sample(v.n_points, result.seed, STREAM_VALIDATION)
    rs, xs, _ = task.points(N, result.seed)
    rr, xr, _ = _rescore_sample(task, result)
    for other in (rs, rr):
        assert not np.intersect1d(rv, other).size
    for other in (xs, xr):
        assert not np.intersect1d(xv, other).size
    assert list(v.designs) == ["optimum", "A", "grid"]
    ok = {k: simulate_batch(d.phi1, d.phi2, d.k_ratio, task.mu, rv, xv).success
          for k, d in v.designs.items()}
    for k, d in v.designs.items():
        assert d.success_rate == pytest.approx(ok[k].mean())
        assert (d.ci_low, d.ci_high) == pytest.approx(wilson_interval(int(ok[k].sum()),
                                                                      v.n_points))
        if k != "optimum":
            assert v.difference[k] == pytest.approx(paired_difference(ok["optimum"], ok[k]))
    worse = [k for k, dd in v.difference.items() if dd[2] < 0]
    assert v.ok == (not worse) and (v.best == "optimum") == v.ok
    assert ("significantly" in v.message) == v.ok
    if not v.ok:
        assert v.message in result.message


def test_binding_constraints_are_named(task, result):
    """A bound of the search box is named exactly when the optimum sits on it. On the issue's
    task flatter fingers grasp more but have too little reaction travel: the travel bound
    decides the answer (64 points: a margin of several points over the optimum)."""
    for res in (result, optimise(task, points=N, seed=0, k_ratio=(2.0, 100.0),
                                 baselines=False)):
        lo = res.constraints["k_ratio_min"]
        named = f"k1/k2 at the lower bound of the search ({lo:g})" in res.binding
        assert named == (abs(math.log10(res.best.k_ratio / lo)) < 1e-9), res.binding
        named = "phi2 at the lower bound of the search (0 deg)" in res.binding
        assert named == (abs(res.best.phi2) < 1e-9)
    res = optimise(task, points=64, seed=0, baselines=False)
    assert any(b.startswith("min_travel") for b in res.binding), res.binding
    free = optimise(task, points=64, seed=0, min_travel=0.0, baselines=False)
    assert not any(b.startswith("min_travel") for b in free.binding)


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
    # a finite task is scored exactly: the choice is on its own points, A among the candidates
    assert res.validation.exact and res.rescore_points == x.size
    assert res.success_rate >= res.baseline["A"].success_rate
    assert res.success_ci == (res.success_rate, res.success_rate)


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
    a = result.evaluated  # on the search's points
    assert result.pareto[-1].success_rate == a["success_rate"][a["feasible"]].max()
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
    lo, hi = out["success_ci"]
    assert lo <= out["best"]["success_rate"] <= hi
    assert out["rescore_points"] == out["validation_points"] == 16 * 8
    v = out["validation"]
    assert set(v["designs"]) >= {"optimum", "A"} and len(v["difference"]["A"]) == 3
    assert isinstance(v["ok"], bool) and v["message"]
    assert isinstance(out["binding"], list)
    assert 0 <= out["best"]["phi1"] <= 90 and out["seconds"] > 0
    assert "done in" in p.stderr  # the progress line


def test_cli_design_text_and_bad_flag():
    p = _cli("--radius", "0.5", "--offset", "0", "0.8", "--points", "4", "--max-width", "1.5",
             "--no-progress")
    assert p.returncode == 0, p.stderr
    assert "optimum" in p.stdout and "baseline A" in p.stdout and " s" in p.stdout
    assert "validation on 64 fresh points" in p.stdout and "optimum minus it" in p.stdout
    assert p.stderr == ""
    bad = _cli("--radius", "0.1", "0.2", "0.3", "--offset", "0", "1", "--points", "4")
    assert bad.returncode == 2 and "--radius" in bad.stderr
    bad = _cli("--radius", "0.1", "--offset", "0", "1", "--points", "0")
    assert bad.returncode == 2 and "--points" in bad.stderr
    bad = _cli("--radius", "0.1", "--offset", "0", "1", "--validation-points", "1")
    assert bad.returncode == 2 and "--validation-points" in bad.stderr
