"""Per-vertex tangent frames for tangent-space normal maps.

A normal map stores, per texel, a normal in the surface's tangent space:
x along increasing u, y along increasing v, z along the surface normal
(docs/scene-format.md, "Specular, shininess, ambient and normal maps").
Each triangle with corners p0, p1, p2 and texture coordinates (u_i, v_i)
has the tangent T = dp/du and bitangent B = dp/dv of its texture map
(Lengyel's method): with e1 = p1 - p0, e2 = p2 - p0, (du1, dv1) and
(du2, dv2) the uv differences and r = du1 dv2 - du2 dv1,

    T = (e1 dv2 - e2 dv1) / r,    B = (e2 du1 - e1 du2) / r.

Per vertex the triangles' unit T and B are summed weighted by the
triangles' areas, as `geometry.normals` accumulates face normals; the
vertices are the packed ones, already split where the normals are split
(creases, smoothing groups) and at texture seams (`geometry.seams`), so a
tangent is never averaged across either. The sum is made orthogonal to the
vertex normal (Gram-Schmidt: T - N (N.T), normalized), and the handedness
w = +1 or -1 records whether (T, B, N) is right-handed (B's side of N x T),
so a mirrored texture's bitangent is w N x T. The pixel interpolates T,
orthogonalizes it against its own interpolated normal again and takes
B = w N x T (`shading.surface_maps`).

A vertex whose triangles have no usable uv derivatives (r = 0: all texture
coordinates on a line, or no texture coordinates) gets any unit tangent
perpendicular to its normal and w = +1: a flat normal map then shades it
as without one, and a tilted one tilts it in an arbitrary direction.
"""

from __future__ import annotations

import numpy as np

__all__ = ["vertex_tangents"]


def vertex_tangents(positions: np.ndarray, triangles: np.ndarray, uv: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(V, 4) float64: the unit tangent (x, y, z, in the space of `positions`
    and `normals`) and the handedness w (+1 or -1) of each vertex (module
    docstring). `triangles` (T, 3) index the vertices; `uv` (V, 2)."""
    p = np.asarray(positions, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    uv = np.asarray(uv, dtype=np.float64)
    count = len(p)
    tangent_sum = np.zeros((count, 3))
    bitangent_sum = np.zeros((count, 3))
    if len(t):
        p0, p1, p2 = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
        e1, e2 = p1 - p0, p2 - p0
        d1 = uv[t[:, 1]] - uv[t[:, 0]]
        d2 = uv[t[:, 2]] - uv[t[:, 0]]
        r = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
        usable = np.isfinite(r) & (r != 0.0)
        inv = np.where(usable, 1.0 / np.where(usable, r, 1.0), 0.0)[:, None]
        tri_t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv
        tri_b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv
        # Area weights, as the face normals' (the unnormalized cross product's length).
        area = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)[:, None]
        tri_t = _unit_rows(tri_t) * area
        tri_b = _unit_rows(tri_b) * area
        for k in range(3):
            np.add.at(tangent_sum, t[:, k], tri_t)
            np.add.at(bitangent_sum, t[:, k], tri_b)
    unit_n = _unit_rows(n)
    # Gram-Schmidt against the vertex normal.
    ortho = tangent_sum - unit_n * np.sum(unit_n * tangent_sum, axis=1, keepdims=True)
    length = np.linalg.norm(ortho, axis=1)
    fallback = ~(length > 1e-12 * np.maximum(np.linalg.norm(tangent_sum, axis=1), 1e-300))
    out = np.zeros((count, 4))
    out[:, :3] = _unit_rows(ortho)
    if fallback.any():
        out[fallback, :3] = _any_perpendicular(unit_n[fallback])
    handed = np.sum(np.cross(unit_n, out[:, :3]) * bitangent_sum, axis=1)
    out[:, 3] = np.where(handed < 0.0, -1.0, 1.0)
    return out


def _unit_rows(a: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(a, axis=1, keepdims=True)
    return np.where(length > 0.0, a / np.where(length > 0.0, length, 1.0), 0.0)


def _any_perpendicular(n: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to each unit row of `n` (x for a zero normal)."""
    # The axis least aligned with n, crossed with it.
    axis = np.zeros_like(n)
    axis[np.arange(len(n)), np.argmin(np.abs(n), axis=1)] = 1.0
    perp = np.cross(n, axis)
    perp = _unit_rows(perp)
    perp[np.linalg.norm(perp, axis=1) == 0.0] = (1.0, 0.0, 0.0)
    return perp
