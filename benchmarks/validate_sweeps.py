"""Are the shipped sweeps converged? Both full sweeps again with every setting four times finer.

Runs :func:`grasplib.sweep_length` and :func:`grasplib.sweep_width` with every numerical
setting of the continuation divided by 4 (:meth:`grasplib.Options.refined`: ``max_step``,
``event_tol``, ``max_turn_deg``, ``first_step`` and ``max_force_change``; the modelling
choices as the caches were made) and
compares them with ``data/sweep_length.npz`` and ``data/sweep_width.npz``:

* grasp outcomes that change, counted by (cached, refined) outcome and by whether the grasp
  leaves or joins the successes;
* cells whose ``(x_c)_max`` changes, listed (one offset step is a grasp at the edge of the
  range decided differently; more would be a different range);
* cells whose mean peak force moves by more than 1 %, and those among them that move by more
  than 1e-4 too (a thousandth of the median cell's mean, about 0.1: below it, a cell whose
  mean is near zero moves by a percent when one grasp's tiny peak does): those whose
  successful grasps stay the same are numerics of the force itself; the others follow from a
  grasp joining or leaving the mean.

Exit status 0 when no ``(x_c)_max`` moves by more than one offset step and no mean force
moves by more than 1 % and 1e-4 in a cell whose successful grasps are the same. Takes about four
times as long as the two sweeps (``bench_sweep.py --full-sweeps``).

Usage: ``python benchmarks/validate_sweeps.py``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter

import numpy as np

from grasplib.simulate import OUTCOMES, SUCCESS_OUTCOMES, Options
from grasplib.sweep import DATA_DIR, Sweep, read_sweep, sweep_length, sweep_width

#: Mean-force tolerance: relative, and absolute (for means near zero).
REL_TOL, ABS_TOL = 1e-2, 1e-4
REFINE = 4.0


def _cell_label(s: Sweep, cell: tuple[int, ...]) -> str:
    return ", ".join(f"{n} {s.axes[n][i]:g}"
                     for n, i in zip(s.meta["dims"]["x_c_max"], cell, strict=True))


def compare(name: str, cached: Sweep, fine: Sweep) -> bool:
    """Print how ``fine`` differs from ``cached``; True when within the conditions above."""
    oc, of = np.asarray(cached["outcome"]), np.asarray(fine["outcome"])
    names = np.asarray(OUTCOMES)
    codes = [OUTCOMES.index(o) for o in SUCCESS_OUTCOMES]  # as Sweep.measures
    success, success_f = np.isin(oc, codes), np.isin(of, codes)
    changed = oc != of
    pairs = Counter((names[a], names[b]) for a, b in zip(oc[changed], of[changed], strict=True))
    print(f"{name}: {changed.sum():,} of {oc.size:,} outcomes change "
          f"({(success & ~success_f).sum()} leave the successes, "
          f"{(~success & success_f).sum()} join them)")
    for (a, b), n in pairs.most_common():
        print(f"  {a} -> {b}: {n}")
    xm, xf = np.asarray(cached["x_c_max"]), np.asarray(fine["x_c_max"])
    step = cached.meta["inputs"]["dx"]
    moved = ~np.isclose(xm, xf, rtol=0.0, atol=1e-9, equal_nan=True)
    far = moved & ~np.isclose(xm, xf, rtol=0.0, atol=step + 1e-9)
    print(f"  (x_c)_max: {moved.sum()} of {xm.size} cells move ({far.sum()} by more than "
          f"one offset step)")
    for cell in map(tuple, np.argwhere(moved)):
        print(f"    {_cell_label(cached, cell)}: {xm[cell]:.2f} -> {xf[cell]:.2f}")
    mm, mf = np.asarray(cached["mean_force"]), np.asarray(fine["mean_force"])
    with np.errstate(invalid="ignore"):
        rel = np.abs(mm - mf) > REL_TOL * np.abs(mf)
        off = rel & (np.abs(mm - mf) > ABS_TOL)
    off |= np.isnan(mm) != np.isnan(mf)
    same_set = ~(success != success_f).any(axis=-1)
    print(f"  mean force: {rel.sum()} cells move by more than {REL_TOL:.0%}, {off.sum()} of "
          f"them by more than {ABS_TOL:g} too, {(off & same_set).sum()} of those with the same "
          "successful grasps")
    for cell in map(tuple, np.argwhere(rel & (np.abs(mf) > 1e-9))):
        why = "same successes" if same_set[cell] else "a grasp joins or leaves"
        print(f"    {_cell_label(cached, cell)}: {mm[cell]:.6g} -> {mf[cell]:.6g} ({why})")
    return not far.any() and not (off & same_set).any()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.parse_args(argv)
    ok = True
    for name, func in (("length", sweep_length), ("width", sweep_width)):
        cached = read_sweep(DATA_DIR / f"sweep_{name}.npz")
        options = Options(**cached.meta["inputs"]["options"])
        t0 = time.perf_counter()
        fine = func(options=options.refined(REFINE), progress=False)
        print(f"{name} sweep, settings / {REFINE:g}: {time.perf_counter() - t0:.1f} s wall")
        ok &= compare(name, cached, fine)
    print("converged within the conditions" if ok else "NOT converged within the conditions")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
