import json
import math

import control
import numpy as np
import pytest
from test_physics import single_tether_frequencies, zero_crossing_frequency

import tethercontrol as tc
from tethercontrol.app.cli import main
from tethercontrol.linear.equilibria import equilibrium
from tethercontrol.linear.linearization import linearize
from tethercontrol.linear.modal import Mode, modal_analysis, mode_table, modes


def by_name(mode_list):
    return {m.name: m for m in mode_list}


@pytest.mark.parametrize("name", ["paper-1km-single", "paper-100km-single"])
def test_single_tether_limits_with_elastic_correction(name):
    # Rigid single tether: pitch sqrt(3), roll 2 orbital rates (classical; the paper's Eqs. 11-12
    # with no offsets). Elasticity: omega^4 - (k + 7) omega^2 + 3 k = 0 (our derivation, see
    # test_physics.single_tether_frequencies), which the linear model must reproduce exactly.
    s = tc.case(name)
    m = by_name(modes(s))
    w_pitch, w_len = single_tether_frequencies(s)
    assert m["pitch"].omega == pytest.approx(w_pitch, rel=1e-9)
    assert m["longitudinal"].omega == pytest.approx(w_len, rel=1e-9)
    # eigenvalue round-off: eps * ||A|| / omega ~ 2e-16 * 2e5 / 2 (A holds the stiff tether)
    assert m["roll"].omega == pytest.approx(2.0, rel=1e-10)
    assert m["pitch"].omega == pytest.approx(math.sqrt(3), rel=2e-3)
    # the Coriolis coupling: length in quadrature with pitch, |u / alpha| = 2 omega / (k - omega^2)
    ea = sum(t.axial_stiffness_n for t in s.tethers)
    k = ea / (150 * 1.18e-3**2 * s.tethers[0].length_m) - 3
    assert m["pitch"].shape["l"] == pytest.approx(2 * w_pitch / (k - w_pitch**2), rel=1e-6)
    assert abs(m["pitch"].shape_phase_deg["l"]) == pytest.approx(90.0, abs=1e-6)
    for mode in m.values():
        assert mode.kind == "oscillatory" and mode.stability == "marginal"
        assert mode.damping_ratio == 0.0
        assert mode.frequency_hz == pytest.approx(mode.omega * 1.18e-3 / (2 * math.pi))
        assert mode.period_orbits == pytest.approx(1 / mode.omega)


def test_eigenvalues_match_nonlinear_simulation_on_the_taut_branch():
    # paper-1km-two: the taut branch only holds within a pitch of ~8 mm / 5 m = 1.6 mrad; a kick of
    # alpha' = 1e-6 (amplitude 3e-7 rad) stays on it, so the pitch rings at the taut frequency
    s = tc.case("paper-1km-two")
    eq = equilibrium(s, "taut")
    m = by_name(modes(s, eq))
    ini = tc.InitialState(alpha_dtheta=1e-6, length_m=eq.length_m)
    r = tc.simulate(s.replace(initial=ini), orbits=1.0, points_per_orbit=4000)
    assert len(r.events) == 0
    assert zero_crossing_frequency(r.theta, r.alpha_rad) == pytest.approx(m["pitch"].omega, rel=1e-4)
    assert m["pitch"].omega > 2 * math.sqrt(3) * 0.99  # the taut two-tether pitch is stiff at 1 km


def test_eigenvalues_match_nonlinear_simulation_on_the_one_slack_branch():
    s = tc.load_case("paper-1km-two", ["tether.2.length_m=1000.2"])
    eq = equilibrium(s, "slack-1")
    assert eq.exists
    m = by_name(modes(s, eq))
    ini = tc.InitialState(alpha_rad=eq.alpha_rad, alpha_dtheta=1e-4, gamma_dtheta=1e-4,
                          length_m=eq.length_m)
    r = tc.simulate(s.replace(initial=ini), orbits=2.0, points_per_orbit=4000)
    assert len(r.events) == 0 and np.all(r.tension_n[:, 1] == 0.0)
    assert zero_crossing_frequency(r.theta, r.alpha_rad - eq.alpha_rad) == pytest.approx(
        m["pitch"].omega, rel=1e-4)
    assert zero_crossing_frequency(r.theta, r.gamma_rad) == pytest.approx(m["roll"].omega, rel=1e-4)


def test_damped_modes_decay_at_the_linear_rate():
    tethers = (tc.Tether(attachment_m=(0, 0, 0), length_m=1000.0, ea_n=39270.0,
                         damping_s=0.2, label="t"),)
    s = tc.System(orbit=tc.Orbit(1.18e-3), subsatellite=tc.Subsatellite(150.0), tethers=tethers)
    m = by_name(modes(s))
    lon = m["longitudinal"]
    assert lon.stability == "stable" and lon.damping_ratio > 0
    # Kelvin-Voigt: zeta ~ omega eta / 2 with omega in rad/s
    assert lon.damping_ratio == pytest.approx(lon.omega * 1.18e-3 * 0.2 / 2, rel=1e-3)
    l_eq = equilibrium(s).length_m
    r = tc.simulate(s.replace(initial=tc.InitialState(length_m=l_eq + 0.001)), orbits=0.02,
                    points_per_orbit=200000)
    d = r.length_m - l_eq
    peaks = [i for i in range(1, d.size - 1) if d[i] > d[i - 1] and d[i] >= d[i + 1] and d[i] > 0]
    rate = np.polyfit(r.theta[peaks], np.log(d[peaks]), 1)[0]
    assert rate == pytest.approx(lon.rate, rel=1e-2)


def test_real_and_zero_modes_are_reported_as_such():
    s = tc.case("paper-1km-two")
    # constant-tension actuators leave the radial direction unstable (gravity gradient 3 Omega^2)
    m = modes(s, "taut", inputs="tension")
    kinds = sorted(x.kind for x in m)
    assert kinds == ["decay", "growth", "oscillatory", "oscillatory"]
    growth = next(x for x in m if x.kind == "growth")
    assert growth.stability == "unstable" and growth.rate > 0 and growth.omega == 0.0
    assert growth.to_dict()["period_s"] is None
    # reel-rate inputs add integrator states: two zero modes, named reel
    m = modes(s, "taut", inputs="reel-rate")
    zeros = [x for x in m if x.kind == "zero"]
    assert len(zeros) == 2 and all(x.name.startswith("reel") for x in zeros)
    assert all(x.stability == "marginal" for x in zeros)
    # control.damp calls the unstable real pole an oscillation with zeta = -1; we do not
    sys = linearize(s, equilibrium(s), inputs="tension")
    wn, zeta, _ = control.damp(sys, doprint=False)
    assert np.any(np.isclose(zeta, -1.0))


def test_mode_dict_round_trip_and_table():
    m = modes(tc.case("paper-100km-two"))
    for mode in m:
        assert Mode.from_dict(json.loads(json.dumps(mode.to_dict()))) == mode
    text = mode_table(m)
    assert "pitch" in text and "longitudinal" in text and "roll" in text


def test_modal_analysis_in_seconds():
    s = tc.case("paper-100km-two")
    eq = equilibrium(s)
    nd = modal_analysis(linearize(s, eq), 1.18e-3, s.scaling.length(eq.length_m))
    si = modal_analysis(linearize(s, eq, units="si"), 1.18e-3, eq.length_m, time_unit="s")
    for a, b in zip(nd, si, strict=True):
        assert a.name == b.name and a.omega == pytest.approx(b.omega, rel=1e-9)


def test_cli_modes_json_format(capsys):
    assert main(["modes", "paper-1km-two", "--equilibrium", "all", "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out)  # exactly one JSON object
    assert out.count("\n") == 1
    assert data["case"] == "paper-1km-two"
    names = [e["name"] for e in data["equilibria"]]
    assert names == ["taut", "slack-1", "slack-2"]
    taut, slack1, _ = data["equilibria"]
    assert taut["exists"] is True and taut["reason"] is None and len(taut["tensions_n"]) == 2
    assert {m["name"] for m in taut["modes"]} == {"pitch", "roll", "longitudinal"}
    for key in ("omega", "frequency_hz", "period_s", "damping_ratio", "shape"):
        assert key in taut["modes"][0]
    assert slack1["exists"] is False and "cannot be slack" in slack1["reason"]
    assert slack1["modes"] == []


def test_cli_modes_table_and_errors(capsys):
    assert main(["modes", "paper-100km-two"]) == 0
    out = capsys.readouterr().out
    assert "taut:" in out and "longitudinal" in out
    assert main(["modes", "paper-100km-two", "--equilibrium", "slack-4"]) == 2
    err = capsys.readouterr().err
    assert "must be one of taut, slack-1, slack-2, all" in err and len(err.splitlines()) == 1


def _strict_json(text):
    def refuse(name):
        raise ValueError(f"non-strict JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def test_mode_table_prints_five_significant_figures():
    m = by_name(modes(tc.case("paper-1km-two")))
    text = mode_table(list(m.values()))
    row = next(line for line in text.splitlines() if line.startswith("pitch"))
    omega, freq, period_s, period_orb, zeta = row.split()[2:7]
    assert omega == f"{m['pitch'].omega:.5g}" == "3.5215"
    assert float(freq) == pytest.approx(m["pitch"].frequency_hz, rel=5.01e-5)
    assert float(period_s) == pytest.approx(m["pitch"].period_s, rel=5.01e-5)
    assert float(period_orb) == pytest.approx(m["pitch"].period_orbits, rel=5.01e-5)
    assert zeta == "0"
    # real modes: the rate to 5 significant figures too
    growth = next(x for x in modes(tc.case("paper-1km-two"), "taut", inputs="tension")
                  if x.kind == "growth")
    assert f"rate {growth.rate:.5g}" in mode_table([growth]) and f"{growth.rate:.5g}" == "1.2671"


def test_cli_modes_branch_only_shows_the_one_slack_limit(capsys):
    # equal tethers cannot rest with one slack: without the flag, say so and point to it
    assert main(["modes", "paper-1km-two", "--equilibrium", "slack-1"]) == 0
    out = capsys.readouterr().out
    assert "does not exist" in out and "--branch-only shows the modes" in out
    assert "branch only" not in out.replace("--branch-only", "")
    assert main(["modes", "paper-1km-two", "--equilibrium", "slack-1", "--branch-only"]) == 0
    out = capsys.readouterr().out
    assert "slack-1, branch only (this branch alone" in out
    pitch = next(line for line in out.splitlines() if line.startswith("pitch"))
    # the one-slack pitch: the single-tether sqrt(3) (study_pitch_vs_amplitude: 1.7320)
    assert float(pitch.split()[2]) == pytest.approx(math.sqrt(3), rel=1e-4)
    # an existing equilibrium is printed as before, the flag changes nothing there
    assert main(["modes", "paper-1km-two", "--branch-only"]) == 0
    assert "branch only" not in capsys.readouterr().out.replace("--branch-only", "")


def test_cli_modes_branch_only_json(capsys):
    assert main(["modes", "paper-1km-two", "--equilibrium", "all", "--json", "--branch-only"]) == 0
    data = _strict_json(capsys.readouterr().out)
    taut, slack1, slack2 = data["equilibria"]
    assert taut["branch_only_modes"] is None and taut["modes"]
    for eq in (slack1, slack2):
        assert eq["exists"] is False and eq["modes"] == []
        pitch = next(m for m in eq["branch_only_modes"] if m["name"] == "pitch")
        assert pitch["omega"] == pytest.approx(math.sqrt(3), rel=1e-4)
        assert eq["branch_length_m"] == pytest.approx(1000.03, abs=0.01)
    # without the flag the branch-only fields are there and empty
    assert main(["modes", "paper-1km-two", "--equilibrium", "slack-2", "--json"]) == 0
    (eq,) = _strict_json(capsys.readouterr().out)["equilibria"]
    assert eq["branch_only_modes"] is None


def test_cli_modes_help_explains_the_one_slack_limit(capsys):
    with pytest.raises(SystemExit):
        main(["modes", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--branch-only" in text and "pitch frequency drop at 1 km" in text
