"""Monte Carlo of the estimator (and controller) in closed loop: NEES, NIS, errors, amplitudes.

Run ``i`` of ``N`` draws its seed from ``numpy.random.SeedSequence(seed).spawn(N)[i]``: the true
initial state is the case's own plus a draw from the estimator's initial covariance (in alpha,
gamma, l and their rates), the filter starts from the case's state (so its initial error is
exactly that draw), and the sensor noise is seeded from the same sequence. A run is therefore a
pure function of ``(case, designs, orbits, seed, i)`` and gives the same numbers in any process:
runs go to a local process pool (``workers``) or to a Dask distributed cluster (``scheduler``).

Consistency (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking and
Navigation*, 2001, Sec. 5.4): the NEES of an n-state filter averaged over N runs, times N, is
chi-square with N n degrees of freedom; its two-sided 95 % interval divided by N bounds the average
NEES at each time. The same for the NIS with the m readings. The summary calls the filter
consistent when the average over time is inside that interval and at least 90 % of the times
are (95 % expected); ``nees_pitch`` is the same for (alpha, alpha') alone.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

import numpy as np

from .. import interrupts
from ..design.files import load_estimator
from ..errors import ConfigurationError, EstimateDiverged, Interrupted, SimulationError, TetherBroke
from ..estimation.chisquare import chi2_ppf
from ..estimation.prior import prior_sigmas
from ..model import kinematics
from ..problem.build import build_problem
from ..problem.casefile import load_case
from ..problem.grid import MEMORY_SHARE, physical_memory_bytes
from ..problem.parameters import InitialState
from .simulation import MAX_ORBITS, simulate

__all__ = ["run_one", "run_montecarlo", "summarize", "figures"]


def _draw_initial(system, est_design, rng):
    """True initial state: the case's plus a draw from the estimator's prior; and the estimate."""
    prob = build_problem(system)
    sc = prob.scaling
    q0 = np.array([float(v) for v in kinematics.angles(prob.y0[:3], prob.y0[3:6])])
    dq = prior_sigmas(est_design, prob) * rng.standard_normal(6)
    q = q0 + dq
    truth = InitialState(alpha_rad=float(q[0]), gamma_rad=float(q[1]), alpha_dtheta=float(q[3]),
                         gamma_dtheta=float(q[4]), length_m=float(sc.length_m(q[2])),
                         length_rate_m_s=float(sc.length_rate_m_s(q[5])))
    return system.replace(initial=truth), q0


#: what one sample of one run keeps in memory (its traces: about 9 float64 values)
_BYTES_PER_SAMPLE = 9 * 8


def _check_memory(system, est_design, runs, orbits):
    """Refuse, before any run starts, a Monte Carlo whose traces would not fit in memory."""
    if not (isinstance(orbits, int | float) and not isinstance(orbits, bool) and math.isfinite(orbits)
            and 0 < orbits <= MAX_ORBITS):
        raise ConfigurationError(f"orbits must be a number in (0, {MAX_ORBITS:g}], got {orbits!r}")
    samples = orbits * system.orbit.period_s / est_design.sensor_period_s
    need = runs * samples * _BYTES_PER_SAMPLE
    total = physical_memory_bytes()
    if total is not None and need > MEMORY_SHARE * total:
        raise ConfigurationError(
            f"{runs} runs of {orbits:g} orbits would keep about {need / 1e9:.3g} GB of traces "
            f"({samples:.3g} samples a run), more than half this machine's {total / 1e9:.3g} GB: "
            "use fewer runs or orbits")


#: why a run is listed in ``failed_runs`` (its ``kind``), and what that means
FAILED_KINDS = {"diverged": "the estimate could no longer be propagated",
                "tether broke": "the law on the estimate broke a tether",
                "tether broke, truth-fed": "the law reading the truth broke a tether"}


def _failed(index, exc, kind):
    return {"index": index, "failed": str(exc), "failed_theta": exc.theta, "failed_kind": kind}


def run_one(case, overrides, controller, estimator, orbits, seed, index, runs, truth_fed=True):
    """One Monte Carlo run (a pure function of its arguments); returns its traces and figures.
    With a controller and ``truth_fed`` (the Monte Carlo's way) the law also runs from the same
    start on the truth, for ``truth_fed_swing_rad``; without, that is None."""
    ss = np.random.SeedSequence(seed).spawn(runs)[index]
    rng = np.random.default_rng(ss)
    system = load_case(case, overrides)
    est_design = load_estimator(estimator)
    truth, estimate0 = _draw_initial(system, est_design, rng)
    noise_seed = int(ss.generate_state(1)[0])
    try:
        r = simulate(truth, orbits=orbits, controller=controller, estimator=est_design,
                     seed=noise_seed, estimate0=estimate0, points_per_orbit=200)
    except EstimateDiverged as exc:  # a result of the Monte Carlo, not a failure of it
        return _failed(index, exc, "diverged")
    except TetherBroke as exc:  # so is a tether broken by the law acting on the estimate
        return _failed(index, exc, "tether broke")
    tr = r.estimator_trace
    last = r.theta >= r.theta[-1] - min(2 * math.pi, r.theta[-1])
    truth_swing = None
    if controller is not None and truth_fed:  # the same start, the law reading the truth
        try:
            rt = simulate(truth, orbits=orbits, controller=controller, points_per_orbit=200)
        except TetherBroke as exc:  # (the run has no comparison to stand beside)
            return _failed(index, exc, "tether broke, truth-fed")
        last_t = rt.theta >= rt.theta[-1] - min(2 * math.pi, rt.theta[-1])
        truth_swing = float(0.5 * np.ptp(rt.alpha_rad[last_t]))
    return {
        "index": index,
        "theta": tr["theta"],
        "nees": tr["nees"],
        "nees_pitch": tr["nees_pitch"],
        "nis": tr["nis"],
        "alpha_err": tr["alpha_err"],
        "alpha_dtheta_err": tr["alpha_dtheta_err"],
        "final_swing_rad": float(0.5 * np.ptp(r.alpha_rad[last])),
        "truth_fed_swing_rad": truth_swing,
        "diverged": r.estimator["diverged"],
        "gated": r.estimator["gated"],
        "nis_dimension": r.estimator["nis_dimension"],
    }


def run_montecarlo(case, controller=None, estimator="ekf", runs=10, orbits=1.0, seed=0,
                   workers=None, scheduler=None, overrides=(), progress=None):
    """Run ``runs`` seeded closed-loop runs and summarize the estimator's consistency.

    Run ``i`` draws its true initial state from the estimator's prior around the case's own and
    seeds its sensor noise from ``numpy.random.SeedSequence(seed).spawn(runs)[i]``, so every
    run is a pure function of the arguments, wherever it runs.

    Parameters
    ----------
    case : str or path-like
        A preset name or a case file.
    controller : str, path-like or None, optional
        A shipped controller design or a design file; None (the default) runs open loop.
    estimator : str or path-like, optional
        A shipped estimator design or a file (default ``"ekf"``).
    runs : int, optional
        Number of runs, >= 2 (default 10).
    orbits : float, optional
        Length of each run in orbits (default 1).
    seed : int, optional
        Base seed, >= 0 (default 0).
    workers : int or None, optional
        Local processes, at most the number of cores (default: all of them); 1 runs in this
        process.
    scheduler : str, distributed.Client or None, optional
        The address of a Dask distributed scheduler (``tcp://SCHEDULER-HOST:8786``) or a
        ``distributed.Client``: the runs go there instead (needs ``tethercontrol[dask]``).
    overrides : sequence of str, optional
        ``section.key=value`` changes to the case, as ``--set``.
    progress : callable or None, optional
        Called with the fraction of completed runs after each run completes.

    Returns
    -------
    summary : dict
        What ``montecarlo.json`` holds: the average NEES (``"nees"``, ``"nees_pitch"``) and NIS
        (``"nis"``) with their 95 % chi-square bounds, the share of times inside and the
        verdict ``consistent``; RMS pitch errors; each run's last-orbit swing on the estimate
        and on the truth; the diverged and failed runs.
    runs : list of dict
        Each run's traces, in run order.

    Raises
    ------
    ConfigurationError
        For invalid arguments, or a Monte Carlo whose traces would not fit in half the
        machine's memory, before any run starts.
    Interrupted
        On Ctrl-C: the workers stop at their next pause and nothing is returned.
    """
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 2:
        raise ConfigurationError(f"runs must be an integer >= 2, got {runs!r}")
    if estimator is None:
        raise ConfigurationError("a Monte Carlo needs an estimator (--estimator ekf)")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ConfigurationError(f"workers must be an integer >= 1, got {workers!r}")
    cores = os.cpu_count() or 1
    if workers is not None and scheduler is None and workers > cores:
        raise ConfigurationError(f"workers must be at most {cores} (this machine's cores) without a "
                                 f"scheduler, got {workers}")
    # validate everything once here, so that errors come back as one line, not from a worker
    system = load_case(case, overrides)
    load_estimator(estimator)
    if controller is not None:
        from ..design.files import load_design
        from ..design.laws import bind_design

        bind_design(load_design(controller), system)
    _check_memory(system, load_estimator(estimator), runs, orbits)
    args = [(case, tuple(overrides), controller, estimator, orbits, seed, i, runs) for i in range(runs)]
    results, executor = _execute(args, workers, scheduler, progress or (lambda fraction: None))
    results = sorted(results, key=lambda d: d["index"])
    return summarize(results, case, controller, estimator, orbits, seed, executor), results


def _execute(args, workers, scheduler, progress):
    """Run ``run_one`` on every argument tuple (here, on a process pool or on Dask), reporting
    each completed run; returns the results (in completion order) and a description.

    Ctrl-C (:mod:`tethercontrol.interrupts`) stops the runs in flight at their next pause,
    cancels the others and raises :class:`~tethercontrol.errors.Interrupted` saying how many had
    completed; no partial summary is returned."""
    results = []
    try:
        with interrupts.deferred():
            if scheduler is not None:
                executor = _on_dask(args, scheduler, results, progress)
            elif workers == 1:
                for a in args:
                    results.append(run_one(*a))
                    progress(len(results) / len(args))
                executor = "this process"
            else:
                executor = _on_pool(args, workers, results, progress)
    except KeyboardInterrupt:
        raise Interrupted(detail=f"after {len(results)} of {len(args)} runs") from None
    return results, executor


#: how often (seconds) a waiting parent looks for completed runs and for Ctrl-C
_POLL_S = 0.2


def _on_pool(args, workers, results, progress):
    stop = multiprocessing.get_context().Event()
    with ProcessPoolExecutor(max_workers=workers, initializer=interrupts.worker_init,
                             initargs=(stop,)) as pool:
        pending = {pool.submit(run_one, *a) for a in args}
        try:
            while pending:
                done, pending = wait(pending, timeout=_POLL_S, return_when=FIRST_COMPLETED)
                for fut in done:
                    results.append(fut.result())
                    progress(len(results) / len(args))
                interrupts.check(None)
        except BaseException:
            stop.set()  # the runs in flight stop at their next pause (about 0.1 s)
            for fut in pending:
                fut.cancel()
            raise
    return f"{workers or 'all'} local processes"


def _on_dask(args, scheduler, results, progress):
    client, own = _dask_client(scheduler)
    try:
        pending = set(client.map(run_one, *zip(*args, strict=True), pure=False))
        try:
            while pending:
                done = {f for f in pending if f.done()}
                pending -= done
                for fut in done:
                    results.append(fut.result())
                    progress(len(results) / len(args))
                if not done:
                    interrupts.check(None)
                    time.sleep(_POLL_S)
        except BaseException:
            client.cancel(list(pending))
            raise
        return f"dask ({client.scheduler.address})"
    finally:
        if own:
            client.close()


#: how long to wait for a Dask scheduler to answer before saying it does not
DASK_TIMEOUT_S = 10


def _dask_client(scheduler):
    """A connected ``distributed.Client`` (and whether it is ours to close), or one line saying
    why there is none."""
    try:
        from distributed import Client
    except ImportError:
        raise ConfigurationError("--scheduler needs Dask: pip install 'tethercontrol[dask]'") from None
    if isinstance(scheduler, Client):
        return scheduler, False
    if not isinstance(scheduler, str):
        raise ConfigurationError(f"scheduler must be an address such as 'tcp://SCHEDULER-HOST:8786' "
                                 f"or a distributed.Client, got {type(scheduler).__name__}")
    if not scheduler.startswith(("tls://", "wss://")):
        _probe_scheduler(scheduler)  # (tls:// and wss:// need the client's security settings)
    try:
        return Client(scheduler, timeout=f"{DASK_TIMEOUT_S}s", set_as_default=False), True
    except Exception as exc:  # noqa: BLE001 - it answered the probe, then failed: say how, in a line
        raise ConfigurationError(f"the Dask scheduler at {scheduler!r} refused a client "
                                 f"({type(exc).__name__}: {_first_line(exc)})") from None


def _first_line(exc) -> str:
    return (str(exc).splitlines() or [type(exc).__name__])[0][:160]


def _probe_scheduler(address: str) -> None:
    """Ask ``address`` who it is (the scheduler's ``identity`` call) within
    :data:`DASK_TIMEOUT_S`, in a thread of its own (a caller may be inside an event loop); one
    line if nothing answers or what answers is not a Dask scheduler. A ``Client`` that fails to
    connect takes 20 s more to give up and prints tracebacks as it goes; this does neither."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    from distributed.comm import connect

    async def ask():
        comm = await connect(address, timeout=DASK_TIMEOUT_S)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    with ThreadPoolExecutor(1) as pool:
        fut = pool.submit(asyncio.run, asyncio.wait_for(ask(), DASK_TIMEOUT_S))
        try:
            reply = fut.result(timeout=DASK_TIMEOUT_S + 5)
        except (OSError, TimeoutError) as exc:  # refused, unreachable, or silent
            raise ConfigurationError(f"no Dask scheduler answered at {address!r} within "
                                     f"{DASK_TIMEOUT_S} s ({type(exc).__name__}: "
                                     f"{_first_line(exc)})") from None
        except Exception as exc:  # noqa: BLE001 - whatever went wrong, the answer is one line
            raise ConfigurationError(f"what answered at {address!r} does not speak Dask's "
                                     f"protocol, or the address is not one ({type(exc).__name__}: "
                                     f"{_first_line(exc)[:80]})") from None
    if not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        raise ConfigurationError(f"what answered at {address!r} is not a Dask scheduler "
                                 f"(its identity: {str(reply)[:120]})")


def summarize(results, case, controller, estimator, orbits, seed, executor):
    """The consistency summary. Runs that stopped (``failed``: the estimate could no longer be
    propagated, or a tether broke; :data:`FAILED_KINDS`) are listed with where and why, those
    whose estimate diverged count as diverged and those that broke a tether as broken; the
    averages are over the others, and a filter with a failed run is not called consistent."""
    failed = [{"index": r["index"], "theta": r["failed_theta"], "reason": r["failed"],
               "kind": r["failed_kind"]} for r in results if "failed" in r]
    results = [r for r in results if "failed" not in r]
    if not results:
        raise SimulationError(f"every one of the {len(failed)} runs failed; the first: "
                              f"{failed[0]['reason']}")
    n_runs = len(results)
    k = min(len(r["nees"]) for r in results)
    nees = np.array([r["nees"][:k] for r in results])
    nis = np.array([r["nis"][:k] for r in results])
    neesp = np.array([r["nees_pitch"][:k] for r in results])
    theta = np.asarray(results[0]["theta"][:k])
    ae = np.array([r["alpha_err"][:k] for r in results])
    ade = np.array([r["alpha_dtheta_err"][:k] for r in results])
    n, m = 6, results[0]["nis_dimension"]
    anees, anis, aneesp = nees.mean(axis=0), nis.mean(axis=0), neesp.mean(axis=0)
    nees_lo, nees_hi = chi2_ppf([0.025, 0.975], n_runs * n) / n_runs
    nis_lo, nis_hi = chi2_ppf([0.025, 0.975], n_runs * m) / n_runs
    p_lo, p_hi = chi2_ppf([0.025, 0.975], n_runs * 2) / n_runs

    def block(avg, lo, hi, dim):
        inside = float(np.mean((avg >= lo) & (avg <= hi)))
        mean = float(avg.mean())
        # per-time 95 % bounds: about 95 % of the times should lie inside
        return {"dimension": dim, "average": mean, "bounds_95": [float(lo), float(hi)],
                "fraction_of_times_inside": inside,
                "consistent": bool(lo <= mean <= hi and inside >= 0.9 and not failed)}

    last = theta >= theta[-1] - 2 * math.pi
    return {
        "case": case, "controller": controller, "estimator": estimator, "orbits": orbits,
        "seed": seed, "runs": n_runs + len(failed), "averaged_runs": n_runs,
        "failed_runs": failed, "executor": executor, "samples_per_run": int(k),
        "nees": block(anees, nees_lo, nees_hi, n),
        "nees_pitch": block(aneesp, p_lo, p_hi, 2),
        "nis": block(anis, nis_lo, nis_hi, m),
        "rms_alpha_error_rad": float(np.sqrt(np.mean(ae**2))),
        "rms_alpha_dtheta_error": float(np.sqrt(np.mean(ade**2))),
        "rms_alpha_error_last_orbit_rad": float(np.sqrt(np.mean(ae[:, last] ** 2))),
        "final_swing_rad": [r["final_swing_rad"] for r in results],
        "truth_fed_swing_rad": ([r["truth_fed_swing_rad"] for r in results]
                                if controller is not None else None),
        "diverged_runs": (int(sum(r["diverged"] for r in results))
                          + sum(f["kind"] == "diverged" for f in failed)),
        "broken_runs": sum(f["kind"] != "diverged" for f in failed),
        "gated_readings": int(sum(r["gated"] for r in results)),
        "time_theta": list(map(float, results[0]["theta"][:k])),
        "average_nees": anees.tolist(),
        "average_nis": anis.tolist(),
        "rms_alpha_error_by_time": np.sqrt(np.mean(ae**2, axis=0)).tolist(),
    }


def figures(summary):
    """NEES and NIS with their 95 % bounds, the RMS pitch error, and the final swings."""
    from matplotlib.figure import Figure

    x = np.array(summary["time_theta"]) / (2 * math.pi)
    fig = Figure(figsize=(10, 10), layout="constrained")
    a1, a2, a3, a4 = fig.subplots(4, 1)
    for ax, key, label in ((a1, "nees", "average NEES"), (a2, "nis", "average NIS")):
        ax.plot(x, summary[f"average_{key}"], lw=0.7, label=f"{label} over {summary['runs']} runs")
        lo, hi = summary[key]["bounds_95"]
        ax.axhline(lo, color="k", ls=":", label="95 % chi-square bounds")
        ax.axhline(hi, color="k", ls=":")
        ax.axhline(summary[key]["dimension"], color="0.5", lw=0.8, label="expected value")
        ax.set_yscale("log")
        ax.set_ylabel(f"{label} [-]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    a3.semilogy(x, summary["rms_alpha_error_by_time"], lw=0.8, label="RMS over runs")
    a3.set_ylabel("pitch error α̂ - α [rad]")
    a3.set_xlabel("orbit angle θ / 2π [orbits]")
    a3.grid(True, which="both", alpha=0.3)
    a3.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    both = summary["final_swing_rad"] + (summary.get("truth_fed_swing_rad") or [])
    bins = np.histogram_bin_edges(np.degrees(both), bins=max(5, summary["runs"] // 3))
    a4.hist(np.degrees(summary["final_swing_rad"]), bins=bins, alpha=0.7,
            label="acting on the estimate")
    if summary.get("truth_fed_swing_rad"):
        a4.hist(np.degrees(summary["truth_fed_swing_rad"]), bins=bins, histtype="step", lw=1.5,
                color="k", label="reading the truth (same starts)")
    a4.set_xlabel("pitch swing in the last orbit (half peak-to-peak) [deg]")
    a4.set_ylabel("runs")
    a4.grid(True, alpha=0.3)
    a4.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    fig.suptitle(f"Monte Carlo: {summary['case']}, controller {summary['controller']}, "
                 f"estimator {summary['estimator']}, {summary['runs']} runs")
    return fig
