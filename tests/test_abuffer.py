"""The A-buffer: fragment lists against the NumPy oracle, compositing closed forms,
order independence, equality with the z-buffer when everything is opaque."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.conventions import SUBPIXEL_SCALE
from rasterizer.shading.transparency import over, transparency_factor
from rasterizer.visibility.abuffer import abuffer
from rasterizer.frontend.setup import setup_snapped
from tests.strategies import fixed_triangle

W = H = 10
P = SUBPIXEL_SCALE


def screen_of(tris, z, width=W, height=H):
    arr = np.asarray(tris, dtype=np.int64).reshape(-1, 3, 2)
    return setup_snapped(arr[:, :, 0], arr[:, :, 1], np.asarray(z, float).reshape(-1, 3), None, None, None, width, height)


@given(
    tris=st.lists(fixed_triangle(W), min_size=1, max_size=7),
    data=st.data(),
    layers=st.integers(1, 4),
    samples=st.sampled_from([1, 2, 4, 8]),
)
def test_numba_lists_equal_the_sorting_oracle(tris, data, layers, samples):
    z = np.asarray(data.draw(st.lists(st.floats(0.01, 0.99), min_size=3 * len(tris), max_size=3 * len(tris))))
    opaque = np.asarray(data.draw(st.lists(st.booleans(), min_size=len(tris), max_size=len(tris))))
    screen = screen_of(tris, z)
    opaque = opaque[screen.source] if len(screen) else opaque[:0]
    a = abuffer(screen, opaque, layers, samples, "numba")
    b = abuffer(screen, opaque, layers, samples, "numpy")
    np.testing.assert_array_equal(a.cut_tri, b.cut_tri)
    np.testing.assert_array_equal(a.cut_depth, b.cut_depth)
    np.testing.assert_array_equal(a.count, b.count)
    np.testing.assert_array_equal(a.dropped, b.dropped)
    for k in range(layers):
        present = k < a.count
        np.testing.assert_array_equal(a.tri[:, :, k][present], b.tri[:, :, k][present])
        np.testing.assert_array_equal(a.depth[:, :, k][present], b.depth[:, :, k][present])
        np.testing.assert_array_equal(a.mask[:, :, k][present], b.mask[:, :, k][present])


def sheets_scene(alphas, colors, order=None, **render):
    """Screen-aligned unlit sheets (orthographic, 1:1 pixels), nearest first."""
    n = len(alphas)
    order = list(range(n)) if order is None else order
    materials = {
        f"m{i}": {"model": "unlit", "diffuse": colors[i], "opacity": alphas[i]} for i in range(n)
    }
    objects = [
        {
            "mesh": {"positions": [[0, 0, 0], [8, 0, 0], [8, 8, 0], [0, 8, 0]], "faces": [[0, 1, 2, 3]]},
            "material": f"m{i}",
            "transform": {"translate": [0, 0, -1.0 - i]},
        }
        for i in order
    ]
    return rz.scene_from_dict(
        {
            "render": {"width": 8, "height": 8, "background": [0, 0, 0], "visibility": "abuffer",
                       "output": {"encoding": "linear"}, **render},
            "camera": {"projection": "orthographic", "position": [4, 4, 10], "look_at": [4, 4, 0], "height": 8,
                       "near": 0.1, "far": 100},
            "materials": materials,
            "objects": objects,
        }
    )


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_three_half_layers_over_black(backend):
    """Three 50% layers, red in front, then green, then blue, over black:
    contributions 0.5, 0.25 and 0.125 exactly."""
    scene = sheets_scene([0.5, 0.5, 0.5], [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    r = rz.render(scene, backend=backend)
    np.testing.assert_array_equal(r.rgb[4, 4], [0.5, 0.25, 0.125])
    assert r.stats["visibility"] == "abuffer" and r.stats["stored_fragments"] == 3 * 64


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_opaque_layer_cuts_the_list_behind_it(backend):
    scene = sheets_scene([0.5, 1.0, 0.5], [[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    r = rz.render(scene, backend=backend)
    np.testing.assert_array_equal(r.rgb[4, 4], [0.5, 0.5, 0.0])
    assert r.stats["stored_fragments"] == 64  # only the red one in front of the cut


def test_submission_order_does_not_matter():
    alphas = [0.3, 0.6, 0.45, 0.8]
    colors = [[1, 0.2, 0], [0, 1, 0.3], [0.1, 0.2, 1], [0.9, 0.9, 0.1]]
    base = rz.render(sheets_scene(alphas, colors)).rgb
    for order in ([3, 2, 1, 0], [1, 3, 0, 2]):
        np.testing.assert_array_equal(rz.render(sheets_scene(alphas, colors, order)).rgb, base)


def test_capacity_keeps_the_nearest_and_counts_the_rest():
    alphas = [0.5] * 5
    colors = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, 1]]
    r = rz.render(sheets_scene(alphas, colors, layers=2))
    assert r.stats["dropped_fragments"] == 3 * 64
    assert r.stats["overflow_pixels"] == 64
    np.testing.assert_array_equal(r.rgb[4, 4], [0.5, 0.25, 0.0])  # the two nearest only
    # What the lists allocate, per pixel: 2 layers of depth, triangle id and
    # mask, plus the cut's depth and triangle and two counts (8 bytes each);
    # compositing: a colour and an opacity per layer, the cut's colour, the output.
    assert r.stats["abuffer_bytes"] == 8 * 8 * (2 * 3 * 8 + 4 * 8)
    assert r.stats["abuffer_composite_bytes"] == 8 * 8 * (2 * 4 * 8 + 2 * 3 * 8)
    assert r.stats["memory"]["allocated"]["A-buffer lists"] == r.stats["abuffer_bytes"]


@given(
    c=st.lists(st.tuples(*[st.floats(0, 1)] * 3), min_size=3, max_size=3),
    a=st.lists(st.floats(0, 1), min_size=3, max_size=3),
)
def test_over_is_associative_and_front_to_back_equals_back_to_front(c, a):
    layers = [(np.array(ci) * ai, ai) for ci, ai in zip(c, a)]  # premultiplied
    (c0, a0), (c1, a1), (c2, a2) = layers
    left = over(*over(c0, a0, c1, a1), c2, a2)
    right = over(c0, a0, *over(c1, a1, c2, a2))
    np.testing.assert_allclose(left[0], right[0], atol=1e-12)
    assert abs(left[1] - right[1]) < 1e-12
    # Front to back with transmittance, as the resolve does.
    acc, trans = np.zeros(3), 1.0
    for ci, ai in layers:
        acc = acc + trans * ci
        trans *= 1.0 - ai
    np.testing.assert_allclose(acc, left[0], atol=1e-12)


def test_nonlinear_transparency_factor_endpoints():
    assert transparency_factor(1.0, 0.1, 0.8, 3.0) == pytest.approx(0.8)  # face-on: most transparent
    assert transparency_factor(0.0, 0.1, 0.8, 3.0) == pytest.approx(0.1)  # silhouette: thickest
    nz = np.linspace(0, 1, 50)
    assert np.all(np.diff(transparency_factor(nz, 0.1, 0.8, 3.0)) >= 0)


SPHERES = {
    "render": {"width": 48, "height": 36, "background": [0.1, 0.1, 0.2]},
    "camera": {"position": [0, 1, 6], "look_at": [0, 0.3, 0], "fov": 45},
    "lights": [{"type": "point", "position": [3, 5, 4]}],
    "materials": {
        "a": {"model": "blinn-phong", "diffuse": [0.8, 0.2, 0.2], "specular": [1, 1, 1], "shininess": 30},
        "b": {"model": "phong", "diffuse": [0.2, 0.7, 0.3], "specular": [0.5, 0.5, 0.5], "shininess": 10},
    },
    "objects": [
        {"mesh": "sphere", "subdivisions": 3, "material": "a", "transform": {"translate": [-0.6, 0.4, 0]}},
        {"mesh": "cube", "material": "b", "transform": {"translate": [0.7, 0.3, -0.5], "rotate": [20, 30, 0]}},
        {"mesh": "plane", "size": 6},
    ],
}


@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_all_opaque_abuffer_equals_zbuffer_bit_for_bit(backend, shading):
    scene = rz.scene_from_dict(SPHERES)
    a = rz.render(scene, visibility="abuffer", backend=backend, shading=shading)
    b = rz.render(scene, visibility="zbuffer", backend=backend, shading=shading)
    np.testing.assert_array_equal(a.face, b.face)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.rgb, b.rgb)


def test_auto_picks_the_abuffer_only_for_translucent_scenes():
    assert rz.render(rz.scene_from_dict(SPHERES)).stats["visibility"] == "zbuffer"
    d = {**SPHERES, "materials": {**SPHERES["materials"], "b": {**SPHERES["materials"]["b"], "opacity": 0.5}}}
    r = rz.render(rz.scene_from_dict(d))
    assert r.stats["visibility"] == "abuffer"


def test_coverage_masks_antialias_a_straight_edge():
    """A half-plane edge at x = 4.25 pixels: with 8x8 coverage samples the
    pixel it crosses is a quarter covered, the pixels left of it full, right empty."""
    d = {
        "render": {"width": 8, "height": 4, "background": [0, 0, 0], "visibility": "abuffer", "coverage": 8},
        "camera": {"projection": "orthographic", "position": [4, 2, 10], "look_at": [4, 2, 0], "height": 4},
        "materials": {"w": {"model": "unlit", "diffuse": [1, 1, 1]}},
        "objects": [{"mesh": {"positions": [[-2, -2, 0], [4.25, -2, 0], [4.25, 6, 0], [-2, 6, 0]], "faces": [[0, 1, 2, 3]]},
                     "material": "w"}],
    }
    r = rz.render(rz.scene_from_dict(d))
    row = r.rgb[1, :, 0]
    np.testing.assert_array_equal(row[:4], 1.0)
    assert row[4] == pytest.approx(2 / 8)  # sample columns at 4 + (i + 0.5)/8 < 4.25: i = 0, 1
    np.testing.assert_array_equal(row[5:], 0.0)


def test_coverage_masks_approach_supersampling():
    """Same sample count: 4x4 coverage masks shade once per fragment, 4x4
    supersampling shades every sample; the images agree closely on edges."""
    scene = rz.scene_from_dict(SPHERES)
    masks = rz.render(scene, visibility="abuffer", coverage=4).rgb
    ss = rz.render(scene, samples=4).rgb
    plain = rz.render(scene).rgb
    err_masks = np.abs(masks - ss).mean()
    err_plain = np.abs(plain - ss).mean()
    assert err_masks < 0.5 * err_plain


@given(
    layers=st.lists(
        st.tuples(st.floats(0.05, 1.0), st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1))),
        min_size=1, max_size=5,
    ),
    data=st.data(),
)
def test_image_is_invariant_to_object_order(layers, data):
    alphas = [a for a, _ in layers]
    colors = [list(c) for _, c in layers]
    order = data.draw(st.permutations(list(range(len(layers)))))
    a = rz.render(sheets_scene(alphas, colors)).rgb
    b = rz.render(sheets_scene(alphas, colors, order)).rgb
    np.testing.assert_array_equal(a, b)
