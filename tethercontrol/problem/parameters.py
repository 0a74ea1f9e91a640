"""Physical parameters of a tethered-subsatellite system, in SI units.

Every class is a frozen dataclass that validates itself on construction and raises
:class:`~tethercontrol.errors.ConfigurationError` (a ``ValueError``) naming the field, the value and
what is allowed.

Frame and sign conventions (the paper's, see DESIGN.md): x0 is the orbit normal, y0 the local
vertical pointing away from the Earth, z0 the direction of flight. Attachment points
``(a, b, c)`` are coordinates in that frame relative to the orbiter's centre of mass.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace

from ..errors import ConfigurationError
from .atmosphere import Atmosphere
from .case_keys import check_number, key
from .faults import Fault
from .keys import check_value
from .orbits import Orbit
from .scaling import Scaling
from .winches import Winch, check_winch_tethers

__all__ = ["Atmosphere", "Orbit", "Subsatellite", "Tether", "Reel", "InitialState", "System"]

def _check(owner: str, section: str, name: str, value) -> float:
    """A case-file number, checked against its range in :mod:`tethercontrol.problem.case_keys`."""
    return check_number(owner, section, name, value)


@dataclass(frozen=True)
class Subsatellite:
    """Point-mass subsatellite.

    Parameters
    ----------
    mass_kg : float
        Mass ``m`` [kg], > 0.
    drag_area_m2 : float, optional
        The area [m^2] its drag coefficient refers to; default 0 (no drag on it). Only a case
        with an atmosphere reads it.
    drag_coefficient : float, optional
        Its drag coefficient ``Cd`` on ``drag_area_m2`` [-]; default 2.2, a compact satellite in
        free-molecular flow.

    Raises
    ------
    ConfigurationError
        If a value is not a number in its range (:mod:`tethercontrol.problem.case_keys`).
    """

    mass_kg: float
    drag_area_m2: float = 0.0
    drag_coefficient: float = 2.2

    def __post_init__(self):
        for name in ("mass_kg", "drag_area_m2", "drag_coefficient"):
            object.__setattr__(self, name, _check("subsatellite", "subsatellite", name,
                                                  getattr(self, name)))


#: default :attr:`Tether.breaking_strain`: high-strength steel wire (ultimate strength about
#: 2 GPa, E = 200 GPa; e.g. ASTM A228 music wire, 2.0-2.4 GPa below 1 mm)
STEEL_BREAKING_STRAIN = 0.01

#: beads of a tether with mass when ``beads`` is not given, and the most a tether may have: with
#: 8 the first string mode is within 1 % of the continuous string's, the third within 5 %
#: (``analyses/study_bead_convergence.py``); the segments' axial modes, which set the explicit
#: integrator's step, speed up in proportion to beads + 1
DEFAULT_BEADS = 8
MAX_BEADS = int(key("tether", "beads").high)


@dataclass(frozen=True)
class Tether:
    """One extensible tether: massless with uniform strain, or with mass as a chain of beads.

    The axial stiffness ``EA`` is either given directly (``ea_n``) or from the material:
    ``EA = youngs_modulus_pa * area_factor * pi * diameter_m^2 / 4``. ``area_factor`` scales the
    cross-section; the paper's single-tether cases use two coincident tethers with ``0.5``.

    Parameters
    ----------
    attachment_m : tuple of 3 floats
        Attachment point ``P_j = (a, b, c)`` on the orbiter [m], in the orbital frame (x0 orbit
        normal, y0 up, z0 along the flight) relative to the orbiter's centre of mass.
    length_m : float
        Unstretched length ``L_j0`` at ``theta = 0`` [m]; must exceed ``|P_j|``.
    youngs_modulus_pa, diameter_m : float or None, optional
        Young's modulus [Pa] and diameter [m] (give both, or ``ea_n`` instead). Default None.
    area_factor : float, optional
        Multiplies the circular cross-section area [-] (default 1); only with the material.
    ea_n : float or None, optional
        Axial stiffness ``EA`` [N] given directly (then ``area_factor`` must be 1). Default
        None: from the material.
    damping_s : float, optional
        Kelvin-Voigt retardation time ``eta`` [s]: tension ``EA (eps + eta deps/dt)``, never
        negative; 0 (the default, the paper's model) means purely elastic.
    breaking_strain : float, optional
        Strain [-] at which the tether breaks (or yields), in (0, 1). The default,
        :data:`~tethercontrol.problem.parameters.STEEL_BREAKING_STRAIN` = 0.01, is high-strength
        steel wire: an ultimate strength of about 2 GPa over E = 200 GPa. A run that reaches it
        stops with a :class:`~tethercontrol.TetherBroke`, a ``SimulationError``
        (``simulate(..., check_strain=False)`` runs on), unless ``on_break = "cut"``.
    on_break : {"stop", "cut"}, optional
        What a break does: ``"stop"`` (the default) ends the run with the error; ``"cut"`` cuts
        the tether where its strain crosses ``breaking_strain`` (located within the integrator's
        step) and the run goes on, as after a ``tether-cut`` fault at that time
        (:mod:`tethercontrol.runs.cuts`; the laws are bound again to the tethers that remain).
    density_kg_m3 : float, optional
        Density of the tether's material [kg/m^3] (steel: 7850). 0, the default, is the paper's
        massless tether. With mass, the tether is ``beads`` point masses joined by ``beads + 1``
        elastic segments (:mod:`tethercontrol.model.beads`); it needs the material cross-section
        (``youngs_modulus_pa`` and ``diameter_m``, not ``ea_n``).
    beads : int or None, optional
        Interior point masses of a tether with mass, 1 to
        :data:`~tethercontrol.problem.parameters.MAX_BEADS`; None (the default) takes
        :data:`~tethercontrol.problem.parameters.DEFAULT_BEADS` (8) where
        ``density_kg_m3 > 0``. A massless tether has none (a number here with density 0 is
        refused, not ignored); after construction it reads 0.
    drag_coefficient : float, optional
        ``Cd`` of the flow normal to the tether, on its diameter times ``area_factor`` [-]
        (the paper's coincident half tethers share one tether's drag); default 2.2, a wire in
        free-molecular flow; 0 turns the tether's drag off. Only a case with an atmosphere reads
        it (:mod:`tethercontrol.model.drag`).
    label : str, optional
        Name of the tether in error messages (default ``"tether"``; a case file's tethers are
        ``"tether.1"``, ``"tether.2"``, ...). It takes no part in comparisons.

    Raises
    ------
    ConfigurationError
        If ``attachment_m`` is not three numbers, a value is out of its range
        (:mod:`tethercontrol.problem.case_keys`), the tether is not longer than its attachment
        point's distance from the centre of mass, the stiffness is given twice or not at all,
        or ``beads`` does not fit ``density_kg_m3``.
    """

    attachment_m: tuple[float, float, float]
    length_m: float
    youngs_modulus_pa: float | None = None
    diameter_m: float | None = None
    area_factor: float = 1.0
    ea_n: float | None = None
    damping_s: float = 0.0
    breaking_strain: float = STEEL_BREAKING_STRAIN
    on_break: str = "stop"
    density_kg_m3: float = 0.0
    beads: int | None = None
    drag_coefficient: float = 2.2
    label: str = field(default="tether", compare=False)

    def __post_init__(self):
        o = self.label
        try:
            if isinstance(self.attachment_m, str):
                raise TypeError
            p = tuple(self.attachment_m)
        except TypeError:
            raise ConfigurationError(
                f"{o}.attachment_m must be three numbers [a, b, c] in m, got {self.attachment_m!r}"
            ) from None
        if len(p) != 3:
            raise ConfigurationError(
                f"{o}.attachment_m must be three numbers [a, b, c] in m, got {self.attachment_m!r}"
            )
        p = tuple(_check(o, "tether", "attachment_m", v) for v in p)
        object.__setattr__(self, "attachment_m", p)
        length = _check(o, "tether", "length_m", self.length_m)
        object.__setattr__(self, "length_m", length)
        reach = math.sqrt(sum(v * v for v in p))
        if reach >= length:
            raise ConfigurationError(
                f"{o}: attachment point {list(p)} is {reach:g} m from the orbiter's centre of mass, "
                f"not less than the tether length_m={length:g}; the tether must be longer"
            )
        material = (self.youngs_modulus_pa is not None, self.diameter_m is not None)
        if self.ea_n is not None:
            if any(material):
                raise ConfigurationError(
                    f"{o}: give either ea_n or youngs_modulus_pa with diameter_m, not both"
                )
            object.__setattr__(self, "ea_n", _check(o, "tether", "ea_n", self.ea_n))
            if self.area_factor != 1.0:
                raise ConfigurationError(
                    f"{o}: area_factor={self.area_factor!r} scales a material cross-section; with "
                    f"ea_n give the stiffness itself (area_factor must be 1)"
                )
        else:
            if not all(material):
                raise ConfigurationError(
                    f"{o}: stiffness missing; give ea_n [N], or youngs_modulus_pa [Pa] and "
                    f"diameter_m [m]"
                )
            for name in ("youngs_modulus_pa", "diameter_m"):
                object.__setattr__(self, name, _check(o, "tether", name, getattr(self, name)))
        for name in ("area_factor", "damping_s", "drag_coefficient"):
            object.__setattr__(self, name, _check(o, "tether", name, getattr(self, name)))
        if not math.isfinite(self.axial_stiffness_n):
            raise ConfigurationError(f"{o}: youngs_modulus_pa * area = EA overflows (got "
                                     f"youngs_modulus_pa={self.youngs_modulus_pa!r}, "
                                     f"diameter_m={self.diameter_m!r})")
        object.__setattr__(self, "breaking_strain",
                           _check(o, "tether", "breaking_strain", self.breaking_strain))
        object.__setattr__(self, "on_break", check_value(o, key("tether", "on_break"), self.on_break))
        self._check_mass()

    def _check_mass(self):
        o = self.label
        rho = _check(o, "tether", "density_kg_m3", self.density_kg_m3)
        object.__setattr__(self, "density_kg_m3", rho)
        n = self.beads
        if rho == 0.0:
            if n is not None and n != 0:
                raise ConfigurationError(
                    f"{o}.beads = {n!r} needs {o}.density_kg_m3 > 0: a massless tether has no "
                    "beads (give the density, or leave beads out)")
            object.__setattr__(self, "beads", 0)
            return
        if self.ea_n is not None:
            raise ConfigurationError(
                f"{o}.density_kg_m3 needs the cross-section: give youngs_modulus_pa and "
                "diameter_m instead of ea_n")
        if n is None:
            n = DEFAULT_BEADS
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or not 1 <= n <= MAX_BEADS:
            raise ConfigurationError(
                f"{o}.beads must be a whole number in [1, {MAX_BEADS}], got {n!r}")
        object.__setattr__(self, "beads", int(n))

    @property
    def area_m2(self) -> float | None:
        """Material cross-section [m^2] (None where only ``ea_n`` is given)."""
        if self.ea_n is not None:
            return None
        return self.area_factor * math.pi * self.diameter_m * self.diameter_m / 4.0

    @property
    def mass_per_length_kg_m(self) -> float:
        """Mass per unit unstretched length [kg/m] (0 for a massless tether)."""
        if self.density_kg_m3 == 0.0:
            return 0.0
        return self.density_kg_m3 * self.area_m2

    @property
    def axial_stiffness_n(self) -> float:
        """Axial stiffness ``EA`` [N]."""
        if self.ea_n is not None:
            return self.ea_n
        return self.youngs_modulus_pa * self.area_m2  # (inf, not OverflowError, for a huge
        # diameter: refused)


@dataclass(frozen=True)
class Reel:
    """Length program of the unstretched tether lengths ``L_j0(theta)``.

    Parameters
    ----------
    program : {"constant", "exponential", "function"}, optional
        ``constant`` (the default): ``L_j0`` fixed. ``exponential``: the paper's Eq. (17),
        ``dL_j0/dtheta = -K L_j0``. ``function``: ``L_j0 = lengths_m(theta)`` from a user callable.
    rate_constant : float, optional
        ``K`` of the paper's Eq. (17) [1/rad of orbit angle]; > 0 retrieves, < 0 deploys. Only
        for ``exponential``; default 0.
    lengths_m : callable or None, optional
        For ``function``: ``lengths_m(theta) -> sequence`` of one unstretched length [m] per tether
        (``theta`` the orbit angle [rad]). At ``theta = 0`` it must return each tether's
        ``length_m``. Default None; it must be None for the other programs.
    rates_m : callable or None, optional
        For ``function``: ``rates_m(theta) -> sequence`` of ``dL_j0/dtheta`` [m/rad]. Needed only
        when a tether has material damping (the strain rate depends on it). Default None; it
        must be None for the other programs.

    Attributes
    ----------
    PROGRAMS : tuple of str
        The allowed values of ``program``.

    Raises
    ------
    ConfigurationError
        If ``program`` is unknown, ``rate_constant`` is not 0 outside ``exponential``, or the
        callables do not fit the program.
    """

    program: str = "constant"
    rate_constant: float = 0.0
    lengths_m: Callable | None = None
    rates_m: Callable | None = None

    PROGRAMS = ("constant", "exponential", "function")

    def __post_init__(self):
        if self.program not in self.PROGRAMS:
            raise ConfigurationError(
                f"reel.program must be one of {', '.join(self.PROGRAMS)}, got {self.program!r}"
            )
        k = _check("reel", "reel", "rate_constant", self.rate_constant)
        object.__setattr__(self, "rate_constant", k)
        if self.program != "exponential" and k != 0.0:
            raise ConfigurationError(
                f"reel.rate_constant={k!r} has no effect with program={self.program!r}; "
                "use program='exponential' or leave rate_constant at 0"
            )
        if self.program == "function":
            if not callable(self.lengths_m):
                raise ConfigurationError(
                    "reel.lengths_m must be a callable theta -> lengths [m] for program='function'"
                )
        elif self.lengths_m is not None or self.rates_m is not None:
            raise ConfigurationError(
                f"reel.lengths_m / reel.rates_m are only used with program='function', "
                f"not {self.program!r}"
            )


@dataclass(frozen=True)
class InitialState:
    """Initial state at ``theta = 0``.

    Parameters
    ----------
    alpha_rad, gamma_rad : float, optional
        Pitch and roll [rad] as defined by the paper's Eq. (1); default 0.
    alpha_dtheta, gamma_dtheta : float, optional
        d(alpha)/d(theta), d(gamma)/d(theta), in units of the orbital rate; default 0.
    length_m : float or "equilibrium", optional
        Distance ``L`` of the subsatellite from the orbiter's centre of mass [m], or
        ``"equilibrium"`` (the default): the static stretch, where the tether forces balance the
        gravity-gradient force along the line of sight at the initial attitude
        (:func:`~tethercontrol.equilibrium_length_m`; the paper does not state ``L``).
    length_rate_m_s : float, optional
        dL/dt [m/s]; default 0.

    Raises
    ------
    ConfigurationError
        If a value is out of its range (:mod:`tethercontrol.problem.case_keys`), or
        ``length_m`` is a string other than ``"equilibrium"``.
    """

    alpha_rad: float = 0.0
    gamma_rad: float = 0.0
    alpha_dtheta: float = 0.0
    gamma_dtheta: float = 0.0
    length_m: float | str = "equilibrium"
    length_rate_m_s: float = 0.0

    def __post_init__(self):
        for name in ("alpha_rad", "gamma_rad", "alpha_dtheta", "gamma_dtheta", "length_rate_m_s"):
            object.__setattr__(self, name, _check("initial", "initial", name, getattr(self, name)))
        if isinstance(self.length_m, str):
            if self.length_m != "equilibrium":
                raise ConfigurationError(
                    f"initial.length_m must be a length in m or 'equilibrium', got {self.length_m!r}"
                )
        else:
            object.__setattr__(self, "length_m",
                               _check("initial", "initial", "length_m", self.length_m))


def _of_tethers(items, cls, field_name: str, key: str, n: int) -> tuple:
    """``items`` as a tuple of ``cls`` objects (winches, faults), each naming a tether of the
    ``n`` the case has; the errors name ``field_name`` and ``key.tether``."""
    items = tuple(items)
    for x in items:
        if not isinstance(x, cls):
            raise ConfigurationError(f"{field_name} must be {cls.__name__} objects, got "
                                     f"{type(x).__name__}")
        if x.tether > n:
            raise ConfigurationError(f"{key}.tether must be in [1, {n}] (the case's tethers), "
                                     f"got {x.tether}")
    return items


@dataclass(frozen=True)
class System:
    """A complete case: orbit, subsatellite, tethers, reel program and initial state.

    Parameters
    ----------
    orbit : Orbit
        The orbiter's circular orbit.
    subsatellite : Subsatellite
        The point-mass subsatellite.
    tethers : sequence of Tether
        One or more tethers (kept as a tuple), numbered from 1 in that order.
    reel : Reel, optional
        The program of the unstretched lengths; default ``Reel()``, constant lengths.
    initial : InitialState, optional
        The state at ``theta = 0``; default ``InitialState()``, at rest at the static length.
    name : str, optional
        The case's name, shown in messages, titles and reports (default ``"custom"``; a preset
        or case file gives its own).
    faults : sequence of Fault, optional
        What fails during a run, and when (:mod:`tethercontrol.problem.faults`); default none.
    atmosphere : Atmosphere, optional
        The air (:mod:`tethercontrol.problem.atmosphere`); default ``Atmosphere()``, none.
    winches : sequence of Winch, optional
        The tethers' winches (:mod:`tethercontrol.problem.winches`), at most one a tether;
        default none (every tether reeled at the rate its actuator delivers).

    Raises
    ------
    ConfigurationError
        If there is no tether, an entry of ``tethers`` is not a :class:`Tether`, a numeric
        ``initial.length_m`` is not beyond every attachment point and within twice the longest
        tether, a ``function`` reel program lacks ``rates_m`` while a tether has damping, or a
        fault names a tether the case does not have.
    """

    orbit: Orbit
    subsatellite: Subsatellite
    tethers: tuple[Tether, ...]
    reel: Reel = Reel()
    initial: InitialState = InitialState()
    name: str = "custom"
    faults: tuple = ()
    atmosphere: Atmosphere = Atmosphere()
    winches: tuple = ()

    def __post_init__(self):
        n = len(tuple(self.tethers))
        winches = _of_tethers(self.winches, Winch, "winches", "winch", n)
        check_winch_tethers(winches, tuple(self.tethers))
        reeled = [t for w in winches for t in w.tethers]
        twice = sorted({t for t in reeled if reeled.count(t) > 1})
        if twice:
            raise ConfigurationError(f"winch.tether, winch.shared_with: tether {twice[0]} is on "
                                     "two winches (at most one each)")
        object.__setattr__(self, "winches", winches)
        if not isinstance(self.atmosphere, Atmosphere):
            raise ConfigurationError(f"atmosphere must be an Atmosphere, got "
                                     f"{type(self.atmosphere).__name__}")
        faults = _of_tethers(self.faults, Fault, "faults", "fault", len(tuple(self.tethers)))
        object.__setattr__(self, "faults", faults)
        tethers = tuple(self.tethers)
        if len(tethers) < 1:
            raise ConfigurationError("a system needs at least one [[tether]], got 0")
        for t in tethers:
            if not isinstance(t, Tether):
                raise ConfigurationError(f"tethers must be Tether objects, got {type(t).__name__}")
        object.__setattr__(self, "tethers", tethers)
        self._check_length(tethers)
        if self.reel.program == "function" and self.reel.rates_m is None:
            if any(t.damping_s > 0 for t in tethers):
                raise ConfigurationError(
                    "reel.rates_m is required with program='function' when a tether has damping_s > 0"
                )

    def _check_length(self, tethers):
        """A numeric initial distance must lie beyond the attachment points and within twice the
        longest tether (farther, every tether would be stretched past any material)."""
        length = self.initial.length_m
        if isinstance(length, str):
            return
        reach = max(math.sqrt(sum(v * v for v in t.attachment_m)) for t in tethers)
        longest = max(t.length_m for t in tethers)
        if not reach < length <= 2.0 * longest:
            raise ConfigurationError(
                f"initial.length_m must be in ({reach:g}, {2.0 * longest:g}] m (beyond the "
                f"attachment points, within twice the longest tether), got {length!r}")

    @property
    def n_tethers(self) -> int:
        """Number of tethers ``N``."""
        return len(self.tethers)

    @property
    def has_mass(self) -> bool:
        """True if a tether has mass (the bead model, :mod:`tethercontrol.model.beads`)."""
        return any(t.density_kg_m3 > 0.0 for t in self.tethers)

    def without_mass(self) -> System:
        """This case with massless tethers: the model the designs are built on.

        Returns
        -------
        System
            A copy whose tethers have ``density_kg_m3 = 0`` and no beads; everything else is
            unchanged.
        """
        return replace(self, tethers=tuple(replace(t, density_kg_m3=0.0, beads=None)
                                           for t in self.tethers))

    @property
    def scaling(self) -> Scaling:
        """The nondimensionalization of this system (see :mod:`tethercontrol.problem.scaling`)."""
        return Scaling(
            length_ref_m=max(t.length_m for t in self.tethers),
            orbital_rate_rad_s=self.orbit.rate_rad_s,
            mass_kg=self.subsatellite.mass_kg,
        )

    def replace(self, **changes) -> System:
        """A copy with fields replaced (validated again).

        Parameters
        ----------
        **changes
            New values of fields, by name (``orbit``, ``subsatellite``, ``tethers``, ``reel``,
            ``initial``, ``name``, ``faults``).

        Returns
        -------
        System
            The copy, validated as a new :class:`System` is.

        Raises
        ------
        ConfigurationError
            If a name is not a field (the message lists the fields), or the new system is
            invalid.
        """
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise ConfigurationError(f"System has no field {', '.join(unknown)}; its fields: "
                                     f"{', '.join(f.name for f in fields(self))}")
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """Parameters as a JSON-ready dict in SI, in the case-file layout.

        Returns
        -------
        dict
            Sections ``orbit``, ``subsatellite``, ``tether`` (a list, one table per tether),
            ``reel`` and ``initial``, ``fault`` (a list) where the case has faults, and
            ``atmosphere`` with the drag keys where it has air, keyed as in a case file. It loads back with
            :func:`tethercontrol.problem.casefile.system_from_dict` (except a ``function`` reel
            program, which is Python code); the case's ``name`` and the tethers' labels are not
            part of it.
        """
        d = {
            "orbit": ({"altitude_m": self.orbit.altitude_m} if self.orbit.altitude_m is not None
                      else {"rate_rad_s": self.orbit.rate_rad_s})
                     | ({"eccentricity": self.orbit.eccentricity,
                         "true_anomaly_rad": self.orbit.true_anomaly_rad}
                        if self.orbit.eccentricity != 0.0 or self.orbit.true_anomaly_rad != 0.0
                        else {})
                     | ({"inclination_rad": self.orbit.inclination_rad}
                        if self.orbit.inclination_rad is not None else {})
                     | ({"argument_of_perigee_rad": self.orbit.argument_of_perigee_rad}
                        if self.orbit.argument_of_perigee_rad != 0.0 else {}),
            "subsatellite": {"mass_kg": self.subsatellite.mass_kg}
                            | ({"drag_area_m2": self.subsatellite.drag_area_m2,
                                "drag_coefficient": self.subsatellite.drag_coefficient}
                               if self.atmosphere.on else {}),
            "tether": [],
            "reel": {"program": self.reel.program},
            "initial": {
                "alpha_rad": self.initial.alpha_rad,
                "gamma_rad": self.initial.gamma_rad,
                "alpha_dtheta": self.initial.alpha_dtheta,
                "gamma_dtheta": self.initial.gamma_dtheta,
                "length_m": self.initial.length_m,
                "length_rate_m_s": self.initial.length_rate_m_s,
            },
        }
        if self.reel.program == "exponential":
            d["reel"]["rate_constant"] = self.reel.rate_constant
        for t in self.tethers:
            td = {"attachment_m": list(t.attachment_m), "length_m": t.length_m}
            if t.ea_n is not None:
                td["ea_n"] = t.ea_n
            else:
                td["youngs_modulus_pa"] = t.youngs_modulus_pa
                td["diameter_m"] = t.diameter_m
                td["area_factor"] = t.area_factor
            td["damping_s"] = t.damping_s
            td["breaking_strain"] = t.breaking_strain
            if t.on_break != "stop":
                td["on_break"] = t.on_break
            if t.density_kg_m3 > 0.0:
                td["density_kg_m3"] = t.density_kg_m3
                td["beads"] = t.beads
            if self.atmosphere.on:
                td["drag_coefficient"] = t.drag_coefficient
            d["tether"].append(td)
        if self.atmosphere.on:
            d["atmosphere"] = self.atmosphere.to_dict()
        if self.winches:
            d["winch"] = [w.to_dict() for w in self.winches]
        if self.faults:
            d["fault"] = [{k: v for k, v in (("kind", f.kind), ("tether", f.tether),
                                             ("at_orbits", f.at_orbits),
                                             ("at_time_s", f.at_time_s)) if v is not None}
                          for f in self.faults]
        return d
