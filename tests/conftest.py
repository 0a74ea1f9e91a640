"""Shared fixtures; the project root on ``sys.path``, so that ``analyses`` imports whatever
folder pytest runs from."""

import os
import sys
from pathlib import Path

import matplotlib
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
matplotlib.use("Agg")

import tethercontrol as tc  # noqa: E402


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
