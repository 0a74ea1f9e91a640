"""Compiled Dormand-Prince 8(5,3) integrator with slack/taut event location.

This is scipy's ``solve_ivp(method="DOP853")`` algorithm, step for step: the same Butcher tableau
(the project's own copy in :mod:`tethercontrol.integrate.dop853`), the same error norm, step-size
controller (safety 0.9, factors 0.2..10, exponent -1/8) and initial-step heuristic (Hairer,
Norsett & Wanner, Sec. II.4), and the same 7th-order dense output. It is rewritten here only so
that the whole loop runs compiled (numba) around the model's right-hand side; the tests compare
it with ``solve_ivp`` on the same problem. Beside it, :func:`short_step` is one step of scipy's
``RK23`` (Bogacki-Shampine), for the filter's pieces far shorter than a DOP853 step
(:mod:`tethercontrol.integrate.sampleflow`), tested against ``scipy.integrate.RK23``.

Events: after every accepted step, the slack functions of all tethers are compared with their
values at the start of the step. On a sign change the earliest root is bracketed and bisected on
the dense-output polynomial, the state there becomes the new initial state and integration restarts
from it. The kink of the unilateral tension law is thus never inside a step, and every transition
is recorded (``theta``, tether, direction). Sign changes are looked for at step ends only: a tether
that went slack and taut again within one step would be missed. The step size follows the elastic
oscillation (tens of steps per period), so a slack interval shorter than a step would need a
bounce much faster than the tether's own vibration; none is seen in the paper's cases, where the
compiled events agree one for one with those solve_ivp finds.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..model.beads import bead_derivative, event_function, event_functions, has_beads, max_strain
from ..model.dynamics import slack_functions, state_derivative, tether_strain
from ..model.variational import state_derivative_var
from . import dop853 as _dop

__all__ = ["Integration", "short_step", "short_dense", "integrate"]

_NS = _dop.N_STAGES  # 12
_A = np.ascontiguousarray(_dop.A)  # (16, 16), rows 13..15 are the dense-output stages
_B = np.ascontiguousarray(_dop.B)
_C = np.ascontiguousarray(_dop.C)
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)
_D = np.ascontiguousarray(_dop.D)  # (4, 16)

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_EXPONENT = -1.0 / 8.0

#: what :func:`integrate` carries besides the state (its ``var``): nothing or the variational
#: equations; :func:`tethercontrol.integrate.sampleflow.flow_pieces` also takes Magnus steps, with the
#: variational equations where a tether changes branch
VAR_NONE, VAR_EQUATIONS, VAR_MAGNUS = 0, 1, 2

#: status codes returned by :func:`integrate`
STATUS_OK = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_TOO_SMALL = 2
STATUS_NOT_FINITE = 3
STATUS_BROKEN = 4

STATUS_MESSAGES = {
    STATUS_OK: "the integration reached the end of the interval",
    STATUS_MAX_STEPS: "the maximum number of steps was reached",
    STATUS_STEP_TOO_SMALL: "the required step size fell below round-off (the state may have become "
    "singular, e.g. the subsatellite reached an attachment point)",
    STATUS_NOT_FINITE: "the right-hand side was not finite at the initial state",
    STATUS_BROKEN: "a tether reached its breaking strain",
}


#: What :func:`integrate` returns. ``t``/``y`` are where the integration stopped, ``h_abs`` the
#: next step size to try, ``y_eval[:n_eval]`` the filled outputs; events are listed by orbit angle,
#: tether (from 0) and direction (+1 slack -> taut, -1 taut -> slack).
Integration = namedtuple("Integration", ["status", "t", "y", "h_abs", "y_eval", "n_eval", "ev_theta",
                                         "ev_tether", "ev_direction", "nfev", "nsteps"])


@njit(cache=True, error_model="numpy")
def _rhs(var, t, y, out, P, delta, eta, tt, act):
    """The model's right-hand side, with its variational equations if ``var``. (``var`` is the
    model: False or 0 the massless one, True or 1 with its variational equations, 2 the beaded
    one; an integer chosen once per call, where a test of the tether table in here costs the
    massless model a tenth of its time, measured.)"""
    if var == 1:
        state_derivative_var(t, y, out, P, delta, eta, tt, act)
    elif var == 2:
        bead_derivative(t, y, out, P, delta, eta, tt, act)
    else:
        state_derivative(t, y, out, P, delta, eta, tt, act)


@njit(cache=True, error_model="numpy")
def _slack(beaded, t, y, g, P, eta, tt, act):
    """The event functions into ``g``: per segment for the beaded model, per tether otherwise
    (chosen by the caller once per call: a test of the tether table at every step costs the
    massless model 5 % of its time, measured)."""
    if beaded:
        event_functions(t, y, g, P, eta, tt, act)
    else:
        slack_functions(t, y, g, P, eta, tt, act)


@njit(cache=True, error_model="numpy")
def _rms(v, scale):
    s = 0.0
    for i in range(v.size):
        q = v[i] / scale[i]
        s += q * q
    return math.sqrt(s / v.size)


@njit(cache=True, error_model="numpy")
def _initial_step(t0, y0, f0, t_bound, rtol, atol, P, delta, eta, tt, act, var):
    n = y0.size
    scale = atol + np.abs(y0) * rtol
    d0 = _rms(y0, scale)
    d1 = _rms(f0, scale)
    interval = abs(t_bound - t0)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = y0 + h0 * f0
    f1 = np.empty(n)
    _rhs(var, t0 + h0, y1, f1, P, delta, eta, tt, act)
    d2 = _rms(f1 - f0, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, interval)


@njit(cache=True, error_model="numpy")
def _combine(y, h, K, coeffs, s, out):
    """``out = y + h * sum_{r < s} coeffs[r] K[r]``, skipping the tableau's zeros."""
    n = y.size
    for i in range(n):
        out[i] = y[i]
    for r in range(s):
        c = h * coeffs[r]
        if c != 0.0:
            for i in range(n):
                out[i] += c * K[r, i]


@njit(cache=True, error_model="numpy")
def _rk_step(t, y, f, h, K, ynew, ytmp, P, delta, eta, tt, act):
    """One DOP853 step of the model (the hot path: the right-hand side called directly, so that
    it is inlined into the stages)."""
    n = y.size
    for i in range(n):
        K[0, i] = f[i]
    for s in range(1, _NS):
        _combine(y, h, K, _A[s], s, ytmp)
        state_derivative(t + _C[s] * h, ytmp, K[s], P, delta, eta, tt, act)
    _combine(y, h, K, _B, _NS, ynew)
    state_derivative(t + h, ynew, K[_NS], P, delta, eta, tt, act)


@njit(cache=True, error_model="numpy")
def _rk_step_var(t, y, f, h, K, ynew, ytmp, P, delta, eta, tt, act):
    """:func:`_rk_step` with the variational equations (a copy: a run-time choice of right-hand
    side inside the stages costs the plain model about twice its time, measured)."""
    n = y.size
    for i in range(n):
        K[0, i] = f[i]
    for s in range(1, _NS):
        _combine(y, h, K, _A[s], s, ytmp)
        state_derivative_var(t + _C[s] * h, ytmp, K[s], P, delta, eta, tt, act)
    _combine(y, h, K, _B, _NS, ynew)
    state_derivative_var(t + h, ynew, K[_NS], P, delta, eta, tt, act)


@njit(cache=True, error_model="numpy")
def _rk_step_beads(t, y, f, h, K, ynew, ytmp, P, delta, eta, tt, act):
    """:func:`_rk_step` of the beaded model (:mod:`tethercontrol.model.beads`)."""
    n = y.size
    for i in range(n):
        K[0, i] = f[i]
    for s in range(1, _NS):
        _combine(y, h, K, _A[s], s, ytmp)
        bead_derivative(t + _C[s] * h, ytmp, K[s], P, delta, eta, tt, act)
    _combine(y, h, K, _B, _NS, ynew)
    bead_derivative(t + h, ynew, K[_NS], P, delta, eta, tt, act)


@njit(cache=True, error_model="numpy")
def _error_norm(K, h, y, ynew, rtol, atol):
    n = y.size
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        a5 = 0.0
        a3 = 0.0
        for r in range(_NS + 1):
            a5 += K[r, i] * _E5[r]
            a3 += K[r, i] * _E3[r]
        a5 /= sc
        a3 /= sc
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)


#: Bogacki & Shampine's 3(2) pair (Appl. Math. Lett. 2(4), 1989, 321-325), as scipy's ``RK23``
#: has it: the stages' nodes, the 3rd-order solution's weights, its error estimate's (with the
#: stage at the new point, first same as last) and the cubic dense output's coefficients
_BS_C = np.array([0.0, 0.5, 0.75])
_BS_B = np.array([2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0])
_BS_E = np.array([5.0 / 72.0, -1.0 / 12.0, -1.0 / 9.0, 1.0 / 8.0])
_BS_P = np.array([[1.0, -4.0 / 3.0, 5.0 / 9.0], [0.0, 1.0, -2.0 / 3.0],
                  [0.0, 4.0 / 3.0, -8.0 / 9.0], [0.0, -1.0, 1.0]])


@njit(cache=True, error_model="numpy")
def short_step(t, y, h, K, ynew, rtol, atol, P, delta, eta, tt, act):
    """One step of Bogacki & Shampine's 3(2) pair (scipy's ``RK23`` step) of the massless model
    from ``(t, y)`` over ``h`` into ``ynew``, its stages into ``K`` (4 x n, for
    :func:`short_dense`). Returns its error norm (``RK23``'s, with ``solve_ivp``'s tolerances:
    the step meets them below 1; NaN where a stage is not finite); it calls the right-hand side
    4 times.

    For a piece of a sample far shorter than the step DOP853 takes (a reel's ramp ending a
    fraction of a percent of a sample in, :mod:`tethercontrol.integrate.sampleflow`), where DOP853 would
    spend its twelve stages on a step whose error is many decades below the tolerance."""
    n = y.size
    ytmp = np.empty(n)
    state_derivative(t, y, K[0], P, delta, eta, tt, act)
    for i in range(n):
        ytmp[i] = y[i] + h * 0.5 * K[0, i]
    state_derivative(t + _BS_C[1] * h, ytmp, K[1], P, delta, eta, tt, act)
    for i in range(n):
        ytmp[i] = y[i] + h * 0.75 * K[1, i]
    state_derivative(t + _BS_C[2] * h, ytmp, K[2], P, delta, eta, tt, act)
    for i in range(n):
        ynew[i] = y[i] + h * (_BS_B[0] * K[0, i] + _BS_B[1] * K[1, i] + _BS_B[2] * K[2, i])
    state_derivative(t + h, ynew, K[3], P, delta, eta, tt, act)
    s = 0.0
    for i in range(n):
        e = h * (_BS_E[0] * K[0, i] + _BS_E[1] * K[1, i] + _BS_E[2] * K[2, i]
                 + _BS_E[3] * K[3, i])
        q = e / (atol + rtol * max(abs(y[i]), abs(ynew[i])))
        s += q * q
    return math.sqrt(s / n)


@njit(cache=True, error_model="numpy")
def short_dense(x, y, h, K, out):
    """:func:`short_step`'s cubic dense output (``RK23``'s) at the fraction ``x`` of its step
    from ``y``, into ``out``."""
    for i in range(y.size):
        acc = 0.0
        xp = 1.0
        for k in range(3):
            xp *= x
            acc += xp * (K[0, i] * _BS_P[0, k] + K[1, i] * _BS_P[1, k] + K[2, i] * _BS_P[2, k]
                         + K[3, i] * _BS_P[3, k])
        out[i] = y[i] + h * acc


@njit(cache=True, error_model="numpy")
def _dense_coefficients(t_old, y_old, f_old, y_new, f_new, h, K, F, ytmp, P, delta, eta, tt, act,
                        var):
    n = y_old.size
    for s in range(_NS + 1, 16):
        _combine(y_old, h, K, _A[s], s, ytmp)
        _rhs(var, t_old + _C[s] * h, ytmp, K[s], P, delta, eta, tt, act)
    for i in range(n):
        dy = y_new[i] - y_old[i]
        F[0, i] = dy
        F[1, i] = h * f_old[i] - dy
        F[2, i] = 2.0 * dy - h * (f_new[i] + f_old[i])
        for q in range(4):
            acc = 0.0
            for r in range(16):
                acc += _D[q, r] * K[r, i]
            F[3 + q, i] = h * acc


@njit(cache=True, error_model="numpy")
def _dense_eval(t, t_old, h, y_old, F, out):
    x = (t - t_old) / h
    n = y_old.size
    for i in range(n):
        acc = 0.0
        for k in range(7):
            acc += F[6 - k, i]
            if k % 2 == 0:
                acc *= x
            else:
                acc *= 1.0 - x
        out[i] = acc + y_old[i]


@njit(cache=True, error_model="numpy")
def _watch_strain(beaded, t, y, peak, P, eta, tt, act):
    """Update the strain watch ``peak`` (see :func:`integrate`) at ``(t, y)``; True if a tether
    reached its breaking strain (its first such angle is kept in row 1). ``beaded``: take each
    tether's largest segment strain (chosen once per call, as in :func:`_slack`)."""
    broken = False
    for j in range(P.shape[0]):
        if act[j, 3] != 0.0 and tt[j, 1] == 0.0:  # a massless tether on a tension servo
            continue
        if beaded:  # (a servo-held beaded tether: max_strain leaves the servo's segment out)
            eps = max_strain(t, y, j, P, eta, tt, act)
        else:
            eps = tether_strain(t, y, j, P, eta, tt, act)[0]
        if eps > peak[0, j]:
            peak[0, j] = eps
        if eps >= peak[2, j]:
            if math.isnan(peak[1, j]):  # the first crossing
                peak[1, j] = t
            broken = True
    return broken


@njit(cache=True, error_model="numpy")
def integrate(y0, t0, t1, t_pause, h_abs, side, t_eval, rtol, atol, max_steps,
              P, delta, eta, tt, act, var=VAR_NONE, peak=None):
    """Integrate the model from ``t0`` towards ``t1`` with event location.

    Parameters
    ----------
    y0 : ndarray
        Initial state (see :mod:`tethercontrol.model.dynamics`).
    t0, t1 : float
        Interval of orbit angle, ``t1 > t0``; steps are clipped to end exactly at ``t1``.
    t_pause : float
        Return after the first accepted step that reaches ``t_pause`` (not clipped there), so that
        calling again from the returned ``t, y, h_abs, side`` continues exactly as one call would.
    h_abs : float
        First step to try; ``<= 0`` selects it automatically.
    side : ndarray, shape (N + B,)
        In/out: +1 where a tether (or a bead model's segment, :mod:`tethercontrol.model.beads`) is
        taut, -1 where slack; 0 entries are set from the state.
    t_eval : ndarray
        Increasing output points from ``t0`` on; those up to where the call stops are filled.
    rtol, atol : float
        Tolerances as in ``solve_ivp``.
    max_steps : int
        Budget of accepted steps.
    P, delta, eta, tt, act : ndarray
        Model parameters (:func:`tethercontrol.model.dynamics.state_derivative`).
    var : int
        The transition matrix of the position and velocity (massless model only;
        :mod:`tethercontrol.model.variational`), carried in 36 entries after the model's state in
        ``y0`` and the returned ``y``, from the matrix ``y0`` holds: :data:`VAR_NONE` (or False)
        none; :data:`VAR_EQUATIONS` (or True) the variational equations integrated with the
        state, through DOP853's stages and every located transition; the outputs ``y_eval`` hold
        the transition matrix too. (:data:`VAR_MAGNUS`, Magnus steps over a sample's pieces, is
        :func:`tethercontrol.integrate.sampleflow.flow_pieces`'s.)
    peak : ndarray, shape (3, N), or None
        In/out: the strain watch. Row 2 holds each tether's breaking strain (``inf``: none).
        At the end of every accepted step (and at every event) row 0 takes the largest strain
        so far; where a tether reaches row 2 its orbit angle goes into row 1 and the call
        returns with :data:`STATUS_BROKEN` at that step's end. Massless tethers held by a
        tension servo are skipped (their strain follows the servo, outside this integrator); on
        a beaded one the servo's first segment is.

    Returns
    -------
    Integration
        A named tuple (see :data:`Integration`).
    """
    if var == VAR_MAGNUS:
        raise ValueError("integrate: VAR_MAGNUS is tethercontrol.integrate.sampleflow.flow_pieces's")
    return _integrate(y0, t0, t1, t_pause, h_abs, side, t_eval, rtol, atol, max_steps,
                      P, delta, eta, tt, act, var == VAR_EQUATIONS, peak)


@njit(cache=True, error_model="numpy")
def _integrate(y0, t0, t1, t_pause, h_abs, side, t_eval, rtol, atol, max_steps,
               P, delta, eta, tt, act, var, peak):
    """:func:`integrate` with ``var`` True for the variational equations, False for none."""
    n = y0.size
    n_t = side.size  # event functions: one per tether, or per segment with beads
    beaded = has_beads(tt)
    model = 1 if var else (2 if beaded else 0)
    K = np.empty((16, n))
    F = np.empty((7, n))
    y = y0.copy()
    f = np.empty(n)
    ynew = np.empty(n)
    ytmp = np.empty(n)
    yev = np.empty(n)
    g_old = np.empty(n_t)
    g_new = np.empty(n_t)
    y_eval = np.empty((t_eval.size, n))
    ev_theta = []
    ev_tether = []
    ev_direction = []

    t = t0
    _rhs(model, t, y, f, P, delta, eta, tt, act)
    nfev = 1
    for i in range(n):
        if not math.isfinite(f[i]):
            return Integration(STATUS_NOT_FINITE, t, y, h_abs, y_eval, 0,
                               np.array(ev_theta, dtype=np.float64),
                               np.array(ev_tether, dtype=np.int64),
                               np.array(ev_direction, dtype=np.int64), nfev, 0)
    if h_abs <= 0.0:
        h_abs = _initial_step(t0, y, f, t1, rtol, atol, P, delta, eta, tt, act, model)
        nfev += 1
    # the side of each transition: the caller's record wins over the sign of a round-off value
    # at a restart point
    _slack(beaded, t, y, g_old, P, eta, tt, act)
    for j in range(n_t):
        if side[j] != 0.0:
            g_old[j] = side[j]

    i_eval = 0
    while i_eval < t_eval.size and t_eval[i_eval] <= t0:
        y_eval[i_eval] = y
        i_eval += 1

    status = STATUS_OK
    nsteps = 0
    while t < t1 and t < t_pause:
        if nsteps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        h = h_abs
        t_new = t
        while not accepted:
            if h_abs < min_step:
                status = STATUS_STEP_TOO_SMALL
                break
            h_try = h_abs
            t_new = t + h_abs
            if t_new > t1:
                t_new = t1
            h = t_new - t
            h_abs = h
            if var:
                _rk_step_var(t, y, f, h, K, ynew, ytmp, P, delta, eta, tt, act)
            elif beaded:
                _rk_step_beads(t, y, f, h, K, ynew, ytmp, P, delta, eta, tt, act)
            else:
                _rk_step(t, y, f, h, K, ynew, ytmp, P, delta, eta, tt, act)
            nfev += _NS
            err = _error_norm(K, h, y, ynew, rtol, atol)
            if err < 1.0:
                if err == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * err**ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                if factor >= 1.0 and h_try > h_abs:
                    # a step cut short by the end of the interval, within the tolerance: the
                    # next call (the next piece of a hold) starts from the step proposed before
                    # the cut, not from ten times the cut one (after a ramp's end 3e-7 rad into a
                    # sample, the step took 8 steps to grow back, and the 100 km closed loop 2.7
                    # times the steps it needs). (Not only where the cut step's error is far
                    # below: on a 3e-7 rad step the error estimate's round-off keeps it near 1e-8
                    # of the tolerance. A proposal too long for the next piece costs one
                    # rejected step.)
                    h_abs = h_try
                accepted = True
            else:
                # a NaN error (singular state) also lands here and shrinks the step
                if math.isfinite(err):
                    h_abs *= max(MIN_FACTOR, SAFETY * err**ERROR_EXPONENT)
                else:
                    h_abs *= MIN_FACTOR
                rejected = True
        if status != STATUS_OK:
            break
        nsteps += 1

        _slack(beaded, t_new, ynew, g_new, P, eta, tt, act)
        have_dense = False
        j_event = -1
        t_event = t_new
        for j in range(n_t):
            if (g_old[j] > 0.0) != (g_new[j] > 0.0):
                if not have_dense:
                    _dense_coefficients(t, y, f, ynew, K[_NS], h, K, F, ytmp,
                                        P, delta, eta, tt, act, model)
                    nfev += 3
                    have_dense = True
                # bisection on the interpolant; keep the end on the new side of the transition
                a = t
                b = t_new
                new_side = g_new[j] > 0.0
                for _ in range(200):
                    m = 0.5 * (a + b)
                    if m <= a or m >= b:
                        break
                    _dense_eval(m, t, h, y, F, ytmp)
                    if (event_function(m, ytmp, j, P, eta, tt, act) > 0.0) == new_side:
                        b = m
                    else:
                        a = m
                if b < t_event:
                    t_event = b
                    j_event = j

        t_stop = t_new if j_event < 0 else t_event
        while i_eval < t_eval.size and t_eval[i_eval] <= t_stop:
            te = t_eval[i_eval]
            if te == t_new:
                y_eval[i_eval] = ynew
            else:
                if not have_dense:
                    _dense_coefficients(t, y, f, ynew, K[_NS], h, K, F, ytmp,
                                        P, delta, eta, tt, act, model)
                    nfev += 3
                    have_dense = True
                _dense_eval(te, t, h, y, F, y_eval[i_eval])
            i_eval += 1

        if j_event >= 0:
            _dense_eval(t_event, t, h, y, F, yev)
            ev_theta.append(t_event)
            ev_tether.append(j_event)
            ev_direction.append(1 if g_new[j_event] > 0.0 else -1)
            t = t_event
            y[:] = yev
            _rhs(model, t, y, f, P, delta, eta, tt, act)
            nfev += 1
            _slack(beaded, t, y, g_old, P, eta, tt, act)
            # the bisection kept the new side; make it exact against round-off in the restart
            g_old[j_event] = 1.0 if g_new[j_event] > 0.0 else -1.0
        else:
            t = t_new
            y[:] = ynew
            f[:] = K[_NS]
            g_old[:] = g_new
        if peak is not None and _watch_strain(beaded, t, y, peak, P, eta, tt, act):
            status = STATUS_BROKEN
            break

    for j in range(n_t):
        side[j] = 1.0 if g_old[j] > 0.0 else -1.0
    return Integration(status, t, y, h_abs, y_eval, i_eval, np.array(ev_theta, dtype=np.float64),
                       np.array(ev_tether, dtype=np.int64), np.array(ev_direction, dtype=np.int64),
                       nfev, nsteps)
