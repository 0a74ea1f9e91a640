"""A law regulating about a periodic reference instead of its rest state.

On an eccentric orbit the rest state is a forced libration (:mod:`tethercontrol.linear.floquet`).
A law designed about the circular orbit's rest state regulates about the local vertical and
fights that libration at the orbital rate; :class:`PeriodicReference` has it regulate about the
libration instead: at each sample it hands the law the signal vector moved by the reference's
deviation from the law's rest state, ``s - (s_ref(theta) - s_eq)``, so that along the
libration the law sees its rest state and commands its rest command. The libration is a
solution of the uncontrolled plant with the reels held: a reel-rate law's rest command (zero
reel rate) keeps it. A tension law's rest tension does not (the elastic tethers' tension changes
along the libration), so its command gains the libration's tensions as a feedforward,
``u + (lambda_ref(theta) - lambda_eq)``: servos delivering the tensions the elastic tethers
carry along the libration hold the subsatellite on it. The reference is interpolated linearly
in ``theta`` (mod one orbit) on the periodic solution's grid.
"""

from __future__ import annotations

import math

import numpy as np

from .controller import Measurement, Wrapped

__all__ = ["PeriodicReference"]


class PeriodicReference(Wrapped):
    """``inner`` (a law on the signal vector, designed about ``s_eq``) about the periodic
    signals ``s_ref`` (rows at the orbit angles ``grid`` over one period ``2 pi``). A per-sample
    law: it runs in the Python loop."""

    def __init__(self, inner, grid, s_ref, s_eq):
        super().__init__(inner)
        self.grid = np.asarray(grid, float)
        self.shift = np.asarray(s_ref, float) - np.asarray(s_eq, float)[None, :]

    def deviation(self, theta) -> np.ndarray:
        """``s_ref(theta) - s_eq``."""
        t = math.fmod(theta, 2.0 * math.pi)
        return np.array([np.interp(t, self.grid, col) for col in self.shift.T])

    def command(self, meas):
        d = self.deviation(meas.theta)
        nx = meas.x.size
        u = self.inner.command(Measurement(meas.theta, meas.x - d[:nx], meas.tension - d[nx:]))
        return u + d[nx:] if self.kind == "tension" else u
