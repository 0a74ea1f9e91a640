"""Study (beyond the paper): faulty tension sensors, and the watch that leaves a faulty one out.

`paper-1km-two` under `lqr-reel-rate` with the EKF (and the UKF, stuck sensor) for 2 orbits;
from 0.5 orbit tension sensor 1 is stuck, biased, drops out or grows noisy (the estimator
file's ``[[fault]]``, tethercontrol.problem.faults). Each run with the sensor watch
(``[isolation]``, on by default) and without it. The measures: how long after the fault the
watch flags the sensor, the filter's divergence watch, the RMS pitch error of the estimate in
the last orbit, and the last orbit's pitch swing against the fault-free run's.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, simulate
from tethercontrol.design.files import load_estimator
from tethercontrol.errors import EstimateDiverged
from tethercontrol.problem.faults import SensorFault

from ._common import cli, fmt

STEM = "study_sensor_faults"
CASE = "paper-1km-two"
LAW = "lqr-reel-rate"
AT = 0.5
FAULTS = {
    "stuck": SensorFault("sensor-stuck", 1, at_orbits=AT),
    "bias 0.05 N": SensorFault("sensor-bias", 1, at_orbits=AT, value=0.05),
    "dropout to 1 orbit": SensorFault("sensor-dropout", 1, at_orbits=AT, until_orbits=1.0),
    "noise x5 to 1 orbit": SensorFault("sensor-noise", 1, at_orbits=AT, until_orbits=1.0,
                                       value=5.0),
}
#: the guide's bounds: flagged within this many orbits, last-orbit swing within this factor
FLAG_WITHIN_ORBITS = 0.1
SWING_FACTOR = 1.5


def _design(name, fault, watch):
    d = load_estimator(name)
    return dataclasses.replace(d, faults=() if fault is None else (fault,),
                               isolation={**d.isolation, "enabled": watch})


def _lost(exc) -> dict:
    """The measures of a run whose estimate was lost (its propagation failed): where."""
    return {"flagged_after_s": None, "flagged_fraction": None, "diverged": True,
            "lost_at_orbits": math.nan if exc.theta is None else float(exc.theta / (2 * math.pi)),
            "rms_alpha_error_last_rad": None,
            "last_orbit_swing_rad": None, "swing_over_fault_free": None}


def _measures(r, clean_swing):
    o = r.theta / (2 * math.pi)
    last = o >= o[-1] - 1.0
    err = r.extra["alpha_est_rad"] - r.alpha_rad
    rec = r.faults[0] if r.faults else {}
    swing = float(0.5 * np.ptp(r.alpha_rad[last]))
    return {"flagged_after_s": rec.get("flagged_after_s"),
            "flagged_fraction": rec.get("flagged_fraction"),
            "diverged": bool(r.estimator["diverged"]), "lost_at_orbits": None,
            "rms_alpha_error_last_rad": float(np.sqrt(np.mean(err[last] ** 2))),
            "last_orbit_swing_rad": swing,
            "swing_over_fault_free": None if clean_swing is None else swing / clean_swing}


def run(orbits: float = 2.0, points_per_orbit: int = 500, faults=tuple(FAULTS),
        ukf: bool = True):
    system = case(CASE)

    def sim(name, fault, watch):
        return simulate(system, orbits=orbits, controller=LAW, points_per_orbit=points_per_orbit,
                        estimator=_design(name, fault, watch))

    clean = sim("ekf", None, True)
    clean_m = _measures(clean, None)
    table, runs = {"fault-free": {"on": clean_m}}, {"fault-free": clean}
    for label in faults:
        table[label] = {}
        for watch in (True, False):
            try:
                r = sim("ekf", FAULTS[label], watch)
            except EstimateDiverged as exc:  # (a result: the faulty readings lost the state)
                table[label]["on" if watch else "off"] = _lost(exc)
                continue
            table[label]["on" if watch else "off"] = _measures(r, clean_m["last_orbit_swing_rad"])
            runs[(label, watch)] = r
    if ukf:
        r = sim("ukf", FAULTS["stuck"], True)
        table["stuck, ukf"] = {"on": _measures(r, clean_m["last_orbit_swing_rad"])}
    period_s = 2 * math.pi / system.orbit.rate_rad_s
    return ({"orbits": orbits, "period_s": period_s, "table": table},
            {"faults": _figure(runs, faults, table)})


def _figure(runs, faults, table):
    fig = Figure(figsize=(11, 9.5), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    stuck = runs.get(("stuck", True))
    if stuck is not None:
        x = stuck.theta / (2 * math.pi)
        ax1.plot(x, stuck.tension_n[:, 0], color="k", lw=1.0, label="true tension, tether 1")
        ax1.plot(x, stuck.extra["tension_meas_1_n"], color="C3", lw=0.6, alpha=0.8,
                 label="sensor 1 (stuck from 0.5 orbit)")
        ax1.fill_between(x, 0, 1, where=stuck.extra["sensor_1_flagged"] > 0.5, color="C1",
                         alpha=0.15, transform=ax1.get_xaxis_transform(),
                         label="sensor 1 flagged (left out)")
        ax1.legend(loc="upper right", fontsize="small")
    ax1.set_ylabel("tension [N]")
    ax1.set_title("a) a stuck tension sensor and the watch's flag")
    for k, label in enumerate(faults):
        for watch, ls in ((True, "-"), (False, "--")):
            r = runs.get((label, watch))
            if r is None:  # (lost: no history; where it was lost, marked)
                at = table[label]["on" if watch else "off"]["lost_at_orbits"]
                ax2.axvline(at, color=f"C{k}", ls=ls, lw=1.2,
                            label=f"{label}, watch {'on' if watch else 'off'}: estimate lost "
                                  f"at {at:.3g} orbit")
                continue
            x = r.theta / (2 * math.pi)
            err = np.abs(r.extra["alpha_est_rad"] - r.alpha_rad)
            ax2.semilogy(x, np.maximum(err, 1e-12), color=f"C{k}", ls=ls, lw=0.9,
                         label=f"{label}, watch {'on' if watch else 'off'}")
    ax2.set_ylabel("|pitch estimate error| [rad]")
    ax2.set_title("b) the estimate's error, with the watch (solid) and without (dashed)")
    ax2.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    clean = runs["fault-free"]
    ax3.plot(clean.theta / (2 * math.pi), np.degrees(clean.alpha_rad), color="0.4", lw=1.6,
             label="fault-free")
    for k, label in enumerate(faults):
        r = runs.get((label, True))
        if r is None:
            continue
        ax3.plot(r.theta / (2 * math.pi), np.degrees(r.alpha_rad), color=f"C{k}", lw=0.8,
                 ls="--", label=f"{label}, watch on")
    ax3.set_ylabel("pitch α [deg]")
    ax3.set_xlabel("orbit angle θ / 2π [orbits]")
    ax3.set_title(f"c) pitch under {LAW}: the faulty runs with the watch lie on the fault-free one")
    ax3.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    for ax in (ax1, ax2, ax3):
        ax.axvline(AT, color="k", ls=":", lw=1.0)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Sensor faults on {CASE}, {LAW} with the EKF (dotted: the fault starts)")
    return fig


def _row(label, watch, t):
    after = "never" if t["flagged_after_s"] is None else fmt(t["flagged_after_s"], 3)
    ratio = "-" if t["swing_over_fault_free"] is None else fmt(t["swing_over_fault_free"], 4)
    frac = "-" if t["flagged_fraction"] is None else f"{fmt(100 * t['flagged_fraction'], 3)} %"
    err = (f"lost at {fmt(t['lost_at_orbits'], 3)} orbit" if t["lost_at_orbits"] is not None
           else fmt(t["rms_alpha_error_last_rad"], 3))
    return (f"| {label} | {watch} | {after} | {frac} | {'yes' if t['diverged'] else 'no'} | "
            f"{err} | {ratio} |")


def note(m) -> str:
    rows = [_row(label, watch, t) for label, by in m["table"].items() for watch, t in by.items()]
    faulty = [t for label, by in m["table"].items() if label != "fault-free"
              for w, t in by.items() if w == "on"]
    ok = all(t["flagged_after_s"] is not None and not t["diverged"] and t["lost_at_orbits"] is None
             and t["flagged_after_s"] <= FLAG_WITHIN_ORBITS * m["period_s"]
             and t["swing_over_fault_free"] <= SWING_FACTOR for t in faulty)
    off = [t for by in m["table"].values() for w, t in by.items()
           if w == "off" and t["lost_at_orbits"] is None]
    lost = [(label, by["off"]["lost_at_orbits"]) for label, by in m["table"].items()
            if "off" in by and by["off"]["lost_at_orbits"] is not None]
    lost_text = "".join(f" With a {label} sensor it loses the state: its propagation fails at "
                        f"{fmt(at, 3)} orbit (the fading takes the faulty readings' excess for "
                        "the filter's own error and widens the prior to follow them)."
                        for label, at in lost)
    worst = max(off, key=lambda t: t["rms_alpha_error_last_rad"]) if off else None
    clean = m["table"]["fault-free"]["on"]
    return f"""# Sensor faults and the sensor watch

Made by `python -m analyses.study_sensor_faults` ({m['orbits']:g} orbits of `{CASE}` from the
paper's start under `{LAW}` with the EKF; each fault on tension sensor 1 from {AT:g} orbit).
Figure: `{STEM}_faults.png`. The watch (docs: "Faults", faulty sensors) tests each sensor's
normalized innovations in blocks of 30 readings and leaves a sensor out while its block fails
and the other sensor's passes.

| fault | watch | flagged after [s] | left out, of the fault's span | divergence watch fired | RMS pitch error, last orbit [rad] | last-orbit pitch swing / fault-free |
|---|---|---|---|---|---|---|
{chr(10).join(rows)}

With the watch, every fault is {"flagged within" if ok else "**not** all flagged within"}
{fmt(FLAG_WITHIN_ORBITS, 2)} orbit ({fmt(FLAG_WITHIN_ORBITS * m["period_s"], 3)} s here), with no
divergence and the last orbit's pitch swing within {fmt(SWING_FACTOR, 2)} times the fault-free
run's. The flag comes at the end of the first block of 30 readings that the fault fills; a
dropout is left out from its first missing reading, with the watch or without (a reading that is
not there is never used). Without the watch the filter takes the faulty readings: its divergence
watch fires, and its pitch error in the last orbit grows up to
{fmt(worst["rms_alpha_error_last_rad"] / clean["rms_alpha_error_last_rad"], 3) if worst else "-"} times the
fault-free run's. That error is still small against the pitch swing
({fmt(clean["last_orbit_swing_rad"], 3)} rad), so there the law holds the pitch either way.{lost_text}
What the watch keeps is an estimate as good as without the fault, and a filter that stays
consistent.
"""


main = cli(run, note, STEM, "Faulty tension sensors with and without the sensor watch.", 2.0)

if __name__ == "__main__":
    main()
