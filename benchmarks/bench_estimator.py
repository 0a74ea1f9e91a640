"""Benchmark: the EKF- and UKF-fed closed loops against the truth-fed one, in one process.

The targets: the EKF-fed loop at most 2x the truth-fed loop, the UKF-fed one at most 3x the
EKF-fed one, for 4 orbits at 1 Hz. Runs, on
the same case (``paper-100km-two`` by default) and controller (``lqr-reel-rate``):

* truth-fed, compiled loop (the default for a linear law without an estimator);
* truth-fed, Python per sample (``loop="python"``);
* EKF-fed, compiled (the default for the shipped ``ekf``: sensors, filter and law in numba,
  :mod:`tethercontrol.loop.ekf_kernel`), the controller acting on the estimate;
* EKF-fed, Python per sample around filterpy's EKF object (``loop="python"``, the reference the
  compiled loop is tested against);
* UKF-fed, compiled: the shipped ``ukf`` (13 sigma points propagated per sample,
  :mod:`tethercontrol.loop.ukf_kernel`);
* UKF-fed, Python per sample around filterpy's UKF object (``loop="python"``).

Each is warmed up once; the two compiled loops are timed alternately, ``--repeat`` times each, and
the best of each kept (so that a slow spell of the machine falls on both alike: on this shared
2-core machine a run's time varies by up to 1.5x between minutes); the Python ones (tens of
seconds, less noisy in proportion) once.

Run: ``.venv/bin/python benchmarks/bench_estimator.py`` (also part of ``make bench``).
"""

from __future__ import annotations

import argparse
import os
import platform

from _results import Results  # this folder is on sys.path when run as a script
from bench_simulate import best_of

import tethercontrol as tc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="paper-100km-two")
    ap.add_argument("--controller", default="lqr-reel-rate")
    ap.add_argument("--orbits", type=float, default=4.0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    rec = Results("bench_estimator", argv)
    s = tc.case(args.case)

    def run(**kw):
        return tc.simulate(s, args.orbits, controller=args.controller, points_per_orbit=200, **kw)

    variants = {"truth": {}, "truth-py": {"loop": "python"}, "ekf": {"estimator": "ekf"},
                "ekf-py": {"estimator": "ekf", "loop": "python"}, "ukf": {"estimator": "ukf"},
                "ukf-py": {"estimator": "ukf", "loop": "python"}}
    for kw in variants.values():
        tc.simulate(s, 0.01, controller=args.controller, **kw)  # warm-up
    t, res = {"truth": float("inf"), "ekf": float("inf"), "ukf": float("inf")}, {}
    for _ in range(args.repeat):  # the compiled loops, alternately: the best of each
        for key in ("truth", "ekf", "ukf"):
            dt, res[key] = best_of(1, lambda kw=variants[key]: run(**kw))
            t[key] = min(t[key], dt)
    for key in ("truth-py", "ekf-py", "ukf-py"):
        t[key], res[key] = best_of(1, lambda kw=variants[key]: run(**kw))
    r, ru = res["ekf"], res["ukf"]
    if {r.controller["loop"], ru.controller["loop"]} != {"compiled"} or {
            res["ekf-py"].controller["loop"], res["ukf-py"].controller["loop"]} != {"python"}:
        raise RuntimeError("the EKF-fed runs did not take the loops this benchmark compares")
    print(f"{args.case}, {args.orbits:g} orbits at 1 Hz ({r.estimator['samples']} samples), "
          f"controller {args.controller}; compiled loops best of {args.repeat}")
    print(f"  machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    base = t["truth"]
    print(f"  truth-fed, compiled loop    {base:8.3f} s")
    print(f"  truth-fed, Python loop      {t['truth-py']:8.3f} s   {t['truth-py'] / base:6.1f}x the "
          "compiled loop")
    print(f"  EKF-fed, compiled (default) {t['ekf']:8.3f} s   {t['ekf'] / base:6.1f}x the truth-fed "
          "compiled loop (target <= 2x)")
    print(f"  EKF-fed, Python (filterpy)  {t['ekf-py']:8.3f} s   {t['ekf-py'] / base:6.1f}x; the "
          f"compiled EKF loop is {t['ekf-py'] / t['ekf']:.1f}x faster")
    print(f"  UKF-fed, compiled (default) {t['ukf']:8.3f} s   {t['ukf'] / t['ekf']:6.1f}x the EKF-fed "
          "compiled loop (target <= 3x)")
    print(f"  UKF-fed, Python (filterpy)  {t['ukf-py']:8.3f} s   the compiled UKF loop is "
          f"{t['ukf-py'] / t['ukf']:.1f}x faster")
    for name, out in (("ekf", r), ("ukf", ru)):
        print(f"  {name}: mean NEES {out.estimator['mean_nees']:.3g} (6 states), mean NIS "
              f"{out.estimator['mean_nis']:.3g} ({out.estimator['nis_dimension']} readings), "
              f"diverged {out.estimator['diverged']}")
    what = f"{args.case}, {args.orbits:g} orbits, {args.controller}"
    rec.figure("truth_s", f"truth-fed, compiled loop, {what}", base, "s")
    rec.figure("truth_python_s", "truth-fed, Python at every sample", t["truth-py"], "s")
    rec.figure("ekf_s", "EKF-fed, compiled loop (the default for ekf)", t["ekf"], "s")
    rec.figure("ekf_ratio", "EKF-fed / truth-fed, compiled", t["ekf"] / base, "x", "target <= 2")
    rec.figure("ekf_python_s", "EKF-fed, Python around filterpy's object", t["ekf-py"], "s")
    rec.figure("ekf_python_ratio", "EKF-fed, Python / compiled", t["ekf-py"] / t["ekf"], "x")
    rec.figure("ukf_s", "UKF-fed, compiled loop (the default for ukf)", t["ukf"], "s")
    rec.figure("ukf_ekf_ratio", "UKF-fed / EKF-fed, compiled", t["ukf"] / t["ekf"], "x",
               "target <= 3")
    rec.figure("ukf_python_s", "UKF-fed, Python around filterpy's object", t["ukf-py"], "s")
    rec.figure("ukf_python_ratio", "UKF-fed, Python / compiled", t["ukf-py"] / t["ukf"], "x")
    rec.save()


if __name__ == "__main__":
    main()
