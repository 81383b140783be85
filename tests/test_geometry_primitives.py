"""Primitives and the Mesh builders: counts, watertightness, winding, normals, dispatch."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from types import MappingProxyType, SimpleNamespace

import numpy as np
import pytest

from rasterizer.geometry.build import mesh_from_packed, mesh_from_polygons, mesh_from_spec, pack_faces
from rasterizer.geometry.mesh import Mesh
from rasterizer.geometry.normals import polygon_areas
from rasterizer.geometry.primitives import PRIMITIVE_BUILDERS, cube, plane, tetra_sphere, uv_sphere
from rasterizer.scene.schema import PRIMITIVES, MeshSpec


def directed_edges(mesh: Mesh) -> list[tuple[int, int]]:
    edges = []
    for f in range(mesh.n_faces):
        face = mesh.face(f).tolist()
        edges += list(zip(face, face[1:] + face[:1]))
    return edges


def assert_closed_and_consistent(mesh: Mesh) -> None:
    """Watertight: every edge in exactly two faces, walked once each way (consistent winding)."""
    directed = Counter(directed_edges(mesh))
    assert max(directed.values()) == 1, "a directed edge repeats: neighbouring faces disagree on winding"
    for a, b in directed:
        assert (b, a) in directed, f"edge {(a, b)} has no opposite: a crack or boundary"


def face_centroids(mesh: Mesh) -> np.ndarray:
    return np.array([mesh.positions[mesh.face(f)].mean(axis=0) for f in range(mesh.n_faces)])


def assert_mesh_invariants(mesh: Mesh) -> None:
    sizes = np.diff(mesh.face_offsets)
    assert mesh.face_offsets[0] == 0 and mesh.face_offsets[-1] == len(mesh.face_indices)
    assert len(mesh.triangles) == (sizes - 2).sum()
    assert np.array_equal(np.bincount(mesh.triangle_face, minlength=mesh.n_faces), sizes - 2)
    assert mesh.positions.dtype == np.float64 and mesh.positions.shape[1] == 3
    for a in (mesh.face_indices, mesh.face_offsets, mesh.triangles, mesh.triangle_face):
        assert a.dtype == np.int64
    assert np.all(np.isfinite(mesh.normals))
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-12)
    assert np.all(np.isfinite(mesh.face_normals))


# --- tetrahedron sphere ------------------------------------------------------


@pytest.mark.parametrize("n", range(6))
def test_tetra_sphere_counts_and_topology(n):
    mesh = tetra_sphere(n, radius=2.5)
    assert mesh.n_faces == 4 * 4**n
    assert mesh.n_vertices == 2 + 2 * 4**n
    assert_mesh_invariants(mesh)
    assert_closed_and_consistent(mesh)
    edges = {tuple(sorted(e)) for e in directed_edges(mesh)}
    assert mesh.n_vertices - len(edges) + mesh.n_faces == 2  # Euler: a sphere


@pytest.mark.parametrize("n", [0, 1, 3])
def test_tetra_sphere_on_sphere_outward_analytic_normals(n):
    r = 0.75
    mesh = tetra_sphere(n, radius=r)
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), r, rtol=1e-14)
    np.testing.assert_allclose(mesh.normals, mesh.positions / r, atol=1e-14)
    assert np.all(np.einsum("ij,ij->i", mesh.face_normals, face_centroids(mesh)) > 0)
    # Every triangle is one face and keeps its winding.
    assert np.array_equal(mesh.triangles, mesh.face_indices.reshape(-1, 3))


def test_tetra_sphere_starts_from_seed_tetrahedron():
    mesh = tetra_sphere(0)
    # Seed 004: four vertices on the unit sphere, (0, 0, 1) among them, all
    # pairwise at the tetrahedral angle (cos = -1/3).
    assert any(np.allclose(p, [0, 0, 1]) for p in mesh.positions)
    g = mesh.positions @ mesh.positions.T
    np.testing.assert_allclose(g[~np.eye(4, dtype=bool)], -1.0 / 3.0, atol=1e-15)


def test_tetra_sphere_converges_to_sphere_area():
    areas = [polygon_areas(m.positions, m.face_indices, m.face_offsets).sum() for m in map(tetra_sphere, (3, 5))]
    assert areas[0] < areas[1] < 4 * np.pi
    assert abs(areas[1] - 4 * np.pi) / (4 * np.pi) < 0.005


def test_tetra_sphere_rejects_bad_parameters():
    with pytest.raises(ValueError):
        tetra_sphere(-1)
    with pytest.raises(ValueError):
        tetra_sphere(1, radius=0.0)


# --- uv sphere ---------------------------------------------------------------


@pytest.mark.parametrize("segments,rings", [(3, 2), (4, 3), (8, 4), (32, 16), (7, 5)])
def test_uv_sphere(segments, rings):
    r = 1.5
    mesh = uv_sphere(segments, rings, radius=r)
    sizes = np.diff(mesh.face_offsets)
    assert mesh.n_vertices == 2 + (rings - 1) * segments
    assert np.sum(sizes == 3) == 2 * segments and np.sum(sizes == 4) == segments * (rings - 2)
    assert_mesh_invariants(mesh)
    assert_closed_and_consistent(mesh)
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), r, rtol=1e-14)
    np.testing.assert_allclose(mesh.normals, mesh.positions / r, atol=1e-14)
    assert np.all(np.einsum("ij,ij->i", mesh.face_normals, face_centroids(mesh)) > 0)
    # One vertex per pole, on the y axis.
    top = np.flatnonzero(np.isclose(mesh.positions[:, 1], r))
    bottom = np.flatnonzero(np.isclose(mesh.positions[:, 1], -r))
    assert len(top) == 1 and len(bottom) == 1


def test_uv_sphere_rejects_bad_parameters():
    with pytest.raises(ValueError):
        uv_sphere(2, 4)
    with pytest.raises(ValueError):
        uv_sphere(8, 1)


# --- cube and plane ----------------------------------------------------------


def test_cube():
    s = 3.0
    mesh = cube(s)
    assert mesh.n_faces == 6 and mesh.n_vertices == 24 and len(mesh.triangles) == 12
    assert np.all(np.diff(mesh.face_offsets) == 4)
    assert_mesh_invariants(mesh)
    np.testing.assert_allclose(np.abs(mesh.positions), s / 2)
    # Six distinct axis normals, outward, flat: each vertex carries its face's.
    np.testing.assert_allclose(np.sort(mesh.face_normals, axis=0).sum(axis=0), 0.0)
    assert {tuple(np.round(n).astype(int)) for n in mesh.face_normals} == {
        (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1),
    }  # fmt: skip
    np.testing.assert_allclose(np.einsum("ij,ij->i", mesh.face_normals, face_centroids(mesh)), s / 2)
    for f in range(6):
        np.testing.assert_allclose(mesh.normals[mesh.face(f)], np.tile(mesh.face_normals[f], (4, 1)))
    np.testing.assert_allclose(polygon_areas(mesh.positions, mesh.face_indices, mesh.face_offsets), s * s)
    # Welded by position, the 24 corners close into a watertight box.
    _, weld = np.unique(mesh.positions, axis=0, return_inverse=True)
    welded = Mesh(
        mesh.positions, weld.reshape(-1)[mesh.face_indices], mesh.face_offsets,
        mesh.triangles, mesh.triangle_face, mesh.normals, mesh.face_normals,
    )  # fmt: skip
    assert_closed_and_consistent(welded)


@pytest.mark.parametrize("divisions", [1, 2, 5])
def test_plane(divisions):
    s = 4.0
    mesh = plane(s, divisions)
    assert mesh.n_faces == divisions**2 and mesh.n_vertices == (divisions + 1) ** 2
    assert np.all(np.diff(mesh.face_offsets) == 4)
    assert_mesh_invariants(mesh)
    assert np.all(mesh.positions[:, 1] == 0.0)
    np.testing.assert_allclose(mesh.positions[:, [0, 2]].min(axis=0), -s / 2)
    np.testing.assert_allclose(mesh.positions[:, [0, 2]].max(axis=0), s / 2)
    np.testing.assert_allclose(mesh.face_normals, np.tile([0.0, 1.0, 0.0], (mesh.n_faces, 1)))
    np.testing.assert_allclose(mesh.normals, np.tile([0.0, 1.0, 0.0], (mesh.n_vertices, 1)))
    # Counter-clockwise seen from +y: every triangle's cross product is +y.
    a, b, c = (mesh.positions[mesh.triangles[:, i]] for i in range(3))
    assert np.all(np.cross(b - a, c - a)[:, 1] > 0)
    areas = polygon_areas(mesh.positions, mesh.face_indices, mesh.face_offsets)
    np.testing.assert_allclose(areas.sum(), s * s)
    # Interior edges are shared by two faces walked in opposite directions.
    directed = Counter(directed_edges(mesh))
    assert max(directed.values()) == 1
    boundary = [e for e in directed if (e[1], e[0]) not in directed]
    assert len(boundary) == 4 * divisions


def test_cube_and_plane_reject_bad_parameters():
    with pytest.raises(ValueError):
        cube(0.0)
    with pytest.raises(ValueError):
        plane(1.0, 0)


# --- builders ----------------------------------------------------------------


def test_every_schema_primitive_has_a_builder():
    assert set(PRIMITIVE_BUILDERS) == set(PRIMITIVES)


@pytest.mark.parametrize(
    "name,params,n_faces",
    [
        ("sphere", {"subdivisions": 2, "radius": 2.0}, 64),
        ("uv-sphere", {"segments": 6, "rings": 3, "radius": 1.0}, 18),
        ("cube", {"size": 2.0}, 6),
        ("plane", {"size": 1.0, "divisions": 3}, 9),
        ("teapot", {"level": 2}, 128),
    ],
)
def test_mesh_from_spec_primitive(name, params, n_faces):
    spec = MeshSpec(kind="primitive", primitive=name, params=MappingProxyType(params))
    mesh = mesh_from_spec(spec)
    assert mesh.n_faces == n_faces
    assert_mesh_invariants(mesh)


def test_mesh_from_spec_inline_with_ngon_and_normals():
    positions = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [1, 1, 0], [0, 2, 0]], dtype=np.float64)
    faces = ((0, 1, 2, 3, 4),)  # concave pentagon (a notch at vertex 3)
    normals = np.array([[0, 0, 3.0]] * 4 + [[0, 0, 0]])
    spec = MeshSpec(kind="inline", positions=positions, faces=faces, normals=normals)
    mesh = mesh_from_spec(spec)
    assert len(mesh.triangles) == 3
    np.testing.assert_allclose(mesh.face_normals, [[0, 0, 1]])
    # Given normals normalized; the zero-length one replaced by the computed one.
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1.0], (5, 1)))
    a, b, c = (positions[mesh.triangles[:, i]] for i in range(3))
    np.testing.assert_allclose(0.5 * np.cross(b - a, c - a)[:, 2].sum(), 3.0)
    assert np.all(np.cross(b - a, c - a)[:, 2] > 0)


def test_mesh_from_spec_file_uses_read_obj(monkeypatch, tmp_path):
    import rasterizer.scene.obj as obj_module

    seen = []

    def fake_read_obj(path):
        seen.append(path)
        return SimpleNamespace(
            positions=np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float64),
            faces=((0, 1, 2, 3),),
            normals=None,
            face_smoothing=None,
            corner_normals=None,
            normal_table=None,
        )

    monkeypatch.setattr(obj_module, "read_obj", fake_read_obj)
    path = tmp_path / "quad.obj"
    mesh = mesh_from_spec(MeshSpec(kind="file", path=path))
    assert seen == [path]
    assert mesh.n_faces == 1 and len(mesh.triangles) == 2
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1.0], (4, 1)))


def test_mesh_from_spec_file_real_obj(tmp_path: Path):
    path = tmp_path / "tri.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n")
    mesh = mesh_from_spec(MeshSpec(kind="file", path=path))
    assert mesh.n_faces == 1 and mesh.n_vertices == 4
    np.testing.assert_allclose(mesh.face_normals, [[0, 0, 1]])


def test_mesh_from_spec_rejects_unknown_kind():
    with pytest.raises(ValueError):
        mesh_from_spec(MeshSpec(kind="nonsense"))
    with pytest.raises(ValueError):
        mesh_from_spec(MeshSpec(kind="primitive", primitive="torus"))


def test_pack_faces_forms_agree():
    ragged = [(0, 1, 2), [2, 3, 4, 5], np.array([5, 6, 7])]
    idx, off = pack_faces(ragged)
    assert idx.tolist() == [0, 1, 2, 2, 3, 4, 5, 5, 6, 7] and off.tolist() == [0, 3, 7, 10]
    square = np.arange(12).reshape(3, 4)
    idx, off = pack_faces(square)
    assert idx.tolist() == list(range(12)) and off.tolist() == [0, 4, 8, 12]
    assert pack_faces([tuple(r) for r in square.tolist()])[0].tolist() == list(range(12))


def test_mesh_from_polygons_validates():
    p = np.eye(3)
    with pytest.raises(ValueError):
        mesh_from_polygons(p, [(0, 1)])
    with pytest.raises(ValueError):
        mesh_from_polygons(p, [(0, 1, 3)])
    with pytest.raises(ValueError):
        mesh_from_polygons(p[:, :2], [(0, 1, 2)])
    with pytest.raises(ValueError):
        mesh_from_polygons(p, [(0, 1, 2)], normals=np.ones((2, 3)))
    with pytest.raises(ValueError):
        mesh_from_packed(p, [0, 1, 2], [0, 2])


def test_mesh_from_polygons_handles_bad_given_normals():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float64)
    given = np.array([[0, 0, 1e300], [np.nan, 0, 0], [0, 0, 0]])
    mesh = mesh_from_polygons(p, [(0, 1, 2)], normals=given)
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1.0], (3, 1)))


def test_large_mesh_builds():
    mesh = tetra_sphere(7)  # 65536 triangles
    positions = np.tile(mesh.positions, (16, 1)) + np.repeat(np.arange(16), mesh.n_vertices)[:, None]
    faces = (mesh.face_indices.reshape(-1, 3)[None] + (np.arange(16) * mesh.n_vertices)[:, None, None]).reshape(-1, 3)
    big = mesh_from_polygons(positions, faces)  # ~1M triangles
    assert big.n_faces == 16 * 65536
    assert np.all(np.isfinite(big.normals))
