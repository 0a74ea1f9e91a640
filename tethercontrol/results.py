"""The result of a simulation: :class:`SimulationResult`, SI time histories with named columns."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field

import numpy as np

from . import dynamics, integrator, kinematics
from .errors import SimulationError
from .parameters import System
from .problem import function_actuators


@dataclass
class SimulationResult:
    """Time history of a nonlinear simulation, in SI (angles in rad, rates per unit of theta).

    Attributes
    ----------
    theta : ndarray, shape (n,)
        Orbit angle [rad] since the start.
    time_s : ndarray
        Time [s].
    alpha_rad, gamma_rad : ndarray
        Pitch (unwrapped) and roll [rad].
    length_m : ndarray
        Distance ``L`` of the subsatellite from the orbiter's centre of mass [m].
    alpha_dtheta, gamma_dtheta : ndarray
        Pitch and roll rates in units of the orbital rate.
    length_rate_m_s : ndarray
        dL/dt [m/s].
    tension_n, strain, unstretched_length_m : ndarray, shape (n, N)
        Tether tensions [N], strains [-] and unstretched lengths [m].
    events : list of dict
        Every slack/taut transition: ``{"theta": ..., "time_s": ..., "tether": j (from 1),
        "kind": "slack" | "taut"}``.
    nfev : int
        Right-hand-side evaluations.
    nsteps : int or None
        Accepted steps (None with ``method="scipy"``: ``solve_ivp`` does not report them).
    wall_s : float
        Wall-clock time of the integration [s].
    success : bool
        Always True for a returned result (a failed run raises :class:`SimulationError`).
    message : str
        How the integration ended and with which method.
    state : ndarray, shape (n, 6 + N)
        Nondimensional Cartesian states (see :mod:`tethercontrol.dynamics`).
    extra : dict of ndarray
        Further named columns of a closed-loop run (commanded and delivered actuator values,
        the controller's switching state), written to the CSV after the others.
    controller : dict or None
        For a closed-loop run: the design's name, law, actuator, switch count and reel travel.
    """

    system: System
    theta: np.ndarray
    time_s: np.ndarray
    alpha_rad: np.ndarray
    gamma_rad: np.ndarray
    length_m: np.ndarray
    alpha_dtheta: np.ndarray
    gamma_dtheta: np.ndarray
    length_rate_m_s: np.ndarray
    tension_n: np.ndarray
    strain: np.ndarray
    unstretched_length_m: np.ndarray
    events: list = field(default_factory=list)
    nfev: int = 0
    nsteps: int | None = 0
    wall_s: float = 0.0
    success: bool = True
    message: str = ""
    method: str = "compiled"
    rtol: float = 0.0
    atol: float = 0.0
    state: np.ndarray | None = field(default=None, repr=False)
    extra: dict = field(default_factory=dict)
    controller: dict | None = None
    estimator: dict | None = None
    estimator_trace: dict | None = field(default=None, repr=False)

    @property
    def n_tethers(self) -> int:
        return self.tension_n.shape[1]

    def columns(self) -> dict[str, np.ndarray]:
        """The history as named columns (the CSV layout)."""
        cols = {
            "theta_rad": self.theta,
            "time_s": self.time_s,
            "alpha_rad": self.alpha_rad,
            "gamma_rad": self.gamma_rad,
            "length_m": self.length_m,
            "alpha_dtheta": self.alpha_dtheta,
            "gamma_dtheta": self.gamma_dtheta,
        }
        for prefix, arr, suffix in (
            ("tension", self.tension_n, "_n"),
            ("strain", self.strain, ""),
            ("unstretched", self.unstretched_length_m, "_m"),
        ):
            for j in range(self.n_tethers):
                cols[f"{prefix}_{j + 1}{suffix}"] = arr[:, j]
        cols.update(self.extra)
        return cols

    def to_csv(self, path) -> None:
        """Write the history to ``path`` as CSV with a header row (SI units in the names)."""
        cols = self.columns()
        names = list(cols)
        data = np.column_stack([cols[k] for k in names])
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for row in data:
                w.writerow([repr(float(v)) for v in row])

    def event_counts(self) -> dict[str, list[int]]:
        """Number of slack and taut transitions per tether."""
        n = self.n_tethers
        slack = [0] * n
        taut = [0] * n
        for e in self.events:
            (slack if e["kind"] == "slack" else taut)[e["tether"] - 1] += 1
        return {"slack": slack, "taut": taut}

    def summary(self) -> dict:
        """JSON-ready summary: case, parameters, tension and angle extremes, events, cost."""
        return {
            "case": self.system.name,
            "parameters": self.system.to_dict(),
            "axial_stiffness_n": [t.axial_stiffness_n for t in self.system.tethers],
            "orbits": float(self.theta[-1] / (2 * math.pi)),
            "method": self.method,
            "rtol": self.rtol,
            "atol": self.atol,
            "mean_tension_n": self.tension_n.mean(axis=0).tolist(),
            "max_tension_n": self.tension_n.max(axis=0).tolist(),
            "mean_total_tension_n": float(self.tension_n.sum(axis=1).mean()),
            "max_abs_alpha_rad": float(np.max(np.abs(self.alpha_rad))),
            "max_abs_gamma_rad": float(np.max(np.abs(self.gamma_rad))),
            "min_length_m": float(self.length_m.min()),
            "max_length_m": float(self.length_m.max()),
            "event_counts": self.event_counts(),
            "nfev": int(self.nfev),
            "nsteps": None if self.nsteps is None else int(self.nsteps),
            "wall_s": float(self.wall_s),
            "success": bool(self.success),
            "message": self.message,
            "min_tension_n": self.tension_n.min(axis=0).tolist(),
            "controller": self.controller,
            "estimator": self.estimator,
        }

    def plot(self, kind: str = "overview"):
        """Plot the history; see :func:`tethercontrol.plotting.plot_result`. Returns the figure."""
        from .plotting import plot_result

        return plot_result(self, kind=kind)


def make_result(system, prob, t_eval, Y, events, nfev, nsteps, wall, method, rtol, atol,
                lam=None, strain=None):
    """Assemble a :class:`SimulationResult` from nondimensional states (and, if the caller has
    them, tensions and strains: the closed loop changes its actuators from sample to sample)."""
    sc = prob.scaling
    if Y.shape[0] != t_eval.size:
        raise SimulationError(
            f"internal error: {Y.shape[0]} output samples for {t_eval.size} requested times"
        )
    if lam is None and prob.length_function is None:
        lam, strain = dynamics.tensions_and_strains(t_eval, Y, prob.P, prob.delta, prob.eta,
                                                    prob.kreel, prob.act)
    elif lam is None:
        n = prob.n_tethers
        lam = np.empty((Y.shape[0], n))
        strain = np.empty_like(lam)
        zeros = np.zeros(n)
        for i, t in enumerate(t_eval):
            li, si = dynamics.tensions_and_strains(t_eval[i:i + 1], Y[i:i + 1], prob.P, prob.delta,
                                                   prob.eta, zeros, function_actuators(prob, t))
            lam[i], strain[i] = li[0], si[0]
    alpha, gamma, ell, dalpha, dgamma, dell = kinematics.angles(Y[:, :3], Y[:, 3:6])
    ev_t, ev_j, ev_d = events
    ev_list = [
        {
            "theta": float(t),
            "time_s": float(sc.time_s(t)),
            "tether": int(j) + 1,
            "kind": "taut" if d > 0 else "slack",
        }
        for t, j, d in zip(ev_t, ev_j, ev_d, strict=True)
    ]
    return SimulationResult(
        system=system,
        theta=t_eval,
        time_s=sc.time_s(t_eval),
        alpha_rad=np.unwrap(alpha),
        gamma_rad=gamma,
        length_m=sc.length_m(ell),
        alpha_dtheta=dalpha,
        gamma_dtheta=dgamma,
        length_rate_m_s=sc.length_rate_m_s(dell),
        tension_n=sc.force_n(lam),
        strain=strain,
        unstretched_length_m=sc.length_m(Y[:, 6:]),
        events=ev_list,
        nfev=int(nfev),
        nsteps=None if nsteps is None else int(nsteps),
        wall_s=wall,
        success=True,
        message=f"{integrator.STATUS_MESSAGES[integrator.STATUS_OK]} ({method} DOP853, "
        f"{len(ev_list)} slack/taut events located)",
        method=method,
        rtol=rtol,
        atol=atol,
        state=Y,
    )
