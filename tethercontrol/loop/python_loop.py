"""The sampled loop with Python at every sample: any controller, any estimator.

At each sample ``theta_k = k T`` the controller reads the signal vector (the truth, or the
estimate and the sensor readings once an estimator is in the loop), its command is limited and
held by the actuator, and the plant is integrated to the next sample with the compiled core.
The parts are those of :mod:`tethercontrol.loop.controllers`, :mod:`tethercontrol.loop.actuators`,
:mod:`tethercontrol.loop.sensors` and :mod:`tethercontrol.estimation`; this module knows only
their interfaces. It is the reference the compiled loops are tested against, sample for sample.
"""

from __future__ import annotations

import numpy as np

from .. import interrupts
from ..errors import ConfigurationError, EstimateDiverged, SimulationError
from ..integrate import integrator, sampleflow, shortpiece
from ..model import kinematics, plant
from ..model.records import cut_tether
from ..model.tension import servo_reel_lengths
from ..model.transforms import spherical_state
from ..numba_cache import announce
from ..results.breaking import broken_error, strain_watch
from .controller import measure
from .ekf_kernel import TRACE
from .output import (
    LoopOutput,
    actuator_columns,
    concatenate_events,
    initial_tensions,
    length_travel,
    servo_outputs,
)
from .reconfigure import take_breaks

__all__ = ["base_period", "run_sampled"]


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
                estimator=None, sensors=None, est_design=None, cuts=(), rebind=None) -> LoopOutput:
    """The sampled loop with Python at every sample (any controller; an estimator). ``cuts``
    (:data:`~tethercontrol.loop.reconfigure.Cut`, by time, without an estimator) take effect at
    the first controller sample at or after their time, with their controller from then on. A
    tether that breaks where it is cut (``on_break = "cut"``) is cut there, and from the next
    controller sample the law is ``rebind``'s for the tethers that remain."""
    announce(integrator.integrate, "sampled loop in Python")
    loop = _PythonLoop(prob, t_eval, controller, actuator,
                       integrator.Settings(rtol, atol, max_steps), estimator, sensors,
                       est_design)
    loop.cuts = list(cuts)
    loop.rebind = rebind
    return loop.run(progress)


class _Log:
    """Output rows collected piece by piece."""

    def __init__(self):
        self.rows = {k: [] for k in ("Y", "lam", "strain", "cmd", "del", "sw", "est", "meas")}
        self.ev = []

    def add(self, **kw):
        for k, v in kw.items():
            self.rows[k].append(v)

    def stack(self, key):
        return np.concatenate(self.rows[key]) if self.rows[key] else None


class _PythonLoop:
    """One run of the Python loop: its parts, its state between samples, and its log."""

    def __init__(self, prob, t_eval, controller, actuator, settings, estimator, sensors,
                 est_design):
        self.prob, self.t_eval, self.settings = prob, t_eval, settings
        self.controller, self.actuator = controller, actuator
        self.estimator, self.sensors = estimator, sensors
        self.base, self.ratio = base_period(controller, est_design, prob.scaling)
        self.kind = actuator.kind if actuator is not None else None
        #: the tethers hang on ideal tension servos (not on winches' tension loops)
        self.servo = self.kind == "tension" and actuator.servo
        self.act = prob.act.copy()
        if actuator is not None:
            actuator.setup(self.act, initial_tensions(prob, self.act))
        if controller is not None:
            controller.reset()
        self.y = prob.y0.copy()
        self.h = self.h_est = 0.0
        self.side = np.zeros(prob.n_events)
        self.work = integrator.workspace(self.y.size, self.side.size)  # (the short pieces')
        self.log = _Log()
        self.trace = {k: [] for k in TRACE}
        self.nfev = self.nsteps = self.i_done = self.samples = 0
        self.peak = strain_watch(prob)  # the truth's strain, checked at every accepted step
        self.cmd = np.zeros(prob.n_tethers)
        self.plan = []
        self.z = np.full(prob.n_tethers, np.nan)  # (the readings the law sees)
        self.z_read = self.z  # (and the sensors gave)
        self.flags = []
        self.cuts, self.applied = [], []
        self.rebind, self.breaks, self.cut = None, [], set()

    def run(self, progress):
        theta_end = float(self.t_eval[-1])
        t, k = 0.0, 0
        while t < theta_end:
            t_next = min((k + 1) * self.base, theta_end)
            if k % self.ratio == 0:
                for c in take_breaks(self.peak, self.rebind, self.cut):
                    self._cut(c, t, planned=False)  # (it took effect where it broke)
                    self.breaks.append(c)
            while self.cuts and t >= self.cuts[0].theta and k % self.ratio == 0:
                self.cut.add(self.cuts[0].tether)
                self._cut(self.cuts.pop(0), t)
            self._sample(t, t_next, k, theta_end)
            t = t_next
            k += 1
            if progress is not None and k % 200 == 0:
                progress(t / theta_end)
            interrupts.check(t)
        if progress is not None:
            progress(1.0)
        self.breaks += take_breaks(self.peak, None, self.cut)  # (in the last sample: recorded)
        return self._finish()

    def _cut(self, cut, t, planned=True):
        """Tether ``cut.tether`` cut from ``t`` on (a controller sample): its actuator row and
        side, its servo's target zero, and the cut's controller from now on (a ``planned`` cut
        is recorded as taking effect at ``t``)."""
        cut_tether(self.act, self.side, self.prob.model, cut.tether)
        if self.kind == "tension":
            self.actuator.live[cut.tether] = 0.0
            self.actuator.delivered_now[cut.tether] = 0.0
        else:  # (a reel: its tether is gone; it stops)
            self.actuator.rate_now[cut.tether] = 0.0
        self.controller = cut.controller
        self.controller.reset()
        if planned:
            self.applied.append((float(t), cut.tether))

    def _sample(self, t, t_next, k, theta_end):
        """One base period: the readings and the update, the law (every ``ratio`` samples), the
        plant through the hold's pieces, the estimator's propagation, the log."""
        est = self.estimator
        if est is not None:
            self.z = self._readings_and_update(t)
        if self.controller is not None and k % self.ratio == 0:
            t_hold = min((k + self.ratio) * self.base, theta_end)  # (on the sensor grid)
            self.cmd, self.plan = self._control(t, t_hold)
            self.samples += 1
        pieces = [(max(a, t), min(b, t_next), p) for p in self.plan for a, b in [p[:2]]
                  if min(b, t_next) > max(a, t)] or [(t, t_next, None)]
        l0 = self.y[6:6 + self.prob.n_tethers]
        done = self._plant(pieces, t_next - t)
        ye_est = pts = end = None
        if est is not None:
            ye_est, pts, end = self._propagate(done, l0)
        i_row = 0
        for _, _, act_q, te, ye in done:  # (the estimate's 1-sigma: the update's, as it is held)
            if te.size:
                self._log_piece(te, ye, act_q,
                                None if ye_est is None else ye_est[i_row:i_row + te.size])
                i_row += te.size
        if est is not None:
            est.predict_from(pts, end, t_next - t)

    def _plant(self, pieces, span):
        """The plant through the pieces of a sample ``span`` long; their ends, actuator tables
        and outputs."""
        prob, act = self.prob, self.act
        done = []
        for a, b, piece in pieces:
            if piece is not None:
                self.actuator.apply(piece, a, b, act)
            j_end = int(np.searchsorted(self.t_eval, b, side="right"))
            y_eval = self._short(a, b, span, j_end)
            if y_eval is not None:
                done.append((a, b, act.copy(), self.t_eval[self.i_done:j_end], y_eval))
                self.i_done = j_end
                continue
            s = self.settings
            while True:
                res = integrator.integrate(self.y, a, b, b, self.h, self.side,
                                           self.t_eval[self.i_done:j_end],
                                           integrator.Settings(s.rtol, s.atol,
                                                               s.max_steps - self.nsteps),
                                           prob.model, act, self.peak)
                self.nfev += res.nfev
                self.nsteps += res.nsteps
                if res.status == integrator.STATUS_BROKEN:
                    raise broken_error(self.peak)
                if res.status not in (integrator.STATUS_OK, integrator.STATUS_CUT):
                    raise SimulationError(f"closed-loop integration failed at theta={res.t:.6g} "
                                          f"rad: {integrator.STATUS_MESSAGES[res.status]}")
                self.y, self.h = res.y, res.h_abs
                end = b if res.status == integrator.STATUS_OK else res.t
                done.append((a, end, act.copy(), self.t_eval[self.i_done:self.i_done + res.n_eval],
                             res.y_eval[:res.n_eval]))
                self.i_done += res.n_eval
                self.log.ev.append((res.ev_theta, res.ev_tether, res.ev_direction))
                if res.status == integrator.STATUS_OK:
                    break
                # a tether broke where it is cut: the piece goes on without it
                cut_tether(act, self.side, prob.model, integrator.pending_break(self.peak, res.t))
                a = res.t
        return done

    def _short(self, a, b, span, j_end):
        """A short piece before a ramp's end in one Bogacki-Shampine step, as the compiled loops
        take it (:func:`~tethercontrol.integrate.shortpiece.short_piece`): the states at its
        output points, or None where it was not taken."""
        if not shortpiece.to_try(a, b, span, self.prob.model, self.nsteps,
                                 self.settings.max_steps):
            return None
        t_eval = self.t_eval[self.i_done:j_end]
        y_eval = np.empty((t_eval.size, self.y.size))
        y = self.y.copy()  # (the sample's start state stays as the caller holds it)
        self.nfev += 4
        if not shortpiece.short_piece(self.work, y, a, b, self.side, t_eval, y_eval,
                                      self.settings, self.prob.model, self.act, self.peak):
            return None
        self.y = y
        self.nsteps += 1
        return y_eval

    def _readings_and_update(self, t):
        """Readings at ``theta = t`` and the filter's update; appends to the trace, returns the
        readings."""
        prob, y, est = self.prob, self.y, self.estimator
        lam_true = plant.tensions_and_strains(np.array([t]), y[None], prob.model, self.act)[0][0]
        reel_true = None
        if self.servo:
            reel_true = servo_reel_lengths(y[:3], prob.P, lam_true, prob.delta)
        z = self.sensors.measure(lam_true, reel_true, t)
        l0 = y[6:6 + prob.n_tethers]
        zf, zl = est.screen(z, t, l0, self.act)
        self.flags.append(est.isolation.flags(z))
        nis, used = est.update(zf, t, l0, self.act)
        est.check_covariance(t)
        a_h, da_h, sa_h, sda_h = est.pitch()
        a_t, _, _, da_t, _, _ = spherical_state(y[:6])
        for key, v in (("theta", t), ("nis", nis), ("nees", est.nees(y[:6], t)),
                       ("nees_pitch", est.pitch_nees(y[:6], t)),
                       ("alpha_err", float(np.angle(np.exp(1j * (a_h - a_t))))),
                       ("alpha_dtheta_err", float(da_h - da_t)), ("alpha_std", sa_h),
                       ("alpha_dtheta_std", sda_h), ("used", bool(used)),
                       ("inflation", est.inflation)):
            self.trace[key].append(v)
        self.z_read = z
        return zl

    def _propagate(self, done, l0):
        """What the estimator propagates over a sample (the EKF its mean with the transition
        matrix, the UKF its sigma points; the first is the mean), through the plant's pieces
        ``done`` with their actuator tables and the same known inputs (each point on its own
        slack/taut branch, its sides afresh: the update may have moved it across a boundary).
        Returns the mean at the pieces' outputs and the points at the sample's start and end
        (for the estimator's ``predict_from``)."""
        est, prob = self.estimator, self.prob
        pts, var = est.points(l0)
        cuts = np.array([done[0][0]] + [b for _, b, *_ in done])
        acts = np.array([act_q for _, _, act_q, *_ in done])
        t_out = np.concatenate([te for *_, te, _ in done])
        end = []
        for q, p_ in enumerate(pts):
            r_q = sampleflow.flow_pieces(p_, cuts, acts, t_out if q == 0 else t_out[:0],
                                         self.h_est, np.zeros(prob.n_tethers), self.settings,
                                         est.model, var)
            if r_q.status != integrator.STATUS_OK:
                raise EstimateDiverged(cuts[0])
            end.append(r_q.y)
            if q == 0:
                h_next, ye_est = r_q.h_abs, r_q.y_eval[:r_q.n_eval]
        self.h_est = h_next
        return ye_est, pts, end

    def _control(self, t, t_end):
        """The controller's command at a sample and the actuator's plan for its hold to
        ``t_end``."""
        prob, act, est, actuator = self.prob, self.act, self.estimator, self.actuator
        n = prob.n_tethers
        if est is not None:
            view = np.concatenate([est.cartesian(est.kf.x), self.y[6:6 + n]])
            lam_view = self.z[:n]
        else:
            view = self.y
            lam_view = plant.tensions_and_strains(np.array([t]), self.y[None], prob.model,
                                                  act)[0][0]
        l0 = None
        if self.servo:
            l0 = servo_reel_lengths(view[:3], prob.P, actuator.delivered_now, prob.delta)
            if est is None:
                lam_view = actuator.delivered_now
        cmd = np.asarray(self.controller.command(measure(t, view, lam_view, l0)), float)
        if cmd.shape != (n,) or not np.all(np.isfinite(cmd)):
            raise SimulationError(f"controller {getattr(self.controller, 'name', '?')!r} "
                                  f"returned {cmd!r} at theta={t:.6g}")
        return cmd, actuator.plan(t, t_end, cmd, act)

    def _log_piece(self, te, ye, act, ye_est):
        prob, log, est = self.prob, self.log, self.estimator
        lam, strain = plant.tensions_and_strains(te, ye, prob.model, act)
        m, n = te.size, prob.n_tethers
        log.add(Y=ye, lam=lam, strain=strain)
        if self.actuator is not None:
            log.add(cmd=np.broadcast_to(self.cmd, lam.shape).copy(),
                    **{"del": self.actuator.delivered(te, lam, act)})
            state = self.controller.switch_state if self.controller is not None else 0
            log.add(sw=np.full(m, float(state)))
        if est is not None:
            a_e, g_e, _, da_e, dg_e, _ = kinematics.angles(ye_est[:, :3], ye_est[:, 3:6])
            _, _, s_a, s_da = est.pitch()
            _, _, s_g, s_dg = est.roll()
            log.add(est=np.column_stack([a_e, da_e, np.full(m, s_a), np.full(m, s_da),
                                         g_e, dg_e, np.full(m, s_g), np.full(m, s_dg)]),
                    meas=np.broadcast_to(self.z_read[:n], (m, n)).copy())

    def _finish(self):
        prob, log, kind = self.prob, self.log, self.kind
        Y, lam, strain = log.stack("Y"), log.stack("lam"), log.stack("strain")
        extra = {}
        travel = unstretched = None
        if kind is not None:
            if self.servo:
                Y, strain, unstretched = servo_outputs(prob, Y, lam, self.t_eval, self.applied
                                                       + [(c.theta, c.tether) for c in self.breaks])
                travel = length_travel(unstretched)
            elif np.any(prob.model["winch"]):  # (on winches, reeled or driven: the drums')
                travel = length_travel(Y[:, 6:6 + prob.n_tethers])
            else:
                travel = self.actuator.travel.copy()
            extra = actuator_columns(prob, kind, log.stack("cmd"), log.stack("del"))
            if getattr(self.controller, "switching", False):
                extra["switch_state"] = log.stack("sw")
        estimate = trace = None
        if self.estimator is not None:
            estimate = log.stack("est")
            meas = log.stack("meas")
            for j in range(prob.n_tethers):
                extra[f"tension_meas_{j + 1}_n"] = prob.scaling.force_n(meas[:, j])
            trace = {k: np.asarray(v) for k, v in self.trace.items()}
            trace["flags"] = np.array(self.flags).reshape(-1, prob.n_tethers)
        return LoopOutput(Y, lam, strain, concatenate_events(log.ev), self.nfev, self.nsteps,
                          self.samples, extra, travel, trace, estimate, unstretched=unstretched,
                          cuts=[theta for theta, _ in self.applied], breaks=self.breaks)
