"""Reflection models: the leaf math of one light's diffuse and specular terms.

Each function works on scalars (inside Numba kernels) and on NumPy arrays
(the NumPy path calls the plain Python body), so it is written with
arithmetic and ufuncs only, never a data-dependent `if`. Every input is
guarded: dot products are clamped before `pow` so a base a hair above 1 or
below 0 (rounding) can neither overflow nor give NaN, whatever the shininess.
"""

from __future__ import annotations

import numpy as np

from rasterizer.kernels.jit import jit

#: Model tags in the packed material table (`shading.tables`).
UNLIT, LAMBERT, PHONG, BLINN_PHONG, PHONG_NORMALIZED, BLINN_PHONG_NORMALIZED, COOK_TORRANCE = range(7)
MODEL_TAGS = {
    "unlit": UNLIT,
    "lambert": LAMBERT,
    "phong": PHONG,
    "blinn-phong": BLINN_PHONG,
    "phong-normalized": PHONG_NORMALIZED,
    "blinn-phong-normalized": BLINN_PHONG_NORMALIZED,
    "cook-torrance": COOK_TORRANCE,
}


@jit
def clamp01(x):
    return np.minimum(np.maximum(x, 0.0), 1.0)


@jit
def lambert(n_dot_l):
    """Lambert's cosine law, I = Ip kd (L . N) (seed 003, "Lambert's cosine law";
    seed 004, "Diffuse Reflection"): the clamped cosine max(N . L, 0)."""
    return np.maximum(n_dot_l, 0.0)


@jit
def phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess):
    """Phong's specular lobe (R . V)^n, R = 2 (N . L) N - L (seed 003 "The Phong
    model", seed 004 "Specular Reflection"). Zero where N . L <= 0: a light
    behind the surface gives no highlight."""
    rx = 2.0 * n_dot_l * nx - lx
    ry = 2.0 * n_dot_l * ny - ly
    rz = 2.0 * n_dot_l * nz - lz
    r_dot_v = rx * vx + ry * vy + rz * vz
    return np.power(clamp01(r_dot_v), shininess) * (n_dot_l > 0.0)


@jit
def blinn_phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess):
    """Blinn-Phong's lobe (N . H)^n with the halfway vector H = (L + V) / |L + V|
    (seed 004 "Halfway Vector"; seed 002). L = -V has no halfway vector: H is
    taken as zero there, so the lobe is 0 (and N . L <= 0 anyway when V sees
    the lit side). Zero where N . L <= 0."""
    hx = lx + vx
    hy = ly + vy
    hz = lz + vz
    inv = 1.0 / np.maximum(np.sqrt(hx * hx + hy * hy + hz * hz), 1e-300)
    n_dot_h = (nx * hx + ny * hy + nz * hz) * inv
    return np.power(clamp01(n_dot_h), shininess) * (n_dot_l > 0.0)


@jit
def phong_normalization(shininess):
    """(n + 2) / 2: pi times the normalized Phong lobe's factor (n + 2) / (2 pi)
    (seed 002, "normalized Phong BRDF"). Radiance is pi f L cos(theta), so a
    white Lambertian (f = kd / pi) keeps OpenGL's kd L cos(theta) scale."""
    return (shininess + 2.0) * 0.5


@jit
def blinn_phong_normalization(shininess):
    """(n + 8) / 8: pi times the normalized Blinn-Phong factor (n + 8) / (8 pi)
    (seed 002, approximate; overshoots energy conservation by up to ~7.5%)."""
    return (shininess + 8.0) * 0.125


@jit
def ggx_smith_lobe(n_dot_l, n_dot_v, n_dot_h, alpha):
    """Cook-Torrance's D G / (4 (N.L)(N.V)) times pi (N.L), without Fresnel
    (seed 002, "Cook-Torrance"): GGX distribution
    D = a^2 / (pi ((N.H)^2 (a^2 - 1) + 1)^2) and Smith's separable
    geometry with the Schlick-GGX G1(x) = 2 x / (x + sqrt(a^2 + (1 - a^2) x^2)).
    Zero on the unlit side and where the viewer is below the surface."""
    nl = clamp01(n_dot_l)
    nv = clamp01(n_dot_v)
    nh = clamp01(n_dot_h)
    a2 = alpha * alpha
    denom = nh * nh * (a2 - 1.0) + 1.0
    d = a2 / np.maximum(np.pi * denom * denom, 1e-300)
    g1l = 2.0 * nl / np.maximum(nl + np.sqrt(a2 + (1.0 - a2) * nl * nl), 1e-300)
    g1v = 2.0 * nv / np.maximum(nv + np.sqrt(a2 + (1.0 - a2) * nv * nv), 1e-300)
    # pi * f * cos(theta_l) with f = D G / (4 nl nv): one nl cancels.
    lobe = np.pi * d * g1l * g1v / np.maximum(4.0 * nv, 1e-300)
    return lobe * (n_dot_l > 0.0) * (n_dot_v > 0.0)


@jit
def schlick_weight(cos_theta):
    """Schlick's Fresnel weight (1 - cos)^5: F = F0 + (1 - F0) w (seed 002).
    F = F0 at normal incidence and 1 at grazing."""
    c = 1.0 - clamp01(cos_theta)
    c2 = c * c
    return c2 * c2 * c


@jit
def roughness_from_shininess(shininess):
    """The GGX/Beckmann roughness a with the same lobe width as a Blinn-Phong
    exponent n: a = sqrt(2 / (n + 2)) (Walter et al. 2007)."""
    return np.sqrt(2.0 / (np.maximum(shininess, 0.0) + 2.0))
