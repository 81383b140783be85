"""Newell face normals and averaged vertex normals: direction, weighting, degeneracy, no NaN."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rasterizer.geometry.build import mesh_from_packed, mesh_from_polygons, pack_faces
from rasterizer.geometry.normals import (
    WEIGHTINGS,
    corner_angles,
    face_and_vertex_normals,
    polygon_areas,
    polygon_normals,
    vertex_normals,
)
from rasterizer.geometry.primitives import cube, plane, tetra_sphere, uv_sphere
from rasterizer.geometry.triangulate import triangulate


def rotation(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def packed(*faces):
    return pack_faces(list(faces))


# --- polygon normals ---------------------------------------------------------


def test_newell_normal_of_ccw_square_is_plus_z():
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    idx, off = packed((0, 1, 2, 3), (3, 2, 1, 0))
    np.testing.assert_allclose(polygon_normals(p, idx, off), [[0, 0, 1], [0, 0, -1]])
    np.testing.assert_allclose(polygon_areas(p, idx, off), [1.0, 1.0])


@given(
    st.integers(3, 12),
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1),
    st.floats(0, 2 * np.pi),
    st.sampled_from([0.0, 1e4, 1e7]),
    st.floats(1e-3, 1e3),
)
def test_newell_normal_of_rotated_concave_polygon(k, axis, angle, far, scale):
    """Concave star polygon in the xy plane, rotated and moved far away: normal = R z, area kept."""
    a = 2 * np.pi * np.arange(2 * k) / (2 * k)
    r = np.where(np.arange(2 * k) % 2 == 0, 1.0, 0.3) * scale
    xy = np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros(2 * k)])
    R = rotation(axis, angle)
    p = xy @ R.T + far
    idx, off = np.arange(2 * k), np.array([0, 2 * k])
    n = polygon_normals(p, idx, off)[0]
    # Rounding the far-away corners costs about one ulp of `far` per coordinate.
    tol = 1e-12 + 1e-13 * far / scale
    np.testing.assert_allclose(n, R[:, 2], atol=tol)
    x, y = xy[:, 0], xy[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    np.testing.assert_allclose(polygon_areas(p, idx, off)[0], area, rtol=tol)


@pytest.mark.parametrize(
    "points",
    [
        [[0, 0, 0], [0, 0, 0], [0, 0, 0]],
        [[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]],
        [[5, 5, 5], [5, 5, 5], [6, 5, 5]],
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0]],  # folds back onto itself
    ],
)
def test_degenerate_faces_get_zero_normal(points):
    p = np.array(points, dtype=float)
    k = len(p)
    n = polygon_normals(p, np.arange(k), np.array([0, k]))
    assert np.all(np.isfinite(n))
    np.testing.assert_array_equal(n, 0.0)


def test_general_path_matches_uniform_path():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(40, 3))
    quads = rng.integers(0, 40, (25, 4))
    idx, off = quads.reshape(-1), np.arange(26) * 4
    uniform = polygon_normals(p, idx, off)
    # The same quads next to a triangle take the per-corner path.
    idx2 = np.concatenate([idx, [0, 1, 2]])
    off2 = np.concatenate([off, [off[-1] + 3]])
    mixed = polygon_normals(p, idx2, off2)
    np.testing.assert_allclose(mixed[:-1], uniform, atol=1e-12)
    np.testing.assert_allclose(
        corner_angles(p, idx2, off2)[:-3], corner_angles(p, idx, off), atol=1e-12
    )


def test_corner_angles_of_a_square_and_a_triangle():
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    idx, off = packed((0, 1, 2, 3), (0, 1, 2))
    angles = corner_angles(p, idx, off)
    np.testing.assert_allclose(angles[:4], np.pi / 2)
    np.testing.assert_allclose(angles[4:], [np.pi / 4, np.pi / 2, np.pi / 4])


# --- vertex normals ----------------------------------------------------------


def test_uniform_weighting_is_the_seed_plain_average():
    """Seed 004: the normalized average of the normals of the polygons sharing the vertex."""
    # Vertex 0 shared by a triangle in the xy plane and one in the xz plane.
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    idx, off = packed((0, 1, 2), (0, 3, 1))
    fn = polygon_normals(p, idx, off)
    np.testing.assert_allclose(fn, [[0, 0, 1], [0, 1, 0]])
    vn = vertex_normals(p, idx, off, fn, weighting="uniform")
    np.testing.assert_allclose(vn[0], np.array([0, 1, 1]) / np.sqrt(2))
    np.testing.assert_allclose(vn[2], [0, 0, 1])


def test_area_and_angle_weighting():
    # A big and a small triangle sharing vertex 0 at the same corner angle (pi/2).
    p = np.array([[0, 0, 0], [4, 0, 0], [0, 4, 0], [0, 0, 1], [0, -1, 0]], dtype=float)
    idx, off = packed((0, 1, 2), (0, 3, 4))
    fn = polygon_normals(p, idx, off)
    np.testing.assert_allclose(fn, [[0, 0, 1], [1, 0, 0]])
    np.testing.assert_allclose(vertex_normals(p, idx, off, fn, "angle")[0], np.array([1, 0, 1]) / np.sqrt(2))
    big, small = 8.0, 0.5
    expected = np.array([small, 0, big]) / np.hypot(small, big)
    np.testing.assert_allclose(vertex_normals(p, idx, off, fn, "area")[0], expected)


@pytest.mark.parametrize("mesh", [cube(1.0), uv_sphere(7, 5), plane(2.0, 3)], ids=["cube", "uv", "plane"])
def test_angle_weighting_is_invariant_to_triangulation(mesh):
    """Thürmer-Wüthrich: splitting polygons into triangles leaves the vertex normals unchanged."""
    p, idx, off = mesh.positions, mesh.face_indices, mesh.face_offsets
    fn = polygon_normals(p, idx, off)
    polys = vertex_normals(p, idx, off, fn, "angle")
    tris, _ = triangulate(p, idx, off)
    tri_off = np.arange(len(tris) + 1) * 3
    tri_normals = vertex_normals(p, tris.reshape(-1), tri_off, polygon_normals(p, tris.reshape(-1), tri_off), "angle")
    np.testing.assert_allclose(tri_normals, polys, atol=1e-12)
    # The plain average is not invariant: on the welded cube a corner's three
    # quads become 3 to 6 triangles.
    if mesh.n_vertices == 24:
        _, weld = np.unique(p, axis=0, return_inverse=True)
        w_idx, w_tris = weld.reshape(-1)[idx], weld.reshape(-1)[tris.reshape(-1)]
        corners = p[np.unique(weld.reshape(-1), return_index=True)[1]]
        by_angle = vertex_normals(corners, w_tris, tri_off, polygon_normals(corners, w_tris, tri_off), "angle")
        np.testing.assert_allclose(by_angle, corners / np.linalg.norm(corners, axis=1, keepdims=True), atol=1e-12)
        plain = vertex_normals(corners, w_tris, tri_off, polygon_normals(corners, w_tris, tri_off), "uniform")
        assert not np.allclose(plain, by_angle)
        plain_quads = vertex_normals(corners, w_idx, off, polygon_normals(corners, w_idx, off), "uniform")
        np.testing.assert_allclose(plain_quads, by_angle, atol=1e-12)


def test_sphere_vertex_normals_are_close_to_radial():
    mesh = tetra_sphere(4)
    p, idx, off = mesh.positions, mesh.face_indices, mesh.face_offsets
    for weighting in WEIGHTINGS:
        vn = vertex_normals(p, idx, off, polygon_normals(p, idx, off), weighting)
        assert np.min(np.einsum("ij,ij->i", vn, p)) > 0.99


def test_fallbacks_never_nan():
    p = np.array(
        [
            [0, 0, 0], [1, 0, 0], [0, 1, 0],  # a proper triangle
            [5, 5, 5],  # isolated vertex
            [7, 0, 0], [8, 0, 0], [9, 0, 0],  # only in a degenerate face
            [0, 0, 3], [1, 0, 3], [0, 1, 3],  # a two-sided sheet: normals cancel
            [7, 0, 1],
        ],
        dtype=float,
    )  # fmt: skip
    idx, off = packed((0, 1, 2), (4, 5, 6), (7, 8, 9), (7, 9, 8), (4, 10, 5))
    fn = polygon_normals(p, idx, off)
    np.testing.assert_array_equal(fn[1], 0.0)
    for weighting in WEIGHTINGS:
        vn = vertex_normals(p, idx, off, fn, weighting)
        assert np.all(np.isfinite(vn))
        np.testing.assert_allclose(np.linalg.norm(vn, axis=1), 1.0)
        np.testing.assert_allclose(vn[3], [0, 0, 1])  # isolated: +z
        np.testing.assert_allclose(vn[6], [0, 0, 1])  # only a degenerate face: +z
        # Cancelling sheet: the normal of one of its faces.
        assert any(np.allclose(vn[7], n) for n in (fn[2], fn[3]))
        # Vertex 4 touches the degenerate face and face 4 (in the xz plane): face 4's normal.
        np.testing.assert_allclose(fn[4], [0, 1, 0])
        np.testing.assert_allclose(vn[4], fn[4])


def test_unknown_weighting_is_rejected():
    mesh = cube()
    with pytest.raises(ValueError):
        vertex_normals(mesh.positions, mesh.face_indices, mesh.face_offsets, mesh.face_normals, "median")


def test_face_and_vertex_normals_match_the_separate_functions():
    mesh = uv_sphere(9, 6)
    p, idx, off = mesh.positions, mesh.face_indices, mesh.face_offsets
    fn, vn = face_and_vertex_normals(p, idx, off, "area")
    np.testing.assert_array_equal(fn, polygon_normals(p, idx, off))
    np.testing.assert_array_equal(vn, vertex_normals(p, idx, off, fn, "area"))


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@given(
    arrays(np.float64, st.tuples(st.integers(1, 12), st.just(3)), elements=st.one_of(finite, st.just(0.0))),
    st.data(),
)
def test_random_meshes_give_finite_unit_normals(positions, data):
    """Arbitrary (often degenerate) polygons: face normals unit or zero, vertex normals unit, never NaN."""
    v = len(positions)
    faces = data.draw(st.lists(st.lists(st.integers(0, v - 1), min_size=3, max_size=7), min_size=1, max_size=10))
    idx, off = pack_faces(faces)
    fn = polygon_normals(positions, idx, off)
    assert np.all(np.isfinite(fn))
    lengths = np.linalg.norm(fn, axis=1)
    assert np.all((lengths == 0.0) | np.isclose(lengths, 1.0))
    for weighting in WEIGHTINGS:
        vn = vertex_normals(positions, idx, off, fn, weighting)
        assert np.all(np.isfinite(vn))
        np.testing.assert_allclose(np.linalg.norm(vn, axis=1), 1.0)
    mesh = mesh_from_packed(positions, idx, off)
    assert np.all(np.isfinite(mesh.normals)) and len(mesh.triangles) == sum(len(f) - 2 for f in faces)


def test_mesh_from_polygons_normals_default_to_angle_weighting():
    mesh = uv_sphere(6, 4)
    rebuilt = mesh_from_polygons(mesh.positions, [tuple(mesh.face(f)) for f in range(mesh.n_faces)])
    expected = vertex_normals(mesh.positions, mesh.face_indices, mesh.face_offsets, mesh.face_normals, "angle")
    np.testing.assert_allclose(rebuilt.normals, expected)
