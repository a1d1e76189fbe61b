"""What the cached numbers depend on, as results: the solver's fingerprint.

A cache (the sweeps, the engines set) is stale when a result it holds would change, not when
the text of a source file changes. The fingerprint is the result of a fixed set of probes run
through the same code as the caches: single grasps chosen to pass every contact case, the
release after a breakaway, every event that ends a grasp, the non-circular shapes and every
modelling option (:data:`PROBES`, :func:`probe_grasps`); the sweeps add two small sweeps
through their own pipeline, chunks, grasp ranges and mean forces
(:func:`grasplib.sweep.cache_fingerprint`). Each cache stores the fingerprint it was made
with; :func:`differences` compares it with a fresh one, integers (outcomes, first contacts,
counts of successes) exactly and floats within :data:`RTOL`.

The tolerance. The engine's results differ between processors in their last bits (numpy picks
CPU-specific kernels, and compiled and plain-Python code round differently): a few ulps at the
start, which the continuation does not amplify beyond its own tolerances, because every state
is a root converged to 1e-12 and every event is located to ``event_tol`` = 1e-8 l (peak
forces, interpolated between states, move with them). ``RTOL`` = 1e-6 is a hundred times
that. A change of the physics moves the probes far more, and so does any change that moves
a cached result; a numerical setting moves them only where the results are not converged
(events located 10,000 times more coarsely do; a ``max_step`` four times longer does not,
as ``benchmarks/validate_sweeps.py`` finds for the whole sweeps). ``tests/test_fingerprint.py``
plants such edits.

What it cannot see: a change that alters only grasps none of the probes makes (a rule reached
by no probe). The probes are chosen to reach every branch of the event handlers that a sweep
reaches; ``tests/test_fingerprint.py`` plants edits of both kinds and says which it catches.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import lru_cache

__all__ = ["RTOL", "ATOL", "PROBES", "probe_grasps", "differences", "json_float"]

#: Relative and absolute tolerance on the fingerprint's floats (see the module docstring).
RTOL, ATOL = 1e-6, 1e-9

#: The probe grasps: (phi1, phi2, k1/k2, mu, object, x_c, options) with the object a radius or
#: ``(kind, a, b, n)`` of :mod:`grasplib.shapes` and the options as ``Options`` keywords.
PROBES = (
    # every contact case and outcome (tests/test_simulate.py's set)
    (25, 45, 0.1, 2.0, 0.5, 0.60, {}), (25, 45, 0.1, 2.0, 0.5, 0.90, {}),
    (40, 45, 0.1, 2.0, 0.5, 0.60, {}), (40, 45, 0.1, 2.0, 0.9, 0.80, {}),
    (45, 0, 0.1, 2.0, 0.5, 0.42, {}), (20, 90, 0.1, 2.0, 0.5, 0.29, {}),
    (25, 45, 10.0, 2.0, 0.1, 0.90, {}), (60, 15, 1.0, 2.0, 0.9, 0.50, {}),
    (10, 80, 0.1, 2.0, 0.9, 0.30, {}), (5, 0, 0.1, 2.0, 0.5, 0.70, {}),
    # the release: onto link 2, a sliding tip, the tip stuck again, no contact, slid off
    (40, 45, 0.1, 2.0, 0.1, 0.80, {}), (60, 15, 0.1, 2.0, 0.5, 0.50, {}),
    (30.98, 53.13, 2.3301, 2.0, 0.384, 0.623, {}), (22.17, 62.07, 0.1086, 2.0, 0.792, 0.681, {}),
    (63.87, 30.65, 0.3642, 2.0, 0.27, 0.15, {}), (88.1, 0.73, 4.4411, 2.0, 0.802, 0.052, {}),
    # straight fingers bent backwards: snap-through, onset, friction lock, jammed
    (65, 0, 0.1, 2.0, 0.5, 0.55, {}), (45, 0, 10.0, 2.0, 0.9, 1.13, {}),
    (45, 0, 0.1, 2.0, 0.1, 0.86, {}), (45, 0, 0.1, 2.0, 0.9, 0.15, {}),
    # the friction lock, a jammed finger, a link-1 wrap that fails
    (60, 0, 0.1, 2.0, 0.9, 0.62, {}), (60, 0, 1.0, 2.0, 0.9, 0.88, {}),
    (5, 10, 1.0, 2.0, 0.9, 0.71, {}),
    # misses, outside, a link-1 wrap, other friction
    (25, 40, 0.1, 2.0, 0.1, 2.0, {}), (40, 45, 0.1, 2.0, 0.5, 1.0, {}),
    (25, 45, 1.0, 0.5, 0.5, 0.3, {}), (45, 45, 0.1, 0.3, 0.5, 0.45, {}),
    # shapes
    (25, 45, 0.1, 2.0, ("ellipse", 0.6, 0.3, 2.0), 0.3, {}),
    (40, 45, 0.1, 2.0, ("ellipse", 0.3, 0.5, 2.0), 0.6, {}),
    (25, 45, 0.1, 2.0, ("superellipse", 0.4, 0.4, 4.0), 0.5, {}),
    # every option that is not the default
    (25, 45, 0.1, 2.0, 0.5, 0.60, {"enclosure": "contact"}),
    (25, 45, 0.1, 2.0, 0.9, 0.45, {"enclosure": "none"}),
    (5, 0, 0.1, 2.0, 0.5, 0.70, {"link1": "always"}),
    (5, 0, 0.1, 2.0, 0.5, 0.70, {"link1": "contact_point"}),
    (45, 0, 0.1, 2.0, 0.5, 0.42, {"link1": "repeat"}),
    (40, 45, 0.1, 2.0, 0.1, 0.80, {"breakaway": "continue"}),
    (40, 45, 0.1, 2.0, 0.5, 0.60, {"eq5": "printed"}),
    (5, 0, 0.1, 2.0, 0.5, 0.70, {"link1_force": "normal"}),
    (25, 45, 0.1, 2.0, 0.5, 0.90, {"limit": "link1"}),
    (45, 0, 0.1, 2.0, 0.1, 0.86, {"lock": "separate"}),
    (40, 45, 0.1, 2.0, 0.9, 0.80, {"static_friction": 2.0}),
)

def _shape(obj):
    from .shapes import Ellipse, Superellipse

    if not isinstance(obj, tuple):
        return obj
    kind, a, b, n = obj
    return Ellipse(a, b) if kind == "ellipse" else Superellipse(a, b, n)


def _grasps() -> dict[str, list]:
    from .geometry import Finger
    from .simulate import Options, simulate

    out: dict[str, list] = {k: [] for k in ("outcome", "first_contact", "y_end", "max_force",
                                            "max_force_free")}
    for phi1, phi2, k, mu, obj, x_c, opts in PROBES:
        g = simulate(Finger(phi1, phi2, k, mu), _shape(obj), x_c, Options(**opts))
        out["outcome"].append(g.outcome)
        out["first_contact"].append(g.first_contact)
        for name in ("y_end", "max_force", "max_force_free"):
            out[name].append(json_float(getattr(g, name)))
    return out


def json_float(v) -> float | None:
    """A float for JSON, NaN as None (so that equal fingerprints compare equal with ``==``)."""
    v = float(v)
    return None if math.isnan(v) else v


@lru_cache(maxsize=1)
def _cached() -> dict:
    return _grasps()


def probe_grasps() -> dict:
    """The probe grasps' results (JSON-ready: outcome and first-contact labels, travel to the
    decision and peak forces, NaN as None), computed once a process."""
    import copy

    return copy.deepcopy(_cached())


def _close(a, b) -> bool:
    if isinstance(a, str) or isinstance(b, str) or a is None or b is None:
        return a == b
    a, b = float(a), float(b)
    return abs(a - b) <= ATOL + RTOL * max(abs(a), abs(b))


def differences(stored: Mapping | None, fresh: Mapping, prefix: str = "") -> list[str]:
    """The entries in which a stored fingerprint differs from a fresh one (``grasps.y_end[3]``,
    ...): strings and integer-valued entries exactly, floats within :data:`RTOL`."""
    if not isinstance(stored, Mapping):
        return [prefix.rstrip(".") or "fingerprint"]
    out = []
    for key in sorted(set(stored) | set(fresh)):
        a, b = stored.get(key), fresh.get(key)
        name = f"{prefix}{key}"
        if isinstance(b, Mapping):
            out += differences(a, b, name + ".")
        elif not isinstance(a, list) or len(a) != len(b):
            out.append(name)
        else:
            out += [f"{name}[{i}]" for i, (u, v) in enumerate(zip(a, b, strict=True))
                    if not _close(u, v)]
    return out
