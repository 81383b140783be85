"""Self-crossing polygons: faces whose boundary crosses itself.

A face is accepted when it is a simple polygon (its boundary does not cross
itself), weakly simple ones included: corners may repeat and edges may touch
or run along each other (a bridge edge walked twice, as exporters write
polygons with holes), since then the inside is still well defined and the
ear clipper (`triangulate`) covers it once. A bow-tie quad, a pentagram, a
polygon whose edges cross has no such inside (the even-odd and nonzero rules
disagree, and fanning it covers pixels outside it twice), so the scene
validation rejects it with the face named (docs/scene-format.md).

The test is in the face's plane, projected onto the coordinate plane most
nearly parallel to it. The plane is found from the sum of the absolute cross
products of consecutive edges, not from the Newell normal, because a
symmetric bow-tie has a zero Newell normal. Two non-adjacent edges cross
when each one's endpoints lie strictly on opposite sides of the other's line
(orientation tests beyond a relative tolerance, as the triangulator's), so
touching, collinear overlap and near-misses count as not crossing.

Faces of up to `SMALL_FACE` corners are tested all pairs at once per face
size, vectorized; larger ones (rare, up to `triangulate.MAX_FACE_CORNERS`)
by a sweep over their edges sorted along x or y, testing only pairs whose
ranges overlap on both axes.
"""

from __future__ import annotations

import numpy as np

from rasterizer.geometry.normals import cross3
# The triangulator's relative tolerance of orientation tests (against the
# squared size of the face): turns this close to zero are straight.
from rasterizer.geometry.triangulate import _STRAIGHT_RELATIVE
#: Faces up to this many corners are tested all pairs at once.
SMALL_FACE = 32
#: Faces per vectorized batch (bounds memory to a few tens of MB).
_BATCH = 4096


def crossing_faces(positions, face_indices, face_offsets) -> list[tuple[int, int, int]]:
    """(face, i, j) for each face whose edges i and j (edge i runs from corner
    i to corner i + 1, 0-based) cross; the first crossing found per face, in
    face order. Empty when every face is simple."""
    positions = np.asarray(positions, dtype=np.float64)
    face_indices = np.asarray(face_indices, dtype=np.int64)
    face_offsets = np.asarray(face_offsets, dtype=np.int64)
    sizes = np.diff(face_offsets)
    found: list[tuple[int, int, int]] = []
    for k in np.unique(sizes[sizes >= 4]):
        faces = np.flatnonzero(sizes == k)
        if k <= SMALL_FACE:
            for lo in range(0, len(faces), _BATCH):
                batch = faces[lo:lo + _BATCH]
                corners = face_indices[face_offsets[batch][:, None] + np.arange(k)]
                found += _small_faces(positions[corners], batch)
        else:
            for f in faces:
                pair = _large_face(positions[face_indices[face_offsets[f]:face_offsets[f + 1]]])
                if pair is not None:
                    found.append((int(f), *pair))
    found.sort()
    return found


def crossing_polygons(positions, faces) -> list[tuple[int, int, int]]:
    """`crossing_faces` of faces given as index sequences or an (F, k) array (a scene's or an OBJ's)."""
    from rasterizer.geometry.assemble import pack_faces

    if isinstance(faces, np.ndarray) and faces.ndim == 2:
        if faces.shape[1] <= 3:
            return []
    elif max(map(len, faces), default=0) <= 3:
        return []  # triangles cannot cross themselves
    return crossing_faces(positions, *pack_faces(faces))


def describe_crossing(k: int, i: int, j: int) -> str:
    """What is wrong with a k-gon whose edges i and j (0-based) cross, for an error message."""
    def edge(e: int) -> str:
        return f"{e + 1}-{(e + 1) % k + 1}"

    return (f"face crosses itself: its edges between corners {edge(i)} and {edge(j)} cross (corners counted "
            f"from 1); expected a simple polygon (docs/scene-format.md, \"Faces\")")


def _plane_coordinates(points: np.ndarray) -> np.ndarray:
    """(..., k, 2): the corners (..., k, 3) in the coordinate plane most nearly
    parallel to the face (the axis of the largest summed |edge x edge| dropped)."""
    edges = np.roll(points, -1, axis=-2) - points
    spread = np.abs(cross3(edges, np.roll(edges, -1, axis=-2))).sum(axis=-2)
    drop = np.argmax(spread, axis=-1)
    keep = np.array([[1, 2], [2, 0], [0, 1]])[drop]
    return np.take_along_axis(points, keep[..., None, :], axis=-1)


def _tolerance(uv: np.ndarray) -> np.ndarray:
    extent = uv.max(axis=-2) - uv.min(axis=-2)
    return _STRAIGHT_RELATIVE * np.einsum("...i,...i->...", extent, extent)


def _orient(a, b, c):
    """Twice the signed area of (a, b, c), 2D, broadcasting."""
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _cross(a, b, c, d, tol):
    """Segments a-b and c-d cross at a point inside both (strictly, beyond `tol`)."""
    o1, o2 = _orient(a, b, c), _orient(a, b, d)
    o3, o4 = _orient(c, d, a), _orient(c, d, b)
    clear = (np.abs(o1) > tol) & (np.abs(o2) > tol) & (np.abs(o3) > tol) & (np.abs(o4) > tol)
    return clear & ((o1 > 0) != (o2 > 0)) & ((o3 > 0) != (o4 > 0))


def _edge_pairs(k: int) -> np.ndarray:
    """(P, 2) the pairs i < j of non-adjacent edges of a k-gon."""
    i, j = np.triu_indices(k, 2)
    keep = ~((i == 0) & (j == k - 1))
    return np.stack([i[keep], j[keep]], axis=1)


def _small_faces(points: np.ndarray, faces: np.ndarray) -> list[tuple[int, int, int]]:
    uv = _plane_coordinates(points)  # (F, k, 2)
    k = uv.shape[1]
    nxt = np.roll(uv, -1, axis=1)
    pairs = _edge_pairs(k)
    tol = _tolerance(uv)[:, None]
    hit = _cross(uv[:, pairs[:, 0]], nxt[:, pairs[:, 0]], uv[:, pairs[:, 1]], nxt[:, pairs[:, 1]], tol)
    rows = np.flatnonzero(hit.any(axis=1))
    first = hit[rows].argmax(axis=1)
    return [(int(faces[r]), int(pairs[p, 0]), int(pairs[p, 1])) for r, p in zip(rows, first)]


def _large_face(points: np.ndarray) -> tuple[int, int] | None:
    """Sweep along one axis: each edge against the edges whose range on that
    axis starts inside its own, tested further only when their ranges on the
    other axis meet too. The axis is the one giving fewer candidate pairs
    (long horizontal edges, as in a comb with sideways teeth, overlap in x
    but not in y). A polygon whose edges overlap on both axes (a star of
    thousands of thin spikes) still has a fair share of all k^2 / 2 pairs
    as candidates: the face-size limit (`triangulate.MAX_FACE_CORNERS`)
    bounds that."""
    k = len(points)
    uv = _plane_coordinates(points)
    nxt = np.roll(uv, -1, axis=0)
    tol = _tolerance(uv)
    lows, highs = np.minimum(uv, nxt), np.maximum(uv, nxt)  # (k, 2) each edge's range on both axes
    sweeps = []
    for axis in (0, 1):
        order = np.argsort(lows[:, axis], kind="stable")
        # Edge order[s] pairs with order[s + 1 : end[s]]: those starting before it ends.
        end = np.searchsorted(lows[order, axis], highs[order, axis], side="right")
        count = np.maximum(end - np.arange(1, k + 1), 0)
        sweeps.append((int(count.sum()), axis, order, count))
    _, axis, order, count = min(sweeps, key=lambda sweep: sweep[:2])
    other_lo, other_hi = lows[:, 1 - axis], highs[:, 1 - axis]
    starts = np.concatenate([[0], np.cumsum(count)])
    best = None
    step = 1 << 20  # candidate pairs per chunk
    s0 = 0
    while s0 < k:
        s1 = int(np.searchsorted(starts, starts[s0] + step, side="right"))
        s1 = max(s1 - 1, s0 + 1)
        seg = np.arange(s0, s1)
        n = count[seg]
        first = np.repeat(seg, n)
        second = np.repeat(seg + 1 - starts[seg], n) + starts[s0] + np.arange(int(n.sum()))
        i, j = order[first], order[second]
        # Edges that cross overlap on the other axis too (the crossing point
        # lies in both ranges; a crossing beyond the tolerance has exact
        # orientation signs), and that test is far cheaper than `_cross`.
        overlap = (other_lo[i] <= other_hi[j]) & (other_lo[j] <= other_hi[i])
        i, j = i[overlap], j[overlap]
        i, j = np.minimum(i, j), np.maximum(i, j)
        adjacent = (j - i == 1) | ((i == 0) & (j == k - 1))
        i, j = i[~adjacent], j[~adjacent]
        hit = _cross(uv[i], nxt[i], uv[j], nxt[j], tol)
        if hit.any():
            pairs = sorted(zip(i[hit].tolist(), j[hit].tolist()))
            if best is None or pairs[0] < best:
                best = pairs[0]
        s0 = s1
    return best
