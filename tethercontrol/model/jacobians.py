"""Exact Jacobians of the Cartesian model on a fixed slack/taut branch.

The right-hand side of :mod:`tethercontrol.model.massless` is smooth except where a tether changes
between slack and taut. On a *branch* (a fixed set of taut tethers) it is smooth, and its
Jacobian is derived here analytically. For a taut tether ``j`` with ``d = r - p_j``,
``l = |d|``, ``e = d / l``, ``eps = l / l0 - 1`` and
``eps' = e.v / l0 - l l0' / l0^2`` (``l0' = -k l0 + u``), the tension is
``lambda = delta (eps + eta eps')`` and the force ``f = -lambda e``, so::

    df/dr  = -e (dlambda/dr)^T - lambda (I - e e^T) / l
    df/dv  = -e (dlambda/dv)^T,        dlambda/dv  = delta eta e / l0
    df/dl0 = -e  dlambda/dl0,          dlambda/dl0 = delta (-l / l0^2 + eta deps'/dl0)
    df/du  = -e  dlambda/du,           dlambda/du  = -delta eta l / l0^2
    dlambda/dr = delta (e / l0 + eta deps'/dr),
    deps'/dr   = (I - e e^T) v / (l l0) - e l0' / l0^2,
    deps'/dl0  = -e.v / l0^2 - k l / l0^2 + 2 u l / l0^3.

A slack tether contributes nothing (and no slope). The tests compare every entry with central
differences of the nonlinear right-hand side :func:`tethercontrol.model.massless.state_derivative` at
states inside each branch (away from its kinks, where it coincides with the branch model).
"""

from __future__ import annotations

import numpy as np

__all__ = ["static_branch_acceleration", "branch_jacobians", "tension_actuator_jacobians"]

_FIELD = np.diag([-1.0, 3.0, 0.0])  # gravity gradient + centrifugal, per unit length
_CORIOLIS = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.0, -2.0, 0.0]])


def _tether_terms(y, j, P, eta, kreel, u):
    r, v, l0 = y[:3], y[3:6], y[6 + j]
    d = r - P[j]
    ell = float(np.linalg.norm(d))
    e = d / ell
    l0dot = -kreel[j] * l0 + u[j]
    eps = ell / l0 - 1.0
    epsdot = float(e @ v) / l0 - ell * l0dot / l0**2
    return r, v, l0, d, ell, e, l0dot, eps, epsdot


def static_branch_acceleration(r, taut, P, delta, l0):
    """Acceleration at rest (``v = 0``, ``l0`` fixed) on the branch ``taut``.

    The taut tethers follow the linear law ``delta (l_j / l0_j - 1)`` *without* the unilateral
    clip, so that a branch solution with a compressed "taut" tether can be found and reported as
    inconsistent, instead of stalling Newton's method on the kink.
    """
    acc = _FIELD @ np.asarray(r, float)
    for j in range(P.shape[0]):
        if taut[j]:
            d = r - P[j]
            ell = float(np.linalg.norm(d))
            acc = acc - delta[j] * (ell / l0[j] - 1.0) * d / ell
    return acc


def branch_jacobians(y, taut, P, delta, eta, kreel, u):
    """Jacobians of the branch right-hand side and of the tensions at state ``y``.

    Parameters
    ----------
    y : ndarray, shape (6 + N,)
        Cartesian state with unstretched lengths (nondimensional).
    taut : sequence of bool, length N
        The branch: which tethers carry load.
    P, delta, eta, kreel, u : ndarray
        Model parameters and reel-rate input, as in :func:`tethercontrol.model.massless.state_derivative`.

    Returns
    -------
    A : ndarray (6 + N, 6 + N)
        d(y')/dy.
    B_reel : ndarray (6 + N, N)
        d(y')/du for the reel-rate inputs ``u = dl0/dtheta``.
    C_tension : ndarray (N, 6 + N)
        d(lambda)/dy, the tensions' slope (zero rows for slack tethers).
    D_tension : ndarray (N, N)
        d(lambda)/du.
    """
    y = np.asarray(y, float)
    n = P.shape[0]
    m = 6 + n
    A = np.zeros((m, m))
    B = np.zeros((m, n))
    Ct = np.zeros((n, m))
    Dt = np.zeros((n, n))
    A[0:3, 3:6] = np.eye(3)
    A[3:6, 0:3] = _FIELD
    A[3:6, 3:6] = _CORIOLIS
    for j in range(n):
        A[6 + j, 6 + j] = -kreel[j]
        B[6 + j, j] = 1.0
        if not taut[j]:
            continue
        r, v, l0, d, ell, e, l0dot, eps, epsdot = _tether_terms(y, j, P, eta, kreel, u)
        lam = delta[j] * (eps + eta[j] * epsdot)
        proj = np.eye(3) - np.outer(e, e)
        depsdot_dr = proj @ v / (ell * l0) - e * l0dot / l0**2
        dlam_dr = delta[j] * (e / l0 + eta[j] * depsdot_dr)
        dlam_dv = delta[j] * eta[j] * e / l0
        depsdot_dl0 = -float(e @ v) / l0**2 - kreel[j] * ell / l0**2 + 2.0 * u[j] * ell / l0**3
        dlam_dl0 = delta[j] * (-ell / l0**2 + eta[j] * depsdot_dl0)
        dlam_du = -delta[j] * eta[j] * ell / l0**2
        A[3:6, 0:3] += -np.outer(e, dlam_dr) - lam * proj / ell
        A[3:6, 3:6] += -np.outer(e, dlam_dv)
        A[3:6, 6 + j] += -e * dlam_dl0
        B[3:6, j] += -e * dlam_du
        Ct[j, 0:3] = dlam_dr
        Ct[j, 3:6] = dlam_dv
        Ct[j, 6 + j] = dlam_dl0
        Dt[j, j] = dlam_du
    return A, B, Ct, Dt


def tension_actuator_jacobians(y, lam, P):
    """Jacobians with ideal tension actuators: tether ``j`` pulls with the commanded ``lam[j]``.

    The force is ``-lam_j e_j`` whatever the strain, so the elastic stiffness drops out and only
    the geometric stiffness of the nominal tensions remains. Returns ``(A, B)`` for the 6
    Cartesian states (position, velocity) and the N tension inputs.
    """
    y = np.asarray(y, float)
    n = P.shape[0]
    A = np.zeros((6, 6))
    B = np.zeros((6, n))
    A[0:3, 3:6] = np.eye(3)
    A[3:6, 0:3] = _FIELD
    A[3:6, 3:6] = _CORIOLIS
    r = y[:3]
    for j in range(n):
        d = r - P[j]
        ell = float(np.linalg.norm(d))
        e = d / ell
        A[3:6, 0:3] += -lam[j] * (np.eye(3) - np.outer(e, e)) / ell
        B[3:6, j] = -e
    return A, B
