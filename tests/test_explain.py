"""`rasterizer.explain` against the render: at chosen pixels of many scenes
(z-buffer, scanline, A-buffer with transparency and coverage masks, flat,
Gouraud and Phong shading, every reflection model and light kind, fog and
depth cueing, two-sided lighting, supersampling, float32 lighting, shared
edges where the fill rule decides, empty pixels), the explanation's face
equals `Result.face`, its depth `Result.depth` and its linear colour
`Result.rgb`: exactly against the NumPy backend's render, whose arithmetic
explain runs (the same leaves in the same order), and to a few ulps against
the Numba render (`_colour_tolerance`: the backends' exp and pow may differ
in the last bit). Its terms are the same products summed
in another order, so their sum equals the colour only to rounding: a few
units in the last place of the largest term, in the lighting precision."""

from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.explain import TERMS, PixelExplanation, explain

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def options_scene(**render):
    """Every lighting option on one row of spheres: normalized models with the
    Fresnel weight, Cook-Torrance (Beckmann), unlit and emissive materials,
    a spot light with attenuation and a smooth edge, a point light with its
    own ambient colour, a directional light, exponential depth cueing,
    an infinite viewer, two-sided lighting of a floor seen from its back."""
    materials = {
        "pn": {"model": "phong-normalized", "diffuse": [0.6, 0.3, 0.2], "specular": [0.04, 0.04, 0.04],
               "shininess": 30, "specular_weight": "fresnel", "ambient": [0.2, 0.1, 0.1]},
        "bpn": {"model": "blinn-phong-normalized", "diffuse": [0.2, 0.5, 0.3], "specular": [0.5, 0.5, 0.5],
                "shininess": 80},
        "ct": {"model": "cook-torrance", "diffuse": [0.1, 0.1, 0.1], "specular": [0.9, 0.7, 0.3],
               "distribution": "beckmann", "roughness": 0.3},
        "glow": {"model": "unlit", "diffuse": [0.9, 0.8, 0.1], "emission": [0.1, 0.0, 0.2]},
        "em": {"model": "phong", "diffuse": [0.3, 0.3, 0.8], "specular": [0.8, 0.8, 0.8], "shininess": 12,
               "emission": [0.05, 0.1, 0.0]},
        "inside": {"model": "lambert", "diffuse": [0.9, 0.2, 0.6]},
    }
    names = ["pn", "bpn", "ct", "glow", "em"]
    objects = [{"mesh": "sphere", "subdivisions": 2, "material": n,
                "transform": {"translate": [-3.2 + 1.6 * i, 0, 0], "scale": 0.7}} for i, n in enumerate(names)]
    # A floor facing down, seen from above: its back faces, lit two-sided.
    objects.append({"mesh": "plane", "size": 8, "divisions": 4, "material": "em", "back_material": "inside",
                    "transform": {"translate": [0, -0.8, -1], "rotate": [180, 0, 0]}})
    return rz.scene_from_dict({
        "render": {"width": 96, "height": 48, "background": [0.1, 0.12, 0.15], "viewer": "infinite", **render},
        "camera": {"position": [0, 1.5, 7], "look_at": [0, -0.3, 0], "fov": 45},
        "ambient": {"color": [0.1, 0.1, 0.1]},
        "fog": {"mode": "exp", "density": 0.05, "apply": "cue"},
        "lights": [
            {"type": "spot", "position": [0, 5, 3], "direction": [0, -1, -0.6], "color": [1, 1, 0.9],
             "cutoff": 40, "inner_cutoff": 25, "exponent": 2, "attenuation": [1, 0.05, 0.01]},
            {"type": "point", "position": [-4, 2, 4], "diffuse": [0.4, 0.4, 0.6], "specular": [0.5, 0.5, 0.5],
             "ambient": [0.1, 0.05, 0.0], "attenuation": [1, 0.1, 0]},
            {"type": "directional", "direction": [1, -0.5, -1], "color": [0.3, 0.3, 0.3]},
        ],
        "materials": materials,
        "objects": objects,
    })


def _pixels(result, n: int, seed: int):
    """n covered pixels (deterministic), and an empty one where there is one."""
    rng = np.random.default_rng(seed)
    covered = np.argwhere(result.face >= 0)
    assert len(covered) > 0.05 * result.face.size  # a real image, not an empty one
    picks = [tuple(int(v) for v in covered[i][::-1]) for i in rng.choice(len(covered), n, replace=False)]
    empty = np.argwhere(result.face < 0)
    if len(empty):
        picks.append(tuple(int(v) for v in empty[len(empty) // 2][::-1]))
    return picks


def _term_sum(e: PixelExplanation) -> np.ndarray:
    return np.sum([e.terms[name] for name in TERMS], axis=0)


def _term_tolerance(e: PixelExplanation) -> float:
    """Summing a dozen rounded terms in another order: 16 ulps of the
    largest term (float32 ulps when lit in float32)."""
    eps = np.finfo(np.float32 if e.precision == "float32" else np.float64).eps
    largest = max(max(abs(c) for c in v) for v in e.terms.values())
    return 16 * eps * max(largest, 1.0)


def _colour_tolerance(e: PixelExplanation) -> float:
    """Explain against the Numba render: NumPy's SIMD exp and pow (the fog
    factor, non-whole specular exponents, Cook-Torrance) and the scalar libm
    the kernels call may differ in the last bit (docs/architecture.md, the
    8-bit table), so the backends themselves differ by up to 2 ulps of the
    lighting precision (measured: 2.4e-7 in float32, 1.1e-16 in float64, on
    `options_scene`); 4 ulps of the largest channel (at least 1)."""
    eps = np.finfo(np.float32 if e.precision == "float32" else np.float64).eps
    return 4 * eps * max(1.0, max(abs(c) for c in e.rgb_linear))


def assert_explains(scene, x: int, y: int, result, **overrides) -> PixelExplanation:
    """explain at (x, y) against `result`: the same face and depth; the same
    colour, exactly when `result` is a NumPy-backend render (the same
    arithmetic), else to `_colour_tolerance`."""
    e = explain(scene, x, y, **overrides)
    assert e.face == int(result.face[y, x])
    assert e.depth == float(result.depth[y, x])
    # The NumPy A-buffer composite sums each fragment's coverage samples
    # first; explain, like the Numba kernel, sample by sample.
    sample_order = e.visibility == "abuffer" and e.coverage_samples > 1
    if result.stats["settings"]["backend"] == "numpy" and not sample_order:
        np.testing.assert_array_equal(np.array(e.rgb_linear), result.rgb[y, x])
    else:
        np.testing.assert_allclose(np.array(e.rgb_linear), result.rgb[y, x], rtol=0, atol=_colour_tolerance(e))
    np.testing.assert_allclose(_term_sum(e), e.rgb_linear, rtol=0, atol=_term_tolerance(e))
    if e.face < 0:
        assert e.triangle is None and not e.covered
        np.testing.assert_array_equal(e.terms["background"], e.rgb_linear)
    else:
        assert int(np.append(_packed(scene, **overrides).triangle_face, -1)[e.triangle]) == e.face
    if e.rgb8 is not None and result.stats["settings"]["backend"] == "numpy":
        np.testing.assert_array_equal(e.rgb8, result.to_uint8()[y, x])
    return e


def _packed(scene, **overrides):
    from rasterizer.pack import pack_scene
    from rasterizer.pipeline import _with_overrides, as_scene

    return pack_scene(_with_overrides(as_scene(scene), overrides))


CASES = [
    ("spheres", {"shading": "phong"}),
    ("teapot", {"shading": "gouraud"}),
    ("obj", {"shading": "flat"}),  # the plan picks the scanline engine
    ("spotlight", {"visibility": "scanline", "shading": "phong"}),
    ("attenuation", {"shading": "gouraud"}),
    ("lights", {"shading": "phong", "samples": 2}),
    ("metal_vs_plastic", {"shading": "phong"}),  # Cook-Torrance
    ("phong_vs_blinn", {"shading": "phong", "shading_precision": "float32"}),
    ("fog", {"shading": "gouraud"}),  # OpenGL fog, blended per vertex
    ("fog", {"shading": "phong", "shading_precision": "float32"}),
    ("two_sided", {"shading": "phong"}),
    ("two_sided", {"shading": "flat", "samples": 3}),
    ("transparency", {"shading": "phong"}),  # A-buffer: glass over an opaque sphere
    ("transparency", {"shading": "gouraud", "coverage": 2, "samples": 2}),
    ("glass_interpenetrating", {"shading": "phong"}),
    ("antialias", {"shading": "phong"}),  # A-buffer coverage masks, 4x4
]


@pytest.mark.parametrize("name,overrides", CASES, ids=[f"{n}-{'-'.join(map(str, o.values()))}" for n, o in CASES])
def test_explain_agrees_with_the_render(name, overrides):
    scene = rz.load_scene(SCENES / f"{name}.toml")
    size = {"width": max(scene.render.width // 5, 16), "height": max(scene.render.height // 5, 16), **overrides}
    result = rz.render(scene, **size)
    reference = rz.render(scene, backend="numpy", **size)
    for x, y in _pixels(result, 5, seed=len(name)):
        assert_explains(scene, x, y, result, **size)
        assert_explains(scene, x, y, reference, **size)


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_explain_agrees_on_every_lighting_option(shading, precision):
    scene = options_scene(shading=shading, shading_precision=precision)
    result = rz.render(scene)
    reference = rz.render(scene, backend="numpy")
    seen_models = set()
    for x, y in _pixels(result, 12, seed=3):
        assert_explains(scene, x, y, result)
        e = assert_explains(scene, x, y, reference)
        for smp in e.samples:
            if smp.shading is not None:
                seen_models |= {pt.model for pt in smp.shading.points}
    assert len(seen_models) >= 3


def test_the_lighting_breakdown_is_the_lighting_equation():
    """The reported vectors and factors recombine into the terms illuminate
    computed: diffuse_i = att spot cue kd Id max(N.L, 0), the spot factor
    vanishes outside the cone, and back faces of a two-sided surface are lit
    with the negated normal and the back material."""
    scene = options_scene(shading="phong")
    result = rz.render(scene)
    mats = {m.name: m for m in _packed(scene).materials}
    lights = scene.lights
    checked = back_faces = 0
    for x, y in _pixels(result, 40, seed=5):
        e = explain(scene, x, y)
        sh = e.samples[0].shading
        if sh is None:
            continue
        pt = sh.points[0]
        m = mats[pt.material]
        if pt.back:
            back_faces += 1
            assert pt.material == "inside"
        np.testing.assert_allclose(np.linalg.norm(pt.N), 1.0, rtol=1e-12)
        np.testing.assert_allclose(pt.V, (0, 0, 1))  # the infinite viewer
        cue = pt.fog_factor if pt.fog_apply == "cue" else 1.0
        assert pt.fog_apply == "cue" and 0 < pt.fog_factor < 1
        np.testing.assert_allclose(pt.fog_factor, np.exp(-0.05 * np.linalg.norm(pt.position)), rtol=1e-12)
        for li in pt.lights:
            light = lights[li.index]
            if pt.model in ("phong", "lambert"):
                expected = li.attenuation * li.spot * cue * np.array(m.diffuse) * np.array(light.diffuse) \
                    * max(li.n_dot_l, 0.0)
                np.testing.assert_allclose(li.diffuse, expected, rtol=1e-12, atol=1e-15)
                checked += 1
            if light.type == "spot":
                cos_s = -np.dot(li.L, light.direction) / np.linalg.norm(light.direction)
                if cos_s < np.cos(np.radians(light.cutoff)) - 1e-9:
                    assert li.spot == 0.0
            if light.type == "directional":
                assert li.attenuation == 1.0 and li.distance is None
            else:
                np.testing.assert_allclose(li.attenuation, 1.0 / np.dot(light.attenuation,
                                                                         [1, li.distance, li.distance ** 2]),
                                           rtol=1e-12)
    assert checked >= 3 and back_faces >= 1


def shared_edge_scene(horizontal: bool, visibility: str):
    """Two unlit triangles sharing an edge that runs exactly through a row or
    column of pixel centres (orthographic, one world unit per pixel): the
    edge functions there are 0 for both and the top-left rule gives each
    pixel to exactly one of them."""
    if horizontal:  # y = 4.5 in the world is the centre row 3 of the image (y down)
        positions = [[0, 4.5, 0], [8, 4.5, 0], [4, 8, 0], [4, 0, 0]]
        faces = [[0, 1, 2], [0, 3, 1]]
    else:  # x = 3.5 is the centre of column 3
        positions = [[0, 0, 0], [3.5, 0, 0], [3.5, 8, 0], [8, 0, 0]]
        faces = [[0, 1, 2], [1, 3, 2]]
    return rz.scene_from_dict({
        "render": {"width": 8, "height": 8, "background": [0, 0, 0], "visibility": visibility},
        "camera": {"projection": "orthographic", "position": [4, 4, 10], "look_at": [4, 4, 0], "height": 8,
                   "near": 0.1, "far": 100},
        "materials": {"a": {"model": "unlit", "diffuse": [1, 0, 0]}, "b": {"model": "unlit", "diffuse": [0, 0, 1]}},
        "objects": [{"mesh": {"positions": positions, "faces": faces}, "material": "a"}],
    })


@pytest.mark.parametrize("visibility", ["zbuffer", "scanline", "abuffer"])
@pytest.mark.parametrize("horizontal", [False, True])
def test_the_fill_rule_decides_a_shared_edge(horizontal, visibility):
    scene = shared_edge_scene(horizontal, visibility)
    result = rz.render(scene)
    owner_kind = "top" if horizontal else "left"
    for i in range(1, 7):
        x, y = (i, 3) if horizontal else (3, i)
        e = assert_explains(scene, x, y, result)
        smp = e.samples[0]
        on_edge = [(c, edge) for c in smp.candidates for edge in c.edges if edge.value == 0]
        assert len(on_edge) == 2, "the pixel centre lies on the shared edge of both triangles"
        owners = [c for c, edge in on_edge if edge.inside]
        assert len(owners) == 1 and owners[0].face == e.face
        assert {edge.kind for _, edge in on_edge} == {owner_kind, {"top": "bottom", "left": "right"}[owner_kind]}
        assert [edge.kind for c, edge in on_edge if edge.inside] == [owner_kind]
        assert "top-left rule" in str(e)


def test_abuffer_fragments_and_compositing():
    """Three translucent sheets over an opaque one: the fragment list is
    nearest first, the opaque sheet is the cut, the shares of the pixel are
    the over operator's (alpha, (1 - alpha) alpha, ...), and a capacity of 2
    drops the third layer as the render does."""
    alphas = [0.5, 0.25, 0.6]
    materials = {f"m{i}": {"model": "unlit", "diffuse": [0.2 * (i + 1), 0.1, 0.9 - 0.2 * i], "opacity": a}
                 for i, a in enumerate(alphas)}
    materials["wall"] = {"model": "unlit", "diffuse": [0.3, 0.8, 0.3]}
    objects = [{"mesh": {"positions": [[0, 0, 0], [8, 0, 0], [8, 8, 0], [0, 8, 0]], "faces": [[0, 1, 2, 3]]},
                "material": name, "transform": {"translate": [0, 0, -1.0 - i]}}
               for i, name in enumerate(["m0", "m1", "m2", "wall"])]
    for layers in (8, 2):
        scene = rz.scene_from_dict({
            "render": {"width": 8, "height": 8, "background": [0, 0, 0], "visibility": "abuffer", "layers": layers},
            "camera": {"projection": "orthographic", "position": [4, 4, 10], "look_at": [4, 4, 0], "height": 8,
                       "near": 0.1, "far": 100},
            "materials": materials, "objects": objects})
        result = rz.render(scene)
        e = assert_explains(scene, 4, 4, result)
        frags = e.samples[0].fragments
        assert [f.triangle.material for f in frags] == ["m0", "m1", "m2", "wall"]
        depths = [f.depth for f in frags]
        assert depths == sorted(depths)
        kept = min(layers, 3)
        assert [f.role for f in frags] == [f"layer {k}" for k in range(kept)] + ["dropped (over capacity)"] * (
            3 - kept) + ["opaque cut"]
        share, expected = 1.0, []
        for a in alphas[:kept]:
            expected.append(share * a)
            share *= 1 - a
        np.testing.assert_allclose([f.weight for f in frags[:kept]], expected, rtol=1e-15)
        np.testing.assert_allclose(frags[-1].weight, share, rtol=1e-15)
        assert e.triangle == frags[0].triangle.triangle


def test_supersampling_reports_every_sample_and_the_filter():
    scene = rz.load_scene(SCENES / "spheres.toml")
    size = {"width": 90, "height": 24, "samples": 3}
    result = rz.render(scene, **size)
    # Pixels on a silhouette: some have samples that see different things.
    edge = np.argwhere((result.face >= 0) & (np.roll(result.face, 1, axis=1) < 0))
    mixed = 0
    for y, x in edge[:: max(len(edge) // 12, 1)]:
        x, y = int(x), int(y)
        e = assert_explains(scene, x, y, result, **size)
        assert len(e.samples) == 9
        assert {smp.index for smp in e.samples} == {(i, j) for i in range(3) for j in range(3)}
        assert {smp.raster for smp in e.samples} == {(3 * x + i, 3 * y + j) for i in range(3) for j in range(3)}
        assert e.depth == min(smp.depth for smp in e.samples)
        assert e.triangle == e.samples[4].visible.triangle  # sample (1, 1) names the face
        mixed += any(smp.visible is None for smp in e.samples)
    assert mixed >= 1


def test_bad_pixels_are_value_errors():
    scene = shared_edge_scene(False, "zbuffer")
    for x, y in ((8, 0), (0, 8), (-1, 0)):
        with pytest.raises(ValueError, match="outside the 8x8 image"):
            explain(scene, x, y)
    with pytest.raises(ValueError, match="integer"):
        explain(scene, 1.5, 0)
    with pytest.raises(ValueError, match="raycast"):
        explain(scene, 1, 1, visibility="raycast")


def test_the_text_and_markdown_name_what_a_reader_needs():
    scene = rz.load_scene(SCENES / "transparency.toml")
    result = rz.render(scene, width=96, height=64)
    y, x = (int(v) for v in np.argwhere(result.face >= 0)[0])
    e = explain(scene, x, y, width=96, height=64)
    text = str(e)
    for word in ("edge 0", "E = ", "A-buffer fragments", "over operator", "N = ", "L = ", "H = ", "attenuation",
                 "final colour: linear", "8-bit"):
        assert word in text, word
    assert e._repr_markdown_().startswith("```text\n") and text in e._repr_markdown_()


AOV_CASES = [
    ("options", {"shading": "phong"}), ("options", {"shading": "gouraud", "samples": 2}),
    ("options", {"shading": "flat", "shading_precision": "float32"}),
    ("fog", {"shading": "phong", "width": 160, "height": 60}),  # OpenGL fog: the fog term
    ("transparency", {"shading": "phong", "width": 96, "height": 64, "samples": 2}),  # A-buffer
    ("antialias", {"shading": "gouraud", "width": 64, "height": 48}),  # coverage masks
]


@pytest.mark.parametrize("name,overrides", AOV_CASES, ids=[f"{n}-{'-'.join(map(str, o.values()))}"
                                                          for n, o in AOV_CASES])
def test_explain_matches_the_term_aovs(name, overrides):
    """explain's terms, the pixel's and per light, equal the term AOVs of the
    render (`render(..., aovs=TERMS + per-light names)`) at the pixel, to
    rounding: both are illuminate with the other terms switched off, summed
    over the lights, composited and filtered in their own orders."""
    pytest.importorskip("rasterizer.shading.terms", reason="the term AOVs (issue 17, item 2) are not in this tree")
    if name == "options":
        scene, size = options_scene(**overrides), {}
    else:
        scene, size = rz.load_scene(SCENES / f"{name}.toml"), overrides
    lights = range(len(scene.lights))
    names = TERMS + tuple(f"{t}@{i}" for i in lights for t in ("ambient", "diffuse", "specular"))
    result = rz.render(scene, aovs=names, **size)
    for x, y in _pixels(result, 8, seed=7):
        e = explain(scene, x, y, **size)
        tol = _term_tolerance(e)
        for name in names:
            np.testing.assert_allclose(e.terms.get(name, (0, 0, 0)), result.aov[name][y, x], rtol=0, atol=tol,
                                       err_msg=f"{name} at ({x}, {y})")


def test_explain_follows_the_shadow_maps():
    """A spot that casts shadows (scenes/shadows.toml): explain reads the
    render's shadow maps, so its colour, terms and per-light shadow share
    agree with the render, in shadow and out of it, on each shading mode."""
    scene = rz.load_scene(SCENES / "shadows.toml")
    for shading in ("phong", "gouraud"):
        size = {"width": 128, "height": 80, "shading": shading, "shadow_map_size": 256}
        result = rz.render(scene, **size)
        reference = rz.render(scene, backend="numpy", **size)
        terms = rz.render(scene, aovs=("diffuse@0",), **size)
        shares = set()
        for y in range(46, 80, 11):
            for x in range(6, 128, 25):
                assert_explains(scene, x, y, result, **size)
                e = assert_explains(scene, x, y, reference, **size)
                np.testing.assert_allclose(e.terms.get("diffuse@0", (0, 0, 0)), terms.aov["diffuse@0"][y, x],
                                           rtol=0, atol=_term_tolerance(e))
                for smp in e.samples:
                    for point in (smp.shading.points if smp.shading is not None else ()):
                        for light in point.lights:
                            if light.index == 0:
                                assert light.shadow is not None and 0.0 <= light.shadow <= 1.0
                                shares.add(light.shadow)
                            else:
                                assert light.shadow is None  # the fill light casts none
        if shading == "phong":  # lit per pixel: both in shadow and lit among these floor pixels
            assert 0.0 in shares and 1.0 in shares, sorted(shares)
        # (Gouraud lights the floor's four corners only, all lit: docs/scene-format.md, "Shadows".)
    assert "of the light reaches p" in str(e)


def test_cli_explain_pixel_prints_and_still_writes_the_image(tmp_path, capsys):
    from rasterizer.cli import main

    out = tmp_path / "t.png"
    scene = SCENES / "transparency.toml"
    assert main(["render", str(scene), "-o", str(out), "--size", "96x64", "--explain-pixel", "40,30", "-q"]) == 0
    text = capsys.readouterr().out
    e = explain(scene, 40, 30, width=96, height=64)
    assert str(e) in text
    assert "rendered pixel (40, 30)" in text and "the same as explained" in text
    from PIL import Image

    pixels = np.asarray(Image.open(out))
    assert pixels.shape == (64, 96, 3)
    np.testing.assert_allclose(pixels[30, 40], e.rgb8, atol=0)


@pytest.mark.parametrize("arg,message", [
    ("96,10", "outside the 96x64 image"), ("3,64", "outside the 96x64 image"),
    ("3x4", "expected X,Y pixel coordinates"), ("a,b", "expected X,Y pixel coordinates"),
    ("1,2,3", "expected X,Y pixel coordinates"), ("=-1,3", "expected X,Y pixel coordinates"),
])
def test_cli_bad_explain_pixel_is_a_usage_error(tmp_path, capsys, arg, message):
    from rasterizer.cli import main

    out = tmp_path / "t.png"
    option = ["--explain-pixel" + arg] if arg.startswith("=") else ["--explain-pixel", arg]
    assert main(["render", str(SCENES / "transparency.toml"), "-o", str(out), "--size", "96x64", *option]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_cli_explain_pixel_of_a_ray_cast_scene_is_a_usage_error(tmp_path, capsys):
    from rasterizer.cli import main

    out = tmp_path / "t.png"
    assert main(["render", str(SCENES / "spheres.toml"), "-o", str(out), "--size", "32x16", "--visibility", "raycast",
                 "--explain-pixel", "3,3"]) == 2
    assert "raycast" in capsys.readouterr().err and not out.exists()
