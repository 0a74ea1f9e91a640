"""Benchmark: the compiled closed loop against the open loop and the per-sample Python loop.

The target: 4 orbits of ``paper-1km-two`` with ``lqr-reel-rate`` at 1 Hz within 4x of the
uncontrolled 4-orbit run (the loop evaluates the right-hand side 2.9 times as often), measured
in one process. Three runs of the same case, same tolerances
(rtol 1e-9, atol 1e-11) and output grid (2000 points per orbit):

* baseline: ``tc.simulate(s, 4)``, the uncontrolled run (compiled integrator);
* project: ``tc.simulate(s, 4, controller="lqr-reel-rate")``, the sampled loop compiled
  (``loop="compiled"``, no Python per sample);
* reference: the same with ``loop="python"`` (Python at every sample: the uncompiled loop).

The closed loop's time is then split: its fixed cost (a run of 0.001 orbit: the LQR design and
the set-up), its right-hand-side evaluations at the open loop's cost per evaluation, and the
rest per sample, the loop's own overhead (target: at most 2 us).

Each is warmed up once (numba's compilation is cached across processes) and timed as the best of
``--repeat`` runs (the open loop, about 20 ms, as the best of at least 30: its spread on this
machine is larger than that of the longer runs). The printed ratios are project / baseline and
reference / project; the largest pitch difference between the compiled and the Python loop shows
they compute the same run.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_closed_loop.py``.
"""

from __future__ import annotations

import argparse
import os
import platform

import numpy as np
from _results import Results  # this folder is on sys.path when run as a script
from bench_simulate import best_of

import tethercontrol as tc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="paper-1km-two")
    ap.add_argument("--controller", default="lqr-reel-rate")
    ap.add_argument("--orbits", type=float, default=4.0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    rec = Results("bench_closed_loop", argv)
    s = tc.case(args.case)

    def run(**kw):
        return tc.simulate(s, args.orbits, **kw)

    for kw in ({}, {"controller": args.controller}, {"controller": args.controller, "loop": "python"}):
        run(**kw)  # warm-up: numba cache load, equilibrium and design
    t_open, r_open = best_of(max(30, args.repeat), run)  # 20 ms: its spread needs more repeats
    t_comp, r_comp = best_of(args.repeat, lambda: run(controller=args.controller))
    t_py, r_py = best_of(max(1, args.repeat // 2), lambda: run(controller=args.controller,
                                                               loop="python"))
    t_fixed, _ = best_of(max(10, args.repeat), lambda: tc.simulate(s, 0.001,
                                                                   controller=args.controller))
    samples = r_comp.controller["samples"]
    t_rhs = t_open * r_comp.nfev / r_open.nfev  # (the loop's evaluations at the open loop's cost)
    per_sample = (t_comp - t_fixed - t_rhs) / samples
    diff = float(np.max(np.abs(r_comp.alpha_rad - r_py.alpha_rad)))
    print(f"{args.case}, {args.orbits:g} orbits, controller {args.controller} "
          f"({r_comp.controller['samples']} samples)")
    print(f"  machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"  open loop (baseline)        {t_open:8.3f} s")
    print(f"  closed loop, compiled       {t_comp:8.3f} s   {t_comp / t_open:6.1f}x the open loop "
          f"(target <= 4x)")
    print(f"  closed loop, Python loop    {t_py:8.3f} s   {t_py / t_open:6.1f}x the open loop; "
          f"{t_py / t_comp:.1f}x the compiled loop")
    print(f"  compiled loop's fixed cost  {t_fixed:8.3f} s   (a 0.001-orbit run: design, set-up)")
    print(f"  its right-hand-side calls   {t_rhs:8.3f} s   ({r_comp.nfev / r_open.nfev:.1f}x the open "
          f"loop's, at its cost per call)")
    print(f"  the rest, per sample        {per_sample * 1e6:8.1f} us  (target <= 2 us)")
    print(f"  largest pitch difference compiled - Python: {diff:.2e} rad")
    what = f"{args.case}, {args.orbits:g} orbits"
    rec.figure("open_s", f"open loop, {what}", t_open, "s")
    rec.figure("compiled_s", f"{args.controller}, compiled loop", t_comp, "s",
               f"{r_comp.controller['samples']} samples")
    rec.figure("compiled_ratio", "compiled loop / open loop", t_comp / t_open, "x", "target <= 4")
    rec.figure("fixed_s", "compiled loop's fixed cost (a 0.001-orbit run)", t_fixed, "s",
               "LQR design and set-up")
    rec.figure("rhs_ratio", "its right-hand-side calls / the open loop's",
               r_comp.nfev / r_open.nfev, "x")
    rec.figure("per_sample_us", "the rest, per sample: the loop's overhead", per_sample * 1e6,
               "us", "target <= 2")
    rec.figure("python_s", f"{args.controller}, Python at every sample", t_py, "s")
    rec.figure("python_ratio", "Python loop / compiled loop", t_py / t_comp, "x")
    rec.save()


if __name__ == "__main__":
    main()
