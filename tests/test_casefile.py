import re

import pytest

import tethercontrol as tc
from tethercontrol import ConfigurationError, load_case

PRESETS = [
    "paper-1km-single", "paper-1km-two", "paper-100km-single", "paper-100km-two",
    "paper-retrieval-1km-single", "paper-retrieval-1km-two", "paper-retrieval-100km-single",
    "paper-retrieval-100km-two",
]
#: the multi-tether presets, attachments out of the orbital plane: name -> (length, points)
MULTI = {
    "four-tether-1km": (1000.0, [(0.0, 0.0, 5.0), (0.0, 0.0, -5.0), (5.0, 0.0, 0.0), (-5.0, 0.0, 0.0)]),
    "four-tether-100km": (100e3, [(0.0, 0.0, 5.0), (0.0, 0.0, -5.0), (5.0, 0.0, 0.0), (-5.0, 0.0, 0.0)]),
    "three-tether-1km": (1000.0, [(0.0, 0.0, 5.0), (0.0, 0.0, -5.0), (5.0, 0.0, 0.0)]),
}
#: the deployment presets: the paper's two-tether case, Eq. (17) with K = -0.2
DEPLOYMENT = {"deployment-300m-two": 300.0, "deployment-1km-two": 1000.0}
#: the paper's pairs with mass on winches (docs: "Winches")
WINCH = ["winch-1km-two", "winch-100km-two"]


def test_presets_are_exactly_the_papers_and_the_multi_tether_cases():
    assert sorted(tc.cases()) == sorted(PRESETS + list(MULTI) + list(DEPLOYMENT) + WINCH)
    assert all(desc for desc in tc.cases().values())


@pytest.mark.parametrize("name", sorted(DEPLOYMENT))
def test_deployment_presets(name):
    s = tc.case(name)
    assert [t.attachment_m for t in s.tethers] == [(0.0, 0.0, 5.0), (0.0, 0.0, -5.0)]
    assert all(t.length_m == DEPLOYMENT[name] and t.youngs_modulus_pa == 2e11 for t in s.tethers)
    assert s.reel.program == "exponential" and s.reel.rate_constant == -0.2
    assert (s.initial.alpha_dtheta, s.initial.gamma_dtheta) == (0.1, 0.1)


@pytest.mark.parametrize("name", sorted(MULTI))
def test_multi_tether_presets(name):
    # the paper's steel tethers, 150 kg and initial rates, with attachments out of the
    # orbital plane (a = attachment_m[0] along the orbit normal)
    s = tc.case(name)
    length, points = MULTI[name]
    assert [t.attachment_m for t in s.tethers] == points
    assert all(t.length_m == length and t.youngs_modulus_pa == 2e11 and t.diameter_m == 0.5e-3
               and t.area_factor == 1.0 for t in s.tethers)
    assert s.subsatellite.mass_kg == 150.0 and s.orbit.rate_rad_s == 1.18e-3
    assert s.reel.program == "constant"
    assert (s.initial.alpha_dtheta, s.initial.gamma_dtheta) == (0.1, 0.1)


@pytest.mark.parametrize("name", PRESETS)
def test_preset_values_are_the_papers(name):
    # Paper, Results and Discussion: steel E = 2e11 Pa, 0.5 mm, m = 150 kg, Omega = 1.18e-3 rad/s,
    # attachment points in the orbital plane 10 m apart; single tether = offsets zero, area halved;
    # alpha = gamma = 0, alpha' = gamma' = 0.1; retrieval Eq. (17) with K = 0.2.
    s = tc.case(name)
    assert s.orbit.rate_rad_s == 1.18e-3
    assert s.subsatellite.mass_kg == 150.0
    assert s.n_tethers == 2
    length = 1000.0 if "-1km-" in name else 100e3
    for t in s.tethers:
        assert t.youngs_modulus_pa == 2e11 and t.diameter_m == 0.5e-3
        assert t.length_m == length
    if name.endswith("-two"):
        assert [t.attachment_m for t in s.tethers] == [(0.0, 0.0, 5.0), (0.0, 0.0, -5.0)]
        assert all(t.area_factor == 1.0 for t in s.tethers)
    else:
        assert all(t.attachment_m == (0.0, 0.0, 0.0) for t in s.tethers)
        assert all(t.area_factor == 0.5 for t in s.tethers)
    if "retrieval" in name:
        assert s.reel.program == "exponential" and s.reel.rate_constant == 0.2
    else:
        assert s.reel.program == "constant"
    ini = s.initial
    assert (ini.alpha_rad, ini.gamma_rad, ini.alpha_dtheta, ini.gamma_dtheta) == (0, 0, 0.1, 0.1)
    assert ini.length_m == "equilibrium" and ini.length_rate_m_s == 0.0


def test_overrides_all_tethers_and_one():
    s = load_case("paper-1km-two", ["subsatellite.mass_kg=300", "tether.length_m=2000"])
    assert s.subsatellite.mass_kg == 300.0
    assert [t.length_m for t in s.tethers] == [2000.0, 2000.0]
    s = load_case("paper-1km-two", ["tether.2.length_m=900", "reel.program=exponential",
                                    "reel.rate_constant=0.1", "orbit.altitude_m=300e3"])
    assert [t.length_m for t in s.tethers] == [1000.0, 900.0]
    assert s.reel.program == "exponential"
    assert s.orbit.altitude_m == 300e3
    s = load_case("paper-1km-two", ["tether.1.ea_n=5e4"])
    assert s.tethers[0].axial_stiffness_n == 5e4


@pytest.mark.parametrize(
    "override, fragment",
    [
        ("subsatellite.mass=3", "unknown key subsatellite.mass"),
        ("orbits.rate_rad_s=1", "unknown section 'orbits'"),
        ("tether.3.length_m=4", "tether 3 does not exist"),
        ("tether.colour=red", "unknown key tether.colour"),
        ("subsatellite.mass_kg=-5", re.escape("subsatellite.mass_kg must be in [0.001, 1e+07] kg, got -5.0")),
        ("tether.length_m=abc", "tether.1.length_m must be a number"),
        ("tether.2.length_m=3", "not less than the tether length_m"),
        ("initial.length_m=far", "initial.length_m must be a length"),
        ("mass_kg", "expects section.key=value"),
    ],
)
def test_bad_overrides(override, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        load_case("paper-1km-two", [override])


def _write(tmp_path, text):
    p = tmp_path / "case.toml"
    p.write_text(text)
    return p


GOOD = """
[orbit]
rate_rad_s = 1.1e-3
[subsatellite]
mass_kg = 100.0
[[tether]]
attachment_m = [0.0, 1.0, 0.0]
length_m = 500.0
ea_n = 4.0e4
"""
SECTIONS_TAIL = """
[reel]
[initial]
"""


def test_case_file_minimal_and_name(tmp_path):
    s = load_case(_write(tmp_path, GOOD + SECTIONS_TAIL))
    assert s.name == "case" and s.n_tethers == 1
    assert s.reel.program == "constant" and s.initial.length_m == "equilibrium"


@pytest.mark.parametrize(
    "extra, fragment",
    [
        ("[simulation]\norbits = 2\n" + SECTIONS_TAIL, "unknown section or key 'simulation'"),
        ("[reel]\nprogram = 'constant'\nspeed = 3\n[initial]\n", "unknown key reel.speed"),
        ("[reel]\n[initial]\nalpha = 0.1\n", "unknown key initial.alpha"),
        ("[reel]\nprogram = 'function'\n[initial]\n", "needs a Python callable"),
        ("[initial]\n", r"no \[reel\] section"),
        ("[reel]\n", r"no \[initial\] section"),
        ("[reel]\n[initial]\nalpha_rad = true\n", "initial.alpha_rad must be a number, got True"),
        ("[reel]\n[initial]\nalpha_rad = '0.1'\n", "initial.alpha_rad must be a number, got '0.1'"),
    ],
)
def test_case_file_unknown_keys(tmp_path, extra, fragment):
    with pytest.raises(ConfigurationError, match=fragment):
        load_case(_write(tmp_path, GOOD + extra))


def test_case_file_errors(tmp_path):
    with pytest.raises(ConfigurationError, match="not valid TOML"):
        load_case(_write(tmp_path, "[orbit\n"))
    good = GOOD + SECTIONS_TAIL
    with pytest.raises(ConfigurationError, match="exactly one of rate_rad_s or altitude_m"):
        load_case(_write(tmp_path, good.replace("rate_rad_s = 1.1e-3", "")))
    with pytest.raises(ConfigurationError, match=r"no \[subsatellite\]"):
        load_case(_write(tmp_path, good.replace("[subsatellite]\nmass_kg = 100.0", "")))
    (tmp_path / "folder.toml").mkdir()
    with pytest.raises(ConfigurationError, match="is a directory"):
        load_case(tmp_path / "folder.toml")
    with pytest.raises(ConfigurationError, match="does not exist"):
        load_case(tmp_path / "missing.toml")
    with pytest.raises(ConfigurationError, match="unknown case 'paper-2km'"):
        tc.case("paper-2km")


def test_a_folder_named_like_a_preset_does_not_hide_it(tmp_path, monkeypatch):
    (tmp_path / "paper-1km-two").mkdir()  # e.g. the output folder of an earlier run
    monkeypatch.chdir(tmp_path)
    assert load_case("paper-1km-two").name == "paper-1km-two"


def test_summary_parameters_load_back_as_a_case():
    from tethercontrol.problem.casefile import system_from_dict

    for name in ("paper-1km-two", "paper-retrieval-100km-single"):
        s = tc.case(name)
        assert system_from_dict(s.to_dict(), name=name) == s
    s = load_case("paper-1km-two", ["orbit.altitude_m=220e3"])
    assert system_from_dict(s.to_dict(), name="paper-1km-two") == s
