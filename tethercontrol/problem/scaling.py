"""Nondimensionalization: the one boundary between the SI world and the nondimensional core.

Following the paper (Eq. 10), the independent variable is the orbit angle ``theta = Omega t``,
lengths are divided by a reference length ``L_ref`` and forces by ``m Omega^2 L_ref``.
The reference length is the largest unstretched tether length at ``theta = 0`` (for the paper's
cases, where all tethers have the same initial length, this is the paper's choice: "the initial
unstretched value of L").
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Scaling"]


@dataclass(frozen=True)
class Scaling:
    """Reference quantities of the nondimensional model.

    Parameters
    ----------
    length_ref_m : float
        Reference length ``L_ref`` [m].
    orbital_rate_rad_s : float
        Orbital rate ``Omega`` [rad/s].
    mass_kg : float
        Subsatellite mass ``m`` [kg].
    """

    length_ref_m: float
    orbital_rate_rad_s: float
    mass_kg: float

    @property
    def force_ref_n(self) -> float:
        """Force unit ``m Omega^2 L_ref`` [N]."""
        return self.mass_kg * self.orbital_rate_rad_s**2 * self.length_ref_m

    # SI -> nondimensional
    def length(self, length_m):
        return length_m / self.length_ref_m

    def force(self, force_n):
        return force_n / self.force_ref_n

    def theta(self, time_s):
        return time_s * self.orbital_rate_rad_s

    def length_rate(self, rate_m_s):
        """Length rate [m/s] -> d(l)/d(theta)."""
        return rate_m_s / (self.length_ref_m * self.orbital_rate_rad_s)

    def per_theta(self, value_per_s):
        """A rate per second -> per radian of orbit angle (divides by Omega)."""
        return value_per_s / self.orbital_rate_rad_s

    def accel_psd(self, psd_m2_s3):
        """Acceleration noise PSD [(m/s^2)^2/Hz = m^2/s^3] -> nondimensional (per theta)."""
        return psd_m2_s3 / (self.length_ref_m**2 * self.orbital_rate_rad_s**3)

    def force_walk_psd(self, psd_n2_s):
        """Random-walk PSD of a force [N^2/s] -> nondimensional (per theta)."""
        return psd_n2_s / (self.force_ref_n**2 * self.orbital_rate_rad_s)

    def length_accel(self, accel_m_s2):
        """Length acceleration [m/s^2] -> d2(l)/d(theta)^2."""
        return accel_m_s2 / (self.length_ref_m * self.orbital_rate_rad_s**2)

    # nondimensional -> SI
    def length_m(self, length):
        return length * self.length_ref_m

    def force_n(self, force):
        return force * self.force_ref_n

    def time_s(self, theta):
        return theta / self.orbital_rate_rad_s

    def length_rate_m_s(self, rate):
        """d(l)/d(theta) -> length rate [m/s]."""
        return rate * self.length_ref_m * self.orbital_rate_rad_s

    def angle_rate_rad_s(self, rate):
        """d(angle)/d(theta) -> [rad/s]."""
        return rate * self.orbital_rate_rad_s
