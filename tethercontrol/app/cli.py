"""Command-line interface: ``tethercontrol cases | simulate | modes | design | montecarlo | report
| compile``.

Bad input (unknown case, bad number, unknown key, invalid value) prints one line on stderr and
exits with status 2; nothing here prints a traceback for a user error. Ctrl-C prints
"interrupted at theta = ..." and exits with 130 (:mod:`tethercontrol.interrupts`); the output
files of a command are committed together (:mod:`tethercontrol.results.outputs`), or not at all.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

from .. import interrupts
from ..errors import ConfigurationError, Interrupted, SimulationError
from ..results.outputs import OutputFolder, committed, save_figure

__all__ = ["build_parser", "main"]

#: every plot ``simulate`` may write (an old run's extra ones are removed with the rest)
SIMULATE_PLOTS = ("tension", "pitch", "overview", "actuators", "estimate", "shape")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2 (argparse's default prints the usage too)
        self.exit(2, f"{self.prog}: error: {message}\n")


class _Progress:
    """Progress on stderr, once a run has taken more than a second: a bar on a terminal, and
    otherwise (a log, a pipe) a line at every tenth of the run."""

    def __init__(self, enabled: bool, label: str, bar: bool | None = None):
        self.enabled = enabled
        self.label = label
        self.bar = sys.stderr.isatty() if bar is None else bar
        self.start = time.perf_counter()
        self.shown = False
        self.tenths = 0

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        if elapsed < 1.0 and not self.shown:
            return
        if not self.bar:
            if int(10 * fraction) > self.tenths:
                self.tenths = int(10 * fraction)
                print(f"{self.label}: {10 * self.tenths}% in {elapsed:.1f} s", file=sys.stderr,
                      flush=True)
            return
        width = 30
        filled = int(round(width * fraction))
        sys.stderr.write(
            f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}% "
            f"{elapsed:6.1f} s"
        )
        sys.stderr.flush()
        self.shown = True
        if fraction >= 1.0:
            sys.stderr.write("\n")


def _print_runs(runs):
    """Off a terminal: a line per completed run (as a log reads it), instead of a bar."""
    def report(fraction):
        print(f"montecarlo: {round(fraction * runs)}/{runs} runs done", file=sys.stderr, flush=True)
    return report


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return v


def _cmd_cases(args) -> int:
    from ..problem.casefile import cases

    items = cases()
    width = max(len(k) for k in items)
    for name, desc in items.items():
        print(f"{name:<{width}}  {desc}")
    return 0


def _with_sensor_faults(estimator, faults):
    """``estimator`` with the command line's sensor faults added to its file's."""
    import dataclasses

    from ..problem.faults import SensorFault

    sensor = tuple(f for f in faults if isinstance(f, SensorFault))
    if not sensor:
        return estimator
    if estimator is None:
        raise ConfigurationError(f"--fault {sensor[0].describe()}: a sensor fault needs an "
                                 "estimator (--estimator NAME): the sensors are the estimator's")
    return dataclasses.replace(estimator, faults=estimator.faults + sensor)


def _fault_line(f) -> str:
    """One line of the summary on a fault as it took effect."""
    if f["kind"] == "tether-cut":
        if f["theta"] is None:
            return f"  tether {f['tether']}: the run ended before its cut's controller sample"
        return (f"  tether {f['tether']} cut at {f['time_s']:.6g} s "
                f"({f['theta'] / (2 * math.pi):.4g} orbits)")
    when = (f"flagged {f['flagged_after_s']:.4g} s after it began" if f["flagged_theta"] is not None
            else "never flagged")
    return (f"  {f['kind']} on sensor {f['sensor']} from {f['time_s']:.6g} s: {when}, left out "
            f"{100 * f['flagged_fraction']:.3g} % of its span")


def _cmd_simulate(args) -> int:
    from ..problem.casefile import load_case
    from ..runs.simulation import simulate

    system = load_case(args.case, args.set)
    faults = ()
    if args.fault:
        from ..problem.faults import Fault, parse_fault

        faults = tuple(parse_fault(f) for f in args.fault)
        system = system.replace(faults=system.faults
                                + tuple(f for f in faults if isinstance(f, Fault)))
    controller = estimator = None
    if args.controller is not None:  # (an empty name is refused by the loader, not ignored)
        from ..design.files import load_design

        controller = load_design(args.controller)
    if args.estimator is not None:
        from ..design.files import load_estimator

        estimator = load_estimator(args.estimator)
    estimator = _with_sensor_faults(estimator, faults)
    default = (system.name + (f"-{controller.name}" if controller else "")
               + (f"-{estimator.name}" if estimator else ""))
    out = Path(args.out) if args.out else Path("out") / default
    show = not args.quiet
    progress = _Progress(show, f"simulate {system.name}")
    result = simulate(system, orbits=args.orbits, rtol=args.rtol, atol=args.atol,
                      points_per_orbit=args.points_per_orbit, progress=progress if show else None,
                      controller=controller, estimator=estimator, seed=args.seed,
                      check_strain=not args.no_strain_limit, force=args.force)
    summary = result.summary()
    kinds = (("tension", "pitch", "overview") + (("actuators",) if result.controller else ())
             + (("estimate",) if result.estimator else ())
             + (("shape",) if system.has_mass else ()))
    with OutputFolder(out, ["history.csv"] + [f"{k}.png" for k in SIMULATE_PLOTS]) as folder:
        result.to_csv(folder.file("history.csv"))
        for kind in kinds:
            folder.savefig(f"{kind}.png", result.plot(kind), dpi=120)
        folder.commit(summary, indent=2)
    if not args.quiet:
        counts = summary["event_counts"]
        print(f"{system.name}: {summary['orbits']:.3g} orbits in {result.wall_s:.3g} s "
              f"({result.nfev} evaluations)")
        print("  mean tension [N]: " + ", ".join(f"{v:.4g}" for v in summary["mean_tension_n"])
              + f"  (total {summary['mean_total_tension_n']:.4g})")
        print(f"  max |pitch| {math.degrees(summary['max_abs_alpha_rad']):.3g} deg, "
              f"max |roll| {math.degrees(summary['max_abs_gamma_rad']):.3g} deg")
        print(f"  slack events per tether {counts['slack']}, taut events {counts['taut']}; slack "
              + ", ".join(f"{100 * v:.3g} %" for v in summary["slack_fraction"]) + " of the time")
        print("  largest strain " + ", ".join(f"{v:.3g}" for v in summary["max_strain"])
              + f" ({100 * summary['max_strain_over_breaking']:.3g} % of the breaking strain)")
        for f in summary["faults"]:
            print(_fault_line(f))
        if result.controller:
            c = result.controller
            print(f"  controller {c['name']} ({c['law']}, {c['actuator']}): {c['switches']} switches, "
                  f"reel travel " + ", ".join(f"{v:.4g}" for v in c["reel_travel_m"]) + " m")
            if c.get("mpc"):
                m = c["mpc"]
                print(f"  programs: {m['solves']}, median {m['solve_ms_median']:.3g} ms; an input "
                      f"bound bound at {m['input_bound_samples']}, a softened bound exceeded at "
                      f"{m['softened_samples']}, {m['fallbacks']} fallbacks, {m['inaccurate']} "
                      "solved inaccurate")
        if result.estimator:
            e = result.estimator
            state = (f"DIVERGED at theta={e['diverged_theta']:.4g}" if e["diverged"]
                     else "not diverged")
            print(f"  estimator {e['name']} (seed {e['seed']}): RMS pitch error "
                  f"{e['rms_alpha_error_rad']:.3g} rad, mean NEES {e['mean_nees']:.3g} (dim 6), "
                  f"mean NIS {e['mean_nis']:.3g} (dim {e['nis_dimension']}), {e['gated']} readings "
                  f"gated, {state}")
        print(f"  wrote {out}/history.csv, summary.json, " + ", ".join(f"{k}.png" for k in kinds))
    return 0


def _cmd_modes(args) -> int:
    from ..linear.equilibria import mode_names
    from ..linear.modal import Mode, mode_table
    from ..linear.report import modes_report
    from ..problem.casefile import load_case

    system = load_case(args.case, args.set)
    allowed = mode_names(system) + ["all"]
    if args.equilibrium not in allowed:
        raise ConfigurationError(
            f"--equilibrium must be one of {', '.join(allowed)} for this case, got {args.equilibrium!r}"
        )
    inputs = None if args.inputs == "none" else args.inputs
    report = modes_report(system, args.equilibrium, inputs, branch_only=args.branch_only)
    if args.json:
        print(json.dumps(report, allow_nan=False))
        return 0
    if "floquet" in report:
        return _print_floquet(report, system)
    print(f"{system.name}: modes about the vertical equilibria"
          + (f", inputs: {inputs}" if inputs else "") + " (omega in orbital rates, "
          f"Omega = {system.orbit.rate_rad_s:.6g} rad/s)")
    for eq in report["equilibria"]:
        print()
        if not eq["exists"]:
            print(f"{eq['name']}: does not exist: {eq['reason']}")
            if eq["branch_only_modes"] is None:
                print("  (--branch-only shows the modes of this branch alone, the one-slack limit)")
                continue
            print(f"{eq['name']}, branch only (this branch alone about its own rest position, "
                  f"L = {eq['branch_length_m']:.9g} m, pitch "
                  f"{math.degrees(eq['branch_alpha_rad']):.5g} deg; the other tethers slack):")
            print(mode_table([Mode.from_dict(m) for m in eq["branch_only_modes"]]))
            continue
        tens = ", ".join(f"{t:.6g}" for t in eq["tensions_n"])
        print(f"{eq['name']}: L = {eq['length_m']:.9g} m, pitch {math.degrees(eq['alpha_rad']):.4g} deg, "
              f"roll {math.degrees(eq['gamma_rad']):.4g} deg, tensions [{tens}] N")
        print(mode_table([Mode.from_dict(m) for m in eq["modes"]]))
        if eq["uncontrollable"] is None:
            print("controllability: not computed for tethers with mass (see beadmodes)")
        else:
            print(_controllability_line(eq["uncontrollable"]))
    return 0


def _print_floquet(report, system) -> int:
    """``modes`` on an eccentric orbit: the periodic solution and its Floquet modes."""
    p = report["periodic"]
    print(f"{system.name}: eccentric orbit (e = {report['eccentricity']:g}); the rest state is "
          "a periodic libration over one orbit (Floquet analysis; exponents in orbital rates)")
    if not p["exists"]:
        print(f"  no periodic solution: {p['reason']}")
        return 0
    print(f"  periodic solution: largest pitch {p['max_abs_alpha_rad']:.4g} rad, roll "
          f"{p['max_abs_gamma_rad']:.3g} rad, distance {p['length_m'][0]:.9g} to "
          f"{p['length_m'][1]:.9g} m, smallest tension {p['min_tension_n']:.4g} N "
          f"({p['iterations']} Newton steps, residual {p['residual']:.2g})")
    print(f"  {'mode':<14}{'|multiplier|':>14}{'arg [rad]':>12}{'exponent re':>14}"
          f"{'exponent im':>14}  stable")
    for m in report["floquet"]:
        mu = complex(*m["multiplier"])
        print(f"  {m['name']:<14}{abs(mu):>14.10f}{math.atan2(mu.imag, mu.real):>12.5f}"
              f"{m['exponent'][0]:>14.3e}{m['exponent'][1]:>14.6f}  {m['stable']}")
    return 0


def _controllability_line(unc: dict) -> str:
    """One line: which modes tension and reel-rate actuators cannot reach (PBH test)."""
    if not any(unc.values()):
        return "controllable: every mode, with tension and with reel-rate inputs"
    return "uncontrollable: " + "; ".join(
        f"{', '.join(names) or 'none'} with {kind} inputs" for kind, names in unc.items())


def _cmd_design(args) -> int:
    from ..design.files import load_design
    from ..design.laws import bind_design
    from ..design.margins import design_report
    from ..design.report import design_text, loop_bode_figure
    from ..problem.casefile import load_case

    system = load_case(args.case, args.set)
    design = load_design(args.controller)
    law = bind_design(design, system)
    report = design_report(design, system, law)
    if "mpc" in report:
        report["mpc"]["nominal_run"] = _nominal_mpc_run(design, system)
    out = Path(args.out) if args.out else Path("out") / f"design-{design.name}-{system.name}"
    out.mkdir(parents=True, exist_ok=True)
    if law.schedule is not None:
        return _print_schedule(report, out, args.json)
    save_figure(out / "loop_bode.png", loop_bode_figure(design, system, law), dpi=110)
    report["loop_bode_png"] = str(out / "loop_bode.png")
    if args.json:
        print(json.dumps(report, allow_nan=False))
        return 0
    print(design_text(report, design))
    print(f"\nwrote {out / 'loop_bode.png'}")
    return 0


def _nominal_mpc_run(design, system, orbits=0.5) -> dict:
    """Half an orbit of ``system`` from its start under the model-predictive ``design``: where
    the constraints bound and what the programs cost (the controller's ``mpc`` record)."""
    from ..runs.simulation import simulate

    r = simulate(system, orbits=orbits, controller=design, points_per_orbit=200)
    return {"case": system.name, "orbits": orbits, "stats": r.controller["mpc"]}


def _print_schedule(report, out, as_json) -> int:
    from ..design.report import schedule_figure, schedule_text

    png = out / "schedule_gains.png"
    save_figure(png, schedule_figure(report), dpi=110)
    report["schedule_gains_png"] = str(png)
    if as_json:
        print(json.dumps(report, allow_nan=False))
        return 0
    print(schedule_text(report))
    print(f"\nwrote {png}")
    return 0


def _cmd_montecarlo(args) -> int:
    from ..runs.montecarlo import figures, run_montecarlo

    if args.runs < 2:
        raise ConfigurationError(f"--runs must be >= 2, got {args.runs}")
    if args.workers is not None and args.workers < 1:
        raise ConfigurationError(f"--workers must be >= 1, got {args.workers}")
    if args.seed < 0:
        raise ConfigurationError(f"--seed must be >= 0, got {args.seed}")
    show = sys.stderr.isatty()
    bar = _Progress(show, f"montecarlo {args.runs} runs")
    summary, _ = run_montecarlo(args.case, args.controller, args.estimator, runs=args.runs,
                                orbits=args.orbits, seed=args.seed, workers=args.workers,
                                scheduler=args.scheduler, overrides=args.set,
                                progress=bar if show else _print_runs(args.runs))
    name = f"montecarlo-{Path(args.case).stem}-{args.controller or 'open'}-{args.estimator}"
    out = Path(args.out) if args.out else Path("out") / name
    with OutputFolder(out, ["montecarlo.png"], summary="montecarlo.json") as folder:
        folder.savefig("montecarlo.png", figures(summary), dpi=110)
        folder.commit(summary)
    ne, ni = summary["nees"], summary["nis"]
    print(f"{summary['runs']} runs of {summary['case']} ({summary['executor']}), "
          f"{summary['orbits']:g} orbits each; estimator {summary['estimator']}, controller "
          f"{summary['controller'] or 'none (open loop)'}")
    for label, x in (("NEES", ne), ("NIS ", ni)):
        print(f"  average {label} {x['average']:.3g} (dim {x['dimension']}; 95 % bounds "
              f"{x['bounds_95'][0]:.3g}..{x['bounds_95'][1]:.3g}; inside at "
              f"{_share(x['fraction_of_times_inside'])} % of times): "
              + ("consistent" if x["consistent"] else "NOT consistent"))
    print(f"  RMS pitch error {summary['rms_alpha_error_rad']:.3g} rad, pitch rate "
          f"{summary['rms_alpha_dtheta_error']:.3g}; diverged runs {summary['diverged_runs']}")
    if summary.get("truth_fed_swing_rad"):
        med = statistics.median(summary["final_swing_rad"])
        med_t = statistics.median(summary["truth_fed_swing_rad"])
        print(f"  median last-orbit pitch swing {med:.3g} rad, reading the truth from the same "
              f"starts {med_t:.3g} rad ({med / med_t:.2f}x)")
    if summary["failed_runs"]:
        print(_failed_line(summary))
    print(f"  wrote {out}/montecarlo.json, montecarlo.png")
    return 0


def _share(fraction) -> str:
    """A share of times in per cent, to 0.1 and rounded down, so that a share just under the
    90 % the consistency test asks for never prints as 90."""
    return f"{math.floor(1000 * fraction + 1e-9) / 10:.1f}"


def _failed_line(summary) -> str:
    """The Monte Carlo's runs that stopped, by why, in one line."""
    from ..runs.montecarlo import FAILED_KINDS

    parts = []
    for kind, text in FAILED_KINDS.items():
        runs = [f for f in summary["failed_runs"] if f["kind"] == kind]
        if runs:
            at = ", ".join(f"{f['index']}" + ("" if f["theta"] is None else
                                              f" at {f['theta'] / (2 * math.pi):.3g} orbits")
                           for f in runs)
            parts.append(f"{len(runs)} where {text} (run {at})")
    return (f"  {len(summary['failed_runs'])} of them stopped: " + "; ".join(parts)
            + f"; the averages are over the other {summary['averaged_runs']}")


def _cmd_compile(args) -> int:
    from ..runs.ahead import compile_ahead

    compile_ahead(args.jobs)
    return 0


def _cmd_report(args) -> int:
    from ..problem.casefile import load_case
    from .report import write_report

    system = load_case(args.case, args.set)
    out = Path(args.out) if args.out else Path("out") / system.name
    write_report(system, out / "report.html", orbits=args.orbits)
    print(f"wrote {out / 'report.html'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="tethercontrol", description="Tethered-subsatellite dynamics and control.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    c = sub.add_parser("cases", help="list the preset cases")
    c.set_defaults(func=_cmd_cases)

    s = sub.add_parser("simulate", help="simulate a case and write history.csv, summary.json, plots")
    s.add_argument("case", help="preset name (see `tethercontrol cases`) or path to a .toml case file")
    s.add_argument("--orbits", type=_positive_float, default=2.0, help="duration in orbits (default 2)")
    s.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case value, e.g. subsatellite.mass_kg=300, tether.2.length_m=900")
    s.add_argument("--fault", action="append", default=[], metavar="KIND:N@ORBITS",
                   help="add a fault: tether-cut:2@0.5 (tether 2 cut at 0.5 orbit; @2650s for "
                        "seconds), or a sensor's, with --estimator: KIND:SENSOR@ORBITS[-ORBITS]"
                        "[=VALUE], KIND sensor-stuck, -bias (VALUE N), -dropout, -noise (VALUE "
                        "times); may be given more than once")
    s.add_argument("--out", help="output folder (default out/CASE)")
    s.add_argument("--rtol", type=_positive_float, default=1e-9, help="relative tolerance (1e-9)")
    s.add_argument("--atol", type=_positive_float, default=1e-11, help="absolute tolerance (1e-11)")
    s.add_argument("--points-per-orbit", type=int, default=2000, help="output samples per orbit")
    s.add_argument("--controller", metavar="NAME|FILE.toml",
                   help="run in closed loop with a controller design (see `tethercontrol design`)")
    s.add_argument("--estimator", metavar="NAME|FILE.toml",
                   help="run tension sensors and an estimator in the loop (ekf, ekf-plain, "
                        "ukf); the controller then acts on the estimate")
    s.add_argument("--seed", type=int, default=0, help="seed of the sensor noise (default 0)")
    s.add_argument("--quiet", action="store_true", help="no progress bar and no summary on stdout")
    s.add_argument("--no-strain-limit", action="store_true",
                   help="run on past a tether's breaking strain (tether.breaking_strain, default "
                        "0.01 for steel) instead of stopping there")
    s.add_argument("--force", action="store_true",
                   help="allow more than 1e7 output samples (orbits x points per orbit), as long as "
                        "they fit in half the memory")
    s.set_defaults(func=_cmd_simulate)

    m = sub.add_parser("modes", help="equilibria and linear modes (pitch, roll, longitudinal)")
    m.add_argument("case", help="preset name or path to a .toml case file")
    m.add_argument("--equilibrium", default="taut", metavar="taut|slack-J|all",
                   help="which equilibrium: taut (default), slack-J (only tether J taut), or all")
    m.add_argument("--inputs", default="none", choices=("none", "tension", "reel-rate"),
                   help="actuators of the linear model (default none)")
    m.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case value")
    m.add_argument("--branch-only", action="store_true",
                   help="for a slack-J state that cannot rest (equal tethers: the other one would "
                        "be stretched), also print the modes of that branch alone about its own "
                        "rest position, marked 'branch only'. This one-slack limit (pitch about "
                        "sqrt(3) orbital rates) is what explains the pitch frequency drop at 1 km: "
                        "the taut two-tether pitch (3.52 there) holds only below a 1.6 mrad swing, "
                        "and larger swings, which slacken one tether at a time, fall towards it")
    m.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    m.set_defaults(func=_cmd_modes)

    d = sub.add_parser("design", help="linear design of a controller: gains, modes, margins, Bode")
    d.add_argument("controller", metavar="NAME|FILE.toml", help="shipped design name or a design file")
    d.add_argument("--case", required=True, help="preset name or case file to design for")
    d.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case value")
    d.add_argument("--json", action="store_true", help="print one JSON object")
    d.add_argument("--out", help="folder for loop_bode.png, or schedule_gains.png for a law along a "
                   "program (default out/design-NAME-CASE)")
    d.set_defaults(func=_cmd_design)

    mc = sub.add_parser("montecarlo", help="seeded closed-loop runs: NEES, NIS, errors, amplitudes")
    mc.add_argument("case", help="preset name or path to a .toml case file")
    mc.add_argument("--controller", metavar="NAME|FILE.toml", help="controller design (optional)")
    mc.add_argument("--estimator", metavar="NAME|FILE.toml", default="ekf",
                    help="estimator design (default ekf)")
    mc.add_argument("--runs", type=int, default=20, help="number of runs (default 20)")
    mc.add_argument("--orbits", type=_positive_float, default=1.0, help="orbits per run (default 1)")
    mc.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    mc.add_argument("--workers", type=int, help="local processes (default: all cores)")
    mc.add_argument("--scheduler", metavar="ADDRESS",
                    help="Dask distributed scheduler address (needs tethercontrol[dask])")
    mc.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                    help="override a case value")
    mc.add_argument("--out", help="output folder (default out/montecarlo-CASE-CONTROLLER-ESTIMATOR)")
    mc.set_defaults(func=_cmd_montecarlo)

    r = sub.add_parser("report", help="HTML report: parameters, equilibria, modes, eigenvalues, "
                                      "Bode plots, time history")
    r.add_argument("case", help="preset name or path to a .toml case file")
    r.add_argument("--out", help="output folder (default out/CASE); writes report.html")
    r.add_argument("--orbits", type=_positive_float, default=1.0,
                   help="length of the time history in orbits (default 1)")
    r.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case value")
    r.set_defaults(func=_cmd_report)

    k = sub.add_parser("compile", help="compile the numba kernels of every run path now, once "
                                       "after an install or an update (make does it), so that "
                                       "no first run waits")
    k.add_argument("--jobs", type=int, choices=(1, 2),
                   help="processes (default: 2 where there are two cores or more)")
    k.set_defaults(func=_cmd_compile)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    done = len(committed)
    try:
        with interrupts.deferred():  # Ctrl-C: taken at the next safe point, never inside numba
            return args.func(args)
    except KeyboardInterrupt as exc:
        where = str(exc) if isinstance(exc, Interrupted) else "interrupted"
        wrote = ("" if len(committed) > done
                 else "; no output folder was changed" if args.command != "cases" else "")
        print(f"tethercontrol: {where}{wrote}", file=sys.stderr)
        return 130
    except ConfigurationError as exc:
        print(f"tethercontrol: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"tethercontrol: simulation failed: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # output piped into e.g. `head`: stop quietly
        sys.stderr.close()
        return 0
    except OSError as exc:
        print(f"tethercontrol: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
