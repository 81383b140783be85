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
  normal), oriented so the face runs counter-clockwise there. The ear test
  searches a k-d tree of the corners, so a face of k corners costs about
  k log k (a 16,000-corner face about a second; see `ear_clip`).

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

#: The most corners a face of a scene may have (OBJ `f` lines, inline mesh
#: faces); the scene validation rejects larger ones. Triangulating a face
#: costs about k log k, but checking it for self-crossings
#: (`polygon_crossings`) tests a fair share of all k^2 / 2 edge pairs for the
#: worst shapes (thousands of thin spikes around a centre): at this size
#: each stays within a second or two. Faces of real models are far smaller.
MAX_FACE_CORNERS = 1 << 14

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
    polygon is re-tested only when the cache runs out of ears. A cached ear
    stays an ear until its neighbours change, since clipping only removes
    vertices that could lie in its triangle.

    The "no remaining vertex inside" test asks a k-d tree of the corners
    (`_CornerTree`) that counts the remaining ones under each node, so it
    looks only at corners near the triangle, not at all k: about k log k
    work in all (a 16,000-corner face takes about a second) where testing
    every corner is k^2, with the same answers, hence the same ears in the
    same order.
    """
    points = np.asarray(points, dtype=np.float64)
    k = len(points)
    if k < 3:
        raise ValueError("a polygon needs at least 3 vertices")
    xy = dominant_plane(points) if points.shape[1] == 3 else points - points.mean(axis=0)
    scale2 = float(np.max(np.einsum("ij,ij->i", xy, xy))) if k else 0.0
    tol = _STRAIGHT_RELATIVE * scale2

    xs, ys = xy[:, 0].tolist(), xy[:, 1].tolist()
    nxt = list(range(1, k)) + [0]
    prv = [k - 1] + list(range(k - 1))
    alive = [True] * k
    tree = _CornerTree(xy, scale2)

    def turn(b: int) -> float:
        a, c = prv[b], nxt[b]
        return (xs[b] - xs[a]) * (ys[c] - ys[b]) - (ys[b] - ys[a]) * (xs[c] - xs[b])

    def is_ear(b: int) -> bool:
        a, c = prv[b], nxt[b]
        if (xs[b] == xs[a] and ys[b] == ys[a]) or (xs[b] == xs[c] and ys[b] == ys[c]):
            return True  # a repeated vertex: clipping it costs nothing
        t = turn(b)
        if t <= tol:
            return False
        return not tree.any_inside(a, b, c, t, tol, alive)

    # Remaining corners keep their cyclic order, so the walk from the cursor
    # to the next cached ear is a byte search in corner order.
    ear = bytearray(is_ear(b) for b in range(k))
    out = np.empty((k - 2, 3), dtype=np.int64)
    cursor = 0
    for n_out in range(k - 3):
        b = _next_ear(ear, cursor)
        if b < 0:
            # The cache can be stale only by missing ears: refresh it once.
            for v in range(k):
                if alive[v]:
                    ear[v] = is_ear(v)
            b = _next_ear(ear, cursor)
        if b < 0:
            b = _fallback_corner(alive, turn, tol)
        a, c = prv[b], nxt[b]
        out[n_out] = (a, b, c)
        alive[b] = False
        tree.remove(b)
        ear[b] = 0
        nxt[a], prv[c] = c, a
        ear[a] = is_ear(a)
        ear[c] = is_ear(c)
        cursor = c
    last = min(cursor, prv[cursor], nxt[cursor])  # the first of the three left, in corner order
    out[k - 3] = (prv[last], last, nxt[last])
    return out


def _next_ear(ear: bytearray, cursor: int) -> int:
    """The first ear walking the remaining polygon from `cursor` (a remaining corner), or -1.

    `ear` is 1 exactly at the remaining corners cached as ears, and the
    remaining polygon runs through its corners in index order."""
    b = ear.find(1, cursor)
    return b if b >= 0 else ear.find(1, 0, cursor)


def _fallback_corner(alive: list, turn, tol: float) -> int:
    """No proper ear: clip a straight corner (zero area, polygon unchanged) or else the most convex one."""
    best, best_turn = -1, 0.0
    for b, live in enumerate(alive):
        if not live:
            continue
        t = turn(b)
        if abs(t) <= tol:
            return b
        if best < 0 or t > best_turn or (t != t and best_turn == best_turn):  # NaN first, as argmax
            best, best_turn = b, t
    return best


#: Corners per leaf of `_CornerTree`.
_LEAF = 8


class _CornerTree:
    """A balanced k-d tree over a polygon's 2D corners, counting the remaining ones under each node.

    Nodes are numbered as a heap (node i has children 2i and 2i + 1, the
    root is 1) and all leaves sit at one depth, each holding a run of `perm`
    (the corners reordered so that every node's corners are contiguous); a
    node splits its corners at the median of its wider axis. Every node
    keeps the bounding box of its corners and how many of them remain.

    `any_inside` is the ear test's question, answered exactly as testing
    every remaining corner would: the tree only skips nodes that no corner
    passing the test can be in, with margins covering the rounding of the
    test itself.
    """

    def __init__(self, xy: np.ndarray, scale2: float):
        k = len(xy)
        depth = 0
        while (k + (1 << depth) - 1) >> depth > _LEAF:
            depth += 1
        n_nodes = 2 << depth
        lo, hi = [0] * n_nodes, [0] * n_nodes
        hi[1] = k
        for i in range(1, 1 << depth):
            mid = (lo[i] + hi[i]) // 2
            lo[2 * i], hi[2 * i], lo[2 * i + 1], hi[2 * i + 1] = lo[i], mid, mid, hi[i]
        perm = np.arange(k)
        for d in range(depth):
            first = 1 << d
            starts = np.array(lo[first : 2 * first])
            sizes = np.array(hi[first : 2 * first]) - starts
            px, py = xy[perm, 0], xy[perm, 1]
            wide_x = (np.maximum.reduceat(px, starts) - np.minimum.reduceat(px, starts)
                      >= np.maximum.reduceat(py, starts) - np.minimum.reduceat(py, starts))
            owner = np.repeat(np.arange(first), sizes)
            perm = perm[np.lexsort((np.where(wide_x[owner], px, py), owner))]
        first_leaf = 1 << depth
        starts = np.array(lo[first_leaf:])
        px, py = xy[perm, 0], xy[perm, 1]
        level = [np.minimum.reduceat(px, starts), np.maximum.reduceat(px, starts),
                 np.minimum.reduceat(py, starts), np.maximum.reduceat(py, starts)]
        boxes = [np.empty(n_nodes) for _ in range(4)]
        for d in range(depth, -1, -1):
            for box, values in zip(boxes, level):
                box[1 << d : 2 << d] = values
            pick = (np.minimum, np.maximum, np.minimum, np.maximum)
            level = [f(v[0::2], v[1::2]) for f, v in zip(pick, level)]
        self.x0, self.x1, self.y0, self.y1 = (box.tolist() for box in boxes)
        self.lo, self.hi = lo, hi
        self.count = [h - l for l, h in zip(lo, hi)]
        self.perm = perm.tolist()
        leaf_of = np.empty(k, dtype=np.int64)
        leaf_of[perm] = np.repeat(np.arange(first_leaf, 2 * first_leaf), np.array(hi[first_leaf:]) - starts)
        self.leaf_of = leaf_of.tolist()
        self.first_leaf = first_leaf
        self.xs, self.ys = xy[:, 0].tolist(), xy[:, 1].tolist()
        eps = float(np.finfo(np.float64).eps)
        # The ear test's orientation values are rounded by at most about
        # 24 eps * scale2 (coordinates within sqrt(scale2) of the centroid);
        # the pruning allows for that twice over.
        self.slack = 64.0 * eps * scale2
        self.pad = 64.0 * eps * float(np.sqrt(scale2))

    def remove(self, v: int) -> None:
        count = self.count
        i = self.leaf_of[v]
        while i:
            count[i] -= 1
            i >>= 1

    def any_inside(self, a: int, b: int, c: int, turn_b: float, tol: float, alive: list) -> bool:
        """Whether a remaining corner other than a, b, c (and not at their
        positions) lies in triangle a-b-c or within `tol` of it: each of
        cross(edge, corner - edge start) >= -tol for the edges a-b, b-c, c-a.
        `turn_b` (> tol) is cross(b - a, c - b)."""
        xs, ys = self.xs, self.ys
        xa, ya, xb, yb, xc, yc = xs[a], ys[a], xs[b], ys[b], xs[c], ys[c]
        e1x, e1y = xb - xa, yb - ya
        e2x, e2y = xc - xb, yc - yb
        e3x, e3y = xa - xc, ya - yc
        # The region passing the test is the triangle whose sides are moved
        # out to cross(edge, corner - start) = -tol; its corner beside b is
        # b + tol / turn * (e1 - e2), and likewise beside c and a. Its
        # bounding box, widened for rounding, bounds the search.
        grow = (tol + self.slack) / (0.9 * turn_b)
        pad_x = grow * max(abs(e1x - e2x), abs(e2x - e3x), abs(e3x - e1x)) + self.pad
        pad_y = grow * max(abs(e1y - e2y), abs(e2y - e3y), abs(e3y - e1y)) + self.pad
        qx0, qx1 = min(xa, xb, xc) - pad_x, max(xa, xb, xc) + pad_x
        qy0, qy1 = min(ya, yb, yc) - pad_y, max(ya, yb, yc) + pad_y
        limit = -tol - self.slack
        gx, gy = (2.0 / 3.0) * (xa + xb + xc), (2.0 / 3.0) * (ya + yb + yc)  # twice the centroid
        ntol = -tol
        x0, x1, y0, y1 = self.x0, self.x1, self.y0, self.y1
        count, lo, hi, perm, first_leaf = self.count, self.lo, self.hi, self.perm, self.first_leaf
        stack = [1] if count[1] and not (x0[1] > qx1 or x1[1] < qx0 or y0[1] > qy1 or y1[1] < qy0) else []
        while stack:
            i = stack.pop()
            # Skip a node wholly outside one side: the side's test at the
            # node's box corner where it is largest fails.
            if (e1x * ((y1[i] if e1x > 0 else y0[i]) - ya) - e1y * ((x1[i] if e1y < 0 else x0[i]) - xa) < limit
                    or e2x * ((y1[i] if e2x > 0 else y0[i]) - yb) - e2y * ((x1[i] if e2y < 0 else x0[i]) - xb) < limit
                    or e3x * ((y1[i] if e3x > 0 else y0[i]) - yc) - e3y * ((x1[i] if e3y < 0 else x0[i]) - xc) < limit):
                continue
            if i < first_leaf:
                # Children with corners left whose boxes meet the search box.
                # (Written as "not outside" so that NaN never prunes.) The
                # child nearer the triangle's centre is searched first: a
                # corner inside, if any, is found sooner.
                j, m = 2 * i, 2 * i + 1  # pushed in this order: m is searched first
                if (abs(x0[j] + x1[j] - gx) + abs(y0[j] + y1[j] - gy)
                        < abs(x0[m] + x1[m] - gx) + abs(y0[m] + y1[m] - gy)):
                    j, m = m, j
                if count[j] and not (x0[j] > qx1 or x1[j] < qx0 or y0[j] > qy1 or y1[j] < qy0):
                    stack.append(j)
                if count[m] and not (x0[m] > qx1 or x1[m] < qx0 or y0[m] > qy1 or y1[m] < qy0):
                    stack.append(m)
                continue
            for j in range(lo[i], hi[i]):
                p = perm[j]
                if not alive[p] or p == a or p == b or p == c:
                    continue
                px, py = xs[p], ys[p]
                if (px == xa and py == ya) or (px == xb and py == yb) or (px == xc and py == yc):
                    continue
                if (e1x * (py - ya) - e1y * (px - xa) >= ntol and e2x * (py - yb) - e2y * (px - xb) >= ntol
                        and e3x * (py - yc) - e3y * (px - xc) >= ntol):
                    return True
        return False
