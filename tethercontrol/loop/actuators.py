"""Actuators, the loop part between a controller's command and the plant (nondimensional).

Both kinds hold a command for one controller sample (zero-order hold) and write what they deliver
into the core's actuator table (:mod:`tethercontrol.model.dynamics`), so that every integrated segment is
smooth:

* :class:`TensionServo`: an ideal tension servo. The command is limited to ``[0, tension_max]``
  and the delivered tension moves towards it through a first-order lag ``tau`` (exactly, within
  the sample). The tether then pulls with that tension whatever its strain (the servo pays out or
  reels in as needed), so it has no slack events; its unstretched length is the reel length that
  carries that tension, ``L0 = L_j / (1 + T / EA)``.
* :class:`Reel`: a reel-rate actuator. The command is limited to ``+-rate_max``; the rate ramps
  towards it at no more than ``accel_max`` and is then held, and the sample is split where a ramp
  ends. The tether stays elastic, with its slack/taut events.

Interface (what the loops call): ``setup(act, lam0)`` before a run; ``plan(t0, t1, cmd, act)`` at
a controller sample returns the pieces ``[(a, b, data)]`` of the hold; ``apply(piece, a, b, act)``
before integrating ``[a, b]`` inside a piece; ``delivered(theta, lam, act)`` the delivered values at
output points; ``travel`` the reel travel so far (per tether, ``L_ref``).
"""

from __future__ import annotations

import math

import numpy as np

from ..model import dynamics
from . import linear_kernel

__all__ = ["TensionServo", "reel_segments", "Reel"]


class TensionServo:
    """Ideal tension servos, one per tether, with a first-order lag (see the module docstring)."""

    kind = "tension"

    def __init__(self, n, tension_max, tau):
        self.n = n
        self.tension_max = float(tension_max)
        self.tau = float(tau)
        self.delivered_now = np.zeros(n)
        self.travel = np.zeros(n)

    def setup(self, act, lam0):
        act[:, dynamics.TENSION_MODE] = 1.0
        act[:, dynamics.LAM_TARGET] = lam0
        act[:, dynamics.LAM_START] = lam0
        self.delivered_now = np.array(lam0, float)

    def limit(self, cmd):
        return np.clip(cmd, 0.0, self.tension_max)

    def plan(self, t0, t1, cmd, act):
        target = self.limit(cmd)
        act[:, dynamics.U_REF] = 0.0
        act[:, dynamics.THETA_REF] = t0
        act[:, dynamics.LAM_TARGET] = target
        act[:, dynamics.LAM_START] = self.delivered_now
        act[:, dynamics.TAU] = self.tau
        decay = math.exp(-(t1 - t0) / self.tau) if self.tau > 0 else 0.0
        self.delivered_now = target + (self.delivered_now - target) * decay
        return [(t0, t1, None)]

    def apply(self, piece, a, b, act):
        """Nothing to change within a hold: the lag is referred to the sample's start."""

    def delivered(self, theta, lam, act):
        return lam


def reel_segments(t0, t1, u_cur, u_cmd, a_max):
    """Split ``[t0, t1]`` where each tether's ramp towards ``u_cmd`` ends
    (:func:`tethercontrol.loop.linear_kernel.reel_ramp`, the compiled loop's own).

    Returns ``[(a, b, (u_at_a, slope))]`` with per-tether arrays, and the rates at ``t1``.
    """
    cuts, u_a, slope, u_end = linear_kernel.reel_ramp(float(t0), float(t1), np.asarray(u_cur, float),
                                                 np.asarray(u_cmd, float), np.asarray(a_max, float))
    segs = [(cuts[q], cuts[q + 1], (u_a[q], slope[q])) for q in range(cuts.size - 1)]
    return segs, u_end


class Reel:
    """Reel-rate actuators, one per tether, with rate and acceleration limits."""

    kind = "reel-rate"

    def __init__(self, n, rate_max, accel_max):
        self.n = n
        self.rate_max = float(rate_max)
        self.accel_max = np.full(n, float(accel_max))
        self.rate_now = np.zeros(n)
        self.travel = np.zeros(n)

    def setup(self, act, lam0):
        self.rate_now = act[:, dynamics.U_REF].copy()

    def limit(self, cmd):
        return np.clip(cmd, -self.rate_max, self.rate_max)

    def plan(self, t0, t1, cmd, act):
        segs, self.rate_now = reel_segments(t0, t1, self.rate_now, self.limit(cmd), self.accel_max)
        return segs

    def apply(self, piece, a, b, act):
        seg0, _, (u_a, slope) = piece
        act[:, dynamics.U_REF] = u_a + slope * (a - seg0)
        act[:, dynamics.U_SLOPE] = slope
        act[:, dynamics.THETA_REF] = a
        for j in range(self.n):
            self.travel[j] += linear_kernel.reel_travel(act[j, dynamics.U_REF], slope[j], b - a)

    def delivered(self, theta, lam, act):
        return act[:, dynamics.U_REF] + act[:, dynamics.U_SLOPE] * (
            np.asarray(theta)[:, None] - act[:, dynamics.THETA_REF])
