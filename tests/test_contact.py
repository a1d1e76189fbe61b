"""The contact cases' primitives (grasplib.contact) against independent numerics."""

from __future__ import annotations

import numpy as np

import grasplib.contact as C


def test_event_clearance_helpers_agree_with_the_event_tests():
    """limit_margin < 0 exactly where at_limit holds; link1_margin < 0 exactly where
    link1_penetrates does (random poses and objects)."""
    rng = np.random.default_rng(2)
    n = 5000
    q1, q2 = rng.uniform(-0.5, 2.0, n), rng.uniform(-2.0, 3.0, n)
    for rule in ("face", "link1"):
        assert np.array_equal(C.limit_margin(q1, q2, rule) < 0.0, C.at_limit(q1, q2, 1.0, rule))
    cx, cy, r = rng.uniform(-1, 2, n), rng.uniform(-1, 2, n), rng.uniform(0.05, 1.0, n)
    assert np.array_equal(C.link1_margin(q1, cx, cy, r, 1.0) < 0.0,
                          C.link1_penetrates(q1, cx, cy, r, 1.0))
