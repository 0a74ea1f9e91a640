"""What the filter expects to read: the tension readings' model, and the reel encoders'.

A tension reading is the tension at the attachment (where the load cell is) on the filter's
massless model, plus a bias state where the filter has them. With tension servos a reading is
the commanded tension and says nothing about the state; the reel-length encoders then carry the
geometry: a servo-held tether's reel length is the one that carries its delivered tension,
``L0 = |r - p_j| / (1 + T / EA)``.
"""

from __future__ import annotations

import numpy as np

from ..model.massless import slack_functions
from ..model.plant import tensions_and_strains
from ..model.tension import actuator_tension, servo_reel_lengths, unclipped_tensions

__all__ = ["ReadingModel"]


class ReadingModel:
    """``h(x)`` and its Jacobian ``H`` for a filter with coordinates ``coords``
    (:class:`~tethercontrol.estimation.coordinates.FilterCoordinates`) on ``model`` (the
    massless tethers); ``P``, ``delta`` the attachments and stiffnesses, ``n_bias`` the bias
    states after the six, ``encoders`` whether the encoders are read (tension servos)."""

    def __init__(self, coords, model, P, delta, n_bias, encoders, tension_mode):
        self.coords, self.model = coords, model
        self.P, self.delta = P, delta
        self.n = P.shape[0]
        self.n_bias, self.encoders, self.tension_mode = n_bias, encoders, tension_mode
        self.nz = self.n * (2 if encoders else 1)
        self.nx = 6 + n_bias

    def _y(self, x, l0):
        return np.concatenate([self.coords.cartesian(x), l0])

    def delivered(self, theta, act):
        """Tensions of the servo-held tethers at ``theta`` (through their lag)."""
        return np.array([actuator_tension(theta, j, act) for j in range(self.n)])

    def hx(self, x, theta, l0, act):
        """The readings the state ``x`` gives: tensions (and encoders)."""
        y = self._y(x, l0)
        lam, _ = tensions_and_strains(np.array([theta]), y[None], self.model, act)
        z = lam[0].copy()
        if self.n_bias:
            z += x[6:]
        if self.encoders:
            reel = servo_reel_lengths(y[:3], self.P, self.delivered(theta, act), self.delta)
            z = np.concatenate([z, reel])
        return z

    def H(self, x, theta, l0, act):
        """``dh/dx`` on the tensions' unilateral branch: a tether slack at ``x`` has a zero row."""
        n = self.n
        y = self._y(x, l0)
        Hc = np.zeros((self.nz, 6))
        if not self.tension_mode:
            g = np.empty(n)
            slack_functions(theta, y, g, self.model, act)
            _, Ct = unclipped_tensions(theta, y, self.model, act)
            Hc[:n] = np.where((g > 0)[:, None], Ct, 0.0)  # slack tethers: zero rows
        if self.encoders:
            lam = self.delivered(theta, act)
            for j in range(n):
                d = y[:3] - self.P[j]
                Hc[n + j, :3] = d / np.linalg.norm(d) / (1.0 + lam[j] / self.delta[j])
        Hm = np.zeros((self.nz, self.nx))
        Hm[:, :6] = Hc @ self.coords.T(x)
        if self.n_bias:
            Hm[:n, 6:] = np.eye(n)
        return Hm

    def unclipped(self, x, theta, l0, act):
        """Each tether's tension before the unilateral clip, ``s_j = delta (eps + eta eps')``
        (negative when slack), and its slope with respect to the Cartesian state."""
        return unclipped_tensions(theta, self._y(x, l0), self.model, act)
