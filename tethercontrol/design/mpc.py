"""The model-predictive laws ``mpc-tension`` and ``mpc-reel-rate``: the program of
:mod:`tethercontrol.loop.mpc` built from a case's linear model and a design's limits.

The model is the taut linearization with the law's inputs (tension servos, or reel rates with
the unstretched lengths as states), kept to its controllable modes as the LQRs keep it
(:func:`tethercontrol.linear.controllability.controllable_part`: with attachments in the orbital
plane roll is uncontrollable) and sampled with a zero-order hold at the design's period. The
weights are the LQR's of the same actuator (Bryson's rule on the same ``[parameters]``), and
with ``terminal_cost = "lqr"`` the terminal cost is the LQR's Riccati solution: then, where no
constraint binds, the program's first command is the LQR's, for any horizon (the unconstrained
equivalent gain; ``tethercontrol design`` prints it beside the LQR's).

The constraints, in the case's units:

* ``mpc-tension``: each command within ``0 <= T_j <= tension_max_n`` (the actuator's), and
  below ``max_strain_fraction`` of the tether's breaking load where that is given: hard bounds.
* ``mpc-reel-rate``: each reel rate within ``reel_rate_max_m_s`` and its change per sample
  within ``reel_accel_max_m_s2`` times the period (hard); each tether's tension, predicted by
  the linear model, at least 0 (a tether only pulls) and at most ``tension_max_n`` and the strain
  bound where given (softened: the slack's weight ``soft_weight``, relative to the rest tension).
"""

from __future__ import annotations

import math

import control
import numpy as np

from ..errors import ConfigurationError
from ..linear.controllability import controllable_part
from ..loop.mpc import ConstrainedQP, MpcController
from .lqr import equilibrium_commands, equilibrium_signals, zoh

__all__ = ["build_mpc", "mpc_report"]


def _upper_tension(law, limit_n, key) -> np.ndarray:
    """Each tether's upper tension (nondimensional): ``limit_n`` (the design's ``key``) and the
    strain bound; refused at or below the tension the case needs at rest."""
    p, sc, system = law.design.params, law.scaling, law.system
    rest = sc.force_n(law.lam_eq)
    if limit_n <= float(np.max(rest)):
        raise ConfigurationError(f"{key} = {limit_n:g} N is at or below the {float(np.max(rest)):.4g} "
                                 f"N that {system.name!r} needs at rest")
    upper = np.full(system.n_tethers, sc.force(limit_n) if math.isfinite(limit_n) else np.inf)
    frac = p.get("max_strain_fraction")
    if frac is not None:
        load_n = np.array([t.axial_stiffness_n * t.breaking_strain * frac for t in system.tethers])
        if np.any(load_n <= rest):
            raise ConfigurationError(
                f"parameters.max_strain_fraction = {frac:g} allows {float(np.min(load_n)):.4g} N, "
                f"at or below the {float(np.max(rest)):.4g} N that {system.name!r} needs at rest")
        upper = np.minimum(upper, sc.force(load_n))
    return upper


def build_mpc(law, inputs: str, Q, R) -> None:
    """``law``'s program (horizon, weights ``Q, R`` on the plant ``law.plant``, constraints) and
    its loop part, in place: ``law.controller`` the :class:`~tethercontrol.loop.mpc.MpcController`,
    ``law.gain`` the unconstrained equivalent gain (read from the program; the LQR's with the
    Riccati terminal cost), ``law.params`` the program's sizes."""
    p, sc, n = law.design.params, law.scaling, law.system.n_tethers
    act = law.design.actuator
    A, B = np.asarray(law.plant.A), np.asarray(law.plant.B)
    Ac, Bc, Tc, Pc, _, _ = controllable_part(A, B)
    Qc = Tc.T @ Q @ Tc
    Qc = 0.5 * (Qc + Qc.T)
    Ad, Bd = zoh(Ac, Bc, law.period)
    Kc, S, _ = control.dlqr(Ad, Bd, Qc, R)
    Kc, S = np.real(np.asarray(Kc)), np.asarray(S)
    terminal = S if p["terminal_cost"] == "lqr" else np.zeros_like(S)
    lam = law.lam_eq
    if inputs == "tension":
        upper = _upper_tension(law, act.tension_max_n, "actuator.tension_max_n")
        u_lo, u_hi, du = -lam, upper - lam, np.full(n, np.inf)
        Cy, y_lo, y_hi, y_scale = np.zeros((0, Ac.shape[0])), [], [], []
    else:
        upper = _upper_tension(law, p.get("tension_max_n", math.inf), "parameters.tension_max_n")
        rate = sc.length_rate(act.reel_rate_max_m_s)
        u_lo, u_hi = np.full(n, -rate), np.full(n, rate)
        du = np.full(n, sc.length_accel(act.reel_accel_max_m_s2) * law.period)
        Cy = np.asarray(law.plant.C)[3:3 + n] @ Tc  # the tensions' deviations
        y_lo, y_hi, y_scale = -lam, upper - lam, lam
    qp = ConstrainedQP(Ad, Bd, Qc, R, terminal, p["horizon_samples"], u_lo, u_hi, du, Cy, y_lo,
                       y_hi, y_scale, p["soft_weight"])
    law.controller = MpcController(inputs, law.period, qp, Pc, equilibrium_signals(law.eq),
                                   equilibrium_commands(law.eq, inputs), Kc, law.design.name,
                                   system=law.system)
    # the gain the design reports (margins, closed loop) is the program's own, read from its
    # solutions; with the Riccati terminal cost it is the LQR's
    law.gain = law.controller.equivalent_gain()
    lqr = Kc @ Pc
    law.params = {"horizon_samples": int(p["horizon_samples"]),
                  "horizon_s": float(p["horizon_samples"] * law.design.sample_period_s),
                  "terminal_cost": p["terminal_cost"], "qp_variables": int(qp.i_s + qp.ny * qp.N),
                  "controllable_states": int(Ac.shape[0]),
                  "upper_tension_n": [float(v) for v in sc.force_n(upper)],
                  "equivalent_gain_vs_lqr": float(np.max(np.abs(law.gain - lqr))
                                                  / np.max(np.abs(lqr)))}


def mpc_report(law) -> dict:
    """The program of a model-predictive ``law`` for ``design --json``: horizon and sizes, the
    constraints in SI, and how far its unconstrained equivalent gain (``law.gain``, read from
    the program's own solutions) is from the LQR's, relative to the LQR's largest entry."""
    act = law.design.actuator
    bounds = {"tension_n": [0.0, law.params["upper_tension_n"]]}
    if act.kind == "reel-rate":
        bounds = {"tension_n (softened)": bounds["tension_n"],
                  "reel_rate_m_s": act.reel_rate_max_m_s,
                  "reel_rate_step_m_s": act.reel_accel_max_m_s2 * law.design.sample_period_s}
    return {**law.params, "constraints": bounds, "solver": "OSQP",
            "soft_weight": law.design.params["soft_weight"]}
