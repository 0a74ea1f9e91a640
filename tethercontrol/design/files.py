"""Design files: the one reader of controller and estimator designs (TOML).

The shipped designs are in the top-level ``controllers/`` folder (installed as
``tethercontrol.controllers``) and are found by name; any other file by its path. Every key is
read through the tables of :mod:`tethercontrol.design.keys` (units, defaults, ranges, meaning;
the documentation's file-format page shows them): unknown keys, missing keys and values out of
range are :class:`~tethercontrol.errors.ConfigurationError` s that name the key, the value and
what is allowed.

A controller design is ``description``, ``law``, ``sample_period_s``, an ``[actuator]`` table
(by its ``kind``) and a ``[parameters]`` table (by the law; the laws are described in
:mod:`tethercontrol.design.laws`). An estimator design is ``description``, ``estimator``,
``state`` and the tables ``[sensors]``, ``[noise]``, ``[initial]``, ``[gating]``, with
``[sigma_points]`` for the ``ukf``, an optional ``[fading]`` for the ``ekf``, an optional
``[isolation]`` (the watch for faulty sensors; on by default) and any number of ``[[fault]]``
tables (the sensors' faults, :class:`~tethercontrol.problem.faults.SensorFault`).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources

from ..errors import ConfigurationError
from ..problem.casefile import read_named_toml
from ..problem.faults import sensor_fault_from_table
from ..problem.keys import read_table
from .keys import (
    ACTUATOR_KEYS,
    DESIGN_KEYS,
    ESTIMATOR_KEYS,
    FADING_KEYS,
    ISOLATION_KEYS,
    LAW_ACTUATOR,
    LAW_KEYS,
    PROGRAM_LAWS,
    SIGMA_POINT_KEYS,
    UKF_GATING_KEYS,
)

__all__ = [
    "number",
    "Actuator",
    "Design",
    "designs",
    "load_design",
    "actuator_from_dict",
    "design_from_dict",
    "EstimatorDesign",
    "estimator_designs",
    "load_estimator",
    "estimator_from_dict",
]

ACTUATORS = tuple(ACTUATOR_KEYS)
STATES = ESTIMATOR_KEYS[""][2].choices
ESTIMATORS = ESTIMATOR_KEYS[""][1].choices
#: gating keys of the EKF alone, and what the ukf's design holds for them internally (unused)
_EKF_ONLY_GATING = {"gate_probability": 0.9999, "iterations": 1}


def number(where, key, value, minimum=None, strict=False, maximum=None):
    """``value`` as a float, checked: a finite number (not a bool), ``>= minimum`` (``>`` if
    ``strict``) and ``< maximum`` where given. The error names ``where.key`` and the value."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigurationError(f"{where}.{key} must be a finite number, got {value!r}")
    v = float(value)
    if minimum is not None and (v < minimum or (strict and v == minimum)):
        raise ConfigurationError(f"{where}.{key} must be {'>' if strict else '>='} {minimum:g}, "
                                 f"got {v!r}")
    if maximum is not None and v >= maximum:
        raise ConfigurationError(f"{where}.{key} must be < {maximum:g}, got {v!r}")
    return v


def _shipped(kind_key):
    """Shipped designs holding ``kind_key`` (``law`` or ``estimator``): ``{name: description}``."""
    out = {}
    for entry in sorted(_designs_dir().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            keys, description = _outline(entry.read_text(encoding="utf-8"))
            if kind_key in keys:
                out[entry.name[:-5]] = description
    return out


#: a shipped file's text -> its top-level keys and description (every run that names a shipped
#: design lists them all, so each is parsed once, not at every run)
_OUTLINES: dict[str, tuple[frozenset, str]] = {}


def _outline(text):
    """The top-level keys and the description of a design file's ``text``, parsed once."""
    if text not in _OUTLINES:
        data = tomllib.loads(text)
        _OUTLINES[text] = frozenset(data), data.get("description", "")
    return _OUTLINES[text]


@dataclass(frozen=True)
class Actuator:
    """Actuator limits of a design, SI.

    ``kind="tension"``: ideal tension servo, delivered tension in ``[0, tension_max_n]`` through a
    first-order lag ``lag_s`` (0: none). ``kind="reel-rate"``: commanded ``dL0/dt`` limited to
    ``+-reel_rate_max_m_s`` and reached at no more than ``reel_accel_max_m_s2``.
    """

    kind: str
    tension_max_n: float = math.inf
    lag_s: float = 0.0
    reel_rate_max_m_s: float = math.inf
    reel_accel_max_m_s2: float = math.inf


@dataclass(frozen=True)
class Design:
    """A controller design as read from its TOML file (validated)."""

    name: str
    law: str
    sample_period_s: float
    actuator: Actuator
    params: dict = field(default_factory=dict)
    description: str = ""


def _designs_dir():
    return resources.files("tethercontrol.controllers")


def designs() -> dict[str, str]:
    """The shipped controller designs.

    Returns
    -------
    dict of str to str
        ``{name: one-line description}``, sorted by name; each name loads with
        :func:`load_design` or runs as ``simulate(..., controller=name)``.
    """
    return _shipped("law")


def load_design(name_or_path) -> Design:
    """A shipped controller design by name (``onoff``, ...) or a design file by path.

    Parameters
    ----------
    name_or_path : str or path-like
        A shipped design's name (see :func:`designs`) or the path of a TOML design file. It is
        taken as a path if it names a file or ends in ``.toml``.

    Returns
    -------
    Design
        The validated design, named after the shipped design or the file's stem; bind it to a
        case with :func:`~tethercontrol.bind_design`.

    Raises
    ------
    ConfigurationError
        If the name is not a shipped design, the file is missing, not UTF-8 or not valid TOML,
        or a key is unknown or missing, or a value out of range (the message names the key).
    """
    data, name = read_named_toml(name_or_path, _designs_dir(), designs(), "controller")
    return design_from_dict(data, name)


def actuator_from_dict(act) -> Actuator:
    """Validate an ``[actuator]`` table (a design file's, or ``simulate(actuator=...)``)."""
    if not isinstance(act, dict) or "kind" not in act:
        raise ConfigurationError("[actuator] needs kind = \"tension\" or \"reel-rate\"")
    kind = act["kind"]
    if kind not in ACTUATORS:
        raise ConfigurationError(f"actuator.kind must be 'tension' or 'reel-rate', got {kind!r}")
    values = read_table("actuator", act, ACTUATOR_KEYS[kind])
    return Actuator(**values)


def _top(data: dict, keys, tables: tuple, what: str, name: str) -> dict:
    """The top-level keys of a design file, read against ``keys``; ``tables`` may also be
    there."""
    names = [k.name for k in keys]
    for key in data:
        if key not in names and key not in tables:
            raise ConfigurationError(f"unknown key {key!r} in {what} {name!r}; allowed: "
                                     f"{', '.join(names + list(tables))}")
    return read_table(what, {k: v for k, v in data.items() if k in names}, keys)


def design_from_dict(data: dict, name: str = "custom") -> Design:
    """Validate parsed design data; unknown keys, bad values and missing keys are errors."""
    for key in ("law", "sample_period_s", "actuator", "parameters"):
        if key not in data:
            raise ConfigurationError(f"design {name!r} needs {key!r}")
    top = _top(data, DESIGN_KEYS, ("actuator", "parameters"), "design", name)
    law, period = top["law"], top["sample_period_s"]
    act = data["actuator"]
    if isinstance(act, dict) and act.get("kind") in ACTUATORS and act["kind"] != LAW_ACTUATOR[law]:
        raise ConfigurationError(f"law {law!r} drives {LAW_ACTUATOR[law]} actuators, not "
                                 f"{act['kind']!r}")
    actuator = actuator_from_dict(act)
    if period == 0.0:
        _check_continuous(law, actuator)
    if not isinstance(data["parameters"], dict):
        raise ConfigurationError("[parameters] must be a table")
    params = read_table("parameters", data["parameters"], LAW_KEYS[law])
    if law == "rate-damping":
        params.setdefault("roll_damping_ratio", params["pitch_damping_ratio"])
    return Design(name=name, law=law, sample_period_s=period, actuator=actuator, params=params,
                  description=top["description"])


def _check_continuous(law: str, actuator: Actuator) -> None:
    """A continuous-time law (period 0) is evaluated inside the right-hand side: no switching
    state, no per-sample schedule, no actuator state."""
    if law in PROGRAM_LAWS:
        raise ConfigurationError(f"law {law!r} needs sample_period_s > 0: it is a per-sample law "
                                 "(its gains are looked up at each sample)")
    if law == "onoff":
        raise ConfigurationError("law 'onoff' needs sample_period_s > 0: its hysteresis and "
                                 "dwell are a switching state between samples")
    if actuator.lag_s > 0 or math.isfinite(actuator.reel_accel_max_m_s2):
        raise ConfigurationError(
            "a continuous-time law (sample_period_s = 0) cannot model an actuator lag or an "
            "acceleration limit: set lag_s = 0 or reel_accel_max_m_s2 = inf")


#: the tables of an estimator file, in order
_SECTIONS = ("sensors", "noise", "initial", "gating")


@dataclass(frozen=True)
class EstimatorDesign:
    """An estimator design as read from its TOML file (validated), SI."""

    name: str
    state: str
    sensors: dict
    noise: dict
    initial: dict
    gating: dict
    description: str = ""
    kind: str = "ekf"
    sigma_points: dict | None = None
    #: ``[fading]``: ``memory_samples``, ``threshold``, ``max_factor``; None: no inflation
    fading: dict | None = None
    #: ``[isolation]``: ``enabled``, ``window_samples``, ``false_alarm_probability``
    isolation: dict = field(default_factory=lambda: read_table("isolation", {}, ISOLATION_KEYS))
    #: the sensors' faults (``[[fault]]``, or ``--fault`` on the command line)
    faults: tuple = ()

    @property
    def sensor_period_s(self) -> float:
        return 1.0 / self.sensors["rate_hz"]


def estimator_designs() -> dict[str, str]:
    """The shipped estimator designs.

    Returns
    -------
    dict of str to str
        ``{name: one-line description}``, sorted by name; each name loads with
        :func:`load_estimator` or runs as ``simulate(..., estimator=name)``.
    """
    return _shipped("estimator")


def load_estimator(name_or_path) -> EstimatorDesign:
    """A shipped estimator design by name (``ekf``, ...) or an estimator file by path.

    Parameters
    ----------
    name_or_path : str or path-like
        A shipped estimator's name (see :func:`estimator_designs`) or the path of a TOML
        estimator file. It is taken as a path if it names a file or ends in ``.toml``.

    Returns
    -------
    EstimatorDesign
        The validated estimator design (SI), named after the shipped design or the file's
        stem.

    Raises
    ------
    ConfigurationError
        If the name is not a shipped estimator, the file is missing, not UTF-8 or not valid
        TOML, or a key is unknown or missing, a table is missing, or a value out of range (the
        message names the key).
    """
    data, name = read_named_toml(name_or_path, _designs_dir(),
                                 estimator_designs(), "estimator")
    return estimator_from_dict(data, name)


def estimator_from_dict(data: dict, name: str = "custom") -> EstimatorDesign:
    """Validate parsed estimator data; unknown keys, bad values and missing keys are errors."""
    top = _top(data, ESTIMATOR_KEYS[""], (*_SECTIONS, "sigma_points", "fading", "isolation",
                                          "fault"), "estimator", name)
    kind, state = top["estimator"], top["state"]
    if kind == "ukf" and state != "spherical":
        raise ConfigurationError(f"the ukf estimator runs on state = \"spherical\" only, got {state!r}")
    clean = {}
    for sec in _SECTIONS:
        if not isinstance(data.get(sec), dict):
            raise ConfigurationError(f"estimator {name!r} needs a [{sec}] table")
        if sec == "gating" and kind == "ukf":
            clean[sec] = _ukf_gating(data[sec])
        else:
            clean[sec] = read_table(sec, data[sec], ESTIMATOR_KEYS[sec])
    return EstimatorDesign(name=name, state=state, sensors=clean["sensors"], noise=clean["noise"],
                           initial=clean["initial"], gating=clean["gating"],
                           description=top["description"], kind=kind,
                           sigma_points=_sigma_points(data, kind),
                           fading=_fading(data, kind), isolation=_isolation(data),
                           faults=_faults(data))


def _isolation(data) -> dict:
    """The optional ``[isolation]`` table, its defaults filled in."""
    table = data.get("isolation", {})
    if not isinstance(table, dict):
        raise ConfigurationError("[isolation] must be a table")
    return read_table("isolation", table, ISOLATION_KEYS)


def _faults(data) -> tuple:
    """The sensors' ``[[fault]]`` tables."""
    tables = data.get("fault", [])
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise ConfigurationError("[[fault]] must be tables (write [[fault]], not [fault])")
    return tuple(sensor_fault_from_table(t, i) for i, t in enumerate(tables, start=1))


def _ukf_gating(table: dict) -> dict:
    """The ukf's ``[gating]``: it gates no reading, so the EKF's gate keys are refused."""
    unused = [k for k in table if k in _EKF_ONLY_GATING]
    if unused:
        raise ConfigurationError(f"gating.{', gating.'.join(unused)} is for the ekf only (the "
                                 "ukf gates no reading); the ukf allows "
                                 "gating.divergence_window and gating.update")
    return {**_EKF_ONLY_GATING, **read_table("gating", table, UKF_GATING_KEYS)}


def _fading(data, kind) -> dict | None:
    """The EKF's optional ``[fading]`` table (all three keys), validated; None without one."""
    table = data.get("fading")
    if table is None:
        return None
    if kind != "ekf":
        raise ConfigurationError(f"[fading] is for the ekf (it inflates the EKF's prior), got "
                                 f"estimator = {kind!r}")
    return read_table("fading", table, FADING_KEYS)


def _sigma_points(data, kind) -> dict | None:
    """The ``[sigma_points]`` table of a ``ukf`` (Merwe's scaled points); ``None`` for the EKF,
    which must not have one."""
    table = data.get("sigma_points")
    if kind != "ukf":
        if table is not None:
            raise ConfigurationError("[sigma_points] is for estimator = \"ukf\" only")
        return None
    if not isinstance(table, dict):
        raise ConfigurationError("estimator \"ukf\" needs a [sigma_points] table with alpha, beta "
                                 "and kappa")
    return read_table("sigma_points", table, SIGMA_POINT_KEYS)
