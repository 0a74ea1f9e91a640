"""Study: truth-fed against estimate-fed closed loops (EKF and UKF on tension readings), 1 km and
100 km.

Each law runs from the paper's initial state reading the true state, and reading the EKF's
estimate (``controllers/ekf.toml``: tension readings at 1 Hz with 0.01 N noise, encoders for the
tension-servo laws, the estimate starting 0.02 rad and 0.05 orbital rates off); `lqr-reel-rate`,
the law that acts on tension readings alone, also reads the EKF without fading
(``controllers/ekf-plain.toml``) and the UKF (``controllers/ukf.toml``). The table gives
consistency, error and the wall time per sample of each.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, simulate

from ._common import cli, fmt

STEM = "study_estimation"
LAWS = ("onoff", "lqr-tension", "lqr-reel-rate")
CASES = ("paper-1km-two", "paper-100km-two")
#: what feeds lqr-reel-rate, the law on tension readings alone: the truth and each estimator
REEL_FEDS = ("truth", "ekf", "ekf-plain", "ukf")
#: line styles of the feeds in the figure
STYLES = {"truth": "-", "ekf": "--", "ekf-plain": "-.", "ukf": ":"}


def swings(r):
    o = r.theta / (2 * math.pi)
    return [float(0.5 * np.ptp(r.alpha_rad[(o >= k) & (o < k + 1)])) for k in range(int(round(o[-1])))]


def run(orbits: float = 3.0, laws=LAWS, cases=CASES, seed: int = 1, points_per_orbit: int = 500):
    table, runs = {}, {}
    for c in cases:
        for law in laws:
            for fed in (REEL_FEDS if law == "lqr-reel-rate" else ("truth", "ekf")):
                r = simulate(case(c), orbits=orbits, controller=law, seed=seed,
                             estimator=None if fed == "truth" else fed,
                             points_per_orbit=points_per_orbit)
                runs[c, law, fed] = r
                sw = swings(r)
                row = {"first_swing_rad": sw[0], "last_swing_rad": sw[-1],
                       "reduction": sw[0] / sw[-1], "wall_s": r.wall_s,
                       "ms_per_sample": 1e3 * r.wall_s / r.controller["samples"],
                       "loop": r.controller["loop"]}
                if r.estimator:
                    e = r.estimator
                    row.update(rms_alpha_error_rad=e["rms_alpha_error_rad"],
                               mean_nees=e["mean_nees"], mean_nees_pitch=e["mean_nees_pitch"],
                               diverged=e["diverged"], gated=e["gated"])
                table[f"{c}/{law}/{fed}"] = row
    fig = Figure(figsize=(11, 3.2 * len(cases) + 0.6), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(cases), 1))
    for ax, c in zip(axes, cases, strict=True):
        for k, law in enumerate(laws):
            for fed, ls in STYLES.items():
                if (c, law, fed) not in runs:
                    continue
                r = runs[c, law, fed]
                ax.plot(r.theta / (2 * math.pi), np.degrees(r.alpha_rad), color=f"C{k}", ls=ls,
                        lw=0.9, label=f"{law}, {fed}-fed")
        ax.set_title(c)
        ax.set_ylabel("pitch α [deg]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    axes[-1].set_xlabel("orbit angle θ / 2π [orbits]")
    fig.suptitle("Truth-fed (solid) against EKF-fed (dashed), EKF-with-fading-fed (dash-dot) and "
                 "UKF-fed (dotted) closed loops")
    return {"orbits": orbits, "seed": seed, "table": table}, {"pitch": fig}


def note(m) -> str:
    rows = []
    for key, t in m["table"].items():
        c, law, fed = key.split("/")
        est = (f"{fmt(t['rms_alpha_error_rad'], 3)} | {fmt(t['mean_nees'], 3)} | "
               f"{fmt(t['mean_nees_pitch'], 3)} | {'yes' if t['diverged'] else 'no'}"
               if "mean_nees" in t else "– | – | – | –")
        rows.append(f"| {c} | {law} | {fed} | {fmt(math.degrees(t['first_swing_rad']), 3)} | "
                    f"{fmt(math.degrees(t['last_swing_rad']), 3)} | {fmt(t['reduction'], 3)} | {est} | "
                    f"{fmt(t['ms_per_sample'], 3)} ({t['loop']}) |")
    table = "\n".join(rows)
    t = m["table"]
    cost = [t[k.replace("/ekf", "/ukf")]["ms_per_sample"] / t[k]["ms_per_sample"]
            for k in t if k.endswith("lqr-reel-rate/ekf") and k.replace("/ekf", "/ukf") in t]
    nees = [t[k]["mean_nees"] for k in t if "lqr-reel-rate/" in k and "mean_nees" in t[k]]
    servo = [t[k]["mean_nees"] for k in t
             if k.endswith("/ekf") and "lqr-reel-rate/" not in k and "mean_nees" in t[k]]
    return f"""# Study: truth-fed against estimate-fed closed loops

`python -m analyses.study_estimation` ({m['orbits']:g} orbits, sensor seed {m['seed']}). Figure:
`{STEM}_pitch.png`.

| case | law | fed | swing, orbit 1 [deg] | swing, last orbit [deg] | reduction | RMS pitch error [rad] | mean NEES (6) | mean NEES (α, α': 2) | diverged | wall time per sample [ms] (loop) |
|---|---|---|---|---|---|---|---|---|---|---|
{table}

Swing: half the peak-to-peak pitch in an orbit. The EKF reads the two tensions at 1 Hz (0.01 N);
with tension servos (onoff, lqr-tension) a tension reading only repeats the command, so the
filter uses the reel encoders (1 mm) instead. The estimate starts 0.02 rad and 0.05 orbital rates
off, and roll is taken as known, a consider state no reading moves (the tensions see it only at
second order).

Reading. Fed with the estimate, every law damps the pitch as it does fed with the truth (compare the
reduction column): the estimate is good to microradians within a fraction of an orbit. The
estimation columns of the two tension-servo laws coincide: the error of an estimator that knows the
inputs does not depend on them (the separation principle; the same sensor seed gives the same
noise), so both see the same error history. {_servo_reading(servo)} On tension readings alone
(lqr-reel-rate) the {_reel_rate_reading(nees, cost)} A Monte Carlo (docs: "Estimation", "Monte Carlo and Dask") gives the
distributions, where the estimators differ: from random initial states at 1 km.
"""


def _span(values) -> str:
    lo, hi = fmt(min(values), 2), fmt(max(values), 2)
    return lo if lo == hi else f"{lo} to {hi}"


def _servo_reading(nees) -> str:
    if not nees:
        return ""
    if max(nees) < 6:
        return (f"With encoders the filter is conservative (mean NEES {_span(nees)} against its 6 "
                "degrees of freedom): the 1 mm encoders and the dynamics pin the state better "
                "than its prior and process noise allow for.")
    return f"With encoders the mean NEES is {_span(nees)} (6 degrees of freedom)."


def _reel_rate_reading(nees, cost) -> str:
    if not nees:
        return "lqr-reel-rate was not run."
    side = ("below" if max(nees) < 6 else "above" if min(nees) > 6 else "on either side of")
    text = (f"mean NEES is {_span(nees)} in these single runs, {side} its 6 degrees of freedom "
            "(one run says little: a Monte Carlo is the test of consistency).")
    if cost:
        text += (f" The UKF costs {_span(cost)} times the EKF per sample (last column): both run "
                 "inside the compiled loop, the UKF with 13 sigma points propagated and drawn "
                 "afresh for each reading. The tension-servo laws' EKF, which reads the reel "
                 "encoders through filterpy's linearized update, runs compiled too, the on-off "
                 "law's as well.")
    return text


main = cli(run, note, STEM, "Truth-fed against estimate-fed closed loops.", 3.0)

if __name__ == "__main__":
    main()
