"""Tests of the scalar reference implementation (grasplib.reference)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from grasplib.reference import (
    FIRST_CONTACTS,
    OUTCOMES,
    reference_grasp_range,
    reference_simulate,
)

MU = 2.0
K = 0.1


def _check_result(out: dict) -> None:
    """Invariants every result must satisfy (bad behaviour is never silent)."""
    assert out["outcome"] in OUTCOMES
    assert out["first_contact"] in FIRST_CONTACTS
    assert out["success"] == (out["outcome"] == "enveloping")
    assert math.isfinite(out["max_force"]) and out["max_force"] >= 0.0
    assert math.isfinite(out["theta1"]) and math.isfinite(out["theta2"])
    assert out["n_steps"] >= 0


def test_centred_object_is_grasped_on_link1() -> None:
    out = reference_simulate(25, 40, K, MU, 0.5, 0.0)
    _check_result(out)
    assert out["success"]
    assert out["first_contact"] == "link1"
    assert out["cases"] == ["L1"]
    assert out["max_force"] == 0.0


def test_far_object_first_touches_link1() -> None:
    # link 1 spans x in [0, cos 25 deg] = [0, 0.906]; a small object at x_c = 0.8 lands on it
    out = reference_simulate(25, 40, K, MU, 0.1, 0.8)
    _check_result(out)
    assert out["first_contact"] == "link1"
    assert out["success"]


def test_link2_contact_ends_in_two_point_contact() -> None:
    out = reference_simulate(25, 40, K, MU, 0.5, 0.6)
    _check_result(out)
    assert out["first_contact"] == "link2"
    assert out["cases"] == ["L2", "L2+L1"]
    assert out["success"]
    assert out["theta1"] < 0.0 and out["theta2"] < 0.0  # the finger opens
    assert out["max_force"] > 0.0


def test_tip_contact_sticks_then_slides() -> None:
    out = reference_simulate(40, 45, K, MU, 0.5, 0.6)
    _check_result(out)
    assert out["first_contact"] == "tip"
    # at the breakaway the released finger lifts off, its tip lands further round the object
    # and slides there (the engine: a sliding tip at alpha ~ 71.7 deg just after the breakaway)
    assert out["cases"][:3] == ["TS", "flight", "TK"]
    assert out["cases"][-1] == "L2+L1"
    assert out["success"]
    assert out["y_end"] == pytest.approx(1.349, abs=0.01)  # the engine: 1.349
    assert out["max_force"] > 1.0  # the large peak comes from the stuck phase


@pytest.mark.parametrize(
    ("phi1", "phi2", "r", "x_c", "y_end"),
    [
        (40, 45, 0.1, 0.8, 1.186),
        (45, 45, 0.1, 0.65, 1.078),
        (45, 45, 0.5, 0.45, 1.313),
        (60, 15, 0.5, 0.5, 1.325),
    ],
)
def test_release_at_breakaway_lands_on_link2(phi1, phi2, r, x_c, y_end) -> None:
    """The release of MODEL.md 5.4: the stuck tip breaks away, the finger springs back clear
    of the object and lands on link 2, which ends enveloping (both physics engines show it;
    ``y_end`` is the compiled engine's, which the fixed step dy = 0.002 meets to 0.01)."""
    out = reference_simulate(phi1, phi2, K, MU, r, x_c)
    _check_result(out)
    assert out["cases"] == ["TS", "flight", "L2", "L2+L1"]
    assert out["success"]
    assert out["y_end"] == pytest.approx(y_end, abs=0.01)


def test_failures_are_labelled() -> None:
    assert reference_simulate(25, 40, K, MU, 0.1, 1.0)["outcome"] == "deflection_limit"
    none = reference_simulate(25, 40, K, MU, 0.1, 2.0)
    assert none["outcome"] == "no_contact" and none["first_contact"] == "none"
    assert none["cases"] == [] and none["n_steps"] == 0
    outside = reference_simulate(40, 45, K, MU, 0.5, 1.0)  # tip touched from outside
    assert outside["outcome"] == "outside" and outside["first_contact"] == "tip"
    hook = reference_simulate(60, 60, K, MU, 0.5, 0.3)  # back of the elbow / outer face
    assert hook["outcome"] == "outside"


def test_non_convergence_is_reported_not_silent() -> None:
    # stiff base joint: the link-2 branch ends in a fold after about 0.26 l of travel
    out = reference_simulate(45, 0, 10.0, MU, 0.1, 0.86)
    _check_result(out)
    assert out["outcome"] == "solver_failure"
    assert not out["success"]


@pytest.mark.parametrize(
    "args",
    [
        (25, 40, 0.1, 0.9, 0.6),
        (25, 45, 0.1, 0.5, 0.8),
        (45, 0, 0.1, 0.5, 0.42),
        (20, 90, 0.1, 0.5, 0.29),
        (0, 0, 0.1, 0.5, 2.16),
    ],
)
def test_results_are_well_formed(args: tuple) -> None:
    p1, p2, k, r, x = args
    _check_result(reference_simulate(p1, p2, k, MU, r, x))


def test_outcome_stable_when_step_halved() -> None:
    for x in (0.3, 0.6, 0.75):
        a = reference_simulate(25, 45, K, MU, 0.5, x)
        b = reference_simulate(25, 45, K, MU, 0.5, x, dy=0.001)
        assert a["outcome"] == b["outcome"]
        assert a["max_force"] == pytest.approx(b["max_force"], rel=0.05, abs=1e-3)


def test_max_travel() -> None:
    out = reference_simulate(25, 40, K, MU, 0.5, 0.8, max_travel=0.1)
    assert out["outcome"] == "max_travel"
    assert out["y_end"] <= 0.1


def test_grasp_range_small_objects_b() -> None:
    g = reference_grasp_range(40, 45, K, MU, 0.1)
    x_box = math.cos(math.radians(40)) + math.cos(math.radians(85))
    assert g["x_c"][0] == 0.0 and g["x_c"][-1] <= x_box + 0.1 + 1e-12
    assert len(g["outcome"]) == len(g["x_c"]) == len(g["success"]) == len(g["max_force"])
    # paper Table 3: 0.79; the release reading (MODEL.md 5.4) gives 0.81, as the engine does
    assert g["x_c_max"] == pytest.approx(0.81)
    assert np.isfinite(g["mean_force"])


@pytest.mark.slow
@pytest.mark.parametrize(
    ("phi1", "phi2", "r", "expected"),
    [
        (25, 40, 0.1, 0.96),
        (25, 40, 0.5, 0.81),
        (25, 40, 0.9, 0.44),
        (25, 45, 0.1, 0.95),
        (25, 45, 0.5, 0.79),
        (25, 45, 0.9, 0.45),
        (40, 45, 0.5, 0.64),
        (40, 45, 0.9, 0.45),
    ],
)
def test_grasp_ranges_match_modelling_notes_and_the_engine(phi1, phi2, r, expected) -> None:
    """The reference's range is what MODEL.md section 10 records for the default reading,
    except B (40, 45) at r 0.5: 0.60 there, with the old snap; the release at the breakaway
    (MODEL.md 5.4) gives 0.64 (the paper's Table 3: 0.66). The engine
    (``grasplib.grasp_range``) finds the same range to one offset step (the reference's fixed
    travel step, dy = 0.002, can move the last success). One reference computation serves
    both checks: it is the slow part."""
    from grasplib import Finger, grasp_range

    g = reference_grasp_range(phi1, phi2, K, MU, r)
    assert g["x_c_max"] == pytest.approx(expected)
    ours = grasp_range(Finger(phi1, phi2, K, MU), r).x_c_max
    assert abs(ours - g["x_c_max"]) <= 0.01 + 1e-9, (ours, g["x_c_max"])
