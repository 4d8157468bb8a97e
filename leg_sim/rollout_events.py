"""The rollout loop's stages that watch the physics: step (with the contact interrupt) and
detect events, for any :class:`leg_sim.robot_spec.RobotSpec`.

Contact state is one Python bool per foot in a list shared by the stages (``contact``):
the foot trackers debounce it, the stepper reads it for the contact interrupt, the apex
check needs every foot off the ground. Events are recorded in an :class:`EventRecord`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import mujoco
import numpy as np

from leg_sim.ground import GroundLookup
from leg_sim.robot_spec import RobotSpec
from leg_sim.rollout_types import DIVERGENCE_WARNINGS, Event, RolloutConfig

Ground = Callable[[float], float]


class EventRecord:
    """Every :class:`Event` of a run in order (``events``) and the log labels of those not
    yet written to a log row (``pending``: the kind, plus ``:<foot>`` for a foot's event
    when the robot has several feet)."""

    def __init__(self) -> None:
        self.events: list[Event] = []
        self.pending: list[str] = []

    def record(self, event: Event, label: str) -> None:
        self.events.append(event)
        self.pending.append(label)


def initial_contact(spec: RobotSpec, cfg: RolloutConfig) -> list[bool]:
    """Per foot, whether its touch sensor reads more than ``cfg.touch_threshold`` now."""
    sd = spec.data.sensordata
    return [bool(sd[f.touch_adr] > cfg.touch_threshold) for f in spec.feet]


def make_snapshot(spec: RobotSpec) -> Callable[..., Event]:
    """``snapshot(kind, foot_pos=<first foot>, foot="")``: an :class:`Event` stamped with
    the time and state now (body x/z and velocity, the foot's x)."""
    d = spec.data
    sd = d.sensordata
    body = d.xpos[spec.body]
    first_foot = d.xpos[spec.feet[0].body]
    vx_adr, vz_adr = spec.body_vx_adr, spec.body_vz_adr

    def snapshot(kind: str, foot_pos: np.ndarray = first_foot, foot: str = "") -> Event:
        return Event(
            kind,
            float(d.time),
            float(body[0]),
            float(body[2]),
            float(foot_pos[0]),
            float(sd[vx_adr]),
            float(sd[vz_adr]),
            foot,
        )

    return snapshot


def make_stepper(
    spec: RobotSpec,
    cfg: RolloutConfig,
    contact: list[bool],
    ground_at: Ground,
    fault: Callable[[mujoco.MjModel, mujoco.MjData], None] | None,
) -> Callable[[], int]:
    """``advance()``: run the physics steps up to the next control call and return how many.

    Normally one ``mj_step(m, d, control_substeps)``. Contact interrupt: while the body
    falls and a foot off the ground is within about one control period of it, one step at
    a time until that foot's force reaches ``interrupt_force`` (the controller is then
    called early). With ``fault``, it is called before every step (steps one at a time).
    """
    m, d = spec.model, spec.data
    sd = d.sensordata
    step = mujoco.mj_step
    k = cfg.control_substeps
    irq = cfg.interrupt_force
    tick = k * float(m.opt.timestep)
    vz_adr = spec.body_vz_adr
    item = sd.item  # a Python float: arithmetic on numpy scalars is slower
    feet = [(i, f.touch_adr, d.xpos[f.body], f.radius) for i, f in enumerate(spec.feet)]

    if fault is not None:

        def advance_with_fault() -> int:
            for n in range(1, k + 1):
                fault(m, d)
                step(m, d)
                if irq and any(not contact[i] and sd[a] >= irq for i, a, _, _ in feet):
                    return n
            return k

        return advance_with_fault

    many = len(feet) > 1

    def watch(a: int, reach: float) -> int:
        """Step one at a time until the near foot's (``a``: its touch address) force, or
        with several feet any near foot's, reaches the interrupt force."""
        if many:
            near = [
                b for i, b, p, r in feet if not contact[i] and p[2] - r - ground_at(p[0]) < reach
            ]
            for n in range(1, k + 1):
                step(m, d)
                for b in near:
                    if sd[b] >= irq:
                        return n
            return k
        for n in range(1, k + 1):
            step(m, d)
            if sd[a] >= irq:
                return n
        return k

    def advance() -> int:
        vz0 = item(vz_adr)
        if irq and vz0 < 0.0:
            reach = 0.005 - 1.2 * vz0 * tick
            for i, a, p, r in feet:
                if not contact[i] and p.item(2) - r - ground_at(p.item(0)) < reach:
                    return watch(a, reach)  # contact interrupt: watch the feet every step
        step(m, d, k)
        return k

    return advance


def make_foot_tracker(
    spec: RobotSpec,
    i: int,
    cfg: RolloutConfig,
    contact: list[bool],
    snapshot: Callable[..., Event],
    record: Callable[[Event, str], None],
) -> Callable[[float], None]:
    """``track(t)``: foot ``i``'s touchdown/liftoff stream. A new contact state counts once
    it persisted ``cfg.debounce`` (s); the event is stamped where it was first seen."""
    foot = spec.feet[i]
    item = spec.data.sensordata.item
    adr, thr, debounce = foot.touch_adr, cfg.touch_threshold, cfg.debounce
    pos = spec.data.xpos[foot.body]
    tag = f":{foot.name}" if len(spec.feet) > 1 else ""
    since: float | None = None
    change: Event | None = None
    label = ""

    def track(t: float) -> None:
        nonlocal since, change, label
        # Python floats and bools (item): numpy scalars make every comparison slower.
        touch = item(adr) > thr
        if touch != contact[i]:
            if since is None:
                since = t
                kind = "touchdown" if touch else "liftoff"
                change, label = snapshot(kind, pos, foot.name), kind + tag
            if t - since >= debounce:
                contact[i] = touch
                record(change, label)
                since = None
        else:
            since = None

    return track


def geom_labels(m: mujoco.MjModel) -> list[str]:
    """Per geom id, how a hit message names it: ``the shank (geom 'shank_collision')`` for a
    geom named ``shank_collision`` (the part is the name less ``_collision``), ``the shank
    (geom 7)`` for an unnamed geom of the body ``shank``."""
    labels = []
    for g in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        if name:
            part = name.removesuffix("_collision").replace("_", " ")
            labels.append(f"the {part} (geom '{name}')")
        else:
            body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g]))
            labels.append(f"the {body or 'world'} (geom {g})")
    return labels


class ContactArrays(NamedTuple):
    """A run of contacts' geom pairs, frames and positions (one row per contact, as in
    ``MjData.contact``)."""

    geom: np.ndarray
    frame: np.ndarray
    pos: np.ndarray


def riser_hit(
    d: mujoco.MjData,
    robot_geom: Any,
    foot_geom: Any,
    riser_normal: float,
    nonfoot_collides: bool = True,
    labels: Sequence[str] | None = None,
) -> str:
    """Describe a contact that counts as hitting a riser/nosing, or '' when none: a robot
    geom that is no foot touching the world (when ``nonfoot_collides``; the message names
    the geom, by ``labels[geom id]`` (see :func:`geom_labels`) when given, and the contact's
    x in m), or a foot touching a face whose normal has ``|n_x| > riser_normal``. Only
    robot-vs-world contacts count: contacts within the robot or within the world are
    skipped. ``robot_geom``/``foot_geom``: per geom id, a bool."""
    if d.ncon == 0:
        return ""
    return contacts_hit(d.contact, robot_geom, foot_geom, riser_normal, nonfoot_collides, labels)


def contacts_hit(
    con: Any,
    robot_geom: Any,
    foot_geom: Any,
    riser_normal: float,
    nonfoot_collides: bool = True,
    labels: Sequence[str] | None = None,
) -> str:
    """:func:`riser_hit` over the contacts ``con`` (``geom``, ``frame`` and ``pos`` arrays
    with one row per contact: an ``MjData.contact`` or :class:`ContactArrays`)."""
    frame = con.frame  # each contact's normal x read as a Python float where it is needed
    for i, (g0, g1) in enumerate(con.geom.tolist()):
        if robot_geom[g0] == robot_geom[g1]:
            continue  # a self-contact or two world geoms
        if nonfoot_collides and not (foot_geom[g0] or foot_geom[g1]):
            g = g0 if robot_geom[g0] else g1
            label = labels[g] if labels is not None else f"geom {g}"
            x = float(con.pos[i, 0])
            return f"{label} touched the terrain at x = {x:.2f} m"
        nx = frame.item(i, 0)
        if abs(nx) > riser_normal:
            return f"the foot hit a riser or nosing (contact normal |n_x| = {abs(nx):.2f})"
    return ""


def contact_views(d: mujoco.MjData) -> Callable[[int], ContactArrays]:
    """``views(n)``: :class:`ContactArrays` of ``d``'s first ``n`` contacts, called with
    ``n = d.ncon``. Each count's arrays are made once: MuJoCo keeps ``d->contact`` at the
    start of ``d``'s arena (``mj_clearEfc``), so the first ``n`` contacts are always the
    same memory, while ``d.contact.frame`` and the like build new views (~2 us a call)."""
    cache: dict[int, ContactArrays] = {}

    def views(n: int) -> ContactArrays:
        v = cache.get(n)
        if v is None:
            con = d.contact
            v = cache[n] = ContactArrays(con.geom, con.frame, con.pos)
        return v

    return views


def _each(trackers: list[Callable[[float], None]]) -> Callable[[float], None]:
    def track_each(t: float) -> None:
        for track in trackers:
            track(t)

    return track_each


def make_hit_check(spec: RobotSpec, riser_normal: float) -> Callable[[int], str]:
    """``hit(ncon)`` (called with ``d.ncon`` > 0): :func:`riser_hit`'s description or ''.
    When one foot is the robot's only colliding part, the contact normals alone decide."""
    views = contact_views(spec.data)
    nonfoot = spec.nonfoot_collides
    if nonfoot or len(spec.feet) > 1:
        robot, foot = list(spec.robot_geom), list(spec.foot_geom)
        labels = geom_labels(spec.model)

        return lambda n_con: contacts_hit(views(n_con), robot, foot, riser_normal, nonfoot, labels)

    def sole_hit(n_con: int) -> str:
        fr = views(n_con).frame
        nx = abs(fr.item(0)) if n_con == 1 else float(np.abs(fr[:, 0]).max())
        if nx > riser_normal:
            return f"the foot hit a riser or nosing (contact normal |n_x| = {nx:.2f})"
        return ""

    return sole_hit


class Ending(NamedTuple):
    """How a run ends: ``status`` (one of ``STATUSES``) and ``message`` (why)."""

    status: str
    message: str


def divergence_message(warnings: np.ndarray, before: list[int], fault_injected: bool) -> str:
    """Why a run diverged: the :data:`DIVERGENCE_WARNINGS` whose counts (``warnings``, the
    ``MjData.warning.number`` array) rose above ``before``, else a state reset by MuJoCo
    (with an injected fault: a NaN or Inf state)."""
    which = [
        mujoco.mjtWarning(w).name
        for w, n in zip(DIVERGENCE_WARNINGS, before, strict=True)
        if int(warnings[int(w)]) != n
    ]
    if fault_injected and not which:
        return "the state became NaN or Inf"
    return f"MuJoCo warned {', '.join(which) or 'and reset the state'}"


def make_detector(
    spec: RobotSpec,
    cfg: RolloutConfig,
    contact: list[bool],
    ground: GroundLookup,
    end_x: float | None,
    t_end: float,
    record: EventRecord,
    fault_injected: bool = False,
) -> Callable[[float, float, int], Ending | None]:
    """``detect(t_before, t, calls)`` after the steps of control call number ``calls``
    (from ``t_before`` to ``t``, s): record the events of this control period and return the
    (status, message) that ends the run, or None to go on.

    ``ground``: the sampled ground; ``end_x``: the course end (m, None: no end); ``t_end``:
    the time (s) the run times out at. Order: divergence (MuJoCo reset the state, or a
    divergence warning, polled every 8 calls), touchdown/liftoff per foot, apex (no foot
    down, body vz crosses 0 downward), ``hit_riser``, ``fell``, ``completed``, ``timeout``.
    """
    d = spec.data
    sd = d.sensordata
    snapshot = make_snapshot(spec)
    put = record.record
    feet = range(len(spec.feet))
    trackers = [make_foot_tracker(spec, i, cfg, contact, snapshot, put) for i in feet]
    track_feet = trackers[0] if len(trackers) == 1 else _each(trackers)
    hit_check = make_hit_check(spec, cfg.riser_normal)
    ground_at = ground.at
    x_end = float("inf") if end_x is None else end_x
    fall_height = cfg.fall_height
    fall_above = ground.highest + fall_height  # no fall possible above this body z
    fell = f"the {spec.body_name} dropped below {fall_height:g} m above the ground"
    body = d.xpos[spec.body]
    vz_adr = spec.body_vz_adr
    wnum = d.warning.number
    w0, w1, w2, w3 = (int(w) for w in DIVERGENCE_WARNINGS)
    warn0 = [int(wnum[w]) for w in (w0, w1, w2, w3)]
    warn0_sum = sum(warn0)
    vz_prev = float(sd[vz_adr])
    item = sd.item

    def detect(t_before: float, t: float, calls: int) -> Ending | None:
        nonlocal vz_prev
        # MuJoCo resets the state after a bad-state warning (time jumps back).
        if t < t_before or (
            not calls & 7 and wnum[w0] + wnum[w1] + wnum[w2] + wnum[w3] != warn0_sum
        ):
            return Ending("diverged", divergence_message(wnum, warn0, fault_injected))
        track_feet(t)
        vz = item(vz_adr)
        if vz_prev > 0.0 >= vz and True not in contact:
            put(snapshot("apex"), "apex")
        vz_prev = vz
        n_con = d.ncon
        if n_con:
            hit = hit_check(n_con)
            if hit:
                put(snapshot("hit_riser"), "hit_riser")
                return Ending("hit_riser", hit)
        x, _, z = body.tolist()
        if z < fall_above and z - ground_at(x) < fall_height:
            put(snapshot("fell"), "fell")
            return Ending("fell", fell)
        if x >= x_end:
            put(snapshot("completed"), "completed")
            return Ending("completed", f"reached the course end x = {end_x:g} m")
        if t >= t_end:
            put(snapshot("timeout"), "timeout")
            return Ending("timeout", f"max_time {cfg.max_time:g} s reached")
        return None

    return detect
