"""The rest state on an eccentric orbit: the periodic solution, and its Floquet multipliers.

On an eccentric orbit (:mod:`tethercontrol.model.orbit`) the frame's rate and the gravity
gradient change along the orbit: the vertical rest state of a circular orbit becomes a forced
libration that repeats every orbit (the orbit angle ``theta`` is the mean anomaly, so the
period is ``T = 2 pi``). :func:`periodic_solution` finds it by shooting: Newton's method on
``y(T; y0) - y0 = 0`` for the position and velocity (the reels held), with the monodromy matrix
``Phi(T)`` of the variational equations as the Jacobian
(:func:`tethercontrol.model.variational.state_derivative_var`, integrated with the state by the
compiled DOP853, :func:`tethercontrol.integrate.sampleflow.flow_pieces`),
from the circular orbit's rest state. It says so if there is none (no convergence) or if a
tether goes slack on it (the taut branch's solution is then not the system's).

Its stability is Floquet's: :func:`floquet` gives the eigenvalues of ``Phi(T)`` (the
multipliers ``mu``) and the exponents ``log(mu) / T`` in orbital-rate units, named as the
circular orbit's modes (pitch, roll, longitudinal) by matching each multiplier to the nearest
``exp(lambda T)`` of those modes (continuation from ``e = 0``: at large ``e`` the names are the
nearest, not a proof); an exponent's imaginary part is taken on the branch nearest the mode's
own frequency. At ``e = 0`` the multipliers are ``exp(lambda T)`` of the modes (tested).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..errors import ConfigurationError
from ..integrate.integrator import STATUS_MESSAGES, STATUS_OK, Settings
from ..integrate.sampleflow import VAR_EQUATIONS, flow_pieces
from ..model import kinematics
from ..model.plant import tensions_and_strains
from ..problem.build import build_problem
from ..problem.parameters import System
from .equilibria import equilibrium
from .modal import modes

__all__ = ["FloquetMode", "PeriodicSolution", "floquet", "periodic_solution"]

PERIOD = 2.0 * math.pi  # one orbit of mean anomaly


@dataclass
class PeriodicSolution:
    """The forced periodic libration of :func:`periodic_solution`.

    Attributes
    ----------
    system : System
    exists : bool
        False if the shooting did not converge or a tether goes slack on the solution; then
        ``reason`` says which.
    reason : str or None
    state0 : ndarray, shape (6 + N,)
        Nondimensional Cartesian state at ``theta = 0`` (the reels' lengths last).
    theta : ndarray
        Orbit angles over one period [rad], and ``alpha_rad``, ``gamma_rad``, ``length_m``,
        ``tensions_n`` (theta x N) along it, with the nondimensional ``states`` (theta x
        (6 + N)) and ``tensions`` (theta x N).
    monodromy : ndarray, shape (6, 6)
        ``Phi(T)`` on the Cartesian position and velocity.
    residual : float
        ``max |y(T) - y(0)|`` at the solution (nondimensional).
    iterations : int
    """

    system: System
    exists: bool
    reason: str | None
    state0: np.ndarray
    theta: np.ndarray
    alpha_rad: np.ndarray
    gamma_rad: np.ndarray
    length_m: np.ndarray
    tensions_n: np.ndarray
    states: np.ndarray
    tensions: np.ndarray
    monodromy: np.ndarray
    residual: float
    iterations: int


@dataclass
class FloquetMode:
    """One named Floquet mode: ``name`` (as the circular orbit's mode), the ``multiplier`` and
    the ``exponent`` (orbital rates; ``log(multiplier) / T``), complex, the member of a pair that
    continues the circular mode's eigenvalue ``circular`` (``Im > 0``)."""

    name: str
    multiplier: complex
    exponent: complex
    circular: complex

    def to_dict(self) -> dict:
        """``{"name", "multiplier": [re, im], "exponent": [re, im]}`` (the ``modes --json``
        entry)."""
        return {"name": self.name, "multiplier": [self.multiplier.real, self.multiplier.imag],
                "exponent": [self.exponent.real, self.exponent.imag],
                "stable": bool(abs(self.multiplier) <= 1.0 + 1e-9)}


def _flow(prob, y0, t_eval):
    """The state and ``Phi`` after one period from ``y0`` (the model's state), and the state at
    ``t_eval``."""
    n = prob.n_tethers
    u0 = np.concatenate([y0, np.eye(6).ravel()])
    res = flow_pieces(u0, np.array([0.0, PERIOD]), prob.act[None].copy(), t_eval, 0.0,
                      np.zeros(n), Settings(1e-11, 1e-13, 10_000_000), prob.model, VAR_EQUATIONS)
    if res.status != STATUS_OK:
        raise ConfigurationError(STATUS_MESSAGES[res.status])
    return res.y, res.y_eval[:res.n_eval]


def _check_case(system):
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    if system.has_mass or system.reel.program != "constant":
        raise ConfigurationError("the periodic solution is for massless tethers of constant "
                                 "length (tethers with mass, or a reel program: not built)")


def periodic_solution(system: System, *, tol: float = 1e-11, max_iter: int = 20) -> PeriodicSolution:
    """The forced periodic libration over one orbit on the taut branch, by shooting.

    Parameters
    ----------
    system : System
        A case of massless tethers of constant length, on any orbit (on a circular one the
        solution is the rest state).
    tol : float, optional
        Newton stops where ``max |y(T) - y(0)|`` (nondimensional) is below it; default 1e-11.
    max_iter : int, optional
        Newton steps at most; default 20.

    Returns
    -------
    PeriodicSolution
        ``exists`` False (with ``reason``) if it did not converge or a tether goes slack on it.

    Raises
    ------
    ConfigurationError
        For tethers with mass or a reel program, or no taut rest state on the circular orbit
        to start from.
    """
    _check_case(system)
    # (the tethers' libration with their lengths held: a case's winches, which hold them, are
    # left out; the variational equations are the ideal reels')
    system = system.replace(winches=())
    circ = equilibrium(system.replace(orbit=system.orbit.circular()), "taut")
    if not circ.exists:
        raise ConfigurationError(f"no taut rest state to start the shooting from: {circ.reason}")
    y = np.array(circ.state, float)
    n = system.n_tethers
    # continuation in e: from the circular rest state through eccentricities a quarter apart
    e_end = system.orbit.eccentricity
    steps = [e_end] if e_end <= 0.02 else list(np.linspace(e_end / 4.0, e_end, 4))
    for e_k in steps:
        orbit = dataclasses.replace(system.orbit, eccentricity=float(e_k), altitude_m=None)
        prob = build_problem(system.replace(orbit=orbit))
        y, residual, it, reason = _shoot(prob, y, n, tol, max_iter)
        if reason is not None:
            return _failed(system, y, reason, it)
    theta = np.linspace(0.0, PERIOD, 721)
    try:
        end, Y = _flow(prob, y, theta)
    except ConfigurationError as err:
        return _failed(system, y, f"its orbit could not be integrated ({err})", it)
    lam, _ = tensions_and_strains(theta, Y, prob.model, prob.act)
    sc = system.scaling
    slack = [j + 1 for j in range(n) if np.min(lam[:, j]) <= 0.0]
    if reason is None and slack:
        reason = (f"tether {', '.join(map(str, slack))} goes slack on it: the taut branch's "
                  "periodic solution is not the system's")
    a, g, ell = kinematics.angles(Y[:, :3])
    return PeriodicSolution(system, reason is None, reason, y.copy(), theta, np.asarray(a),
                            np.asarray(g), sc.length_m(np.asarray(ell)), sc.force_n(lam),
                            np.array(Y), np.array(lam), end[6 + n:].reshape(6, 6).copy(),
                            residual, it)


def _shoot(prob, y, n, tol, max_iter):
    """Newton's method on ``y(T) - y(0)`` from ``y``: ``(y, residual, steps, reason)``, the
    reason None where it converged."""
    y = y.copy()
    ell = float(np.linalg.norm(y[:3]))
    residual = math.inf
    for it in range(1, max_iter + 1):
        try:
            end, _ = _flow(prob, y, np.zeros(0))
        except ConfigurationError as err:
            return y, residual, it, (f"none found on the taut branch (at Newton step {it} the "
                                     f"orbit's integration failed: {err})")
        F = end[:6] - y[:6]
        residual = float(np.max(np.abs(F)))
        if residual <= tol:
            return y, residual, it, None
        step = np.linalg.solve(end[6 + n:].reshape(6, 6) - np.eye(6), -F)
        size = float(np.linalg.norm(step[:3]))  # (steps damped to a tenth of the distance)
        y[:6] += step * min(1.0, 0.1 * ell / size) if size > 0 else step
    return y, residual, max_iter, (f"the shooting did not converge in {max_iter} steps "
                                   f"(residual {residual:.3g})")


def _failed(system, y, reason, it) -> PeriodicSolution:
    empty = np.zeros(0)
    none = np.zeros((0, system.n_tethers))
    return PeriodicSolution(system, False, reason, y.copy(), empty, empty, empty, empty, none,
                            np.zeros((0, y.size)), none, np.full((6, 6), np.nan), math.inf, it)


def floquet(system: System, solution: PeriodicSolution | None = None) -> list[FloquetMode]:
    """The Floquet modes of the periodic solution (the module docstring).

    Parameters
    ----------
    system : System
        As :func:`periodic_solution`'s.
    solution : PeriodicSolution or None, optional
        ``periodic_solution(system)`` if already found.

    Returns
    -------
    list of FloquetMode
        One per circular mode (pitch, roll, longitudinal), in that mode list's order.

    Raises
    ------
    ConfigurationError
        As :func:`periodic_solution`, or where the periodic solution does not exist (the
        message gives its reason).
    """
    sol = periodic_solution(system) if solution is None else solution
    if not sol.exists:
        raise ConfigurationError(f"no periodic solution of {system.name!r}: {sol.reason}")
    circ_system = system.replace(orbit=system.orbit.circular())
    ref = modes(circ_system, equilibrium(circ_system, "taut"))
    lam_ref = []
    for m in ref:
        lam_ref += [m.eigenvalue, np.conj(m.eigenvalue)] if m.eigenvalue.imag != 0 else [m.eigenvalue]
    mu = np.linalg.eigvals(sol.monodromy)
    target = np.exp(np.array(lam_ref) * PERIOD)
    rows, cols = linear_sum_assignment(np.abs(mu[:, None] - target[None, :]))
    assigned = dict(zip(cols, rows, strict=True))
    out, k = [], 0
    for m in ref:
        members = [k, k + 1] if m.eigenvalue.imag != 0 else [k]
        k += len(members)
        pick = mu[assigned[members[0]]]  # (the one that continues the mode's lambda, Im > 0)
        expo = complex(math.log(abs(pick)) / PERIOD, 0.0) if pick != 0 else complex(-math.inf, 0)
        turn = 2.0 * math.pi / PERIOD  # (the branches of the exponent's imaginary part)
        im = math.atan2(pick.imag, pick.real) / PERIOD
        im += turn * round((m.eigenvalue.imag - im) / turn)
        out.append(FloquetMode(m.name, complex(pick), complex(expo.real, im), m.eigenvalue))
    return out
