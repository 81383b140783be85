# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Lights: attenuation, spotlights, directional light, depth cueing and fog
#
# Follows **`003_86b2427b9f1716a8.txt`** (Eckmann: the attenuation factor
# $f(d_L) = 1/(a_0 + a_1 d_L + a_2 d_L^2)$, the directional (spot) light with its angular limit
# and attenuation exponent $\cos^{a_l}\alpha$, depth cueing), **`000_6513f72eb49251f1.txt`**
# ("Depth Cueing / Illumination": the problems of $1/d^2$, linear fade between front and back
# distances, "a way to simulate fog"; "Improved light sources": distant light and spotlight) and
# **`004_e399e93550d2857a.txt`** ("Light Sources": point sources, spotlights, distant lights).
#
# The images are the project's scenes (`scenes/attenuation.toml`, `spotlight.toml`,
# `fog.toml`), loaded and changed one key at a time, at a smaller size.

# %%
# %matplotlib inline
import os
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import rasterizer
from rasterizer import show
from rasterizer.jit import python_function
from rasterizer.overrides import apply_override
from rasterizer.shading import fog

QUICK = os.environ.get("RASTERIZER_NOTEBOOK_QUICK") == "1"
SCALE = 0.3 if QUICK else 0.8  # of each scene's own image size
BACKEND = "numpy" if QUICK else "numba"
SCENES = next(p / "scenes" for p in [Path.cwd(), *Path.cwd().parents] if (p / "scenes" / "fog.toml").exists())


def scene_file(name, **changes):
    """A scene file, with key-path changes as the command line's -D KEY=VALUE (`__` for the dots
    of a key path; None removes a table), at SCALE of its size."""
    with open(SCENES / name, "rb") as f:
        d = tomllib.load(f)
    for key, value in changes.items():
        if value is None:  # a table removed
            d.pop(key)
        else:
            apply_override(d, key.replace("__", "."), value)
    d["render"]["width"] = int(d["render"]["width"] * SCALE)
    d["render"]["height"] = int(d["render"]["height"] * SCALE)
    d["render"]["backend"] = BACKEND
    return rasterizer.scene_from_dict(d, base_dir=SCENES)


# %% [markdown]
# ## Each light's share
#
# `scenes/lights.toml` has three lights: a red point light with quadratic attenuation, a green
# directional light and a blue spotlight. Lighting is a sum over lights (seed 003: "if we have
# more than one point light source … we sum up over all the light sources i"), and the render can
# return each light's terms on request (`aovs=("diffuse@0", ...)`, the light's index in the
# scene's `[[lights]]`): here the diffuse and specular light of each, which with the ambient
# and emission terms add up to the image.

# %%
lights_scene = scene_file("lights.toml")
names = [f"{term}@{i}" for i in range(3) for term in ("diffuse", "specular")]
parts = rasterizer.render(lights_scene, aovs=(*names, "ambient", "emission", "background"))
per_light = [parts.aov[f"diffuse@{i}"] + parts.aov[f"specular@{i}"] for i in range(3)]
rest = parts.aov["ambient"] + parts.aov["emission"] + parts.aov["background"]
assert np.allclose(sum(per_light) + rest, parts.rgb, rtol=0, atol=1e-12)
show(per_light + [parts], ["light 0: red point", "light 1: green directional", "light 2: blue spot",
                           "all three (+ ambient)"], columns=2)

# %% [markdown]
# ## Distance attenuation
#
# Light from a point source spreads over a sphere, so physically it falls as $1/d^2$. Seed 000
# lists the problems of using that as is: "too little change when light moves in far-away
# regions, wild change when object moves closer to light"; seed 003 therefore uses the inverse
# quadratic $f(d) = 1/(a_0 + a_1 d + a_2 d^2)$ (OpenGL's constant, linear and quadratic
# attenuation), whose $a_0$ keeps it finite near the light.

# %%
d = np.linspace(0.05, 14, 600)
choices = {"1 / d² (physical)": (0, 0, 1), "1 / (1 + 0.05 d²) (the scene's)": (1, 0, 0.05),
           "1 / (1 + 0.25 d)": (1, 0.25, 0), "1 (no attenuation)": (1, 0, 0)}
fig, ax = plt.subplots(figsize=(7, 3.6))
for label, (a0, a1, a2) in choices.items():
    ax.plot(d, 1 / (a0 + a1 * d + a2 * d * d), label=label)
for x in (3, 5.5, 8, 10.5, 13):
    ax.axvline(x, color="0.8", lw=0.8, zorder=0)
ax.set_ylim(0, 1.6)
ax.set_xlabel("distance d from the light (grey: the spheres below)")
ax.set_ylabel("attenuation f(d)")
ax.set_title("f(d) = 1 / (a0 + a1 d + a2 d²)")
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
fig.tight_layout()
plt.show()

# %% [markdown]
# `scenes/attenuation.toml`: a light (the small ball at the left) and identical spheres at
# distances 3, 5.5, 8, 10.5 and 13 from it, with each attenuation above.

# %%
images = [rasterizer.render(scene_file("attenuation.toml", **{"lights[0]__attenuation": list(a)}))
          for a in choices.values()]
show(images, [f"attenuation = {list(a)}" for a in choices.values()], columns=1)

# %% [markdown]
# ## Spotlights: cutoff and exponent
#
# Seed 003's directional light source (Warn's model; OpenGL's spotlight): a cone around the
# axis $V_l$, nothing lit outside the angular limit, and inside it the intensity falls as
# $\cos^{a_l}\alpha$ with α the angle between the axis and the direction to the point ("if al is
# 0, it's a point light source" limited to the cone). `scenes/spotlight.toml` sweeps the exponent
# 0, 2, 8, 32, 128 at a 20° cutoff; below it, the cutoff 10°, 20°, 30°, 45° at exponent 2.

# %%
alpha = np.radians(np.linspace(0, 50, 500))
fig, axes = plt.subplots(1, 2, figsize=(11, 3.4))
for e in (0, 2, 8, 32, 128):
    axes[0].plot(np.degrees(alpha), np.where(alpha <= np.radians(20), np.cos(alpha) ** e, 0), label=f"exponent {e}")
axes[0].set_title("cutoff 20°: spot factor against the exponent")
for c in (10, 20, 30, 45):
    axes[1].plot(np.degrees(alpha), np.where(alpha <= np.radians(c), np.cos(alpha) ** 2, 0), label=f"cutoff {c}°")
axes[1].set_title("exponent 2: spot factor against the cutoff")
for ax in axes:
    ax.set_xlabel("angle α from the spot axis (degrees)")
    ax.set_ylabel("spot factor cos^e(α), 0 outside")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
fig.tight_layout()
plt.show()

spots = rasterizer.render(scene_file("spotlight.toml"))
cutoffs = [10, 20, 30, 45]
cutoff_changes = {f"lights[{i}]__cutoff": c for i, c in enumerate(cutoffs)}
cutoff_changes.update({f"lights[{i}]__exponent": 2 for i in range(4)})
cutoff_changes.update({"lights[4]__color": [0, 0, 0]})  # the fifth spot off
cut = rasterizer.render(scene_file("spotlight.toml", **cutoff_changes))
show([spots, cut], ["exponent 0, 2, 8, 32, 128 (cutoff 20 degrees), left to right",
                    "cutoff 10, 20, 30, 45 degrees (exponent 2), left to right"], columns=1)

# %% [markdown]
# ## Directional (distant) light
#
# Seed 004: "Point on the surface to the light source doesn't change much as the distance
# increases. Replace a point source with a parallel source", a direction instead of a position
# (w = 0). On a flat floor a near point light gives a bright pool (L and the attenuation vary
# across the floor); a directional light from the same direction lights every point of a flat
# surface alike, so the floor is one flat tone and only the balls show shading.

# %%
point = scene_file("spotlight.toml", **{
    "lights": [{"type": "point", "position": [0, 4, 0], "color": [1, 0.95, 0.85], "attenuation": [1, 0, 0.08]}]})
directional = scene_file("spotlight.toml", **{
    "lights": [{"type": "directional", "direction": [0, -1, 0], "color": [0.6, 0.57, 0.5]}]})
show([rasterizer.render(point), rasterizer.render(directional)],
     ["point light 4 above the middle ball", "directional light straight down"], columns=1)

# %% [markdown]
# ## Depth cueing and fog
#
# Seed 000: depth cueing fades with the distance d from the viewer between a front distance f
# and a back distance b, "a way to simulate fog"; seed 003: "the nearer points … more intense
# than the further points … the intensity can be multiplied by a factor". With
# factor $f(d)$, OpenGL's fog blends $c' = f\,c + (1-f)\,c_{fog}$ (`apply = "blend"`); seed 000's
# depth cueing multiplies the diffuse and specular terms only (`apply = "cue"`, the ambient light
# stays). The factors below are the package's `shading.fog` functions.

# %%
fog_linear, fog_exp, fog_exp2 = (python_function(f) for f in (fog.fog_linear, fog.fog_exp, fog.fog_exp2))
dist = np.linspace(0, 40, 500)
fig, ax = plt.subplots(figsize=(7, 3.4))
ax.plot(dist, fog_linear(dist, 4.0, 34.0), label="linear, front 4, back 34 (fog.toml)")
ax.plot(dist, fog_exp(dist, 0.06), label="exp, density 0.06")
ax.plot(dist, fog_exp2(dist, 0.06), label="exp2, density 0.06")
ax.set_xlabel("eye distance d")
ax.set_ylabel("fog factor f(d) (1: no fog)")
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
fig.tight_layout()
plt.show()

variants = {
    "no fog": {"fog": None},
    "linear fog, blend (fog.toml)": {},
    "exp2 fog, density 0.06": {"fog": {"mode": "exp2", "density": 0.06, "color": [0.55, 0.6, 0.68]}},
    "depth cueing (linear, cue)": {"fog": {"mode": "linear", "front": 4, "back": 34, "apply": "cue"},
                                   "render__background": [0, 0, 0]},
}
show([rasterizer.render(scene_file("fog.toml", **changes)) for changes in variants.values()], list(variants),
     columns=2)

# %% [markdown]
# ## Shadows
#
# Seed 001 ("Shadows"): shadow algorithms determine which surfaces can be seen from the light
# source; a point (or spot) light gives hard shadows. The local model above lights each surface
# on its own, so a ball between the light and the floor does not darken it: the scene has to ask
# (`shadows = true`). `scenes/shadows.toml`: three balls and a box under a spot that casts
# shadows. The renderer draws the scene's depth from the light into a shadow map (its own front
# end and z-buffer, from the light's position) and tests each shaded point against it: lit when
# it is no farther from the light than the map says, less a small bias. Percentage-closer
# filtering (`shadow_pcf = r`) averages the test over a (2r + 1)² block of texels, which softens
# the map's stair-stepped edge (it is not a penumbra: the light is still a point).

# %%
MAP = 256 if QUICK else 1024  # texels per side of the shadow map
shadow_variants = {
    "shadows = false (the local model)": {"lights[0]__shadows": False},
    f"hard shadows, {MAP}² map": {},
    f"PCF radius 2 (5 x 5 taps), {MAP}² map": {"render__shadow_pcf": 2},
    "a coarse 64² map: its texels show": {"render__shadow_map_size": 64},
}
shadow_images = [rasterizer.render(scene_file("shadows.toml", **{"render__shadow_map_size": MAP, **changes}))
                 for changes in shadow_variants.values()]
# Shadows only take light away: the spot's diffuse and specular terms, never the other light's.
assert (shadow_images[1].rgb <= shadow_images[0].rgb + 1e-12).all()
assert (shadow_images[1].rgb < shadow_images[0].rgb - 0.05).any()
show(shadow_images, list(shadow_variants), columns=2)

# %% [markdown]
# ## Hard against soft shadows: area lights
#
# Seed 001 ("Light Sources": the distributed (area) light source; "Shadows": umbra and penumbra).
# A point light is seen or not: its shadow is hard. An area light can be partly hidden: where the
# occluder hides all of it the floor is in the umbra, where it hides part of it, in the penumbra,
# whose width grows with the distance from the occluder's edge (by similar triangles:
# $w\,h / (H - h)$ for an emitter of width $w$ at height $H$ and an edge at height $h$).
# `scenes/teapot_area_light.toml`: the teapot under a 3 x 2 rectangle. Its light is estimated with a
# fixed pattern of N points on the emitter, each a point emitter weighted by the emitter's cosine
# and its share of the area, each casting its own shadow map; the soft shadow is the average of N
# hard ones, so few samples show N copies of the hard shadow, and more samples blend them. First a
# point light of the same power at the rectangle's centre, for comparison.

# %%
with open(SCENES / "teapot_area_light.toml", "rb") as f:
    emitter = tomllib.load(f)["lights"][0]
point_light = {"type": "point", "position": emitter["position"], "color": emitter["color"],
               # the rectangle's radiance times its area, falling off as 1 / d^2 like the area light
               "intensity": emitter["intensity"] * emitter["size"][0] * emitter["size"][1],
               "attenuation": [0, 0, 1], "shadows": True}
soft_variants = {
    "a point light: a hard shadow": {"lights[0]": point_light, "render__shadow_pcf": 0},
    "area light, 4 samples, no PCF: four hard shadows": {"lights[0]__samples": 4, "render__shadow_pcf": 0},
    "area light, 16 samples, PCF 1 (the scene)": {},
    f"area light, {16 if QUICK else 64} samples, PCF 1": {"lights[0]__samples": 16 if QUICK else 64},
}
soft_images = [rasterizer.render(scene_file("teapot_area_light.toml", **changes)) for changes in soft_variants.values()]
# The area light's shadow is soft: fewer floor pixels are fully dark than under the point light.
floor_dark = [int((r.rgb.max(axis=2) < 0.05).sum()) for r in soft_images]
assert floor_dark[2] < floor_dark[0], floor_dark
show(soft_images, list(soft_variants), columns=2)
