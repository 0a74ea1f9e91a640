"""Benchmark: the compiled simulator against scipy's solve_ivp(DOP853) with a plain-Python RHS.

Case ``paper-1km-two`` for 2 orbits at rtol 1e-9, atol 1e-11 (the target: >= 100x faster at
equal or better accuracy, pitch error against a tight-tolerance solution <= 1e-6 rad).

Both run in this process on the same right-hand side: the baseline is the plain-Python source of
:func:`tethercontrol.model.massless.state_derivative` (no compiled code anywhere, see
``compiled.pure_python``) given to ``solve_ivp(method="DOP853")`` in one call, without event
location (events would only slow the baseline down). The project's run is ``tethercontrol.simulate``
after a warm-up call, with every slack/taut transition located and restarted from. Accuracy is the
largest pitch difference, over the 4001 output samples, from a reference that shares no integrator
code with the project: ``solve_ivp(DOP853)`` at rtol 1e-12, atol 1e-14, restarted at each event
(``simulate(method="scipy")``). Timings are the best of ``--repeat`` runs.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_simulate.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np
import scipy
from _results import Results, cpu_model  # this folder is on sys.path when run as a script
from scipy.integrate import solve_ivp

import tethercontrol as tc
from tethercontrol import compiled
from tethercontrol.model import kinematics, massless
from tethercontrol.problem.build import build_problem
from tethercontrol.results.open_loop import scipy_rhs


def best_of(n, fn):
    best, out = float("inf"), None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def cli_seconds():
    """Wall time of a CLI run in a fresh process (import, cache load, run, files)."""
    exe = Path(sys.executable).with_name("tethercontrol")
    t0 = time.perf_counter()
    subprocess.run([str(exe), "simulate", "paper-1km-two", "--orbits", "0.1", "--quiet",
                    "--out", "/tmp/tethercontrol-bench"],
                   check=True)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="paper-1km-two")
    ap.add_argument("--orbits", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rec = Results("bench_simulate", argv)

    system = tc.case(args.case)
    rtol, atol = 1e-9, 1e-11
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {cpu_model()}; "
          f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
          f"numba {numba.__version__}")
    print(f"case {args.case}, {args.orbits:g} orbits, rtol {rtol:g}, atol {atol:g}")

    tc.simulate(system, orbits=0.01)  # warm-up: load (or compile) the cached core
    t_proj, res = best_of(args.repeat, lambda: tc.simulate(system, orbits=args.orbits,
                                                           rtol=rtol, atol=atol))
    ref = tc.simulate(system, orbits=args.orbits, rtol=1e-12, atol=1e-14, method="scipy")

    prob = build_problem(system)
    fun = scipy_rhs(prob, compiled.pure_python(massless.state_derivative))
    t_eval = res.theta

    def baseline():
        return solve_ivp(fun, (0.0, t_eval[-1]), prob.y0, method="DOP853", t_eval=t_eval,
                         rtol=rtol, atol=atol)

    t_base, sol = best_of(args.repeat, baseline)
    alpha_base = np.unwrap(kinematics.angles(sol.y[:3].T)[0])
    err_proj = float(np.max(np.abs(res.alpha_rad - ref.alpha_rad)))
    err_base = float(np.max(np.abs(alpha_base - ref.alpha_rad)))

    print(f"baseline solve_ivp(DOP853), plain-Python RHS: {t_base:8.4f} s, {sol.nfev:8d} evaluations,"
          f" pitch error {err_base:.2e} rad")
    print(f"tethercontrol.simulate (compiled):            {t_proj:8.4f} s, {res.nfev:8d} evaluations,"
          f" pitch error {err_proj:.2e} rad, {len(res.events)} events located")
    print(f"speed-up: {t_base / t_proj:.0f}x")
    print(f"accuracy target (pitch error <= 1e-6 rad): {'met' if err_proj <= 1e-6 else 'NOT met'}; "
          f"{'equal or better' if err_proj <= err_base else 'worse'} than the baseline")
    first, second = cli_seconds(), cli_seconds()
    print(f"CLI run in a fresh process (0.1 orbit): {first:.2f} s, again {second:.2f} s "
          f"(the compiled core is cached, not compiled again)")
    what = f"{args.case}, {args.orbits:g} orbits"
    rec.figure("baseline_s", f"solve_ivp(DOP853), plain-Python RHS, {what}", t_base, "s")
    rec.figure("project_s", f"tethercontrol.simulate, compiled, {what}", t_proj, "s",
               f"{len(res.events)} slack/taut events located")
    rec.figure("speedup", "speed-up", t_base / t_proj, "x", "baseline / project (target >= 100)")
    rec.figure("pitch_error_rad", "project's pitch error", err_proj, "rad",
               f"baseline's {err_base:.2g} rad (target <= 1e-6)")
    rec.figure("cli_s", "CLI run in a fresh process, 0.1 orbit", second, "s",
               "imports, cache load, run, files")
    rec.save()


if __name__ == "__main__":
    main()
