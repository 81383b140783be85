"""Assemble a `Mesh` from polygons: the one place a Mesh is made.

`mesh_from_packed` checks the packed faces, triangulates them
(`triangulate`), computes Newell face normals and, unless the caller brings
its own, angle-weighted vertex normals (`normals`). Given vertex normals are
normalized; any that are zero-length or not finite are replaced by the
computed ones, so every Mesh has unit, finite normals. The primitives build
on it; `geometry.build` turns a scene's `MeshSpec` into a Mesh through it.
"""

from __future__ import annotations

from itertools import chain
from typing import Sequence

import numpy as np

from rasterizer.geometry.creases import DEFAULT_CREASE_ANGLE, split_corners
from rasterizer.geometry.mesh import Mesh
from rasterizer.geometry.normals import face_and_vertex_normals, polygon_normals
from rasterizer.geometry.triangulate import triangulate


def pack_faces(faces) -> tuple[np.ndarray, np.ndarray]:
    """Faces as a sequence of index sequences, or an (F, k) int array -> (face_indices, face_offsets)."""
    if isinstance(faces, np.ndarray):
        if faces.ndim != 2:
            raise ValueError(f"a face array must be (F, k), got shape {faces.shape}")
        n_faces, k = faces.shape
        return (
            np.ascontiguousarray(faces, dtype=np.int64).reshape(-1),
            np.arange(n_faces + 1, dtype=np.int64) * k,
        )
    faces = list(faces)
    sizes = np.fromiter(map(len, faces), dtype=np.int64, count=len(faces))
    offsets = np.zeros(len(faces) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offsets[1:])
    if len(faces) and np.all(sizes == sizes[0]):
        # One array conversion is much faster than a flattening iterator.
        indices = np.asarray(faces, dtype=np.int64).reshape(-1)
    else:
        indices = np.fromiter(chain.from_iterable(faces), dtype=np.int64, count=int(offsets[-1]))
    return indices, offsets


def mesh_from_polygons(positions, faces: Sequence[Sequence[int]] | np.ndarray, normals=None, **smoothing) -> Mesh:
    """A Mesh from vertex positions (V, 3), polygon faces (each >= 3 indices) and optional normals (V, 3);
    `smoothing`: the keyword arguments of `mesh_from_packed` that split vertices at creases."""
    face_indices, face_offsets = pack_faces(faces)
    return mesh_from_packed(positions, face_indices, face_offsets, normals, **smoothing)


def mesh_from_packed(
    positions,
    face_indices,
    face_offsets,
    normals=None,
    weighting: str = "angle",
    *,
    crease_angle: float | None = None,
    face_group=None,
    group_crease_angle: float = 180.0,
    corner_normal_index=None,
    normal_table=None,
    colors=None,
    uvs=None,
) -> Mesh:
    """A Mesh from packed faces (see `rasterizer.geometry.mesh`); vertex normals computed when not given.

    Without `crease_angle`, `face_group` and `corner_normal_index` every
    vertex gets one normal, averaged over all its faces (or given). With any
    of them, vertices are split where the faces around them do not share a
    normal (`geometry.creases`: smoothing groups `face_group` (F,), the
    crease angle in degrees for ungrouped faces, default
    `creases.DEFAULT_CREASE_ANGLE`, and `group_crease_angle` for grouped
    ones), and corners may bring their own normals: `corner_normal_index`
    (C,) int64, per entry of `face_indices` a row of `normal_table` (N, 3)
    or -1 for a computed normal (a face is given whole or not at all; a
    face with a zero or non-finite given normal is computed). The split
    mesh's vertices are the original ones followed by the copies
    (`creases.CornerSplit`); `face_indices` and `triangles` use them.
    `colors` (V, 3): linear RGB per vertex, finite, travelling with the
    vertices (a split copy has its original's colour). `uvs` (V, 2):
    texture coordinates per vertex, finite, travelling the same way.
    """
    split_asked = crease_angle is not None or face_group is not None or corner_normal_index is not None
    if split_asked and normals is not None:
        raise ValueError("per-vertex normals and a crease split exclude each other: give corner normals instead")
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions must be (V, 3), got shape {positions.shape}")
    if not np.all(np.isfinite(positions)):
        raise ValueError("positions must be finite")
    face_indices = np.ascontiguousarray(face_indices, dtype=np.int64).reshape(-1)
    face_offsets = np.ascontiguousarray(face_offsets, dtype=np.int64).reshape(-1)
    if len(face_offsets) == 0 or face_offsets[0] != 0 or face_offsets[-1] != len(face_indices):
        raise ValueError("face_offsets must start at 0 and end at len(face_indices)")
    sizes = np.diff(face_offsets)
    if np.any(sizes < 3):
        raise ValueError(f"face {int(np.argmax(sizes < 3))} has fewer than 3 vertices")
    if len(face_indices) and (face_indices.min() < 0 or face_indices.max() >= len(positions)):
        raise ValueError(f"face indices must lie in [0, {len(positions)})")

    if colors is not None:
        colors = np.ascontiguousarray(colors, dtype=np.float64)
        if colors.shape != positions.shape:
            raise ValueError(f"colors must be (V, 3) like positions, got shape {colors.shape}")
        if not np.all(np.isfinite(colors)):
            raise ValueError("colors must be finite")
    if uvs is not None:
        uvs = np.ascontiguousarray(uvs, dtype=np.float64)
        if uvs.shape != (len(positions), 2):
            raise ValueError(f"uvs must be (V, 2), one per position, got shape {uvs.shape}")
        if not np.all(np.isfinite(uvs)):
            raise ValueError("uvs must be finite")

    triangles, triangle_face = triangulate(positions, face_indices, face_offsets)
    if split_asked:
        return _split_mesh(positions, face_indices, face_offsets, triangles, triangle_face, weighting,
                           DEFAULT_CREASE_ANGLE if crease_angle is None else crease_angle, face_group,
                           group_crease_angle, corner_normal_index, normal_table, colors, uvs)
    if normals is None:
        face_normals, vnormals = face_and_vertex_normals(positions, face_indices, face_offsets, weighting)
    else:
        given = np.array(normals, dtype=np.float64)
        if given.shape != positions.shape:
            raise ValueError(f"normals must be (V, 3) like positions, got shape {given.shape}")
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            # Divide by the largest component first so huge normals do not overflow.
            largest = np.abs(given).max(axis=1, initial=0.0)
            scaled = given / largest[:, None]
            length = np.sqrt(np.einsum("ij,ij->i", scaled, scaled))
        usable = np.isfinite(largest) & (largest > 0.0) & np.isfinite(length)
        if usable.all():
            face_normals = polygon_normals(positions, face_indices, face_offsets)
            vnormals = scaled / length[:, None]
        else:
            # Zero-length or non-finite given normals: computed ones instead.
            face_normals, vnormals = face_and_vertex_normals(positions, face_indices, face_offsets, weighting)
            vnormals[usable] = scaled[usable] / length[usable, None]
    return Mesh(
        positions=positions,
        face_indices=face_indices,
        face_offsets=face_offsets,
        triangles=triangles,
        triangle_face=triangle_face,
        normals=vnormals,
        face_normals=face_normals,
        colors=colors,
        uvs=uvs,
    )


def _unit_rows(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of (N, 3) `vectors` as unit vectors, and which could be (finite, not zero):
    divided by the largest component first, so huge normals do not overflow."""
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        largest = np.abs(vectors).max(axis=1, initial=0.0)
        scaled = vectors / largest[:, None]
        length = np.sqrt(np.einsum("ij,ij->i", scaled, scaled))
        unit = scaled / length[:, None]
    return unit, np.isfinite(largest) & (largest > 0.0) & np.isfinite(length)


def _split_mesh(positions, face_indices, face_offsets, triangles, triangle_face, weighting, crease_angle,
                face_group, group_crease_angle, corner_normal_index, normal_table, colors=None, uvs=None) -> Mesh:
    """A Mesh whose vertices are split where faces do not share a normal (`mesh_from_packed`)."""
    n_vertices = len(positions)
    n_faces = len(face_offsets) - 1
    if face_group is not None:
        face_group = np.ascontiguousarray(face_group, dtype=np.int64).reshape(-1)
        if len(face_group) != n_faces:
            raise ValueError(f"face_group must have one entry per face ({n_faces}), got {len(face_group)}")
    normal_id = unit = index = None
    if corner_normal_index is not None:
        index = np.ascontiguousarray(corner_normal_index, dtype=np.int64).reshape(-1)
        table = np.asarray(normal_table, dtype=np.float64).reshape(-1, 3)
        if len(index) != len(face_indices) or (len(index) and index.max() >= len(table)):
            raise ValueError("corner_normal_index must have one entry per corner, each -1 or a row of normal_table")
        unit, usable = _unit_rows(table)
        # Equal normals get equal ids (rows with the same value), unusable ones -1.
        _, canonical = np.unique(table, axis=0, return_inverse=True)
        canonical = np.where(usable, canonical.reshape(-1), -1)
        normal_id = np.where(index >= 0, canonical[np.maximum(index, 0)] if len(table) else -1, -1)
        if n_faces:
            # A face is given whole, or computed whole when any of its normals is missing or unusable.
            computed = np.minimum.reduceat(normal_id, face_offsets[:-1]) < 0
            normal_id[np.repeat(computed, np.diff(face_offsets))] = -1

    def split_at_creases(face_normals):
        return split_corners(face_indices, face_offsets, n_vertices, face_normals, face_group, crease_angle,
                             group_crease_angle, normal_id)

    # One gather of the corners; the split runs once it is dropped (face_and_vertex_normals).
    face_normals, vnormals, split = face_and_vertex_normals(positions, face_indices, face_offsets, weighting,
                                                            split_at_creases)
    corner_vertex = split.corner_vertex
    if normal_id is not None:
        given = np.flatnonzero(normal_id >= 0)
        vnormals[corner_vertex[given]] = unit[index[given]]
    if split.n_vertices == n_vertices:
        # Nothing split: corner_vertex equals face_indices; keep the arrays the mesh has.
        new_positions, new_triangles, corner_vertex = positions, triangles, face_indices
    else:
        new_positions = positions[split.source]
        # A split copy keeps its original vertex's colour.
        colors = None if colors is None else colors[split.source]
        uvs = None if uvs is None else uvs[split.source]
        new_triangles = _triangles_after_split(face_indices, face_offsets, corner_vertex, triangles, triangle_face,
                                               n_vertices)
    return Mesh(
        positions=new_positions,
        face_indices=corner_vertex,
        face_offsets=face_offsets,
        triangles=new_triangles,
        triangle_face=triangle_face,
        normals=vnormals,
        face_normals=face_normals,
        colors=colors,
        uvs=uvs,
    )


def _triangles_after_split(face_indices, face_offsets, corner_vertex, triangles, triangle_face, n_vertices):
    """`triangles` (original vertices) with each corner replaced by its face corner's new vertex."""
    sizes = np.diff(face_offsets)
    if len(sizes) and int(sizes.min()) == int(sizes.max()) == 3:
        return corner_vertex.reshape(-1, 3).copy()  # triangles pass through triangulation in order
    # The corner of face f at vertex v: search the corners sorted by (face, vertex).
    corner_face = np.repeat(np.arange(len(sizes), dtype=np.int64), sizes)
    # (face, vertex) as one int64: F * V < 2**63 for any mesh that fits in memory (the
    # memory budget refuses meshes far smaller than 2**31 faces and vertices).
    keys = corner_face * n_vertices + face_indices
    order = np.argsort(keys, kind="stable")
    wanted = (triangle_face[:, None] * n_vertices + triangles).reshape(-1)
    found = order[np.searchsorted(keys[order], wanted)]
    return corner_vertex[found].reshape(-1, 3)
