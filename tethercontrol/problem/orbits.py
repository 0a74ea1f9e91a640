"""The main orbiter's orbit, circular or eccentric, as a case gives it: :class:`Orbit`."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigurationError
from .case_keys import MU_EARTH_M3_S2, R_EARTH_M, check_number

__all__ = ["Orbit"]


@dataclass(frozen=True)
class Orbit:
    """The main orbiter's orbit: circular, or eccentric (:mod:`tethercontrol.model.orbit`).

    Parameters
    ----------
    rate_rad_s : float
        Orbital angular rate ``Omega`` [rad/s]: on an eccentric orbit the mean motion
        ``n = sqrt(mu / a^3)``. Use :meth:`from_altitude` to derive it from an altitude over a
        spherical Earth.
    altitude_m : float or None, optional
        Altitude [m] the rate was derived from (the perigee's on an eccentric orbit); it must
        agree with ``rate_rad_s`` to a relative 1e-12. None (the default) when only the rate is
        known.
    eccentricity : float, optional
        ``e``, in ``[0, 1)``; default 0 (circular). The perigee must be above the Earth's surface.
    true_anomaly_rad : float, optional
        The orbiter's true anomaly at the start [rad], in ``[-pi, pi]``; default 0 (perigee).
    inclination_rad : float or None, optional
        The orbit's inclination to the equator [rad], in ``[0, pi]``; default None (not known).
        Only an atmosphere that co-rotates with the Earth needs it.
    argument_of_perigee_rad : float, optional
        From the ascending node to the perigee [rad] (on a circular orbit, to where the true
        anomaly is 0), in ``[-pi, pi]``; default 0. It places a co-rotating atmosphere's wind
        along the orbit.

    Raises
    ------
    ConfigurationError
        If a value is out of its range (:mod:`tethercontrol.problem.case_keys`), the altitude
        does not give ``rate_rad_s``, or the perigee is inside the Earth.
    """

    rate_rad_s: float
    altitude_m: float | None = None
    eccentricity: float = 0.0
    true_anomaly_rad: float = 0.0
    inclination_rad: float | None = None
    argument_of_perigee_rad: float = 0.0

    def __post_init__(self):
        if self.inclination_rad is not None:
            object.__setattr__(self, "inclination_rad", check_number(
                "orbit", "orbit", "inclination_rad", self.inclination_rad))
        object.__setattr__(self, "argument_of_perigee_rad", check_number(
            "orbit", "orbit", "argument_of_perigee_rad", self.argument_of_perigee_rad))
        object.__setattr__(self, "rate_rad_s", check_number("orbit", "orbit", "rate_rad_s",
                                                      self.rate_rad_s))
        e = check_number("orbit", "orbit", "eccentricity", self.eccentricity)
        object.__setattr__(self, "eccentricity", e)
        object.__setattr__(self, "true_anomaly_rad", check_number("orbit", "orbit", "true_anomaly_rad",
                                                            self.true_anomaly_rad))
        if self.altitude_m is not None:
            h = check_number("orbit", "orbit", "altitude_m", self.altitude_m)
            object.__setattr__(self, "altitude_m", h)
            rate = _mean_motion(h, e)
            if abs(rate - self.rate_rad_s) > 1e-12 * rate:
                raise ConfigurationError(
                    f"orbit.rate_rad_s={self.rate_rad_s!r} does not match orbit.altitude_m={h!r} "
                    f"(which gives {rate!r} rad/s); give one of them"
                )
        perigee = self.semi_major_axis_m * (1.0 - e)
        if e > 0.0 and perigee <= R_EARTH_M:  # (a circular orbit's rate alone is taken as given)
            raise ConfigurationError(
                f"orbit.eccentricity = {e:g} puts the perigee inside the Earth ({perigee:.6g} m "
                f"from its centre, radius {R_EARTH_M:g} m): lower it, or raise the orbit")

    @classmethod
    def from_altitude(cls, altitude_m: float, eccentricity: float = 0.0,
                      true_anomaly_rad: float = 0.0, **placement) -> Orbit:
        """The orbit whose perigee is at ``altitude_m`` over a spherical Earth.

        ``Omega = sqrt(mu / a^3)`` with ``a = (R_E + h) / (1 - e)``,
        :data:`~tethercontrol.problem.case_keys.MU_EARTH_M3_S2` and
        :data:`~tethercontrol.problem.case_keys.R_EARTH_M`. The paper's 220 km (circular)
        gives 1.178e-3 rad/s (the paper rounds it to 1.18e-3).

        Parameters
        ----------
        altitude_m : float
            Altitude ``h`` of the perigee (of the orbit, if circular) above the spherical
            Earth's surface [m].
        eccentricity, true_anomaly_rad : float, optional
            As the class's; default 0 and 0.
        **placement
            ``inclination_rad`` and ``argument_of_perigee_rad``, as the class's.

        Returns
        -------
        Orbit
            With ``rate_rad_s`` derived from the altitude and ``altitude_m`` kept.

        Raises
        ------
        ConfigurationError
            If a value is not a number in its range (:mod:`tethercontrol.problem.case_keys`).
        """
        h = check_number("orbit", "orbit", "altitude_m", altitude_m)
        e = check_number("orbit", "orbit", "eccentricity", eccentricity)
        return cls(rate_rad_s=_mean_motion(h, e), altitude_m=h, eccentricity=e,
                   true_anomaly_rad=true_anomaly_rad, **placement)

    @property
    def period_s(self) -> float:
        """Orbital period [s]."""
        return 2.0 * math.pi / self.rate_rad_s

    @property
    def semi_major_axis_m(self) -> float:
        """``a = (mu / n^2)^(1/3)`` [m]."""
        return (MU_EARTH_M3_S2 / self.rate_rad_s**2) ** (1.0 / 3.0)

    @property
    def mean_anomaly0_rad(self) -> float:
        """The mean anomaly at the start [rad], from :attr:`true_anomaly_rad`."""
        e, nu = self.eccentricity, self.true_anomaly_rad
        E = 2.0 * math.atan2(math.sqrt(1.0 - e) * math.sin(0.5 * nu),
                             math.sqrt(1.0 + e) * math.cos(0.5 * nu))
        return E - e * math.sin(E)

    def circular(self) -> Orbit:
        """The circular orbit of the same mean motion (what the laws' designs take for an
        eccentric one: the orbit-averaged model).

        Returns
        -------
        Orbit
            ``Orbit(rate_rad_s)``: eccentricity 0, true anomaly 0, the same inclination and
            argument of perigee.
        """
        return Orbit(rate_rad_s=self.rate_rad_s, inclination_rad=self.inclination_rad,
                     argument_of_perigee_rad=self.argument_of_perigee_rad)


def _mean_motion(perigee_altitude_m: float, e: float) -> float:
    """The mean motion [rad/s] of the orbit with a perigee at that altitude."""
    a = (R_EARTH_M + perigee_altitude_m) / (1.0 - e)
    return math.sqrt(MU_EARTH_M3_S2 / a**3)
