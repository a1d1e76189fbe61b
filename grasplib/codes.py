"""Named integer codes shared by the engine, the reference implementation and the analysis.

Each enumeration's values are the codes stored in result arrays and caches; ``.label`` is the
lower-case name used in strings (``Outcome.LINK1_WRAP.label == "link1_wrap"``). The tuples of
labels (``OUTCOMES``, ``CASES``, ``EVENTS``, ``CONTACT_KINDS`` in the modules that use them)
are indexed by the same codes.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Outcome", "Case", "Event", "ContactKind", "Enclosure", "Link1Rule", "Breakaway",
           "Link1Force", "Lock", "labels"]


class _Coded(IntEnum):
    @property
    def label(self) -> str:
        """The code's name in strings and tables."""
        return self.name.lower()


class Outcome(_Coded):
    """Why a grasp ended."""

    RUNNING = 0
    ENVELOPING = 1         # two-point contact that encloses > 180 deg: success
    LINK1_WRAP = 2         # link-1 contact, actuating joint 2 encloses the object: success
    NOT_ENVELOPING = 3     # two-point contact that does not enclose the object
    LINK1_WRAP_FAILED = 4  # link-1 contact, actuating joint 2 does not enclose it
    DEFLECTION_LIMIT = 5   # the finger is pushed against the robot or the other finger
    NO_CONTACT = 6         # the object misses the finger
    OUTSIDE = 7            # the object meets the outer side of the finger
    SLID_OFF = 8           # the object slid off the tip
    ESCAPED = 9            # the contact separated and nothing else is met
    MAX_TRAVEL = 10        # no decision within Options.max_travel
    JAMMED = 11            # contact at the tip with no consistent state: the robot stalls
    FRICTION_LOCK = 12     # link-2 contact locked at joint 2: the force diverges, robot stalls
    SOLVER_FAILURE = 13    # an equilibrium could not be found (never a silent number)


class Case(_Coded):
    """The contact case the finger is in."""

    TIP_STICK = 0
    TIP_SLIDE = 1
    LINK2 = 2
    JOINT2 = 3
    LINK1 = 4


class Event(_Coded):
    """What ends a stretch of continuation (0: nothing). Lower codes win at coincident events."""

    NONE = 0
    SLIP = 1
    PULL = 2
    SEPARATE = 3
    LIMIT = 4
    TWO_POINT = 5
    TO_LINK2 = 6
    TO_JOINT2 = 7
    TO_TIP_SLIDE = 8
    SLID_OFF = 9
    TO_LINK1 = 10
    WRAP_OK = 11
    FOLD = 12
    LOCK = 13


class ContactKind(_Coded):
    """Where the object first touches the finger at rest."""

    NONE = 0
    LINK1 = 1
    TIP = 2
    LINK2 = 3
    JOINT2 = 4
    OUTSIDE = 5


class Enclosure(_Coded):
    """``Options.enclosure``: the second point of the enclosure test at two-point contact."""

    TIP = 0
    CONTACT = 1
    NONE = 2


class Link1Rule(_Coded):
    """``Options.link1``: the joint-2 actuation rule of a link-1 contact."""

    ACTUATE_ONCE = 0
    ALWAYS = 1
    CONTACT_POINT = 2
    REPEAT = 3


class Breakaway(_Coded):
    """``Options.breakaway``: what a stuck tip does when it breaks away."""

    SNAP = 0
    CONTINUE = 1


class Link1Force(_Coded):
    """``Options.link1_force``: the resultant reported for a link-1 contact."""

    KINETIC = 0
    NORMAL = 1


class Lock(_Coded):
    """``Options.lock``: a link-2 contact that runs into the friction lock."""

    STALL = 0
    SEPARATE = 1


def labels(codes: type[_Coded]) -> tuple[str, ...]:
    """The labels of an enumeration, indexed by code."""
    return tuple(c.label for c in codes)
