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
sliding contacts hop, touching in only some of the steps), the contact point is their
impulse-weighted mean, put on the circle of radius ``r`` along the ray from its centre.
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
* contacts on both links, not both at joint 2: two-point contact; so is a contact on link 1
  alone right after one on link 2 or the tip (the last row with a contact): grasplib's
  contact reaches link 1 from link 2 only through ``joint2``, and a row without it is one in
  which link 2 hopped off (MuJoCo's sliding contacts touch in only some of the steps; at the
  default settings a sliding link-2 contact misses 3-5 % of the rows);
* no contact: ``'none'`` (a row grasplib never has: it jumps over a separation).

The peak force is the largest resultant over the rows, except that in a row that ends the
grasp by a new contact (two-point contact, link-1 contact) only the links that touched in the
row before count: grasplib decides at the onset of that contact, where its force is zero, and
the engine's onset is an impact spread over one interval. The peak "after breakaway" leaves
the ``tip_stick`` rows out (as ``Grasp.max_force_free``).

The outcome comes from grasplib's own rules (:mod:`grasplib.contact`), called on the engine's
state at the engine's decision moment, in grasplib's order of precedence (the deflection limit
before two-point contact before link-1 contact): :func:`~grasplib.contact.at_limit`
(``Options.limit``) -> ``deflection_limit``; two-point contact ->
:func:`~grasplib.contact.encloses` with the tip (``Options.enclosure``) -> ``enveloping`` or
``not_enveloping``; a contact on link 1 alone -> :func:`~grasplib.contact.wrap_test`
(``Options.link1``) -> ``link1_wrap`` or ``link1_wrap_failed`` (with ``link1='repeat'`` the
travel goes on while it fails); a tip contact with the object's centre on the outer side of
link 2's line -> ``slid_off`` (grasplib's slid-off event); any other touching link with the
centre on its outer side -> ``outside``; no contact for ``Settings.lost_dy`` with the finger
back within 0.5 degrees of rest and no contact left below
(:func:`~grasplib.geometry.first_contact` with ``below``) -> ``escaped`` (while a contact is
left below, the travel goes on and the engine meets it); a resultant beyond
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
from .codes import Case, ContactKind, Event, Outcome
from .geometry import Finger, first_contact, series_stiffness
from .simulate import SUCCESS_OUTCOMES, History, Options

__all__ = ["ENGINES", "Settings", "PYMUNK", "MUJOCO", "DEFAULTS", "EngineGrasp", "run",
           "run_pymunk", "run_mujoco", "read_case", "versions"]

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
        Time (s) over which the base speed rises linearly from 0 to ``speed``.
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
        row's interval reads as stuck.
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
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        if self.ramp < 0 or self.damping_ratio < 0 or self.link_radius < 0:
            raise ValueError("ramp, damping_ratio and link_radius must be >= 0")
        if self.base not in ("slide", "mocap"):
            raise ValueError(f"base must be 'slide' or 'mocap', got {self.base!r}")
        if self.speed * self.dt >= self.record_dy:
            raise ValueError("one step must move the base less than record_dy")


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
    """What the drive loop needs of an engine: ``advance(n)`` steps while summing, per link,
    the contact impulse on the finger (``imp``, world frame), the impulse-weighted contact point
    (``pimp``, with the weights in ``wimp``) and the steps in contact (``hits``); the base
    travel ``y``, the absolute link angles ``q1, q2`` and ``ok`` (a finite state)."""

    imp: np.ndarray
    pimp: np.ndarray
    wimp: np.ndarray
    hits: np.ndarray

    def reset_sums(self) -> None:
        self.imp = np.zeros((2, 2))
        self.pimp = np.zeros((2, 2))
        self.wimp = np.zeros(2)
        self.hits = np.zeros(2, dtype=int)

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
        j = -arb.total_impulse  # on the link
        pts = arb.contact_point_set.points
        if not pts:
            return
        w = math.hypot(j.x, j.y)
        px = sum(0.5 * (p.point_a.x + p.point_b.x) for p in pts) / len(pts)
        py = sum(0.5 * (p.point_a.y + p.point_b.y) for p in pts) / len(pts)
        self.imp[i] += (j.x, j.y)
        self.pimp[i] += (w * px, w * py)
        self.wimp[i] += w
        self.hits[i] += 1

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
            geom, frame, pos, adr = con.geom, con.frame, con.pos, con.efc_address
            for k in range(nc):
                a, b = geom[k]
                i = link_of.get((int(a), int(b)), -1)
                j = adr[k]  # the contact's force in its frame: normal, two tangents
                if i < 0 or j < 0:  # not a link's contact, or not in the solver
                    continue
                fw = ef[j] * frame[k, 0:3] + ef[j + 1] * frame[k, 3:6] + ef[j + 2] * frame[k, 6:9]
                if b == self.obj:  # the force acts on geom2 (along the normal from geom1)
                    fw = -fw
                w = math.hypot(fw[0], fw[1]) * dt
                self.imp[i] += fw[:2] * dt
                self.pimp[i] += w * pos[k, :2]
                self.wimp[i] += w
                self.hits[i] += 1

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
        return Case.JOINT2.label if all(at_j2) else "two_point"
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
    if engine not in _MODELS:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if not isinstance(finger, Finger):
        raise TypeError("finger must be a grasplib.Finger")
    s = settings or DEFAULTS[engine]
    opts = options or Options()
    r, x_c = float(r), float(x_c)
    if not (0.0 < r and x_c >= 0.0) or r <= s.link_radius:
        raise ValueError("need r > link_radius and x_c >= 0")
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
        f_link = model.imp / (n_per * s.dt)
        fx, fy = f_link.sum(axis=0)
        touch = (bool(model.hits[0]), bool(model.hits[1]))
        w = model.wimp.sum()
        if w > 0:
            px, py = model.pimp.sum(axis=0) / w
            py -= y  # robot frame
            d = math.hypot(px - x_c, py - cy)
            px, py = x_c + r * (px - x_c) / d, cy + r * (py - cy) / d
        else:
            px = py = math.nan
        if prev_tip_world is None:
            slip = 0.0
        else:
            dy = max(y - y_before, 1e-300)
            slip = math.hypot(tip_world[0] - prev_tip_world[0],
                              tip_world[1] - prev_tip_world[1]) / dy
        prev_tip_world = tip_world
        feet = (_foot(0.0, 0.0, q1, x_c, cy), _foot(j2x, j2y, q2, x_c, cy))
        case = read_case(touch, feet, slip, s.knife, s.stick)
        if case == Case.LINK1.label and last_case in _ON_LINK2:
            case = "two_point"  # link 2 hopped off for this interval (see the docstring)
        rows.append((y, q1, q2, px, py, *f_link.ravel(), *touch, tx, ty, *tip_world))
        cases.append(case)
        if not all(math.isfinite(v) for v in (y, q1, q2, fx, fy)):
            outcome = Outcome.SOLVER_FAILURE
            break
        if case != NONE_CASE:
            y_lost = None
            last_case = case
            if first is None:
                first = case
        f_r = math.hypot(fx, fy) / kt
        if C.at_limit(q1, q2, 1.0, face):
            outcome, ev = Outcome.DEFLECTION_LIMIT, Event.LIMIT
        elif touch[1] and case in _TIP and _inner(j2x, j2y, q2, x_c, cy) <= 0.0:
            outcome, ev = Outcome.SLID_OFF, Event.SLID_OFF
        elif ((touch[0] and _inner(0.0, 0.0, q1, x_c, cy) <= 0.0)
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
    if outcome in _NEW_CONTACT and y.size > 1:
        w1, w2 = t1[-2] > 0, t2[-2] > 0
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

