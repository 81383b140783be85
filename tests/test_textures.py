"""Textures (issue 18, item 2): texture coordinates, diffuse maps, wrap modes, filters and mipmaps.

The references are brute force and independent of the renderer's code:

- a quad facing an orthographic camera and filling the view exactly, so
  pixel (col, row)'s centre has texture coordinates ((col + 1/2) / W,
  1 - (row + 1/2) / H): nearest filtering must reproduce a texture of the
  image's size texel for texel, and bilinear filtering the direct formula;
- with a texture 4 times the image's size the footprint of a pixel is 4
  texels (lambda = 2 exactly), so trilinear filtering reads level 2 of the
  box pyramid, pixel-aligned: the mean of each 4 x 4 block;
- on a receding plane in perspective the analytic screen derivatives equal
  central differences of texture coordinates found by intersecting each
  sample's ray with the plane.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rasterizer as rz
from rasterizer.jit import python_function
from rasterizer.memory import estimate
from rasterizer.scene import SceneError, scene_from_dict
from rasterizer.scene.obj import read_obj
from rasterizer.scene.obj_mesh import obj_mesh
from rasterizer.scene.textures import mip_pyramid
from rasterizer.scene.vertex_colors import srgb_to_linear

DATA = Path(__file__).parent / "data" / "obj"
ROOT = Path(__file__).resolve().parents[1]
QUAD = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
UV01 = [[0, 0], [1, 0], [1, 1], [0, 1]]


def write_texture(path: Path, pixels: np.ndarray) -> Path:
    Image.fromarray(pixels.astype(np.uint8)).save(path)
    return path


def random_texture(tmp_path: Path, size: int, seed: int = 1, name: str = "t.png") -> tuple[Path, np.ndarray]:
    """A random RGB PNG (size x size) and its linear colours, row 0 the image's top."""
    pixels = np.random.default_rng(seed).integers(0, 256, (size, size, 3))
    return write_texture(tmp_path / name, pixels), srgb_to_linear(pixels / 255.0).astype(np.float32)


def ortho_quad(tmp_path: Path, size: int, material: dict, uvs=UV01, shading: str = "phong", **render) -> object:
    """An unlit quad filling an orthographic view of size x size pixels exactly."""
    return scene_from_dict({
        "render": {"width": size, "height": size, "shading": shading, "background": [0, 0, 0], **render},
        "camera": {"projection": "orthographic", "height": 2.0, "position": [0, 0, 3], "look_at": [0, 0, 0],
                   "near": 1.0, "far": 10.0},
        "materials": {"m": {"model": "unlit", "diffuse": [1, 1, 1], **material}},
        "objects": [{"material": "m", "mesh": {"positions": QUAD, "faces": [[0, 1, 2, 3]], "uvs": uvs}}],
    }, base_dir=tmp_path)


def receding_plane(tmp_path: Path, texture: str, shading: str = "phong", **material) -> object:
    """A lit, checker-like plane receding to the horizon in perspective."""
    return scene_from_dict({
        "render": {"width": 96, "height": 64, "shading": shading},
        "camera": {"position": [0, 1.5, 4], "look_at": [0, 0.5, -10], "fov": 50},
        "ambient": {"color": [0.2, 0.2, 0.2]},
        "lights": [{"type": "point", "position": [1, 3, 2], "color": [1, 1, 1]}],
        "materials": {"m": {"diffuse": [0.9, 0.8, 0.7], "specular": [0.3, 0.3, 0.3], "shininess": 30,
                            "diffuse_map": texture, **material}},
        "objects": [{"material": "m", "mesh": {
            "positions": [[-10, 0, 4], [10, 0, 4], [10, 0, -60], [-10, 0, -60]], "faces": [[0, 1, 2, 3]],
            "uvs": [[0, 0], [5, 0], [5, 16], [0, 16]]}}],
    }, base_dir=tmp_path)


# -- sampling against brute-force references ----------------------------------------------------


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_nearest_filtering_reproduces_a_pixel_aligned_texture_texel_for_texel(tmp_path, backend, shading):
    size = 32
    path, linear = random_texture(tmp_path, size)
    scene = ortho_quad(tmp_path, size, {"diffuse_map": path.name, "texture_filter": "nearest"}, shading=shading)
    rgb = rz.render(scene, backend=backend).rgb
    assert (rz.render(scene, backend=backend).face >= 0).all()
    if shading == "phong":
        # kd (1) times the texel: exact.
        np.testing.assert_array_equal(rgb, linear.astype(np.float64))
    else:
        # The unlit vertex (or face) light, 1, interpolated, times the texel.
        np.testing.assert_allclose(rgb, linear, rtol=0, atol=1e-12)


@pytest.mark.parametrize("wrap", ["repeat", "clamp"])
def test_bilinear_filtering_is_the_direct_formula(tmp_path, wrap):
    size, tex = 40, 8
    path, linear = random_texture(tmp_path, tex, seed=2)
    uvs = [[-0.5, -0.5], [1.5, -0.5], [1.5, 1.5], [-0.5, 1.5]]  # outside [0, 1]: the wrap mode decides
    scene = ortho_quad(tmp_path, size, {"diffuse_map": path.name, "texture_filter": "bilinear",
                                        "texture_wrap": wrap}, uvs=uvs)
    rgb = rz.render(scene).rgb
    bottom_up = linear[::-1].astype(np.float64)  # row 0: v = 0
    col = np.arange(size)
    u = -0.5 + 2.0 * (col + 0.5) / size
    v = -0.5 + 2.0 * (1.0 - (col + 0.5) / size)  # image row r has v of 1 - (r + 1/2) / size

    def axis(t):
        t = np.clip(t, 0.0, 1.0) if wrap == "clamp" else t - np.floor(t)
        x = t * tex - 0.5
        i0 = np.floor(x).astype(int)
        a = x - i0
        wrap_i = (lambda i: np.clip(i, 0, tex - 1)) if wrap == "clamp" else (lambda i: i % tex)
        return wrap_i(i0), wrap_i(i0 + 1), a

    x0, x1, ax = axis(u)
    y0, y1, ay = axis(v)
    expected = np.empty((size, size, 3))
    for r in range(size):
        top = bottom_up[y0[r]][x0] * (1 - ax[:, None]) + bottom_up[y0[r]][x1] * ax[:, None]
        bottom = bottom_up[y1[r]][x0] * (1 - ax[:, None]) + bottom_up[y1[r]][x1] * ax[:, None]
        expected[r] = top * (1 - ay[r]) + bottom * ay[r]
    np.testing.assert_allclose(rgb, expected, rtol=0, atol=1e-12)
    if wrap == "clamp":
        # Past the edge the border texels hold: the top-left quarter corner is texel (0, top).
        np.testing.assert_allclose(rgb[0, 0], linear[0, 0], atol=1e-12)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_trilinear_reads_the_mip_level_of_the_analytic_footprint(tmp_path, backend):
    """A 128 x 128 texture on 32 x 32 pixels: 4 texels per pixel, lambda = 2,
    so every pixel is level 2's texel there, the mean of a 4 x 4 block."""
    size, tex = 32, 128
    path, linear = random_texture(tmp_path, tex, seed=3)
    scene = ortho_quad(tmp_path, size, {"diffuse_map": path.name, "texture_filter": "trilinear"})
    rgb = rz.render(scene, backend=backend).rgb
    blocks = linear.astype(np.float64).reshape(size, 4, size, 4, 3).mean(axis=(1, 3))
    np.testing.assert_allclose(rgb, blocks, rtol=0, atol=2e-6)  # the pyramid is stored in float32
    # Not level 0 or 1: those keep the texels' noise, far from the block means.
    level1 = linear.astype(np.float64).reshape(64, 2, 64, 2, 3).mean(axis=(1, 3))[::2, ::2]
    assert np.abs(rgb - level1).max() > 0.05


def test_the_footprint_is_the_derivative_of_the_ray_traced_texture_coordinates():
    """uv_frames + footprint against central differences of texture
    coordinates found by intersecting sample rays with the plane y = 0."""
    from rasterizer.geometry.transforms import clip_from_view, view_from_world
    from rasterizer.scene.schema import Camera
    from rasterizer.shading import texture_sample as ts

    width, height = 200, 120
    camera = Camera(position=(0.0, 1.5, 4.0), look_at=(0.0, 0.3, -10.0), fov=50.0)
    view = view_from_world(camera)
    proj = clip_from_view(camera, width / height)
    world = np.array([[-10, 0, 4], [10, 0, 4], [10, 0, -60.0]])
    uv = np.array([[0, 0], [5, 0], [5, 16.0]])
    p_view = world @ view[:3, :3].T + view[:3, 3]
    frames = ts.uv_frames(p_view, np.array([[0, 1, 2]]), uv, proj, width, height)
    inv_view = np.linalg.inv(view)
    inv_proj = np.linalg.inv(proj)

    def ray_uv(x, y):
        """(u, v) and barycentrics where the ray through sample position (x, y) meets the plane."""
        ndc = np.array([2 * x / width - 1, 1 - 2 * y / height, 0.0, 1.0])
        far = inv_proj @ ndc
        d = (inv_view[:3, :3] @ (far[:3] / far[3]))
        o = inv_view[:3, 3]
        t = -o[1] / d[1]
        hit = o + t * d
        m = np.array([world[0] - world[2], world[1] - world[2]]).T[[0, 2]]
        w0, w1 = np.linalg.solve(m, (hit - world[2])[[0, 2]])
        b = np.array([w0, w1, 1 - w0 - w1])
        return b @ uv, b

    footprint = python_function(ts.footprint)
    h = 1e-3
    for x, y in [(100.5, 80.5), (30.5, 100.5), (150.5, 65.5), (60.5, 118.5)]:
        (u, v), b = ray_uv(x, y)
        got = np.array(footprint(b[0], b[1], b[2], 0, u, v, frames))
        dx = (ray_uv(x + h, y)[0] - ray_uv(x - h, y)[0]) / (2 * h)
        dy = (ray_uv(x, y + h)[0] - ray_uv(x, y - h)[0]) / (2 * h)
        want = np.array([dx[0], dx[1], dy[0], dy[1]])
        # y grows downward on the screen and upward in NDC: the y derivatives' sign differs.
        want[2:] = -want[2:]
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-9)


def test_the_mip_pyramid_is_a_box_filter_down_to_one_texel():
    image = np.random.default_rng(4).random((8, 6, 4)).astype(np.float32)
    levels = mip_pyramid(image)
    assert [lv.shape[:2] for lv in levels] == [(8, 6), (4, 3), (2, 1), (1, 1)]
    np.testing.assert_allclose(levels[1], image.astype(np.float64).reshape(4, 2, 3, 2, 4).mean(axis=(1, 3)),
                               atol=1e-6)
    # An odd width drops its last column; a width of 1 averages rows only.
    np.testing.assert_allclose(levels[2][:, 0], levels[1][:, :2].astype(np.float64).reshape(2, 2, 2, 4)
                               .mean(axis=(1, 2)), atol=1e-6)
    np.testing.assert_allclose(levels[3][0, 0], levels[2][:, 0].astype(np.float64).mean(axis=0), atol=1e-6)


# -- backends, precisions, passes ---------------------------------------------------------------


def checker_png(tmp_path: Path, n: int = 32, cell: int = 4) -> str:
    i = np.arange(n)
    odd = ((i[:, None] // cell + i[None, :] // cell) % 2).astype(bool)
    pixels = np.where(odd[..., None], np.array([200, 40, 30]), np.array([20, 90, 220]))
    write_texture(tmp_path / "checker.png", pixels)
    return "checker.png"


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("filt", ["nearest", "bilinear", "trilinear"])
def test_the_backends_agree_bit_for_bit(tmp_path, precision, shading, filt):
    scene = receding_plane(tmp_path, checker_png(tmp_path), shading, texture_filter=filt)
    a = rz.render(scene, backend="numba", shading_precision=precision)
    b = rz.render(scene, backend="numpy", shading_precision=precision)
    np.testing.assert_array_equal(a.face, b.face)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    assert a.rgb[a.face >= 0].std() > 0.01  # the checker shows (dim under flat shading: one far centroid)


@pytest.mark.parametrize("visibility", ["zbuffer", "scanline", "abuffer"])
def test_every_visibility_path_textures_alike(tmp_path, visibility):
    scene = receding_plane(tmp_path, checker_png(tmp_path))
    base = rz.render(scene, visibility="zbuffer")
    other = rz.render(scene, visibility=visibility)
    np.testing.assert_array_equal(base.rgb, other.rgb)
    assert not np.array_equal(base.rgb, rz.render(scene_without_map(scene)).rgb)


def scene_without_map(scene):
    import dataclasses
    from types import MappingProxyType

    materials = {n: dataclasses.replace(m, diffuse_map=None) for n, m in scene.materials.items()}
    return dataclasses.replace(scene, materials=MappingProxyType(materials))


def test_a_white_texture_leaves_the_image_as_it_was(tmp_path):
    """A map of 1 everywhere multiplies kd by exactly 1 (the colour-factor road), bit for bit."""
    write_texture(tmp_path / "white.png", np.full((4, 4, 3), 255))
    for shading in ("phong", "gouraud", "flat"):
        scene = receding_plane(tmp_path, "white.png", shading)
        plain = rz.render(scene_without_map(scene)).rgb
        textured = rz.render(scene).rgb
        if shading == "phong":
            np.testing.assert_array_equal(textured, plain)
        else:
            # rest + 1 * (full - rest): full up to one rounding.
            np.testing.assert_allclose(textured, plain, rtol=1e-14, atol=1e-15)


def test_mipmapping_removes_the_far_rows_aliasing(tmp_path):
    """Far away, many texels fall in one pixel: trilinear gives about the
    texture's mean there; bilinear without mipmaps keeps picking single
    texels and its far rows vary far more (aliasing)."""
    name = checker_png(tmp_path, n=64, cell=2)
    far_rows = slice(30, 34)  # just below the horizon (row 29) of the 96 x 64 image
    spread = {}
    for filt in ("bilinear", "trilinear"):
        result = rz.render(receding_plane(tmp_path, name, texture_filter=filt))
        assert (result.face[far_rows, 32:64] >= 0).all()
        spread[filt] = result.rgb[far_rows, 32:64].std(axis=1).mean()
    assert spread["trilinear"] < 0.5 * spread["bilinear"]


def test_the_plan_lists_maps_and_plain_scenes_run_no_texture_code(tmp_path):
    from rasterizer.plan import plan
    from rasterizer.shading import variants as vr

    scene = receding_plane(tmp_path, checker_png(tmp_path), texture_filter="bilinear")
    p = plan(scene)
    assert p.variant & vr.TEXTURE
    assert "texture maps: diffuse checker.png (bilinear, repeat)" in str(p)
    plain = scene_without_map(scene)
    assert not plan(plain).variant & vr.TEXTURE
    from rasterizer.pack import pack_scene

    assert pack_scene(plain).vertex_colors is None  # uvs alone pack no colour factors


def test_texture_memory_is_estimated_and_reported(tmp_path):
    scene = receding_plane(tmp_path, checker_png(tmp_path))
    parts = dict(estimate(scene).parts)
    assert parts["textures"] >= (32 * 32 + 16 * 16 + 8 * 8 + 4 * 4 + 2 * 2 + 1) * 16
    stats = rz.render(scene).stats
    assert 0 < stats["memory"]["allocated"]["textures"] <= parts["textures"]
    assert "textures" not in dict(estimate(scene_without_map(scene)).parts)


# -- input: keys, files, OBJ and MTL ------------------------------------------------------------


def test_bad_texture_keys_are_clear_errors(tmp_path):
    (tmp_path / "broken.png").write_bytes(b"not a png at all")
    cases = [
        ({"diffuse_map": "nothere.png"}, "materials.m.diffuse_map: texture 'nothere.png': file not found"),
        ({"diffuse_map": "broken.png"}, "materials.m.diffuse_map: texture 'broken.png': not an image Pillow can decode"),
        ({"diffuse_map": 3}, "materials.m.diffuse_map: expected a path to an image file"),
        ({"texture_wrap": "mirror"}, "materials.m.texture_wrap: expected one of 'repeat', 'clamp'"),
        ({"texture_filter": "trilinar"}, "did you mean 'trilinear'?"),
        ({"texture_scale": [1, 0]}, "materials.m.texture_scale: expected [u, v], two finite numbers, not zero"),
        ({"texture_fliter": "nearest"}, "did you mean 'texture_filter'?"),
    ]
    for material, message in cases:
        with pytest.raises(SceneError, match=None) as info:
            ortho_quad(tmp_path, 8, material)
        assert message in str(info.value), (material, str(info.value))


def test_a_texture_outside_the_scene_tree_is_refused(tmp_path):
    inside = tmp_path / "scene"
    inside.mkdir()
    write_texture(tmp_path / "out.png", np.zeros((2, 2, 3)))
    with pytest.raises(SceneError, match="outside the scene's directory"):
        ortho_quad(inside, 8, {"diffuse_map": "../out.png"})


def test_inline_uvs_are_validated_like_the_other_vertex_arrays(tmp_path):
    with pytest.raises(SceneError, match=r"mesh\.uvs: expected 4 texture coordinates \(one \[u, v\] per vertex"):
        ortho_quad(tmp_path, 8, {}, uvs=UV01[:3])
    with pytest.raises(SceneError, match=r"mesh\.uvs\[1\]: expected 2 finite numbers"):
        ortho_quad(tmp_path, 8, {}, uvs=[[0, 0], [float("nan"), 0], [1, 1], [0, 1]])
    scene = ortho_quad(tmp_path, 8, {}, uvs=np.array(UV01, dtype=np.float32))  # a NumPy array too
    assert scene.objects[0].mesh.uvs.dtype == np.float64


def test_texture_seams_split_vertices_but_not_normals():
    data = read_obj(DATA / "textured_seam.obj")
    mesh = obj_mesh(data)
    # Vertices 2 and 3 (x = 1) have u = 1 on the left face and u = 0 on the right one.
    assert len(mesh.positions) == 8
    assert mesh.uvs is not None
    for position in ([1, 0, 0], [1, 1, 0]):
        copies = np.flatnonzero((mesh.positions == position).all(axis=1))
        assert len(copies) == 2
        assert sorted(mesh.uvs[copies, 0].tolist()) == [0.0, 1.0]
        np.testing.assert_array_equal(mesh.normals[copies[0]], mesh.normals[copies[1]])


def test_obj_quirks_corpus(tmp_path):
    """tests/data/obj/textured_*: each file's expected outcome."""
    # `vt u v w` (the w is read past) and negative indices; map_Kd with -clamp on and -s.
    scene = rz.load_scene(DATA / "textured_quirks.obj")
    (material,) = [m for n, m in scene.materials.items() if n.endswith("/checker")]
    assert material.diffuse_map == (DATA / "textured_checker.png").resolve()
    assert (material.texture_wrap, material.texture_scale, material.texture_offset) == ("clamp", (2.0, 2.0),
                                                                                       (0.0, 0.0))
    assert any("map_Kd -bm ignored" in w for w in scene.warnings)
    data = read_obj(DATA / "textured_quirks.obj")
    np.testing.assert_array_equal(data.texcoord_table[data.corner_texcoords[:4]],
                                  [[0, 0], [0.5, 0], [0.5, 0.5], [0, 0.5]])
    result = rz.render(scene, width=64, height=48)
    assert (result.face >= 0).any() and result.rgb[result.face >= 0].std() > 0.05
    # A missing texture: a counted warning, the material's Kd alone; strict: an error naming the line.
    scene = rz.load_scene(DATA / "textured_missing.obj")
    (warning,) = [w for w in scene.warnings if "texture map" in w]
    assert "textured_missing.mtl: 1 texture map could not be used (first at line 3: map_Kd 'no_such_image.png'" \
        in warning
    assert all(m.diffuse_map is None for m in scene.materials.values())
    with pytest.raises(SceneError, match=r"textured_missing\.mtl:3: map_Kd 'no_such_image\.png': file not found"):
        scene_from_dict({"objects": [{"file": "textured_missing.obj", "strict": True}]}, base_dir=DATA)



def test_a_grey_map_bump_of_an_exporter_is_its_height_field():
    """tests/data/obj/bump_height.*: `map_Bump -bm 0.5` naming a grey PNG is
    applied as the normal map of its heights, the heights times 0.5."""
    import dataclasses

    from rasterizer.plan import plan

    scene = rz.load_scene(DATA / "bump_height.obj")
    (name,) = [n for n in scene.materials if n.endswith("/bumpy")]
    material = scene.materials[name]
    assert material.normal_map == (DATA / "bump_height.png").resolve() and material.bump_scale == 0.5
    described = plan(scene)
    assert not any("bump" in w or "height" in w for w in list(scene.warnings) + list(described.warnings))
    assert "bump (a height field, as its normal map) bump_height.png" in str(described)
    assert "heights times 0.5" in str(described)
    flat = dataclasses.replace(scene, materials={**scene.materials,
                                                 name: dataclasses.replace(material, normal_map=None)})
    bumped, plain = rz.render(scene, width=64, height=48), rz.render(flat, width=64, height=48)
    assert (bumped.face >= 0).any()
    assert np.abs(bumped.rgb - plain.rgb).max() > 0.01

def test_the_bundled_scene_and_its_no_mipmap_twin_differ_only_far_away():
    a = rz.render(rz.load_scene(ROOT / "scenes" / "textured_plane.toml"))
    b = rz.render(rz.load_scene(ROOT / "scenes" / "textured_plane_nomip.toml"))
    near = slice(240, 270)
    far = slice(128, 140)
    # Close to the camera a pixel is smaller than a texel: both read level 0.
    np.testing.assert_allclose(a.rgb[near, 160:320], b.rgb[near, 160:320], atol=1e-12)
    assert np.abs(a.rgb[far] - b.rgb[far]).max() > 0.1
    assert math.isfinite(float(a.rgb.sum()))


def test_texture_filtering_is_a_knob_of_the_accuracy_study():
    """benchmarks.accuracy's checker scene against its supersampled reference:
    mipmapping (trilinear) is the most accurate filter at one sample per pixel."""
    from benchmarks import accuracy as acc

    rows = acc.run_study(["checker"], ["texture_filter", "reference"], quick=True, size=(64, 48), repeats=1)
    rmse = {r["value"]: r["rmse"] for r in rows if r["knob"] == "texture_filter"}
    assert set(rmse) == {"nearest", "bilinear", "trilinear"}
    assert rmse["trilinear"] < rmse["bilinear"] < rmse["nearest"]
    assert [r["rmse"] for r in rows if r["knob"] == "reference"] == [0.0]


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_term_aovs_of_a_textured_scene_sum_to_the_image(tmp_path, shading):
    """The diffuse term carries the map (Phong: kd times it per pixel;
    Gouraud and flat: the vertex or face diffuse light times it per pixel)."""
    scene = receding_plane(tmp_path, checker_png(tmp_path), shading)
    result = rz.render(scene, aovs=("diffuse", "ambient", "specular", "emission", "background"))
    total = sum(result.aov[name] for name in ("diffuse", "ambient", "specular", "emission", "background"))
    np.testing.assert_allclose(total, result.rgb, rtol=1e-9, atol=1e-12)
    plain = rz.render(scene_without_map(scene), aovs=("diffuse",))
    assert np.abs(plain.aov["diffuse"] - result.aov["diffuse"]).max() > 0.05


def test_explain_follows_the_diffuse_map_under_phong_shading(tmp_path):
    from rasterizer.explain import explain

    scene = receding_plane(tmp_path, checker_png(tmp_path))
    result = rz.render(scene, backend="numpy")
    colours = set()
    for x, y in [(48, 60), (20, 50), (70, 40), (48, 33)]:
        e = explain(scene, x, y, backend="numpy")
        np.testing.assert_array_equal(np.array(e.rgb_linear), result.rgb[y, x])
        colours.add(tuple(np.round(e.rgb_linear, 6)))
    assert len(colours) > 1


def test_a_textured_material_on_a_mesh_without_uvs_is_a_warning(tmp_path):
    from rasterizer.plan import plan

    name = checker_png(tmp_path)
    scene = scene_from_dict({
        "materials": {"m": {"diffuse_map": name}},
        "lights": [{"type": "point", "position": [0, 3, 3]}],
        "objects": [{"name": "ball", "mesh": "sphere", "material": "m"},
                    {"name": "quad", "material": "m", "mesh": {"positions": QUAD, "faces": [[0, 1, 2, 3]]}},
                    {"name": "mapped", "material": "m", "mesh": {"positions": QUAD, "faces": [[0, 1, 2, 3]],
                                                                  "uvs": UV01}}],
    }, base_dir=tmp_path)
    warned = [w for w in plan(scene).warnings if "no texture coordinates" in w]
    assert [w.split("'")[1] for w in warned] == ["ball", "quad"]


@pytest.mark.parametrize("filt", ["bilinear", "nearest"])
def test_the_ray_cast_reads_the_diffuse_map_at_the_hit(tmp_path, filt):
    """The ray cast's analytic check of texturing: its hits' texture coordinates
    (the exact ray-plane point's barycentrics) read the map at level 0, as the
    rasterizer's bilinear (or nearest) filter does at its perspective-correct
    coordinates. They agree to rounding wherever both draw the plane, except,
    for nearest filtering, at texel edges, where rounding may pick the neighbour."""
    from rasterizer.plan import plan

    path, _ = random_texture(tmp_path, 16, seed=5)
    scene = ortho_quad(tmp_path, 40, {"diffuse_map": path.name, "texture_filter": filt},
                       uvs=[[-0.3, -0.2], [1.7, -0.2], [1.7, 1.3], [-0.3, 1.3]])
    raycast = rz.render(scene, visibility="raycast")
    zbuffer = rz.render(scene, visibility="zbuffer")
    assert not any("ray cast" in w for w in plan(scene).warnings)
    both = (raycast.face >= 0) & (zbuffer.face >= 0)
    assert both.all()
    diff = np.abs(raycast.rgb - zbuffer.rgb).max(axis=2)
    if filt == "bilinear":
        assert diff.max() < 1e-9
    else:
        assert (diff > 1e-9).mean() < 0.01
    assert raycast.rgb.std() > 0.1  # the texture shows
    # In perspective, on the receding plane's near rows: the rasterizer's corners are snapped to
    # 1/256 pixel, which moves its texture coordinates a little against the exact rays', so the two
    # agree only as far as the checker's bilinear slope times that shift (measured: 4e-4 at most),
    # far closer than to the plane without its map.
    scene = receding_plane(tmp_path, checker_png(tmp_path), texture_filter="bilinear")
    near, ray = rz.render(scene), rz.render(scene, visibility="raycast")
    plain = rz.render(scene_without_map(scene), visibility="raycast")
    rows = slice(56, 64)
    covered = (near.face[rows] >= 0) & (ray.face[rows] >= 0)
    assert covered.sum() > 300
    assert np.abs(near.rgb[rows] - ray.rgb[rows]).max(axis=2)[covered].max() < 1e-3
    assert np.abs(plain.rgb[rows] - ray.rgb[rows]).max(axis=2)[covered].max() > 0.1


def _dict_of_receding_plane(tmp_path):
    return {
        "camera": {"position": [0, 1.5, 4], "look_at": [0, 0.5, -10], "fov": 50},
        "lights": [{"type": "point", "position": [1, 3, 2]}],
        "materials": {"m": {"diffuse_map": checker_png(tmp_path)}},
        "objects": [{"material": "m", "mesh": {
            "positions": [[-10, 0, 4], [10, 0, 4], [10, 0, -60], [-10, 0, -60]], "faces": [[0, 1, 2, 3]],
            "uvs": [[0, 0], [5, 0], [5, 16], [0, 16]]}}],
    }
