"""The named primitives of a scene file: spheres, cube, plane (and the teapot).

Every primitive is centred on the origin in object space (the teapot sits on
y = 0, see `rasterizer.geometry.teapot`), wound counter-clockwise seen from
outside, and carries analytic vertex normals. `PRIMITIVE_BUILDERS` maps the
scene-file names (`rasterizer.scene.schema.PRIMITIVES`) to the builders.
"""

from __future__ import annotations

import numpy as np

from rasterizer.geometry.assemble import mesh_from_packed
from rasterizer.geometry.mesh import Mesh
from rasterizer.geometry.teapot import teapot

# Seed 004_e399e93550d2857a.txt ("Recursive Subdivision"): the regular
# tetrahedron with its four vertices on the unit sphere.
_TETRA_VERTICES = np.array(
    [
        [0.0, 0.0, 1.0],
        [0.0, 2.0 * np.sqrt(2.0) / 3.0, -1.0 / 3.0],
        [-np.sqrt(6.0) / 3.0, -np.sqrt(2.0) / 3.0, -1.0 / 3.0],
        [np.sqrt(6.0) / 3.0, -np.sqrt(2.0) / 3.0, -1.0 / 3.0],
    ]
)
# Faces wound so cross(b - a, c - a) points away from the centre.
_TETRA_FACES = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]], dtype=np.int64)


def tetra_sphere(subdivisions: int = 3, radius: float = 1.0) -> Mesh:
    """Sphere by recursive subdivision of a tetrahedron (seed 004_e399e93550d2857a.txt).

    Each step splits every triangle into four by its edge midpoints and
    pushes the midpoints out to the sphere ("normalize each bisected
    vertex"). Midpoints are shared by the two triangles of an edge, so the
    mesh stays watertight: 4 * 4**n triangles, 6 * 4**n edges and
    2 + 2 * 4**n vertices after n steps. Normals are the analytic ones, p / r.
    """
    subdivisions = int(subdivisions)
    if subdivisions < 0:
        raise ValueError("subdivisions must be >= 0")
    vertices = _TETRA_VERTICES.copy()
    faces = _TETRA_FACES.copy()
    for _ in range(subdivisions):
        vertices, faces = _subdivide(vertices, faces)
    return _sphere_mesh(vertices, faces.reshape(-1), np.arange(len(faces) + 1, dtype=np.int64) * 3, radius)


def _subdivide(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One 1-to-4 split with one shared, normalized midpoint per edge."""
    n_vertices = len(vertices)
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    edges = np.stack([np.stack([a, b], 1), np.stack([b, c], 1), np.stack([c, a], 1)], axis=1)  # (F, 3, 2)
    lo, hi = edges.min(axis=2), edges.max(axis=2)
    # Both triangles of an edge name it by the same (lo, hi) key, hence one midpoint.
    keys, edge_of = np.unique(lo * n_vertices + hi, return_inverse=True)
    edge_of = edge_of.reshape(-1, 3)
    mid = vertices[keys // n_vertices] + vertices[keys % n_vertices]
    mid /= np.linalg.norm(mid, axis=1, keepdims=True)
    m_ab, m_bc, m_ca = (edge_of[:, i] + n_vertices for i in range(3))
    new_faces = np.stack(
        [
            np.stack([a, m_ab, m_ca], 1),
            np.stack([b, m_bc, m_ab], 1),
            np.stack([c, m_ca, m_bc], 1),
            np.stack([m_ab, m_bc, m_ca], 1),
        ],
        axis=1,
    ).reshape(-1, 3)
    return np.concatenate([vertices, mid]), new_faces


def _sphere_mesh(unit_positions, face_indices, face_offsets, radius) -> Mesh:
    radius = float(radius)
    if not radius > 0.0:
        raise ValueError("radius must be > 0")
    return mesh_from_packed(unit_positions * radius, face_indices, face_offsets, normals=unit_positions)


def uv_sphere(segments: int = 32, rings: int = 16, radius: float = 1.0) -> Mesh:
    """Latitude-longitude sphere about the y axis.

    One vertex at each pole, `rings - 1` rings of `segments` vertices
    between them; the caps are triangle fans, the bands quads. Longitude
    grows counter-clockwise seen from +y. Normals are analytic, p / r.
    """
    segments, rings = int(segments), int(rings)
    if segments < 3 or rings < 2:
        raise ValueError("uv_sphere needs segments >= 3 and rings >= 2")
    theta = np.pi * np.arange(1, rings) / rings  # polar angle from +y
    phi = 2.0 * np.pi * np.arange(segments) / segments
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring_xyz = np.stack(
        [st * np.cos(phi), np.broadcast_to(ct, (rings - 1, segments)), -st * np.sin(phi)], axis=-1
    ).reshape(-1, 3)
    unit = np.concatenate([[[0.0, 1.0, 0.0]], ring_xyz, [[0.0, -1.0, 0.0]]])
    top, bottom = 0, len(unit) - 1

    j = np.arange(segments)
    jn = (j + 1) % segments

    def ring(i, jj):  # vertex index of ring i (0-based from the top), segment jj
        return 1 + i * segments + jj

    cap_top = np.stack([np.full(segments, top), ring(0, j), ring(0, jn)], 1)
    cap_bottom = np.stack([np.full(segments, bottom), ring(rings - 2, jn), ring(rings - 2, j)], 1)
    i = np.arange(rings - 2)[:, None]
    bands = np.stack([ring(i, j), ring(i + 1, j), ring(i + 1, jn), ring(i, jn)], -1).reshape(-1, 4)

    face_indices = np.concatenate([cap_top.reshape(-1), bands.reshape(-1), cap_bottom.reshape(-1)])
    sizes = np.concatenate([np.full(segments, 3), np.full(len(bands), 4), np.full(segments, 3)])
    face_offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    return _sphere_mesh(unit, face_indices, face_offsets, radius)


# Each cube face as (outward normal, u, v) with u x v = normal, so the
# corners -u-v, +u-v, +u+v, -u+v run counter-clockwise seen from outside.
_CUBE_FRAMES = np.array(
    [
        [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
        [[-1, 0, 0], [0, 0, 1], [0, 1, 0]],
        [[0, 1, 0], [0, 0, 1], [1, 0, 0]],
        [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
        [[0, 0, 1], [1, 0, 0], [0, 1, 0]],
        [[0, 0, -1], [0, 1, 0], [1, 0, 0]],
    ],
    dtype=np.float64,
)
_QUAD_CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64)


def cube(size: float = 1.0) -> Mesh:
    """Axis-aligned cube of edge `size` centred on the origin: 6 quads, 24 vertices.

    Every face has its own four vertices so its vertex normals are the flat
    face normal (a shared corner would average three faces into a blob).
    """
    size = float(size)
    if not size > 0.0:
        raise ValueError("size must be > 0")
    n, u, v = _CUBE_FRAMES[:, 0], _CUBE_FRAMES[:, 1], _CUBE_FRAMES[:, 2]
    corners = n[:, None] + _QUAD_CORNERS[None, :, :1] * u[:, None] + _QUAD_CORNERS[None, :, 1:] * v[:, None]
    positions = 0.5 * size * corners.reshape(-1, 3)
    normals = np.repeat(n, 4, axis=0)
    return mesh_from_packed(
        positions, np.arange(24, dtype=np.int64), np.arange(7, dtype=np.int64) * 4, normals=normals
    )


def plane(size: float = 1.0, divisions: int = 1) -> Mesh:
    """Square in the xz plane, edge `size`, centred on the origin, normal +y.

    A `divisions` x `divisions` grid of quads, each counter-clockwise seen
    from +y: (x0, z0), (x0, z1), (x1, z1), (x1, z0) with x0 < x1, z0 < z1.
    """
    size, divisions = float(size), int(divisions)
    if not size > 0.0 or divisions < 1:
        raise ValueError("plane needs size > 0 and divisions >= 1")
    t = size * (np.arange(divisions + 1) / divisions - 0.5)
    x, z = np.meshgrid(t, t, indexing="ij")  # vertex (i, j) has x = t[i], z = t[j]
    positions = np.stack([x, np.zeros_like(x), z], -1).reshape(-1, 3)
    index = np.arange((divisions + 1) ** 2).reshape(divisions + 1, divisions + 1)
    quads = np.stack([index[:-1, :-1], index[:-1, 1:], index[1:, 1:], index[1:, :-1]], -1).reshape(-1, 4)
    normals = np.tile([0.0, 1.0, 0.0], (len(positions), 1))
    return mesh_from_packed(
        positions, quads.reshape(-1), np.arange(len(quads) + 1, dtype=np.int64) * 4, normals=normals
    )


#: Scene-file primitive names -> builders taking the schema's parameters as keywords.
PRIMITIVE_BUILDERS = {
    "sphere": tetra_sphere,
    "uv-sphere": uv_sphere,
    "cube": cube,
    "plane": plane,
    "teapot": teapot,
}

__all__ = ["tetra_sphere", "uv_sphere", "cube", "plane", "teapot", "PRIMITIVE_BUILDERS"]
