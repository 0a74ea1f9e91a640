"""The compiled sampled-data loop for the laws that run compiled (numba): no Python per sample.

For a law in a :data:`~tethercontrol.loop.records.LawForm` (a linear controller
``e = M (s - s_eq)``, ``u = u_eq + C xc + D e``, ``xc <- A xc + B e``, or the scheduled reel law
of ``retrieval-lqr``: :mod:`tethercontrol.loop.law_kernel`) this runs, at every sample
``theta_k = k T`` between two returns to Python, what :mod:`tethercontrol.loop.python_loop` does
with the same parts in Python:

1. the signal vector ``s`` from the true state (:mod:`tethercontrol.problem.signals`: attitude,
   distance, rates, reel lengths and tensions; a servo-held tether's tension is what its servo
   delivers and its reel length the one that carries it);
2. the law (:func:`tethercontrol.loop.law_kernel.command`);
3. the actuator (:mod:`tethercontrol.loop.actuators`): a tension servo limited to
   ``[0, limit]`` with a first-order lag (or that command to winches' tension loops), or a
   reel limited to ``+-limit`` reached at the acceleration limit, the sample split where a ramp ends;
4. the plant, integrated over each piece (a ramp's short piece in one Bogacki-Shampine step,
   :func:`tethercontrol.integrate.shortpiece.short_piece`, the others with
   :func:`tethercontrol.integrate.integrator.integrate_into`), and the outputs (states,
   tensions, strains, commanded and delivered actuator values) at the output points inside it.

The loop's records are those of :mod:`tethercontrol.loop.records`. The tests compare this loop
with the Python one.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..integrate.integrator import (
    STATUS_CUT,
    STATUS_MAX_STEPS,
    STATUS_OK,
    Settings,
    cut_pending,
    cut_row,
    event_lists,
    integrate_into,
    outputs_to,
    pending_break,
    workspace,
)
from ..integrate.shortpiece import short_piece, to_try
from ..model.plant import attachment_tension
from ..model.records import LAM_START, LAM_TARGET, TAU, THETA_REF, U_REF, U_SLOPE
from ..model.transforms import spherical_state
from .actuators import floor_allocation, ramp_buffers, ramp_into, set_reel
from .law_kernel import COMMAND_OK, command, logged_mode
from .records import KIND_REEL, KIND_TENSION, KIND_WINCH_TENSION

__all__ = ["integrate_piece", "law_failed", "run_linear_loop", "servo_targets", "signal_vector"]

#: entries of the loop's scalar state ``st``: the sample's start, the next step size, the sample,
#: the next output point, the right-hand-side calls and steps so far, the status
#: (:data:`~tethercontrol.integrate.integrator.STATUS_OK`, an integrator's code or a law's:
#: :mod:`tethercontrol.loop.law_kernel`) and the value the law failed on (a scheduled law's
#: distance outside its table)
T, H, K, I_EVAL, NFEV, NSTEPS, STATUS, LAW_VALUE = range(8)
N_STATE = 8


@kernel
def signal_vector(theta, y, lam, servo, model, out):
    """The signal vector of :mod:`tethercontrol.problem.signals` at state ``y`` with tensions
    ``lam``, into ``out``. ``servo``: the tethers hang on tension servos (reel lengths from the
    tension)."""
    n = model.size
    q = spherical_state(y[:6])
    for i in range(6):
        out[i] = q[i]
    x, yy, z = y[0], y[1], y[2]
    for j in range(n):
        if servo:
            p = model[j]["P"]
            dx, dy, dz = x - p[0], yy - p[1], z - p[2]
            out[6 + j] = math.sqrt(dx * dx + dy * dy + dz * dz) / (1.0 + lam[j] / model[j]["delta"])
        else:
            out[6 + j] = y[6 + j]
        out[6 + n + j] = lam[j]


@kernel
def law_failed(st, code, s):
    """Whether the law's return ``code`` (:func:`tethercontrol.loop.law_kernel.command`) is a
    failure; if so it goes into ``st[STATUS]``, with the distance ``s[2]`` it failed at."""
    if code == COMMAND_OK:
        return False
    st[STATUS] = code
    st[LAW_VALUE] = s[2]
    return True


@kernel
def integrate_piece(state, a, b, span, out, kind, settings, model, act, work, events, peak):
    """Integrate ``[a, b]``, a piece of a sample ``span`` long, with the actuator table as set,
    in the scratch ``work`` (:func:`~tethercontrol.integrate.integrator.workspace`), fill the
    outputs inside it and add its located events to ``events`` (three lists). A piece of at most
    :data:`~tethercontrol.integrate.shortpiece.SHORT_PIECE` of the sample (before a ramp's end)
    is first tried in one Bogacki-Shampine step
    (:func:`~tethercontrol.integrate.shortpiece.short_piece`). A tether cut where it breaks is
    cut there (:func:`~tethercontrol.integrate.integrator.cut_row`) and the piece goes on
    without it."""
    st = state.st
    if to_try(a, b, span, model, st[NSTEPS], settings.max_steps):
        i0 = int(st[I_EVAL])
        i1 = outputs_to(out.t_eval, i0, b)
        st[NFEV] += 4
        if short_piece(work, state.y, a, b, state.side, out.t_eval[i0:i1], out.Y[i0:i1],
                       settings, model, act, peak):
            st[NSTEPS] += 1
            _record(i0, i1 - i0, out, kind, state.cmd, state.mode[0], model, act)
            st[I_EVAL] = i1
            return
    while True:
        i0 = int(st[I_EVAL])
        i1 = outputs_to(out.t_eval, i0, b)
        left = Settings(settings.rtol, settings.atol, int(settings.max_steps - st[NSTEPS]))
        status, t, h_abs, n_eval, nfev, nsteps = integrate_into(
            work, state.y, a, b, b, st[H], state.side, (out.t_eval[i0:i1], out.Y[i0:i1]),
            events, left, model, act, peak)
        st[NFEV] += nfev
        st[NSTEPS] += nsteps
        if status != STATUS_OK and status != STATUS_CUT:
            st[STATUS] = status
            st[T] = t
            return
        st[H] = h_abs
        _record(i0, n_eval, out, kind, state.cmd, state.mode[0], model, act)
        st[I_EVAL] = i0 + n_eval
        if status == STATUS_OK:
            return
        cut_row(act, state.side, model, pending_break(peak, t))
        a = t


@kernel
def _record(i0, n_eval, out, kind, cmd, mode, model, act):
    """The outputs ``i0 .. i0 + n_eval`` of one integrated piece beside its states: tensions and
    strains at the orbiter, the command, what the actuator delivered and the law's discrete state
    ``mode``."""
    n = model.size
    for i in range(i0, i0 + n_eval):
        te = out.t_eval[i]
        out.mode[i] = mode
        for j in range(n):
            lam, eps, lj, dx, dy, dz = attachment_tension(te, out.Y[i], j, model, act)
            out.lam[i, j] = lam
            out.strain[i, j] = lam / model[j]["delta"] if kind == KIND_TENSION else eps
            out.cmd[i, j] = cmd[j]
            if kind != KIND_REEL:  # (a servo's tension, or the tension at a winch's drum)
                out.delivered[i, j] = lam
            else:
                out.delivered[i, j] = act[j, U_REF] + act[j, U_SLOPE] * (te - act[j, THETA_REF])


@kernel
def _reel_hold(state, t, t1, u, out, loop, settings, model, act, ramp, work, events, peak):
    """Hold a reel command over ``[t, t1]`` (the ramp of
    :func:`tethercontrol.loop.actuators.ramp_into`, into ``ramp``), integrating piece by piece."""
    nc = ramp_into(t, t1, state.rate, u, loop.a_max, ramp)
    cs = ramp.cuts
    for q in range(nc - 1):
        a, b = cs[q], cs[q + 1]
        set_reel(act, q, a, b, cs, ramp.u_a, ramp.slope, state.travel)
        integrate_piece(state, a, b, t1 - t, out, np.int64(KIND_REEL), settings, model, act,
                        work, events, peak)
        if state.st[STATUS] != STATUS_OK:
            return
    state.rate[:] = ramp.end


@kernel
def servo_targets(state, t, t1, u, loop, act):
    """A tension command held over ``[t, t1]``: the servos' targets in ``[0, limit]`` (winches':
    raised to their least tensions, :func:`~tethercontrol.loop.actuators.floor_allocation`; zero for
    a tether that has been cut, ``loop.live``) into the actuator table, reached through their lag
    (exactly, referred to the sample's start); the tensions delivered at ``t1`` into
    ``state.lam_del``."""
    decay = math.exp(-(t1 - t) / loop.tau) if loop.tau > 0.0 else 0.0
    lam_del = state.lam_del
    if loop.kind == KIND_WINCH_TENSION:  # (the winches' least tensions, the total kept)
        floor_allocation(u.copy(), loop.floor, loop.limit, loop.live, u)
    for j in range(lam_del.size):
        target = min(max(u[j], 0.0), loop.limit) * loop.live[j]
        act[j, THETA_REF] = t
        act[j, LAM_TARGET] = target
        act[j, LAM_START] = lam_del[j]
        act[j, TAU] = loop.tau
        lam_del[j] = target + (lam_del[j] - target) * decay


@kernel
def _servo_hold(state, t, t1, u, out, loop, settings, model, act, work, events, peak):
    """Hold a tension command over ``[t, t1]`` (:func:`servo_targets`), integrating it (the
    servos', or the winches' tension loops')."""
    servo_targets(state, t, t1, u, loop, act)
    integrate_piece(state, t, t1, t1 - t, out, np.int64(loop.kind), settings, model, act, work,
                    events, peak)


@kernel
def run_linear_loop(state, t_pause, out, loop, settings, model, act, law, peak):
    """Run the sampled loop from ``state.st[T]`` until ``t_pause`` (a sample boundary at or
    after it) or ``loop.t_end``. Updates ``state`` and the outputs in place; returns the located
    events ``(theta, tether, direction)`` of this call. ``peak``: the integrator's strain watch."""
    n = model.size
    st = state.st
    events = event_lists()
    work = workspace(state.y.size, state.side.size)  # (the integrator's and the ramp's scratch)
    ramp = ramp_buffers(n)
    s = np.empty(6 + 2 * n)
    lam = np.empty(n)
    u = np.empty(n)
    tension = loop.kind == KIND_TENSION  # (servos: the tensions and lengths are theirs)
    held = loop.kind != KIND_REEL  # (a tension command, to servos or to winches)
    while st[T] < loop.t_end and st[T] < t_pause:
        t = st[T]
        k = int(st[K])
        t1 = min((k + 1) * loop.period, loop.t_end)
        if tension:
            lam[:] = state.lam_del
        else:
            for j in range(n):
                lam[j] = attachment_tension(t, state.y, j, model, act)[0]
        signal_vector(t, state.y, lam, tension, model, s)
        if law_failed(st, command(t, s, state.xc, law, u, state.cmd), s):
            break
        state.mode[0] = logged_mode(law, state.xc)
        if held:
            _servo_hold(state, t, t1, u, out, loop, settings, model, act, work, events, peak)
        else:
            for j in range(n):
                u[j] = min(max(u[j], -loop.limit), loop.limit)
            _reel_hold(state, t, t1, u, out, loop, settings, model, act, ramp, work, events,
                       peak)
        if st[STATUS] != STATUS_OK:
            break
        if st[NSTEPS] >= settings.max_steps and t1 < loop.t_end:  # (at the end: done)
            st[STATUS] = STATUS_MAX_STEPS
            break
        st[T] = t1
        st[K] = k + 1
        if cut_pending(peak):  # (a tether broke and was cut: the runner binds the law again)
            break
    ev_t, ev_j, ev_d = events
    return np.array(ev_t), np.array(ev_j), np.array(ev_d)
