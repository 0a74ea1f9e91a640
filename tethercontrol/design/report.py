"""What ``tethercontrol design`` prints and draws: the gains, the closed loop, the margins
read as sentences, the loop Bode plots, and the gain schedule of a law along a program.
"""

from __future__ import annotations

import math

import control
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, MultipleLocator, NullFormatter

from ..linear.modal import Mode, mode_table
from .laws import bind_design
from .margins import frequency_grid, loop_margins

__all__ = ["design_text", "loop_bode_figure", "margin_lines", "schedule_figure", "schedule_text"]


def _unwrapped_deg(resp):
    """Phase [deg], unwrapped along the grid (as python-control's and MATLAB's Bode plots) and
    shifted by whole turns so that it starts in (-180, 180]."""
    ph = np.degrees(np.unwrap(np.angle(resp)))
    return ph - 360.0 * np.round(ph[0] / 360.0)


def _loop_label(j, m) -> str:
    pm, gm = m["phase_margin_deg"], m["gain_margin"]
    label = f"loop {j + 1} ({m['input']}): "
    label += "PM ∞" if pm is None else f"PM {pm:+.4g}° ({m['phase_margin_kind']})"
    label += ", GM ∞" if gm is None else f", GM {gm:.5g} ({m['gain_margin_kind']})"
    lo, hi = m["stable_gain_range"]
    label += f", stable gains {lo:.3g} to {'∞' if hi is None else f'{hi:.3g}'}"
    return label + f", min|1+L| {m['stability_margin']:.3g}"


def loop_bode_figure(design, system, law=None) -> Figure:
    """Bode plot of each loop transfer broken at the plant input (the others closed).

    On :func:`~tethercontrol.design.margins.frequency_grid` (dense around each lightly damped pole
    and zero, so the resonances are resolved), up to the Nyquist frequency for a sampled loop;
    gain crossovers dotted, phase crossovers and the closest approach to -1 marked. Frequencies
    in rad/s. ``law`` is ``bind_design(design, system)`` if already bound.
    """
    ctrl = bind_design(design, system) if law is None else law
    fig = Figure(figsize=(10, 7.2))  # a fixed layout: the constrained one costs 0.3 s to draw
    fig.subplots_adjust(left=0.1, right=0.985, top=0.93, bottom=0.16, hspace=0.06)
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    if not ctrl.linear:
        ax_m.text(0.5, 0.5, f"{design.law}: a switching law has no linear loop transfer",
                  ha="center", va="center", transform=ax_m.transAxes)
        ax_m.set_axis_off()
        ax_p.set_axis_off()
        return fig
    margins, loops = loop_margins(ctrl)
    keys = ("all_gain_crossovers_omega", "all_phase_crossovers_omega")
    omega = frequency_grid(loops, [w for m in margins for k in keys for w in m[k]]
                           + [m["stability_margin_omega"] for m in margins])
    W = system.orbit.rate_rad_s
    for j, (Lj, m) in enumerate(zip(loops, margins, strict=True)):
        resp = np.asarray(control.frequency_response(Lj, omega).complex).ravel()
        ls = "-" if j % 2 == 0 else "--"  # symmetric loops overlap
        ax_m.loglog(omega * W, np.abs(resp), color=f"C{j}", ls=ls, lw=1.0, label=_loop_label(j, m))
        ax_p.semilogx(omega * W, _unwrapped_deg(resp), color=f"C{j}", ls=ls, lw=1.0)
        for w in m["all_gain_crossovers_omega"]:
            ax_m.axvline(w * W, color=f"C{j}", ls=":", lw=0.8)
        wpc = [w for w in m["all_phase_crossovers_omega"] if w]
        if wpc:
            r = np.asarray(control.frequency_response(Lj, np.asarray(wpc)).complex).ravel()
            ax_m.plot(np.asarray(wpc) * W, np.abs(r), "o", color=f"C{j}", mfc="none", ms=6)
    ax_m.axhline(1.0, color="k", lw=0.6)
    lo, hi = ax_p.get_ylim()
    for k in range(int(np.floor((lo + 180.0) / 360.0)), int(np.ceil((hi + 180.0) / 360.0)) + 1):
        ax_p.axhline(360.0 * k - 180.0, color="k", lw=0.6)  # every -180 + k 360: a crossover
    ax_p.set_ylim(lo, hi)
    ax_p.yaxis.set_major_locator(MultipleLocator(90.0 if hi - lo <= 720.0 else 180.0))
    ax_m.set_ylabel("|L| [-] (o: phase crossovers)")
    ax_p.set_ylabel("phase of L [deg], unwrapped\n(black: -180 + k 360)")
    ax_p.set_xlabel("frequency ω [rad/s]" + (" (up to the Nyquist frequency)" if ctrl.period else "")
                    + "; dotted: gain crossovers")
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    # plain tick labels (1e-05, 0.01, 10): the mathtext ones cost 0.3 s to lay out on first use
    for axis in (ax_m.xaxis, ax_m.yaxis, ax_p.xaxis):
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())
    fig.legend(*ax_m.get_legend_handles_labels(), loc="lower center", fontsize="small", ncol=1)
    fig.suptitle(f"{design.name} on {system.name}: loop transfers broken at the plant inputs "
                 f"({omega.size} frequencies, dense at the modes)")
    return fig


def _at(omega, rad_s) -> str:
    if omega is None:
        return "as ω → ∞"
    return f"at {omega:.4g} Ω ({rad_s:.4g} rad/s)"


def _where(m, omega) -> str:
    nyq = m["nyquist_omega"]
    if nyq is not None and abs(omega - nyq) <= 1e-9 * nyq:
        return f"the Nyquist frequency {omega:.4g} Ω"
    return "ω = 0" if omega == 0 else f"{omega:.4g} Ω"


def _factor(g) -> str:
    """A gain factor with enough digits to show how far from 1 it is (1.00037, not 1)."""
    if g is None:
        return "infinity"
    if g == 0 or g == 1:
        return f"{g:g}"
    return f"{g:.{max(4, math.ceil(-math.log10(abs(g - 1.0))) + 2)}g}"


def _deg_digits(pm) -> int:
    """Decimals for the angles of one loop: enough to show its phase margin (0.0312, not 0.0)."""
    return 1 if abs(pm) >= 1 or pm == 0 else math.ceil(-math.log10(abs(pm))) + 2


def _gain_lines(m) -> list[str]:
    gm = m["gain_margin"]
    if gm is None:
        band = " below the Nyquist frequency" if m["nyquist_omega"] else ""
        hi = m["stable_gain_range"][1]
        limit = ("" if hi is None or not math.isfinite(hi) else
                 f"; the gain that does reach -1 is {_factor(hi)} times nominal (below)")
        out = [f"gain margin       inf (python-control: no phase crossover{band}){limit}"]
    else:
        out = [f"gain margin       {_factor(gm)} ({m['gain_margin_db']:+.3g} dB) "
               f"{_at(m['phase_crossover_omega'], m['phase_crossover_rad_s'])}"]
        if m["gain_margin_kind"] == "reduction":
            out.append(f"                  a gain-REDUCTION margin: the loop goes unstable if its "
                       f"gain falls to {_factor(gm)} of nominal ({100 * (1 - gm):.3g} % less)")
        else:
            out.append(f"                  the loop goes unstable if its gain rises by this "
                       f"factor ({100 * (gm - 1):.3g} % more)")
    lo, hi = m["stable_gain_range"]
    where = [f"{e} end at {_where(m, w)}"
             for e, w in zip(("lower", "upper"), m["stable_gain_range_omega"], strict=True)
             if w is not None]
    out.append(f"stable gains      {_factor(lo)} to {_factor(hi)} times nominal, from every phase "
               "crossover" + (f" ({', '.join(where)})" if where else ""))
    return out


def _phase_lines(m, stable) -> list[str]:
    pm = m["phase_margin_deg"]
    if pm is None:
        return ["phase margin      inf: |L| never crosses 1"]
    at = _at(m["gain_crossover_omega"], m["gain_crossover_rad_s"])
    d = _deg_digits(pm)
    if pm >= 0:
        return [f"phase margin      {pm:.{d}f} deg {at}: a phase lag of {pm:.{d}f} deg there would "
                "put L on -1"]
    verdict = "; the closed loop is stable (above)" if stable else ""
    return [f"phase margin      {pm:.{d}f} deg {at}: python-control's sign for a lead{verdict}",
            f"                  L is at {m['phase_at_gain_crossover_deg']:+.{d}f} deg there; a "
            f"phase lead of {-pm:.{d}f} deg (or a lag of {360 + pm:.{d}f} deg) would put it on -1"]


def margin_lines(m: dict, stable: bool = False) -> list[str]:
    """The printed reading of one loop's margins (:func:`tethercontrol.design.margins.loop_margin`):
    python-control's numbers, with what a gain-reduction margin and a negative phase margin mean,
    and ``min |1 + L|`` as the robust number. ``stable``: the closed loop is (said beside a negative
    phase margin)."""
    sm = m["stability_margin"]
    lines = [f"  {m['input']}:"] + ["    " + x for x in _gain_lines(m) + _phase_lines(m, stable)]
    lines.append(f"    stability margin  min|1+L| = {sm:.4g} "
                 f"{_at(m['stability_margin_omega'], m['stability_margin_rad_s'])}"
                 + ("" if m["peak_sensitivity"] is None
                    else f", peak sensitivity {m['peak_sensitivity']:.4g}")
                 + (": nearly on -1, fragile" if sm < 0.1 else ""))
    if not m["crossings_verified"]:
        lines.append("    warning: python-control's crossings do not check out on this loop")
    return lines


def design_text(report: dict, design) -> str:
    """What ``tethercontrol design`` prints for a :func:`~tethercontrol.design_report`."""
    out = [f"{design.name} ({design.law}, {design.actuator.kind} actuators, sample period "
           f"{design.sample_period_s:g} s) on {report['case']}"]
    out += [f"  note: {note}" for note in report["notes"]]
    gain = report["gain"]
    if "matrix" in gain:
        out.append("gain K (u = u_eq - K (x - x_eq), nondimensional):")
        out.append("  " + " " * 16 + "".join(f"{s_:>14}" for s_ in gain["states"]))
        for name, row in zip(gain["inputs"], gain["matrix"], strict=True):
            out.append(f"  {name:<16}" + "".join(f"{v:>14.5g}" for v in row))
    else:
        out.append("parameters: " + ", ".join(f"{k} = {v:.4g}" for k, v in gain.items()))
    out += ["", "open loop:", mode_table([Mode.from_dict(m) for m in report["open_loop"]["modes"]])]
    unc = report["uncontrollable"]
    if unc:
        out.append("uncontrollable: " + ", ".join(f"{u['name']} (omega {u['omega']:.5g})" for u in unc)
                   + (": designed on the controllable modes only" if "matrix" in gain else ""))
    else:
        out.append("controllable: every mode (PBH test), roll included")
    cl = report["closed_loop"]
    if cl:
        verdict = (f"stable except the uncontrollable modes ({', '.join(u['name'] for u in unc)}): "
                   f"{cl['stable_except_uncontrollable']}" if unc else f"stable: {cl['stable']}")
        what = "continuous equivalent" if design.sample_period_s > 0 else "continuous"
        out += ["", f"closed loop ({what}; {verdict}):",
                mode_table([Mode.from_dict(m) for m in cl["modes"]])]
    if report.get("mpc"):
        out += [""] + mpc_lines(report["mpc"])
    if report["margins"]:
        sampled = design.sample_period_s > 0
        out += ["", "loop-at-a-time margins at the plant inputs (the other loops closed), "
                "control.stability_margins" + (" on each sampled loop's exact w-plane equivalent"
                                               if sampled else " on each loop")
                + "; min|1+L| is the robust number:"]
        for m in report["margins"]:
            out += margin_lines(m, cl["stable_except_uncontrollable"])
    return "\n".join(out)


def mpc_lines(m: dict) -> list[str]:
    """The model-predictive program: horizon, constraints, the equivalent gain's check and,
    where the command line ran one, what bound along a nominal run and what a solve cost."""
    out = [f"model-predictive program ({m['solver']}): horizon {m['horizon_samples']} samples "
           f"({m['horizon_s']:g} s), terminal cost {m['terminal_cost']}, {m['qp_variables']} "
           f"variables on {m['controllable_states']} controllable states"]
    for name, b in m["constraints"].items():
        if isinstance(b, list):  # (an upper bound of None: there is none)
            out.append(f"  {name}: {b[0]:g} to " + ", ".join(
                "no limit" if v is None else f"{v:.4g}" for v in b[1]))
        else:
            out.append(f"  |{name}| <= {b:g}")
    out.append("  the gain above is the program's where no constraint binds (read from its "
               f"solutions): the LQR's to {m['equivalent_gain_vs_lqr']:.2g} (relative)")
    run = m.get("nominal_run")
    if run:
        s = run["stats"]
        out += [f"  nominal run ({run['orbits']:g} orbit of {run['case']} from its start, "
                f"{s['solves']} samples): an input bound binds at {s['input_bound_samples']}, "
                f"the step limit at {s['rate_bound_samples']}, a softened bound is exceeded at "
                f"{s['softened_samples']} (largest {s['max_slack']:.3g} of the rest tension), "
                f"{s['fallbacks']} fallbacks, {s['inaccurate']} solved inaccurate",
                f"  solve time per sample: median {s['solve_ms_median']:.3g} ms, largest "
                f"{s['solve_ms_max']:.3g} ms (Python per sample)"]
    return out


def _fmt(v, digits=4):
    return "n/a" if v is None else f"{v:.{digits}g}"


def _gains(rng) -> str:
    lo, hi = rng
    return f"{lo:.3g} to {'inf' if hi is None else format(hi, '.3g')}"


def schedule_text(report: dict) -> str:
    """What ``tethercontrol design`` prints for a scheduled law (:func:`schedule_report`)."""
    p = report["params"]
    lo, hi = p["schedule_length_m"]
    k = p["rate_constant"]
    out = [f"{report['controller']} ({report['law']}, reel-rate actuators, sample period "
           f"{report['sample_period_s']:g} s) on {report['case']}",
           f"  program K = {p['program_rate_constant']:g}; followed at k = {k:.4g} (Eq. 17), "
           f"pitch reference {p['alpha_ref_rad']:.4g} rad (3 sin a cos a = 2k)",
           f"  {report['law_form']}",
           f"  gains scheduled on the distance: {p['schedule_points']} lengths from {lo:.5g} to "
           f"{hi:.5g} m (design --json has every gain; schedule_gains.png draws them)",
           "  closed loop: the loop that runs, linearized at each length (LQR, differential part, "
           "-k l0); margins: broken at the common reel rate, the differential part closed",
           "",
           f"{'length [m]':>12}{'k_alpha':>13}{'k_alpha_dot':>15}{'k_l0_1':>11}{'k_l_dot':>11}"
           f"{'pitch mode':>22}{'roll mode':>20}{'stable gains':>18}{'min|1+L|':>10}",
           f"{'':>12}{'[m/s/rad]':>13}{'[m/s/(rad/s)]':>15}{'[1/s]':>11}{'[-]':>11}"
           f"{'omega [Ω], zeta':>22}{'omega [Ω], zeta':>20}{'[x nominal]':>18}{'':>10}"]

    def mode(m):
        return "overdamped" if m is None else f"{m['omega']:.4g}, {m['damping_ratio']:.3g}"

    for pt in report["schedule"]:
        g = pt["gain_si"]
        out.append(f"{pt['length_m']:>12.5g}{g[0]:>13.4g}{g[3]:>15.4g}{g[6]:>11.4g}{g[5]:>11.4g}"
                   f"{mode(pt['pitch_mode']):>22}{mode(pt['roll_mode']):>20}"
                   f"{_gains(pt['margins']['stable_gain_range']):>18}"
                   f"{_fmt(pt['margins']['stability_margin'], 3):>10}")
    roll = report["schedule"][0]["roll_mode"]
    rates = [pt["program_rate"] for pt in report["schedule"] if pt["program_rate"] is not None]
    out += ["", "gains: reel_rate_m_s = -k . (x - x_ref) on the common rate, states in rad, m, "
            "rad/s, m/s (the distance's own gain does not act: x_ref holds the measured distance)"]
    if roll is not None:
        out.append(f"roll: damping ratio {roll['damping_ratio']:.3g} "
                   + ("(negative: the retrieval's Coriolis force anti-damps it at rate k; with "
                      "in-plane attachments no reel rate reaches it, and its amplitude grows "
                      "like L0/L)" if roll["damping_ratio"] < 0 else
                      "(the deployment's Coriolis force damps it)"))
    if rates:
        out.append(f"the program's own mode: a real eigenvalue {min(rates):.4g} to "
                   f"{max(rates):.4g} per radian (-k = {-k:.4g}: the length follows Eq. 17"
                   + (", growing, as a deployment does)" if k < 0 else ")"))
    out.append("stable gains: the factors on the common loop's gain that keep it stable (a lower "
               "end above 0 in deployment: the program's growing mode is in the loop); min|1+L| "
               "below 0.1 marks a fragile loop: short tethers, where pitch turns into a "
               "tether-elastic mode")
    return "\n".join(out)


def schedule_figure(report: dict) -> Figure:
    """The scheduled gains against length, and each frozen design's pitch mode and margins."""
    pts = report["schedule"]
    ell = np.array([p["length_m"] for p in pts])
    g = np.array([p["gain_si"] for p in pts])
    fig = Figure(figsize=(11, 8), layout="constrained")
    (a1, a2), (a3, a4) = fig.subplots(2, 2, sharex=True)
    a1.plot(ell, g[:, 0], "o-", label="on pitch α [m/s per rad]")
    a1.plot(ell, g[:, 3], "s-", label="on pitch rate α̇ [m/s per rad/s]")
    a1.set_yscale("symlog", linthresh=1.0)
    a1.set_title("a) common reel-rate gains on pitch")
    n = len(g[0]) - 6
    a2.plot(ell, g[:, 5], "s-", label="on distance rate l̇ [-]")
    for j in range(n):
        a2.plot(ell, g[:, 6 + j], "^--", label=f"on unstretched length {j + 1} [1/s]")
    a2.set_yscale("symlog", linthresh=0.1)
    a2.set_title("b) common reel-rate gains on lengths")
    pm = [p["pitch_mode"] or {} for p in pts]
    a3.plot(ell, [m.get("omega", np.nan) for m in pm], "o-", color="C2", label="ω [orbital rates]")
    a3.set_yscale("log")
    a3b = a3.twinx()
    a3b.plot(ell, [m.get("damping_ratio", np.nan) for m in pm], "s--", color="C3",
             label="damping ratio ζ (right)")
    a3b.set_ylabel("damping ratio ζ [-]")
    a3b.legend(loc="upper right", fontsize="small")
    a3.set_title("c) running closed loop: the oscillation that moves pitch most")
    gm = [p["margins"]["gain_margin"] for p in pts]
    sm = [p["margins"]["stability_margin"] for p in pts]
    a4.plot(ell, [np.nan if v is None else v for v in gm], "o-", label="gain margin [-]")
    a4.plot(ell, [np.nan if v is None else v for v in sm], "s-", label="min|1+L| [-]")
    a4.axhline(1.0, color="k", lw=0.6, ls=":")
    a4.set_title("d) margins at the common reel rate")
    for ax in (a1, a2, a3, a4):
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    a3.legend(loc="lower left", fontsize="small")  # clear of the twin axis's legend
    for ax in (a3, a4):
        ax.set_xlabel("distance L [m] (the schedule's lengths)")
    a1.set_ylabel("gain")
    a2.set_ylabel("gain")
    a3.set_ylabel("ω [orbital rates]")
    a4.set_ylabel("margin [-]")
    fig.suptitle(f"{report['controller']} on {report['case']}: gains scheduled on the distance "
                 f"(k = {report['params']['rate_constant']:.3g})")
    return fig
