"""Specular, shininess, ambient and normal maps (issue 18, item 2: map_Ks, map_Ns, map_Ka, bump/norm).

The references are the renderer without maps and the analytic formula:

- a constant specular (ambient) map of linear colour c renders as the
  material with ks * c (ka * c): bit for bit under Phong shading with
  nearest filtering (the lighting multiplies ks by the per-point factor c
  where the reference multiplies it by the material's own ks * c, the same
  IEEE product), and to 1e-12 under Gouraud and flat shading (the mapped
  term is split out of the vertex light and added back per pixel, a
  different order of additions);
- a constant shininess map of grey g renders as the material with Ns * g;
- a flat normal map, (128, 128, 255) in 8 bits, differs from no map by at
  most the tilt its quantization makes (computed below), and a constant
  tilted normal map on a plane under a directional light gives the diffuse
  value of the analytically tilted normal at every pixel.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rasterizer as rz
from rasterizer.memory import estimate
from rasterizer.scene import SceneError, scene_from_dict
from rasterizer.scene.textures import decode_map
from tests.threads import at_one_and_two_threads, image_bytes

QUAD = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
UV01 = [[0, 0], [1, 0], [1, 1], [0, 1]]


def png(path: Path, pixels) -> Path:
    Image.fromarray(np.asarray(pixels, dtype=np.uint8)).save(path)
    return path


def constant(tmp_path: Path, name: str, value, size: int = 8) -> Path:
    """A size x size PNG of one colour (3 bytes) or one grey value."""
    value = np.asarray(value, dtype=np.uint8)
    shape = (size, size) + value.shape
    return png(tmp_path / name, np.broadcast_to(value, shape))


def lit_quad(tmp_path: Path, material: dict, shading: str = "phong", uvs=UV01, light=None, size: int = 48,
             **render) -> object:
    """A lit quad facing a perspective camera, with a point light near it."""
    light = light or {"type": "point", "position": [0.6, 0.8, 1.5], "color": [1, 1, 1]}
    return scene_from_dict({
        "render": {"width": size, "height": size, "shading": shading, **render},
        "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 45},
        "ambient": {"color": [0.3, 0.25, 0.2]},
        "lights": [light],
        "materials": {"m": {"diffuse": [0.5, 0.4, 0.3], "ambient": [0.4, 0.5, 0.6], "specular": [0.7, 0.6, 0.5],
                            "shininess": 20, **material}},
        "objects": [{"material": "m", "mesh": {"positions": QUAD, "faces": [[0, 1, 2, 3]], "uvs": uvs}}],
    }, base_dir=tmp_path)


def colour_of(path: Path, decoding: str = "colour") -> np.ndarray:
    """The texel value the renderer reads from a constant map: float32, as float64."""
    return decode_map(path, decoding)[0, 0, :3].astype(np.float64)


def scaled(colour, c) -> list[float]:
    return [float(a) * float(b) for a, b in zip(colour, c)]


# -- constant maps equal scaled materials -------------------------------------------------------


#: (model, shading) pairs where a specular map of colour c equals ks (F0) times c. Cook-Torrance's
#: Schlick term F0 + (1 - F0) w is not linear in F0, so only Phong shading, which scales F0 per
#: pixel, does so there; per-vertex shading multiplies the lit specular term instead (docs: an
#: approximation), which `test_per_vertex_shading_scales_the_lit_specular_term_by_the_map` checks.
SPECULAR_AS_KS = [(model, shading) for model in ("blinn-phong", "phong-normalized", "cook-torrance")
                  for shading in ("phong", "gouraud", "flat") if model != "cook-torrance" or shading == "phong"]


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("model, shading", SPECULAR_AS_KS)
def test_a_constant_specular_map_is_ks_times_its_colour(tmp_path, backend, shading, model):
    path = constant(tmp_path, "spec.png", (200, 90, 150))
    c = colour_of(path)
    assert len(set(c)) == 3 and (c < 1).all()  # sRGB-decoded, three different factors
    ks = [0.7, 0.6, 0.5]
    mapped = lit_quad(tmp_path, {"model": model, "specular_map": path.name, "texture_filter": "nearest"}, shading)
    reference = lit_quad(tmp_path, {"model": model, "specular": scaled(ks, c)}, shading)
    a = rz.render(mapped, backend=backend).rgb
    b = rz.render(reference, backend=backend).rgb
    assert np.abs(b - rz.render(lit_quad(tmp_path, {"model": model}, shading), backend=backend).rgb).max() > 1e-3
    if shading == "phong":
        np.testing.assert_array_equal(a, b)
    else:
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("shading", ["gouraud", "flat"])
@pytest.mark.parametrize("model", ["blinn-phong", "cook-torrance"])
def test_per_vertex_shading_scales_the_lit_specular_term_by_the_map(tmp_path, backend, shading, model):
    """Gouraud and flat shading light the specular term per vertex (or face)
    with the material's ks (F0) and multiply it by the map at the pixel: the
    mapped image is the unmapped one with its specular term AOV times c."""
    path = constant(tmp_path, "spec.png", (200, 90, 150))
    c = colour_of(path)
    mapped = lit_quad(tmp_path, {"model": model, "specular_map": path.name, "texture_filter": "nearest"}, shading)
    plain = rz.render(lit_quad(tmp_path, {"model": model}, shading), backend=backend, aovs=("specular",))
    specular = plain.aov["specular"]
    assert specular.max() > 1e-3  # the lobe is in the picture
    expected = plain.rgb - specular + specular * c
    np.testing.assert_allclose(rz.render(mapped, backend=backend).rgb, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_a_constant_ambient_map_is_ka_times_its_colour(tmp_path, backend, shading):
    path = constant(tmp_path, "amb.png", (60, 180, 240))
    c = colour_of(path)
    mapped = lit_quad(tmp_path, {"ambient_map": path.name, "texture_filter": "nearest"}, shading)
    reference = lit_quad(tmp_path, {"ambient": scaled([0.4, 0.5, 0.6], c)}, shading)
    a = rz.render(mapped, backend=backend).rgb
    b = rz.render(reference, backend=backend).rgb
    if shading == "phong":
        np.testing.assert_array_equal(a, b)
    else:
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_filtered_constant_maps_are_the_constant_to_rounding(tmp_path):
    """Bilinear and trilinear blends of equal texels are the texel up to an
    ulp of the weights' sum (a x + (1 - a) x need not be x exactly)."""
    path = constant(tmp_path, "spec.png", (200, 90, 150))
    c = colour_of(path)
    reference = rz.render(lit_quad(tmp_path, {"specular": scaled([0.7, 0.6, 0.5], c)})).rgb
    for filt in ("bilinear", "trilinear"):
        a = rz.render(lit_quad(tmp_path, {"specular_map": path.name, "texture_filter": filt})).rgb
        np.testing.assert_allclose(a, reference, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("model", ["blinn-phong", "phong", "blinn-phong-normalized"])
def test_a_constant_shininess_map_scales_the_exponent(tmp_path, backend, model):
    white = constant(tmp_path, "white.png", 255)
    grey = constant(tmp_path, "grey.png", 100)
    g = colour_of(grey, "grey")[0]
    assert g == np.float32(100 / 255)  # linear, not sRGB-decoded
    plain = rz.render(lit_quad(tmp_path, {"model": model}), backend=backend).rgb
    # White: Ns * 1 is Ns, whole: the same repeated squarings, the same bits.
    np.testing.assert_array_equal(rz.render(lit_quad(tmp_path, {"model": model, "shininess_map": white.name}),
                                            backend=backend).rgb, plain)
    a = rz.render(lit_quad(tmp_path, {"model": model, "shininess_map": grey.name, "texture_filter": "nearest"}),
                  backend=backend).rgb
    b = rz.render(lit_quad(tmp_path, {"model": model, "shininess": 20 * g}), backend=backend).rgb
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - plain).max() > 1e-3


def test_a_grey_shininess_map_reads_luminance_not_srgb(tmp_path):
    """An RGB image used as a shininess map gives its luma (Pillow's L), as stored."""
    path = constant(tmp_path, "rgb.png", (255, 0, 0))
    assert colour_of(path, "grey")[0] == np.float32(76 / 255)  # ITU-R 601: 0.299 * 255, rounded


# -- normal maps ---------------------------------------------------------------------------------


def decoded_normal(path: Path, bump: float = 1.0) -> np.ndarray:
    """The tangent-space normal the renderer reads from a constant map: 2 v - 1, x and y times bump."""
    r, g, b = colour_of(path, "vector")
    return np.array([bump * (2.0 * r - 1.0), bump * (2.0 * g - 1.0), 2.0 * b - 1.0])


DOWN_LIGHT = {"type": "directional", "direction": [-0.3, -0.2, -1.0], "color": [1, 1, 1]}


def lambert_quad(tmp_path, material, **kw):
    """A Lambert quad under a directional light, no ambient: its radiance is kd Id max(N.L, 0)."""
    return lit_quad(tmp_path, {"model": "lambert", "ambient": [0, 0, 0], **material}, light=DOWN_LIGHT, **kw)


def test_a_flat_normal_map_is_no_map_to_its_quantization(tmp_path):
    """(128, 128, 255) decodes to (e, e, 1) with e = 2 * 128/255 - 1 = 1/255, not
    (0, 0, 1): the normal tilts by theta = atan(sqrt(2) e / z). N.L then moves by
    at most |N' - N| = 2 sin(theta / 2) <= theta, the radiance by kd Id theta."""
    path = constant(tmp_path, "flat.png", (128, 128, 255))
    n = decoded_normal(path)
    theta = math.atan2(math.hypot(n[0], n[1]), n[2])
    assert 0.005 < theta < 0.0056  # about sqrt(2) / 255
    bound = 0.5 * theta  # kd <= 0.5, Id = 1
    for backend in ("numba", "numpy"):
        plain = rz.render(lambert_quad(tmp_path, {}), backend=backend).rgb
        mapped = rz.render(lambert_quad(tmp_path, {"normal_map": path.name}), backend=backend).rgb
        diff = np.abs(mapped - plain).max()
        assert 0 < diff <= bound
        # With bump_scale 0 only z (here exactly 1) is left: N itself, the same bits.
        flat = rz.render(lambert_quad(tmp_path, {"normal_map": path.name, "bump_scale": 0.0}), backend=backend).rgb
        np.testing.assert_array_equal(flat, plain)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("mirrored", [False, True])
@pytest.mark.parametrize("bump", [1.0, 2.0])
def test_a_tilted_normal_map_gives_the_analytic_diffuse_value(tmp_path, backend, mirrored, bump):
    """The quad lies in z = 0 facing the camera with u along +x (or -x when
    mirrored, where the handedness flips the tangent) and v along +y, so the
    tangent frame is T = (+-1, 0, 0), B = (0, 1, 0), N = (0, 0, 1)."""
    path = constant(tmp_path, "tilt.png", (200, 90, 230))
    uvs = [[1, 0], [0, 0], [0, 1], [1, 1]] if mirrored else UV01
    material = {"normal_map": path.name, "bump_scale": bump, "diffuse": [0.5, 0.4, 0.3]}
    rgb = rz.render(lambert_quad(tmp_path, material, uvs=uvs), backend=backend).rgb
    x, y, z = decoded_normal(path, bump)
    normal = np.array([-x if mirrored else x, y, z])
    normal /= np.linalg.norm(normal)
    light = -np.array(DOWN_LIGHT["direction"]) / np.linalg.norm(DOWN_LIGHT["direction"])
    expected = np.array([0.5, 0.4, 0.3]) * max(float(normal @ light), 0.0)
    np.testing.assert_allclose(rgb[24, 24], expected, rtol=1e-12)
    # The map is constant and the light directional: every covered pixel has it.
    np.testing.assert_allclose(rgb[8:40, 8:40].reshape(-1, 3), np.broadcast_to(expected, (32 * 32, 3)), rtol=1e-12)



@pytest.mark.parametrize("mirrored", [False, True])
def test_the_ray_cast_applies_the_surface_maps_as_phong_shading_does(tmp_path, mirrored):
    """At each hit as Phong shading at each pixel: constant specular and
    ambient maps of colour c are the material with ks * c and ka * c, bit
    for bit, and a constant tilted normal map gives the analytic diffuse
    value through the hit's tangent frame (T = -x where the uvs are mirrored)."""
    uvs = [[1, 0], [0, 0], [0, 1], [1, 1]] if mirrored else UV01
    spec, amb = constant(tmp_path, "spec.png", (200, 90, 150)), constant(tmp_path, "amb.png", (60, 180, 240))
    cs, ca = colour_of(spec), colour_of(amb)
    mapped = lit_quad(tmp_path, {"specular_map": spec.name, "ambient_map": amb.name, "texture_filter": "nearest"},
                      uvs=uvs, visibility="raycast")
    reference = lit_quad(tmp_path, {"specular": scaled([0.7, 0.6, 0.5], cs), "ambient": scaled([0.4, 0.5, 0.6], ca)},
                         uvs=uvs, visibility="raycast")
    a, b = rz.render(mapped).rgb, rz.render(reference).rgb
    assert np.abs(b - rz.render(lit_quad(tmp_path, {}, uvs=uvs, visibility="raycast")).rgb).max() > 1e-3
    np.testing.assert_array_equal(a, b)
    tilt = constant(tmp_path, "tilt.png", (200, 90, 230))
    material = {"normal_map": tilt.name, "bump_scale": 2.0, "diffuse": [0.5, 0.4, 0.3]}
    rgb = rz.render(lambert_quad(tmp_path, material, uvs=uvs, visibility="raycast")).rgb
    x, y, z = decoded_normal(tilt, 2.0)
    normal = np.array([-x if mirrored else x, y, z])
    normal /= np.linalg.norm(normal)
    light = -np.array(DOWN_LIGHT["direction"]) / np.linalg.norm(DOWN_LIGHT["direction"])
    expected = np.array([0.5, 0.4, 0.3]) * max(float(normal @ light), 0.0)
    np.testing.assert_allclose(rgb[8:40, 8:40].reshape(-1, 3), np.broadcast_to(expected, (32 * 32, 3)), rtol=1e-12)

def test_tangents_follow_the_texture_and_its_handedness():
    from rasterizer.geometry.tangents import vertex_tangents

    positions = np.array(QUAD, dtype=float)
    triangles = np.array([[0, 1, 2], [0, 2, 3]])
    normals = np.tile([0.0, 0.0, 1.0], (4, 1))
    t = vertex_tangents(positions, triangles, np.array(UV01, dtype=float), normals)
    np.testing.assert_allclose(t, np.tile([1.0, 0.0, 0.0, 1.0], (4, 1)), atol=1e-15)
    # Mirrored in u: the tangent points along -x and the frame is left-handed.
    t = vertex_tangents(positions, triangles, np.array([[1, 0], [0, 0], [0, 1], [1, 1]], dtype=float), normals)
    np.testing.assert_allclose(t, np.tile([-1.0, 0.0, 0.0, -1.0], (4, 1)), atol=1e-15)
    # A tilted vertex normal: the tangent is made orthogonal to it (Gram-Schmidt) and stays unit.
    tilted = np.tile([0.6, 0.0, 0.8], (4, 1))
    t = vertex_tangents(positions, triangles, np.array(UV01, dtype=float), tilted)
    np.testing.assert_allclose(np.sum(t[:, :3] * tilted, axis=1), 0.0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(t[:, :3], axis=1), 1.0, rtol=1e-15)
    # No usable texture coordinates: some unit tangent perpendicular to the normal, w = +1.
    t = vertex_tangents(positions, triangles, np.zeros((4, 2)), normals)
    np.testing.assert_allclose(np.sum(t[:, :3] * normals, axis=1), 0.0, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(t[:, :3], axis=1), 1.0, rtol=1e-15)
    assert (t[:, 3] == 1.0).all()


def test_a_height_field_has_the_normals_of_its_central_differences_across_the_wrapped_edges():
    from rasterizer.scene.textures import height_normals

    h = np.array([[0.0, 0.5, 1.0, 0.25]])  # one row: v's differences wrap (or clamp) onto itself, 0
    du_repeat = np.array([0.5 - 0.25, 1.0 - 0.0, 0.25 - 0.5, 0.0 - 1.0]) / 2  # neighbours across the edge
    du_clamp = np.array([0.5 - 0.0, 1.0 - 0.0, 0.25 - 0.5, 0.25 - 1.0]) / 2  # the edge texel itself
    for wrap, du in (("repeat", du_repeat), ("clamp", du_clamp)):
        n = np.stack([-du, np.zeros(4), np.ones(4)], axis=-1)
        expected = n / np.linalg.norm(n, axis=-1, keepdims=True)
        np.testing.assert_allclose(height_normals(h, wrap)[0], expected, rtol=0, atol=1e-15)
    # Rows: v grows with the row index (row 0 is v's low end), so h rising with the row tilts -y.
    n = height_normals(np.array([[0.0], [0.2], [0.4]]), "clamp")[1, 0]
    np.testing.assert_allclose(n, np.array([0.0, -0.2, 1.0]) / math.hypot(0.2, 1.0), rtol=0, atol=1e-15)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("axis", ["u", "v"])
def test_a_grey_bump_map_is_the_normal_map_of_its_heights(tmp_path, backend, axis):
    """A 64 x 64 ramp rising one grey level per texel along u (or v), read
    with clamping and nearest filtering: inside the image every texel's
    central difference is 1/255, so the tangent-space normal is
    (-bm / 255, 0, 1) (or (0, -bm / 255, 1)) normalized everywhere on the
    quad (T = +x, B = +y, N = +z as in the tilted-map test above), and the
    Lambert radiance is kd max(N . L, 0). The texels hold the normal in
    float32 and bm = 40 scales its x (or y) error: 1e-5 relative covers that."""
    levels = np.arange(64, dtype=np.uint8)
    image = np.tile(levels, (64, 1)) if axis == "u" else np.tile(levels[::-1, None], (1, 64))  # top row: high v
    heights = png(tmp_path / "height.png", image)
    material = {"normal_map": heights.name, "bump_scale": 40.0, "texture_wrap": "clamp", "texture_filter": "nearest"}
    rgb = rz.render(lambert_quad(tmp_path, material), backend=backend).rgb
    slope = -40.0 / 255.0
    normal = np.array([slope, 0.0, 1.0] if axis == "u" else [0.0, slope, 1.0])
    normal /= np.linalg.norm(normal)
    light = -np.array(DOWN_LIGHT["direction"]) / np.linalg.norm(DOWN_LIGHT["direction"])
    expected = np.array([0.5, 0.4, 0.3]) * max(float(normal @ light), 0.0)
    plain = rz.render(lambert_quad(tmp_path, {}), backend=backend).rgb
    assert np.abs(plain[24, 24] - expected).max() > 0.01  # the relief is in the picture
    np.testing.assert_allclose(rgb[8:40, 8:40].reshape(-1, 3), np.broadcast_to(expected, (32 * 32, 3)), rtol=1e-5)


def test_the_plan_lists_a_grey_bump_map_as_a_height_field_and_warns_of_nothing(tmp_path):
    from rasterizer.plan import plan

    heights = png(tmp_path / "height.png", np.random.default_rng(3).integers(0, 256, (16, 16)))
    scene = lambert_quad(tmp_path, {"normal_map": heights.name, "bump_scale": 2.0})
    described = plan(scene)
    assert not any("bump" in w or "height" in w for w in described.warnings), described.warnings
    assert "bump (a height field, as its normal map) height.png (trilinear, repeat, heights times 2)" in str(described)
    assert np.abs(rz.render(scene).rgb - rz.render(lambert_quad(tmp_path, {})).rgb).max() > 0.01


# -- backends, threads, and scenes without maps --------------------------------------------------


def all_maps(tmp_path, shading="phong", with_shininess=True, **render):
    rng = np.random.default_rng(7)
    spec = png(tmp_path / "s.png", rng.integers(0, 256, (16, 16, 3)))
    amb = png(tmp_path / "a.png", rng.integers(0, 256, (16, 16, 3)))
    nrm = png(tmp_path / "n.png", np.stack([rng.integers(60, 200, (16, 16)), rng.integers(60, 200, (16, 16)),
                                            rng.integers(200, 256, (16, 16))], axis=2))
    ns = png(tmp_path / "ns.png", rng.integers(0, 256, (16, 16)))
    material = {"specular_map": spec.name, "ambient_map": amb.name, "normal_map": nrm.name, "bump_scale": 0.7}
    if with_shininess:
        material["shininess_map"] = ns.name
    return lit_quad(tmp_path, material, shading, uvs=[[0, 0], [2, 0], [2, 2], [0, 2]], size=64, **render)


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_backends_agree_bit_for_bit(tmp_path, shading, precision):
    """Every map but the shininess map: the same leaves on scalars and arrays, bit for bit."""
    scene = all_maps(tmp_path, shading, with_shininess=False, shading_precision=precision)
    a = rz.render(scene, backend="numba").rgb
    np.testing.assert_array_equal(a, rz.render(scene, backend="numpy").rgb)
    plain = lit_quad(tmp_path, {}, shading, size=64, shading_precision=precision)
    assert np.abs(a - rz.render(plain).rgb).max() > 0.01


def test_backends_agree_with_a_shininess_map(tmp_path):
    """A filtered shininess map gives exponents that are not whole, which take
    pow: NumPy's vectorized pow and the scalar one Numba calls may differ in
    the last bit, so the backends agree to 1e-12 here (whole exponents are
    repeated squarings on both: bit for bit above)."""
    scene = all_maps(tmp_path)
    a = rz.render(scene, backend="numba").rgb
    np.testing.assert_allclose(a, rz.render(scene, backend="numpy").rgb, rtol=1e-12, atol=1e-15)
    without = rz.render(all_maps(tmp_path, with_shininess=False)).rgb
    assert np.abs(a - without).max() > 0.01


@pytest.mark.parametrize("visibility", ["zbuffer", "abuffer", "scanline"])
@pytest.mark.parametrize("shading", ["phong", "gouraud"])
def test_same_bytes_at_one_and_two_threads(tmp_path, visibility, shading):
    scene = all_maps(tmp_path, shading)
    images = at_one_and_two_threads(lambda: image_bytes(rz.render(scene, visibility=visibility)))
    assert images[0] == images[1]


def test_visibility_paths_agree(tmp_path):
    """The fused z-buffer pass, the scanline pass and the A-buffer's Fragments shading read the same maps."""
    scene = all_maps(tmp_path)
    z = rz.render(scene, visibility="zbuffer").rgb
    np.testing.assert_array_equal(z, rz.render(scene, visibility="scanline").rgb)
    np.testing.assert_array_equal(z, rz.render(scene, visibility="abuffer").rgb)


def test_plain_scenes_run_no_surface_map_code(tmp_path):
    from rasterizer.pack import pack_scene
    from rasterizer.passes.inputs import shading_inputs
    from rasterizer.geometry.transforms import view_from_world
    from rasterizer.plan import plan
    from rasterizer.shading import variants as vr

    plain = lit_quad(tmp_path, {})
    p = plan(plain)
    assert not p.variant & (vr.SURFACE_MAPS | vr.TEXTURE)
    inputs = shading_inputs(plain, pack_scene(plain), view_from_world(plain.camera), p)
    assert inputs.textures is None and not inputs.surface_mapped
    mapped = all_maps(tmp_path)
    assert plan(mapped).variant & vr.SURFACE_MAPS and not plan(mapped).variant & vr.TEXTURE


# -- plan, memory, warnings, input ----------------------------------------------------------------


def test_the_plan_lists_the_maps_and_memory_counts_them(tmp_path):
    from rasterizer.plan import plan

    scene = all_maps(tmp_path)
    text = str(plan(scene))
    assert ("texture maps: specular s.png (trilinear, repeat), shininess ns.png (trilinear, repeat), "
            "ambient a.png (trilinear, repeat), normal n.png (trilinear, repeat, x and y times 0.7)") in text
    pyramid = (16 * 16 + 8 * 8 + 4 * 4 + 2 * 2 + 1) * 16
    parts = dict(estimate(scene).parts)
    assert parts["textures"] >= 4 * pyramid
    assert parts["textures"] - dict(estimate(all_maps(tmp_path, with_shininess=False)).parts)["textures"] == pyramid
    stats = rz.render(scene).stats
    assert 4 * pyramid <= stats["memory"]["allocated"]["textures"] <= parts["textures"]
    assert "textures" not in dict(estimate(lit_quad(tmp_path, {})).parts)


def test_maps_that_need_phong_shading_warn(tmp_path):
    from rasterizer.plan import plan

    for shading in ("gouraud", "flat"):
        warnings = plan(all_maps(tmp_path, shading)).warnings
        assert any(w.startswith("shininess maps need Phong shading") for w in warnings)
        assert any(w.startswith("normal maps need Phong shading") for w in warnings)
    assert not [w for w in plan(all_maps(tmp_path)).warnings if "Phong" in w]
    ct = lit_quad(tmp_path, {"model": "cook-torrance", "shininess_map": constant(tmp_path, "g.png", 90).name})
    assert any("does not change Cook-Torrance's roughness" in w for w in plan(ct).warnings)
    # The ray cast lights each hit as Phong shading lights each pixel: nothing to warn of.
    assert plan(all_maps(tmp_path, visibility="raycast")).warnings == plan(all_maps(tmp_path)).warnings


def test_gouraud_ignores_shininess_and_normal_maps(tmp_path):
    """Per vertex there is no per-pixel normal or exponent: the maps are ignored (the warning above)."""
    spec = constant(tmp_path, "spec.png", (255, 255, 255))
    tilt = constant(tmp_path, "tilt.png", (200, 90, 230))
    grey = constant(tmp_path, "grey.png", 100)
    base = {"specular_map": spec.name, "texture_filter": "nearest"}
    for shading in ("gouraud", "flat"):
        reference = rz.render(lit_quad(tmp_path, base, shading)).rgb
        extra = lit_quad(tmp_path, {**base, "normal_map": tilt.name, "shininess_map": grey.name}, shading)
        np.testing.assert_array_equal(rz.render(extra).rgb, reference)
    # Under Phong shading the same maps change the image.
    phong = lit_quad(tmp_path, {**base, "normal_map": tilt.name, "shininess_map": grey.name})
    assert np.abs(rz.render(phong).rgb - rz.render(lit_quad(tmp_path, base)).rgb).max() > 0.01


def test_scene_keys_are_validated(tmp_path):
    cases = [
        ({"specular_map": "nothere.png"}, "materials.m.specular_map: texture 'nothere.png': file not found"),
        ({"normal_map": 3}, "materials.m.normal_map: expected a path to an image file"),
        ({"bump_scale": "big"}, "materials.m.bump_scale"),
        ({"normal_mapp": "n.png"}, "did you mean 'normal_map'"),
    ]
    for material, message in cases:
        with pytest.raises(SceneError, match=message.replace("(", r"\(").replace(")", r"\)")):
            lit_quad(tmp_path, material)


MTL = """newmtl m
Kd 0.5 0.5 0.5
Ks 0.5 0.5 0.5
Ns 30
map_Ks -s 2 2 spec.png
map_Ns ns.png
map_Ka amb.png
norm -bm 0.25 nrm.png
"""
OBJ = """mtllib m.mtl
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
usemtl m
f 1/1 2/2 3/3 4/4
"""


def test_mtl_maps_are_read_and_applied(tmp_path):
    constant(tmp_path, "spec.png", (200, 90, 150))
    constant(tmp_path, "ns.png", 200)
    constant(tmp_path, "amb.png", (10, 200, 30))
    constant(tmp_path, "nrm.png", (200, 128, 230))
    (tmp_path / "m.mtl").write_text(MTL)
    (tmp_path / "m.obj").write_text(OBJ)
    scene = rz.load_scene(tmp_path / "m.obj")
    (material,) = [m for m in scene.materials.values() if m.specular_map is not None]
    assert material.specular_map == tmp_path / "spec.png" and material.shininess_map == tmp_path / "ns.png"
    assert material.ambient_map == tmp_path / "amb.png" and material.normal_map == tmp_path / "nrm.png"
    assert material.bump_scale == 0.25 and material.texture_scale == (2.0, 2.0)
    assert not [w for w in scene.warnings if "ignored" in w and ("map_K" in w or "norm" in w or "-bm" in w)]
    result = rz.render(scene, width=48, height=48)
    assert (result.face >= 0).any()


def test_missing_mtl_maps_warn_leniently_and_fail_strictly(tmp_path):
    (tmp_path / "m.mtl").write_text(MTL)
    (tmp_path / "m.obj").write_text(OBJ)
    constant(tmp_path, "ns.png", 200)
    constant(tmp_path, "amb.png", (10, 200, 30))
    scene = rz.load_scene(tmp_path / "m.obj")
    (warning,) = [w for w in scene.warnings if "texture map" in w]
    assert "m.mtl: 2 texture maps could not be used (first at line 5: map_Ks 'spec.png': file not found" in warning
    (material,) = [m for m in scene.materials.values() if m.name.endswith("m")]
    assert material.specular_map is None and material.normal_map is None and material.ambient_map is not None
    with pytest.raises(SceneError, match=r"m\.mtl:8: norm 'nrm\.png': file not found"):
        scene_from_dict({"objects": [{"file": "m.obj", "strict": True}]}, base_dir=tmp_path)


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_term_aovs_with_surface_maps_sum_to_the_image(tmp_path, shading):
    """The ambient and specular terms carry their maps (Phong: the factors and
    bent normals per pixel; Gouraud and flat: the lit term times the map per pixel)."""
    names = ("diffuse", "ambient", "specular", "emission", "background")
    scene = all_maps(tmp_path, shading)
    result = rz.render(scene, aovs=names)
    total = sum(result.aov[name] for name in names)
    np.testing.assert_allclose(total, result.rgb, rtol=1e-9, atol=1e-12)
    plain = rz.render(lit_quad(tmp_path, {}, shading, size=64, uvs=[[0, 0], [2, 0], [2, 2], [0, 2]]), aovs=names)
    for name in ("ambient", "specular"):
        assert np.abs(plain.aov[name] - result.aov[name]).max() > 0.01


def test_explain_follows_the_surface_maps_under_phong_shading(tmp_path):
    from rasterizer.explain import explain

    scene = all_maps(tmp_path)
    result = rz.render(scene, backend="numpy")
    plain = rz.render(lit_quad(tmp_path, {}, size=64, uvs=[[0, 0], [2, 0], [2, 2], [0, 2]]), backend="numpy")
    for x, y in [(32, 32), (20, 40), (45, 25)]:
        e = explain(scene, x, y, backend="numpy")
        np.testing.assert_array_equal(np.array(e.rgb_linear), result.rgb[y, x])
        assert np.abs(np.array(e.rgb_linear) - plain.rgb[y, x]).max() > 1e-3


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_the_tangent_frame_turns_with_the_object_and_the_camera(tmp_path, backend):
    """The quad rotated (object transform) and seen by a camera off the axis:
    the tangent frame is the rotated (x, y, z), so the shading normal is R n_t
    and the Lambert value is kd max(R n_t . L, 0) everywhere on it."""
    path = constant(tmp_path, "tilt.png", (60, 200, 215))
    angles = (20.0, -35.0, 10.0)  # degrees about x, y, z
    scene = scene_from_dict({
        "render": {"width": 48, "height": 48},
        "camera": {"position": [1.0, 0.8, 3.0], "look_at": [0, 0, 0], "fov": 50},
        "lights": [DOWN_LIGHT],
        "materials": {"m": {"model": "lambert", "ambient": [0, 0, 0], "diffuse": [0.6, 0.5, 0.4],
                            "normal_map": path.name}},
        "objects": [{"material": "m", "transform": {"rotate": list(angles)},
                     "mesh": {"positions": QUAD, "faces": [[0, 1, 2, 3]], "uvs": UV01}}],
    }, base_dir=tmp_path)
    from rasterizer.geometry.transforms import world_from_object

    rotation = world_from_object(scene.objects[0].transform)[:3, :3]
    n = decoded_normal(path)
    normal = rotation @ (n / np.linalg.norm(n))
    light = -np.array(DOWN_LIGHT["direction"]) / np.linalg.norm(DOWN_LIGHT["direction"])
    expected = np.array([0.6, 0.5, 0.4]) * max(float(normal @ light), 0.0)
    result = rz.render(scene, backend=backend)
    covered = result.face >= 0
    assert covered.sum() > 300 and expected.min() > 0.01  # lit, not grazing to 0
    np.testing.assert_allclose(result.rgb[covered], np.broadcast_to(expected, (int(covered.sum()), 3)), rtol=1e-12)
