"""The named bundles the shading kernels take, instead of long lists of arrays.

Numba compiles a NamedTuple of arrays into a struct of its members, so a
kernel reads `lighting.lights` at the cost of a local variable. Five bundles
carry everything a shading kernel reads:

  ScreenGeometry  the fill's screen triangles, for the per-pixel resolve
                  (from `frontend.setup.ScreenTriangles`);
  Triangles       per packed triangle: corner vertex ids, polygon (face) id,
                  material row and back-material row (-1 where one-sided);
  Vertices        per vertex, view space, in the shading precision: position,
                  normal and colour factor of kd (`pack`; (0, 3) without
                  vertex colours, read only with the VERTEX_COLOR bit), and
                  the `Textures` (texture coordinates, maps; TEXTURE bit);
  Lighting        what the lighting equation reads: the material table, the
                  light table (view space), the global ambient colour, the
                  scene-wide environment row (viewer, fog) and the shadow
                  maps with their views (`shading.shadow_lookup`), in the
                  shading precision (`shading.tables`);
  Options         per render: the background colour and whether the depth
                  buffer already holds the fill's depths.

They are built in one place, `ShadingInputs.kernel_bundles` (and
`screen_geometry`), for renders and for the warm-up alike. A new per-light
quantity (a shadow factor) is a new field of `Lighting` read by one leaf of
the batched lighting (`lighting_kernels`); a new per-point one (a texture
colour) a new field of `Vertices` and a row of the lighting batch.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class ScreenGeometry(NamedTuple):
    x: np.ndarray  # (T, 3) int64 fixed point
    y: np.ndarray  # (T, 3) int64
    z: np.ndarray  # (T, 3) float64 window depth
    area: np.ndarray  # (T,) int64 doubled area
    inv_w: np.ndarray  # (T, 3) float64
    corner_bary: np.ndarray  # (T, 3, 3) float64 corner barycentrics w.r.t. the source triangle
    source: np.ndarray  # (T,) int64 packed triangle
    front: np.ndarray  # (T,) bool


class Triangles(NamedTuple):
    corners: np.ndarray  # (T, 3) int64 vertex ids
    face: np.ndarray  # (T,) int64 polygon id
    material: np.ndarray  # (T,) int64 material row
    back_material: np.ndarray  # (T,) int64 back-material row, -1 where one-sided


class Textures(NamedTuple):
    """What texture sampling reads (`shading.texture_sample`); empty arrays
    without textures. `Vertices` carries the same fields, flat (Numba's
    parallel loops take no tuple nested in a tuple)."""

    uv: np.ndarray  # (V, 2) float64 texture coordinates per vertex, or (0, 2)
    uv_frame: np.ndarray  # (T, 9) float64 per packed triangle (`texture_sample.uv_frames`), or (0, 9)
    map_of_material: np.ndarray  # (M,) int64: the texture of each material row's diffuse map, -1 for none
    texture_info: np.ndarray  # (N, 4) int64 per texture: first level row, level count, wrap, filter
    texture_transform: np.ndarray  # (N, 4) float64 per texture: u scale, v scale, u offset, v offset
    texture_levels: np.ndarray  # (L, 3) int64 per mip level: first texel row, width, height
    texels: np.ndarray  # (texels, 4) float32 linear RGBA, every level of every texture
    # The surface maps (`shading.surface_maps`; SURFACE_MAPS bit): per material row the
    # texture of its specular, shininess, ambient and normal map (S_* columns, -1 for none),
    # its normal map's multiplier, and per vertex the view-space tangent and handedness
    # (`geometry.tangents`; (0, 4) without normal maps).
    surface_maps: np.ndarray  # (M, SURFACE_COLUMNS) int64
    bump_scale: np.ndarray  # (M,) float64
    tangent: np.ndarray  # (V, 4) float64: tangent x, y, z and the bitangent's sign w


class Vertices(NamedTuple):
    position: np.ndarray  # (V, 3) view space, shading precision
    normal: np.ndarray  # (V, 3) view space, unit, shading precision
    color: np.ndarray  # (V, 3) kd factor per vertex (vertex colours), or (0, 3); shading precision
    # The `Textures` fields, read only with the TEXTURE bit.
    uv: np.ndarray
    uv_frame: np.ndarray
    map_of_material: np.ndarray
    texture_info: np.ndarray
    texture_transform: np.ndarray
    texture_levels: np.ndarray
    texels: np.ndarray
    surface_maps: np.ndarray
    bump_scale: np.ndarray
    tangent: np.ndarray


class Lighting(NamedTuple):
    materials: np.ndarray  # (M, MATERIAL_COLUMNS)
    lights: np.ndarray  # (L, LIGHT_COLUMNS), view space
    ambient: np.ndarray  # (3,) global ambient colour
    environment: np.ndarray  # (ENV_COLUMNS,)
    # Shadows (`shading.shadow_lookup`): one row per light view, and its
    # depth map; (0, SHADOW_COLUMNS) and (0, 1, 1) when no light casts any.
    shadow_views: np.ndarray  # (S, SHADOW_COLUMNS), camera view space
    shadow_maps: np.ndarray  # (S, N, N) light depth per texel, inf where empty


class Options(NamedTuple):
    background: np.ndarray  # (3,) float64
    depth_known: bool  # the depth buffer already holds the fill's depths


#: Columns of `Textures.uv_frame` (`texture_sample.uv_frames`).
FRAME_COLUMNS = 9
#: Columns of `Textures.surface_maps`: the specular, shininess, ambient and normal map.
S_SPECULAR, S_SHININESS, S_AMBIENT, S_NORMAL = range(4)
SURFACE_COLUMNS = 4


def no_textures() -> Textures:
    """`Vertices.maps` of a scene without textures: empty arrays of the real types."""
    return Textures(np.zeros((0, 2)), np.zeros((0, FRAME_COLUMNS)), np.full(1, -1, dtype=np.int64),
                    np.zeros((0, 4), dtype=np.int64), np.zeros((0, 4)), np.zeros((0, 3), dtype=np.int64),
                    np.zeros((0, 4), dtype=np.float32), np.full((1, SURFACE_COLUMNS), -1, dtype=np.int64),
                    np.ones(1), np.zeros((0, 4)))


def no_shadows(dtype) -> tuple[np.ndarray, np.ndarray]:
    """`Lighting`'s (shadow_views, shadow_maps) when no light casts shadows, in the lighting's float type."""
    from rasterizer.shading.shadow_lookup import SHADOW_COLUMNS

    return np.zeros((0, SHADOW_COLUMNS), dtype=dtype), np.zeros((0, 1, 1), dtype=dtype)


def screen_geometry(screen) -> ScreenGeometry:
    """The resolve's view of `ScreenTriangles`."""
    return ScreenGeometry(screen.x, screen.y, screen.z, screen.area, screen.inv_w, screen.bary, screen.source,
                          screen.front)
