"""Z-buffer visibility: nearest fragment per pixel centre, deferred resolve.

Visibility first, shading later (deferred): the fill pass keeps only the
window depth and the screen-triangle id per pixel; barycentrics are resolved
once per pixel for the triangle that won. Ties in depth go to the earlier
triangle in submission order (strict less-than, in order), on both backends.

Two backends run the same leaf math (`visibility.edges`):
  numba  `visibility.raster_kernels`: row bands in parallel, incremental integer steps.
  numpy  this module: all (triangle, pixel) candidates of a chunk of
         triangles at once, the winner per pixel chosen by a lexicographic
         sort on (pixel, depth, triangle).
"""

from __future__ import annotations

import numpy as np

from rasterizer.conventions import DEPTH_EMPTY, NO_FACE, PIXEL_CENTER_FIXED, SUBPIXEL_BITS
from rasterizer.jit import python_function
from rasterizer.visibility import edges
from rasterizer.visibility.fragments import Fragments
from rasterizer.frontend.setup import ScreenTriangles

_edge = python_function(edges.edge_function)
_depth = python_function(edges.screen_depth)
_weights = python_function(edges.perspective_weights)
_mix3 = python_function(edges.mix3)

#: Candidate (triangle, pixel) pairs per NumPy chunk: bounds memory to ~0.5 GB.
CHUNK_CANDIDATES = 1 << 22


def zbuffer(screen: ScreenTriangles, backend: str = "numba", cutouts=None) -> Fragments:
    tri, depth, stats = zbuffer_visible(screen, backend, cutouts)
    frags = resolve(screen, tri, backend, reuse=(tri, depth))
    frags.stats.update(stats)
    return frags


def zbuffer_visible(screen: ScreenTriangles, backend: str = "numba", cutouts=None):
    """The fill alone: (screen-triangle id per pixel, -1 where empty; window
    depth, inf where empty; stats), for a resolve or a fused resolve-and-shade.
    `cutouts` (`visibility.cutout.Cutouts`, or None): fragments an opacity
    map cuts out are discarded (by a fill kernel of its own)."""
    height, width = screen.height, screen.width
    if backend == "numba":
        from rasterizer.visibility import raster_kernels as raster

        from rasterizer import frame_buffers

        depth = frame_buffers.empty((height, width), np.float64)  # the fill clears it band by band
        tri = frame_buffers.empty((height, width), np.int64)
        n_bands = (height + raster.ROWS_PER_BAND - 1) // raster.ROWS_PER_BAND
        if cutouts is not None:
            from rasterizer.visibility.cutout_kernels import zbuffer_fill_cutout

            tests = int(zbuffer_fill_cutout(
                screen.x, screen.y, screen.z, screen.area, screen.bias, screen.bbox, screen.inv_w, cutouts,
                depth, tri, n_bands, raster.ROWS_PER_BAND).sum())
            return tri, depth, {"depth_tests": tests, "fragments": tests, "triangles": len(screen),
                                "depth_tests_spared": 0}
        per_band = raster.zbuffer_fill(screen.x, screen.y, screen.z, screen.area, screen.bias, screen.bbox, depth, tri,
                                       n_bands, raster.ROWS_PER_BAND)
        tests = int(per_band[:, 0].sum())
        # The tests a hidden triangle's spans did not need to run (`raster_kernels.wholly_behind`).
        spared = int(per_band[:, 1].sum())
        return tri, depth, {"depth_tests": tests, "fragments": tests, "triangles": len(screen),
                            "depth_tests_spared": spared}
    else:
        depth = np.full((height, width), DEPTH_EMPTY, dtype=np.float64)
        tri = np.full((height, width), NO_FACE, dtype=np.int64)
        tests = _fill_numpy(screen, depth, tri, cutouts)
    # The NumPy fill (like the cut-out kernel above) tests every fragment: no hidden-triangle skip.
    return tri, depth, {"depth_tests": tests, "fragments": tests, "triangles": len(screen), "depth_tests_spared": 0}


def pixel_edges(screen: ScreenTriangles, t: np.ndarray, col: np.ndarray, row: np.ndarray):
    """Edge functions E_0, E_1, E_2 of screen triangles `t` at pixel centres."""
    px = (col << SUBPIXEL_BITS) + PIXEL_CENTER_FIXED
    py = (row << SUBPIXEL_BITS) + PIXEL_CENTER_FIXED
    x, y = screen.x[t], screen.y[t]
    e0 = _edge(x[:, 1], y[:, 1], x[:, 2], y[:, 2], px, py)
    e1 = _edge(x[:, 2], y[:, 2], x[:, 0], y[:, 0], px, py)
    e2 = _edge(x[:, 0], y[:, 0], x[:, 1], y[:, 1], px, py)
    return e0, e1, e2


def _fill_numpy(screen: ScreenTriangles, depth: np.ndarray, tri: np.ndarray, cutouts=None) -> int:
    width = screen.width
    bbox = screen.bbox
    box_w = bbox[:, 1] - bbox[:, 0] + 1
    box_n = box_w * (bbox[:, 3] - bbox[:, 2] + 1)
    depth_flat, tri_flat = depth.reshape(-1), tri.reshape(-1)
    tests = 0
    for ids in _chunks(box_n):
        t = np.repeat(ids, box_n[ids])
        start = np.repeat(np.cumsum(box_n[ids]) - box_n[ids], box_n[ids])
        local = np.arange(len(t)) - start
        col = bbox[t, 0] + local % box_w[t]
        row = bbox[t, 2] + local // box_w[t]
        e0, e1, e2 = pixel_edges(screen, t, col, row)
        b = screen.bias[t]
        inside = (e0 + b[:, 0] >= 0) & (e1 + b[:, 1] >= 0) & (e2 + b[:, 2] >= 0)
        t, e0, e1, e2 = t[inside], e0[inside], e1[inside], e2[inside]
        pix = (row * width + col)[inside]
        tests += len(t)
        z = screen.z[t]
        d = _depth(e0, e1, e2, z[:, 0], z[:, 1], z[:, 2], screen.area[t])
        if cutouts is not None:
            # The cut-out test (`visibility.cutout`): what it discards never
            # competes in depth, as in the Numba fill.
            from rasterizer.visibility.cutout import cut_out_numpy

            keep = ~cut_out_numpy(cutouts, screen.inv_w, t, e0, e1, e2)
            t, d, pix = t[keep], d[keep], pix[keep]
        # Per pixel: nearest depth, then lowest triangle id (the earlier one).
        order = np.lexsort((t, d, pix))
        pix, d, t = pix[order], d[order], t[order]
        first = np.ones(len(pix), dtype=bool)
        first[1:] = pix[1:] != pix[:-1]
        pix, d, t = pix[first], d[first], t[first]
        # Earlier chunks hold lower triangle ids, so only a strictly nearer
        # fragment replaces what they left.
        better = d < depth_flat[pix]
        depth_flat[pix[better]] = d[better]
        tri_flat[pix[better]] = t[better]
    return tests


def _chunks(box_n: np.ndarray):
    """Consecutive runs of triangles whose bounding boxes hold at most
    CHUNK_CANDIDATES pixels (a single larger triangle is a chunk of its own)."""
    n = len(box_n)
    ends = np.cumsum(box_n)
    start = 0
    while start < n:
        base = ends[start - 1] if start else 0
        stop = int(np.searchsorted(ends, base + CHUNK_CANDIDATES, side="right"))
        stop = max(stop, start + 1)
        yield np.arange(start, stop)
        start = stop


def resolve(screen: ScreenTriangles, tri: np.ndarray, backend: str = "numba", reuse=None) -> Fragments:
    """Deferred resolve shared by every path that yields a screen-triangle id
    per pixel: depth and perspective-correct barycentrics of the kept
    triangle at each covered pixel centre, in source-triangle terms.

    `reuse = (tri, depth)`: frame-sized buffers the caller hands over, which
    the Numba resolve overwrites in place instead of allocating new ones."""
    height, width = tri.shape
    if backend == "numba":
        from rasterizer.visibility import raster_kernels as raster

        triangle_out, depth_out = reuse if reuse is not None else (np.empty_like(tri), np.empty((height, width)))
        frags = Fragments(triangle_out, depth_out, np.empty((height, width, 3)), front=np.empty((height, width), bool))
        raster.resolve_fragments(
            screen.x, screen.y, screen.z, screen.area, screen.inv_w, screen.bary, screen.source,
            tri, frags.triangle, frags.depth, frags.bary, screen.front, frags.front,
        )
        return frags
    frags = Fragments.empty(height, width)
    row, col = np.nonzero(tri >= 0)
    t = tri[row, col]
    frags.depth[row, col], frags.bary[row, col], frags.triangle[row, col] = resolve_points(screen, t, col, row)
    frags.front[row, col] = screen.front[t]
    return frags


def resolve_points(screen: ScreenTriangles, t: np.ndarray, col: np.ndarray, row: np.ndarray):
    """Depth, source barycentrics (N, 3) and source triangle of screen
    triangles `t` at pixel centres (col, row): the resolve, vectorized."""
    e0, e1, e2 = pixel_edges(screen, t, col, row)
    z = screen.z[t]
    depth = _depth(e0, e1, e2, z[:, 0], z[:, 1], z[:, 2], screen.area[t])
    iw = screen.inv_w[t]
    w0, w1, w2 = _weights(e0, e1, e2, iw[:, 0], iw[:, 1], iw[:, 2])
    corner = screen.bary[t]
    bary = np.empty((len(t), 3))
    for k in range(3):
        bary[:, k] = _mix3(w0, w1, w2, corner[:, 0, k], corner[:, 1, k], corner[:, 2, k])
    return depth, bary, screen.source[t]


def load_fill_kernel() -> None:
    """Compile (or load) the Numba z-buffer fill (the fused paths' visibility)."""
    from rasterizer.frontend.setup import tiny_screen

    zbuffer_visible(tiny_screen(), "numba")


def load_cutout_fill_kernel() -> None:
    """Compile (or load) the Numba z-buffer fill with cut-outs (scenes with opacity maps)."""
    from rasterizer.frontend.setup import tiny_screen
    from rasterizer.visibility.cutout import tiny_cutouts

    screen = tiny_screen()
    zbuffer_visible(screen, "numba", tiny_cutouts(len(screen)))


def load_fragment_kernels() -> None:
    """Compile (or load) the Numba z-buffer fill and the shared resolve into Fragments."""
    from rasterizer.frontend.setup import tiny_screen

    zbuffer(tiny_screen(), "numba")
