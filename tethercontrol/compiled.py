"""How the package compiles its per-step code, and the way back to plain Python.

Every function that runs once per integration step or per filter sample is compiled with
numba through :data:`kernel`: cached on disk beside its source (``cache=True``), and with
numpy's error model, so that a division by zero gives ``inf`` or ``nan`` (which the
integrator checks for) instead of raising inside compiled code.

The first run after an install or an update compiles (minutes for every path, once), and
says so (:mod:`tethercontrol.numba_cache`); ``tethercontrol compile``
(:mod:`tethercontrol.runs.ahead`) does it ahead.
"""

from __future__ import annotations

import types

from numba import njit
from numba.core.registry import CPUDispatcher

from .numba_cache import install_lock

__all__ = ["kernel", "pure_python"]

#: the decorator of every compiled function of the package
kernel = njit(cache=True, error_model="numpy")
install_lock()  # before any of them compiles: parallel processes may fill the cache

_PURE: dict = {}

def pure_python(func):
    """The plain-Python version of a compiled function, all the way down.

    ``func.py_func`` alone would still call the compiled helpers it references; this rebinds
    every compiled function it reaches (through its globals, or an imported module's
    attributes) to its plain-Python version, so that no compiled code runs at any depth. Used
    for the benchmark baseline and to test the compiled core against its own source.
    """
    if func in _PURE:
        return _PURE[func]
    code = func.py_func
    env = dict(code.__globals__)
    out = types.FunctionType(code.__code__, env, code.__name__, code.__defaults__,
                             code.__closure__)
    _PURE[func] = out
    for name, value in list(env.items()):
        if isinstance(value, CPUDispatcher):
            env[name] = pure_python(value)
        elif isinstance(value, types.ModuleType) and value.__name__.startswith("tethercontrol."):
            env[name] = _PureModule(value)
    return out


class _PureModule:
    """A module of the package seen through :func:`pure_python`: its compiled functions as plain
    Python, everything else as it is."""

    def __init__(self, module):
        self._module = module

    def __getattr__(self, name):
        value = getattr(self._module, name)
        if isinstance(value, CPUDispatcher):
            value = pure_python(value)
        setattr(self, name, value)
        return value
