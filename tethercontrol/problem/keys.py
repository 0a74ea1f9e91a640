"""Keys of a TOML file as a table: name, unit, default, meaning and what is allowed.

Every file a user writes (case, controller design, estimator design) is read through tables of
:class:`Key`: the readers check each value with :func:`check_value` and each table with
:func:`read_table`, and the documentation's file-format pages are generated from the same
tables, so that what is documented is what is checked. A value outside its range is refused with
a one-line message that names the key, the value and what is allowed; nothing is clipped.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from ..errors import ConfigurationError

__all__ = ["KINDS", "REQUIRED", "Key", "check_value", "read_table"]

#: the default of a key that must be given
REQUIRED = object()
#: what a key's value is: a real number, a whole number, true/false, one of ``choices``, or text
KINDS = ("number", "integer", "boolean", "choice", "text")


@dataclass(frozen=True)
class Key:
    """One key of a file.

    ``low``/``high`` bound a number (``None``: unbounded), open where ``low_open``/``high_open``;
    ``zero`` also allows 0 outside the range (a sample period of 0 is a continuous-time law) and
    ``infinite`` allows ``inf`` (no limit). ``default`` is :data:`REQUIRED` for a key that must
    be given, or ``None`` where leaving it out has a meaning that ``text`` says.
    """

    name: str
    unit: str
    default: object
    text: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    kind: str = "number"
    choices: tuple = ()
    zero: bool = False
    infinite: bool = False

    def allowed(self) -> str:
        """What the key allows, as text: ``"(0, 1)"``, ``"[-pi, pi]"``, ``"true or false"``."""
        if self.kind == "boolean":
            return "true or false"
        if self.kind == "choice":
            return " | ".join(f'"{c}"' for c in self.choices)
        if self.kind == "text":
            return "one line of text"
        if self.kind == "integers":
            return f"a list of whole numbers in [{_fmt(self.low)}, {_fmt(self.high)}]"
        if self.low is None and self.high is None:
            text = "any number"
        else:
            lo = "-inf" if self.low is None else _fmt(self.low)
            hi = "inf" if self.high is None else _fmt(self.high)
            text = (f"{'(' if self.low_open or self.low is None else '['}{lo}, "
                    f"{hi}{')' if self.high_open or self.high is None else ']'}")
        if self.zero:
            text = f"0 or {text}"
        if self.infinite:
            text = f"{text} or inf"
        return text

    def default_text(self) -> str:
        """The default as the documentation shows it: ``required``, ``-`` (none), or the value."""
        if self.default is REQUIRED:
            return "required"
        if self.default is None:
            return "-"
        if isinstance(self.default, bool):
            return "true" if self.default else "false"
        if isinstance(self.default, str):
            return f'"{self.default}"'
        if isinstance(self.default, tuple):
            return "[" + ", ".join(map(str, self.default)) + "]"
        return f"{self.default:g}"


def _fmt(v: float) -> str:
    for name, val in (("pi", math.pi), ("pi/2", math.pi / 2), ("pi/4", math.pi / 4),
                      ("-pi", -math.pi), ("-pi/2", -math.pi / 2)):
        if v == val:
            return name
    return f"{v:g}"


def _must(owner: str, k: Key, what: str, value) -> ConfigurationError:
    unit = "" if k.unit in ("-", "") else f" {k.unit}"
    return ConfigurationError(f"{owner}.{k.name} must be {what}{unit}, got {value!r}")


def check_value(owner: str, k: Key, value):
    """``value`` checked against key ``k``, as the type its kind says (float for a number, int
    for a whole number). The error names ``owner.name`` (``owner`` is the section, or
    ``tether.2``), the value and what is allowed."""
    if k.kind == "boolean":
        if not isinstance(value, bool):
            raise _must(owner, k, "true or false", value)
        return value
    if k.kind == "choice":
        if value not in k.choices:
            raise ConfigurationError(f"{owner}.{k.name} must be one of {', '.join(k.choices)}, "
                                     f"got {value!r}")
        return value
    if k.kind == "text":
        if not isinstance(value, str) or "\n" in value:
            raise ConfigurationError(f"{owner}.{k.name} must be one line of text, got {value!r}")
        return value
    if k.kind == "integers":
        return _integers(owner, k, value)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        hint = " (inf, unquoted, for no limit)" if k.infinite else ""
        raise ConfigurationError(f"{owner}.{k.name} must be a number{hint}, got {value!r}")
    if k.kind == "integer" and not isinstance(value, numbers.Integral):
        raise _must(owner, k, f"a whole number in {k.allowed()}", value)
    v = float(value)
    if k.infinite and v == math.inf:
        return v
    if not math.isfinite(v):
        raise ConfigurationError(f"{owner}.{k.name} must be finite, got {value!r}")
    if k.zero and v == 0.0:
        return v
    below = k.low is not None and (v < k.low or (k.low_open and v == k.low))
    above = k.high is not None and (v > k.high or (k.high_open and v == k.high))
    if below or above:
        what = "a whole number in" if k.kind == "integer" else "in"
        if k.zero:
            what = f"0 or {what}"
        raise _must(owner, k, f"{what} {k.allowed()[len('0 or '):] if k.zero else k.allowed()}",
                    int(value) if k.kind == "integer" else v)
    return int(value) if k.kind == "integer" else v


def _integers(owner: str, k: Key, value) -> tuple:
    """A list of whole numbers within ``[k.low, k.high]``, as a tuple."""
    ok = isinstance(value, list | tuple) and all(
        isinstance(v, numbers.Integral) and not isinstance(v, bool) and k.low <= v <= k.high
        for v in value)
    if not ok:
        raise _must(owner, k, k.allowed(), value)
    return tuple(int(v) for v in value)


def read_table(where: str, table, keys: list[Key]) -> dict:
    """The table ``[where]`` read against ``keys``: unknown keys and missing required ones are
    refused, each value checked, and defaults filled in (``None`` defaults stay out)."""
    if not isinstance(table, dict):
        raise ConfigurationError(f"[{where}] must be a table of keys, got {table!r}")
    names = [k.name for k in keys]
    for name in table:
        if name not in names:
            raise ConfigurationError(f"unknown key {where}.{name}; allowed: {', '.join(names)}")
    missing = [k.name for k in keys if k.default is REQUIRED and k.name not in table]
    if missing:
        raise ConfigurationError(f"[{where}] needs {', '.join(f'{where}.{m}' for m in missing)}")
    out = {}
    for k in keys:
        if k.name in table:
            out[k.name] = check_value(where, k, table[k.name])
        elif k.default is not None and k.default is not REQUIRED:
            out[k.name] = k.default
    return out
