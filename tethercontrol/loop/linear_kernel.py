"""The compiled sampled-data loop for linear controllers (numba): no Python per sample.

For a controller in the :data:`~tethercontrol.loop.controllers.LinearForm`
``e = M (s - s_eq)``, ``u = u_eq + C xc + D e``, ``xc <- A xc + B e`` this runs, at every sample
``theta_k = k T`` between two returns to Python, what :mod:`tethercontrol.loop.sampled` does with
the same parts in Python:

1. the signal vector ``s`` from the true state (:mod:`tethercontrol.problem.signals`: attitude, distance,
   rates, reel lengths and tensions; a servo-held tether's tension is what its servo delivers and
   its reel length the one that carries it);
2. the law, and optionally the tension split of ``rate-damping``
   (:func:`tethercontrol.loop.controllers.split_total`);
3. the actuator (:mod:`tethercontrol.loop.actuators`): a tension servo limited to ``[0, limit]`` with a
   first-order lag, or a reel limited to ``+-limit`` reached at the acceleration limit, the sample
   split where a ramp ends;
4. the plant, integrated over each piece with :func:`tethercontrol.integrate.integrator.integrate`, and the
   outputs (states, tensions, strains, commanded and delivered actuator values) at the output
   points inside it.

The loop state lives in small arrays that the call updates in place, so that a run is a sequence
of calls, each returning after ``t_pause``, for progress and interruption; splitting a run into
calls does not change a single step. The tests compare it with the Python loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..integrate.integrator import STATUS_MAX_STEPS, STATUS_OK, integrate
from ..model import beads, dynamics
from ..model.transforms import spherical_state

__all__ = [
    "signal_vector",
    "linear_law",
    "command",
    "reel_travel",
    "integrate_piece",
    "reel_ramp",
    "set_reel",
    "event_lists",
    "run_linear_loop",
]

KIND_TENSION = 0
KIND_REEL = 1

#: entries of the loop's scalar state ``st``
T, H, K, I_EVAL, NFEV, NSTEPS, STATUS = range(7)
N_STATE = 7
#: ``st[STATUS]`` beside the integrator's codes: the controller gave a non-finite command
STATUS_BAD_COMMAND = -1


@njit(cache=True, error_model="numpy")
def signal_vector(theta, y, lam, servo, P, delta, out):
    """The signal vector of :mod:`tethercontrol.problem.signals` at state ``y`` with tensions ``lam``,
    into ``out``. ``servo``: the tethers hang on tension servos (reel lengths from the tension)."""
    n = P.shape[0]
    q = spherical_state(y[:6])
    for i in range(6):
        out[i] = q[i]
    x, yy, z = y[0], y[1], y[2]
    for j in range(n):
        if servo:
            dx, dy, dz = x - P[j, 0], yy - P[j, 1], z - P[j, 2]
            out[6 + j] = math.sqrt(dx * dx + dy * dy + dz * dz) / (1.0 + lam[j] / delta[j])
        else:
            out[6 + j] = y[6 + j]
        out[6 + n + j] = lam[j]


@njit(cache=True, error_model="numpy")
def linear_law(s, xc, A, B, C, D, M, s_eq, u_eq, split, u):
    """One sample of the linear law: the command into ``u``, the controller state advanced."""
    n_e = M.shape[0]
    e = np.zeros(n_e)
    for i in range(n_e):
        acc = 0.0
        for k in range(s.size):
            acc += M[i, k] * (s[k] - s_eq[k])
        e[i] = acc
    nc = xc.size
    for j in range(u.size):
        acc = u_eq[j]
        for k in range(nc):
            acc += C[j, k] * xc[k]
        for k in range(n_e):
            acc += D[j, k] * e[k]
        u[j] = acc
    if nc:
        xn = np.zeros(nc)
        for i in range(nc):
            acc = 0.0
            for k in range(nc):
                acc += A[i, k] * xc[k]
            for k in range(n_e):
                acc += B[i, k] * e[k]
            xn[i] = acc
        xc[:] = xn
    if split:
        total = 0.0
        pos = 0.0
        for j in range(u.size):
            total += u[j]
            if u[j] > 0.0:
                pos += u[j]
        if total < 0.0:
            total = 0.0
        for j in range(u.size):
            if pos <= 0.0:
                u[j] = total / u.size
            else:
                u[j] = (u[j] if u[j] > 0.0 else 0.0) * total / pos


@njit(cache=True, error_model="numpy")
def command(s, xc, A, B, C, D, M, s_eq, u_eq, split, u, cmd):
    """One sample of the law (:func:`linear_law`) into ``u``, copied into ``cmd`` (the command
    as logged); False where an entry is not finite (``cmd`` then holds those up to it)."""
    linear_law(s, xc, A, B, C, D, M, s_eq, u_eq, split, u)
    for j in range(u.size):
        cmd[j] = u[j]
        if not math.isfinite(u[j]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def reel_travel(u0, slope, dt):
    """Reel travel ``|dL0|`` over a piece with rate ``u0 + slope s``, ``0 <= s <= dt``: split where
    the rate crosses zero."""
    if slope != 0.0:
        s0 = -u0 / slope
        if 0.0 < s0 < dt:
            return abs(u0 * s0 + 0.5 * slope * s0 * s0) + abs(0.5 * slope * (dt - s0) ** 2)
    return abs(u0 * dt + 0.5 * slope * dt * dt)


@njit(cache=True, error_model="numpy")
def integrate_piece(y, a, b, st, side, t_eval, Y_out, lam_out, strain_out, cmd_out, del_out, cmd,
                    kind, rtol, atol, max_steps, P, delta, eta, tt, act, ev_t, ev_j, ev_d, peak):
    """Integrate ``[a, b]`` with the actuator table as set, fill the outputs inside it."""
    i0 = int(st[I_EVAL])
    i1 = i0
    while i1 < t_eval.size and t_eval[i1] <= b:
        i1 += 1
    res = integrate(y, a, b, b, st[H], side, t_eval[i0:i1], rtol, atol,
                    int(max_steps - st[NSTEPS]), P, delta, eta, tt, act, False, peak)
    st[NFEV] += res.nfev
    st[NSTEPS] += res.nsteps
    if res.status != STATUS_OK:
        st[STATUS] = res.status
        st[T] = res.t
        return
    y[:] = res.y
    st[H] = res.h_abs
    for q in range(res.ev_theta.size):
        ev_t.append(res.ev_theta[q])
        ev_j.append(res.ev_tether[q])
        ev_d.append(res.ev_direction[q])
    n = P.shape[0]
    for q in range(res.n_eval):
        i = i0 + q
        te = t_eval[i]
        Y_out[i] = res.y_eval[q]
        for j in range(n):
            lam, eps, lj, dx, dy, dz = beads.attachment_tension(te, res.y_eval[q], j, P, delta, eta,
                                                                tt, act)
            lam_out[i, j] = lam
            strain_out[i, j] = lam / delta[j] if kind == KIND_TENSION else eps
            cmd_out[i, j] = cmd[j]
            if kind == KIND_TENSION:
                del_out[i, j] = lam
            else:
                del_out[i, j] = act[j, dynamics.U_REF] + act[j, dynamics.U_SLOPE] * (
                    te - act[j, dynamics.THETA_REF])
    st[I_EVAL] = i0 + res.n_eval


@njit(cache=True, error_model="numpy")
def reel_ramp(t, t1, rate, u, a_max):
    """A reel hold over ``[t, t1]``: each rate ramps from ``rate`` towards ``u`` at ``a_max`` and is
    then held. Returns the cuts (where a ramp ends), each piece's rates at its start and slopes
    (pieces x N), and the rates at ``t1``; :class:`tethercontrol.loop.actuators.Reel` uses it too."""
    n = rate.size
    dt = t1 - t
    reach = np.zeros(n)
    cuts = np.empty(n + 2)
    nc = 0
    cuts[nc] = t
    nc += 1
    for j in range(n):
        if math.isfinite(a_max[j]) and a_max[j] > 0.0:
            reach[j] = abs(u[j] - rate[j]) / a_max[j]
        if 0.0 < reach[j] < dt:
            cuts[nc] = t + reach[j]
            nc += 1
    cuts[nc] = t1
    nc += 1
    cs = np.unique(cuts[:nc])  # sorted; a ramp ending exactly at another cut makes no empty piece
    u_a = np.empty((cs.size - 1, n))
    slope = np.zeros((cs.size - 1, n))
    for q in range(cs.size - 1):
        mid = 0.5 * (cs[q] + cs[q + 1]) - t  # decide at the midpoint: a cut lies on a ramp's end
        for j in range(n):
            if reach[j] > mid:  # ramping throughout this piece
                s = math.copysign(a_max[j], u[j] - rate[j])
                u_a[q, j] = rate[j] + s * (cs[q] - t)
                slope[q, j] = s
            else:
                u_a[q, j] = u[j]
    end = np.empty(n)
    for j in range(n):
        end[j] = rate[j] + math.copysign(a_max[j], u[j] - rate[j]) * dt if reach[j] >= dt else u[j]
    return cs, u_a, slope, end


@njit(cache=True, error_model="numpy")
def set_reel(act, q, a, b, cs, u_a, slope, travel):
    """The reel table for the part ``[a, b]`` of piece ``q`` of a hold (:func:`reel_ramp`'s
    ``cs, u_a, slope``), as :meth:`tethercontrol.loop.actuators.Reel.apply` sets it, and its travel."""
    for j in range(act.shape[0]):
        act[j, dynamics.U_REF] = u_a[q, j] + slope[q, j] * (a - cs[q])
        act[j, dynamics.U_SLOPE] = slope[q, j]
        act[j, dynamics.THETA_REF] = a
        travel[j] += reel_travel(act[j, dynamics.U_REF], slope[q, j], b - a)


@njit(cache=True, error_model="numpy")
def _reel_hold(y, t, t1, u, st, side, rate, a_max, travel, t_eval, Y_out, lam_out, strain_out,
               cmd_out, del_out, cmd, rtol, atol, max_steps, P, delta, eta, tt, act,
               ev_t, ev_j, ev_d, peak):
    """Hold a reel command over ``[t, t1]`` (:func:`reel_ramp`), integrating piece by piece."""
    cs, u_a, slope, end = reel_ramp(t, t1, rate, u, a_max)
    for q in range(cs.size - 1):
        a, b = cs[q], cs[q + 1]
        set_reel(act, q, a, b, cs, u_a, slope, travel)
        integrate_piece(y, a, b, st, side, t_eval, Y_out, lam_out, strain_out, cmd_out, del_out,
                        cmd, KIND_REEL, rtol, atol, max_steps, P, delta, eta, tt, act, ev_t, ev_j,
                        ev_d, peak)
        if st[STATUS] != STATUS_OK:
            return
    rate[:] = end


@njit(cache=True, error_model="numpy")
def event_lists():
    """Empty lists of located events (orbit angle, tether, direction), typed for numba."""
    ev_t, ev_j, ev_d = [0.0], [0], [0]
    ev_t.pop()
    ev_j.pop()
    ev_d.pop()
    return ev_t, ev_j, ev_d


@njit(cache=True, error_model="numpy")
def run_linear_loop(y, st, side, xc, rate, lam_del, travel, cmd, t_end, t_pause, period,
                    t_eval, Y_out, lam_out, strain_out, cmd_out, del_out,
                    rtol, atol, max_steps, P, delta, eta, tt, act,
                    A, B, C, D, M, s_eq, u_eq, split, kind, limit, tau, a_max, peak):
    """Run the sampled loop from ``st[T]`` until ``t_pause`` (a sample boundary at or after it)
    or ``t_end``. Updates ``y, st, side, xc, rate, lam_del, travel, cmd`` and the outputs in place;
    returns the located events ``(theta, tether, direction)`` of this call. ``peak``: the
    integrator's strain watch, or None."""
    n = P.shape[0]
    ev_t, ev_j, ev_d = event_lists()
    s = np.empty(6 + 2 * n)
    lam = np.empty(n)
    u = np.empty(n)
    while st[T] < t_end and st[T] < t_pause:
        t = st[T]
        k = int(st[K])
        t1 = min((k + 1) * period, t_end)
        if kind == KIND_TENSION:
            lam[:] = lam_del
        else:
            for j in range(n):
                lam[j] = beads.attachment_tension(t, y, j, P, delta, eta, tt, act)[0]
        signal_vector(t, y, lam, kind == KIND_TENSION, P, delta, s)
        if not command(s, xc, A, B, C, D, M, s_eq, u_eq, split, u, cmd):
            st[STATUS] = STATUS_BAD_COMMAND
            return np.array(ev_t), np.array(ev_j), np.array(ev_d)
        if kind == KIND_TENSION:
            decay = math.exp(-(t1 - t) / tau) if tau > 0.0 else 0.0
            for j in range(n):
                target = min(max(u[j], 0.0), limit)
                act[j, dynamics.THETA_REF] = t
                act[j, dynamics.LAM_TARGET] = target
                act[j, dynamics.LAM_START] = lam_del[j]
                act[j, dynamics.TAU] = tau
                lam_del[j] = target + (lam_del[j] - target) * decay
            integrate_piece(y, t, t1, st, side, t_eval, Y_out, lam_out, strain_out, cmd_out,
                            del_out, cmd, KIND_TENSION, rtol, atol, max_steps, P, delta, eta, tt,
                            act, ev_t, ev_j, ev_d, peak)
        else:
            for j in range(n):
                u[j] = min(max(u[j], -limit), limit)
            _reel_hold(y, t, t1, u, st, side, rate, a_max, travel, t_eval, Y_out, lam_out,
                       strain_out, cmd_out, del_out, cmd, rtol, atol, max_steps, P, delta, eta,
                       tt, act, ev_t, ev_j, ev_d, peak)
        if st[STATUS] != STATUS_OK:
            break
        if st[NSTEPS] >= max_steps and t1 < t_end:  # (a run that ends on the budget is done)
            st[STATUS] = STATUS_MAX_STEPS
            break
        st[T] = t1
        st[K] = k + 1
    return np.array(ev_t), np.array(ev_j), np.array(ev_d)
