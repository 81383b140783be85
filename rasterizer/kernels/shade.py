"""Numba drivers of shading: per pixel (Phong shading), per vertex or face
(Gouraud, flat) and the per-pixel interpolation of their colours.

Two entries per mode: on resolved `Fragments` (barycentrics per pixel; the
A-buffer's layers and the normal AOV need them), and `resolve_shade_*`,
which resolve each pixel from the fill's screen-triangle ids and shade it
in the same pass (the z-buffer and scanline paths): no (H, W, 3) buffer is
written and read back, and depth and face ids come out of the same pass.

Rows run in parallel; each pixel is written by one thread. The lighting
arithmetic is `shading.illumination.illuminate` and the two-sided choice
`illumination.facing`, shared with NumPy. The lighting drivers take the
plan's `variant` bits as a compile-time literal (`numba.literally`): one
cached compilation per variant a scene uses, with the terms it switches
off compiled out (`shading.variants`).
"""

from __future__ import annotations

import numba
import numpy as np

from rasterizer.kernels.jit import jit
from rasterizer.kernels.raster import pixel_edges, source_barycentrics
from rasterizer.visibility.edges import screen_depth
from rasterizer.shading.illumination import facing, illuminate


@jit(parallel=True)
def shade_points(p, n, material, mats, lights, ga, env, out, variant):
    """Radiance at each of N points (vertices for Gouraud, face centroids for flat)."""
    numba.literally(variant)
    for i in numba.prange(p.shape[0]):
        r, g, b = illuminate(
            p[i, 0], p[i, 1], p[i, 2], n[i, 0], n[i, 1], n[i, 2], mats, material[i], lights, ga[0], ga[1], ga[2], env,
            variant,
        )
        out[i, 0] = r
        out[i, 1] = g
        out[i, 2] = b


@jit
def phong_pixel(w0, w1, w2, t, front, triangles, p, n, tri_material, tri_back, mats, lights, ga, env, variant):
    """Phong shading of one pixel of packed triangle `t` at barycentrics
    (w0, w1, w2): position and normal interpolated, lit (a back face of a
    two-sided triangle with the negated normal and its back material)."""
    i0, i1, i2 = triangles[t, 0], triangles[t, 1], triangles[t, 2]
    px = w0 * p[i0, 0] + w1 * p[i1, 0] + w2 * p[i2, 0]
    py = w0 * p[i0, 1] + w1 * p[i1, 1] + w2 * p[i2, 1]
    pz = w0 * p[i0, 2] + w1 * p[i1, 2] + w2 * p[i2, 2]
    nx = w0 * n[i0, 0] + w1 * n[i1, 0] + w2 * n[i2, 0]
    ny = w0 * n[i0, 1] + w1 * n[i1, 1] + w2 * n[i2, 1]
    nz = w0 * n[i0, 2] + w1 * n[i1, 2] + w2 * n[i2, 2]
    sign, m = facing(front, tri_material[t], tri_back[t])
    return illuminate(px, py, pz, nx * sign, ny * sign, nz * sign, mats, m, lights, ga[0], ga[1], ga[2], env, variant)


@jit
def gouraud_pixel(w0, w1, w2, t, front, triangles, tri_back, vertex_rgb, vertex_rgb_back):
    """The interpolated vertex colour (the back colours where a two-sided
    triangle shows its back)."""
    sign, _ = facing(front, 0, tri_back[t])
    rgb = vertex_rgb_back if sign < 0 else vertex_rgb
    i0, i1, i2 = triangles[t, 0], triangles[t, 1], triangles[t, 2]
    r = w0 * rgb[i0, 0] + w1 * rgb[i1, 0] + w2 * rgb[i2, 0]
    g = w0 * rgb[i0, 1] + w1 * rgb[i1, 1] + w2 * rgb[i2, 1]
    b = w0 * rgb[i0, 2] + w1 * rgb[i1, 2] + w2 * rgb[i2, 2]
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


@jit(parallel=True)
def resolve_shade_phong(ids, x, y, z, area, inv_w, corner_bary, source, screen_front, triangles, triangle_face, p, n,
                        tri_material, tri_back, mats, lights, ga, env, background, depth_known, rgb, depth, face,
                        variant):
    """Resolve and Phong-shade each pixel in one pass (screen-triangle `ids`
    from the fill): radiance, window depth and face id, written for every
    pixel, with no (H, W, 3) barycentric buffer in between. The same leaf
    math as `raster.resolve_fragments` then `shade_pixels_phong`.
    `depth_known`: `depth` already holds the fill's depths (the z-buffer's,
    the same values the resolve computes), so they are not computed again."""
    numba.literally(variant)
    height, width = ids.shape
    for row in numba.prange(height):
        for col in range(width):
            t = ids[row, col]
            if t < 0:
                _empty_pixel(row, col, background, rgb, depth, face)
                continue
            e0, e1, e2 = pixel_edges(x, y, t, col, row)
            if not depth_known:
                depth[row, col] = screen_depth(e0, e1, e2, z[t, 0], z[t, 1], z[t, 2], area[t])
            b0, b1, b2 = source_barycentrics(e0, e1, e2, inv_w, corner_bary, t)
            s = source[t]
            r, g, b = phong_pixel(b0, b1, b2, s, screen_front[t], triangles, p, n, tri_material, tri_back, mats,
                                  lights, ga, env, variant)
            rgb[row, col, 0] = r
            rgb[row, col, 1] = g
            rgb[row, col, 2] = b
            face[row, col] = triangle_face[s]


@jit(parallel=True)
def resolve_shade_gouraud(ids, x, y, z, area, inv_w, corner_bary, source, screen_front, triangles, triangle_face,
                          tri_back, vertex_rgb, vertex_rgb_back, background, depth_known, rgb, depth, face):
    """Resolve and interpolate vertex colours in one pass (Gouraud shading)."""
    height, width = ids.shape
    for row in numba.prange(height):
        for col in range(width):
            t = ids[row, col]
            if t < 0:
                _empty_pixel(row, col, background, rgb, depth, face)
                continue
            e0, e1, e2 = pixel_edges(x, y, t, col, row)
            if not depth_known:
                depth[row, col] = screen_depth(e0, e1, e2, z[t, 0], z[t, 1], z[t, 2], area[t])
            b0, b1, b2 = source_barycentrics(e0, e1, e2, inv_w, corner_bary, t)
            s = source[t]
            r, g, b = gouraud_pixel(b0, b1, b2, s, screen_front[t], triangles, tri_back, vertex_rgb, vertex_rgb_back)
            rgb[row, col, 0] = r
            rgb[row, col, 1] = g
            rgb[row, col, 2] = b
            face[row, col] = triangle_face[s]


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
