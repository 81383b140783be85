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
# # The Phong reflection model
#
# Follows the lecture notes **`000_6513f72eb49251f1.txt`** (Möller and Phillips, *Local
# Illumination*: "Examples: diffuse and ambient", "Specular reflection examples"), with the
# ks-by-shininess grid of **`001_6545eaca3e1f0f5a.txt`** ("Visual Effects of Specular
# Reflections") and the "Contributions in the Phong Lighting Model" figure of
# **`002_ce0174ac965c650c.txt`**.
#
# The colour of a surface point is the sum of three terms (seed 000, "Phong local illumination"):
#
# $$I = k_a L_a + k_d L_d \max(N\cdot L, 0) + k_s L_s \max(R\cdot V, 0)^n, \qquad R = 2(N\cdot L)N - L$$
#
# *ambient*: light that arrives from everywhere, independent of orientation; *diffuse*:
# Lambert's cosine law, the same from every viewpoint; *specular*: a highlight around the mirror
# direction R, narrower as the shininess n grows. Every image below is rendered by the package
# (`rasterizer.render`); nothing here re-implements the lighting.

# %%
# %matplotlib inline
import os

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

import rasterizer
from rasterizer import show

#: Quick mode (set by the test suite): small images, so the notebook runs in seconds.
QUICK = os.environ.get("RASTERIZER_NOTEBOOK_QUICK") == "1"
SIZE = 96 if QUICK else 200  # pixels per sphere image
#: Small images render as fast on the NumPy reference path as on the jitted one, and it
#: compiles nothing; both give the same pixels (the test suite compares them).
BACKEND = "numpy" if QUICK else "numba"


def sphere(material, *, light_direction=(1, -1, -1.2), light_position=None, ambient=0.0, model="phong",
           subdivisions=5, size=SIZE):
    """A unit sphere seen head-on through an orthographic camera, lit by one white light
    (directional, or a point light at `light_position`), with global ambient light `ambient`."""
    light = ({"type": "point", "position": list(light_position)} if light_position is not None
             else {"type": "directional", "direction": list(light_direction)})
    return rasterizer.scene_from_dict({
        "render": {"width": size, "height": size, "background": [0, 0, 0], "shading": "phong", "backend": BACKEND},
        "camera": {"projection": "orthographic", "position": [0, 0, 10], "look_at": [0, 0, 0], "height": 2.4},
        "ambient": {"color": [ambient] * 3},
        "lights": [{**light, "color": [1, 1, 1]}],
        "materials": {"m": {"model": model, **material}},
        "objects": [{"mesh": "sphere", "subdivisions": subdivisions, "material": "m"}],
    })


def grey(k):
    return [k, k, k]


# %% [markdown]
# ## Three terms that add up
#
# One orange plastic sphere, rendered once with its lighting terms as extra outputs
# (`render(scene, aovs=("ambient", "diffuse", "specular", ...))`, read back from `Result.aov`):
# the ambient, diffuse and specular contributions, in linear RGB before the display encoding.
# With the emission and the background (both zero on the sphere here) they add up to the
# rendered image exactly; the check below compares the arrays.
#
# Lighting is linear in the coefficients, so each term is also what the sphere looks like with
# the other two coefficients set to zero: the second check renders those three spheres.

# %%
orange = {"ambient": [0.25, 0.1, 0.03], "diffuse": [0.8, 0.35, 0.1], "specular": grey(0.6), "shininess": 30}
TERMS = ("emission", "ambient", "diffuse", "specular", "background")
full = rasterizer.render(sphere(orange, ambient=1.0), aovs=TERMS)
total = sum(full.aov[t] for t in TERMS)
print("largest |sum of the terms - rendered image| =", float(np.abs(total - full.rgb).max()))
assert np.allclose(total, full.rgb, rtol=0, atol=1e-12)

off = {"ambient": grey(0), "diffuse": grey(0), "specular": grey(0)}
for term in ("ambient", "diffuse", "specular"):
    only = rasterizer.render(sphere({**orange, **{k: v for k, v in off.items() if k != term}}, ambient=1.0))
    assert np.allclose(only.rgb, full.aov[term], rtol=0, atol=1e-12), term
print("each term equals the render with the other two coefficients set to zero")

show([full.aov["ambient"], full.aov["diffuse"], full.aov["specular"], total, full],
     ["ambient", "diffuse", "specular", "sum of the terms", "rendered (Phong)"])

# %% [markdown]
# ## Diffuse: sweeping kd (seed 000)
#
# Seed 000's first row: Lambertian reflection with $L_d = 1$ and $k_d = 0.4, 0.55, 0.7, 0.85, 1$,
# no ambient light: $I = k_d L_d \max(N\cdot L, 0)$. The terminator (where $N\cdot L = 0$) stays
# in place; only the brightness scales.

# %%
kds = [0.4, 0.55, 0.7, 0.85, 1.0]
show([rasterizer.render(sphere({"ambient": grey(0), "diffuse": grey(kd)}, model="lambert")) for kd in kds],
     [f"kd = {kd}" for kd in kds])

# %% [markdown]
# ## Adding ambient light: sweeping ka (seed 000)
#
# Seed 000's second row: the $k_d = 0.4$ sphere with ambient light added, $L_a = L_d = 1$ and
# $k_a = 0, 0.15, 0.3, 0.45, 0.6$. The unlit side rises from black to $k_a$; it carries no shape
# cue at all, which is why ambient light alone looks flat.

# %%
kas = [0.0, 0.15, 0.3, 0.45, 0.6]
show([rasterizer.render(sphere({"ambient": grey(ka), "diffuse": grey(0.4)}, model="lambert", ambient=1.0))
      for ka in kas],
     [f"ka = {ka}" for ka in kas])

# %% [markdown]
# ## Specular: sweeping the shininess n (seed 000)
#
# Seed 000's "Specular reflection examples": $L_a = L_d = 1$, $k_a = 0.1$, $k_d = 0.45$,
# $k_s = 0.25$ and $n = 3, 5, 10, 27, 200$, beside its graphs of $\cos^n\phi$. "Roughly, values
# of n between 100 and 200 correspond to metals and values between 5 and 10 give surfaces that
# look like plastic."

# %%
ns = [3, 5, 10, 27, 200]
show([rasterizer.render(sphere({"ambient": grey(0.1), "diffuse": grey(0.45), "specular": grey(0.25), "shininess": n},
                               ambient=1.0))
      for n in ns],
     [f"n = {n}" for n in ns])

phi = np.linspace(-np.pi / 2, np.pi / 2, 721)
fig, ax = plt.subplots(figsize=(6, 3.4))
for n in ns:
    ax.plot(np.degrees(phi), np.cos(phi) ** n, label=f"n = {n}")
ax.set_xlabel("angle φ between R and V (degrees)")
ax.set_ylabel("cosⁿ φ")
ax.set_title("Seed 000: the specular falloff cosⁿ φ")
ax.set_xticks([-90, -45, 0, 45, 90])
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()
plt.show()

# %% [markdown]
# ## ks by shininess (seed 001)
#
# Seed 001's "Visual Effects of Specular Reflections": rows $k_s = 1.0$ and $0.5$, columns
# shininess 8, 16, 32, 64, 128. The highlight narrows along a row and dims down a column; its
# colour is the light's (white), not the surface's (seed 001, "Summary of the Phong Model").

# %%
grid_ns = [8, 16, 32, 64, 128]
tiles, titles = [], []
for ks in (1.0, 0.5):
    for n in grid_ns:
        blue = {"ambient": [0.02, 0.04, 0.12], "diffuse": [0.15, 0.3, 0.75], "specular": grey(ks), "shininess": n}
        tiles.append(rasterizer.render(sphere(blue, ambient=1.0)))
        titles.append(f"ks = {ks}, n = {n}")
show(tiles, titles, columns=len(grid_ns))

# %% [markdown]
# ## kd and ka together (seed 001)
#
# Seed 001's "Visual effects of different values of Kd and Ka": rows $k_a = 0, 0.2, 0.4$ under a
# white ambient light, columns $k_d = 0.2, 0.4, 0.6, 0.8$.

# %%
grid_kas, grid_kds = [0.0, 0.2, 0.4], [0.2, 0.4, 0.6, 0.8]
show([rasterizer.render(sphere({"ambient": grey(ka), "diffuse": grey(kd)}, model="lambert", ambient=1.0))
      for ka in grid_kas for kd in grid_kds],
     [f"ka {ka}, kd {kd}" for ka in grid_kas for kd in grid_kds], columns=len(grid_kds))

# %% [markdown]
# ## Different angles of incident light (seed 000)
#
# The same sphere lit from directions 0°, 30°, 60°, 90° and 120° away from the viewer (seed 000,
# "Phong Illumination Model cont.: different angles of incident light"): the terminator moves
# across the sphere and the highlight with it, toward the rim.

# %%
angles = [0, 30, 60, 90, 120]
shiny = {"ambient": [0.1, 0.05, 0.02], "diffuse": [0.7, 0.4, 0.2], "specular": grey(0.5), "shininess": 40}
show([rasterizer.render(sphere(shiny, light_direction=(-np.sin(np.radians(a)), 0, -np.cos(np.radians(a))),
                               ambient=1.0)) for a in angles],
     [f"light at {a} deg" for a in angles])

# %% [markdown]
# ## Material properties (seed 004)
#
# Seed 004's "Material Properties" figure (after OpenGL's classic material demo): a blue sphere,
# rows with no, grey and blue ambient reflection; columns with the blue diffuse term alone, a white
# specular term of low shininess (n = 5), one of high shininess (n = 100), and an emissive term
# (light the surface gives off itself, lit or not).

# %%
# The values of OpenGL's demo: global ambient light 0.4, grey ambient reflection 0.7, diffuse
# (0.1, 0.5, 0.8), emission (0.3, 0.2, 0.2).
ambients = {"no ambient": grey(0), "grey ambient": grey(0.7), "blue ambient": [0.2, 0.3, 0.9]}
columns = {"diffuse": {}, "spec. n=5": {"specular": grey(1.0), "shininess": 5},
           "spec. n=100": {"specular": grey(1.0), "shininess": 100},
           "emission": {"emission": [0.3, 0.2, 0.2]}}
tiles, titles = [], []
for ambient_name, ambient_colour in ambients.items():
    for column_name, extra in columns.items():
        material = {"ambient": ambient_colour, "diffuse": [0.1, 0.5, 0.8], "specular": grey(0), **extra}
        tiles.append(rasterizer.render(sphere(material, ambient=0.4)))
        titles.append(f"{ambient_name}, {column_name}")
show(tiles, titles, columns=len(columns))

# %% [markdown]
# ## Try it: sliders for ka, kd, ks, n and the light position
#
# A point light at (x, y, z) (the sphere is the unit sphere at the origin; the camera looks down
# −z from z = 10, so z > 1 is in front). Each slider renders on release
# (`continuous_update=False`). Move the light behind the sphere (z < 0) to see the diffuse and
# specular terms vanish where N·L ≤ 0, leaving the ambient term.

# %%
def explore(ka=0.1, kd=0.6, ks=0.5, n=32, light_x=2.0, light_y=2.0, light_z=4.0):
    material = {"ambient": [ka, ka * 0.6, ka * 0.3], "diffuse": [kd, kd * 0.6, kd * 0.3], "specular": grey(ks),
                "shininess": n}
    scene = sphere(material, light_position=(light_x, light_y, light_z), ambient=1.0, size=2 * SIZE)
    show(rasterizer.render(scene), f"ka={ka:.2f} kd={kd:.2f} ks={ks:.2f} n={n} light=({light_x:.1f}, {light_y:.1f}, "
                                   f"{light_z:.1f})")


def slider(value, lo, hi, step, name):
    return widgets.FloatSlider(value=value, min=lo, max=hi, step=step, description=name, continuous_update=False)


widgets.interact(
    explore,
    ka=slider(0.1, 0, 1, 0.05, "ka"), kd=slider(0.6, 0, 1, 0.05, "kd"), ks=slider(0.5, 0, 1, 0.05, "ks"),
    n=widgets.IntSlider(value=32, min=1, max=512, description="n", continuous_update=False),
    light_x=slider(2, -6, 6, 0.5, "light x"), light_y=slider(2, -6, 6, 0.5, "light y"),
    light_z=slider(4, -6, 6, 0.5, "light z"),
);
