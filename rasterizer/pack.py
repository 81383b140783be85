"""Pack a validated scene into flat world-space arrays (DESIGN section 1, "pack").

One concatenated vertex array and one triangle array for the whole scene,
with per-triangle and per-face ids (object, face, material) as int64 arrays,
so no later stage touches a Python object per triangle. Triangle order is
submission order: objects in file order, each object's triangles in mesh
order, which is what depth ties are resolved by.

Vertex colours (docs/scene-format.md, "Vertex colours") replace the
material's diffuse colour kd. They are packed as a per-vertex factor of
the material table's kd: an object with colours gets a copy of its
material with kd = 1 (same name, a row of its own) and its colours as the
factor; every other vertex the factor 1 (kd * 1.0 is kd, bit for bit). So
each lighting term that zeroes the table's kd (the term AOVs, `explain`)
zeroes the coloured diffuse too. A scene without colours packs none
(`vertex_colors` None) and shades as it always did.

Texture coordinates (docs/scene-format.md, "Textures") are packed per
vertex, (0, 0) on objects without any; None when no object has them. A
scene with a textured material in use (`textured`) packs vertex colours too,
all 1 where no object gives colours, since the texture colour is one more
factor of kd on the same per-point road (`shading.texture_sample`).
"""

from __future__ import annotations

import dataclasses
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
    # Vertex colours as a factor of the material table's kd (module docstring):
    # (V, 3) linear RGB, 1 on objects without colours, and its mean per
    # polygon (F, 3) for flat shading; None when no object has colours.
    vertex_colors: np.ndarray | None = None
    face_colors: np.ndarray | None = None
    # Texture coordinates (V, 2), (0, 0) on objects without; None when no object has any.
    vertex_uvs: np.ndarray | None = None
    # Whether some triangle's material (a row of `materials`) has a diffuse map.
    textured: bool = False

    @property
    def n_triangles(self) -> int:
        return len(self.triangles)

    def faces_of(self, triangle: np.ndarray) -> np.ndarray:
        """Face id of each packed triangle id in `triangle` (any shape), -1
        where the id is negative (nothing drawn); also when there are no triangles."""
        return np.append(self.triangle_face, -1)[np.where(triangle >= 0, triangle, -1)]


def material_rows(scene: Scene) -> dict[str, int]:
    """Row of each material in the packed table: 0 is the default material,
    then the scene's materials in sorted name order."""
    rows = {n: i + 1 for i, n in enumerate(sorted(scene.materials))}
    rows.setdefault("default", 0)
    return rows


# Faces of up to this many corners get their centroids from one vectorized
# pass per face size; larger polygons (rare, and possibly huge) go through
# `np.add.at`, which is the reference order itself.
_CENTROID_FAST_MAX = 8


def face_centroids(points: np.ndarray, face_indices: np.ndarray, face_offsets: np.ndarray) -> np.ndarray:
    """(F, 3) vertex mean of each polygon of (V, 3) `points`.

    Bit for bit the straightforward formula, `np.add.at` into zeros in
    index order, then a division by the corner count:
    ``((0.0 + p0) + p1 + ... + p(k-1)) / k``. The sums are written out in that
    order, one face size at a time, corner by corner, each corner one row
    `take` (several times faster than `np.add.at`).
    """
    n_faces = len(face_offsets) - 1
    if n_faces <= 0:
        return np.zeros((0, 3))
    counts = np.diff(face_offsets)
    if len(face_indices) and (int(face_indices.min()) < 0 or int(face_indices.max()) >= len(points)):
        # Not a valid mesh (`mesh_from_packed` rejects these): the plain
        # formula, with NumPy's own indexing rules and errors.
        out = np.zeros((n_faces, 3))
        np.add.at(out, np.repeat(np.arange(n_faces), counts), points[face_indices])
        out /= np.maximum(counts, 1)[:, None]
        return out
    out = np.empty((n_faces, 3))
    k_min, k_max = int(counts.min()), int(counts.max())
    if k_min == k_max:
        sizes = [k_min] if k_max <= _CENTROID_FAST_MAX else []
    else:
        hist = np.bincount(np.minimum(counts, _CENTROID_FAST_MAX + 1), minlength=_CENTROID_FAST_MAX + 2)
        sizes = [k for k in range(_CENTROID_FAST_MAX + 1) if hist[k]]
    for k in sizes:
        if k_min == k_max:
            faces, first, n_k = None, 0, n_faces
        else:
            faces = np.flatnonzero(counts == k)
            first, n_k = int(faces[0]), len(faces)
            if int(faces[-1]) - first + 1 == n_k:
                faces = None  # one contiguous run of faces: slices, no scatter
        if faces is None:
            corners = face_indices[face_offsets[first] : face_offsets[first + n_k]].reshape(n_k, k)
            dest = out[first : first + n_k]
        else:
            corners = face_indices[face_offsets[faces][:, None] + np.arange(k)]
            dest = np.empty((n_k, 3))
        if k == 0:
            dest[...] = 0.0
        else:
            # One index and one row buffer for all corners (fewer fresh pages).
            corner = np.empty(n_k, dtype=np.int64)
            rows = np.empty((n_k, 3), dtype=points.dtype)
            for j in range(k):
                np.copyto(corner, corners[:, j])
                np.take(points, corner, axis=0, out=rows, mode="clip")  # indices checked above: no clipping
                if j == 0:
                    # 0.0 + p0 first, as add.at into zeros does (it turns -0.0 into 0.0).
                    np.add(0.0, rows, out=dest)
                else:
                    dest += rows
            dest /= k
        if faces is not None:
            out[faces] = dest
    if k_max > _CENTROID_FAST_MAX:
        big = counts > _CENTROID_FAST_MAX
        faces = np.flatnonzero(big)
        big_counts = counts[faces]
        sums = np.zeros((len(faces), 3))
        np.add.at(sums, np.repeat(np.arange(len(faces)), big_counts), points[face_indices[np.repeat(big, counts)]])
        sums /= big_counts[:, None]
        out[faces] = sums
    return out


def pack_scene(scene: Scene) -> PackedScene:
    names = sorted(scene.materials)
    materials = [DEFAULT_MATERIAL] + [scene.materials[n] for n in names]
    material_row = material_rows(scene)

    parts = {k: [] for k in ("p", "n", "tri", "tface", "tmat", "tcull", "fn", "fc", "fmat", "fobj", "vmat")}
    v_base = f_base = 0
    colored: list[tuple[int, int, np.ndarray, np.ndarray]] = []  # (first vertex, first face, colours, face means)
    colored_row: dict[int, int] = {}  # material row -> its copy with kd = 1
    with_uvs: list[tuple[int, np.ndarray]] = []  # (first vertex, uvs)
    for obj_id, obj in enumerate(scene.objects):
        mesh = mesh_from_spec(obj.mesh)
        m = world_from_object(obj.transform)
        mat = material_row.get(obj.material, 0)
        if mesh.colors is not None:
            if mat not in colored_row:
                colored_row[mat] = len(materials)
                materials.append(dataclasses.replace(materials[mat], diffuse=(1.0, 1.0, 1.0)))
            mat = colored_row[mat]
            colored.append((v_base, f_base, mesh.colors,
                            face_centroids(mesh.colors, mesh.face_indices, mesh.face_offsets)))
        if mesh.uvs is not None:
            with_uvs.append((v_base, mesh.uvs))
        nm = normal_matrix(m)
        # Every part below is a new array (never a view of the mesh, which
        # may be a cached, shared primitive), so the packed arrays can be
        # used without a further copy.
        if np.linalg.det(m[:3, :3]) < 0:
            # A mirror flips the winding: reorder corners so faces stay
            # counter-clockwise seen from outside.
            tris = mesh.triangles.take([0, 2, 1], axis=1)
            tris += v_base
        else:
            tris = mesh.triangles + v_base
        p_world = apply_points(m, mesh.positions)

        parts["p"].append(p_world)
        parts["n"].append(apply_directions(nm, mesh.normals))
        parts["tri"].append(tris)
        parts["tface"].append(mesh.triangle_face + f_base)
        parts["tmat"].append(np.full(len(tris), mat, dtype=np.int64))
        parts["tcull"].append(np.full(len(tris), obj.cull_backfaces, dtype=bool))
        parts["fn"].append(apply_directions(nm, mesh.face_normals))
        parts["fc"].append(face_centroids(p_world, mesh.face_indices, mesh.face_offsets))
        parts["fmat"].append(np.full(mesh.n_faces, mat, dtype=np.int64))
        parts["fobj"].append(np.full(mesh.n_faces, obj_id, dtype=np.int64))
        parts["vmat"].append(np.full(mesh.n_vertices, mat, dtype=np.int64))
        v_base += mesh.n_vertices
        f_base += mesh.n_faces

    def cat(key, shape, dtype):
        arrays = parts[key]
        if not arrays:
            return np.zeros(shape, dtype=dtype)
        if len(arrays) == 1:
            # One object: its part is already a new array (see above); skip
            # the copy when it has the packed layout.
            (a,) = arrays
            if a.dtype == dtype and a.flags.c_contiguous and a.flags.writeable:
                return a
        return np.ascontiguousarray(np.concatenate(arrays).astype(dtype, copy=False))

    vertex_uvs = None
    if with_uvs:
        vertex_uvs = np.zeros((v_base, 2), dtype=np.float64)
        for v0, uv in with_uvs:
            vertex_uvs[v0:v0 + len(uv)] = uv
    triangle_material = cat("tmat", (0,), np.int64)
    textured_rows = [i for i, mat in enumerate(materials) if getattr(mat, "diffuse_map", None) is not None]
    textured = bool(textured_rows) and bool(np.isin(triangle_material, textured_rows).any())
    vertex_colors = face_colors = None
    if colored or textured:
        vertex_colors = np.ones((v_base, 3), dtype=np.float64)
        face_colors = np.ones((f_base, 3), dtype=np.float64)
        for v0, f0, c, fc in colored:
            vertex_colors[v0:v0 + len(c)] = c
            face_colors[f0:f0 + len(fc)] = fc
    return PackedScene(
        positions=cat("p", (0, 3), np.float64),
        normals=cat("n", (0, 3), np.float64),
        triangles=cat("tri", (0, 3), np.int64),
        triangle_face=cat("tface", (0,), np.int64),
        triangle_material=triangle_material,
        triangle_cull=cat("tcull", (0,), bool),
        face_normals=cat("fn", (0, 3), np.float64),
        face_centroids=cat("fc", (0, 3), np.float64),
        face_material=cat("fmat", (0,), np.int64),
        face_object=cat("fobj", (0,), np.int64),
        vertex_material=cat("vmat", (0,), np.int64),
        materials=tuple(materials),
        object_names=tuple(o.name for o in scene.objects),
        vertex_colors=vertex_colors,
        face_colors=face_colors,
        vertex_uvs=vertex_uvs,
        textured=textured,
    )


#: Packed scenes kept for re-rendering (`packed_scene`), most recent last.
PACKED_CACHE_SIZE = 2
_packed_cache: list = []


def packed_scene(scene: Scene) -> PackedScene:
    """`pack_scene(scene)`, reused while the same objects and materials are
    rendered again (another frame, another camera, other render settings):
    the retained-mode analogue of uploading vertex buffers once. Scenes are
    immutable values (frozen dataclasses, read-only mappings), so the key is
    the identity of `scene.objects` and `scene.materials`. No stage writes
    into packed arrays (a test renders every path twice and compares them);
    they stay writeable because Numba compiles a separate kernel for
    read-only arrays, which the warm-up would then have to match. A mesh
    file edited on disk is read again only by a new Scene."""
    for i, (objects, materials, packed) in enumerate(_packed_cache):
        if objects is scene.objects and materials is scene.materials:
            _packed_cache.append(_packed_cache.pop(i))  # by position: entries hold arrays, never compare them
            return packed
    packed = pack_scene(scene)
    _packed_cache.append((scene.objects, scene.materials, packed))
    del _packed_cache[:-PACKED_CACHE_SIZE]
    return packed
