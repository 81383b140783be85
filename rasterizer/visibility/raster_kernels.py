"""Numba drivers of the z-buffer: fill and deferred resolve.

Drivers only iterate; the arithmetic is the leaf math of
`visibility.edges`. The fill runs in parallel over disjoint bands of rows,
each band walking every triangle in submission order, so each pixel has one
writer and sees triangles in the same order at any thread count: the result
is deterministic and ties in depth go to the earlier triangle.
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.conventions import PIXEL_CENTER_FIXED, SUBPIXEL_SCALE
from rasterizer.jit import jit
from rasterizer.visibility.edges import DEPTH_ROUNDING, edge_function, mix3, perspective_weights, screen_depth

ROWS_PER_BAND = 16
#: Edge functions whose values along a run stay below this in magnitude step
#: exactly in float64 (`steps_in_float`): the resolves' runs. Within the
#: guard band they exceed it only on images wider than 4096 pixels. (The
#: z-buffer fill keeps int64: stepped in float64 it gained 2 ms on a
#: full-screen quad at 1920x1080 but lost 8-10 ms on a 1M-triangle sphere,
#: whose spans are a pixel or two, at 1 thread.)
FLOAT_EXACT_EDGE = 2**52
#: Triangles whose box in a band has at least this many pixels are first
#: tested against the band's farthest depth (`wholly_behind`): a pass over the
#: band's 16 rows that pays only where it can spare the depth tests of a
#: triangle that large.
HIDDEN_TEST_PIXELS = 4096


@jit
def ceil_div(a, b):
    """Ceiling of a / b for int64 with b > 0."""
    return -((-a) // b)


@jit
def span_columns(e, step, b, c0, c1):
    """Columns c in [c0, c1] with e + (c - c0) step + b >= 0 (one edge, one row).

    The coverage inequality solved exactly in integers, so walking only the
    returned range covers exactly the pixels a per-pixel test would."""
    v = e + b
    if step == 0:
        if v >= 0:
            return c0, c1
        return c0, c0 - 1
    if step > 0:
        return max(c0, c0 + ceil_div(-v, step)), c1
    return c0, min(c1, c0 + v // (-step))  # int64 // floors, as Python's


@jit
def bin_triangles(bbox, rows_per_band, n_bands):
    """Counting sort of triangles into the row bands their boxes touch,
    submission order kept within each band: (band_start (n_bands + 1,), ids)."""
    n_tri = bbox.shape[0]
    counts = np.zeros(n_bands + 1, dtype=np.int64)
    for t in range(n_tri):
        for band in range(bbox[t, 2] // rows_per_band, bbox[t, 3] // rows_per_band + 1):
            counts[band + 1] += 1
    for band in range(n_bands):
        counts[band + 1] += counts[band]
    fill = counts[:n_bands].copy()
    ids = np.empty(counts[n_bands], dtype=np.int64)
    for t in range(n_tri):
        for band in range(bbox[t, 2] // rows_per_band, bbox[t, 3] // rows_per_band + 1):
            ids[fill[band]] = t
            fill[band] += 1
    return counts, ids


@jit
def steps_in_float(e, step, n):
    """Whether E + k step for k in 0..n-1 (int64, exact) can be computed as
    float64(E) + float64(k) float64(step) with the same values: when both
    ends are below FLOAT_EXACT_EDGE in magnitude. The values are linear in
    k, so every one lies between the ends; each product k step is then the
    difference of two of them (below 2**53) and each sum an integer below
    2**53, all exact in float64."""
    last = e + (n - 1) * step
    return abs(e) < FLOAT_EXACT_EDGE and abs(last) < FLOAT_EXACT_EDGE


@jit
def stepped_index(k):
    """Pixel k of a run as the float64 a float run (`run_in_float`) steps
    by: through int32 (a run is at most MAX_IMAGE_SIDE wide), which LLVM
    converts four at a time on AVX2, where int64 to float64 has no vector
    instruction."""
    return np.float64(np.int32(k))


@jit
def farthest_depth(depth, row_lo, row_hi):
    """The largest depth in rows row_lo..row_hi of the buffer."""
    far = -np.inf
    for row in range(row_lo, row_hi + 1):
        line = depth[row]
        for col in range(line.shape[0]):
            far = max(far, line[col])
    return far


@jit
def wholly_behind(z0, z1, z2, far):
    """Whether every depth `screen_depth` computes for a triangle with corner
    depths z0, z1, z2 at a covered pixel centre is above `far`: the exact
    depth there is a convex combination of the corners', so at least the
    smallest, and the computed one is within DEPTH_ROUNDING max|z_k| of it.
    Then no depth test of the triangle passes (ties fail too), against any
    depth at or below `far`."""
    z_abs = max(abs(z0), max(abs(z1), abs(z2)))
    return min(z0, min(z1, z2)) - DEPTH_ROUNDING * z_abs > far


@jit(parallel=True)
def zbuffer_fill(x, y, z, area, bias, bbox, depth, tri, n_bands, rows_per_band):
    """Depth-test every covered pixel centre into `depth` and `tri`, which
    this fills (inf and -1 where nothing is drawn) and may be uninitialized.

    Triangles are binned into bands of rows first; each band walks its own
    triangles in submission order, row by row over the exact covered span.
    A large triangle wholly behind everything the band holds is skipped
    (`wholly_behind`): its spans are counted, not tested. Returns per band
    the number of depth tests (covered fragments) and, of them, those
    spared that way: (n_bands, 2)."""
    band_start, ids = bin_triangles(bbox, rows_per_band, n_bands)
    tests = np.zeros((n_bands, 2), dtype=np.int64)
    height, width = depth.shape
    for band in numba.prange(n_bands):
        row_lo = band * rows_per_band
        row_hi = row_lo + rows_per_band - 1
        # Each band clears its own rows (the buffers may come uninitialized):
        # no separate pass over the frame, and the rows are in cache after.
        for row in range(row_lo, min(row_hi + 1, height)):
            depth_row, tri_row = depth[row], tri[row]
            for col in range(width):
                depth_row[col] = np.inf
                tri_row[col] = -1
        count = 0
        spared = 0
        # The farthest depth the band holds (Greene's hierarchical z, one level):
        # inf after the clear; recomputed only when a large triangle asks and
        # something was written since.
        band_far = np.inf
        band_far_stale = False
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
            hidden = False
            if (r1 - r0 + 1) * (c1 - c0 + 1) >= HIDDEN_TEST_PIXELS:
                if band_far_stale:
                    band_far = farthest_depth(depth, row_lo, min(row_hi, height - 1))
                    band_far_stale = False
                hidden = wholly_behind(z0, z1, z2, band_far)
            band_far_stale = band_far_stale or not hidden
            # Stepping one pixel right changes E_k by -dy_k * 256: exact in int64.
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
                count += max(hi + 1 - lo, 0)
                if hidden:
                    spared += max(hi + 1 - lo, 0)
                    continue  # every depth test of the span would fail: counted, not run
                # The span through slices indexed from 0 (no wraparound of
                # negative indices): LLVM vectorizes the depth test.
                depth_span, tri_span = depth[row, lo:hi + 1], tri[row, lo:hi + 1]
                k0 = lo - c0
                for j in range(hi + 1 - lo):
                    k = k0 + j
                    d = screen_depth(e0 + k * step0, e1 + k * step1, e2 + k * step2, z0, z1, z2, a)
                    if d < depth_span[j]:
                        depth_span[j] = d
                        tri_span[j] = t
        tests[band, 0] = count
        tests[band, 1] = spared
    return tests


@jit
def pixel_edges(x, y, t, col, row):
    """Edge functions E_0, E_1, E_2 of screen triangle `t` at the centre of pixel (col, row)."""
    px = col * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    py = row * SUBPIXEL_SCALE + PIXEL_CENTER_FIXED
    e0 = edge_function(x[t, 1], y[t, 1], x[t, 2], y[t, 2], px, py)
    e1 = edge_function(x[t, 2], y[t, 2], x[t, 0], y[t, 0], px, py)
    e2 = edge_function(x[t, 0], y[t, 0], x[t, 1], y[t, 1], px, py)
    return e0, e1, e2


@jit
def source_barycentrics(e0, e1, e2, inv_w, corner_bary, t):
    """Perspective-correct barycentrics with respect to the source
    (unclipped) triangle of screen triangle `t`, from its edge functions."""
    w0, w1, w2 = perspective_weights(e0, e1, e2, inv_w[t, 0], inv_w[t, 1], inv_w[t, 2])
    b0 = mix3(w0, w1, w2, corner_bary[t, 0, 0], corner_bary[t, 1, 0], corner_bary[t, 2, 0])
    b1 = mix3(w0, w1, w2, corner_bary[t, 0, 1], corner_bary[t, 1, 1], corner_bary[t, 2, 1])
    b2 = mix3(w0, w1, w2, corner_bary[t, 0, 2], corner_bary[t, 1, 2], corner_bary[t, 2, 2])
    return b0, b1, b2


@jit
def run_end(ids, row, col):
    """End (exclusive) of the run of pixels from (col, row) rightward that
    show the same screen triangle: one triangle's data is loaded per run."""
    line = ids[row]
    width = line.shape[0]
    t = line[col]
    end = col + 1
    # Eight ids at a time while all are t (each xor t is 0), then one at a
    # time: the scan reads every id of a frame, and one compare and branch
    # per id measured about 0.85 ns.
    while end + 8 <= width and ((line[end] ^ t) | (line[end + 1] ^ t) | (line[end + 2] ^ t) | (line[end + 3] ^ t)
                                | (line[end + 4] ^ t) | (line[end + 5] ^ t) | (line[end + 6] ^ t)
                                | (line[end + 7] ^ t)) == 0:
        end += 8
    while end < width and line[end] == t:
        end += 1
    return end


@jit
def next_covered(ids, row, col):
    """The first column from `col` on whose id is not negative (covered), or
    the width: eight ids at a time while all are negative (their `and` is),
    as `run_end`."""
    line = ids[row]
    width = line.shape[0]
    while col + 8 <= width and (line[col] & line[col + 1] & line[col + 2] & line[col + 3] & line[col + 4]
                                & line[col + 5] & line[col + 6] & line[col + 7]) < 0:
        col += 8
    while col < width and line[col] < 0:
        col += 1
    return col


@jit
def run_geometry(x, y, z, area, inv_w, corner_bary, t, col, row):
    """Everything the resolve needs of screen triangle `t` along a run of a
    row starting at (col, row): edge functions there and their exact integer
    steps per pixel to the right (E_k(col + k) = E_k(col) + k step_k, the
    same int64 values as evaluating each pixel), depths, 1 / w and corner
    barycentrics. Consumed by `run_weights` and `run_depth` (and their
    float forms, `run_in_float`)."""
    e0, e1, e2 = pixel_edges(x, y, t, col, row)
    step0 = -(y[t, 2] - y[t, 1]) * SUBPIXEL_SCALE
    step1 = -(y[t, 0] - y[t, 2]) * SUBPIXEL_SCALE
    step2 = -(y[t, 1] - y[t, 0]) * SUBPIXEL_SCALE
    c = corner_bary
    return (e0, e1, e2, step0, step1, step2, z[t, 0], z[t, 1], z[t, 2], area[t],
            inv_w[t, 0], inv_w[t, 1], inv_w[t, 2],
            c[t, 0, 0], c[t, 1, 0], c[t, 2, 0], c[t, 0, 1], c[t, 1, 1], c[t, 2, 1], c[t, 0, 2], c[t, 1, 2], c[t, 2, 2])


@jit
def run_in_float(g, n):
    """Do the edge functions of a run's (`run_geometry`) n pixels all step
    exactly in float64 (`steps_in_float`)? (exact, the same tuple with its
    edges and steps as float64): the form `run_weights_stepped` and its kin
    take, to be used only where `exact`."""
    exact = (steps_in_float(g[0], g[3], n) and steps_in_float(g[1], g[4], n)
             and steps_in_float(g[2], g[5], n))
    return exact, (np.float64(g[0]), np.float64(g[1]), np.float64(g[2]), np.float64(g[3]), np.float64(g[4]),
                   np.float64(g[5])) + g[6:]


@jit
def run_depth(g, k):
    """Window depth at pixel k of a run (`run_geometry`, or its float form
    with a float64 k: the same values): bit for bit `resolve_pixel`'s."""
    e0 = g[0] + k * g[3]
    e1 = g[1] + k * g[4]
    e2 = g[2] + k * g[5]
    return screen_depth(e0, e1, e2, g[6], g[7], g[8], g[9])


@jit
def run_depth_stepped(f, k):
    """`run_depth` on the float form of the run (`run_in_float`)."""
    return run_depth(f, stepped_index(k))


@jit
def run_weights_stepped(f, k):
    """`run_weights` on the float form of the run (`run_in_float`)."""
    return run_weights(f, stepped_index(k))


@jit
def run_weights(g, k):
    """Source barycentrics at pixel k of a run (`run_geometry`, or its float
    form): bit for bit `resolve_pixel`'s, without the depth, which a resolve
    whose fill kept it does not compute (a division per pixel less)."""
    e0 = g[0] + k * g[3]
    e1 = g[1] + k * g[4]
    e2 = g[2] + k * g[5]
    w0, w1, w2 = perspective_weights(e0, e1, e2, g[10], g[11], g[12])
    b0 = mix3(w0, w1, w2, g[13], g[14], g[15])
    b1 = mix3(w0, w1, w2, g[16], g[17], g[18])
    b2 = mix3(w0, w1, w2, g[19], g[20], g[21])
    return b0, b1, b2


@jit
def resolve_pixel(x, y, z, area, inv_w, corner_bary, t, col, row):
    """Window depth and source barycentrics of screen triangle `t` at the
    centre of pixel (col, row): the deferred resolve of one pixel."""
    e0, e1, e2 = pixel_edges(x, y, t, col, row)
    d = screen_depth(e0, e1, e2, z[t, 0], z[t, 1], z[t, 2], area[t])
    b0, b1, b2 = source_barycentrics(e0, e1, e2, inv_w, corner_bary, t)
    return d, b0, b1, b2


@jit(parallel=True)
def resolve_fragments(x, y, z, area, inv_w, corner_bary, source, tri, triangle_out, depth_out, bary_out, front, front_out):
    """Deferred resolve: depth and barycentrics only for the triangle each pixel kept
    (and its facing, `front_out`, from the per-triangle `front`).

    `tri` holds screen-triangle ids; the outputs speak of packed (source)
    triangles and barycentrics with respect to their unclipped vertices.
    Every pixel is written (empty ones too), so the outputs may be
    uninitialized, and `triangle_out` may be `tri` itself (each pixel reads
    its id before writing it): no separate clearing pass over the frame."""
    height, width = tri.shape
    for row in numba.prange(height):
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                triangle_out[row, col] = -1
                depth_out[row, col] = np.inf
                bary_out[row, col, 0] = 0.0
                bary_out[row, col, 1] = 0.0
                bary_out[row, col, 2] = 0.0
                front_out[row, col] = True
                continue
            d, b0, b1, b2 = resolve_pixel(x, y, z, area, inv_w, corner_bary, t, col, row)
            depth_out[row, col] = d
            bary_out[row, col, 0] = b0
            bary_out[row, col, 1] = b1
            bary_out[row, col, 2] = b2
            triangle_out[row, col] = source[t]
            front_out[row, col] = front[t]
