"""numba's on-disk cache may be damaged; grasplib then rebuilds it (grasplib/_jit.py).

A process killed while numba writes its cache, or a full disk, leaves truncated index
(``.nbi``) and data (``.nbc``) files; numba's own loader then raises ``UnpicklingError`` on
every later run. Here the cache files of the engine's batch entry points (the ones a run
reads: their callees' code is linked into theirs) are truncated: the next run must warn once,
give the same result, and leave a cache the run after it loads without a word. (No writable
cache location at all: the installed-wheel test of test_hardening.py.)
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

RUN = r"""
import json, warnings
warnings.simplefilter("always")
from grasplib import Finger, grasp_range, simulate
gr = grasp_range(Finger(25, 45, 0.1), 0.5)
g = simulate(Finger(40, 45, 0.1), 0.9, 0.5)
print(json.dumps({"x_c_max": gr.x_c_max, "mean_force": gr.mean_force,
                  "max_force": g.max_force}))
"""


def _module(folder: Path, stem: str) -> str:
    """``engine.travel`` for ``engine/travel.py`` (``shapes`` for ``shapes.py``)."""
    return ".".join((*folder.parts, stem))


def _run(pkg: Path, home: Path) -> tuple[dict, list[str], str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(PYTHONPATH=str(pkg), HOME=str(home), XDG_CACHE_HOME=str(home / "xdg"),
               PYTHONDONTWRITEBYTECODE="1")
    proc = subprocess.run([sys.executable, "-c", RUN], cwd=home, env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    warned = [line for line in proc.stderr.splitlines() if "CacheWarning" in line]
    return json.loads(proc.stdout.strip().splitlines()[-1]), warned, proc.stderr


def test_damaged_cache_is_discarded_and_rebuilt(tmp_path):
    pkg, home = tmp_path / "pkg", tmp_path / "home"
    home.mkdir()
    # a copy of the package with the cache this checkout already holds (modification times
    # kept, so numba finds it valid; without one the first run below compiles it)
    shutil.copytree(ROOT / "grasplib", pkg / "grasplib", copy_function=shutil.copy2,
                    ignore=shutil.ignore_patterns("*.pyc"))
    want, warned, err = _run(pkg, home)
    assert warned == [], err
    cached = sorted((pkg / "grasplib").glob("**/__pycache__/*.nb[ic]"))
    modules = {_module(p.parent.parent.relative_to(pkg / "grasplib"), p.name.split(".")[0])
               for p in cached}
    compiled = {_module(p.parent.relative_to(ROOT / "grasplib"), p.stem)
                for p in (ROOT / "grasplib").glob("**/*.py")
                if re.search(r"_jit import .*\bjit\b", p.read_text(encoding="utf-8"))}
    engine = {m for m in compiled if m.startswith("engine.")}
    # every module of the engine is cached (the run uses them all), and only compiled
    # modules are (files a deleted module left in a working copy's __pycache__ aside)
    sources = {_module(p.parent.relative_to(ROOT / "grasplib"), p.stem)
               for p in (ROOT / "grasplib").glob("**/*.py")}
    assert engine and engine <= modules and modules & sources <= compiled, (modules, compiled)
    # the files a run reads first are those of the batch entry points (the callees' code is
    # linked into theirs): truncated, they must be discarded and rebuilt
    entry = [p for p in cached if p.name.startswith(("travel.run_serial", "travel.run_parallel"))]
    assert entry, cached
    for p in entry:
        p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    got, warned, err = _run(pkg, home)
    assert got == want
    assert len(warned) == 1 and "discarded and rebuilt" in warned[0], err
    again, warned, err = _run(pkg, home)
    assert again == want and warned == [], err


@pytest.mark.parametrize("kind", ["load", "save"])
def test_cache_errors_are_warnings(monkeypatch, kind):
    """In process: a load that raises is a miss, a save that raises twice leaves the code
    compiled in memory; each with one warning (grasplib._jit._SafeCache)."""
    import numpy as np

    from grasplib import _jit

    def boom(*args, **kwargs):
        raise EOFError("truncated")

    monkeypatch.setattr(_jit, "_warned", set())
    monkeypatch.setattr(_jit.FunctionCache, f"{kind}_overload", boom)

    def double(x):
        return 2.0 * x

    with pytest.warns(_jit.CacheWarning) as record:
        f = _jit.jit(double)
        assert f(np.float64(1.5)) == 3.0
        assert f(np.int64(2)) == 4.0  # a second signature: no second warning
    assert len(record) == 1


def test_a_change_to_any_compiled_module_changes_every_cache_key(tmp_path):
    """numba keys a cached function by its own file only, but its machine code embeds its
    callees from other files: grasplib keys every function by all modules with compiled
    code (``_jit.sources_digest``). A change to one of them (``engine/cases.py``) changes
    the key; a change to a module without compiled code (``design.py``) does not."""
    from grasplib._jit import sources_digest

    pkg = tmp_path / "grasplib"
    shutil.copytree(ROOT / "grasplib", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    before = sources_digest(pkg)
    assert before == sources_digest(ROOT / "grasplib")
    (pkg / "design.py").write_text((pkg / "design.py").read_text() + "\n# a comment\n")
    assert sources_digest(pkg) == before
    cases = pkg / "engine" / "cases.py"
    cases.write_text(cases.read_text() + "\n# a comment\n")
    assert sources_digest(pkg) != before
