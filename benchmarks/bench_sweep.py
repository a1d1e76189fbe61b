"""Fast sweep engine against the plain reference implementation, on the same configurations.

Times, in one run and on one core each:

* the fast engine: :func:`grasplib.sweep.sweep_length` (the compiled engine, continuation
  with event location, one :func:`grasplib.simulate_batch` call per chunk) run in this
  process on one thread;
* the reference: :func:`grasplib.reference.reference_grasp_range` (scalar loop over grasps,
  fixed travel steps of 0.002 l, a ``scipy.optimize`` root-find per step),

checks that both give the same ``(x_c)_max`` for every configuration (mismatches are listed,
never hidden), and extrapolates both to the full Figs 5-8 sweeps (link-length and width grids
at 5 deg, 3 stiffness ratios, 3 radii) on 1 and 2 cores.

It then times both on two sets of grasp ranges, each solved by the engine as one batch
(:func:`grasplib.sweep.batch_ranges`): the four ranges named in the engine issue
((25, 45, 0.1, 0.5), (40, 45, 0.1, 0.9), (45, 45, 0.1, 0.5), (45, 0, 0.1, 0.1) as
``(phi1, phi2, k1/k2, r/l)``) and a seeded random sample of the design space (``--n``
ranges, phi1 and phi2 uniform in [0, 90] deg, k1/k2 in {0.1, 1, 10}, r/l in {0.1, 0.5, 0.9}),
and prints the CPU-time ratio reference / engine for each.

With ``--full-sweeps`` it instead runs both full sweeps (default: in this process on every
core; ``--jobs N``: N worker processes), prints their wall times and checks their arrays
against the caches in ``data/``.

Usage: ``python benchmarks/bench_sweep.py [--quick] [--n N] [--sets-only] [--full-sweeps]``
(``--quick``: one configuration and a 5-range sample).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

from grasplib import engine
from grasplib.geometry import Finger
from grasplib.reference import reference_grasp_range
from grasplib.sweep import DATA_DIR, batch_ranges, read_sweep, sweep_length, sweep_width

MU = 2.0
#: The subset: a (phi1, phi2) grid holding C = (5, 0), F = (45, 0), D = (45, 45) and A = (25, 45).
FULL = {"phi1": (5.0, 25.0, 45.0), "phi2": (0.0, 45.0), "k_ratio": (0.1, 10.0),
        "r": (0.1, 0.5, 0.9)}
QUICK = {"phi1": (25.0,), "phi2": (45.0,), "k_ratio": (10.0,), "r": (0.5,)}


def full_sweep_ranges(step: float = 5.0, aspect_step: float = 0.125) -> tuple[int, int]:
    """Number of grasp ranges in the full length and width sweeps (3 k_ratio x 3 radii)."""
    angles = np.arange(0.0, 90.0 + 1e-9, step)
    n_length = angles.size**2 * 9
    n_width = 0
    for phi1 in angles:
        for aspect in np.arange(0.5, 3.0 + 1e-9, aspect_step):
            try:
                Finger.from_width(float(phi1), float(aspect))
            except ValueError:
                continue
            n_width += 9
    return n_length, n_width


def time_fast(grid: dict) -> tuple[float, float, dict]:
    """Wall and CPU seconds of the fast engine on the grid (this process, one core), and
    ``{config: x_c_max}``."""
    t0, c0 = time.perf_counter(), time.process_time()
    sweep = sweep_length(**grid, mu=MU, jobs=1, progress=False)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    out = {}
    for i_k, k in enumerate(grid["k_ratio"]):
        for i_r, r in enumerate(grid["r"]):
            for i_p, p1 in enumerate(grid["phi1"]):
                for i_s, p2 in enumerate(grid["phi2"]):
                    out[k, r, p1, p2] = float(sweep.data["x_c_max"][i_k, i_r, i_p, i_s])
    return wall, cpu, out


def time_reference(configs) -> tuple[float, float, dict]:
    """Wall and CPU seconds of the reference on the same configurations, and
    ``{config: x_c_max}``."""
    out = {}
    t0, c0 = time.perf_counter(), time.process_time()
    for i, (k, r, p1, p2) in enumerate(configs):
        t = time.perf_counter()
        out[k, r, p1, p2] = reference_grasp_range(p1, p2, k, MU, r)["x_c_max"]
        print(f"  reference {i + 1}/{len(configs)}: k1/k2={k:g} r={r:g} phi=({p1:g}, {p2:g}) "
              f"{time.perf_counter() - t:.1f} s", file=sys.stderr)
    return time.perf_counter() - t0, time.process_time() - c0, out


#: (phi1, phi2, k_ratio, r) of the four ranges the engine issue measures
ISSUE_SET = ((25.0, 45.0, 0.1, 0.5), (40.0, 45.0, 0.1, 0.9), (45.0, 45.0, 0.1, 0.5),
             (45.0, 0.0, 0.1, 0.1))


def random_set(n: int, seed: int = 0) -> list[tuple[float, float, float, float]]:
    """``n`` random ``(phi1, phi2, k_ratio, r)`` of the design space (seeded)."""
    rng = np.random.default_rng(seed)
    return [(float(a), float(b), float(k), float(r)) for a, b, k, r in zip(
        rng.uniform(0, 90, n), rng.uniform(0, 90, n), rng.choice([0.1, 1.0, 10.0], n),
        rng.choice([0.1, 0.5, 0.9], n), strict=True)]


def warm_up() -> float:
    """Load (or, on a machine that never ran it, compile) the compiled engine, so that it does
    not count in the timings; returns the seconds it took (once per process)."""
    t0 = time.perf_counter()
    batch_ranges([Finger(25.0, 45.0, 0.1, MU)], [0.5], dx=0.5)
    return time.perf_counter() - t0


def _engine_cpu(fingers, radii, repeats: int = 5):
    """CPU seconds and results of :func:`batch_ranges` (the engine on one thread, as the
    reference runs): the median of ``repeats`` runs, as one run of the issue set takes about
    20 ms, whose single samples vary by 10 % (the reference's 5 s vary by a few)."""
    before = engine.threads()
    engine.threads(1)
    try:
        samples = []
        for _ in range(repeats):
            c0 = time.process_time()
            out = batch_ranges(fingers, radii)
            samples.append(time.process_time() - c0)
        return statistics.median(samples), out
    finally:
        engine.threads(before)


def ratio_on(label: str, ranges) -> float:
    """CPU seconds of the engine (one batch) and of the reference on ``ranges``; prints them,
    the ratio and any range on which the engine and the reference disagree; returns the
    ratio."""
    fingers = [Finger(a, b, k, MU) for a, b, k, _ in ranges]
    radii = [r for *_, r in ranges]
    t_fast, fast = _engine_cpu(fingers, radii)
    c0 = time.process_time()
    ref = [reference_grasp_range(a, b, k, MU, r)["x_c_max"] for a, b, k, r in ranges]
    t_ref = time.process_time() - c0
    differ = [(c, g.x_c_max, x) for c, g, x in zip(ranges, fast, ref, strict=True)
              if abs(g.x_c_max - x) > 1e-9]
    print(f"{label}: {len(ranges)} grasp ranges, {sum(g.x_c.size for g in fast):,} grasps; "
          f"engine {t_fast:.3f} s CPU, reference {t_ref:.1f} s CPU: {t_ref / t_fast:.0f}x; "
          f"(x_c)_max differs from the reference on {len(differ)}")
    for c, a, b in differ:
        print(f"  differs {c}: engine {a:.2f}, reference {b:.2f}")
    return t_ref / t_fast


def _fmt(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.1f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.2f} h"


def measured_full_sweeps() -> list[str]:
    """Wall times recorded in the cached full sweeps, if they are present."""
    lines = []
    for name in ("length", "width"):
        path = DATA_DIR / f"sweep_{name}.npz"
        if path.exists():
            t = read_sweep(path).meta["timing"]
            lines.append(f"  cached data/sweep_{name}.npz: {t['wall_seconds']:.1f} s wall, "
                         f"{t['n_grasps']:,} grasps, {t['executor']}")
    return lines


def full_sweeps(jobs: int | None) -> int:
    """Run both full sweeps (Figs 5-8) (``jobs`` as :func:`grasplib.sweep_length` takes it:
    default this process on every core), print their wall times
    and whether their arrays equal the caches in ``data/``; returns 1 if any differs."""
    bad = 0
    total = 0.0
    for name, func in (("length", sweep_length), ("width", sweep_width)):
        t0 = time.perf_counter()
        s = func(jobs=jobs, progress=False)
        wall = time.perf_counter() - t0
        total += wall
        path = DATA_DIR / f"sweep_{name}.npz"
        same = "no cache to compare"
        if path.exists():
            cached = read_sweep(path)
            diff = [k for k in ("outcome", "x_c_max", "mean_force", "max_force")
                    if not np.array_equal(s[k], cached[k], equal_nan=True)]
            same = "identical to the cache" if not diff else f"DIFFERS from the cache in {diff}"
            bad |= bool(diff)
        print(f"full {name} sweep: {s.meta['timing']['n_grasps']:,} grasps, {wall:.1f} s wall "
              f"({s.meta['timing']['executor']}, {s.meta['timing']['n_chunks']} chunks); {same}")
    print(f"both full sweeps: {total:.1f} s wall (target < 10 s on 2 cores); load average "
          f"{os.getloadavg()[0]:.2f}")
    return int(bad)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one configuration (smoke run)")
    parser.add_argument("--n", type=int, default=100, help="size of the random sample")
    parser.add_argument("--sets-only", action="store_true",
                        help="only the two sets of grasp ranges (skip the sweep subset)")
    parser.add_argument("--full-sweeps", action="store_true",
                        help="only time the two full sweeps (Figs 5-8) and check them "
                             "against the caches")
    parser.add_argument("--jobs", type=int, default=None,
                        help="--full-sweeps: worker processes (default: this process, numba's "
                             "threads on every core)")
    args = parser.parse_args(argv)
    if args.full_sweeps:
        return full_sweeps(args.jobs)
    print(f"compiled engine loaded in {warm_up():.1f} s (once per process; the first run on a "
          "machine compiles it, about a minute, and caches it on disk)")
    if args.sets_only or not args.quick:
        ratio_on("issue set", ISSUE_SET if not args.quick else ISSUE_SET[:1])
        ratio_on("random sample", random_set(5 if args.quick else args.n))
        if args.sets_only:
            return 0
    grid = QUICK if args.quick else FULL
    configs = [(k, r, p1, p2) for k in grid["k_ratio"] for r in grid["r"]
               for p1 in grid["phi1"] for p2 in grid["phi2"]]
    n = len(configs)
    print(f"subset: {n} grasp ranges (phi1 {grid['phi1']}, phi2 {grid['phi2']}, "
          f"k1/k2 {grid['k_ratio']}, r/l {grid['r']}, mu {MU}); cpu_count {os.cpu_count()}, "
          f"load average {os.getloadavg()[0]:.2f}")

    w_fast, t_fast, x_fast = time_fast(grid)
    w_ref, t_ref, x_ref = time_reference(configs)

    mismatches = [(c, x_fast[c], x_ref[c]) for c in configs
                  if not np.isclose(x_fast[c], x_ref[c], rtol=0.0, atol=1e-9)]
    print(f"(x_c)_max: {n - len(mismatches)}/{n} configurations agree")
    for (k, r, p1, p2), a, b in mismatches:
        print(f"  MISMATCH k1/k2={k:g} r={r:g} phi=({p1:g}, {p2:g}): fast {a:.2f}, "
              f"reference {b:.2f}")

    # CPU time of this process: robust to other load on the machine (wall time also shown)
    per_fast, per_ref = t_fast / n, t_ref / n
    print(f"fast engine: {t_fast:.2f} s CPU, {w_fast:.2f} s wall "
          f"({1e3 * per_fast:.1f} ms CPU per grasp range, 1 core)")
    print(f"reference:   {t_ref:.2f} s CPU, {w_ref:.2f} s wall "
          f"({1e3 * per_ref:.0f} ms CPU per grasp range, 1 core)")
    print(f"speed ratio reference / fast: {t_ref / t_fast:.0f}x (CPU), "
          f"{w_ref / w_fast:.0f}x (wall)")

    n_length, n_width = full_sweep_ranges()
    total = n_length + n_width
    print(f"full Figs 5-8 sweeps: {n_length} + {n_width} = {total} grasp ranges; extrapolated "
          "from this subset (2 cores assumes ideal scaling):")
    for name, per in (("fast", per_fast), ("reference", per_ref)):
        print(f"  {name:9}: {_fmt(total * per)} on 1 core, {_fmt(total * per / 2)} on 2 cores")
    lines = measured_full_sweeps()
    if lines:
        print("measured (the subset is small per batch, so the full sweeps run faster per range):")
        print("\n".join(lines))
    return 1 if mismatches else 0


if __name__ == "__main__":
    sys.exit(main())
