"""The lighting equation on a batch of surface points, in passes the CPU can vectorize.

`shading.illumination.illuminate` lights one point (a Numba scalar) or an
array (NumPy). Called once per pixel from a Numba loop it would run one
pixel at a time: the light loop, the model choice and the specular
exponent's squaring loop would sit inside the pixel loop, so LLVM could not
vectorize it and every division and square root would wait for the previous
pixel's. So no kernel calls it; they all light in batches here.

`light_points` computes the same thing for up to CHUNK points of one
material with the loops turned inside out: every decision that is the same
for all points (the variant's terms, the model, the light's kind, whether
the exponent is whole, which of its bits are set) is taken once, outside,
and each pass is a plain loop over the points of a few elementwise leaf
calls, which LLVM turns into SIMD code (4 float64 or 8 float32 lanes).
Intermediate values live in a small scratch table (`scratch`, rows named
below, one column per point), which stays in the L1 cache.

The same bits as `illuminate`, point by point: each pass calls the same
leaves (`shading.models`, `shading.fog`) with the same operands in the same
order, and `unit`'s two formulas are split the same way (the direct one for
every point, then the scaled one again for the rare points outside its
range). Two shortcuts hold for every finite point, which is what the
rasterizer hands over: without fog the depth-cue factor is 1 (illuminate's
`dist * 0 + 1`), and `px * 0.0` terms are 0. `tests/test_batch_lighting.py`
compares the two on random batches over every variant and model.

The float32 twins (`shading.float32`) twin this module like the leaves.
"""

from __future__ import annotations

import numpy as np

from rasterizer.jit import jit
from rasterizer.shading import fog as fg
from rasterizer.shading import models as md
from rasterizer.shading import shadow_lookup as sl
from rasterizer.shading import tables as tb
from rasterizer.shading import variants as vr
from rasterizer.shading.illumination import ATTENUATION_FLOOR

#: Points per batch: the scratch table (N_SCRATCH x CHUNK) fits in L1.
CHUNK = 128
# The batch `light_points` reads and writes, one column per point: view-space
# position and signed (not yet unit) normal in, radiance out; with the
# VERTEX_COLOR variant bit, the point's colour factor of kd in (`pack`:
# the interpolated vertex colour, 1 off coloured objects), unread without.
B_PX, B_PY, B_PZ, B_NX, B_NY, B_NZ, B_R, B_G, B_B = range(9)
B_CR, B_CG, B_CB = range(9, 12)
# With the SURFACE_MAPS bit (`shading.surface_maps`), the point's factors of
# ka and ks (of F0 for Cook-Torrance) and of the shininess: a material's
# maps at the point, 1 where it has none; unread without.
B_KAR, B_KAG, B_KAB, B_KSR, B_KSG, B_KSB, B_NS = range(12, 19)
BATCH_ROWS = 19
# Scratch rows: unit normal, unit V, N.V, fog factor and depth cue; the
# current light's unit L, its distance, attenuation, N.L and Lambert term;
# the specular lobe (its base, then the lobe itself), the halfway vector,
# the flag of points outside `unit`'s direct range, and the light's sum
# before attenuation.
NX, NY, NZ, VX, VY, VZ, NDV, FOG, CUE = range(9)
LX, LY, LZ, DL, ATT, NDL, DIFF, BASE, SPEC, HX, HY, HZ, OUT = range(9, 22)
SUM_R, SUM_G, SUM_B = range(22, 25)
SHADOW = 25  # the current light's shadow factor (`shading.shadow_lookup`)
N_SCRATCH = 26


@jit
def _unit_pass(n, ax, ay, az, ox, oy, oz, olen, scratch):
    """`models.unit` of (ax, ay, az)[:n] into (ox, oy, oz, olen): the direct
    formula for all (vectorized), then the scaled one for the points whose
    largest component is outside [UNIT_DIRECT_MIN, UNIT_DIRECT_MAX]
    (scalar, rare: tiny, huge or zero vectors)."""
    flag = scratch[OUT]
    outside = 0
    for k in range(n):
        x, y, z = ax[k], ay[k], az[k]
        dx, dy, dz, dlen = md.unit_direct(x, y, z)
        m = np.maximum(np.maximum(np.abs(x), np.abs(y)), np.abs(z))
        bad = not (md.UNIT_DIRECT_MIN <= m <= md.UNIT_DIRECT_MAX)
        # A point outside keeps its input (the output may be the input's
        # own row), for the scaled formula below.
        ox[k], oy[k], oz[k], olen[k] = (x, y, z, m) if bad else (dx, dy, dz, dlen)
        flag[k] = bad
        outside += bad
    if outside:
        for k in range(n):
            if flag[k]:
                x, y, z = ox[k], oy[k], oz[k]
                ox[k], oy[k], oz[k], olen[k] = md.unit_scaled(x, y, z, olen[k])


@jit
def _lobe_power_pass(n, base, spec, exponent):
    """spec[:n] = `models.lobe_power(base, exponent)`: the same squarings,
    one pass per bit of a whole exponent, or pow."""
    if exponent == np.floor(exponent) and 0.0 <= exponent <= md.SQUARING_MAX_EXPONENT:
        e = int(exponent)
        for k in range(n):
            spec[k] = base[k] * 0.0 + 1.0
        while e > 0:
            if e & 1:
                for k in range(n):
                    spec[k] = spec[k] * base[k]
                    if md.LOBE_FLOOR > 0.0:
                        spec[k] = spec[k] * (spec[k] >= md.LOBE_FLOOR)
            e >>= 1
            if e > 0:
                for k in range(n):
                    base[k] = base[k] * base[k]
                    if md.LOBE_FLOOR > 0.0:
                        base[k] = base[k] * (base[k] >= md.LOBE_FLOOR)
    else:
        for k in range(n):
            spec[k] = np.power(base[k], exponent)


@jit
def light_points(n, batch, m, lighting, variant, scratch):
    """`illuminate` of the batch's points 0 .. n-1 (n <= CHUNK), all of
    material row m, view space (`lighting`: a `shading.bundles.Lighting`):
    positions and normals from rows B_PX .. B_NZ (the normals as
    `illuminate` receives them, not yet unit; read, not changed), radiance
    into rows B_R, B_G, B_B; with the VERTEX_COLOR bit, kd times rows
    B_CR, B_CG, B_CB per point (`illuminate`'s `color`). `scratch`:
    (N_SCRATCH, >= n) of the lighting's float type."""
    mats, lights, ga, env = lighting.materials, lighting.lights, lighting.ambient, lighting.environment
    px, py, pz, nx, ny, nz = batch[B_PX], batch[B_PY], batch[B_PZ], batch[B_NX], batch[B_NY], batch[B_NZ]
    out_r, out_g, out_b = batch[B_R], batch[B_G], batch[B_B]
    colored = variant & vr.VERTEX_COLOR
    c_r, c_g, c_b = batch[B_CR], batch[B_CG], batch[B_CB]
    mapped = variant & vr.SURFACE_MAPS
    fa_r, fa_g, fa_b = batch[B_KAR], batch[B_KAG], batch[B_KAB]
    fs_r, fs_g, fs_b = batch[B_KSR], batch[B_KSG], batch[B_KSB]
    model = mats[m, tb.M_MODEL]
    ka_r, ka_g, ka_b = mats[m, tb.M_AMBIENT], mats[m, tb.M_AMBIENT + 1], mats[m, tb.M_AMBIENT + 2]
    kd_r, kd_g, kd_b = mats[m, tb.M_DIFFUSE], mats[m, tb.M_DIFFUSE + 1], mats[m, tb.M_DIFFUSE + 2]
    ks_r, ks_g, ks_b = mats[m, tb.M_SPECULAR], mats[m, tb.M_SPECULAR + 1], mats[m, tb.M_SPECULAR + 2]
    shininess = mats[m, tb.M_SHININESS]
    s = scratch

    # Emission, then the fog factor of the eye distance (seed 000, 003).
    e_r, e_g, e_b = mats[m, tb.M_EMISSION], mats[m, tb.M_EMISSION + 1], mats[m, tb.M_EMISSION + 2]
    # Every test of the variant's bits sits outside the point loops, so each
    # loop is straight-line code (docs/architecture.md, "The plan and kernel
    # variants", on what the run-time variant costs).
    if variant & vr.EMISSION:
        for k in range(n):
            out_r[k], out_g[k], out_b[k] = e_r + px[k] * 0.0, e_g + px[k] * 0.0, e_b + px[k] * 0.0
    else:
        for k in range(n):
            out_r[k], out_g[k], out_b[k] = px[k] * 0.0, px[k] * 0.0, px[k] * 0.0
    fog_mode = int(env[tb.E_FOG_MODE]) if variant & vr.FOG else fg.FOG_NONE
    blend = fog_mode != fg.FOG_NONE and env[tb.E_FOG_APPLY] == fg.FOG_BLEND
    cued = fog_mode != fg.FOG_NONE and env[tb.E_FOG_APPLY] == fg.FOG_CUE
    front, back, density = env[tb.E_FOG_FRONT], env[tb.E_FOG_BACK], env[tb.E_FOG_DENSITY]
    fog_r, fog_g, fog_b = env[tb.E_FOG_COLOR], env[tb.E_FOG_COLOR + 1], env[tb.E_FOG_COLOR + 2]
    if fog_mode != fg.FOG_NONE:
        for k in range(n):
            f = fg.fog_factor(fg.eye_distance(px[k], py[k], pz[k]), fog_mode, front, back, density)
            s[FOG, k] = f
            s[CUE, k] = f if cued else f * 0.0 + 1.0
    else:
        for k in range(n):
            s[CUE, k] = px[k] * 0.0 + 1.0

    if model == md.UNLIT and colored:
        for k in range(n):
            out_r[k], out_g[k], out_b[k] = out_r[k] + kd_r * c_r[k], out_g[k] + kd_g * c_g[k], out_b[k] + kd_b * c_b[k]
    elif model == md.UNLIT:
        for k in range(n):
            out_r[k], out_g[k], out_b[k] = out_r[k] + kd_r, out_g[k] + kd_g, out_b[k] + kd_b
    if model == md.UNLIT:
        if blend:
            _blend_pass(n, out_r, out_g, out_b, s[FOG], fog_r, fog_g, fog_b)
        return
    if variant & vr.AMBIENT and mapped:
        ga_r, ga_g, ga_b = ga[0], ga[1], ga[2]
        for k in range(n):
            out_r[k] = out_r[k] + (ka_r * fa_r[k]) * ga_r
            out_g[k] = out_g[k] + (ka_g * fa_g[k]) * ga_g
            out_b[k] = out_b[k] + (ka_b * fa_b[k]) * ga_b
    elif variant & vr.AMBIENT:
        ga_r, ga_g, ga_b = ga[0], ga[1], ga[2]
        for k in range(n):
            out_r[k] = out_r[k] + ka_r * ga_r
            out_g[k] = out_g[k] + ka_g * ga_g
            out_b[k] = out_b[k] + ka_b * ga_b
    if not variant & vr.LIGHTS:
        if blend:
            _blend_pass(n, out_r, out_g, out_b, s[FOG], fog_r, fog_g, fog_b)
        return

    # Unit normal (zero stays zero) and V, once for all lights.
    _unit_pass(n, nx, ny, nz, s[NX], s[NY], s[NZ], s[DL], s)
    if env[tb.E_VIEWER] == tb.VIEWER_INFINITE:
        for k in range(n):
            s[VX, k], s[VY, k], s[VZ, k] = px[k] * 0.0, px[k] * 0.0, px[k] * 0.0 + 1.0
    else:
        for k in range(n):
            s[LX, k], s[LY, k], s[LZ, k] = -px[k], -py[k], -pz[k]
        _unit_pass(n, s[LX], s[LY], s[LZ], s[VX], s[VY], s[VZ], s[DL], s)
    for k in range(n):
        s[NDV, k] = s[NX, k] * s[VX, k] + s[NY, k] * s[VY, k] + s[NZ, k] * s[VZ, k]
    alpha = mats[m, tb.M_ROUGHNESS]
    beckmann = mats[m, tb.M_DISTRIBUTION] == md.BECKMANN
    fresnel_weight = mats[m, tb.M_SPECULAR_WEIGHT] == md.WEIGHT_FRESNEL
    f0_r, f0_g, f0_b = mats[m, tb.M_F0], mats[m, tb.M_F0 + 1], mats[m, tb.M_F0 + 2]
    # A shininess per point only where the batch's factors are not all 1.
    shininess_varies = False
    if mapped:
        for k in range(n):
            if batch[B_NS, k] != 1.0:
                shininess_varies = True

    for i in range(lights.shape[0]):
        _light_pass(n, px, py, pz, lights, i, variant, s)
        for k in range(n):
            ndl = s[NX, k] * s[LX, k] + s[NY, k] * s[LY, k] + s[NZ, k] * s[LZ, k]
            s[NDL, k] = ndl
            s[DIFF, k] = md.lambert(ndl)
        specular = variant & vr.SPECULAR
        cook_torrance = variant & vr.COOK_TORRANCE and model == md.COOK_TORRANCE
        if specular and not cook_torrance and shininess_varies:
            _phong_family_points_pass(n, model, shininess, batch[B_NS], variant, s)
        elif specular and not cook_torrance:
            _phong_family_pass(n, model, shininess, variant, s)
        if specular and cook_torrance:
            _cook_torrance_pass(n, alpha, beckmann, s)
        if variant & vr.SHADOWS and sl.has_views(lights, i, lighting.shadow_views, lighting.shadow_maps):
            # The light's diffuse and specular terms times its shadow
            # factor, after the normalized lobes took the unshadowed DIFF.
            _shadow_pass(n, px, py, pz, lighting, i, s)
            for k in range(n):
                s[DIFF, k] = s[DIFF, k] * s[SHADOW, k]
            if specular:
                for k in range(n):
                    s[SPEC, k] = s[SPEC, k] * s[SHADOW, k]

        # The light's sum, in illuminate's order: diffuse, ambient, specular,
        # one pass per term through the SUM rows (the same operations on the
        # same values as one expression per point).
        d_r, d_g, d_b = lights[i, tb.L_DIFFUSE], lights[i, tb.L_DIFFUSE + 1], lights[i, tb.L_DIFFUSE + 2]
        a_r, a_g, a_b = lights[i, tb.L_AMBIENT], lights[i, tb.L_AMBIENT + 1], lights[i, tb.L_AMBIENT + 2]
        s_r, s_g, s_b = lights[i, tb.L_SPECULAR], lights[i, tb.L_SPECULAR + 1], lights[i, tb.L_SPECULAR + 2]
        fresnel = variant & vr.FRESNEL_WEIGHT and fresnel_weight and not cook_torrance
        if colored:
            # kd times the point's colour factor, in `illuminate`'s order.
            for k in range(n):
                cue, diff = s[CUE, k], s[DIFF, k]
                s[SUM_R, k] = cue * ((kd_r * c_r[k]) * diff * d_r)
                s[SUM_G, k] = cue * ((kd_g * c_g[k]) * diff * d_g)
                s[SUM_B, k] = cue * ((kd_b * c_b[k]) * diff * d_b)
        else:
            for k in range(n):
                cue, diff = s[CUE, k], s[DIFF, k]
                s[SUM_R, k] = cue * (kd_r * diff * d_r)
                s[SUM_G, k] = cue * (kd_g * diff * d_g)
                s[SUM_B, k] = cue * (kd_b * diff * d_b)
        if variant & vr.AMBIENT and mapped:
            for k in range(n):
                s[SUM_R, k] = (ka_r * fa_r[k]) * a_r + s[SUM_R, k]
                s[SUM_G, k] = (ka_g * fa_g[k]) * a_g + s[SUM_G, k]
                s[SUM_B, k] = (ka_b * fa_b[k]) * a_b + s[SUM_B, k]
        elif variant & vr.AMBIENT:
            for k in range(n):
                s[SUM_R, k] = ka_r * a_r + s[SUM_R, k]
                s[SUM_G, k] = ka_g * a_g + s[SUM_G, k]
                s[SUM_B, k] = ka_b * a_b + s[SUM_B, k]
        if specular and cook_torrance and mapped:
            for k in range(n):
                cue, spec, w = s[CUE, k], s[SPEC, k], s[BASE, k]
                g_r, g_g, g_b = f0_r * fs_r[k], f0_g * fs_g[k], f0_b * fs_b[k]
                s[SUM_R, k] = s[SUM_R, k] + cue * (((g_r + (1.0 - g_r) * w) * spec) * s_r)
                s[SUM_G, k] = s[SUM_G, k] + cue * (((g_g + (1.0 - g_g) * w) * spec) * s_g)
                s[SUM_B, k] = s[SUM_B, k] + cue * (((g_b + (1.0 - g_b) * w) * spec) * s_b)
        elif specular and cook_torrance:
            # SPEC holds the lobe, BASE Schlick's weight of V.H.
            for k in range(n):
                cue, spec, w = s[CUE, k], s[SPEC, k], s[BASE, k]
                s[SUM_R, k] = s[SUM_R, k] + cue * (((f0_r + (1.0 - f0_r) * w) * spec) * s_r)
                s[SUM_G, k] = s[SUM_G, k] + cue * (((f0_g + (1.0 - f0_g) * w) * spec) * s_g)
                s[SUM_B, k] = s[SUM_B, k] + cue * (((f0_b + (1.0 - f0_b) * w) * spec) * s_b)
        elif specular and fresnel and mapped:
            for k in range(n):
                cue, spec, ndl = s[CUE, k], s[SPEC, k], s[NDL, k]
                s[SUM_R, k] = s[SUM_R, k] + cue * ((md.specular_weight_fresnel(ks_r * fs_r[k], ndl) * spec) * s_r)
                s[SUM_G, k] = s[SUM_G, k] + cue * ((md.specular_weight_fresnel(ks_g * fs_g[k], ndl) * spec) * s_g)
                s[SUM_B, k] = s[SUM_B, k] + cue * ((md.specular_weight_fresnel(ks_b * fs_b[k], ndl) * spec) * s_b)
        elif specular and fresnel:
            for k in range(n):
                cue, spec, ndl = s[CUE, k], s[SPEC, k], s[NDL, k]
                s[SUM_R, k] = s[SUM_R, k] + cue * ((md.specular_weight_fresnel(ks_r, ndl) * spec) * s_r)
                s[SUM_G, k] = s[SUM_G, k] + cue * ((md.specular_weight_fresnel(ks_g, ndl) * spec) * s_g)
                s[SUM_B, k] = s[SUM_B, k] + cue * ((md.specular_weight_fresnel(ks_b, ndl) * spec) * s_b)
        elif specular and mapped:
            for k in range(n):
                cue, spec = s[CUE, k], s[SPEC, k]
                s[SUM_R, k] = s[SUM_R, k] + cue * (((ks_r * fs_r[k]) * spec) * s_r)
                s[SUM_G, k] = s[SUM_G, k] + cue * (((ks_g * fs_g[k]) * spec) * s_g)
                s[SUM_B, k] = s[SUM_B, k] + cue * (((ks_b * fs_b[k]) * spec) * s_b)
        elif specular:
            for k in range(n):
                cue, spec = s[CUE, k], s[SPEC, k]
                s[SUM_R, k] = s[SUM_R, k] + cue * ((ks_r * spec) * s_r)
                s[SUM_G, k] = s[SUM_G, k] + cue * ((ks_g * spec) * s_g)
                s[SUM_B, k] = s[SUM_B, k] + cue * ((ks_b * spec) * s_b)
        for k in range(n):
            att = s[ATT, k]
            out_r[k] = out_r[k] + att * s[SUM_R, k]
            out_g[k] = out_g[k] + att * s[SUM_G, k]
            out_b[k] = out_b[k] + att * s[SUM_B, k]
    if blend:
        _blend_pass(n, out_r, out_g, out_b, s[FOG], fog_r, fog_g, fog_b)


@jit
def _light_pass(n, px, py, pz, lights, i, variant, s):
    """Unit L, distance and attenuation times spot factor of light i at every point."""
    kind = lights[i, tb.L_TYPE]
    if kind == tb.DIRECTIONAL:
        dx, dy, dz = lights[i, tb.L_DIRECTION], lights[i, tb.L_DIRECTION + 1], lights[i, tb.L_DIRECTION + 2]
        for k in range(n):
            s[LX, k], s[LY, k], s[LZ, k] = -dx + px[k] * 0.0, -dy + px[k] * 0.0, -dz + px[k] * 0.0
            s[ATT, k] = 1.0 + px[k] * 0.0
        return
    qx, qy, qz = lights[i, tb.L_POSITION], lights[i, tb.L_POSITION + 1], lights[i, tb.L_POSITION + 2]
    for k in range(n):
        s[HX, k], s[HY, k], s[HZ, k] = qx - px[k], qy - py[k], qz - pz[k]
    _unit_pass(n, s[HX], s[HY], s[HZ], s[LX], s[LY], s[LZ], s[DL], s)
    if variant & vr.ATTENUATION:
        a0, a1, a2 = lights[i, tb.L_ATTENUATION], lights[i, tb.L_ATTENUATION + 1], lights[i, tb.L_ATTENUATION + 2]
        for k in range(n):
            d = s[DL, k]
            s[ATT, k] = 1.0 / np.maximum(a0 + a1 * d + a2 * d * d, ATTENUATION_FLOOR)
    else:
        for k in range(n):
            s[ATT, k] = 1.0 + px[k] * 0.0
    cos_cut = lights[i, tb.L_COS_CUTOFF]
    if variant & vr.SPOT and kind == tb.SPOT and cos_cut > -1.0:
        ex, ey, ez = lights[i, tb.L_DIRECTION], lights[i, tb.L_DIRECTION + 1], lights[i, tb.L_DIRECTION + 2]
        exponent, cos_inner = lights[i, tb.L_EXPONENT], lights[i, tb.L_COS_INNER]
        for k in range(n):
            cos_s = -(s[LX, k] * ex + s[LY, k] * ey + s[LZ, k] * ez)
            inside = cos_s >= cos_cut
            att = s[ATT, k] * np.power(np.maximum(cos_s, 0.0), exponent) * inside
            if cos_inner > cos_cut:
                ramp = md.clamp01((cos_s - cos_cut) / (cos_inner - cos_cut))
                att = att * (ramp * ramp * (3.0 - 2.0 * ramp))
            s[ATT, k] = att


@jit
def _shadow_pass(n, px, py, pz, lighting, i, s):
    """SHADOW = `shadow_lookup.shadow_factor` of light i at every point (N.L from NDL)."""
    lights, views, maps = lighting.lights, lighting.shadow_views, lighting.shadow_maps
    for k in range(n):
        s[SHADOW, k] = sl.shadow_factor(px[k], py[k], pz[k], s[NDL, k], lights, i, views, maps)


@jit
def _lobe_base_pass(n, model, s):
    """BASE = the lobe's base, clamp01(R.V) for the Phong models or
    clamp01(N.H) for the Blinn-Phong ones (HX .. HZ: the unit halfway
    vector); for any other model SPEC = 0 and False (no lobe)."""
    phong = model == md.PHONG or model == md.PHONG_NORMALIZED
    blinn = model == md.BLINN_PHONG or model == md.BLINN_PHONG_NORMALIZED
    if phong:
        for k in range(n):
            ndl = s[NDL, k]
            rx = 2.0 * ndl * s[NX, k] - s[LX, k]
            ry = 2.0 * ndl * s[NY, k] - s[LY, k]
            rz = 2.0 * ndl * s[NZ, k] - s[LZ, k]
            s[BASE, k] = md.clamp01(rx * s[VX, k] + ry * s[VY, k] + rz * s[VZ, k])
    elif blinn:
        for k in range(n):
            s[HX, k], s[HY, k], s[HZ, k] = s[LX, k] + s[VX, k], s[LY, k] + s[VY, k], s[LZ, k] + s[VZ, k]
        _unit_pass(n, s[HX], s[HY], s[HZ], s[HX], s[HY], s[HZ], s[SPEC], s)
        for k in range(n):
            s[BASE, k] = md.clamp01(s[NX, k] * s[HX, k] + s[NY, k] * s[HY, k] + s[NZ, k] * s[HZ, k])
    else:
        for k in range(n):
            s[SPEC, k] = s[NDL, k] * 0.0
        return False
    return True


@jit
def _phong_family_pass(n, model, shininess, variant, s):
    """SPEC = the Phong or Blinn-Phong lobe (times its normalization for the
    normalized models, `models.phong_specular` and friends), 0 for others."""
    if not _lobe_base_pass(n, model, s):
        return
    _lobe_power_pass(n, s[BASE], s[SPEC], shininess)
    for k in range(n):
        s[SPEC, k] = s[SPEC, k] * (s[NDL, k] > 0.0)
    if variant & vr.NORMALIZED:
        if model == md.PHONG_NORMALIZED:
            factor = md.phong_normalization(shininess)
            for k in range(n):
                s[SPEC, k] = s[SPEC, k] * factor * s[DIFF, k]
        elif model == md.BLINN_PHONG_NORMALIZED:
            factor = md.blinn_phong_normalization(shininess)
            for k in range(n):
                s[SPEC, k] = s[SPEC, k] * factor * s[DIFF, k]


@jit
def _phong_family_points_pass(n, model, shininess, factor, variant, s):
    """`_phong_family_pass` with the shininess times `factor[k]` per point
    (a shininess map): `models.lobe_power_each` and the normalization of each
    point's own exponent, as `illuminate` computes them."""
    if not _lobe_base_pass(n, model, s):
        return
    for k in range(n):
        s[SPEC, k] = md.lobe_power_each(s[BASE, k], shininess * factor[k]) * (s[NDL, k] > 0.0)
    if variant & vr.NORMALIZED:
        if model == md.PHONG_NORMALIZED:
            for k in range(n):
                s[SPEC, k] = s[SPEC, k] * md.phong_normalization(shininess * factor[k]) * s[DIFF, k]
        elif model == md.BLINN_PHONG_NORMALIZED:
            for k in range(n):
                s[SPEC, k] = s[SPEC, k] * md.blinn_phong_normalization(shininess * factor[k]) * s[DIFF, k]


@jit
def _cook_torrance_pass(n, alpha, beckmann, s):
    """SPEC = Cook-Torrance's lobe without Fresnel, BASE = Schlick's weight of V.H."""
    for k in range(n):
        s[HX, k], s[HY, k], s[HZ, k] = s[LX, k] + s[VX, k], s[LY, k] + s[VY, k], s[LZ, k] + s[VZ, k]
    _unit_pass(n, s[HX], s[HY], s[HZ], s[HX], s[HY], s[HZ], s[SPEC], s)
    for k in range(n):
        n_dot_h = s[NX, k] * s[HX, k] + s[NY, k] * s[HY, k] + s[NZ, k] * s[HZ, k]
        v_dot_h = s[VX, k] * s[HX, k] + s[VY, k] * s[HY, k] + s[VZ, k] * s[HZ, k]
        if beckmann:
            s[SPEC, k] = md.beckmann_smith_lobe(s[NDL, k], s[NDV, k], n_dot_h, alpha)
        else:
            s[SPEC, k] = md.ggx_smith_lobe(s[NDL, k], s[NDV, k], n_dot_h, alpha)
        s[BASE, k] = md.schlick_weight(v_dot_h)


@jit
def _blend_pass(n, out_r, out_g, out_b, f, fog_r, fog_g, fog_b):
    """OpenGL's fog blend of every point (`fog.fog_blend`)."""
    for k in range(n):
        out_r[k] = fg.fog_blend(out_r[k], f[k], fog_r)
        out_g[k] = fg.fog_blend(out_g[k], f[k], fog_g)
        out_b[k] = fg.fog_blend(out_b[k], f[k], fog_b)
