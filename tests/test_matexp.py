"""The compiled matrix exponential (tethercontrol.integrate.matexp) against scipy.linalg.expm."""

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm

from tethercontrol.integrate.matexp import THETA_13, balance, expm


@pytest.mark.parametrize("norm", [1e-8, 0.01, 0.2, 0.9, 2.0, 3.0, THETA_13, 40.0, 900.0])
def test_expm_is_scipys(norm):
    # random 6 x 6 matrices scaled to 1-norms in each degree's range (3, 3, 5, 7, 9, 13), at
    # theta_13 and far above it (3 and 8 squarings)
    rng = np.random.default_rng(int(norm * 1e3) % 2**32)
    for _ in range(5):
        A = rng.standard_normal((6, 6))
        A *= norm / np.max(np.sum(np.abs(A), axis=0))
        ref = scipy_expm(A)
        np.testing.assert_allclose(expm(A), ref, rtol=1e-12 * max(1.0, norm),
                                   atol=1e-13 * np.max(np.abs(ref)))


def test_expm_of_an_undamped_oscillator_is_its_rotation():
    # [[0, 1], [-w^2, 0]] over t: [[cos wt, sin wt / w], [-w sin wt, cos wt]] (exact), w t = 3.1
    w, t = 70.0, 3.1 / 70.0
    # (badly scaled, as the filter's are: entries 6e-4 to 217. Balanced, its 1-norm is about
    # w t and it takes degree 13 without squaring: off the exact result by 8.8e-15 relative,
    # measured; unbalanced it took six squarings and was off by 2e-12; scipy's, which scales
    # less by other means (Al-Mohy & Higham 2009), by 1.2e-13)
    A = np.array([[0.0, t], [-w * w * t, 0.0]])
    c, s = np.cos(w * t), np.sin(w * t)
    exact = np.array([[c, s / w], [-w * s, c]])
    np.testing.assert_allclose(expm(A), exact, rtol=2e-14, atol=0)
    np.testing.assert_allclose(scipy_expm(A), exact, rtol=1e-12, atol=0)


def test_balancing_is_an_exact_similarity_that_lowers_the_norm():
    # B = D^-1 A D with D of powers of 2 (so exactly, entry by entry), on a matrix scaled by
    # 2^(+-20) and on the filter's Magnus step at 1 km (a 1 s sample; J from the model at its
    # equilibrium): its 1-norm 444 balanced to 0.87, about the elastic phase (0.72 rad)
    import tethercontrol as tc
    from tethercontrol.model.variational import flow_jacobian
    from tethercontrol.problem.build import build_problem

    rng = np.random.default_rng(3)
    D = np.diag(2.0 ** rng.integers(-20, 21, size=6))
    wild = np.linalg.inv(D) @ rng.standard_normal((6, 6)) @ D
    prob = build_problem(tc.case("paper-1km-two"))
    J = np.empty((6, 6))
    flow_jacobian(0.0, prob.y0, J, prob.estimator_model, prob.act)
    omega = prob.scaling.theta(1.0) * J
    for A, most in ((wild, 30.0), (omega, 1.0)):
        B, d = np.empty((6, 6)), np.empty(6)
        balance(A, B, d)
        assert np.array_equal(np.log2(d), np.round(np.log2(d)))
        assert np.array_equal(B, A * d[None, :] / d[:, None])
        assert np.abs(B).sum(0).max() <= most < np.abs(A).sum(0).max()
        np.testing.assert_allclose(expm(A), scipy_expm(A), rtol=1e-13,
                                   atol=1e-14 * np.abs(scipy_expm(A)).max())
