"""The lighting equation at one surface point, in view space.

OpenGL 1.x fixed-function lighting, which is seed 004's Phong reflection
model with its 3x3 illumination matrix (separate ambient, diffuse and
specular colours per light) and seed 003's attenuation and spot factor:

  I = emission + ka Ia_global
      + sum_i att_i spot_i (ka Ia_i + cue sh_i (kd Id_i max(N.L, 0) + W Is_i spec_i))

  att_i  = 1 / (a0 + a1 d + a2 d^2)  for point and spot lights, 1 for
           directional ones (seed 003 "f_radatten"); the denominator is
           floored at ATTENUATION_FLOOR so a light exactly at the surface
           (d = 0, a0 = 0) stays finite.
  spot_i = max(-L.D, 0)^exponent inside the cone (cos >= cos cutoff), 0
           outside (seed 003, Warn's model; OpenGL's GL_SPOT_*); 1 for a
           cutoff of 180 degrees, as OpenGL (no cone, no falloff); with an
           `inner_cutoff`, times smoothstep(cos cutoff, cos inner, -L.D).
  spec_i = the model's lobe (`shading.models`), 0 where N.L <= 0.
  W      = ks (OpenGL; `specular_weight = "constant"`) or seed 003's W(theta)
           by Schlick with F0 = ks (`"fresnel"`, theta the angle of N and L).
  cue    = the fog factor f(d) with `[fog] apply = "cue"` (seed 000's depth
           cueing: diffuse and specular only), else 1.
  sh_i   = the share of light i that reaches the point (seed 001, "Shadows":
           `shading.shadow_lookup`'s depth-map test, or a shadow ray), 1
           for a light that casts no shadows; it multiplies kd Id_i max(N.L, 0)
           and the specular term, not ka Ia_i: the light's ambient part is
           not shadowed (OpenGL's ambient is light scattered everywhere).

With `[fog] apply = "blend"`, OpenGL's fog then blends the whole colour:
I' = f I + (1 - f) fog_color (`shading.fog`; d = |p_view|).

The normalized models and Cook-Torrance replace kd max(N.L, 0) and the lobe
by pi f cos(theta) (see `shading.models`). "unlit" is diffuse + emission
(fogged by "blend", untouched by "cue", which has no lit terms to scale).

V is the unit vector toward the eye at the origin (local viewer, OpenGL's
GL_LIGHT_MODEL_LOCAL_VIEWER true), or (0, 0, 1) with `[render] viewer =
"infinite"` (OpenGL's default, false). The normal is used as given: a
fragment of a front face whose interpolated normal faces away from the
viewer (N.V < 0) is not flipped; terms that divide by N.V (Cook-Torrance)
treat it as 0 (docs/architecture.md, "Lighting"). Which side is lit is
decided by the triangle's winding (`facing`), as OpenGL's two-sided
lighting does.

Written once for scalars and arrays: `m` (the material row), `env` and the
light loop are scalars; the point and normal may be arrays (the NumPy
backend, the per-point reference) or scalars (jitted, for the tests that
compare the batched lighting with it point by point). The Numba kernels
light in batches instead (`lighting_kernels.light_points`: the same leaves
in the same order, the same bits). Zero-length normals give no diffuse or
specular light (the guarded normalization leaves them zero), never NaN.
"""

from __future__ import annotations

import numpy as np

from rasterizer.jit import jit
from rasterizer.shading import fog as fg
from rasterizer.shading import models as md
from rasterizer.shading import tables as tb
from rasterizer.shading import variants as vr

ATTENUATION_FLOOR = 1e-9
#: Local viewer, no fog: what `shade_point` lights with.
DEFAULT_ENVIRONMENT = tb.DEFAULT_ENVIRONMENT


@jit
def facing(front, front_row, back_row):
    """(normal sign, material row) of a fragment from its triangle's facing.

    OpenGL's two-sided lighting: a back face (`front` false) of a two-sided
    surface (`back_row` >= 0) is lit with the negated normal and its back
    material; everything else with the normal as given and the front
    material (GL_LIGHT_MODEL_TWO_SIDE false lights back faces like front
    ones). Arithmetic only, so `front` and the rows may be arrays."""
    flip = (1 - front) * (back_row >= 0)
    # The sign from a boolean, so it takes the float type of the literals
    # (float32 in float32 shading; an integer times float32 is float64).
    return 1.0 - 2.0 * (flip > 0), front_row + (back_row - front_row) * flip


@jit
def shade_point(px, py, pz, nx, ny, nz, mats, m, lights, ga_r, ga_g, ga_b):
    """Linear RGB radiance leaving view-space point p with normal n toward the
    eye: `illuminate` with a local viewer and no fog."""
    return illuminate(px, py, pz, nx, ny, nz, mats, m, lights, ga_r, ga_g, ga_b, DEFAULT_ENVIRONMENT, vr.ALL)


@jit
def illuminate(px, py, pz, nx, ny, nz, mats, m, lights, ga_r, ga_g, ga_b, env, variant=vr.ALL, shadow=None,
               color=None, surface=None):
    """Linear RGB radiance leaving view-space point p with normal n toward the
    eye, with the scene-wide options of `env` (`tables.environment_table`).

    `variant` (`shading.variants`) names the terms evaluated; the others are
    skipped (a branch on a value fixed for the whole render). `shadow`: None
    (nothing is shadowed), or per light the share of it that reaches p,
    `shadow[i]` (a number, or an array beside the points; `shading.shadow_lookup`
    or a shadow ray): it multiplies light i's diffuse and specular terms,
    not its ambient term (OpenGL's ambient is not shadowed), with the
    SHADOWS variant bit (1 for a light that casts none: the same bits).
    `color`: None, or with the VERTEX_COLOR bit the point's (r, g, b)
    factors of the material's kd (numbers or arrays beside the points): a
    vertex colour, which replaces kd (`pack` gives its material kd = 1;
    docs/scene-format.md, "Vertex colours"). `surface`: None, or with the
    SURFACE_MAPS bit the point's factors of ka (r, g, b), of ks (r, g, b;
    of F0 for Cook-Torrance) and of the shininess, seven numbers or arrays
    (`shading.surface_maps`: a material's maps at the point, 1 without)."""
    model = mats[m, tb.M_MODEL]
    ka_r, ka_g, ka_b = mats[m, tb.M_AMBIENT], mats[m, tb.M_AMBIENT + 1], mats[m, tb.M_AMBIENT + 2]
    kd_r, kd_g, kd_b = mats[m, tb.M_DIFFUSE], mats[m, tb.M_DIFFUSE + 1], mats[m, tb.M_DIFFUSE + 2]
    ks_r, ks_g, ks_b = mats[m, tb.M_SPECULAR], mats[m, tb.M_SPECULAR + 1], mats[m, tb.M_SPECULAR + 2]
    shininess = mats[m, tb.M_SHININESS]
    if color is not None:
        if variant & vr.VERTEX_COLOR:
            kd_r, kd_g, kd_b = kd_r * color[0], kd_g * color[1], kd_b * color[2]
    f0_r, f0_g, f0_b = mats[m, tb.M_F0], mats[m, tb.M_F0 + 1], mats[m, tb.M_F0 + 2]
    per_point_shininess = False
    if surface is not None:
        if variant & vr.SURFACE_MAPS:
            # The maps' factors, in `lighting_kernels.light_points`' order.
            ka_r, ka_g, ka_b = ka_r * surface[0], ka_g * surface[1], ka_b * surface[2]
            ks_r, ks_g, ks_b = ks_r * surface[3], ks_g * surface[4], ks_b * surface[5]
            f0_r, f0_g, f0_b = f0_r * surface[3], f0_g * surface[4], f0_b * surface[5]
            shininess = shininess * surface[6]
            per_point_shininess = True
    if variant & vr.EMISSION:
        r = mats[m, tb.M_EMISSION] + px * 0.0
        g = mats[m, tb.M_EMISSION + 1] + px * 0.0
        b = mats[m, tb.M_EMISSION + 2] + px * 0.0
    else:
        r = px * 0.0
        g = px * 0.0
        b = px * 0.0

    # Fog factor of the eye distance (seed 000, 003; OpenGL fog).
    dist = fg.eye_distance(px, py, pz)
    fog_mode = int(env[tb.E_FOG_MODE]) if variant & vr.FOG else fg.FOG_NONE  # a tag: int either way
    blend = fog_mode != fg.FOG_NONE and env[tb.E_FOG_APPLY] == fg.FOG_BLEND
    if fog_mode != fg.FOG_NONE:
        f = fg.fog_factor(dist, fog_mode, env[tb.E_FOG_FRONT], env[tb.E_FOG_BACK], env[tb.E_FOG_DENSITY])
    else:
        f = dist * 0.0 + 1.0
    if fog_mode != fg.FOG_NONE and env[tb.E_FOG_APPLY] == fg.FOG_CUE:
        cue = f
    else:
        cue = dist * 0.0 + 1.0
    fog_r, fog_g, fog_b = env[tb.E_FOG_COLOR], env[tb.E_FOG_COLOR + 1], env[tb.E_FOG_COLOR + 2]

    if model == md.UNLIT:
        r, g, b = r + kd_r, g + kd_g, b + kd_b
        if blend:
            r, g, b = fg.fog_blend(r, f, fog_r), fg.fog_blend(g, f, fog_g), fg.fog_blend(b, f, fog_b)
        return r, g, b
    if variant & vr.AMBIENT:
        r = r + ka_r * ga_r
        g = g + ka_g * ga_g
        b = b + ka_b * ga_b
    if not variant & vr.LIGHTS:
        if blend:
            r, g, b = fg.fog_blend(r, f, fog_r), fg.fog_blend(g, f, fog_g), fg.fog_blend(b, f, fog_b)
        return r, g, b

    # Unit normal; zero stays zero.
    nx, ny, nz, _ = md.unit(nx, ny, nz)
    if env[tb.E_VIEWER] == tb.VIEWER_INFINITE:
        # Infinite viewer: V is the view direction reversed, the same everywhere.
        vx, vy, vz = px * 0.0, px * 0.0, px * 0.0 + 1.0
    else:
        # Local viewer: V points from the surface to the eye at the origin.
        vx, vy, vz, _ = md.unit(-px, -py, -pz)
    n_dot_v = nx * vx + ny * vy + nz * vz
    alpha = mats[m, tb.M_ROUGHNESS]
    beckmann = mats[m, tb.M_DISTRIBUTION] == md.BECKMANN
    fresnel_weight = mats[m, tb.M_SPECULAR_WEIGHT] == md.WEIGHT_FRESNEL

    for i in range(lights.shape[0]):
        kind = lights[i, tb.L_TYPE]
        if kind == tb.DIRECTIONAL:
            lx = -lights[i, tb.L_DIRECTION] + px * 0.0
            ly = -lights[i, tb.L_DIRECTION + 1] + px * 0.0
            lz = -lights[i, tb.L_DIRECTION + 2] + px * 0.0
            att = 1.0 + px * 0.0
        else:
            lx = lights[i, tb.L_POSITION] - px
            ly = lights[i, tb.L_POSITION + 1] - py
            lz = lights[i, tb.L_POSITION + 2] - pz
            lx, ly, lz, d_light = md.unit(lx, ly, lz)
            if variant & vr.ATTENUATION:
                a0 = lights[i, tb.L_ATTENUATION]
                a1 = lights[i, tb.L_ATTENUATION + 1]
                a2 = lights[i, tb.L_ATTENUATION + 2]
                att = 1.0 / np.maximum(a0 + a1 * d_light + a2 * d_light * d_light, ATTENUATION_FLOOR)
            else:
                att = 1.0 + px * 0.0  # every light has (1, 0, 0): exactly 1
            # OpenGL: a cutoff of 180 degrees (packed as cos = -1) means no
            # spot factor at all, whatever the exponent.
            if variant & vr.SPOT and kind == tb.SPOT and lights[i, tb.L_COS_CUTOFF] > -1.0:
                cos_s = -(
                    lx * lights[i, tb.L_DIRECTION]
                    + ly * lights[i, tb.L_DIRECTION + 1]
                    + lz * lights[i, tb.L_DIRECTION + 2]
                )
                cos_cut = lights[i, tb.L_COS_CUTOFF]
                inside = cos_s >= cos_cut
                att = att * np.power(np.maximum(cos_s, 0.0), lights[i, tb.L_EXPONENT]) * inside
                cos_inner = lights[i, tb.L_COS_INNER]
                if cos_inner > cos_cut:
                    # Smooth inner/outer cone: smoothstep from the cutoff (0) to
                    # the inner angle (1), on top of Warn's cos^exponent.
                    ramp = md.clamp01((cos_s - cos_cut) / (cos_inner - cos_cut))
                    att = att * (ramp * ramp * (3.0 - 2.0 * ramp))

        n_dot_l = nx * lx + ny * ly + nz * lz
        diff = md.lambert(n_dot_l)
        # Shadows scale the light's diffuse and specular terms (seed 001, "Shadows").
        shadowed = False
        sh = px * 0.0 + 1.0
        if shadow is not None:
            if variant & vr.SHADOWS:
                shadowed = True
                sh = shadow[i]
        if variant & vr.SPECULAR:
            phong = model == md.PHONG or model == md.PHONG_NORMALIZED
            blinn = model == md.BLINN_PHONG or model == md.BLINN_PHONG_NORMALIZED
            if phong and per_point_shininess:
                spec = md.phong_specular_each(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess)
            elif phong:
                spec = md.phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess)
            elif blinn and per_point_shininess:
                spec = md.blinn_phong_specular_each(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess)
            elif blinn:
                spec = md.blinn_phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess)
            else:
                spec = px * 0.0
            if variant & vr.NORMALIZED:
                if model == md.PHONG_NORMALIZED:
                    spec = spec * md.phong_normalization(shininess) * diff
                elif model == md.BLINN_PHONG_NORMALIZED:
                    spec = spec * md.blinn_phong_normalization(shininess) * diff
            if shadowed:
                spec = spec * sh

            if variant & vr.COOK_TORRANCE and model == md.COOK_TORRANCE:
                hx, hy, hz = lx + vx, ly + vy, lz + vz
                hx, hy, hz, _ = md.unit(hx, hy, hz)
                n_dot_h = nx * hx + ny * hy + nz * hz
                v_dot_h = vx * hx + vy * hy + vz * hz
                if beckmann:
                    lobe = md.beckmann_smith_lobe(n_dot_l, n_dot_v, n_dot_h, alpha)
                else:
                    lobe = md.ggx_smith_lobe(n_dot_l, n_dot_v, n_dot_h, alpha)
                if shadowed:
                    lobe = lobe * sh
                w = md.schlick_weight(v_dot_h)
                sr = (f0_r + (1.0 - f0_r) * w) * lobe
                sg = (f0_g + (1.0 - f0_g) * w) * lobe
                sb = (f0_b + (1.0 - f0_b) * w) * lobe
            elif variant & vr.FRESNEL_WEIGHT and fresnel_weight:
                sr = md.specular_weight_fresnel(ks_r, n_dot_l) * spec
                sg = md.specular_weight_fresnel(ks_g, n_dot_l) * spec
                sb = md.specular_weight_fresnel(ks_b, n_dot_l) * spec
            else:
                sr, sg, sb = ks_r * spec, ks_g * spec, ks_b * spec
        else:
            sr = px * 0.0
            sg = px * 0.0
            sb = px * 0.0

        if shadowed:
            diff = diff * sh  # after the normalized lobes took the unshadowed diff
        # Each pruned term is an exact zero in the full sum, so dropping it
        # from the sum leaves the same bits: (A + B) + 0 == A + B.
        lit_r = cue * (kd_r * diff * lights[i, tb.L_DIFFUSE])
        lit_g = cue * (kd_g * diff * lights[i, tb.L_DIFFUSE + 1])
        lit_b = cue * (kd_b * diff * lights[i, tb.L_DIFFUSE + 2])
        if variant & vr.AMBIENT:
            lit_r = ka_r * lights[i, tb.L_AMBIENT] + lit_r
            lit_g = ka_g * lights[i, tb.L_AMBIENT + 1] + lit_g
            lit_b = ka_b * lights[i, tb.L_AMBIENT + 2] + lit_b
        if variant & vr.SPECULAR:
            lit_r = lit_r + cue * (sr * lights[i, tb.L_SPECULAR])
            lit_g = lit_g + cue * (sg * lights[i, tb.L_SPECULAR + 1])
            lit_b = lit_b + cue * (sb * lights[i, tb.L_SPECULAR + 2])
        r = r + att * lit_r
        g = g + att * lit_g
        b = b + att * lit_b
    if blend:
        r, g, b = fg.fog_blend(r, f, fog_r), fg.fog_blend(g, f, fog_g), fg.fog_blend(b, f, fog_b)
    return r, g, b
