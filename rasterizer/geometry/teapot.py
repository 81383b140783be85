"""The Utah teapot: Newell's 32 bicubic Bezier patches, tessellated and welded.

Data: `rasterizer/data/teapot.bpt`: a patch count (32), one line of 16
comma-separated 1-based control-point indices per patch (row-major: index
4 * i + j is control point P_ij, i running along u, j along v), a point count
(306), then one "x, y, z" line per point. Patches: rim 0-3, upper body 4-7,
lower body 8-11, handle 12-15, spout 16-19, lid knob 20-23, lid 24-27,
bottom 28-31. The data is z up, spout toward +x, bottom on z = 0.

Steps of `teapot(level)`:
1. Evaluate every patch S(u, v) = sum_ij B_i(u) B_j(v) P_ij and its
   derivatives on the (level + 1)^2 grid u, v in {0, 1/level, ..., 1}, all
   patches at once (Bernstein matrices and einsum).
2. Rotate z-up to the world's y-up: (x, y, z) -> (x, z, -y), a proper
   rotation (determinant +1) so windings and cross products keep their sense.
   The result spans about x in [-3, 3.43], y in [0, 3.15], z in [-2, 2].
3. Weld samples that coincide (within 1e-9 of the model size) into one
   vertex, within each part (patches connected through shared boundary
   curves: body with rim and bottom, lid, handle, spout). Patches meeting
   along a curve evaluate it at the same parameters, so this closes every
   seam: no cracks, not even T-junctions. Twelve control points are
   duplicated under different indices in the data, so curves and samples
   are matched by position, not by control-point index.
4. Quads (i, j) -> (i, j+1) -> (i+1, j+1) -> (i+1, j). In Newell's data
   dS/du x dS/dv points INTO the teapot on all 32 patches (checked by
   tests/test_geometry_teapot.py with winding numbers), so walking v before
   u winds every face counter-clockwise seen from outside. Quads touching a
   collapsed patch edge (the knob's top and the bottom's centre, where a
   whole row of control points is one point) lose their repeated corner and
   become triangles; a face left with fewer than 3 corners, or with zero
   area (at level 1 the spout tip's two quads have collinear corners), is
   dropped.
5. Vertex normals: -(dS/du x dS/dv), normalized, averaged over the samples
   welded into a vertex; where that cross product vanishes (the two poles)
   the angle-weighted average of the incident face normals.

The mesh is not closed: the spout's tip and its root inside the body, the
handle's two ends inside the body, and the lid's rim next to the body's lip
are open boundaries, as in the original data.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from itertools import product

import numpy as np

from rasterizer.geometry.assemble import mesh_from_packed
from rasterizer.geometry.mesh import Mesh
from rasterizer.geometry.normals import cross3, polygon_normals, vertex_normals

#: Sign turning the data's dS/du x dS/dv into the outward normal (see step 4).
_DATA_NORMAL_SIGN = -1.0
#: Data z-up -> world y-up: (x, y, z) -> (x, z, -y).
Y_UP_FROM_DATA = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
#: Samples closer than this fraction of the model size are one vertex.
_WELD_RELATIVE = 1e-9
#: dS/du x dS/dv shorter than this fraction of size**2 counts as vanished.
_DEGENERATE_RELATIVE = 1e-9

N_PATCHES = 32


def read_bpt(text: str) -> tuple[np.ndarray, np.ndarray]:
    """Parse the .bpt text -> (patches (P, 16) 0-based int64, points (N, 3) float64)."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    try:
        n_patches = int(lines[0])
        patches = np.array(
            [[int(tok) for tok in line.split(",")] for line in lines[1 : 1 + n_patches]], dtype=np.int64
        )
        n_points = int(lines[1 + n_patches])
        points = np.array(
            [[float(tok) for tok in line.split(",")] for line in lines[2 + n_patches : 2 + n_patches + n_points]],
            dtype=np.float64,
        )
    except (IndexError, ValueError) as exc:
        raise ValueError(f"malformed teapot patch data: {exc}") from exc
    if patches.shape != (n_patches, 16) or points.shape != (n_points, 3):
        raise ValueError(
            f"teapot data: expected {n_patches} patches of 16 indices and {n_points} points of 3, "
            f"got arrays of shape {patches.shape} and {points.shape}"
        )
    if patches.min() < 1 or patches.max() > n_points:
        raise ValueError("teapot data: control-point index out of range")
    return patches - 1, points


@lru_cache(maxsize=1)
def control_points() -> np.ndarray:
    """The control nets, (32, 4, 4, 3) in the data's z-up frame: [p, i, j] is P_ij of patch p."""
    text = (resources.files("rasterizer") / "data" / "teapot.bpt").read_text(encoding="utf-8")
    patches, points = read_bpt(text)
    nets = points[patches].reshape(-1, 4, 4, 3)
    nets.flags.writeable = False
    return nets


def bernstein(t: np.ndarray) -> np.ndarray:
    """Cubic Bernstein basis B_0..B_3 at parameters t, (n, 4)."""
    t = np.asarray(t, dtype=np.float64)[:, None]
    s = 1.0 - t
    return np.concatenate([s**3, 3.0 * t * s**2, 3.0 * t**2 * s, t**3], axis=1)


def bernstein_derivative(t: np.ndarray) -> np.ndarray:
    """d/dt of the cubic Bernstein basis at parameters t, (n, 4)."""
    t = np.asarray(t, dtype=np.float64)[:, None]
    s = 1.0 - t
    return np.concatenate([-3.0 * s**2, 3.0 * s**2 - 6.0 * t * s, 6.0 * t * s - 3.0 * t**2, 3.0 * t**2], axis=1)


def evaluate_patches(nets: np.ndarray, u: np.ndarray, v: np.ndarray):
    """S, dS/du, dS/dv of every patch on the grid u x v: three (P, len(u), len(v), 3) arrays."""
    bu, bv = bernstein(u), bernstein(v)
    du, dv = bernstein_derivative(u), bernstein_derivative(v)
    s = np.einsum("ai,bj,pijk->pabk", bu, bv, nets, optimize=True)
    s_u = np.einsum("ai,bj,pijk->pabk", du, bv, nets, optimize=True)
    s_v = np.einsum("ai,bj,pijk->pabk", bu, dv, nets, optimize=True)
    return s, s_u, s_v


def boundary_curves(nets: np.ndarray) -> np.ndarray:
    """The four boundary curves of every patch as control polygons, (P, 4, 4, 3).

    Side 0 is u = 0, side 1 is u = 1, side 2 is v = 0, side 3 is v = 1; each
    curve's 4 control points run in increasing parameter.
    """
    return np.stack([nets[:, 0, :], nets[:, 3, :], nets[:, :, 0], nets[:, :, 3]], axis=1)


def shared_curves(nets: np.ndarray) -> np.ndarray:
    """(P, 4) bool: the patch side is a curve another patch side has too (either direction).

    A collapsed side (four equal control points, a pole) is never shared: it
    is a point, not a seam. Sides are compared by control-point position,
    not index, since the data repeats some points under two indices.
    """
    curves = boundary_curves(nets)
    collapsed = np.all(curves == curves[:, :, :1], axis=(2, 3))
    canonical = {}
    owners = []
    for p in range(len(nets)):
        for side in range(4):
            fwd = tuple(map(tuple, curves[p, side]))
            key = min(fwd, fwd[::-1])
            owners.append(key)
            canonical[key] = canonical.get(key, 0) + 1
    counts = np.array([canonical[key] for key in owners]).reshape(-1, 4)
    return (counts > 1) & ~collapsed


def patch_parts(nets: np.ndarray) -> np.ndarray:
    """Part label of every patch: connected components of patches that share a boundary curve.

    For Newell's data: rim + body + bottom, handle, spout and lid (4 parts).
    """
    curves = boundary_curves(nets)
    n = len(nets)
    label = np.arange(n)
    seen: dict = {}
    for p in range(n):
        for side in range(4):
            c = curves[p, side]
            if np.all(c == c[0]):
                continue
            fwd = tuple(map(tuple, c))
            key = min(fwd, fwd[::-1])
            if key in seen:
                a, b = label[seen[key]], label[p]
                label[label == max(a, b)] = min(a, b)  # union: tiny P, plain relabel
            else:
                seen[key] = p
    return np.unique(label, return_inverse=True)[1].reshape(-1)


def weld(points: np.ndarray, tol: float, groups: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Merge points closer than about `tol` -> (vertex of each point (N,), index of each vertex's first point).

    Rounding to one grid can split two near-identical points that straddle a
    cell wall; with cells of `tol` shifted by 0 or tol/2 independently per
    axis (8 grids), two points within tol/2 per axis share a cell in at least
    one grid. Groups are joined through any grid (connected components by
    repeated minimum-label propagation), so the result does not depend on
    where the walls fall. Points of different `groups` (when given) never merge.
    """
    n = len(points)
    scaled = points / tol
    group_column = np.zeros((n, 1), dtype=np.int64) if groups is None else np.asarray(groups).reshape(n, 1)
    grids = []
    for shift in product((0.0, 0.5), repeat=3):
        keys = np.floor(scaled + np.array(shift)).astype(np.int64)
        grids.append(_cells(np.concatenate([keys, group_column], axis=1)))
    label = np.arange(n, dtype=np.int64)
    while True:
        previous = label
        for group, n_groups in grids:
            smallest = np.full(n_groups, n, dtype=np.int64)
            np.minimum.at(smallest, group, label)
            label = smallest[group]
        if np.array_equal(label, previous):
            break
    representatives, vertex_of = np.unique(label, return_inverse=True)
    return vertex_of.reshape(-1), representatives


def _cells(keys: np.ndarray) -> tuple[np.ndarray, int]:
    """Group id of every row of integer keys (N, 3) (rows equal <=> same id), and the number of groups."""
    if not len(keys):
        return np.zeros(0, dtype=np.int64), 0
    order = np.lexsort(keys.T[::-1])
    ordered = keys[order]
    starts = np.concatenate([[True], np.any(ordered[1:] != ordered[:-1], axis=1)])
    group = np.empty(len(keys), dtype=np.int64)
    group[order] = np.cumsum(starts) - 1
    return group, int(starts.sum())


def teapot(level: int = 8) -> Mesh:
    """The Utah teapot with `level` x `level` quads per patch, y up, outward normals.

    32 * level**2 faces (30 at level 1, see step 4): quads, and 8 * level
    triangles around the knob's top and the bottom's centre. Bottom on y = 0,
    spout toward +x, lid up.
    """
    level = int(level)
    if level < 1:
        raise ValueError("teapot level must be >= 1")
    t = np.arange(level + 1, dtype=np.float64) / level
    nets = control_points()
    s, s_u, s_v = (a @ Y_UP_FROM_DATA.T for a in evaluate_patches(nets, t, t))
    n = level + 1
    samples = s.reshape(-1, 3)

    size = float(np.ptp(samples, axis=0).max())
    # Weld within each part only: the handle's lower end passes through a
    # point of the body, and welding that would pinch two unrelated surfaces
    # (and their normals) into one vertex.
    part_of_sample = np.repeat(patch_parts(nets), n * n)
    vertex_of, first = weld(samples, _WELD_RELATIVE * size, part_of_sample)
    positions = samples[first]

    # Step 4: the quads of every patch, v before u so they wind outward.
    grid = vertex_of.reshape(N_PATCHES, n, n)
    quads = np.stack(
        [grid[:, :-1, :-1], grid[:, :-1, 1:], grid[:, 1:, 1:], grid[:, 1:, :-1]], axis=-1
    ).reshape(-1, 4)
    face_indices, face_offsets = _drop_repeated_corners(quads)
    face_indices, face_offsets, positions, vertex_of = _drop_flat_faces(
        positions, face_indices, face_offsets, vertex_of
    )

    # Step 5: analytic normals where the patch is regular ...
    cross = _DATA_NORMAL_SIGN * cross3(s_u, s_v).reshape(-1, 3)
    length = np.linalg.norm(cross, axis=1)
    regular = length > _DEGENERATE_RELATIVE * size**2
    unit = np.zeros_like(cross)
    unit[regular] = cross[regular] / length[regular, None]
    kept = vertex_of >= 0
    summed = np.stack(
        [np.bincount(vertex_of[kept], weights=unit[kept, k], minlength=len(positions)) for k in range(3)], axis=1
    )
    summed_length = np.linalg.norm(summed, axis=1)
    analytic = summed_length > 1e-6
    normals = np.zeros_like(positions)
    normals[analytic] = summed[analytic] / summed_length[analytic, None]
    # ... and averaged face normals at the poles, where it vanishes.
    if not analytic.all():
        face_normals = polygon_normals(positions, face_indices, face_offsets)
        averaged = vertex_normals(positions, face_indices, face_offsets, face_normals, "angle")
        normals[~analytic] = averaged[~analytic]
    return mesh_from_packed(positions, face_indices, face_offsets, normals=normals)


def _drop_flat_faces(positions, face_indices, face_offsets, vertex_of):
    """Remove faces of zero area (at level 1 the spout tip's quads have collinear corners) and orphaned vertices."""
    flat = ~np.any(polygon_normals(positions, face_indices, face_offsets), axis=1)
    if not flat.any():
        return face_indices, face_offsets, positions, vertex_of
    sizes = np.diff(face_offsets)[~flat]
    face_indices = face_indices[np.repeat(~flat, np.diff(face_offsets))]
    face_offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    used = np.zeros(len(positions), dtype=bool)
    used[face_indices] = True
    new_index = np.cumsum(used) - 1
    # Samples of a dropped vertex map to -1 (they no longer carry a normal).
    return new_index[face_indices], face_offsets, positions[used], np.where(used[vertex_of], new_index[vertex_of], -1)


def _drop_repeated_corners(quads: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Packed faces from welded quads: a corner equal to the next one is removed; faces under 3 corners dropped."""
    keep = quads != np.roll(quads, -1, axis=1)
    sizes = keep.sum(axis=1)
    kept = sizes >= 3
    keep &= kept[:, None]
    face_indices = quads[keep]
    face_offsets = np.concatenate([[0], np.cumsum(sizes[kept])]).astype(np.int64)
    return face_indices, face_offsets
