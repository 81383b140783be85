"""Re-rendering a scene reuses its packed arrays (`pack.packed_scene`),
and only while the objects and materials are the very same values."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.pack import PACKED_CACHE_SIZE, pack_scene, packed_scene

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def test_same_scene_reuses_arrays_equal_to_a_fresh_pack():
    scene = rz.load_scene(SCENES / "spheres.toml")
    a = packed_scene(scene)
    assert packed_scene(scene) is a
    # Other render settings or camera: the same objects, the same arrays.
    moved = dataclasses.replace(scene, camera=dataclasses.replace(scene.camera, fov=scene.camera.fov + 5))
    assert packed_scene(moved) is a
    fresh = pack_scene(scene)
    for f in dataclasses.fields(fresh):
        value = getattr(a, f.name)
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(value, getattr(fresh, f.name))


@pytest.mark.parametrize("name", ["two_sided", "transparency", "antialias", "fog"])
@pytest.mark.parametrize("visibility", ["zbuffer", "scanline", "abuffer", "raycast"])
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_rendering_never_writes_into_the_reused_packed_arrays(name, visibility, shading):
    scene = rz.load_scene(SCENES / f"{name}.toml")
    w, h = max(scene.render.width // 8, 4), max(scene.render.height // 8, 4)
    packed = packed_scene(scene)
    before = {f.name: getattr(packed, f.name).copy() for f in dataclasses.fields(packed)
              if isinstance(getattr(packed, f.name), np.ndarray)}
    for backend in ("numba", "numpy"):
        first = rz.render(scene, visibility=visibility, shading=shading, backend=backend, width=w, height=h)
        again = rz.render(scene, visibility=visibility, shading=shading, backend=backend, width=w, height=h)
        np.testing.assert_array_equal(first.rgb, again.rgb)
    assert packed_scene(scene) is packed
    for field, value in before.items():
        np.testing.assert_array_equal(getattr(packed, field), value, err_msg=field)


def test_other_objects_or_materials_are_packed_anew():
    scene = rz.load_scene(SCENES / "spheres.toml")
    a = packed_scene(scene)
    fewer = dataclasses.replace(scene, objects=scene.objects[:1])
    b = packed_scene(fewer)
    assert b is not a and b.n_triangles < a.n_triangles
    reloaded = rz.load_scene(SCENES / "spheres.toml")  # equal values, new objects: packed again
    assert packed_scene(reloaded) is not a


def test_the_cache_is_bounded():
    scenes = [rz.load_scene(SCENES / "spheres.toml") for _ in range(PACKED_CACHE_SIZE + 1)]
    first = packed_scene(scenes[0])
    for s in scenes[1:]:
        packed_scene(s)
    assert packed_scene(scenes[0]) is not first  # evicted
