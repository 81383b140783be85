"""Cut-outs: fragments an opacity map removes before the depth test keeps them.

A material's opacity map (scene key `opacity_map`, MTL `map_d`;
docs/scene-format.md, "Cut-outs") says per point whether the surface is
there: a fragment whose opacity is below the material's `alpha_cutoff`
(default 0.5) is discarded, so it neither writes depth nor hides what is
behind it (OpenGL's alpha test, `discard` in a fragment shader). This is a
visibility decision, so it is made here, in the fill, and every later stage
sees the surviving fragments only.

The opacity is the image's alpha channel when it has one, else its
luminance (Pillow's "L" conversion of the stored values: opacity is data,
not a colour, so it is not decoded from sRGB; `scene.textures.decode_opacity`).

It is read on the finest level only, with the material's wrap, scale and
offset, nearest for `texture_filter = "nearest"` and bilinear otherwise
(trilinear included): a mipmapped alpha averages a thin shape toward the
cutoff from below, so leaves thin out and vanish in the distance (the
classic alpha-test mipmap problem); level 0 keeps the shape at every
distance, at the cost of aliasing along the outline where it is minified.

Texture coordinates at a fragment: each screen triangle carries the
coordinates at its three (clipped) corners (`Cutouts.corner_uv`, the source
coordinates mixed by the corner barycentrics), interpolated with the
perspective-correct weights of the fill's edge functions: the same point the
resolve shades, reached without the source barycentrics.

Leaves are written for scalars and arrays alike: the NumPy fill runs them on
arrays of candidates (one texture at a time), the Numba fill per fragment,
with the same operations, so both keep the same fragments.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rasterizer.conventions import SUBPIXEL_SCALE
from rasterizer.jit import jit
from rasterizer.visibility.edges import edge_function, mix3, perspective_weights

#: How coordinates outside [0, 1] read a map (the order of scene.textures.WRAPS).
WRAP_REPEAT, WRAP_CLAMP = 0, 1
#: `Cutouts.info` columns: first texel row, width, height, wrap, bilinear (0: nearest).
C_FIRST, C_WIDTH, C_HEIGHT, C_WRAP, C_BILINEAR = range(5)


class Cutouts(NamedTuple):
    """What the cut-out test reads, per screen triangle and per opacity map."""

    texture: np.ndarray  # (T,) int64 per screen triangle: its opacity map, -1 for none
    corner_uv: np.ndarray  # (T, 3, 2) float64 texture coordinates at its corners
    info: np.ndarray  # (N, 5) int64 per map (C_* columns)
    transform: np.ndarray  # (N, 4) float64 per map: u scale, v scale, u offset, v offset
    cutoff: np.ndarray  # (N,) float64 per map: opacity below it is cut out
    texels: np.ndarray  # (texels,) float32 opacity, every map's finest level


@jit
def wrap_coordinate(u, wrap):
    """u in [0, 1): its fractional part (repeat), or u clamped into [0, 1] (clamp).
    Taken before scaling by the level's size, so no texel index can overflow."""
    if wrap == WRAP_CLAMP:
        return np.minimum(np.maximum(u, 0.0), 1.0)
    return u - np.floor(u)


@jit
def wrap_index(i, n, wrap):
    """Texel index i (int64) of a level n texels wide, wrapped into [0, n)."""
    if wrap == WRAP_CLAMP:
        return np.minimum(np.maximum(i, 0), n - 1)
    return i % n  # floor modulo (Python's and Numba's), never negative


@jit
def bilinear_footprint(u, v, width, height, wrap):
    """GL_LINEAR's 4 texels of a level width x height: the columns x0, x1 and
    rows y0, y1 around (u w - 1/2, v h - 1/2), wrapped, and the weights ax, ay
    of x1 and y1 (u, v wrapped already). The colour and opacity samplers share it."""
    x = u * width - 0.5
    y = v * height - 0.5
    fx = np.floor(x)
    fy = np.floor(y)
    ax = x - fx
    ay = y - fy
    x0 = np.int64(fx)
    y0 = np.int64(fy)
    x1 = wrap_index(x0 + 1, width, wrap)
    y1 = wrap_index(y0 + 1, height, wrap)
    x0 = wrap_index(x0, width, wrap)
    y0 = wrap_index(y0, height, wrap)
    return x0, y0, x1, y1, ax, ay


@jit
def opacity_at(cut, k, u, v):
    """Opacity of map k at texture coordinates (u, v): GL_NEAREST or GL_LINEAR
    on its finest level (module docstring), float64."""
    tr = cut.transform
    info = cut.info
    u = tr[k, 0] * u + tr[k, 2]
    v = tr[k, 1] * v + tr[k, 3]
    first, width, height, wrap = info[k, C_FIRST], info[k, C_WIDTH], info[k, C_HEIGHT], info[k, C_WRAP]
    u = wrap_coordinate(u, wrap)
    v = wrap_coordinate(v, wrap)
    texels = cut.texels
    if info[k, C_BILINEAR] == 0:
        ix = wrap_index(np.int64(np.floor(u * width)), width, wrap)
        iy = wrap_index(np.int64(np.floor(v * height)), height, wrap)
        return np.float64(texels[first + iy * width + ix])
    x0, y0, x1, y1, ax, ay = bilinear_footprint(u, v, width, height, wrap)
    a00 = np.float64(texels[first + y0 * width + x0])
    a10 = np.float64(texels[first + y0 * width + x1])
    a01 = np.float64(texels[first + y1 * width + x0])
    a11 = np.float64(texels[first + y1 * width + x1])
    return (a00 * (1.0 - ax) + a10 * ax) * (1.0 - ay) + (a01 * (1.0 - ax) + a11 * ax) * ay


@jit
def fragment_opacity(cut, inv_w, t, k, e0, e1, e2):
    """Opacity of map k (screen triangle t's) at the point of t with edge
    functions (e0, e1, e2): perspective weights, then the corner coordinates mixed."""
    w0, w1, w2 = perspective_weights(e0, e1, e2, inv_w[t, 0], inv_w[t, 1], inv_w[t, 2])
    cu = cut.corner_uv
    u = mix3(w0, w1, w2, cu[t, 0, 0], cu[t, 1, 0], cu[t, 2, 0])
    v = mix3(w0, w1, w2, cu[t, 0, 1], cu[t, 1, 1], cu[t, 2, 1])
    return opacity_at(cut, k, u, v)


@jit
def cut_coverage(cut, inv_w, x0, y0, x1, y1, x2, y2, t, mask, col, row, n):
    """Coverage mask `mask` of the n x n samples of pixel (col, row) (the
    A-buffer's, `abuffer_kernels._coverage`) without the samples where
    screen triangle t's opacity map is below its cutoff."""
    k = cut.texture[t]
    if k < 0:
        return mask
    step = SUBPIXEL_SCALE // n
    bit = 0
    for sj in range(n):
        py = row * SUBPIXEL_SCALE + sj * step + step // 2
        for si in range(n):
            if (mask >> np.uint64(bit)) & np.uint64(1):
                px = col * SUBPIXEL_SCALE + si * step + step // 2
                e0 = edge_function(x1, y1, x2, y2, px, py)
                e1 = edge_function(x2, y2, x0, y0, px, py)
                e2 = edge_function(x0, y0, x1, y1, px, py)
                if fragment_opacity(cut, inv_w, t, k, e0, e1, e2) < cut.cutoff[k]:
                    mask &= ~(np.uint64(1) << np.uint64(bit))
            bit += 1
    return mask


# -- building the tables (NumPy, once per frame) -------------------------------------------------


def screen_cutouts(materials, triangle_material: np.ndarray, triangles: np.ndarray, uv: np.ndarray | None,
                   source: np.ndarray, corner_bary: np.ndarray) -> Cutouts | None:
    """The `Cutouts` of a frame's screen triangles (their packed `source`
    triangles and `corner_bary`), or None when no triangle on screen has a
    material with an opacity map. `materials` are the packed material rows,
    `triangle_material` (T_packed,) and `triangles` (T_packed, 3) the packed
    triangles, `uv` the packed texture coordinates (None: all (0, 0))."""
    tables = opacity_tables(materials)
    if tables is None:
        return None
    map_of_material, info, transform, cutoff, texels = tables
    texture = map_of_material[triangle_material[source]] if len(source) else np.zeros(0, dtype=np.int64)
    if not (texture >= 0).any():
        return None
    if uv is None:
        uv = np.zeros((int(triangles.max(initial=-1)) + 1, 2))
    # Coordinates at each screen corner: the source corners' mixed by the corner barycentrics.
    source_uv = uv[triangles[source]]  # (T, 3 source corners, 2)
    corner_uv = np.einsum("tkj,tjc->tkc", corner_bary, source_uv)
    return Cutouts(texture, np.ascontiguousarray(corner_uv, dtype=np.float64), info, transform, cutoff, texels)


def opacity_tables(materials):
    """(map of each material row (-1 for none), info, transform, cutoff,
    texels) of the opacity maps of `materials` (`Cutouts`' per-map tables),
    or None when none has one. The ray cast reads them per hit (`opacity_at`)."""
    from rasterizer.scene.textures import decode_opacity

    keys = [None if getattr(m, "opacity_map", None) is None else
            (str(m.opacity_map), m.texture_wrap, m.texture_filter != "nearest", tuple(m.texture_scale),
             tuple(m.texture_offset), float(m.alpha_cutoff)) for m in materials]
    if all(k is None for k in keys):
        return None
    distinct = list(dict.fromkeys(k for k in keys if k is not None))
    index = {k: i for i, k in enumerate(distinct)}
    map_of_material = np.array([-1 if k is None else index[k] for k in keys], dtype=np.int64)
    images: dict[str, tuple[int, np.ndarray]] = {}
    chunks, count = [], 0
    for key in distinct:
        if key[0] not in images:
            image = decode_opacity(key[0])
            images[key[0]] = (count, image)
            chunks.append(image.reshape(-1))
            count += image.size
    info = np.array([(images[k[0]][0], images[k[0]][1].shape[1], images[k[0]][1].shape[0],
                      0 if k[1] == "repeat" else WRAP_CLAMP, int(k[2])) for k in distinct], dtype=np.int64)
    transform = np.array([(k[3][0], k[3][1], k[4][0], k[4][1]) for k in distinct], dtype=np.float64)
    cutoff = np.array([k[5] for k in distinct], dtype=np.float64)
    return (map_of_material, info.reshape(-1, 5), transform.reshape(-1, 4), cutoff,
            np.ascontiguousarray(np.concatenate(chunks), dtype=np.float32))


def opacity_numpy(cut: Cutouts, inv_w: np.ndarray, t: np.ndarray, e0: np.ndarray, e1: np.ndarray,
                  e2: np.ndarray) -> np.ndarray:
    """Opacity at points of screen triangles `t` with edge functions (e0, e1,
    e2), 1 where a triangle has no map: `fragment_opacity` run on the points
    of one map at a time (a scalar map id per call, as the Numba fills have)."""
    from rasterizer.jit import python_function

    opacity = python_function(fragment_opacity)
    out = np.ones(len(t))
    k_of = cut.texture[t]
    for k in np.unique(k_of[k_of >= 0]):
        sel = np.nonzero(k_of == k)[0]
        out[sel] = opacity(cut, inv_w, t[sel], int(k), e0[sel], e1[sel], e2[sel])
    return out


def cut_out_numpy(cut: Cutouts, inv_w: np.ndarray, t: np.ndarray, e0: np.ndarray, e1: np.ndarray,
                  e2: np.ndarray) -> np.ndarray:
    """Which points of screen triangles `t`, with edge functions (e0, e1, e2),
    their opacity maps cut out (False where a triangle has none): the NumPy
    fills' test, the same comparison as the Numba fills'."""
    has = cut.texture[t] >= 0
    cutoff = cut.cutoff[np.maximum(cut.texture[t], 0)]
    return has & (opacity_numpy(cut, inv_w, t, e0, e1, e2) < cutoff)


def tiny_cutouts(n_triangles: int) -> Cutouts:
    """`Cutouts` of the real types for `n_triangles` screen triangles, each
    with one 1 x 1 opaque map: what the warm-up compiles the fill with."""
    return Cutouts(np.zeros(n_triangles, dtype=np.int64), np.zeros((n_triangles, 3, 2)),
                   np.array([[0, 1, 1, WRAP_REPEAT, 1]], dtype=np.int64), np.array([[1.0, 1.0, 0.0, 0.0]]),
                   np.array([0.5]), np.ones(1, dtype=np.float32))
