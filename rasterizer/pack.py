"""Pack a validated scene into flat world-space arrays (DESIGN section 1, "pack").

One concatenated vertex array and one triangle array for the whole scene,
with per-triangle and per-face ids (object, face, material) as int64 arrays,
so no later stage touches a Python object per triangle. Triangle order is
submission order: objects in file order, each object's triangles in mesh
order, which is what depth ties are resolved by.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.geometry.build import mesh_from_spec
from rasterizer.geometry.transforms import apply_directions, apply_points, normal_matrix, world_from_object
from rasterizer.scene.schema import DEFAULT_MATERIAL, Material, Scene


@dataclass(frozen=True, eq=False)
class PackedScene:
    positions: np.ndarray  # (V, 3) world space
    normals: np.ndarray  # (V, 3) world space, unit
    triangles: np.ndarray  # (T, 3) int64 global vertex ids, counter-clockwise seen from outside
    triangle_face: np.ndarray  # (T,) int64 global face (polygon) id
    triangle_material: np.ndarray  # (T,) int64 row of `materials`
    triangle_cull: np.ndarray  # (T,) bool: the object culls back faces
    face_normals: np.ndarray  # (F, 3) world space plane normals
    face_centroids: np.ndarray  # (F, 3) world space vertex means of each polygon
    face_material: np.ndarray  # (F,) int64
    face_object: np.ndarray  # (F,) int64
    vertex_material: np.ndarray  # (V,) int64 (an object's vertices share its material)
    materials: tuple[Material, ...]  # row i of the material table
    object_names: tuple[str, ...]

    @property
    def n_triangles(self) -> int:
        return len(self.triangles)


def material_rows(scene: Scene) -> dict[str, int]:
    """Row of each material in the packed table: 0 is the default material,
    then the scene's materials in sorted name order."""
    rows = {n: i + 1 for i, n in enumerate(sorted(scene.materials))}
    rows.setdefault("default", 0)
    return rows


def pack_scene(scene: Scene) -> PackedScene:
    names = sorted(scene.materials)
    materials = [DEFAULT_MATERIAL] + [scene.materials[n] for n in names]
    material_row = material_rows(scene)

    parts = {k: [] for k in ("p", "n", "tri", "tface", "tmat", "tcull", "fn", "fc", "fmat", "fobj", "vmat")}
    v_base = f_base = 0
    for obj_id, obj in enumerate(scene.objects):
        mesh = mesh_from_spec(obj.mesh)
        m = world_from_object(obj.transform)
        mat = material_row.get(obj.material, 0)
        nm = normal_matrix(m)
        tris = mesh.triangles
        if np.linalg.det(m[:3, :3]) < 0:
            # A mirror flips the winding: reorder corners so faces stay
            # counter-clockwise seen from outside.
            tris = tris[:, [0, 2, 1]]
        counts = np.diff(mesh.face_offsets)
        face_of_index = np.repeat(np.arange(mesh.n_faces), counts)
        p_world = apply_points(m, mesh.positions)
        centroids = np.zeros((mesh.n_faces, 3))
        np.add.at(centroids, face_of_index, p_world[mesh.face_indices])
        centroids /= np.maximum(counts, 1)[:, None]

        parts["p"].append(p_world)
        parts["n"].append(apply_directions(nm, mesh.normals))
        parts["tri"].append(tris + v_base)
        parts["tface"].append(mesh.triangle_face + f_base)
        parts["tmat"].append(np.full(len(tris), mat, dtype=np.int64))
        parts["tcull"].append(np.full(len(tris), obj.cull_backfaces, dtype=bool))
        parts["fn"].append(apply_directions(nm, mesh.face_normals))
        parts["fc"].append(centroids)
        parts["fmat"].append(np.full(mesh.n_faces, mat, dtype=np.int64))
        parts["fobj"].append(np.full(mesh.n_faces, obj_id, dtype=np.int64))
        parts["vmat"].append(np.full(mesh.n_vertices, mat, dtype=np.int64))
        v_base += mesh.n_vertices
        f_base += mesh.n_faces

    def cat(key, shape, dtype):
        if not parts[key]:
            return np.zeros(shape, dtype=dtype)
        return np.ascontiguousarray(np.concatenate(parts[key]).astype(dtype, copy=False))

    return PackedScene(
        positions=cat("p", (0, 3), np.float64),
        normals=cat("n", (0, 3), np.float64),
        triangles=cat("tri", (0, 3), np.int64),
        triangle_face=cat("tface", (0,), np.int64),
        triangle_material=cat("tmat", (0,), np.int64),
        triangle_cull=cat("tcull", (0,), bool),
        face_normals=cat("fn", (0, 3), np.float64),
        face_centroids=cat("fc", (0, 3), np.float64),
        face_material=cat("fmat", (0,), np.int64),
        face_object=cat("fobj", (0,), np.int64),
        vertex_material=cat("vmat", (0,), np.int64),
        materials=tuple(materials),
        object_names=tuple(o.name for o in scene.objects),
    )
