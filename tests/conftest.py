import matplotlib
import pytest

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
