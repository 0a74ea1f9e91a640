"""Eccentric orbits: the frame's rate and gravity gradient along the orbit, checked against an
inertial-frame formulation and against the rigid dumbbell's pitch equation."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.app.cli import main
from tethercontrol.model.orbit import frame_terms, true_anomaly
from tethercontrol.problem.parameters import Orbit


def _case(name, e, *sets):
    return tc.load_case(name, ["orbit.altitude_m=220e3", f"orbit.eccentricity={e}", *sets])


def _kepler_nu(mean, e):
    """The true anomaly by scipy's root finder (independent of the package's Newton)."""
    turns = math.floor((mean + math.pi) / (2 * math.pi))
    m = mean - 2 * math.pi * turns
    E = brentq(lambda E: E - e * math.sin(E) - m, -math.pi - 1, math.pi + 1, xtol=1e-15)
    nu = 2 * math.atan2(math.sqrt(1 + e) * math.sin(E / 2), math.sqrt(1 - e) * math.cos(E / 2))
    return nu + 2 * math.pi * turns


def test_the_anomaly_and_the_frame_terms():
    for e in (0.0, 0.05, 0.6):
        for M in (-7.0, -1.0, 0.0, 0.3, 3.1, 10.0):
            assert true_anomaly(M, e) == pytest.approx(_kepler_nu(M, e), abs=1e-12)
    w, dw, k = frame_terms(1.3, 0.0, 0.0)
    assert (w, dw, k) == (1.0, 0.0, 1.0)  # circular: Hill's equations
    # w = nu' by differences of the anomaly, and k = w^2 / (1 + e cos nu) (mu / R^3 / n^2)
    e, th, h = 0.2, 0.7, 1e-6
    w, dw, k = frame_terms(th, e, 0.0)
    assert w == pytest.approx((true_anomaly(th + h, e) - true_anomaly(th - h, e)) / (2 * h),
                              rel=1e-8)
    w_p, w_m = frame_terms(th + h, e, 0.0)[0], frame_terms(th - h, e, 0.0)[0]
    assert dw == pytest.approx((w_p - w_m) / (2 * h), rel=1e-7)
    assert k == pytest.approx(w * w / (1 + e * math.cos(true_anomaly(th, e))), rel=1e-14)


def test_a_free_subsatellite_moves_as_the_inertial_frames_linearized_two_body_problem():
    # an independent formulation: the relative motion integrated in the inertial frame under
    # the linearized gravity about the orbiter's Keplerian ellipse, then turned into the
    # orbital frame (x0 the orbit normal, y0 radial, z0 along the flight); the tethers stay
    # slack (the subsatellite starts 10 km inside their unstretched length), so no force acts
    e = 0.1
    s = _case("paper-100km-two", e, "initial.length_m=90000", "orbit.true_anomaly_rad=0.4")
    r = tc.simulate(s, 0.02, points_per_orbit=5000)
    assert np.all(r.tension_n == 0.0)
    m0 = s.orbit.mean_anomaly0_rad
    y0 = r.state[0, :6]

    def basis(nu):  # rows: x0, y0, z0 in inertial coordinates
        return np.array([[0.0, 0.0, 1.0], [math.cos(nu), math.sin(nu), 0.0],
                         [-math.sin(nu), math.cos(nu), 0.0]])

    nu0 = _kepler_nu(m0, e)
    w0 = (1 + e * math.cos(nu0)) ** 2 / (1 - e * e) ** 1.5
    x, y, z, vx, vy, vz = y0
    Q0 = basis(nu0)
    p_in = Q0.T @ np.array([x, y, z])
    v_in = Q0.T @ np.array([vx, vy - w0 * z, vz + w0 * y])

    def rhs(th, u):
        nu = _kepler_nu(th + m0, e)
        k = (1 + e * math.cos(nu)) ** 3 / (1 - e * e) ** 3
        rhat = np.array([math.cos(nu), math.sin(nu), 0.0])
        p = u[:3]
        return np.concatenate([u[3:], -k * (p - 3.0 * (rhat @ p) * rhat)])

    sol = solve_ivp(rhs, (0.0, r.theta[-1]), np.concatenate([p_in, v_in]), t_eval=r.theta,
                    rtol=1e-12, atol=1e-14, method="DOP853")
    ref = np.array([basis(_kepler_nu(th + m0, e)) @ sol.y[:3, i] for i, th in enumerate(r.theta)])
    scale = np.max(np.abs(ref))
    assert np.max(np.abs(r.state[:, :3] - ref)) <= 1e-8 * scale
    # and the run is not Hill's: the circular orbit's motion differs at once
    c = tc.simulate(tc.load_case("paper-100km-two", ["initial.length_m=90000"]), 0.02,
                    points_per_orbit=5000)
    assert np.max(np.abs(c.state[:, :3] - ref)) > 1e-4 * scale


def test_pitch_forced_by_eccentricity_is_the_rigid_dumbbells():
    # Modi and Brereton's planar dumbbell on an eccentric orbit, with the true anomaly nu as
    # the independent variable: (1 + e cos nu) a'' - 2 e sin nu (1 + a') + 3 sin a cos a = 0.
    # At 100 km the two tethers' offsets and stretch are small: from rest at perigee the
    # forced swing (about 0.08 rad at e = 0.05) is the dumbbell's to within 1 %
    for e in (0.01, 0.05):
        s = _case("paper-100km-two", e, "initial.alpha_dtheta=0", "initial.gamma_dtheta=0")
        r = tc.simulate(s, 1.0, points_per_orbit=1000)
        nu = np.array([_kepler_nu(t, e) for t in r.theta])

        def f(v, a, e=e):
            c = 1 + e * math.cos(v)
            return [a[1], (2 * e * math.sin(v) * (1 + a[1]) - 3 * math.sin(a[0]) * math.cos(a[0]))
                    / c]

        ref = solve_ivp(f, (0.0, nu[-1]), [0.0, 0.0], t_eval=nu, rtol=1e-11, atol=1e-13).y[0]
        amp = np.max(np.abs(ref))
        assert np.max(np.abs(r.alpha_rad - ref)) <= 0.01 * amp
        assert np.max(np.abs(r.alpha_rad)) == pytest.approx(amp, rel=0.01)
    assert 0.07 < amp < 0.085  # (e = 0.05: the "about 0.08 rad")


def test_the_history_has_the_true_anomaly(tmp_path):
    s = _case("paper-1km-two", 0.05, "orbit.true_anomaly_rad=1.0")
    r = tc.simulate(s, 0.5, points_per_orbit=200)
    nu = r.columns()["true_anomaly_rad"]
    assert nu[0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(nu) > 0)
    assert nu[-1] == pytest.approx(_kepler_nu(s.orbit.mean_anomaly0_rad + math.pi, 0.05),
                                   abs=1e-10)
    c = tc.simulate(tc.case("paper-1km-two"), 0.5, points_per_orbit=200)
    np.testing.assert_allclose(c.columns()["true_anomaly_rad"], c.theta, rtol=0, atol=1e-12)


def test_laws_and_the_ekf_run_on_an_eccentric_orbit():
    # the laws are designed on the circular orbit of the same mean motion (orbit-averaged) and
    # run on the eccentric plant; the EKF's model is the plant's, eccentric
    # (measured, 3 orbits from the paper's start, last orbit: 0.080 rad free, 0.056 under the
    # orbit-averaged LQR; 0.059 and 0.0016 on the circular orbit: the LQR, designed without
    # the forcing at the orbital rate, takes only part of it out)
    s = _case("paper-100km-two", 0.05)
    free = tc.simulate(s, 3.0, points_per_orbit=300)
    ctrl = tc.simulate(s, 3.0, controller="lqr-reel-rate", points_per_orbit=300)
    last = ctrl.theta > 4 * math.pi
    assert np.max(np.abs(ctrl.alpha_rad[last])) < 0.8 * np.max(np.abs(free.alpha_rad[last]))
    law = tc.bind_design(tc.load_design("lqr-reel-rate"), s)
    assert law.system.orbit.eccentricity == 0.0
    est = tc.simulate(s, 0.2, controller="lqr-reel-rate", estimator="ekf", points_per_orbit=300)
    assert not est.estimator["diverged"] and est.controller["loop"] == "compiled"
    assert est.estimator["rms_alpha_error_rad"] < 1e-3


@pytest.mark.parametrize("sets, fragment", [
    (["orbit.eccentricity=1.0"], r"orbit.eccentricity must be in \[0, 1\)"),
    (["orbit.eccentricity=-0.1"], r"orbit.eccentricity must be in \[0, 1\)"),
    (["orbit.eccentricity=0.05"], "puts the perigee inside the Earth"),  # (the paper's rate)
    (["orbit.true_anomaly_rad=4"], r"orbit.true_anomaly_rad must be in \[-pi, pi\]"),
])
def test_bad_orbits_are_refused_in_one_line(sets, fragment, capsys, tmp_path):
    with pytest.raises(ConfigurationError, match=fragment):
        tc.load_case("paper-1km-two", sets)
    code = main(["simulate", "paper-1km-two", "--orbits", "0.1", "--out", str(tmp_path / "o")]
                + [a for x in sets for a in ("--set", x)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1


def test_linear_models_of_an_eccentric_orbit_are_refused_saying_why():
    s = _case("paper-1km-two", 0.05)
    with pytest.raises(ConfigurationError, match="a periodic libration, not an equilibrium"):
        tc.modes(s)
    with pytest.raises(ConfigurationError, match="a periodic libration, not an equilibrium"):
        tc.equilibrium(s)
    assert Orbit.from_altitude(220e3, 0.05).circular().eccentricity == 0.0


@pytest.mark.parametrize("case", ["paper-1km-two", "paper-100km-two"])
def test_on_a_circular_orbit_the_multipliers_are_exp_lambda_T(case):
    s = tc.case(case)
    sol = tc.periodic_solution(s)
    assert sol.exists and sol.iterations == 1  # (the rest state is the periodic solution)
    for m, ref in zip(tc.floquet(s, sol), tc.modes(s), strict=True):
        assert m.name == ref.name
        assert m.multiplier == pytest.approx(np.exp(ref.eigenvalue * 2 * math.pi), abs=1e-8)
        assert m.exponent == pytest.approx(ref.eigenvalue, abs=1e-8)


def test_the_forced_libration_and_its_floquet_modes_at_100km():
    # the linearized dumbbell's forced libration is alpha = e sin(nu) to first order in e
    # ((1 + e cos nu) a'' - 2 e sin nu (1 + a') + 3 a = 0: a'' + 3 a = 2 e sin nu); undamped,
    # the flow keeps volume (det Phi = 1, Liouville) and a stable libration has every
    # multiplier on the unit circle
    e = 0.01
    s = _case("paper-100km-two", e)
    sol = tc.periodic_solution(s)
    assert sol.exists and sol.residual <= 1e-11
    assert np.max(np.abs(sol.alpha_rad)) == pytest.approx(e, rel=0.02)
    nu = np.array([_kepler_nu(t, e) for t in sol.theta])
    assert np.max(np.abs(sol.alpha_rad - e * np.sin(nu))) <= 0.03 * e
    assert np.linalg.det(sol.monodromy) == pytest.approx(1.0, abs=1e-8)
    modes = tc.floquet(s, sol)
    assert [m.name for m in modes] == [m.name for m in tc.modes(_case("paper-100km-two", 0.0))]
    for m in modes:
        assert abs(m.multiplier) == pytest.approx(1.0, abs=1e-8) and m.to_dict()["stable"]
    pitch = next(m for m in modes if m.name == "pitch")
    assert abs(pitch.exponent.imag - pitch.circular.imag) < 0.01  # (continued from e = 0)


def test_modes_prints_the_floquet_modes_or_says_why_there_are_none(capsys):
    sets = ["--set", "orbit.altitude_m=220e3", "--set", "orbit.eccentricity=0.05"]
    assert main(["modes", "paper-100km-two", *sets, "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["periodic"]["exists"] and [m["name"] for m in rep["floquet"]] == [
        "pitch", "roll", "longitudinal"]
    assert all(len(m["multiplier"]) == 2 and len(m["exponent"]) == 2 for m in rep["floquet"])
    assert main(["modes", "paper-1km-two", *sets]) == 0
    out = capsys.readouterr().out
    assert "no periodic solution: none found on the taut branch" in out


def test_a_reel_law_about_the_libration_follows_it_and_reels_less():
    # (measured, 3 orbits from the paper's start at e = 0.05: 0.021 rad off the libration about
    # the vertical, 0.0006 about it; reel travel 30 km against 7 km)
    import dataclasses

    s = _case("paper-100km-two", 0.05)
    d = tc.load_design("lqr-reel-rate")
    about = dataclasses.replace(d, params={**d.params, "reference": "periodic"})
    sol = tc.periodic_solution(s)
    runs = [tc.simulate(s, 2.0, controller=x, points_per_orbit=200) for x in (d, about)]
    off = []
    for r in runs:
        last = r.theta > 2 * math.pi
        ref = np.interp(np.mod(r.theta, 2 * math.pi), sol.theta, sol.alpha_rad)
        off.append(float(np.max(np.abs((r.alpha_rad - ref)[last]))))
    assert off[1] < 0.2 * off[0]
    assert sum(runs[1].controller["reel_travel_m"]) < 0.5 * sum(runs[0].controller["reel_travel_m"])
    assert runs[1].controller["loop"] == "compiled" and runs[0].controller["loop"] == "compiled"
    law = tc.bind_design(about, s)
    assert law.params["reference"] == "periodic"
    with pytest.raises(ConfigurationError, match="has no periodic solution"):
        tc.bind_design(about, _case("paper-1km-two", 0.05))
    # on a circular orbit the libration is the rest state: the law is the plain one, compiled
    assert tc.simulate(tc.case("paper-1km-two"), 0.05, controller=about).controller["loop"] == \
        "compiled"


def test_a_tension_law_about_the_libration_feeds_its_tensions_forward():
    # the tension LQR about the libration commands the libration's tensions plus its feedback:
    # along the libration it holds the subsatellite on it (measured, 2 orbits from rest at
    # perigee at e = 0.05, last orbit: 0.024 rad off the libration about the vertical, 0.0010
    # about it)
    import dataclasses

    s = tc.load_case("paper-100km-two", ["orbit.altitude_m=220e3", "orbit.eccentricity=0.05",
                                         "initial.alpha_dtheta=0", "initial.gamma_dtheta=0"])
    d = tc.load_design("lqr-tension")
    about = dataclasses.replace(d, params={**d.params, "reference": "periodic"})
    sol = tc.periodic_solution(s)
    off = []
    for x in (d, about):
        r = tc.simulate(s, 2.0, controller=x, points_per_orbit=200)
        last = r.theta > 2 * math.pi
        ref = np.interp(np.mod(r.theta, 2 * math.pi), sol.theta, sol.alpha_rad)
        off.append(float(np.max(np.abs((r.alpha_rad - ref)[last]))))
    assert off[1] < 0.1 * off[0]
    # the command along the libration is its tension: the law at the libration's own signals
    law = tc.bind_design(about, s)
    from tethercontrol.loop.controller import measure

    k = 37
    m = measure(sol.theta[k], sol.states[k], sol.tensions[k])
    law.controller.reset()
    np.testing.assert_allclose(law.controller.command(m), sol.tensions[k], rtol=1e-9)


@pytest.mark.parametrize("law", ["lqr-reel-rate", "lqr-tension"])
def test_the_compiled_loop_about_the_libration_is_the_python_one(law):
    # the law about the periodic reference runs compiled (the reference's table inside the
    # linear law: tethercontrol.loop.law_kernel.linear_law); its Python command is the reference,
    # here through a cut of tether 2 at 0.3 orbit too, after which the law bound again to
    # tether 1 follows that case's own libration (measured: 1e-14 rad apart at most, on a swing
    # of 0.06 rad)
    import dataclasses

    from tethercontrol.problem.faults import Fault

    s = _case("paper-100km-two", 0.05)
    d = tc.load_design(law)
    about = dataclasses.replace(d, params={**d.params, "reference": "periodic"})
    compiled = []
    for case in (s, s.replace(faults=(Fault("tether-cut", 2, at_orbits=0.3),))):
        a, b = (tc.simulate(case, 0.6, controller=about, points_per_orbit=100, loop=loop)
                for loop in ("compiled", "python"))
        compiled.append(a)
        assert a.controller["loop"] == "compiled" and b.controller["loop"] == "python"
        assert np.max(np.abs(a.alpha_rad - b.alpha_rad)) <= 1e-11 * np.max(np.abs(b.alpha_rad))
        np.testing.assert_allclose(a.tension_n, b.tension_n, rtol=0,
                                   atol=1e-9 * np.max(b.tension_n))
        assert len(a.faults) == len(case.faults)
    # a reference that moves the law: the same run about the vertical is another one
    plain = tc.simulate(s, 0.6, controller=d, points_per_orbit=100)
    assert np.max(np.abs(plain.alpha_rad - compiled[0].alpha_rad)) > 1e-3


def test_the_beads_run_the_same_frame():
    # tethers of very little mass (1 kg/m^3, 4 beads) against the massless model, both on the
    # eccentric orbit: the beads' own frame terms are those of the subsatellite's (a bead model
    # whose beads kept Hill's equations would feel a different gravity gradient)
    e = 0.05
    light = _case("paper-100km-two", e, "tether.1.density_kg_m3=1", "tether.2.density_kg_m3=1",
                  "tether.1.beads=4", "tether.2.beads=4")
    a = tc.simulate(light, 0.3, points_per_orbit=300)
    b = tc.simulate(_case("paper-100km-two", e), 0.3, points_per_orbit=300)
    assert np.max(np.abs(a.alpha_rad - b.alpha_rad)) <= 1e-3 * np.max(np.abs(b.alpha_rad))
    c = tc.simulate(tc.load_case("paper-100km-two", ["tether.1.density_kg_m3=1",
                                                     "tether.2.density_kg_m3=1",
                                                     "tether.1.beads=4", "tether.2.beads=4"]),
                    0.3, points_per_orbit=300)
    assert np.max(np.abs(a.alpha_rad - c.alpha_rad)) > 0.05 * np.max(np.abs(b.alpha_rad))
