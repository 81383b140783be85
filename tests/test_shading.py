"""The lighting equation against closed forms, guards and both backends."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rasterizer.jit import python_function
from rasterizer.scene.schema import Light, Material
from rasterizer.shading import models as md
from rasterizer.shading.illumination import shade_point
from rasterizer.shading.tables import light_table, material_table

EYE = np.eye(4)
py_shade = python_function(shade_point)


def shade(p, n, material, lights, ambient=(0.0, 0.0, 0.0), jitted=True):
    mats = material_table([material])
    table = light_table(tuple(lights), EYE)
    fn = shade_point if jitted else py_shade
    return np.array(fn(*p, *n, mats, 0, table, *ambient))


WHITE_POINT = Light(type="point", position=(0.0, 0.0, 0.0))


def test_lambert_closed_form():
    """A point light at the eye, a surface at distance 2 tilted 60 degrees:
    kd Id cos(60) with no attenuation."""
    m = Material(name="m", model="lambert", ambient=(0, 0, 0), diffuse=(0.5, 0.5, 0.5))
    n = (0.0, math.sin(math.radians(60)), math.cos(math.radians(60)))
    rgb = shade((0.0, 0.0, -2.0), n, m, [WHITE_POINT])
    np.testing.assert_allclose(rgb, 0.5 * 0.5, rtol=1e-12)


def test_global_ambient_and_emission_add():
    m = Material(name="m", model="blinn-phong", ambient=(0.2, 0.4, 0.6), diffuse=(0, 0, 0), emission=(0.1, 0, 0))
    rgb = shade((0.0, 0.0, -1.0), (0.0, 0.0, 1.0), m, [], ambient=(0.5, 0.5, 0.5))
    np.testing.assert_allclose(rgb, [0.1 + 0.1, 0.2, 0.3], rtol=1e-12)


def test_unlit_is_diffuse_plus_emission():
    m = Material(name="m", model="unlit", diffuse=(0.25, 0.5, 0.75), emission=(0.1, 0.1, 0.1))
    rgb = shade((0.0, 0.0, -1.0), (1.0, 0.0, 0.0), m, [WHITE_POINT], ambient=(1, 1, 1))
    np.testing.assert_allclose(rgb, [0.35, 0.6, 0.85], rtol=1e-12)


def test_phong_and_blinn_peak_at_the_mirror_direction():
    """Light and eye both along the normal: R = V and H = N, so both lobes are 1."""
    for model in ("phong", "blinn-phong"):
        m = Material(name="m", model=model, ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=50)
        rgb = shade((0.0, 0.0, -3.0), (0.0, 0.0, 1.0), m, [WHITE_POINT])
        np.testing.assert_allclose(rgb, 1.0, rtol=1e-12)


def test_phong_lobe_closed_form_off_peak():
    """Light along the normal, viewer 30 degrees off it: (R.V)^n = cos(30)^n;
    Blinn-Phong's halfway vector sits at 15 degrees: cos(15)^n."""
    n_exp = 10.0
    view = np.array([0.0, math.sin(math.radians(30)), math.cos(math.radians(30))])
    args = (0.0, 0.0, 1.0, 0.0, 0.0, 1.0, *view, 1.0, n_exp)
    assert math.isclose(md.phong_specular(*args), math.cos(math.radians(30)) ** n_exp, rel_tol=1e-12)
    assert math.isclose(md.blinn_phong_specular(*args), math.cos(math.radians(15)) ** n_exp, rel_tol=1e-12)


def test_attenuation_closed_form():
    """OpenGL attenuation 1 / (1 + 0.1 d + 0.01 d^2) is 1/3 at d = 10."""
    m = Material(name="m", model="lambert", ambient=(0, 0, 0), diffuse=(1, 1, 1))
    light = Light(type="point", position=(0.0, 0.0, 0.0), attenuation=(1.0, 0.1, 0.01))
    rgb = shade((0.0, 0.0, -10.0), (0.0, 0.0, 1.0), m, [light])
    np.testing.assert_allclose(rgb, 1.0 / 3.0, rtol=1e-12)


def test_directional_light_ignores_distance():
    m = Material(name="m", model="lambert", ambient=(0, 0, 0), diffuse=(1, 1, 1))
    light = Light(type="directional", direction=(0.0, 0.0, -1.0), attenuation=(1.0, 1.0, 1.0))
    for z in (-1.0, -100.0):
        np.testing.assert_allclose(shade((0.0, 0.0, z), (0.0, 0.0, 1.0), m, [light]), 1.0, rtol=1e-12)


def test_spot_factor_is_zero_outside_the_cone_and_cos_power_inside():
    m = Material(name="m", model="lambert", ambient=(0, 0, 0), diffuse=(1, 1, 1))
    spot = Light(type="spot", position=(0.0, 0.0, 0.0), direction=(0.0, 0.0, -1.0), cutoff=20.0, exponent=4.0)
    angle = math.radians(10)
    p = (math.sin(angle) * 5, 0.0, -math.cos(angle) * 5)
    n = (-p[0] / 5, 0.0, -p[2] / 5)  # facing the light
    np.testing.assert_allclose(shade(p, n, m, [spot]), math.cos(angle) ** 4, rtol=1e-12)
    angle = math.radians(25)
    p = (math.sin(angle) * 5, 0.0, -math.cos(angle) * 5)
    n = (-p[0] / 5, 0.0, -p[2] / 5)
    np.testing.assert_array_equal(shade(p, n, m, [spot]), 0.0)


def test_no_specular_on_the_unlit_side():
    m = Material(name="m", model="phong", ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=0.0)
    light = Light(type="directional", direction=(0.0, 0.0, 1.0))  # from behind the surface
    np.testing.assert_array_equal(shade((0.0, 0.0, -1.0), (0.0, 0.0, 1.0), m, [light]), 0.0)


def test_light_sums_are_linear_before_clamping():
    m = Material(name="m", model="blinn-phong", specular=(1, 1, 1), shininess=20)
    a = Light(type="point", position=(1.0, 2.0, 0.0), diffuse=(3.0, 1.0, 0.5), specular=(2.0, 2.0, 2.0))
    b = Light(type="directional", direction=(0.3, -1.0, -0.2), ambient=(0.1, 0.1, 0.1))
    p, n = (0.2, -0.1, -3.0), (0.1, 0.3, 0.9)
    both = shade(p, n, m, [a, b])
    base = shade(p, n, m, [], ambient=(0.2, 0.2, 0.2))
    sep = shade(p, n, m, [a], ambient=(0.2, 0.2, 0.2)) + shade(p, n, m, [b], ambient=(0.2, 0.2, 0.2)) - base
    np.testing.assert_allclose(shade(p, n, m, [a, b], ambient=(0.2, 0.2, 0.2)), sep, rtol=1e-12)
    assert (both > 1).any()  # really beyond the display range: nothing clamped here


def test_schlick_endpoints():
    assert md.schlick_weight(1.0) == 0.0  # F = F0 at normal incidence
    assert md.schlick_weight(0.0) == 1.0  # F = 1 at grazing


finite = st.floats(-1e6, 1e6, allow_nan=False)
vec = st.tuples(finite, finite, finite)
special_vec = st.sampled_from([(0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1e-300, 0.0, 0.0)])


@pytest.mark.parametrize("model", ["lambert", "phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized", "cook-torrance"])
@given(
    p=st.one_of(vec, special_vec),
    n=st.one_of(vec, special_vec),
    light_pos=st.one_of(vec, special_vec),
    shininess=st.one_of(st.sampled_from([0.0, 1e-9, 1.0, 1e6, 1e300]), st.floats(0, 1e4)),
    att=st.sampled_from([(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)]),
)
def test_shading_is_finite_for_every_input(model, p, n, light_pos, shininess, att):
    """Zero normals, a light at the surface (d = 0), L = -V, grazing and huge
    shininess: never NaN or inf, and never negative."""
    m = Material(name="m", model=model, specular=(1, 1, 1), shininess=shininess)
    lights = [
        Light(type="point", position=light_pos, attenuation=att),
        Light(type="spot", position=light_pos, direction=(0.0, 0.0, -1.0), cutoff=30.0, exponent=2.0),
        Light(type="directional", direction=(0.0, 0.0, 1.0)),
    ]
    rgb = shade(p, n, m, lights, ambient=(0.1, 0.1, 0.1))
    assert np.isfinite(rgb).all()
    assert (rgb >= 0).all()
    # Numba's pow and NumPy's may differ in the last bit; nothing more.
    np.testing.assert_allclose(rgb, shade(p, n, m, lights, ambient=(0.1, 0.1, 0.1), jitted=False), rtol=1e-12, atol=0)


def test_numpy_body_runs_on_arrays_and_matches_scalars():
    rng = np.random.default_rng(1)
    p = rng.normal(size=(50, 3)) - [0, 0, 4]
    n = rng.normal(size=(50, 3))
    m = Material(name="m", model="blinn-phong", specular=(1, 1, 1), shininess=30)
    mats = material_table([m])
    lights = light_table((Light(type="point", position=(1.0, 1.0, 1.0)),), EYE)
    arr = np.stack(py_shade(*p.T, *n.T, mats, 0, lights, 0.1, 0.1, 0.1), axis=1)
    one = np.array([shade_point(*p[i], *n[i], mats, 0, lights, 0.1, 0.1, 0.1) for i in range(50)])
    np.testing.assert_allclose(arr, one, rtol=1e-13, atol=0)


def test_shade_point_is_illuminate_with_opengl_defaults():
    """`shade_point` (local viewer, no fog) is `illuminate` with the default
    environment row, bit for bit, on both bodies."""
    from rasterizer.shading.illumination import illuminate
    from rasterizer.shading.tables import environment_table

    rng = np.random.default_rng(5)
    mats = material_table([Material(name="m", model="cook-torrance", specular=(1, 0.7, 0.3), shininess=40)])
    lights = light_table((Light(type="point", position=(1.0, 2.0, 0.5), attenuation=(1.0, 0.1, 0.01)),), EYE)
    env = environment_table()
    p = rng.normal(size=(20, 3)) - [0, 0, 4]
    n = rng.normal(size=(20, 3))
    for i in range(20):
        a = shade_point(*p[i], *n[i], mats, 0, lights, 0.1, 0.1, 0.1)
        b = illuminate(*p[i], *n[i], mats, 0, lights, 0.1, 0.1, 0.1, env)
        assert a == b
    arr = np.stack(python_function(illuminate)(*p.T, *n.T, mats, 0, lights, 0.1, 0.1, 0.1, env), axis=1)
    np.testing.assert_allclose(arr, np.stack(py_shade(*p.T, *n.T, mats, 0, lights, 0.1, 0.1, 0.1), axis=1), rtol=0, atol=0)


def test_opengl_lighting_defaults():
    """glLight (GL_LIGHT0: white diffuse and specular, no ambient, no attenuation,
    no cone), glMaterial and glLightModel defaults."""
    from rasterizer.scene.schema import RenderSettings, Scene

    light = Light(type="point", position=(0.0, 0.0, 0.0))
    assert (light.ambient, light.diffuse, light.specular) == ((0, 0, 0), (1, 1, 1), (1, 1, 1))
    assert light.attenuation == (1.0, 0.0, 0.0) and light.cutoff == 180.0 and light.exponent == 0.0
    m = Material(name="m")
    assert (m.ambient, m.diffuse, m.specular, m.shininess, m.emission) == ((0.2,) * 3, (0.8,) * 3, (0,) * 3, 0.0, (0,) * 3)
    assert Scene().ambient == (0.2, 0.2, 0.2)  # GL_LIGHT_MODEL_AMBIENT
    assert RenderSettings().two_sided is False  # GL_LIGHT_MODEL_TWO_SIDE
    # A spot with cutoff 180 is a point light whatever its direction (GL_SPOT_CUTOFF 180).
    lam = Material(name="l", model="lambert", ambient=(0, 0, 0), diffuse=(1, 1, 1))
    spot = Light(type="spot", position=(0.0, 0.0, 0.0), direction=(0.0, 0.0, 1.0), exponent=0.0)
    np.testing.assert_allclose(shade((0.0, 0.0, -2.0), (0.0, 0.0, 1.0), lam, [spot]), shade((0.0, 0.0, -2.0), (0.0, 0.0, 1.0), lam, [light]), rtol=0)


def test_a_spot_without_a_cone_has_no_falloff():
    """OpenGL: spot factor 1 when GL_SPOT_CUTOFF is 180, whatever GL_SPOT_EXPONENT."""
    lam = Material(name="l", model="lambert", ambient=(0, 0, 0), diffuse=(1, 1, 1))
    point = Light(type="point", position=(0.0, 0.0, 0.0))
    p = (1.5, 0.0, -2.0)
    n = (-0.6, 0.0, 0.8)
    for direction in ((0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)):
        spot = Light(type="spot", position=(0.0, 0.0, 0.0), direction=direction, exponent=8.0)
        np.testing.assert_array_equal(shade(p, n, lam, [spot]), shade(p, n, lam, [point]))


def test_smooth_spot_cone_ramps_from_inner_to_outer():
    """Full Warn factor inside inner_cutoff, 0 at the cutoff, smoothstep between."""
    m = Material(name="m", model="lambert", ambient=(0, 0, 0), diffuse=(1, 1, 1))
    spot = Light(type="spot", position=(0.0, 0.0, 0.0), direction=(0.0, 0.0, -1.0), cutoff=30.0, exponent=0.0,
                 inner_cutoff=10.0)
    values = []
    for deg in (5.0, 10.0, 15.0, 20.0, 25.0, 30.5):
        a = math.radians(deg)
        p = (math.sin(a) * 5, 0.0, -math.cos(a) * 5)
        n = (-p[0] / 5, 0.0, -p[2] / 5)
        values.append(float(shade(p, n, m, [spot])[0]))
    assert values[0] == pytest.approx(1.0) and values[1] == pytest.approx(1.0)
    assert values[-1] == 0.0
    assert values[1] > values[2] > values[3] > values[4] > 0
    c_in, c_out = math.cos(math.radians(10)), math.cos(math.radians(30))
    t = (math.cos(math.radians(20)) - c_out) / (c_in - c_out)
    assert values[3] == pytest.approx(t * t * (3 - 2 * t), rel=1e-12)
