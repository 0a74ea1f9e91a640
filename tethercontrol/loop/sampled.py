"""The closed loop: plant, actuators, sensors, estimator and controller, sampled or continuous.

At each sample ``theta_k = k T`` the controller reads the signal vector (the truth, or the
estimate and the sensor readings once an estimator is in the loop), its command is limited and
held by the actuator, and the plant is integrated to the next sample with the compiled core. The
parts are those of :mod:`tethercontrol.loop.controllers`, :mod:`tethercontrol.loop.actuators`,
:mod:`tethercontrol.loop.sensors` and :mod:`tethercontrol.estimation.ekf`; this module knows only their
interfaces.

Four paths, one output (:class:`LoopOutput`):

* :func:`run_linear_compiled`: a linear controller and no estimator, the whole loop inside the
  compiled core (:mod:`tethercontrol.loop.linear_kernel`);
* :func:`tethercontrol.loop.ekf_runner.run_ekf_compiled`: a linear controller on reels fed by the
  EKF with its censored update, filter included, compiled (:mod:`tethercontrol.loop.ekf_kernel`);
* :func:`run_sampled`: any controller and/or an estimator, Python at every sample;
* :func:`run_continuous`: a continuous-time law (``period == 0``), evaluated inside the
  right-hand side of ``solve_ivp``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import interrupts
from ..errors import ConfigurationError, EstimateDiverged, SimulationError
from ..integrate import integrator, sampleflow
from ..interrupts import Pacer
from ..model import beads, dynamics, kinematics
from ..model.transforms import spherical_state
from ..results.open_loop import run_scipy
from ..results.result import broken_error, strain_watch
from . import ekf_kernel, linear_kernel
from .controllers import measure

__all__ = [
    "LoopOutput",
    "actuator_columns",
    "initial_tensions",
    "run_linear_compiled",
    "raise_for_status",
    "base_period",
    "run_sampled",
    "run_continuous",
]


@dataclass
class LoopOutput:
    """What a closed-loop path returns (nondimensional states and tensions; ``extra`` in SI)."""

    Y: np.ndarray
    lam: np.ndarray
    strain: np.ndarray
    events: tuple
    nfev: int
    nsteps: int | None
    samples: int
    extra: dict = field(default_factory=dict)
    travel: np.ndarray | None = None
    trace: dict | None = None
    #: (alpha, alpha', their 1-sigma, gamma, gamma', their 1-sigma) at the output points
    estimate: np.ndarray | None = None
    #: the unstretched lengths deployed (N columns), where they are not the states' (servos)
    unstretched: np.ndarray | None = None
    method: str = "compiled"


def actuator_columns(prob, kind, cmd, delivered):
    """The SI columns of the commanded and delivered actuator values."""
    sc = prob.scaling
    out = {}
    for j in range(prob.n_tethers):
        if kind == "tension":
            out[f"tension_cmd_{j + 1}_n"] = sc.force_n(cmd[:, j])
        else:
            out[f"reel_rate_cmd_{j + 1}_m_s"] = sc.length_rate_m_s(cmd[:, j])
            out[f"reel_rate_{j + 1}_m_s"] = sc.length_rate_m_s(delivered[:, j])
    return out


def initial_tensions(prob, act):
    lam0, _ = beads.tensions_and_strains(np.zeros(1), prob.y0[None], prob.P, prob.delta,
                                         prob.eta, prob.tt, act)
    return lam0[0].copy()


def _servo_outputs(prob, Y, lam):
    """Servo-held tethers: strain from the tension, and the unstretched length deployed.

    Returns ``(Y, strain, unstretched)``. A massless tether's reel length is the one that
    carries its tension, written into the output states as before. A beaded tether's states are
    left alone (its interior segments keep the start's length, which the output tensions need):
    its deployed length, the first segment's unstretched length plus the interior segments',
    comes back in ``unstretched`` (N columns)."""
    Y = Y.copy()
    n = prob.n_tethers
    reel = dynamics.servo_reel_lengths(Y[:, :3], prob.P, lam, prob.delta)
    unstretched = reel.copy()
    for j in range(n):
        nj = int(prob.tt[j, beads.T_BEADS])
        if nj == 0:
            Y[:, 6 + j] = reel[:, j]
            continue
        nodes = beads.bead_positions(Y, n, prob.tt, j)
        first = np.linalg.norm(nodes[:, 1] - prob.P[j], axis=1)
        unstretched[:, j] = first / (1.0 + lam[:, j] / prob.delta[j]) + nj * Y[:, 6 + j] / (nj + 1)
    return Y, lam / prob.delta, unstretched


def run_linear_compiled(prob, t_eval, controller, actuator, rtol, atol, max_steps,
                        progress=None, n_chunks=None) -> LoopOutput:
    """A linear controller's loop, compiled (see :mod:`tethercontrol.loop.linear_kernel`), paused every
    ~0.1 s of wall time for progress and Ctrl-C (or at ``n_chunks`` equal pieces)."""
    lf = controller.linear_form()
    n = prob.n_tethers
    act = prob.act.copy()
    lam0 = initial_tensions(prob, act)
    actuator.setup(act, lam0)
    tension = actuator.kind == "tension"
    kind = linear_kernel.KIND_TENSION if tension else linear_kernel.KIND_REEL
    limit = actuator.tension_max if tension else actuator.rate_max
    tau = actuator.tau if tension else 0.0
    a_max = np.zeros(n) if tension else actuator.accel_max.copy()
    theta_end = float(t_eval[-1])
    period = controller.period
    y = prob.y0.copy()
    st = np.zeros(linear_kernel.N_STATE)
    side = np.zeros(prob.n_events)
    xc = np.zeros(lf.A.shape[0])
    rate = np.zeros(n)
    lam_del = lam0.copy()
    travel = np.zeros(n)
    cmd = np.zeros(n)
    m = t_eval.size
    Y, lam, strain = np.empty((m, prob.y0.size)), np.empty((m, n)), np.empty((m, n))
    cmd_out, del_out = np.empty((m, n)), np.empty((m, n))
    evs = []
    pacer = Pacer(theta_end) if n_chunks is None else None
    k = 0
    peak = strain_watch(prob)  # every accepted step checked (a servo's strain: at the end)
    while st[linear_kernel.T] < theta_end:
        k += 1
        t_pause = (pacer.next_pause(st[linear_kernel.T]) if pacer
                   else theta_end * min(1.0, k / n_chunks))
        evs.append(_linear_piece(prob, lf, controller, y, st, side, xc, rate, lam_del, travel,
                                 cmd, theta_end, t_pause, period, t_eval, Y, lam, strain,
                                 cmd_out, del_out, rtol, atol, max_steps, act, kind, limit, tau,
                                 a_max, peak))
        if progress is not None:
            progress(min(1.0, st[linear_kernel.T] / theta_end))
        interrupts.check(st[linear_kernel.T])
    if int(st[linear_kernel.I_EVAL]) != m:
        raise SimulationError(f"internal error: {int(st[linear_kernel.I_EVAL])} of {m} output samples")
    unstretched = None
    if tension:
        Y, strain, unstretched = _servo_outputs(prob, Y, lam)
        travel = np.sum(np.abs(np.diff(unstretched, axis=0)), axis=0)
    events = tuple(np.concatenate([e[q] for e in evs]) for q in range(3))
    events = (events[0], events[1].astype(np.int64), events[2].astype(np.int64))
    return LoopOutput(Y, lam, strain, events, int(st[linear_kernel.NFEV]), int(st[linear_kernel.NSTEPS]),
                      int(st[linear_kernel.K]), actuator_columns(prob, actuator.kind, cmd_out, del_out),
                      travel, unstretched=unstretched)


def _linear_piece(prob, lf, controller, y, st, side, xc, rate, lam_del, travel, cmd, theta_end,
                  t_pause, period, t_eval, Y, lam, strain, cmd_out, del_out, rtol, atol, max_steps,
                  act, kind, limit, tau, a_max, peak):
    """One call of the compiled loop, up to ``t_pause``; its events, or a SimulationError."""
    ev = linear_kernel.run_linear_loop(
        y, st, side, xc, rate, lam_del, travel, cmd, theta_end, t_pause, period,
        t_eval, Y, lam, strain, cmd_out, del_out, rtol, atol, max_steps,
        prob.P, prob.delta, prob.eta, prob.tt, act,
        lf.A, lf.B, lf.C, lf.D, lf.M, lf.s_eq, lf.u_eq, lf.split, kind, limit, tau, a_max, peak)
    raise_for_status(st, peak, controller)
    return ev


def raise_for_status(st, peak, controller):
    """The error a compiled loop's status (``st``: :mod:`tethercontrol.loop.linear_kernel`'s state) stands
    for, if any."""
    status = int(st[linear_kernel.STATUS])
    theta = st[linear_kernel.T]
    if status == integrator.STATUS_OK:
        return
    if status == integrator.STATUS_BROKEN:
        raise broken_error(peak)
    if status == ekf_kernel.STATUS_ESTIMATE_FAILED:
        raise EstimateDiverged(theta)
    if status == linear_kernel.STATUS_BAD_COMMAND:
        raise SimulationError(f"controller {controller.name!r} returned a non-finite command "
                              f"at theta={theta:.6g}")
    raise SimulationError(f"closed-loop integration failed at theta={theta:.6g} rad: "
                          f"{integrator.STATUS_MESSAGES[status]}")


class _Log:
    """Output rows collected piece by piece in the Python loop."""

    def __init__(self):
        self.rows = {k: [] for k in ("Y", "lam", "strain", "cmd", "del", "sw", "est", "meas")}
        self.ev = ([], [], [])

    def add(self, **kw):
        for k, v in kw.items():
            self.rows[k].append(v)

    def stack(self, key):
        return np.concatenate(self.rows[key]) if self.rows[key] else None


def _sample_estimator(est, sensors, prob, t, y, act, kind, trace):
    """Readings at ``theta = t`` and the filter's update; appends to ``trace``, returns the
    readings."""
    lam_true = beads.tensions_and_strains(np.array([t]), y[None], prob.P, prob.delta,
                                          prob.eta, prob.tt, act)[0][0]
    reel_true = None
    if kind == "tension":
        reel_true = dynamics.servo_reel_lengths(y[:3], prob.P, lam_true, prob.delta)
    z = sensors.measure(lam_true, reel_true)
    nis, used = est.update(z, t, y[6:6 + prob.n_tethers], act)
    a_h, da_h, sa_h, sda_h = est.pitch()
    err = est.error(y[:6])
    a_t, _, _, da_t, _, _ = spherical_state(y[:6])
    for key, v in (("theta", t), ("nis", nis),
                   ("nees", float(err @ np.linalg.solve(est.kf.P[:6, :6], err))),
                   ("nees_pitch", est.pitch_nees(y[:6])),
                   ("alpha_err", float(np.angle(np.exp(1j * (a_h - a_t))))),
                   ("alpha_dtheta_err", float(da_h - da_t)), ("alpha_std", sa_h),
                   ("alpha_dtheta_std", sda_h), ("used", bool(used)),
                   ("inflation", est.inflation)):
        trace[key].append(v)
    return z


def base_period(controller, est_design, scaling):
    """The loop's base period (the sensors' if any, else the controller's) and the number of
    base periods per controller sample."""
    if est_design is None:
        return controller.period, 1
    base = scaling.theta(est_design.sensor_period_s)
    if controller is None:
        return base, 1
    ratio = controller.period / base
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        raise ConfigurationError(
            f"the controller's sample period ({scaling.time_s(controller.period):g} s) must be a "
            f"whole multiple of the sensor period ({est_design.sensor_period_s:g} s)")
    return base, int(round(ratio))


def run_sampled(prob, t_eval, controller, actuator, rtol, atol, max_steps, progress=None,
                estimator=None, sensors=None, est_design=None) -> LoopOutput:
    """The sampled loop with Python at every sample (any controller; an estimator)."""
    n = prob.n_tethers
    theta_end = float(t_eval[-1])
    base, ratio = base_period(controller, est_design, prob.scaling)
    kind = actuator.kind if actuator is not None else None
    act = prob.act.copy()
    if actuator is not None:
        actuator.setup(act, initial_tensions(prob, act))
    if controller is not None:
        controller.reset()
    y = prob.y0.copy()
    t, h, h_est = 0.0, 0.0, 0.0
    side = np.zeros(prob.n_events)
    est_tt = estimator.tt if estimator is not None else None  # its model: the massless tethers
    log = _Log()
    trace = {k: [] for k in ekf_kernel.TRACE}
    nfev = nsteps = i_done = k = samples = 0
    peak = strain_watch(prob)  # the truth's strain, checked at every accepted step
    cmd = np.zeros(n)
    plan = []
    z = np.full(n, np.nan)
    while t < theta_end:
        t_next = min((k + 1) * base, theta_end)
        if estimator is not None:
            z = _sample_estimator(estimator, sensors, prob, t, y, act, kind, trace)
        if controller is not None and k % ratio == 0:
            t_hold = min((k + ratio) * base, theta_end)  # (on the sensor grid, to the bit)
            cmd, plan = _control_sample(controller, actuator, prob, t, t_hold, y, act,
                                        estimator, z)
            samples += 1
        pieces = [(max(a, t), min(b, t_next), p) for p in plan for a, b in [p[:2]]
                  if min(b, t_next) > max(a, t)] or [(t, t_next, None)]
        y_start = y
        done = []  # the plant's pieces: their outputs and actuator tables, for the log
        for a, b, piece in pieces:
            if piece is not None:
                actuator.apply(piece, a, b, act)
            j_end = int(np.searchsorted(t_eval, b, side="right"))
            res = integrator.integrate(y, a, b, b, h, side, t_eval[i_done:j_end], rtol, atol,
                                       max_steps - nsteps, prob.P, prob.delta, prob.eta,
                                       prob.tt, act, False, peak)
            nfev += res.nfev
            nsteps += res.nsteps
            if res.status == integrator.STATUS_BROKEN:
                raise broken_error(peak)
            if res.status != integrator.STATUS_OK:
                raise SimulationError(f"closed-loop integration failed at theta={res.t:.6g} rad: "
                                      f"{integrator.STATUS_MESSAGES[res.status]}")
            y, h = res.y, res.h_abs
            done.append((a, b, act.copy(), t_eval[i_done:i_done + res.n_eval],
                         res.y_eval[:res.n_eval]))
            i_done += res.n_eval
            for q, arr in enumerate((res.ev_theta, res.ev_tether, res.ev_direction)):
                log.ev[q].append(arr)
        ye_est = None
        if estimator is not None:
            h_est, ye_est, pts, end = _propagate_estimator(estimator, prob, est_tt, done,
                                                           y_start[6:6 + n], h_est, rtol, atol,
                                                           max_steps)
        i_row = 0
        for _, _, act_q, te, ye in done:  # (the estimate's 1-sigma: the update's, as it is held)
            if te.size:
                _log_piece(log, prob, te, ye, act_q, kind, actuator, cmd, controller, estimator,
                           None if ye_est is None else ye_est[i_row:i_row + te.size], z)
                i_row += te.size
        if estimator is not None:
            estimator.predict_from(pts, end, t_next - t)
        t = t_next
        k += 1
        if progress is not None and k % 200 == 0:
            progress(t / theta_end)
        interrupts.check(t)
    if progress is not None:
        progress(1.0)
    return _finish(prob, log, kind, nfev, nsteps, samples, actuator, controller, trace,
                   estimator is not None)


def _propagate_estimator(estimator, prob, est_tt, done, l0, h_est, rtol, atol, max_steps):
    """What the estimator propagates over a sample (the EKF its mean with the transition matrix,
    the UKF its sigma points; the first is the mean), through the plant's pieces ``done`` with
    their actuator tables and the same known inputs (each point on its own slack/taut branch,
    its sides afresh: the update may have moved it across a boundary). Returns the next step
    size, the mean at the pieces' outputs, and the points at the sample's start and end (for
    :meth:`predict_from`)."""
    pts, var = estimator.points(l0)
    cuts = np.array([done[0][0]] + [b for _, b, *_ in done])
    acts = np.array([act_q for _, _, act_q, *_ in done])
    t_out = np.concatenate([te for *_, te, _ in done])
    end = []
    for q, p_ in enumerate(pts):
        r_q = sampleflow.flow_pieces(p_, cuts, acts, t_out if q == 0 else t_out[:0], h_est,
                                     np.zeros(prob.n_tethers), rtol, atol, max_steps, prob.P,
                                     prob.delta, prob.eta, est_tt, var)
        if r_q.status != integrator.STATUS_OK:
            raise EstimateDiverged(cuts[0])
        end.append(r_q.y)
        if q == 0:
            h_next, ye_est = r_q.h_abs, r_q.y_eval[:r_q.n_eval]
    return h_next, ye_est, pts, end


def _control_sample(controller, actuator, prob, t, t_end, y, act, estimator, z):
    """The controller's command at a sample and the actuator's plan for its hold to ``t_end``."""
    n = prob.n_tethers
    if estimator is not None:
        view = np.concatenate([estimator.cartesian(estimator.kf.x), y[6:6 + n]])
        lam_view = z[:n]
    else:
        view = y
        lam_view = beads.tensions_and_strains(np.array([t]), y[None], prob.P, prob.delta,
                                              prob.eta, prob.tt, act)[0][0]
    l0 = None
    if actuator.kind == "tension":
        l0 = dynamics.servo_reel_lengths(view[:3], prob.P, actuator.delivered_now, prob.delta)
        if estimator is None:
            lam_view = actuator.delivered_now
    cmd = np.asarray(controller.command(measure(t, view, lam_view, l0)), float)
    if cmd.shape != (n,) or not np.all(np.isfinite(cmd)):
        raise SimulationError(f"controller {getattr(controller, 'name', '?')!r} returned {cmd!r} "
                              f"at theta={t:.6g}")
    return cmd, actuator.plan(t, t_end, cmd, act)


def _log_piece(log, prob, te, ye, act, kind, actuator, cmd, controller, estimator, ye_est, z):
    lam, strain = beads.tensions_and_strains(te, ye, prob.P, prob.delta, prob.eta, prob.tt,
                                             act)
    m, n = te.size, prob.n_tethers
    log.add(Y=ye, lam=lam, strain=strain)
    if actuator is not None:
        log.add(cmd=np.broadcast_to(cmd, lam.shape).copy(), **{"del": actuator.delivered(te, lam, act)})
        log.add(sw=np.full(m, float(controller.switch_state if controller is not None else 0)))
    if estimator is not None:
        a_e, g_e, _, da_e, dg_e, _ = kinematics.angles(ye_est[:, :3], ye_est[:, 3:6])
        _, _, s_a, s_da = estimator.pitch()
        _, _, s_g, s_dg = estimator.roll()
        log.add(est=np.column_stack([a_e, da_e, np.full(m, s_a), np.full(m, s_da),
                                     g_e, dg_e, np.full(m, s_g), np.full(m, s_dg)]),
                meas=np.broadcast_to(z[:n], (m, n)).copy())


def _finish(prob, log, kind, nfev, nsteps, samples, actuator, controller, trace, has_est):
    Y, lam, strain = log.stack("Y"), log.stack("lam"), log.stack("strain")
    extra = {}
    travel = unstretched = None
    if kind is not None:
        if kind == "tension":
            Y, strain, unstretched = _servo_outputs(prob, Y, lam)
            travel = np.sum(np.abs(np.diff(unstretched, axis=0)), axis=0)
        else:
            travel = actuator.travel.copy()
        extra = actuator_columns(prob, kind, log.stack("cmd"), log.stack("del"))
        if getattr(controller, "switching", False):
            extra["switch_state"] = log.stack("sw")
    estimate = None
    if has_est:
        estimate = log.stack("est")
        meas = log.stack("meas")
        for j in range(prob.n_tethers):
            extra[f"tension_meas_{j + 1}_n"] = prob.scaling.force_n(meas[:, j])
    events = tuple(np.concatenate(log.ev[q]) if log.ev[q] else np.zeros(0) for q in range(3))
    events = (events[0].astype(float), events[1].astype(np.int64), events[2].astype(np.int64))
    return LoopOutput(Y, lam, strain, events, nfev, nsteps, samples, extra, travel,
                      {k: np.asarray(v) for k, v in trace.items()} if has_est else None, estimate,
                      unstretched=unstretched)


def run_continuous(prob, t_eval, controller, actuator, rtol, atol, progress=None) -> LoopOutput:
    """A continuous-time law (``period == 0``): the command is evaluated inside the right-hand
    side at every stage, on the ``solve_ivp`` path (the law is Python code). Actuator limits are
    applied as saturation; a lag or an acceleration limit is refused before this is called.
    Controller states (of a continuous LTI controller) are integrated with the plant."""
    n = prob.n_tethers
    if prob.n_beads:
        raise ConfigurationError("a continuous-time law (period 0) runs on the massless model "
                                 "only; give the design a sample period to run it on beaded "
                                 "tethers (tether.density_kg_m3 > 0)")
    kind = actuator.kind
    nc = controller.A.shape[0] if hasattr(controller, "derivative") else 0
    reads = getattr(controller, "reads", np.arange(6 + n))
    if np.any(reads >= 6 + n):
        raise ConfigurationError("a continuous-time controller cannot read the tensions (its "
                                 "commands set them within the same instant); sample it instead")
    if kind == "tension" and np.any(reads >= 6):
        raise ConfigurationError("a continuous-time controller on tension servos cannot read the "
                                 "reel lengths (unstretched_J_m: the servo's own state); sample it "
                                 "instead")
    nan = np.full(n, np.nan)

    def evaluate(t, yy):
        y, xc = yy[: 6 + n], yy[6 + n:]
        if nc:
            cmd, dxc = controller.derivative(xc, measure(t, y, nan))
        else:
            cmd, dxc = np.asarray(controller.command(measure(t, y, nan)), float), np.zeros(0)
        act = dynamics.actuator_table(n)
        act[:, dynamics.THETA_REF] = t
        if kind == "tension":
            act[:, dynamics.TENSION_MODE] = 1.0
            act[:, dynamics.LAM_TARGET] = actuator.limit(cmd)
        else:
            act[:, dynamics.U_REF] = actuator.limit(cmd)
        return cmd, act, dxc

    def rhs(t, yy, out, P, delta, eta, kreel, _act):
        cmd, act, dxc = evaluate(t, yy)
        dynamics.state_derivative(t, yy[: 6 + n], out[: 6 + n], P, delta, eta, kreel, act)
        out[6 + n:] = dxc

    def slack(t, yy, g, P, eta, kreel, _act):
        dynamics.slack_functions(t, yy[: 6 + n], g, P, eta, kreel, evaluate(t, yy)[1])

    controller.reset()
    Yaug, events, nfev, _ = run_scipy(prob, t_eval, rtol, atol, progress, rhs=rhs, slack=slack,
                                      y0=np.concatenate([prob.y0, np.zeros(nc)]))
    Y = Yaug[:, : 6 + n].copy()
    lam = np.empty((t_eval.size, n))
    strain = np.empty_like(lam)
    cmds = np.empty_like(lam)
    dels = np.empty_like(lam)
    for i, t in enumerate(t_eval):
        cmd, act, _ = evaluate(t, Yaug[i])
        li, si = beads.tensions_and_strains(t_eval[i:i + 1], Y[i:i + 1], prob.P, prob.delta,
                                            prob.eta, prob.tt, act)
        lam[i], strain[i], cmds[i] = li[0], si[0], cmd
        dels[i] = li[0] if kind == "tension" else act[:, dynamics.U_REF]
    if kind == "tension":  # (massless: a continuous law is refused on beaded tethers)
        Y, strain, _ = _servo_outputs(prob, Y, lam)
    travel = np.sum(np.abs(np.diff(Y[:, 6:6 + n], axis=0)), axis=0)
    return LoopOutput(Y, lam, strain, events, nfev, None, 0,
                      actuator_columns(prob, kind, cmds, dels), travel, method="scipy")
