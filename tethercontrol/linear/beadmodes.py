"""Equilibrium, linearization and named modes of tethers with mass (the bead model).

The massless model is linearized in the paper's coordinates (:mod:`tethercontrol.linear.linearization`);
the bead model, whose beads have no such coordinates, is linearized in the Cartesian states of
:mod:`tethercontrol.model.beads` about its static equilibrium with every segment taut:

* :func:`bead_equilibrium` solves for the subsatellite's and the beads' rest positions (all
  accelerations zero at rest in the rotating frame,
  :func:`tethercontrol.problem.initial.static_beads`),
  from the massless taut equilibrium of :func:`tethercontrol.linear.equilibria.equilibrium` with the beads
  on the chords;
* :func:`linearize_beads` returns a ``control.StateSpace`` whose ``A`` is the Jacobian of the
  compiled right-hand side, by central differences with a step per state (the unilateral law is
  smooth on the taut side, where the equilibrium is); with ``inputs="reel-rate"`` the
  unstretched lengths become states driven by the reel rates;
* :func:`bead_mode_records` names each mode by where its kinetic energy goes. Every node's displacement
  is split into the part a rigid tether would have (the subsatellite's, scaled by the node's
  share of the distance) and the rest, the string deflection. The largest of the rigid
  along-track, rigid out-of-plane, axial, in-plane deflection and out-of-plane deflection
  energies names it ``pitch``, ``roll``, ``longitudinal``, ``string-inplane-k`` or
  ``string-outofplane-k`` (``k`` from 1 by frequency).

Slack equilibria are not built for tethers with mass: a tether with mass hangs taut under its own
weight, so the massless model's ``slack-j`` branch has no counterpart; asking for one is refused.
"""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np

from ..errors import ConfigurationError
from ..model import beads, plant
from ..problem.atmosphere import orbit_averaged
from ..problem.build import build_problem
from ..problem.initial import static_beads
from ..problem.parameters import System

__all__ = [
    "bead_equilibrium",
    "operating_point",
    "state_names",
    "linearize_beads",
    "bead_mode_records",
    "string_limit",
]


def bead_equilibrium(system: System):
    """The static equilibrium of the beaded model, every segment taut.

    Returns
    -------
    (prob, y_eq)
        The problem and its nondimensional state at rest (velocities zero).
    """
    from .equilibria import equilibrium

    eq0 = equilibrium(system.without_mass(), "taut")
    if not eq0.exists:
        raise ConfigurationError(f"{system.name}: the massless taut equilibrium does not exist "
                                 f"({eq0.reason}), so neither does the beaded one")
    ini = system.initial.__class__(alpha_rad=eq0.alpha_rad, gamma_rad=eq0.gamma_rad,
                                   length_m=eq0.length_m)
    prob = build_problem(system.replace(initial=ini), check_strain=False)
    # (in air, the orbit-averaged wind's rest state, as the massless one's)
    prob = dataclasses.replace(prob, model=orbit_averaged(prob.model))
    y, message = static_beads(prob.y0, prob.model, prob.act)
    if y is None:
        raise ConfigurationError(f"{system.name}: no static equilibrium of the beaded tethers "
                                 f"found ({message})")
    g = np.empty(prob.n_events)
    plant.event_functions(0.0, y, g, prob.model, prob.act)
    if np.any(g <= 0.0):
        raise ConfigurationError(f"{system.name}: the beaded equilibrium has a slack segment")
    return prob, y


def operating_point(system: System) -> np.ndarray:
    """The signal vector (:mod:`tethercontrol.problem.signals`: ``alpha, gamma, l``, rates 0, the
    unstretched lengths, the tensions at the orbiter) at the beaded model's rest position,
    nondimensional: where a law bound to a case with mass holds the plant. The tension at the
    reel carries the tether's weight too, ``3 m Omega^2 L (1 + m_t / (2 m))`` for one vertical
    tether: 1.5 times the massless value for one 0.5 mm steel tether at 100 km, twice for the
    pair of ``paper-100km-two``."""
    from ..model import kinematics

    prob, y = bead_equilibrium(system)
    a, g, ell = kinematics.angles(y[:3])
    lam = plant.tensions_and_strains(np.zeros(1), y[None], prob.model, prob.act)[0][0]
    n = prob.n_tethers
    return np.concatenate([[float(a), float(g), float(ell), 0.0, 0.0, 0.0], y[6:6 + n], lam])


def state_names(prob) -> list[str]:
    """Names of the beaded model's states (Cartesian, nondimensional)."""
    names = ["x", "y", "z", "x_dot", "y_dot", "z_dot"]
    names += [f"unstretched_{j + 1}" for j in range(prob.n_tethers)]
    for kind in ("", "_dot"):
        for j in range(prob.n_tethers):
            for k in range(int(prob.model[j]["beads"])):
                names += [f"bead_{j + 1}_{k + 1}_{c}{kind}" for c in "xyz"]
    return names


def linearize_beads(system: System, inputs=None):
    """The beaded model linearized about :func:`bead_equilibrium` (theta time, nondimensional).

    Parameters
    ----------
    inputs : {None, "reel-rate"}
        None: constant unstretched lengths (not states). ``"reel-rate"``: they are states and the
        reel rates ``dl_j0/dtheta`` the inputs. A case's winches are left out (the drums held,
        or the rates commanded).

    Returns
    -------
    (control.StateSpace, prob, y_eq)
    """
    if inputs not in (None, "reel-rate"):
        raise ConfigurationError(f"inputs for a tether with mass must be None or 'reel-rate', got "
                                 f"{inputs!r} (tension servos on beaded tethers are simulated, "
                                 "not linearized)")
    # (the tethers' modes with the drums held, or the reel rates as inputs: the winches, their
    # speed loops around the reels, are left out; the drums' own modes are the massless model's
    # with inputs="reel-speed")
    system = system.replace(winches=())
    prob, y_eq = bead_equilibrium(system)
    n_t = prob.n_tethers
    keep = np.arange(y_eq.size)
    if inputs is None:
        keep = np.delete(keep, np.arange(6, 6 + n_t))
    A = _jacobian(prob, y_eq)[np.ix_(keep, keep)]
    names = [state_names(prob)[i] for i in keep]
    if inputs is None:
        B = np.zeros((keep.size, 0))
        in_names = []
    else:
        B = np.zeros((keep.size, n_t))
        B[6 + np.arange(n_t), np.arange(n_t)] = 1.0
        in_names = [f"reel_rate_{j + 1}" for j in range(n_t)]
    sys = control.ss(A, B, np.eye(keep.size), np.zeros((keep.size, B.shape[1])), states=names,
                     inputs=in_names, outputs=names, name=f"{system.name}-beads")
    return sys, prob, y_eq


#: relative size below which a central-difference Jacobian entry is round-off (the step is 1e-6
#: of the state; the differences carry about 1e-10 of the row's scale)
JACOBIAN_FLOOR = 1e-8
#: |Re(lambda)| / |lambda| below this is round-off of an undamped mode in the beaded model
MARGINAL_TOL = 1e-7


def _jacobian(prob, y):
    """Central differences of the compiled right-hand side, a step per state."""
    n = y.size
    J = np.empty((n, n))
    fp, fm = np.empty(n), np.empty(n)
    for i in range(n):
        h = 1e-6 * max(abs(y[i]), 1e-3 * float(np.linalg.norm(y[:3])))
        yp, ym = y.copy(), y.copy()
        yp[i] += h
        ym[i] -= h
        beads.bead_derivative(0.0, yp, fp, prob.model, prob.act)
        beads.bead_derivative(0.0, ym, fm, prob.model, prob.act)
        J[:, i] = (fp - fm) / (2 * h)
    # entries at the differences' round-off of their row's largest are couplings the model does
    # not have (e.g. between the orbital plane and its normal with in-plane attachments)
    J[np.abs(J) < JACOBIAN_FLOOR * np.abs(J).max(axis=1, keepdims=True)] = 0.0
    return J


def _energies(vec, prob, y_eq, keep_l0: bool):
    """Kinetic-energy shares of an eigenvector's displacement: rigid along-track, rigid
    out-of-plane, axial, in-plane and out-of-plane deflection."""
    n_t = prob.n_tethers
    off = 0 if keep_l0 else n_t
    r_eq = y_eq[:3]
    ell = float(np.linalg.norm(r_eq))
    e_ax = r_eq / ell  # along the line of sight (down), then the along-track and normal axes
    e_out = np.array([1.0, 0.0, 0.0])
    e_in = np.cross(e_out, e_ax)
    dr = vec[:3]
    pos, _ = beads.bead_slices(prob.model)
    m_sub = beads.subsatellite_mass(y_eq, prob.model)
    E = m_sub * np.array([abs(dr @ e_in) ** 2, abs(dr @ e_out) ** 2, abs(dr @ e_ax) ** 2, 0, 0])
    for j in range(n_t):
        nj, first = int(prob.model[j]["beads"]), int(prob.model[j]["first"])
        mu = prob.model[j]["sigma"] * y_eq[6 + j] / (nj + 1)
        pj = prob.P[j]
        span = float(np.linalg.norm(r_eq - pj))
        for k in range(nj):
            q_eq = y_eq[pos[first + k]]
            f = float(np.linalg.norm(q_eq - pj)) / span
            dq = vec[pos[first + k] - off]
            rigid = f * dr
            defl = dq - rigid
            E += mu * np.array([abs(rigid @ e_in) ** 2, abs(rigid @ e_out) ** 2,
                                abs(dq @ e_ax) ** 2, abs(defl @ e_in) ** 2,
                                abs(defl @ e_out) ** 2])
    return E, dr, ell, e_in, e_out, e_ax


def bead_mode_records(system: System, inputs=None) -> list[tuple]:
    """The modes of the beaded model about its taut equilibrium (:func:`linearize_beads`), each
    ``(name, kind, eigenvalue, q, controllable)``: the name by where the kinetic energy goes
    (module docstring; unnumbered), the kind (``oscillatory``, ``growth``, ``decay``, ``zero``),
    the eigenvalue in orbital rates (a pair once, by its member with Im > 0), ``q`` the
    subsatellite's (alpha, gamma, l / l_e) in the eigenvector, and the PBH flag with inputs
    (None without). :func:`tethercontrol.linear.modal.bead_modes` makes them ``Mode`` records."""
    from .controllability import controllability, pair_flag

    sys, prob, y_eq = linearize_beads(system, inputs)
    A, B = np.asarray(sys.A), np.asarray(sys.B)
    if B.shape[1]:
        w, flags, V = controllability(A, B)
    else:
        (w, V), flags = np.linalg.eig(A), None
    found = []
    for k, lam in enumerate(w):
        osc = abs(lam.imag) > 1e-9 * max(1.0, abs(lam))
        if osc and lam.imag < 0:
            continue
        if abs(lam) <= 1e-9:
            kind = "zero"
        elif osc:
            kind = "oscillatory"
        else:
            kind = "growth" if lam.real > 0 else "decay"
        E, dr, ell, e_in, e_out, e_ax = _energies(V[:, k], prob, y_eq, inputs is not None)
        if kind == "zero" and inputs is not None:
            base = "reel"
        else:
            base = ("pitch", "roll", "longitudinal", "string-inplane", "string-outofplane")[
                int(np.argmax(E))]
        q = np.array([-(dr @ e_in), dr @ e_out, -(dr @ e_ax)]) / ell
        found.append((base, kind, complex(lam), q,
                      None if flags is None else pair_flag(w, flags, k)))
    return found


def string_limit(mass_ratio: float, n_modes: int = 3, plane: str = "in") -> np.ndarray:
    """Frequencies [orbital rates] of the continuous string's lowest transverse modes, the limit
    of the bead model with many beads (a single vertical tether, inextensible, in units of
    ``L`` and ``Omega``).

    With ``mu = m_t / m`` and ``s`` the distance from the orbiter over ``L``, the tension is
    ``T(s) = 3 (1 + mu (1 - s^2) / 2)`` (gravity gradient on the subsatellite and on the tether
    below ``s``), and a transverse deflection ``u(s) e^{i omega theta}`` obeys
    ``(T u')' + mu (omega^2 - c) u = 0`` with ``u(0) = 0`` and the subsatellite's
    ``T(1) u'(1) = (omega^2 - c) u(1)``; ``c = 0`` in the orbital plane, ``c = 1`` out of it (the
    out-of-plane gravity gradient). Mode 0 is pitch (``omega^2 = 3`` as ``mu -> 0``) or roll (4);
    the string modes follow, ``omega_k -> k pi sqrt(3 / mu)`` as ``mu -> 0``. Solved by shooting
    (:func:`scipy.integrate.solve_ivp` and :func:`scipy.optimize.brentq`).

    Returns
    -------
    ndarray, shape (n_modes + 1,)
        Pitch (or roll) then the string modes.
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    if plane not in ("in", "out"):
        raise ConfigurationError(f"plane must be 'in' or 'out', got {plane!r}")
    if not mass_ratio > 0:
        raise ConfigurationError(f"mass_ratio must be > 0, got {mass_ratio!r}")
    mu = float(mass_ratio)
    c = 0.0 if plane == "in" else 1.0

    def miss(w2):
        def f(s, z):  # z = (u, T u')
            T = 3.0 * (1.0 + mu * (1.0 - s * s) / 2.0)
            return [z[1] / T, -mu * (w2 - c) * z[0]]
        # (DOP853: an eighth-order method needs far fewer evaluations than RK45 at this
        # tight tolerance, for the same roots)
        sol = solve_ivp(f, (0.0, 1.0), [0.0, 1.0], method="DOP853", rtol=1e-11, atol=1e-13)
        u1, tu1 = sol.y[0, -1], sol.y[1, -1]
        return tu1 - (w2 - c) * u1

    # scan omega: finely up to the pitch (roll) root, then at a tenth of the string spacing
    spacing = math.pi * math.sqrt(3.0 / mu)
    roots = []
    w = math.sqrt(c) + 1e-3
    g_old = miss(w * w)
    while len(roots) < n_modes + 1:
        w_new = w + (0.02 if not roots else 0.1 * spacing)
        g_new = miss(w_new * w_new)
        if g_old * g_new < 0:
            roots.append(math.sqrt(brentq(miss, w * w, w_new * w_new, xtol=1e-13)))
        w, g_old = w_new, g_new
    return np.array(roots)
