"""Scene validation: a plain dict (from TOML or Python) in, a checked `Scene` out.

Every problem is collected before anything is raised, so one run reports the
whole list. Each line reads `source: key.path: expected ..., got ...`; unknown
keys and enum values carry a "did you mean". Nothing here trusts the input's
types: a string where a table belongs, None, NumPy arrays, nested lists all
end in a `SceneError`, never in another exception.

NumPy arrays are accepted wherever a list of numbers is, so notebooks can pass
large meshes without building Python lists. Booleans are never numbers, even
though Python says `True == 1`: `width = true` is a mistake, not a 1.

This module checks the top level and assembles the `Scene`; each section's
keys, defaults and checks live in `rasterizer.scene.sections`, the checkers
they share in `rasterizer.scene.checks`. The section names are re-exported
here.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

from rasterizer.scene.checks import INVALID, MISSING, Validator, describe  # noqa: F401
from rasterizer.scene.schema import Scene
from rasterizer.scene.sections.animation import ANIMATION_KEYS, check_animation
from rasterizer.scene.sections.camera import CAMERA_KEYS, check_camera
from rasterizer.scene.sections.fog import FOG_KEYS, check_fog
from rasterizer.scene.sections.inline_mesh import INLINE_MESH_KEYS, MAX_ROW_ERRORS  # noqa: F401
from rasterizer.scene.sections.lights import (  # noqa: F401
    AMBIENT_KEYS,
    LIGHT_KEYS,
    UNSUPPORTED_LIGHT_TYPES,
    check_ambient,
    check_lights,
)
from rasterizer.scene.sections.materials import DEFAULT_KA, DEFAULT_KD, MATERIAL_KEYS, check_materials  # noqa: F401
from rasterizer.scene.sections.objects import OBJECT_KEYS, PRIMITIVE_PARAMETERS, TRANSFORM_KEYS, check_objects
from rasterizer.scene.sections.render import OUTPUT_KEYS, RENDER_KEYS, check_render

__all__ = [
    "scene_from_dict",
    "PRIMITIVE_PARAMETERS",
    "TOP_LEVEL_KEYS",
    "RENDER_KEYS",
    "OUTPUT_KEYS",
    "CAMERA_KEYS",
    "AMBIENT_KEYS",
    "LIGHT_KEYS",
    "MATERIAL_KEYS",
    "OBJECT_KEYS",
    "INLINE_MESH_KEYS",
    "TRANSFORM_KEYS",
    "FOG_KEYS",
    "ANIMATION_KEYS",
]

# Importable from here too, though not in __all__: UNSUPPORTED_LIGHT_TYPES,
# DEFAULT_KA, DEFAULT_KD, MAX_ROW_ERRORS, describe.

TOP_LEVEL_KEYS = ("render", "camera", "ambient", "lights", "materials", "objects", "fog", "animation")


def _scene(v: Validator, d: object) -> Scene | None:
    """The sections, each checked in this fixed order (the order their errors are listed in;
    materials before the objects that name them); None for a non-table top level."""
    if not isinstance(d, Mapping):
        v.fail((), "a table of scene sections at the top level", d)
        return None
    for key in d:
        if key not in TOP_LEVEL_KEYS:
            v.unknown_key((key,), TOP_LEVEL_KEYS)
    kw: dict[str, Any] = {}
    kw["render"] = check_render(v, d.get("render", MISSING))
    kw["camera"] = check_camera(v, d.get("camera", MISSING))
    ambient = check_ambient(v, d.get("ambient", MISSING))
    if ambient is not INVALID:
        kw["ambient"] = ambient
    kw["lights"] = check_lights(v, d.get("lights", MISSING))
    materials, names = check_materials(v, d.get("materials", MISSING))
    kw["materials"] = MappingProxyType(materials)
    kw["objects"] = check_objects(v, d.get("objects", MISSING), names)
    kw["fog"] = check_fog(v, d.get("fog", MISSING))
    kw["animation"] = check_animation(v, d.get("animation", MISSING))
    scene = Scene(**kw, source=v.err.source, base_dir=v.base_dir, warnings=tuple(v.warnings))
    # OBJ/MTL import: add the materials and warnings `file` objects brought.
    return scene if v.obj_import is None else v.obj_import.finish(scene)


def scene_from_dict(
    d: Mapping, *, source: str = "<dict>", base_dir: Path | str | None = None, allow_outside: bool = False
) -> Scene:
    """Validate a scene dict (TOML structure, DESIGN section 4) into a `Scene`.

    Raises one `SceneError` listing every problem found. `source` prefixes
    each message; `base_dir` is where relative mesh file paths resolve (the
    current directory when None), and the tree every file the scene names
    must lie in unless `allow_outside` (`scene.files`).
    """
    source = str(source)
    base = Path(base_dir) if base_dir is not None else None
    v = Validator(source, base, allow_outside)
    scene = _scene(v, d)
    v.err.raise_if_any()
    assert scene is not None  # a non-table top level always records an error
    return scene
