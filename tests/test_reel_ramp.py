"""The reel's ramp over a controller sample, as the compiled loops take it without allocating.

Each rate ramps from where it is towards its command at the acceleration limit and is then held;
the sample is split where a ramp ends, so that every integrated piece is smooth. The reference
here is the rate written down directly as a function of time, the pieces as the sorted set of
ramp ends.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tethercontrol.loop.actuators import ramp_buffers, ramp_into, reel_ramp


def _rate(j, s, t, rate, u, a_max):
    """Tether ``j``'s rate at ``s`` of a hold starting at ``t``: a ramp at ``a_max``, then ``u``."""
    if not (math.isfinite(a_max[j]) and a_max[j] > 0.0):
        return u[j]
    reach = abs(u[j] - rate[j]) / a_max[j]
    if s - t >= reach:
        return u[j]
    return rate[j] + math.copysign(a_max[j], u[j] - rate[j]) * (s - t)


def _check(t, t1, rate, u, a_max):
    cs, u_a, slope, end = reel_ramp(t, t1, rate, u, a_max)
    # a piece starts at t + reach, so its time since t carries t's rounding (eps t) times the
    # acceleration: the rates agree to that
    a_top = max([a for a in a_max if math.isfinite(a)] + [1.0])
    tol = 8 * np.finfo(float).eps * max(1.0, abs(t1)) * a_top
    ends = {t, t1}
    for j in range(rate.size):
        if math.isfinite(a_max[j]) and a_max[j] > 0.0:
            reach = abs(u[j] - rate[j]) / a_max[j]
            if 0.0 < reach < t1 - t:
                ends.add(t + reach)
    assert list(cs) == sorted(ends)
    for q in range(cs.size - 1):
        a, b = cs[q], cs[q + 1]
        for j in range(rate.size):
            mid = 0.5 * (a + b)
            assert u_a[q, j] == pytest.approx(_rate(j, a, t, rate, u, a_max), abs=tol)
            # (the piece is affine: its slope is the rate's, and it reaches the rate at b)
            assert u_a[q, j] + slope[q, j] * (mid - a) == pytest.approx(
                _rate(j, mid, t, rate, u, a_max), abs=tol)
            assert u_a[q, j] + slope[q, j] * (b - a) == pytest.approx(
                _rate(j, b, t, rate, u, a_max), abs=2 * tol)
    for j in range(rate.size):
        assert end[j] == pytest.approx(_rate(j, t1, t, rate, u, a_max), abs=tol)
    return cs


def test_the_ramp_against_the_rate_written_down():
    rng = np.random.default_rng(3)
    for _ in range(300):
        n = int(rng.integers(1, 4))
        t = float(rng.uniform(0.0, 10.0))
        t1 = t + float(rng.uniform(1e-4, 1e-2))
        rate, u = rng.normal(0.0, 1e-3, n), rng.normal(0.0, 1e-3, n)
        a_max = rng.choice([0.0, math.inf, 0.05, 0.3, 3.0], n)
        _check(t, t1, rate, u, a_max)


def test_ramps_ending_together_or_at_the_end_make_no_empty_piece():
    t, t1 = 1.0, 1.5
    a = np.array([2.0, 2.0, 2.0])
    # two ramps end at t + 0.125 (one piece boundary), one exactly at t1 (none)
    cs = _check(t, t1, np.zeros(3), np.array([0.25, -0.25, 1.0]), a)
    assert list(cs) == [1.0, 1.125, 1.5]
    # a command already reached, and one beyond the sample: no boundary inside
    cs = _check(t, t1, np.array([0.5, 0.0, 0.0]), np.array([0.5, 5.0, -5.0]), a)
    assert list(cs) == [1.0, 1.5]


def test_the_buffers_are_reused_without_leftovers():
    # The loops keep one set of buffers for a whole run: a hold of three pieces and then one of
    # two must each read as if computed alone.
    buf = ramp_buffers(2)
    a = np.array([1.0, 1.0])
    for rate, u in [(np.zeros(2), np.array([0.1, -0.3])), (np.array([0.1, -0.3]), np.array([0.2, -0.2])),
                    (np.array([0.2, -0.2]), np.array([0.2, -0.2]))]:
        nc = ramp_into(0.0, 1.0, rate, u, a, buf)
        cs, u_a, slope, end = reel_ramp(0.0, 1.0, rate, u, a)
        assert nc == cs.size
        assert np.array_equal(buf.cuts[:nc], cs) and np.array_equal(buf.end, end)
        assert np.array_equal(buf.u_a[:nc - 1], u_a) and np.array_equal(buf.slope[:nc - 1], slope)
