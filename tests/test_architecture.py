"""The package's layers (DESIGN.md): one folder per layer, imports pointing down only.

Every import in every file at every depth, at module level or inside a function, relative of
any level or absolute, must go to a module of a lower layer or of its own folder; within a
folder the imports must not form a cycle. The root modules (``errors``, ``interrupts``,
``compiled``) are the base beneath every folder. Together these show that the import graph has
no cycle, so every module imports on its own.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import tethercontrol as tc

PACKAGE = Path(tc.__file__).parent

#: the layers, lowest first (DESIGN.md); "" is the package root, the base beneath them all
LAYERS = ["", *tc._LAYERS]
RANK = {name: k for k, name in enumerate(LAYERS)}
#: the root modules, in the order in which they may import each other
ROOT_ORDER = ["numba_cache", "compiled", "errors", "interrupts"]
#: data packages (TOML files), not code
DATA = {"tethercontrol.controllers", "tethercontrol.problem.presets"}


def _files():
    return sorted(p for p in PACKAGE.rglob("*.py") if "presets" not in p.parts)


def _name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_name(p): p for p in _files()}


def _target(name: str) -> str | None:
    """The package module that an imported dotted name lands in (None outside the package)."""
    if not name.startswith("tethercontrol") or name in DATA:
        return None
    while name not in MODULES:
        name = name.rsplit(".", 1)[0]
    return name


def _imports(module: str) -> set[str]:
    """Package modules imported by ``module``, anywhere in it."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            bases = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            bases = [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        out.update(t for t in map(_target, bases) if t is not None)
    return out - {module}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and parts[1] in RANK) else ""


def test_every_file_is_in_a_layer():
    for module in MODULES:
        assert _layer(module) in RANK, f"{module} is in no layer of {LAYERS}"
        if _layer(module) == "" and module != "tethercontrol":
            assert module.split(".")[1] in ROOT_ORDER, f"{module}: a root module not in the base"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down(module):
    if module == "tethercontrol":
        return  # the lazy front door (import_module by name): checked below
    mine = RANK[_layer(module)]
    for dep in _imports(module):
        theirs = RANK[_layer(dep)]
        assert theirs <= mine, (f"{module} ({_layer(module) or 'base'}) imports {dep} "
                                f"({_layer(dep) or 'base'}): imports must point down the layers")
        if mine == 0 and theirs == 0:
            a, b = module.split(".")[1], dep.split(".")[1]
            assert ROOT_ORDER.index(b) < ROOT_ORDER.index(a), f"{module} imports {dep}"


def test_no_cycle_within_a_folder():
    graph = {m: {d for d in _imports(m) if _layer(d) == _layer(m)} for m in MODULES
             if m != "tethercontrol"}
    done, stack = set(), []

    def visit(m):
        if m in stack:
            raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(m):] + [m]))
        if m in done:
            return
        stack.append(m)
        for d in graph.get(m, ()):
            visit(d)
        stack.pop()
        done.add(m)

    for m in graph:
        visit(m)


@pytest.mark.parametrize("folder", LAYERS[1:])
def test_each_layer_lists_its_modules(folder):
    pkg = importlib.import_module(f"tethercontrol.{folder}")
    mods = sorted(p.stem for p in (PACKAGE / folder).glob("*.py") if p.stem != "__init__")
    assert sorted(pkg.__all__) == mods


def test_every_folder_is_packaged():
    import tomllib

    listed = set(tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())["tool"]
                 ["setuptools"]["packages"])
    folders = {_name(p.parent) for p in PACKAGE.rglob("__init__.py")}
    assert folders - {"tethercontrol.controllers"} <= listed


def test_no_exported_name_hides_a_submodule():
    for name in dir(tc):
        value = getattr(tc, name)
        if (PACKAGE / f"{name}.py").exists() or (PACKAGE / name / "__init__.py").exists():
            assert type(value).__name__ == "module", f"tethercontrol.{name} hides the submodule"


def test_lazy_names_are_listed_and_load():
    for name, where in tc._LAZY.items():
        assert name in dir(tc) and name in tc.__all__
        assert getattr(tc, name) is getattr(importlib.import_module(f"tethercontrol.{where}"), name)



def test_every_module_defines_all():
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = [t.id for node in tree.body if isinstance(node, ast.Assign)
                 for t in node.targets if isinstance(t, ast.Name)]
        names += [node.target.id for node in tree.body
                  if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)]
        assert "__all__" in names, f"{module} has no __all__"


def test_every_function_and_module_can_be_read_at_once():
    # a function of more than 100 lines (its docstring included), or a module of more than 600,
    # is a sign to split
    too_long = []
    for module, path in MODULES.items():
        src = path.read_text(encoding="utf-8")
        if len(src.splitlines()) > 600:
            too_long.append(f"{module}: {len(src.splitlines())} lines")
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > 100:
                    too_long.append(f"{module}.{node.name}: {n} lines")
    assert not too_long


def _is_kernel(node) -> bool:
    return any("kernel" in ast.unparse(d) for d in node.decorator_list)


def test_compiled_functions_take_records_not_dozens_of_arguments():
    # a new model parameter goes into a record (model.records, loop.records, estimation.core),
    # not into every compiled signature on the way down
    wide, kernels = [], 0
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef) and _is_kernel(node):
                kernels += 1
                a = node.args
                n = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
                if n > 15:
                    wide.append(f"{module}.{node.name}: {n} arguments")
    assert kernels > 50  # the check sees the compiled functions
    assert not wide
