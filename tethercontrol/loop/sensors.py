"""Sensors, the loop part that reads the plant: tether tensions and reel-length encoders.

Per tether, sampled every ``1 / rate_hz`` s: the tension with Gaussian noise ``tension_sigma_n``,
an optional constant bias ``tension_bias_n`` and an optional quantization step ``quantization_n``;
a slack tether reads zero plus noise. The estimator file's sensor faults act on the readings
(:func:`tethercontrol.estimation.isolation.tension_readings`). Optional reel-length encoders
(``encoder_sigma_m``): they tell the estimator the length of a tether held by a tension servo
(its reel pays out whatever the geometry needs). The noise is drawn from a seeded generator, so
a run repeats bit for bit.
"""

from __future__ import annotations

import numpy as np

from ..estimation.isolation import tension_readings

__all__ = ["TensionSensors"]


class TensionSensors:
    """Tension sensors (and optional reel encoders) with seeded noise, bias and quantization."""

    def __init__(self, design, scaling, n_tethers: int, rng: np.random.Generator):
        s = design.sensors
        self.sigma = scaling.force(s["tension_sigma_n"])
        self.bias = scaling.force(s["tension_bias_n"])
        self.quant = scaling.force(s["quantization_n"])
        self.encoders = s["encoders"]
        self.enc_sigma = scaling.length(s["encoder_sigma_m"])
        self.n = n_tethers
        self.rng = rng
        #: the faults' table (:func:`tethercontrol.estimation.isolation.fault_table`): none
        self.faults = np.zeros((0, 5))
        #: each sensor's last reading (a stuck sensor repeats it; none yet: NaN)
        self.held = np.full(n_tethers, np.nan)

    def measure(self, lam_true, reel_true=None, theta=0.0):
        """Nondimensional readings at ``theta``: tensions (slack reads zero plus noise; NaN:
        none, a sensor's dropout), then encoders."""
        noise = self.rng.standard_normal(self.n)
        z = np.empty(self.n)
        tension_readings(float(theta), np.asarray(lam_true, float), noise, float(self.bias),
                         float(self.sigma), float(self.quant), self.faults, self.held, z)
        if self.encoders and reel_true is not None:
            z = np.concatenate([z, reel_true + self.enc_sigma * self.rng.standard_normal(self.n)])
        return z

    def assumed_variance(self, design, scaling):
        """The filter's tension variance: its assumed noise plus the quantization's q^2 / 12."""
        s = scaling.force(design.noise["measurement_sigma_n"])
        return s**2 + (self.quant**2 / 12.0 if self.quant > 0 else 0.0)
