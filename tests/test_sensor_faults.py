"""Sensor faults: the schedule (estimator file, command line), the faulty readings, the watch that
finds a faulty sensor from its innovations and leaves it out, and the loop through them."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pytest
from scipy.stats import chi2

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.app.cli import main
from tethercontrol.design.files import estimator_from_dict, load_estimator
from tethercontrol.estimation import isolation
from tethercontrol.problem.casefile import system_from_dict
from tethercontrol.problem.faults import SensorFault, parse_fault

EKF = load_estimator("ekf")
STUCK = SensorFault("sensor-stuck", 1, at_orbits=0.5)


def _with(design, *faults, **isolation_keys):
    return dataclasses.replace(design, faults=tuple(faults),
                               isolation={**design.isolation, **isolation_keys})


def _estimator_data(**extra):
    import tomllib
    from importlib import resources

    text = (resources.files("tethercontrol.controllers") / "ekf.toml").read_text()
    return {**tomllib.loads(text), **extra}


# ------------------------------------------------------------------------------- the schedule

def test_the_command_line_grammar_gives_each_kind_its_fields():
    assert parse_fault("sensor-stuck:1@0.5") == STUCK
    assert parse_fault("sensor-bias:2@0.5-1.5=-0.05") == SensorFault(
        "sensor-bias", 2, at_orbits=0.5, until_orbits=1.5, value=-0.05)
    assert parse_fault("sensor-noise:1@100s-200s=3") == SensorFault(
        "sensor-noise", 1, at_time_s=100.0, until_time_s=200.0, value=3.0)
    assert parse_fault("sensor-dropout:1@1e-1-0.2").until_orbits == 0.2
    for spec in ("sensor-bias:2@0.5-1.5=-0.05", "sensor-noise:1@100s-200s=3", "sensor-stuck:1@0.5"):
        assert parse_fault(spec).describe() == spec  # (the summary names it as it was given)
    rate = 1e-3
    assert STUCK.span(rate, 20.0) == (math.pi, 20.0)  # (no end: the run's)
    assert parse_fault("sensor-noise:1@100s-200s=3").span(rate, 20.0) == pytest.approx((0.1, 0.2))


@pytest.mark.parametrize("spec, fragment", [
    ("sensor-bias:1@0.5", r"needs fault.value \(the bias \[N\]\)"),
    ("sensor-bias:1@0.5=0", "fault.value of a sensor-bias must be nonzero"),
    ("sensor-noise:1@0.5=-2", r"must be > 0, got -2"),
    ("sensor-stuck:1@0.5=3", "a sensor-stuck fault takes no fault.value, got 3"),
    ("sensor-dropout:0@0.5", r"fault.sensor must be a whole number in \[1, 100\], got 0"),
    ("tether-cut:1@0.5-0.7", "a tether-cut has no end and no value"),
    ("sensor-stuck:1", "KIND:SENSOR@ORBITS"),
    ("sensor-jam:1@0.5", "fault.kind must be one of tether-cut, sensor-stuck"),
])
def test_bad_sensor_faults_are_refused_naming_the_key(spec, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        parse_fault(spec)


def test_an_estimator_file_schedules_its_sensors_faults_and_the_watch():
    d = estimator_from_dict(_estimator_data(
        fault=[{"kind": "sensor-bias", "sensor": 2, "at_time_s": 60.0, "value": 0.05}],
        isolation={"window_samples": 20}))
    assert d.faults == (SensorFault("sensor-bias", 2, at_time_s=60.0, value=0.05),)
    assert d.isolation == {"enabled": True, "window_samples": 20, "false_alarm_probability": 1e-6}
    assert EKF.isolation["enabled"] and EKF.faults == ()  # (the shipped file: on, no faults)


@pytest.mark.parametrize("extra, fragment", [
    (dict(fault=[{"kind": "tether-cut", "tether": 1, "at_orbits": 0.5}]),
     "is the plant's fault: it goes in the case file"),
    (dict(fault={"kind": "sensor-stuck", "sensor": 1, "at_orbits": 0.5}), "must be tables"),
    (dict(fault=[{"kind": "sensor-stuck", "sensor": 1}]), "exactly one of fault.1.at_orbits"),
    (dict(fault=[{"kind": "sensor-stuck", "sensor": 1, "at_orbits": 0.1},
                 {"kind": "sensor-bias", "sensor": 2, "at_orbits": 0.1}]),
     r"needs fault.2.value \(the bias \[N\]\)"),
    (dict(isolation={"window_samples": 5}), r"isolation.window_samples must be a whole number "
     r"in \[10, 10000\] samples, got 5"),
    (dict(isolation={"false_alarm_probability": 0.5}), r"isolation.false_alarm_probability must "
     r"be in \(0, 0.01\], got 0.5"),
    (dict(isolation={"window": 30}), "unknown key isolation.window"),
])
def test_bad_estimator_fault_tables_are_refused(extra, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        estimator_from_dict(_estimator_data(**extra))


def test_a_case_file_refuses_a_sensors_fault_and_says_where_it_goes():
    import tomllib
    from importlib import resources

    data = tomllib.loads((resources.files("tethercontrol.problem.presets")
                          / "paper-1km-two.toml").read_text())
    data["fault"] = [{"kind": "sensor-stuck", "sensor": 1, "at_orbits": 0.5}]
    with pytest.raises(ConfigurationError, match="goes in the estimator file's"):
        system_from_dict(data)


@pytest.mark.parametrize("fault, fragment", [
    (SensorFault("sensor-stuck", 3, at_orbits=0.5), r"fault.sensor must be in \[1, 2\]"),
    (SensorFault("sensor-stuck", 1, at_orbits=1.5),
     r"fault.at_orbits of sensor-stuck:1@1.5 must be before the run's end \(1 orbits, .* s\), "
     "got 1.5"),
    (SensorFault("sensor-dropout", 1, at_orbits=0.5, until_orbits=0.4),
     r"fault.until_orbits of sensor-dropout:1@0.5-0.4 must be after fault.at_orbits \(0.5\), "
     "got 0.4"),
])
def test_a_fault_the_run_cannot_have_is_refused(fault, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        tc.simulate(tc.case("paper-1km-two"), 1.0, estimator=_with(EKF, fault))


# ----------------------------------------------------------------------------- the readings

def _readings(faults, thetas, lam=(1.0, 2.0), sigma=0.1, quant=0.0):
    """The readings of two sensors at ``thetas`` with unit noise draws 0.5 and -1."""
    table = np.array(faults, float).reshape(len(faults), 5)
    held = np.full(2, np.nan)
    out = []
    for k, th in enumerate(thetas):
        z = np.empty(2)
        isolation.tension_readings(th, np.array(lam) + 0.01 * k, np.array([0.5, -1.0]), 0.02,
                                   sigma, quant, table, held, z)
        out.append(z)
    return np.array(out)


def test_each_fault_acts_on_its_sensor_in_its_span_only():
    th = [0.0, 1.0, 2.0, 3.0]
    clean = _readings([], th)
    # by hand: truth + bias + sigma * noise
    assert clean[:, 0] == pytest.approx([1.0 + 0.01 * k + 0.02 + 0.05 for k in range(4)], abs=1e-15)
    stuck = _readings([(isolation.STUCK, 0, 1.5, 9.0, 0.0)], th)
    assert list(stuck[:, 0]) == [clean[0, 0], clean[1, 0], clean[1, 0], clean[1, 0]]
    assert np.array_equal(stuck[:, 1], clean[:, 1])  # (the other sensor reads as without)
    bias = _readings([(isolation.BIAS, 1, 1.0, 3.0, 0.3)], th)
    assert bias[:, 1] - clean[:, 1] == pytest.approx([0.0, 0.3, 0.3, 0.0], abs=1e-15)
    noise = _readings([(isolation.NOISE, 0, 0.0, 2.0, 4.0)], th)
    assert noise[:, 0] - clean[:, 0] == pytest.approx([0.15, 0.15, 0.0, 0.0], abs=1e-15)
    drop = _readings([(isolation.DROPOUT, 0, 1.0, 2.0, 0.0)], th)
    assert np.isnan(drop[1, 0]) and not np.isnan(drop[[0, 2, 3], 0]).any()
    quantized = _readings([], th, quant=0.25)
    assert quantized[0] == pytest.approx([1.0, 2.0])  # 1.07 -> 1.0; 2 + 0.02 - 0.1 = 1.92 -> 2.0


def test_a_sound_sensor_reads_to_the_bit_what_it_read_without_the_table():
    th = np.linspace(0.0, 5.0, 11)
    a = _readings([], th, quant=0.01)
    b = _readings([(isolation.BIAS, 1, 100.0, 200.0, 1.0), (isolation.NOISE, 1, 9.0, 10.0, 2.0)],
                  th, quant=0.01)
    assert np.array_equal(a, b)


# -------------------------------------------------------------------------------- the watch

def _watch(u, window=30, p=1e-6, flags_out=False):
    """Run the watch on normalized innovations ``u`` (samples x n, NaN: no reading)."""
    n = u.shape[1]
    iso = isolation.Isolation({"enabled": True, "window_samples": window,
                               "false_alarm_probability": p}, n)
    act = np.zeros((n, 8))
    flags = []
    for row in u:
        zf, zl = np.empty(n), np.empty(n)
        isolation.screen(row, np.zeros(n), np.ones(n), act, iso.watch, iso.iso, zf, zl)
        flags.append(iso.flags(row))
    return np.array(flags), iso


def test_the_thresholds_are_chi_square_quantiles():
    iso = isolation.Isolation({"enabled": True, "window_samples": 30,
                               "false_alarm_probability": 1e-6}, 2)
    assert iso.iso[1] == pytest.approx(chi2.ppf(1 - 1e-6, 30) / 30)
    assert iso.iso[2] == pytest.approx(chi2.ppf(1e-6, 29) / 29)
    off = isolation.Isolation({"enabled": False, "window_samples": 30,
                               "false_alarm_probability": 1e-6}, 2)
    assert off.iso[0] == 0.0


def test_a_sound_sensors_blocks_fail_at_the_rate_the_probability_says():
    # For white unit innovations the block's sum of r^2 is chi2(w) and (w-1) times its sample
    # variance chi2(w-1), independent of the mean (Cochran): each test fails with probability
    # p, a block with 2p - p^2. 20000 blocks at p = 0.01: 0.0199, binomial sd 0.001.
    rng = np.random.default_rng(3)
    w, blocks, p = 20, 20000, 0.01
    u = rng.standard_normal((w * blocks, 1))
    iso = isolation.Isolation({"enabled": True, "window_samples": w,
                               "false_alarm_probability": p}, 1)
    fails = 0
    for b in range(blocks):
        row = np.zeros(isolation.N_WATCH)
        x = u[b * w:(b + 1) * w, 0]
        row[isolation.W_SUM], row[isolation.W_SQ], row[isolation.W_COUNT] = x.sum(), (x * x).sum(), w
        fails += isolation._verdict(row, w, iso.iso[1], iso.iso[2]) == 0.0
    assert fails / blocks == pytest.approx(2 * p - p * p, abs=4 * math.sqrt(0.02 * 0.98 / blocks))


def test_the_watch_flags_the_one_sensor_that_fails_and_takes_it_back():
    rng = np.random.default_rng(1)
    u = rng.standard_normal((600, 2))
    u[200:400, 0] = 0.3  # stuck: no noise
    flags, _ = _watch(u)
    assert not flags[:200].any()
    assert flags[200 + 2 * 30 - 1, 0] == 1.0  # (by the end of the first whole block in it)
    assert flags[239:400, 0].all() and not flags[:, 1].any()  # (blocks of 30 from sample 0)
    assert not flags[400 + 2 * 30:, 0].any()  # (back after its first sound block)


def test_a_failure_of_every_sensor_at_once_is_the_filters_and_flags_none():
    rng = np.random.default_rng(2)
    u = rng.standard_normal((300, 2))
    u[100:, :] += 4.0  # both off: the filter has lost the truth, not a sensor
    flags, _ = _watch(u)
    assert not flags.any()
    one, _ = _watch(u[:, :1])  # one sensor: nothing to isolate it against
    assert not one.any()


def test_a_sensor_without_a_reading_is_no_partner_to_isolate_against():
    # sensor 2 drops out; sensor 1's innovations then fail: with no sound sensor reading beside
    # it, the failure cannot be told from the filter's, so sensor 1 is not flagged (the filter
    # keeps a reading)
    rng = np.random.default_rng(4)
    u = rng.standard_normal((300, 2))
    u[120:, 1] = np.nan
    u[150:, 0] += 5.0
    flags, _ = _watch(u)
    assert not flags[:120].any()
    assert flags[120:, 1].all() and not flags[:, 0].any()


def test_coarse_quantization_turns_the_too_steady_test_off():
    table = {"enabled": True, "window_samples": 30, "false_alarm_probability": 1e-6}
    assert isolation.Isolation(table, 2, coarse=True).iso[2] == 0.0
    assert isolation.Isolation(table, 2).iso[2] > 0.0


def test_a_missing_reading_is_left_out_and_the_law_gets_the_prediction():
    iso = isolation.Isolation({"enabled": True, "window_samples": 30,
                               "false_alarm_probability": 1e-6}, 2)
    z = np.array([np.nan, 0.7, 5.0])  # (a third entry: an encoder, copied)
    zf, zl = np.empty(3), np.empty(3)
    out = isolation.screen(z, np.array([0.4, 0.6]), np.array([1.0, 1.0]), np.zeros((2, 8)),
                           iso.watch, iso.iso, zf, zl)
    assert out == 1 and np.isnan(zf[0]) and zl[0] == 0.4
    assert list(zf[1:]) == [0.7, 5.0] and list(zl[1:]) == [0.7, 5.0]


# --------------------------------------------------------------------------------- the loop

@pytest.fixture(scope="module")
def fault_free():
    return tc.simulate(tc.case("paper-1km-two"), 2.0, controller="lqr-reel-rate", estimator=EKF)


def _last_orbit_swing(r):
    return float(np.ptp(r.alpha_rad[r.theta >= 2 * math.pi]))


@pytest.mark.xdist_group("sensor-faults")
def test_a_stuck_sensor_is_flagged_and_the_loop_holds(fault_free):
    # what the issue asks, measured: paper-1km-two, lqr-reel-rate with the EKF, sensor 1 stuck
    # from 0.5 orbit, 2 orbits
    r = tc.simulate(tc.case("paper-1km-two"), 2.0, controller="lqr-reel-rate",
                    estimator=_with(EKF, STUCK))
    assert not r.estimator["diverged"] and not fault_free.estimator["diverged"]
    rec = r.faults[0]
    assert rec["kind"] == "sensor-stuck" and rec["sensor"] == 1
    assert rec["flagged_theta"] is not None
    assert (rec["flagged_theta"] - rec["theta"]) / (2 * math.pi) <= 0.1
    assert rec["flagged_fraction"] > 0.95
    assert _last_orbit_swing(r) <= 1.5 * _last_orbit_swing(fault_free)
    assert fault_free.estimator["flagged_samples"] == [0, 0]
    assert not r.extra["sensor_2_flagged"].any()


@pytest.mark.xdist_group("sensor-faults")
@pytest.mark.parametrize("case", ["paper-1km-two", "paper-100km-two"])
def test_no_sound_sensor_is_flagged(case):
    # the watch's false alarms on the shipped filters, fault-free, from the paper's start
    for estimator in ("ekf", "ukf"):
        for seed in (1, 2, 3):
            r = tc.simulate(tc.case(case), 2.0, controller="lqr-reel-rate", estimator=estimator,
                            seed=seed, points_per_orbit=100)
            assert r.estimator["flagged_samples"] == [0, 0], (estimator, seed)


@pytest.mark.xdist_group("sensor-faults")
def test_without_the_watch_a_stuck_sensor_drags_the_estimate_off():
    # the same run with [isolation] enabled = false: the filter takes the stuck readings. The
    # EKF without fading is dragged off; the ekf's fading takes the stuck reading's excess for
    # its own error and widens its prior to follow it, until the estimate is lost
    from tethercontrol.errors import EstimateDiverged

    def run(design, watch):
        return tc.simulate(tc.case("paper-1km-two"), 1.2, controller="lqr-reel-rate",
                           estimator=_with(design, STUCK, enabled=watch))

    def err(r):
        late = r.theta >= 2 * math.pi
        return float(np.sqrt(np.mean((r.extra["alpha_est_rad"] - r.alpha_rad)[late] ** 2)))

    plain = load_estimator("ekf-plain")
    on, off = run(plain, True), run(plain, False)
    assert off.estimator["flagged_samples"] == [0, 0]
    assert err(off) > 5 * err(on)
    assert err(run(EKF, True)) < 1.5 * err(on)
    with pytest.raises(EstimateDiverged, match="propagation failed"):
        run(EKF, False)


@pytest.mark.xdist_group("sensor-faults")
@pytest.mark.parametrize("estimator, controller", [
    ("ekf", "lqr-reel-rate"), ("ukf", "lqr-reel-rate"), ("ekf", "lqr-tension")])
def test_the_compiled_loop_runs_the_faults_as_the_python_one(estimator, controller):
    faults = (SensorFault("sensor-stuck", 1, at_orbits=0.05),
              SensorFault("sensor-dropout", 2, at_orbits=0.1, until_orbits=0.12))
    design = _with(load_estimator(estimator), *faults)
    runs = [tc.simulate(tc.case("paper-1km-two"), 0.15, controller=controller, estimator=design,
                        loop=loop) for loop in ("compiled", "python")]
    a, b = runs
    assert a.controller["loop"] == "compiled" and b.controller["loop"] == "python"
    for j in (1, 2):
        assert np.array_equal(a.extra[f"sensor_{j}_flagged"], b.extra[f"sensor_{j}_flagged"])
    assert a.extra["sensor_1_flagged"].any() and a.extra["sensor_2_flagged"].any()
    np.testing.assert_allclose(a.extra["alpha_est_rad"], b.extra["alpha_est_rad"], rtol=0,
                               atol=1e-10)
    np.testing.assert_allclose(a.alpha_rad, b.alpha_rad, rtol=0, atol=1e-10)
    flag_events = [e for e in a.events if e["kind"].startswith("sensor")]
    assert flag_events == [e for e in b.events if e["kind"].startswith("sensor")]
    assert [(e["kind"], e["tether"]) for e in flag_events] == [
        ("sensor-flagged", 1), ("sensor-flagged", 2), ("sensor-restored", 2)]


@pytest.mark.xdist_group("sensor-faults")
def test_the_history_summary_and_events_record_the_faults(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["simulate", "paper-1km-two", "--orbits", "0.3", "--controller", "lqr-reel-rate",
                 "--estimator", "ekf", "--fault", "sensor-dropout:2@0.1-0.2",
                 "--fault", "sensor-bias:1@0.15=0.05", "--out", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    import csv

    with open(out / "history.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    t = np.array([float(r["time_s"]) for r in rows])
    drop = np.array([float(r["sensor_2_flagged"]) for r in rows])
    summary = json.loads((out / "summary.json").read_text())
    rate = tc.case("paper-1km-two").orbit.rate_rad_s
    span = (t >= 0.1 * 2 * math.pi / rate + 1.0) & (t < 0.2 * 2 * math.pi / rate)
    assert drop[span].all() and not drop[t < 0.1 * 2 * math.pi / rate].any()
    assert all(r["tension_meas_2_n"] == "" for r, s in zip(rows, span, strict=True) if s)
    kinds = [f["kind"] for f in summary["faults"]]
    assert kinds == ["sensor-dropout", "sensor-bias"]
    bias = summary["faults"][1]
    # sensor 1's bias cannot be told from the filter's error while sensor 2 gives no reading:
    # it is flagged within two blocks (60 s) of sensor 2's return at 0.2 orbit
    back_s = (0.2 - 0.15) * 2 * math.pi / rate
    assert bias["value"] == 0.05 and back_s < bias["flagged_after_s"] <= back_s + 60.0
    assert summary["estimator"]["flagged_samples"][0] > 0


def test_a_sensor_fault_without_an_estimator_is_refused_in_one_line(capsys, tmp_path):
    code = main(["simulate", "paper-1km-two", "--orbits", "0.2", "--fault", "sensor-stuck:1@0.1",
                 "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert re.search(r"a sensor fault needs an estimator \(--estimator NAME\)", err)


@pytest.mark.xdist_group("sensor-faults")
def test_both_loops_hold_the_fading_through_a_dropout_and_then_find_the_bias():
    # sensor 2 out from 0.1 to 0.2 orbit, sensor 1 biased by 0.05 N from 0.15: while sensor 2
    # gives no reading the ekf's fading waits in both loops (inflating then took the bias into
    # the estimate, and the watch never found it: measured before the fading waited); once
    # sensor 2 is back the watch flags sensor 1, at the same sample in both loops
    faults = (SensorFault("sensor-dropout", 2, at_orbits=0.1, until_orbits=0.2),
              SensorFault("sensor-bias", 1, at_orbits=0.15, value=0.05))
    design = _with(EKF, *faults)
    a, b = [tc.simulate(tc.case("paper-1km-two"), 0.3, controller="lqr-reel-rate",
                        estimator=design, loop=loop) for loop in ("compiled", "python")]
    assert a.controller["loop"] == "compiled" and b.controller["loop"] == "python"
    for r in (a, b):
        tr = r.estimator_trace
        o = tr["theta"] / (2 * math.pi)
        out = (o >= 0.1) & (o < 0.2)
        assert np.all(tr["inflation"][out] == 1.0)
        assert np.any(tr["inflation"][o >= 0.2] > 1.0)  # (it acts again on sensor 2's return)
        assert r.faults[1]["flagged_after_s"] is not None
    assert a.faults[1]["flagged_after_s"] == b.faults[1]["flagged_after_s"]
    np.testing.assert_array_equal(a.estimator_trace["inflation"] > 1,
                                  b.estimator_trace["inflation"] > 1)
    np.testing.assert_allclose(a.extra["alpha_est_rad"], b.extra["alpha_est_rad"], rtol=0,
                               atol=1e-10)
