"""A second opinion: one finger of a :class:`grasplib.Finger` in two physics engines.

The same grasp as :func:`grasplib.simulate`, computed by rigid-body dynamics that no one here
wrote: **pymunk** (Chipmunk2D: a sequential-impulse solver whose Coulomb friction keeps a
contact stuck) and **MuJoCo** (a convex, soft contact model). Needs the ``physics`` extra
(``pip install -e ".[physics]"``: ``mujoco`` and ``pymunk``); each engine is imported inside
the function that builds its model, so importing this module needs neither, and grasplib's
core modules never import it.

The model (both engines). One finger, links of length ``l = 1`` (lengths in ``l``), joint
springs ``k1 = k_ratio`` and ``k2 = 1`` about the rest angles ``phi1, phi2``, light joint
damping (``Settings.damping_ratio`` of critical, for each joint with the rest finger's
inertia), light links (``Settings.link_mass``), no gravity. The object is a fixed circle of
radius ``r`` (circles only, for now) whose centre is at ``(x_c, Y0)``: ``Y0`` is grasplib's
first-contact height (:func:`grasplib.geometry.first_contact`), so the finger starts at rest
exactly tangent to it. Links are segments (pymunk) or capsules (MuJoCo) of radius
``Settings.link_radius``, and the engine's object has radius ``r - link_radius``, so that the
links' centre lines meet the circle of radius ``r`` of the paper's model. The robot base moves
along ``+y`` at ``Settings.speed`` (reached smoothly over ``Settings.ramp`` seconds: a step
change of speed kicks the light finger off the object); its velocity is part of the engine's
state (pymunk: a kinematic body; MuJoCo: a slide joint with a huge armature whose velocity is
set before every step, not a mocap body, whose motion the contact solver does not see as a
velocity: with a mocap base a stuck tip reads as slipping). The travel ``y`` is the base's
displacement since first contact, as in :class:`grasplib.History`.

Reading the engine (every ``Settings.record_dy`` of travel, one row of the trace). The
contact forces on each link are averaged over the interval (impulses over time: MuJoCo's
sliding contacts hop, touching in only some of the steps); the contact point is, on each
touching link, the point of its axis nearest the object's centre (two links weighted by their
impulses), put on the circle of radius ``r`` along the ray from the centre.
Which case the state is in follows one rule (:func:`read_case`):

* which link touches: a link that carried a contact in any step of the interval;
* where along it: the foot of the object's centre on the link's axis, ``s = (C - A) . u``
  (clipped to ``[0, l]``; exact for a circle against a segment, whatever point the engine
  reports);
* knife edges: a contact within ``Settings.knife = 0.005 l`` of joint 2 (link 1 with
  ``s > l - knife``, link 2 with ``s < knife``) reads as ``joint2``; on link 2 within ``knife``
  of the tip as a tip contact; the contacts of both links at joint 2 (the rounded corner) are
  one ``joint2`` contact;
* a tip is ``tip_stick`` while it moves (in the object's frame) less than ``Settings.stick``
  times the base's travel over the interval, else ``tip_slide``;
* contacts on both links, neither at joint 2: two-point contact (a link that touches only at
  its joint-2 end, beside a contact of the other link, is that other link's contact near joint
  2: two-point contact begins ``knife`` from joint 2); so is a contact on link 1
  alone right after one on link 2 or the tip (the last row with a contact): grasplib's
  contact reaches link 1 from link 2 only through ``joint2``, and a row without it is one in
  which link 2 hopped off (MuJoCo's sliding contacts touch in only some of the steps; at the
  default settings a sliding link-2 contact misses 3-5 % of the rows);
* no contact: ``'none'`` (a row grasplib never has: it jumps over a separation).

The peak force is the largest resultant over the rows, except that in a row that ends the
grasp by a new contact (two-point contact, link-1 contact) only the links that touched in the
row before count (none in a first row): grasplib decides at the onset of that contact, where
its force is zero, and the engine's onset is an impact spread over one interval. The peak
"after breakaway" leaves the ``tip_stick`` rows out (as ``Grasp.max_force_free``).

The outcome comes from grasplib's own rules (:mod:`grasplib.contact`), called on the engine's
state at the engine's decision moment, in grasplib's order of precedence (the deflection limit
before two-point contact before link-1 contact, except that a first contact on link 1 is
decided by the wrap test at once, as grasplib decides it, even where the finger lies on the
robot's face at rest, ``phi1 = 0``): :func:`~grasplib.contact.at_limit`
(``Options.limit``) -> ``deflection_limit``; two-point contact ->
:func:`~grasplib.contact.encloses` with the tip (``Options.enclosure``) -> ``enveloping`` or
``not_enveloping``; a contact on link 1 alone -> :func:`~grasplib.contact.wrap_test`
(``Options.link1``) -> ``link1_wrap`` or ``link1_wrap_failed`` (with ``link1='repeat'`` the
travel goes on while it fails); a sliding tip with the object's centre on the outer side of
link 2's line -> ``slid_off`` (grasplib's slid-off event, which a stuck tip does not have); a
link or joint-2 contact with the centre on the outer side of a touching link -> ``outside``;
no contact for ``Settings.lost_dy`` with the finger back within 0.5 degrees of rest and no
contact left below (:func:`~grasplib.geometry.first_contact` with ``below``) -> ``escaped``
(while a contact is left below, the travel goes on and the engine meets it); a resultant beyond
``Settings.max_force`` (``k_T / l``) -> ``jammed`` (the robot stalls);
``Settings.max_travel`` -> ``max_travel``; a non-finite state -> ``solver_failure``.
``no_contact`` and ``outside`` at first contact come from grasplib's first contact (the
engine does not run). The physics choices of
:class:`grasplib.Options` (``breakaway``, ``eq5``, ``static_friction``, ``link1_force``,
``lock``) do not apply: the engine's physics decides them.

Units of the results: as :class:`grasplib.History` (angles in degrees, lengths in ``l``,
forces ``f l / k_T`` with ``k_T = k1 k2 / (k1 + k2)``; ``f_N`` along the object's outward
normal ``n_f = (sin alpha, -cos alpha)``, ``f_T`` with the friction on the finger ``-f_T t``,
``t = (cos alpha, sin alpha)``, as in :mod:`grasplib.engine.cases`). Engine time in seconds,
engine forces in ``k2 / l``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import contact as C
from ._checks import (
    R_OVER_L_MAX,
    check_choice,
    check_instance,
    check_int,
    check_positive,
    check_range,
)
from .codes import Case, ContactKind, Event, Outcome
from .geometry import Finger, first_contact, series_stiffness
from .simulate import SUCCESS_OUTCOMES, History, Options

__all__ = ["ENGINES", "Settings", "PYMUNK", "MUJOCO", "DEFAULTS", "EngineGrasp", "run",
           "run_pymunk", "run_mujoco", "read_case", "versions", "SET_FIELDS", "designed_set",
           "panel_optima", "set_provenance", "run_set", "load_set", "default_set_path",
           "VARIANTS", "CHEAPER", "variant", "convergence_subset", "convergence",
           "save_convergence", "ENGINE_PROBES", "ENGINE_PROBE_TRAVEL",
           "engine_fingerprint"]

#: The engines, by name.
ENGINES = ("pymunk", "mujoco")
NONE_CASE = "none"  #: the case of a row without contact


@dataclass(frozen=True)
class Settings:
    """Model and numerical settings of an engine run (lengths in ``l``, time in s).

    Parameters
    ----------
    speed : float
        Base speed (``l/s``) once ramped up.
    dt : float
        Engine time step (s).
    ramp : float
        Time (s) over which the base speed rises from 0 to ``speed`` (half a cosine: no jerk;
        a step change of speed kicks the light finger off the object).
    link_mass : float
        Mass of each link (engine units: ``k2 = 1``, ``l = 1``, seconds).
    damping_ratio : float
        Joint damping as a fraction of each joint's critical damping ``2 sqrt(k_i I_i)``
        (``I_1`` of the whole rest finger about the base joint, ``I_2`` of link 2 about joint 2).
    link_radius : float
        Radius of the links' segments or capsules; the engine's circle is ``r - link_radius``.
    record_dy : float
        Travel between two rows of the trace (and two checks of the rules).
    max_travel : float
        Travel after which an undecided grasp ends as ``max_travel``.
    knife : float
        Distance from joint 2 or the tip within which a contact reads as that vertex.
    stick : float
        A tip whose travel on the object is below ``stick`` times the base's travel over a
        row's interval (at least ``record_dy / 2``) reads as stuck.
    lost_dy : float
        Travel without contact (finger back within 0.5 degrees of rest) after which a
        separation is final when no contact is left below.
    max_force : float
        Resultant (``f l / k_T``) beyond which the robot is taken to stall (``jammed``).
    iterations : int
        Solver iterations per step (pymunk ``Space.iterations``, MuJoCo ``iterations``).
    solref : float
        MuJoCo only: the contacts' time constant (s; damping ratio 1).
    impratio : float
        MuJoCo only: frictional-to-normal impedance ratio.
    noslip : int
        MuJoCo only: noslip iterations (a post-pass that removes the soft friction's creep).
    base : {'slide', 'mocap'}
        MuJoCo only: the base on a slide joint whose velocity is set (default), or a mocap
        body moved by its position (the first probe's model: the contact solver then sees
        the base at rest and the finger's material points as moving).
    slop : float
        pymunk only: allowed overlap (``Space.collision_slop``); the circle is made larger by
        it, so that a contact holds this overlap (see :class:`_Pymunk`).
    """

    speed: float = 0.02
    dt: float = 1e-3
    ramp: float = 2.0
    link_mass: float = 0.01
    damping_ratio: float = 0.2
    link_radius: float = 0.0
    record_dy: float = 0.002
    max_travel: float = 3.0
    knife: float = 0.005
    stick: float = 0.05
    lost_dy: float = 0.02
    max_force: float = 1e3
    iterations: int = 20
    solref: float = 0.02
    impratio: float = 1.0
    noslip: int = 10
    base: str = "slide"
    slop: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("speed", "dt", "link_mass", "record_dy", "max_travel", "knife", "stick",
                     "lost_dy", "max_force", "solref", "impratio", "slop"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        for name in ("ramp", "damping_ratio", "link_radius"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name),
                                                          allow_zero=True))
        object.__setattr__(self, "iterations", check_int("iterations", self.iterations, 1,
                                                         100_000))
        object.__setattr__(self, "noslip", check_int("noslip", self.noslip, 0, 100_000))
        check_choice("base", self.base, ("slide", "mocap"))
        if self.speed * self.dt >= self.record_dy:
            raise ValueError(f"one step must move the base less than record_dy: speed * dt = "
                             f"{self.speed * self.dt:g} >= record_dy = {self.record_dy:g}")


#: pymunk's settings (see the module docstring and the tests for why).
PYMUNK = Settings(dt=2e-3)
#: MuJoCo's settings: heavier links and softer contacts than pymunk's (with link mass 0.01 or
#: a contact time constant of 0.002 s a loaded stuck tip creeps or hops off).
MUJOCO = Settings(dt=2e-4, link_mass=0.1, link_radius=0.001, iterations=100, solref=0.02,
                  impratio=1.0, noslip=10)
#: The default settings of each engine.
DEFAULTS = {"pymunk": PYMUNK, "mujoco": MUJOCO}


@dataclass
class EngineGrasp:
    """One grasp in an engine (fields as :class:`grasplib.Grasp`, forces ``f_R l / k_T``).

    ``history`` has the fields of :class:`grasplib.History` (cases as grasplib's labels, or
    ``'none'``); ``tip`` and ``tip_world`` are the tip positions per row in the robot's frame
    and in the object's (the world); ``cpu`` the process time of the run (s).
    """

    engine: str
    finger: Finger
    r: float
    x_c: float
    outcome: str
    first_contact: str
    max_force: float
    max_force_free: float
    y_end: float
    theta1: float
    theta2: float
    history: History
    tip: np.ndarray
    tip_world: np.ndarray
    settings: Settings
    options: Options = field(default_factory=Options)
    cpu: float = 0.0

    @property
    def success(self) -> bool:
        """True for an enveloping grasp (two-point contact or link-1 actuation)."""
        return self.outcome in SUCCESS_OUTCOMES


def versions() -> dict[str, str]:
    """Installed versions of the engines (``'absent'`` where one is not installed)."""
    out = {}
    for name in ENGINES:
        try:
            mod = __import__(name)
        except ImportError:
            out[name] = "absent"
            continue
        out[name] = str(getattr(mod, "__version__", None) or getattr(mod, "version", "?"))
    return out


# -- the engines ----------------------------------------------------------------------------

def _inertias(p1: float, p2: float, m: float) -> tuple[float, float]:
    """Moments of inertia of the rest finger about the base joint and of link 2 about joint 2
    (uniform rods of mass ``m``, length 1)."""
    g2 = np.array([math.cos(p1), math.sin(p1)]) + 0.5 * np.array([math.cos(p1 + p2),
                                                                  math.sin(p1 + p2)])
    return m / 3 + m / 12 + m * float(g2 @ g2), m / 3


class _Model:
    """What the drive loop needs of an engine: ``advance(n)`` steps while summing, per link
    ``i``, in ``sums[i]`` (plain floats: this runs every step) the contact impulse on the
    finger (world frame ``x, y``), the impulse's magnitude and the steps in contact; the base
    travel ``y`` and the absolute link angles ``q``. (Where a link touches follows from the
    geometry, :func:`_foot`: the engine's contact point is not needed.)"""

    sums: list[list[float]]

    def reset_sums(self) -> None:
        self.sums = [[0.0] * 4, [0.0] * 4]

    def _add(self, i: int, jx: float, jy: float) -> None:
        """Add the impulse ``(jx, jy)`` of one step on link ``i``."""
        acc = self.sums[i]
        acc[0] += jx
        acc[1] += jy
        acc[2] += math.hypot(jx, jy)
        acc[3] += 1.0

    def _speed(self, t: float) -> float:
        s = self.settings
        if t >= s.ramp:
            return s.speed
        return 0.5 * s.speed * (1.0 - math.cos(math.pi * t / s.ramp))


class _Pymunk(_Model):
    """The finger in pymunk: dynamic links (segments with mass), pivot joints to a kinematic
    base, ``DampedRotarySpring``s (which act on ``a.angle - b.angle``: outer body first), the
    circle on the static body; friction of a contact is the product of the shapes' (links 1,
    object ``mu``); the two links never collide (one shape group)."""

    def __init__(self, finger: Finger, r: float, x_c: float, y0: float, s: Settings):
        import pymunk

        self.settings = s
        p1, p2 = math.radians(finger.phi1), math.radians(finger.phi2)
        k1, k2 = finger.k_ratio, 1.0
        i1, i2 = _inertias(p1, p2, s.link_mass)
        sp = pymunk.Space()
        sp.gravity = (0.0, 0.0)
        sp.iterations = int(s.iterations)
        sp.collision_slop = s.slop
        sp.sleep_time_threshold = float("inf")
        base = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        links, shapes = [], []
        j2 = (math.cos(p1), math.sin(p1))
        for pos, ang in (((0.0, 0.0), p1), (j2, p1 + p2)):
            b = pymunk.Body()
            b.position, b.angle = pos, ang
            seg = pymunk.Segment(b, (0.0, 0.0), (1.0, 0.0), s.link_radius)
            seg.mass, seg.friction, seg.elasticity = s.link_mass, 1.0, 0.0
            seg.filter = pymunk.ShapeFilter(group=1)
            links.append(b)
            shapes.append(seg)
        # the circle overlaps the rest finger by the allowed slop: the contact then holds that
        # overlap instead of sitting at zero, where a drift of 1e-10 l a step separates it (Chipmunk
        # makes contacts only between overlapping shapes) and a loaded stuck tip flies off
        obj = pymunk.Circle(sp.static_body, r - s.link_radius + s.slop, (x_c, y0))
        obj.friction, obj.elasticity = finger.mu, 0.0
        c1 = s.damping_ratio * 2 * math.sqrt(k1 * i1)
        c2 = s.damping_ratio * 2 * math.sqrt(k2 * i2)
        sp.add(base, *links, *shapes, obj,
               pymunk.PivotJoint(base, links[0], (0.0, 0.0)),
               pymunk.PivotJoint(links[0], links[1], j2),
               pymunk.DampedRotarySpring(links[0], base, p1, k1, c1),
               pymunk.DampedRotarySpring(links[1], links[0], p2, k2, c2))
        self.space, self.base, self.links, self.shapes = sp, base, links, shapes
        self.t = 0.0
        self.reset_sums()

    def advance(self, n: int) -> None:
        s, sp, base = self.settings, self.space, self.base
        for _ in range(n):
            base.velocity = (0.0, self._speed(self.t))
            sp.step(s.dt)
            self.t += s.dt
            sp.static_body.each_arbiter(self._collect)

    def _collect(self, arb) -> None:
        # each_arbiter puts the body's shape (the object) first; total_impulse acts on it
        i = self.shapes.index(arb.shapes[1])
        j = arb.total_impulse  # on the object: the link gets its opposite
        self._add(i, -j.x, -j.y)

    @property
    def y(self) -> float:
        return float(self.base.position.y)

    @property
    def q(self) -> tuple[float, float]:
        return float(self.links[0].angle), float(self.links[1].angle)


_MJCF = """<mujoco>
  <compiler angle="radian"/>
  <option timestep="{dt}" gravity="0 0 0" cone="elliptic" impratio="{impratio}"
          noslip_iterations="{noslip}" iterations="{iterations}" integrator="implicitfast"/>
  <default><geom condim="3" friction="{mu} 0.005 0.0001" solref="{solref} 1"/></default>
  <worldbody>
    <geom name="object" type="sphere" size="{robj}" pos="{xc} {y0} 0" contype="0"
          conaffinity="1"/>
    <body name="base" mocap="{mocap}">
      {base_joint}
      <geom type="sphere" size="0.01" mass="1" contype="0" conaffinity="0"/>
      <body name="link1">
        <joint name="j1" type="hinge" axis="0 0 1" stiffness="{k1}" springref="{p1}"
               damping="{c1}"/>
        <geom name="link1" type="capsule" fromto="0 0 0 1 0 0" size="{rho}" mass="{m}"
              contype="1" conaffinity="0"/>
        <body name="link2" pos="1 0 0">
          <joint name="j2" type="hinge" axis="0 0 1" stiffness="{k2}" springref="{p2}"
                 damping="{c2}"/>
          <geom name="link2" type="capsule" fromto="0 0 0 1 0 0" size="{rho}" mass="{m}"
                contype="1" conaffinity="0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"""


class _Mujoco(_Model):
    """The finger in MuJoCo: hinge joints about ``z`` with ``stiffness``/``springref``, capsule
    links, the base on a slide joint (armature 1e6, its velocity set before every step), the
    object a fixed sphere in the plane of the links (sphere-capsule contacts are analytic),
    elliptic friction cones with ``condim=3``, noslip iterations."""

    def __init__(self, finger: Finger, r: float, x_c: float, y0: float, s: Settings):
        import mujoco

        self.settings, self.mj = s, mujoco
        p1, p2 = math.radians(finger.phi1), math.radians(finger.phi2)
        k1, k2 = finger.k_ratio, 1.0
        i1, i2 = _inertias(p1, p2, s.link_mass)
        self.mocap = s.base == "mocap"
        joint = '<joint name="base" type="slide" axis="0 1 0" armature="1e6"/>'
        xml = _MJCF.format(
            mocap=str(self.mocap).lower(), base_joint="" if self.mocap else joint,
            dt=s.dt, impratio=s.impratio, noslip=int(s.noslip), iterations=int(s.iterations),
            mu=finger.mu, solref=s.solref, robj=r - s.link_radius, xc=x_c, y0=y0, k1=k1,
            k2=k2, p1=p1, p2=p2, c1=s.damping_ratio * 2 * math.sqrt(k1 * i1),
            c2=s.damping_ratio * 2 * math.sqrt(k2 * i2), rho=max(s.link_radius, 1e-4),
            m=s.link_mass)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = (p1, p2) if self.mocap else (0.0, p1, p2)
        self._iq = 0 if self.mocap else 1  # index of joint 1 in qpos
        mujoco.mj_forward(self.model, self.data)
        g = self.model.geom
        self.obj = g("object").id
        ids = (g("link1").id, g("link2").id)
        self._link_of = {pair: i for i, gi in enumerate(ids)
                         for pair in ((self.obj, gi), (gi, self.obj))}
        self.reset_sums()

    def advance(self, n: int) -> None:
        mj, m, d = self.mj, self.model, self.data
        dt, link_of = m.opt.timestep, self._link_of
        for _ in range(n):
            if self.mocap:
                d.mocap_pos[0, 1] += self._speed(d.time) * dt
            else:
                d.qvel[0] = self._speed(d.time)
            mj.mj_step(m, d)
            nc = d.ncon
            if not nc:
                continue
            con, ef = d.contact, d.efc_force
            geom, frame, adr = con.geom, con.frame, con.efc_address
            for k in range(nc):
                a, b = geom[k]
                i = link_of.get((int(a), int(b)), -1)
                j = int(adr[k])  # the contact's force in its frame: normal, two tangents
                if i < 0 or j < 0:  # not a link's contact, or not in the solver
                    continue
                f0, f1, f2 = ef[j:j + 3].tolist()
                fr = frame[k].tolist()  # rows: normal, tangents
                sign = -dt if b == self.obj else dt  # the force acts on geom2
                self._add(i, sign * (f0 * fr[0] + f1 * fr[3] + f2 * fr[6]),
                          sign * (f0 * fr[1] + f1 * fr[4] + f2 * fr[7]))

    @property
    def y(self) -> float:
        return float(self.data.mocap_pos[0, 1] if self.mocap else self.data.qpos[0])

    @property
    def q(self) -> tuple[float, float]:
        q1 = float(self.data.qpos[self._iq])
        return q1, q1 + float(self.data.qpos[self._iq + 1])


_MODELS = {"pymunk": _Pymunk, "mujoco": _Mujoco}


# -- reading the state ----------------------------------------------------------------------

def read_case(touch: tuple[bool, bool], s: tuple[float, float], tip_slip: float,
              knife: float, stick: float) -> str:
    """The contact case of an engine state (the rule of the module docstring).

    Parameters
    ----------
    touch : (bool, bool)
        Whether link 1 and link 2 carried a contact.
    s : (float, float)
        Foot of the object's centre on each link's axis, from the link's inner joint (``l``).
    tip_slip : float
        The tip's travel on the object over the interval divided by the base's travel.
    knife, stick : float
        :attr:`Settings.knife` (``l``) and :attr:`Settings.stick`.

    Returns
    -------
    str
        A :class:`grasplib.codes.Case` label, ``'two_point'`` or ``'none'``.
    """
    at_j2 = (touch[0] and s[0] > 1.0 - knife, touch[1] and s[1] < knife)
    if touch[0] and touch[1]:
        if all(at_j2):
            return Case.JOINT2.label
        if not any(at_j2):
            return "two_point"
        # one link touches only at its joint-2 end: the contact is the other link's, near
        # joint 2 (a circle tangent to link 1 at 0.01 l from joint 2 clears the end of link 2
        # by only 0.01**2 / 2r, less than pymunk's overlap)
        touch = (not at_j2[0], not at_j2[1])
    if touch[0]:
        return Case.JOINT2.label if at_j2[0] else Case.LINK1.label
    if touch[1]:
        if at_j2[1]:
            return Case.JOINT2.label
        if s[1] > 1.0 - knife:
            return (Case.TIP_STICK if tip_slip < stick else Case.TIP_SLIDE).label
        return Case.LINK2.label
    return NONE_CASE


def _foot(ax: float, ay: float, q: float, cx: float, cy: float) -> float:
    """Foot of ``(cx, cy)`` on the axis from ``(ax, ay)`` at angle ``q``, clipped to [0, 1]."""
    return min(1.0, max(0.0, (cx - ax) * math.cos(q) + (cy - ay) * math.sin(q)))


def _inner(ax: float, ay: float, q: float, cx: float, cy: float) -> float:
    """Signed distance of ``(cx, cy)`` from the axis at angle ``q`` through ``(ax, ay)``,
    positive on the inner side (the inner normal ``(-sin q, cos q)``)."""
    return -(cx - ax) * math.sin(q) + (cy - ay) * math.cos(q)


# -- one grasp ------------------------------------------------------------------------------

_TIP = (Case.TIP_STICK.label, Case.TIP_SLIDE.label)
_ON_LINK2 = (Case.LINK2.label, *_TIP)
_LINKS = (Case.LINK1.label, Case.LINK2.label, Case.JOINT2.label)
#: A trace row: travel, link angles, contact point, force on each link, touches, tip (robot and
#: world frames), engine units.
_ROW_FIELDS = ("y", "q1", "q2", "px", "py", "f1x", "f1y", "f2x", "f2y", "touch1", "touch2",
               "tx", "ty", "twx", "twy")
#: Outcomes decided by a contact that begins in the decision row.
_NEW_CONTACT = (Outcome.ENVELOPING.label, Outcome.NOT_ENVELOPING.label,
                Outcome.LINK1_WRAP.label, Outcome.LINK1_WRAP_FAILED.label)


def run(engine: str, finger: Finger, r: float, x_c: float,
        settings: Settings | None = None, options: Options | None = None) -> EngineGrasp:
    """Simulate one grasp in an engine, from first contact until grasplib's rules decide it.

    Parameters
    ----------
    engine : {'pymunk', 'mujoco'}
        The engine.
    finger : Finger
        The design (its ``phi1, phi2, k_ratio, mu``; the link length is taken as 1).
    r : float
        Radius of the circle (``l``).
    x_c : float
        Lateral offset of its centre (``l``, >= 0).
    settings : Settings, optional
        Model and numerical settings (default :data:`DEFAULTS` of the engine).
    options : Options, optional
        grasplib's decision rules (``limit``, ``enclosure``, ``link1``); its physics choices
        do not apply.

    Returns
    -------
    EngineGrasp
        Outcome, first contact, peak forces and the trace.
    """
    check_choice("engine", engine, ENGINES)
    check_instance("finger", finger, Finger)
    s = check_instance("settings", settings, Settings, allow_none=True) or DEFAULTS[engine]
    opts = check_instance("options", options, Options, allow_none=True) or Options()
    r = check_positive("r (object radius, l)", r, hi=R_OVER_L_MAX)
    x_c = check_range("x_c (l)", x_c, 0.0, R_OVER_L_MAX)
    if r <= s.link_radius:
        raise ValueError(f"r (object radius, l) must be larger than the links' radius "
                         f"{s.link_radius:g}, got {r!r}")
    t0 = time.process_time()
    p1, p2 = math.radians(finger.phi1), math.radians(finger.phi2)
    y0, kind = first_contact(p1, p2, r, x_c)
    y0, kind = float(y0), int(kind)
    if kind in (ContactKind.NONE, ContactKind.OUTSIDE):
        code = Outcome.NO_CONTACT if kind == ContactKind.NONE else Outcome.OUTSIDE
        return _result(engine, finger, r, x_c, code.label, ContactKind(kind).label, [], [],
                       y0, s, opts, time.process_time() - t0)
    model = _MODELS[engine](finger, r, x_c, y0, s)
    rows, cases = [], []
    kt = float(series_stiffness(finger.k_ratio, 1.0))
    face = opts.limit
    n_per = max(1, int(round(s.record_dy / (s.speed * s.dt))))
    outcome, first, y_lost, last_case = None, None, None, None
    prev_tip_world = None
    while outcome is None:
        model.reset_sums()
        y_before = model.y
        model.advance(n_per)
        y, (q1, q2) = model.y, model.q
        cy = y0 - y
        j2x, j2y = math.cos(q1), math.sin(q1)
        tx, ty = j2x + math.cos(q2), j2y + math.sin(q2)
        tip_world = (tx, ty + y)
        sums = np.array(model.sums)
        f_link = sums[:, :2] / (n_per * s.dt)
        fx, fy = f_link.sum(axis=0)
        touch = (bool(sums[0, 3]), bool(sums[1, 3]))
        feet = (_foot(0.0, 0.0, q1, x_c, cy), _foot(j2x, j2y, q2, x_c, cy))
        w = sums[:, 2].sum()
        if w > 0:  # each link's point nearest the centre, weighted by its impulse
            px = (sums[0, 2] * feet[0] * math.cos(q1)
                  + sums[1, 2] * (j2x + feet[1] * math.cos(q2))) / w
            py = (sums[0, 2] * feet[0] * math.sin(q1)
                  + sums[1, 2] * (j2y + feet[1] * math.sin(q2))) / w
            d = math.hypot(px - x_c, py - cy)
            px, py = x_c + r * (px - x_c) / d, cy + r * (py - cy) / d
        else:
            px = py = math.nan
        if prev_tip_world is None:
            slip = 0.0
        else:
            dy = max(y - y_before, 0.5 * s.record_dy)  # rows of the speed ramp are short
            slip = math.hypot(tip_world[0] - prev_tip_world[0],
                              tip_world[1] - prev_tip_world[1]) / dy
        prev_tip_world = tip_world
        case = read_case(touch, feet, slip, s.knife, s.stick)
        if case == Case.LINK1.label and last_case in _ON_LINK2:
            case = "two_point"  # link 2 hopped off for this interval (see the docstring)
        rows.append((y, q1, q2, px, py, *f_link.ravel(), *touch, tx, ty, *tip_world))
        cases.append(case)
        if not all(math.isfinite(v) for v in (y, q1, q2, fx, fy)):
            outcome = Outcome.SOLVER_FAILURE
            break
        # a first contact on link 1 is decided by the wrap test at once, as grasplib decides
        # it: the finger has not been pushed (at phi1 = 0 it lies on the face at rest)
        first_on_link1 = first is None and case == Case.LINK1.label
        if case != NONE_CASE:
            y_lost = None
            last_case = case
            if first is None:
                first = case
        f_r = math.hypot(fx, fy) / kt
        if C.at_limit(q1, q2, 1.0, face) and not first_on_link1:
            outcome, ev = Outcome.DEFLECTION_LIMIT, Event.LIMIT
        elif case == Case.TIP_SLIDE.label and _inner(j2x, j2y, q2, x_c, cy) <= 0.0:
            outcome, ev = Outcome.SLID_OFF, Event.SLID_OFF  # grasplib's: a sliding tip only
        elif case in _LINKS and ((touch[0] and _inner(0.0, 0.0, q1, x_c, cy) <= 0.0)
                                 or (touch[1] and _inner(j2x, j2y, q2, x_c, cy) <= 0.0)):
            outcome, ev = Outcome.OUTSIDE, Event.NONE
        elif case == "two_point":
            ok = opts.enclosure == "none" or bool(C.encloses(q1, *(
                (tx, ty) if opts.enclosure == "tip" else (px, py)), x_c, cy))
            outcome = Outcome.ENVELOPING if ok else Outcome.NOT_ENVELOPING
            ev = Event.TWO_POINT
        elif case == Case.LINK1.label:
            ok = opts.link1 == "always" or bool(C.wrap_test(
                q1, x_c, cy, r, 1.0, "contact" if opts.link1 == "contact_point" else "tip"))
            ev = Event.TO_LINK1
            if ok:
                outcome = Outcome.LINK1_WRAP
            elif opts.link1 != "repeat":
                outcome = Outcome.LINK1_WRAP_FAILED
        elif f_r > s.max_force:
            outcome, ev = Outcome.JAMMED, Event.NONE
        elif case == NONE_CASE and first is not None:
            if y_lost is None:
                y_lost = y
            at_rest = max(abs(q1 - p1), abs(q2 - q1 - p2)) < math.radians(0.5)
            if y - y_lost >= s.lost_dy and at_rest:
                below, _ = first_contact(p1, p2, r, x_c, below=cy)
                if not math.isfinite(float(below)):
                    outcome, ev = Outcome.ESCAPED, Event.SEPARATE
        if outcome is None and y >= s.max_travel:
            outcome, ev = Outcome.MAX_TRAVEL, Event.NONE
    events = [Event.NONE.label] * len(rows)
    if rows and outcome != Outcome.SOLVER_FAILURE:
        events[-1] = ev.label
    first_kind = {None: ContactKind.NONE.label, Case.TIP_STICK.label: ContactKind.TIP.label,
                  Case.TIP_SLIDE.label: ContactKind.TIP.label,
                  "two_point": ContactKind.LINK1.label}.get(first, first)
    return _result(engine, finger, r, x_c, outcome.label, first_kind, rows, list(zip(
        cases, events, strict=True)), y0, s, opts, time.process_time() - t0, kt=kt)


def _result(engine, finger, r, x_c, outcome, first, rows, labels, y0, s, opts, cpu,
            kt=None) -> EngineGrasp:
    """The :class:`EngineGrasp` of the trace ``rows`` (:data:`_ROW_FIELDS`, engine units)."""
    kt = kt or float(series_stiffness(finger.k_ratio, 1.0))
    p1, p2 = finger.phi1, finger.phi2
    a = np.array(rows, dtype=float).reshape(-1, len(_ROW_FIELDS))
    y, q1, q2, px, py, f1x, f1y, f2x, f2y, t1, t2, tx, ty, twx, twy = a.T
    fx, fy = f1x + f2x, f1y + f2y
    cy = y0 - y
    alpha = np.asarray(C.contact_angle(px, py, np.full_like(px, 0.0) + x_c, cy), dtype=float)
    nfx, nfy = np.sin(alpha), -np.cos(alpha)
    f_n = (fx * nfx + fy * nfy) / kt
    f_t = -(fx * np.cos(alpha) + fy * np.sin(alpha)) / kt
    f_r = np.hypot(fx, fy) / kt
    case = np.array([c for c, _ in labels], dtype=object)
    event = np.array([e for _, e in labels], dtype=object)
    none = np.isnan(px)
    f_n[none] = f_t[none] = 0.0
    alpha = np.where(none, np.nan, alpha)
    hist = History(
        y=y, theta1=np.degrees(q1) - p1, theta2=np.degrees(q2 - q1) - p2, case=case,
        contact=np.stack([px, py], axis=1), alpha=np.degrees(alpha), center_y=cy,
        f_N=f_n, f_T=f_t, f_R=f_r, event=event)
    # the peak: in a row that ends the grasp by a new contact, the force of the links that
    # touched in the row before (the new contact's onset is an impact of one interval)
    peak = f_r.copy()
    if outcome in _NEW_CONTACT and y.size:
        w1, w2 = (t1[-2] > 0, t2[-2] > 0) if y.size > 1 else (False, False)
        peak[-1] = math.hypot(w1 * f1x[-1] + w2 * f2x[-1], w1 * f1y[-1] + w2 * f2y[-1]) / kt
    free = case != Case.TIP_STICK.label
    return EngineGrasp(
        engine=engine, finger=finger, r=r, x_c=x_c, outcome=outcome, first_contact=first,
        max_force=float(peak.max()) if peak.size else 0.0,
        max_force_free=float(peak[free].max()) if free.any() else 0.0,
        y_end=float(y[-1]) if y.size else 0.0,
        theta1=float(hist.theta1[-1]) if y.size else 0.0,
        theta2=float(hist.theta2[-1]) if y.size else 0.0,
        history=hist, tip=np.stack([tx, ty], axis=1), tip_world=np.stack([twx, twy], axis=1),
        settings=s, options=opts, cpu=cpu)


def run_pymunk(finger: Finger, r: float, x_c: float, settings: Settings | None = None,
               options: Options | None = None) -> EngineGrasp:
    """:func:`run` in pymunk (Chipmunk2D)."""
    return run("pymunk", finger, r, x_c, settings, options)


def run_mujoco(finger: Finger, r: float, x_c: float, settings: Settings | None = None,
               options: Options | None = None) -> EngineGrasp:
    """:func:`run` in MuJoCo."""
    return run("mujoco", finger, r, x_c, settings, options)



# -- the designed set -----------------------------------------------------------------------

#: The designed set: Tables 3-4's designs A-F at k1/k2 = 0.1 and design A at k1/k2 = 1 and 10,
#: at these radii (``l``), every :data:`SET_DX` of offset over the grasp range's offsets
#: (:func:`grasplib.geometry.offsets`: 0 to ``x_box + r``).
SET_DESIGNS = ("A", "B", "C", "D", "E", "F")
SET_RADII = (0.1, 0.5, 0.9)
SET_DX = 0.05
SET_EXTRA_K = (1.0, 10.0)
SET_FORMAT = 1
#: Per-grasp results in a set file, ``<name>_<field>`` for each engine, grasplib
#: (``grasplib``) and grasplib with ``Options(breakaway='continue')`` (``grasplib_continue``):
#: outcome and first-contact codes (:class:`grasplib.codes.Outcome`,
#: :class:`~grasplib.codes.ContactKind`), success, travel at the decision (``l``), peak
#: resultant over the grasp and after breakaway (``f_R l / k_T``), how long the tip stays
#: stuck from first contact (``l``, see :func:`_stuck_y`; NaN without a tip contact), the
#: tip's travel on the object at half grasplib's stuck travel (``l``; NaN where grasplib does
#: not start stuck) and the process time of the run (s).
SET_FIELDS = ("outcome", "first", "success", "y_end", "max_force", "max_force_free",
              "stuck_y", "tip_moved_half", "cpu")


def panel_optima() -> list[tuple[str, float, float, float, float]]:
    """The Fig. 5 panel optima in the set: ``(design, phi1, phi2, k_ratio, r)`` each, the
    best rest angles of each ``(k_ratio, r)`` panel of the length sweep at the set's radii
    (:func:`grasplib.shape_study.panel_optima`), named ``'opt(phi1,phi2)'``."""
    from .shape_study import panel_optima as optima
    from .studies import study_sweep

    return [(f"opt({o.phi1:g},{o.phi2:g})", o.phi1, o.phi2, o.k_ratio, o.r)
            for o in optima(study_sweep("length")) if o.r in SET_RADII]


def designed_set(optima: bool = True) -> list[tuple[str, float, float, float, float, float]]:
    """The grasps of the designed set: ``(design, phi1, phi2, k_ratio, r, x_c)`` each.

    Designs A-F at k1/k2 = 0.1, design A at :data:`SET_EXTRA_K`, then (``optima``) the Fig. 5
    panel optima (:func:`panel_optima`), each at every :data:`SET_DX` of offset over its
    grasp range's offsets at each radius of :data:`SET_RADII`.
    """
    from .geometry import bounding_box, offsets
    from .tables import CONFIGURATIONS

    cells = [(d, *CONFIGURATIONS[d], 0.1, r) for d in SET_DESIGNS for r in SET_RADII]
    cells += [("A", *CONFIGURATIONS["A"], k, r) for k in SET_EXTRA_K for r in SET_RADII]
    if optima:
        cells += panel_optima()
    out = []
    for design, p1, p2, k, r in cells:
        x_box, _ = bounding_box(p1, p2)
        out += [(design, p1, p2, k, r, float(x)) for x in offsets(x_box, r, SET_DX)]
    return out


#: A stuck tip is kept while it has moved less than this on the object (``l``).
KEEP_TOL = 0.003


def _stuck_y(g) -> float:
    """How long the tip stays stuck from first contact (``l`` of travel; NaN without a tip
    contact at first contact): grasplib's ``tip_stick`` rows; in an engine, the tip rows
    until the tip has moved :data:`KEEP_TOL` on the object from where it first touched."""
    h = g.history
    if len(h) == 0:
        return math.nan
    if not isinstance(g, EngineGrasp):
        if h.case[0] != Case.TIP_STICK.label:
            return math.nan
        off = np.flatnonzero(h.case != Case.TIP_STICK.label)
        return float(h.y[off[0] - 1] if off.size else h.y[-1])
    if h.case[0] not in _TIP:
        return math.nan
    moved = np.hypot(*(g.tip_world - g.tip_world[0]).T)
    off = np.flatnonzero(~np.isin(h.case, _TIP) | (moved >= KEEP_TOL))
    return float(h.y[max(off[0] - 1, 0)] if off.size else h.y[-1])


def _grasp_row(g, stuck=None) -> dict:
    """The set fields of a grasplib or engine grasp; ``stuck`` grasplib's stuck travel."""
    from .geometry import CONTACT_KINDS

    row = {"outcome": int(Outcome[g.outcome.upper()]),
           "first": CONTACT_KINDS.index(g.first_contact), "success": bool(g.success),
           "y_end": float(g.y_end), "max_force": float(g.max_force),
           "max_force_free": float(g.max_force_free), "stuck_y": _stuck_y(g),
           "tip_moved_half": math.nan, "cpu": float(getattr(g, "cpu", 0.0))}
    if stuck is not None and math.isfinite(stuck) and len(g.history):
        i = int(np.argmin(np.abs(g.history.y - 0.5 * stuck)))
        row["tip_moved_half"] = float(np.hypot(*(g.tip_world[i] - g.tip_world[0])))
    return row


def default_set_path():
    """Where the designed set is written by default: ``data/engines_set.npz`` of a source
    checkout, else ``engines_set.npz`` in the user cache directory (as the sweeps)."""
    from .sweep import DATA_DIR, user_cache_dir

    in_checkout = (DATA_DIR.parent / "pyproject.toml").is_file() and DATA_DIR.is_dir()
    return (DATA_DIR if in_checkout else user_cache_dir()) / "engines_set.npz"


def _set_task(task: tuple) -> tuple[int, str, dict]:
    """One grasp of the set in one engine (``engine`` None: grasplib); a worker's job."""
    from .simulate import simulate

    i, engine, p1, p2, k, r, x_c, settings = task
    f = Finger(p1, p2, k)
    g = simulate(f, r, x_c)
    if engine is None:
        return i, "grasplib", _grasp_row(g)
    if engine == "grasplib_continue":
        return i, engine, _grasp_row(simulate(f, r, x_c, Options(breakaway="continue")))
    e = run(engine, f, r, x_c, settings=Settings(**settings))
    return i, engine, _grasp_row(e, stuck=_stuck_y(g))


#: The engines' probes, ``(phi1, phi2, k1/k2, r, x_c)``: a link-2 contact and a stuck tip,
#: each run in each engine for :data:`ENGINE_PROBE_TRAVEL` of travel. Their results key the
#: designed set by what its engine columns depend on (the adapters, the engines, the rules
#: they call), not by the text of this module.
ENGINE_PROBES = ((25.0, 45.0, 0.1, 0.5, 0.6), (40.0, 45.0, 0.1, 0.5, 0.6))
ENGINE_PROBE_TRAVEL = 0.05


def engine_fingerprint(engines: tuple[str, ...] = ENGINES,
                       settings: dict[str, Settings] | None = None) -> dict:
    """The probes' results in each engine (JSON-ready; compared by
    :func:`grasplib.fingerprint.differences`): outcome, travel, peak force, final
    deflections and number of recorded rows. About a second of CPU per engine."""
    from dataclasses import replace

    from .fingerprint import json_float

    out = {}
    for e in engines:
        s = replace((settings or DEFAULTS).get(e, DEFAULTS[e]), max_travel=ENGINE_PROBE_TRAVEL)
        rows: dict[str, list] = {k: [] for k in ("outcome", "y_end", "max_force", "theta1",
                                                 "theta2", "n_rows")}
        for p1, p2, k, r, x_c in ENGINE_PROBES:
            g = run(e, Finger(p1, p2, k), r, x_c, settings=s)
            rows["outcome"].append(g.outcome)
            for name in ("y_end", "max_force", "theta1", "theta2"):
                rows[name].append(json_float(getattr(g, name)))
            rows["n_rows"].append(float(len(g.history.y)))
        out[e] = rows
    return out


def set_provenance(engines: tuple[str, ...] = ENGINES,
                   settings: dict[str, Settings] | None = None) -> dict:
    """What a set file's numbers depend on: the engines' and the solver's fingerprints
    (:func:`engine_fingerprint`, :mod:`grasplib.fingerprint`: results, not source text), the
    versions of the engines, grasplib, numpy and Python, each engine's settings, the options
    and the set's definition (JSON-ready)."""
    import platform
    from dataclasses import asdict

    from ._version import __version__
    from .sweep import cache_fingerprint

    settings = settings or DEFAULTS
    return {
        "format": SET_FORMAT, "engines_fingerprint": engine_fingerprint(engines, settings),
        "solver_fingerprint": cache_fingerprint(), "grasplib": __version__, "numpy": np.__version__,
        "python": platform.python_version(), "versions": versions(),
        "engines": list(engines), "settings": {e: asdict(settings[e]) for e in engines},
        "options": asdict(Options()),
        "set": {"designs": list(SET_DESIGNS), "radii": list(SET_RADII), "dx": SET_DX,
                "extra_k": list(SET_EXTRA_K), "k": 0.1, "mu": 2.0,
                "panel_optima": [list(o) for o in panel_optima()]},
    }


def run_set(out, engines: tuple[str, ...] = ENGINES, jobs: int = 2, limit: int | None = None,
            settings: dict[str, Settings] | None = None, progress: bool = True) -> dict:
    """Compute the designed set in each engine (and grasplib) and write it to ``out`` (npz).

    Runs on ``jobs`` worker processes (1: in this process). Finished grasps are appended to
    ``<out>.partial.jsonl`` as they come; a rerun with the same provenance resumes from it (a
    different provenance starts afresh). ``limit`` keeps the first ``limit`` grasps of the set
    (a smoke test). Returns the arrays written (``meta``: the provenance as JSON, with the
    process and wall times).
    """
    import json
    import sys
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from multiprocessing import get_context
    from pathlib import Path

    from .simulate import simulate_batch

    out = Path(out)
    settings = {e: (settings or DEFAULTS).get(e, DEFAULTS[e]) for e in engines}
    grasps = designed_set()[:limit]
    meta = set_provenance(engines, settings)
    meta["n_grasps"] = len(grasps)
    partial = out.with_name(out.name.removesuffix(".npz") + ".partial.jsonl")
    done: dict[tuple[int, str], dict] = {}
    if partial.exists():
        lines = partial.read_text().splitlines()
        if lines and json.loads(lines[0]) == meta:
            for line in lines[1:]:
                try:
                    i, name, row = json.loads(line)
                except ValueError:  # a line cut short by an interruption
                    continue
                done[i, name] = row
    if not done:
        partial.parent.mkdir(parents=True, exist_ok=True)
        partial.write_text(json.dumps(meta) + "\n")
    tasks = []
    for i, (_, p1, p2, k, r, x_c) in enumerate(grasps):
        for name in (None, "grasplib_continue", *engines):
            if (i, name or "grasplib") not in done:
                tasks.append((i, name, p1, p2, k, r, x_c,
                              _asdict(settings[name]) if name in settings else None))
    # longest first: a run's cost grows with the travel (grasplib's, as the estimate) and a
    # MuJoCo step costs about as much as pymunk's, at a tenth of the time step
    travel = simulate_batch(*np.array([g[1:] for g in grasps]).T[:3], 2.0,
                            *np.array([g[4:] for g in grasps]).T).y_end if grasps else []
    cost = {None: 0.0, "grasplib_continue": 0.0, "pymunk": 1.0, "mujoco": 10.0}
    tasks.sort(key=lambda t: -cost.get(t[1], 1.0) * (travel[t[0]] + 0.05))
    t0, c0 = time.time(), time.process_time()
    n_all = len(tasks)

    def record(res):
        i, name, row = res
        done[i, name] = row
        with partial.open("a") as fh:
            fh.write(json.dumps([i, name, row]) + "\n")
        if progress:
            print(f"\rengines set: {len(done)} of {len(grasps) * (len(engines) + 2)} runs, "
                  f"{time.time() - t0:.0f} s", end="", file=sys.stderr, flush=True)

    if jobs <= 1 or n_all <= 1:
        for t in tasks:
            record(_set_task(t))
    else:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as ex:
            for fut in as_completed([ex.submit(_set_task, t) for t in tasks]):
                record(fut.result())
    if progress:
        print(file=sys.stderr)
    n = len(grasps)
    arrays: dict[str, np.ndarray] = {
        "design": np.array([g[0] for g in grasps]),
        **{k: np.array([g[j + 1] for g in grasps], dtype=float)
           for j, k in enumerate(("phi1", "phi2", "k_ratio", "r", "x_c"))},
    }
    dtypes = {"outcome": np.int8, "first": np.int8, "success": bool}
    for name in ("grasplib", "grasplib_continue", *engines):
        for fld in SET_FIELDS:
            arrays[f"{name}_{fld}"] = np.array([done[i, name][fld] for i in range(n)],
                                               dtype=dtypes.get(fld, float))
    meta["cpu_seconds"] = {name: float(arrays[f"{name}_cpu"].sum()) for name in engines}
    meta["wall_seconds_last_run"] = time.time() - t0
    meta["parent_cpu_seconds_last_run"] = time.process_time() - c0
    meta["jobs"] = jobs
    arrays["meta"] = np.array(json.dumps(meta))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(out)
    partial.unlink(missing_ok=True)
    return arrays


def _asdict(s: Settings) -> dict:
    from dataclasses import asdict

    return asdict(s)


def load_set(path) -> tuple[dict[str, np.ndarray], dict]:
    """A set file's arrays and its provenance; ``meta['stale']`` lists what differs from the
    current provenance (``engines_fingerprint``, ``versions``, ...; empty: current)."""
    from .sweep import fingerprint_differences, read_npz_cache

    arrays, meta = read_npz_cache(path, "designed set", "python -m grasplib engines")
    now = set_provenance(tuple(meta.get("engines", ENGINES)))
    keyed = ("solver_fingerprint", "engines_fingerprint")  # results, within a tolerance
    meta["stale"] = [k for k in now if k not in keyed and meta.get(k) != now[k]]
    meta["stale"] += [k for k in keyed if fingerprint_differences(meta.get(k), now[k])]
    return arrays, meta


# -- convergence ----------------------------------------------------------------------------

#: The numerical variants of the convergence check: each halves or doubles one setting of an
#: engine's defaults ("stiffer contact": MuJoCo's time constant halved; pymunk's contacts are
#: rigid, its allowed overlap is halved).
VARIANTS = ("slower base", "smaller step", "less damping", "more iterations",
            "stiffer contact")
#: Variants that make a run cheaper (candidates for the designed set, checked the same way).
CHEAPER = ("faster base", "larger step")


def variant(engine: str, name: str, base: Settings | None = None) -> Settings:
    """The settings of a convergence variant (:data:`VARIANTS`, or ``'default'``)."""
    from dataclasses import replace

    s = base or DEFAULTS[engine]
    changes = {
        "default": {},
        "faster base": {"speed": 2 * s.speed},
        "larger step": {"dt": 2 * s.dt},
        "slower base": {"speed": s.speed / 2},
        "smaller step": {"dt": s.dt / 2},
        "less damping": {"damping_ratio": s.damping_ratio / 2},
        "more iterations": {"iterations": 2 * s.iterations, "noslip": 2 * s.noslip},
        "stiffer contact": ({"solref": s.solref / 2} if engine == "mujoco"
                            else {"slop": s.slop / 2}),
    }
    if name not in changes:
        raise ValueError(f"variant must be 'default' or one of {VARIANTS + CHEAPER}, got "
                         f"{name!r}")
    return replace(s, **changes[name])


def convergence_subset(n: int = 30) -> list[tuple]:
    """About ``n`` grasps of the designed set, of every kind: per pair (first contact,
    outcome) of grasplib's that an engine runs, grasps spread over their travel (shortest
    first within a kind's share)."""
    from .simulate import simulate_batch

    grasps = designed_set(optima=False)  # the subset chosen before the optima joined the set
    a = np.array([g[1:] for g in grasps])
    res = simulate_batch(a[:, 0], a[:, 1], a[:, 2], 2.0, a[:, 3], a[:, 4])
    kinds: dict[tuple[int, int], list[int]] = {}
    for i, (fc, oc) in enumerate(zip(res.first_contact, res.outcome, strict=True)):
        if fc not in (ContactKind.NONE, ContactKind.OUTSIDE):
            kinds.setdefault((int(fc), int(oc)), []).append(i)
    per = max(1, -(-n // len(kinds)))
    pick = []
    for key in sorted(kinds):
        idx = sorted(kinds[key], key=lambda i: res.y_end[i])
        take = np.unique(np.linspace(0, len(idx) - 1, min(per, len(idx))).round().astype(int))
        pick += [idx[t] for t in take]
    return [grasps[i] for i in sorted(pick)]


def _variant_task(task: tuple) -> tuple:
    i, engine, name, (design, p1, p2, k, r, x_c) = task
    e = run(engine, Finger(p1, p2, k), r, x_c, settings=variant(engine, name))
    g_stuck = _stuck_y(__import__("grasplib").simulate(Finger(p1, p2, k), r, x_c))
    return i, engine, name, _grasp_row(e, stuck=g_stuck)


def convergence(grasps: list[tuple] | None = None, engines: tuple[str, ...] = ENGINES,
                variants: tuple[str, ...] = ("default", *VARIANTS), jobs: int = 2,
                progress: bool = True) -> dict:
    """Each grasp in each engine at each variant of its settings.

    Returns ``{(engine, variant): {field: array over grasps}}`` with :data:`SET_FIELDS` and
    ``'grasps'``. A number that moves between variants is not converged: the second opinion
    reports only what stays put.
    """
    import sys
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from multiprocessing import get_context

    grasps = convergence_subset() if grasps is None else list(grasps)
    tasks = [(i, e, v, g) for i, g in enumerate(grasps) for e in engines for v in variants]
    rows: dict[tuple, dict] = {}
    t0 = time.time()

    def record(res):
        i, e, v, row = res
        rows[i, e, v] = row
        if progress:
            print(f"\rconvergence: {len(rows)} of {len(tasks)} runs, {time.time() - t0:.0f} s",
                  end="", file=sys.stderr, flush=True)

    tasks.sort(key=lambda t: -(10.0 if t[1] == "mujoco" else 1.0))
    if jobs <= 1:
        for t in tasks:
            record(_variant_task(t))
    else:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as ex:
            for fut in as_completed([ex.submit(_variant_task, t) for t in tasks]):
                record(fut.result())
    if progress:
        print(file=sys.stderr)
    out = {}
    for e in engines:
        for v in variants:
            out[e, v] = {f: np.array([rows[i, e, v][f] for i in range(len(grasps))])
                         for f in SET_FIELDS}
            out[e, v]["grasps"] = grasps
    return out


def save_convergence(result: dict, path) -> None:
    """Write a :func:`convergence` result as npz: the grasps (``design``, ``phi1``, ...),
    ``<engine>__<variant>__<field>`` arrays and ``meta`` (the provenance, the variants'
    settings)."""
    import json
    from dataclasses import asdict
    from pathlib import Path

    keys = list(result)
    grasps = result[keys[0]]["grasps"]
    engines = tuple(dict.fromkeys(e for e, _ in keys))
    arrays = {"design": np.array([g[0] for g in grasps]),
              **{k: np.array([g[j + 1] for g in grasps], dtype=float)
                 for j, k in enumerate(("phi1", "phi2", "k_ratio", "r", "x_c"))}}
    for (e, v), r in result.items():
        for f in SET_FIELDS:
            arrays[f"{e}__{v.replace(' ', '_')}__{f}"] = np.asarray(r[f])
    meta = set_provenance(engines)
    meta["variants"] = {e: {v: asdict(variant(e, v)) for ee, v in keys if ee == e}
                        for e in engines}
    arrays["meta"] = np.array(json.dumps(meta))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(path)
