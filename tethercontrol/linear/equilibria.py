"""Equilibria of the rotating-frame model: all tethers taut, or only one.

At rest in the orbital frame (``v = 0``) the Coriolis force vanishes and an equilibrium is a
position ``r`` where the tether forces balance the gravity-gradient and centrifugal force
``(-x, 3 y, 0)`` (per unit ``m Omega^2 L_ref``) and, in air, the drag
(:mod:`tethercontrol.model.drag`): the subsatellite then trails behind the vertical. For a
branch (a set of taut tethers) that is a smooth system of three equations, solved here with
Newton's method on the analytic Jacobian from :mod:`tethercontrol.model.jacobians`; the solution
is then checked against the branch: every tether assumed taut must be stretched, every tether
assumed slack must be shorter than its unstretched length. If the check fails the mode does
not exist for these parameters, and the result says so and why. It is never replaced by another
equilibrium.

Note: a one-slack rest state needs unequal tethers. Hanging at rest from tether j alone, the
subsatellite sits straight below ``P_j``, and another tether of the same unstretched length
attached a distance ``s`` away along track is then longer by about ``s^2 / 2L`` than tether j,
so it is stretched, not slack. The paper's 1 km case spends most of its time with one tether slack
only because its pitch swing (0.3 m of length difference) dwarfs the 8 mm static stretch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigurationError
from ..model import kinematics, records
from ..model.drag import drag_force, drag_jacobian
from ..model.jacobians import branch_jacobians, static_branch_acceleration
from ..model.plant import tensions_and_strains
from ..problem.atmosphere import orbit_averaged
from ..problem.build import build_problem
from ..problem.parameters import System

__all__ = ["Equilibrium", "drag_terms", "mode_names", "equilibrium", "equilibria",
           "refuse_eccentric"]


@dataclass(frozen=True)
class Equilibrium:
    """An equilibrium (or the report that a requested one does not exist).

    :func:`tethercontrol.equilibrium` builds it; the fields below are its constructor's
    arguments.

    Attributes
    ----------
    system : System
        The case it was solved for (its unstretched lengths at ``theta = 0``).
    name : str
        ``"taut"`` or ``"slack-j"`` (only tether j taut).
    exists : bool
        False if the mode has no equilibrium for these parameters; then ``reason`` says why and
        the numbers below are those of the branch solution that failed the check (or NaN).
    reason : str or None
        Why the mode does not exist (None when it does).
    taut : tuple of bool
        The branch: which tethers carry load.
    state : ndarray, shape (6 + N,)
        Nondimensional Cartesian state ``[r, v = 0, l0]`` (lengths in units of ``L_ref``).
    alpha_rad, gamma_rad, length_m : float
        Pitch and roll [rad] and distance ``L`` [m] of the equilibrium.
    tensions_n, strains : tuple of float
        Tether tensions [N] and strains [-], one per tether.
    residual : float
        Largest component of the nondimensional acceleration (in units of
        ``Omega^2 L_ref``) left at ``state``.
    """

    system: System
    name: str
    exists: bool
    reason: str | None
    taut: tuple
    state: np.ndarray
    alpha_rad: float
    gamma_rad: float
    length_m: float
    tensions_n: tuple
    strains: tuple
    residual: float

    def to_dict(self) -> dict:
        """The equilibrium as a JSON-ready dict.

        Returns
        -------
        dict
            ``name``, ``exists``, ``reason``, ``taut``, ``alpha_rad``, ``gamma_rad``,
            ``length_m``, ``tensions_n``, ``strains`` and ``residual`` (tuples as lists);
            the system and the state are left out.
        """
        return {
            "name": self.name,
            "exists": self.exists,
            "reason": self.reason,
            "taut": list(self.taut),
            "alpha_rad": self.alpha_rad,
            "gamma_rad": self.gamma_rad,
            "length_m": self.length_m,
            "tensions_n": list(self.tensions_n),
            "strains": list(self.strains),
            "residual": self.residual,
        }


def mode_names(system: System) -> list[str]:
    """``["taut", "slack-1", ..., "slack-N"]`` (no slack modes for a single tether, nor for
    tethers with mass: they hang taut under their own weight)."""
    n = system.n_tethers
    if system.has_mass:
        return ["taut"]
    return ["taut"] + ([f"slack-{j}" for j in range(1, n + 1)] if n > 1 else [])


def _branch(system: System, mode: str) -> tuple:
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    if not isinstance(mode, str):
        raise ConfigurationError(f"equilibrium mode must be one of {', '.join(mode_names(system))}, "
                                 f"got {mode!r}")
    n = system.n_tethers
    if mode == "taut":
        return (True,) * n
    if mode.startswith("slack-") and mode[6:].isdigit():
        j = int(mode[6:])
        if n > 1 and 1 <= j <= n:
            return tuple(k == j - 1 for k in range(n))
    raise ConfigurationError(
        f"equilibrium mode must be one of {', '.join(mode_names(system))}, got {mode!r}"
    )


def equilibrium(system: System, mode: str = "taut", *, tol: float = 1e-13) -> Equilibrium:
    """Solve the nonlinear equilibrium of ``system`` on the branch ``mode``.

    Parameters
    ----------
    system : System
        The case; its unstretched lengths at ``theta = 0`` are used (a retrieval case is frozen).
    mode : str, optional
        ``"taut"`` (the default: every tether taut) or ``"slack-j"`` (only tether j taut, j from
        1; not for a single tether, nor for tethers with mass).
    tol : float, optional
        Newton's method stops when a step moves the position by less than ``tol`` times the
        (mean unstretched taut) length; default 1e-13, where the residual acceleration is at
        round-off (``delta`` times machine epsilon). At most 100 steps are taken.

    Returns
    -------
    Equilibrium
        With ``exists=False`` and a ``reason`` if the mode has no equilibrium here: Newton's
        method did not converge, a tether assumed taut would be compressed, or one assumed
        slack would be stretched.

    Raises
    ------
    ConfigurationError
        If ``system`` is not a :class:`~tethercontrol.System` or ``mode`` is not one of its
        modes.
    """
    taut = _branch(system, mode)
    refuse_eccentric(system)
    prob = build_problem(system)
    P, delta, eta = prob.P, prob.delta, prob.eta
    n = prob.n_tethers
    zeros = np.zeros(n)
    l0 = prob.y0[6:6 + n].copy()
    air = drag_terms(prob)
    act = np.array(taut)
    # start straight below the taut attachment points, stretched by the single-tether static load
    below = P[act].mean(axis=0)
    ell0 = float(np.mean(l0[act]))
    stretch = 3.0 * ell0 / float(np.sum(delta[act] / l0[act]))
    y = np.concatenate([below + np.array([0.0, -(ell0 + stretch * ell0), 0.0]), np.zeros(3), l0])
    converged = False
    for _ in range(100):
        A, *_ = branch_jacobians(y, taut, P, delta, eta, prob.kreel, zeros)
        acc = static_branch_acceleration(y[:3], taut, P, delta, l0)
        if air is not None:
            f, D = air(y)
            acc, A[3:6, 0:3] = acc + f, A[3:6, 0:3] + D[:, :3]
        step = np.linalg.solve(A[3:6, 0:3], -acc)
        # damp steps that would move more than 10 % of the length (far from the solution)
        y[:3] += min(1.0, 0.1 * ell0 / max(float(np.linalg.norm(step)), 1e-300)) * step
        if np.linalg.norm(step) <= tol * ell0:
            converged = True
            break
    acc = static_branch_acceleration(y[:3], taut, P, delta, l0)
    residual = float(np.max(np.abs(acc if air is None else acc + air(y)[0])))

    # (the reels held: at rest the strain rate of a damped tether is zero)
    lam, strain = tensions_and_strains(np.zeros(1), y[None, :], records.model_record(P, delta, eta),
                                       records.actuator_table(n))
    strain = strain[0]
    alpha, gamma, ell = kinematics.angles(y[:3])
    sc = prob.scaling

    reason = None
    if not converged:
        reason = (f"no rest position found with {_names(taut)} taut: Newton's method did not "
                  f"converge (residual {residual:.3g})")
    else:
        for j in range(n):
            dist_m = sc.length_m(float(np.linalg.norm(y[:3] - P[j])))
            l0_m = sc.length_m(l0[j])
            if taut[j] and strain[j] <= 0.0:
                reason = (f"tether {j + 1} would be compressed (strain {strain[j]:.3g}) at the rest "
                          f"position with {_names(taut)} taut, so it cannot carry load there")
                break
            if not taut[j] and strain[j] >= 0.0:
                reason = (
                    f"at the rest position with {_names(taut)} taut, tether {j + 1} would be "
                    f"stretched by {_length(dist_m - l0_m)} (strain {strain[j]:.3g} > 0), so it "
                    f"cannot be slack; it would have to be at least {_length(dist_m - l0_m)} longer"
                )
                break
    exists = reason is None
    return Equilibrium(
        system=system,
        name=mode,
        exists=exists,
        reason=reason,
        taut=taut,
        state=y,
        alpha_rad=float(alpha) + 0.0,  # no -0.0
        gamma_rad=float(gamma) + 0.0,
        length_m=float(sc.length_m(ell)),
        tensions_n=tuple(float(v) for v in sc.force_n(lam[0])),
        strains=tuple(float(v) for v in strain),
        residual=residual,
    )


def _length(meters: float) -> str:
    return f"{1e3 * meters:.3g} mm" if abs(meters) < 1.0 else f"{meters:.4g} m"


def _names(taut) -> str:
    idx = [str(j + 1) for j, t in enumerate(taut) if t]
    if len(idx) == 1:
        return f"only tether {idx[0]}"
    return "tethers " + (" and ".join(idx) if len(idx) == 2 else ", ".join(idx))


def equilibria(system: System, which: str = "all") -> list[Equilibrium]:
    """The taut and the one-slack equilibria of ``system``, or the one named.

    Parameters
    ----------
    system : System
        The case.
    which : str, optional
        ``"all"`` (the default): the taut equilibrium and every one-slack one (``"slack-1"`` ..
        ``"slack-N"``; none for a single tether or for tethers with mass). Otherwise a mode name
        as in :func:`equilibrium`.

    Returns
    -------
    list of Equilibrium
        Solved by :func:`equilibrium`, in that order; those that do not exist have
        ``exists=False`` and a ``reason``.

    Raises
    ------
    ConfigurationError
        If ``system`` is not a :class:`~tethercontrol.System` or ``which`` is not ``"all"`` or
        one of its modes.
    """
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    if which == "all":
        return [equilibrium(system, m) for m in mode_names(system)]
    return [equilibrium(system, which)]



def drag_terms(prob):
    """``y -> (f, D)``: the drag on the subsatellite at state ``y`` and its slope ``d f / d(r,
    v)`` (3 x 6), in the orbit-averaged air (:func:`tethercontrol.problem.atmosphere.orbit_averaged`),
    where ``prob`` has an atmosphere; None where it has none."""
    if not prob.model[0]["drag"]:
        return None
    model = orbit_averaged(prob.model)

    def terms(y):
        D = np.empty((3, 6))
        drag_jacobian(0.0, y, D, model, prob.act)
        return np.array(drag_force(0.0, y, model, prob.act)), D

    return terms


def refuse_eccentric(system: System) -> None:
    """The rest state and the linear models are the circular orbit's: refuse an eccentric one,
    saying what to do."""
    if system.orbit.eccentricity > 0.0:
        raise ConfigurationError(
            f"case {system.name!r} is on an eccentric orbit (orbit.eccentricity = "
            f"{system.orbit.eccentricity:g}): its rest state is a periodic libration, not an "
            "equilibrium (its Floquet modes: tethercontrol modes, tc.floquet); the circular "
            "orbit of the same mean motion has one (--set orbit.eccentricity=0, or "
            "system.replace(orbit=system.orbit.circular()))")
