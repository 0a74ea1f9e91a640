"""Study (beyond the paper): the tension laws on ideal servos and through winches, massless
and with mass.

The paper's two-tether pairs at 100 km and 1 km, 2 orbits from the paper's start, under the
shipped tension laws `lqr-tension`, `rate-damping` and `onoff` (`mpc-tension` through winches
is tested in tests/test_winch_tension.py, short): on ideal tension servos and on
winches (the presets' winch on each tether, the law driving its tension loop: docs "Winches"),
massless (`paper-*-two`) and as steel tethers with mass (`winch-*-two`: 7850 kg/m^3, 8 beads;
on ideal servos, the same case with its winches taken off). The measures: whether a tether
breaks and where, the largest |pitch| in the first and in the last orbit and their ratio, the
largest tension and strain, the least tension at the drum after the first hundredth of an
orbit, and how long a tether is slack at the subsatellite. The winches' runs with mass take most of the time (about a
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
            "min_drum_tension_n": float(r.tension_n[o > 0.01].min()),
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
        return what + f" breaks at {fmt(t['broke_at_orbits'], 3)} orbit | | | | | | | |"
    return what + (f" no | {fmt(math.degrees(t['first_orbit_max_pitch_rad']), 3)} | "
                   f"{fmt(math.degrees(t['last_orbit_max_pitch_rad']), 3)} | {fmt(t['ratio'], 2)} | "
                   f"{fmt(t['max_tension_n'], 3)} | {fmt(t['min_drum_tension_n'], 3)} | "
                   f"{fmt(100 * t['max_strain_of_breaking'], 2)} % | "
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
    drum = min((t["min_drum_tension_n"] for k, t in winch.items()
                if k.startswith("100 km") and t["broke_at_orbits"] is None), default=0.0)
    when = [t["broke_at_orbits"] for t in m["table"].values() if t["broke_at_orbits"] is not None]
    cost = []
    for pair in PAIRS:
        servo = m["table"].get(f"{pair}|massless|servo|lqr-tension")
        wound = m["table"].get(f"{pair}|massless|winch|lqr-tension")
        if servo and wound and servo["broke_at_orbits"] is None and wound["broke_at_orbits"] is None:
            ratio = wound["last_orbit_max_pitch_rad"] / servo["last_orbit_max_pitch_rad"]
            cost.append(f"{ratio:.2f} times the ideal servo's at {pair}")
    return f"""# Study: the tension laws on ideal servos and through winches

Made by `python -m analyses.study_winch` ({m['orbits']:g} orbits of each pair from the paper's
start). Figure: `{STEM}_pitch_tension.png` (`lqr-tension` at 100 km). The winches are the
presets' (`winch-100km-two`, `winch-1km-two`: a 0.1 m drum, 20 N m, a 2 Hz speed loop and a
0.5 Hz tension loop, least tensions 35 N and 0.05 N); on the massless pairs the same winch with
no least tension. The pitch columns are the largest |pitch| in the first and in the last orbit.

| pair | tethers | actuator | law | a tether breaks | max pitch, orbit 1 [deg] | last orbit [deg] | last / first | largest tension [N] | least tension at the drum [N] | largest strain, of breaking | slack at the subsatellite, of the time |
|---|---|---|---|---|---|---|---|---|---|---|---|
{rows}

Through the winches, with mass, `lqr-tension`, `rate-damping` and `onoff` each
{"hold" if ok else "do **not** all hold"} both pairs without a break and with the last orbit's
largest pitch at most {fmt(RATIO_BOUND, 2)} of the first's (the worst: {fmt(worst, 2)}). On ideal
servos with mass (and no least tension) {len(broke)} of the {len(LAWS) * len(PAIRS)} runs break a
tether{f", within {fmt(max(when), 2)} orbit" if when else ""}. The least tension asked of the
drives (35 N at 100 km) is not the least delivered: at the drum the tension falls to
{fmt(drum, 3)} N at its least at 100 km (the heavy tether's waves, by their look in the figure,
reaching the drum faster than the 0.5 Hz loop answers), and the far ends are slack for {fmt(100 * lo, 2)} to
{fmt(100 * hi, 2)} % of the time (the last column); none of it breaks a tether. On massless
tethers the winch's lag leaves `lqr-tension`'s last-orbit pitch at {"; ".join(cost) or "-"}: at
1 km, where the pitch is damped within an orbit, the lag is a larger share of what is left.
"""


main = cli(run, note, STEM, "The tension laws on ideal servos and on winches, massless and "
           "with mass.", 2.0)

if __name__ == "__main__":
    main()
