"""Study: every shipped law on paper-1km-two and paper-100km-two, 4 orbits, side by side; and what
the laws do to the slack/taut load transfers of Fig. 3.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, modes, simulate
from tethercontrol.design.files import designs

from ._common import cli, fmt, smooth

STEM = "study_controllers"
LAWS = ("onoff", "rate-damping", "lqr-tension", "lqr-reel-rate")
CASES = ("paper-1km-two", "paper-100km-two")


def swing(theta, alpha, t0, t1):
    m = (theta >= t0) & (theta < t1)
    return float(0.5 * np.ptp(alpha[m]))


def elastic_period(system):
    """Period in theta of the taut system's longitudinal mode (the vibration to measure)."""
    return 2 * math.pi / next(m.omega for m in modes(system) if m.name == "longitudinal")


def metrics(r):
    th = r.theta
    orbit = 2 * math.pi
    first = swing(th, r.alpha_rad, 0.0, orbit)
    # sliding quarter-orbit windows: the first after which the swing stays below 10 % of the first
    # orbit's
    step = orbit / 4
    ends = np.arange(step, th[-1] + 1e-9, step)
    amps = np.array([swing(th, r.alpha_rad, e - step, e) for e in ends])
    below = amps < 0.1 * first
    settle = None
    for k in range(len(ends)):
        if below[k:].all():
            settle = float(ends[k] / orbit)
            break
    last = th >= th[-1] - orbit
    # a moving average over exactly one elastic period removes the vibration and keeps the slow
    # motion (to (pi^2/6) (T_el / T_slow)^2, under 1 %); the difference is the vibration
    window = elastic_period(r.system)
    vib = r.length_m - smooth(th, r.length_m, window)
    inner = last & (th < th[-1] - window)
    out = {
        "first_orbit_swing_rad": first,
        "orbits_to_10pct": settle,
        "residual_swing_rad": swing(th, r.alpha_rad, th[-1] - orbit, th[-1] + 1e-9),
        "residual_vibration_m": float(0.5 * np.ptp(vib[inner])),
        "peak_tension_n": r.tension_n.max(axis=0).tolist(),
        "min_tension_n": r.tension_n.min(axis=0).tolist(),
        "slack_events": sum(1 for e in r.events if e["kind"] == "slack"),
        "reel_travel_m": r.controller["reel_travel_m"] if r.controller else [0.0, 0.0],
        "switches": r.controller["switches"] if r.controller else 0,
        "wall_s": r.wall_s,
    }
    return out


def run(orbits: float = 4.0, points_per_orbit: int = 8000, laws=LAWS, cases=CASES):
    """8000 samples per orbit: 13 in each elastic period at 1 km (0.0016 orbit)."""
    runs, table = {}, {}
    for c in cases:
        for law in (None, *laws):
            r = simulate(case(c), orbits=orbits, points_per_orbit=points_per_orbit, controller=law)
            runs[c, law or "uncontrolled"] = r
            table[f"{c}/{law or 'uncontrolled'}"] = metrics(r)
    m = {"orbits": orbits, "table": table, "descriptions": {k: v for k, v in designs().items()}}

    # load transfers of Fig. 3 under each law (1 km, first 1.5 orbits)
    c = cases[0]
    names = ("uncontrolled", *laws)
    fig = Figure(figsize=(11, 2.4 * len(names) + 0.6), layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True)
    for ax, name in zip(axes, names, strict=True):
        r = runs[c, name]
        sel = r.theta <= 1.5 * 2 * math.pi
        x = r.theta[sel] / (2 * math.pi)
        ax.plot(x, r.tension_n[sel, 0], lw=0.6, color="C0", label="tether 1")
        ax.plot(x, r.tension_n[sel, 1], lw=0.6, color="C1", ls="--", label="tether 2")
        t = table[f"{c}/{name}"]
        ax.set_title(f"{name}: {t['slack_events']} slack events, {t['switches']} switches",
                     fontsize="medium")
        ax.set_ylabel("tension [N]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    axes[-1].set_xlabel("orbit angle θ / 2π [orbits]")
    fig.suptitle(f"{c}: tensions under each law (the load transfers of Fig. 3)")

    fig2 = Figure(figsize=(11, 7), layout="constrained")
    axs = fig2.subplots(len(cases), 1, sharex=True)
    for ax, cc in zip(np.atleast_1d(axs), cases, strict=True):
        for k, name in enumerate(names):
            r = runs[cc, name]
            ax.plot(r.theta / (2 * math.pi), np.degrees(r.alpha_rad), lw=0.9,
                    color="0.5" if name == "uncontrolled" else f"C{k}", label=name)
        ax.set_ylabel("pitch α [deg]")
        ax.set_title(cc)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    np.atleast_1d(axs)[-1].set_xlabel("orbit angle θ / 2π [orbits]")
    fig2.suptitle("Pitch under each law")
    return m, {"load_transfers": fig, "pitch": fig2}


def note(m) -> str:
    rows = []
    for key, t in m["table"].items():
        c, law = key.split("/")
        settle = fmt(t["orbits_to_10pct"], 3) if t["orbits_to_10pct"] is not None else f"> {m['orbits']:g}"
        rows.append(
            f"| {c} | {law} | {settle} | {fmt(math.degrees(t['residual_swing_rad']), 3)} | "
            f"{fmt(1e3 * t['residual_vibration_m'], 3)} | "
            f"{' / '.join(fmt(v, 3) for v in t['peak_tension_n'])} | "
            f"{' / '.join(fmt(v, 3) for v in t['min_tension_n'])} | {t['slack_events']} | "
            f"{' / '.join(fmt(v, 4) for v in t['reel_travel_m'])} | {t['switches']} | "
            f"{fmt(t['wall_s'], 2)} |")
    table = "\n".join(rows)
    return f"""# Study: the shipped controllers side by side

`python -m analyses.study_controllers` ({m['orbits']:g} orbits from the paper's initial state,
α' = γ' = 0.1, all laws sampled at 1 Hz). Figures: `{STEM}_pitch.png`, `{STEM}_load_transfers.png`.

| case | law | orbits to swing < 10 % of the first orbit's | residual pitch swing [deg] | residual longitudinal vibration [mm] | peak tension 1 / 2 [N] | min tension 1 / 2 [N] | slack events | reel travel 1 / 2 [m] | switches | wall [s] |
|---|---|---|---|---|---|---|---|---|---|---|
{table}

Swing: half the peak-to-peak pitch (in the first orbit; in quarter-orbit windows for settling; in
the last orbit for the residual). Vibration: half the peak-to-peak of L minus its moving average
over one period of the taut longitudinal mode, in the last orbit. Reel travel: total |dL0| of each reel (for tension servos,
the payout that carries the delivered tension). Wall: the closed-loop run, 4 orbits at 1 Hz.

Reading.

- Every law damps the pitch at 1 km; the smooth ones (rate damping, the two LQRs) bring it to the
  vertical, the on-off law to a small limit cycle below one attachment point (Fig. 6 note).
- At 100 km a tension difference has almost no arm (c/L = 5e-5): rate damping and on-off work there
  only through their radial PD, which damps the distance, and the Coriolis coupling between
  distance and pitch then damps the pitch too; the LQRs use the same path on purpose.
- Load transfers (the figure): tension servos cannot go slack (the servo holds the commanded
  tension, zero included), so the slack/taut jerks of Fig. 3 and the elastic vibration they excite
  are gone; the on-off law makes its transfers on purpose, smoothly. The reel-rate LQR keeps the
  elastic tethers taut and damps their vibration (the residual vibration column), the paper's open
  problem.
"""


main = cli(run, note, STEM, "Every shipped law on the paper's 1 km and 100 km two-tether cases.", 4.0)

if __name__ == "__main__":
    main()
