"""The EKF's update on tension servos, compiled (numba): the readings model with encoders and
filterpy's linearized update with the gate.

With tension servos a tension reading is the servo's delivered tension plus noise: it says
nothing of the state (a zero row of ``H``), and the reel-length encoders carry the geometry,
``L0_j = |r - p_j| / (1 + T_j / EA_j)`` (:mod:`tethercontrol.estimation.readings`, whose
``hx`` and ``H`` :func:`servo_model` computes). :func:`linearized_update` is
:class:`tethercontrol.estimation.updates.LinearizedUpdate` on them: the fading's inflation of
the prior (:func:`tethercontrol.estimation.core.fade`, on the encoders), the joint NIS, the per-reading gate,
then filterpy's ``ExtendedKalmanFilter.update`` on the readings kept (gain
``K = P H^T S^-1``, Joseph form ``P = (I - K H) P (I - K H)^T + K R K^T``), symmetrized, with
the consider states put back (:func:`tethercontrol.estimation.updates.keep_considered`). The
compiled estimator loop (:mod:`tethercontrol.loop.ekf_kernel`) runs it at every sample of a
tension-servo run; the tests compare it with filterpy's update.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..integrate.smallmat import matmul, solve
from ..model.plant import attachment_tension
from ..model.records import CUT_MODE
from ..model.transforms import cartesian_jacobian, cartesian_state
from .core import fade

__all__ = ["linearized_update", "servo_model"]


@kernel
def servo_model(x, theta, l0, model, act):
    """The readings ``hx`` (tensions, then encoders: 2N) the spherical filter state ``x`` gives
    on servo-held tethers (``act`` in tension mode), and their Jacobian ``H`` (2N x 6)."""
    n = model.size
    y = np.empty(6 + n)
    y[:6] = cartesian_state(x[:6])
    y[6:] = l0
    hx = np.empty(2 * n)
    Hc = np.zeros((2 * n, 6))
    for j in range(n):
        lam = attachment_tension(theta, y, j, model, act)[0]
        hx[j] = lam
        p = model[j]["P"]
        d0, d1, d2 = y[0] - p[0], y[1] - p[1], y[2] - p[2]
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        c = 1.0 + lam / model[j]["delta"]
        hx[n + j] = dist / c
        Hc[n + j, 0] = d0 / dist / c
        Hc[n + j, 1] = d1 / dist / c
        Hc[n + j, 2] = d2 / dist / c
    Hm = np.empty((2 * n, 6))
    matmul(Hc, cartesian_jacobian(x[:6]), Hm)
    return hx, Hm


@kernel
def _joint(Hm, Pm, r, idx):
    """``P H^T`` (6 x k) and ``S = H P H^T + R`` (k x k) of the readings ``idx``."""
    k, m = idx.size, Pm.shape[0]
    PHt = np.zeros((m, k))
    for i in range(m):
        for q in range(k):
            acc = 0.0
            for c in range(m):
                acc += Pm[i, c] * Hm[idx[q], c]
            PHt[i, q] = acc
    S = np.empty((k, k))
    for a in range(k):
        for b in range(k):
            acc = 0.0
            for c in range(m):
                acc += Hm[idx[a], c] * PHt[c, b]
            S[a, b] = acc + (r[idx[a]] if a == b else 0.0)
    return PHt, S


@kernel
def _kalman(x, Pm, Hm, inn, r, idx, mask):
    """filterpy's update on the readings ``idx`` (innovations ``inn``), in place; the consider
    states (``mask`` False) keep the prior's mean and own block."""
    m, k = Pm.shape[0], idx.size
    x0, P0 = x.copy(), Pm.copy()
    PHt, S = _joint(Hm, Pm, r, idx)
    K = solve(S, PHt.T.copy()).T.copy()  # P H^T S^-1 (S symmetric)
    for i in range(m):
        for q in range(k):
            x[i] += K[i, q] * inn[idx[q]]
    IKH = np.eye(m)
    for i in range(m):
        for c in range(m):
            for q in range(k):
                IKH[i, c] -= K[i, q] * Hm[idx[q], c]
    W, Pn = np.empty((m, m)), np.empty((m, m))
    matmul(IKH, Pm, W)
    matmul(W, IKH.T, Pn)
    for i in range(m):
        for c in range(m):
            acc = 0.0
            for q in range(k):
                acc += K[i, q] * r[idx[q]] * K[c, q]
            Pn[i, c] += acc
    for i in range(m):
        for c in range(m):
            Pm[i, c] = 0.5 * (Pn[i, c] + Pn[c, i])
    for i in range(m):
        if not mask[i]:
            x[i] = x0[i]
            for c in range(m):
                if not mask[c]:
                    Pm[i, c] = P0[i, c]


@kernel
def linearized_update(x, Pm, memory, z, theta, l0, model, act, filt, wait):
    """The linearized update with the gate on the readings ``z`` (tensions, then encoders) of
    servo-held tethers, on ``x`` (spherical) and ``Pm`` in place, after the prior's inflation
    (``memory``, ``filt.fading``: ``fading[2] <= 1`` turns it off; none where ``wait``, as in
    :func:`~tethercontrol.estimation.core.censored_update`); ``filt`` is the
    :data:`~tethercontrol.estimation.core.FilterSettings` (``r``: every reading's variance).
    Returns the NIS of the readings against the prior the update uses, the number the gate
    rejected (all of them: no update) and the inflation factor. A cut tether's two readings
    (``act`` row :data:`~tethercontrol.model.records.CUT_MODE`) and a reading that is not there
    (NaN) are left out of everything."""
    n = model.size
    hx, Hm = servo_model(x, theta, l0, model, act)
    inn = z - hx
    use = np.empty(n, dtype=np.bool_)
    live = np.empty(2 * n, dtype=np.int64)  # the readings of tethers not cut, in order
    nl = 0
    for a in range(2 * n):
        if act[a % n, 3] != CUT_MODE and not math.isnan(z[a]):
            live[nl] = a
            nl += 1
    for j in range(n):
        use[j] = act[j, 3] != CUT_MODE and not math.isnan(z[n + j])
    live = live[:nl]
    _, S = _joint(Hm, Pm, filt.r, live)
    lam = 1.0
    if filt.fading[2] > 1.0 and not wait:  # on the encoders: a servo's tension reading has no state
        vz = np.zeros(n)
        for q in range(nl):
            if live[q] >= n:
                vz[live[q] - n] = S[q, q]
        lam = fade(Pm, z[n:].copy(), filt.r[n:].copy(), hx[n:].copy(), vz, memory,
                   filt.fading, filt.mask, use)
        if lam > 1.0:  # the prior moved: the readings' covariance with it
            _, S = _joint(Hm, Pm, filt.r, live)
    inn_l = np.empty(nl)
    for q in range(nl):
        inn_l[q] = inn[live[q]]
    Si = solve(S, inn_l.reshape((nl, 1)))
    nis = 0.0
    for q in range(nl):
        nis += inn_l[q] * Si[q, 0]
    keep = np.empty(nl, dtype=np.int64)
    nk = 0
    for q in range(nl):
        if not inn_l[q] * inn_l[q] / S[q, q] > filt.gate1:
            keep[nk] = live[q]
            nk += 1
    if nk:
        _kalman(x, Pm, Hm, inn, filt.r, keep[:nk], filt.mask)
    return nis, nl - nk, lam
