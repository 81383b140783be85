"""rasterizer: a software rasterizer in Python (NumPy + Numba).

The public surface (DESIGN section 5). Everything loads on first use: the
scene package (NumPy) when a scene is loaded, the pipeline and its Numba
kernels when something is rendered. So `import rasterizer` costs nothing,
`--help` imports neither NumPy nor Numba, and scene validation never
imports Numba.
"""

__all__ = ["load_scene", "scene_from_dict", "render", "render_many", "sweep_jobs", "frame_jobs", "Job", "Result",
           "SceneError", "show", "explain"]
__version__ = "0.1.0"

# Public name -> the module that defines it.
_LAZY = {
    "load_scene": "rasterizer.scene",
    "scene_from_dict": "rasterizer.scene",
    "SceneError": "rasterizer.scene",
    "render": "rasterizer.pipeline",
    "render_many": "rasterizer.jobs",
    "Job": "rasterizer.jobs",
    "sweep_jobs": "rasterizer.jobs",
    "frame_jobs": "rasterizer.jobs",
    "Result": "rasterizer.result",
    "explain": "rasterizer.explain",
    "show": "rasterizer.image.show",
}


def __getattr__(name):
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module 'rasterizer' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module_name), name)
    if name != "render":
        # Cache it (later lookups skip __getattr__). `render` is looked up
        # each time, so a stand-in for `rasterizer.pipeline.render` (the CLI
        # tests swap one in) is seen.
        globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
