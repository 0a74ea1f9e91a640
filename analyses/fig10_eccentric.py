"""Fig. 10 (beyond the paper): pitch on an eccentric orbit, against the true anomaly.

`paper-100km-two` with its perigee at 220 km, from rest at perigee (the paper's initial pitch
and roll rates set to zero, so that what swings is what the eccentricity drives), for
``e = 0, 0.01, 0.05, 0.1``: uncontrolled and under `lqr-reel-rate` (designed on the circular
orbit of the same mean motion, docs: "The model", eccentric orbits), with the rigid dumbbell's
pitch on the same orbit (Modi and Brereton: ``(1 + e cos nu) a'' - 2 e sin nu (1 + a') +
3 sin a cos a = 0``, primes in the true anomaly) for comparison.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from matplotlib.figure import Figure
from scipy.integrate import solve_ivp

from tethercontrol import load_case, load_design, periodic_solution, simulate

from ._common import cli, fmt

STEM = "fig10_eccentric"
CASE = "paper-100km-two"
ECCENTRICITIES = (0.0, 0.01, 0.05, 0.1)
LAW = "lqr-reel-rate"


def _system(e):
    return load_case(CASE, ["orbit.altitude_m=220e3", f"orbit.eccentricity={e}",
                            "initial.alpha_dtheta=0", "initial.gamma_dtheta=0"])


def dumbbell(nu, e):
    """The rigid dumbbell's pitch from rest at perigee at the true anomalies ``nu``."""
    def f(v, a):
        c = 1.0 + e * math.cos(v)
        return [a[1], (2.0 * e * math.sin(v) * (1.0 + a[1]) - 3.0 * math.sin(a[0]) * math.cos(a[0]))
                / c]

    return solve_ivp(f, (0.0, float(nu[-1])), [0.0, 0.0], t_eval=nu, rtol=1e-11,
                     atol=1e-13).y[0]


def run(orbits: float = 2.0, points_per_orbit: int = 600, eccentricities=ECCENTRICITIES):
    table, runs = {}, {}
    d = load_design(LAW)
    about = dataclasses.replace(d, params={**d.params, "reference": "periodic"})
    for e in eccentricities:
        s = _system(e)
        free = simulate(s, orbits=orbits, points_per_orbit=points_per_orbit)
        ctrl = simulate(s, orbits=orbits, controller=d, points_per_orbit=points_per_orbit)
        nu = free.true_anomaly_rad
        rigid = dumbbell(nu, e)
        last = free.theta >= free.theta[-1] - 2 * math.pi
        table[f"{e:g}"] = {
            "free_max_rad": float(np.max(np.abs(free.alpha_rad))),
            "dumbbell_max_rad": float(np.max(np.abs(rigid))),
            "free_vs_dumbbell_rad": float(np.max(np.abs(free.alpha_rad - rigid))),
            "free_last_orbit_rad": float(np.max(np.abs(free.alpha_rad[last]))),
            "lqr_last_orbit_rad": float(np.max(np.abs(ctrl.alpha_rad[last]))),
            "lqr_travel_m": float(np.sum(ctrl.controller["reel_travel_m"])),
        }
        per = None
        if e > 0:  # about the periodic libration (the paper's start: something to regulate)
            start = load_case(CASE, ["orbit.altitude_m=220e3", f"orbit.eccentricity={e}"])
            sol = periodic_solution(start)
            pv = simulate(start, orbits=orbits, controller=d, points_per_orbit=points_per_orbit)
            pp = simulate(start, orbits=orbits, controller=about, points_per_orbit=points_per_orbit)
            ref = np.interp(np.mod(pp.theta, 2 * math.pi), sol.theta, sol.alpha_rad)
            table[f"{e:g}"].update({
                "vertical_off_libration_rad": float(np.max(np.abs((pv.alpha_rad - ref)[last]))),
                "periodic_off_libration_rad": float(np.max(np.abs((pp.alpha_rad - ref)[last]))),
                "vertical_travel_m": float(np.sum(pv.controller["reel_travel_m"])),
                "periodic_travel_m": float(np.sum(pp.controller["reel_travel_m"]))})
            per = pp.alpha_rad
        runs[e] = (nu, free.alpha_rad, ctrl.alpha_rad, rigid, per)
    return {"orbits": orbits, "table": table}, {"pitch": _figure(runs)}


def _figure(runs):
    fig = Figure(figsize=(11, 8), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for k, (e, (nu, free, ctrl, rigid, per)) in enumerate(runs.items()):
        x = nu / (2 * math.pi)
        ax1.plot(x, free, color=f"C{k}", lw=1.4, label=f"e = {e:g}")
        ax1.plot(x, rigid, color="k", lw=0.8, ls=":", label="rigid dumbbell" if k == 0 else None)
        ax2.plot(x, ctrl, color=f"C{k}", lw=1.2, label=f"e = {e:g}, about the vertical")
        if per is not None:
            ax2.plot(x, per, color=f"C{k}", lw=0.9, ls="--",
                     label=f"e = {e:g}, about the libration (paper's start)")
    ax1.set_ylabel("pitch α [rad]")
    ax1.set_title("a) uncontrolled, from rest at perigee; dotted: the rigid dumbbell")
    ax2.set_ylabel("pitch α [rad]")
    ax2.set_xlabel("true anomaly ν / 2π [orbits]")
    ax2.set_title(f"b) {LAW}: about the vertical, from rest (solid); about the libration "
                  "(dashed)")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    fig.suptitle(f"Fig. 10: pitch on an eccentric orbit, {CASE} with its perigee at 220 km")
    return fig


def note(m) -> str:
    rows = [f"| {e} | {fmt(t['free_max_rad'], 3)} | {fmt(t['dumbbell_max_rad'], 3)} | "
            f"{fmt(t['free_vs_dumbbell_rad'], 2)} | {fmt(t['free_last_orbit_rad'], 3)} | "
            f"{fmt(t['lqr_last_orbit_rad'], 3)} |" for e, t in m["table"].items()]
    t = m["table"]
    per_rows = [f"| {e} | {fmt(v['vertical_off_libration_rad'], 3)} | "
                f"{fmt(v['periodic_off_libration_rad'], 3)} | {fmt(v['vertical_travel_m'], 4)} | "
                f"{fmt(v['periodic_travel_m'], 4)} |" for e, v in t.items()
                if "periodic_travel_m" in v]
    worst = max((v["free_vs_dumbbell_rad"] / v["dumbbell_max_rad"] for k, v in t.items()
                 if v["dumbbell_max_rad"] > 0), default=0.0)
    return f"""# Fig. 10: pitch on an eccentric orbit

Made by `python -m analyses.fig10_eccentric` ({m['orbits']:g} orbits of `{CASE}` with its
perigee at 220 km, from rest at perigee). Figure: `{STEM}_pitch.png`. The eccentricity drives
pitch at the orbital rate; the rigid dumbbell (Modi and Brereton) is the reference for the
uncontrolled swing.

| e | largest pitch, uncontrolled [rad] | rigid dumbbell [rad] | largest difference [rad] | last orbit, uncontrolled [rad] | last orbit, {LAW} [rad] |
|---|---|---|---|---|---|
{chr(10).join(rows)}

The two-tether system swings as the rigid dumbbell does, to within {fmt(100 * worst, 2)} % of
the swing: at 100 km the attachments' offsets and the stretch are small. `{LAW}` is designed on
the circular orbit of the same mean motion. About the local vertical (the default) it takes out
part of the forced swing, not all of it, since the forcing at the orbital rate is not in the
model it was designed on. About the periodic libration (`reference = "periodic"`), from the
paper's start:

| e | last orbit off the libration, about the vertical [rad] | about the libration [rad] | reel travel, about the vertical [m] | about the libration [m] |
|---|---|---|---|---|
{chr(10).join(per_rows)}

It leaves the libration alone and damps what is not it, with less reeling.
"""


main = cli(run, note, STEM, "Pitch on an eccentric orbit, against the rigid dumbbell.", 2.0)

if __name__ == "__main__":
    main()
