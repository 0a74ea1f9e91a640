"""The unscented filter's arithmetic, compiled: Merwe's sigma points, the unscented moments, and
the censored update on the points, for the compiled loop with the UKF in it
(:mod:`tethercontrol.loop.ukf_kernel`).

Each function does what :class:`~tethercontrol.estimation.ukf.UnscentedEstimator` does with
filterpy's ``MerweScaledSigmaPoints`` and ``UnscentedKalmanFilter`` (the points from the
upper Cholesky factor of ``(n + lambda) P``, as scipy's ``cholesky`` gives it; the moments as
filterpy's ``unscented_transform``) and with :class:`~tethercontrol.estimation.ukf.
UnscentedCensoredUpdate` (the Tobit update on the points' unclipped tensions); the tests hold
the compiled loop to the Python one sample by sample. A covariance that is no longer positive
definite makes :func:`sigma_points` return False instead of raising inside compiled code.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from ..compiled import kernel
from ..model.tension import unclipped_tensions
from ..model.transforms import cartesian_state
from .core import censored_moments

__all__ = ["SigmaSettings", "cholesky_upper", "sigma_points", "unscented_moments",
           "censored_sigma_update"]

#: Merwe's scaled points: the mean and covariance weights (2 n + 1 each) and ``lambda`` of
#: ``(n + lambda) P`` (``alpha^2 (n + kappa) - n``), as filterpy computes them
SigmaSettings = namedtuple("SigmaSettings", ["Wm", "Wc", "lam"])


@kernel
def cholesky_upper(A, U):
    """``U`` upper triangular with ``U^T U = A`` (scipy's ``cholesky(A)``), in place; False if
    ``A`` is not positive definite."""
    n = A.shape[0]
    U[:, :] = 0.0
    for i in range(n):
        s = A[i, i]
        for k in range(i):
            s -= U[k, i] * U[k, i]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        U[i, i] = d
        for j in range(i + 1, n):
            v = A[i, j]
            for k in range(i):
                v -= U[k, i] * U[k, j]
            U[i, j] = v / d
    return True


@kernel
def sigma_points(x, P, lam, out):
    """Merwe's ``2 n + 1`` points of mean ``x`` and covariance ``P`` into the rows of ``out``:
    ``x``, then ``x + U_k`` and ``x - U_k`` for the rows ``U_k`` of the upper Cholesky factor of
    ``(n + lam) P``. False (``out`` not filled) if ``P`` is not positive definite."""
    n = x.size
    U = np.empty((n, n))
    if not cholesky_upper((n + lam) * P, U):
        return False
    out[0] = x
    for k in range(n):
        for i in range(n):
            out[k + 1, i] = x[i] + U[k, i]
            out[n + k + 1, i] = x[i] - U[k, i]
    return True


@kernel
def unscented_moments(pts, Wm, Wc, Q, x, P):
    """The weighted mean of the points (rows of ``pts``) into ``x`` and their covariance plus
    ``Q`` into ``P`` (filterpy's ``unscented_transform``), made symmetric."""
    m, n = pts.shape
    for i in range(n):
        acc = 0.0
        for q in range(m):
            acc += Wm[q] * pts[q, i]
        x[i] = acc
    for i in range(n):
        for k in range(n):
            acc = 0.0
            for q in range(m):
                acc += Wc[q] * (pts[q, i] - x[i]) * (pts[q, k] - x[k])
            P[i, k] = acc + Q[i, k]
    for i in range(n):
        for k in range(i):
            v = 0.5 * (P[i, k] + P[k, i])
            P[i, k] = v
            P[k, i] = v


@kernel
def _unclipped_at(pts, j, theta, l0, model, act, s):
    """Tether ``j``'s unclipped tension at each point (spherical states, known lengths ``l0``)."""
    n = l0.size
    y = np.empty(6 + n)
    y[6:] = l0
    for q in range(pts.shape[0]):
        y[:6] = cartesian_state(pts[q, :6])
        s[q] = unclipped_tensions(theta, y, model, act)[0][j]


@kernel
def censored_sigma_update(x, P, z, theta, l0, model, act, r, mask, sig, pts):
    """The censored update of each tension reading in turn on points drawn afresh from ``x,
    P`` (:class:`~tethercontrol.estimation.ukf.UnscentedCensoredUpdate`), in place; ``mask``
    False marks the consider states, whose mean and own covariance block each reading leaves
    as they were; ``pts`` is a work array of the points. Returns the NIS and False if a ``P``
    was not positive definite (``x, P`` then as they were before that reading). A reading
    that is not there (NaN: a sensor left out) is skipped."""
    n_t = z.size
    m, nx = pts.shape
    s = np.empty(m)
    ds = np.empty(m)
    K = np.empty(nx)
    nis = 0.0
    for j in range(n_t):
        if math.isnan(z[j]):
            continue
        if not sigma_points(x, P, sig.lam, pts):
            return nis, False
        _unclipped_at(pts, j, theta, l0, model, act, s)
        mu = 0.0
        for q in range(m):
            mu += sig.Wm[q] * s[q]
        var = 0.0
        for q in range(m):
            ds[q] = s[q] - mu
            var += sig.Wc[q] * (ds[q] * ds[q])
        if var <= 0.0:
            continue
        mean, post_var, ez, vz = censored_moments(mu, var, z[j], r[j])
        nis += (z[j] - ez) ** 2 / vz
        for i in range(nx):
            acc = 0.0
            for q in range(m):
                acc += (sig.Wc[q] * ds[q]) * (pts[q, i] - x[i])
            K[i] = acc / var
        x0 = x.copy()
        P0 = P.copy()
        shift = mean - mu
        shrink = var - post_var
        for i in range(nx):
            x[i] = x[i] + K[i] * shift
        for i in range(nx):
            for k in range(nx):
                P[i, k] = P[i, k] - K[i] * K[k] * shrink
        for i in range(nx):
            for k in range(i):
                v = 0.5 * (P[i, k] + P[k, i])
                P[i, k] = v
                P[k, i] = v
        for i in range(nx):  # the consider states: Schmidt's update, reading by reading
            if not mask[i]:
                x[i] = x0[i]
                for k in range(nx):
                    if not mask[k]:
                        P[i, k] = P0[i, k]
    return nis, True
