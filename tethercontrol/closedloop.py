"""Sampled-data closed loop: a controller (:mod:`tethercontrol.laws`) on the nonlinear model.

At each sample ``theta_k = k T`` the controller reads the state (the truth, or an estimate once an
estimator is given), its command is limited by the actuator and held (zero-order hold), and the
plant is integrated to the next sample with the compiled core. Actuators:

* tension servo: the delivered tension moves from its current value towards the limited command
  through the first-order lag (exactly, within the sample); the tether then pulls with it whatever
  its strain (the servo pays out or reels in as needed), so it has no slack events, and its
  unstretched length is reported as the reel length that carries that tension,
  ``L0 = L_j / (1 + T / EA)``;
* reel-rate actuator: the reel rate ramps from its current value towards the limited command at
  the acceleration limit and is then held; the sample is split where a ramp ends, so every
  integrated segment is smooth. The tether stays elastic, with its slack/taut events.
"""

from __future__ import annotations

import math
import time

import numpy as np

from . import dynamics, integrator, kinematics
from .errors import ConfigurationError, SimulationError
from .laws import Design, load_design, make_controller, measure
from .parameters import System
from .problem import build_problem, output_grid
from .results import SimulationResult, make_result
from .runner import run_scipy


def _segments_reel(t0, t1, u_cur, u_cmd, a_max):
    """Split [t0, t1] where each tether's ramp towards ``u_cmd`` ends.

    Returns ``[(a, b, u_at_a, slope)]`` with per-tether arrays, and the rates at ``t1``.
    """
    n = u_cur.size
    delta = u_cmd - u_cur
    reach = np.where(np.isfinite(a_max) & (a_max > 0), np.abs(delta) / a_max, 0.0)
    cuts = sorted({t0, t1, *[t0 + r for r in reach if 0.0 < r < t1 - t0]})
    segs = []
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        u_a = np.empty(n)
        slope = np.zeros(n)
        mid = 0.5 * (a + b) - t0  # decide at the midpoint: a cut lies exactly on a ramp's end
        for j in range(n):
            if reach[j] > mid:  # ramping throughout this segment
                s = math.copysign(a_max[j], delta[j])
                u_a[j] = u_cur[j] + s * (a - t0)
                slope[j] = s
            else:
                u_a[j] = u_cmd[j]
        segs.append((a, b, u_a, slope))
    u_end = np.where(reach >= t1 - t0, u_cur + np.sign(delta) * a_max * (t1 - t0), u_cmd)
    return segs, u_end


def _travel(u0, slope, dt):
    """Reel travel |dL0| over a segment with rate ``u0 + slope s``, ``0 <= s <= dt``: split where
    the rate crosses zero."""
    out = np.abs(u0 * dt + 0.5 * slope * dt * dt)
    with np.errstate(divide="ignore", invalid="ignore"):
        s0 = np.where(slope != 0, -u0 / slope, -1.0)
    cross = (s0 > 0) & (s0 < dt)
    part1 = np.abs(u0 * s0 + 0.5 * slope * s0 * s0)
    part2 = np.abs(0.5 * slope * (dt - s0) ** 2)
    return np.where(cross, part1 + part2, out)


def simulate_closed_loop(
    system: System,
    controller=None,
    orbits: float = 2.0,
    *,
    estimator=None,
    seed: int = 0,
    estimate0=None,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    points_per_orbit: int = 2000,
    max_steps: int = 50_000_000,
    progress=None,
) -> SimulationResult:
    """Run ``controller`` and/or ``estimator`` on ``system`` for ``orbits`` orbits.

    Parameters
    ----------
    controller : Design, str or None
        A feedback law (:class:`~tethercontrol.laws.Design`, a shipped name or a file path).
        None: the plant runs open loop (only with an estimator).
    estimator : EstimatorDesign, str or None
        An EKF design (:mod:`tethercontrol.estimation`). With a controller, the controller acts on
        the estimate only (certainty equivalence) and the truth is logged beside it.
    seed : int
        Seed of the sensor noise: a run repeats bit for bit.
    estimate0 : array_like or None
        The filter's initial state (alpha, gamma, l, alpha', gamma', l'), nondimensional; by
        default the truth moved by the design's initial error in alpha and alpha'.

    Returns
    -------
    SimulationResult
        ``extra`` holds the commanded and delivered actuator values, the switching state, and with
        an estimator ``alpha_est_rad``, ``alpha_dtheta_est``, ``alpha_std_rad``,
        ``alpha_dtheta_std`` and ``tension_meas_j_n`` (the last reading, held between samples).
        ``controller`` and ``estimator`` hold their summaries; ``estimator_trace`` the per-sample
        NIS, NEES and errors.
    """
    from .estimation import Estimator, EstimatorDesign, load_estimator

    if controller is None and estimator is None:
        raise ConfigurationError("a closed-loop run needs a controller or an estimator")
    design = None
    if controller is not None:
        design = controller if isinstance(controller, Design) else load_design(controller)
    est_design = None
    if estimator is not None:
        est_design = estimator if isinstance(estimator, EstimatorDesign) else load_estimator(estimator)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigurationError(f"seed must be an integer >= 0, got {seed!r}")
    ctrl = make_controller(design, system) if design else None
    prob = build_problem(system)
    sc = prob.scaling
    n = prob.n_tethers
    W, L, F = sc.orbital_rate_rad_s, sc.length_ref_m, sc.force_ref_n
    theta_end = 2.0 * math.pi * orbits
    t_eval = output_grid(orbits, points_per_orbit)
    if ctrl is not None and ctrl.period == 0.0:
        if est_design is not None:
            raise ConfigurationError("a continuous-time law cannot run on a sampled estimator; "
                                     "give the design a sample_period_s > 0")
        return _continuous(system, design, ctrl, prob, t_eval, rtol, atol, progress)
    # the loop's base period: the sensor's if there is one, the controller's otherwise
    if est_design is not None:
        base = est_design.sensor_period_s * W
        ratio = 1
        if ctrl is not None:
            ratio = ctrl.period / base
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                raise ConfigurationError(
                    f"the controller's sample period ({design.sample_period_s:g} s) must be a whole "
                    f"multiple of the sensor period ({est_design.sensor_period_s:g} s)")
            ratio = int(round(ratio))
    else:
        base, ratio = ctrl.period, 1
    if theta_end / base > 5e7:
        raise ConfigurationError(f"{theta_end / base:.3g} samples requested; at most 5e7")
    kind = design.actuator.kind if design else None
    act = prob.act.copy()
    lam0, _ = dynamics.tensions_and_strains(np.zeros(1), prob.y0[None], prob.P, prob.delta,
                                            prob.eta, prob.kreel, act)
    lam_del = lam0[0].copy()
    u_cur = np.zeros(n)
    if kind == "tension":
        act[:, dynamics.TENSION_MODE] = 1.0
        act[:, dynamics.LAM_TARGET] = lam_del
        act[:, dynamics.LAM_START] = lam_del
        lam_max = design.actuator.tension_max_n / F
        tau = design.actuator.lag_s * W
    elif kind == "reel-rate":
        u_max = design.actuator.reel_rate_max_m_s / (L * W)
        a_max = np.full(n, design.actuator.reel_accel_max_m_s2 / (L * W * W))

    est = None
    if est_design is not None:
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
        est = Estimator(est_design, prob, kind == "tension", rng, prob.y0[:6], estimate0)
    y = prob.y0.copy()
    t = 0.0
    h = h_est = 0.0
    side = np.zeros(n)
    side_est = np.zeros(n)
    Ys, lams, strains = [], [], []
    cmd_log, del_log, sw_log, est_log, meas_log = [], [], [], [], []
    trace = {"theta": [], "nis": [], "nees": [], "nees_pitch": [], "alpha_err": [], "alpha_dtheta_err": [],
             "alpha_std": [], "alpha_dtheta_std": [], "used": []}
    ev_t, ev_j, ev_d = [], [], []
    nfev = nsteps = 0
    i_done = 0
    travel = np.zeros(n)
    cmd = np.zeros(n)
    plan = []  # actuator segments of the current controller sample: (a, b, u_a, slope)
    z = np.full(n, np.nan)
    start = time.perf_counter()
    k = 0
    while t < theta_end:
        t_next = min((k + 1) * base, theta_end)
        if est is not None:
            # the true tensions now (a servo's through its lag), not at the end of the hold
            lam_true = dynamics.tensions_and_strains(np.array([t]), y[None], prob.P, prob.delta,
                                                     prob.eta, prob.kreel, act)[0][0]
            reel_true = None
            if kind == "tension":
                reel_true = dynamics.servo_reel_lengths(y[:3], prob.P, lam_true, prob.delta)
            z = est.sensors.measure(lam_true, reel_true)
            nis, used = est.update(z, t, y[6:], act)
            a_h, da_h, sa_h, sda_h = est.pitch()
            err = est.error(y[:6])
            trace["theta"].append(t)
            trace["nis"].append(nis)
            trace["nees"].append(float(err @ np.linalg.solve(est.ekf.P[:6, :6], err)))
            trace["nees_pitch"].append(est.pitch_nees(y[:6]))
            side_est[:] = 0.0  # the update may have moved the estimate across a slack boundary
            a_t, _, _, da_t, _, _ = kinematics.angles(y[:3], y[3:6])
            trace["alpha_err"].append(float(np.angle(np.exp(1j * (a_h - a_t)))))
            trace["alpha_dtheta_err"].append(float(da_h - da_t))
            trace["alpha_std"].append(sa_h)
            trace["alpha_dtheta_std"].append(sda_h)
            trace["used"].append(bool(used))
        if ctrl is not None and k % ratio == 0:
            t_ctrl_end = min(t + ctrl.period, theta_end)
            if est is not None:
                view = np.concatenate([est.cartesian(est.ekf.x), y[6:]])
            else:
                view = y
            lam_view = lam_del if kind == "tension" else dynamics.tensions_and_strains(
                np.array([t]), view[None], prob.P, prob.delta, prob.eta, prob.kreel, act)[0][0]
            cmd = np.asarray(ctrl.command(measure(t, view, lam_view)), float)
            if cmd.shape != (n,) or not np.all(np.isfinite(cmd)):
                raise SimulationError(f"controller {design.name!r} returned {cmd!r} at theta={t:.6g}")
            if kind == "tension":
                target = np.clip(cmd, 0.0, lam_max)
                act[:, dynamics.U_REF] = 0.0
                act[:, dynamics.THETA_REF] = t
                act[:, dynamics.LAM_TARGET] = target
                act[:, dynamics.LAM_START] = lam_del
                act[:, dynamics.TAU] = tau
                decay = math.exp(-(t_ctrl_end - t) / tau) if tau > 0 else 0.0
                lam_del = target + (lam_del - target) * decay
                plan = [(t, t_ctrl_end, None, None)]
            else:
                target = np.clip(cmd, -u_max, u_max)
                plan, u_cur = _segments_reel(t, t_ctrl_end, u_cur, target, a_max)
        # the pieces of the plan inside this base interval
        pieces = [(max(a, t), min(b, t_next), u_a, sl) for a, b, u_a, sl in plan
                  if min(b, t_next) > max(a, t)] if plan else [(t, t_next, None, None)]
        y_start_est = None if est is None else np.concatenate([est.cartesian(est.ekf.x), y[6:]])
        y0_est = None if est is None else y_start_est[:6].copy()
        l0_start = y[6:].copy()
        for a, b, u_a, slope in pieces:
            if kind == "reel-rate":
                # the ramp's value at a: u_a is its value at the plan segment's start
                seg0 = next(p_[0] for p_ in plan if p_[0] <= a + 1e-15 and p_[1] >= b - 1e-15)
                act[:, dynamics.U_REF] = u_a + slope * (a - seg0)
                act[:, dynamics.U_SLOPE] = slope
                act[:, dynamics.THETA_REF] = a
                travel += _travel(act[:, dynamics.U_REF], slope, b - a)
            status, t_stop, y, h, ye, n_filled, et, ej, ed, nf, ns = integrator.integrate(
                y, a, b, b, h, side, t_eval[i_done:], rtol, atol, max_steps - nsteps,
                prob.P, prob.delta, prob.eta, prob.kreel, act)
            nfev += nf
            nsteps += ns
            if status != integrator.STATUS_OK:
                raise SimulationError(
                    f"closed-loop integration failed at theta={t_stop:.6g} rad: "
                    f"{integrator.STATUS_MESSAGES[status]}")
            if est is not None:
                # the estimate follows the same known inputs (its own slack/taut branch)
                st2, _, y_start_est, h_est, ye_est, nf2, *_ = integrator.integrate(
                    y_start_est, a, b, b, h_est, side_est, t_eval[i_done:], rtol, atol,
                    max_steps, prob.P, prob.delta, prob.eta, prob.kreel, act)
                if st2 != integrator.STATUS_OK:
                    raise SimulationError(f"the estimate's propagation failed at theta={a:.6g} rad "
                                          f"(the estimate may have diverged)")
            if n_filled:
                te = t_eval[i_done:i_done + n_filled]
                ye = ye[:n_filled]
                lam, strain = dynamics.tensions_and_strains(te, ye, prob.P, prob.delta, prob.eta,
                                                            prob.kreel, act)
                if kind == "tension":
                    strain = lam / prob.delta
                    ye = ye.copy()
                    ye[:, 6:] = dynamics.servo_reel_lengths(ye[:, :3], prob.P, lam, prob.delta)
                    cmd_log.append(np.broadcast_to(cmd * F, lam.shape).copy())
                    del_log.append(lam * F)
                elif kind == "reel-rate":
                    rate = act[:, dynamics.U_REF] + act[:, dynamics.U_SLOPE] * (
                        te[:, None] - act[:, dynamics.THETA_REF])
                    cmd_log.append(np.broadcast_to(cmd * L * W, rate.shape).copy())
                    del_log.append(rate * L * W)
                Ys.append(ye)
                lams.append(lam)
                strains.append(strain)
                sw_log.append(np.full(n_filled, float(ctrl.switch_state if ctrl else 0)))
                if est is not None:
                    ye_est = ye_est[:n_filled]
                    a_e, _, _, da_e, _, _ = kinematics.angles(ye_est[:, :3], ye_est[:, 3:6])
                    _, _, s_a, s_da = est.pitch()
                    est_log.append(np.column_stack([a_e, da_e, np.full(n_filled, s_a),
                                                    np.full(n_filled, s_da)]))
                    meas_log.append(np.broadcast_to(z[:n] * F, (n_filled, n)).copy())
                i_done += n_filled
            ev_t.append(et)
            ev_j.append(ej)
            ev_d.append(ed)
        if est is not None:
            # the flow's Jacobian at the midpoint of the estimate's step: second-order accurate
            # (the frozen start-point Jacobian is 2000 times less so over a 1 s sample at 100 km)
            J_est = est.cartesian_jacobian_of_flow(0.5 * (y0_est + y_start_est[:6]),
                                                   0.5 * (l0_start + y[6:]), act, 0.5 * (t + t_next))
            est.predict(y0_est, y_start_est[:6], J_est, t_next - t)
        t = t_next
        k += 1
        if progress is not None and k % 200 == 0:
            progress(t / theta_end)
    if progress is not None:
        progress(1.0)
    wall = time.perf_counter() - start
    Y = np.concatenate(Ys)
    if kind == "tension":
        travel = np.sum(np.abs(np.diff(Y[:, 6:], axis=0)), axis=0)
    events = (np.concatenate(ev_t), np.concatenate(ev_j), np.concatenate(ev_d))
    result = make_result(system, prob, t_eval, Y, events, nfev, nsteps, wall, "compiled", rtol,
                         atol, lam=np.concatenate(lams), strain=np.concatenate(strains))
    if kind is not None:
        cmd_all, del_all = np.concatenate(cmd_log), np.concatenate(del_log)
        for j in range(n):
            if kind == "tension":
                result.extra[f"tension_cmd_{j + 1}_n"] = cmd_all[:, j]
            else:
                result.extra[f"reel_rate_cmd_{j + 1}_m_s"] = cmd_all[:, j]
                result.extra[f"reel_rate_{j + 1}_m_s"] = del_all[:, j]
        if design.law == "onoff":
            result.extra["switch_state"] = np.concatenate(sw_log)
        result.controller = {
            "name": design.name,
            "law": design.law,
            "actuator": kind,
            "sample_period_s": design.sample_period_s,
            "samples": int(math.ceil(k / ratio)),
            "switches": int(ctrl.switches),
            "reel_travel_m": (travel * L).tolist(),
            "acts_on": "estimate" if est is not None else "truth",
        }
        result.message += f"; closed loop with {design.name!r}"
    if est is not None:
        e = np.concatenate(est_log)
        unwrapped = np.unwrap(e[:, 0])
        # on the truth's branch of the angle: shift by whole turns only
        turns = np.round((result.alpha_rad[0] - unwrapped[0]) / (2 * math.pi))
        result.extra["alpha_est_rad"] = unwrapped + 2 * math.pi * turns
        result.extra["alpha_dtheta_est"] = e[:, 1]
        result.extra["alpha_std_rad"] = e[:, 2]
        result.extra["alpha_dtheta_std"] = e[:, 3]
        meas = np.concatenate(meas_log)
        for j in range(n):
            result.extra[f"tension_meas_{j + 1}_n"] = meas[:, j]
        result.estimator_trace = {k_: np.asarray(v) for k_, v in trace.items()}
        nis = np.asarray(trace["nis"])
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
            "rms_alpha_error_rad": float(np.sqrt(np.mean(np.square(trace["alpha_err"])))),
            "rms_alpha_dtheta_error": float(np.sqrt(np.mean(np.square(trace["alpha_dtheta_err"])))),
        }
        result.message += f"; {est_design.name} estimator, seed {seed}"
    return result


def _continuous(system, design, ctrl, prob, t_eval, rtol, atol, progress):
    """A continuous-time law (``sample_period_s = 0``): the command is evaluated inside the
    right-hand side at every stage, on the ``solve_ivp`` path (the law is Python code). Actuator
    limits are applied as saturation; no lag or acceleration limit (refused by the design)."""
    sc = prob.scaling
    n = prob.n_tethers
    kind = design.actuator.kind
    L, W, F = sc.length_ref_m, sc.orbital_rate_rad_s, sc.force_ref_n
    nan = np.full(n, np.nan)  # a continuous law cannot read the tensions it sets

    def actuators(t, y):
        cmd = np.asarray(ctrl.command(measure(t, y, nan)), float)
        act = dynamics.actuator_table(n)
        if kind == "tension":
            act[:, dynamics.TENSION_MODE] = 1.0
            act[:, dynamics.LAM_TARGET] = np.clip(cmd, 0.0, design.actuator.tension_max_n / F)
        else:
            u_max = design.actuator.reel_rate_max_m_s / (L * W)
            act[:, dynamics.U_REF] = np.clip(cmd, -u_max, u_max)
        act[:, dynamics.THETA_REF] = t
        return cmd, act

    def rhs(t, y, out, P, delta, eta, kreel, _act):
        dynamics.state_derivative(t, y, out, P, delta, eta, kreel, actuators(t, y)[1])

    def slack(t, y, g, P, eta, kreel, _act):
        dynamics.slack_functions(t, y, g, P, eta, kreel, actuators(t, y)[1])

    start = time.perf_counter()
    Y, events, nfev, nsteps = run_scipy(prob, t_eval, rtol, atol, progress, rhs=rhs, slack=slack)
    wall = time.perf_counter() - start
    lam = np.empty((t_eval.size, n))
    strain = np.empty_like(lam)
    cmds = np.empty_like(lam)
    for i, t in enumerate(t_eval):
        cmd, act = actuators(t, Y[i])
        li, si = dynamics.tensions_and_strains(t_eval[i:i + 1], Y[i:i + 1], prob.P, prob.delta,
                                               prob.eta, prob.kreel, act)
        lam[i], strain[i], cmds[i] = li[0], si[0], cmd
        if kind == "tension":
            strain[i] = lam[i] / prob.delta
            Y[i, 6:] = dynamics.servo_reel_lengths(Y[i, :3], prob.P, lam[i], prob.delta)
    result = make_result(system, prob, t_eval, Y, events, nfev, nsteps, wall, "scipy", rtol, atol,
                         lam=lam, strain=strain)
    if kind == "tension":
        for j in range(n):
            result.extra[f"tension_cmd_{j + 1}_n"] = cmds[:, j] * F
    else:
        u_max = design.actuator.reel_rate_max_m_s / (L * W)
        for j in range(n):
            result.extra[f"reel_rate_cmd_{j + 1}_m_s"] = cmds[:, j] * L * W
            result.extra[f"reel_rate_{j + 1}_m_s"] = np.clip(cmds[:, j], -u_max, u_max) * L * W
    travel = np.sum(np.abs(np.diff(Y[:, 6:], axis=0)), axis=0) * L
    result.controller = {"name": design.name, "law": design.law, "actuator": kind,
                         "sample_period_s": 0.0, "samples": None, "switches": 0,
                         "reel_travel_m": travel.tolist()}
    result.message += f"; continuous-time closed loop with {design.name!r}"
    return result
