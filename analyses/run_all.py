"""``make demo``: reproduce the paper's figures (Figs. 2-6), Figs. 7 and 8 (beyond it), and the modal, controller and tether-mass studies.

Usage: ``python -m analyses.run_all [--out out]``. Each figure's script writes its PNG and a
Markdown note setting the paper's statements beside our numbers; this writes ``index.md`` too.
"""

from __future__ import annotations

import argparse
import importlib
import time
from pathlib import Path

from ._common import write_outputs

MODULES = (
    "fig2_tension_100km",
    "fig3_tension_1km",
    "fig4_pitch_retrieval_1km",
    "fig5_tension_retrieval_100km",
    "fig6_onoff_1km",
    "fig7_pitch_roll_four_tethers",
    "fig8_controlled_retrieval",
    "study_modes_vs_length",
    "study_pitch_vs_amplitude",
    "study_retrieval_modes",
    "study_controllers",
    "study_estimation",
    "study_nees_criterion",
    "study_bead_convergence",
    "study_bead_robustness",
)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out", help="output folder (default out/)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    lines = ["# tethercontrol: the paper's figures reproduced, and the modal and controller studies", ""]
    for i, name in enumerate(MODULES, 1):
        print(f"[{i}/{len(MODULES)}] {name} ...", flush=True)
        mod = importlib.import_module(f"analyses.{name}")
        start = time.perf_counter()
        metrics, figures = mod.run()
        paths = write_outputs(out, mod.STEM, figures, mod.note(metrics))
        took = time.perf_counter() - start
        print(f"[{i}/{len(MODULES)}] {name}: {took:.1f} s -> " + ", ".join(str(p) for p in paths),
              flush=True)
        title = mod.note(metrics).splitlines()[0].lstrip("# ")
        pngs = ", ".join(f"[{p.name}]({p.name})" for p in paths if p.suffix == ".png")
        lines.append(f"- [{title}]({mod.STEM}.md); figure {pngs}")
    (out / "index.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out / 'index.md'}")


if __name__ == "__main__":
    main()
