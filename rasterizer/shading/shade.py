"""Shading: fragments to linear RGB radiance (flat, Gouraud, Phong shading).

  flat     one colour per polygon, lit at its centroid with its plane
           normal (seed 004 "Flat shading").
  gouraud  lighting evaluated at the vertices with the averaged vertex
           normals, colours interpolated across the triangle (seed 004).
  phong    positions and normals interpolated, the normal renormalized and
           lit per pixel (seed 004 "Phong shading").

Everything is in view space. Interpolation uses the fragments'
perspective-correct barycentrics. Both backends evaluate the same
`shade_point`; the NumPy path vectorizes it over the pixels (or vertices)
of one material at a time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.kernels.jit import python_function
from rasterizer.shading.illumination import shade_point
from rasterizer.visibility.fragments import Fragments

_shade_point = python_function(shade_point)


@dataclass(frozen=True, eq=False)
class ShadingInputs:
    """View-space geometry and packed tables, as shading needs them."""

    triangles: np.ndarray  # (T, 3) int64
    triangle_face: np.ndarray  # (T,) int64
    triangle_material: np.ndarray  # (T,) int64
    positions: np.ndarray  # (V, 3) view space
    normals: np.ndarray  # (V, 3) view space, unit
    vertex_material: np.ndarray  # (V,)
    face_centroids: np.ndarray  # (F, 3) view space
    face_normals: np.ndarray  # (F, 3) view space
    face_material: np.ndarray  # (F,)
    materials: np.ndarray  # material table (shading.tables)
    lights: np.ndarray  # light table, view space
    global_ambient: np.ndarray  # (3,)
    background: np.ndarray  # (3,)


def shade(frags: Fragments, inputs: ShadingInputs, mode: str, backend: str = "numba") -> tuple[np.ndarray, dict]:
    """Radiance image (H, W, 3) and shading stats (points lit)."""
    height, width = frags.triangle.shape
    out = np.empty((height, width, 3), dtype=np.float64)
    s = inputs
    ga = np.ascontiguousarray(s.global_ambient, dtype=np.float64)
    bg = np.ascontiguousarray(s.background, dtype=np.float64)
    if mode == "phong":
        lit = int(frags.covered.sum())
        if backend == "numba":
            from rasterizer.kernels import shade as k

            k.shade_pixels_phong(
                frags.triangle, frags.bary, s.triangles, s.positions, s.normals, s.triangle_material,
                s.materials, s.lights, ga, bg, out,
            )
        else:
            _phong_numpy(frags, s, ga, bg, out)
    elif mode == "gouraud":
        vertex_rgb = shade_points(s.positions, s.normals, s.vertex_material, s, backend)
        lit = len(vertex_rgb)
        if backend == "numba":
            from rasterizer.kernels import shade as k

            k.interpolate_vertex_colors(frags.triangle, frags.bary, s.triangles, vertex_rgb, bg, out)
        else:
            out[...] = bg
            cov = frags.covered
            corners = s.triangles[frags.triangle[cov]]
            w = frags.bary[cov]
            out[cov] = (
                w[:, 0:1] * vertex_rgb[corners[:, 0]]
                + w[:, 1:2] * vertex_rgb[corners[:, 1]]
                + w[:, 2:3] * vertex_rgb[corners[:, 2]]
            )
    elif mode == "flat":
        face_rgb = shade_points(s.face_centroids, s.face_normals, s.face_material, s, backend)
        lit = len(face_rgb)
        if backend == "numba":
            from rasterizer.kernels import shade as k

            k.lookup_face_colors(frags.triangle, s.triangle_face, face_rgb, bg, out)
        else:
            out[...] = bg
            cov = frags.covered
            out[cov] = face_rgb[s.triangle_face[frags.triangle[cov]]]
    else:
        raise ValueError(f"unknown shading mode {mode!r}")
    return out, {"points_lit": lit}


def shade_points(p: np.ndarray, n: np.ndarray, material: np.ndarray, s: ShadingInputs, backend: str) -> np.ndarray:
    out = np.empty((len(p), 3), dtype=np.float64)
    ga = np.ascontiguousarray(s.global_ambient, dtype=np.float64)
    if backend == "numba":
        from rasterizer.kernels import shade as k

        k.shade_points(p, n, material, s.materials, s.lights, ga, out)
        return out
    for m in np.unique(material):
        sel = material == m
        q, v = p[sel], n[sel]
        rgb = _shade_point(q[:, 0], q[:, 1], q[:, 2], v[:, 0], v[:, 1], v[:, 2], s.materials, int(m), s.lights, *ga)
        out[sel] = np.stack(rgb, axis=1)
    return out


def _phong_numpy(frags: Fragments, s: ShadingInputs, ga: np.ndarray, bg: np.ndarray, out: np.ndarray) -> None:
    out[...] = bg
    rows, cols = np.nonzero(frags.covered)
    t = frags.triangle[rows, cols]
    w = frags.bary[rows, cols]
    corners = s.triangles[t]
    p = s.positions
    n = s.normals
    # Same summation order as the Numba driver: w0 a0 + w1 a1 + w2 a2.
    pos = w[:, 0:1] * p[corners[:, 0]] + w[:, 1:2] * p[corners[:, 1]] + w[:, 2:3] * p[corners[:, 2]]
    nrm = w[:, 0:1] * n[corners[:, 0]] + w[:, 1:2] * n[corners[:, 1]] + w[:, 2:3] * n[corners[:, 2]]
    mat = s.triangle_material[t]
    for m in np.unique(mat):
        sel = mat == m
        q, v = pos[sel], nrm[sel]
        rgb = _shade_point(q[:, 0], q[:, 1], q[:, 2], v[:, 0], v[:, 1], v[:, 2], s.materials, int(m), s.lights, *ga)
        out[rows[sel], cols[sel]] = np.stack(rgb, axis=1)
