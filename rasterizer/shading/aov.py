"""Arbitrary output variables (AOVs): per-pixel data besides the colour.

Three AOVs exist: `depth` (window depth, `Result.depth`), `face` (visible
face id, `Result.face`) and `normal` (the view-space unit normal of the
visible surface, `Result.normal`). Depth and face come out of visibility for
free; the normal costs a pass over the covered pixels, so the pipeline
computes it only when asked: `render(scene, aovs=("normal",))`.

The normal is reconstructed exactly as Phong shading does before lighting
(`shading.shade`, seed 004's "Phong shading"): the three vertex normals of
the visible triangle (view space) are interpolated with the fragments'
perspective-correct barycentrics, in the same summation order
``w0 n0 + w1 n1 + w2 n2``, and renormalized with the same guarded division
as `illumination.shade_point`, so a zero-length normal stays zero (never
NaN). Empty pixels are (0, 0, 0). This holds for every shading mode: the AOV
is the surface's smooth normal, not the flat-shaded face normal.

NumPy only: this module never imports Numba.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

#: The AOV names, in the order files are written.
AOV_NAMES = ("depth", "normal", "face")


def aov_names(value: str | Iterable[str] | None) -> tuple[str, ...]:
    """Normalize an AOV request: None, "depth,normal", or an iterable of names.

    Returns the names without duplicates, in the order given. Raises
    ValueError naming any unknown name.
    """
    if value is None:
        return ()
    items = value.split(",") if isinstance(value, str) else list(value)
    out: list[str] = []
    for item in items:
        name = item.strip() if isinstance(item, str) else item
        if name == "" and isinstance(value, str):
            continue
        if name not in AOV_NAMES:
            raise ValueError(f"unknown AOV {name!r}; expected some of {', '.join(AOV_NAMES)}")
        if name not in out:
            out.append(name)
    return tuple(out)


def pixel_normals(triangle: np.ndarray, bary: np.ndarray, triangles: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(H, W, 3) float64 unit normals of the visible surface, zero where empty.

    `triangle` (H, W) packed triangle ids (< 0 where empty) and `bary`
    (H, W, 3) are a `Fragments`' fields; `triangles` (T, 3) the packed vertex
    indices and `normals` (V, 3) the view-space vertex normals that Phong
    shading interpolates (`ShadingInputs.triangles`, `.normals`).
    """
    height, width = triangle.shape
    out = np.zeros((height, width, 3), dtype=np.float64)
    rows, cols = np.nonzero(triangle >= 0)
    if len(rows) == 0:
        return out
    # Imported here: the module itself stays free of Numba (it names the AOVs for the CLI).
    from rasterizer.jit import python_function
    from rasterizer.visibility.edges import mix3

    w = bary[rows, cols]
    corners = triangles[triangle[rows, cols]]
    n = normals
    # Phong shading's interpolation (`visibility.edges.mix3`), in its order.
    nrm = python_function(mix3)(w[:, 0:1], w[:, 1:2], w[:, 2:3], n[corners[:, 0]], n[corners[:, 1]], n[corners[:, 2]])
    length = np.sqrt(nrm[:, 0] * nrm[:, 0] + nrm[:, 1] * nrm[:, 1] + nrm[:, 2] * nrm[:, 2])
    # The guarded normalization of shade_point: zero stays zero.
    nrm *= (1.0 / np.maximum(length, 1e-300))[:, None]
    out[rows, cols] = nrm
    return out


def fragment_normals(frags, inputs) -> np.ndarray:
    """`pixel_normals` of a `Fragments` and the `ShadingInputs` that shaded it."""
    return pixel_normals(frags.triangle, frags.bary, inputs.triangles, inputs.normals)


def abuffer_normals(lists, screen, inputs) -> np.ndarray:
    """`pixel_normals` of each pixel's nearest A-buffer fragment.

    That is the fragment `Result.face` and `Result.depth` describe for the
    A-buffer (stored layer 0, else the opaque cut; `shading.transparency`),
    whether opaque or not. Its barycentrics at the pixel centre come from
    the same deferred resolve every visibility path uses
    (`visibility.zbuffer.resolve_points`).
    """
    from rasterizer.visibility.zbuffer import resolve_points

    nearest = np.where(lists.count > 0, lists.tri[:, :, 0], lists.cut_tri)
    height, width = nearest.shape
    triangle = np.full((height, width), -1, dtype=np.int64)
    bary = np.zeros((height, width, 3), dtype=np.float64)
    row, col = np.nonzero(nearest >= 0)
    if len(row):
        _depth, b, source = resolve_points(screen, nearest[row, col], col, row)
        triangle[row, col] = source
        bary[row, col] = b
    return pixel_normals(triangle, bary, inputs.triangles, inputs.normals)


__all__ = ["AOV_NAMES", "aov_names", "pixel_normals", "fragment_normals", "abuffer_normals"]
