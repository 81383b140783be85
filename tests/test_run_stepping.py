"""Edge functions stepped in float64 along a run (`raster_kernels.run_in_float`)
give the int64 path's values bit for bit, and runs whose edge functions are
too large for that take the int64 path: the fused resolve-and-shade against
the two-pass path (and the z-buffer fill, int64 throughout, against the
NumPy backend), on
triangles whose edge functions reach 2**55 (which the guard band allows on
images wider than 4096 pixels; `setup_snapped` takes such coordinates on a
small raster)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.frontend.setup import setup_snapped
from rasterizer.geometry.transforms import view_from_world
from rasterizer.pack import pack_scene
from rasterizer.passes.inputs import shading_inputs
from rasterizer.plan import plan
from rasterizer.shading.shade import shade, shade_visible
from rasterizer.visibility import raster_kernels as rk
from rasterizer.visibility.zbuffer import resolve, zbuffer, zbuffer_visible

W, H = 24, 6
#: Corners far outside the raster (2**27 fixed-point units, the guard band's
#: reach at 8192 pixels): edge functions of about 2**55 at every pixel.
FAR = 1 << 27


def big_and_small_triangles():
    """A triangle over the whole raster with huge edge functions, then a
    small one in front of part of it with ordinary ones."""
    # Odd coordinates: the edge functions' low bits are set, so above 2**53
    # float64 cannot hold them and a float path would round.
    x = [[-FAR + 1, FAR - 3, 7], [2 * 256 + 1, 20 * 256 + 3, 6 * 256 + 5]]
    y = [[-FAR // 2 + 1, -FAR // 3 + 5, FAR - 11], [256 + 7, 2 * 256 + 9, 5 * 256 + 1]]
    return np.array(x), np.array(y)


def largest_edge_function(screen, t):
    """max |E_k| of screen triangle t over the raster's pixel centres, in Python integers."""
    x, y = [int(v) for v in screen.x[t]], [int(v) for v in screen.y[t]]
    out = 0
    for row in range(screen.height):
        for col in range(screen.width):
            px, py = col * 256 + 128, row * 256 + 128
            for k in range(3):
                a, b = (k + 1) % 3, (k + 2) % 3
                out = max(out, abs((x[b] - x[a]) * (py - y[a]) - (y[b] - y[a]) * (px - x[a])))
    return out


def test_the_fixture_reaches_the_int64_path():
    x, y = big_and_small_triangles()
    screen = setup_snapped(x, y, np.zeros((2, 3)), None, None, None, W, H)
    assert largest_edge_function(screen, 0) > 2 * rk.FLOAT_EXACT_EDGE
    assert largest_edge_function(screen, 1) < rk.FLOAT_EXACT_EDGE / 2**20
    run = rk.run_geometry(screen.x, screen.y, screen.z, screen.area, screen.inv_w, screen.bary, 0, 0, 0)
    assert not rk.run_in_float(run, W)[0]
    run = rk.run_geometry(screen.x, screen.y, screen.z, screen.area, screen.inv_w, screen.bary, 1, 3, 3)
    assert rk.run_in_float(run, 10)[0]


def test_fill_with_huge_edge_functions_matches_numpy():
    x, y = big_and_small_triangles()
    z = np.array([[0.9, 0.2, 0.6], [0.1, 0.15, 0.05]])
    screen = setup_snapped(x, y, z, None, None, None, W, H)
    a, b = zbuffer(screen, "numba"), zbuffer(screen, "numpy")
    assert (a.triangle == 0).any() and (a.triangle == 1).any()
    np.testing.assert_array_equal(a.triangle, b.triangle)
    np.testing.assert_array_equal(a.depth, b.depth)


@given(e=st.integers(-(2**52) + 1, 2**52 - 1), step=st.integers(-(2**29), 2**29), n=st.integers(1, 8192))
def test_stepped_values_equal_the_integers_wherever_the_check_allows(e, step, n):
    if not rk.steps_in_float(e, step, n):
        assert max(abs(e), abs(e + (n - 1) * step)) >= rk.FLOAT_EXACT_EDGE
        return
    for k in {0, 1, n // 2, n - 2, n - 1} - {-1}:
        assert np.float64(e) + rk.stepped_index(k) * np.float64(step) == np.float64(e + k * step)
        assert float(np.float64(e + k * step)) == e + k * step  # the integer itself, unrounded


@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_fused_resolve_with_huge_edge_functions_equals_two_pass(shading):
    """Two source triangles of a real scene on the huge and the small screen
    triangle: the fused pass (float runs for the small one, int64 runs for
    the huge one) gives the two-pass path's colours, depths and faces."""
    scene = rz.scene_from_dict({
        "render": {"width": W, "height": H, "shading": shading},
        "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0]},
        "lights": [{"type": "point", "position": [1, 2, 3]}],
        "materials": {"m": {"diffuse": [0.8, 0.4, 0.2], "specular": [0.5, 0.5, 0.5], "shininess": 20}},
        "objects": [{"mesh": {"positions": [[-1, -1, 0], [1, -1, 0], [0, 1, 0], [-1, 0, 0.5], [1, 0, 0.5], [0, 1, 0.5]],
                              "faces": [[0, 1, 2], [3, 4, 5]]},
                     "material": "m"}],
    })
    packed = pack_scene(scene)
    x, y = big_and_small_triangles()
    z = np.array([[0.9, 0.2, 0.6], [0.1, 0.15, 0.05]])
    inv_w = np.array([[0.5, 0.25, 1.0], [0.4, 0.3, 0.35]])
    screen = setup_snapped(x, y, z, inv_w, None, np.array([0, 1]), W, H)
    inputs = shading_inputs(scene, packed, view_from_world(scene.camera), plan(scene, screen=screen))
    ids, fill_depth, _ = zbuffer_visible(screen, "numba")
    frags = resolve(screen, ids.copy(), "numba")
    two_pass_rgb, _ = shade(frags, inputs, shading, "numba")
    # With the fill's depth kept (the z-buffer) and computed in the pass (the scanline's way).
    for known_depth in (fill_depth.copy(), None):
        rgb, depth, face, _ = shade_visible(ids, screen, inputs, shading, known_depth)
        assert (ids == 0).any() and (ids == 1).any()
        np.testing.assert_array_equal(rgb, two_pass_rgb)
        np.testing.assert_array_equal(depth, frags.depth)
        np.testing.assert_array_equal(face, np.where(frags.covered, packed.triangle_face[np.maximum(frags.triangle, 0)], -1))


def test_the_check_refuses_a_run_that_float64_stepping_would_round():
    """Above 2**53 stepping can differ from the integers (here the run
    leaves the binade of its first value, whose rounding it carries): such
    a run must take the int64 path."""
    e, step = 2**54 + 2, -256
    assert np.float64(e) + rk.stepped_index(1) * np.float64(step) != np.float64(e + step)
    assert not rk.steps_in_float(e, step, 2)
    assert rk.steps_in_float(2**52 - 1, -256, 2) and not rk.steps_in_float(2**52, -256, 2)
