"""Exact where the rules say exact: constant depth, coplanar ties, rounding bounds.

Against the exact rational oracle (`tests/exact_oracle.py`):

* a triangle of constant window depth has exactly that depth at every
  covered pixel, on every path and backend, for any float depth (not only
  values with few bits);
* coplanar triangles of one constant depth follow the tie rule exactly
  (the earlier triangle in submission order is visible wherever they
  overlap), on the z-buffer, the scanline engine and the A-buffer, and the
  A-buffer's translucent lists keep coplanar layers in submission order;
* depth at any pixel is within a rounding bound of the exact value (16
  units in the last place of the largest corner depth), and triangles on
  one tilted plane (whose computed depths tie only up to rounding) get the
  same visible triangle at every pixel on every path: the scanline engine
  decides near-ties per pixel, as the z-buffer does;
* an interpolated attribute that is constant over a triangle is exactly
  constant: barycentric interpolation (`visibility.edges.mix3`) and whole
  renders (Gouraud and Phong on a plane facing the camera).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import rasterizer as rz
from tests import exact_oracle as eo
from tests import strategies as S
from tests.hard_cases.runner import COMBOS, render_fixed, screen_of_fixed

W = H = 12
ULP = 2.0**-52  # one unit in the last place at 1.0 (depths lie in [0, 1])
#: The per-pixel rounding bound `screen_depth` keeps, in units of max |z|.
DEPTH_BOUND = 16 * 2.0**-53

pytestmark = pytest.mark.usefixtures("one_numba_thread")


def scaled(fraction: float, minimum: int = 5):
    return settings(max_examples=max(minimum, int(settings.default.max_examples * fraction)))


def combos():
    return pytest.mark.parametrize("path, backend", COMBOS, ids=[f"{p}-{b}" for p, b in COMBOS])


def oracle(tris, depths):
    return eo.rasterize([eo.from_fixed([v[0] for v in t], [v[1] for v in t]) for t in tris], W, H, depths)


any_depth = st.floats(0.0, 1.0, allow_subnormal=False)
big_triangle = S.fixed_triangle(W)


@combos()
@scaled(1.0)
@given(tri=S.hard_triangle(W), z=any_depth)
def test_a_triangle_of_constant_depth_has_exactly_that_depth(path, backend, tri, z):
    ids, depth = render_fixed([tri], [z], W, H, path, backend)
    covered = ids >= 0
    assert np.all(depth[covered] == z)
    np.testing.assert_array_equal(covered, oracle([tri], [z]).ids_array() >= 0)


@combos()
@scaled(1.0)
@given(tris=st.lists(S.hard_triangle(W), min_size=2, max_size=5), z=any_depth)
def test_coplanar_triangles_of_constant_depth_follow_the_tie_rule(path, backend, tris, z):
    """Every triangle at the same depth: the oracle's exact ties go to the
    earliest covering triangle, and so must every path."""
    ids, depth = render_fixed(tris, [z] * len(tris), W, H, path, backend)
    want = oracle(tris, [z] * len(tris))
    np.testing.assert_array_equal(ids, want.ids_array())
    assert np.all(depth[ids >= 0] == z)


@scaled(1.0)
@given(tris=st.lists(big_triangle, min_size=2, max_size=5), z=any_depth, data=st.data())
def test_coplanar_translucent_layers_are_listed_in_submission_order(tris, z, data):
    """A-buffer, every surface translucent at one depth: each pixel's list
    holds its covering triangles in submission order (the nearer-first
    order with ties to the earlier triangle), on both backends alike."""
    from rasterizer.visibility.abuffer import abuffer

    samples = data.draw(st.sampled_from([1, 2]))
    screen = screen_of_fixed(tris, [z] * len(tris), W, H)
    opaque = np.zeros(len(screen), dtype=bool)
    lists = {b: abuffer(screen, opaque, 8, samples, b) for b in ("numba", "numpy")}
    for b, got in lists.items():
        for row in range(H):
            for col in range(W):
                n = got.count[row, col]
                order = got.tri[row, col, :n]
                assert list(order) == sorted(order), (b, row, col, order)
                assert np.all(got.depth[row, col, :n] == z)
    np.testing.assert_array_equal(lists["numba"].tri, lists["numpy"].tri)
    np.testing.assert_array_equal(lists["numba"].count, lists["numpy"].count)


@combos()
@scaled(1.0)
@given(tris=st.lists(S.hard_triangle(W), min_size=1, max_size=4), data=st.data())
def test_depth_is_within_a_rounding_bound_of_the_exact_value(path, backend, tris, data):
    """Any float corner depths (all their bits): the renderer's depth at each
    pixel it draws differs from the exact rational depth of the triangle it
    drew by at most 16 u max|z|."""
    z = [tuple(data.draw(any_depth) for _ in range(3)) for _ in tris]
    ids, depth = render_fixed(tris, z, W, H, path, backend)
    exact = [eo.ExactTriangle.from_input(eo.from_fixed([v[0] for v in t], [v[1] for v in t]), zt) for t, zt in
             zip(tris, z)]
    for row, col in zip(*np.nonzero(ids >= 0)):
        t = int(ids[row, col])
        want = exact[t].depth(eo.centre(int(col), int(row)))
        bound = DEPTH_BOUND * max(abs(v) for v in z[t])
        assert abs(Fraction(float(depth[row, col])) - want) <= Fraction(bound), (t, row, col)


@st.composite
def plane_and_triangles(draw):
    """Triangles whose corner depths come from one tilted plane z = a x + b y + c
    (evaluated in float64 at the snapped corners, so their depths agree only
    up to rounding where they overlap), kept in [0, 1]."""
    a = draw(st.floats(-0.04, 0.04))
    b = draw(st.floats(-0.04, 0.04))
    c = draw(st.floats(0.3, 0.7))
    tris = draw(st.lists(big_triangle, min_size=2, max_size=5))

    def plane(v):
        return c + a * (v[0] / 256.0) + b * (v[1] / 256.0)

    return tris, [tuple(plane(v) for v in t) for t in tris]


@scaled(1.0)
@given(case=plane_and_triangles())
def test_triangles_on_one_tilted_plane_give_one_image_on_every_path(case):
    """Near-ties everywhere: each path and backend picks the same triangle at
    every pixel (the per-pixel nearest, ties to the earlier), and the image
    agrees with the oracle wherever the exact depth gap exceeds rounding."""
    tris, z = case
    results = {combo: render_fixed(tris, z, W, H, *combo) for combo in COMBOS}
    ids0, depth0 = results[COMBOS[0]]
    for combo, (ids, depth) in results.items():
        np.testing.assert_array_equal(ids, ids0, err_msg=str(combo))
        np.testing.assert_array_equal(depth, depth0, err_msg=str(combo))
    want = oracle(tris, z)
    clear = ~want.ambiguous_array(4 * DEPTH_BOUND)
    np.testing.assert_array_equal(ids0[clear], want.ids_array()[clear])


# -- attributes ---------------------------------------------------------------------------


weight = st.floats(0.0, 1.0)


@given(w=st.tuples(weight, weight, weight).filter(lambda w: sum(w) > 0), a=st.floats(-1e6, 1e6),
       b=st.floats(-1e3, 1e3), c=st.floats(-1e3, 1e3))
def test_interpolating_a_constant_returns_it_exactly_and_others_within_rounding(w, a, b, c):
    from rasterizer.jit import python_function
    from rasterizer.visibility.edges import mix3

    s = sum(w)
    w0, w1, w2 = w[0] / s, w[1] / s, w[2] / s
    for fn in (mix3, python_function(mix3)):
        assert fn(w0, w1, w2, a, a, a) == a
        got = fn(w0, w1, w2, a, b, c)
        want = Fraction(a) + Fraction(w1) * (Fraction(b) - Fraction(a)) + Fraction(w2) * (Fraction(c) - Fraction(a))
        assert abs(Fraction(got) - want) <= Fraction(4 * 2.0**-53) * (abs(a) + abs(b) + abs(c))


def _facing_plane(mode: str, projection: str):
    """A plane facing the camera along -z, lit by a directional light (no
    specular): every vertex normal, and so every lit colour, is the same."""
    camera = {"position": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "projection": projection}
    if projection == "orthographic":
        camera["height"] = 3.0
    return rz.scene_from_dict({
        "render": {"width": 24, "height": 16, "shading": mode},
        "camera": camera,
        "lights": [{"type": "directional", "direction": [0.3, -0.4, -1.0]}],
        "materials": {"m": {"color": [0.8, 0.5, 0.3], "ks": 0.0}},
        "objects": [{"mesh": {"positions": [[-1.3, -0.9, 0.25], [1.1, -1.0, 0.25], [1.2, 0.8, 0.25],
                                            [-0.9, 1.1, 0.25], [0.1, 0.2, 0.25]],
                              "faces": [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]},
                     "material": "m"}],
    })


@pytest.mark.parametrize("mode", ["gouraud", "phong"])
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
@pytest.mark.parametrize("path, backend", COMBOS, ids=[f"{p}-{b}" for p, b in COMBOS])
def test_a_constant_attribute_renders_as_one_colour_and_one_depth(mode, projection, path, backend):
    result = rz.render(_facing_plane(mode, projection), visibility=path, backend=backend, prune=False)
    covered = result.face >= 0
    assert covered.sum() > 50
    colours = np.unique(result.rgb[covered], axis=0)
    assert len(colours) == 1, colours
    assert len(np.unique(result.depth[covered])) == 1


def _sheets(opacity: float = 1.0, keep=(0, 1)) -> dict:
    """Two overlapping quads in one plane facing the camera, red submitted
    before blue (`keep` picks which are in the scene)."""
    quads = [("first", "red", [[-1.5, -1, 0.5], [0.7, -1.1, 0.5], [0.6, 1, 0.5], [-1.4, 0.9, 0.5]]),
             ("second", "blue", [[-0.6, -0.8, 0.5], [1.6, -0.7, 0.5], [1.5, 1.2, 0.5], [-0.7, 1.1, 0.5]])]
    return {
        "render": {"width": 32, "height": 24, "background": [0, 0, 0]},
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0]},
        "lights": [{"type": "directional", "direction": [0, 0, -1]}],
        "materials": {"red": {"color": [1, 0, 0], "ks": 0.0, "opacity": opacity},
                      "blue": {"color": [0, 0, 1], "ks": 0.0, "opacity": opacity}},
        "objects": [{"name": name, "material": m, "mesh": {"positions": p, "faces": [[0, 1, 2, 3]]}}
                    for i, (name, m, p) in enumerate(quads) if i in keep],
    }


def test_overlapping_coplanar_sheets_give_identical_images_on_every_path():
    """The earlier object shows in the overlap, on every path and backend, bit for bit."""
    scene = rz.scene_from_dict(_sheets())
    images = {(p, b): rz.render(scene, visibility=p, backend=b, prune=False) for p, b in COMBOS}
    first = images[COMBOS[0]]
    for combo, r in images.items():
        np.testing.assert_array_equal(r.rgb, first.rgb, err_msg=str(combo))
        np.testing.assert_array_equal(r.face, first.face, err_msg=str(combo))
    alone = [rz.render(rz.scene_from_dict(_sheets(keep=(k,))), visibility="zbuffer", prune=False) for k in (0, 1)]
    overlap = (alone[0].face >= 0) & (alone[1].face >= 0)
    assert overlap.sum() > 50
    np.testing.assert_array_equal(first.rgb[overlap], alone[0].rgb[overlap])


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_coplanar_translucent_sheets_composite_the_earlier_in_front(backend):
    """Translucent sheets in one plane: the A-buffer composites the earlier
    sheet over the later one wherever they overlap (red over blue: more red
    than blue), the same on both backends."""
    scene = rz.scene_from_dict(_sheets(opacity=0.5))
    r = rz.render(scene, visibility="abuffer", backend=backend, prune=False)
    overlap = (r.rgb[..., 0] > 0) & (r.rgb[..., 2] > 0)
    assert overlap.sum() > 50
    assert np.all(r.rgb[overlap][:, 0] > r.rgb[overlap][:, 2])
    other = rz.render(scene, visibility="abuffer", backend="numba" if backend == "numpy" else "numpy", prune=False)
    np.testing.assert_array_equal(r.rgb, other.rgb)
