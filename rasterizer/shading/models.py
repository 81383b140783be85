"""Reflection models: the leaf math of one light's diffuse and specular terms.

Each function works on scalars (inside Numba kernels) and on NumPy arrays
(the NumPy path calls the plain Python body), so it is written with
arithmetic and ufuncs only, never a data-dependent `if`. Every input is
guarded: dot products are clamped before `pow` so a base a hair above 1 or
below 0 (rounding) can neither overflow nor give NaN, whatever the shininess.

Conventions. N, L, V are unit vectors (L toward the light, V toward the
eye), H = (L + V) / |L + V|, R = 2 (N.L) N - L. A BRDF f relates reflected
radiance to incident irradiance, L_o = f L_i cos(theta_i) (seed 002,
rendering equation). The shading code works with radiance scaled by pi,
`pi f L_i cos(theta_i)`, so a white Lambertian surface (f = kd / pi) keeps
OpenGL's kd L_i (N.L). The `*_brdf` functions return f itself, for tests
(Helmholtz reciprocity, albedo) and notebooks; the lobes used by the
shading are checked against them.

Energy conservation (seed 002, "Lighting Models and BRDFs"). The
directional albedo R(w_i) = integral of f(w_i, w_o) cos(theta_o) over the
hemisphere is <= 1 for every w_i when
  lambert                 kd <= 1 (R = kd exactly);
  phong-normalized        kd + ks <= 1: the lobe's albedo is at most ks,
                          reached at normal incidence (seed 002's
                          R_Phong(0) = ks), so the sum is at most kd + ks;
  blinn-phong-normalized  kd + ks <= 1 up to the approximation of its
                          (n + 8) / (8 pi) factor, which overshoots ks by
                          up to ~7.5% (DESIGN section 8);
  cook-torrance           the specular lobe alone: D is normalized
                          (integral of D(h) cos(theta_h) dw_h = 1), G <= 1
                          and F <= 1, so its albedo is <= max F <= 1;
                          Lambert added on top can exceed 1 where F -> 1
                          (grazing), as in seed 002's Ir = Ii (N.L)(ks Rs + kd).
The non-normalized OpenGL models (phong, blinn-phong) are not BRDFs:
their lobe does not narrow its peak as it sharpens, so they do not
conserve energy for any fixed ks (seed 002: they "glow" without the cos).
"""

from __future__ import annotations

import numpy as np

from rasterizer.jit import jit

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
#: Cook-Torrance microfacet distributions.
GGX, BECKMANN = 0, 1
DISTRIBUTION_TAGS = {"ggx": GGX, "beckmann": BECKMANN}
#: Phong-family specular fraction W(theta) (seed 003).
WEIGHT_CONSTANT, WEIGHT_FRESNEL = 0, 1
SPECULAR_WEIGHT_TAGS = {"constant": WEIGHT_CONSTANT, "fresnel": WEIGHT_FRESNEL}

#: Microfacet roughness is floored here: alpha -> 0 is a mirror (D a Dirac
#: delta), whose peak 1 / (pi alpha^2) would overflow with the light scale.
ALPHA_MIN = 1e-3


#: `unit` takes the direct formula for vectors whose largest |component| is
#: in this range: squares and their sum are then far from under- and overflow.
UNIT_DIRECT_MIN, UNIT_DIRECT_MAX = 2.0**-500, 2.0**500
#: `lobe_power` squares repeatedly for whole exponents up to this.
SQUARING_MAX_EXPONENT = 1024
#: The bits of a whole exponent up to SQUARING_MAX_EXPONENT (`lobe_power_each`).
SQUARING_BITS = 11
#: Floors that keep a division by a quantity that may be 0 finite (0 / 0
#: would be NaN): a tiny denominator, far below anything a scene produces.
DIVISION_FLOOR = 1e-300
#: The smallest subnormal: `unit_scaled` divides by max(m, it), so 0 / it stays 0.
SMALLEST_SUBNORMAL = 5e-324
PI = np.pi
#: `lobe_power` flushes its running product and powers to 0 below this, so
#: they never become subnormal numbers (x86 computes on subnormals about
#: 100 times slower): in float64 nothing (0; a float64 lobe is not
#: subnormal in practice), in float32 2^-62, where the products of two kept
#: values stay normal float32 (>= 2^-124) and a dropped lobe is below
#: 2^-62 ~ 2e-19 of the light: invisible.
LOBE_FLOOR = 0.0
#: Their values in float32 shading (`shading.float32`), where 1e-300 and
#: 5e-324 are 0: the smallest normal float32 as the division floor and
#: float32's own smallest subnormal; and the range where `unit`'s squares
#: and their sum stay normal float32 numbers (2^-126 .. 2^128).
FLOAT32_VALUES = {
    "UNIT_DIRECT_MIN": np.float32(2.0**-60),
    "UNIT_DIRECT_MAX": np.float32(2.0**60),
    "DIVISION_FLOOR": np.finfo(np.float32).tiny,
    "SMALLEST_SUBNORMAL": np.float32(np.finfo(np.float32).smallest_subnormal),
    "LOBE_FLOOR": np.float32(2.0**-62),
}


@jit
def unit_direct(x, y, z):
    """(x, y, z) / |(x, y, z)| and the length, for vectors of moderate size
    (largest |component| within [UNIT_DIRECT_MIN, UNIT_DIRECT_MAX])."""
    length = np.sqrt(x * x + y * y + z * z)
    inv = 1.0 / length
    return x * inv, y * inv, z * inv, length


@jit
def unit_scaled(x, y, z, m):
    """`unit` for any finite vector, m its largest |component|: divided by m
    first, so squaring can neither underflow (a 1e-200 normal would square to
    0 and be blown up by any floor on the length) nor overflow; a zero vector
    stays zero."""
    d = np.maximum(m, SMALLEST_SUBNORMAL)  # 0 / d stays 0
    sx = x / d
    sy = y / d
    sz = z / d
    length = np.sqrt(sx * sx + sy * sy + sz * sz)
    inv = 1.0 / np.maximum(length, 1.0)  # |s| >= 1 unless the vector is zero
    return sx * inv, sy * inv, sz * inv, m * length


@jit
def unit(x, y, z):
    """(x, y, z) / |(x, y, z)| and the length, safe for every finite input.

    Vectors of moderate size (nearly all of them) take the direct formula,
    one square root and one division; tiny, huge and zero ones the scaled
    one (`unit_scaled`), which costs three more divisions on the critical
    path. A scalar (Numba) branches; arrays (NumPy) pick per element the
    branch that element would take as a scalar, so both give the same bits."""
    m = np.maximum(np.maximum(np.abs(x), np.abs(y)), np.abs(z))
    if isinstance(m, (float, np.float32)):
        if UNIT_DIRECT_MIN <= m <= UNIT_DIRECT_MAX:
            return unit_direct(x, y, z)
        return unit_scaled(x, y, z, m)
    direct = (m >= UNIT_DIRECT_MIN) & (m <= UNIT_DIRECT_MAX)
    dx, dy, dz, dl = unit_direct(np.where(direct, x, 1.0), np.where(direct, y, 0.0), np.where(direct, z, 0.0))
    sx, sy, sz, sl = unit_scaled(x, y, z, m)
    return np.where(direct, dx, sx), np.where(direct, dy, sy), np.where(direct, dz, sz), np.where(direct, dl, sl)


@jit
def lobe_power(x, n):
    """x^n for x in [0, 1] and a material's exponent n >= 0 (the same n for
    every element of an array x). A whole n up to SQUARING_MAX_EXPONENT is
    raised by repeated squaring: at most 2 log2(n) multiplications, several
    times faster than pow (a specular lobe's pow sits on the critical path
    of every lit pixel). Each squaring doubles the relative rounding error
    of the base, so the result is within about n ulps of x^n (measured:
    4e-15 relative at n = 48, 8e-14 at n = 1000; far below what a 16-bit
    image resolves); in float32, values below LOBE_FLOOR become 0. Other
    exponents use pow."""
    if n == np.floor(n) and 0.0 <= n <= SQUARING_MAX_EXPONENT:
        k = int(n)
        result = x * 0.0 + 1.0
        base = x
        while k > 0:
            if k & 1:
                result = result * base
                if LOBE_FLOOR > 0.0:
                    result = result * (result >= LOBE_FLOOR)
            k >>= 1
            if k > 0:
                base = base * base
                if LOBE_FLOOR > 0.0:
                    base = base * (base >= LOBE_FLOOR)
        return result
    return np.power(x, n)


@jit
def lobe_power_each(x, n):
    """`lobe_power` with an exponent per element (a shininess map,
    `shading.surface_maps`): x and n both numbers or both arrays. Branch-free
    so one body serves both: the whole exponents' repeated squarings run over
    every bit up to SQUARING_MAX_EXPONENT, each factor selected as base or 1
    (on * base + (1 - on) is exactly one of them), which multiplies the same
    values in the same order as `lobe_power`, so a whole n gives its bits;
    other exponents take pow, selected the same way (pow is finite here: x
    in [0, 1], n >= 0)."""
    # Flags as floats (a boolean times a float keeps the float's type, in float32 too).
    whole = ((n == np.floor(n)) * 1.0) * (n >= 0.0) * (n <= SQUARING_MAX_EXPONENT)
    k = np.floor(n * whole)
    result = x * 0.0 + 1.0
    base = x
    for _ in range(SQUARING_BITS):
        half = np.floor(k * 0.5)
        on = k - 2.0 * half  # the lowest remaining bit, 0.0 or 1.0
        result = result * (on * base + (1.0 - on))
        if LOBE_FLOOR > 0.0:
            # lobe_power's flush after a multiplication (1 where this bit is off).
            result = result * (1.0 - on * (result < LOBE_FLOOR))
        k = half
        base = base * base
        if LOBE_FLOOR > 0.0:
            base = base * (base >= LOBE_FLOOR)
    power = np.power(x, n)
    return whole * result + (1.0 - whole) * power


@jit
def clamp01(x):
    return np.minimum(np.maximum(x, 0.0), 1.0)


@jit
def lambert(n_dot_l):
    """Lambert's cosine law, I = Ip kd (L . N) (seed 003, "Lambert's cosine law";
    seed 004, "Diffuse Reflection"): the clamped cosine max(N . L, 0).
    As a BRDF, f = kd / pi (`lambert_brdf`), whose albedo is kd."""
    return np.maximum(n_dot_l, 0.0)


@jit
def phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess):
    """Phong's specular lobe (R . V)^n, R = 2 (N . L) N - L (seed 003 "The Phong
    model", seed 004 "Specular Reflection", seed 002 "Phong Reflection Model").
    Zero where N . L <= 0: a light behind the surface gives no highlight
    (OpenGL)."""
    return lobe_power(phong_lobe_base(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l), shininess) * (n_dot_l > 0.0)


@jit
def phong_lobe_base(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l):
    """clamp01(R . V) with R = 2 (N . L) N - L: what Phong's lobe raises to the shininess."""
    rx = 2.0 * n_dot_l * nx - lx
    ry = 2.0 * n_dot_l * ny - ly
    rz = 2.0 * n_dot_l * nz - lz
    return clamp01(rx * vx + ry * vy + rz * vz)


@jit
def phong_specular_each(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess):
    """`phong_specular` with a shininess per point (`lobe_power_each`)."""
    return lobe_power_each(phong_lobe_base(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l), shininess) * (n_dot_l > 0.0)


@jit
def blinn_phong_specular_each(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess):
    """`blinn_phong_specular` with a shininess per point (`lobe_power_each`)."""
    hx, hy, hz, _ = unit(lx + vx, ly + vy, lz + vz)
    n_dot_h = nx * hx + ny * hy + nz * hz
    return lobe_power_each(clamp01(n_dot_h), shininess) * (n_dot_l > 0.0)


@jit
def blinn_phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess):
    """Blinn-Phong's lobe (N . H)^n with the halfway vector H = (L + V) / |L + V|
    (seed 004 "Halfway Vector"; seed 002 "Blinn-Phong Reflection": n' ~ 4n
    gives about Phong's highlight). L = -V has no halfway vector: H is taken
    as zero there, so the lobe is 0 (and N . L <= 0 anyway when V sees the
    lit side). Zero where N . L <= 0 (OpenGL)."""
    hx = lx + vx
    hy = ly + vy
    hz = lz + vz
    hx, hy, hz, _ = unit(hx, hy, hz)
    n_dot_h = nx * hx + ny * hy + nz * hz
    return lobe_power(clamp01(n_dot_h), shininess) * (n_dot_l > 0.0)


@jit
def phong_normalization(shininess):
    """(n + 2) / 2: pi times the normalized Phong lobe's factor (n + 2) / (2 pi)
    (seed 002, "normalized Phong BRDF"): f = ks (n + 2) / (2 pi) (R.V)^n,
    reciprocal, with directional albedo at most ks (at normal incidence), so
    kd + ks <= 1 conserves energy. Radiance is pi f L cos(theta), so a white
    Lambertian (f = kd / pi) keeps OpenGL's kd L cos(theta) scale."""
    return (shininess + 2.0) * 0.5


@jit
def blinn_phong_normalization(shininess):
    """(n + 8) / 8: pi times the normalized Blinn-Phong factor (n + 8) / (8 pi)
    (seed 002, "approximately"): f = ks (n + 8) / (8 pi) (N.H)^n, reciprocal;
    an approximation that overshoots energy conservation by up to ~7.5%
    (kd + ks <= 1 keeps the albedo below about 1.075)."""
    return (shininess + 8.0) * 0.125


@jit
def specular_weight_fresnel(ks, n_dot_l):
    """Seed 003's W(theta), "the fraction of specularly reflected light ... a
    function on theta, the angle between L and N", as Schlick's
    approximation with F0 = ks: W = ks + (1 - ks) (1 - cos theta)^5. Equals
    ks at normal incidence and 1 at grazing; the constant choice W = ks is
    OpenGL's. (A weight of L alone breaks Helmholtz reciprocity.)"""
    return ks + (1.0 - ks) * schlick_weight(n_dot_l)


# -- microfacet model (Cook-Torrance, seed 002) -------------------------------


@jit
def ggx_d(n_dot_h, alpha):
    """GGX (Trowbridge-Reitz) distribution D = a^2 / (pi ((N.H)^2 (a^2 - 1) + 1)^2)
    (seed 002, "D - Microfacet Distribution"). Normalized:
    integral of D(h) cos(theta_h) dw_h over the hemisphere = 1."""
    a = np.maximum(alpha, ALPHA_MIN)
    nh = clamp01(n_dot_h)
    a2 = a * a
    denom = nh * nh * (a2 - 1.0) + 1.0
    return a2 / np.maximum(PI * denom * denom, DIVISION_FLOOR)


@jit
def ggx_g1(n_dot_x, alpha):
    """Smith's masking function for GGX, exact: G1(x) = 2 x / (x + sqrt(a^2 + (1 - a^2) x^2))
    with x = N.L or N.V (Walter et al. 2007, eq. 34). 0 at grazing, 1 along N."""
    a = np.maximum(alpha, ALPHA_MIN)
    x = clamp01(n_dot_x)
    a2 = a * a
    return 2.0 * x / np.maximum(x + np.sqrt(a2 + (1.0 - a2) * x * x), DIVISION_FLOOR)


@jit
def beckmann_d(n_dot_h, alpha):
    """Beckmann distribution D = exp(-tan^2(theta_h) / a^2) / (pi a^2 cos^4(theta_h))
    (seed 002 names it with Gaussian and GGX). Normalized like `ggx_d`.
    tan^2 = (1 - c^2) / c^2 with c = N.H; both divisions are floored, so
    c -> 0 gives exp(-huge) / floor = 0, never NaN."""
    a = np.maximum(alpha, ALPHA_MIN)
    c = clamp01(n_dot_h)
    a2 = a * a
    c2 = c * c
    e = np.exp((c2 - 1.0) / np.maximum(a2 * c2, DIVISION_FLOOR))
    return e / np.maximum(PI * a2 * c2 * c2, DIVISION_FLOOR)


@jit
def beckmann_g1(n_dot_x, alpha):
    """Smith's masking function for Beckmann, Walter et al. 2007's rational
    approximation (eq. 27, within 0.35% of the erf form): with
    b = x / (a sqrt(1 - x^2)),
      G1 = (3.535 b + 2.181 b^2) / (1 + 2.276 b + 2.577 b^2)  for b < 1.6, else 1.
    Written branch-free: the fraction at min(b, 1.6), capped at 1 (at 1.6 it
    is 1.00003). 0 at grazing, 1 along N."""
    a = np.maximum(alpha, ALPHA_MIN)
    x = clamp01(n_dot_x)
    s = np.sqrt(np.maximum(1.0 - x * x, 0.0))
    b = np.minimum(x / np.maximum(a * s, DIVISION_FLOOR), 1.6)
    g = (3.535 * b + 2.181 * b * b) / (1.0 + 2.276 * b + 2.577 * b * b)
    return np.minimum(g, 1.0)


@jit
def ggx_smith_lobe(n_dot_l, n_dot_v, n_dot_h, alpha):
    """Cook-Torrance's D G / (4 (N.L)(N.V)) times pi (N.L), without Fresnel
    (seed 002, "Cook-Torrance Model"): GGX D (`ggx_d`) and Smith's separable
    geometry G = G1(N.L) G1(N.V) (`ggx_g1`). Zero on the unlit side and where
    the viewer is below the surface (N.V <= 0: the masking of a facet seen
    from behind, docs/architecture.md "Lighting")."""
    nv = clamp01(n_dot_v)
    d = ggx_d(n_dot_h, alpha)
    g1l = ggx_g1(n_dot_l, alpha)
    g1v = ggx_g1(n_dot_v, alpha)
    # pi * f * cos(theta_l) with f = D G / (4 nl nv): one nl cancels.
    lobe = PI * d * g1l * g1v / np.maximum(4.0 * nv, DIVISION_FLOOR)
    return lobe * (n_dot_l > 0.0) * (n_dot_v > 0.0)


@jit
def beckmann_smith_lobe(n_dot_l, n_dot_v, n_dot_h, alpha):
    """`ggx_smith_lobe` with Beckmann's D and its Smith G1 (`beckmann_d`, `beckmann_g1`)."""
    nv = clamp01(n_dot_v)
    d = beckmann_d(n_dot_h, alpha)
    g1l = beckmann_g1(n_dot_l, alpha)
    g1v = beckmann_g1(n_dot_v, alpha)
    lobe = PI * d * g1l * g1v / np.maximum(4.0 * nv, DIVISION_FLOOR)
    return lobe * (n_dot_l > 0.0) * (n_dot_v > 0.0)


@jit
def schlick_weight(cos_theta):
    """Schlick's Fresnel weight (1 - cos)^5: F = F0 + (1 - F0) w (seed 002,
    "F - Fresnel term"). F = F0 at normal incidence and 1 at grazing."""
    c = 1.0 - clamp01(cos_theta)
    c2 = c * c
    return c2 * c2 * c


@jit
def schlick_fresnel(f0, cos_theta):
    """Schlick's approximation F = F0 + (1 - F0) (1 - cos)^5 (seed 002). For
    Cook-Torrance cos = V.H (= L.H); F0 is the specular colour for metals
    (tinted) and about 0.04 for dielectrics (white highlights)."""
    return f0 + (1.0 - f0) * schlick_weight(cos_theta)


@jit
def roughness_from_shininess(shininess):
    """The GGX/Beckmann roughness a with the same lobe width as a Blinn-Phong
    exponent n: a = sqrt(2 / (n + 2)) (Walter et al. 2007)."""
    return np.sqrt(2.0 / (np.maximum(shininess, 0.0) + 2.0))


# -- BRDF values f(L, V), for reciprocity and albedo checks --------------------


@jit
def lambert_brdf(kd):
    """f = kd / pi (seed 002, "Lambertian BRDF"): reciprocal, albedo kd."""
    return kd / PI


@jit
def phong_normalized_brdf(nx, ny, nz, lx, ly, lz, vx, vy, vz, ks, shininess):
    """Seed 002's normalized Phong BRDF f = ks (n + 2) / (2 pi) max(R.V, 0)^n,
    zero unless both L and V are above the surface. R.V = 2 (N.L)(N.V) - L.V
    is symmetric in L and V, so f(L, V) = f(V, L)."""
    n_dot_l = nx * lx + ny * ly + nz * lz
    n_dot_v = nx * vx + ny * vy + nz * vz
    lobe = phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess)
    return ks * lobe * phong_normalization(shininess) / PI * (n_dot_v > 0.0)


@jit
def blinn_phong_normalized_brdf(nx, ny, nz, lx, ly, lz, vx, vy, vz, ks, shininess):
    """Seed 002's normalized Blinn-Phong BRDF f = ks (n + 8) / (8 pi) (N.H)^n,
    zero unless both L and V are above the surface; H is symmetric in L, V."""
    n_dot_l = nx * lx + ny * ly + nz * lz
    n_dot_v = nx * vx + ny * vy + nz * vz
    lobe = blinn_phong_specular(nx, ny, nz, lx, ly, lz, vx, vy, vz, n_dot_l, shininess)
    return ks * lobe * blinn_phong_normalization(shininess) / PI * (n_dot_v > 0.0)


@jit
def cook_torrance_brdf(nx, ny, nz, lx, ly, lz, vx, vy, vz, f0, alpha, distribution):
    """Cook-Torrance f = F(V.H) D(N.H) G1(N.L) G1(N.V) / (4 (N.L)(N.V)) (seed 002),
    computed directly from D and G1 (not from the shading lobe, which is
    checked against it). Zero unless both L and V are above the surface.
    Every factor is symmetric in L and V (V.H = L.H), so f is reciprocal."""
    hx, hy, hz = lx + vx, ly + vy, lz + vz
    inv_h = 1.0 / np.maximum(np.sqrt(hx * hx + hy * hy + hz * hz), DIVISION_FLOOR)
    n_dot_h = (nx * hx + ny * hy + nz * hz) * inv_h
    v_dot_h = (vx * hx + vy * hy + vz * hz) * inv_h
    n_dot_l = nx * lx + ny * ly + nz * lz
    n_dot_v = nx * vx + ny * vy + nz * vz
    if distribution == BECKMANN:
        dg = beckmann_d(n_dot_h, alpha) * beckmann_g1(n_dot_l, alpha) * beckmann_g1(n_dot_v, alpha)
    else:
        dg = ggx_d(n_dot_h, alpha) * ggx_g1(n_dot_l, alpha) * ggx_g1(n_dot_v, alpha)
    f = schlick_fresnel(f0, v_dot_h) * dg / np.maximum(4.0 * clamp01(n_dot_l) * clamp01(n_dot_v), DIVISION_FLOOR)
    return f * (n_dot_l > 0.0) * (n_dot_v > 0.0)
