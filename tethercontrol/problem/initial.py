"""The initial state's statics: the rest length of a massless case, and the beads at rest.

Both solve a force balance at a fixed attitude: :func:`equilibrium_length_m` the distance at
which the tethers carry the radial load (``initial.length_m = "equilibrium"``), and
:func:`static_beads` the beads' and the subsatellite's rest positions of a tether with mass.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..errors import ConfigurationError
from ..model import beads, kinematics
from .parameters import System

__all__ = ["equilibrium_length_m", "initial_beads", "static_beads"]


def equilibrium_length_m(
    system: System,
    alpha_rad: float = 0.0,
    gamma_rad: float = 0.0,
    alpha_dtheta: float = 0.0,
    gamma_dtheta: float = 0.0,
) -> float:
    """Distance ``L`` [m] at which the tethers balance the radial load, at a fixed attitude.

    Solves, along the line of sight ``u(alpha, gamma)`` and with the initial unstretched lengths,
    ``l [(1 + alpha')^2 cos^2 gamma + gamma'^2 + 3 cos^2 alpha cos^2 gamma - 1] = sum_j lambda_j
    (r - p_j).u / l_j`` (the paper's Eq. (13) with ``l'' = 0``) for ``l`` with Brent's method.
    With the rates at their default 0 this is the static stretch (used for
    ``initial.length_m = "equilibrium"``); at ``alpha = gamma = 0`` with a single tether it gives
    the paper's steady-state tension ``3 m Omega^2 L``. Passing the initial rates gives the
    length that also carries their centrifugal load, which starts the run without exciting the
    longitudinal elastic mode. The tethers are taken as massless.

    Parameters
    ----------
    system : System
        The case; its tethers' unstretched lengths at ``theta = 0`` and stiffnesses are used.
    alpha_rad, gamma_rad : float, optional
        Pitch and roll of the line of sight [rad]; default 0 (the local vertical).
    alpha_dtheta, gamma_dtheta : float, optional
        Pitch and roll rates in units of the orbital rate; default 0.

    Returns
    -------
    float
        The distance ``L`` of the subsatellite from the orbiter's centre of mass [m].

    Raises
    ------
    ConfigurationError
        If the attitude and rates give no outward load (the gravity-gradient and centrifugal
        field there does not pull the subsatellite away from the orbiter), so that no static
        length exists.
    """
    try:
        key = (system, float(alpha_rad), float(gamma_rad), float(alpha_dtheta), float(gamma_dtheta))
        hash(key)
    except TypeError:  # (a case with an unhashable part: solved every time)
        return _equilibrium_length_m(system, alpha_rad, gamma_rad, alpha_dtheta, gamma_dtheta)
    if key not in _LENGTHS:
        if len(_LENGTHS) >= 64:
            _LENGTHS.pop(next(iter(_LENGTHS)))
        _LENGTHS[key] = _equilibrium_length_m(*key)
    return _LENGTHS[key]


#: solved rest lengths by case and attitude: a run builds its problem up to four times (the
#: design's linearizations, its equilibrium and the run), each needing the same Brent search
_LENGTHS: dict = {}


def _equilibrium_length_m(system, alpha_rad, gamma_rad, alpha_dtheta, gamma_dtheta):
    """:func:`equilibrium_length_m`, solved."""
    sc = system.scaling
    P = sc.length(np.array([t.attachment_m for t in system.tethers]))
    delta = sc.force(np.array([t.axial_stiffness_n for t in system.tethers]))
    l0 = sc.length(np.array([t.length_m for t in system.tethers]))
    u = kinematics.position(alpha_rad, gamma_rad, 1.0)
    cg2 = math.cos(gamma_rad) ** 2
    field_coeff = ((1.0 + alpha_dtheta) ** 2 * cg2 + gamma_dtheta**2
                   + 3.0 * math.cos(alpha_rad) ** 2 * cg2 - 1.0)
    if field_coeff <= 0.0:
        raise ConfigurationError(
            f"initial attitude alpha={alpha_rad!r}, gamma={gamma_rad!r} rad has no static length: "
            "the gravity-gradient force there does not pull the subsatellite away from the orbiter"
        )

    def residual(ell):
        r = ell * u
        d = r[None, :] - P
        lj = np.linalg.norm(d, axis=1)
        eps = lj / l0 - 1.0
        lam = np.where(eps > 0.0, delta * eps, 0.0)
        return ell * field_coeff - np.sum(lam * (d @ u) / lj)

    lo = 1e-9
    hi = float(np.max(l0) + np.max(np.linalg.norm(P, axis=1)))
    for _ in range(200):
        if residual(hi) < 0.0:
            break
        hi *= 2.0
    else:  # pragma: no cover - field_coeff > 0 guarantees a bracket
        raise ConfigurationError("no static length found: the tethers never balance the field")
    ell = brentq(residual, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500)
    return float(sc.length_m(ell))


def initial_beads(y0, model, act, equilibrium: bool) -> np.ndarray:
    """The massless initial state ``y0`` with the beads added (:mod:`tethercontrol.model.beads`).

    Straight: each tether's beads evenly along the chord from its attachment to the subsatellite,
    moving with it in proportion to their distance from the attachment. ``equilibrium``: the beads
    at rest where their forces balance, and the subsatellite moved along its line of sight to
    where its own radial force balances (with the tether's weight, the upper segments stretch
    more than the massless tether): the static equilibrium at the initial attitude, solved with
    :func:`static_beads`."""
    P = model["P"]
    pos, vel = beads.bead_slices(model)
    y = np.concatenate([y0, np.zeros(6 * pos.shape[0])])
    r, v = y0[:3], y0[3:6]
    for j in range(P.shape[0]):
        nj, first = int(model[j]["beads"]), int(model[j]["first"])
        f = (np.arange(1, nj + 1) / (nj + 1))[:, None]
        y[pos[first:first + nj]] = P[j] + f * (r - P[j])
        y[vel[first:first + nj]] = f * v
    if not equilibrium:
        return y
    moving = y[vel.ravel()].copy()
    rest, message = static_beads(y, model, act, line=r / np.linalg.norm(r))
    if rest is None:
        raise ConfigurationError(
            f"no static equilibrium of the beaded tethers found from the initial state "
            f"({message}); give initial.length_m as a number to start them straight")
    rest[3:6] = v  # the initial rates, as in the massless start, the beads moving along
    rest[vel.ravel()] = moving
    return rest


def static_beads(y, model, act, line=None):
    """The beaded state ``y`` at rest with every force balanced, from ``y``'s positions.

    The beads and the subsatellite move to where their forces balance: the subsatellite freely,
    or, given the unit vector ``line``, along it only (its radial force balanced, its attitude
    kept). Solved with :func:`scipy.optimize.root` on the compiled right-hand side, the residual
    being each node's force (acceleration times mass; along ``line``, the subsatellite's radial
    acceleration).

    Returns
    -------
    (y_rest, message)
        ``y_rest`` with zero velocities, or None if no balance is found (``message`` says why).
    """
    from scipy.optimize import root

    pos, vel = beads.bead_slices(model)
    y = y.copy()
    y[3:6] = 0.0
    y[vel.ravel()] = 0.0
    mass = beads.bead_masses(y, model)
    acc = np.concatenate([np.arange(3, 6), vel.ravel()])
    out = np.empty_like(y)

    def place(x):
        yy = y.copy()
        yy[:3] = x[:3] if line is None else y[:3] + x[0] * line
        yy[pos.ravel()] = x[3 if line is None else 1:]
        return yy

    def residual(x):
        beads.bead_derivative(0.0, place(x), out, model, act)
        f = out[acc] * mass
        # (along a line, the subsatellite's radial acceleration: the scaling the solve started with)
        return f if line is None else np.concatenate([[out[3:6] @ line], f[3:]])

    x0 = np.concatenate([y[:3] if line is None else [0.0], y[pos.ravel()]])
    sol = root(residual, x0, method="hybr", options={"xtol": 1e-13})
    # (hybr may stop on "no further improvement" at round-off: the residual force decides)
    if np.max(np.abs(residual(sol.x))) > 1e-10 * float(np.max(model["delta"])):
        return None, sol.message
    return place(sol.x), sol.message


