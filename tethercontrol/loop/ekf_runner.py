"""The estimator-fed closed loop, compiled: the Python side of :mod:`tethercontrol.loop.ekf_kernel`
and :mod:`tethercontrol.loop.ukf_kernel`.

:func:`compiled_reason` says whether a loop's parts run compiled (``None``) or why not;
:func:`run_filter_compiled` runs them, pausing about every 0.1 s of wall time for progress and
Ctrl-C, and returns the :class:`~tethercontrol.loop.output.LoopOutput` that
:func:`~tethercontrol.loop.python_loop.run_sampled` returns for the same parts. The filterpy
object (EKF or UKF) is left holding the final prior (``x``, ``P``, ``x_prior``, ``P_prior``); its ``F``,
``Q`` and the last posterior are not kept, as they live inside the compiled loop. The
estimator's counters (gated readings, the divergence watch, the last inflation) are updated.
A run stopped by an error or Ctrl-C hands nothing back.
"""

from __future__ import annotations

import numpy as np

from .. import interrupts
from ..errors import SimulationError
from ..estimation.ekf import Estimator
from ..estimation.sigma import SigmaSettings
from ..estimation.ukf import UnscentedCensoredUpdate, UnscentedEstimator
from ..estimation.updates import LinearizedUpdate
from ..integrate.integrator import Settings
from ..interrupts import Pacer
from ..model import kinematics
from ..numba_cache import announce
from ..results.breaking import strain_watch
from . import ekf_kernel, linear_kernel, ukf_kernel
from .controller import law_form, law_state
from .linear_runner import apply_cuts, hand_back_switching, loop_settings
from .output import (
    LoopOutput,
    actuator_columns,
    concatenate_events,
    initial_tensions,
    length_travel,
    raise_for_status,
    servo_outputs,
)
from .python_loop import base_period
from .records import LoopState, Outputs, SensorDraws

__all__ = ["compiled_reason", "run_filter_compiled"]


def compiled_reason(estimator, controller, actuator) -> str | None:
    """``None`` if the estimator-fed loop runs compiled (the EKF's, or the UKF's); otherwise
    what keeps it in Python."""
    unscented = type(estimator) is UnscentedEstimator
    if unscented:
        if not isinstance(estimator.rule, UnscentedCensoredUpdate):
            return "the unscented filter with gating.update = \"unscented\" runs in Python"
    elif type(estimator) is not Estimator:
        return f"the {estimator.design.kind} estimator runs in Python"
    if law_form(controller, estimator.n) is None:
        return "the controller does not run compiled (or there is none)"
    if not (estimator.spherical and estimator.nx == 6):
        return "the estimator's state is not the spherical one without bias states"
    if actuator.kind == "tension":  # (the unscented filter's update there is filterpy's)
        if type(estimator.rule) is not LinearizedUpdate:
            return ("on tension servos the compiled loop runs the linearized update of the "
                    "encoders (gating.update = \"censored\" or \"linearized\"), not the iterated one")
    elif not estimator.censored:
        return "on reels the compiled loop runs the censored update (gating.update = \"censored\")"
    return None


def _sample_count(theta_end, base):
    """The sensor samples the loop takes, ``theta_k = k base < theta_end``."""
    k = int(np.ceil(theta_end / base))
    while k > 0 and (k - 1) * base >= theta_end:
        k -= 1
    while k * base < theta_end:
        k += 1
    return k


def run_filter_compiled(prob, t_eval, controller, actuator, rtol, atol, max_steps, estimator,
                     sensors, est_design, progress=None, cuts=(), rebind=None) -> LoopOutput:
    """The estimator-fed loop of :func:`~tethercontrol.loop.python_loop.run_sampled`, compiled
    (:func:`compiled_reason` must be ``None``): the EKF's
    (:mod:`~tethercontrol.loop.ekf_kernel`) or the UKF's (:mod:`~tethercontrol.loop.ukf_kernel`).
    ``cuts`` and ``rebind`` as :func:`~tethercontrol.loop.linear_runner.run_linear_compiled`'s."""
    unscented = type(estimator) is UnscentedEstimator
    if unscented:
        announce(ukf_kernel.run_ukf_loop, "closed loop with the UKF")
    else:
        announce(ekf_kernel.run_ekf_loop, "closed loop with the EKF")
    n = prob.n_tethers
    servo = actuator.kind == "tension"
    theta_end = float(t_eval[-1])
    base, ratio = base_period(controller, est_design, prob.scaling)
    law = law_form(controller, n)
    act = prob.act.copy()
    lam0 = initial_tensions(prob, act)
    actuator.setup(act, lam0)
    n_samples = _sample_count(theta_end, base)
    nz = 2 * n if servo else n  # (with servos the estimator reads the encoders: est._check)
    noise = sensors.rng.standard_normal((n_samples, nz))  # the Python loop's draws, in order
    ekf = estimator.kf
    m = t_eval.size
    state = LoopState(prob.y0.copy(), np.zeros(ekf_kernel.N_STATE), np.zeros(prob.n_events),
                      law_state(law), np.zeros(n) if servo else actuator.rate_now.copy(),
                      lam0.copy(), np.zeros(n), np.zeros(n), np.zeros(1))
    fstate = ekf_kernel.FilterState(ekf.x.astype(float), ekf.P.astype(float),
                                    estimator.fade_memory, np.zeros((n_samples, len(ekf_kernel.TRACE))),
                                    estimator.isolation.watch, np.zeros((n_samples, n)),
                                    np.empty((m, 6)), np.empty((m, 4)), np.empty((m, n)))
    out = Outputs(t_eval, np.empty((m, prob.y0.size)), np.empty((m, n)), np.empty((m, n)),
                  np.empty((m, n)), np.empty((m, n)), np.zeros(m))
    draws = SensorDraws(noise, float(sensors.bias), float(sensors.sigma), float(sensors.quant),
                        float(sensors.enc_sigma), sensors.faults, sensors.held)
    loop = loop_settings(actuator, controller.period, n, theta_end, base, ratio)
    settings = Settings(rtol, atol, max_steps)
    filt = estimator.filter_settings()
    peak = strain_watch(prob)
    pacer = Pacer(theta_end)
    evs = []
    st = state.st
    sig = _sigma_settings(estimator) if unscented else None
    todo, applied, breaks, cut = list(cuts), [], [], set()
    while st[linear_kernel.T] < theta_end:
        t_pause = pacer.next_pause(st[linear_kernel.T])
        if todo:
            t_pause = min(t_pause, todo[0].theta)
        if unscented:
            evs.append(ukf_kernel.run_ukf_loop(state, fstate, t_pause, out, draws, filt, sig,
                                               loop, settings, prob.model, estimator.model, act,
                                               law, peak))
        else:
            evs.append(ekf_kernel.run_ekf_loop(state, fstate, t_pause, out, draws, filt, loop,
                                               settings, prob.model, estimator.model, act, law,
                                               peak))
        if int(st[linear_kernel.STATUS]) == ekf_kernel.STATUS_NOT_POSITIVE:
            raise estimator.broken(st[linear_kernel.T])
        raise_for_status(st, peak, controller)
        state, loop, law, controller = apply_cuts(prob, (todo, applied, breaks, cut), peak, rebind,
                                                  state, loop, law, act, n, controller, theta_end)
        if progress is not None:
            progress(min(1.0, st[linear_kernel.T] / theta_end))
        interrupts.check(st[linear_kernel.T])
    if int(st[linear_kernel.I_EVAL]) != m:
        raise SimulationError(f"internal error: {int(st[linear_kernel.I_EVAL])} of {m} output "
                              "samples")
    _hand_back(estimator, fstate, st, actuator, state)
    extra = actuator_columns(prob, actuator.kind, out.cmd, out.delivered)
    hand_back_switching(controller, state, out, extra)
    for j in range(n):
        extra[f"tension_meas_{j + 1}_n"] = prob.scaling.force_n(fstate.meas[:, j])
    pairs = [(theta, c.tether) for c, theta in zip(cuts, applied, strict=False)]
    Y, strain, travel, unstretched = out.Y, out.strain, state.travel.copy(), None
    if servo:
        Y, strain, unstretched = servo_outputs(prob, Y, out.lam, t_eval,
                                               pairs + [(c.theta, c.tether) for c in breaks])
        travel = length_travel(unstretched)
    elif np.any(prob.model["winch"]):  # (winches: the drums' lengths, not the commands)
        travel = length_travel(Y[:, 6:6 + n])
    return LoopOutput(Y, out.lam, strain, concatenate_events(evs),
                      int(st[linear_kernel.NFEV]), int(st[linear_kernel.NSTEPS]),
                      n_samples // ratio + (n_samples % ratio > 0), extra, travel,
                      _trace_dict(fstate), _estimate_columns(fstate),
                      unstretched=unstretched, cuts=[theta for theta, _ in pairs], breaks=breaks)


def _sigma_settings(estimator):
    """The UKF's weights and ``lambda``, as filterpy's ``MerweScaledSigmaPoints`` has them."""
    ukf = estimator.kf
    pts = ukf.points_fn
    lam = pts.alpha ** 2 * (pts.n + pts.kappa) - pts.n
    return SigmaSettings(np.asarray(ukf.Wm, float), np.asarray(ukf.Wc, float), float(lam))


def _hand_back(estimator, fstate, st, actuator, state):
    """Leave the filterpy object, the estimator's counters and the reel as the Python loop would."""
    ekf = estimator.kf
    trace = fstate.trace
    ekf.x, ekf.P = fstate.x.copy(), fstate.P.copy()  # the loop ends on a prediction: the prior
    ekf.x_prior, ekf.P_prior = fstate.x.copy(), fstate.P.copy()
    estimator.gated += int(st[ekf_kernel.GATED])
    estimator.inflation = (float(trace[-1, ekf_kernel.TRACE.index("inflation")]) if len(trace)
                           else 1.0)
    estimator.watch_many(trace[:, 1], trace[:, 0])
    if actuator.kind == "tension":
        actuator.delivered_now = state.lam_del.copy()
    else:
        actuator.rate_now = state.rate.copy()
        actuator.travel = state.travel.copy()


def _trace_dict(fstate):
    trace = fstate.trace
    d = {k: trace[:, c].copy() for c, k in enumerate(ekf_kernel.TRACE)}
    d["used"] = d["used"] > 0.5
    d["flags"] = fstate.flags.copy()
    return d


def _estimate_columns(fstate):
    """(alpha, alpha', their 1-sigma, gamma, gamma', their 1-sigma) at the output points."""
    e = fstate.est
    a_e, g_e, _, da_e, dg_e, _ = kinematics.angles(e[:, :3], e[:, 3:6])
    s = fstate.sig
    return np.column_stack([a_e, da_e, s[:, 0], s[:, 1], g_e, dg_e, s[:, 2], s[:, 3]])
