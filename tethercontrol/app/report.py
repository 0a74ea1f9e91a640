"""Self-contained HTML report of a case: parameters, equilibria, modes, eigenvalues, Bode, history.

``tethercontrol report CASE --out DIR`` writes ``DIR/report.html`` (figures embedded as PNG, no
external files). The mode tables are built from the same data as ``tethercontrol modes --json``
(:func:`tethercontrol.linear.report.modes_report`), printed to 5 significant figures
(parameters and equilibria to 12). The eigenvalue map (:func:`eigenvalue_sets`,
:func:`eigenvalue_figure`) shows the free models, the actuated open-loop models and the shipped
linear designs' closed loops, and the report lists the numbers behind it.
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import control
import numpy as np
from matplotlib.figure import Figure

from ..design.files import designs, load_design
from ..design.laws import bind_design
from ..design.margins import closed_loop_matrices
from ..errors import ConfigurationError
from ..linear.equilibria import equilibria
from ..linear.linearization import linearize
from ..linear.modal import MARGINAL_TOL, modes
from ..linear.report import modes_report
from ..problem.parameters import System
from ..results.outputs import write_text
from ..runs.simulation import check_orbits, simulate

__all__ = ["bode_figure", "eigenvalue_figure", "eigenvalue_sets", "write_report"]

#: marker per equilibrium name in the eigenvalue map (filled: exists; hollow: branch only)
_MARKERS = ("o", "s", "^", "D", "v", "P", "X")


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
    for key, val in d["subsatellite"].items():
        rows.append(("subsatellite", key, _num(val)))
    for j, (t, td) in enumerate(zip(system.tethers, d["tether"], strict=True), start=1):
        for key, val in td.items():
            rows.append((f"tether {j}", key, _num(val)))
        rows.append((f"tether {j}", "axial stiffness EA [N]", _num(t.axial_stiffness_n)))
    for sec in ("reel", "initial", "atmosphere"):
        for key, val in d.get(sec, {}).items():
            rows.append((sec, key, _num(val)))
    # (the optional tables, one group per entry: a winch by its tether, faults in their order)
    for w in d.get("winch", []):
        rows += [(f"winch {w['tether']}", key, _num(val)) for key, val in w.items()
                 if key != "tether"]
    for k, f in enumerate(d.get("fault", []), start=1):
        rows += [(f"fault {k}", key, _num(val)) for key, val in f.items()]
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
                     "modes": modes(system, eq, branch_only=not system.has_mass)})
    taut = equilibria(system, "taut")[0]
    notes = []
    if taut.exists:
        for inputs, what in (("tension", ""), ("reel-rate", ": the free modes, a zero per reel")):
            w = np.linalg.eigvals(np.asarray(linearize(system, taut, inputs=inputs).A))
            sets.append({"label": f"taut, {inputs} inputs (open loop{what})", "group": "open loop",
                         "eigenvalues": w, "exists": True})
    for name in designs():
        design = load_design(name)
        if design.law.startswith("mpc-"):
            notes.append(f"{name}: where no constraint binds its closed loop is the LQR's with the "
                         "same weights (drawn as that)")
            continue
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
    """Write the HTML report to ``path`` (making its folder); returns the ``modes_report`` it
    tabulates. Nothing is written if an argument is refused or the run fails."""
    check_orbits(orbits)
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
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_text(path, doc)  # under a temporary name, renamed: never a half-written report
    return data


