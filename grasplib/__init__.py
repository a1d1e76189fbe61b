"""grasplib: quasi-static simulation of a compliant two-link gripper grasping a circle.

A reproduction, and extension, of Dollar & Howe (2005), *Towards grasping in unstructured
environments: grasper compliance and configuration optimization*.

>>> from grasplib import Finger, simulate, grasp_range
>>> f = Finger(phi1=25, phi2=45, k_ratio=0.1, mu=2.0)
>>> g = simulate(f, r=0.5, x_c=0.3)
"""

from ._version import __version__
from .codes import Case, ContactKind, Event, Outcome
from .geometry import Finger
from .simulate import (
    OUTCOMES,
    BatchResult,
    Grasp,
    History,
    Options,
    simulate,
    simulate_batch,
)
from .sweep import GraspRange, Sweep, grasp_range, load_sweep, sweep_length, sweep_width

__all__ = [
    "Finger",
    "Options",
    "simulate",
    "simulate_batch",
    "grasp_range",
    "Grasp",
    "GraspRange",
    "Sweep",
    "sweep_length",
    "sweep_width",
    "load_sweep",
    "History",
    "BatchResult",
    "OUTCOMES",
    "Outcome",
    "Case",
    "Event",
    "ContactKind",
    "__version__",
]
