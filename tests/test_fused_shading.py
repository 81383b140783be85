"""The fused resolve-and-shade pass (`shading.shade.shade_visible`) against
the two-pass path it replaces (resolve into Fragments, then shade), on the
Numba backend: the same bits, every opaque visibility path, every shading
mode, on scenes with two-sided lighting, fog, clipping and supersampling."""

from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.geometry.transforms import view_from_world
from rasterizer.pack import pack_scene
from rasterizer.passes.inputs import shading_inputs as _shading_inputs
from rasterizer.pipeline import _with_overrides, screen_triangles
from rasterizer.plan import plan
from rasterizer.shading.shade import shade, shade_visible
from rasterizer.visibility.scanline import scanline_visible
from rasterizer.visibility.zbuffer import resolve, zbuffer_visible

SCENES = Path(__file__).resolve().parents[1] / "scenes"
NAMES = ["teapot", "two_sided", "fog", "spotlight", "antialias", "metal_vs_plastic"]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("visibility", ["zbuffer", "scanline"])
def test_fused_pass_equals_resolve_then_shade(name, shading, visibility):
    scene = rz.load_scene(SCENES / f"{name}.toml")
    w, h = scene.render.width // 4, scene.render.height // 4
    scene = _with_overrides(scene, {"shading": shading, "width": w, "height": h})
    screen = screen_triangles(scene)
    packed = pack_scene(scene)
    inputs = _shading_inputs(scene, packed, view_from_world(scene.camera), plan(scene, screen=screen))
    if visibility == "zbuffer":
        ids, fill_depth, _ = zbuffer_visible(screen, "numba")
    else:
        (ids, _), fill_depth = scanline_visible(screen, "numba"), None
    frags = resolve(screen, ids.copy(), "numba")
    two_pass_rgb, _ = shade(frags, inputs, shading, "numba")
    rgb, depth, face, _ = shade_visible(ids, screen, inputs, shading, None if fill_depth is None else fill_depth.copy())
    assert frags.covered.mean() > 0.05  # a real image, not an empty one
    np.testing.assert_array_equal(rgb, two_pass_rgb)
    np.testing.assert_array_equal(depth, frags.depth)
    np.testing.assert_array_equal(face, np.where(frags.covered, packed.triangle_face[np.maximum(frags.triangle, 0)], -1))


@pytest.mark.parametrize("name", ["teapot", "two_sided", "spheres"])
def test_render_with_and_without_the_normal_aov_gives_the_same_image(name):
    """The normal AOV takes the two-pass path; the image must not notice."""
    scene = rz.load_scene(SCENES / f"{name}.toml")
    w, h = scene.render.width // 4, scene.render.height // 4
    a = rz.render(scene, width=w, height=h)
    b = rz.render(scene, width=w, height=h, aovs=("normal",))
    np.testing.assert_array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.face, b.face)
    assert a.stats["fragments"] == b.stats["fragments"]
