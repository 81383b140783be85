"""Which face corners share a vertex normal: smoothing groups, the crease angle and given normals.

A mesh stores one normal per vertex, so a vertex where the surface has a
crease (the corner of a box) must become several vertices at the same
position, one per smooth fan of faces around it. `split_corners` decides
which corners of a mesh's faces share a vertex and returns the new vertex
of every corner; `normals.vertex_normals` then averages the face normals
over those new vertices.

The rule (docs/scene-format.md, "Smoothing"): two faces that share an edge
are joined across it, at both of its ends, when

- neither brings its own normals (OBJ `vn`),
- both are in the same smoothing group, and not in the flat group
  (`FLAT`, OBJ `s off` / `s 0`), and
- the angle between their face normals is at most the group's crease angle
  (`UNGROUPED` faces, those of a mesh or file with no smoothing groups,
  use `crease_angle`; the groups of a file, `group_crease_angle`); 180
  joins every such pair, 0 none.

The corners at one vertex that are joined by a chain of such edges are one
smooth fan and share one vertex normal: a finely tessellated cone or
cylinder stays smooth all the way round though its far sides are more than
the crease angle apart, as in Blender's auto smooth and most modellers. Two
faces touching at a vertex only (no edge) never share it. Where more than
two faces meet at one edge (non-manifold), each is compared with the next
one along the edge in face order, not with all of them. Degenerate faces
(zero normal) are joined to nothing. Corners with given normals share a
vertex when their vertex and their normal's value are the same.

Vectorized, no Python loop over corners or vertices: the edges are matched
by one sort of their vertex pairs, and the joined corners are labelled by
connected components with hook-to-smaller-root and pointer jumping rounds
(each a few whole-array passes; a fan of k corners needs about log k of
them). Every component's label ends as its smallest corner index whatever
order the hooks land in, so the result is deterministic. Numbering: the
first fan of every vertex (by its smallest corner index) keeps the vertex's
index, and the other fans are appended after the last vertex in the order
of their smallest corner index, so a mesh without creases keeps its
vertices exactly, and its normals bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The crease angle (degrees) of meshes that set none: edges sharper than
#: this are creased, so a box is a box and a sphere stays smooth.
DEFAULT_CREASE_ANGLE = 60.0
#: Smoothing group of a face that shares no vertex normal (OBJ `s off`, `s 0`).
FLAT = -1
#: Smoothing group of faces outside any group (a mesh or file that names none).
UNGROUPED = 0


@dataclass(frozen=True, eq=False)
class CornerSplit:
    """The vertex each face corner uses after splitting at creases.

    `corner_vertex` (C,) int64: the new vertex of every entry of the mesh's
    `face_indices`; `source` (V',) int64: the original vertex each new one
    copies (`source[:V]` is `arange(V)`)."""

    corner_vertex: np.ndarray
    source: np.ndarray

    @property
    def n_vertices(self) -> int:
        return len(self.source)


def _joined_edges(face_indices, face_offsets, n_vertices, face_normals, face_group, crease_cos, group_cos,
                  given_face):
    """The pairs of corners (u, v) at one vertex that the rule joins, two per joined edge."""
    n_corners = len(face_indices)
    sizes = np.diff(face_offsets)
    corner_face = np.repeat(np.arange(len(sizes), dtype=np.int64), sizes)
    # The next corner of each corner's face (cyclic): edge c runs from corner c to nxt[c].
    nxt = np.arange(1, n_corners + 1, dtype=np.int64)
    if n_corners:
        nxt[face_offsets[1:] - 1] = face_offsets[:-1]
    a = face_indices
    b = face_indices[nxt]
    # Edges that can join anything: not from a flat, degenerate or given-normal face, not a
    # zero-length edge (a repeated vertex).
    degenerate = ~(face_normals != 0.0).any(axis=1)
    usable_face = (face_group != FLAT) & ~degenerate
    if given_face is not None:
        usable_face &= ~given_face
    unusable = ~usable_face[corner_face]
    unusable |= a == b
    # Match equal undirected edges: sort by (lo, hi), stable, so ties keep face order. An
    # unusable edge gets a key of its own (negative), so it matches nothing. (lo, hi) as one
    # int64 key: V < 2**31 for any mesh that fits in memory.
    key = np.minimum(a, b)
    key *= n_vertices
    key += np.maximum(a, b)
    del b
    key[unusable] = -1 - np.flatnonzero(unusable)
    del unusable
    order = np.argsort(key, kind="stable")
    key = key[order]
    same = key[1:] == key[:-1]
    del key
    e1, e2 = order[:-1][same], order[1:][same]
    del order, same
    f1, f2 = corner_face[e1], corner_face[e2]
    g1 = face_group[f1]
    keep = (f1 != f2) & (g1 == face_group[f2])
    if not keep.all():
        e1, e2, f1, f2, g1 = e1[keep], e2[keep], f1[keep], f2[keep], g1[keep]
    # The angle test on the dot product of the two face normals, by components.
    cos = face_normals[:, 0].take(f1) * face_normals[:, 0].take(f2)
    cos += face_normals[:, 1].take(f1) * face_normals[:, 1].take(f2)
    cos += face_normals[:, 2].take(f1) * face_normals[:, 2].take(f2)
    keep = cos >= (np.where(g1 == UNGROUPED, crease_cos, group_cos) if (g1 != UNGROUPED).any() else crease_cos)
    e1, e2 = e1[keep], e2[keep]
    # Corner of face 1 at the edge's start a = face_indices[e1] and at its end:
    # face 2 runs the same edge the other way (consistent winding) or the same way.
    n1, n2 = nxt[e1], nxt[e2]
    reversed_ = a[e2] != a[e1]
    u = np.concatenate([e1, n1])
    v = np.concatenate([np.where(reversed_, n2, e2), np.where(reversed_, e2, n2)])
    return u, v


def _components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Label of every node 0..n-1 of the graph with edges (u, v): the smallest node of its component."""
    label = np.arange(n, dtype=np.int64)
    while len(u):
        ru, rv = label[u], label[v]
        differ = ru != rv
        if not differ.any():
            break
        ru, rv = ru[differ], rv[differ]
        u, v = u[differ], v[differ]
        # Hook the larger root under the smaller: every pointer goes to a smaller node of the
        # same component, so the forest has no cycle whichever of several hooks lands last.
        label[np.maximum(ru, rv)] = np.minimum(ru, rv)
        # Pointer jumping until every node points at its root.
        while True:
            up = label[label]
            if np.array_equal(up, label):
                break
            label = up
    return label


def _radians_cos(angle_degrees: float) -> float:
    """The cosine a face-normal dot product must reach: -inf at 180 (always), +inf at 0 (never)."""
    if angle_degrees >= 180.0:
        return -math.inf
    if angle_degrees <= 0.0:
        return math.inf
    return math.cos(math.radians(angle_degrees))


def split_corners(
    face_indices,
    face_offsets,
    n_vertices: int,
    face_normals,
    face_group=None,
    crease_angle: float = DEFAULT_CREASE_ANGLE,
    group_crease_angle: float = 180.0,
    corner_normal_id=None,
) -> CornerSplit:
    """The new vertex of every corner (module docstring).

    face_normals: (F, 3) unit plane normals (zero for degenerate faces).
    face_group: (F,) int64 smoothing group per face (`FLAT`, `UNGROUPED` or
    a group number > 0); None: every face `UNGROUPED`.
    crease_angle, group_crease_angle: degrees in [0, 180].
    corner_normal_id: (C,) int64, per corner the id of its given normal (equal
    ids for equal normals), -1 where the normal is to be computed; a face's
    corners are either all given or all computed. None: none given.
    """
    face_indices = np.asarray(face_indices, dtype=np.int64)
    face_offsets = np.asarray(face_offsets, dtype=np.int64)
    face_normals = np.asarray(face_normals, dtype=np.float64)
    n_faces = len(face_offsets) - 1
    n_corners = len(face_indices)
    if face_group is None:
        face_group = np.zeros(n_faces, dtype=np.int64)
    face_group = np.asarray(face_group, dtype=np.int64)
    given_face = None
    if corner_normal_id is not None:
        corner_normal_id = np.asarray(corner_normal_id, dtype=np.int64)
        given_face = corner_normal_id[face_offsets[:-1]] >= 0 if n_faces else np.zeros(0, dtype=bool)
        if not given_face.any():
            given_face = None

    u, v = _joined_edges(face_indices, face_offsets, n_vertices, face_normals, face_group,
                         _radians_cos(crease_angle), _radians_cos(group_crease_angle), given_face)
    label = _components(n_corners, u, v)
    if given_face is not None:
        # Given normals: corners with the same vertex and normal are one vertex,
        # labelled (as the fans are) by their smallest corner index.
        given = np.flatnonzero(corner_normal_id >= 0)
        order = given[np.lexsort((corner_normal_id[given], face_indices[given]))]  # stable: ascending corners
        starts = np.ones(len(order), dtype=bool)
        starts[1:] = (face_indices[order[1:]] != face_indices[order[:-1]]) | (
            corner_normal_id[order[1:]] != corner_normal_id[order[:-1]])
        label[order] = order[starts][np.cumsum(starts) - 1]

    # Number the fans: roots are the corners that label themselves (smallest of their fan).
    roots = np.flatnonzero(label == np.arange(n_corners))
    root_vertex = face_indices[roots]
    first_of_vertex = np.zeros(len(roots), dtype=bool)
    _, first = np.unique(root_vertex, return_index=True)  # the first (smallest) root of each vertex
    first_of_vertex[first] = True
    new_id = np.empty(len(roots), dtype=np.int64)
    new_id[first_of_vertex] = root_vertex[first_of_vertex]
    extra = ~first_of_vertex
    new_id[extra] = n_vertices + np.arange(int(extra.sum()), dtype=np.int64)
    root_new = np.empty(n_corners, dtype=np.int64)
    root_new[roots] = new_id
    corner_vertex = root_new[label]
    source = np.concatenate([np.arange(n_vertices, dtype=np.int64), root_vertex[extra]])
    return CornerSplit(corner_vertex=corner_vertex, source=source)
