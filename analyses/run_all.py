"""``make demo``: reproduce the paper's figures (Figs. 2-6), Figs. 7 and 8 (beyond it), and the modal, controller and tether-mass studies.

Usage: ``python -m analyses.run_all [--out out] [--jobs N] [--only NAME ...] [--long]``; the
analyses run in parallel processes, one per core by default. ``--long`` (``make demo-long``)
adds the studies that take minutes (:data:`LONG`). Ctrl-C ends them: the analyses finished
by then are written whole, the index is not. Each figure's script writes its PNG and a
Markdown note setting the paper's statements beside our numbers; this writes ``index.md`` too.
"""

from __future__ import annotations

import argparse
import importlib
import os
import time
from pathlib import Path

from tethercontrol.interrupts import in_workers

from ._common import write_outputs, write_text

MODULES = (
    "fig2_tension_100km",
    "fig3_tension_1km",
    "fig4_pitch_retrieval_1km",
    "fig5_tension_retrieval_100km",
    "fig6_onoff_1km",
    "fig7_pitch_roll_four_tethers",
    "fig8_controlled_retrieval",
    "fig9_tether_cut",
    "fig10_eccentric",
    "study_drag",
    "study_modes_vs_length",
    "study_pitch_vs_amplitude",
    "study_retrieval_modes",
    "study_controllers",
    "study_estimation",
    "study_nees_criterion",
    "study_bead_convergence",
    "study_bead_robustness",
    "study_sensor_faults",
    "study_mpc",
)
#: the studies that take minutes, run with ``--long`` (``make demo-long``): the tension laws
#: through winches on tethers with mass
LONG = ("study_winch",)


#: the analyses that take longest (seconds to tens of seconds each), longest first, started
#: before the others so that the workers finish together
_LONG_FIRST = ("study_winch", "study_bead_robustness", "study_mpc", "study_nees_criterion",
               "study_estimation", "study_bead_convergence", "study_sensor_faults",
               "fig8_controlled_retrieval", "fig10_eccentric", "study_controllers")


def _one(name: str, out: Path) -> tuple[str, float, list[Path], str]:
    """Run analysis ``name`` and write its figures and note into ``out`` (in a worker)."""
    mod = importlib.import_module(f"analyses.{name}")
    start = time.perf_counter()
    metrics, figures = mod.run()
    note = mod.note(metrics)
    paths = write_outputs(out, mod.STEM, figures, note)
    return name, time.perf_counter() - start, paths, note.splitlines()[0].lstrip("# ")


def _one_of(args):
    return _one(*args)


def _index_line(stem: str, title: str, paths: list[Path]) -> str:
    pngs = ", ".join(f"[{p.name}]({p.name})" for p in paths if p.suffix == ".png")
    return f"- [{title}]({stem}.md); figure {pngs}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out", help="output folder (default out/)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="analyses run at once, each in its own process (default: every core; "
                         "1 runs them in this process)")
    ap.add_argument("--only", nargs="+", metavar="NAME", choices=MODULES + LONG,
                    help="these analyses only (default: all but the long ones)")
    ap.add_argument("--long", action="store_true",
                    help=f"with the studies that take minutes ({', '.join(LONG)})")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs must be an integer >= 1, got {args.jobs}")
    out = Path(args.out)
    every = MODULES + LONG
    if args.only is not None:
        modules = [m for m in every if m in args.only]
    else:
        modules = [m for m in every if m in MODULES or args.long]
    order = [m for m in _LONG_FIRST if m in modules] + [m for m in modules if m not in _LONG_FIRST]
    lines = {}
    n = len(modules)

    def done(result):
        name, took, paths, title = result
        lines[name] = _index_line(importlib.import_module(f"analyses.{name}").STEM, title, paths)
        print(f"[{len(lines)}/{n}] {name}: {took:.1f} s -> " + ", ".join(str(p) for p in paths),
              flush=True)

    try:
        if args.jobs == 1:
            for name in order:
                print(f"[{len(lines) + 1}/{n}] {name} ...", flush=True)
                done(_one(name, out))
        else:
            # (numba compiles nothing here when make has run `tethercontrol compile`; otherwise
            # each worker compiles what it needs, safely, but twice)
            print(f"running {n} analyses on {min(args.jobs, n)} processes, the longest first",
                  flush=True)
            in_workers(_one_of, [(name, out) for name in order], min(args.jobs, n), done)
    except KeyboardInterrupt:
        print(f"interrupted: {len(lines)} of {n} analyses written (each whole); "
              f"{out / 'index.md'} not changed", flush=True)
        raise SystemExit(130) from None
    # the index in the modules' order, whatever order they finished in
    # (an analysis not run this time, by --only or without --long, keeps its line while its
    # note is there)
    for m in every:
        stem = importlib.import_module(f"analyses.{m}").STEM
        if m not in lines and (out / f"{stem}.md").exists():
            title = (out / f"{stem}.md").read_text().splitlines()[0].lstrip("# ")
            lines[m] = _index_line(stem, title, sorted(out.glob(f"{stem}_*.png")))
    index = ["# tethercontrol: the paper's figures reproduced, and the modal and controller "
             "studies", ""] + [lines[m] for m in every if m in lines]
    write_text(out / "index.md", "\n".join(index) + "\n")
    print(f"wrote {out / 'index.md'}")


if __name__ == "__main__":
    main()
