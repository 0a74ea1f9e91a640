"""Ctrl-C while compiled code runs: deferred to the next safe point, then raised as
:class:`~tethercontrol.errors.Interrupted`.

A ``KeyboardInterrupt`` raised while a numba function returns its results can leave the
interpreter in a state that ends in a segmentation fault. So, inside :func:`deferred`, SIGINT only
sets a flag; the loops call :func:`check` between compiled pieces (at most a fraction of a second
apart, see :class:`Pacer`) and that raises :class:`Interrupted`, a ``KeyboardInterrupt`` that says
at which orbit angle the run stopped. Outside :func:`deferred` Python's own handler is untouched.

The handler is installed only from the main thread and only over Python's default handler: a
worker process that ignores SIGINT, or an application with its own handler, keeps its choice.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from contextlib import contextmanager

from .errors import Interrupted

__all__ = ["deferred", "check", "worker_init", "in_workers", "Pacer"]

_state = {"depth": 0, "flag": False, "theta": None, "event": None}


def _handler(signum, frame):
    _state["flag"] = True


@contextmanager
def deferred():
    """Within this block SIGINT sets a flag that :func:`check` turns into :class:`Interrupted`.

    Re-entrant. A Ctrl-C after the last check of a block is raised when the block ends, so that
    an interrupt is never dropped. Only the main thread takes SIGINT (Python delivers it there):
    in another thread this does nothing, and its runs stop only on a worker's event.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    install = (_state["depth"] == 0
               and signal.getsignal(signal.SIGINT) is signal.default_int_handler)
    if install:
        _state.update(flag=False, theta=None)
        previous = signal.signal(signal.SIGINT, _handler)
    _state["depth"] += 1
    try:
        yield
    finally:
        _state["depth"] -= 1
        if install:
            signal.signal(signal.SIGINT, previous)
    if install and _state["flag"]:
        _state["flag"] = False
        raise Interrupted(_state["theta"])


def check(theta: float | None) -> None:
    """Raise :class:`Interrupted` if Ctrl-C was pressed (or, in a worker, the parent asked the
    runs to stop); ``theta`` is where the run is now."""
    event = _state["event"]
    if event is not None and event.is_set():
        raise Interrupted(theta)
    if threading.current_thread() is not threading.main_thread():
        return  # the flag is the main thread's Ctrl-C: another thread's run does not take it
    _state["theta"] = theta
    if _state["flag"]:
        _state["flag"] = False
        raise Interrupted(theta)


def worker_init(event) -> None:
    """Initializer of a worker process: it ignores SIGINT (which the terminal sends to the whole
    process group; the parent takes it), and its runs stop at their next :func:`check` once
    ``event`` (a ``multiprocessing.Event``) is set."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _state["event"] = event


class Pacer:
    """Pause points for a compiled run, so that each piece takes about ``target_s`` of wall time.

    The first piece spans ``first`` of the run (of the orbit angle ``theta_end``), at most a
    hundredth of an orbit; each next one is scaled by how long the last took (by at most 4x up or
    down). Where the integrator pauses does not change its steps
    (:func:`tethercontrol.integrate.integrator.integrate`), so the results do not depend on the
    machine's speed.
    """

    def __init__(self, theta_end: float, target_s: float = 0.1, first: float = 0.02):
        self.theta_end = theta_end
        self.target_s = target_s
        self.span = min(first * theta_end, 0.02 * math.pi)
        self.t_last = None

    def next_pause(self, theta: float) -> float:
        """The orbit angle of the next pause, from where the run stands (``theta``)."""
        now = time.perf_counter()
        if self.t_last is not None and now > self.t_last:
            self.span *= min(4.0, max(0.25, self.target_s / (now - self.t_last)))
        self.t_last = now
        return min(self.theta_end, theta + self.span)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent takes Ctrl-C and ends the workers


def in_workers(func, items, jobs: int, done) -> None:
    """``func(item)`` for each of ``items`` in ``jobs`` spawned worker processes, ``done(result)``
    in this process as each finishes.

    Ctrl-C (or any error here) ends the workers at once; a worker that dies (a crash, the
    out-of-memory killer) raises ``BrokenProcessPool`` instead of leaving the wait hanging. The
    workers ignore SIGINT: a terminal's Ctrl-C reaches the whole process group, and this process
    decides. Inside :func:`deferred` it is taken here at the next poll, every 0.2 s.
    """
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_ignore_sigint)
    try:
        pending = {pool.submit(func, item) for item in items}
        while pending:
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for fut in finished:
                done(fut.result())
            check(None)
    except BaseException:
        # the executor's worker processes: no public handle before Python 3.14
        workers = list((getattr(pool, "_processes", None) or {}).values())
        for p in workers:
            p.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        for p in workers:
            p.join(5.0)
        raise
    pool.shutdown()
