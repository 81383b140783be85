"""Numba drivers of shading: per pixel (Phong shading), per vertex or face
(Gouraud, flat) and the per-pixel interpolation of their colours.

Two entries per mode: on resolved `Fragments` (barycentrics per pixel; the
A-buffer's layers and the normal AOV need them), and `resolve_shade_*`,
which resolve each pixel from the fill's screen-triangle ids and shade it
in the same pass (the z-buffer and scanline paths): no (H, W, 3) buffer is
written and read back, and depth and face ids come out of the same pass.

Rows run in parallel; each pixel is written by one thread. The lighting
arithmetic is `shading.illumination.illuminate` and the two-sided choice
`illumination.facing`, shared with NumPy; the fused Phong pass and the
per-vertex / per-face lighting run it in batches (`light_batch`, then
`shading.lighting_kernels.light_points`: vectorized passes, the same bits), the
unfused Phong pass one pixel at a time (`phong_pixel`). The lighting
drivers take the
plan's `variant` bits as a compile-time literal (`numba.literally`): one
cached compilation per variant a scene uses, with the terms it switches
off compiled out (`shading.variants`).
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.jit import jit
from rasterizer.shading.lighting_kernels import CHUNK, N_SCRATCH, light_points
from rasterizer.visibility.raster_kernels import mix3, pixel_edges, run_end, run_geometry, run_pixel
from rasterizer.visibility.edges import screen_depth
from rasterizer.shading.illumination import facing, illuminate

#: The float type per-pixel lighting runs in, and its float32 twins' value.
SHADING_FLOAT = np.float64
FLOAT32_VALUES = {"SHADING_FLOAT": np.float32}


@jit(parallel=True)
def light_points_in_parallel(p, n, material, mats, lights, ga, env, out, variant):
    """Radiance at each of N points (vertices for Gouraud, face centroids for
    flat): `illuminate` of each, computed in batches of `lighting.CHUNK`
    points (`light_batch`), the batches in parallel."""
    numba.literally(variant)
    count = p.shape[0]
    for c in numba.prange((count + CHUNK - 1) // CHUNK):
        batch, group, scratch, index, rows_m, picked = batch_buffers()
        start = c * CHUNK
        size = min(CHUNK, count - start)
        for k in range(size):
            i = start + k
            batch[B_PX, k], batch[B_PY, k], batch[B_PZ, k] = p[i, 0], p[i, 1], p[i, 2]
            batch[B_NX, k], batch[B_NY, k], batch[B_NZ, k] = n[i, 0], n[i, 1], n[i, 2]
            index[k] = i
            rows_m[k] = material[i]
        light_batch(size, batch, group, scratch, index, rows_m, picked, mats, lights, ga, env, variant, out)


@jit
def phong_pixel(w0, w1, w2, t, front, triangles, p, n, tri_material, tri_back, mats, lights, ga, env, variant):
    """Phong shading of one pixel of packed triangle `t` at barycentrics
    (w0, w1, w2): position and normal interpolated, lit (a back face of a
    two-sided triangle with the negated normal and its back material)."""
    i0, i1, i2 = triangles[t, 0], triangles[t, 1], triangles[t, 2]
    sign, m = facing(front, tri_material[t], tri_back[t])
    return phong_lit(w0, w1, w2, p[i0, 0], p[i0, 1], p[i0, 2], p[i1, 0], p[i1, 1], p[i1, 2], p[i2, 0], p[i2, 1],
                     p[i2, 2], n[i0, 0], n[i0, 1], n[i0, 2], n[i1, 0], n[i1, 1], n[i1, 2], n[i2, 0], n[i2, 1], n[i2, 2],
                     sign, m, mats, lights, ga, env, variant)


@jit
def phong_lit(w0, w1, w2, p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z, n0x, n0y, n0z, n1x, n1y, n1z, n2x, n2y, n2z,
              sign, m, mats, lights, ga, env, variant):
    """Interpolate the corners' view-space position and normal, light it."""
    px, py, pz, nx, ny, nz = surface_point(w0, w1, w2, p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z, n0x, n0y, n0z,
                                           n1x, n1y, n1z, n2x, n2y, n2z, sign)
    return illuminate(px, py, pz, nx, ny, nz, mats, m, lights, ga[0], ga[1], ga[2], env, variant)


@jit
def surface_point(w0, w1, w2, p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z, n0x, n0y, n0z, n1x, n1y, n1z, n2x, n2y,
                  n2z, sign):
    """The view-space position and signed (not yet unit) normal at
    barycentrics (w0, w1, w2) of a triangle's corners. The barycentrics
    come from the resolve in float64; lighting starts here, in
    SHADING_FLOAT (np.float32 in the float32 twins, `shading.float32`)."""
    w0, w1, w2 = SHADING_FLOAT(w0), SHADING_FLOAT(w1), SHADING_FLOAT(w2)
    return (mix3(w0, w1, w2, p0x, p1x, p2x), mix3(w0, w1, w2, p0y, p1y, p2y), mix3(w0, w1, w2, p0z, p1z, p2z),
            mix3(w0, w1, w2, n0x, n1x, n2x) * sign, mix3(w0, w1, w2, n0y, n1y, n2y) * sign,
            mix3(w0, w1, w2, n0z, n1z, n2z) * sign)


@jit
def gouraud_pixel(w0, w1, w2, t, front, triangles, tri_back, vertex_rgb, vertex_rgb_back):
    """The interpolated vertex colour (the back colours where a two-sided
    triangle shows its back)."""
    sign, _ = facing(front, 0, tri_back[t])
    rgb = vertex_rgb_back if sign < 0 else vertex_rgb
    i0, i1, i2 = triangles[t, 0], triangles[t, 1], triangles[t, 2]
    r = mix3(w0, w1, w2, rgb[i0, 0], rgb[i1, 0], rgb[i2, 0])
    g = mix3(w0, w1, w2, rgb[i0, 1], rgb[i1, 1], rgb[i2, 1])
    b = mix3(w0, w1, w2, rgb[i0, 2], rgb[i1, 2], rgb[i2, 2])
    return r, g, b


@jit(parallel=True)
def shade_pixels_phong(tri, front, bary, triangles, p, n, tri_material, tri_back, mats, lights, ga, env, background,
                       out, variant):
    """Phong shading of resolved fragments."""
    numba.literally(variant)
    height, width = tri.shape
    for row in numba.prange(height):
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                out[row, col, 0] = background[0]
                out[row, col, 1] = background[1]
                out[row, col, 2] = background[2]
                continue
            r, g, b = phong_pixel(bary[row, col, 0], bary[row, col, 1], bary[row, col, 2], t, front[row, col],
                                  triangles, p, n, tri_material, tri_back, mats, lights, ga, env, variant)
            out[row, col, 0] = r
            out[row, col, 1] = g
            out[row, col, 2] = b


@jit
def _empty_pixel(row, col, background, rgb, depth, face):
    rgb[row, col, 0] = background[0]
    rgb[row, col, 1] = background[1]
    rgb[row, col, 2] = background[2]
    depth[row, col] = np.inf
    face[row, col] = -1


@jit
def next_run(ids, row, col, background, rgb, depth, face):
    """From `col` on, write the empty pixels of the row (background, inf, -1)
    and return (start, end) of the next run of one screen triangle, or
    (width, width) at the end of the row."""
    width = ids.shape[1]
    while col < width and ids[row, col] < 0:
        _empty_pixel(row, col, background, rgb, depth, face)
        col += 1
    if col == width:
        return col, col
    return col, run_end(ids, row, col)


# The batch of one row's pixels handed to `lighting.light_points`: view-space
# position and signed normal per pixel, and the radiance coming back.
B_PX, B_PY, B_PZ, B_NX, B_NY, B_NZ, B_R, B_G, B_B = range(9)
BATCH_ROWS = 9


@jit(parallel=True)
def resolve_shade_phong(ids, x, y, z, area, inv_w, corner_bary, source, screen_front, triangles, triangle_face, p, n,
                        tri_material, tri_back, mats, lights, ga, env, background, depth_known, rgb, depth, face,
                        variant):
    """Resolve and Phong-shade each pixel (screen-triangle `ids` from the
    fill): radiance, window depth and face id, written for every pixel, with
    no (H, W, 3) barycentric buffer in between. The same values as
    `raster.resolve_fragments` then `shade_pixels_phong`, bit for bit.

    Each row is walked in runs of one triangle (its data loaded once per
    run); each covered pixel's interpolated position and normal go into a
    batch of up to `lighting.CHUNK` pixels, lit together by
    `lighting.light_points` (vectorized passes) when the batch is full and
    at the end of the row. `depth_known`: `depth` already holds the fill's
    depths (the z-buffer's, the same values the resolve computes)."""
    numba.literally(variant)
    height, width = ids.shape
    for row in numba.prange(height):
        batch, group, scratch, cols, rows_m, picked = batch_buffers()
        out = rgb[row]
        count = 0
        col, end = next_run(ids, row, 0, background, rgb, depth, face)
        while col < width:
            t = ids[row, col]
            g = run_geometry(x, y, z, area, inv_w, corner_bary, t, col, row)
            s = source[t]
            i0, i1, i2 = triangles[s, 0], triangles[s, 1], triangles[s, 2]
            p0x, p0y, p0z, p1x, p1y, p1z = p[i0, 0], p[i0, 1], p[i0, 2], p[i1, 0], p[i1, 1], p[i1, 2]
            p2x, p2y, p2z = p[i2, 0], p[i2, 1], p[i2, 2]
            n0x, n0y, n0z, n1x, n1y, n1z = n[i0, 0], n[i0, 1], n[i0, 2], n[i1, 0], n[i1, 1], n[i1, 2]
            n2x, n2y, n2z = n[i2, 0], n[i2, 1], n[i2, 2]
            sign, m = facing(screen_front[t], tri_material[s], tri_back[s])
            f = triangle_face[s]
            for c in range(col, end):
                d, b0, b1, b2 = run_pixel(g, c - col)
                if not depth_known:
                    depth[row, c] = d
                face[row, c] = f
                (batch[B_PX, count], batch[B_PY, count], batch[B_PZ, count], batch[B_NX, count], batch[B_NY, count],
                 batch[B_NZ, count]) = surface_point(b0, b1, b2, p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z, n0x, n0y,
                                                     n0z, n1x, n1y, n1z, n2x, n2y, n2z, sign)
                cols[count] = c
                rows_m[count] = m
                count += 1
                if count == CHUNK:
                    light_batch(count, batch, group, scratch, cols, rows_m, picked, mats, lights, ga, env, variant,
                                out)
                    count = 0
            col, end = next_run(ids, row, end, background, rgb, depth, face)
        if count > 0:
            light_batch(count, batch, group, scratch, cols, rows_m, picked, mats, lights, ga, env, variant, out)


@jit
def batch_buffers():
    """One thread's batch: points and radiance (`B_*` rows), a second one for
    gathering one material's points, the lighting scratch, and per point its
    destination, material row and a gather index."""
    return (np.empty((BATCH_ROWS, CHUNK), dtype=SHADING_FLOAT), np.empty((BATCH_ROWS, CHUNK), dtype=SHADING_FLOAT),
            np.empty((N_SCRATCH, CHUNK), dtype=SHADING_FLOAT), np.empty(CHUNK, dtype=np.int64),
            np.empty(CHUNK, dtype=np.int64), np.empty(CHUNK, dtype=np.int64))


@jit
def light_batch(count, batch, group, scratch, dest, rows_m, picked, mats, lights, ga, env, variant, out):
    """Light the batch's points and write their radiance to out[dest[k]]
    (out: (N, 3)): all at once when they share one material row (the
    common case), else one material at a time, gathered into `group`.
    `rows_m` is used up."""
    m0 = rows_m[0]
    uniform = True
    for k in range(count):
        if rows_m[k] != m0:
            uniform = False
            break
    if uniform:
        light_points(count, batch[B_PX], batch[B_PY], batch[B_PZ], batch[B_NX], batch[B_NY], batch[B_NZ], mats, m0,
                     lights, ga, env, variant, batch[B_R], batch[B_G], batch[B_B], scratch)
        for k in range(count):
            i = dest[k]
            out[i, 0] = batch[B_R, k]
            out[i, 1] = batch[B_G, k]
            out[i, 2] = batch[B_B, k]
        return
    left = count
    while left > 0:
        m = -1
        taken = 0
        for k in range(count):
            if rows_m[k] >= 0 and (m < 0 or rows_m[k] == m):
                m = rows_m[k]
                for q in range(B_NZ + 1):
                    group[q, taken] = batch[q, k]
                picked[taken] = k
                rows_m[k] = -1
                taken += 1
        light_points(taken, group[B_PX], group[B_PY], group[B_PZ], group[B_NX], group[B_NY], group[B_NZ], mats, m,
                     lights, ga, env, variant, group[B_R], group[B_G], group[B_B], scratch)
        for j in range(taken):
            i = dest[picked[j]]
            out[i, 0] = group[B_R, j]
            out[i, 1] = group[B_G, j]
            out[i, 2] = group[B_B, j]
        left -= taken


@jit(parallel=True)
def resolve_shade_gouraud(ids, x, y, z, area, inv_w, corner_bary, source, screen_front, triangles, triangle_face,
                          tri_back, vertex_rgb, vertex_rgb_back, background, depth_known, rgb, depth, face):
    """Resolve and interpolate vertex colours in one pass (Gouraud shading),
    in runs of one triangle along each row as `resolve_shade_phong`."""
    height, width = ids.shape
    for row in numba.prange(height):
        col, end = next_run(ids, row, 0, background, rgb, depth, face)
        while col < width:
            t = ids[row, col]
            g = run_geometry(x, y, z, area, inv_w, corner_bary, t, col, row)
            s = source[t]
            sign, _ = facing(screen_front[t], 0, tri_back[s])
            colours = vertex_rgb_back if sign < 0 else vertex_rgb
            i0, i1, i2 = triangles[s, 0], triangles[s, 1], triangles[s, 2]
            r0, g0, b0 = colours[i0, 0], colours[i0, 1], colours[i0, 2]
            r1, g1, b1 = colours[i1, 0], colours[i1, 1], colours[i1, 2]
            r2, g2, b2 = colours[i2, 0], colours[i2, 1], colours[i2, 2]
            f = triangle_face[s]
            for c in range(col, end):
                d, w0, w1, w2 = run_pixel(g, c - col)
                if not depth_known:
                    depth[row, c] = d
                rgb[row, c, 0] = mix3(w0, w1, w2, r0, r1, r2)
                rgb[row, c, 1] = mix3(w0, w1, w2, g0, g1, g2)
                rgb[row, c, 2] = mix3(w0, w1, w2, b0, b1, b2)
                face[row, c] = f
            col, end = next_run(ids, row, end, background, rgb, depth, face)


@jit(parallel=True)
def resolve_shade_flat(ids, x, y, z, area, inv_w, corner_bary, source, screen_front, triangle_face, tri_back, face_rgb,
                       face_rgb_back, background, depth_known, rgb, depth, face):
    """Resolve and look up face colours in one pass (flat shading)."""
    height, width = ids.shape
    for row in numba.prange(height):
        for col in range(width):
            t = ids[row, col]
            if t < 0:
                _empty_pixel(row, col, background, rgb, depth, face)
                continue
            if not depth_known:
                e0, e1, e2 = pixel_edges(x, y, t, col, row)
                depth[row, col] = screen_depth(e0, e1, e2, z[t, 0], z[t, 1], z[t, 2], area[t])
            s = source[t]
            sign, _ = facing(screen_front[t], 0, tri_back[s])
            f = triangle_face[s]
            for c in range(3):
                rgb[row, col, c] = face_rgb_back[f, c] if sign < 0 else face_rgb[f, c]
            face[row, col] = f


@jit(parallel=True)
def interpolate_vertex_colors(tri, front, bary, triangles, tri_back, vertex_rgb, vertex_rgb_back, background, out):
    """Gouraud shading of resolved fragments: vertex colours interpolated
    (perspective-correct), the back colours where a two-sided triangle shows
    its back."""
    height, width = tri.shape
    for row in numba.prange(height):
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                for c in range(3):
                    out[row, col, c] = background[c]
                continue
            r, g, b = gouraud_pixel(bary[row, col, 0], bary[row, col, 1], bary[row, col, 2], t, front[row, col],
                                    triangles, tri_back, vertex_rgb, vertex_rgb_back)
            out[row, col, 0] = r
            out[row, col, 1] = g
            out[row, col, 2] = b


@jit(parallel=True)
def lookup_face_colors(tri, front, triangle_face, tri_back, face_rgb, face_rgb_back, background, out):
    """Flat shading: one colour per polygon (its back colour where a
    two-sided triangle shows its back)."""
    height, width = tri.shape
    for row in numba.prange(height):
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                for c in range(3):
                    out[row, col, c] = background[c]
                continue
            sign, _ = facing(front[row, col], 0, tri_back[t])
            f = triangle_face[t]
            for c in range(3):
                out[row, col, c] = face_rgb_back[f, c] if sign < 0 else face_rgb[f, c]
