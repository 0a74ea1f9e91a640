"""Retrieval and deployment under control: ``retrieval-lqr``.

Physics from the paper's Eqs. (11)-(13) (corrected, :mod:`tethercontrol.model.paper_equations`): at a constant
retrieval rate K the Coriolis force holds pitch near 3 sin(alpha) cos(alpha) = 2 K and anti-damps
pitch and roll by 2 K alpha'; uncontrolled, the 1 km retrieval
tumbles within two orbits (the paper's Fig. 4).
"""

import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.design.files import design_from_dict, load_design
from tethercontrol.design.laws import _frozen, _to_case_units, bind_design, retrieval_terms
from tethercontrol.errors import ConfigurationError, SimulationError
from tethercontrol.linear.controllability import controllability
from tethercontrol.model.paper_equations import spherical_derivative


def _jac(q, h=1e-7):
    """Finite-difference Jacobian of the tension-free part of Eqs. (11)-(13) (tethers slack)."""
    P, l0, delta = np.zeros((1, 3)), np.array([10.0]), np.array([1.0])
    J = np.zeros((6, 6))
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = h
        J[:, i] = (spherical_derivative(q + dq, l0, P, delta)
                   - spherical_derivative(q - dq, l0, P, delta)) / (2 * h)
    return J


@pytest.mark.parametrize("k", [0.2, -0.2, 0.05])
def test_retrieval_terms_are_the_linearization_about_the_retrieving_state(k):
    # an independent formulation: the spherical equations, differentiated numerically at
    # (alpha_ref, 0, l, 0, 0, -k l) against the vertical at rest
    ell = 0.7
    a_ref = math.copysign(0.5 * math.asin(abs(k) / 0.75), k)
    moving = _jac(np.array([a_ref, 0.0, ell, 0.0, 0.0, -k * ell]))
    rest = _jac(np.array([0.0, 0.0, ell, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(moving - rest, retrieval_terms(ell, k, a_ref), atol=2e-6)
    # and alpha_ref is where the Coriolis torque of the retrieval holds pitch
    held = spherical_derivative(np.array([a_ref, 0.0, ell, 0.0, 0.0, -k * ell]), np.array([10.0]),
                                np.zeros((1, 3)), np.array([1.0]))
    assert held[3] == pytest.approx(0.0, abs=1e-12)


def test_a_common_reel_rate_cannot_reach_the_difference_of_two_reels():
    # two reels driven alike: a repeated zero eigenvalue whose eigenvectors PBH must rotate
    A = np.zeros((2, 2))
    _, flags, _ = controllability(A, np.ones((2, 1)))
    assert sorted(flags) == [False, True]


def test_gains_in_the_case_units_act_as_the_frozen_ones_in_si():
    # the same deviation in SI gives the same reel rate in SI from either set of units
    system = tc.case("paper-retrieval-1km-two")
    law = bind_design(load_design("retrieval-lqr"), system)
    frozen = law.schedule["frozen"][3]
    r = frozen.scaling.length_ref_m / system.scaling.length_ref_m
    Kc, _ = _to_case_units(frozen.gain, frozen.x_eq, r)
    dx_si = np.array([0.01, 0.002, 3.0, 0.01, 0.02, 0.5, 0.4, -0.2])  # rad, m, per theta
    lengths = [2, 5, 6, 7]

    def nd(dx, scaling):
        out = dx.copy()
        out[lengths] = scaling.length(dx[lengths])
        return out

    u_frozen = frozen.scaling.length_m(-(frozen.gain @ nd(dx_si, frozen.scaling)))
    u_case = system.scaling.length_m(-(Kc @ nd(dx_si, system.scaling)))
    np.testing.assert_allclose(u_case, u_frozen, rtol=1e-12)


@pytest.fixture(scope="module")
def retrieval_1km():
    return tc.simulate(tc.case("paper-retrieval-1km-two"), orbits=1.0, controller="retrieval-lqr")


def test_retrieval_lqr_keeps_pitch_bounded_from_1km(retrieval_1km):
    r = retrieval_1km
    free = tc.simulate(tc.case("paper-retrieval-1km-two"), orbits=1.0)
    # the required bounds (measured over 2 orbits in the fig8 note): |alpha| <= 0.15 rad,
    # |gamma| <= 0.3 rad; uncontrolled the pitch has already passed them
    assert np.max(np.abs(r.alpha_rad)) <= 0.15 < np.max(np.abs(free.alpha_rad))
    assert np.max(np.abs(r.gamma_rad)) <= 0.3
    # both tethers stay taut but for moments (the fig8 note: under 1 % of the time over 2 orbits), and the
    # reels never reach their rate limit (the actuator would clip the command silently)
    assert np.mean(r.tension_n == 0.0) < 0.02
    act = load_design("retrieval-lqr").actuator
    for j in (1, 2):
        assert np.max(np.abs(r.extra[f"reel_rate_cmd_{j}_m_s"])) < act.reel_rate_max_m_s
    # it retrieves, more slowly than the program where pitch needs it
    program = 1000.0 * math.exp(-0.2 * 2 * math.pi)
    assert program < r.length_m[-1] < 0.8 * r.length_m[0]
    assert r.controller["loop"] == "compiled"


@pytest.mark.parametrize("case", ["paper-retrieval-1km-two", "deployment-300m-two",
                                  "paper-retrieval-100km-two"])
def test_the_compiled_schedule_is_the_python_law(case):
    # the scheduled reel law in the compiled loop (tethercontrol.loop.law_kernel.scheduled_law)
    # against ScheduledReelController.command in the Python loop, through the start-up ramp and
    # the slack/taut events: the same arithmetic in the same order (equal to the bit here,
    # measured; held to 1e-12 because numpy's dot may sum in another order on another BLAS; a
    # logic difference shows at O(1))
    runs = [tc.simulate(tc.case(case), 0.2, controller="retrieval-lqr", loop=loop,
                        points_per_orbit=200) for loop in ("python", "compiled")]
    py, co = runs
    assert [r.controller["loop"] for r in runs] == ["python", "compiled"]
    assert py.controller["samples"] == co.controller["samples"] > 1000
    np.testing.assert_allclose(co.state, py.state, rtol=1e-12, atol=1e-12 * np.abs(py.state).max())
    for key in py.extra:
        np.testing.assert_allclose(co.extra[key], py.extra[key], rtol=1e-12,
                                   atol=1e-12 * np.abs(py.extra[key]).max(), err_msg=key)
    assert len(co.events) == len(py.events)


def test_retrieval_lqr_sets_its_rate_by_the_pitch_it_can_hold():
    law = bind_design(load_design("retrieval-lqr"), tc.case("paper-retrieval-1km-two"))
    p = law.design.params
    assert law.params["rate_constant"] == pytest.approx(0.75 * math.sin(2 * p["pitch_offset_rad"]))
    assert law.params["alpha_ref_rad"] == pytest.approx(p["pitch_offset_rad"])
    slow = bind_design(load_design("retrieval-lqr"),
                       tc.load_case("paper-retrieval-1km-two", ["reel.rate_constant=0.05"]))
    # a slow program is followed at its own rate, at its own Coriolis pitch
    assert slow.params["rate_constant"] == 0.05
    assert 3 * math.sin(slow.params["alpha_ref_rad"]) * math.cos(slow.params["alpha_ref_rad"]) \
        == pytest.approx(0.1)
    dep = bind_design(load_design("retrieval-lqr"), tc.case("deployment-1km-two"))
    assert dep.params["rate_constant"] == pytest.approx(
        -0.75 * math.sin(2 * p["deployment_pitch_offset_rad"]))
    assert dep.params["alpha_ref_rad"] < 0


def test_retrieval_lqr_needs_a_program_and_fixed_laws_refuse_one():
    with pytest.raises(ConfigurationError, match="exponential reel program"):
        bind_design(load_design("retrieval-lqr"), tc.case("paper-1km-two"))
    with pytest.raises(ConfigurationError, match="retrieval-lqr"):
        tc.simulate(tc.case("paper-retrieval-1km-two"), orbits=0.1, controller="lqr-reel-rate")


def test_leaving_the_schedule_stops_the_run_with_a_message():
    design = load_design("retrieval-lqr")
    data = {"law": design.law, "sample_period_s": design.sample_period_s,
            "actuator": {"kind": "reel-rate", "reel_rate_max_m_s": 40.0, "reel_accel_max_m_s2": 1.0},
            "parameters": {**design.params, "schedule_length_ratio": 1.05}}
    messages = []
    for loop in ("python", "compiled"):
        with pytest.raises(SimulationError, match="left its gain schedule") as err:
            tc.simulate(tc.case("paper-retrieval-1km-two"), orbits=0.5, loop=loop,
                        controller=design_from_dict(data, "narrow"))
        messages.append(str(err.value))
    # the compiled loop stops at the same sample, with the Python law's message
    assert messages[0] == messages[1] and "widen parameters.schedule_length_ratio" in messages[0]


@pytest.mark.parametrize("key,value,allowed", [
    ("pitch_offset_rad", 1.0, r"in \(0, pi/4\) rad"), ("schedule_points", 2.5, "whole number"),
    ("schedule_length_ratio", 1.0, r"in \(1, inf\)"), ("sharing_time_s", 0.0, r"in \(0, inf\) s"),
])
def test_bad_schedule_parameters_are_refused(key, value, allowed):
    design = load_design("retrieval-lqr")
    data = {"law": design.law, "sample_period_s": design.sample_period_s,
            "actuator": {"kind": "reel-rate", "reel_rate_max_m_s": 40.0, "reel_accel_max_m_s2": 1.0},
            "parameters": {**design.params, key: value}}
    with pytest.raises(ConfigurationError, match=allowed):
        design_from_dict(data, "bad")


def test_frozen_systems_keep_the_attachments_and_hold_the_reel():
    s = _frozen(tc.case("paper-retrieval-1km-two"), 0.25)
    assert [t.length_m for t in s.tethers] == [250.0, 250.0]
    assert [t.attachment_m for t in s.tethers] == [(0.0, 0.0, 5.0), (0.0, 0.0, -5.0)]
    assert s.reel.program == "constant"


def test_design_prints_and_draws_the_schedule(tmp_path, capsys):
    import json

    from tethercontrol.app.cli import main

    assert main(["design", "retrieval-lqr", "--case", "paper-retrieval-1km-two", "--json",
                 "--out", str(tmp_path)]) == 0
    report = json.loads(capsys.readouterr().out)
    pts = report["schedule"]
    assert len(pts) == load_design("retrieval-lqr").params["schedule_points"]
    lengths = [p["length_m"] for p in pts]
    assert lengths == sorted(lengths) and lengths[-1] == pytest.approx(1200.0, rel=1e-3)
    k = report["params"]["rate_constant"]
    for p in pts:
        assert len(p["gain_si"]) == 8
        # the loop that runs (linearized): roll anti-damped at the retrieval rate k, out of
        # reach; the length follows the program at -k (Eq. 17's own mode, dL0/dtheta = -k L0);
        # the rest decays. Below a few hundred metres the program's mode mixes with the
        # tether's (the two are within a decade), and its rate moves off -k: 15 % at 250 m
        roll = p["roll_mode"]
        assert roll["omega"] * roll["damping_ratio"] == pytest.approx(-k, rel=0.02)
        if p["length_m"] > 450.0:
            assert p["program_rate"] == pytest.approx(-k, rel=0.02)
        elif p["length_m"] > 200.0:
            assert p["program_rate"] == pytest.approx(-k, rel=0.2)
        others = [e for e in p["closed_loop"]["eigenvalues"]
                  if abs(complex(*e) - complex(*roll["eigenvalue"])) > 1e-6
                  and abs(complex(*e) - complex(roll["eigenvalue"][0], -roll["eigenvalue"][1])) > 1e-6]
        assert max(e[0] for e in others) < 1e-9
        lo, hi = p["margins"]["stable_gain_range"]
        assert lo < 1.0 < hi
    assert (tmp_path / "schedule_gains.png").stat().st_size > 10_000
    assert main(["design", "retrieval-lqr", "--case", "paper-retrieval-1km-two",
                 "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "followed at k = 0.1343" in text and "min|1+L|" in text


def test_rupps_tension_law_follows_the_program_and_lets_pitch_grow():
    # the classic baseline: the total tension tracks the program's distance (Eq. 17), no pitch
    # feedback, so the retrieval's Coriolis torque drives pitch past the required 0.15 rad
    r = tc.simulate(tc.case("paper-retrieval-1km-two"), orbits=1.0, controller="rupp")
    program = 1000.0 * math.exp(-0.2 * 2 * math.pi)
    assert r.length_m[-1] == pytest.approx(program, rel=0.2)
    assert np.max(np.abs(r.alpha_rad)) > 0.15
    # the servos share the tension equally
    np.testing.assert_allclose(r.tension_n[:, 0], r.tension_n[:, 1], rtol=1e-9)
    with pytest.raises(ConfigurationError, match="exponential reel program"):
        bind_design(load_design("rupp"), tc.case("paper-1km-two"))
