"""Nonlinear simulation: :func:`simulate`, the one entry point for open and closed loop.

The public API speaks SI; the integration runs in the nondimensional Cartesian formulation of
:mod:`tethercontrol.model.massless`. :func:`simulate` validates its arguments, turns what the
user passed (a design name, a python-control system, a gain, an object, an estimator design)
into the loop parts (:mod:`tethercontrol.design.assembly`), and hands them to the run path that
fits them (:mod:`tethercontrol.runs.paths`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np

from .. import interrupts
from ..errors import ConfigurationError, SimulationError
from ..integrate.integrator import Settings
from ..loop.actuators import WinchTension
from ..loop.mpc import merged_stats
from ..problem.build import build_problem
from ..problem.grid import output_grid
from ..problem.parameters import Reel, System
from ..results.result import SimulationResult, make_result
from .cuts import break_rebinder, clear_cut_strains, may_break, plan_cuts, record_cuts
from .paths import PATHS, LoopParts, choose_path
from .sensor_faults import plan_sensor_faults, record_sensor_faults

__all__ = ["check_orbits", "simulate"]

LOOPS = ("auto", "compiled", "python")
#: the longest run, in orbits (a million orbits of a low Earth orbit are 170 years)
MAX_ORBITS = 1e6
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
    orbits : float, optional
        Duration in orbits (2 pi of orbit angle each), in ``(0, 1e6]``; default 2.
    rtol, atol : float, optional
        Tolerances as in :func:`scipy.integrate.solve_ivp` (defaults 1e-9, 1e-11); ``atol``
        applies to the nondimensional state (lengths in units of ``L_ref``).
    points_per_orbit : int, optional
        Output samples per orbit (the integrator's steps are independent of it); default 2000.
    method : {"auto", "compiled", "scipy"}, optional
        Open loop: the compiled DOP853 with event restarts, or ``solve_ivp(DOP853)`` restarted
        at every located event (the reference; ``"auto"``, the default, takes it for a
        user-function reel program only). A closed loop refuses ``"scipy"``.
    max_steps : int, optional
        Budget of accepted steps; default 5e7.
    progress : callable or None, optional
        Called with the completed fraction in [0, 1] during the run; default None.
    controller : str, Design, control.LTI, ndarray, LQRDesign or object, optional
        A shipped design name (``"lqr-reel-rate"``), a design file or
        :class:`~tethercontrol.design.files.Design`, a python-control LTI system, a numpy gain,
        a :func:`~tethercontrol.design_lqr` result, or an object with the controller interface
        (:mod:`tethercontrol.design.assembly`). Default None: open loop.
    estimator : EstimatorDesign, str or None, optional
        An estimator design (``"ekf"``, ``"ukf"`` or a file): sensors and the filter run in the
        loop, and the controller, if any, acts on the estimate and the readings.
    seed : int, optional
        Seed of the sensor noise, >= 0; default 0.
    estimate0 : array_like or None, optional
        The filter's initial ``(alpha, gamma, l, alpha', gamma', l')``, nondimensional; by
        default the truth moved by the design's initial error.
    inputs, units : str or None, optional
        For a numpy gain: the actuator kind it commands (``"tension"``, ``"reel-rate"``) and
        its units (``"si"``, the default, or ``"nondimensional"``).
    actuator : dict or None, optional
        For a user's controller: its actuator's limits (a design file's ``[actuator]`` keys, SI).
    sample_period_s : float or None, optional
        For a continuous LTI system: the sample period [s] it is discretized at (ZOH).
    loop : {"auto", "compiled", "python"}, optional
        ``compiled`` runs the loop with no Python per sample: a linear controller, ``onoff`` or
        ``retrieval-lqr``'s schedule, with no estimator, the shipped EKF or UKF on reels, or the
        EKF on tension servos; ``python`` is the per-sample reference around filterpy's objects
        (every other law and estimator runs there); ``auto`` (the default)
        takes the compiled loop where it can. A continuous-time law runs on ``solve_ivp``.
    check_strain : bool, optional
        Stop with a :class:`~tethercontrol.TetherBroke` where a tether reaches its
        ``tether.breaking_strain`` (default True); False runs on.
    force : bool, optional
        Allow more than :data:`~tethercontrol.problem.grid.MAX_SAMPLES` output samples (still
        refused if they would not fit in half the machine's memory). Default False.

    Returns
    -------
    SimulationResult
        The SI time history, the located slack/taut events and how the integration ended.

    Raises
    ------
    ConfigurationError
        For invalid arguments (the message names the argument and what is allowed).
    SimulationError
        If the integration or the estimator's propagation fails, or a tether breaks
        (:class:`~tethercontrol.TetherBroke`); the message gives the reason and where.
    Interrupted
        On Ctrl-C (a ``KeyboardInterrupt``), at the next pause; it carries the orbit angle.
    """
    _check_arguments(system, orbits, rtol, atol, points_per_orbit, method, loop, seed,
                     max_steps, progress, check_strain, force)
    t_eval = output_grid(float(orbits), points_per_orbit, system.n_tethers, force)
    with interrupts.deferred():  # Ctrl-C: Interrupted at the next pause, never inside numba
        return _dispatch(system, t_eval, Settings(float(rtol), float(atol), max_steps), method,
                         progress, controller, estimator, seed, estimate0, loop, check_strain,
                         dict(inputs=inputs, units=units, actuator=actuator,
                              sample_period_s=sample_period_s))


def check_orbits(orbits) -> float:
    """``orbits`` as a float, refused unless a number in ``(0, MAX_ORBITS]``."""
    if _check_positive_number("orbits", orbits) > MAX_ORBITS:
        raise ConfigurationError(f"orbits must be in (0, {MAX_ORBITS:g}], got {orbits!r}")
    return float(orbits)


def _check_arguments(system, orbits, rtol, atol, points_per_orbit, method, loop, seed,
                     max_steps, progress, check_strain, force):
    """Refuse, with what is allowed, the arguments of :func:`simulate` that are not."""
    if not isinstance(system, System):
        raise ConfigurationError(f"system must be a tethercontrol.System, got {type(system).__name__}")
    check_orbits(orbits)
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


def _dispatch(system, t_eval, settings, method, progress, controller, estimator, seed,
              estimate0, loop, check_strain, user):
    """The run itself, on the path (:mod:`tethercontrol.runs.paths`) that fits what was passed."""
    if controller is None and estimator is None and (
            any(user[k] is not None for k in ("inputs", "actuator", "sample_period_s"))
            or user["units"] != "si"):
        raise ConfigurationError("inputs=, units=, actuator= and sample_period_s= need a controller")
    parts, info, prob = _parts(system, controller, estimator, seed, estimate0, check_strain, user)
    if system.winches and parts.actuator is not None and parts.actuator.kind == "tension":
        parts = _tension_on_winches(system, parts, info, prob)
    elif parts.actuator is not None:
        torque = [w.tether for w in system.winches if w.drive == "torque"]
        if torque:
            raise ConfigurationError(
                f"controller {info['name']!r} commands reel rates, and winch.{torque[0]}.drive = "
                "'torque' has no speed loop to follow them: give drive = 'speed', or a tension "
                "law")
    cuts = plan_cuts(system, t_eval[-1], controller, parts)
    breakable = may_break(system, check_strain)
    rebind = break_rebinder(system, controller, parts) if breakable else None
    parts = dataclasses.replace(parts, cuts=cuts, rebind=rebind)
    if parts.estimator_design is not None:
        plan_sensor_faults(parts.estimator_design, parts.sensors, system, prob, t_eval[-1])
    path = choose_path(parts, method, loop, system.reel.program == "function")
    if system.winches and path == "continuous":
        raise ConfigurationError("a continuous-time law (sample_period_s = 0) cannot run on a "
                                 "case with winches: give the design a sample_period_s > 0")
    if (cuts or breakable) and path not in ("open-compiled", "linear-compiled",
                                            "filter-compiled", "python"):
        raise ConfigurationError(f"a tether cut (or tether.on_break = \"cut\") runs on the "
                                 f"compiled integrator or a sampled loop, not on the {path!r} "
                                 "path (method='scipy' or a continuous-time law)")
    if path in ("filter-compiled", "python"):
        est_design = parts.estimator_design
        _check_samples(t_eval[-1], prob.scaling.theta(est_design.sensor_period_s)
                       if est_design is not None else parts.controller.period)
    start = time.perf_counter()
    out = PATHS[path](prob, t_eval, parts, settings, progress)
    wall = time.perf_counter() - start
    if isinstance(parts.actuator, WinchTension):
        _check_first_segments(prob, out.Y, t_eval)
    if cuts:
        clear_cut_strains(out.strain, t_eval, cuts, out.cuts)
    if out.breaks:
        clear_cut_strains(out.strain, t_eval, out.breaks, [c.theta for c in out.breaks])
    result = make_result(system, prob, t_eval, out.Y, out.events, out.nfev, out.nsteps, wall,
                         out.method, settings.rtol, settings.atol, lam=out.lam,
                         strain=out.strain, unstretched=out.unstretched)
    result.extra.update(out.extra)
    if cuts or out.breaks:
        record_cuts(result, cuts, out.cuts, prob.scaling, out.breaks)
    ctrl, est = parts.controller, parts.estimator
    if ctrl is not None:
        # (a break in the run's last sample has no law after it)
        after = [c.controller for c in list(cuts) + out.breaks if c.controller is not None]
        switches = int(ctrl.switches) + sum(int(c.switches) for c in after)
        result.controller = {**info, "samples": out.samples or None,
                             "switches": switches,
                             "reel_travel_m": prob.scaling.length_m(out.travel).tolist(),
                             "acts_on": "estimate" if est is not None else "truth",
                             "loop": {"linear-compiled": "compiled",
                                      "filter-compiled": "compiled"}.get(path, path)}
        if hasattr(ctrl, "stats"):  # (a model-predictive law: its programs' record)
            result.controller["mpc"] = merged_stats([ctrl] + after)
        result.message += f"; closed loop with {info['name']!r}"
    if est is not None:
        _estimator_results(result, out, est, parts.estimator_design, seed)
        record_sensor_faults(result, parts.estimator_design, out.trace, t_eval, prob.scaling,
                             system.orbit.rate_rad_s)
    return result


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


def _parts(system, controller, estimator, seed, estimate0, check_strain, user):
    """The loop's parts (:class:`~tethercontrol.runs.paths.LoopParts`), the controller's
    description for the summary, and the problem they run on."""
    if controller is None and estimator is None:
        return LoopParts(), None, build_problem(system, check_strain)
    # the loop parts import python-control and filterpy (about a second): only when asked
    from ..design.assembly import assemble_controller

    ctrl, act, info = assemble_controller(controller, system, **user)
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
    if estimator is None:
        return LoopParts(ctrl, act), info, prob
    est_design, sensors, est = _estimator_parts(estimator, prob, act.kind if act else None,
                                                seed, estimate0)
    return LoopParts(ctrl, act, est, sensors, est_design), info, prob


def _tension_on_winches(system, parts, info, prob):
    """A tension law on a case with winches: its command goes to the winches' tension loops
    (:class:`~tethercontrol.loop.actuators.WinchTension`), on every tether, and the beaded
    tethers' drums pay out into their first segments (``prob.model``'s ``w_seg``, this run's)."""
    on = {t for w in system.winches for t in w.tethers}
    bare = [j for j in range(1, system.n_tethers + 1) if j not in on]
    if bare:
        raise ConfigurationError(
            f"controller {info['name']!r} commands tensions, and case {system.name!r} puts some "
            f"tethers on winches but not tether {', '.join(map(str, bare))}: a tension law "
            "drives either every tether's winch or none (give every tether a [[winch]])")
    if parts.estimator is not None:
        raise ConfigurationError(
            f"controller {info['name']!r} on winches runs on the true state: an estimator for a "
            "tension law on winches (one with the drums in its model) is not built yet")
    floor = np.zeros(system.n_tethers)
    model = prob.model  # (this run's: a beaded tether's drum pays out into its first segment)
    beaded = model["beads"] > 0
    model["w_seg"][beaded] = prob.y0[6:6 + system.n_tethers][beaded] / (model["beads"][beaded] + 1)
    for w in system.winches:
        w.check_tension_drive(float(system.scaling.force_n(parts.actuator.tension_max)))
        for t in w.tethers:
            floor[t - 1] = system.scaling.force(w.tension_min_n)
    return dataclasses.replace(parts, actuator=WinchTension.of(parts.actuator, floor))


def _check_first_segments(prob, Y, t_eval):
    """Refuse a run in which a winch's tension drive reeled a beaded tether's first segment,
    which takes its payout (:mod:`tethercontrol.model.beads`), in to a tenth of its length at
    the start: the bead model no longer stands for the tether there."""
    model = prob.model
    for j in range(prob.n_tethers):
        nb = int(model[j]["beads"])
        if nb == 0 or model[j]["winch"] == 0:
            continue
        first = Y[:, 6 + j] - nb * model[j]["w_seg"]
        low = np.flatnonzero(first < 0.1 * model[j]["w_seg"])
        if low.size:
            raise SimulationError(
                f"tether {j + 1}'s winch reeled its first segment in to "
                f"{prob.scaling.length_m(first[low[0]]):.4g} m at theta = {t_eval[low[0]]:.6g} "
                f"rad, a tenth of its {prob.scaling.length_m(model[j]['w_seg']):.4g} m at the "
                "start: a tension drive pays out into the first segment alone; use fewer beads "
                "(longer segments) or a shorter run")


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
