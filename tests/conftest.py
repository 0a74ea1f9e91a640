"""Shared fixtures; the project root on ``sys.path``, so that ``analyses`` imports whatever
folder pytest runs from."""

import os
import sys
from pathlib import Path

import matplotlib
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
matplotlib.use("Agg")

import numpy as np  # noqa: E402

import tethercontrol as tc  # noqa: E402
from tethercontrol.problem.winches import Winch  # noqa: E402


def on_winches(case="paper-1km-two", **kw):
    """``case`` (a preset's name or a System) with each tether on a winch of its own,
    ``Winch(J, **kw)``."""
    s = tc.case(case) if isinstance(case, str) else case
    return s.replace(winches=tuple(Winch(j + 1, **kw) for j in range(s.n_tethers)))


def state_slope(f, y, index):
    """The columns ``df/dy[i]`` for ``i`` in ``index``, by central differences with the step
    ``1e-7 max(1, |y[i]|)``."""
    cols = []
    for i in index:
        h = 1e-7 * max(1.0, abs(y[i]))
        yp, ym = y.copy(), y.copy()
        yp[i] += h
        ym[i] -= h
        cols.append((f(yp) - f(ym)) / (2 * h))
    return np.column_stack(cols)


def paper_transform(eq, size):
    """The matrix from the paper's states to the Cartesian ones at the equilibrium ``eq``
    (position and velocity blocks; the states after the sixth kept as they are)."""
    from tethercontrol.linear.linearization import _position_jacobian

    T = np.eye(size)
    T[:3, :3] = T[3:6, 3:6] = _position_jacobian(eq.alpha_rad, eq.gamma_rad,
                                                float(np.linalg.norm(eq.state[:3])))
    return T


def assert_linear_model(lin, A, B, eq, atol):
    """``lin``'s A and B against the Cartesian slopes ``A``, ``B`` taken to the paper's states,
    to ``rtol = 1e-6`` and ``atol`` times each matrix's largest entry."""
    T = paper_transform(eq, A.shape[0])
    np.testing.assert_allclose(np.linalg.solve(T, A @ T), lin.A, rtol=1e-6,
                               atol=atol * np.abs(lin.A).max())
    np.testing.assert_allclose(np.linalg.solve(T, B), lin.B, rtol=1e-6,
                               atol=atol * np.abs(lin.B).max())


def input_slope(f, m, step):
    """The columns ``df/du_j`` at ``u = 0`` (``m`` inputs) by central differences of ``step``."""
    cols = []
    for j in range(m):
        u = np.zeros(m)
        u[j] = step
        cols.append((f(u) - f(-u)) / (2 * step))
    return np.column_stack(cols)


@pytest.fixture(scope="session")
def run_1km_two():
    """paper-1km-two, 2 orbits at the default tolerances (shared by several tests)."""
    return tc.simulate(tc.case("paper-1km-two"), orbits=2.0)


@pytest.fixture(scope="session")
def run_100km_two():
    return tc.simulate(tc.case("paper-100km-two"), orbits=2.0)


@pytest.fixture(scope="session")
def continuous_design_text():
    """A continuous-time LQR design file (``sample_period_s = 0``): ``lqr-tension``'s weights."""
    return """
law = "lqr-tension"
sample_period_s = 0.0
[actuator]
kind = "tension"
tension_max_n = 150.0
lag_s = 0.0
[parameters]
max_alpha_rad = 0.02
max_gamma_rad = 0.02
max_length_fraction = 0.01
max_alpha_dtheta = 0.02
max_gamma_dtheta = 0.02
max_length_rate_fraction = 0.01
max_tension_fraction = 0.5
"""


#: local workers for the Monte Carlo tests: two where the machine has them (a Monte Carlo
#: refuses more workers than cores)
WORKERS = min(2, os.cpu_count() or 1)
