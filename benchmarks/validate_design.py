"""Does :func:`grasplib.design.optimise` find what it says? A check on fresh points.

For the design issue's task (object radius ``r/l`` uniform in [0.3, 0.9], offset ``x_c/l``
uniform in [0, 1.2], ``mu = 2``) it

1. runs ``optimise(task, seed=0)`` with the defaults and times it (target: under 60 s);
2. chooses the best feasible cell of the 5-degree grid (``k1/k2`` 0.1, 1, 10; the default
   reaction-travel bound) on a *separate* sample of ``--grid-points`` iid points;
3. scores the returned optimum, design A and that cell on ``--fresh`` iid points drawn with a
   seed the optimiser was never run or tuned with, and prints each rate with its 95 % Wilson
   interval and the optimum's paired differences with their 95 % intervals.

The issue's conditions: each difference above -0.005, and the rate ``optimise`` reports within
0.02 of the fresh estimate. Exit status 0 when all hold.

Usage: ``python benchmarks/validate_design.py [--fresh N] [--grid-points N] [--seed S]``.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from grasplib.design import DEFAULT_MIN_TRAVEL, PAPER_A, Task, evaluate, grid_designs, optimise
from grasplib.stats import paired_difference

#: Streams of this check (the optimiser draws from streams 1 and 2 of its own seed).
FRESH_STREAM, GRID_STREAM = 7, 8
MIN_DIFFERENCE, MAX_RATE_ERROR, TARGET_SECONDS = -0.005, 0.02, 60.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fresh", type=int, default=20_000, help="fresh points (20000)")
    parser.add_argument("--grid-points", type=int, default=1024,
                        help="points that choose the grid cell (1024)")
    parser.add_argument("--seed", type=int, default=20261221,
                        help="seed of the fresh and grid samples (20261221)")
    args = parser.parse_args(argv)
    task = Task(radius=(0.3, 0.9), offset=(0.0, 1.2), mu=2.0)
    t0 = time.perf_counter()
    res = optimise(task, seed=0)
    seconds = time.perf_counter() - t0
    print(res.summary())
    print(f"optimise: {seconds:.1f} s wall (target < {TARGET_SECONDS:.0f} s)")

    cells = grid_designs(5.0, (0.1, 1.0, 10.0))
    g = evaluate(cells, task, points=args.grid_points, seed=args.seed, stream=GRID_STREAM)
    ok = g["travel"] >= DEFAULT_MIN_TRAVEL
    rate = np.where(ok, g["success_rate"], -1.0)
    cell = cells[int(np.argmax(rate))]
    print(f"best feasible 5-degree cell on {args.grid_points} separate points: "
          f"({cell[0]:g}, {cell[1]:g}), k1/k2 {cell[2]:g}, {100 * rate.max():.1f} %")

    b = res.best
    designs = {"optimum": (b.phi1, b.phi2, b.k_ratio), "A": PAPER_A, "grid cell": tuple(cell)}
    f = evaluate(list(designs.values()), task, points=args.fresh, seed=args.seed,
                 stream=FRESH_STREAM)
    print(f"on {args.fresh:,} fresh iid points (seed {args.seed}, stream {FRESH_STREAM}):")
    good = seconds < TARGET_SECONDS
    for j, name in enumerate(designs):
        line = (f"  {name:<10} {100 * f['success_rate'][j]:.2f} % "
                f"[{100 * f['ci_low'][j]:.2f}, {100 * f['ci_high'][j]:.2f}]")
        if j:
            m, lo, hi = paired_difference(f["success"][0], f["success"][j])
            good &= m > MIN_DIFFERENCE
            line += (f"; optimum minus it {100 * m:+.2f} points, 95 % interval "
                     f"[{100 * lo:+.2f}, {100 * hi:+.2f}]")
        print(line)
    error = res.success_rate - f["success_rate"][0]
    good &= abs(error) <= MAX_RATE_ERROR
    print(f"reported rate {100 * res.success_rate:.2f} % minus fresh estimate: "
          f"{100 * error:+.2f} points (limit +-{100 * MAX_RATE_ERROR:g})")
    print("all conditions hold" if good else "A CONDITION FAILS")
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
