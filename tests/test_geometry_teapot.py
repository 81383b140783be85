"""The Utah teapot: data, counts, no cracks, open boundaries only where the data has them, outward normals."""

from __future__ import annotations

from collections import Counter
from importlib import resources

import numpy as np
import pytest

from rasterizer.geometry.mesh import Mesh
from rasterizer.geometry.primitives import tetra_sphere
from rasterizer.geometry.teapot import (
    N_PATCHES,
    Y_UP_FROM_DATA,
    bernstein,
    bernstein_derivative,
    boundary_curves,
    control_points,
    evaluate_patches,
    patch_parts,
    read_bpt,
    shared_curves,
    teapot,
    weld,
)


@pytest.fixture(scope="module")
def pot8() -> Mesh:
    return teapot(8)


def directed_edges(mesh: Mesh) -> list[tuple[int, int]]:
    edges = []
    for f in range(mesh.n_faces):
        face = mesh.face(f).tolist()
        edges += list(zip(face, face[1:] + face[:1]))
    return edges


def boundary_edges(mesh: Mesh) -> list[tuple[int, int]]:
    directed = set(directed_edges(mesh))
    return [e for e in directed if (e[1], e[0]) not in directed]


def winding_numbers(queries: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Generalized winding number (Jacobson et al. 2013) of triangles (T, 3, 3) at points (Q, 3).

    Sum of the signed solid angles (Van Oosterom-Strackee) over 4 pi: 1
    inside and 0 outside a closed outward-wound surface, and across any
    single sheet it drops by 1 stepping to the side its normal points to.
    """
    out = np.empty(len(queries))
    for start in range(0, len(queries), 256):
        q = queries[start : start + 256, None, :]
        a, b, c = (corners[None, :, i, :] - q for i in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
        det = np.einsum("qtk,qtk->qt", a, np.cross(b, c))
        dot = lambda u, v: np.einsum("qtk,qtk->qt", u, v)  # noqa: E731
        den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb
        out[start : start + 256] = (2.0 * np.arctan2(det, den)).sum(axis=1) / (4.0 * np.pi)
    return out


# --- the data ----------------------------------------------------------------


def test_data_file_format():
    text = (resources.files("rasterizer") / "data" / "teapot.bpt").read_text()
    patches, points = read_bpt(text)
    assert patches.shape == (32, 16) and points.shape == (306, 3)
    assert patches.min() == 0 and patches.max() == 305
    nets = control_points()
    assert nets.shape == (N_PATCHES, 4, 4, 3) == (32, 4, 4, 3)
    # z up in the data: the bottom on z = 0, the knob's top at z = 3.15.
    assert points[:, 2].min() == 0.0 and points[:, 2].max() == 3.15


def test_read_bpt_rejects_malformed_data():
    with pytest.raises(ValueError):
        read_bpt("1\n1,2,3\n3\n0,0,0\n1,1,1\n2,2,2\n")
    with pytest.raises(ValueError):
        read_bpt("1\n" + ",".join(["9"] * 16) + "\n1\n0,0,0\n")
    with pytest.raises(ValueError):
        read_bpt("")


def test_bernstein_basis():
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(bernstein(t).sum(axis=1), 1.0)
    np.testing.assert_allclose(bernstein_derivative(t).sum(axis=1), 0.0, atol=1e-14)
    np.testing.assert_array_equal(bernstein(np.array([0.0, 1.0])), [[1, 0, 0, 0], [0, 0, 0, 1]])
    h = 1e-6
    numeric = (bernstein(t[1:-1] + h) - bernstein(t[1:-1] - h)) / (2 * h)
    np.testing.assert_allclose(bernstein_derivative(t[1:-1]), numeric, atol=1e-8)


def test_patch_corners_interpolate_control_corners():
    nets = control_points()
    s, _, _ = evaluate_patches(nets, np.array([0.0, 1.0]), np.array([0.0, 1.0]))
    np.testing.assert_array_equal(s, nets[:, [0, 3]][:, :, [0, 3]])


def test_parts_and_unshared_curves():
    nets = control_points()
    parts = patch_parts(nets)
    # rim + body + bottom, handle, spout, lid.
    assert parts.tolist() == [0] * 12 + [1] * 4 + [2] * 4 + [3] * 8 + [0] * 4
    unshared = ~shared_curves(nets)
    collapsed = np.all(boundary_curves(nets) == boundary_curves(nets)[:, :, :1], axis=(2, 3))
    open_sides = sorted(zip(*np.nonzero(unshared & ~collapsed)))
    # Side 0 is u = 0, side 1 is u = 1. Open: the rim's inner lip, the
    # handle's and the spout's two ends, the lid's outer edge.
    expected = (
        [(p, 0) for p in range(0, 4)]
        + [(12, 0), (13, 0), (14, 1), (15, 1)]
        + [(16, 0), (17, 0), (18, 1), (19, 1)]
        + [(p, 1) for p in range(24, 28)]
    )
    assert [(int(p), int(s)) for p, s in open_sides] == expected
    # The poles: the knob's top and the bottom's centre.
    assert sorted(zip(*np.nonzero(collapsed))) == [(p, 0) for p in range(20, 24)] + [(p, 0) for p in range(28, 32)]


# --- counts and placement ----------------------------------------------------


@pytest.mark.parametrize("level", [1, 2, 3, 5, 8])
def test_face_counts(level):
    mesh = teapot(level)
    sizes = np.diff(mesh.face_offsets)
    # 32 level^2 quads, of which the 8 level touching a pole (4 knob and 4
    # bottom patches) keep 3 corners. Only at level 1 do faces collapse
    # entirely: the spout tip's two quads, whose corners are collinear.
    dropped = 2 if level == 1 else 0
    assert mesh.n_faces == 32 * level**2 - dropped
    assert np.sum(sizes == 3) == 8 * level and np.all((sizes == 3) | (sizes == 4))
    assert len(mesh.triangles) == 2 * (32 * level**2 - dropped) - 8 * level
    assert np.all(np.linalg.norm(mesh.face_normals, axis=1) > 0.5), "a zero-area face survived"


def test_level_1_drops_only_the_flat_spout_tip():
    mesh = teapot(1)
    assert mesh.n_faces == 30
    centroids = np.array([mesh.positions[mesh.face(f)].mean(axis=0) for f in range(mesh.n_faces)])
    assert not np.any(centroids[:, 0] > 2.9)  # nothing left beyond the spout's root patches
    assert np.all(np.linalg.norm(mesh.face_normals, axis=1) > 0.5)
    # (Level 1 is too coarse for a manifold: the two mirror halves of the
    # handle both become the same flat quad in the symmetry plane.)


def test_vertex_count_is_one_per_distinct_point_per_part():
    level = 4
    mesh = teapot(level)
    t = np.arange(level + 1) / level
    s = evaluate_patches(control_points(), t, t)[0] @ Y_UP_FROM_DATA.T
    parts = np.repeat(patch_parts(control_points()), (level + 1) ** 2)
    keys = np.column_stack([np.round(s.reshape(-1, 3), 9), parts])
    assert mesh.n_vertices == len(np.unique(keys, axis=0))


def test_y_up_bounding_box(pot8):
    lo, hi = pot8.positions.min(axis=0), pot8.positions.max(axis=0)
    assert lo[1] == 0.0 and hi[1] == pytest.approx(3.15)  # bottom on y = 0, knob on top
    assert lo[0] == pytest.approx(-3.0)  # handle toward -x
    assert 3.4 < hi[0] < 3.45  # spout tip toward +x
    np.testing.assert_allclose([lo[2], hi[2]], [-2.0, 2.0])  # the body's widest circle, radius 2
    assert np.linalg.det(Y_UP_FROM_DATA) == 1.0  # a rotation: handedness kept
    np.testing.assert_array_equal(Y_UP_FROM_DATA @ [0, 0, 1], [0, 1, 0])  # data up -> world up
    # The spout tip is the highest point beyond the body.
    tip = pot8.positions[pot8.positions[:, 0] > 3.0]
    assert tip[:, 1].min() > 2.0


# --- no cracks ---------------------------------------------------------------


@pytest.mark.parametrize("level", [2, 3, 8])
def test_no_cracks_boundary_only_on_unshared_curves(level):
    mesh = teapot(level)
    directed = Counter(directed_edges(mesh))
    # Consistent winding across every seam: no directed edge twice.
    assert max(directed.values()) == 1
    undirected = Counter(tuple(sorted(e)) for e in directed)
    assert max(undirected.values()) <= 2

    # Every open edge lies on a patch side no other patch has (sampled at the
    # same parameters), and every segment of those sides is an open edge.
    nets = control_points()
    unshared = ~shared_curves(nets)
    curves = boundary_curves(nets)
    collapsed = np.all(curves == curves[:, :, :1], axis=(2, 3))
    t = np.arange(level + 1) / level
    samples = [
        (bernstein(t) @ curves[p, side]) @ Y_UP_FROM_DATA.T
        for p, side in zip(*np.nonzero(unshared & ~collapsed))
    ]
    assert len(samples) == 16
    expected = {(c, k) for c in range(len(samples)) for k in range(level)}  # segment k of curve c
    points = np.concatenate(samples)
    curve_of = np.repeat(np.arange(len(samples)), level + 1)
    index_of = np.tile(np.arange(level + 1), len(samples))
    found = set()
    for a, b in boundary_edges(mesh):
        ia = np.flatnonzero(np.linalg.norm(points - mesh.positions[a], axis=1) < 1e-9)
        ib = np.flatnonzero(np.linalg.norm(points - mesh.positions[b], axis=1) < 1e-9)
        segment = None
        for i in ia:
            for j in ib:
                if curve_of[i] == curve_of[j] and abs(index_of[i] - index_of[j]) == 1:
                    segment = (curve_of[i], min(index_of[i], index_of[j]))
        assert segment is not None, f"open edge {mesh.positions[[a, b]]} off the unshared curves: a crack"
        found.add(segment)
    assert found == expected
    assert len(boundary_edges(mesh)) == 16 * level


# --- orientation and normals -------------------------------------------------


def test_winding_number_helper_on_a_sphere():
    sphere = tetra_sphere(2)
    corners = sphere.positions[sphere.triangles]
    w = winding_numbers(np.array([[0.0, 0.0, 0.0], [0.3, -0.2, 0.1], [3.0, 0.0, 0.0]]), corners)
    np.testing.assert_allclose(w, [1.0, 1.0, 0.0], atol=1e-9)


def test_every_face_faces_outward():
    """Stepping off any triangle along its normal lowers the winding number by one: outward on all 32 patches."""
    mesh = teapot(4)
    corners = mesh.positions[mesh.triangles]
    centroid = corners.mean(axis=1)
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    eps = 1e-4
    jump = winding_numbers(centroid - eps * normal, corners) - winding_numbers(centroid + eps * normal, corners)
    assert np.all(jump > 0.9), f"{np.sum(jump <= 0.9)} triangles face inward"
    # And the inside of the pot is inside: the winding number there is about 1.
    w = winding_numbers(np.array([[0.0, 1.2, 0.0], [0.0, 1.2, 6.0], [0.0, 2.8, 0.0]]), corners)
    assert w[0] > 0.95 and abs(w[1]) < 0.05 and w[2] > 0.95  # body, outside, inside the lid


def test_face_winding_agrees_with_face_normals(pot8):
    a, b, c = (pot8.positions[pot8.triangles[:, i]] for i in range(3))
    tri_normal = np.cross(b - a, c - a)
    assert np.all(np.einsum("ij,ij->i", tri_normal, pot8.face_normals[pot8.triangle_face]) > 0)


@pytest.mark.parametrize("level", [1, 2, 4, 8, 16])
def test_vertex_normals_unit_and_finite(level):
    mesh = teapot(level)
    assert np.all(np.isfinite(mesh.normals))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(mesh.face_normals, axis=1), 1.0, atol=1e-12)


def test_vertex_normals_point_outward():
    mesh = teapot(6)
    corners = mesh.positions[mesh.triangles]
    skip = np.zeros(mesh.n_vertices, dtype=bool)
    # Open edges have only half a surface around them, and the body's vertex
    # at (-2, 0.9, 0) has the handle's open end passing through it.
    skip[np.array(boundary_edges(mesh)).reshape(-1)] = True
    _, index, count = np.unique(mesh.positions, axis=0, return_inverse=True, return_counts=True)
    skip |= count[index.reshape(-1)] > 1
    assert skip.sum() < 0.15 * mesh.n_vertices
    p = mesh.positions[~skip]
    n = mesh.normals[~skip]
    eps = 1e-4
    jump = winding_numbers(p - eps * n, corners) - winding_numbers(p + eps * n, corners)
    assert np.all(jump > 0.5)


def test_body_normals_point_away_from_the_axis(pot8):
    p, n = pot8.positions, pot8.normals
    body = (np.abs(p[:, 2]) > 1.0) & (p[:, 1] > 0.3) & (p[:, 1] < 2.3)  # clear of the spout and handle
    assert body.sum() > 50
    radial = p[body] * [1.0, 0.0, 1.0]
    assert np.all(np.einsum("ij,ij->i", n[body], radial) > 0)


def test_pole_normals(pot8):
    p, n = pot8.positions, pot8.normals
    top = np.flatnonzero(np.all(np.isclose(p, [0.0, 3.15, 0.0]), axis=1))
    bottom = np.flatnonzero(np.all(np.isclose(p, [0.0, 0.0, 0.0]), axis=1))
    assert len(top) == 1 and len(bottom) == 1
    np.testing.assert_allclose(n[top[0]], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(n[bottom[0]], [0, -1, 0], atol=1e-12)


def test_vertex_normals_match_patch_derivatives(pot8):
    """Away from the poles the vertex normal is the analytic -(dS/du x dS/dv) of the patches there."""
    level = 8
    t = np.arange(level + 1) / level
    s, su, sv = (a @ Y_UP_FROM_DATA.T for a in evaluate_patches(control_points(), t, t))
    s, normal = s.reshape(-1, 3), -np.cross(su, sv).reshape(-1, 3)
    regular = np.linalg.norm(normal, axis=1) > 1e-6
    normal = normal[regular] / np.linalg.norm(normal[regular], axis=1, keepdims=True)
    dots = []
    for point, expected in zip(s[regular], normal):
        near = np.flatnonzero(np.linalg.norm(pot8.positions - point, axis=1) < 1e-9)
        dots.append(max(pot8.normals[v] @ expected for v in near))
    # Seams are smooth (G1) in Newell's data, so averaging the patches' normals moves them very little.
    assert min(dots) > 0.99


def test_weld_does_not_depend_on_grid_walls():
    tol = 1.0
    pts = np.array(
        [
            [0.5 - 1e-12, 7.0, 0.0], [0.5 + 1e-12, 7.0, 0.0],  # straddle a wall of the unshifted grid
            [2.0, 0.0 - 1e-13, 1.0 - 1e-13], [2.0, 0.0, 1.0],  # straddle walls of the shifted grid
            [10.0, 10.0, 10.0],
            [13.0, 10.0, 10.0],
        ]
    )  # fmt: skip
    vertex_of, first = weld(pts, tol)
    assert vertex_of[0] == vertex_of[1] and vertex_of[2] == vertex_of[3]
    assert len(set(vertex_of.tolist())) == 4
    assert np.array_equal(first[vertex_of[[0, 2, 4, 5]]], [0, 2, 4, 5])
    # Groups keep coincident points apart.
    vertex_of, _ = weld(pts[[0, 1]], tol, groups=np.array([0, 1]))
    assert vertex_of[0] != vertex_of[1]


def test_level_validation():
    with pytest.raises(ValueError):
        teapot(0)
    mesh = teapot(32)
    assert mesh.n_faces == 32 * 32**2
