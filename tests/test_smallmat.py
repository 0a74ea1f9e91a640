"""The compiled small-matrix products and solve (tethercontrol.integrate.smallmat) against numpy's."""

import numpy as np

from tethercontrol.integrate.smallmat import matmul, norm1, solve


def test_products_are_numpys():
    rng = np.random.default_rng(7)
    A, B, C = rng.standard_normal((6, 6)), rng.standard_normal((6, 6)), rng.standard_normal((2, 6))
    out = np.empty((6, 6))
    matmul(A, B, out)
    np.testing.assert_allclose(out, A @ B, rtol=1e-14, atol=1e-14)
    matmul(A, B.T, out)  # (a transposed view, as the prediction's A B^T)
    np.testing.assert_allclose(out, A @ B.T, rtol=1e-14, atol=1e-14)
    assert norm1(C) == np.linalg.norm(C, 1)
    out2 = np.empty((2, 6))
    matmul(C, A, out2)  # (rectangular, as the readings' slopes)
    np.testing.assert_allclose(out2, C @ A, rtol=1e-14, atol=1e-14)


def test_solve_is_numpys_with_pivoting():
    rng = np.random.default_rng(8)
    for _ in range(20):
        A, B = rng.standard_normal((6, 6)), rng.standard_normal((6, 6))
        np.testing.assert_allclose(solve(A, B), np.linalg.solve(A, B), rtol=1e-10, atol=1e-12)
    # a zero leading pivot needs the row exchange; A itself is left alone
    A = np.array([[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]])
    A0 = A.copy()
    B = np.eye(3)
    np.testing.assert_allclose(solve(A, B), np.linalg.inv(A0), rtol=1e-14, atol=1e-15)
    assert np.array_equal(A, A0)
