"""Spherical <-> Cartesian states and their Jacobians, compiled.

The estimator works in ``q = (alpha, gamma, l, alpha', gamma', l')`` and the core in
``y6 = (x, y, z, x', y', z')``, with ``r = l (sin g, -cos a cos g, -sin a cos g)`` (DESIGN.md,
:mod:`tethercontrol.model.kinematics`, whose numpy functions are the reference the tests compare these
with). These run once or more per filter sample, so they are compiled (numba) like the rest of
the per-sample work.
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel

__all__ = ["cartesian_jacobian", "cartesian_state", "spherical_jacobian", "spherical_state"]


@kernel
def spherical_state(y6):
    """``q`` from a Cartesian position and velocity (as :func:`kinematics.angles`)."""
    x, yy, z = y6[0], y6[1], y6[2]
    vx, vy, vz = y6[3], y6[4], y6[5]
    rho2 = yy * yy + z * z
    rho = math.sqrt(rho2)
    ell = math.sqrt(rho2 + x * x)
    q = np.empty(6)
    q[0] = math.atan2(-z, -yy)
    q[1] = math.atan2(x, rho)
    q[2] = ell
    q[3] = (yy * vz - z * vy) / rho2
    q[4] = (vx * rho - x * (yy * vy + z * vz) / rho) / (ell * ell)
    q[5] = (x * vx + yy * vy + z * vz) / ell
    return q


@kernel
def cartesian_state(q):
    """The Cartesian position and velocity of ``q`` (as :func:`kinematics.position`, ``velocity``)."""
    a, g, ell, da, dg, dl = q[0], q[1], q[2], q[3], q[4], q[5]
    sa, ca, sg, cg = math.sin(a), math.cos(a), math.sin(g), math.cos(g)
    y6 = np.empty(6)
    y6[0] = ell * sg
    y6[1] = -ell * ca * cg
    y6[2] = -ell * sa * cg
    y6[3] = dl * sg + ell * cg * dg
    y6[4] = -dl * ca * cg + ell * sa * cg * da + ell * ca * sg * dg
    y6[5] = -dl * sa * cg - ell * ca * cg * da + ell * sa * sg * dg
    return y6


@kernel
def cartesian_jacobian(q):
    """d(x, y, z, x', y', z')/d(alpha, gamma, l, alpha', gamma', l') (exact, from the kinematics).

    ``r = l u(alpha, gamma)`` gives the position block ``J``; ``v = J q'`` gives ``J`` again for
    the rates and the derivative of ``J q'`` with respect to the angles and length.
    """
    a, g, ell, da, dg, dl = q[0], q[1], q[2], q[3], q[4], q[5]
    sa, ca, sg, cg = math.sin(a), math.cos(a), math.sin(g), math.cos(g)
    T = np.zeros((6, 6))
    # J, in the position block and again in the rates' (entry by entry, into one array: this
    # runs several times a filter sample, where nested array literals would allocate each row)
    for o in (0, 3):
        T[o, o + 1] = ell * cg
        T[o, o + 2] = sg
        T[o + 1, o] = ell * sa * cg
        T[o + 1, o + 1] = ell * ca * sg
        T[o + 1, o + 2] = -ca * cg
        T[o + 2, o] = -ell * ca * cg
        T[o + 2, o + 1] = ell * sa * sg
        T[o + 2, o + 2] = -sa * cg
    # dv = d(J q')/d(alpha, gamma, l)
    T[3, 1] = dl * cg - ell * sg * dg
    T[3, 2] = cg * dg
    T[4, 0] = dl * sa * cg + ell * ca * cg * da - ell * sa * sg * dg
    T[4, 1] = dl * ca * sg - ell * sa * sg * da + ell * ca * cg * dg
    T[4, 2] = sa * cg * da + ca * sg * dg
    T[5, 0] = -dl * ca * cg + ell * sa * cg * da + ell * ca * sg * dg
    T[5, 1] = dl * sa * sg + ell * ca * sg * da + ell * sa * cg * dg
    T[5, 2] = -ca * cg * da + sa * sg * dg
    return T


@kernel
def spherical_jacobian(y6):
    """d(q)/d(Cartesian state): the inverse of :func:`cartesian_jacobian` at the state's angles.

    That matrix is ``[[J, 0], [dv, J]]``, whose inverse is ``[[Ji, 0], [-Ji dv Ji, Ji]]`` with
    ``Ji`` the 3 x 3 inverse of ``J`` by cofactors, in place of a 6 x 6 LAPACK inverse (the tests
    check the product with :func:`cartesian_jacobian`)."""
    T = cartesian_jacobian(spherical_state(y6))
    J = T[:3, :3]
    c00 = J[1, 1] * J[2, 2] - J[1, 2] * J[2, 1]
    c01 = J[1, 2] * J[2, 0] - J[1, 0] * J[2, 2]
    c02 = J[1, 0] * J[2, 1] - J[1, 1] * J[2, 0]
    det = J[0, 0] * c00 + J[0, 1] * c01 + J[0, 2] * c02
    Ji = np.empty((3, 3))
    Ji[0, 0], Ji[1, 0], Ji[2, 0] = c00 / det, c01 / det, c02 / det
    Ji[0, 1] = (J[0, 2] * J[2, 1] - J[0, 1] * J[2, 2]) / det
    Ji[1, 1] = (J[0, 0] * J[2, 2] - J[0, 2] * J[2, 0]) / det
    Ji[2, 1] = (J[0, 1] * J[2, 0] - J[0, 0] * J[2, 1]) / det
    Ji[0, 2] = (J[0, 1] * J[1, 2] - J[0, 2] * J[1, 1]) / det
    Ji[1, 2] = (J[0, 2] * J[1, 0] - J[0, 0] * J[1, 2]) / det
    Ji[2, 2] = (J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]) / det
    S = np.zeros((6, 6))
    S[:3, :3] = Ji
    S[3:, 3:] = Ji
    for i in range(3):
        for k in range(3):
            acc = 0.0
            for a in range(3):
                for b in range(3):
                    acc += Ji[i, a] * T[3 + a, b] * Ji[b, k]
            S[3 + i, k] = -acc
    return S
