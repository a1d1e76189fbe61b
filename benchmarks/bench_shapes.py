"""Cost of grasp ranges on non-circular objects against the same ranges on circles.

Times, in one run and on one core, :func:`grasplib.sweep.batch_ranges` on the same designs
(the four ranges of the engine issue and a seeded random sample of the design space, as in
``bench_sweep.py``) with the object a circle of radius ``r``, ellipses derived from it (equal
width, aspect 1/2 and 2; and the round ellipse, which takes the general-shape path) and
superellipses of exponent 4 and 8, and prints each CPU time (the least of three runs) and its
ratio to the circle's (each object's batch runs once untimed first: its first call loads the
compiled engine).
The target of the shapes issue: an ellipse at most 3x the circle.

Usage: ``python benchmarks/bench_shapes.py [--n N]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_sweep import ISSUE_SET, MU, random_set  # noqa: E402

from grasplib import engine  # noqa: E402
from grasplib.geometry import Finger  # noqa: E402
from grasplib.shapes import Ellipse, Superellipse  # noqa: E402
from grasplib.sweep import batch_ranges  # noqa: E402

OBJECTS = {
    "circle": lambda r: r,
    "round ellipse (general path)": lambda r: Ellipse(r, r),
    "ellipse b/a = 1/2": lambda r: Ellipse(r, 0.5 * r),
    "ellipse b/a = 2": lambda r: Ellipse(r, 2.0 * r),
    "superellipse n = 4": lambda r: Superellipse(r, r, 4.0),
    "superellipse n = 8": lambda r: Superellipse(r, r, 8.0),
}


def cpu_seconds(ranges, make, repeats: int = 3) -> tuple[float, int]:
    """CPU seconds of one batch of the ``ranges`` with objects ``make(r)`` (the least of
    ``repeats`` runs); grasps run."""
    fingers = [Finger(a, b, k, MU) for a, b, k, _ in ranges]
    objects = [make(r) for *_, r in ranges]
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        out = batch_ranges(fingers, objects)
        best = min(best, time.process_time() - t0)
    return best, sum(g.x_c.size for g in out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=40, help="size of the random sample")
    args = parser.parse_args(argv)
    engine.threads(1)
    # every object's batch once before timing: the first call of each loads its compiled code
    for make in OBJECTS.values():
        cpu_seconds(ISSUE_SET[:1], make, repeats=1)
    for label, ranges in (("issue set", ISSUE_SET), (f"random {args.n}", random_set(args.n))):
        base = None
        for name, make in OBJECTS.items():
            t, n = cpu_seconds(ranges, make)
            base = t if base is None else base
            print(f"{label:10} {name:30} {t:6.2f} s CPU ({n:,} grasps): {t / base:.2f}x circle")
    return 0


if __name__ == "__main__":
    sys.exit(main())
