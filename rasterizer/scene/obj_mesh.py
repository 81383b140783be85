"""The Mesh an OBJ file's data becomes: its normals as the file gives them, the rest by smoothing groups
and the crease angle (docs/scene-format.md, "Smoothing").

- A file that gives every vertex one normal (each `vn` used at a vertex is
  the same one) keeps them, per vertex, as it always did.
- Otherwise the faces with normals keep them per corner, a vertex used with
  two normals becoming two vertices; the faces without get computed normals
  (`geometry.creases`): faces share one only across an edge, in the same
  smoothing group (`s N`; `s off` and `s 0` are flat), with face normals at
  most the crease angle apart. The crease angle applies to the faces before
  any `s` statement (all of them in a file without one), default
  `creases.DEFAULT_CREASE_ANGLE`; within the file's smoothing groups the
  groups alone decide, unless the scene sets `crease_angle`, which then
  splits them at sharper edges too.

Both the `file` object's mesh (`geometry.build`) and the OBJ import that
splits a file by material (`scene.obj_scene`) build it here, so the parts
shade as the whole file does.
"""

from __future__ import annotations

from rasterizer.geometry.assemble import mesh_from_polygons
from rasterizer.geometry.creases import DEFAULT_CREASE_ANGLE
from rasterizer.geometry.mesh import Mesh
from rasterizer.geometry.seams import split_texture_seams
from rasterizer.scene.obj import ObjData

__all__ = ["obj_mesh"]


def obj_mesh(data: ObjData, crease_angle: float | None = None) -> Mesh:
    """The Mesh of `data`; `crease_angle` (degrees) is the object's scene key, None when unset.
    With texture coordinates (`vt`) the vertices are split at texture seams
    after the normals are found (`geometry.seams`), so a seam is no crease."""
    mesh = _shaded_mesh(data, crease_angle)
    corner_uv = getattr(data, "corner_texcoords", None)
    if corner_uv is None:
        return mesh
    # The crease split keeps face corners in order (it renames their vertices only).
    return split_texture_seams(mesh, corner_uv, data.texcoord_table)


def _shaded_mesh(data: ObjData, crease_angle: float | None) -> Mesh:
    if data.normals is not None:
        return mesh_from_polygons(data.positions, data.faces, data.normals, colors=getattr(data, "colors", None))
    return mesh_from_polygons(
        data.positions,
        data.faces,
        crease_angle=DEFAULT_CREASE_ANGLE if crease_angle is None else crease_angle,
        face_group=data.face_smoothing,
        group_crease_angle=180.0 if crease_angle is None else crease_angle,
        corner_normal_index=data.corner_normals,
        normal_table=data.normal_table,
        colors=getattr(data, "colors", None),
    )
