"""The unscented filter: filterpy's ``UnscentedKalmanFilter`` on the estimator's tension model.

:class:`UnscentedEstimator` keeps everything of :class:`~tethercontrol.estimation.ekf.Estimator`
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

from ..errors import ConfigurationError, EstimateDiverged
from ..integrate.sampleflow import VAR_NONE
from .core import censored_moments
from .ekf import Estimator
from .updates import keep_considered

__all__ = ["UnscentedCensoredUpdate", "UnscentedEstimator", "UnscentedUpdate"]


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
        self.rule = UnscentedCensoredUpdate() if self.censored else UnscentedUpdate()

    def broken(self, theta=None):
        """The error for a covariance that is no longer positive definite."""
        where = "" if theta is None else f" at theta={theta:.6g} rad"
        return EstimateDiverged(theta, detail=
            f"estimator {self.design.name!r}: its covariance is no longer positive "
            f"definite{where} (the filter has diverged, or its sigma points' negative centre "
            "weights broke P: raise sigma_points.alpha towards 1)")

    def _not_finite(self, err) -> bool:
        """Whether ``err`` is scipy's Cholesky refusing a covariance that is no longer finite (a
        ``ValueError``, where a covariance that is not positive definite is a ``LinAlgError``):
        the filter has diverged. Any other ``ValueError`` is not taken for that."""
        return isinstance(err, ValueError) and not (np.all(np.isfinite(self.kf.P))
                                                    and np.all(np.isfinite(self.kf.x)))

    def points(self, l0):
        """The sigma points as Cartesian states with the reel lengths (no variational part)."""
        try:
            sig = self.kf.points_fn.sigma_points(self.kf.x, self.kf.P)
        except np.linalg.LinAlgError:
            raise self.broken() from None
        except ValueError as err:
            if self._not_finite(err):
                raise self.broken() from None
            raise
        return [np.concatenate([self.cartesian(s), l0]) for s in sig], VAR_NONE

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
            raise self.broken() from None
        except ValueError as err:
            if self._not_finite(err):
                raise self.broken() from None
            raise
        self.kf.P = 0.5 * (self.kf.P + self.kf.P.T)
        self._fresh = False

    def _fx(self, x, dt):
        return next(self._propagated)

    def update(self, z, theta, l0, act):
        """The readings ``z`` through the update rule (:class:`UnscentedUpdate`, or with
        ``gating.update = "censored"`` :class:`UnscentedCensoredUpdate`); returns the NIS and
        True (no reading is gated). Until the next predict, a further update draws its sigma
        points afresh."""
        try:
            out = self.rule(self, z, theta, l0, act)
        except np.linalg.LinAlgError:
            raise self.broken() from None
        except ValueError as err:
            if self._not_finite(err):
                raise self.broken() from None
            raise
        self._fresh = True
        return out


class UnscentedUpdate:
    """filterpy's ``update``: the readings through ``hx`` at every sigma point (those that are
    there: a reading left out, NaN, is not in ``z``, ``hx`` or ``R``)."""

    def __call__(self, est, z, theta, l0, act):
        ukf = est.kf
        x0, P0 = ukf.x.copy(), ukf.P.copy()
        if est._fresh:
            ukf.sigmas_f = ukf.points_fn.sigma_points(ukf.x, ukf.P)
        there = ~np.isnan(z)
        if not there.any():
            ukf.x_post, ukf.P_post = ukf.x.copy(), ukf.P.copy()
            est.divergence.add(0.0, theta)
            return 0.0, False
        if there.all():
            ukf.update(z, theta=theta, l0=l0, act=act)
        else:
            ukf.update(z[there], R=ukf.R[np.ix_(there, there)],
                       hx=lambda x, **kw: est.hx(x, **kw)[there], theta=theta, l0=l0, act=act)
        ukf.P = 0.5 * (ukf.P + ukf.P.T)
        keep_considered(ukf, est.estimated_states, x0, P0)
        nis = float(ukf.y @ np.linalg.solve(ukf.S, ukf.y))
        est.divergence.add(nis, theta)
        return nis, True


class UnscentedCensoredUpdate:
    """The Tobit update on the sigma points: each tension reading in turn, on points drawn
    afresh from the current ``x, P``.

    Each point's unclipped tension ``s_j`` (negative when slack) gives its unscented mean
    ``mu``, variance ``var`` and cross-covariance ``P_xs`` with the state. The reading
    ``z_j = max(0, s_j) + v`` then moves ``s_j`` to its exact censored posterior
    (:func:`~tethercontrol.estimation.core.censored_moments`, as in the EKF's censored update)
    and the state follows along its regression on ``s_j``: ``x += K (E[s|z] - mu)``,
    ``P -= K K^T (var - Var[s|z])``, ``K = P_xs / var``. A reading at zero from a tether that
    the points all hold slack thus says nothing (the posterior is the prior), where filterpy's
    update, regressing the clipped tension, would take a noise reading below zero for
    information and shrink ``P``. The NIS is the sum of the readings' squared standardized
    innovations under the censored predictive."""

    def __call__(self, est, z, theta, l0, act):
        ukf = est.kf
        r = np.diag(ukf.R)[: est.n]
        nis = 0.0
        for j in range(est.n):
            if np.isnan(z[j]):  # (a reading left out)
                continue
            sig = ukf.points_fn.sigma_points(ukf.x, ukf.P)
            s = np.array([est.unclipped(p, theta, l0, act)[0][j] for p in sig])
            mu = float(ukf.Wm @ s)
            ds = s - mu
            var = float(ukf.Wc @ (ds * ds))
            if var <= 0.0:
                continue
            mean, post_var, ez, vz = censored_moments(mu, var, z[j], r[j])
            nis += (z[j] - ez) ** 2 / vz
            K = (ukf.Wc * ds) @ (sig - ukf.x) / var
            x0, P0 = ukf.x.copy(), ukf.P.copy()
            ukf.x = ukf.x + K * (mean - mu)
            ukf.P = ukf.P - np.outer(K, K) * (var - post_var)
            ukf.P = 0.5 * (ukf.P + ukf.P.T)
            keep_considered(ukf, est.estimated_states, x0, P0)  # (reading by reading)
        ukf.x_post, ukf.P_post = ukf.x.copy(), ukf.P.copy()
        est.divergence.add(float(nis), theta)
        return float(nis), bool(np.any(~np.isnan(z[:est.n])))
