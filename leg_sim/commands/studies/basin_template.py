"""The template deadbeat's basin beside the anchor's, their areas, and what costs the gap.

The template is the SLIP fitted to the leg (:func:`controllers.hopper.template_fit.slip_params_for`)
under the one-step running deadbeat (:func:`controllers.deadbeat.running.running_deadbeat`),
its next apex taken from its own map, hop after hop, on level ground: it has no foot to
place, so its basin is the same for every nosing distance. Areas are in m x m/s (cells
that return, times the cell of the height-speed grid).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from leg_sim.commands.studies.basin_grid import TARGET_APEX, TARGET_SPEED, grid_axes, hops_to_return
from leg_sim.studies.runner import StudySpec


def template_hops(height: float, speed: float, max_hops: int, params) -> int:
    """Hops the template deadbeat takes from apex (``height`` m, ``speed`` m/s) back to
    the target (the anchor's definition), -1 when a plan has no valid step."""
    from controllers.deadbeat.running import running_deadbeat

    apexes = []
    y, v = height, speed
    for _ in range(max_hops):
        d = running_deadbeat(params, y, v, 0.0, TARGET_APEX, TARGET_SPEED)
        if not (np.isfinite(d.predicted_apex) and np.isfinite(d.predicted_speed)):
            return -1
        y, v = float(d.predicted_apex), float(d.predicted_speed)
        apexes.append((y, v))
    return hops_to_return(apexes, (TARGET_APEX, TARGET_SPEED))


def template_map(n: int, max_hops: int) -> np.ndarray:
    """Template hops to return over the ``n`` x ``n`` grid (rows: heights, cols: speeds)."""
    from controllers.hopper.template_fit import slip_params_for
    from leg_sim.physics import leg_params, load_robot

    params = slip_params_for(leg_params(load_robot()))
    heights, speeds, _ = grid_axes(n)
    return np.array([[template_hops(h, v, max_hops, params) for v in speeds] for h in heights])


def anchor_maps(spec: StudySpec, results: list, rerun: str | None = None, key="hops_to_return"):
    """Anchor hops to return (or another result ``key``) of the nominal leg's starts (or
    of rerun ``rerun``'s), shape (nosing distances or 1, n, n); -2 (or "") for missing
    starts."""
    n = spec.inputs["grid"]
    slices = n if spec.inputs["stairs"] else 1
    out = np.full((slices, n, n), -2, dtype=int) if key == "hops_to_return" else None
    if out is None:
        out = np.full((slices, n, n), "", dtype=object)
    for task, r in zip(spec.tasks, results, strict=True):
        if r is not None and task.get("rerun") == rerun:
            c, i, j = task["index"]
            out[c, i, j] = r[key]
    return out


def rerun_attribution(spec: StudySpec, results: list, template: np.ndarray) -> dict:
    """Per ``--rerun``: what raising its part does to the gap (:func:`attribute`)."""
    from leg_sim.commands.studies.basin_reruns import RERUNS, attribute

    nominal = anchor_maps(spec, results)
    charged = anchor_maps(spec, results, key="cost")
    out = {}
    for name in spec.inputs.get("reruns", []):
        task = next(t for t in spec.tasks if t.get("rerun") == name)
        rerun = anchor_maps(spec, results, name)
        row = attribute(nominal, rerun, template, charged, spec.inputs["max_hops"], RERUNS[name])
        row["change"] = {**task["design"], **task["config"]}
        row["anchor_area"] = float((rerun >= 1).sum(axis=(1, 2)).mean() * _cell(spec))
        row["anchor_hops"] = rerun.tolist()
        out[name] = row
    return out


def _cell(spec: StudySpec) -> float:
    """The area (m x m/s) of one cell of the height-speed grid."""
    heights, speeds, _ = grid_axes(spec.inputs["grid"])
    return float((heights[1] - heights[0]) * (speeds[1] - speeds[0]))


def compare(spec: StudySpec, results: list) -> dict:
    """The summary's basin part: maps, areas, and the cost of the anchor's gap."""
    n = spec.inputs["grid"]
    heights, speeds, distances = grid_axes(n)
    cell = float((heights[1] - heights[0]) * (speeds[1] - speeds[0]))
    anchor = anchor_maps(spec, results)
    template = template_map(n, spec.inputs["max_hops"])
    costs: Counter = Counter()
    causes: Counter = Counter()
    worse = 0
    for task, r in zip(spec.tasks, results, strict=True):
        if r is None or task.get("rerun") is not None:
            continue
        c, i, j = task["index"]
        a, t = r["hops_to_return"], template[i, j]
        if a < 0:
            causes[r["status"]] += 1
        if t >= 1 and (a < 0 or a > t):
            worse += 1
            costs[r["cost"]] += 1
    slice_areas = [float((m >= 1).sum() * cell) for m in anchor]
    max_hops = spec.inputs["max_hops"]

    def within(maps: np.ndarray) -> dict[str, float]:  # mean over nosing slices
        maps = maps.reshape(-1, n, n)
        return {
            str(k): float(np.mean([((m >= 1) & (m <= k)).sum() * cell for m in maps]))
            for k in range(1, max_hops + 1)
        }

    out = {
        "target_apex": TARGET_APEX,
        "target_speed": TARGET_SPEED,
        "heights": heights.tolist(),
        "speeds": speeds.tolist(),
        "cell_area": cell,
        "grid_area": float(n * n * cell),
        "anchor_area": float(np.mean(slice_areas)),
        "template_area": float((template >= 1).sum() * cell),
        "max_hops": max_hops,
        "anchor_area_within": within(anchor),
        "template_area_within": within(template),
        "anchor_hops": anchor.tolist(),
        "template_hops": template.tolist(),
        "n_anchor_worse": worse,
        "cost_counts": dict(costs.most_common()),
        "anchor_failure_causes": dict(causes.most_common()),
    }
    if spec.inputs["stairs"]:
        out["nosing_distances"] = distances.tolist()
        out["anchor_area_by_distance"] = slice_areas
    if spec.inputs.get("reruns"):
        out["reruns"] = rerun_attribution(spec, results, template)
    return out


def draw(out: Path, spec: StudySpec, results: list, summary: dict) -> list[Path]:
    """``basin.png``: the anchor's basin (each nosing distance on stairs) and the template's."""
    from leg_sim.commands.studies.figures import basin_maps

    n = spec.inputs["grid"]
    heights, speeds, distances = grid_axes(n)
    anchor = anchor_maps(spec, results)
    maps = []
    for c, m in enumerate(anchor):
        where = f", nosing {distances[c]:.2f} m ahead" if spec.inputs["stairs"] else ""
        maps.append((f"jointed leg (MuJoCo){where}", np.where(m == -2, -1, m)))
    maps.append(("template deadbeat (SLIP)", np.asarray(summary["template_hops"])))
    target = (TARGET_APEX, TARGET_SPEED)
    return [
        basin_maps(out / "basin.png", heights, speeds, maps[-4:] if len(maps) > 4 else maps, target)
    ]
