"""Texture seams: a vertex with one texture coordinate per side becomes one vertex per side.

OBJ gives texture coordinates per face corner (`f v/vt`), and a vertex on a
seam of the unwrapped surface (the line where a sphere's map wraps round, a
box's cut edges) has a different `vt` in the faces on either side. The
renderer interpolates attributes per vertex, so such a vertex is split: one
copy per distinct (vertex, texture coordinate) pair, each keeping the
vertex's position, normal and colour. The normals were computed (or taken)
before the split, on the whole mesh, so a seam is not a crease: both copies
shade alike and the seam shows only where the texture itself is
discontinuous.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rasterizer.geometry.mesh import Mesh

__all__ = ["split_texture_seams"]


def split_texture_seams(mesh: Mesh, corner_uv: np.ndarray, uv_table: np.ndarray) -> Mesh:
    """`mesh` with per-vertex `uvs`, its vertices split where their corners'
    texture coordinates differ.

    `corner_uv` (C,) int64: per corner of `mesh.face_indices` (the same
    order), a row of `uv_table` (N, 2), or -1 for none (that corner gets
    (0, 0)). Vertices used by no face are dropped. A mesh whose corners
    agree at every vertex keeps its vertex order.
    """
    corner_uv = np.asarray(corner_uv, dtype=np.int64)
    if corner_uv.shape != mesh.face_indices.shape:
        raise ValueError(f"corner_uv must have one entry per face corner ({len(mesh.face_indices)}), "
                         f"got shape {corner_uv.shape}")
    table = np.concatenate([np.zeros((1, 2)), np.asarray(uv_table, dtype=np.float64).reshape(-1, 2)])
    n_rows = len(table)  # row 0: "no texture coordinate"
    slot = corner_uv + 1
    if len(slot) and (int(slot.min()) < 0 or int(slot.max()) >= n_rows):
        raise ValueError(f"corner_uv must lie in [-1, {n_rows - 1})")
    n_vertices = mesh.n_vertices
    # One new vertex per distinct (vertex, texture coordinate row) pair of the corners.
    corner_key = mesh.face_indices * n_rows + slot
    keys, corner_new = np.unique(corner_key, return_inverse=True)
    source = keys // n_rows
    uvs = table[keys % n_rows]
    if len(keys) == n_vertices and np.array_equal(source, np.arange(n_vertices)):
        # No seam and every vertex used: the same vertices, now with uvs.
        uvs.flags.writeable = False
        return dataclasses.replace(mesh, uvs=uvs)
    # Each triangle corner is a corner of its face with the same vertex: find
    # it by (face, vertex) among the sorted corner keys (the first such corner
    # if a degenerate face repeats the vertex).
    counts = np.diff(mesh.face_offsets)
    corner_face = np.repeat(np.arange(mesh.n_faces, dtype=np.int64), counts)
    face_vertex = corner_face * n_vertices + mesh.face_indices
    order = np.argsort(face_vertex, kind="stable")
    tri_key = mesh.triangle_face[:, None] * n_vertices + mesh.triangles
    at = np.searchsorted(face_vertex[order], tri_key)
    triangles = corner_new[order[at]].reshape(mesh.triangles.shape).astype(np.int64)
    colors = None if mesh.colors is None else mesh.colors[source]
    return dataclasses.replace(
        mesh,
        positions=mesh.positions[source],
        normals=mesh.normals[source],
        colors=colors,
        face_indices=corner_new.astype(np.int64),
        triangles=triangles,
        uvs=uvs,
    )
