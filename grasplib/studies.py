"""The design studies as analysis: batched tables, model variants, the paper's claims checked.

Everything the book *concludes* is computed here, from :mod:`grasplib` and the cached sweeps in
``data/``; the chapters only call these functions and show the results, and
:mod:`grasplib.studyplots` only draws. Nothing in this module imports matplotlib.

Overview
--------
* :func:`test_mode`, :func:`study_sweep` -- the cached Figs 5-8 sweeps (read as they are under
  test);
* :func:`table_rows_batch`, :func:`variant_study` -- Tables 2-4 and the model-variant study as
  single vectorised batches;
* :class:`Claim`, :func:`claims_table` -- one statement of the paper, what we find, what the
  paper says, and a verdict decided by code (``reproduced``, ``differs``, ``not reproduced``,
  ``no data``, ...); rendered as an HTML table;
* ``*_claims`` functions -- the claims of each section of the paper, checked;
* :func:`scorecard` -- every figure, table and claim of the paper with the book's answer;
* :class:`Checks` -- numerical checks of a derivation, shown as a table and asserted;
* :func:`html_table`, :func:`comparison_table` -- HTML tables for the book;
* :func:`load_experiment` -- a reader's measurements in the format of
  ``data/experiment_template.csv``.
"""

from __future__ import annotations

import csv
import html as _html
import math
import os
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .geometry import Finger, offsets, series_stiffness
from .simulate import Grasp, Options, simulate, simulate_batch
from .sweep import (
    DATA_DIR,
    SHIPPED_DATA_DIR,
    GraspRange,
    Sweep,
    batch_ranges,
    cache_paths,
    load_sweep,
    read_sweep,
    stale_inputs,
)
from .tables import CONFIGURATIONS, PUBLISHED, PUBLISHED_GEOMETRY, RADII, Row

__all__ = [
    "STATUSES",
    "TOL_RANGE",
    "TOL_FORCE",
    "NEAR",
    "test_mode",
    "study_sweep",
    "batch_ranges",
    "MEASURES",
    "table_rows_batch",
    "variant_study",
    "Claim",
    "claims_table",
    "status_counts",
    "length_study_claims",
    "width_study_claims",
    "table_claims",
    "table4_claims",
    "falloff_claim",
    "friction_claim",
    "reaction_claim",
    "scorecard",
    "scorecard_markdown",
    "claims_markdown",
    "Checks",
    "html_table",
    "comparison_table",
    "EXPERIMENT_COLUMNS",
    "EXPERIMENT_TEMPLATE",
    "Experiment",
    "load_experiment",
    "ExplorerCase",
    "grasp_explorer_cases",
]

#: Verdicts, in the order the scorecard counts them.
STATUSES = ("reproduced", "differs", "not reproduced", "contradicted by the paper's table",
            "no data", "drawn")

#: A published grasp range counts as reproduced within one offset step (0.01) plus the
#: rounding of the printed two decimals (0.005).
TOL_RANGE = 0.015
#: The same for a printed mean force (absolute, in the table's normalised unit).
TOL_FORCE = 0.015
#: "Near-optimal": within one contour (0.05) of a panel's best grasp range.
NEAR = 0.05
_EPS = 1e-9
#: Measures of a table cell: grasp range, mean whole-grasp peak force, mean peak after breakaway
MEASURES = ("x_c_max", "mean_force", "mean_force_free")


def test_mode() -> bool:
    """True when the book runs under the test suite (``GRASPBOOK_TEST=1``): small workloads."""
    return os.environ.get("GRASPBOOK_TEST") == "1"


# --------------------------------------------------------------------------- data


def study_sweep(name: str, *, fast: bool | None = None) -> Sweep:
    """The cached sweep of Figs 5-6 (``'length'``) or Figs 7-8 (``'width'``).

    Normally this is :func:`grasplib.load_sweep` (recomputed when the cache is missing or
    stale). Under test (``fast``, default :func:`test_mode`) the cache in ``data/`` is read as
    it is, never recomputed; a note on stderr says when it is out of date.

    Parameters
    ----------
    name : {'length', 'width'}
        Which study.
    fast : bool, optional
        Read the cache without recomputing (default: :func:`test_mode`).

    Returns
    -------
    Sweep
        The sweep, axes ``k_ratio, r, phi1`` and ``phi2`` or ``aspect``.
    """
    fast = test_mode() if fast is None else fast
    if not fast:
        return load_sweep(name, progress=False)
    # the first cache that exists in the lookup order (installed: user cache, then shipped)
    paths = cache_paths(name)
    path = next((q for q in paths if q.is_file()), paths[0])
    sweep = read_sweep(path)
    diff = stale_inputs(name, sweep)
    if diff:
        print(f"note: {path.name} is out of date ({', '.join(diff)}); shown as cached",
              file=sys.stderr)
    return sweep


def table_rows_batch(table: str, names: Sequence[str], *, dx: float = 0.01,
                     options: Options | None = None, rule: str = "largest",
                     k_ratio: float = 0.1, mu: float = 2.0,
                     radii: Sequence[float] = RADII,
                     measures: Sequence[str] = ("x_c_max", "mean_force")) -> list[Row]:
    """Rows of Table 2, 3 or 4 for the configurations ``names``, solved as one batch.

    The same numbers as :func:`grasplib.tables.table_rows` (at ``dx = 0.01``), with the step,
    the range rule and the radii exposed. ``table='table2'`` normalises by ``x_box`` (radius
    and offsets in units of the rest width, force ``f_R x_box / k_T``); ``'table3'`` and
    ``'table4'`` by the link length. The paper's value is attached where it is published;
    the implied geometries ``A*``/``B*`` are compared with A/B.

    Parameters
    ----------
    table : {'table2', 'table3', 'table4'}
        Which table.
    names : sequence of str
        Keys of :data:`grasplib.tables.CONFIGURATIONS`.
    dx : float
        Offset step in the table's unit.
    options : Options, optional
        Model reading (default: :class:`grasplib.Options`).
    rule : {'largest', 'contiguous'}
        Range rule of :func:`grasplib.grasp_range`.
    k_ratio, mu : float
        Stiffness ratio and friction coefficient.
    radii : sequence of float
        Object radii in the table's unit; published values are attached only for the
        paper's three radii.
    measures : sequence of str
        Drawn from :data:`MEASURES`: the grasp range, the mean of the whole-grasp peak force
        and the mean of the peak after breakaway (both force readings face the paper's force).

    Returns
    -------
    list of Row
        One row per measure, configuration and radius (use :func:`batch_ranges` for the
        underlying :class:`grasplib.GraspRange` objects).
    """
    return [row for row, _ in _table_batch(table, names, dx=dx, options=options, rule=rule,
                                           k_ratio=k_ratio, mu=mu, radii=radii,
                                           measures=measures)]


def _table_batch(table: str, names: Sequence[str], *, dx: float = 0.01,
                 options: Options | None = None, rule: str = "largest", k_ratio: float = 0.1,
                 mu: float = 2.0, radii: Sequence[float] = RADII,
                 measures: Sequence[str] = ("x_c_max", "mean_force")
                 ) -> list[tuple[Row, GraspRange]]:
    if table not in ("table2", "table3", "table4"):
        raise ValueError(f"table must be table2, table3 or table4, got {table!r}")
    for m in measures:
        if m not in MEASURES:
            raise ValueError(f"measures must be drawn from {MEASURES}, got {m!r}")
    fingers, rs, keys = [], [], []
    for name in names:
        phi1, phi2 = CONFIGURATIONS[name]
        f = Finger(phi1, phi2, k_ratio, mu)
        for i, rn in enumerate(radii):
            fingers.append(f)
            rs.append(rn * f.x_box if table == "table2" else rn)
            keys.append((name, i, rn))
    ranges = batch_ranges(fingers, rs, dx=dx, normalise="x_box" if table == "table2" else "l",
                          options=options, rule=rule)
    published = tuple(radii) == RADII
    out = []
    for (name, i, rn), gr in zip(keys, ranges, strict=True):
        phi1, phi2 = CONFIGURATIONS[name]
        pub = PUBLISHED.get(table, {}).get(name.rstrip("*"))
        values = {"x_c_max": gr.x_c_max, "mean_force": gr.mean_force,
                  "mean_force_free": gr.mean_force_free}
        for measure in measures:
            j = 0 if measure == "x_c_max" else 1  # both force readings face the paper's force
            paper = pub[j][i] if pub is not None and published else None
            out.append((Row(table, name, phi1, round(phi2, 2), rn, measure, values[measure],
                            paper), gr))
    return out


def variant_study(options: Options | None = None, *, phi_grid: Sequence[float],
                  grid_r: float = 0.9, grid_k: float = 0.1,
                  configs: Sequence[str] = ("A", "B", "A*", "B*", "C", "D", "E", "F"),
                  radii: Sequence[float] = RADII, dx: float = 0.01) -> dict:
    """Everything chapter 12 compares for one reading of the model (one :class:`Options`).

    Two batches: (1) in link units, a ``(phi1, phi2)`` grid at ``k1/k2 = grid_k`` and
    ``r/l = grid_r`` (a coarse Fig. 5 panel) together with Table 4's configurations at
    ``radii``; (2) in width units, Table 2's configurations A, B, A*, B*.

    Returns
    -------
    dict
        ``'grid'`` (list of GraspRange over ``phi_grid x phi_grid``, ``phi1`` slowest),
        ``'table4'`` and ``'table2'`` (dicts ``(config, r) -> GraspRange``). A top-level
        function, so that it can be sent to a process pool.
    """
    grid = [Finger(float(a), float(b), grid_k) for a in phi_grid for b in phi_grid]
    keys = [(n, float(r)) for n in configs for r in radii]
    cells = grid + [Finger(*CONFIGURATIONS[n]) for n, _ in keys]
    out = batch_ranges(cells, [grid_r] * len(grid) + [r for _, r in keys], dx=dx,
                       options=options)
    keys2 = [(n, float(r)) for n in configs if n.rstrip("*") in ("A", "B") for r in radii]
    f2 = [Finger(*CONFIGURATIONS[n]) for n, _ in keys2]
    out2 = batch_ranges(f2, [r * f.x_box for (_, r), f in zip(keys2, f2, strict=True)], dx=dx,
                        normalise="x_box", options=options)
    return {"grid": out[:len(grid)], "table4": dict(zip(keys, out[len(grid):], strict=True)),
            "table2": dict(zip(keys2, out2, strict=True))}


# --------------------------------------------------------------------------- claims


@dataclass
class Claim:
    """One statement of the paper, checked.

    Attributes
    ----------
    source : str
        Where the paper makes it (``"§3.1.1"``, ``"Table 3"``, ``"Fig. 5"``).
    statement : str
        The statement, in our words.
    ours : str
        What our computation gives.
    paper : str
        What the paper prints or says (``"-"`` if nothing beyond the statement).
    status : str
        One of :data:`STATUSES`.
    where : str
        Where the book answers it: a figure label (``"fig-..."``), a section label, or
        ``"doc:<document>"``.
    """

    source: str
    statement: str
    ours: str
    paper: str
    status: str
    where: str = ""

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}")


def _verdict(holds_ours: bool, holds_paper: bool | None = None) -> str:
    """Verdict of a qualitative claim: on our data, and on the paper's own numbers if any."""
    if holds_paper is False:
        return "contradicted by the paper's table"
    return "reproduced" if holds_ours else "not reproduced"


def _yes(b: bool) -> str:
    return "holds" if b else "does not hold"


_STATUS_STYLE = {
    "reproduced": ("✓", "#1e7b34"),
    "differs": ("≈", "#9a6700"),
    "not reproduced": ("✗", "#b42318"),
    "contradicted by the paper's table": ("!", "#6941c6"),
    "no data": ("–", "#555555"),
    "drawn": ("○", "#555555"),
}


def _status_html(status: str, detail: str = "") -> str:
    mark, color = _STATUS_STYLE[status]
    text = _html.escape(status + (f" {detail}" if detail else ""))
    return f'<span style="color:{color};font-weight:600">{mark} {text}</span>'


def claims_table(claims: Sequence[Claim], caption: str | None = None, *,
                 source: bool = False) -> str:
    """The claims as an HTML table: claim, ours, paper, verdict (and the paper's section).

    Long texts wrap; the table never needs more than the width of the text column.

    Parameters
    ----------
    claims : sequence of Claim
        The checked statements.
    caption : str, optional
        Table caption.
    source : bool
        Add a first column with the paper's section.

    Returns
    -------
    str
        HTML.
    """
    head = (["paper"] if source else []) + ["claim", "ours", "paper says", "verdict"]
    rows = []
    for c in claims:
        cells = ([_html.escape(c.source)] if source else []) + [
            _html.escape(c.statement), _html.escape(c.ours), _html.escape(c.paper),
            _status_html(c.status)]
        rows.append(cells)
    return _wrapping_table(head, rows, caption, widths=([10] if source else [])
                           + [34, 24, 18, 14])


def status_counts(claims: Iterable[Claim]) -> dict[str, int]:
    """Number of claims per status (every status of :data:`STATUSES`, zeros included)."""
    counts = dict.fromkeys(STATUSES, 0)
    for c in claims:
        counts[c.status] += 1
    return counts


def _near(z: np.ndarray) -> np.ndarray:
    return z >= np.nanmax(z) - NEAR - _EPS


def length_study_claims(sweep: Sweep) -> list[Claim]:
    """The statements of §3.1.1 and §4.1 about the link-length study (Figs 5 and 6), checked.

    Parameters
    ----------
    sweep : Sweep
        The length sweep (:func:`study_sweep` ``('length')``).

    Returns
    -------
    list of Claim
        Grasp-range claims first, then the force claims.
    """
    X, F = sweep["x_c_max"], sweep["mean_force"]
    ks, rs = [float(v) for v in sweep.axes["k_ratio"]], [float(v) for v in sweep.axes["r"]]
    p1, p2 = sweep.axes["phi1"], sweep.axes["phi2"]
    P1, P2 = np.meshgrid(p1, p2, indexing="ij")
    fig5, fig6 = "fig-len-range", "fig-len-force"
    out = []

    best = np.nanmax(X, axis=(2, 3))                       # (k, r)
    spread = float((best.max(axis=0) - best.min(axis=0)).max())
    out.append(Claim(
        "§3.1.1", "Within a row of Fig. 5 (one object size) the stiffness ratio leaves the best "
        "grasp range unchanged.",
        f"best range varies with k1/k2 by at most {spread:.2f} l",
        "unchanged", "reproduced" if spread <= 2 * 0.01 + _EPS else "not reproduced", fig5))

    nn = np.array([[int(_near(X[j, q]).sum()) for j in range(len(ks))] for q in range(len(rs))])
    big = [q for q, r in enumerate(rs) if r >= 0.5]
    ok2 = all(nn[q, 0] >= nn[q, 1] >= nn[q, 2] for q in big)
    out.append(Claim(
        "§3.1.1", "For the medium and large objects a soft base joint (k1 < k2) widens the "
        "region of near-optimal rest angles.",
        "near-optimal cells for k1/k2 = 0.1, 1, 10: " + "; ".join(
            f"r = {rs[q]:g}: {', '.join(str(v) for v in nn[q])}" for q in big),
        "wider for k1 < k2", "reproduced" if ok2 else "not reproduced", fig5))

    cent = [float(P2[_near(X[0, q])].mean()) for q in range(len(rs))]
    ok3 = bool(np.all(np.diff(cent) > 0) and np.all(np.diff(nn[:, 0]) < 0))
    out.append(Claim(
        "§3.1.1", "As the object grows, the near-optimal region shrinks and moves towards "
        "larger φ2 (k1/k2 = 0.1).",
        "mean φ2 " + ", ".join(f"{c:.0f}°" for c in cent) + "; cells "
        + ", ".join(str(v) for v in nn[:, 0]) + " for r = " + ", ".join(f"{r:g}" for r in rs),
        "smaller, larger φ2", "reproduced" if ok3 else "not reproduced", fig5))

    q9 = rs.index(0.9) if 0.9 in rs else len(rs) - 1
    z9 = X[0, q9]
    top = float(np.nanmax(z9))
    n_low, n_top = int((z9 >= top - NEAR - _EPS).sum()), int((z9 >= top - _EPS).sum())
    out.append(Claim(
        "§3.1.1", "For r/l = 0.9 the contour just below the best value is only about 11% lower "
        "but encloses a much larger region.",
        f"best {top:.2f} l; {top - NEAR:.2f} l ({NEAR / top:.0%} lower) holds {n_low} cells, "
        f"the best {n_top}",
        "contour 0.40 l, 11% lower", "reproduced" if n_low >= 2 * n_top else "not reproduced",
        fig5))

    ia, ja = int(np.argmin(np.abs(p1 - 25))), int(np.argmin(np.abs(p2 - 45)))
    row = z9[:, ja]
    good = p1[row >= row[ia] - NEAR - _EPS]
    span = float(good.max() - good.min()) if good.size else 0.0
    out.append(Claim(
        "§4.1", "With k1/k2 = 0.1, φ1 can vary by about 30° around design A with little "
        "effect on the grasp range (r/l = 0.9).",
        f"φ1 = {good.min():g}-{good.max():g}° stays within 0.05 l of A: a span of {span:g}°",
        "about 30°", "reproduced" if span >= 25 - _EPS else "not reproduced", fig5))

    q5 = rs.index(0.5) if 0.5 in rs else 0
    a9, a5 = float(z9[ia, ja]), float(X[0, q5][ia, ja])
    b5 = float(np.nanmax(X[0, q5]))
    ok = a9 >= top - NEAR - _EPS and a5 < b5 - _EPS
    out.append(Claim(
        "§4.1", "Design A (25°, 45°) lies in the optimal region for r/l = 0.9 and slightly "
        "below the maximum for r/l = 0.5.",
        f"A: {a9:.2f} l against the best {top:.2f} (r = 0.9); {a5:.2f} against {b5:.2f} "
        "(r = 0.5)", "-", "reproduced" if ok else "not reproduced", fig5))

    logf = np.log10(np.clip(F, 1e-3, None))

    def dist(a, b):
        m = np.isfinite(a) & np.isfinite(b)
        return float(np.mean(np.abs(a[m] - b[m]))) if m.any() else math.nan

    col = np.nanmean([dist(logf[j, a], logf[j, b]) for j in range(len(ks))
                      for a in range(len(rs)) for b in range(a + 1, len(rs))])
    row_ = np.nanmean([dist(logf[a, q], logf[b, q]) for q in range(len(rs))
                       for a in range(len(ks)) for b in range(a + 1, len(ks))])
    out.append(Claim(
        "§3.1.1", "The force maps of Fig. 6 look more alike within a column (same k1/k2) than "
        "within a row (same object size).",
        f"mean |Δ log10 force| within columns {col:.2f}, within rows {row_:.2f}",
        "more alike within a column", "reproduced" if col < row_ else "not reproduced", fig6))

    meds = []
    for q in range(len(rs)):
        near = _near(X[0, q])
        meds.append((float(np.nanmedian(F[0, q][near])), float(np.nanmedian(F[0, q]))))
    ok = all(a <= b + _EPS for a, b in meds)
    out.append(Claim(
        "§3.1.1", "The configurations with the largest grasp range also have low mean forces "
        "(k1/k2 = 0.1).",
        "median force, near-optimal against all cells: "
        + "; ".join(f"{a:.2f} vs {b:.2f}" for a, b in meds), "-",
        "reproduced" if ok else "not reproduced", fig6))

    med_k = [float(np.nanmedian(F[j])) for j in range(len(ks))]
    ok = bool(np.all(np.diff(med_k) > 0))
    out.append(Claim(
        "§4.4", "The contact force grows with the stiffness ratio k1/k2, so the ratio should be "
        "kept low.",
        "median mean force for k1/k2 = " + ", ".join(f"{k:g}" for k in ks) + ": "
        + ", ".join(f"{m:.2f}" for m in med_k), "-",
        "reproduced" if ok else "not reproduced", fig6))
    return out


def width_study_claims(sweep: Sweep) -> list[Claim]:
    """The statements of §3.1.2 about the width study (Figs 7 and 8), checked.

    Parameters
    ----------
    sweep : Sweep
        The width sweep (:func:`study_sweep` ``('width')``).

    Returns
    -------
    list of Claim
    """
    X = sweep["x_c_max"]
    rs = [float(v) for v in sweep.axes["r"]]
    asp = sweep.axes["aspect"]
    fig7 = "fig-wid-range"
    best = np.nanmax(X, axis=(2, 3))
    drop = best[0] - best[-1]
    ok1 = bool(np.all(drop >= -_EPS) and drop[-1] >= drop[0])
    out = [Claim(
        "§3.1.2", "A larger stiffness ratio lowers the best grasp range, most for large "
        "objects.",
        "best range falls from k1/k2 = 0.1 to 10 by " + ", ".join(f"{d:.2f}" for d in drop)
        + " x_box for r = " + ", ".join(f"{r:g}" for r in rs),
        "lower, most for large objects", "reproduced" if ok1 else "not reproduced", fig7)]
    z9 = X[0, -1]
    low, high = asp < 1.0, asp >= 1.5
    m_low, m_high = float(np.nanmean(z9[:, low])), float(np.nanmean(z9[:, high]))
    out.append(Claim(
        "§3.1.2", "For r/x_box = 0.9 the range is attenuated at the bottom of the map (flat "
        "graspers with short links).",
        f"mean range {m_low:.2f} for y_box/x_box < 1 against {m_high:.2f} for ≥ 1.5", "-",
        "reproduced" if m_low < m_high else "not reproduced", fig7))
    return out


def _cells(rows: Sequence[Row]) -> dict[tuple[str, str, float], Row]:
    return {(r.config, r.measure, r.r): r for r in rows}


def _table_status(rows: Sequence[Row], measure: str, tol: float) -> tuple[str, str, str]:
    diffs = [r.difference for r in rows if r.measure == measure and r.paper is not None]
    na = [r for r in rows if r.measure == measure and r.paper is None and r.config[-1] != "*"
          and not math.isfinite(r.ours)]
    if not diffs:
        return "no data", "-", ""
    finite = [abs(d) for d in diffs if d is not None]
    worst = max(finite) if finite else math.nan
    within = sum(d <= tol + _EPS for d in finite)
    ours = f"{within} of {len(diffs)} cells within {tol:g}; largest |Δ| {worst:.2f}"
    if len(na):
        ours += f"; {len(na)} N/A"
    if within == len(diffs):
        return "reproduced", ours, f"{worst:.2f}"
    return "differs", ours, f"{worst:.2f}"


def table_claims(t2: Sequence[Row], t3: Sequence[Row]) -> list[Claim]:
    """Tables 2 and 3 against the paper, and the statements of §4.2 about them.

    Parameters
    ----------
    t2, t3 : sequence of Row
        Rows of Table 2 and Table 3 (:func:`table_rows_batch`) for at least A and B; rows of
        the implied geometries A*, B* are scored as separate lines.

    Returns
    -------
    list of Claim
    """
    out = []
    for name, rows, anchor in (("Table 3", t3, "sec-table3"), ("Table 2", t2, "sec-table2")):
        for geo, label in (("", "A, B as printed"), ("*", "A*, B* (implied geometry)")):
            sub = [r for r in rows if r.config in ("A" + geo, "B" + geo)]
            if not sub:
                continue
            for measure, tol, what in (("x_c_max", TOL_RANGE, "grasp ranges"),
                                       ("mean_force", TOL_FORCE, "mean forces")):
                status, ours, _ = _table_status(sub, measure, tol)
                out.append(Claim(name, f"{what.capitalize()} of {label}.", ours,
                                 "6 printed values", status, anchor))
    c2, c3 = _cells(t2), _cells(t3)

    def get(c, n, m, r, paper=False):
        row = c.get((n, m, r))
        if row is None:
            return math.nan
        return (math.nan if row.paper is None else row.paper) if paper else row.ours

    def claim_b_wider(paper):
        return all(get(c2, "B", "x_c_max", r, paper) > get(c2, "A", "x_c_max", r, paper)
                   for r in RADII)
    out.append(Claim(
        "§4.2", "At equal width (Table 2), B has the larger grasp range at every object size.",
        "B − A: " + ", ".join(f"{get(c2, 'B', 'x_c_max', r) - get(c2, 'A', 'x_c_max', r):+.2f}"
                              for r in RADII),
        "B − A: " + ", ".join(
            f"{get(c2, 'B', 'x_c_max', r, True) - get(c2, 'A', 'x_c_max', r, True):+.2f}"
            for r in RADII),
        _verdict(claim_b_wider(False), claim_b_wider(True)), "sec-table2"))
    a9 = get(c2, "A", "x_c_max", 0.9)
    a9f = get(c2, "A", "mean_force", 0.9)
    ok = a9 <= _EPS
    out.append(Claim(
        "§4.2", "At equal width, A cannot envelop the large object (r = 0.9 x_box) anywhere.",
        f"(x_c)max = {a9:.2f} x_box" + ("" if math.isfinite(a9f) else ", force N/A")
        + f"; A*: {get(c2, 'A*', 'x_c_max', 0.9):.2f}",
        "0.00, force N/A", _verdict(ok), "sec-table2"))

    def a_beats_b(paper):
        med = get(c3, "A", "x_c_max", 0.5, paper) > get(c3, "B", "x_c_max", 0.5, paper)
        large = get(c3, "A", "x_c_max", 0.9, paper) > get(c3, "B", "x_c_max", 0.9, paper)
        small = abs(get(c3, "A", "x_c_max", 0.1, paper)
                    - get(c3, "B", "x_c_max", 0.1, paper)) <= 0.02 + _EPS
        return med and large and small
    out.append(Claim(
        "§4.2", "At equal link length (Table 3), A has the larger range for the medium and "
        "large objects and about the same as B for the small one.",
        "A − B: " + ", ".join(f"{get(c3, 'A', 'x_c_max', r) - get(c3, 'B', 'x_c_max', r):+.2f}"
                              for r in RADII),
        "A − B: " + ", ".join(
            f"{get(c3, 'A', 'x_c_max', r, True) - get(c3, 'B', 'x_c_max', r, True):+.2f}"
            for r in RADII) + " (r = 0.1, 0.5, 0.9)",
        _verdict(a_beats_b(False), a_beats_b(True)), "sec-table3"))
    return out


def table4_claims(t4: Sequence[Row]) -> list[Claim]:
    """Table 4 (rows A-F) against the paper, and the statements of §4.3 about it.

    Parameters
    ----------
    t4 : sequence of Row
        Rows of Table 4 (:func:`table_rows_batch` ``('table4', ...)``) for A and C-F at least.

    Returns
    -------
    list of Claim
    """
    out = []
    anchor = "sec-table4"
    sub = [r for r in t4 if r.config in "CDEF"]
    for measure, tol, what in (("x_c_max", TOL_RANGE, "Grasp ranges"),
                               ("mean_force", TOL_FORCE, "Mean forces")):
        status, ours, _ = _table_status(sub, measure, tol)
        out.append(Claim("Table 4", f"{what} of C-F.", ours, "12 printed values", status,
                         anchor))
    rng = {(r.config, r.r): r for r in t4 if r.measure == "x_c_max"}

    def v(n, r, paper=False):
        row = rng[(n, r)]
        return row.paper if paper else row.ours

    for n in "DEF":
        def smaller(paper, n=n):
            return all(v(n, r, paper) < v("A", r, paper) for r in RADII)
        out.append(Claim(
            "§4.3", f"The intuitive configuration {n} has a substantially smaller grasp range "
            "than A.",
            f"{n} − A: " + ", ".join(f"{v(n, r) - v('A', r):+.2f}" for r in RADII),
            f"{n} − A: " + ", ".join(f"{v(n, r, True) - v('A', r, True):+.2f}" for r in RADII),
            _verdict(smaller(False), smaller(True)), anchor))

    def c_pattern(paper):
        return (all(v("C", r, paper) > v("A", r, paper) for r in (0.1, 0.5))
                and v("C", 0.9, paper) < v("A", 0.9, paper))
    out.append(Claim(
        "§4.3", "C has a slightly larger range than A for r/l = 0.1 and 0.5 and a slightly "
        "smaller one for r/l = 0.9.",
        "C − A: " + ", ".join(f"{v('C', r) - v('A', r):+.2f}" for r in RADII),
        "C − A: " + ", ".join(f"{v('C', r, True) - v('A', r, True):+.2f}" for r in RADII),
        _verdict(c_pattern(False), c_pattern(True)), anchor))
    return out


def falloff_claim(*, dx: float = 0.01, mus: Sequence[float] = (2.0, 0.5)) -> list[Claim]:
    """§3.2: the simulated grasp range falls off near (60°, 15°) because the tip sticks until
    the deflection limit, and a lower friction coefficient removes the fall-off.

    Checked for ``k1/k2 = 0.1`` and ``10`` with ``r/l = 0.5`` and ``0.9`` on the experiment's
    15° grid: the cell must lie below its best neighbour, its deflection-limit failures must
    end with the tip stuck, and a lower ``mu`` must enlarge its range in at least one case.

    Returns
    -------
    list of Claim
        Two claims (the mechanism, and the friction explanation).
    """
    lower, stuck_all, n_lim_all, gain = 0, 0, 0, []
    cases = [(k, r) for k in (0.1, 10.0) for r in (0.5, 0.9)]
    neigh = [(60.0 + a, 15.0 + b) for a in (-15, 0, 15) for b in (-15, 0, 15)
             if (a, b) != (0, 0)]
    for k, r in cases:
        fingers = [Finger(60.0, 15.0, k, m) for m in mus]
        fingers += [Finger(a, b, k, mus[0]) for a, b in neigh]
        grs = batch_ranges(fingers, [r] * len(fingers), dx=dx)
        here, lows, around = grs[0], grs[1:len(mus)], grs[len(mus):]
        lower += here.x_c_max < max(g.x_c_max for g in around) - _EPS
        gain.append(max(g.x_c_max for g in lows) - here.x_c_max)
        lim = here.x_c[here.outcome == "deflection_limit"]
        if lim.size:
            res = simulate_batch(60.0, 15.0, k, mus[0], r, lim, record=True)
            stuck_all += sum(h.case[-1] == "tip_stick" for h in res.history)
            n_lim_all += lim.size
    anchor = "sec-falloff"
    ok = lower >= 1 and n_lim_all > 0 and stuck_all > 0.5 * n_lim_all
    return [
        Claim("§3.2", "Near (60°, 15°) the simulated range falls off because the tip sticks "
              "until link 1 reaches the deflection limit.",
              f"below its best neighbour in {lower} of {len(cases)} panels; {stuck_all} of "
              f"{n_lim_all} limit failures end with the tip stuck", "-",
              "reproduced" if ok else "not reproduced", anchor),
        Claim("§3.2", "A lower friction coefficient lets the tip slip first and removes the "
              "fall-off (the paper's explanation of the experiment).",
              f"μ = {min(mus[1:]):g} instead of {mus[0]:g} changes (x_c)max by "
              + ", ".join(f"{g:+.2f}" for g in gain) + " l", "-",
              "reproduced" if max(gain) > _EPS else "not reproduced", anchor),
    ]


def friction_claim(phi: Sequence[float], *, mus: Sequence[float] = (0.1, 0.5, 2.0),
                   radii: Sequence[float] = (0.5, 0.9), dx: float = 0.01, tol: float = 0.02
                   ) -> Claim:
    """§3.1.2: friction between 0.1 and 2 leaves the best grasp range unchanged.

    Computes the ``(phi1, phi2)`` panel on the grid ``phi`` (k1/k2 = 0.1) for each friction
    coefficient and object size; the claim holds when the best value changes by at most
    ``tol`` across ``mus`` for every size.

    Returns
    -------
    Claim
    """
    cells = [(m, r, a, b) for m in mus for r in radii for a in phi for b in phi]
    grs = batch_ranges([Finger(a, b, 0.1, m) for m, r, a, b in cells],
                       [r for _, r, _, _ in cells], dx=dx)
    z = np.array([g.x_c_max for g in grs]).reshape(len(mus), len(radii), len(phi) ** 2)
    best = z.max(axis=2)
    spread = best.max(axis=0) - best.min(axis=0)
    return Claim(
        "§3.1.2", "Friction between μ = 0.1 and 2 does not change the best grasp range.",
        "best range varies by " + ", ".join(f"{s:.2f}" for s in spread) + " l for r = "
        + ", ".join(f"{r:g}" for r in radii) + f" ({len(phi)}×{len(phi)} grid)",
        "unchanged", "reproduced" if spread.max() <= tol + _EPS else "not reproduced",
        "sec-friction")


def reaction_claim(*, r: float = 0.5, dx: float = 0.01
                   ) -> tuple[Claim, dict[str, dict[str, float]]]:
    """§4.3: configuration C leaves the robot little travel before the fingers hit its face.

    For each of A-F (``k1/k2 = 0.1``, ``mu = 2``, object ``r``), the rest height ``y_box`` and
    the median travel from first contact to the deflection limit over the offsets that end
    there. The claim holds when C has the smallest of both.

    Returns
    -------
    (Claim, dict)
        The claim and, per configuration, ``y_box``, ``grasped`` (share of offsets),
        ``limit`` (share ending at the limit) and ``travel`` (median travel, NaN if none).
    """
    data = {}
    for n in "ABCDEF":
        f = Finger(*CONFIGURATIONS[n])
        xs = offsets(f.x_box, r, dx)
        res = simulate_batch(f.phi1, f.phi2, f.k_ratio, f.mu, r, xs)
        lim = res.outcome_names() == "deflection_limit"
        data[n] = {"y_box": f.y_box, "grasped": float(np.mean(res.success)),
                   "limit": float(np.mean(lim)),
                   "travel": float(np.median(res.y_end[lim])) if lim.any() else math.nan}
    travel = {n: d["travel"] for n, d in data.items() if math.isfinite(d["travel"])}
    ok = (min(data, key=lambda n: data[n]["y_box"]) == "C"
          and bool(travel) and min(travel, key=travel.get) == "C")
    claim = Claim(
        "§4.3", "C, lying almost flat, leaves the robot little travel before the fingers are "
        "pressed against its face.",
        f"C: y_box = {data['C']['y_box']:.2f} l, median travel to the limit "
        f"{data['C']['travel']:.2f} l; A: {data['A']['y_box']:.2f}, {data['A']['travel']:.2f}",
        "-", "reproduced" if ok else "not reproduced", "sec-reaction")
    return claim, data


# --------------------------------------------------------------------------- scorecard


@dataclass
class _Item:
    what: str
    paper: str
    where: str
    status: str
    detail: str = ""
    claims: list[Claim] = field(default_factory=list)


def _summarise(claims: Sequence[Claim]) -> tuple[str, str]:
    if not claims:
        return "no data", ""
    counts = status_counts(claims)
    n = len(claims)
    if counts["reproduced"] == n:
        return "reproduced", f"({n} of {n} checks)"
    if counts["no data"] == n:
        return "no data", ""
    parts = [f"{v} {k}" for k, v in counts.items() if v]
    status = "not reproduced" if counts["reproduced"] == 0 and counts["differs"] == 0 \
        else "differs"
    return status, f"({n} checks: {', '.join(parts)})"


def scorecard(*, fast: bool | None = None) -> tuple[list[_Item], list[Claim]]:
    """Every figure, table and claim of the paper, with the book's answer and a verdict.

    Computes Tables 2-4 (one batch each), reads the cached sweeps, and runs the checks of
    :func:`length_study_claims`, :func:`width_study_claims`, :func:`table_claims`,
    :func:`table4_claims`, :func:`falloff_claim`, :func:`friction_claim` and
    :func:`reaction_claim`. ``fast`` (default :func:`test_mode`) uses a coarse offset step
    and grid: the same code paths, other numbers.

    Returns
    -------
    (list, list of Claim)
        The items of the scorecard (figures and tables of the paper, in its order; each has
        ``what``, ``paper``, ``where``, ``status``, ``detail`` and its ``claims``) and every
        claim checked.
    """
    fast = test_mode() if fast is None else fast
    dx = 0.05 if fast else 0.01
    phi = (5.0, 45.0, 85.0) if fast else (5.0, 25.0, 45.0, 65.0, 85.0)
    length, width = study_sweep("length", fast=fast), study_sweep("width", fast=fast)
    len_claims = length_study_claims(length)
    wid_claims = width_study_claims(width)
    t3 = table_rows_batch("table3", ["A", "B", "A*", "B*"], dx=dx)
    t2 = table_rows_batch("table2", ["A", "B", "A*", "B*"], dx=dx)
    t4 = table_rows_batch("table4", list("ABCDEF"), dx=dx)
    tab = table_claims(t2, t3)
    tab4 = table4_claims(t4)
    fall = falloff_claim(dx=dx)
    fric = friction_claim(phi, dx=dx)
    react, _ = reaction_claim(dx=dx)
    fig5 = [c for c in len_claims if c.where.endswith("fig-len-range")]
    fig6 = [c for c in len_claims if c.where.endswith("fig-len-force")]
    items = [
        _Item("Fig. 1", "the grasper on a vehicle (sketch)", "fig-kin-finger", "drawn"),
        _Item("Fig. 2", "successful and failed grasps", "fig-sim-gallery", "drawn"),
        _Item("Fig. 3", "finger before and after contact", "fig-l2-traces", "drawn"),
        _Item("Table 1", "nomenclature", "doc:notation", "drawn"),
        _Item("Fig. 4", "the experimental grasper (photograph)", "sec-exp-prototype",
              "no data", "(no measurements available)"),
        _Item("Fig. 5", "grasp range, link-length study", "fig-len-range", *_summarise(fig5),
              claims=fig5),
        _Item("Fig. 6", "mean force, link-length study", "fig-len-force", *_summarise(fig6),
              claims=fig6),
        _Item("Fig. 7", "grasp range, width study", "fig-wid-range",
              *_summarise(wid_claims + [fric]), claims=wid_claims + [fric]),
        _Item("Fig. 8", "mean force, width study", "fig-wid-force", "no data",
              "(the paper states no property to check)"),
        _Item("Fig. 9", "grasp range, experiment and simulation", "fig-exp-range",
              *_summarise(fall), claims=fall),
        _Item("Fig. 10", "force, experiment and simulation", "fig-exp-force", "no data",
              "(measurements not available)"),
        _Item("Fig. 11", "design A", "fig-opt-a", "drawn"),
        _Item("Fig. 12", "design B", "fig-opt-b", "drawn"),
        _Item("Table 2", "A and B at equal width", "sec-table2",
              *_summarise(tab[4:8] + tab[8:10]), claims=tab[4:8] + tab[8:10]),
        _Item("Table 3", "A and B at equal link length", "sec-table3",
              *_summarise(tab[0:4] + tab[10:]), claims=tab[0:4] + tab[10:]),
        _Item("Fig. 13", "the intuitive configurations C-F", "fig-int-drawings", "drawn"),
        _Item("Table 4", "A-F at equal link length", "sec-table4",
              *_summarise(tab4 + [react]), claims=tab4 + [react]),
    ]
    claims = [c for it in items for c in it.claims]
    return items, claims


def _ref(where: str) -> str:
    if where.startswith("doc:"):
        return f"{{doc}}`{where[4:]}`"
    if where.startswith("fig-"):
        return f"{{numref}}`{where}`"
    return f"{{ref}}`{where}`"


def _md(text: str) -> str:
    """Text for a cell of a MyST pipe table (pipes escaped, markup characters neutralised)."""
    return (text.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*")
            .replace("_", "\\_").replace("`", "'").replace("$", "\\$"))


def _status_md(status: str, detail: str = "") -> str:
    mark, _ = _STATUS_STYLE[status]
    return f"{mark} **{_md(status)}**" + (f" {_md(detail)}" if detail else "")


def scorecard_markdown(items: Sequence[_Item]) -> str:
    """The scorecard as a MyST table: the paper's item, the book's answer (a cross-reference)
    and the status. Show it with ``IPython.display.Markdown`` in a cell whose metadata sets
    ``mystnb.markdown_format: myst``, so that the references resolve to the book's numbers.
    """
    lines = ["| paper | what | in this book | status |", "|---|---|---|---|"]
    for it in items:
        lines.append(f"| {_md(it.what)} | {_md(it.paper)} | {_ref(it.where)} | "
                     f"{_status_md(it.status, it.detail)} |")
    return "\n".join(lines)


def claims_markdown(claims: Sequence[Claim]) -> str:
    """The claims as a MyST table with cross-references (see :func:`scorecard_markdown`)."""
    lines = ["| paper | claim | ours | paper says | verdict | in this book |",
             "|---|---|---|---|---|---|"]
    for c in claims:
        lines.append(f"| {_md(c.source)} | {_md(c.statement)} | {_md(c.ours)} | "
                     f"{_md(c.paper)} | {_status_md(c.status)} | {_ref(c.where)} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- checks


@dataclass
class _Check:
    what: str
    value: float
    bound: float
    unit: str
    kind: str

    @property
    def ok(self) -> bool:
        if not math.isfinite(self.value):
            return False
        return self.value <= self.bound if self.kind == "max" else self.value >= self.bound


class Checks:
    """Numerical checks of a derivation against the solver, shown as a table and asserted.

    >>> chk = Checks("closed form against the solver")
    >>> chk.max("largest angle error", 1e-12, 1e-9, "deg")
    >>> chk.require().ok
    True

    In a notebook, the last expression ``chk.require()`` shows the table and raises
    :class:`AssertionError` if any check failed.
    """

    def __init__(self, title: str | None = None) -> None:
        self.title = title
        self.items: list[_Check] = []
        self.notes: list[tuple[str, str]] = []

    def max(self, what: str, value: float, bound: float, unit: str = "") -> None:
        """Require ``value <= bound`` (an error, a residual)."""
        self.items.append(_Check(what, float(value), float(bound), unit, "max"))

    def min(self, what: str, value: float, bound: float, unit: str = "") -> None:
        """Require ``value >= bound`` (a count, a share)."""
        self.items.append(_Check(what, float(value), float(bound), unit, "min"))

    def equal(self, what: str, value: object, expected: object) -> None:
        """Require ``value == expected`` (shown as text)."""
        ok = value == expected
        self.items.append(_Check(f"{what}: {value} (expected {expected})", 0.0 if ok else 1.0,
                                 0.0, "", "max"))

    def note(self, what: str, value: str) -> None:
        """A line of information without a requirement."""
        self.notes.append((what, value))

    @property
    def ok(self) -> bool:
        """True if every check passes."""
        return all(c.ok for c in self.items)

    def require(self) -> Checks:
        """Raise :class:`AssertionError` naming the failed checks; return ``self``."""
        bad = [c.what for c in self.items if not c.ok]
        if bad:
            raise AssertionError("failed checks: " + "; ".join(bad))
        return self

    def _repr_html_(self) -> str:
        rows = []
        for c in self.items:
            if c.kind == "max" and c.bound == 0.0 and c.unit == "":
                value, need = "", ""
            else:
                value = _num(c.value) + (f" {c.unit}" if c.unit else "")
                need = ("≤ " if c.kind == "max" else "≥ ") + _num(c.bound)
            verdict = ('<span style="color:#1e7b34;font-weight:600">✓ passes</span>' if c.ok
                       else '<span style="color:#b42318;font-weight:600">✗ fails</span>')
            rows.append([_html.escape(c.what), _html.escape(value), _html.escape(need),
                         verdict])
        for what, value in self.notes:
            rows.append([_html.escape(what), _html.escape(value), "", ""])
        return _wrapping_table(["check", "value", "required", ""], rows, self.title,
                               widths=[52, 20, 14, 14])


def _num(v: float) -> str:
    if v == 0 or (1e-3 <= abs(v) < 1e4):
        return f"{v:.4g}"
    return f"{v:.1e}"


# --------------------------------------------------------------------------- HTML tables

_TABLE_CSS = ("border-collapse:collapse;font-size:0.85em;margin:0.5em 0;max-width:100%;"
              "font-variant-numeric:tabular-nums")
_TD = "padding:2px 6px;border-bottom:1px solid #ddd"


def _wrapping_table(header: Sequence[str], rows: Sequence[Sequence[str]], caption: str | None,
                    widths: Sequence[int]) -> str:
    """A full-width table of pre-escaped cells whose text wraps (column widths in %)."""
    out = [f'<table style="{_TABLE_CSS};width:100%;table-layout:fixed">']
    if caption:
        out.append(f'<caption style="caption-side:top;text-align:left;font-weight:600">'
                   f"{_html.escape(caption)}</caption>")
    out.append("<colgroup>" + "".join(f'<col style="width:{w}%">' for w in widths)
               + "</colgroup>")
    out.append("<thead><tr>" + "".join(
        f'<th style="{_TD};text-align:left">{_html.escape(h)}</th>' for h in header)
        + "</tr></thead><tbody>")
    for row in rows:
        out.append("<tr>" + "".join(
            f'<td style="{_TD};text-align:left;vertical-align:top;overflow-wrap:anywhere">'
            f"{c}</td>" for c in row) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def html_table(header: Sequence[str], rows: Sequence[Sequence[object]],
               caption: str | None = None, header2: Sequence[tuple[str, int]] | None = None,
               wide_only: Sequence[int] = ()) -> str:
    """A plain HTML table. ``header2`` is an optional upper header row of ``(text, colspan)``.

    All cell text is HTML-escaped. Header cells wrap, so that a table of many narrow numeric
    columns fits the text column. The columns listed in ``wide_only`` (indices) carry the
    class ``gb-wide-only``, which the book's style sheet hides on a phone-width screen.

    Parameters
    ----------
    header : sequence of str
        Column headers.
    rows : sequence of sequences
        Cell values (converted with ``str``).
    caption : str, optional
        Table caption.
    header2 : sequence of (str, int), optional
        An upper header row of ``(text, colspan)``.
    wide_only : sequence of int
        Columns shown only on screens wider than a phone.

    Returns
    -------
    str
        HTML.
    """
    esc = _html.escape
    td = f"{_TD};text-align:right"
    th = f"{td};vertical-align:bottom;white-space:normal"
    hidden = set(wide_only)

    def cls(i):
        return ' class="gb-wide-only"' if i in hidden else ""

    out = [f'<table style="{_TABLE_CSS}">']
    if caption:
        out.append(f'<caption style="caption-side:top;text-align:left;font-weight:600">'
                   f"{esc(caption)}</caption>")
    out.append("<thead>")
    if header2:
        cells, col = [], 0
        for t, n in header2:
            if not t and hidden:  # blank spans split per column, so a hidden one can go
                cells += [f'<th{cls(col + j)} style="{th}"></th>' for j in range(n)]
            else:
                cells.append(f'<th colspan="{n}" style="{th};text-align:center">{esc(t)}</th>')
            col += n
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("<tr>" + "".join(f'<th{cls(i)} style="{th}">{esc(h)}</th>'
                                for i, h in enumerate(header)) + "</tr>")
    out.append("</thead><tbody>")
    for row in rows:
        out.append("<tr>" + "".join(f'<td{cls(i)} style="{td}">{esc(str(c))}</td>'
                                    for i, c in enumerate(row)) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _fmt(v: float | None, nan: str = "N/A") -> str:
    if v is None:
        return "-"
    return nan if not math.isfinite(v) else f"{v:.2f}"


def comparison_table(rows: Sequence[Row], *, measure: str = "x_c_max",
                     box: Mapping[str, tuple[float, float]] | None = None,
                     caption: str | None = None, printed_box: bool = False) -> str:
    """One measure of Tables 2-4 beside the paper: for each radius ``ours | paper | Δ``.

    Parameters
    ----------
    rows : sequence of Row
        From :func:`table_rows_batch` or :func:`grasplib.tables.table_rows` (one table).
    measure : {'x_c_max', 'mean_force', 'mean_force_free'}
        Which measure to show (one table per measure keeps the table narrow).
    box : mapping, optional
        Each configuration's bounding box in the table's unit (an extra column).
    caption : str, optional
        Table caption.
    printed_box : bool
        Also show the box printed in the paper's Table 4 (link units).

    Returns
    -------
    str
        HTML.
    """
    if measure not in MEASURES:
        raise ValueError(f"measure must be one of {MEASURES}, got {measure!r}")
    configs: dict[str, dict[float, Row]] = {}
    radii: list[float] = []
    for row in rows:
        if row.measure != measure:
            continue
        configs.setdefault(row.config, {})[row.r] = row
        if row.r not in radii:
            radii.append(row.r)
    header = ["config", "φ1, φ2 (deg)"] + (["box (ours)"] if box else []) \
        + (["box (paper)"] if printed_box else [])
    header2 = [("", len(header))]
    title = {"x_c_max": "(x_c)max", "mean_force": "mean force",
             "mean_force_free": "after breakaway"}[measure]
    for r in radii:
        header2.append((f"{title}, r = {r:g}", 3))
        header += ["ours", "paper", "Δ"]
    out = []
    for name, cells in configs.items():
        first = next(iter(cells.values()))
        line = [name, f"{first.phi1:g}, {first.phi2:.4g}"]
        if box:
            bx, by = box[name]
            line.append(f"{bx:.2f}, {by:.2f}")
        if printed_box:
            pb = PUBLISHED_GEOMETRY.get(name.rstrip("*"))
            line.append("-" if pb is None else f"{pb[0]:.2f}, {pb[1]:.2f}")
        for r in radii:
            c = cells[r]
            diff = c.difference
            line += [_fmt(c.ours), _fmt(c.paper) if c.paper is not None else "-",
                     "" if diff is None else f"{diff:+.2f}"]
        out.append(line)
    # the bounding boxes are context, not the comparison: left out on a phone
    boxes = list(range(2, 2 + bool(box) + bool(printed_box)))
    return html_table(header, out, caption, header2, wide_only=boxes)


# --------------------------------------------------------------------------- experiment

#: Columns of ``data/experiment_template.csv`` (one row per configuration and object).
EXPERIMENT_COLUMNS = (
    "phi1_deg",        # rest angle of link 1, degrees
    "phi2_deg",        # rest angle of link 2, degrees
    "k1_mNm_per_deg",  # base-joint spring, mN m / deg
    "k2_mNm_per_deg",  # middle-joint spring, mN m / deg
    "link_length_m",   # distance between joint axes, m (0.127 for the paper's prototype)
    "r_m",             # object radius, m
    "x_c_max_m",       # largest offset of the object centre that was grasped, m
    "mean_force_N",    # mean over the grasped offsets of the peak resultant force, N
    "trials",          # repetitions behind the numbers
    "notes",           # free text
)

#: The template file shipped with the book, ``data/experiment_template.csv`` (header only: no
#: measurements are available).
#:
#: :meta hide-value:
EXPERIMENT_TEMPLATE = next(
    (d / "experiment_template.csv" for d in (DATA_DIR, SHIPPED_DATA_DIR)
     if (d / "experiment_template.csv").is_file()), DATA_DIR / "experiment_template.csv")


@dataclass
class Experiment:
    """Measurements read by :func:`load_experiment`; array columns, one entry per row.

    Derived: ``k_ratio = k1 / k2``, ``r_over_l``, ``x_c_max_over_l`` and the normalised force
    ``force_norm = mean_force_N * l / k_T`` with ``k_T`` in N m / rad (NaN where missing).
    """

    phi1: np.ndarray
    phi2: np.ndarray
    k_ratio: np.ndarray
    r_over_l: np.ndarray
    x_c_max_over_l: np.ndarray
    force_norm: np.ndarray
    mean_force_N: np.ndarray
    notes: list[str]

    def __len__(self) -> int:
        return int(self.phi1.size)

    def select(self, k_ratio: float, r_over_l: float, rtol: float = 0.05) -> Experiment:
        """Rows whose stiffness ratio and object size match within ``rtol`` (relative)."""
        m = (np.isclose(self.k_ratio, k_ratio, rtol=rtol)
             & np.isclose(self.r_over_l, r_over_l, rtol=rtol))
        return Experiment(self.phi1[m], self.phi2[m], self.k_ratio[m], self.r_over_l[m],
                          self.x_c_max_over_l[m], self.force_norm[m], self.mean_force_N[m],
                          [n for n, keep in zip(self.notes, m, strict=True) if keep])


def _cell(text: str) -> float:
    text = (text or "").strip()
    return float(text) if text else math.nan


def load_experiment(path: str | os.PathLike | None = None) -> Experiment:
    """Read measurements in the format of ``data/experiment_template.csv``.

    Lines starting with ``#`` are comments. The header must hold every name of
    :data:`EXPERIMENT_COLUMNS` (extra columns are ignored); empty cells read as NaN. Springs
    are converted from mN m / deg to N m / rad. A file with only the header gives an empty
    :class:`Experiment`.

    Parameters
    ----------
    path : path-like, optional
        The file (default: :data:`EXPERIMENT_TEMPLATE`, the template shipped in ``data/``).

    Returns
    -------
    Experiment
    """
    path = Path(path) if path is not None else EXPERIMENT_TEMPLATE
    with path.open(encoding="utf-8", newline="") as fh:
        lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    reader = csv.DictReader(lines)
    missing = [c for c in EXPERIMENT_COLUMNS if c not in (reader.fieldnames or [])]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}; expected {list(EXPERIMENT_COLUMNS)}")
    rows = list(reader)
    col = {c: np.array([_cell(r[c]) for r in rows], dtype=float)
           for c in EXPERIMENT_COLUMNS if c != "notes"}
    to_si = 1e-3 * 180.0 / math.pi  # mN m / deg -> N m / rad
    k1, k2 = col["k1_mNm_per_deg"] * to_si, col["k2_mNm_per_deg"] * to_si
    length = col["link_length_m"]
    with np.errstate(invalid="ignore", divide="ignore"):
        k_t = series_stiffness(k1, k2)
        force_norm = col["mean_force_N"] * length / k_t
        ratio = k1 / k2
    return Experiment(col["phi1_deg"], col["phi2_deg"], ratio, col["r_m"] / length,
                      col["x_c_max_m"] / length, force_norm, col["mean_force_N"],
                      [r["notes"] or "" for r in rows])


# --------------------------------------------------------------------------- explorers


@dataclass(frozen=True)
class ExplorerCase:
    """One design of the grasp explorer: its grasp range and the grasp shown.

    ``shown`` is the grasp at ``x_show``: the largest successful offset, or the middle offset
    where none succeeds.
    """

    finger: Finger
    r: float
    grasp_range: GraspRange
    x_show: float
    shown: Grasp


def grasp_explorer_cases(phi1_values: Sequence[float], phi2_values: Sequence[float], r: float,
                         k_ratio: float = 0.1, mu: float = 2.0, *, dx: float = 0.02
                         ) -> dict[tuple[float, float], ExplorerCase]:
    """The designs of :func:`grasplib.plots.grasp_explorer_html`, keyed ``(phi1, phi2)``.

    Every grasp range (offsets in steps of ``dx`` l) is solved in one batch, then one grasp per
    design is simulated with its history (for the drawing).
    """
    keys = [(float(a), float(b)) for a in phi1_values for b in phi2_values]
    fingers = [Finger(a, b, k_ratio, mu) for a, b in keys]
    ranges = batch_ranges(fingers, [r] * len(fingers), dx=dx)
    out = {}
    for key, f, gr in zip(keys, fingers, ranges, strict=True):
        x_show = gr.x_c_max if np.any(gr.success) else float(gr.x_c[len(gr.x_c) // 2])
        out[key] = ExplorerCase(f, float(r), gr, float(x_show), simulate(f, r, x_show))
    return out
