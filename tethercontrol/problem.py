"""The nondimensional problem: what the compiled core integrates, built from a :class:`System`.

:func:`build_problem` turns the SI parameters into the arrays of :mod:`tethercontrol.dynamics`
(attachment points, stiffnesses, damping, reel constants, actuator table, initial state), through
:class:`tethercontrol.scaling.Scaling`, the one SI <-> nondimensional boundary.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from . import dynamics, kinematics
from .errors import ConfigurationError
from .parameters import System
from .scaling import Scaling

#: largest number of output samples :func:`simulate` will allocate (about 1 GB for two tethers)
MAX_SAMPLES = 10_000_000
#: largest initial strain accepted: the model is linear elastic (steel yields near 0.2 %)
MAX_INITIAL_STRAIN = 0.01


@dataclass(frozen=True)
class Problem:
    """The nondimensional numbers the core integrates (built by :func:`build_problem`)."""

    scaling: Scaling
    P: np.ndarray  # (N, 3) attachment points / L_ref
    delta: np.ndarray  # (N,) EA / (m Omega^2 L_ref)
    eta: np.ndarray  # (N,) damping retardation time * Omega
    kreel: np.ndarray  # (N,) exponential reel constant K
    act: np.ndarray  # (N, 7) actuator table (dynamics.actuator_table): reel rates, tension servos
    y0: np.ndarray  # (6 + N,)
    length_function: Callable | None = None  # theta -> l0 (nondimensional), program "function"
    rate_function: Callable | None = None

    @property
    def n_tethers(self) -> int:
        return self.P.shape[0]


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
    (r - p_j).u / l_j`` (the paper's Eq. 13 with ``l'' = 0``). With the rates at their default 0 this
    is the static stretch (used for ``initial.length_m = "equilibrium"``); at ``alpha = gamma = 0``
    with a single tether it gives the paper's steady-state tension ``3 m Omega^2 L``. Passing the
    initial rates gives the length that also carries their centrifugal load, which starts the run
    without exciting the longitudinal elastic mode.
    """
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


def build_problem(system: System) -> Problem:
    """Nondimensional parameters and initial state of ``system``."""
    sc = system.scaling
    tethers = system.tethers
    n = len(tethers)
    P = sc.length(np.array([t.attachment_m for t in tethers], float))
    delta = sc.force(np.array([t.axial_stiffness_n for t in tethers], float))
    eta = sc.theta(np.array([t.damping_s for t in tethers], float))
    reel = system.reel
    kreel = np.full(n, reel.rate_constant if reel.program == "exponential" else 0.0)
    act = dynamics.actuator_table(n)
    l0 = sc.length(np.array([t.length_m for t in tethers], float))

    ini = system.initial
    if ini.length_m == "equilibrium":
        length_m = equilibrium_length_m(system, ini.alpha_rad, ini.gamma_rad)
    else:
        length_m = float(ini.length_m)
    ell = sc.length(length_m)
    pos = kinematics.position(ini.alpha_rad, ini.gamma_rad, ell)
    vel = kinematics.velocity(
        ini.alpha_rad, ini.gamma_rad, ell, ini.alpha_dtheta, ini.gamma_dtheta,
        sc.length_rate(ini.length_rate_m_s),
    )
    for j in range(n):
        dist = np.linalg.norm(pos - P[j])
        if dist == 0.0:
            raise ConfigurationError(
                f"initial state puts the subsatellite on the attachment point of tether {j + 1}"
            )
        if dist / l0[j] - 1.0 > MAX_INITIAL_STRAIN:
            raise ConfigurationError(
                f"initial.length_m={length_m:g} stretches tether {j + 1} by strain "
                f"{dist / l0[j] - 1.0:.3g}; at most {MAX_INITIAL_STRAIN:g} is allowed (the tethers "
                f"are linear elastic; L0 = {sc.length_m(l0[j]):g} m)"
            )
    y0 = np.concatenate([pos, vel, l0])

    length_function = rate_function = None
    if reel.program == "function":
        check = np.asarray(reel.lengths_m(0.0), float)
        if check.shape != (n,):
            raise ConfigurationError(
                f"reel.lengths_m(theta) must return {n} lengths (one per tether), got shape "
                f"{check.shape}"
            )
        expected = np.array([t.length_m for t in tethers])
        if not np.allclose(check, expected, rtol=1e-12, atol=0.0):
            raise ConfigurationError(
                f"reel.lengths_m(0) = {check.tolist()} m must equal the tethers' length_m "
                f"{expected.tolist()} m"
            )
        lf, rf = reel.lengths_m, reel.rates_m
        length_function = lambda th: sc.length(np.asarray(lf(th), float))  # noqa: E731
        if rf is not None:
            rate_function = lambda th: sc.length(np.asarray(rf(th), float))  # noqa: E731
    return Problem(sc, P, delta, eta, kreel, act, y0, length_function, rate_function)


def output_grid(orbits: float, points_per_orbit: int) -> np.ndarray:
    """The output orbit angles ``theta`` of a run: ``points_per_orbit`` per orbit, both ends in."""
    n_out = max(2, int(round(points_per_orbit * orbits)) + 1)
    if n_out > MAX_SAMPLES:
        raise ConfigurationError(
            f"orbits * points_per_orbit = {orbits:g} * {points_per_orbit} asks for {n_out} output "
            f"samples; at most {MAX_SAMPLES:.0e} are allowed (lower points_per_orbit)"
        )
    return np.linspace(0.0, 2.0 * math.pi * orbits, n_out)


def function_actuators(prob: Problem, theta: float) -> np.ndarray:
    """Actuator table of a user-function reel program at ``theta`` (its rates, if given)."""
    rf = prob.rate_function
    return dynamics.actuator_table(prob.n_tethers, None if rf is None else rf(theta))


