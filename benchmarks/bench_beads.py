"""Benchmark: tethers with mass (the bead model) against the massless model, and the explicit
compiled integrator against scipy's implicit methods on a stiff short tether.

1. ``paper-100km-two`` for 2 orbits at rtol 1e-9, atol 1e-11: the massless run and the run with
   steel tethers (7850 kg/m^3) of 8 beads each, both ``tethercontrol.simulate`` (compiled DOP853
   with every slack/taut event located), best of ``--repeat`` after a warm-up.
2. ``paper-1km-two`` with 8 beads and 10 ms of material damping, 0.002 orbits: the compiled
   explicit integrator against ``solve_ivp(method="BDF")`` and ``"Radau"`` on the same compiled
   right-hand side (no events in this interval), and their largest state difference from a
   tight-tolerance compiled run. The segments' axial modes are near 90 rad/s here (8e4 orbital
   rates) and the initial transient excites them, so an implicit method must resolve them too.
3. ``paper-1km-two`` with 8 beads, undamped, 0.02 orbits: what the bouncing beads of the slack
   tether cost (steps and events) against the same run with 1 ms of damping.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_beads.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np
from _results import Results  # this folder is on sys.path when run as a script
from bench_simulate import best_of
from scipy.integrate import solve_ivp

import tethercontrol as tc
from tethercontrol.problem.build import build_problem
from tethercontrol.problem.casefile import load_case
from tethercontrol.results.open_loop import scipy_rhs

STEEL = "tether.density_kg_m3=7850"


def masses(repeat, rec):
    plain = tc.case("paper-100km-two")
    beaded = load_case("paper-100km-two", [STEEL, "tether.beads=8"])
    for s in (plain, beaded):
        tc.simulate(s, orbits=0.01)  # warm-up: load (or compile) the cached core
    t0, r0 = best_of(repeat, lambda: tc.simulate(plain, orbits=2.0))
    t1, r1 = best_of(repeat, lambda: tc.simulate(beaded, orbits=2.0))
    print("1. paper-100km-two, 2 orbits, rtol 1e-9, atol 1e-11")
    for name, t, r in (("massless", t0, r0), ("8 beads per tether", t1, r1)):
        print(f"   {name:<20} {t:8.4f} s, {r.nsteps:7d} steps, {r.nfev:8d} evaluations, "
              f"{len(r.events)} events, state of {r.state.shape[1]}")
    print(f"   with mass / massless: {t1 / t0:.0f}x the time")
    rec.figure("massless_s", "paper-100km-two, 2 orbits, massless", t0, "s")
    rec.figure("beads_s", "the same, 8 beads per tether", t1, "s", f"state of {r1.state.shape[1]}")
    rec.figure("beads_ratio", "with mass / massless", t1 / t0, "x")


def implicit(repeat, rec):
    s = load_case("paper-1km-two", [STEEL, "tether.beads=8", "tether.damping_s=0.01"])
    prob = build_problem(s)
    T = 2 * np.pi * 0.002
    t_eval = np.array([0.0, T])
    tc.simulate(s, orbits=0.0001)
    ref = tc.simulate(s, orbits=0.002, points_per_orbit=500, rtol=1e-12, atol=1e-14).state[-1]
    t_c, rc = best_of(repeat, lambda: tc.simulate(s, orbits=0.002, points_per_orbit=500))
    fun = scipy_rhs(prob)
    rec.figure("stiff_compiled_s", "paper-1km-two, 8 beads, 10 ms damping, 0.002 orbits, "
               "compiled DOP853", t_c, "s")
    print("2. paper-1km-two, 8 beads, damping 10 ms, 0.002 orbits (no events), rtol 1e-9, atol 1e-11")
    print(f"   compiled DOP853         {t_c:8.4f} s, {rc.nsteps:7d} steps, "
          f"error {np.max(np.abs(rc.state[-1] - ref)):.1e}")
    for method in ("BDF", "Radau"):
        t_m, sol = best_of(1, lambda m=method: solve_ivp(fun, (0.0, T), prob.y0, method=m,
                                                         t_eval=t_eval, rtol=1e-9, atol=1e-11))
        print(f"   solve_ivp({method:<5})        {t_m:8.4f} s, {sol.t.size:7d} outputs, "
              f"{sol.nfev} evaluations, {sol.njev} Jacobians, "
              f"error {np.max(np.abs(sol.y[:, -1] - ref)):.1e}; {t_m / t_c:.0f}x the compiled time")
        rec.figure(f"stiff_{method.lower()}_ratio", f"the same, solve_ivp({method}) / compiled",
                   t_m / t_c, "x", "same tolerances")


def bouncing(rec):
    print("3. paper-1km-two, 8 beads, 0.02 orbits: the slack tether's beads")
    for extra in ((), ("tether.damping_s=0.001",)):
        s = load_case("paper-1km-two", [STEEL, "tether.beads=8", *extra])
        tc.simulate(s, orbits=0.0001)
        t0 = time.perf_counter()
        r = tc.simulate(s, orbits=0.02, points_per_orbit=500)
        t = time.perf_counter() - t0
        print(f"   {'undamped' if not extra else 'damping 1 ms':<14} {t:8.3f} s, {r.nsteps:7d} steps, "
              f"{len(r.events):6d} slack/taut events")
        what = "undamped" if not extra else "1 ms damping"
        rec.figure(f"bouncing_{'undamped' if not extra else 'damped'}_s",
                   f"paper-1km-two, 8 beads, 0.02 orbits, {what}", t, "s",
                   f"{len(r.events)} slack/taut events")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rec = Results("bench_beads", argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; load average "
          f"{os.getloadavg()[0]:.2f}")
    masses(args.repeat, rec)
    implicit(args.repeat, rec)
    bouncing(rec)
    rec.save()


if __name__ == "__main__":
    main()
