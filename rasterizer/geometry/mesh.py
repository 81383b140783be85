"""The polygon mesh every primitive, inline mesh and file becomes.

Faces are polygons of 3 or more vertices stored packed (CSR style): the
indices of face f are `face_indices[face_offsets[f]:face_offsets[f + 1]]`.
Winding: a face's vertices are counter-clockwise seen from outside, so the
right-handed cross product (Newell's method for n-gons) points outward.
Triangles for the paths that need them are kept beside the polygons, each
with the id of the polygon it came from, so flat shading and face-id images
speak about polygons, not about the triangulation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Mesh:
    positions: np.ndarray  # (V, 3) float64, object space
    face_indices: np.ndarray  # (sum of face sizes,) int64
    face_offsets: np.ndarray  # (F + 1,) int64, face_offsets[0] == 0
    triangles: np.ndarray  # (T, 3) int64 vertex indices, same winding as their face
    triangle_face: np.ndarray  # (T,) int64: the polygon each triangle came from
    normals: np.ndarray  # (V, 3) float64 unit vertex normals, object space
    face_normals: np.ndarray  # (F, 3) float64 unit plane normals (zero for degenerate faces)
    # (V, 3) float64 linear RGB per vertex (OBJ `v x y z r g b`, inline `colors`): the
    # diffuse colour there (docs/scene-format.md, "Vertex colours"); None: the material's.
    colors: np.ndarray | None = None
    # (V, 2) float64 texture coordinates per vertex (OBJ `vt`, inline `uvs`), (0, 0) at the
    # bottom left of an image (docs/scene-format.md, "Textures"); None: the mesh has none.
    uvs: np.ndarray | None = None

    @property
    def n_faces(self) -> int:
        return len(self.face_offsets) - 1

    @property
    def n_vertices(self) -> int:
        return len(self.positions)

    def face(self, f: int) -> np.ndarray:
        return self.face_indices[self.face_offsets[f] : self.face_offsets[f + 1]]
