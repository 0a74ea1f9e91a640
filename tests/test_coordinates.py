"""The compiled coordinate changes and unclipped tensions against their numpy references."""

from __future__ import annotations

import numpy as np
import pytest

import tethercontrol as tc
from tethercontrol.model import jacobians, kinematics, plant, tension, transforms
from tethercontrol.problem.build import build_problem

STATES = [np.array([0.3, -0.2, 1.1, 0.05, -0.02, 0.01]),
          np.array([-2.9, 1.2, 0.7, 1.5, 0.3, -0.4])]  # near the atan2 cut, large roll


@pytest.mark.parametrize("q", STATES)
def test_round_trip_and_the_numpy_kinematics(q):
    y6 = transforms.cartesian_state(q)
    np.testing.assert_allclose(y6[:3], kinematics.position(q[0], q[1], q[2]), atol=1e-15)
    np.testing.assert_allclose(y6[3:], kinematics.velocity(*q), atol=1e-15)
    np.testing.assert_allclose(transforms.spherical_state(y6), np.array(kinematics.angles(y6[:3], y6[3:])),
                               atol=1e-14)
    np.testing.assert_allclose(transforms.spherical_state(y6), q, atol=1e-13)


@pytest.mark.parametrize("q", STATES)
def test_jacobians_are_inverse_and_match_central_differences(q):
    T = transforms.cartesian_jacobian(q)
    fd = np.zeros((6, 6))
    for k in range(6):
        dq = np.zeros(6)
        dq[k] = 1e-7
        fd[:, k] = (transforms.cartesian_state(q + dq) - transforms.cartesian_state(q - dq)) / 2e-7
    np.testing.assert_allclose(T, fd, rtol=1e-6, atol=1e-8)
    S = transforms.spherical_jacobian(transforms.cartesian_state(q))
    np.testing.assert_allclose(S @ T, np.eye(6), atol=1e-10)


def test_unclipped_tensions_continue_the_taut_branch():
    prob = build_problem(tc.load_case("paper-1km-two", ["tether.damping_s=2.0"]))
    y = prob.y0.copy()
    y[3] += 2e-3  # a velocity, so that the damping term matters
    for l0 in (prob.y0[6:], prob.y0[6:] * np.array([1.0, 1.02])):  # both taut; tether 2 slack
        y[6:] = l0
        s, C = tension.unclipped_tensions(0.0, y, prob.model, prob.act)
        _, _, Ct, _ = jacobians.branch_jacobians(y, (True, True), prob.P, prob.delta, prob.eta,
                                                 prob.kreel, np.zeros(2))
        np.testing.assert_allclose(C, Ct[:, :6], rtol=1e-12, atol=1e-9)
        lam, _ = plant.tensions_and_strains(np.zeros(1), y[None], prob.model, prob.act)
        np.testing.assert_allclose(np.maximum(s, 0.0), lam[0], rtol=1e-12)
    assert s[1] < 0.0  # the slack tether: negative, where the clipped law gives zero
