import math

import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError, InitialState, Orbit, Reel, Subsatellite, Tether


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
        (dict(length_m=0.0), "length_m must be > 0"),
        (dict(length_m=-5.0), "length_m must be > 0"),
        (dict(length_m=float("nan")), "length_m must be finite"),
        (dict(youngs_modulus_pa=0.0), "youngs_modulus_pa must be > 0"),
        (dict(diameter_m=-1e-3), "diameter_m must be > 0"),
        (dict(area_factor=0.0), "area_factor must be > 0"),
        (dict(damping_s=-1.0), "damping_s must be >= 0"),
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
    with pytest.raises(ConfigurationError, match="ea_n must be > 0"):
        Tether(attachment_m=(0, 0, 0), length_m=10.0, ea_n=-1.0)
    with pytest.raises(ConfigurationError, match="area_factor must be 1"):
        Tether(attachment_m=(0, 0, 0), length_m=10.0, ea_n=100.0, area_factor=0.5)


@pytest.mark.parametrize("mass", [0.0, -1.0, float("nan"), float("inf"), "heavy"])
def test_mass_validation(mass):
    with pytest.raises(ConfigurationError, match="subsatellite.mass_kg"):
        Subsatellite(mass)


def test_orbit_validation():
    with pytest.raises(ConfigurationError, match="orbit.rate_rad_s must be > 0"):
        Orbit(0.0)
    with pytest.raises(ConfigurationError, match="orbit.altitude_m must be > 0"):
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
    with pytest.raises(ConfigurationError, match="initial.gamma_rad must lie in"):
        InitialState(gamma_rad=2.0)
    with pytest.raises(ConfigurationError, match="initial.length_m must be a length"):
        InitialState(length_m="far")
    with pytest.raises(ConfigurationError, match="initial.length_m must be > 0"):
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
