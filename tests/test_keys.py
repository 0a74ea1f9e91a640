"""The key tables that the file readers check and the docs' file-format page shows.

Every bounded key of every table refuses a value just outside each bound and accepts the bound
itself where it is closed, and the readers of design files refuse, for every key of the shipped
designs, a value just outside its range: what the docs show is what the readers check.
"""

from __future__ import annotations

import math
import re
import tomllib
from importlib import resources

import pytest

from tethercontrol.design import keys as dk
from tethercontrol.design.files import design_from_dict, estimator_from_dict
from tethercontrol.errors import ConfigurationError
from tethercontrol.problem.case_keys import CASE_KEYS
from tethercontrol.problem.keys import REQUIRED, Key, check_value, read_table


def _tables():
    yield from (("case " + s, ks) for s, ks in CASE_KEYS.items())
    yield "design", dk.DESIGN_KEYS
    yield from (("actuator " + s, ks) for s, ks in dk.ACTUATOR_KEYS.items())
    yield from (("parameters " + s, ks) for s, ks in dk.LAW_KEYS.items())
    yield from (("estimator " + (s or "top"), ks) for s, ks in dk.ESTIMATOR_KEYS.items())
    yield "ukf gating", dk.UKF_GATING_KEYS
    yield "sigma_points", dk.SIGMA_POINT_KEYS
    yield "fading", dk.FADING_KEYS


TABLES = list(_tables())


def _outside(k: Key):
    """Values just outside ``k``'s range, one per bound."""
    step = 1 if k.kind in ("integer", "integers") else None
    out = []
    if k.low is not None:
        out.append(k.low if k.low_open else k.low - (step or max(1e-6 * abs(k.low), 1e-9)))
    if k.high is not None:
        out.append(k.high if k.high_open else k.high + (step or max(1e-6 * abs(k.high), 1e-9)))
    return [v for v in out if not (k.zero and v == 0)]


@pytest.mark.parametrize("where, keys", TABLES, ids=[w for w, _ in TABLES])
def test_every_key_is_described_and_checked_at_its_bounds(where, keys):
    names = [k.name for k in keys]
    assert len(names) == len(set(names)), where
    for k in keys:
        assert k.kind in ("number", "integer", "integers", "boolean", "choice", "text"), k
        assert k.text and k.unit, k  # the docs show both
        if k.kind == "choice":
            assert k.choices and (k.default in k.choices or k.default in (REQUIRED, None)), k
        # (a list of whole numbers: each element is checked at the bounds)
        wrap = (lambda v: [int(v)]) if k.kind == "integers" else (
            int if k.kind == "integer" else float)
        for v in _outside(k):
            with pytest.raises(ConfigurationError, match=re.escape(f"x.{k.name} must be")):
                check_value("x", k, wrap(v))
        for v, is_open in ((k.low, k.low_open), (k.high, k.high_open)):
            if v is not None and not is_open:
                check_value("x", k, wrap(v))


def test_values_of_the_wrong_kind_are_refused():
    number = Key("n", "m", REQUIRED, "a length", 0.0, 1.0)
    for bad in (True, "1", math.nan, math.inf, None):
        with pytest.raises(ConfigurationError, match="x.n must be"):
            check_value("x", number, bad)
    whole = Key("w", "-", REQUIRED, "a count", 1, 9, kind="integer")
    with pytest.raises(ConfigurationError, match=re.escape("x.w must be a whole number in [1, 9]")):
        check_value("x", whole, 2.5)
    assert check_value("x", whole, 3) == 3 and isinstance(check_value("x", whole, 3), int)
    flag = Key("f", "-", REQUIRED, "a switch", kind="boolean")
    with pytest.raises(ConfigurationError, match="x.f must be true or false"):
        check_value("x", flag, 1)
    period = Key("p", "s", REQUIRED, "a period", 1e-3, 10.0, zero=True)
    assert check_value("x", period, 0) == 0.0
    with pytest.raises(ConfigurationError, match=re.escape("x.p must be 0 or in [0.001, 10] s")):
        check_value("x", period, 1e-4)
    tethers = Key("t", "-", (), "some tethers", 1, 4, kind="integers")
    assert check_value("x", tethers, [2, 3]) == (2, 3)
    for bad in ([0], [2.0], [True], "2", 2):
        with pytest.raises(ConfigurationError, match=re.escape(
                "x.t must be a list of whole numbers in [1, 4], got")):
            check_value("x", tethers, bad)
    limit = Key("a", "m/s^2", REQUIRED, "a limit", 0.0, None, low_open=True, infinite=True)
    assert check_value("x", limit, math.inf) == math.inf
    with pytest.raises(ConfigurationError, match="finite"):
        check_value("x", limit, -math.inf)


def test_a_table_refuses_unknown_and_missing_keys_and_fills_defaults():
    keys = [Key("a", "m", REQUIRED, "a"), Key("b", "m", 2.0, "b"), Key("c", "m", None, "c")]
    assert read_table("t", {"a": 1}, keys) == {"a": 1.0, "b": 2.0}
    with pytest.raises(ConfigurationError, match="unknown key t.d; allowed: a, b, c"):
        read_table("t", {"a": 1, "d": 0}, keys)
    with pytest.raises(ConfigurationError, match=re.escape("[t] needs t.a")):
        read_table("t", {"b": 1}, keys)


def _shipped(name):
    text = (resources.files("tethercontrol.controllers") / f"{name}.toml").read_text("utf-8")
    return tomllib.loads(text)


DESIGNS = ["onoff", "rate-damping", "lqr-tension", "lqr-reel-rate", "retrieval-lqr", "rupp"]


@pytest.mark.parametrize("name", DESIGNS)
def test_a_design_file_is_read_through_its_tables(name):
    data = _shipped(name)
    law, kind = data["law"], data["actuator"]["kind"]
    for section, keys in (("parameters", dk.LAW_KEYS[law]), ("actuator", dk.ACTUATOR_KEYS[kind])):
        assert set(data[section]) <= {k.name for k in keys}
        for k in keys:
            for v in _outside(k) if k.kind in ("number", "integer") else ():
                edited = {**data, section: {**data[section], k.name: v}}
                with pytest.raises(ConfigurationError, match=re.escape(f"{section}.{k.name}")):
                    design_from_dict(edited, name)


@pytest.mark.parametrize("name", ["ekf", "ekf-plain", "ukf"])
def test_an_estimator_file_is_read_through_its_tables(name):
    data = _shipped(name)
    tables = dict(dk.ESTIMATOR_KEYS)
    tables.pop("")
    if data["estimator"] == "ukf":
        tables["gating"] = dk.UKF_GATING_KEYS
        tables["sigma_points"] = dk.SIGMA_POINT_KEYS
    if "fading" in data:
        tables["fading"] = dk.FADING_KEYS
    assert set(data) - {"description", "estimator", "state"} == set(tables)
    for section, keys in tables.items():
        for k in keys:
            for v in _outside(k) if k.kind in ("number", "integer") else ():
                edited = {**data, section: {**data[section], k.name: v}}
                with pytest.raises(ConfigurationError, match=re.escape(f"{section}.{k.name}")):
                    estimator_from_dict(edited, name)
