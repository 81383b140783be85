"""Scene files: schema, loading, validation (DESIGN section 4)."""

from rasterizer.scene.errors import SceneError
from rasterizer.scene.loader import load_scene, read_scene_dict
from rasterizer.scene.validate import scene_from_dict

__all__ = ["SceneError", "load_scene", "read_scene_dict", "scene_from_dict"]
