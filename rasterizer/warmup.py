"""Compile (or load from Numba's cache) the kernels a render needs, on a tiny input.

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

import time

from rasterizer.shading.variants import ALL

_done: set = set()


def warm_front_end() -> float:
    """Seconds to compile or load the Numba front end and the view-space
    pass (`frontend.screen.load_kernels`); 0 when this process already has them."""
    if "front end" in _done:
        return 0.0
    from rasterizer.frontend.screen import load_kernels

    start = time.perf_counter()
    load_kernels()
    _done.add("front end")
    return time.perf_counter() - start


def warm_up(method: str = "zbuffer", mode: str = "phong", variant: int = ALL, fused: bool = False,
            precision: str = "float64") -> float:
    """Seconds spent compiling or loading the kernels of visibility pass
    `method` with shading `mode`, kernel `variant`, the fused resolve-and-shade
    pass or not (`fused`) and lighting in `precision` (`shading.float32`);
    0 when this process already has them."""
    # The variant is a run-time argument of the shading kernels: one compile serves them all.
    key = (method, mode, fused, precision)
    if key in _done:
        return 0.0
    from rasterizer.passes.registry import VISIBILITY_PASSES

    start = time.perf_counter()
    warm_front_end()
    for kernel in VISIBILITY_PASSES[method].kernels(mode, variant, fused, precision):
        kernel.load()
    _done.add(key)
    return time.perf_counter() - start
