"""The compiled UKF-fed loop (tethercontrol.loop.ukf_kernel, tethercontrol.estimation.sigma)
against the Python loop around filterpy's UnscentedKalmanFilter, and its pieces against
filterpy's and scipy's own."""

import numpy as np
import pytest
import scipy.linalg
from filterpy.kalman import MerweScaledSigmaPoints, unscented_transform
from test_ekfloop import _assert_same, _pair

import tethercontrol as tc
from tethercontrol.design.files import load_estimator
from tethercontrol.estimation import sigma

UKF = load_estimator("ukf")


def _spd(n, rng):
    A = rng.standard_normal((n, n))
    return A @ A.T + n * np.eye(n) * 1e-3


def test_cholesky_is_scipys_upper_factor():
    rng = np.random.default_rng(4)
    for n in (1, 2, 6, 9):
        A = _spd(n, rng)
        U = np.empty((n, n))
        assert sigma.cholesky_upper(A, U)
        np.testing.assert_allclose(U, scipy.linalg.cholesky(A), rtol=1e-12, atol=1e-14)
    assert not sigma.cholesky_upper(-np.eye(3), np.empty((3, 3)))
    assert not sigma.cholesky_upper(np.array([[1.0, 2.0], [2.0, 1.0]]), np.empty((2, 2)))


@pytest.mark.parametrize("alpha, beta, kappa", [(0.5, 2.0, 0.0), (1.0, 2.0, 1.0), (0.1, 0.0, 3.0)])
def test_sigma_points_and_moments_are_filterpys(alpha, beta, kappa):
    rng = np.random.default_rng(7)
    n = 6
    pts_fn = MerweScaledSigmaPoints(n, alpha=alpha, beta=beta, kappa=kappa)
    x, P, Q = rng.standard_normal(n), _spd(n, rng), _spd(n, rng) * 1e-3
    lam = alpha**2 * (n + kappa) - n
    ours = np.empty((2 * n + 1, n))
    assert sigma.sigma_points(x, P, lam, ours)
    np.testing.assert_allclose(ours, pts_fn.sigma_points(x, P), rtol=1e-12, atol=1e-13)
    moved = np.sin(ours) + ours**2  # any nonlinear map of the points
    xm, Pm = np.empty(n), np.empty((n, n))
    sigma.unscented_moments(moved, pts_fn.Wm, pts_fn.Wc, Q, xm, Pm)
    x_ref, P_ref = unscented_transform(moved, pts_fn.Wm, pts_fn.Wc, Q)
    np.testing.assert_allclose(xm, x_ref, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(Pm, 0.5 * (P_ref + P_ref.T), rtol=1e-11, atol=1e-13)
    assert np.array_equal(Pm, Pm.T)
    assert not sigma.sigma_points(x, -P, lam, ours)


# The same arithmetic in another order: 13 points' sums and a Cholesky factor in loops against
# numpy's and LAPACK's, fed back through the law. Measured at 100 km: the NEES of a pitch error
# near zero (0.02, against 12 at the start) agrees to 1.6e-7 absolute, 1.3e-8 of the largest
# value; with roll estimated (four tethers) the NEES to 2.8e-5 relative, the pitch NEES near
# zero to 3.7e-6 absolute (3e-7 of its largest) and a pitch error of 8e-7 rad to 6e-10 rad.
# There the estimates' difference, a few 1e-8 of roll's rate, reaches the reels' rates through
# the law's gains and the true pitch through them. How far a round-off difference grows depends
# on the run: over seeds 1 to 6 the delivered rates agree to 1e-7 .. 1.3e-5 of themselves and the
# pitch to 3e-14 .. 1.1e-10 rad, seed 3 (this test's) the largest of both (with DOP853 on the
# ramps' short pieces: 7e-8 .. 3.9e-6 and 6e-14 .. 2.2e-11 rad, seed 3 again the largest). So
# the reels' rates get UKF_ROLL_RTOL (the commands, up to 20 m/s before the 1 m/s limit, pass
# on the absolute part) and the pitch UKF_ROLL_PITCH (rad). A logic difference (a reading, a
# point or a piece out of place) shows at O(1).
UKF_RTOL, UKF_SCALE = 5e-6, 1e-6
UKF_ROLL_RTOL, UKF_ROLL_PITCH = 3e-5, 3e-10


def test_compiled_ukf_loop_is_the_python_loop_at_100km():
    py, co = _pair("paper-100km-two", 0.05, estimator=UKF, seed=3)
    _assert_same(py, co, rtol=UKF_RTOL, scale=UKF_SCALE)


def test_compiled_ukf_loop_is_the_python_loop_through_slack_and_taut_at_1km():
    # At 1 km the filter starts 0.02 rad off with tethers slack: the first censored updates
    # amplify round-off (as the EKF's do, more so on 13 points), to 9e-4 relative in the NIS and
    # 1.1e-3 in the NEES by the 12th sample, shrinking as the filter converges (5e-5 of the
    # largest value in the second half); the pitch estimate and the truth agree to a few 1e-9
    # rad throughout (measured).
    py, co = _pair("paper-1km-two", 0.1, estimator=UKF, seed=3)
    assert len(py.events) == len(co.events) > 0
    for key in ("nis", "nees", "nees_pitch", "alpha_std"):
        np.testing.assert_allclose(co.estimator_trace[key], py.estimator_trace[key], rtol=3e-3,
                                   atol=1e-6 * np.max(py.estimator_trace[key]), err_msg=key)
    np.testing.assert_allclose(co.extra["alpha_est_rad"], py.extra["alpha_est_rad"], rtol=0,
                               atol=2e-8)
    np.testing.assert_allclose(co.alpha_rad, py.alpha_rad, rtol=0, atol=2e-8)
    assert co.estimator["diverged"] == py.estimator["diverged"]
    assert co.controller["samples"] == py.controller["samples"]


def test_compiled_ukf_loop_is_the_python_loop_with_roll_estimated():
    # four tethers, attachments out of the orbital plane: roll is a state the filter estimates
    runs = [tc.simulate(tc.case("four-tether-100km"), 0.05, controller="lqr-reel-rate",
                        estimator=UKF, seed=3, points_per_orbit=400, loop=loop)
            for loop in ("python", "compiled")]
    py, co = runs
    assert [r.controller["loop"] for r in runs] == ["python", "compiled"]
    _assert_same(py, co, rtol=UKF_RTOL, scale=UKF_SCALE, rate_rtol=UKF_ROLL_RTOL,
                 alpha_atol=UKF_ROLL_PITCH)
    np.testing.assert_allclose(co.extra["gamma_est_rad"], py.extra["gamma_est_rad"],
                               rtol=UKF_RTOL, atol=1e-9 * np.max(np.abs(py.extra["gamma_est_rad"])))
