"""Faults of a run: the schedule of what fails, and when.

A case file lists its faults as ``[[fault]]`` tables (keys: :data:`FAULT_KEYS`), the command
line adds them with ``--fault KIND:TETHER@ORBITS`` (:func:`parse_fault`). One kind so far:

``tether-cut``
    From ``at_orbits`` (or ``at_time_s``) on, tether ``tether`` (from 1) carries no tension: it
    has parted at the orbiter's attachment. A tether with mass keeps its beads, hanging from the
    subsatellite. The loop's laws carry on with the tethers that remain
    (:mod:`tethercontrol.loop.reconfigure`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..errors import ConfigurationError
from .keys import REQUIRED, Key, read_table

__all__ = ["FAULT_KEYS", "FAULT_KINDS", "Fault", "fault_from_table", "parse_fault"]

#: the kinds of fault a case can schedule
FAULT_KINDS = ("tether-cut",)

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
    clean = read_table(f"fault.{index}", table, FAULT_KEYS)
    return Fault(**clean)


_SPEC = re.compile(r"^(?P<kind>[a-z-]+):(?P<tether>\d+)@(?P<when>[0-9.eE+-]+)(?P<s>s?)$")


def parse_fault(spec: str) -> Fault:
    """The command line's ``--fault KIND:TETHER@ORBITS`` (or ``@SECONDSs``), e.g.
    ``tether-cut:2@0.5``."""
    m = _SPEC.match(spec.strip())
    if m is None:
        raise ConfigurationError(f"--fault {spec!r}: use KIND:TETHER@ORBITS (or @SECONDSs), "
                                 "e.g. tether-cut:2@0.5")
    try:
        when = float(m["when"])
    except ValueError:
        raise ConfigurationError(f"--fault {spec!r}: {m['when']!r} is not a number") from None
    if m["kind"] not in FAULT_KINDS:
        raise ConfigurationError(f"--fault {spec!r}: fault.kind must be one of "
                                 f"{', '.join(FAULT_KINDS)}, got {m['kind']!r}")
    if m["s"]:
        return Fault(m["kind"], int(m["tether"]), at_time_s=when)
    return Fault(m["kind"], int(m["tether"]), at_orbits=when)
