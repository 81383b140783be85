"""Non-refractive transparency: fragment opacity and the over operator (seed 000).

Opacity of a fragment is its material's `opacity` (MTL `d`; 1 - kt with
seed 000's transmission coefficient kt), or, with the material's
non-linear transparency factor (min, max, power),

    transparency = min + (max - min) (1 - (1 - |Nz|)^power),   opacity = 1 - transparency

with Nz the z component of the view-space unit normal: a surface seen
face-on (|Nz| = 1) is `max` transparent, one seen edge-on (|Nz| = 0) only
`min`, modelling the extra thickness of curved glass at its silhouette.

Compositing is Porter and Duff's over operator on premultiplied colours,
front to back (seed 000, "over operator"): C += T alpha c, T *= 1 - alpha,
which equals the back-to-front Cout = Cin (1 - alpha) + alpha c.
"""

from __future__ import annotations

import numpy as np

from rasterizer.jit import python_function

from rasterizer.scene.schema import Material
from rasterizer.shading.shade import ShadingInputs, shade
from rasterizer.visibility.abuffer import FragmentLists
from rasterizer.visibility.edges import mix3
from rasterizer.visibility.fragments import Fragments
from rasterizer.frontend.setup import ScreenTriangles
from rasterizer.visibility.zbuffer import resolve_points


def is_opaque(m: Material) -> bool:
    return m.opacity >= 1.0 and m.transparency is None


def over(front_rgb, front_alpha, back_rgb, back_alpha):
    """Premultiplied `front over back`: (rgb, alpha). Associative."""
    return front_rgb + (1.0 - front_alpha) * back_rgb, front_alpha + (1.0 - front_alpha) * back_alpha


def transparency_factor(nz, t_min, t_max, power):
    """Seed 000's non-linear transparency for |Nz| in [0, 1]."""
    a = np.clip(np.abs(nz), 0.0, 1.0)
    return t_min + (t_max - t_min) * (1.0 - np.power(1.0 - a, power))


def fragment_opacity(source: np.ndarray, bary: np.ndarray, inputs: ShadingInputs, materials) -> np.ndarray:
    """Opacity of fragments of packed triangles `source` at barycentrics `bary`."""
    mat = inputs.triangle_material[source]
    alpha = np.array([m.opacity for m in materials])[mat]
    factor = [i for i, m in enumerate(materials) if m.transparency is not None]
    if factor:
        sel = np.isin(mat, factor)
        corners = inputs.triangles[source[sel]]
        w = bary[sel]
        n = inputs.normals
        normal = python_function(mix3)(w[:, 0:1], w[:, 1:2], w[:, 2:3], n[corners[:, 0]], n[corners[:, 1]], n[corners[:, 2]])
        length = np.linalg.norm(normal, axis=1)
        nz = np.divide(normal[:, 2], length, out=np.zeros_like(length), where=length > 0)
        params = np.array([materials[m].transparency or (0, 0, 1) for m in range(len(materials))])[mat[sel]]
        alpha[sel] = 1.0 - transparency_factor(nz, params[:, 0], params[:, 1], params[:, 2])
    return alpha


def map_opacity(alpha, cutouts, screen: ScreenTriangles, t, col, row, source, inputs: ShadingInputs,
                materials) -> np.ndarray:
    """`alpha` of fragments of screen triangles `t` at pixel centres (col,
    row), times their opacity map there where the material is translucent
    (MTL `d` times `map_d`, as the map's alpha scales the dissolve). An opaque
    material's map only cuts out (`visibility.cutout`): its kept fragments
    stay opaque, so an opaque scene never needs the A-buffer."""
    from rasterizer.visibility.cutout import opacity_numpy
    from rasterizer.visibility.zbuffer import pixel_edges

    translucent = np.array([not is_opaque(m) for m in materials])[inputs.triangle_material[source]]
    sel = np.flatnonzero(translucent & (cutouts.texture[t] >= 0))
    if not len(sel):
        return alpha
    e0, e1, e2 = pixel_edges(screen, t[sel], col[sel], row[sel])
    alpha = alpha.copy()
    alpha[sel] = alpha[sel] * opacity_numpy(cutouts, screen.inv_w, t[sel], e0, e1, e2)
    return alpha


def shade_lists(lists: FragmentLists, screen: ScreenTriangles, inputs: ShadingInputs, materials,
                mode: str, backend: str, terms=(), light_rows=None, cutouts=None):
    """Shade every stored fragment once and composite: (rgb, depth, triangle, stats, term images).

    `depth` and `triangle` describe the nearest fragment of each pixel
    (stored layer 0, else the opaque cut). `terms`: lighting-term AOVs to
    compute (`shading.terms`; `light_rows` maps scene lights to light-table
    rows), each composited with the colour's weights, so their sum is the
    composited colour: {name: (H, W, 3)}, empty when none is asked.
    `cutouts` (`visibility.cutout.Cutouts`): a translucent material's opacity
    is also multiplied by its opacity map at the fragment (`map_opacity`)."""
    height, width, layers = lists.tri.shape
    row, col, k = np.nonzero(np.arange(layers)[None, None, :] < lists.count[:, :, None])
    crow, ccol = np.nonzero(lists.cut_tri >= 0)
    t = np.concatenate([lists.tri[row, col, k], lists.cut_tri[crow, ccol]])
    all_col = np.concatenate([col, ccol])
    all_row = np.concatenate([row, crow])
    depth, bary, source = resolve_points(screen, t, all_col, all_row)
    # Shading runs once per stored fragment: the fragments as an (N, 1) image.
    frags = Fragments(source[:, None], depth[:, None], bary[:, None, :], front=screen.front[t][:, None])
    rgb, stats = shade(frags, inputs, mode, backend)
    rgb = rgb[:, 0, :]
    alpha = fragment_opacity(source, bary, inputs, materials)
    if cutouts is not None:
        alpha = map_opacity(alpha, cutouts, screen, t, all_col, all_row, source, inputs, materials)

    n_layer = len(row)
    layer_rgb = np.zeros((height, width, layers, 3))
    layer_alpha = np.zeros((height, width, layers))
    layer_rgb[row, col, k] = rgb[:n_layer]
    layer_alpha[row, col, k] = alpha[:n_layer]
    cut_rgb = np.zeros((height, width, 3))
    cut_rgb[crow, ccol] = rgb[n_layer:]
    background = np.ascontiguousarray(inputs.background, dtype=np.float64)
    n_samples = lists.samples * lists.samples
    out = np.empty((height, width, 3))
    if backend == "numba":
        from rasterizer.visibility import abuffer_kernels as kern

        kern.composite(lists.count, lists.mask, layer_rgb, layer_alpha, lists.cut_tri, cut_rgb, background, n_samples, out)
    else:
        out = composite_numpy(lists, layer_rgb, layer_alpha, cut_rgb, background)
    term_images = _composite_terms(lists, frags, inputs, mode, backend, terms, light_rows, (row, col, k, crow, ccol),
                                   layer_alpha, background) if terms else {}

    nearest_tri = np.where(lists.count > 0, lists.tri[:, :, 0], lists.cut_tri)
    nearest_depth = np.where(lists.count > 0, lists.depth[:, :, 0], lists.cut_depth)
    covered = nearest_tri >= 0
    nearest_source = np.full((height, width), -1, dtype=np.int64)
    nearest_source[covered] = screen.source[nearest_tri[covered]]
    stats["points_lit"] = len(t)
    stats["abuffer_composite_bytes"] = int(layer_rgb.nbytes + layer_alpha.nbytes + cut_rgb.nbytes + out.nbytes)
    return out, nearest_depth, nearest_source, stats, term_images


def _composite_terms(lists, frags, inputs, mode, backend, terms, light_rows, where, layer_alpha, background) -> dict:
    """Each term of the stored fragments composited as the colour is: the
    same opacities and coverage, the background's share only in the
    "background" term. The over operator is linear in the fragments'
    colours, so the terms' composites sum to the colour's."""
    from rasterizer.shading.terms import fragment_terms

    row, col, k, crow, ccol = where
    height, width, layers = lists.tri.shape
    n_layer = len(row)
    values = fragment_terms(frags, inputs, mode, [t for t in terms if t != "background"], light_rows or {})
    black = np.zeros(3)
    images = {}
    for name in terms:
        layer_rgb = np.zeros((height, width, layers, 3))
        cut_rgb = np.zeros((height, width, 3))
        if name != "background":
            rgb = values[name][:, 0, :]
            layer_rgb[row, col, k] = rgb[:n_layer]
            cut_rgb[crow, ccol] = rgb[n_layer:]
        behind = background if name == "background" else black
        if backend == "numba":
            from rasterizer.visibility import abuffer_kernels as kern

            out = np.empty((height, width, 3))
            kern.composite(lists.count, lists.mask, layer_rgb, layer_alpha, lists.cut_tri, cut_rgb, behind,
                           lists.samples * lists.samples, out)
        else:
            out = composite_numpy(lists, layer_rgb, layer_alpha, cut_rgb, behind)
        images[name] = out
    return images


def composite_numpy(lists: FragmentLists, layer_rgb, layer_alpha, cut_rgb, background) -> np.ndarray:
    """The oracle: the same per-sample front-to-back over, vectorized over pixels."""
    height, width, layers = lists.tri.shape
    n_samples = lists.samples * lists.samples
    bits = np.arange(n_samples, dtype=np.uint64)
    trans = np.ones((height, width, n_samples))
    acc = np.zeros((height, width, 3))
    for k in range(layers):
        present = (k < lists.count)[:, :, None]
        covers = ((lists.mask[:, :, k, None] >> bits) & np.uint64(1)).astype(bool) & present
        w = np.where(covers, trans * layer_alpha[:, :, k, None], 0.0)
        acc += w.sum(axis=2)[:, :, None] * layer_rgb[:, :, k]
        trans -= w
    rest = trans.sum(axis=2)[:, :, None]
    behind = np.where((lists.cut_tri >= 0)[:, :, None], cut_rgb, background[None, None, :])
    return (acc + rest * behind) / n_samples
