import matplotlib
import pytest

from tethercontrol import ConfigurationError
from tethercontrol.results.plotting import plot_result


def test_plots_have_labelled_axes_and_legends(run_1km_two):
    for kind, n_axes in (("tension", 3), ("pitch", 1), ("overview", 5)):
        fig = plot_result(run_1km_two, kind)
        assert isinstance(fig, matplotlib.figure.Figure)
        axes = fig.get_axes()
        assert len(axes) == n_axes
        assert all(ax.get_ylabel() for ax in axes)
        assert "orbit" in axes[-1].get_xlabel()
        assert all(ax.get_legend() is not None for ax in axes)
    # the tension panels plot exactly the result's numbers
    fig = plot_result(run_1km_two, "tension")
    line = fig.get_axes()[1].get_lines()[0]
    assert (line.get_ydata() == run_1km_two.tension_n[:, 0]).all()


def test_unknown_kind(run_1km_two):
    with pytest.raises(ConfigurationError, match="kind must be"):
        plot_result(run_1km_two, "bode")


def test_the_estimate_plot_puts_its_linear_range_on_a_decade():
    # the error panels are symlog with the linear range at the decade at or below the band's
    # median 1-sigma, so that the ticks at its ends are decades and do not crowd the zero label
    import math

    import numpy as np

    import tethercontrol as tc

    r = tc.simulate(tc.case("paper-100km-two"), 0.05, controller="lqr-reel-rate", estimator="ekf",
                    seed=3)
    fig = plot_result(r, "estimate")
    axes = fig.get_axes()
    assert len(axes) == 3 and all(ax.get_ylabel() for ax in axes)
    for ax, std, least in ((axes[1], np.degrees(r.extra["alpha_std_rad"]), 1e-4),
                           (axes[2], r.extra["alpha_dtheta_std"], 1e-6)):
        lin = ax.yaxis.get_transform().linthresh
        assert math.log10(lin) == round(math.log10(lin))
        assert lin <= max(least, np.median(std)) < 10 * lin
