"""numba's compiler for grasplib, with an on-disk cache that never stops grasplib from running.

Every compiled function of grasplib is decorated with :func:`jit`. It compiles with the
options the engine relies on (``error_model='numpy'``: a division by zero gives IEEE
infinities and NaNs, as numpy does; ``nogil``) and caches the machine code on disk, as
numba's ``cache=True`` does (beside the module in ``__pycache__``, else in numba's user
cache, ``$XDG_CACHE_HOME/numba`` or ``~/.cache/numba``, or where ``NUMBA_CACHE_DIR`` says),
so that later processes load it instead of compiling again. Unlike ``cache=True``:

* where no cache location can be written (a package folder the user cannot write and no
  writable home), grasplib compiles in memory for this process only, with one warning;
  numba's own decorator raises ``RuntimeError: cannot cache function ...`` at import;
* a cache file that cannot be read (truncated by a process killed while writing it, a full
  disk) is discarded and rebuilt, with one warning; numba's loader raises on every later
  run until someone deletes the file by hand.

The first compile on a machine takes about a minute (65 s of CPU for the whole engine,
measured on a 2-core x86-64 machine with numba 0.68); a later process loads the cached code
in a second or two. The first compile of the engine's stepping loop in a process (the entry
points in :data:`ANNOUNCED`, which embed the whole engine) says so on stderr, once, so that a
chapter or a widget that waits for it tells the reader why; the small array helpers compile
in a second or two, silently.

* a cached function is keyed by the source of *every* grasplib module with compiled functions
  (:func:`sources_digest`), not only by its own file: its machine code embeds the functions
  it calls, which numba's cache does not track across files (a change to
  ``engine/cases.py`` alone would otherwise leave ``engine/travel.py``'s cached stepping loop
  running the old cases).

With ``NUMBA_DISABLE_JIT=1`` the functions run as plain Python (for a debugger).
"""

from __future__ import annotations

import hashlib
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

from numba import njit, types
from numba.core.caching import FunctionCache
from numba.core.dispatcher import Dispatcher
from numba.extending import intrinsic, overload

__all__ = ["JIT_OPTIONS", "CacheWarning", "jit", "jit_inline", "jit_parallel",
           "sources_digest"]

#: compile options of every grasplib function (see the module docstring)
JIT_OPTIONS = {"error_model": "numpy", "nogil": True}
#: the compiled functions whose first compile is the minute-long one, announced on stderr
ANNOUNCED = ("run_serial", "run_parallel")

_warned: set[str] = set()


class CacheWarning(RuntimeWarning):
    """numba's on-disk cache could not be used; grasplib runs on, compiling in memory."""


def _warn_once(kind: str, message: str) -> None:
    if kind not in _warned:
        _warned.add(kind)
        warnings.warn(message, CacheWarning, stacklevel=3)


def _note_compile() -> None:
    if "compile" not in _warned:
        _warned.add("compile")
        print("grasplib: compiling the engine for this machine (about a minute, once; later "
              "runs load it from numba's cache)", file=sys.stderr, flush=True)


def sources_digest(root: Path | None = None) -> str:
    """SHA-256 over the modules of the package folder ``root`` (default grasplib's) that use
    this compiler (every ``*.py`` below it whose source imports ``_jit``), in path order."""
    root = Path(__file__).resolve().parent if root is None else Path(root)
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if b"_jit import" in text or path.name == "_jit.py":
            h.update(path.relative_to(root).as_posix().encode() + b"\0" + text + b"\0")
    return h.hexdigest()


_SOURCES = sources_digest()


class _SafeCache(FunctionCache):
    """numba's function cache, keyed by :func:`sources_digest` too; a file it cannot load or
    save is discarded, not raised."""

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), _SOURCES)

    def load_overload(self, sig, target_context):
        try:
            loaded = super().load_overload(sig, target_context)
        except Exception as exc:  # noqa: BLE001 - any unreadable file is a cache miss
            self._discard("load", exc)
            loaded = None
        if loaded is None and self._py_func.__name__ in ANNOUNCED:
            _note_compile()
        return loaded

    def save_overload(self, sig, data):
        try:
            super().save_overload(sig, data)
        except Exception:  # noqa: BLE001 - a damaged index: empty it and try once more
            self._discard_quietly()
            try:
                super().save_overload(sig, data)
            except Exception as exc:  # noqa: BLE001 - e.g. a full disk: run uncached
                _warn_once("save", f"grasplib: numba could not write its cache in "
                           f"{self._cache_path} ({type(exc).__name__}: {exc}); the compiled "
                           f"code is used in this process only")

    def _discard(self, what: str, exc: Exception) -> None:
        _warn_once("load", f"grasplib: numba's cache in {self._cache_path} could not be "
                   f"{what}ed ({type(exc).__name__}: {exc}); it is discarded and rebuilt")
        self._discard_quietly()

    def _discard_quietly(self) -> None:
        try:
            self.flush()  # an empty index: every entry is a miss, and is written anew
        except OSError:
            pass


def _compile(func: Callable, **extra) -> Callable:
    disp = njit(**JIT_OPTIONS, **extra)(func)
    if not isinstance(disp, Dispatcher):  # NUMBA_DISABLE_JIT=1: the plain function
        return disp
    try:
        disp._cache = _SafeCache(disp.py_func)  # what Dispatcher.enable_caching does
    except RuntimeError as exc:  # "no locator available": nowhere to write a cache
        _warn_once("locate", f"grasplib: no writable place for numba's cache ({exc}); "
                   "grasplib compiles in memory in every process, about a minute each (set "
                   "NUMBA_CACHE_DIR to a writable folder to keep the compiled code)")
    return disp


def jit(func: Callable) -> Callable:
    """Compile ``func`` with :data:`JIT_OPTIONS` and the safe on-disk cache (a decorator)."""
    return _compile(func)


def jit_inline(func: Callable) -> Callable:
    """:func:`jit` with numba's ``inline='always'``: the function's body is compiled into
    each compiled caller (numba inlines in its own IR, before LLVM sees the code), so a call
    passes no arrays. For the small helpers that the stepping loop calls on every trial with
    the state arrays: each array is passed as seven machine words, and the calls cost about
    14 % of the engine's time on the sweeps (measured on a 2-core AMD EPYC, one thread).
    Called from Python, it is an ordinary compiled function."""
    return _compile(func, inline="always")


def jit_parallel(func: Callable) -> Callable:
    """:func:`jit` with numba's ``parallel=True`` (loops over ``numba.prange`` run on
    numba's threads; see :func:`grasplib.engine.threads`)."""
    return _compile(func, parallel=True)


def _borrow(a):
    """``a`` itself; in compiled code, a view of the array ``a`` that owns no reference
    (private: for the batch loops of :mod:`grasplib.engine.travel` only).

    A compiled function that receives an array increments the array's reference count on
    entry and decrements it on exit, with atomic instructions (``NRT_incref`` /
    ``NRT_decref``); the stepping loop passes its state arrays down some ten calls deep
    thousands of times a grasp, and those instructions took about 40 % of the engine's time
    on the issue set (profiled on a 2-core AMD EPYC). A borrowed view has a null memory-info
    pointer, for which both are no-ops. It must not outlive ``a``: borrow only arrays that
    the caller keeps alive for the whole call (not a temporary allocated in the same
    function, which numba frees right after its last use), and never return it to Python.
    ``tests/test_engine.py`` holds the rest: the array model's first two members are the
    pointers it nulls, and numba's allocation statistics balance over a batch.
    """
    return a


@intrinsic
def _borrowed(typingctx, a):
    def codegen(context, builder, signature, args):
        val = args[0]
        for i in (0, 1):  # the array's meminfo and parent pointers, set to null
            val = builder.insert_value(val, val.type.elements[i](None), i)
        return val
    return a(a), codegen


@overload(_borrow)
def _borrow_overload(a):
    if isinstance(a, types.Array):
        return lambda a: _borrowed(a)
    return None
