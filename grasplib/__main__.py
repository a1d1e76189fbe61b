"""Command-line interface: ``python -m grasplib --help``."""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import warnings
from pathlib import Path

__all__ = ["main", "build_parser"]


def _cmd_tables(args: argparse.Namespace) -> int:
    from .tables import format_rows, rows_as_dicts, table_rows

    rows = table_rows(tables=tuple(args.table) if args.table else ("table3", "table2", "table4"))
    if args.json:
        json.dump(rows_as_dicts(rows), sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(format_rows(rows))
    return 0


def _cmd_grasp(args: argparse.Namespace) -> int:
    from . import Finger, simulate

    g = simulate(Finger(args.phi1, args.phi2, args.k_ratio, args.mu), args.r, args.x_c)
    print(f"outcome: {g.outcome} (success: {g.success}); first contact: {g.first_contact}")
    print(f"travel: {g.y_end:.4f} l; theta1 = {g.theta1:.3f} deg, theta2 = {g.theta2:.3f} deg")
    print(f"peak force f_R l / k_T: {g.max_force:.4f}; cases: "
          + " -> ".join(dict.fromkeys(g.history.case)))
    return 0


class UsageError(ValueError):
    """A bad command-line value; the message names the flag."""


def _flag_range(flag: str, value: float, lo: float, hi: float) -> float:
    """``value`` if it is finite and in ``[lo, hi]``, else :class:`UsageError` naming ``flag``."""
    if not (math.isfinite(value) and lo <= value <= hi):
        raise UsageError(f"{flag} must be a finite number in [{lo:g}, {hi:g}], got {value!r}")
    return value


def _writable_output(flag: str, out: Path) -> Path:
    """``out`` if a file can be created beside it (checked before hours of computing)."""
    if out.is_dir():
        raise UsageError(f"{flag} {out} is a directory; give a file name such as {out}/x.npz")
    existing = next(p for p in out.parents if p.exists())
    if not existing.is_dir():
        raise UsageError(f"{flag} {out}: cannot write there ({existing} is not a directory)")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=out.parent, prefix=".grasplib-write-test-"):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise UsageError(f"{flag} {out}: cannot write there ({reason})") from None
    return out


def _cmd_sweep(args: argparse.Namespace) -> int:
    import numpy as np

    from .sweep import SweepWriteWarning, default_path, sweep_length, sweep_width

    _flag_range("--step-deg", args.step_deg, 0.1, 90.0)
    _flag_range("--aspect-step", args.aspect_step, 0.001, 2.5)
    _flag_range("--mu", args.mu, 0.0, 1000.0)
    if args.jobs is not None and not 1 <= args.jobs <= 4096:
        raise UsageError(f"--jobs must be an integer in [1, 4096], got {args.jobs}")
    angles = np.round(np.arange(0.0, 90.0 + 1e-9, args.step_deg), 10)
    out = _writable_output("--out", Path(args.out) if args.out else default_path(args.kind))
    common = {"phi1": angles, "mu": args.mu, "jobs": args.jobs,
              "progress": not args.no_progress, "out": out}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if args.kind == "length":
            sweep = sweep_length(phi2=angles, **common)
        else:
            aspect = np.round(np.arange(0.5, 3.0 + 1e-9, args.aspect_step), 10)
            sweep = sweep_width(aspect=aspect, **common)
    for w in caught:  # the write checked up front may still fail (a full disk)
        if isinstance(w.message, SweepWriteWarning):
            cause = w.message.cause
            print(f"error: {w.message.path}: not written ({cause.strerror or cause})",
                  file=sys.stderr)
            return 1
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    t = sweep.meta["timing"]
    fails = int(sweep.data["n_solver_failures"].sum())
    n_cfg = int((sweep.data["n_x"] > 0).sum())
    print(f"{args.kind} sweep: {n_cfg} grasp ranges, {t['n_grasps']:,} grasps, "
          f"{fails} solver failures, {t['wall_seconds']:.1f} s wall "
          f"({t['chunk_seconds_total']:.1f} s in chunks, {t['executor']}) -> {out}")
    return 0


def _cmd_engines(args: argparse.Namespace) -> int:
    from . import engines as E

    args.engine = list(dict.fromkeys(args.engine or E.ENGINES))
    missing = [e for e, v in E.versions().items() if v == "absent" and e in args.engine]
    if missing:
        raise UsageError(f"{', '.join(missing)} not installed: pip install -e \".[physics]\"")
    if not 1 <= args.jobs <= 4096:
        raise UsageError(f"--jobs must be an integer in [1, 4096], got {args.jobs}")
    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit must be a positive integer, got {args.limit}")
    if args.convergence:
        out = _writable_output("--out", Path(args.out) if args.out else
                               E.default_set_path().with_name("engines_convergence.npz"))
        grasps = E.convergence_subset()[:args.limit]
        res = E.convergence(grasps, engines=tuple(args.engine),
                            variants=("default", *E.VARIANTS, *E.CHEAPER), jobs=args.jobs,
                            progress=not args.no_progress)
        E.save_convergence(res, out)
        for (e, v), r in res.items():
            d = res[e, "default"]
            moved = int((r["outcome"] != d["outcome"]).sum())
            print(f"{e:7s} {v:16s} CPU {r['cpu'].sum():6.0f} s, outcome differs from the "
                  f"default in {moved} of {len(grasps)}")
        print(f"-> {out}")
        return 0
    out = _writable_output("--out", Path(args.out) if args.out else E.default_set_path())
    arrays = E.run_set(out, engines=tuple(args.engine), jobs=args.jobs, limit=args.limit,
                       progress=not args.no_progress)
    meta = json.loads(str(arrays["meta"]))
    n = meta["n_grasps"]
    parts = [f"{e} {meta['cpu_seconds'][e]:.0f} s" for e in args.engine]
    agree = [f"{e} {int((arrays[f'{e}_success'] == arrays['grasplib_success']).sum())}/{n}"
             for e in args.engine]
    print(f"engines set: {n} grasps; CPU {', '.join(parts)}; success/failure as grasplib: "
          f"{', '.join(agree)}; {meta['wall_seconds_last_run']:.0f} s wall -> {out}")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from .design import DEFAULT_MIN_TRAVEL, Task, optimise

    if args.points is not None and not 1 <= args.points <= 100_000:
        raise UsageError(f"--points must be an integer in [1, 100000], got {args.points}")
    for flag in ("rescore_points", "validation_points"):
        v = getattr(args, flag)
        if v is not None and not 2 <= v <= 1_000_000:
            raise UsageError(f"--{flag.replace('_', '-')} must be an integer in [2, 1000000], "
                             f"got {v}")
    task = Task(radius=_pair("--radius", args.radius), offset=_pair("--offset", args.offset),
                mu=args.mu)

    def progress(line: str) -> None:
        if not args.no_progress:
            print(f"\r{line:<70}", end="", file=sys.stderr, flush=True)

    travel = DEFAULT_MIN_TRAVEL if args.min_travel is None else args.min_travel
    res = optimise(task, k_ratio=(args.k_min, args.k_max), max_width=args.max_width,
                   max_height=args.max_height, min_travel=travel,
                   points=args.points or 256, seed=args.seed,
                   rescore_points=args.rescore_points,
                   validation_points=args.validation_points, progress=progress)
    if not args.no_progress:
        print(f"\r{'done in ' + format(res.seconds, '.1f') + ' s':<70}", file=sys.stderr)
    if args.json:
        json.dump(res.as_dict(), sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(res.summary())
    return 0 if res.ok else 1


def _pair(flag: str, values: list[float]) -> float | tuple[float, float]:
    """One value, or a ``(low, high)`` range, from a flag given one or two numbers."""
    if len(values) == 1:
        return values[0]
    if len(values) != 2:
        raise UsageError(f"{flag} takes one value or a range LOW HIGH, got {len(values)} values")
    return (values[0], values[1])


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (subcommands ``tables``, ``grasp`` and those added by studies)."""
    parser = argparse.ArgumentParser(
        prog="python -m grasplib",
        description="Compliant two-link gripper simulation (after Dollar & Howe 2005).",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("tables", help="Tables 2-4 recomputed, side by side with the paper")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument("--table", action="append", choices=["table2", "table3", "table4"],
                   help="only this table (repeatable)")
    p.set_defaults(func=_cmd_tables)

    p = sub.add_parser("grasp", help="simulate one grasp and summarise it")
    p.add_argument("phi1", type=float, help="rest angle of link 1 (deg)")
    p.add_argument("phi2", type=float, help="rest angle of link 2 relative to link 1 (deg)")
    p.add_argument("r", type=float, help="object radius (link lengths)")
    p.add_argument("x_c", type=float, help="object offset from the centreline (link lengths)")
    p.add_argument("--k-ratio", type=float, default=0.1, help="k1/k2 (default 0.1)")
    p.add_argument("--mu", type=float, default=2.0, help="friction coefficient (default 2)")
    p.set_defaults(func=_cmd_grasp)

    p = sub.add_parser("sweep", help="design-space sweeps of Figs 5-8 (cached in data/)",
                       description="Compute a parameter study in resumable chunks on all cores "
                       "and save it as a compressed npz (default data/sweep_<kind>.npz). "
                       "An interrupted run resumes from <out>.partial/.")
    p.add_argument("kind", choices=["length", "width"],
                   help="link-length (Figs 5, 6) or grasper-width (Figs 7, 8) parameterisation")
    p.add_argument("--step-deg", type=float, default=5.0,
                   help="grid step of phi1 (and phi2) in degrees (default 5)")
    p.add_argument("--aspect-step", type=float, default=0.125,
                   help="grid step of y_box/x_box for the width sweep (default 0.125)")
    p.add_argument("--mu", type=float, default=2.0, help="friction coefficient (default 2)")
    p.add_argument("--jobs", type=int, default=None,
                   help="worker processes, each on one thread (default: this process, "
                   "numba's threads on every core; 1 = one thread)")
    p.add_argument("--out", default=None, help="output .npz (default data/sweep_<kind>.npz)")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("engines", help="the designed set in the physics engines (cached)",
                       description="Simulate the designed set (designs A-F at k1/k2 0.1, "
                       "design A at 1 and 10 and the Fig. 5 panel optima, r 0.1, 0.5, 0.9, "
                       "offsets every 0.05 l) in pymunk "
                       "and MuJoCo (grasplib.engines; needs the physics extra) and save each "
                       "grasp's outcome, first contact, travel and peak forces with their "
                       "provenance (default data/engines_set.npz). An interrupted run resumes.")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--out", default=None, help="output .npz (default data/engines_set.npz)")
    p.add_argument("--engine", action="append", choices=["pymunk", "mujoco"], default=None,
                   help="only this engine (repeatable; default both)")
    p.add_argument("--limit", type=int, default=None,
                   help="only the first N grasps of the set (a smoke test)")
    p.add_argument("--convergence", action="store_true",
                   help="instead: the convergence check on ~30 grasps of every kind, each "
                   "setting halved or doubled (default data/engines_convergence.npz)")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=_cmd_engines)

    p = sub.add_parser("design", help="optimise a gripper for a task (rest angles, k1/k2)",
                       description="Search phi1, phi2 and k1/k2 for the design that grasps the "
                       "largest share of a task (object radii and offsets in link lengths): a "
                       "search on a Sobol point set, the leading designs re-scored on a larger "
                       "iid sample (rates with 95 %% intervals), and a check of the optimum "
                       "against the paper's design A and the best 5-degree grid cell on fresh "
                       "points.")
    p.add_argument("--radius", type=float, nargs="+", required=True, metavar="R",
                   help="object radius r/l: one value or a range LOW HIGH")
    p.add_argument("--offset", type=float, nargs="+", required=True, metavar="X",
                   help="object offset x_c/l: one value or a range LOW HIGH")
    p.add_argument("--mu", type=float, default=2.0, help="friction coefficient (default 2)")
    p.add_argument("--max-width", type=float, default=None,
                   help="largest rest width of a finger from the centreline, in l")
    p.add_argument("--max-height", type=float, default=None,
                   help="largest rest height above the robot's face, in l")
    p.add_argument("--min-travel", type=float, default=None,
                   help="smallest reaction travel before the deflection limit, in l "
                   "(default 0.25; 0: off)")
    p.add_argument("--k-min", type=float, default=0.01, help="lowest k1/k2 (default 0.01)")
    p.add_argument("--k-max", type=float, default=100.0, help="highest k1/k2 (default 100)")
    p.add_argument("--points", type=int, default=None,
                   help="size of the Sobol point set of the search (default 256)")
    p.add_argument("--rescore-points", type=int, default=None, metavar="N",
                   help="iid points the leading designs are re-scored on (default 16 x points)")
    p.add_argument("--validation-points", type=int, default=None, metavar="N",
                   help="fresh iid points of the final check (default 16 x points)")
    p.add_argument("--seed", type=int, default=0, help="seed of the point sets (default 0)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.set_defaults(func=_cmd_design)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m grasplib``.

    Bad values give one line ``error: ...`` naming the flag or parameter on stderr and exit
    status 2 (argparse's own usage errors also exit 2); a file that cannot be read or written
    gives one line and status 1; never a traceback.
    """
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        print(f"error:{where} {exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\ninterrupted; finished sweep chunks are kept, rerun the same command to resume",
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
