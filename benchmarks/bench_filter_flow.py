"""Benchmark: the filter's flow over one sample against the plant's integration of it.

What the EKF adds to a sample of the truth-fed loop starts with its mean: the estimate
integrated over the same sample (``sampleflow.flow_pieces``), with its transition matrix from
Magnus steps (``VAR_MAGNUS``, the shipped ``ekf``'s) or without one (``VAR_NONE``). The
baseline is the plant's own integration of that sample, ``integrator.integrate_into`` in a
workspace kept across calls, as the compiled loops integrate a piece. All three take one second
of ``paper-100km-two`` from its start, one piece with the case's actuator table, the same
DOP853 step size, the run's tolerances; each is called ``--calls`` times from a compiled loop
(no Python between calls) and the best of ``--repeat`` such loops kept.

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
from tethercontrol.integrate import integrator, sampleflow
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
def _plant_calls(n, y0, t1, h, settings, model, act):
    """``n`` integrations of ``[0, t1]`` from ``y0`` in one workspace, as a compiled loop's."""
    acc = 0.0
    work = integrator.workspace(y0.size, model.size)
    events = integrator.event_lists()
    peak = integrator.no_watch()
    y, y_eval, t_eval = np.empty(y0.size), np.empty((0, y0.size)), np.empty(0)
    for _ in range(n):
        y[:] = y0
        integrator.integrate_into(work, y, 0.0, t1, t1, h, np.zeros(model.size),
                                  (t_eval, y_eval), events, settings, model, act, peak)
        acc += y[0]
    return acc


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
    cuts, acts = np.array([0.0, t1]), prob.act[None].copy()
    h = integrator.integrate(y0, 0.0, t1, t1, 0.0, np.zeros(prob.n_tethers), np.empty(0), settings,
                             prob.model, prob.act, integrator.no_watch()).h_abs
    y0_phi = np.concatenate([y0, np.eye(6).ravel()])
    runs = {
        "plant": lambda n: _plant_calls(n, y0, t1, h, settings, prob.model, prob.act),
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
    print(f"{args.case}, one 1 s sample from the start, {args.calls} calls, best of {args.repeat}")
    print(f"  machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"  the plant's piece (integrate_into)          {us['plant']:6.2f} us")
    print(f"  the mean (flow_pieces, VAR_NONE)            {us['mean']:6.2f} us   "
          f"{us['mean'] / us['plant']:.1f}x the plant's")
    print(f"  mean and Magnus (flow_pieces, VAR_MAGNUS)   {us['magnus']:6.2f} us   "
          f"{us['magnus'] / us['plant']:.1f}x the plant's")
    rec.figure("plant_us", f"the plant's integration of a sample, {args.case}", us["plant"], "us",
               "integrate_into, one workspace")
    rec.figure("mean_us", "the filter's mean over it (flow_pieces, VAR_NONE)", us["mean"], "us")
    rec.figure("magnus_us", "its mean and transition matrix (VAR_MAGNUS, the ekf's)",
               us["magnus"], "us")
    rec.figure("magnus_ratio", "mean and transition matrix / the plant's", us["magnus"] /
               us["plant"], "x")
    rec.save()


if __name__ == "__main__":
    main()
