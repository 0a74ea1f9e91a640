"""The unscented estimator (``controllers/ukf.toml``) and roll estimation where roll is
observable.

Consistency is judged as for the EKF: Bar-Shalom, Li and Kirubarajan (2001), Sec. 5.4, the
average NEES of N runs times N is chi-square with N n degrees of freedom.
"""

import math
import tomllib

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.design.files import estimator_from_dict, load_estimator
from tethercontrol.errors import ConfigurationError
from tethercontrol.estimation.prior import KNOWN_ROLL_SIGMA, prior_sigmas, roll_estimated
from tethercontrol.problem.build import build_problem


def _data(name):
    with open(f"controllers/{name}.toml", "rb") as fh:
        return tomllib.load(fh)


def test_roll_is_estimated_where_an_attachment_is_out_of_the_plane():
    ukf = load_estimator("ukf")
    assert ukf.initial["roll"] == "auto"
    flat, four = build_problem(tc.case("paper-1km-two")), build_problem(tc.case("four-tether-1km"))
    assert not roll_estimated(ukf, flat) and roll_estimated(ukf, four)
    # taken as known: the prior is KNOWN_ROLL_SIGMA whatever the file says
    assert prior_sigmas(ukf, flat)[[1, 4]] == pytest.approx([KNOWN_ROLL_SIGMA] * 2)
    assert prior_sigmas(ukf, four)[[1, 4]] == pytest.approx([0.02, 0.05])
    # the EKF ships with roll known (free, it is overconfident: docs, "Estimation")
    ekf = load_estimator("ekf")
    assert ekf.initial["roll"] == "known" and not roll_estimated(ekf, four)
    data = _data("ekf")
    data["initial"]["roll"] = "estimated"
    assert roll_estimated(estimator_from_dict(data, "x"), flat)
    # a file without the key does what it did before the key existed: its own roll prior
    del data["initial"]["roll"]
    old = estimator_from_dict(data, "x")
    assert old.initial["roll"] == "estimated"
    assert prior_sigmas(old, flat)[[1, 4]] == pytest.approx([0.02, 0.05])
    data["initial"]["roll"] = "sometimes"
    with pytest.raises(ConfigurationError, match="initial.roll must be one of auto, known"):
        estimator_from_dict(data, "x")


@pytest.mark.parametrize("edit,message", [
    (lambda d: d.pop("sigma_points"), "needs a \\[sigma_points\\] table"),
    (lambda d: d["sigma_points"].update(alpha=1.5), "alpha must be in \\(0, 1\\]"),
    (lambda d: d["sigma_points"].update(spread=1.0), "unknown key sigma_points.spread"),
    (lambda d: d["sigma_points"].pop("beta"), "needs sigma_points.beta"),
    (lambda d: d["sigma_points"].update(kappa=-6.0), r"kappa must be in \(-6, inf\)"),
    (lambda d: d.update(state="cartesian"), "spherical"),
    (lambda d: d.update(state="polar"), "state must be one of"),
    (lambda d: d["gating"].update(gate_probability=0.99), "is for the ekf only"),
])
def test_bad_ukf_files_are_refused(edit, message):
    data = _data("ukf")
    edit(data)
    with pytest.raises(ConfigurationError, match=message):
        estimator_from_dict(data, "bad")


def test_an_ekf_file_may_not_carry_sigma_points():
    data = _data("ekf")
    data["sigma_points"] = {"alpha": 0.5, "beta": 2.0, "kappa": 0.0}
    with pytest.raises(ConfigurationError, match="is for estimator = \"ukf\" only"):
        estimator_from_dict(data, "bad")


def test_ukf_estimates_roll_on_four_tethers_at_100km():
    # with roll estimated from its loose prior (0.02 rad, 0.05) and the estimate started 0.02 rad
    # and 0.05 off in pitch and roll, one run: the NIS near the readings' dimension (4), roll
    # errors of about its 1-sigma. (Consistency is a Monte Carlo's question, and there this UKF
    # is overconfident: the docs' "Which estimator"; no NEES bound is claimed here.)
    r = tc.simulate(tc.case("four-tether-100km"), orbits=0.3, controller="lqr-reel-rate",
                    estimator="ukf", seed=3)
    e = r.estimator
    assert e["name"] == "ukf" and not e["diverged"]
    assert 2.5 < e["mean_nis"] < 6.0 and e["nis_dimension"] == 4
    assert e["rms_alpha_error_rad"] < 1e-3
    # roll is estimated, and logged with its 1-sigma: in the second half, errors of about 1 sigma
    g_err = r.extra["gamma_est_rad"] - r.gamma_rad
    half = slice(g_err.size // 2, None)
    assert np.sqrt(np.mean(g_err[half] ** 2)) < 3 * np.median(r.extra["gamma_std_rad"][half])
    # where roll is taken as known it has no columns
    flat = tc.simulate(tc.case("paper-100km-two"), orbits=0.02, controller="lqr-reel-rate",
                       estimator="ukf", seed=3)
    assert "gamma_est_rad" not in flat.extra


def test_the_ukf_propagates_its_sigma_points_the_mean_first():
    from tethercontrol.estimation.ukf import UnscentedEstimator
    from tethercontrol.loop.sensors import TensionSensors

    prob = build_problem(tc.case("paper-100km-two"))
    d = load_estimator("ukf")
    est = UnscentedEstimator(d, prob, False, TensionSensors(d, prob.scaling, 2,
                                                            np.random.default_rng(0)), prob.y0[:6])
    pts, with_var = est.points(prob.y0[6:])
    assert len(pts) == 13 and not with_var
    np.testing.assert_allclose(pts[0][:6], est.cartesian(est.kf.x), rtol=0, atol=1e-15)
    # propagated by nothing (the same points back, T -> 0), predict keeps x and P
    x, P = est.kf.x.copy(), est.kf.P.copy()
    est.predict_from(pts, pts, 1e-12)
    np.testing.assert_allclose(est.kf.x, x, atol=1e-12)
    np.testing.assert_allclose(est.kf.P, P, atol=1e-12 * math.sqrt(np.max(np.diag(P))))


def _ukf(update, **state):
    """An unscented estimator on paper-1km-two with ``gating.update = update``, its mean at the
    rest state moved by ``state`` (index: offset)."""
    from tethercontrol.estimation.ukf import UnscentedEstimator
    from tethercontrol.loop.sensors import TensionSensors

    data = _data("ukf")
    data["gating"]["update"] = update
    design = estimator_from_dict(data, "test")
    prob = build_problem(tc.case("paper-1km-two"))
    est = UnscentedEstimator(design, prob, False, TensionSensors(design, prob.scaling, 2,
                             np.random.default_rng(0)), prob.y0[:6], estimate0=None)
    for k, dx in state.items():
        est.kf.x[int(k[1:])] += dx
    return est, prob


def test_censored_ukf_reads_zero_from_slack_tethers_as_no_information():
    # the mean at rest in pitch but 5 cm short of the distance at which the tethers are taut
    # (the static stretch at 1 km is 8 mm), with a 1-sigma of 1 mm and 1e-4 rad: every sigma
    # point holds both tethers slack, and readings of noise around zero leave the estimate
    # exactly where it was
    est, prob = _ukf("censored", x2=-0.05 / prob_length())
    est.kf.x[[0, 3]] = 0.0
    est.kf.P = np.diag(np.array([1e-4, 1e-4, 1e-6, 1e-3, 1e-3, 1e-5]) ** 2)
    x0, P0 = est.kf.x.copy(), est.kf.P.copy()
    s = np.array([est.unclipped(p, 0.0, prob.y0[6:], prob.act)[0]
                  for p in est.kf.points_fn.sigma_points(x0, P0)])
    assert np.all(s < -10 * 0.01 / prob.scaling.force_ref_n)  # all slack, by far
    f = prob.scaling.force_ref_n  # readings go to the filter nondimensional
    nis, used = est.update(np.array([-0.03, 0.02]) / f, 0.0, prob.y0[6:], prob.act)
    np.testing.assert_allclose(est.kf.x, x0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(est.kf.P, P0, rtol=1e-9, atol=1e-12 * P0.max())
    assert nis == pytest.approx((0.03**2 + 0.02**2) / 0.01**2, rel=1e-6)  # the readings vs noise


def test_censored_ukf_is_filterpys_update_where_the_tethers_are_clearly_taut():
    # at rest both tethers carry 0.31 N, 30 sigma of the readings: the censored posterior of each
    # tension is Gaussian and the update is the Kalman update on the sigma points' regression,
    # which filterpy's (both readings at once, through hx) gives too, up to the points being
    # drawn afresh between the two readings
    a, prob = _ukf("censored")
    b, _ = _ukf("unscented")
    # a prior narrow enough for the tensions to be linear across the sigma points
    for est in (a, b):
        est.kf.x[[0, 3]] = 0.0
        est.kf.P = np.diag(np.array([1e-5, 1e-5, 1e-7, 1e-4, 1e-4, 1e-6]) ** 2)
    z = np.array([0.32, 0.30]) / prob.scaling.force_ref_n  # N, nondimensional
    a.update(z, 0.0, prob.y0[6:], prob.act)
    b.update(z, 0.0, prob.y0[6:], prob.act)
    sd = np.sqrt(np.diag(b.kf.P))
    assert np.max(np.abs(a.kf.x - b.kf.x) / sd) < 1e-2
    np.testing.assert_allclose(np.diag(a.kf.P), np.diag(b.kf.P), rtol=2e-2)
    data = _data("ukf")
    data["gating"]["update"] = "linearized"
    with pytest.raises(ConfigurationError, match="gating.update must be one of unscented, censored"):
        estimator_from_dict(data, "bad")


@pytest.mark.parametrize("update", ["censored", "unscented"])
def test_ukf_leaves_roll_taken_as_known_alone(update):
    # paper-1km-two has its attachments in the plane: the shipped ukf (roll = "auto") takes roll
    # as known, a consider state. About a rolled mean correlated with pitch the readings move
    # pitch, and neither update (the censored one reading by reading, filterpy's jointly) moves
    # roll's mean or its own covariance block
    est, prob = _ukf(update)
    assert list(est.estimated_states) == [True, False, True, True, False, True]
    est.kf.x[[0, 3]] = 0.0
    est.kf.x[1], est.kf.x[4] = 0.05, 0.02
    est.kf.P = np.diag(np.array([1e-5, 1e-4, 1e-7, 1e-4, 1e-4, 1e-6]) ** 2)
    est.kf.P[0, 1] = est.kf.P[1, 0] = 0.5 * 1e-5 * 1e-4
    x0, P0 = est.kf.x.copy(), est.kf.P.copy()
    z = np.array([0.34, 0.29]) / prob.scaling.force_ref_n
    est.update(z, 0.0, prob.y0[6:], prob.act)
    assert abs(est.kf.x[0] - x0[0]) > 1e-7  # (pitch is corrected)
    assert est.kf.x[1] == x0[1] and est.kf.x[4] == x0[4]
    np.testing.assert_array_equal(est.kf.P[np.ix_([1, 4], [1, 4])], P0[np.ix_([1, 4], [1, 4])])
    assert not np.array_equal(est.kf.P[0, 1], P0[0, 1])  # (the cross term is updated)


def prob_length():
    return build_problem(tc.case("paper-1km-two")).scaling.length_ref_m


def test_censored_ukf_in_a_short_seeded_monte_carlo_at_1km():
    # The 1 km estimation Monte Carlo (50 runs of 2 orbits), short: 4 runs of half an orbit, seed
    # 0 (the default; not chosen), the truth drawn from the shipped prior (0.02 rad, 0.05) and
    # lqr-reel-rate acting on the estimate. The NIS is consistent (Bar-Shalom et al. 2001,
    # Sec. 5.4: its average inside the chi-square bounds of 4 x 2 degrees of freedom at >= 90 % of
    # times), no run diverges, and the RMS pitch error over the second quarter orbit is within
    # the required 2e-4 rad (1 % of the prior's 0.02 rad; it is a few 1e-6 rad). The NEES is not
    # tested: it is above its bounds in the first quarter orbit (docs, "Estimation").
    from tethercontrol.runs.montecarlo import run_montecarlo

    s, _ = run_montecarlo("paper-1km-two", "lqr-reel-rate", "ukf", runs=4, orbits=0.5, seed=0,
                          workers=1)
    assert s["nis"]["consistent"], s["nis"]
    assert s["diverged_runs"] == 0 and not s["failed_runs"]
    theta = np.array(s["time_theta"])
    late = theta > np.pi / 2
    assert np.sqrt(np.mean(np.array(s["rms_alpha_error_by_time"])[late] ** 2)) < 2e-4


def test_a_covariance_gone_non_finite_is_a_divergence_not_a_value_error():
    # scipy's Cholesky raises ValueError (not LinAlgError) on NaN: the filter has diverged, and
    # says so, in each step that draws sigma points; a finite covariance that is not positive
    # definite was already a divergence
    from tethercontrol.errors import EstimateDiverged

    est, prob = _ukf("censored")
    for bad in (np.nan, -1.0):
        est.kf.P = np.eye(6) * bad
        with pytest.raises(EstimateDiverged, match="no longer positive definite"):
            est.points(prob.y0[6:])
        with pytest.raises(EstimateDiverged, match="no longer positive definite"):
            est.update(np.zeros(2), 0.0, prob.y0[6:], prob.act)
