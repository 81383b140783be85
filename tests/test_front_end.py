"""The Numba front end (transform, clip, set up per vertex and per triangle)
against the NumPy backend's whole-array passes: the same ScreenTriangles,
bit for bit, field by field, including triangles that cross the near, far
and guard-band planes, degenerate and culled ones, and non-finite vertices."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rasterizer.geometry.clipping import clip_triangles
from rasterizer.geometry.transforms import apply_homogeneous, clip_from_view
from rasterizer.scene.schema import Camera
from rasterizer.frontend.setup import setup_triangles, setup_vertices, transform_vertices

FIELDS = ("x", "y", "z", "inv_w", "area", "bias", "bbox", "bary", "source", "front")


def both_backends(clip_from_world, positions, triangles, cull, width, height):
    numpy_path = setup_triangles(
        clip_triangles(apply_homogeneous(clip_from_world, positions), triangles), width, height, cull
    )
    numba_path = setup_vertices(transform_vertices(clip_from_world, positions, width, height), triangles, cull)
    return numpy_path, numba_path


def assert_same_screen(a, b):
    for f in FIELDS:
        fa, fb = getattr(a, f), getattr(b, f)
        assert fa.dtype == fb.dtype, f
        assert fa.shape == fb.shape, (f, fa.shape, fb.shape)
        np.testing.assert_array_equal(fa, fb, err_msg=f)


def projection(fov, aspect, near, far, ortho):
    camera = Camera(fov=fov, near=near, far=far, projection="orthographic" if ortho else "perspective", height=4.0)
    return clip_from_view(camera, aspect)


@given(
    seed=st.integers(0, 2**32 - 1),
    n_vertices=st.integers(3, 60),
    n_triangles=st.integers(1, 80),
    spread=st.sampled_from([0.5, 3.0, 20.0, 400.0]),
    ortho=st.booleans(),
    size=st.sampled_from([(1, 1), (7, 5), (64, 48)]),
)
def test_numba_front_end_equals_numpy(seed, n_vertices, n_triangles, spread, ortho, size):
    rng = np.random.default_rng(seed)
    # View space straight from world: points around and behind the eye,
    # beyond the far plane and far outside the guard band.
    positions = rng.normal(size=(n_vertices, 3)) * spread
    positions[:, 2] -= spread
    if seed % 5 == 0:
        positions[rng.integers(n_vertices)] = [np.nan, 0.0, np.inf][seed % 3]
    triangles = rng.integers(0, n_vertices, size=(n_triangles, 3))
    cull = rng.random(n_triangles) < 0.5
    width, height = size
    m = projection(70.0, width / height, 0.5, 30.0, ortho)
    a, b = both_backends(m, positions, triangles, cull, width, height)
    assert_same_screen(a, b)


def test_near_plane_crossing_fan_is_kept_in_submission_order():
    """A ground plane through the eye: most triangles straddle the near plane
    and come back as fans, placed where their source triangle was."""
    xs, zs = np.meshgrid(np.linspace(-10, 10, 12), np.linspace(-10, 10, 12))
    positions = np.c_[xs.ravel(), np.full(xs.size, -0.4), zs.ravel()]
    quads = [(r * 12 + c, r * 12 + c + 1, (r + 1) * 12 + c + 1) for r in range(11) for c in range(11)]
    triangles = np.array(quads + [(a, c, c - 1) for a, _, c in quads])
    m = projection(60.0, 4 / 3, 0.1, 100.0, False)
    a, b = both_backends(m, positions, triangles, np.zeros(len(triangles), bool), 64, 48)
    cut = ~(b.bary == np.eye(3)).all(axis=(1, 2))
    assert cut.any() and not cut.all()  # some pieces were clipped, some kept whole
    assert (np.diff(b.source) >= 0).all()
    assert_same_screen(a, b)


@pytest.mark.parametrize("n", [0, 1])
def test_empty_and_single_inputs(n):
    positions = np.array([[0.0, 0.0, -2.0], [1.0, 0.0, -2.0], [0.0, 1.0, -2.0]])
    triangles = np.array([[0, 1, 2]] * n, dtype=np.int64).reshape(n, 3)
    m = projection(60.0, 1.0, 0.1, 10.0, False)
    a, b = both_backends(m, positions, triangles, np.zeros(n, bool), 16, 16)
    assert len(b) == n
    assert_same_screen(a, b)


def test_pooled_screen_arrays_have_the_layout_the_kernels_allocate():
    """`setup_kernels.screen_array_shapes` (what setup takes from the frame
    buffer pool) and `_screen_arrays` (what the clipper allocates inside
    Numba) describe the same ScreenTriangles fields."""
    from rasterizer.frontend import setup_kernels as k

    made = k._screen_arrays(5)
    planned = k.screen_array_shapes(5)
    assert [(a.shape, a.dtype) for a in made] == [(shape, np.dtype(dtype)) for shape, dtype in planned]
