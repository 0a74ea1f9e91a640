"""Faulty tension sensors: the readings they give, and how the filter finds them and leaves them out.

**The readings** (:func:`tension_readings`). A sensor fault of the estimator file
(:class:`~tethercontrol.problem.faults.SensorFault`) acts on its sensor from its start to its
end: ``sensor-bias`` adds its value to the reading, ``sensor-noise`` scales the noise draw,
``sensor-stuck`` repeats the last reading before the fault, ``sensor-dropout`` gives none (NaN,
which every update takes for a reading that is not there). The faults are a table, one row
``(kind code, sensor index from 0, theta start, theta end, value)`` each; a sample
``theta_k`` is in a fault where ``start <= theta_k < end``. The noise is drawn as without
faults, so the sensors that do not fail read what they would have.

**The watch** (:func:`screen`). Each tension reading's normalized innovation
``r = (z - E[z]) / sqrt(Var[z])`` under the prior's predictive (the censored one on reels,
:func:`~tethercontrol.estimation.core.censored_moments`; on tension servos the delivered tension
with the reading noise) is white with unit variance while the filter is consistent and the
sensor sound. Per sensor, over blocks of ``window`` readings, two tests of that:

* too large: the block's mean of ``r^2`` above ``chi2_ppf(1 - p, w) / w`` (a bias, more noise,
  a reading stuck away from the truth);
* too steady: the block's sample variance of ``r`` below ``chi2_ppf(p, w - 1) / (w - 1)`` (a
  stuck reading has no noise at all; its innovation follows only the prediction).

A sensor whose block fails is **flagged** (left out of the updates) only if another sensor,
with a reading now and not flagged, passed its last block: the failure is then the sensor's
own, not the filter's (a filter off its truth fails every sensor's test at once, and must not
lose its readings for it). A flagged sensor whose block passes is taken back (before the
flags of that sample are decided). With one tension sensor nothing is isolated. ``p`` is the
design's ``false_alarm_probability`` per block and test. A reading that is not there (a
dropout) is flagged while it is missing. Where the sensors' quantization step exceeds their
noise, a sound sensor's reading repeats by itself while the tension changes by less than a
step: the too-steady test is then off (``lower`` 0), and a stuck sensor is found by the other
test only, once the truth has moved away from its reading.

The filter's update then reads ``zf`` (NaN where flagged or missing, and for a cut tether's load
cell and encoder, which read nothing of the state) and the law ``zl`` (the prior's predicted
tension where a sensor is flagged or missing, so that a law that reads a tension never reads a
faulty one once it is flagged, nor a NaN).
"""

from __future__ import annotations

import math

import numpy as np

from ..compiled import kernel
from ..model.records import CUT_MODE
from .chisquare import chi2_ppf
from .core import censored_moments, stretch
from .encoders import servo_model

__all__ = ["Isolation", "censored_predictive", "fault_table", "screen", "servo_predictive",
           "tension_readings"]

#: columns of a sensor's row of the watch: the block's sum of ``r`` and of ``r^2``, its count,
#: whether the sensor is flagged (1) and its last block's verdict (1 pass, 0 fail, -1 none yet)
W_SUM, W_SQ, W_COUNT, W_FLAG, W_VERDICT = 0, 1, 2, 3, 4
N_WATCH = 5
#: fault codes of the table (:data:`tethercontrol.problem.faults.SENSOR_FAULT_CODES`)
STUCK, BIAS, DROPOUT, NOISE = 0, 1, 2, 3


def fault_table(faults, scaling, rate_rad_s, theta_end) -> np.ndarray:
    """The compiled loop's table of ``faults`` (:class:`~tethercontrol.problem.faults.SensorFault`,
    checked), nondimensional: rows ``(code, sensor index, theta start, theta end, value)``."""
    from ..problem.faults import SENSOR_FAULT_CODES

    rows = []
    for f in faults:
        start, end = f.span(rate_rad_s, theta_end)
        value = 0.0
        if f.kind == "sensor-bias":
            value = scaling.force(f.value)
        elif f.kind == "sensor-noise":
            value = float(f.value)
        rows.append((SENSOR_FAULT_CODES[f.kind], f.sensor - 1, start, end, value))
    return np.array(rows, float).reshape(len(rows), 5)


@kernel
def tension_readings(theta, lam, noise, bias, sigma, quant, faults, held, z):
    """The tension readings at ``theta`` into ``z[:n]``: the true tensions ``lam`` plus the
    bias and ``sigma`` times the noise draws, quantized by ``quant`` (0: none), through the
    fault table ``faults`` (the module's docstring); ``held`` keeps each sensor's last reading,
    for a stuck one."""
    for j in range(lam.size):
        extra, factor, stuck, dropped = 0.0, 1.0, False, False
        for q in range(faults.shape[0]):
            if int(faults[q, 1]) != j or not faults[q, 2] <= theta < faults[q, 3]:
                continue
            code = int(faults[q, 0])
            if code == STUCK:
                stuck = True
            elif code == BIAS:
                extra += faults[q, 4]
            elif code == DROPOUT:
                dropped = True
            else:
                factor *= faults[q, 4]
        v = lam[j] + bias + sigma * noise[j]
        if extra != 0.0 or factor != 1.0:  # (as written, so that a sound sensor is unchanged)
            v = lam[j] + bias + extra + sigma * factor * noise[j]
        if quant > 0.0:
            v = quant * np.rint(v / quant)
        if stuck:
            v = held[j]
        elif not dropped:
            held[j] = v
        z[j] = math.nan if dropped else v


@kernel
def _row_variance(H, j, Pm):
    """``h P h^T`` of row ``j`` of ``H`` on the six states of ``Pm``."""
    var = 0.0
    for i in range(6):
        for k in range(6):
            var += H[j, i] * Pm[i, k] * H[j, k]
    return var


@kernel
def censored_predictive(x, Pm, theta, l0, model, act, spherical, r):
    """Each tension reading's censored predictive mean and variance at the prior ``x, Pm``
    (six states; the readings' variances ``r``), as the censored update has them."""
    n = model.size
    s, Hs = stretch(x, spherical, theta, l0, model, act)
    ez, vz = np.empty(n), np.empty(n)
    for j in range(n):
        var = max(_row_variance(Hs, j, Pm), 1e-300)
        _, _, ez[j], vz[j] = censored_moments(s[j], var, 0.0, r[j])
    return ez, vz


@kernel
def servo_predictive(x, Pm, theta, l0, model, act, r):
    """Each tension reading's predictive mean and variance on tension servos: the delivered
    tension, and its variance ``H P H^T + r`` (a servo's tension row of ``H`` is zero)."""
    n = model.size
    hx, Hm = servo_model(x, theta, l0, model, act)
    ez, vz = np.empty(n), np.empty(n)
    for j in range(n):
        ez[j] = hx[j]
        vz[j] = _row_variance(Hm, j, Pm) + r[j]
    return ez, vz


@kernel
def _verdict(row, window, upper, lower):
    """A sensor's block, complete: 1.0 if it passes both tests, 0.0 if not; the sums reset."""
    w = row[W_COUNT]
    mean_sq = row[W_SQ] / w
    var = (row[W_SQ] - row[W_SUM] * row[W_SUM] / w) / (w - 1.0)
    row[W_SUM] = row[W_SQ] = row[W_COUNT] = 0.0
    return 1.0 if (mean_sq <= upper and var >= lower) else 0.0


@kernel
def screen(z, ez, vz, act, watch, iso, zf, zl):
    """The watch of the tension readings ``z[:n]`` against their predictive ``ez, vz`` (the
    module's docstring), in place in ``watch`` (n x :data:`N_WATCH`); ``iso = (window, upper,
    lower)`` (window 0: no watch). Writes the filter's readings ``zf`` and the law's ``zl``
    (``z`` beyond the tensions is copied to both; a cut tether's readings are NaN in ``zf``) and
    returns how many sensors are left out (flagged or missing)."""
    n = ez.size
    zf[:] = z
    zl[:] = z
    window = int(iso[0])
    done = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        if act[j, 3] == CUT_MODE or math.isnan(z[j]) or window == 0:
            continue
        u = (z[j] - ez[j]) / math.sqrt(vz[j])
        row = watch[j]
        row[W_SUM] += u
        row[W_SQ] += u * u
        row[W_COUNT] += 1.0
        if row[W_COUNT] >= window:
            row[W_VERDICT] = _verdict(row, window, iso[1], iso[2])
            done[j] = True
    for j in range(n):  # a sensor whose block passed is taken back (first: it may be a partner)
        if done[j] and watch[j, W_VERDICT] == 1.0:
            watch[j, W_FLAG] = 0.0
    for j in range(n):
        if not done[j] or watch[j, W_VERDICT] == 1.0:
            continue
        for k in range(n):  # isolated: another sensor reading now, not flagged, passed its last
            if (k != j and watch[k, W_FLAG] == 0.0 and watch[k, W_VERDICT] == 1.0
                    and act[k, 3] != CUT_MODE and not math.isnan(z[k])):
                watch[j, W_FLAG] = 1.0
                break
    out = 0
    for j in range(n):
        if watch[j, W_FLAG] == 1.0 or math.isnan(z[j]):
            zf[j] = math.nan
            zl[j] = ez[j]
            out += 1
        if act[j, 3] == CUT_MODE:  # (its load cell, and its encoder, read nothing any more)
            for a in range(j, z.size, n):
                zf[a] = math.nan
    return out


class Isolation:
    """The watch of one filter: its settings ``iso`` (window, upper, lower) from the design's
    ``[isolation]`` table, and its state ``watch`` (one row per tension sensor). ``coarse``:
    the sensors' quantization step exceeds their noise (the too-steady test is off)."""

    def __init__(self, table: dict | None, n: int, coarse: bool = False):
        if table is None or not table["enabled"]:
            self.iso = np.zeros(3)
        else:
            w, p = int(table["window_samples"]), float(table["false_alarm_probability"])
            lower = 0.0 if coarse else chi2_ppf(p, w - 1) / (w - 1)
            self.iso = np.array([w, chi2_ppf(1.0 - p, w) / w, lower])
        self.watch = np.zeros((n, N_WATCH))
        self.watch[:, W_VERDICT] = -1.0

    def flags(self, z) -> np.ndarray:
        """Which sensors are left out now (flagged, or without a reading), as 0.0 or 1.0."""
        n = self.watch.shape[0]
        return np.where((self.watch[:, W_FLAG] == 1.0) | np.isnan(z[:n]), 1.0, 0.0)
