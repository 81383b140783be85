"""Polygons to triangles: fans for convex faces, ear clipping for concave ones.

A face of k vertices always becomes exactly k - 2 triangles, wound like the
face (each triangle's vertices appear in the face's cyclic order), and the
triangles of face f are contiguous and in face order: rows
`tri_start[f] : tri_start[f] + k_f - 2` with `tri_start = cumsum(k - 2)`.

- Triangles pass through; quads are fanned along a-c unless that diagonal
  leaves the quad (a concave "dart") or passes through a corner (a
  zero-area half), then split along b-d. Both are vectorized, so
  all-triangle and all-quad meshes never enter a Python loop.
- Larger faces are fanned from their first vertex, vectorized, and the fan
  is kept when every one of its triangles turns the way of the face's
  Newell normal: then it is a valid triangulation (every strictly convex
  face, and every face star-shaped around its first vertex, passes).
- The remaining faces are ear clipped one by one in the polygon's dominant
  plane (the coordinate plane most nearly perpendicular to its Newell
  normal), oriented so the face runs counter-clockwise there.

Degenerate input never crashes: a face with a zero Newell normal (all
vertices collinear or coincident) keeps its fan of zero-area triangles, a
repeated vertex is clipped as a zero-area ear, and an ear clipper that finds no proper ear (rounding,
self-intersection) clips a straight corner, then the most convex corner,
so it still returns k - 2 triangles. Self-intersecting polygons have no
correct triangulation; they get some k - 2 triangles.
"""

from __future__ import annotations

import numpy as np

from rasterizer.geometry.normals import cross3, newell_vectors

#: Relative tolerance of the orientation tests (against the squared size of
#: the polygon): turns this close to zero count as straight.
_STRAIGHT_RELATIVE = 1024.0 * np.finfo(np.float64).eps


def triangulate(positions, face_indices, face_offsets) -> tuple[np.ndarray, np.ndarray]:
    """Split packed polygons into triangles.

    Returns `(triangles, triangle_face)`: (T, 3) int64 vertex indices with
    T = sum(k_f - 2), and (T,) int64 the face each triangle came from.
    """
    positions = np.asarray(positions, dtype=np.float64)
    face_indices = np.asarray(face_indices, dtype=np.int64)
    face_offsets = np.asarray(face_offsets, dtype=np.int64)
    sizes = np.diff(face_offsets)
    n_faces = len(sizes)
    if n_faces == 0:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    if np.any(sizes < 3):
        raise ValueError("every face needs at least 3 vertices")
    if np.all(sizes == 3):
        return face_indices.reshape(-1, 3).copy(), np.arange(n_faces, dtype=np.int64)
    if np.all(sizes == 4):
        return _split_quads(positions, face_indices.reshape(-1, 4)), np.repeat(
            np.arange(n_faces, dtype=np.int64), 2
        )

    counts = sizes - 2
    tri_start = np.concatenate([[0], np.cumsum(counts)])
    triangles = np.empty((int(tri_start[-1]), 3), dtype=np.int64)
    triangle_face = np.repeat(np.arange(n_faces, dtype=np.int64), counts)

    tri_faces = np.flatnonzero(sizes == 3)
    if len(tri_faces):
        starts = face_offsets[tri_faces]
        triangles[tri_start[tri_faces]] = face_indices[starts[:, None] + np.arange(3)]

    quad_faces = np.flatnonzero(sizes == 4)
    if len(quad_faces):
        quads = face_indices[face_offsets[quad_faces][:, None] + np.arange(4)]
        halves = _split_quads(positions, quads).reshape(-1, 2, 3)
        triangles[tri_start[quad_faces]] = halves[:, 0]
        triangles[tri_start[quad_faces] + 1] = halves[:, 1]

    big_faces = np.flatnonzero(sizes >= 5)
    if len(big_faces):
        _fan_into(triangles, tri_start, face_indices, face_offsets, big_faces)
        bad = _fans_to_redo(positions, face_indices, face_offsets, triangles, tri_start, big_faces)
        for f in big_faces[bad]:
            corners = face_indices[face_offsets[f] : face_offsets[f + 1]]
            local = ear_clip(positions[corners])
            triangles[tri_start[f] : tri_start[f + 1]] = corners[local]
    return triangles, triangle_face


def _split_quads(positions: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Two triangles per quad (Q, 4) -> (2Q, 3): the fan's diagonal a-c unless it fails.

    a-c fails when one of its halves does not turn the quad's way: it runs
    outside a concave "dart" quad (reflex vertex b or d), or b or d lies on
    it (a zero-area half). Then b-d is taken if its smaller half is larger.
    """
    p = positions[quads]
    q = p - p.mean(axis=1, keepdims=True)
    normal = sum(cross3(q[:, i], q[:, (i + 1) % 4]) for i in range(4))
    a, b, c, d = (q[:, i] for i in range(4))
    tol = _STRAIGHT_RELATIVE * np.einsum("ijk,ijk->i", q, q) * np.sqrt(np.einsum("ij,ij->i", normal, normal))

    def turn(u, v, w):
        return np.einsum("ij,ij->i", cross3(v - u, w - u), normal)

    worst_ac = np.minimum(turn(a, b, c), turn(a, c, d))
    worst_bd = np.minimum(turn(a, b, d), turn(b, c, d))
    use_bd = (worst_ac <= tol) & (worst_bd > worst_ac)
    qa, qb, qc, qd = (quads[:, i] for i in range(4))
    first = np.where(use_bd[:, None], np.stack([qa, qb, qd], 1), np.stack([qa, qb, qc], 1))
    second = np.where(use_bd[:, None], np.stack([qb, qc, qd], 1), np.stack([qa, qc, qd], 1))
    return np.stack([first, second], axis=1).reshape(-1, 3)


def _fans_to_redo(positions, face_indices, face_offsets, triangles, tri_start, faces) -> np.ndarray:
    """For each of `faces`, whether its fan must be replaced by ear clipping.

    A fan none of whose triangles turns against the face's Newell normal is a
    valid triangulation of a simple polygon: the polygon's winding number at
    any point is the number of fan triangles covering it, which can only be
    0 or 1. This holds for every convex face and every face star-shaped
    around its first vertex, and, unlike a per-corner convexity test, it is
    not fooled by repeated vertices hiding a reflex corner. Fans with a
    zero-area triangle (a vertex on a diagonal from the first vertex) are
    redone too, since ear clipping avoids those when it can; fans of a
    degenerate face (zero Newell normal) are kept.
    """
    sub_offsets = np.concatenate([[0], np.cumsum(np.diff(face_offsets)[faces])])
    sub_indices = face_indices[np.repeat(face_offsets[faces], np.diff(sub_offsets)) + _ranges(np.diff(sub_offsets))]
    vec, extent = newell_vectors(positions, sub_indices, sub_offsets)
    length = np.sqrt(np.einsum("ij,ij->i", vec, vec))
    flat = length <= _STRAIGHT_RELATIVE * extent
    unit = np.divide(vec, length[:, None], out=np.zeros_like(vec), where=length[:, None] > 0.0)
    counts = np.diff(sub_offsets) - 2
    rows = np.repeat(tri_start[faces], counts) + _ranges(counts)
    a, b, c = (positions[triangles[rows, i]] for i in range(3))
    owner = np.repeat(np.arange(len(faces)), counts)
    turn = np.einsum("ij,ij->i", cross3(b - a, c - a), unit[owner])
    not_proper = turn <= _STRAIGHT_RELATIVE * extent[owner]
    return (np.bincount(owner, weights=not_proper.astype(np.float64), minlength=len(faces)) > 0) & ~flat


def _fan_into(triangles, tri_start, face_indices, face_offsets, faces) -> None:
    """Fan triangulation (v0, v_i, v_{i+1}) of the given convex faces, written in place."""
    counts = np.diff(face_offsets)[faces] - 2
    rows = np.repeat(tri_start[faces], counts) + _ranges(counts)
    base = np.repeat(face_offsets[faces], counts)
    i = _ranges(counts) + 1
    triangles[rows, 0] = face_indices[base]
    triangles[rows, 1] = face_indices[base + i]
    triangles[rows, 2] = face_indices[base + i + 1]


def _ranges(counts: np.ndarray) -> np.ndarray:
    """Concatenation of arange(c) for every c in counts."""
    total = int(counts.sum())
    starts = np.repeat(np.cumsum(counts) - counts, counts)
    return np.arange(total, dtype=np.int64) - starts


def dominant_plane(points: np.ndarray) -> np.ndarray:
    """Project a 3D polygon (k, 3) to 2D (k, 2), dropping its Newell normal's largest axis.

    The two kept axes are taken in cyclic order after the dropped one and the
    second is negated when the normal points down that axis, so the polygon
    runs counter-clockwise in 2D exactly when it does seen from its normal.
    """
    points = np.asarray(points, dtype=np.float64)
    q = points - points.mean(axis=0)
    normal = cross3(q, np.roll(q, -1, axis=0)).sum(axis=0)
    axis = int(np.argmax(np.abs(normal)))
    u, v = (axis + 1) % 3, (axis + 2) % 3
    sign = 1.0 if normal[axis] >= 0.0 else -1.0
    return np.stack([q[:, u], sign * q[:, v]], axis=1)


def ear_clip(points: np.ndarray) -> np.ndarray:
    """Ear-clipping triangulation of one polygon (k, 3) or (k, 2): (k - 2, 3) local corner indices.

    An ear is a strictly convex corner b (neighbours a, c) whose triangle
    a-b-c contains no other remaining vertex, not even on its boundary
    (vertices at the same position as a, b or c excepted, as in bridged
    holes); clipping it leaves a simple polygon with one vertex fewer (the
    two-ears theorem guarantees one exists). Ear status is cached: a clip
    re-tests the two neighbours, whose triangles changed, and the whole
    polygon is re-tested only when the cache runs out of ears.
    """
    points = np.asarray(points, dtype=np.float64)
    k = len(points)
    if k < 3:
        raise ValueError("a polygon needs at least 3 vertices")
    xy = dominant_plane(points) if points.shape[1] == 3 else points - points.mean(axis=0)
    scale2 = float(np.max(np.einsum("ij,ij->i", xy, xy))) if k else 0.0
    tol = _STRAIGHT_RELATIVE * scale2

    nxt = np.roll(np.arange(k), -1)
    prv = np.roll(np.arange(k), 1)
    alive = np.ones(k, dtype=bool)

    def turn(b: int) -> float:
        a, c = prv[b], nxt[b]
        e1 = xy[b] - xy[a]
        e2 = xy[c] - xy[b]
        return float(e1[0] * e2[1] - e1[1] * e2[0])

    def is_ear(b: int) -> bool:
        a, c = prv[b], nxt[b]
        if np.array_equal(xy[b], xy[a]) or np.array_equal(xy[b], xy[c]):
            return True  # a repeated vertex: clipping it costs nothing
        if turn(b) <= tol:
            return False
        others = np.flatnonzero(alive)
        others = others[(others != a) & (others != b) & (others != c)]
        if not len(others):
            return True
        p = xy[others]
        same = (
            np.all(p == xy[a], axis=1) | np.all(p == xy[b], axis=1) | np.all(p == xy[c], axis=1)
        )
        p = p[~same]
        if not len(p):
            return True
        inside = np.ones(len(p), dtype=bool)
        for s, t in ((a, b), (b, c), (c, a)):
            edge = xy[t] - xy[s]
            rel = p - xy[s]
            inside &= edge[0] * rel[:, 1] - edge[1] * rel[:, 0] >= -tol
        return not inside.any()

    ear = np.array([is_ear(b) for b in range(k)])
    out = np.empty((k - 2, 3), dtype=np.int64)
    remaining = k
    cursor = 0
    for n_out in range(k - 3):
        b = _next_ear(ear, alive, nxt, cursor, remaining)
        if b < 0:
            # The cache can be stale only by missing ears: refresh it once.
            for v in np.flatnonzero(alive):
                ear[v] = is_ear(v)
            b = _next_ear(ear, alive, nxt, cursor, remaining)
        if b < 0 or not is_ear(b):
            b = _fallback_corner(alive, turn, tol)
        a, c = prv[b], nxt[b]
        out[n_out] = (a, b, c)
        alive[b] = False
        ear[b] = False
        nxt[a], prv[c] = c, a
        remaining -= 1
        ear[a] = is_ear(a)
        ear[c] = is_ear(c)
        cursor = c
    last = np.flatnonzero(alive)[0]
    out[k - 3] = (prv[last], last, nxt[last])
    return out


def _next_ear(ear: np.ndarray, alive: np.ndarray, nxt: np.ndarray, cursor: int, remaining: int) -> int:
    """The first ear walking the remaining polygon from `cursor`, or -1."""
    b = cursor if alive[cursor] else int(np.flatnonzero(alive)[0])
    for _ in range(remaining):
        if ear[b]:
            return b
        b = nxt[b]
    return -1


def _fallback_corner(alive: np.ndarray, turn, tol: float) -> int:
    """No proper ear: clip a straight corner (zero area, polygon unchanged) or else the most convex one."""
    candidates = np.flatnonzero(alive)
    turns = np.array([turn(b) for b in candidates])
    straight = np.flatnonzero(np.abs(turns) <= tol)
    if len(straight):
        return int(candidates[straight[0]])
    return int(candidates[np.argmax(turns)])
