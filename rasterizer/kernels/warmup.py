"""Compile (or load from Numba's cache) every kernel on a tiny input.

The pipeline calls this before its timed stages, so the first-call cost is
reported as `stats["time"]["compile"]` and never mixed into render time.
The argument types here must match the pipeline's exactly (float64 and
int64 C-contiguous arrays), or the real call would compile again.
"""

from __future__ import annotations

import time

import numpy as np

_warm = False


def warm_up() -> float:
    """Seconds spent compiling or loading kernels; 0 after the first call."""
    global _warm
    if _warm:
        return 0.0
    start = time.perf_counter()
    from rasterizer.kernels import shade
    from rasterizer.shading.tables import ENV_COLUMNS, LIGHT_COLUMNS, MATERIAL_COLUMNS
    from rasterizer.visibility.scanline import scanline
    from rasterizer.visibility.setup import setup_snapped
    from rasterizer.visibility.zbuffer import zbuffer

    screen = setup_snapped([[0, 512, 0]], [[0, 0, 512]], np.zeros((1, 3)), None, None, None, 2, 2)
    zbuffer(screen, "numba")
    frags = scanline(screen, "numba")
    from rasterizer.kernels.abuffer import composite
    from rasterizer.visibility.abuffer import abuffer

    lists = abuffer(screen, np.array([False]), 2, 2, "numba")
    composite(lists.count, lists.mask, np.zeros((2, 2, 2, 3)), np.zeros((2, 2, 2)), lists.cut_tri,
              np.zeros((2, 2, 3)), np.zeros(3), 4, np.empty((2, 2, 3)))
    tri_out, bary = frags.triangle, frags.bary

    p = np.zeros((3, 3))
    n = np.tile([0.0, 0.0, 1.0], (3, 1))
    mat = np.zeros(3, dtype=np.int64)
    mats = np.zeros((1, MATERIAL_COLUMNS))
    lights = np.zeros((1, LIGHT_COLUMNS))
    ga = np.zeros(3)
    out_pts = np.empty((3, 3))
    env = np.zeros(ENV_COLUMNS)
    front = frags.front  # (H, W) bool, C-contiguous
    shade.shade_points(p, n, mat, mats, lights, ga, env, out_pts)
    triangles = np.array([[0, 1, 2]], dtype=np.int64)
    img = np.empty((2, 2, 3))
    tmat = np.zeros(1, dtype=np.int64)
    tback = np.full(1, -1, dtype=np.int64)
    shade.shade_pixels_phong(tri_out, front, bary, triangles, p, n, tmat, tback, mats, lights, ga, env, ga, img)
    shade.interpolate_vertex_colors(tri_out, front, bary, triangles, tback, out_pts, out_pts, ga, img)
    shade.lookup_face_colors(tri_out, front, tmat, tback, out_pts, out_pts, ga, img)
    _warm = True
    return time.perf_counter() - start
