"""The physics engines' second opinion (grasplib/engines.py) against grasplib, on a few grasps.

Each example was picked with grasplib first so that its case is unambiguous over the compared
travel: a link-1 contact (with ``Options(link1='repeat')``: by default grasplib decides a
link-1 contact at its onset), a link-2 contact and a stuck tip. "The engine keeps the
contact" is checked before the angles are compared: it reads the same case there, and a stuck
tip has moved less than 0.003 l on the object by half grasplib's stuck travel.
Skipped without the ``physics`` extra (the package-only test run installs no extras).
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("pymunk")

from grasplib import (  # noqa: E402
    Finger,
    Options,
    simulate,
    studies,  # noqa: E402
)
from grasplib import contact as C  # noqa: E402
from grasplib import engines as E  # noqa: E402
from grasplib import second_opinion as so  # noqa: E402

ENGINES = E.ENGINES
ANGLE_TOL = 0.5    # degrees
KEEP_TOL = 0.003   # l: a stuck tip that moved less on the object is kept stuck

LINK1 = (Finger(5, 20, 0.1), 0.9, 0.7, Options(link1="repeat"))  # link 1 until the limit
LINK2 = (Finger(25, 45, 0.1), 0.5, 0.6, Options())               # design A: link 2, enveloping
STUCK = (Finger(40, 45, 0.1), 0.9, 0.5, Options())               # design B: stuck to the limit


def _at(h, y):
    """Index of the row of a trace nearest to travel ``y``."""
    return int(np.argmin(np.abs(h.y - y)))


def _grasplib_angles(g, y):
    h = g.history
    return np.interp(y, h.y, h.theta1), np.interp(y, h.y, h.theta2)


@pytest.fixture(scope="module")
def runs():
    """Each engine on each example (the stuck tip only to just past half its stuck travel)."""
    out = {}
    for name, (f, r, xc, opts) in {"link1": LINK1, "link2": LINK2, "stuck": STUCK}.items():
        g = simulate(f, r, xc, opts)
        for eng in ENGINES:
            s = E.DEFAULTS[eng]
            if name == "stuck":
                s = replace(s, max_travel=0.5 * g.y_end + 0.01)
            out[name, eng] = g, E.run(eng, f, r, xc, settings=s, options=opts)
    return out


def test_examples_are_unambiguous(runs):
    """grasplib keeps one case over each example's compared travel."""
    expect = {"link1": ("link1", "deflection_limit"), "link2": ("link2", "enveloping"),
              "stuck": ("tip_stick", "deflection_limit")}
    for name, (case, outcome) in expect.items():
        g, _ = runs[name, ENGINES[0]]
        assert g.outcome == outcome
        h = g.history
        assert set(h.case[h.y < g.y_end]) == {case}
        assert g.y_end > 0.06


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name", ["link1", "link2"])
def test_link_contact_equilibrium(runs, engine, name):
    """Link-1 and link-2 contacts: the engine keeps the case and grasplib's joint angles over
    the middle of the contact (away from its ends, 0.01 l)."""
    g, e = runs[name, engine]
    h = e.history
    sel = (h.y > 0.01) & (h.y < g.y_end - 0.01)
    assert sel.sum() > 20
    cases = set(h.case[sel])
    assert cases <= {name, "none"}, cases       # MuJoCo's contacts hop: a row may miss it
    assert np.mean(h.case[sel] == name) > 0.9
    t1, t2 = _grasplib_angles(g, h.y[sel])
    assert np.max(np.abs(h.theta1[sel] - t1)) < ANGLE_TOL
    assert np.max(np.abs(h.theta2[sel] - t2)) < ANGLE_TOL


@pytest.mark.parametrize("engine", ENGINES)
def test_stuck_tip_equilibrium(runs, engine):
    """Design B, r 0.9, x_c 0.5 (the stuck state needs |f_T|/f_N = 1.2-1.8 < mu = 2): both
    engines keep the tip stuck, with grasplib's angles and forces, in torque balance."""
    g, e = runs["stuck", engine]
    h = e.history
    y_half = 0.5 * g.y_end
    i = _at(h, y_half)
    assert abs(h.y[i] - y_half) < 0.002
    moved = np.hypot(*(e.tip_world[i] - e.tip_world[0]))
    assert moved < KEEP_TOL, f"{engine}: the tip moved {moved:.4f} l on the object"
    assert h.case[i] == "tip_stick"
    t1, t2 = _grasplib_angles(g, h.y[i])
    assert abs(h.theta1[i] - t1) < ANGLE_TOL and abs(h.theta2[i] - t2) < ANGLE_TOL
    # the forces (f l / k_T) too, within 2 %
    gh = g.history
    for field in ("f_N", "f_T"):
        ref = np.interp(h.y[i], gh.y, getattr(gh, field))
        assert abs(getattr(h, field)[i] - ref) < 0.02 * abs(ref), field
    # the engine's forces balance its own spring torques (checks how its forces are read)
    f = e.finger
    q1 = np.radians(f.phi1 + h.theta1[i])
    q2 = q1 + np.radians(f.phi2 + h.theta2[i])
    kt = f.k_ratio / (1 + f.k_ratio)
    px, py = h.contact[i]
    res = C.torque_residuals(q1, q2, px, py, np.radians(h.alpha[i]), h.f_N[i] * kt,
                             h.f_T[i] * kt, True, f.k_ratio, 1.0, np.radians(f.phi1),
                             np.radians(f.phi2))
    # within 0.5 % of the contact force's moment arm scale (joint 1's spring torque is a small
    # difference of large terms: 0.1 % of the force is 2 % of it)
    scale = h.f_R[i] * kt * np.hypot(px, py)
    assert max(abs(rv) for rv in res) < 0.005 * scale


@pytest.mark.parametrize("engine", ENGINES)
def test_enveloping_outcome(runs, engine):
    """Design A, r 0.5, x_c 0.6: the same outcome by grasplib's rules, at the same travel."""
    g, e = runs["link2", engine]
    assert e.outcome == g.outcome == "enveloping" and e.success
    assert e.first_contact == g.first_contact == "link2"
    assert e.history.case[-1] == "two_point" and e.history.event[-1] == "two_point"
    assert abs(e.y_end - g.y_end) < 0.005
    assert e.max_force == pytest.approx(g.max_force, rel=0.1)


@pytest.mark.parametrize("engine", ENGINES)
def test_no_engine_run_without_contact(engine):
    """No contact and a first contact on the outside come from grasplib's first contact."""
    e = E.run(engine, Finger(25, 45, 0.1), 0.5, 3.0)
    assert e.outcome == "no_contact" and len(e.history) == 0 and not e.success


def test_read_case_rule():
    """The case-reading rule at its knife edges (0.005 l from joint 2 and the tip)."""
    k, st = 0.005, 0.05
    rc = E.read_case
    assert rc((False, False), (0.5, 0.5), 0.0, k, st) == "none"
    assert rc((True, False), (0.994, 0.0), 0.0, k, st) == "link1"
    assert rc((True, False), (0.996, 0.0), 0.0, k, st) == "joint2"
    assert rc((False, True), (1.0, 0.004), 0.0, k, st) == "joint2"
    assert rc((False, True), (1.0, 0.006), 0.0, k, st) == "link2"
    assert rc((False, True), (1.0, 0.994), 0.0, k, st) == "link2"
    assert rc((False, True), (1.0, 0.996), 0.01, k, st) == "tip_stick"
    assert rc((False, True), (1.0, 1.0), 0.2, k, st) == "tip_slide"
    assert rc((True, True), (1.0, 0.0), 0.0, k, st) == "joint2"     # the rounded corner
    assert rc((True, True), (0.5, 0.7), 0.0, k, st) == "two_point"
    assert rc((True, True), (0.99, 0.0), 0.0, k, st) == "link1"     # link 2 only at its end
    assert rc((True, True), (1.0, 0.7), 0.0, k, st) == "link2"      # link 1 only at its end
    assert rc((True, True), (1.0, 0.999), 0.0, k, st) == "tip_stick"


def test_settings_checked():
    with pytest.raises(ValueError):
        E.Settings(speed=0.0)
    with pytest.raises(ValueError):
        E.Settings(speed=10.0, dt=1e-3, record_dy=0.002)
    with pytest.raises(ValueError):
        E.run("bullet", Finger(25, 45), 0.5, 0.6)


def test_versions_and_core_imports():
    """Both engines are installed here; importing grasplib loads neither them nor engines.py."""
    v = E.versions()
    assert set(v) == set(ENGINES) and "absent" not in v.values()
    code = ("import sys, grasplib; import grasplib.sweep, grasplib.tables; "
            "print(sorted(m for m in ('grasplib.engines', 'mujoco', 'pymunk') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_designed_set_and_cli(tmp_path):
    """The set's definition, and ``python -m grasplib engines`` on its first grasps: one file
    with each engine's and grasplib's fields and the provenance, current when loaded."""
    from grasplib.__main__ import main

    grasps = E.designed_set()
    base = E.designed_set(optima=False)
    assert len(base) == 831 and grasps[:831] == base
    assert {g[0] for g in base} == set("ABCDEF")
    # the Fig. 5 panel optima: one cell per (k1/k2, r) panel, its best cell of the sweep
    optima = E.panel_optima()
    assert sorted((o[3], o[4]) for o in optima) == [
        (k, r) for k in (0.1, 1.0, 10.0) for r in (0.1, 0.5, 0.9)]
    sweep = studies.study_sweep("length")
    for _, p1, p2, k, r in optima:
        panel = sweep.panel(k, r)["x_c_max"]
        assert panel[list(sweep.axes["phi1"]).index(p1),
                     list(sweep.axes["phi2"]).index(p2)] == np.nanmax(panel)
    assert {g[0] for g in grasps[831:]} == {o[0] for o in optima}
    assert {(g[3], g[4]) for g in grasps if g[0] == "A"} == {
        (k, r) for k in (0.1, 1.0, 10.0) for r in (0.1, 0.5, 0.9)}
    out = tmp_path / "set.npz"
    assert main(["engines", "--limit", "2", "--jobs", "1", "--out", str(out),
                 "--no-progress"]) == 0
    arrays, meta = E.load_set(out)
    assert meta["stale"] == [] and meta["n_grasps"] == 2
    assert set(meta["versions"]) == set(ENGINES)
    for name in ("grasplib", *ENGINES):
        for fld in E.SET_FIELDS:
            assert arrays[f"{name}_{fld}"].shape == (2,)
    np.testing.assert_array_equal(arrays["x_c"], [0.0, 0.05])
    for name in ENGINES:  # design A, r 0.1 at x_c 0 and 0.05: link-1 contacts, wrapped
        np.testing.assert_array_equal(arrays[f"{name}_outcome"], arrays["grasplib_outcome"])
    assert not (tmp_path / "set.partial.jsonl").exists()


def test_convergence_variants():
    """Each variant changes one setting of the defaults (halved or doubled)."""
    for eng in ENGINES:
        d = E.DEFAULTS[eng]
        assert E.variant(eng, "default") == d
        assert E.variant(eng, "slower base").speed == d.speed / 2
        assert E.variant(eng, "smaller step").dt == d.dt / 2
        assert E.variant(eng, "less damping").damping_ratio == d.damping_ratio / 2
        assert E.variant(eng, "more iterations").iterations == 2 * d.iterations
    assert E.variant("mujoco", "stiffer contact").solref == E.MUJOCO.solref / 2
    assert E.variant("pymunk", "stiffer contact").slop == E.PYMUNK.slop / 2
    with pytest.raises(ValueError):
        E.variant("pymunk", "faster")
    sub = E.convergence_subset()
    assert 25 <= len(sub) <= 40 and len({g[0] for g in sub}) >= 5


@pytest.mark.parametrize("engine", ENGINES)
def test_a_first_contact_on_link1_is_decided_by_the_wrap_test_even_when_flat(engine):
    """A finger lying on the robot's face at rest (phi1 = 0, a Fig. 5 panel optimum at
    k1/k2 = 10, r = 0.5) touched first on link 1: grasplib decides the wrap at once; the
    engine's reading must not call the untouched finger 'pushed flat'."""
    f = Finger(0.0, 25.0, 10.0)
    g = simulate(f, 0.5, 0.3)
    assert g.first_contact == "link1" and g.outcome == "link1_wrap"
    e = E.run(engine, f, 0.5, 0.3)
    assert (e.first_contact, e.outcome) == ("link1", "link1_wrap")


# -- every entry checks its input (engines.run, Settings, the caches' readers) ---------------

@pytest.mark.parametrize(("r", "x_c", "error", "match"), [
    (1e9, 0.5, ValueError, r"r \(object radius, l\) must be a finite number in \(0, 1000\]"),
    (math.inf, 0.5, ValueError, "r "), ("0.5", 0.5, TypeError, "r "), (0.5, -0.1, ValueError,
                                                                       "x_c"),
    (0.5, math.nan, ValueError, "x_c"), (0.0005, 0.5, ValueError, "links' radius"),
])
def test_run_checks_its_input(r, x_c, error, match):
    with pytest.raises(error, match=match):
        E.run("mujoco", Finger(25, 45, 0.1), r, x_c)


def test_run_checks_its_arguments_types():
    with pytest.raises(ValueError, match="engine"):
        E.run("bullet", Finger(25, 45, 0.1), 0.5, 0.5)
    with pytest.raises(TypeError, match="finger"):
        E.run("pymunk", (25, 45, 0.1), 0.5, 0.5)
    with pytest.raises(TypeError, match="settings"):
        E.run("pymunk", Finger(25, 45, 0.1), 0.5, 0.5, settings={"dt": 1e-3})


@pytest.mark.parametrize(("changes", "error", "match"), [
    ({"iterations": 0}, ValueError, "iterations"), ({"iterations": 1.5}, TypeError, "iterations"),
    ({"noslip": -1}, ValueError, "noslip"), ({"dt": "1e-3"}, TypeError, "dt"),
    ({"speed": math.inf}, ValueError, "speed"), ({"ramp": -1.0}, ValueError, "ramp"),
    ({"base": "free"}, ValueError, "base"), ({"speed": 10.0}, ValueError, "record_dy"),
])
def test_settings_check_every_field(changes, error, match):
    with pytest.raises(error, match=match):
        E.Settings(**changes)


@pytest.mark.parametrize("damage", ["truncated", "garbage", "pickled", "no meta"])
def test_an_unreadable_cache_names_the_file_and_the_fix(damage, tmp_path):
    path = tmp_path / "engines_set.npz"
    good = tmp_path / "good.npz"
    np.savez(good, x=np.arange(3), meta=np.array('{"a": 1}'))
    if damage == "truncated":
        path.write_bytes(good.read_bytes()[:50])
    elif damage == "garbage":
        path.write_bytes(b"not a zip file at all" * 10)
    elif damage == "pickled":
        np.savez(path, x=np.array([{"a": 1}], dtype=object), meta=np.array("{}"))
    else:
        np.savez(path, x=np.arange(3))
    for load, fix in ((E.load_set, "python -m grasplib engines"),
                      (so.load_convergence, "python -m grasplib engines --convergence")):
        with pytest.raises(ValueError, match=f"{path.name}.*{fix}"):
            load(path)
