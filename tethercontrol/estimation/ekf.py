"""Estimators, the loop part that turns sensor readings into a state estimate: an EKF (filterpy).

The readings come from :mod:`tethercontrol.loop.sensors`; the design file format is in
:mod:`tethercontrol.design.files`.

Estimator: :class:`filterpy.kalman.ExtendedKalmanFilter` on the nondimensional state
``[alpha, gamma, l, alpha', gamma', l']`` (``state = "spherical"``, the default) or the Cartesian
``[x, y, z, x', y', z']`` (``state = "cartesian"``), optionally with one constant bias per tension
sensor (``"...+bias"``). The spherical choice matters: the tethers are stiff along their length, so
a pitch error that is a pure rotation in (alpha, l) is, in Cartesian coordinates, a chord with a
radial part (l alpha^2 / 2) that the tether stiffness turns into a large spurious tension; a
Cartesian EKF started 0.02 rad off at 100 km is led astray by it, the spherical one is not.
Prediction is filterpy's ``predict`` with ``predict_x`` overridden, as filterpy documents for a
nonlinear model: the mean is the nonlinear model integrated over the sample with the compiled core
(with the same known actuator inputs as the plant), and ``F`` the flow's transition matrix
``Phi = S(t + T) Phi_c T(t)``, where ``Phi_c`` is the Cartesian flow's
(:mod:`tethercontrol.integrate.sampleflow`, through the plant's pieces of the sample): over a sample in
which no tether changes branch, fourth-order Magnus steps from the Jacobian on the mean's path
(each step within 0.36 rad of the elastic oscillation, across the pieces' cuts), and over a
sample that holds a slack/taut transition the variational equations integrated with the mean
through it (exact across the kinks, where a Jacobian frozen at one point is not); ``T``, ``S``
are the exact Jacobians between the spherical and Cartesian coordinates
(:func:`cartesian_jacobian`).
Three updates (``gating.update``):

``censored`` (shipped)
    A tension reading is ``z = max(0, s) + v`` with ``s = delta (eps + eta eps')`` the tension
    before the unilateral clip, smooth through zero strain (a Tobit model). Each reading updates
    the state in turn along its regression on ``s``, with the exact posterior moments of ``s``
    (:func:`censored_moments`): a zero reading says "slack, by some amount", a positive reading
    from a tether the estimate holds slack still pulls the estimate back, and for clearly taut
    tethers it is the Kalman update (tested against filterpy's ``update``). Servo-held tethers
    and bias states use the linearized update.
``linearized``
    filterpy's ``update`` with the tension model on its unilateral branch: a tether that is slack
    at the estimate predicts zero tension with zero slope (nothing divides by its strain).
``iterated``
    The iterated EKF: the model is relinearized at the updated estimate up to ``iterations``
    times, and filterpy's update is given the model about the last iterate.

A reading whose normalized innovation squared exceeds the ``gate_probability`` quantile of
chi-square (1 degree of freedom) is rejected for that update and counted. The joint NIS is
averaged over consecutive blocks of ``divergence_window`` samples; three blocks in a row above the
99.9 % chi-square bound of a block mean are reported as divergence.

Roll: with attachment points in the orbital plane the tensions do not see roll at first order,
and at second order only its energy (``gamma'^2 + 4 gamma^2``, blind to the phase). An EKF given
a loose roll prior "explains" tension noise with roll and loses consistency; the shipped design
therefore takes roll as known from its start (1e-4 rad and 1e-4 priors), as Schmidt's consider
states (:func:`estimated_mask`): propagated with their uncertainty, never corrected by a reading.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import ExtendedKalmanFilter
from scipy.stats import chi2

from ..errors import ConfigurationError
from ..integrate.sampleflow import VAR_MAGNUS
from ..model.massless import slack_functions
from ..model.plant import tensions_and_strains
from ..model.tension import actuator_tension, servo_reel_lengths, unclipped_tensions
from ..model.transforms import cartesian_jacobian, cartesian_state, spherical_jacobian, spherical_state
from . import core

__all__ = [
    "TetherEKF",
    "fading_arrays",
    "estimated_mask",
    "roll_estimated",
    "prior_sigmas",
    "Estimator",
]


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


#: 1-sigma of roll and its rate [rad, orbital rates] when roll is taken as known from its start
KNOWN_ROLL_SIGMA = 1e-4


def fading_arrays(design):
    """The ``[fading]`` table as :func:`tethercontrol.estimation.core.censored_update` takes it,
    ``(rho, threshold, max_factor)`` (``max_factor`` 1: off). (Which states it inflates is the
    update's ``mask``, :func:`estimated_mask`.)"""
    f = design.fading
    return (np.array([1.0 - 1.0 / f["memory_samples"], f["threshold"], f["max_factor"]])
            if f is not None else np.array([0.0, 0.0, 1.0]))


def estimated_mask(spherical, roll_estimated):
    """Which of the six position and velocity states the filter estimates: all, or all but roll
    and its rate where roll is taken as known (on the Cartesian state, the out-of-plane position
    and velocity). The others are Schmidt's consider states: carried with their uncertainty and
    correlations through every prediction, but no update moves their mean or shrinks their own
    covariance block (S. F. Schmidt 1966; the Schmidt-Kalman filter), and fading leaves them
    alone. In-plane tethers see roll only weakly (through the pitch-roll coupling, and about a
    rolled estimate at second order): an update that moves roll on such readings makes the
    filter overconfident in it (the estimation guide shows the runs)."""
    r = bool(roll_estimated)
    return (np.array([True, r, True, True, r, True]) if spherical
            else np.array([r, True, True, r, True, True]))


def roll_estimated(design, prob) -> bool:
    """Whether the filter estimates roll (``[initial] roll``): ``"auto"`` does when an attachment
    point is out of the orbital plane (``a_j != 0``), where the tensions see roll at first order;
    with every attachment in the plane they see it only at second order, and only its energy
    (``gamma'^2 + 4 gamma^2``, blind to the phase), so roll is taken as known."""
    mode = design.initial["roll"]
    if mode == "auto":
        P = np.asarray(prob.P)
        # out of the plane by more than round-off of the attachment scale
        return bool(np.any(np.abs(P[:, 0]) > 1e-9 * max(float(np.max(np.abs(P))), 1e-300)))
    return mode == "estimated"


def prior_sigmas(design, prob) -> np.ndarray:
    """The prior's 1-sigma of (alpha, gamma, l, alpha', gamma', l') (nondimensional): the
    design's, with roll at :data:`KNOWN_ROLL_SIGMA` where it is taken as known. The Monte Carlo
    draws its true initial states from the same prior."""
    ini, sc = design.initial, prob.scaling
    known = not roll_estimated(design, prob)
    return np.array([ini["alpha_sigma_rad"],
                     KNOWN_ROLL_SIGMA if known else ini["gamma_sigma_rad"],
                     sc.length(ini["length_sigma_m"]), ini["alpha_dtheta_sigma"],
                     KNOWN_ROLL_SIGMA if known else ini["gamma_dtheta_sigma"],
                     sc.length_rate(ini["length_rate_sigma_m_s"])])


class Estimator:
    """The EKF bound to a problem (nondimensional) and its sensors."""

    def __init__(self, design, prob, tension_mode: bool, sensors, x0_true6, estimate0=None):
        """``design``: an :class:`~tethercontrol.design.files.EstimatorDesign`; ``prob``: the
        :class:`~tethercontrol.problem.build.Problem`; ``sensors``: the
        :class:`~tethercontrol.loop.sensors.TensionSensors` whose readings it will get."""
        self.design = design
        self.prob = prob
        self.model = prob.estimator_model  # the filter's model: the massless tethers
        self.sc = prob.scaling
        self.n = prob.n_tethers
        self.tension_mode = tension_mode
        self.sensors = sensors
        self.spherical = design.state.startswith("spherical")
        self.bias_states = design.state.endswith("+bias")
        self.nx = 6 + (self.n if self.bias_states else 0)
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
        self.use_enc = design.sensors["encoders"] and tension_mode
        self.nz = self.n * (2 if self.use_enc else 1)
        ekf = TetherEKF(dim_x=self.nx, dim_z=self.nz)
        ekf.R = np.diag([self.sensors.assumed_variance(design, self.sc)] * self.n
                        + ([self.sensors.enc_sigma**2] * self.n if self.use_enc else []))
        self.kf = ekf
        # initial estimate: the truth moved by the design's initial error (in alpha, alpha')
        ini = design.initial
        self.roll_estimated = roll_estimated(design, prob)
        if estimate0 is None:
            q = spherical_state(np.asarray(x0_true6, float))
            q[0] += ini["alpha_error_rad"]
            q[3] += ini["alpha_dtheta_error"]
            if self.roll_estimated:
                q[1] += ini["gamma_error_rad"]
                q[4] += ini["gamma_dtheta_error"]
        else:
            q = np.asarray(estimate0, float).copy()
            if q.shape != (6,):
                raise ConfigurationError(f"estimate0 must hold 6 values, got shape {q.shape}")
        x = np.zeros(self.nx)
        x[:6] = q if self.spherical else self.to_cartesian(q)
        ekf.x = x
        ekf.P = self.initial_covariance(q)
        self.gate1 = chi2.ppf(design.gating["gate_probability"], 1)  # per reading
        w = design.gating["divergence_window"]
        self.div_window = w
        self.div_bound = chi2.ppf(0.999, w * self.nz) / w
        self.nis_hist = []
        self.iterations = design.gating["iterations"] if design.gating["update"] == "iterated" else 1
        # the censored update models elastic tethers' readings; servo-held tethers and bias
        # states use the linearized (or iterated) update
        self.censored = (design.gating["update"] == "censored" and not tension_mode
                         and not self.bias_states)
        self._high = 0
        self.gated = 0
        self.diverged_theta = None
        if design.fading is not None and not self.censored:
            raise ConfigurationError(
                f"estimator {design.name!r}: [fading] acts in the censored update of elastic "
                "tethers' readings; with tension servos the filter reads the encoders through "
                "filterpy's update, where it would do nothing (use an estimator without [fading])")
        self.fading = fading_arrays(design)
        #: which of the six position and velocity states the filter estimates (False: consider)
        self.estimated_states = estimated_mask(self.spherical, self.roll_estimated)
        self.fade_memory = np.zeros(self.n + 1)  # the averaged innovations (fading)
        self.inflation = 1.0  # the last update's inflation of the prior (1: none)

    def filter_settings(self) -> core.FilterSettings:
        """What the compiled update and prediction read besides the filter's state
        (:data:`tethercontrol.estimation.core.FilterSettings`)."""
        return core.FilterSettings(np.diag(self.kf.R)[: self.n].copy(), float(self.gate1),
                                   bool(self.spherical), self.fading, self.estimated_states,
                                   float(self.sc.accel_psd(self.design.noise["process_accel_psd"])))

    # ---------------------------------------------------------------- coordinates

    @staticmethod
    def to_cartesian(q):
        return cartesian_state(np.asarray(q, float))

    @staticmethod
    def to_spherical(y6):
        return spherical_state(np.ascontiguousarray(y6[:6], dtype=float))

    def cartesian(self, x):
        """The Cartesian position and velocity of a filter state."""
        return self.to_cartesian(x[:6]) if self.spherical else np.asarray(x[:6], float)

    def state_of(self, y6):
        """A filter state's first six entries from a Cartesian state."""
        return self.to_spherical(y6) if self.spherical else np.asarray(y6[:6], float)

    def _T(self, x):
        """d(Cartesian)/d(filter state) (identity for the Cartesian filter)."""
        return cartesian_jacobian(np.ascontiguousarray(x[:6])) if self.spherical else np.eye(6)

    def _S(self, y6):
        """d(filter state)/d(Cartesian) at a Cartesian state."""
        return spherical_jacobian(np.ascontiguousarray(y6[:6])) if self.spherical else np.eye(6)

    def initial_covariance(self, q):
        """P0 from 1-sigma values of (alpha, gamma, l, rates) (mapped for the Cartesian filter)."""
        P6 = np.diag(prior_sigmas(self.design, self.prob) ** 2)
        if not self.spherical:
            T = cartesian_jacobian(q)
            P6 = T @ P6 @ T.T
        P = np.zeros((self.nx, self.nx))
        P[:6, :6] = 0.5 * (P6 + P6.T)
        if self.bias_states:
            P[6:, 6:] = np.eye(self.n) * self.sc.force(self.design.initial["bias_sigma_n"]) ** 2
        return P

    def process_noise(self, T, y6):
        """Discrete process noise over ``T`` (theta): white Cartesian acceleration (mapped into
        the filter's coordinates), plus the bias walks."""
        sc = self.sc
        q = sc.accel_psd(self.design.noise["process_accel_psd"])
        Qc = np.zeros((6, 6))
        axis = Q_continuous_white_noise(dim=2, dt=T, spectral_density=q)  # (position, velocity)
        for k in range(3):
            Qc[np.ix_([k, 3 + k], [k, 3 + k])] = axis
        S = self._S(y6)
        Q = np.zeros((self.nx, self.nx))
        Q[:6, :6] = S @ Qc @ S.T
        if self.bias_states:
            qb = sc.force_walk_psd(self.design.noise["bias_walk_psd"])
            Q[6:, 6:] = np.eye(self.n) * qb * T
        return Q

    # ---------------------------------------------------------------- model pieces

    def _delivered(self, theta, act):
        """Tensions of the servo-held tethers at ``theta`` (through their lag)."""
        return np.array([actuator_tension(theta, j, act) for j in range(self.n)])

    def hx(self, x, theta, l0, act):
        P = self.prob
        y = np.concatenate([self.cartesian(x), l0])
        lam, _ = tensions_and_strains(np.array([theta]), y[None], self.model, act)
        z = lam[0].copy()
        if self.bias_states:
            z += x[6:]
        if self.use_enc:
            reel = servo_reel_lengths(y[:3], P.P, self._delivered(theta, act), P.delta)
            z = np.concatenate([z, reel])
        return z

    def H(self, x, theta, l0, act):
        P = self.prob
        y = np.concatenate([self.cartesian(x), l0])
        Hc = np.zeros((self.nz, 6))
        if not self.tension_mode:
            g = np.empty(self.n)
            slack_functions(theta, y, g, self.model, act)
            _, Ct = unclipped_tensions(theta, y, self.model, act)
            Hc[: self.n] = np.where((g > 0)[:, None], Ct, 0.0)  # slack tethers: zero rows
        if self.use_enc:
            lam = self._delivered(theta, act)
            for j in range(self.n):
                d = y[:3] - P.P[j]
                Hc[self.n + j, :3] = d / np.linalg.norm(d) / (1.0 + lam[j] / P.delta[j])
        Hm = np.zeros((self.nz, self.nx))
        Hm[:, :6] = Hc @ self._T(x)
        if self.bias_states:
            Hm[: self.n, 6:] = np.eye(self.n)
        return Hm

    # ---------------------------------------------------------------- filter steps

    def unclipped(self, x, theta, l0, act):
        """Each tether's tension before the unilateral clip, ``s_j = delta (eps + eta eps')``
        (negative when slack), and its slope with respect to the Cartesian state."""
        y = np.concatenate([self.cartesian(x), l0])
        return unclipped_tensions(theta, y, self.model, act)

    def update_censored(self, z, theta, l0, act):
        """The Tobit (censored) update: each reading ``z_j = max(0, s_j) + v``, one at a time,
        relinearized after each. The posterior of ``s_j`` is the exact two-piece mixture
        (:func:`censored_moments`), and the state follows it along its regression on ``s_j``:
        ``x += K (E[s|z] - s)``, ``P -= K (var_s - Var[s|z]) K^T``, ``K = P h^T / var_s``. A
        zero reading thus says "slack, by any amount", not "exactly at zero strain", and a
        positive reading from a tether the estimate holds slack still pulls the estimate back. For
        clearly taut tethers it is the Kalman update (tested against filterpy's). The NIS is the
        sum of the readings' squared standardized innovations under the censored predictive (its
        mean is the number of readings, as the joint NIS's). The arithmetic is compiled
        (:func:`tethercontrol.estimation.core.censored_update`, which the compiled loop runs too).
        Returns the NIS and the number of readings the gate rejected."""
        ekf = self.kf
        x, Pm = ekf.x.astype(float), ekf.P.astype(float)
        nis, n_rej, self.inflation = core.censored_update(
            x, Pm, self.fade_memory, np.asarray(z, float), float(theta), np.asarray(l0, float),
            self.model, act, self.filter_settings())
        ekf.x, ekf.P = x, Pm
        ekf.x_post, ekf.P_post = ekf.x.copy(), ekf.P.copy()
        return nis, n_rej

    def update(self, z, theta, l0, act):
        """Gate per reading, then filterpy's ``update`` (or the censored update). Returns the
        NIS of the readings against the prior the update uses (the joint NIS for filterpy's
        update; the censored one's, see :meth:`update_censored`) and whether any reading was
        used.

        Gating is per reading: a tether that is slack at the estimate predicts zero tension with
        zero slope, so a positive reading from it is an innovation the filter cannot use (its
        variance is R alone). Such a reading is left out of that update while the other readings
        still correct the state, until the estimate is back on the tether's true branch.
        """
        ekf = self.kf
        if self.censored:
            nis, n_rej = self.update_censored(z, theta, l0, act)
            self.watch(nis, theta)
            self.gated += n_rej
            return nis, n_rej < self.n
        Hm = self.H(ekf.x, theta, l0, act)
        hx = self.hx(ekf.x, theta, l0, act)
        y = z - hx
        S = Hm @ ekf.P @ Hm.T + ekf.R
        nis = float(y @ np.linalg.solve(S, y))
        self.watch(nis, theta)
        reject = y * y / np.diag(S) > self.gate1
        self.gated += int(reject.sum())
        if reject.all():
            return nis, False
        keep = ~reject
        Hm, hx = self._iterate(z, keep, Hm, hx, theta, l0, act)
        x0, P0 = ekf.x.copy(), ekf.P.copy()
        ekf.update(z[keep], lambda x: Hm[keep], lambda x: hx[keep], R=ekf.R[np.ix_(keep, keep)])
        ekf.P = 0.5 * (ekf.P + ekf.P.T)
        self.keep_considered(x0, P0)
        return nis, True

    def keep_considered(self, x0, P0):
        """After an update from the prior ``x0, P0``: the consider states'
        (:func:`estimated_mask`) mean and own covariance block back to the prior's, and their
        rows of the gain ``K`` to zero. After filterpy's joint linear update that is the
        Schmidt-Kalman update of those readings (its other blocks are the Kalman update's); for
        the iterated one, the same on its last linearization. The unscented filter's censored
        update applies it reading by reading, as the EKF's compiled one does: the Schmidt update
        of each reading in turn, consistent, but not the joint Schmidt update of all of them
        (they agree where the consider states' correlations are weak)."""
        c = np.flatnonzero(~self.estimated_states)
        if c.size:
            kf = self.kf
            kf.x[c] = x0[c]
            kf.P[np.ix_(c, c)] = P0[np.ix_(c, c)]
            K = getattr(kf, "K", None)
            if isinstance(K, np.ndarray) and K.ndim == 2 and K.shape[0] == kf.x.size:
                K[c] = 0.0
            kf.x_post, kf.P_post = kf.x.copy(), kf.P.copy()

    def watch(self, nis, theta):
        """The divergence test on the NIS: consecutive blocks of ``divergence_window`` samples;
        three in a row above the 99.9 % bound of a block mean is divergence (a single block
        would fire by chance once in a thousand)."""
        self.nis_hist.append(nis)
        w = self.div_window
        if len(self.nis_hist) % w == 0 and self.diverged_theta is None:
            self._judge_block(np.mean(self.nis_hist[-w:]), theta)

    def _judge_block(self, block, theta):
        """One block's mean NIS: the count of high blocks in a row, and divergence at three."""
        self._high = self._high + 1 if block > self.div_bound else 0
        if self._high >= 3:
            self.diverged_theta = theta

    def watch_many(self, nis, theta):
        """:meth:`watch` for a run of samples at once (the compiled loop's trace), with the same
        blocks and the same result as calling it for each in turn."""
        start = len(self.nis_hist)
        self.nis_hist.extend(np.asarray(nis, float).tolist())
        w = self.div_window
        base = (start // w) * w  # where the first block this call can complete begins
        tail = np.asarray(self.nis_hist[base:])  # (not the whole history at every call)
        for end in range(base + w, len(self.nis_hist) + 1, w):
            if self.diverged_theta is not None:
                break
            self._judge_block(np.mean(tail[end - w - base:end - base]),
                              float(theta[end - 1 - start]))

    def _iterate(self, z, keep, Hm, hx, theta, l0, act):
        """Iterated EKF (Gauss-Newton on the posterior mode, Bell & Cathey 1993): relinearize
        the measurement at the updated estimate until it settles, and return the model to give
        filterpy's ``update`` in the form ``h(x_i) + H_i (x - x_i)`` about the last iterate, so
        that its update is the iterated one. One iteration is the plain EKF. The consider states
        (:func:`estimated_mask`) stay at the prior's values in every iterate, so that the
        relinearization is about the roll the update keeps."""
        n_iter = self.iterations
        if n_iter <= 1:
            return Hm, hx
        x0, P0 = self.kf.x.copy(), self.kf.P
        R = self.kf.R[np.ix_(keep, keep)]
        c = np.flatnonzero(~self.estimated_states)
        xi, Hi, hi = x0, Hm, hx
        for _ in range(n_iter - 1):
            H = Hi[keep]
            r = z[keep] - hi[keep] - H @ (x0 - xi)
            x_new = x0 + P0 @ H.T @ np.linalg.solve(H @ P0 @ H.T + R, r)
            x_new[c] = x0[c]
            done = np.max(np.abs(x_new - xi)) <= 1e-12 * max(1.0, np.max(np.abs(x_new)))
            xi = x_new
            Hi, hi = self.H(xi, theta, l0, act), self.hx(xi, theta, l0, act)
            if done:
                break
        return Hi, hi + Hi @ (x0 - xi)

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
        Phi[:6, :6] = self._S(y_end6) @ Phi_c @ self._T(self.state_of(y_start6))
        x_pred = self.kf.x.copy()
        x_pred[:6] = self.state_of(y_end6)
        if self.spherical:
            # keep alpha continuous across the +-pi cut of atan2
            x_pred[0] = self.kf.x[0] + np.angle(np.exp(1j * (x_pred[0] - self.kf.x[0])))
        self.kf.F = Phi
        self.kf.Q = self.process_noise(T, y_end6)
        self.kf.predict(u=x_pred)

    def error(self, y_true6):
        """Filter state minus the truth (alpha wrapped), in the filter's coordinates."""
        e = self.kf.x[:6] - self.state_of(y_true6)
        if self.spherical:
            e[0] = np.angle(np.exp(1j * e[0]))
        return e

    def pitch_nees(self, y_true6):
        """NEES of (alpha, alpha') alone (2 degrees of freedom)."""
        if self.spherical:
            e = self.error(y_true6)[[0, 3]]
            C = self.kf.P[np.ix_([0, 3], [0, 3])]
        else:
            S = spherical_jacobian(np.ascontiguousarray(self.kf.x[:6]))
            C = (S @ self.kf.P[:6, :6] @ S.T)[np.ix_([0, 3], [0, 3])]
            q_t = self.to_spherical(y_true6)
            q_h = self.to_spherical(self.kf.x[:6])
            e = np.array([np.angle(np.exp(1j * (q_h[0] - q_t[0]))), q_h[3] - q_t[3]])
        return float(e @ np.linalg.solve(C, e))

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


#: the Tobit moments (one implementation, compiled; see :mod:`tethercontrol.estimation.core`)
censored_moments = core.censored_moments
