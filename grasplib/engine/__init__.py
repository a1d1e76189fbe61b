"""The compiled engine: one grasp at a time as scalar numba code, for every object shape.

The physics reads top-down, each layer using only those above it:

1. :mod:`~grasplib.engine.objects`: the objects' geometric primitives (circle, ellipse,
   superellipse), chosen by a shape tuple ``(kind, a, b, n)``.
2. :mod:`~grasplib.engine.approach`: where the object descending on the rest finger first
   meets it.
3. :mod:`~grasplib.engine.finger`: the finger against the object (kinematics, clearances,
   the enclosure and wrap rules).
4. :mod:`~grasplib.engine.cases`: the contact cases (equilibrium, forces, events).
5. :mod:`~grasplib.engine.travel`: the quasi-static travel of a grasp (continuation, event
   location, the events' handlers, snaps past folds), and of a batch.

:mod:`grasplib.simulate` is its Python face (options, checks, results); the public array
functions of :mod:`grasplib.contact`, :mod:`grasplib.shapes` and :mod:`grasplib.geometry`
map these scalar functions over arrays. Every function is compiled by
:func:`grasplib._jit.jit` (cached on disk where possible; with ``NUMBA_DISABLE_JIT=1`` the
same code runs as plain Python, for a debugger).

Threads: :func:`run_batch` spreads a batch over numba's threads (``prange``) unless
:func:`threads` says one, and runs on the calling thread when another thread of this process
is inside a parallel batch (numba's default ``workqueue`` threading layer must not be
entered from two threads at once), so thread pools of callers are safe.
"""

from __future__ import annotations

import threading

import numba
import numpy as np

from .cases import CFG_FIELDS, EVAL_FIELDS, PARAM_ROWS
from .objects import CIRCLE, ELLIPSE, SUPERELLIPSE, shape_tuple_columns
from .travel import HISTORY_FIELDS, N_ROWS, S_ROWS, new_state, run_parallel, run_serial

__all__ = ["CFG_FIELDS", "EVAL_FIELDS", "PARAM_ROWS", "S_ROWS", "N_ROWS", "HISTORY_FIELDS",
           "CIRCLE", "ELLIPSE", "SUPERELLIPSE", "shape_rows", "new_state", "run_batch",
           "threads", "interleaved"]

#: Batches smaller than this run on the calling thread (starting the threads costs more).
PARALLEL_MIN = 16
#: Grasps a thread takes at a time (a hint: the ``tbb`` and ``omp`` threading layers hand
#: chunks out dynamically; the default ``workqueue`` layer splits the loop into one
#: contiguous share per thread whatever the chunk, hence :func:`interleaved`).
PARALLEL_CHUNK = 4
_parallel_lock = threading.Lock()
_threads: int | None = None


def threads(n: int | None = None) -> int:
    """The number of threads a batch may use; ``threads(n)`` sets it for this process (1:
    every batch on the calling thread, as in the workers of a process pool, which already
    use the cores). The default is numba's (the cores, or ``NUMBA_NUM_THREADS``)."""
    global _threads
    if n is not None:
        top = numba.config.NUMBA_NUM_THREADS
        if isinstance(n, bool) or not isinstance(n, int):
            raise TypeError(f"n (threads) must be an integer, got {n!r}")
        if not 1 <= n <= top:
            raise ValueError(f"n (threads) must be in [1, {top}], got {n}")
        _threads = n
    return numba.config.NUMBA_NUM_THREADS if _threads is None else _threads


def shape_rows(shape, n: int) -> np.ndarray:
    """The ``(n, 4)`` table of shape tuples ``(kind, a, b, n)`` of ``shape`` (a Shape or a
    radius, broadcast to ``n`` grasps)."""
    return np.ascontiguousarray(shape_tuple_columns(shape, n).T)


def interleaved(n: int, threads: int) -> np.ndarray:
    """The order in which a parallel batch takes its ``n`` grasps: every ``threads``-th grasp
    in turn (``0, t, 2t, ..., 1, t + 1, ...``). A batch is sorted by design and offset, and a
    grasp's cost follows its offset (a link-1 contact ends at once, a stuck tip walks for
    thousands of steps), so one contiguous share of the batch per thread leaves threads idle;
    interleaved, each share samples the whole batch (Ellipse(0.6, 0.3) range on 2 threads:
    5.35 -> 3.77 ms). The result of each grasp does not depend on the order."""
    return np.concatenate([np.arange(r, n, threads) for r in range(threads)])


def run_batch(P, cfg, S, N, A, W, H) -> None:
    """Run every grasp of the parameter table ``P`` (one row per grasp) with the options
    ``cfg``, changing the state arrays (:func:`new_state`) in place."""
    nt = threads()
    if P.shape[0] >= PARALLEL_MIN and nt > 1 and _parallel_lock.acquire(blocking=False):
        try:
            previous = numba.get_num_threads()
            numba.set_num_threads(nt)
            chunk = numba.set_parallel_chunksize(PARALLEL_CHUNK)
            try:
                run_parallel(P, cfg, S, N, A, W, H, interleaved(P.shape[0], nt))
            finally:
                numba.set_parallel_chunksize(chunk)
                numba.set_num_threads(previous)
        finally:
            _parallel_lock.release()
        return
    run_serial(P, cfg, S, N, A, W, H)
