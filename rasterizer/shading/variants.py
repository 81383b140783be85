"""Kernel variants: which lighting terms a shading kernel compiles in.

The render plan (`rasterizer.plan`) decides which terms can contribute;
`variant_flags` turns that into a bit set passed to the shading kernels as
a compile-time literal (`numba.literally`), so Numba compiles one kernel
per variant a scene actually uses -- cached on disk like every kernel, and
never the combinatorial set at import -- with the switched-off terms'
code removed, not skipped at run time. The NumPy path receives the same
bits as a plain int and branches on them once per material and light.

A term is switched off only when its contribution is exactly zero (or its
factor exactly one) everywhere, so every variant gives the same bits as
ALL for the scenes it is chosen for.
"""

from __future__ import annotations

EMISSION = 1 << 0  # material emission colours
AMBIENT = 1 << 1  # ka times global and per-light ambient light
LIGHTS = 1 << 2  # the per-light loop at all (diffuse, specular)
SPECULAR = 1 << 3  # any specular lobe
ATTENUATION = 1 << 4  # 1 / (a0 + a1 d + a2 d^2) for some light
SPOT = 1 << 5  # some spot light with a cone
FOG = 1 << 6  # fog or depth cueing
COOK_TORRANCE = 1 << 7  # a Cook-Torrance material
NORMALIZED = 1 << 8  # a normalized Phong / Blinn-Phong material
FRESNEL_WEIGHT = 1 << 9  # seed 003's W(theta) specular weight
ALL = (1 << 10) - 1

NAMES = {
    EMISSION: "emission",
    AMBIENT: "ambient",
    LIGHTS: "lights",
    SPECULAR: "specular",
    ATTENUATION: "attenuation",
    SPOT: "spot",
    FOG: "fog",
    COOK_TORRANCE: "cook-torrance",
    NORMALIZED: "normalized",
    FRESNEL_WEIGHT: "fresnel-weight",
}


def describe(flags: int) -> str:
    on = [name for bit, name in NAMES.items() if flags & bit]
    return "+".join(on) if on else "colour-only"
