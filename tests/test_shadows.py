"""Hard shadows from depth maps (issue 19; seed 001, "Shadows").

What is checked:
- scene keys: validation, did-you-mean, and that shadows run only when asked;
- the plan lists each shadow pass (map kind, size) and the kernels;
- every backend and precision gives the same bits (NumPy's `illuminate` and
  the batched Numba lighting read the same maps through the same leaf);
- an analytic oracle: a square occluder over a plane under a point light
  (cube map) and a spot (one perspective map), the shadow's outline by
  projecting the square from the light: the rendered shadow agrees with it
  except within one pixel of the outline, at the default map size;
- the ray cast's shadow rays on sphere-and-plane scenes (spot, point and
  directional lights): the maps agree with them except on a small stated
  share of the outline's pixels, and no pixel off the outline differs (no
  acne on lit surfaces, no peter-panning gap at the contact).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.scene.errors import SceneError
from rasterizer.scene.validate import scene_from_dict

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def _floor_scene(light: dict, occluders: list[dict], *, size=160, camera=None, ambient=0.0, **render) -> dict:
    """A lambert floor (y = 0) with `occluders` over it, one light and no
    ambient light: a floor point in shadow is exactly black."""
    return {
        "render": {"width": size, "height": size, "shadows": True, **render},
        "camera": camera or {"position": [0.0, 6.0, 4.0], "look_at": [0.0, 0.0, 0.0], "fov": 50},
        "ambient": {"color": [ambient] * 3},
        "lights": [light],
        "materials": {"floor": {"model": "lambert", "ambient": [0, 0, 0], "diffuse": [0.8, 0.8, 0.8]},
                      "thing": {"model": "blinn-phong", "ambient": [0, 0, 0], "diffuse": [0.6, 0.3, 0.2],
                                "specular": [0.4, 0.4, 0.4], "shininess": 30}},
        "objects": [{"name": "floor", "mesh": "plane", "size": 12, "material": "floor"}] + occluders,
    }


SQUARE = {"name": "square", "mesh": {"positions": [[-0.5, 1.0, -0.5], [0.5, 1.0, -0.5], [0.5, 1.0, 0.5],
                                                   [-0.5, 1.0, 0.5]], "faces": [[0, 1, 2, 3]]},
          "material": "thing"}
SPHERE = {"name": "ball", "mesh": "sphere", "subdivisions": 5, "material": "thing",
          "transform": {"translate": [0.0, 1.0, 0.0]}}
CUBE = {"name": "box", "mesh": "cube", "size": 0.8, "material": "thing",
        "transform": {"translate": [-1.4, 0.4, 0.6], "rotate": [0, 30, 0]}}
POINT = {"type": "point", "position": [0.6, 3.0, 0.4]}
SPOT = {"type": "spot", "position": [0.6, 3.0, 0.4], "direction": [-0.1, -1.0, -0.05], "cutoff": 50}
DIRECTIONAL = {"type": "directional", "direction": [-0.4, -1.0, -0.3]}


# --- scene keys ---------------------------------------------------------------

def test_keys_validate_and_default_to_no_shadows():
    s = scene_from_dict({})
    assert s.render.shadows is False and s.render.shadow_map_size == 1024 and s.render.shadow_pcf == 0
    s = scene_from_dict({"render": {"shadows": True, "shadow_map_size": 512, "shadow_pcf": 2, "shadow_bias": 0.5,
                                    "shadow_slope_bias": 2},
                         "lights": [{"type": "point", "position": [0, 1, 0], "shadows": False}]})
    assert (s.render.shadows, s.render.shadow_map_size, s.render.shadow_pcf) == (True, 512, 2)
    assert (s.render.shadow_bias, s.render.shadow_slope_bias, s.lights[0].shadows) == (0.5, 2.0, False)


@pytest.mark.parametrize("table, message", [
    ({"render": {"shadows": "yes"}}, "render.shadows"),
    ({"render": {"shadow_map_size": 8}}, "render.shadow_map_size: expected an integer in [16, 8192]"),
    ({"render": {"shadow_pcf": 9}}, "render.shadow_pcf: expected an integer in [0, 4]"),
    ({"render": {"shadow_bias": -1}}, "render.shadow_bias"),
    ({"render": {"shadow": True}}, "did you mean 'shadows'?"),
    ({"lights": [{"type": "point", "position": [0, 1, 0], "shadow": True}]}, "did you mean 'shadows'?"),
    ({"lights": [{"type": "point", "position": [0, 1, 0], "shadows": 1}]}, "lights[0].shadows"),
])
def test_bad_keys_are_clear_errors(table, message):
    with pytest.raises(SceneError) as err:
        scene_from_dict(table)
    assert message in str(err.value)


# --- the plan: only when asked -----------------------------------------------

def test_plan_lists_shadow_passes_only_when_asked():
    from rasterizer.plan import plan
    from rasterizer.shading import variants as vr

    lights = [POINT, SPOT, DIRECTIONAL, {**SPOT, "cutoff": 80}]
    asked = plan(scene_from_dict(_floor_scene(lights[0], [SQUARE]) | {"lights": lights}))
    assert [(p.light, p.projection, p.views, p.size) for p in asked.shadows] == [
        (0, "cube", 6, 1024), (1, "perspective", 1, 1024), (2, "orthographic", 1, 1024), (3, "cube", 6, 1024)]
    assert asked.variant & vr.SHADOWS
    text = str(asked)
    assert "shadow pass, light 1 (spot): perspective depth map 1024x1024" in text
    assert "shadow pass, light 0 (point): cube depth map 6 x 1024x1024 (6.29 Mtexels" in text

    not_asked = scene_from_dict(_floor_scene(POINT, [SQUARE], shadows=False))
    p = plan(not_asked)
    assert p.shadows == () and not p.variant & vr.SHADOWS and "shadow" not in str(p)
    # A light's own key overrides [render]'s, both ways.
    one = _floor_scene({**POINT, "shadows": True}, [SQUARE], shadows=False)
    assert [sp.light for sp in plan(scene_from_dict(one)).shadows] == [0]
    off = _floor_scene({**POINT, "shadows": False}, [SQUARE])
    assert plan(scene_from_dict(off)).shadows == ()


def test_a_scene_without_shadows_loads_no_shadow_kernel_and_renders_no_map():
    from rasterizer.pipeline import planned_kernels
    from rasterizer.plan import plan

    scene = rz.load_scene(ROOT / "scenes" / "spotlight.toml")
    assert not any("shadow" in k for k in planned_kernels(scene, plan(scene)))
    result = rz.render(scene, width=40, height=30)
    assert "shadows" not in result.stats and "shadow_maps" not in result.stats["time"]
    shadowed = rz.load_scene(ROOT / "scenes" / "shadows.toml")
    assert "z-buffer fill (shadow maps)" in planned_kernels(shadowed, plan(shadowed))


def test_memory_estimate_counts_the_maps():
    from rasterizer import memory

    base = memory.estimate(scene_from_dict(_floor_scene(POINT, [SQUARE], shadows=False)))
    cube = memory.estimate(scene_from_dict(_floor_scene(POINT, [SQUARE])))
    spot = memory.estimate(scene_from_dict(_floor_scene(SPOT, [SQUARE], shadow_map_size=2048)))
    parts = dict(cube.parts)
    assert "shadow maps" not in dict(base.parts)
    assert parts["shadow maps"] == 1024 ** 2 * (6 * memory.SHADOW_TEXEL_BYTES + memory.SHADOW_FILL_TEXEL_BYTES)
    assert dict(spot.parts)["shadow maps"] == 2048 ** 2 * (memory.SHADOW_TEXEL_BYTES + memory.SHADOW_FILL_TEXEL_BYTES)
    result = rz.render(scene_from_dict(_floor_scene(POINT, [SQUARE], size=32, backend="numpy")))
    assert result.stats["memory"]["allocated"]["shadow maps"] <= parts["shadow maps"]


# --- backends and precisions agree -------------------------------------------

@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("shading, pcf", [("phong", 0), ("phong", 1), ("gouraud", 0), ("flat", 0)])
def test_backends_agree_bit_for_bit(shading, pcf, precision):
    table = _floor_scene(SPOT, [SPHERE, CUBE], size=64, shading=shading, shadow_pcf=pcf,
                         shading_precision=precision, shadow_map_size=256)
    scene = scene_from_dict(table)
    numpy_rgb = rz.render(scene, backend="numpy").rgb
    numba_rgb = rz.render(scene, backend="numba").rgb
    np.testing.assert_array_equal(numba_rgb, numpy_rgb)
    unshadowed = rz.render(scene, backend="numba", shadows=False).rgb
    # Not vacuous: the shadows darken a good share of the image.
    assert (np.abs(unshadowed - numba_rgb).max(axis=2) > 1e-3).sum() > 40


def test_batched_lighting_equals_illuminate_with_shadows():
    """light_points (Numba, batched) and illuminate (scalar, jitted) with the
    same shadow factors: the same bits, for every point of a real frame."""
    from rasterizer.passes import light_depth_pass, prepare
    from rasterizer.passes.inputs import frame_shading_inputs
    from rasterizer.pipeline import _begin
    from rasterizer.shading.shade import shade_points

    table = _floor_scene(POINT, [SPHERE, CUBE], size=48, shadow_map_size=128, shadow_pcf=1)
    table["objects"][0]["divisions"] = 32  # floor vertices under the shadows
    scene = scene_from_dict(table)
    frame = _begin(scene, (), True, None)
    prepare.pack(frame), prepare.front_end(frame), prepare.choose(frame), light_depth_pass.run(frame)
    inputs = frame_shading_inputs(frame)
    p, n, m = inputs.positions, inputs.normals, inputs.vertex_material
    batched = shade_points(p, n, m, inputs, "numba")
    reference = shade_points(p, n, m, inputs, "numpy")
    np.testing.assert_array_equal(batched, reference)
    unshadowed = shade_points(p, n, m, dataclasses.replace(inputs, shadow_views=None, shadow_maps=None), "numba")
    assert (np.abs(unshadowed - batched).max(axis=1) > 1e-3).sum() > 50


# --- the analytic oracle -----------------------------------------------------

def _floor_points(scene, result):
    """World-space floor point seen at each pixel centre (camera ray meets y = 0)
    and where the floor is what the pixel shows."""
    from rasterizer.frontend.screen import camera_matrices
    from rasterizer.pack import packed_scene

    settings = scene.render
    h, w = settings.height, settings.width
    m = camera_matrices(scene.camera, w / h)
    inv = np.linalg.inv(m.clip_from_world)
    cols, rows = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    ndc = np.stack([2 * cols / w - 1, 1 - 2 * rows / h], axis=-1)
    near = np.concatenate([ndc, -np.ones((h, w, 1)), np.ones((h, w, 1))], axis=-1) @ inv.T
    far = np.concatenate([ndc, np.ones((h, w, 1)), np.ones((h, w, 1))], axis=-1) @ inv.T
    a, b = near[..., :3] / near[..., 3:], far[..., :3] / far[..., 3:]
    t = a[..., 1] / (a[..., 1] - b[..., 1])
    points = a + t[..., None] * (b - a)
    floor_faces = packed_scene(scene).face_object == 0
    on_floor = (result.face >= 0) & floor_faces[np.maximum(result.face, 0)]
    return points, on_floor


def _outline_band(mask: np.ndarray, radius: int = 1) -> np.ndarray:
    """Pixels within `radius` (Chebyshev) of a pixel whose class differs: the outline, widened."""
    band = np.zeros_like(mask)
    h, w = mask.shape
    padded = np.pad(mask, radius, mode="edge")
    for dr in range(-radius, radius + 1):
        for dc in range(-radius, radius + 1):
            band |= padded[radius + dr:radius + dr + h, radius + dc:radius + dc + w] != mask
    return band


@pytest.mark.parametrize("light", [POINT, SPOT], ids=["point-cube-map", "spot-perspective-map"])
def test_square_occluder_shadow_matches_its_projection(light):
    scene = scene_from_dict(_floor_scene(light, [SQUARE], size=200))
    result = rz.render(scene)
    points, on_floor = _floor_points(scene, result)
    # The oracle: the segment from the floor point to the light crosses y = 1 inside the square.
    q = np.asarray(light["position"])
    s = 1.0 / q[1]
    cross = points + s * (q - points)
    oracle = (np.abs(cross[..., 0]) <= 0.5) & (np.abs(cross[..., 2]) <= 0.5)
    rendered = np.all(result.rgb == 0.0, axis=2)  # no ambient: a shadowed floor point is exactly black
    # Where the light reaches the floor at all without shadows (inside the spot's cone).
    check = on_floor & (rz.render(scene, shadows=False).rgb.max(axis=2) > 0)
    assert (check & oracle).sum() > 500 and (check & rendered).sum() > 500  # a real shadow, seen
    wrong = check & (rendered != oracle)
    band = _outline_band(oracle & check, 1)
    assert not (wrong & ~band).any(), np.argwhere(wrong & ~band)[:10]


# --- against the ray cast's shadow rays --------------------------------------

#: The share of the outline's pixels (the ray cast's shadow boundary, one
#: pixel wide on each side) where the maps may disagree with the shadow rays:
#: the map's texels (1024 over the light's view) against exact shapes, and the
#: tessellated sphere (subdivision 5) against the exact one. Measured: 1.8%
#: (spot), 1.6% (point), 0.7% (directional) of the band's pixels.
OUTLINE_MISMATCH = 0.05


#: Where the unshadowed light gives less than this share of its full diffuse
#: colour (N.L below it, at a sphere's terminator), the tessellated sphere's
#: own facets shadow it (they are flat, the exact sphere is not: the mesh is
#: right about itself); those pixels are left out of the comparison.
TERMINATOR_NDL = 0.02


def _shadow_mask(scene, **kw):
    shadowed = rz.render(scene, **kw)
    lit = rz.render(scene, shadows=False, **kw)
    return np.abs(lit.rgb - shadowed.rgb).max(axis=2) > 1e-6, shadowed, lit


@pytest.mark.parametrize("light", [SPOT, POINT, DIRECTIONAL], ids=["spot", "point", "directional"])
def test_maps_agree_with_shadow_rays(light):
    scene = scene_from_dict(_floor_scene(light, [SPHERE, CUBE], size=160, ambient=0.05))
    ray_mask, ray, _ = _shadow_mask(scene, visibility="raycast")
    map_mask, raster, lit = _shadow_mask(scene, visibility="zbuffer")
    # Compare where both see the same object (silhouettes differ by the tessellation).
    from rasterizer.pack import packed_scene

    face_object = packed_scene(scene).face_object
    first_face = np.r_[0, np.cumsum(np.bincount(face_object, minlength=len(scene.objects)))]
    raster_obj = np.where(raster.face >= 0, face_object[np.maximum(raster.face, 0)], -1)
    ray_obj = np.where(ray.face >= 0, np.searchsorted(first_face, np.maximum(ray.face, 0), side="right") - 1, -1)
    same = (raster_obj == ray_obj) & (ray_obj >= 0)
    # The occluders' ambient colour is black, so their lit red is kd_r N.L = 0.6 N.L (times the spot factor).
    terminator = (raster_obj == 1) & (lit.rgb[..., 0] < TERMINATOR_NDL * 0.6)
    same &= ~terminator
    assert (same & ray_mask).sum() > 300
    band = _outline_band(ray_mask & same, 1) & same
    wrong = same & (ray_mask != map_mask)
    assert not (wrong & ~band).any(), np.argwhere(wrong & ~band)[:10]  # no acne, no gap, away from the outline
    assert (wrong & band).sum() <= OUTLINE_MISMATCH * band.sum(), ((wrong & band).sum(), band.sum())


def test_contact_shadow_meets_the_object():
    """No peter-panning: right under a sphere resting on the floor, every floor
    pixel next to the contact is shadowed (a light from straight above)."""
    light = {"type": "spot", "position": [0.0, 5.0, 0.0], "direction": [0.0, -1.0, 0.0], "cutoff": 30}
    camera = {"position": [0.0, 1.0, 5.0], "look_at": [0.0, 0.3, 0.0], "fov": 30}
    scene = scene_from_dict(_floor_scene(light, [SPHERE], size=200, camera=camera))
    result = rz.render(scene)
    points, on_floor = _floor_points(scene, result)
    r = np.hypot(points[..., 0], points[..., 2])
    # The umbra from a light 4 units above the sphere's centre: a disc of
    # radius 5 tan(asin(1 / 4)) = 1.29 on the floor; within 0.9 of the
    # contact point every visible floor pixel must be dark.
    near_contact = on_floor & (r < 0.9)
    assert near_contact.sum() > 50
    assert np.all(result.rgb[near_contact] == 0.0)


def test_abuffer_shadows_agree_across_backends():
    """Translucent scenes (the A-buffer's layers, lit in batches) read the same maps."""
    scene = rz.load_scene(ROOT / "scenes" / "transparency.toml")
    kw = dict(width=48, height=36, shadows=True, shadow_map_size=256)
    numpy_rgb = rz.render(scene, backend="numpy", **kw).rgb
    numba = rz.render(scene, backend="numba", **kw)
    assert numba.stats["visibility"] == "abuffer"
    np.testing.assert_array_equal(numba.rgb, numpy_rgb)
    assert np.abs(rz.render(scene, backend="numba", width=48, height=36).rgb - numba.rgb).max() > 0.05
