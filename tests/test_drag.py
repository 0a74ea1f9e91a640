"""Air drag: the trailing rest state, the drag's force and slope, the bead model's drag, the
atmosphere's profiles and what the case file refuses."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import fsolve

import tethercontrol as tc
from tethercontrol.app import cli
from tethercontrol.errors import ConfigurationError
from tethercontrol.linear.beadmodes import bead_equilibrium
from tethercontrol.model import drag, massless
from tethercontrol.problem.atmosphere import Atmosphere, orbit_averaged
from tethercontrol.problem.build import build_problem

#: WGS 84 (NIMA TR8350.2): GM with the atmosphere [m^3/s^2] and the equatorial radius [m]
MU, R_E = 3.986004418e14, 6378137.0
#: the Earth's rotation rate [rad/s] (IERS Conventions 2010)
W_E = 7.292115e-5
#: an exponential air of about the density the US Standard Atmosphere 1976 gives at 120 km
#: (2.22e-8 kg/m^3) with a scale height of 8 km
EXP = ["atmosphere.model=exponential", "atmosphere.density_kg_m3=2e-8",
       "atmosphere.reference_altitude_m=120e3", "atmosphere.scale_height_m=8e3"]
MSIS = ["atmosphere.model=nrlmsis", 'atmosphere.date="2026-06-21T12:00"', "atmosphere.f107=150",
        "atmosphere.ap=15"]


def _rho(h, rho0=2e-8, h0=120e3, H=8e3):
    return rho0 * math.exp(-(h - h0) / H)


def test_the_trailing_rest_state_is_the_force_balance_in_the_orbit_plane():
    # independent reference: the subsatellite of the paper's single-tether 100 km case (both
    # attachments at the centre of mass) at r = L (0, -cos a, -sin a), balanced in SI between
    # the tension EA (L / L0 - 1) along the tether, the gravity gradient 3 m W^2 y and the drag
    # -rho Cd A |V| V / 2 of its speed through still air V = W x (R y0 + r) =
    # W (0, L sin a, R - L cos a), solved for (a, L) with scipy
    s = tc.load_case("paper-100km-single", EXP + ["subsatellite.drag_area_m2=2.0",
                                                  "tether.drag_coefficient=0"])
    eq = tc.equilibrium(s)
    W = s.orbit.rate_rad_s
    R = (MU / W**2) ** (1 / 3)
    m = s.subsatellite.mass_kg
    EA = sum(t.axial_stiffness_n for t in s.tethers)
    L0 = s.tethers[0].length_m

    def balance(x):
        a, L = x
        V = W * np.array([L * math.sin(a), R - L * math.cos(a)])
        D = -0.5 * _rho(R - R_E - L * math.cos(a)) * 2.2 * 2.0 * np.hypot(*V) * V
        T = EA * (L / L0 - 1.0)
        return [T * math.cos(a) - 3 * m * W**2 * L * math.cos(a) + D[0], T * math.sin(a) + D[1]]

    a, L = fsolve(balance, [0.05, L0 * (1 + 5e-4)], xtol=1e-12)
    assert eq.exists and eq.alpha_rad > 0.05  # trailing behind the vertical (alpha > 0: -z)
    assert eq.alpha_rad == pytest.approx(a, rel=1e-9)
    assert eq.length_m == pytest.approx(L, rel=1e-12)
    assert eq.residual < 1e-12


def test_a_run_from_the_trailing_rest_state_stays_there():
    s = tc.load_case("paper-100km-two", EXP + ["subsatellite.drag_area_m2=1.0"])
    eq = tc.equilibrium(s)
    rest = s.replace(initial=tc.InitialState(alpha_rad=eq.alpha_rad, gamma_rad=eq.gamma_rad,
                                             length_m=eq.length_m))
    r = tc.simulate(rest, 0.25, points_per_orbit=100)
    assert np.max(np.abs(r.alpha_rad - eq.alpha_rad)) < 1e-7
    assert np.max(np.abs(r.tension_n - np.array(eq.tensions_n))) < 1e-5 * max(eq.tensions_n)


def test_pitch_and_roll_are_damped_as_a_pendulum_in_still_air():
    # rigid pendulum under the drag's slope d(|V| V)/dV = |V| (I + e_V e_V^T): the along-track
    # (pitch) motion is damped at rho Cd A V / (2 m), the out-of-plane (roll) at half that, per
    # second; V = W (R - L). In a nearly uniform atmosphere (scale height 1000 km), where the
    # density's gradient couples no length change into the drag, and with a small drag (trailing
    # angle 1e-3 rad), to 1 %
    s = tc.load_case("paper-100km-single",
                     ["atmosphere.model=exponential", "atmosphere.density_kg_m3=2e-10",
                      "atmosphere.reference_altitude_m=120e3", "atmosphere.scale_height_m=1e6",
                      "subsatellite.drag_area_m2=2.0", "tether.drag_coefficient=0"])
    eq = tc.equilibrium(s)
    assert 1e-4 < eq.alpha_rad < 3e-3
    W = s.orbit.rate_rad_s
    R = (MU / W**2) ** (1 / 3)
    rho = 2e-10 * math.exp(-(R - R_E - eq.length_m - 120e3) / 1e6)
    k = rho * 2.2 * 2.0 * W * (R - eq.length_m) / (2 * s.subsatellite.mass_kg) / W  # per theta
    ev = np.linalg.eigvals(tc.linearize(s, eq).A)
    pitch = ev[np.argmin(np.abs(ev.imag - math.sqrt(3)))]
    roll = ev[np.argmin(np.abs(ev.imag - 2.0))]
    assert pitch.real == pytest.approx(-k, rel=1e-2)
    assert roll.real == pytest.approx(-k / 2, rel=1e-2)


def test_the_linear_model_in_air_is_the_slope_of_the_right_hand_side():
    s = tc.load_case("paper-100km-two", EXP + ["subsatellite.drag_area_m2=1.0"])
    eq = tc.equilibrium(s)
    prob = build_problem(s)
    A = tc.linearize(s, eq, inputs="reel-rate").A
    # the Cartesian Jacobian by central differences of the compiled right-hand side, taken to
    # the paper's coordinates as linearize does: T^-1 A_r T
    y = eq.state
    n = y.size
    Ar = np.empty((n, n))
    fp, fm = np.empty(n), np.empty(n)
    for i in range(n):
        h = 1e-7 * (1.0 if i < 6 else y[i])
        yp, ym = y.copy(), y.copy()
        yp[i] += h
        ym[i] -= h
        massless.state_derivative(0.0, yp, fp, prob.model, prob.act)
        massless.state_derivative(0.0, ym, fm, prob.model, prob.act)
        Ar[:, i] = (fp - fm) / (2 * h)
    from tethercontrol.linear.linearization import _position_jacobian
    J = _position_jacobian(eq.alpha_rad, eq.gamma_rad, float(np.linalg.norm(y[:3])))
    T = np.eye(n)
    T[:3, :3] = T[3:6, 3:6] = J
    np.testing.assert_allclose(np.linalg.solve(T, Ar @ T), A, rtol=1e-5, atol=1e-6 * np.abs(A).max())


def test_the_transition_matrix_in_air_is_the_flows_slope():
    # the filters' variational equations carry the drag's slope: Phi against central
    # differences of the flow over a tenth of an orbit
    from tethercontrol.integrate import integrator, sampleflow

    s = tc.load_case("paper-100km-two", EXP + ["subsatellite.drag_area_m2=1.0"])
    prob = build_problem(s)
    T = 0.2 * math.pi
    settings = integrator.Settings(1e-12, 1e-14, 10**7)

    def flow(x, var=False):
        if var:  # (as the filters integrate it)
            y = np.concatenate([x, prob.y0[6:], np.eye(6).ravel()])
            return sampleflow.flow_pieces(y, np.array([0.0, T]), prob.act[None].copy(),
                                          np.array([T]), 0.0, np.zeros(2), settings, prob.model,
                                          sampleflow.VAR_EQUATIONS).y
        return integrator.integrate(np.concatenate([x, prob.y0[6:]]), 0.0, T, T, 0.0,
                                    np.zeros(2), np.array([T]), settings, prob.model, prob.act,
                                    integrator.no_watch()).y

    x0 = prob.y0[:6]
    Phi = flow(x0, var=True)[8:].reshape(6, 6)
    for k in range(6):
        h = 1e-7 if k in (1, 4) else 1e-6  # (the radial column: the stretch is stiff)
        dx = np.zeros(6)
        dx[k] = h
        fd = (flow(x0 + dx)[:6] - flow(x0 - dx)[:6]) / (2 * h)
        assert np.max(np.abs(Phi[:, k] - fd)) <= 3e-5 * np.max(np.abs(fd)), k


def _lumped_against_quad(sets, density_at, breakpoints=None):
    """The quadrature against scipy's quad of the definition, int_0^1 f(s) s l ds, at a state
    with the tether swung and moving and the air turning; ``density_at(h [m])`` the density."""
    s = tc.load_case("paper-100km-single",
                     sets + ["atmosphere.corotating=true", "orbit.inclination_rad=0.9",
                             "orbit.argument_of_perigee_rad=0.4"])
    prob = build_problem(s)
    model = prob.model
    y = prob.y0.copy()
    y[:3] = [0.05, -0.95, -0.2]
    y[3:6] = [0.01, -0.02, 0.03]
    theta = 0.3
    air = drag.air_state(theta, model)
    got = np.array(drag.lumped_tether_drag(0, y, air, model))
    p = model[0]["P"]
    d = y[:3] - p
    ell = np.linalg.norm(d)
    e = d / ell
    R, Rdot, w, *Wvec = air
    h0 = R - model[0]["r_earth"]
    L = s.scaling.length_ref_m

    def f(sig, i):
        q = p + sig * d
        v = sig * y[3:6]
        V = np.array([v[0], Rdot + v[1] - w * q[2], R * w + v[2] + w * q[1]])
        V -= np.cross(Wvec, np.array([0.0, R, 0.0]) + q)
        Vn = V - (V @ e) * e
        rho = float(density_at(L * (h0 + q[1])))
        return -model[0]["cd_tether"] * rho * np.linalg.norm(Vn) * Vn[i] * sig * ell

    # (the profile's knots, where its slope changes, as the sigma at which the tether meets them)
    pts = None
    if breakpoints is not None:
        sig = (breakpoints / L - h0 - p[1]) / d[1]
        pts = sig[(sig > 0.0) & (sig < 1.0)]
    want = np.array([quad(f, 0.0, 1.0, args=(i,), epsabs=0, epsrel=1e-13, limit=400,
                          points=pts)[0] for i in range(3)])
    return got, want


def test_the_lumped_tether_drag_is_the_moment_integral():
    # in an exponential atmosphere, the density growing e^12 along the tether: to a few 1e-10
    got, want = _lumped_against_quad(EXP, _rho)
    np.testing.assert_allclose(got, want, rtol=2e-9)


def test_the_lumped_tether_drag_in_the_nrlmsis_profile():
    # the tabulated profile's slope changes at its knots, which the panels do not follow: the
    # quadrature is then good to about 1e-3 (measured 7e-4 with the orbiter at 200 km, where
    # the subsatellite is at 100 km and the scale height changes most along the tether)
    pytest.importorskip("pymsis")
    atm = Atmosphere(model="nrlmsis", date="2026-06-21T12:00", f107=150.0, ap=15.0)
    for h in (200e3, 300e3):
        got, want = _lumped_against_quad(MSIS + [f"orbit.altitude_m={h!r}"],
                                         atm.density_kg_m3_at, atm.profile()[0])
        np.testing.assert_allclose(got, want, rtol=2e-3)


def test_the_air_relative_velocity_is_the_inertial_one():
    # independent reference: the orbit in the Earth-centred inertial frame (a Keplerian ellipse,
    # node 0.3 rad), a point at q moving at q' in the orbital frame, and the air turning with the
    # Earth at w_E about the pole; its velocity through the air turned into the orbital frame
    rng = np.random.default_rng(1)
    for inc, argp, ecc in [(0.9, 0.4, 0.0), (2.3, -1.0, 0.0), (0.5, 0.7, 0.05)]:
        sets = EXP + ["atmosphere.corotating=true", f"orbit.inclination_rad={inc}",
                      f"orbit.argument_of_perigee_rad={argp}", "orbit.altitude_m=220e3",
                      f"orbit.eccentricity={ecc}"]
        s = tc.load_case("paper-100km-two", sets)
        model = build_problem(s).model
        L, n, a = s.scaling.length_ref_m, s.orbit.rate_rad_s, s.orbit.semi_major_axis_m
        theta = 1.1
        M = theta + model[0]["m0"]
        E = M
        for _ in range(50):
            E -= (E - ecc * math.sin(E) - M) / (1 - ecc * math.cos(E))
        nu = 2 * math.atan2(math.sqrt(1 + ecc) * math.sin(E / 2), math.sqrt(1 - ecc) * math.cos(E / 2))
        p = a * (1 - ecc**2)
        r = p / (1 + ecc * math.cos(nu))

        def R3(t):
            c, s_ = math.cos(t), math.sin(t)
            return np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])

        def R1(t):
            c, s_ = math.cos(t), math.sin(t)
            return np.array([[1, 0, 0], [0, c, -s_], [0, s_, c]])

        Q = R3(0.3) @ R1(inc) @ R3(argp)  # perifocal -> inertial
        rI = Q @ (r * np.array([math.cos(nu), math.sin(nu), 0.0]))
        vI = Q @ (math.sqrt(MU / p) * np.array([-math.sin(nu), ecc + math.cos(nu), 0.0]))
        h = np.cross(rI, vI)
        x0, y0 = h / np.linalg.norm(h), rI / np.linalg.norm(rI)
        C = np.vstack([x0, y0, np.cross(x0, y0)])  # inertial -> orbital frame
        q, v = rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.05
        qI, vqI = C.T @ (q * L), C.T @ (v * L * n)
        vel = vI + vqI + np.cross(np.linalg.norm(h) / r**2 * x0, qI)
        want = C @ (vel - np.cross([0.0, 0.0, W_E], rI + qI)) / (L * n)
        got = np.array(drag.relative_velocity(drag.air_state(theta, model), *q, *v))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.linalg.norm(want))


def test_the_beaded_tethers_drag_converges_to_the_lumped_massless_one():
    # nearly massless tethers (density 0.01 kg/m^3) with beads: their rest state in air, as the
    # bead count grows, approaches the massless tethers' with the lumped drag (the trailing
    # angle, 0.03 rad here, all from the tethers' drag: the subsatellite has none). The error
    # falls as 1 / n^2 (the lumped beads are a midpoint rule on a density growing e^12 along
    # the tether), and extrapolated to infinitely many beads (Richardson) it is within 1e-4
    # (measured: 0.052, 0.014, 0.0035 at 16, 32, 64 beads; the limit 1.3e-4)
    sets = ["atmosphere.model=exponential", "atmosphere.density_kg_m3=1.5e-9",
            "atmosphere.reference_altitude_m=120e3", "atmosphere.scale_height_m=8e3"]
    s = tc.load_case("paper-100km-two", sets)
    eq = tc.equilibrium(s)
    assert 0.01 < eq.alpha_rad < 0.05
    errors = []
    for n in (16, 32, 64):
        _, y = bead_equilibrium(s.replace(tethers=tuple(
            t.__class__(**{**t.__dict__, "density_kg_m3": 0.01, "beads": n}) for t in s.tethers)))
        errors.append(math.atan2(-y[2], -y[1]) / eq.alpha_rad - 1.0)
    assert 3.5 < errors[0] / errors[1] < 4.5 and 3.5 < errors[1] / errors[2] < 4.5
    assert abs((4 * errors[2] - errors[1]) / 3) < 2e-4


def test_no_air_and_air_that_does_nothing_give_the_same_run():
    # the limit: an atmosphere whose coefficients are all 0 is the model without air, to the bit
    base = tc.load_case("paper-1km-two")
    still = tc.load_case("paper-1km-two", EXP + ["tether.drag_coefficient=0"])
    a = tc.simulate(base, 0.3, points_per_orbit=100)
    b = tc.simulate(still, 0.3, points_per_orbit=100)
    assert np.array_equal(a.state, b.state) and np.array_equal(a.tension_n, b.tension_n)


def test_the_laws_are_designed_about_the_trailing_state():
    # lqr-tension and the EKF on the 100 km pair in air, from the paper's start at the
    # vertical: the law holds the subsatellite at the trailing angle
    s = tc.load_case("paper-100km-two", EXP + ["subsatellite.drag_area_m2=1.0"])
    eq = tc.equilibrium(s)
    r = tc.simulate(s, 2.0, controller="lqr-tension", estimator="ekf", points_per_orbit=200)
    last = r.theta > 2 * math.pi
    assert not r.estimator["diverged"]
    assert np.mean(r.alpha_rad[last]) == pytest.approx(eq.alpha_rad, rel=0.02)
    assert np.ptp(r.alpha_rad[last]) < 0.02 * np.ptp(r.alpha_rad[~last])


def test_the_air_relative_velocity_of_a_corotating_atmosphere():
    s = tc.load_case("paper-1km-two", EXP + ["atmosphere.corotating=true",
                                             "orbit.inclination_rad=0"])
    model = build_problem(s).model
    R, _, w, *_ = air = drag.air_state(0.0, model)
    V = drag.relative_velocity(air, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    rate = W_E / s.orbit.rate_rad_s
    np.testing.assert_allclose(V, [0.0, 0.0, R * (1.0 - rate)], rtol=1e-15)
    # a polar orbit at its ascending node: the ground turns east, across the track
    polar = tc.load_case("paper-1km-two", EXP + ["atmosphere.corotating=true",
                                                 f"orbit.inclination_rad={math.pi / 2}"])
    pm = build_problem(polar).model
    air = drag.air_state(0.0, pm)
    V = drag.relative_velocity(air, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(V, [R * rate, 0.0, R], rtol=1e-12, atol=1e-12 * R)
    # its orbit average has no cross-track wind, and keeps the along-track one (cos i = 0)
    assert orbit_averaged(pm)[0]["earth_rate"] == pytest.approx(0.0, abs=1e-16)


def test_the_orbiters_speed_on_an_eccentric_orbit():
    # vis-viva: V^2 = mu (2 / r - 1 / a), with r = a (1 - e) at perigee
    s = tc.load_case("paper-100km-two", ["orbit.altitude_m=220e3", "orbit.eccentricity=0.05",
                                         "orbit.true_anomaly_rad=1.0", *EXP])
    model = build_problem(s).model
    L, W = s.scaling.length_ref_m, s.orbit.rate_rad_s
    a = s.orbit.semi_major_axis_m
    R, Rdot, w, *_ = drag.air_state(0.0, model)
    r = a * (1 - 0.05**2) / (1 + 0.05 * math.cos(1.0))
    assert R * L == pytest.approx(r, rel=1e-12)
    assert (Rdot**2 + (R * w) ** 2) * (L * W) ** 2 == pytest.approx(MU * (2 / r - 1 / a), rel=1e-12)


def test_the_nrlmsis_profile_is_the_models_density():
    pymsis = pytest.importorskip("pymsis")
    atm = Atmosphere(model="nrlmsis", date="2026-06-21T12:00", f107=150.0, ap=15.0)
    h = np.array([101.3e3, 118.7e3, 151.1e3, 333.3e3])
    want = pymsis.calculate(np.datetime64("2026-06-21T12:00"), 0.0, 0.0, h / 1e3, f107s=[150.0],
                            f107as=[150.0], aps=[[15.0] * 7])[..., pymsis.Variable.MASS_DENSITY]
    np.testing.assert_allclose(atm.density_kg_m3_at(h), np.ravel(want), rtol=5e-3)
    # and the compiled model reads the same profile
    s = tc.load_case("paper-100km-two", MSIS)
    model = build_problem(s).model
    L = s.scaling.length_ref_m
    got = [drag.density(x / L, model) for x in h]
    np.testing.assert_allclose(got, atm.density_kg_m3_at(h), rtol=1e-12)


def test_the_exponential_profile_is_exact():
    atm = Atmosphere(model="exponential", density_kg_m3=2e-8, reference_altitude_m=120e3,
                     scale_height_m=8e3)
    h = np.array([80e3, 120e3, 133e3, 400e3])
    np.testing.assert_allclose(atm.density_kg_m3_at(h), [_rho(x) for x in h], rtol=1e-13)


@pytest.mark.parametrize("sets, message", [
    (["subsatellite.drag_area_m2=-1"], r"subsatellite.drag_area_m2 must be in \[0, 10000\] m\^2, "
                                       "got -1.0"),
    (["subsatellite.drag_coefficient=-0.1"], r"subsatellite.drag_coefficient must be in \[0, 10\]"),
    (["tether.drag_coefficient=-2"], r"tether.1.drag_coefficient must be in \[0, 10\], got -2.0"),
    (["atmosphere.model=exponential"], "atmosphere.density_kg_m3 is required with "
                                       "atmosphere.model = 'exponential'"),
    (EXP[:3], "atmosphere.scale_height_m is required with atmosphere.model = 'exponential'"),
    (["atmosphere.model=nrlmsis", "atmosphere.f107=150", "atmosphere.ap=4"],
     "atmosphere.date is required"),
    ([*MSIS[:1], 'atmosphere.date="June"', *MSIS[2:]], "atmosphere.date must be a UTC date"),
    (["atmosphere.scale_height_m=8e3"], "atmosphere.scale_height_m is not used by "
                                        "atmosphere.model = 'none'"),
    (["atmosphere.corotating=true"], "atmosphere.corotating is not used by atmosphere.model = "
                                     "'none'"),
    ([*MSIS[:1], 'atmosphere.date="NaT"', *MSIS[2:]], "atmosphere.date must be a UTC date"),
    ([*MSIS[:1], 'atmosphere.date="2026"', *MSIS[2:]], "atmosphere.date must be a UTC date"),
    ([*MSIS[:2], "atmosphere.f107=0", *MSIS[3:]], r"atmosphere.f107 must be in \[50, 500\] sfu"),
    ([*EXP, "atmosphere.corotating=true"], "atmosphere.corotating = true needs "
                                           "orbit.inclination_rad"),
    ([*EXP, "atmosphere.model=standard"], "atmosphere.model must be one of none, exponential, "
                                          "nrlmsis, got 'standard'"),
    (["atmosphere.density=1"], "unknown key atmosphere.density; allowed: model, "),
    (["orbit.inclination_rad=4"], r"orbit.inclination_rad must be in \[0, pi\] rad, got 4.0"),
])
def test_bad_air_is_refused_naming_the_key(sets, message):
    with pytest.raises(ConfigurationError, match=message):
        build_problem(tc.load_case("paper-1km-two", sets))


def test_a_tether_without_a_diameter_has_no_drag_coefficient():
    sets = [*EXP, "tether.ea_n=4e4"]
    with pytest.raises(ConfigurationError, match="tether.1.drag_coefficient = 2.2 acts on the "
                                                 "tether's diameter"):
        build_problem(tc.load_case("paper-1km-two", sets))
    build_problem(tc.load_case("paper-1km-two", [*sets, "tether.drag_coefficient=0"]))


def test_nrlmsis_without_pymsis_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pymsis", None)  # (import pymsis raises ImportError)
    with pytest.raises(ConfigurationError, match=r"needs the pymsis package.*tethercontrol\[nrlmsis\]"):
        tc.load_case("paper-1km-two", MSIS)


def test_the_cli_refuses_bad_air_with_status_2(capsys):
    code = cli.main(["simulate", "paper-1km-two", "--orbits", "0.1", "--set",
                     "atmosphere.model=exponential"])
    err = capsys.readouterr().err
    assert code == 2
    assert "atmosphere.density_kg_m3 is required" in err and "Traceback" not in err


def test_modes_in_air_are_about_the_trailing_state(capsys):
    sets = []
    for item in EXP + ["subsatellite.drag_area_m2=1.0"]:
        sets += ["--set", item]
    assert cli.main(["modes", "paper-100km-two", "--json", *sets]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    eq = tc.equilibrium(tc.load_case("paper-100km-two", EXP + ["subsatellite.drag_area_m2=1.0"]))
    taut = [e for e in out["equilibria"] if e["name"] == "taut"][0]
    assert taut["alpha_rad"] == pytest.approx(eq.alpha_rad, rel=1e-12)
    assert taut["alpha_rad"] > 0.1
