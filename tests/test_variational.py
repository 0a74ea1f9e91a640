"""The variational equations: the flow's transition matrix across a slack/taut transition."""

from __future__ import annotations

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.integrate import dense, integrator, sampleflow, stepper
from tethercontrol.model import jacobians, massless, tension, variational
from tethercontrol.problem.build import build_problem

PROB = build_problem(tc.case("paper-1km-two"))


def _flow(y0, T, var=False):
    """The plant's flow over ``[0, T]``; with ``var`` the state's transition matrix along, as
    the filters and the Floquet analysis integrate it (``flow_pieces`` with ``VAR_EQUATIONS``:
    the variational equations through DOP853's stages and every transition)."""
    settings = integrator.Settings(1e-12, 1e-14, 10**7)
    if var:
        return sampleflow.flow_pieces(y0, np.array([0.0, T]), PROB.act[None].copy(),
                                      np.array([T]), 0.0, np.zeros(2), settings, PROB.model,
                                      sampleflow.VAR_EQUATIONS)
    return integrator.integrate(y0, 0.0, T, T, 0.0, np.zeros(2), np.array([T]), settings,
                                PROB.model, PROB.act, integrator.no_watch())


def _central(flow, x0, steps):
    """Central differences of ``flow`` at ``x0``, column k with step ``steps[k]``.

    Each step is where the difference is most accurate: its round-off is the integrator's
    tolerance (1e-12) over h, and differencing across the kink of the tension law errs by O(h)
    with a constant set by the direction. Along the stretch (the radial direction, the length)
    the tension changes ~1e4 times faster than along the others, so that column takes a step
    100 times smaller. The result is then good to about 1e-5 of each column (measured for steps
    1e-9..1e-6: the error has a floor of 1e-6..1e-5 per column).
    """
    fd = np.zeros((6, 6))
    for k, h in enumerate(steps):
        dx = np.zeros(x0.size)
        dx[k] = h
        fd[:, k] = (flow(x0 + dx) - flow(x0 - dx)) / (2 * h)
    return fd


def _columns_agree(M, fd, rtol=3e-5):
    for k in range(6):
        assert np.max(np.abs(M[:, k] - fd[:, k])) <= rtol * np.max(np.abs(fd[:, k])), k


def test_flow_jacobian_equals_the_branch_jacobian():
    y = PROB.y0.copy()
    y[0] += 1e-4
    y[3] += 1e-3
    J = np.empty((6, 6))
    variational.flow_jacobian(0.0, y, J, PROB.model, PROB.act)
    A, *_ = jacobians.branch_jacobians(y, (True, True), PROB.P, PROB.delta, PROB.eta, PROB.kreel,
                                       np.zeros(2))
    np.testing.assert_allclose(J, A[:6, :6], rtol=1e-12, atol=1e-9)


def test_the_extended_right_hand_side_carries_the_models_own():
    # state_derivative_var computes the forces with the Jacobian: its first 6 + N entries are
    # massless.state_derivative's to the bit, on both branches and with a reel moving

    act = PROB.act.copy()
    # (along-track offsets from the initial state: both tethers taut, tether 1 slack; then reeling)
    for dz, rate in ((1e-4, 0.0), (3e-3, 0.0), (1e-4, 0.3)):
        act[:, 0] = rate
        y = np.concatenate([PROB.y0, np.arange(36.0) / 36])
        y[2] += dz
        slack = [tension.tether_tension(0.1, y, j, PROB.model, act)[0]
                 == 0.0 for j in range(2)]
        assert slack == [dz > 1e-3, False]
        ext, own = np.empty(y.size), np.empty(PROB.y0.size)
        variational.state_derivative_var(0.1, y, ext, PROB.model, act)
        massless.state_derivative(0.1, y[:8], own, PROB.model, act)
        assert np.array_equal(ext[:8], own)


def test_transition_matrix_across_an_event_matches_finite_differences():
    # from the paper's initial state tether 2 goes slack at theta = 0.0175 (Fig. 3's first load
    # transfer): integrate past it
    T = 0.02
    out = _flow(np.concatenate([PROB.y0, np.eye(6).ravel()]), T, var=True)
    assert out.ev_theta.size == 1 and 0 < out.ev_theta[0] < T
    Phi = out.y[8:].reshape(6, 6)
    # (columns: x, y (radial), z and their rates)
    fd = _central(lambda y: _flow(y, T).y[:6], PROB.y0, [1e-6, 1e-8, 1e-6, 1e-6, 1e-7, 1e-6])
    _columns_agree(Phi, fd)
    # the mean is the same whether or not the variational equations ride along, to the tolerance
    # (1e-12): the steps differ, as the error norm then includes the transition matrix
    np.testing.assert_allclose(out.y[:8], _flow(PROB.y0, T).y, rtol=0, atol=1e-10)


def test_the_filters_transition_matrix_is_the_spherical_flows():
    # what Estimator.predict hands filterpy as F: S(end) Phi_c T(start), against central
    # differences of the flow in the filter's own coordinates (alpha, gamma, l and rates), across
    # the first slack event at 1 km
    from tethercontrol.design.files import load_estimator
    from tethercontrol.estimation.ekf import Estimator
    from tethercontrol.loop.sensors import TensionSensors

    d = load_estimator("ekf")
    est = Estimator(d, PROB, False, TensionSensors(d, PROB.scaling, 2, np.random.default_rng(0)),
                    PROB.y0[:6])
    T = 0.02
    q0 = est.to_spherical(PROB.y0[:6])
    est.kf.x = q0.copy()

    def flow(q):
        return est.to_spherical(_flow(np.concatenate([est.to_cartesian(q), PROB.y0[6:]]), T).y[:6])

    out = _flow(np.concatenate([est.to_cartesian(q0), PROB.y0[6:], np.eye(6).ravel()]), T, var=True)
    assert out.ev_theta.size == 1
    est.predict(est.to_cartesian(q0), out.y[:6], out.y[8:].reshape(6, 6), T)
    # (columns: alpha, gamma, l, and their rates)
    fd = _central(flow, q0, [1e-6, 1e-6, 1e-8, 1e-6, 1e-6, 1e-7])
    _columns_agree(est.kf.F, fd)
    np.testing.assert_allclose(est.kf.x, flow(q0), rtol=0, atol=1e-10)


def _closed_loop_states(case, n_states):
    """Truth states along a closed-loop run (the motion the filter's mean follows)."""
    r = tc.simulate(tc.case(case), 0.3, controller="lqr-reel-rate", points_per_orbit=40)
    return build_problem(tc.case(case)), r.state[1::max(1, r.state.shape[0] // n_states)]


def _sample(y0, cuts, acts, t_eval, var, prob=PROB, tol=(1e-9, 1e-12)):
    return sampleflow.flow_pieces(y0, cuts, acts, t_eval, 0.0, np.zeros(prob.n_tethers),
                                  integrator.Settings(*tol, 10**6), prob.model, var)


@pytest.mark.parametrize("case, seconds, tol, least", [
    ("paper-100km-two", 1.0, 1e-10, 8), ("paper-1km-two", 1.0, 1e-7, 3),
    ("paper-100km-two", 30.0, 1e-5, 4), ("paper-100km-two", 300.0, 1e-5, 4)])
def test_the_magnus_step_is_the_variational_equations_over_a_sample(case, seconds, tol, least):
    # over a sample without a slack/taut transition, the fourth-order Magnus steps
    # (sampleflow.flow_pieces with VAR_MAGNUS) against the variational equations
    # (VAR_EQUATIONS), from states of a closed-loop run; worst column, measured: 1.3e-11 for 1 s
    # at 100 km (one step), 1.8e-8 for 1 s at 1 km (two: the stiffer tether's elastic phase is
    # 0.72 rad a second), 1.9e-6 and 3.4e-6 for 30 s and 300 s at 100 km (6 and 60 steps; one
    # step over 100 s was off by 0.4, which made a 0.01 Hz filter diverge). The mean is the
    # plain integration's, to the bit.
    prob, states = _closed_loop_states(case, 12)
    n = prob.n_tethers
    T = prob.scaling.theta(seconds)
    cuts, acts, t_eval = np.array([0.0, T]), prob.act[None].copy(), np.array([0.5 * T, T])
    compared = 0
    for y in states:
        y0 = np.concatenate([y[:6 + n], np.eye(6).ravel()])
        ref, mag = (_sample(y0, cuts, acts, t_eval, v, prob)
                    for v in (sampleflow.VAR_EQUATIONS, sampleflow.VAR_MAGNUS))
        plain = _sample(y0[:6 + n], cuts, acts, t_eval, sampleflow.VAR_NONE, prob)
        if ref.ev_theta.size:
            continue
        compared += 1
        _columns_agree(mag.y[6 + n:].reshape(6, 6), ref.y[6 + n:].reshape(6, 6), rtol=tol)
        assert np.array_equal(mag.y[:6 + n], plain.y)
        assert mag.n_eval == 2 and np.array_equal(mag.y_eval[:2], plain.y_eval[:2])
    assert compared >= least  # (at 1 km some samples hold a transition: those are the next test's)


@pytest.mark.parametrize("case, orbits, tol", [("paper-100km-two", 0.3, 1e-10),
                                               ("paper-1km-two", 0.02, 3e-7)])
def test_the_magnus_steps_run_across_the_reels_ramp_ends(case, orbits, tol, monkeypatch):
    # a closed loop's samples, each cut where a reel's rate ramp ends (the filter's mean goes
    # through the plant's pieces with their actuator tables): the Magnus steps over the whole
    # sample, across the cuts, against the variational equations integrated piece by piece.
    # Worst column, measured: 1.1e-11 at 100 km, as without cuts (with the step's own Gauss
    # points for the integral of J, 2.7e-9: the second derivative of J jumps at a cut); at 1 km,
    # in the run's first 0.02 orbit, 2.3e-8 to 1.2e-7 (Magnus steps piece by piece, the earlier
    # method: 2.3e-8 to 5.5e-7)
    seen = []
    flow = sampleflow.flow_pieces

    def spy(y0, cuts, acts, *rest):
        if cuts.size > 2 and rest[-1] == sampleflow.VAR_MAGNUS:
            seen.append((y0.copy(), cuts.copy(), acts.copy()))
        return flow(y0, cuts, acts, *rest)

    monkeypatch.setattr(sampleflow, "flow_pieces", spy)
    # (at 100 km the ramps end inside samples from 0.2 orbits on, at 1 km from the start)
    tc.simulate(tc.case(case), orbits, controller="lqr-reel-rate", estimator="ekf",
                loop="python")
    prob = build_problem(tc.case(case))
    compared = 0
    for y0, cuts, acts in seen[::max(1, len(seen) // 12)]:
        t_eval = np.array([0.5 * (cuts[0] + cuts[-1]), cuts[-1]])
        ref, mag, plain = (flow(y0[:8] if v == sampleflow.VAR_NONE else y0, cuts, acts, t_eval,
                                0.0, np.zeros(2), integrator.Settings(1e-9, 1e-12, 10**6),
                                prob.estimator_model, v)
                           for v in (sampleflow.VAR_EQUATIONS, sampleflow.VAR_MAGNUS,
                                     sampleflow.VAR_NONE))
        if ref.ev_theta.size:
            continue
        compared += 1
        assert np.any(acts[1:] != acts[0])  # (the pieces' tables differ: a ramp ends in them)
        _columns_agree(mag.y[8:].reshape(6, 6), ref.y[8:].reshape(6, 6), rtol=tol)
        # (the mean: the plain integration's through the same pieces, to the bit)
        assert np.array_equal(mag.y[:8], plain.y) and np.array_equal(mag.y_eval, plain.y_eval)
        # and within the tolerances of DOP853's through every piece (the short steps'
        # difference, measured over all of these runs' samples: at most 0.013 of atol + rtol |y|
        # at 100 km, 0.075 at 1 km)
        scale = 1e-12 + 1e-9 * np.abs(ref.y[:8])
        assert np.max(np.abs(mag.y[:8] - ref.y[:8]) / scale) <= 0.2
    assert compared >= 6


def test_the_magnus_step_hands_a_transition_to_the_variational_equations():
    # across the first slack event at 1 km (theta = 0.0175) VAR_MAGNUS runs the sample again
    # with the variational equations: the same transition matrix, and the event listed once
    T = 0.02
    y0 = np.concatenate([PROB.y0, np.eye(6).ravel()])
    cuts, acts, t_eval = np.array([0.0, T]), PROB.act[None].copy(), np.array([T])
    tol = (1e-12, 1e-14)
    ref, mag = (_sample(y0, cuts, acts, t_eval, v, tol=tol)
                for v in (sampleflow.VAR_EQUATIONS, sampleflow.VAR_MAGNUS))
    assert mag.ev_theta.size == 1 and mag.ev_theta[0] == ref.ev_theta[0]
    assert np.array_equal(mag.y, ref.y)
    assert np.array_equal(mag.y_eval, ref.y_eval)  # (the model's state only, both)
    assert mag.nfev > ref.nfev and mag.nsteps > ref.nsteps  # (the first, plain attempt counts)


def test_the_flow_through_pieces_is_the_integrators_piece_by_piece():
    # without a transition matrix, flow_pieces is integrate called piece by piece with each
    # piece's table, the step size carried over, to the bit; except that a piece of at most
    # SHORT_PIECE of the sample (the first, 3e-7 long, as a ramp ends) takes one bs23_step
    # (its output from the step's dense output), and the step size is carried over it
    cuts = np.array([0.0, 3e-7, 0.004, 0.01])
    acts = np.repeat(PROB.act[None], 3, axis=0)
    acts[1:, :, 0] += 1e-3  # (a reel rate that changes at the first cut)
    acts[2, :, 1] = 0.5
    t_eval = np.array([1e-7, 0.004, 0.007, 0.01])
    got = _sample(PROB.y0, cuts, acts, t_eval, sampleflow.VAR_NONE)
    K, y, first = np.empty((4, PROB.y0.size)), np.empty(PROB.y0.size), np.empty(PROB.y0.size)
    assert stepper.bs23_step(massless.state_derivative, 0.0, PROB.y0, 3e-7, K, y,
                             np.empty(y.size), 1e-9, 1e-12, PROB.model, acts[0]) < 1.0
    dense.bs23_eval(1e-7 / 3e-7, PROB.y0, 3e-7, K, first)
    h, side, rows, nfev, nsteps = 0.0, np.ones(2), [first[None]], 4, 1
    for q in (1, 2):
        te = t_eval[(t_eval > cuts[q]) & (t_eval <= cuts[q + 1])]
        r = integrator.integrate(y, cuts[q], cuts[q + 1], cuts[q + 1], h, side, te,
                                 integrator.Settings(1e-9, 1e-12, 10**6), PROB.model, acts[q],
                                 integrator.no_watch())
        y, h, nfev, nsteps = r.y, r.h_abs, nfev + r.nfev, nsteps + r.nsteps
        rows.append(r.y_eval[:r.n_eval])
    assert np.array_equal(got.y, y) and got.h_abs == h
    assert got.nfev == nfev and got.nsteps == nsteps
    assert got.n_eval == 4 and np.array_equal(got.y_eval, np.concatenate(rows))


@pytest.mark.parametrize("cuts", [
    [0.0, 1.0], [0.0, 0.3, 1.0], [0.0, 0.01, 0.0101, 1.0], [0.0, 0.3, 0.3, 0.6, 1.0],
    [0.0, 1 / 3, 2 / 3, 1.0], [0.0, 1e-12, 1.0 - 1e-12, 1.0]])
@pytest.mark.parametrize("stiffness", [0.01, 1.0])
def test_the_magnus_grid_integrates_j_exactly_across_cuts(cuts, stiffness):
    # the grid's quadrature of J over each Magnus step: two Gauss points on each side of a cut
    # inside the step, so that a function whose second derivative jumps at a cut, (t - c)_+^3,
    # and any cubic are integrated exactly; the commutator's points are the step's own Gauss
    # points. stiffness 1 (|J|_1 = 1, the elastic phase 1 rad) takes 3 steps over [0, 1], whose
    # boundaries are the cuts 1/3 and 2/3; 0.01 takes one step
    cuts = np.array(cuts)
    t_sub, t_pts, comm, w, row, start = sampleflow.magnus_grid(0.0, 1.0, stiffness * np.eye(6),
                                                               cuts)
    assert t_sub.size - 1 == (1 if stiffness == 0.01 else 3)
    assert np.all(np.diff(t_pts) >= 0)
    g = np.sqrt(3.0) / 6.0
    for s in range(t_sub.size - 1):
        a, b = t_sub[s], t_sub[s + 1]
        np.testing.assert_allclose(t_pts[comm[s]],
                                   [a + (0.5 - g) * (b - a), a + (0.5 + g) * (b - a)], atol=1e-15)
        pts, ww = t_pts[row[start[s]:start[s + 1]]], w[start[s]:start[s + 1]]
        assert np.all((pts >= a) & (pts <= b))
        for c in [a] + [c for c in cuts[1:-1] if a < c < b]:
            exact = ((b - c) ** 4 - max(a - c, 0.0) ** 4) / 4
            assert abs(ww @ np.maximum(pts - c, 0.0) ** 3 - exact) <= 1e-15 * (b - a), (s, c)


def test_a_short_piece_with_a_transition_is_left_to_dop853():
    # a piece short enough for one RK23 step by its error norm (4e-8 long, across the kink:
    # 2e-6 either side gives a norm of 18), but holding the first slack event at 1 km (theta =
    # 0.0175): the short step is refused for the branch change, and the flow is the integrator
    # called piece by piece (DOP853 locating the event), to the bit, with 4 more evaluations
    ev = _flow(PROB.y0, 0.02).ev_theta[0]
    a = ev - 2e-8
    start = integrator.integrate(PROB.y0, 0.0, a, a, 0.0, np.zeros(2), np.array([a]),
                                 integrator.Settings(1e-9, 1e-12, 10**6), PROB.model, PROB.act,
                                 integrator.no_watch())
    y0 = start.y
    cuts = np.array([a, ev + 2e-8, a + 0.01])
    acts = np.repeat(PROB.act[None], 2, axis=0)
    K, y = np.empty((4, y0.size)), np.empty(y0.size)
    assert stepper.bs23_step(massless.state_derivative, a, y0, cuts[1] - a, K, y,
                             np.empty(y.size), 1e-9, 1e-12, PROB.model, acts[0]) < 1.0
    got = _sample(y0, cuts, acts, np.array([cuts[-1]]), sampleflow.VAR_NONE)
    y, h, side, nfev, nsteps = y0, 0.0, np.zeros(2), 0, 0
    for q in range(2):
        te = np.array([cuts[-1]]) if q == 1 else np.empty(0)
        r = integrator.integrate(y, cuts[q], cuts[q + 1], cuts[q + 1], h, side, te,
                                 integrator.Settings(1e-9, 1e-12, 10**6), PROB.model, acts[q],
                                 integrator.no_watch())
        y, h, nfev, nsteps = r.y, r.h_abs, nfev + r.nfev, nsteps + r.nsteps
        if q == 0:
            assert r.ev_theta.size == 1  # (the event is in the short piece)
    assert np.array_equal(got.y, y) and got.h_abs == h
    assert got.ev_theta.size == 1 and abs(got.ev_theta[0] - ev) < 1e-9
    assert got.nfev == nfev + 4 and got.nsteps == nsteps
