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

The lighting-term AOVs (`TERM_NAMES`, computed by `shading.terms` only when
asked) split the linear image into the terms of the lighting equation
(`shading.illumination`): emission, ambient, diffuse, specular, the fog
colour's share and the background, whose sum is `Result.rgb`. The ambient,
diffuse and specular terms may also be asked per light, as
``diffuse@0`` (the light's index in the scene's ``[[lights]]``, from 0):
`LIGHT_TERM_NAMES`.

NumPy only: this module never imports Numba.
"""

from __future__ import annotations

import re
from typing import Iterable

import numpy as np

#: The AOV names, in the order files are written.
AOV_NAMES = ("depth", "normal", "face")
#: The lighting-term AOVs (`shading.terms`); their sum is the linear image
#: before any range mapping (docs/aovs.md).
TERM_NAMES = ("emission", "ambient", "diffuse", "specular", "fog", "background")
#: The terms that may be asked per light: "<term>@<light index>".
LIGHT_TERM_NAMES = ("ambient", "diffuse", "specular")
_LIGHT_TERM = re.compile(r"(ambient|diffuse|specular)@(0|[1-9][0-9]{0,5})")


def split_term(name: str) -> tuple[str, int | None] | None:
    """("diffuse", 2) for "diffuse@2", ("fog", None) for "fog", None for an
    AOV that is not a lighting term (depth, normal, face)."""
    if name in TERM_NAMES:
        return name, None
    m = _LIGHT_TERM.fullmatch(name) if isinstance(name, str) else None
    return (m.group(1), int(m.group(2))) if m else None


def term_names(names) -> tuple[str, ...]:
    """The lighting-term AOVs among `names` (checked names, `aov_names`)."""
    return tuple(n for n in names if split_term(n) is not None)


def needs_fragments(names) -> bool:
    """Whether the AOVs need resolved fragments (barycentrics per pixel):
    the normal and the lighting terms do, so the opaque passes do not fuse."""
    return "normal" in names or bool(term_names(names))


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
        if name not in AOV_NAMES and split_term(name) is None:
            raise ValueError(f"unknown AOV {name!r}; expected some of {', '.join(AOV_NAMES + TERM_NAMES)}, "
                             f"or {'/'.join(LIGHT_TERM_NAMES)}@<light index> (e.g. diffuse@0)")
        if name not in out:
            out.append(name)
    return tuple(out)


def check_light_terms(names, scene) -> None:
    """SceneError for a per-light term AOV whose light index the scene does not have."""
    count = len(scene.lights)
    bad = [n for n in names if (split_term(n) or (None, None))[1] is not None and split_term(n)[1] >= count]
    if bad:
        from rasterizer.scene.errors import SceneError

        have = f"lights 0 to {count - 1}" if count > 1 else ("light 0" if count == 1 else "no lights")
        raise SceneError([f"AOV {name!r}: the scene has {have} (the index counts its [[lights]] from 0)"
                          for name in bad])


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


__all__ = ["AOV_NAMES", "TERM_NAMES", "LIGHT_TERM_NAMES", "split_term", "term_names", "needs_fragments", "check_light_terms", "aov_names", "pixel_normals", "fragment_normals", "abuffer_normals"]
