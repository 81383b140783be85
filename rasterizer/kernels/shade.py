"""Numba drivers of shading: per pixel (Phong shading), per vertex or face
(Gouraud, flat) and the per-pixel interpolation of their colours.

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


@jit(parallel=True)
def shade_pixels_phong(tri, front, bary, triangles, p, n, tri_material, tri_back, mats, lights, ga, env, background,
                       out, variant):
    """Phong shading: position and normal interpolated, lit per pixel (back
    faces of two-sided triangles with the negated normal and back material)."""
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
            w0, w1, w2 = bary[row, col, 0], bary[row, col, 1], bary[row, col, 2]
            i0, i1, i2 = triangles[t, 0], triangles[t, 1], triangles[t, 2]
            px = w0 * p[i0, 0] + w1 * p[i1, 0] + w2 * p[i2, 0]
            py = w0 * p[i0, 1] + w1 * p[i1, 1] + w2 * p[i2, 1]
            pz = w0 * p[i0, 2] + w1 * p[i1, 2] + w2 * p[i2, 2]
            nx = w0 * n[i0, 0] + w1 * n[i1, 0] + w2 * n[i2, 0]
            ny = w0 * n[i0, 1] + w1 * n[i1, 1] + w2 * n[i2, 1]
            nz = w0 * n[i0, 2] + w1 * n[i1, 2] + w2 * n[i2, 2]
            sign, m = facing(front[row, col], tri_material[t], tri_back[t])
            r, g, b = illuminate(
                px, py, pz, nx * sign, ny * sign, nz * sign, mats, m, lights, ga[0], ga[1], ga[2], env, variant
            )
            out[row, col, 0] = r
            out[row, col, 1] = g
            out[row, col, 2] = b


@jit(parallel=True)
def interpolate_vertex_colors(tri, front, bary, triangles, tri_back, vertex_rgb, vertex_rgb_back, background, out):
    """Gouraud shading: vertex colours interpolated (perspective-correct),
    the back colours where a two-sided triangle shows its back."""
    height, width = tri.shape
    for row in numba.prange(height):
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                for c in range(3):
                    out[row, col, c] = background[c]
                continue
            sign, _ = facing(front[row, col], 0, tri_back[t])
            rgb = vertex_rgb_back if sign < 0 else vertex_rgb
            for c in range(3):
                out[row, col, c] = (
                    bary[row, col, 0] * rgb[triangles[t, 0], c]
                    + bary[row, col, 1] * rgb[triangles[t, 1], c]
                    + bary[row, col, 2] * rgb[triangles[t, 2], c]
                )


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
