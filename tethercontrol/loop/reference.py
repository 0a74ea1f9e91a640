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

About a linear law the wrapper runs in the compiled loops: its
:meth:`~PeriodicReference.linear_form` is the inner law's with the reference's table
(:data:`~tethercontrol.loop.records.LinearForm`, :func:`tethercontrol.loop.law_kernel.linear_law`);
its :meth:`~PeriodicReference.command` is the Python reference that loop is tested against.
"""

from __future__ import annotations

import math

import numpy as np

from .controller import Measurement, Wrapped

__all__ = ["PeriodicReference"]


class PeriodicReference(Wrapped):
    """``inner`` (a law on the signal vector, designed about ``s_eq``) about the periodic
    signals ``s_ref`` (rows at the orbit angles ``grid`` over one period ``2 pi``). About a
    linear law it runs compiled; about any other, in the Python loop."""

    def __init__(self, inner, grid, s_ref, s_eq):
        super().__init__(inner)
        self.grid = np.ascontiguousarray(grid, dtype=float)
        # (one row per signal: what the compiled law interpolates)
        self.shift = np.ascontiguousarray((np.asarray(s_ref, float)
                                           - np.asarray(s_eq, float)[None, :]).T)

    def deviation(self, theta) -> np.ndarray:
        """``s_ref(theta) - s_eq``."""
        t = math.fmod(theta, 2.0 * math.pi)
        return np.array([np.interp(t, self.grid, row) for row in self.shift])

    def linear_form(self):
        """The inner law's :data:`~tethercontrol.loop.records.LinearForm` with the reference's
        table (None where the inner law has none: it then runs in Python)."""
        inner = self.inner.linear_form()
        if inner is None:
            return None
        return inner._replace(ref_theta=self.grid, ref_shift=self.shift,
                              ref_feed=self.kind == "tension")

    def command(self, meas):
        d = self.deviation(meas.theta)
        nx = meas.x.size
        u = self.inner.command(Measurement(meas.theta, meas.x - d[:nx], meas.tension - d[nx:]))
        return u + d[nx:] if self.kind == "tension" else u
