"""OBJ files in scenes: `file` objects with their MTL materials, and an OBJ as a whole scene.

An `[[objects]]` entry with `file = "models/x.obj"` and no `material`
renders with the OBJ's own materials. The validator hands such objects to
`ObjImport.expand`, which reads the OBJ and its `mtllib` files and returns
one scene object per (group, `usemtl`) pair: inline meshes sharing the
entry's transform and culling, named `x.obj:GROUP:MATERIAL` (GROUP is the
`g` name, else the `o` name, else "default"). The MTL materials join the
scene's materials as `x.obj/MATERIAL`; the user's own materials are kept as
they are, and a name clash with them is an error. With `material = "..."`
the object stays one mesh with that material on every face.

Vertex normals are computed (or taken from the file) once for the whole OBJ
before it is split (`scene.obj_mesh`: smoothing groups and the object's
`crease_angle`), so material boundaries do not become creases: the
expanded objects shade exactly as the single mesh would.

Nothing here renders. Missing material libraries and unknown `usemtl` names
are warnings (their faces use the default material); so are the lines the
lenient OBJ and MTL readers skip, one warning per kind and file
(`obj.PROBLEMS`, `mtl.PROBLEMS`). A `file` object with `strict = true`
reads its OBJ and MTL files strictly: those lines are errors. The warnings
end up in `Scene.warnings` (printed by `check` and `render`, and in
`stats["plan"]["warnings"]`). An OBJ with no face to draw is an error in
either mode, not a blank image.

`scene_dict_from_obj(path)` is what `load_scene("x.obj")` reads: a scene
dict with the OBJ as its one object, a perspective camera framing the
model's bounding sphere and OpenGL-like default lighting.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from collections import OrderedDict
from itertools import chain
from pathlib import Path
from types import MappingProxyType
from typing import Any, Sequence

import numpy as np

from rasterizer.conventions import MAX_COORDINATE
from rasterizer.scene.errors import ErrorCollector, SceneError
from rasterizer.scene.files import checked_input, excerpt, read_blocks
from rasterizer.scene.mtl import MAP_KEYWORDS, read_mtl
from rasterizer.scene.obj import ObjData, parse_obj
from rasterizer.scene.schema import Material, MeshSpec, Scene, SceneObject
from rasterizer.scene.wavefront import read_lines

__all__ = [
    "ObjImport",
    "scene_dict_from_obj",
    "bounding_sphere",
    "object_name",
    "material_name",
    "DEFAULT_GROUP",
    "CAMERA_FOV",
    "CAMERA_ELEVATION",
]

#: The group name of faces before any `g` or `o` (the OBJ spec's default group).
DEFAULT_GROUP = "default"

#: Default camera of an OBJ rendered directly: vertical fov and how far above
#: the horizontal it looks down at the model (degrees).
CAMERA_FOV = 35.0
CAMERA_ELEVATION = 20.0
#: The bounding sphere fills this fraction of the view's height.
FRAME_FILL = 0.85


def object_name(obj_file: str, group: str, material: str) -> str:
    """The scene object name of one (group, usemtl) part of an OBJ: `x.obj:group:material`."""
    return f"{obj_file}:{group}:{material}"


def material_name(obj_file: str, material: str) -> str:
    """The scene material name of an OBJ's MTL material: `x.obj/material`."""
    return f"{obj_file}/{material}"


# ---------------------------------------------------------------------------
# Reading, with a small cache: validation, the direct-OBJ scene builder and
# the expansion would otherwise parse the same file two or three times.

_CACHE: OrderedDict[bytes, ObjData] = OrderedDict()
_CACHE_SIZE = 4


def read_obj_cached(path: Path, strict: bool = False) -> ObjData:
    """The parsed OBJ file at `path` (lenient unless `strict`), from a small
    cache keyed by content."""
    # Keyed by content, not modification time: a file rewritten within the
    # file system's timestamp resolution must not hit a stale entry. The
    # file is hashed in blocks (never held whole), then parsed line by line;
    # the entry is keyed by the hash of what the parse read, so a file that
    # changed in between is still cached under its own content. One entry
    # serves both modes: a lenient read that skipped nothing a strict one
    # rejects is what the strict read gives (`ObjData.strict_ok`), and a
    # strict read that succeeds is what the lenient one gives.
    digest = hashlib.blake2b(digest_size=20)
    for block in read_blocks(path, "OBJ"):  # a regular file under the size limit; missing: FileNotFoundError
        digest.update(block)
    hit = _CACHE.get(digest.digest())
    if hit is not None and (hit.strict_ok or not strict):
        _CACHE.move_to_end(digest.digest())
        # The same content under another name: its messages name this file.
        return hit if hit.source == str(path) else dataclasses.replace(hit, source=str(path))
    _check_parse_memory(path)
    parsed = hashlib.blake2b(digest_size=20)
    data = parse_obj(read_lines(path, "OBJ", digest=parsed), str(path), strict=strict)  # strict: SceneError
    key = parsed.digest()
    _CACHE[key] = data
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return data


#: Peak memory of parsing an OBJ, per byte of the file: the parser keeps
#: Python lists of numbers and faces (a 22 MB, 300k-vertex file peaks at
#: about 17 times its size; tests/test_obj_scene.py checks the bound).
PARSE_BYTES_PER_FILE_BYTE = 24
#: The share of the available memory a parse may take.
PARSE_MEMORY_FRACTION = 0.8


def _check_parse_memory(path: Path) -> None:
    """SceneError before parsing an OBJ whose parse would not fit in memory
    (the render's own budget, `rasterizer.memory`, counts its triangles after)."""
    from rasterizer.system_memory import available_memory

    need = os.stat(path).st_size * PARSE_BYTES_PER_FILE_BYTE
    available, where = available_memory()
    if need > PARSE_MEMORY_FRACTION * available:
        raise SceneError(f"{path}: reading this OBJ needs about {need / (1 << 30):.1f} GiB while parsing, over "
                         f"{PARSE_MEMORY_FRACTION:.0%} of the {available / (1 << 30):.1f} GiB {where}; split the "
                         "model into smaller files or free memory")


#: Names a message lists before "and N more".
_NAMES_SHOWN = 10


def _some(names: list[str]) -> str:
    """The first few of `names`, each an `excerpt`, for a message."""
    shown = ", ".join(excerpt(n) for n in names[:_NAMES_SHOWN])
    return shown + (f" and {len(names) - _NAMES_SHOWN} more" if len(names) > _NAMES_SHOWN else "")


# ---------------------------------------------------------------------------
# Expanding `file` objects (called by the validator)


class ObjImport:
    """Expands the `file` objects of one scene and collects what they bring.

    The validator creates one per scene, calls `expand` for each `file`
    object, and `finish` on the finished Scene, which adds the imported
    materials and the warnings.
    """

    def __init__(self, err: ErrorCollector, root: Path | None = None, allow_outside: bool = True):
        self.err = err
        self.root, self.allow_outside = root, allow_outside  # the scene's tree (`scene.files`)
        self.materials: dict[str, Material] = {}
        self.material_origin: dict[str, tuple[tuple, str]] = {}  # name -> (object path, mtl file)
        self.warnings: list[str] = []

    def warn(self, message: str) -> None:
        if message not in self.warnings:
            self.warnings.append(message)

    def expand(self, obj: SceneObject, path: tuple, named_material: bool,
               strict: bool = False) -> tuple[SceneObject, ...]:
        """`obj` (mesh kind "file") as the objects it renders as; () after recording errors.

        The OBJ is always parsed, so a broken file is reported by validation
        (and `rasterizer check`), not only when rendering. `strict`: read the
        OBJ and its MTL files strictly (the object's `strict` key).
        """
        assert obj.mesh.kind == "file" and obj.mesh.path is not None
        obj_path = obj.mesh.path
        try:
            data = read_obj_cached(obj_path, strict)
        except SceneError as e:
            for line in e.errors:
                self.err.add_line(line)
            return ()
        except FileNotFoundError:  # removed since the validator looked
            self.err.add(path + ("file",), f"mesh file {str(obj_path)!r} does not exist")
            return ()
        for warning in data.warnings:
            self.warn(warning)
        if not data.faces:
            self.err.add_line(_no_faces(obj_path, data))
            return ()
        if named_material or not (data.mtllibs or any(data.face_material)):
            return (obj,)

        library, origin = self._read_libraries(data, obj_path, path, strict)
        if library is None:
            return ()
        used = [m for m in dict.fromkeys(data.face_material) if m is not None]
        missing = [m for m in used if m not in library]
        if missing:
            names = _some(missing)
            if data.mtllibs:
                libs = _some(list(data.mtllibs))
                where = f"not defined in {libs}"
            else:
                where = "no mtllib"
            self.warn(f"{obj_path}: usemtl {names}: {where}; those faces use the default material")
        if not any(m in library for m in used):
            return (obj,)  # every face uses the default material anyway

        file_name = obj_path.name
        for name, material in library.items():
            scene_name = material_name(file_name, name)
            known = self.materials.get(scene_name)
            if known is None:
                self.materials[scene_name] = dataclasses.replace(material, name=scene_name)
                self.material_origin[scene_name] = (path, origin[name])
            elif known != dataclasses.replace(material, name=scene_name):
                first_path, first_mtl = self.material_origin[scene_name]
                self.err.add(
                    path + ("file",),
                    f"material {excerpt(scene_name)} from {origin[name]} differs from the one of the same name "
                    f"from {first_mtl} ({_show_path(first_path)}); rename one of the OBJ files",
                )
                return ()
        return self._split(obj, data, library)

    def _read_libraries(self, data: ObjData, obj_path: Path, path: tuple, strict: bool = False):
        """The materials of every mtllib (first definition wins), and the file each came from."""
        library: dict[str, Material] = {}
        origin: dict[str, str] = {}
        ok = True
        for lib in dict.fromkeys(data.mtllibs):
            p = Path(lib)
            full = p if p.is_absolute() else obj_path.parent / p
            try:
                checked_input(full, "MTL", root=self.root, allow_outside=self.allow_outside,
                              shown=f"{obj_path}: mtllib {excerpt(lib)}")
                mtl = read_mtl(full, strict=strict)
            except FileNotFoundError:
                self.warn(
                    f"{obj_path}: mtllib {excerpt(lib)}: file not found (looked for {str(full)!r}); "
                    "faces using its materials get the default material"
                )
                continue
            except SceneError as e:
                for line in e.errors:
                    self.err.add_line(line)
                ok = False
                continue
            for w in mtl.warnings:
                self.warn(w)
            materials = self._checked_maps(mtl, full, strict)
            if materials is None:
                ok = False
                continue
            for name, material in materials.items():
                if name in library:
                    self.warn(f"{full}: material {excerpt(name)} is also defined in {origin[name]}; using the first")
                    continue
                library[name] = material
                origin[name] = str(full)
        return (library if ok else None), origin

    def _checked_maps(self, mtl, mtl_path: Path, strict: bool) -> dict[str, Material] | None:
        """`mtl`'s materials once their texture maps pass the file gate and
        decode (`scene.textures.checked_texture`). One that does not is an
        error in strict mode (None: errors recorded); read leniently, the
        material keeps its Kd alone, and one warning per MTL file counts them."""
        from rasterizer.scene.textures import TextureError, checked_texture

        out: dict[str, Material] = {}
        failed: list[tuple[int, str]] = []
        for name, material in mtl.materials.items():
            for field in dict.fromkeys(MAP_KEYWORDS.values()):
                image = getattr(material, field)
                if image is None:
                    continue
                # The statement the map came from (one per field: `mtl.map_lines`).
                keyword = next((k for k, f in MAP_KEYWORDS.items() if f == field and (name, k) in mtl.map_lines),
                               field)
                line, written = mtl.map_lines.get((name, keyword), (0, str(image)))
                shown = f"{mtl_path}:{line}: {keyword} {excerpt(written)}"
                try:
                    resolved = checked_texture(image, root=self.root, allow_outside=self.allow_outside, shown=shown)
                except TextureError as exc:
                    if strict:
                        self.err.add_line(f"{shown}: {exc.reason}")
                    failed.append((line, f"{keyword} {excerpt(written)}: {exc.reason}"))
                    material = dataclasses.replace(material, **{field: None})
                else:
                    material = dataclasses.replace(material, **{field: resolved})
            out[name] = material
        if failed and strict:
            return None
        if failed:
            n = len(failed)
            line, first = failed[0]
            self.warn(f"{mtl_path}: {n} texture map{'s' if n != 1 else ''} could not be used (first at line {line}: "
                      f"{first}); {'their materials use' if n != 1 else 'its material uses'} its Kd alone")
        return out

    def _split(self, obj: SceneObject, data: ObjData, library: dict[str, Material]) -> tuple[SceneObject, ...]:
        from rasterizer.scene.obj_mesh import obj_mesh

        # The whole file's mesh, its vertices split at creases and its normals
        # computed once, so the parts shade as the whole would.
        mesh = obj_mesh(data, obj.mesh.crease_angle)
        parts: dict[tuple[str, str | None], list[int]] = {}
        for i, (group, o, mat) in enumerate(zip(data.face_group, data.face_object, data.face_material)):
            parts.setdefault((group or o or DEFAULT_GROUP, mat), []).append(i)

        file_name = obj.mesh.path.name
        out = []
        sizes = np.diff(mesh.face_offsets)
        remap = np.full(mesh.n_vertices, -1, dtype=np.int64)
        for (group, mat), face_ids in parts.items():
            ids = np.asarray(face_ids, dtype=np.int64)
            counts = sizes[ids]
            # The corners of these faces, in order: each face's run of mesh.face_indices.
            run_starts = np.cumsum(counts) - counts
            flat = mesh.face_indices[np.repeat(mesh.face_offsets[ids] - run_starts, counts)
                                     + np.arange(int(counts.sum()), dtype=np.int64)]
            used = np.unique(flat)
            remap[used] = np.arange(len(used))
            local = remap[flat].tolist()
            offsets = np.append(run_starts, int(counts.sum())).tolist()
            local_faces = tuple(tuple(local[a:b]) for a, b in zip(offsets[:-1], offsets[1:]))
            remap[used] = -1
            positions = np.ascontiguousarray(mesh.positions[used])
            part_normals = np.ascontiguousarray(mesh.normals[used])
            positions.flags.writeable = False
            part_normals.flags.writeable = False
            part_colors = None
            if mesh.colors is not None:
                part_colors = np.ascontiguousarray(mesh.colors[used])
                part_colors.flags.writeable = False
            part_uvs = None
            if mesh.uvs is not None:
                part_uvs = np.ascontiguousarray(mesh.uvs[used])
                part_uvs.flags.writeable = False
            spec = MeshSpec(kind="inline", positions=positions, faces=local_faces, normals=part_normals,
                            colors=part_colors, uvs=part_uvs)
            in_library = mat is not None and mat in library
            out.append(
                dataclasses.replace(
                    obj,
                    mesh=spec,
                    material=material_name(file_name, mat) if in_library else "default",
                    name=object_name(file_name, group, mat if mat is not None else "default"),
                )
            )
        return tuple(out)

    def finish(self, scene: Scene) -> Scene:
        """`scene` with the imported materials (name clashes are errors) and the warnings."""
        materials = dict(scene.materials)
        for name, material in self.materials.items():
            if name in materials:
                path, mtl = self.material_origin[name]
                self.err.add(
                    ("materials", name),
                    f"the name is also that of a material imported from {mtl} ({_show_path(path)}); "
                    "rename this material",
                )
                continue
            materials[name] = material
        return dataclasses.replace(
            scene,
            materials=MappingProxyType(materials),
            warnings=tuple(scene.warnings) + tuple(w for w in self.warnings if w not in scene.warnings),
        )


def _no_faces(obj_path: Path, data: ObjData) -> str:
    """The error for an OBJ with nothing to draw, saying what the file held instead."""
    n = data.skipped_lines
    if n:
        kinds = ", ".join(s.what for s in data.skipped if s.problem.verb == "skipped")
        why = f"{n} line{'s' if n != 1 else ''} skipped: {kinds}"
    else:
        v = len(data.positions)
        why = f"no f statements, {v} {'vertex' if v == 1 else 'vertices'}" if v else "no vertices and no f statements"
    return f"{obj_path}: has no faces to draw ({why})"


def _show_path(path: Sequence) -> str:
    from rasterizer.scene.errors import format_path

    return format_path(path)


# ---------------------------------------------------------------------------
# An OBJ file as a whole scene


def bounding_sphere(data: ObjData) -> tuple[np.ndarray, float]:
    """Centre and radius of a sphere around the vertices the faces use (all of them if
    there are no faces): the bounding box centre and the farthest vertex from it."""
    pts = data.positions
    if data.faces:
        used = np.unique(np.fromiter(chain.from_iterable(data.faces), dtype=np.int64))
        pts = pts[used]
    if len(pts) == 0:
        return np.zeros(3), 1.0
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    radius = float(np.sqrt(((pts - centre) ** 2).sum(axis=1)).max())
    if not math.isfinite(radius) or radius <= 0.0:
        radius = 1.0
    return centre, radius


def _projected_area(extent: np.ndarray, d: np.ndarray) -> float:
    """Area of an axis-aligned box of side lengths `extent` seen along unit `d`."""
    sx, sy, sz = extent
    return float(sy * sz * abs(d[0]) + sx * sz * abs(d[1]) + sx * sy * abs(d[2]))


def view_direction(data: ObjData) -> np.ndarray:
    """Where the default camera looks from (a unit vector from the model's centre).

    The front view CAMERA_ELEVATION degrees above the horizontal, unless it
    sees the model's bounding box at a grazing angle (under half the box's
    largest projected area: a flat model standing in an x-plane, or lying
    flat, seen 20 degrees from its plane); then the
    one of the front view, a three-quarter view from the front right and
    above, and a view from the right that shows the box the most.
    """
    elev = math.radians(CAMERA_ELEVATION)
    front = np.array([0.0, math.sin(elev), math.cos(elev)])
    pts = data.positions
    if len(pts) == 0:
        return front
    extent = pts.max(axis=0) - pts.min(axis=0)
    largest = max(_projected_area(extent, axis) for axis in np.eye(3))
    if _projected_area(extent, front) >= largest / 2.0:
        return front
    three_quarter = np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0)
    right = np.array([math.cos(elev), math.sin(elev), 0.0])
    return max((front, three_quarter, right), key=lambda d: _projected_area(extent, d))


def scene_dict_from_obj(path: str | Path) -> dict[str, Any]:
    """The scene dict that renders the OBJ at `path` on its own.

    The OBJ is the one object (expanded by its materials like any `file`
    object); the camera looks from +z, CAMERA_ELEVATION degrees above the
    horizontal (or from another side where that sees the model edge-on:
    `view_direction`), at the centre of the bounding sphere, with fov CAMERA_FOV,
    near and far fitted to the model at render time; one white point light above-left
    of the camera and a global ambient of 0.2, as OpenGL's defaults; 640x480.
    Missing file: FileNotFoundError; bad content: SceneError.
    """
    path = Path(path)
    data = read_obj_cached(path)
    reach = float(np.abs(data.positions).max()) if len(data.positions) else 0.0
    if not reach <= MAX_COORDINATE:
        # Beyond the world range no camera can frame it (scene.world_range).
        raise SceneError(f"{path}: vertex coordinates reach {reach:.3g}; expected them within "
                         f"+-{MAX_COORDINATE:g} (the supported world range): scale the model down")
    centre, radius = bounding_sphere(data)
    half = math.radians(CAMERA_FOV / 2)
    distance = radius / (math.sin(half) * FRAME_FILL)
    direction = view_direction(data)
    position = centre + distance * direction
    # Above-left of the camera: its left is -x, its up about +y.
    light = position + distance * np.array([-0.6, 0.6, 0.0])
    return {
        "render": {"width": 640, "height": 480, "background": [0.05, 0.05, 0.08]},
        "camera": {
            "projection": "perspective",
            "position": position.tolist(),
            "look_at": centre.tolist(),
            "up": [0.0, 1.0, 0.0],
            "fov": CAMERA_FOV,
            # near and far are left to fit the model (plan.fit_clip_planes), so a
            # camera moved with -D camera.position=... keeps it.
        },
        "ambient": {"color": [0.2, 0.2, 0.2]},
        "lights": [{"type": "point", "position": light.tolist(), "color": [1.0, 1.0, 1.0]}],
        "objects": [{"file": path.name, "name": path.name}],
    }
