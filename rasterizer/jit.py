"""The project's one jit decorator, and its way back to plain Python.

Every Numba kernel goes through `jit` so the policy lives in one place:
`cache=True` (compile once per machine, not per process), `nogil`, NumPy's
error model (a float division by zero gives inf/NaN that the guards in the
leaf math handle, instead of raising inside a kernel) and `fastmath` off
unless a caller opts in for shading arithmetic only (DESIGN section 7).
Under NUMBA_DISABLE_JIT=1 the functions run as plain Python.

`python_function` gives the NumPy path the same leaf math as plain Python
working on arrays: the function's body, with every jitted function it calls
(directly or through a project module) swapped for its Python body too, so
the NumPy path never triggers a Numba compile.
"""

from __future__ import annotations

import types


def jit(fn=None, *, parallel: bool = False, fastmath: bool = False):
    import numba

    decorate = numba.njit(cache=True, nogil=True, parallel=parallel, fastmath=fastmath, error_model="numpy")
    if fn is None:
        return decorate
    return decorate(fn)


def _is_dispatcher(obj) -> bool:
    return hasattr(obj, "py_func") and callable(obj)


class _PythonModule:
    """A project module seen through `python_function`."""

    def __init__(self, module: types.ModuleType):
        self._module = module

    def __getattr__(self, name):
        value = getattr(self._module, name)
        return python_function(value) if _is_dispatcher(value) else value


_python_bodies: dict = {}


def python_function(fn):
    """The plain Python body of a jitted function, calling plain Python leaves."""
    body = getattr(fn, "py_func", fn)
    if not isinstance(body, types.FunctionType):
        return body
    if body in _python_bodies:
        return _python_bodies[body]
    env = dict(body.__globals__)
    plain = types.FunctionType(body.__code__, env, body.__name__, body.__defaults__, body.__closure__)
    # Registered before its globals are rewritten: recursion and functions
    # that name themselves resolve to this same object.
    _python_bodies[body] = plain
    for name, value in body.__globals__.items():
        if _is_dispatcher(value):
            env[name] = python_function(value)
        elif isinstance(value, types.ModuleType) and value.__name__.startswith("rasterizer."):
            env[name] = _PythonModule(value)
    return plain
