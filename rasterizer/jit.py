"""The project's one jit decorator, and its way back to plain Python.

Every Numba kernel goes through `jit` so the policy lives in one place:
`cache=True` (compile once per machine, not per process), `nogil`, NumPy's
error model (a float division by zero gives inf/NaN that the guards in the
leaf math handle, instead of raising inside a kernel) and `fastmath` off
unless a caller opts in for shading arithmetic only (DESIGN section 7).
Under NUMBA_DISABLE_JIT=1 the functions run as plain Python.

`share_compiles(lock_dir)` makes processes that fill one Numba cache at once
(the test session's workers) compile each function and signature once
between them: the first to need it compiles it under a lock file, the
others wait and load it from the cache.

`python_function` gives the NumPy path the same leaf math as plain Python
working on arrays: the function's body, with every jitted function it calls
(directly or through a project module) swapped for its Python body too, so
the NumPy path never triggers a Numba compile.
"""

from __future__ import annotations

import contextlib
import hashlib
import types
from pathlib import Path


def jit(fn=None, *, parallel: bool = False, fastmath: bool = False):
    import numba

    options = dict(cache=True, nogil=True, parallel=parallel, fastmath=fastmath, error_model="numpy")

    def decorate(body):
        return project_dispatcher(numba.njit(**options)(body))

    if fn is None:
        return decorate
    return decorate(fn)


def project_dispatcher(dispatcher):
    """A Numba dispatcher with the project's compile policy: nested calls
    typed without literals, compiles shared between processes (`share_compiles`)."""
    return _compiled_once_between_processes(_typed_without_literals(dispatcher))


#: The folder of the lock files `share_compiles` turned on, or None.
_compile_lock_dir: list = [None]


def share_compiles(lock_dir: Path | None) -> Path | None:
    """From now on (until called with None), compile every project kernel
    under a lock file in `lock_dir`, one per function and signature.

    Processes filling one Numba cache at once (the test session's xdist
    workers; `rasterizer warmup` and the background compiler take turns
    under one lock per cache instead, `background_compile`) then compile
    each function once between them. Each process runs its own steps (`warmup.warm_all` splits
    them), but the steps share kernels and callees (the lighting's
    `light_points` is in every shading kernel): without the locks, a process
    that needs a function another one is compiling compiled it again from
    the start (two `warm_all`s on one empty cache compiled 45 s of their
    211 s twice). With them it waits for the rest of the other's compile and
    loads the result from the cache. The call graph has no cycles, and a
    process holds only the locks of the compiles on its own stack, so no two
    wait for each other. Returns the folder it was using before, if any."""
    before = _compile_lock_dir[0]
    if lock_dir is not None:
        with contextlib.suppress(OSError):  # a folder that cannot be made: compiles go unlocked (below)
            Path(lock_dir).mkdir(parents=True, exist_ok=True)
    _compile_lock_dir[0] = None if lock_dir is None else Path(lock_dir)
    return before


def _compiled_once_between_processes(dispatcher):
    """`dispatcher.compile` (every compile goes through it: calls from Python
    and from other kernels' typing) taking the function's lock file first,
    while `share_compiles` is on and the signature is not loaded yet.

    Numba looks in its on-disk cache inside `compile`, before compiling, so
    a process that waited finds there what the other one compiled."""
    original = getattr(dispatcher, "compile", None)
    if original is None:  # NUMBA_DISABLE_JIT: the plain function
        return dispatcher
    from numba.core import sigutils
    from numba.core.compiler_lock import global_compiler_lock

    from rasterizer.file_locks import exclusive

    def compile(sig):
        lock_dir = _compile_lock_dir[0]
        if lock_dir is None:
            return original(sig)
        args, _ = sigutils.normalize_signature(sig)
        if tuple(args) in dispatcher.overloads:
            return original(sig)
        fn = dispatcher.py_func
        key = f"{fn.__module__}.{fn.__qualname__}{tuple(args)}".encode()
        # Numba's own (in-process, re-entrant) compiler lock first: a thread never
        # holds a lock file while it waits for another thread's compile, which
        # may need that same file.
        with global_compiler_lock:
            held = None
            # A lock that cannot be taken (an unwritable folder): compile anyway, unshared.
            with contextlib.suppress(OSError):
                held = exclusive(lock_dir / f"rasterizer-compile-{hashlib.sha1(key).hexdigest()[:20]}.lock", wait=True)
            try:
                return original(sig)
            finally:
                if held is not None:
                    held.close()

    dispatcher.compile = compile
    return dispatcher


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
