"""Actuators, the loop part between a controller's command and the plant (nondimensional).

Both kinds hold a command for one controller sample (zero-order hold) and write what they deliver
into the core's actuator table (:mod:`tethercontrol.model.records`), so that every integrated segment is
smooth:

* :class:`TensionServo`: an ideal tension servo. The command is limited to ``[0, tension_max]``
  and the delivered tension moves towards it through a first-order lag ``tau`` (exactly, within
  the sample). The tether then pulls with that tension whatever its strain (the servo pays out or
  reels in as needed), so it has no slack events; its unstretched length is the reel length that
  carries that tension, ``L0 = L_j / (1 + T / EA)``.
* :class:`WinchTension`: the same command for tethers on winches: each winch's tension loop is
  asked for the servo's lagged tension (:mod:`tethercontrol.model.winch`), the commands raised
  to the winches' least tensions with the total kept (:func:`floor_allocation`) and limited to
  ``tension_max``, and the tether stays elastic, its unstretched length the drum's.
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
from collections import namedtuple

import numpy as np

from ..compiled import kernel
from ..model.records import (
    LAM_START,
    LAM_TARGET,
    TAU,
    TENSION_MODE,
    THETA_REF,
    U_REF,
    U_SLOPE,
    WINCH_DRIVE,
)

__all__ = ["RampBuffers", "Reel", "TensionServo", "WinchTension", "floor_allocation",
           "ramp_buffers", "ramp_into", "reel_ramp", "reel_segments", "reel_travel", "set_reel"]


class TensionServo:
    """Ideal tension servos, one per tether, with a first-order lag (see the module docstring)."""

    kind = "tension"
    #: the tethers hang on the servos (their tension is the servo's, their length what carries it)
    servo = True

    def __init__(self, n, tension_max, tau):
        self.n = n
        self.tension_max = float(tension_max)
        self.tau = float(tau)
        self.delivered_now = np.zeros(n)
        self.travel = np.zeros(n)
        #: 1 per tether, 0 for one that has been cut (its target is zero from then on)
        self.live = np.ones(n)
        #: the least tension commanded, per tether (0: a servo may be asked to let go)
        self.floor = np.zeros(n)

    def setup(self, act, lam0):
        act[:, TENSION_MODE] = 1.0
        act[:, LAM_TARGET] = lam0
        act[:, LAM_START] = lam0
        self.delivered_now = np.array(lam0, float)

    def limit(self, cmd):
        return np.clip(cmd, self.floor, self.tension_max)

    def plan(self, t0, t1, cmd, act):
        target = self.limit(cmd) * self.live
        act[:, U_REF] = 0.0
        act[:, THETA_REF] = t0
        act[:, LAM_TARGET] = target
        act[:, LAM_START] = self.delivered_now
        act[:, TAU] = self.tau
        decay = math.exp(-(t1 - t0) / self.tau) if self.tau > 0 else 0.0
        self.delivered_now = target + (self.delivered_now - target) * decay
        return [(t0, t1, None)]

    def apply(self, piece, a, b, act):
        """Nothing to change within a hold: the lag is referred to the sample's start."""

    def delivered(self, theta, lam, act):
        return lam


class WinchTension(TensionServo):
    """A tension command for tethers on winches: the servo's lagged tension is each winch's
    tension loop's reference (see the module docstring), held at least at ``floor`` (per
    tether); ``delivered`` is the tension at the drum."""

    servo = False

    @classmethod
    def of(cls, servo: TensionServo, floor) -> WinchTension:
        """The same limits and lag as ``servo``'s, on the winches, with the least tensions
        ``floor`` (nondimensional, per tether)."""
        out = cls(servo.n, servo.tension_max, servo.tau)
        out.floor = np.asarray(floor, float).copy()
        return out

    def setup(self, act, lam0):
        super().setup(act, lam0)
        act[:, TENSION_MODE] = 0.0
        act[:, WINCH_DRIVE] = 1.0

    def limit(self, cmd):
        out = np.empty(self.n)
        floor_allocation(np.asarray(cmd, float), self.floor, self.tension_max, self.live, out)
        return out


@kernel
def floor_allocation(u, floor, limit, live, out):
    """The commands ``u`` limited to ``[0, limit]`` as a servo's are, with each live tether's
    then raised to its ``floor`` (below ``limit``), into ``out``: what the floor adds is taken
    from the tethers above their floors, in proportion to their margin over it, so that the
    total tension stays what the servos would deliver (the length's control keeps its
    authority, the differential gives way), unless that is less than the floors' sum. A cut
    tether (``live`` 0) gets 0; with every floor 0 the commands are the servo's."""
    deficit = 0.0
    margin = 0.0
    for j in range(u.size):
        uj = min(max(u[j], 0.0), limit)
        if live[j] == 0.0:
            out[j] = 0.0
        elif uj < floor[j]:
            deficit += floor[j] - uj
            out[j] = floor[j]
        else:
            margin += uj - floor[j]
            out[j] = uj
    if deficit > 0.0 and margin > 0.0:
        keep = max(0.0, 1.0 - deficit / margin)
        for j in range(u.size):
            if live[j] != 0.0 and out[j] > floor[j]:
                out[j] = floor[j] + (out[j] - floor[j]) * keep


def reel_segments(t0, t1, u_cur, u_cmd, a_max):
    """Split ``[t0, t1]`` where each tether's ramp towards ``u_cmd`` ends
    (:func:`tethercontrol.loop.reel_ramp`, the compiled loop's own).

    Returns ``[(a, b, (u_at_a, slope))]`` with per-tether arrays, and the rates at ``t1``.
    """
    cuts, u_a, slope, u_end = reel_ramp(float(t0), float(t1), np.asarray(u_cur, float),
                                                 np.asarray(u_cmd, float), np.asarray(a_max, float))
    segs = [(cuts[q], cuts[q + 1], (u_a[q], slope[q])) for q in range(cuts.size - 1)]
    return segs, u_end


class Reel:
    """Reel-rate actuators, one per tether, with rate and acceleration limits."""

    kind = "reel-rate"
    #: the tethers are elastic, their unstretched lengths the reels' (not held by servos)
    servo = False

    def __init__(self, n, rate_max, accel_max):
        self.n = n
        self.rate_max = float(rate_max)
        self.accel_max = np.full(n, float(accel_max))
        self.rate_now = np.zeros(n)
        self.travel = np.zeros(n)

    def setup(self, act, lam0):
        self.rate_now = act[:, U_REF].copy()

    def limit(self, cmd):
        return np.clip(cmd, -self.rate_max, self.rate_max)

    def plan(self, t0, t1, cmd, act):
        segs, self.rate_now = reel_segments(t0, t1, self.rate_now, self.limit(cmd), self.accel_max)
        return segs

    def apply(self, piece, a, b, act):
        seg0, _, (u_a, slope) = piece
        act[:, U_REF] = u_a + slope * (a - seg0)
        act[:, U_SLOPE] = slope
        act[:, THETA_REF] = a
        for j in range(self.n):
            self.travel[j] += reel_travel(act[j, U_REF], slope[j], b - a)

    def delivered(self, theta, lam, act):
        return act[:, U_REF] + act[:, U_SLOPE] * (
            np.asarray(theta)[:, None] - act[:, THETA_REF])


@kernel
def reel_travel(u0, slope, dt):
    """Reel travel ``|dL0|`` over a piece with rate ``u0 + slope s``, ``0 <= s <= dt``: split where
    the rate crosses zero."""
    if slope != 0.0:
        s0 = -u0 / slope
        if 0.0 < s0 < dt:
            return abs(u0 * s0 + 0.5 * slope * s0 * s0) + abs(0.5 * slope * (dt - s0) ** 2)
    return abs(u0 * dt + 0.5 * slope * dt * dt)


#: The buffers of :func:`ramp_into` for N tethers (:func:`ramp_buffers`): each tether's time to
#: reach its command, the hold's cuts (at most N + 2), each piece's rates at its start and
#: slopes (pieces x N) and the rates at the hold's end.
RampBuffers = namedtuple("RampBuffers", ["reach", "cuts", "u_a", "slope", "end"])


@kernel
def ramp_buffers(n):
    """Empty :data:`RampBuffers` for ``n`` tethers."""
    return RampBuffers(np.empty(n), np.empty(n + 2), np.empty((n + 1, n)), np.empty((n + 1, n)),
                       np.empty(n))


@kernel
def reel_ramp(t, t1, rate, u, a_max):
    """A reel hold over ``[t, t1]``: each rate ramps from ``rate`` towards ``u`` at ``a_max`` and is
    then held. Returns the cuts (where a ramp ends), each piece's rates at its start and slopes
    (pieces x N), and the rates at ``t1``; :class:`Reel` uses it, the compiled loops
    :func:`ramp_into`."""
    buf = ramp_buffers(rate.size)
    nc = ramp_into(t, t1, rate, u, a_max, buf)
    return (buf.cuts[:nc].copy(), buf.u_a[:nc - 1].copy(), buf.slope[:nc - 1].copy(),
            buf.end.copy())


@kernel
def ramp_into(t, t1, rate, u, a_max, buf):
    """:func:`reel_ramp` into ``buf`` (:data:`RampBuffers`), nothing allocated: returns the number
    of cuts ``nc``, the hold being ``buf.cuts[:nc]``, ``buf.u_a[:nc - 1]``,
    ``buf.slope[:nc - 1]`` and ``buf.end``."""
    n = rate.size
    dt = t1 - t
    reach, cuts, u_a, slope, end = buf
    nc = np.int64(1)  # (not the literal 1, for which numba would compile _insert_cut apart)
    cuts[0] = t
    for j in range(n):
        reach[j] = 0.0
        if math.isfinite(a_max[j]) and a_max[j] > 0.0:
            reach[j] = abs(u[j] - rate[j]) / a_max[j]
        if 0.0 < reach[j] < dt:
            nc = _insert_cut(cuts, nc, t + reach[j])
    nc = _insert_cut(cuts, nc, t1)
    for q in range(nc - 1):
        mid = 0.5 * (cuts[q] + cuts[q + 1]) - t  # decide at the midpoint: a cut lies on a ramp's end
        for j in range(n):
            if reach[j] > mid:  # ramping throughout this piece
                a = math.copysign(a_max[j], u[j] - rate[j])
                u_a[q, j] = rate[j] + a * (cuts[q] - t)
                slope[q, j] = a
            else:
                u_a[q, j] = u[j]
                slope[q, j] = 0.0
    for j in range(n):
        end[j] = rate[j] + math.copysign(a_max[j], u[j] - rate[j]) * dt if reach[j] >= dt else u[j]
    return nc


@kernel
def _insert_cut(cuts, nc, c):
    """``c`` into the sorted ``cuts[:nc]``, unless it is there already (a ramp ending exactly at
    another cut makes no empty piece); returns the new count."""
    i = nc
    while i > 0 and cuts[i - 1] > c:
        i -= 1
    if i > 0 and cuts[i - 1] == c:
        return nc
    for q in range(nc, i, -1):
        cuts[q] = cuts[q - 1]
    cuts[i] = c
    return nc + 1


@kernel
def set_reel(act, q, a, b, cs, u_a, slope, travel):
    """The reel table for the part ``[a, b]`` of piece ``q`` of a hold (:func:`reel_ramp`'s
    ``cs, u_a, slope``), as :meth:`Reel.apply` sets it, and its travel."""
    for j in range(act.shape[0]):
        act[j, U_REF] = u_a[q, j] + slope[q, j] * (a - cs[q])
        act[j, U_SLOPE] = slope[q, j]
        act[j, THETA_REF] = a
        travel[j] += reel_travel(act[j, U_REF], slope[q, j], b - a)
