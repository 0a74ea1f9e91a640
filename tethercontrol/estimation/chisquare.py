"""Chi-square quantiles, for the gates, watches and consistency bounds.

``chi2_ppf(p, df)`` is ``scipy.stats.chi2.ppf(p, df)`` for ``0 < p < 1`` and ``df > 0``, to
the bit: ``2 gammaincinv(df / 2, p)``, the expression ``scipy.stats`` evaluates there, taken
from ``scipy.special`` directly, so that importing the run modules does not load
``scipy.stats`` (about half a second): an open-loop run does without it. (python-control and
filterpy load it for a closed-loop or filtered run.)
"""

from __future__ import annotations

import numpy as np
from scipy.special import gammaincinv

__all__ = ["chi2_ppf"]


def chi2_ppf(p, df):
    """The ``p`` quantile of chi-square with ``df`` degrees of freedom (arrays broadcast);
    ``p`` in ``(0, 1)``, ``df > 0``, else ValueError."""
    p, df = np.asarray(p, float), np.asarray(df, float)
    if not (np.all((p > 0.0) & (p < 1.0)) and np.all(df > 0.0)):
        raise ValueError(f"chi2_ppf needs 0 < p < 1 and df > 0, got p = {p}, df = {df}")
    return 2.0 * gammaincinv(df / 2.0, p)
