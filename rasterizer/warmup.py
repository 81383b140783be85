"""Compile (or load from Numba's cache) the kernels a render needs, on a tiny input.

`warm_all()` loads every kernel (`rasterizer warmup`); `compile_notice`
lets the command line say, once, that a first run is compiling.

The pipeline calls `warm_front_end()` before the front end and
`warm_up(method, mode, variant, fused, precision)` once the plan is made,
so the first-call cost is reported as `stats["time"]["compile"]` and never
mixed into render time. Only the kernels that render will run are loaded:
the ones its visibility pass lists for its shading mode, kernel variant,
fusion and precision (`passes.base.VisibilityPass.kernels`). Each kernel's
loader runs it on a tiny input built like a real frame's (the same float64,
int64 and bool C-contiguous arrays), or the real call would compile again;
tests/test_warmup_coverage.py checks that none does.
"""

from __future__ import annotations

import contextlib
import functools
import threading
import time
from pathlib import Path

from rasterizer.file_locks import exclusive
from rasterizer.shading.variants import ALL, CUTOUT, SURFACE_MAPS, TEXTURE

_done: set = set()


class WouldCompile(Exception):
    """Raised inside `cache_only()` where a kernel is not in Numba's cache."""

    def __init__(self, kernel: str):
        super().__init__(f"{kernel} is not compiled yet")
        self.kernel = kernel


@contextlib.contextmanager
def cache_only():
    """Within the block, on this thread, a kernel that Numba would compile
    (it is neither loaded nor in the on-disk cache) raises `WouldCompile`
    instead; kernels in the cache load as usual and stay loaded.

    This is how a first run finds out, before any stage, that it would wait
    for the compiler (`pipeline.render(first_run="numpy")`). It listens to
    Numba's "numba:compile" event, which fires after the cache lookup has
    missed and before any compiling starts, so nothing is left half-built."""
    from numba.core import event

    owner = threading.get_ident()

    class _Refuse(event.Listener):
        def on_start(self, ev):
            if threading.get_ident() == owner:
                dispatcher = (ev.data or {}).get("dispatcher")
                fn = getattr(dispatcher, "py_func", None)
                raise WouldCompile(f"{fn.__module__}.{fn.__qualname__}" if fn is not None else "a kernel")

        def on_end(self, ev):
            pass

    listener = _Refuse()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
class _Notice:
    """A callback to call once, from a timer thread, when loading kernels
    takes longer than a cache load does: they are being compiled."""

    def __init__(self, callback, after_s: float):
        self.callback, self.after_s, self.fired = callback, after_s, False

    def fire(self) -> None:
        if not self.fired:
            self.fired = True
            self.callback()


#: The notice of the innermost `compile_notice` block, if any.
_notice: list = []

#: Seconds after which a kernel load counts as a compile (a warm cache loads
#: every kernel of a render in well under this).
COMPILE_NOTICE_AFTER_S = 1.0


@contextlib.contextmanager
def compile_notice(callback, after_s: float = COMPILE_NOTICE_AFTER_S):
    """Within the block, `callback()` is called once (from a timer thread) if
    compiling or loading kernels takes longer than `after_s`: a cold cache,
    so the caller can say why the first run waits."""
    _notice.append(_Notice(callback, after_s))
    try:
        yield
    finally:
        _notice.pop()


@contextlib.contextmanager
def _loading():
    """Times a kernel load against `compile_notice`'s threshold."""
    notice = _notice[-1] if _notice else None
    if notice is None or notice.fired:
        yield
        return
    timer = threading.Timer(notice.after_s, notice.fire)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


def warm_front_end() -> float:
    """Seconds to compile or load the Numba front end and the view-space
    pass (`frontend.screen.load_kernels`); 0 when this process already has them."""
    if "front end" in _done:
        return 0.0
    from rasterizer.frontend.screen import load_kernels

    start = time.perf_counter()
    with _loading():
        load_kernels()
    _done.add("front end")
    return time.perf_counter() - start


def warm_up(method: str = "zbuffer", mode: str = "phong", variant: int = ALL, fused: bool = False,
            precision: str = "float64") -> float:
    """Seconds spent compiling or loading the kernels of visibility pass
    `method` with shading `mode`, kernel `variant`, the fused resolve-and-shade
    pass or not (`fused`) and lighting in `precision` (`shading.float32`);
    0 when this process already has them."""
    # The variant is a run-time argument of the shading kernels: one compile serves them all,
    # except that textures add kernels of their own (Gouraud's and flat shading's textured share,
    # which their specular and ambient maps use too).
    key = (method, mode, fused, precision, bool(variant & (TEXTURE | SURFACE_MAPS)))
    if variant & CUTOUT:
        key += ("cut-out",)  # the z-buffer's fill with cut-outs (`visibility.cutout`) too
    if key in _done:
        return 0.0
    from rasterizer.passes.registry import VISIBILITY_PASSES

    start = time.perf_counter()
    with _loading():
        if precision != "float64" and VISIBILITY_PASSES[method].needs_screen:
            from rasterizer.frontend.screen import load_view_kernels
            from rasterizer.shading.float32 import shading_dtype

            load_view_kernels(shading_dtype(precision))  # the view-space pass in the shading float type
        for kernel in VISIBILITY_PASSES[method].kernels(mode, variant, fused, precision):
            kernel.load()
    # The front end last: `warm_all`'s first steps then compile shading kernels
    # in one process while another compiles the front end, which they all need.
    warm_front_end()
    _done.add(key)
    if variant & CUTOUT:
        _done.add(key[:5])  # the cut-out kernel set includes the one without
    if variant & (TEXTURE | SURFACE_MAPS):
        _done.add(key[:4] + (False,))  # the textured kernel set includes the untextured one
    return time.perf_counter() - start


def warm_shadow_maps(cutouts: bool = False) -> float:
    """Seconds to compile or load the shadow passes' kernels
    (`passes.light_depth_pass.KERNELS`: the z-buffer fill, which a scanline
    or A-buffer render does not load otherwise; with `cutouts`, also its
    twin with cut-outs, `CUTOUT_KERNELS`); 0 once loaded."""
    key = "shadow maps with cut-outs" if cutouts else "shadow maps"
    if key in _done:
        return 0.0
    from rasterizer.passes.light_depth_pass import CUTOUT_KERNELS, KERNELS

    start = time.perf_counter()
    warm_front_end()
    with _loading():
        for kernel in KERNELS + (CUTOUT_KERNELS if cutouts else ()):
            kernel.load()
    _done.update({key, "shadow maps"})
    return time.perf_counter() - start


def warm_encode(first_run: str = "compile") -> float:
    """Seconds to compile or load the 8-bit encode kernel (`image.uint8_table`); 0 once loaded.
    With first_run="numpy" a kernel that is not compiled yet is not: the
    encode then searches the same table in NumPy (`uint8_table.use_kernel`)."""
    if "encode" in _done:
        return 0.0
    import numpy as np

    from rasterizer.image import uint8_table
    from rasterizer.image.write import display_uint8
    from rasterizer.scene.schema import OutputSettings

    start = time.perf_counter()
    if first_run == "numpy":
        try:
            with cache_only():
                display_uint8(np.zeros((2, 2, 3)), OutputSettings())
        except WouldCompile:
            uint8_table.use_kernel(False)
            return time.perf_counter() - start
    else:
        uint8_table.use_kernel(True)
        with _loading():
            display_uint8(np.zeros((2, 2, 3)), OutputSettings())
    _done.add("encode")
    return time.perf_counter() - start


def every_plan() -> list[tuple[str, str, bool, str]]:
    """(visibility, shading, fused, precision) of every kernel set a render can
    load: with the variant a run-time argument, these are all the kernels."""
    from rasterizer.passes.registry import VISIBILITY_PASSES
    from rasterizer.scene.schema import SHADING_MODES, SHADING_PRECISIONS

    plans = []
    for method, chosen in VISIBILITY_PASSES.items():
        for mode in SHADING_MODES:
            for fused in (True, False):
                for precision in SHADING_PRECISIONS:
                    if chosen.kernels(mode, ALL, fused, precision):
                        plans.append((method, mode, fused, precision))
    return plans


#: The folder of the per-function compile locks, inside `warm_all`'s lock folder.
COMPILE_LOCKS = "rasterizer-compile-locks"


def warm_all(progress=None, lock_dir=None) -> float:
    """Compile (or load) every kernel any render can use, and the 8-bit
    encode: what `rasterizer warmup` runs. `progress(name, done, total)`
    is called before each step. Returns the seconds spent.

    With `lock_dir`, processes warming the same Numba cache at once share
    the work: each step is taken under its own lock file there, a step
    another process holds is passed over and loaded at the end (from the
    cache, once that process has let go), so no step compiles twice. (The
    test session's workers do this, `tests/conftest.py`.) The steps share
    kernels and callees, so the processes also compile each function under
    a lock of its own (`jit.share_compiles`, in its folder COMPILE_LOCKS)
    for the time of the call."""
    from rasterizer import jit

    before = jit.share_compiles(Path(lock_dir) / COMPILE_LOCKS) if lock_dir is not None else None
    try:
        return _warm_steps(progress, lock_dir)
    finally:
        if lock_dir is not None:
            jit.share_compiles(before)


def _kernel_key(kernel) -> tuple:
    """What tells two `Kernel`s apart: their name and loader, a partial by its function and arguments."""
    load = kernel.load
    if isinstance(load, functools.partial):
        return kernel.name, load.func, load.args, tuple(sorted(load.keywords.items()))
    return kernel.name, load


def shared_kernels() -> list:
    """The kernels that more than one shading mode or precision runs (each
    visibility pass's fills and resolves), each once, in `every_plan` order."""
    from rasterizer.passes.registry import VISIBILITY_PASSES

    users: dict = {}
    for method, mode, fused, precision in every_plan():
        for kernel in VISIBILITY_PASSES[method].kernels(mode, ALL | TEXTURE | CUTOUT, fused, precision):
            users.setdefault(_kernel_key(kernel), (kernel, set()))[1].add((mode, precision))
    return [kernel for kernel, plans in users.values() if len(plans) > 1]


def _warm_steps(progress, lock_dir) -> float:
    """`warm_all`'s steps, each under its step lock with `lock_dir`."""
    steps = [("front end", warm_front_end)]
    # The fills and resolves every shading mode shares, as steps of their own: with several
    # processes, one compiles them while another starts on the lighting, instead of one
    # waiting for the other's fill (`jit.share_compiles`) inside the first shading steps.
    steps += [(kernel.name, kernel.load) for kernel in shared_kernels()]
    for method, mode, fused, precision in every_plan():
        # With the TEXTURE and CUTOUT bits: the textured and cut-out scenes' kernels too
        # (a superset of the others).
        steps.append((f"{method} {mode}{' fused' if fused else ''} {precision}",
                      functools.partial(warm_up, method, mode, ALL | TEXTURE | CUTOUT, fused=fused,
                                        precision=precision)))
    steps.append(("8-bit encode", warm_encode))
    total = len(steps)
    start = time.perf_counter()
    done = 0
    passed_over = []
    for i, (name, step) in enumerate(steps):
        held = None
        if lock_dir is not None:
            held = exclusive(Path(lock_dir) / f"rasterizer-warm-step-{i}.lock")
            if held is None:
                passed_over.append(i)
                continue
        try:
            if progress:
                progress(name, done, total)
            step()
            done += 1
        finally:
            if held is not None:
                held.close()
    for i in passed_over:
        name, step = steps[i]
        with exclusive(Path(lock_dir) / f"rasterizer-warm-step-{i}.lock", wait=True):
            if progress:
                progress(name, done, total)
            step()
            done += 1
    if progress:
        progress("done", total, total)
    return time.perf_counter() - start
