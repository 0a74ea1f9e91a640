"""Analytic and paper reference values for the nonlinear model (each with its source)."""

import dataclasses
import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.model import massless
from tethercontrol.problem.build import build_problem


def zero_crossing_frequency(theta, x):
    """Mean angular frequency (per radian of orbit angle) from upward zero crossings."""
    i = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    t = theta[i] - x[i] * (theta[i + 1] - theta[i]) / (x[i + 1] - x[i])
    return 2 * math.pi * (t.size - 1) / (t[-1] - t[0])


def single_tether_frequencies(system):
    """Our derivation: linearizing Eq. (13) and Eq. (11) about the vertical for one tether
    (or coincident ones) gives u'' + k u - 2 a' = 0, a'' + 3 a + 2 u' = 0 with u = dl/l_e and
    k = EA/(m Omega^2 L0) - 3, so omega^4 - (k + 7) omega^2 + 3 k = 0. Returns (pitch, length)."""
    ea = sum(t.axial_stiffness_n for t in system.tethers)
    k = ea / (system.subsatellite.mass_kg * system.orbit.rate_rad_s**2
              * system.tethers[0].length_m) - 3.0
    disc = math.sqrt((k + 7.0) ** 2 - 12.0 * k)
    return math.sqrt(((k + 7.0) - disc) / 2.0), math.sqrt(((k + 7.0) + disc) / 2.0)


@pytest.mark.parametrize("name", ["paper-1km-single", "paper-100km-single"])
def test_equilibrium_tension_is_3_m_omega2_L(name):
    # Paper, Results: steady-state tension in a vertical tether (massless) is 3 m Omega^2 L.
    s = tc.case(name)
    length = tc.equilibrium_length_m(s)
    r = tc.simulate(s.replace(initial=tc.InitialState()), orbits=0.01, points_per_orbit=200)
    expected = 3 * s.subsatellite.mass_kg * s.orbit.rate_rad_s**2 * length
    # the tension is EA * (l/l0 - 1): forming the strain costs eps_machine / strain in relative
    # precision (strain 8e-6 at 1 km), so that, times a small factor, is the tolerance
    strain = r.strain[0, 0]
    assert r.tension_n[0].sum() == pytest.approx(expected, rel=20 * np.finfo(float).eps / strain)
    # at rest in equilibrium nothing moves: length and tension stay put to the tolerance
    assert np.ptp(r.length_m) < 1e-8 * length
    assert np.ptp(r.tension_n.sum(axis=1)) < 1e-6 * expected


def test_the_remembered_rest_length_is_the_cases_own():
    # Rest lengths are solved once per case and attitude and then remembered: a case that
    # differs in one tether's stiffness, or another attitude, is solved again, and each gives
    # what a fresh solve gives.
    from tethercontrol.problem.initial import _equilibrium_length_m

    s = tc.case("paper-1km-two")
    t0 = s.tethers[0]
    stiffer = s.replace(tethers=(dataclasses.replace(t0, area_factor=2 * t0.area_factor),
                                 s.tethers[1]))
    for system, alpha in [(s, 0.0), (stiffer, 0.0), (s, 0.1), (s, 0.0)]:
        got = tc.equilibrium_length_m(system, alpha)
        assert got == _equilibrium_length_m(system, alpha, 0.0, 0.0, 0.0)
    assert tc.equilibrium_length_m(stiffer) < tc.equilibrium_length_m(s)


def test_paper_mean_tensions(run_1km_two, run_100km_two):
    # Paper, Results: ~63 N at 100 km (31.5 N per tether), 0.63 N at 1 km; both are rounded
    # values of 3 m Omega^2 L = 62.66 N and 0.6266 N, so 1 % is the paper's own precision.
    assert run_100km_two.tension_n.sum(axis=1).mean() == pytest.approx(63.0, rel=0.01)
    assert run_100km_two.tension_n.mean(axis=0) == pytest.approx([31.5, 31.5], rel=0.01)
    assert run_1km_two.tension_n.sum(axis=1).mean() == pytest.approx(0.63, rel=0.01)


def test_symmetric_offsets_share_the_mean_load(run_100km_two):
    # Offsets at c = +-5 m: the tension difference is odd in alpha (l_j ~ l + c_j alpha), so over
    # whole pitch cycles the mean tensions are equal; 2 orbits hold 3.5 cycles, leaving a
    # residual of order (half a cycle)/(run) times the 1 % swing: 0.3 %.
    t1, t2 = run_100km_two.tension_n.mean(axis=0)
    assert t1 == pytest.approx(t2, rel=3e-3)


def _small_run(name, orbits, **ini):
    s = tc.case(name)
    s = s.replace(initial=tc.InitialState(**ini))
    return s, tc.simulate(s, orbits=orbits, points_per_orbit=4000)


def test_small_amplitude_pitch_frequency_single_tether():
    # Pitch of a single tether: sqrt(3) orbital rates for a rigid tether (classical result, e.g.
    # Misra & Modi's review, the paper's ref. 2), lowered by elasticity as derived above.
    s, r = _small_run("paper-100km-single", 3.0, alpha_dtheta=1e-4)
    w_pitch, _ = single_tether_frequencies(s)
    measured = zero_crossing_frequency(r.theta, r.alpha_rad)
    assert measured == pytest.approx(w_pitch, rel=2e-5)
    # the elastic correction is real: it is 60 times the tolerance here
    assert abs(w_pitch - math.sqrt(3)) > 1e-3
    s, r = _small_run("paper-1km-single", 3.0, alpha_dtheta=1e-4)
    assert zero_crossing_frequency(r.theta, r.alpha_rad) == pytest.approx(math.sqrt(3), rel=2e-5)


def test_small_amplitude_roll_frequency_single_tether():
    # Roll: gamma'' + [(alpha' + 1)^2 + 3 cos^2 alpha] sin g cos g = 0 (Eq. 12, no offsets), so
    # omega = 2 orbital rates, not changed by elasticity at first order.
    for name in ("paper-1km-single", "paper-100km-single"):
        _, r = _small_run(name, 3.0, gamma_dtheta=1e-4)
        assert zero_crossing_frequency(r.theta, r.gamma_rad) == pytest.approx(2.0, rel=2e-5)


def test_longitudinal_elastic_frequency_single_tether():
    # Our derived formula (see single_tether_frequencies); 100 km: omega ~ 43.4 orbital rates.
    s = tc.case("paper-100km-single")
    l_eq = tc.equilibrium_length_m(s)
    s = s.replace(initial=tc.InitialState(length_m=l_eq + 0.01))
    r = tc.simulate(s, orbits=0.5, points_per_orbit=20000)
    _, w_len = single_tether_frequencies(s)
    measured = zero_crossing_frequency(r.theta, r.length_m - l_eq)
    assert measured == pytest.approx(w_len, rel=1e-4)
    assert w_len == pytest.approx(43.37, abs=0.01)


def test_jacobi_integral_is_conserved(run_1km_two):
    # Constant lengths, no damping: C = T_rel + V_eff + V_s is an integral of the motion
    # (see massless.jacobi_integral), through every slack/taut transition. At rtol 1e-9 over
    # 2 orbits the drift stays below 1e-9 of the potential term (|V_eff| ~ 1.5).
    prob = build_problem(run_1km_two.system)
    c = massless.jacobi_integral(run_1km_two.state, prob.P, prob.delta)
    assert len(run_1km_two.events) > 10
    assert np.max(np.abs(c - c[0])) < 1.5e-9


def test_damping_dissipates_and_never_pushes():
    # Kelvin-Voigt damping: the Jacobi integral can only decrease; the tension stays >= 0.
    s = tc.case("paper-1km-two")
    damped = tuple(
        tc.Tether(attachment_m=t.attachment_m, length_m=t.length_m, youngs_modulus_pa=2e11,
                  diameter_m=0.5e-3, damping_s=0.5, label=f"tether.{j}")
        for j, t in enumerate(s.tethers, 1)
    )
    s = s.replace(tethers=damped)
    r = tc.simulate(s, orbits=0.5)
    prob = build_problem(s)
    c = massless.jacobi_integral(r.state, prob.P, prob.delta)
    assert np.all(np.diff(c) <= 1e-12)
    assert c[-1] < c[0] - 1e-9
    assert r.tension_n.min() >= 0.0
    undamped = tc.simulate(tc.case("paper-1km-two"), orbits=0.5)

    def vibration(res):
        # tether 1 carries the whole load for theta in (0.02, 1.7) rad; the elastic vibration is
        # what is left after removing a smooth cubic trend over (0.5, 1.5) rad
        m = (res.theta > 0.5) & (res.theta < 1.5)
        t = res.tension_n[m, 0]
        trend = np.polyval(np.polyfit(res.theta[m], t, 3), res.theta[m])
        return np.std(t - trend)

    # damping ratio of the 1 km mode with eta = 0.5 s is about 0.18: the vibration is gone long
    # before theta = 0.5 rad (about 45 elastic periods)
    assert vibration(r) < 0.02 * vibration(undamped)
