"""Homogeneous clipping of triangles in clip space, before the divide.

Sutherland-Hodgman against the planes below, each written as a linear form
d(p) = a.x + b.y + c.z + e.w that is >= 0 inside:

  near   z + w >= 0   (perspective: w >= near > 0 after it, so nothing
                       behind the eye ever reaches the divide)
  far    w - z >= 0
  guard  G w - x >= 0, G w + x >= 0, G w - y >= 0, G w + y >= 0
         (a guard band G times the viewport, far outside it: keeps snapped
         fixed-point coordinates small enough for exact int64 edge
         functions without changing which pixel centres a polygon covers
         inside the viewport beyond its snapping)

A clipped triangle becomes a convex polygon, fanned back into triangles.
Every output corner carries its barycentric coordinates with respect to
the source triangle's three vertices: clip coordinates are a linear image
of object space, so interpolating those barycentrics perspective-correctly
reconstructs any attribute exactly as if the triangle had not been cut.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.conventions import GUARD_BAND
from rasterizer.jit import jit, python_function

#: Planes, in the order they are clipped against (near, far, then the guard band).
N_PLANES = 6
#: A triangle clipped by N_PLANES planes has at most 3 + N_PLANES corners.
MAX_POLYGON = 3 + N_PLANES
#: Outcode bit of a vertex with a non-finite clip coordinate.
NON_FINITE = 1 << N_PLANES


@jit
def plane_distance(k, x, y, z, w, guard):
    """d_k(p) of clip-space point p against plane k (>= 0 inside), written out
    term by term: the same bits on both backends and any BLAS."""
    if k == 0:
        return z + w  # near
    if k == 1:
        return w - z  # far
    if k == 2:
        return guard * w - x
    if k == 3:
        return guard * w + x
    if k == 4:
        return guard * w - y
    return guard * w + y


@jit
def clip_polygon(corners, guard, poly, bary, tmp_poly, tmp_bary):
    """Sutherland-Hodgman: clip one triangle's (3, 4) clip-space `corners`
    against every plane in turn. Writes the convex polygon's corners into
    `poly` (MAX_POLYGON, 4) and their source barycentrics into `bary`
    (MAX_POLYGON, 3) and returns the corner count (below 3: nothing left).
    `tmp_*` are scratch of the same shapes (one pass's output)."""
    n = 3
    for i in range(3):
        for c in range(4):
            poly[i, c] = corners[i, c]
        for c in range(3):
            bary[i, c] = 1.0 if c == i else 0.0
    for k in range(N_PLANES):
        m = 0
        for i in range(n):
            j = (i + 1) % n
            da = plane_distance(k, poly[i, 0], poly[i, 1], poly[i, 2], poly[i, 3], guard)
            db = plane_distance(k, poly[j, 0], poly[j, 1], poly[j, 2], poly[j, 3], guard)
            if da >= 0:
                for c in range(4):
                    tmp_poly[m, c] = poly[i, c]
                for c in range(3):
                    tmp_bary[m, c] = bary[i, c]
                m += 1
            if (da >= 0) != (db >= 0):
                # Interpolate from the inside end toward the outside end, whichever
                # way this polygon walks the edge: a neighbour sharing the edge walks
                # it the other way and must get the bit-identical new vertex, or the
                # near plane would open a crack between them.
                if da >= 0:
                    a, b, di, do = i, j, da, db
                else:
                    a, b, di, do = j, i, db, da
                t = di / (di - do)
                for c in range(4):
                    tmp_poly[m, c] = poly[a, c] + t * (poly[b, c] - poly[a, c])
                for c in range(3):
                    tmp_bary[m, c] = bary[a, c] + t * (bary[b, c] - bary[a, c])
                m += 1
        for i in range(m):
            for c in range(4):
                poly[i, c] = tmp_poly[i, c]
            for c in range(3):
                bary[i, c] = tmp_bary[i, c]
        n = m
        if n < 3:
            return n
    return n


@dataclass(frozen=True)
class ClippedTriangles:
    clip: np.ndarray  # (T', 3, 4) clip coordinates of each corner
    bary: np.ndarray  # (T', 3, 3) barycentrics of each corner w.r.t. its source triangle
    source: np.ndarray  # (T',) int64 index of the source triangle

    def __len__(self) -> int:
        return len(self.source)


def vertex_outcodes(clip_vertices: np.ndarray, guard: float = GUARD_BAND) -> np.ndarray:
    """Per vertex: bit k set where it is outside plane k, NON_FINITE where a
    coordinate is NaN or infinite (such a vertex is neither inside nor
    outside, and any triangle using it is dropped)."""
    x, y, z, w = (clip_vertices[:, c] for c in range(4))
    distance = python_function(plane_distance)
    code = np.zeros(len(clip_vertices), dtype=np.int64)
    for k in range(N_PLANES):
        code |= (distance(k, x, y, z, w, guard) < 0).astype(np.int64) << k
    finite = np.isfinite(clip_vertices).all(axis=1)
    return np.where(finite, code, NON_FINITE)


def clip_triangles(clip_vertices: np.ndarray, triangles: np.ndarray, guard: float = GUARD_BAND) -> ClippedTriangles:
    """Clip (T, 3) triangles over (V, 4) clip-space vertices (the NumPy
    backend; `frontend.setup_kernels` is the Numba one, with the same leaf math)."""
    # Classify per vertex, then per triangle by combining outcodes: far
    # cheaper than distances per corner.
    code = vertex_outcodes(clip_vertices, guard)
    a, b, c = code[triangles[:, 0]], code[triangles[:, 1]], code[triangles[:, 2]]
    inside = (a | b | c) == 0
    rejected = ((a & b & c) != 0) | (((a | b | c) & NON_FINITE) != 0)
    straddling = np.flatnonzero(~inside & ~rejected)

    keep = np.flatnonzero(inside)
    if not len(straddling):
        # The common case: nothing to cut, submission order already kept.
        corners = clip_vertices[triangles[keep]]
        bary = np.broadcast_to(np.eye(3), (len(keep), 3, 3)).copy()
        return ClippedTriangles(corners, bary, keep.astype(np.int64))
    corners = clip_vertices[triangles]
    clip_parts = [corners[keep]]
    bary_parts = [np.broadcast_to(np.eye(3), (len(keep), 3, 3))]
    source_parts = [keep]
    cc, bb, ss = _clip_straddling(corners[straddling], straddling, guard)
    clip_parts.append(cc)
    bary_parts.append(bb)
    source_parts.append(ss)
    clip = np.concatenate(clip_parts).reshape(-1, 3, 4)
    bary = np.concatenate(bary_parts).reshape(-1, 3, 3)
    source = np.concatenate(source_parts).astype(np.int64)
    # Submission order is part of the contract (ties in depth resolve to the
    # earlier triangle), so the clipped pieces go back where they came from.
    order = np.argsort(source, kind="stable")
    return ClippedTriangles(np.ascontiguousarray(clip[order]), np.ascontiguousarray(bary[order]), source[order])


def _clip_straddling(corners: np.ndarray, ids: np.ndarray, guard: float):
    clip_polygon_py = python_function(clip_polygon)
    clip_out, bary_out, src_out = [], [], []
    poly, tmp_poly = np.empty((MAX_POLYGON, 4)), np.empty((MAX_POLYGON, 4))
    bary, tmp_bary = np.empty((MAX_POLYGON, 3)), np.empty((MAX_POLYGON, 3))
    for tri_corners, tri_id in zip(corners, ids):
        n = clip_polygon_py(tri_corners, guard, poly, bary, tmp_poly, tmp_bary)
        # Fan from the first vertex: the clipped polygon is convex.
        for k in range(1, n - 1):
            clip_out.append(poly[[0, k, k + 1]])
            bary_out.append(bary[[0, k, k + 1]])
            src_out.append(tri_id)
    if not src_out:
        return np.zeros((0, 3, 4)), np.zeros((0, 3, 3)), np.zeros(0, np.int64)
    return np.array(clip_out), np.array(bary_out), np.array(src_out, dtype=np.int64)
