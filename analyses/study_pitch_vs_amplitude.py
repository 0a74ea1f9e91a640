"""Study: effective pitch frequency of the two-tether system at 1 km against pitch amplitude.

The 1 km two-tether system is piecewise linear in pitch: stiff while both tethers are taut
(|alpha| below alpha_c = static stretch / c), a single offset pendulum once one is slack. Its
frequency therefore depends on the amplitude, between the taut linear limit and the one-slack
one. Nonlinear runs from alpha' (0) = 1e-6 to 0.3 (pure pitch, gamma' = 0) measure it; the paper's
own 1 km run (alpha' = gamma' = 0.1) is marked.

A one-degree-of-freedom estimate is drawn beside them: pitch with the piecewise stiffness
``F(alpha) = w_t^2 alpha`` for ``|alpha| < alpha_c`` and ``w_t^2 alpha_c + w_s^2 (|alpha| -
alpha_c)`` beyond (continuous force), whose period is ``4 int_0^A dalpha / sqrt(2 (V(A) - V))``.
It assumes the tether stretch follows the pitch quasi-statically (the longitudinal mode is 170
times faster) and ignores the roll and the Coriolis coupling to length.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from scipy.integrate import quad

from tethercontrol import case, equilibrium, modes, simulate
from tethercontrol.problem.parameters import InitialState

from ._common import cli, fmt, mean_frequency

STEM = "study_pitch_vs_amplitude"
RATES = np.logspace(-6, math.log10(0.3), 15)


def piecewise_frequency(amplitude, alpha_c, w_taut, w_slack):
    """Angular frequency of ``alpha'' + F(alpha) = 0`` with the piecewise-linear F above."""

    def potential(a):
        a = abs(a)
        if a <= alpha_c:
            return 0.5 * w_taut**2 * a * a
        return (0.5 * w_taut**2 * alpha_c**2 + w_taut**2 * alpha_c * (a - alpha_c)
                + 0.5 * w_slack**2 * (a - alpha_c) ** 2)

    A = amplitude
    va = potential(A)
    # alpha = A sin(phi) removes the square-root singularity at the turning point
    def integrand(phi):
        gap = va - potential(A * math.sin(phi))
        return A * math.cos(phi) / math.sqrt(2.0 * gap) if gap > 0 else 0.0

    kink = math.asin(min(1.0, alpha_c / A))
    quarter = quad(integrand, 0.0, kink, limit=200)[0] + quad(integrand, kink, math.pi / 2,
                                                             limit=200)[0]
    return 2.0 * math.pi / (4.0 * quarter)


def run(orbits: float = 3.0, rates=RATES, points_per_orbit: int = 4000):
    system = case("paper-1km-two")
    eq = equilibrium(system, "taut")
    w_taut = next(m.omega for m in modes(system, eq) if m.name == "pitch")
    slack = equilibrium(system, "slack-1")
    w_slack = next(m.omega for m in modes(system, slack, branch_only=True) if m.name == "pitch")
    # both tethers stay taut while c |alpha| < static stretch
    c = abs(system.tethers[0].attachment_m[2])
    alpha_c = eq.strains[0] * system.tethers[0].length_m / c
    amps, freqs, events = [], [], []
    for rate in rates:
        ini = InitialState(alpha_dtheta=float(rate), length_m=eq.length_m)
        r = simulate(system.replace(initial=ini), orbits=orbits, points_per_orbit=points_per_orbit)
        amps.append(float(np.max(np.abs(r.alpha_rad))))
        freqs.append(mean_frequency(r.theta, r.alpha_rad))
        events.append(len(r.events))
    paper = simulate(system, orbits=orbits, points_per_orbit=points_per_orbit)
    paper_amp = float(np.max(np.abs(paper.alpha_rad)))
    paper_freq = mean_frequency(paper.theta, paper.alpha_rad)
    estimate = [piecewise_frequency(a, alpha_c, w_taut, w_slack) for a in amps]
    m = {
        "orbits": orbits,
        "alpha_dtheta0": list(map(float, rates)),
        "amplitude_rad": amps,
        "frequency": freqs,
        "events": events,
        "estimate": estimate,
        "taut_limit": w_taut,
        "one_slack_limit": w_slack,
        "alpha_c_rad": alpha_c,
        "paper_amplitude_rad": paper_amp,
        "paper_frequency": paper_freq,
        "paper_estimate": piecewise_frequency(paper_amp, alpha_c, w_taut, w_slack),
    }
    fig = Figure(figsize=(10, 5.5), layout="constrained")
    ax = fig.add_subplot()
    ax.semilogx(amps, freqs, "C3o-", label="nonlinear simulation (pure pitch)")
    grid = np.logspace(math.log10(min(amps)), math.log10(max(amps)), 200)
    ax.semilogx(grid, [piecewise_frequency(a, alpha_c, w_taut, w_slack) for a in grid], "k--", lw=1,
                label="1-DOF piecewise-linear estimate")
    ax.axhline(w_taut, color="C0", ls=":", label=f"taut linear limit {w_taut:.3f}")
    ax.axhline(w_slack, color="C2", ls=":", label=f"one-slack linear limit {w_slack:.4f}")
    ax.axvline(alpha_c, color="0.5", lw=0.8, label=f"α_c = stretch / c = {1e3 * alpha_c:.2f} mrad")
    ax.plot([paper_amp], [paper_freq], "k*", ms=12, label="the paper's 1 km run (α' = γ' = 0.1)")
    ax.set_xlabel("pitch amplitude max |α| [rad]")
    ax.set_ylabel("pitch frequency [orbital rates]")
    ax.set_title("Two tethers at 1 km: pitch frequency against amplitude")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    return m, {"frequency": fig}


def note(m) -> str:
    err = np.max(np.abs(np.array(m["estimate"]) / np.array(m["frequency"]) - 1))
    return f"""# Study: pitch frequency against amplitude, two tethers at 1 km

`python -m analyses.study_pitch_vs_amplitude` ({m['orbits']:g} orbits per run). Figure:
`{STEM}_frequency.png`.

- Below α_c = (static stretch)/c = {fmt(1e3 * m['alpha_c_rad'], 3)} mrad both tethers stay taut and
  the pitch rings at the taut linear frequency {fmt(m['taut_limit'], 4)} orbital rates (smallest
  amplitude: {fmt(m['frequency'][0], 4)}).
- Above it the frequency falls towards the one-slack limit {fmt(m['one_slack_limit'], 5)} (one
  tether, 5 m forward: a pendulum below its attachment point), reached only slowly because every
  swing still crosses the stiff taut band near α = 0 (largest amplitude {fmt(m['amplitude_rad'][-1], 3)} rad:
  {fmt(m['frequency'][-1], 4)}).
- The paper's 1 km run (α' = γ' = 0.1, amplitude {fmt(m['paper_amplitude_rad'], 3)} rad) sits at
  {fmt(m['paper_frequency'], 4)}, {fmt(100 * (m['paper_frequency'] / m['one_slack_limit'] - 1), 2)} % above
  the one-slack limit: the "slight increase" of the pitch frequency the paper reports for short
  two-tether systems.
- The 1-DOF piecewise-linear estimate (module docstring) follows the simulations within
  {fmt(100 * err, 2)} % over the whole range, so the amplitude dependence is the piecewise
  stiffness itself, not a coupling to roll or length.
"""


main = cli(run, note, STEM, "Pitch frequency against amplitude, two tethers at 1 km.", 3.0)

if __name__ == "__main__":
    main()
