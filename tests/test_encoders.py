"""The compiled update of the EKF on tension servos (tethercontrol.estimation.encoders) against
filterpy's ExtendedKalmanFilter.update as the Python estimator runs it (LinearizedUpdate on the
numpy readings model of tethercontrol.estimation.readings)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.design.files import load_estimator
from tethercontrol.estimation import encoders
from tethercontrol.estimation.ekf import Estimator
from tethercontrol.loop.actuators import TensionServo
from tethercontrol.loop.sensors import TensionSensors
from tethercontrol.problem.build import build_problem


def _servo_estimator(case="paper-100km-two", roll="known", design="ekf"):
    """A shipped EKF on tension servos, its estimate 0.02 rad off in pitch and rolled, with
    a covariance that couples pitch to roll (with roll known: a consider state)."""
    d = load_estimator(design)
    d = dataclasses.replace(d, initial={**d.initial, "roll": roll})
    prob = build_problem(tc.case(case))
    sensors = TensionSensors(d, prob.scaling, prob.n_tethers, np.random.default_rng(0))
    est = Estimator(d, prob, True, sensors, prob.y0[:6])
    act = prob.act.copy()
    lam0 = np.linspace(0.8, 1.2, prob.n_tethers) * 1.0
    servo = TensionServo(prob.n_tethers, 10.0, 0.05)
    servo.setup(act, lam0)
    servo.plan(0.0, 0.01, lam0 * 1.1, act)  # (the lag on its way: delivered != target)
    est.kf.x[1], est.kf.x[4] = 0.01, 0.002
    P = est.kf.P.copy()
    P[0, 1] = P[1, 0] = 0.3 * np.sqrt(P[0, 0] * P[1, 1])
    P[0, 4] = P[4, 0] = 0.2 * np.sqrt(P[0, 0] * P[4, 4])
    est.kf.P = P
    return est, prob, act


def _readings(est, prob, act, theta, off):
    """Readings about the truth (the prior's estimate is 0.02 rad off it), plus ``off`` (SI
    offsets: N for tensions, m for encoders)."""
    y = prob.y0.copy()
    z = est.hx(est.to_spherical(y[:6]), theta, y[6:6 + prob.n_tethers], act)
    n = prob.n_tethers
    scale = np.r_[np.full(n, prob.scaling.force_ref_n), np.full(n, prob.scaling.length_ref_m)]
    return z + np.asarray(off) / scale


@pytest.mark.parametrize("case", ["paper-100km-two", "four-tether-100km"])
def test_readings_model_is_the_numpy_one(case):
    est, prob, act = _servo_estimator(case)
    l0 = prob.y0[6:6 + prob.n_tethers]
    hx, H = encoders.servo_model(est.kf.x, 0.004, l0, est.model, act)
    np.testing.assert_allclose(hx, est.hx(est.kf.x, 0.004, l0, act), rtol=1e-14)
    Hr = est.H(est.kf.x, 0.004, l0, act)
    assert np.all(Hr[:prob.n_tethers] == 0.0)  # a servo's tension says nothing of the state
    np.testing.assert_allclose(H, Hr, rtol=1e-13, atol=1e-15 * np.abs(Hr).max())


@pytest.mark.parametrize("off, rejected", [
    ([0.002, -0.001, 0.3, -0.2], 0),     # all within the gate
    ([0.002, -0.001, 0.3, 40.0], 1),     # the second encoder 40 m off: gated out
    ([5.0, -5.0, 40.0, -40.0], 4),       # nothing passes: no update
])
def test_update_is_filterpys_with_the_gate(off, rejected):
    est, prob, act = _servo_estimator()
    theta = 0.004
    z = _readings(est, prob, act, theta, off)
    l0 = prob.y0[6:8].copy()
    x, P = est.kf.x.astype(float).copy(), est.kf.P.astype(float).copy()
    nis, n_rej, _ = encoders.linearized_update(x, P, est.fade_memory.copy(), z, theta, l0, est.model, act,
                                            est.filter_settings(), False)
    x0 = est.kf.x.copy()
    nis_ref, used = est.update(z, theta, l0, act)  # filterpy's update, the gate, the consider states
    assert n_rej == rejected == est.gated
    assert used == (rejected < 4)
    assert nis == pytest.approx(nis_ref, rel=1e-12)
    if rejected < 4:
        assert np.abs(est.kf.x[[0, 2]] - x0[[0, 2]]).max() > 1e-4  # the update moves the estimate
    np.testing.assert_allclose(x, est.kf.x, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(P, est.kf.P, rtol=1e-10, atol=1e-12 * np.abs(est.kf.P).max())
    assert x[1] == x0[1] and x[4] == x0[4]  # roll, taken as known, is not moved


def test_four_tethers_with_roll_estimated():
    # out-of-plane attachments: roll is estimated, no consider state
    est, prob, act = _servo_estimator("four-tether-100km", roll="estimated")
    assert est.estimated_states.all()
    z = _readings(est, prob, act, 0.0, [0.001, 0.0, -0.001, 0.002, 0.2, -0.3, 0.1, 0.4])
    l0 = prob.y0[6:10].copy()
    x, P = est.kf.x.astype(float).copy(), est.kf.P.astype(float).copy()
    nis, n_rej, _ = encoders.linearized_update(x, P, est.fade_memory.copy(), z, 0.0, l0, est.model, act,
                                            est.filter_settings(), False)
    nis_ref, _ = est.update(z, 0.0, l0, act)
    # four encoders on three position coordinates: S's condition number is 2.3e9, so two
    # orders of elimination may differ by cond(S) * eps = 5e-7 relative (1.5e-11 measured)
    # (and the estimate 2.5e-12, measured)
    assert n_rej == 0 and nis == pytest.approx(nis_ref, rel=1e-9)
    np.testing.assert_allclose(x, est.kf.x, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(P, est.kf.P, rtol=1e-9, atol=1e-12 * np.abs(est.kf.P).max())


def test_fading_on_the_encoders_is_filterpys_update_on_the_inflated_prior():
    # the ekf's fading on tension servos: encoder readings 3 m off, one way and then the
    # other from sample to sample, outgrow the predicted variance; the compiled update inflates
    # the prior as the Python rule does (tethercontrol.estimation.core.fade on h(x) and the
    # diagonal of S) and updates on it. The prior is a hundredth of the initial one's standard
    # deviations (a filter that had converged), so that the inflation has room under its
    # ceiling, the initial prior (fresh from that prior, the gated readings would leave it
    # there and nothing could be inflated)
    est, prob, act = _servo_estimator(design="ekf")
    assert est.fading[2] > 1.0
    est.kf.P = est.kf.P * 1e-4
    l0 = prob.y0[6:8].copy()
    x, P = est.kf.x.astype(float).copy(), est.kf.P.astype(float).copy()
    memory = est.fade_memory.copy()
    inflations = []
    for k in range(6):
        theta = 0.002 * k
        sign = (-1.0) ** k
        z = _readings(est, prob, act, theta, [0.0, 0.0, 3.0 * sign, -3.0 * sign])
        nis, _, lam = encoders.linearized_update(x, P, memory, z, theta, l0, est.model, act,
                                                 est.filter_settings(), False)
        nis_ref, _ = est.update(z, theta, l0, act)
        assert lam == pytest.approx(est.inflation, rel=1e-12)
        assert nis == pytest.approx(nis_ref, rel=1e-10)
        np.testing.assert_allclose(memory, est.fade_memory, rtol=1e-12)
        np.testing.assert_allclose(x, est.kf.x, rtol=1e-10, atol=1e-15)
        np.testing.assert_allclose(P, est.kf.P, rtol=1e-9, atol=1e-12 * np.abs(est.kf.P).max())
        inflations.append(lam)
    assert max(inflations) > 1.0  # (the offsets outgrow the prior: it inflates)
