"""Command-line interface: ``tethercontrol cases | simulate | modes | report``.

Bad input (unknown case, bad number, unknown key, invalid value) prints one line on stderr and
exits with status 2; nothing here prints a traceback for a user error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from .errors import ConfigurationError, SimulationError


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2 (argparse's default prints the usage too)
        self.exit(2, f"{self.prog}: error: {message}\n")


class _Progress:
    """A progress bar on stderr, shown once a run has taken more than a second."""

    def __init__(self, enabled: bool, label: str):
        self.enabled = enabled
        self.label = label
        self.start = time.perf_counter()
        self.shown = False

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        if elapsed < 1.0 and not self.shown:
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


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return v


def _cmd_cases(args) -> int:
    from .casefile import cases

    items = cases()
    width = max(len(k) for k in items)
    for name, desc in items.items():
        print(f"{name:<{width}}  {desc}")
    return 0


def _cmd_simulate(args) -> int:
    from .casefile import load_case
    from .simulation import simulate

    system = load_case(args.case, args.set)
    out = Path(args.out) if args.out else Path("out") / system.name
    show = not args.quiet and sys.stderr.isatty()
    progress = _Progress(show, f"simulate {system.name}")
    result = simulate(system, orbits=args.orbits, rtol=args.rtol, atol=args.atol,
                      points_per_orbit=args.points_per_orbit, progress=progress)
    out.mkdir(parents=True, exist_ok=True)
    result.to_csv(out / "history.csv")
    summary = result.summary()
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    for kind in ("tension", "pitch", "overview"):
        fig = result.plot(kind)
        fig.savefig(out / f"{kind}.png", dpi=120)
    if not args.quiet:
        counts = summary["event_counts"]
        print(f"{system.name}: {summary['orbits']:.3g} orbits in {result.wall_s:.3g} s "
              f"({result.nfev} evaluations)")
        print("  mean tension [N]: " + ", ".join(f"{v:.4g}" for v in summary["mean_tension_n"])
              + f"  (total {summary['mean_total_tension_n']:.4g})")
        print(f"  max |pitch| {math.degrees(summary['max_abs_alpha_rad']):.3g} deg, "
              f"max |roll| {math.degrees(summary['max_abs_gamma_rad']):.3g} deg")
        print(f"  slack events per tether {counts['slack']}, taut events {counts['taut']}")
        print(f"  wrote {out}/history.csv, summary.json, tension.png, pitch.png, overview.png")
    return 0


def _cmd_modes(args) -> int:
    from .casefile import load_case
    from .equilibrium import mode_names
    from .modes import Mode, mode_table
    from .reports import modes_report

    system = load_case(args.case, args.set)
    allowed = mode_names(system) + ["all"]
    if args.equilibrium not in allowed:
        raise ConfigurationError(
            f"--equilibrium must be one of {', '.join(allowed)} for this case, got {args.equilibrium!r}"
        )
    inputs = None if args.inputs == "none" else args.inputs
    report = modes_report(system, args.equilibrium, inputs)
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"{system.name}: modes about the vertical equilibria"
          + (f", inputs: {inputs}" if inputs else "") + " (omega in orbital rates, "
          f"Omega = {system.orbit.rate_rad_s:.6g} rad/s)")
    for eq in report["equilibria"]:
        print()
        if not eq["exists"]:
            print(f"{eq['name']}: does not exist: {eq['reason']}")
            continue
        tens = ", ".join(f"{t:.6g}" for t in eq["tensions_n"])
        print(f"{eq['name']}: L = {eq['length_m']:.9g} m, pitch {math.degrees(eq['alpha_rad']):.4g} deg, "
              f"tensions [{tens}] N")
        print(mode_table([Mode.from_dict(m) for m in eq["modes"]]))
    return 0


def _cmd_report(args) -> int:
    from .casefile import load_case
    from .reports import write_report

    system = load_case(args.case, args.set)
    out = Path(args.out) if args.out else Path("out") / system.name
    out.mkdir(parents=True, exist_ok=True)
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
    s.add_argument("--out", help="output folder (default out/CASE)")
    s.add_argument("--rtol", type=_positive_float, default=1e-9, help="relative tolerance (1e-9)")
    s.add_argument("--atol", type=_positive_float, default=1e-11, help="absolute tolerance (1e-11)")
    s.add_argument("--points-per-orbit", type=int, default=2000, help="output samples per orbit")
    s.add_argument("--quiet", action="store_true", help="no progress bar and no summary on stdout")
    s.set_defaults(func=_cmd_simulate)

    m = sub.add_parser("modes", help="equilibria and linear modes (pitch, roll, longitudinal)")
    m.add_argument("case", help="preset name or path to a .toml case file")
    m.add_argument("--equilibrium", default="taut", metavar="taut|slack-J|all",
                   help="which equilibrium: taut (default), slack-J (only tether J taut), or all")
    m.add_argument("--inputs", default="none", choices=("none", "tension", "reel-rate"),
                   help="actuators of the linear model (default none)")
    m.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case value")
    m.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    m.set_defaults(func=_cmd_modes)

    r = sub.add_parser("report", help="HTML report: parameters, equilibria, modes, eigenvalues, "
                                      "Bode plots, time history")
    r.add_argument("case", help="preset name or path to a .toml case file")
    r.add_argument("--out", help="output folder (default out/CASE); writes report.html")
    r.add_argument("--orbits", type=_positive_float, default=1.0,
                   help="length of the time history in orbits (default 1)")
    r.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a case value")
    r.set_defaults(func=_cmd_report)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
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
