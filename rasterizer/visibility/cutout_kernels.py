"""Numba drivers of the z-buffer and A-buffer fills with cut-outs (`visibility.cutout`).

A module of its own, so the kernels of `visibility.raster_kernels` (every
scene's) keep their cache when this one changes, and a scene without
opacity maps never loads them. Same band-parallel orders as `zbuffer_fill` and `abuffer_fill`:
deterministic at any thread count, ties to the earlier triangle.
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.conventions import PIXEL_CENTER_FIXED, SUBPIXEL_SCALE
from rasterizer.jit import jit
from rasterizer.visibility.abuffer_kernels import _before, _centre_depth, _coverage
from rasterizer.visibility.cutout import cut_coverage, fragment_opacity
from rasterizer.visibility.edges import edge_function, screen_depth
from rasterizer.visibility.raster_kernels import bin_triangles, span_columns


@jit(parallel=True)
def zbuffer_fill_cutout(x, y, z, area, bias, bbox, inv_w, cut, depth, tri, n_bands, rows_per_band):
    """`zbuffer_fill` with cut-outs (`visibility.cutout`): a fragment of a
    screen triangle with an opacity map that passes the depth test is kept
    only where the map's opacity is at least the cutoff; a discarded one
    writes nothing. A kernel of its own, so scenes without opacity maps run
    `zbuffer_fill` unchanged. Returns the depth tests per band."""
    band_start, ids = bin_triangles(bbox, rows_per_band, n_bands)
    tests = np.zeros(n_bands, dtype=np.int64)
    height, width = depth.shape
    for band in numba.prange(n_bands):
        row_lo = band * rows_per_band
        row_hi = row_lo + rows_per_band - 1
        for row in range(row_lo, min(row_hi + 1, height)):
            depth_row, tri_row = depth[row], tri[row]
            for col in range(width):
                depth_row[col] = np.inf
                tri_row[col] = -1
        count = 0
        for i in range(band_start[band], band_start[band + 1]):
            t = ids[i]
            r0 = max(bbox[t, 2], row_lo)
            r1 = min(bbox[t, 3], row_hi)
            c0 = bbox[t, 0]
            c1 = bbox[t, 1]
            x0, x1, x2 = x[t, 0], x[t, 1], x[t, 2]
            y0, y1, y2 = y[t, 0], y[t, 1], y[t, 2]
            z0, z1, z2 = z[t, 0], z[t, 1], z[t, 2]
            a = area[t]
            k_map = cut.texture[t]
            step0 = -(y2 - y1) * SUBPIXEL_SCALE
            step1 = -(y0 - y2) * SUBPIXEL_SCALE
            step2 = -(y1 - y0) * SUBPIXEL_SCALE
            px = c0 * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
            for row in range(r0, r1 + 1):
                py = row * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
                e0 = edge_function(x1, y1, x2, y2, px, py)
                e1 = edge_function(x2, y2, x0, y0, px, py)
                e2 = edge_function(x0, y0, x1, y1, px, py)
                lo0, hi0 = span_columns(e0, step0, bias[t, 0], c0, c1)
                lo1, hi1 = span_columns(e1, step1, bias[t, 1], c0, c1)
                lo2, hi2 = span_columns(e2, step2, bias[t, 2], c0, c1)
                lo = max(lo0, max(lo1, lo2))
                hi = min(hi0, min(hi1, hi2))
                depth_span, tri_span = depth[row, lo:hi + 1], tri[row, lo:hi + 1]
                k0 = lo - c0
                for j in range(hi + 1 - lo):
                    k = k0 + j
                    f0, f1, f2 = e0 + k * step0, e1 + k * step1, e2 + k * step2
                    d = screen_depth(f0, f1, f2, z0, z1, z2, a)
                    if d < depth_span[j]:
                        # The alpha test after the depth test (early z): a
                        # fragment that would be hidden is never sampled.
                        if k_map >= 0 and fragment_opacity(cut, inv_w, t, k_map, f0, f1, f2) < cut.cutoff[k_map]:
                            continue
                        depth_span[j] = d
                        tri_span[j] = t
                count += max(hi + 1 - lo, 0)
        tests[band] = count
    return tests


@jit(parallel=True)
def abuffer_fill_cutout(x, y, z, area, bias, bbox, inv_w, cut, opaque, n, full_mask, rows_per_band,
                 cut_depth, cut_tri, depth, tri, mask, count, dropped):
    """`abuffer_kernels.abuffer_fill` with cut-outs: each fragment's coverage
    loses the samples its opacity map cuts out (`cutout.cut_coverage`), so a
    cut-out fragment covers the pixel partly (never the opaque cut) or not at
    all. The same two passes otherwise."""
    height = cut_depth.shape[0]
    capacity = depth.shape[2]
    n_tri = x.shape[0]
    n_bands = (height + rows_per_band - 1) // rows_per_band
    for band in numba.prange(n_bands):
        row_lo = band * rows_per_band
        row_hi = min(row_lo + rows_per_band, height) - 1
        for phase in range(2):
            for t in range(n_tri):
                if phase == 0 and not opaque[t]:
                    continue
                r0 = max(bbox[t, 2], row_lo)
                r1 = min(bbox[t, 3], row_hi)
                if r0 > r1:
                    continue
                x0, x1, x2 = x[t, 0], x[t, 1], x[t, 2]
                y0, y1, y2 = y[t, 0], y[t, 1], y[t, 2]
                for row in range(r0, r1 + 1):
                    for col in range(bbox[t, 0], bbox[t, 1] + 1):
                        m = _coverage(x0, y0, x1, y1, x2, y2, bias[t, 0], bias[t, 1], bias[t, 2], col, row, n)
                        if m != 0:
                            m = cut_coverage(cut, inv_w, x0, y0, x1, y1, x2, y2, t, m, col, row, n)
                        if m == 0:
                            continue
                        d = _centre_depth(x0, y0, x1, y1, x2, y2, z[t, 0], z[t, 1], z[t, 2], area[t], col, row)
                        if phase == 0:
                            if m == full_mask and _before(d, t, cut_depth[row, col], cut_tri[row, col] if cut_tri[row, col] >= 0 else n_tri):
                                cut_depth[row, col] = d
                                cut_tri[row, col] = t
                            continue
                        if t == cut_tri[row, col]:
                            continue
                        if cut_tri[row, col] >= 0 and not _before(d, t, cut_depth[row, col], cut_tri[row, col]):
                            continue  # hidden behind the opaque cut
                        c = count[row, col]
                        if c == capacity:
                            # Full: the new fragment is dropped if it is the farthest,
                            # else the current farthest is.
                            dropped[row, col] += 1
                            if not _before(d, t, depth[row, col, c - 1], tri[row, col, c - 1]):
                                continue
                            c -= 1
                        else:
                            count[row, col] = c + 1
                        # Insertion by (depth, id), shifting farther entries back.
                        k = c
                        while k > 0 and _before(d, t, depth[row, col, k - 1], tri[row, col, k - 1]):
                            depth[row, col, k] = depth[row, col, k - 1]
                            tri[row, col, k] = tri[row, col, k - 1]
                            mask[row, col, k] = mask[row, col, k - 1]
                            k -= 1
                        depth[row, col, k] = d
                        tri[row, col, k] = t
                        mask[row, col, k] = m
