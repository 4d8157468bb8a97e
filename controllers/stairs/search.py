"""The compiled stairs foothold search of the planner (:mod:`controllers.stairs.planner`).

:func:`stair_search` lists, in one compiled call, every foothold on a level tread ahead
of an apex, the touchdown angle that reaches it, the apex targets after it, the foothold
check, the stance energy (the secant of :mod:`controllers.stairs.kernels`), the thrust's
need and limit (:mod:`controllers.stairs.energy`) and the score, lower being better;
with a ``bound`` only candidates that can still be among the ``keep`` best are scored.
Its Python source, run as is (``stair_search.py_func``), is the reference the tests
compare the compiled search with.

Ground heights come from :mod:`controllers.stairs.map_queries`. Where the table does not
know a height (a cell neither level nor a clean step, or a point on a sample) the search
stops with :data:`NEEDS_MAP` and the points it needs; the planner asks the map for them
(:meth:`TerrainMap.learn`) and searches again. Units: m, m/s, rad, J.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from controllers.stairs import energy as en
from controllers.stairs import map_queries as mq
from controllers.stairs.kernels import alpha_for_foot, energy_secant_from_bottom
from leg_sim.templates.slip import (
    R_BOTTOM_LENGTH,
    R_FOOT_X,
    R_LIFTOFF_X,
    R_REST_LENGTH_CHANGE,
    R_SPEED,
    RESULT_FIELDS,
    apex_map_bottom,
)

#: Status of :func:`stair_search`: all candidates found.
DONE = 0
#: Heights only the map knows are needed (the points are returned): ask it, search again.
NEEDS_MAP = 1

#: Columns of the candidate table, then the template kernel's result
#: (:data:`leg_sim.templates.slip.RESULT_FIELDS`, read with ``apex_result``).
SCORE, FOOT_X, ALPHA, GROUND, LEVEL, APEX_TARGET, ENERGY, RESULT = range(8)
N_COLUMNS = RESULT + len(RESULT_FIELDS)

#: The planner's entries of the parameter array, after :data:`energy.ENERGY_PARAMS`.
SEARCH_PARAMS = (
    "target_apex",
    "nosing_margin",
    "leg_clearance",
    "reach",
    "alpha_min",
    "alpha_max",
    "next_rise_span",
    "approach_span",
    "approach_reserve",
    "preferred_margin",
    "preferred_weight",
    "foot_radius",
    "shank_radius",
    "sweep_margin",
)
(
    P_TARGET_APEX,
    P_NOSING_MARGIN,
    P_LEG_CLEARANCE,
    P_REACH,
    P_ALPHA_MIN,
    P_ALPHA_MAX,
    P_NEXT_RISE_SPAN,
    P_APPROACH_SPAN,
    P_APPROACH_RESERVE,
    P_PREFERRED_MARGIN,
    P_PREFERRED_WEIGHT,
    P_FOOT_RADIUS,
    P_SHANK_RADIUS,
    P_SWEEP_MARGIN,
) = range(len(en.ENERGY_PARAMS), len(en.ENERGY_PARAMS) + len(SEARCH_PARAMS))
#: Spacing (m) of the height samples ahead of the apex that find the level treads, and
#: the first one's distance ahead (m).
SAMPLE_SPACING = 0.005
SAMPLE_START = 0.02
#: Spacing (m) of the footholds tried on a tread (fine, coarse).
FINE_STEP = 0.01
COARSE_STEP = 0.03
#: Height samples (after the foothold) that find the rise ahead of it.
RISE_SAMPLES = 8


def search_params(energy_params: np.ndarray, **values: float) -> np.ndarray:
    """The parameter array of :func:`stair_search`: the energy model's array, then one
    keyword per :data:`SEARCH_PARAMS` entry (SI units)."""
    if set(values) != set(SEARCH_PARAMS):
        raise ValueError(f"search parameters: expected {SEARCH_PARAMS}, got {sorted(values)}")
    return np.concatenate([energy_params, [float(values[k]) for k in SEARCH_PARAMS]])


@njit(cache=True)
def grid(start, stop, step):
    """Points ``start + i step`` (m) below ``stop``."""
    n = max(int(math.ceil((stop - start) / step)), 0)
    out = np.empty(n)
    for i in range(n):
        out[i] = start + i * step
    return out


@njit(cache=True)
def _note(missing, n_missing, x):
    """Add ``x`` to the points the map must answer; the grown buffer and count."""
    if n_missing == missing.size:
        big = np.empty(max(8, 2 * missing.size))
        big[:n_missing] = missing[:n_missing]
        missing = big
    missing[n_missing] = x
    return missing, n_missing + 1


@njit(cache=True)
def _ground_at(x, t_table, step_index, steps, known_x, known_h):
    """(known, height m) at ``x`` from the table, else from the points the map answered."""
    ok, h = mq.table_height(x, t_table, step_index, steps)
    if ok:
        return ok, h
    return mq.known_height(x, known_x, known_h)


@njit(cache=True)
def rise_points(xf, p):
    """The points (m) whose heights set the rise after a foothold ``xf`` (m): the next-rise
    span's end and RISE_SAMPLES - 1 samples from ``xf``, then the ground 0.3 m behind."""
    xe = xf + p[P_NEXT_RISE_SPAN]
    sk = (xe - xf) / (RISE_SAMPLES - 1)
    out = np.empty(RISE_SAMPLES + 1)
    out[0] = xe
    for k in range(RISE_SAMPLES - 1):
        out[k + 1] = k * sk + xf
    out[RISE_SAMPLES] = xf - 0.3
    return out


@njit(cache=True)
def rise_after(xf, lvl, p, t_table, run_end, step_index, steps, known_x, known_h, edges, sides):
    """(known, rise m, just stepped down) of a foothold ``xf`` on level ``lvl`` (m): the
    highest ground over the next-rise span above ``lvl`` (or the rise of the stairs
    ahead, approaching them), and whether ground 0.3 m behind is higher; known False
    when a height of :func:`rise_points` only the map knows."""
    xe = xf + p[P_NEXT_RISE_SPAN]
    level, top = mq.level_between(xf, xe, t_table, run_end)
    known = True
    if not level:
        points = rise_points(xf, p)
        for q in range(RISE_SAMPLES):  # the span's end first, then the samples from xf
            ok, hq = mq.table_height(points[q], t_table, step_index, steps)
            if not ok:
                ok, hq = mq.known_height(points[q], known_x, known_h)
            known = known and ok
            top = hq if q == 0 else max(top, hq)
    approach = mq.approach_rise(xf, edges, sides, p[P_APPROACH_SPAN], p[P_APPROACH_RESERVE])
    rise = max(max(0.0, top - lvl), approach)
    ok, behind = mq.table_height(xf - 0.3, t_table, step_index, steps)
    if not ok:
        ok, behind = mq.known_height(xf - 0.3, known_x, known_h)
    return known and ok, rise, behind > lvl + 1e-6


@njit(cache=True)
def edge_cost(dist, p):
    """The score's term for a foothold ``dist`` (m) off the nearest edge: 3 per m closer
    than 0.1 m, plus ``preferred_weight`` per m inside the preferred margin when that is
    wider than the nosing margin (a noisy state estimate: the tread's middle is safer)."""
    cost = 3.0 * max(0.0, 0.1 - dist)
    if p[P_PREFERRED_MARGIN] > p[P_NOSING_MARGIN]:
        cost += p[P_PREFERRED_WEIGHT] * max(0.0, p[P_PREFERRED_MARGIN] - dist)
    return cost


@njit(cache=True)
def _score(speed, fit_speed, vt, v, edge, need, lim, yt, ta):
    """The candidate's score (lower is better): next speed near the target ``vt`` and not
    far from this one ``v`` (m/s), the foothold away from the edges (``edge``: its
    :func:`edge_cost`), the thrust's ``need`` well within its limit ``lim`` (J), a low apex
    target ``yt`` (m)."""
    return (
        abs(speed + fit_speed - vt)
        + edge
        + 0.5 * max(0.0, abs(need) / max(lim, 1e-9) - 0.5)
        + 0.3 * max(0.0, yt - ta)
        + 1.0 * max(0.0, abs(speed + fit_speed - v) - 0.15)
    )


@njit(cache=True)
def _keep_score(kept, n_kept, keep, score, bound):
    """Insert ``score`` into ``kept``, the ``keep`` least scores so far (ascending); the new
    count and the bound (the ``keep``-th least score once there are ``keep``)."""
    if n_kept < keep:
        j = n_kept
        n_kept += 1
    elif score < kept[keep - 1]:
        j = keep - 1
    else:
        return n_kept, bound
    while j > 0 and kept[j - 1] > score:
        kept[j] = kept[j - 1]
        j -= 1
    kept[j] = score
    if n_kept == keep:
        bound = min(bound, kept[keep - 1])
    return n_kept, bound


@njit(cache=True)
def _push(buf, n, row):
    if n == buf.shape[0]:
        big = np.empty((2 * n, buf.shape[1]))
        big[:n] = buf
        buf = big
    buf[n] = row
    return buf


@njit(cache=True)
def tread_samples(x, p, t_table, step_index, steps, known_x, known_h):
    """(sample points, heights, missing points) ahead of the apex ``x`` (m) over the
    reach: the missing points are those only the map knows (their heights NaN)."""
    xs = grid(x + SAMPLE_START, x + p[P_REACH], SAMPLE_SPACING)
    hs = np.empty(xs.size)
    all_known = True
    for j in range(xs.size):
        ok, h = mq.table_height(xs[j], t_table, step_index, steps)
        hs[j] = h
        all_known = all_known and ok
    if all_known:  # the common case, kept apart: this loop is the search's hottest
        return xs, hs, hs[:0]
    missing = np.empty(8)
    n_missing = 0
    for j in range(xs.size):
        if math.isnan(hs[j]):  # (table_height's answer where it cannot tell)
            ok, hs[j] = mq.known_height(xs[j], known_x, known_h)
            if not ok:
                missing, n_missing = _note(missing, n_missing, xs[j])
    return xs, hs, missing[:n_missing]


@njit(cache=True, inline="always")
def _foothold_rows(xf, lvl, a, dist, q, p, opts, bounded, keep, kept, st, buf, row, edges, sides):
    """Score the apex targets ``opts`` (m over the nominal apex plus the rise, in ``q``) of
    the foothold ``xf`` on level ``lvl`` (m) reached at angle ``a`` (rad), ``dist`` (m) off
    the nearest edge, adding a row to ``buf`` per candidate the thrust can power. ``q``:
    (x, y, v, base, energy share, target speed, fit height, fit speed, rise); ``st``: the
    counts (rows, kept scores) and the bound (float array, updated); ``edges``/``sides``:
    the stair edges (a step whose stance sweeps the leg onto the nosing ahead,
    :func:`map_queries.sweep_clearance`, is no candidate; one within the sweep margin
    scores ``preferred_weight`` per m inside it); returns ``buf``."""
    y, v, base, share, vt = q[1], q[2], q[3], q[4], q[5]
    fit_height, fit_speed, rise = q[6], q[7], q[8]
    ta = p[P_TARGET_APEX]
    h = lvl - base
    parts = en.energy_estimate(y, v, a, h, p)
    edge_term = edge_cost(dist, p)
    have_bottom = False  # flight + compression of this foothold, once for all options
    # (a placeholder of the right type for numba: y0 <= 0 returns at once)
    bottom = apex_map_bottom(-1.0, 0.0, a, h, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    for dy in opts:
        yt = ta + rise + dy
        if math.isfinite(share) and not en.energy_estimate_ok(y, h, yt, parts, p):
            continue
        if bounded and edge_term + 0.3 * max(0.0, yt - ta) >= st[2]:
            continue
        if not have_bottom:
            bottom = apex_map_bottom(
                y, v, a, h, p[en.P_TP_STIFFNESS], p[en.P_TP_MASS], p[en.P_TP_REST_LENGTH],
                p[en.P_TP_GRAVITY], p[en.P_DT], p[en.P_TMAX],
            )  # fmt: skip
            have_bottom = True
        found, e, r = energy_secant_from_bottom(
            bottom, y, v, h, yt - fit_height, p[en.P_TP_STIFFNESS], p[en.P_TP_MASS],
            p[en.P_TP_REST_LENGTH], p[en.P_TP_GRAVITY], p[en.P_DT], p[en.P_TMAX],
        )  # fmt: skip
        if not found:
            continue
        need, lim = en.stance_need(y, v, a, h, e, r[R_BOTTOM_LENGTH], p)
        if abs(need) > share * lim:
            continue
        sweep = mq.sweep_clearance(
            xf, lvl, r[R_LIFTOFF_X] - r[R_FOOT_X], p[en.P_LEG_L0] + r[R_REST_LENGTH_CHANGE],
            edges, sides, p[P_FOOT_RADIUS], p[P_SHANK_RADIUS],
        )  # fmt: skip
        if sweep < 0.0:
            continue  # the shank meets the nosing even on the foothold as planned
        score = _score(r[R_SPEED], fit_speed, vt, v, edge_term, need, lim, yt, ta)
        # A foot landing the sweep margin nearer the riser would meet its nosing.
        score += p[P_PREFERRED_WEIGHT] * max(0.0, p[P_SWEEP_MARGIN] - sweep)
        if math.isnan(score):
            continue  # a template step without a speed is no candidate
        if bounded:
            if keep == 1:
                st[2] = min(st[2], score)
            else:
                n_kept, st[2] = _keep_score(kept, int(st[1]), keep, score, st[2])
                st[1] = n_kept
        row[SCORE], row[FOOT_X], row[ALPHA], row[GROUND] = score, xf, a, h
        row[LEVEL], row[APEX_TARGET], row[ENERGY] = lvl, yt, e
        for k in range(len(r)):
            row[RESULT + k] = r[k]
        buf = _push(buf, int(st[0]), row)
        st[0] += 1
    return buf


@njit(cache=True)
def stair_search(x, y, v, base, fine, energy_share, bounded, bound, keep, vt, fit_height,
                 fit_speed, p, opts_up, opts_down, t_table, run_end, step_index, steps,
                 known_x, known_h, edges, sides):  # fmt: skip
    """The stairs candidates from the apex (``x``, ``y`` m above ``base``, ``v`` m/s), in
    the order found. ``fine``: footholds every FINE_STEP, else COARSE_STEP; ``energy_share``:
    the share of the thrust's limit a plan may use (inf: any, and no cheap estimate);
    ``bounded``: only the ``keep`` least scores below ``bound`` matter (candidates whose
    edge and apex terms alone, a lower bound of the score, reach the bound are skipped,
    and it falls to the ``keep``-th least score found); ``vt``: the target speed (m/s);
    ``fit_height``/``fit_speed``: the residual fit's offsets (m, m/s); ``p``:
    :func:`search_params`; ``opts_up``/``opts_down``: the apex options (m) up and after
    stepping down; the rest: :class:`controllers.stairs.terrain_map.SearchTerrain`.
    Returns (status :data:`DONE` or :data:`NEEDS_MAP`, candidate table (n, N_COLUMNS),
    final bound, the points only the map knows)."""
    xs, hs, missing = tread_samples(x, p, t_table, step_index, steps, known_x, known_h)
    row = np.empty(N_COLUMNS)
    buf = np.empty((16, N_COLUMNS))
    if missing.size:
        return NEEDS_MAP, buf[:0], bound, missing
    grav, l0 = p[en.P_TP_GRAVITY], p[en.P_TP_REST_LENGTH]
    margin, a_min, a_max = p[P_NOSING_MARGIN], p[P_ALPHA_MIN], p[P_ALPHA_MAX]
    q = np.array([x, y, v, base, energy_share, vt, fit_height, fit_speed, 0.0])
    st = np.array([0.0, 0.0, bound])  # rows, kept scores, bound
    kept = np.empty(max(keep, 1))
    flat = np.zeros(1)
    missing, n_missing = hs[:0], 0  # grown when a point only the map knows is met
    step = FINE_STEP if fine else COARSE_STEP
    last = xs.size - 1
    a_i = 0
    for j in range(xs.size):
        if j < last and not abs(hs[j + 1] - hs[j]) > 1e-6:
            continue
        b_i = j  # the level run a_i..b_i ends here
        lvl = hs[a_i]
        lo = xs[a_i] + (margin if a_i > 0 else 0.0)
        hi = xs[b_i] - (margin if b_i < last else 0.0)
        a_i = j + 1
        rel = y - (lvl - base)
        if hi < lo or rel <= 0.0:
            continue
        # Offsets at the angle limits: the offset falls with the angle, so a foothold
        # outside them gives no angle in range.
        d_near = v * math.sqrt(max(2.0 * (rel - l0 * math.sin(a_max)) / grav, 0.0))
        d_near += l0 * math.cos(a_max)
        d_far = v * math.sqrt(max(2.0 * (rel - l0 * math.sin(a_min)) / grav, 0.0))
        d_far += l0 * math.cos(a_min)
        for xf in grid(lo, hi + 1e-9, step):
            d = xf - x
            if not d_near - 1e-9 <= d <= d_far + 1e-9:
                continue
            dist = mq.edge_distance(xf, edges) if edges.size else 1.0
            edge_term = edge_cost(dist, p)
            if bounded and edge_term >= st[2]:
                continue
            known, rise, down = rise_after(
                xf, lvl, p, t_table, run_end, step_index, steps, known_x, known_h, edges, sides
            )
            if not known:  # ask the map; the search runs again with its answers
                for xq in rise_points(xf, p):
                    if not _ground_at(xq, t_table, step_index, steps, known_x, known_h)[0]:
                        missing, n_missing = _note(missing, n_missing, xq)
                continue
            opts = opts_up if rise > 0.0 else (opts_down if down else flat)
            yt0 = p[P_TARGET_APEX] + rise + opts[0]
            if bounded and edge_term + 0.3 * max(0.0, yt0 - p[P_TARGET_APEX]) >= st[2]:
                continue
            a = alpha_for_foot(grav, l0, rel, v, d)
            if not (math.isfinite(a) and a_min < a < a_max):
                continue
            if not mq.foothold_ok(
                xf, a, lvl, x, y + base, v, edges, sides, margin, p[P_LEG_CLEARANCE],
                p[en.P_LEG_L0], p[en.P_LEG_GRAVITY],
            ):  # fmt: skip
                continue
            q[8] = rise
            buf = _foothold_rows(xf, lvl, a, dist, q, p, opts, bounded, keep, kept, st, buf,
                                 row, edges, sides)  # fmt: skip
    if n_missing:
        return NEEDS_MAP, buf[:0], bound, missing[:n_missing]
    return DONE, buf[: int(st[0])], st[2], missing[:0]
