"""Face normals by Newell's method and vertex normals averaged over faces.

Faces are packed polygons (see `rasterizer.geometry.mesh`): the corners of
face f are `face_indices[face_offsets[f]:face_offsets[f + 1]]`. Everything
here is vectorized over all corners at once (no Python loop over faces) and
works on component rows (structure of arrays), so the face and vertex
normals of a million triangles take about a second.

Newell's method: the vector area of a polygon is half the sum over its edges
of cross(p_i, p_{i+1}); for a planar polygon it is the plane normal times the
area, for a non-planar one the normal of the best-fitting plane, and it
handles concave polygons and collinear vertices without special cases. The
corners are taken relative to the face centroid first, which keeps the sum
accurate far from the origin (no cancellation of large coordinates).

Vertex normals follow seed 004_e399e93550d2857a.txt ("Gouraud shading": "the
normal at a vertex [is] the normalized average of the normals of the polygons
that share the vertex"). That plain average ("uniform") depends on how a
surface happens to be cut into polygons: splitting one quad into two
triangles doubles its vote. The default here is therefore "angle", the
weighting of Thürmer and Wüthrich (1998): each face contributes its normal
times the angle of its corner at the vertex, which depends only on the
surface shape around the vertex, so a polygon and any triangulation of it give
the same vertex normals. "area" (normal times polygon area) is offered for
meshes whose large faces should dominate.

Where faces must not share a normal (smoothing groups, the crease angle),
`face_and_vertex_normals` takes a split of the vertices (`creases`) and
sums each corner into its new vertex.

Nothing here ever returns NaN: degenerate faces get a zero normal, and a
vertex whose weighted sum vanishes falls back to the normal of an incident
non-degenerate face, or to +z when it has none.
"""

from __future__ import annotations

import numpy as np

#: Vertex-normal weightings accepted by `vertex_normals`.
WEIGHTINGS = ("angle", "area", "uniform")

#: Relative size below which a vector area counts as zero: a few hundred ulps
#: of the face's squared extent, far above the rounding of the Newell sum
#: (about one ulp per corner) and far below any face a model means to draw.
_DEGENERATE_RELATIVE = 256.0 * np.finfo(np.float64).eps

#: Fallback normal for a vertex no non-degenerate face touches.
_FALLBACK_NORMAL = np.array([0.0, 0.0, 1.0])


def corner_faces(face_offsets: np.ndarray) -> np.ndarray:
    """The face each corner (entry of `face_indices`) belongs to, (C,) int64."""
    face_offsets = np.asarray(face_offsets, dtype=np.int64)
    sizes = np.diff(face_offsets)
    return np.repeat(np.arange(len(sizes), dtype=np.int64), sizes)


def corner_neighbours(face_offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For every corner, the positions in `face_indices` of the next and previous corner of its face (cyclic)."""
    face_offsets = np.asarray(face_offsets, dtype=np.int64)
    n_corners = int(face_offsets[-1]) if len(face_offsets) else 0
    starts, ends = face_offsets[:-1], face_offsets[1:] - 1
    nxt = np.arange(1, n_corners + 1, dtype=np.int64)
    prv = np.arange(-1, n_corners - 1, dtype=np.int64)
    if n_corners:
        nxt[ends] = starts
        prv[starts] = ends
    return nxt, prv


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the last axis of (..., 3) arrays.

    Written out by components: about ten times faster than `np.cross`, whose
    general axis handling dominates the cost on million-corner arrays.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b, np.float64))
    np.multiply(a1, b2, out=out[..., 0])
    out[..., 0] -= a2 * b1
    np.multiply(a2, b0, out=out[..., 1])
    out[..., 1] -= a0 * b2
    np.multiply(a0, b1, out=out[..., 2])
    out[..., 2] -= a1 * b0
    return out


def _cross_soa(a, b) -> np.ndarray:
    """Cross product of vectors stored as (3, N) component rows."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class _Corners:
    """Every corner's position and its next and previous corner's, as (3, C) component rows.

    Structure of arrays: gathers and arithmetic on contiguous component rows
    are several times faster than on (C, 3) rows. Meshes whose faces all have
    the same size k take a reshape-based path; mixed meshes use index arrays.
    """

    def __init__(self, positions, face_indices, face_offsets):
        positions = np.asarray(positions, dtype=np.float64)
        self.face_indices = np.asarray(face_indices, dtype=np.int64)
        self.face_offsets = np.asarray(face_offsets, dtype=np.int64)
        self.n_faces = len(self.face_offsets) - 1
        sizes = np.diff(self.face_offsets)
        self.sizes = sizes
        self.k = int(sizes[0]) if len(sizes) and np.all(sizes == sizes[0]) else 0
        columns = [np.ascontiguousarray(positions[:, c]) for c in range(3)]
        if self.k:
            idx = self.face_indices.reshape(self.n_faces, self.k)
            p = np.stack([col.take(idx) for col in columns])  # (3, F, k)
            self.p = p.reshape(3, -1)
            self.next = np.concatenate([p[:, :, 1:], p[:, :, :1]], axis=2).reshape(3, -1)
            self.prev = np.concatenate([p[:, :, -1:], p[:, :, :-1]], axis=2).reshape(3, -1)
            self.faces_of = None
        else:
            nxt, prv = corner_neighbours(self.face_offsets)
            self.p = np.stack([col.take(self.face_indices) for col in columns])
            self.next = self.p[:, nxt]
            self.prev = self.p[:, prv]
            self.faces_of = corner_faces(self.face_offsets)

    def face_sum(self, values: np.ndarray) -> np.ndarray:
        """Sum per-corner rows (m, C) over each face -> (m, F)."""
        if self.k:
            return values.reshape(len(values), self.n_faces, self.k).sum(axis=2)
        return np.stack([np.bincount(self.faces_of, weights=row, minlength=self.n_faces) for row in values])

    def to_corners(self, values: np.ndarray) -> np.ndarray:
        """Spread per-face rows (m, F) to every corner of the face -> (m, C)."""
        if self.k:
            return np.repeat(values, self.k, axis=1)
        return values[:, self.faces_of]


def _newell(corners: _Corners) -> tuple[np.ndarray, np.ndarray]:
    """Newell vectors (3, F) and squared extents (F,) of every face."""
    centroid = corners.face_sum(corners.p) / np.maximum(corners.sizes, 1)
    c = corners.to_corners(centroid)
    q, q_next = corners.p - c, corners.next - c
    # Newell's method: sum of cross(q_i, q_{i+1}) over the polygon's edges.
    vec = corners.face_sum(_cross_soa(q, q_next))
    extent = corners.face_sum((q * q).sum(axis=0, keepdims=True))[0]
    return vec, extent


def newell_vectors(positions, face_indices, face_offsets) -> tuple[np.ndarray, np.ndarray]:
    """Raw Newell sums (twice the vector area) per face (F, 3), and each face's squared extent (F,).

    Corners are taken relative to the face centroid. The extent (sum of
    squared corner distances from the centroid) is the scale the degeneracy
    tests compare against.
    """
    if len(face_offsets) <= 1:
        return np.zeros((0, 3)), np.zeros(0)
    vec, extent = _newell(_Corners(positions, face_indices, face_offsets))
    return np.ascontiguousarray(vec.T), extent


def _unit_or_zero(vec: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normalize columns of `vec` (3, N); those negligible against `scale` become zero."""
    with np.errstate(over="ignore", invalid="ignore"):
        length = np.sqrt((vec * vec).sum(axis=0))
    ok = np.isfinite(length) & (length > _DEGENERATE_RELATIVE * scale) & (length > 0.0)
    out = np.zeros_like(vec)
    out[:, ok] = vec[:, ok] / length[ok]
    return out, ok


def polygon_normals(positions, face_indices, face_offsets) -> np.ndarray:
    """Unit plane normal of every face by Newell's method, (F, 3) float64.

    The normal points to the side from which the face's vertices run
    counter-clockwise (right-hand rule). Degenerate faces (zero area,
    collinear or coincident vertices) get the zero vector.
    """
    if len(face_offsets) <= 1:
        return np.zeros((0, 3))
    vec, extent = _newell(_Corners(positions, face_indices, face_offsets))
    normals, _ = _unit_or_zero(vec, extent)
    return np.ascontiguousarray(normals.T)


def polygon_areas(positions, face_indices, face_offsets) -> np.ndarray:
    """Area of every face (half the length of its Newell vector), (F,) float64."""
    vec, _ = newell_vectors(positions, face_indices, face_offsets)
    return 0.5 * np.sqrt((vec * vec).sum(axis=1))


def _corner_angles(corners: _Corners) -> np.ndarray:
    e1 = corners.next - corners.p
    e2 = corners.prev - corners.p
    cr = _cross_soa(e1, e2)
    # atan2(|e1 x e2|, e1 . e2): accurate for tiny and near-straight angles,
    # where acos of a normalized dot product is not, and 0 (not NaN) for
    # zero-length edges.
    return np.arctan2(np.sqrt((cr * cr).sum(axis=0)), (e1 * e2).sum(axis=0))


def corner_angles(positions, face_indices, face_offsets) -> np.ndarray:
    """Interior angle (radians, in [0, pi]) of every corner, (C,) float64."""
    if len(face_offsets) <= 1:
        return np.zeros(0)
    return _corner_angles(_Corners(positions, face_indices, face_offsets))


def vertex_normals(
    positions,
    face_indices,
    face_offsets,
    face_normals,
    weighting: str = "angle",
) -> np.ndarray:
    """Unit vertex normals averaged from the normals of the faces sharing each vertex, (V, 3).

    weighting:
      "angle"   (default) face normal times the corner angle at the vertex
                (Thürmer-Wüthrich): independent of how polygons are split.
      "area"    face normal times the face's area.
      "uniform" the plain average of seed 004_e399e93550d2857a.txt (Gouraud).

    Vertices with a vanishing sum (isolated vertices, only degenerate faces,
    opposite faces cancelling) get the normal of an incident non-degenerate
    face, or (0, 0, 1) if there is none.
    """
    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown vertex-normal weighting {weighting!r}; expected one of {WEIGHTINGS}")
    n_vertices = len(positions)
    if len(face_offsets) <= 1:
        return np.tile(_FALLBACK_NORMAL, (n_vertices, 1))
    return _vertex_normals(_Corners(positions, face_indices, face_offsets), n_vertices, face_normals, weighting)


def face_and_vertex_normals(positions, face_indices, face_offsets, weighting: str = "angle", split=None):
    """`polygon_normals` and `vertex_normals` together, sharing one gather of the corners.

    split: None, or a function of the face normals giving the
    `creases.CornerSplit` the vertex normals are averaged over: each
    corner's weighted face normal is added to its new vertex
    (`split.corner_vertex`), and a new vertex with a vanishing sum gets the
    normal of a face of its fan, else of any face at its original vertex;
    then (face normals, (split.n_vertices, 3) vertex normals, the split). It
    runs after the gathered corner positions are dropped, so its arrays and
    theirs are not held at once."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"unknown vertex-normal weighting {weighting!r}; expected one of {WEIGHTINGS}")
    n_vertices = len(positions)
    if len(face_offsets) <= 1:
        face_normals = np.zeros((0, 3))
        if split is None:
            return face_normals, np.tile(_FALLBACK_NORMAL, (n_vertices, 1))
        corner_split = split(face_normals)
        return face_normals, np.tile(_FALLBACK_NORMAL, (corner_split.n_vertices, 1)), corner_split
    corners = _Corners(positions, face_indices, face_offsets)
    vec, extent = _newell(corners)
    face_normals = np.ascontiguousarray(_unit_or_zero(vec, extent)[0].T)
    if split is None:
        return face_normals, _vertex_normals(corners, n_vertices, face_normals, weighting)
    del vec, extent
    corner_normal, weight = _corner_weights(corners, face_normals, weighting)
    corner_source = corners.face_indices
    del corners  # the gathered corner positions, before the split's own arrays
    corner_split = split(face_normals)
    normals = _summed_normals(corner_source, corner_split.n_vertices, corner_normal, weight, corner_split)
    return face_normals, normals, corner_split


def _vertex_normals(corners: _Corners, n_vertices: int, face_normals, weighting: str) -> np.ndarray:
    corner_normal, weight = _corner_weights(corners, face_normals, weighting)
    return _summed_normals(corners.face_indices, n_vertices, corner_normal, weight)


def _corner_weights(corners: _Corners, face_normals, weighting: str) -> tuple[np.ndarray, np.ndarray]:
    """Every corner's face normal (3, C) and the weight it is added with (C,)."""
    corner_normal = corners.to_corners(np.asarray(face_normals, dtype=np.float64).T)  # (3, C)
    if weighting == "angle":
        weight = _corner_angles(corners)
    elif weighting == "area":
        vec, _ = _newell(corners)
        weight = corners.to_corners(0.5 * np.sqrt((vec * vec).sum(axis=0, keepdims=True)))[0]
    else:
        weight = np.ones(len(corners.face_indices))
    return corner_normal, np.where(np.isfinite(weight), weight, 0.0)


def _summed_normals(corner_source, n_vertices: int, corner_normal, weight, split=None) -> np.ndarray:
    """The weighted face normals summed at each vertex, normalized; `corner_source`: every corner's original vertex."""
    # The vertex each corner adds its face normal to: its own, or its fan's after a split.
    face_indices = corner_source if split is None else split.corner_vertex
    total = np.stack(
        [np.bincount(face_indices, weights=weight * row, minlength=n_vertices) for row in corner_normal]
    )
    # The scale a sum must beat to count as non-zero: the total weight that
    # went into it, so exact cancellation (a two-sided sheet) is caught.
    weight_sum = np.bincount(face_indices, weights=weight, minlength=n_vertices)
    normals, ok = _unit_or_zero(total, weight_sum)
    normals = np.ascontiguousarray(normals.T)

    if not ok.all():
        # Fallback: the normal of any incident non-degenerate face ...
        fallback = np.tile(_FALLBACK_NORMAL, (n_vertices, 1))
        good_corner = (corner_normal * corner_normal).sum(axis=0) > 0.0
        fallback[face_indices[good_corner]] = corner_normal[:, good_corner].T
        if split is not None:
            # A fan of only degenerate faces: a face at the same original vertex.
            in_fan = np.zeros(n_vertices, dtype=bool)
            in_fan[face_indices[good_corner]] = True
            at_source = np.tile(_FALLBACK_NORMAL, (n_vertices, 1))
            at_source[corner_source[good_corner]] = corner_normal[:, good_corner].T
            fallback[~in_fan] = at_source[split.source[~in_fan]]
        # ... or +z when no such face touches the vertex.
        normals[~ok] = fallback[~ok]
    return normals
