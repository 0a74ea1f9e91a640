"""Equations of motion of massless tethers, nondimensional, in the rotating orbital frame.

Derivation (independent of the paper's spherical Eqs. 11-14, which
:mod:`tethercontrol.model.paper_equations` implements for cross-checking). The frame rotates at
``Omega`` about x0 (orbit normal). With the paper's kinetic energy (Eq. 5) and the
gravity-gradient potential (Eq. 6), ``K - V_g = m/2 |v + w x r|^2 - m Omega^2/2 (r^2 - 3 y^2)``,
the Euler-Lagrange equations in ``(x, y, z)`` are the Hill-Clohessy-Wiltshire equations with the
quadratic gravity-gradient field. In units of ``L_ref`` and of ``theta = Omega t``::

    x'' = -x                 + f_x
    y'' =  2 z' + 3 y        + f_y
    z'' = -2 y'              + f_z

with the tether force per unit ``m Omega^2 L_ref`` ``f = -sum_j lambda_j (r - p_j) / l_j``
(:mod:`tethercontrol.model.tension`: the paper's unilateral law ``U(eps)``, Eq. 3 and 7, with
optional Kelvin-Voigt damping), plus the air's drag where the case has an atmosphere
(:mod:`tethercontrol.model.drag`). There is no singularity at gamma = +-90 deg. The unstretched
lengths are states as well, ``l_j0' = -K_j l_j0 + u_j(theta)``; a tether on a tension servo has
no slack events and its unstretched-length state is not used.

State vector ``y = [x, y, z, x', y', z', l_10, ..., l_N0]``; the parameters are a
:class:`~tethercontrol.model.records.Model` and an actuator table.
"""

from __future__ import annotations

import numpy as np

from ..compiled import kernel
from .drag import drag_force
from .orbit import eccentric_acceleration, frame_terms
from .tension import reel_rate, slack_function, tether_strain, tether_tension
from .winch import winch_derivative

__all__ = ["eccentric_motion", "jacobi_integral", "orbital_motion", "slack_functions",
           "state_derivative"]


@kernel
def state_derivative(theta, y, out, model, act):
    """Right-hand side ``y' = f(theta, y)``, written into ``out``."""
    if model[0]["w_base"] != 0:  # (winches: has_winch)
        _with_winches(theta, y, out, model, act)
        return
    n_tethers = model.size
    fx = 0.0
    fy = 0.0
    fz = 0.0
    for j in range(n_tethers):
        lam, eps, lj, dx, dy, dz = tether_tension(theta, y, j, model, act)
        if lam != 0.0:
            s = lam / lj
            fx -= s * dx
            fy -= s * dy
            fz -= s * dz
        out[6 + j] = 0.0 if act[j, 3] != 0.0 else reel_rate(theta, j, y, model, act)
    if model[0]["drag"] != 0:
        gx, gy, gz = drag_force(theta, y, model, act)
        fx += gx
        fy += gy
        fz += gz
    if model[0]["ecc"] == 0.0:
        orbital_motion(y, fx, fy, fz, out)
    else:
        eccentric_motion(theta, y, fx, fy, fz, out, model)


@kernel
def _with_winches(theta, y, out, model, act):
    """:func:`state_derivative` of a model with winches (:mod:`tethercontrol.model.winch`)."""
    n_tethers = model.size
    fx = fy = fz = 0.0
    drum = np.empty((n_tethers, 2))  # (the tensions and the tethers' lengths at the drums)
    for j in range(n_tethers):
        lam, eps, lj, dx, dy, dz = tether_tension(theta, y, j, model, act)
        if lam != 0.0:
            s = lam / lj
            fx -= s * dx
            fy -= s * dy
            fz -= s * dz
        out[6 + j] = 0.0 if act[j, 3] != 0.0 else reel_rate(theta, j, y, model, act)
        drum[j, 0] = lam
        drum[j, 1] = lj
    winch_derivative(theta, y, drum, out, model, act)
    _motion(theta, y, fx, fy, fz, out, model, act)


@kernel
def _motion(theta, y, fx, fy, fz, out, model, act):
    """``out[:6]`` under the tethers' force ``f``, the air's drag added where there is air."""
    if model[0]["drag"] != 0:
        gx, gy, gz = drag_force(theta, y, model, act)
        fx += gx
        fy += gy
        fz += gz
    if model[0]["ecc"] == 0.0:
        orbital_motion(y, fx, fy, fz, out)
    else:
        eccentric_motion(theta, y, fx, fy, fz, out, model)


@kernel
def orbital_motion(y, fx, fy, fz, out):
    """``out[:6]``: the position's rates and the accelerations of Hill's equations (x out of
    the orbital plane, y radial, z along-track) under the tethers' force ``(fx, fy, fz)``."""
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    out[3] = -y[0] + fx
    out[4] = 2.0 * y[5] + 3.0 * y[1] + fy
    out[5] = -2.0 * y[4] + fz


@kernel
def eccentric_motion(theta, y, fx, fy, fz, out, model):
    """:func:`orbital_motion` on an eccentric orbit (:mod:`tethercontrol.model.orbit`)."""
    terms = frame_terms(theta, model[0]["ecc"], model[0]["m0"])
    ax, ay, az = eccentric_acceleration(terms, y[0], y[1], y[2], y[3], y[4], y[5])
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    out[3] = ax + fx
    out[4] = ay + fy
    out[5] = az + fz


@kernel
def slack_functions(theta, y, g, model, act):
    """Event functions of all tethers at state ``y``, written into ``g`` (+1 for a tension
    actuator: it has no slack/taut transitions)."""
    for j in range(model.size):
        if act[j, 3] != 0.0:
            g[j] = 1.0
            continue
        eps, epsdot, lj, dx, dy, dz = tether_strain(theta, y, j, model, act)
        g[j] = slack_function(eps, epsdot, model[j]["eta"])


def jacobi_integral(Y, P, delta):
    """Jacobi-type integral per unit ``m Omega^2 L_ref^2`` along a trajectory (elastic tethers).

    ``C = |v|^2 / 2 + (x^2 - 3 y^2) / 2 + sum_j delta_j l_j0 eps_j^2 U(eps_j) / 2``: kinetic
    energy in the rotating frame plus the effective (gravity-gradient and centrifugal)
    potential plus the strain energy of Eq. (7). It is conserved when the unstretched lengths
    are constant and the tethers are undamped.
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
