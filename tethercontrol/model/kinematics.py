"""Kinematics: pitch/roll/length <-> Cartesian position in the rotating orbital frame.

The subsatellite's position relative to the orbiter's centre of mass is (DESIGN.md, paper Eq. 1)::

    r = l * (sin(gamma), -cos(alpha) cos(gamma), -sin(alpha) cos(gamma))

(the distance to an attachment point, the paper's Eq. 2, is ``|r - P_j|`` in the Cartesian core and
is written out in the paper's form in :mod:`tethercontrol.model.paper_equations`).
All functions work on nondimensional or SI lengths alike and broadcast over leading axes.
"""

from __future__ import annotations

import numpy as np

__all__ = ["position", "velocity", "angles"]


def position(alpha, gamma, length):
    """Cartesian position ``(x, y, z)`` for pitch ``alpha``, roll ``gamma`` [rad], distance ``length``."""
    alpha, gamma, length = np.broadcast_arrays(*(np.asarray(v, float) for v in (alpha, gamma, length)))
    cg = np.cos(gamma)
    return np.stack(
        [length * np.sin(gamma), -length * np.cos(alpha) * cg, -length * np.sin(alpha) * cg], axis=-1
    )


def velocity(alpha, gamma, length, alpha_rate, gamma_rate, length_rate):
    """Velocity in the rotating frame from angle and length rates (same time unit as the rates)."""
    a, g, ell, da, dg, dl = np.broadcast_arrays(
        *(np.asarray(v, float) for v in (alpha, gamma, length, alpha_rate, gamma_rate, length_rate))
    )
    sa, ca, sg, cg = np.sin(a), np.cos(a), np.sin(g), np.cos(g)
    vx = dl * sg + ell * cg * dg
    vy = -dl * ca * cg + ell * sa * cg * da + ell * ca * sg * dg
    vz = -dl * sa * cg - ell * ca * cg * da + ell * sa * sg * dg
    return np.stack([vx, vy, vz], axis=-1)


def angles(pos, vel=None):
    """Pitch, roll and distance (and their rates, if ``vel`` is given) from Cartesian states.

    Parameters
    ----------
    pos, vel : array_like, shape (..., 3)
        Position and velocity in the rotating orbital frame.

    Returns
    -------
    alpha, gamma, length[, alpha_rate, gamma_rate, length_rate]
        Pitch in (-pi, pi] (unwrap a time series with :func:`numpy.unwrap`), roll in
        [-pi/2, pi/2]; rates in the time unit of ``vel``.
    """
    pos = np.asarray(pos, float)
    x, y, z = pos[..., 0], pos[..., 1], pos[..., 2]
    rho2 = y * y + z * z
    rho = np.sqrt(rho2)
    length = np.sqrt(rho2 + x * x)
    alpha = np.arctan2(-z, -y)
    gamma = np.arctan2(x, rho)
    if vel is None:
        return alpha, gamma, length
    vel = np.asarray(vel, float)
    vx, vy, vz = vel[..., 0], vel[..., 1], vel[..., 2]
    length_rate = (x * vx + y * vy + z * vz) / length
    alpha_rate = (y * vz - z * vy) / rho2
    rho_rate = (y * vy + z * vz) / rho
    gamma_rate = (vx * rho - x * rho_rate) / (length * length)
    return alpha, gamma, length, alpha_rate, gamma_rate, length_rate
