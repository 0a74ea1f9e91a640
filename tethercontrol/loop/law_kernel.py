"""The laws the compiled loops run (numba): the linear law, the scheduled reel law and the
paper's on-off law.

A compiled loop takes its law as a :data:`~tethercontrol.loop.records.LawForm`: the law's
``kind`` and a record of each kind, the one not used empty, so that every law compiles to the
same loop. :func:`command` runs one sample of it:

* :data:`~tethercontrol.loop.records.LAW_LINEAR`: :func:`linear_law`, the
  :data:`~tethercontrol.loop.records.LinearForm` ``e = M (s - s_eq)``,
  ``u = u_eq + C xc + D e``, ``xc <- A xc + B e`` (optionally the tension split of
  ``rate-damping``, and about a periodic reference ``d(theta)``: ``e = M (s - d - s_eq)``, and a
  tension law's ``u`` plus the tension rows of ``d`` after the split:
  :class:`~tethercontrol.loop.reference.PeriodicReference`, whose ``command`` is the Python
  reference it is tested against);
* :data:`~tethercontrol.loop.records.LAW_SCHEDULED`: :func:`scheduled_law`, the gain-scheduled
  reel law of ``retrieval-lqr``
  (:class:`~tethercontrol.loop.controllers.ScheduledReelController`, whose ``command`` is the
  Python reference it is tested against);
* :data:`~tethercontrol.loop.records.LAW_SWITCHING`: :func:`onoff_law`, the paper's Eq. (18)
  with hysteresis, dwell and the radial PD
  (:class:`~tethercontrol.loop.controllers.OnOffController`, likewise).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from .records import LAW_SCHEDULED, LAW_SWITCHING

__all__ = ["COMMAND_OK", "STATUS_BAD_COMMAND", "STATUS_OFF_SCHEDULE", "command", "linear_law",
           "logged_mode", "onoff_law", "scheduled_law"]

#: what :func:`command` returns: the command is good; it is not finite; the distance left the
#: gain schedule (the loops' ``st[STATUS]`` codes beside the integrator's)
COMMAND_OK = 0
STATUS_BAD_COMMAND = -1
STATUS_OFF_SCHEDULE = -4


@kernel
def _reference_row(theta, grid, row):
    """One row of a periodic reference's deviation at ``theta``: interpolated linearly on
    ``grid`` (one orbit) at ``theta`` mod ``2 pi``, as :meth:`PeriodicReference.deviation
    <tethercontrol.loop.reference.PeriodicReference.deviation>`."""
    return np.interp(np.fmod(theta, 2.0 * math.pi), grid, row)  # (numba has no math.fmod)


@kernel
def _error(theta, s, law):
    """``e = M (s - s_eq)``, or about the law's periodic reference ``M (s - d(theta) - s_eq)``."""
    M, s_eq = law.M, law.s_eq
    ref = law.ref_theta.size > 0
    e = np.zeros(M.shape[0])
    for k in range(s.size):
        dev = s[k] - s_eq[k]
        if ref:
            dev = s[k] - _reference_row(theta, law.ref_theta, law.ref_shift[k]) - s_eq[k]
        for i in range(e.size):
            e[i] += M[i, k] * dev
    return e


@kernel
def linear_law(theta, s, xc, law, u):
    """One sample at ``theta`` of the linear law (a
    :data:`~tethercontrol.loop.records.LinearForm`): the command into ``u``, the controller
    state ``xc`` advanced; about its periodic reference where it has one."""
    A, B, C, D, u_eq, split = law.A, law.B, law.C, law.D, law.u_eq, law.split
    e = _error(theta, s, law)
    n_e = e.size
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
        for i in range(nc):
            xc[i] = xn[i]
    if split:
        _split(u)
    if law.ref_feed:  # (a tension law about a reference: the reference's tensions fed forward)
        nx = s.size - u.size
        for j in range(u.size):
            u[j] += _reference_row(theta, law.ref_theta, law.ref_shift[nx + j])


@kernel
def _split(u):
    """Keep the total command (floored at 0) and move it between the tethers so that none is
    negative (:func:`tethercontrol.loop.controller.split_total`)."""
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


@kernel
def _lengths(alpha, gamma, ell, P, out):
    """Tether lengths ``|r - P_j|`` at pitch ``alpha``, roll ``gamma`` and distance ``ell``, in
    the order of :meth:`ScheduledReelController._lengths
    <tethercontrol.loop.controllers.ScheduledReelController>`'s arithmetic."""
    r0 = ell * math.sin(gamma)
    r1 = ell * (-math.cos(alpha) * math.cos(gamma))
    r2 = ell * (-math.sin(alpha) * math.cos(gamma))
    for j in range(P.shape[0]):
        dx, dy, dz = r0 - P[j, 0], r1 - P[j, 1], r2 - P[j, 2]
        out[j] = math.sqrt(dx * dx + dy * dy + dz * dz)


@kernel
def scheduled_law(theta, s, sched, u):
    """One sample of the scheduled reel law at ``theta`` on the signal vector ``s`` into ``u``
    (:class:`~tethercontrol.loop.controllers.ScheduledReelController`: the common gain, the rest
    strains and the rest roll interpolated in ``log l``, the start-up ramp of the rate and the
    pitch reference, the differential part). Returns False where the distance is outside the
    schedule (``u`` is then not written)."""
    n = u.size
    alpha, gamma, ell = s[0], s[1], s[2]
    log_l = sched.log_l
    m = log_l.size
    x = math.log(ell)
    if not (log_l[0] - 1e-12 <= x <= log_l[m - 1] + 1e-12):
        return False
    f = 1.0 if theta >= sched.ramp else 0.5 * (1.0 - math.cos(math.pi * theta / sched.ramp))
    k_now = f * sched.k_eff
    a_ref = math.copysign(0.5 * math.asin(min(1.0, abs(k_now) / 0.75)), sched.k_eff)
    k = min(max(np.searchsorted(log_l, x) - 1, 0), m - 2)
    w = (x - log_l[k]) / (log_l[k + 1] - log_l[k])
    g_ref = (1.0 - w) * sched.gamma_ref[k] + w * sched.gamma_ref[k + 1]
    at_ref, at_now = np.empty(n), np.empty(n)
    _lengths(a_ref, g_ref, ell, sched.P, at_ref)
    _lengths(alpha, gamma, ell, sched.P, at_now)
    ref = np.empty(6 + n)
    ref[0], ref[1], ref[2], ref[3], ref[4], ref[5] = a_ref, g_ref, ell, 0.0, 0.0, -k_now * ell
    e = np.empty(n)
    e_mean = 0.0
    for j in range(n):
        s_j = (1.0 - w) * sched.strain_ratio[k, j] + w * sched.strain_ratio[k + 1, j]
        ref[6 + j] = s_j * at_ref[j]
        e[j] = s[6 + j] - s_j * at_now[j]
        e_mean += e[j]
    e_mean /= n
    fb = 0.0
    for i in range(6 + n):
        fb += ((1.0 - w) * sched.gains[k, i] + w * sched.gains[k + 1, i]) * (s[i] - ref[i])
    for j in range(n):
        u[j] = -k_now * s[6 + j] - fb - sched.sharing_rate * (e[j] - e_mean)
    return True


@kernel
def onoff_law(theta, s, sw, xc, u):
    """One sample of the on-off law at ``theta`` on the signal vector ``s`` into ``u``, its
    discrete state ``xc = [loaded tether (from 1), last switch, switches]`` advanced
    (:class:`~tethercontrol.loop.controllers.OnOffController`'s ``command``, in its order): the
    whole tension on the tether whose lever ``c_j alpha' - a_j gamma'`` is largest, switched
    only past the hysteresis and after the dwell, the total the radial PD's."""
    n = u.size
    best = -1
    w_best = 0.0
    for j in range(n):
        if sw.live[j] == 0.0:
            continue
        w = sw.levers[j, 0] * s[3] - sw.levers[j, 1] * s[4]
        if best < 0 or w > w_best:
            best, w_best = j, w
    state = int(xc[0])
    if state == 0:
        xc[0], xc[1] = best + 1, theta
    else:
        w_now = sw.levers[state - 1, 0] * s[3] - sw.levers[state - 1, 1] * s[4]
        if w_best - w_now > sw.band_span and theta - xc[1] >= sw.dwell:
            xc[2] += 1
            xc[0], xc[1] = best + 1, theta
    for j in range(n):
        u[j] = 0.0
    u[int(xc[0]) - 1] = sw.lam_total + sw.kp * (s[2] - sw.l_eq) + sw.kd * s[5]


@kernel
def logged_mode(law, xc):
    """The law's discrete state as the outputs log it: a switching law's loaded tether, else 0."""
    return xc[0] if law.kind == LAW_SWITCHING else 0.0


@kernel
def command(theta, s, xc, law, u, cmd):
    """One sample of the law ``law`` (a :data:`~tethercontrol.loop.records.LawForm`) at
    ``theta`` on the signal vector ``s`` into ``u``, copied into ``cmd`` (the command as
    logged). Returns :data:`COMMAND_OK`, :data:`STATUS_BAD_COMMAND` where an entry is not
    finite (``cmd`` then holds those up to it) or :data:`STATUS_OFF_SCHEDULE` where the distance
    ``s[2]`` left a scheduled law's table."""
    if law.kind == LAW_SCHEDULED:
        if not scheduled_law(theta, s, law.schedule, u):
            return STATUS_OFF_SCHEDULE
    elif law.kind == LAW_SWITCHING:
        onoff_law(theta, s, law.switching, xc, u)
    else:
        linear_law(theta, s, xc, law.linear, u)
    for j in range(u.size):
        cmd[j] = u[j]
        if not math.isfinite(u[j]):
            return STATUS_BAD_COMMAND
    return COMMAND_OK
