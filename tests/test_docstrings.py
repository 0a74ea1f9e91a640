"""Every public function and class has a complete numpydoc docstring that matches its signature.

After python-control's ``control/tests/docstrings_test.py``: each name of ``tethercontrol.__all__``
is parsed with numpydoc (its warnings turned into errors) and checked against
:func:`inspect.signature`:

- functions and public methods: the "Parameters" (with "Other Parameters") section names exactly
  the signature's parameters, each with a type and a description; "Returns" (or "Yields") is
  there unless the return annotation says None; "Raises" is there when the source raises a
  :class:`~tethercontrol.errors.ConfigurationError` or
  :class:`~tethercontrol.errors.SimulationError` itself; the summary is not empty;
- classes: every constructor parameter (a dataclass's fields) is documented under "Parameters"
  or "Attributes", and nothing is documented there that is neither a constructor parameter nor
  an attribute of the class; a constructor that raises one of the package's errors itself has a
  "Raises" section; every public method and property defined in the package has a docstring;
- exceptions: a summary, and their constructor parameters documented where there are any
  beyond the message.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
import textwrap
import warnings

import numpydoc.docscrape as npd
import pytest

import tethercontrol as tc

PUBLIC = {name: getattr(tc, name) for name in tc.__all__}
FUNCTIONS = sorted(n for n, obj in PUBLIC.items() if inspect.isfunction(obj))
EXCEPTIONS = sorted(n for n, obj in PUBLIC.items()
                    if inspect.isclass(obj) and issubclass(obj, BaseException))
CLASSES = sorted(n for n, obj in PUBLIC.items()
                 if inspect.isclass(obj) and not issubclass(obj, BaseException))

#: errors whose direct ``raise`` in a function's source calls for a "Raises" section
RAISED = re.compile(r"\braise\s+(ConfigurationError|SimulationError)\b")
PARAMETER_SECTIONS = ("Parameters", "Other Parameters")


def _function_doc(obj) -> npd.FunctionDoc:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpydoc's format warnings are failures here
        return npd.FunctionDoc(obj)


def _class_doc(cls) -> npd.ClassDoc:
    # show_class_members=False: only the sections written in the docstring, not numpydoc's
    # automatic lists of methods and properties
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return npd.ClassDoc(cls, config={"show_class_members": False})


def _names(entries) -> list[str]:
    """The names an entry list documents: ``"a, b : float"`` documents ``a`` and ``b``."""
    out = []
    for entry in entries:
        out += [part.strip().replace("\\", "") for part in entry.name.split(",") if part.strip()]
    return out


def _expected(sig: inspect.Signature) -> list[str]:
    """A signature's parameters as a docstring names them (``*args``, ``**kwargs``)."""
    stars = {inspect.Parameter.VAR_POSITIONAL: "*", inspect.Parameter.VAR_KEYWORD: "**"}
    return [stars.get(p.kind, "") + p.name for p in sig.parameters.values()]


def _source(obj) -> str:
    return textwrap.dedent(inspect.getsource(obj))


def _check_entries(where: str, section: str, entries, problems: list) -> None:
    for entry in entries:
        if not entry.type.strip() and not entry.name.lstrip("\\").startswith("*"):
            # (numpydoc writes ``*args`` and ``**kwargs`` without a type)
            problems.append(f"{where}: {section} entry {entry.name!r} has no type")
        if not "".join(entry.desc).strip():
            problems.append(f"{where}: {section} entry {entry.name!r} has no description")


def _check_summary(where: str, doc, problems: list) -> None:
    if not " ".join(doc["Summary"]).strip():
        problems.append(f"{where}: the summary line is empty")


def _returns_none(sig: inspect.Signature) -> bool:
    return sig.return_annotation in (None, "None")


def _check_callable(where: str, func, sig: inspect.Signature, problems: list) -> None:
    """A function's or method's docstring against its signature ``sig`` (``self`` removed)."""
    if not (func.__doc__ or "").strip():
        problems.append(f"{where}: no docstring")
        return
    doc = _function_doc(func)
    _check_summary(where, doc, problems)
    entries = [e for s in PARAMETER_SECTIONS for e in doc[s]]
    documented = _names(entries)
    expected = _expected(sig)
    for name in sorted({n for n in documented if documented.count(n) > 1}):
        problems.append(f"{where}: parameter {name!r} is documented twice")
    missing = [n for n in expected if n not in documented]
    extra = [n for n in documented if n not in expected]
    if missing:
        problems.append(f"{where}: undocumented parameters {missing}")
    if extra:
        problems.append(f"{where}: documented parameters not in the signature {extra}")
    for s in PARAMETER_SECTIONS:
        _check_entries(where, s, doc[s], problems)
    if not _returns_none(sig):
        if not (doc["Returns"] or doc["Yields"]):
            problems.append(f"{where}: no Returns section (and no '-> None' annotation)")
        _check_entries(where, "Returns", doc["Returns"] + doc["Yields"], problems)
    raised = sorted(set(RAISED.findall(_source(func))))
    if raised and not doc["Raises"]:
        problems.append(f"{where}: raises {', '.join(raised)} but has no Raises section")


def _fail_on(problems: list) -> None:
    if problems:
        pytest.fail("\n".join(problems), pytrace=False)


def _own_members(cls) -> dict:
    """Public members defined in the package's classes of ``cls``'s MRO (not in builtins,
    ``Exception`` or what ``dataclass`` generates), nearest class first; dataclass fields
    excluded."""
    fields = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    members = {}
    for klass in cls.__mro__:
        if not klass.__module__.startswith("tethercontrol"):
            continue
        for name, value in vars(klass).items():
            if name.startswith("_") or name in fields or name in members:
                continue
            members[name] = value
    return members


def _assigned_attributes(cls) -> set[str]:
    """Instance attributes that the class's own methods assign: ``self.x = ...`` (also in a
    tuple target) and ``object.__setattr__(self, "x", ...)``."""
    names = set()
    for klass in cls.__mro__:
        if not klass.__module__.startswith("tethercontrol"):
            continue
        for node in ast.walk(ast.parse(_source(klass))):
            targets = []
            if isinstance(node, ast.Assign):
                targets = node.targets
            elif isinstance(node, ast.AnnAssign | ast.AugAssign):
                targets = [node.target]
            elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                  and node.func.attr == "__setattr__" and len(node.args) >= 2
                  and isinstance(node.args[1], ast.Constant)):
                names.add(node.args[1].value)
            for target in targets:
                for t in target.elts if isinstance(target, ast.Tuple) else [target]:
                    if (isinstance(t, ast.Attribute) and isinstance(t.value, ast.Name)
                            and t.value.id == "self"):
                        names.add(t.attr)
    return names


def _constructor_signature(cls) -> inspect.Signature | None:
    """The constructor's signature, or None for a built-in one (an exception's message)."""
    try:
        return inspect.signature(cls)
    except ValueError:
        return None


def _constructor_raises(cls) -> list[str]:
    """The package errors that ``__init__`` or ``__post_init__`` of ``cls`` raise directly."""
    found = set()
    for name in ("__init__", "__post_init__"):
        for klass in cls.__mro__:
            if name in vars(klass) and klass.__module__.startswith("tethercontrol"):
                try:
                    found |= set(RAISED.findall(_source(vars(klass)[name])))
                except OSError:  # dataclass's generated __init__: no source, raises nothing
                    pass
                break
    return sorted(found)


def _check_class_sections(where: str, cls, doc, problems: list) -> None:
    """Constructor parameters against the Parameters and Attributes sections."""
    sig = _constructor_signature(cls)
    expected = [] if sig is None else _expected(sig)
    entries = [e for s in (*PARAMETER_SECTIONS, "Attributes") for e in doc[s]]
    documented = _names(entries)
    for name in sorted({n for n in documented if documented.count(n) > 1}):
        problems.append(f"{where}: {name!r} is documented twice")
    missing = [n for n in expected if n not in documented]
    if missing:
        problems.append(f"{where}: undocumented constructor parameters {missing}")
    known = set(expected) | set(_own_members(cls)) | _assigned_attributes(cls)
    unknown = [n for n in documented if n not in known]
    if unknown:
        problems.append(f"{where}: documents {unknown}, which are neither constructor "
                        "parameters nor attributes")
    for s in (*PARAMETER_SECTIONS, "Attributes"):
        _check_entries(where, s, doc[s], problems)
    raised = _constructor_raises(cls)
    if raised and not doc["Raises"]:
        problems.append(f"{where}: the constructor raises {', '.join(raised)} but the class "
                        "docstring has no Raises section")


def _check_members(where: str, cls, problems: list) -> None:
    """Every public method and property of the package's classes of ``cls``."""
    for name, value in _own_members(cls).items():
        here = f"{where}.{name}"
        if isinstance(value, property):
            if not (value.fget.__doc__ or "").strip():
                problems.append(f"{here}: property without a docstring")
            else:
                _check_summary(here, _function_doc(value.fget), problems)
        elif isinstance(value, classmethod | staticmethod):
            func = getattr(cls, name)  # bound: the signature without cls
            _check_callable(here, value.__func__, inspect.signature(func), problems)
        elif inspect.isfunction(value):
            sig = inspect.signature(value)
            params = list(sig.parameters.values())[1:]  # without self
            _check_callable(here, value, sig.replace(parameters=params), problems)


def test_every_public_name_is_covered():
    """Every name of ``__all__`` is a function or a class, so every one is checked below."""
    assert set(FUNCTIONS) | set(CLASSES) | set(EXCEPTIONS) == set(tc.__all__)
    errors = {"ConfigurationError", "SimulationError", "Interrupted", "TetherBroke"}
    assert errors <= set(EXCEPTIONS)


def _badly_documented(length_m, *args, tension_n=1.0, **kwargs):
    """Summary.

    Parameters
    ----------
    length_m : float
        Length [m].
    width_m : float
        Not a parameter.
    *args
        Anything.
    """
    from tethercontrol.errors import ConfigurationError

    raise ConfigurationError("always")


def test_the_checks_catch_a_bad_docstring():
    """The checker itself: a missing and an extra parameter, no Returns, no Raises."""
    problems = []
    _check_callable("bad", _badly_documented, inspect.signature(_badly_documented), problems)
    text = "\n".join(problems)
    assert "undocumented parameters ['tension_n', '**kwargs']" in text
    assert "not in the signature ['width_m']" in text
    assert "no Returns section" in text
    assert "no Raises section" in text
    assert len(problems) == 4


@pytest.mark.parametrize("name", FUNCTIONS)
def test_function_docstring(name):
    func = PUBLIC[name]
    problems = []
    _check_callable(name, func, inspect.signature(func), problems)
    _fail_on(problems)


@pytest.mark.parametrize("name", CLASSES)
def test_class_docstring(name):
    cls = PUBLIC[name]
    problems = []
    if not (cls.__doc__ or "").strip() or cls.__doc__.startswith(f"{cls.__name__}("):
        _fail_on([f"{name}: no class docstring"])  # (dataclass writes the signature there)
    doc = _class_doc(cls)
    _check_summary(name, doc, problems)
    _check_class_sections(name, cls, doc, problems)
    _check_members(name, cls, problems)
    _fail_on(problems)


@pytest.mark.parametrize("name", EXCEPTIONS)
def test_exception_docstring(name):
    cls = PUBLIC[name]
    if "__doc__" not in vars(cls) or not (cls.__doc__ or "").strip():
        _fail_on([f"{name}: no docstring of its own"])
    problems = []
    doc = _class_doc(cls)
    _check_summary(name, doc, problems)
    _check_class_sections(name, cls, doc, problems)
    _check_members(name, cls, problems)
    _fail_on(problems)
