import math

import control
import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError
from tethercontrol.linear.equilibria import equilibrium
from tethercontrol.linear.linearization import linearize
from tethercontrol.model import massless, plant, records
from tethercontrol.model.jacobians import branch_jacobians, tension_actuator_jacobians
from tethercontrol.problem.build import build_problem


def central_jacobian(f, x, h):
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = h[i]
        cols.append((f(x + e) - f(x - e)) / (2 * h[i]))
    return np.array(cols).T


def damped(system, eta_s=2.0):
    tethers = tuple(
        tc.Tether(attachment_m=t.attachment_m, length_m=t.length_m, youngs_modulus_pa=2e11,
                  diameter_m=0.5e-3, damping_s=eta_s, label=f"tether.{j}")
        for j, t in enumerate(system.tethers, 1))
    return system.replace(tethers=tethers)


@pytest.mark.parametrize("branch", ["taut", "one-slack"])
@pytest.mark.parametrize("with_damping", [False, True])
def test_branch_jacobian_matches_central_differences(branch, with_damping):
    # Exact Jacobians on each branch against central differences of the nonlinear right-hand
    # side at states well inside that branch (strains far from the kink), with reel motion
    # (k != 0, u != 0) and a nonzero velocity so that every term is exercised.
    s = tc.case("paper-retrieval-1km-two")
    if with_damping:
        s = damped(s)
    prob = build_problem(s)
    rng = np.random.default_rng(7)
    u = np.array([0.03, -0.02])
    for _ in range(20):
        y = prob.y0.copy()
        y[:3] += rng.normal(scale=2e-6, size=3)
        y[3:6] = rng.normal(scale=0.05, size=3)
        if branch == "one-slack":
            y[7] *= 1.01  # tether 2 one per cent longer than its distance: slack
            y[6] *= 0.999  # tether 1 stretched
        else:
            y[6:] *= 0.999
        out = np.empty_like(y)
        g = np.empty(2)
        massless.slack_functions(0.0, y, g, prob.model,
                                 records.actuator_table(2, u))
        taut = tuple(bool(v > 0) for v in g)
        assert taut == ((True, True) if branch == "taut" else (True, False))

        def f(yy, uu=u, out=out):
            massless.state_derivative(0.0, yy, out, prob.model,
                                      records.actuator_table(2, uu))
            return out.copy()

        def lam(yy, uu=u):
            return plant.tensions_and_strains(np.zeros(1), yy[None], prob.model,
                                              records.actuator_table(2, uu))[0][0]

        A, B, Ct, Dt = branch_jacobians(y, taut, prob.P, prob.delta, prob.eta, prob.kreel, u)
        # step: truncation error ~ h^2 d3f, round-off ~ delta eps_machine / h (delta ~ 2e5 here)
        h = 1e-6 * np.maximum(np.abs(y), 1.0)
        np.testing.assert_allclose(A, central_jacobian(f, y, h), rtol=1e-6, atol=1e-6 * np.abs(A).max())
        np.testing.assert_allclose(Ct, central_jacobian(lam, y, h), rtol=1e-6,
                                   atol=1e-6 * np.abs(Ct).max())
        hu = np.full(2, 1e-6)
        np.testing.assert_allclose(B, central_jacobian(lambda uu, y=y: f(y, uu), u, hu), rtol=1e-6,
                                   atol=1e-8 * max(1.0, np.abs(B).max()))
        np.testing.assert_allclose(Dt, central_jacobian(lambda uu, y=y: lam(y, uu), u, hu), rtol=1e-6,
                                   atol=1e-8 * max(1.0, np.abs(Dt).max()))
        if branch == "one-slack":
            assert not Ct[1].any() and not A[3:6, 7].any()  # a slack tether has no slope


def test_tension_actuator_jacobian_matches_central_differences():
    prob = build_problem(tc.case("paper-1km-two"))
    rng = np.random.default_rng(3)
    lam = np.array([0.9, 1.4])

    def f(x, lam=lam):  # an independent statement of the tension-actuated model
        r, v = x[:3], x[3:]
        acc = np.array([-r[0] + 0.0 * v[0], 2 * v[2] + 3 * r[1], -2 * v[1]])
        for j in range(2):
            d = r - prob.P[j]
            acc -= lam[j] * d / np.linalg.norm(d)
        return np.concatenate([v, acc])

    x = np.concatenate([prob.y0[:3] + rng.normal(scale=1e-2, size=3), rng.normal(size=3)])
    A, B = tension_actuator_jacobians(x, lam, prob.P)
    np.testing.assert_allclose(A, central_jacobian(f, x, np.full(6, 1e-6)), rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(B, central_jacobian(lambda ll: f(x, ll), lam, np.full(2, 1e-6)),
                               rtol=1e-6, atol=1e-8)


def test_statespace_labels_and_shapes():
    s = tc.case("paper-1km-two")
    eq = equilibrium(s, "taut")
    free = linearize(s, eq)
    assert isinstance(free, control.StateSpace)
    assert free.state_labels == ["alpha", "gamma", "l", "alpha_dtheta", "gamma_dtheta", "l_dtheta"]
    assert free.output_labels == ["alpha", "gamma", "l", "tension_1", "tension_2"]
    assert free.ninputs == 0
    reel = linearize(s, eq, inputs="reel-rate")
    assert reel.nstates == 8 and reel.input_labels == ["reel_rate_1", "reel_rate_2"]
    ten = linearize(s, eq, inputs="tension", units="si")
    assert ten.input_labels == ["tension_cmd_1_n", "tension_cmd_2_n"]
    assert ten.output_labels[-1] == "tension_2_n"
    # a tension actuator's tension output is its input
    np.testing.assert_array_equal(np.asarray(ten.D)[3:], np.eye(2))


def test_si_model_is_the_scaled_nondimensional_one():
    s = tc.case("paper-100km-two")
    eq = equilibrium(s, "taut")
    nd = linearize(s, eq, inputs="reel-rate")
    si = linearize(s, eq, inputs="reel-rate", units="si")
    W = s.orbit.rate_rad_s
    # eigenvalues scale with Omega (d/dt = Omega d/dtheta); sorted by frequency, as the real
    # parts are round-off (1e-20) whose order means nothing
    def by_frequency(ev):
        return ev[np.lexsort((ev.real, ev.imag))]

    np.testing.assert_allclose(by_frequency(np.linalg.eigvals(si.A)),
                               by_frequency(W * np.linalg.eigvals(nd.A)), rtol=1e-9, atol=1e-14)
    # DC gains from reel rate to tension: N per (m/s) against nondimensional, via the scaling
    sc = s.scaling
    f_nd = np.asarray(control.evalfr(nd, 1j * 3.0))[3:, :]
    f_si = np.asarray(control.evalfr(si, 1j * 3.0 * W))[3:, :]
    np.testing.assert_allclose(f_si, f_nd * sc.force_ref_n / (sc.length_ref_m * W), rtol=1e-9)


def test_linearization_predicts_small_nonlinear_motion():
    # The linear model's response to a small initial condition matches the nonlinear simulation
    # (taut branch at 100 km), to second order in the amplitude.
    s = tc.case("paper-100km-two")
    eq = equilibrium(s, "taut")
    sys = linearize(s, eq)
    da = 1e-5
    ini = tc.InitialState(alpha_dtheta=da, gamma_dtheta=da, length_m=eq.length_m)
    r = tc.simulate(s.replace(initial=ini), orbits=0.5, points_per_orbit=400)
    x0 = np.zeros(6)
    x0[3] = x0[4] = da
    resp = control.initial_response(sys, T=r.theta, X0=x0)
    np.testing.assert_allclose(r.alpha_rad, resp.outputs[0], atol=1e-3 * da)
    np.testing.assert_allclose(r.gamma_rad, resp.outputs[1], atol=1e-3 * da)


def test_nonexistent_equilibrium_needs_branch_only():
    s = tc.case("paper-1km-two")
    eq = equilibrium(s, "slack-1")
    with pytest.raises(ConfigurationError, match="does not exist"):
        linearize(s, eq)
    sys = linearize(s, eq, branch_only=True)
    assert sys.nstates == 6
    with pytest.raises(ConfigurationError, match="inputs must be"):
        linearize(s, equilibrium(s), inputs="voltage")
    with pytest.raises(ConfigurationError, match="units must be"):
        linearize(s, equilibrium(s), units="imperial")
    with pytest.raises(ConfigurationError, match="different system"):
        linearize(tc.case("paper-100km-two"), equilibrium(s))
    assert math.isfinite(eq.residual)
