"""Cut-outs (issue 18, item 2: `map_d` / `opacity_map`): fragments an opacity map removes.

The reference is brute force and independent of the renderer: each pixel
centre's ray is intersected with a tilted quad in perspective, and the
texture coordinates of the hit say whether it falls inside the circular
hole of the quad's opacity map (so the background object shows there).
Pixels may differ from it only on the outline: where the analytic answer of
some 8-neighbour differs (within one pixel of the circle or the quad's edge).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rasterizer as rz
from rasterizer.memory import estimate
from rasterizer.plan import plan as make_plan
from rasterizer.scene import SceneError, scene_from_dict
from rasterizer.shading.variants import CUTOUT

W, H, FOV = 96, 80, 50.0
CAMERA_Z = 3.0
HOLE_CENTRE, HOLE_RADIUS = (0.5, 0.45), 0.3
# A planar quad tilted away from the camera: z = -0.75 (y + 1), uv = ((x + 1) / 2, (y + 1) / 2).
TILTED = [[-1, -1, 0], [1, -1, 0], [1, 1, -1.5], [-1, 1, -1.5]]
UV01 = [[0, 0], [1, 0], [1, 1], [0, 1]]
BACKDROP = [[-6, -6, -4], [6, -6, -4], [6, 6, -4], [-6, 6, -4]]


def hole_image(path: Path, size: int = 256, mode: str = "RGBA") -> Path:
    """An opacity map with a circular hole (opacity 0 inside, 1 outside), at
    texel centres; its alpha channel (RGBA, colour white) or its grey level (L)."""
    yy, xx = np.mgrid[0:size, 0:size]
    u = (xx + 0.5) / size
    v = 1.0 - (yy + 0.5) / size  # image row 0 is the top: v = 1
    opaque = np.hypot(u - HOLE_CENTRE[0], v - HOLE_CENTRE[1]) >= HOLE_RADIUS
    level = np.where(opaque, 255, 0).astype(np.uint8)
    if mode == "RGBA":
        pixels = np.dstack([np.full_like(level, 255)] * 3 + [level])
    else:
        pixels = level
    Image.fromarray(pixels, mode).save(path)
    return path


def cutout_scene(tmp_path: Path, front: dict, mode: str = "RGBA", **render) -> object:
    hole_image(tmp_path / "hole.png", mode=mode)
    return scene_from_dict({
        "render": {"width": W, "height": H, "background": [0, 0, 0], **render},
        "camera": {"position": [0, 0, CAMERA_Z], "look_at": [0, 0, 0], "fov": FOV, "near": 0.5, "far": 20},
        "materials": {"front": {"model": "unlit", "diffuse": [1, 0, 0], "opacity_map": "hole.png", **front},
                      "back": {"model": "unlit", "diffuse": [0, 0, 1]}},
        "objects": [{"material": "front", "mesh": {"positions": TILTED, "faces": [[0, 1, 2, 3]], "uvs": UV01}},
                    {"material": "back", "mesh": {"positions": BACKDROP, "faces": [[0, 1, 2, 3]]}}],
    }, base_dir=tmp_path)


def analytic_front() -> np.ndarray:
    """(H, W) bool: whether the pixel centre's ray hits the quad where it is opaque."""
    rows, cols = np.mgrid[0:H, 0:W]
    t = math.tan(math.radians(FOV) / 2.0)
    dx = (2.0 * (cols + 0.5) / W - 1.0) * t * W / H
    dy = (1.0 - 2.0 * (rows + 0.5) / H) * t
    # Ray (0, 0, 3) + s (dx, dy, -1) meets z = -0.75 (y + 1): 3 - s = -0.75 (s dy + 1).
    s = (CAMERA_Z + 0.75) / (1.0 - 0.75 * dy)
    x, y = s * dx, s * dy
    u, v = (x + 1.0) / 2.0, (y + 1.0) / 2.0
    on_quad = (u >= 0) & (u <= 1) & (v >= 0) & (v <= 1)
    return on_quad & (np.hypot(u - HOLE_CENTRE[0], v - HOLE_CENTRE[1]) >= HOLE_RADIUS)


def outline(mask: np.ndarray) -> np.ndarray:
    """Pixels with an 8-neighbour of the other value: within one pixel of the outline."""
    pad = np.pad(mask, 1, mode="edge")
    near = np.zeros_like(mask)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            near |= pad[1 + dr:1 + dr + H, 1 + dc:1 + dc + W] != mask
    return near


@pytest.mark.parametrize("mode,filt", [("RGBA", "bilinear"), ("L", "trilinear"), ("RGBA", "nearest")])
def test_the_hole_shows_the_backdrop_within_a_pixel_of_the_analytic_circle(tmp_path, mode, filt):
    scene = cutout_scene(tmp_path, {"texture_filter": filt}, mode=mode)
    result = rz.render(scene, backend="numpy")
    red = result.rgb[..., 0] > 0.5
    blue = result.rgb[..., 2] > 0.5
    assert not (red & blue).any() and (red | blue).all()  # the backdrop fills the view
    want = analytic_front()
    wrong = red != want
    assert not (wrong & ~outline(want)).any(), np.argwhere(wrong & ~outline(want))[:5]
    # The hole is there and large: the backdrop shows through it, not just around the quad.
    rows, cols = np.mgrid[0:H, 0:W]
    inside_quad_hole = ~want & (np.abs(cols - W / 2) < 10) & (np.abs(rows - H / 2) < 6)
    assert blue[inside_quad_hole].all() and inside_quad_hole.sum() > 100
    assert red.sum() > 1000


def test_without_the_map_the_quad_is_whole(tmp_path):
    scene = cutout_scene(tmp_path, {"alpha_cutoff": 0.0})  # nothing is below 0: nothing is cut
    red = rz.render(scene, backend="numpy").rgb[..., 0] > 0.5
    rows, cols = np.mgrid[0:H, 0:W]
    assert red[(np.abs(cols - W / 2) < 10) & (np.abs(rows - H / 2) < 6)].all()


@pytest.mark.parametrize("filt", ["nearest", "bilinear"])
@pytest.mark.parametrize("wrap", ["repeat", "clamp"])
def test_numba_fused_and_fragments_equal_numpy_bit_for_bit(tmp_path, filt, wrap):
    scene = cutout_scene(tmp_path, {"texture_filter": filt, "texture_wrap": wrap, "texture_scale": [1.3, 0.9],
                                    "texture_offset": [-0.2, 0.1]}, shading="phong")
    ref = rz.render(scene, backend="numpy")
    fused = rz.render(scene, backend="numba")
    frags = rz.render(scene, backend="numba", aovs=("normal",))  # the Fragments road
    for other in (fused, frags):
        np.testing.assert_array_equal(other.rgb, ref.rgb)
        np.testing.assert_array_equal(other.face, ref.face)
        np.testing.assert_array_equal(other.depth, ref.depth)
    assert (ref.rgb[..., 2] > 0.5).sum() > 100  # some of the backdrop shows


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_the_cutoff_decides_with_a_grey_ramp(tmp_path, backend):
    """A horizontal grey ramp (luminance = u): the quad is kept where u >= cutoff."""
    size = 64
    ramp = np.tile(np.round(255 * (np.arange(size) + 0.5) / size).astype(np.uint8), (size, 1))
    Image.fromarray(ramp, "L").save(tmp_path / "ramp.png")
    scene = scene_from_dict({
        "render": {"width": size, "height": size, "background": [0, 0, 0]},
        "camera": {"projection": "orthographic", "height": 2.0, "position": [0, 0, 3], "look_at": [0, 0, 0],
                   "near": 1.0, "far": 10.0},
        "materials": {"m": {"model": "unlit", "diffuse": [1, 1, 1], "opacity_map": "ramp.png",
                            "texture_filter": "nearest", "alpha_cutoff": 0.25}},
        "objects": [{"material": "m", "mesh": {"positions": [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]],
                                               "faces": [[0, 1, 2, 3]], "uvs": UV01}}],
    }, base_dir=tmp_path)
    covered = rz.render(scene, backend=backend).face >= 0
    keep_col = ramp[0] / 255.0 >= 0.25
    np.testing.assert_array_equal(covered, np.tile(keep_col, (size, 1)))
    assert 0 < keep_col.sum() < size


def test_a_scene_without_opacity_maps_runs_no_cut_out_kernel(tmp_path):
    scene = cutout_scene(tmp_path, {})
    plan = make_plan(scene)
    assert plan.variant & CUTOUT and plan.visibility == "zbuffer"
    assert any(m.startswith("opacity hole.png (cut-out below 0.5") for mp in plan.materials for m in mp.maps)
    plain = scene_from_dict({"objects": [{"mesh": "sphere"}]})
    assert not make_plan(plain).variant & CUTOUT
    from rasterizer.passes.registry import VISIBILITY_PASSES

    names = [k.name for k in VISIBILITY_PASSES["zbuffer"].kernels("phong", make_plan(plain).variant, True, "float64")]
    assert "z-buffer fill with cut-outs" not in names
    names = [k.name for k in VISIBILITY_PASSES["zbuffer"].kernels("phong", plan.variant, True, "float64")]
    assert "z-buffer fill with cut-outs" in names and "z-buffer fill" not in names
    names = [k.name for k in VISIBILITY_PASSES["abuffer"].kernels("phong", plan.variant, False, "float64")]
    assert "A-buffer fill with cut-outs and compositing" in names


@pytest.mark.parametrize("mode,filt", [("RGBA", "bilinear"), ("L", "nearest")])
def test_the_ray_cast_cuts_the_analytic_hole(tmp_path, mode, filt):
    """The ray cast tests each pixel centre's hit against the map at the hit's
    texture coordinates: the analytic circle, within a pixel of its outline."""
    scene = cutout_scene(tmp_path, {"texture_filter": filt}, mode=mode, visibility="raycast")
    assert not any("cut-outs" in w for w in make_plan(scene).warnings)
    result = rz.render(scene)
    red = result.rgb[..., 0] > 0.5
    assert (red | (result.rgb[..., 2] > 0.5)).all()
    want = analytic_front()
    wrong = red != want
    assert not (wrong & ~outline(want)).any(), np.argwhere(wrong & ~outline(want))[:5]
    # Where both decide the same way away from the outline, the ray cast and the z-buffer agree.
    z = rz.render(scene, visibility="zbuffer").rgb[..., 0] > 0.5
    assert not ((z != red) & ~outline(want)).any()
    assert (~want & ~outline(want) & ~red).sum() > 100  # the hole is there


@pytest.mark.parametrize("backend,aovs", [("numba", ()), ("numba", ("normal",)), ("numpy", ())])
def test_scanline_equals_the_zbuffer_with_cut_outs(tmp_path, backend, aovs):
    z = rz.render(cutout_scene(tmp_path, {"texture_filter": "bilinear"}, visibility="zbuffer"), backend=backend,
                  aovs=aovs)
    s = rz.render(cutout_scene(tmp_path, {"texture_filter": "bilinear"}, visibility="scanline"), backend=backend,
                  aovs=aovs)
    np.testing.assert_array_equal(s.face, z.face)
    np.testing.assert_array_equal(s.rgb, z.rgb)
    assert s.stats["cut_out_pixels"] > 100  # the hole was re-decided, pixel by pixel
    assert (s.rgb[..., 2] > 0.5).sum() > 100


def test_the_abuffer_with_one_sample_cuts_out_as_the_zbuffer_does(tmp_path):
    for backend in ("numpy", "numba"):
        z = rz.render(cutout_scene(tmp_path, {"texture_filter": "bilinear"}, visibility="zbuffer"), backend=backend)
        a = rz.render(cutout_scene(tmp_path, {"texture_filter": "bilinear"}, visibility="abuffer"), backend=backend)
        np.testing.assert_array_equal(a.face, z.face)
        np.testing.assert_array_equal(a.rgb, z.rgb)
        assert (a.rgb[..., 2] > 0.5).sum() > 100


def test_abuffer_coverage_samples_cut_per_sample_and_backends_agree(tmp_path):
    """4 x 4 coverage samples per pixel: the outline of the
    hole gets partial coverage (mixed colours), and Numba = NumPy bit for bit."""
    scene = cutout_scene(tmp_path, {"texture_filter": "bilinear"}, visibility="abuffer", coverage=4)
    ref = rz.render(scene, backend="numpy")
    fast = rz.render(scene, backend="numba")
    np.testing.assert_array_equal(fast.rgb, ref.rgb)
    np.testing.assert_array_equal(fast.face, ref.face)
    red, blue = ref.rgb[..., 0], ref.rgb[..., 2]
    want = analytic_front()
    core = ~outline(want)
    # Away from the outline: wholly the quad or wholly the backdrop.
    assert np.allclose(red[core & want], 1.0) and np.allclose(blue[core & ~want], 1.0)
    # On it: partial coverage, some of each.
    mixed = (red > 0.05) & (red < 0.95) & (blue > 0.05)
    assert mixed.sum() > 20 and not (mixed & core).any()


def test_memory_estimate_counts_the_opacity_map(tmp_path):
    with_map = estimate(cutout_scene(tmp_path, {}))
    without = estimate(scene_from_dict({
        "render": {"width": W, "height": H},
        "materials": {"front": {"model": "unlit"}, "back": {"model": "unlit"}},
        "objects": [{"material": "front", "mesh": {"positions": TILTED, "faces": [[0, 1, 2, 3]], "uvs": UV01}},
                    {"material": "back", "mesh": {"positions": BACKDROP, "faces": [[0, 1, 2, 3]]}}]}))
    assert dict(with_map.parts)["textures"] - dict(without.parts).get("textures", 0) >= 256 * 256 * 4


def test_bad_keys_are_scene_errors(tmp_path):
    hole_image(tmp_path / "hole.png")
    base = {"objects": [{"material": "m", "mesh": "sphere"}]}
    with pytest.raises(SceneError, match=r"materials\.m\.alpha_cutoff.*a number in \[0, 1\]"):
        scene_from_dict({**base, "materials": {"m": {"opacity_map": "hole.png", "alpha_cutoff": 2}}},
                        base_dir=tmp_path)
    with pytest.raises(SceneError, match=r"materials\.m\.opacity_map.*file not found"):
        scene_from_dict({**base, "materials": {"m": {"opacity_map": "nope.png"}}}, base_dir=tmp_path)
    with pytest.raises(SceneError, match=r"did you mean 'opacity_map'"):
        scene_from_dict({**base, "materials": {"m": {"opacity_mapp": "hole.png"}}}, base_dir=tmp_path)


def test_mtl_map_d_is_the_opacity_map_and_a_missing_one_is_a_counted_warning(tmp_path):
    hole_image(tmp_path / "hole.png")
    (tmp_path / "q.obj").write_text("mtllib q.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl leaf\nf 1/1 2/2 3/3 4/4\n")
    (tmp_path / "q.mtl").write_text("newmtl leaf\nKd 0.2 0.8 0.2\nmap_d -clamp on -imfchan m hole.png\n")
    scene = rz.load_scene(tmp_path / "q.obj")
    (material,) = [m for n, m in scene.materials.items() if n.endswith("leaf")]
    assert material.opacity_map == (tmp_path / "hole.png").resolve()
    assert material.texture_wrap == "clamp"
    assert any("map_d -imfchan ignored" in w for w in scene.warnings)
    result = rz.render(scene, width=64, height=64)
    assert (result.face >= 0).any() and (result.face < 0).any()
    (tmp_path / "q.mtl").write_text("newmtl leaf\nKd 0.2 0.8 0.2\nmap_d gone.png\n")
    scene = rz.load_scene(tmp_path / "q.obj")
    assert any("1 texture map could not be used (first at line 3: map_d 'gone.png'" in w for w in scene.warnings)
    assert all(m.opacity_map is None for m in scene.materials.values())
    with pytest.raises(SceneError, match=r"q\.mtl:3: map_d 'gone\.png': file not found"):
        scene_from_dict({"objects": [{"file": "q.obj", "strict": True}]}, base_dir=tmp_path)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_a_translucent_material_multiplies_its_opacity_by_the_map(tmp_path, backend):
    """Unlit red quad of opacity 0.8 with a grey ramp map (luminance = u) over
    an opaque blue backdrop, pixel-aligned: red = 0.8 ramp(u), blue = 1 - red,
    except where the ramp is below the cutoff (0.25): the backdrop alone."""
    size = 64
    ramp = np.tile(np.round(255 * (np.arange(size) + 0.5) / size).astype(np.uint8), (size, 1))
    Image.fromarray(ramp, "L").save(tmp_path / "ramp.png")
    quad = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
    scene = scene_from_dict({
        "render": {"width": size, "height": size, "background": [0, 0, 0]},
        "camera": {"projection": "orthographic", "height": 2.0, "position": [0, 0, 3], "look_at": [0, 0, 0],
                   "near": 1.0, "far": 10.0},
        "materials": {"m": {"model": "unlit", "diffuse": [1, 0, 0], "opacity": 0.8, "opacity_map": "ramp.png",
                            "texture_filter": "nearest", "alpha_cutoff": 0.25},
                      "back": {"model": "unlit", "diffuse": [0, 0, 1]}},
        "objects": [{"material": "m", "mesh": {"positions": quad, "faces": [[0, 1, 2, 3]], "uvs": UV01}},
                    {"material": "back", "mesh": {"positions": BACKDROP, "faces": [[0, 1, 2, 3]]}}],
    }, base_dir=tmp_path)
    assert make_plan(scene).visibility == "abuffer"
    rgb = rz.render(scene, backend=backend).rgb
    opacity = (ramp[0] / 255.0).astype(np.float32).astype(np.float64)  # maps are held as float32
    alpha = np.where(opacity >= 0.25, 0.8 * opacity, 0.0)
    np.testing.assert_allclose(rgb[..., 0], np.tile(alpha, (size, 1)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(rgb[..., 2], np.tile(1.0 - alpha, (size, 1)), rtol=0, atol=1e-12)
    assert (alpha == 0).sum() > 0 and (alpha > 0.7).sum() > 0


@pytest.mark.parametrize("visibility", ["zbuffer", "abuffer", "raycast"])
def test_the_shadow_map_cuts_out_too_so_light_passes_the_hole(tmp_path, visibility):
    """A horizontal quad with a round hole above a floor, lit and seen from
    straight above: through the hole the floor is lit as if nothing cast a
    shadow (the light's depth map discards the hole too)."""
    hole_image(tmp_path / "hole.png", mode="L")

    def scene(shadows):
        return scene_from_dict({
            "render": {"width": 64, "height": 64, "background": [0, 0, 0], "visibility": visibility},
            "camera": {"position": [0, 6, 0.001], "look_at": [0, 0, 0], "fov": 40, "near": 1, "far": 20},
            "lights": [{"type": "spot", "position": [0, 8, 0], "direction": [0, -1, 0], "cutoff": 40,
                        "color": [1, 1, 1], "shadows": shadows}],
            "materials": {"roof": {"model": "lambert", "diffuse": [0.2, 0.2, 0.2], "opacity_map": "hole.png",
                                   "texture_filter": "nearest"},
                          "floor": {"model": "lambert", "diffuse": [0.8, 0.8, 0.8]}},
            "objects": [
                {"material": "roof", "mesh": {"positions": [[-1, 1, 1], [1, 1, 1], [1, 1, -1], [-1, 1, -1]],
                                              "faces": [[0, 1, 2, 3]], "uvs": UV01}},
                {"material": "floor", "mesh": {"positions": [[-4, 0, 4], [4, 0, 4], [4, 0, -4], [-4, 0, -4]],
                                               "faces": [[0, 1, 2, 3]]}}],
        }, base_dir=tmp_path)

    lit = rz.render(scene(True), backend="numba")
    unshadowed = rz.render(scene(False), backend="numba")
    floor = lit.face == 1
    centre = floor[28:36, 28:36]
    assert centre.all()  # the floor shows through the hole
    np.testing.assert_array_equal(lit.rgb[28:36, 28:36], unshadowed.rgb[28:36, 28:36])
    # The hole's rim: the camera (lower, nearer) sees the floor through the hole out to radius
    # 0.6 * 6 / 5 = 0.72, the light lights it through the hole out to 0.6 * 8 / 7 = 0.686 only;
    # the ring between is seen but in the roof's shadow, so the roof still casts one.
    shadowed = floor & (lit.rgb[..., 0] < 0.5 * unshadowed.rgb[..., 0])
    assert shadowed.sum() > 20 and not shadowed[28:36, 28:36].any()
    np.testing.assert_array_equal(lit.rgb, rz.render(scene(True), backend="numpy").rgb)
