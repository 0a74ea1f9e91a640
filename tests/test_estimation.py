"""Sensors and the EKF: design files, Jacobians, convergence, seeds, consistency, Monte Carlo."""

import dataclasses
import json
import math
from importlib import resources

import numpy as np
import pytest
from conftest import WORKERS

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.app.cli import main
from tethercontrol.design.files import load_estimator
from tethercontrol.estimation.ekf import Estimator
from tethercontrol.loop.sensors import TensionSensors
from tethercontrol.model.transforms import cartesian_jacobian, spherical_jacobian
from tethercontrol.problem.build import build_problem
from tethercontrol.runs.montecarlo import run_montecarlo, run_one

EKF = load_estimator("ekf")


def with_(design, section, **kw):
    return dataclasses.replace(design, **{section: {**getattr(design, section), **kw}})


def _estimator(case, state="spherical"):
    prob = build_problem(tc.case(case))
    d = dataclasses.replace(EKF, state=state)
    sensors = TensionSensors(d, prob.scaling, prob.n_tethers, np.random.default_rng(0))
    return Estimator(d, prob, False, sensors, prob.y0[:6]), prob


def test_coordinate_jacobians_are_inverse_and_exact():
    q = np.array([0.3, -0.2, 1.1, 0.05, -0.1, 0.02])
    T = cartesian_jacobian(q)
    est, _ = _estimator("paper-100km-two")
    y = est.to_cartesian(q)
    np.testing.assert_allclose(spherical_jacobian(y) @ T, np.eye(6), atol=1e-12)
    for k in range(6):
        dq = np.zeros(6)
        dq[k] = 1e-6
        fd = (est.to_cartesian(q + dq) - est.to_cartesian(q - dq)) / 2e-6
        np.testing.assert_allclose(T[:, k], fd, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("state", ["spherical", "cartesian"])
@pytest.mark.parametrize("branch", ["taut", "one-slack"])
def test_measurement_jacobian_matches_central_differences(state, branch):
    est, prob = _estimator("paper-1km-two", state)
    q = est.to_spherical(prob.y0[:6])
    q[3] = 0.02
    if branch == "one-slack":
        q[0] = 0.01  # 5 m x 0.01 = 5 cm of pitch: tether 2 slack (static stretch 8 mm)
    x = est.state_of(est.to_cartesian(q))
    act = prob.act
    l0 = prob.y0[6:]
    z = est.hx(x, 0.0, l0, act)
    assert (z[1] == 0.0) == (branch == "one-slack")
    H = est.H(x, 0.0, l0, act)
    for k in range(6):
        h = 1e-6 * max(abs(x[k]), 1e-3)
        e = np.zeros(6)
        e[k] = h
        fd = (est.hx(x + e, 0.0, l0, act) - est.hx(x - e, 0.0, l0, act)) / (2 * h)
        np.testing.assert_allclose(H[:, k], fd, rtol=1e-5, atol=1e-6 * np.abs(H).max())
    if branch == "one-slack":
        assert not H[1].any()  # a slack tether: no slope, nothing divided by its strain


def test_zero_noise_converges_to_the_truth():
    # noiseless sensors (the filter still assumes 0.01 N) from the design's wrong start
    d = with_(EKF, "sensors", tension_sigma_n=0.0)
    r = tc.simulate(tc.case("paper-100km-two"), orbits=0.5, estimator=d, seed=0)
    tr = r.estimator_trace
    assert abs(tr["alpha_err"][-1]) < 1e-5 and abs(tr["alpha_dtheta_err"][-1]) < 1e-5
    assert not r.estimator["diverged"]


@pytest.mark.parametrize("case", ["paper-100km-two", "paper-1km-two"])
def test_converges_from_a_wrong_initial_estimate(case):
    # the design starts 0.02 rad and 0.05 orbital rates off, the error it must converge from
    assert EKF.initial["alpha_error_rad"] == 0.02 and EKF.initial["alpha_dtheta_error"] == 0.05
    r = tc.simulate(tc.case(case), orbits=0.5, estimator="ekf", seed=4)
    tr = r.estimator_trace
    late = slice(len(tr["alpha_err"]) // 2, None)
    assert np.max(np.abs(tr["alpha_err"][late])) < 1e-3
    assert np.max(np.abs(tr["alpha_dtheta_err"][late])) < 5e-3
    assert not r.estimator["diverged"]


def test_divergence_is_reported():
    # a filter that believes the readings are 1000 times better than they are
    d = with_(EKF, "noise", measurement_sigma_n=1e-5)
    r = tc.simulate(tc.case("paper-100km-two"), orbits=0.2, estimator=d, seed=1)
    assert r.estimator["diverged"] and r.estimator["mean_nis"] > 100


def test_seeded_runs_repeat_exactly():
    a = tc.simulate(tc.case("paper-1km-two"), orbits=0.1, estimator="ekf", seed=7)
    b = tc.simulate(tc.case("paper-1km-two"), orbits=0.1, estimator="ekf", seed=7)
    c = tc.simulate(tc.case("paper-1km-two"), orbits=0.1, estimator="ekf", seed=8)
    assert np.array_equal(a.extra["tension_meas_1_n"], b.extra["tension_meas_1_n"])
    assert np.array_equal(a.extra["alpha_est_rad"], b.extra["alpha_est_rad"])
    assert not np.array_equal(a.extra["tension_meas_1_n"], c.extra["tension_meas_1_n"])


def test_sensor_model_slack_bias_quantization():
    d = with_(EKF, "sensors", tension_bias_n=0.05, quantization_n=0.02)
    prob = build_problem(tc.case("paper-1km-two"))
    sensors = TensionSensors(d, prob.scaling, prob.n_tethers, np.random.default_rng(1))
    F = prob.scaling.force_ref_n
    z = np.array([sensors.measure(np.array([0.0, 1.0 / F])) for _ in range(2000)]) * F
    # a slack tether reads zero plus noise (here plus the bias), on the quantization grid
    assert np.mean(z[:, 0]) == pytest.approx(0.05, abs=0.002)
    np.testing.assert_allclose(z / 0.02, np.round(z / 0.02), atol=1e-9)
    assert np.std(z[:, 0]) == pytest.approx(math.sqrt(0.01**2 + 0.02**2 / 12), rel=0.1)


def test_history_columns_and_estimate_plot(tmp_path, capsys):
    assert main(["simulate", "paper-100km-two", "--controller", "lqr-reel-rate", "--estimator",
                 "ekf", "--seed", "3", "--orbits", "0.05", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "estimator ekf (seed 3)" in out
    header = (tmp_path / "history.csv").read_text().splitlines()[0].split(",")
    for col in ("alpha_est_rad", "alpha_dtheta_est", "alpha_std_rad", "alpha_dtheta_std",
                "tension_meas_1_n", "tension_meas_2_n", "reel_rate_cmd_1_m_s"):
        assert col in header
    assert (tmp_path / "estimate.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["estimator"]["seed"] == 3 and summary["controller"]["acts_on"] == "estimate"


@pytest.mark.parametrize("case", ["paper-1km-two", "paper-100km-two"])
def test_estimate_fed_controller_still_damps_pitch(case):
    r = tc.simulate(tc.case(case), orbits=3.0, controller="lqr-reel-rate", estimator="ekf", seed=5)
    o = r.theta / (2 * math.pi)
    swing = [0.5 * np.ptp(r.alpha_rad[(o >= k) & (o < k + 1)]) for k in range(3)]
    assert swing[2] < 0.1 * swing[0]


def test_monte_carlo_nees_consistent_at_100km():
    # Bar-Shalom et al. (2001), Sec. 5.4: N * average NEES ~ chi-square(N n)
    summary, runs = run_montecarlo("paper-100km-two", "lqr-reel-rate", "ekf", runs=4, orbits=0.25,
                                   seed=11, workers=1)
    lo, hi = summary["nees"]["bounds_95"]
    assert lo <= summary["nees"]["average"] <= hi
    assert summary["nees"]["fraction_of_times_inside"] >= 0.8
    assert summary["nees_pitch"]["fraction_of_times_inside"] >= 0.8
    assert summary["nis"]["bounds_95"][0] <= summary["nis"]["average"] <= summary["nis"]["bounds_95"][1]
    assert summary["diverged_runs"] == 0 and len(runs) == 4


def test_a_run_without_its_truth_fed_twin_is_the_same_run():
    a = run_one("paper-1km-two", (), "lqr-reel-rate", "ekf", 0.05, 0, 1, 3)
    b = run_one("paper-1km-two", (), "lqr-reel-rate", "ekf", 0.05, 0, 1, 3, truth_fed=False)
    assert a["truth_fed_swing_rad"] > 0.0 and b["truth_fed_swing_rad"] is None
    assert np.array_equal(a["nees"], b["nees"]) and a["final_swing_rad"] == b["final_swing_rad"]


def test_dask_gives_the_same_numbers_as_the_local_pool():
    distributed = pytest.importorskip("distributed")
    local, runs_local = run_montecarlo("paper-1km-two", None, "ekf", runs=2, orbits=0.05, seed=3,
                                       workers=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote, runs_remote = run_montecarlo("paper-1km-two", None, "ekf", runs=2, orbits=0.05,
                                             seed=3, scheduler=client)
    assert remote["executor"].startswith("dask")
    for a, b in zip(runs_local, runs_remote, strict=True):
        assert np.array_equal(a["nees"], b["nees"]) and np.array_equal(a["nis"], b["nis"])
    assert local["nees"]["average"] == remote["nees"]["average"]


BAD = [
    ("rate_hz = 1.0", "rate_hz = 0.0", r"sensors.rate_hz must be in \(0.001, 1000\] Hz"),
    ("tension_sigma_n = 0.01", "tension_sigma_n = -0.01",
     r"sensors.tension_sigma_n must be in \[0, 1000\) N"),
    ("measurement_sigma_n = 0.01", "measurement_sigma_n = 0.0",
     r"noise.measurement_sigma_n must be in \(0, 1000\) N"),
    ("gate_probability = 0.9999", "gate_probability = 1.5", r"gating.gate_probability must be in \(0, 1\)"),
    ('state = "spherical"', 'state = "polar"', "state must be one of"),
    ("encoders = true", "encoders = 1", "sensors.encoders must be true or false"),
    ("divergence_window = 60", "divergence_window = 1",
     r"divergence_window must be a whole number in \[2, inf\)"),
    ("iterations = 5", "iterations = 0", r"iterations must be a whole number in \[1, 50\]"),
    ("[gating]", "[gating]\ncolour = 3", "unknown key gating.colour"),
]


@pytest.mark.parametrize("old, new, fragment", BAD)
def test_bad_estimator_files_are_refused(tmp_path, old, new, fragment):
    from importlib import resources

    text = (resources.files("tethercontrol.controllers") / "ekf.toml").read_text()
    assert old in text
    p = tmp_path / "bad.toml"
    p.write_text(text.replace(old, new))
    with pytest.raises(ConfigurationError, match=fragment):
        load_estimator(p)


def test_cli_montecarlo_and_bad_input(tmp_path, capsys):
    assert main(["montecarlo", "paper-100km-two", "--runs", "2", "--orbits", "0.05", "--workers",
                 "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr()
    assert "average NEES" in out.out
    # off a terminal, a line per completed run
    assert out.err.splitlines() == ["montecarlo: 1/2 runs done", "montecarlo: 2/2 runs done"]
    data = json.loads((tmp_path / "montecarlo.json").read_text())
    assert data["runs"] == 2 and "bounds_95" in data["nees"]
    assert (tmp_path / "montecarlo.png").exists()
    for argv, frag in ((["--runs", "1"], "--runs must be >= 2"), (["--workers", "0"], "--workers"),
                       (["--estimator", "nope"], "unknown estimator")):
        assert main(["montecarlo", "paper-100km-two", *argv, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert frag in err and len(err.strip().splitlines()) == 1


def test_servo_mode_needs_encoders_and_then_converges():
    d = with_(EKF, "sensors", encoders=False)
    with pytest.raises(ConfigurationError, match="set sensors.encoders = true"):
        tc.simulate(tc.case("paper-1km-two"), orbits=0.05, controller="lqr-tension", estimator=d)
    r = tc.simulate(tc.case("paper-1km-two"), orbits=1.0, controller="lqr-tension", estimator="ekf",
                    seed=2)
    tr = r.estimator_trace
    # from 0.02 rad off, within an orbit to a few microradians (the 1 mm encoders and the
    # dynamics pin the state): seeds 0 to 3 end at 2e-6 to 3e-6 rad
    assert abs(tr["alpha_err"][-1]) < 1e-5 and not r.estimator["diverged"]
    # the time-average NEES of one run: its errors persist for about half an orbit, so an
    # orbit holds only a few independent draws and the average of a consistent filter lies
    # within a factor of about 2 of the dimension (6); measured 3 to 7 on seeds 0 to 3
    assert 6 / 2.5 < r.estimator["mean_nees"] < 6 * 2


def test_the_controller_acts_on_the_estimate():
    # same plant, same seed: a filter started 0.02 rad off commands differently at first than one
    # started on the truth
    on = with_(EKF, "initial", alpha_error_rad=0.0, alpha_dtheta_error=0.0)
    a = tc.simulate(tc.case("paper-100km-two"), orbits=0.01, controller="lqr-reel-rate",
                    estimator="ekf", seed=1)
    b = tc.simulate(tc.case("paper-100km-two"), orbits=0.01, controller="lqr-reel-rate",
                    estimator=on, seed=1)
    assert not np.array_equal(a.extra["reel_rate_cmd_1_m_s"], b.extra["reel_rate_cmd_1_m_s"])
    assert np.array_equal(a.alpha_rad[:1], b.alpha_rad[:1])  # the same truth at the start


def test_damped_tethers_are_refused_and_older_files_still_load(tmp_path):
    damped = tc.load_case("paper-1km-two", ["tether.damping_s=0.5"])
    with pytest.raises(ConfigurationError, match="needs undamped tethers"):
        tc.simulate(damped, 0.01, estimator="ekf")
    # a design file from before gating.update and gating.iterations: the linearized EKF
    text = (resources.files("tethercontrol.controllers") / "ekf.toml").read_text()
    old = "\n".join(line for line in text.splitlines()
                    if not line.startswith(("update =", "iterations =")))
    p = tmp_path / "old.toml"
    p.write_text(old)
    d = load_estimator(p)
    assert d.gating["update"] == "linearized" and d.gating["iterations"] == 1


@pytest.mark.skipif(WORKERS < 2, reason="a pool needs two cores")
def test_monte_carlo_reports_each_completed_run_on_a_pool():
    # a law on the estimate and its truth-fed twin, in the pool's workers
    seen = []
    pooled, runs = run_montecarlo("paper-100km-two", "lqr-reel-rate", "ekf", runs=3,
                                  orbits=0.02, workers=WORKERS, progress=seen.append)
    assert seen == [1 / 3, 2 / 3, 1.0]
    assert pooled["executor"] != "this process"
    # the runs are the same in this process (so the consistency tests run there, without a pool)
    alone, runs_alone = run_montecarlo("paper-100km-two", "lqr-reel-rate", "ekf", runs=3,
                                       orbits=0.02, workers=1)
    assert alone["executor"] == "this process"
    for a, b in zip(runs, runs_alone, strict=True):
        assert np.array_equal(a["nees"], b["nees"]) and np.array_equal(a["nis"], b["nis"])
        assert a["final_swing_rad"] == b["final_swing_rad"]
        assert a["truth_fed_swing_rad"] == b["truth_fed_swing_rad"] > 0.0
    assert pooled["nees"]["average"] == alone["nees"]["average"]


def test_monte_carlo_refuses_more_workers_than_cores_and_runs_that_do_not_fit(tmp_path, capsys):
    # more workers than cores, or runs whose traces would not fit in memory, are refused before
    # any run starts (--workers 1e6 would start a million processes, --runs 1e9 fill the memory)
    import os

    from tethercontrol.app.cli import main

    cores = os.cpu_count() or 1
    with pytest.raises(tc.ConfigurationError, match=f"at most {cores}"):
        run_montecarlo("paper-1km-two", None, "ekf", runs=2, orbits=0.01, workers=cores + 1)
    with pytest.raises(tc.ConfigurationError, match="GB of traces"):
        run_montecarlo("paper-1km-two", None, "ekf", runs=10**9, orbits=2.0)
    assert main(["montecarlo", "paper-1km-two", "--estimator", "ekf", "--runs", "4",
                 "--workers", "1000000", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "workers must be at most" in err and len(err.strip().splitlines()) == 1


def test_a_case_file_that_is_not_utf8_is_refused_as_such(tmp_path, capsys):
    from tethercontrol.app.cli import main

    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b'description = "caf\xe9"\n')
    with pytest.raises(tc.ConfigurationError, match="not UTF-8 text"):
        tc.load_case(str(bad))
    assert main(["simulate", str(bad), "--orbits", "0.01", "--out", str(tmp_path / "o")]) == 2
    assert "byte 0xe9" in capsys.readouterr().err


def test_a_run_whose_estimate_diverges_is_counted_not_fatal():
    # Open loop at 1 km with the EKF without fading (ekf-plain) from its shipped prior, seed 2:
    # each of a 2-run Monte Carlo's runs loses its estimate within an orbit (it leaves the region
    # the model integrates; at 0.23 and 0.52 orbits, measured, at angles that move with the
    # round-off of the filter's arithmetic, so they are found here first). A Monte Carlo that
    # ends between the two failures has one failed run. `tethercontrol montecarlo
    # paper-1km-two` used to stop there. It is a result of the Monte Carlo: the run counts as
    # diverged and is listed, the averages are over the other, the filter is not called
    # consistent; where every run fails, that is the error (the ekf with fading loses both runs
    # of seed 2 too, within 0.6 orbit).
    from tethercontrol.errors import EstimateDiverged, SimulationError

    alone = [run_one("paper-1km-two", (), None, "ekf-plain", 2.0, 2, i, 2) for i in range(2)]
    assert all("failed" in a for a in alone)
    theta = [a["failed_theta"] for a in alone]
    first, second = np.argsort(theta)
    assert theta[second] - theta[first] > 0.05  # (room for the shorter run's end between them)
    orbits = 0.5 * (theta[first] + theta[second]) / (2 * np.pi)
    summary, runs = run_montecarlo("paper-1km-two", None, "ekf-plain", runs=2, orbits=orbits,
                                   seed=2, workers=1)
    failed = summary["failed_runs"]
    assert [f["index"] for f in failed] == [first]
    # the same run fails at the same angle in the shorter Monte Carlo (a run is a pure function of
    # its arguments, and the length of the run does not change its samples)
    assert failed[0]["theta"] == theta[first]
    assert "estimate's propagation failed" in failed[0]["reason"]
    assert summary["runs"] == 2 and summary["averaged_runs"] == 1
    assert summary["diverged_runs"] >= 1
    assert not summary["nees"]["consistent"] and not summary["nis"]["consistent"]
    with pytest.raises(SimulationError, match="every one of the 2 runs failed"):
        run_montecarlo("paper-1km-two", None, "ekf", runs=2, orbits=1.0, seed=2, workers=1)
    # the error crosses from a worker process intact
    import pickle

    back = pickle.loads(pickle.dumps(EstimateDiverged(1.25)))
    assert isinstance(back, EstimateDiverged) and back.theta == 1.25 and "1.25" in str(back)


def test_a_tether_broken_by_the_law_is_a_result_of_the_monte_carlo(monkeypatch):
    # A run whose loop breaks a tether used to stop the whole Monte Carlo with the error of that
    # one run (seen on four tethers at 1 km, 20 runs). Like a diverged estimate it is a result:
    # listed with where and why (the law on the estimate, or the law reading the truth from the
    # same start), counted as broken and not as diverged, left out of the averages, and the
    # filter not called consistent. Here run 1's estimate-fed loop and run 2's truth-fed loop
    # are made to break (the bookkeeping); a real breach is the TetherBroke test below.
    from tethercontrol.app.cli import _failed_line
    from tethercontrol.errors import TetherBroke
    from tethercontrol.runs import montecarlo

    real = montecarlo.simulate
    state = {}

    def breaking(system, *, estimator=None, **kw):
        run = state["run"] = state.get("run", -1) + (estimator is not None)
        if (run, estimator is not None) in ((1, True), (2, False)):
            raise TetherBroke(0, 0.5, 0.012, 0.01)
        return real(system, estimator=estimator, **kw)

    monkeypatch.setattr(montecarlo, "simulate", breaking)
    s, runs = run_montecarlo("paper-100km-two", "lqr-reel-rate", "ekf", runs=4, orbits=0.01,
                             seed=0, workers=1)
    assert [(f["index"], f["kind"]) for f in s["failed_runs"]] == [
        (1, "tether broke"), (2, "tether broke, truth-fed")]
    assert s["failed_runs"][0]["theta"] == 0.5 and "breaking strain 0.01" in s["failed_runs"][0]["reason"]
    assert s["broken_runs"] == 2 and s["diverged_runs"] == 0 and s["averaged_runs"] == 2
    assert not s["nees"]["consistent"]
    line = _failed_line(s)
    assert "2 of them stopped" in line and "the law on the estimate broke a tether (run 1 at" in line
    assert "the law reading the truth broke a tether (run 2 at" in line


def test_a_tether_past_its_breaking_strain_raises_tetherbroke():
    # paper-1km-two from the paper's start (alpha' = gamma' = 0.1): the load moves to one tether
    # within 0.003 orbit and its strain passes 1.5e-5 (the largest over 0.3 orbit is 1.76e-5,
    # measured; the static strain about 8e-6). The error says which tether, where, and crosses
    # from a worker process intact
    import pickle

    with pytest.raises(tc.TetherBroke) as info:
        tc.simulate(tc.load_case("paper-1km-two", ["tether.breaking_strain=1.5e-5"]), 0.3)
    e = info.value
    assert isinstance(e, tc.SimulationError) and e.limit == 1.5e-5 and e.strain >= 1.5e-5
    assert e.theta < 0.003 * 2 * np.pi and f"tether {e.tether + 1} exceeds" in str(e)
    back = pickle.loads(pickle.dumps(e))
    assert isinstance(back, tc.TetherBroke) and str(back) == str(e) and back.theta == e.theta
