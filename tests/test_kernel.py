"""The compiled circle kernel (grasplib/kernel.py) against the numpy engine and contact.py.

The kernel is a transcription of the circle's case solvers and of ``_Engine._iterate``. The
two paths agree to round-off, not bit for bit: numpy's vectorised transcendental functions
differ from the scalar libm in the last bit on some CPUs (AVX-512), and a last-bit
difference travels through Newton iterations and event location. ``tests/roundoff.py``
measures how far (one-ulp noise inside the numpy path) and holds the tolerances derived from
it; a grasp that round-off decides (knife-edge) is identified and bounded. Every test here
can still fail: a flipped comparison or sign in a case (far beyond round-off, on far more
grasps than knife-edge ones), a grasp that depends on its batch (exact: the same path), or a
kernel that is silently not used.
"""

from __future__ import annotations

import dataclasses
import importlib

import numpy as np
import pytest
import roundoff as R

from grasplib import contact as C
from grasplib import kernel as K
from grasplib import simulate_batch
from grasplib.codes import Case
from grasplib.shapes import Ellipse
from grasplib.simulate import Options

# ``grasplib.simulate`` as an attribute of the package is the function simulate()
SIM = importlib.import_module("grasplib.simulate")

MU = 2.0
FIELDS = R.INT_FIELDS + R.FLOAT_FIELDS
INPUTS = ("phi1", "phi2", "k_ratio", "r", "x_c")


def _sample(n, seed, x_max=1.9):
    """Seeded random grasps of the design space: (phi1, phi2, k_ratio, r, x_c)."""
    rng = np.random.default_rng(seed)
    phi1 = rng.uniform(0.0, 90.0, n)
    phi2 = rng.uniform(0.0, 90.0, n)
    phi2[rng.random(n) < 0.2] = 0.0
    k_ratio = rng.choice([0.1, 1.0, 10.0], n)
    r = rng.choice([0.1, 0.5, 0.9], n)
    x_c = rng.uniform(0.0, x_max, n)
    return phi1, phi2, k_ratio, r, x_c


def _run(monkeypatch, args, options=None, *, compiled):
    """simulate_batch on ``args`` with the kernel on or off."""
    phi1, phi2, k_ratio, r, x_c = args
    monkeypatch.setattr(SIM._Engine, "compiled", compiled)
    return simulate_batch(phi1, phi2, k_ratio, MU, r, x_c, options=options)


def _differ(a, b):
    """Boolean mask of the entries where two result arrays differ (NaN equals NaN)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype, (a.shape, a.dtype, b.shape, b.dtype)
    if a.dtype.kind == "f":
        return ~((a == b) | (np.isnan(a) & np.isnan(b)))
    return a != b


def _describe(got, want, args, i):
    inputs = ", ".join(f"{k}={float(np.asarray(v).ravel()[i])!r}"
                       for k, v in zip(INPUTS, args, strict=True))
    fields = ", ".join(f"{name} {getattr(got, name)[i]!r} vs {getattr(want, name)[i]!r}"
                       for name in FIELDS)
    return f"grasp {i} ({inputs}, mu={MU}): {fields}"


def _assert_equivalent(monkeypatch, got, want, args, options, what):
    """Two BatchResults agree within round-off (:data:`roundoff.TOL`); the grasps that do
    not are knife-edge (the numpy path moves them under one-ulp noise), at most
    :data:`roundoff.MAX_KNIFE_EDGE` of the sample (at least one grasp allowed)."""
    bad = R.compare(got, want)
    if bad.size == 0:
        return
    n = np.asarray(want.outcome).size

    def numpy_on(idx):
        sub = [np.asarray(a)[idx] for a in args]
        return _run(monkeypatch, sub, options, compiled=False)

    edge = R.knife_edge(got, want, bad, numpy_on)
    real = bad[~edge]
    assert real.size == 0, (
        f"{what}: {real.size} of {n} grasps differ beyond round-off and are not knife-edge; "
        + "; ".join(_describe(got, want, args, int(i)) for i in real[:3]))
    allowed = max(1, int(R.MAX_KNIFE_EDGE * n))
    assert bad.size <= allowed, (
        f"{what}: {bad.size} knife-edge grasps of {n} (at most {allowed}); "
        + "; ".join(_describe(got, want, args, int(i)) for i in bad[:3]))


# -- 0: the tolerance covers one-ulp noise ----------------------------------------------------

def test_tolerance_covers_one_ulp_noise(monkeypatch):
    """The numpy path against itself with 30 % of its transcendental results moved by one
    ulp (what another CPU's numpy does, at a high rate) passes the comparison the compiled
    path must pass: the tolerance is not tighter than round-off makes necessary."""
    args = _sample(1500, seed=20240601)
    plain = _run(monkeypatch, args, compiled=False)
    with R.ulp_noise(0.3, seed=0):
        noisy = _run(monkeypatch, args, compiled=False)
    moved = sum(int(_differ(getattr(noisy, f), getattr(plain, f)).sum()) for f in FIELDS)
    assert moved > 1000  # the noise really reaches the results
    _assert_equivalent(monkeypatch, noisy, plain, args, None, "numpy vs numpy + 1-ulp noise")


# -- 1, 2: compiled == numpy within round-off -------------------------------------------------

def test_compiled_equals_numpy_default_options(monkeypatch):
    """The compiled kernel gives the numpy engine's results within round-off (Options())."""
    args = _sample(1500, seed=20240601)
    fast = _run(monkeypatch, args, compiled=True)
    slow = _run(monkeypatch, args, compiled=False)
    _assert_equivalent(monkeypatch, fast, slow, args, None, "compiled vs numpy, Options()")
    # the sample must exercise the kernel, not only grasps that never touch the object
    assert np.isfinite(slow.max_force).sum() > 300
    assert len(np.unique(slow.outcome)) >= 6


OPTION_VARIANTS = {
    "eq5_printed": Options(eq5="printed"),
    "limit_link1": Options(limit="link1"),
    "static_friction": Options(static_friction=1.5),
    "breakaway_continue": Options(breakaway="continue"),
    "lock_separate": Options(lock="separate"),
    "enclosure_contact": Options(enclosure="contact"),
    "link1_repeat": Options(link1="repeat"),  # link 1 stepped by numpy between kernel calls
    "refined": Options(max_step=0.005, event_tol=2.5e-9, max_turn_deg=0.75),
}


@pytest.mark.parametrize("name", list(OPTION_VARIANTS))
def test_compiled_equals_numpy_options(monkeypatch, name):
    """The compiled kernel gives the numpy engine's results within round-off, per option."""
    opts = OPTION_VARIANTS[name]
    args = _sample(300, seed=1000 + list(OPTION_VARIANTS).index(name))
    fast = _run(monkeypatch, args, opts, compiled=True)
    slow = _run(monkeypatch, args, opts, compiled=False)
    _assert_equivalent(monkeypatch, fast, slow, args, opts, f"compiled vs numpy, {opts}")
    assert np.isfinite(slow.max_force).sum() > 50


# -- 3: a grasp does not depend on its batch ---------------------------------------------------

def _one(res, i):
    return {name: getattr(res, name)[i] for name in FIELDS}


def _assert_same_grasp(alone, together, label):
    for name in FIELDS:
        a, b = alone[name], together[name]
        assert not _differ(a, b), f"{label}: field {name!r} alone {a!r} != in the batch {b!r}"


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_batch_independence_regression(monkeypatch, compiled):
    """A grasp's result does not depend on its batch (known regression in branch_end:
    phi1=35, x_c=1.91 gave another max_force_free next to phi1=40 grasps)."""
    monkeypatch.setattr(SIM._Engine, "compiled", compiled)
    x_others = np.round(np.arange(201) * 0.01, 2)  # 0, 0.01, ..., 2.0
    phi1 = np.concatenate([[35.0], np.full(x_others.size, 40.0)])
    x_c = np.concatenate([[1.91], x_others])
    together = simulate_batch(phi1, 0.0, 10.0, MU, 0.5, x_c)
    alone = simulate_batch(35.0, 0.0, 10.0, MU, 0.5, 1.91)
    _assert_same_grasp(_one(alone, 0), _one(together, 0),
                       f"phi1=35, phi2=0, k_ratio=10, r=0.5, x_c=1.91 ({compiled=})")


def test_batch_independence_random():
    """Each grasp of a random mixed batch (compiled engine) equals the grasp run alone."""
    assert SIM._Engine.compiled
    args = _sample(40, seed=77, x_max=1.3)
    together = simulate_batch(*args[:3], MU, *args[3:])
    for i in range(40):
        alone = simulate_batch(*(a[i] for a in args[:3]), MU, *(a[i] for a in args[3:]))
        inputs = ", ".join(f"{k}={a[i]!r}" for k, a in zip(INPUTS, args, strict=True))
        _assert_same_grasp(_one(alone, 0), _one(together, i), f"grasp {i} ({inputs})")


# -- 4: each compiled case solver == contact.evaluate ----------------------------------------

PARAM_FIELDS = tuple(f.name for f in dataclasses.fields(C.Params) if f.name != "shape")
AUX_ROWS = ("u", "sigma", "psx", "psy", "ys", "alpha_s")  # the rows of _Engine.A
CASE_IDS = {int(Case.TIP_STICK): "tip_stick", int(Case.TIP_SLIDE): "tip_slide",
            int(Case.LINK2): "link2", int(Case.JOINT2): "joint2"}
PER_CASE = 600  # states compared per case (and option set)


@pytest.fixture(scope="module")
def engine_states():
    """States the numpy engine really evaluates (steps, bracket trials, events, branch
    ends), captured from its calls of contact.evaluate, per compiled case: a dict of the
    parameter table P (10 x m), travel y, the case data table A (6 x m) and q1, q2, fn."""
    calls = {c: [] for c in K.COMPILED_CASES}
    real = C.evaluate

    def spy(case, p, y, aux, opts):
        if int(case) in calls and p.circle:
            calls[int(case)].append((
                np.stack([np.asarray(getattr(p, f), dtype=float).copy()
                          for f in PARAM_FIELDS]),
                np.array(y, dtype=float),
                np.stack([np.array(aux[k], dtype=float) for k in AUX_ROWS]),
                np.array(aux["q1"], dtype=float), np.array(aux["q2"], dtype=float),
                np.array(aux["fn"], dtype=float)))
        return real(case, p, y, aux, opts)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(SIM._Engine, "compiled", False)
        mp.setattr(C, "evaluate", spy)
        args = _sample(300, seed=5, x_max=1.3)
        simulate_batch(*args[:3], MU, *args[3:])
        # straight fingers (phi2 = 0) reach joint 2 and the elbow branches of link 2 often
        rng = np.random.default_rng(6)
        simulate_batch(rng.uniform(5, 85, 120), 0.0, rng.choice([0.1, 1.0, 10.0], 120), MU,
                       rng.choice([0.1, 0.5, 0.9], 120), rng.uniform(0.0, 1.3, 120))
    out = {}
    for case, rows in calls.items():
        assert rows, f"the engine never evaluated case {CASE_IDS[case]}"
        P, y, A, q1, q2, fn = (np.concatenate(parts, axis=-1) for parts in zip(*rows,
                                                                               strict=True))
        out[case] = {"P": P, "y": y, "A": A, "q1": q1, "q2": q2, "fn": fn}
    return out


def _take(st, idx):
    return {k: (v[:, idx] if v.ndim == 2 else v[idx]) for k, v in st.items()}


def _join(*parts):
    return {k: np.concatenate([p[k] for p in parts], axis=-1) for k in parts[0]}


def _numpy_eval(case, st, opts):
    p = C.Params(*st["P"])
    aux = dict(zip(AUX_ROWS, st["A"], strict=True))
    aux.update(q1=st["q1"], q2=st["q2"], fn=st["fn"])
    return C.evaluate(case, p, st["y"], aux, opts)


def _states(case, engine_states, seed):
    """A few hundred states of ``case``: engine states stratified by (event, ok, branch
    sign) as contact.py evaluates them, plus the same states at a perturbed travel (other
    events, Newton from farther away) and, but for the stuck tip, with the branch (elbow of
    link 2 and joint 2, slip direction of the sliding tip) flipped."""
    rng = np.random.default_rng(seed)
    st = engine_states[case]
    ev = _numpy_eval(case, st, Options())
    key = ev.event.astype(np.int64) * 10 + ev.ok * 3 + np.sign(st["A"][1]).astype(np.int64)
    picked = []
    for k in np.unique(key):
        members = np.nonzero(key == k)[0]
        picked.append(rng.permutation(members)[:40])
    picked = np.concatenate(picked)
    rest = np.setdiff1d(np.arange(st["y"].size), picked)
    n_fill = max(0, PER_CASE // 2 - picked.size)
    base = _take(st, np.concatenate([picked, rng.permutation(rest)[:n_fill]]))
    m = base["y"].size
    moved = _take(base, rng.permutation(m)[:PER_CASE // 4])
    moved["y"] = moved["y"] + rng.uniform(-0.02, 0.08, moved["y"].size)
    parts = [base, moved]
    if case != int(Case.TIP_STICK):
        flipped = _take(base, rng.permutation(m)[:PER_CASE // 4])
        flipped["A"] = flipped["A"].copy()
        sig = flipped["A"][1]
        flipped["A"][1] = np.where(sig == 0.0, rng.choice([-1.0, 1.0], sig.size), -sig)
        if case == int(Case.LINK2):  # the s form starts from s (the q1 form's u is q1)
            zero = sig == 0.0
            flipped["A"][0] = np.where(zero, rng.uniform(-0.01, 0.06, sig.size),
                                       flipped["A"][0])
        parts.append(flipped)
    return _join(*parts)


KERNEL_OPTIONS = {
    "default": Options(),
    "eq5_printed": Options(eq5="printed"),
    "limit_link1": Options(limit="link1"),
    "static_friction": Options(static_friction=1.5),
}


#: (atol, rtol) of the case solvers' float fields (lengths in l, angles in rad, forces in
#: k2 / l, the margin dimensionless): 100 times the largest spread that one-ulp noise at 30 %
#: caused in contact.evaluate on these states (default options, four seeds; abs / relative
#: where |value| > 1e-3: angles 2.2e-13 / 1.5e-12, points 1.6e-13 / 6.1e-13, forces 1.0e-11 /
#: 2.2e-11, margin 6.4e-14 / 9.8e-12), rounded up to a power of ten; the branch exactly
EVAL_TOL = {"u": (1e-10, 1e-9), "q1": (1e-10, 1e-9), "q2": (1e-10, 1e-9),
            "alpha": (1e-10, 1e-9), "px": (1e-10, 1e-10), "py": (1e-10, 1e-10),
            "fN": (1e-9, 1e-8), "fT": (1e-9, 1e-8), "fR": (1e-9, 1e-8),
            "branch": (0.0, 0.0), "margin": (1e-11, 1e-9)}
#: largest share of the (synthetic, event-stratified) states that round-off may decide
MAX_UNSTABLE_STATES = 0.01


def _kernel_eval(case, st, opts):
    """kernel._evaluate on every state of ``st``: a dict of arrays named as Eval's fields."""
    P, A = np.ascontiguousarray(st["P"]), np.ascontiguousarray(st["A"])
    mu_static, derived, face = opts.static_friction, opts.eq5 == "derived", opts.limit == "face"
    rows = [K._evaluate(case, P, i, st["y"][i], A, st["q1"][i], st["q2"][i], st["fn"][i],
                        mu_static, derived, face) for i in range(st["y"].size)]
    assert all(len(row) == len(K.EVAL_FIELDS) for row in rows)
    cols = np.array(rows, dtype=float).T
    return dict(zip(K.EVAL_FIELDS, cols, strict=True))


def _eval_dict(ev):
    return {name: np.asarray(getattr(ev, name), dtype=float) for name in K.EVAL_FIELDS}


def _eval_mismatch(got, want):
    """Mask of the states where two case solutions differ beyond round-off: ``ok``,
    ``event`` unequal, or (where both are ok) a float field outside :data:`EVAL_TOL`."""
    bad = (got["ok"] != want["ok"]) | (got["event"] != want["event"])
    both_ok = (got["ok"] != 0) & (want["ok"] != 0) & ~bad
    for name, (atol, rtol) in EVAL_TOL.items():
        a, b = got[name], want[name]
        with np.errstate(invalid="ignore"):
            near = (np.abs(a - b) <= atol + rtol * np.abs(b)) | (a == b)
        bad |= both_ok & ~(near | (np.isnan(a) & np.isnan(b)))
    return bad


def _unstable(case, st, opts, want, seeds=(11, 12, 13, 14)):
    """States round-off decides: on an event threshold (margin within round-off of zero),
    or moved beyond round-off by one-ulp noise (30 %) in contact.evaluate itself."""
    moved = np.abs(want["margin"]) <= EVAL_TOL["margin"][0]
    for seed in seeds:
        with R.ulp_noise(0.3, seed):
            moved |= _eval_mismatch(_eval_dict(_numpy_eval(case, st, opts)), want)
    return moved


def _describe_state(st, i):
    state = ", ".join(f"{f}={st['P'][k, i]!r}" for k, f in enumerate(PARAM_FIELDS))
    aux = ", ".join(f"{f}={st['A'][k, i]!r}" for k, f in enumerate(AUX_ROWS))
    return (f"y={st['y'][i]!r}, {state}, {aux}, q1={st['q1'][i]!r}, q2={st['q2'][i]!r}, "
            f"fn={st['fn'][i]!r}")


def _assert_same_solutions(got, want, st, unstable, label):
    """Two case solutions agree within round-off but on states round-off decides, which are
    at most :data:`MAX_UNSTABLE_STATES` of the sample."""
    bad = _eval_mismatch(got, want)
    real = np.nonzero(bad & ~unstable)[0]
    if real.size:
        i = int(real[0])
        fields = ", ".join(f"{n} {got[n][i]!r} vs {want[n][i]!r}" for n in K.EVAL_FIELDS)
        raise AssertionError(f"{label}: {real.size} of {st['y'].size} states differ beyond "
                             f"round-off; first: {fields} at {_describe_state(st, i)}")
    n_unstable = int((bad & unstable).sum())
    assert n_unstable <= MAX_UNSTABLE_STATES * st["y"].size, (label, n_unstable)


@pytest.mark.parametrize("case", list(CASE_IDS), ids=list(CASE_IDS.values()))
def test_case_tolerance_covers_one_ulp_noise(engine_states, case):
    """contact.evaluate against itself under one-ulp noise (30 %, a seed the stability check
    does not use) passes the comparison the kernel's case solvers must pass."""
    st = _states(case, engine_states, seed=case)
    plain = _eval_dict(_numpy_eval(case, st, Options()))
    with R.ulp_noise(0.3, seed=0):
        noisy = _eval_dict(_numpy_eval(case, st, Options()))
    assert (noisy["fR"] != plain["fR"]).sum() > 100  # the noise reaches the solutions
    unstable = _unstable(case, st, Options(), plain)
    _assert_same_solutions(noisy, plain, st, unstable, f"case {CASE_IDS[case]}, noise")


@pytest.mark.parametrize("opt_name", list(KERNEL_OPTIONS))
@pytest.mark.parametrize("case", list(CASE_IDS), ids=list(CASE_IDS.values()))
def test_kernel_case_equals_contact_evaluate(engine_states, case, opt_name):
    """kernel._evaluate equals contact.evaluate on every Eval field within round-off; this
    fails when someone edits a case in contact.py but not its transcription in kernel.py."""
    opts = KERNEL_OPTIONS[opt_name]
    st = _states(case, engine_states, seed=case)
    assert st["y"].size >= 300, st["y"].size
    want = _eval_dict(_numpy_eval(case, st, opts))
    got = _kernel_eval(case, st, opts)
    bad = _eval_mismatch(got, want)
    unstable = _unstable(case, st, opts, want) if bad.any() else bad
    _assert_same_solutions(got, want, st, unstable, f"case {CASE_IDS[case]}, {opt_name}")
    # coverage: the states must trigger events, not only plain steps
    events, oks = set(want["event"].astype(int)), set(want["ok"].astype(bool))
    assert len(events - {0}) >= 2, (CASE_IDS[case], events)
    assert 0 in events
    if case == int(Case.LINK2):
        assert set(np.sign(st["A"][1])) == {-1.0, 0.0, 1.0}
        assert oks == {True, False}


# -- 5: the kernel is really used ------------------------------------------------------------

@pytest.fixture
def advance_calls(monkeypatch):
    """Counts the engine's calls of grasplib.kernel.advance."""
    calls = []
    real = K.advance

    def counting(*args):
        calls.append(args[0].size)
        return real(*args)

    monkeypatch.setattr(K, "advance", counting)
    return calls


def test_kernel_used_for_circles(advance_calls):
    """A circle batch is stepped by the compiled kernel (kernel.advance is called)."""
    res = simulate_batch([25.0, 40.0, 45.0], [45.0, 45.0, 0.0], 0.1, MU, 0.5, [0.6, 0.6, 0.42])
    assert len(advance_calls) > 0 and sum(advance_calls) >= 3
    assert np.isfinite(res.max_force).all()


def test_kernel_not_used_when_recording(advance_calls):
    """With record=True (histories) the kernel is not used: histories are logged in numpy."""
    res = simulate_batch([25.0, 40.0], 45.0, 0.1, MU, 0.5, 0.6, record=True)
    assert advance_calls == []
    assert len(res.history[0]) > 0


def test_kernel_not_used_for_other_shapes(advance_calls):
    """A non-circle object (an ellipse) is not stepped by the circle kernel."""
    res = simulate_batch([25.0, 40.0], 45.0, 0.1, MU, Ellipse(0.5, 0.3), 0.6)
    assert advance_calls == []
    assert np.isfinite(res.max_force).any()
