"""Case files (TOML), ``--set`` overrides and the shipped presets.

A case file has exactly these sections (unknown sections and keys are errors)::

    description = "one line shown by `tethercontrol cases`"   # optional
    [orbit]         rate_rad_s = ...   or   altitude_m = ...; eccentricity, true_anomaly_rad
    [subsatellite]  mass_kg = ...
    [[tether]]      attachment_m = [a, b, c], length_m, youngs_modulus_pa + diameter_m (or ea_n),
                    area_factor (default 1), damping_s (default 0), breaking_strain
                    (default 0.01, steel), density_kg_m3 (default 0: massless), beads
                    (default 8 with mass)                                -- one table per tether
    [reel]          program = "constant" | "exponential", rate_constant (K of Eq. 17)
    [initial]       alpha_rad, gamma_rad, alpha_dtheta, gamma_dtheta,
                    length_m (number or "equilibrium"), length_rate_m_s
    [[fault]]       kind = "tether-cut", tether, at_orbits (or at_time_s)  -- optional, any number
    [atmosphere]    model = "none" | "exponential" | "nrlmsis", its keys, corotating -- optional
    [[winch]]       tether, drum_radius_m, inertia_kg_m2, ... -- optional, one per winch

Every section but ``[[fault]]`` and ``[atmosphere]`` is required (with at least one
``[[tether]]``); keys inside ``[reel]`` and ``[initial]`` have defaults (constant lengths; rest at
the static equilibrium length).
"""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from pathlib import Path

from ..errors import ConfigurationError
from .case_keys import CASE_KEYS
from .faults import fault_from_table
from .parameters import Atmosphere, InitialState, Orbit, Reel, Subsatellite, System, Tether
from .winches import winch_from_table

__all__ = [
    "cases",
    "system_from_dict",
    "apply_overrides",
    "read_named_toml",
    "read_case_data",
    "load_case",
    "case",
]

#: the optional single tables (``--set`` may add one to a case that has none)
OPTIONAL_TABLES = ("atmosphere",)
SECTIONS = tuple(s for s in CASE_KEYS if s not in OPTIONAL_TABLES and s != "winch")
#: the key names allowed in each section, from the one table in :mod:`.keys`
KEYS = {section: tuple(k.name for k in CASE_KEYS[section]) for section in CASE_KEYS}
TOP_LEVEL_KEYS = ("description",)
#: optional arrays of tables (:mod:`tethercontrol.problem.faults`)
OPTIONAL_SECTIONS = ("fault", "winch")


def _presets_dir():
    return resources.files("tethercontrol.problem") / "presets"


def cases() -> dict[str, str]:
    """The preset cases shipped with the package.

    Returns
    -------
    dict of str to str
        ``{name: one-line description}``, sorted by name; each name loads with :func:`case`.
    """
    out = {}
    for entry in sorted(_presets_dir().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            out[entry.name[:-5]] = data.get("description", "")
    return out


def _check_keys(where: str, table, allowed) -> None:
    if not isinstance(table, dict):
        raise ConfigurationError(f"[{where}] must be a table of keys, got {table!r}")
    for key in table:
        if key not in allowed:
            raise ConfigurationError(
                f"unknown key {where}.{key}; allowed: {', '.join(allowed)}"
            )


def check_description(data: dict, kind: str) -> str:
    """The file's optional top-level ``description``: a string of one line (``""`` without
    one)."""
    desc = data.get("description", "")
    if not isinstance(desc, str) or "\n" in desc:
        raise ConfigurationError(f"{kind} description must be a one-line string, got {desc!r}")
    return desc


def system_from_dict(data: dict, name: str = "custom") -> System:
    """Build and validate a :class:`System` from a parsed case file."""
    check_description(data, "case")
    for key in data:
        if (key not in SECTIONS and key not in TOP_LEVEL_KEYS and key not in OPTIONAL_SECTIONS
                and key not in OPTIONAL_TABLES):
            raise ConfigurationError(
                f"unknown section or key {key!r}; allowed sections: {', '.join(SECTIONS)}, "
                f"optional [atmosphere], [[winch]] and [[fault]] (and top-level 'description')"
            )
    for sec in SECTIONS:
        if sec not in data:
            raise ConfigurationError(f"case {name!r} has no [{'[tether]' if sec == 'tether' else sec}] "
                                     f"section; all of {', '.join(SECTIONS)} are required")
    orbit = data["orbit"]
    _check_keys("orbit", orbit, KEYS["orbit"])
    if ("rate_rad_s" in orbit) == ("altitude_m" in orbit):
        raise ConfigurationError("[orbit] needs exactly one of rate_rad_s or altitude_m")
    shape = {k: orbit[k] for k in ("eccentricity", "true_anomaly_rad", "inclination_rad",
                                   "argument_of_perigee_rad") if k in orbit}
    orbit_obj = (
        Orbit(rate_rad_s=orbit["rate_rad_s"], **shape) if "rate_rad_s" in orbit
        else Orbit.from_altitude(orbit["altitude_m"], **shape)
    )
    sub = data["subsatellite"]
    _check_keys("subsatellite", sub, KEYS["subsatellite"])
    if "mass_kg" not in sub:
        raise ConfigurationError("[subsatellite] needs mass_kg")
    tethers_data = data["tether"]
    if not isinstance(tethers_data, list) or not tethers_data:
        raise ConfigurationError("[[tether]] must be one or more tables (write [[tether]], not [tether])")
    tethers = []
    for j, td in enumerate(tethers_data, start=1):
        _check_keys(f"tether.{j}", td, KEYS["tether"])
        for req in ("attachment_m", "length_m"):
            if req not in td:
                raise ConfigurationError(f"tether.{j} needs {req}")
        tethers.append(Tether(**td, label=f"tether.{j}"))
    reel = data["reel"]
    _check_keys("reel", reel, KEYS["reel"])
    if reel.get("program") == "function":
        raise ConfigurationError(
            "reel.program='function' needs a Python callable; use the Python API (tethercontrol.Reel)"
        )
    ini = data["initial"]
    _check_keys("initial", ini, KEYS["initial"])
    winches_data = data.get("winch", [])
    if not isinstance(winches_data, list):
        raise ConfigurationError("[[winch]] must be tables (write [[winch]], not [winch])")
    atm = data.get("atmosphere", {})
    _check_keys("atmosphere", atm, KEYS["atmosphere"])
    faults_data = data.get("fault", [])
    if not isinstance(faults_data, list):
        raise ConfigurationError("[[fault]] must be tables (write [[fault]], not [fault])")
    return System(
        orbit=orbit_obj,
        subsatellite=Subsatellite(**sub),
        tethers=tuple(tethers),
        reel=Reel(**reel),
        initial=InitialState(**ini),
        name=name,
        faults=tuple(fault_from_table(t, i) for i, t in enumerate(faults_data, start=1)),
        atmosphere=Atmosphere(**atm),
        winches=tuple(winch_from_table(t, i) for i, t in enumerate(winches_data, start=1)),
    )


def _parse_value(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word such as exponential or equilibrium


def apply_overrides(data: dict, overrides) -> dict:
    """Apply ``section.key=value`` overrides to parsed case data (returns a new dict).

    ``tether.key=value`` sets the key on every tether, ``tether.N.key=value`` on tether N
    (counting from 1). Values are parsed as TOML values (``300``, ``[0, 0, 5]``,
    ``"equilibrium"``); a bare word is taken as a string.
    """
    data = copy.deepcopy(data)
    if isinstance(overrides, str) or not isinstance(overrides, list | tuple | type(None)):
        raise ConfigurationError(f"overrides must be a list of 'section.key=value' strings, got "
                                 f"{type(overrides).__name__} {overrides!r}"[:200])
    for item in overrides or ():
        if not isinstance(item, str) or "=" not in item:
            raise ConfigurationError(f"--set expects section.key=value, got {item!r}")
        lhs, _, rhs = item.partition("=")
        parts = lhs.strip().split(".")
        value = _parse_value(rhs.strip())
        section = parts[0]
        if section not in SECTIONS and section not in OPTIONAL_TABLES:
            raise ConfigurationError(
                f"--set {item!r}: unknown section {section!r}; allowed: "
                f"{', '.join(SECTIONS + OPTIONAL_TABLES)}"
            )
        if section == "tether":
            tethers = data.get("tether", [])
            if len(parts) == 2:
                targets = list(range(len(tethers)))
                key = parts[1]
            elif len(parts) == 3 and parts[1].isdigit():
                idx = int(parts[1])
                if not 1 <= idx <= len(tethers):
                    raise ConfigurationError(
                        f"--set {item!r}: tether {idx} does not exist; this case has tethers "
                        f"1..{len(tethers)}"
                    )
                targets = [idx - 1]
                key = parts[2]
            else:
                raise ConfigurationError(
                    f"--set {item!r}: use tether.key=value or tether.N.key=value"
                )
            if key not in KEYS["tether"]:
                raise ConfigurationError(
                    f"--set {item!r}: unknown key tether.{key}; allowed: {', '.join(KEYS['tether'])}"
                )
            for t in targets:
                tethers[t][key] = value
                # a material override replaces a direct stiffness and vice versa
                if key == "ea_n":
                    tethers[t].pop("youngs_modulus_pa", None)
                    tethers[t].pop("diameter_m", None)
                elif key in ("youngs_modulus_pa", "diameter_m"):
                    tethers[t].pop("ea_n", None)
        else:
            if len(parts) != 2:
                raise ConfigurationError(f"--set {item!r}: use {section}.key=value")
            key = parts[1]
            if key not in KEYS[section]:
                raise ConfigurationError(
                    f"--set {item!r}: unknown key {section}.{key}; allowed: "
                    f"{', '.join(KEYS[section])}"
                )
            table = data.setdefault(section, {})
            table[key] = value
            if section == "orbit" and key in ("rate_rad_s", "altitude_m"):  # (alternatives)
                table.pop("altitude_m" if key == "rate_rad_s" else "rate_rad_s", None)
    return data


def read_named_toml(name_or_path, folder, shipped: dict, kind: str) -> tuple[dict, str]:
    """Parsed TOML of a shipped file by name (in ``folder``, one of ``shipped``) or of a path.

    The argument is a path if it names a file or ends in ``.toml``; otherwise a shipped name (so a
    folder named like a preset, e.g. the output of an earlier run, does not hide it). Returns the
    data and the name (the file's stem for a path). ``kind`` names the thing in messages.
    """
    p = Path(str(name_or_path))
    if p.suffix == ".toml" or p.is_file():
        if p.is_dir():
            raise ConfigurationError(f"{kind} file {str(p)!r} is a directory, not a .toml file")
        if not p.is_file():
            raise ConfigurationError(f"{kind} file {str(p)!r} does not exist")
        try:
            text, name = p.read_text(encoding="utf-8"), p.stem
        except UnicodeDecodeError as err:
            raise ConfigurationError(
                f"{kind} file {str(p)!r} is not UTF-8 text (TOML files are UTF-8): byte "
                f"0x{err.object[err.start]:02x} at position {err.start}") from None
    else:
        if str(name_or_path) not in shipped:
            raise ConfigurationError(
                f"unknown {kind} {name_or_path!r}; shipped: {', '.join(shipped)} (or a path to a "
                f".toml file)")
        text, name = (folder / f"{name_or_path}.toml").read_text(encoding="utf-8"), str(name_or_path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigurationError(f"{kind} {name!r} is not valid TOML: {exc}") from None
    return data, name


def read_case_data(name_or_path) -> tuple[dict, str]:
    """Parsed TOML of a preset name or a file path, and the case's name."""
    return read_named_toml(name_or_path, _presets_dir(), cases(), "case")


def load_case(name_or_path, overrides=()) -> System:
    """A preset by name, or a case file by path, with optional ``section.key=value`` overrides.

    Parameters
    ----------
    name_or_path : str or path-like
        A preset name (see :func:`cases`) or the path of a TOML case file. It is taken as a
        path if it names a file or ends in ``.toml``.
    overrides : sequence of str, optional
        ``section.key=value`` strings applied to the file's data before it is validated (the
        command line's ``--set``); ``tether.key=value`` sets the key on every tether,
        ``tether.N.key=value`` on tether N (from 1). Values are read as TOML values; a bare
        word is a string. Default ``()``: none.

    Returns
    -------
    System
        The validated case, named after the preset or the file's stem.

    Raises
    ------
    ConfigurationError
        If the name is not a preset, the file is missing, not UTF-8 or not valid TOML, an
        override or the data has an unknown or missing section or key, or a value is invalid.
    """
    data, name = read_case_data(name_or_path)
    return system_from_dict(apply_overrides(data, overrides), name=name)


def case(name: str) -> System:
    """The preset system ``name``.

    Parameters
    ----------
    name : str
        A preset name, one of :func:`cases` (e.g. ``"paper-1km-two"``).

    Returns
    -------
    System
        The validated case, named ``name``.

    Raises
    ------
    ConfigurationError
        If ``name`` is not a preset; the message lists them.

    See Also
    --------
    load_case : a preset or a case file, with overrides.

    Examples
    --------
    >>> import tethercontrol as tc
    >>> system = tc.case("paper-1km-two")
    >>> system.n_tethers
    2
    """
    if name not in cases():
        raise ConfigurationError(f"unknown case {name!r}; presets: {', '.join(cases())}")
    return load_case(name)
