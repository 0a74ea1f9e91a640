import csv
import json
import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError, SimulationError


def test_result_fields(run_1km_two):
    r = run_1km_two
    n = r.theta.size
    assert n == 4001 and r.theta[-1] == pytest.approx(4 * math.pi)
    for name in ("time_s", "alpha_rad", "gamma_rad", "length_m", "alpha_dtheta", "gamma_dtheta"):
        assert getattr(r, name).shape == (n,)
    for name in ("tension_n", "strain", "unstretched_length_m"):
        assert getattr(r, name).shape == (n, 2)
    assert r.time_s[-1] == pytest.approx(2 * 2 * math.pi / 1.18e-3)
    assert r.success and "reached the end" in r.message
    assert r.nfev > 0 and r.wall_s > 0
    assert all(set(e) == {"theta", "time_s", "tether", "kind"} for e in r.events)
    assert r.alpha_dtheta[0] == pytest.approx(0.1) and r.gamma_dtheta[0] == pytest.approx(0.1)
    assert r.tension_n.min() >= 0.0


def test_csv_and_summary(run_1km_two, tmp_path):
    p = tmp_path / "h.csv"
    run_1km_two.to_csv(p)
    with open(p) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == [
        "theta_rad", "time_s", "true_anomaly_rad", "alpha_rad", "gamma_rad", "length_m",
        "alpha_dtheta",
        "gamma_dtheta", "length_rate_m_s", "tension_1_n", "tension_2_n", "strain_1", "strain_2",
        "unstretched_1_m", "unstretched_2_m",
    ]
    assert len(rows) == 4002
    assert float(rows[-1][3]) == run_1km_two.alpha_rad[-1]
    summary = run_1km_two.summary()
    json.dumps(summary)
    assert summary["event_counts"]["slack"] == [
        sum(1 for e in run_1km_two.events if e["tether"] == j and e["kind"] == "slack")
        for j in (1, 2)
    ]
    assert summary["mean_tension_n"] == pytest.approx(run_1km_two.tension_n.mean(axis=0).tolist())


def test_exponential_retrieval_follows_eq17():
    r = tc.simulate(tc.case("paper-retrieval-1km-two"), orbits=0.5)
    # Eq. (17b): L_j0 = L_j0(0) exp(-K theta), integrated as a state to the tolerance
    np.testing.assert_allclose(r.unstretched_length_m[:, 0], 1000.0 * np.exp(-0.2 * r.theta),
                               rtol=1e-8)


def test_user_function_program_matches_exponential():
    s = tc.case("paper-retrieval-1km-two")
    fn = s.replace(reel=tc.Reel(program="function",
                                lengths_m=lambda th: [1000.0 * math.exp(-0.2 * th)] * 2))
    a = tc.simulate(s, orbits=0.3)
    b = tc.simulate(fn, orbits=0.3)
    assert b.method == "scipy"
    assert np.max(np.abs(a.alpha_rad - b.alpha_rad)) < 1e-7
    with pytest.raises(ConfigurationError, match="cannot run a reel program='function'"):
        tc.simulate(fn, orbits=0.1, method="compiled")
    bad = s.replace(reel=tc.Reel(program="function", lengths_m=lambda th: [900.0, 1000.0]))
    with pytest.raises(ConfigurationError, match="must equal the tethers' length_m"):
        tc.simulate(bad, orbits=0.1)


@pytest.mark.parametrize(
    "kw, fragment",
    [
        (dict(orbits=0), "orbits must be > 0"),
        (dict(orbits=-1), "orbits must be > 0"),
        (dict(orbits="two"), "orbits must be a number"),
        (dict(rtol=0), "rtol must be > 0"),
        (dict(rtol=1e-20), "rtol must be in"),
        (dict(rtol=1.0), "rtol must be in"),
        (dict(atol=1e-3), "atol must be in"),
        (dict(atol=-1), "atol must be > 0"),
        (dict(points_per_orbit=0), "points_per_orbit must be an integer"),
        (dict(points_per_orbit=2.5), "points_per_orbit must be an integer"),
        (dict(method="rk4"), "method must be"),
    ],
)
def test_bad_arguments(kw, fragment):
    args = dict(orbits=0.1)
    args.update(kw)
    with pytest.raises(ConfigurationError, match=fragment):
        tc.simulate(tc.case("paper-1km-two"), **args)


def test_too_many_samples_and_an_overstretched_start():
    with pytest.raises(ConfigurationError, match="at most 1e.07 without force=True"):
        tc.simulate(tc.case("paper-1km-two"), orbits=1e5)
    # force lifts the cap, not the memory check (2e11 samples are terabytes)
    with pytest.raises(ConfigurationError, match="more than half this machine's"):
        tc.simulate(tc.case("paper-1km-two"), orbits=1e6, points_per_orbit=200000, force=True)
    s = tc.load_case("paper-1km-two", ["initial.length_m=1500"])
    with pytest.raises(ConfigurationError, match="stretches tether 1 by strain .* beyond its "
                                                 "breaking_strain 0.01"):
        tc.simulate(s, orbits=0.1)


def test_a_tether_past_its_breaking_strain_stops_the_run():
    # 1 km/s outwards stretches tether 1 past 1 % within the first sample
    s = tc.load_case("paper-1km-two", ["initial.length_rate_m_s=1e3"])
    with pytest.raises(tc.SimulationError, match=r"tether 1 exceeds its breaking strain 0.01 at "
                                                 r"theta = "):
        tc.simulate(s, orbits=1)
    r = tc.simulate(s, orbits=0.01, check_strain=False)
    assert r.summary()["max_strain_over_breaking"] > 100
    # the check is at every accepted step, not at the output samples: the paper's 100 km
    # single-tether retrieval (preset start) snaps taut past 1 % at 1.333 orbits, found at the
    # same angle with 1 output sample per orbit as with 2000
    breaks = set()
    for ppo in (1, 2000):
        with pytest.raises(tc.SimulationError, match="tether 1 exceeds its breaking strain") as e:
            tc.simulate(tc.case("paper-retrieval-100km-single"), orbits=1.5, points_per_orbit=ppo)
        breaks.add(str(e.value))
    assert len(breaks) == 1 and "(1.333 orbits)" in breaks.pop()
    # a closed loop stops likewise, compiled and with the estimator
    weak = tc.load_case("paper-1km-two", ["tether.breaking_strain=1e-5"])  # rest: 8e-6
    with pytest.raises(tc.SimulationError, match="tether 1 exceeds its breaking strain 1e-05"):
        tc.simulate(weak, orbits=0.2, controller="lqr-reel-rate")
    with pytest.raises(tc.SimulationError, match="tether 1 exceeds its breaking strain 1e-05"):
        tc.simulate(weak, orbits=0.2, controller="lqr-reel-rate", estimator="ekf")
    # and the summary reports the margin of a normal run. At rest each 0.5 mm steel tether
    # carries 0.31 N (3 m Omega^2 L shared by two), EA = 39.3 kN: strain 8e-6; the swing from
    # the initial pitch doubles it on one tether
    ok = tc.simulate(tc.case("paper-1km-two"), orbits=0.2).summary()
    assert ok["breaking_strain"] == [0.01, 0.01]
    assert 1.5e-5 < max(ok["max_strain"]) < 2e-5
    assert ok["max_strain_over_breaking"] == pytest.approx(max(ok["max_strain"]) / 0.01)


def test_scipy_path_reports_no_step_count():
    r = tc.simulate(tc.case("paper-1km-two"), orbits=0.05, method="scipy")
    assert r.nsteps is None and r.summary()["nsteps"] is None


def test_not_a_system():
    with pytest.raises(ConfigurationError, match="must be a tethercontrol.System"):
        tc.simulate("paper-1km-two")


def test_failed_integration_raises_with_reason():
    with pytest.raises(SimulationError, match="maximum number of steps"):
        tc.simulate(tc.case("paper-1km-two"), orbits=1.0, max_steps=10)


def test_roll_through_90_degrees_is_not_singular():
    # The Cartesian state has no singularity at gamma = 90 deg (the spherical form divides by
    # cos gamma): a large out-of-plane kick swings the subsatellite over the orbit normal.
    s = tc.case("paper-100km-single").replace(
        initial=tc.InitialState(gamma_rad=1.3, gamma_dtheta=3.0, length_m=100e3))
    # (a numerical test: the kick stretches steel to 1 %, past its breaking strain)
    r = tc.simulate(s, orbits=0.2, points_per_orbit=5000, check_strain=False)
    assert np.max(np.abs(r.gamma_rad)) > math.radians(88)
    assert np.all(np.isfinite(r.alpha_rad)) and np.all(np.isfinite(r.tension_n))
