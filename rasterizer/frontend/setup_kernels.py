"""Numba drivers of the geometry front end: transform, clip, set up.

The NumPy backend runs these steps as whole-array passes
(`geometry.clipping.clip_triangles`, then `frontend.setup.setup_triangles`),
one (T, 3, ...) array per step. Here they are two passes with nothing per
corner kept in between:

1. `project_vertices`, per vertex in parallel: clip coordinates, the
   outcode against the clip planes, and for vertices inside every plane the
   divide, viewport map and snap. A vertex is shared by about six
   triangles, so this is where the floating-point work happens, once.
2. `count_screen_triangles`, per triangle: which triangles have all three
   corners inside (kept unless culled or covering no pixel centre); the rare
   straddling ones are clipped (`geometry.clipping.clip_polygon`) and fanned,
   serially, into a side buffer. A prefix sum over per-triangle output counts
   places every output triangle where the NumPy backend puts it (submission
   order, clipped pieces in fan order); the caller allocates the rows, then
   `write_screen_triangles`, a parallel pass, gathers the kept triangles'
   snapped corners, orients and bounds them, and copies the clipped pieces.

The leaf math (plane distances, polygon clipping, viewport, snapping, fill
rule, pixel ranges) is the NumPy backend's own, so both give the same bits
(a property test compares them). Parallel loops write disjoint rows.
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.geometry.clipping import MAX_POLYGON, N_PLANES, NON_FINITE, clip_polygon, plane_distance
from rasterizer.jit import jit
from rasterizer.frontend.screen_math import pixel_range, snap, top_left_bias, viewport

#: `count_screen_triangles` status of a source triangle.
DROPPED, KEPT, STRADDLING = 0, 1, 2


@jit(parallel=True)
def project_vertices(clip_from_world, positions, guard, width, height, clip, outcode, sx, sy, sz, inv_w):
    """Clip coordinates, outcodes and, for vertices inside every plane, snapped
    screen x, y, window depth and 1 / w (outputs preallocated, one row per vertex).

    The matrix product is written out per row as `transforms.apply_homogeneous`."""
    m = clip_from_world
    for v in numba.prange(positions.shape[0]):
        x, y, z = positions[v, 0], positions[v, 1], positions[v, 2]
        for r in range(4):
            clip[v, r] = x * m[r, 0] + y * m[r, 1] + z * m[r, 2] + m[r, 3]
        cx, cy, cz, cw = clip[v, 0], clip[v, 1], clip[v, 2], clip[v, 3]
        code = 0
        if not (np.isfinite(cx) and np.isfinite(cy) and np.isfinite(cz) and np.isfinite(cw)):
            code = NON_FINITE
        else:
            for k in range(N_PLANES):
                if plane_distance(k, cx, cy, cz, cw, guard) < 0:
                    code |= 1 << k
        outcode[v] = code
        if code == 0:
            px, py, pz, iw = viewport(cx, cy, cz, cw, width, height)
            sx[v], sy[v], sz[v], inv_w[v] = snap(px), snap(py), pz, iw
        else:
            sx[v], sy[v], sz[v], inv_w[v] = 0, 0, 0.0, 0.0


@jit
def orient_and_bound(x0, y0, x1, y1, x2, y2, cull, width, height):
    """Setup decisions of one snapped triangle: (kept, swap corners 1 and 2,
    front, |doubled area|, bbox x0, x1, y0, y1), as `setup_snapped`."""
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    front = area < 0  # counter-clockwise in NDC: the y flip made it negative
    c0, c1 = pixel_range(min(x0, min(x1, x2)), max(x0, max(x1, x2)), width)
    r0, r1 = pixel_range(min(y0, min(y1, y2)), max(y0, max(y1, y2)), height)
    kept = area != 0 and (front or not cull) and c0 <= c1 and r0 <= r1
    return kept, area < 0, front, abs(area), c0, c1, r0, r1


@jit
def _write(o, x0, y0, z0, w0, x1, y1, z1, w1, x2, y2, z2, w2, corner_bary, source, cull, width, height,
           x, y, z, iw, area, bias, bbox, bary, src, front):
    """Write one kept triangle (corners in input order) to output row `o`,
    oriented as `setup_snapped` orients it."""
    kept, swap, is_front, a, c0, c1, r0, r1 = orient_and_bound(x0, y0, x1, y1, x2, y2, cull, width, height)
    j1, j2 = 1, 2
    if swap:  # clockwise on screen: corners 0, 2, 1
        x1, y1, z1, w1, x2, y2, z2, w2 = x2, y2, z2, w2, x1, y1, z1, w1
        j1, j2 = 2, 1
    x[o, 0], x[o, 1], x[o, 2] = x0, x1, x2
    y[o, 0], y[o, 1], y[o, 2] = y0, y1, y2
    z[o, 0], z[o, 1], z[o, 2] = z0, z1, z2
    iw[o, 0], iw[o, 1], iw[o, 2] = w0, w1, w2
    for c in range(3):
        bary[o, 0, c] = corner_bary[0, c]
        bary[o, 1, c] = corner_bary[j1, c]
        bary[o, 2, c] = corner_bary[j2, c]
    bias[o, 0] = top_left_bias(x1, y1, x2, y2)
    bias[o, 1] = top_left_bias(x2, y2, x0, y0)
    bias[o, 2] = top_left_bias(x0, y0, x1, y1)
    area[o] = a
    bbox[o, 0], bbox[o, 1], bbox[o, 2], bbox[o, 3] = c0, c1, r0, r1
    src[o] = source
    front[o] = is_front


@jit
def _screen_arrays(n):
    """Uninitialized arrays for n screen triangles, in `ScreenTriangles` field order."""
    return (np.empty((n, 3), np.int64), np.empty((n, 3), np.int64), np.empty((n, 3)), np.empty((n, 3)),
            np.empty(n, np.int64), np.empty((n, 3), np.int64), np.empty((n, 4), np.int64), np.empty((n, 3, 3)),
            np.empty(n, np.int64), np.empty(n, np.bool_))


@jit(parallel=True)
def _classify(triangles, outcode, sx, sy, cull, width, height, status):
    """Per triangle: KEPT (all corners inside, and it covers a pixel centre
    once oriented and culled), DROPPED, or STRADDLING a clip plane."""
    for t in numba.prange(triangles.shape[0]):
        a, b, c = triangles[t, 0], triangles[t, 1], triangles[t, 2]
        ca, cb, cc = outcode[a], outcode[b], outcode[c]
        if (ca | cb | cc) == 0:
            kept = orient_and_bound(sx[a], sy[a], sx[b], sy[b], sx[c], sy[c], cull[t], width, height)[0]
            status[t] = KEPT if kept else DROPPED
        elif (ca & cb & cc) != 0 or ((ca | cb | cc) & NON_FINITE) != 0:
            status[t] = DROPPED
        else:
            status[t] = STRADDLING


@jit
def _clip_straddlers(ids, triangles, clip, cull, guard, width, height):
    """Clip, fan and set up the straddling triangles `ids` (serially: they are
    few). Returns the pieces as arrays plus, per straddler, its first piece
    and its number of kept pieces."""
    x, y, z, iw, area, bias, bbox, bary, src, front = _screen_arrays(len(ids) * (MAX_POLYGON - 2))
    first = np.empty(len(ids), np.int64)
    count = np.zeros(len(ids), np.int64)
    corners = np.empty((3, 4))
    poly, tmp_poly = np.empty((MAX_POLYGON, 4)), np.empty((MAX_POLYGON, 4))
    pbary, tmp_bary = np.empty((MAX_POLYGON, 3)), np.empty((MAX_POLYGON, 3))
    xs, ys = np.empty(3, np.int64), np.empty(3, np.int64)
    zs, ws = np.empty(3), np.empty(3)
    fan_bary = np.empty((3, 3))
    o = 0
    for s in range(len(ids)):
        t = ids[s]
        for k in range(3):
            for c in range(4):
                corners[k, c] = clip[triangles[t, k], c]
        n = clip_polygon(corners, guard, poly, pbary, tmp_poly, tmp_bary)
        first[s] = o
        for f in range(1, n - 1):
            for k in range(3):
                p = 0 if k == 0 else f + k - 1  # the fan (0, f, f + 1)
                px, py, pz, pw = viewport(poly[p, 0], poly[p, 1], poly[p, 2], poly[p, 3], width, height)
                xs[k], ys[k], zs[k], ws[k] = snap(px), snap(py), pz, pw
                for c in range(3):
                    fan_bary[k, c] = pbary[p, c]
            if orient_and_bound(xs[0], ys[0], xs[1], ys[1], xs[2], ys[2], cull[t], width, height)[0]:
                _write(o, xs[0], ys[0], zs[0], ws[0], xs[1], ys[1], zs[1], ws[1], xs[2], ys[2], zs[2], ws[2], fan_bary,
                       t, cull[t], width, height, x, y, z, iw, area, bias, bbox, bary, src, front)
                o += 1
                count[s] += 1
    return x, y, z, iw, area, bias, bbox, bary, src, front, first, count


@jit(parallel=True)
def count_screen_triangles(triangles, outcode, clip, sx, sy, cull, guard, width, height):
    """The first half of the per-triangle setup: each packed triangle's
    status (`_classify`), the straddlers clipped (`_clip_straddlers`), and
    the output rows as a prefix sum of per-triangle counts, in submission
    order: (status, offset (T + 1,), straddler_of (T,), clipped). The
    caller allocates offset[T] rows (`screen_array_shapes`) for
    `write_screen_triangles`: from the frame buffer pool, which a 1M-triangle
    frame's 241 MB of screen triangles would otherwise take fresh, page by
    page, and give back to the system after it."""
    n = triangles.shape[0]
    status = np.empty(n, np.int8)
    _classify(triangles, outcode, sx, sy, cull, width, height, status)
    straddlers = np.flatnonzero(status == STRADDLING)
    clipped = _clip_straddlers(straddlers, triangles, clip, cull, guard, width, height)
    ccount = clipped[11]
    offset = np.empty(n + 1, np.int64)
    offset[0] = 0
    s = 0
    for t in range(n):
        if status[t] == STRADDLING:
            offset[t + 1] = offset[t] + ccount[s]
            s += 1
        else:
            offset[t + 1] = offset[t] + (status[t] == KEPT)
    # Which straddler each straddling triangle is (for the parallel copy).
    straddler_of = np.full(n, -1, np.int64)
    for i in range(len(straddlers)):
        straddler_of[straddlers[i]] = i
    return status, offset, straddler_of, clipped


@jit(parallel=True)
def write_screen_triangles(triangles, sx, sy, sz, inv_w, cull, width, height, status, offset, straddler_of, clipped,
                           out):
    """The second half: screen triangles (the fields of
    `frontend.setup.ScreenTriangles`, in that order, `out`: uninitialized,
    every row is written) of packed triangles over `project_vertices`'
    output, as `count_screen_triangles` planned them."""
    cx, cy, cz, cw, carea, cbias, cbbox, cbary, csrc, cfront, cfirst, ccount = clipped
    x, y, z, iw, area, bias, bbox, bary, src, front = out
    eye = np.eye(3)
    for t in numba.prange(triangles.shape[0]):
        o = offset[t]
        if status[t] == KEPT:
            a, b, c = triangles[t, 0], triangles[t, 1], triangles[t, 2]
            _write(o, sx[a], sy[a], sz[a], inv_w[a], sx[b], sy[b], sz[b], inv_w[b], sx[c], sy[c], sz[c], inv_w[c], eye,
                   t, cull[t], width, height, x, y, z, iw, area, bias, bbox, bary, src, front)
        elif status[t] == STRADDLING:
            i = straddler_of[t]
            for p in range(ccount[i]):
                q = cfirst[i] + p
                for k in range(3):
                    x[o + p, k], y[o + p, k], z[o + p, k], iw[o + p, k] = cx[q, k], cy[q, k], cz[q, k], cw[q, k]
                    bias[o + p, k] = cbias[q, k]
                    for c in range(3):
                        bary[o + p, k, c] = cbary[q, k, c]
                for c in range(4):
                    bbox[o + p, c] = cbbox[q, c]
                area[o + p], src[o + p], front[o + p] = carea[q], csrc[q], cfront[q]


def screen_array_shapes(n):
    """(shape, dtype) of each array of n screen triangles, in `ScreenTriangles`
    field order (as `_screen_arrays` makes them)."""
    return (((n, 3), np.int64), ((n, 3), np.int64), ((n, 3), np.float64), ((n, 3), np.float64), ((n,), np.int64),
            ((n, 3), np.int64), ((n, 4), np.int64), ((n, 3, 3), np.float64), ((n,), np.int64), ((n,), np.bool_))
