"""Reflection models against closed forms, reciprocity, energy and the shading path.

The BRDF-value functions of `shading.models` are the oracle for the lobes
the lighting equation uses (radiance = pi f L cos(theta_i)); quadratures
over the hemisphere check normalization and directional albedo.
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.jit import python_function
from rasterizer.scene.errors import SceneError
from rasterizer.scene.schema import Fog, Light, Material, RenderSettings
from rasterizer.shading import models as md
from rasterizer.shading.illumination import illuminate
from rasterizer.shading.tables import environment_table, light_table, material_table

EYE = np.eye(4)
py_illuminate = python_function(illuminate)
# The NumPy-path bodies, so the quadratures run vectorized.
phong_brdf = python_function(md.phong_normalized_brdf)
blinn_brdf = python_function(md.blinn_phong_normalized_brdf)
ct_brdf = python_function(md.cook_torrance_brdf)
ggx_d = python_function(md.ggx_d)
beckmann_d = python_function(md.beckmann_d)
ggx_g1 = python_function(md.ggx_g1)
beckmann_g1 = python_function(md.beckmann_g1)
ggx_lobe = python_function(md.ggx_smith_lobe)
beckmann_lobe = python_function(md.beckmann_smith_lobe)

N = np.array([0.0, 0.0, 1.0])


def shade(p, n, material, lights, ambient=(0.0, 0.0, 0.0), settings=None, fog=None, jitted=True):
    mats = material_table([material])
    table = light_table(tuple(lights), EYE)
    env = environment_table(settings, fog)
    fn = illuminate if jitted else py_illuminate
    return np.array(fn(*p, *n, mats, 0, table, *ambient, env))


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def hemisphere_directions(rng, count):
    """Random unit vectors with z > 0.05 (strictly above the horizon)."""
    v = unit(rng.normal(size=(count, 3)))
    v[:, 2] = np.abs(v[:, 2])
    return unit(v[v[:, 2] > 0.05])


# -- closed forms -------------------------------------------------------------


def test_schlick_fresnel_is_f0_at_normal_incidence_and_one_at_grazing():
    for f0 in (0.0, 0.04, 0.5, 0.95, 1.0):
        assert md.schlick_fresnel(f0, 1.0) == f0
        assert md.schlick_fresnel(f0, 0.0) == 1.0
        assert math.isclose(md.schlick_fresnel(f0, 0.5), f0 + (1 - f0) * 0.5**5, rel_tol=1e-15)


def test_specular_weight_w_theta_endpoints():
    """Seed 003's W(theta) by Schlick with F0 = ks: ks along N, 1 at grazing."""
    assert md.specular_weight_fresnel(0.3, 1.0) == 0.3
    assert md.specular_weight_fresnel(0.3, 0.0) == 1.0
    assert md.specular_weight_fresnel(0.3, -0.5) == 1.0  # clamped below the horizon


@pytest.mark.parametrize("alpha", [0.05, 0.3, 1.0])
def test_distribution_peaks_are_one_over_pi_alpha_squared(alpha):
    assert math.isclose(md.ggx_d(1.0, alpha), 1.0 / (math.pi * alpha**2), rel_tol=1e-13)
    assert math.isclose(md.beckmann_d(1.0, alpha), 1.0 / (math.pi * alpha**2), rel_tol=1e-13)
    # Beckmann at theta_h = 30 degrees: exp(-tan^2 / a^2) / (pi a^2 cos^4).
    c = math.cos(math.radians(30))
    want = math.exp(-math.tan(math.radians(30)) ** 2 / alpha**2) / (math.pi * alpha**2 * c**4)
    assert math.isclose(md.beckmann_d(c, alpha), want, rel_tol=1e-12)
    # GGX, the same angle: a^2 / (pi (c^2 (a^2 - 1) + 1)^2).
    want = alpha**2 / (math.pi * (c * c * (alpha**2 - 1) + 1) ** 2)
    assert math.isclose(md.ggx_d(c, alpha), want, rel_tol=1e-12)


def test_ggx_g1_is_smiths_closed_form():
    """G1 = 2 / (1 + sqrt(1 + a^2 tan^2 theta)) (Walter et al. 2007, eq. 34)."""
    for alpha in (0.1, 0.5, 1.0):
        for deg in (0.0, 20.0, 60.0, 85.0):
            c = math.cos(math.radians(deg))
            want = 2.0 / (1.0 + math.sqrt(1.0 + alpha**2 * math.tan(math.radians(deg)) ** 2))
            assert math.isclose(md.ggx_g1(c, alpha), want, rel_tol=1e-12)
    assert md.ggx_g1(0.0, 0.5) == 0.0


def test_beckmann_g1_matches_the_erf_form_within_walters_bound():
    """Walter's rational G1 against 1 / (1 + Lambda), Lambda from erf: within 0.35%."""
    for alpha in (0.05, 0.2, 0.5, 1.0):
        for c in np.linspace(0.02, 0.999, 80):
            b = c / (alpha * math.sqrt(1 - c * c))
            lam = (math.erf(b) - 1.0) / 2.0 + math.exp(-b * b) / (2.0 * b * math.sqrt(math.pi))
            exact = 1.0 / (1.0 + lam)
            assert abs(md.beckmann_g1(c, alpha) - exact) <= 0.0035 * exact + 1e-12
    assert md.beckmann_g1(0.0, 0.3) == 0.0
    assert md.beckmann_g1(1.0, 0.3) == 1.0


@pytest.mark.parametrize("dist, d_fn", [("ggx", ggx_d), ("beckmann", beckmann_d)])
@pytest.mark.parametrize("alpha", [0.01, 0.05, 0.2, 0.5, 1.0])
def test_distributions_integrate_to_one_over_projected_solid_angle(dist, d_fn, alpha):
    """Integral of D(h) cos(theta_h) dw_h over the hemisphere = 1, by quadrature in
    x = 1 - cos^2(theta_h) (dw cos = pi dx for an isotropic D), log-spaced
    toward the peak at x = 0."""
    x = np.concatenate([[0.0], np.geomspace(1e-14, 1.0, 40001)])
    integrand = d_fn(np.sqrt(1.0 - x), alpha) * np.pi
    total = np.trapezoid(integrand, x)
    assert abs(total - 1.0) < 1e-4, total


# -- BRDFs: reciprocity, consistency with the lighting lobes --------------------


def test_helmholtz_reciprocity_of_the_normalized_models_and_cook_torrance():
    rng = np.random.default_rng(7)
    light = hemisphere_directions(rng, 400)
    view = hemisphere_directions(rng, 400)[: len(light)]
    light = light[: len(view)]
    n = np.broadcast_to(N, light.shape)
    args_lv = (*n.T, *light.T, *view.T)
    args_vl = (*n.T, *view.T, *light.T)
    for shininess in (1.0, 10.0, 100.0, 1000.0):
        np.testing.assert_allclose(phong_brdf(*args_lv, 0.8, shininess), phong_brdf(*args_vl, 0.8, shininess), rtol=1e-12, atol=0)
        np.testing.assert_allclose(blinn_brdf(*args_lv, 0.8, shininess), blinn_brdf(*args_vl, 0.8, shininess), rtol=1e-12, atol=0)
    for dist in (md.GGX, md.BECKMANN):
        for alpha in (0.1, 0.4, 1.0):
            a = ct_brdf(*args_lv, 0.04, alpha, dist)
            b = ct_brdf(*args_vl, 0.04, alpha, dist)
            assert np.isfinite(a).all() and (a >= 0).all()
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=0)
    # The scalar (Numba) bodies agree too.
    l, v = light[0], view[0]
    assert math.isclose(md.cook_torrance_brdf(*N, *l, *v, 0.5, 0.3, md.BECKMANN),
                        md.cook_torrance_brdf(*N, *v, *l, 0.5, 0.3, md.BECKMANN), rel_tol=1e-12)


def test_reciprocity_breaks_only_for_the_light_dependent_fresnel_weight():
    """W(theta) depends on N.L alone: f W(L) != f W(V) in general (documented)."""
    l, v = unit([0.6, 0.0, 0.8]), unit([-0.1, 0.2, 0.97])
    w_l = md.specular_weight_fresnel(0.2, float(N @ l))
    w_v = md.specular_weight_fresnel(0.2, float(N @ v))
    assert not math.isclose(w_l, w_v)


@pytest.mark.parametrize(
    "model, distribution",
    [("lambert", "ggx"), ("phong-normalized", "ggx"), ("blinn-phong-normalized", "ggx"),
     ("cook-torrance", "ggx"), ("cook-torrance", "beckmann")],
)
def test_lighting_is_pi_f_cos_theta(model, distribution):
    """With a directional light and an infinite viewer, the lighting equation's
    radiance is pi f(L, V) (N.L) Is, f the model's BRDF function."""
    rng = np.random.default_rng(3)
    checked = 0
    view = np.array([0.0, 0.0, 1.0])
    settings = RenderSettings(viewer="infinite")
    for _ in range(40):
        n = hemisphere_directions(rng, 8)[0]
        l = hemisphere_directions(rng, 8)[0]
        if n @ l <= 0.05 or n @ view <= 0.05:
            continue
        kd, ks, shininess, alpha = 0.3, 0.6, 30.0, 0.35
        if model == "lambert":
            m = Material(name="m", model=model, ambient=(0, 0, 0), diffuse=(kd,) * 3)
            f = kd / math.pi
        elif model == "cook-torrance":
            m = Material(name="m", model=model, ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(ks,) * 3,
                         roughness=alpha, distribution=distribution)
            f = md.cook_torrance_brdf(*n, *l, *view, ks, alpha, md.DISTRIBUTION_TAGS[distribution])
        else:
            m = Material(name="m", model=model, ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(ks,) * 3,
                         shininess=shininess)
            brdf = md.phong_normalized_brdf if model == "phong-normalized" else md.blinn_phong_normalized_brdf
            f = brdf(*n, *l, *view, ks, shininess)
        light = Light(type="directional", direction=tuple(-l))
        rgb = shade((0.3, -0.2, -4.0), n, m, [light], settings=settings)
        np.testing.assert_allclose(rgb, math.pi * f * float(n @ l), rtol=1e-12)
        checked += 1
    assert checked >= 10


def test_cook_torrance_lobes_are_pi_brdf_cos_without_fresnel():
    rng = np.random.default_rng(11)
    l = hemisphere_directions(rng, 300)
    v = hemisphere_directions(rng, 300)[: len(l)]
    l = l[: len(v)]
    h = unit(l + v)
    nl, nv, nh = l[:, 2], v[:, 2], h[:, 2]
    n = np.broadcast_to(N, l.shape)
    for dist, lobe in ((md.GGX, ggx_lobe), (md.BECKMANN, beckmann_lobe)):
        for alpha in (0.05, 0.3, 0.9):
            f = ct_brdf(*n.T, *l.T, *v.T, 1.0, alpha, dist)  # F0 = 1: F == 1
            np.testing.assert_allclose(lobe(nl, nv, nh, alpha), np.pi * f * nl, rtol=1e-12)


# -- energy: directional albedo by quadrature -----------------------------------

K = 200  # quadrature points per axis (error < 1e-4 for these lobes)


def _lobe_grid(n):
    """Midpoint grid in (s, phi) with s = u^(n+1), u the cosine to the lobe axis:
    the lobe's u^n is absorbed by the substitution, so sharp lobes integrate as
    well as broad ones. Returns u, sin, phi and the (s, phi) cell area."""
    s = (np.arange(K) + 0.5) / K
    phi = (np.arange(2 * K) + 0.5) / (2 * K) * 2 * np.pi
    s, phi = np.meshgrid(s, phi, indexing="ij")
    u = s ** (1.0 / (n + 1.0))
    return u, np.sqrt(np.maximum(1.0 - u * u, 0.0)), phi, (1.0 / K) * (np.pi / K)


def phong_albedo(n, theta):
    """R(w_i) = integral of f(w_i, w_o) cos(theta_o) dw_o for normalized Phong, ks = 1."""
    wi = np.array([math.sin(theta), 0.0, math.cos(theta)])
    r = np.array([-wi[0], 0.0, wi[2]])
    t1, t2 = np.array([r[2], 0.0, -r[0]]), np.array([0.0, 1.0, 0.0])
    u, sin, phi, cell = _lobe_grid(n)
    wo = u[..., None] * r + sin[..., None] * (np.cos(phi)[..., None] * t1 + np.sin(phi)[..., None] * t2)
    f = phong_brdf(0.0, 0.0, 1.0, *wi, wo[..., 0], wo[..., 1], wo[..., 2], 1.0, n)
    # dw = du dphi = ds dphi / ((n + 1) u^n)
    return float(np.sum(f * np.maximum(wo[..., 2], 0.0) / ((n + 1.0) * u**n)) * cell)


def blinn_albedo(n, theta):
    """The same for normalized Blinn-Phong, integrating over H: dw_o = 4 (w_i.H) dw_H."""
    wi = np.array([math.sin(theta), 0.0, math.cos(theta)])
    u, sin, phi, cell = _lobe_grid(n)
    h = np.stack([sin * np.cos(phi), sin * np.sin(phi), u], axis=-1)
    ih = h @ wi
    wo = 2.0 * ih[..., None] * h - wi
    f = blinn_brdf(0.0, 0.0, 1.0, *wi, wo[..., 0], wo[..., 1], wo[..., 2], 1.0, n)
    jacobian = 4.0 * np.maximum(ih, 0.0)
    return float(np.sum(f * np.maximum(wo[..., 2], 0.0) * jacobian / ((n + 1.0) * u**n)) * cell)


EXPONENTS = [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 300.0, 1000.0, 5000.0]
ANGLES = np.radians([0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0, 89.0])


def test_normalized_phong_albedo_is_at_most_one_and_one_at_normal_incidence():
    """Seed 002: the normalized Phong BRDF's maximum directional reflectance is
    ks, at normal incidence, so kd = 0, ks = 1 never reflects more than it gets."""
    for n in EXPONENTS:
        albedo = [phong_albedo(n, t) for t in ANGLES]
        assert max(albedo) <= 1.0 + 1e-3, (n, albedo)
        assert abs(albedo[0] - 1.0) < 1e-3, (n, albedo[0])
        assert all(a >= 0 for a in albedo)


def test_normalized_blinn_phong_albedo_overshoots_by_at_most_about_7_5_percent():
    worst = max(blinn_albedo(n, t) for n in EXPONENTS for t in ANGLES)
    assert worst <= 1.08, worst
    assert worst > 1.0  # the known overshoot is really there (DESIGN section 8)


def test_lambert_albedo_is_kd():
    """Integral of kd / pi cos over the hemisphere = kd (seed 002)."""
    theta = (np.arange(400) + 0.5) / 400 * np.pi / 2
    total = np.sum(md.lambert_brdf(0.7) * np.cos(theta) * np.sin(theta)) * (np.pi / 2 / 400) * 2 * np.pi
    assert abs(total - 0.7) < 1e-5


# -- the lighting equation with the new options -----------------------------------


def test_fresnel_weight_is_ks_along_the_normal_and_rises_toward_grazing():
    base = dict(name="m", model="phong", ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(0.2, 0.2, 0.2), shininess=1.0)
    const = Material(**base)
    fres = Material(**base, specular_weight="fresnel")
    infinite = RenderSettings(viewer="infinite")
    # Light along N (theta = 0): W = ks, identical to the constant weight.
    light = Light(type="directional", direction=(0.0, 0.0, -1.0))
    n = (0.0, 0.0, 1.0)
    np.testing.assert_allclose(shade((0, 0, -3.0), n, fres, [light], settings=infinite),
                               shade((0, 0, -3.0), n, const, [light], settings=infinite), rtol=1e-15)
    # Light at 80 degrees: W(theta) = ks + (1 - ks)(1 - cos 80)^5 > ks.
    l = np.array([math.sin(math.radians(80)), 0.0, math.cos(math.radians(80))])
    light = Light(type="directional", direction=tuple(-l))
    a = shade((0, 0, -3.0), n, fres, [light], settings=infinite)
    b = shade((0, 0, -3.0), n, const, [light], settings=infinite)
    w = 0.2 + 0.8 * (1 - math.cos(math.radians(80))) ** 5
    np.testing.assert_allclose(a, b * w / 0.2, rtol=1e-12)


def test_infinite_viewer_uses_v_equal_z():
    """Phong lobe with V = (0, 0, 1): a point far off-axis sees the same highlight
    as one on the axis; the local viewer's does not."""
    m = Material(name="m", model="phong", ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=20)
    light = Light(type="directional", direction=(0.0, 0.0, -1.0))
    n = (0.0, 0.0, 1.0)
    inf = RenderSettings(viewer="infinite")
    on_axis = shade((0.0, 0.0, -5.0), n, m, [light], settings=inf)
    off_axis = shade((4.0, 3.0, -5.0), n, m, [light], settings=inf)
    np.testing.assert_array_equal(on_axis, off_axis)
    np.testing.assert_allclose(on_axis, 1.0, rtol=1e-15)
    local = shade((4.0, 3.0, -5.0), n, m, [light])
    np.testing.assert_allclose(local, (5.0 / math.sqrt(50.0)) ** 20, rtol=1e-12)


def test_cook_torrance_f0_roughness_and_distribution_reach_the_lobe():
    n, l = (0.0, 0.0, 1.0), unit([0.3, 0.1, 1.0])
    light = Light(type="directional", direction=tuple(-l))
    inf = RenderSettings(viewer="infinite")
    for dist in ("ggx", "beckmann"):
        m = Material(name="m", model="cook-torrance", ambient=(0, 0, 0), diffuse=(0, 0, 0),
                     fresnel_f0=(1.0, 0.5, 0.04), roughness=0.25, distribution=dist)
        rgb = shade((0, 0, -2.0), n, m, [light], settings=inf)
        want = [math.pi * md.cook_torrance_brdf(*n, *l, 0, 0, 1, f0, 0.25, md.DISTRIBUTION_TAGS[dist]) * l[2]
                for f0 in (1.0, 0.5, 0.04)]
        np.testing.assert_allclose(rgb, want, rtol=1e-12)
    ggx = shade((0, 0, -2.0), n, Material(name="a", model="cook-torrance", specular=(1, 1, 1), diffuse=(0, 0, 0),
                                        ambient=(0, 0, 0), roughness=0.25), [light], settings=inf)
    beck = shade((0, 0, -2.0), n, Material(name="b", model="cook-torrance", specular=(1, 1, 1), diffuse=(0, 0, 0),
                                         ambient=(0, 0, 0), roughness=0.25, distribution="beckmann"), [light], settings=inf)
    assert not np.allclose(ggx, beck)


def test_default_roughness_comes_from_shininess():
    a = Material(name="a", model="cook-torrance", specular=(1, 1, 1), shininess=48.0)
    b = Material(name="b", model="cook-torrance", specular=(1, 1, 1), roughness=math.sqrt(2.0 / 50.0))
    light = Light(type="point", position=(1.0, 2.0, 1.0))
    p, n = (0.1, 0.2, -3.0), (0.2, 0.1, 1.0)
    np.testing.assert_array_equal(shade(p, n, a, [light]), shade(p, n, b, [light]))


@pytest.mark.parametrize("model", ["lambert", "phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized", "cook-torrance"])
@pytest.mark.parametrize("fog", [None, Fog(mode="exp", density=0.1, color=(0.3, 0.3, 0.3)), Fog(mode="linear", front=1, back=9, apply="cue")])
def test_radiance_is_linear_in_light_intensity_before_clamping(model, fog):
    """(I(k L) - I(0)) = k (I(L) - I(0)): superposition holds with every option
    (blend fog is affine in c, so the difference is still linear)."""
    extra = {"specular_weight": "fresnel"} if model in ("phong", "blinn-phong") else {}
    if model == "cook-torrance":
        extra = {"distribution": "beckmann", "roughness": 0.3}
    m = Material(name="m", model=model, specular=(0.7, 0.7, 0.7), shininess=25, **extra)
    p, n = (0.2, -0.1, -3.0), (0.1, 0.3, 0.9)

    def lit(k):
        lights = [Light(type="point", position=(1.0, 2.0, 0.0), diffuse=(3.0 * k, k, 0.5 * k), specular=(2.0 * k,) * 3,
                        ambient=(0.1 * k,) * 3, attenuation=(1.0, 0.1, 0.01)),
                  Light(type="spot", position=(0.0, 0.0, 0.0), direction=(0.0, 0.0, -1.0), cutoff=40.0, exponent=3.0,
                        diffuse=(k, k, k), specular=(k, k, k))]
        return shade(p, n, m, lights, ambient=(0.2, 0.2, 0.2), fog=fog)

    base, one = lit(0.0), lit(1.0)
    for k in (2.0, 7.5):
        np.testing.assert_allclose(lit(k) - base, k * (one - base), rtol=1e-11, atol=1e-15)
    assert (lit(7.5) > 1).any()  # beyond the display range: nothing clamped


# -- every option finite, both bodies agree -----------------------------------------

finite = st.floats(-1e6, 1e6, allow_nan=False)
vec = st.tuples(finite, finite, finite)
special_vec = st.sampled_from([(0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1e-300, 0.0, 0.0)])
material_options = st.one_of(
    st.fixed_dictionaries({"model": st.sampled_from(["phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized"]),
                           "specular_weight": st.sampled_from(["constant", "fresnel"])}),
    st.fixed_dictionaries({"model": st.just("cook-torrance"), "distribution": st.sampled_from(["ggx", "beckmann"]),
                           "roughness": st.one_of(st.none(), st.sampled_from([1e-300, 1e-6, 0.01, 0.5, 1.0])),
                           "fresnel_f0": st.one_of(st.none(), st.sampled_from([(0.0, 0.0, 0.0), (0.04,) * 3, (1.0, 0.7, 0.3)]))}),
    st.fixed_dictionaries({"model": st.sampled_from(["lambert", "unlit"])}),
)
fogs = st.one_of(
    st.none(),
    st.builds(lambda mode, apply, density: Fog(mode=mode, density=density, apply=apply, color=(0.5, 0.5, 0.5) if apply == "blend" else (0, 0, 0)),
              st.sampled_from(["exp", "exp2"]), st.sampled_from(["blend", "cue"]), st.sampled_from([0.0, 1e-9, 0.3, 1e6, 1e300])),
    st.builds(lambda front, span, apply: Fog(mode="linear", front=front, back=front + span, apply=apply),
              st.sampled_from([-5.0, 0.0, 2.0, 1e6]), st.sampled_from([1e-300, 1e-9, 1.0, 1e6]), st.sampled_from(["blend", "cue"])),
)


@given(
    options=material_options,
    fog=fogs,
    viewer=st.sampled_from(["local", "infinite"]),
    p=st.one_of(vec, special_vec),
    n=st.one_of(vec, special_vec),
    light_pos=st.one_of(vec, special_vec),
    shininess=st.one_of(st.sampled_from([0.0, 1e-9, 1.0, 1e6, 1e300]), st.floats(0, 1e4)),
)
def test_every_new_option_is_finite_and_both_bodies_agree(options, fog, viewer, p, n, light_pos, shininess):
    """Zero normals and vectors, a light at the surface, L = -V, huge shininess,
    near-zero roughness, zero fog spans and huge densities: never NaN or inf,
    never negative, and the Numba body equals the NumPy body."""
    m = Material(name="m", specular=(1, 1, 1), shininess=shininess, **options)
    lights = [
        Light(type="point", position=light_pos, attenuation=(0.0, 0.0, 1.0)),
        Light(type="spot", position=light_pos, direction=(0.0, 0.0, -1.0), cutoff=30.0, exponent=2.0),
        Light(type="directional", direction=(0.0, 0.0, 1.0)),
    ]
    settings = RenderSettings(viewer=viewer)
    rgb = shade(p, n, m, lights, ambient=(0.1, 0.1, 0.1), settings=settings, fog=fog)
    assert np.isfinite(rgb).all()
    assert (rgb >= 0).all()
    py = shade(p, n, m, lights, ambient=(0.1, 0.1, 0.1), settings=settings, fog=fog, jitted=False)
    np.testing.assert_allclose(rgb, py, rtol=1e-12, atol=0)


# -- scene keys ------------------------------------------------------------------------


def errors(d):
    with pytest.raises(SceneError) as info:
        rz.scene_from_dict(d, source="m.toml")
    return info.value.errors


def test_material_keys_are_validated_in_the_projects_style():
    assert errors({"materials": {"m": {"model": "cook-torrance", "distribution": "bekmann"}}}) == [
        "m.toml: materials.m.distribution: expected one of 'ggx', 'beckmann', got 'bekmann'; did you mean 'beckmann'?"
    ]
    assert errors({"materials": {"m": {"model": "cook-torrance", "roughness": 0}}}) == [
        "m.toml: materials.m.roughness: expected a number in (0, 1], got 0"
    ]
    assert errors({"materials": {"m": {"model": "cook-torrance", "fresnel_f0": [0.1, 2, 0]}}}) == [
        "m.toml: materials.m.fresnel_f0: expected a number in [0, 1] or 3 numbers in [0, 1], got [0.1, 2, 0]"
    ]
    assert errors({"materials": {"m": {"model": "phong", "roughness": 0.5}}}) == [
        "m.toml: materials.m.roughness: only used with model = 'cook-torrance'; expected no roughness, got model = 'phong'"
    ]
    assert errors({"materials": {"m": {"model": "cook-torrance", "specular_weight": "fresnel"}}}) == [
        "m.toml: materials.m.specular_weight: only used with model = 'phong' or 'blinn-phong' or 'phong-normalized' "
        "or 'blinn-phong-normalized'; expected no specular_weight, got model = 'cook-torrance'"
    ]
    assert errors({"materials": {"m": {"model": "cook-torrance", "fresnel_f0": 0.04, "specular": [1, 1, 1]}}}) == [
        "m.toml: materials.m.fresnel_f0: expected either fresnel_f0 or specular (which sets F0 when fresnel_f0 "
        "is not given), got both"
    ]
    assert errors({"materials": {"m": {"model": "cook-torrance", "roughness": 0.3, "shininess": 10}}}) == [
        "m.toml: materials.m.roughness: expected either roughness or shininess (which sets the roughness when it "
        "is not given), got both"
    ]
    assert errors({"materials": {"m": {"specular_wieght": "fresnel"}}}) == [
        "m.toml: materials.m.specular_wieght: unknown key; did you mean 'specular_weight'?"
    ]
    assert errors({"render": {"viewer": "infinte"}}) == [
        "m.toml: render.viewer: expected one of 'local', 'infinite', got 'infinte'; did you mean 'infinite'?"
    ]


def test_material_keys_reach_the_material():
    s = rz.scene_from_dict({"render": {"viewer": "infinite"}, "materials": {
        "gold": {"model": "cook-torrance", "distribution": "beckmann", "roughness": 0.3, "fresnel_f0": [1.0, 0.71, 0.29]},
        "glass": {"model": "cook-torrance", "fresnel_f0": 0.04},
        "shiny": {"model": "blinn-phong", "specular_weight": "fresnel", "two_sided": True},
    }})
    assert s.render.viewer == "infinite"
    g = s.materials["gold"]
    assert (g.distribution, g.roughness, g.fresnel_f0) == ("beckmann", 0.3, (1.0, 0.71, 0.29))
    assert s.materials["glass"].fresnel_f0 == (0.04, 0.04, 0.04) and s.materials["glass"].roughness is None
    assert s.materials["shiny"].specular_weight == "fresnel" and s.materials["shiny"].two_sided


def test_pruning_keeps_a_fresnel_weighted_specular_with_zero_ks():
    """ks = 0 zeroes the constant W but not W(theta) = (1 - cos)^5: the plan must
    not switch such a material to Lambert (the image would change)."""
    d = {
        "render": {"width": 32, "height": 24, "viewer": "infinite"},
        "camera": {"position": [0, 0, 4]},
        "lights": [{"type": "directional", "direction": [-1, 0, -0.15]}],
        "materials": {"m": {"model": "phong", "specular": [0, 0, 0], "shininess": 2, "specular_weight": "fresnel"}},
        "objects": [{"mesh": "sphere", "material": "m"}],
    }
    s = rz.scene_from_dict(d)
    a, b = rz.render(s), rz.render(s, prune=False)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    lambert = rz.render(rz.scene_from_dict({**d, "materials": {"m": {"model": "lambert"}}}))
    assert (a.rgb > lambert.rgb + 1e-6).any()  # the grazing specular is really there
