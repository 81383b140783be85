"""Materials and lights packed into float64 tables for the kernels.

Kernels take plain arrays, no Python objects: one row per material or
light, columns named by the constants below. Lights are moved to view
space here, once, so shading works in view space (camera at the origin).
"""

from __future__ import annotations

import math

import numpy as np

from rasterizer.geometry.transforms import apply_directions, apply_points
from rasterizer.scene.schema import Light, Material
from rasterizer.shading.models import MODEL_TAGS

# Material table columns.
M_MODEL, M_AMBIENT, M_DIFFUSE, M_SPECULAR, M_SHININESS, M_EMISSION, M_OPACITY = 0, 1, 4, 7, 10, 11, 14
MATERIAL_COLUMNS = 15

# Light table columns.
L_TYPE, L_POSITION, L_DIRECTION, L_AMBIENT, L_DIFFUSE, L_SPECULAR = 0, 1, 4, 7, 10, 13
L_ATTENUATION, L_COS_CUTOFF, L_EXPONENT = 16, 19, 20
LIGHT_COLUMNS = 21
POINT, DIRECTIONAL, SPOT = 0, 1, 2
LIGHT_TAGS = {"point": POINT, "directional": DIRECTIONAL, "spot": SPOT}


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
    return table


def light_table(lights: tuple[Light, ...], view_from_world: np.ndarray) -> np.ndarray:
    table = np.zeros((len(lights), LIGHT_COLUMNS))
    for i, light in enumerate(lights):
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
    return table
