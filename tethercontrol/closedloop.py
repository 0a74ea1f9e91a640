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

from . import dynamics, integrator
from .errors import ConfigurationError, SimulationError
from .laws import Design, load_design, make_controller, measure
from .parameters import System
from .simulation import MAX_SAMPLES, SimulationResult, _run_scipy, build_problem, make_result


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


def simulate_closed_loop(
    system: System,
    controller,
    orbits: float = 2.0,
    *,
    rtol: float = 1e-9,
    atol: float = 1e-11,
    points_per_orbit: int = 2000,
    max_steps: int = 50_000_000,
    progress=None,
) -> SimulationResult:
    """Run ``controller`` (a :class:`~tethercontrol.laws.Design`, a shipped name or a file path)
    on ``system`` for ``orbits`` orbits. Returns a :class:`SimulationResult` whose ``extra``
    columns hold the commanded and delivered actuator values and the switching state; its
    ``controller`` dict holds the switch count and the reel travel.
    """
    design = controller if isinstance(controller, Design) else load_design(controller)
    ctrl = make_controller(design, system)
    prob = build_problem(system)
    sc = prob.scaling
    n = prob.n_tethers
    W, L, F = sc.orbital_rate_rad_s, sc.length_ref_m, sc.force_ref_n
    theta_end = 2.0 * math.pi * orbits
    n_out = max(2, int(round(points_per_orbit * orbits)) + 1)
    if n_out > MAX_SAMPLES:
        raise ConfigurationError(f"{n_out} output samples requested; at most {MAX_SAMPLES:.0e}")
    t_eval = np.linspace(0.0, theta_end, n_out)
    period = ctrl.period
    if period == 0.0:
        return _continuous(system, design, ctrl, prob, t_eval, rtol, atol, progress)
    if theta_end / period > 5e7:
        raise ConfigurationError(f"{theta_end / period:.3g} controller samples requested; at most 5e7")
    kind = design.actuator.kind
    act = prob.act.copy()
    lam0, _ = dynamics.tensions_and_strains(np.zeros(1), prob.y0[None], prob.P, prob.delta,
                                            prob.eta, prob.kreel, act)
    lam_del = lam0[0].copy()
    u_cur = np.zeros(n)
    if kind == "tension":
        act[:, dynamics.TENSION_MODE] = 1.0
        lam_max = design.actuator.tension_max_n / F
        tau = design.actuator.lag_s * W
    else:
        u_max = design.actuator.reel_rate_max_m_s / (L * W)
        a_max = np.full(n, design.actuator.reel_accel_max_m_s2 / (L * W * W))

    y = prob.y0.copy()
    t = 0.0
    h = 0.0
    side = np.zeros(n)
    Ys, lams, strains = [], [], []
    cmd_log, del_log, sw_log = [], [], []
    ev_t, ev_j, ev_d = [], [], []
    nfev = nsteps = 0
    i_done = 0
    travel = np.zeros(n)
    start = time.perf_counter()
    k = 0
    while t < theta_end:
        t_next = min((k + 1) * period, theta_end)
        meas = measure(t, y, lam_del if kind == "tension" else dynamics.tensions_and_strains(
            np.array([t]), y[None], prob.P, prob.delta, prob.eta, prob.kreel, act)[0][0])
        cmd = np.asarray(ctrl.command(meas), float)
        if cmd.shape != (n,) or not np.all(np.isfinite(cmd)):
            raise SimulationError(f"controller {design.name!r} returned {cmd!r} at theta={t:.6g}")
        if kind == "tension":
            target = np.clip(cmd, 0.0, lam_max)
            act[:, dynamics.U_REF] = 0.0
            act[:, dynamics.THETA_REF] = t
            act[:, dynamics.LAM_TARGET] = target
            act[:, dynamics.LAM_START] = lam_del
            act[:, dynamics.TAU] = tau
            segs = [(t, t_next, None, None)]
            lam_del = target + (lam_del - target) * (math.exp(-(t_next - t) / tau) if tau > 0 else 0.0)
        else:
            target = np.clip(cmd, -u_max, u_max)
            segs, u_end = _segments_reel(t, t_next, u_cur, target, a_max)
        for a, b, u_a, slope in segs:
            if kind == "reel-rate":
                act[:, dynamics.U_REF] = u_a
                act[:, dynamics.U_SLOPE] = slope
                act[:, dynamics.THETA_REF] = a
                travel += np.abs(u_a * (b - a) + 0.5 * slope * (b - a) ** 2)  # monotone in a segment
            status, t_stop, y, h, ye, n_filled, et, ej, ed, nf, ns = integrator.integrate(
                y, a, b, b, h, side, t_eval[i_done:], rtol, atol, max_steps - nsteps,
                prob.P, prob.delta, prob.eta, prob.kreel, act)
            nfev += nf
            nsteps += ns
            if status != integrator.STATUS_OK:
                raise SimulationError(
                    f"closed-loop integration failed at theta={t_stop:.6g} rad: "
                    f"{integrator.STATUS_MESSAGES[status]}")
            if n_filled:
                te = t_eval[i_done:i_done + n_filled]
                ye = ye[:n_filled]
                lam, strain = dynamics.tensions_and_strains(te, ye, prob.P, prob.delta, prob.eta,
                                                            prob.kreel, act)
                if kind == "tension":
                    # the reel length that carries the delivered tension
                    strain = lam / prob.delta
                    dist = np.linalg.norm(ye[:, None, :3] - prob.P[None], axis=-1)
                    ye = ye.copy()
                    ye[:, 6:] = dist / (1.0 + strain)
                    delivered = lam * F
                    commanded = np.broadcast_to(cmd * F, lam.shape)
                else:
                    rate = act[:, dynamics.U_REF] + act[:, dynamics.U_SLOPE] * (
                        te[:, None] - act[:, dynamics.THETA_REF])
                    delivered = rate * L * W
                    commanded = np.broadcast_to(cmd * L * W, rate.shape)
                Ys.append(ye)
                lams.append(lam)
                strains.append(strain)
                cmd_log.append(np.array(commanded))
                del_log.append(np.array(delivered))
                sw_log.append(np.full(n_filled, float(ctrl.switch_state)))
                i_done += n_filled
            ev_t.append(et)
            ev_j.append(ej)
            ev_d.append(ed)
        if kind == "reel-rate":
            u_cur = u_end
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
    if kind == "tension":
        names = ("tension_cmd_{}_n", None)
    else:
        names = ("reel_rate_cmd_{}_m_s", "reel_rate_{}_m_s")
    cmd_all, del_all = np.concatenate(cmd_log), np.concatenate(del_log)
    for j in range(n):
        result.extra[names[0].format(j + 1)] = cmd_all[:, j]
        if names[1]:
            result.extra[names[1].format(j + 1)] = del_all[:, j]
    if design.law == "onoff":
        result.extra["switch_state"] = np.concatenate(sw_log)
    result.controller = {
        "name": design.name,
        "law": design.law,
        "actuator": kind,
        "sample_period_s": design.sample_period_s,
        "samples": k,
        "switches": int(ctrl.switches),
        "reel_travel_m": (travel * L).tolist(),
    }
    result.message += f"; closed loop with {design.name!r} ({k} samples)"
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
    Y, events, nfev, nsteps = _run_scipy(prob, t_eval, rtol, atol, progress, rhs=rhs, slack=slack)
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
            dist = np.linalg.norm(Y[i, :3][None] - prob.P, axis=-1)
            Y[i, 6:] = dist / (1.0 + strain[i])
        else:
            cmds[i] = cmd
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
