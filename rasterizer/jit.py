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

    options = dict(cache=True, nogil=True, parallel=parallel, fastmath=fastmath, error_model="numpy")

    def decorate(body):
        return _typed_without_literals(numba.njit(**options)(body))

    if fn is None:
        return decorate
    return decorate(fn)


def _typed_without_literals(dispatcher):
    """Compile calls from other kernels for plain types, never literal ones.

    Numba types a constant argument (`f(0, ...)`, or a counter that starts
    at 0 before the loop's type unification widens it to int64) as a
    Literal, and compiles the callee, with everything it calls, once for
    the literal and again for int64. No kernel here specializes on a
    literal value, so each such compile was waste: on scenes/teapot.toml a
    third of the cold compile (the lighting kernels were compiled three
    times, docs/performance.md "First run"). The same goes for a `prange`
    index, which Numba's parallel loops type as uint64: passed on, it made
    a uint64 copy of the callee. Every scalar integer a kernel passes to
    another is an index or a count and fits int64 (none is a bit mask: the
    A-buffer's masks travel in arrays), so uint64 scalars are typed int64.
    Calls from Python are typed from values (never literal), so only nested
    calls change.
    """
    template = getattr(dispatcher, "get_call_template", None)
    if template is None:  # NUMBA_DISABLE_JIT: the plain function
        return dispatcher
    from numba.core import types

    def plain(t):
        t = types.unliteral(t)
        return types.int64 if t == types.uint64 else t

    def get_call_template(args, kws):
        return template(tuple(plain(a) for a in args), {k: plain(v) for k, v in kws.items()})

    dispatcher.get_call_template = get_call_template
    return dispatcher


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
