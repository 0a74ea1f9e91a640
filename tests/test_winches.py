"""Winches: the drum and its speed loop in the core, the limit of an infinitely fast winch, the
linear models with the drums, the presets and what is refused."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from conftest import assert_linear_model, input_slope, on_winches, state_slope

import tethercontrol as tc
from tethercontrol.errors import ConfigurationError
from tethercontrol.model import massless
from tethercontrol.problem.build import build_problem
from tethercontrol.problem.case_keys import CASE_KEYS
from tethercontrol.problem.faults import Fault
from tethercontrol.problem.winches import Winch


def test_a_faster_winch_gives_back_the_ideal_reel():
    # lqr-reel-rate, 1 orbit at 1 km: the speed loop's tracking error falls as its bandwidth
    # grows, and the run approaches the ideal reel's as 1 / bandwidth^2 (measured: 7e-5, 6e-6,
    # 4.5e-7 rad at 0.5, 2 and 8 Hz)
    ideal = tc.simulate(tc.case("paper-1km-two"), 1.0, controller="lqr-reel-rate",
                        points_per_orbit=300)
    err = []
    for bw in (0.5, 2.0, 8.0):
        r = tc.simulate(on_winches(bandwidth_hz=bw), 1.0, controller="lqr-reel-rate",
                        points_per_orbit=300)
        err.append(float(np.max(np.abs(r.alpha_rad - ideal.alpha_rad))))
    assert err[0] > 8 * err[1] > 64 * err[2] > 0.0
    assert err[2] < 1e-6


def test_a_winch_holds_its_tether_in_open_loop():
    # no command: the speed loop holds the drum at rest against the tension's changes (its
    # integral starts holding the initial tension), so the length moves by what the drum gives
    s = on_winches()
    r = tc.simulate(s, 0.5, points_per_orbit=200)
    cols = r.columns()
    assert np.max(np.abs(r.unstretched_length_m - 1000.0)) < 5e-3
    assert np.max(np.abs(cols["drum_rate_1_rad_s"])) < 5e-3  # (0.5 mm/s at most)
    # the drum's rate is the unstretched length's rate over the radius (finely sampled: the
    # speed loop settles within a second)
    f = tc.simulate(s, 0.02, points_per_orbit=200000)
    rate = np.gradient(f.unstretched_length_m[:, 0], f.time_s) / 0.1
    drum = f.columns()["drum_rate_1_rad_s"]
    np.testing.assert_allclose(rate[2:-2], drum[2:-2], rtol=0, atol=1e-3 * np.abs(drum).max())


def _rest_state(s, prob, eq):
    lam = np.array([prob.scaling.force(t) for t in eq.tensions_n])
    return np.concatenate([eq.state, np.zeros(s.n_tethers), -lam / prob.model["w_ki"]])


@pytest.mark.parametrize("inputs", ["reel-speed", "winch-torque"])
def test_the_winch_linear_models_are_the_slope_of_the_right_hand_side(inputs):
    s = on_winches()
    eq = tc.equilibrium(s)
    lin = tc.linearize(s, eq, inputs=inputs)
    prob = build_problem(s)
    model = prob.model.copy()
    if inputs == "winch-torque":  # (the motor's pull the input: no speed loop around it)
        model["w_kp"] = model["w_ki"] = 0.0
    y = _rest_state(s, prob, eq)
    n = s.n_tethers
    keep = y.size if inputs == "reel-speed" else 6 + 2 * n

    def f(yy, u):
        out, act = np.empty(y.size), prob.act.copy()
        if inputs == "reel-speed":
            act[:, 0] = u
        massless.state_derivative(0.0, yy, out, model, act)
        if inputs == "winch-torque":
            out[6 + n:6 + 2 * n] -= u / model["w_mass"]
        return out[:keep]

    A = state_slope(lambda yy: f(yy, 0.0), y, range(keep))
    B = input_slope(lambda u: f(y, u), n, 1e-7)
    assert_linear_model(lin, A, B, eq, atol=1e-10)
    assert lin.state_labels[6 + n:6 + 2 * n] == [f"drum_rate_{j}" for j in (1, 2)]
    si = tc.linearize(s, eq, inputs=inputs, units="si")
    assert si.input_labels == ([f"reel_speed_cmd_{j}_m_s" for j in (1, 2)] if inputs == "reel-speed"
                               else [f"winch_torque_{j}_n_m" for j in (1, 2)])
    # modes and an LQR on it: python-control's own objects
    assert [m.name for m in tc.modes(s, eq, inputs=inputs)][:2] in (["roll", "pitch"],
                                                                     ["pitch", "roll"])


def test_the_speed_loop_model_approaches_the_reel_model_as_it_gets_faster():
    # the drum's modes leave for high frequency and the rest are the reel-rate model's
    s = on_winches(bandwidth_hz=50.0)
    eq = tc.equilibrium(s)
    ev = np.linalg.eigvals(tc.linearize(s, eq, inputs="reel-speed").A)
    ref = np.linalg.eigvals(tc.linearize(tc.case("paper-1km-two"), tc.equilibrium(
        tc.case("paper-1km-two")), inputs="reel-rate").A)
    pitch = ev[np.argmin(np.abs(ev - ref[np.argmin(np.abs(ref.imag - 3.37))]))]
    assert abs(pitch - ref[np.argmin(np.abs(ref.imag - 3.37))]) < 1e-3


def test_the_winch_presets_run_under_the_reel_law():
    s = tc.case("winch-100km-two")
    assert s.has_mass and [w.tether for w in s.winches] == [1, 2]
    r = tc.simulate(s, 0.2, controller="lqr-reel-rate", points_per_orbit=200)
    assert r.success and "drum_rate_2_rad_s" in r.columns()
    assert tc.case("winch-1km-two").tethers[0].beads == 8


def test_a_cut_tether_leaves_its_drum():
    # cut off its drum, tether 1 keeps its length (the drum spins down on its own), and the law
    # bound again to tether 2 runs on through its winch
    s = on_winches().replace(faults=(Fault("tether-cut", 1, at_orbits=0.2),))
    r = tc.simulate(s, 0.5, controller="lqr-reel-rate", points_per_orbit=200)
    after = r.theta > r.faults[0]["theta"]
    l0 = r.unstretched_length_m[after, 0]
    assert r.faults[0]["tether"] == 1 and np.ptp(l0) == 0.0
    assert np.ptp(r.unstretched_length_m[after, 1]) > 1e-3  # (tether 2 still reeled)


def test_the_speed_loop_holds_its_speed_limit():
    # deployment at K = -0.2 from 1 km asks for about 0.24 m/s; a drum held to 0.05 m/s pays
    # out at that speed instead (the loop's command clamped), so the run deploys less
    s = tc.case("deployment-1km-two")
    slow = s.replace(winches=tuple(Winch(j + 1, speed_max_m_s=0.05) for j in range(2)))
    r = tc.simulate(slow, 0.1, points_per_orbit=2000)
    ideal = tc.simulate(s, 0.1, points_per_orbit=2000)
    speed = np.abs(r.columns()["drum_rate_1_rad_s"]) * 0.1
    # (at the limit but for the PI loop's overshoot on a change, under 15 %)
    assert np.median(speed) == pytest.approx(0.05, rel=1e-3) and np.max(speed) < 0.05 * 1.15
    assert r.unstretched_length_m[-1, 0] < ideal.unstretched_length_m[-1, 0] - 1.0


@pytest.mark.parametrize("change, message", [
    (dict(inertia_kg_m2=-1.0), r"winch.1.inertia_kg_m2 must be in \(0, 1e\+06\] kg m\^2, got -1.0"),
    (dict(drum_radius_m=0.0), r"winch.1.drum_radius_m must be in \(0, 5\] m, got 0.0"),
    (dict(bandwidth_hz=0.0), r"winch.1.bandwidth_hz must be in \(0, 100\] Hz"),
    (dict(torque_max_n_m=1e-3), r"winch.1.torque_max_n_m = 0.001 N m is below the tether's "
                                r"static tension times the drum radius"),
])
def test_bad_winches_are_refused_naming_the_key(change, message):
    with pytest.raises(ConfigurationError, match=message):
        build_problem(on_winches(**change))


def test_what_a_winch_cannot_run_with_is_refused():
    s = tc.case("paper-1km-two")
    with pytest.raises(ConfigurationError, match=r"winch.tether must be in \[1, 2\]"):
        s.replace(winches=(Winch(3),))
    with pytest.raises(ConfigurationError, match="tether 1 is on two winches"):
        s.replace(winches=(Winch(1), Winch(1)))
    with pytest.raises(ConfigurationError, match="tether 2 is on two winches"):
        s.replace(winches=(Winch(1, shared_with=(2,)), Winch(2)))
    damped = s.replace(tethers=(s.tethers[0], dataclasses.replace(s.tethers[1], damping_s=5.0)))
    for winches in ((Winch(2),), (Winch(1, shared_with=(2,)),)):
        with pytest.raises(ConfigurationError, match=r"tether.2.damping_s > 0 with a \[\[winch\]\]"):
            damped.replace(winches=winches)
    half = s.replace(winches=(Winch(1),))
    with pytest.raises(ConfigurationError, match="needs every tether on a winch; tether 2 has none"):
        tc.linearize(half, tc.equilibrium(half), inputs="reel-speed")
    data = {"tether": 1, "inertia": 0.1}
    from tethercontrol.problem.winches import winch_from_table
    with pytest.raises(ConfigurationError, match="unknown key winch.1.inertia"):
        winch_from_table(data, 1)
    with pytest.raises(ConfigurationError, match=r"\[winch.1\] needs winch.1.tether"):
        winch_from_table({}, 1)


WINCH_RANGED = [k for k in CASE_KEYS["winch"] if k.name != "tether" and k.kind == "number"]


@pytest.mark.parametrize("k", WINCH_RANGED, ids=[k.name for k in WINCH_RANGED])
def test_every_winch_key_refuses_a_value_just_outside_its_range(k):
    # the table the file-format docs show is the one the validator applies
    outside = []
    if k.low is not None:
        outside.append(k.low if k.low_open else k.low - max(1e-6 * abs(k.low), 1e-9))
    if k.high is not None:
        outside.append(k.high if k.high_open else k.high + max(1e-6 * abs(k.high), 1e-9))
    for value in outside:
        with pytest.raises(ConfigurationError, match=re.escape(f"winch.1.{k.name} must be in "
                                                               f"{k.allowed()}")):
            Winch(1, **{k.name: value})


def test_the_ekf_on_a_case_with_winches():
    # the estimator's model is the ideal reel's, and the lengths it reads are the plant's, which
    # follow the drums. At 100 km the estimate is as good as on ideal reels; at 1 km, where the
    # static stretch is 8 mm, the drum's lag behind the command is a large tension error and the
    # divergence watch flags the filter (measured: RMS pitch error 1.1e-4 rad at 100 km with and
    # without winches; 1.3e-4 rad at 1 km, against 6.5e-6 on ideal reels)
    far = tc.simulate(on_winches("paper-100km-two"), 0.5, controller="lqr-reel-rate",
                      estimator="ekf", points_per_orbit=200)
    ideal = tc.simulate(tc.case("paper-100km-two"), 0.5, controller="lqr-reel-rate",
                        estimator="ekf", points_per_orbit=200)
    assert far.controller["loop"] == "compiled" and not far.estimator["diverged"]
    assert far.estimator["rms_alpha_error_rad"] < 1.1 * ideal.estimator["rms_alpha_error_rad"]
    near = tc.simulate(on_winches(), 0.3, controller="lqr-reel-rate", estimator="ekf",
                       points_per_orbit=200)
    assert near.estimator["diverged"]
