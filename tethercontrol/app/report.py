"""Self-contained HTML report of a case: parameters, equilibria, modes, eigenvalues, Bode, history.

``tethercontrol report CASE --out DIR`` writes ``DIR/report.html`` (figures embedded as PNG, no
external files). The mode tables are built from the same data as ``tethercontrol modes --json``
(:func:`modes_report`), printed to 5 significant figures (parameters and equilibria to 12).
The eigenvalue map (:func:`eigenvalue_sets`, :func:`eigenvalue_figure`) shows the free models,
the actuated open-loop models and the shipped linear designs' closed loops, and the report lists
the numbers behind it. :func:`design_text` is what ``tethercontrol design`` prints.
"""

from __future__ import annotations

import base64
import html
import io
import math

import control
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, MultipleLocator, NullFormatter

from ..design.files import designs, load_design
from ..design.laws import bind_design
from ..design.margins import closed_loop_matrices, frequency_grid, loop_margins
from ..errors import ConfigurationError
from ..linear.equilibria import equilibria
from ..linear.linearization import linearize
from ..linear.modal import MARGINAL_TOL, Mode, mode_table, modes
from ..problem.parameters import System
from ..results.outputs import write_text
from ..runs.simulation import simulate

__all__ = [
    "modes_report",
    "eigenvalue_sets",
    "eigenvalue_figure",
    "bode_figure",
    "write_report",
    "loop_bode_figure",
    "margin_lines",
    "design_text",
    "schedule_text",
    "schedule_figure",
]

#: marker per equilibrium name in the eigenvalue map (filled: exists; hollow: branch only)
_MARKERS = ("o", "s", "^", "D", "v", "P", "X")


def modes_report(system: System, which: str = "all", inputs=None, branch_only: bool = False) -> dict:
    """The ``modes --json`` object: case, and per equilibrium its existence, tensions and modes.

    Parameters
    ----------
    system : System
    which : str
        ``"all"``, ``"taut"`` or ``"slack-j"``.
    inputs : {None, "tension", "reel-rate"}
    branch_only : bool
        Also give, for an equilibrium that does not exist, the modes of its branch alone about
        the branch's own rest position (``branch_only_modes``, with that position's
        ``branch_length_m`` and ``branch_alpha_rad``); ``None`` otherwise.

    Each existing equilibrium also lists its ``uncontrollable`` modes (PBH) with ``"tension"``
    and with ``"reel-rate"`` inputs: roll, while every attachment is in the orbital plane.

    Returns
    -------
    dict
        Strict JSON: infinite or undefined values are ``None``.
    """
    out = {"case": system.name, "inputs": inputs, "equilibria": []}
    if system.has_mass:
        out["equilibria"].append(_bead_equilibrium_entry(system, which, inputs))
        return out
    for eq in equilibria(system, which):
        extra = {"branch_only_modes": None, "branch_length_m": None, "branch_alpha_rad": None}
        if branch_only and not eq.exists:
            extra = {"branch_only_modes": [m.to_dict() for m in modes(system, eq, inputs=inputs,
                                                                      branch_only=True)],
                     "branch_length_m": eq.length_m, "branch_alpha_rad": eq.alpha_rad}
        out["equilibria"].append({
            "name": eq.name,
            "exists": eq.exists,
            "reason": eq.reason,
            "tensions_n": list(eq.tensions_n) if eq.exists else None,
            "length_m": eq.length_m if eq.exists else None,
            "alpha_rad": eq.alpha_rad if eq.exists else None,
            "gamma_rad": eq.gamma_rad if eq.exists else None,
            "residual": eq.residual if eq.exists else None,
            "modes": [m.to_dict() for m in modes(system, eq, inputs=inputs)] if eq.exists else [],
            "uncontrollable": ({k: [m.name for m in modes(system, eq, inputs=k) if not m.controllable]
                                for k in ("tension", "reel-rate")} if eq.exists else None),
            **extra,
        })
    return out


def _bead_equilibrium_entry(system: System, which: str, inputs) -> dict:
    """The ``modes --json`` entry of the beaded model's one equilibrium, every segment taut: its
    modes include the string modes ``string-inplane-k`` and ``string-outofplane-k``."""
    from ..linear.beadmodes import bead_equilibrium
    from ..linear.modal import bead_modes
    from ..model import kinematics, plant

    if which not in ("all", "taut"):
        raise ConfigurationError(f"tethers with mass have the taut equilibrium only, got {which!r}")
    prob, y = bead_equilibrium(system)
    sc = system.scaling
    lam = plant.tensions_and_strains(np.zeros(1), y[None], prob.model, prob.act)[0][0]
    lam_end = plant.end_tensions(np.zeros(1), y[None], prob.model, prob.act)[0]
    alpha, gamma, ell = kinematics.angles(y[None, :3])[:3]
    return {
        "name": "taut", "exists": True, "reason": "",
        "tensions_n": sc.force_n(lam).tolist(), "tensions_end_n": sc.force_n(lam_end).tolist(),
        "length_m": float(sc.length_m(ell[0])), "alpha_rad": float(alpha[0]),
        "gamma_rad": float(gamma[0]), "residual": None,
        "modes": [m.to_dict() for m in bead_modes(system, inputs)],
        # not computed: the in-plane and out-of-plane string modes come in pairs a few 1e-4
        # apart, which the numerical PBH test of a central-difference model cannot separate
        "uncontrollable": None,
        "branch_only_modes": None, "branch_length_m": None, "branch_alpha_rad": None,
    }


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _num(v, digits: int = 12) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return "∞" if math.isinf(v) else f"{v:.{digits}g}"
    return html.escape(str(v))


def _table(headers, rows, table_id=None, cls=None) -> str:
    ident = f' id="{table_id}"' if table_id else ""
    klass = f' class="{cls}"' if cls else ""
    head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table{ident}{klass}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _parameter_rows(system: System):
    d = system.to_dict()
    rows = []
    for key, val in d["orbit"].items():
        rows.append(("orbit", key, _num(val)))
    if "rate_rad_s" not in d["orbit"]:
        rows.append(("orbit", "rate_rad_s (from the altitude)", _num(system.orbit.rate_rad_s)))
    rows.append(("subsatellite", "mass_kg", _num(d["subsatellite"]["mass_kg"])))
    for j, (t, td) in enumerate(zip(system.tethers, d["tether"], strict=True), start=1):
        for key, val in td.items():
            rows.append((f"tether {j}", key, _num(val) if not isinstance(val, list)
                         else html.escape(str(val))))
        rows.append((f"tether {j}", "axial stiffness EA [N]", _num(t.axial_stiffness_n)))
    for sec in ("reel", "initial"):
        for key, val in d[sec].items():
            rows.append((sec, key, _num(val)))
    return rows


def eigenvalue_sets(system: System) -> tuple[list[dict], list[str]]:
    """The eigenvalues drawn by :func:`eigenvalue_figure`, in orbital rates (time = theta).

    Returns
    -------
    sets : list of dict
        ``{"label", "group", "eigenvalues", "exists"}`` with ``group`` one of ``"free"`` (no
        inputs, each equilibrium, with its ``modes``; the label says "branch only" for one that
        cannot rest), ``"open loop"``
        (the taut model with tension or reel-rate inputs, actuators held at their equilibrium
        command) and ``"closed loop"`` (each shipped linear design's closed loop, the continuous
        equivalent ``log(z) / T`` of the sampled one).
    notes : list of str
        Designs left out, and why (a case they cannot be bound to).
    """
    sets = []
    for eq in equilibria(system):
        w = np.linalg.eigvals(np.asarray(linearize(system, eq, branch_only=True).A))
        sets.append({"label": f"{eq.name}, no inputs" + ("" if eq.exists else
                                                         " (branch only: cannot rest)"),
                     "group": "free", "eigenvalues": w, "exists": eq.exists, "equilibrium": eq.name,
                     "modes": modes(system, eq, branch_only=True)})
    taut = equilibria(system, "taut")[0]
    notes = []
    if taut.exists:
        for inputs, what in (("tension", ""), ("reel-rate", ": the free modes, a zero per reel")):
            w = np.linalg.eigvals(np.asarray(linearize(system, taut, inputs=inputs).A))
            sets.append({"label": f"taut, {inputs} inputs (open loop{what})", "group": "open loop",
                         "eigenvalues": w, "exists": True})
    for name in designs():
        design = load_design(name)
        try:
            law = bind_design(design, system)
        except ConfigurationError as exc:
            notes.append(f"{name}: not drawn: {exc}")
            continue
        if not law.linear:
            notes.append(f"{name}: a switching law, no linear closed loop to draw")
            continue
        w = np.linalg.eigvals(closed_loop_matrices(law)[3])
        sets.append({"label": f"{name}, closed loop", "group": "closed loop", "eigenvalues": w,
                     "exists": True})
    return sets, notes


#: marker and colour per group and index in the eigenvalue map
_STYLE = {"free": ("o", "s", "^", "D"), "open loop": ("X", "P"), "closed loop": ("v", "<", ">", "h")}
_COLOURS = {"free": ("C0", "C1", "C2", "C3"), "open loop": ("C4", "C5"),
            "closed loop": ("C6", "C8", "C9", "C7")}


def _name_modes(ax, free_sets, top):
    """Write each free mode's name beside it (one label per point, listing the equilibria)."""
    at: dict[tuple, list] = {}
    for st in free_sets:
        for m in st["modes"]:
            if m.kind == "oscillatory" and m.omega <= top:
                at.setdefault((m.name, round(m.eigenvalue.real, 3), round(m.omega, 3)),
                              []).append(st["equilibrium"])
    for (name, re, om), eqs in at.items():
        ax.annotate(f"{name}: {', '.join(eqs)}", (re, om), xytext=(10, -3),
                    textcoords="offset points", fontsize="small", color="0.25")


def eigenvalue_figure(system: System, sets=None) -> Figure:
    """s-plane map of :func:`eigenvalue_sets` (upper half plane: each pair once).

    Left: every eigenvalue, both axes symlog (linear within 1 orbital rate) so that the stiff
    tether modes and the fast closed-loop poles fit beside pitch and roll. Right: a linear zoom
    on pitch and roll. Free models are drawn hollow for a branch that cannot rest.
    """
    sets = eigenvalue_sets(system)[0] if sets is None else sets
    fig = Figure(figsize=(12, 5.4), layout="constrained")
    ax_all, ax_zoom = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.25, 1]})
    count: dict[str, int] = {}
    for st in sets:
        k = count.get(st["group"], 0)
        count[st["group"]] = k + 1
        w = np.asarray(st["eigenvalues"])
        w = w[w.imag >= -1e-12]
        style = dict(marker=_STYLE[st["group"]][k % 4 if st["group"] != "open loop" else k % 2],
                     ls="none", ms=9 if st["group"] == "free" else 8, alpha=0.85,
                     color=_COLOURS[st["group"]][k % len(_COLOURS[st["group"]])],
                     mfc="none" if not st["exists"] or st["group"] != "free" else None,
                     mew=1.6)
        for ax in (ax_all, ax_zoom):
            ax.plot(w.real, np.abs(w.imag), label=st["label"], **style)
    _name_modes(ax_zoom, [st for st in sets if st["group"] == "free"], top=4.0)
    ax_all.set_xscale("symlog", linthresh=1.0)
    ax_all.set_yscale("symlog", linthresh=1.0)
    ax_all.set_ylim(bottom=-0.2)
    ax_zoom.set_xlim(-3.0, 1.5)
    ax_zoom.set_ylim(-0.1, 4.0)
    for ax in (ax_all, ax_zoom):
        ax.axvline(0.0, color="0.5", lw=0.8)
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xlabel("Re λ [orbital rates]" + (" (symlog)" if ax is ax_all else ""))
    ax_all.set_ylabel("Im λ [orbital rates] (symlog)")
    ax_all.set_title("all eigenvalues (Im ≥ 0)")
    ax_zoom.set_title("pitch and roll (zoom)")
    handles, labels = ax_all.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize="small")
    fig.suptitle(f"{system.name}: eigenvalues of the linear models; closed loops: continuous "
                 "equivalents of the sampled designs")
    return fig


def bode_figure(system: System, eq, inputs: str) -> Figure:
    """Bode plots (python-control frequency responses) of the SI linear model from each input to
    pitch and to each tension."""
    sys = linearize(system, eq, inputs=inputs, units="si")
    W = system.orbit.rate_rad_s
    top = max(abs(m.omega) for m in modes(system, eq, inputs=inputs) if m.omega > 0)
    omega = np.logspace(np.log10(0.05 * W), np.log10(10 * top * W), 600)
    # an ideal tension actuator delivers its command (D = I): only pitch is worth a plot then
    n_t = system.n_tethers if inputs == "reel-rate" else 0
    outs = [0] + [3 + j for j in range(n_t)]
    in_unit = {"tension": "N", "reel-rate": "m/s"}[inputs]
    out_unit = ["rad"] + ["N"] * n_t
    out_name = ["pitch α"] + [f"tension {j + 1}" for j in range(n_t)]
    fig = Figure(figsize=(11, 2.6 * len(outs) + 0.8), layout="constrained")
    axes = fig.subplots(len(outs), 2, sharex=True, squeeze=False)
    for j in range(system.n_tethers):
        resp = control.frequency_response(sys[:, j], omega)
        mag = np.abs(np.asarray(resp.complex)).reshape(len(sys.output_labels), -1)
        ph = np.degrees(np.angle(np.asarray(resp.complex).reshape(mag.shape)))
        for row, o in enumerate(outs):
            axes[row, 0].loglog(omega, mag[o], color=f"C{j}", lw=1.0,
                                label=f"from {sys.input_labels[j]}")
            axes[row, 1].semilogx(omega, ph[o], color=f"C{j}", lw=1.0,
                                  label=f"from {sys.input_labels[j]}")
    natural = [m.omega * W for m in modes(system, eq, inputs=inputs) if m.kind == "oscillatory"]
    for row in range(len(outs)):
        axes[row, 0].set_ylabel(f"|{out_name[row]}| [{out_unit[row]}/{in_unit}]")
        axes[row, 1].set_ylabel(f"phase of {out_name[row]} [deg]")
        axes[row, 1].set_yticks([-180, -90, 0, 90, 180])
        for ax in axes[row]:
            ax.grid(True, which="both", alpha=0.3)
            for w in natural:
                ax.axvline(w, color="0.75", lw=0.6, zorder=0)
    for ax in axes[-1]:
        ax.set_xlabel("frequency ω [rad/s] (grey: natural frequencies)")
    axes[0, 1].legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    kind = {"tension": "tension actuators (the delivered tension is the command)",
            "reel-rate": "reel-rate inputs"}[inputs]
    fig.suptitle(f"{system.name}, {eq.name} equilibrium: Bode plots with {kind} (python-control)")
    return fig


def _mode_rows(mode_dicts):
    return [(html.escape(m["name"]), m["kind"], _num(m["omega"], 5), _num(m["frequency_hz"], 5),
             _num(m["period_s"], 5), _num(m["period_orbits"], 5), _num(m["damping_ratio"], 5),
             m["stability"], ", ".join(_num(m["shape"][k], 5) for k in ("alpha", "gamma", "l")))
            for m in mode_dicts]


_MODE_HEAD = ["mode", "kind", "omega [Ω]", "frequency [Hz]", "period [s]", "period [orbits]",
              "damping ratio", "stability", "shape |α|, |γ|, |l/l_e|"]


def _modes_section(system: System, data: dict) -> list[str]:
    parts = ['<h2 id="modes">Modes</h2>',
             "<p>Free system (no inputs) about each existing equilibrium; ω in orbital rates "
             f"(Ω = {system.orbit.rate_rad_s:.6g} rad/s); shape magnitudes of (α, γ, l/l_e) with "
             "the largest 1; 5 significant figures. The same numbers as <code>tethercontrol modes "
             "--json</code> (<code>--branch-only</code> for the branches that cannot rest).</p>"]
    for e in data["equilibria"]:
        if e["exists"]:
            parts.append(f"<h3>{html.escape(e['name'])}</h3>")
            parts.append(_table(_MODE_HEAD, _mode_rows(e["modes"]), f"modes-{e['name']}", "modes"))
        elif e["branch_only_modes"] is not None:
            parts.append(f"<h3>{html.escape(e['name'])}: branch only (cannot rest)</h3>")
            parts.append("<p>The linear model of this branch alone about its own rest position "
                         f"(L = {e['branch_length_m']:.6g} m): the one-slack limit, whose pitch "
                         "a large swing approaches while the load moves between the tethers.</p>")
            parts.append(_table(_MODE_HEAD, _mode_rows(e["branch_only_modes"]),
                                f"modes-{e['name']}-branch-only", "modes"))
    return parts


def _eig_text(w) -> str:
    """Eigenvalues with Im >= 0 to 5 significant figures; a real part below MARGINAL_TOL |lambda|
    (the round-off of an undamped mode, as in the mode tables) is printed as 0."""
    w = sorted((z for z in np.asarray(w) if z.imag >= -1e-12), key=lambda z: (abs(z), z.imag))
    w = [complex(0.0, z.imag) if abs(z.real) <= MARGINAL_TOL * abs(z) else z for z in w]
    return "; ".join(f"{z.real:.5g} ± {z.imag:.5g}j" if abs(z.imag) > 1e-12 else f"{z.real:.5g}"
                     for z in w)


def _eigen_section(system: System) -> tuple[list[str], Figure]:
    sets, notes = eigenvalue_sets(system)
    parts = ['<h2 id="eigenvalues">Eigenvalue map</h2>',
             "<p>Eigenvalues in orbital rates (time θ = Ω t), upper half plane (each pair once): "
             "the free models about each equilibrium, the taut model with tension and with "
             "reel-rate inputs (actuators held), and the closed loops of the shipped linear designs "
             "(continuous equivalents log(z)/T of the sampled loops). With attachment points in "
             "the orbital plane roll is uncontrollable: every closed loop keeps it at 2.</p>"]
    parts += [f"<p>{html.escape(n)}</p>" for n in notes]
    fig = eigenvalue_figure(system, sets)
    parts.append(f'<img id="fig-eigenvalues" alt="Eigenvalue map" src="data:image/png;base64,'
                 f'{_png(fig)}">')
    rows = [(html.escape(st["label"]), st["group"], _eig_text(st["eigenvalues"])) for st in sets]
    parts.append(_table(["model", "group", "eigenvalues (Im ≥ 0) [orbital rates]"], rows,
                        "eigenvalues-table"))
    return parts, fig


def write_report(system: System, path, orbits: float = 1.0) -> dict:
    """Write the HTML report to ``path``; returns the ``modes_report`` it tabulates."""
    data = modes_report(system, "all", branch_only=True)
    existing = [e for e in equilibria(system) if e.exists]
    parts = [f"<h1>tethercontrol report: {html.escape(system.name)}</h1>"]
    parts.append('<h2 id="parameters">Parameters</h2>')
    parts.append(_table(["section", "key", "value"], _parameter_rows(system), "parameters-table"))

    parts.append('<h2 id="equilibria">Equilibria</h2>')
    rows = []
    for e in data["equilibria"]:
        tens = ", ".join(_num(t) for t in e["tensions_n"]) if e["tensions_n"] else "–"
        rows.append((html.escape(e["name"]), "yes" if e["exists"] else "no",
                     _num(e["length_m"]), _num(e["alpha_rad"]), tens,
                     html.escape(e["reason"] or "")))
    parts.append(_table(["equilibrium", "exists", "L [m]", "α [rad]", "tensions [N]", "reason"],
                        rows, "equilibria-table"))
    parts += _modes_section(system, data)
    parts += _eigen_section(system)[0]

    figures = []
    for e in existing:
        for inputs in ("tension", "reel-rate"):
            figures.append((f"bode-{e.name}-{inputs}", f"Bode plots, {e.name}, {inputs} inputs",
                            bode_figure(system, e, inputs)))
    result = simulate(system, orbits=orbits, points_per_orbit=2000)
    figures.append(("history", f"Nonlinear time history ({orbits:g} orbit)", result.plot("overview")))
    for ident, title, fig in figures:
        parts.append(f'<h2 id="{ident}">{html.escape(title)}</h2>')
        parts.append(f'<img id="fig-{ident}" alt="{html.escape(title)}" '
                     f'src="data:image/png;base64,{_png(fig)}">')
    style = ("body{font-family:sans-serif;max-width:1150px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;margin:0.5em 0 1.5em}"
             "td,th{border:1px solid #bbb;padding:3px 8px;font-size:13px;text-align:left}"
             "th{background:#eee}img{max-width:100%}")
    doc = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>tethercontrol: "
           f"{html.escape(system.name)}</title><style>{style}</style></head><body>"
           + "\n".join(parts) + "</body></html>\n")
    write_text(path, doc)  # under a temporary name, renamed: never a half-written report
    return data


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
        out = [f"gain margin       inf (python-control: no phase crossover{band})"]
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
    and min |1 + L| as the robust number. ``stable``: the closed loop is (said beside a negative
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
    if report["margins"]:
        sampled = design.sample_period_s > 0
        out += ["", "loop-at-a-time margins at the plant inputs (the other loops closed), "
                "control.stability_margins" + (" on each sampled loop's exact w-plane equivalent"
                                               if sampled else " on each loop")
                + "; min|1+L| is the robust number:"]
        for m in report["margins"]:
            out += margin_lines(m, cl["stable_except_uncontrollable"])
    return "\n".join(out)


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
