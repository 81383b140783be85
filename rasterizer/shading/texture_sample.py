"""Texture sampling: a material's diffuse map read at a surface point, as a factor of kd.

(The same sampling reads the surface maps, `shading.surface_maps`: `texture_tables`
builds one table of every map, each image decoded as its kind asks.)

The texture colour is one more per-point factor of the diffuse colour kd,
on the same road as vertex colours (`pack`, `shading.variants`
VERTEX_COLOR): with the TEXTURE bit, the Phong drivers multiply the lighting
batch's colour rows (B_CR .. B_CB) by the sampled colour
(`modulate_diffuse`), and Gouraud and flat shading, which light vertices or
faces, add the textured share of their diffuse light per pixel
(`add_textured_diffuse`; docs/scene-format.md, "Textures").

Every leaf here is written for scalars (Numba) and arrays alike: the NumPy
backend runs the same bodies on whole arrays of pixels (`jit.python_function`),
with no branch on a per-pixel value, so both backends give the same bits.
The sampling runs in float64 whatever the lighting precision; its result
enters the lighting precision where it multiplies the colour factor.

Filtering (the OpenGL 4.6 specification's texture minification, section
8.14, which seed-independent standard practice follows):

  nearest    the texel containing (u w, v h) on level 0 (GL_NEAREST);
  bilinear   the 4 texels around (u w - 1/2, v h - 1/2) on level 0, weighted
             by the fractional parts (GL_LINEAR);
  trilinear  bilinear on the two mip levels around lambda = log2(rho),
             blended by lambda's fraction (GL_LINEAR_MIPMAP_LINEAR), where
             rho = max(|d(uw, vh)/dx|, |d(uw, vh)/dy|) is the footprint of
             one sample in level-0 texels.

The derivatives are exact, per triangle, from the perspective-correct plane
equations (Olano and Greer's 2D homogeneous rasterization): with the clip
coordinates (X_i, Y_i, W_i) of a triangle's corners as the columns of M, a
point at normalized device coordinates s = (x, y, 1) has barycentrics
b = W N s with N = M^-1 and W = 1 / (1^T N s). So uv = (A s) / (q . s) with
A = U N (U: the corners' uvs as columns) and q = 1^T N, and

    d uv / dx = (A[:, 0] - uv q[0]) W,    d uv / dy = (A[:, 1] - uv q[1]) W,

per NDC unit; times 2 / width (2 / height) per sample. `uv_frames` holds
A's first two columns and q's first two entries, scaled to samples, and the
corners' W, per packed triangle: nine numbers. A pixel needs its
barycentrics only, so the fused passes, the Fragments paths and the
A-buffer all take the same derivatives.
"""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np

from rasterizer.jit import jit
from rasterizer.shading.bundles import FRAME_COLUMNS, SURFACE_COLUMNS
from rasterizer.shading.illumination import facing
from rasterizer.shading.lighting_kernels import B_CB, B_CG, B_CR
from rasterizer.visibility.cutout import WRAP_CLAMP, WRAP_REPEAT, bilinear_footprint, wrap_coordinate, wrap_index
from rasterizer.visibility.edges import mix3

#: `Textures.texture_info` columns: first row of `texture_levels`, level count, wrap, filter.
I_FIRST, I_LEVELS, I_WRAP, I_FILTER = range(4)
#: Wrap modes and filters as stored (the order of scene.textures.WRAPS and FILTERS).
FILTER_NEAREST, FILTER_BILINEAR, FILTER_TRILINEAR = 0, 1, 2
#: `uv_frames` columns: d(u, v)/dx numerators and q_x, the same for y, corner clip w.
F_UX, F_VX, F_QX, F_UY, F_VY, F_QY, F_W0, F_W1, F_W2 = range(FRAME_COLUMNS)
#: Below any footprint a texture has (rho^2): log2 of 0 would be -inf.
_RHO2_FLOOR = 1e-300


# -- leaves (scalars in Numba, arrays in the NumPy path) ---------------------------------------


@jit
def texel(texels, first, width, ix, iy):
    """The float64 (r, g, b) of texel (ix, iy) of a level starting at row `first`."""
    row = first + iy * width + ix
    return np.float64(texels[row, 0]), np.float64(texels[row, 1]), np.float64(texels[row, 2])


@jit
def nearest(texels, first, width, height, u, v, wrap):
    """GL_NEAREST on one level: the texel containing (u w, v h); u, v wrapped already."""
    ix = wrap_index(np.int64(np.floor(u * width)), width, wrap)
    iy = wrap_index(np.int64(np.floor(v * height)), height, wrap)
    return texel(texels, first, width, ix, iy)


@jit
def bilinear(texels, first, width, height, u, v, wrap):
    """GL_LINEAR on one level: the 4 texels around (u w - 1/2, v h - 1/2), by
    the fractional parts; u, v wrapped already."""
    x0, y0, x1, y1, ax, ay = bilinear_footprint(u, v, width, height, wrap)
    r00, g00, b00 = texel(texels, first, width, x0, y0)
    r10, g10, b10 = texel(texels, first, width, x1, y0)
    r01, g01, b01 = texel(texels, first, width, x0, y1)
    r11, g11, b11 = texel(texels, first, width, x1, y1)
    bx = 1.0 - ax
    by = 1.0 - ay
    r = (r00 * bx + r10 * ax) * by + (r01 * bx + r11 * ax) * ay
    g = (g00 * bx + g10 * ax) * by + (g01 * bx + g11 * ax) * ay
    b = (b00 * bx + b10 * ax) * by + (b01 * bx + b11 * ax) * ay
    return r, g, b


@jit
def mip_lambda(dudx, dvdx, dudy, dvdy, width, height):
    """lambda = log2(rho): rho the larger of the sample's two footprint axes
    measured in level-0 texels (OpenGL's scale factor)."""
    ax = dudx * width
    bx = dvdx * height
    ay = dudy * width
    by = dvdy * height
    rho2 = np.maximum(ax * ax + bx * bx, ay * ay + by * by)
    return 0.5 * np.log2(np.maximum(rho2, _RHO2_FLOOR))


@jit
def sample(maps, tex, u, v, dudx, dvdx, dudy, dvdy):
    """Linear (r, g, b) of texture `tex` at texture coordinates (u, v), a
    sample whose footprint has the given screen derivatives (per sample)."""
    tr = maps.texture_transform
    su, sv = tr[tex, 0], tr[tex, 1]
    u = su * u + tr[tex, 2]
    v = sv * v + tr[tex, 3]
    info = maps.texture_info
    first, n_levels, wrap, filt = info[tex, I_FIRST], info[tex, I_LEVELS], info[tex, I_WRAP], info[tex, I_FILTER]
    u = wrap_coordinate(u, wrap)
    v = wrap_coordinate(v, wrap)
    lv = maps.texture_levels
    w0, h0 = lv[first, 1], lv[first, 2]
    if filt == FILTER_NEAREST:
        return nearest(maps.texels, lv[first, 0], w0, h0, u, v, wrap)
    if filt == FILTER_BILINEAR or n_levels == 1:
        return bilinear(maps.texels, lv[first, 0], w0, h0, u, v, wrap)
    lam = mip_lambda(su * dudx, sv * dvdx, su * dudy, sv * dvdy, w0, h0)
    d = np.minimum(np.maximum(lam, 0.0), n_levels - 1.0)
    base = np.floor(d)
    frac = d - base
    k0 = first + np.int64(base)
    k1 = first + np.minimum(np.int64(base) + 1, n_levels - 1)
    r0, g0, b0 = bilinear(maps.texels, lv[k0, 0], lv[k0, 1], lv[k0, 2], u, v, wrap)
    r1, g1, b1 = bilinear(maps.texels, lv[k1, 0], lv[k1, 1], lv[k1, 2], u, v, wrap)
    return r0 + (r1 - r0) * frac, g0 + (g1 - g0) * frac, b0 + (b1 - b0) * frac


@jit
def footprint(b0, b1, b2, s, u, v, frames):
    """Screen derivatives (du/dx, dv/dx, du/dy, dv/dy), per sample, at the
    point of packed triangle `s` with barycentrics (b0, b1, b2) and texture
    coordinates (u, v) (module docstring)."""
    w = mix3(b0, b1, b2, frames[s, F_W0], frames[s, F_W1], frames[s, F_W2])
    return ((frames[s, F_UX] - u * frames[s, F_QX]) * w, (frames[s, F_VX] - v * frames[s, F_QX]) * w,
            (frames[s, F_UY] - u * frames[s, F_QY]) * w, (frames[s, F_VY] - v * frames[s, F_QY]) * w)


@jit
def point_uv(b0, b1, b2, s, i0, i1, i2, maps):
    """(u, v, du/dx, dv/dx, du/dy, dv/dy) at barycentrics (b0, b1, b2) of
    packed triangle `s` with corners i0, i1, i2 (the resolve's
    perspective-correct weights, float64): the coordinates and footprint
    every map of the point is sampled with."""
    uv = maps.uv
    u = mix3(b0, b1, b2, uv[i0, 0], uv[i1, 0], uv[i2, 0])
    v = mix3(b0, b1, b2, uv[i0, 1], uv[i1, 1], uv[i2, 1])
    dudx, dvdx, dudy, dvdy = footprint(b0, b1, b2, s, u, v, maps.uv_frame)
    return u, v, dudx, dvdx, dudy, dvdy


@jit
def diffuse_texture(b0, b1, b2, s, i0, i1, i2, tex, maps):
    """The (r, g, b) of texture `tex` at barycentrics (b0, b1, b2) of packed
    triangle `s` with corners i0, i1, i2 (the resolve's perspective-correct
    weights, float64)."""
    u, v, dudx, dvdx, dudy, dvdy = point_uv(b0, b1, b2, s, i0, i1, i2, maps)
    return sample(maps, tex, u, v, dudx, dvdx, dudy, dvdy)


# -- the drivers' calls --------------------------------------------------------------------------


@jit
def modulate_diffuse(b0, b1, b2, s, i0, i1, i2, m, maps, batch, k):
    """Batch slot k's colour factor (rows B_CR .. B_CB, set by
    `shade_kernels.surface_color`) times material row m's diffuse map at the
    point; nothing for a material without one. The product is float64,
    rounded once into the batch's precision."""
    tex = maps.map_of_material[m]
    if tex < 0:
        return
    r, g, b = diffuse_texture(b0, b1, b2, s, i0, i1, i2, tex, maps)
    batch[B_CR, k] = batch[B_CR, k] * r
    batch[B_CG, k] = batch[B_CG, k] * g
    batch[B_CB, k] = batch[B_CB, k] * b


@jit(parallel=True)
def add_textured_diffuse(tri, front, bary, triangles, diffuse, per_face, maps, map_rows, out):
    """Gouraud and flat shading with textures: out += t * D per covered pixel
    of a material with a map (`map_rows[m]`: the texture of material row m,
    -1 for none: its diffuse map, `maps.map_of_material`, or a specular or
    ambient map, `shading.surface_maps`), where t is the map at the pixel and D
    the light of that term its vertices (interpolated) or its face carried
    (`diffuse`: front and back colours per vertex, or per polygon when
    `per_face`). `out` holds the rest of the light already."""
    height, width = tri.shape
    corners = triangles.corners
    for row in numba.prange(height):
        for col in range(width):
            t = tri[row, col]
            if t < 0:
                continue
            sign, m = facing(front[row, col], triangles.material[t], triangles.back_material[t])
            lit = diffuse[1] if sign < 0 else diffuse[0]
            tex = map_rows[m]
            if tex < 0:
                continue
            w0, w1, w2 = bary[row, col, 0], bary[row, col, 1], bary[row, col, 2]
            i0, i1, i2 = corners[t, 0], corners[t, 1], corners[t, 2]
            r, g, b = diffuse_texture(w0, w1, w2, t, i0, i1, i2, tex, maps)
            if per_face:
                f = triangles.face[t]
                dr, dg, db = lit[f, 0], lit[f, 1], lit[f, 2]
            else:
                dr = mix3(w0, w1, w2, lit[i0, 0], lit[i1, 0], lit[i2, 0])
                dg = mix3(w0, w1, w2, lit[i0, 1], lit[i1, 1], lit[i2, 1])
                db = mix3(w0, w1, w2, lit[i0, 2], lit[i1, 2], lit[i2, 2])
            out[row, col, 0] = out[row, col, 0] + r * dr
            out[row, col, 1] = out[row, col, 1] + g * dg
            out[row, col, 2] = out[row, col, 2] + b * db


# -- building the bundle (NumPy, once per frame) -------------------------------------------------


def uv_frames(positions_view: np.ndarray, triangles: np.ndarray, uv: np.ndarray, clip_from_view: np.ndarray,
              samples_wide: int, samples_high: int) -> np.ndarray:
    """(T, FRAME_COLUMNS) per packed triangle: the perspective-correct plane
    equations of its texture coordinates in screen space (module docstring),
    scaled to samples of a `samples_wide` x `samples_high` raster. A triangle
    seen edge-on (M singular) gets zeros: no footprint, level 0. The inverse
    is written out by cofactors (no LAPACK), so it is the same everywhere."""
    p = np.asarray(positions_view, dtype=np.float64)
    c = np.asarray(clip_from_view, dtype=np.float64)
    # Clip x, y, w of every vertex (z does not enter the footprint).
    x = p @ c[0, :3] + c[0, 3]
    y = p @ c[1, :3] + c[1, 3]
    w = p @ c[3, :3] + c[3, 3]
    t = triangles
    # M's columns are the corners' (X, Y, W); N = adj(M) / det(M).
    x0, x1, x2 = x[t[:, 0]], x[t[:, 1]], x[t[:, 2]]
    y0, y1, y2 = y[t[:, 0]], y[t[:, 1]], y[t[:, 2]]
    w0, w1, w2 = w[t[:, 0]], w[t[:, 1]], w[t[:, 2]]
    # Rows of N (one per corner i) are the cross products of the other two columns.
    n0 = (y1 * w2 - w1 * y2, w1 * x2 - x1 * w2, x1 * y2 - y1 * x2)
    n1 = (y2 * w0 - w2 * y0, w2 * x0 - x2 * w0, x2 * y0 - y2 * x0)
    n2 = (y0 * w1 - w0 * y1, w0 * x1 - x0 * w1, x0 * y1 - y0 * x1)
    det = x0 * n0[0] + y0 * n0[1] + w0 * n0[2]
    usable = np.isfinite(det) & (det != 0.0)
    inv = np.where(usable, 1.0 / np.where(usable, det, 1.0), 0.0)
    u0, u1, u2 = uv[t[:, 0], 0], uv[t[:, 1], 0], uv[t[:, 2], 0]
    v0, v1, v2 = uv[t[:, 0], 1], uv[t[:, 1], 1], uv[t[:, 2], 1]
    out = np.zeros((len(t), FRAME_COLUMNS))
    sx, sy = 2.0 / samples_wide, 2.0 / samples_high
    for axis, scale, cu, cv, cq in ((0, sx, F_UX, F_VX, F_QX), (1, sy, F_UY, F_VY, F_QY)):
        a0, a1, a2 = n0[axis] * inv, n1[axis] * inv, n2[axis] * inv
        out[:, cu] = (u0 * a0 + u1 * a1 + u2 * a2) * scale
        out[:, cv] = (v0 * a0 + v1 * a1 + v2 * a2) * scale
        out[:, cq] = (a0 + a1 + a2) * scale
    out[:, F_W0], out[:, F_W1], out[:, F_W2] = w0, w1, w2
    out[~usable] = 0.0
    return out


_WRAP_CODES = {"repeat": WRAP_REPEAT, "clamp": WRAP_CLAMP}
_FILTER_CODES = {"nearest": FILTER_NEAREST, "bilinear": FILTER_BILINEAR, "trilinear": FILTER_TRILINEAR}

#: Texture tables kept for re-rendering (`texture_tables`), most recent last.
_TABLE_CACHE: list = []
_TABLE_CACHE_SIZE = 2


def material_texture_key(material, field: str = "diffuse_map", decoding: str = "colour") -> tuple | None:
    """What a material's map `field` is sampled with, or None without one.
    A grey normal map (a height field, `scene.textures.is_grey`) is decoded
    as the normal map of its heights, across its edges as its wrap mode
    reads it (`scene.textures.HEIGHT_DECODINGS`)."""
    path = getattr(material, field, None)
    if path is None:
        return None
    if field == "normal_map":
        from rasterizer.scene.textures import HEIGHT_DECODINGS, is_grey

        if is_grey(path):
            decoding = HEIGHT_DECODINGS[material.texture_wrap]
    return (str(path), material.texture_wrap, material.texture_filter,
            tuple(material.texture_scale), tuple(material.texture_offset), decoding)


#: The surface maps' Material fields and decodings, in the order of `bundles.S_*` columns.
SURFACE_FIELDS = (("specular_map", "colour"), ("shininess_map", "grey"), ("ambient_map", "colour"),
                  ("normal_map", "vector"))


def texture_tables(materials) -> tuple[np.ndarray, ...]:
    """(material_map, info, transform, levels, texels, surface_maps, bump_scale)
    of the material rows `materials` (`Textures`): each distinct (image, wrap,
    filter, scale, offset, decoding) once, every image's pyramid built once per
    decoding (`scene.textures`); `surface_maps` (M, SURFACE_COLUMNS) the
    texture of each row's specular, shininess, ambient and normal map (-1 for
    none) and `bump_scale` (M,) each row's normal-map multiplier."""
    diffuse = tuple(material_texture_key(m) for m in materials)
    surface = tuple(tuple(material_texture_key(m, f, d) for f, d in SURFACE_FIELDS) for m in materials)
    bump = tuple(float(getattr(m, "bump_scale", 1.0)) for m in materials)
    cache_key = (diffuse, surface, bump)
    for cached_keys, tables in _TABLE_CACHE:
        if cached_keys == cache_key:
            return tables
    from rasterizer.scene.textures import decode_map, mip_pyramid

    everything = list(diffuse) + [k for row in surface for k in row]
    distinct = list(dict.fromkeys(k for k in everything if k is not None))
    pyramids: dict[tuple, list[np.ndarray]] = {}
    for key in distinct:
        image = (key[0], key[5])
        if image not in pyramids:
            pyramids[image] = mip_pyramid(decode_map(Path(key[0]), key[5]))
    # Each image's levels once, in first-use order.
    level_rows: dict[tuple, int] = {}
    levels, chunks, texel_count = [], [], 0
    for image, pyramid in pyramids.items():
        level_rows[image] = len(levels)
        for level in pyramid:
            h, w = level.shape[:2]
            levels.append((texel_count, w, h))
            chunks.append(level.reshape(-1, 4))
            texel_count += w * h
    info = np.array([(level_rows[(k[0], k[5])], len(pyramids[(k[0], k[5])]), _WRAP_CODES[k[1]], _FILTER_CODES[k[2]])
                     for k in distinct], dtype=np.int64).reshape(len(distinct), 4)
    transform = np.array([(k[3][0], k[3][1], k[4][0], k[4][1]) for k in distinct],
                         dtype=np.float64).reshape(len(distinct), 4)
    index = {k: i for i, k in enumerate(distinct)}
    material_map = np.array([-1 if k is None else index[k] for k in diffuse], dtype=np.int64)
    surface_maps = np.array([[-1 if k is None else index[k] for k in row] for row in surface],
                            dtype=np.int64).reshape(len(surface), SURFACE_COLUMNS)
    bump_scale = np.array(bump, dtype=np.float64)
    level_table = np.array(levels, dtype=np.int64).reshape(len(levels), 3)
    texels = (np.ascontiguousarray(np.concatenate(chunks), dtype=np.float32) if chunks
              else np.zeros((0, 4), dtype=np.float32))
    tables = (material_map, info, transform, level_table, texels, surface_maps, bump_scale)
    _TABLE_CACHE.append((cache_key, tables))
    del _TABLE_CACHE[:-_TABLE_CACHE_SIZE]
    return tables
