"""Benchmark: the first run's compile, and a run once it is cached.

1. ``tethercontrol compile`` in a fresh process with an empty numba cache (``NUMBA_CACHE_DIR``
   set to a temporary folder, so that the package's own cache is left alone): the time of each
   group of run paths (two processes where there are two cores), and in all.
2. The same process start, import and 0.01-orbit runs (open loop; closed loop with
   ``lqr-reel-rate``; fed by the EKF) with that cache filled: what a later first run costs.

The baseline of the ratio is the cold compile, the project the cached start.

Run: ``make bench`` or ``.venv/bin/python benchmarks/bench_compile.py``.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time

from _results import Results  # this folder is on sys.path when run as a script

_RUNS = ("import tethercontrol as tc; s = tc.case('paper-1km-two'); tc.simulate(s, 0.01); "
         "tc.simulate(s, 0.01, controller='lqr-reel-rate'); "
         "tc.simulate(s, 0.01, controller='lqr-reel-rate', estimator='ekf')")


def _run(argv, cache):
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    t0 = time.perf_counter()
    out = subprocess.run(argv, env=env, capture_output=True, text=True, check=True)
    return time.perf_counter() - t0, out.stderr


def main():
    rec = Results("bench_compile")
    cli = [sys.executable, "-m", "tethercontrol.app.cli", "compile"]
    with tempfile.TemporaryDirectory(prefix="tethercontrol-bench-cache-") as cache:
        print("1. tethercontrol compile, empty cache (its default: two processes on two cores)")
        cold, err = _run(cli, cache)
        for name, took in re.findall(r"compile: (.+) done in ([0-9.]+) s", err):
            print(f"   {name:<34} {float(took):6.1f} s")
            rec.figure(f"group_{name.split(' (')[0].replace(' ', '_')}_s", name, float(took), "s")
        print(f"   in all, with the process start   {cold:6.1f} s")
        rec.figure("compile_s", "tethercontrol compile, empty cache, in all", cold, "s")
        print("2. a fresh process: import, open loop, closed loop, EKF-fed, 0.01 orbit each")
        warm, _ = _run([sys.executable, "-c", _RUNS], cache)
        print(f"   with the cache filled             {warm:6.1f} s")
        rec.figure("cached_start_s", "a fresh process's first runs, cache filled", warm, "s",
                   "import, open loop, closed loop, EKF-fed loop")
    print(f"   the compile / a cached first run: {cold / warm:.0f}x")
    rec.figure("compile_ratio", "the compile / a cached first run", cold / warm, "x")
    rec.save()


if __name__ == "__main__":
    main()
