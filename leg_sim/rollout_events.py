"""The rollout loop's stage that watches the physics: detect events, for any
:class:`leg_sim.robot_spec.RobotSpec` (the steps themselves: :mod:`leg_sim.rollout_stepper`).

Contact state is one row per foot in an array shared by the stages (:func:`foot_trackers`;
column ``F_CONTACT`` 1.0 while the foot is down): the detector's compiled checks
(:func:`leg_sim.rollout_kernels.detect_period`) debounce it, the stepper reads it for the
contact interrupt, the apex check needs every foot off the ground. Events are recorded in
an :class:`EventRecord`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import mujoco
import numpy as np

from leg_sim import rollout_kernels as K
from leg_sim.ground import GroundLookup
from leg_sim.robot_spec import RobotSpec
from leg_sim.rollout_kernels import detect_period
from leg_sim.rollout_types import DIVERGENCE_WARNINGS, Event, RolloutConfig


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


def foot_trackers(spec: RobotSpec, cfg: RolloutConfig) -> np.ndarray:
    """The feet's tracker rows (:data:`leg_sim.rollout_kernels.FOOT_COLUMNS` columns, no
    change pending): ``F_CONTACT`` 1.0 where the foot's touch sensor reads more than
    ``cfg.touch_threshold`` now; ``F_RADIUS`` the sole's radius (m)."""
    if len(spec.feet) > K.MAX_FEET:
        raise ValueError(f"the rollout tracks at most {K.MAX_FEET} feet.")
    sd = spec.data.sensordata
    feet = np.zeros((len(spec.feet), K.FOOT_COLUMNS))
    down = [sd[f.touch_adr] > cfg.touch_threshold for f in spec.feet]
    feet[:, K.F_CONTACT] = [1.0 if f else 0.0 for f in down]
    feet[:, K.F_RADIUS] = [f.radius for f in spec.feet]
    return feet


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


def _detector_ids(spec: RobotSpec, warn0_sum: int) -> np.ndarray:
    """:func:`~leg_sim.rollout_kernels.detect_period`'s integer ids for ``spec`` (its
    ``I_*`` slots)."""
    feet = [v for f in spec.feet for v in (f.touch_adr, f.body)]
    pairs = spec.nonfoot_collides or len(spec.feet) > 1  # else one foot's normals decide
    return np.array(
        [spec.body, spec.body_vx_adr, spec.body_vz_adr, int(spec.nonfoot_collides), int(pairs),
         *(int(w) for w in DIVERGENCE_WARNINGS), warn0_sum, len(spec.feet), *feet],
        dtype=np.int64,
    )  # fmt: skip


def _detector_state(
    spec: RobotSpec, cfg: RolloutConfig, ground: GroundLookup, end_x: float | None, t_end: float
) -> np.ndarray:
    """:func:`~leg_sim.rollout_kernels.detect_period`'s float state at the start (``S_*``
    slots): ``ground`` the sampled ground, ``end_x`` (m) the course end or None, ``t_end``
    (s) the timeout."""
    st = np.zeros(K.N_DETECT_STATE)
    st[K.S_VZ] = spec.data.sensordata[spec.body_vz_adr]
    st[K.S_THR], st[K.S_DEBOUNCE] = cfg.touch_threshold, cfg.debounce
    st[K.S_RISER] = cfg.riser_normal
    st[K.S_FALL_ABOVE] = ground.highest + cfg.fall_height  # no fall possible above this z
    st[K.S_FALL_HEIGHT] = cfg.fall_height
    st[K.S_X_END] = math.inf if end_x is None else end_x
    st[K.S_T_END] = t_end
    st[K.S_IRQ] = cfg.interrupt_force
    st[K.S_TICK] = cfg.control_substeps * float(spec.model.opt.timestep)
    st[K.S_X_LO], st[K.S_INV_DX] = ground.x_lo, ground.inv_dx
    return st


def _make_tail(
    spec: RobotSpec,
    cfg: RolloutConfig,
    ground: GroundLookup,
    end_x: float | None,
    t_end: float,
    put: Callable[[Event, str], None],
    snapshot: Callable[..., Event],
) -> Callable[[float], Ending | None]:
    """``tail(t)``: whether the body fell (lower than ``cfg.fall_height`` above the sampled
    ``ground`` under it), reached the course end ``end_x`` (m, None: none) or timed out (``t`` s at
    least ``t_end``), in that order; records the event."""
    fall_height = cfg.fall_height
    ground_at = ground.at
    fall_above = ground.highest + fall_height  # no fall possible above this body z
    x_end = math.inf if end_x is None else end_x
    fell = f"the {spec.body_name} dropped below {fall_height:g} m above the ground"
    body = spec.data.xpos[spec.body]

    def tail(t: float) -> Ending | None:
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

    return tail


def make_detector(
    spec: RobotSpec,
    cfg: RolloutConfig,
    feet: np.ndarray,
    ground: GroundLookup,
    end_x: float | None,
    t_end: float,
    record: EventRecord,
    near: list[int],
    fault_injected: bool = False,
) -> Callable[[float, float, int], Ending | None]:
    """``detect(t_before, t, calls)`` after the steps of control call number ``calls``
    (from ``t_before`` to ``t``, s): record the events of this control period and return the
    (status, message) that ends the run, or None to go on.

    ``feet``: the foot trackers (:func:`foot_trackers`, updated); ``ground``: the sampled
    ground; ``end_x``: the course end (m, None: no end); ``t_end``: the time (s) the run
    times out at; ``near[0]``: set to the feet the next period's steps watch (for
    :func:`leg_sim.rollout_stepper.make_stepper`), now and after each period. Order:
    divergence (MuJoCo reset the state, or a divergence warning, polled every 8 calls),
    touchdown/liftoff per foot (a new contact state counts once it persisted
    ``cfg.debounce``; the event is stamped where it was first seen), apex (no foot down,
    body vz crosses 0 downward), ``hit_riser``, ``fell``, ``completed``, ``timeout``. The
    checks run compiled (:func:`~leg_sim.rollout_kernels.detect_period`); the events and
    messages are made here.
    """
    d = spec.data
    sd, xpos = d.sensordata, d.xpos
    snapshot = make_snapshot(spec)
    put = record.record
    views = contact_views(d)
    labels = geom_labels(spec.model)
    tags = [(f.name, f":{f.name}" if len(spec.feet) > 1 else "") for f in spec.feet]
    flags = zip(spec.robot_geom, spec.foot_geom, strict=True)
    geoms = np.array([K.G_ROBOT * r + K.G_FOOT * f for r, f in flags], dtype=np.int8)
    tail = _make_tail(spec, cfg, ground, end_x, t_end, put, snapshot)
    wnum = d.warning.number
    warn0 = [int(wnum[int(w)]) for w in DIVERGENCE_WARNINGS]
    ids = _detector_ids(spec, sum(warn0))
    st = _detector_state(spec, cfg, ground, end_x, t_end)

    def hit_message() -> str:
        if st[K.S_HIT_KIND] == 1.0:
            x = float(views(d.ncon).pos[int(st[K.S_HIT_CONTACT]), 0])
            return f"{labels[int(st[K.S_HIT_VALUE])]} touched the terrain at x = {x:.2f} m"
        nx = float(st[K.S_HIT_VALUE])
        return f"the foot hit a riser or nosing (contact normal |n_x| = {nx:.2f})"

    def events(code: int, t: float) -> Ending | None:
        """The events and the ending of a period whose checks returned ``code``."""
        if code & K.DIVERGED:
            return Ending("diverged", divergence_message(wnum, warn0, fault_injected))
        for i, (name, tag) in enumerate(tags):
            if code >> i & 1:
                row = feet[i].tolist()
                kind = "touchdown" if row[K.F_CONTACT] else "liftoff"
                put(Event(kind, *row[K.F_SNAP : K.F_SNAP + 6], name), kind + tag)
        if code & K.APEX:
            put(snapshot("apex"), "apex")
        if code & K.HIT:
            put(snapshot("hit_riser"), "hit_riser")
            return Ending("hit_riser", hit_message())
        return tail(t) if code & K.TAIL else None

    samples = ground.samples
    near[0] = K.near_feet(sd, xpos, feet, st, ids, samples)
    shift, mask = K.NEAR_SHIFT, K.EVENTS

    def detect(t_before: float, t: float, calls: int) -> Ending | None:
        con = views(d.ncon)
        code = detect_period(t_before, t, calls, sd, xpos, wnum, feet, st, ids, con.geom,
                             con.frame, geoms, samples)  # fmt: skip
        near[0] = code >> shift
        return events(code, t) if code & mask else None

    return detect
