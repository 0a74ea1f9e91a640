"""The chi-square quantiles the filters' gates, watches and Monte Carlo bounds use, against
``scipy.stats.chi2.ppf``; and an open-loop run that does without ``scipy.stats``."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import chi2

from tethercontrol.estimation.chisquare import chi2_ppf


def test_the_quantiles_are_scipy_stats_to_the_bit():
    p = np.array([1e-12, 0.001, 0.025, 0.5, 0.9, 0.975, 0.999, 0.9999, 1.0 - 1e-12])
    for df in (1, 2, 3, 59, 120, 300, 2400, 1e4):
        np.testing.assert_array_equal(chi2_ppf(p, df), chi2.ppf(p, df))
    # a scalar, as the gate and the divergence watch take it: a numpy float, as scipy's
    for p1, df1 in ((0.9999, 1), (0.999, 120), (0.01, 59)):
        q = chi2_ppf(p1, df1)
        assert type(q) is type(chi2.ppf(p1, df1)) and q == chi2.ppf(p1, df1)
    # (arrays of degrees of freedom broadcast, as the Monte Carlo's bounds take them)
    np.testing.assert_array_equal(chi2_ppf([0.025, 0.975], np.array([[6.0], [600.0]])),
                                  chi2.ppf([0.025, 0.975], np.array([[6.0], [600.0]])))


@pytest.mark.parametrize("p, df", [(0.0, 1), (1.0, 1), (0.5, 0), (np.nan, 1)])
def test_a_quantile_outside_its_domain_is_refused(p, df):
    with pytest.raises(ValueError, match="chi2_ppf needs 0 < p < 1 and df > 0"):
        chi2_ppf(p, df)


def test_an_open_loop_run_does_not_import_scipy_stats():
    # (about half a second of a process's start; python-control and filterpy load it for a
    # closed-loop or filtered run)
    code = ("import sys, tethercontrol as tc, tethercontrol.runs.montecarlo, tethercontrol.app.cli; "
            "tc.simulate(tc.case('paper-1km-two'), 0.01); print('scipy.stats' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
