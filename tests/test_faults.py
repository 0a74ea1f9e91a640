"""Tether cuts: the fault schedule (case file, command line), the cut in the core, and the laws
that carry on with the tethers that remain."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.app.cli import main
from tethercontrol.design.assembly import assemble_controller
from tethercontrol.loop.controller import Measurement
from tethercontrol.loop.reconfigure import Reduced, embed_linear, signal_selection
from tethercontrol.model import kinematics
from tethercontrol.problem.casefile import system_from_dict
from tethercontrol.problem.faults import Fault, parse_fault

CUT = Fault("tether-cut", 2, at_orbits=0.5)


def _cut(case, fault=CUT, sets=()):
    return tc.load_case(case, list(sets)).replace(faults=(fault,))


def _case_data(**fault):
    import tomllib
    from importlib import resources

    text = (resources.files("tethercontrol.problem.presets") / "paper-1km-two.toml").read_text()
    data = tomllib.loads(text)
    data["fault"] = [fault]
    return data


def test_a_case_file_schedules_its_faults():
    s = system_from_dict(_case_data(kind="tether-cut", tether=2, at_time_s=100.0))
    assert s.faults == (Fault("tether-cut", 2, at_time_s=100.0),)
    assert s.faults[0].theta(s.orbit.rate_rad_s) == pytest.approx(100.0 * s.orbit.rate_rad_s)
    assert parse_fault("tether-cut:2@0.5") == CUT
    assert parse_fault("tether-cut:1@100s") == Fault("tether-cut", 1, at_time_s=100.0)


@pytest.mark.parametrize("fault, fragment", [
    (dict(kind="tether-cut", tether=3, at_orbits=0.5), r"fault.tether must be in \[1, 2\]"),
    (dict(kind="tether-cut", tether=0, at_orbits=0.5), r"fault.1.tether must be a whole number"),
    (dict(kind="tether-cut", tether=1.5, at_orbits=0.5), "fault.1.tether must be a whole number"),
    (dict(kind="snap", tether=1, at_orbits=0.5), "fault.1.kind must be one of tether-cut"),
    (dict(kind="tether-cut", tether=1), "exactly one of fault.at_orbits or fault.at_time_s"),
    (dict(kind="tether-cut", tether=1, at_orbits=0.5, at_time_s=9.0), "exactly one of"),
    (dict(kind="tether-cut", tether=1, at_orbits=-1.0), r"fault.1.at_orbits must be in \(0, inf"),
    (dict(kind="tether-cut", tether=1, at_orbits=0.5, when=3), "unknown key fault.1.when"),
    (dict(tether=1, at_orbits=0.5), "needs fault.1.kind"),
])
def test_bad_faults_are_refused_naming_the_key(fault, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        system_from_dict(_case_data(**fault))


@pytest.mark.parametrize("spec, fragment", [
    ("tether-cut:3@0.5", r"fault.tether must be in \[1, 2\]"),
    ("tether-cut:2@1.5", r"fault.at_orbits must be before the run's end \(1 orbits\), got 1.5"),
    ("tether-cut:2", "use KIND:TETHER@ORBITS"),
    ("snap:2@0.5", "fault.kind must be one of tether-cut"),
])
def test_the_command_line_refuses_a_bad_fault_in_one_line(spec, fragment, capsys, tmp_path):
    code = main(["simulate", "paper-1km-two", "--orbits", "1", "--fault", spec,
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and re.search(fragment, err), err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("kw, fragment", [
    (dict(method="scipy"), "not on the 'open-scipy' path"),
])
def test_what_a_cut_cannot_run_with_is_refused(kw, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        tc.simulate(_cut("paper-1km-two"), 1.0, **kw)


def test_a_cut_of_every_tether_or_twice_is_refused():
    two = (CUT, Fault("tether-cut", 1, at_orbits=0.6))
    with pytest.raises(ConfigurationError, match="cut every tether"):
        tc.simulate(tc.case("paper-1km-two").replace(faults=two), 1.0)
    twice = (CUT, Fault("tether-cut", 2, at_orbits=0.6))
    with pytest.raises(ConfigurationError, match="tether 2 is cut twice"):
        tc.simulate(tc.case("paper-1km-two").replace(faults=twice), 1.0)


def test_open_loop_cut_is_the_case_without_the_tether_from_then_on():
    # Independent reference: from the cut on, the plant is the one-tether case (tether 1 alone)
    # started from the state at the cut. The dynamics are autonomous (circular orbit, constant
    # lengths), so that run, from theta = 0, must retrace the cut run from theta_cut; up to the
    # cut the cut run is the uncut one, step for step (the integrator stops exactly at the cut).
    s = tc.case("paper-100km-two")  # (taut throughout: no event times to tell the runs apart)
    orbits, at = 1.0, 0.5
    whole = tc.simulate(s, orbits, points_per_orbit=400)
    cut = tc.simulate(s.replace(faults=(Fault("tether-cut", 2, at_orbits=at),)), orbits,
                      points_per_orbit=400)
    theta_c = 2 * math.pi * at
    before = cut.theta < theta_c - 0.01
    np.testing.assert_array_equal(cut.state[before], whole.state[before])
    after = cut.theta > theta_c  # (an output at the cut's time is the state just before it)
    assert np.all(cut.tension_n[after, 1] == 0.0) and np.all(cut.strain[after, 1] == 0.0)
    assert np.any(whole.tension_n[after, 1] > 0.0)
    assert not [e for e in cut.events if e["tether"] == 2 and e["theta"] > theta_c
                and e["kind"] != "cut"]
    assert cut.faults[0]["theta"] == theta_c and cut.summary()["faults"] == cut.faults
    # the one-tether case from the state at the cut (the first output at or after it)
    i = int(np.argmax(after))
    y = cut.state[i]
    a, g, ell, da, dg, dl = kinematics.angles(y[None, :3], y[None, 3:6])
    sc = s.scaling
    one = s.replace(tethers=(dataclasses.replace(s.tethers[0], length_m=float(sc.length_m(y[6]))),),
                    initial=tc.InitialState(alpha_rad=float(a[0]), gamma_rad=float(g[0]),
                                            alpha_dtheta=float(da[0]), gamma_dtheta=float(dg[0]),
                                            length_m=float(sc.length_m(ell[0])),
                                            length_rate_m_s=float(sc.length_rate_m_s(dl[0]))))
    n = int(after.sum())
    ref = tc.simulate(one, (cut.theta[-1] - cut.theta[i]) / (2 * math.pi), points_per_orbit=400)
    m = min(n, ref.theta.size)
    np.testing.assert_allclose(cut.theta[i:i + m] - cut.theta[i], ref.theta[:m], atol=1e-9)
    # (two runs of one ODE on their own step sequences, rtol 1e-9: agreement to 1e-7 of the
    # swing, and the tension of the tether that remains to 1e-6 of itself)
    np.testing.assert_allclose(cut.alpha_rad[i:i + m], ref.alpha_rad[:m], rtol=0,
                               atol=1e-7 * np.abs(cut.alpha_rad[i:]).max())
    np.testing.assert_allclose(cut.tension_n[i:i + m, 0], ref.tension_n[:m, 0], rtol=1e-6,
                               atol=1e-6 * ref.tension_n[:, 0].max())


def test_a_tether_with_mass_parts_at_the_orbiter_and_keeps_its_beads():
    s = _cut("paper-100km-two", Fault("tether-cut", 2, at_orbits=0.02),
             ("tether.density_kg_m3=7850", "tether.beads=4"))
    r = tc.simulate(s, 0.04, points_per_orbit=2000)
    after = r.theta > 2 * math.pi * 0.02
    assert np.all(r.tension_n[after, 1] == 0.0)  # the first segment, at the orbiter
    # freed at the orbiter, the stretched chain springs back: its pull on the subsatellite falls
    # from what it was at the cut to nothing
    assert r.tension_end_n[np.argmax(after) - 1, 1] > 1.0
    assert np.any(r.tension_end_n[after, 1] == 0.0)
    beads = r.bead_positions_m(2)[:, 1:-1]
    # the beads go on hanging from the subsatellite: they stay within the tether's length of it
    sub = r.bead_positions_m(2)[:, -1]
    reach = np.linalg.norm(beads - sub[:, None, :], axis=2)
    assert np.all(reach[after] < 1.001 * s.tethers[1].length_m)


@pytest.mark.parametrize("law", ["lqr-reel-rate", "lqr-tension", "rate-damping", "onoff"])
def test_every_law_carries_on_after_a_cut_at_1km(law):
    # the measurement the guide quotes, for every shipped law on the remaining tether:
    # paper-1km-two, tether 2 cut at 0.5 orbit, 3 orbits
    s = _cut("paper-1km-two")
    r = tc.simulate(s, 3.0, controller=law, points_per_orbit=300)
    eq = tc.equilibrium(s)
    after = r.theta > 2 * math.pi * 0.5 + s.orbit.rate_rad_s * load_period(law)
    assert np.all(np.abs(r.length_m[after] / (eq.length_m) - 1.0) < 0.10)
    assert r.strain[:, 0].max() < s.tethers[0].breaking_strain
    assert np.all(r.tension_n[after, 1] == 0.0)
    assert [e["kind"] for e in r.events].count("cut") == 1
    f = r.summary()["faults"][0]
    # (in closed loop the cut takes effect at the first controller sample at or after its time)
    period = load_period(law)
    assert f["tether"] == 2 and 0.0 <= f["time_s"] - f["requested_theta"] / s.orbit.rate_rad_s \
        <= period + 1e-6


def load_period(law):
    return tc.load_design(law).sample_period_s


@pytest.mark.parametrize("law, case", [("lqr-reel-rate", "paper-1km-two"),
                                       ("lqr-tension", "paper-1km-two"),
                                       ("rate-damping", "four-tether-1km"),
                                       ("onoff", "four-tether-1km")])
def test_the_compiled_cut_is_the_python_one(law, case):
    # (four tethers: the reduced on-off law still switches, among three, in the loop's numbering)
    s = _cut(case, Fault("tether-cut", 2, at_orbits=0.1))
    py, co = [tc.simulate(s, 0.2, controller=law, loop=loop, points_per_orbit=500)
              for loop in ("python", "compiled")]
    assert (py.controller["loop"], co.controller["loop"]) == ("python", "compiled")
    assert py.faults == co.faults
    assert py.controller["switches"] == co.controller["switches"]
    if law == "onoff":
        after = py.theta > py.faults[0]["theta"]
        assert set(np.unique(py.extra["switch_state"][after])) <= {1.0, 3.0, 4.0}
        assert len(np.unique(py.extra["switch_state"][after])) >= 2  # (it switches after the cut)
    np.testing.assert_allclose(co.state, py.state, rtol=1e-9, atol=1e-12)
    for key in py.extra:
        np.testing.assert_allclose(co.extra[key], py.extra[key], rtol=1e-7,
                                   atol=1e-9 * np.abs(py.extra[key]).max(), err_msg=key)


@pytest.mark.parametrize("law", ["lqr-tension", "lqr-reel-rate"])
def test_a_cut_tethers_reel_stops_and_its_length_stays(law):
    # after the cut the tether is gone: its reel no longer turns, its length stays what it was
    # (a servo's reel length is not the distance that no tension stretches), and no reel travel
    # is counted for it
    s = _cut("paper-1km-two", Fault("tether-cut", 2, at_orbits=0.1))
    r = tc.simulate(s, 0.3, controller=law, points_per_orbit=500)
    after = r.theta > r.faults[0]["theta"] + s.orbit.rate_rad_s * 1.0  # (one sample on)
    assert np.ptp(r.unstretched_length_m[after, 1]) == 0.0
    before = tc.simulate(s.replace(faults=()), 0.1 + 1.0 / 5300, controller=law,
                         points_per_orbit=500)
    assert r.controller["reel_travel_m"][1] <= before.controller["reel_travel_m"][1] + 1e-6


def test_a_saved_case_keeps_its_faults():
    s = _cut("paper-1km-two")
    assert system_from_dict(s.to_dict()).faults == s.faults


@pytest.mark.parametrize("case, law", [("paper-100km-two", "lqr-reel-rate"),
                                       ("paper-100km-two", "lqr-tension"),
                                       ("paper-1km-two", "lqr-reel-rate")])
def test_the_ekf_carries_on_through_a_cut_compiled_as_in_python(case, law):
    # from the cut on, the filter's model has the tether cut (the same actuator table) and its
    # update leaves out the cut tether's load cell (and encoder): the compiled loop against the
    # Python one around filterpy, to the round-off the estimate carries (test_ekfloop), and the
    # filter stays consistent after the cut (mean NEES of the 6 states within [1, 12] over the
    # 0.2 orbit after it, from these seeds: 6.1, 4.2 and 1.5 measured)
    s = _cut(case, Fault("tether-cut", 2, at_orbits=0.1))
    py, co = [tc.simulate(s, 0.3, controller=law, estimator="ekf", loop=loop, seed=3,
                          points_per_orbit=400) for loop in ("python", "compiled")]
    assert (py.controller["loop"], co.controller["loop"]) == ("python", "compiled")
    assert py.faults == co.faults and py.faults[0]["theta"] is not None
    np.testing.assert_allclose(co.alpha_rad, py.alpha_rad, rtol=0, atol=1e-10)
    for key in ("nis", "alpha_err"):
        a, b = py.estimator_trace[key], co.estimator_trace[key]
        np.testing.assert_allclose(b, a, rtol=1e-5, atol=1e-7 * np.abs(a).max(), err_msg=key)
    assert co.estimator["gated"] == py.estimator["gated"] and not co.estimator["diverged"]
    tr = co.estimator_trace
    after = tr["theta"] > co.faults[0]["theta"]
    assert 1.0 < np.mean(tr["nees"][after]) < 12.0
    assert np.all(tr["used"][after])


@pytest.mark.parametrize("case", ["paper-1km-two", "paper-100km-two"])
def test_the_ukf_carries_on_through_a_cut_compiled_as_in_python(case):
    # the unscented filter's points run on the same actuator table (the tether cut from the cut
    # on) and its update leaves the cut tether's load cell out (a NaN reading, skipped): the
    # compiled loop against the Python one around filterpy's UKF, and the one reading left
    # consistent with its predicted variance (mean NIS of one reading: 1)
    s = _cut(case, Fault("tether-cut", 2, at_orbits=0.1))
    py, co = [tc.simulate(s, 0.3, controller="lqr-reel-rate", estimator="ukf", loop=loop,
                          seed=2, points_per_orbit=400) for loop in ("python", "compiled")]
    assert (py.controller["loop"], co.controller["loop"]) == ("python", "compiled")
    np.testing.assert_allclose(co.alpha_rad, py.alpha_rad, rtol=0, atol=1e-10)
    np.testing.assert_allclose(co.extra["alpha_est_rad"], py.extra["alpha_est_rad"], rtol=0,
                               atol=1e-9)
    tr = co.estimator_trace
    after = tr["theta"] > co.faults[0]["theta"]
    # NIS of one reading over about a thousand samples: mean 1, sd about 0.05
    assert np.mean(tr["nis"][after]) == pytest.approx(1.0, abs=0.25)
    assert not co.estimator["diverged"] and co.estimator["flagged_samples"] == [0, 0]


def test_the_embedded_law_is_the_law_of_the_tethers_that_remain():
    s = tc.case("four-tether-100km")
    keep = [0, 2, 3]
    reduced = s.replace(tethers=tuple(s.tethers[j] for j in keep))
    inner = assemble_controller("lqr-reel-rate", reduced, remaining=True)[0]
    outer = embed_linear(inner, keep, 4)
    wrapped = Reduced(inner, keep, 4)
    rng = np.random.default_rng(2)
    eq = tc.equilibrium(s)
    for _ in range(5):
        x = np.concatenate([eq.state[:6] * 0 + rng.normal(0, 1e-3, 6) + [0, 0, 1, 0, 0, 0],
                            eq.state[6:10] + rng.normal(0, 1e-3, 4)])
        lam = rng.uniform(0.5, 2.0, 4)
        meas = Measurement(0.0, x, lam)
        sel = signal_selection(keep, 4)
        small = sel @ np.concatenate([x, lam])
        want = np.zeros(4)
        want[keep] = inner.command(Measurement(0.0, small[:9], small[9:]))
        np.testing.assert_allclose(outer.command(meas), want, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(wrapped.command(meas), want, rtol=1e-12, atol=1e-15)


def test_a_cut_in_the_last_sample_of_a_run_is_listed_as_not_taking_effect():
    # the cut's controller sample (the first at or after it) comes after the run's end
    s = tc.case("paper-1km-two")
    end_s = 10.5  # a 1 s law samples at 10 s, then ends at 10.5 s
    orbits = end_s * s.orbit.rate_rad_s / (2 * math.pi)
    r = tc.simulate(s.replace(faults=(Fault("tether-cut", 2, at_time_s=10.2),)), orbits,
                    controller="lqr-reel-rate", points_per_orbit=5000)
    assert r.faults[0]["theta"] is None and r.faults[0]["requested_theta"] > 0
    assert "cut" not in [e["kind"] for e in r.events]
    uncut = tc.simulate(s, orbits, controller="lqr-reel-rate", points_per_orbit=5000)
    np.testing.assert_array_equal(r.state, uncut.state)
