"""Compiling ahead: ``tethercontrol compile``, so that no first run waits for numba.

Each run path (:mod:`tethercontrol.runs.paths`) has compiled entry points that numba compiles
at their first call and caches on disk beside the package's sources. :func:`compile_ahead`
calls each of them once, through the public :func:`~tethercontrol.simulate` on a short run of a
shipped case, so that exactly the types a user's run needs are compiled. ``make`` runs it
after an install or an edit, before the tests' workers start.

Compiling is single-threaded; with two cores the Python loop's and the EKF's groups compile in a
second process beside the others. :mod:`tethercontrol.numba_cache` makes numba's cache safe to
fill from several processes at once.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

from .. import interrupts
from ..numba_cache import AHEAD_S, announcing, is_cached

__all__ = ["GROUPS", "Group", "compile_ahead", "pending"]

_CASE = "paper-1km-two"
_ORBITS = 0.004  # about 22 s at 1 km: 22 samples at 1 Hz, enough for every kernel's first call


@dataclass(frozen=True)
class Group:
    """What one compile step covers: ``name``, the entry points it compiles (``entries()``
    returns their dispatchers) and ``run()``, which calls them."""

    name: str  # a key of tethercontrol.numba_cache.AHEAD_S
    entries: Callable[[], tuple]
    run: Callable[[], object]


def _simulate(sets=(), **kw):
    from ..problem.casefile import load_case
    from .simulation import simulate

    return simulate(load_case(_CASE, list(sets)), _ORBITS, **kw)


_MASS = ("tether.density_kg_m3=7850", "tether.beads=2")


def _run_open():
    _simulate()
    _simulate(("orbit.eccentricity=0.01",)).columns()  # (an eccentric orbit's true anomalies)


def _run_beads():
    _simulate(_MASS)
    _simulate(_MASS, controller="lqr-reel-rate")  # (the law bound to the beaded rest position)


def _open_entries():
    from ..integrate import integrator
    from ..model import orbit

    return (integrator.integrate_massless, orbit.true_anomalies)


def _beads_entries():
    from ..integrate import integrator
    from ..model import plant

    return (integrator.integrate_beads, plant.end_tensions, plant.event_functions)


def _linear_entries():
    from ..loop import linear_kernel

    return (linear_kernel.run_linear_loop,)


def _ekf_entries():
    from ..loop import ekf_kernel

    return (ekf_kernel.run_ekf_loop,)


def _ukf_entries():
    from ..loop import ukf_kernel

    return (ukf_kernel.run_ukf_loop,)


def _python_entries():
    from ..estimation import core
    from ..integrate import integrator, sampleflow, shortpiece

    return (integrator.integrate, sampleflow.flow_pieces, shortpiece.short_piece,
            core.censored_update)


def _run_linear():
    _simulate(controller="lqr-reel-rate")
    _simulate(controller="lqr-tension")


def _run_python():
    _simulate(controller="onoff", loop="python")  # (onoff runs compiled by default)
    _simulate(controller="lqr-tension", estimator="ekf", loop="python")  # (filterpy's update)
    _simulate(controller="lqr-reel-rate", estimator="ekf", loop="python")  # (the censored one)


#: the compile steps, in the order :func:`compile_ahead` takes them (each reuses what the ones
#: before it compiled)
GROUPS = (
    Group("open loop", _open_entries, _run_open),
    Group("closed loop", _linear_entries, _run_linear),
    Group("sampled loop in Python", _python_entries, _run_python),
    Group("closed loop with the EKF", _ekf_entries,
          lambda: _simulate(controller="lqr-reel-rate", estimator="ekf")),
    Group("closed loop with the UKF", _ukf_entries,
          lambda: _simulate(controller="lqr-reel-rate", estimator="ukf")),
    Group("bead model (tethers with mass)", _beads_entries, _run_beads),
)


def pending(groups=GROUPS) -> list[Group]:
    """The groups with an entry point that numba has not compiled and cached yet."""
    return [g for g in groups if not all(is_cached(d) for d in g.entries())]


#: with two processes, the Python loop's and the EKF's groups compile in the second, beside
#: the others; both compile the open loop's kernels they share (the cache's lock makes that
#: safe, not shorter)
_BESIDE = ("sampled loop in Python", "closed loop with the EKF")


def _chains(todo: list[Group], jobs: int) -> list[list[str]]:
    """The groups' names in ``jobs`` (at most two) lists, each compiled in order by one
    process."""
    names = [g.name for g in todo]
    if jobs < 2:
        return [names]
    first = [n for n in names if n not in _BESIDE]
    return [c for c in (first, [n for n in names if n in _BESIDE]) if c]


def _run_chain(names, out=None) -> None:
    """Compile the groups ``names`` in order in this process, a line each on ``out``."""
    out = sys.stderr if out is None else out
    groups = {g.name: g for g in GROUPS}
    for name in names:
        t0 = time.perf_counter()
        print(f"compile: {name} (about {AHEAD_S[name]:.0f} s) ...", file=out, flush=True)
        with announcing(False):
            groups[name].run()
        print(f"compile: {name} done in {time.perf_counter() - t0:.1f} s", file=out, flush=True)


def compile_ahead(jobs: int | None = None, out=None) -> float:
    """Compile every group not yet cached, a line per group on ``out`` (stderr); returns the
    seconds it took. With ``jobs`` >= 2 (default: two where there are two cores) the Python
    loop's and the EKF's groups compile in a second process beside the others. A Ctrl-C stops
    it: what was compiled stays cached, and the rest compiles at the next call."""
    out = sys.stderr if out is None else out
    if jobs is None:
        jobs = min(2, os.cpu_count() or 1)
    todo = pending()
    start = time.perf_counter()
    if not todo:
        print("compile: every kernel is compiled and cached already", file=out, flush=True)
        return 0.0
    chains = _chains(todo, jobs)
    expected = max(sum(AHEAD_S[n] for n in chain) for chain in chains)
    about = f"{expected / 60:.1f} minutes" if expected >= 90 else f"{expected:.0f} s"
    print(f"compile: {len(todo)} groups of kernels in {len(chains)} process"
          f"{'es' if len(chains) > 1 else ''}, about {about} (once after an install or an "
          "update)", file=out, flush=True)
    try:
        if len(chains) == 1:
            _run_chain(chains[0], out)
        else:
            # (each worker prints its lines to the stderr it inherits; on Ctrl-C they are ended
            # at once: each cache file is written whole, data before index, under the lock,
            # which a killed process releases)
            interrupts.in_workers(_run_chain, chains, len(chains), lambda result: None)
    except KeyboardInterrupt:
        print("compile: interrupted; what was compiled stays cached, the rest compiles at the "
              "next `tethercontrol compile` or first run", file=out, flush=True)
        raise
    took = time.perf_counter() - start
    print(f"compile: done in {took:.0f} s; later runs load the compiled kernels from numba's "
          "cache", file=out, flush=True)
    return took
