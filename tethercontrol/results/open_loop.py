"""The runner: integrates a :class:`~tethercontrol.problem.build.Problem` over an output grid.

Open loop, with the compiled integrator (:func:`run_compiled`) or with
:func:`scipy.integrate.solve_ivp` (:func:`run_scipy`, the reference, restarted at every located
slack/taut event). The closed-loop paths are in :mod:`tethercontrol.loop`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from .. import interrupts
from ..errors import SimulationError
from ..integrate import integrator
from ..integrate.integrator import ON_BREAK_CUT
from ..interrupts import Pacer
from ..model import plant, records
from ..numba_cache import announce
from ..problem.build import Problem, function_actuators
from .breaking import broken_error, strain_watch

__all__ = ["run_compiled", "scipy_rhs", "scipy_events", "run_scipy"]


def run_compiled(prob, t_eval, rtol, atol, max_steps, progress, n_chunks=None, cuts=()):
    """The compiled integrator over ``t_eval``, paused every ~0.1 s of wall time to report
    ``progress`` and to take a Ctrl-C (within :func:`tethercontrol.interrupts.deferred`, which
    :func:`~tethercontrol.simulate` sets up), or at ``n_chunks`` equal pieces if given.
    Pausing does not change a single step: the integrator resumes where it stopped.

    ``cuts``: ``(theta, tether)`` pairs (tether from 0), at which the integration stops exactly
    and goes on with that tether cut (:func:`tethercontrol.model.records.cut_tether`); a
    tether with ``on_break = "cut"`` is cut where it breaks, located by the integrator. Returns
    the outputs, the events, the counts, with cuts (or tethers that may break and be cut) the
    tensions and strains at the orbiter (each output with the actuator table of its time; None
    without), and the ``(theta, tether)`` of the tethers that broke and were cut."""
    theta_end = t_eval[-1]
    pacer = Pacer(theta_end) if n_chunks is None else None
    act = prob.act.copy()
    todo = sorted((float(c[0]), int(c[1])) for c in cuts)
    lams, strains = [], []
    y = prob.y0.copy()
    t = 0.0
    h = 0.0
    side = np.zeros(prob.n_events)
    Ys = []
    ev_t, ev_j, ev_d = [], [], []
    nfev = nsteps = 0
    i_done = 0
    k = 0
    peak = strain_watch(prob)  # every accepted step is checked against the breaking strain
    may_cut = bool(cuts) or peak.shape[1] > 0 and bool(np.any(peak[3] == ON_BREAK_CUT))
    breaks = []
    # (each entry point compiles one model: a massless run does not compile the beads')
    step = integrator.integrate_beads if prob.n_beads else integrator.integrate_massless
    announce(step, "bead model (tethers with mass)" if prob.n_beads else "open loop")
    while t < theta_end:
        k += 1
        t_pause = pacer.next_pause(t) if pacer else theta_end * min(1.0, k / n_chunks)
        t_stop = todo[0][0] if todo else theta_end
        status, t, y, h, ye, n_filled, et, ej, ed, nf, ns = step(
            y, t, t_stop, min(t_pause, t_stop), h, side, t_eval[i_done:],
            integrator.Settings(rtol, atol, max_steps - nsteps), prob.model, act, peak)
        nfev += nf
        nsteps += ns
        if status == integrator.STATUS_BROKEN:
            raise broken_error(peak)
        if status not in (integrator.STATUS_OK, integrator.STATUS_CUT):
            raise SimulationError(
                f"integration failed at theta={t:.6g} rad ({t / (2 * math.pi):.4g} orbits): "
                f"{integrator.STATUS_MESSAGES[status]}"
            )
        ye = ye[:n_filled].copy()  # (frees the rest of the call's output buffer)
        if not np.all(np.isfinite(ye)):
            raise SimulationError(f"integration produced non-finite states before theta={t:.6g} rad")
        if may_cut:  # (without, the result takes the tensions from the states, all at once)
            lam, strain = plant.tensions_and_strains(t_eval[i_done:i_done + n_filled], ye,
                                                     prob.model, act)
            lams.append(lam)
            strains.append(strain)
        i_done += n_filled
        Ys.append(ye)
        ev_t.append(et)
        ev_j.append(ej)
        ev_d.append(ed)
        while todo and t >= todo[0][0]:
            records.cut_tether(act, side, prob.model, todo.pop(0)[1])
        if status == integrator.STATUS_CUT:  # (a tether broke where it is cut: from here on)
            j = integrator.pending_break(peak, t)
            records.cut_tether(act, side, prob.model, j)
            peak[3, j] = integrator.ON_BREAK_DONE
            breaks.append((float(t), int(j)))
        if progress is not None:
            progress(min(1.0, t / theta_end))
        interrupts.check(t)
    events = (np.concatenate(ev_t), np.concatenate(ev_j), np.concatenate(ev_d))
    if not may_cut:
        return np.concatenate(Ys), events, nfev, nsteps, None, None, breaks
    return (np.concatenate(Ys), events, nfev, nsteps, np.concatenate(lams), np.concatenate(strains),
            breaks)


def scipy_rhs(prob: Problem, rhs=None, size=None):
    """The right-hand side as a ``fun(theta, y)`` for :func:`scipy.integrate.solve_ivp`.

    ``rhs`` defaults to the compiled plant (:func:`tethercontrol.model.plant.plant_derivative`:
    the massless model or the beaded one); pass a plain-Python version
    (:func:`tethercontrol.compiled.pure_python`) for the baseline. For a user-function reel
    program the unstretched lengths come from the function and their states are ignored.
    ``size``: the length of the state if it carries more than the plant's (a continuous
    controller's states).
    """
    rhs = rhs or plant.plant_derivative
    model, act = prob.model, prob.act
    n_t = prob.n_tethers
    n = prob.y0.size if size is None else size
    lf = prob.length_function
    if lf is None:
        def fun(t, y):
            out = np.empty(n)
            rhs(t, y, out, model, act)
            return out
    else:
        fixed = prob.fixed_model

        def fun(t, y):
            yy = y.copy()
            yy[6:6 + n_t] = lf(t)
            out = np.empty(n)
            rhs(t, yy, out, fixed, function_actuators(prob, t))
            return out
    return fun


def scipy_events(prob: Problem, slack=None):
    """One ``solve_ivp`` event per slack function (per tether, or per segment with beads)."""
    slack = slack or plant.event_functions
    model, act = prob.model, prob.act
    lf = prob.length_function
    fixed = prob.fixed_model
    n_t = prob.n_tethers

    def make(j):
        def ev(t, y):
            g = np.empty(prob.n_events)
            if lf is None:
                slack(t, y, g, model, act)
            else:
                yy = y.copy()
                yy[6:6 + n_t] = lf(t)
                slack(t, yy, g, fixed, function_actuators(prob, t))
            return g[j]
        return ev

    return [make(j) for j in range(prob.n_events)]


def run_scipy(prob, t_eval, rtol, atol, progress, rhs=None, slack=None, y0=None):
    """solve_ivp(DOP853), restarted from each located slack/taut event. ``y0`` overrides the
    initial state (longer than the plant's for a continuous controller's states)."""
    y = prob.y0.copy() if y0 is None else np.asarray(y0, float).copy()
    rhs_fun = scipy_rhs(prob, rhs, y.size)

    def fun(t, y):
        interrupts.check(t)  # solve_ivp's loop is Python: a Ctrl-C stops it at the next stage
        return rhs_fun(t, y)

    evs = scipy_events(prob, slack)
    theta_end = t_eval[-1]
    t = 0.0
    Ys = []
    ev_t, ev_j, ev_d = [], [], []
    nfev = 0
    i_eval = 0
    # Which side of each transition the state is on. After a restart on an event the event
    # function is ~0 at the restart point; the side of the tether that switched is taken from the
    # event, not from the sign of that round-off value.
    side = np.array([1.0 if e(t, y) > 0 else -1.0 for e in evs])
    while True:
        terminal = []
        for j, e in enumerate(evs):
            def wrapped(tt, yy, e=e, s=side[j], t_start=t):
                return s if tt == t_start else e(tt, yy)
            wrapped.terminal = True
            terminal.append(wrapped)
        te = t_eval[i_eval:]
        sol = solve_ivp(fun, (t, theta_end), y, method="DOP853", t_eval=te, rtol=rtol, atol=atol,
                        events=terminal)
        nfev += sol.nfev
        if sol.status == -1:
            where = sol.t[-1] if np.asarray(sol.t).size else t
            raise SimulationError(f"solve_ivp failed at theta={where:.6g} rad: {sol.message}")
        n_new = np.asarray(sol.t).size
        if n_new:
            Ys.append(np.asarray(sol.y).T)
        i_eval += n_new
        if sol.status != 1:
            break
        hits = [(float(tk[0]), k) for k, tk in enumerate(sol.t_events) if tk.size]
        j = min(hits)[1]
        t = float(sol.t_events[j][0])
        y = sol.y_events[j][0].copy()
        ev_t.append(t)
        ev_j.append(j)
        ev_d.append(-int(side[j]))
        side = np.array([1.0 if e(t, y) > 0 else -1.0 for e in evs])
        side[j] = float(ev_d[-1])
        if progress is not None:
            progress(t / theta_end)
    if progress is not None:
        progress(1.0)
    Y = np.concatenate(Ys)
    if not np.all(np.isfinite(Y)):
        raise SimulationError("solve_ivp produced non-finite states")
    if prob.length_function is not None:
        Y[:, 6:6 + prob.n_tethers] = np.array([prob.length_function(t) for t in t_eval])
    # solve_ivp does not report its number of steps
    return Y, (np.array(ev_t), np.array(ev_j, dtype=int), np.array(ev_d, dtype=int)), nfev, None


