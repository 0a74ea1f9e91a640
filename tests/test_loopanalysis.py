"""Design analysis of the linear laws: closed loop, margins, the loop Bode grid, ``design`` output."""

import json
import math
import tomllib

import control
import numpy as np
import pytest
import scipy.optimize

import tethercontrol as tc
from tethercontrol.app.cli import main
from tethercontrol.design.files import design_from_dict, load_design
from tethercontrol.design.laws import bind_design
from tethercontrol.design.lqr import zoh
from tethercontrol.design.margins import (
    CROSSING_TOL,
    design_report,
    frequency_grid,
    loop_margin,
    loop_transfers,
    w_plane,
)

LAWS = ["onoff", "rate-damping", "lqr-tension", "lqr-reel-rate"]
CASES = ["paper-1km-two", "paper-100km-two"]

@pytest.fixture(scope="module")
def laws():
    return {(law, case): bind_design(load_design(law), tc.case(case))
            for law in LAWS[1:] for case in CASES}


def _no_constants(text):
    def refuse(name):
        raise ValueError(f"non-strict JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def _at(loop, omega):
    """The loop's response at real frequencies, evaluated directly (z = exp(j omega T))."""
    w = np.atleast_1d(np.asarray(omega, float))
    x = np.exp(1j * w * loop.dt) if loop.dt else 1j * w
    return np.array([complex(loop(v)) for v in x])


def _modal_response(loop, omega):
    """The loop's response from its eigendecomposition, vectorized over many frequencies and
    independent of python-control's evaluation: L(z) = C V diag(1/(z - lambda)) V^-1 B + D."""
    ss = control.ss(loop)
    lam, V = np.linalg.eig(ss.A)
    left = (ss.C @ V).ravel()
    right = np.linalg.solve(V, ss.B).ravel()
    x = np.exp(1j * np.asarray(omega, float) * loop.dt) if loop.dt else 1j * np.asarray(omega)
    return (left * right) @ (1.0 / (x[None, :] - lam[:, None])) + ss.D[0, 0]


def _none_if_inf(v):
    return None if not np.isfinite(v) else pytest.approx(float(v), rel=1e-12)


# --- margins are python-control's ---------------------------------------------------------------

@pytest.mark.parametrize("case", CASES)
def test_continuous_margins_equal_control_stability_margins(case, continuous_design_text):
    law = bind_design(design_from_dict(tomllib.loads(continuous_design_text)), tc.case(case))
    for L in loop_transfers(law):
        assert L.dt == 0
        m = loop_margin(L, law.scaling.orbital_rate_rad_s)
        gm, pm, _, wpc, wgc, _ = control.stability_margins(L)
        assert m["gain_margin"] == _none_if_inf(gm)
        assert m["phase_margin_deg"] == _none_if_inf(pm)
        assert m["phase_crossover_omega"] == _none_if_inf(wpc)
        assert m["gain_crossover_omega"] == pytest.approx(wgc, rel=1e-12)
        every = control.stability_margins(L, returnall=True)
        assert m["all_phase_margins_deg"] == pytest.approx(list(every[1]), rel=1e-12)
        assert m["all_gain_crossovers_omega"] == pytest.approx(list(every[4]), rel=1e-12)
        assert m["method"] == "control.stability_margins on the loop"


@pytest.mark.parametrize("law", LAWS[1:])
@pytest.mark.parametrize("case", CASES)
def test_sampled_margins_equal_control_stability_margins_on_the_w_plane(laws, law, case):
    ctrl = laws[law, case]
    T = ctrl.period
    for L in loop_transfers(ctrl):
        assert L.dt == pytest.approx(T)
        m = loop_margin(L, ctrl.scaling.orbital_rate_rad_s)
        gm, pm, _, wpc, wgc, _ = control.stability_margins(w_plane(L))
        assert m["gain_margin"] == _none_if_inf(gm)
        assert m["phase_margin_deg"] == _none_if_inf(pm)
        # frequencies back from the w-plane: omega = (2/T) atan(nu T / 2)
        assert m["gain_crossover_omega"] == pytest.approx(2 / T * math.atan(wgc * T / 2), rel=1e-12)
        if np.isfinite(gm):
            assert m["phase_crossover_omega"] == pytest.approx(2 / T * math.atan(wpc * T / 2),
                                                               rel=1e-12)
        assert m["crossings_verified"] is True


@pytest.mark.parametrize("law", LAWS[1:])
@pytest.mark.parametrize("case", CASES)
def test_reported_crossings_are_crossings_of_the_sampled_loop(laws, law, case):
    # independent of python-control's root finding: evaluate L(exp(j omega T)) at each crossing
    ctrl = laws[law, case]
    for L in loop_transfers(ctrl):
        m = loop_margin(L, ctrl.scaling.orbital_rate_rad_s)
        assert m["all_gain_crossovers_omega"], "every shipped loop crosses |L| = 1"
        for w in m["all_gain_crossovers_omega"]:
            # python-control finds crossings as polynomial roots, whose accuracy follows their
            # conditioning (1.3e-8 in |L| for the 100 km rate-damping loop, whose gain moved by
            # 4e-16 when it was rewritten for N tethers): hold them to the bound that the
            # product's own `crossings_verified` states
            assert abs(_at(L, w)[0]) == pytest.approx(1.0, abs=CROSSING_TOL)
        phase = np.degrees(np.angle(_at(L, m["gain_crossover_omega"])[0]))
        assert (phase - m["phase_at_gain_crossover_deg"] + 180) % 360 - 180 == pytest.approx(0, abs=1e-6)
        assert (m["phase_margin_deg"] - phase - 180 + 180) % 360 - 180 == pytest.approx(0, abs=1e-6)
        for g, w in zip(m["all_gain_margins"], m["all_phase_crossovers_omega"], strict=True):
            v = _at(L, w)[0]
            assert v.real < 0 and abs(v.imag) <= 1e-6 * abs(v)
            assert g == pytest.approx(1 / abs(v), rel=1e-6)


def test_w_plane_equivalent_has_the_same_frequency_response(laws):
    L = loop_transfers(laws["lqr-reel-rate", "paper-1km-two"])[1]
    T = L.dt
    omega = np.array([1e-3, 0.7, 1.729, 8.8, 430.0, 2000.0])
    nu = 2 / T * np.tan(omega * T / 2)
    G = np.asarray(control.frequency_response(w_plane(L), nu).complex).ravel()
    assert G == pytest.approx(_at(L, omega), rel=1e-9)


def test_python_control_on_the_sampled_loop_itself_misplaces_the_crossovers(laws):
    # Why the w-plane: at a 1 s sample period all poles and zeros sit within 2e-3 of z = 1 and
    # the z-polynomials of control.stability_margins lose their digits (python-control issue
    # #523). If this starts to fail, python-control finds them now and the detour may go.
    L = loop_transfers(laws["lqr-tension", "paper-1km-two"])[1]
    _, _, _, _, wgc, _ = control.stability_margins(L, returnall=True, method="poly")
    true = loop_margin(L, 1.18e-3)["all_gain_crossovers_omega"]
    assert true == pytest.approx([0.9336, 23.581], rel=1e-4)
    assert np.min(np.abs(np.asarray(wgc) / true[0] - 1.0)) > 0.5  # the crossover at 0.93 is missed
    assert np.min(np.abs(np.abs(_at(L, wgc)) - 1.0)) > 1e-3  # and those it gives are not ones


# --- reading the margins ------------------------------------------------------------------------

def test_negative_phase_margin_of_a_stable_loop_is_a_lead(laws):
    ctrl = laws["lqr-tension", "paper-1km-two"]
    r = design_report(ctrl.design, ctrl.system, ctrl)
    assert r["closed_loop"]["stable_except_uncontrollable"] is True
    m = r["margins"][1]
    # L sits at +38 deg at its gain crossover: 142 deg of lead (218 of lag) from -180
    assert m["phase_margin_deg"] == pytest.approx(-142.0, abs=0.05)
    assert m["phase_margin_kind"] == "lead"
    assert m["phase_at_gain_crossover_deg"] == pytest.approx(38.0, abs=0.05)
    assert r["margins"][0]["phase_margin_kind"] == "lag"


def _scaled_loop_stable(ctrl, j, k):
    """Is the sampled closed loop stable with loop j's gain multiplied by k (the others nominal)?"""
    from tethercontrol.linear.controllability import controllable_part

    Ac, Bc, Tc, _, _, _ = controllable_part(np.asarray(ctrl.plant.A), np.asarray(ctrl.plant.B))
    Kc = np.real(ctrl.gain @ Tc)
    Ad, Bd = zoh(Ac, Bc, ctrl.period)
    scale = np.ones(Kc.shape[0])
    scale[j] = k
    return np.max(np.abs(np.linalg.eigvals(Ad - Bd @ np.diag(scale) @ Kc))) < 1.0


@pytest.mark.parametrize("law, case", [("lqr-reel-rate", "paper-1km-two"),
                                       ("rate-damping", "paper-1km-two"),
                                       ("lqr-tension", "paper-1km-two"),
                                       ("rate-damping", "paper-100km-two")])
def test_stable_gain_range_is_where_the_closed_loop_is_stable(laws, law, case):
    # the range comes from every phase crossover, including the Nyquist frequency (z = -1),
    # where python-control's gain margin does not look; check it on the closed-loop eigenvalues
    ctrl = laws[law, case]
    for j, L in enumerate(loop_transfers(ctrl)):
        lo, hi = loop_margin(L, 1.18e-3)["stable_gain_range"]
        assert _scaled_loop_stable(ctrl, j, 1.0)
        if lo > 0:
            assert _scaled_loop_stable(ctrl, j, lo * 1.001) and not _scaled_loop_stable(ctrl, j, lo * 0.999)
        if hi is not None:
            assert _scaled_loop_stable(ctrl, j, hi * 0.999) and not _scaled_loop_stable(ctrl, j, hi * 1.001)


def test_gain_reduction_margin_and_the_nyquist_end(laws):
    # rate damping at 1 km: tether 1 tolerates 3.8 % more gain, tether 2 3.6 % less (a
    # gain-reduction margin: its loop stabilizes an open loop that is unstable)
    m1, m2 = design_report(load_design("rate-damping"), tc.case("paper-1km-two"))["margins"]
    assert m1["gain_margin"] == pytest.approx(1.0381, abs=1e-4) and m1["gain_margin_kind"] == "increase"
    assert m2["gain_margin"] == pytest.approx(0.9640, abs=1e-4) and m2["gain_margin_kind"] == "reduction"
    assert m2["stable_gain_range"][0] == m2["gain_margin"]
    # the LQR's only gain limit is at the Nyquist frequency: python-control says inf there
    m = loop_margin(loop_transfers(laws["lqr-tension", "paper-1km-two"])[0], 1.18e-3)
    assert m["gain_margin"] is None
    assert m["stable_gain_range"][1] == pytest.approx(17.0, rel=2e-3)
    assert m["stable_gain_range_omega"][1] == pytest.approx(m["nyquist_omega"])


@pytest.mark.parametrize("law", LAWS[1:])
def test_stability_margin_is_the_minimum_of_1_plus_l_over_the_whole_axis(laws, law):
    ctrl = laws[law, "paper-1km-two"]
    for L in loop_transfers(ctrl):
        m = loop_margin(L, 1.18e-3)
        dense = np.concatenate([np.logspace(-6, np.log10(math.pi / L.dt), 200_000),
                                [math.pi / L.dt]])
        d = np.abs(1 + _modal_response(L, dense))
        probe = dense[::20_000]  # the modal form against a direct evaluation, a few points
        np.testing.assert_allclose(_modal_response(L, probe), _at(L, probe), rtol=1e-8, atol=1e-12)
        assert m["stability_margin"] <= d.min() * (1 + 1e-9)
        assert m["stability_margin"] == pytest.approx(d.min(), rel=1e-5)
        assert m["peak_sensitivity"] == pytest.approx(1 / m["stability_margin"])


# --- the Bode grid --------------------------------------------------------------------------------

@pytest.mark.parametrize("case", CASES)
def test_frequency_grid_is_small_and_resolves_every_resonance(laws, case):
    loops = loop_transfers(laws["lqr-reel-rate", case])
    omega = frequency_grid(loops)
    assert omega.size < 1500  # against 20,000 uniform points before
    assert omega[-1] == pytest.approx(math.pi / loops[0].dt)
    checked = 0
    for L in loops:
        mag = np.abs(_at(L, omega))
        for p in L.poles():
            s = np.log(complex(p)) / L.dt
            wn = abs(s)
            if wn < 1e-6 or s.imag < 1e-9 * wn or abs(s.real) / wn > 0.1:
                continue  # each pair once; real poles, integrators, broad bumps: the base grid's
            zeta = abs(s.real) / wn
            # a resonance: a peak of |L| within 3 half-bandwidths, well above the window's ends
            local = wn * (1 + np.linspace(-3 * zeta, 3 * zeta, 2001))
            ref = np.abs(_at(L, local))
            i = int(np.argmax(ref))
            if i in (0, local.size - 1) or ref[i] < 1.5 * max(ref[0], ref[-1]):
                continue  # no peak here (a zero nearby cancels it)
            res = scipy.optimize.minimize_scalar(lambda w, L=L: -abs(_at(L, w)[0]),
                                                 bounds=(local[i - 1], local[i + 1]),
                                                 method="bounded", options={"xatol": 1e-14 * wn})
            near = (omega >= local[0]) & (omega <= local[-1])
            assert mag[near].max() == pytest.approx(-res.fun, rel=2e-3)
            checked += 1
    # pitch (zeta 0.002 at 100 km) in both loops; at 1 km the elastic mode, and pitch in loop 2
    assert checked >= 2


# --- the design report --------------------------------------------------------------------------

@pytest.mark.parametrize("law", ["rate-damping", "lqr-tension", "lqr-reel-rate"])
@pytest.mark.parametrize("case", CASES)
def test_linear_designs_are_stable_and_report_uncontrollable_roll(laws, law, case):
    r = design_report(load_design(law), tc.case(case), laws[law, case])
    cl = r["closed_loop"]
    assert cl["stable_except_uncontrollable"] is True
    assert cl["stable"] is False  # the uncontrollable roll stays undamped
    assert cl["max_abs_discrete_eigenvalue_controllable"] < 1.0
    # in-plane attachment points: tether forces have no out-of-plane part at the vertical
    assert [u["name"] for u in r["uncontrollable"]] == ["roll"]
    assert len(r["margins"]) == 2 and r["gain"]["matrix"]
    if law.startswith("lqr"):
        # LQR loops keep their distance from -1 (the stability margin min |1 + L|)
        assert all(m["stability_margin"] > 0.2 for m in r["margins"])
    else:
        # rate damping's gain grows as L^2 / c: it is only nominally stable, at 100 km barely
        assert all(m["stability_margin"] < 0.05 for m in r["margins"])


def test_reel_rate_lqr_damps_the_longitudinal_mode():
    # the paper's open problem: "some sort of vibration control may be necessary"
    r = design_report(load_design("lqr-reel-rate"), tc.case("paper-100km-two"))
    lon = [m for m in r["closed_loop"]["modes"] if m["name"] == "longitudinal"]
    assert lon and lon[0]["damping_ratio"] > 0.2
    open_lon = [m for m in r["open_loop"]["modes"] if m["name"] == "longitudinal"]
    assert open_lon[0]["damping_ratio"] == 0.0


def test_roll_is_controllable_with_out_of_plane_offsets():
    s = tc.load_case("paper-100km-two", ["tether.1.attachment_m=[3.0, 0.0, 5.0]",
                                         "tether.2.attachment_m=[-3.0, 0.0, -5.0]"])
    r = design_report(load_design("lqr-tension"), s)
    assert r["uncontrollable"] == []
    assert r["closed_loop"]["stable"] is True and r["closed_loop"]["stable_except_uncontrollable"]


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("case", CASES)
def test_cli_design_json_is_strict(capsys, tmp_path, law, case):
    assert main(["design", law, "--case", case, "--json", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    data = _no_constants(out)  # raises on Infinity or NaN
    assert out.count("\n") == 1
    if data["actuator"]["kind"] == "tension":
        assert data["actuator"]["reel_rate_max_m_s"] is None  # infinite: not limited
    if data["margins"]:
        assert all(m["gain_margin"] is None or m["gain_margin"] > 0 for m in data["margins"])


def test_cli_design_json(capsys, tmp_path):
    assert main(["design", "lqr-tension", "--case", "paper-1km-two", "--json",
                 "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("controller", "case", "gain", "open_loop", "closed_loop", "uncontrollable", "margins"):
        assert key in data
    for loop in ("open_loop", "closed_loop"):
        assert all(len(e) == 2 for e in data[loop]["eigenvalues"])
        assert {"name", "omega", "damping_ratio", "shape"} <= set(data[loop]["modes"][0])
    assert (tmp_path / "loop_bode.png").stat().st_size > 10_000


def test_cli_design_table_and_simulate_closed_loop(capsys, tmp_path):
    assert main(["design", "onoff", "--case", "paper-1km-two", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "uncontrollable: roll" in out and "nonlinear switching law" in out
    assert main(["simulate", "paper-1km-two", "--controller", "onoff", "--orbits", "0.3",
                 "--out", str(tmp_path / "cl")]) == 0
    out = capsys.readouterr().out
    assert "controller onoff" in out
    header = (tmp_path / "cl" / "history.csv").read_text().splitlines()[0].split(",")
    assert "tension_cmd_1_n" in header and "switch_state" in header
    assert (tmp_path / "cl" / "actuators.png").exists()
    assert main(["simulate", "paper-1km-two", "--controller", "nope"]) == 2
    assert "unknown controller 'nope'" in capsys.readouterr().err


def test_cli_design_prints_margins_as_an_engineer_reads_them(capsys, tmp_path):
    assert main(["design", "lqr-tension", "--case", "paper-1km-two", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "stable except the uncontrollable modes (roll): True" in out
    assert "phase margin      -142.0 deg" in out and "python-control's sign for a lead" in out
    assert "a phase lead of 142.0 deg (or a lag of 218.0 deg)" in out
    assert "the Nyquist frequency 2662" in out and "min|1+L| = 0.94" in out
    assert main(["design", "rate-damping", "--case", "paper-1km-two", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "gain margin       0.964 (-0.319 dB)" in out and "gain-REDUCTION margin" in out
    assert "gain margin       1.038 (+0.325 dB)" in out and "nearly on -1, fragile" in out
    # no uncontrollable mode: no "except" in the verdict
    s = ["--set", "tether.1.attachment_m=[3.0, 0.0, 5.0]", "--set", "tether.2.attachment_m=[-3.0, 0.0, -5.0]"]
    assert main(["design", "lqr-tension", "--case", "paper-100km-two", "--out", str(tmp_path)] + s) == 0
    out = capsys.readouterr().out
    assert "(continuous equivalent; stable: True)" in out and "except" not in out
    assert "uncontrollable:" not in out
