"""Side-by-side benchmark of grasplib's engine in two source trees (before and after).

Every measurement runs in a fresh subprocess whose working directory and ``PYTHONPATH`` are
the tree, so ``import grasplib`` picks that tree's package (the child reports the
``grasplib.__file__`` it imported and the harness checks it lies in the tree). The children
use only public API that exists in both trees.

Measured, per tree
------------------
ranges
    Wall seconds of ``grasp_range(Finger(25, 45, 0.1), obj)`` (``dx = 0.01``) with ``obj``
    the circle ``0.5``, ``Ellipse(0.6, 0.3)`` and ``Superellipse(0.6, 0.3, 4)``, median of
    ``--repeats`` calls (more for calls that are very short), and the ratios shape / circle
    of those medians.
simulate
    Milliseconds of ``simulate(Finger(25, 45, 0.1), 0.5, x_c)`` (it records the history) at
    ``x_c`` = 0.7 and 0.9 (with the number of history states) and 0.1, 0.2, ..., 0.5,
    median of repeats.
issue set
    CPU-time ratio reference / engine on the engine issue's four grasp ranges, as the
    tree's own ``benchmarks/bench_sweep.py --sets-only --n 1`` prints it (its one-range
    random sample is ignored).
full sweeps (``--full-sweeps``)
    Wall seconds of both full sweeps (Figs 5-8), as the tree's ``bench_sweep.py
    --full-sweeps`` runs them (its own default executor) and prints them.
chapter 14 (``--chapter14``)
    Wall seconds of executing ``book/14_beyond_circles.ipynb`` at full size
    (``GRASPBOOK_TEST`` unset) with nbclient, as nbmake does for ``make book``, on a copy in
    a temporary folder (the kernel starts there; nothing is written into ``book/``).
explorer
    Median milliseconds per slider move over the parameter controls (the ``params`` row of
    ``benchmarks/bench_explorer.py --moves 10``). The tree's own script is used; a tree
    without one is run with the other tree's script (said in the notes).

Compile time is never counted: a warm-up process per tree first calls every entry point once
(numba compiles the engine and caches it on disk, or loads the cache), and every measuring
process makes each timed call once untimed before timing it (``bench_sweep.py`` has its own
warm-up; chapter 14 is executed once in test mode first, untimed). The trees are interleaved
per measurement, before, after, before, after (``--rounds`` pairs), so that drift in the
machine's speed affects both alike; each value is the median over all rounds' samples.
Nothing is asserted: the table shows the issue's targets and whether ``after`` meets them.

Usage: ``python benchmarks/bench_engine.py --before DIR --after DIR [--full-sweeps]
[--chapter14] [--repeats N] [--rounds N] [--json out.json]``
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SIM_XC = (0.7, 0.9, 0.1, 0.2, 0.3, 0.4, 0.5)
EXPLORER_ARGS = ("--moves", "10")  # its default, 30, takes about 90 s a run on the old engine
MARK = "@@grasplib "  # the line by which a child reports the grasplib it imported

# -- children (run inside a tree) ------------------------------------------------------------


def _timed(call, repeats: int, min_total: float = 0.2) -> list[float]:
    """Seconds of ``call()`` after one untimed call: ``repeats`` samples, more (up to 1000)
    until they add up to ``min_total`` seconds."""
    call()
    samples: list[float] = []
    while len(samples) < repeats or (sum(samples) < min_total and len(samples) < 1000):
        t0 = time.perf_counter()
        call()
        samples.append(time.perf_counter() - t0)
    return samples


def child_warmup(repeats: int) -> dict:
    from grasplib import Finger, grasp_range, simulate
    from grasplib.shapes import Ellipse, Superellipse

    t0 = time.perf_counter()
    f = Finger(25, 45, 0.1)
    for obj in (0.5, Ellipse(0.6, 0.3), Superellipse(0.6, 0.3, 4)):
        grasp_range(f, obj, dx=0.1)
    simulate(f, 0.5, 0.7)
    return {"warmup_s": [time.perf_counter() - t0]}


def child_ranges(repeats: int) -> dict:
    from grasplib import Finger, grasp_range
    from grasplib.shapes import Ellipse, Superellipse

    f = Finger(25, 45, 0.1)
    objects = {"circle": 0.5, "ellipse": Ellipse(0.6, 0.3),
               "superellipse": Superellipse(0.6, 0.3, 4)}
    return {f"range_{k}": _timed(lambda o=o: grasp_range(f, o), repeats)
            for k, o in objects.items()}


def child_simulate(repeats: int) -> dict:
    from grasplib import Finger, simulate

    f = Finger(25, 45, 0.1)
    out = {}
    for x in SIM_XC:
        out[f"sim_{x}"] = [1e3 * s for s in _timed(lambda x=x: simulate(f, 0.5, x), repeats)]
        out[f"states_{x}"] = [len(simulate(f, 0.5, x).history)]
    return out


def child_chapter14(repeats: int) -> dict:
    import nbformat
    from nbclient import NotebookClient

    from grasplib.sweep import StaleSweepError, load_sweep

    notes = []
    for name in ("length", "width"):
        try:
            load_sweep(name, recompute=False)
        except StaleSweepError as exc:
            notes.append(f"data/sweep_{name}.npz not current, the full-size chapter "
                         f"recomputes it (counted) and rewrites it: {exc}"[:300])

    def execute(test_mode: bool) -> float:
        os.environ.pop("GRASPBOOK_TEST", None)
        if test_mode:
            os.environ["GRASPBOOK_TEST"] = "1"
        with tempfile.TemporaryDirectory() as tmp:
            copy = Path(tmp) / "14_beyond_circles.ipynb"
            shutil.copy("book/14_beyond_circles.ipynb", copy)
            nb = nbformat.read(copy, as_version=4)
            nb.cells.append(nbformat.v4.new_code_cell(
                "import grasplib; print(grasplib.__file__)"))  # which grasplib the kernel ran
            t0 = time.perf_counter()
            NotebookClient(nb, timeout=1200, resources={"metadata": {"path": tmp}}).execute()
            seconds = time.perf_counter() - t0
        kernel_file = nb.cells[-1].outputs[0]["text"].strip()
        if Path(kernel_file).resolve() != Path("grasplib/__init__.py").resolve():
            raise RuntimeError(f"the kernel imported {kernel_file}, not this tree's grasplib")
        return seconds

    execute(test_mode=True)  # warm-up, untimed
    return {"chapter14": [execute(test_mode=False)], "notes": notes}


def child_script(script: str, *args: str) -> None:
    """Run ``script`` (path) as ``__main__`` with ``args``, as ``python script args`` would."""
    import runpy

    sys.path[0] = str(Path(script).resolve().parent)
    sys.argv = [script, *args]
    runpy.run_path(script, run_name="__main__")


def child_main(argv: list[str]) -> int:
    import grasplib

    print(MARK + grasplib.__file__, flush=True)
    kind, rest = argv[0], argv[1:]
    if kind == "script":
        child_script(*rest)
        return 0
    print(json.dumps(globals()[f"child_{kind}"](int(rest[0]))))
    return 0


# -- parent --------------------------------------------------------------------------------


def run_child(tree: Path, *args: str) -> tuple[str, str, int]:
    """stdout (after the grasplib line), stderr and exit code of a child run in ``tree``."""
    env = {k: v for k, v in os.environ.items() if k != "GRASPBOOK_TEST"}
    env["PYTHONPATH"] = str(tree)
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", *args],
                          cwd=tree, env=env, capture_output=True, text=True)
    first, _, out = proc.stdout.partition("\n")
    if not first.startswith(MARK):
        raise RuntimeError(f"child {args} in {tree} failed:\n{proc.stderr[-3000:]}")
    imported = Path(first[len(MARK):]).resolve()
    if not imported.is_relative_to(tree):
        raise RuntimeError(f"child in {tree} imported {imported}")
    return out, proc.stderr, proc.returncode


def parse_script(kind: str, out: str) -> dict:
    """Samples parsed from the output of ``bench_sweep.py`` / ``bench_explorer.py``."""
    notes = []
    if kind == "issue":
        m = re.search(r"^issue set:.*reference [\d.]+ s CPU: (\d+)x; \(x_c\)_max differs "
                      r"from the reference on (\d+)", out, re.M)
        if m and m[2] != "0":
            notes.append(f"issue set: (x_c)_max differs from the reference on {m[2]} ranges")
        value = m and float(m[1])
    elif kind == "sweeps":
        m = re.search(r"^both full sweeps: ([\d.]+) s wall", out, re.M)
        notes += [line for line in out.splitlines() if "DIFFERS" in line]
        value = m and float(m[1])
    else:
        m = re.search(r"^params\s+([\d.]+)", out, re.M)
        value = m and float(m[1])
    if value is None:
        notes.append(f"{kind}: could not read the script's output: {out[-300:]!r}")
    return {kind: [value] if value is not None else [], "notes": notes}


def measure(kind: str, tree: Path, other: Path, repeats: int) -> dict:
    """One measurement in one tree (a fresh process)."""
    if kind in ("issue", "sweeps"):
        args = ("--sets-only", "--n", "1") if kind == "issue" else ("--full-sweeps",)
        out, err, _ = run_child(tree, "script", "benchmarks/bench_sweep.py", *args)
        return parse_script(kind, out + err)
    if kind == "explorer":
        script = tree / "benchmarks/bench_explorer.py"
        note = []
        if not script.exists():
            script = other / "benchmarks/bench_explorer.py"
            note = [f"{tree} has no bench_explorer.py: ran {script} on its grasplib"]
        out, err, _ = run_child(tree, "script", str(script), *EXPLORER_ARGS)
        res = parse_script(kind, out + err)
        res["notes"] += note
        return res
    out, err, rc = run_child(tree, kind, str(repeats))
    if rc:
        raise RuntimeError(f"child {kind} in {tree} failed:\n{err[-3000:]}")
    return json.loads(out.strip().splitlines()[-1])


def median(samples) -> float | None:
    return statistics.median(samples) if samples else None


#: table rows: key, label, target text, test of (before, after) for "after meets it"
ROWS = [
    ("range_circle", "grasp_range circle r=0.5 (s)", "", None),
    ("range_ellipse", "grasp_range Ellipse(0.6, 0.3) (s)", "", None),
    ("range_superellipse", "grasp_range Superellipse(0.6, 0.3, 4) (s)", "", None),
    ("ratio_ellipse", "  ellipse / circle (x)", "<= 2", lambda b, a: a <= 2),
    ("ratio_superellipse", "  superellipse n=4 / circle (x)", "<= 3", lambda b, a: a <= 3),
    *[(f"sim_{x}", f"simulate x_c={x} (ms)", "< 2 ms" if x > 0.6 else "",
       (lambda b, a: a < 2) if x > 0.6 else None) for x in SIM_XC[:2]],
    *[(f"states_{x}", f"  history states x_c={x}", "", None) for x in SIM_XC[:2]],
    *[(f"sim_{x}", f"simulate x_c={x} (ms)", "", None) for x in SIM_XC[2:]],
    ("issue", "issue set: reference / engine CPU (x)", ">= 250x", lambda b, a: a >= 250),
    ("explorer", "explorer slider move, median (ms)", "< 100 ms", lambda b, a: a < 100),
    ("sweeps", "both full sweeps (s wall)", "< 10 s", lambda b, a: a < 10),
    ("chapter14", "chapter 14 full size (s wall)", "after/before <= 0.2",
     lambda b, a: b / a >= 5),
]


def table(values: dict[str, dict[str, float | None]]) -> list[dict]:
    """The rows of the table (those with a value in either tree)."""
    rows = []
    for key, label, target, test in ROWS:
        b, a = values["before"].get(key), values["after"].get(key)
        if b is None and a is None:
            continue
        ratio = a / b if a is not None and b else None
        met = None if test is None or a is None or (b is None and key == "chapter14") \
            else bool(test(b, a))
        rows.append({"key": key, "label": label, "before": b, "after": a, "ratio": ratio,
                     "target": target, "met": met})
    return rows


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def print_table(rows: list[dict]) -> None:
    head = ("measurement", "before", "after", "after/before", "target", "after meets")
    lines = [(r["label"], _fmt(r["before"]), _fmt(r["after"]), _fmt(r["ratio"]), r["target"],
              {None: "", True: "yes", False: "NO"}[r["met"]]) for r in rows]
    widths = [max(len(x[i]) for x in [head, *lines]) for i in range(len(head))]
    for i, line in enumerate([head, *lines]):
        print(" | ".join(c.ljust(w) if j == 0 else c.rjust(w)
                         for j, (c, w) in enumerate(zip(line, widths, strict=True))))
        if i == 0:
            print("-+-".join("-" * w for w in widths))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--child"]:
        return child_main(argv[1:])
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", type=Path, required=True, help="source tree before")
    parser.add_argument("--after", type=Path, required=True, help="source tree after")
    parser.add_argument("--full-sweeps", action="store_true", help="time both full sweeps")
    parser.add_argument("--chapter14", action="store_true", help="time chapter 14, full size")
    parser.add_argument("--repeats", type=int, default=7, help="timed calls per process")
    parser.add_argument("--rounds", type=int, default=2, help="before/after pairs per value")
    parser.add_argument("--json", type=Path, help="write the table and every sample here")
    args = parser.parse_args(argv)
    trees = {"before": args.before.resolve(), "after": args.after.resolve()}
    kinds = ["ranges", "simulate", "issue"]
    kinds += ["sweeps"] * args.full_sweeps + ["chapter14"] * args.chapter14
    if any((t / "benchmarks/bench_explorer.py").exists() for t in trees.values()):
        kinds.append("explorer")
    print(f"before: {trees['before']}\nafter:  {trees['after']}\nload average at start "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    samples: dict[str, dict[str, list]] = {side: {} for side in trees}
    notes: list[str] = []
    for kind in ["warmup", *kinds]:
        for _ in range(1 if kind == "warmup" else args.rounds):
            for side, tree in trees.items():
                other = trees["after" if side == "before" else "before"]
                t0 = time.perf_counter()
                res = measure(kind, tree, other, args.repeats)
                for n in res.pop("notes", []):
                    if f"{side}: {n}" not in notes:
                        notes.append(f"{side}: {n}")
                for key, vals in res.items():
                    samples[side].setdefault(key, []).extend(vals)
                print(f"  {kind:9} {side:6} {time.perf_counter() - t0:6.1f} s", file=sys.stderr)

    values = {side: {k: median(v) for k, v in s.items()} for side, s in samples.items()}
    for v in values.values():
        for shape in ("ellipse", "superellipse"):
            if v.get("range_circle") and v.get(f"range_{shape}") is not None:
                v[f"ratio_{shape}"] = v[f"range_{shape}"] / v["range_circle"]
    rows = table(values)
    print()
    print_table(rows)
    warm = {side: _fmt(values[side]["warmup_s"]) for side in trees}
    print(f"\nnumba compile: done (or the on-disk cache loaded) in a warm-up process per tree "
          f"({warm['before']} s before, {warm['after']} s after), and every timed call made "
          "once untimed in its own process first: no compile time is counted.")
    print(f"{args.rounds} round(s) interleaved before/after per measurement, {args.repeats} "
          f"repeats per process; load average at end {os.getloadavg()[0]:.2f}")
    for n in notes:
        print(f"note: {n}")
    if args.json:
        args.json.write_text(json.dumps({"trees": {k: str(v) for k, v in trees.items()},
                                         "rows": rows, "samples": samples, "notes": notes},
                                        indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
