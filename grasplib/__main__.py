"""Command-line interface: ``python -m grasplib --help``."""

from __future__ import annotations

import argparse
import json
import sys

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
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m grasplib``."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
