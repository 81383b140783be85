"""Brute-force visibility oracle for tests: every triangle against every pixel centre.

Deliberately shares nothing with the fast paths but the snapping convention:
no bounding boxes, no incremental stepping, no precomputed bias, its own
orientation. The fill rule is stated here in a second, independent form:
a sample exactly on an edge belongs to the triangle iff the sample nudged
by (epsilon, epsilon^2) -- right, and a much smaller step down -- is
strictly inside. Expanding E(p + (e, e^2)) = E(p) - e dy + e^2 dx, a zero
E(p) is decided by the sign of (-dy, dx) in lexicographic order, which is
exactly the top-left rule, derived rather than copied.
"""

from __future__ import annotations

import numpy as np

from rasterizer.conventions import DEPTH_EMPTY, NO_FACE, PIXEL_CENTER_FIXED, SUBPIXEL_SCALE


def sample_grid(width: int, height: int):
    """Fixed-point pixel-centre coordinates, (H, W) each, as Python-exact int64."""
    cols = np.arange(width, dtype=np.int64) * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    rows = np.arange(height, dtype=np.int64) * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    return np.meshgrid(cols, rows)


def triangle_coverage(xs, ys, width: int, height: int) -> np.ndarray:
    """(H, W) bool: pixel centres covered by the fixed-point triangle (xs, ys)."""
    xs = [int(v) for v in xs]
    ys = [int(v) for v in ys]
    doubled_area = (xs[1] - xs[0]) * (ys[2] - ys[0]) - (xs[2] - xs[0]) * (ys[1] - ys[0])
    if doubled_area == 0:
        return np.zeros((height, width), dtype=bool)
    if doubled_area < 0:  # orient so the interior is on the positive side
        xs = [xs[0], xs[2], xs[1]]
        ys = [ys[0], ys[2], ys[1]]
    px, py = sample_grid(width, height)
    covered = np.ones((height, width), dtype=bool)
    for k in range(3):
        ax, ay = xs[k], ys[k]
        bx, by = xs[(k + 1) % 3], ys[(k + 1) % 3]
        dx, dy = bx - ax, by - ay
        e = dx * (py - ay) - dy * (px - ax)
        nudge_inside = (-dy > 0) or (dy == 0 and dx > 0)
        covered &= (e > 0) | ((e == 0) & nudge_inside)
    return covered


def reference_zbuffer(x, y, z, width: int, height: int):
    """Nearest triangle per pixel centre over (T, 3) fixed-point triangles.

    Depth is the screen-space linear interpolation of z, computed through
    barycentric coordinates (l0, l1, l2); ties keep the earlier triangle.
    Returns (triangle id (H, W) with -1 where empty, depth (H, W))."""
    tri = np.full((height, width), NO_FACE, dtype=np.int64)
    depth = np.full((height, width), DEPTH_EMPTY)
    px, py = sample_grid(width, height)
    for t in range(len(x)):
        cov = triangle_coverage(x[t], y[t], width, height)
        if not cov.any():
            continue
        (x0, x1, x2), (y0, y1, y2) = [int(v) for v in x[t]], [int(v) for v in y[t]]
        area = float((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0))
        l1 = ((px - x0) * (y2 - y0) - (x2 - x0) * (py - y0)) / area
        l2 = ((x1 - x0) * (py - y0) - (px - x0) * (y1 - y0)) / area
        d = (1.0 - l1 - l2) * z[t][0] + l1 * z[t][1] + l2 * z[t][2]
        nearer = cov & (d < depth)
        tri[nearer] = t
        depth[nearer] = d[nearer]
    return tri, depth
