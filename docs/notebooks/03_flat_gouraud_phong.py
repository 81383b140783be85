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
# # Flat, Gouraud and Phong shading
#
# Follows **`004_e399e93550d2857a.txt`** (*Shading & Lighting*: "Polygonal Shading", "Flat
# Shading", "Mach Bands", "Gouraud Shading", "Phong Shading", "Approximating a Sphere" by
# recursive subdivision of a tetrahedron) and **`001_6545eaca3e1f0f5a.txt`** ("Shading Models for
# Polygons": constant-intensity shading, Gouraud shading "introduces Mach bands", Phong shading
# "normal-vector interpolation").
#
# The illumination model (the previous notebooks) gives the colour at a point; a *shading*
# method decides where it is evaluated:
#
# - **flat**: once per polygon, with the polygon's normal; every pixel of it gets that colour;
# - **Gouraud**: at the vertices, with vertex normals (the normalized average of the normals of
#   the faces that meet there), then the colours are interpolated across the polygon;
# - **Phong**: the vertex normals are interpolated and the model is evaluated at every pixel.

# %%
# %matplotlib inline
import os
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import rasterizer
from rasterizer import show

QUICK = os.environ.get("RASTERIZER_NOTEBOOK_QUICK") == "1"
SIZE = 160 if QUICK else 300
BACKEND = "numpy" if QUICK else "numba"
MODES = ("flat", "gouraud", "phong")


def scene(objects, lights, *, size=SIZE, height=2.4, material=None):
    return rasterizer.scene_from_dict({
        "render": {"width": size, "height": size, "background": [0, 0, 0], "backend": BACKEND},
        "camera": {"projection": "orthographic", "position": [0, 0, 10], "look_at": [0, 0, 0], "height": height},
        "ambient": {"color": [0.15, 0.15, 0.15]},
        "lights": lights,
        "materials": {"m": material or {"model": "blinn-phong", "ambient": [0.3, 0.2, 0.1],
                                        "diffuse": [0.75, 0.5, 0.25], "specular": [0.6, 0.6, 0.6],
                                        "shininess": 60}},
        "objects": [{**o, "material": "m"} for o in objects],
    })


sun = [{"type": "directional", "direction": [1, -0.8, -1.2], "color": [1, 1, 1]}]

# %% [markdown]
# ## One low-polygon sphere, three ways
#
# Seed 004's sphere: a tetrahedron subdivided twice (64 triangles), its vertices pushed onto the
# unit sphere. Flat shading shows every facet; Gouraud smooths the facets but keeps the
# polygonal silhouette and smears the highlight along edges; Phong shading puts the highlight
# where a real sphere has it.

# %%
low = scene([{"mesh": "sphere", "subdivisions": 2}], sun)
results = {mode: rasterizer.render(low, shading=mode) for mode in MODES}
show(list(results.values()), [f"{mode} (64 triangles)" for mode in MODES])

# %% [markdown]
# Seed 004's recursive subdivision, "start with a tetrahedron": subdivision levels 0 to 4 (4 to
# 1024 triangles), each mode in a row. More polygons hide the difference: Gouraud converges to
# Phong as the triangles shrink below the highlight's size.

# %%
levels = [0, 1, 2, 3, 4]
tiles, titles = [], []
for mode in MODES:
    for level in levels:
        tiles.append(rasterizer.render(scene([{"mesh": "sphere", "subdivisions": level}], sun, size=SIZE // 2),
                                       shading=mode))
        titles.append(f"{mode}, {4 ** (level + 1)} tris")
show(tiles, titles, columns=len(levels))

# %% [markdown]
# Seed 004's teapots: Newell's Utah teapot (`scenes/teapot.toml`) at a coarse tessellation
# (4 quads per Bézier patch side), three ways.

# %%
SCENES = next(p / "scenes" for p in [Path.cwd(), *Path.cwd().parents] if (p / "scenes" / "teapot.toml").exists())
teapot = tomllib.loads((SCENES / "teapot.toml").read_text())
teapot["objects"][0]["level"] = 4  # the scene's teapot is level 10
coarse = rasterizer.scene_from_dict(teapot, base_dir=SCENES)
show([rasterizer.render(coarse, shading=mode, width=SIZE * 4 // 3, height=SIZE, backend=BACKEND) for mode in MODES],
     [f"{mode}, teapot level 4" for mode in MODES])

# %% [markdown]
# ## Mach bands: an intensity profile across polygon edges
#
# Seed 004: "Human visual system is very sensitive to small differences in light intensity
# because of lateral inhibition". Its figure plots the light actually reflected (black) and the
# brightness as perceived (red): at an edge where the intensity changes, the eye overshoots, so
# a bright band runs along the lighter side and a dark band along the darker side.
#
# Below, the pixel values along one row of the flat and the Gouraud sphere (the row is marked in
# the images), with the polygon edges the row crosses (from the face-id image, `Result.face`)
# as grey lines. Flat shading is a staircase: a step at every edge. Gouraud shading is
# continuous but its slope jumps at every edge, and the eye marks those kinks too, which is why
# seed 001 says Gouraud shading "introduces Mach bands". The red curve is a simple model of lateral
# inhibition (the profile plus a multiple of its difference from a local average, a
# centre-surround filter), not a measurement: it shows where the bands are seen.

# %%
row = int(SIZE * 0.42)


def perceived(profile, width=max(2.0, SIZE / 60), gain=1.5):
    x = np.arange(-int(4 * width), int(4 * width) + 1)
    kernel = np.exp(-0.5 * (x / width) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(profile, len(x) // 2, mode="edge")
    local_mean = np.convolve(padded, kernel, mode="valid")
    return profile + gain * (profile - local_mean)


fig, axes = plt.subplots(2, 2, figsize=(11, 6.4), gridspec_kw={"width_ratios": [1, 2.2]})
for (ax_img, ax), mode in zip(axes, ("flat", "gouraud")):
    result = results[mode]
    pixels = result.to_uint8()
    lum = pixels[row].astype(float) @ [0.2126, 0.7152, 0.0722]  # luma of the displayed 8-bit pixels
    covered = result.face[row] >= 0
    cols = np.flatnonzero(covered)
    c0, c1 = cols[0], cols[-1] + 1
    edges = np.flatnonzero(np.diff(result.face[row, c0:c1]) != 0) + c0 + 0.5
    ax_img.imshow(pixels, interpolation="nearest")
    ax_img.axhline(row, color="cyan", lw=1)
    ax_img.set_title(f"{mode}: the profiled row (cyan)")
    ax_img.set_xlabel("x (pixels)")
    ax_img.set_ylabel("y (pixels)")
    for e in edges:
        ax.axvline(e, color="0.8", lw=0.8, zorder=0)
    x = np.arange(c0, c1)
    ax.plot(x, lum[c0:c1], "k-", lw=1.5, label="displayed intensity")
    ax.plot(x, perceived(lum[c0:c1]), "r-", lw=1, alpha=0.8, label="as perceived (lateral-inhibition model)")
    ax.set_xlim(c0, c1)
    ax.set_xlabel("x (pixels) along the row; grey: polygon edges")
    ax.set_ylabel("luma (0-255)")
    ax.set_title(f"{mode} shading: " + ("a step at every edge" if mode == "flat" else "a kink at every edge"))
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.2)
fig.tight_layout()
plt.show()

# %% [markdown]
# ## A highlight that Gouraud misses
#
# A large square of two triangles under a point light just above its centre. The mirror
# direction points at the eye only near the middle of the square, far from every vertex: the
# four vertices see only the dim edge of the highlight, so Gouraud interpolation has nothing
# to interpolate. Phong shading evaluates the model at every pixel and finds it. (The converse
# happens too: a highlight at a vertex is smeared over every triangle that shares it.)

# %%
square = [{"mesh": "plane", "size": 2.2, "divisions": 1, "transform": {"rotate": [90, 0, 0]}}]
lamp = [{"type": "point", "position": [0.1, 0.1, 1.2], "color": [1, 1, 1]}]
shiny = {"model": "blinn-phong", "ambient": [0.05, 0.1, 0.2], "diffuse": [0.1, 0.2, 0.45],
         "specular": [0.9, 0.9, 0.9], "shininess": 80}
square_scene = scene(square, lamp, material=shiny)
square_results = {mode: rasterizer.render(square_scene, shading=mode) for mode in ("gouraud", "phong")}
show(list(square_results.values()), ["Gouraud: no highlight", "Phong: the highlight"])

# %% [markdown]
# `rasterizer.explain` follows one pixel through the render: here the centre pixel, once per
# mode. Gouraud shading lit the triangle's three vertices and interpolated their colours: at each
# vertex N·H is about 0.86, and 0.86⁸⁰ is nothing. Phong shading lit the pixel itself, where
# N·H is almost 1.

# %%
middle = SIZE // 2
for mode in ("gouraud", "phong"):
    why = rasterizer.explain(square_scene, middle, middle, shading=mode)
    shading = why.samples[0].shading
    print(f"{mode}: lit at {len(shading.points)} point(s)")
    for point in shading.points:
        light = point.lights[0]
        print(f"  {point.where:9s} N.H = {light.n_dot_h:.4f}  specular = {light.specular[0]:.2e}")
    print(f"  the pixel's specular term: {why.terms['specular'][0]:.2e}, colour {np.round(why.rgb_linear, 4)}")

# %%
fig, ax = plt.subplots(figsize=(7, 3))
for mode, result in square_results.items():
    ax.plot(result.rgb[middle, :, 1], label=mode)
ax.set_xlabel("x (pixels) along the middle row")
ax.set_ylabel("green radiance (linear)")
ax.set_title("The same row of both images")
ax.legend()
ax.grid(alpha=0.3)
fig.tight_layout()
plt.show()
