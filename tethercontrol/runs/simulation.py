"""Nonlinear simulation: :func:`simulate`, the one entry point for open and closed loop.

The public API speaks SI; the integration runs in the nondimensional Cartesian formulation of
:mod:`tethercontrol.model.massless`. :func:`simulate` validates its arguments, turns what the user
passed (a design name, a python-control system, a gain, an object, an estimator design) into the
loop parts (:mod:`tethercontrol.design.assembly`), and hands them to one of the runner's paths:

==========================================  =============================================
open loop                                   :func:`tethercontrol.results.open_loop.run_compiled` or
                                            :func:`~tethercontrol.results.open_loop.run_scipy`
a linear controller, no estimator           :func:`tethercontrol.loop.linear_runner.run_linear_compiled`
                                            (the whole loop compiled)
a linear controller on reels and the EKF    :func:`tethercontrol.loop.ekf_runner.run_ekf_compiled`
(spherical, censored update)                (the whole loop, filter included, compiled)
any other controller, or an estimator       :func:`tethercontrol.loop.python_loop.run_sampled`
a continuous-time controller                :func:`tethercontrol.loop.continuous.run_continuous`
==========================================  =============================================
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from .. import interrupts
from ..errors import ConfigurationError
from ..problem.build import build_problem
from ..problem.grid import output_grid
from ..problem.parameters import Reel, System
from ..results.open_loop import run_compiled, run_scipy
from ..results.result import SimulationResult, make_result

__all__ = ["simulate"]

LOOPS = ("auto", "compiled", "python")
#: tolerances accepted by :func:`simulate`: below 100 eps the error estimate is round-off; above
#: 1e-3 (rtol) or 1e-6 (atol, 1e-6 L_ref) the elastic vibration and the slack/taut events are no
#: longer resolved and a run can "succeed" with a meaningless history
RTOL_RANGE = (100 * np.finfo(float).eps, 1e-3)
ATOL_RANGE = (1e-20, 1e-6)


def _check_positive_number(name, value, allow_zero=False):
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ConfigurationError(f"{name} must be a number, got {value!r}")
    v = float(value)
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
    inputs: str | None = None,
    units: str = "si",
    actuator: dict | None = None,
    sample_period_s: float | None = None,
    loop: str = "auto",
    check_strain: bool = True,
    force: bool = False,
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
        Open loop: ``compiled`` is the numba DOP853 with event restarts, ``scipy``
        ``solve_ivp(DOP853)`` restarted at every located event (the reference), ``auto`` compiled
        except for a user-function reel program. Closed loops run on the compiled core (a
        continuous-time controller on ``solve_ivp``).
    max_steps : int
        Budget of accepted steps (compiled method).
    progress : callable or None
        Called with the completed fraction in [0, 1] during the run.
    controller : optional
        A shipped design name (``"lqr-reel-rate"``), a design file path or
        :class:`~tethercontrol.design.files.Design`; a python-control LTI system; a numpy gain (with
        ``inputs`` and ``units``); a :func:`~tethercontrol.design_lqr` result; or an object with
        the controller interface. See :mod:`tethercontrol.design.assembly` and the README.
    estimator : EstimatorDesign, str or None
        An EKF design (``"ekf"`` or a file): sensors and the filter run in the loop, and the
        controller, if any, acts on the estimate (and on the sensor readings).
    seed : int
        Seed of the sensor noise.
    estimate0 : array_like or None
        The filter's initial state (alpha, gamma, l, alpha', gamma', l'), nondimensional; by
        default the truth moved by the design's initial error in alpha and alpha'.
    inputs, units : str
        For a numpy gain: the actuator kind (``"tension"``, ``"reel-rate"``) and the units of the
        gain (``"si"``, ``"nondimensional"``).
    actuator : dict or None
        Actuator limits of a user controller (the keys of a design file's ``[actuator]``).
    sample_period_s : float or None
        Sample period of a user controller: a continuous LTI system is discretized (ZOH) at it.
    loop : {"auto", "compiled", "python"}
        How a linear controller's loop runs: ``compiled`` (no Python per sample; the default for
        linear controllers, without an estimator or with the shipped kind of EKF: spherical
        state, censored update, no bias states, on reel-rate actuators) or ``python`` (the
        per-sample reference, around filterpy's EKF object). Other estimators (the UKF, the
        EKF's other updates or states, tension servos) run in Python.
    check_strain : bool
        Stop with a SimulationError where a tether's strain reaches its
        ``tether.breaking_strain`` (default True; checked at the output samples). False runs on,
        for studies beyond the material's limit; the summary reports the largest strain either way.
    force : bool
        Allow more than :data:`~tethercontrol.problem.grid.MAX_SAMPLES` output samples (still refused
        if they would not fit in half the machine's memory).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ConfigurationError
        For invalid arguments.
    SimulationError
        If the integration fails, or a tether breaks; the message gives the reason and the
        orbit angle.
    Interrupted
        On Ctrl-C (a ``KeyboardInterrupt``), at the next pause; it carries the orbit angle.
    """
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    orbits = _check_positive_number("orbits", orbits)
    rtol = _check_positive_number("rtol", rtol)
    atol = _check_positive_number("atol", atol)
    if not RTOL_RANGE[0] <= rtol <= RTOL_RANGE[1]:
        raise ConfigurationError(f"rtol must be in [{RTOL_RANGE[0]:.3g}, {RTOL_RANGE[1]:g}] (the "
                                 f"range in which the results keep their accuracy), got {rtol!r}")
    if not ATOL_RANGE[0] <= atol <= ATOL_RANGE[1]:
        raise ConfigurationError(f"atol must be in [{ATOL_RANGE[0]:g}, {ATOL_RANGE[1]:g}] "
                                 f"(nondimensional states, lengths in L_ref), got {atol!r}")
    if isinstance(points_per_orbit, bool) or not isinstance(points_per_orbit, int | np.integer) \
            or points_per_orbit < 1:
        raise ConfigurationError(f"points_per_orbit must be an integer >= 1, got {points_per_orbit!r}")
    if method not in ("auto", "compiled", "scipy"):
        raise ConfigurationError(f"method must be 'auto', 'compiled' or 'scipy', got {method!r}")
    if loop not in LOOPS:
        raise ConfigurationError(f"loop must be one of {', '.join(LOOPS)}, got {loop!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigurationError(f"seed must be an integer >= 0, got {seed!r}")
    if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer) or max_steps < 1:
        raise ConfigurationError(f"max_steps must be an integer >= 1, got {max_steps!r}")
    if progress is not None and not callable(progress):
        raise ConfigurationError(f"progress must be a callable taking the completed fraction, or "
                                 f"None, got {type(progress).__name__}")
    if not isinstance(check_strain, bool) or not isinstance(force, bool):
        raise ConfigurationError(f"check_strain and force must be True or False, got "
                                 f"{check_strain!r} and {force!r}")
    t_eval = output_grid(orbits, points_per_orbit, system.n_tethers, force)
    with interrupts.deferred():  # Ctrl-C: Interrupted at the next pause, never inside numba
        return _dispatch(system, t_eval, rtol, atol, method, max_steps, progress, controller,
                         estimator, seed, estimate0, loop, check_strain,
                         dict(inputs=inputs, units=units, actuator=actuator,
                              sample_period_s=sample_period_s))


def _dispatch(system, t_eval, rtol, atol, method, max_steps, progress, controller, estimator,
              seed, estimate0, loop, check_strain, user):
    """The run itself, on the path that fits what was passed (the module's table)."""
    if controller is not None or estimator is not None:
        if method == "scipy":
            raise ConfigurationError("closed-loop runs use the compiled method; got method='scipy'")
        return _closed_loop(system, t_eval, controller, estimator, seed, estimate0, rtol, atol,
                            max_steps, progress, loop, check_strain, user)
    inputs, units, actuator, sample_period_s = (user[k] for k in ("inputs", "units", "actuator",
                                                                  "sample_period_s"))
    if any(v is not None for v in (inputs, actuator, sample_period_s)) or units != "si":
        raise ConfigurationError("inputs=, units=, actuator= and sample_period_s= need a controller")
    if system.reel.program == "function":
        if method == "compiled":
            raise ConfigurationError(
                "method='compiled' cannot run a reel program='function' (a Python callable); "
                "use method='scipy' or 'auto'"
            )
        method = "scipy"
    elif method == "auto":
        method = "compiled"
    prob = build_problem(system, check_strain)
    start = time.perf_counter()
    if method == "compiled":
        Y, events, nfev, nsteps = run_compiled(prob, t_eval, rtol, atol, max_steps, progress)
    else:
        Y, events, nfev, nsteps = run_scipy(prob, t_eval, rtol, atol, progress)
    wall = time.perf_counter() - start
    return make_result(system, prob, t_eval, Y, events, nfev, nsteps, wall, method, rtol, atol)


def _estimator_parts(estimator, prob, kind, seed, estimate0):
    from ..design.files import EstimatorDesign, load_estimator
    from ..estimation.ekf import Estimator
    from ..estimation.ukf import UnscentedEstimator
    from ..loop.sensors import TensionSensors

    design = estimator if isinstance(estimator, EstimatorDesign) else load_estimator(estimator)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed))))
    sensors = TensionSensors(design, prob.scaling, prob.n_tethers, rng)
    cls = UnscentedEstimator if design.kind == "ukf" else Estimator
    return design, sensors, cls(design, prob, kind == "tension", sensors, prob.y0[:6], estimate0)


def _closed_loop(system, t_eval, controller, estimator, seed, estimate0, rtol, atol, max_steps,
                 progress, loop, check_strain, user):
    # the loop parts import python-control and filterpy (about a second): only when asked
    from ..design.assembly import assemble_controller
    from ..loop.continuous import run_continuous
    from ..loop.ekf_runner import compiled_reason, run_ekf_compiled
    from ..loop.linear_runner import run_linear_compiled
    from ..loop.python_loop import run_sampled

    ctrl, act, info = assemble_controller(controller, system, **user)
    if ctrl is None and estimator is None:  # pragma: no cover - guarded by the caller
        raise ConfigurationError("a closed-loop run needs a controller or an estimator")
    if getattr(ctrl, "follows_program", False):
        # the law drives the reels along the case's program itself: the plant's reel is its
        prob = build_problem(system.replace(reel=Reel()), check_strain)
    else:
        if ctrl is not None and system.reel.program != "constant":
            raise ConfigurationError(
                f"controller {info['name']!r} is designed about a fixed-length equilibrium; case "
                f"{system.name!r} has reel.program={system.reel.program!r} (use a constant-length "
                "case, or a law that follows the program: retrieval-lqr)")
        prob = build_problem(system, check_strain)
    est_design = sensors = est = None
    if estimator is not None:
        est_design, sensors, est = _estimator_parts(estimator, prob, act.kind if act else None,
                                                    seed, estimate0)
    linear = ctrl is not None and ctrl.linear_form() is not None
    why_python = None if est is None else compiled_reason(est, ctrl, act)
    if loop == "compiled" and (not linear or why_python is not None):
        raise ConfigurationError(
            "loop='compiled' needs a linear controller, with no estimator or the EKF that runs "
            f"compiled: {why_python or 'the controller is not linear'}")
    if loop != "auto" and ctrl is not None and ctrl.period == 0.0:
        raise ConfigurationError(f"loop={loop!r} is for a sampled controller; a continuous-time one "
                                 "runs inside the right-hand side on solve_ivp (leave loop='auto')")
    start = time.perf_counter()
    if ctrl is not None and ctrl.period == 0.0:
        if est is not None:
            raise ConfigurationError("a continuous-time law cannot run on a sampled estimator; "
                                     "give the design a sample_period_s > 0")
        path = "continuous"
        out = run_continuous(prob, t_eval, ctrl, act, rtol, atol, progress)
    elif linear and est is None and loop != "python":
        path = "compiled"
        out = run_linear_compiled(prob, t_eval, ctrl, act, rtol, atol, max_steps, progress)
    elif est is not None and why_python is None and loop != "python":
        path = "compiled"
        _check_samples(t_eval[-1], prob.scaling.theta(est_design.sensor_period_s))
        out = run_ekf_compiled(prob, t_eval, ctrl, act, rtol, atol, max_steps, est, sensors,
                               est_design, progress)
    else:
        path = "python"
        _check_samples(t_eval[-1], prob.scaling.theta(est_design.sensor_period_s)
                       if est_design is not None else ctrl.period)
        out = run_sampled(prob, t_eval, ctrl, act, rtol, atol, max_steps, progress, est, sensors,
                          est_design)
    wall = time.perf_counter() - start
    result = make_result(system, prob, t_eval, out.Y, out.events, out.nfev, out.nsteps, wall,
                         out.method, rtol, atol, lam=out.lam, strain=out.strain,
                         unstretched=out.unstretched)
    result.extra.update(out.extra)
    if ctrl is not None:
        result.controller = {**info, "samples": out.samples or None,
                             "switches": int(ctrl.switches),
                             "reel_travel_m": prob.scaling.length_m(out.travel).tolist(),
                             "acts_on": "estimate" if est is not None else "truth",
                             "loop": path}
        result.message += f"; closed loop with {info['name']!r}"
    if est is not None:
        _estimator_results(result, out, est, est_design, seed)
    return result


def _check_samples(theta_end, period):
    """Refuse a loop of more than 5e7 samples (its per-sample records alone would take
    gigabytes)."""
    samples = theta_end / period
    if samples > 5e7:
        raise ConfigurationError(f"{samples:.3g} samples requested; at most 5e7")


def _estimator_results(result, out, est, est_design, seed):
    e = out.estimate
    unwrapped = np.unwrap(e[:, 0])
    # on the truth's branch of the angle: shift by whole turns only
    turns = np.round((result.alpha_rad[0] - unwrapped[0]) / (2 * math.pi))
    result.extra["alpha_est_rad"] = unwrapped + 2 * math.pi * turns
    result.extra["alpha_dtheta_est"] = e[:, 1]
    result.extra["alpha_std_rad"] = e[:, 2]
    result.extra["alpha_dtheta_std"] = e[:, 3]
    if est.roll_estimated:  # roll taken as known is the truth's, to 1e-4: not worth a column
        for k, key in enumerate(("gamma_est_rad", "gamma_dtheta_est", "gamma_std_rad",
                                 "gamma_dtheta_std"), 4):
            result.extra[key] = e[:, k]
    trace = out.trace
    result.estimator_trace = trace
    nis = trace["nis"]
    result.estimator = {
        "name": est_design.name,
        "state": est_design.state,
        "seed": int(seed),
        "samples": len(nis),
        "gated": int(est.gated),
        "diverged": est.diverged_theta is not None,
        "diverged_theta": est.diverged_theta,
        "mean_nis": float(np.mean(nis)),
        "nis_dimension": est.nz,
        "mean_nees": float(np.mean(trace["nees"])),
        "nees_dimension": 6,
        "mean_nees_pitch": float(np.mean(trace["nees_pitch"])),
        "inflated_samples": int(np.count_nonzero(trace["inflation"] > 1.0)),
        "rms_alpha_error_rad": float(np.sqrt(np.mean(np.square(trace["alpha_err"])))),
        "rms_alpha_dtheta_error": float(np.sqrt(np.mean(np.square(trace["alpha_dtheta_err"])))),
    }
    result.message += f"; {est_design.name} estimator, seed {seed}"
