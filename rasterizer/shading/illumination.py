"""The lighting equation at one surface point, in view space.

OpenGL 1.x fixed-function lighting, which is seed 004's Phong reflection
model with its 3x3 illumination matrix (separate ambient, diffuse and
specular colours per light) and seed 003's attenuation and spot factor:

  I = emission + ka Ia_global
      + sum_i att_i spot_i (ka Ia_i + kd Id_i max(N.L, 0) + ks Is_i spec_i)

  att_i  = 1 / (a0 + a1 d + a2 d^2)  for point and spot lights, 1 for
           directional ones (seed 003 "f_radatten"); the denominator is
           floored at ATTENUATION_FLOOR so a light exactly at the surface
           (d = 0, a0 = 0) stays finite.
  spot_i = max(-L.D, 0)^exponent inside the cone (cos >= cos cutoff), 0
           outside (seed 003, Warn's model; OpenGL's GL_SPOT_*).
  spec_i = the model's lobe (`shading.models`), 0 where N.L <= 0.

The normalized models and Cook-Torrance replace kd max(N.L, 0) and the lobe
by pi f cos(theta) (see `shading.models`). "unlit" is diffuse + emission.

Written once for scalars and arrays: `m` (the material row) and the light
loop are scalars; the point and normal may be arrays (NumPy path) or
scalars (Numba kernels). Zero-length normals give no diffuse or specular
light (the guarded normalization leaves them zero), never NaN.
"""

from __future__ import annotations

import numpy as np

from rasterizer.kernels.jit import jit
from rasterizer.shading import models as md
from rasterizer.shading import tables as tb

ATTENUATION_FLOOR = 1e-9


@jit
def shade_point(px, py, pz, nx, ny, nz, mats, m, lights, ga_r, ga_g, ga_b):
    """Linear RGB radiance leaving view-space point p with normal n toward the eye."""
    model = mats[m, tb.M_MODEL]
    ka_r, ka_g, ka_b = mats[m, tb.M_AMBIENT], mats[m, tb.M_AMBIENT + 1], mats[m, tb.M_AMBIENT + 2]
    kd_r, kd_g, kd_b = mats[m, tb.M_DIFFUSE], mats[m, tb.M_DIFFUSE + 1], mats[m, tb.M_DIFFUSE + 2]
    ks_r, ks_g, ks_b = mats[m, tb.M_SPECULAR], mats[m, tb.M_SPECULAR + 1], mats[m, tb.M_SPECULAR + 2]
    shininess = mats[m, tb.M_SHININESS]
    r = mats[m, tb.M_EMISSION] + px * 0.0
    g = mats[m, tb.M_EMISSION + 1] + px * 0.0
    b = mats[m, tb.M_EMISSION + 2] + px * 0.0
    if model == md.UNLIT:
        return r + kd_r, g + kd_g, b + kd_b
    r = r + ka_r * ga_r
    g = g + ka_g * ga_g
    b = b + ka_b * ga_b

    # Unit normal; zero stays zero.
    inv_n = 1.0 / np.maximum(np.sqrt(nx * nx + ny * ny + nz * nz), 1e-300)
    nx, ny, nz = nx * inv_n, ny * inv_n, nz * inv_n
    # Local viewer: V points from the surface to the eye at the origin.
    inv_v = 1.0 / np.maximum(np.sqrt(px * px + py * py + pz * pz), 1e-300)
    vx, vy, vz = -px * inv_v, -py * inv_v, -pz * inv_v
    n_dot_v = nx * vx + ny * vy + nz * vz
    alpha = md.roughness_from_shininess(shininess)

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
            dist = np.sqrt(lx * lx + ly * ly + lz * lz)
            inv_d = 1.0 / np.maximum(dist, 1e-300)
            lx, ly, lz = lx * inv_d, ly * inv_d, lz * inv_d
            a0 = lights[i, tb.L_ATTENUATION]
            a1 = lights[i, tb.L_ATTENUATION + 1]
            a2 = lights[i, tb.L_ATTENUATION + 2]
            att = 1.0 / np.maximum(a0 + a1 * dist + a2 * dist * dist, ATTENUATION_FLOOR)
            if kind == tb.SPOT:
                cos_s = -(
                    lx * lights[i, tb.L_DIRECTION]
                    + ly * lights[i, tb.L_DIRECTION + 1]
                    + lz * lights[i, tb.L_DIRECTION + 2]
                )
                inside = cos_s >= lights[i, tb.L_COS_CUTOFF]
                att = att * np.power(np.maximum(cos_s, 0.0), lights[i, tb.L_EXPONENT]) * inside

        n_dot_l = nx * lx + ny * ly + nz * lz
        if model == md.PHONG or model == md.PHONG_NORMALIZED:
            spec = md.phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess)
        elif model == md.BLINN_PHONG or model == md.BLINN_PHONG_NORMALIZED:
            spec = md.blinn_phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess)
        else:
            spec = px * 0.0
        diff = md.lambert(n_dot_l)
        if model == md.PHONG_NORMALIZED:
            spec = spec * md.phong_normalization(shininess) * diff
        elif model == md.BLINN_PHONG_NORMALIZED:
            spec = spec * md.blinn_phong_normalization(shininess) * diff

        if model == md.COOK_TORRANCE:
            hx, hy, hz = lx + vx, ly + vy, lz + vz
            inv_h = 1.0 / np.maximum(np.sqrt(hx * hx + hy * hy + hz * hz), 1e-300)
            n_dot_h = (nx * hx + ny * hy + nz * hz) * inv_h
            v_dot_h = (vx * hx + vy * hy + vz * hz) * inv_h
            lobe = md.ggx_smith_lobe(n_dot_l, n_dot_v, n_dot_h, alpha)
            w = md.schlick_weight(v_dot_h)
            sr = (ks_r + (1.0 - ks_r) * w) * lobe
            sg = (ks_g + (1.0 - ks_g) * w) * lobe
            sb = (ks_b + (1.0 - ks_b) * w) * lobe
        else:
            sr, sg, sb = ks_r * spec, ks_g * spec, ks_b * spec

        r = r + att * (ka_r * lights[i, tb.L_AMBIENT] + kd_r * diff * lights[i, tb.L_DIFFUSE] + sr * lights[i, tb.L_SPECULAR])
        g = g + att * (
            ka_g * lights[i, tb.L_AMBIENT + 1] + kd_g * diff * lights[i, tb.L_DIFFUSE + 1] + sg * lights[i, tb.L_SPECULAR + 1]
        )
        b = b + att * (
            ka_b * lights[i, tb.L_AMBIENT + 2] + kd_b * diff * lights[i, tb.L_DIFFUSE + 2] + sb * lights[i, tb.L_SPECULAR + 2]
        )
    return r, g, b
