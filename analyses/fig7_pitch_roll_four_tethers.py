"""Fig. 7 (beyond the paper): pitch and roll damped together with four tethers, L = 1 km.

The paper: "the roll motion can also be damped using a similar procedure if the offsets are not
confined to the orbital plane". Case `four-tether-1km`: attachments at c = +-5 m along track (as
in the paper) and a = +-5 m along the orbit normal. Every shipped law runs on it; the figure sets
pitch and roll beside the uncontrolled motion, in the style of Fig. 6, and the note gives the
largest |alpha| and |gamma| per orbit.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, modes, simulate

from ._common import cli, fmt

STEM = "fig7_pitch_roll_four_tethers"
CASE = "four-tether-1km"
LAWS = ("onoff", "rate-damping", "lqr-tension", "lqr-reel-rate")
#: the required bound on (largest in orbit 4) / (largest in orbit 1), pitch and roll alike
BOUND = {"onoff": 0.3, "rate-damping": 0.1, "lqr-tension": 0.1, "lqr-reel-rate": 0.1}


def per_orbit_largest(r, x):
    """The largest |x| in each orbit (the last one may be partial)."""
    o = r.theta / (2 * math.pi)
    n = max(1, math.ceil(o[-1] - 1e-9))
    return [float(np.max(np.abs(x[(o >= k) & (o <= k + 1)]))) for k in range(n)]


def run(orbits: float = 4.0, points_per_orbit: int = 1000):
    system = case(CASE)
    free = simulate(system, orbits=orbits, points_per_orbit=points_per_orbit)
    runs = {law: simulate(system, orbits=orbits, points_per_orbit=points_per_orbit, controller=law)
            for law in LAWS}
    ctrl = {m.name: m.controllable for m in modes(system, inputs="tension")}
    m = {"orbits": orbits, "case": CASE, "roll_controllable_tension": ctrl["roll"],
         "uncontrolled": {"alpha": per_orbit_largest(free, free.alpha_rad),
                          "gamma": per_orbit_largest(free, free.gamma_rad)}}
    for law, r in runs.items():
        a, g = per_orbit_largest(r, r.alpha_rad), per_orbit_largest(r, r.gamma_rad)
        m[law] = {"alpha": a, "gamma": g, "alpha_ratio": a[-1] / a[0], "gamma_ratio": g[-1] / g[0],
                  "min_tension_n": float(r.tension_n.min()),
                  "max_tension_n": float(r.tension_n.max()),
                  "switches": r.controller.get("switches", 0)}
    fig = Figure(figsize=(11, 8), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    x = free.theta / (2 * math.pi)
    for ax, key, what in ((ax1, "alpha_rad", "pitch α"), (ax2, "gamma_rad", "roll γ")):
        ax.plot(x, np.degrees(getattr(free, key)), color="0.6", lw=0.9, label="uncontrolled")
        for k, (law, r) in enumerate(runs.items()):
            ax.plot(r.theta / (2 * math.pi), np.degrees(getattr(r, key)), color=f"C{k}", lw=0.9,
                    label=law)
        ax.set_ylabel(f"{what} [deg]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    ax1.set_title("a) pitch")
    ax2.set_title("b) roll (reached through the out-of-plane attachments a = ±5 m)")
    ax2.set_xlabel("orbit angle θ / 2π [orbits]")
    fig.suptitle("Fig. 7: pitch and roll damped with four tethers, L = 1 km "
                 "(attachments c = ±5 m and a = ±5 m)")
    return m, {"pitch_roll": fig}


def note(m) -> str:
    rows = []
    for law in LAWS:
        d = m[law]
        ok = "yes" if max(d["alpha_ratio"], d["gamma_ratio"]) <= BOUND[law] else "**no**"
        rows.append(f"| `{law}` | {fmt(math.degrees(d['alpha'][0]), 3)} | "
                    f"{fmt(math.degrees(d['alpha'][-1]), 3)} | {fmt(d['alpha_ratio'], 3)} | "
                    f"{fmt(math.degrees(d['gamma'][0]), 3)} | {fmt(math.degrees(d['gamma'][-1]), 3)} | "
                    f"{fmt(d['gamma_ratio'], 3)} | {BOUND[law]:g} | {ok} | "
                    f"{fmt(d['min_tension_n'], 3)} .. {fmt(d['max_tension_n'], 3)} |")
    u = m["uncontrolled"]
    return f"""# Fig. 7: pitch and roll damped together with four tethers at 1 km

Made by `python -m analyses.fig7_pitch_roll_four_tethers` ({m['orbits']:g} orbits, case
`{m['case']}`, every shipped law). Figure: `{STEM}_pitch_roll.png`. This goes beyond the paper,
which only says that roll "can also be damped using a similar procedure if the offsets are not
confined to the orbital plane".

With attachments in the orbital plane roll is uncontrollable (`tethercontrol modes paper-1km-two`
says so); with a = ±5 m it is controllable (PBH test with tension inputs:
{'yes' if m['roll_controllable_tension'] else 'no'}). Uncontrolled, the largest |α| and |γ| stay at
{fmt(math.degrees(u['alpha'][0]), 3)} and {fmt(math.degrees(u['gamma'][0]), 3)} deg in orbit 1
and {fmt(math.degrees(u['alpha'][-1]), 3)} and {fmt(math.degrees(u['gamma'][-1]), 3)} deg in the
last orbit.

| law | max \\|α\\| orbit 1 [deg] | last orbit [deg] | ratio | max \\|γ\\| orbit 1 [deg] | last orbit [deg] | ratio | required bound | met | tensions [N] |
|---|---|---|---|---|---|---|---|---|---|
{chr(10).join(rows)}

How the laws reach roll:

- `onoff` (Eq. 18 generalized): the whole tension goes to the tether whose attachment removes the
  most pitch and roll energy, the largest lever `c_j α' − a_j γ'`; with the paper's pair it is
  Eq. (18). It switches {m['onoff']['switches']} times. As in Fig. 6 it ends in a small limit
  cycle at the hysteresis band, hanging below one attachment at a time.
- `rate-damping`: the least-norm split of the tension changes that gives the radial PD's total
  and pitch and roll torques for damping ratio 0.5 each (`roll_damping_ratio` defaults to
  `pitch_damping_ratio`), saturated so that no tether pushes.
- `lqr-tension`, `lqr-reel-rate`: the same Riccati design as for two tethers, now on a model in
  which roll is controllable. The reel-rate design weighs the roll rate four times harder than
  the pitch rate (`max_gamma_dtheta = 0.005`): roll gets no help from the Coriolis force of a
  common reel rate, only from differential tension, which the tension weight keeps small.

What this figure does not show: at 100 km the same 5 m offsets give roll a lever 100 times
smaller against the same gravity gradient (torque per unit tension ∝ a/L), and no shipped law
damps roll appreciably in 4 orbits there (`four-tether-100km`).
"""


main = cli(run, note, STEM, "Fig. 7: pitch and roll damping with four tethers at 1 km.", 4.0)

if __name__ == "__main__":
    main()
