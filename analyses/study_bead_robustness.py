"""Study (beyond the paper): the shipped laws, designed on massless tethers, on tethers with mass.

Every shipped fixed-length law (`lqr-reel-rate`, `lqr-tension`, `rate-damping`, `onoff`) and
the `lqr-reel-rate` law fed by the `ekf` run on the bead plant (:mod:`tethercontrol.model.beads`,
steel, 7850 kg/m^3) beside the massless plant they were designed on:

* 100 km (`paper-100km-two`, 8 beads per tether: each tether weighs as much as the
  subsatellite), undamped as in the paper;
* 1 km (`paper-1km-two`, 4 beads per tether), with a material damping of 1 ms in both plants:
  undamped, the light beads of the tether that goes slack bounce on their segments (23 000
  slack/taut events in 0.05 orbits with 8 beads) and a run takes minutes. The estimator-fed run
  is left out here: the EKF refuses damped tethers (its censored tension model does not carry
  the damping's jump at a taut transition).

Each law runs as shipped, which binds it to the plant's rest position with the tether's weight in
the tensions (:func:`tethercontrol.linear.beadmodes.operating_point`), and, at 100 km, also as bound to
the massless model (its operating point too): that is what a law designed without the tether's
mass does. The measures: the largest |alpha| in the first and last orbit (does it still damp
pitch?), and the largest string deflection of tether 1 from its chord in the last orbit against
the uncontrolled run's (does it excite the string modes?).
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import simulate
from tethercontrol.design.files import load_design
from tethercontrol.design.laws import bind_design
from tethercontrol.errors import SimulationError
from tethercontrol.problem.casefile import load_case

from ._common import cli, fmt
from .study_bead_convergence import DENSITY, deflections

STEM = "study_bead_robustness"
LAWS = ("lqr-reel-rate", "lqr-tension", "rate-damping", "onoff")
CASES = {"100km": ("paper-100km-two", 8, ()), "1km": ("paper-1km-two", 4, ("tether.damping_s=0.001",))}


def plants(key):
    name, n, extra = CASES[key]
    massless = load_case(name, list(extra))
    return massless, load_case(name, [f"tether.density_kg_m3={DENSITY}", f"tether.beads={n}",
                                      *extra])


def as_designed(law: str, massless):
    """The law bound to the massless model, gains and operating point, with its actuator."""
    design = load_design(law)
    a = design.actuator
    act = ({"kind": a.kind, "tension_max_n": a.tension_max_n, "lag_s": a.lag_s} if a.kind == "tension"
           else {"kind": a.kind, "reel_rate_max_m_s": a.reel_rate_max_m_s,
                 "reel_accel_max_m_s2": a.reel_accel_max_m_s2})
    return bind_design(design, massless).controller, act


def measure(r, beaded: bool) -> dict:
    o = r.theta / (2 * math.pi)
    last = o >= o[-1] - 1.0
    m = {"alpha_first": float(np.max(np.abs(r.alpha_rad[o <= 1.0]))),
         "alpha_last": float(np.max(np.abs(r.alpha_rad[last]))),
         "theta": r.theta, "alpha": r.alpha_rad, "failed": None}
    m["ratio"] = m["alpha_last"] / m["alpha_first"]
    if beaded:
        _, d_in, d_out = deflections(r, 1)
        m["string_m"] = float(np.max(np.hypot(d_in, d_out)[last]))
    return m


def one(system, orbits, points, beaded, **kw):
    try:
        return measure(simulate(system, orbits=orbits, points_per_orbit=points, **kw), beaded)
    except SimulationError as e:  # a law that loses the subsatellite: say so, with why
        return {"failed": str(e).split(";")[0]}


def run(orbits: float = 2.0, points_per_orbit: int = 400, laws=LAWS, cases=tuple(CASES)):
    m = {"orbits": orbits, "cases": {}}
    for key in cases:
        massless, beaded = plants(key)
        c = {"free": one(beaded, orbits, points_per_orbit, True),
             "free_massless": one(massless, orbits, points_per_orbit, False)}
        for law in laws:
            c[law] = {"massless": one(massless, orbits, points_per_orbit, False, controller=law),
                      "beads": one(beaded, orbits, points_per_orbit, True, controller=law)}
            if key == "100km":
                ctrl, act = as_designed(law, massless)
                c[law]["beads_as_designed"] = one(beaded, orbits, points_per_orbit, True,
                                                  controller=ctrl, actuator=act)
        if "lqr-reel-rate" in laws and key == "100km":  # (the EKF refuses damped tethers)
            c["ekf"] = {v: one(s, orbits, points_per_orbit, v == "beads",
                               controller="lqr-reel-rate", estimator="ekf")
                        for v, s in (("massless", massless), ("beads", beaded))}
        m["cases"][key] = c
    return m, {"pitch": _pitch_figure(m, laws), "strings": _string_figure(m, laws)}


def _pitch_figure(m, laws) -> Figure:
    keys = list(m["cases"])
    fig = Figure(figsize=(11, 3.6 * len(keys)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(keys), 1))
    for ax, key in zip(axes, keys, strict=True):
        c = m["cases"][key]
        runs = [(law, c[law]) for law in laws] + ([("lqr-reel-rate + ekf", c["ekf"])]
                                                  if "ekf" in c else [])
        for k, (label, d) in enumerate(runs):
            for variant, ls, lab in (("massless", ":", " (massless)"), ("beads", "-", " (mass)")):
                r = d[variant]
                if r["failed"] is None:
                    ax.plot(r["theta"] / (2 * math.pi), np.degrees(r["alpha"]), ls=ls,
                            color=f"C{k}", lw=0.9, label=label + lab)
        ax.set_ylabel("pitch α [deg]")
        ax.set_title(f"{CASES[key][0]}: dotted massless plant, solid with tether mass "
                     f"({CASES[key][1]} beads per tether)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="x-small")
    axes[-1].set_xlabel("orbit angle θ / 2π [orbits]")
    fig.suptitle("The shipped laws (designed on massless tethers) on tethers with mass")
    return fig


def _string_figure(m, laws) -> Figure:
    keys = list(m["cases"])
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(keys)))
    for ax, key in zip(axes, keys, strict=True):
        c = m["cases"][key]
        labels = ["uncontrolled"] + list(laws) + (["lqr-reel-rate + ekf"] if "ekf" in c else [])
        vals = [c["free"].get("string_m", math.nan)] + [
            c[law]["beads"].get("string_m", math.nan) for law in laws]
        if "ekf" in c:
            vals.append(c["ekf"]["beads"].get("string_m", math.nan))
        ax.bar(range(len(vals)), vals, color=["0.6"] + [f"C{k}" for k in range(len(vals) - 1)])
        ax.set_xticks(range(len(vals)), labels, rotation=30, ha="right")
        ax.set_ylabel("largest deflection of tether 1 from its chord, last orbit [m]")
        ax.set_title(CASES[key][0])
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("String vibration left by each law (a failed run has no bar)")
    return fig


def _cell(d, key, digits=3):
    if d.get("failed"):
        return "**fails**"
    return fmt(d[key], digits)


def note(m) -> str:
    out = [f"""# The shipped laws on tethers with mass: robustness and spillover

Made by `python -m analyses.{STEM}` ({m['orbits']:g} orbits each). Figures:
`{STEM}_pitch.png`, `{STEM}_strings.png`. The laws were designed on massless tethers; the plant
here has steel tethers of 0.5 mm (at 100 km each weighs 154 kg, the subsatellite 150 kg).
"As shipped": bound to a case with mass, a law keeps its massless gains and takes the bead
model's rest position and tensions (with the tether's weight) as its operating point. "As
designed": bound to the massless model, operating point included.
"""]
    for key, c in m["cases"].items():
        name, n, extra = CASES[key]
        rows = []
        for law in [k for k in c if k not in ("free", "free_massless", "ekf")] + (
                ["ekf"] if "ekf" in c else []):
            d = c[law]
            label = "lqr-reel-rate + ekf" if law == "ekf" else law
            ad = d.get("beads_as_designed")
            rows.append(
                f"| `{label}` | {_cell(d['massless'], 'ratio')} | {_cell(d['beads'], 'ratio')} | "
                + (f"{_cell(ad, 'ratio')} | " if ad is not None else "| ")
                + f"{_cell(d['beads'], 'alpha_last')} | {_cell(d['beads'], 'string_m')} |")
        fr = c["free"]
        out.append(f"""
## {name} ({n} beads per tether{', ' + ', '.join(extra) if extra else ''})

Uncontrolled: largest |α| {_cell(c['free_massless'], 'alpha_first')} rad (massless) and
{_cell(fr, 'alpha_first')} rad (with mass) in orbit 1; the tether's string deflection in the last
orbit {_cell(fr, 'string_m')} m.

| law | last / first orbit max \\|α\\|, massless | with mass, as shipped | with mass, as designed | last orbit max \\|α\\| [rad], with mass | string deflection, last orbit [m] |
|---|---|---|---|---|---|
{chr(10).join(rows)}
""")
        fails = [f"`{law}` ({v}): {c[law][v]['failed']}" for law in c
                 if law not in ("free", "free_massless") for v in c[law]
                 if isinstance(c[law][v], dict) and c[law][v].get("failed")]
        if fails:
            out.append("Failed runs: " + "; ".join(fails) + ".\n")
    out.append(_findings(m))
    return "\n".join(out)


def _findings(m) -> str:
    return """## Reading the tables

- A ratio below 1 means the law still damps pitch on that plant; a failed run lost the
  subsatellite (a tether past its breaking strain, or the run's integration failed).
- The string deflection with a law against the uncontrolled run's says whether the law feeds the
  string modes (spillover): a tension law moves the reel end of the tether, where the string
  modes have their node, and a reel-rate law does too.
- "As designed" at 100 km shows what the shipped operating point does: bound to the massless
  model's rest tensions and lengths, `lqr-reel-rate` reads the tether's weight as an error and
  damps pitch about half as well. The tension laws break a tether with mass either way: they
  command zero tension on one tether at times, and an ideal servo then lets a tether with mass
  fall away from the reel, to snap taut when the tension returns.
"""


main = cli(run, note, STEM, "The shipped laws on tethers with mass: robustness and spillover.", 2.0)

if __name__ == "__main__":
    main()
