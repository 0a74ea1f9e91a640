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
