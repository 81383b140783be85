"""Two-sided lighting (OpenGL's GL_LIGHT_MODEL_TWO_SIDE), facing, and the policy for
normals that face away from the viewer (docs/architecture.md, "Lighting")."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.jit import python_function
from rasterizer.pipeline import screen_triangles
from rasterizer.scene.errors import SceneError
from rasterizer.scene.schema import Light, Material
from rasterizer.shading.illumination import facing, illuminate
from rasterizer.shading.tables import environment_table, light_table, material_table
from rasterizer.visibility.scanline import scanline
from rasterizer.visibility.zbuffer import zbuffer

SHADINGS = ["flat", "gouraud", "phong"]
BACKENDS = ["numba", "numpy"]
VISIBILITY = ["zbuffer", "scanline"]
KD, KA_LIGHT = 0.8, 0.1


def plane_scene(camera_y, *, two_sided=False, back_material=None, material_two_sided=False, lights=None):
    """A unit plane (normal +y) lit from below by a directional light; the
    camera above (front face) or below (back face)."""
    obj = {"mesh": "plane", "size": 2, "material": "m"}
    if back_material is not None:
        obj["back_material"] = back_material
    return rz.scene_from_dict({
        "render": {"width": 24, "height": 24, "two_sided": two_sided},
        "camera": {"position": [0, camera_y, 0.01], "look_at": [0, 0, 0]},
        "ambient": {"color": [KA_LIGHT] * 3},
        "lights": lights if lights is not None else [{"type": "directional", "direction": [0, 1, 0]}],
        "materials": {
            "m": {"model": "lambert", "diffuse": [KD] * 3, "ambient": [1, 1, 1], "two_sided": material_two_sided},
            "under": {"model": "lambert", "diffuse": [0.2, 0.4, 0.6], "ambient": [0.5, 0.5, 0.5]},
        },
        "objects": [obj],
    })


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("visibility", VISIBILITY)
def test_a_plane_seen_from_behind_is_lit_only_with_two_sided_lighting(shading, backend, visibility):
    """The light is under the plane and so is the camera: one-sided lighting
    (OpenGL's default) lights the back face with the front normal, N.L = -1,
    ambient only; two-sided lighting negates it, N.L = 1."""
    kw = dict(shading=shading, backend=backend, visibility=visibility)
    one = rz.render(plane_scene(-3.0), **kw)
    two = rz.render(plane_scene(-3.0, two_sided=True), **kw)
    seen = one.face >= 0
    assert seen.mean() > 0.5
    np.testing.assert_array_equal(one.face, two.face)
    np.testing.assert_allclose(one.rgb[seen], KA_LIGHT, rtol=1e-14)
    np.testing.assert_allclose(two.rgb[seen], KA_LIGHT + KD, rtol=1e-14)
    # The material flag and an override of [render] do the same.
    np.testing.assert_array_equal(rz.render(plane_scene(-3.0, material_two_sided=True), **kw).rgb, two.rgb)
    np.testing.assert_array_equal(rz.render(plane_scene(-3.0), two_sided=True, **kw).rgb, two.rgb)


@pytest.mark.parametrize("shading", SHADINGS)
def test_front_faces_do_not_change_with_two_sided_lighting(shading):
    lights = [{"type": "directional", "direction": [0.3, -1, 0.2]}]
    a = rz.render(plane_scene(3.0, lights=lights), shading=shading)
    b = rz.render(plane_scene(3.0, two_sided=True, back_material="under", lights=lights), shading=shading)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    assert (a.face >= 0).mean() > 0.5


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("backend", BACKENDS)
def test_back_material_lights_the_back_faces(shading, backend):
    """`back_material` makes the object two-sided and lights its back with that material."""
    r = rz.render(plane_scene(-3.0, back_material="under"), shading=shading, backend=backend)
    seen = r.face >= 0
    want = 0.5 * KA_LIGHT + np.array([0.2, 0.4, 0.6])
    np.testing.assert_allclose(r.rgb[seen], np.broadcast_to(want, r.rgb[seen].shape), rtol=1e-14)


def test_fragments_carry_facing_on_every_path():
    """Fragments.front: the same on both visibility paths and backends, and
    the geometric facing (outward normal toward the eye) of what is seen."""
    s = rz.scene_from_dict({
        "render": {"width": 64, "height": 48},
        "camera": {"position": [0.4, 1.0, 4.0], "look_at": [0, 0, 0]},
        "objects": [{"mesh": {"positions": [[-2, -1, -1], [2, -1, -1], [0, 1.5, -1.5]], "faces": [[0, 1, 2]]}},
                    {"mesh": {"positions": [[-2, -1, 0], [0, 1.5, 0.5], [2, -1, 0]], "faces": [[0, 1, 2]]},
                     "transform": {"translate": [0.5, 0.3, 0]}}],
    })
    screen = screen_triangles(s)
    maps = [f(screen, b) for f in (zbuffer, scanline) for b in BACKENDS]
    for m in maps[1:]:
        np.testing.assert_array_equal(m.triangle, maps[0].triangle)
        np.testing.assert_array_equal(m.front, maps[0].front)
    tri = maps[0].triangle
    assert (tri == 0).any() and (tri == 1).any()
    # Triangle 0 is counter-clockwise seen from +z (front); triangle 1 clockwise (back).
    assert maps[0].front[tri == 0].all()
    assert not maps[0].front[tri == 1].any()
    assert maps[0].front[tri < 0].all()  # empty pixels: True


def test_culling_removes_back_faces_only():
    """A closed sphere looks the same with back-face culling: only hidden back faces go."""
    d = {"render": {"width": 48, "height": 40}, "camera": {"position": [0.3, 1.0, 5.0], "look_at": [0, 0, 0]},
         "objects": [{"mesh": "sphere", "subdivisions": 3}]}
    full = rz.render(rz.scene_from_dict(d))
    d["objects"][0]["cull"] = True
    culled = rz.render(rz.scene_from_dict(d))
    np.testing.assert_array_equal(full.face, culled.face)
    np.testing.assert_array_equal(full.depth, culled.depth)
    screen = screen_triangles(rz.scene_from_dict(d))
    assert screen.front.all() and 0 < len(screen) < 8 * 4**3 * 0.75


def test_facing_leaf_on_scalars_and_arrays():
    assert facing(True, 3, 5) == (1.0, 3)
    assert facing(False, 3, 5) == (-1.0, 5)
    assert facing(False, 3, -1) == (1.0, 3)  # one-sided: back faces lit like front ones
    py = python_function(facing)
    sign, row = py(np.array([True, False, False, True]), np.array([1, 1, 2, 2]), np.array([-1, 4, -1, 6]))
    np.testing.assert_array_equal(sign, [1.0, -1.0, 1.0, 1.0])
    np.testing.assert_array_equal(row, [1, 4, 2, 2])


# -- the policy for normals facing away from the viewer -------------------------------

def lit(p, n, material, lights, viewer="local"):
    env = environment_table(rz.scene_from_dict({"render": {"viewer": viewer}}).render, None)
    return np.array(illuminate(*p, *n, material_table([material]), 0, light_table(tuple(lights), np.eye(4)), 0.1, 0.1, 0.1, env))


def test_a_normal_facing_away_from_the_viewer_is_kept_not_flipped():
    """N.V < 0 on a front face: lit with N as given (OpenGL's diffuse and
    Phong terms), Cook-Torrance's N.V-dependent specular is 0, nothing NaN."""
    p = (0.0, 0.0, -4.0)  # V = (0, 0, 1)
    n = (0.0, math.sin(math.radians(100)), math.cos(math.radians(100)))  # N.V = cos(100) < 0
    light_dir = np.array([0.0, -1.0, 0.0])  # travels down: L = +y, N.L = sin(100) > 0
    light = Light(type="directional", direction=tuple(light_dir))
    lam = Material(name="l", model="lambert", ambient=(0, 0, 0), diffuse=(1, 1, 1))
    np.testing.assert_allclose(lit(p, n, lam, [light]), 0.0 + math.sin(math.radians(100)), rtol=1e-14)
    # Phong: (R.V)^s with R = 2 (N.L) N - L, unchanged (OpenGL gates on N.L only).
    ph = Material(name="p", model="phong", ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=3)
    nv = np.array(n)
    r = 2 * (nv @ [0, 1, 0]) * nv - np.array([0, 1, 0])
    np.testing.assert_allclose(lit(p, n, ph, [light]), max(r @ [0, 0, 1], 0) ** 3, rtol=1e-12)
    ct = Material(name="c", model="cook-torrance", ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), roughness=0.5)
    np.testing.assert_array_equal(lit(p, n, ct, [light]), 0.0)


@pytest.mark.parametrize("shading", SHADINGS)
def test_two_sided_lighting_never_flips_the_normals_of_front_faces(shading):
    """A front-facing triangle whose vertex normals lean away from the eye:
    two-sided lighting leaves it exactly as one-sided (facing comes from the
    winding), and the image is finite."""
    lean = [0.0, 0.6, -0.8]  # N.V < 0 for a camera on +z
    d = {
        "render": {"width": 24, "height": 24, "shading": shading},
        "camera": {"position": [0, 0, 4], "look_at": [0, 0, 0]},
        "lights": [{"type": "directional", "direction": [0, -1, 0.2]}],
        "materials": {"m": {"model": "cook-torrance", "specular": [1, 1, 1], "roughness": 0.4, "diffuse": [0.5, 0.5, 0.5]}},
        "objects": [{"mesh": {"positions": [[-1, -1, 0], [1, -1, 0], [0, 1, 0]], "faces": [[0, 1, 2]],
                              "normals": [lean, lean, lean]}, "material": "m"}],
    }
    one = rz.render(rz.scene_from_dict(d))
    two = rz.render(rz.scene_from_dict(d), two_sided=True)
    assert (one.face >= 0).mean() > 0.1
    assert np.isfinite(one.rgb).all()
    np.testing.assert_array_equal(one.rgb, two.rgb)


# -- keys ------------------------------------------------------------------------------


def errors(d):
    with pytest.raises(SceneError) as info:
        rz.scene_from_dict(d, source="t.toml")
    return info.value.errors


def test_two_sided_keys_are_validated():
    assert errors({"render": {"two_sided": "yes"}}) == ["t.toml: render.two_sided: expected true or false, got the string 'yes'"]
    assert errors({"materials": {"m": {"two_sided": 1}}}) == ["t.toml: materials.m.two_sided: expected true or false, got 1"]
    assert errors({"materials": {"paint": {}}, "objects": [{"mesh": "plane", "back_material": "pain"}]}) == [
        "t.toml: objects[0].back_material: expected a material defined under [materials] (defined: 'paint') "
        "or 'default', got 'pain'; did you mean 'paint'?"
    ]
    assert errors({"objects": [{"mesh": "plane", "back_materal": "x"}]}) == [
        "t.toml: objects[0].back_materal: unknown key; did you mean 'back_material'?"
    ]
    s = rz.scene_from_dict({"materials": {"paint": {}}, "objects": [{"mesh": "plane", "back_material": "paint"},
                                                                    {"mesh": "cube", "back_material": "default"}]})
    assert [o.back_material for o in s.objects] == ["paint", "default"]


# -- no NaN with the new options on real renders --------------------------------------------


@given(
    two_sided=st.booleans(),
    viewer=st.sampled_from(["local", "infinite"]),
    shading=st.sampled_from(SHADINGS),
    model=st.sampled_from(["lambert", "phong", "blinn-phong-normalized", "cook-torrance"]),
    camera_y=st.sampled_from([-3.0, -0.3, 0.3, 3.0]),
    fog=st.sampled_from([None, {"mode": "exp", "density": 0.3}, {"mode": "linear", "front": 1, "back": 3, "apply": "cue"}]),
)
def test_renders_with_the_new_options_are_finite_and_backends_agree(two_sided, viewer, shading, model, camera_y, fog):
    extra = {"distribution": "beckmann", "roughness": 0.2} if model == "cook-torrance" else {"shininess": 40}
    d = {
        "render": {"width": 16, "height": 12, "two_sided": two_sided, "viewer": viewer, "shading": shading},
        "camera": {"position": [0.2, camera_y, 2.0], "look_at": [0, 0, 0]},
        "lights": [{"type": "point", "position": [0, -2, 1], "attenuation": [1, 0, 0.1]},
                   {"type": "spot", "position": [0, 3, 0], "direction": [0, -1, 0], "cutoff": 30, "exponent": 4}],
        "materials": {"m": {"model": model, "specular": [1, 1, 1], **extra}, "b": {"model": "phong", "specular": [1, 1, 1]}},
        "objects": [{"mesh": "plane", "size": 2, "divisions": 2, "material": "m", "back_material": "b"},
                    {"mesh": "sphere", "subdivisions": 1, "radius": 0.3, "material": "m"}],
    }
    if fog is not None:
        d["fog"] = fog
    s = rz.scene_from_dict(d)
    a = rz.render(s)
    b = rz.render(s, backend="numpy")
    assert np.isfinite(a.rgb).all() and (a.rgb >= 0).all()
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-12, atol=1e-14)
