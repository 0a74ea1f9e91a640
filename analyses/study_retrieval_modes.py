"""Study: frozen-length modes along an exponential retrieval against the nonlinear pitch frequency.

Along the paper's retrieval from 1 km (K = 0.2), each tether length L0(theta) = L0(0) exp(-K theta)
is frozen and the system linearized about its taut rest position (and, for two tethers, about the
one-slack branch alone). The nonlinear runs' local pitch frequency is pi over the orbit angle
between successive zero crossings of the pitch rate. A frozen model leaves out what retrieval adds:
the Coriolis terms 2 (alpha' + 1) l'/l of Eq. (11) (a negative damping 2 K alpha' and a forcing 2 K)
and the tension change of the reeling itself.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from tethercontrol import case, equilibrium, load_case, modes, simulate

from ._common import cli, fmt

STEM = "study_retrieval_modes"


def local_frequency(theta, x):
    """``(theta_mid, omega)``: pi over the spacing of successive zero crossings of ``x``."""
    s = np.sign(x)
    i = np.nonzero(s[1:] * s[:-1] < 0)[0]
    t = theta[i] - x[i] * (theta[i + 1] - theta[i]) / (x[i + 1] - x[i])
    return 0.5 * (t[1:] + t[:-1]), math.pi / np.diff(t)


def frozen_pitch(name, length_m, mode="taut"):
    s = load_case(name, [f"tether.length_m={float(length_m)!r}", "reel.program=constant",
                         "reel.rate_constant=0.0"])
    eq = equilibrium(s, mode)
    return {m.name: m.omega for m in modes(s, eq, branch_only=mode != "taut")}


def run(orbits: float = 1.25, n_frozen: int = 30, points_per_orbit: int = 4000):
    K = case("paper-retrieval-1km-two").reel.rate_constant
    theta_f = np.linspace(0.0, 2 * math.pi * orbits, n_frozen)
    lengths = 1000.0 * np.exp(-K * theta_f)
    taut = [frozen_pitch("paper-retrieval-1km-two", L) for L in lengths]
    single = [frozen_pitch("paper-retrieval-1km-single", L) for L in lengths]
    slack = [frozen_pitch("paper-retrieval-1km-two", L, "slack-1") for L in lengths]
    runs = {k: simulate(case(f"paper-retrieval-1km-{k}"), orbits=orbits,
                        points_per_orbit=points_per_orbit) for k in ("single", "two")}
    local = {k: local_frequency(r.theta, r.alpha_dtheta) for k, r in runs.items()}
    m = {
        "orbits": orbits,
        "frozen_theta": theta_f.tolist(),
        "frozen_length_m": lengths.tolist(),
        "frozen_taut_pitch": [d["pitch"] for d in taut],
        "frozen_single_pitch": [d["pitch"] for d in single],
        "frozen_one_slack_pitch": [d["pitch"] for d in slack],
        "frozen_taut_longitudinal": [d["longitudinal"] for d in taut],
        "nonlinear_single_theta": local["single"][0].tolist(),
        "nonlinear_single_omega": local["single"][1].tolist(),
        "nonlinear_two_theta": local["two"][0].tolist(),
        "nonlinear_two_omega": local["two"][1].tolist(),
    }
    fig = Figure(figsize=(10, 5.5), layout="constrained")
    ax = fig.add_subplot()
    x = theta_f / (2 * math.pi)
    ax.semilogy(x, m["frozen_taut_pitch"], "C0-", label="frozen, two tethers taut: pitch")
    ax.semilogy(x, m["frozen_one_slack_pitch"], "C2--", label="frozen, one slack: pitch")
    ax.semilogy(x, m["frozen_single_pitch"], "k:", label="frozen, single tether: pitch")
    for k, style in (("single", "ks"), ("two", "C3o")):
        ax.semilogy(local[k][0] / (2 * math.pi), local[k][1], style, ms=5,
                    label=f"nonlinear retrieval, {k}: local pitch frequency")
    ax.set_xlabel("orbit angle θ / 2π [orbits]")
    ax.set_ylabel("pitch frequency [orbital rates]")
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_yticks([1.5, 2, 3, 5, 10, 20, 30])
    ax.set_title("Retrieval from 1 km, K = 0.2: frozen-length modes against the nonlinear run")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    sec = ax.secondary_xaxis("top", functions=(lambda o: 1000 * np.exp(-K * 2 * np.pi * o),
                                               lambda L: np.log(1000 / np.maximum(L, 1e-9))
                                               / (2 * np.pi * K)))
    sec.set_xlabel("unstretched length L0 [m]")
    return m, {"pitch": fig}


def note(m) -> str:
    two = np.array(m["nonlinear_two_omega"])
    single = np.array(m["nonlinear_single_omega"])
    return f"""# Study: frozen-length modes along a retrieval from 1 km

`python -m analyses.study_retrieval_modes` ({m['orbits']:g} orbits; L0 from 1000 m to
{fmt(m['frozen_length_m'][-1], 4)} m). Figure: `{STEM}_pitch.png`.

- The frozen taut two-tether pitch frequency climbs as the tethers shorten, from
  {fmt(m['frozen_taut_pitch'][0], 4)} to {fmt(m['frozen_taut_pitch'][-1], 4)} orbital rates, following
  ω² ≈ 3 + 2 EA c²/(m Ω² L³) (see the mode-frequency study). The frozen single-tether and one-slack
  pitch stay at √3 ({fmt(m['frozen_single_pitch'][-1], 5)} and {fmt(m['frozen_one_slack_pitch'][-1], 5)}
  at the end).
- The nonlinear runs do not follow the taut curve: their local pitch frequency is
  {fmt(float(np.min(two)), 3)} to {fmt(float(np.max(two)), 3)} for two tethers and
  {fmt(float(np.min(single)), 3)} to {fmt(float(np.max(single)), 3)} for one (two tethers higher
  throughout, as the paper says). The swing (tens of degrees, see Fig. 4) is hundreds of times
  α_c = (static stretch)/c, so the two-tether system lives on its one-slack branch; the taut modes
  describe only swings below α_c.
- Both runs sit below √3, which no frozen-length linearization about the vertical contains: a
  swing of amplitude A softens the gravity-gradient pendulum α'' + (3/2) sin 2α = 0 to about
  √3 (1 - A²/4) (5 % at A = 0.45 rad), and retrieval adds the Coriolis terms 2(α' + 1) l'/l of
  Eq. (11), a forcing 2K that moves the libration centre and an anti-damping 2Kα' that makes the
  swing grow.
"""


main = cli(run, note, STEM, "Frozen-length modes along a retrieval from 1 km.", 1.25)

if __name__ == "__main__":
    main()
