"""A tether that breaks where it is cut (``on_break = "cut"``): the break located, the run going
on as after a planned cut, the law bound again, and what is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.app import cli
from tethercontrol.errors import ConfigurationError, TetherBroke
from tethercontrol.problem.faults import Fault

#: tether 2 of the 1 km pair breaks in its first pitch swing: its static strain is 8e-6,
#: and the paper's initial rates stretch it past 1.5e-5 at about 0.28 orbit
WEAK = ["tether.2.breaking_strain=1.5e-5"]
CUT = WEAK + ["tether.2.on_break=cut"]


def _break(r):
    (rec,) = [f for f in r.faults if f["cause"] == "break"]
    return rec


def test_a_break_stops_the_run_unless_the_tether_is_cut_there():
    with pytest.raises(TetherBroke):
        tc.simulate(tc.load_case("paper-1km-two", WEAK), 0.3)
    r = tc.simulate(tc.load_case("paper-1km-two", CUT), 0.3, points_per_orbit=2000)
    rec = _break(r)
    assert rec["tether"] == 2 and 0.0 < rec["theta"] < 0.3 * 2 * math.pi
    after = r.theta > rec["theta"]
    assert np.all(r.tension_n[after, 1] == 0.0) and np.all(r.strain[after, 1] == 0.0)
    assert np.max(r.strain[~after, 1]) < 1.5e-5
    assert [e["kind"] for e in r.events if e["tether"] == 2 and e["kind"] == "cut"] == ["cut"]


def test_the_break_is_located_where_the_strain_crosses_the_breaking_strain():
    # the same run without the strain watch is the same run up to the break, step for step:
    # its strain, interpolated between fine outputs, crosses 1.5e-5 where the break was located
    r = tc.simulate(tc.load_case("paper-1km-two", CUT), 0.3, points_per_orbit=2000)
    free = tc.simulate(tc.load_case("paper-1km-two", WEAK), 0.3, points_per_orbit=200000,
                       check_strain=False)
    i = int(np.argmax(free.strain[:, 1] >= 1.5e-5))
    a, b = free.strain[i - 1, 1], free.strain[i, 1]
    crossing = free.theta[i - 1] + (1.5e-5 - a) / (b - a) * (free.theta[i] - free.theta[i - 1])
    assert _break(r)["theta"] == pytest.approx(crossing, abs=1e-6)


def test_after_the_break_the_run_is_the_run_with_a_planned_cut_there():
    r = tc.simulate(tc.load_case("paper-1km-two", CUT), 0.5, points_per_orbit=400)
    theta = _break(r)["theta"]
    s = tc.load_case("paper-1km-two")
    planned = tc.simulate(s.replace(faults=(Fault("tether-cut", 2, at_time_s=s.scaling.time_s(theta)),)),
                          0.5, points_per_orbit=400)
    assert planned.faults[0]["theta"] == pytest.approx(theta, rel=1e-14)
    # (the break's state is the step's dense output there, the planned cut's a step's end: they
    # agree to the integration's tolerance, 1e-9, and so do the runs from there: measured 8e-8
    # of the unit length over 0.2 orbit after; the tension, the stiffness EA / (m W^2 L) = 6e4
    # times the strain, to 7e-6 of its largest)
    np.testing.assert_allclose(r.state, planned.state, rtol=0, atol=3e-7)
    np.testing.assert_allclose(r.tension_n, planned.tension_n, rtol=0,
                               atol=3e-5 * np.max(planned.tension_n))


@pytest.mark.parametrize("estimator", [None, "ekf"])
def test_the_law_is_bound_again_to_the_tether_that_remains(estimator):
    # lqr-reel-rate, 1 orbit, tether 2 breaking at 9e-6 (the law holds it below 9.3e-6 unbroken):
    # it breaks at about 0.18 orbit; the law designed again on tether 1 holds the subsatellite
    # within 10 % of its rest distance, and tether 1 under its breaking strain
    s = tc.load_case("paper-1km-two", ["tether.2.breaking_strain=9e-6", "tether.2.on_break=cut"])
    r = tc.simulate(s, 1.0, controller="lqr-reel-rate", estimator=estimator, points_per_orbit=300)
    rec = _break(r)
    rest = tc.equilibrium(tc.case("paper-1km-two")).length_m
    assert np.max(np.abs(r.length_m / rest - 1.0)) < 0.1
    assert np.max(r.strain[:, 0]) < s.tethers[0].breaking_strain
    assert r.controller["loop"] == "compiled"
    assert np.all(r.tension_n[r.theta > rec["theta"], 1] == 0.0)
    # the same in the Python loop: the break at the same place (with the EKF, whose compiled and
    # Python updates agree to round-off, to 1e-7)
    p = tc.simulate(s, 1.0, controller="lqr-reel-rate", estimator=estimator, loop="python",
                    points_per_orbit=300)
    assert _break(p)["theta"] == pytest.approx(rec["theta"], abs=1e-9 if estimator is None else 1e-7)
    # (the estimator's model loses the tether where it broke, in both loops)
    np.testing.assert_allclose(p.alpha_rad, r.alpha_rad, atol=1e-9 if estimator is None else 1e-7)


def test_what_a_break_cut_cannot_run_with_is_refused():
    s = tc.load_case("paper-1km-two", CUT)
    with pytest.raises(ConfigurationError, match="tether.2.on_break must be one of stop, cut, "
                                                 "got 'snap'"):
        tc.load_case("paper-1km-two", ["tether.2.on_break=snap"])
    with pytest.raises(ConfigurationError, match="not on the 'open-scipy' path"):
        tc.simulate(s, 0.1, method="scipy")
    planned = s.replace(faults=(Fault("tether-cut", 2, at_orbits=0.5),))
    with pytest.raises(ConfigurationError, match="with tether-cut faults in closed loop is not "
                                                 "supported yet"):
        tc.simulate(planned, 1.0, controller="lqr-reel-rate")


def test_the_cli_reports_the_break(tmp_path, capsys):
    code = cli.main(["simulate", "paper-1km-two", "--orbits", "0.4", "--out", str(tmp_path),
                     "--quiet", "--set", "tether.2.breaking_strain=1.5e-5", "--set",
                     "tether.2.on_break=cut"])
    assert code == 0
    import json

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [f["cause"] for f in summary["faults"]] == ["break"]


def test_the_retrieval_law_is_bound_again_after_a_cut():
    # retrieval-lqr's gain schedule designed again for tether 1 alone: the retrieval goes on
    # after tether 2 is cut at 0.2 orbit (in the Python loop, which runs the schedule to the bit
    # as the compiled loop does: the same run up to the cut)
    s = tc.case("paper-retrieval-1km-two")
    whole = tc.simulate(s, 0.5, controller="retrieval-lqr", points_per_orbit=400)
    cut = tc.simulate(s.replace(faults=(Fault("tether-cut", 2, at_orbits=0.2),)), 0.5,
                      controller="retrieval-lqr", points_per_orbit=400)
    assert whole.controller["loop"] == "compiled" and cut.controller["loop"] == "python"
    theta = cut.faults[0]["theta"]
    before = cut.theta < theta
    np.testing.assert_array_equal(cut.alpha_rad[before], whole.alpha_rad[before])
    after = cut.length_m[~before]
    assert np.all(np.diff(after) < 0) and after[-1] < 0.85 * s.tethers[0].length_m
    assert np.max(cut.strain[:, 0]) < s.tethers[0].breaking_strain
    assert np.max(np.abs(cut.alpha_rad)) < 0.2
    with pytest.raises(ConfigurationError, match="cannot run a gain-scheduled law through a "
                                                 "tether cut"):
        tc.simulate(s.replace(faults=(Fault("tether-cut", 2, at_orbits=0.2),)), 0.5,
                    controller="retrieval-lqr", loop="compiled")


def test_a_tether_on_a_tension_servo_does_not_break():
    # a massless tether on a tension servo carries the servo's tension whatever it is stretched
    # by: its strain is not watched, with "cut" as with "stop"
    s = tc.load_case("paper-1km-two", ["tether.2.on_break=cut"])
    r = tc.simulate(s, 1.0, controller="lqr-tension", points_per_orbit=200)
    assert r.faults == [] and np.max(r.strain) < 1e-4


def test_a_tether_cut_before_it_would_break_is_cut_once():
    s = tc.load_case("paper-1km-two", CUT)
    planned = s.replace(faults=(Fault("tether-cut", 2, at_orbits=0.05),))
    r = tc.simulate(planned, 0.5, points_per_orbit=200)
    assert [(f["cause"], f["tether"]) for f in r.faults] == [("fault", 2)]


def test_a_break_in_the_last_sample_is_recorded_by_every_loop():
    # the run ends 0.3 s after tether 2 breaks under lqr-reel-rate (1 s samples)
    s = tc.load_case("paper-1km-two", ["tether.2.breaking_strain=9e-6", "tether.2.on_break=cut"])
    theta = _break(tc.simulate(s, 1.0, controller="lqr-reel-rate", points_per_orbit=300))["theta"]
    orbits = (theta + s.scaling.theta(0.3)) / (2 * math.pi)
    for loop in ("compiled", "python"):
        r = tc.simulate(s, orbits, controller="lqr-reel-rate", loop=loop, points_per_orbit=300)
        assert _break(r)["theta"] == pytest.approx(theta, abs=1e-9), loop
        assert r.strain[-1, 1] == 0.0 and r.tension_n[-1, 1] == 0.0


def test_the_ukf_carries_on_through_a_break():
    s = tc.load_case("paper-1km-two", ["tether.2.breaking_strain=9e-6", "tether.2.on_break=cut"])
    r = tc.simulate(s, 0.5, controller="lqr-reel-rate", estimator="ukf", points_per_orbit=200)
    p = tc.simulate(s, 0.5, controller="lqr-reel-rate", estimator="ukf", loop="python",
                    points_per_orbit=200)
    assert r.controller["loop"] == "compiled" and not r.estimator["diverged"]
    assert _break(p)["theta"] == pytest.approx(_break(r)["theta"], abs=1e-7)
    np.testing.assert_allclose(p.alpha_rad, r.alpha_rad, atol=1e-7)


@pytest.mark.parametrize("beads", [["tether.beads=4", "tether.damping_s=0.001"],
                                   ["tether.beads=2"]], ids=["4-damped", "2-undamped"])
def test_a_tether_with_mass_breaks_and_keeps_its_beads(beads):
    # tether 2 breaks where its largest segment strain crosses 1.6e-5 (at 0.28 orbit), is cut
    # at the orbiter, and its beads hang on from the subsatellite (no tension at the orbiter).
    # Undamped, the beads of the slack tether bounce on their segments from the start: with 4
    # beads the run takes four times as long as damped for the same break, so the undamped
    # case has 2
    s = tc.load_case("paper-1km-two", ["tether.density_kg_m3=7850", *beads,
                                       "tether.2.breaking_strain=1.6e-5", "tether.2.on_break=cut"])
    r = tc.simulate(s, 0.35, points_per_orbit=200)
    rec = _break(r)
    assert 0.27 < rec["theta"] / (2 * np.pi) < 0.29
    after = r.theta > rec["theta"]
    assert after.sum() >= 10
    assert np.all(r.tension_n[after, 1] == 0.0) and np.all(np.isfinite(r.state))
