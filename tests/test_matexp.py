"""The compiled matrix exponential (tethercontrol.matexp) against scipy.linalg.expm."""

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm

from tethercontrol.matexp import THETA_13, expm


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
    # (badly scaled, as the filter's are: entries 6e-4 to 217, so six squarings; this one is off
    # the exact result by 2e-12 relative, scipy's, which scales less (Al-Mohy & Higham 2009), by
    # 1e-13, measured)
    A = np.array([[0.0, t], [-w * w * t, 0.0]])
    c, s = np.cos(w * t), np.sin(w * t)
    exact = np.array([[c, s / w], [-w * s, c]])
    np.testing.assert_allclose(expm(A), exact, rtol=1e-11, atol=0)
    np.testing.assert_allclose(scipy_expm(A), exact, rtol=1e-11, atol=0)
