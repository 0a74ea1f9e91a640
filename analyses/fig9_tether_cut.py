"""Fig. 9 (beyond the paper): a tether cut, and every shipped law carrying on with the other.

`paper-1km-two` from the paper's start; tether 2 (aft) is cut at 0.5 orbit (``[[fault]] kind =
"tether-cut"``), uncontrolled and under each shipped law, which is bound again to the one
tether left (tethercontrol.runs.cuts). The measures: the distance against its rest value before
the cut, the remaining tether's largest strain against its breaking strain, and the pitch swing
in the last orbit.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, equilibrium, simulate
from tethercontrol.problem.faults import Fault

from ._common import cli, fmt

STEM = "fig9_tether_cut"
CASE = "paper-1km-two"
AT_ORBITS = 0.5
LAWS = (None, "lqr-reel-rate", "lqr-tension", "rate-damping", "onoff")
#: the distance within this fraction of its rest value, as the guide asks after a cut
DISTANCE_BOUND = 0.10


def _label(law):
    return "uncontrolled" if law is None else law


def run(orbits: float = 3.0, points_per_orbit: int = 500, laws=LAWS):
    system = case(CASE).replace(faults=(Fault("tether-cut", 2, at_orbits=AT_ORBITS),))
    rest = equilibrium(case(CASE)).length_m
    runs, table = {}, {}
    for law in laws:
        r = simulate(system, orbits=orbits, controller=law, points_per_orbit=points_per_orbit)
        o = r.theta / (2 * math.pi)
        after = r.theta > r.faults[0]["theta"]
        last = o >= o[-1] - 1.0
        table[_label(law)] = {
            "cut_at_orbits": r.faults[0]["theta"] / (2 * math.pi),
            "distance_after_over_rest": [float(r.length_m[after].min() / rest),
                                         float(r.length_m[after].max() / rest)],
            "remaining_strain_over_breaking": float(r.strain[:, 0].max()
                                                    / system.tethers[0].breaking_strain),
            "first_orbit_swing_rad": float(0.5 * np.ptp(r.alpha_rad[o < 1.0])),
            "last_orbit_swing_rad": float(0.5 * np.ptp(r.alpha_rad[last])),
            "cut_tension_after_n": float(np.abs(r.tension_n[after, 1]).max()),
        }
        runs[_label(law)] = r
    return {"orbits": orbits, "rest_length_m": rest, "table": table}, {"cut": _figure(runs)}


def _figure(runs):
    fig = Figure(figsize=(11, 9), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    dashes = ("-", "-", "--", "-", ":")
    for k, (name, r) in enumerate(runs.items()):
        x = r.theta / (2 * math.pi)
        free = name == "uncontrolled"
        style = dict(color="0.55" if free else f"C{k}", lw=0.8 if free else 1.3,
                     ls=dashes[k % len(dashes)], label=name, alpha=0.5 if free else 1.0,
                     zorder=1 if free else 2)
        ax1.plot(x, np.degrees(r.alpha_rad), **style)
        ax2.plot(x, r.length_m, **style)
        ax3.plot(x, r.tension_n[:, 0], **style)
    cut = next(iter(runs.values())).faults[0]["theta"] / (2 * math.pi)
    for ax in (ax1, ax2, ax3):
        ax.axvline(cut, color="k", ls=":", lw=1.0)
        ax.grid(True, alpha=0.3)
    ax1.set_ylabel("pitch α [deg]")
    ax1.set_title("a) pitch (dotted: tether 2 cut)")
    ax1.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    ax2.set_ylabel("distance L [m]")
    ax2.set_title("b) distance from the orbiter's centre of mass")
    ax3.set_ylabel("tension, tether 1 [N]")
    ax3.set_xlabel("orbit angle θ / 2π [orbits]")
    ax3.set_title("c) the tension of the tether that remains (tether 2's is zero after the cut; "
                  "uncontrolled, tether 1 goes slack and taut)")
    fig.suptitle(f"Fig. 9: tether 2 of {CASE} cut at {AT_ORBITS:g} orbit")
    return fig


def note(m) -> str:
    rows = []
    for name, t in m["table"].items():
        lo, hi = t["distance_after_over_rest"]
        rows.append(f"| {name} | {fmt(t['cut_at_orbits'], 4)} | {fmt(100 * (lo - 1), 3)} % .. "
                    f"{fmt(100 * (hi - 1), 3)} % | {fmt(100 * t['remaining_strain_over_breaking'], 3)} % | "
                    f"{fmt(math.degrees(t['first_orbit_swing_rad']), 3)} | "
                    f"{fmt(math.degrees(t['last_orbit_swing_rad']), 3)} |")
    ok = all(max(abs(t["distance_after_over_rest"][0] - 1), abs(t["distance_after_over_rest"][1] - 1))
             <= DISTANCE_BOUND and t["remaining_strain_over_breaking"] < 1.0
             for name, t in m["table"].items() if name != "uncontrolled")
    return f"""# Fig. 9: a tether cut

Made by `python -m analyses.fig9_tether_cut` ({m['orbits']:g} orbits of `{CASE}` from the
paper's start, tether 2 cut at {AT_ORBITS:g} orbit). Figure: `{STEM}_cut.png`. Each law is
bound again to the tether that remains (docs: "Faults").

| law | cut at [orbits] | distance after the cut, against its rest value ({fmt(m['rest_length_m'], 6)} m) | largest strain of tether 1, of its breaking strain | pitch swing, orbit 1 [deg] | last orbit [deg] |
|---|---|---|---|---|---|
{chr(10).join(rows)}

In closed loop the cut takes effect at the first controller sample at or after 0.5 orbit (the
second column). Tether 2 carries nothing from then on. With one tether at an offset attachment
the rest state hangs along the local vertical through it: the subsatellite swings towards that
pitch, and each law holds the distance {"within" if ok else "**not** within"}
{fmt(100 * DISTANCE_BOUND, 2)} % of its rest value with tether 1 below its breaking strain. The
LQRs, designed again on the one-tether model, damp the pitch through the reel's Coriolis force or
the attachment's lever; `rate-damping` and `onoff` keep only their radial PD (no tension
difference is left), and the pitch decays more slowly.
"""


main = cli(run, note, STEM, "A tether cut at 1 km, uncontrolled and under every shipped law.", 3.0)

if __name__ == "__main__":
    main()
