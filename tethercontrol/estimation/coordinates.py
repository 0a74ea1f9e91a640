"""The filter's coordinates: spherical ``(alpha, gamma, l, rates)`` or Cartesian, and the maps
to and from the core's Cartesian state.

The spherical choice matters: the tethers are stiff along their length, so a pitch error that
is a pure rotation in (alpha, l) is, in Cartesian coordinates, a chord with a radial part
(``l alpha^2 / 2``) that the tether stiffness turns into a large spurious tension; a Cartesian
EKF started 0.02 rad off at 100 km is led astray by it, the spherical one is not.
"""

from __future__ import annotations

import numpy as np

from ..model.transforms import cartesian_jacobian, cartesian_state, spherical_jacobian, spherical_state

__all__ = ["FilterCoordinates"]


class FilterCoordinates:
    """The maps between a filter state's first six entries and the Cartesian position and
    velocity (``spherical``: the filter's state is ``(alpha, gamma, l, rates)``)."""

    def __init__(self, spherical: bool):
        self.spherical = bool(spherical)

    @staticmethod
    def to_cartesian(q):
        """Cartesian position and velocity of ``(alpha, gamma, l, rates)``."""
        return cartesian_state(np.asarray(q, float))

    @staticmethod
    def to_spherical(y6):
        """``(alpha, gamma, l, rates)`` of a Cartesian position and velocity."""
        return spherical_state(np.ascontiguousarray(y6[:6], dtype=float))

    def cartesian(self, x):
        """The Cartesian position and velocity of a filter state."""
        return self.to_cartesian(x[:6]) if self.spherical else np.asarray(x[:6], float)

    def state_of(self, y6):
        """A filter state's first six entries from a Cartesian state."""
        return self.to_spherical(y6) if self.spherical else np.asarray(y6[:6], float)

    def T(self, x):
        """d(Cartesian)/d(filter state) (identity for the Cartesian filter)."""
        return cartesian_jacobian(np.ascontiguousarray(x[:6])) if self.spherical else np.eye(6)

    def S(self, y6):
        """d(filter state)/d(Cartesian) at a Cartesian state."""
        return spherical_jacobian(np.ascontiguousarray(y6[:6])) if self.spherical else np.eye(6)

    def wrap_pitch(self, x_new, x_old):
        """``x_new`` with alpha kept continuous from ``x_old`` across the +-pi cut of atan2."""
        if self.spherical:
            x_new[0] = x_old[0] + np.angle(np.exp(1j * (x_new[0] - x_old[0])))
        return x_new
