"""Z-buffer coverage and depth against the brute-force reference, on both backends."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from rasterizer.conventions import SUBPIXEL_SCALE
from rasterizer.visibility.reference import reference_zbuffer, triangle_coverage
from rasterizer.frontend.setup import setup_snapped
from rasterizer.visibility.zbuffer import zbuffer
from tests.strategies import fixed_point, fixed_triangle

W = H = 12
BACKENDS = ["numba", "numpy"]


def rasterize(tris, depths=None, width=W, height=H, backend="numba"):
    """Fixed-point triangles [((x, y), (x, y), (x, y)), ...] through the z-buffer."""
    tris = np.asarray(tris, dtype=np.int64).reshape(-1, 3, 2)
    n = len(tris)
    z = np.zeros((n, 3)) if depths is None else np.repeat(np.asarray(depths, float)[:, None], 3, axis=1)
    screen = setup_snapped(tris[:, :, 0], tris[:, :, 1], z, None, None, None, width, height)
    return zbuffer(screen, backend)


def coverage_count(tris, width=W, height=H):
    return sum(triangle_coverage([p[0] for p in t], [p[1] for p in t], width, height).astype(int) for t in tris)


@pytest.mark.parametrize("backend", BACKENDS)
@given(tri=fixed_triangle(W))
def test_single_triangle_coverage_equals_reference(backend, tri):
    frags = rasterize([tri], backend=backend)
    expected = triangle_coverage([p[0] for p in tri], [p[1] for p in tri], W, H)
    np.testing.assert_array_equal(frags.covered, expected)


@pytest.mark.parametrize("backend", BACKENDS)
@given(a=fixed_point(W), c=fixed_point(W), b=fixed_point(W), d=fixed_point(W))
def test_shared_edge_partition(backend, a, b, c, d):
    """Two triangles on opposite sides of a shared edge a-c cover each pixel
    of the shared edge exactly once, and never a pixel twice."""
    side = lambda p: (c[0] - a[0]) * (p[1] - a[1]) - (c[1] - a[1]) * (p[0] - a[0])
    assume(side(b) * side(d) < 0)
    t1, t2 = (a, b, c), (a, c, d)
    count = coverage_count([t1, t2])
    assert count.max() <= 1
    # Pixels whose centre is exactly on the open shared segment a-c belong to one.
    xs = np.arange(W) * SUBPIXEL_SCALE + SUBPIXEL_SCALE // 2
    px, py = np.meshgrid(xs, xs)
    on_line = (c[0] - a[0]) * (py - a[1]) - (c[1] - a[1]) * (px - a[0]) == 0
    t = ((px - a[0]) * (c[0] - a[0]) + (py - a[1]) * (c[1] - a[1]))
    on_open_segment = on_line & (t > 0) & (t < (c[0] - a[0]) ** 2 + (c[1] - a[1]) ** 2)
    assert (count[on_open_segment] == 1).all()
    frags = rasterize([t1, t2], backend=backend)
    np.testing.assert_array_equal(frags.covered, count == 1)


@pytest.mark.parametrize("backend", BACKENDS)
@given(tri=fixed_triangle(W), shift=st.integers(0, 2))
def test_cyclic_vertex_order_invariance(backend, tri, shift):
    rotated = tri[shift:] + tri[:shift]
    reversed_ = tri[::-1]
    base = rasterize([tri], backend=backend).covered
    np.testing.assert_array_equal(rasterize([rotated], backend=backend).covered, base)
    np.testing.assert_array_equal(rasterize([reversed_], backend=backend).covered, base)


@pytest.mark.parametrize("backend", BACKENDS)
@given(tri=fixed_triangle(W), dx=st.integers(-3, 3), dy=st.integers(-3, 3))
def test_integer_translation_invariance(backend, tri, dx, dy):
    size = W + 12
    offset = 6  # keep both copies inside a larger image
    moved = [(x + (dx + offset) * SUBPIXEL_SCALE, y + (dy + offset) * SUBPIXEL_SCALE) for x, y in tri]
    placed = [(x + offset * SUBPIXEL_SCALE, y + offset * SUBPIXEL_SCALE) for x, y in tri]
    a = rasterize([placed], width=size, height=size, backend=backend).covered
    b = rasterize([moved], width=size, height=size, backend=backend).covered
    np.testing.assert_array_equal(np.roll(np.roll(a, dy, axis=0), dx, axis=1), b)


@pytest.mark.parametrize("backend", BACKENDS)
@given(tris=st.lists(fixed_triangle(W), min_size=1, max_size=6), data=st.data())
def test_nearest_triangle_equals_reference(backend, tris, data):
    """Constant, distinct depths per triangle: the visible triangle is decided
    by depth alone, so ids must match the oracle exactly."""
    depths = data.draw(st.permutations(list(range(len(tris)))))
    z = (np.asarray(depths, float) + 1) / (len(tris) + 1)
    frags = rasterize(tris, z, backend=backend)
    arr = np.asarray(tris, dtype=np.int64)
    ref_tri, ref_depth = reference_zbuffer(arr[:, :, 0], arr[:, :, 1], np.repeat(z[:, None], 3, 1), W, H)
    np.testing.assert_array_equal(frags.triangle, ref_tri)
    np.testing.assert_allclose(frags.depth[ref_tri >= 0], ref_depth[ref_tri >= 0], rtol=0, atol=1e-12)


@given(tris=st.lists(fixed_triangle(W), min_size=1, max_size=6), data=st.data())
def test_backends_agree_bit_for_bit(tris, data):
    z = np.asarray(data.draw(st.lists(st.floats(0, 1), min_size=len(tris) * 3, max_size=len(tris) * 3)))
    arr = np.asarray(tris, dtype=np.int64)
    screen = setup_snapped(arr[:, :, 0], arr[:, :, 1], z.reshape(-1, 3), None, None, None, W, H)
    a, b = zbuffer(screen, "numba"), zbuffer(screen, "numpy")
    np.testing.assert_array_equal(a.triangle, b.triangle)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.bary, b.bary)
    assert a.stats["depth_tests"] == b.stats["depth_tests"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_equal_depth_tie_goes_to_earlier_triangle(backend):
    big = ((0, 0), (W * 256, 0), (0, H * 256))
    frags = rasterize([big, big], [0.5, 0.5], backend=backend)
    assert (frags.triangle[frags.covered] == 0).all()
    frags = rasterize([big, big], [0.5, 0.25], backend=backend)
    assert (frags.triangle[frags.covered] == 1).all()


@pytest.mark.parametrize("backend", BACKENDS)
def test_top_left_rule_on_a_square_split_along_its_diagonal(backend):
    """A 4x4-pixel square from corner (0.5, 0.5) to (4.5, 4.5): its edges pass
    through pixel centres. Top and left edges are in, bottom and right out,
    and the diagonal's centres go to exactly one triangle."""
    c = lambda v: int(v * 256)
    a, b, cc, d = (c(0.5), c(0.5)), (c(4.5), c(0.5)), (c(4.5), c(4.5)), (c(0.5), c(4.5))
    frags = rasterize([(a, b, cc), (a, cc, d)], backend=backend)
    expected = np.zeros((H, W), bool)
    expected[0:4, 0:4] = True  # rows/cols 0..3: top (row 0) and left (col 0) included
    np.testing.assert_array_equal(frags.covered, expected)
    diagonal = [frags.triangle[i, i] for i in range(4)]
    assert all(t in (0, 1) for t in diagonal)


@pytest.mark.parametrize("backend", BACKENDS)
def test_perspective_barycentrics_sum_to_one_and_stay_in_range(backend):
    tri = ((10, 20), (2900, 300), (700, 3000))
    frags = rasterize([tri], backend=backend)
    b = frags.bary[frags.covered]
    np.testing.assert_allclose(b.sum(axis=1), 1.0, atol=1e-12)
    assert (b >= -1e-12).all() and (b <= 1 + 1e-12).all()


# -- Triangles wholly behind a band's farthest depth (one level of hierarchical z) ----------------

#: Wide enough that a band's box (16 rows) reaches `raster_kernels.HIDDEN_TEST_PIXELS`; two whole bands.
WIDE_W, WIDE_H = 320, 32


def _cover(z, inset=0):
    """Two triangles over the whole wide raster (a quad), corner depths z (4,)."""
    s = 256
    x0, y0, x1, y1 = -s + inset * s, -s + inset * s, (WIDE_W + 1) * s, (WIDE_H + 1) * s
    quad = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    return [(quad[0], quad[1], quad[2]), (quad[0], quad[2], quad[3])], [(z[0], z[1], z[2]), (z[0], z[2], z[3])]


def _wide_fill(layers, backend):
    tris, depths = [], []
    for z in layers:
        t, d = _cover(z)
        tris += t
        depths += d
    arr = np.asarray(tris, dtype=np.int64)
    screen = setup_snapped(arr[:, :, 0], arr[:, :, 1], np.asarray(depths, float), None, None, None, WIDE_W, WIDE_H)
    return zbuffer(screen, backend), zbuffer_visible_stats(screen)


def zbuffer_visible_stats(screen):
    from rasterizer.visibility.zbuffer import zbuffer_visible

    return zbuffer_visible(screen, "numba")[2]


def test_layers_behind_the_first_are_counted_but_not_tested():
    """Near to far: every later layer is wholly behind the first; its tests
    are spared and still counted, and the image is the NumPy backend's."""
    layers = [(0.2, 0.25, 0.3, 0.2), (0.5, 0.5, 0.5, 0.5), (0.31, 0.9, 0.8, 0.7)]
    (a, stats), (b, _) = _wide_fill(layers, "numba"), _wide_fill(layers, "numpy")
    np.testing.assert_array_equal(a.triangle, b.triangle)
    np.testing.assert_array_equal(a.depth, b.depth)
    assert stats["depth_tests"] == b.stats["depth_tests"] == 3 * WIDE_W * WIDE_H
    assert stats["depth_tests_spared"] == 2 * WIDE_W * WIDE_H
    assert set(np.unique(a.triangle)) == {0, 1}


def test_far_to_near_and_touching_layers_are_tested():
    """Far to near every layer passes; behind a front layer of constant depth
    (stored exactly), a layer whose nearest corner touches it, or lies
    within the depth rounding above it, is tested, not skipped: the same
    pixels as the NumPy backend."""
    far_to_near = [(0.9, 0.9, 0.9, 0.9), (0.6, 0.7, 0.6, 0.5), (0.2, 0.25, 0.3, 0.2)]
    touching = [(0.3, 0.3, 0.3, 0.3), (0.3, 0.6, 0.6, 0.6), (0.3 + 2**-54, 0.6, 0.6, 0.6)]
    for layers in (far_to_near, touching):
        (a, stats), (b, _) = _wide_fill(layers, "numba"), _wide_fill(layers, "numpy")
        np.testing.assert_array_equal(a.triangle, b.triangle)
        np.testing.assert_array_equal(a.depth, b.depth)
        assert stats["depth_tests"] == b.stats["depth_tests"]
        assert stats["depth_tests_spared"] == 0


@given(layers=st.lists(st.tuples(*[st.floats(0, 1)] * 4), min_size=1, max_size=5))
def test_skipping_hidden_layers_keeps_the_numpy_backends_pixels(layers):
    (a, stats), (b, _) = _wide_fill(layers, "numba"), _wide_fill(layers, "numpy")
    np.testing.assert_array_equal(a.triangle, b.triangle)
    np.testing.assert_array_equal(a.depth, b.depth)
    assert stats["depth_tests"] == b.stats["depth_tests"]
