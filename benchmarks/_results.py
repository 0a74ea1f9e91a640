"""The figures a benchmark measures, written to ``benchmarks/results.json``.

``make bench`` runs every benchmark; each one records its figures here as it prints them, and
writes them (with the machine, its load at the start and the command) at its end, replacing its
own entry and keeping the others'. The documentation's Performance page is rendered from this
file, so no time is ever typed into the docs. A benchmark stopped early writes nothing.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results.json"


def cpu_model() -> str:
    """The processor's model name (Linux), or what :mod:`platform` says."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    """The machine and the versions a figure was measured with, and the load right now."""
    import numba
    import numpy
    import scipy

    return {"processor": cpu_model(), "architecture": platform.machine(),
            "cores": os.cpu_count(), "load_average": os.getloadavg()[0],
            "python": platform.python_version(), "numpy": numpy.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__}


class Results:
    """The figures of one benchmark (``name``: its script's stem)."""

    def __init__(self, name: str, argv=None):
        args = sys.argv[1:] if argv is None else list(argv)
        self.name = name
        self.command = " ".join([f"python benchmarks/{name}.py", *args])
        self.machine = machine()
        self.figures: list[dict] = []

    def figure(self, key: str, label: str, value: float, unit: str = "", note: str = ""):
        """Record one figure: ``key`` for the docs' roles, ``label`` for the table, ``value`` in
        ``unit`` (``"s"``, ``"x"`` for a ratio, ...), ``note`` what it is measured against."""
        self.figures.append({"key": key, "label": label, "value": float(value), "unit": unit,
                             "note": note})
        return value

    def save(self) -> None:
        """Write this benchmark's entry into ``results.json`` (whole, or not at all)."""
        try:
            data = json.loads(RESULTS.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            data = {}
        data.setdefault("benchmarks", {})[self.name] = {
            "command": self.command,
            "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
            "machine": self.machine,
            "figures": self.figures,
        }
        data["benchmarks"] = dict(sorted(data["benchmarks"].items()))
        tmp = RESULTS.with_name(RESULTS.name + ".tmp")
        tmp.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
        os.replace(tmp, RESULTS)
        print(f"  wrote {RESULTS.relative_to(Path.cwd()) if RESULTS.is_relative_to(Path.cwd()) else RESULTS}")
