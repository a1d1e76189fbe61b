"""The caches are keyed by results (grasplib.fingerprint), not by the text of the sources.

Planted edits, each in a copy of the package run as plain Python (``NUMBA_DISABLE_JIT=1``,
which runs the same code without compiling it, a few seconds): a comment and a rename leave
the shipped caches' fingerprint valid; a changed constant of the physics, or of the sweep's
own arithmetic, makes it stale and names what moved. The copy's fingerprint is compared with
the one stored in ``data/sweep_length.npz``, which the compiled engine made: so the same test
checks that the tolerance covers the compiled and the plain-Python code's rounding.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from grasplib import fingerprint as fp
from grasplib.sweep import DATA_DIR, cache_fingerprint, read_sweep

PACKAGE = Path(fp.__file__).resolve().parent

#: (file, old text, new text): edits that change no result ...
HARMLESS = {
    "comment": ("engine/travel.py", "# -- the release after a breakaway",
                "# -- the release after a breakaway (a comment changed here)"),
    "rename": ("engine/travel.py", "_tip_path_end", "_end_of_tip_path"),
    "docstring": ("simulate.py", "When a stuck tip breaks away: release the stored spring energy",
                  "When a stuck tip lets go: release the stored spring energy"),
}
#: ... and edits that change results: constants of the physics, a numerical setting's
#: default (events located 10,000 times more coarsely; ``max_step`` four times longer is not
#: one: the results are converged, and no probe moves by 1e-6), and the sweep's mean force.
HARMFUL = {
    "two-point tolerance": ("engine/finger.py", "TWO_POINT_TOL = 1e-10", "TWO_POINT_TOL = 1e-3"),
    "onset travel": ("engine/travel.py", "_HOLD_TRAVEL = 1e-4", "_HOLD_TRAVEL = 0.5"),
    "event_tol default": ("simulate.py", "event_tol: float = 1e-8", "event_tol: float = 1e-4"),
    "mean force": ("sweep.py", "/ np.maximum(n, 1)", "/ np.maximum(n + 1, 1)"),
}


def _stored() -> dict:
    s = read_sweep(DATA_DIR / "sweep_length.npz")
    return s.meta["inputs"]["fingerprint"]


def _planted(tmp_path: Path, edit: tuple[str, str, str]) -> dict:
    """The fingerprint of a copy of the package with one edit, as plain Python."""
    rel, old, new = edit
    pkg = tmp_path / "grasplib"
    shutil.copytree(PACKAGE, pkg, ignore=shutil.ignore_patterns("__pycache__", "data"))
    path = pkg / rel
    text = path.read_text()
    assert old in text, (rel, old)
    path.write_text(text.replace(old, new))
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONPATH": str(tmp_path),
           "PYTHONWARNINGS": "ignore"}
    code = "import json, grasplib.sweep as s; print(json.dumps(s.cache_fingerprint()))"
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=600, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name", list(HARMLESS))
def test_an_edit_that_changes_no_result_leaves_the_caches_valid(name, tmp_path):
    assert fp.differences(_stored(), _planted(tmp_path, HARMLESS[name])) == []


@pytest.mark.parametrize("name", list(HARMFUL))
def test_an_edit_that_changes_results_makes_the_caches_stale(name, tmp_path):
    assert fp.differences(_stored(), _planted(tmp_path, HARMFUL[name])) != []


def test_the_fingerprint_is_the_shipped_caches():
    fresh = cache_fingerprint()
    assert fp.differences(_stored(), fresh) == []
    s = read_sweep(DATA_DIR / "sweep_width.npz")
    assert fp.differences(s.meta["inputs"]["fingerprint"], fresh) == []


def test_differences_compares_within_the_tolerance():
    a = {"grasps": {"outcome": ["enveloping", "jammed"], "y_end": [0.5, 1.0]},
         "sweeps": {"length": {"n_success": [3.0, 4.0], "x_c_max": [0.5, None]}}}
    b = json.loads(json.dumps(a))
    b["grasps"]["y_end"][1] = 1.0 + 0.5 * fp.RTOL  # rounding: the same
    assert fp.differences(a, b) == []
    b["grasps"]["y_end"][0] = 0.5 + 1e-4  # a result: differs
    b["grasps"]["outcome"][1] = "deflection_limit"
    b["sweeps"]["length"]["n_success"][0] = 2.0
    assert fp.differences(a, b) == ["grasps.outcome[1]", "grasps.y_end[0]",
                                    "sweeps.length.n_success[0]"]
    assert fp.differences(None, b) == ["fingerprint"]
    c = json.loads(json.dumps(a))
    c["grasps"]["y_end"].append(2.0)
    assert fp.differences(a, c) == ["grasps.y_end"]


def test_the_engines_set_is_keyed_by_results(monkeypatch):
    """The designed set is stale when an engine probe's result moves, not when a text does."""
    pytest.importorskip("pymunk")
    pytest.importorskip("mujoco")
    from grasplib import engines as E

    path = DATA_DIR / "engines_set.npz"
    if not path.is_file():
        pytest.skip("no designed set in data/")
    assert E.load_set(path)[1]["stale"] == []
    moved = E.engine_fingerprint()
    moved["mujoco"]["theta1"][1] += 1e-3
    monkeypatch.setattr(E, "engine_fingerprint", lambda *a, **k: moved)
    assert E.load_set(path)[1]["stale"] == ["engines_fingerprint"]
