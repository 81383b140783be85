"""rasterizer: a software rasterizer in Python (NumPy + Numba).

The public surface (DESIGN section 5). Heavy modules (the pipeline and its
Numba kernels) load on first use, so `import rasterizer`, `--help` and scene
validation never import Numba.
"""

from rasterizer.scene import SceneError, load_scene, scene_from_dict

__all__ = ["load_scene", "scene_from_dict", "render", "Result", "SceneError"]
__version__ = "0.1.0"


def __getattr__(name):
    if name == "render":
        from rasterizer.pipeline import render

        return render
    if name == "Result":
        from rasterizer.result import Result

        return Result
    raise AttributeError(f"module 'rasterizer' has no attribute {name!r}")
