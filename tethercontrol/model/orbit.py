"""The orbital frame on an eccentric orbit: its rate, its angular acceleration and the gravity
gradient, as functions of the mean anomaly (compiled).

The frame follows the orbiter's orbit: ``x0`` along the orbit normal, ``y0`` up (radial),
``z0`` along the flight. With ``theta = n t`` (``n`` the mean motion) as the independent
variable, the linearized-gravity relative motion (Lawden; Tschauner and Hempel, in the time
domain) of a point under a force ``f`` per unit mass is::

    x'' = -k x + f_x
    y'' =  2 w z' + w' z + (w^2 + 2 k) y + f_y
    z'' = -2 w y' - w' y + (w^2 - k) z + f_z

with the frame's rate ``w = nu' = (1 + e cos nu)^2 / (1 - e^2)^(3/2)``, its derivative
``w' = -2 e sin nu (1 + e cos nu)^3 / (1 - e^2)^3`` and the gravity gradient
``k = mu / (R^3 n^2) = (1 + e cos nu)^3 / (1 - e^2)^3`` (all per ``n`` or ``n^2``), ``nu`` the
true anomaly. At ``e = 0``, ``w = k = 1`` and ``w' = 0``: Hill's equations, which the model
then runs as it always has (:func:`tethercontrol.model.massless.orbital_motion`, to the bit).

The orbit's eccentricity and the mean anomaly at ``theta = 0`` are in every tether's record
(``ecc``, ``m0``: :mod:`tethercontrol.model.records`), the same in each.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel

__all__ = ["eccentric_acceleration", "frame_terms", "true_anomalies", "true_anomaly"]


@kernel
def true_anomaly(mean, ecc):
    """The true anomaly [rad] at mean anomaly ``mean`` [rad] on an orbit of eccentricity ``ecc``
    (Kepler's equation ``E - e sin E = M`` by Newton's method, from ``E = M + e sin M``),
    continuous: it advances by 2 pi each orbit as ``mean`` does."""
    turns = math.floor((mean + math.pi) / (2.0 * math.pi))
    m = mean - 2.0 * math.pi * turns  # in [-pi, pi)
    E = m + ecc * math.sin(m)
    for _ in range(50):
        step = (E - ecc * math.sin(E) - m) / (1.0 - ecc * math.cos(E))
        E -= step
        if abs(step) <= 1e-15 * (1.0 + abs(E)):
            break
    nu = 2.0 * math.atan2(math.sqrt(1.0 + ecc) * math.sin(0.5 * E),
                          math.sqrt(1.0 - ecc) * math.cos(0.5 * E))
    return nu + 2.0 * math.pi * turns


@kernel
def true_anomalies(theta, ecc, m0):
    """:func:`true_anomaly` at each orbit angle of the array ``theta`` (mean anomaly ``theta +
    m0``)."""
    out = np.empty(theta.size)
    for i in range(theta.size):
        out[i] = true_anomaly(theta[i] + m0, ecc)
    return out


@kernel
def frame_terms(theta, ecc, m0):
    """``(w, w', k)`` of the module docstring at orbit angle (mean anomaly from the start)
    ``theta``."""
    nu = true_anomaly(theta + m0, ecc)
    q = 1.0 - ecc * ecc
    c = 1.0 + ecc * math.cos(nu)
    w = c * c / (q * math.sqrt(q))
    k = c * c * c / (q * q * q)
    dw = -2.0 * ecc * math.sin(nu) * k
    return w, dw, k


@kernel
def eccentric_acceleration(terms, px, py, pz, vx, vy, vz):
    """The frame's part of a point's acceleration at position ``p`` and velocity ``v``, with
    ``terms = (w, w', k)`` (:func:`frame_terms`); the force per unit mass is added by the
    caller."""
    w, dw, k = terms
    ax = -k * px
    ay = 2.0 * w * vz + dw * pz + (w * w + 2.0 * k) * py
    az = -2.0 * w * vy - dw * py + (w * w - k) * pz
    return ax, ay, az
