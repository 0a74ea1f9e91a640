"""Tension control through a winch: the tension loop around the speed loop, its limit (the ideal
tension servo), the collocated payout of a beaded tether, and what is refused."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import control
import numpy as np
import pytest
from conftest import assert_linear_model, input_slope, on_winches, state_slope

import tethercontrol as tc
from tethercontrol.app.cli import main
from tethercontrol.errors import ConfigurationError
from tethercontrol.loop.actuators import floor_allocation
from tethercontrol.model import massless, plant
from tethercontrol.model.records import LAM_START, LAM_TARGET, WINCH_DRIVE, cut_tether
from tethercontrol.problem.build import build_problem
from tethercontrol.problem.faults import Fault
from tethercontrol.problem.winches import Winch


def test_a_faster_tension_loop_gives_back_the_ideal_servo():
    # lqr-tension at 1 km, massless, 0.15 orbit (the largest errors come in the first swing;
    # a quarter orbit gives the same): with both loops 4x faster at each step
    # (the tension loop at a quarter of the speed loop's bandwidth), the run approaches the
    # ideal servo's as the lag of a tension loop of bandwidth g does: error ~ 1 / g
    ideal = tc.simulate(tc.case("paper-1km-two"), 0.15, controller="lqr-tension",
                        points_per_orbit=400)
    err = []
    for bw in (2.0, 8.0, 32.0):
        r = tc.simulate(on_winches(bandwidth_hz=bw, tension_bandwidth_hz=bw / 4,
                                    torque_max_n_m=20.0), 0.15,
                        controller="lqr-tension", points_per_orbit=400)
        err.append(float(np.max(np.abs(r.alpha_rad - ideal.alpha_rad))))
    # (measured: 8.8e-3, 3.1e-3, 8.6e-4 rad of a 0.041 rad swing: ratios 2.8 and 3.6, going to
    # the 4 of a lag 1 / g as the speed loop's own lag falls away)
    assert err[0] > 2.5 * err[1] > 2.5 * 3.3 * err[2] > 0.0
    assert err[2] < 0.025 * np.max(np.abs(ideal.alpha_rad))


def test_the_drive_holds_the_commanded_tension_at_the_drum():
    # 100 km, massless: the law's command and the tension at the drum agree to the loop's lag
    r = tc.simulate(on_winches("paper-100km-two", torque_max_n_m=20.0), 0.5,
                    controller="lqr-tension", points_per_orbit=400)
    c = r.columns()
    for j in (1, 2):
        cmd, t = c[f"tension_cmd_{j}_n"], c[f"tension_{j}_n"]
        assert np.max(np.abs(t[40:] - cmd[40:])) < 0.02 * np.max(cmd)


def test_a_beaded_tether_on_a_tension_drive_pays_out_into_its_first_segment():
    # (a run under the drive sets the records' w_seg: runs.simulation._tension_on_winches)
    s = tc.case("winch-100km-two")
    prob = build_problem(s)
    act = prob.act.copy()
    y = prob.y0.copy()
    reel = plant.segment_tensions(0.0, y, prob.model, act, 0)
    model = prob.model.copy()
    model["w_seg"] = y[6:8] / (model["beads"] + 1)
    drive = plant.segment_tensions(0.0, y, model, act, 0)
    np.testing.assert_allclose(drive, reel, rtol=1e-12)  # (at the start: the same segments)
    y[6] += prob.scaling.length(10.0)  # (10 m paid out)
    after = plant.segment_tensions(0.0, y, model, act, 0)
    assert after[0] < drive[0]
    np.testing.assert_array_equal(after[1:], drive[1:])
    # (a reel spreads it over every segment)
    assert np.all(plant.segment_tensions(0.0, y, prob.model, act, 0) < reel)


@pytest.mark.parametrize("law", ["lqr-tension", "onoff"])
def test_the_tension_laws_drive_the_winches_of_the_heavy_pair(law):
    # 100 km of steel, 8 beads a tether: the floor (35 N) keeps both tethers taut at the drum
    # (measured: 33 N at the least, the drive's lag), nothing breaks, the drums follow their
    # speed loops' held reference (5 m/s on a 0.1 m drum) but for the PI loop's overshoot (its
    # zero at half its poles: 13 % to a step), and the far end carries the drum's tension less
    # the tether's weight (29 N at rest: the median of the difference)
    r = tc.simulate(tc.case("winch-100km-two"), 0.1, controller=law, points_per_orbit=400)
    c = r.columns()
    for j in (1, 2):
        assert np.all(c[f"tension_{j}_n"] > 0.9 * 35.0)
        assert np.all(np.abs(c[f"drum_rate_{j}_rad_s"]) <= 1.15 * 50.0)
        weight = np.median(c[f"tension_{j}_n"] - c[f"tension_end_{j}_n"])
        assert weight == pytest.approx(28.66, rel=0.1)


@pytest.mark.parametrize("kw, message", [
    (dict(tension_bandwidth_hz=1.0), r"winch.1.tension_bandwidth_hz = 1 Hz must be below half "
                                     r"of bandwidth_hz \(2 Hz\)"),
    (dict(tension_min_n=150.0), r"winch.1.tension_min_n = 150 N must be below the tension "
                                r"law's tension_max_n \(150 N\)"),
    (dict(torque_max_n_m=10.0), r"winch.1.torque_max_n_m = 10 N m is below the tension law's "
                                r"tension_max_n times the drum radius \(150 N x 0.1 m = 15 N m\)"),
])
def test_a_tension_drive_out_of_its_range_is_refused(kw, message):
    s = on_winches("paper-100km-two", **{"torque_max_n_m": 20.0, **kw})
    with pytest.raises(ConfigurationError, match=message):
        tc.simulate(s, 0.01, controller="lqr-tension")


def test_a_tension_law_needs_every_tether_on_a_winch_and_the_true_state():
    s = tc.case("paper-100km-two").replace(winches=(Winch(1, torque_max_n_m=20.0),))
    with pytest.raises(ConfigurationError, match="not tether 2: a tension law drives either "
                                                 "every tether's winch or none"):
        tc.simulate(s, 0.01, controller="lqr-tension")
    with pytest.raises(ConfigurationError, match="an estimator for a tension law on winches"):
        tc.simulate(tc.case("winch-100km-two"), 0.01, controller="lqr-tension", estimator="ekf")


def test_the_cli_refuses_a_slow_speed_loop_under_a_tension_law(tmp_path, capsys):
    text = (Path(tc.__file__).parent / "problem" / "presets" / "winch-100km-two.toml").read_text()
    case = tmp_path / "slow.toml"
    case.write_text(re.sub(r"^bandwidth_hz = 2.0$", "bandwidth_hz = 0.8", text, count=1,
                           flags=re.M))
    code = main(["simulate", str(case), "--controller", "rate-damping", "--orbits", "0.01",
                 "--out", str(tmp_path / "r")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["tethercontrol: error: winch.1.tension_bandwidth_hz = 0.5 Hz must be below "
                   "half of bandwidth_hz (0.8 Hz) where a tension law drives the winch: its "
                   "tension loop commands the speed loop"]
    assert not (tmp_path / "r").exists()


def test_the_floor_raises_the_laws_lower_commands():
    s = tc.case("winch-100km-two")
    s = s.replace(winches=tuple(dataclasses.replace(w, tension_min_n=40.0) for w in s.winches))
    r = tc.simulate(s, 0.05, controller="onoff", points_per_orbit=4000)
    c = r.columns()
    low = np.minimum(c["tension_cmd_1_n"], c["tension_cmd_2_n"])
    assert np.min(low) < 40.0  # (the law asks one tether for less ...)
    # (... and that tether's drum holds about 40 N: the drive's floor, through its lag)
    loaded = np.where(c["tension_cmd_1_n"] < c["tension_cmd_2_n"], c["tension_1_n"],
                      c["tension_2_n"])
    assert np.median(loaded[50:]) > 30.0


def test_the_tension_drives_linear_model_is_the_slope_of_the_right_hand_side():
    # tc.linearize(..., inputs="winch-tension") against central differences of the compiled
    # right-hand side with the drive set (the rest tensions the commands), at 1 km, massless
    s = on_winches(tension_bandwidth_hz=0.5)
    eq = tc.equilibrium(s)
    lin = tc.linearize(s, eq, inputs="winch-tension")
    prob = build_problem(s)
    lam = np.array([prob.scaling.force(t) for t in eq.tensions_n])
    y = np.concatenate([eq.state, np.zeros(2), -lam / prob.model["w_ki"]])

    def f(yy, u):
        out, act = np.empty(y.size), prob.act.copy()
        act[:, WINCH_DRIVE] = 1.0
        act[:, LAM_TARGET] = lam + u
        massless.state_derivative(0.0, yy, out, prob.model, act)
        return out

    np.testing.assert_allclose(f(y, 0.0)[3:], 0.0, atol=1e-9)  # (at rest)
    A = state_slope(lambda yy: f(yy, 0.0), y, range(y.size))
    # (a step of 1e-3 of a rest tension of 1.5: the drive's reference is a difference of
    # lengths, which a smaller step loses to rounding)
    B = input_slope(lambda u: f(y, u), 2, 1e-3)
    assert_linear_model(lin, A, B, eq, atol=1e-9)
    si = tc.linearize(s, eq, inputs="winch-tension", units="si")
    assert si.input_labels == ["tension_cmd_1_n", "tension_cmd_2_n"]
    # with the far end held, the drive's tension loop has the bandwidth asked for where the
    # speed loop is much faster (at the presets' 4x the cascade and the drum's spring on the
    # tether slow it to 0.84 of it): the tension's response to its command, from the linear
    # model with the subsatellite's motion left out
    g = 2 * np.pi * 0.5 / s.orbit.rate_rad_s  # [1/orbit angle]
    keep = [6, 7, 8, 9, 10, 11]  # (l0, drum speeds, speed integrals)
    slowest = []
    for bw in (2.0, 40.0):
        sw = on_winches(bandwidth_hz=bw, tension_bandwidth_hz=0.5)
        m = tc.linearize(sw, tc.equilibrium(sw), inputs="winch-tension")
        held = control.ss(m.A[np.ix_(keep, keep)], m.B[keep], m.C[3:, :][:, keep], m.D[3:])
        slowest.append(float(np.min(np.abs(held.poles()))))
    assert slowest[0] == pytest.approx(0.84 * g, rel=0.01)
    assert slowest[1] == pytest.approx(g, rel=0.02)


@pytest.mark.parametrize("law", ["lqr-tension", "onoff"])
def test_the_compiled_and_python_loops_drive_the_winches_alike(law):
    # the compiled loop's tension hold (linear_kernel.servo_targets with the floor's allocation)
    # against the Python loop's (WinchTension.limit and plan), on the heavy 100 km pair whose
    # floor is at work under onoff
    s = tc.case("winch-100km-two")
    a = tc.simulate(s, 0.05, controller=law, points_per_orbit=2000)
    b = tc.simulate(s, 0.05, controller=law, points_per_orbit=2000, loop="python")
    assert a.controller["loop"] == "compiled" and b.controller["loop"] == "python"
    np.testing.assert_allclose(a.alpha_rad, b.alpha_rad, rtol=0, atol=1e-9)
    ca, cb = a.columns(), b.columns()
    for key in ("tension_1_n", "tension_end_2_n", "tension_cmd_1_n", "drum_rate_2_rad_s"):
        np.testing.assert_allclose(ca[key], cb[key], rtol=1e-6, atol=1e-6 * np.abs(ca[key]).max())


def test_the_floor_keeps_what_the_servos_would_deliver_in_all():
    # floor_allocation, against the sums worked by hand (nondimensional; floor 1, limit 10)
    floor, live = np.array([1.0, 1.0, 1.0]), np.ones(3)

    def alloc(u, live=live):
        out = np.empty(3)
        floor_allocation(np.array(u, float), floor, 10.0, live, out)
        return out

    np.testing.assert_allclose(alloc([0.0, 4.0, 5.0]), [1.0, 3.0 + 4 / 7, 4.0 + 3 / 7])
    assert alloc([0.0, 4.0, 5.0]).sum() == pytest.approx(9.0)  # (the servos' 0 + 4 + 5)
    assert alloc([-3.0, 4.0, 5.0]).sum() == pytest.approx(9.0)  # (a servo delivers 0, not -3)
    assert alloc([0.0, 20.0, 5.0]).sum() == pytest.approx(15.0)  # (10 + 5: the limit first)
    np.testing.assert_allclose(alloc([2.0, 3.0, 4.0]), [2.0, 3.0, 4.0])  # (all above: as asked)
    np.testing.assert_allclose(alloc([0.0, 0.5, 1.5]), [1.0, 1.0, 1.0])  # (less than the floors)
    np.testing.assert_allclose(alloc([0.0, 4.0, 5.0], np.array([1.0, 0.0, 1.0])),
                               [1.0, 0.0, 4.0])  # (a cut tether: 0, and out of the sum)


def test_mpc_tension_drives_the_winches():
    # the model-predictive tension law through the winches (the Python loop), at 1 km: off the
    # ideal servo's run by about what the same winches cost lqr-tension (measured: 6.5e-3 and
    # 5.2e-3 rad over 0.1 orbit), the lag of the same tension loop
    s = on_winches(torque_max_n_m=20.0)
    off = {}
    for law in ("mpc-tension", "lqr-tension"):
        r = tc.simulate(s, 0.1, controller=law, points_per_orbit=400)
        ideal = tc.simulate(tc.case("paper-1km-two"), 0.1, controller=law, points_per_orbit=400)
        off[law] = np.max(np.abs(r.alpha_rad - ideal.alpha_rad))
        if law == "mpc-tension":
            assert r.controller["loop"] == "python"
            assert r.controller["mpc"]["solves"] == r.controller["samples"]
    assert 0.5 * off["lqr-tension"] < off["mpc-tension"] < 2.0 * off["lqr-tension"]


def test_the_drive_damps_the_heavy_tethers_axial_modes_and_destabilizes_none():
    # the beaded 100 km pair at rest (no initial rates), linearized by central differences of
    # the compiled right-hand side with the drive holding the rest tensions: every oscillatory
    # mode is neutral or damped (the drum pays out into the segment it reads: collocated), and
    # some are damped, where on the speed loop holding the drums none is. The one mode that
    # grows is real: the radial drift of a constant tension, which the laws' length loop holds.
    s = tc.case("winch-100km-two")
    s = s.replace(initial=dataclasses.replace(s.initial, alpha_dtheta=0.0, gamma_dtheta=0.0))
    prob = build_problem(s)

    def eigenvalues(drive):
        act, model = prob.act.copy(), prob.model.copy()
        lam = plant.tensions_and_strains(np.zeros(1), prob.y0[None], model, act)[0][0]
        if drive:  # (as a run under the drive sets them: runs.simulation._tension_on_winches)
            act[:, WINCH_DRIVE] = 1.0
            act[:, LAM_TARGET] = act[:, LAM_START] = lam
            model["w_seg"] = prob.y0[6:8] / (model["beads"] + 1)
        y0 = prob.y0
        J = np.empty((y0.size, y0.size))
        for i in range(y0.size):
            h = 1e-7 * max(1.0, abs(y0[i]))
            outs = []
            for sign in (1.0, -1.0):
                yy = y0.copy()
                yy[i] += sign * h
                out = np.empty(y0.size)
                plant.plant_derivative(0.0, yy, out, model, act)
                outs.append(out)
            J[:, i] = (outs[0] - outs[1]) / (2 * h)
        return np.linalg.eigvals(J)

    for drive in (False, True):
        ev = eigenvalues(drive)
        osc = ev[np.abs(ev.imag) > 1.0]  # (faster than the orbit: the tethers' modes)
        # (neutral to the differences' noise, 1e-6 of a mode's frequency: spread over the
        # segments, the drive's payout made modes grow at 4 % of theirs)
        assert np.all(osc.real < 1e-4 * np.abs(osc))
        damped = np.sum(-osc.real / np.abs(osc) > 0.01)
        if drive:
            assert damped >= 16  # (measured: 18 with damping ratios above 1 %)
            grows = ev[ev.real > 0.1]  # (0.57 per radian of orbit)
            assert grows.size == 1 and grows[0].imag == 0.0
        else:
            assert damped == 0


def test_a_cut_under_the_drive_leaves_the_hanging_beads_as_they_were():
    # winch-100km-two under lqr-tension, tether 2 cut at 0.03 orbit: compiled and Python alike,
    # and at the cut the beads that stay with the subsatellite keep their segments (the
    # collocated geometry is the run's, not the drive's: the drum paid out into segment 0)
    s = tc.case("winch-100km-two").replace(faults=(Fault("tether-cut", 2, at_orbits=0.03),))
    a = tc.simulate(s, 0.06, controller="lqr-tension", points_per_orbit=2000)
    b = tc.simulate(s, 0.06, controller="lqr-tension", points_per_orbit=2000, loop="python")
    np.testing.assert_allclose(a.alpha_rad, b.alpha_rad, rtol=0, atol=1e-9)
    assert a.faults[0]["tether"] == 2 and np.all(a.columns()["tension_2_n"][a.theta >
                                                                        a.faults[0]["theta"]] == 0)
    prob = build_problem(s)
    prob.model["w_seg"] = prob.y0[6:8] / (prob.model["beads"] + 1)
    act = prob.act.copy()
    y = prob.y0.copy()
    y[7] += prob.scaling.length(5.0)  # (5 m paid out into its first segment, of its 18 m stretch)
    before = plant.segment_tensions(0.0, y, prob.model, act, 1)
    cut_tether(act, np.zeros(prob.n_events), prob.model, 1)
    after = plant.segment_tensions(0.0, y, prob.model, act, 1)
    assert after[0] == 0.0 and before[0] > 0.0
    np.testing.assert_array_equal(after[1:], before[1:])
