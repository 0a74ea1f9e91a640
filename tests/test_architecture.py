"""The package's layers (DESIGN.md): imports point down only, lazy ones included.

Every import, at module level or inside a function, must go to a module earlier in one total
order (``LAYERS`` read top to bottom): an import graph that respects a total order has no cycle,
so this also shows that every module imports on its own.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import tethercontrol as tc

PACKAGE = Path(tc.__file__).parent

#: DESIGN.md's layers, lowest first, with the modules in each. A module may import from its own
#: layer and the ones below it (within a layer, the order of this list: earlier modules do not
#: import later ones). ``simulation`` is the entry point on top of the runs: it resolves what a
#: user passes (design names, python-control systems) into loop parts, so it sits above them.
#: ``plotting`` draws a result and imports nothing above it, so that ``SimulationResult.plot()``
#: (the shape of python-control's ``TimeResponseData.plot``) needs no upward import.
LAYERS = [
    ("core", ["errors", "interrupts", "dop853", "smallmat", "matexp", "kinematics", "dynamics",
              "beads", "variational", "integrator", "sampleflow", "jacobians", "coordinates", "ekfcore",
              "loopcore", "ekfloop", "spherical"]),
    ("problem", ["scaling", "parameters", "casefile", "problem", "signals"]),
    ("runs", ["outputs", "plotting", "results", "runner"]),
    ("loop parts", ["feedback", "actuators", "sensors", "estimators", "unscented", "sampledloop",
                    "estimatorloop"]),
    ("design", ["statics", "linearization", "controllability", "beadmodes", "modal", "designfiles",
                "lqr", "laws", "loopanalysis", "loopassembly"]),
    ("front", ["simulation", "reports", "montecarlo", "cli"]),
]
ORDER = {m: i for i, m in enumerate(m for _, mods in LAYERS for m in mods)}
LAYER = {m: k for k, (_, mods) in enumerate(LAYERS) for m in mods}


def _modules():
    return sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__")


def _imports(module):
    """Package modules imported by ``module``, anywhere in it (function-level imports count)."""
    tree = ast.parse((PACKAGE / f"{module}.py").read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                out.add(node.module.split(".")[0])
            else:
                out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("tethercontrol."):
            out.add(node.module.split(".")[1])
    return out - {"controllers", "presets"}  # the design and preset data packages


def test_every_module_has_a_layer():
    assert sorted(ORDER) == _modules()


@pytest.mark.parametrize("module", _modules())
def test_imports_point_down(module):
    for dep in _imports(module):
        assert dep in ORDER, f"{module} imports unknown module {dep}"
        assert ORDER[dep] < ORDER[module], (
            f"{module} ({LAYERS[LAYER[module]][0]}) imports {dep} ({LAYERS[LAYER[dep]][0]}): "
            "imports must point down the layers")


def test_no_exported_name_hides_a_submodule():
    for name in dir(tc):
        value = getattr(tc, name)
        if (PACKAGE / f"{name}.py").exists():
            assert type(value).__name__ == "module", f"tethercontrol.{name} hides the submodule"


def test_lazy_names_are_listed_and_load():
    for name in tc._LAZY:
        assert name in dir(tc) and name in tc.__all__
        assert getattr(tc, name) is getattr(importlib.import_module(f"tethercontrol.{tc._LAZY[name]}"), name)
