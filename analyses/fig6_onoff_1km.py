"""Paper Fig. 6: damping of pitch with the two tethers, on-off law Eq. (18), L = 1 km.

The paper: "the rotational motion in the plane of the attachment points can be damped quite
effectively using a simple control scheme" (Eq. 18: T1 = Te, T2 = 0 for alpha' > 0 and the
reverse for alpha' < 0). Our realisation (controllers/onoff.toml, see tethercontrol.design.laws): tension
servos, a hysteresis band on alpha', a minimum dwell, and a radial PD on the total tension.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, simulate

from ._common import cli, fmt

STEM = "fig6_onoff_1km"


def per_orbit_amplitude(r):
    """Half the peak-to-peak pitch in each orbit [rad]: the swing, whatever its centre."""
    o = r.theta / (2 * math.pi)
    return [float(0.5 * np.ptp(r.alpha_rad[(o >= k) & (o < k + 1)])) for k in range(int(round(o[-1])))]


def run(orbits: float = 4.0, points_per_orbit: int = 2000):
    system = case("paper-1km-two")
    free = simulate(system, orbits=orbits, points_per_orbit=points_per_orbit)
    ctl = simulate(system, orbits=orbits, points_per_orbit=points_per_orbit, controller="onoff")
    a_free, a_ctl = per_orbit_amplitude(free), per_orbit_amplitude(ctl)
    m = {
        "orbits": orbits,
        "uncontrolled_amplitude_rad": a_free,
        "onoff_amplitude_rad": a_ctl,
        "switches": ctl.controller["switches"],
        "reduction_after_one_orbit": a_ctl[0] / a_ctl[1],
        "final_over_first": a_ctl[-1] / a_ctl[0],
        "total_tension_min_n": float(ctl.tension_n.sum(axis=1).min()),
        "total_tension_max_n": float(ctl.tension_n.sum(axis=1).max()),
        "length_range_m": [float(ctl.length_m.min()), float(ctl.length_m.max())],
        "last_orbit_mean_pitch_rad": float(np.mean(ctl.alpha_rad[ctl.theta >= ctl.theta[-1] - 2 * math.pi])),
        "hanging_below_one_tether_rad": math.asin(5.0 / float(np.mean(ctl.length_m))),
    }
    fig = Figure(figsize=(10, 8), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    x = free.theta / (2 * math.pi)
    ax1.plot(x, np.degrees(free.alpha_rad), color="0.5", lw=0.9, label="uncontrolled")
    ax1.plot(x, np.degrees(ctl.alpha_rad), color="C3", lw=1.0, label="on-off law, Eq. (18)")
    ax1.set_ylabel("pitch α [deg]")
    ax1.set_title("a) pitch")
    ax1.grid(True, alpha=0.3)
    ax1.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    ax2.plot(x, ctl.tension_n[:, 0], color="C0", lw=0.7, label="tether 1 (forward)")
    ax2.plot(x, ctl.tension_n[:, 1], color="C1", lw=0.7, ls="--", label="tether 2 (aft)")
    ax2.set_ylabel("tension [N]")
    ax2.set_xlabel("orbit angle θ / 2π [orbits]")
    ax2.set_title(f"b) delivered tensions ({ctl.controller['switches']} switches)")
    ax2.grid(True, alpha=0.3)
    ax2.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    fig.suptitle("Fig. 6 reproduced: damping of pitch with the two tethers, L = 1 km")
    return m, {"pitch": fig}


def note(m) -> str:
    rows = "\n".join(f"| {k + 1} | {fmt(math.degrees(a), 3)} | {fmt(math.degrees(b), 3)} |"
                     for k, (a, b) in enumerate(zip(m["uncontrolled_amplitude_rad"],
                                                    m["onoff_amplitude_rad"], strict=True)))
    return f"""# Fig. 6: pitch damping with the on-off law at 1 km

Reproduced by `python -m analyses.fig6_onoff_1km` ({m['orbits']:g} orbits, `paper-1km-two`,
controller `onoff`). Figure: `{STEM}_pitch.png`.

| orbit | pitch swing (half peak-to-peak), uncontrolled [deg] | on-off [deg] |
|---|---|---|
{rows}

The paper says the pitch "can be damped quite effectively" by Eq. (18). We agree: the swing falls
by a factor {fmt(m['reduction_after_one_orbit'], 3)} from the first orbit to the second, with
{m['switches']} switches in {m['orbits']:g} orbits. The tension goes wholly to tether 1 while α' > 0
and to tether 2 while α' < 0, as Eq. (18) says; the total stays between
{fmt(m['total_tension_min_n'], 3)} and {fmt(m['total_tension_max_n'], 3)} N, set by the radial PD
that keeps the distance between {fmt(m['length_range_m'][0], 6)} and {fmt(m['length_range_m'][1], 6)} m.

Where we differ, or add. The paper gives Eq. (18) without saying how the slack tether is handled or
how the length is held; a constant total tension leaves the radial motion unstable (the gravity
gradient's 3Ω² is not opposed), so ours adds the radial PD, and its servos pay out the unloaded
tether. Eq. (18) has no state in which both tethers share the load, so the subsatellite ends up
hanging below one attachment point: the pitch settles about {fmt(math.degrees(m['last_orbit_mean_pitch_rad']), 3)} deg
(hanging straight below a point 5 m off the centre of mass is asin(5 m / L) =
{fmt(math.degrees(m['hanging_below_one_tether_rad']), 3)} deg), with a residual swing of
{fmt(math.degrees(m['onoff_amplitude_rad'][-1]), 3)} deg in the last orbit: once |α'| is at the
hysteresis band (0.002 orbital rates) the law settles into a small limit cycle, switching twice at
each reversal of α'. The smooth laws (`rate-damping`, the LQRs) share the load and return to the
vertical; see the controller comparison.
"""


main = cli(run, note, STEM, "Reproduce the paper's Fig. 6 (on-off pitch damping at 1 km).", 4.0)

if __name__ == "__main__":
    main()
