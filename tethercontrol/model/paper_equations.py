"""The paper's spherical-coordinate equations of motion (Eqs. 11-15), corrected, for cross-checks.

This module is an independent formulation of the uncontrolled dynamics (constant unstretched
lengths, no generalized forces, no material damping) in the paper's generalized coordinates
pitch ``alpha``, roll ``gamma`` and distance ``l``. It imports nothing from the rest of the
package; the tests compare it with the Cartesian model of :mod:`tethercontrol.model.massless`.
Everything here is nondimensional (paper Eq. 10): lengths in units of ``L_ref``, the independent
variable is the orbit angle ``theta = Omega t`` (a prime is ``d/dtheta``), tensions and the
multipliers ``lambda_j`` in units of ``m Omega^2 L_ref``.

Derivation
----------
Position of the subsatellite (paper Eq. 1, DESIGN.md)
``r = l u``, ``u = (sin g, -cos a cos g, -sin a cos g)``; tether length to ``P_j = (a_j, b_j, c_j)``
``l_j = |r - P_j|`` (Eq. 2). Per unit ``m Omega^2 L_ref^2``, Eqs. (5)-(7) read::

    T   = 1/2 [l'^2 + l^2 (g'^2 + (a' + 1)^2 cos^2 g)]
    V   = 1/2 l^2 (1 - 3 cos^2 a cos^2 g) + sum_j 1/2 delta_j l_j0 eps_j^2 U(eps_j)
    f_j = (1 + eps_j) l_j0 - l_j(a, g, l) = 0                                   (Eq. 4)

With Eq. (8), ``d/dtheta dT/dq' - dT/dq + dV/dq = sum_j lambda_j df_j/dq`` and constant
``l_j0``:

* ``q = eps_i``: ``delta_i l_i0 eps_i U(eps_i) = lambda_i l_i0``, so
  ``lambda_i = delta_i eps_i U(eps_i)`` (Eq. 14 without its control sum): the multiplier is the
  tether tension.
* ``df_j/dq = -dl_j/dq`` with ``dl_j/da = l cos g (c_j cos a - b_j sin a) / l_j``,
  ``dl_j/dg = -l (a_j cos g + b_j cos a sin g + c_j sin a sin g) / l_j`` and
  ``dl_j/dl = (l - a_j sin g + b_j cos a cos g + c_j sin a cos g) / l_j``.
* ``q = alpha`` (divided by ``l^2 cos^2 g``), ``q = gamma`` (divided by ``l^2``), ``q = l``::

    a'' + 2 (a' + 1) (l'/l - g' tan g) + 3 sin a cos a
        = sum_j lambda_j (b_j sin a - c_j cos a) / (l l_j cos g)                     (11)
    g'' + 2 g' l'/l + [(a' + 1)^2 + 3 cos^2 a] sin g cos g
        = sum_j lambda_j (a_j cos g + b_j cos a sin g + c_j sin a sin g) / (l l_j)    (12)
    l'' + [1 - 3 cos^2 a cos^2 g - (a' + 1)^2 cos^2 g - g'^2] l
        = -sum_j lambda_j (l - a_j sin g + b_j cos a cos g + c_j sin a cos g) / l_j   (13)

  with ``eps_j = l_j / l_j0 - 1`` (Eq. 15).

Typesetting errors found in the paper
-------------------------------------
1. Eq. (11), multiplier sum: printed ``lambda_j (b_j sin a - c_j cos a) / (l_j cos g)``,
   correct ``lambda_j (b_j sin a - c_j cos a) / (l l_j cos g)`` (a factor ``1/l`` is missing).
   Evidence: the generalized force ``lambda_j l cos g (b_j sin a - c_j cos a) / l_j`` carries one
   factor ``l`` from ``dl_j/dalpha`` while the equation is divided by ``l^2 cos^2 g``; the
   printed term is not invariant under a change of ``L_ref`` (it scales as ``1/L_ref`` while
   ``alpha''`` does not); and mapped to Cartesian coordinates it disagrees with the
   Hill-equation model unless ``l = 1`` (tests/test_spherical.py).
2. Eq. (12), multiplier sum: printed
   ``lambda_j (a_j cos g + b_j cos a sin g + c_j sin a sin g) / l_j``, correct
   ``lambda_j (a_j cos g + b_j cos a sin g + c_j sin a sin g) / (l l_j)``; same evidence.
   Because the paper takes ``L_ref`` as the initial unstretched ``L``, ``l`` stays within the
   tether strain of 1 in its constant-length runs and both slips are then invisible; they matter
   during retrieval (Eq. 17), where ``l`` falls well below 1.
3. Eq. (15) writes the offsets with tildes (``a~_j``); they are the barred ``a_j / L_ref`` of the
   list below Eq. (13) (notation only).

Every other printed term of Eqs. (11)-(14) agrees with the derivation: the Coriolis and
gravity-gradient terms of (11)-(13), the multiplier sum of (13), the control sums
``[lambda_j (1 + eps_j) - delta_j eps_j^2 U / 2] dl_j0/dq`` with their ``1/(l^2 cos^2 g)``,
``1/l^2`` and ``1`` factors, and Eq. (14). In the single-tether limit (all offsets zero) the
multiplier sums of (11) and (12) vanish in both forms and (13) gives the static tension
``sum_j lambda_j = 3 l``, the paper's ``3 m Omega^2 L``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "cartesian_acceleration_from_spherical",
    "spherical_derivative",
    "strains_and_multipliers",
    "tether_lengths",
]


def tether_lengths(alpha, gamma, length, P):
    """Tether lengths ``l_j`` from the paper's Eq. (2) (nondimensional).

    Parameters
    ----------
    alpha, gamma : float
        Pitch and roll [rad].
    length : float
        Distance ``l`` of the subsatellite from the orbiter's centre of mass [L_ref].
    P : array_like, shape (N, 3)
        Attachment points ``(a_j, b_j, c_j)`` [L_ref].

    Returns
    -------
    ndarray, shape (N,)
        ``l_j`` [L_ref].
    """
    P = np.asarray(P, float)
    a, b, c = P[:, 0], P[:, 1], P[:, 2]
    sa, ca = np.sin(alpha), np.cos(alpha)
    sg, cg = np.sin(gamma), np.cos(gamma)
    ell = length
    return np.sqrt(
        ell * ell + a * a + b * b + c * c
        - 2.0 * a * ell * sg + 2.0 * b * ell * ca * cg + 2.0 * c * ell * sa * cg
    )


def strains_and_multipliers(q, l0, P, delta):
    """Strains (Eq. 15) and multipliers ``lambda_j = delta_j eps_j U(eps_j)`` (Eq. 14).

    Parameters
    ----------
    q : array_like, shape (>= 3,)
        ``[alpha, gamma, l, ...]`` (angles [rad], ``l`` [L_ref]).
    l0 : array_like, shape (N,)
        Unstretched lengths ``l_j0`` [L_ref].
    P : array_like, shape (N, 3)
        Attachment points [L_ref].
    delta : array_like, shape (N,)
        ``delta_j = E_j A_j / (m Omega^2 L_ref)`` [-].

    Returns
    -------
    lj, eps, lam : ndarray, shape (N,)
        Tether lengths [L_ref], strains [-], multipliers (tensions) [m Omega^2 L_ref].
    """
    lj = tether_lengths(q[0], q[1], q[2], P)
    eps = lj / np.asarray(l0, float) - 1.0
    lam = np.where(eps > 0.0, np.asarray(delta, float) * eps, 0.0)
    return lj, eps, lam


def spherical_derivative(q, l0, P, delta, *, as_printed=False):
    """Right-hand side ``q'`` of the corrected Eqs. (11)-(13) (uncontrolled, undamped).

    Parameters
    ----------
    q : array_like, shape (6,)
        ``[alpha, gamma, l, alpha', gamma', l']``: pitch and roll [rad], distance [L_ref] and
        their derivatives with respect to the orbit angle ``theta`` [1/rad].
    l0 : array_like, shape (N,)
        Unstretched tether lengths ``l_j0`` [L_ref], constant.
    P : array_like, shape (N, 3)
        Attachment points ``(a_j, b_j, c_j)`` [L_ref].
    delta : array_like, shape (N,)
        Nondimensional axial stiffnesses ``E_j A_j / (m Omega^2 L_ref)`` [-].
    as_printed : bool
        If True, use the multiplier sums of Eqs. (11) and (12) exactly as printed in the paper
        (without the factor ``1/l``); only for demonstrating the typesetting error.

    Returns
    -------
    ndarray, shape (6,)
        ``[alpha', gamma', l', alpha'', gamma'', l'']``.
    """
    q = np.asarray(q, float)
    al, ga, ell, da, dg, dl = q
    P = np.asarray(P, float)
    a, b, c = P[:, 0], P[:, 1], P[:, 2]
    lj, _, lam = strains_and_multipliers(q, l0, P, delta)
    sa, ca = np.sin(al), np.cos(al)
    sg, cg = np.sin(ga), np.cos(ga)
    w = da + 1.0  # inertial pitch rate in units of Omega
    # the printed Eqs. (11), (12) lack the 1/l of the corrected ones
    scale = 1.0 if as_printed else 1.0 / ell

    dda = (
        -2.0 * w * (dl / ell - dg * sg / cg)
        - 3.0 * sa * ca
        + scale * np.sum(lam * (b * sa - c * ca) / lj) / cg
    )  # Eq. (11), corrected
    ddg = (
        -2.0 * dg * dl / ell
        - (w * w + 3.0 * ca * ca) * sg * cg
        + scale * np.sum(lam * (a * cg + b * ca * sg + c * sa * sg) / lj)
    )  # Eq. (12), corrected
    ddl = (
        -(1.0 - 3.0 * ca * ca * cg * cg - w * w * cg * cg - dg * dg) * ell
        - np.sum(lam * (ell - a * sg + b * ca * cg + c * sa * cg) / lj)
    )  # Eq. (13), as printed (correct)
    return np.array([da, dg, dl, dda, ddg, ddl])


def cartesian_acceleration_from_spherical(q, qdd):
    """Cartesian position, velocity and acceleration in the rotating orbital frame.

    With ``r = l u(alpha, gamma)``, ``u = (sin g, -cos a cos g, -sin a cos g)``, the chain rule
    gives ``r' = l' u + l (u_a a' + u_g g')`` and
    ``r'' = l'' u + 2 l' (u_a a' + u_g g')
    + l (u_a a'' + u_g g'' + u_aa a'^2 + 2 u_ag a' g' + u_gg g'^2)``.

    Parameters
    ----------
    q : array_like, shape (6,)
        ``[alpha, gamma, l, alpha', gamma', l']`` (rad, L_ref, per rad of orbit angle).
    qdd : array_like, shape (3,)
        ``[alpha'', gamma'', l'']``; a full ``q'`` of shape (6,) is accepted too (its last three
        entries are used).

    Returns
    -------
    pos, vel, acc : ndarray, shape (3,)
        ``r`` [L_ref], ``r'`` [L_ref/rad], ``r''`` [L_ref/rad^2] relative to the rotating frame.
    """
    al, ga, ell, da, dg, dl = np.asarray(q, float)
    qdd = np.asarray(qdd, float)
    dda, ddg, ddl = qdd[-3:]
    sa, ca = np.sin(al), np.cos(al)
    sg, cg = np.sin(ga), np.cos(ga)
    u = np.array([sg, -ca * cg, -sa * cg])
    u_a = np.array([0.0, sa * cg, -ca * cg])
    u_g = np.array([cg, ca * sg, sa * sg])
    u_aa = np.array([0.0, ca * cg, sa * cg])
    u_ag = np.array([0.0, -sa * sg, ca * sg])
    u_gg = np.array([-sg, ca * cg, sa * cg])
    du = u_a * da + u_g * dg
    pos = ell * u
    vel = dl * u + ell * du
    acc = (
        ddl * u
        + 2.0 * dl * du
        + ell * (u_a * dda + u_g * ddg + u_aa * da * da + 2.0 * u_ag * da * dg + u_gg * dg * dg)
    )
    return pos, vel, acc
