"""Nonlinear simulation: :func:`simulate` and :class:`SimulationResult`.

The public API speaks SI; the integration runs in the nondimensional Cartesian formulation of
:mod:`tethercontrol.dynamics` with the compiled integrator of :mod:`tethercontrol.integrator`
(or, with ``method="scipy"``, with :func:`scipy.integrate.solve_ivp`).
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from . import dynamics, integrator, kinematics
from .errors import ConfigurationError, SimulationError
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
    P = np.array([t.attachment_m for t in system.tethers]) / sc.length_ref_m
    delta = np.array([t.axial_stiffness_n for t in system.tethers]) / sc.force_ref_n
    l0 = np.array([t.length_m for t in system.tethers]) / sc.length_ref_m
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
    return float(ell * sc.length_ref_m)


def build_problem(system: System) -> Problem:
    """Nondimensional parameters and initial state of ``system``."""
    sc = system.scaling
    tethers = system.tethers
    n = len(tethers)
    P = np.array([t.attachment_m for t in tethers], float) / sc.length_ref_m
    delta = np.array([t.axial_stiffness_n for t in tethers], float) / sc.force_ref_n
    eta = np.array([t.damping_s for t in tethers], float) * sc.orbital_rate_rad_s
    reel = system.reel
    kreel = np.full(n, reel.rate_constant if reel.program == "exponential" else 0.0)
    act = dynamics.actuator_table(n)
    l0 = np.array([t.length_m for t in tethers], float) / sc.length_ref_m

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
        length_function = lambda th: np.asarray(lf(th), float) / sc.length_ref_m  # noqa: E731
        if rf is not None:
            rate_function = lambda th: np.asarray(rf(th), float) / sc.length_ref_m  # noqa: E731
    return Problem(sc, P, delta, eta, kreel, act, y0, length_function, rate_function)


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


def _check_positive_number(name, value, allow_zero=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ConfigurationError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return v


def simulate(
    system: System,
    orbits: float = 2.0,
    *,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    points_per_orbit: int = 2000,
    method: str = "auto",
    max_steps: int = 50_000_000,
    progress: Callable[[float], None] | None = None,
    controller=None,
    estimator=None,
    seed: int = 0,
    estimate0=None,
) -> SimulationResult:
    """Simulate the nonlinear system for ``orbits`` orbits, open loop or in closed loop.

    Parameters
    ----------
    system : System
        The case (see :func:`tethercontrol.case`).
    orbits : float
        Duration in orbits (``theta`` runs from 0 to ``2 pi orbits``), > 0.
    rtol, atol : float
        Relative and absolute tolerances, as in :func:`scipy.integrate.solve_ivp`; ``atol``
        applies to the nondimensional state (lengths in units of ``L_ref``).
    points_per_orbit : int
        Output samples per orbit (the integrator's steps are independent of it).
    method : {"auto", "compiled", "scipy"}
        ``compiled``: the numba DOP853 with event restarts. ``scipy``: ``solve_ivp(DOP853)``
        restarted at every located event (the reference). ``auto``: compiled, except for a
        user-function reel program, which needs ``scipy`` because the callable is Python code.
    max_steps : int
        Budget of accepted steps (compiled method).
    progress : callable or None
        Called with the completed fraction in [0, 1] during the run.
    controller : Design, str or None
        A feedback law (a :class:`tethercontrol.laws.Design`, a shipped design name such as
        ``"onoff"``, or a design file path): the run is then the sampled-data closed loop of
        :func:`tethercontrol.closedloop.simulate_closed_loop` (compiled method only).
    estimator : EstimatorDesign, str or None
        An EKF design (``"ekf"`` or a file): sensors and the filter run in the loop, and the
        controller, if any, acts on the estimate.
    seed : int
        Seed of the sensor noise.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ConfigurationError
        For invalid arguments.
    SimulationError
        If the integration fails; the message gives the reason and the orbit angle.
    """
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    orbits = _check_positive_number("orbits", orbits)
    rtol = _check_positive_number("rtol", rtol)
    atol = _check_positive_number("atol", atol)
    if rtol < 100 * np.finfo(float).eps:
        raise ConfigurationError(f"rtol must be >= {100 * np.finfo(float).eps:.3g}, got {rtol!r}")
    if isinstance(points_per_orbit, bool) or not isinstance(points_per_orbit, int | np.integer) \
            or points_per_orbit < 1:
        raise ConfigurationError(f"points_per_orbit must be an integer >= 1, got {points_per_orbit!r}")
    if method not in ("auto", "compiled", "scipy"):
        raise ConfigurationError(f"method must be 'auto', 'compiled' or 'scipy', got {method!r}")
    if controller is not None or estimator is not None:
        if method == "scipy":
            raise ConfigurationError("closed-loop runs use the compiled method; got method='scipy'")
        from .closedloop import simulate_closed_loop  # imports python-control: only when asked

        return simulate_closed_loop(system, controller, orbits, estimator=estimator, seed=seed,
                                    estimate0=estimate0,
                                    rtol=rtol, atol=atol, points_per_orbit=points_per_orbit,
                                    max_steps=max_steps, progress=progress)
    if system.reel.program == "function":
        if method == "compiled":
            raise ConfigurationError(
                "method='compiled' cannot run a reel program='function' (a Python callable); "
                "use method='scipy' or 'auto'"
            )
        method = "scipy"
    elif method == "auto":
        method = "compiled"

    t_eval = output_grid(orbits, points_per_orbit)
    prob = build_problem(system)

    start = time.perf_counter()
    if method == "compiled":
        Y, events, nfev, nsteps = _run_compiled(prob, t_eval, rtol, atol, max_steps, progress)
    else:
        Y, events, nfev, nsteps = _run_scipy(prob, t_eval, rtol, atol, progress)
    wall = time.perf_counter() - start
    return make_result(system, prob, t_eval, Y, events, nfev, nsteps, wall, method, rtol, atol)


def output_grid(orbits: float, points_per_orbit: int) -> np.ndarray:
    """The output orbit angles ``theta`` of a run: ``points_per_orbit`` per orbit, both ends in."""
    n_out = max(2, int(round(points_per_orbit * orbits)) + 1)
    if n_out > MAX_SAMPLES:
        raise ConfigurationError(
            f"orbits * points_per_orbit = {orbits:g} * {points_per_orbit} asks for {n_out} output "
            f"samples; at most {MAX_SAMPLES:.0e} are allowed (lower points_per_orbit)"
        )
    return np.linspace(0.0, 2.0 * math.pi * orbits, n_out)


def _run_compiled(prob, t_eval, rtol, atol, max_steps, progress, n_chunks=None):
    """The compiled integrator over ``t_eval``; with ``progress``, paused ``n_chunks`` times to
    report (pausing does not change a single step: the integrator resumes where it stopped)."""
    theta_end = t_eval[-1]
    if n_chunks is None:
        n_chunks = 50 if progress is not None else 1
    pauses = np.linspace(0.0, theta_end, n_chunks + 1)[1:]
    y = prob.y0.copy()
    t = 0.0
    h = 0.0
    side = np.zeros(prob.n_tethers)
    Ys = []
    ev_t, ev_j, ev_d = [], [], []
    nfev = nsteps = 0
    i_done = 0
    for t_pause in pauses:
        if t >= t_pause:
            continue
        status, t, y, h, ye, n_filled, et, ej, ed, nf, ns = integrator.integrate(
            y, t, theta_end, t_pause, h, side, t_eval[i_done:], rtol, atol, max_steps - nsteps,
            prob.P, prob.delta, prob.eta, prob.kreel, prob.act,
        )
        nfev += nf
        nsteps += ns
        if status != integrator.STATUS_OK:
            raise SimulationError(
                f"integration failed at theta={t:.6g} rad ({t / (2 * math.pi):.4g} orbits): "
                f"{integrator.STATUS_MESSAGES[status]}"
            )
        ye = ye[:n_filled]
        if not np.all(np.isfinite(ye)):
            raise SimulationError(f"integration produced non-finite states before theta={t:.6g} rad")
        i_done += n_filled
        Ys.append(ye)
        ev_t.append(et)
        ev_j.append(ej)
        ev_d.append(ed)
        if progress is not None:
            progress(min(1.0, t / theta_end))
    events = (np.concatenate(ev_t), np.concatenate(ev_j), np.concatenate(ev_d))
    return np.concatenate(Ys), events, nfev, nsteps


def scipy_rhs(prob: Problem, rhs=None):
    """The right-hand side as a ``fun(theta, y)`` for :func:`scipy.integrate.solve_ivp`.

    ``rhs`` defaults to the compiled :func:`tethercontrol.dynamics.state_derivative`; pass its
    ``.py_func`` for the plain-Python version. For a user-function reel program the unstretched
    lengths come from the function and their states are ignored.
    """
    rhs = rhs or dynamics.state_derivative
    P, delta, eta, kreel, act = prob.P, prob.delta, prob.eta, prob.kreel, prob.act
    n = prob.y0.size
    lf = prob.length_function
    if lf is None:
        def fun(t, y):
            out = np.empty(n)
            rhs(t, y, out, P, delta, eta, kreel, act)
            return out
    else:
        zeros = np.zeros(prob.n_tethers)

        def fun(t, y):
            yy = y.copy()
            yy[6:] = lf(t)
            out = np.empty(n)
            rhs(t, yy, out, P, delta, eta, zeros, _function_actuators(prob, t))
            return out
    return fun


def _function_actuators(prob: Problem, theta: float) -> np.ndarray:
    """Actuator table of a user-function reel program at ``theta`` (its rates, if given)."""
    rf = prob.rate_function
    return dynamics.actuator_table(prob.n_tethers, None if rf is None else rf(theta))


def _scipy_events(prob: Problem, slack=None):
    slack = slack or dynamics.slack_functions
    P, eta, kreel, act = prob.P, prob.eta, prob.kreel, prob.act
    lf = prob.length_function
    zeros = np.zeros(prob.n_tethers)

    def make(j):
        def ev(t, y):
            g = np.empty(prob.n_tethers)
            if lf is None:
                slack(t, y, g, P, eta, kreel, act)
            else:
                yy = y.copy()
                yy[6:] = lf(t)
                slack(t, yy, g, P, eta, zeros, _function_actuators(prob, t))
            return g[j]
        return ev

    return [make(j) for j in range(prob.n_tethers)]


def _run_scipy(prob, t_eval, rtol, atol, progress, rhs=None, slack=None):
    """solve_ivp(DOP853), restarted from each located slack/taut event."""
    fun = scipy_rhs(prob, rhs)
    evs = _scipy_events(prob, slack)
    theta_end = t_eval[-1]
    t = 0.0
    y = prob.y0.copy()
    Ys = []
    ev_t, ev_j, ev_d = [], [], []
    nfev = 0
    i_eval = 0
    # Which side of each transition the state is on. After a restart on an event the event
    # function is ~0 at the restart point; the side of the tether that switched is taken from the
    # event, not from the sign of that round-off value.
    side = np.array([1.0 if e(t, y) > 0 else -1.0 for e in evs])
    while True:
        terminal = []
        for j, e in enumerate(evs):
            def wrapped(tt, yy, e=e, s=side[j], t_start=t):
                return s if tt == t_start else e(tt, yy)
            wrapped.terminal = True
            terminal.append(wrapped)
        te = t_eval[i_eval:]
        sol = solve_ivp(fun, (t, theta_end), y, method="DOP853", t_eval=te, rtol=rtol, atol=atol,
                        events=terminal)
        nfev += sol.nfev
        if sol.status == -1:
            where = sol.t[-1] if np.asarray(sol.t).size else t
            raise SimulationError(f"solve_ivp failed at theta={where:.6g} rad: {sol.message}")
        n_new = np.asarray(sol.t).size
        if n_new:
            Ys.append(np.asarray(sol.y).T)
        i_eval += n_new
        if sol.status != 1:
            break
        hits = [(float(tk[0]), k) for k, tk in enumerate(sol.t_events) if tk.size]
        j = min(hits)[1]
        t = float(sol.t_events[j][0])
        y = sol.y_events[j][0].copy()
        ev_t.append(t)
        ev_j.append(j)
        ev_d.append(-int(side[j]))
        side = np.array([1.0 if e(t, y) > 0 else -1.0 for e in evs])
        side[j] = float(ev_d[-1])
        if progress is not None:
            progress(t / theta_end)
    if progress is not None:
        progress(1.0)
    Y = np.concatenate(Ys)
    if not np.all(np.isfinite(Y)):
        raise SimulationError("solve_ivp produced non-finite states")
    if prob.length_function is not None:
        Y[:, 6:] = np.array([prob.length_function(t) for t in t_eval])
    # solve_ivp does not report its number of steps
    return Y, (np.array(ev_t), np.array(ev_j, dtype=int), np.array(ev_d, dtype=int)), nfev, None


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
                                                   prob.eta, zeros, _function_actuators(prob, t))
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
