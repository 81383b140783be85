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
# # Z-buffer, scanline and A-buffer
#
# Follows **`000_6513f72eb49251f1.txt`** (*Local Illumination*: "Transparency", "Non-Refractive
# Transparency" with Porter and Duff's over operator, "Implementation - an example": a z-buffer
# that keeps "a depth-sorted list of visible surfaces at each pixel (A-buffer)", and the
# non-linear transparency factor) and **`003_86b2427b9f1716a8.txt`** (the scanline algorithm).
#
# Three ways to decide what is visible at a pixel:
#
# - **z-buffer**: keep the nearest depth per pixel; a fragment wins if it is nearer;
# - **scanline**: one row at a time, spans between edge crossings, depth only where spans change
#   (notebook 04);
# - **A-buffer**: keep *every* fragment in front of the nearest opaque one, sorted by depth, and
#   blend them: what transparency needs.
#
# For opaque scenes the three give the same picture, bit for bit.

# %%
# %matplotlib inline
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import rasterizer
from rasterizer import show
from rasterizer.pack import pack_scene
from rasterizer.pipeline import screen_triangles
from rasterizer.shading.transparency import is_opaque, over, transparency_factor
from rasterizer.visibility.abuffer import abuffer

QUICK = os.environ.get("RASTERIZER_NOTEBOOK_QUICK") == "1"
WIDTH = 160 if QUICK else 480
BACKEND = "numpy" if QUICK else "numba"
SCENES = next(p / "scenes" for p in [Path.cwd(), *Path.cwd().parents] if (p / "scenes" / "transparency.toml").exists())

# %% [markdown]
# ## The same scene three ways
#
# A sphere sunk into the floor and pushed into a box: the surfaces interpenetrate, and where
# the nearest polygon changes inside a span the scanline engine decides it per pixel
# (`split_spans`).

# %%
opaque_scene = rasterizer.scene_from_dict({
    "render": {"width": WIDTH, "height": WIDTH * 2 // 3, "background": [0.05, 0.05, 0.08], "backend": BACKEND},
    "camera": {"position": [1.2, 2.0, 4.2], "look_at": [0, 0.6, 0], "fov": 40},
    "ambient": {"color": [0.15, 0.15, 0.15]},
    "lights": [{"type": "point", "position": [3, 5, 4], "color": [1, 1, 1]}],
    "materials": {
        "clay": {"model": "blinn-phong", "ambient": [0.6, 0.3, 0.1], "diffuse": [0.8, 0.4, 0.15],
                 "specular": [0.4, 0.4, 0.4], "shininess": 30},
        "steel": {"model": "blinn-phong", "ambient": [0.45, 0.5, 0.6], "diffuse": [0.5, 0.58, 0.7],
                  "specular": [0.6, 0.6, 0.6], "shininess": 60},
        "floor": {"model": "lambert", "ambient": [0.4, 0.4, 0.4], "diffuse": [0.5, 0.5, 0.5]},
    },
    "objects": [
        {"name": "floor", "mesh": "plane", "size": 6, "material": "floor"},
        {"name": "box", "mesh": "cube", "size": 1.2, "material": "steel",
         "transform": {"translate": [-0.3, 0.6, -0.3], "rotate": [0, 25, 0]}},
        {"name": "sphere", "mesh": "sphere", "subdivisions": 4, "radius": 0.6, "material": "clay",
         "transform": {"translate": [0.35, 0.3, 0.3]}},
    ],
})
three = {vis: rasterizer.render(opaque_scene, visibility=vis) for vis in ("zbuffer", "scanline", "abuffer")}
show(list(three.values()), ["z-buffer", "scanline", "A-buffer"])
for vis, result in three.items():
    same = np.array_equal(result.rgb, three["zbuffer"].rgb) and np.array_equal(result.depth, three["zbuffer"].depth)
    work = {k: result.stats[k] for k in ("depth_tests", "depth_evaluations", "spans", "split_spans",
                                         "stored_fragments") if k in result.stats}
    print(f"{vis:9s} same colours and depths as the z-buffer: {same};  {work}")

# %% [markdown]
# ## Depth maps
#
# What the z-buffer keeps per pixel: the window depth in [0, 1] (0 at the near plane, 1 at the
# far plane; empty pixels are +inf, shown white). Depth is linear in screen space, so equal
# steps of window depth are not equal distances: most of the range is spent close to the eye.

# %%
fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
for ax, (vis, result) in zip(axes, three.items()):
    depth = np.where(np.isfinite(result.depth), result.depth, np.nan)
    shown = ax.imshow(depth, cmap="viridis_r", interpolation="nearest")
    ax.set_title(f"{vis}: window depth")
    ax.set_xlabel("x (pixels)")
    ax.set_ylabel("y (pixels)")
    fig.colorbar(shown, ax=ax, label="window depth (0 near, 1 far)", shrink=0.85)
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Transparency: the fragment list of one pixel
#
# `scenes/transparency.toml`: two glass spheres in front of an opaque one, a tinted pane and three
# overlapping sheets (red, green, blue, opacity 0.5). Its render uses the A-buffer. At a pixel the
# A-buffer stores the nearest opaque fragment that covers it (the *cut*: everything behind it is
# hidden) and the fragments in front of it, nearest first (seed 000: "if it's in front of nearest
# opaque surface … insert by z into the list").
#
# The list below is the package's own A-buffer (`rasterizer.visibility.abuffer`) run on the
# scene's screen triangles, each fragment named by its object.

# %%
scene = rasterizer.load_scene(SCENES / "transparency.toml")
size = {"width": WIDTH, "height": WIDTH * 2 // 3}
glass = rasterizer.render(scene, backend=BACKEND, **size)
packed = pack_scene(scene)
screen = screen_triangles(scene, **size)  # the front end's output at the render size
material = packed.triangle_material[screen.source]
opaque = np.array([is_opaque(packed.materials[m]) for m in material])
lists = abuffer(screen, opaque, layers=scene.render.layers, samples=1, backend=BACKEND)


def object_of(screen_triangle):
    return packed.object_names[packed.face_object[packed.triangle_face[screen.source[screen_triangle]]]]


# The pixel: the one with the most fragments near where the three sheets overlap.
px, py = int(WIDTH * 0.8), int(WIDTH * 2 // 3 * 0.5)
counts = lists.count
best = np.unravel_index(np.argmax(np.where(np.abs(np.arange(WIDTH)[None, :] - px) < WIDTH // 8, counts, -1)),
                        counts.shape)
py, px = int(best[0]), int(best[1])
print(f"pixel ({px}, {py}): {counts[py, px]} fragments in front of the cut, nearest first")
for k in range(counts[py, px]):
    t = lists.tri[py, px, k]
    m = packed.materials[material[t]]
    kind = f"opacity {m.opacity}" if m.transparency is None else f"transparency factor {m.transparency}"
    print(f"  {k}: {object_of(t):14s} depth {lists.depth[py, px, k]:.6f}  {kind}")
cut = lists.cut_tri[py, px]
print(f"  cut: {object_of(cut) if cut >= 0 else 'background':14s} depth {lists.cut_depth[py, px]:.6f}  opaque")

fig, ax = plt.subplots(figsize=(7, 4.6))
ax.imshow(glass.to_uint8(), interpolation="nearest")
ax.plot(px, py, "o", ms=14, mfc="none", mec="yellow", mew=2)
ax.set_title(f"A-buffer render; circled: pixel ({px}, {py})")
ax.set_xlabel("x (pixels)")
ax.set_ylabel("y (pixels)")
plt.show()

# %% [markdown]
# The same pixel through `rasterizer.explain`: each fragment's colour (the surface lit there)
# and opacity, and its share of the pixel after front-to-back compositing with the over
# operator: the nearest keeps α of the pixel, the next α(1 − α₀), and so on; what is left goes to
# the cut (here the background). The shares times the colours add up to the rendered pixel.

# %%
why = rasterizer.explain(scene, px, py, backend=BACKEND, **size)
sample = why.samples[0]
composited = sample.background_weight * np.array(scene.render.background)
for f in sample.fragments:
    print(f"{f.role:8s} {f.triangle.object:12s} depth {f.depth:.6f}  alpha {f.alpha:.2f}  "
          f"colour {np.round(f.shading.rgb, 3)}  share {f.weight:.3f}")
    composited = composited + f.weight * np.array(f.shading.rgb)
print(f"background share {sample.background_weight:.3f}")
print("sum of shares x colours:", np.round(composited, 6), " rendered:", np.round(glass.rgb[py, px], 6))
assert np.allclose(composited, glass.rgb[py, px], rtol=0, atol=1e-9)

# %% [markdown]
# ## The over operator
#
# Seed 000: $C_{out} = C_{in}(1-\alpha) + C\,\alpha$, applied back to front, or equivalently front
# to back with premultiplied colours (Porter and Duff). `transparency.over` is the package's
# operator (premultiplied, associative). Three sheets of opacity 0.5 over a white background,
# composited in depth order; the colour a pixel gets depends on the order, which is why the
# fragments must be sorted.

# %%
red, green, blue = (np.array(c, dtype=float) for c in ([0.9, 0.1, 0.1], [0.1, 0.9, 0.1], [0.1, 0.2, 0.9]))
white = (np.ones(3), 1.0)


def composite(layers_front_to_back, background=white):
    rgb, alpha = np.zeros(3), 0.0
    for colour, a in layers_front_to_back:  # front to back: accumulated over the next one
        rgb, alpha = over(rgb, alpha, colour * a, a)
    return over(rgb, alpha, *background)[0]


orders = {"R over G over B": [(red, 0.5), (green, 0.5), (blue, 0.5)],
          "B over G over R": [(blue, 0.5), (green, 0.5), (red, 0.5)],
          "G over R over B": [(green, 0.5), (red, 0.5), (blue, 0.5)]}
swatches = [np.broadcast_to(composite(layers), (48, 96, 3)) for layers in orders.values()]
for name, layers in orders.items():
    print(f"{name}: {np.round(composite(layers), 3)}")
show(swatches, list(orders), scale=1)

# %% [markdown]
# ## The non-linear transparency factor
#
# A flat transparency makes a glass sphere look like a disc. Seed 000: the material is thicker
# where it is seen edge-on, so use
# $t = t_{min} + (t_{max} - t_{min})\,(1 - (1 - |N_z|)^p)$ with $N_z$ the view-space normal's z:
# most transparent ($t_{max}$) facing the eye, least ($t_{min}$) at the silhouette; the power p
# sets how quickly it falls. Plotted with the package's `transparency.transparency_factor`, then
# rendered on a glass sphere in front of a striped wall.

# %%
nz = np.linspace(0, 1, 400)
fig, ax = plt.subplots(figsize=(6.5, 3.5))
for p in (1, 2, 3, 5, 10):
    ax.plot(nz, transparency_factor(nz, 0.15, 0.85, p), label=f"p = {p}")
ax.set_xlabel("|Nz| (0 at the silhouette, 1 facing the eye)")
ax.set_ylabel("transparency t (1 - opacity)")
ax.set_title("t = t_min + (t_max - t_min)(1 - (1 - |Nz|)^p), t_min = 0.15, t_max = 0.85")
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()
plt.show()


def glass_ball(transparency):
    material = {"model": "blinn-phong", "ambient": [0.05, 0.08, 0.1], "diffuse": [0.2, 0.35, 0.45],
                "specular": [1, 1, 1], "shininess": 120, **transparency}
    stripes = [{"name": f"stripe{i}", "mesh": "plane", "size": 0.5, "material": "dark" if i % 2 else "light",
                "transform": {"rotate": [90, 0, 0], "translate": [-1.75 + 0.5 * i, 0, -1.5],
                              "scale": [1, 1, 8]}} for i in range(8)]
    return rasterizer.scene_from_dict({
        "render": {"width": WIDTH // 2, "height": WIDTH // 2, "background": [1, 1, 1], "visibility": "abuffer",
                   "backend": BACKEND},
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 30},
        "ambient": {"color": [0.2, 0.2, 0.2]},
        "lights": [{"type": "directional", "direction": [-0.3, -0.4, -1], "color": [1, 1, 1]}],
        "materials": {"glass": material,
                      "dark": {"model": "unlit", "diffuse": [0.1, 0.1, 0.1]},
                      "light": {"model": "unlit", "diffuse": [0.9, 0.85, 0.6]}},
        "objects": stripes + [{"name": "ball", "mesh": "sphere", "subdivisions": 4, "radius": 0.9,
                               "material": "glass"}],
    })


variants = {"opacity 0.5 (flat)": {"opacity": 0.5}}
variants.update({f"factor, p = {p}": {"transparency": {"min": 0.15, "max": 0.85, "power": p}} for p in (1, 3, 10)})
show([rasterizer.render(glass_ball(v)) for v in variants.values()], list(variants), scale=2 if QUICK else 1)
