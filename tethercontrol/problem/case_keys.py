"""The case file's keys: unit, default and allowed range of every one, in one table.

The validators of :mod:`tethercontrol.problem.parameters` read their ranges here, the case-file
reader takes its key names from here, and the documentation's file-format page is generated from
this table, so that the three cannot drift. A range is where the model means something: a value
outside it is refused with a message that names the key, the value and the range, never clipped.
"""

from __future__ import annotations

import math

from .keys import REQUIRED, Key, check_value

__all__ = ["CASE_KEYS", "EARTH_ROTATION_RAD_S", "HILL_SPHERE_M", "MU_EARTH_M3_S2", "R_EARTH_M",
           "check_number", "key"]

#: Earth's gravitational parameter [m^3/s^2] (WGS 84 / IERS Conventions 2010, GM incl. atmosphere)
MU_EARTH_M3_S2 = 3.986004418e14
#: Earth's equatorial radius [m] (WGS 84); the model takes the Earth spherical with this radius
R_EARTH_M = 6378137.0
#: Earth's rotation rate [rad/s] (IERS Conventions 2010, the nominal mean angular velocity)
EARTH_ROTATION_RAD_S = 7.292115e-5
#: Earth's Hill sphere [m]: beyond it the Sun, not the Earth, holds an orbit
HILL_SPHERE_M = 1.5e9
#: the slowest Earth orbit [rad/s]: a circular one at the Hill sphere
MIN_ORBITAL_RATE_RAD_S = math.sqrt(MU_EARTH_M3_S2 / HILL_SPHERE_M**3)
#: the fastest orbit accepted [rad/s]: grazing the Earth is 1.24e-3 rad/s
MAX_ORBITAL_RATE_RAD_S = 1e-2

#: every key of a case file, by section (``[[tether]]`` is ``"tether"``)
CASE_KEYS = {
    "orbit": [
        Key("rate_rad_s", "rad/s", None, "orbital rate Omega (give it or altitude_m)",
           MIN_ORBITAL_RATE_RAD_S, MAX_ORBITAL_RATE_RAD_S, high_open=True),
        Key("altitude_m", "m", None, "altitude of a circular orbit over a spherical Earth, or an "
           "eccentric one's perigee (gives Omega = sqrt(mu / a^3), a = (R_E + h) / (1 - e); give "
           "it or rate_rad_s)", 0.0, HILL_SPHERE_M - R_EARTH_M, low_open=True, high_open=True),
        Key("eccentricity", "-", 0.0, "e of the orbiter's orbit (0: circular; then rate_rad_s is "
           "the mean motion); the perigee must be above the surface", 0.0, 1.0, high_open=True),
        Key("true_anomaly_rad", "rad", 0.0, "the orbiter's true anomaly at the start (0: "
           "perigee)", -math.pi, math.pi),
        Key("inclination_rad", "rad", None, "the orbit's inclination to the equator (needed by "
           "an atmosphere that co-rotates with the Earth)", 0.0, math.pi),
        Key("argument_of_perigee_rad", "rad", 0.0, "from the ascending node to the perigee "
           "(on a circular orbit, to where the true anomaly is 0); with the inclination it places "
           "a co-rotating atmosphere's wind", -math.pi, math.pi),
    ],
    "subsatellite": [
        Key("mass_kg", "kg", REQUIRED, "subsatellite mass m", 1e-3, 1e7),
        Key("drag_area_m2", "m^2", 0.0, "area the drag coefficient refers to (0: no drag on "
           "the subsatellite)", 0.0, 1e4),
        Key("drag_coefficient", "-", 2.2, "Cd of the subsatellite on drag_area_m2 (2.2: a "
           "compact satellite in free-molecular flow)", 0.0, 10.0),
    ],
    "tether": [
        Key("attachment_m", "m", REQUIRED, "attachment point (a, b, c) in the orbital frame: x0 "
           "orbit normal, y0 up, z0 along the flight; each coordinate in the range", -1e4, 1e4),
        Key("length_m", "m", REQUIRED, "unstretched length at theta = 0 (longer than the "
           "attachment's distance from the centre of mass)", 0.0, 1e7, low_open=True),
        Key("youngs_modulus_pa", "Pa", None, "Young's modulus (with diameter_m; or ea_n)", 1e6,
           1e13),
        Key("diameter_m", "m", None, "diameter of the circular cross-section", 0.0, 1.0,
           low_open=True),
        Key("area_factor", "-", 1.0, "scales the material cross-section (0.5 in the paper's "
           "single-tether cases); not with ea_n", 0.0, 100.0, low_open=True),
        Key("ea_n", "N", None, "axial stiffness EA given directly (instead of the material)", 0.0,
           1e12, low_open=True),
        Key("damping_s", "s", 0.0, "Kelvin-Voigt retardation time: T = EA (eps + damping_s "
           "deps/dt); at most 1/Omega", 0.0, None),
        Key("breaking_strain", "-", 0.01, "strain at which the tether breaks (0.01: steel wire)",
           0.0, 1.0, low_open=True, high_open=True),
        Key("on_break", "-", "stop", "what a break at breaking_strain does: stop the run with "
            "an error, or cut the tether there (located within the step) and run on",
            kind="choice", choices=("stop", "cut")),
        Key("density_kg_m3", "kg/m^3", 0.0, "density of the material; 0: massless (the paper), "
           "> 0: a chain of beads (steel 7850, Kevlar 1440, Dyneema 970)", 0.0, 3e4),
        Key("beads", "-", None, "interior point masses of a tether with mass (default 8)", 1, 100),
        Key("drag_coefficient", "-", 2.2, "Cd of the flow normal to the tether, on its diameter "
           "times area_factor (2.2: a wire in free-molecular flow; 0: no drag on the tether)",
           0.0, 10.0),
    ],
    "reel": [
        Key("program", "-", "constant", "constant unstretched lengths, or the exponential "
            "program of paper Eq. 17", kind="choice", choices=("constant", "exponential")),
        Key("rate_constant", "1/rad", 0.0, "K of Eq. 17, dL0/dtheta = -K L0: > 0 retrieves, < 0 "
           "deploys (exponential program only)", -10.0, 10.0),
    ],
    "initial": [
        Key("alpha_rad", "rad", 0.0, "pitch (paper Eq. 1)", -math.pi, math.pi),
        Key("gamma_rad", "rad", 0.0, "roll (paper Eq. 1)", -math.pi / 2, math.pi / 2,
           low_open=True, high_open=True),
        Key("alpha_dtheta", "orbital rates", 0.0, "pitch rate d(alpha)/d(theta)", -100.0,
           100.0),
        Key("gamma_dtheta", "orbital rates", 0.0, "roll rate d(gamma)/d(theta)", -100.0,
           100.0),
        Key("length_m", "m", "equilibrium", 'distance L from the orbiter\'s centre of mass, or '
           '"equilibrium" (the static stretch at the initial attitude); beyond the attachment '
           "points and within twice the longest tether", 0.0, 2e7, low_open=True),
        Key("length_rate_m_s", "m/s", 0.0, "dL/dt", -1e3, 1e3),
    ],
    "winch": [
        Key("tether", "-", REQUIRED, "the tether the winch reels, from 1", 1, 100, kind="integer"),
        Key("shared_with", "-", (), "the other tethers the same drum reels (one motor for "
           "several tethers; their lengths follow the one drum)", 1, 100, kind="integers"),
        Key("drive", "-", "speed", "the motor's drive: a PI speed loop on the drum's rate, or "
           "the motor's torque commanded directly (a tension law's command times the radius)",
           kind="choice", choices=("speed", "torque")),
        Key("drum_radius_m", "m", 0.1, "radius of the drum: the tether's speed is the radius "
           "times the drum's rate", 0.0, 5.0, low_open=True),
        Key("inertia_kg_m2", "kg m^2", 0.02, "the drum's moment of inertia with the motor's and "
           "the gear's, referred to the drum", 0.0, 1e6, low_open=True),
        Key("viscous_n_m_s", "N m s/rad", 0.005, "viscous friction", 0.0, 1e6),
        Key("coulomb_n_m", "N m", 0.01, "dry friction, against the drum's motion", 0.0, 1e6),
        Key("brake_n_m", "N m", 0.0, "a friction brake's torque, against the drum's motion",
           0.0, 1e6),
        Key("coulomb_speed_rad_s", "rad/s", 0.01, "the drum rate over which the dry friction "
           "and the brake build up (tanh(rate / coulomb_speed_rad_s)); below 1e-4 the drum's "
           "equation is too stiff to integrate", 1e-4, 1e3),
        Key("torque_max_n_m", "N m", 10.0, "the motor's torque limit; at least the tether's "
           "static tension times the radius", 0.0, 1e7, low_open=True),
        Key("speed_max_m_s", "m/s", 5.0, "the tether's speed limit: the speed loop's command "
           "is held within it", 0.0, 1e3, low_open=True),
        Key("accel_max_m_s2", "m/s^2", math.inf, "the tether's acceleration limit: the motor's "
           "torque is held to what keeps the drum's acceleration within it (inf: none)", 0.0,
           1e4, low_open=True, infinite=True),
        Key("bandwidth_hz", "Hz", 2.0, "the speed loop's bandwidth: a PI loop with both poles "
           "at 2 pi bandwidth_hz on the drum's inertia (the integrator's step follows it)", 0.0,
           100.0, low_open=True),
        Key("tension_bandwidth_hz", "Hz", 0.5, "the tension loop's bandwidth, around the speed "
           "loop, where a tension law drives the winch; below half of bandwidth_hz", 0.0, 50.0,
           low_open=True),
        Key("tension_min_n", "N", 0.0, "the least tension a tension law asks the winch for (its "
           "lower commands are raised to it); below the law's tension_max_n", 0.0, 1e7),
    ],
    "atmosphere": [
        Key("model", "-", "none", "no air; an exponential density; or the NRLMSIS 2.1 profile "
            "(the pymsis package)", kind="choice", choices=("none", "exponential", "nrlmsis")),
        Key("density_kg_m3", "kg/m^3", None, "exponential: the density at reference_altitude_m "
           "(required)", 0.0, 10.0, low_open=True),
        Key("reference_altitude_m", "m", None, "exponential: the altitude of density_kg_m3 "
           "(required)", -1e5, 1e7),
        Key("scale_height_m", "m", None, "exponential: the altitude over which the density "
           "falls by e (required)", 0.0, 1e7, low_open=True),
        Key("date", "-", None, 'nrlmsis: the UTC date and time of the profile, ISO 8601 '
            '("2026-06-21T12:00"; required)', kind="text"),
        Key("f107", "sfu", None, "nrlmsis: the day's F10.7 solar flux (required; the quiet Sun's "
           "is about 65, the largest flares' about 400)", 50.0, 500.0),
        Key("f107a", "sfu", None, "nrlmsis: F10.7 averaged over 81 days (default: f107)", 50.0,
           500.0),
        Key("ap", "-", None, "nrlmsis: the day's Ap geomagnetic index (required)", 0.0, 400.0),
        Key("latitude_deg", "deg", 0.0, "nrlmsis: the latitude of the profile", -90.0, 90.0),
        Key("longitude_deg", "deg", 0.0, "nrlmsis: the longitude of the profile (with the "
           "date, its local time)", -180.0, 360.0),
        Key("corotating", "-", False, "the air turns with the Earth (needs "
            "orbit.inclination_rad); false: at rest in the inertial frame", kind="boolean"),
    ],
}


def key(section: str, name: str) -> Key:
    """The :class:`~tethercontrol.problem.keys.Key` ``section.name`` of a case file."""
    for k in CASE_KEYS[section]:
        if k.name == name:
            return k
    raise KeyError(f"{section}.{name}")


def check_number(owner: str, section: str, name: str, value) -> float:
    """``value`` checked against the case table's key ``section.name``; the error names
    ``owner.name`` (``owner`` is the section, or ``tether.2``)."""
    return check_value(owner, key(section, name), value)
