"""One tether's strain and tension, compiled: the paper's unilateral law and the reel.

A massless tether ``j`` (paper Eq. 3) has the strain ``eps_j = l_j / l_j0 - 1`` with
``l_j = |r - p_j|`` and the nondimensional tension ``lambda_j = delta_j max(0, eps_j +
eta_j eps_j')`` for ``eps_j > 0`` and 0 otherwise: the paper's ``U(eps)`` (a tether can only
pull) with an optional Kelvin-Voigt damping term. A tether on an ideal tension servo pulls with
the servo's tension whatever its strain. Its unstretched length moves as
``l_j0' = -K_j l_j0 + u_j(theta)``: the exponential program (Eq. 17) plus the reel-rate input of
the actuator table (:mod:`tethercontrol.model.records`).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel

__all__ = ["actuator_tension", "reel_rate", "servo_reel_lengths", "slack_function",
           "tension_law", "tether_strain", "tether_tension", "unclipped_tensions"]


@kernel
def reel_rate(theta, j, y, model, act):
    """``dl_j0/dtheta`` at ``theta``: exponential program plus the (ramped) reel-rate input."""
    return -model[j]["kreel"] * y[6 + j] + act[j, 0] + act[j, 1] * (theta - act[j, 2])


@kernel
def actuator_tension(theta, j, act):
    """Delivered tension of a tension-actuated tether (first-order lag towards the command)."""
    tau = act[j, 6]
    if tau > 0.0:
        return act[j, 4] + (act[j, 5] - act[j, 4]) * math.exp(-(theta - act[j, 2]) / tau)
    return act[j, 4]


@kernel
def tether_strain(theta, y, j, model, act):
    """Strain, strain rate and length of tether ``j`` at state ``y``.

    Returns ``(eps, eps_dot, l_j, dx, dy, dz)`` with ``(dx, dy, dz) = r - p_j``.
    """
    p = model[j]["P"]
    dx = y[0] - p[0]
    dy = y[1] - p[1]
    dz = y[2] - p[2]
    lj = math.sqrt(dx * dx + dy * dy + dz * dz)
    l0 = y[6 + j]
    eps = lj / l0 - 1.0
    if model[j]["eta"] > 0.0:
        ljdot = (dx * y[3] + dy * y[4] + dz * y[5]) / lj
        l0dot = reel_rate(theta, j, y, model, act)  # (damped tethers are not put on winches)
        epsdot = ljdot / l0 - lj * l0dot / (l0 * l0)
    else:
        epsdot = 0.0
    return eps, epsdot, lj, dx, dy, dz


@kernel
def tension_law(eps, epsdot, delta_j, eta_j):
    """Nondimensional tension of one tether: unilateral, elastic plus Kelvin-Voigt damping."""
    if eps <= 0.0:
        return 0.0
    s = eps + eta_j * epsdot
    if s <= 0.0:
        return 0.0
    return delta_j * s


@kernel
def slack_function(eps, epsdot, eta_j):
    """Continuous function that is > 0 exactly when the tether carries load.

    ``min(eps, eps + eta eps')``; its zeros are the slack/taut transitions the integrator
    locates.
    """
    s = eps + eta_j * epsdot
    return eps if eps < s else s


@kernel
def tether_tension(theta, y, j, model, act):
    """Nondimensional tension of tether ``j``, its strain, length and ``r - p_j``."""
    eps, epsdot, lj, dx, dy, dz = tether_strain(theta, y, j, model, act)
    if act[j, 3] != 0.0:
        lam = actuator_tension(theta, j, act)
    else:
        lam = tension_law(eps, epsdot, model[j]["delta"], model[j]["eta"])
    return lam, eps, lj, dx, dy, dz


@kernel
def unclipped_tensions(theta, y, model, act):
    """Each tether's tension before the unilateral clip, ``s_j = delta (eps + eta eps')``
    (negative when slack), and its slope ``d s_j / d(r, v)`` (N x 6), the taut branch's formula
    continued through zero strain (:mod:`tethercontrol.model.jacobians`). The estimator's
    censored tension model reads them."""
    n = model.size
    s = np.empty(n)
    C = np.zeros((n, 6))
    for j in range(n):
        eps, epsdot, lj, dx, dy, dz = tether_strain(theta, y, j, model, act)
        delta, eta = model[j]["delta"], model[j]["eta"]
        s[j] = delta * (eps + eta * epsdot)
        l0 = y[6 + j]
        e = (dx / lj, dy / lj, dz / lj)
        l0dot = reel_rate(theta, j, y, model, act)
        ev = e[0] * y[3] + e[1] * y[4] + e[2] * y[5]
        for b in range(3):
            depsdot = (y[3 + b] - e[b] * ev) / (lj * l0) - e[b] * l0dot / (l0 * l0)
            C[j, b] = delta * (e[b] / l0 + eta * depsdot)
            C[j, 3 + b] = delta * eta * e[b] / l0
    return s, C


def servo_reel_lengths(pos, P, lam, delta):
    """Unstretched lengths of servo-held tethers: the reel length that carries tension ``lam``.

    ``L0 = |r - p_j| / (1 + lambda_j / delta_j)``; ``pos`` has shape (..., 3), ``lam`` (..., N).
    """
    dist = np.linalg.norm(np.asarray(pos)[..., None, :] - np.asarray(P), axis=-1)
    return dist / (1.0 + np.asarray(lam) / np.asarray(delta))
