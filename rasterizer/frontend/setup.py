"""Triangle setup in screen space: divide, viewport, snap, orient, bound.

After this step every visibility path sees the same integers:

* Screen x right, y down, origin at the top-left corner; pixel (i, j)
  samples its centre (i + 0.5, j + 0.5) (DESIGN section 3).
* Positions snapped to 1/256 pixel (`conventions.SUBPIXEL_BITS`) as int64,
  so edge functions are exact integer polynomials: coverage is watertight
  and identical in NumPy, Numba and the scanline engine.
* Every triangle oriented so its doubled signed area
  A = (x1 - x0)(y2 - y0) - (x2 - x0)(y1 - y0) is positive (clockwise as seen
  on the y-down screen). Front faces are counter-clockwise in NDC (y up);
  the viewport's y flip reverses the sign of the area, so they are exactly
  the triangles with A < 0 before any swap, and `front` records that.
* Edge k runs from vertex k+1 to vertex k+2 (mod 3); its edge function
  E_k(p) = dx (p.y - a.y) - dy (p.x - a.x) is positive inside, equals A at
  vertex k, so E_k / A is the screen-space barycentric of vertex k.
* Top-left fill rule: a sample with E_k == 0 is inside only when edge k is a
  top edge (dy == 0, dx > 0) or a left edge (dy < 0). Written as an integer
  bias of 0 or -1: inside iff E_k + bias_k >= 0 for all k.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.frontend import screen_math
from rasterizer.frontend.screen_math import pixel_range, top_left_bias, viewport
from rasterizer.geometry.clipping import ClippedTriangles
from rasterizer.jit import python_function

#: `screen_math.snap` on arrays (the NumPy front end, tests and notebooks).
snap = python_function(screen_math.snap)


@dataclass(frozen=True)
class ScreenTriangles:
    x: np.ndarray  # (T, 3) int64 fixed point (1/256 pixel)
    y: np.ndarray  # (T, 3) int64
    z: np.ndarray  # (T, 3) float64 window depth
    inv_w: np.ndarray  # (T, 3) float64 1/w_clip, for perspective correction
    area: np.ndarray  # (T,) int64 doubled signed area, > 0
    bias: np.ndarray  # (T, 3) int64 top-left bias of edge k: 0 or -1
    bbox: np.ndarray  # (T, 4) int64 pixel columns x0..x1, rows y0..y1, inclusive, clamped
    bary: np.ndarray  # (T, 3, 3) corner barycentrics w.r.t. the source triangle
    source: np.ndarray  # (T,) int64 packed triangle id
    front: np.ndarray  # (T,) bool: counter-clockwise in NDC
    width: int
    height: int

    def __len__(self) -> int:
        return len(self.source)


def edge_bias(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Top-left bias per edge k (from vertex k+1 to vertex k+2) of oriented triangles."""
    bias = python_function(top_left_bias)
    return np.stack([bias(x[:, (k + 1) % 3], y[:, (k + 1) % 3], x[:, (k + 2) % 3], y[:, (k + 2) % 3])
                     for k in range(3)], axis=1).astype(np.int64)


def setup_triangles(
    clipped: ClippedTriangles, width: int, height: int, cull_back: np.ndarray | None = None
) -> ScreenTriangles:
    """Divide, map to the viewport, snap, orient and bound clipped triangles.

    `cull_back[source]` says whether the source triangle's object culls back
    faces. Zero-area triangles (after snapping) cover nothing and are dropped.
    """
    clip = clipped.clip
    x, y, z, inv_w = python_function(viewport)(clip[:, :, 0], clip[:, :, 1], clip[:, :, 2], clip[:, :, 3], width, height)
    x, y = snap(x), snap(y)
    cull = None if cull_back is None else cull_back[clipped.source]
    return setup_snapped(x, y, z, inv_w, clipped.bary, clipped.source, width, height, cull)


def setup_snapped(x, y, z, inv_w, bary, source, width: int, height: int, cull=None) -> ScreenTriangles:
    """Orient and bound triangles already in fixed-point screen coordinates.

    `cull[t]` drops triangle t when it is a back face. Tests and teaching
    notebooks enter here with exact integer input."""
    x = np.asarray(x, dtype=np.int64).reshape(-1, 3)
    y = np.asarray(y, dtype=np.int64).reshape(-1, 3)
    n = len(x)
    z = np.asarray(z, dtype=np.float64).reshape(n, 3)
    inv_w = np.ones((n, 3)) if inv_w is None else np.asarray(inv_w, dtype=np.float64).reshape(n, 3)
    bary = np.broadcast_to(np.eye(3), (n, 3, 3)) if bary is None else np.asarray(bary, dtype=np.float64)
    source = np.arange(n, dtype=np.int64) if source is None else np.asarray(source, dtype=np.int64)

    area = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    front = area < 0  # counter-clockwise in NDC: the y flip made it negative
    keep = area != 0
    if cull is not None:
        keep &= front | ~np.asarray(cull, dtype=bool)

    # Orient clockwise-on-screen (A > 0) by swapping corners 1 and 2 where A < 0.
    order = np.where((area > 0)[:, None], np.array([0, 1, 2]), np.array([0, 2, 1]))
    rows = np.arange(n)[:, None]
    x, y, z, inv_w = x[rows, order], y[rows, order], z[rows, order], inv_w[rows, order]
    bary = bary[rows, order]
    area = np.abs(area)

    x0, x1 = python_function(pixel_range)(x.min(axis=1), x.max(axis=1), width)
    y0, y1 = python_function(pixel_range)(y.min(axis=1), y.max(axis=1), height)
    keep &= (x0 <= x1) & (y0 <= y1)
    bbox = np.stack([x0, x1, y0, y1], axis=1).reshape(n, 4)

    k = np.flatnonzero(keep)
    return ScreenTriangles(
        x=np.ascontiguousarray(x[k]),
        y=np.ascontiguousarray(y[k]),
        z=np.ascontiguousarray(z[k]),
        inv_w=np.ascontiguousarray(inv_w[k]),
        area=np.ascontiguousarray(area[k]),
        bias=edge_bias(x[k], y[k]),
        bbox=np.ascontiguousarray(bbox[k]),
        bary=np.ascontiguousarray(bary[k]),
        source=np.ascontiguousarray(source[k]),
        front=np.ascontiguousarray(front[k]),
        width=width,
        height=height,
    )


@dataclass(frozen=True)
class ScreenVertices:
    """The Numba front end's per-vertex pass (`frontend.setup_kernels.project_vertices`)."""

    clip: np.ndarray  # (V, 4) clip coordinates
    outcode: np.ndarray  # (V,) int64 outside-plane bits (`geometry.clipping`)
    x: np.ndarray  # (V,) int64 snapped screen x, where outcode == 0
    y: np.ndarray  # (V,) int64
    z: np.ndarray  # (V,) float64 window depth
    inv_w: np.ndarray  # (V,) float64 1 / w_clip
    width: int
    height: int


def transform_vertices(clip_from_world: np.ndarray, positions: np.ndarray, width: int, height: int) -> ScreenVertices:
    """Per vertex, once (Numba): clip coordinates, outcodes and, for vertices
    inside every clip plane, the snapped screen position."""
    from rasterizer import frame_buffers
    from rasterizer.conventions import GUARD_BAND
    from rasterizer.frontend import setup_kernels as k

    n = len(positions)
    # Every element is written (the kernel's contract); pooled, as the frame's other large arrays.
    v = ScreenVertices(frame_buffers.empty((n, 4)), frame_buffers.empty(n, np.int64), frame_buffers.empty(n, np.int64),
                       frame_buffers.empty(n, np.int64), frame_buffers.empty(n), frame_buffers.empty(n), width, height)
    k.project_vertices(np.ascontiguousarray(clip_from_world, dtype=np.float64),
                         np.ascontiguousarray(positions, dtype=np.float64), GUARD_BAND, width, height,
                         v.clip, v.outcode, v.x, v.y, v.z, v.inv_w)
    return v


def setup_vertices(vertices: ScreenVertices, triangles: np.ndarray, cull_back: np.ndarray | None = None) -> ScreenTriangles:
    """Clip, orient and bound (T, 3) triangles over `transform_vertices`'
    output (Numba): the same ScreenTriangles, bit for bit, as the NumPy
    backend's `setup_triangles(clip_triangles(...))`."""
    from rasterizer import frame_buffers
    from rasterizer.conventions import GUARD_BAND
    from rasterizer.frontend import setup_kernels as k

    v = vertices
    triangles = np.ascontiguousarray(triangles, dtype=np.int64)
    cull = np.zeros(len(triangles), np.bool_) if cull_back is None else np.ascontiguousarray(cull_back, dtype=np.bool_)
    status, offset, straddler_of, clipped = k.count_screen_triangles(triangles, v.outcode, v.clip, v.x, v.y, cull,
                                                                     GUARD_BAND, v.width, v.height)
    out = tuple(frame_buffers.empty(shape, dtype) for shape, dtype in k.screen_array_shapes(int(offset[-1])))
    k.write_screen_triangles(triangles, v.x, v.y, v.z, v.inv_w, cull, v.width, v.height, status, offset, straddler_of,
                             clipped, out)
    x, y, z, inv_w, area, bias, bbox, bary, source, front = out
    return ScreenTriangles(x=x, y=y, z=z, inv_w=inv_w, area=area, bias=bias, bbox=bbox, bary=bary, source=source,
                           front=front, width=v.width, height=v.height)


def tiny_screen() -> ScreenTriangles:
    """One triangle on a 2 x 2 raster, with the array types of a real frame:
    what the warm-up runs each kernel on to compile (or load) it."""
    return setup_snapped([[0, 512, 0]], [[0, 0, 512]], np.zeros((1, 3)), None, None, None, 2, 2)
