"""The named codes are the ones stored in results and caches, in every module that uses them."""

from __future__ import annotations

import numpy as np

from grasplib import (
    Case,
    ContactKind,
    Event,
    Finger,
    Outcome,
    contact,
    geometry,
    reference,
    simulate,
    simulate_batch,
)
from grasplib.simulate import OUTCOMES


def test_label_tuples_are_indexed_by_the_codes():
    assert OUTCOMES[Outcome.FRICTION_LOCK] == "friction_lock"
    assert contact.EVENTS[Event.TO_TIP_SLIDE] == "to_tip_slide"
    assert contact.CASES[Case.JOINT2] == "joint2"
    assert geometry.CONTACT_KINDS[ContactKind.TIP] == "tip"
    for codes, names in ((Outcome, OUTCOMES), (Event, contact.EVENTS),
                         (Case, contact.CASES), (ContactKind, geometry.CONTACT_KINDS)):
        assert [c.value for c in codes] == list(range(len(names)))
        assert [c.label for c in codes] == list(names)


def test_results_carry_the_codes():
    f = Finger(25, 45, 0.1)
    res = simulate_batch([25.0], [45.0], [0.1], 2.0, [0.5], [0.6])
    g = simulate(f, 0.5, 0.6)
    assert Outcome(int(res.outcome[0])).label == g.outcome == "enveloping"
    assert res.outcome_names()[0] == Outcome.ENVELOPING.label


def test_reference_reports_outcome_labels():
    assert set(reference.OUTCOMES) <= {o.label for o in Outcome}
    d = reference.reference_simulate(25, 45, 0.1, 2.0, 0.5, 0.6)
    assert d["outcome"] in reference.OUTCOMES
    assert np.isfinite(d["max_force"])
