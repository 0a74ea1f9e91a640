"""Feedback laws: design files, linear designs, and the nonlinear sampled-data closed loop."""

import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.design.files import designs, load_design
from tethercontrol.design.laws import bind_design

LAWS = ["onoff", "rate-damping", "lqr-tension", "lqr-reel-rate"]
# Pitch amplitude reduction at 1 km stated in the study_controllers note: first orbit's max |alpha| over the
# third orbit's, in the nonlinear closed loop from the paper's initial state.
CLAIMED_FACTOR = {"onoff": 5.0, "rate-damping": 20.0, "lqr-tension": 20.0, "lqr-reel-rate": 20.0}



@pytest.fixture(scope="module")
def runs_1km():
    return {law: tc.simulate(tc.case("paper-1km-two"), orbits=3.0, controller=law) for law in LAWS}


def amplitude_per_orbit(r):
    o = r.theta / (2 * math.pi)
    return [float(np.max(np.abs(r.alpha_rad[(o >= k) & (o < k + 1)]))) for k in range(int(o[-1]))]


def test_shipped_designs_are_found_by_name():
    # the fixed-length laws, the two that follow a program (tests/test_retrieval.py) and the
    # model-predictive ones (tests/test_mpc.py)
    assert sorted(designs()) == sorted(LAWS + ["retrieval-lqr", "rupp", "mpc-tension",
                                               "mpc-reel-rate"])
    for name in LAWS:
        d = load_design(name)
        assert d.law == name and d.sample_period_s == 1.0


@pytest.mark.parametrize("law", LAWS)
def test_nonlinear_closed_loop_damps_pitch_at_1km(law, runs_1km):
    amp = amplitude_per_orbit(runs_1km[law])
    assert amp[0] / amp[2] >= CLAIMED_FACTOR[law]


@pytest.mark.parametrize("law", LAWS)
def test_actuator_limits_are_respected(law, runs_1km):
    r = runs_1km[law]
    act = load_design(law).actuator
    if act.kind == "tension":
        assert r.tension_n.min() >= 0.0 and r.tension_n.max() <= act.tension_max_n
        assert len(r.events) == 0  # a tension servo never goes slack
    else:
        for j in (1, 2):
            rate = r.extra[f"reel_rate_{j}_m_s"]
            assert np.max(np.abs(rate)) <= act.reel_rate_max_m_s * (1 + 1e-12)
            accel = np.abs(np.diff(rate)) / np.diff(r.time_s)
            assert np.max(accel) <= act.reel_accel_max_m_s2 * (1 + 1e-9)
        assert r.tension_n.min() >= 0.0


def test_onoff_switching_is_bounded_and_follows_eq18(runs_1km):
    r = runs_1km["onoff"]
    n_orbits = 3.0
    # with the hysteresis band and the dwell time: no more than 4 switches per pitch period
    # (two at each reversal of alpha' while it sits at the band), far below one per sample
    assert 0 < r.controller["switches"] <= 4 * 1.8 * n_orbits
    state = r.extra["switch_state"]
    t1, t2 = r.tension_n[:, 0], r.tension_n[:, 1]
    # Eq. (18): the loaded tether carries everything, the other nothing
    assert np.all(t2[state == 1] == 0.0) and np.all(t1[state == 2] == 0.0)
    # and the loaded one is tether 1 while alpha' is clearly positive
    clear = np.abs(r.alpha_dtheta) > 2 * 0.002
    assert np.all(state[clear & (r.alpha_dtheta > 0)] == 1)


def test_history_columns_of_a_closed_loop_run(runs_1km, tmp_path):
    r = runs_1km["lqr-reel-rate"]
    cols = list(r.columns())
    for name in ("reel_rate_cmd_1_m_s", "reel_rate_1_m_s", "reel_rate_cmd_2_m_s", "reel_rate_2_m_s"):
        assert name in cols
    assert "tension_cmd_1_n" in runs_1km["onoff"].columns()
    assert "switch_state" in runs_1km["onoff"].columns()
    s = r.summary()
    assert s["controller"]["law"] == "lqr-reel-rate" and len(s["controller"]["reel_travel_m"]) == 2


def _write(tmp_path, text):
    p = tmp_path / "d.toml"
    p.write_text(text)
    return p


GOOD = """
law = "onoff"
sample_period_s = 1.0
[actuator]
kind = "tension"
tension_max_n = 10.0
lag_s = 0.0
[parameters]
hysteresis_dtheta = 0.002
min_dwell_s = 10.0
length_frequency = 3.0
length_damping_ratio = 0.7
"""


@pytest.mark.parametrize(
    "old, new, fragment",
    [
        ("lag_s = 0.0", "lag_s = 0.0\ncolour = 1", "unknown key actuator.colour"),
        ("tension_max_n = 10.0", "tension_max_n = -10.0", r"actuator.tension_max_n must be in \(0, inf\) N"),
        ("lag_s = 0.0", "lag_s = -1.0", r"actuator.lag_s must be in \[0, inf\) s"),
        ('law = "onoff"', 'law = "bang"', "law must be one of"),
        ('kind = "tension"', 'kind = "reel-rate"', "drives tension actuators"),
        ("min_dwell_s = 10.0\n", "", "needs parameters.min_dwell_s"),
        ("min_dwell_s = 10.0", "min_dwell_s = true", "parameters.min_dwell_s must be a number"),
        ("sample_period_s = 1.0", "sample_period_s = -1.0",
         r"sample_period_s must be 0 or in \[0.001, 86400\) s"),
        ("hysteresis_dtheta = 0.002", "hysteresis = 0.002", "unknown key parameters.hysteresis"),
        ('law = "onoff"', 'law = "onoff"\ngain = 3', "unknown key 'gain'"),
    ],
)
def test_bad_design_files_are_refused(tmp_path, old, new, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        load_design(_write(tmp_path, GOOD.replace(old, new)))


def test_unstable_gain_is_refused(tmp_path):
    text = (GOOD.replace('law = "onoff"', 'law = "rate-damping"')
            .replace("hysteresis_dtheta = 0.002\nmin_dwell_s = 10.0\n", "pitch_damping_ratio = 500.0\n"))
    d = load_design(_write(tmp_path, text))
    with pytest.raises(ConfigurationError, match="unstable closed loop"):
        bind_design(d, tc.case("paper-1km-two"))


def test_tension_limit_below_the_static_tension_is_refused(tmp_path):
    d = load_design(_write(tmp_path, GOOD))  # tension_max_n = 10 N
    bind_design(d, tc.case("paper-1km-two"))  # 0.63 N: fine
    with pytest.raises(ConfigurationError, match="below the 62.7. N"):
        bind_design(d, tc.case("paper-100km-two"))


def test_controllers_need_a_constant_length_case():
    with pytest.raises(ConfigurationError, match="fixed-length equilibrium"):
        bind_design(load_design("onoff"), tc.case("paper-retrieval-1km-two"))


def test_continuous_time_law_matches_the_fast_sampled_one(tmp_path, runs_1km, continuous_design_text):
    # a continuous LQR (control.lqr, evaluated in the right-hand side) against the 1 Hz dlqr:
    # 1 s is 1/170 of the closed-loop pitch period, so the two must nearly coincide. A zero-order
    # hold of period T delays the command by T/2: a phase of pi T / P = 2 % of the pitch swing
    # at most, which bounds their difference over the whole run (measured: 0.8 %, in the first
    # orbit), and each orbit's largest swing to a few tenths of that (measured: 0.2 %)
    r = tc.simulate(tc.case("paper-1km-two"), orbits=3.0, controller=_write(tmp_path, continuous_design_text))
    d = runs_1km["lqr-tension"]
    assert r.controller["sample_period_s"] == 0.0 and r.method == "scipy"
    a_c, a_d = amplitude_per_orbit(r), amplitude_per_orbit(d)
    assert a_c[0] / a_c[2] >= CLAIMED_FACTOR["lqr-tension"]
    np.testing.assert_allclose(a_c, a_d, rtol=0.02)
    assert np.max(np.abs(r.alpha_rad - d.alpha_rad)) <= 0.02 * np.max(np.abs(d.alpha_rad))
    assert r.tension_n.min() >= 0.0


def test_continuous_time_refusals(tmp_path, continuous_design_text):
    with pytest.raises(ConfigurationError, match="cannot model an actuator lag"):
        load_design(_write(tmp_path, continuous_design_text.replace("lag_s = 0.0", "lag_s = 2.0")))
    with pytest.raises(ConfigurationError, match="needs sample_period_s > 0"):
        load_design(_write(tmp_path, GOOD.replace("sample_period_s = 1.0", "sample_period_s = 0.0")))


@pytest.mark.parametrize("case, orbits", [("paper-1km-two", 1.0), ("four-tether-1km", 0.5)])
def test_the_compiled_onoff_law_is_the_python_one(case, orbits):
    # tethercontrol.loop.law_kernel.onoff_law against OnOffController.command in the Python
    # loop: the same comparisons and sums in the same order (no dot product), so the same run
    # to the bit, switch for switch
    py, co = [tc.simulate(tc.case(case), orbits, controller="onoff", loop=loop,
                          points_per_orbit=400) for loop in ("python", "compiled")]
    assert (py.controller["loop"], co.controller["loop"]) == ("python", "compiled")
    assert py.controller["switches"] == co.controller["switches"] >= 2
    np.testing.assert_array_equal(co.state, py.state)
    for key in py.extra:
        np.testing.assert_array_equal(co.extra[key], py.extra[key], err_msg=key)


def test_the_compiled_onoff_law_on_the_ekf_is_the_python_loop():
    # onoff on tension servos reads the EKF's estimate (the encoders' update): compiled against
    # the Python loop around filterpy, to the round-off the estimate carries (test_ekfloop)
    py, co = [tc.simulate(tc.case("paper-1km-two"), 0.2, controller="onoff", estimator="ekf",
                          loop=loop, seed=2, points_per_orbit=400)
              for loop in ("python", "compiled")]
    assert (py.controller["loop"], co.controller["loop"]) == ("python", "compiled")
    assert py.controller["switches"] == co.controller["switches"]
    np.testing.assert_array_equal(co.extra["switch_state"], py.extra["switch_state"])
    np.testing.assert_allclose(co.alpha_rad, py.alpha_rad, rtol=0, atol=1e-10)
    np.testing.assert_allclose(co.extra["alpha_est_rad"], py.extra["alpha_est_rad"], rtol=0,
                               atol=1e-9)
