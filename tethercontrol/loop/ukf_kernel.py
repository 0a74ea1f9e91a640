"""The compiled sampled-data loop with the unscented filter in it (numba): no Python per sample.

For the shipped UKF (spherical state, censored update, no bias states) feeding a linear
controller on reel-rate actuators, this runs at every sensor sample what
:func:`tethercontrol.loop.python_loop.run_sampled` does with
:class:`~tethercontrol.estimation.ukf.UnscentedEstimator` around filterpy's filter, in the
order of :mod:`tethercontrol.loop.ekf_kernel` (whose readings, trace, law and plant it shares):

1. the readings, the sensor watch
   (:func:`tethercontrol.loop.ekf_kernel.watch_readings`), and the censored update on sigma
   points drawn afresh for each reading
   (:func:`tethercontrol.estimation.sigma.censored_sigma_update`), and the sample's trace;
2. at every controller sample, the law on the estimate and the reel hold;
3. the plant through the hold's pieces, then each of the ``2 n + 1`` sigma points of the
   posterior through the same pieces on the filter's model, each on its own slack/taut branch
   (:func:`tethercontrol.integrate.sampleflow.flow_pieces`, no variational part); the first
   point is the mean, whose path is the logged estimate;
4. the prior: the points' unscented moments plus the process noise at the mean's end.

The tests compare it with the Python loop, sample for sample.
"""

from __future__ import annotations

import numpy as np

from ..compiled import kernel
from ..estimation.core import accel_noise, wrap
from ..estimation.sigma import censored_sigma_update, sigma_points, unscented_moments
from ..integrate.integrator import (
    STATUS_MAX_STEPS,
    STATUS_OK,
    Settings,
    cut_pending,
    event_lists,
    workspace,
)
from ..integrate.sampleflow import VAR_NONE, flow_pieces
from ..integrate.smallmat import matmul
from ..model.transforms import cartesian_state, spherical_jacobian, spherical_state
from .actuators import ramp_buffers
from .ekf_kernel import (
    H_EST,
    NFEV_EST,
    STATUS_ESTIMATE_FAILED,
    STATUS_NOT_POSITIVE,
    _plant_sample,
    _readings,
    _record,
    law_hold,
    watch_readings,
)
from .linear_kernel import I_EVAL, NSTEPS, STATUS, K, T

__all__ = ["run_ukf_loop"]



@kernel
def _update(state, fstate, k, sensors, filt, sig, model, est_model, act, z, zf, zl, pts):
    """The readings at sensor sample ``k`` (into ``z``), the watch (the filter's readings into
    ``zf``, the law's into ``zl``) and the censored update; False if the covariance was no
    longer positive definite."""
    st, y = state.st, state.y
    n = model.size
    t = st[T]
    _readings(t, y, sensors.noise[k], sensors, model, act, z)
    l0 = y[6:6 + n].copy()
    # (np.bool_: a literal False would compile a second version of the watch)
    watch_readings(fstate, k, z, t, l0, np.bool_(False), est_model, act, filt, zf, zl)
    nis, ok = censored_sigma_update(fstate.x, fstate.P, zf, t, l0, est_model, act, filt.r,
                                    filt.mask, sig, pts)
    used = np.bool_(False)  # (likewise of _record: a literal False reaches it through the loop)
    for j in range(n):
        used = used or not np.isnan(zf[j])
    _record(fstate.trace[k], t, nis, used, 1.0, fstate.x, fstate.P, y)
    return ok


@kernel
def _log_estimate(fstate, i0, y_eval, z):
    """The estimate at the sample's output points (the mean's path) with the update's 1-sigma
    (as it is held over the sample) and the readings."""
    Pf = fstate.P
    sig = (np.sqrt(max(Pf[0, 0], 0.0)), np.sqrt(max(Pf[3, 3], 0.0)),
           np.sqrt(max(Pf[1, 1], 0.0)), np.sqrt(max(Pf[4, 4], 0.0)))
    for q in range(y_eval.shape[0]):
        fstate.est[i0 + q] = y_eval[q, :6]
        for c in range(4):
            fstate.sig[i0 + q, c] = sig[c]
        fstate.meas[i0 + q] = z


@kernel
def _propagate(pts, cuts, acts, st, i0, n_ev, out, fstate, z, l0, settings, est_model, ends):
    """Each sigma point (rows of ``pts``, spherical) through the sample's pieces; their end
    states (spherical, alpha continuous with the mean's) into ``ends``. Returns the mean's
    Cartesian end state, or an empty array if a point could not be integrated."""
    n = l0.size
    y0 = np.empty(6 + n)
    y0[6:] = l0
    x0 = fstate.x[0]
    h_next = st[H_EST]
    y_mean_end = np.empty(0)
    for q in range(pts.shape[0]):
        y0[:6] = cartesian_state(pts[q, :6])
        t_out = out.t_eval[i0:i0 + n_ev] if q == 0 else out.t_eval[i0:i0]
        res = flow_pieces(y0, cuts, acts, t_out, st[H_EST], np.zeros(est_model.size),
                          settings, est_model, VAR_NONE)
        if res.status != STATUS_OK:
            return np.empty(0)
        st[NFEV_EST] += res.nfev
        e = spherical_state(res.y[:6])
        e[0] = x0 + wrap(e[0] - x0)
        ends[q] = e
        if q == 0:
            h_next = res.h_abs
            y_mean_end = res.y[:6].copy()
            _log_estimate(fstate, i0, res.y_eval[:res.n_eval], z)
    st[H_EST] = h_next
    return y_mean_end


@kernel
def _predict(fstate, ends, y_mean_end, T_s, q_psd, sig):
    """The prior from the propagated points: their unscented moments plus the process noise
    (white Cartesian acceleration mapped at the mean's end, as the EKF's)."""
    S = spherical_jacobian(y_mean_end)
    W, Q = np.empty((6, 6)), np.empty((6, 6))
    matmul(S, accel_noise(T_s, q_psd), W)
    matmul(W, S.T, Q)
    unscented_moments(ends, sig.Wm, sig.Wc, Q, fstate.x, fstate.P)


@kernel
def run_ukf_loop(state, fstate, t_pause, out, sensors, filt, sig, loop, settings, model,
                 est_model, act, law, peak):
    """Run the loop from ``state.st[T]`` until ``t_pause`` (a controller sample at or after it)
    or ``loop.t_end``, as :func:`tethercontrol.loop.ekf_kernel.run_ekf_loop` does, with the
    unscented filter (``sig``: its :data:`~tethercontrol.estimation.sigma.SigmaSettings`).
    Returns the plant's located events ``(theta, tether, direction)`` of this call."""
    n = model.size
    nx = fstate.x.size
    st = state.st
    events = event_lists()
    work, ramp = workspace(state.y.size, state.side.size), ramp_buffers(n)
    u, z, zf, zl = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    pts, ends = np.empty((2 * nx + 1, nx)), np.empty((2 * nx + 1, nx))
    # (the reel hold's pieces, and a split where a tether breaks)
    cuts, acts = np.empty(2 * n + 2), np.empty((2 * n + 1, act.shape[0], act.shape[1]))
    hold = (np.zeros(1), np.zeros((1, n)), np.zeros((1, n)))
    est_settings = Settings(settings.rtol, settings.atol, settings.max_steps)
    while st[T] < loop.t_end and st[T] < t_pause:
        t_hold = min((int(st[K]) + loop.ratio) * loop.base, loop.t_end)  # (the sensor grid's)
        for sub in range(loop.ratio):
            t, k = st[T], int(st[K])
            if t >= loop.t_end:
                break
            t_next = min((k + 1) * loop.base, loop.t_end)
            if not _update(state, fstate, k, sensors, filt, sig, model, est_model, act, z, zf, zl,
                           pts):
                st[STATUS] = STATUS_NOT_POSITIVE
                break
            if sub == 0:
                ok, hold = law_hold(state, fstate, t, t_hold, zl, loop, model, act, law, u,
                                    ramp)
                if not ok:
                    break
            l0 = state.y[6:6 + n].copy()
            i_s = int(st[I_EVAL])
            n_pc = _plant_sample(state, t, t_next, hold, out, loop, settings, model, act, cuts,
                                 acts, work, events, peak)
            if n_pc < 0:
                break
            if not sigma_points(fstate.x, fstate.P, sig.lam, pts):
                st[STATUS] = STATUS_NOT_POSITIVE
                break
            y_end = _propagate(pts, cuts[:n_pc + 1], acts[:n_pc], st, i_s, int(st[I_EVAL]) - i_s,
                               out, fstate, z, l0, est_settings, est_model, ends)
            if y_end.size == 0:
                st[STATUS] = STATUS_ESTIMATE_FAILED
                st[T] = t
                break
            _predict(fstate, ends, y_end, t_next - t, filt.q_psd, sig)
            # (filterpy's predict draws the points of the new prior at once: a prior that is not
            # positive definite stops the run here, not at the next update)
            if not sigma_points(fstate.x, fstate.P, sig.lam, pts):
                st[STATUS] = STATUS_NOT_POSITIVE
                break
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
