"""Equations of motion, nondimensional, in Cartesian coordinates of the rotating orbital frame.

Derivation (independent of the paper's spherical Eqs. 11-14, which :mod:`tethercontrol.model.paper_equations`
implements for cross-checking). The frame rotates at ``Omega`` about x0 (orbit normal). With the
paper's kinetic energy (Eq. 5) and the gravity-gradient potential (Eq. 6),
``K - V_g = m/2 |v + w x r|^2 - m Omega^2/2 (r^2 - 3 y^2)``, the Euler-Lagrange equations in
``(x, y, z)`` are the Hill-Clohessy-Wiltshire equations with the quadratic gravity-gradient
field. In units of ``L_ref`` and of ``theta = Omega t``::

    x'' = -x                 + f_x
    y'' =  2 z' + 3 y        + f_y
    z'' = -2 y'              + f_z

with the tether force per unit ``m Omega^2 L_ref``
``f = -sum_j lambda_j (r - p_j) / l_j``, where ``l_j = |r - p_j|`` and the nondimensional
tension is ``lambda_j = delta_j * max(0, eps_j + eta_j eps_j')`` for ``eps_j > 0`` and 0 otherwise
(the paper's U(eps) unilateral law, plus optional Kelvin-Voigt damping), ``eps_j = l_j / l_j0 - 1``
(Eq. 3) and ``delta_j = E_j A_j / (m Omega^2 L_ref)``. There is no singularity at gamma = +-90 deg.

The unstretched lengths are states as well, with ``l_j0' = -k_j l_j0 + u_j(theta)``: ``k = u = 0``
is a constant length, ``k = K`` the paper's exponential retrieval (Eq. 17), and ``u`` a reel-rate
input, linear in theta within a controller sample (a ramp under an acceleration limit, then held).

A tether can instead hang on an ideal *tension actuator* (a reel servo that delivers a commanded
tension whatever the strain, through an optional first-order lag): its force is then
``-lambda_j(theta) e_j`` with ``lambda_j = target + (start - target) exp(-(theta - theta_ref) / tau)``
and it has no slack events; its unstretched-length state is not used.

The actuator table ``act`` (shape (N, 7), built by :func:`actuator_table`) holds per tether
``[u_ref, u_slope, theta_ref, tension_mode, lambda_target, lambda_start, tau]``.

State vector ``y = [x, y, z, x', y', z', l_10, ..., l_N0]``.

Every function here is compiled with numba (``cache=True``); the plain-Python original of each is
its ``.py_func`` (used as the benchmark baseline and by the scipy reference path).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "actuator_table",
    "reel_rate",
    "actuator_tension",
    "tether_strain",
    "tension_law",
    "slack_function",
    "tether_tension",
    "state_derivative",
    "orbital_motion",
    "slack_functions",
    "servo_reel_lengths",
    "jacobi_integral",
    "pure_python",
]

#: columns of the actuator table
U_REF, U_SLOPE, THETA_REF, TENSION_MODE, LAM_TARGET, LAM_START, TAU = range(7)
N_ACT = 7


def actuator_table(n_tethers: int, reel_rate=None) -> np.ndarray:
    """An actuator table: every tether elastic, with constant reel rates ``reel_rate`` (default 0)."""
    act = np.zeros((n_tethers, N_ACT))
    if reel_rate is not None:
        act[:, U_REF] = reel_rate
    return act


@njit(cache=True, error_model="numpy")
def reel_rate(theta, j, y, tt, act):
    """``dl_j0/dtheta`` at ``theta``: exponential program plus the (ramped) reel-rate input."""
    return -tt[j, 0] * y[6 + j] + act[j, 0] + act[j, 1] * (theta - act[j, 2])


@njit(cache=True, error_model="numpy")
def actuator_tension(theta, j, act):
    """Delivered tension of a tension-actuated tether (first-order lag towards the command)."""
    tau = act[j, 6]
    if tau > 0.0:
        return act[j, 4] + (act[j, 5] - act[j, 4]) * math.exp(-(theta - act[j, 2]) / tau)
    return act[j, 4]


@njit(cache=True, error_model="numpy")
def tether_strain(theta, y, j, P, eta, tt, act):
    """Strain, strain rate and length of tether ``j`` at state ``y``.

    Returns ``(eps, eps_dot, l_j, dx, dy, dz)`` with ``(dx, dy, dz) = r - p_j``.
    """
    dx = y[0] - P[j, 0]
    dy = y[1] - P[j, 1]
    dz = y[2] - P[j, 2]
    lj = math.sqrt(dx * dx + dy * dy + dz * dz)
    l0 = y[6 + j]
    eps = lj / l0 - 1.0
    if eta[j] > 0.0:
        ljdot = (dx * y[3] + dy * y[4] + dz * y[5]) / lj
        l0dot = reel_rate(theta, j, y, tt, act)
        epsdot = ljdot / l0 - lj * l0dot / (l0 * l0)
    else:
        epsdot = 0.0
    return eps, epsdot, lj, dx, dy, dz


@njit(cache=True, error_model="numpy")
def tension_law(eps, epsdot, delta_j, eta_j):
    """Nondimensional tension of one tether: unilateral, elastic plus Kelvin-Voigt damping."""
    if eps <= 0.0:
        return 0.0
    s = eps + eta_j * epsdot
    if s <= 0.0:
        return 0.0
    return delta_j * s


@njit(cache=True, error_model="numpy")
def slack_function(eps, epsdot, eta_j):
    """Continuous function that is > 0 exactly when the tether carries load.

    ``min(eps, eps + eta eps')``; its zeros are the slack/taut transitions the integrator locates.
    """
    s = eps + eta_j * epsdot
    return eps if eps < s else s


@njit(cache=True, error_model="numpy")
def tether_tension(theta, y, j, P, delta, eta, tt, act):
    """Nondimensional tension of tether ``j``, its strain, length and ``r - p_j``."""
    eps, epsdot, lj, dx, dy, dz = tether_strain(theta, y, j, P, eta, tt, act)
    if act[j, 3] != 0.0:
        lam = actuator_tension(theta, j, act)
    else:
        lam = tension_law(eps, epsdot, delta[j], eta[j])
    return lam, eps, lj, dx, dy, dz


@njit(cache=True, error_model="numpy")
def state_derivative(theta, y, out, P, delta, eta, tt, act):
    """Right-hand side ``y' = f(theta, y)``, written into ``out``."""
    n_tethers = P.shape[0]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    for j in range(n_tethers):
        lam, eps, lj, dx, dy, dz = tether_tension(theta, y, j, P, delta, eta, tt, act)
        if lam != 0.0:
            s = lam / lj
            fx -= s * dx
            fy -= s * dy
            fz -= s * dz
        out[6 + j] = 0.0 if act[j, 3] != 0.0 else reel_rate(theta, j, y, tt, act)
    orbital_motion(y, fx, fy, fz, out)


@njit(cache=True, error_model="numpy")
def orbital_motion(y, fx, fy, fz, out):
    """``out[:6]``: the position's rates and the accelerations of Hill's equations (x out of
    the orbital plane, y radial, z along-track) under the tethers' force ``(fx, fy, fz)``."""
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    out[3] = -y[0] + fx
    out[4] = 2.0 * y[5] + 3.0 * y[1] + fy
    out[5] = -2.0 * y[4] + fz


@njit(cache=True, error_model="numpy")
def slack_functions(theta, y, g, P, eta, tt, act):
    """Event functions of all tethers at state ``y``, written into ``g`` (+1 for a tension
    actuator: it has no slack/taut transitions)."""
    n_tethers = P.shape[0]
    for j in range(n_tethers):
        if act[j, 3] != 0.0:
            g[j] = 1.0
            continue
        eps, epsdot, lj, dx, dy, dz = tether_strain(theta, y, j, P, eta, tt, act)
        g[j] = slack_function(eps, epsdot, eta[j])


def servo_reel_lengths(pos, P, lam, delta):
    """Unstretched lengths of servo-held tethers: the reel length that carries tension ``lam``.

    ``L0 = |r - p_j| / (1 + lambda_j / delta_j)``; ``pos`` has shape (..., 3), ``lam`` (..., N).
    """
    dist = np.linalg.norm(np.asarray(pos)[..., None, :] - np.asarray(P), axis=-1)
    return dist / (1.0 + np.asarray(lam) / np.asarray(delta))


def jacobi_integral(Y, P, delta):
    """Jacobi-type integral per unit ``m Omega^2 L_ref^2`` along a trajectory (elastic tethers).

    ``C = |v|^2 / 2 + (x^2 - 3 y^2) / 2 + sum_j delta_j l_j0 eps_j^2 U(eps_j) / 2``: kinetic energy
    in the rotating frame plus the effective (gravity-gradient and centrifugal) potential plus the
    strain energy of Eq. (7). It is conserved when the unstretched lengths are constant and the
    tethers are undamped.
    """
    Y = np.atleast_2d(np.asarray(Y, float))
    r = Y[:, :3]
    v = Y[:, 3:6]
    l0 = Y[:, 6:]
    d = r[:, None, :] - np.asarray(P)[None, :, :]
    lj = np.linalg.norm(d, axis=-1)
    eps = lj / l0 - 1.0
    strain_energy = 0.5 * np.sum(np.asarray(delta) * l0 * np.where(eps > 0, eps, 0.0) ** 2, axis=1)
    return 0.5 * np.sum(v * v, axis=1) + 0.5 * (r[:, 0] ** 2 - 3 * r[:, 1] ** 2) + strain_energy


def pure_python(func):
    """The plain-Python version of a compiled function of this module, all the way down.

    ``func.py_func`` alone would still call the compiled helpers it references; this rebinds them
    to their own ``py_func`` so no compiled code runs (used for the benchmark baseline and to test
    the compiled core against its source).
    """
    import types

    from numba.core.registry import CPUDispatcher

    env = dict(func.py_func.__globals__)
    for name, value in list(env.items()):
        if isinstance(value, CPUDispatcher):
            env[name] = value.py_func
    code = func.py_func
    return types.FunctionType(code.__code__, env, code.__name__, code.__defaults__, code.__closure__)
