"""Paper Fig. 4: pitch during exponential retrieval from 1 km (K = 0.2), single against two tethers.

Paper statement: the two-tether case shows a higher pitch frequency and a lower growth rate of the
pitch amplitude, so the two-tether system is relatively more stable in rotation.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol.results.plotting import plot_pitch

from ._common import cli, fmt, mean_frequency, peaks
from ._retrieval import run_starts

STEM = "fig4_pitch_retrieval_1km"


def libration(result):
    """Pitch frequency [orbital rates] and amplitude growth rate [1/rad] of a libration.

    The frequency is that of the pitch rate's upward zero crossings (the pitch itself oscillates
    about a drifting offset during retrieval). The amplitude of each cycle is half the difference
    between a maximum and the following minimum of alpha; the growth rate is the slope of a
    least-squares line through log(amplitude) against theta.
    """
    w = mean_frequency(result.theta, result.alpha_dtheta)
    tmax, vmax = peaks(result.theta, result.alpha_rad)
    tmin, vmin = peaks(result.theta, -result.alpha_rad)
    amps, at = [], []
    for t0, v0 in zip(tmax, vmax, strict=True):
        later = tmin > t0
        if later.any():
            k = np.argmax(later)
            amps.append(0.5 * (v0 + vmin[k]))
            at.append(0.5 * (t0 + tmin[k]))
    amps = np.array(amps)
    at = np.array(at)
    ok = amps > 0
    rate = float(np.polyfit(at[ok], np.log(amps[ok]), 1)[0]) if ok.sum() >= 2 else float("nan")
    return w, rate, amps.tolist()


def run(orbits: float = 1.5, points_per_orbit: int = 2000):
    """Simulate both retrieval cases from 1 km, as specified and with a matched start."""
    m = {"orbits": orbits}
    runs = run_starts("1km", orbits, points_per_orbit)
    for (tag, kind), r in runs.items():
        w, rate, amps = libration(r)
        m[f"{tag}_{kind}_pitch_omega"] = w
        m[f"{tag}_{kind}_growth_rate"] = rate
        m[f"{tag}_{kind}_amplitudes_rad"] = amps
        m[f"{tag}_{kind}_max_abs_pitch_rad"] = float(np.max(np.abs(r.alpha_rad)))
        m[f"{tag}_{kind}_slack_events"] = len(r.events)
        m["final_unstretched_length_m"] = float(r.unstretched_length_m[-1, 0])

    fig = Figure(figsize=(10, 7.5), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    for ax, tag, title in zip(
        axes, ("preset", "matched"),
        ("a) presets as specified: dL/dt = 0 at θ = 0 while the reel already retrieves",
         "b) matched start: dL/dt = -K Ω L at θ = 0"), strict=True,
    ):
        plot_pitch(runs[tag, "single"], ax, label="single tether", color="k", lw=0.9)
        plot_pitch(runs[tag, "two"], ax, label="two tethers", color="C3", lw=0.9)
        ax.set_title(title)
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    axes[0].set_xlabel("")
    fig.suptitle(f"Fig. 4 reproduced: pitch during exponential retrieval from 1 km (K = 0.2), "
                 f"{orbits:g} orbits")
    return m, {"pitch": fig}


def note(m) -> str:
    rows = []
    for tag, label in (("preset", "preset (dL/dt = 0 at start)"), ("matched", "matched start")):
        rows.append(
            f"| {label} | {fmt(m[f'{tag}_single_pitch_omega'], 4)} / {fmt(m[f'{tag}_two_pitch_omega'], 4)} "
            f"| {fmt(m[f'{tag}_single_growth_rate'], 3)} / {fmt(m[f'{tag}_two_growth_rate'], 3)} "
            f"| {fmt(math.degrees(m[f'{tag}_single_max_abs_pitch_rad']), 3)} / "
            f"{fmt(math.degrees(m[f'{tag}_two_max_abs_pitch_rad']), 3)} "
            f"| {m[f'{tag}_single_slack_events']} / {m[f'{tag}_two_slack_events']} |"
        )
    table = "\n".join(rows)
    higher = m["matched_two_pitch_omega"] > m["matched_single_pitch_omega"]
    g1, g2 = m["matched_single_growth_rate"], m["matched_two_growth_rate"]
    # growth rates fitted to three or four cycles: differences below 3 % are not resolved
    if abs(g2 - g1) < 0.03 * abs(g1):
        growth = (f"at the same rate within the fit's resolution ({fmt(g2, 3)} against "
                  f"{fmt(g1, 3)} per radian, a difference under 3 %)")
    else:
        growth = "more slowly" if g2 < g1 else "faster"
    return f"""# Fig. 4: pitch during exponential retrieval from 1 km (K = 0.2)

Reproduced by `python -m analyses.fig4_pitch_retrieval_1km` ({m['orbits']:g} orbits; the unstretched
length falls from 1000 m to {fmt(m['final_unstretched_length_m'], 4)} m). Figure: `{STEM}_pitch.png`.
Presets `paper-retrieval-1km-single` and `paper-retrieval-1km-two`.

The paper: the two-tether case has a higher pitch frequency and a lower growth rate of the
amplitude. Ours (single / two):

| start | pitch frequency [orbital rates] | amplitude growth rate [1/rad] | max pitch [deg] | slack/taut events |
|---|---|---|---|---|
{table}

With the matched start the two-tether pitch frequency is {"higher" if higher else "not higher"} than the
single-tether one, and its amplitude grows {growth}.

Reading. Retrieval destabilizes pitch through the Coriolis term 2(α' + 1) l'/l of Eq. (11):
with l'/l = -K it is a negative damping 2Kα' and a constant forcing 2K that shifts the centre of
the libration to sin 2α = 4K/3 (7.7 deg for K = 0.2). The amplitude therefore grows roughly like
exp(Kθ), and in both systems the subsatellite starts to tumble after about 1.6 orbits (run with
`--orbits 2` to see it), which is why we stop at {m['orbits']:g} orbits. The growth rates above are
fitted to the libration cycles of the whole run.

Start of the retrieval. The presets start at rest in length (dL/dt = 0 in `[initial]`) while
the reel already retrieves at dL0/dθ = -K L0, so the tether first takes up that velocity with a
jerk; the paper does not state its initial length rate. The second row starts moving with the reel.
The pitch histories of the two starts differ little (panels a and b): the jerk is a longitudinal
event, and the pitch responds to it only through the Coriolis coupling. In both starts the tethers
go slack at times during retrieval (last column), because a negative pitch rate lowers the
centrifugal part of the tension ((1 + α')² in Eq. 13) while the reel keeps pulling.

Where we differ. We reproduce the higher two-tether pitch frequency. We do not resolve a slower
growth of the two-tether amplitude: the sentence above the Reading gives what our runs show. The
differences between single and two tethers are small at 1 km, as they must be for attachment
points only 5 m off the centre of mass. Near the end of the run, where the libration turns into
tumbling, the two-tether swing overtakes the single-tether one (the max-pitch column); the paper's
figure does not go that far. The matched start has more slack/taut events than the preset start (last
column); we have not traced why. In both, the events come in bursts where the tension dips to zero
(the tethers bounce slack and taut in the elastic mode), so their count is a sensitive measure.
"""


main = cli(run, note, STEM, "Reproduce the paper's Fig. 4 (pitch during retrieval from 1 km).", 1.5)

if __name__ == "__main__":
    main()
