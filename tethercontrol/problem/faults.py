"""Faults of a run: the schedule of what fails, and when.

A case file lists the plant's faults as ``[[fault]]`` tables (keys: :data:`FAULT_KEYS`), an
estimator file its sensors' (keys: :data:`SENSOR_FAULT_KEYS`); the command line adds either with
``--fault`` (:func:`parse_fault`). The plant's kind:

``tether-cut``
    From ``at_orbits`` (or ``at_time_s``) on, tether ``tether`` (from 1) carries no tension: it
    has parted at the orbiter's attachment. A tether with mass keeps its beads, hanging from the
    subsatellite. The loop's laws carry on with the tethers that remain
    (:mod:`tethercontrol.loop.reconfigure`).

The sensors' kinds, each on the tension sensor (load cell) ``sensor`` of tether ``sensor`` (from
1), from ``at_orbits`` (or ``at_time_s``) to ``until_orbits`` (or ``until_time_s``; the run's end
if neither is given):

``sensor-stuck``
    The sensor repeats its last reading before the fault.
``sensor-bias``
    The sensor adds ``value`` [N] to what it reads.
``sensor-dropout``
    The sensor gives no reading.
``sensor-noise``
    The sensor's noise is ``value`` times its own (``value`` > 0).

What the loop does with them is :mod:`tethercontrol.estimation.isolation`'s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..errors import ConfigurationError
from .keys import REQUIRED, Key, read_table

__all__ = ["FAULT_KEYS", "FAULT_KINDS", "SENSOR_FAULT_KEYS", "SENSOR_FAULT_KINDS", "Fault",
           "SensorFault", "fault_from_table", "parse_fault", "sensor_fault_from_table"]

#: the kinds of fault a case can schedule
FAULT_KINDS = ("tether-cut",)
#: the kinds of fault an estimator file (the sensors') can schedule
SENSOR_FAULT_KINDS = ("sensor-stuck", "sensor-bias", "sensor-dropout", "sensor-noise")

#: the keys of a ``[[fault]]`` table
FAULT_KEYS = [
    Key("kind", "-", REQUIRED, "what fails: the tether parts at the orbiter's attachment",
        kind="choice", choices=FAULT_KINDS),
    Key("tether", "-", REQUIRED, "the tether, from 1 (at most the case's number of tethers)", 1,
        100, kind="integer"),
    Key("at_orbits", "orbits", None, "when, in orbits from the start (give it or at_time_s; "
        "before the run's end)", 0.0, None, low_open=True),
    Key("at_time_s", "s", None, "when, in seconds from the start (give it or at_orbits)", 0.0,
        None, low_open=True),
]


@dataclass(frozen=True)
class Fault:
    """One scheduled fault.

    Parameters
    ----------
    kind : {"tether-cut"}
        What fails.
    tether : int
        The tether, from 1.
    at_orbits : float or None
        When, in orbits from the start; or
    at_time_s : float or None
        when, in seconds (exactly one of the two).
    """

    kind: str
    tether: int
    at_orbits: float | None = None
    at_time_s: float | None = None

    def __post_init__(self):
        table = {k: v for k, v in (("kind", self.kind), ("tether", self.tether),
                                   ("at_orbits", self.at_orbits),
                                   ("at_time_s", self.at_time_s)) if v is not None}
        read_table("fault", table, FAULT_KEYS)
        if (self.at_orbits is None) == (self.at_time_s is None):
            raise ConfigurationError("a [[fault]] needs exactly one of fault.at_orbits or "
                                     "fault.at_time_s")

    def theta(self, rate_rad_s: float) -> float:
        """When it happens, as the orbit angle ``theta`` [rad] at the orbital rate
        ``rate_rad_s``."""
        if self.at_orbits is not None:
            return 2.0 * math.pi * self.at_orbits
        return rate_rad_s * self.at_time_s

    def check(self, n_tethers: int, theta_end: float, rate_rad_s: float) -> None:
        """Refuse a fault that names a tether the case does not have, or comes after the run's
        end ``theta_end``."""
        if self.tether > n_tethers:
            raise ConfigurationError(f"fault.tether must be in [1, {n_tethers}] (the case's "
                                     f"tethers), got {self.tether}")
        when = self.theta(rate_rad_s)
        if when >= theta_end:
            if self.at_orbits is not None:
                raise ConfigurationError(
                    f"fault.at_orbits must be before the run's end ({theta_end / (2 * math.pi):g} "
                    f"orbits), got {self.at_orbits:g}")
            raise ConfigurationError(
                f"fault.at_time_s must be before the run's end ({theta_end / rate_rad_s:g} s), "
                f"got {self.at_time_s:g}")

    def describe(self) -> str:
        """``tether-cut:2@0.5`` (orbits) or ``tether-cut:2@2650s``."""
        when = f"{self.at_orbits:g}" if self.at_orbits is not None else f"{self.at_time_s:g}s"
        return f"{self.kind}:{self.tether}@{when}"


def fault_from_table(table: dict, index: int) -> Fault:
    """A :class:`Fault` from the ``index``-th (from 1) ``[[fault]]`` table of a case file."""
    if isinstance(table, dict) and table.get("kind") in SENSOR_FAULT_KINDS:
        raise ConfigurationError(f"fault.{index}.kind {table['kind']!r} is a sensor's fault: it "
                                 "goes in the estimator file's [[fault]] (or --fault with "
                                 "--estimator); a case file allows kind = \"tether-cut\"")
    clean = read_table(f"fault.{index}", table, FAULT_KEYS)
    return Fault(**clean)


_NUMBER = r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_WHEN = rf"{_NUMBER}s?"
_SPEC = re.compile(rf"^(?P<kind>[a-z-]+):(?P<which>\d+)@(?P<at>{_WHEN})"
                   rf"(?:-(?P<until>{_WHEN}))?(?:=(?P<value>[+-]?{_NUMBER}))?$")
_USAGE = ("use KIND:TETHER@ORBITS (or @SECONDSs), e.g. tether-cut:2@0.5, or for a sensor "
          "KIND:SENSOR@ORBITS[-ORBITS][=VALUE], e.g. sensor-bias:1@0.5-1=0.05")


def _number(spec, text):
    try:
        return float(text)
    except ValueError:
        raise ConfigurationError(f"--fault {spec!r}: {text!r} is not a number") from None


def _when(spec, text, at_or_until):
    """``{"at_orbits": 0.5}`` from ``0.5``, ``{"at_time_s": 2650.0}`` from ``2650s``."""
    if text.endswith("s"):
        return {f"{at_or_until}_time_s": _number(spec, text[:-1])}
    return {f"{at_or_until}_orbits": _number(spec, text)}


def parse_fault(spec: str) -> Fault | SensorFault:
    """The command line's ``--fault``: ``KIND:TETHER@ORBITS`` (or ``@SECONDSs``) for the
    plant, e.g. ``tether-cut:2@0.5``; ``KIND:SENSOR@ORBITS[-ORBITS][=VALUE]`` for a sensor,
    e.g. ``sensor-stuck:1@0.5`` or ``sensor-bias:1@0.5-1.5=0.05`` (either time may be in
    seconds, ``@2650s``)."""
    m = _SPEC.match(spec.strip())
    if m is None:
        raise ConfigurationError(f"--fault {spec!r}: {_USAGE}")
    kind = m["kind"]
    if kind in SENSOR_FAULT_KINDS:
        fields = {**_when(spec, m["at"], "at")}
        if m["until"] is not None:
            fields.update(_when(spec, m["until"], "until"))
        if m["value"] is not None:
            fields["value"] = _number(spec, m["value"])
        return SensorFault(kind, int(m["which"]), **fields)
    if kind not in FAULT_KINDS:
        raise ConfigurationError(f"--fault {spec!r}: fault.kind must be one of "
                                 f"{', '.join(FAULT_KINDS + SENSOR_FAULT_KINDS)}, got {kind!r}")
    if m["until"] is not None or m["value"] is not None:
        raise ConfigurationError(f"--fault {spec!r}: a {kind} has no end and no value; use "
                                 "KIND:TETHER@ORBITS")
    return Fault(kind, int(m["which"]), **_when(spec, m["at"], "at"))


#: the keys of an estimator file's ``[[fault]]`` table
SENSOR_FAULT_KEYS = [
    Key("kind", "-", REQUIRED, "how the sensor fails (the module's list)", kind="choice",
        choices=SENSOR_FAULT_KINDS),
    Key("sensor", "-", REQUIRED, "the tension sensor, by its tether (from 1; at most the case's "
        "number of tethers)", 1, 100, kind="integer"),
    Key("at_orbits", "orbits", None, "when it starts, in orbits from the start (give it or "
        "at_time_s; before the run's end)", 0.0, None, low_open=True),
    Key("at_time_s", "s", None, "when it starts, in seconds (give it or at_orbits)", 0.0, None,
        low_open=True),
    Key("until_orbits", "orbits", None, "when it ends, in orbits (after the start; neither this "
        "nor until_time_s: at the run's end)", 0.0, None, low_open=True),
    Key("until_time_s", "s", None, "when it ends, in seconds", 0.0, None, low_open=True),
    Key("value", "N or -", None, "sensor-bias: the bias [N] (nonzero); sensor-noise: the factor "
        "on the noise (> 0); the other kinds take none", None, None),
]

#: what a sensor fault's kind is in the compiled loop's fault table
SENSOR_FAULT_CODES = {kind: float(code) for code, kind in enumerate(SENSOR_FAULT_KINDS)}


@dataclass(frozen=True)
class SensorFault:
    """One scheduled fault of a tension sensor.

    Parameters
    ----------
    kind : {"sensor-stuck", "sensor-bias", "sensor-dropout", "sensor-noise"}
        How it fails (the module's docstring).
    sensor : int
        The tension sensor, by its tether (from 1).
    at_orbits, at_time_s : float or None
        When it starts (exactly one of the two).
    until_orbits, until_time_s : float or None
        When it ends (at most one; neither: at the run's end).
    value : float or None
        The bias [N] of a ``sensor-bias``, the noise factor of a ``sensor-noise``; None for the
        others.
    """

    kind: str
    sensor: int
    at_orbits: float | None = None
    at_time_s: float | None = None
    until_orbits: float | None = None
    until_time_s: float | None = None
    value: float | None = None

    def __post_init__(self):
        table = {k: v for k, v in self.__dict__.items() if v is not None}
        read_table("fault", table, SENSOR_FAULT_KEYS)
        if (self.at_orbits is None) == (self.at_time_s is None):
            raise ConfigurationError("a sensor [[fault]] needs exactly one of fault.at_orbits or "
                                     "fault.at_time_s")
        if self.until_orbits is not None and self.until_time_s is not None:
            raise ConfigurationError("a sensor [[fault]] takes at most one of fault.until_orbits "
                                     "and fault.until_time_s")
        valued = self.kind in ("sensor-bias", "sensor-noise")
        if valued and self.value is None:
            raise ConfigurationError(f"a {self.kind} fault needs fault.value (the "
                                     f"{'bias [N]' if self.kind == 'sensor-bias' else 'noise factor'})")
        if not valued and self.value is not None:
            raise ConfigurationError(f"a {self.kind} fault takes no fault.value, got "
                                     f"{self.value:g}")
        if self.kind == "sensor-bias" and self.value == 0.0:
            raise ConfigurationError("fault.value of a sensor-bias must be nonzero [N], got 0")
        if self.kind == "sensor-noise" and not self.value > 0.0:
            raise ConfigurationError(f"fault.value of a sensor-noise (the factor on the noise) "
                                     f"must be > 0, got {self.value:g}")

    def span(self, rate_rad_s: float, theta_end: float) -> tuple[float, float]:
        """When it starts and ends, as orbit angles [rad] at the orbital rate ``rate_rad_s``;
        the end is ``theta_end`` (the run's) where none is given."""
        start = (2.0 * math.pi * self.at_orbits if self.at_orbits is not None
                 else rate_rad_s * self.at_time_s)
        if self.until_orbits is not None:
            return start, 2.0 * math.pi * self.until_orbits
        if self.until_time_s is not None:
            return start, rate_rad_s * self.until_time_s
        return start, theta_end

    def check(self, n_tethers: int, theta_end: float, rate_rad_s: float) -> None:
        """Refuse a fault on a sensor the case does not have, starting after the run's end
        ``theta_end``, or ending before it starts."""
        if self.sensor > n_tethers:
            raise ConfigurationError(f"fault.sensor must be in [1, {n_tethers}] (the case's "
                                     f"tension sensors), got {self.sensor}")
        start, end = self.span(rate_rad_s, theta_end)
        at = ("at_orbits", self.at_orbits) if self.at_orbits is not None else ("at_time_s",
                                                                               self.at_time_s)
        if start >= theta_end:
            raise ConfigurationError(
                f"fault.{at[0]} of {self.describe()} must be before the run's end "
                f"({theta_end / (2 * math.pi):g} orbits, {theta_end / rate_rad_s:g} s), got "
                f"{at[1]:g}")
        if end <= start:
            until = ("until_orbits", self.until_orbits) if self.until_orbits is not None else (
                "until_time_s", self.until_time_s)
            raise ConfigurationError(f"fault.{until[0]} of {self.describe()} must be after "
                                     f"fault.{at[0]} ({at[1]:g}), got {until[1]:g}")

    def describe(self) -> str:
        """``sensor-bias:1@0.5-1=0.05`` (orbits) or ``sensor-stuck:1@2650s``."""
        def when(orbits, seconds):
            return f"{orbits:g}" if orbits is not None else f"{seconds:g}s"

        text = f"{self.kind}:{self.sensor}@{when(self.at_orbits, self.at_time_s)}"
        if self.until_orbits is not None or self.until_time_s is not None:
            text += f"-{when(self.until_orbits, self.until_time_s)}"
        if self.value is not None:
            text += f"={self.value:g}"
        return text


def sensor_fault_from_table(table: dict, index: int) -> SensorFault:
    """A :class:`SensorFault` from the ``index``-th (from 1) ``[[fault]]`` table of an
    estimator file."""
    if isinstance(table, dict) and table.get("kind") in FAULT_KINDS:
        raise ConfigurationError(f"fault.{index}.kind {table['kind']!r} is the plant's fault: it "
                                 "goes in the case file's [[fault]]; an estimator file allows "
                                 f"kind = {' | '.join(SENSOR_FAULT_KINDS)}")
    clean = read_table(f"fault.{index}", table, SENSOR_FAULT_KEYS)
    try:
        return SensorFault(**clean)
    except ConfigurationError as err:  # (name the table: "fault.2.value", not "fault.value")
        raise ConfigurationError(str(err).replace("fault.", f"fault.{index}.")) from None
