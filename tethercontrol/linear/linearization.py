"""Linear models about an equilibrium, as python-control :class:`control.StateSpace` objects.

States are the paper's coordinates (pitch, roll, distance and their rates), obtained from the exact
Cartesian Jacobians of :mod:`tethercontrol.model.jacobians` (with, in air, the drag's slope by
central differences, :func:`tethercontrol.model.drag.drag_jacobian`) by the change of coordinates
``r = l (sin g, -cos a cos g, -sin a cos g)``: at rest ``dr = J dq`` and ``dv = J dq'`` with
``J = dr/dq``, so ``A_q = T^-1 A_r T`` with ``T = diag(J, J, I)``.

Inputs (``inputs=``):

``None``
    no inputs: the free elastic system on the equilibrium's branch.
``"tension"``
    ideal tension actuators, one per tether (the reel servo delivers the commanded tension; the
    elastic stiffness drops out). The linear model is about the equilibrium tensions.
``"reel-rate"``
    the unstretched lengths become states and their rates ``dl_j0/dtheta`` the inputs.

Outputs: ``alpha``, ``gamma``, ``l`` and each tether's tension.

Labels (J from 1): in SI the states are ``alpha_rad``, ``gamma_rad``, ``length_m``,
``alpha_rate_rad_s``, ``gamma_rate_rad_s``, ``length_rate_m_s`` (then ``unstretched_J_m`` with
reel-rate inputs), the inputs ``tension_cmd_J_n`` or ``reel_rate_J_m_s`` and the outputs
``alpha_rad``, ``gamma_rad``, ``length_m`` and ``tension_J_n``; nondimensional they are
``alpha``, ``gamma``, ``l``, ``alpha_dtheta``, ``gamma_dtheta``, ``l_dtheta`` (``l0_J``), the
inputs ``tension_cmd_J`` or ``reel_rate_J`` and the outputs ``alpha``, ``gamma``, ``l``,
``tension_J``.

Units (``units=``): ``"nondimensional"`` (default; time is the orbit angle theta, lengths in units
of ``L_ref``, tensions in ``m Omega^2 L_ref``, rates per radian of theta) or ``"si"`` (time in s,
lengths in m, tensions in N, rates per second, reel rates in m/s). The SI model is the
nondimensional one with scaled states, inputs and outputs and ``A, B`` multiplied by ``Omega``.
"""

from __future__ import annotations

import control
import numpy as np

from ..errors import ConfigurationError
from ..model import kinematics
from ..model.jacobians import branch_jacobians, tension_actuator_jacobians
from ..problem import signals
from ..problem.build import build_problem
from ..problem.parameters import System
from .equilibria import Equilibrium, drag_terms, refuse_eccentric
from .winches import WINCH_INPUTS, winch_labels, winch_model, winch_scales

__all__ = ["linearize"]

INPUTS = (None, "tension", "reel-rate", *WINCH_INPUTS)
UNITS = ("nondimensional", "si")


def _position_jacobian(alpha, gamma, ell):
    """``J = dr/d(alpha, gamma, l)`` for the paper's angle convention."""
    sa, ca, sg, cg = np.sin(alpha), np.cos(alpha), np.sin(gamma), np.cos(gamma)
    return np.array([
        [0.0, ell * cg, sg],
        [ell * sa * cg, ell * ca * sg, -ca * cg],
        [-ell * ca * cg, ell * sa * sg, -sa * cg],
    ])


def linearize(
    system: System,
    equilibrium: Equilibrium,
    inputs: str | None = None,
    units: str = "nondimensional",
    *,
    branch_only: bool = False,
) -> control.StateSpace:
    """Linear model of ``system`` about ``equilibrium`` on its slack/taut branch.

    Parameters
    ----------
    system : System
        The case (the one the equilibrium was computed for).
    equilibrium : Equilibrium
        From :func:`tethercontrol.equilibrium`.
    inputs : {None, "tension", "reel-rate", "reel-speed", "winch-torque", "winch-tension"}, optional
        None (the default): the free elastic system. ``"tension"``: ideal tension servos, one
        per tether (the elastic stiffness drops out). ``"reel-rate"``: the unstretched lengths
        become states and their rates ``dL_j0/dt`` the inputs. ``"reel-speed"``,
        ``"winch-torque"`` and ``"winch-tension"`` (every tether on a winch): the drums' states
        appended, the inputs the speed loops' commands, the motors' torques or the tension
        drives' commands (:mod:`tethercontrol.linear.winches`).
    units : {"nondimensional", "si"}, optional
        ``"nondimensional"`` (the default: time the orbit angle, lengths in ``L_ref``, tensions
        in ``m Omega^2 L_ref``) or ``"si"`` (s, m, N, rad/s, m/s).
    branch_only : bool, optional
        Allow an equilibrium that does not exist for the full system (``exists=False``): the
        model of the branch alone about its own rest position (for example the one-slack limit
        of a system that cannot rest with a slack tether). Default False.

    Returns
    -------
    control.StateSpace
        Named ``"<case>:<equilibrium>"``, with named states, inputs and outputs
        (``sys.state_labels`` etc.; :mod:`tethercontrol.linear.linearization` lists them).

    Raises
    ------
    ConfigurationError
        If ``inputs`` or ``units`` is unknown, ``equilibrium`` is not an
        :class:`~tethercontrol.Equilibrium` of ``system``, or it does not exist and
        ``branch_only`` is False.
    """
    if inputs not in INPUTS:
        raise ConfigurationError(f"inputs must be None, 'tension', 'reel-rate', 'reel-speed', "
                                 f"'winch-torque' or 'winch-tension', got {inputs!r}")
    if units not in UNITS:
        raise ConfigurationError(f"units must be 'nondimensional' or 'si', got {units!r}")
    if not isinstance(equilibrium, Equilibrium):
        raise ConfigurationError("equilibrium must come from tethercontrol.equilibrium(system, mode)")
    refuse_eccentric(system)
    if equilibrium.system != system:
        raise ConfigurationError("the equilibrium was computed for a different system")
    if not equilibrium.exists and not branch_only:
        raise ConfigurationError(
            f"equilibrium {equilibrium.name!r} does not exist: {equilibrium.reason}; pass "
            "branch_only=True for the linear model of that branch alone")
    prob = build_problem(system)
    n = prob.n_tethers
    y = equilibrium.state
    zeros = np.zeros(n)
    taut = equilibrium.taut
    A_c, B_reel, C_t, D_t = branch_jacobians(y, taut, prob.P, prob.delta, prob.eta, zeros, zeros)
    air = drag_terms(prob)
    D_air = np.zeros((3, 6)) if air is None else air(y)[1]
    A_c[3:6, 0:6] += D_air
    if inputs in WINCH_INPUTS:
        A, B, C, D = _drum_coordinates(system, prob, equilibrium, inputs, A_c, C_t, B_reel, D_t)
        labels, (A, B, C, D) = _winch_si(system, prob, inputs, units, A, B, C, D)
        return control.ss(A, B, C, D, states=labels[0], inputs=labels[1], outputs=labels[2],
                          name=f"{system.name}:{equilibrium.name}")
    A, B, C, D, m_extra = _paper_coordinates(prob, equilibrium, inputs, A_c, B_reel, C_t, D_t,
                                             D_air)
    labels = _labels(n, inputs, m_extra, units)
    if units == "si":
        A, B, C, D = _to_si(A, B, C, D, prob.scaling, n, inputs, m_extra)
    return control.ss(A, B, C, D, states=labels[0], inputs=labels[1], outputs=labels[2],
                      name=f"{system.name}:{equilibrium.name}")


def _paper_coordinates(prob, equilibrium, inputs, A_c, B_reel, C_t, D_t, D_air):
    """``(A, B, C, D, m_extra)`` in the paper's coordinates from the Cartesian Jacobians at the
    equilibrium (``D_air`` the drag's slope, added to the tension servos' model too)."""
    n = prob.n_tethers
    y = equilibrium.state
    taut = equilibrium.taut
    alpha, gamma, ell = kinematics.angles(y[:3])
    J = _position_jacobian(float(alpha), float(gamma), float(ell))
    if inputs == "tension":
        lam = np.array([prob.scaling.force(t) for t in equilibrium.tensions_n])
        if not all(taut):
            lam = np.where(taut, lam, 0.0)
        A6, B6 = tension_actuator_jacobians(y, lam, prob.P)
        A6[3:6] += D_air
        T = np.zeros((6, 6))
        T[:3, :3] = J
        T[3:, 3:] = J
        Ti = np.linalg.inv(T)
        A = Ti @ A6 @ T
        B = Ti @ B6
        C = np.vstack([np.eye(3, 6), np.zeros((n, 6))])
        D = np.vstack([np.zeros((3, n)), np.eye(n)])
        m_extra = 0
    else:
        m_extra = n if inputs == "reel-rate" else 0
        m = 6 + m_extra
        T = np.zeros((m, m))
        T[:3, :3] = J
        T[3:6, 3:6] = J
        T[6:, 6:] = np.eye(m_extra)
        Ti = np.linalg.inv(T)
        Afull = A_c[: m, : m]
        A = Ti @ Afull @ T
        C = np.vstack([np.eye(3, m), C_t[:, :m] @ T])
        if inputs == "reel-rate":
            B = Ti @ B_reel[:m]
            D = np.vstack([np.zeros((3, n)), D_t])
        else:
            B = np.zeros((m, 0))
            D = np.zeros((3 + n, 0))
    return A, B, C, D, m_extra


def _drum_coordinates(system, prob, equilibrium, inputs, A_c, C_t, B_reel, D_t):
    """The winch model (:mod:`tethercontrol.linear.winches`) in the paper's coordinates."""
    y = equilibrium.state
    Ac, Bc, Cc, Dc = winch_model(system, prob, inputs, A_c, C_t, B_reel, D_t, y)
    alpha, gamma, ell = kinematics.angles(y[:3])
    J = _position_jacobian(float(alpha), float(gamma), float(ell))
    T = np.eye(Ac.shape[0])
    T[:3, :3] = J
    T[3:6, 3:6] = J
    Ti = np.linalg.inv(T)
    return Ti @ Ac @ T, Ti @ Bc, np.vstack([np.eye(3, Ac.shape[0]), Cc[3:] @ T]), Dc


def _winch_si(system, prob, inputs, units, A, B, C, D):
    """Labels and, for ``units="si"``, the SI model of a winch model."""
    n = prob.n_tethers
    drums, ins = winch_labels(system, inputs, units)
    key = "si" if units == "si" else "nd"
    labels = (signals.state_labels(n, key) + drums, ins, signals.output_labels(n, key))
    if units != "si":
        return labels, (A, B, C, D)
    sc = prob.scaling
    s = signals.signal_scales(sc, n)
    drum_s, in_s = winch_scales(system, inputs)
    sx = np.concatenate([s[:6 + n], drum_s])
    sy = np.concatenate([s[:3], s[6 + n:]])
    Sx, Sxi = np.diag(sx), np.diag(1.0 / sx)
    A_si = sc.angle_rate_rad_s(Sx @ A @ Sxi)
    B_si = sc.angle_rate_rad_s(Sx @ B @ np.diag(1.0 / in_s))
    return labels, (A_si, B_si, np.diag(sy) @ C @ Sxi, np.diag(sy) @ D @ np.diag(1.0 / in_s))


def _labels(n, inputs, m_extra, units):
    key = "si" if units == "si" else "nd"
    return (signals.state_labels(m_extra, key), signals.command_labels(inputs, n, key),
            signals.output_labels(n, key))


def _to_si(A, B, C, D, sc, n, inputs, m_extra):
    s = signals.signal_scales(sc, n)  # s_si = s * s_nd: states, reel lengths, tensions
    sx = s[: 6 + m_extra]  # x_si = sx * x
    sy = np.concatenate([s[:3], s[6 + n:]])
    su = np.full(n, signals.command_scale(sc, inputs)) if inputs else np.zeros(0)
    # d/dt = Omega d/dtheta
    Sx, Sxi = np.diag(sx), np.diag(1.0 / sx)
    A_si = sc.angle_rate_rad_s(Sx @ A @ Sxi)
    B_si = sc.angle_rate_rad_s(Sx @ B @ np.diag(1.0 / su)) if su.size else B
    C_si = np.diag(sy) @ C @ Sxi
    D_si = np.diag(sy) @ D @ np.diag(1.0 / su) if su.size else D
    return A_si, B_si, C_si, D_si
