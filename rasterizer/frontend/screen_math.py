"""The leaf math of triangle setup, shared by both front-end backends.

The divide and viewport map, snapping to the 1/256-pixel grid, the
top-left fill rule's edge bias and the pixel-centre range of a span: jitted
for the Numba front end (`frontend.setup_kernels`), run as plain Python on
arrays by the NumPy one (`frontend.setup`), so both get the same bits.
"""

from __future__ import annotations

import numpy as np

from rasterizer.conventions import PIXEL_CENTER_FIXED, SUBPIXEL_BITS, SUBPIXEL_SCALE
from rasterizer.jit import jit


@jit
def snap(coord_pixels):
    """Pixel coordinates to int64 fixed point, round half to even."""
    return np.int64(np.rint(coord_pixels * SUBPIXEL_SCALE))


@jit
def viewport(cx, cy, cz, cw, width, height):
    """Clip coordinates to (x, y) pixels (not yet snapped), window depth and
    1 / w: the divide and the viewport map, the same bits for a scalar
    (Numba) or an array (NumPy)."""
    inv_w = 1.0 / cw
    x = (cx * inv_w + 1.0) * 0.5 * width
    y = (1.0 - cy * inv_w) * 0.5 * height
    z = (cz * inv_w + 1.0) * 0.5
    return x, y, z, inv_w


@jit
def top_left_bias(ax, ay, bx, by):
    """Top-left bias of the edge from a to b of an oriented triangle: 0 for a
    top edge (dy == 0, dx > 0) or a left edge (dy < 0), else -1."""
    dx, dy = bx - ax, by - ay
    return ((dy < 0) | ((dy == 0) & (dx > 0))) * 1 - 1


@jit
def pixel_range(lo_fixed, hi_fixed, limit):
    """Pixels whose centre lies in [lo, hi] (fixed point), clamped to [0, limit)."""
    first = -((PIXEL_CENTER_FIXED - lo_fixed) >> SUBPIXEL_BITS)  # ceil((lo - c) / 256)
    last = (hi_fixed - PIXEL_CENTER_FIXED) >> SUBPIXEL_BITS  # floor((hi - c) / 256)
    return np.maximum(first, 0), np.minimum(last, limit - 1)
