"""Fog and depth cueing (seeds 000, 003; OpenGL's GL_FOG): factors, application, scenes."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.jit import python_function
from rasterizer.scene.errors import SceneError
from rasterizer.scene.schema import Fog, Light, Material
from rasterizer.shading import fog as fg
from rasterizer.shading.illumination import illuminate
from rasterizer.shading.tables import E_FOG_MODE, environment_table, light_table, material_table

EYE = np.eye(4)
py_factor = python_function(fg.fog_factor)


def shade(p, n, material, lights, fog, ambient=(0.0, 0.0, 0.0)):
    return np.array(
        illuminate(*p, *n, material_table([material]), 0, light_table(tuple(lights), EYE), *ambient, environment_table(None, fog))
    )


# -- the factors ---------------------------------------------------------------


def test_linear_fog_endpoints_and_midpoint():
    """Seed 000: f = 1 at or before front, 0 at or beyond back, linear between."""
    front, back = 4.0, 24.0
    assert fg.fog_linear(front, front, back) == 1.0
    assert fg.fog_linear(back, front, back) == 0.0
    assert fg.fog_linear(0.0, front, back) == 1.0
    assert fg.fog_linear(1e300, front, back) == 0.0
    assert fg.fog_linear(14.0, front, back) == 0.5
    assert math.isclose(fg.fog_linear(9.0, front, back), 0.75, rel_tol=1e-15)


def test_exponential_fogs_closed_forms():
    """OpenGL: GL_EXP f = exp(-density d), GL_EXP2 f = exp(-(density d)^2)."""
    assert fg.fog_exp(0.0, 0.7) == 1.0 and fg.fog_exp2(0.0, 0.7) == 1.0
    assert math.isclose(fg.fog_exp(10.0, 0.1), math.exp(-1.0), rel_tol=1e-15)
    assert math.isclose(fg.fog_exp2(10.0, 0.1), math.exp(-1.0), rel_tol=1e-15)
    assert math.isclose(fg.fog_exp(3.0, 0.5), math.exp(-1.5), rel_tol=1e-15)
    assert math.isclose(fg.fog_exp2(3.0, 0.5), math.exp(-2.25), rel_tol=1e-15)
    assert fg.fog_exp(5.0, 0.0) == 1.0  # density 0: no fog
    assert fg.fog_exp(1e300, 1e300) == 0.0 and fg.fog_exp2(1e300, 1e300) == 0.0


def test_fog_factor_dispatches_on_the_mode_and_none_is_no_fog():
    d = 7.0
    assert fg.fog_factor(d, fg.FOG_NONE, 0.0, 1.0, 1.0) == 1.0
    assert fg.fog_factor(d, fg.FOG_LINEAR, 2.0, 12.0, 9.0) == fg.fog_linear(d, 2.0, 12.0)
    assert fg.fog_factor(d, fg.FOG_EXP, 0.0, 1.0, 0.2) == fg.fog_exp(d, 0.2)
    assert fg.fog_factor(d, fg.FOG_EXP2, 0.0, 1.0, 0.2) == fg.fog_exp2(d, 0.2)


modes = st.sampled_from([fg.FOG_LINEAR, fg.FOG_EXP, fg.FOG_EXP2])
distance = st.floats(0.0, 1e6, allow_nan=False)


@given(mode=modes, d0=distance, d1=distance, front=st.floats(-100, 100), span=st.floats(1e-6, 1e3),
       density=st.floats(0.0, 10.0))
def test_fog_factor_is_in_0_1_and_non_increasing_in_distance(mode, d0, d1, front, span, density):
    lo, hi = min(d0, d1), max(d0, d1)
    f_lo = fg.fog_factor(lo, mode, front, front + span, density)
    f_hi = fg.fog_factor(hi, mode, front, front + span, density)
    assert 0.0 <= f_hi <= f_lo <= 1.0
    # The NumPy body on arrays gives the same numbers.
    arr = py_factor(np.array([lo, hi]), mode, front, front + span, density)
    np.testing.assert_allclose(arr, [f_lo, f_hi], rtol=1e-15, atol=0)


def test_blend_endpoints():
    assert fg.fog_blend(0.3, 1.0, 0.9) == 0.3  # f = 1: the colour
    assert fg.fog_blend(0.3, 0.0, 0.9) == 0.9  # f = 0: the fog colour
    assert math.isclose(fg.fog_blend(0.2, 0.25, 1.0), 0.8, rel_tol=1e-15)


def test_eye_distance_is_radial():
    assert fg.eye_distance(3.0, 0.0, -4.0) == 5.0


# -- application in the lighting equation ------------------------------------------

M = Material(name="m", model="blinn-phong", ambient=(0.2, 0.3, 0.4), diffuse=(0.5, 0.5, 0.5),
             specular=(0.4, 0.4, 0.4), shininess=10, emission=(0.05, 0.0, 0.0))
LIGHT = Light(type="point", position=(1.0, 1.0, 0.0), ambient=(0.1, 0.1, 0.1))
P, NRM = (0.3, -0.2, -6.0), (0.1, 0.2, 1.0)
D = math.sqrt(0.3**2 + 0.2**2 + 6.0**2)


def test_blend_fog_is_opengl_f_c_plus_one_minus_f_fog_color():
    clear = shade(P, NRM, M, [LIGHT], None, ambient=(0.2, 0.2, 0.2))
    fog = Fog(mode="exp", density=0.1, color=(0.6, 0.7, 0.8))
    f = math.exp(-0.1 * D)
    np.testing.assert_allclose(shade(P, NRM, M, [LIGHT], fog, ambient=(0.2, 0.2, 0.2)),
                               f * clear + (1 - f) * np.array(fog.color), rtol=1e-13)
    # Beyond `back`: exactly the fog colour; before `front`: exactly unfogged.
    beyond = Fog(mode="linear", front=1.0, back=5.0, color=(0.6, 0.7, 0.8))
    np.testing.assert_array_equal(shade(P, NRM, M, [LIGHT], beyond, ambient=(0.2, 0.2, 0.2)), [0.6, 0.7, 0.8])
    before = Fog(mode="linear", front=7.0, back=9.0, color=(0.6, 0.7, 0.8))
    np.testing.assert_array_equal(shade(P, NRM, M, [LIGHT], before, ambient=(0.2, 0.2, 0.2)), clear)


def test_cue_scales_only_the_diffuse_and_specular_terms():
    """Seed 000: depth cueing is "applied to diffuse and specular terms only";
    emission, global ambient and the lights' ambient terms stay."""
    ga = (0.2, 0.2, 0.2)
    unlit_part = shade(P, NRM, M, [Light(type="point", position=(1.0, 1.0, 0.0), ambient=(0.1, 0.1, 0.1),
                                         diffuse=(0, 0, 0), specular=(0, 0, 0))], None, ambient=ga)
    clear = shade(P, NRM, M, [LIGHT], None, ambient=ga)
    for mode, f in (("exp", math.exp(-0.05 * D)), ("exp2", math.exp(-((0.05 * D) ** 2)))):
        cued = shade(P, NRM, M, [LIGHT], Fog(mode=mode, density=0.05, apply="cue"), ambient=ga)
        np.testing.assert_allclose(cued, unlit_part + f * (clear - unlit_part), rtol=1e-12)
    # Fully cued (beyond back): only emission and ambient remain.
    gone = shade(P, NRM, M, [LIGHT], Fog(mode="linear", front=0.0, back=1.0, apply="cue"), ambient=ga)
    np.testing.assert_allclose(gone, unlit_part, rtol=1e-13)


def test_unlit_materials_are_fogged_by_blend_and_untouched_by_cue():
    m = Material(name="u", model="unlit", diffuse=(0.2, 0.4, 0.6))
    blend = Fog(mode="linear", front=0.0, back=2.0 * D, color=(1.0, 1.0, 1.0))
    np.testing.assert_allclose(shade(P, NRM, m, [], blend), 0.5 * np.array([0.2, 0.4, 0.6]) + 0.5, rtol=1e-13)
    np.testing.assert_array_equal(shade(P, NRM, m, [], Fog(mode="exp", apply="cue")), [0.2, 0.4, 0.6])


def test_no_fog_table_packs_no_fog():
    assert environment_table(None, None)[E_FOG_MODE] == fg.FOG_NONE
    assert environment_table(None, Fog())[E_FOG_MODE] == fg.FOG_EXP  # OpenGL's default mode


def test_opengl_defaults():
    """GL_FOG_MODE GL_EXP, GL_FOG_DENSITY 1, GL_FOG_START 0, GL_FOG_END 1, GL_FOG_COLOR black."""
    f = Fog()
    assert (f.mode, f.density, f.front, f.back, f.color, f.apply) == ("exp", 1.0, 0.0, 1.0, (0.0, 0.0, 0.0), "blend")
    assert rz.scene_from_dict({}).fog is None


# -- rendering -----------------------------------------------------------------------

def fog_scene(fog, shading="phong", **render):
    d = {
        "render": {"width": 48, "height": 32, "background": [0.6, 0.7, 0.8], "shading": shading, **render},
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0]},
        "lights": [{"type": "directional", "direction": [-0.3, -0.5, -1]}],
        "materials": {"red": {"model": "blinn-phong", "diffuse": [0.8, 0.1, 0.1], "specular": [1, 1, 1], "shininess": 30}},
        "objects": [{"mesh": "sphere", "subdivisions": 3, "material": "red"},
                    {"mesh": "plane", "size": 30, "divisions": 8, "transform": {"translate": [0, -1, -10], "rotate": [90, 0, 0]}}],
    }
    if fog is not None:
        d["fog"] = fog
    return rz.scene_from_dict(d)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_far_surfaces_take_the_fog_colour_and_the_background_stays(shading):
    fog = {"mode": "linear", "front": 3.0, "back": 6.5, "color": [0.6, 0.7, 0.8]}
    clear = rz.render(fog_scene(None, shading))
    fogged = rz.render(fog_scene(fog, shading))
    np.testing.assert_array_equal(clear.face, fogged.face)
    empty = clear.face < 0
    np.testing.assert_array_equal(fogged.rgb[empty], clear.rgb[empty])  # the background is not fogged
    wall = np.isin(clear.face, np.unique(clear.face[0]))  # the far wall fills the top row
    wall &= ~empty
    np.testing.assert_allclose(fogged.rgb[wall], np.broadcast_to([0.6, 0.7, 0.8], fogged.rgb[wall].shape), rtol=1e-14)
    # The sphere (d ~ 4..5) is part-way: strictly between its own colour and the fog's.
    centre = fogged.rgb[16, 24]
    assert not np.allclose(centre, clear.rgb[16, 24]) and not np.allclose(centre, [0.6, 0.7, 0.8])


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("fog", [{"mode": "exp2", "density": 0.15, "color": [0.5, 0.5, 0.5]},
                                 {"mode": "linear", "front": 2.0, "back": 12.0, "apply": "cue"}])
def test_fog_backends_and_visibility_paths_agree(shading, fog):
    s = fog_scene(fog, shading, viewer="infinite")
    a = rz.render(s, backend="numba")
    b = rz.render(s, backend="numpy")
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-12, atol=1e-14)
    c = rz.render(s, visibility="scanline")
    np.testing.assert_array_equal(a.rgb, c.rgb)


def test_phong_shading_fogs_per_pixel_and_gouraud_per_vertex():
    """A single big triangle far from the eye: per-pixel fog varies inside it;
    per-vertex fog is the interpolation of its corners' fogged colours."""
    d = {
        "render": {"width": 40, "height": 40, "background": [0, 0, 0]},
        "camera": {"projection": "orthographic", "position": [0, 0, 0.5], "look_at": [0, 0, 0], "height": 2.0},
        "ambient": {"color": [0, 0, 0]},
        "materials": {"u": {"model": "unlit", "diffuse": [1, 1, 1]}},
        "objects": [{"mesh": {"positions": [[-3, -3, -1], [3, -3, -1], [0, 3, -1]], "faces": [[0, 1, 2]]}, "material": "u"}],
        "fog": {"mode": "exp2", "density": 0.5},
    }
    s = rz.scene_from_dict(d)
    phong = rz.render(s, shading="phong").rgb[..., 0]
    gouraud = rz.render(s, shading="gouraud").rgb[..., 0]
    # Per pixel: the centre pixel (d ~ 1.5) is brighter than per-vertex (corners d ~ 4.4).
    assert phong[20, 20] > gouraud[20, 20] + 0.1
    corner = math.exp(-((0.5 * math.sqrt(3**2 + 3**2 + 1.5**2)) ** 2))
    top = math.exp(-((0.5 * math.sqrt(3**2 + 1.5**2)) ** 2))
    assert gouraud.min() >= min(corner, top) - 1e-12 and gouraud.max() <= max(corner, top) + 1e-12


# -- scene keys --------------------------------------------------------------------------


def errors(d):
    with pytest.raises(SceneError) as info:
        rz.scene_from_dict(d, source="f.toml")
    return info.value.errors


def test_fog_keys_are_validated_in_the_projects_style():
    assert errors({"fog": {"mode": "linera"}}) == [
        "f.toml: fog.mode: expected one of 'linear', 'exp', 'exp2', got 'linera'; did you mean 'linear'?"
    ]
    assert errors({"fog": {"start": 1}}) == ["f.toml: fog.start: unknown key; did you mean 'front'? (OpenGL's GL_FOG_START)"]
    assert errors({"fog": {"dense": 1}}) == ["f.toml: fog.dense: unknown key; did you mean 'density'?"]
    assert errors({"fog": {"mode": "linear", "front": 5}}) == ["f.toml: fog.front: expected a number < back (1.0), got 5"]
    assert errors({"fog": {"mode": "linear", "front": 5, "back": 5}}) == ["f.toml: fog.back: expected a number > front (5.0), got 5"]
    assert errors({"fog": {"mode": "exp", "back": 5}}) == [
        "f.toml: fog.back: only used with mode = 'linear'; expected no back, got mode = 'exp'"
    ]
    assert errors({"fog": {"mode": "linear", "density": 2}}) == [
        "f.toml: fog.density: only used with mode = 'exp' or 'exp2'; expected no density, got mode = 'linear'"
    ]
    assert errors({"fog": {"density": -1}}) == ["f.toml: fog.density: expected a number >= 0, got -1"]
    assert errors({"fog": {"apply": "cue", "color": [1, 1, 1]}}) == [
        "f.toml: fog.color: only used with apply = 'blend'; expected no color, got apply = 'cue'"
    ]
    assert errors({"fog": {"color": [1, 1]}}) == ["f.toml: fog.color: expected 3 numbers >= 0, got 2"]
    assert errors({"fog": "thick"}) == [
        "f.toml: fog: expected a table such as {mode = 'linear', front = 5, back = 20, color = [0.5, 0.5, 0.5]}, "
        "got the string 'thick'"
    ]
    assert errors({"fgo": {}}) == ["f.toml: fgo: unknown key; did you mean 'fog'?"]


def test_fog_keys_reach_the_scene():
    s = rz.scene_from_dict({"fog": {"mode": "linear", "front": 2, "back": 30, "color": [0.5, 0.6, 0.7]}})
    assert s.fog == Fog(mode="linear", front=2.0, back=30.0, color=(0.5, 0.6, 0.7))
    assert rz.scene_from_dict({"fog": {"mode": "exp2", "density": 0.2, "apply": "cue"}}).fog == Fog(
        mode="exp2", density=0.2, apply="cue"
    )
