"""Paper Fig. 3: tension with time at 1 km, single tether against two tethers.

Paper statements: initially both tethers share the load; then all of it moves onto one tether,
which vibrates at the natural frequency of one tether at that length; the number of load transfers
matches twice the pitch frequency; the elastic amplitude grows at every transfer and stays constant
while a tether is taut; the mean total tension is 3 m Omega^2 L = 0.63 N. For short lengths the
pitch frequency of the two-tether system is slightly higher and its swing marginally smaller.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, simulate
from tethercontrol.results.plotting import plot_pitch, plot_tension, steady_tension_n

from ._common import cli, fmt, mean_frequency, plot_both_tethers, smooth, taut_intervals

STEM = "fig3_tension_1km"
#: moving-average window separating the elastic part: ~7 elastic periods (0.0145 rad at 1 km),
#: 1/36 of a pitch period
WINDOW_THETA = 0.1


def carrier(result, share: float = 0.9):
    """Index (from 0) of the tether carrying more than ``share`` of the load, or -1, per sample."""
    total = result.tension_n.sum(axis=1)
    frac = result.tension_n / np.where(total > 0, total, 1.0)[:, None]
    return np.where(frac.max(axis=1) > share, frac.argmax(axis=1), -1)


def load_transfers(result, share: float = 0.9):
    """Orbit angles at which the load moves wholly from one tether to another.

    A tether "carries the load" while it has more than ``share`` of the total tension; a transfer is
    a change of the carrying tether.
    """
    c_all = carrier(result, share)
    known = np.nonzero(c_all >= 0)[0]
    c = c_all[known]
    change = np.nonzero(c[1:] != c[:-1])[0] + 1
    return result.theta[known[change]]


def elastic_amplitudes(result, tether: int, margin_theta: float = 2 * WINDOW_THETA):
    """Half peak-to-peak of the elastic tension in each taut interval of ``tether`` [N].

    The ends of each interval (``margin_theta``) are left out, where the moving average is biased.
    """
    hf = result.tension_n[:, tether - 1] - smooth(result.theta, result.tension_n[:, tether - 1],
                                                  WINDOW_THETA)
    out = []
    for i0, i1 in taut_intervals(result, tether):
        th = result.theta
        keep = (th >= th[i0] + margin_theta) & (th <= th[i1 - 1] - margin_theta)
        keep[:i0] = False
        keep[i1:] = False
        if keep.sum() > 10:
            out.append((float(th[i0]), 0.5 * float(np.ptp(hf[keep]))))
    return out


def run(orbits: float = 2.0, points_per_orbit: int = 20000):
    """Simulate both 1 km cases; return ``(metrics, figures)``.

    20000 samples per orbit put about 45 samples in each elastic period (0.0023 orbit at 1 km).
    """
    single = simulate(case("paper-1km-single"), orbits=orbits, points_per_orbit=points_per_orbit)
    two = simulate(case("paper-1km-two"), orbits=orbits, points_per_orbit=points_per_orbit)
    transfers = load_transfers(two)
    w_single = mean_frequency(single.theta, single.alpha_rad)
    w_two = mean_frequency(two.theta, two.alpha_rad)
    amps = sorted(elastic_amplitudes(two, 1) + elastic_amplitudes(two, 2))
    m = {
        "orbits": orbits,
        "single_mean_total_n": float(single.tension_n.sum(axis=1).mean()),
        "two_mean_total_n": float(two.tension_n.sum(axis=1).mean()),
        "steady_3m_omega2_l_n": steady_tension_n(two),
        "load_transfers": int(transfers.size),
        "first_one_tether_theta": float(two.theta[np.argmax(carrier(two) >= 0)]),
        "load_transfer_theta": transfers.tolist(),
        "pitch_omega_single": w_single,
        "pitch_omega_two": w_two,
        "transfers_per_orbit": transfers.size / orbits,
        "twice_pitch_cycles_per_orbit": 2.0 * w_two,
        "max_abs_pitch_single_rad": float(np.max(np.abs(single.alpha_rad))),
        "max_abs_pitch_two_rad": float(np.max(np.abs(two.alpha_rad))),
        "elastic_amplitude_per_interval_n": [a for _, a in amps],
        "elastic_amplitude_interval_start_theta": [t for t, _ in amps],
        "two_slack_events": len(two.events),
        "single_slack_events": len(single.events),
    }

    fig = Figure(figsize=(10, 12), layout="constrained")
    ax_a, ax_b, ax_z, ax_c = fig.subplots(4, 1)
    ax_b.sharex(ax_a)
    ax_c.sharex(ax_a)
    plot_tension(single, ax_a, color="k", label="single tether")
    ax_a.set_title("a) single-tether system")
    plot_both_tethers(ax_b, two, "b) two-tether system (per tether): the load moves wholly from one to the other")
    # zoom: a few elastic periods in the middle of the run, where the bands above resolve
    x = two.theta / (2 * math.pi)
    mid = 0.5 * x[-1]
    win = (x > mid) & (x < mid + 0.01)
    ax_z.plot(x[win], single.tension_n[win].sum(axis=1), color="k", lw=0.9, label="single tether")
    for j, (c, ls) in enumerate((("C0", "-"), ("C1", "--"))):
        ax_z.plot(x[win], two.tension_n[win, j], color=c, ls=ls, lw=0.9,
                  label=f"two tethers: tether {j + 1}")
    ax_z.set_title("c) zoom on 0.01 orbit: the elastic vibration inside the bands")
    ax_z.set_ylabel("tension [N]")
    ax_z.set_xlabel("orbit angle θ / 2π [orbits]")
    ax_z.grid(True, alpha=0.3)
    ax_z.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    plot_pitch(single, ax_c, label="single tether", color="k", lw=0.8)
    plot_pitch(two, ax_c, label="two tethers", color="C3", lw=0.8)
    ax_c.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    ax_c.set_title("d) pitch")
    for ax in (ax_a, ax_b):
        ax.set_xlabel("")
    fig.suptitle(f"Fig. 3 reproduced: tension, L = 1 km, {orbits:g} orbits")
    return m, {"tension": fig}


def note(m) -> str:
    amps = m["elastic_amplitude_per_interval_n"]
    amp_txt = ", ".join(fmt(a) for a in amps) if amps else "n/a"
    growth = amps[-1] / amps[0] if len(amps) >= 2 and amps[0] > 0 else float("nan")
    ups = sum(b > a for a, b in zip(amps[:-1], amps[1:], strict=True))
    return f"""# Fig. 3: tension at 1 km, single against two tethers

Reproduced by `python -m analyses.fig3_tension_1km` ({m['orbits']:g} orbits, presets
`paper-1km-single` and `paper-1km-two`). Figure: `{STEM}_tension.png`.

| quantity | paper | this model |
|---|---|---|
| mean total tension | 3 m Ω² L = 0.63 N | single {fmt(m['single_mean_total_n'], 4)} N, two {fmt(m['two_mean_total_n'], 4)} N (3 m Ω² L: {fmt(m['steady_3m_omega2_l_n'], 4)} N) |
| load sharing | equal at first, then wholly on one tether | wholly on one tether from θ = {fmt(m['first_one_tether_theta'])} rad on; {m['two_slack_events']} slack/taut events |
| load transfers per orbit | "matches closely with twice the pitch frequency" | {fmt(m['transfers_per_orbit'])} per orbit; twice the pitch frequency is {fmt(m['twice_pitch_cycles_per_orbit'])} per orbit |
| elastic amplitude in each taut interval (half peak-to-peak) | grows at each transfer, constant while taut | {amp_txt} N (last/first = {fmt(growth)}) |
| pitch frequency [orbital rates] | two-tether slightly higher | single {fmt(m['pitch_omega_single'], 5)}, two {fmt(m['pitch_omega_two'], 5)} (√3 = 1.732) |
| max pitch swing | two-tether marginally smaller | single {fmt(math.degrees(m['max_abs_pitch_single_rad']), 4)} deg, two {fmt(math.degrees(m['max_abs_pitch_two_rad']), 4)} deg |

Reading. The paper's description is reproduced: after the first quarter of a pitch period the
whole load sits on one tether, the load moves about twice per pitch period (a pitch cycle per
orbit of ω/2π·2π = ω, so twice the pitch frequency in orbital rates is the number of transfers per
orbit), and each transfer is a jerk that leaves the newly loaded tether vibrating at the
longitudinal frequency of one tether, with an amplitude that stays constant while it is taut and
changes at the next transfer. The offsets 10 m apart give a static stretch of only 8 mm per tether
at 1 km, so a pitch of 0.1/√3 rad (5 m × 0.06 = 0.3 m of length difference) slackens one tether
at once: the 1 km two-tether system spends nearly all its time in a one-slack configuration, hung
from an attachment point 5 m off the centre of mass, whose pitch frequency is slightly above √3.

Where we differ. The paper's amplitude grows at every transfer; in our run it grew at {ups} of
the {max(len(amps) - 1, 0)} transfers (see the list). Whether a jerk adds to or takes from the
vibration depends on its phase at the moment of transfer, which depends on the initial length (the
paper gives no L(0)), so we reproduce the mechanism and the growth overall, not necessarily a rise
at every single transfer. Like the paper's model, ours has no material damping in these presets
(`damping_s = 0`), so nothing else removes the vibration.
"""


main = cli(run, note, STEM, "Reproduce the paper's Fig. 3 (tension at 1 km).", 2.0)

if __name__ == "__main__":
    main()
