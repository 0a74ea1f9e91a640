import math
import re

import pytest

import tethercontrol as tc
from tethercontrol import (
    ConfigurationError,
    InitialState,
    Orbit,
    Reel,
    Subsatellite,
    Tether,
    load_case,
)
from tethercontrol.problem.case_keys import CASE_KEYS, check_number


def steel(**kw):
    base = dict(attachment_m=(0.0, 0.0, 5.0), length_m=1000.0, youngs_modulus_pa=2e11,
                diameter_m=0.5e-3)
    base.update(kw)
    return Tether(**base)


def test_orbit_from_altitude_matches_paper_rate():
    # Paper, Results: "altitude ... 220 km, corresponding to a mean orbital rate of 1.18e-3 rad/s".
    assert Orbit.from_altitude(220e3).rate_rad_s == pytest.approx(1.18e-3, abs=0.005e-3)


def test_axial_stiffness_from_material():
    t = steel()
    assert t.axial_stiffness_n == pytest.approx(2e11 * math.pi * 0.25e-6 / 4 * 1.0)
    assert steel(area_factor=0.5).axial_stiffness_n == pytest.approx(t.axial_stiffness_n / 2)
    assert Tether(attachment_m=(0, 0, 0), length_m=10.0, ea_n=123.0).axial_stiffness_n == 123.0


@pytest.mark.parametrize(
    "kw, fragment",
    [
        (dict(length_m=0.0), r"tether.length_m must be in \(0, 1e\+07\] m, got 0.0"),
        (dict(length_m=-5.0), r"tether.length_m must be in \(0, 1e\+07\] m, got -5.0"),
        (dict(length_m=float("nan")), "length_m must be finite"),
        (dict(youngs_modulus_pa=0.0), r"youngs_modulus_pa must be in \[1e\+06, 1e\+13\] Pa, got 0.0"),
        (dict(diameter_m=-1e-3), r"diameter_m must be in \(0, 1\] m, got -0.001"),
        (dict(area_factor=0.0), r"area_factor must be in \(0, 100\], got 0.0"),
        (dict(damping_s=-1.0), r"damping_s must be in \[0, inf\) s, got -1.0"),
        (dict(attachment_m=(0.0, 0.0, 2000.0)), "not less than the tether length_m"),
        (dict(attachment_m=(0.0, 1.0)), "attachment_m must be three numbers"),
        (dict(attachment_m=(0.0, "x", 1.0)), "attachment_m must be a number"),
        (dict(attachment_m="123"), "attachment_m must be three numbers"),
        (dict(length_m=True), "length_m must be a number, got True"),
        (dict(length_m="1000"), "length_m must be a number, got '1000'"),
        (dict(ea_n=100.0), "either ea_n or youngs_modulus_pa"),
        (dict(youngs_modulus_pa=None), "stiffness missing"),
    ],
)
def test_tether_validation(kw, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        steel(**kw)


def test_ea_stiffness_must_be_positive_and_not_scaled():
    with pytest.raises(ConfigurationError, match=r"ea_n must be in \(0, 1e\+12\] N, got -1.0"):
        Tether(attachment_m=(0, 0, 0), length_m=10.0, ea_n=-1.0)
    with pytest.raises(ConfigurationError, match="area_factor must be 1"):
        Tether(attachment_m=(0, 0, 0), length_m=10.0, ea_n=100.0, area_factor=0.5)


@pytest.mark.parametrize("mass", [0.0, -1.0, float("nan"), float("inf"), "heavy"])
def test_mass_validation(mass):
    with pytest.raises(ConfigurationError, match="subsatellite.mass_kg"):
        Subsatellite(mass)


def test_orbit_validation():
    with pytest.raises(ConfigurationError, match=r"orbit.rate_rad_s must be in \[3.43662e-07, 0.01\) "
                                                 r"rad/s, got 0.0"):
        Orbit(0.0)
    with pytest.raises(ConfigurationError, match=r"orbit.altitude_m must be in \(0, "):
        Orbit.from_altitude(-1.0)
    with pytest.raises(ConfigurationError, match="does not match orbit.altitude_m"):
        Orbit(rate_rad_s=1e-3, altitude_m=220e3)
    assert Orbit(Orbit.from_altitude(220e3).rate_rad_s, 220e3).altitude_m == 220e3


def test_reel_validation():
    with pytest.raises(ConfigurationError, match="reel.program must be one of"):
        Reel(program="spiral")
    with pytest.raises(ConfigurationError, match="has no effect with program='constant'"):
        Reel(program="constant", rate_constant=0.2)
    with pytest.raises(ConfigurationError, match="must be a callable"):
        Reel(program="function")
    with pytest.raises(ConfigurationError, match="has no effect with program='function'"):
        Reel(program="function", rate_constant=0.3, lengths_m=lambda th: [1.0])
    with pytest.raises(ConfigurationError, match="only used with program='function'"):
        Reel(program="exponential", rate_constant=0.2, lengths_m=lambda th: [1.0])


def test_initial_validation():
    with pytest.raises(ConfigurationError, match=r"initial.gamma_rad must be in \(-pi/2, pi/2\) rad, "
                                                 r"got 2.0"):
        InitialState(gamma_rad=2.0)
    with pytest.raises(ConfigurationError, match="initial.length_m must be a length"):
        InitialState(length_m="far")
    with pytest.raises(ConfigurationError, match=r"initial.length_m must be in \(0, 2e\+07\] m, "
                                                 r"got -3.0"):
        InitialState(length_m=-3.0)
    with pytest.raises(ConfigurationError, match="initial.alpha_dtheta must be finite"):
        InitialState(alpha_dtheta=float("nan"))


def test_system_needs_a_tether_and_damping_needs_rates():
    sys_ = tc.case("paper-1km-two")
    with pytest.raises(ConfigurationError, match="at least one"):
        sys_.replace(tethers=())
    damped = tuple(steel(damping_s=1.0, label=f"t{j}") for j in range(2))
    with pytest.raises(ConfigurationError, match="rates_m is required"):
        sys_.replace(tethers=damped, reel=Reel(program="function", lengths_m=lambda th: [1e3, 1e3]))


def test_parameters_are_frozen():
    s = tc.case("paper-1km-two")
    with pytest.raises(AttributeError):
        s.subsatellite.mass_kg = 1.0


#: what a case needs before an atmosphere key is read: the model that takes it, and its other
#: required keys
_EXPONENTIAL = ["atmosphere.model=exponential", "atmosphere.density_kg_m3=2e-8",
                "atmosphere.reference_altitude_m=120e3", "atmosphere.scale_height_m=8e3"]
_NRLMSIS = ["atmosphere.model=nrlmsis", 'atmosphere.date="2026-06-21T12:00"', "atmosphere.f107=150",
            "atmosphere.ap=15"]
ATMOSPHERE_NEEDS = {"density_kg_m3": _EXPONENTIAL, "reference_altitude_m": _EXPONENTIAL,
                    "scale_height_m": _EXPONENTIAL, "f107": _NRLMSIS, "f107a": _NRLMSIS,
                    "ap": _NRLMSIS, "latitude_deg": _NRLMSIS, "longitude_deg": _NRLMSIS}


def _outside(k):
    """Values just outside key ``k``'s range, one per bounded side."""
    out = []
    if k.low is not None:
        out.append(k.low if k.low_open else k.low - max(1e-6 * abs(k.low), 1e-9))
    if k.high is not None:
        out.append(k.high if k.high_open else k.high + max(1e-6 * abs(k.high), 1e-9))
    return out


RANGED = [(section, k) for section, ks in CASE_KEYS.items() for k in ks
          if (k.low is not None or k.high is not None) and k.name != "attachment_m"
          and section != "winch"]  # (a [[winch]] table has no --set: tests/test_winches.py)


@pytest.mark.parametrize("section, k", RANGED, ids=[f"{s}.{k.name}" for s, k in RANGED])
def test_every_ranged_key_refuses_a_value_just_outside(section, k):
    # the table in tethercontrol.problem.case_keys is the one the file-format docs show: every
    # range in it must be the one the validators apply
    owner = "tether.1" if section == "tether" else section
    extra = {"rate_constant": ["reel.program=exponential"],
             "beads": ["tether.density_kg_m3=7850"]}.get(k.name, [])
    if section == "atmosphere":
        extra = ATMOSPHERE_NEEDS[k.name]
    values = [0, 101] if k.name == "beads" else _outside(k)
    for value in values:
        must = "must be a whole number in" if k.name == "beads" else "must be in"
        with pytest.raises(ConfigurationError,
                           match=re.escape(f"{owner}.{k.name} {must} {k.allowed()}")):
            load_case("paper-1km-two", extra + [f"{section}.{k.name}={value!r}"])


def test_every_ranged_key_accepts_its_bounds():
    for section, k in RANGED:
        for v, is_open in ((k.low, k.low_open), (k.high, k.high_open)):
            if v is None or is_open or section == "initial" and k.name == "length_m":
                continue
            check_number(section, section, k.name, v)
