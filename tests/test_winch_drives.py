"""Winch drives beyond one speed-controlled drum per tether: a drum shared by several tethers,
the motor's torque commanded directly, and an acceleration limit. Each is checked against a
formulation of its own (split drums, finite differences, the ideal servo as its limit, the
linear model's growth rate)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_linear_model, input_slope, on_winches, paper_transform, state_slope

import tethercontrol as tc
from tethercontrol.app.cli import main
from tethercontrol.errors import ConfigurationError
from tethercontrol.model import massless, tension
from tethercontrol.model.records import LAM_TARGET, U_REF, WINCH_DRIVE
from tethercontrol.problem.build import build_problem
from tethercontrol.problem.casefile import load_case, system_from_dict
from tethercontrol.problem.faults import Fault
from tethercontrol.problem.winches import Winch

ONE_KM = "paper-1km-two"


CONFIGS = {  # (the case, with its winches)
    "shared": lambda: tc.case(ONE_KM).replace(winches=(Winch(1, shared_with=(2,),
                                                             torque_max_n_m=20.0),)),
    "torque": lambda: on_winches(tc.case(ONE_KM), drive="torque"),
    "shared-reversed": lambda: tc.case(ONE_KM).replace(  # (the drum named by tether 2)
        winches=(Winch(2, shared_with=(1,), torque_max_n_m=20.0),)),
}


def _rest_state(s, prob, eq):
    """The equilibrium with each drum at rest and its integral holding its tethers' pull."""
    lam = np.array([prob.scaling.force(t) for t in eq.tensions_n])
    n = s.n_tethers
    xi = np.zeros(n)
    for w in s.winches:
        xi[w.tether - 1] = -sum(lam[t - 1] for t in w.tethers) / prob.model[w.tether - 1]["w_ki"]
    return np.concatenate([eq.state, np.zeros(n), xi]), lam


@pytest.mark.parametrize("config, inputs", [
    ("shared", "reel-speed"), ("shared", "winch-torque"), ("shared", "winch-tension"),
    ("torque", "winch-torque"), ("torque", "winch-tension"),
    ("shared-reversed", "reel-speed"), ("shared-reversed", "winch-tension")])
def test_the_linear_models_are_the_slope_of_the_right_hand_side(config, inputs):
    # tc.linearize (its own formulas, linear.winches) against central differences of the
    # compiled right-hand side (model.winch), in the drums' states the model keeps
    s = CONFIGS[config]()
    eq = tc.equilibrium(s)
    lin = tc.linearize(s, eq, inputs=inputs)
    prob = build_problem(s)
    n = s.n_tethers
    y, lam = _rest_state(s, prob, eq)
    model = prob.model.copy()
    if inputs == "winch-torque":  # (the motor's pull the input: nothing around it)
        model["w_kp"] = model["w_ki"] = 0.0
    firsts = sorted(w.tether - 1 for w in s.winches)
    base = 6 + n
    keep = list(range(base)) + [base + d for d in firsts]
    if lin.nstates > len(keep):
        keep += [base + n + d for d in firsts]
    drum_of = {t - 1: w.tether - 1 for w in s.winches for t in w.tethers}

    def f(yy, u):
        out, act = np.empty(y.size), prob.act.copy()
        if inputs == "reel-speed":  # (per drum: each of its tethers asks for the same speed)
            act[:, U_REF] = [u[firsts.index(drum_of[j])] for j in range(n)]
        elif inputs == "winch-tension":
            act[:, WINCH_DRIVE] = 1.0
            act[:, LAM_TARGET] = lam + u
        massless.state_derivative(0.0, yy, out, model, act)
        if inputs == "winch-torque":
            for d, j in enumerate(firsts):
                out[base + j] -= u[d] / model[j]["w_mass"]
        return out[keep]

    A = state_slope(lambda yy: f(yy, np.zeros(lin.ninputs)), y, keep)
    # (the drive's reference is a difference of lengths, which a smaller step loses)
    B = input_slope(lambda u: f(y, u), lin.ninputs, 1e-3 if inputs == "winch-tension" else 1e-7)
    assert_linear_model(lin, A, B, eq, atol=1e-9)
    # the tensions' slope (an undamped tether's does not take the drum's speed)
    act = prob.act.copy()
    C = state_slope(lambda yy: np.array([tension.tether_tension(0.0, yy, j, model, act)[0]
                                         for j in range(n)]), y, keep)
    np.testing.assert_allclose(C @ paper_transform(eq, len(keep)), lin.C[3:], rtol=1e-6,
                               atol=1e-9 * np.abs(lin.C[3:]).max())
    if config == "shared":  # (one drum, named by its first tether)
        assert [x for x in lin.state_labels if x.startswith("drum")] == ["drum_rate_1"]
        assert lin.ninputs == (2 if inputs == "winch-tension" else 1)


# --- a drum shared by several tethers


def _cross_track():
    """The 1 km pair with its attachments moved across the track (+-5 m along the orbit
    normal) and an in-plane start: mirror-symmetric about the orbit plane, so that both
    tethers carry the same tension at every instant."""
    s = tc.case(ONE_KM)
    tethers = tuple(dataclasses.replace(t, attachment_m=(5.0 if j == 0 else -5.0, 0.0, 0.0))
                    for j, t in enumerate(s.tethers))
    return s.replace(tethers=tethers, initial=dataclasses.replace(
        s.initial, gamma_dtheta=0.0, length_rate_m_s=0.05))


def test_a_shared_drum_is_two_half_drums_when_its_tethers_pull_alike():
    # a second formulation: with the tensions equal by symmetry, one drum of inertia J,
    # friction, brake and torque limit under both tethers moves as each of two drums with half
    # of each under one (the speed loop's gains scale with the inertia); measured 3e-9 m on
    # lengths that move 14 mm
    s = _cross_track()
    drum = dict(inertia_kg_m2=0.02, viscous_n_m_s=0.005, coulomb_n_m=0.01, brake_n_m=0.002,
                torque_max_n_m=10.0)
    half = {k: v / 2 for k, v in drum.items()}
    shared = tc.simulate(s.replace(winches=(Winch(1, shared_with=(2,), **drum),)), 0.5,
                         points_per_orbit=400)
    split = tc.simulate(s.replace(winches=(Winch(1, **half), Winch(2, **half))), 0.5,
                        points_per_orbit=400)
    c = shared.columns()
    np.testing.assert_array_equal(c["tension_1_n"], c["tension_2_n"])  # (the symmetry)
    assert np.ptp(shared.unstretched_length_m[:, 0]) > 0.01  # (the drum moves: 14 mm)
    np.testing.assert_allclose(shared.unstretched_length_m, split.unstretched_length_m,
                               rtol=0, atol=1e-8)
    np.testing.assert_allclose(shared.alpha_rad, split.alpha_rad, rtol=0, atol=1e-9)
    assert "drum_rate_2_rad_s" not in c  # (one drum, named by its first tether)
    np.testing.assert_allclose(c["drum_rate_1_rad_s"], split.columns()["drum_rate_1_rad_s"],
                               rtol=0, atol=1e-6 * np.abs(c["drum_rate_1_rad_s"]).max())


@pytest.mark.parametrize("loop, estimator", [("compiled", None), ("python", None),
                                             ("compiled", "ekf")])
def test_the_reel_travel_on_winches_is_what_the_drums_did(loop, estimator):
    # the summary's reel travel on winches is the lengths' (the drums'), not the commands': on
    # a shared drum the law asks its tethers for opposite rates, which neither gets
    s = tc.case(ONE_KM).replace(winches=(Winch(1, shared_with=(2,), torque_max_n_m=20.0),))
    r = tc.simulate(s, 0.1, controller="lqr-reel-rate", estimator=estimator, loop=loop,
                    points_per_orbit=4000)
    v = r.columns()["drum_rate_1_rad_s"] * 0.1  # [m/s] on the line
    paid = np.sum(0.5 * np.abs(v[1:] + v[:-1]) * np.diff(r.time_s))
    np.testing.assert_allclose(r.controller["reel_travel_m"], [paid, paid], rtol=2e-3)


def test_a_shared_drum_reels_its_tethers_together_under_a_law():
    # lqr-reel-rate asks the two tethers for opposite rates; the drum follows their mean, so
    # the lengths keep their difference and the differential the law uses is lost
    s = tc.case(ONE_KM)
    r = tc.simulate(s.replace(winches=(Winch(1, shared_with=(2,), torque_max_n_m=20.0),)), 0.5,
                    controller="lqr-reel-rate", points_per_orbit=200)
    L = r.unstretched_length_m
    np.testing.assert_allclose(L[:, 0] - L[:, 1], L[0, 0] - L[0, 1], rtol=0, atol=1e-9)
    own = tc.simulate(on_winches(s), 0.5, controller="lqr-reel-rate", points_per_orbit=200)
    assert np.ptp(own.unstretched_length_m[:, 0] - own.unstretched_length_m[:, 1]) > 0.01


@pytest.mark.parametrize("cut", [1, 2])
def test_a_tether_cut_off_a_shared_drum_keeps_its_length_and_the_drum_goes_on(cut):
    # (tether 1 is the drum's first: its slot holds the drum's states, through its cut too)
    s = tc.case(ONE_KM).replace(winches=(Winch(1, shared_with=(2,), torque_max_n_m=20.0),))
    s = s.replace(faults=(Fault("tether-cut", tether=cut, at_orbits=0.2),))
    r = tc.simulate(s, 0.25, controller="lqr-reel-rate", points_per_orbit=40000)
    after = r.theta > 0.21 * 2 * np.pi
    L = r.unstretched_length_m[after]
    on = 2 - cut  # (the tether still on the drum, from 0)
    assert np.ptp(L[:, cut - 1]) == 0.0
    assert np.ptp(L[:, on]) > 1e-3
    assert np.all(r.columns()[f"tension_{cut}_n"][after] == 0.0)
    # the remaining tether pays out what the drum's speed integrates to (finely sampled: the
    # law's 1 s samples switch the speed loop's reference)
    speed = r.columns()["drum_rate_1_rad_s"][after] * 0.1
    t = r.time_s[after]
    paid = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    np.testing.assert_allclose(L[:, on] - L[0, on], paid, rtol=0,
                               atol=0.01 * np.ptp(L[:, on]))


# --- the motor's torque commanded directly


def test_a_light_torque_drive_gives_back_the_ideal_servo():
    # lqr-tension at 1 km, massless, 0.15 orbit (the largest errors come in the first swing;
    # a quarter orbit gives the same): an overdamped drum (inertia M below c^2 / (4 k), c its
    # viscous friction and k = EA / l the tether's stiffness) lets its tension follow the
    # motor's pull at the rate k / c; with that rate 4x faster the run comes 3.6x closer to the
    # ideal servo's (measured: 3.1e-3 and 8.7e-4 rad of a 0.041 rad swing at 2 and 8 Hz: near
    # the 4x of a lag 1 / rate)
    s = tc.case(ONE_KM)
    ideal = tc.simulate(s, 0.15, controller="lqr-tension", points_per_orbit=400)
    k = s.tethers[0].axial_stiffness_n / 1000.0  # [N/m]
    r = 0.1
    err = []
    for rate_hz in (2.0, 8.0):
        c = k / (2 * np.pi * rate_hz)  # [N s/m] on the line
        w = on_winches(s, drive="torque", inertia_kg_m2=c * c / (8 * k) * r * r,
                  viscous_n_m_s=c * r * r, coulomb_n_m=0.0, torque_max_n_m=20.0)
        run = tc.simulate(w, 0.15, controller="lqr-tension", points_per_orbit=400)
        err.append(float(np.max(np.abs(run.alpha_rad - ideal.alpha_rad))))
    assert err[0] > 2.5 * err[1] > 0.0
    assert err[1] < 0.1 * np.max(np.abs(ideal.alpha_rad))


def test_a_constant_torque_drum_runs_away_at_the_linear_models_rate():
    # with no law a torque drive holds the torque of the start: a constant-tension tether,
    # whose rest the gravity gradient does not hold. A light drum's linear model has one real
    # growing mode (1.10 per radian of orbit: the distance and both lengths, with the pitch),
    # and the nonlinear run from a pitch of 1e-5 rad grows at that rate (measured 1.113 on the
    # distance, fitted over theta in [2.5, 4.5] rad as it grows to metres)
    s = tc.case(ONE_KM)
    s = s.replace(initial=dataclasses.replace(s.initial, alpha_rad=1e-5, alpha_dtheta=0.0,
                                              gamma_dtheta=0.0))
    light = on_winches(s, drive="torque", inertia_kg_m2=2e-5, viscous_n_m_s=5e-4, coulomb_n_m=0.0)
    lin = tc.linearize(light, tc.equilibrium(light), inputs="winch-torque")
    grows = [z for z in np.linalg.eigvals(lin.A) if z.real > 1e-6]
    assert len(grows) == 1 and grows[0].imag == 0.0
    r = tc.simulate(light, 0.8, points_per_orbit=400)
    away = np.abs(r.length_m - r.length_m[0])
    sel = (r.theta > 2.5) & (r.theta < 4.5)
    rate = np.polyfit(r.theta[sel], np.log(away[sel]), 1)[0]
    assert rate == pytest.approx(grows[0].real, rel=0.02)
    assert away[-1] > 1.0
    # (the speed loop's drum, holding its length, keeps the rest: the pitch only librates)
    held = tc.simulate(on_winches(s), 0.8, points_per_orbit=400)
    assert np.max(np.abs(held.length_m - held.length_m[0])) < 0.01


def test_what_a_torque_drive_cannot_run_is_refused():
    s = on_winches(tc.case(ONE_KM), drive="torque")
    with pytest.raises(ConfigurationError, match="winch.1.drive = 'torque' has no speed loop"):
        tc.simulate(s, 0.01, controller="lqr-reel-rate")
    with pytest.raises(ConfigurationError, match="has no speed loop to follow"):
        tc.simulate(s.replace(reel=tc.Reel("exponential", rate_constant=0.1)), 0.01)
    with pytest.raises(ConfigurationError, match="inputs='reel-speed' commands speed loops"):
        tc.linearize(s, tc.equilibrium(s), inputs="reel-speed")
    mixed = s.replace(winches=(Winch(1, drive="torque"), Winch(2)))
    with pytest.raises(ConfigurationError, match="mixes drive = 'speed' and 'torque'"):
        tc.linearize(mixed, tc.equilibrium(mixed), inputs="winch-tension")
    # (a shared drum's motor must pull the law's largest tension on each of its tethers)
    shared = tc.case(ONE_KM).replace(winches=(Winch(1, shared_with=(2,), torque_max_n_m=20.0),))
    with pytest.raises(ConfigurationError, match=r"\(2 x 150 N x 0.1 m = 30 N m\)"):
        tc.simulate(shared, 0.01, controller="lqr-tension")


# --- the acceleration limit


def test_the_acceleration_limit_holds_the_drum_and_inf_is_no_limit():
    s = tc.case(ONE_KM)
    free = tc.simulate(on_winches(s), 0.05, controller="lqr-reel-rate", points_per_orbit=20000)
    wide = tc.simulate(on_winches(s, accel_max_m_s2=1e4), 0.05, controller="lqr-reel-rate",
                       points_per_orbit=20000)
    np.testing.assert_array_equal(wide.alpha_rad, free.alpha_rad)
    accel = []
    for run in (free, tc.simulate(on_winches(s, accel_max_m_s2=2e-4), 0.05,
                                  controller="lqr-reel-rate", points_per_orbit=20000)):
        v = run.columns()["drum_rate_1_rad_s"] * 0.1  # [m/s] on the line
        accel.append(float(np.max(np.abs(np.gradient(v, run.time_s)))))
    assert accel[0] > 0.02  # (measured: 0.025 m/s^2 free)
    assert accel[1] == pytest.approx(2e-4, rel=1e-6)


def test_after_the_acceleration_limit_releases_the_speed_loop_does_not_wind_up():
    # the exponential retrieval program asks the drums at rest for 0.059 m/s at once: each
    # drum ramps at a_max = 2e-4 m/s^2 exactly (v = -a_max t, the closed form) and reaches the
    # reference after about 295 s. Its integral waited through the ramp; had it run, it would
    # hold the ramp's error, about v_ref t / 2 = 8.6 m of line, and the drum would run past
    # the reference at a_max for about as long as the ramp took. It runs past only while the
    # integral, frozen at the start's pull, takes up the load that changed during the ramp
    # (tether 2 went slack): a few seconds at a_max at most, then the PI follows the program
    # (measured: a peak of 0.78 % on tether 2, 0.09 % on tether 1, and 0.094 % at most from
    # 10 s after the release on, the PI's lag behind the decelerating reference)
    a_max, settle = 2e-4, 10.0
    s = on_winches(load_case(ONE_KM, ["reel.program=exponential", "reel.rate_constant=0.05"]),
                   accel_max_m_s2=a_max)
    r = tc.simulate(s, 0.2, points_per_orbit=20000)
    c = r.columns()
    t, w = r.time_s, s.orbit.rate_rad_s
    for j in (1, 2):
        v = c[f"drum_rate_{j}_rad_s"] * s.winches[j - 1].drum_radius_m  # [m/s], paying out
        ref = -0.05 * c[f"unstretched_{j}_m"] * w  # the program's rate [m/s]
        release = np.flatnonzero(np.abs(v) >= np.abs(ref))[0]
        assert 280.0 < t[release] < 300.0
        ramp = (t > 1.0) & (t < t[release] - 10.0)
        np.testing.assert_allclose(-v[ramp] / t[ramp], a_max, rtol=1e-4)
        after = t >= t[release]
        settled = t >= t[release] + settle
        past = np.abs(v - ref)
        assert np.max(past[after]) <= a_max * settle  # (it runs past for seconds, not minutes)
        assert np.max(past[settled] / np.abs(ref[settled])) < 2e-3


# --- the case file


def _paper_file(tmp_path, winch: str):
    """The 1 km pair's case file with one ``[[winch]]`` table of the lines ``winch``."""
    from tethercontrol.problem import presets
    text = (Path(presets.__file__).parent / f"{ONE_KM}.toml").read_text()
    path = tmp_path / "case.toml"
    path.write_text(text + "\n[[winch]]\ntether = 1\ntorque_max_n_m = 20.0\n" + winch + "\n")
    return path


def test_a_case_with_drives_goes_through_strict_json_and_back():
    # (summary.json's parameters: no limit, inf, is left out rather than written as null)
    s = tc.case(ONE_KM).replace(winches=(Winch(1, shared_with=(2,), torque_max_n_m=20.0),))
    text = json.dumps(s.to_dict(), allow_nan=False)
    back = system_from_dict(json.loads(text))
    assert back.winches == s.winches
    limited = s.replace(winches=(Winch(1, shared_with=(2,), torque_max_n_m=20.0,
                                       accel_max_m_s2=0.5),))
    assert system_from_dict(json.loads(json.dumps(limited.to_dict()))).winches == limited.winches


def test_the_case_file_takes_the_drives(tmp_path):
    s = load_case(_paper_file(tmp_path, 'shared_with = [2]\ndrive = "torque"\n'
                                        "accel_max_m_s2 = 0.5"))
    assert s.winches == (Winch(1, shared_with=(2,), drive="torque", accel_max_m_s2=0.5,
                               torque_max_n_m=20.0),)
    assert s.to_dict()["winch"][0]["shared_with"] == [2]


@pytest.mark.parametrize("line, message", [
    ("shared_with = [1]", "winch.1.shared_with = [1] must name other tethers than "
                          "winch.1.tether, each once"),
    ("shared_with = [2, 2]", "winch.1.shared_with = [2, 2] must name other tethers than "
                             "winch.1.tether, each once"),
    ("shared_with = [3]", "winch.1.shared_with must name tethers in [1, 2] (the case's "
                          "tethers), got [3]"),
    ('shared_with = "2"', "winch.1.shared_with must be a list of whole numbers in [1, 100], "
                          "got '2'"),
    ("shared_with = [1.5]", "winch.1.shared_with must be a list of whole numbers in [1, 100], "
                            "got [1.5]"),
    ('drive = "hydraulic"', "winch.1.drive must be one of speed, torque, got 'hydraulic'"),
    ("accel_max_m_s2 = 0.0", "winch.1.accel_max_m_s2 must be in (0, 10000] or inf m/s^2, got 0.0"),
    ('accel_max_m_s2 = "inf"', "winch.1.accel_max_m_s2 must be a number (inf, unquoted, for no "
                               "limit), got 'inf'"),
])
def test_the_cli_refuses_a_drive_it_cannot_be_in_one_line(tmp_path, capsys, line, message):
    path = _paper_file(tmp_path, line)
    assert main(["modes", str(path)]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [f"tethercontrol: error: {message}"]


def test_the_speed_loops_integral_waits_while_the_acceleration_limit_holds_the_pull():
    # the right-hand side at a state whose speed error asks the motor for more than the limit
    # lets through: the drum accelerates at a_max exactly and the integral waits; without the
    # limit the integral runs at the speed error
    s = tc.case(ONE_KM)
    for a_max, waits in ((1e-4, True), (math.inf, False)):
        prob = build_problem(on_winches(s, accel_max_m_s2=a_max))
        model, act = prob.model, prob.act.copy()
        act[:, U_REF] = prob.scaling.length_rate(0.5)  # (0.5 m/s asked for, the drum at rest)
        out = np.empty(prob.y0.size)
        massless.state_derivative(0.0, prob.y0, out, model, act)
        base, n = int(model[0]["w_base"]), s.n_tethers
        accel = prob.scaling.length_m(out[base:base + n]) * s.orbit.rate_rad_s ** 2  # [m/s^2]
        if waits:
            np.testing.assert_allclose(np.abs(accel), a_max, rtol=1e-9)
            np.testing.assert_array_equal(out[base + n:base + 2 * n], 0.0)
        else:
            assert np.all(np.abs(accel) > 1e-2)
            np.testing.assert_allclose(out[base + n:base + 2 * n], act[:, U_REF], rtol=1e-12)
