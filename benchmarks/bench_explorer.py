"""Cost of one slider move of :class:`grasplib.widgets.GraspExplorer`.

Builds the explorer with matplotlib's non-interactive Agg backend (as in a headless kernel)
and moves each control ``--moves`` times through the widget's own update path, exactly what
a kernel does when the front end reports a move: it sets the control's ``value`` and the
observers run (re-simulation if a parameter changed, then the redraw into the
``ipywidgets.Image`` values). Each move is timed with the wall clock; the time spent inside
:func:`grasplib.simulate` (wrapped where the explorer calls it) is reported as a share.

Each control moves back and forth in small steps about the explorer's starting state
(``phi1 = 40, phi2 = 45, k1/k2 = 0.1, r = 0.5, x_c = 0.5, mu = 2``, as in chapter 2;
an enveloping grasp of about 100 recorded states), as a dragged slider
does; ``aspect`` is moved on an ellipse, ``n`` on a superellipse, ``shape`` cycles through
the three objects and the travel ``y`` sweeps the recorded history. Before the timed moves
of a control the explorer is reset to the starting state and moved twice untimed (warm-up).

The columns: median, 90th percentile and largest wall time of one move (ms), the median
CPU time of the process (``time.process_time``; less disturbed than the wall clock when
other work shares the cores), the share of the wall time spent in ``simulate``, and the
median wall time of the rest (the drawing and the widget bookkeeping, which does not depend
on the engine).

``--widgets FILE`` times another version of ``grasplib/widgets.py`` (loaded as a module of
the installed ``grasplib``), e.g. the one before the in-place redraw::

    git show b333858~1:grasplib/widgets.py > /tmp/widgets_old.py
    python benchmarks/bench_explorer.py --widgets /tmp/widgets_old.py

Usage: ``python benchmarks/bench_explorer.py [--moves N] [--no-traces] [--widgets FILE]``
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import time

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

import grasplib  # noqa: E402

START = {"phi1": 40.0, "phi2": 45.0, "k_ratio": 0.1, "r": 0.5, "x_c": 0.5, "mu": 2.0,
         "shape": "circle", "aspect": 0.5, "n": 4.0}
#: triangle wave of offsets: consecutive values always differ
TRIANGLE = (1, 2, 3, 4, 3, 2, 1, 0, -1, -2, -3, -4, -3, -2, -1, 0)


def _tri(i: int) -> int:
    return TRIANGLE[i % len(TRIANGLE)]


def move_values(name: str, n: int, y_max: float) -> list:
    """The ``n`` successive values given to control ``name``."""
    if name == "shape":
        return [("ellipse", "superellipse", "circle")[i % 3] for i in range(n)]
    if name == "y":  # a sweep over the travel and back, in n steps
        frac = np.abs(((np.arange(1, n + 1) * 2.0 / max(n, 1)) % 2.0) - 1.0)
        return [float(f * y_max) for f in 1.0 - frac]
    step = {"phi1": 1.0, "phi2": 1.0, "r": 0.02, "x_c": 0.02, "mu": 0.05, "n": 0.2}
    if name == "k_ratio":
        return [START[name] * 10 ** (0.1 * _tri(i)) for i in range(n)]
    if name == "aspect":
        return [START[name] * 10 ** (0.02 * _tri(i)) for i in range(n)]
    return [START[name] + step[name] * _tri(i) for i in range(n)]


def reset(e, name: str) -> None:
    """Back to the starting state (the shape that the control ``name`` needs)."""
    shape = {"aspect": "ellipse", "n": "superellipse"}.get(name, "circle")
    e.set(**{**START, "shape": shape})


def load_widgets(path: str | None):
    """``grasplib.widgets``, or the module in file ``path`` as a module of ``grasplib``."""
    if path is None:
        from grasplib import widgets

        return widgets
    spec = importlib.util.spec_from_file_location("grasplib._bench_widgets", path)
    module = importlib.util.module_from_spec(spec)
    module.__package__ = grasplib.__name__
    spec.loader.exec_module(module)
    return module


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=30, help="timed moves per control")
    parser.add_argument("--traces", action=argparse.BooleanOptionalAction, default=True,
                        help="the explorer's traces figure (default: on)")
    parser.add_argument("--widgets", metavar="FILE", default=None,
                        help="time this version of grasplib/widgets.py instead")
    args = parser.parse_args(argv)
    widgets = load_widgets(args.widgets)

    sim_time = [0.0]
    real_simulate = widgets.simulate

    def timed_simulate(*a, **k):
        t0 = time.perf_counter()
        try:
            return real_simulate(*a, **k)
        finally:
            sim_time[0] += time.perf_counter() - t0

    widgets.simulate = timed_simulate
    t0 = time.perf_counter()
    e = widgets.GraspExplorer(**START, traces=args.traces)
    print(f"build: {1e3 * (time.perf_counter() - t0):.0f} ms (includes the first simulation)")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; "
          f"{args.moves} moves per control, traces {'on' if args.traces else 'off'}")
    print(f"{'control':10} {'median ms':>10} {'p90 ms':>8} {'max ms':>8} {'CPU ms':>8}"
          f" {'simulate':>9} {'rest ms':>8}")
    names = ["phi1", "phi2", "k_ratio", "r", "x_c", "mu", "shape", "aspect", "n", "y"]
    all_param: list[float] = []
    for name in names:
        reset(e, name)
        slider = e.sliders[name]
        values = move_values(name, args.moves + 2, float(e.sliders["y"].max))
        for v in values[:2]:  # warm-up
            slider.value = v
        times: list[float] = []
        cpu: list[float] = []
        sims: list[float] = []
        for v in values[2:]:
            sim_time[0] = 0.0
            c0, t0 = time.process_time(), time.perf_counter()
            slider.value = v
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            sims.append(sim_time[0])
        ms, sim_ms = np.array(times) * 1e3, np.array(sims) * 1e3
        share = sim_ms.sum() / ms.sum()
        print(f"{name:10} {statistics.median(ms):10.1f} {np.percentile(ms, 90):8.1f} "
              f"{ms.max():8.1f} {1e3 * statistics.median(cpu):8.1f} {100 * share:8.1f}% "
              f"{np.median(ms - sim_ms):8.1f}")
        if name != "y":
            all_param.extend(ms)
    ms = np.array(all_param)
    print(f"{'params':10} {np.median(ms):10.1f} {np.percentile(ms, 90):8.1f} {ms.max():8.1f}")
    widgets.simulate = real_simulate
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
