"""Hardening (issue 11): bad input, broken caches, killed runs, an installed package.

Every case of the issue has a test here; all use tiny grids (the whole file runs in well under
two minutes). The property-style tests at the end draw random inputs from a seeded numpy
generator (no extra test dependency).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import grasplib.sweep as sw
from grasplib import OUTCOMES, Finger, Options, simulate, simulate_batch
from grasplib.__main__ import main
from grasplib.simulate import SUCCESS_OUTCOMES, continue_travel
from grasplib.sweep import (
    CorruptSweepError,
    StaleSweepError,
    SweepCacheWarning,
    grasp_range,
    load_sweep,
    read_sweep,
    save_sweep,
    sweep_length,
)

ROOT = Path(__file__).resolve().parent.parent
TINY = {"phi1": (60.0,), "phi2": (0.0, 40.0), "k_ratio": (10.0,), "r": (0.5,)}
TWO_CHUNKS = {**TINY, "phi1": (60.0, 90.0)}  # one chunk per phi1 with chunk_grasps=1
F = Finger(25, 45)


@pytest.fixture(scope="module")
def tiny() -> sw.Sweep:
    return sweep_length(**TINY, jobs=1, progress=False)


@pytest.fixture(scope="module")
def two_chunks() -> sw.Sweep:
    return sweep_length(**TWO_CHUNKS, jobs=1, progress=False)


@pytest.fixture()
def cache(tmp_path: Path, tiny: sw.Sweep) -> Path:
    return save_sweep(tiny, tmp_path / "sweep_length.npz")


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


# -- types ----------------------------------------------------------------------------------

@pytest.mark.parametrize("make, name", [
    (lambda: Finger("25", 45), "phi1"),
    (lambda: Finger(True, 45), "phi1"),
    (lambda: Finger(25, np.bool_(False)), "phi2"),
    (lambda: Finger(25, 45, k_ratio="0.1"), "k_ratio"),
    (lambda: Finger(25, 45, mu=None), "mu"),
    (lambda: Finger(25, 45, length=b"1"), "length"),
    (lambda: Finger(25, 45, k1=True), "k1"),
    (lambda: Finger.from_width("25", 1.5), "phi1"),
    (lambda: Finger.from_width(25, True), "aspect"),
    (lambda: Finger.from_width(25, 1.5, x_box="1"), "x_box"),
    (lambda: Options(max_step="0.02"), "max_step"),
    (lambda: Options(event_tol=True), "event_tol"),
    (lambda: Options(enclosure=1), "enclosure"),
    (lambda: simulate(F, 0.5, 0.3, options="tip"), "options"),
    (lambda: simulate(F, 0.5, 0.3, options={}), "options"),
    (lambda: simulate(F, True, 0.3), "r"),
    (lambda: simulate(F, 0.5, "0.3"), "x_c"),
    (lambda: simulate((25, 45), 0.5, 0.3), "finger"),
    (lambda: simulate_batch([True], 45, 0.1, 2.0, 0.5, 0.3), "phi1"),
    (lambda: simulate_batch(25, 45, 0.1, 2.0, "0.5", 0.3), "r"),
    (lambda: simulate_batch(25, 45, 0.1, 2.0, 0.5, 0.3, options="tip"), "options"),
    (lambda: grasp_range(F, 0.5, dx="0.1"), "dx"),
    (lambda: grasp_range(F, 0.5, options={}), "options"),
    (lambda: grasp_range("finger", 0.5), "finger"),
], ids=lambda v: "" if callable(v) else v)
def test_non_numbers_and_wrong_types_raise_type_error(make, name) -> None:
    with pytest.raises(TypeError, match=name):
        make()


def test_numpy_numbers_are_still_numbers() -> None:
    f = Finger(np.float32(25), np.int64(45), k_ratio=np.float64(0.1), mu=2)
    assert f.phi1 == 25.0 and isinstance(f.phi1, float) and isinstance(f.mu, float)
    assert Options(max_turn_deg=3).max_turn_deg == 3.0


def test_continue_travel_checks_its_inputs() -> None:
    g = simulate(Finger(25, 45), 0.5, 0.0)
    with pytest.raises(TypeError, match="distance"):
        continue_travel(g, True)
    with pytest.raises(TypeError, match="n"):
        continue_travel(g, 0.1, n=10.5)
    with pytest.raises(ValueError, match="n must be"):
        continue_travel(g, 0.1, n=1)
    with pytest.raises(ValueError, match="distance"):
        continue_travel(g, 1e9)
    with pytest.raises(TypeError, match="grasp"):
        continue_travel("grasp", 0.1)


# -- simulate_batch -------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, name", [
    ({"k1": math.nan}, "k1"),
    ({"k1": -1.0}, "k1"),
    ({"k1": [1.0, math.inf]}, "k1"),
    ({"k_ratio": 1e-300}, "k_ratio"),
    ({"mu": 1e9}, "mu"),
    ({"length": 1e-300}, "length"),
    ({"r": 0.0}, "r"),
    ({"x_c": -0.1}, "x_c"),
])
def test_batch_bad_values_name_the_parameter(kwargs, name) -> None:
    args = {"phi1": 25, "phi2": 45, "k_ratio": 0.1, "mu": 2.0, "r": 0.5, "x_c": 0.3} | kwargs
    k1 = args.pop("k1", None)
    length = args.pop("length", 1.0)
    with pytest.raises(ValueError, match=name):
        simulate_batch(**args, k1=k1, length=length)


def test_batch_shape_mismatch_names_the_parameters() -> None:
    with pytest.raises(ValueError, match=r"phi1 \(2,\).*x_c \(3,\)"):
        simulate_batch([25, 30], 45, 0.1, 2.0, 0.5, [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"k1 \(4,\)"):
        simulate_batch([25, 30], 45, 0.1, 2.0, 0.5, 0.3, k1=[1.0, 2.0, 3.0, 4.0])


def test_absurd_k1_is_rejected_not_an_infinite_force() -> None:
    with pytest.raises(ValueError, match=r"k1 \(N m/rad\).*1e-12"):
        Finger(25, 45, k1=1e-300)
    with pytest.raises(ValueError, match="k1"):
        Finger(25, 45, k1=1e300)
    g = simulate(Finger(25, 45, length=0.127, k1=0.05), 0.06, 0.01)
    assert math.isfinite(g.max_force_newtons) and g.max_force_newtons > 0


# -- sizes and tolerances -------------------------------------------------------------------

def test_absurd_grid_sizes_are_refused_before_allocating() -> None:
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="larger dx"):
        grasp_range(F, 0.5, dx=1e-12)
    with pytest.raises(ValueError, match="dx"):
        grasp_range(F, 0.5, dx=5.0)
    with pytest.raises(ValueError, match="dx"):
        sweep_length(**TINY, dx=1e-9, jobs=1, progress=False)
    with pytest.raises(ValueError, match="number of configurations"):
        sweep_length(phi1=np.linspace(0, 90, 1001), phi2=np.linspace(0, 90, 1001),
                     k_ratio=(1.0,), r=(0.5,), jobs=1, progress=False)
    assert time.perf_counter() - t0 < 5


def test_rule_is_checked_before_simulating(monkeypatch) -> None:
    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated before checking rule")

    monkeypatch.setattr(sw, "simulate_batch", no_simulation)
    with pytest.raises(ValueError, match="rule"):
        grasp_range(F, 0.5, rule="widest")
    with pytest.raises(ValueError, match="normalise"):
        grasp_range(F, 0.5, normalise="r")


@pytest.mark.parametrize("kwargs, name", [
    ({"event_tol": 1.0}, "event_tol"),
    ({"event_tol": 1e-3}, "event_tol"),
    ({"max_step": 5.0}, "max_step"),
    ({"max_step": 1e-9, "event_tol": 1e-8}, "event_tol"),
    ({"max_turn_deg": 720.0}, "max_turn_deg"),
    ({"max_travel": 1e6}, "max_travel"),
    ({"static_friction": 0.5}, "static_friction"),
    ({"max_step": math.nan}, "max_step"),
    ({"first_step": 1.0}, "first_step"),
    ({"first_step": 0.0}, "first_step"),
    ({"max_force_change": 1.5}, "max_force_change"),
    ({"max_force_change": -0.05}, "max_force_change"),
])
def test_tolerances_and_steps_have_upper_bounds(kwargs, name) -> None:
    with pytest.raises(ValueError, match=name):
        Options(**kwargs)


def test_refined_divides_the_numerical_settings_only() -> None:
    base = Options(lock="separate", max_travel=3.0)
    fine = base.refined(4)
    assert fine.max_step == 0.005 and fine.event_tol == 2.5e-9 and fine.max_turn_deg == 0.75
    assert fine.first_step == 2.5e-4 and fine.max_force_change == 0.0125
    assert (fine.max_travel, fine.static_friction, fine.lock) == (3.0, 1.0, "separate")
    with pytest.raises(ValueError, match="factor"):
        base.refined(0.5)


def test_a_first_step_longer_than_max_step_is_max_step() -> None:
    f = Finger(25, 45, 0.1)
    runs = [simulate(f, 0.5, 0.8, options=Options(max_step=0.01, first_step=h))
            for h in (0.01, 0.3)]
    assert runs[0].outcome == runs[1].outcome
    assert runs[0].max_force == runs[1].max_force
    assert np.array_equal(runs[0].history.y, runs[1].history.y)
    other = simulate(f, 0.5, 0.8, options=Options(max_step=0.01, first_step=0.001))
    assert not np.array_equal(other.history.y, runs[0].history.y)  # the setting is used


# -- from_width -----------------------------------------------------------------------------

def test_from_width_message_for_steep_phi1_offers_a_real_range() -> None:
    with pytest.raises(ValueError) as info:
        Finger.from_width(60, 1.0)
    msg = str(info.value)
    assert "tan(phi1 + 45" not in msg and ">= tan(phi1) = 1.732" in msg
    with pytest.raises(ValueError, match=r"0.4663 \.\. 2.747"):  # phi1 = 25: a real interval
        Finger.from_width(25, 0.1)
    with pytest.raises(ValueError, match="no aspect is valid for phi1 = 90"):
        Finger.from_width(90, 1.0)


def test_from_width_huge_aspect_names_aspect_not_length() -> None:
    with pytest.raises(ValueError) as info:
        Finger.from_width(85, 1e300)
    assert "aspect" in str(info.value) and "length (l)" not in str(info.value)
    f = Finger.from_width(85, 100.0)  # steep but valid
    assert math.isclose(f.x_box, 1.0) and math.isclose(f.aspect, 100.0)


# -- CLI ------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, flag", [
    (["sweep", "length", "--step-deg", "90", "--out", "/dev/null/x.npz"], "--out"),
    (["sweep", "length", "--step-deg", "nan"], "--step-deg"),
    (["sweep", "length", "--step-deg", "1e-300"], "--step-deg"),
    (["sweep", "width", "--aspect-step", "inf"], "--aspect-step"),
    (["sweep", "width", "--aspect-step", "-1"], "--aspect-step"),
    (["sweep", "length", "--mu", "nan"], "--mu"),
    (["sweep", "length", "--jobs", "0"], "--jobs"),
])
def test_cli_errors_are_one_line_naming_the_flag(argv, flag, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and flag in err and err.startswith("error:"), err


def test_cli_unwritable_out_has_no_traceback(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "grasplib", "sweep", "length", "--step-deg",
                           "90", "--jobs", "1", "--no-progress", "--out", "/dev/null/x.npz"],
                          capture_output=True, text=True, timeout=60, cwd=tmp_path, env=_env())
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert "--out" in proc.stderr and "not a directory" in proc.stderr


def test_cli_exits_nonzero_when_the_write_fails_after_the_check(tmp_path, monkeypatch,
                                                                 capsys) -> None:
    """A full disk after the up-front check: one line naming the file and the cause, exit
    1, no claim that the file was written (the library call itself only warns)."""
    import errno

    def full_disk(sweep, path):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(sw, "save_sweep", full_disk)
    out = tmp_path / "sweep.npz"
    code = main(["sweep", "length", "--step-deg", "90", "--jobs", "1", "--no-progress",
                 "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 1, captured
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and str(out) in err[0] and "No space left" in err[0], err
    assert "->" not in captured.out and not out.exists()
    with pytest.warns(sw.SweepWriteWarning, match="No space left"):
        s = sw.sweep_length(phi1=(90.0,), phi2=(0.0,), k_ratio=(10.0,), r=(0.5,), jobs=1,
                            progress=False, out=out)
    assert s["x_c_max"].size == 1


# -- caches ---------------------------------------------------------------------------------

def _rewrite(path: Path, change) -> None:
    """Rewrite an npz member by member, ``change(members)`` editing the dict in place."""
    with np.load(path, allow_pickle=False) as z:
        members = {k: z[k] for k in z.files}
    change(members)
    np.savez_compressed(path, **members)


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _garbage(path: Path) -> None:
    path.write_bytes(np.random.default_rng(0).bytes(4096))


def _npy_garbage(path: Path) -> None:  # what np.load calls "pickled data"
    path.write_bytes(b"\x80\x04" + np.random.default_rng(1).bytes(512))


def _bad_meta(path: Path) -> None:
    _rewrite(path, lambda m: m.update(meta=np.array("{not json")))


def _xcmax_99(path: Path) -> None:
    _rewrite(path, lambda m: m["data_x_c_max"].fill(99.0))


def _wrong_shape(path: Path) -> None:
    _rewrite(path, lambda m: m.update(data_x_c_max=m["data_x_c_max"].ravel()))


def _missing_key(path: Path) -> None:
    _rewrite(path, lambda m: m.pop("data_n_x"))


def _flipped_bytes(path: Path) -> None:  # a zip whose member fails its CRC
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))


DAMAGE = {"truncated": (_truncate, "not a zip"), "garbage": (_garbage, "not a zip"),
          "npy_garbage": (_npy_garbage, "not a zip"), "bad_meta": (_bad_meta, "JSON"),
          "x_c_max_99": (_xcmax_99, "digest"), "wrong_shape": (_wrong_shape, "x_c_max"),
          "missing_key": (_missing_key, "n_x"),
          "flipped_bytes": (_flipped_bytes, "CRC|unreadable|not a zip")}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_damaged_cache_raises_one_clear_error(damage, cache: Path) -> None:
    change, why = DAMAGE[damage]
    change(cache)
    for load in (lambda: read_sweep(cache),
                 lambda: load_sweep("length", path=cache, recompute=False, **TINY)):
        with pytest.raises(CorruptSweepError, match=why) as info:
            load()
        msg = str(info.value)
        assert str(cache) in msg and "python -m grasplib sweep length" in msg
        assert isinstance(info.value, StaleSweepError)  # old `except StaleSweepError` works


@pytest.mark.parametrize("damage", ["truncated", "x_c_max_99", "missing_key"])
def test_damaged_cache_is_recomputed_with_a_warning(damage, cache: Path,
                                                    tiny: sw.Sweep) -> None:
    DAMAGE[damage][0](cache)
    with pytest.warns(SweepCacheWarning, match=f"{cache.name}.*recomputing"):
        s = load_sweep("length", path=cache, jobs=1, progress=False, **TINY)
    np.testing.assert_array_equal(s["x_c_max"], tiny["x_c_max"])
    np.testing.assert_array_equal(read_sweep(cache)["outcome"], tiny["outcome"])


def test_edited_values_with_a_matching_digest_are_caught(cache: Path, tiny: sw.Sweep) -> None:
    for key, value, why in (("x_c_max", 99.0, "x_c_max"), ("n_success", 999, "n_success"),
                            ("max_force", -1.0, "max_force"), ("outcome", 42, "outcome")):
        edited = sw.Sweep(dict(tiny.axes), {k: v.copy() for k, v in tiny.data.items()},
                          dict(tiny.meta))
        edited.data[key].flat[0] = value
        save_sweep(edited, cache)  # digest recomputed: only the value checks can tell
        with pytest.raises(CorruptSweepError, match=why):
            read_sweep(cache)


def test_fresh_cache_still_loads_without_recomputing(cache: Path, tiny, monkeypatch) -> None:
    monkeypatch.setattr(sw, "_sweep", lambda *a, **k: pytest.fail("recomputed"))
    s = load_sweep("length", path=cache, recompute=False, **TINY)
    np.testing.assert_array_equal(s["mean_force"], tiny["mean_force"])


def _interrupted_run(out: Path, monkeypatch) -> Path:
    """Run a two-chunk sweep that crashes after its first chunk; returns the chunk file."""
    real = sw._simulate_chunk
    calls = []

    def crash_on_second(chunk):
        if calls:
            raise KeyboardInterrupt
        calls.append(chunk)
        return real(chunk)

    monkeypatch.setattr(sw, "_simulate_chunk", crash_on_second)
    with pytest.raises(KeyboardInterrupt):
        sweep_length(**TWO_CHUNKS, jobs=1, progress=False, out=out, chunk_grasps=1)
    monkeypatch.setattr(sw, "_simulate_chunk", real)
    (chunk,) = sw._partial_dir(out).glob("chunk_*.npz")
    return chunk


@pytest.mark.parametrize("damage", ["truncated", "garbage", "wrong_shape"])
def test_damaged_partial_chunk_is_discarded_and_recomputed(damage, tmp_path, monkeypatch,
                                                           two_chunks: sw.Sweep) -> None:
    out = tmp_path / "s.npz"
    chunk = _interrupted_run(out, monkeypatch)
    if damage == "wrong_shape":
        _rewrite(chunk, lambda m: m.update(x_c_max=m["x_c_max"].ravel()))
    else:
        DAMAGE[damage][0](chunk)
    with pytest.warns(SweepCacheWarning, match="discarding the damaged partial result"):
        s = sweep_length(**TWO_CHUNKS, jobs=1, progress=False, out=out, chunk_grasps=1)
    for k in ("outcome", "x_c_max", "mean_force"):
        np.testing.assert_array_equal(s[k], two_chunks[k])
    assert not sw._partial_dir(out).exists() and read_sweep(out) is not None


def test_unwritable_cache_still_returns_the_result(tmp_path: Path, cache: Path, tiny,
                                                   monkeypatch) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    with pytest.warns(SweepCacheWarning, match="cannot write"):
        s = sweep_length(**TINY, jobs=1, progress=False, out=blocker / "x.npz")
    np.testing.assert_array_equal(s["x_c_max"], tiny["x_c_max"])
    # a stale cache whose rewrite fails (as for a read-only data/ folder)
    monkeypatch.setattr(sw, "_fingerprint", lambda: {"planted": [0.0]})

    def denied(path, arrays):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(sw, "_atomic_savez", denied)
    with pytest.warns(SweepCacheWarning, match="cannot write"):
        s = load_sweep("length", path=cache, jobs=1, progress=False, **TINY)
    np.testing.assert_array_equal(s["x_c_max"], tiny["x_c_max"])
    assert s.meta["inputs"]["fingerprint"] == {"planted": [0.0]}


# -- killed runs ----------------------------------------------------------------------------

def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _running(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in status


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_workers_exit_when_the_parent_is_killed(tmp_path: Path) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "grasplib", "sweep", "length", "--step-deg", "45", "--jobs", "2",
         "--no-progress", "--out", str(tmp_path / "k.npz")],
        cwd=tmp_path, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
            workers = _children(proc.pid)
        assert len(workers) >= 2, "the pool never started"
        time.sleep(0.3)  # workers busy in a chunk
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 15
        while any(map(_running, workers)) and time.monotonic() < deadline:
            time.sleep(0.1)
        survivors = [w for w in workers if _running(w)]
        assert not survivors, f"orphaned workers {survivors}"
    finally:
        for w in workers:  # only the processes this test started
            if _running(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()


# -- installed as a package -----------------------------------------------------------------

INSTALLED_CHECK = r"""
import json, sys, warnings
from pathlib import Path
warnings.simplefilter("always")                   # every warning shown, to count them
import grasplib, grasplib.sweep as sw
grasplib.engine.threads(1)  # the parallel variant would compile too (about 20 s more)
site = Path(sys.argv[1]).resolve()
assert Path(grasplib.__file__).resolve().is_relative_to(site), grasplib.__file__
paths = [str(p) for p in sw.cache_paths("length")]
s = sw.load_sweep("length", recompute=False)       # the shipped cache, validated
w = sw.load_sweep("width", recompute=False)
small = sw.load_sweep("length", phi1=(60.0,), phi2=(0.0,), k_ratio=(10.0,), r=(0.5,),
                      jobs=1, progress=False)       # not shipped: recomputed, cached per user
gr = grasplib.grasp_range(grasplib.Finger(25, 45, 0.1), 0.5)
import grasplib.second_opinion as so
print(json.dumps({"engines": str(so.cache_path()), "paths": paths,
                  "shape": list(s["x_c_max"].shape), "width": list(w["x_c_max"].shape),
                  "written": str(sw.default_path("length")),
                  "small": float(small["x_c_max"].ravel()[0]), "range": gr.x_c_max}))
"""


def test_installed_wheel_finds_the_caches_and_never_writes_into_site_packages(tmp_path):
    """A wheel installed where numba can write no cache either (a regular file where the
    package's __pycache__ and numba's user cache would go, which binds root too): grasplib
    imports, warns once, computes in memory, reads the shipped sweeps and writes its own only
    under $XDG_CACHE_HOME/grasplib."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "grasplib", src / "grasplib",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "data", src / "data",
                    ignore=shutil.ignore_patterns("*.partial", "*.tmp"))
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "-w",
                    str(tmp_path / "wheel"), str(src)], check=True, timeout=120,
                   capture_output=True)
    (wheel,) = (tmp_path / "wheel").glob("grasplib-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        assert {f"grasplib/data/{n}.npz" for n in ("sweep_length", "sweep_width",
                                                  "engines_set", "engines_convergence")} \
            <= set(zf.namelist())
    site = tmp_path / "site"
    subprocess.run([*pip, "install", "--no-deps", "--no-compile", "--target", str(site),
                    str(wheel)], check=True, timeout=120, capture_output=True)
    for pkg in {f.parent for f in (site / "grasplib").rglob("*.py")}:  # every subpackage too
        (pkg / "__pycache__").write_text("not a folder")  # no in-tree cache
    elsewhere, xdg, home = tmp_path / "elsewhere", tmp_path / "xdg", tmp_path / "home"
    for d in (elsewhere, xdg, home):
        d.mkdir()
    (xdg / "numba").write_text("not a folder")  # no user-wide cache ($XDG_CACHE_HOME/numba)
    (home / ".cache").write_text("not a folder")  # nor ~/.cache/numba
    before = sorted(p.relative_to(site) for p in site.rglob("*"))
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    # NUMBA_OPT=0: the in-memory compile of the whole engine without LLVM's optimisation
    # passes (the same code and results, compiled in a fraction of the time; it runs slower,
    # which this check's two small computations do not notice)
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(xdg), HOME=str(home),
               PYTHONDONTWRITEBYTECODE="1", NUMBA_OPT="0")
    proc = subprocess.run([sys.executable, "-c", INSTALLED_CHECK, str(site)], cwd=elsewhere,
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    cache_warnings = [line for line in proc.stderr.splitlines() if "CacheWarning" in line]
    assert len(cache_warnings) == 1 and "no writable place" in cache_warnings[0], proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["paths"] == [str(xdg / "grasplib" / "sweep_length.npz"),
                            str(site / "grasplib" / "data" / "sweep_length.npz")]
    assert out["shape"] == [3, 3, 19, 19] and out["width"] == [3, 3, 19, 21]
    assert out["engines"] == str(site / "grasplib" / "data" / "engines_set.npz")
    assert out["written"] == str(xdg / "grasplib" / "sweep_length.npz")
    assert (xdg / "grasplib" / "sweep_length.npz").exists() and out["small"] == 0.41
    assert out["range"] == pytest.approx(0.79)  # design A, r 0.5 (paper Table 3: 0.79)
    after = sorted(p.relative_to(site) for p in site.rglob("*"))
    assert after == before, "something was written into site-packages"
    assert sorted(p.name for p in xdg.iterdir()) == ["grasplib", "numba"]


# -- property-style: random valid inputs never raise, random invalid ones always do -------

def test_random_valid_inputs_obey_the_invariants() -> None:
    rng = np.random.default_rng(11)
    n = 24
    phi1, phi2 = rng.uniform(0, 90, n), rng.uniform(0, 90, n)
    k, mu = 10 ** rng.uniform(-2, 2, n), rng.uniform(0, 3, n)
    r, x_c = rng.uniform(0.05, 1.5, n), rng.uniform(0, 2.5, n)
    res = simulate_batch(phi1, phi2, k, mu, r, x_c)
    assert res.outcome.shape == (n,) and np.all(res.outcome > 0)
    assert np.all(res.outcome < len(OUTCOMES))
    succ = np.isin(res.outcome, [OUTCOMES.index(o) for o in SUCCESS_OUTCOMES])
    np.testing.assert_array_equal(res.success, succ)
    f = res.max_force
    assert np.all(np.isnan(f) | (f >= 0)) and not np.any(np.isinf(f))
    assert np.all(np.isfinite(f[succ]))
    for i in range(3):  # the scalar path agrees with the batch
        g = simulate(Finger(phi1[i], phi2[i], k[i], mu[i]), r[i], x_c[i])
        assert g.outcome == OUTCOMES[res.outcome[i]]
    for p1 in rng.uniform(0, 89, 20):  # every aspect the error message offers is accepted
        lo = math.tan(math.radians(p1))
        hi = min(math.tan(math.radians(min(p1 + 45, 89.9))), 1e3)
        aspect = float(rng.uniform(lo, hi)) * (1 + 1e-12)
        fw = Finger.from_width(p1, min(aspect, hi))
        assert 0 <= fw.phi2 <= 90 and math.isclose(fw.x_box, 1.0)


BAD_VALUES = [(math.nan, ValueError), (math.inf, ValueError), (-1.0, ValueError),
              (1e300, ValueError), ("1", TypeError), (True, TypeError), (None, TypeError),
              ([1.0], TypeError)]


def test_random_invalid_inputs_always_raise_the_documented_error() -> None:
    rng = np.random.default_rng(12)
    good = {"phi1": 25.0, "phi2": 45.0, "k_ratio": 0.1, "mu": 2.0, "length": 1.0, "k1": 1.0}
    for _ in range(60):
        name = str(rng.choice(list(good)))
        value, error = BAD_VALUES[rng.integers(len(BAD_VALUES))]
        if name == "k1" and value is None:
            continue  # k1=None is valid (no absolute stiffness)
        with pytest.raises(error, match=name):
            Finger(**{**good, name: value})
    opts = {"max_travel": 6.0, "max_step": 0.02, "event_tol": 1e-8, "max_turn_deg": 3.0,
            "static_friction": 1.0, "first_step": 1e-3, "max_force_change": 0.05}
    for _ in range(40):
        name = str(rng.choice(list(opts)))
        value, error = BAD_VALUES[rng.integers(len(BAD_VALUES))]
        with pytest.raises(error, match=name):
            Options(**{**opts, name: value})
