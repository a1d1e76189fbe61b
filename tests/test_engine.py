"""The one compiled engine (grasplib.engine): compiled against its own source, and its batches.

The engine is scalar numba code, one grasp at a time. With ``NUMBA_DISABLE_JIT=1`` the same
source runs as plain Python (numpy's scalar functions instead of the compiled libm calls): the
two agree to round-off, which :data:`JIT_TOL` bounds, on a few grasps of different kinds.
Everything else is exact: a grasp does not depend on its batch, on the threads that run it,
on its position in the batch or on a history being recorded, and callers' thread pools get
the serial results.
"""

from __future__ import annotations

import concurrent.futures
import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from grasplib import Finger, engine, simulate, simulate_batch
from grasplib.shapes import Ellipse, Superellipse

MU = 2.0
FIELDS = ("outcome", "first_contact", "n_steps", "max_force", "max_force_free", "y_end",
          "theta1", "theta2")
INPUTS = ("phi1", "phi2", "k_ratio", "r", "x_c")

#: A few grasps of different kinds: ((phi1, phi2, k_ratio), object, x_c) and what they visit.
JIT_GRASPS = {
    "tip_stick_slip_slide": ((25.0, 45.0, 0.1), 0.5, 0.90),
    "link2_joint2_link1": ((45.0, 0.0, 0.1), 0.5, 0.42),
    "snap_to_link2_two_point": ((40.0, 45.0, 0.1), 0.5, 0.60),
    "fold": ((60.0, 0.0, 10.0), 0.5, 0.57),
    "ellipse": ((25.0, 45.0, 0.1), Ellipse(0.5, 0.3), 0.60),
    "superellipse": ((25.0, 45.0, 0.1), Superellipse(0.5, 0.4, 4.0), 0.90),
}
#: What each of them must visit (so that the comparison covers every case and a fold).
JIT_VISITS = {
    "tip_stick_slip_slide": {"tip_stick", "tip_slide", "link2", "slip"},
    "link2_joint2_link1": {"link2", "joint2", "link1", "to_joint2", "to_link1"},
    "snap_to_link2_two_point": {"tip_stick", "slip", "link2", "two_point"},
    "fold": {"fold"},
    "ellipse": {"link2", "two_point"},
    "superellipse": {"tip_stick", "tip_slide", "slip"},
}
#: History columns compared (units: l, degrees, f l / k_T) and their groups in JIT_TOL.
HISTORY = {"y": "length", "theta1": "angle", "theta2": "angle", "alpha": "angle",
           "px": "length", "py": "length", "f_N": "force", "f_T": "force", "f_R": "force"}
SUMMARY = {"max_force": "force", "max_force_free": "force", "y_end": "length",
           "theta1": "angle", "theta2": "angle"}
#: Absolute tolerance of compiled against plain Python, per group: 100 times the largest
#: difference measured on JIT_GRASPS (x86-64, numba 0.68; over every history row and
#: summary field: lengths 1.0e-14 l, angles 8.2e-13 deg, forces 2.9e-14 f l / k_T),
#: rounded up to a power of ten. Outcomes, first contacts, history lengths and the
#: sequences of cases and events are equal.
JIT_TOL = {"length": 1e-12, "angle": 1e-10, "force": 1e-11}


def _grasp_records() -> dict:
    """Each of :data:`JIT_GRASPS` simulated (with its history) as JSON-ready lists."""
    out = {}
    for name, (design, obj, x_c) in JIT_GRASPS.items():
        g = simulate(Finger(*design, MU), obj, x_c)
        h = g.history
        cols = {"y": h.y, "theta1": h.theta1, "theta2": h.theta2, "alpha": h.alpha,
                "px": h.contact[:, 0], "py": h.contact[:, 1], "f_N": h.f_N, "f_T": h.f_T,
                "f_R": h.f_R}
        out[name] = {
            "outcome": g.outcome, "first_contact": g.first_contact,
            "case": [str(c) for c in h.case], "event": [str(e) for e in h.event],
            "summary": {k: float(getattr(g, k)) for k in SUMMARY},
            "history": {k: [float(v) for v in cols[k]] for k in HISTORY},
        }
    return out


def _plain_python_records(tmp_path: Path) -> dict:
    """:func:`_grasp_records` in a fresh process with ``NUMBA_DISABLE_JIT=1`` (numba reads it
    at import, so it cannot be switched in this process)."""
    out = tmp_path / "plain.json"
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); import test_engine as t; "
            "json.dump(t._grasp_records(), open(sys.argv[2], 'w'))")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONWARNINGS": "ignore"}
    proc = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent), str(out)],
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(out.read_text())


def test_compiled_equals_plain_python(tmp_path):
    """The compiled engine and its source run as plain Python give the same grasps: the same
    outcomes, cases and events step by step, and numbers within :data:`JIT_TOL`."""
    compiled = _grasp_records()
    plain = _plain_python_records(tmp_path)
    for name, want in plain.items():
        got = compiled[name]
        visited = set(got["case"]) | set(got["event"])
        assert JIT_VISITS[name] <= visited, (name, visited)
        for key in ("outcome", "first_contact", "case", "event"):
            assert got[key] == want[key], (name, key)
        for key, group in SUMMARY.items():
            a, b = got["summary"][key], want["summary"][key]
            assert a == b or abs(a - b) <= JIT_TOL[group], (name, key, a, b)
        for key, group in HISTORY.items():
            a, b = np.array(got["history"][key]), np.array(want["history"][key])
            assert a.shape == b.shape, (name, key)
            np.testing.assert_allclose(a, b, rtol=0.0, atol=JIT_TOL[group],
                                       err_msg=f"{name}: {key}")


# -- a grasp does not depend on its batch, threads or position --------------------------------

def _sample(n, seed, x_max=1.9):
    """Seeded random grasps of the design space: (phi1, phi2, k_ratio, r, x_c)."""
    rng = np.random.default_rng(seed)
    phi1 = rng.uniform(0.0, 90.0, n)
    phi2 = rng.uniform(0.0, 90.0, n)
    phi2[rng.random(n) < 0.2] = 0.0
    k_ratio = rng.choice([0.1, 1.0, 10.0], n)
    r = rng.choice([0.1, 0.5, 0.9], n)
    x_c = rng.uniform(0.0, x_max, n)
    return phi1, phi2, k_ratio, r, x_c


def _run(args, **kw):
    phi1, phi2, k_ratio, r, x_c = args
    return simulate_batch(phi1, phi2, k_ratio, MU, r, x_c, **kw)


def _assert_same(got, want, label, idx=None):
    """Two BatchResults (or ``want`` at the grasps ``idx``) are equal, NaN equal to NaN."""
    for name in FIELDS:
        a = np.asarray(getattr(got, name))
        b = np.asarray(getattr(want, name))
        b = b if idx is None else b[idx]
        np.testing.assert_array_equal(a, b, err_msg=f"{label}: field {name!r}")


@pytest.fixture
def parallel_calls(monkeypatch):
    """Counts the batches :func:`grasplib.engine.run_batch` runs on numba's threads."""
    calls = []
    real = engine.run_parallel

    def counting(P, *args):
        calls.append(P.shape[0])
        return real(P, *args)

    monkeypatch.setattr(engine, "run_parallel", counting)
    return calls


@pytest.fixture
def threads():
    """Set the engine's threads for a test (restored afterwards); needs two."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread here (NUMBA_NUM_THREADS)")
    saved = engine.threads()
    yield engine.threads
    engine.threads(saved)


def test_parallel_equals_serial(threads, parallel_calls):
    """A batch over two threads gives the serial numbers exactly (a batch with every kind of
    grasp)."""
    args = _sample(300, seed=20240601)
    threads(1)
    serial = _run(args)
    assert parallel_calls == []
    threads(2)
    parallel = _run(args)
    assert parallel_calls == [300]
    _assert_same(parallel, serial, "2 threads vs 1")
    assert len(np.unique(serial.outcome)) >= 6


def test_run_batch_parallel_equals_serial(threads, parallel_calls):
    """:func:`grasplib.engine.run_batch` on one parameter table: the state arrays after two
    threads equal those after one, bit for bit."""
    from grasplib.simulate import Options, _config

    phi1, phi2, k_ratio, r, x_c = _sample(64, seed=5, x_max=1.3)
    n = phi1.size
    ones, zeros = np.ones(n), np.zeros(n)
    circle = np.stack([np.full(n, engine.CIRCLE), r, r, np.full(n, 2.0)], axis=1)
    P = np.column_stack([np.radians(phi1), np.radians(phi2), k_ratio, ones, np.full(n, MU), r,
                         x_c, ones, zeros, ones, circle])
    cfg = _config(Options())
    states = []
    for nt in (1, 2):
        threads(nt)
        p = P.copy()
        S, N, A, W, H = engine.new_state(n)
        engine.run_batch(p, cfg, S, N, A, W, H)
        states.append((p, S, N, A, W))
    assert parallel_calls == [n]
    for a, b, name in zip(*states, ("P", "S", "N", "A", "W"), strict=True):
        np.testing.assert_array_equal(a, b, err_msg=name)


def test_batch_independence_regression():
    """A grasp's result does not depend on its batch (known regression in branch_end:
    phi1=35, x_c=1.91 gave another max_force_free next to phi1=40 grasps)."""
    x_others = np.round(np.arange(201) * 0.01, 2)  # 0, 0.01, ..., 2.0
    phi1 = np.concatenate([[35.0], np.full(x_others.size, 40.0)])
    x_c = np.concatenate([[1.91], x_others])
    together = simulate_batch(phi1, 0.0, 10.0, MU, 0.5, x_c)
    alone = simulate_batch(35.0, 0.0, 10.0, MU, 0.5, 1.91)
    _assert_same(alone, together, "phi1=35, phi2=0, k_ratio=10, r=0.5, x_c=1.91", idx=[0])


def test_batch_independence_random():
    """Each grasp of a random mixed batch equals the grasp run alone."""
    args = _sample(40, seed=77, x_max=1.3)
    together = _run(args)
    for i in range(40):
        alone = _run(tuple(a[i:i + 1] for a in args))
        inputs = ", ".join(f"{k}={a[i]!r}" for k, a in zip(INPUTS, args, strict=True))
        _assert_same(alone, together, f"grasp {i} ({inputs})", idx=[i])


def test_other_shapes_independent_of_their_batch():
    """An ellipse batch (per-grasp sizes) equals its grasps run alone."""
    rng = np.random.default_rng(9)
    n = 24
    a, b = rng.uniform(0.2, 0.7, n), rng.uniform(0.2, 0.7, n)
    phi1, x_c = rng.uniform(10, 70, n), rng.uniform(0.0, 1.2, n)
    together = simulate_batch(phi1, 45.0, 0.1, MU, Ellipse(a, b), x_c)
    assert np.isfinite(together.max_force).sum() > n // 2
    for i in range(n):
        alone = simulate_batch(phi1[i], 45.0, 0.1, MU, Ellipse(a[i], b[i]), x_c[i])
        _assert_same(alone, together, f"ellipse grasp {i}", idx=[i])


def test_recording_does_not_change_results():
    """With histories (one grasp at a time, record=True) the results are those of the batch
    (run in parallel without histories), and each history ends where its grasp did."""
    args = _sample(30, seed=31, x_max=1.3)
    plain = _run(args)
    recorded = _run(args, record=True)
    _assert_same(recorded, plain, "record=True vs record=False")
    for i, h in enumerate(recorded.history):
        if len(h):
            assert h.y[-1] <= recorded.y_end[i] + 1e-12


def test_thread_pool_callers_get_the_serial_results(threads, parallel_calls):
    """Four threads of a caller's pool, each running batches (large enough to run in
    parallel) at once, get the serial results and do not crash numba's threading layer
    (one batch at a time runs on numba's threads, the others on their callers')."""
    threads(1)
    batches = [_sample(60, seed=100 + k, x_max=1.3) for k in range(8)]
    serial = [_run(args) for args in batches]
    threads(2)
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        pooled = list(pool.map(_run, batches))
    assert 1 <= len(parallel_calls) <= len(batches)
    for k, (got, want) in enumerate(zip(pooled, serial, strict=True)):
        _assert_same(got, want, f"pool batch {k}")


def test_small_solver_matches_lapack_within_its_error_bound():
    """``cases.solve_small`` (Gaussian elimination with partial pivoting, used by the
    Newton iterations) against ``numpy.linalg.solve`` on random 2 x 2 and 4 x 4 systems:
    both are backward stable, so they agree within a few ``eps * cond(a)`` relative; the
    determinant to the same order; a singular matrix gives 0."""
    from grasplib.engine.cases import solve_small

    rng = np.random.default_rng(3)
    eps = np.finfo(float).eps
    for n in (2, 4):
        for _ in range(200):
            a = rng.normal(size=(n, n))
            b = rng.normal(size=n)
            x_ref = np.linalg.solve(a, b)
            lu, x = a.copy(), b.copy()
            det = solve_small(lu, x)
            cond = np.linalg.cond(a)
            assert np.linalg.norm(x - x_ref) <= 50 * n * eps * cond * np.linalg.norm(x_ref)
            assert det == pytest.approx(np.linalg.det(a), rel=50 * n * eps * cond)
    sing = np.array([[1.0, 2.0], [2.0, 4.0]])
    assert solve_small(sing, np.array([1.0, 1.0])) == 0.0


def test_the_scalar_2x2_solver_is_the_array_one():
    """``cases._solve2`` does what ``solve_small`` does on a 2 x 2 system, the same
    operations in the same order; compared within 4 eps cond (the two are separately
    compiled functions: no bit-for-bit claim)."""
    from grasplib.engine.cases import _solve2, solve_small

    rng = np.random.default_rng(4)
    eps = np.finfo(float).eps
    for _ in range(500):
        a, b = rng.normal(size=(2, 2)), rng.normal(size=2)
        lu, x = a.copy(), b.copy()
        det = solve_small(lu, x)
        x0, x1, d = _solve2(a[0, 0], a[0, 1], a[1, 0], a[1, 1], b[0], b[1])
        tol = 4 * eps * np.linalg.cond(a)
        assert np.hypot(x0 - x[0], x1 - x[1]) <= tol * np.hypot(*x)
        assert d == pytest.approx(det, rel=tol)


@pytest.mark.parametrize("shape", [(1.0, 0.6, 0.3, 2.0), (1.0, 0.3, 0.7, 2.0),
                                   (2.0, 0.6, 0.3, 4.0), (2.0, 0.5, 0.5, 2.5)])
def test_link2_shape_jacobian_matches_central_differences(shape):
    """The analytic Jacobian of the link-2 residuals on a general shape against central
    differences (step 1e-6: truncation ~1e-12, round-off ~1e-10 of the residuals' scale)."""
    from grasplib.engine import cases as K

    rng = np.random.default_rng(5)
    p = np.array([25.0, 45.0, 0.1, 1.0, 2.0, 0.5, 0.4, 1.0, 1.8, 1.0, *shape])
    p[:2] = np.radians(p[:2])
    h = 1e-6
    for _ in range(50):
        y, s, t = rng.uniform(0.0, 0.5), rng.uniform(0.05, 0.95), rng.uniform(-1.0, 2.5)
        at = K._link2_shape_at(p, y, t)
        out = K._link2_shape_res_jac(p, s, t, at)
        np.testing.assert_allclose(out[:2], K._link2_shape_res(p, s, at)[:2], rtol=0,
                                   atol=1e-15)
        jac = np.array(out[2:]).reshape(2, 2)
        fd = np.empty((2, 2))
        for j, (ds, dt) in enumerate(((h, 0.0), (0.0, h))):
            fp = K._link2_shape_state(p, y, s + ds, t + dt)[:2]
            fm = K._link2_shape_state(p, y, s - ds, t - dt)[:2]
            fd[:, j] = (np.array(fp) - np.array(fm)) / (2 * h)
        np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("n, nt", [(1, 2), (7, 2), (300, 2), (301, 3), (16, 16)])
def test_interleaved_order_is_a_permutation_whose_shares_span_the_batch(n, nt):
    """The parallel order takes every grasp once, and each thread's contiguous share of it
    (numba's workqueue layer) reaches from the start of the batch to its end."""
    order = engine.interleaved(n, nt)
    assert order.dtype.kind == "i" and np.array_equal(np.sort(order), np.arange(n))
    for share in np.array_split(order, nt):
        if share.size > 1:
            assert share.min() < nt and share.max() >= n - nt


def test_borrowed_view_is_the_array_without_its_reference():
    """:func:`grasplib._jit._borrow`: in Python the array itself; in compiled code a view of
    the same memory (writes reach the owner, reads see it, shape and strides kept) whose
    memory-info pointer is null, so that passing it on costs no reference counting."""
    from numba import njit

    from grasplib._jit import _borrow

    a = np.arange(6.0).reshape(2, 3)
    assert _borrow(a) is a

    @njit
    def fill_row(m, i, value):
        v = _borrow(m[i])
        v[:] = value
        return v.sum(), v.shape[0], v.strides[0]

    total, size, stride = fill_row(a, 1, 2.5)
    assert (total, size, stride) == (7.5, 3, 8)
    np.testing.assert_array_equal(a, [[0.0, 1.0, 2.0], [2.5, 2.5, 2.5]])


def test_borrow_nulls_the_array_models_reference_pointers():
    """The two members of numba's array model that ``_borrow`` sets to null are its memory
    information and its parent (numba's data model, for every array type the engine
    borrows: 1-d float and integer rows, 2-d history rows)."""
    from numba import types
    from numba.core.datamodel import default_manager

    for t in (types.float64[::1], types.int64[::1], types.float64[:, ::1]):
        assert default_manager[t]._fields[:2] == ("meminfo", "parent"), t


def test_borrowed_arrays_stay_in_the_batch_loops():
    """Only the batch loops borrow, each passes the views straight to ``run_grasp`` and
    returns nothing: no borrowed array can reach Python."""
    import ast
    import inspect

    from grasplib.engine import travel

    tree = ast.parse(inspect.getsource(travel))
    users = {f.name for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)
             and any(isinstance(c, ast.Call) and getattr(c.func, "id", "") == "_borrow"
                     for c in ast.walk(f))}
    assert users == {"run_serial", "run_parallel"}
    for f in ast.walk(tree):
        if isinstance(f, ast.FunctionDef) and f.name in users:
            assert all(r.value is None for r in ast.walk(f) if isinstance(r, ast.Return))


def test_allocations_balance_over_a_batch():
    """numba's own allocation statistics (``NUMBA_NRT_STATS=1``): every allocation that a
    batch of grasps makes in compiled code is freed by its end (a borrowed view that
    outlived its owner, or a reference count left behind, would unbalance them)."""
    code = """
import numpy as np
import grasplib as g
from numba.core.runtime import rtsys
g.simulate_batch(25, 45, 0.1, 2.0, 0.5, np.linspace(0, 1, 40))  # compiled and warm
before = rtsys.get_allocation_stats()
g.simulate_batch([25, 40, 60], [45, 45, 15], 0.1, 2.0, 0.5, np.linspace(0, 1, 60)[:, None])
after = rtsys.get_allocation_stats()
d = [a - b for a, b in zip(after, before)]
print(d[0] - d[1], d[2] - d[3], d[0])
"""
    env = {**os.environ, "NUMBA_NRT_STATS": "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=600, check=True)
    alloc_minus_free, mi_alloc_minus_free, n_alloc = map(int, out.stdout.split()[-3:])
    assert n_alloc > 0  # the statistics count
    assert alloc_minus_free == 0 and mi_alloc_minus_free == 0
