"""The JSON summary of a finished hop (:func:`summarize`): distance, status, apex and
touchdown errors, the template's predictions against the leg. Keys and units:
``docs/log_format.md``."""

from __future__ import annotations

import math

import numpy as np

from leg_sim.drive_energy import cost_of_transport


def error_stats(err) -> dict:
    """Count, rms, largest/95th-percentile/median magnitude and mean of the finite values
    of ``err`` (None each when there are none)."""
    e = np.asarray([v for v in err if math.isfinite(v)], dtype=float)
    if e.size == 0:
        return {
            "n": 0,
            "rms": None,
            "max_abs": None,
            "p95_abs": None,
            "median_abs": None,
            "mean": None,
        }
    a = np.abs(e)
    return {
        "n": int(e.size),
        "rms": float(np.sqrt(np.mean(e**2))),
        "max_abs": float(a.max()),
        "p95_abs": float(np.percentile(a, 95)),
        "median_abs": float(np.median(a)),
        "mean": float(e.mean()),
    }


#: The touchdown-angle target (deg): a run counts as a success when it completes with
#: every touchdown within it (:func:`on_target`).
TOUCHDOWN_TARGET_DEG = 1.0


def on_target(summary: dict) -> bool:
    """Did the run of ``summary`` (:func:`summarize`'s) complete with every touchdown
    within :data:`TOUCHDOWN_TARGET_DEG`? What the seed studies count."""
    td = summary["touchdown_angle_error_max_deg"]
    return summary["status"] == "completed" and td is not None and td < TOUCHDOWN_TARGET_DEG


#: Hops excluded from the steady-state apex statistics (the start is a transient).
SETTLE_HOPS = 2


def summarize(res, ctl, course, *, target_apex: float, target_speed: float) -> dict:
    """The run's summary (SI units; angles in degrees only where the key says so)."""
    hops = [h for h in ctl.hops if math.isfinite(h.measured_apex)]
    apex_err = [h.measured_apex - h.target_apex for h in hops]
    speed_err = [h.measured_speed - h.target_speed for h in hops]
    td_err = [abs(e) for e in ctl.touchdown_errors]
    steady = hops[SETTLE_HOPS:]
    height = getattr(course, "height", None)
    grounds = []
    for e in res.events:
        if e.kind == "touchdown" and height is not None:
            grounds.append(float(height(e.foot_x)))
    x0 = res.start_x
    g0 = float(height(x0)) if height is not None else 0.0
    seq = [g0] + grounds
    steps = np.diff(seq) if len(seq) > 1 else np.zeros(0)
    ta_h_raw = [h.measured_apex - h.predicted_apex for h in hops]
    ta_v_raw = [h.measured_speed - h.predicted_speed for h in hops]
    ta_h_fit = [h.measured_apex - h.fitted_apex for h in hops[1:]]
    ta_v_fit = [h.measured_speed - h.fitted_speed for h in hops[1:]]
    # Hops whose stance asked the thrust for more than its limit: the template was given
    # an energy input the leg could not deliver, so their error is the actuator's.
    delivered = [h for h in hops[1:] if not h.saturated]
    return {
        "status": res.status,
        "message": res.message,
        "distance": res.distance,
        "hops": res.hops,
        "max_step_climbed": float(max(0.0, steps.max())) if steps.size else 0.0,
        "max_step_descended": float(max(0.0, -steps.min())) if steps.size else 0.0,
        "sim_time": res.end_time,
        "wall_time": res.wall_time,
        "real_time_factor": res.real_time_factor,
        "end_x": res.end_x,
        "end_time": res.end_time,
        "target_apex": target_apex,
        "target_speed": target_speed,
        "apex_error_rms": error_stats(apex_err)["rms"],
        "apex_error_max": error_stats(apex_err)["max_abs"],
        "apex_error_rms_steady": error_stats([h.measured_apex - h.target_apex for h in steady])[
            "rms"
        ],
        "apex_error_max_steady": error_stats([h.measured_apex - h.target_apex for h in steady])[
            "max_abs"
        ],
        "speed_error_rms": error_stats(speed_err)["rms"],
        "touchdown_angle_error_max_deg": math.degrees(max(td_err)) if td_err else None,
        "touchdown_angle_error_rms_deg": (
            math.degrees(math.sqrt(float(np.mean(np.square(td_err))))) if td_err else None
        ),
        "template_anchor": {
            "raw_height": error_stats(ta_h_raw),
            "raw_speed": error_stats(ta_v_raw),
            "fitted_height": error_stats(ta_h_fit),
            "fitted_speed": error_stats(ta_v_fit),
            "fitted_height_delivered": error_stats(
                [h.measured_apex - h.fitted_apex for h in delivered]
            ),
            "fitted_speed_delivered": error_stats(
                [h.measured_speed - h.fitted_speed for h in delivered]
            ),
            "saturated_hops": sum(1 for h in ctl.hops if h.saturated),
            # Hops MuJoCo finished whose plan the template could not predict (its step
            # ends without a next apex: the fallbacks that hop in place or move the foot).
            "unpredicted_hops": sum(1 for h in hops[1:] if not math.isfinite(h.fitted_apex)),
            # The delivered-energy model against the energy change MuJoCo's apexes show.
            "stance_energy_error": error_stats([h.delivered_energy - h.model_energy for h in hops]),
            "calibrated": ctl.calibration.stances > 0,
        },
        "infeasible_plans": sum(1 for h in ctl.hops if not h.feasible),
        "log": str(res.log_path) if res.log_path is not None else None,
        "drives": res.drives,
        **cost_of_transport(res.drives, res.robot_mass, res.gravity, res.distance),
    }
