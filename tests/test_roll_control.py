"""Roll with attachment points out of the orbital plane.

The paper: "the roll motion can also be damped using a similar procedure if the offsets are not
confined to the orbital plane". The four-tether preset puts two attachments at a = +-5 m along
the orbit normal; these tests check that roll is then controllable and that every shipped law
damps it, and that with in-plane attachments it stays uncontrollable.
"""

import math

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.design.files import load_design
from tethercontrol.design.laws import bind_design, rate_damping_gain
from tethercontrol.linear.report import modes_report

LAWS = ("onoff", "rate-damping", "lqr-tension", "lqr-reel-rate")


@pytest.mark.parametrize("inputs", ["tension", "reel-rate"])
def test_roll_is_controllable_only_with_an_attachment_out_of_the_plane(inputs):
    def flags(case):
        return {m.name: m.controllable for m in tc.modes(tc.case(case), inputs=inputs)}

    assert flags("paper-1km-two")["roll"] is False
    assert flags("paper-100km-two")["roll"] is False
    for case in ("four-tether-1km", "four-tether-100km", "three-tether-1km"):
        assert all(flags(case).values()), case
    # without inputs there is nothing to test
    assert all(m.controllable is None for m in tc.modes(tc.case("four-tether-1km")))


def test_modes_report_lists_the_uncontrollable_modes():
    taut = modes_report(tc.case("paper-1km-two"), "taut")["equilibria"][0]
    assert taut["uncontrollable"] == {"tension": ["roll"], "reel-rate": ["roll"]}
    taut = modes_report(tc.case("four-tether-1km"), "taut")["equilibria"][0]
    assert taut["uncontrollable"] == {"tension": [], "reel-rate": []}


def test_rate_damping_gain_is_the_papers_pair_law_for_two_tethers():
    # two tethers at c = +-c0 in the plane: lambda_1 - lambda_2 = 2 zeta sqrt(3) l^2 / c0 alpha',
    # the radial PD shared equally (laws.py docstring, the law as first shipped)
    c0, ell, kp, kd, zeta = 5e-3, 1.0, 12.0, 4.2, 0.5
    K = rate_damping_gain([[c0, 0.0], [-c0, 0.0]], ell, kp, kd, zeta, zeta)
    k = 2 * zeta * math.sqrt(3) * ell**2 / c0
    want = np.zeros((2, 6))
    want[:, 2], want[:, 5] = -kp / 2, -kd / 2
    want[0, 3], want[1, 3] = -k / 2, k / 2
    np.testing.assert_allclose(K, want, rtol=1e-12, atol=1e-12 * k)


def test_rate_damping_gain_meets_its_three_wishes_on_four_tethers():
    lev = np.array([[5e-3, 0], [-5e-3, 0], [0, 5e-3], [0, -5e-3]])
    ell, kp, kd, zp, zr = 1.0, 12.0, 4.2, 0.5, 0.3
    K = rate_damping_gain(lev, ell, kp, kd, zp, zr)
    dx = np.array([0.0, 0.0, 1e-3, 0.02, -0.03, 1e-4])
    dlam = -K @ dx
    assert np.sum(dlam) == pytest.approx(kp * dx[2] + kd * dx[5], rel=1e-12)
    # pitch torque -sum(dlam c), roll torque +sum(dlam a), against the damping wished
    assert -np.sum(dlam * lev[:, 0]) == pytest.approx(-2 * zp * math.sqrt(3) * dx[3], rel=1e-12)
    assert np.sum(dlam * lev[:, 1]) == pytest.approx(-2 * zr * 2 * dx[4], rel=1e-12)


def _largest(r, orbit):
    k = (r.theta >= 2 * math.pi * (orbit - 1)) & (r.theta < 2 * math.pi * orbit)
    return np.max(np.abs(r.alpha_rad[k])), np.max(np.abs(r.gamma_rad[k]))


@pytest.fixture(scope="module")
def four_tether_runs():
    system = tc.case("four-tether-1km")
    return {law: tc.simulate(system, orbits=4, controller=law) for law in LAWS}


@pytest.mark.parametrize("law", LAWS)
def test_each_law_damps_pitch_and_roll_on_four_tethers(four_tether_runs, law):
    # the requirement: the largest |alpha| and |gamma| in orbit 4 at most 10 % of orbit 1 for
    # the LQRs (and rate-damping), 30 % for onoff
    r = four_tether_runs[law]
    a1, g1 = _largest(r, 1)
    a4, g4 = _largest(r, 4)
    bound = 0.3 if law == "onoff" else 0.1
    assert a4 <= bound * a1 and g4 <= bound * g1, (a4 / a1, g4 / g1)


def test_onoff_loads_the_tether_whose_attachment_opposes_the_rate(four_tether_runs):
    r = four_tether_runs["onoff"]
    system = tc.case("four-tether-1km")
    lev = np.array([[t.attachment_m[2], t.attachment_m[0]] for t in system.tethers])
    state = r.extra["switch_state"].astype(int)
    w = lev[:, 0][None, :] * r.alpha_dtheta[:, None] - lev[:, 1][None, :] * r.gamma_dtheta[:, None]
    loaded = state > 0
    # only the loaded tether carries tension
    others = np.ones_like(r.tension_n, bool)
    others[np.arange(state.size)[loaded], state[loaded] - 1] = False
    assert np.all(r.tension_n[loaded][others[loaded]] == 0.0)
    # the loaded tether removes energy: its lever is positive wherever the choice is clear
    # (the band and dwell delay a switch; by at most 20 s, a few per cent of a pitch period)
    clear = loaded & (np.max(w, axis=1) - np.sort(w, axis=1)[:, -2] > 4 * 0.002 * 10.0)
    chosen = w[np.arange(state.size), np.maximum(state, 1) - 1]
    assert np.mean(chosen[clear] > 0) > 0.95
    assert r.controller["switches"] > 4


def test_a_law_for_tethers_all_at_one_along_track_offset_is_refused():
    with pytest.raises(tc.ConfigurationError, match="different along-track offsets"):
        bind_design(load_design("rate-damping"), tc.case("paper-1km-single"))


def test_rate_damping_gain_with_more_wishes_than_tethers_keeps_the_total():
    # two tethers, one out of the plane: three wishes, two tensions. The radial PD's total is met
    # exactly; the one tension difference is the least-squares best for the two torques
    from tethercontrol.design.laws import delivered_torques

    lev = np.array([[5e-3, 3e-3], [-5e-3, 0.0]])
    K = rate_damping_gain(lev, 1.0, 12.0, 4.2, 0.5, 0.5)
    assert np.sum(-K[:, 2]) == pytest.approx(12.0, rel=1e-12)
    assert np.sum(-K[:, 5]) == pytest.approx(4.2, rel=1e-12)
    assert np.allclose(np.sum(K[:, [3, 4]], axis=0), 0.0, atol=1e-9)
    d = np.array([1.0, -1.0]) / math.sqrt(2)  # the one difference direction
    wish = np.diag([-2 * 0.5 * math.sqrt(3), -2 * 0.5 * 2])  # torques per unit rate, wished
    T = delivered_torques(lev, K)
    # the torques' residual is orthogonal to what the difference can do
    reach = np.array([-(lev[:, 0] @ d), lev[:, 1] @ d])
    np.testing.assert_allclose(reach @ (T - wish), 0.0, atol=1e-9)
