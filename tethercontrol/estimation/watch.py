"""The parts that watch a filter's readings: the gate, the divergence watch and the fading.

* :class:`Gate`: a reading whose normalized innovation squared exceeds the
  ``gate_probability`` quantile of chi-square (1 degree of freedom) is left out of its update,
  and counted.
* :class:`DivergenceWatch`: the NIS averaged over consecutive blocks of ``divergence_window``
  samples; three blocks in a row above the 99.9 % chi-square bound of a block mean are
  divergence (a single block would fire by chance once in a thousand).
* :class:`Fading`: the innovation-driven inflation of the prior
  (:func:`tethercontrol.estimation.core.fade`): its table and its averaged innovations.
"""

from __future__ import annotations

import numpy as np

from .chisquare import chi2_ppf

__all__ = ["DivergenceWatch", "Fading", "Gate"]


class Gate:
    """The per-reading gate: ``limit`` on a reading's normalized innovation squared, and the
    readings rejected so far (``rejected``)."""

    def __init__(self, probability: float):
        self.limit = float(chi2_ppf(probability, 1))
        self.rejected = 0

    def reject(self, innovation, variance):
        """Which readings the gate rejects (counted), from their innovations and variances."""
        out = innovation * innovation / variance > self.limit
        self.rejected += int(out.sum())
        return out


class DivergenceWatch:
    """The divergence test on the NIS of a filter with ``nz`` readings a sample."""

    def __init__(self, window: int, nz: int):
        self.window = int(window)
        self.bound = chi2_ppf(0.999, self.window * nz) / self.window
        self.history = []
        self.high = 0
        self.diverged_theta = None

    def add(self, nis, theta):
        """One sample's NIS at ``theta``."""
        self.history.append(nis)
        w = self.window
        if len(self.history) % w == 0 and self.diverged_theta is None:
            self._judge(np.mean(self.history[-w:]), theta)

    def add_many(self, nis, theta):
        """:meth:`add` for a run of samples at once (the compiled loop's trace), with the same
        blocks and the same result as adding each in turn."""
        start = len(self.history)
        self.history.extend(np.asarray(nis, float).tolist())
        w = self.window
        base = (start // w) * w  # where the first block this call can complete begins
        tail = np.asarray(self.history[base:])  # (not the whole history at every call)
        for end in range(base + w, len(self.history) + 1, w):
            if self.diverged_theta is not None:
                break
            self._judge(np.mean(tail[end - w - base:end - base]), float(theta[end - 1 - start]))

    def _judge(self, block, theta):
        """One block's mean NIS: the count of high blocks in a row, and divergence at three."""
        self.high = self.high + 1 if block > self.bound else 0
        if self.high >= 3:
            self.diverged_theta = theta


class Fading:
    """The ``[fading]`` table of a design as the compiled update takes it, ``(rho, threshold,
    max_factor)`` (``max_factor`` 1: off) followed by the ceiling on each state's variance
    (``ceiling``: the initial prior's), the averaged normalized innovations squared ``memory``
    (one per reading, then the samples seen) and the last update's ``inflation`` (1: none)."""

    def __init__(self, table, n_readings: int, ceiling=()):
        head = ([1.0 - 1.0 / table["memory_samples"], table["threshold"], table["max_factor"]]
                if table is not None else [0.0, 0.0, 1.0])
        self.table = np.concatenate([head, np.asarray(ceiling, float)])
        self.memory = np.zeros(n_readings + 1)
        self.inflation = 1.0
