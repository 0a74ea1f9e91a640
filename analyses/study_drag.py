"""Study: the trailing rest state in air, against the subsatellite's altitude.

`paper-100km-two` (two 100 km, 0.5 mm steel tethers, 150 kg) with the orbiter raised so that the
subsatellite rests from 100 to 200 km, in the NRLMSIS 2.1 atmosphere (moderate activity: F10.7 =
150, Ap = 15, at noon at 0 deg N 0 deg E on the June solstice), air at rest in the inertial frame,
the subsatellite with 1 m^2 at Cd 2.2 and the tethers at Cd 2.2 on their diameter: the trailing
angle and the tension at each tether's attachment, massless (:func:`tethercontrol.equilibrium`)
and with the tethers' mass (7850 kg/m^3, 8 beads: :func:`tethercontrol.linear.beadmodes.bead_equilibrium`),
with the tethers' share of the drag the subsatellite is held against.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import equilibrium, load_case
from tethercontrol.errors import ConfigurationError
from tethercontrol.linear.beadmodes import bead_equilibrium
from tethercontrol.model import drag, kinematics, plant
from tethercontrol.problem.build import build_problem

from ._common import cli, fmt

STEM = "study_drag"
CASE = "paper-100km-two"
AIR = ["atmosphere.model=nrlmsis", 'atmosphere.date="2026-06-21T12:00"', "atmosphere.f107=150",
       "atmosphere.ap=15", "subsatellite.drag_area_m2=1.0"]
#: the subsatellite's altitudes [m] the orbiter is placed for (with the tether vertical)
ALTITUDES_M = np.arange(100e3, 200.1e3, 5e3)


def _system(h_sub, mass: bool):
    sets = [f"orbit.altitude_m={float(h_sub) + 100e3!r}", *AIR]
    if mass:
        sets += ["tether.density_kg_m3=7850", "tether.beads=8"]
    return load_case(CASE, sets)


def _massless(s):
    eq = equilibrium(s)
    if not eq.exists:
        return None
    prob = build_problem(s)
    air = drag.air_state(0.0, prob.model)
    on_sub = prob.model.copy()
    on_sub["cd_tether"] = 0.0  # the subsatellite's own drag alone
    total = np.array(drag.drag_force(0.0, eq.state, prob.model, prob.act))
    own = np.array(drag.drag_force(0.0, eq.state, on_sub, prob.act))
    return {"alpha_rad": eq.alpha_rad, "tensions_n": list(eq.tensions_n),
            "altitude_m": float(s.orbit.altitude_m + prob.scaling.length_m(eq.state[1])),
            "tether_share": float(1.0 - own[2] / total[2]),
            "speed_m_s": float(prob.scaling.length_rate_m_s(air[0]))}


def _with_mass(s):
    try:
        prob, y = bead_equilibrium(s)
    except ConfigurationError as exc:  # (no beaded rest state found: reported, not drawn)
        return {"error": str(exc)}
    alpha, _, _ = kinematics.angles(y[:3])
    lam = plant.tensions_and_strains(np.zeros(1), y[None], prob.model, prob.act)[0][0]
    return {"alpha_rad": float(alpha), "tensions_n": prob.scaling.force_n(lam).tolist(),
            "altitude_m": float(s.orbit.altitude_m + prob.scaling.length_m(y[1]))}


def run(altitudes_m=ALTITUDES_M):
    rows = []
    for h in altitudes_m:
        rows.append({"target_m": float(h), "massless": _massless(_system(h, False)),
                     "mass": _with_mass(_system(h, True))})
    ok = [r for r in rows if r["massless"] is not None and "error" not in r["mass"]]
    m = {"rows": rows,
         "alpha_100_rad": ok[0]["massless"]["alpha_rad"], "alpha_200_rad": ok[-1]["massless"]["alpha_rad"],
         "mass_alpha_100_rad": ok[0]["mass"]["alpha_rad"],
         "share_100": ok[0]["massless"]["tether_share"], "share_200": ok[-1]["massless"]["tether_share"],
         "missing": [r["target_m"] for r in rows if r not in ok],
         "lowest_altitude_m": ok[0]["massless"]["altitude_m"],
         "tension_low_n": ok[0]["massless"]["tensions_n"][0],
         "tension_high_n": ok[-1]["massless"]["tensions_n"][0],
         "mass_ratio_200": ok[-1]["mass"]["tensions_n"][0] / ok[-1]["massless"]["tensions_n"][0]}
    return m, {"trailing": _figure(ok)}


def _figure(rows):
    fig = Figure(figsize=(11, 7.5), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, sharey=True)
    for key, style, label in (("massless", "C0-o", "massless tethers"),
                              ("mass", "C3-s", "steel tethers with mass (8 beads)")):
        h = np.array([r[key]["altitude_m"] for r in rows]) / 1e3
        a = np.degrees([r[key]["alpha_rad"] for r in rows])
        T = np.array([r[key]["tensions_n"] for r in rows])
        ax1.plot(a, h, style, ms=4, label=label)
        ax2.plot(T[:, 0], h, style, ms=4, label=f"{label}: tether 1 (forward)")
        ax2.plot(T[:, 1], h, style.replace("-", "--"), ms=4, mfc="none",
                 label=f"{label}: tether 2 (aft)")
    ax1.set_xscale("log")
    ax1.set_xlabel("trailing angle α behind the vertical [deg]")
    ax1.set_ylabel("subsatellite altitude at rest [km]")
    ax1.set_title("a) trailing angle")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize="small")
    ax2.set_xlabel("tension at the attachment [N]")
    ax2.set_title("b) tensions")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize="small", loc="center")
    fig.suptitle("paper-100km-two in the NRLMSIS 2.1 air (F10.7 150, Ap 15), subsatellite 1 m² "
                 "at Cd 2.2, tethers Cd 2.2: the rest state against altitude")
    return fig


def note(m) -> str:
    lines = ["| subsatellite altitude [km] | α massless [deg] | α with mass [deg] | tensions massless [N] "
             "| tensions with mass [N] | tethers' share of the drag |", "|---|---|---|---|---|---|"]
    for r in m["rows"]:
        a, b = r["massless"], r["mass"]
        if a is None or "error" in b:
            lines.append(f"| {fmt(r['target_m'] / 1e3, 4)} (target) | no rest state | | | | |")
            continue
        lines.append(f"| {fmt(a['altitude_m'] / 1e3, 4)} | {fmt(math.degrees(a['alpha_rad']), 3)} | "
                     f"{fmt(math.degrees(b['alpha_rad']), 3)} | {fmt(a['tensions_n'][0], 3)}, "
                     f"{fmt(a['tensions_n'][1], 3)} | {fmt(b['tensions_n'][0], 3)}, "
                     f"{fmt(b['tensions_n'][1], 3)} | {fmt(100 * a['tether_share'], 2)} % |")
    table = "\n".join(lines)
    missing = (f"\n\nNo rest state was found with the orbiter placed for {', '.join(fmt(h / 1e3, 4) for h in m['missing'])} km."
               if m["missing"] else "")
    return f"""# Study: the trailing rest state in air

`python -m analyses.study_drag`. Figure: `{STEM}_trailing.png`. `paper-100km-two` with the orbiter
raised so that the subsatellite rests from 100 to 200 km, in the NRLMSIS 2.1 atmosphere (F10.7 150,
Ap 15, noon at 0° N 0° E on 21 June 2026), air at rest in the inertial frame; the subsatellite has
1 m² at Cd 2.2 and the tethers Cd 2.2 on their 0.5 mm diameter. The altitude in the table is the
subsatellite's at rest: it rises as the tethers trail.

- The subsatellite trails by {fmt(math.degrees(m['alpha_200_rad']), 2)}° at 200 km and by
  {fmt(math.degrees(m['alpha_100_rad']), 3)}° with the orbiter placed for 100 km (with the
  tethers' mass: {fmt(math.degrees(m['mass_alpha_100_rad']), 3)}°; their weight adds to the
  gravity gradient's pull, which holds them nearer the vertical). Trailing, the subsatellite rises:
  the lowest rest altitude is {fmt(m['lowest_altitude_m'] / 1e3, 4)} km.
- The tethers take {fmt(100 * m['share_100'], 2)} to {fmt(100 * m['share_200'], 2)} % of the drag the
  subsatellite is held against (massless tethers, their lumped share): the lowest scale height of a
  0.5 mm tether has the area of several square metres, against the subsatellite's one.
- Down to about 125 km the tensions hardly change: the drag is small beside the gravity gradient's
  pull. Lower, where the tethers trail by tens of degrees, they fall (to {fmt(m['tension_low_n'], 3)} N
  from {fmt(m['tension_high_n'], 3)} N on the forward tether): the flow across a tilted tether pushes
  it normal to itself, up towards the orbiter as well as back, and takes part of the load.
- With mass the tension at the attachment carries the tethers' weight too:
  {fmt(m['mass_ratio_200'], 3)} times the massless tension at 200 km.{missing}

{table}
"""


main = cli(run, note, STEM, "The trailing rest state in air against the subsatellite's altitude.")

if __name__ == "__main__":
    main()
