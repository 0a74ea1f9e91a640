"""Benchmark: the EKF-fed closed loop against the truth-fed one, in one process.

Issue 9's target: the EKF-fed loop at most 3x the truth-fed loop, for 4 orbits at 1 Hz. Runs, on
the same case (``paper-100km-two`` by default) and controller (``lqr-reel-rate``):

* truth-fed, compiled loop (the default for a linear law without an estimator);
* truth-fed, Python per sample (``loop="python"``): what the estimator's loop is built on;
* EKF-fed: sensors and the shipped ``ekf`` in the loop, the controller acting on the estimate;
* UKF-fed: the same with the shipped ``ukf`` (13 sigma points propagated per sample).

Each is warmed up once and timed as the best of ``--repeat`` runs.

Run: ``.venv/bin/python benchmarks/bench_estimator.py`` (also part of ``make bench``).
"""

from __future__ import annotations

import argparse
import os
import platform

from bench_simulate import best_of  # this folder is on sys.path when run as a script

import tethercontrol as tc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="paper-100km-two")
    ap.add_argument("--controller", default="lqr-reel-rate")
    ap.add_argument("--orbits", type=float, default=4.0)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    s = tc.case(args.case)

    def run(**kw):
        return tc.simulate(s, args.orbits, controller=args.controller, points_per_orbit=200, **kw)

    for kw in ({}, {"loop": "python"}, {"estimator": "ekf"}, {"estimator": "ukf"}):
        tc.simulate(s, 0.01, controller=args.controller, **kw)  # warm-up
    t_comp, _ = best_of(args.repeat, run)
    t_py, _ = best_of(args.repeat, lambda: run(loop="python"))
    t_ekf, r = best_of(args.repeat, lambda: run(estimator="ekf"))
    t_ukf, ru = best_of(args.repeat, lambda: run(estimator="ukf"))
    print(f"{args.case}, {args.orbits:g} orbits at 1 Hz ({r.estimator['samples']} samples), "
          f"controller {args.controller}")
    print(f"  machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"  truth-fed, compiled loop    {t_comp:8.3f} s")
    print(f"  truth-fed, Python loop      {t_py:8.3f} s   {t_py / t_comp:6.1f}x the compiled loop")
    print(f"  EKF-fed (shipped ekf)       {t_ekf:8.3f} s   {t_ekf / t_comp:6.1f}x the truth-fed "
          f"compiled loop (target <= 3x), {t_ekf / t_py:.1f}x the Python one")
    print(f"  UKF-fed (shipped ukf)       {t_ukf:8.3f} s   {t_ukf / t_comp:6.1f}x the truth-fed "
          f"compiled loop, {t_ukf / t_ekf:.1f}x the EKF-fed one")
    for name, res in (("ekf", r), ("ukf", ru)):
        print(f"  {name}: mean NEES {res.estimator['mean_nees']:.3g} (6 states), mean NIS "
              f"{res.estimator['mean_nis']:.3g} ({res.estimator['nis_dimension']} readings), "
              f"diverged {res.estimator['diverged']}")


if __name__ == "__main__":
    main()
