"""The filter's measurement updates, one object per rule (``[gating] update``).

``censored`` (:class:`CensoredUpdate`, shipped)
    A tension reading is ``z = max(0, s) + v`` with ``s = delta (eps + eta eps')`` the tension
    before the unilateral clip, smooth through zero strain (a Tobit model). Each reading updates
    the state in turn along its regression on ``s``, with the exact posterior moments of ``s``
    (:func:`tethercontrol.estimation.core.censored_moments`): a zero reading says "slack, by
    some amount", a positive reading from a tether the estimate holds slack still pulls the
    estimate back, and for clearly taut tethers it is the Kalman update (tested against
    filterpy's ``update``). Servo-held tethers and bias states use the linearized update.
``linearized`` (:class:`LinearizedUpdate`)
    filterpy's ``update`` with the tension model on its unilateral branch: a tether that is
    slack at the estimate predicts zero tension with zero slope. The rule of tension servos'
    encoders and of bias states whatever the design's ``update``.
``iterated`` (:class:`IteratedUpdate`)
    The iterated EKF: the model is relinearized at the updated estimate up to ``iterations``
    times, and filterpy's update is given the model about the last iterate.

Each is called as ``rule(est, z, theta, l0, act)`` on an
:class:`~tethercontrol.estimation.ekf.Estimator` and returns the NIS of the readings against
the prior the update uses and whether any reading was used. Every rule inflates the prior
first where the design has ``[fading]`` (:func:`tethercontrol.estimation.core.fade`, on the
readings' predictive moments: the censored ones, or ``h(x)`` and the diagonal of ``S``; on
tension servos on the encoders' alone, as a servo's tension reading says nothing of the state
and its variance, a force's, is not to be summed with a length's; not while a sensor gives
no reading: :func:`tethercontrol.estimation.core.sensor_missing`), and
leaves the consider states (roll taken as known) where the prior had them
(:func:`keep_considered`).
"""

from __future__ import annotations

import numpy as np

from ..model.records import CUT_MODE, TENSION_MODE
from . import core

__all__ = ["CensoredUpdate", "IteratedUpdate", "LinearizedUpdate", "keep_considered"]


def keep_considered(kf, mask, x0, P0):
    """After an update of filterpy's filter ``kf`` from the prior ``x0, P0``: the consider
    states' (``mask`` False, :func:`~tethercontrol.estimation.prior.estimated_mask`) mean and
    own covariance block back to the prior's, and their rows of the gain ``K`` to zero. After
    filterpy's joint linear update that is the Schmidt-Kalman update of those readings (its
    other blocks are the Kalman update's); for the iterated one, the same on its last
    linearization. The unscented filter's censored update applies it reading by reading, as the
    EKF's compiled one does: the Schmidt update of each reading in turn."""
    c = np.flatnonzero(~mask)
    if c.size:
        kf.x[c] = x0[c]
        kf.P[np.ix_(c, c)] = P0[np.ix_(c, c)]
        K = getattr(kf, "K", None)
        if isinstance(K, np.ndarray) and K.ndim == 2 and K.shape[0] == kf.x.size:
            K[c] = 0.0
        kf.x_post, kf.P_post = kf.x.copy(), kf.P.copy()


class CensoredUpdate:
    """The Tobit (censored) update of each tension reading in turn, relinearized after each
    (the module docstring); its arithmetic is compiled
    (:func:`tethercontrol.estimation.core.censored_update`, which the compiled loop runs too),
    with the fading and the gate inside. The NIS is the sum of the readings' squared
    standardized innovations under the censored predictive (its mean is the number of
    readings, as the joint NIS's)."""

    def __call__(self, est, z, theta, l0, act):
        kf = est.kf
        x, Pm = kf.x.astype(float), kf.P.astype(float)
        nis, n_rej, est.fading_part.inflation = core.censored_update(
            x, Pm, est.fading_part.memory, np.asarray(z, float), float(theta),
            np.asarray(l0, float), est.model, act, est.filter_settings(), est.sensor_missing)
        kf.x, kf.P = x, Pm
        kf.x_post, kf.P_post = kf.x.copy(), kf.P.copy()
        est.divergence.add(nis, theta)
        est.gate.rejected += n_rej
        there = (act[:, TENSION_MODE] != CUT_MODE) & ~np.isnan(z)  # (cut, left out: none)
        return nis, n_rej < int(np.sum(there))


class LinearizedUpdate:
    """filterpy's ``update`` on the readings the gate keeps.

    Gating is per reading: a tether that is slack at the estimate predicts zero tension with
    zero slope, so a positive reading from it is an innovation the filter cannot use (its
    variance is R alone). Such a reading is left out of that update while the other readings
    still correct the state, until the estimate is back on the tether's true branch."""

    def __call__(self, est, z, theta, l0, act):
        kf = est.kf
        use = act[:, TENSION_MODE] != CUT_MODE  # (a cut tether's readings say nothing)
        live = np.tile(use, est.readings.nz // est.n) & ~np.isnan(z)  # (NaN: left out)
        use = use & ~np.isnan(z[est.n:] if est.tension_mode else z[:est.n])
        Hm = est.readings.H(kf.x, theta, l0, act)
        hx = est.readings.hx(kf.x, theta, l0, act)
        y = z - hx
        S = Hm @ kf.P @ Hm.T + kf.R
        fading = est.fading_part
        if fading.table[2] > 1.0 and not est.sensor_missing:  # (it waits, as compiled)
            P = np.array(kf.P, float)
            f = slice(est.n, None) if est.tension_mode else slice(0, est.n)  # (the informative)
            fading.inflation = core.fade(P, np.asarray(z, float)[f].copy(),
                                         np.diag(kf.R)[f].copy(), hx[f].copy(),
                                         np.diag(S)[f].copy(), fading.memory, fading.table,
                                         est.estimated_states, use)
            if fading.inflation > 1.0:
                kf.P = P
                S = Hm @ kf.P @ Hm.T + kf.R
        S_l = S[np.ix_(live, live)]
        nis = float(y[live] @ np.linalg.solve(S_l, y[live]))
        est.divergence.add(nis, theta)
        reject = ~live
        reject[live] = est.gate.reject(y[live], np.diag(S_l))
        if reject.all():
            return nis, False
        keep = ~reject
        Hm, hx = self.relinearize(est, z, keep, Hm, hx, theta, l0, act)
        x0, P0 = kf.x.copy(), kf.P.copy()
        kf.update(z[keep], lambda x: Hm[keep], lambda x: hx[keep], R=kf.R[np.ix_(keep, keep)])
        kf.P = 0.5 * (kf.P + kf.P.T)
        keep_considered(kf, est.estimated_states, x0, P0)
        return nis, True

    def relinearize(self, est, z, keep, Hm, hx, theta, l0, act):
        """The model filterpy's update takes: the one at the prior."""
        return Hm, hx


class IteratedUpdate(LinearizedUpdate):
    """The iterated EKF (Gauss-Newton on the posterior mode, Bell & Cathey 1993) with up to
    ``iterations`` linearizations."""

    def __init__(self, iterations: int):
        self.iterations = int(iterations)

    def relinearize(self, est, z, keep, Hm, hx, theta, l0, act):
        """Relinearize the measurement at the updated estimate until it settles, and return the
        model in the form ``h(x_i) + H_i (x - x_i)`` about the last iterate, so that filterpy's
        update is the iterated one. The consider states stay at the prior's values in every
        iterate, so that the relinearization is about the roll the update keeps."""
        if self.iterations <= 1:
            return Hm, hx
        x0, P0 = est.kf.x.copy(), est.kf.P
        R = est.kf.R[np.ix_(keep, keep)]
        c = np.flatnonzero(~est.estimated_states)
        xi, Hi, hi = x0, Hm, hx
        for _ in range(self.iterations - 1):
            H = Hi[keep]
            r = z[keep] - hi[keep] - H @ (x0 - xi)
            x_new = x0 + P0 @ H.T @ np.linalg.solve(H @ P0 @ H.T + R, r)
            x_new[c] = x0[c]
            done = np.max(np.abs(x_new - xi)) <= 1e-12 * max(1.0, np.max(np.abs(x_new)))
            xi = x_new
            Hi, hi = est.readings.H(xi, theta, l0, act), est.readings.hx(xi, theta, l0, act)
            if done:
                break
        return Hi, hi + Hi @ (x0 - xi)
