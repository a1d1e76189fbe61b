"""Tests of the design-space sweeps (grasplib.sweep): equality with grasp_range, the npz cache,
staleness, resuming an interrupted sweep and running on other executors."""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import pytest

import grasplib.sweep as sw
from grasplib import OUTCOMES, Finger
from grasplib.sweep import (
    StaleSweepError,
    grasp_range,
    load_sweep,
    read_sweep,
    save_sweep,
    sweep_length,
    sweep_width,
)

ROOT = Path(__file__).resolve().parent.parent
LENGTH = {"phi1": (25.0, 60.0), "phi2": (0.0, 40.0), "k_ratio": (0.1, 10.0), "r": (0.5,)}
WIDTH = {"phi1": (20.0, 45.0), "aspect": (0.5, 1.0, 2.0), "k_ratio": (0.1,), "r": (0.5,)}


@pytest.fixture(scope="module")
def length_sweep() -> sw.Sweep:
    return sweep_length(**LENGTH, jobs=1, progress=False)


@pytest.fixture(scope="module")
def width_sweep() -> sw.Sweep:
    return sweep_width(**WIDTH, jobs=1, progress=False)


def _assert_cell_equals(cell: sw.Sweep, gr) -> None:
    n = int(cell["n_x"])
    assert n == gr.x_c.size
    assert cell["x_c_max"] == gr.x_c_max
    np.testing.assert_array_equal(cell["mean_force"], gr.mean_force)  # NaN-aware, exact
    np.testing.assert_array_equal(np.array(OUTCOMES)[cell["outcome"][:n]], gr.outcome)
    assert cell["n_success"] == gr.success.sum()
    np.testing.assert_array_equal(cell["max_force"][:n], gr.max_force.astype(np.float32))
    assert np.all(cell["outcome"][n:] == -1) and np.all(cell["first_contact"][n:] == -1)
    assert np.all(np.isnan(cell["max_force"][n:]))


def _assert_same(a: sw.Sweep, b: sw.Sweep) -> None:
    assert list(a.axes) == list(b.axes) and set(a.data) == set(b.data)
    for k in a.axes:
        np.testing.assert_array_equal(a.axes[k], b.axes[k])
    for k in a.data:
        assert a.data[k].dtype == b.data[k].dtype, k
        np.testing.assert_array_equal(a.data[k], b.data[k], err_msg=k)
    assert a.meta["inputs"] == b.meta["inputs"]


def test_length_cells_equal_grasp_range(length_sweep: sw.Sweep) -> None:
    s = length_sweep
    assert list(s.axes) == ["k_ratio", "r", "phi1", "phi2", "x_c"]
    assert s["outcome"].shape == (2, 1, 2, 2, s.axes["x_c"].size)
    assert s["outcome"].dtype == np.int8 and s["max_force"].dtype == np.float32
    for k in LENGTH["k_ratio"]:
        for p1 in LENGTH["phi1"]:
            for p2 in LENGTH["phi2"]:
                cell = s.sel(k_ratio=k, r=0.5, phi1=p1, phi2=p2)
                _assert_cell_equals(cell, grasp_range(Finger(p1, p2, k, 2.0), 0.5))
    assert s.dims("x_c_max") == ["k_ratio", "r", "phi1", "phi2"]
    assert s.panel(10.0, 0.5)["x_c_max"].shape == (2, 2)


def test_width_cells_equal_grasp_range(width_sweep: sw.Sweep) -> None:
    s = width_sweep
    assert list(s.axes) == ["k_ratio", "r", "phi1", "aspect", "x_c"]
    n_valid = 0
    for p1 in WIDTH["phi1"]:
        for a in WIDTH["aspect"]:
            cell = s.sel(k_ratio=0.1, r=0.5, phi1=p1, aspect=a)
            try:
                f = Finger.from_width(p1, a, 0.1, 2.0)
            except ValueError:  # phi1 = 45, aspect 0.5 needs phi2 < 0
                assert not cell["valid"] and cell["n_x"] == 0
                assert np.isnan(cell["x_c_max"]) and np.isnan(cell["mean_force"])
                assert np.all(cell["outcome"] == -1)
                continue
            n_valid += 1
            assert cell["valid"] and np.isclose(cell["phi2"], f.phi2)
            assert np.isclose(cell["length"], f.length / f.x_box)
            _assert_cell_equals(cell, grasp_range(f, 0.5 * f.x_box, normalise="x_box"))
    assert n_valid == 5


def test_measures_recomputed_from_positions(length_sweep: sw.Sweep) -> None:
    x_max, mean = length_sweep.measures("largest")
    np.testing.assert_array_equal(x_max, length_sweep["x_c_max"])
    np.testing.assert_allclose(mean, length_sweep["mean_force"], rtol=1e-6, atol=1e-9)
    x_cont, _ = length_sweep.measures("contiguous")
    assert np.all(x_cont <= x_max)


def test_cache_round_trip(tmp_path: Path, length_sweep: sw.Sweep, monkeypatch) -> None:
    path = save_sweep(length_sweep, tmp_path / "sweep_length.npz")
    with np.load(path, allow_pickle=False) as z:  # portable: no object arrays
        assert all(z[k].dtype != object for k in z.files)
    _assert_same(read_sweep(path), length_sweep)

    def no_recompute(*args, **kwargs):
        raise AssertionError("a fresh cache must not be recomputed")

    monkeypatch.setattr(sw, "_sweep", no_recompute)
    _assert_same(load_sweep("length", path=path, recompute=False, **LENGTH), length_sweep)


def test_stale_cache_is_detected(tmp_path: Path, length_sweep: sw.Sweep, monkeypatch,
                                 capsys) -> None:
    path = save_sweep(length_sweep, tmp_path / "sweep_length.npz")
    with pytest.raises(StaleSweepError, match="mu"):
        load_sweep("length", path=path, recompute=False, **LENGTH, mu=1.0)
    with pytest.raises(StaleSweepError, match="grid.phi1"):
        load_sweep("length", path=path, recompute=False, **{**LENGTH, "phi1": (25.0,)})
    with pytest.raises(StaleSweepError, match="does not exist"):
        load_sweep("length", path=tmp_path / "missing.npz", recompute=False, **LENGTH)
    # another solver: its fingerprint differs (grasplib.fingerprint; planted edits of the
    # sources themselves are in tests/test_fingerprint.py)
    planted = sw._fingerprint()
    planted["grasps"]["y_end"][0] += 1e-3
    monkeypatch.setattr(sw, "_fingerprint", lambda: planted)
    with pytest.raises(StaleSweepError, match=r"fingerprint\.grasps\.y_end\[0\]"):
        load_sweep("length", path=path, recompute=False, **LENGTH)
    # recompute=True: a stale cache is recomputed, saved, and then fresh
    small = {**LENGTH, "phi1": (60.0,), "k_ratio": (10.0,)}
    fresh = load_sweep("length", path=path, jobs=1, progress=False, **small)
    assert "recomputing" in capsys.readouterr().err
    assert fresh.meta["inputs"]["fingerprint"] == planted
    _assert_same(load_sweep("length", path=path, recompute=False, **small), fresh)
    np.testing.assert_array_equal(fresh["x_c_max"][0, 0, 0],
                                  length_sweep.sel(k_ratio=10.0, phi1=60.0)["x_c_max"][0])


def test_interrupted_sweep_resumes(tmp_path: Path, length_sweep: sw.Sweep, monkeypatch) -> None:
    out = tmp_path / "sweep_length.npz"
    partial = tmp_path / "sweep_length.partial"
    real = sw._simulate_chunk
    calls = []

    def crash_on_third(chunk):
        if len(calls) == 2:
            raise KeyboardInterrupt  # as after Ctrl-C
        calls.append((chunk.i_k, chunk.i_phi1))
        return real(chunk)

    monkeypatch.setattr(sw, "_simulate_chunk", crash_on_third)
    with pytest.raises(KeyboardInterrupt):
        sweep_length(**LENGTH, jobs=1, progress=False, out=out, chunk_grasps=1)
    assert not out.exists()
    assert len(list(partial.glob("chunk_*.npz"))) == 2
    assert not list(partial.glob("*.tmp"))

    done_before = list(calls)
    calls.clear()

    def counting(chunk):
        calls.append((chunk.i_k, chunk.i_phi1))
        return real(chunk)

    monkeypatch.setattr(sw, "_simulate_chunk", counting)
    # one phi1 per chunk here; the fixture ran with the default chunks: same numbers
    resumed = sweep_length(**LENGTH, jobs=1, progress=False, out=out, chunk_grasps=1)
    assert len(calls) == 2 and not set(calls) & set(done_before)  # only the missing chunks
    assert out.exists() and not partial.exists()
    _assert_same(resumed, length_sweep)
    _assert_same(read_sweep(out), length_sweep)


def test_partial_chunks_of_other_inputs_are_not_reused(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "s.npz"
    grid = {**LENGTH, "phi1": (60.0,)}  # two chunks (one per k_ratio)
    real = sw._simulate_chunk
    calls = []

    def crash_on_second(chunk):
        if calls:
            raise RuntimeError("worker lost")
        calls.append(chunk)
        return real(chunk)

    monkeypatch.setattr(sw, "_simulate_chunk", crash_on_second)
    with pytest.raises(RuntimeError, match="worker lost"):
        sweep_length(**grid, jobs=1, progress=False, out=out)
    assert len(list((tmp_path / "s.partial").glob("chunk_*.npz"))) == 1
    calls.clear()
    monkeypatch.setattr(sw, "_simulate_chunk", lambda c: calls.append(c) or real(c))
    s = sweep_length(**grid, mu=1.0, jobs=1, progress=False, out=out)  # other inputs
    assert len(calls) == 2 and s.meta["inputs"]["mu"] == 1.0
    assert not (tmp_path / "s.partial").exists()


@pytest.mark.parametrize("make", [lambda: ThreadPoolExecutor(2),
                                  lambda: ProcessPoolExecutor(2, mp_context=get_context("spawn"))],
                         ids=["threads", "processes"])
def test_custom_executor_gives_identical_results(make, width_sweep: sw.Sweep,
                                                 tmp_path: Path) -> None:
    with make() as ex:
        s = sweep_width(**WIDTH, executor=ex, progress=False, out=tmp_path / "w.npz")
    _assert_same(s, width_sweep)
    assert s.meta["timing"]["executor"] in ("ThreadPoolExecutor", "ProcessPoolExecutor")


def test_default_process_pool_and_progress(width_sweep: sw.Sweep, capsys) -> None:
    s = sweep_width(**WIDTH, jobs=2, progress=True, chunk_grasps=1)
    _assert_same(s, width_sweep)
    err = capsys.readouterr().err
    assert "2/2 chunks" in err and "grasps/s" in err and "ETA" in err


def test_invalid_grids_are_rejected() -> None:
    with pytest.raises(ValueError, match="phi2"):
        sweep_length(phi1=(10.0,), phi2=(95.0,), k_ratio=(1.0,), r=(0.5,), jobs=1)
    with pytest.raises(ValueError, match="distinct"):
        sweep_length(phi1=(10.0, 10.0), phi2=(5.0,), k_ratio=(1.0,), r=(0.5,), jobs=1)
    with pytest.raises(ValueError, match="r must be"):
        sweep_width(phi1=(10.0,), aspect=(1.0,), k_ratio=(1.0,), r=(0.0,), jobs=1)
    with pytest.raises(ValueError, match="name"):
        load_sweep("height")


def test_cli_sweep_writes_file(tmp_path: Path) -> None:
    out = tmp_path / "cli.npz"
    proc = subprocess.run(
        [sys.executable, "-m", "grasplib", "sweep", "length", "--step-deg", "90", "--jobs", "1",
         "--no-progress", "--out", str(out)],
        capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "grasp ranges" in proc.stdout
    s = read_sweep(out)
    assert s.axes["phi1"].tolist() == [0.0, 90.0] and s["x_c_max"].shape == (3, 3, 2, 2)


def test_benchmark_quick_smoke() -> None:
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_sweep.py"), "--quick"],
                          capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert "speed ratio" in proc.stdout, proc.stdout + proc.stderr
    assert "configurations agree" in proc.stdout


@pytest.mark.parametrize("target", [1, 20_000, 65_000, 10**9])
def test_chunks_cover_phi1_in_order(target: int) -> None:
    """Chunks are consecutive runs of phi1 covering the axis once: one phi1 each for a tiny
    target, one run for a huge one, about equal runs in between."""
    phi1 = np.arange(0.0, 91.0, 5.0)
    geo = sw._geometry("length", phi1, phi1)
    blocks = sw._phi1_blocks(geo, np.array([0.1, 0.5, 0.9]), 0.01, target)
    assert blocks[0][0] == 0 and blocks[-1][1] == phi1.size
    assert all(a < b for a, b in blocks)
    assert all(b == c for (_, b), (c, _) in zip(blocks, blocks[1:], strict=False))
    if target == 1:
        assert len(blocks) == phi1.size
    if target == 10**9:
        assert blocks == [(0, phi1.size)]
