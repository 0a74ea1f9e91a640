"""The nondimensional problem: what the compiled core integrates, built from a :class:`System`.

:func:`build_problem` turns the SI parameters into the model (a structured array of
:data:`~tethercontrol.model.records.TETHER` records: attachment points, stiffnesses, damping,
reel constants, beads), the actuator table and the initial state, through
:class:`tethercontrol.problem.scaling.Scaling`, the one SI <-> nondimensional boundary.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ConfigurationError
from ..model import kinematics, records
from .atmosphere import air_fields
from .initial import equilibrium_length_m, initial_beads
from .parameters import System
from .scaling import Scaling
from .winches import winch_fields

__all__ = ["Problem", "build_problem", "function_actuators"]


@dataclass(frozen=True)
class Problem:
    """The nondimensional numbers the core integrates (built by :func:`build_problem`).

    Attributes
    ----------
    scaling : Scaling
    model : ndarray
        The model's parameters, a record per tether (:mod:`tethercontrol.model.records`).
    act : ndarray, shape (N, 7)
        The actuator table at the start: every tether elastic, no reel input.
    y0 : ndarray, shape (6 + N + 6 B,)
        The initial state.
    length_function, rate_function : callable or None
        A user-function reel program: ``theta -> l0`` and its rate (nondimensional).
    strain_limit : ndarray or None
        The tethers' breaking strains (None: not checked).
    cut_on_break : ndarray of bool or None
        Per tether: a break cuts it and the run goes on (``on_break = "cut"``), instead of
        stopping the run.
    """

    scaling: Scaling
    model: np.ndarray
    act: np.ndarray
    y0: np.ndarray
    length_function: Callable | None = None
    rate_function: Callable | None = None
    strain_limit: np.ndarray | None = None
    cut_on_break: np.ndarray | None = None

    @cached_property
    def P(self) -> np.ndarray:
        """(N, 3) attachment points [L_ref]."""
        return np.ascontiguousarray(self.model["P"])

    @cached_property
    def delta(self) -> np.ndarray:
        """(N,) axial stiffnesses ``EA / (m Omega^2 L_ref)``."""
        return np.ascontiguousarray(self.model["delta"])

    @cached_property
    def eta(self) -> np.ndarray:
        """(N,) Kelvin-Voigt retardation times ``Omega tau``."""
        return np.ascontiguousarray(self.model["eta"])

    @cached_property
    def kreel(self) -> np.ndarray:
        """(N,) exponential reel constants ``K``."""
        return np.ascontiguousarray(self.model["kreel"])

    @property
    def n_tethers(self) -> int:
        return self.model.size

    @property
    def n_beads(self) -> int:
        """Beads in all tethers (0: the massless model)."""
        return records.n_beads(self.model)

    @property
    def n_events(self) -> int:
        """Slack functions the integrator watches: one per tether, or per segment with beads."""
        return records.n_events(self.model)

    @property
    def estimator_model(self) -> np.ndarray:
        """The model with the beads taken out: the massless model of the same tethers (what the
        estimator and the designs are built on)."""
        return records.massless(self.model)

    @property
    def fixed_model(self) -> np.ndarray:
        """The model without the exponential program (for a user-function program)."""
        return records.without_program(self.model)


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
    model = records.model_record(P, delta, eta, kreel, [t.beads for t in tethers], sigma,
                                 (system.orbit.eccentricity, system.orbit.mean_anomaly0_rad))
    air_fields(model, system)
    act = records.actuator_table(n)
    l0 = sc.length(np.array([t.length_m for t in tethers], float))
    _check_scales(system, delta, eta, check_strain)
    y0 = _initial_state(system, model, act, l0, check_strain)
    y0 = winch_fields(model, system, y0, act)
    length_function, rate_function = _length_program(system)
    limit = np.array([t.breaking_strain for t in tethers]) if check_strain else None
    cut = np.array([t.on_break == "cut" for t in tethers])
    return Problem(sc, model, act, y0, length_function, rate_function, limit, cut)


def _initial_state(system, model, act, l0, check_strain) -> np.ndarray:
    """The initial state: the case's attitude, distance and rates (the beads at rest or on the
    chords), refused where it puts the subsatellite on an attachment or breaks a tether. On an
    eccentric orbit, the circular orbit's (of the same mean motion): its static balances."""
    if system.orbit.eccentricity > 0.0:
        model = model.copy()
        model["ecc"] = model["m0"] = 0.0
        system = system.replace(orbit=system.orbit.circular())
    sc = system.scaling
    ini = system.initial
    P = model["P"]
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
    for j, tether in enumerate(system.tethers):
        dist = np.linalg.norm(pos - P[j])
        if dist == 0.0:
            raise ConfigurationError(
                f"initial state puts the subsatellite on the attachment point of tether {j + 1}"
            )
        if check_strain and dist / l0[j] - 1.0 >= tether.breaking_strain:
            raise ConfigurationError(
                f"initial.length_m={length_m:g} stretches tether {j + 1} by strain "
                f"{dist / l0[j] - 1.0:.3g}, beyond its breaking_strain "
                f"{tether.breaking_strain:g} (L0 = {sc.length_m(l0[j]):g} m)"
            )
    y0 = np.concatenate([pos, vel, l0])
    if records.n_beads(model):
        y0 = initial_beads(y0, model, act, equilibrium=ini.length_m == "equilibrium")
    return y0


def _length_program(system):
    """A user-function reel program's ``(lengths, rates)`` as functions of theta in ``L_ref``,
    checked against the tethers' lengths at the start; ``(None, None)`` for the other programs."""
    reel = system.reel
    if reel.program != "function":
        return None, None
    sc = system.scaling
    n = system.n_tethers
    check = np.asarray(reel.lengths_m(0.0), float)
    if check.shape != (n,):
        raise ConfigurationError(
            f"reel.lengths_m(theta) must return {n} lengths (one per tether), got shape "
            f"{check.shape}"
        )
    expected = np.array([t.length_m for t in system.tethers])
    if not np.allclose(check, expected, rtol=1e-12, atol=0.0):
        raise ConfigurationError(
            f"reel.lengths_m(0) = {check.tolist()} m must equal the tethers' length_m "
            f"{expected.tolist()} m"
        )
    lf, rf = reel.lengths_m, reel.rates_m
    length_function = lambda th: sc.length(np.asarray(lf(th), float))  # noqa: E731
    rate_function = None
    if rf is not None:
        rate_function = lambda th: sc.length(np.asarray(rf(th), float))  # noqa: E731
    return length_function, rate_function


def function_actuators(prob: Problem, theta: float) -> np.ndarray:
    """Actuator table of a user-function reel program at ``theta`` (its rates, if given)."""
    rf = prob.rate_function
    return records.actuator_table(prob.n_tethers, None if rf is None else rf(theta))
