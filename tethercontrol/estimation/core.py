"""The EKF's per-sample arithmetic, compiled (numba): the censored update and the prediction.

:class:`tethercontrol.estimation.ekf.Estimator` (filterpy's EKF) calls :func:`censored_update` for
its Tobit update, and the compiled estimator loop (:mod:`tethercontrol.loop.ekf_kernel`) calls it and
:func:`predict` at every sample: the update is one piece for both. The prediction is not: the
Python loop's is filterpy's own ``predict`` (``P = F P F^T + Q``, the reference), and
:func:`predict` redoes it in numba with the same ``F`` and ``Q`` as
:meth:`Estimator.predict <tethercontrol.estimation.ekf.Estimator.predict>`; the tests compare the
compiled loop with the Python one sample for sample.

States are the filter's: spherical ``[alpha, gamma, l, alpha', gamma', l']`` or Cartesian
``[x, y, z, x', y', z']`` (nondimensional), without bias states (the censored update is for
elastic tethers' readings; bias states use filterpy's update).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..compiled import kernel
from ..integrate.smallmat import matmul
from ..model.records import CUT_MODE
from ..model.tension import unclipped_tensions
from ..model.transforms import cartesian_jacobian, cartesian_state, spherical_jacobian, spherical_state

__all__ = ["FilterSettings", "accel_noise", "censored_moments", "censored_update", "fade",
           "log_ndtr", "predict", "sensor_missing", "stretch", "wrap"]

#: What the filter's compiled update and prediction read besides its state: each reading's
#: variance ``r`` (nondimensional; the tensions, then any encoders), the gate ``gate1`` on a
#: reading's normalized innovation squared, whether the state is ``spherical`` (else
#: Cartesian), the fading table ``(rho, threshold, max_factor, ceiling...)`` (:func:`fade`),
#: the ``mask`` of the states it estimates (the others are consider states), the process
#: noise's acceleration PSD ``q_psd`` and the sensor watch's ``iso = (window, upper, lower)``
#: (:class:`tethercontrol.estimation.isolation.Isolation`).
FilterSettings = namedtuple("FilterSettings", ["r", "gate1", "spherical", "fading", "mask",
                                               "q_psd", "iso"])

_SQRT2 = math.sqrt(2.0)
_LOG_2PI = math.log(2.0 * math.pi)


@kernel
def log_ndtr(a):
    """``log Phi(a)`` of the standard normal, accurate in both tails (as ``scipy.special.log_ndtr``,
    against which it is tested): ``log1p(-Q)`` above 0, ``log(erfc / 2)`` down to -20, and the
    asymptotic series of Mills' ratio below, where ``erfc`` would underflow."""
    if a > 0.0:
        return math.log1p(-0.5 * math.erfc(a / _SQRT2))
    if a > -20.0:
        return math.log(0.5 * math.erfc(-a / _SQRT2))
    # Phi(a) = phi(a) / (-a) * (1 - 1/a^2 + 3/a^4 - 15/a^6 + ...), |a| >= 20: after 8 terms the
    # next is 1.3e-16 at a = -20 (the series is asymptotic: more terms would not help there)
    u = 1.0 / (a * a)
    term, total = 1.0, 0.0
    for k in range(1, 9):
        term *= -(2 * k - 1) * u
        total += term
    return -0.5 * a * a - math.log(-a) - 0.5 * _LOG_2PI + math.log1p(total)


@kernel
def _std_logpdf(u):
    return -0.5 * u * u - 0.5 * _LOG_2PI


@kernel
def _norm_logpdf(z, mean, var):
    return -0.5 * (z - mean) ** 2 / var - 0.5 * math.log(2.0 * math.pi * var)


@kernel
def censored_moments(mu, var, z, r):
    """Posterior mean and variance of a tension ``s ~ N(mu, var)`` read as ``z = max(0, s) + v``,
    ``v ~ N(0, r)`` (a Tobit model), and the predictive mean and variance of ``z``.

    The posterior is a two-piece mixture: ``s <= 0`` (the tether slack; the reading is noise around
    zero) and ``s > 0`` (taut; the usual Gaussian product), each a truncated normal, with weights from
    the reading's likelihood under each. Returns ``(E[s|z], Var[s|z], E[z], Var[z])``.
    """
    sd = math.sqrt(var)
    # s <= 0: prior truncated above 0, likelihood N(z; 0, r)
    a = -mu / sd
    la = _norm_logpdf(z, 0.0, r) + log_ndtr(a)
    ma_ratio = math.exp(_std_logpdf(a) - log_ndtr(a))  # phi(a) / Phi(a)
    m_a = mu - sd * ma_ratio
    v_a = var * max(1.0 - a * ma_ratio - ma_ratio**2, 0.0)
    # s > 0: N(s; mu, var) N(z; s, r) = N(z; mu, var + r) N(s; m2, v2), truncated below 0
    v2 = var * r / (var + r)
    m2 = (mu * r + z * var) / (var + r)
    sd2 = math.sqrt(v2)
    b = -m2 / sd2
    lb = _norm_logpdf(z, mu, var + r) + log_ndtr(-b)
    mb_ratio = math.exp(_std_logpdf(b) - log_ndtr(-b))  # phi(b) / (1 - Phi(b))
    m_b = m2 + sd2 * mb_ratio
    v_b = v2 * max(1.0 + b * mb_ratio - mb_ratio**2, 0.0)
    top = max(la, lb)
    wa, wb = math.exp(la - top), math.exp(lb - top)
    wa, wb = wa / (wa + wb), wb / (wa + wb)
    mean = wa * m_a + wb * m_b
    # the law of total variance, about the mean: the raw second moment minus mean^2 would lose
    # every digit of a variance small against mean^2 (a tether slack by 1e7 sigmas)
    post = wa * (v_a + (m_a - mean) ** 2) + wb * (v_b + (m_b - mean) ** 2)
    # predictive moments of z: those of max(0, s), plus the reading noise
    c = mu / sd
    f = math.exp(_std_logpdf(c))
    if c >= 0.0:
        # written with the upper tail q = Phi(-c), for the same reason: taut, Var[max(0, s)]
        # tends to var, and (mu^2 + var) p - E[z]^2 would cancel to nothing
        q = math.exp(log_ndtr(-c))
        ez = mu * (1.0 - q) + sd * f
        g = 1.0 - q + c * c * q * (1.0 - q) - c * f * (1.0 - 2.0 * q) - f * f
    else:
        p = math.exp(log_ndtr(c))
        ez = mu * p + sd * f
        g = (c * c + 1.0) * p + c * f - (c * p + f) ** 2
    return mean, max(post, 0.0), ez, var * max(g, 0.0) + r


@kernel
def stretch(x, spherical, theta, l0, model, act):
    """Each tether's tension before the unilateral clip at the filter state ``x`` and its slope
    with respect to the filter state (N x 6)."""
    n = model.size
    y = np.empty(6 + n)
    if spherical:
        y[:6] = cartesian_state(x[:6])
    else:
        y[:6] = x[:6]
    y[6:] = l0
    s, Ct = unclipped_tensions(theta, y, model, act)
    if spherical:
        Hs = np.empty((n, 6))
        matmul(Ct, cartesian_jacobian(x[:6]), Hs)
        return s, Hs
    return s, Ct


@kernel
def _quadratic(Pm, h, Ph):
    """``h^T Pm h``, with ``Ph = Pm h`` written into ``Ph``."""
    m = h.size
    var = 0.0
    for i in range(Pm.shape[0]):
        acc = 0.0
        for k in range(m):
            acc += Pm[i, k] * h[k]
        Ph[i] = acc
        var += h[i] * acc
    return var


@kernel
def _predictive(s, Hs, Pm, z, r):
    """Each reading's censored predictive mean and variance at the prior ``Pm``."""
    n = s.size
    ez = np.empty(n)
    vz = np.empty(n)
    Ph = np.empty(Pm.shape[0])
    for j in range(n):
        var = max(_quadratic(Pm, Hs[j], Ph), 1e-300)
        _, _, ez[j], vz[j] = censored_moments(s[j], var, z[j], r[j])
    return ez, vz


@kernel
def fade(Pm, z, r, ez, vz, memory, fading, mask, use):
    """Innovation-driven inflation of the prior (a fading-memory filter with an adaptive factor,
    after Xia, Rao, Ying & Shen 1994 and Zhou & Frank's strong tracking filter 1996), in place.

    ``memory[:n]`` holds an exponentially weighted average of each reading's normalized
    innovation squared ``(z - E[z])^2 / Var[z]``, with weight ``1 - rho`` on the newest, and
    ``memory[n]`` the number of samples it has seen; ``fading = (rho, threshold, max_factor)``,
    then, optionally, a ceiling on each state's variance (the design's initial prior, which
    :class:`tethercontrol.estimation.watch.Fading` appends).
    Reading ``j`` then asks for the predictive variance ``c_j = memory[j] Var[z_j]`` (today's
    variance times its averaged excess). Where ``sum c`` exceeds ``threshold`` times the sum of
    the readings' censored predictive variances, the estimated states' covariance (``mask``;
    roll taken as known is left alone) is scaled by ``lam = (sum c - r) / (sum Var[z] - r)``, at
    most ``max_factor`` per sample, and no state's variance past its ceiling: a prior wider
    than what was known before the first reading says nothing more, and an inflation that
    runs on past it (a filter that has lost the state) only makes the covariance singular.
    For taut readings that makes the predicted innovations match the averaged ones (where no
    ceiling binds); for readings that the prior holds slack, whose predictive variance grows
    less than in proportion, it inflates by less. Averaging raw squared innovations instead
    would carry the large innovations of a wide start over into the samples after the filter
    has converged, whose variance is orders of magnitude smaller, and inflate there at every
    sample (the estimation guide's "Fading" shows what that did). It acts from the first sample
    on, where a prior far off (the case it is for) needs it most; the threshold is set so that
    a consistent filter's average seldom crosses it by chance (the estimation guide's
    "Fading"). ``use`` marks the readings it looks at (False: a cut tether's, which says nothing,
    or a reading that is not there). Returns the largest factor applied to a state's
    variance (1: no inflation)."""
    n = z.size
    rho, threshold, max_factor = fading[0], fading[1], fading[2]
    seen = memory[n]
    c_tot = v_tot = num = den = 0.0
    for j in range(n):
        if not use[j]:
            continue
        # the squared innovation in units of its own predictive variance, so that the average
        # compares like with like while that variance falls by orders of magnitude (a filter
        # converging from a wide prior); the variance it would need now is the average times
        # today's variance
        inn2 = (z[j] - ez[j]) ** 2 / vz[j]
        memory[j] = inn2 if seen == 0.0 else rho * memory[j] + (1.0 - rho) * inn2
        need = memory[j] * vz[j]
        c_tot += need
        v_tot += vz[j]
        num += need - r[j]
        den += vz[j] - r[j]
    memory[n] = seen + 1.0
    if c_tot <= threshold * v_tot or den <= 0.0:
        return 1.0
    lam = min(max_factor, max(1.0, num / den))
    applied = 1.0
    d = np.ones(Pm.shape[0])
    for i in range(mask.size):
        if mask[i]:
            f = lam
            if fading.size > 3 + i:  # (the ceiling: the initial prior's variance)
                f = min(lam, max(1.0, fading[3 + i] / Pm[i, i]))
            d[i] = math.sqrt(f)
            applied = max(applied, f)
    if applied == 1.0:
        return 1.0
    for i in range(Pm.shape[0]):
        for k in range(Pm.shape[1]):
            Pm[i, k] *= d[i] * d[k]
    return applied


@kernel
def sensor_missing(z, act):
    """Whether a tether that is not cut has no tension reading (NaN in the raw readings
    ``z[:n]``: its sensor dropped out); the fading waits then (:func:`censored_update`)."""
    for j in range(act.shape[0]):
        if act[j, 3] != CUT_MODE and math.isnan(z[j]):
            return True
    return False


@kernel
def censored_update(x, Pm, memory, z, theta, l0, model, act, filt, wait):
    """The Tobit update (:class:`tethercontrol.estimation.updates.CensoredUpdate`) on ``x``
    (filter state) and ``Pm`` (its covariance), in place, with the readings ``z`` at ``theta``
    and the known unstretched lengths ``l0``, after the prior's inflation (:func:`fade`, with
    ``memory`` and ``filt.fading``; ``fading[2] <= 1`` turns it off), which waits where
    ``wait`` (a sensor gave no reading: :func:`sensor_missing`): with the readings left the
    innovations cannot tell a sensor's fault from the filter's error, and inflating would
    take a faulty reading's excess into the estimate, where the sensor watch could no longer
    find it once the missing sensor is back. (A sensor the watch has left out does not make it
    wait: the watch also leaves out a sound sensor while the filter is far off, at a start.)
    ``filt`` is the :data:`FilterSettings`: its ``mask`` marks the states the filter estimates; the others are
    Schmidt's consider states (roll taken as known,
    :func:`tethercontrol.estimation.prior.estimated_mask`), which no reading moves or shrinks.
    A cut tether's reading (``act`` row :data:`~tethercontrol.model.records.CUT_MODE`) and a
    reading that is not there (NaN: a sensor left out, :mod:`tethercontrol.estimation.isolation`)
    are left out of everything. Returns the NIS (the sum of the readings' squared standardized
    innovations under the censored predictive of the prior the update uses, the inflated one
    where it faded), the number of readings rejected by the gate and the inflation factor."""
    n = model.size
    r, mask, spherical = filt.r, filt.mask, filt.spherical
    if mask.size != Pm.shape[0]:
        raise ValueError("censored_update: mask must have one entry per state")
    use = np.empty(n, dtype=np.bool_)  # (a cut tether's load cell reads nothing of the state)
    for j in range(n):
        use[j] = act[j, 3] != CUT_MODE and not math.isnan(z[j])
    s, Hs = stretch(x, spherical, theta, l0, model, act)
    ez, vz = _predictive(s, Hs, Pm, z, r)
    lam = 1.0
    if filt.fading[2] > 1.0 and not wait:
        lam = fade(Pm, z, r, ez, vz, memory, filt.fading, mask, use)
        if lam > 1.0:  # the prior moved: its predictive with it
            ez, vz = _predictive(s, Hs, Pm, z, r)
    m = Pm.shape[0]
    Ph = np.empty(m)
    reject = np.zeros(n, dtype=np.bool_)
    nis = 0.0
    n_rej = 0
    for j in range(n):
        if not use[j]:
            continue
        nis_j = (z[j] - ez[j]) ** 2 / vz[j]
        nis += nis_j
        if nis_j > filt.gate1:
            reject[j] = True
            n_rej += 1
    for j in range(n):
        if reject[j] or not use[j]:
            continue
        if j:
            s, Hs = stretch(x, spherical, theta, l0, model, act)
        var = _quadratic(Pm, Hs[j], Ph)
        if var <= 0.0:
            continue
        mean, post_var, _, _ = censored_moments(s[j], var, z[j], r[j])
        # x += K (mean - s), Pm -= K K^T (var - post_var), K = Pm h / var, kept symmetric; the
        # states the filter does not estimate (``mask`` False: roll taken as known) are
        # Schmidt's consider states: their mean is not moved and their block not reduced
        c = (var - post_var) / (var * var)
        for i in range(m):
            if mask[i]:
                x[i] += Ph[i] / var * (mean - s[j])
        for i in range(m):
            for k in range(i + 1):
                v = 0.5 * (Pm[i, k] + Pm[k, i])
                if mask[i] or mask[k]:
                    v -= c * Ph[i] * Ph[k]
                Pm[i, k] = v
                Pm[k, i] = v
    return nis, n_rej, lam


@kernel
def accel_noise(T, q):
    """Discrete process noise (6 x 6, Cartesian) over ``T`` of white acceleration of PSD ``q`` on
    each axis: filterpy's ``Q_continuous_white_noise(dim=2, dt=T, spectral_density=q)`` per axis,
    arranged as positions then velocities."""
    Qc = np.zeros((6, 6))
    for k in range(3):
        Qc[k, k] = q * T**3 / 3
        Qc[k, 3 + k] = Qc[3 + k, k] = q * T**2 / 2
        Qc[3 + k, 3 + k] = q * T
    return Qc


@kernel
def wrap(angle):
    """An angle on ``(-pi, pi]``, as ``np.angle(np.exp(1j * angle))``."""
    return math.atan2(math.sin(angle), math.cos(angle))


@kernel
def predict(x, Pm, y_start6, y_end6, Phi_c, T, q):
    """The spherical filter's prior, in place: filterpy's ``predict`` with ``F`` the flow's
    transition matrix ``S(y_end) Phi_c T(x_start)`` and ``Q = S Qc S^T``, the mean the propagated
    Cartesian mean ``y_end6`` in spherical coordinates (alpha kept continuous across +-pi)."""
    S = spherical_jacobian(y_end6)
    W, F, Q, Pn = np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6)), np.empty((6, 6))
    matmul(S, Phi_c, W)
    matmul(W, cartesian_jacobian(spherical_state(y_start6)), F)
    matmul(S, accel_noise(T, q), W)
    matmul(W, S.T, Q)
    xp = spherical_state(y_end6)
    xp[0] = x[0] + wrap(xp[0] - x[0])
    x[:6] = xp
    matmul(F, Pm, W)
    matmul(W, F.T, Pn)
    for i in range(6):
        for k in range(6):
            Pm[i, k] = 0.5 * ((Pn[i, k] + Q[i, k]) + (Pn[k, i] + Q[k, i]))
