import matplotlib
import pytest

from tethercontrol import ConfigurationError
from tethercontrol.plotting import plot_result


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
