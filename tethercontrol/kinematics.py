"""Kinematics: pitch/roll/length <-> Cartesian position in the rotating orbital frame.

The subsatellite's position relative to the orbiter's centre of mass is (DESIGN.md, paper Eq. 1)::

    r = l * (sin(gamma), -cos(alpha) cos(gamma), -sin(alpha) cos(gamma))

and the distance to an attachment point ``P_j = (a_j, b_j, c_j)`` is the paper's Eq. (2).
All functions work on nondimensional or SI lengths alike and broadcast over leading axes.
"""

from __future__ import annotations

import numpy as np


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


def tether_lengths(alpha, gamma, length, attachments):
    """Distances from each attachment point to the subsatellite, the paper's Eq. (2).

    Parameters
    ----------
    alpha, gamma : array_like
        Pitch and roll [rad].
    length : array_like
        Distance ``L`` from the orbiter's centre of mass.
    attachments : array_like, shape (N, 3)
        Attachment points ``(a_j, b_j, c_j)`` in the same length unit.

    Returns
    -------
    ndarray, shape (..., N)
    """
    p = np.asarray(attachments, float)
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    al = np.asarray(alpha, float)[..., None]
    ga = np.asarray(gamma, float)[..., None]
    ell = np.asarray(length, float)[..., None]
    sq = (
        ell**2
        + a**2
        + b**2
        + c**2
        - 2 * a * ell * np.sin(ga)
        + 2 * b * ell * np.cos(al) * np.cos(ga)
        + 2 * c * ell * np.sin(al) * np.cos(ga)
    )
    return np.sqrt(sq)
