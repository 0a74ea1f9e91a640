"""The compiled sampled-data loop with the EKF in it (numba): no Python per sample.

For the shipped EKF (spherical state, no bias states) feeding a law that runs compiled (a
linear one or the scheduled reel law: :mod:`tethercontrol.loop.law_kernel`), on reel-rate
actuators or on tension servos, this runs at every sensor sample ``theta_k = k T`` what
:func:`tethercontrol.loop.python_loop.run_sampled` does with filterpy's EKF in Python:

1. the readings: each tether's true tension plus the sensors' bias and noise (drawn beforehand
   from the sensors' generator, in the order the Python loop draws them), quantized, through
   the sensors' faults (:func:`tethercontrol.estimation.isolation.tension_readings`); with
   tension servos, then each reel encoder's length plus its noise;
2. the sensor watch (:func:`tethercontrol.estimation.isolation.screen`), which leaves a faulty
   sensor out, the update and the sample's trace (NIS, NEES, pitch error and 1-sigma): on reels the
   censored update (:func:`tethercontrol.estimation.core.censored_update`), on tension servos
   the linearized one with the gate on the encoders
   (:func:`tethercontrol.estimation.encoders.linearized_update`);
3. at every controller sample, the law on the estimate
   (:func:`tethercontrol.loop.linear_kernel.signal_vector` on the estimated state, the known reel
   lengths, or a servo's reel length at the estimate, and the readings) and the actuator's hold
   (:func:`tethercontrol.loop.actuators.ramp_into`, or the servos' targets and lag);
4. the plant, integrated over each piece of the hold, and then the filter's mean with its
   transition matrix through the same pieces (Magnus steps over a sample without a slack/taut
   transition of the mean, the variational equations through one;
   :func:`tethercontrol.integrate.sampleflow.flow_pieces`);
5. the prior (:func:`tethercontrol.estimation.core.predict`).

As in :mod:`tethercontrol.loop.linear_kernel`, the loop state lives in small arrays updated in
place and a call returns after ``t_pause`` (at a controller sample), for progress and
interruption. The tests compare it with the Python loop around filterpy's EKF, sample for
sample.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..compiled import kernel
from ..estimation.core import censored_update, predict, sensor_missing, wrap
from ..estimation.encoders import linearized_update
from ..estimation.isolation import W_FLAG, censored_predictive, screen, servo_predictive, tension_readings
from ..estimation.sigma import cholesky_upper
from ..integrate.integrator import (
    ON_BREAK_PENDING,
    STATUS_MAX_STEPS,
    STATUS_OK,
    Settings,
    cut_pending,
    event_lists,
    workspace,
)
from ..integrate.sampleflow import VAR_MAGNUS, flow_pieces
from ..integrate.smallmat import solve
from ..model.plant import attachment_tension
from ..model.records import CUT_MODE
from ..model.transforms import cartesian_state, spherical_state
from .actuators import ramp_buffers, ramp_into, set_reel
from .law_kernel import command, logged_mode
from .linear_kernel import (
    I_EVAL,
    NSTEPS,
    STATUS,
    K,
    T,
    integrate_piece,
    law_failed,
    servo_targets,
    signal_vector,
)
from .records import KIND_REEL, KIND_TENSION

__all__ = ["STATUS_NOT_POSITIVE", "FilterState", "law_hold", "run_ekf_loop"]

#: entries of the loop's scalar state after :mod:`tethercontrol.loop.linear_kernel`'s: the
#: filter's next step size, the readings rejected by the gate so far, and the filter's
#: right-hand-side calls
H_EST, GATED, NFEV_EST = 8, 9, 10
N_STATE = 11
#: ``st[STATUS]`` beside the linear loop's: the filter's mean could not be integrated
STATUS_ESTIMATE_FAILED = -2
#: ``st[STATUS]``: the filter's covariance was no longer positive definite after an update (the
#: filter has diverged), the EKF's and the UKF's loops alike
STATUS_NOT_POSITIVE = -3
#: columns of the per-sample trace
TRACE = ("theta", "nis", "nees", "nees_pitch", "alpha_err", "alpha_dtheta_err", "alpha_std",
         "alpha_dtheta_std", "used", "inflation")

#: The filter's state, updated in place: its mean ``x`` and covariance ``P`` (spherical), the
#: fading's averaged innovations ``memory``, the per-sample ``trace`` (columns :data:`TRACE`),
#: the sensor watch ``watch`` (:class:`tethercontrol.estimation.isolation.Isolation`'s) and the
#: sensors left out at each sample ``flags`` (samples x N, 0 or 1), and what it writes at the
#: output points: the estimate ``est`` (Cartesian, 6), its 1-sigma ``sig`` (alpha, alpha',
#: gamma, gamma') and the readings ``meas``.
FilterState = namedtuple("FilterState", ["x", "P", "memory", "trace", "watch", "flags", "est",
                                         "sig", "meas"])


@kernel
def _readings(t, y, noise_k, sensors, model, act, z):
    """The tension readings at ``t``: truth + bias + noise, quantized, through the sensors'
    faults; where ``z`` has room for them (2N), then the reel encoders of servo-held tethers:
    the reel length that carries the true tension, ``|r - p_j| / (1 + lambda_j / delta_j)``,
    plus noise."""
    n = model.size
    lam = np.empty(n)
    for j in range(n):
        lam[j] = attachment_tension(t, y, j, model, act)[0]
    tension_readings(t, lam, noise_k, sensors.bias, sensors.sigma, sensors.quant, sensors.faults,
                     sensors.held, z)
    if z.size > n:
        for j in range(n):
            p = model[j]["P"]
            dx, dy, dz = y[0] - p[0], y[1] - p[1], y[2] - p[2]
            reel = math.sqrt(dx * dx + dy * dy + dz * dz) / (1.0 + lam[j] / model[j]["delta"])
            z[n + j] = reel + sensors.enc_sigma * noise_k[n + j]


@kernel
def _record(row, t, nis, used, lam, xf, Pf, y):
    """One sample's trace (columns :data:`TRACE`) after the update, against the truth ``y``."""
    e = xf[:6] - spherical_state(y[:6])
    e[0] = wrap(e[0])
    c00, c03, c33 = Pf[0, 0], Pf[0, 3], Pf[3, 3]
    det = c00 * c33 - c03 * Pf[3, 0]
    row[0] = t
    row[1] = nis
    Pe = solve(Pf, e.reshape((6, 1)))
    row[2] = 0.0
    for i in range(6):
        row[2] += e[i] * Pe[i, 0]
    row[3] = (c33 * e[0] * e[0] - (c03 + Pf[3, 0]) * e[0] * e[3] + c00 * e[3] * e[3]) / det
    row[4] = e[0]
    row[5] = e[3]
    row[6] = math.sqrt(max(c00, 0.0))
    row[7] = math.sqrt(max(c33, 0.0))
    row[8] = 1.0 if used else 0.0
    row[9] = lam


@kernel
def _estimate_sample(pts, cuts, acts, st, i0, n_ev, out, fstate, z, settings, est_model):
    """The filter's mean and transition matrix over the sample's pieces (``cuts``, ``acts``: the
    plant's, whose output rows start at ``i0``), with the estimate logged at its ``n_ev`` output
    points. Returns False if the mean could not be integrated."""
    res = flow_pieces(pts, cuts, acts, out.t_eval[i0:i0 + n_ev], st[H_EST],
                      np.zeros(est_model.size), settings, est_model, VAR_MAGNUS)
    # (the sides start afresh each sample: the update may have moved the mean across a boundary)
    if res.status != STATUS_OK:
        return False
    pts[:] = res.y
    st[H_EST] = res.h_abs
    st[NFEV_EST] += res.nfev
    Pf = fstate.P
    sig = (math.sqrt(max(Pf[0, 0], 0.0)), math.sqrt(max(Pf[3, 3], 0.0)),
           math.sqrt(max(Pf[1, 1], 0.0)), math.sqrt(max(Pf[4, 4], 0.0)))
    for q in range(n_ev):
        fstate.est[i0 + q] = res.y_eval[q, :6]
        for c in range(4):
            fstate.sig[i0 + q, c] = sig[c]
        fstate.meas[i0 + q] = z[:fstate.meas.shape[1]]
    return True


@kernel
def watch_readings(fstate, k, z, t, l0, servo, est_model, act, filt, zf, zl):
    """The sensor watch at sample ``k`` on the prior (:func:`~tethercontrol.estimation.isolation.
    screen`): the filter's readings into ``zf``, the law's into ``zl``, the sensors left out
    into ``fstate.flags[k]``. The EKF's and the UKF's loops share it."""
    if servo:
        ez, vz = servo_predictive(fstate.x, fstate.P, t, l0, est_model, act, filt.r)
    else:
        ez, vz = censored_predictive(fstate.x, fstate.P, t, l0, est_model, act, filt.spherical,
                                     filt.r)
    screen(z, ez, vz, act, fstate.watch, filt.iso, zf, zl)
    for j in range(ez.size):
        fstate.flags[k, j] = 1.0 if (fstate.watch[j, W_FLAG] == 1.0 or math.isnan(z[j])) else 0.0


@kernel
def _update(state, fstate, k, sensors, filt, servo, model, est_model, act, z, zf, zl):
    """The readings at sensor sample ``k`` (into ``z``), the watch (the filter's readings into
    ``zf``, the law's into ``zl``) and the filter's update: the censored update, or on tension
    servos (``servo``) the linearized one."""
    st, y = state.st, state.y
    n = model.size
    t = st[T]
    _readings(t, y, sensors.noise[k], sensors, model, act, z)
    l0 = y[6:6 + n].copy()
    watch_readings(fstate, k, z, t, l0, servo, est_model, act, filt, zf, zl)
    wait = sensor_missing(z, act)  # (the fading waits while a sensor gives no reading)
    if servo:
        nis, n_rej, lam = linearized_update(fstate.x, fstate.P, fstate.memory, zf, t, l0,
                                            est_model, act, filt, wait)
    else:
        nis, n_rej, lam = censored_update(fstate.x, fstate.P, fstate.memory, zf, t, l0,
                                          est_model, act, filt, wait)
    st[GATED] += n_rej
    n_live = 0  # (the readings there are: of the tethers not cut, of the sensors not left out)
    for a in range(zf.size):
        if act[a % n, 3] != CUT_MODE and not math.isnan(zf[a]):
            n_live += 1
    _record(fstate.trace[k], t, nis, n_rej < n_live, lam, fstate.x, fstate.P, y)


@kernel
def _control(state, fstate, t, z, servo, model, law, u):
    """The law on the estimate at a controller sample, its command into ``u``: the signal vector
    of the estimated state with the known reel lengths (a servo's: the one that carries its
    delivered tension at the estimate) and the tension readings. Returns False where the law
    failed (:func:`tethercontrol.loop.linear_kernel.law_failed`: ``st[STATUS]`` says why)."""
    n = model.size
    view = np.empty(6 + n)
    s = np.empty(6 + 2 * n)
    view[:6] = cartesian_state(fstate.x[:6])
    for j in range(n):
        if servo:
            p = model[j]["P"]
            dx, dy, dz = view[0] - p[0], view[1] - p[1], view[2] - p[2]
            view[6 + j] = (math.sqrt(dx * dx + dy * dy + dz * dz)
                           / (1.0 + state.lam_del[j] / model[j]["delta"]))
        else:
            view[6 + j] = state.y[6 + j]
    signal_vector(t, view, z[:n], np.bool_(False), model, s)
    if law_failed(state.st, command(t, s, state.xc, law, u, state.cmd), s):
        return False
    state.mode[0] = logged_mode(law, state.xc)
    return True


@kernel
def law_hold(state, fstate, t, t_hold, z, loop, model, act, law, u, ramp):
    """The law on the estimate at a controller sample (:func:`_control`) and its hold over
    ``[t, t_hold]``: a reel ramp (:func:`tethercontrol.loop.actuators.ramp_into`, into
    ``ramp``), the reels' rates at its end into ``state.rate``, or the servos' targets and lag
    (:func:`tethercontrol.loop.linear_kernel.servo_targets`, into ``act``). Returns False and
    an empty hold where the law failed (``st[STATUS]`` says why), else True and the hold ``(cs, u_a,
    slope)`` (a servo's: one piece, no reel; a reel's: views of ``ramp``). The EKF's and the
    UKF's loops share it."""
    servo = loop.kind == KIND_TENSION
    if not _control(state, fstate, t, z, servo, model, law, u):
        return False, _one_piece(t, t_hold, model.size)
    if servo:
        servo_targets(state, t, t_hold, u, loop, act)
        return True, _one_piece(t, t_hold, model.size)
    for j in range(model.size):
        u[j] = min(max(u[j], -loop.limit), loop.limit)
    nc = ramp_into(t, t_hold, state.rate, u, loop.a_max, ramp)
    state.rate[:] = ramp.end
    return True, (ramp.cuts[:nc], ramp.u_a[:nc - 1], ramp.slope[:nc - 1])


@kernel
def _one_piece(t, t_hold, n):
    """A hold of one piece ``[t, t_hold]`` with no reel."""
    return np.array([t, t_hold]), np.zeros((1, n)), np.zeros((1, n))


@kernel
def _plant_sample(state, t, t_next, hold, out, loop, settings, model, act, cuts, acts, work,
                  events, peak):
    """The plant over the sensor sample ``[t, t_next]``, piece by piece through the part of the
    reel hold ``hold = (cs, u_a, slope)`` it covers (tension servos: one piece, the table as
    the hold set it); the pieces' ends and tables into ``cuts`` and ``acts``. Returns the
    number of pieces (-1 if the integration failed)."""
    cs, u_a, slope = hold
    servo = loop.kind == KIND_TENSION
    kind = np.int64(KIND_TENSION if servo else KIND_REEL)
    n_pc = 0
    for q in range(cs.size - 1):
        a, b = max(cs[q], t), min(cs[q + 1], t_next)
        if not b > a:
            continue
        if not servo:
            set_reel(act, q, a, b, cs, u_a, slope, state.travel)
        cuts[n_pc] = a
        cuts[n_pc + 1] = b
        acts[n_pc] = act
        n_pc += 1
        integrate_piece(state, a, b, t_next - t, out, kind, settings, model, act, work, events,
                        peak)
        if state.st[STATUS] != STATUS_OK:
            return -1
        n_pc = _split_at_breaks(a, b, cuts, acts, n_pc, act, peak)
    return n_pc


@kernel
def _split_at_breaks(a, b, cuts, acts, n_pc, act, peak):
    """A piece ``[a, b]`` in which tethers broke and were cut (the strain watch's pending
    breaks): split where each broke, so that the estimator's model loses the tether there too,
    the part after with the table as the cut left it. Returns the number of pieces."""
    last = a
    while True:  # (in the order they broke; the parts after take the table as it ends)
        first = b
        for j in range(peak.shape[1]):
            if peak[3, j] == ON_BREAK_PENDING and last < peak[1, j] < first:
                first = peak[1, j]
        if first >= b:
            return n_pc
        cuts[n_pc] = first
        cuts[n_pc + 1] = b
        acts[n_pc] = act
        n_pc += 1
        last = first


@kernel
def run_ekf_loop(state, fstate, t_pause, out, sensors, filt, loop, settings, model, est_model,
                 act, law, peak):
    """Run the loop from ``state.st[T]`` until ``t_pause`` (a controller sample at or after it)
    or ``loop.t_end``; ``loop.base`` is the sensor period, ``loop.ratio`` the sensor samples per
    controller sample. Updates ``state``, ``fstate`` and the outputs in place; returns the
    plant's located events ``(theta, tether, direction)`` of this call."""
    n = model.size
    st = state.st
    events = event_lists()
    work, ramp = workspace(state.y.size, state.side.size), ramp_buffers(n)
    servo = loop.kind == KIND_TENSION
    u, z = np.empty(n), np.empty(sensors.noise.shape[1])
    zf, zl = np.empty(z.size), np.empty(z.size)
    pts = np.empty(6 + n + 36)
    # (the reel hold's pieces, and a split where a tether breaks)
    cuts, acts = np.empty(2 * n + 2), np.empty((2 * n + 1, act.shape[0], act.shape[1]))
    hold = (np.zeros(1), np.zeros((1, n)), np.zeros((1, n)))
    est_settings = Settings(settings.rtol, settings.atol, settings.max_steps)
    chol = np.empty_like(fstate.P)  # (the covariance's check after each update: its factor)
    while st[T] < loop.t_end and st[T] < t_pause:
        t_hold = min((int(st[K]) + loop.ratio) * loop.base, loop.t_end)  # (the sensor grid's)
        for sub in range(loop.ratio):
            t, k = st[T], int(st[K])
            if t >= loop.t_end:
                break
            t_next = min((k + 1) * loop.base, loop.t_end)
            _update(state, fstate, k, sensors, filt, servo, model, est_model, act, z, zf, zl)
            if not cholesky_upper(fstate.P, chol):  # (diverged: say so)
                st[STATUS] = STATUS_NOT_POSITIVE
                break
            if sub == 0:
                ok, hold = law_hold(state, fstate, t, t_hold, zl, loop, model, act, law, u,
                                    ramp)
                if not ok:
                    break
            pts[:6] = cartesian_state(fstate.x[:6])
            pts[6:6 + n] = state.y[6:6 + n]
            pts[6 + n:] = np.eye(6).ravel()
            y_start6 = pts[:6].copy()
            i_s = int(st[I_EVAL])
            n_pc = _plant_sample(state, t, t_next, hold, out, loop, settings, model, act, cuts,
                                 acts, work, events, peak)
            if n_pc < 0:
                break
            if not _estimate_sample(pts, cuts[:n_pc + 1], acts[:n_pc], st, i_s,
                                    int(st[I_EVAL]) - i_s, out, fstate, z, est_settings,
                                    est_model):
                st[STATUS] = STATUS_ESTIMATE_FAILED
                st[T] = t
                break
            phi = np.ascontiguousarray(pts[6 + n:]).reshape(6, 6)
            predict(fstate.x, fstate.P, y_start6, pts[:6].copy(), phi, t_next - t, filt.q_psd)
            st[T] = t_next
            st[K] = k + 1
        if st[STATUS] != STATUS_OK:
            break
        if cut_pending(peak):  # (a tether broke and was cut: the runner binds the law again)
            break
        if st[NSTEPS] >= settings.max_steps and st[T] < loop.t_end:  # (at the end: done)
            st[STATUS] = STATUS_MAX_STEPS
            break
    ev_t, ev_j, ev_d = events
    return np.array(ev_t), np.array(ev_j), np.array(ev_d)
