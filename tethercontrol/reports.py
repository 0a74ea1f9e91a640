"""Self-contained HTML report of a case: parameters, equilibria, modes, eigenvalues, Bode, history.

``tethercontrol report CASE --out DIR`` writes ``DIR/report.html`` (figures embedded as PNG, no
external files). The mode tables are built from the same data as ``tethercontrol modes --json``
(:func:`modes_report`), printed with 12 significant digits.
"""

from __future__ import annotations

import base64
import html
import io
import math

import control
import numpy as np
from matplotlib.figure import Figure

from .laws import bind_design
from .linearization import linearize
from .loopanalysis import loop_margins, loop_transfers
from .modal import modes
from .parameters import System
from .simulation import simulate
from .statics import equilibria

#: marker per equilibrium name in the eigenvalue map (filled: exists; hollow: branch only)
_MARKERS = ("o", "s", "^", "D", "v", "P", "X")


def modes_report(system: System, which: str = "all", inputs=None) -> dict:
    """The ``modes --json`` object: case, and per equilibrium its existence, tensions and modes."""
    out = {"case": system.name, "inputs": inputs, "equilibria": []}
    for eq in equilibria(system, which):
        out["equilibria"].append({
            "name": eq.name,
            "exists": eq.exists,
            "reason": eq.reason,
            "tensions_n": list(eq.tensions_n) if eq.exists else None,
            "length_m": eq.length_m if eq.exists else None,
            "alpha_rad": eq.alpha_rad if eq.exists else None,
            "residual": eq.residual if eq.exists else None,
            "modes": [m.to_dict() for m in modes(system, eq, inputs=inputs)] if eq.exists else [],
        })
    return out


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _num(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return "∞" if math.isinf(v) else f"{v:.12g}"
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


def eigenvalue_figure(system: System) -> Figure:
    """s-plane map of the free (no-input) linear models, one marker style per equilibrium.

    Equilibria that do not exist for the full system are drawn hollow, as the linear model of their
    branch alone (``branch_only=True``), and say so in the legend.
    """
    fig = Figure(figsize=(9, 5), layout="constrained")
    ax = fig.add_subplot()
    for k, eq in enumerate(equilibria(system)):
        sys = linearize(system, eq, branch_only=True)
        w = np.linalg.eigvals(np.asarray(sys.A))
        style = dict(marker=_MARKERS[k % len(_MARKERS)], ls="none", ms=9, color=f"C{k}")
        if not eq.exists:
            style.update(mfc="none")
        label = eq.name if eq.exists else f"{eq.name} (branch only: cannot rest)"
        ax.plot(w.real, w.imag, label=label, **style)
    ax.set_yscale("symlog", linthresh=1.0)
    # real parts of an undamped model are round-off: keep a linear axis at least +-1 wide
    reach = max([1.0] + [abs(x) * 1.2 for line in ax.get_lines() for x in line.get_xdata()])
    ax.set_xlim(-reach, reach)
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("Re λ [orbital rates]")
    ax.set_ylabel("Im λ [orbital rates] (symlog)")
    ax.set_title(f"{system.name}: eigenvalues of the linear models (no inputs)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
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


def write_report(system: System, path, orbits: float = 1.0) -> dict:
    """Write the HTML report to ``path``; returns the ``modes_report`` it tabulates."""
    data = modes_report(system, "all")
    eqs = [e for e in equilibria(system)]
    existing = [e for e in eqs if e.exists]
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

    parts.append('<h2 id="modes">Modes</h2>')
    parts.append("<p>Free system (no inputs) about each existing equilibrium; ω in orbital rates "
                 f"(Ω = {system.orbit.rate_rad_s:.6g} rad/s); shape magnitudes of (α, γ, l/l_e) "
                 "with the largest 1. The same numbers as <code>tethercontrol modes --json</code>."
                 "</p>")
    for e in data["equilibria"]:
        if not e["exists"]:
            continue
        mrows = [(html.escape(m["name"]), m["kind"], _num(m["omega"]), _num(m["frequency_hz"]),
                  _num(m["period_s"]), _num(m["period_orbits"]), _num(m["damping_ratio"]),
                  m["stability"], ", ".join(_num(m["shape"][k]) for k in ("alpha", "gamma", "l")))
                 for m in e["modes"]]
        parts.append(f"<h3>{html.escape(e['name'])}</h3>")
        parts.append(_table(["mode", "kind", "omega [Ω]", "frequency [Hz]", "period [s]",
                             "period [orbits]", "damping ratio", "stability", "shape |α|, |γ|, |l/l_e|"],
                            mrows, f"modes-{e['name']}", "modes"))

    figures = [("eigenvalues", "Eigenvalue map", eigenvalue_figure(system))]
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
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(doc)
    return data


def loop_bode_figure(design, system) -> Figure:
    """Bode plot of each loop transfer broken at the plant input (the others closed), with the
    gain and phase crossovers marked. Frequencies in rad/s."""
    ctrl = bind_design(design, system)
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    ax_m, ax_p = fig.subplots(2, 1, sharex=True)
    if not ctrl.linear:
        ax_m.text(0.5, 0.5, f"{design.law}: a switching law has no linear loop transfer",
                  ha="center", va="center", transform=ax_m.transAxes)
        ax_m.set_axis_off()
        ax_p.set_axis_off()
        return fig
    loops, omega = loop_transfers(ctrl)
    margins, _ = loop_margins(ctrl)
    W = system.orbit.rate_rad_s
    for j, (Lj, m) in enumerate(zip(loops, margins, strict=True)):
        resp = np.asarray(control.frequency_response(Lj, omega).complex).ravel()
        pm = m["phase_margin_deg"]
        label = (f"loop {j + 1} ({m['input']}): PM {pm:.0f}°" if pm is not None
                 else f"loop {j + 1} ({m['input']})")
        if m["gain_margin_db"] is not None:
            label += f", GM {m['gain_margin_db']:.1f} dB"
        ls = "-" if j % 2 == 0 else "--"  # symmetric loops overlap
        ax_m.loglog(omega * W, np.abs(resp), color=f"C{j}", ls=ls, lw=1.0, label=label)
        ax_p.semilogx(omega * W, np.degrees(np.angle(resp)), color=f"C{j}", ls=ls, lw=1.0)
        if m["gain_crossover_rad_s"]:
            ax_m.axvline(m["gain_crossover_rad_s"], color=f"C{j}", ls=":", lw=0.8)
    ax_m.axhline(1.0, color="k", lw=0.6)
    ax_p.axhline(-180.0, color="k", lw=0.6)
    ax_p.axhline(180.0, color="k", lw=0.6)
    ax_m.set_ylabel("|L(jω)| [-]")
    ax_p.set_ylabel("phase of L [deg]")
    ax_p.set_yticks([-180, -90, 0, 90, 180])
    ax_p.set_xlabel("frequency ω [rad/s]" + (" (up to the Nyquist frequency)" if ctrl.period else ""))
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    ax_m.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize="small")
    fig.suptitle(f"{design.name} on {system.name}: loop transfers broken at the plant inputs")
    return fig
