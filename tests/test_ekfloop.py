"""The compiled EKF-fed loop (tethercontrol.ekfloop, .ekfcore, .estimatorloop) against the Python
loop around filterpy's EKF object, and its pieces against the libraries they stand in for."""

import dataclasses
import math

import numpy as np
import pytest
from filterpy.common import Q_continuous_white_noise
from scipy.special import log_ndtr as scipy_log_ndtr

import tethercontrol as tc
from tethercontrol import ConfigurationError, ekfcore
from tethercontrol.designfiles import load_estimator

EKF = load_estimator("ekf")


def _pair(case, orbits, estimator=EKF, seed=0):
    runs = [tc.simulate(tc.case(case), orbits, controller="lqr-reel-rate", estimator=estimator,
                        seed=seed, points_per_orbit=400, loop=loop)
            for loop in ("python", "compiled")]
    assert [r.controller["loop"] for r in runs] == ["python", "compiled"]
    return runs


def _assert_same(py, co, rtol=1e-7):
    # the same arithmetic in another order (numba's against numpy's), step for step: agreement to
    # round-off, grown by the loop's feedback over a few hundred samples (a logic difference, a
    # reading or a piece out of place, shows at O(1))
    for key, a in py.estimator_trace.items():
        b = co.estimator_trace[key]
        assert a.shape == b.shape, key
        if key == "used":
            assert np.array_equal(a, b)
        else:
            np.testing.assert_allclose(b, a, rtol=rtol, atol=1e-9 * np.max(np.abs(a)), err_msg=key)
    for key in ("alpha_est_rad", "alpha_dtheta_est", "alpha_std_rad", "tension_meas_1_n",
                "reel_rate_cmd_1_m_s"):
        a, b = py.extra[key], co.extra[key]
        np.testing.assert_allclose(b, a, rtol=rtol, atol=1e-9 * np.max(np.abs(a)), err_msg=key)
    np.testing.assert_allclose(co.alpha_rad, py.alpha_rad, rtol=0, atol=1e-10)
    assert len(co.events) == len(py.events)
    assert co.estimator["gated"] == py.estimator["gated"]
    assert co.estimator["diverged"] == py.estimator["diverged"]
    assert co.controller["samples"] == py.controller["samples"]


def test_compiled_loop_is_the_python_loop_at_100km():
    py, co = _pair("paper-100km-two", 0.1, seed=3)
    assert py.estimator["samples"] == math.ceil(py.time_s[-1])  # 0.1 orbit at 1 Hz
    _assert_same(py, co)


def test_compiled_loop_is_the_python_loop_through_slack_and_taut_at_1km():
    # at 1 km the filter starts 0.02 rad off and the plant goes slack: events on the truth's
    # side, readings of slack tethers through the censored update on the filter's
    py, co = _pair("paper-1km-two", 0.2, seed=1)
    assert len(py.events) > 0
    # the first censored updates from 0.02 rad off, with tethers slack, amplify round-off: the
    # NIS and the pitch error agree to 4e-7 relative (measured), not 1e-9
    _assert_same(py, co, rtol=1e-5)


def test_compiled_loop_with_faster_sensors_and_quantization():
    # two readings per controller sample (the hold spans two filter steps) and 1 mN quantization
    est = dataclasses.replace(EKF, sensors={**EKF.sensors, "rate_hz": 2.0, "quantization_n": 1e-3})
    py, co = _pair("paper-100km-two", 0.03, estimator=est, seed=2)
    assert py.estimator["samples"] == 2 * py.controller["samples"]
    _assert_same(py, co)


def test_log_ndtr_is_scipys_in_both_tails():
    a = np.concatenate([np.linspace(-60, 40, 2001), [-20.0, -19.999, 0.0, 6.0, 8.3]])
    ours = np.array([ekfcore.log_ndtr(v) for v in a])
    # (above a = 8 the value is -Q(a) < 1e-15; the C library's erfc and scipy's cephes differ
    # there by up to 2.3e-13 relative, measured)
    np.testing.assert_allclose(ours, scipy_log_ndtr(a), rtol=5e-13, atol=1e-300)


def test_process_noise_is_filterpys_continuous_white_noise():
    Qc = ekfcore.accel_noise(0.3, 2.5)
    axis = Q_continuous_white_noise(dim=2, dt=0.3, spectral_density=2.5)
    for k in range(3):
        np.testing.assert_allclose(Qc[np.ix_([k, 3 + k], [k, 3 + k])], axis, rtol=1e-15)
    assert np.count_nonzero(Qc) == 12


@pytest.mark.parametrize("kw, reason", [
    ({"estimator": "ukf"}, "ukf estimator runs in Python"),
    ({"estimator": dataclasses.replace(EKF, gating={**EKF.gating, "update": "linearized"})},
     "censored update"),
    ({"estimator": "ekf", "controller": "lqr-tension"}, "tension servos"),
])
def test_other_estimators_run_in_python_and_compiled_is_refused_for_them(kw, reason):
    kw = {"controller": "lqr-reel-rate", **kw}
    r = tc.simulate(tc.case("paper-100km-two"), 0.002, **kw)
    assert r.controller["loop"] == "python"
    with pytest.raises(ConfigurationError, match=reason):
        tc.simulate(tc.case("paper-100km-two"), 0.002, loop="compiled", **kw)
