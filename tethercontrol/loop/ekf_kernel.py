"""The compiled sampled-data loop with the EKF in it (numba): no Python per sample.

For the shipped EKF (spherical state, censored update, no bias states) feeding a linear controller
on reel-rate actuators, this runs at every sensor sample ``theta_k = k T`` what
:func:`tethercontrol.loop.sampled.run_sampled` does with filterpy's EKF in Python:

1. the readings: each tether's true tension plus the sensors' bias and noise (drawn beforehand
   from the sensors' generator, in the order the Python loop draws them), quantized;
2. the censored update (:func:`tethercontrol.estimation.core.censored_update`) and the sample's trace
   (NIS, NEES, pitch error and 1-sigma);
3. at every controller sample, the law on the estimate (:func:`tethercontrol.loop.linear_kernel.signal_vector`
   on the estimated state, the known reel lengths and the readings) and the reel hold
   (:func:`tethercontrol.loop.linear_kernel.reel_ramp`);
4. the plant, integrated over each piece of the hold, and then the filter's mean with its
   transition matrix through the same pieces (on the massless model: Magnus steps over a
   sample without a slack/taut transition of the mean, the variational equations through one;
   :func:`tethercontrol.integrate.sampleflow.flow_pieces`);
5. the prior (:func:`tethercontrol.estimation.core.predict`).

As in :mod:`tethercontrol.loop.linear_kernel`, the loop state lives in small arrays updated in place and a
call returns after ``t_pause`` (at a controller sample), for progress and interruption. The tests
compare it with the Python loop around filterpy's EKF, sample for sample.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..estimation.core import censored_update, predict, wrap
from ..integrate.integrator import STATUS_MAX_STEPS, STATUS_OK, VAR_MAGNUS
from ..integrate.sampleflow import flow_pieces
from ..integrate.smallmat import solve
from ..model import beads
from ..model.transforms import cartesian_state, spherical_state
from .linear_kernel import (
    I_EVAL,
    KIND_REEL,
    NSTEPS,
    STATUS,
    STATUS_BAD_COMMAND,
    K,
    T,
    command,
    event_lists,
    integrate_piece,
    reel_ramp,
    set_reel,
    signal_vector,
)

__all__ = ["run_ekf_loop"]

#: entries of the loop's scalar state after :mod:`tethercontrol.loop.linear_kernel`'s: the filter's next
#: step size, the readings rejected by the gate so far, and the filter's right-hand-side calls
H_EST, GATED, NFEV_EST = 7, 8, 9
N_STATE = 10
#: ``st[STATUS]`` beside loopcore's: the filter's mean could not be integrated
STATUS_ESTIMATE_FAILED = -2
#: columns of the per-sample trace
TRACE = ("theta", "nis", "nees", "nees_pitch", "alpha_err", "alpha_dtheta_err", "alpha_std",
         "alpha_dtheta_std", "used", "inflation")


@njit(cache=True, error_model="numpy")
def _readings(t, y, noise_k, sens, P, delta, eta, tt, act, z):
    """The tension readings at ``t``: truth + bias + noise, quantized (``sens``: bias, sigma,
    quantization step)."""
    for j in range(P.shape[0]):
        lam = beads.attachment_tension(t, y, j, P, delta, eta, tt, act)[0]
        v = lam + sens[0] + sens[1] * noise_k[j]
        if sens[2] > 0.0:
            v = sens[2] * np.rint(v / sens[2])
        z[j] = v


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _estimate_sample(pts, cuts, acts, st, i0, n_ev, t_eval, est_out, sig_out, meas_out, z, Pf,
                     rtol, atol, max_steps, P, delta, eta, est_tt):
    """The filter's mean and transition matrix over the sample's pieces (``cuts``, ``acts``: the
    plant's, whose output rows start at ``i0``), with the estimate logged at its ``n_ev`` output
    points. Returns False if the mean could not be integrated."""
    res = flow_pieces(pts, cuts, acts, t_eval[i0:i0 + n_ev], st[H_EST], np.zeros(P.shape[0]),
                      rtol, atol, max_steps, P, delta, eta, est_tt, VAR_MAGNUS)
    # (the sides start afresh each sample: the update may have moved the mean across a boundary)
    if res.status != STATUS_OK:
        return False
    pts[:] = res.y
    st[H_EST] = res.h_abs
    st[NFEV_EST] += res.nfev
    sig = (math.sqrt(max(Pf[0, 0], 0.0)), math.sqrt(max(Pf[3, 3], 0.0)),
           math.sqrt(max(Pf[1, 1], 0.0)), math.sqrt(max(Pf[4, 4], 0.0)))
    for q in range(n_ev):
        est_out[i0 + q] = res.y_eval[q, :6]
        for c in range(4):
            sig_out[i0 + q, c] = sig[c]
        meas_out[i0 + q] = z
    return True


@njit(cache=True, error_model="numpy")
def run_ekf_loop(y, st, side, xc, rate, travel, cmd, xf, Pf, t_end, t_pause, base, ratio,
                 t_eval, Y_out, lam_out, strain_out, cmd_out, del_out, est_out, sig_out, meas_out,
                 noise, sens, r, gate1, q_psd, memory, fading, mask, trace, rtol, atol, max_steps,
                 P, delta, eta, tt, est_tt, act, A, B, C, D, M, s_eq, u_eq, split, limit, a_max,
                 peak):
    """Run the loop from ``st[T]`` until ``t_pause`` (a controller sample at or after it) or
    ``t_end``; ``base``: the sensor period, ``ratio`` sensor samples per controller sample.
    Updates the state arrays (``y, st, side, xc, rate, travel, cmd``, the filter's ``xf, Pf`` and
    its averaged innovations ``memory``; ``fading``, ``mask``: :func:`tethercontrol.estimation.core.fade`),
    the outputs and ``trace`` (a row per sensor sample) in place; returns the plant's located
    events ``(theta, tether, direction)`` of this call."""
    n = P.shape[0]
    ev_t, ev_j, ev_d = event_lists()
    s = np.empty(6 + 2 * n)
    u = np.empty(n)
    z = np.empty(n)
    view = np.empty(6 + n)
    pts = np.empty(6 + n + 36)
    cuts, acts = np.empty(n + 2), np.empty((n + 1, act.shape[0], act.shape[1]))
    cs, u_a, slope = np.zeros(1), np.zeros((1, n)), np.zeros((1, n))
    while st[T] < t_end and st[T] < t_pause:
        t_hold = min((int(st[K]) + ratio) * base, t_end)  # (the sensor grid's own time)
        for sub in range(ratio):
            t, k = st[T], int(st[K])
            if t >= t_end:
                break
            t_next = min((k + 1) * base, t_end)
            _readings(t, y, noise[k], sens, P, delta, eta, tt, act, z)
            nis, n_rej, lam = censored_update(xf, Pf, z, r, gate1, True, t, y[6:6 + n].copy(), P,
                                              delta, eta, est_tt, act, memory, fading, mask)
            st[GATED] += n_rej
            _record(trace[k], t, nis, n_rej < n, lam, xf, Pf, y)
            if sub == 0:
                view[:6] = cartesian_state(xf[:6])
                view[6:] = y[6:6 + n]
                signal_vector(t, view, z, False, P, delta, s)
                if not command(s, xc, A, B, C, D, M, s_eq, u_eq, split, u, cmd):
                    st[STATUS] = STATUS_BAD_COMMAND
                    return np.array(ev_t), np.array(ev_j), np.array(ev_d)
                for j in range(n):
                    u[j] = min(max(u[j], -limit), limit)
                cs, u_a, slope, end = reel_ramp(t, t_hold, rate, u, a_max)
                rate[:] = end
            pts[:6] = cartesian_state(xf[:6])
            pts[6:6 + n] = y[6:6 + n]
            pts[6 + n:] = np.eye(6).ravel()
            y_start6 = pts[:6].copy()
            n_pc, i_s = 0, int(st[I_EVAL])
            for q in range(cs.size - 1):
                a, b = max(cs[q], t), min(cs[q + 1], t_next)
                if not b > a:
                    continue
                set_reel(act, q, a, b, cs, u_a, slope, travel)
                cuts[n_pc] = a
                cuts[n_pc + 1] = b
                acts[n_pc] = act
                n_pc += 1
                integrate_piece(y, a, b, st, side, t_eval, Y_out, lam_out, strain_out, cmd_out,
                                del_out, cmd, KIND_REEL, rtol, atol, max_steps, P, delta, eta, tt,
                                act, ev_t, ev_j, ev_d, peak)
                if st[STATUS] != STATUS_OK:
                    return np.array(ev_t), np.array(ev_j), np.array(ev_d)
            if not _estimate_sample(pts, cuts[:n_pc + 1], acts[:n_pc], st, i_s,
                                    int(st[I_EVAL]) - i_s, t_eval, est_out, sig_out, meas_out, z,
                                    Pf, rtol, atol, max_steps, P, delta, eta, est_tt):
                st[STATUS] = STATUS_ESTIMATE_FAILED
                st[T] = t
                return np.array(ev_t), np.array(ev_j), np.array(ev_d)
            phi = np.ascontiguousarray(pts[6 + n:]).reshape(6, 6)
            predict(xf, Pf, y_start6, pts[:6].copy(), phi, t_next - t, q_psd)
            st[T] = t_next
            st[K] = k + 1
        if st[NSTEPS] >= max_steps and st[T] < t_end:  # (a run that ends on the budget is done)
            st[STATUS] = STATUS_MAX_STEPS
            break
    return np.array(ev_t), np.array(ev_j), np.array(ev_d)
