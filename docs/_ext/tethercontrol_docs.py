"""Sphinx directives that render the documentation's tables from the package and its files.

Nothing in these tables is typed into the pages: the file-format tables come from the key tables
the readers check (:mod:`tethercontrol.problem.case_keys`, :mod:`tethercontrol.design.keys`),
the preset and design lists from the shipped files, and the performance figures from
``benchmarks/results.json``, which ``make bench`` writes.

Directives (each takes one argument):

``tc-keys TABLE``
    The keys of a file as a table: ``case.SECTION``, ``design``, ``actuator.KIND``,
    ``parameters.LAW``, ``estimator.SECTION`` (``estimator.top`` for the top level),
    ``ukf.gating``, ``sigma_points``, ``fading``.
``tc-shipped KIND``
    The shipped ``cases``, ``controllers`` or ``estimators`` with their descriptions.
``tc-margins``
    Loop-at-a-time stability margins of shipped designs on cases: the content lists
    ``DESIGN CASE`` pairs, one per line; each is computed at build time by
    :func:`tethercontrol.design_report`.
``tc-bench NAME``
    The figures of one benchmark of ``benchmarks/results.json``, with the command that made
    them and the machine.

The API reference (``api/index.rst``) is written at the start of every build from the package
itself: every name of ``tethercontrol.__all__``, and every module of every layer, in the layers'
order, so that no public module can be left out of it.

Role ``tc-bench-value``: ``{tc-bench-value}`bench_simulate/speedup``` renders one figure of
``results.json``, rounded for prose ("about 200").
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.errors import ExtensionError

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results.json"


def _keys(spec: str):
    from tethercontrol.design import keys as dk
    from tethercontrol.problem.case_keys import CASE_KEYS

    family, _, name = spec.partition(".")
    tables = {
        "case": CASE_KEYS,
        "actuator": dk.ACTUATOR_KEYS,
        "parameters": dk.LAW_KEYS,
        "estimator": {("top" if k == "" else k): v for k, v in dk.ESTIMATOR_KEYS.items()},
        "ukf": {"gating": dk.UKF_GATING_KEYS},
    }
    from tethercontrol.problem.faults import FAULT_KEYS, SENSOR_FAULT_KEYS

    single = {"design": dk.DESIGN_KEYS, "sigma_points": dk.SIGMA_POINT_KEYS,
              "fading": dk.FADING_KEYS, "fault": FAULT_KEYS, "sensor_fault": SENSOR_FAULT_KEYS,
              "isolation": dk.ISOLATION_KEYS}
    if family in single and not name:
        return single[family]
    try:
        return tables[family][name]
    except KeyError:
        raise ExtensionError(f"tc-keys: no key table {spec!r}") from None


def _cell(content) -> nodes.entry:
    entry = nodes.entry()
    para = nodes.paragraph()
    for part in content if isinstance(content, list) else [content]:
        para += part if isinstance(part, nodes.Node) else nodes.Text(str(part))
    entry += para
    return entry


def _table(header: list[str], rows: list[list], widths: list[int]) -> nodes.table:
    table = nodes.table(classes=["tc-generated"])
    group = nodes.tgroup(cols=len(header))
    table += group
    for w in widths:
        group += nodes.colspec(colwidth=w)
    head = nodes.thead()
    group += head
    row = nodes.row()
    for h in header:
        row += _cell(h)
    head += row
    body = nodes.tbody()
    group += body
    for r in rows:
        row = nodes.row()
        for c in r:
            row += _cell(c)
        body += row
    return table


class KeysDirective(Directive):
    """``tc-keys TABLE``: key, unit, default, allowed values, meaning."""

    required_arguments = 1

    def run(self):
        rows = [[nodes.literal(text=k.name), k.unit, k.default_text(), k.allowed(), k.text]
                for k in _keys(self.arguments[0])]
        return [_table(["key", "unit", "default", "allowed", "meaning"], rows, [18, 10, 10, 16, 46])]


class ShippedDirective(Directive):
    """``tc-shipped cases|controllers|estimators``: name and one-line description."""

    required_arguments = 1

    def run(self):
        import tethercontrol as tc

        kind = self.arguments[0]
        source = {"cases": tc.cases, "controllers": tc.designs,
                  "estimators": tc.estimator_designs}.get(kind)
        if source is None:
            raise ExtensionError(f"tc-shipped: unknown kind {kind!r}")
        rows = [[nodes.literal(text=name), desc] for name, desc in source().items()]
        return [_table(["name", "description"], rows, [25, 75])]


def _g(x) -> str:
    if x is None:
        return "-"
    return "inf" if x == math.inf else f"{x:.3g}"


class MarginsDirective(Directive):
    """``tc-margins``: a table of the margins of ``DESIGN CASE`` pairs (the content)."""

    has_content = True

    def run(self):
        import tethercontrol as tc

        rows = []
        for line in self.content:
            if not line.strip():
                continue
            design, case = line.split()
            report = tc.design_report(tc.load_design(design), tc.case(case))
            for m in report["margins"]:
                lo, hi = m["stable_gain_range"]
                pm = m["phase_margin_deg"]
                phase = ("|L| < 1 throughout" if pm is None else
                         f"{abs(pm):.3g} deg of {'lag' if pm >= 0 else 'lead'}")
                rows.append([nodes.literal(text=design), case, m["input"],
                             f"{_g(lo)} to {_g(hi)}", phase, _g(m["stability_margin"])])
        return [_table(["design", "case", "loop", "stable gains (times nominal)",
                        "phase margin (to reach -1)", "min |1 + L|"], rows,
                       [16, 18, 14, 18, 20, 12])]


def _results() -> dict:
    if not RESULTS.exists():
        raise ExtensionError(f"{RESULTS} is missing: run `make bench` to write it")
    return json.loads(RESULTS.read_text(encoding="utf-8"))


def _fmt(value, unit: str) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    if unit == "s" and abs(value) < 1:
        return f"{value * 1e3:.3g} ms"
    return f"{value:.3g} {unit}".strip()


class BenchDirective(Directive):
    """``tc-margins``
    Loop-at-a-time stability margins of shipped designs on cases: the content lists
    ``DESIGN CASE`` pairs, one per line; each is computed at build time by
    :func:`tethercontrol.design_report`.
``tc-bench NAME``: one benchmark's figures, the machine and the command."""

    required_arguments = 1

    def run(self):
        data = _results()
        name = self.arguments[0]
        if name not in data.get("benchmarks", {}):
            raise ExtensionError(f"tc-bench: {name!r} is not in {RESULTS.name}; run `make bench`")
        bench = data["benchmarks"][name]
        rows = [[f["label"], _fmt(f["value"], f.get("unit", "")), f.get("note", "")]
                for f in bench["figures"]]
        m = bench["machine"]
        caption = nodes.paragraph()
        caption += nodes.Text("Written by ")
        caption += nodes.literal(text=bench["command"])
        caption += nodes.Text(
            f" on {bench['date']}: {m['processor']}, {m['cores']} cores, load average "
            f"{m['load_average']:.2f} at the start; Python {m['python']}, numpy {m['numpy']}, "
            f"scipy {m['scipy']}, numba {m['numba']}.")
        return [_table(["run", "figure", "against"], rows, [45, 15, 40]), caption]


def _round(value: float) -> str:
    """A figure rounded for prose: two significant figures, or one above 100."""
    if value == 0 or not math.isfinite(value):
        return f"{value:g}"
    digits = 1 if abs(value) >= 100 else 2
    return f"{float(f'{value:.{digits}g}'):g}"


def bench_value_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    """``{tc-bench-value}`BENCH/FIGURE``` -> "about N unit"."""
    bench, _, key = text.partition("/")
    try:
        figures = {f["key"]: f for f in _results()["benchmarks"][bench]["figures"]}
        fig = figures[key]
    except KeyError:
        msg = inliner.reporter.error(f"tc-bench-value: no figure {text!r} in {RESULTS.name}",
                                     line=lineno)
        return [inliner.problematic(rawtext, rawtext, msg)], [msg]
    value, unit = fig["value"], fig.get("unit", "")
    if unit == "s" and value < 1:
        value, unit = value * 1e3, "ms"
    if unit == "x":  # a ratio: "about 200 times"
        unit = "times"
    return [nodes.Text(f"about {_round(value)} {unit}".rstrip())], []


def _layer_title(package) -> str:
    """The layer's name from its docstring: "The loop layer: ..." -> "the loop layer"."""
    doc = " ".join((package.__doc__ or "").split())
    return doc.split(":", 1)[0].lower() if ":" in doc else package.__name__


def write_api_index(app, config=None) -> None:
    """Write ``api/index.rst``: the top-level names, then each layer's modules (at
    ``config-inited``, before Sphinx looks for its source files)."""
    import importlib
    import pkgutil

    import tethercontrol as tc

    lines = ["API reference", "=============", "",
             "What a user calls is a name of the top level, ``tethercontrol`` (``tc``). Below it",
             "are the package's layers, lowest first, each importing only the ones before it; of",
             "their modules a user meets the controller interface",
             "(:class:`tethercontrol.loop.controller.Controller`, for a controller of one's own),",
             "the tables of the files' keys (:mod:`tethercontrol.problem.case_keys`,",
             ":mod:`tethercontrol.design.keys`) and the nondimensional scaling",
             "(:mod:`tethercontrol.problem.scaling`).", "",
             "The top level", "-------------", "", ".. currentmodule:: tethercontrol", "",
             ".. autosummary::", "   :toctree: generated", ""]
    lines += [f"   {name}" for name in sorted(tc.__all__, key=str.lower)]
    root = [m.name for m in pkgutil.iter_modules(tc.__path__) if not m.ispkg]
    groups = [("Base modules", [f"tethercontrol.{m}" for m in sorted(root)])]
    for layer in tc._LAYERS:
        package = importlib.import_module(f"tethercontrol.{layer}")
        modules = [f"tethercontrol.{layer}.{m}" for m in package.__all__]
        groups.append((f"``{layer}``: {_layer_title(package)}", modules))
    for title, modules in groups:
        lines += ["", title, "-" * len(title), "", ".. autosummary::", "   :toctree: generated",
                  ""]
        lines += [f"   {m.removeprefix('tethercontrol.')}" for m in modules]
    out = Path(app.srcdir) / "api" / "index.rst"
    out.parent.mkdir(exist_ok=True)
    text = "\n".join(lines) + "\n"
    if not out.exists() or out.read_text(encoding="utf-8") != text:
        out.write_text(text, encoding="utf-8")


def setup(app):
    app.connect("config-inited", write_api_index)
    app.add_directive("tc-keys", KeysDirective)
    app.add_directive("tc-shipped", ShippedDirective)
    app.add_directive("tc-margins", MarginsDirective)
    app.add_directive("tc-bench", BenchDirective)
    app.add_role("tc-bench-value", bench_value_role)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
