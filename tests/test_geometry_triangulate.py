"""Triangulation: k - 2 triangles that partition the polygon and keep its winding."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rasterizer.geometry.build import pack_faces
from rasterizer.geometry.triangulate import dominant_plane, ear_clip, triangulate

# --- helpers -----------------------------------------------------------------


def shoelace(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def inside(point, xy: np.ndarray) -> bool:
    """Even-odd crossing test."""
    x, y = point
    xi, yi = xy[:, 0], xy[:, 1]
    xj, yj = np.roll(xi, 1), np.roll(yi, 1)
    crosses = (yi > y) != (yj > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = xi + (y - yi) * (xj - xi) / (yj - yi)
    return bool(np.sum(crosses & (x < x_at)) % 2)


def cyclic_order(tri, k) -> bool:
    """The three local indices appear in the polygon's cyclic order."""
    a, b, c = tri
    return ((b - a) % k) + ((c - b) % k) + ((a - c) % k) == k


def random_rotation(draw_floats) -> np.ndarray:
    q = np.array(draw_floats)
    q = q / np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def check_polygon_triangulation(xy: np.ndarray, rotation=None, offset=None) -> None:
    """Triangulate the 2D polygon xy (CCW, simple), optionally embedded in 3D, and check the partition."""
    k = len(xy)
    points = np.column_stack([xy, np.zeros(k)])
    if rotation is not None:
        points = points @ rotation.T
    if offset is not None:
        points = points + offset
    tris, face = triangulate(points, np.arange(k), np.array([0, k]))
    assert tris.shape == (k - 2, 3) and tris.dtype == np.int64
    assert np.all(face == 0)
    assert all(cyclic_order(t, k) for t in tris.tolist())
    a, b, c = (xy[tris[:, i]] for i in range(3))
    signed = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    area = shoelace(xy)
    scale = np.max(np.abs(xy)) ** 2
    # Winding kept: no triangle turns against the polygon ...
    assert np.all(signed >= -1e-9 * scale)
    # ... and their areas add up to the polygon's: together with the above,
    # the triangles cover the polygon exactly once.
    np.testing.assert_allclose(signed.sum(), area, rtol=1e-9, atol=1e-12 * scale)
    # Every proper triangle lies inside (its centroid does).
    centroids = (a + b + c) / 3.0
    for centroid, s in zip(centroids, signed):
        if s > 1e-6 * scale:
            assert inside(centroid, xy)
    # In 3D the triangles keep the face's orientation too.
    pa, pb, pc = (points[tris[:, i]] for i in range(3))
    n3 = np.cross(pb - pa, pc - pa)
    newell = np.cross(points - points.mean(0), np.roll(points - points.mean(0), -1, axis=0)).sum(0)
    assert np.all(n3 @ newell >= -1e-9 * scale * np.linalg.norm(newell))


@st.composite
def star_polygons(draw, min_k=3, max_k=24, convex=False):
    """Polygons star-shaped around the origin (hence simple), counter-clockwise."""
    k = draw(st.integers(min_k, max_k))
    gaps = np.array(draw(st.lists(st.floats(1.0, 4.0), min_size=k, max_size=k)))
    angles = np.cumsum(gaps / gaps.sum() * 2 * np.pi)
    assume(np.max(gaps / gaps.sum()) < 0.45)  # every wedge under pi: origin stays in the kernel
    if convex:
        radii = np.ones(k)
    else:
        radii = np.array(draw(st.lists(st.floats(0.05, 1.0), min_size=k, max_size=k)))
    return np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])


quaternions = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1)


# --- properties --------------------------------------------------------------


@given(star_polygons())
def test_star_polygons_2d(xy):
    check_polygon_triangulation(xy)


@given(star_polygons(), quaternions, st.sampled_from([0.0, 1e3]))
def test_star_polygons_rotated_into_3d(xy, q, far):
    check_polygon_triangulation(xy, random_rotation(q), offset=np.array([far, -far, 0.5 * far]))


@given(star_polygons(convex=True), quaternions)
def test_convex_polygons(xy, q):
    check_polygon_triangulation(xy, random_rotation(q))


@given(star_polygons(), quaternions)
def test_clockwise_polygon_keeps_its_winding(xy, q):
    """Reversed vertex order is a face seen from the other side; its triangles follow it."""
    xy = xy[::-1]
    k = len(xy)
    points = np.column_stack([xy, np.zeros(k)]) @ random_rotation(q).T
    tris, _ = triangulate(points, np.arange(k), np.array([0, k]))
    a, b, c = (xy[tris[:, i]] for i in range(3))
    signed = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert np.all(signed <= 1e-12)
    np.testing.assert_allclose(signed.sum(), shoelace(xy), rtol=1e-9)


@given(star_polygons(min_k=3, max_k=12), st.integers(0, 11), st.data())
def test_cyclic_shift_gives_same_area(xy, shift, data):
    k = len(xy)
    rolled = np.roll(xy, shift % k, axis=0)
    check_polygon_triangulation(rolled)


@given(star_polygons(min_k=3, max_k=10), st.lists(st.floats(0.1, 0.9), min_size=1, max_size=8))
def test_collinear_vertices(xy, ts):
    """Vertices inserted on edges (exactly collinear) still give a partition with k - 2 triangles."""
    k = len(xy)
    out = []
    for i in range(k):
        out.append(xy[i])
        if i < len(ts):
            # t on a dyadic grid keeps the inserted point exactly on the segment.
            t = round(ts[i] * 8) / 8
            out.append(xy[i] + t * (xy[(i + 1) % k] - xy[i]))
    check_polygon_triangulation(np.array(out))


def test_comb_polygon():
    """A deeply concave comb: many reflex vertices, every ear test must look at them."""
    teeth = 40
    top = []
    for i in range(teeth):
        top += [(2 * i, 1.0), (2 * i + 1, 10.0), (2 * i + 2, 1.0)]
    xy = np.array([(2.0 * teeth, 0.0)] + top[::-1] + [(0.0, 0.0)], dtype=np.float64)
    xy = xy[::-1] if shoelace(xy) < 0 else xy
    check_polygon_triangulation(xy)


def test_spiral_polygon():
    n = 60
    t = np.linspace(0, 4 * np.pi, n)
    outer = np.column_stack([(1 + t) * np.cos(t), (1 + t) * np.sin(t)])
    inner = np.column_stack([(1.5 + t) * np.cos(t), (1.5 + t) * np.sin(t)])[::-1]
    xy = np.concatenate([outer, inner])
    xy = xy[::-1] if shoelace(xy) < 0 else xy
    check_polygon_triangulation(xy)


# --- quads and mixed meshes --------------------------------------------------


@given(star_polygons(min_k=4, max_k=4), quaternions)
def test_quads_all_quad_path(xy, q):
    check_polygon_triangulation(xy, random_rotation(q))


def test_dart_quads_split_along_inner_diagonal():
    # Reflex vertex at each position in turn.
    dart = np.array([[0, 0], [2, 1], [0, 2], [0.5, 1]], dtype=np.float64)
    for shift in range(4):
        check_polygon_triangulation(np.roll(dart, shift, axis=0))


def test_mixed_mesh_triangles_are_contiguous_per_face():
    positions = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [3, 3, 0], [2.5, 1, 0], [2, 3, 0]],
        dtype=np.float64,
    )
    faces = [(0, 1, 2), (0, 1, 2, 3), (4, 5, 6, 7, 8), (0, 2, 3), (4, 5, 6, 8, 7)[::-1]]
    idx, off = pack_faces(faces)
    tris, face = triangulate(positions, idx, off)
    assert face.tolist() == [0, 1, 1, 2, 2, 2, 3, 4, 4, 4]
    for t, f in zip(tris, face):
        assert set(t.tolist()) <= set(faces[f])
    a, b, c = (positions[tris[:, i]] for i in range(3))
    z = 0.5 * np.cross(b - a, c - a)[:, 2]
    for f, polygon in enumerate(faces):
        area = shoelace(positions[list(polygon), :2])
        # Each face's triangles turn its way and add up to its area.
        assert np.all(z[face == f] * np.sign(area) > 0)
        np.testing.assert_allclose(z[face == f].sum(), area)


def test_all_triangle_and_all_quad_fast_paths_match_general_path():
    rng = np.random.default_rng(1)
    positions = rng.random((50, 3))
    tri_faces = rng.integers(0, 50, (30, 3))
    tris, face = triangulate(positions, tri_faces.reshape(-1), np.arange(31) * 3)
    assert np.array_equal(tris, tri_faces) and np.array_equal(face, np.arange(30))
    # A planar convex quad mesh: fan a-c on every quad.
    grid = np.array([[x, y, 0.0] for y in range(3) for x in range(3)])
    quads = np.array([[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 7, 6], [4, 5, 8, 7]])
    tris, face = triangulate(grid, quads.reshape(-1), np.arange(5) * 4)
    assert tris.tolist()[:2] == [[0, 1, 4], [0, 4, 3]]
    assert face.tolist() == [0, 0, 1, 1, 2, 2, 3, 3]


# --- degenerate input --------------------------------------------------------


@pytest.mark.parametrize(
    "points",
    [
        np.zeros((5, 3)),  # all coincident
        np.column_stack([np.arange(6.0), np.zeros(6), np.zeros(6)]),  # all collinear
        np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 1, 0]], dtype=float),  # repeats
        np.array([[0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0], [0.5, 2, 0]], dtype=float),  # self-intersecting
        np.array([[np.cos(a), np.sin(a), 0] for a in np.arange(5) * 4 * np.pi / 5]),  # pentagram
    ],
)
def test_degenerate_polygons_still_give_k_minus_2_triangles(points):
    k = len(points)
    tris, face = triangulate(points, np.arange(k), np.array([0, k]))
    assert tris.shape == (k - 2, 3) and np.all(face == 0)
    assert tris.min() >= 0 and tris.max() < k
    local = ear_clip(points)
    assert local.shape == (k - 2, 3)


def test_degenerate_zero_area_triangles_have_zero_area():
    points = np.column_stack([np.arange(7.0), 2 * np.arange(7.0), np.zeros(7)])
    tris, _ = triangulate(points, np.arange(7), np.array([0, 7]))
    a, b, c = (points[tris[:, i]] for i in range(3))
    np.testing.assert_allclose(np.cross(b - a, c - a), 0.0, atol=1e-12)


def test_dominant_plane_keeps_orientation():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    for axis in range(3):
        for sign in (1, -1):
            pts = np.insert(square, axis, 0.0, axis=1)
            if sign < 0:
                pts = pts[::-1]
            normal = np.cross(pts[1] - pts[0], pts[2] - pts[1])
            xy = dominant_plane(pts)
            # CCW in 2D exactly when CCW seen from the normal: always here.
            assert shoelace(xy) > 0, (axis, sign, normal)


def test_empty_input():
    tris, face = triangulate(np.zeros((0, 3)), np.zeros(0, dtype=np.int64), np.zeros(1, dtype=np.int64))
    assert tris.shape == (0, 3) and face.shape == (0,)


def test_large_concave_polygon():
    k = 400
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    r = np.where(np.arange(k) % 2 == 0, 1.0, 0.4)
    xy = np.column_stack([r * np.cos(a), r * np.sin(a)])
    check_polygon_triangulation(xy)


@pytest.mark.parametrize("shape", ["star", "comb"])
def test_a_5000_corner_concave_face_is_covered_by_k_minus_2_triangles(shape):
    """Ear clipping a large face: the corner tree makes it about k log k
    (it was k^2 with a NumPy pass per ear test: minutes at 16,000 corners)."""
    k = 5000
    if shape == "star":  # star-shaped around the centre, not around corner 0: no fan
        a = np.linspace(0, 2 * np.pi, k, endpoint=False)
        r = np.where(np.arange(k) % 2 == 0, 1.0, 0.5)
        xy = np.column_stack([r * np.cos(a), r * np.sin(a)])
    else:  # a comb of 1249 teeth on a bar
        teeth = (k - 4) // 4
        x = np.repeat(np.arange(teeth, dtype=np.float64), 4) + np.tile([0.0, 0.0, 0.5, 0.5], teeth)
        y = np.tile([0.0, 10.0, 10.0, 0.0], teeth)
        xy = np.concatenate([[[teeth, -1.0], [teeth, 0.0]], np.column_stack([x, y])[::-1], [[0.0, -1.0]]])
        xy = xy[::-1] if shoelace(xy) < 0 else xy
    check_polygon_triangulation(xy)


def _inside_any(xy, alive, a, b, c, tol):
    """The ear test's question asked of every remaining corner (the definition `_CornerTree` answers)."""
    for p in np.flatnonzero(alive):
        if p in (a, b, c) or any(np.array_equal(xy[p], xy[q]) for q in (a, b, c)):
            continue
        if all((xy[t] - xy[s])[0] * (xy[p] - xy[s])[1] - (xy[t] - xy[s])[1] * (xy[p] - xy[s])[0] >= -tol
               for s, t in ((a, b), (b, c), (c, a))):
            return True
    return False


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([10, 40, 200]))
def test_the_corner_tree_answers_as_testing_every_corner(seed, k):
    from rasterizer.geometry.triangulate import _STRAIGHT_RELATIVE, _CornerTree

    rng = np.random.default_rng(seed)
    xy = rng.integers(-4, 5, (k, 2)).astype(np.float64)  # repeats, and corners on edges exactly
    if seed % 2:  # and corners within a few tolerances of an edge, either side
        xy = xy * 1e-3 + rng.normal(size=(k, 2)) * (seed % 5) * 1024 * np.finfo(np.float64).eps * 4e-3
    xy -= xy.mean(axis=0)
    scale2 = float(np.max(np.einsum("ij,ij->i", xy, xy)))
    tol = _STRAIGHT_RELATIVE * scale2
    tree = _CornerTree(xy, scale2)
    alive = [True] * k
    for v in rng.permutation(k)[: k // 3]:
        alive[v] = False
        tree.remove(int(v))
    for _ in range(20):
        a, b, c = (int(i) for i in rng.choice(k, 3, replace=False))
        e1, e2 = xy[b] - xy[a], xy[c] - xy[b]
        turn = float(e1[0] * e2[1] - e1[1] * e2[0])
        if turn <= tol:
            continue
        assert tree.any_inside(a, b, c, turn, tol, alive) == _inside_any(xy, np.array(alive), a, b, c, tol)


@given(star_polygons(min_k=3, max_k=14), st.lists(st.integers(0, 13), min_size=1, max_size=6))
def test_repeated_vertices(xy, repeats):
    """Consecutive duplicates (zero-length edges, common in OBJ files) do not hide reflex corners."""
    k = len(xy)
    out = []
    for i in range(k):
        out += [xy[i]] * (1 + repeats.count(i))
    check_polygon_triangulation(np.array(out))


def test_quad_with_a_corner_on_a_diagonal_avoids_the_zero_area_split():
    # c lies on the diagonal b-d: splitting there would give a zero-area half.
    quad = np.array([[0, 0], [2, 0], [1, 1], [0, 2]], dtype=np.float64)
    for shift in range(4):
        xy = np.roll(quad, shift, axis=0)
        points = np.column_stack([xy, np.zeros(4)])
        tris, _ = triangulate(points, np.arange(4), np.array([0, 4]))
        a, b, c = (xy[tris[:, i]] for i in range(3))
        signed = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
        assert np.all(signed > 0.1)


def test_ngon_with_vertex_on_fan_diagonal_is_ear_clipped_without_slivers():
    # Fanning from vertex 0 would give the zero-area triangle (0, 2, 3).
    xy = np.array([[0, 0], [2, 0], [2, 2], [1, 1], [0, 2]], dtype=np.float64)
    tris, _ = triangulate(np.column_stack([xy, np.zeros(5)]), np.arange(5), np.array([0, 5]))
    a, b, c = (xy[tris[:, i]] for i in range(3))
    signed = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert np.all(signed > 0.1) and np.isclose(signed.sum(), 3.0)
