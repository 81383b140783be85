"""The scanline engine's tables: edge table (ET) and polygon table (PT).

Seed 003 ("Scanline Algorithm", steps 1-4): an edge table of every
non-horizontal projected edge, sorted by its first scanline and then by x
there, each entry with x, the other end's y, the x increment and the
polygon id; a polygon table with each polygon's plane and an in/out flag.

Exactness. Edges here are in the 1/256-pixel fixed point of
`frontend.setup`. Edge e is active on the scanline rows whose pixel-centre
y lies in the half-open range [y_top, y_bottom): a vertex on a scanline is
then counted once where a chain of edges passes through it, twice at a
local minimum (both edges start there) and never at a local maximum. On row
j (centre y = 256 j + 128) the edge crosses at the rational x_e; the engine
needs only c = ceil((x_e - 128) / 256), the first pixel column whose centre
is at or right of the crossing:

    c = ceil(num / den),  num = (x_top - 128) dy + (y_row - y_top) dx,  den = 256 dy

Both are int64 and exact; num steps by exactly 256 dx per row, so there is
no incremental drift however long the edge. A span entered at column c_in
and left at c_out covers the pixels [c_in, c_out): a centre exactly on an
entering (left) edge is inside, one exactly on a leaving (right) edge is
outside, and horizontal edges are handled by the half-open rows -- which is
the top-left fill rule, so coverage equals the z-buffer's pixel for pixel.

Polygons. The engine's polygons are the setup's screen triangles, so its
depth at a pixel is computed exactly as the z-buffer computes it. For
teaching, `polygon_tables` also takes n-gons: their plane (Newell's method)
is reported, and depth uses the polygon's largest-area vertex triple, which
spans the same plane when the polygon is planar. A non-planar n-gon is
split into a fan of triangles first (its depth is then unambiguous), and a
polygon seen edge-on (plane coefficient c = 0) has zero projected area: it
covers no pixel centre, so it never enters the tables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.conventions import PIXEL_CENTER_FIXED, SUBPIXEL_BITS, SUBPIXEL_SCALE


@dataclass(frozen=True)
class EdgeTable:
    """Non-horizontal edges sorted by (first row, c on that row, edge id)."""

    first_row: np.ndarray  # (E,) int64 first active row j0 (clamped to the image)
    last_row: np.ndarray  # (E,) int64 last active row j1
    num: np.ndarray  # (E,) int64 numerator of c on row j0
    den: np.ndarray  # (E,) int64 256 dy > 0
    step: np.ndarray  # (E,) int64 256 dx: num's exact change per row
    polygon: np.ndarray  # (E,) int64 polygon id
    x_top: np.ndarray  # (E,) int64 fixed-point x of the upper end (the seed's "x of the lower y")
    y_top: np.ndarray  # (E,) int64
    y_bottom: np.ndarray  # (E,) int64 the other end's y
    bucket: np.ndarray  # (H + 1,) int64: edges first active on row j are bucket[j]:bucket[j + 1]

    def __len__(self) -> int:
        return len(self.polygon)

    def column(self, e, row):
        """c of edge(s) e on `row`, evaluated directly (no stepping)."""
        num = self.num[e] + (row - self.first_row[e]) * self.step[e]
        return -((-num) // self.den[e])

    def x_increment(self) -> np.ndarray:
        """dx / dy in pixels per row: the seed's x increment, as a float for display
        (step / den = 256 dx / (256 dy), both in the same fixed point)."""
        return self.step / self.den


def build_edge_table(x: np.ndarray, y: np.ndarray, offsets: np.ndarray, height: int) -> EdgeTable:
    """Edges of polygons in CSR form: polygon p's fixed-point vertices are
    x[offsets[p]:offsets[p + 1]], y[...] (any orientation)."""
    x = np.asarray(x, dtype=np.int64)
    y = np.asarray(y, dtype=np.int64)
    offsets = np.asarray(offsets, dtype=np.int64)
    counts = np.diff(offsets)
    polygon = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
    # The next vertex of each vertex, wrapping within its polygon.
    nxt = np.arange(1, len(x) + 1, dtype=np.int64)
    last = offsets[1:] - 1
    nxt[last[counts > 0]] = offsets[:-1][counts > 0]
    xa, ya, xb, yb = x, y, x[nxt], y[nxt]
    down = ya < yb
    x_top = np.where(down, xa, xb)
    y_top = np.where(down, ya, yb)
    x_bot = np.where(down, xb, xa)
    y_bot = np.where(down, yb, ya)
    dy = y_bot - y_top
    dx = x_bot - x_top
    # Rows with centre in [y_top, y_bot): j0 = ceil((y_top - c) / 256), j1 = ceil((y_bot - c) / 256) - 1.
    j0 = -((PIXEL_CENTER_FIXED - y_top) >> SUBPIXEL_BITS)
    j1 = -((PIXEL_CENTER_FIXED - y_bot) >> SUBPIXEL_BITS) - 1
    j0 = np.maximum(j0, 0)
    j1 = np.minimum(j1, height - 1)
    keep = (dy > 0) & (j0 <= j1)
    x_top, y_top, y_bot, dx, dy, j0, j1, polygon = (a[keep] for a in (x_top, y_top, y_bot, dx, dy, j0, j1, polygon))
    den = dy * SUBPIXEL_SCALE
    step = dx * SUBPIXEL_SCALE
    py0 = j0 * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    num = (x_top - PIXEL_CENTER_FIXED) * dy + (py0 - y_top) * dx
    c0 = -((-num) // den)
    # One int64 key (row, then column) and a stable sort: ties keep edge order.
    # Columns are bounded by the guard band (|c| < 2**30), rows by the image.
    order = np.argsort((j0 << 31) + (c0 + (1 << 30)), kind="stable")
    j0, j1, num, den, step, polygon, x_top, y_top, y_bot = (
        a[order] for a in (j0, j1, num, den, step, polygon, x_top, y_top, y_bot)
    )
    bucket = np.searchsorted(j0, np.arange(height + 1), side="left").astype(np.int64)
    return EdgeTable(
        first_row=np.ascontiguousarray(j0),
        last_row=np.ascontiguousarray(j1),
        num=np.ascontiguousarray(num),
        den=np.ascontiguousarray(den),
        step=np.ascontiguousarray(step),
        polygon=np.ascontiguousarray(polygon),
        x_top=np.ascontiguousarray(x_top),
        y_top=np.ascontiguousarray(y_top),
        y_bottom=np.ascontiguousarray(y_bot),
        bucket=bucket,
    )


@dataclass(frozen=True)
class PolygonTable:
    """Per polygon: the vertex triple its depth is evaluated from, its depth
    range (for the coherence tests) and its plane, for display."""

    x: np.ndarray  # (P, 3) int64 fixed point, oriented with positive doubled area
    y: np.ndarray  # (P, 3) int64
    z: np.ndarray  # (P, 3) float64 window depth
    area: np.ndarray  # (P,) int64 doubled area of that triple, > 0
    z_min: np.ndarray  # (P,) float64 over all the polygon's vertices
    z_max: np.ndarray  # (P,)
    plane: np.ndarray | None = None  # (P, 4) a, b, c, d of a x + b y + c z + d = 0 (x, y in pixels)

    def __len__(self) -> int:
        return len(self.area)

    def planes(self) -> np.ndarray:
        """Plane coefficients for display: given ones, or those of the vertex triples."""
        if self.plane is not None:
            return self.plane
        px, py = self.x / SUBPIXEL_SCALE, self.y / SUBPIXEL_SCALE
        z = self.z
        e1 = np.stack([px[:, 1] - px[:, 0], py[:, 1] - py[:, 0], z[:, 1] - z[:, 0]], axis=1)
        e2 = np.stack([px[:, 2] - px[:, 0], py[:, 2] - py[:, 0], z[:, 2] - z[:, 0]], axis=1)
        n = np.cross(e1, e2)
        d = -np.einsum("ij,ij->i", n, np.stack([px[:, 0], py[:, 0], z[:, 0]], axis=1))
        return np.c_[n, d]


def newell_plane(xs, ys, zs) -> np.ndarray:
    """Plane a x + b y + c z + d = 0 through a polygon by Newell's method
    (robust for n-gons, exact normal for planar ones)."""
    xs, ys, zs = (np.asarray(v, dtype=np.float64) for v in (xs, ys, zs))
    xn, yn, zn = np.roll(xs, -1), np.roll(ys, -1), np.roll(zs, -1)
    a = np.sum((ys - yn) * (zs + zn))
    b = np.sum((zs - zn) * (xs + xn))
    c = np.sum((xs - xn) * (ys + yn))
    d = -(a * xs.mean() + b * ys.mean() + c * zs.mean())
    return np.array([a, b, c, d])


def polygon_tables_from_triangles(x, y, z, area) -> PolygonTable:
    """The PT of oriented screen triangles (the pipeline's case)."""
    z = np.asarray(z, np.float64)
    return PolygonTable(
        x=np.ascontiguousarray(x, dtype=np.int64),
        y=np.ascontiguousarray(y, dtype=np.int64),
        z=np.ascontiguousarray(z),
        area=np.ascontiguousarray(area, dtype=np.int64),
        z_min=np.minimum(np.minimum(z[:, 0], z[:, 1]), z[:, 2]),
        z_max=np.maximum(np.maximum(z[:, 0], z[:, 1]), z[:, 2]),
    )
