"""The unscented filter: filterpy's ``UnscentedKalmanFilter`` on the estimator's tension model.

:class:`UnscentedEstimator` keeps everything of :class:`~tethercontrol.estimators.Estimator`
(state in spherical coordinates, the tension and encoder model ``hx``, ``R``, the prior, the
process noise, the divergence watch) and replaces the filter: Merwe's scaled sigma points
(``[sigma_points] alpha, beta, kappa``) are each propagated through the nonlinear model by the
compiled integrator, with the plant's known inputs and their own slack/taut events, and filterpy's
``predict`` and ``update`` form the moments. Where a reading is at the kink of ``max(0, s)``
the points on either side see it, slack or taut, which a linearization at the mean cannot.

The loop drives it through the estimator's interface: :meth:`points` gives the sigma points to
propagate (the first is the mean), :meth:`predict_from` takes them back and calls filterpy's
``predict`` with an ``fx`` that returns them in order (filterpy draws the same points from the
same ``x`` and ``P``).
"""

from __future__ import annotations

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from .errors import ConfigurationError, SimulationError
from .estimators import Estimator


class UnscentedEstimator(Estimator):
    """The estimator with an unscented filter (``estimator = "ukf"``, spherical state)."""

    def __init__(self, design, prob, tension_mode: bool, sensors, x0_true6, estimate0=None):
        super().__init__(design, prob, tension_mode, sensors, x0_true6, estimate0)
        if not self.spherical or self.bias_states:
            raise ConfigurationError("the ukf estimator runs on state = \"spherical\" only")
        sp = design.sigma_points
        pts = MerweScaledSigmaPoints(self.nx, alpha=sp["alpha"], beta=sp["beta"],
                                     kappa=sp["kappa"])
        ukf = UnscentedKalmanFilter(dim_x=self.nx, dim_z=self.nz, dt=1.0, hx=self.hx,
                                    fx=self._fx, points=pts)
        ukf.x, ukf.P, ukf.R = self.kf.x.copy(), self.kf.P.copy(), self.kf.R.copy()
        self.kf = ukf
        self._propagated = iter(())
        self._fresh = True  # no predict yet: the first update draws its own points

    def _broken(self):
        return SimulationError(
            f"estimator {self.design.name!r}: its covariance is no longer positive definite (the "
            "filter has diverged, or its sigma points' negative centre weights broke P: raise "
            "sigma_points.alpha towards 1)")

    def points(self, l0):
        """The sigma points as Cartesian states with the reel lengths (no variational part)."""
        try:
            sig = self.kf.points_fn.sigma_points(self.kf.x, self.kf.P)
        except np.linalg.LinAlgError:
            raise self._broken() from None
        return [np.concatenate([self.cartesian(s), l0]) for s in sig], False

    def predict_from(self, start, end, T):
        """filterpy's ``predict`` over ``T`` (theta) on the propagated sigma points."""
        x0 = self.kf.x
        out = []
        for y in end:
            q = self.state_of(y[:6])
            q[0] = x0[0] + np.angle(np.exp(1j * (q[0] - x0[0])))  # alpha continuous across +-pi
            out.append(q)
        self._propagated = iter(out)
        self.kf.Q = self.process_noise(T, end[0][:6])
        try:
            self.kf.predict(dt=T)
        except np.linalg.LinAlgError:
            raise self._broken() from None
        self.kf.P = 0.5 * (self.kf.P + self.kf.P.T)
        self._fresh = False

    def _fx(self, x, dt):
        return next(self._propagated)

    def update(self, z, theta, l0, act):
        """filterpy's ``update`` (the readings through ``hx`` at every sigma point); returns the
        NIS of the innovation under filterpy's ``S``, and True (no reading is gated)."""
        ukf = self.kf
        try:
            if self._fresh:
                ukf.sigmas_f = ukf.points_fn.sigma_points(ukf.x, ukf.P)
            ukf.update(z, theta=theta, l0=l0, act=act)
        except np.linalg.LinAlgError:
            raise self._broken() from None
        ukf.P = 0.5 * (ukf.P + ukf.P.T)
        self._fresh = True  # until the next predict, a further update draws afresh
        nis = float(ukf.y @ np.linalg.solve(ukf.S, ukf.y))
        self._watch(nis, theta)
        return nis, True
