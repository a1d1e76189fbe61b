"""Speed of the gripper optimiser (:func:`grasplib.design.optimise`) on the issue's task.

Times one ``optimise`` call for the task of the design issue (object radius ``r/l`` uniform in
[0.3, 0.9], offset ``x_c/l`` uniform in [0, 1.2], ``mu = 2``) with the default search (256
Sobol points, coarse grid, 4 levels of pattern search, design A and the 5-degree grid cells as
baselines), in this process on one core, and prints the wall and CPU time, the grasps simulated,
the rate in grasps per second, the number of designs evaluated and the machine's load, so that
a time can be read against its conditions. The target is under 60 s.

``--points N`` changes the point set (e.g. 1024 for the convergence check), ``--repeat K``
repeats the call and reports the fastest (the others show the spread).

Usage: ``python benchmarks/bench_design.py [--points N] [--repeat K]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from grasplib.design import Task, optimise

TARGET_SECONDS = 60.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=256, help="Sobol points (default 256)")
    parser.add_argument("--repeat", type=int, default=1, help="repetitions (default 1)")
    args = parser.parse_args(argv)
    task = Task(radius=(0.3, 0.9), offset=(0.0, 1.2), mu=2.0)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {os.cpu_count()} cores, load average {load:.2f} at start; "
          f"Python {sys.version.split()[0]}")
    print(f"task: {task.describe()}; {args.points} points, seed 0")
    walls = []
    for i in range(args.repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        res = optimise(task, points=args.points, seed=0)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        walls.append(wall)
        print(f"run {i + 1}: {wall:.1f} s wall, {cpu:.1f} s CPU; "
              f"{res.evaluated['phi1'].size} designs, {res.n_grasps:,} grasps "
              f"({res.n_grasps / wall:,.0f} grasps/s), {res.n_solver_failures} solver failures")
    print(res.summary())
    best = min(walls)
    verdict = "within" if best < TARGET_SECONDS else "OVER"
    print(f"fastest: {best:.1f} s, {verdict} the {TARGET_SECONDS:.0f} s target "
          f"({best / TARGET_SECONDS:.2f} of it)")
    return 0 if best < TARGET_SECONDS else 1


if __name__ == "__main__":
    sys.exit(main())
