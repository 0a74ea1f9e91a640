"""The air a case flies through, as its ``[atmosphere]`` table gives it: :class:`Atmosphere`.

The density is a profile over altitude (:meth:`Atmosphere.profile`): an exponential, or the
NRLMSIS 2.1 empirical model (Emmert et al. 2021, through the ``pymsis`` package) tabulated once
at the case's date, place and solar and geomagnetic activity. The compiled model reads it as
knots of ``ln rho`` (:mod:`tethercontrol.model.drag`); :func:`air_fields` writes them and the
drag coefficients into the model's records.
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass, fields

import numpy as np

from ..errors import ConfigurationError
from ..model.records import N_KNOTS
from .case_keys import EARTH_ROTATION_RAD_S, R_EARTH_M, key
from .keys import check_value

__all__ = ["Atmosphere", "air_fields", "orbit_averaged"]

#: the keys each model takes (besides ``model`` and ``corotating``), required unless defaulted
_MODEL_KEYS = {
    "none": (),
    "exponential": ("density_kg_m3", "reference_altitude_m", "scale_height_m"),
    "nrlmsis": ("date", "f107", "f107a", "ap", "latitude_deg", "longitude_deg"),
}
_OPTIONAL = ("f107a", "latitude_deg", "longitude_deg")
#: the altitudes [m] the NRLMSIS profile is tabulated at: every 2.5 km up to 200 km, where the
#: scale height is 6 to 40 km, then every 10 km to 1000 km (log-linear between knots: within
#: a few tenths of a percent of the model's own density, tested)
MSIS_ALTITUDES_M = np.concatenate([np.arange(0.0, 200e3, 2.5e3), np.arange(200e3, 1000.1e3, 10e3)])


@dataclass(frozen=True)
class Atmosphere:
    """The air: none, an exponential density, or the NRLMSIS 2.1 profile.

    Parameters
    ----------
    model : {"none", "exponential", "nrlmsis"}, optional
        Default ``"none"``: no air, the model without drag.
    density_kg_m3, reference_altitude_m, scale_height_m : float or None
        ``"exponential"``: ``rho = density_kg_m3 exp(-(h - reference_altitude_m) /
        scale_height_m)`` [kg/m^3, m, m]; required with it, refused with the others.
    date : str or None
        ``"nrlmsis"``: UTC date and time, ISO 8601 (``"2026-06-21T12:00"``).
    f107, f107a, ap : float or None
        ``"nrlmsis"``: the day's F10.7 solar flux and its 81-day mean [sfu] (``f107a`` defaults
        to ``f107``), and the day's Ap index.
    latitude_deg, longitude_deg : float, optional
        ``"nrlmsis"``: where the profile is taken [deg]; default 0, 0. The profile is one vertical
        column, the same all along the orbit.
    corotating : bool, optional
        The air turns with the Earth (the orbit needs ``inclination_rad``); default False: at
        rest in the inertial frame.

    Raises
    ------
    ConfigurationError
        If a value is out of its range (:mod:`tethercontrol.problem.case_keys`), a key the
        model needs is missing or one it does not take is given, the date is not ISO 8601, or
        ``"nrlmsis"`` is asked for without the ``pymsis`` package.
    """

    model: str = "none"
    density_kg_m3: float | None = None
    reference_altitude_m: float | None = None
    scale_height_m: float | None = None
    date: str | None = None
    f107: float | None = None
    f107a: float | None = None
    ap: float | None = None
    latitude_deg: float | None = None
    longitude_deg: float | None = None
    corotating: bool = False

    def __post_init__(self):
        model = check_value("atmosphere", key("atmosphere", "model"), self.model)
        object.__setattr__(self, "corotating", check_value("atmosphere", key("atmosphere", "corotating"),
                                                           self.corotating))
        if model == "none" and self.corotating:
            raise ConfigurationError("atmosphere.corotating is not used by atmosphere.model = "
                                     "'none' (there is no air to turn); leave it out")
        takes = _MODEL_KEYS[model]
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("model", "corotating") or value is None:
                continue
            object.__setattr__(self, f.name, check_value("atmosphere", key("atmosphere", f.name),
                                                         value))
            if f.name not in takes:
                raise ConfigurationError(
                    f"atmosphere.{f.name} is not used by atmosphere.model = {model!r} (it takes "
                    f"{', '.join(takes) or 'no other keys'}); leave it out")
        for name in takes:
            if getattr(self, name) is None and name not in _OPTIONAL:
                raise ConfigurationError(f"atmosphere.{name} is required with atmosphere.model = "
                                         f"{model!r}")
        if model == "nrlmsis":
            _date(self.date)
            if self.f107a is None:
                object.__setattr__(self, "f107a", self.f107)
            for name in ("latitude_deg", "longitude_deg"):
                if getattr(self, name) is None:
                    object.__setattr__(self, name, 0.0)
            _pymsis()

    @property
    def on(self) -> bool:
        """True if there is air."""
        return self.model != "none"

    def profile(self) -> tuple[np.ndarray, np.ndarray]:
        """The density profile as knots: altitudes [m] and ``ln rho`` [kg/m^3], log-linear between
        them and beyond the ends.

        Returns
        -------
        (ndarray, ndarray)
            Two knots one scale height apart for ``"exponential"``; :data:`MSIS_ALTITUDES_M` and
            the NRLMSIS 2.1 mass density there for ``"nrlmsis"``.

        Raises
        ------
        ConfigurationError
            For ``model = "none"``, which has no profile.
        """
        if self.model == "exponential":
            h0 = self.reference_altitude_m
            return (np.array([h0, h0 + self.scale_height_m]),
                    np.log(self.density_kg_m3) - np.array([0.0, 1.0]))
        if self.model == "nrlmsis":
            pymsis = _pymsis()
            out = pymsis.calculate(_date(self.date), self.longitude_deg, self.latitude_deg,
                                   MSIS_ALTITUDES_M / 1e3, f107s=[self.f107], f107as=[self.f107a],
                                   aps=[[self.ap] * 7])
            rho = np.asarray(out[..., pymsis.Variable.MASS_DENSITY], float).ravel()
            return MSIS_ALTITUDES_M.copy(), np.log(rho)
        raise ConfigurationError("atmosphere.model = 'none' has no density profile")

    def density_kg_m3_at(self, altitude_m) -> np.ndarray:
        """The density from :meth:`profile`, as the model reads it.

        Parameters
        ----------
        altitude_m : float or array_like
            Altitude over the spherical Earth [m].

        Returns
        -------
        ndarray
            The density [kg/m^3] at each altitude.
        """
        h, ln = self.profile()
        x = np.asarray(altitude_m, float)
        i = np.clip(np.searchsorted(h, x, side="right") - 1, 0, h.size - 2)
        return np.exp(ln[i] + (ln[i + 1] - ln[i]) * (x - h[i]) / (h[i + 1] - h[i]))

    def to_dict(self) -> dict:
        """The table as a case file writes it.

        Returns
        -------
        dict
            The ``[atmosphere]`` keys, those that are None left out.
        """
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None}


def _date(text):
    """``text`` as a ``numpy.datetime64``: a calendar date with an optional time of day."""
    try:
        datetime.date.fromisoformat(text[:10])
        datetime.datetime.fromisoformat(text)
        return np.datetime64(text)
    except (TypeError, ValueError):
        raise ConfigurationError(f"atmosphere.date must be a UTC date and time in ISO 8601, such "
                                 f"as \"2026-06-21T12:00\", got {text!r}") from None


def _pymsis():
    try:
        import pymsis
    except ImportError:
        raise ConfigurationError(
            "atmosphere.model = 'nrlmsis' needs the pymsis package, which is not installed: "
            "pip install 'tethercontrol[nrlmsis]' (or use model = 'exponential')") from None
    return pymsis


def air_fields(model: np.ndarray, system) -> None:
    """Write ``system``'s air into the model's records, in place (:mod:`tethercontrol.model.drag`;
    nothing where the case has no atmosphere, so that its model stays as it was)."""
    atm = system.atmosphere
    if not atm.on:
        return
    sc = system.scaling
    L, m = sc.length_ref_m, sc.mass_kg
    sub = system.subsatellite
    for j, t in enumerate(system.tethers):
        if t.drag_coefficient > 0.0 and t.diameter_m is None:
            raise ConfigurationError(
                f"{t.label}.drag_coefficient = {t.drag_coefficient:g} acts on the tether's diameter, "
                f"which ea_n does not give: give {t.label}.diameter_m with youngs_modulus_pa, or "
                f"set {t.label}.drag_coefficient = 0")
        d = 0.0 if t.diameter_m is None else t.diameter_m * t.area_factor
        model[j]["cd_tether"] = 0.5 * t.drag_coefficient * d * L * L / m
    orbit = system.orbit
    if atm.corotating and orbit.inclination_rad is None:
        raise ConfigurationError("atmosphere.corotating = true needs orbit.inclination_rad (the "
                                 "Earth's rotation axis in the orbital frame)")
    h, ln = atm.profile()
    if h.size > N_KNOTS:  # pragma: no cover - the tables above are within it
        raise ConfigurationError(f"a density profile of {h.size} knots is more than {N_KNOTS}")
    model["drag"] = 1
    model["cd_sub"] = 0.5 * sub.drag_coefficient * sub.drag_area_m2 * L / m
    model["radius"] = orbit.semi_major_axis_m / L
    model["r_earth"] = R_EARTH_M / L
    model["earth_rate"] = EARTH_ROTATION_RAD_S / orbit.rate_rad_s if atm.corotating else 0.0
    model["incl"] = orbit.inclination_rad or 0.0
    model["argp"] = orbit.argument_of_perigee_rad
    model["atm_n"] = h.size
    model["atm_h"][:, :h.size] = (h / L)[None, :]
    model["atm_lnrho"][:, :h.size] = ln[None, :]


def orbit_averaged(model: np.ndarray) -> np.ndarray:
    """The model with a co-rotating atmosphere's wind averaged over the orbit: its out-of-plane
    part, which turns with the argument of latitude, averages out, and the along-track part
    ``w_E cos i`` stays. The rest state and the linear models are about that air (on an
    equatorial orbit, or with air at rest, it is the air itself)."""
    if not model[0]["drag"] or model[0]["earth_rate"] == 0.0:
        return model
    out = model.copy()
    out["earth_rate"] = model["earth_rate"] * math.cos(model[0]["incl"])
    out["incl"] = 0.0
    return out
