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


def mesh_from_polygons(positions, faces: Sequence[Sequence[int]] | np.ndarray, normals=None) -> Mesh:
    """A Mesh from vertex positions (V, 3), polygon faces (each >= 3 indices) and optional normals (V, 3)."""
    face_indices, face_offsets = pack_faces(faces)
    return mesh_from_packed(positions, face_indices, face_offsets, normals)


def mesh_from_packed(
    positions,
    face_indices,
    face_offsets,
    normals=None,
    weighting: str = "angle",
) -> Mesh:
    """A Mesh from packed faces (see `rasterizer.geometry.mesh`); vertex normals computed when not given."""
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

    triangles, triangle_face = triangulate(positions, face_indices, face_offsets)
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
    )
