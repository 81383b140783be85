"""Materials, lights and scene-wide lighting options packed into float64 tables.

Kernels take plain arrays, no Python objects: one row per material or
light, columns named by the constants below, and one environment row
(viewer, fog) for the whole scene. Lights are moved to view space here,
once, so shading works in view space (camera at the origin).

Two-sided lighting is packed as a back-material row per face, triangle and
vertex (`back_material_rows`): -1 where the surface is one-sided (OpenGL's
GL_LIGHT_MODEL_TWO_SIDE false: back faces are lit like front faces, with
the front normal and material), else the material row back faces are lit
with, using the negated normal.
"""

from __future__ import annotations

import math

import numpy as np

from rasterizer.geometry.transforms import apply_directions, apply_points
from rasterizer.jit import python_function
from rasterizer.scene.schema import Fog, Light, Material, RenderSettings
from rasterizer.shading.fog import FOG_APPLY_TAGS, FOG_MODE_TAGS, FOG_NONE
from rasterizer.shading.models import DISTRIBUTION_TAGS, MODEL_TAGS, SPECULAR_WEIGHT_TAGS, roughness_from_shininess

# Material table columns.
M_MODEL, M_AMBIENT, M_DIFFUSE, M_SPECULAR, M_SHININESS, M_EMISSION, M_OPACITY = 0, 1, 4, 7, 10, 11, 14
M_DISTRIBUTION, M_ROUGHNESS, M_F0, M_SPECULAR_WEIGHT = 15, 16, 17, 20
MATERIAL_COLUMNS = 21

# Light table columns.
L_TYPE, L_POSITION, L_DIRECTION, L_AMBIENT, L_DIFFUSE, L_SPECULAR = 0, 1, 4, 7, 10, 13
L_ATTENUATION, L_COS_CUTOFF, L_EXPONENT, L_COS_INNER = 16, 19, 20, 21
# Shadows (`shading.shadow_lookup`): the light's first row in the shadow-view
# table and how many views it has (1, or 6 for a cube map; 0: it casts none).
L_SHADOW, L_SHADOW_VIEWS = 22, 23
LIGHT_COLUMNS = 24
POINT, DIRECTIONAL, SPOT = 0, 1, 2
LIGHT_TAGS = {"point": POINT, "directional": DIRECTIONAL, "spot": SPOT}

_roughness = python_function(roughness_from_shininess)

# Environment (scene-wide lighting options) columns.
E_VIEWER, E_FOG_MODE, E_FOG_APPLY, E_FOG_FRONT, E_FOG_BACK, E_FOG_DENSITY, E_FOG_COLOR = 0, 1, 2, 3, 4, 5, 6
ENV_COLUMNS = 9
VIEWER_LOCAL, VIEWER_INFINITE = 0, 1
VIEWER_TAGS = {"local": VIEWER_LOCAL, "infinite": VIEWER_INFINITE}


def material_table(materials: list[Material]) -> np.ndarray:
    table = np.zeros((max(len(materials), 1), MATERIAL_COLUMNS))
    for i, m in enumerate(materials):
        table[i, M_MODEL] = MODEL_TAGS[m.model]
        table[i, M_AMBIENT : M_AMBIENT + 3] = m.ambient
        table[i, M_DIFFUSE : M_DIFFUSE + 3] = m.diffuse
        table[i, M_SPECULAR : M_SPECULAR + 3] = m.specular
        table[i, M_SHININESS] = m.shininess
        table[i, M_EMISSION : M_EMISSION + 3] = m.emission
        table[i, M_OPACITY] = m.opacity
        table[i, M_DISTRIBUTION] = DISTRIBUTION_TAGS[m.distribution]
        # Cook-Torrance's alpha: explicit, or the Blinn-Phong-equivalent width.
        table[i, M_ROUGHNESS] = (
            m.roughness if m.roughness is not None else float(_roughness(float(m.shininess)))
        )
        # Schlick's F0: explicit, or the specular colour (metals: tinted).
        table[i, M_F0 : M_F0 + 3] = m.fresnel_f0 if m.fresnel_f0 is not None else m.specular
        table[i, M_SPECULAR_WEIGHT] = SPECULAR_WEIGHT_TAGS[m.specular_weight]
    return table


def light_table(lights: tuple[Light, ...], view_from_world: np.ndarray, shadow_views=None) -> np.ndarray:
    """One row per light, view space. `shadow_views[i]`: (first row, count)
    of light i's views in the shadow-view table, or None where it casts no
    shadows (`shading.shadow_lookup`); None for all: no light does."""
    table = np.zeros((len(lights), LIGHT_COLUMNS))
    table[:, L_SHADOW] = -1.0
    for i, light in enumerate(lights):
        if shadow_views is not None and shadow_views[i] is not None:
            table[i, L_SHADOW], table[i, L_SHADOW_VIEWS] = shadow_views[i]
        table[i, L_TYPE] = LIGHT_TAGS[light.type]
        if light.position is not None:
            table[i, L_POSITION : L_POSITION + 3] = apply_points(view_from_world, np.array([light.position]))[0]
        if light.direction is not None:
            table[i, L_DIRECTION : L_DIRECTION + 3] = apply_directions(
                view_from_world[:3, :3], np.array([light.direction])
            )[0]
        table[i, L_AMBIENT : L_AMBIENT + 3] = light.ambient
        table[i, L_DIFFUSE : L_DIFFUSE + 3] = light.diffuse
        table[i, L_SPECULAR : L_SPECULAR + 3] = light.specular
        table[i, L_ATTENUATION : L_ATTENUATION + 3] = light.attenuation
        # cos(180 deg) = -1 marks "no cone": every direction passes the test.
        table[i, L_COS_CUTOFF] = -1.0 if light.cutoff >= 180.0 else math.cos(math.radians(light.cutoff))
        table[i, L_EXPONENT] = light.exponent
        # No smooth edge is packed as cos(inner) = cos(cutoff): a zero-width ramp.
        inner = light.inner_cutoff if light.inner_cutoff is not None else light.cutoff
        table[i, L_COS_INNER] = -1.0 if inner >= 180.0 else math.cos(math.radians(inner))
    return table


def environment_table(settings: RenderSettings | None = None, fog: Fog | None = None) -> np.ndarray:
    """The scene-wide lighting options as one float64 row (E_* columns).

    With no arguments: OpenGL's defaults, a local viewer and no fog."""
    env = np.zeros(ENV_COLUMNS)
    env[E_VIEWER] = VIEWER_TAGS[settings.viewer] if settings is not None else VIEWER_LOCAL
    env[E_FOG_MODE] = FOG_NONE if fog is None else FOG_MODE_TAGS[fog.mode]
    if fog is not None:
        env[E_FOG_APPLY] = FOG_APPLY_TAGS[fog.apply]
        env[E_FOG_FRONT] = fog.front
        env[E_FOG_BACK] = fog.back
        env[E_FOG_DENSITY] = fog.density
        env[E_FOG_COLOR : E_FOG_COLOR + 3] = fog.color
    return env


#: The environment of a scene without lighting options.
DEFAULT_ENVIRONMENT = environment_table()


def material_rows(scene) -> dict[str, int]:
    """Material name -> row of the packed material table (`pack.pack_scene`:
    row 0 is the default material, scene materials follow in sorted order)."""
    rows = {name: i + 1 for i, name in enumerate(sorted(scene.materials))}
    rows.setdefault("default", 0)
    return rows


def back_material_rows(scene, packed) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Back-face material rows per (face, triangle, vertex) of a packed scene; -1: one-sided.

    A face is lit two-sided when `[render] two_sided` is on, its material
    has `two_sided = true`, or its object names a `back_material`. Its back
    faces then use the object's back material, else the face's own."""
    rows = material_rows(scene)
    n_obj = len(scene.objects)
    obj_back = np.full(max(n_obj, 1), -1, dtype=np.int64)
    obj_two_sided = np.zeros(max(n_obj, 1), dtype=bool)
    for i, obj in enumerate(scene.objects):
        back = getattr(obj, "back_material", None)
        if back is not None:
            obj_back[i] = rows.get(back, 0)
            obj_two_sided[i] = True
    material_two_sided = np.array([bool(getattr(m, "two_sided", False)) for m in packed.materials], dtype=bool)
    if not (scene.render.two_sided or material_two_sided.any() or obj_two_sided.any()):
        # Nothing is two-sided (the common case): no per-face work.
        return (np.full(len(packed.face_material), -1, dtype=np.int64), np.full(len(packed.triangles), -1, dtype=np.int64),
                np.full(len(packed.positions), -1, dtype=np.int64))
    fmat = packed.face_material
    fobj = packed.face_object
    two_sided = scene.render.two_sided | material_two_sided[fmat] | obj_two_sided[fobj]
    face_back = np.where(two_sided, np.where(obj_back[fobj] >= 0, obj_back[fobj], fmat), -1).astype(np.int64)
    triangle_back = np.ascontiguousarray(face_back[packed.triangle_face])
    vertex_back = np.full(len(packed.positions), -1, dtype=np.int64)
    for k in range(3):
        vertex_back[packed.triangles[:, k]] = triangle_back
    return np.ascontiguousarray(face_back), triangle_back, vertex_back
