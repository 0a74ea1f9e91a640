"""Cross-check of the spherical equations of motion (paper Eqs. 11-15, corrected) against the
Cartesian model of :mod:`tethercontrol.model.dynamics`.

The two formulations share no code: :mod:`tethercontrol.model.paper_equations` is the Lagrangian in
``(alpha, gamma, l)`` with multipliers (derivation in its docstring), :mod:`tethercontrol.model.dynamics`
the Hill equations with tether forces along ``r - P_j``. Agreement of the accelerations at random
states checks every term of both.

Tolerance. The strain ``eps_j = l_j / l_j0 - 1`` is a difference of nearly equal numbers; the two
models compute ``l_j`` by different roundings (Eq. 2 from the angles versus ``|r - P_j|``), so
``lambda_j = delta_j eps_j`` differs by about ``delta_j (l_j / l_j0)`` ulps (``delta_j ~ 1e5`` for
the paper's steel tethers). The comparison allows that budget (8 ulps) plus a relative ``1e-10``
of the sum of the magnitudes of the force terms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.model import kinematics, massless, records
from tethercontrol.model.paper_equations import (
    cartesian_acceleration_from_spherical,
    spherical_derivative,
    strains_and_multipliers,
    tether_lengths,
)
from tethercontrol.problem.build import build_problem
from tethercontrol.problem.initial import equilibrium_length_m

EPS = np.finfo(float).eps
N_STATES = 250
RTOL = 1e-10  # relative to the sum of the magnitudes of the force terms, see module docstring
ULPS = 8.0  # strain cancellation budget, in ulps of delta_j l_j / l_j0


def asymmetric_three_tether_system(seed: int = 2024) -> tc.System:
    """Three tethers drawn from a seeded Generator: attachment points up to 8 m from the centre of
    mass in every axis (so out of the orbit plane, a != 0), unequal lengths and stiffnesses."""
    rng = np.random.default_rng(seed)
    tethers = tuple(
        tc.Tether(
            attachment_m=tuple(rng.uniform(-8.0, 8.0, 3)),
            length_m=float(rng.uniform(990.0, 1010.0)),
            ea_n=float(rng.uniform(2e4, 6e4)),
        )
        for _ in range(3)
    )
    return tc.System(
        orbit=tc.Orbit(rate_rad_s=1.18e-3),
        subsatellite=tc.Subsatellite(mass_kg=150.0),
        tethers=tethers,
        name="asymmetric-3",
    )


def _system(name):
    return asymmetric_three_tether_system() if name == "asymmetric-3" else tc.case(name)


CONFIGS = ["paper-1km-two", "paper-1km-single", "asymmetric-3"]


def cartesian_acceleration(y_pos, y_vel, l0, prob):
    """Acceleration of the Cartesian model, constant lengths, no damping."""
    n = prob.P.shape[0]
    y = np.concatenate([y_pos, y_vel, l0])
    out = np.empty_like(y)
    zeros = np.zeros(n)
    massless.state_derivative(0.0, y, out, records.model_record(prob.P, prob.delta, zeros),
                              records.actuator_table(zeros.size))
    return out[3:6]


def tolerance(q, l0, prob, pos, vel):
    lj, _, lam = strains_and_multipliers(q, l0, prob.P, prob.delta)
    terms = abs(pos[0]) + 3 * abs(pos[1]) + 2 * abs(vel[1]) + 2 * abs(vel[2]) + lam.sum()
    return RTOL * (1.0 + terms) + ULPS * EPS * np.sum(prob.delta * lj / l0)


def random_states(rng, n, ell_center, scales=(3e-5, 3e-3, 1e-2, 2e-2)):
    """States around ``ell_center``: offsets of a few strains (taut/slack mix) and of the
    attachment offsets (one tether taut, another slack), with random rates."""
    q = np.empty((n, 6))
    q[:, 0] = rng.uniform(-math.pi, math.pi, n)
    q[:, 1] = rng.uniform(-1.3, 1.3, n)
    q[:, 2] = ell_center + rng.uniform(-1.0, 1.0, n) * rng.choice(scales, n)
    q[:, 3] = rng.uniform(-1.5, 1.5, n)
    q[:, 4] = rng.uniform(-1.5, 1.5, n)
    q[:, 5] = rng.uniform(-0.05, 0.05, n)
    return q


@pytest.fixture(scope="module", params=CONFIGS)
def config(request):
    system = _system(request.param)
    prob = build_problem(system)
    ell_eq = equilibrium_length_m(system) / system.scaling.length_ref_m
    return request.param, system, prob, ell_eq


def test_position_velocity_and_eq2_match_kinematics(config):
    name, _, prob, ell_eq = config
    rng = np.random.default_rng(20240611)
    for q in random_states(rng, 50, ell_eq):
        pos, vel, _ = cartesian_acceleration_from_spherical(q, np.zeros(3))
        np.testing.assert_allclose(pos, kinematics.position(*q[:3]), rtol=0, atol=4 * EPS)
        np.testing.assert_allclose(vel, kinematics.velocity(*q), rtol=0, atol=16 * EPS)
        # Eq. (2) is |r - P_j| (geometry of Fig. 1)
        lj = tether_lengths(q[0], q[1], q[2], prob.P)
        np.testing.assert_allclose(lj, np.linalg.norm(pos - prob.P, axis=1), rtol=8 * EPS)


def test_spherical_matches_cartesian_at_random_states(config):
    name, _, prob, ell_eq = config
    l0 = prob.y0[6:]
    rng = np.random.default_rng(7)
    counts = {"taut": 0, "slack": 0, "mixed": 0}
    worst = 0.0
    # midway between the static length and the length beyond which every tether is taut
    ell_all_taut = np.max(l0 + np.linalg.norm(prob.P, axis=1))
    for q in random_states(rng, N_STATES, 0.5 * (ell_eq + ell_all_taut)):
        qdot = spherical_derivative(q, l0, prob.P, prob.delta)
        np.testing.assert_array_equal(qdot[:3], q[3:])
        pos, vel, acc = cartesian_acceleration_from_spherical(q, qdot)
        ref = cartesian_acceleration(pos, vel, l0, prob)  # reference: the Cartesian model
        tol = tolerance(q, l0, prob, pos, vel)
        err = np.max(np.abs(acc - ref))
        worst = max(worst, err / tol)
        assert err <= tol, (name, q.tolist(), acc.tolist(), ref.tolist(), tol)
        _, eps, _ = strains_and_multipliers(q, l0, prob.P, prob.delta)
        taut = eps > 0
        counts["taut" if taut.all() else "slack" if not taut.any() else "mixed"] += 1
    assert worst < 1.0
    # the sample covers all tethers taut, all slack and (with distinct attachments) mixed
    assert counts["taut"] >= 20 and counts["slack"] >= 20, counts
    if name == "paper-1km-single":
        assert counts["mixed"] == 0, counts  # coincident tethers of equal length
    else:
        assert counts["mixed"] >= 20, counts


@pytest.mark.parametrize("name", ["paper-1km-two", "asymmetric-3"])
def test_printed_eq11_eq12_wrong_unless_l_is_one(name):
    """The printed multiplier sums of Eqs. (11), (12) lack 1/l: the printed form agrees with the
    Cartesian model at l = 1 exactly and disagrees at l != 1 (e.g. during retrieval)."""
    system = _system(name)
    prob = build_problem(system)
    rng = np.random.default_rng(11)

    # l == 1 (= L_ref): printed and corrected forms coincide, both match the Cartesian model
    l0 = prob.y0[6:]
    q = random_states(rng, 100, 1.0)
    q[:, 2] = 1.0
    n_loaded = 0
    for qi in q:
        printed = spherical_derivative(qi, l0, prob.P, prob.delta, as_printed=True)
        pos, vel, acc = cartesian_acceleration_from_spherical(qi, printed)
        ref = cartesian_acceleration(pos, vel, l0, prob)
        assert np.max(np.abs(acc - ref)) <= tolerance(qi, l0, prob, pos, vel)
        n_loaded += strains_and_multipliers(qi, l0, prob.P, prob.delta)[2].sum() > 1.0
    assert n_loaded >= 50  # the multiplier terms were exercised

    # l != 1: tethers reeled in to a fraction s of L_ref, all taut (Eq. 17 retrieval takes
    # l0 = exp(-K theta) < 1); the printed form is off by (l - 1) times the multiplier term
    for s in (0.2, 0.5, 1.7):
        l0s = l0 * s
        q = random_states(rng, 50, s)
        reach = np.max(np.linalg.norm(prob.P, axis=1))
        q[:, 2] = reach + s * (1.0 + rng.uniform(0.01, 0.02, len(q)))  # l_j > 1.01 l_j0
        for qi in q:
            corrected = spherical_derivative(qi, l0s, prob.P, prob.delta)
            printed = spherical_derivative(qi, l0s, prob.P, prob.delta, as_printed=True)
            assert np.all(strains_and_multipliers(qi, l0s, prob.P, prob.delta)[1] > 0)
            pos, vel, acc_c = cartesian_acceleration_from_spherical(qi, corrected)
            _, _, acc_p = cartesian_acceleration_from_spherical(qi, printed)
            ref = cartesian_acceleration(pos, vel, l0s, prob)
            tol = tolerance(qi, l0s, prob, pos, vel)
            assert np.max(np.abs(acc_c - ref)) <= tol
            assert np.max(np.abs(acc_p - ref)) > 1e4 * tol


def test_corrected_form_is_independent_of_reference_length():
    """Changing L_ref -> k L_ref (lengths / k, delta / k) must leave alpha'' and gamma'' unchanged
    and scale l'' by 1/k (paper Eq. 10); the printed Eqs. (11), (12) fail this."""
    prob = build_problem(asymmetric_three_tether_system())
    l0 = prob.y0[6:]
    rng = np.random.default_rng(3)
    k = 2.5
    for q in random_states(rng, 50, 1.0, scales=(1e-2,)):
        q[2] = 1.015
        qk = q.copy()
        qk[2] /= k
        qk[5] /= k
        base = spherical_derivative(q, l0, prob.P, prob.delta)
        scaled = spherical_derivative(qk, l0 / k, prob.P / k, prob.delta / k)
        np.testing.assert_allclose(scaled[3:5], base[3:5], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(scaled[5], base[5] / k, rtol=1e-9, atol=1e-9)
        printed = spherical_derivative(q, l0, prob.P, prob.delta, as_printed=True)
        printed_k = spherical_derivative(qk, l0 / k, prob.P / k, prob.delta / k, as_printed=True)
        assert np.max(np.abs(printed_k[3:5] - printed[3:5])) > 1e-3


@pytest.mark.parametrize("name", ["paper-1km-single", "paper-1km-two"])
def test_vertical_equilibrium_static_length(name):
    """At alpha = gamma = 0, at rest, at the static length, q'' = 0 and the total tension is
    3 m Omega^2 L (the paper's Results: 'the steady-state tension in a vertical tether ... is
    equal to (3m + m_t) Omega^2 L', with m_t = 0 here; 0.63 N for L = 1 km)."""
    system = tc.case(name)
    prob = build_problem(system)
    sc = system.scaling
    length_m = equilibrium_length_m(system)
    ell = length_m / sc.length_ref_m
    l0 = prob.y0[6:]
    q = np.array([0.0, 0.0, ell, 0.0, 0.0, 0.0])
    qdot = spherical_derivative(q, l0, prob.P, prob.delta)
    # root-finding tolerance (4 ulps of l) and rounding, amplified by the stiffness delta
    tol = 16 * EPS * np.sum(prob.delta)
    assert abs(qdot[5]) <= tol
    assert abs(qdot[3]) <= tol and abs(qdot[4]) <= tol  # symmetric offsets: no pitch torque
    _, _, lam = strains_and_multipliers(q, l0, prob.P, prob.delta)
    m, omega = system.subsatellite.mass_kg, system.orbit.rate_rad_s
    if name == "paper-1km-single":
        # single tether: the tension is along the vertical, sum lambda = 3 l (Eq. 13 at rest)
        np.testing.assert_allclose(
            sc.force_n(lam.sum()), 3 * m * omega**2 * length_m, rtol=tol / 3
        )
    else:
        # two tethers 5 m off the vertical: the vertical components sum to 3 m Omega^2 L
        lj = tether_lengths(0.0, 0.0, ell, prob.P)
        np.testing.assert_allclose(
            sc.force_n(np.sum(lam * ell / lj)), 3 * m * omega**2 * length_m, rtol=tol / 3
        )
    # the paper's rounded figure, 0.63 N for L = 1 km (Results section)
    np.testing.assert_allclose(sc.force_n(lam.sum()), 0.63, rtol=1e-2)
