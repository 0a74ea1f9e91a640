"""Each analysis run short, its metrics checked against the paper's statements it reproduces."""

import math

import pytest

from analyses import (
    fig2_tension_100km,
    fig3_tension_1km,
    fig4_pitch_retrieval_1km,
    fig5_tension_retrieval_100km,
    run_all,
)


def test_fig2_mean_tensions_and_sharing():
    m, figs = fig2_tension_100km.run()  # the figure's own 2 orbits: the mean needs whole cycles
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
    m, _ = fig3_tension_1km.run()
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
    m, _ = fig4_pitch_retrieval_1km.run(orbits=1.25, points_per_orbit=1000)
    for tag in ("preset", "matched"):
        for kind in ("single", "two"):
            # Coriolis anti-damping 2 K alpha': the amplitude grows at a rate near K = 0.2
            assert m[f"{tag}_{kind}_growth_rate"] == pytest.approx(0.2, abs=0.05)
        assert m[f"{tag}_two_pitch_omega"] > m[f"{tag}_single_pitch_omega"]
    assert m["final_unstretched_length_m"] == pytest.approx(1000 * math.exp(-0.2 * 2.5 * math.pi),
                                                            rel=1e-6)


def test_fig5_single_carries_twice_each_of_two():
    m, _ = fig5_tension_retrieval_100km.run(orbits=0.5, points_per_orbit=1000)
    e1, e2 = m["matched_early_two_per_tether_n"]
    # Paper: initially the single-tether tension is twice that of each of the two tethers
    assert m["matched_early_single_n"] / ((e1 + e2) / 2) == pytest.approx(2.0, rel=0.02)
    assert e1 == pytest.approx(e2, rel=0.02)


def test_run_all_writes_every_figure_and_note(tmp_path, monkeypatch):
    # run_all runs each module's default duration; patch the runs short to keep the test quick
    for mod in (fig2_tension_100km, fig3_tension_1km, fig4_pitch_retrieval_1km,
                fig5_tension_retrieval_100km):
        original = mod.run
        monkeypatch.setattr(mod, "run", lambda original=original: original(
            orbits=0.3, points_per_orbit=500))
    run_all.main(["--out", str(tmp_path)])
    names = {p.name for p in tmp_path.iterdir()}
    for stem in ("fig2_tension_100km", "fig3_tension_1km", "fig4_pitch_retrieval_1km",
                 "fig5_tension_retrieval_100km"):
        assert f"{stem}.md" in names
        assert any(n.startswith(stem) and n.endswith(".png") for n in names)
    assert "index.md" in names
