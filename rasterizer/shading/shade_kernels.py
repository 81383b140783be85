"""Numba drivers of shading: per pixel (Phong shading), per vertex or face
(Gouraud, flat) and the per-pixel interpolation of their colours.

Two entries per mode: on resolved `Fragments` (barycentrics per pixel; the
A-buffer's layers and the normal AOV need them), and `resolve_shade_*`,
which resolve each pixel from the fill's screen-triangle ids and shade it
in the same pass (the z-buffer and scanline paths): no (H, W, 3) buffer is
written and read back, and depth and face ids come out of the same pass.

Rows run in parallel; each pixel is written by one thread. All lighting is
the batched formulation (`light_batch`, then
`shading.lighting_kernels.light_points`: vectorized passes over up to
`lighting_kernels.CHUNK` points of one material), fed with view-space
points gathered per row (Phong) or per vertex and face (Gouraud, flat);
the two-sided choice is `illumination.facing`, shared with NumPy. The
arguments travel in the bundles of `shading.bundles`. The lighting drivers
take the plan's `variant` bits as a run-time argument (`shading.variants`):
one cached compilation per kernel and precision serves every scene, and the
terms a variant switches off are skipped, never evaluated.
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.jit import jit
from rasterizer.shading import variants as vr
from rasterizer.shading.illumination import facing
from rasterizer.shading.lighting_kernels import (B_B, B_CB, B_CG, B_CR, B_G, B_KAR, B_NS, B_NX, B_NY, B_NZ, B_PX, B_PY,
                                                 B_PZ, B_R, BATCH_ROWS, CHUNK, N_SCRATCH, light_points)
from rasterizer.shading.surface_maps import modulate_surface
from rasterizer.shading.texture_sample import modulate_diffuse
from rasterizer.visibility.edges import mix3
from rasterizer.visibility.raster_kernels import (next_covered, run_depth, run_depth_stepped, run_end, run_geometry,
                                                  run_in_float, run_weights, run_weights_stepped)

#: The float type lighting runs in, and its float32 twins' value.
SHADING_FLOAT = np.float64
FLOAT32_VALUES = {"SHADING_FLOAT": np.float32}


@jit(parallel=True)
def light_points_in_parallel(p, n, color, material, lighting, out, variant):
    """Radiance at each of N view-space points (vertices for Gouraud, face
    centroids for flat) with normals `n` and material rows `material`, in
    batches of `lighting_kernels.CHUNK` points (`light_batch`), the batches
    in parallel. `color` (N, 3): the points' kd factors, read with the
    VERTEX_COLOR bit only ((0, 3) without)."""
    count = p.shape[0]
    for c in numba.prange((count + CHUNK - 1) // CHUNK):
        batch, group, scratch, index, rows_m, picked = batch_buffers()
        start = c * CHUNK
        size = min(CHUNK, count - start)
        for k in range(size):
            i = start + k
            batch[B_PX, k], batch[B_PY, k], batch[B_PZ, k] = p[i, 0], p[i, 1], p[i, 2]
            batch[B_NX, k], batch[B_NY, k], batch[B_NZ, k] = n[i, 0], n[i, 1], n[i, 2]
            if variant & vr.VERTEX_COLOR:
                batch[B_CR, k], batch[B_CG, k], batch[B_CB, k] = color[i, 0], color[i, 1], color[i, 2]
            index[k] = i
            rows_m[k] = material[i]
        light_batch(size, batch, group, scratch, index, rows_m, picked, lighting, variant, out)


@jit
def corner_attributes(vertices, i0, i1, i2):
    """The view-space positions and normals of corners i0, i1, i2, loaded
    once per run of pixels of one triangle (`surface_point` reads them)."""
    p, n = vertices.position, vertices.normal
    return (p[i0, 0], p[i0, 1], p[i0, 2], p[i1, 0], p[i1, 1], p[i1, 2], p[i2, 0], p[i2, 1], p[i2, 2],
            n[i0, 0], n[i0, 1], n[i0, 2], n[i1, 0], n[i1, 1], n[i1, 2], n[i2, 0], n[i2, 1], n[i2, 2])


@jit
def surface_point(w0, w1, w2, a, sign, batch, k):
    """Batch slot k := the view-space position and signed (not yet unit)
    normal at barycentrics (w0, w1, w2) of a triangle whose corners are `a`
    (`corner_attributes`). The barycentrics come from the resolve in
    float64; lighting starts here, in SHADING_FLOAT (np.float32 in the
    float32 twins, `shading.float32`)."""
    w0, w1, w2 = SHADING_FLOAT(w0), SHADING_FLOAT(w1), SHADING_FLOAT(w2)
    (batch[B_PX, k], batch[B_PY, k], batch[B_PZ, k],
     batch[B_NX, k], batch[B_NY, k], batch[B_NZ, k]) = surface_values(w0, w1, w2, a, sign)


@jit
def surface_values(w0, w1, w2, a, sign):
    """`surface_point`'s position and signed normal at weights already in
    SHADING_FLOAT: (px, py, pz, nx, ny, nz)."""
    return (mix3(w0, w1, w2, a[0], a[3], a[6]), mix3(w0, w1, w2, a[1], a[4], a[7]),
            mix3(w0, w1, w2, a[2], a[5], a[8]), mix3(w0, w1, w2, a[9], a[12], a[15]) * sign,
            mix3(w0, w1, w2, a[10], a[13], a[16]) * sign, mix3(w0, w1, w2, a[11], a[14], a[17]) * sign)


@jit
def resolve_run_into_batch(run, k0, take, a, sign, f, depth_known, batch, count, weights, depth_run, face_run,
                           cols, rows_m, col, m):
    """Pixels k0 .. k0 + take - 1 of a run of one triangle (`run_geometry`),
    whose first is at column `col`, into batch slots count .. count + take - 1:
    window depth and face id out (`depth_run`, `face_run`: the pixels'
    slices), the source barycentrics into `weights` (float64, for the colour
    and map samplers after), the view-space point and signed normal
    (`surface_point`'s arithmetic), destination column and material row.
    Every loop runs over slices indexed from 0, so no index can wrap around
    and LLVM vectorizes them: the same operations on each pixel as resolving
    it alone (`raster_kernels.resolve_pixel`, `surface_point`), four pixels
    at a time."""
    w0s, w1s, w2s = weights[0, count:count + take], weights[1, count:count + take], weights[2, count:count + take]
    exact, stepped = run_in_float(run, k0 + take)
    if exact:
        for j in range(take):
            w0s[j], w1s[j], w2s[j] = run_weights_stepped(stepped, k0 + j)
    else:
        for j in range(take):
            w0s[j], w1s[j], w2s[j] = run_weights(run, k0 + j)
    if not depth_known:
        run_depths(run, exact, stepped, depth_run, k0)
    for j in range(take):
        face_run[j] = f
    px, py, pz = batch[B_PX, count:count + take], batch[B_PY, count:count + take], batch[B_PZ, count:count + take]
    nx, ny, nz = batch[B_NX, count:count + take], batch[B_NY, count:count + take], batch[B_NZ, count:count + take]
    for j in range(take):
        px[j], py[j], pz[j], nx[j], ny[j], nz[j] = surface_values(
            SHADING_FLOAT(w0s[j]), SHADING_FLOAT(w1s[j]), SHADING_FLOAT(w2s[j]), a, sign)
    dest, rows = cols[count:count + take], rows_m[count:count + take]
    for j in range(take):
        dest[j] = col + j
        rows[j] = m


@jit
def surface_color(w0, w1, w2, color, i0, i1, i2, batch, k):
    """Batch slot k's colour factor (rows B_CR .. B_CB): the vertex colours
    `color` of corners i0, i1, i2 at barycentrics (w0, w1, w2), the
    perspective-correct weights `surface_point` takes, in SHADING_FLOAT.
    Called only with the VERTEX_COLOR bit."""
    w0, w1, w2 = SHADING_FLOAT(w0), SHADING_FLOAT(w1), SHADING_FLOAT(w2)
    batch[B_CR, k] = mix3(w0, w1, w2, color[i0, 0], color[i1, 0], color[i2, 0])
    batch[B_CG, k] = mix3(w0, w1, w2, color[i0, 1], color[i1, 1], color[i2, 1])
    batch[B_CB, k] = mix3(w0, w1, w2, color[i0, 2], color[i1, 2], color[i2, 2])


@jit
def gouraud_pixel(w0, w1, w2, t, front, triangles, colours):
    """The interpolated vertex colour of packed triangle `t` (the back
    colours where a two-sided triangle shows its back)."""
    sign, _ = facing(front, 0, triangles.back_material[t])
    rgb = colours[1] if sign < 0 else colours[0]
    corners = triangles.corners
    i0, i1, i2 = corners[t, 0], corners[t, 1], corners[t, 2]
    r = mix3(w0, w1, w2, rgb[i0, 0], rgb[i1, 0], rgb[i2, 0])
    g = mix3(w0, w1, w2, rgb[i0, 1], rgb[i1, 1], rgb[i2, 1])
    b = mix3(w0, w1, w2, rgb[i0, 2], rgb[i1, 2], rgb[i2, 2])
    return r, g, b


@jit(parallel=True)
def shade_pixels_phong(tri, front, bary, triangles, vertices, lighting, background, out, variant):
    """Phong shading of resolved fragments: each row's covered pixels are
    gathered into batches and lit together, as in `resolve_shade_phong`."""
    height, width = tri.shape
    for row in numba.prange(height):
        batch, group, scratch, cols, rows_m, picked = batch_buffers()
        line = out[row]
        count = 0
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                _background_pixel(row, col, background, out)
                continue
            corners = triangles.corners
            sign, m = facing(front[row, col], triangles.material[t], triangles.back_material[t])
            a = corner_attributes(vertices, corners[t, 0], corners[t, 1], corners[t, 2])
            surface_point(bary[row, col, 0], bary[row, col, 1], bary[row, col, 2], a, sign, batch, count)
            if variant & vr.VERTEX_COLOR:
                surface_color(bary[row, col, 0], bary[row, col, 1], bary[row, col, 2], vertices.color,
                              corners[t, 0], corners[t, 1], corners[t, 2], batch, count)
            if variant & vr.TEXTURE:
                modulate_diffuse(bary[row, col, 0], bary[row, col, 1], bary[row, col, 2], t, corners[t, 0],
                                 corners[t, 1], corners[t, 2], m, vertices, batch, count)
            if variant & vr.SURFACE_MAPS:
                modulate_surface(bary[row, col, 0], bary[row, col, 1], bary[row, col, 2], t, corners[t, 0],
                                 corners[t, 1], corners[t, 2], m, sign, vertices, batch, count)
            cols[count] = col
            rows_m[count] = m
            count += 1
            if count == CHUNK:
                light_batch(count, batch, group, scratch, cols, rows_m, picked, lighting, variant, line)
                count = 0
        if count > 0:
            light_batch(count, batch, group, scratch, cols, rows_m, picked, lighting, variant, line)


@jit
def _background_pixel(row, col, background, rgb):
    rgb[row, col, 0] = background[0]
    rgb[row, col, 1] = background[1]
    rgb[row, col, 2] = background[2]


@jit
def row_outputs(rgb, depth, face, row):
    """A row of the outputs, taken once per row: colour as one flat (3 W,)
    line, depth and face id as (W,). A run's pixels are then slices of these
    indexed from 0 (`rgb_line[3 * col:3 * end]`, ...): by a loop counter
    from 0 the stores need no wraparound of negative indices, so LLVM
    vectorizes the loops over a run. Taken per run instead, through a call
    that returns the three slices, they cost about 165 ns a run (the
    teapot's 31k runs at 1920x1080: 5 ms)."""
    return rgb[row].reshape(-1), depth[row], face[row]


@jit
def _empty_pixels(start, end, background, depth_known, rgb_line, depth_line, face_line):
    """Pixels start .. end-1 of a row (`row_outputs`), which nothing covers:
    background, infinite depth (unless `depth_known`: the fill's depth there
    is inf already) and no face. Colour and face id in one loop over slices
    from 0: 3.1 against 4.3 ms for a 1920x1080 frame of background at 1
    thread, element by element (the bound of its 66 MB of stores is 3.3 ms)."""
    r, g, b = background[0], background[1], background[2]
    rgb_run, face_run = rgb_line[3 * start:3 * end], face_line[start:end]
    for k in range(end - start):
        rgb_run[3 * k], rgb_run[3 * k + 1], rgb_run[3 * k + 2] = r, g, b
        face_run[k] = -1
    if not depth_known:
        depth_run = depth_line[start:end]
        for k in range(end - start):
            depth_run[k] = np.inf


@jit
def next_run(ids, row, col, background, depth_known, rgb_line, depth_line, face_line):
    """From `col` on, write the empty pixels of the row (background, inf, -1;
    its `row_outputs`) and return (start, end) of the next run of one screen
    triangle, or (width, width) at the end of the row."""
    width = ids.shape[1]
    start = col
    col = next_covered(ids, row, col)
    _empty_pixels(start, col, background, depth_known, rgb_line, depth_line, face_line)
    if col == width:
        return col, col
    return col, run_end(ids, row, col)


@jit(parallel=True)
def resolve_shade_phong(ids, geometry, triangles, vertices, lighting, options, rgb, depth, face, variant):
    """Resolve and Phong-shade each pixel (screen-triangle `ids` from the
    fill): radiance, window depth and face id, written for every pixel, with
    no (H, W, 3) barycentric buffer in between. The same values as
    `raster_kernels.resolve_fragments` then `shade_pixels_phong`, bit for bit.

    Each row is walked in runs of one triangle (its data loaded once per
    run); each covered pixel's interpolated position and normal go into a
    batch of up to `lighting_kernels.CHUNK` pixels, lit together by
    `lighting_kernels.light_points` (vectorized passes) when the batch is
    full and at the end of the row. `options.depth_known`: `depth` already
    holds the fill's depths (the z-buffer's, the same values the resolve
    computes). Returns the covered pixels per row."""
    g = geometry
    background, depth_known = options.background, options.depth_known
    height, width = ids.shape
    covered = np.zeros(height, dtype=np.int64)
    for row in numba.prange(height):
        batch, group, scratch, cols, rows_m, picked = batch_buffers()
        weights = np.empty((3, CHUNK), dtype=np.float64)  # the resolve's barycentrics of the batch's pixels
        out = rgb[row]
        rgb_line, depth_line, face_line = row_outputs(rgb, depth, face, row)
        count = 0
        col, end = next_run(ids, row, 0, background, depth_known, rgb_line, depth_line, face_line)
        while col < width:
            covered[row] += end - col
            t = ids[row, col]
            run = run_geometry(g.x, g.y, g.z, g.area, g.inv_w, g.corner_bary, t, col, row)
            s = g.source[t]
            corners = triangles.corners
            a = corner_attributes(vertices, corners[s, 0], corners[s, 1], corners[s, 2])
            sign, m = facing(g.front[t], triangles.material[s], triangles.back_material[s])
            f = triangles.face[s]
            c = col
            while c < end:
                # The run's pixels go into the batch as many at a time as it has room for.
                take = min(end - c, CHUNK - count)
                resolve_run_into_batch(run, c - col, take, a, sign, f, depth_known, batch, count, weights,
                                       depth_line[c:c + take], face_line[c:c + take], cols, rows_m, c, m)
                if variant & (vr.VERTEX_COLOR | vr.TEXTURE | vr.SURFACE_MAPS):
                    # The samplers, pixel by pixel, after the point and normal (a normal map turns the latter).
                    for q in range(count, count + take):
                        w0, w1, w2 = weights[0, q], weights[1, q], weights[2, q]
                        if variant & vr.VERTEX_COLOR:
                            surface_color(w0, w1, w2, vertices.color, corners[s, 0], corners[s, 1], corners[s, 2],
                                          batch, q)
                        if variant & vr.TEXTURE:
                            modulate_diffuse(w0, w1, w2, s, corners[s, 0], corners[s, 1], corners[s, 2], m, vertices,
                                             batch, q)
                        if variant & vr.SURFACE_MAPS:
                            modulate_surface(w0, w1, w2, s, corners[s, 0], corners[s, 1], corners[s, 2], m, sign,
                                             vertices, batch, q)
                count += take
                c += take
                if count == CHUNK:
                    light_batch(count, batch, group, scratch, cols, rows_m, picked, lighting, variant, out)
                    count = 0
            col, end = next_run(ids, row, end, background, depth_known, rgb_line, depth_line, face_line)
        if count > 0:
            light_batch(count, batch, group, scratch, cols, rows_m, picked, lighting, variant, out)
    return covered


@jit
def batch_buffers():
    """One thread's batch: points and radiance (`lighting_kernels.B_*`
    rows), a second one for gathering one material's points, the lighting
    scratch, and per point its destination, material row and a gather index."""
    return (np.empty((BATCH_ROWS, CHUNK), dtype=SHADING_FLOAT), np.empty((BATCH_ROWS, CHUNK), dtype=SHADING_FLOAT),
            np.empty((N_SCRATCH, CHUNK), dtype=SHADING_FLOAT), np.empty(CHUNK, dtype=np.int64),
            np.empty(CHUNK, dtype=np.int64), np.empty(CHUNK, dtype=np.int64))


@jit
def light_batch(count, batch, group, scratch, dest, rows_m, picked, lighting, variant, out):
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
        light_points(count, batch, m0, lighting, variant, scratch)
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
                if variant & vr.VERTEX_COLOR:
                    for q in range(B_CR, B_CB + 1):
                        group[q, taken] = batch[q, k]
                if variant & vr.SURFACE_MAPS:
                    for q in range(B_KAR, B_NS + 1):
                        group[q, taken] = batch[q, k]
                picked[taken] = k
                rows_m[k] = -1
                taken += 1
        light_points(taken, group, m, lighting, variant, scratch)
        for j in range(taken):
            i = dest[picked[j]]
            out[i, 0] = group[B_R, j]
            out[i, 1] = group[B_G, j]
            out[i, 2] = group[B_B, j]
        left -= taken


@jit
def run_depths(run, exact, stepped, depth_run, k0):
    """The window depth of pixels k0, k0 + 1, ... of a run, into `depth_run`
    (their slice): through the float form where `exact` (`run_in_float`)."""
    if exact:
        for k in range(depth_run.shape[0]):
            depth_run[k] = run_depth_stepped(stepped, k0 + k)
    else:
        for k in range(depth_run.shape[0]):
            depth_run[k] = run_depth(run, k0 + k)


@jit
def gouraud_out(rgb_run, face_run, k, w0, w1, w2, r0, g0, b0, r1, g1, b1, r2, g2, b2, f):
    """Pixel k of a Gouraud run: the corner colours at weights (w0, w1, w2) and the face id."""
    rgb_run[3 * k] = mix3(w0, w1, w2, r0, r1, r2)
    rgb_run[3 * k + 1] = mix3(w0, w1, w2, g0, g1, g2)
    rgb_run[3 * k + 2] = mix3(w0, w1, w2, b0, b1, b2)
    face_run[k] = f


@jit(parallel=True)
def resolve_shade_gouraud(ids, geometry, triangles, colours, options, rgb, depth, face):
    """Resolve and interpolate vertex colours (`colours`: front and back, per
    vertex) in one pass (Gouraud shading), in runs of one triangle along
    each row as `resolve_shade_phong`. Returns the covered pixels per row."""
    g = geometry
    background, depth_known = options.background, options.depth_known
    height, width = ids.shape
    covered = np.zeros(height, dtype=np.int64)
    for row in numba.prange(height):
        rgb_line, depth_line, face_line = row_outputs(rgb, depth, face, row)
        col, end = next_run(ids, row, 0, background, depth_known, rgb_line, depth_line, face_line)
        while col < width:
            covered[row] += end - col
            t = ids[row, col]
            run = run_geometry(g.x, g.y, g.z, g.area, g.inv_w, g.corner_bary, t, col, row)
            s = g.source[t]
            sign, _ = facing(g.front[t], 0, triangles.back_material[s])
            lit = colours[1] if sign < 0 else colours[0]
            corners = triangles.corners
            i0, i1, i2 = corners[s, 0], corners[s, 1], corners[s, 2]
            r0, g0, b0 = lit[i0, 0], lit[i0, 1], lit[i0, 2]
            r1, g1, b1 = lit[i1, 0], lit[i1, 1], lit[i1, 2]
            r2, g2, b2 = lit[i2, 0], lit[i2, 1], lit[i2, 2]
            f = triangles.face[s]
            rgb_run, depth_run, face_run = rgb_line[3 * col:3 * end], depth_line[col:end], face_line[col:end]
            n = end - col
            exact, stepped = run_in_float(run, n)
            if exact:
                for k in range(n):
                    w0, w1, w2 = run_weights_stepped(stepped, k)
                    gouraud_out(rgb_run, face_run, k, w0, w1, w2, r0, g0, b0, r1, g1, b1, r2, g2, b2, f)
            else:
                for k in range(n):
                    w0, w1, w2 = run_weights(run, k)
                    gouraud_out(rgb_run, face_run, k, w0, w1, w2, r0, g0, b0, r1, g1, b1, r2, g2, b2, f)
            # The depth only where the fill did not keep it (a division per pixel).
            if not depth_known:
                run_depths(run, exact, stepped, depth_run, 0)
            col, end = next_run(ids, row, end, background, depth_known, rgb_line, depth_line, face_line)
    return covered


@jit(parallel=True)
def resolve_shade_flat(ids, geometry, triangles, colours, options, rgb, depth, face):
    """Resolve and look up face colours (`colours`: front and back, per
    polygon) in one pass (flat shading), in runs of one triangle along each
    row as `resolve_shade_gouraud`. Returns the covered pixels per row."""
    g = geometry
    background, depth_known = options.background, options.depth_known
    height, width = ids.shape
    covered = np.zeros(height, dtype=np.int64)
    for row in numba.prange(height):
        rgb_line, depth_line, face_line = row_outputs(rgb, depth, face, row)
        col, end = next_run(ids, row, 0, background, depth_known, rgb_line, depth_line, face_line)
        while col < width:
            covered[row] += end - col
            t = ids[row, col]
            s = g.source[t]
            sign, _ = facing(g.front[t], 0, triangles.back_material[s])
            f = triangles.face[s]
            lit = colours[1] if sign < 0 else colours[0]
            r, gr, b = lit[f, 0], lit[f, 1], lit[f, 2]
            rgb_run, depth_run, face_run = rgb_line[3 * col:3 * end], depth_line[col:end], face_line[col:end]
            for k in range(end - col):
                rgb_run[3 * k], rgb_run[3 * k + 1], rgb_run[3 * k + 2] = r, gr, b
                face_run[k] = f
            if not depth_known:
                run = run_geometry(g.x, g.y, g.z, g.area, g.inv_w, g.corner_bary, t, col, row)
                exact, stepped = run_in_float(run, end - col)
                run_depths(run, exact, stepped, depth_run, 0)
            col, end = next_run(ids, row, end, background, depth_known, rgb_line, depth_line, face_line)
    return covered


@jit(parallel=True)
def interpolate_vertex_colors(tri, front, bary, triangles, colours, background, out):
    """Gouraud shading of resolved fragments: vertex colours interpolated
    (perspective-correct), the back colours where a two-sided triangle shows
    its back."""
    height, width = tri.shape
    for row in numba.prange(height):
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                _background_pixel(row, col, background, out)
                continue
            r, g, b = gouraud_pixel(bary[row, col, 0], bary[row, col, 1], bary[row, col, 2], t, front[row, col],
                                    triangles, colours)
            out[row, col, 0] = r
            out[row, col, 1] = g
            out[row, col, 2] = b


@jit(parallel=True)
def lookup_face_colors(tri, front, triangles, colours, background, out):
    """Flat shading: one colour per polygon (its back colour where a
    two-sided triangle shows its back)."""
    height, width = tri.shape
    for row in numba.prange(height):
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                _background_pixel(row, col, background, out)
                continue
            sign, _ = facing(front[row, col], 0, triangles.back_material[t])
            f = triangles.face[t]
            for c in range(3):
                out[row, col, c] = colours[1][f, c] if sign < 0 else colours[0][f, c]
