"""Study (beyond the paper): the model-predictive laws against the LQRs they share weights with.

`paper-1km-two` and `paper-100km-two` from the paper's start, 2 orbits, under `lqr-tension`
and `mpc-tension` (tension servos), `lqr-reel-rate` and `mpc-reel-rate` (reels); then at 1 km
with a tight tension limit on the servos (`actuator.tension_max_n` of 1 N and 0.35 N, where
each tether rests at about 0.3 N), the LQR's command clipped by the servo against the MPC's,
which holds the limit in its program. The measures: the pitch swing of the first and the last
orbit, and the commands outside the actuators' limits (the LQR's are then clipped by the
actuator; the MPC's are not, by construction), the slack time and the programs' cost.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from matplotlib.figure import Figure

from tethercontrol import case, load_design, simulate

from ._common import cli, fmt

STEM = "study_mpc"
CASES = ("paper-1km-two", "paper-100km-two")
PAIRS = (("lqr-tension", "mpc-tension"), ("lqr-reel-rate", "mpc-reel-rate"))
TIGHT_N = (1.0, 0.35)


def _with_limit(name, tension_max_n):
    d = load_design(name)
    if tension_max_n is None:
        return d
    return dataclasses.replace(d, actuator=dataclasses.replace(d.actuator,
                                                               tension_max_n=tension_max_n))


def _outside(r, design):
    """Samples at which a command is outside its actuator's limits (what the actuator clips)."""
    act = design.actuator
    cmd = np.column_stack([r.extra[k] for k in r.extra if "_cmd_" in k])
    if act.kind == "tension":
        tol = 1e-9 * max(1.0, act.tension_max_n if math.isfinite(act.tension_max_n) else 1.0)
        return int(np.count_nonzero(np.any((cmd < -tol) | (cmd > act.tension_max_n + tol), axis=1)))
    return int(np.count_nonzero(np.any(np.abs(cmd) > act.reel_rate_max_m_s * (1 + 1e-6), axis=1)))


def _measures(r, design):
    o = r.theta / (2 * math.pi)
    s = r.summary()
    out = {"first_orbit_swing_rad": float(0.5 * np.ptp(r.alpha_rad[o < 1.0])),
           "last_orbit_swing_rad": float(0.5 * np.ptp(r.alpha_rad[o >= o[-1] - 1.0])),
           "commands_outside_limits": _outside(r, design),
           "slack_fraction": [float(v) for v in s["slack_fraction"]],
           "max_strain_over_breaking": float(s["max_strain_over_breaking"]),
           "mpc": r.controller.get("mpc")}
    out["decay"] = out["last_orbit_swing_rad"] / out["first_orbit_swing_rad"]
    return out


def run(orbits: float = 2.0, points_per_orbit: int = 300, cases=CASES, pairs=PAIRS,
        tight=TIGHT_N):
    table, runs = {}, {}
    for c in cases:
        for pair in pairs:
            for name in pair:
                d = load_design(name)
                r = simulate(case(c), orbits=orbits, controller=d, points_per_orbit=points_per_orbit)
                table[f"{c} {name}"] = _measures(r, d)
                runs[(c, name, None)] = r
    for limit in tight:
        for name in ("lqr-tension", "mpc-tension"):
            d = _with_limit(name, limit)
            r = simulate(case(CASES[0]), orbits=orbits, controller=d,
                         points_per_orbit=points_per_orbit)
            table[f"{CASES[0]} {name}, {limit:g} N"] = _measures(r, d)
            runs[(CASES[0], name, limit)] = r
    fig = _figure(runs, min(tight) if tight else None)
    return {"orbits": orbits, "table": table, "tight_n": list(tight)}, {"mpc": fig}


def _pair_style(name):
    return (dict(color="C0", lw=1.4) if name.startswith("lqr")
            else dict(color="C3", lw=1.0, ls="--"))


def _figure(runs, tight):
    fig = Figure(figsize=(11, 12), layout="constrained")
    ax1, ax2, ax3, ax4 = fig.subplots(4, 1, sharex=True)
    near, far = CASES
    for name in ("lqr-tension", "mpc-tension"):
        r = runs.get((near, name, tight))
        if r is not None:
            x = r.theta / (2 * math.pi)
            lab = f"{name}, limit {tight:g} N" if tight is not None else name
            ax1.plot(x, np.degrees(r.alpha_rad), label=lab, **_pair_style(name))
            ax2.plot(x, r.extra["tension_cmd_1_n"], label=f"{lab}, tether 1", **_pair_style(name))
    if tight is not None:
        for v, what in ((0.0, "0 N: a tether only pulls"), (tight, f"limit {tight:g} N")):
            ax2.axhline(v, color="k", ls=":", lw=1.0)
            ax2.annotate(what, (0.995, v), xycoords=("axes fraction", "data"), ha="right",
                         va="bottom", fontsize="small")
    for name in ("lqr-reel-rate", "mpc-reel-rate"):
        r = runs.get((far, name, None))
        if r is not None:
            x = r.theta / (2 * math.pi)
            ax3.plot(x, np.degrees(r.alpha_rad), label=name, **_pair_style(name))
            ax4.plot(x, r.extra["reel_rate_cmd_1_m_s"], label=f"{name}, tether 1",
                     **_pair_style(name))
    rate = load_design("mpc-reel-rate").actuator.reel_rate_max_m_s
    for v in (-rate, rate):
        ax4.axhline(v, color="k", ls=":", lw=1.0)
    ax4.annotate(f"limits ±{rate:g} m/s", (0.995, rate), xycoords=("axes fraction", "data"),
                 ha="right", va="bottom", fontsize="small")
    ax1.set_ylabel("pitch α [deg]")
    ax1.set_title(f"a) {near}: pitch under the tension laws")
    ax2.set_ylabel("tension command [N]")
    ax2.set_title("b) their commands, tether 1 (dotted: the limits; the servo clips the LQR's "
                  "commands beyond them)")
    ax3.set_ylabel("pitch α [deg]")
    ax3.set_title(f"c) {far}: pitch under the reel laws")
    ax4.set_ylabel("reel-rate command [m/s]")
    ax4.set_xlabel("orbit angle θ / 2π [orbits]")
    ax4.set_title("d) their commands, tether 1 (dotted: the reel's rate limit; the reel clips the "
                  "LQR's commands beyond it)")
    for ax in (ax1, ax2, ax3, ax4):
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:  # (a short run may leave a panel empty)
            ax.legend(loc="upper right", fontsize="small")
    fig.suptitle("Model-predictive laws against the LQRs with the same weights")
    return fig


def _row(label, t):
    m = t["mpc"]
    cost = "-" if m is None else f"{fmt(m['solve_ms_median'], 2)} ({fmt(m['solve_ms_max'], 2)})"
    soft = "-" if m is None else str(m["softened_samples"])
    slack = ", ".join(f"{fmt(100 * v, 2)} %" for v in t["slack_fraction"])
    return (f"| {label} | {fmt(t['first_orbit_swing_rad'], 3)} | {fmt(t['last_orbit_swing_rad'], 3)} "
            f"| {fmt(t['decay'], 3)} | {t['commands_outside_limits']} | {slack} | {soft} | {cost} |")


def _verdicts(m):
    t = m["table"]
    lines = []
    for c in CASES:
        for lqr, mpc in PAIRS:
            a, b = t.get(f"{c} {lqr}"), t.get(f"{c} {mpc}")
            if a is None or b is None:
                continue
            better = b["last_orbit_swing_rad"] <= a["last_orbit_swing_rad"] * (1 + 1e-3)
            lines.append(f"- `{c}`, `{mpc}`: last-orbit swing {fmt(b['last_orbit_swing_rad'], 3)} rad "
                         f"against {fmt(a['last_orbit_swing_rad'], 3)} for `{lqr}` "
                         f"({'at least as damped' if better else '**less damped**'}), "
                         f"{b['commands_outside_limits']} commands outside the limits, "
                         f"{b['mpc']['softened_samples']} samples with a softened bound exceeded.")
    for limit in m["tight_n"]:
        a = t.get(f"{CASES[0]} lqr-tension, {limit:g} N")
        b = t.get(f"{CASES[0]} mpc-tension, {limit:g} N")
        if a is None or b is None:
            continue
        lines.append(f"- limit {limit:g} N at 1 km: the clipped LQR's pitch decays to "
                     f"{fmt(a['decay'], 3)} of its first orbit ({a['commands_outside_limits']} "
                     f"commands clipped), the MPC's to {fmt(b['decay'], 3)}; both "
                     f"{'stay stable' if max(a['decay'], b['decay']) < 1 else '**do not both decay**'}.")
    return "\n".join(lines)


def _finding(m) -> str:
    """What the table says, in a sentence or three, from its numbers."""
    t = m["table"]
    mpcs = [v for k, v in t.items() if " mpc-" in k]
    held = all(v["commands_outside_limits"] == 0 and v["mpc"]["softened_samples"] == 0
               for v in mpcs)
    damped = all(t[f"{c} {b}"]["last_orbit_swing_rad"]
                 <= t[f"{c} {a}"]["last_orbit_swing_rad"] * (1 + 1e-3)
                 for c in CASES for a, b in PAIRS if f"{c} {a}" in t and f"{c} {b}" in t)
    clipped = [v for k, v in t.items() if " lqr-" in k and v["commands_outside_limits"] > 0]
    tight = [t[f"{CASES[0]} lqr-tension, {x:g} N"] for x in m["tight_n"]
             if f"{CASES[0]} lqr-tension, {x:g} N" in t]
    lqr_holds = all(v["decay"] < 1.0 for v in tight)
    text = (f"What we find: every MPC run {'keeps' if held else '**does not keep**'} its commands "
            f"inside the limits with no softened bound exceeded, and "
            f"{'damps pitch at least as well as' if damped else '**damps pitch less than**'} its "
            f"LQR, {len(clipped)} of whose runs the actuator had to clip.")
    if tight:
        text += (" With the tight tension limits the clipped LQR "
                 + ("still damps the swing, as the MPC does: in these runs the MPC's case is that "
                    "it holds its limits by design, not that the LQR fails without it."
                    if lqr_holds else "**does not** damp the swing, where the MPC does."))
    return text


def note(m) -> str:
    rows = [_row(k, t) for k, t in m["table"].items()]
    return f"""# Model-predictive laws against the LQRs

Made by `python -m analyses.study_mpc` ({m['orbits']:g} orbits of each case from the paper's
start). Figure: `{STEM}_mpc.png`. Each MPC has its LQR's weights and the LQR's Riccati solution as
terminal cost (docs: "Constrained control"), so it differs from the LQR only where a constraint
binds.

| run | pitch swing, orbit 1 [rad] | last orbit [rad] | last / first | commands outside the limits | slack time per tether | samples with a softened bound exceeded | solve time per sample, median (largest) [ms] |
|---|---|---|---|---|---|---|---|
{chr(10).join(rows)}

{_verdicts(m)}

{_finding(m)}
"""


main = cli(run, note, STEM, "Model-predictive laws against the LQRs, with tight tension limits.",
           2.0)

if __name__ == "__main__":
    main()
