"""Each analysis run short, its metrics checked against the paper's statements it reproduces.

Each analysis runs once per test process (:func:`_result`): its own test checks the metrics, and
``run_all``'s test writes every note and figure from the same results. The file's tests run in
one pytest-xdist worker (``make test`` passes ``--dist loadgroup``) so that they share them.
"""

import functools
import importlib
import math

import numpy as np
import pytest

from analyses import (
    fig2_tension_100km,
    fig7_pitch_roll_four_tethers,
    fig8_controlled_retrieval,
    run_all,
)

pytestmark = pytest.mark.xdist_group("analyses")

#: each analysis's short run: as long as its test's assertions need
SHORT = {
    "fig2_tension_100km": {},  # the figure's own 2 orbits: the mean needs whole cycles
    "fig3_tension_1km": {},
    "fig4_pitch_retrieval_1km": dict(orbits=1.25, points_per_orbit=1000),
    "fig5_tension_retrieval_100km": dict(orbits=0.5, points_per_orbit=1000),
    "fig6_onoff_1km": dict(orbits=3.0, points_per_orbit=1000),
    # short: 2 orbits (the required 4-orbit bounds are tested in tests/test_roll_control.py)
    "fig7_pitch_roll_four_tethers": dict(orbits=2.0, points_per_orbit=300),
    # short: 0.5 orbit of each run (the 2-orbit table is in the note)
    "fig8_controlled_retrieval": dict(orbits=0.5, points_per_orbit=300),
    # short: 2 orbits, the cut at 0.5, two laws (every law is held to the guide's bounds for 3
    # orbits in tests/test_faults.py)
    "fig9_tether_cut": dict(orbits=2.0, points_per_orbit=300,
                            laws=(None, "lqr-reel-rate", "onoff")),
    # short: 1 orbit, two eccentricities (tests/test_eccentric.py holds the dumbbell to 1 %)
    "fig10_eccentric": dict(orbits=1.0, points_per_orbit=300, eccentricities=(0.0, 0.05)),
    "study_drag": dict(altitudes_m=np.array([100e3, 150e3, 200e3])),
    "study_modes_vs_length": dict(lengths_m=np.logspace(1, 5, 9), offsets_m=np.logspace(-1, 2, 5)),
    "study_pitch_vs_amplitude": dict(orbits=2.0, rates=np.array([1e-6, 1e-3, 0.03, 0.3])),
    "study_retrieval_modes": dict(orbits=1.0, n_frozen=5),
    "study_controllers": dict(orbits=4.0, points_per_orbit=2000, laws=("lqr-reel-rate",),
                              cases=("paper-100km-two",)),
    "study_estimation": dict(orbits=1.0, laws=("lqr-reel-rate",), cases=("paper-100km-two",)),
    "study_nees_criterion": dict(orbits=2.0, runs=4, seeds=20),
    "study_bead_convergence": dict(orbits=0.05),
    # short: two faults (each kind is held to the guide's bounds in tests/test_sensor_faults.py)
    "study_sensor_faults": dict(orbits=1.2, points_per_orbit=200, faults=("stuck", "bias 0.05 N"),
                                ukf=False),
    # short: 1.5 orbits at 1 km, the tension pair and the tightest limit (the reel pair is held
    # to its LQR in tests/test_mpc.py). Its "last orbit" [0.5, 1.5] overlaps the first by half:
    # the tight run's swing ratio is 0.34 there (0.06 in 2 orbits), against the test's 0.5
    "study_mpc": dict(orbits=1.5, points_per_orbit=200, cases=("paper-1km-two",),
                      pairs=(("lqr-tension", "mpc-tension"),), tight=(0.35,)),
    "study_bead_robustness": dict(orbits=2.0, points_per_orbit=100,
                                  laws=("lqr-reel-rate", "lqr-tension"), cases=("100km",)),
}


#: each analysis's own ``run`` (the run_all test replaces them with :func:`_result`)
_RUN = {name: importlib.import_module(f"analyses.{name}").run for name in SHORT}


@functools.cache
def _result(name):
    """``(metrics, figures)`` of analysis ``name`` run with :data:`SHORT`, once per process."""
    return _RUN[name](**SHORT[name])


def test_fig2_mean_tensions_and_sharing():
    m, figs = _result("fig2_tension_100km")
    # Paper, Results: ~63 N single, ~31.5 N per tether (rounded 3 m Omega^2 L)
    assert m["single_mean_total_n"] == pytest.approx(63.0, rel=0.01)
    assert m["two_mean_per_tether_n"] == pytest.approx([31.5, 31.5], rel=0.01)
    assert m["two_load_share_ratio"] == pytest.approx(1.0, abs=0.01)
    # starting at the length that carries the initial rates, the elastic part nearly vanishes
    assert m["single_quiet_elastic_rms_n"] < 0.1 * m["single_elastic_rms_n"]
    assert set(figs) == {"tension"}
    note = fig2_tension_100km.note(m)
    assert "| mean total tension, single tether |" in note and "Where we differ" in note


def test_fig3_load_transfers_match_twice_pitch_frequency():
    m, _ = _result("fig3_tension_1km")
    # Paper, Results: 0.63 N mean; load wholly on one tether, transferred about twice per pitch
    # period; two-tether pitch frequency slightly higher, swing marginally smaller.
    assert m["two_mean_total_n"] == pytest.approx(0.63, rel=0.02)
    assert m["first_one_tether_theta"] < 0.1
    assert m["transfers_per_orbit"] == pytest.approx(m["twice_pitch_cycles_per_orbit"], rel=0.25)
    assert m["pitch_omega_two"] > m["pitch_omega_single"]
    # sqrt(3), lowered by the finite amplitude A = 0.059 rad: alpha'' + 3/2 sin 2 alpha = 0 is a
    # pendulum in 2 alpha, so omega ~ sqrt(3) (1 - A^2 / 4) = sqrt(3) (1 - 9e-4)
    assert m["pitch_omega_single"] == pytest.approx(math.sqrt(3) * (1 - 0.059**2 / 4), rel=2e-4)
    assert m["max_abs_pitch_two_rad"] < m["max_abs_pitch_single_rad"]
    amps = m["elastic_amplitude_per_interval_n"]
    assert len(amps) >= 3 and amps[-1] > amps[0]


def test_fig4_retrieval_pitch_grows():
    m, _ = _result("fig4_pitch_retrieval_1km")
    for tag in ("preset", "matched"):
        for kind in ("single", "two"):
            # Coriolis anti-damping 2 K alpha': the amplitude grows at a rate near K = 0.2
            assert m[f"{tag}_{kind}_growth_rate"] == pytest.approx(0.2, abs=0.05)
        assert m[f"{tag}_two_pitch_omega"] > m[f"{tag}_single_pitch_omega"]
    assert m["final_unstretched_length_m"] == pytest.approx(1000 * math.exp(-0.2 * 2.5 * math.pi),
                                                            rel=1e-6)


def test_fig5_single_carries_twice_each_of_two():
    m, _ = _result("fig5_tension_retrieval_100km")
    e1, e2 = m["matched_early_two_per_tether_n"]
    # Paper: initially the single-tether tension is twice that of each of the two tethers
    assert m["matched_early_single_n"] / ((e1 + e2) / 2) == pytest.approx(2.0, rel=0.02)
    assert e1 == pytest.approx(e2, rel=0.02)


def test_run_all_writes_every_figure_and_note(tmp_path, monkeypatch, capsys):
    assert set(SHORT) == set(run_all.MODULES)
    for name in run_all.MODULES:
        mod = importlib.import_module(f"analyses.{name}")
        monkeypatch.setattr(mod, "run", lambda name=name: _result(name))
    run_all.main(["--out", str(tmp_path), "--jobs", "1"])
    names = {p.name for p in tmp_path.iterdir()}
    index = (tmp_path / "index.md").read_text()
    for stem in run_all.MODULES:
        assert f"{stem}.md" in names
        pngs = [n for n in names if n.startswith(stem) and n.endswith(".png")]
        assert pngs and f"({stem}.md)" in index
        note = (tmp_path / f"{stem}.md").read_text()
        for png in pngs:  # every figure written is shown in its note, and every one shown exists
            assert f"]({png})" in note
        assert {m.split(")")[0] for m in note.split("](")[1:] if m.split(")")[0].endswith(".png")} \
            == set(pngs)
    lines = capsys.readouterr().out.splitlines()
    first = next(m for m in run_all._LONG_FIRST if m in run_all.MODULES)  # (no --long)
    assert lines[0] == f"[1/{len(run_all.MODULES)}] {first} ..."


def test_run_all_in_parallel_processes_writes_the_index_in_the_modules_order(tmp_path,
                                                                               monkeypatch):
    # two of the quickest analyses at their own defaults, each in a worker process
    monkeypatch.setattr(run_all, "MODULES", ("fig3_tension_1km", "fig2_tension_100km"))
    run_all.main(["--out", str(tmp_path), "--jobs", "2"])
    index = (tmp_path / "index.md").read_text().splitlines()
    assert [line.split("](")[1].split(")")[0] for line in index[2:]] == [
        "fig3_tension_1km.md", "fig2_tension_100km.md"]
    for stem in run_all.MODULES:
        assert (tmp_path / f"{stem}.md").read_text().startswith("# ")
        assert (tmp_path / f"{stem}_tension.png").stat().st_size > 10_000


def test_modes_vs_length_study():


    m, figs = _result("study_modes_vs_length")
    # single tether: sqrt(3) and 2 (classical), the taut two-tether pitch rises as L^-3/2 below
    # the crossover length (our estimate omega^2 = 3 + 2 EA c^2 / (m Omega^2 L^3))
    assert m["single_roll"] == pytest.approx([2.0] * 9, rel=1e-9)
    assert m["single_pitch"][-1] == pytest.approx(math.sqrt(3), rel=2e-3)
    assert m["taut_pitch"][0] > 100 and m["taut_pitch"][-1] == pytest.approx(math.sqrt(3), rel=2e-3)
    assert m["max_estimate_error_rel"] < 0.01
    assert 1000 < m["crossover_length_m"] < 2000
    # one slack: a single full tether, so the same longitudinal mode as the single-tether case
    assert m["one_slack_longitudinal"] == pytest.approx(m["single_longitudinal"], rel=1e-6)
    assert "frequencies" in figs


def test_pitch_vs_amplitude_study():


    m, _ = _result("study_pitch_vs_amplitude")
    # below alpha_c the taut linear frequency, above it towards the one-slack limit
    assert m["amplitude_rad"][0] < m["alpha_c_rad"]
    assert m["frequency"][0] == pytest.approx(m["taut_limit"], rel=1e-4)
    assert m["frequency"][-1] < 1.05 * m["one_slack_limit"]
    assert all(a > b for a, b in zip(m["frequency"][1:], m["frequency"][2:], strict=False))
    assert m["frequency"] == pytest.approx(m["estimate"], rel=0.02)
    # the paper's 1 km run: a few per cent above the one-slack limit ("slightly increases")
    assert 1.0 < m["paper_frequency"] / m["one_slack_limit"] < 1.1


def test_retrieval_modes_study():

    m, _ = _result("study_retrieval_modes")
    assert m["frozen_taut_pitch"][-1] > 3 * m["frozen_taut_pitch"][0]
    assert m["frozen_single_pitch"] == pytest.approx([math.sqrt(3)] * 5, rel=2e-3)
    # the nonlinear runs stay near sqrt(3), far below the frozen taut curve
    assert max(m["nonlinear_two_omega"]) < 0.5 * m["frozen_taut_pitch"][-1]


def test_fig6_onoff_damps_pitch():

    m, _ = _result("fig6_onoff_1km")
    # Paper, Fig. 6: "can be damped quite effectively"; uncontrolled, the swing stays (no damping)
    assert m["uncontrolled_amplitude_rad"][2] == pytest.approx(m["uncontrolled_amplitude_rad"][0],
                                                               rel=0.02)
    assert m["reduction_after_one_orbit"] > 10
    # it ends near hanging below one attachment point: asin(5 m / 1 km)
    assert 0 < m["last_orbit_mean_pitch_rad"] < 1.1 * m["hanging_below_one_tether_rad"]


def test_controller_study_table():

    m, figs = _result("study_controllers")
    free = m["table"]["paper-100km-two/uncontrolled"]
    ctl = m["table"]["paper-100km-two/lqr-reel-rate"]
    assert ctl["orbits_to_10pct"] is not None and free["orbits_to_10pct"] is None
    # the reel-rate LQR damps the elastic vibration (the paper's open problem)
    assert ctl["residual_vibration_m"] < 0.1 * free["residual_vibration_m"]
    assert min(ctl["min_tension_n"]) > 0 and ctl["slack_events"] == 0
    assert set(figs) == {"load_transfers", "pitch"}


def test_estimation_study_estimate_fed_matches_truth_fed():

    m, _ = _result("study_estimation")
    key = "paper-100km-two/lqr-reel-rate"
    t = m["table"][f"{key}/truth"]
    for fed in ("ekf", "ekf-plain", "ukf"):
        e = m["table"][f"{key}/{fed}"]
        assert e["last_swing_rad"] == pytest.approx(t["last_swing_rad"], rel=0.05)
        assert not e["diverged"] and e["rms_alpha_error_rad"] < 1e-3
        assert e["loop"] == "compiled"


def test_fig9_every_law_holds_the_subsatellite_through_the_cut():
    m, figs = _result("fig9_tether_cut")
    assert set(m["table"]) == {"uncontrolled", "lqr-reel-rate", "onoff"}
    for t in m["table"].values():
        assert t["cut_tension_after_n"] == 0.0
        assert t["remaining_strain_over_breaking"] < 1.0
        lo, hi = t["distance_after_over_rest"]
        assert 0.9 < lo <= hi < 1.1
        # (closed loop: at the first 1 s controller sample at or after 0.5 orbit)
        assert 0.5 <= t["cut_at_orbits"] < 0.5 + 1.0 / 5300.0
    # the laws damp what the one tether reaches: the last swing is a fraction of the first
    for law in ("lqr-reel-rate", "onoff"):
        t = m["table"][law]
        assert t["last_orbit_swing_rad"] < 0.5 * t["first_orbit_swing_rad"]
    assert "cut" in figs


def test_fig7_every_law_reduces_pitch_and_roll_on_four_tethers():
    m, figs = _result("fig7_pitch_roll_four_tethers")
    assert m["roll_controllable_tension"] is True
    for law in fig7_pitch_roll_four_tethers.LAWS:
        assert m[law]["alpha_ratio"] < 0.5 and m[law]["gamma_ratio"] < 0.7, law
    # uncontrolled, nothing decays
    assert m["uncontrolled"]["gamma"][-1] > 0.8 * m["uncontrolled"]["gamma"][0]
    assert set(figs) == {"pitch_roll"}
    assert "| `onoff` |" in fig7_pitch_roll_four_tethers.note(m)


def test_fig8_retrieval_and_deployment_stay_inside_the_bounds_early():
    m, figs = _result("fig8_controlled_retrieval")
    for name, d in m["runs"].items():
        assert d["max_alpha_rad"] <= 0.15 and d["max_gamma_rad"] <= 0.3, name
        # taut but for moments (the start holds most of it: 3.6 % of the first half orbit, at
        # most, against 0.6-1 % over the whole runs), reel commands well inside their limit
        assert d["slack_fraction"] < 0.05 and d["max_reel_rate_m_s"] < 0.5 * d["reel_rate_limit_m_s"]
    # uncontrolled, the 1 km retrieval has left the bound within half an orbit
    assert m["uncontrolled_1km"]["max_alpha_rad"] > 0.15
    assert set(figs) == {"retrieval"}
    assert "| `paper-retrieval-1km-two` |" in fig8_controlled_retrieval.note(m)


def test_bead_convergence_study():

    m, figs = _result("study_bead_convergence")
    for c in m["convergence"].values():
        for p in ("inplane", "outofplane"):
            w, lim = np.array(c["omega"][p]), np.array(c["limit"][p])
            err = np.abs(w / lim - 1.0)  # (n, k): falling with n, 1 / n^2
            assert np.all(np.diff(err[1:], axis=0) < 0)
            assert err[-1, 0] < 1e-3 and err[2, 0] < 1e-2  # 32 beads, and the default 8
    for d in m["static"].values():  # the tether's weight at the orbiter (derived in the note)
        assert d["model_n"] == pytest.approx(d["ours_n"], rel=5e-3)
    assert m["static"]["100km"]["model_n"] > 1.1 * m["static"]["100km"]["paper_n"]
    assert set(figs) == {"convergence", "shape"}


def test_bead_robustness_study_reel_rate_law_and_its_operating_point():

    m, figs = _result("study_bead_robustness")
    c = m["cases"]["100km"]
    reel = c["lqr-reel-rate"]
    # The study's findings, each against its own reference run rather than a recorded number:
    # the law damps pitch with mass as it does on the massless plant (the reference), once its
    # operating point carries the tether's weight; bound to the massless model's operating point
    # it damps about half as well; fed by the massless EKF it damps nearly as well as fed by
    # the truth (the estimate reads the weight as stretch, a bias the law tolerates)
    assert reel["massless"]["ratio"] < 0.5  # the law itself damps (2 orbits, 100 km)
    assert reel["beads"]["ratio"] == pytest.approx(reel["massless"]["ratio"], rel=0.05)
    assert reel["beads_as_designed"]["ratio"] > 1.5 * reel["beads"]["ratio"]
    assert c["ekf"]["beads"]["ratio"] < 1.25 * reel["beads"]["ratio"]
    # the tension law breaks a tether with mass (the study's finding; docs, "Tethers with mass")
    assert "breaking strain" in c["lqr-tension"]["beads"]["failed"]
    assert "breaking strain" not in str(c["lqr-tension"]["massless"]["failed"])


def test_nees_criterion_study_recovers_a_known_persistence():
    # NEES traces of a known persistence (6-state Gaussian AR(1) errors whose NEES keeps half its
    # correlation over 0.2 orbit): the study's measurement finds it, and its consistent model
    # filter is inside the 95 % bounds at 95 % of times when its errors are white, while with
    # persistence fewer seeds pass the >= 90 % test (the chi-square bounds are the reference)
    from analyses import study_nees_criterion as st

    rng = np.random.default_rng(5)
    runs, times, span, half = 40, 2000, 2.0, 0.2
    rho = np.sqrt(0.5) ** (span / times / half)
    e = rng.standard_normal((runs, 6))
    nees = np.empty((runs, times))
    for k in range(times):
        nees[:, k] = np.sum(e * e, axis=1)
        e = rho * e + np.sqrt(1 - rho * rho) * rng.standard_normal(e.shape)
    lags = np.arange(0, 1000, 5)
    corr = st.autocorrelation(nees, lags)
    assert st.half_lag(lags * span / times, corr) == pytest.approx(half, rel=0.2)
    white = st.consistent_fractions(1e-6, np.random.default_rng(1), 20, times=200)
    assert np.mean(white) == pytest.approx(0.95, abs=0.01)
    slow = st.consistent_fractions(1.0, np.random.default_rng(1), 200, times=200)
    assert np.all(white >= 0.9) and np.mean(slow >= 0.9) < 0.95


def test_nees_criterion_note_reads_the_spread_against_the_model():
    # the note calls a few runs overconfident only where a test at 5 % says so: model Monte
    # Carlos of as many runs spreading as much, or having a run as large, in under 5 % of draws
    from analyses import study_nees_criterion as st

    m = {"runs": 24, "model_p_spread": 0.2, "model_p_max": 0.17}
    assert "not told apart" in st._spread_reading(m)
    assert "overconfident" in st._spread_reading({**m, "model_p_spread": 0.01})
    assert "overconfident" in st._spread_reading({**m, "model_p_max": 0.04})


def test_sensor_faults_are_flagged_and_the_watch_keeps_the_estimate():
    m, figs = _result("study_sensor_faults")
    t = m["table"]
    clean = t["fault-free"]["on"]
    for label in ("stuck", "bias 0.05 N"):
        on, off = t[label]["on"], t[label]["off"]
        # the guide's bounds: flagged within 0.1 orbit, no divergence, the swing held
        assert 0.0 < on["flagged_after_s"] <= 0.1 * m["period_s"] and not on["diverged"]
        assert on["swing_over_fault_free"] <= 1.5
        # without the watch the faulty readings are taken: flagged never, the estimate worse
        # (the stuck one's lost: the ekf's fading follows it; tests/test_sensor_faults.py)
        assert off["flagged_after_s"] is None
        if label == "stuck":
            assert off["lost_at_orbits"] is not None
        else:
            assert off["rms_alpha_error_last_rad"] > 2 * on["rms_alpha_error_last_rad"]
        assert on["rms_alpha_error_last_rad"] < 1.5 * clean["rms_alpha_error_last_rad"]
    assert set(figs) == {"faults"}


def test_mpc_holds_its_limits_and_damps_as_the_lqr():
    m, figs = _result("study_mpc")
    t = m["table"]
    for key in ("paper-1km-two mpc-tension", "paper-1km-two mpc-tension, 0.35 N"):
        assert t[key]["commands_outside_limits"] == 0 and t[key]["mpc"]["fallbacks"] == 0
    # from the paper's start the LQR commands a tether below zero, which the servo clips
    assert t["paper-1km-two lqr-tension"]["commands_outside_limits"] > 0
    a, b = t["paper-1km-two lqr-tension"], t["paper-1km-two mpc-tension"]
    assert b["last_orbit_swing_rad"] <= a["last_orbit_swing_rad"] * (1 + 1e-3)
    assert t["paper-1km-two mpc-tension, 0.35 N"]["decay"] < 0.5
    assert set(figs) == {"mpc"}


def test_fig10_eccentricity_drives_pitch_as_the_dumbbell_and_the_law_takes_part_out():
    m, figs = _result("fig10_eccentric")
    t = m["table"]
    assert t["0"]["free_max_rad"] < 1e-9  # circular, from rest at the vertical: no swing
    e5 = t["0.05"]
    assert e5["free_vs_dumbbell_rad"] <= 0.01 * e5["dumbbell_max_rad"]
    assert 0.07 < e5["free_max_rad"] < 0.085  # (Modi and Brereton's dumbbell: about 0.08 rad)
    assert e5["lqr_last_orbit_rad"] < e5["free_last_orbit_rad"]
    assert set(figs) == {"pitch"}


def test_drag_study_trails_more_as_the_air_thickens():
    m, figs = _result("study_drag")
    rows = m["rows"]
    alpha = [r["massless"]["alpha_rad"] for r in rows]
    assert alpha[0] > alpha[1] > alpha[2] > 0.0
    # with mass, the tethers' weight holds them nearer the vertical
    assert all(r["mass"]["alpha_rad"] < r["massless"]["alpha_rad"] for r in rows)
    # the tethers carry most of the drag (their lowest scale height: square metres of area)
    assert 0.5 < m["share_100"] < 1.0 and 0.5 < m["share_200"] < 1.0
    assert m["missing"] == [] and set(figs) == {"trailing"}


def test_winch_study_short():
    # the long study (make demo-long) run short: the 100 km pair, lqr-tension, 0.3 orbit. The
    # 2-orbit table of every law and both pairs is in its note; the law through the winch is
    # held to the ideal servo in tests/test_winch_tension.py
    from analyses import study_winch

    m, figs = study_winch.run(orbits=0.3, points_per_orbit=400, pairs=("100 km",),
                              laws=("lqr-tension",))
    t = m["table"]
    servo, winch = t["100 km|massless|servo|lqr-tension"], t["100 km|massless|winch|lqr-tension"]
    assert winch["first_orbit_max_pitch_rad"] == pytest.approx(servo["first_orbit_max_pitch_rad"],
                                                               rel=0.05)
    # with mass, the ideal servo breaks a tether early (measured: 0.026 orbit); the winch holds
    assert t["100 km|with mass|servo|lqr-tension"]["broke_at_orbits"] < 0.1
    heavy = t["100 km|with mass|winch|lqr-tension"]
    assert heavy["broke_at_orbits"] is None and heavy["max_strain_of_breaking"] < 1.0
    note = study_winch.note(m)
    assert "breaks at 0.0261 orbit" in note and "| 100 km | with mass | winch | lqr-tension | no |" in note
    assert set(figs) == {"pitch_tension"}
