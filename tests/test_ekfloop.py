"""The compiled EKF-fed loop (tethercontrol.loop.ekf_kernel, tethercontrol.estimation.core)
against the Python loop around filterpy's EKF object, and its pieces against the libraries they
stand in for."""

import dataclasses
import math

import numpy as np
import pytest
from filterpy.common import Q_continuous_white_noise
from scipy.special import log_ndtr as scipy_log_ndtr

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.design.files import load_estimator
from tethercontrol.estimation import core

EKF = load_estimator("ekf")


def _pair(case, orbits, estimator=EKF, seed=0, controller="lqr-reel-rate"):
    runs = [tc.simulate(tc.case(case), orbits, controller=controller, estimator=estimator,
                        seed=seed, points_per_orbit=400, loop=loop)
            for loop in ("python", "compiled")]
    assert [r.controller["loop"] for r in runs] == ["python", "compiled"]
    return runs


def _assert_same(py, co, rtol=1e-7, scale=1e-9, rate_rtol=None, alpha_atol=1e-10):
    # the same arithmetic in another order (numba's against numpy's), step for step: agreement to
    # round-off, grown by the loop's feedback over a few hundred samples (a logic difference, a
    # reading or a piece out of place, shows at O(1)); ``scale``: the absolute tolerance as a
    # fraction of the signal's largest value; ``rate_rtol``: the reels' commanded and delivered
    # rates' (``rtol`` where not given); ``alpha_atol``: the true pitch's, in rad
    # The NIS and NEES square errors that are differences of nearly equal numbers (the estimate's
    # length is right to a few 1e-9 of itself): there round-off shows at 1e-7 relative (2.6e-7
    # measured at 100 km, where the standard deviations agree to 4e-11), so they get 10 rtol.
    for key, a in py.estimator_trace.items():
        b = co.estimator_trace[key]
        assert a.shape == b.shape, key
        if key == "used":
            assert np.array_equal(a, b)
        else:
            r_key = 10 * rtol if key in ("nis", "nees", "nees_pitch") else rtol
            np.testing.assert_allclose(b, a, rtol=r_key, atol=scale * np.max(np.abs(a)),
                                       err_msg=key)
    assert sorted(co.extra) == sorted(py.extra)
    for key in py.extra:  # (estimates, readings, commands and what the actuators delivered)
        a, b = py.extra[key], co.extra[key]
        r_key = rate_rtol if rate_rtol is not None and key.startswith("reel_rate") else rtol
        np.testing.assert_allclose(b, a, rtol=r_key, atol=scale * np.max(np.abs(a)), err_msg=key)
    np.testing.assert_allclose(co.alpha_rad, py.alpha_rad, rtol=0, atol=alpha_atol)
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
    # NIS and the NEES agree to 5e-6 relative and the pitch error to 5e-8 of its largest value
    # (measured), which is 1e-4 relative where it crosses zero; not 1e-9
    _assert_same(py, co, rtol=1e-5, scale=1e-7)


def test_compiled_loop_with_faster_sensors_and_quantization():
    # two readings per controller sample (the hold spans two filter steps) and 1 mN quantization
    est = dataclasses.replace(EKF, sensors={**EKF.sensors, "rate_hz": 2.0, "quantization_n": 1e-3})
    py, co = _pair("paper-100km-two", 0.03, estimator=est, seed=2)
    assert py.estimator["samples"] == 2 * py.controller["samples"]
    _assert_same(py, co)


@pytest.mark.parametrize("case, orbits, seed", [("paper-100km-two", 0.1, 3),
                                                ("paper-1km-two", 0.2, 1),
                                                ("four-tether-100km", 0.05, 0)])
def test_compiled_loop_on_tension_servos_is_the_python_loop(case, orbits, seed):
    # the tension-servo laws' EKF reads the reel encoders through filterpy's linearized update
    # with the gate (tethercontrol.estimation.encoders, tested against filterpy in
    # test_encoders.py); here the whole loop against the Python one around filterpy's object.
    # The encoders pin the estimate's length and pitch to a few 1e-9 of themselves, so the
    # estimate's error (a difference of nearly equal numbers) and the NEES on it show the two
    # orders of arithmetic at up to 2.4e-6 relative (measured, four-tether-100km); the
    # commands, estimates and readings agree to 1e-9 of their largest values
    py, co = _pair(case, orbits, seed=seed, controller="lqr-tension")
    assert "tension_cmd_1_n" in py.extra and py.estimator["samples"] > 50
    _assert_same(py, co, rtol=1e-5, scale=1e-7)
    for key in py.extra:
        np.testing.assert_allclose(co.extra[key], py.extra[key], rtol=1e-7,
                                   atol=1e-9 * np.max(np.abs(py.extra[key])), err_msg=key)
    np.testing.assert_allclose(co.tension_n, py.tension_n, rtol=1e-9)
    np.testing.assert_allclose(co.unstretched_length_m, py.unstretched_length_m, rtol=1e-12)


def test_compiled_loop_with_the_scheduled_retrieval_law_is_the_python_loop():
    # retrieval-lqr's gain schedule on the estimate (its sample period, 0.25 s, needs the sensors
    # at 4 Hz), along the 100 km retrieval: round-off as at 1 km (the NEES to 3e-7 of its
    # largest value, measured)
    est = dataclasses.replace(EKF, sensors={**EKF.sensors, "rate_hz": 4.0})
    py, co = _pair("paper-retrieval-100km-two", 0.05, estimator=est, seed=2,
                   controller="retrieval-lqr")
    assert py.controller["samples"] > 1000
    _assert_same(py, co, rtol=1e-5, scale=1e-7)


def test_log_ndtr_is_scipys_in_both_tails():
    a = np.concatenate([np.linspace(-60, 40, 2001), [-20.0, -19.999, 0.0, 6.0, 8.3]])
    ours = np.array([core.log_ndtr(v) for v in a])
    # (above a = 8 the value is -Q(a) < 1e-15; the C library's erfc and scipy's cephes differ
    # there by up to 2.3e-13 relative, measured)
    np.testing.assert_allclose(ours, scipy_log_ndtr(a), rtol=5e-13, atol=1e-300)


def test_process_noise_is_filterpys_continuous_white_noise():
    Qc = core.accel_noise(0.3, 2.5)
    axis = Q_continuous_white_noise(dim=2, dt=0.3, spectral_density=2.5)
    for k in range(3):
        np.testing.assert_allclose(Qc[np.ix_([k, 3 + k], [k, 3 + k])], axis, rtol=1e-15)
    assert np.count_nonzero(Qc) == 12


@pytest.mark.parametrize("kw, reason", [
    ({"estimator": dataclasses.replace(load_estimator("ukf"),
                                        gating={**load_estimator("ukf").gating,
                                                "update": "unscented"})},
     "gating.update = \"unscented\" runs in Python"),
    ({"estimator": dataclasses.replace(EKF, gating={**EKF.gating, "update": "linearized"})},
     "censored update"),
    ({"estimator": dataclasses.replace(EKF, gating={**EKF.gating, "update": "iterated"}),
      "controller": "lqr-tension"}, "not the iterated one"),
    ({"estimator": "ukf", "controller": "lqr-tension"}, "gating.update = \"unscented\""),
])
def test_other_estimators_run_in_python_and_compiled_is_refused_for_them(kw, reason):
    kw = {"controller": "lqr-reel-rate", **kw}
    r = tc.simulate(tc.case("paper-100km-two"), 0.002, **kw)
    assert r.controller["loop"] == "python"
    with pytest.raises(ConfigurationError, match=reason):
        tc.simulate(tc.case("paper-100km-two"), 0.002, loop="compiled", **kw)


FADING = {"memory_samples": 20.0, "threshold": 1.6, "max_factor": 2.0}
ALL2 = np.ones(2, bool)  # (both readings looked at: no tether cut)


def test_fading_factor_matches_the_innovations_it_sees_and_leaves_known_roll_alone():
    # rho = 0 (memory of one sample): the averaged normalized innovation squared is this
    # sample's, so the variance it asks for is this squared innovation. Built so that it
    # equals lam * (Var[z] - r) + r with lam = 1.5, the factor is 1.5 and the masked
    # states' covariance is scaled by it (cross terms by its square root against the others)
    r = np.array([1e-4, 1e-4])
    vz = np.array([5e-4, 3e-4])
    ez = np.array([0.2, 0.3])
    z = ez + np.sqrt(1.5 * (vz - r) + r)
    mask = np.array([True, False, True, True, False, True])
    P0 = np.full((6, 6), 0.1) + np.eye(6)
    P = P0.copy()
    lam = core.fade(P, z, r, ez, vz, np.zeros(3), np.array([0.0, 1.2, 2.0]), mask, ALL2)
    assert lam == pytest.approx(1.5, rel=1e-12)
    d = np.where(mask, np.sqrt(1.5), 1.0)
    np.testing.assert_allclose(P, P0 * np.outer(d, d), rtol=1e-14)
    # innovations as predicted: under the threshold, nothing changes; far above: capped
    P = P0.copy()
    z_ok = ez + np.sqrt(vz)
    assert core.fade(P, z_ok, r, ez, vz, np.zeros(3), np.array([0.0, 1.2, 2.0]), mask,
                     ALL2) == 1.0
    np.testing.assert_array_equal(P, P0)
    big = ez + 10 * np.sqrt(vz)
    assert core.fade(P, big, r, ez, vz, np.zeros(3), np.array([0.0, 1.2, 2.0]), mask,
                     ALL2) == 2.0


def test_fading_memory_is_an_exponential_average_of_normalized_innovations():
    r, ez = np.array([1e-4]), np.array([0.0])
    memory = np.zeros(2)
    P = np.eye(6)
    fading = np.array([0.9, 1e9, 2.0])  # threshold out of reach: only the memory moves
    expected = None
    for inn, vz in ((0.01, 2e-4), (0.02, 5e-4), (0.03, 3e-4)):
        core.fade(P, np.array([inn]), r, ez, np.array([vz]), memory, fading, np.ones(6, bool),
                  np.ones(1, bool))
        u = inn**2 / vz
        expected = u if expected is None else 0.9 * expected + 0.1 * u
        assert memory[0] == pytest.approx(expected, rel=1e-14)


def test_a_converged_filter_is_not_inflated_for_its_wide_start():
    # A filter from a wide prior: its first innovation is large, and so is its predicted
    # variance (consistent: one standard deviation); once converged both are a million times
    # smaller and again consistent. The average of normalized innovations stays at 1 and never
    # inflates. Averaging the raw squared innovations (the earlier design) carried the start's
    # 1e-2 N^2 into the converged samples, 1e6 times their variance, and doubled the prior at
    # every sample for about 270 samples (0.95^270 = 1e-6): the runaway of the estimation guide
    r = np.array([1e-8])
    fading = np.array([0.95, 2.5, 2.0])
    memory = np.zeros(2)
    mask = np.ones(6, bool)
    for k in range(100):
        vz = np.array([1e-2 if k == 0 else 1e-8 + 1e-8])  # N^2: the wide start, then converged
        P = np.eye(6)
        z = np.array([np.sqrt(vz[0])])  # one predicted standard deviation off
        assert core.fade(P, z, r, np.zeros(1), vz, memory, fading, mask, np.ones(1, bool)) == 1.0
        np.testing.assert_array_equal(P, np.eye(6))


def test_the_inflation_stops_at_the_initial_prior():
    # innovations far beyond any prior: the factor asked for is the cap of 2, but no state's
    # variance is inflated past its ceiling (appended to the table: the initial prior's)
    r = np.array([1e-4, 1e-4])
    vz = np.array([5e-4, 3e-4])
    ez = np.zeros(2)
    P0 = np.diag([1.0, 1.0, 3.0, 1.0, 1.0, 1.0])
    ceiling = np.array([1.5, 1.0, 4.0, 0.5, 9.0, 9.0])  # (state 3 already above its ceiling)
    P = P0.copy()
    table = np.concatenate([[0.0, 1.2, 2.0], ceiling])
    lam = core.fade(P, 10 * np.sqrt(vz), r, ez, vz, np.zeros(3), table, np.ones(6, bool), ALL2)
    np.testing.assert_allclose(np.diag(P), [1.5, 1.0, 4.0, 1.0, 2.0, 2.0], rtol=1e-14)
    assert lam == 2.0  # the largest factor applied
    P = np.diag(ceiling)
    assert core.fade(P, 10 * np.sqrt(vz), r, ez, vz, np.zeros(3), table, np.ones(6, bool),
                     ALL2) == 1.0  # (all at the ceiling: nothing moves)
    np.testing.assert_array_equal(P, np.diag(ceiling))


def test_the_shipped_fading_threshold_is_out_of_reach_of_a_consistent_filter():
    # the ekf's fading threshold against what a consistent filter's innovations do, as fade()
    # averages them (the memory test above): two readings a sample, each squared and
    # standardized a chi-square of one degree, of equal predicted variance, as late in a run
    # where both are nearly all sensor noise. At the earlier threshold 1.6 that average crosses
    # about twice an orbit at 1 km by chance (measured: 2.0), and each crossing doubled the
    # prior of a filter whose innovations no inflation could explain, so it left the tethers'
    # length conservative for the rest of the run; at 2.5 it never crosses in 4 million samples
    # (750 orbits). (Were one reading to carry the average alone it would cross 2.5 about once
    # in 70 orbits: 11 times in those samples, measured.) What this tests is the design file's
    # threshold against that model of the innovations, not the filter
    from scipy.signal import lfilter

    f = load_estimator("ekf").fading
    orbit = 2 * np.pi / tc.case("paper-1km-two").orbit.rate_rad_s  # samples at 1 Hz
    rho = 1.0 - 1.0 / f["memory_samples"]
    x = np.random.default_rng(3).chisquare(1, size=(4_000_000, 2)).sum(axis=1)
    avg = lfilter([1.0 - rho], [1.0, -rho], x)[10 * int(f["memory_samples"]):]
    crossings = lambda th: np.count_nonzero((avg[1:] > 2 * th) & (avg[:-1] <= 2 * th))  # noqa: E731
    assert crossings(f["threshold"]) == 0
    per_orbit = crossings(1.6) / (avg.size / orbit)
    assert 1.5 < per_orbit < 2.5, per_orbit


def test_compiled_loop_with_fading_is_the_python_loop():
    # a prior four and five times too confident for the start's 0.02 rad and 0.05 error: the
    # innovations outgrow it and the fading inflates it (115 samples, measured)
    est = dataclasses.replace(EKF, fading=FADING,
                              initial={**EKF.initial, "alpha_sigma_rad": 0.005,
                                       "alpha_dtheta_sigma": 0.01})
    py, co = _pair("paper-1km-two", 0.2, estimator=est, seed=1)
    assert py.estimator["inflated_samples"] > 0
    assert np.array_equal(py.estimator_trace["inflation"] > 1, co.estimator_trace["inflation"] > 1)
    _assert_same(py, co, rtol=1e-5)


@pytest.mark.parametrize("table, fragment", [
    ("[fading]\nmemory_samples = 20\nthreshold = 1.6", "needs fading.max_factor"),
    ("[fading]\nmemory_samples = 20\nthreshold = 1.0\nmax_factor = 2",
     r"fading.threshold must be in \(1, 100\)"),
    ("[fading]\nmemory_samples = 0.5\nthreshold = 1.6\nmax_factor = 2",
     r"fading.memory_samples must be in \[1, 10000\)"),
    ("[fading]\nmemory_samples = 20\nthreshold = 1.6\nmax_factor = 2\nwindow = 3",
     "unknown key fading.window"),
])
def test_bad_fading_tables_are_refused(tmp_path, table, fragment):
    from importlib import resources

    text = (resources.files("tethercontrol.controllers") / "ekf-plain.toml").read_text()
    p = tmp_path / "bad.toml"
    p.write_text(text + "\n" + table + "\n")
    with pytest.raises(ConfigurationError, match=fragment):
        load_estimator(p)


def test_fading_is_refused_for_the_ukf(tmp_path):
    from importlib import resources

    text = (resources.files("tethercontrol.controllers") / "ukf.toml").read_text()
    p = tmp_path / "bad.toml"
    p.write_text(text + "\n[fading]\nmemory_samples = 20\nthreshold = 1.6\nmax_factor = 2\n")
    with pytest.raises(ConfigurationError, match=r"\[fading\] is for the ekf"):
        load_estimator(p)


@pytest.mark.parametrize("old, new", [('update = "censored"', 'update = "linearized"'),
                                      ('state = "spherical"', 'state = "cartesian"')])
def test_fading_acts_in_the_linearized_update_and_the_cartesian_state(old, new):
    # the fading inflates the prior of every EKF update, not only the censored one: from 0.02
    # rad off at 1 km the first innovations outgrow the prior, in the linearized update (filterpy's)
    # and on the Cartesian state as on the spherical one
    est = dataclasses.replace(EKF, fading=FADING,
                              **({"gating": {**EKF.gating, "update": "linearized"}}
                                 if "update" in old else {"state": "cartesian"}))
    r = tc.simulate(tc.case("paper-1km-two"), 0.05, controller="lqr-reel-rate", estimator=est,
                    seed=1, points_per_orbit=400)
    assert r.controller["loop"] == "python"
    assert r.estimator["inflated_samples"] > 0


def test_the_ekf_is_consistent_in_a_short_seeded_monte_carlo_at_1km():
    # The 1 km estimation Monte Carlo, short: 8 runs of 1 orbit from the shipped prior (0.02 rad,
    # 0.05), lqr-reel-rate acting on the estimate; seed 0, the default. Consistency after
    # Bar-Shalom et al. 2001, Sec. 5.4, in the two forms whose verdict does not hang on the
    # draw of a few runs:
    # - NIS: innovations of a consistent filter are white, so the average over the 8 runs is
    #   inside its chi-square bounds (8 x 2 degrees of freedom) at about 95 % of the ~5000
    #   times, and a pass at 90 % is near certain;
    # - NEES: a run's errors persist for about half an orbit (analyses/study_nees_criterion),
    #   so the share of times inside the bounds is a noisy test on 8 runs. Its average over the
    #   second half-orbit, one draw per run at the least, is a chi-square of 8 x 6 degrees of
    #   freedom over 8 at the widest: inside its 99.9 % interval [2.8, 10.9] for a consistent
    #   filter whatever the seed. The ekf without fading (ekf-plain) is far outside it (it
    #   diverges), as is a filter overconfident by 2x.
    from scipy.stats import chi2

    from tethercontrol.runs.montecarlo import run_montecarlo

    runs = 8
    s, _ = run_montecarlo("paper-1km-two", "lqr-reel-rate", "ekf", runs=runs, orbits=1.0,
                          seed=0, workers=1)
    assert s["nis"]["fraction_of_times_inside"] >= 0.9, s["nis"]
    assert s["diverged_runs"] == 0 and not s["failed_runs"]
    late = np.array(s["time_theta"]) > np.pi
    late_nees = float(np.mean(np.array(s["average_nees"])[late]))
    lo, hi = chi2.ppf([0.0005, 0.9995], runs * 6) / runs
    assert lo < late_nees < hi, (lo, late_nees, hi)
    # the requirement on the error: RMS pitch error in the last half orbit <= 2e-4 rad
    assert np.sqrt(np.mean(np.array(s["rms_alpha_error_by_time"])[late] ** 2)) < 2e-4
    # and on the law: its swing within 20 % of the truth-fed law's from the same starts
    ratio = np.median(s["final_swing_rad"]) / np.median(s["truth_fed_swing_rad"])
    assert abs(ratio - 1.0) < 0.2, ratio
    plain, _ = run_montecarlo("paper-1km-two", "lqr-reel-rate", "ekf-plain", runs=runs,
                              orbits=1.0, seed=0, workers=1)
    plain_late = float(np.mean(np.array(plain["average_nees"])[late]))
    assert plain["diverged_runs"] >= 1 or plain_late > hi, plain_late


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_a_loop_of_too_many_samples_is_refused_before_it_starts(loop):
    est = dataclasses.replace(EKF, sensors={**EKF.sensors, "rate_hz": 999.0})
    with pytest.raises(ConfigurationError, match="samples requested; at most 5e7"):
        tc.simulate(tc.case("paper-100km-two"), 10.0, controller="lqr-reel-rate", estimator=est,
                    points_per_orbit=10, loop=loop)


def test_the_divergence_watch_over_a_trace_is_the_watch_sample_by_sample():
    # what the compiled loop hands back in chunks (Estimator.watch_many) against the watch's
    # add() per sample: the same blocks, the same angle of divergence, whatever the chunks'
    # boundaries
    from tethercontrol.estimation.ekf import Estimator
    from tethercontrol.loop.sensors import TensionSensors
    from tethercontrol.problem.build import build_problem

    prob = build_problem(tc.case("paper-100km-two"))
    rng = np.random.default_rng(4)

    def fresh():
        return Estimator(EKF, prob, False, TensionSensors(EKF, prob.scaling, 2, rng), prob.y0[:6])

    # consistent for 7 blocks of 60, then far off: diverged at the end of the third high block
    nis = np.concatenate([rng.chisquare(2, 420), 20 + rng.chisquare(2, 400)])
    theta = 0.01 * np.arange(nis.size)
    one = fresh()
    for v, t in zip(nis, theta, strict=True):
        one.divergence.add(float(v), float(t))
    assert one.diverged_theta == theta[420 + 3 * 60 - 1]
    for cuts in ([0, nis.size], [0, 59, 61, 333, 600, nis.size], [0, 1, 2, 500, nis.size]):
        many = fresh()
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            many.watch_many(nis[a:b], theta[a:b])
        assert many.diverged_theta == one.diverged_theta
        assert many.divergence.high == one.divergence.high
        assert many.divergence.history == one.divergence.history


@pytest.mark.parametrize("loop", ["compiled", "python"])
def test_a_covariance_that_is_no_longer_positive_definite_is_a_divergence(loop, monkeypatch):
    # the filter's covariance checked after every update, in both loops: a broken one (here an
    # indefinite prior, a negative variance in pitch) stops the run with EstimateDiverged, where
    # the NEES and the standard deviations would otherwise mean nothing
    from tethercontrol.errors import EstimateDiverged
    from tethercontrol.estimation import ekf

    good = ekf.initial_covariance

    def indefinite(*args):
        P = good(*args)
        P[0, 0] = -P[0, 0]
        return P

    monkeypatch.setattr(ekf, "initial_covariance", indefinite)
    with pytest.raises(EstimateDiverged, match="estimator 'ekf': its covariance is no longer "
                                               "positive definite at theta=0 rad"):
        tc.simulate(tc.case("paper-1km-two"), 0.05, controller="lqr-reel-rate", estimator=EKF,
                    loop=loop)


def test_a_filter_whose_covariance_breaks_is_a_diverged_monte_carlo_run():
    # open loop at 1 km from a draw of the prior (where every shipped filter loses the state),
    # the ekf's covariance is no longer positive definite at theta = 4.89 rad (measured): a
    # diverged run, where it was a numpy LinAlgError that ended the whole Monte Carlo
    from tethercontrol.runs.montecarlo import run_one

    out = run_one("paper-1km-two", (), None, "ekf", 1.0, 0, 0, 4)
    assert out["failed_kind"] == "diverged"
    assert "its covariance is no longer positive definite" in out["failed"]


def test_a_covariance_singular_to_working_precision_is_a_diverged_filter_not_a_crash():
    # the NEES the Python loop records solves with the covariance; where that is singular to
    # working precision (a filter that has lost the state) the run stops as diverged, with the
    # estimator's message, rather than on numpy's LinAlgError
    from tethercontrol.errors import EstimateDiverged
    from tethercontrol.estimation.ekf import Estimator
    from tethercontrol.loop.sensors import TensionSensors
    from tethercontrol.problem.build import build_problem

    prob = build_problem(tc.case("paper-1km-two"))
    est = Estimator(EKF, prob, False, TensionSensors(EKF, prob.scaling, 2, np.random.default_rng(0)),
                    prob.y0[:6])
    assert est.nees(prob.y0[:6], 0.0) >= 0.0
    est.kf.P[:6, :6] = 0.0
    with pytest.raises(EstimateDiverged, match="no longer positive definite at theta=1.5 rad"):
        est.nees(prob.y0[:6], 1.5)
