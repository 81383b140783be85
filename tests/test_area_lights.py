"""Area lights and soft shadows (issue 19, item 2; seed 001, "Light Sources" and "Shadows").

What is checked:
- scene keys: the area light validates (clear errors, did-you-mean), is no
  longer warned as unsupported, and becomes its sample lights;
- the sample pattern: stratified in both axes, inside the emitter, weights
  summing to the emitter's area;
- the integration against analytic irradiance: a uniform disk over an
  on-axis point (E = pi L r^2 / (r^2 + d^2)) and a rectangle over a point
  below its corner (the differential-to-parallel-rectangle form factor),
  converging as the sample count grows; one-sided emitters;
- soft shadows: the rasterized shadow maps (one per sample) agree with the
  ray cast's shadow rays (one per sample, the ground truth) on a sphere over
  a plane within the stated tolerances; the penumbra's width matches the
  similar-triangles prediction for a straight occluder edge, in both paths;
- the plan lists every sample's pass with its map size; the memory
  estimate counts the maps; the backends agree bit for bit; the bytes are
  the same at one and two threads.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.scene import area_lights as al
from rasterizer.scene.errors import SceneError
from rasterizer.scene.validate import scene_from_dict
from tests.threads import at_one_and_two_threads, image_bytes


def _looking_down(light: dict, objects=(), *, size=33, pixel=0.1, shadows=False, floor=40.0, divisions=1,
                  **render) -> dict:
    """An orthographic camera straight down at a white Lambert floor (y = 0),
    `pixel` world units per pixel, the image centre on the origin, no
    ambient light: a pixel's red channel is the irradiance there (kd = 1)."""
    return {
        "render": {"width": size, "height": size, "shading": "phong", "shadows": shadows, **render},
        "camera": {"projection": "orthographic", "position": [0, 10, 0], "look_at": [0, 0, 0], "up": [0, 0, -1],
                   "height": size * pixel},
        "ambient": {"color": [0, 0, 0]},
        "lights": [light],
        "materials": {"floor": {"model": "lambert", "ambient": [0, 0, 0], "diffuse": [1, 1, 1]},
                      "thing": {"model": "lambert", "ambient": [0, 0, 0], "diffuse": [0.5, 0.5, 0.5]}},
        "objects": [{"name": "floor", "mesh": "plane", "size": floor, "divisions": divisions, "material": "floor"},
                    *objects],
    }


DISK = {"type": "area", "shape": "disk", "position": [0, 1.5, 0], "normal": [0, -1, 0], "radius": 1.0}
RECT = {"type": "area", "position": [0.3, 3.0, 0.2], "normal": [0, -1, 0], "size": [1.5, 1.0]}
BALL = {"name": "ball", "mesh": "sphere", "subdivisions": 5, "material": "thing",
        "transform": {"translate": [0, 1.0, 0], "scale": 0.5}}


# --- scene keys ---------------------------------------------------------------

def test_an_area_light_becomes_its_samples_without_a_warning():
    s = scene_from_dict(_looking_down({**RECT, "samples": 9, "color": [1, 0.5, 0.25], "intensity": 2}))
    assert s.warnings == ()
    assert len(s.lights) == 9
    assert {l.type for l in s.lights} == {"spot"}
    assert [l.area_sample for l in s.lights] == list(range(9))
    assert all(l.area_light == 0 and l.area_samples == 9 for l in s.lights)
    assert all(l.cutoff == 90.0 and l.exponent == 1.0 and l.direction == (0.0, -1.0, 0.0) for l in s.lights)
    assert all(l.attenuation == al.AREA_ATTENUATION for l in s.lights)
    assert all(l.shadow_map_size == al.AREA_SHADOW_MAP_SIZE for l in s.lights)
    # Radiance times area / N per sample: the samples sum to radiance times area.
    total = np.sum([l.diffuse for l in s.lights], axis=0)
    np.testing.assert_allclose(total, 2 * np.array([1, 0.5, 0.25]) * 1.5 * 1.0, rtol=1e-14)
    # The samples lie on the emitter (the plane y = 3, inside the rectangle).
    p = np.array([l.position for l in s.lights])
    assert np.all(p[:, 1] == 3.0)
    assert np.all(np.abs(p[:, 0] - 0.3) < 0.75) and np.all(np.abs(p[:, 2] - 0.2) < 0.5)
    # The shape follows from size or radius; a disk's samples lie inside its radius.
    d = scene_from_dict(_looking_down({k: v for k, v in DISK.items() if k != "shape"}))
    q = np.array([l.position for l in d.lights])
    assert len(d.lights) == al.AREA_SAMPLES_DEFAULT and np.all(np.hypot(q[:, 0], q[:, 2]) < 1.0)


@pytest.mark.parametrize("light, message", [
    ({**RECT, "nromal": [0, -1, 0]}, "lights[0].nromal: unknown key; did you mean 'normal'?"),
    ({k: v for k, v in RECT.items() if k != "normal"}, "lights[0].normal: missing"),
    ({k: v for k, v in RECT.items() if k != "position"}, "lights[0].position: missing"),
    ({**RECT, "size": [1.0, 0.0]}, "lights[0].size[1]: expected a number > 0"),
    ({**RECT, "size": 2.0}, "lights[0].size: expected [width, height]"),
    ({**RECT, "radius": 1.0}, "lights[0].radius: only a disk area light has a radius"),
    ({**DISK, "size": [1, 1]}, "lights[0].size: only a rectangle area light has a size"),
    ({**DISK, "shape": "circle"}, "lights[0].shape: expected"),
    ({**RECT, "samples": 0}, "lights[0].samples: expected an integer in [1, 256]"),
    ({**RECT, "samples": al.AREA_SAMPLES_MAX + 1}, "lights[0].samples: expected an integer in [1, 256]"),
    ({**RECT, "tangent": [0, 2, 0]}, "lights[0].tangent: expected a direction not parallel to the normal"),
    ({**RECT, "attenuation": [0, 0, 0]}, "lights[0].attenuation: expected 3 numbers >= 0, not all zero"),
    ({**RECT, "shadow_map_size": 8}, "lights[0].shadow_map_size: expected an integer in [16, 8192]"),
    ({**RECT, "direction": [0, -1, 0]}, "lights[0].direction: unknown key"),
])
def test_bad_area_light_keys_are_clear_errors(light, message):
    with pytest.raises(SceneError) as info:
        scene_from_dict(_looking_down(light), source="scene.toml")
    assert message in str(info.value)
    assert "scene.toml" in str(info.value)


def test_the_pattern_is_stratified_and_fixed():
    for n in (1, 4, 16, 64, 256):
        uv = np.array(al.unit_square_samples(n))
        assert np.all((uv > 0) & (uv < 1))
        # Power of two: one sample in each of the N columns and each of the N rows.
        assert sorted(np.floor(uv[:, 0] * n).astype(int)) == list(range(n))
        assert sorted(np.floor(uv[:, 1] * n).astype(int)) == list(range(n))
    assert al.unit_square_samples(16) == al.unit_square_samples(16)
    # The concentric map keeps areas: a quarter of the square's area lands in each quadrant ring.
    uv = np.array(al.unit_square_samples(256))
    xy = np.array([al.concentric_disk(u, v) for u, v in uv])
    r = np.hypot(xy[:, 0], xy[:, 1])
    assert r.max() < 1.0
    assert abs((r < math.sqrt(0.5)).mean() - 0.5) <= 1.0 / 16  # half the area inside radius 1/sqrt(2)


# --- integration against analytic irradiance ------------------------------------

def _centre_irradiance(light: dict) -> float:
    r = rz.render(scene_from_dict(_looking_down(light)))
    return float(r.rgb[16, 16, 0])  # the odd image's centre pixel is the origin


def test_disk_irradiance_converges_to_the_on_axis_formula():
    radius, height = 1.0, 1.5
    exact = math.pi * radius ** 2 / (radius ** 2 + height ** 2)  # L = 1, both cosines 1 on the axis
    errors = [abs(_centre_irradiance({**DISK, "samples": n}) - exact) / exact for n in (16, 64, 256)]
    # About 1/N: each fourfold sample count cuts the error at least threefold.
    assert errors[1] < errors[0] / 3 and errors[2] < errors[1] / 3, errors
    assert errors[2] < 3e-3, errors


def test_rectangle_irradiance_converges_to_its_form_factor():
    a, b, h = 1.0, 2.0, 1.5
    A, B = a / h, b / h
    # A point below the rectangle's corner, parallel planes: E = pi L F.
    form_factor = (A / math.sqrt(1 + A * A) * math.atan(B / math.sqrt(1 + A * A))
                   + B / math.sqrt(1 + B * B) * math.atan(A / math.sqrt(1 + B * B))) / (2 * math.pi)
    exact = math.pi * form_factor
    light = {"type": "area", "position": [a / 2, h, b / 2], "normal": [0, -1, 0], "size": [a, b], "tangent": [1, 0, 0]}
    errors = [abs(_centre_irradiance({**light, "samples": n}) - exact) / exact for n in (16, 64, 256)]
    assert errors[1] < errors[0] / 2 and errors[2] < errors[1] / 2, errors
    assert errors[2] < 6e-3, errors


def test_emitters_are_one_sided():
    """The floor behind the emitter (it faces up) gets no light at all."""
    up = rz.render(scene_from_dict(_looking_down({**DISK, "normal": [0, 1, 0]})))
    down = rz.render(scene_from_dict(_looking_down(DISK)))
    assert np.all(up.rgb == 0.0)
    assert down.rgb[16, 16, 0] > 0.5


# --- soft shadows -------------------------------------------------------------------

def _shares(light: dict, objects, visibility: str, **kw):
    """The share of the light reaching each pixel (shadowed / unshadowed
    irradiance), and the mask of floor pixels."""
    shadowed = rz.render(scene_from_dict(_looking_down(light, objects, shadows=True, **kw)), visibility=visibility)
    lit = rz.render(scene_from_dict(_looking_down(light, objects, shadows=False, **kw)), visibility=visibility)
    floor = shadowed.face == shadowed.face[0, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(floor, shadowed.rgb[..., 0] / lit.rgb[..., 0], 1.0), floor


def test_rasterized_soft_shadow_agrees_with_shadow_rays():
    """A sphere over a plane under a 1.5 x 1 rectangle, 16 samples, the
    default 512^2 map per sample: the shadow share differs from the ray
    cast's by under 0.001 on average over the floor (measured 0.00033), by
    under 1.5 samples' shares anywhere (0.076: a pixel on a sample's
    outline, where the tessellated sphere's edge and the map's texels move
    it), and by more than one sample's share on under 2% of the penumbra
    (0.9%)."""
    n = 16
    light = {**RECT, "samples": n}
    ras, floor = _shares(light, [BALL], "zbuffer", size=101, pixel=0.04, floor=8.0)
    ray, floor_ray = _shares(light, [BALL], "raycast", size=101, pixel=0.04, floor=8.0)
    both = floor & floor_ray
    diff = np.abs(ras - ray)[both]
    penumbra = both & (ray > 0.01) & (ray < 0.99)
    assert penumbra.sum() > 1500 and (both & (ray < 1e-3)).sum() > 20  # not vacuous: an umbra and a penumbra
    assert diff.mean() < 0.001, diff.mean()
    assert diff.max() < 1.5 / n, diff.max()
    assert (np.abs(ras - ray)[penumbra] > 1.0 / n).sum() < 0.02 * penumbra.sum()


@pytest.mark.parametrize("visibility", ["raycast", "zbuffer"])
def test_penumbra_width_matches_similar_triangles(visibility):
    """A light 2 wide at height H = 3 over a straight occluder edge at height
    h = 1: the penumbra on the floor is w h / (H - h) = 1 wide. With N point
    samples the partly lit pixels span (w - w / N) h / (H - h) (the outermost
    samples sit w / 2N inside the emitter's ends): 0.9375 for N = 16."""
    n, w, height, edge = 16, 2.0, 3.0, 1.0
    light = {"type": "area", "position": [0, height, 0], "normal": [0, -1, 0], "size": [w, 0.1],
             "tangent": [1, 0, 0], "samples": n}
    occluder = {"name": "edge", "mesh": "plane", "size": 6, "material": "thing",
                "transform": {"translate": [-3.0, edge, 0.0]}}  # covers x < 0 at y = 1
    # Seen from below, so the occluder does not hide the floor.
    table = _looking_down(light, [occluder], size=201, pixel=0.01, shadows=True, floor=8.0)
    table["render"]["height"] = 11
    table["camera"] = {**table["camera"], "position": [0, -10, 0], "height": 11 * 0.01}
    shadowed = rz.render(scene_from_dict(table), visibility=visibility)
    table["render"]["shadows"] = False
    lit = rz.render(scene_from_dict(table), visibility=visibility)
    share = shadowed.rgb[5, :, 0] / lit.rgb[5, :, 0]
    partial = np.nonzero((share > 1e-6) & (share < 1 - 1e-6))[0]
    assert (share < 1e-6).sum() > 20 and (share > 1 - 1e-6).sum() > 20  # an umbra and a lit side
    measured = (partial[-1] - partial[0] + 1) * 0.01
    predicted = (w - w / n) * edge / (height - edge)
    assert abs(measured - predicted) <= 0.02, (measured, predicted)


# --- plan, memory, backends, threads ---------------------------------------------------

def test_plan_lists_each_sample_pass_and_memory_counts_the_maps():
    from rasterizer import memory
    from rasterizer.plan import plan

    s = scene_from_dict(_looking_down({**RECT, "samples": 4}, [BALL], shadows=True))
    text = str(plan(s))
    for k in range(1, 5):
        assert f"(area light 0, sample {k} of 4): perspective depth map 512x512" in text
    assert "area light 0: 4 samples as spot lights 0 to 3 (4 kept)" in text
    assert "4 shadow passes of 512x512 (1.05 Mtexels" in text
    parts = dict(memory.estimate(s).parts)
    assert parts["shadow maps"] == 512 ** 2 * (4 * memory.SHADOW_TEXEL_BYTES + memory.SHADOW_FILL_TEXEL_BYTES)
    raycast = str(plan(scene_from_dict(_looking_down({**RECT, "samples": 4}, [BALL], shadows=True,
                                                     visibility="raycast"))))
    assert "soft shadows by 4 shadow rays per shaded sample" in raycast
    assert "depth map" not in raycast
    unshadowed = str(plan(scene_from_dict(_looking_down({**RECT, "samples": 4}, [BALL]))))
    assert "shadow pass" not in unshadowed and "soft shadows" not in unshadowed


@pytest.mark.parametrize("shading", ["phong", "gouraud"])
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_backends_agree_bit_for_bit(shading, precision):
    s = scene_from_dict(_looking_down({**RECT, "samples": 4}, [BALL], size=48, shadows=True, shading=shading,
                                      shading_precision=precision, pixel=0.08, floor=8.0, divisions=32))
    numba_rgb = rz.render(s, backend="numba").rgb
    np.testing.assert_array_equal(numba_rgb, rz.render(s, backend="numpy").rgb)
    assert (np.abs(numba_rgb - rz.render(s, shadows=False).rgb).max(axis=2) > 1e-3).sum() > 100


@pytest.mark.parametrize("visibility", ["zbuffer", "raycast"])
def test_same_bytes_at_one_and_two_threads(visibility):
    s = scene_from_dict(_looking_down({**RECT, "samples": 8}, [BALL], size=64, shadows=True, pixel=0.06, floor=8.0))
    images = at_one_and_two_threads(lambda: image_bytes(rz.render(s, visibility=visibility)))
    assert images[0] == images[1]


def test_sample_maps_cover_only_where_shadows_can_fall():
    """A sample's map holds where the ball and the floor meet in its view (the
    ball's cone), not the floor's wide cone: a narrower map, every ball vertex
    inside it; a non-convex mesh alone keeps its own cone (it may shadow itself)."""
    from rasterizer.geometry.transforms import view_from_world
    from rasterizer.pack import pack_scene
    from rasterizer.passes.light_depth_pass import _fitted, object_vertex_groups

    s = scene_from_dict(_looking_down({**RECT, "samples": 1}, [BALL], shadows=True, floor=8.0))
    packed = pack_scene(s)
    light = s.lights[0]
    groups = object_vertex_groups(s, packed)
    assert [convex for _, convex in groups] == [True, True]
    every = _fitted(light.position, light.direction, packed.positions)
    fitted = _fitted(light.position, light.direction, packed.positions, groups)
    assert fitted.fov < every.fov / 3, (fitted.fov, every.fov)
    ball = packed.positions[groups[1][0]]
    q = ball @ view_from_world(fitted)[:3, :3].T + view_from_world(fitted)[:3, 3]
    half = np.tan(np.radians(fitted.fov) / 2)
    assert np.all(-q[:, 2] > 0) and np.all(np.abs(q[:, :2]) <= half * -q[:, 2:3])
    high = {**RECT, "samples": 1, "position": [0.3, 6.0, 0.2]}  # above the teapot (3.15 tall)
    teapot = scene_from_dict(_looking_down(high, [{"mesh": "teapot", "level": 2}], shadows=True, floor=8.0))
    tp = pack_scene(teapot)
    (_, floor_convex), (pot_ids, pot_convex) = object_vertex_groups(teapot, tp)
    assert floor_convex and not pot_convex
    light = teapot.lights[0]
    alone = _fitted(light.position, light.direction, tp.positions, [(pot_ids, False)])
    assert 0 < alone.fov < 2 * 80.0


def test_check_counts_an_area_light_once(capsys):
    from rasterizer.cli import main

    path = __import__("pathlib").Path(__file__).resolve().parents[1] / "scenes" / "teapot_area_light.toml"
    assert main(["check", str(path)]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == f"{path}: ok (2 objects, 2 lights (1 area, as 16 sample lights), 2 materials)"
