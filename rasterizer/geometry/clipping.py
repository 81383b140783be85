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


def _planes(guard: float) -> np.ndarray:
    g = guard
    return np.array(
        [
            [0.0, 0.0, 1.0, 1.0],  # near
            [0.0, 0.0, -1.0, 1.0],  # far
            [-1.0, 0.0, 0.0, g],
            [1.0, 0.0, 0.0, g],
            [0.0, -1.0, 0.0, g],
            [0.0, 1.0, 0.0, g],
        ]
    )


@dataclass(frozen=True)
class ClippedTriangles:
    clip: np.ndarray  # (T', 3, 4) clip coordinates of each corner
    bary: np.ndarray  # (T', 3, 3) barycentrics of each corner w.r.t. its source triangle
    source: np.ndarray  # (T',) int64 index of the source triangle

    def __len__(self) -> int:
        return len(self.source)


def clip_triangles(clip_vertices: np.ndarray, triangles: np.ndarray, guard: float = GUARD_BAND) -> ClippedTriangles:
    """Clip (T, 3) triangles over (V, 4) clip-space vertices."""
    planes = _planes(guard)
    # Classify per vertex (V x P), then per triangle by gathering booleans:
    # far cheaper than distances per corner. NaN coordinates compare false
    # everywhere: such a vertex is neither inside nor outside, and any
    # triangle using it is dropped below.
    dist = clip_vertices @ planes.T  # (V, P)
    finite = np.isfinite(clip_vertices).all(axis=1)
    vertex_inside = (dist >= 0).all(axis=1) & finite
    vertex_outside = dist < 0  # (V, P)
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    tri_finite = finite[a] & finite[b] & finite[c]
    inside = vertex_inside[a] & vertex_inside[b] & vertex_inside[c]
    rejected = (vertex_outside[a] & vertex_outside[b] & vertex_outside[c]).any(axis=1) | ~tri_finite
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
    cc, bb, ss = _clip_straddling(corners[straddling], straddling, planes)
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


def _clip_straddling(corners: np.ndarray, ids: np.ndarray, planes: np.ndarray):
    clip_out, bary_out, src_out = [], [], []
    eye3 = np.eye(3)
    for tri_corners, tri_id in zip(corners, ids):
        poly = [(tri_corners[k], eye3[k]) for k in range(3)]
        for plane in planes:
            poly = _clip_polygon(poly, plane)
            if len(poly) < 3:
                break
        if len(poly) < 3:
            continue
        # Fan from the first vertex: the clipped polygon is convex.
        for k in range(1, len(poly) - 1):
            tri = (poly[0], poly[k], poly[k + 1])
            clip_out.append([v[0] for v in tri])
            bary_out.append([v[1] for v in tri])
            src_out.append(tri_id)
    if not src_out:
        return np.zeros((0, 3, 4)), np.zeros((0, 3, 3)), np.zeros(0, np.int64)
    return np.array(clip_out), np.array(bary_out), np.array(src_out, dtype=np.int64)


def _clip_polygon(poly, plane):
    """One Sutherland-Hodgman pass: keep the part with plane . p >= 0."""
    out = []
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        da, db = float(plane @ a[0]), float(plane @ b[0])
        if da >= 0:
            out.append(a)
        if (da >= 0) != (db >= 0):
            # Interpolate from the inside end toward the outside end, whichever
            # way this polygon walks the edge: a neighbour sharing the edge walks
            # it the other way and must get the bit-identical new vertex, or the
            # near plane would open a crack between them.
            (pi, di), (po, do) = ((a, da), (b, db)) if da >= 0 else ((b, db), (a, da))
            t = di / (di - do)
            out.append((pi[0] + t * (po[0] - pi[0]), pi[1] + t * (po[1] - pi[1])))
    return out
