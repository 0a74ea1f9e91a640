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

    The methods convert both ways between SI and nondimensional values (time is the orbit angle
    ``theta = Omega t``); each takes a float or an array and returns the same.

    Parameters
    ----------
    length_ref_m : float
        Reference length ``L_ref`` [m]; :attr:`System.scaling <tethercontrol.System.scaling>`
        takes the largest unstretched tether length at ``theta = 0``.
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
        """Length [m] -> nondimensional length (divides by ``L_ref``).

        Parameters
        ----------
        length_m : float or ndarray
            Length [m].

        Returns
        -------
        float or ndarray
            Length in units of ``L_ref``, of the same shape.
        """
        return length_m / self.length_ref_m

    def force(self, force_n):
        """Force [N] -> nondimensional force (divides by ``m Omega^2 L_ref``).

        Parameters
        ----------
        force_n : float or ndarray
            Force [N].

        Returns
        -------
        float or ndarray
            Force in units of :attr:`force_ref_n`, of the same shape.
        """
        return force_n / self.force_ref_n

    def theta(self, time_s):
        """Time [s] -> orbit angle ``theta = Omega t`` [rad].

        Parameters
        ----------
        time_s : float or ndarray
            Time [s].

        Returns
        -------
        float or ndarray
            Orbit angle [rad], of the same shape.
        """
        return time_s * self.orbital_rate_rad_s

    def length_rate(self, rate_m_s):
        """Length rate [m/s] -> d(l)/d(theta) (divides by ``L_ref Omega``).

        Parameters
        ----------
        rate_m_s : float or ndarray
            Length rate [m/s].

        Returns
        -------
        float or ndarray
            Rate in ``L_ref`` per radian of orbit angle, of the same shape.
        """
        return rate_m_s / (self.length_ref_m * self.orbital_rate_rad_s)

    def per_theta(self, value_per_s):
        """A rate per second -> per radian of orbit angle (divides by ``Omega``).

        Parameters
        ----------
        value_per_s : float or ndarray
            A rate [1/s] (or any quantity per second).

        Returns
        -------
        float or ndarray
            The same quantity per radian of orbit angle, of the same shape.
        """
        return value_per_s / self.orbital_rate_rad_s

    def accel_psd(self, psd_m2_s3):
        """Acceleration noise PSD [(m/s^2)^2/Hz = m^2/s^3] -> nondimensional (per theta).

        Parameters
        ----------
        psd_m2_s3 : float or ndarray
            Power spectral density of an acceleration noise [m^2/s^3].

        Returns
        -------
        float or ndarray
            The PSD divided by ``L_ref^2 Omega^3``: nondimensional acceleration squared per unit
            of orbit angle.
        """
        return psd_m2_s3 / (self.length_ref_m**2 * self.orbital_rate_rad_s**3)

    def force_walk_psd(self, psd_n2_s):
        """Random-walk PSD of a force [N^2/s] -> nondimensional (per theta).

        Parameters
        ----------
        psd_n2_s : float or ndarray
            Power spectral density of a force's random walk [N^2/s].

        Returns
        -------
        float or ndarray
            The PSD divided by ``force_ref_n^2 Omega``: nondimensional force squared per unit of
            orbit angle.
        """
        return psd_n2_s / (self.force_ref_n**2 * self.orbital_rate_rad_s)

    def length_accel(self, accel_m_s2):
        """Length acceleration [m/s^2] -> d2(l)/d(theta)^2 (divides by ``L_ref Omega^2``).

        Parameters
        ----------
        accel_m_s2 : float or ndarray
            Length acceleration [m/s^2].

        Returns
        -------
        float or ndarray
            Acceleration in ``L_ref`` per radian squared of orbit angle, of the same shape.
        """
        return accel_m_s2 / (self.length_ref_m * self.orbital_rate_rad_s**2)

    # nondimensional -> SI
    def length_m(self, length):
        """Nondimensional length -> length [m] (multiplies by ``L_ref``).

        Parameters
        ----------
        length : float or ndarray
            Length in units of ``L_ref``.

        Returns
        -------
        float or ndarray
            Length [m], of the same shape.
        """
        return length * self.length_ref_m

    def force_n(self, force):
        """Nondimensional force -> force [N] (multiplies by ``m Omega^2 L_ref``).

        Parameters
        ----------
        force : float or ndarray
            Force in units of :attr:`force_ref_n`.

        Returns
        -------
        float or ndarray
            Force [N], of the same shape.
        """
        return force * self.force_ref_n

    def time_s(self, theta):
        """Orbit angle [rad] -> time [s] (divides by ``Omega``).

        Parameters
        ----------
        theta : float or ndarray
            Orbit angle ``theta`` [rad].

        Returns
        -------
        float or ndarray
            Time [s], of the same shape.
        """
        return theta / self.orbital_rate_rad_s

    def length_rate_m_s(self, rate):
        """d(l)/d(theta) -> length rate [m/s] (multiplies by ``L_ref Omega``).

        Parameters
        ----------
        rate : float or ndarray
            Rate in ``L_ref`` per radian of orbit angle.

        Returns
        -------
        float or ndarray
            Length rate [m/s], of the same shape.
        """
        return rate * self.length_ref_m * self.orbital_rate_rad_s

    def angle_rate_rad_s(self, rate):
        """d(angle)/d(theta) -> angular rate [rad/s] (multiplies by ``Omega``).

        Parameters
        ----------
        rate : float or ndarray
            Angular rate in units of the orbital rate (rad per radian of orbit angle).

        Returns
        -------
        float or ndarray
            Angular rate [rad/s], of the same shape.
        """
        return rate * self.orbital_rate_rad_s
