"""The EKF: filterpy's :class:`~filterpy.kalman.ExtendedKalmanFilter` on the tension readings.

:class:`Estimator` binds a design (:mod:`tethercontrol.design.files`) to a problem and its
sensors (:mod:`tethercontrol.loop.sensors`) and is made of parts, each in its module:

* the filter state, filterpy's object ``kf`` (what users see), on the nondimensional state
  ``[alpha, gamma, l, alpha', gamma', l']`` (``state = "spherical"``, the default) or the
  Cartesian ``[x, y, z, x', y', z']`` (:mod:`tethercontrol.estimation.coordinates`),
  optionally with one constant bias per tension sensor (``"...+bias"``);
* its start (:mod:`tethercontrol.estimation.prior`: the prior, which states it estimates);
* the readings' model (:mod:`tethercontrol.estimation.readings`);
* the update rule (:mod:`tethercontrol.estimation.updates`: censored, linearized, iterated);
* the gate, the divergence watch and the fading (:mod:`tethercontrol.estimation.watch`).

Prediction is filterpy's ``predict`` with ``predict_x`` overridden, as filterpy documents for a
nonlinear model: the mean is the nonlinear model integrated over the sample with the compiled
core (with the same known actuator inputs as the plant), and ``F`` the flow's transition matrix
``Phi = S(t + T) Phi_c T(t)``, where ``Phi_c`` is the Cartesian flow's
(:mod:`tethercontrol.integrate.sampleflow`, through the plant's pieces of the sample): over a
sample in which no tether changes branch, fourth-order Magnus steps from the Jacobian on the
mean's path, and over a sample that holds a slack/taut transition the variational equations
integrated with the mean through it (exact across the kinks, where a Jacobian frozen at one
point is not); ``T``, ``S`` are the exact Jacobians between the spherical and Cartesian
coordinates.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import ExtendedKalmanFilter

from ..errors import ConfigurationError, EstimateDiverged
from ..integrate.sampleflow import VAR_MAGNUS
from ..model.transforms import spherical_jacobian, spherical_state
from . import core
from .coordinates import FilterCoordinates
from .isolation import Isolation, censored_predictive, screen, servo_predictive
from .prior import estimated_mask, initial_covariance, initial_estimate, roll_estimated
from .readings import ReadingModel
from .updates import CensoredUpdate, IteratedUpdate, LinearizedUpdate
from .watch import DivergenceWatch, Fading, Gate

__all__ = ["Estimator", "TetherEKF"]


class TetherEKF(ExtendedKalmanFilter):
    """filterpy's EKF with a nonlinear prediction supplied by the closed loop."""

    def predict_x(self, u=0):
        """The mean's prediction, as filterpy documents it for a nonlinear model: ``u`` is the
        mean already propagated through the nonlinear model (:meth:`Estimator.predict`), and
        ``self.F`` the flow's transition matrix that ``predict`` then applies to ``P``."""
        self.x = np.asarray(u, float).copy()

    def predict(self, u=0):
        super().predict(u)
        self.P = 0.5 * (self.P + self.P.T)
        self.P_prior = self.P.copy()


def _update_rule(design, censored):
    """The design's update rule (the censored one only where it applies)."""
    if censored:
        return CensoredUpdate()
    if design.gating["update"] == "iterated":
        return IteratedUpdate(design.gating["iterations"])
    return LinearizedUpdate()


class Estimator:
    """The EKF bound to a problem (nondimensional) and its sensors.

    Parameters
    ----------
    design : EstimatorDesign
        The estimator design (:func:`tethercontrol.load_estimator`).
    prob : Problem
        The problem it estimates (:func:`tethercontrol.problem.build.build_problem`).
    tension_mode : bool
        The tethers hang on tension servos (the encoders then carry the geometry).
    sensors : TensionSensors
        The sensors whose readings it will get.
    x0_true6 : ndarray, shape (6,)
        The true initial Cartesian state (the estimate starts off it by the design's error).
    estimate0 : array_like or None
        The initial estimate ``(alpha, gamma, l, rates)`` instead.
    """

    def __init__(self, design, prob, tension_mode: bool, sensors, x0_true6, estimate0=None):
        self.design, self.prob, self.sensors = design, prob, sensors
        self.model = prob.estimator_model  # the filter's model: the massless tethers
        self.sc = prob.scaling
        self.n = prob.n_tethers
        self.tension_mode = tension_mode
        self._check(design, prob, tension_mode)
        self.coords = FilterCoordinates(design.state.startswith("spherical"))
        self.bias_states = design.state.endswith("+bias")
        self.use_enc = design.sensors["encoders"] and tension_mode
        self.readings = ReadingModel(self.coords, self.model, prob.P, prob.delta,
                                     self.n if self.bias_states else 0, self.use_enc, tension_mode)
        self.nx, self.nz = self.readings.nx, self.readings.nz
        ekf = TetherEKF(dim_x=self.nx, dim_z=self.nz)
        ekf.R = np.diag([sensors.assumed_variance(design, self.sc)] * self.n
                        + ([sensors.enc_sigma**2] * self.n if self.use_enc else []))
        self.kf = ekf
        self.roll_estimated = roll_estimated(design, prob)
        q = initial_estimate(design, x0_true6, self.roll_estimated, estimate0)
        x = np.zeros(self.nx)
        x[:6] = q if self.spherical else self.to_cartesian(q)
        ekf.x = x
        ekf.P = initial_covariance(design, prob, q, self.spherical, self.nx - 6)
        self.gate = Gate(design.gating["gate_probability"])
        self.divergence = DivergenceWatch(design.gating["divergence_window"], self.nz)
        # the censored update models elastic tethers' readings; servo-held tethers and bias
        # states use the linearized (or iterated) update; the fading acts in either
        self.censored = (design.gating["update"] == "censored" and not tension_mode
                         and not self.bias_states)
        # (on the tensions, or the encoders; never past the initial prior's variances)
        self.fading_part = Fading(design.fading, self.n, np.diag(ekf.P))
        # the tension sensors' watch (readings quantized coarser than their noise repeat)
        self.isolation = Isolation(design.isolation, self.n, sensors.quant > sensors.sigma)
        self.rule = _update_rule(design, self.censored)
        #: which of the six position and velocity states the filter estimates (False: consider)
        self.estimated_states = estimated_mask(self.spherical, self.roll_estimated)
        #: whether the last readings screened missed one of a tether not cut (the fading waits)
        self.sensor_missing = False

    @staticmethod
    def _check(design, prob, tension_mode):
        if np.any(prob.eta > 0):
            raise ConfigurationError(
                f"estimator {design.name!r} needs undamped tethers (tether.damping_s = 0): with "
                "damping a slack tether's tension switches on with a jump when it turns taut, and "
                "neither the transition matrix nor the censored tension model accounts for it yet")
        if tension_mode and not design.sensors["encoders"]:
            raise ConfigurationError(
                f"estimator {design.name!r}: with tension servos a tension reading is the commanded "
                "tension and tells nothing about the state; set sensors.encoders = true (the reel "
                "lengths then carry the geometry)")

    # ---------------------------------------------------------------- the parts' numbers

    @property
    def spherical(self) -> bool:
        """The filter's state is ``(alpha, gamma, l, rates)`` (else Cartesian)."""
        return self.coords.spherical

    @property
    def gated(self) -> int:
        """Readings the gate has rejected so far."""
        return self.gate.rejected

    @gated.setter
    def gated(self, value):
        self.gate.rejected = int(value)

    @property
    def gate1(self) -> float:
        """The gate on a reading's normalized innovation squared."""
        return self.gate.limit

    def broken(self, theta=None):
        """The error for a covariance that is no longer positive definite after an update (the
        filter has diverged: its NEES and standard deviations would mean nothing)."""
        where = "" if theta is None else f" at theta={theta:.6g} rad"
        return EstimateDiverged(theta, detail=
            f"estimator {self.design.name!r}: its covariance is no longer positive "
            f"definite{where} (the filter has diverged)")

    def check_covariance(self, theta):
        """Raise :meth:`broken` if the covariance is not positive definite (the compiled loops'
        check, :data:`tethercontrol.loop.ekf_kernel.STATUS_NOT_POSITIVE`)."""
        try:
            np.linalg.cholesky(self.kf.P)
        except np.linalg.LinAlgError:
            raise self.broken(theta) from None

    @property
    def diverged_theta(self):
        """Where the divergence watch called the filter diverged (None: it has not)."""
        return self.divergence.diverged_theta

    @property
    def fading(self) -> np.ndarray:
        """The fading table ``(rho, threshold, max_factor)`` (``max_factor`` 1: off), then the
        ceiling on each state's variance."""
        return self.fading_part.table

    @property
    def fade_memory(self) -> np.ndarray:
        """The fading's averaged innovations, then the number of samples they have seen."""
        return self.fading_part.memory

    @property
    def inflation(self) -> float:
        """The last update's inflation of the prior (1: none)."""
        return self.fading_part.inflation

    @inflation.setter
    def inflation(self, value):
        self.fading_part.inflation = float(value)

    def filter_settings(self) -> core.FilterSettings:
        """What the compiled update and prediction read besides the filter's state
        (:data:`tethercontrol.estimation.core.FilterSettings`)."""
        return core.FilterSettings(np.diag(self.kf.R).copy(), float(self.gate1),
                                   bool(self.spherical), self.fading, self.estimated_states,
                                   float(self.sc.accel_psd(self.design.noise["process_accel_psd"])),
                                   self.isolation.iso)

    # ---------------------------------------------------------------- coordinates, readings

    to_cartesian = staticmethod(FilterCoordinates.to_cartesian)
    to_spherical = staticmethod(FilterCoordinates.to_spherical)

    def cartesian(self, x):
        """The Cartesian position and velocity of a filter state."""
        return self.coords.cartesian(x)

    def state_of(self, y6):
        """A filter state's first six entries from a Cartesian state."""
        return self.coords.state_of(y6)

    def hx(self, x, theta, l0, act):
        """The readings the filter state ``x`` gives (:mod:`tethercontrol.estimation.readings`)."""
        return self.readings.hx(x, theta, l0, act)

    def H(self, x, theta, l0, act):
        """The readings' Jacobian at ``x``."""
        return self.readings.H(x, theta, l0, act)

    def unclipped(self, x, theta, l0, act):
        """Each tether's tension before the unilateral clip at ``x``, and its slope."""
        return self.readings.unclipped(x, theta, l0, act)

    # ---------------------------------------------------------------- filter steps

    def screen(self, z, theta, l0, act):
        """The sensor watch on the readings ``z`` at ``theta`` against the prior
        (:mod:`tethercontrol.estimation.isolation`): returns the readings for the update (NaN
        where a sensor is left out) and for the law (the predicted tension there). The
        predictive is the compiled loop's (censored on reels, the delivered tension on servos)
        for the spherical state without bias states, else the linearized ``h(x), H P H^T + R``."""
        x, P, n = np.asarray(self.kf.x, float), np.asarray(self.kf.P, float), self.n
        r = np.diag(self.kf.R).copy()
        l0 = np.asarray(l0, float)
        if self.spherical and self.nx == 6 and self.tension_mode:
            ez, vz = servo_predictive(x, P, float(theta), l0, self.model, act, r)
        elif self.nx == 6 and not self.tension_mode:
            ez, vz = censored_predictive(x, P, float(theta), l0, self.model, act,
                                         bool(self.spherical), r)
        else:
            Hm = self.H(x, theta, l0, act)
            ez = self.hx(x, theta, l0, act)[:n]
            vz = np.diag(Hm @ P @ Hm.T)[:n] + r[:n]
        z = np.asarray(z, float)
        self.sensor_missing = bool(core.sensor_missing(z, act))  # (the fading waits: core)
        zf, zl = np.empty_like(z), np.empty_like(z)
        screen(z, np.ascontiguousarray(ez), np.ascontiguousarray(vz), act, self.isolation.watch,
               self.isolation.iso, zf, zl)
        return zf, zl

    def update(self, z, theta, l0, act):
        """The readings ``z`` at ``theta`` through the update rule
        (:mod:`tethercontrol.estimation.updates`). Returns the NIS of the readings against the
        prior the update uses and whether any reading was used."""
        return self.rule(self, z, theta, l0, act)

    def watch_many(self, nis, theta):
        """The divergence watch over a run of samples at once (the compiled loop's trace)."""
        self.divergence.add_many(nis, theta)

    def process_noise(self, T, y6):
        """Discrete process noise over ``T`` (theta): white Cartesian acceleration (mapped into
        the filter's coordinates), plus the bias walks."""
        sc = self.sc
        q = sc.accel_psd(self.design.noise["process_accel_psd"])
        Qc = np.zeros((6, 6))
        axis = Q_continuous_white_noise(dim=2, dt=T, spectral_density=q)  # (position, velocity)
        for k in range(3):
            Qc[np.ix_([k, 3 + k], [k, 3 + k])] = axis
        S = self.coords.S(y6)
        Q = np.zeros((self.nx, self.nx))
        Q[:6, :6] = S @ Qc @ S.T
        if self.bias_states:
            qb = sc.force_walk_psd(self.design.noise["bias_walk_psd"])
            Q[6:, 6:] = np.eye(self.n) * qb * T
        return Q

    def points(self, l0):
        """What the loop propagates over a sample, and with what transition matrix
        (:func:`tethercontrol.integrate.sampleflow.flow_pieces`'s ``var``): the mean with its own,
        ``[x, l0, I]``, by Magnus steps over a sample without a slack/taut transition and the
        variational equations through one."""
        return ([np.concatenate([self.cartesian(self.kf.x), l0, np.eye(6).ravel()])],
                VAR_MAGNUS)

    def predict_from(self, start, end, T):
        """The prior from :meth:`points` propagated by ``T`` (theta): ``start``, ``end`` lists."""
        m = 6 + self.n
        self.predict(start[0][:6], end[0][:6], end[0][m:m + 36].reshape(6, 6), T)

    def predict(self, y_start6, y_end6, Phi_c, T):
        """Prior at the next sample from the propagated Cartesian mean ``y_end6`` and the flow's
        Cartesian transition matrix ``Phi_c`` from ``y_start6`` (the variational equations,
        integrated with the mean through every slack/taut transition)."""
        Phi = np.eye(self.nx)
        Phi[:6, :6] = self.coords.S(y_end6) @ Phi_c @ self.coords.T(self.state_of(y_start6))
        x_pred = self.kf.x.copy()
        x_pred[:6] = self.state_of(y_end6)
        self.coords.wrap_pitch(x_pred, self.kf.x)
        self.kf.F = Phi
        self.kf.Q = self.process_noise(T, y_end6)
        self.kf.predict(u=x_pred)

    def error(self, y_true6):
        """Filter state minus the truth (alpha wrapped), in the filter's coordinates."""
        e = self.kf.x[:6] - self.state_of(y_true6)
        if self.spherical:
            e[0] = np.angle(np.exp(1j * e[0]))
        return e

    def nees(self, y_true6, theta=None):
        """NEES of the six position and velocity states against the truth (a covariance that
        passes :meth:`check_covariance` but is singular to working precision is
        :meth:`broken`)."""
        return self._normalized_square(self.error(y_true6), self.kf.P[:6, :6], theta)

    def pitch_nees(self, y_true6, theta=None):
        """NEES of (alpha, alpha') alone (2 degrees of freedom; a block singular to working
        precision is :meth:`broken`, as in :meth:`nees`)."""
        if self.spherical:
            e = self.error(y_true6)[[0, 3]]
            C = self.kf.P[np.ix_([0, 3], [0, 3])]
        else:
            S = spherical_jacobian(np.ascontiguousarray(self.kf.x[:6]))
            C = (S @ self.kf.P[:6, :6] @ S.T)[np.ix_([0, 3], [0, 3])]
            q_t = self.to_spherical(y_true6)
            q_h = self.to_spherical(self.kf.x[:6])
            e = np.array([np.angle(np.exp(1j * (q_h[0] - q_t[0]))), q_h[3] - q_t[3]])
        return self._normalized_square(e, C, theta)

    def _normalized_square(self, e, C, theta):
        """``e^T C^-1 e``; a ``C`` singular to working precision is :meth:`broken`."""
        try:
            return float(e @ np.linalg.solve(C, e))
        except np.linalg.LinAlgError:
            raise self.broken(theta) from None

    def _angle(self, i):
        """Estimated angle ``i`` (0: alpha, 1: gamma), its rate and their 1-sigma."""
        x = self.kf.x[:6]
        if self.spherical:
            q, C = x, self.kf.P
        else:
            q = spherical_state(np.ascontiguousarray(x))
            J = spherical_jacobian(np.ascontiguousarray(x))
            C = J @ self.kf.P[:6, :6] @ J.T
        return (float(q[i]), float(q[i + 3]), math.sqrt(max(C[i, i], 0.0)),
                math.sqrt(max(C[i + 3, i + 3], 0.0)))

    def pitch(self):
        """Estimated alpha, alpha' and their 1-sigma."""
        return self._angle(0)

    def roll(self):
        """Estimated gamma, gamma' and their 1-sigma."""
        return self._angle(1)

