"""Float32 shading: twins of the lighting code that compute in float32.

`[render] shading_precision = "float32"` lights in float32 (DESIGN section
3: geometry, coverage and depth stay int64 / float64; only the lighting
arithmetic changes). Feeding float32 arrays to the float64 kernels would not
do it: Numba types every float literal as float64, so `0.5 * x` with x
float32 is float64 and the whole lighting equation would promote back at
its first constant (checked: float32 times 0.5 is float64 in Numba).

So the lighting code is written once and compiled twice. `float32_twin(fn)`
is a copy of the jitted function `fn` with

  - every float literal of its code turned into an np.float32 constant;
  - every float global of its module turned into np.float32, or replaced by
    the module's own float32 value where float64's does not carry over
    (`FLOAT32_VALUES` in that module: e.g. `shading.models`'s range where
    `unit` may square directly, the smallest subnormal, the division floor);
  - every call to a lighting function, or to a lighting module's attribute,
    sent to that function's twin.

A float constant that float32 cannot hold (one that becomes 0 or inf) is an
error when the twin is built, never a silent change of a guard: 1e-300 as a
floor against 0 / 0 would be 0 in float32 and give NaN, so the modules name
such constants and give their float32 value.

Which code is twinned: the lighting leaves (`LIGHTING_MODULES`) and the
shading drivers of `shading.shade_kernels` that reach them (`DRIVER_MODULES`); the
drivers' resolve (coverage, depth, barycentrics) is called unchanged, in
float64 and int64, and the barycentric weights enter float32 where the
lighting starts (`shading.shade_kernels.surface_point`'s `SHADING_FLOAT`). Each twin is
a separate Numba function (`<name>_float32`), cached on disk like every
kernel. On the NumPy path `python_function(float32_twin(fn))` is the same
body as plain Python on float32 arrays.

`tests/test_float32_shading.py` checks that no value in the twins is typed
float64, so a new literal or an integer mixed into float arithmetic
(int64 times float32 is float64) cannot slip back into float64 unseen.
"""

from __future__ import annotations

import types

import numpy as np

LIGHTING_MODULES = ("rasterizer.shading.illumination", "rasterizer.shading.models", "rasterizer.shading.fog",
                    "rasterizer.shading.lighting_kernels", "rasterizer.shading.shadow_lookup")
DRIVER_MODULES = ("rasterizer.shading.shade_kernels",)
PRECISIONS = ("float64", "float32")
SUFFIX = "_float32"


def shading_dtype(precision: str):
    """The NumPy dtype lighting runs in for a `shading_precision`."""
    if precision not in PRECISIONS:
        raise ValueError(f"unknown shading precision {precision!r}; expected one of {PRECISIONS}")
    return np.float32 if precision == "float32" else np.float64


def for_precision(fn, precision: str):
    """`fn` itself for float64 shading, its float32 twin for float32."""
    shading_dtype(precision)
    return fn if precision == "float64" else float32_twin(fn)


def to_float32(value, where: str) -> np.float32:
    """`value` as np.float32; an error if float32 turns it into 0 or inf."""
    v32 = np.float32(value)
    if (value != 0 and v32 == 0) or (np.isfinite(value) and not np.isfinite(v32)):
        raise ValueError(
            f"{where}: {value!r} is {v32} in float32; name it and give its float32 value in the module's FLOAT32_VALUES"
        )
    return v32


def _is_float(value) -> bool:
    return isinstance(value, (float, np.floating)) and not isinstance(value, np.float32)


def _float32_code(code: types.CodeType, where: str) -> types.CodeType:
    """`code` with its float literals (and those of nested code) as np.float32."""
    consts = []
    for c in code.co_consts:
        if _is_float(c):
            c = to_float32(c, f"{where}: literal")
        elif isinstance(c, types.CodeType):
            c = _float32_code(c, where)
        consts.append(c)
    return code.replace(co_consts=tuple(consts))


def _module_name(obj) -> str:
    body = getattr(obj, "py_func", obj)
    return getattr(body, "__module__", "") or ""


def _is_function(obj) -> bool:
    body = getattr(obj, "py_func", obj)
    return isinstance(body, types.FunctionType)


_twins: dict = {}
_modules: dict = {}
_reaches: dict = {}


def _reaches_lighting(body: types.FunctionType) -> bool:
    """Whether `body` calls lighting code (directly or through a driver) or
    names one of its module's FLOAT32_VALUES (a driver's SHADING_FLOAT)."""
    if body.__module__ in LIGHTING_MODULES:
        return True
    if body in _reaches:
        return _reaches[body]
    _reaches[body] = False  # a recursive call does not decide it
    found = False
    own = body.__globals__.get("FLOAT32_VALUES", {})
    for name in body.__code__.co_names:
        if name in own:
            found = True
            break
        value = body.__globals__.get(name)
        if isinstance(value, types.ModuleType) and value.__name__ in LIGHTING_MODULES:
            found = True
        elif _is_function(value) and _module_name(value) in LIGHTING_MODULES + DRIVER_MODULES:
            found = found or _reaches_lighting(getattr(value, "py_func", value))
        if found:
            break
    _reaches[body] = found
    return found


def _float32_value(module: types.ModuleType, name: str, value):
    """What `name` (a global of `module`) stands for inside the twins."""
    own = getattr(module, "FLOAT32_VALUES", {})
    if name in own:
        return own[name]
    if _is_float(value):
        return to_float32(value, f"{module.__name__}.{name}")
    if _is_function(value) and _module_name(value) in LIGHTING_MODULES + DRIVER_MODULES:
        return float32_twin(value)
    if isinstance(value, types.ModuleType) and value.__name__ in LIGHTING_MODULES:
        return _float32_module(value)
    return value


def _float32_module(module: types.ModuleType) -> types.ModuleType:
    """A stand-in for a lighting module whose attributes are float32 twins
    and float32 constants, looked up (and converted) only when used."""
    if module.__name__ in _modules:
        return _modules[module.__name__]
    proxy = types.ModuleType(module.__name__ + SUFFIX, module.__doc__)

    def __getattr__(name):
        value = _float32_value(module, name, getattr(module, name))
        setattr(proxy, name, value)
        return value

    proxy.__getattr__ = __getattr__
    _modules[module.__name__] = proxy
    return proxy


def float32_twin(fn):
    """The float32 twin of a jitted lighting function or shading driver
    (`fn` itself when it reaches no lighting code). Under
    NUMBA_DISABLE_JIT a plain Python function, twinned the same way."""
    body = getattr(fn, "py_func", fn)
    if body in _twins:
        return _twins[body]
    if body.__module__ not in LIGHTING_MODULES + DRIVER_MODULES or not _reaches_lighting(body):
        return fn
    module = __import__(body.__module__, fromlist=["_"])
    where = f"{body.__module__}.{body.__qualname__}"
    env = dict(body.__globals__)
    defaults = body.__defaults__
    if defaults is not None:
        defaults = tuple(to_float32(d, f"{where}: default") if _is_float(d) else d for d in defaults)
    twin_body = types.FunctionType(_float32_code(body.__code__, where), env, body.__name__, defaults, body.__closure__)
    twin_body.__qualname__ = body.__qualname__ + SUFFIX  # its own Numba cache entry
    twin_body.__module__ = body.__module__
    twin_body.__doc__ = body.__doc__
    if hasattr(fn, "targetoptions"):
        import numba

        options = {k: v for k, v in fn.targetoptions.items() if k in ("nogil", "parallel", "fastmath", "error_model")}
        from rasterizer.jit import project_dispatcher

        twin = project_dispatcher(numba.njit(cache=True, **options)(twin_body))
    else:
        twin = twin_body
    # Registered before its globals are rewritten: recursion resolves to it.
    _twins[body] = twin
    for name in body.__code__.co_names:
        if name in body.__globals__:
            env[name] = _float32_value(module, name, body.__globals__[name])
    return twin
