"""Surface maps: a material's specular, shininess, ambient and normal maps read at a surface point.

What each map does (MTL's convention: "the map's value is multiplied by"
the statement's value; docs/scene-format.md, "Specular, shininess,
ambient and normal maps"):

  specular_map (map_Ks)   its linear colour (sRGB-decoded) multiplies ks;
                          Fresnel-weighted Phong takes ks times it as F0,
                          Cook-Torrance multiplies its F0 by it (F0 is ks
                          unless `fresnel_f0` is given);
  shininess_map (map_Ns)  its grey value (linear, in [0, 1]) multiplies the
                          shininess n of the Phong family, the normalized
                          models' (n + 2) / 2 and (n + 8) / 8 included;
                          Cook-Torrance's roughness is not changed by it
                          (`plan` warns);
  ambient_map (map_Ka)    its linear colour multiplies ka (the global and the
                          lights' ambient terms);
  normal_map (norm, bump) a tangent-space normal n_t = (bm (2r - 1),
                          bm (2g - 1), 2b - 1) of its stored RGB (not
                          sRGB-decoded; bm is `bump_scale`, MTL `-bm`), turned
                          into view space by the point's tangent frame:
                          T the interpolated vertex tangent
                          (`geometry.tangents`) made orthogonal to the
                          interpolated normal N (Gram-Schmidt), B = w N x T,
                          n = x T + y B + z N (not normalized here: the
                          lighting normalizes every normal it reads).

With the SURFACE_MAPS bit the Phong drivers call `modulate_surface` after
`surface_point` (and `texture_sample.modulate_diffuse`): it writes the
point's factors into the lighting batch's rows B_KAR .. B_NS (1 where the
material has no such map), which `lighting_kernels.light_points` reads, and
bends the batch's normal. A two-sided surface's back (the normal negated by
`surface_point`) is bent as its front and negated again: the relief of a
thin sheet seen from behind. Gouraud and flat shading light vertices and
faces, where neither a per-pixel normal nor a per-pixel exponent exists:
their specular and ambient maps multiply the lit specular and ambient
terms per pixel (`shade._mapped_shares`), and shininess and normal maps
are ignored there with a warning (`plan.texture_warnings`).

Every leaf is written for scalars (Numba) and arrays alike, as
`texture_sample`'s: the NumPy path runs the same bodies on the pixels of
one material at a time, so both backends give the same bits. Sampling and
the tangent frame are float64; the results enter the lighting precision
where they are stored into the batch.
"""

from __future__ import annotations

import numpy as np

from rasterizer.jit import jit
from rasterizer.shading import models as md
from rasterizer.shading.bundles import S_AMBIENT, S_NORMAL, S_SHININESS, S_SPECULAR
from rasterizer.shading.lighting_kernels import (B_KAB, B_KAG, B_KAR, B_KSB, B_KSG, B_KSR, B_NS, B_NX, B_NY,
                                                 B_NZ)
from rasterizer.shading.texture_sample import point_uv, sample
from rasterizer.visibility.edges import mix3


@jit
def map_colour(tex, maps, at):
    """Texture `tex`'s (r, g, b) at the point `at` (`texture_sample.point_uv`:
    its coordinates and their screen derivatives), or (1, 1, 1) for tex < 0
    (no map: the factor that changes nothing)."""
    u, v, dudx, dvdx, dudy, dvdy = at
    if tex < 0:
        one = u * 0.0 + 1.0
        return one, one, one
    return sample(maps, tex, u, v, dudx, dvdx, dudy, dvdy)


@jit
def surface_factors(m, maps, at):
    """The factors of ka (r, g, b), ks (r, g, b) and the shininess at the
    point `at` (`texture_sample.point_uv`) lit with material row m: its maps
    there, 1 where it has none."""
    row = maps.surface_maps
    ar, ag, ab = map_colour(row[m, S_AMBIENT], maps, at)
    sr, sg, sb = map_colour(row[m, S_SPECULAR], maps, at)
    ns, _, _ = map_colour(row[m, S_SHININESS], maps, at)
    return ar, ag, ab, sr, sg, sb, ns


@jit
def bent_normal(b0, b1, b2, i0, i1, i2, m, maps, at, nx, ny, nz):
    """The interpolated normal (nx, ny, nz) (view space, not unit, the
    front side's) at barycentrics (b0, b1, b2) of corners i0, i1, i2 and
    texture point `at`, bent by material row m's normal map (module
    docstring); tex < 0: unchanged. float64."""
    tex = maps.surface_maps[m, S_NORMAL]
    if tex < 0:
        return nx, ny, nz
    r, g, b = map_colour(tex, maps, at)
    bm = maps.bump_scale[m]
    x = bm * (2.0 * r - 1.0)
    y = bm * (2.0 * g - 1.0)
    z = 2.0 * b - 1.0
    ux, uy, uz, _ = md.unit(nx, ny, nz)
    tg = maps.tangent
    tx = mix3(b0, b1, b2, tg[i0, 0], tg[i1, 0], tg[i2, 0])
    ty = mix3(b0, b1, b2, tg[i0, 1], tg[i1, 1], tg[i2, 1])
    tz = mix3(b0, b1, b2, tg[i0, 2], tg[i1, 2], tg[i2, 2])
    w = mix3(b0, b1, b2, tg[i0, 3], tg[i1, 3], tg[i2, 3])
    hand = 1.0 - 2.0 * (w < 0.0)
    # Gram-Schmidt: T minus its part along N, then unit (zero stays zero).
    d = tx * ux + ty * uy + tz * uz
    tx, ty, tz, _ = md.unit(tx - d * ux, ty - d * uy, tz - d * uz)
    # B = w (N x T).
    bx = hand * (uy * tz - uz * ty)
    by = hand * (uz * tx - ux * tz)
    bz = hand * (ux * ty - uy * tx)
    return x * tx + y * bx + z * ux, x * ty + y * by + z * uy, x * tz + y * bz + z * uz


@jit
def modulate_surface(b0, b1, b2, s, i0, i1, i2, m, sign, maps, batch, k):
    """Batch slot k's factor rows (B_KAR .. B_NS) from material row m's maps
    at the point, and its normal (rows B_NX .. B_NZ, signed by
    `surface_point` with `sign`) bent by its normal map."""
    # The texture coordinates and footprint, found once for all the maps.
    at = point_uv(b0, b1, b2, s, i0, i1, i2, maps)
    ar, ag, ab, sr, sg, sb, ns = surface_factors(m, maps, at)
    batch[B_KAR, k], batch[B_KAG, k], batch[B_KAB, k] = ar, ag, ab
    batch[B_KSR, k], batch[B_KSG, k], batch[B_KSB, k] = sr, sg, sb
    batch[B_NS, k] = ns
    if maps.surface_maps[m, S_NORMAL] >= 0:
        # The front side's normal (sign is +-1: exact), bent, then signed again.
        nx = np.float64(batch[B_NX, k]) * sign
        ny = np.float64(batch[B_NY, k]) * sign
        nz = np.float64(batch[B_NZ, k]) * sign
        nx, ny, nz = bent_normal(b0, b1, b2, i0, i1, i2, m, maps, at, nx, ny, nz)
        batch[B_NX, k], batch[B_NY, k], batch[B_NZ, k] = nx * sign, ny * sign, nz * sign
