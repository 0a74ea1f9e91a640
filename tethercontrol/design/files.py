"""Design files: the one reader and validator of controller and estimator designs (TOML).

The shipped designs are in the top-level ``controllers/`` folder (installed as
``tethercontrol.controllers``) and are found by name; any other file by its path. Unknown keys,
missing keys and out-of-range values are :class:`~tethercontrol.errors.ConfigurationError` s that
name the key, the value and what is allowed.

Controller designs
------------------
A controller design::

    description = "one line"
    law = "onoff" | "rate-damping" | "lqr-tension" | "lqr-reel-rate" | "retrieval-lqr" | "rupp"
    sample_period_s = 1.0            # zero-order hold; 0: continuous-time law (see simulation)
    [actuator]
    kind = "tension" | "reel-rate"
    tension_max_n = 150.0            # tension servo: delivered tension in [0, tension_max_n]
    lag_s = 0.0                      # tension servo: first-order lag
    reel_rate_max_m_s = 1.0          # reel: |dL0/dt| limit
    reel_accel_max_m_s2 = 0.05       # reel: |d2L0/dt2| limit
    [parameters]                     # the law's own parameters (below)

The laws and their ``[parameters]`` are described in :mod:`tethercontrol.design.laws`.

Estimator designs
-----------------
An estimator design (``controllers/ekf.toml``)::

    description = "..."
    estimator = "ekf"
    state = "spherical"            # or "spherical+bias", "cartesian", "cartesian+bias"
    [sensors]
    rate_hz = 1.0
    tension_sigma_n = 0.01
    tension_bias_n = 0.0
    quantization_n = 0.0
    encoders = false
    encoder_sigma_m = 0.001
    [noise]                        # what the filter assumes
    measurement_sigma_n = 0.01     # tension reading noise (R); may differ from the sensors' own
    process_accel_psd = 1e-12      # (m/s^2)^2 / Hz: unmodelled acceleration, per axis
    bias_walk_psd = 1e-10          # N^2 / s, for the bias states
    [initial]                      # 1-sigma of the initial estimate; the error it starts with
    alpha_sigma_rad = 0.02
    alpha_dtheta_sigma = 0.05
    gamma_sigma_rad = 0.02
    gamma_dtheta_sigma = 0.05
    length_sigma_m = 1.0
    length_rate_sigma_m_s = 0.01
    bias_sigma_n = 0.01
    alpha_error_rad = 0.02         # the estimate starts this far from the truth
    alpha_dtheta_error = 0.05
    [gating]
    gate_probability = 0.9999
    divergence_window = 60
    update = "censored"            # or "linearized" (filterpy's update, the default), "iterated"
    iterations = 5                 # relinearizations of the iterated update (default 1)
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources

from ..errors import ConfigurationError
from ..problem.casefile import check_description, read_named_toml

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

LAWS = ("onoff", "rate-damping", "lqr-tension", "lqr-reel-rate", "retrieval-lqr", "rupp")
#: laws that follow the case's reel program (the others hold a fixed-length equilibrium)
PROGRAM_LAWS = ("retrieval-lqr", "rupp")
ACTUATORS = ("tension", "reel-rate")
_ACT_KEYS = {"tension": ("kind", "tension_max_n", "lag_s"),
             "reel-rate": ("kind", "reel_rate_max_m_s", "reel_accel_max_m_s2")}
_LAW_KEYS = {
    "onoff": ("hysteresis_dtheta", "min_dwell_s", "length_frequency", "length_damping_ratio"),
    "rate-damping": ("pitch_damping_ratio", "length_frequency", "length_damping_ratio"),
    "lqr-tension": ("max_alpha_rad", "max_gamma_rad", "max_length_fraction", "max_alpha_dtheta",
                    "max_gamma_dtheta", "max_length_rate_fraction", "max_tension_fraction"),
    "lqr-reel-rate": ("max_alpha_rad", "max_gamma_rad", "max_length_fraction", "max_alpha_dtheta",
                      "max_gamma_dtheta", "max_length_rate_fraction", "max_unstretched_fraction",
                      "max_tension_fraction", "max_reel_rate_fraction"),
    "rupp": ("length_frequency", "length_damping_ratio"),
    "retrieval-lqr": ("max_alpha_rad", "max_gamma_rad", "max_length_fraction", "max_alpha_dtheta",
                      "max_gamma_dtheta", "max_length_rate_fraction", "max_unstretched_fraction",
                      "max_tension_fraction", "max_reel_rate_fraction", "pitch_offset_rad",
                      "deployment_pitch_offset_rad", "start_ramp_s", "sharing_time_s",
                      "schedule_length_ratio",
                      "schedule_points"),
}
#: upper bounds (exclusive) of the parameters that have one: a pitch offset balances the most
#: Coriolis torque at pi/4
_LAW_MAXIMA = {"pitch_offset_rad": math.pi / 4, "deployment_pitch_offset_rad": math.pi / 4}
#: Bryson's-rule excursions (``max_*``, SI or fractions) accepted: their weights 1/max^2 then stay
#: within 32 decades, where the Riccati solvers keep their digits; angles also at most pi
BRYSON_RANGE = (1e-8, 1e8)
#: a sampled law's period [s]: at least 1 ms, below a day (and, bound to a case, below a tenth
#: of its orbital period: see :func:`tethercontrol.design.laws.bind_design`)
SAMPLE_PERIOD_RANGE_S = (1e-3, 86400.0)
#: parameters that may be left out, and what they then take (the name of another parameter)
_LAW_OPTIONAL = {"rate-damping": {"roll_damping_ratio": "pitch_damping_ratio"}}
_LAW_ACTUATOR = {"onoff": "tension", "rate-damping": "tension", "lqr-tension": "tension",
                 "lqr-reel-rate": "reel-rate", "retrieval-lqr": "reel-rate", "rupp": "tension"}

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
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            if kind_key in data:
                out[entry.name[:-5]] = data.get("description", "")
    return out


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
    """The shipped controller designs: ``{name: description}``."""
    return _shipped("law")


def load_design(name_or_path) -> Design:
    """A shipped design by name (``onoff``, ...) or a design file by path."""
    data, name = read_named_toml(name_or_path, _designs_dir(), designs(), "controller")
    return design_from_dict(data, name)


def actuator_from_dict(act) -> Actuator:
    """Validate an ``[actuator]`` table (a design file's, or ``simulate(actuator=...)``)."""
    if not isinstance(act, dict) or "kind" not in act:
        raise ConfigurationError("[actuator] needs kind = \"tension\" or \"reel-rate\"")
    kind = act["kind"]
    if kind not in ACTUATORS:
        raise ConfigurationError(f"actuator.kind must be 'tension' or 'reel-rate', got {kind!r}")
    for key in act:
        if key not in _ACT_KEYS[kind]:
            raise ConfigurationError(f"unknown key actuator.{key} for a {kind} actuator; allowed: "
                                     f"{', '.join(_ACT_KEYS[kind])}")
    for key in _ACT_KEYS[kind][1:]:
        if key not in act:
            raise ConfigurationError(f"actuator.{key} is required for a {kind} actuator")
    if kind == "tension":
        return Actuator(kind, tension_max_n=number("actuator", "tension_max_n",
                                                    act["tension_max_n"], 0.0, strict=True),
                        lag_s=number("actuator", "lag_s", act["lag_s"], 0.0))
    accel = act["reel_accel_max_m_s2"]
    if isinstance(accel, float) and math.isinf(accel) and accel > 0:
        accel_v = math.inf  # no acceleration limit (needed for a continuous-time law)
    else:
        accel_v = number("actuator", "reel_accel_max_m_s2", accel, 0.0, True)
    return Actuator(kind, reel_rate_max_m_s=number("actuator", "reel_rate_max_m_s",
                                                    act["reel_rate_max_m_s"], 0.0, True),
                    reel_accel_max_m_s2=accel_v)


def _check_schedule(params):
    """``schedule_points`` a whole number in [2, 200], ``schedule_length_ratio`` > 1."""
    pts = params["schedule_points"]
    if pts != int(pts) or not 2 <= pts <= 200:
        raise ConfigurationError(f"parameters.schedule_points must be a whole number from 2 to 200, "
                                 f"got {pts!r}")
    params["schedule_points"] = int(pts)
    if not params["schedule_length_ratio"] > 1.0:
        raise ConfigurationError("parameters.schedule_length_ratio must be > 1 (the schedule spans "
                                 "the initial length divided or multiplied by it), got "
                                 f"{params['schedule_length_ratio']!r}")


def design_from_dict(data: dict, name: str = "custom") -> Design:
    """Validate parsed design data; unknown keys, bad values and missing keys are errors."""
    top = ("description", "law", "sample_period_s", "actuator", "parameters")
    for key in data:
        if key not in top:
            raise ConfigurationError(f"unknown key {key!r} in design {name!r}; allowed: {', '.join(top)}")
    for key in ("law", "sample_period_s", "actuator", "parameters"):
        if key not in data:
            raise ConfigurationError(f"design {name!r} needs {key!r}")
    law = data["law"]
    if law not in LAWS:
        raise ConfigurationError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    period = number("design", "sample_period_s", data["sample_period_s"], 0.0,
                    maximum=SAMPLE_PERIOD_RANGE_S[1])
    if 0.0 < period < SAMPLE_PERIOD_RANGE_S[0]:
        raise ConfigurationError(f"design.sample_period_s must be 0 (a continuous-time law) or at "
                                 f"least {SAMPLE_PERIOD_RANGE_S[0]:g} s, got {period!r}")
    act = data["actuator"]
    if isinstance(act, dict) and act.get("kind") in ACTUATORS and act["kind"] != _LAW_ACTUATOR[law]:
        raise ConfigurationError(f"law {law!r} drives {_LAW_ACTUATOR[law]} actuators, not "
                                 f"{act['kind']!r}")
    actuator = actuator_from_dict(act)
    if period == 0.0 and law in PROGRAM_LAWS:
        raise ConfigurationError(f"law {law!r} needs sample_period_s > 0: it is a per-sample law "
                                 "(its gains are looked up at each sample)")
    if period == 0.0:
        # a continuous-time law is evaluated inside the right-hand side: no actuator state
        if law == "onoff":
            raise ConfigurationError("law 'onoff' needs sample_period_s > 0: its hysteresis and "
                                     "dwell are a switching state between samples")
        if actuator.lag_s > 0 or math.isfinite(actuator.reel_accel_max_m_s2):
            raise ConfigurationError(
                "a continuous-time law (sample_period_s = 0) cannot model an actuator lag or an "
                "acceleration limit: set lag_s = 0 or reel_accel_max_m_s2 = inf")
    params = data["parameters"]
    if not isinstance(params, dict):
        raise ConfigurationError("[parameters] must be a table")
    optional = _LAW_OPTIONAL.get(law, {})
    for key in params:
        if key not in _LAW_KEYS[law] and key not in optional:
            raise ConfigurationError(f"unknown key parameters.{key} for law {law!r}; allowed: "
                                     f"{', '.join(_LAW_KEYS[law] + tuple(optional))}")
    missing = [k for k in _LAW_KEYS[law] if k not in params]
    if missing:
        raise ConfigurationError(f"law {law!r} needs parameters.{', parameters.'.join(missing)}")
    clean = {}
    for key, value in params.items():
        nonneg = key in ("hysteresis_dtheta", "min_dwell_s")
        if key.startswith("max_"):  # Bryson's rule: weights 1/max^2 within 1e-16..1e16
            clean[key] = number("parameters", key, value, BRYSON_RANGE[0],
                                maximum=math.pi if key.endswith("_rad") else BRYSON_RANGE[1])
        else:
            clean[key] = number("parameters", key, value, 0.0, strict=not nonneg,
                                maximum=_LAW_MAXIMA.get(key))
    if law == "retrieval-lqr":
        _check_schedule(clean)
    for key, default in optional.items():
        clean.setdefault(key, clean[default])
    return Design(name=name, law=law, sample_period_s=period, actuator=actuator, params=clean,
                  description=check_description(data, "controller"))


_SECTIONS = {
    "sensors": ("rate_hz", "tension_sigma_n", "tension_bias_n", "quantization_n", "encoders",
                "encoder_sigma_m"),
    "noise": ("measurement_sigma_n", "process_accel_psd", "bias_walk_psd"),
    "initial": ("alpha_sigma_rad", "alpha_dtheta_sigma", "gamma_sigma_rad", "gamma_dtheta_sigma",
                "length_sigma_m", "length_rate_sigma_m_s", "bias_sigma_n", "alpha_error_rad",
                "alpha_dtheta_error", "roll", "gamma_error_rad", "gamma_dtheta_error"),
    "gating": ("gate_probability", "divergence_window", "update", "iterations"),
}
STATES = ("spherical", "spherical+bias", "cartesian", "cartesian+bias")
#: measurement updates: linearized (filterpy's), iterated (IEKF), censored (Tobit, elastic tethers)
UPDATES = ("linearized", "iterated", "censored")
#: estimator keys that may be left out, and their values then (files written before they existed)
_OPTIONAL = {"gating": {"update": "linearized", "iterations": 1},
             "initial": {"roll": "estimated", "gamma_error_rad": 0.0, "gamma_dtheta_error": 0.0}}
#: gating keys of the EKF alone, and what the ukf's design holds for them internally (unused)
_EKF_ONLY_GATING = {"gate_probability": 0.9999, "iterations": 1}
#: the ukf's updates: filterpy's (the readings through hx at the sigma points), or the censored
#: (Tobit) one on the sigma points' unclipped tensions; files without the key keep filterpy's
UKF_UPDATES = ("unscented", "censored")
#: how roll enters the filter: taken as known from its start, estimated from its prior, or
#: "auto": estimated when some attachment point is out of the orbital plane (roll observable).
#: Files without the key keep what they did before it existed: "estimated" from their priors
ROLL_MODES = ("auto", "known", "estimated")
#: the estimators: filterpy's extended and unscented Kalman filters
ESTIMATORS = ("ekf", "ukf")
#: the optional ``[fading]`` table of the EKF (innovation-driven inflation of the prior,
#: :func:`tethercontrol.estimation.core.fade`) and the ranges of its numbers
FADING_RANGES = {"memory_samples": (1.0, 1e4), "threshold": (1.0, 100.0),
                 "max_factor": (1.0, 100.0)}
#: ranges of the estimator's numbers beyond which a filter means nothing (a prior wider than the
#: angle's whole range, a sensor noise of kilonewtons on tethers that carry newtons) or its
#: covariance overflows; ``rate_hz`` within a reading per 1000 s and 1000 per second
_ESTIMATOR_RANGES = {
    "rate_hz": (1e-3, 1e3 * (1 + 1e-12)), "tension_sigma_n": (0.0, 1e3), "tension_bias_n": (-1e3, 1e3),
    "quantization_n": (0.0, 1e3), "encoder_sigma_m": (0.0, 1e3), "measurement_sigma_n": (0.0, 1e3),
    "process_accel_psd": (0.0, 1.0), "bias_walk_psd": (0.0, 1e3),
    "alpha_sigma_rad": (0.0, math.pi), "gamma_sigma_rad": (0.0, math.pi / 2),
    "alpha_dtheta_sigma": (0.0, 10.0), "gamma_dtheta_sigma": (0.0, 10.0),
    "length_sigma_m": (0.0, 1e5), "length_rate_sigma_m_s": (0.0, 1e3), "bias_sigma_n": (0.0, 1e3),
    "alpha_error_rad": (-math.pi, math.pi), "gamma_error_rad": (-math.pi / 2, math.pi / 2),
    "alpha_dtheta_error": (-10.0, 10.0), "gamma_dtheta_error": (-10.0, 10.0),
}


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

    @property
    def sensor_period_s(self) -> float:
        return 1.0 / self.sensors["rate_hz"]


def estimator_designs() -> dict[str, str]:
    """The shipped estimator designs: ``{name: description}``."""
    return _shipped("estimator")


def load_estimator(name_or_path) -> EstimatorDesign:
    """A shipped estimator design by name (``ekf``) or a file by path."""
    data, name = read_named_toml(name_or_path, _designs_dir(),
                                 estimator_designs(), "estimator")
    return estimator_from_dict(data, name)


def estimator_from_dict(data: dict, name: str = "custom") -> EstimatorDesign:
    top = ("description", "estimator", "state", *_SECTIONS, "sigma_points", "fading")
    for key in data:
        if key not in top:
            raise ConfigurationError(f"unknown key {key!r} in estimator {name!r}; allowed: {', '.join(top)}")
    kind = data.get("estimator")
    if kind not in ESTIMATORS:
        raise ConfigurationError(f"estimator must be one of {', '.join(ESTIMATORS)}, got {kind!r}")
    state = data.get("state", "spherical")
    if state not in STATES:
        raise ConfigurationError(f"state must be one of {', '.join(STATES)}, got {state!r}")
    if kind == "ukf" and state != "spherical":
        raise ConfigurationError(f"the ukf estimator runs on state = \"spherical\" only, got {state!r}")
    if kind == "ukf" and isinstance(data.get("gating"), dict):
        unused = [k for k in data["gating"] if k in _EKF_ONLY_GATING]
        if unused:
            raise ConfigurationError(f"gating.{', gating.'.join(unused)} is for the ekf only (the "
                                     "ukf gates no reading); the ukf allows "
                                     "gating.divergence_window and gating.update")
        data = {**data, "gating": {**_EKF_ONLY_GATING, "update": "unscented", **data["gating"]}}
    clean = {}
    for sec, keys in _SECTIONS.items():
        table = data.get(sec)
        if not isinstance(table, dict):
            raise ConfigurationError(f"estimator {name!r} needs a [{sec}] table")
        for key in table:
            if key not in keys:
                raise ConfigurationError(f"unknown key {sec}.{key}; allowed: {', '.join(keys)}")
        table = {**_OPTIONAL.get(sec, {}), **table}
        missing = [k for k in keys if k not in table]
        if missing:
            raise ConfigurationError(f"estimator {name!r} needs {sec}.{', '.join(missing)}")
        vals = {}
        for key, value in table.items():
            if key == "encoders":
                if not isinstance(value, bool):
                    raise ConfigurationError(f"sensors.encoders must be true or false, got {value!r}")
                vals[key] = value
            elif key in ("rate_hz", "encoder_sigma_m", "measurement_sigma_n"):
                vals[key] = number(sec, key, value, _ESTIMATOR_RANGES[key][0], strict=True,
                                   maximum=_ESTIMATOR_RANGES[key][1])
            elif key == "gate_probability":
                vals[key] = number(sec, key, value, 0.0, strict=True, maximum=1.0)
            elif key == "divergence_window":
                vals[key] = _integer(sec, key, value, 2, None, "an integer >= 2")
            elif key == "update":
                vals[key] = _choice(sec, key, value, UKF_UPDATES if kind == "ukf" else UPDATES)
            elif key == "iterations":
                vals[key] = _integer(sec, key, value, 1, 50, "an integer in [1, 50]")
            elif key == "roll":
                vals[key] = _choice(sec, key, value, ROLL_MODES)
            else:
                lo, hi = _ESTIMATOR_RANGES[key]
                # a prior's 1-sigma must be > 0; a sensor's noise, bias or step may be 0
                vals[key] = number(sec, key, value, lo, strict=key.endswith(("_sigma_rad", "_sigma",
                                   "_sigma_m", "_sigma_m_s", "_sigma_n")) and sec == "initial",
                                   maximum=hi)
        clean[sec] = vals
    return EstimatorDesign(name=name, state=state, sensors=clean["sensors"], noise=clean["noise"],
                           initial=clean["initial"], gating=clean["gating"],
                           description=check_description(data, "estimator"), kind=kind,
                           sigma_points=_sigma_points(data, kind),
                           fading=_fading(data, kind, state, clean["gating"]["update"]))


def _fading(data, kind, state, update) -> dict | None:
    """The EKF's optional ``[fading]`` table (all three keys), validated; None without one."""
    table = data.get("fading")
    if table is None:
        return None
    if kind != "ekf" or state != "spherical" or update != "censored":
        raise ConfigurationError("[fading] is for the ekf with state = \"spherical\" and "
                                 f"gating.update = \"censored\", got {kind}, {state!r}, {update!r}")
    if not isinstance(table, dict):
        raise ConfigurationError("[fading] must be a table of memory_samples, threshold and "
                                 f"max_factor, got {table!r}")
    _exact_keys("fading", table, tuple(FADING_RANGES))
    # memory_samples >= 1; threshold and max_factor > 1 (at 1 nothing would ever change)
    return {key: number("fading", key, table[key], lo, strict=key != "memory_samples", maximum=hi)
            for key, (lo, hi) in FADING_RANGES.items()}


def _choice(sec, key, value, allowed):
    """``value`` if it is one of ``allowed``; the error names ``sec.key``."""
    if value not in allowed:
        raise ConfigurationError(f"{sec}.{key} must be one of {', '.join(allowed)}, got {value!r}")
    return value


def _integer(sec, key, value, lo, hi, what):
    """``value`` as an int in ``[lo, hi]`` (``hi`` None: no upper bound), not a bool."""
    if isinstance(value, bool) or not isinstance(value, int) or value < lo \
            or (hi is not None and value > hi):
        raise ConfigurationError(f"{sec}.{key} must be {what}, got {value!r}")
    return int(value)


def _exact_keys(section, table, keys):
    """Refuse a ``[section]`` table that does not hold exactly ``keys``, naming the unknown and
    the missing ones."""
    extra = [k for k in table if k not in keys]
    missing = [k for k in keys if k not in table]
    if extra or missing:
        raise ConfigurationError(
            f"[{section}] holds {', '.join(keys[:-1])} and {keys[-1]}, nothing else"
            + (f"; unknown: {', '.join(extra)}" if extra else "")
            + (f"; missing: {', '.join(missing)}" if missing else ""))


def _sigma_points(data, kind) -> dict | None:
    """The ``[sigma_points]`` table of a ``ukf`` (Merwe's scaled points: ``alpha`` in (0, 1],
    ``beta`` >= 0, ``kappa`` >= 0); ``None`` for the EKF, which must not have one."""
    table = data.get("sigma_points")
    if kind != "ukf":
        if table is not None:
            raise ConfigurationError("[sigma_points] is for estimator = \"ukf\" only")
        return None
    if not isinstance(table, dict):
        raise ConfigurationError("estimator \"ukf\" needs a [sigma_points] table with alpha, beta "
                                 "and kappa")
    _exact_keys("sigma_points", table, ("alpha", "beta", "kappa"))
    alpha = number("sigma_points", "alpha", table["alpha"], 0.0, strict=True)
    if alpha > 1.0:
        raise ConfigurationError(f"sigma_points.alpha must be in (0, 1], got {alpha!r}")
    # n + kappa > 0 (n = 6 states): Julier's kappa = 3 - n is allowed
    return {"alpha": alpha, "beta": number("sigma_points", "beta", table["beta"], 0.0),
            "kappa": number("sigma_points", "kappa", table["kappa"], -6.0, strict=True)}


