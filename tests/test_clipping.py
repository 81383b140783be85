"""Homogeneous clipping: nothing behind the eye, no cracks, exact attributes."""

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from rasterizer.geometry.clipping import clip_triangles
from rasterizer.geometry.transforms import clip_from_view
from rasterizer.scene.schema import Camera
from rasterizer.frontend.setup import setup_triangles
from rasterizer.visibility.zbuffer import zbuffer

CAMERA = Camera(fov=90.0, near=0.5, far=50.0)
PROJ = clip_from_view(CAMERA, 1.0)


def to_clip(p_view):
    p = np.c_[np.asarray(p_view, float), np.ones(len(p_view))]
    return p @ PROJ.T


coord = st.floats(-6, 6, allow_nan=False)
view_point = st.tuples(coord, coord, st.floats(-8, 4, allow_nan=False))


@given(pts=st.lists(view_point, min_size=3, max_size=3))
def test_clipped_corners_are_inside_every_plane(pts):
    clipped = clip_triangles(to_clip(pts), np.array([[0, 1, 2]]))
    c = clipped.clip.reshape(-1, 4)
    x, y, z, w = c.T
    tol = 1e-9 * np.maximum(1, np.abs(w))
    assert (w > 0).all()  # perspective: near clip keeps w >= near > 0
    assert (z + w >= -tol).all() and (w - z >= -tol).all()
    # Corner barycentrics reproduce the corner from the source vertices.
    src = to_clip(pts)
    np.testing.assert_allclose(np.einsum("tkj,jc->tkc", clipped.bary, src).reshape(-1, 4), c, atol=1e-9)
    np.testing.assert_allclose(clipped.bary.sum(axis=2), 1.0, atol=1e-12)


unit = st.floats(-1, 1, allow_nan=False)


@given(
    centre=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1.5, 0.5)),
    a=st.tuples(unit, unit, unit),
    b=st.tuples(unit, unit, unit),
    scale=st.floats(0.5, 4),
)
def test_near_plane_opens_no_crack_between_neighbours(centre, a, b, scale):
    """A planar convex quad cut by the near plane, as two triangles sharing
    a diagonal: after clipping they still never cover a pixel twice, and
    no uncovered pixel sits between a pixel of each (a crack)."""
    c, a, b = np.array(centre), np.array(a) * scale, np.array(b) * scale
    normal = np.cross(a, b)
    assume(np.linalg.norm(normal) > 0.05 * scale**2)
    assume(abs(normal @ c) > 1e-3 * np.linalg.norm(normal))  # plane misses the eye
    pts = [c - a - b, c + a - b, c + a + b, c - a + b]
    clip = to_clip(pts)
    tris = np.array([[0, 1, 2], [0, 2, 3]])
    masks = []
    for t in range(2):
        part = clip_triangles(clip, tris[t : t + 1])
        masks.append(zbuffer(setup_triangles(part, 24, 24), "numba").covered)
    assert not (masks[0] & masks[1]).any()
    hole = ~(masks[0] | masks[1])
    for axis in (0, 1):
        before = [np.roll(m, 1, axis=axis) for m in masks]
        after = [np.roll(m, -1, axis=axis) for m in masks]
        crack = hole & ((before[0] & after[1]) | (before[1] & after[0]))
        inner = np.ones_like(hole)
        inner[[0, -1], :] = False
        inner[:, [0, -1]] = False
        assert not (crack & inner).any()


def test_triangle_wholly_behind_the_eye_draws_nothing():
    clipped = clip_triangles(to_clip([(0, 0, 1), (1, 0, 2), (0, 1, 3)]), np.array([[0, 1, 2]]))
    assert len(clipped) == 0


def test_triangle_through_the_eye_plane_keeps_only_the_front_part():
    pts = [(-1, -1, -2), (1, -1, -2), (0, 1, 5)]  # one vertex behind the eye
    clipped = clip_triangles(to_clip(pts), np.array([[0, 1, 2]]))
    assert len(clipped) >= 1
    w = clipped.clip[:, :, 3]
    np.testing.assert_array_less(CAMERA.near - 1e-9, w)
    # The new corners lie on the near plane z_view = -near, i.e. w = near.
    assert np.isclose(w, CAMERA.near).any()


def test_nan_vertices_are_dropped_not_drawn():
    pts = [(0, 0, -2), (np.nan, 0, -2), (0, 1, -2)]
    clipped = clip_triangles(to_clip(pts), np.array([[0, 1, 2]]))
    assert len(clipped) == 0
