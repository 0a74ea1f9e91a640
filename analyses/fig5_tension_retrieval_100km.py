"""Paper Fig. 5: tension during exponential retrieval from 100 km (K = 0.2), single against two.

Paper statements: the initial behaviour is similar, except that the single tether carries twice
the tension of each of the two tethers; the load is shared more or less evenly by the two tethers;
for very small lengths each tether becomes alternately slack and taut, as at 1 km.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol.results.plotting import plot_tension

from ._common import cli, fmt, plot_both_tethers
from ._retrieval import KINDS, STARTS, run_starts

STEM = "fig5_tension_retrieval_100km"
#: "initial behaviour": the first tenth of an orbit
EARLY_ORBITS = 0.1


def run(orbits: float = 1.5, points_per_orbit: int = 2000):
    """Simulate both retrieval cases from 100 km, as specified and with a matched start."""
    m = {"orbits": orbits}
    # the paper's model has no breaking strain; the preset start's jerk goes past steel's (note)
    runs = run_starts("100km", orbits, points_per_orbit, check_strain=False)
    for tag in STARTS:
        single, two = runs[tag, "single"], runs[tag, "two"]
        early = single.theta <= 2 * math.pi * EARLY_ORBITS
        m[f"{tag}_early_single_n"] = float(single.tension_n[early].sum(axis=1).mean())
        m[f"{tag}_early_two_per_tether_n"] = two.tension_n[early].mean(axis=0).tolist()
        t1, t2 = two.tension_n.mean(axis=0)
        m[f"{tag}_two_share_ratio"] = float(t1 / t2)
        m[f"{tag}_two_max_share_imbalance"] = float(
            np.max(np.abs(two.tension_n[:, 0] - two.tension_n[:, 1]))
            / np.max(two.tension_n.sum(axis=1)))
        for kind, r in (("single", single), ("two", two)):
            m[f"{tag}_{kind}_slack_events"] = len(r.events)
            first = next((e for e in r.events if e["kind"] == "slack"), None)
            m[f"{tag}_{kind}_first_slack_theta"] = first["theta"] if first else float("nan")
            if first:
                k = int(np.searchsorted(r.theta, first["theta"]))
                m[f"{tag}_{kind}_first_slack_length_m"] = float(r.length_m[min(k, r.theta.size - 1)])
            else:
                m[f"{tag}_{kind}_first_slack_length_m"] = float("nan")
        m["final_unstretched_length_m"] = float(two.unstretched_length_m[-1, 0])
        for kind, r in (("single", single), ("two", two)):
            s = r.summary()
            m[f"{tag}_{kind}_max_strain"] = float(max(s["max_strain"]))
            m[f"{tag}_{kind}_max_strain_over_breaking"] = s["max_strain_over_breaking"]
            i = int(np.argmax(r.strain.max(axis=1)))
            m[f"{tag}_{kind}_max_strain_orbits"] = float(r.theta[i] / (2 * math.pi))
            m[f"{tag}_{kind}_max_strain_l0_m"] = float(r.unstretched_length_m[i].max())
            early = r.theta <= 2 * math.pi * EARLY_ORBITS
            m[f"{tag}_{kind}_early_max_strain"] = float(r.strain[early].max())

    fig = Figure(figsize=(14, 8), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    for row, (tag, start) in enumerate((("preset", "presets, dL/dt = 0 at θ = 0"),
                                        ("matched", "matched start, dL/dt = -K Ω L"))):
        plot_tension(runs[tag, "single"], axes[row, 0], color="k", label="single tether")
        axes[row, 0].set_title(f"{'ac'[row]}) single tether ({start})")
        plot_both_tethers(axes[row, 1], runs[tag, "two"],
                          f"{'bd'[row]}) two tethers, per tether ({start})")
    for ax in axes[0]:
        ax.set_xlabel("")
    fig.suptitle(f"Fig. 5 reproduced: tension during exponential retrieval from 100 km (K = 0.2), "
                 f"{orbits:g} orbits")
    return m, {"tension": fig}


def note(m) -> str:
    rows = []
    for tag, label in (("preset", "preset (dL/dt = 0 at start)"), ("matched", "matched start")):
        e1, e2 = m[f"{tag}_early_two_per_tether_n"]
        rows.append(
            f"| {label} | {fmt(m[f'{tag}_early_single_n'], 4)} | {fmt(e1, 4)} / {fmt(e2, 4)} "
            f"| {fmt(m[f'{tag}_early_single_n'] / ((e1 + e2) / 2), 4)} "
            f"| {fmt(m[f'{tag}_two_share_ratio'], 4)} "
            f"| {m[f'{tag}_single_slack_events']} / {m[f'{tag}_two_slack_events']} "
            f"| {fmt(m[f'{tag}_two_first_slack_length_m'], 4)} m |"
        )
    table = "\n".join(rows)
    strain_rows = "\n".join(
        f"| {tag} | {fmt(m[f'{tag}_single_max_strain'], 3)} | {fmt(m[f'{tag}_two_max_strain'], 3)} "
        f"| {fmt(100 * m[f'{tag}_single_max_strain_over_breaking'], 3)} % / "
        f"{fmt(100 * m[f'{tag}_two_max_strain_over_breaking'], 3)} % |" for tag in STARTS)
    over = [(tag, kind) for tag in STARTS for kind in KINDS
            if m[f"{tag}_{kind}_max_strain_over_breaking"] >= 1.0]
    strain_reading = ("Past the breaking strain: " + "; ".join(
        f"{tag} start, {kind} tether, strain {fmt(m[f'{tag}_{kind}_max_strain'], 3)} at "
        f"{fmt(m[f'{tag}_{kind}_max_strain_orbits'], 3)} orbits (unstretched length "
        f"{fmt(m[f'{tag}_{kind}_max_strain_l0_m'] / 1e3, 3)} km; in the first {EARLY_ORBITS:g} "
        f"orbit, the start's jerk, {fmt(m[f'{tag}_{kind}_early_max_strain'], 3)})"
        for tag, kind in over) + ". It is a snap: the tumbling subsatellite pulls the slack "
        "tether taut. A real steel tether would break there; the paper's figure runs on."
        if over else "Every run stays below the breaking strain.")
    e1, e2 = m["matched_early_two_per_tether_n"]
    ratio = m["matched_early_single_n"] / ((e1 + e2) / 2)
    twice = "carries twice" if abs(ratio - 2) < 0.05 else f"carries {fmt(ratio, 3)} times"
    even = abs(e1 / e2 - 1) < 0.05
    share = ("the two tethers share the load evenly at first" if even else
             "the two tethers do not share the load evenly even at first")
    later = ("and unevenly later, as the paper also notes ('differences appear')"
             if abs(m["matched_two_share_ratio"] - 1) > 0.05 else "and over the whole run")
    return f"""# Fig. 5: tension during exponential retrieval from 100 km (K = 0.2)

Reproduced by `python -m analyses.fig5_tension_retrieval_100km` ({m['orbits']:g} orbits; the
unstretched length falls from 100 km to {fmt(m['final_unstretched_length_m'], 4)} m). Figure:
`{STEM}_tension.png`. Presets `paper-retrieval-100km-single` and `paper-retrieval-100km-two`.

| start | single-tether tension, first {EARLY_ORBITS:g} orbit [N] | two tethers, each [N] | ratio (paper: 2) | mean T1/T2 (paper: about 1) | slack/taut events single / two | L at the first two-tether slack |
|---|---|---|---|---|---|---|
{table}

Reading (matched start). The initial behaviour of the two systems is alike: the single tether
{twice} the tension of each of the two tethers, and {share} ({fmt(e1, 4)} and {fmt(e2, 4)} N),
{later} (mean T1/T2 {fmt(m['matched_two_share_ratio'], 3)}). At these lengths the 10 m between the
attachment points changes the two tether lengths by only c α, a few metres against a static stretch
of tens of metres. The tension falls with the length (3 m Ω² L) and swings with the pitch libration, which
retrieval makes grow (see Fig. 4).

Where we differ. The paper finds the tethers going alternately slack and taut "for very small
lengths". We find the first slack event much earlier, at the length in the last column: by then
the growing pitch libration (about exp(Kθ), as in Fig. 4) has made the pitch rate negative enough
to take the centrifugal part out of the tension, and both systems go slack together. With K = 0.2
the libration turns into tumbling after about 1.6 orbits, at a length of some 13 km, long before
the lengths the paper's remark refers to; the paper does not state how long its run was or how it
avoided the tumble. The longitudinal jerk of the preset start (dL/dt = 0 while the reel runs at
-K L0) is violent at 100 km: the reel speed K Ω L0 = 24 m/s has to be taken up by a tether whose
static stretch is only about 80 m, so the tension spikes to several times its static value and the
subsatellite bounces between slack and taut for the rest of the run (panels a and b). The paper's
smooth curves correspond to the matched start (panels c and d), which is the one to read against
its Fig. 5.

Strain against a steel tether's breaking strain (1 %, the package's default: an ultimate strength
of about 2 GPa over E = 200 GPa). These runs go on past it (`check_strain=False`), as the paper's
model has no breaking strain; a default run stops where a tether reaches it.

| start | largest strain, single tether | two tethers | of the breaking strain (single / two) |
|---|---|---|---|
{strain_rows}

{strain_reading}
"""


main = cli(run, note, STEM, "Reproduce the paper's Fig. 5 (tension during retrieval from 100 km).",
           1.5)

if __name__ == "__main__":
    main()
