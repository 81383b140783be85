"""Kernel variants: which lighting terms a shading kernel evaluates.

The render plan (`rasterizer.plan`) decides which terms can contribute;
`variant_flags` turns that into a bit set passed to the shading kernels
(Numba and NumPy alike) as a plain run-time int. The kernels test its bits
per batch of points, material and light, some inside the per-point loops;
each test has one outcome for the whole render (a perfectly predicted
branch), so a switched-off term is skipped, never evaluated, and one
compiled kernel serves every variant. (Until issue 15 the bits were a compile-time literal, one
compile of the whole shading kernel, 20-50 s, per variant a scene used,
for no speed measurable against the machine's noise: docs/architecture.md.)

A term is switched off only when its contribution is exactly zero (or its
factor exactly one) everywhere, so every variant gives the same bits as
ALL for the scenes it is chosen for.

VERTEX_COLOR is not a term but an input, so it is outside ALL: set (by
`passes.inputs.shading_inputs`, never by the plan) only when the packed
scene has vertex colours and the shading inputs carry them, it makes the
lighting read kd per point as the material's kd times the point's colour
factor (`pack`, docs/scene-format.md "Vertex colours"); without it the
kernels run exactly as before.

TEXTURE is an input too: set by the plan when a material it keeps has a
diffuse map (`shading.texture_sample`), always together with VERTEX_COLOR
(the texture multiplies the per-point colour factor, which is 1 where an
object has no vertex colours). Without it no texture code runs.

SURFACE_MAPS is an input too: set by the plan when a material it keeps has
a specular, shininess, ambient or normal map (`shading.surface_maps`). With
it the Phong drivers fill the lighting batch's factor rows of ks and ka and
of the shininess (B_KSR .. B_NS, 1 where a material has no such map) and
bend the batch's normal by a normal map, and `light_points` reads those
rows; the per-vertex and per-face lighting of Gouraud and flat shading runs
without it (their maps are applied per pixel to the lit terms,
`shade._mapped_shares`). Without it the kernels run exactly as before.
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
SHADOWS = 1 << 10  # some light casts shadows (`shading.shadow_lookup`)
ALL = (1 << 11) - 1
VERTEX_COLOR = 1 << 11  # kd times a per-point colour (not a term: outside ALL)
TEXTURE = 1 << 12  # kd times a material's diffuse map at the point (an input: outside ALL)
CUTOUT = 1 << 13  # some material's opacity map cuts fragments out (visibility.cutout; no shading kernel reads it)
SURFACE_MAPS = 1 << 14  # ks, ka, the shininess or the normal per point from a material's maps (an input)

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
    SHADOWS: "shadows",
    VERTEX_COLOR: "vertex-colour",
    TEXTURE: "texture",
    CUTOUT: "cut-out",
    SURFACE_MAPS: "surface-maps",
}


def describe(flags: int) -> str:
    on = [name for bit, name in NAMES.items() if flags & bit]
    return "+".join(on) if on else "colour-only"
