"""Tests of grasplib.studies: claim checks, verdicts, tables and the scorecard (no drawing)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from grasplib import studies
from grasplib.sweep import Sweep
from grasplib.tables import PUBLISHED, Row


def test_studies_does_not_import_matplotlib():
    code = "import sys, grasplib.studies; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_published_table4_is_complete():
    t4 = PUBLISHED["table4"]
    assert set(t4) == set("ABCDEF")
    assert t4["A"] == PUBLISHED["table3"]["A"] and t4["B"] == PUBLISHED["table3"]["B"]
    assert t4["C"][0] == (0.98, 0.86, 0.42) and t4["D"][1] == (0.00, 0.33, 1.56)


def test_claim_rejects_unknown_status():
    with pytest.raises(ValueError):
        studies.Claim("§1", "x", "y", "z", "maybe")


def test_verdict_logic():
    assert studies._verdict(True) == "reproduced"
    assert studies._verdict(False) == "not reproduced"
    assert studies._verdict(True, True) == "reproduced"
    assert studies._verdict(True, False) == "contradicted by the paper's table"


def _rows(table, values):
    """Rows for A, B, C-F with our ranges ``values[name]`` and the published ones."""
    rows = []
    for name, ours in values.items():
        pub = PUBLISHED[table][name]
        for i, r in enumerate((0.1, 0.5, 0.9)):
            rows.append(Row(table, name, 0.0, 0.0, r, "x_c_max", ours[i], pub[0][i]))
            rows.append(Row(table, name, 0.0, 0.0, r, "mean_force", pub[1][i] or 0.0,
                            pub[1][i]))
    return rows


def test_table4_claims_follow_the_numbers():
    exact = {n: PUBLISHED["table4"][n][0] for n in "ABCDEF"}
    claims = studies.table4_claims(_rows("table4", exact))
    by = {c.statement: c for c in claims}
    ranges = next(c for c in claims if c.statement.startswith("Grasp ranges"))
    assert ranges.status == "reproduced"
    # F is not below A for r = 0.1 in the paper's own table
    f = next(c for s, c in by.items() if "configuration F" in s)
    assert f.status == "contradicted by the paper's table"
    d = next(c for s, c in by.items() if "configuration D" in s)
    assert d.status == "reproduced"
    c = next(c for s, c in by.items() if s.startswith("C has"))
    assert c.status == "reproduced"
    # move C above A for the large object: the C statement fails, and the range block differs
    moved = dict(exact, C=(0.98, 0.86, 0.50))
    claims = studies.table4_claims(_rows("table4", moved))
    c = next(c for c in claims if c.statement.startswith("C has"))
    assert c.status == "not reproduced"
    ranges = next(c for c in claims if c.statement.startswith("Grasp ranges"))
    assert ranges.status == "differs" and "0.08" in ranges.ours


def test_table_claims_statuses():
    t3 = _rows("table3", {n: PUBLISHED["table3"][n][0] for n in "AB"})
    t2 = _rows("table2", {n: PUBLISHED["table2"][n][0] for n in "AB"})
    claims = studies.table_claims(t2, t3)
    statuses = {c.statement: c.status for c in claims}
    assert statuses["Grasp ranges of A, B as printed."] == "reproduced"
    wide = next(s for s in statuses if s.startswith("At equal width (Table 2)"))
    assert statuses[wide] == "reproduced"
    # the paper's Table 3 has B ahead of A for the large object: its text is contradicted
    long_ = next(s for s in statuses if s.startswith("At equal link length"))
    assert statuses[long_] == "contradicted by the paper's table"


def _toy_sweep(x_c_max, mean_force):
    ks, rs = np.array([0.1, 1.0, 10.0]), np.array([0.1, 0.5, 0.9])
    phi = np.arange(0.0, 91.0, 5.0)
    return Sweep(axes={"k_ratio": ks, "r": rs, "phi1": phi, "phi2": phi},
                 data={"x_c_max": x_c_max, "mean_force": mean_force}, meta={})


def test_length_claims_detect_a_change_with_stiffness():
    sweep = studies.study_sweep("length", fast=True)
    claims = studies.length_study_claims(sweep)
    assert len(claims) == 9 and all(c.status in studies.STATUSES for c in claims)
    first = claims[0]
    x = sweep["x_c_max"].copy()
    x[2] *= 0.5  # a stiff base joint halves every range: the best value now depends on k1/k2
    changed = studies.length_study_claims(_toy_sweep(x, sweep["mean_force"]))[0]
    assert first.status == "reproduced" and changed.status == "not reproduced"


def test_checks_table_and_require():
    chk = studies.Checks("t")
    chk.max("error", 1e-12, 1e-9, "deg")
    chk.min("count", 3, 1)
    chk.note("info", "x")
    html = chk._repr_html_()
    assert "passes" in html and "fails" not in html and "info" in html
    assert chk.require() is chk
    chk.max("bad", 1.0, 1e-9)
    with pytest.raises(AssertionError, match="bad"):
        chk.require()
    nan = studies.Checks()
    nan.max("nan", float("nan"), 1.0)
    assert not nan.ok


def test_markdown_tables_escape_and_reference():
    c = studies.Claim("§3", "a | b with x_c", "1", "2", "reproduced", "fig-len-range")
    md = studies.claims_markdown([c])
    assert "{numref}`fig-len-range`" in md and "a \\| b" in md and "x\\_c" in md
    c2 = studies.Claim("§3", "s", "1", "2", "no data", "sec-table2")
    assert "{ref}`sec-table2`" in studies.claims_markdown([c2])


def test_status_counts_cover_every_status():
    counts = studies.status_counts([studies.Claim("x", "s", "o", "p", "reproduced")])
    assert set(counts) == set(studies.STATUSES) and counts["reproduced"] == 1


def test_scorecard_fast_runs_and_links_everything():
    items, claims = studies.scorecard(fast=True)
    whats = [it.what for it in items]
    assert {"Fig. 5", "Fig. 9", "Table 2", "Table 3", "Table 4"} <= set(whats)
    assert all(it.status in studies.STATUSES for it in items)
    assert all(c.where for c in claims)
    assert len(claims) == sum(len(it.claims) for it in items)
    md = studies.scorecard_markdown(items)
    assert md.count("\n") == len(items) + 1


def test_table_rows_carry_both_force_readings():
    """measures=MEASURES adds the after-breakaway reading, compared with the same paper value;
    it never exceeds the whole-grasp mean (the stuck states are a subset left out)."""
    rows = studies.table_rows_batch("table3", ["B"], measures=studies.MEASURES)
    assert len(rows) == 3 * 3  # three measures at the three radii
    whole = {r.r: r for r in rows if r.measure == "mean_force"}
    free = {r.r: r for r in rows if r.measure == "mean_force_free"}
    for r, row in free.items():
        assert row.paper == whole[r].paper
        assert row.ours <= whole[r].ours + 1e-12
    assert free[0.9].ours < 0.5 * whole[0.9].ours  # B at r/l = 0.9: the stuck tip sets the peak
    with pytest.raises(ValueError, match="measures"):
        studies.table_rows_batch("table3", ["B"], measures=("force",))
