"""The front end takes its viewpoint as an argument (`frontend.screen`): the
depth a pass rasterizes from another camera (a light, a second view) is the
depth a render from that camera reports, on both backends."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.frontend.screen import Viewport, camera_matrices, scene_screen_triangles, screen_triangles
from rasterizer.pack import pack_scene
from rasterizer.scene.schema import Camera
from rasterizer.visibility.zbuffer import zbuffer_visible

SCENES = Path(__file__).resolve().parents[1] / "scenes"
VIEWS = [
    Camera(position=(3.0, 4.0, 5.0), look_at=(0.0, 0.5, 0.0), fov=50.0, near=1.0, far=20.0),
    Camera(projection="orthographic", position=(0.0, 6.0, 0.01), look_at=(0.0, 0.0, 0.0), height=4.0, near=0.5,
           far=12.0),
]


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("view", VIEWS)
@pytest.mark.parametrize("name", ["teapot", "spheres"])
def test_depth_from_another_viewpoint_is_that_viewpoint_s_render(name, view, backend):
    scene = rz.load_scene(SCENES / f"{name}.toml")
    packed = pack_scene(scene)
    matrices = camera_matrices(view, 48 / 32)
    screen = screen_triangles(packed.positions, packed.triangles, packed.triangle_cull, matrices.clip_from_world,
                              Viewport(48, 32), backend)
    _ids, depth, _stats = zbuffer_visible(screen, backend)
    seen = rz.render(dataclasses.replace(scene, camera=view), width=48, height=32, visibility="zbuffer",
                     backend=backend)
    assert np.isfinite(depth).mean() > 0.05  # the object is in view, not an empty map
    np.testing.assert_array_equal(depth, seen.depth)


def test_a_scene_s_own_camera_gives_the_render_s_screen_triangles():
    scene = rz.load_scene(SCENES / "teapot.toml")
    scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, width=40, height=30, samples=2))
    own = scene_screen_triangles(scene)
    packed = pack_scene(scene)
    matrices = camera_matrices(scene.camera, 40 / 30)
    again = screen_triangles(packed.positions, packed.triangles, packed.triangle_cull, matrices.clip_from_world,
                             Viewport(80, 60), "numba")
    assert len(own) > 100 and (own.width, own.height) == (80, 60)
    for field in ("x", "y", "z", "inv_w", "area", "bias", "bbox", "bary", "source", "front"):
        np.testing.assert_array_equal(getattr(own, field), getattr(again, field))
