"""The passes every render runs around its visibility pass: pack, front end,
plan, kernel loading, and the supersampling filter at the end."""

from __future__ import annotations

import time

from rasterizer import warmup
from rasterizer.frontend.screen import Viewport, assemble, camera_matrices, project
from rasterizer.pack import packed_scene
from rasterizer.passes.registry import VISIBILITY_PASSES
from rasterizer.plan import plan
from rasterizer.scene.errors import SceneError
from rasterizer.shading.variants import CUTOUT


def pack(frame) -> None:
    """Stage "pack": the scene's world-space arrays (reused across renders of the same scene)."""
    with frame.stage("pack"):
        frame.packed = packed_scene(frame.scene)


def _needs_screen(visibility: str) -> bool:
    """Whether the requested path rasterizes ("auto" may choose any path that does)."""
    chosen = VISIBILITY_PASSES.get(visibility)
    return chosen is None or chosen.needs_screen


def front_end(frame) -> None:
    """Stages "transform" and "setup": the camera's matrices and, when the
    visibility path rasterizes, the scene's screen triangles at the sample
    resolution (`frontend.screen`)."""
    settings = frame.settings
    s = settings.samples
    rasterizes = _needs_screen(settings.visibility)
    if rasterizes and frame.backend == "numba":
        frame.stats["time"]["compile"] = warmup.warm_front_end()
    with frame.stage("transform"):
        frame.matrices = camera_matrices(frame.scene.camera, settings.width / settings.height)
        if rasterizes:
            frame.viewport = Viewport(settings.width * s, settings.height * s)
            # Per vertex, once (Numba): clip coordinates, outcodes, snapped screen positions.
            frame.projected = project(frame.packed.positions, frame.packed.triangles,
                                      frame.matrices.clip_from_world, frame.viewport, frame.backend)
    if rasterizes:
        with frame.stage("setup"):
            frame.screen = assemble(frame.projected, frame.packed.triangles, frame.packed.triangle_cull,
                                    frame.viewport, frame.backend)
        frame.allocated["screen triangles"] = _array_bytes(frame.screen)


def _array_bytes(record) -> int:
    """Bytes of the NumPy arrays a record (a dataclass of arrays) holds."""
    import numpy as np

    return int(sum(v.nbytes for v in vars(record).values() if isinstance(v, np.ndarray)))


def choose(frame) -> None:
    """Stage "plan": the render plan (`rasterizer.plan`) and the visibility pass it names."""
    with frame.stage("plan"):
        requested = frame.settings.visibility
        if requested != "auto" and requested not in VISIBILITY_PASSES:
            raise SceneError([f"render.visibility: '{requested}' is not available in this version; use one of "
                              + ", ".join(("auto",) + tuple(VISIBILITY_PASSES))])
        frame.plan = plan(frame.scene, prune=frame.prune, screen=frame.screen)
        frame.visibility_pass = VISIBILITY_PASSES[frame.plan.visibility]


def load_kernels(frame) -> None:
    """Compile (or load) just the Numba kernels the chosen pass will run, timed
    apart from every stage (`stats["time"]["compile"]`)."""
    from rasterizer.passes import light_depth_pass

    if light_depth_pass.kernels(frame.plan, frame.backend):  # the shadow passes' fill, when the plan lists any
        cut = bool(frame.plan.variant & CUTOUT)  # cut-out surfaces cast their shape (`visibility.cutout`)
        frame.stats["time"]["compile"] = frame.stats["time"].get("compile", 0.0) + warmup.warm_shadow_maps(cut)
    chosen, settings = frame.visibility_pass, frame.settings
    fused = chosen.fuses(frame.backend, frame.aovs)
    if frame.backend != "numba" or not chosen.kernels(settings.shading, frame.plan.variant, fused,
                                                      settings.shading_precision):
        return
    start = time.perf_counter()
    warmup.warm_up(chosen.name, settings.shading, frame.plan.variant, fused=fused,
                   precision=settings.shading_precision)
    frame.stats["time"]["compile"] += time.perf_counter() - start


def downsample(frame) -> None:
    """Average s x s samples per pixel (supersampling); depth is the nearest
    sample, the face id (and normal) that of the sample at the block's (s//2, s//2).

    The mean is taken as the first sample plus the mean of the differences
    from it, so a block of equal samples (the background, a flat-shaded
    face) keeps exactly that value, as interpolation does (`visibility.edges.mix3`)."""
    s = frame.settings.samples
    if s == 1:
        return
    h, w = frame.rgb.shape[0] // s, frame.rgb.shape[1] // s
    frame.rgb = _box_filter(frame.rgb, s)
    # The lighting-term AOVs through the same (linear) filter, so they still sum to the colour.
    frame.terms = {name: _box_filter(image, s) for name, image in frame.terms.items()}
    frame.depth = frame.depth.reshape(h, s, w, s).min(axis=(1, 3))
    frame.face = frame.face.reshape(h, s, w, s)[:, s // 2, :, s // 2]
    if frame.normal is not None:
        frame.normal = frame.normal[s // 2 :: s, s // 2 :: s]


def _box_filter(rgb, s: int):
    """(H s, W s, 3) samples -> (H, W, 3): the first sample of each block plus
    the mean of the differences from it (`downsample`)."""
    h, w = rgb.shape[0] // s, rgb.shape[1] // s
    blocks = rgb.reshape(h, s, w, s, 3)
    first = blocks[:, :1, :, :1]
    return first[:, 0, :, 0] + (blocks - first).mean(axis=(1, 3))


__all__ = ["pack", "front_end", "choose", "load_kernels", "downsample"]
