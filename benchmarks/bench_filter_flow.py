"""Benchmark: the filter's flow over one sample against the plant's integration of it.

What the EKF adds to a sample of the truth-fed loop starts with its mean: the estimate
integrated over the same sample (``sampleflow.flow_pieces``), with its transition matrix from
Magnus steps (``VAR_MAGNUS``, the shipped ``ekf``'s) or without one (``VAR_NONE``). The
baseline is the plant's own integration of that sample as the compiled loops do it: each piece
in one workspace kept across calls, a ramp's short piece in one Bogacki-Shampine step
(``shortpiece.short_piece``), the others with ``integrator.integrate_into``. The sample is one
second of ``paper-100km-two`` from its start, held as ``lqr-reel-rate`` holds a command: both
reels ramping at the 0.1 m/s^2 limit from rest to 2 and 4 mm/s, so that the sample has two ramp
ends (at 2 % and 4 % of it) and three pieces; the same DOP853 step size, the run's tolerances.
Each is called ``--calls`` times from a compiled loop (no Python between calls) and the best of
``--repeat`` such loops kept.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_filter_flow.py``.
"""

from __future__ import annotations

import argparse
import os
import platform

import numba
import numpy as np
from _results import Results  # this folder is on sys.path when run as a script
from bench_simulate import best_of

import tethercontrol as tc
from tethercontrol.integrate import integrator, sampleflow, shortpiece
from tethercontrol.loop.actuators import reel_ramp
from tethercontrol.model.records import THETA_REF, U_REF, U_SLOPE
from tethercontrol.problem.build import build_problem


@numba.njit(cache=True)
def _flow_calls(n, y0, cuts, acts, h, settings, model, var):
    """``n`` flows over the sample ``cuts`` from ``y0`` (a sum of results, so none is idle)."""
    acc = 0.0
    t_eval = np.empty(0)
    for _ in range(n):
        acc += sampleflow.flow_pieces(y0, cuts, acts, t_eval, h, np.zeros(model.size), settings,
                                      model, var).y[0]
    return acc


@numba.njit(cache=True)
def _plant_calls(n, y0, cuts, acts, h, settings, model):
    """``n`` integrations of the sample ``cuts`` from ``y0``, piece by piece as a compiled
    loop's (``linear_kernel.integrate_piece``)."""
    acc = 0.0
    work = integrator.workspace(y0.size, model.size)
    events = integrator.event_lists()
    peak = integrator.no_watch()
    y, y_eval, t_eval = np.empty(y0.size), np.empty((0, y0.size)), np.empty(0)
    span = cuts[-1] - cuts[0]
    for _ in range(n):
        y[:] = y0
        side = np.zeros(model.size)
        h_abs = h
        for q in range(cuts.size - 1):
            a, b = cuts[q], cuts[q + 1]
            if shortpiece.to_try(a, b, span, model, 0, 1) and shortpiece.short_piece(
                    work, y, a, b, side, t_eval, y_eval, settings, model, acts[q], peak):
                continue
            h_abs = integrator.integrate_into(work, y, a, b, b, h_abs, side, (t_eval, y_eval),
                                              events, settings, model, acts[q], peak)[2]
        acc += y[0]
    return acc


def _hold(prob, t1):
    """The sample's pieces and their actuator tables: both reels from rest towards 2 and 4 mm/s
    at 0.1 m/s^2 (the loops' ``ramp_into`` and ``set_reel``)."""
    sc = prob.scaling
    u = np.array([sc.length_rate(0.002), sc.length_rate(0.004)])
    a_max = np.full(2, sc.length_accel(0.1))
    cuts, u_a, slope, _ = reel_ramp(0.0, t1, np.zeros(2), u, a_max)
    acts = np.repeat(prob.act[None], cuts.size - 1, axis=0)
    for q in range(cuts.size - 1):
        acts[q, :, U_REF], acts[q, :, U_SLOPE], acts[q, :, THETA_REF] = u_a[q], slope[q], cuts[q]
    return cuts, acts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="paper-100km-two")
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    rec = Results("bench_filter_flow", argv)
    prob = build_problem(tc.case(args.case))
    t1 = prob.scaling.theta(1.0)
    settings = integrator.Settings(1e-9, 1e-11, 10**6)
    y0 = prob.y0.copy()
    cuts, acts = _hold(prob, t1)
    if cuts.size != 4:
        raise RuntimeError(f"the hold has {cuts.size - 1} pieces, not the three benchmarked")
    h = integrator.integrate(y0, 0.0, t1, t1, 0.0, np.zeros(prob.n_tethers), np.empty(0), settings,
                             prob.model, acts[-1], integrator.no_watch()).h_abs
    y0_phi = np.concatenate([y0, np.eye(6).ravel()])
    runs = {
        "plant": lambda n: _plant_calls(n, y0, cuts, acts, h, settings, prob.model),
        "mean": lambda n: _flow_calls(n, y0, cuts, acts, h, settings, prob.model,
                                      sampleflow.VAR_NONE),
        "magnus": lambda n: _flow_calls(n, y0_phi, cuts, acts, h, settings, prob.model,
                                        sampleflow.VAR_MAGNUS),
    }
    for fn in runs.values():
        fn(1)  # warm-up (the wrappers compile once, then load from the cache)
    t = {k: float("inf") for k in runs}
    for _ in range(args.repeat):  # alternately: a slow spell falls on all alike
        for key, fn in runs.items():
            t[key] = min(t[key], best_of(1, lambda fn=fn: fn(args.calls))[0])
    us = {k: v / args.calls * 1e6 for k, v in t.items()}
    print(f"{args.case}, one 1 s sample from the start in {cuts.size - 1} pieces, {args.calls} "
          f"calls, best of {args.repeat}")
    print(f"  machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"  the plant's pieces (as a compiled loop's)   {us['plant']:6.2f} us")
    print(f"  the mean (flow_pieces, VAR_NONE)            {us['mean']:6.2f} us   "
          f"{us['mean'] / us['plant']:.1f}x the plant's")
    print(f"  mean and Magnus (flow_pieces, VAR_MAGNUS)   {us['magnus']:6.2f} us   "
          f"{us['magnus'] / us['plant']:.1f}x the plant's")
    rec.figure("plant_us", f"the plant's integration of a sample, {args.case}", us["plant"], "us",
               f"{cuts.size - 1} pieces, two ramp ends")
    rec.figure("mean_us", "the filter's mean over it (flow_pieces, VAR_NONE)", us["mean"], "us")
    rec.figure("magnus_us", "its mean and transition matrix (VAR_MAGNUS, the ekf's)",
               us["magnus"], "us")
    rec.figure("magnus_ratio", "mean and transition matrix / the plant's", us["magnus"] /
               us["plant"], "x")
    rec.save()


if __name__ == "__main__":
    main()
