"""The lumped-mass (bead) tether model: massless limit, statics, energy, string frequencies.

Reference values are derived in :mod:`tethercontrol.model.beads` and :mod:`tethercontrol.linear.beadmodes`:
the gravity-gradient force per unit mass along the local vertical is ``3 Omega^2 y`` (the
potential of the paper's Eq. 6 with the centrifugal term), so a vertical tether's tension at
distance ``s`` from the orbiter is ``3 Omega^2 (m L + rho A (L^2 - s^2) / 2)``.
"""

import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.errors import ConfigurationError
from tethercontrol.linear import beadmodes
from tethercontrol.linear.modal import bead_modes
from tethercontrol.linear.report import modes_report
from tethercontrol.model import beads, plant
from tethercontrol.problem.build import build_problem
from tethercontrol.problem.casefile import load_case
from tethercontrol.results.open_loop import run_compiled, run_scipy

STEEL = "tether.density_kg_m3=7850"


def beaded(case, n=8, *more):
    return load_case(case, [STEEL, f"tether.beads={n}", *more])


def test_density_zero_is_the_massless_model_bit_for_bit():
    plain = tc.simulate(tc.case("paper-1km-two"), orbits=0.3)
    zero = tc.simulate(load_case("paper-1km-two", ["tether.density_kg_m3=0"]), orbits=0.3)
    assert zero.state.shape == plain.state.shape
    assert np.array_equal(zero.state, plain.state)
    assert np.array_equal(zero.tension_n, plain.tension_n)
    assert np.array_equal(zero.tension_end_n, zero.tension_n)  # uniform without mass
    assert zero.events == plain.events


def test_bad_mass_keys_are_refused():
    with pytest.raises(ConfigurationError, match=r"tether.1.beads = 4 needs tether.1.density_kg_m3 > 0"):
        load_case("paper-1km-two", ["tether.beads=4"])
    with pytest.raises(ConfigurationError, match=r"beads must be a whole number in \[1, 100\]"):
        load_case("paper-1km-two", [STEEL, "tether.beads=0"])
    with pytest.raises(ConfigurationError, match="density_kg_m3 must be"):
        load_case("paper-1km-two", ["tether.density_kg_m3=-1"])


def test_default_bead_count():
    s = load_case("paper-1km-two", [STEEL])
    assert [t.beads for t in s.tethers] == [8, 8]
    assert build_problem(s).n_beads == 16


def test_static_tension_profile_of_a_vertical_tether():
    n = 16
    s = beaded("paper-100km-single", n)
    prob, y = beadmodes.bead_equilibrium(s)
    sc = s.scaling
    t = s.tethers[0]
    rho_a = 2 * t.mass_per_length_kg_m  # the preset's two coincident half tethers
    m, om = s.subsatellite.mass_kg, s.orbit.rate_rad_s
    seg = sc.force_n(plant.segment_tensions(0.0, y, prob.model,
                                            prob.act, 0)) * 2
    # (1) exactly: segment k holds 3 Omega^2 (sum of m_i |y_i|) of every node below it
    pos, _ = beads.bead_slices(prob.model)
    mu = beads.bead_masses(y, prob.model)
    depth = np.concatenate([-y[pos[:n, 1]], [-y[1]]]) * sc.length_ref_m
    mass = np.concatenate([2 * mu[3:3 + 3 * n:3], [mu[0]]]) * m
    held = np.array([3 * om**2 * np.sum(mass[k:] * depth[k:]) for k in range(n + 1)])
    np.testing.assert_allclose(seg, held, rtol=1e-9)
    # (2) the continuous tether at the segments' midpoints, to O(1 / n^2) and the 0.3 % stretch
    L = t.length_m
    s_mid = (np.arange(n + 1) + 0.5) * L / (n + 1)
    cont = 3 * om**2 * (m * L + rho_a * (L**2 - s_mid**2) / 2)
    np.testing.assert_allclose(seg, cont, rtol=5e-3)
    # the orbiter end carries the tether's weight: 3 Omega^2 L (m + m_t / 2), not the paper's
    # (3 m + m_t) Omega^2 L (its discussion of Fig. 2), which is 11 % lower here (m_t = 1.03 m)
    m_t = rho_a * L
    assert seg[0] == pytest.approx(3 * om**2 * L * (m + m_t / 2), rel=5e-3)
    assert seg[0] > 1.1 * (3 * m + m_t) * om**2 * L


def test_end_tension_and_bead_positions_from_a_run():
    s = beaded("paper-100km-two", 4)
    r = tc.simulate(s, orbits=0.05, points_per_orbit=200)
    assert r.state.shape[1] == 6 + 2 + 6 * 8
    assert np.all(r.tension_end_n < 0.6 * r.tension_n)  # the subsatellite holds no tether
    nodes = r.bead_positions_m(2)
    assert nodes.shape == (r.theta.size, 6, 3)
    np.testing.assert_allclose(nodes[:, 0], np.broadcast_to([0, 0, -5.0], (r.theta.size, 3)))
    np.testing.assert_allclose(np.linalg.norm(nodes[:, -1], axis=1), r.length_m, rtol=1e-12)
    d = np.linalg.norm(np.diff(nodes, axis=1), axis=2)  # segments nearly equal, stretched
    assert np.all(np.abs(d / (s.tethers[1].length_m / 5) - 1) < 5e-3)
    with pytest.raises(ConfigurationError, match="tether must be a number from 1 to 2"):
        r.bead_positions_m(3)
    assert "tension_end_1_n" in r.columns()


@pytest.mark.parametrize("drive", [False, True])
def test_forces_are_the_gradient_of_the_potential(drive):
    """A second formulation: at rest, mass x acceleration from the compiled right-hand side is
    minus the gradient of the potential of :func:`beads.jacobi_integral` (numpy, written apart).
    ``drive``: with a winch's tension drive's geometry (``w_seg``: the first segment takes the
    payout, here 1 mm of its 2 mm stretch), which both formulations must take alike."""
    s = beaded("paper-1km-two", 3)
    prob = build_problem(s)
    rng = np.random.default_rng(1)
    y = prob.y0.copy()
    if drive:
        prob.model["w_seg"] = y[6:8] / (prob.model["beads"] + 1)
        y[6] += prob.scaling.length(1e-3)
    pos, vel = beads.bead_slices(prob.model)
    y[3:6] = 0.0
    y[vel.ravel()] = 0.0
    y[:3] += rng.normal(0, 1e-3, 3)
    y[pos.ravel()] += rng.normal(0, 1e-3, pos.size)
    out = np.empty_like(y)
    beads.bead_derivative(0.0, y, out, prob.model, prob.act)
    idx = np.concatenate([np.arange(3), pos.ravel()])
    acc = np.concatenate([out[3:6], out[vel.ravel()]]) * beads.bead_masses(y, prob.model)
    grad = np.empty(idx.size)
    for i, k in enumerate(idx):
        h = 1e-7
        yp, ym = y.copy(), y.copy()
        yp[k] += h
        ym[k] -= h
        grad[i] = (beads.jacobi_integral(yp, prob.model)[0]
                   - beads.jacobi_integral(ym, prob.model)[0]) / (2 * h)
    np.testing.assert_allclose(acc, -grad, rtol=1e-5, atol=1e-6 * np.abs(grad).max())


@pytest.mark.parametrize("case,orbits", [("paper-100km-two", 0.5), ("paper-1km-two", 0.02)])
def test_jacobi_integral_is_conserved(case, orbits):
    s = beaded(case, 4)
    prob = build_problem(s)
    r = tc.simulate(s, orbits=orbits, points_per_orbit=400, rtol=1e-11, atol=1e-13)
    C = beads.jacobi_integral(r.state, prob.model)
    scale = float(np.max(np.abs(C)))
    assert np.max(np.abs(C - C[0])) < 1e-8 * scale
    if case == "paper-1km-two":  # the slack segments' events are located on the way
        assert len(r.events) > 0


def test_compiled_matches_solve_ivp_through_segment_events():
    s = beaded("paper-1km-two", 2)
    prob = build_problem(s)
    t_eval = np.linspace(0.0, 0.05, 11)
    Y, ev, *_ = run_compiled(prob, t_eval, 1e-10, 1e-12, 10**7, None, n_chunks=1)
    Ys, evs, *_ = run_scipy(prob, t_eval, 1e-10, 1e-12, None)
    # tether 1 goes slack at once, and its two light beads bounce on their segments (about 150
    # events in the first 0.05 rad): the two integrators agree event for event for 80 events,
    # the first 20 to 1e-8 rad, and then their bouncing beads part (by 4e-4 of L at the end)
    # while the subsatellite, which a slack tether does not pull, agrees to round-off
    assert ev[1][:80].tolist() == evs[1][:80].tolist()
    np.testing.assert_allclose(ev[0][:20], evs[0][:20], atol=1e-8)
    np.testing.assert_allclose(Y[:, :8], Ys[:, :8], atol=1e-10)


def test_string_limit_against_its_closed_forms():
    # pitch and roll are a rigid tether's at any mass: omega^2 = 3 and 4 (u = s solves the
    # in-plane problem exactly); a light string's modes are k pi sqrt(3 / mu)
    for mu in (0.01, 1.0):
        assert beadmodes.string_limit(mu, 1, "in")[0] == pytest.approx(math.sqrt(3), rel=1e-9)
        assert beadmodes.string_limit(mu, 1, "out")[0] == pytest.approx(2.0, rel=1e-9)
    mu = 1e-4
    w = beadmodes.string_limit(mu, 2, "in")[1:]
    np.testing.assert_allclose(w, np.arange(1, 3) * math.pi * math.sqrt(3 / mu), rtol=2e-3)


def test_string_frequencies_converge_to_the_continuous_string():
    s0 = beaded("paper-100km-single", 4)
    t = s0.tethers[0]
    mu = 2 * t.mass_per_length_kg_m * t.length_m / s0.subsatellite.mass_kg
    limit = beadmodes.string_limit(mu, 1, "in")[1]
    err = []
    for n in (4, 8, 16):
        ms = {m.name: m.omega for m in bead_modes(beaded("paper-100km-single", n))}
        # the in-phase string mode (the two coincident half tethers together) is the one the
        # continuous string has; the anti-phase one holds the subsatellite still
        w = max(ms["string-inplane-1"], ms["string-inplane-2"])
        err.append(abs(w / limit - 1))
        assert ms["pitch"] == pytest.approx(math.sqrt(3), rel=2e-3)
        assert ms["roll"] == pytest.approx(2.0, rel=1e-6)
    assert err[2] < 2e-3
    assert 3.0 < err[0] / err[1] < 5.0 and 3.0 < err[1] / err[2] < 5.0  # 1 / n^2


def test_modes_name_the_string_modes():
    report = modes_report(beaded("paper-1km-two", 4))
    (eq,) = report["equilibria"]
    names = [m["name"] for m in eq["modes"]]
    for k in range(1, 5):
        assert f"string-inplane-{k}" in names and f"string-outofplane-{k}" in names
    assert {"pitch", "roll", "longitudinal"} <= set(names)
    assert eq["tensions_end_n"][0] < eq["tensions_n"][0]
    with pytest.raises(ConfigurationError, match="taut equilibrium only"):
        tc.modes(beaded("paper-1km-two", 4), "slack-1")


def test_the_massless_limit_is_continuous():
    """The bead model's difference from the massless model falls in proportion to the density."""
    base = tc.simulate(tc.case("paper-100km-two"), orbits=0.5, points_per_orbit=100)
    d = []
    for rho in (7.85, 78.5):
        r = tc.simulate(load_case("paper-100km-two", [f"tether.density_kg_m3={rho}",
                                                      "tether.beads=4"]),
                        orbits=0.5, points_per_orbit=100)
        d.append(float(np.max(np.abs(r.alpha_rad - base.alpha_rad))))
    assert d[0] < 1e-6
    assert d[1] / d[0] == pytest.approx(10.0, rel=0.1)


def test_reeling_in_keeps_the_program_and_the_mass_per_length():
    s = beaded("paper-retrieval-100km-two", 4)
    r = tc.simulate(s, orbits=0.1, points_per_orbit=200)
    K = s.reel.rate_constant
    L0 = np.array([t.length_m for t in s.tethers])
    np.testing.assert_allclose(r.unstretched_length_m, L0 * np.exp(-K * r.theta)[:, None],
                               rtol=1e-9)
    # every bead carries one segment's mass: rho A l0 / (n + 1), shrinking with the reel
    prob = build_problem(s)
    for y, l0 in zip(r.state[::50], r.unstretched_length_m[::50], strict=True):
        mu = beads.bead_masses(y, prob.model)
        want = s.tethers[0].mass_per_length_kg_m * l0[0] / 5 / s.subsatellite.mass_kg
        assert mu[3] == pytest.approx(want, rel=1e-12)
    # the beads stay strung between the attachment and the subsatellite, in order
    nodes = r.bead_positions_m(1)
    assert np.all(np.diff(-nodes[:, :, 1], axis=1) > 0)


def test_shape_plot_and_deflection():
    s = beaded("paper-100km-two", 4)
    r = tc.simulate(s, orbits=0.05, points_per_orbit=200)
    frac, d_in, d_out = r.deflection_m(1)
    assert frac.shape == d_in.shape == (r.theta.size, 6)
    np.testing.assert_allclose(frac[:, [0, -1]], np.broadcast_to([0.0, 1.0], (r.theta.size, 2)),
                               atol=1e-12)
    # at rest the tethers bow towards each other: no force along track on a bead, so the
    # horizontal tension is constant while the vertical one grows upwards with the weight below
    assert np.all(d_in[0, 1:-1] < 0) and np.all(np.abs(d_out[0]) < 1e-9)
    fig = r.plot("shape")
    assert [ax.get_ylabel() for ax in fig.axes][:1] == ["in-plane deflection [m]"]
    with pytest.raises(ConfigurationError, match="kind='shape' needs tethers with mass"):
        tc.simulate(tc.case("paper-1km-two"), orbits=0.01).plot("shape")


def test_segment_events_name_their_tether_and_the_summary_counts_them():
    s = beaded("paper-1km-two", 2, "tether.damping_s=0.001")
    r = tc.simulate(s, orbits=0.01, points_per_orbit=2000)
    assert len(r.events) > 10
    assert {e["tether"] for e in r.events} <= {1, 2}
    assert {e["segment"] for e in r.events} <= {1, 2, 3}
    counts = r.summary()["event_counts"]
    assert sum(counts["slack"]) + sum(counts["taut"]) == len(r.events)


def test_a_tension_servo_on_a_beaded_tether_keeps_its_states_and_reports_what_it_deployed():
    s = beaded("paper-100km-two", 4)
    r = tc.simulate(s, orbits=0.01, points_per_orbit=2000, controller="lqr-tension",
                    check_strain=False)
    L0 = s.tethers[0].length_m
    # the interior segments keep the start's material: the state's l0 is the tether's length
    np.testing.assert_allclose(r.state[:, 6:8] * s.scaling.length_ref_m, L0, rtol=1e-12)
    # deployed: the first segment's unstretched length and the interior segments'
    nodes = r.bead_positions_m(1)
    first = np.linalg.norm(nodes[:, 1] - nodes[:, 0], axis=1)
    ea = s.tethers[0].axial_stiffness_n
    want = first / (1 + r.tension_n[:, 0] / ea) + 4 * L0 / 5
    np.testing.assert_allclose(r.unstretched_length_m[:, 0], want, rtol=1e-12)
    assert r.tension_end_n[0, 0] > 0  # the last segment is elastic, and taut at the start
