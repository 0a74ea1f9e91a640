"""Fig. 8 (beyond the paper): retrieval and deployment under control, set against Fig. 4.

The paper's Fig. 4: retrieved from 1 km at K = 0.2 (Eq. 17), the subsatellite's pitch grows until
it tumbles, two tethers or one. The paper asks how effective the two-tether system is "during
stationkeeping as well as retrieval phases". Here the shipped `retrieval-lqr` (a gain-scheduled
LQR on the common reel rate, tethercontrol/laws.py) runs the paper's 1 km and 100 km retrievals
and two deployments (K = -0.2) from the presets' own start, for 2 orbits (deployments: 1.83, the
time the program takes to go tenfold). The required bounds: max |alpha| <= 0.15 rad, max |gamma| <=
0.3 rad, tensions >= 0 and within the actuator limits, final length within 3x of the program's.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, load_design, simulate

from ._common import cli, fmt

STEM = "fig8_controlled_retrieval"
#: (case, orbits): the paper's retrievals for 2 orbits, the deployments while the program goes
#: tenfold (ln 10 / 0.2 rad = 1.83 orbits)
RUNS = (("paper-retrieval-1km-two", 2.0), ("paper-retrieval-100km-two", 2.0),
        ("deployment-300m-two", 1.83), ("deployment-1km-two", 1.83))
#: the classic baseline (Rupp's tension law on the program's distance, no pitch feedback)
BASELINE = ("paper-retrieval-1km-two", 2.0, "rupp")
ALPHA_MAX, GAMMA_MAX, LENGTH_FACTOR = 0.15, 0.3, 3.0


def _measures(system, r, orbits, law="retrieval-lqr"):
    program = system.tethers[0].length_m * math.exp(-system.reel.rate_constant * 2 * math.pi * orbits)
    final = float(r.length_m[-1])
    act = load_design(law).actuator
    if act.kind == "reel-rate":
        # the commands, before the actuator's limit (the delivered rates never exceed it)
        reel = max(float(np.max(np.abs(r.extra[f"reel_rate_cmd_{j}_m_s"])))
                   for j in range(1, system.n_tethers + 1))
        inside = reel < act.reel_rate_max_m_s
    else:  # tension servos: the commanded tensions inside [0, tension_max_n]
        cmd = np.column_stack([r.extra[f"tension_cmd_{j}_n"] for j in range(1, system.n_tethers + 1)])
        reel, inside = float("nan"), bool(np.all((cmd >= 0) & (cmd < act.tension_max_n)))
    m = {"orbits": orbits, "max_alpha_rad": float(np.max(np.abs(r.alpha_rad))),
         "max_gamma_rad": float(np.max(np.abs(r.gamma_rad))),
         "min_tension_n": float(r.tension_n.min()), "max_tension_n": float(r.tension_n.max()),
         "max_reel_rate_m_s": reel, "reel_rate_limit_m_s": act.reel_rate_max_m_s, "law": law,
         "final_length_m": final, "program_length_m": program,
         "length_factor": max(final / program, program / final),
         "slack_fraction": float(np.mean(r.tension_n == 0.0)), "wall_s": r.wall_s}
    m["met"] = bool(m["max_alpha_rad"] <= ALPHA_MAX and m["max_gamma_rad"] <= GAMMA_MAX
                    and inside
                    and m["length_factor"] <= LENGTH_FACTOR)
    return m


def run(orbits: float | None = None, points_per_orbit: int = 1000):
    """``orbits`` shortens every run to that many orbits (for tests); by default each its own."""
    runs, m = {}, {"runs": {}}
    for name, own in RUNS:
        n_orb = own if orbits is None else min(own, orbits)
        system = case(name)
        r = simulate(system, orbits=n_orb, points_per_orbit=points_per_orbit,
                     controller="retrieval-lqr")
        runs[name] = r
        m["runs"][name] = _measures(system, r, n_orb)
    name, own, law = BASELINE
    n_orb = own if orbits is None else min(own, orbits)
    base = simulate(case(name), orbits=n_orb, points_per_orbit=points_per_orbit, controller=law)
    m["baseline"] = {name: _measures(case(name), base, n_orb, law)}
    free_orb = RUNS[0][1] if orbits is None else min(RUNS[0][1], orbits)
    free = simulate(case(RUNS[0][0]), orbits=free_orb, points_per_orbit=points_per_orbit)
    big = np.nonzero(np.abs(free.alpha_rad) > 0.5)[0]
    m["uncontrolled_1km"] = {"max_alpha_rad": float(np.max(np.abs(free.alpha_rad))),
                             "leaves_half_radian_orbits": (float(free.theta[big[0]] / (2 * math.pi))
                                                           if big.size else None)}
    return m, {"retrieval": _figure(runs, free, base)}


def _figure(runs, free, base):
    fig = Figure(figsize=(11, 10), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    x = free.theta / (2 * math.pi)
    ax1.plot(x, free.alpha_rad, color="0.6", lw=0.9, label="1 km retrieval, uncontrolled (Fig. 4)")
    xb = base.theta / (2 * math.pi)
    ax1.plot(xb, base.alpha_rad, color="k", lw=0.9, ls=":", label="1 km retrieval, Rupp's tension law")
    ax2.plot(xb, base.gamma_rad, color="k", lw=0.9, ls=":", label="1 km retrieval, Rupp's tension law")
    for k, (name, r) in enumerate(runs.items()):
        xo = r.theta / (2 * math.pi)
        style = dict(color=f"C{k}", lw=1.0, ls="-" if "retrieval" in name else "--")
        ax1.plot(xo, r.alpha_rad, label=f"{name}, retrieval-lqr", **style)
        ax2.plot(xo, r.gamma_rad, label=name, **style)
        ax3.plot(xo, r.length_m / r.length_m[0], label=name, **style)
        s = case(name)
        ax3.plot(xo, np.exp(-s.reel.rate_constant * r.theta), color=f"C{k}", lw=0.6, ls=":")
    for ax, lim in ((ax1, ALPHA_MAX), (ax2, GAMMA_MAX)):
        ax.axhline(lim, color="k", lw=0.6, ls="-.")
        ax.axhline(-lim, color="k", lw=0.6, ls="-.", label=f"required bound ±{lim:g} rad")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    ax1.set_ylim(-0.5, 0.5)
    ax1.set_ylabel("pitch α [rad]")
    ax1.set_title("a) pitch (the uncontrolled 1 km retrieval leaves the axis and tumbles)")
    ax2.set_ylabel("roll γ [rad]")
    ax2.set_title("b) roll (with in-plane attachments no reel rate reaches it linearly: it grows like L(0)/L)")
    ax3.set_yscale("log")
    ax3.set_ylabel("distance L / L(0)")
    ax3.set_xlabel("orbit angle θ / 2π [orbits]")
    ax3.set_title("c) distance (dotted: the case's program, Eq. 17 with K = ±0.2)")
    ax3.grid(True, which="both", alpha=0.3)
    ax3.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    fig.suptitle("Fig. 8: retrieval and deployment under control (retrieval-lqr), against Fig. 4")
    return fig


def note(m) -> str:
    rows = []
    for name, d in [*m["runs"].items(), *m["baseline"].items()]:
        rows.append(f"| `{name}` | `{d['law']}` | {d['orbits']:g} | {fmt(d['max_alpha_rad'], 3)} | "
                    f"{fmt(d['max_gamma_rad'], 3)} | {fmt(d['min_tension_n'], 3)} .. "
                    f"{fmt(d['max_tension_n'], 3)} | {fmt(d['max_reel_rate_m_s'], 3)} | "
                    f"{fmt(d['final_length_m'], 4)} | {fmt(d['program_length_m'], 4)} | "
                    f"{fmt(d['length_factor'], 3)} | {fmt(100 * d['slack_fraction'], 2)} % | "
                    f"{'yes' if d['met'] else '**no**'} |")
    u = m["uncontrolled_1km"]
    leaves = ("never" if u["leaves_half_radian_orbits"] is None
              else f"at {fmt(u['leaves_half_radian_orbits'], 3)} orbits")
    return f"""# Fig. 8: retrieval and deployment under control, against Fig. 4

Made by `python -m analyses.fig8_controlled_retrieval` (the shipped `retrieval-lqr`, every run
from its preset's start). Figure: `{STEM}_retrieval.png`. Uncontrolled, the 1 km retrieval of
Fig. 4 passes |α| = 0.5 rad {leaves} and reaches {fmt(u['max_alpha_rad'], 3)} rad: it tumbles.

| case | law | orbits | max \\|α\\| [rad] | max \\|γ\\| [rad] | tensions [N] | max reel command [m/s] | final L [m] | program's L [m] | factor | time a tether is slack | bounds met |
|---|---|---|---|---|---|---|---|---|---|---|---|
{chr(10).join(rows)}

Bounds: max |α| <= {ALPHA_MAX:g} rad, max |γ| <= {GAMMA_MAX:g} rad, reel commands inside the
actuator's {fmt(m['runs'][RUNS[0][0]]['reel_rate_limit_m_s'], 3)} m/s (never clipped; tensions are
>= 0 by the tether's nature), final length within {LENGTH_FACTOR:g}x of the program's.

How it works, and what it gives up:

- A steady retrieval at rate k holds pitch where the Coriolis torque balances the gravity
  gradient, 3 sin α cos α = 2k (0.14 rad at the program's K = 0.2; 0.13 from the small-angle
  form 3α = 2k), and
  anti-damps pitch and roll by 2k α'. The law follows Eq. (17) at k = min(K, 0.75 sin 2α₀), the
  fastest rate whose Coriolis pitch stays at α₀ (`pitch_offset_rad` = 0.09 for retrieval,
  k = 0.134; `deployment_pitch_offset_rad` = 0.12 for deployment, which damps pitch instead): it
  gives up a third of the retrieval speed to keep the margin to 0.15 rad for the swing.
- The common reel rate is the actuator: moving the load from one tether to the other gives a
  torque of a few N m (at most the 0.63 N tension, 3 m Ω² L, times the 5 m offset) against a
  Coriolis torque of about 80 N m at 1 km (2 m Ω |dL/dt| L = 84 N m at K = 0.2), so
  the LQR acts through the common rate, on the frozen-length model linearized about the
  retrieving state (`laws.retrieval_terms`, tested against the spherical equations), with gains
  scheduled on the distance over 16 lengths. A differential part keeps every tether at its rest
  strain where the subsatellite is, so both stay taut.
- Roll: with in-plane attachments it is out of reach of the linear law; at a constant rate its
  amplitude grows like L(0)/L, which is why the roll bound ({GAMMA_MAX:g} rad) is looser than the
  pitch bound ({ALPHA_MAX:g} rad). Deployment damps it.
- The baseline, Rupp's tension law (`controllers/rupp.toml`: the total tension tracks the
  program's distance with a radial PD, no pitch feedback), follows the program but lets pitch
  and roll grow past the bounds: a tension acts along the tether and cannot oppose the Coriolis
  torque of the retrieval.
- Where it fails: from 100 m the two tethers form a stiff triangle (pitch is then a tether-elastic
  mode at 127 orbital rates, the static stretch 0.08 mm against 0.9 m of differential geometry at
  0.09 rad), the differential part cannot keep both taut within a 0.25 s sample, and the law
  diverges; the shortest deployment preset therefore starts at 300 m. At the end of the 1 km
  retrieval (230 m) the tethers are approaching that regime.
"""


main = cli(run, note, STEM, "Fig. 8: retrieval and deployment under control, against Fig. 4.")

if __name__ == "__main__":
    main()
