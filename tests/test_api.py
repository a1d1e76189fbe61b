"""Public API, input validation, the CLI, and agreement with the reference implementation."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from grasplib import Finger, Options, grasp_range, simulate, simulate_batch
from grasplib.__main__ import main
from grasplib.reference import reference_simulate


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"phi1": -1, "phi2": 45}, "phi1"),
        ({"phi1": 91, "phi2": 45}, "phi1"),
        ({"phi1": 25, "phi2": 90.5}, "phi2"),
        ({"phi1": math.nan, "phi2": 45}, "phi1"),
        ({"phi1": 25, "phi2": 45, "k_ratio": 0}, "k_ratio"),
        ({"phi1": 25, "phi2": 45, "k_ratio": -1}, "k_ratio"),
        ({"phi1": 25, "phi2": 45, "k_ratio": math.inf}, "k_ratio"),
        ({"phi1": 25, "phi2": 45, "mu": -0.1}, "mu"),
        ({"phi1": 25, "phi2": 45, "mu": math.nan}, "mu"),
        ({"phi1": 25, "phi2": 45, "length": 0}, "length"),
        ({"phi1": 25, "phi2": 45, "k1": -2}, "k1"),
    ],
)
def test_bad_finger_parameters(kwargs, name):
    with pytest.raises(ValueError, match=name) as err:
        Finger(**kwargs)
    assert "[" in str(err.value) or "(" in str(err.value)  # states the valid range


@pytest.mark.parametrize("r, x_c, name", [(-0.5, 0.1, "r"), (math.nan, 0.1, "r"),
                                          (0.0, 0.1, "r"), (0.5, math.nan, "x_c"),
                                          (0.5, -0.1, "x_c")])
def test_bad_object(r, x_c, name):
    with pytest.raises(ValueError, match=name):
        simulate(Finger(25, 45), r, x_c)


def test_bad_batch_and_options():
    with pytest.raises(ValueError, match="phi2"):
        simulate_batch(25, [45, 100], 0.1, 2.0, 0.5, 0.1)
    with pytest.raises(ValueError, match="r"):
        simulate_batch(25, 45, 0.1, 2.0, [0.5, np.nan], 0.1)
    with pytest.raises(ValueError, match="enclosure"):
        Options(enclosure="maybe")
    with pytest.raises(ValueError, match="dx"):
        grasp_range(Finger(25, 45), 0.5, dx=0)
    with pytest.raises(ValueError, match="aspect"):
        Finger.from_width(80, 0.5)


def test_finger_geometry():
    f = Finger(45, 45)
    assert f.x_box == pytest.approx(math.sqrt(0.5))
    assert f.y_box == pytest.approx(1 + math.sqrt(0.5))
    j2x, j2y, tx, ty = f.forward(0, 0)
    assert (tx, ty) == pytest.approx((f.x_box, f.y_box))
    th1, th2, ok = f.inverse_tip(tx, ty)
    assert ok and th1 == pytest.approx(0, abs=1e-9) and th2 == pytest.approx(0, abs=1e-9)
    # printed bounding boxes of Table 4 (D, F) follow from the rest angles
    assert (round(f.x_box, 2), round(f.y_box, 2)) == (0.71, 1.71)
    g = Finger.from_width(40, 1.875)
    assert g.phi2 == pytest.approx(43.86, abs=0.01)
    assert g.x_box == pytest.approx(1.0) and g.aspect == pytest.approx(1.875)


def test_public_api_shape():
    f = Finger(phi1=25, phi2=45, k_ratio=0.1, mu=2.0)
    g = simulate(f, r=0.5, x_c=0.3)
    assert isinstance(g.success, bool) and g.first_contact in ("tip", "link2", "link1")
    assert g.max_force >= 0 and len(g.history) >= 1
    gr = grasp_range(f, r=0.5)
    assert gr.x_c.shape == gr.success.shape == gr.max_force.shape
    assert 0 <= gr.x_c_max <= f.x_box + 0.5 and gr.mean_force > 0


def test_reference_and_fast_solver_agree():
    """Success and outcome of the fast engine against the plain fixed-step reference."""
    rng = np.random.default_rng(2005)
    n = 120
    p1 = rng.choice(np.arange(0, 91, 5), n)
    p2 = rng.choice(np.arange(0, 91, 5), n)
    k = rng.choice([0.1, 1.0, 10.0], n)
    r = rng.choice([0.1, 0.5, 0.9], n)
    xb = np.cos(np.radians(p1)) + np.cos(np.radians(p1 + p2))
    xc = np.round(rng.uniform(0, 1, n) * np.maximum(xb + r, 0.01), 2)
    fast = simulate_batch(p1, p2, k, 2.0, r, xc)
    names = fast.outcome_names()
    same_success = same_outcome = 0
    for i in range(n):
        ref = reference_simulate(p1[i], p2[i], k[i], 2.0, r[i], xc[i])
        same_success += bool(fast.success[i]) == ref["success"]
        ours = "enveloping" if names[i] == "link1_wrap" else names[i]
        same_outcome += ours == ref["outcome"]
    assert same_success / n >= 0.97
    assert same_outcome / n >= 0.95


def test_cli_help_and_grasp(capsys):
    out = subprocess.run([sys.executable, "-m", "grasplib", "--help"], capture_output=True,
                         text=True, check=True)
    assert "tables" in out.stdout
    assert main(["grasp", "25", "45", "0.5", "0.6"]) == 0
    assert "enveloping" in capsys.readouterr().out
    assert main(["grasp", "25", "120", "0.5", "0.6"]) == 2
