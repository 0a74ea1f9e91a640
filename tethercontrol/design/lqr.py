"""LQR design on the linear model: :func:`design_lqr`.

``design_lqr(system, Q, R, inputs="reel-rate", units="si", sample_period_s=1.0)`` linearizes the
system about an equilibrium (:func:`tethercontrol.linearize`), keeps its controllable modes
(:func:`tethercontrol.linear.controllability.controllable_part`), solves the Riccati equation there with
python-control (``control.dlqr`` on the zero-order-hold model, or ``control.lqr`` for
``sample_period_s = 0``) and maps the gain back: ``u = u_eq - K (x - x_eq)``.

Why not ``control.lqr`` on the whole model: with attachment points in the orbital plane the roll
pair is uncontrollable and undamped (on the imaginary axis, or the unit circle): no stabilizing
solution exists, and python-control's solvers return a gain without complaint from a Riccati
equation that is not solved (``tests/test_lqr.py``: a residual of the order of ``Q`` itself, and a
cost matrix 1e9 times larger). Here the uncontrollable modes are reported in the result instead,
and the residual of the reduced Riccati equation is checked. Where every mode is controllable the result
is python-control's own, to round-off (``tests/test_lqr.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ..errors import ConfigurationError
from ..linear import equilibria
from ..linear.controllability import controllable_part
from ..linear.equilibria import Equilibrium
from ..linear.linearization import linearize
from ..loop.controllers import LinearController
from ..model import kinematics
from ..problem import signals
from ..problem.parameters import System

__all__ = [
    "LQRDesign",
    "design_lqr",
    "zoh",
    "reduced_lqr",
    "gain_controller",
    "equilibrium_signals",
    "equilibrium_commands",
]

#: largest accepted relative residual of the reduced Riccati equation
RICCATI_TOL = 1e-6


@dataclass
class LQRDesign:
    """The result of :func:`design_lqr`.

    The fields below are its constructor's arguments; pass the whole object to
    :func:`tethercontrol.simulate` as ``controller=`` to run it in closed loop.

    Attributes
    ----------
    K : ndarray, shape (N, nstates)
        Gain in the units asked for: ``u = u_eq - K (x - x_eq)`` on the states of ``plant``.
    K_nondimensional, K_si : ndarray, shape (N, nstates)
        The same gain in nondimensional and in SI units.
    plant : control.StateSpace
        The continuous linear model designed on (in the units asked for).
    closed_loop : control.StateSpace
        ``x+ = (Ad - Bd K) x`` (discrete, ``dt`` the sample period in the plant's time unit:
        seconds, or orbit angle for ``units="nondimensional"``) or ``A - B K`` (continuous), with
        the plant's state labels and outputs.
    eigenvalues : ndarray
        Closed-loop eigenvalues (z-plane when discrete), uncontrollable ones included unchanged.
    uncontrollable : ndarray
        Open-loop eigenvalues of the modes the inputs cannot move (continuous, in the units
        asked for).
    riccati_residual : float
        Relative residual of the reduced Riccati equation.
    controller : LinearController
        The loop part that :func:`tethercontrol.simulate` runs (compiled).
    equilibrium : Equilibrium
        The equilibrium designed about (``u_eq``, ``x_eq``).
    inputs, units : str
        The actuator kind (``"reel-rate"`` or ``"tension"``) and the units (``"si"`` or
        ``"nondimensional"``) of ``K``, ``plant``, ``closed_loop`` and ``uncontrollable``.
    sample_period_s : float
        Zero-order-hold sample period [s] of the design; 0 for a continuous design.
    """

    K: np.ndarray
    K_nondimensional: np.ndarray
    K_si: np.ndarray
    plant: control.StateSpace
    closed_loop: control.StateSpace
    eigenvalues: np.ndarray
    uncontrollable: np.ndarray
    riccati_residual: float
    controller: LinearController
    equilibrium: Equilibrium
    inputs: str
    units: str
    sample_period_s: float


def _weights(M, n, what):
    try:
        M = np.atleast_2d(np.asarray(M, dtype=float))
    except (TypeError, ValueError):
        raise ConfigurationError(f"{what} must be a matrix of numbers ({n} x {n}, or {n} diagonal "
                                 f"entries), got {type(M).__name__}") from None
    if M.shape == (1, n) and n > 1:
        M = np.diag(M[0])
    if M.shape == (1, 1) and n > 1:
        raise ConfigurationError(f"{what} must be {n} x {n} (or {n} diagonal entries), got a scalar")
    if M.shape != (n, n):
        raise ConfigurationError(f"{what} must be {n} x {n} (or {n} diagonal entries), got shape "
                                 f"{M.shape}")
    if not np.all(np.isfinite(M)):
        raise ConfigurationError(f"{what} has non-finite entries")
    M = 0.5 * (M + M.T)
    ev = np.linalg.eigvalsh(M)
    return M, ev


def _scales(plant_nd, sc, n, inputs):
    """``x_si = sx x_nd`` and ``u_si = su u_nd`` for the plant's states and inputs."""
    sx = signals.signal_scales(sc, n)[: plant_nd.nstates]
    su = np.full(n, signals.command_scale(sc, inputs))
    return sx, su


def _riccati_residual(Ad, Bd, Q, R, S, discrete):
    if discrete:
        G = R + Bd.T @ S @ Bd
        res = Ad.T @ S @ Ad - S - Ad.T @ S @ Bd @ np.linalg.solve(G, Bd.T @ S @ Ad) + Q
    else:
        res = Ad.T @ S + S @ Ad - S @ Bd @ np.linalg.solve(R, Bd.T @ S) + Q
    return float(np.linalg.norm(res) / max(np.linalg.norm(Q), np.linalg.norm(S), 1e-300))


def design_lqr(system: System, Q, R, inputs: str = "reel-rate", units: str = "si",
               sample_period_s: float = 1.0, equilibrium: str | Equilibrium = "taut") -> LQRDesign:
    """LQR gain for tension or reel-rate inputs about an equilibrium.

    Solved on the controllable modes of ``linearize(system, eq, inputs)`` with python-control
    (``control.dlqr`` on the zero-order-hold model, ``control.lqr`` for a period of 0); the
    uncontrollable modes are reported, not refused (:mod:`tethercontrol.design.lqr`).

    Parameters
    ----------
    system : System
        The case.
    Q, R : array_like
        State and input weights in the units of ``units``, on the states and inputs of
        ``linearize(system, eq, inputs, units)``; a 1-D array is a diagonal. ``Q`` must be
        positive semidefinite, ``R`` positive definite.
    inputs : {"reel-rate", "tension"}, optional
        Reel rates (the default; the unstretched lengths become states) or tension servos.
    units : {"si", "nondimensional"}, optional
        Units of ``Q``, ``R`` and of the result's gain and models; default ``"si"``.
    sample_period_s : float, optional
        Zero-order-hold sample period [s] (default 1), at most a tenth of the orbital period;
        0 for the continuous design.
    equilibrium : str or Equilibrium, optional
        ``"taut"`` (default), ``"slack-j"`` or an :class:`~tethercontrol.Equilibrium`.

    Returns
    -------
    LQRDesign
        The gain ``u = u_eq - K (x - x_eq)`` in both units, the models, the eigenvalues and
        the loop part that :func:`tethercontrol.simulate` runs.

    Raises
    ------
    ConfigurationError
        If an argument is not allowed, the equilibrium does not exist, ``Q`` or ``R`` has the
        wrong shape, non-finite entries or definiteness, or the Riccati equation has no finite
        solution or a relative residual above 1e-6 (weights too far apart in scale).
    """
    if inputs not in ("reel-rate", "tension"):
        raise ConfigurationError(f"inputs must be 'reel-rate' or 'tension', got {inputs!r}")
    if units not in ("si", "nondimensional"):
        raise ConfigurationError(f"units must be 'si' or 'nondimensional', got {units!r}")
    if isinstance(sample_period_s, bool) or not isinstance(sample_period_s, int | float) \
            or not np.isfinite(sample_period_s) or sample_period_s < 0:
        raise ConfigurationError(f"sample_period_s must be a number >= 0, got {sample_period_s!r}")
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    if sample_period_s > 0.1 * system.orbit.period_s:
        raise ConfigurationError(
            f"sample_period_s = {sample_period_s:g} s is longer than a tenth of {system.name!r}'s "
            f"orbital period ({0.1 * system.orbit.period_s:.4g} s): a hold that slow cannot follow "
            "pitch")
    eq = equilibrium if isinstance(equilibrium, Equilibrium) else equilibria.equilibrium(system, equilibrium)
    if not eq.exists:
        raise ConfigurationError(f"equilibrium {eq.name!r} of {system.name!r} does not exist: {eq.reason}")
    sc = system.scaling
    n = system.n_tethers
    plant_nd = linearize(system, eq, inputs=inputs)
    plant = plant_nd if units == "nondimensional" else linearize(system, eq, inputs=inputs, units="si")
    Q, q_ev = _weights(Q, plant.nstates, "Q")
    R, r_ev = _weights(R, plant.ninputs, "R")
    if q_ev.min() < -1e-12 * max(q_ev.max(), 1e-300):
        raise ConfigurationError(f"Q must be positive semidefinite; its smallest eigenvalue is "
                                 f"{q_ev.min():.3g}")
    if r_ev.min() <= 0:
        raise ConfigurationError(f"R must be positive definite; its smallest eigenvalue is "
                                 f"{r_ev.min():.3g}")
    sx, su = _scales(plant_nd, sc, n, inputs)
    # design in nondimensional units (better conditioned); the weights follow the units
    if units == "si":
        Q = np.diag(sx) @ Q @ np.diag(sx)
        R = np.diag(su) @ R @ np.diag(su)
    period = sc.theta(float(sample_period_s))
    A, B = np.asarray(plant_nd.A), np.asarray(plant_nd.B)
    try:
        # an overflow or NaN inside the Riccati solver means the weights are out of scale;
        # raise it here rather than warn and return a meaningless gain
        with np.errstate(over="raise", invalid="raise"):
            K, residual, w, flags = reduced_lqr(A, B, Q, R, period)
    except (np.linalg.LinAlgError, FloatingPointError) as exc:
        raise ConfigurationError(f"the Riccati equation has no finite solution for these Q and R "
                                 f"({exc}); bring their scales closer") from None
    if residual > RICCATI_TOL:
        raise ConfigurationError(
            f"the Riccati equation is solved only to a relative residual {residual:.3g} (> "
            f"{RICCATI_TOL:g}); the weights Q, R are too far apart in scale")
    K_si = np.diag(su) @ K @ np.diag(1.0 / sx)
    K_user = K_si if units == "si" else K
    # the closed loop in the plant's own time unit: seconds, or radians of orbit angle
    cl = _closed_loop(plant, K_user, float(sample_period_s) if units == "si" else period)
    unc = sc.angle_rate_rad_s(w[~flags]) if units == "si" else w[~flags]
    return LQRDesign(K=K_user, K_nondimensional=K, K_si=K_si, plant=plant, closed_loop=cl,
                     eigenvalues=np.linalg.eigvals(np.asarray(cl.A)), uncontrollable=unc,
                     riccati_residual=residual,
                     controller=gain_controller(K, eq, inputs, period, name="design_lqr"),
                     equilibrium=eq, inputs=inputs, units=units,
                     sample_period_s=float(sample_period_s))


def zoh(A, B, period):
    """Zero-order-hold discretization ``(Ad, Bd)`` of ``x' = A x + B u`` over ``period``
    (python-control's ``c2d``), the one used by every design and analysis here."""
    d = control.c2d(control.ss(A, B, np.eye(A.shape[0]), 0), period, "zoh")
    return np.asarray(d.A), np.asarray(d.B)


def reduced_lqr(A, B, Q, R, period):
    """LQR on the controllable modes; returns ``(K, residual, eigenvalues, controllable flags)``."""
    Ac, Bc, Tc, Pc, w, flags = controllable_part(A, B)
    Qc = Tc.T @ Q @ Tc
    Qc = 0.5 * (Qc + Qc.T)  # symmetric to the last bit, as the Riccati solvers require
    if period > 0:
        Ad, Bd = zoh(Ac, Bc, period)
        Kc, S, _ = control.dlqr(Ad, Bd, Qc, R)
        residual = _riccati_residual(Ad, Bd, Qc, R, np.asarray(S), True)
    else:
        Kc, S, _ = control.lqr(Ac, Bc, Qc, R)
        residual = _riccati_residual(Ac, Bc, Qc, R, np.asarray(S), False)
    return np.real(np.asarray(Kc) @ Pc), residual, w, flags


def _closed_loop(plant, K, dt):
    A, B = np.asarray(plant.A), np.asarray(plant.B)
    if dt > 0:
        Ad, Bd = zoh(A, B, dt)
        Acl = Ad - Bd @ K
    else:
        Acl = A - B @ K
    C, D = np.asarray(plant.C), np.asarray(plant.D)
    return control.ss(Acl, np.zeros((A.shape[0], 0)), C - D @ K, np.zeros((C.shape[0], 0)), dt,
                      states=list(plant.state_labels), outputs=list(plant.output_labels),
                      name=f"{plant.name}:lqr")


def gain_controller(K, eq, inputs, period, name="gain", split=False):
    """The loop part of ``u = u_eq - K (x - x_eq)`` with a nondimensional gain ``K`` on the first
    ``K.shape[1]`` entries of the signal vector (the linear model's states)."""
    n = len(eq.tensions_n)
    s_eq = equilibrium_signals(eq)
    nx = K.shape[1]
    return LinearController(inputs, period, np.zeros((0, 0)), np.zeros((0, nx)), np.zeros((n, 0)),
                            -np.asarray(K, float), np.eye(nx, s_eq.size), s_eq,
                            equilibrium_commands(eq, inputs), split=split, name=name,
                            system=eq.system)


def equilibrium_signals(eq: Equilibrium) -> np.ndarray:
    """The signal vector (:mod:`tethercontrol.problem.signals`) at an equilibrium, nondimensional.

    For a case with mass (:mod:`tethercontrol.model.beads`) the taut equilibrium's signals are the
    beaded plant's (:func:`tethercontrol.linear.beadmodes.operating_point`): a law keeps the gains of
    the massless model it was designed on and holds the plant where it rests, with the tether's
    weight in the tensions."""
    if eq.system.has_mass and eq.name == "taut":
        from ..linear.beadmodes import operating_point

        return operating_point(eq.system)
    sc = eq.system.scaling
    a, g, ell = kinematics.angles(eq.state[:3])
    lam = [sc.force(t) for t in eq.tensions_n]
    return np.concatenate([[a, g, ell, 0.0, 0.0, 0.0], eq.state[6:], lam])


def equilibrium_commands(eq: Equilibrium, kind: str) -> np.ndarray:
    """The commands that hold an equilibrium, nondimensional: its tensions for tension servos,
    zero reel rates for reels."""
    if kind == "tension":
        return equilibrium_signals(eq)[6 + len(eq.tensions_n):]
    return np.zeros(len(eq.tensions_n))
