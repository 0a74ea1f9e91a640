"""The censored (Tobit) tension update of the EKF."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ekfcore
from tethercontrol.designfiles import load_estimator
from tethercontrol.estimators import Estimator, censored_moments
from tethercontrol.problem import build_problem
from tethercontrol.sensors import TensionSensors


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
        return ekfcore.stretch(x, True, 0.0, l0, prob.P, prob.delta, prob.eta, est.tt, prob.act)

    s, H = stretch(x)
    assert s[1] < 0.0 < s[0]
    for k in range(6):
        dx = np.zeros(6)
        h = 1e-7 * max(1.0, abs(x[k]))
        dx[k] = h
        fd = (stretch(x + dx)[0] - stretch(x - dx)[0]) / (2 * h)
        np.testing.assert_allclose(H[:, k], fd, rtol=1e-5, atol=1e-6 * np.abs(H).max())
