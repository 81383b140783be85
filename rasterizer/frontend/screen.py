"""The front end: a camera and a viewport in, clipped and snapped screen triangles out.

Every rasterizing pass starts here, from whatever viewpoint it needs (the
scene's camera, a light, a second camera, a tile): the camera and the
viewport are arguments, never read from a scene's `[render]` table.

Two steps, timed apart by the pipeline:

  project   world -> clip space per vertex (Numba: with outcodes and, for
            vertices inside every clip plane, the divide, viewport map and
            1/256-pixel snap; NumPy: clip coordinates per triangle corner,
            then homogeneous clipping);
  assemble  clip straddlers, divide, viewport, snap, orient, cull, bound
            (`frontend.setup`): the `ScreenTriangles` every visibility path
            reads.

Both backends give the same ScreenTriangles bit for bit
(tests/test_front_end.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rasterizer.frontend.setup import ScreenTriangles, setup_triangles, setup_vertices, transform_vertices
from rasterizer.geometry.clipping import clip_triangles
from rasterizer.geometry.transforms import apply_homogeneous, clip_from_view, view_from_world


@dataclass(frozen=True)
class Viewport:
    """The raster a pass draws into, in samples (pixels times supersampling)."""

    width: int
    height: int


@dataclass(frozen=True)
class CameraMatrices:
    """A viewpoint's matrices: world to view (eye) space, and world to clip space."""

    view_from_world: np.ndarray
    clip_from_world: np.ndarray


def camera_matrices(camera, aspect: float) -> CameraMatrices:
    """The matrices of a scene `Camera` for an image of width / height `aspect`."""
    view = view_from_world(camera)
    return CameraMatrices(view, clip_from_view(camera, aspect) @ view)


def project(positions_world: np.ndarray, triangles: np.ndarray, clip_from_world: np.ndarray, viewport: Viewport,
            backend: str):
    """The per-vertex step: `ScreenVertices` (Numba) or `ClippedTriangles` (NumPy)."""
    if backend == "numba":
        return transform_vertices(clip_from_world, positions_world, viewport.width, viewport.height)
    return clip_triangles(apply_homogeneous(clip_from_world, positions_world), triangles)


def assemble(projected, triangles: np.ndarray, cull_back: np.ndarray | None, viewport: Viewport,
             backend: str) -> ScreenTriangles:
    """The per-triangle step over `project`'s output: oriented, bounded screen
    triangles; `cull_back[t]` drops triangle t where it shows its back."""
    if backend == "numba":
        return setup_vertices(projected, triangles, cull_back)
    return setup_triangles(projected, viewport.width, viewport.height, cull_back)


def screen_triangles(positions_world: np.ndarray, triangles: np.ndarray, cull_back: np.ndarray | None,
                     clip_from_world: np.ndarray, viewport: Viewport, backend: str = "numpy") -> ScreenTriangles:
    """World-space triangles seen through `clip_from_world` on `viewport`."""
    projected = project(positions_world, triangles, clip_from_world, viewport, backend)
    return assemble(projected, triangles, cull_back, viewport, backend)


def scene_screen_triangles(scene) -> ScreenTriangles:
    """A scene's triangles through its own camera at its render size (times
    its supersampling), on the NumPy backend: for traces, notebooks and the
    plan's visibility rule outside a render."""
    from rasterizer.pack import pack_scene

    packed = pack_scene(scene)
    settings = scene.render
    s = settings.samples
    matrices = camera_matrices(scene.camera, settings.width / settings.height)
    return screen_triangles(packed.positions, packed.triangles, packed.triangle_cull, matrices.clip_from_world,
                            Viewport(settings.width * s, settings.height * s), "numpy")


_TINY_POSITIONS = np.array([[0.0, 0.0, -2.0], [1.0, 0.0, -2.0], [0.0, 1.0, -2.0], [0.0, 0.0, 5.0]])


def _tiny_clip_from_world() -> np.ndarray:
    m = np.eye(4)
    m[3] = [0.0, 0.0, -1.0, 0.0]
    return m


def load_kernels() -> None:
    """Compile (or load from Numba's cache) the Numba front end and the
    float64 view-space pass, on one triangle inside the view and one
    crossing the near plane (so the clipping path is loaded too)."""
    clip_from_world = _tiny_clip_from_world()
    vertices = transform_vertices(clip_from_world, _TINY_POSITIONS, 2, 2)
    setup_vertices(vertices, np.array([[0, 1, 2], [0, 1, 3]]), np.zeros(2, bool))
    load_view_kernels(np.float64)


def load_view_kernels(dtype) -> None:
    """Compile (or load) the view-space pass writing `dtype` (the shading
    precision's float type: float32 only for `shading_precision = "float32"`,
    so a float64 scene's first run does not compile it)."""
    from rasterizer.frontend.view_space import view_attributes

    p = _TINY_POSITIONS
    view_attributes(_tiny_clip_from_world(), p, p, np.empty((4, 3), dtype), np.empty((4, 3), dtype))
