"""Vertex colours (`v x y z r g b`, inline `colors`) as the diffuse colour (issue 18, item 1).

The quad of tests/data/obj/vertex_colours.obj faces the camera head-on, so
the perspective-correct barycentrics at a pixel centre are the screen-space
ones, computed here by hand from the pixel centre's point on the plane; its
four corner colours, decoded from sRGB, interpolated with them are what an
unlit material must show (docs/scene-format.md, "Vertex colours").
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.memory import estimate
from rasterizer.scene import SceneError, scene_from_dict
from rasterizer.scene.obj import read_obj
from rasterizer.scene.vertex_colors import srgb_to_linear

DATA = Path(__file__).parent / "data" / "obj"
CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
FILE_COLOURS = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
SIZE = 48
DISTANCE = 3.0


def quad_scene(obj: str = "vertex_colours.obj", model: str = "unlit", shading: str = "phong", **render) -> object:
    return scene_from_dict({
        "render": {"width": SIZE, "height": SIZE, "shading": shading, **render},
        "camera": {"position": [0, 0, DISTANCE], "look_at": [0, 0, 0], "near": 1.0, "far": 10.0},
        "materials": {"m": {"model": model, "diffuse": [0.3, 0.3, 0.3], "ambient": [0.0, 0.0, 0.0],
                            "specular": [0.5, 0.5, 0.5], "shininess": 20}},
        "lights": [{"type": "point", "position": [0.5, 0.8, 2.0], "color": [1, 1, 1]}],
        "ambient": {"color": [0.1, 0.1, 0.1]},
        "objects": [{"file": str(DATA / obj), "material": "m"}],
    }, base_dir=DATA)


def expected_unlit(scene, result) -> tuple[np.ndarray, np.ndarray]:
    """(pixels (N, 2) as (row, col), expected linear colours (N, 3)) at pixel
    centres well inside one triangle of the quad, by hand: the corners
    projected to the screen (the quad is parallel to it, so the
    perspective-correct barycentrics are the screen's) and snapped to 1/256
    pixel as the front end snaps them, each pixel centre's barycentrics in
    the packed triangle (the triangulation's diagonal read from the packed
    scene), the decoded corner colours mixed with them."""
    from rasterizer.pack import pack_scene

    tris = pack_scene(scene).triangles
    half = math.tan(math.radians(scene.camera.fov) / 2) * DISTANCE
    screen = np.column_stack([(CORNERS[:, 0] / half + 1) / 2 * SIZE, (1 - CORNERS[:, 1] / half) / 2 * SIZE])
    screen = np.round(screen * 256) / 256
    rows, cols, colours = [], [], []
    linear = srgb_to_linear(FILE_COLOURS)
    for row in range(SIZE):
        for col in range(SIZE):
            x, y = col + 0.5, row + 0.5
            for tri in tris:
                a, b, c = screen[tri]
                m = np.array([[a[0] - c[0], b[0] - c[0]], [a[1] - c[1], b[1] - c[1]]])
                w0, w1 = np.linalg.solve(m, [x - c[0], y - c[1]])
                w = np.array([w0, w1, 1 - w0 - w1])
                if w.min() > 0.02:  # inside, away from the edges and the diagonal
                    rows.append(row)
                    cols.append(col)
                    colours.append(w @ linear[tri])
    assert len(rows) > 0.2 * SIZE * SIZE
    return np.array([rows, cols]).T, np.array(colours)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("shading", ["phong", "gouraud"])
def test_an_obj_with_vertex_colours_shows_them_interpolated(backend, shading):
    scene = quad_scene(shading=shading)
    assert scene.warnings == ()
    result = rz.render(scene, backend=backend)
    pixels, expected = expected_unlit(scene, result)
    got = result.rgb[pixels[:, 0], pixels[:, 1]]
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    # Not the material's grey anywhere on the quad, and saturated at the corners' sides.
    assert got[:, 0].max() > 0.9 and got[:, 1].max() > 0.4 and got[:, 2].max() > 0.9


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_flat_shading_shows_the_faces_mean_colour(backend):
    scene = quad_scene(shading="flat")
    result = rz.render(scene, backend=backend)
    covered = result.face >= 0
    assert covered.sum() > 0.2 * SIZE * SIZE
    mean = srgb_to_linear(FILE_COLOURS).mean(axis=0)  # one polygon: the mean of its four corners
    np.testing.assert_allclose(result.rgb[covered], np.broadcast_to(mean, (int(covered.sum()), 3)), rtol=0,
                               atol=1e-12)


def test_file_colours_are_decoded_from_srgb():
    data = read_obj(DATA / "vertex_colours.obj")
    np.testing.assert_array_equal(data.colors, srgb_to_linear(FILE_COLOURS))
    # sRGB 0.5 is linear 0.214, which the PNG encodes back to 128.
    assert srgb_to_linear(np.array([0.5]))[0] == pytest.approx(0.21404, abs=1e-5)


def test_a_0_255_file_is_scaled_with_one_warning():
    data = read_obj(DATA / "vertex_colours_255.obj")
    np.testing.assert_allclose(data.colors, read_obj(DATA / "vertex_colours.obj").colors, rtol=0, atol=1e-15)
    assert data.warnings == (f"{DATA / 'vertex_colours_255.obj'}: found 6 vertex colour components above 1 "
                             "(first at line 2); the file's colours are read as 0..255 (each component divided "
                             "by 255)",)
    scene = quad_scene("vertex_colours_255.obj")
    assert len(scene.warnings) == 1 and "0..255" in scene.warnings[0]
    np.testing.assert_allclose(rz.render(scene).rgb, rz.render(quad_scene()).rgb, rtol=0, atol=1e-12)


def test_partial_colours_warn_and_are_not_used():
    path = DATA / "vertex_colours_partial.obj"
    data = read_obj(path)
    assert data.colors is None
    assert data.warnings == (f"{path}: found 1 vertex without a colour (v x y z) among vertices with one "
                             "(v x y z r g b) (at line 4); the file's vertex colours are not used; the material's "
                             "diffuse colour is",)
    scene = quad_scene("vertex_colours_partial.obj")
    assert any("without a colour" in w for w in scene.warnings)
    rgb = rz.render(scene).rgb
    covered = rz.render(scene).face >= 0
    np.testing.assert_array_equal(rgb[covered], np.full((int(covered.sum()), 3), 0.3))  # the material's kd


def test_strict_reading_rejects_partial_colours():
    with pytest.raises(SceneError) as e:
        read_obj(DATA / "vertex_colours_partial.obj", strict=True)
    assert str(e.value) == (f"{DATA / 'vertex_colours_partial.obj'}:4: vertex colours on some vertices only "
                            "(v x y z r g b and v x y z): give every vertex a colour or none")
    # The other colour files read strictly as leniently.
    for name in ("vertex_colours.obj", "vertex_colours_255.obj", "vertex_colours_meshlab.obj"):
        np.testing.assert_array_equal(read_obj(DATA / name, strict=True).colors, read_obj(DATA / name).colors)


def lit_cube_scene(**render):
    """MeshLab's cube export (colours per corner, its MTL unused) lit by a point light, two views' worth."""
    return scene_from_dict({
        "render": {"width": 40, "height": 32, **render},
        "camera": {"position": [1.6, 1.2, 2.2], "look_at": [0, 0, 0], "near": 0.5, "far": 10.0},
        "materials": {"m": {"diffuse": [0.7, 0.2, 0.2], "ambient": [0.3, 0.3, 0.3], "specular": [0.4, 0.4, 0.4],
                            "shininess": 16}},
        "lights": [{"type": "point", "position": [2, 3, 2], "color": [1, 1, 1]},
                   {"type": "directional", "direction": [-1, -0.5, -0.3], "color": [0.3, 0.3, 0.4]}],
        "ambient": {"color": [0.2, 0.2, 0.2]},
        "objects": [{"file": str(DATA / "vertex_colours_meshlab.obj"), "material": "m"},
                    {"mesh": "sphere", "material": "m", "transform": {"translate": [-1.0, 0, 1.0],
                                                                      "scale": 0.5}}],
    }, base_dir=DATA)


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_backends_and_precisions_agree_on_lit_vertex_colours(shading, precision):
    scene = lit_cube_scene(shading=shading, shading_precision=precision)
    fast = rz.render(scene)
    reference = rz.render(scene, backend="numpy")
    assert (fast.face >= 0).mean() > 0.2
    np.testing.assert_array_equal(fast.face, reference.face)
    # The same leaves in the same order (a whole shininess: no libm pow): the same bits.
    np.testing.assert_array_equal(fast.rgb, reference.rgb)
    if precision == "float32":
        double = rz.render(lit_cube_scene(shading=shading))
        np.testing.assert_allclose(fast.rgb, double.rgb, rtol=0, atol=1e-5)


def test_uncoloured_objects_beside_coloured_ones_shade_as_before():
    """The colour factor of an object without colours is 1: its pixels are
    the bits of a render of it alone (kd * 1.0 is kd)."""
    scene = lit_cube_scene()
    alone = scene_from_dict({**_scene_dict_without_cube()}, base_dir=DATA)
    both, sphere = rz.render(scene), rz.render(alone)
    mask = (both.face >= 0) & (sphere.face >= 0) & (both.depth == sphere.depth)
    assert mask.sum() > 60
    np.testing.assert_array_equal(both.rgb[mask], sphere.rgb[mask])


def _scene_dict_without_cube():
    return {
        "render": {"width": 40, "height": 32},
        "camera": {"position": [1.6, 1.2, 2.2], "look_at": [0, 0, 0], "near": 0.5, "far": 10.0},
        "materials": {"m": {"diffuse": [0.7, 0.2, 0.2], "ambient": [0.3, 0.3, 0.3], "specular": [0.4, 0.4, 0.4],
                            "shininess": 16}},
        "lights": [{"type": "point", "position": [2, 3, 2], "color": [1, 1, 1]},
                   {"type": "directional", "direction": [-1, -0.5, -0.3], "color": [0.3, 0.3, 0.4]}],
        "ambient": {"color": [0.2, 0.2, 0.2]},
        "objects": [{"mesh": "sphere", "material": "m", "transform": {"translate": [-1.0, 0, 1.0], "scale": 0.5}}],
    }


TERMS = ("emission", "ambient", "diffuse", "specular", "fog", "background")


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_the_lighting_terms_still_sum_to_the_image(shading):
    scene = lit_cube_scene(shading=shading)
    result = rz.render(scene, aovs=TERMS + ("diffuse@0", "diffuse@1"))
    total = sum(result.terms[name] for name in TERMS)
    np.testing.assert_allclose(total, result.rgb, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.terms["diffuse@0"] + result.terms["diffuse@1"], result.terms["diffuse"],
                               rtol=0, atol=1e-12)
    # The diffuse term carries the colours: the cube's corners differ in hue, the material's kd is one colour.
    cube = result.face >= 0
    diffuse = result.terms["diffuse"][cube]
    assert np.ptp(diffuse[:, 2] / np.maximum(diffuse.sum(axis=1), 1e-9)) > 0.2


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
def test_explain_agrees_with_a_vertex_coloured_render(shading):
    from rasterizer.explain import explain
    from tests.test_explain import _pixels, assert_explains

    scene = lit_cube_scene(shading=shading)
    result, reference = rz.render(scene), rz.render(scene, backend="numpy")
    for x, y in _pixels(result, 6, seed=7):
        assert_explains(scene, x, y, result)
        assert_explains(scene, x, y, reference)
    cube = np.argwhere((result.face >= 0) & (result.face < 6))[0]  # the cube: the first object, faces 0 to 5
    assert "vertex colour (linear)" in str(explain(scene, int(cube[1]), int(cube[0])))


def inline_quad(colors, **mesh):
    return {
        "render": {"width": 16, "height": 16},
        "camera": {"position": [0, 0, DISTANCE], "look_at": [0, 0, 0]},
        "materials": {"m": {"model": "unlit"}},
        "objects": [{"mesh": {"positions": [[x, y, 0.0] for x, y in CORNERS],
                              "faces": [[0, 1, 2, 3]], "colors": colors, **mesh}, "material": "m"}],
    }


def test_inline_colors_from_lists_and_arrays_render_alike():
    linear = srgb_to_linear(FILE_COLOURS)
    from_list = rz.render(scene_from_dict(inline_quad(linear.tolist())))
    from_array = rz.render(scene_from_dict(inline_quad(linear)))
    from_file = rz.render(quad_scene(width=16, height=16, shading="phong"))
    np.testing.assert_array_equal(from_list.rgb, from_array.rgb)
    covered = from_list.face >= 0
    np.testing.assert_allclose(from_list.rgb[covered], from_file.rgb[covered], rtol=0, atol=1e-12)


@pytest.mark.parametrize("colors,message", [
    ([[1, 0, 0]] * 3, "objects[0].mesh.colors: expected 4 colours (one [r, g, b] per vertex, like positions), got 3"),
    (np.ones((5, 3)), "objects[0].mesh.colors: expected 4 colours (one [r, g, b] per vertex, like positions), got 5"),
    ([[1, 0, 0], [0, 1, 0], [0, 0, 2], [1, 1, 1]], "objects[0].mesh.colors[2]: expected 3 finite numbers, each in "
                                                   "[0, 1], got [0, 0, 2]"),
    (np.array([[1, 0, 0], [0, 1, 0], [0, 0, -0.5], [1, 1, 1]]), "objects[0].mesh.colors[2]: expected 3 finite "
                                                                "numbers, each in [0, 1], got [0.0, 0.0, -0.5]"),
    ("red", "objects[0].mesh.colors: expected a list of [r, g, b] rows or an (N, 3) array, got the string 'red'"),
])
def test_bad_inline_colors_are_clear_errors(colors, message):
    with pytest.raises(SceneError) as e:
        scene_from_dict(inline_quad(colors))
    assert message in str(e.value)


def test_the_memory_estimate_counts_the_colour_arrays():
    plain = estimate(quad_scene("vertex_colours_partial.obj"))
    colored = estimate(quad_scene())
    assert "vertex colours" not in dict(plain.parts)
    assert dict(colored.parts)["vertex colours"] >= 4 * 3 * 8 * 3  # four vertices, float64 rgb, three copies


def test_colours_travel_with_vertices_split_at_creases():
    """The MeshLab cube has no normals: its 8 shared corners split into 24
    at the 90-degree creases, each copy keeping its corner's colour."""
    from rasterizer.scene.obj_mesh import obj_mesh

    data = read_obj(DATA / "vertex_colours_meshlab.obj")
    mesh = obj_mesh(data)
    assert mesh.n_vertices == 24 and mesh.colors.shape == (24, 3)
    for position, colour in zip(mesh.positions, mesh.colors):
        original = int(np.flatnonzero((data.positions == position).all(axis=1))[0])
        np.testing.assert_array_equal(colour, data.colors[original])
