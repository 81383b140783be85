"""[[objects]]: each object's mesh (a primitive and its parameters, an inline mesh or a mesh file),
its material and back material, and its transform."""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from rasterizer.scene.checks import (
    INVALID,
    MISSING,
    Validator,
    as_row,
    did_you_mean,
    fmt_vec,
    is_number,
    one_of,
    to_float,
)
from rasterizer.conventions import MAX_COORDINATE
from rasterizer.scene.world_range import check_extent, mesh_half_extent, point as world_point, scale_in_range
from rasterizer.scene.errors import SceneError
from rasterizer.scene.files import InputRefused, checked_input, tree_root
from rasterizer.quoting import excerpt
from rasterizer.scene.schema import PRIMITIVES, MeshSpec, SceneObject, Transform
from rasterizer.scene.sections.inline_mesh import check_inline_mesh
from rasterizer.scene.sections.materials import check_material_name

OBJECT_KEYS = ("mesh", "file", "material", "transform", "cull", "name", "back_material", "strict", "crease_angle")
TRANSFORM_KEYS = ("translate", "rotate", "scale", "matrix")


#: Tessellation maxima (docs/scene-format.md): each alone stays within a few
#: GiB (uv-sphere 2048 x 1024: 4M triangles; plane 2048^2: 8M); the memory
#: budget (`rasterizer.memory`) then judges the scene as a whole.
MAX_SEGMENTS = 2048
MAX_RINGS = 1024
MAX_DIVISIONS = 2048


@dataclass(frozen=True)
class _Param:
    default: float | int
    integer: bool
    lo: float | int | None = None
    hi: float | int | None = None
    lo_open: bool = False


#: Parameters of each primitive (MeshSpec docstring): default and range.
PRIMITIVE_PARAMETERS: Mapping[str, Mapping[str, _Param]] = MappingProxyType(
    {
        "sphere": MappingProxyType(
            {"subdivisions": _Param(3, True, 0, 8), "radius": _Param(1.0, False, 0, None, lo_open=True)}
        ),
        "uv-sphere": MappingProxyType(
            {
                "segments": _Param(32, True, 3, MAX_SEGMENTS),
                "rings": _Param(16, True, 2, MAX_RINGS),
                "radius": _Param(1.0, False, 0, None, lo_open=True),
            }
        ),
        "cube": MappingProxyType({"size": _Param(1.0, False, 0, None, lo_open=True)}),
        "plane": MappingProxyType(
            {"size": _Param(1.0, False, 0, None, lo_open=True), "divisions": _Param(1, True, 1, MAX_DIVISIONS)}
        ),
        "teapot": MappingProxyType({"level": _Param(8, True, 1, 64)}),
    }
)
_ALL_PRIMITIVE_PARAMS = tuple(sorted({p for params in PRIMITIVE_PARAMETERS.values() for p in params}))


def check_objects(v: Validator, value: object, material_names: set[str]) -> tuple[SceneObject, ...]:
    """The valid objects of [[objects]]; a `file` object may expand into one per OBJ material group."""
    out = []
    for i, item in enumerate(v.array_of_tables(value, ("objects",), "[[objects]]")):
        obj = _object(v, item, ("objects", i), material_names)
        if isinstance(obj, tuple):  # a `file` object, expanded by its OBJ's materials
            out.extend(obj)
        elif obj is not INVALID:
            out.append(obj)
    return tuple(out)


def _object(v: Validator, value: object, path: tuple, material_names: set[str]) -> Any:
    if not isinstance(value, Mapping):
        return v.fail(path, "a table", value)
    t = value
    mesh_value = t.get("mesh", MISSING)
    primitive = mesh_value if isinstance(mesh_value, str) and mesh_value in PRIMITIVES else None
    params = PRIMITIVE_PARAMETERS[primitive] if primitive is not None else {}
    allowed = OBJECT_KEYS + tuple(params)
    for key in t:
        if key in allowed:
            continue
        if key in _ALL_PRIMITIVE_PARAMS and isinstance(mesh_value, str) and primitive is None:
            continue  # the unknown primitive name is the error worth reporting
        extra = None
        if key in _ALL_PRIMITIVE_PARAMS:
            if primitive is not None:
                extra = f"not a parameter of {primitive!r} (its parameters: {', '.join(params) or 'none'})"
            else:
                extra = "primitive parameters need mesh = '<primitive name>'"
        v.unknown_key(path + (key,), allowed, extra)

    kw: dict[str, Any] = {}
    has_mesh, has_file = "mesh" in t, "file" in t
    mesh: Any = INVALID
    if has_mesh and has_file:
        v.err.add(path, "expected either mesh or file, got both")
    elif not has_mesh and not has_file:
        v.err.add(path, "expected a mesh (a primitive name or an inline table) or a file, got neither")
    elif has_mesh:
        mesh = _mesh(v, mesh_value, path + ("mesh",), t, params)
    else:
        mesh = _mesh_file(v, t["file"], path + ("file",))
    if "material" in t:
        kw["material"] = check_material_name(v, t["material"], path + ("material",), material_names)
    if "transform" in t:
        kw["transform"] = _transform(v, t["transform"], path + ("transform",))
    if "cull" in t:
        kw["cull_backfaces"] = v.boolean(t["cull"], path + ("cull",))
    if "back_material" in t:
        kw["back_material"] = check_material_name(v, t["back_material"], path + ("back_material",), material_names)
    if "name" in t:
        kw["name"] = v.string(t["name"], path + ("name",))
    else:
        kw["name"] = f"objects[{path[-1]}]"
    strict = _strict(v, t, path)
    crease = _crease_angle(v, t, path, mesh)
    if mesh is INVALID or strict is INVALID or crease is INVALID or any(x is INVALID for x in kw.values()):
        return INVALID
    if crease is not None:
        mesh = dataclasses.replace(mesh, crease_angle=crease)
    try:
        half_extent = mesh_half_extent(mesh)
    except (SceneError, OSError):
        half_extent = 0.0  # an unreadable OBJ: its import below reports why
    check_extent(v, kw.get("transform", Transform()), half_extent, path)
    if mesh.kind == "file":
        # OBJ/MTL import (obj_scene.py): parse the OBJ; without a `material`
        # it becomes one object per `usemtl` group with the file's materials.
        from rasterizer.scene.obj_scene import ObjImport

        if v.obj_import is None:
            v.obj_import = ObjImport(v.err, tree_root(v.base_dir), v.allow_outside)
        return v.obj_import.expand(SceneObject(mesh=mesh, **kw), path, named_material="material" in t,
                                   strict=strict)
    return SceneObject(mesh=mesh, **kw)


def _strict(v: Validator, t: Mapping, path: tuple) -> Any:
    """`strict` (file objects only): read the OBJ and its MTL files strictly, a
    line they cannot use an error instead of a warning (`--strict` sets it
    on every file object). False when absent."""
    if "strict" not in t:
        return False
    strict = v.boolean(t["strict"], path + ("strict",))
    if strict is not INVALID and "file" not in t:
        # Like render.output.gamma: a key that silently does nothing is worse than an error.
        v.err.add(path + ("strict",), "only used with file (it sets how an OBJ file is read); "
                                      "expected no strict on a mesh object")
        return INVALID
    return strict


def _crease_angle(v: Validator, t: Mapping, path: tuple, mesh: Any) -> Any:
    """`crease_angle` (a file or an inline mesh without normals): degrees in
    [0, 180]; edges between faces whose normals are further apart are sharp
    (geometry.creases). None when absent."""
    if "crease_angle" not in t:
        return None
    key = path + ("crease_angle",)
    angle = v.number(t["crease_angle"], key, lo=0, hi=180, what="an angle in degrees in [0, 180]")
    if angle is INVALID or mesh is INVALID:
        return angle
    # Like strict: a key that silently does nothing is worse than an error.
    if mesh.kind == "primitive":
        v.err.add(key, f"only used with file or an inline mesh (it sets where computed normals crease); the "
                       f"primitive {mesh.primitive!r} has its own normals: expected no crease_angle")
        return INVALID
    if mesh.kind == "inline" and mesh.normals is not None:
        v.err.add(key, "only used where normals are computed; this inline mesh gives its normals: expected "
                       "no crease_angle, or no normals")
        return INVALID
    return float(angle)


def _mesh(v: Validator, value: object, path: tuple, obj: Mapping, params: Mapping[str, _Param]) -> Any:
    """`mesh`: a primitive name (its parameters are keys of the object itself) or an inline table."""
    if isinstance(value, str):
        if value not in PRIMITIVES:
            guess = did_you_mean(value, PRIMITIVES)
            hint = f"; did you mean {guess!r}?" if guess is not None else ""
            if guess is None and ("." in value or "/" in value or "\\" in value):
                hint = f"; for a mesh file write file = {excerpt(value)}"
            v.err.add(path, f"expected a primitive name ({one_of(PRIMITIVES)}), got {excerpt(value)}{hint}")
            return INVALID
        values: dict[str, float | int] = {}
        bad = False
        for key, p in params.items():
            if key in obj:
                x = v.number(obj[key], path[:-1] + (key,), integer=p.integer, lo=p.lo, hi=p.hi, lo_open=p.lo_open)
                bad |= x is INVALID
                values[key] = x
            else:
                values[key] = p.default
        if bad:
            return INVALID
        return MeshSpec(kind="primitive", primitive=value, params=MappingProxyType(values))
    if isinstance(value, Mapping):
        return check_inline_mesh(v, value, path)
    return v.fail(
        path, f"a primitive name ({one_of(PRIMITIVES)}) or an inline table {{positions, faces}}", value
    )


def _mesh_file(v: Validator, value: object, path: tuple) -> Any:
    """`file`: an existing regular file, resolved against the scene's directory."""
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str):
        return v.fail(path, "a path to a mesh file (a string)", value)
    if not value:
        return v.fail(path, "a path to a mesh file", value)
    p = Path(value)
    full = p if v.base_dir is None or p.is_absolute() else v.base_dir / p
    try:
        exists = full.exists()
    except (OSError, ValueError):  # e.g. an embedded NUL or a name too long
        exists = False
    if not exists:
        where = "" if full == p else f" (looked for {str(full)!r})"
        v.err.add(path, f"mesh file {excerpt(value)} does not exist{where}")
        return INVALID
    try:
        # Inside the scene's tree, a regular file, under the size limit (scene.files).
        checked_input(full, "OBJ", root=tree_root(v.base_dir), allow_outside=v.allow_outside)
    except InputRefused as exc:
        v.err.add(path, f"mesh file {excerpt(value)}: {exc.reason}")
        return INVALID
    except FileNotFoundError:  # removed since the check above
        v.err.add(path, f"mesh file {excerpt(value)} does not exist")
        return INVALID
    return MeshSpec(kind="file", path=full)


def _transform(v: Validator, value: object, path: tuple) -> Any:
    t = v.table(value, path, TRANSFORM_KEYS)
    if t is None:
        return INVALID
    kw: dict[str, Any] = {}
    if "translate" in t:
        kw["translate"] = world_point(v, t["translate"], path + ("translate",))
    if "rotate" in t:
        kw["rotate"] = v.vec3(t["rotate"], path + ("rotate",))
    if "scale" in t:
        kw["scale"] = _scale(v, t["scale"], path + ("scale",))
        if kw["scale"] is not INVALID:
            kw["scale"] = scale_in_range(v, kw["scale"], path + ("scale",), t["scale"])
    if "matrix" in t:
        kw["matrix"] = _matrix(v, t["matrix"], path + ("matrix",))
    if any(x is INVALID for x in kw.values()):
        return INVALID
    return Transform(**kw)


def _scale(v: Validator, value: object, path: tuple) -> Any:
    # A zero scale flattens the object and leaves its normals undefined.
    what = "a nonzero number or 3 nonzero numbers"
    if is_number(value):
        s = to_float(value)
        if not math.isfinite(s) or s == 0:
            return v.fail(path, what, value)
        return (s, s, s)
    row = as_row(value)
    if row is None or len(row) != 3 or not all(is_number(x) for x in row):
        return v.fail(path, what, value)
    out = tuple(to_float(x) for x in row)
    if not all(math.isfinite(x) and x != 0 for x in out):
        return v.fail(path, what, value, got_text=fmt_vec(row))
    return out


def _matrix(v: Validator, value: object, path: tuple) -> Any:
    what = "a 4x4 matrix (4 rows of 4 numbers, row-major) with an invertible upper-left 3x3"
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf" or value.shape != (4, 4):
            return v.fail(path, what, value)
        rows = value.astype(np.float64).tolist()
    else:
        outer = as_row(value)
        if outer is None or len(outer) != 4:
            return v.fail(path, what, value)
        rows = []
        for row in outer:
            items = as_row(row)
            if items is None or len(items) != 4 or not all(is_number(x) for x in items):
                return v.fail(path, what, value)
            rows.append([to_float(x) for x in items])
    m = np.array(rows, dtype=np.float64)
    if not np.isfinite(m).all():
        return v.fail(path, what, value, got_text="a matrix with nan or inf entries")
    with np.errstate(all="ignore"):
        det = float(np.linalg.det(m[:3, :3]))
    if det == 0:
        return v.fail(path, what, value, got_text="a singular matrix")
    # The world range (scene.world_range): entries, and the matrix's volume
    # scale |det|^(1/3), within what a scale factor may be.
    lo = 1.0 / MAX_COORDINATE
    if np.abs(m).max() > MAX_COORDINATE or not abs(det) ** (1.0 / 3.0) >= lo:
        return v.fail(path, f"{what}, entries within +-{MAX_COORDINATE:g} and |det| ** (1/3) >= {lo:g} "
                            "(the supported world range)", value,
                      got_text=f"largest entry {np.abs(m).max():.3g}, det {det:.3g}")
    return tuple(tuple(float(x) for x in row) for row in rows)
