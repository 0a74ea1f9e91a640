"""The plant's short pieces: a piece before a reel's ramp end in one Bogacki-Shampine step.

The reference for the step's accuracy is scipy's ``solve_ivp`` (DOP853 at tolerances far below
the run's) on the model's right-hand side over the same piece; the refusals are checked on the
states where the integrator must take over: a slack/taut transition, a tether about to break
where it is cut, and a break that stops the run.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

import tethercontrol as tc
from tethercontrol.integrate import integrator, shortpiece
from tethercontrol.model import massless
from tethercontrol.model.plant import max_strain
from tethercontrol.model.records import THETA_REF, U_REF, U_SLOPE
from tethercontrol.problem.build import build_problem

PROB = build_problem(tc.case("paper-1km-two"))
RTOL, ATOL = 1e-9, 1e-11  # (simulate's defaults)
SETTINGS = integrator.Settings(RTOL, ATOL, 10**6)
#: one second in the model's angle (the orbit angle: 1.18e-3 rad at 1 km)
SECOND = PROB.scaling.theta(1.0)


def _ramp_act(a):
    """Both reels ramping from 0.01 m/s at 0.1 m/s^2 (``lqr-reel-rate``'s limit) from ``a``, in
    the model's units (lengths in the tether's, 1 km; time in the orbit angle)."""
    act = PROB.act.copy()
    act[:, U_REF] = PROB.scaling.length(0.01) / SECOND
    act[:, U_SLOPE] = PROB.scaling.length(0.1) / SECOND**2
    act[:, THETA_REF] = a
    return act


def _reference(y0, a, b, act, t_eval):
    out = np.empty(y0.size)

    def f(t, y):
        massless.state_derivative(t, y, out, PROB.model, act)
        return out.copy()

    sol = solve_ivp(f, (a, b), y0, method="DOP853", rtol=1e-13, atol=1e-15, dense_output=True)
    return sol.y[:, -1], sol.sol(t_eval).T


def _start(theta):
    """The uncontrolled state at ``theta`` (the tethers taut), its sides."""
    side = np.zeros(PROB.n_tethers)
    r = integrator.integrate(PROB.y0, 0.0, theta, theta, 0.0, side, np.empty(0), SETTINGS,
                             PROB.model, PROB.act, integrator.no_watch())
    return r.y, side


def _try(y, a, b, side, act, peak, t_eval=None):
    t_eval = np.empty(0) if t_eval is None else t_eval
    y_eval = np.zeros((t_eval.size, y.size))
    work = integrator.workspace(y.size, side.size)
    return shortpiece.short_piece(work, y, a, b, side, t_eval, y_eval, SETTINGS, PROB.model, act,
                                  peak), y_eval


def test_a_ramp_piece_meets_the_tolerances_against_solve_ivp():
    # a piece of 3 ms (a rate change of 0.3 mm/s at the limit) at theta 0.01, with two output
    # points inside: the step's end and its cubic dense output against DOP853 at 1e-13
    a = 0.01  # (before the first slack event, at 0.0175)
    b = a + 0.003 * SECOND
    y0, side = _start(a)
    act = _ramp_act(a)
    t_eval = np.array([a + 0.001 * SECOND, b])
    want_end, want_pts = _reference(y0, a, b, act, t_eval)
    y = y0.copy()
    ok, y_eval = _try(y, a, b, side, act, integrator.no_watch(), t_eval)
    assert ok
    scale = ATOL + RTOL * np.abs(want_end)
    assert np.all(np.abs(y - want_end) <= scale)
    assert np.all(np.abs(y_eval - want_pts) <= scale)
    assert np.array_equal(y_eval[-1], y)  # (the output at the step's end is its end state)
    assert np.all(side == 1.0)  # (both taut, recorded)


def test_a_piece_holding_a_slack_event_is_refused_and_left_alone():
    # the first slack event of the uncontrolled 1 km run: a piece 4e-8 long across it
    ev = integrator.integrate(PROB.y0, 0.0, 0.02, 0.02, 0.0, np.zeros(2), np.empty(0), SETTINGS,
                              PROB.model, PROB.act, integrator.no_watch()).ev_theta[0]
    y0, side = _start(ev - 2e-8)
    y, side0 = y0.copy(), side.copy()
    ok, y_eval = _try(y, ev - 2e-8, ev + 2e-8, side, PROB.act, integrator.no_watch(),
                      np.array([ev]))
    assert not ok
    assert np.array_equal(y, y0) and np.array_equal(side, side0)
    assert np.all(y_eval == 0.0)  # (the output point inside is left to DOP853)


def _watch(limit, mode):
    return np.vstack([np.full(2, -np.inf), np.full(2, np.nan), np.full(2, limit),
                      np.full(2, mode)])


def test_the_strain_watch_is_updated_or_hands_the_piece_to_dop853():
    a = 0.01  # (before the first slack event, at 0.0175)
    b = a + 0.003 * SECOND
    y0, side = _start(a)
    act = _ramp_act(a)
    eps = max(max_strain(a, y0, j, PROB.model, act) for j in range(2))
    # far from breaking, whether a break stops the run or cuts the tether: taken, the watch
    # holds the strain at the piece's end
    for mode in (integrator.ON_BREAK_STOP, integrator.ON_BREAK_CUT):
        peak = _watch(10 * eps, mode)
        y = y0.copy()
        assert _try(y, a, b, side.copy(), act, peak)[0]
        np.testing.assert_array_equal(peak[0], [max_strain(b, y, j, PROB.model, act)
                                                for j in range(2)])
        assert np.all(np.isnan(peak[1])) and np.all(peak[3] == mode)
    # within BREAK_MARGIN of a tether's breaking strain where it is cut: DOP853 locates it
    for limit, mode in ((1.05 * eps, integrator.ON_BREAK_CUT),  # (the breach search)
                        (0.5 * eps, integrator.ON_BREAK_STOP)):  # (a break that stops the run)
        peak = _watch(limit, mode)
        before, y, sides = peak.copy(), y0.copy(), side.copy()
        ok, y_eval = _try(y, a, b, sides, act, peak, np.array([b]))
        assert not ok
        np.testing.assert_array_equal(peak, before)
        assert np.array_equal(y, y0) and np.array_equal(sides, side) and np.all(y_eval == 0.0)


def test_the_reel_loop_takes_its_ramp_pieces_in_short_steps():
    # lqr-reel-rate at 1 Hz: each sample is the ramp's two short pieces and the hold. With
    # DOP853 on every piece a sample took 40 evaluations (three twelve-stage steps and their
    # restarts); with the short steps, 4 + 4 and the hold's step, 22
    r = tc.simulate(tc.case("paper-1km-two"), 0.05, controller="lqr-reel-rate")
    assert r.nfev / r.controller["samples"] < 25
