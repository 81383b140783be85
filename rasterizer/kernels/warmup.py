"""Compile (or load from Numba's cache) the kernels a render needs, on a tiny input.

The pipeline calls `warm_up(method, mode, variant, fused)` before its timed
stages, so the first-call cost is reported as `stats["time"]["compile"]`
and never mixed into render time. Only the kernels that render will run
are loaded: the visibility path the plan chose and the shading kernels of
its variant. The argument types here must match the pipeline's exactly
(float64, int64 and bool C-contiguous arrays), or the real call would
compile again.
"""

from __future__ import annotations

import time

import numpy as np

from rasterizer.shading.variants import ALL

_done: set = set()


def _tiny_screen():
    from rasterizer.visibility.setup import setup_snapped

    return setup_snapped([[0, 512, 0]], [[0, 0, 512]], np.zeros((1, 3)), None, None, None, 2, 2)


def warm_front_end() -> float:
    """Seconds to compile or load the Numba transform and setup
    (`visibility.setup.transform_vertices`, `setup_vertices`, and the view-space
    attribute pass `kernels.setup.view_attributes`), run on one
    triangle inside the view and one crossing the near plane (so the
    clipping path is loaded too); 0 when this process already has them."""
    if "front end" in _done:
        return 0.0
    from rasterizer.kernels.setup import view_attributes
    from rasterizer.visibility.setup import setup_vertices, transform_vertices

    start = time.perf_counter()
    positions = np.array([[0.0, 0.0, -2.0], [1.0, 0.0, -2.0], [0.0, 1.0, -2.0], [0.0, 0.0, 5.0]])
    clip_from_world = np.eye(4)
    clip_from_world[3] = [0.0, 0.0, -1.0, 0.0]
    vertices = transform_vertices(clip_from_world, positions, 2, 2)
    setup_vertices(vertices, np.array([[0, 1, 2], [0, 1, 3]]), np.zeros(2, bool))
    for dtype in (np.float64, np.float32):  # view-space attributes, in either shading precision
        view_attributes(clip_from_world, positions, positions, np.empty((4, 3), dtype), np.empty((4, 3), dtype))
    _done.add("front end")
    return time.perf_counter() - start


def _warm_visibility(method: str, fused: bool):
    """The fill of `method`; with `fused` false also the shared resolve (its Fragments returned)."""
    from rasterizer.visibility.zbuffer import zbuffer, zbuffer_visible

    screen = _tiny_screen()
    if fused:
        if method == "scanline":
            from rasterizer.visibility.scanline import scanline_visible

            scanline_visible(screen, "numba")
        else:
            zbuffer_visible(screen, "numba")
        return None
    frags = zbuffer(screen, "numba")  # the shared resolve runs on every unfused path
    if method == "scanline":
        from rasterizer.visibility.scanline import scanline

        frags = scanline(screen, "numba")
    elif method == "abuffer":
        from rasterizer.kernels.abuffer import composite
        from rasterizer.visibility.abuffer import abuffer

        for samples in (1, 2):
            lists = abuffer(screen, np.array([False]), 2, samples, "numba")
        composite(lists.count, lists.mask, np.zeros((2, 2, 2, 3)), np.zeros((2, 2, 2)), lists.cut_tri,
                  np.zeros((2, 2, 3)), np.zeros(3), 4, np.empty((2, 2, 3)))
    return frags


def _warm_shading(mode: str, variant: int, frags, precision: str):
    """The shading kernels of `mode`, lighting in `precision`: on `frags`
    (unfused), or the fused resolve-and-shade pass when `frags` is None."""
    from rasterizer.kernels import shade
    from rasterizer.kernels.float32 import for_precision, shading_dtype
    from rasterizer.kernels.jit import call_variant
    from rasterizer.shading.tables import ENV_COLUMNS, LIGHT_COLUMNS, MATERIAL_COLUMNS

    # The lighting inputs in the shading dtype (`ShadingInputs.in_precision`),
    # everything else as the pipeline passes it.
    dtype = shading_dtype(precision)
    p = np.zeros((3, 3), dtype=dtype)
    n = np.tile(np.array([0.0, 0.0, 1.0], dtype=dtype), (3, 1))
    mat = np.zeros(3, dtype=np.int64)
    mats = np.zeros((1, MATERIAL_COLUMNS), dtype=dtype)
    lights = np.zeros((1, LIGHT_COLUMNS), dtype=dtype)
    ga = np.zeros(3, dtype=dtype)
    bg = np.zeros(3)
    out_pts = np.empty((3, 3))
    env = np.zeros(ENV_COLUMNS, dtype=dtype)
    triangles = np.array([[0, 1, 2]], dtype=np.int64)
    img = np.empty((2, 2, 3))
    tmat = np.zeros(1, dtype=np.int64)
    tback = np.full(1, -1, dtype=np.int64)
    if mode != "phong":  # per-vertex or per-face lighting
        call_variant(for_precision(shade.shade_points, precision), variant, p, n, mat, mats, lights, ga, env, out_pts)
    if frags is not None:
        tri, bary, front = frags.triangle, frags.bary, frags.front
        if mode == "phong":
            call_variant(for_precision(shade.shade_pixels_phong, precision), variant, tri, front, bary, triangles, p,
                         n, tmat, tback, mats, lights, ga, env, bg, img)
        elif mode == "gouraud":
            shade.interpolate_vertex_colors(tri, front, bary, triangles, tback, out_pts, out_pts, bg, img)
        else:
            shade.lookup_face_colors(tri, front, tmat, tback, out_pts, out_pts, bg, img)
        return
    # The fused resolve-and-shade of the opaque paths (`shading.shade.shade_visible`).
    screen = _tiny_screen()
    ids = np.zeros((2, 2), dtype=np.int64)
    geometry = (ids, screen.x, screen.y, screen.z, screen.area, screen.inv_w, screen.bary, screen.source, screen.front)
    depth, face = np.empty((2, 2)), np.empty((2, 2), dtype=np.int64)
    if mode == "phong":
        call_variant(for_precision(shade.resolve_shade_phong, precision), variant, *geometry, triangles, tmat, p, n,
                     tmat, tback, mats, lights, ga, env, bg, False, img, depth, face)
    elif mode == "gouraud":
        shade.resolve_shade_gouraud(*geometry, triangles, tmat, tback, out_pts, out_pts, bg, False, img, depth, face)
    else:
        shade.resolve_shade_flat(*geometry, tmat, tback, out_pts, out_pts, bg, False, img, depth, face)


def warm_up(method: str = "zbuffer", mode: str = "phong", variant: int = ALL, fused: bool = False,
            precision: str = "float64") -> float:
    """Seconds spent compiling or loading the kernels of (method, mode,
    variant), for the fused resolve-and-shade pass (`fused`, the pipeline's
    opaque Numba paths) or the resolve then shade, lighting in `precision`
    (`kernels.float32`); 0 when this process already has them."""
    key = (method, mode, variant, fused, precision)
    if key in _done:
        return 0.0
    start = time.perf_counter()
    warm_front_end()
    frags = _warm_visibility(method, fused and method != "abuffer")
    _warm_shading(mode, variant, frags, precision)
    _done.add(key)
    return time.perf_counter() - start


def warm_everything() -> float:
    """Every visibility path and shading mode with the full variant, fused and not (tests, benchmarks)."""
    total = 0.0
    for method in ("zbuffer", "scanline", "abuffer"):
        for mode in ("phong", "gouraud", "flat"):
            for fused in (False, True):
                total += warm_up(method, mode, ALL, fused and method != "abuffer")
    return total
