"""A scene's `MeshSpec` to a `Mesh`: primitives by name (built once per
process), inline polygons and mesh files, all assembled by
`geometry.assemble.mesh_from_packed`.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

from rasterizer.geometry.assemble import mesh_from_packed, mesh_from_polygons, pack_faces
from rasterizer.geometry.creases import DEFAULT_CREASE_ANGLE
from rasterizer.geometry.mesh import Mesh

if TYPE_CHECKING:
    from rasterizer.scene.schema import MeshSpec

__all__ = ["mesh_from_packed", "mesh_from_polygons", "mesh_from_spec", "pack_faces"]


@functools.lru_cache(maxsize=32)
def _primitive(name: str, params: tuple) -> Mesh:
    """Primitive meshes are pure functions of their parameters: built once per
    process and shared, read-only (re-rendering a scene, as benchmarks and
    notebooks do, then never rebuilds its spheres or teapots)."""
    from rasterizer.geometry.primitives import PRIMITIVE_BUILDERS

    mesh = PRIMITIVE_BUILDERS[name](**dict(params))
    for array in (mesh.positions, mesh.face_indices, mesh.face_offsets, mesh.triangles, mesh.triangle_face,
                  mesh.normals, mesh.face_normals):
        array.flags.writeable = False
    return mesh


def mesh_from_spec(spec: "MeshSpec") -> Mesh:
    """The Mesh a scene object's `MeshSpec` describes (primitive, inline polygons or a file)."""
    if spec.kind == "primitive":
        from rasterizer.geometry.primitives import PRIMITIVE_BUILDERS

        try:
            builder = PRIMITIVE_BUILDERS[spec.primitive]
        except KeyError:
            raise ValueError(
                f"unknown primitive {spec.primitive!r}; expected one of {sorted(PRIMITIVE_BUILDERS)}"
            ) from None
        return _primitive(spec.primitive, tuple(sorted(dict(spec.params).items())))
    if spec.kind == "inline":
        colors = getattr(spec, "colors", None)
        uvs = getattr(spec, "uvs", None)
        if spec.normals is not None:
            return mesh_from_polygons(spec.positions, spec.faces, spec.normals, colors=colors, uvs=uvs)
        # Computed normals, split at edges sharper than the crease angle (geometry.creases).
        crease = DEFAULT_CREASE_ANGLE if spec.crease_angle is None else spec.crease_angle
        return mesh_from_polygons(spec.positions, spec.faces, crease_angle=crease, colors=colors, uvs=uvs)
    if spec.kind == "file":
        from rasterizer.scene.obj import read_obj
        from rasterizer.scene.obj_mesh import obj_mesh

        return obj_mesh(read_obj(spec.path), spec.crease_angle)
    raise ValueError(f"unknown mesh kind {spec.kind!r}; expected 'primitive', 'inline' or 'file'")
