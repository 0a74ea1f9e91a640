"""Paper Fig. 2: tension with time at 100 km, single tether against two tethers.

Paper statements (Results and Discussion): apart from low-frequency variations due to the rotational
motion there are significant high-frequency elastic oscillations in the two-tether case, too small
to see for the single tether; the load is shared fairly evenly by the two tethers; the mean tension
is ``3 m Omega^2 L``, about 63 N (31.5 N per tether).
"""

from __future__ import annotations

from matplotlib.figure import Figure

from tethercontrol import case, equilibrium_length_m, load_case, simulate
from tethercontrol.results.plotting import plot_tension, steady_tension_n

from ._common import cli, fmt, high_frequency_rms, plot_both_tethers

STEM = "fig2_tension_100km"
#: window of the moving average that separates the elastic part: 0.5 rad is several elastic
#: periods (0.1 rad at 100 km) and a seventh of a pitch period (3.6 rad)
WINDOW_THETA = 0.5


def run(orbits: float = 2.0, points_per_orbit: int = 2000):
    """Simulate both 100 km cases; return ``(metrics, figures)``."""
    single = simulate(case("paper-100km-single"), orbits=orbits, points_per_orbit=points_per_orbit)
    two = simulate(case("paper-100km-two"), orbits=orbits, points_per_orbit=points_per_orbit)
    m = {
        "orbits": orbits,
        "single_mean_total_n": float(single.tension_n.sum(axis=1).mean()),
        "two_mean_total_n": float(two.tension_n.sum(axis=1).mean()),
        "two_mean_per_tether_n": two.tension_n.mean(axis=0).tolist(),
        "single_steady_3m_omega2_l_n": steady_tension_n(single),
        "two_steady_3m_omega2_l_n": steady_tension_n(two),
        "single_elastic_rms_n": high_frequency_rms(single.theta, single.tension_n.sum(axis=1),
                                                   WINDOW_THETA),
        "two_elastic_rms_per_tether_n": [
            high_frequency_rms(two.theta, two.tension_n[:, j], WINDOW_THETA) for j in range(2)
        ],
        "two_elastic_rms_total_n": high_frequency_rms(two.theta, two.tension_n.sum(axis=1),
                                                      WINDOW_THETA),
        "two_slack_events": len(two.events),
        "single_slack_events": len(single.events),
    }
    t1, t2 = m["two_mean_per_tether_n"]
    m["two_load_share_ratio"] = t1 / t2
    # The same runs started at the length that also carries the centrifugal load of the initial
    # rates (alpha' = gamma' = 0.1), instead of the static stretch: the longitudinal mode starts quiet.
    for key, name in (("single", "paper-100km-single"), ("two", "paper-100km-two")):
        ini = case(name).initial
        quiet_l = equilibrium_length_m(case(name), ini.alpha_rad, ini.gamma_rad,
                                       ini.alpha_dtheta, ini.gamma_dtheta)
        quiet = simulate(load_case(name, [f"initial.length_m={quiet_l!r}"]), orbits=orbits,
                         points_per_orbit=points_per_orbit)
        m[f"{key}_quiet_start_length_m"] = quiet_l
        m[f"{key}_quiet_elastic_rms_n"] = high_frequency_rms(
            quiet.theta, quiet.tension_n.sum(axis=1), WINDOW_THETA)

    fig = Figure(figsize=(10, 7.5), layout="constrained")
    ax_a, ax_b = fig.subplots(2, 1, sharex=True)
    plot_tension(single, ax_a, color="k", label="single tether")
    ax_a.set_title("a) single-tether system")
    ax_a.set_xlabel("")
    plot_both_tethers(ax_b, two, "b) two-tether system (per tether)")
    fig.suptitle(f"Fig. 2 reproduced: tension, L = 100 km, {orbits:g} orbits")
    return m, {"tension": fig}


def note(m) -> str:
    t1, t2 = m["two_mean_per_tether_n"]
    e1, e2 = m["two_elastic_rms_per_tether_n"]
    ratio = m["two_elastic_rms_total_n"] / m["single_elastic_rms_n"]
    return f"""# Fig. 2: tension at 100 km, single against two tethers

Reproduced by `python -m analyses.fig2_tension_100km` ({m['orbits']:g} orbits, presets
`paper-100km-single` and `paper-100km-two`). Figure: `{STEM}_tension.png`.

| quantity | paper | this model |
|---|---|---|
| mean total tension, single tether | about 63 N (= 3 m Ω² L) | {fmt(m['single_mean_total_n'], 4)} N (3 m Ω² L at the mean length: {fmt(m['single_steady_3m_omega2_l_n'], 4)} N) |
| mean tension per tether, two tethers | about 31.5 N each | {fmt(t1, 4)} N and {fmt(t2, 4)} N (ratio {fmt(m['two_load_share_ratio'], 4)}) |
| elastic (high-frequency) tension, RMS | "too small to be visible" (single), "significant" (two) | single: {fmt(m['single_elastic_rms_n'])} N; two: {fmt(e1)} N and {fmt(e2)} N per tether, {fmt(m['two_elastic_rms_total_n'])} N in total ({fmt(ratio)} times the single) |
| slack/taut events | none mentioned | single {m['single_slack_events']}, two {m['two_slack_events']} |
| elastic tension RMS (total), started at the length that carries the initial rates' centrifugal load | | single {fmt(m['single_quiet_elastic_rms_n'])} N (L(0) = {fmt(m['single_quiet_start_length_m'], 7)} m), two {fmt(m['two_quiet_elastic_rms_n'])} N (L(0) = {fmt(m['two_quiet_start_length_m'], 7)} m) |

The elastic part is the tension minus its moving average over {WINDOW_THETA} rad of orbit angle
(several elastic periods, a small fraction of a pitch period).

Reading. The mean tensions agree with the paper's Newtonian value 3 m Ω² L: 150 kg,
Ω = 1.18e-3 rad/s and L = 100 km give 62.7 N, which the paper rounds to 63 N. The load is shared
evenly by the two tethers, as the paper says.

Where we differ. The paper sees significant high-frequency elastic oscillations only in the
two-tether case; we see them in both, of about the same relative size. In our runs they are
excited by the initial condition: the presets fix L(0) at the static stretch
(`length_m = "equilibrium"`) while α' = γ' = 0.1 at θ = 0 add about 7 % to the radial load
((1 + α')² + γ'² - 1 = 0.22 against 3), so the subsatellite
starts off its equilibrium length in both systems. Started at the length that carries that load
(last row), the elastic part almost vanishes in both. In a point-mass model on massless tethers,
10 m offsets at 100 km change the longitudinal dynamics by terms of order (5 m / 100 km)², so we
find no mechanism that would make the two-tether elastic oscillation much larger than the
single-tether one at this length; the difference the paper shows probably comes from an initial
condition or a model detail it does not state (the paper gives no L(0)). The two-tether elastic
frequency is √2 higher than the single-tether one, because the two-tether system has twice the
total cross-section (two 0.5 mm tethers against one).
"""


main = cli(run, note, STEM, "Reproduce the paper's Fig. 2 (tension at 100 km).", 2.0)

if __name__ == "__main__":
    main()
