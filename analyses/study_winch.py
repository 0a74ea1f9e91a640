"""Study (beyond the paper): the tension laws on ideal servos and through winches, massless
and with mass.

The paper's two-tether pairs at 100 km and 1 km, 2 orbits from the paper's start, under each
shipped tension law (`lqr-tension`, `rate-damping`, `onoff`): on ideal tension servos and on
winches (the presets' winch on each tether, the law driving its tension loop: docs "Winches"),
massless (`paper-*-two`) and as steel tethers with mass (`winch-*-two`: 7850 kg/m^3, 8 beads;
on ideal servos, the same case with its winches taken off). The measures: whether a tether
breaks and where, the largest |pitch| in the first and in the last orbit and their ratio, the
largest tension and strain, and how long a tether is slack at the subsatellite. The winches' runs with mass take most of the time (about a
minute for the 1 km pair's three laws).
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, simulate
from tethercontrol.errors import TetherBroke
from tethercontrol.problem.winches import Winch

from ._common import cli, fmt

STEM = "study_winch"
LAWS = ("lqr-tension", "rate-damping", "onoff")
#: the pairs: (massless case, the case with mass and winches)
PAIRS = {"100 km": ("paper-100km-two", "winch-100km-two"),
         "1 km": ("paper-1km-two", "winch-1km-two")}
#: the largest |pitch| in the last orbit against the first's, as the guide asks of the laws on
#: the winches with mass
RATIO_BOUND = 0.5


def _systems(pair):
    """The four systems of a pair: (tether model, actuator) -> System."""
    bare, heavy = PAIRS[pair]
    winches = case(heavy).winches  # (the presets' winches, on the massless pair too, with no
    light = case(bare)              #  floor: a massless tether has no weight to hold)
    return {("massless", "servo"): light,
            ("massless", "winch"): light.replace(
                winches=tuple(Winch(w.tether, torque_max_n_m=w.torque_max_n_m)
                              for w in winches)),
            ("with mass", "servo"): case(heavy).replace(winches=()),
            ("with mass", "winch"): case(heavy)}


def _measure(system, law, orbits, points_per_orbit):
    """One run's row and its result (None where a tether broke)."""
    try:
        r = simulate(system, orbits=orbits, controller=law, points_per_orbit=points_per_orbit)
    except TetherBroke as e:
        return {"broke_at_orbits": e.theta / (2 * math.pi)}, None
    o = r.theta / (2 * math.pi)
    first, last = np.abs(r.alpha_rad[o <= 1.0]).max(), np.abs(r.alpha_rad[o >= o[-1] - 1]).max()
    breaking = min(t.breaking_strain for t in system.tethers)
    return {"broke_at_orbits": None, "first_orbit_max_pitch_rad": float(first),
            "last_orbit_max_pitch_rad": float(last), "ratio": float(last / first),
            "max_tension_n": float(r.tension_n.max()),
            "end_slack_fraction": _end_slack(r),
            "max_strain_of_breaking": float(r.strain.max() / breaking)}, r


def _end_slack(r):
    """The fraction of the output points at which a tether is slack at the subsatellite's end
    (its last segment's tension 0)."""
    c = r.columns()
    ends = [c[k] for k in c if k.startswith("tension_end_")]
    return float(np.mean(np.any(np.array(ends) == 0.0, axis=0)))


def run(orbits: float = 2.0, points_per_orbit: int = 1000, pairs=tuple(PAIRS), laws=LAWS):
    table, shown = {}, {}
    for pair in pairs:
        for (tethers, actuator), system in _systems(pair).items():
            for law in laws:
                row, r = _measure(system, law, orbits, points_per_orbit)
                table[f"{pair}|{tethers}|{actuator}|{law}"] = row
                if law == "lqr-tension" and pair == pairs[0] and r is not None:
                    shown[(tethers, actuator)] = r
    return {"orbits": orbits, "table": table}, {"pitch_tension": _figure(shown, pairs[0])}


def _figure(runs, pair):
    fig = Figure(figsize=(11, 9), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    style = {("massless", "servo"): ("C0", "-"), ("massless", "winch"): ("C1", "--"),
             ("with mass", "winch"): ("C3", "-")}
    for key, r in runs.items():
        color, ls = style.get(key, ("C7", ":"))
        label = f"{key[0]}, {'ideal servo' if key[1] == 'servo' else 'winch'}"
        o = r.theta / (2 * math.pi)
        ax1.plot(o, np.degrees(r.alpha_rad), color=color, ls=ls, label=label)
        ax2.plot(o, r.tension_n[:, 0], color=color, ls=ls, lw=0.8, label=label)
        ax3.plot(o, 100 * r.strain[:, 0], color=color, ls=ls, lw=0.8, label=label)
    ax1.set_ylabel("pitch alpha [deg]")
    ax1.set_title(f"lqr-tension, the {pair} pair from the paper's start")
    ax2.set_ylabel("tension of tether 1 at the orbiter [N]")
    ax3.set_ylabel("strain of tether 1 at the orbiter [%]")
    ax3.set_xlabel("orbits")
    for ax in (ax1, ax2, ax3):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    return fig


def _row(key, t):
    pair, tethers, actuator, law = key.split("|")
    what = f"| {pair} | {tethers} | {'ideal servo' if actuator == 'servo' else 'winch'} | {law} |"
    if t["broke_at_orbits"] is not None:
        return what + f" breaks at {fmt(t['broke_at_orbits'], 3)} orbit | | | | | | |"
    return what + (f" no | {fmt(math.degrees(t['first_orbit_max_pitch_rad']), 3)} | "
                   f"{fmt(math.degrees(t['last_orbit_max_pitch_rad']), 3)} | {fmt(t['ratio'], 2)} | "
                   f"{fmt(t['max_tension_n'], 3)} | {fmt(100 * t['max_strain_of_breaking'], 2)} % | "
                   f"{fmt(100 * t['end_slack_fraction'], 2)} % |")


def note(m) -> str:
    rows = "\n".join(_row(k, t) for k, t in m["table"].items())
    winch = {k: t for k, t in m["table"].items() if "|with mass|winch|" in k}
    ok = all(t["broke_at_orbits"] is None and t["ratio"] <= RATIO_BOUND for t in winch.values())
    worst = max((t["ratio"] for t in winch.values() if t["broke_at_orbits"] is None), default=0)
    broke = [k for k, t in m["table"].items() if "|with mass|servo|" in k
             and t["broke_at_orbits"] is not None]
    slack = [t["end_slack_fraction"] for t in winch.values() if t["broke_at_orbits"] is None]
    lo, hi = (min(slack), max(slack)) if slack else (0.0, 0.0)
    return f"""# Study: the tension laws on ideal servos and through winches

Made by `python -m analyses.study_winch` ({m['orbits']:g} orbits of each pair from the paper's
start). Figure: `{STEM}_pitch_tension.png` (`lqr-tension` at 100 km). The winches are the
presets' (`winch-100km-two`, `winch-1km-two`: a 0.1 m drum, 20 N m, a 2 Hz speed loop and a
0.5 Hz tension loop); on the massless pairs the same winch with no least tension. The pitch
columns are the largest |pitch| in the first and in the last orbit.

| pair | tethers | actuator | law | a tether breaks | max pitch, orbit 1 [deg] | last orbit [deg] | last / first | largest tension [N] | largest strain, of breaking | slack at the subsatellite, of the time |
|---|---|---|---|---|---|---|---|---|---|---|
{rows}

Through the winches, with mass, every shipped tension law {"holds" if ok else "does **not** hold"}
both pairs without a break and with the last orbit's largest pitch at most
{fmt(RATIO_BOUND, 2)} of the first's (the worst: {fmt(worst, 2)}). On ideal servos with mass,
{len(broke)} of the {len(LAWS) * len(PAIRS)} runs break a tether: a commanded drop lets a
tether with mass fall slack and snap taut. The winch's least tension keeps the tethers taut at
the drum (the total tension stays the law's: the differential gives way), its tension loop
pays out into the first segment and damps the tether's axial waves, and its speed limit
bounds the snap. The heavy tethers' far ends are still slack for {fmt(100 * lo, 2)} to
{fmt(100 * hi, 2)} % of the time (the last column: the subsatellite bouncing on the tethers'
last segments, whose waves the drive at the other end damps only in part), without a break. On massless tethers the winch's lag costs little against the ideal servo.
"""


main = cli(run, note, STEM, "The tension laws on ideal servos and on winches, massless and "
           "with mass.", 2.0)

if __name__ == "__main__":
    main()
