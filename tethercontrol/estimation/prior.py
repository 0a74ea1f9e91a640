"""The filter's start: which states it estimates, its prior and its initial estimate.

Roll: with attachment points in the orbital plane the tensions do not see roll at first order,
and at second order only its energy (``gamma'^2 + 4 gamma^2``, blind to the phase). A filter
given a loose roll prior "explains" tension noise with roll and loses consistency; the shipped
designs therefore take roll as known from its start (:data:`KNOWN_ROLL_SIGMA`), as Schmidt's
consider states (:func:`estimated_mask`): propagated with their uncertainty, never corrected by
a reading. ``[initial] roll = "auto"`` estimates roll where an attachment is out of the plane.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigurationError
from ..model.transforms import cartesian_jacobian, spherical_state

__all__ = ["KNOWN_ROLL_SIGMA", "estimated_mask", "initial_covariance", "initial_estimate",
           "prior_sigmas", "roll_estimated"]

#: 1-sigma of roll and its rate [rad, orbital rates] when roll is taken as known from its start
KNOWN_ROLL_SIGMA = 1e-4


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


def initial_estimate(design, x0_true6, roll, estimate0=None) -> np.ndarray:
    """The filter's first (alpha, gamma, l, rates): ``estimate0`` if given, else the truth moved
    by the design's initial error (in alpha and alpha', and in roll where ``roll`` is
    estimated)."""
    if estimate0 is not None:
        q = np.asarray(estimate0, float).copy()
        if q.shape != (6,):
            raise ConfigurationError(f"estimate0 must hold 6 values, got shape {q.shape}")
        return q
    ini = design.initial
    q = spherical_state(np.asarray(x0_true6, float))
    q[0] += ini["alpha_error_rad"]
    q[3] += ini["alpha_dtheta_error"]
    if roll:
        q[1] += ini["gamma_error_rad"]
        q[4] += ini["gamma_dtheta_error"]
    return q


def initial_covariance(design, prob, q, spherical, n_bias) -> np.ndarray:
    """P0 from 1-sigma values of (alpha, gamma, l, rates) (:func:`prior_sigmas`; mapped through
    the kinematics at ``q`` for the Cartesian filter), with ``n_bias`` bias states after them."""
    P6 = np.diag(prior_sigmas(design, prob) ** 2)
    if not spherical:
        T = cartesian_jacobian(q)
        P6 = T @ P6 @ T.T
    P = np.zeros((6 + n_bias, 6 + n_bias))
    P[:6, :6] = 0.5 * (P6 + P6.T)
    if n_bias:
        P[6:, 6:] = np.eye(n_bias) * prob.scaling.force(design.initial["bias_sigma_n"]) ** 2
    return P
