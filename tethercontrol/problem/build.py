"""The nondimensional problem: what the compiled core integrates, built from a :class:`System`.

:func:`build_problem` turns the SI parameters into the arrays of :mod:`tethercontrol.model.dynamics`
(attachment points, stiffnesses, damping, reel constants, actuator table, initial state), through
:class:`tethercontrol.problem.scaling.Scaling`, the one SI <-> nondimensional boundary.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import ConfigurationError
from ..model import beads, dynamics, kinematics
from .parameters import System
from .scaling import Scaling

__all__ = [
    "Problem",
    "equilibrium_length_m",
    "build_problem",
    "initial_beads",
    "static_beads",
    "output_grid",
    "output_bytes",
    "physical_memory_bytes",
    "function_actuators",
]

#: largest number of output samples :func:`simulate` allocates without ``force`` (about 3 GB in
#: memory and 5 GB of CSV for two tethers)
MAX_SAMPLES = 10_000_000


@dataclass(frozen=True)
class Problem:
    """The nondimensional numbers the core integrates (built by :func:`build_problem`)."""

    scaling: Scaling
    P: np.ndarray  # (N, 3) attachment points / L_ref
    delta: np.ndarray  # (N,) EA / (m Omega^2 L_ref)
    eta: np.ndarray  # (N,) damping retardation time * Omega
    tt: np.ndarray  # (N, 4) tether table (beads.tether_table): reel constant K, beads, their mass
    act: np.ndarray  # (N, 7) actuator table (dynamics.actuator_table): reel rates, tension servos
    y0: np.ndarray  # (6 + N + 6 B,)
    length_function: Callable | None = None  # theta -> l0 (nondimensional), program "function"
    rate_function: Callable | None = None
    strain_limit: np.ndarray | None = None  # (N,) breaking strains; None: not checked

    @property
    def n_tethers(self) -> int:
        return self.P.shape[0]

    @property
    def kreel(self) -> np.ndarray:
        """(N,) exponential reel constants ``K``."""
        return self.tt[:, beads.T_KREEL]

    @property
    def n_beads(self) -> int:
        """Beads in all tethers (0: the massless model)."""
        return beads.n_beads(self.tt)

    @property
    def n_events(self) -> int:
        """Slack functions the integrator watches: one per tether, or per segment with beads."""
        return beads.n_events(self.tt)

    def massless_table(self) -> np.ndarray:
        """The tether table with the beads taken out: the massless model of the same tethers
        (what the estimator and the designs are built on)."""
        tt = self.tt.copy()
        tt[:, beads.T_BEADS:] = 0.0
        return tt

    def fixed_table(self) -> np.ndarray:
        """The tether table without the exponential program (for a user-function program)."""
        tt = self.tt.copy()
        tt[:, beads.T_KREEL] = 0.0
        return tt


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


#: largest nondimensional stiffness EA / (m Omega^2 L): the elastic vibration is sqrt of it in
#: orbital rates, and the explicit integrator takes tens of steps per vibration period
MAX_STIFFNESS = 1e13


def _check_scales(system: System, delta, eta, check_strain: bool = True) -> None:
    """Refuse, with the fields to look at, parameters whose numbers the model cannot carry: a
    tether too stiff to integrate, or a damping time beyond the orbit's; and, unless
    ``check_strain`` is off, tethers too soft to hold the subsatellite or initial rates whose
    centrifugal load would break every tether."""
    sc = system.scaling
    where = ("tether.youngs_modulus_pa, tether.diameter_m (or tether.ea_n), subsatellite.mass_kg, "
             "orbit")
    for j, d in enumerate(delta):
        if not (math.isfinite(d) and 0 < d <= MAX_STIFFNESS):
            raise ConfigurationError(
                f"tether {j + 1}: EA / (m Omega^2 L) = {d:.3g}, outside (0, {MAX_STIFFNESS:.0e}]: "
                f"its elastic vibration would be {math.sqrt(max(d, 0)):.3g} times faster than the "
                f"orbit, more than the integrator can follow (check {where})")
    t = system.tethers
    for j, e in enumerate(eta):
        if e > 1.0:
            raise ConfigurationError(
                f"tether {j + 1}: damping_s = {t[j].damping_s:g} s is longer than 1/Omega = "
                f"{1 / system.orbit.rate_rad_s:.4g} s; a retardation time beyond the orbit's is not "
                "a material's (and makes the equations stiff)")
    if not check_strain:
        return
    eps_b = np.array([x.breaking_strain for x in t])
    if 3.0 / float(np.sum(delta)) >= float(np.min(eps_b)):
        raise ConfigurationError(
            f"the tethers are too soft for this load: holding the subsatellite at rest "
            f"(3 m Omega^2 L = {sc.force_n(3.0):.3g} N) stretches them by about "
            f"{3.0 / float(np.sum(delta)):.3g}, past their breaking strain (check tether.length_m, "
            f"{where})")
    ini = system.initial
    # the radial balance (Eq. 13 with l'' = 0): sum lambda_j = l [(1 + a')^2 cos^2 g + g'^2
    # + 3 cos^2 a cos^2 g - 1], at the initial angles and rates with l = 1 (lengths in L_ref:
    # the tethers' own length, up to their stretch)
    cg2, ca2 = math.cos(ini.gamma_rad) ** 2, math.cos(ini.alpha_rad) ** 2
    spin = ((1 + ini.alpha_dtheta) * (1 + ini.alpha_dtheta) * cg2
            + ini.gamma_dtheta * ini.gamma_dtheta + 3.0 * ca2 * cg2 - 1.0)
    if spin > float(np.sum(delta * eps_b)):
        raise ConfigurationError(
            f"initial.alpha_dtheta = {ini.alpha_dtheta:g} and initial.gamma_dtheta = "
            f"{ini.gamma_dtheta:g} (orbital rates) need a tension of about {spin:.3g} m Omega^2 L "
            f"to hold the subsatellite, more than the tethers' breaking load "
            f"{float(np.sum(delta * eps_b)):.3g} m Omega^2 L")


def build_problem(system: System, check_strain: bool = True) -> Problem:
    """Nondimensional parameters and initial state of ``system``; with ``check_strain`` the
    tethers' breaking strains are the problem's ``strain_limit`` (the initial state must be
    inside them either way)."""
    sc = system.scaling
    tethers = system.tethers
    n = len(tethers)
    P = sc.length(np.array([t.attachment_m for t in tethers], float))
    delta = sc.force(np.array([t.axial_stiffness_n for t in tethers], float))
    eta = sc.theta(np.array([t.damping_s for t in tethers], float))
    reel = system.reel
    kreel = np.full(n, reel.rate_constant if reel.program == "exponential" else 0.0)
    sigma = np.array([t.mass_per_length_kg_m for t in tethers]) * sc.length_ref_m / sc.mass_kg
    tt = beads.tether_table(kreel, [t.beads for t in tethers], sigma)
    act = dynamics.actuator_table(n)
    l0 = sc.length(np.array([t.length_m for t in tethers], float))
    _check_scales(system, delta, eta, check_strain)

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
        if check_strain and dist / l0[j] - 1.0 >= tethers[j].breaking_strain:
            raise ConfigurationError(
                f"initial.length_m={length_m:g} stretches tether {j + 1} by strain "
                f"{dist / l0[j] - 1.0:.3g}, beyond its breaking_strain "
                f"{tethers[j].breaking_strain:g} (L0 = {sc.length_m(l0[j]):g} m)"
            )
    y0 = np.concatenate([pos, vel, l0])
    if beads.n_beads(tt):
        y0 = initial_beads(y0, P, delta, eta, tt, act, equilibrium=ini.length_m == "equilibrium")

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
    limit = np.array([t.breaking_strain for t in tethers]) if check_strain else None
    return Problem(sc, P, delta, eta, tt, act, y0, length_function, rate_function, limit)


def initial_beads(y0, P, delta, eta, tt, act, equilibrium: bool) -> np.ndarray:
    """The massless initial state ``y0`` with the beads added (:mod:`tethercontrol.model.beads`).

    Straight: each tether's beads evenly along the chord from its attachment to the subsatellite,
    moving with it in proportion to their distance from the attachment. ``equilibrium``: the beads
    at rest where their forces balance, and the subsatellite moved along its line of sight to
    where its own radial force balances (with the tether's weight, the upper segments stretch
    more than the massless tether): the static equilibrium at the initial attitude, solved with
    :func:`static_beads`."""
    n_t = P.shape[0]
    pos, vel = beads.bead_slices(n_t, tt)
    y = np.concatenate([y0, np.zeros(6 * beads.n_beads(tt))])
    r, v = y0[:3], y0[3:6]
    for j in range(n_t):
        nj, first = int(tt[j, beads.T_BEADS]), int(tt[j, beads.T_FIRST])
        f = (np.arange(1, nj + 1) / (nj + 1))[:, None]
        y[pos[first:first + nj]] = P[j] + f * (r - P[j])
        y[vel[first:first + nj]] = f * v
    if not equilibrium:
        return y
    moving = y[vel.ravel()].copy()
    rest, message = static_beads(y, P, delta, eta, tt, act, line=r / np.linalg.norm(r))
    if rest is None:
        raise ConfigurationError(
            f"no static equilibrium of the beaded tethers found from the initial state "
            f"({message}); give initial.length_m as a number to start them straight")
    rest[3:6] = v  # the initial rates, as in the massless start, the beads moving along
    rest[vel.ravel()] = moving
    return rest


def static_beads(y, P, delta, eta, tt, act, line=None):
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

    pos, vel = beads.bead_slices(P.shape[0], tt)
    y = y.copy()
    y[3:6] = 0.0
    y[vel.ravel()] = 0.0
    mass = beads.bead_masses(y, tt)
    acc = np.concatenate([np.arange(3, 6), vel.ravel()])
    out = np.empty_like(y)

    def place(x):
        yy = y.copy()
        yy[:3] = x[:3] if line is None else y[:3] + x[0] * line
        yy[pos.ravel()] = x[3 if line is None else 1:]
        return yy

    def residual(x):
        beads.bead_derivative(0.0, place(x), out, P, delta, eta, tt, act)
        f = out[acc] * mass
        # (along a line, the subsatellite's radial acceleration: the scaling the solve started with)
        return f if line is None else np.concatenate([[out[3:6] @ line], f[3:]])

    x0 = np.concatenate([y[:3] if line is None else [0.0], y[pos.ravel()]])
    sol = root(residual, x0, method="hybr", options={"xtol": 1e-13})
    # (hybr may stop on "no further improvement" at round-off: the residual force decides)
    if np.max(np.abs(residual(sol.x))) > 1e-10 * float(np.max(delta)):
        return None, sol.message
    return place(sol.x), sol.message


def output_grid(orbits: float, points_per_orbit: int, n_tethers: int = 2,
                force: bool = False) -> np.ndarray:
    """The output orbit angles ``theta`` of a run: ``points_per_orbit`` per orbit, both ends in.

    Refused before anything is allocated: more than :data:`MAX_SAMPLES` samples unless
    ``force``, and, even so, more than half the machine's memory (:func:`output_bytes`)."""
    n_out = max(2, int(round(points_per_orbit * orbits)) + 1)
    need = output_bytes(n_out, n_tethers)
    if n_out > MAX_SAMPLES and not force:
        csv = _CSV_BYTES_PER_VALUE * n_out * (10 + 6 * n_tethers)
        raise ConfigurationError(
            f"orbits * points_per_orbit = {orbits:g} * {points_per_orbit} asks for {n_out:.4g} "
            f"output samples (about {need / 1e9:.3g} GB in memory, {csv / 1e9:.3g} GB of CSV); at "
            f"most {MAX_SAMPLES:.0e} without force=True (--force): lower points_per_orbit")
    total = physical_memory_bytes()
    if total is not None and need > MEMORY_SHARE * total:
        raise ConfigurationError(
            f"{n_out:.4g} output samples would take about {need / 1e9:.3g} GB, more than half this "
            f"machine's {total / 1e9:.3g} GB: lower points_per_orbit or orbits")
    return np.linspace(0.0, 2.0 * math.pi * orbits, n_out)


#: bytes a run keeps per output sample and tether count: the state, tensions, strains and the
#: result's SI copies (about 20 + 8 N float64 values), and a CSV value's typical size
_BYTES_PER_VALUE, _CSV_BYTES_PER_VALUE = 8, 22


def output_bytes(samples: int, n_tethers: int) -> float:
    """Memory [bytes] a run with ``samples`` output samples keeps (an estimate, to refuse early)."""
    return float(samples) * _BYTES_PER_VALUE * (20 + 8 * n_tethers)


#: the share of the machine's memory a run (or a Monte Carlo's traces) may take
MEMORY_SHARE = 0.5


def physical_memory_bytes() -> float | None:
    """This machine's memory [bytes], or None where the OS does not say."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return None


def function_actuators(prob: Problem, theta: float) -> np.ndarray:
    """Actuator table of a user-function reel program at ``theta`` (its rates, if given)."""
    rf = prob.rate_function
    return dynamics.actuator_table(prob.n_tethers, None if rf is None else rf(theta))


