"""The censored (Tobit) tension update of the EKF."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.design.files import load_estimator
from tethercontrol.estimation import core
from tethercontrol.estimation.core import censored_moments
from tethercontrol.estimation.ekf import Estimator
from tethercontrol.loop.sensors import TensionSensors
from tethercontrol.problem.build import build_problem


@pytest.mark.parametrize("mu, var, z, r", [
    (0.1, 0.04, 0.02, 1e-4),    # predicted taut, read near zero
    (-0.1, 0.04, 0.3, 1e-3),    # predicted slack, read clearly taut
    (0.05, 0.01, -0.01, 1e-4),  # near the kink
    (-2.0, 0.25, 0.001, 1e-4),  # deep slack, read zero
])
def test_moments_match_importance_sampling(mu, var, z, r):
    # reference: the posterior of s ~ N(mu, var) given z = max(0, s) + N(0, r), by weighting
    # prior draws with the likelihood; the predictive of z by direct simulation
    rng = np.random.default_rng(1)
    s = rng.normal(mu, np.sqrt(var), 4_000_000)
    w = np.exp(-0.5 * (z - np.maximum(s, 0.0)) ** 2 / r)
    w /= w.sum()
    mean = float(w @ s)
    zz = np.maximum(s, 0.0) + rng.normal(0.0, np.sqrt(r), s.size)
    m, v, ez, vz = censored_moments(mu, var, z, r)
    assert m == pytest.approx(mean, abs=3e-3 * np.sqrt(var))
    assert v == pytest.approx(float(w @ s**2) - mean**2, rel=0.02, abs=1e-6 * var)
    assert ez == pytest.approx(zz.mean(), abs=3e-3 * np.sqrt(var + r))
    assert vz == pytest.approx(zz.var(), rel=0.01)


def test_taut_limit_is_the_kalman_update():
    m, v, ez, vz = censored_moments(5.0, 0.04, 5.1, 0.01)
    assert m == pytest.approx((5.0 * 0.01 + 5.1 * 0.04) / 0.05, rel=1e-12)
    assert v == pytest.approx(0.04 * 0.01 / 0.05, rel=1e-9)
    assert (ez, vz) == pytest.approx((5.0, 0.05), rel=1e-9)


def _estimator(update):
    d = load_estimator("ekf")
    d = dataclasses.replace(d, gating={**d.gating, "update": update})
    prob = build_problem(tc.case("paper-100km-two"))
    sensors = TensionSensors(d, prob.scaling, prob.n_tethers, np.random.default_rng(0))
    return Estimator(d, prob, False, sensors, prob.y0[:6]), prob


def test_with_both_tethers_taut_it_equals_filterpys_update():
    # at 100 km both tethers stay taut (tension 31.5 N against a 0.01 N reading noise): the
    # censored update, reading by reading, must be filterpy's joint update to round-off and
    # linearization (the second reading is linearized after the first update)
    a, prob = _estimator("censored")
    b, _ = _estimator("linearized")
    z = (b.hx(b.kf.x, 0.0, prob.y0[6:], prob.act)
         + np.array([0.02, -0.01]) / prob.scaling.force_ref_n)
    x0, P0 = b.kf.x.copy(), b.kf.P.copy()
    a.update(z, 0.0, prob.y0[6:], prob.act)
    b.update(z, 0.0, prob.y0[6:], prob.act)
    step = np.abs(b.kf.x - x0).max()
    assert step > 1e-3  # the update moves the estimate (it starts 0.02 rad off in pitch)
    np.testing.assert_allclose(a.kf.x, b.kf.x, rtol=0, atol=1e-3 * step)
    np.testing.assert_allclose(np.diag(a.kf.P), np.diag(b.kf.P), rtol=1e-3,
                               atol=1e-9 * np.abs(np.diag(P0)).max())


def test_stretch_slope_matches_central_differences_when_slack():
    # the unclipped tension s_j and its slope: continued through zero strain, so a slack
    # tether's reading still has a direction to correct the estimate along
    est, prob = _estimator("censored")
    x = est.kf.x.copy()
    x[0] = 0.0
    l0 = prob.y0[6:] * np.array([1.0, 1.0 + 2e-3])  # tether 2 slack (static strain 8e-4)

    def stretch(x):  # what the censored update linearizes, on the filter's spherical state
        return core.stretch(x, True, 0.0, l0, est.model, prob.act)

    s, H = stretch(x)
    assert s[1] < 0.0 < s[0]
    for k in range(6):
        dx = np.zeros(6)
        h = 1e-7 * max(1.0, abs(x[k]))
        dx[k] = h
        fd = (stretch(x + dx)[0] - stretch(x - dx)[0]) / (2 * h)
        np.testing.assert_allclose(H[:, k], fd, rtol=1e-5, atol=1e-6 * np.abs(H).max())


def test_roll_taken_as_known_is_a_consider_state():
    # with roll taken as known (the in-plane 100 km case), the censored update is the
    # Schmidt-Kalman update: reading by reading, with the gain's roll rows zeroed, in Joseph
    # form, P+ = (I - k h) P (I - k h)^T + k r k^T, k = m * P h / (h P h + r) (both tethers
    # clearly taut: the censored update's Kalman limit). The estimate is rolled by 0.05 rad, so
    # that the tensions' slope in roll (second order about zero roll) is not zero
    est, prob = _estimator("censored")
    assert list(est.estimated_states) == [True, False, True, True, False, True]
    x = est.kf.x.copy()
    x[1], x[4] = 0.05, 0.02
    P0 = np.diag([4e-4, 1e-8, 1e-9, 2.5e-3, 1e-8, 1e-9])
    P0[0, 1] = P0[1, 0] = 1e-6  # (pitch and roll correlated: a consider state still moves pitch)
    P0[0, 4] = P0[4, 0] = 5e-7  # (and pitch and roll rate: the rate's row of P h is not zero)
    l0 = prob.y0[6:].copy()

    def stretch(x):
        return core.stretch(x, True, 0.0, l0, est.model, prob.act)

    r = np.diag(est.kf.R)[:2].copy()
    z = stretch(x)[0] + np.array([0.02, -0.01]) / prob.scaling.force_ref_n
    xs, Ps = x.copy(), P0.copy()
    filt = core.FilterSettings(r, 1e9, True, np.array([0.0, 0.0, 1.0]), est.estimated_states,
                               0.0, np.zeros(3))
    core.censored_update(xs, Ps, np.zeros(3), z, 0.0, l0, est.model, prob.act, filt, False)
    xr, Pr = x.copy(), P0.copy()  # reference: the Joseph form with the roll rows of k zeroed
    m = est.estimated_states.astype(float)
    for j in range(2):
        s, H = stretch(xr)
        h = H[j]
        k = m * (Pr @ h) / (h @ Pr @ h + r[j])
        xr = xr + k * (z[j] - s[j])
        A = np.eye(6) - np.outer(k, h)
        Pr = A @ Pr @ A.T + r[j] * np.outer(k, k)
    H = stretch(x)[1]
    assert np.abs(H[:, 1]).max() > 1e-4 * np.abs(H[:, 0]).max()  # (roll's slope, against pitch's)
    assert np.abs(P0 @ H[0])[[1, 4]].min() > 1e-3 * np.abs(P0 @ H[0]).max()  # (roll's gain rows)
    assert xs[1] == x[1] and xs[4] == x[4]  # roll and its rate: not moved
    np.testing.assert_array_equal(Ps[np.ix_([1, 4], [1, 4])], P0[np.ix_([1, 4], [1, 4])])
    assert abs(xs[0] - x[0]) > 1e-4  # (pitch is corrected)
    np.testing.assert_allclose(xs, xr, rtol=0, atol=1e-6 * abs(xs[0] - x[0]))
    np.testing.assert_allclose(Ps, Pr, rtol=1e-6, atol=1e-9 * np.abs(P0).max())


def _joseph_consider(x, P, H, R, y, mask):
    """The joint Schmidt-Kalman update as the reference: the Kalman gain with the consider rows
    zeroed, in Joseph form (valid for any gain), P+ = (I - K H) P (I - K H)^T + K R K^T."""
    K = (P @ H.T @ np.linalg.inv(H @ P @ H.T + R)) * mask[:, None]
    A = np.eye(P.shape[0]) - K @ H
    return x + K @ y, A @ P @ A.T + K @ R @ K.T


def _rolled(e):
    e.kf.x[1], e.kf.x[4] = 0.05, 0.02  # (a rolled estimate: the tensions' slope in roll is not 0)
    e.kf.P[0, 1] = e.kf.P[1, 0] = 1e-6
    e.kf.P[0, 4] = e.kf.P[4, 0] = 5e-7
    return e


def test_filterpys_update_keeps_the_consider_states_too():
    # the linearized update (filterpy's joint one) with the consider states' mean and own block
    # put back is the joint Schmidt-Kalman update (against the Joseph form with roll's gain rows
    # zeroed), and its gain's roll rows are zero
    a, prob = _estimator("linearized")
    _rolled(a)
    x0, P0 = a.kf.x.copy(), a.kf.P.copy()
    l0 = prob.y0[6:]
    H, h = a.H(x0, 0.0, l0, prob.act), a.hx(x0, 0.0, l0, prob.act)
    z = h + np.array([0.02, -0.01]) / prob.scaling.force_ref_n
    a.update(z, 0.0, l0, prob.act)
    xr, Pr = _joseph_consider(x0, P0, H, a.kf.R, z - h, a.estimated_states.astype(float))
    assert abs(a.kf.x[0] - x0[0]) > 1e-6  # (pitch is corrected)
    assert a.kf.x[1] == x0[1] and a.kf.x[4] == x0[4]
    np.testing.assert_allclose(a.kf.x, xr, rtol=0, atol=1e-9 * abs(a.kf.x[0] - x0[0]))
    np.testing.assert_allclose(a.kf.P, Pr, rtol=1e-9, atol=1e-12 * np.abs(P0).max())
    assert np.all(a.kf.K[[1, 4]] == 0.0)


def test_the_iterated_update_relinearizes_about_the_roll_it_keeps():
    # the iterated EKF's iterates keep roll at the prior's (a consider state), so it relinearizes
    # about the roll it keeps; with one iteration it is the plain linearized update
    a, prob = _estimator("iterated")
    _rolled(a)
    l0 = prob.y0[6:]
    seen = []
    real_H = a.readings.H

    def spy(x, *args):
        seen.append(x.copy())
        return real_H(x, *args)

    a.readings.H = spy
    z = a.hx(a.kf.x, 0.0, l0, prob.act) + np.array([0.05, -0.03]) / prob.scaling.force_ref_n
    x0 = a.kf.x.copy()
    a.update(z, 0.0, l0, prob.act)
    assert len(seen) >= 2  # (it iterated)
    assert all(xi[1] == x0[1] and xi[4] == x0[4] for xi in seen)
    assert a.kf.x[1] == x0[1] and a.kf.x[4] == x0[4]
    one, _ = _estimator("iterated")
    one.rule.iterations = 1
    lin, _ = _estimator("linearized")
    for e in (_rolled(one), _rolled(lin)):
        e.update(z, 0.0, l0, prob.act)
    np.testing.assert_array_equal(one.kf.x, lin.kf.x)


def test_the_cartesian_consider_states_are_the_out_of_plane_axis():
    # on the Cartesian state the consider states where roll is taken as known are the
    # out-of-plane position and velocity (x, x'): about zero roll and roll rate they are what
    # roll and its rate move at first order (at a nonzero roll rate a roll change also turns the
    # in-plane velocity, by the rate times the change, which that choice leaves estimated)
    from tethercontrol.estimation.prior import estimated_mask

    est, prob = _estimator("censored")
    assert list(estimated_mask(False, False)) == [False, True, True, False, True, True]
    assert list(estimated_mask(False, True)) == [True] * 6
    q = est.kf.x.copy()
    q[[1, 4]] = 0.0
    d = np.zeros(6)
    d[1], d[4] = 1e-6, 1e-6  # roll and roll rate, a little
    moved = est.cartesian(q + d) - est.cartesian(q)
    assert np.all(np.abs(moved[[1, 2, 4, 5]]) < 1e-3 * np.abs(moved[[0, 3]]).min())


@pytest.mark.parametrize("update", ["censored", "linearized"])
def test_a_tether_predicted_deep_slack_leaves_the_kalman_update_of_the_other(update):
    # An independent reference for the update of both readings when one tether is predicted
    # slack: if tether 2 is slack by far more than the prior's spread of its tension and reads
    # zero (plus noise), its reading carries no information, so the update must be the textbook
    # Kalman update on tether 1's reading alone, written here with numpy (Joseph form), on the
    # linearization of the unclipped tension (tested against central differences above)
    est, prob = _estimator(update)
    est.kf.P = np.diag([1e-7, 1e-7, 1e-9, 1e-6, 1e-6, 1e-8]) ** 2  # a tight prior
    x = est.kf.x.copy()
    l0 = prob.y0[6:] * np.array([1.0, 1.05])  # tether 2 five per cent too long: deep slack
    s, H = core.stretch(x, True, 0.0, l0, est.model, prob.act)
    sd = np.sqrt(np.einsum("ij,jk,ik->i", H, est.kf.P, H))
    assert s[0] > 10 * sd[0] and s[1] < -100 * sd[1]  # taut, and deep slack
    r = est.kf.R[0, 0]
    z = np.array([s[0] + 3.0 * sd[0], 0.5 * np.sqrt(r)])  # tether 1 reads high; tether 2 ~ 0
    # the reference: tether 1's reading alone
    h = H[:1]
    P = est.kf.P
    K = P @ h.T / (h @ P @ h.T + r)
    x_ref = x + (K * (z[0] - s[0])).ravel()
    IKH = np.eye(6) - K @ h
    P_ref = IKH @ P @ IKH.T + r * K @ K.T
    est.update(z, 0.0, l0, prob.act)
    step = np.abs(x_ref - x).max()
    assert step > 0
    np.testing.assert_allclose(est.kf.x, x_ref, rtol=0, atol=1e-6 * step)
    np.testing.assert_allclose(est.kf.P, P_ref, rtol=1e-6, atol=1e-9 * np.abs(P).max())


def test_the_fading_waits_while_a_sensor_gives_no_reading():
    # readings 20 sigma off a prior a hundredth of the initial one's standard deviations: the
    # update inflates it (the ekf's fading), unless ``wait`` (a sensor gave no reading: the
    # fading then neither inflates nor moves its average; docs, "Estimation: Fading")
    from tethercontrol.model.records import CUT_MODE

    est, prob = _estimator("censored")
    l0 = prob.y0[6:].copy()
    x = est.kf.x.copy()
    P0 = est.kf.P * 1e-4
    s, _ = core.stretch(x, True, 0.0, l0, est.model, prob.act)
    z = s + 20 * np.sqrt(np.diag(est.kf.R)[:2])
    runs = {}
    for wait in (False, True):
        xs, Ps, memory = x.copy(), P0.copy(), est.fade_memory.copy()
        lam = core.censored_update(xs, Ps, memory, z, 0.0, l0, est.model, prob.act,
                                   est.filter_settings(), wait)[2]
        runs[wait] = (lam, memory)
    assert runs[False][0] == 2.0 and runs[True][0] == 1.0
    np.testing.assert_array_equal(runs[True][1], est.fade_memory)
    # what makes the loops wait: a tether not cut whose reading is missing (a cut one's is not)
    act = prob.act.copy()
    assert not core.sensor_missing(np.array([1.0, 2.0]), act)
    assert core.sensor_missing(np.array([1.0, np.nan]), act)
    act[1, 3] = CUT_MODE
    assert not core.sensor_missing(np.array([1.0, np.nan]), act)
