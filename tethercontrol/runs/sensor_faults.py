"""A run's sensor faults: their table for the loop, and what the run makes of them.

The estimator design's sensor faults (:class:`~tethercontrol.problem.faults.SensorFault`) are
checked against the case and the run's length and handed to the sensors as the loop's table
(:func:`tethercontrol.estimation.isolation.fault_table`). After the run, the sensor watch's
verdicts (the loop's per-sample ``flags``) become the history's ``sensor_J_flagged`` columns
(1 where sensor J was left out of the update at the last sample), events of kinds
``sensor-flagged`` and ``sensor-restored``, and one record per fault in ``result.faults``: when
it started, and when the watch first flagged its sensor after that.
"""

from __future__ import annotations

import math

import numpy as np

from ..estimation.isolation import fault_table

__all__ = ["plan_sensor_faults", "record_sensor_faults"]


def plan_sensor_faults(design, sensors, system, prob, theta_end) -> None:
    """Check ``design``'s sensor faults against ``system`` and a run to ``theta_end``, and give
    ``sensors`` their table."""
    rate = system.orbit.rate_rad_s
    for f in design.faults:
        f.check(system.n_tethers, float(theta_end), rate)
    sensors.faults = fault_table(design.faults, prob.scaling, rate, float(theta_end))


def record_sensor_faults(result, design, trace, t_eval, scaling, rate_rad_s) -> None:
    """The watch's verdicts (``trace["flags"]``, samples x N at ``trace["theta"]``) in
    ``result``: the ``sensor_J_flagged`` columns, the flag events and the faults' records."""
    flags, theta = np.asarray(trace["flags"]), np.asarray(trace["theta"])
    n = flags.shape[1]
    row = np.clip(np.searchsorted(theta, t_eval, side="right") - 1, 0, None)  # (the last update)
    for j in range(n):
        result.extra[f"sensor_{j + 1}_flagged"] = flags[row, j] if theta.size else np.zeros(t_eval.size)
    events = []
    for j in range(n):
        step = np.diff(np.concatenate([[0.0], flags[:, j]]))
        for k in np.flatnonzero(step):
            events.append({"theta": float(theta[k]), "time_s": float(scaling.time_s(theta[k])),
                           "tether": j + 1,
                           "kind": "sensor-flagged" if step[k] > 0 else "sensor-restored"})
    result.events = sorted(result.events + events, key=lambda e: e["theta"])
    theta_end = float(t_eval[-1])
    for f in design.faults:
        start, end = f.span(rate_rad_s, theta_end)
        j = f.sensor - 1
        inside = (theta >= start) & (theta < end)
        hit = np.flatnonzero(inside & (flags[:, j] > 0.5))
        first = float(theta[hit[0]]) if hit.size else None
        result.faults.append({
            "kind": f.kind, "sensor": f.sensor, "value": f.value,
            "theta": start, "time_s": float(scaling.time_s(start)),
            "until_theta": min(end, theta_end), "until_time_s": float(scaling.time_s(min(end, theta_end))),
            "flagged_theta": first,
            "flagged_after_s": None if first is None else float(scaling.time_s(first - start)),
            "flagged_fraction": float(np.mean(flags[inside, j] > 0.5)) if inside.any() else 0.0,
        })
    result.estimator["flagged_samples"] = [int(v) for v in np.count_nonzero(flags > 0.5, axis=0)]
    result.estimator["first_flag_orbits"] = [
        (float(theta[np.argmax(flags[:, j] > 0.5)]) / (2 * math.pi)
         if np.any(flags[:, j] > 0.5) else None) for j in range(n)]
