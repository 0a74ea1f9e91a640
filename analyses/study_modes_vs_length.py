"""Study: linear mode frequencies against tether length and against attachment offset.

For the paper's parameters, the taut, single-tether and one-slack configurations are linearized
about their rest positions (:func:`tethercontrol.linearize`) over tether lengths from 10 m to
100 km, and the two-tether taut configuration over offsets 0.1 m to 100 m at 1 km. The one-slack
configuration of two equal tethers cannot rest (see :mod:`tethercontrol.linear.equilibria`), so its
curve is the linear model of its branch alone (``branch_only=True``): one tether at c = +5 m.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from tethercontrol import equilibrium, load_case, modes

from ._common import cli, fmt

STEM = "study_modes_vs_length"
LENGTHS_M = np.logspace(1, 5, 33)
OFFSETS_M = np.logspace(-1, 2, 25)
EA_ONE_N = 2e11 * math.pi * 0.5e-3**2 / 4  # one 0.5 mm steel tether [N]
MASS, OMEGA = 150.0, 1.18e-3


def _freqs(system, mode, branch_only=False):
    eq = equilibrium(system, mode)
    return {m.name: m.omega for m in modes(system, eq, branch_only=branch_only)}


def taut_pitch_estimate(length_m, offset_m, ea_n=EA_ONE_N):
    """Our estimate of the two-tether taut pitch frequency [orbital rates].

    A pitch alpha lengthens one tether by c alpha and shortens the other; the tension difference
    2 EA c alpha / L acting at arm c adds 2 EA c^2 / (m Omega^2 L^3) to the gravity-gradient
    stiffness 3 of Eq. (11) (corrected): omega^2 = 3 + 2 EA c^2 / (m Omega^2 L^3).
    """
    return math.sqrt(3.0 + 2.0 * ea_n * offset_m**2 / (MASS * OMEGA**2 * length_m**3))


def run(lengths_m=LENGTHS_M, offsets_m=OFFSETS_M):
    rows = {"single": [], "taut": [], "one_slack": []}
    for L in lengths_m:
        single = load_case("paper-1km-single", [f"tether.length_m={float(L)!r}"])
        two = load_case("paper-1km-two", [f"tether.length_m={float(L)!r}"])
        rows["single"].append(_freqs(single, "taut"))
        rows["taut"].append(_freqs(two, "taut"))
        rows["one_slack"].append(_freqs(two, "slack-1", branch_only=True))
    offset_rows = []
    for c in offsets_m:
        two = load_case("paper-1km-two", [f"tether.1.attachment_m=[0.0, 0.0, {float(c)!r}]",
                                          f"tether.2.attachment_m=[0.0, 0.0, {-float(c)!r}]"])
        offset_rows.append(_freqs(two, "taut"))

    def col(config, name):
        return np.array([r[name] for r in rows[config]])

    taut_pitch = col("taut", "pitch")
    # where the taut pitch frequency is 1 % above sqrt(3)
    above = taut_pitch > 1.01 * math.sqrt(3)
    depart = float(lengths_m[np.nonzero(above)[0][-1]]) if above.any() else float("nan")
    crossover = (2 * EA_ONE_N * 25.0 / (3 * MASS * OMEGA**2)) ** (1 / 3)
    estimate = np.array([taut_pitch_estimate(L, 5.0) for L in lengths_m])
    off_pitch = np.array([r["pitch"] for r in offset_rows])
    off_est = np.array([taut_pitch_estimate(1000.0, c) for c in offsets_m])
    m = {
        "lengths_m": lengths_m.tolist(),
        "single_pitch": col("single", "pitch").tolist(),
        "single_roll": col("single", "roll").tolist(),
        "single_longitudinal": col("single", "longitudinal").tolist(),
        "taut_pitch": taut_pitch.tolist(),
        "taut_roll": col("taut", "roll").tolist(),
        "taut_longitudinal": col("taut", "longitudinal").tolist(),
        "one_slack_pitch": col("one_slack", "pitch").tolist(),
        "one_slack_longitudinal": col("one_slack", "longitudinal").tolist(),
        "taut_pitch_estimate": estimate.tolist(),
        "depart_1pct_length_m": depart,
        "crossover_length_m": crossover,
        "offsets_m": offsets_m.tolist(),
        "offset_taut_pitch": off_pitch.tolist(),
        "offset_taut_pitch_estimate": off_est.tolist(),
        "max_estimate_error_rel": float(np.max(np.abs(estimate / taut_pitch - 1))),
    }

    fig = Figure(figsize=(11, 8.5), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1)
    # wide grey underneath: the one-slack curves (one full tether) lie on the single-tether ones
    ax1.loglog(lengths_m, col("single", "pitch"), "-", color="0.7", lw=4, label="single tether: pitch")
    ax1.loglog(lengths_m, col("single", "roll"), "k--", label="single / two: roll")
    ax1.loglog(lengths_m, col("single", "longitudinal"), ":", color="0.6", lw=4,
               label="single: longitudinal")
    ax1.loglog(lengths_m, taut_pitch, "C3-", lw=2, label="two, taut: pitch")
    ax1.loglog(lengths_m, estimate, "C3o", ms=3, label="two, taut: pitch estimate √(3 + 2EAc²/mΩ²L³)")
    ax1.loglog(lengths_m, col("taut", "longitudinal"), "C3:", label="two, taut: longitudinal")
    ax1.loglog(lengths_m, col("one_slack", "pitch"), "C0-", label="one slack (tether 1 alone): pitch")
    ax1.loglog(lengths_m, col("one_slack", "longitudinal"), "C0:",
               label="one slack: longitudinal")
    ax1.axvline(crossover, color="0.5", ls="-.", lw=0.8,
                label=f"2EAc²/(mΩ²L³) = 3 at L = {crossover:.0f} m")
    ax1.set_xlabel("tether length L [m]")
    ax1.set_ylabel("natural frequency ω [orbital rates]")
    ax1.set_title("a) modes against length (c = ±5 m, paper's steel tethers and 150 kg)")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    ax2.loglog(offsets_m, off_pitch, "C3-", lw=2, label="two, taut: pitch (linear model)")
    ax2.loglog(offsets_m, off_est, "C3o", ms=3, label="estimate √(3 + 2EAc²/mΩ²L³)")
    ax2.axhline(math.sqrt(3), color="k", ls="--", lw=0.8, label="√3")
    ax2.set_xlabel("attachment offset c (points at ±c along track) [m]")
    ax2.set_ylabel("pitch frequency [orbital rates]")
    ax2.yaxis.set_major_formatter(ScalarFormatter())
    ax2.yaxis.set_minor_formatter(NullFormatter())
    ax2.set_yticks([1.7, 2, 3, 5, 10, 20, 50])
    ax2.set_title("b) taut two-tether pitch against offset at L = 1 km")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    return m, {"frequencies": fig}


def note(m) -> str:
    i1k = int(np.argmin(np.abs(np.array(m["lengths_m"]) - 1000.0)))
    return f"""# Study: mode frequencies against tether length and offset

`python -m analyses.study_modes_vs_length`. Figure: `{STEM}_frequencies.png`. Linear models about the
rest positions of the paper's configurations (steel, 0.5 mm, 150 kg, Ω = 1.18e-3 rad/s), tether
lengths 10 m to 100 km; offsets ±0.1 m to ±100 m at 1 km.

- Single tether: pitch √3 and roll 2 orbital rates, pitch lowered slightly by elasticity (at
  {fmt(m['lengths_m'][0])} m: {fmt(m['single_pitch'][0], 5)}; at 100 km: {fmt(m['single_pitch'][-1], 5)}), and
  a longitudinal mode ω ≈ √(EA/(mΩ²L)) ({fmt(m['single_longitudinal'][i1k], 4)} at 1 km).
- Two tethers, taut: the pitch frequency departs from √3 as the tethers shorten. It is more than 1 %
  above √3 below L = {fmt(m['depart_1pct_length_m'], 3)} m, and at 1 km it is {fmt(m['taut_pitch'][i1k], 4)}.
- Why: a pitch α lengthens one tether by c α and shortens the other by as much, and the tension
  difference 2 EA c α / L acting at arm c adds to the gravity-gradient stiffness 3:
  ω² ≈ 3 + 2 EA c² / (m Ω² L³). The two terms are equal at L = {fmt(m['crossover_length_m'], 4)} m;
  the estimate is within {fmt(100 * m['max_estimate_error_rel'], 2)} % of the linear model over the
  whole range, and the offset panel shows the c² law.
- One slack (tether 1 alone, 5 m forward): pitch stays at the single-tether value (the subsatellite
  swings below its attachment point as below the centre of mass); the longitudinal frequency is that
  of one tether, 1/√2 of the taut two-tether one.

Reading against the paper. The paper finds the two-tether pitch frequency only "slightly" higher at
1 km. The taut linear model says {fmt(m['taut_pitch'][i1k], 3)}, twice √3; but it holds only while both
tethers stay taut, i.e. for pitch below (static stretch)/c = 8 mm / 5 m = 1.6 mrad at 1 km. The
paper's swing (about 0.06 rad) is forty times larger, so its runs live mostly on the one-slack
branch, whose pitch frequency is √3: see the pitch-frequency-against-amplitude study.
"""


main = cli(run, note, STEM, "Mode frequencies against tether length and offset.")

if __name__ == "__main__":
    main()
