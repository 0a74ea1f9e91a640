"""Benchmark: what the model-predictive law costs per sample, against the LQR it reduces to.

One orbit of ``paper-1km-two`` from the paper's start at 1 Hz, in one process, each warmed up
once and timed as the best of ``--repeat`` runs:

* baseline: ``lqr-tension`` in the compiled loop (no Python per sample);
* reference: ``lqr-tension`` with ``loop="python"`` (the same Python loop the MPC runs in);
* project: ``mpc-tension`` (one OSQP program a sample, in the Python loop).

Printed: each run's time and time per sample, the MPC's median and largest solve time, and the
ratios MPC / Python-loop LQR (what the programs add) and MPC / compiled LQR. The target of the
design: a solve under 1 ms, so that Python per sample is acceptable.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_mpc.py``.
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
    ap.add_argument("--case", default="paper-1km-two")
    ap.add_argument("--orbits", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rec = Results("bench_mpc", argv)
    s = tc.case(args.case)

    def run(**kw):
        return tc.simulate(s, args.orbits, points_per_orbit=500, **kw)

    kinds = {"lqr": dict(controller="lqr-tension"),
             "lqr_python": dict(controller="lqr-tension", loop="python"),
             "mpc": dict(controller="mpc-tension")}
    for kw in kinds.values():
        run(**kw)  # warm-up: numba cache load, equilibrium, design, OSQP set-up
    times, runs = {}, {}
    for key, kw in kinds.items():
        times[key], runs[key] = best_of(args.repeat, lambda kw=kw: run(**kw))
    samples = runs["mpc"].controller["samples"]
    m = runs["mpc"].controller["mpc"]
    per = {k: 1e6 * t / samples for k, t in times.items()}
    print(f"{args.case}, {args.orbits:g} orbit, {samples} samples")
    print(f"  machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"  lqr-tension, compiled loop    {times['lqr']:8.3f} s  {per['lqr']:8.1f} us/sample")
    print(f"  lqr-tension, Python loop      {times['lqr_python']:8.3f} s  "
          f"{per['lqr_python']:8.1f} us/sample")
    print(f"  mpc-tension (Python loop)     {times['mpc']:8.3f} s  {per['mpc']:8.1f} us/sample; "
          f"solve median {m['solve_ms_median']:.3f} ms, largest {m['solve_ms_max']:.3f} ms")
    print(f"  mpc / Python-loop LQR {times['mpc'] / times['lqr_python']:.2f}x, "
          f"mpc / compiled LQR {times['mpc'] / times['lqr']:.1f}x")
    what = f"{args.case}, {args.orbits:g} orbit"
    rec.figure("lqr_s", f"lqr-tension, compiled loop, {what}", times["lqr"], "s")
    rec.figure("lqr_python_s", "lqr-tension, Python loop", times["lqr_python"], "s")
    rec.figure("mpc_s", "mpc-tension (Python loop)", times["mpc"], "s", f"{samples} samples")
    rec.figure("mpc_per_sample_ms", "mpc-tension per sample", 1e3 * times["mpc"] / samples, "ms")
    rec.figure("solve_median_ms", "OSQP solve, median", m["solve_ms_median"], "ms",
               "target < 1 ms")
    rec.figure("solve_max_ms", "OSQP solve, largest", m["solve_ms_max"], "ms")
    rec.figure("mpc_python_ratio", "mpc / Python-loop LQR", times["mpc"] / times["lqr_python"], "x")
    rec.figure("mpc_compiled_ratio", "mpc / compiled LQR", times["mpc"] / times["lqr"], "x")
    rec.save()


if __name__ == "__main__":
    main()
