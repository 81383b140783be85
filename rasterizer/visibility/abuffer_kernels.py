"""Numba drivers of the A-buffer: opaque cut, fragment-list insertion, compositing.

Seed 000 ("Implementation - an example"): per pixel a depth-sorted list of
the surfaces in front of the nearest opaque one; an opaque polygon deletes
everything behind it; translucent ones are inserted by depth. Done here in
two passes over the triangles so the result never depends on their order:

  1. cut pass: per pixel the nearest opaque fragment that covers the whole
     pixel (all its coverage samples) -- the surface everything behind is
     deleted by;
  2. list pass: every other fragment strictly in front of the cut (in
     (depth, triangle id) order) is inserted into the pixel's list of
     capacity K, nearest first; when the list is full the farthest one is
     dropped and counted (so the K nearest are kept, whatever the order).

Coverage is a bit mask over an n x n grid of samples inside the pixel, at
fixed-point offsets (i + 1/2) / n (exact on the 1/256 grid for n = 1, 2, 4,
8); n = 1 is the single pixel-centre sample, so with every surface opaque
the lists are empty and the cut is exactly the z-buffer's nearest triangle.
A fragment's depth is taken at the pixel centre (Carpenter's A-buffer),
clamped to the triangle's depth range where the centre lies outside it.

Rows run in bands in parallel, each band walking the triangles in order:
one writer per pixel, the same bytes at any thread count.
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.conventions import PIXEL_CENTER_FIXED, SUBPIXEL_SCALE
from rasterizer.jit import jit
from rasterizer.visibility.edges import edge_function, screen_depth


@jit
def _coverage(x0, y0, x1, y1, x2, y2, b0, b1, b2, col, row, n):
    """Bit mask of the n x n samples of pixel (col, row) inside the triangle."""
    mask = np.uint64(0)
    step = SUBPIXEL_SCALE // n
    bit = 0
    for sj in range(n):
        py = row * SUBPIXEL_SCALE + sj * step + step // 2
        for si in range(n):
            px = col * SUBPIXEL_SCALE + si * step + step // 2
            e0 = edge_function(x1, y1, x2, y2, px, py)
            e1 = edge_function(x2, y2, x0, y0, px, py)
            e2 = edge_function(x0, y0, x1, y1, px, py)
            if e0 + b0 >= 0 and e1 + b1 >= 0 and e2 + b2 >= 0:
                mask |= np.uint64(1) << np.uint64(bit)
            bit += 1
    return mask


@jit
def _centre_depth(x0, y0, x1, y1, x2, y2, z0, z1, z2, area, col, row):
    px = col * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    py = row * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    e0 = edge_function(x1, y1, x2, y2, px, py)
    e1 = edge_function(x2, y2, x0, y0, px, py)
    e2 = edge_function(x0, y0, x1, y1, px, py)
    d = screen_depth(e0, e1, e2, z0, z1, z2, area)
    if e0 >= 0 and e1 >= 0 and e2 >= 0:
        return d  # interpolated: exactly the z-buffer's value
    # Extrapolated (only partial-coverage fragments): keep it in the
    # triangle's own depth range so a sliver cannot jump in front.
    lo = min(z0, min(z1, z2))
    hi = max(z0, max(z1, z2))
    return min(max(d, lo), hi)


@jit
def _before(d, t, d_ref, t_ref):
    """(depth, triangle) order: nearer first, ties to the earlier triangle."""
    return d < d_ref or (d == d_ref and t < t_ref)


@jit(parallel=True)
def abuffer_fill(x, y, z, area, bias, bbox, opaque, n, full_mask, rows_per_band,
                 cut_depth, cut_tri, depth, tri, mask, count, dropped):
    """Both passes; all outputs preallocated by the caller and in/out.

    cut_depth, cut_tri (H, W); depth, tri, mask (H, W, K); count, dropped (H, W)."""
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


@jit(parallel=True)
def composite(count, mask, layer_rgb, layer_alpha, cut_tri, cut_rgb, background, n_samples, out):
    """Front-to-back Porter-Duff over, premultiplied, per coverage sample.

    Each sample s keeps its transmittance T_s; a fragment covering s adds
    T_s alpha c and multiplies T_s by (1 - alpha); the opaque cut takes what
    is left of the covered samples, the background what is left after it.
    The pixel is the mean over its samples (a box filter)."""
    height, width = count.shape
    for row in numba.prange(height):
        trans = np.empty(n_samples)
        for col in range(width):
            for s in range(n_samples):
                trans[s] = 1.0
            r = 0.0
            g = 0.0
            b = 0.0
            for k in range(count[row, col]):
                a = layer_alpha[row, col, k]
                m = mask[row, col, k]
                for s in range(n_samples):
                    if (m >> np.uint64(s)) & np.uint64(1):
                        w = trans[s] * a
                        r += w * layer_rgb[row, col, k, 0]
                        g += w * layer_rgb[row, col, k, 1]
                        b += w * layer_rgb[row, col, k, 2]
                        trans[s] -= w
            rest = 0.0
            for s in range(n_samples):
                rest += trans[s]
            if cut_tri[row, col] >= 0:
                r += rest * cut_rgb[row, col, 0]
                g += rest * cut_rgb[row, col, 1]
                b += rest * cut_rgb[row, col, 2]
            else:
                r += rest * background[0]
                g += rest * background[1]
                b += rest * background[2]
            out[row, col, 0] = r / n_samples
            out[row, col, 1] = g / n_samples
            out[row, col, 2] = b / n_samples
