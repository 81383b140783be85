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
# # Phong vs Blinn-Phong, and energy
#
# Follows **`002_ce0174ac965c650c.txt`** (Garth, *Surfaces*): "Blinn-Phong Lighting Model" (its
# figure of Phong highlights for n = 1 … 1000 above Blinn-Phong ones for n′ = 4 … 4000), the
# polar plots of the specular lobe, "Lighting Models and BRDFs" (why the raw lobe glows at
# grazing angles and how the normalization fixes it) and the Cook-Torrance terms D, F and G.
# The halfway vector is also in **`004_e399e93550d2857a.txt`** ("Halfway Vector").
#
# Phong's lobe is $(R\cdot V)^n$; Blinn's replaces the reflection vector by the halfway vector
# $H = (L+V)/|L+V|$ and uses $(N\cdot H)^{n'}$. Since the angle between N and H is about half the
# angle between R and V, $n' \approx 4n$ gives about the same highlight.
#
# The curves below evaluate the package's own reflection functions
# (`rasterizer/shading/models.py`) as plain NumPy (`rasterizer.jit.python_function`), the same
# leaves the renderer's kernels call.

# %%
# %matplotlib inline
import os

import matplotlib.pyplot as plt
import numpy as np

import rasterizer
from rasterizer import show
from rasterizer.jit import python_function
from rasterizer.shading import models

QUICK = os.environ.get("RASTERIZER_NOTEBOOK_QUICK") == "1"
SIZE = 80 if QUICK else 150
BACKEND = "numpy" if QUICK else "numba"
#: Hemisphere integration grid (polar x azimuth) for the albedo curves.
GRID = (60, 120) if QUICK else (240, 480)

phong_specular = python_function(models.phong_specular)
blinn_phong_specular = python_function(models.blinn_phong_specular)
phong_normalized_brdf = python_function(models.phong_normalized_brdf)
blinn_phong_normalized_brdf = python_function(models.blinn_phong_normalized_brdf)
cook_torrance_brdf = python_function(models.cook_torrance_brdf)
ggx_d, beckmann_d = python_function(models.ggx_d), python_function(models.beckmann_d)
ggx_g1, beckmann_g1 = python_function(models.ggx_g1), python_function(models.beckmann_g1)
schlick_fresnel = python_function(models.schlick_fresnel)


def sphere(material, model, light_direction=(0.45, -0.45, -1), size=SIZE):
    """A unit sphere, orthographic, one white directional light and an infinite viewer
    (V = (0, 0, 1) everywhere), so every highlight sits in the same place."""
    return rasterizer.scene_from_dict({
        "render": {"width": size, "height": size, "background": [0, 0, 0], "shading": "phong",
                   "viewer": "infinite", "backend": BACKEND},
        "camera": {"projection": "orthographic", "position": [0, 0, 10], "look_at": [0, 0, 0], "height": 2.3},
        "ambient": {"color": [0.1, 0.1, 0.1]},
        "lights": [{"type": "directional", "direction": list(light_direction), "color": [1, 1, 1]}],
        "materials": {"m": {"model": model, **material}},
        "objects": [{"mesh": "sphere", "subdivisions": 5, "material": "m"}],
    })


def plastic(n):
    return {"ambient": [0.3, 0.12, 0.05], "diffuse": [0.3, 0.12, 0.05], "specular": [0.7, 0.7, 0.7], "shininess": n}


# %% [markdown]
# ## Highlights side by side: n′ ≈ 4n (seed 002)
#
# Top row Phong with n = 1, 5, 10, 25, 50, 100, 250, 500, 1000; bottom row Blinn-Phong with
# n′ = 4n. (The same figure is `scenes/phong_vs_blinn.toml`.)

# %%
ns = [1, 10, 100, 1000] if QUICK else [1, 5, 10, 25, 50, 100, 250, 500, 1000]  # quick mode: fewer points
tiles = [rasterizer.render(sphere(plastic(n), "phong")) for n in ns]
tiles += [rasterizer.render(sphere(plastic(4 * n), "blinn-phong")) for n in ns]
show(tiles, [f"Phong {n}" for n in ns] + [f"Blinn {4 * n}" for n in ns], columns=len(ns))

# %% [markdown]
# "… similar highlights except near grazing angles." With the light behind the sphere (120° and
# 150° from the view direction) the highlights sit near the silhouette, and the two lobes part:
# Phong's smears into a long crescent along the rim, Blinn-Phong's stays compact.

# %%
tiles, titles = [], []
for angle in (120, 150):
    a = np.radians(angle)
    behind = (-np.sin(a), 0, -np.cos(a))  # the way the light travels; the light is toward (sin a, 0, cos a)
    tiles += [rasterizer.render(sphere(plastic(25), "phong", behind, 2 * SIZE)),
              rasterizer.render(sphere(plastic(100), "blinn-phong", behind, 2 * SIZE))]
    titles += [f"Phong n = 25, light at {angle} deg", f"Blinn n' = 100, light at {angle} deg"]
show(tiles, titles)

# %% [markdown]
# ## The specular lobe as a polar plot (seed 002)
#
# Seed 002's polar plot: fix the incident direction L (here 45° from the normal N, which points
# up), sweep the outgoing direction V in the plane of N and L, and draw the lobe's value as the
# radius. The lobe is centred on the mirror direction R; larger exponents make it narrower. In
# that plane Blinn-Phong's lobe with 4n is close to Phong's.

# %%
theta_in = np.radians(45)
out = np.linspace(-np.pi / 2, np.pi / 2, 721)  # outgoing angle from N, in the plane of N and L
lx, ly, lz = -np.sin(theta_in), 0.0, np.cos(theta_in)
vx, vy, vz = np.sin(out), np.zeros_like(out), np.cos(out)
n_dot_l = lz

fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), subplot_kw={"projection": "polar"})
series = [[(30, "C0")], [(5, "C1"), (30, "C0"), (100, "C2")]]
for ax, lines, title in zip(axes, series, ["Seed 002: Phong lobe (R·V)ⁿ, n = 30",
                                           "Phong n (solid) vs Blinn-Phong 4n (dashed)"]):
    for n, colour in lines:
        lobe = phong_specular(0.0, 0.0, 1.0, lx, ly, lz, vx, vy, vz, n_dot_l, float(n))
        ax.plot(out, lobe, "-", color=colour, label=f"Phong n = {n}")
        if len(lines) > 1:
            blinn = blinn_phong_specular(0.0, 0.0, 1.0, lx, ly, lz, vx, vy, vz, n_dot_l, float(4 * n))
            ax.plot(out, blinn, "--", color=colour, lw=2, label=f"Blinn-Phong n' = {4 * n}")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_thetamin(-90)
    ax.set_thetamax(90)
    ax.set_rticks([0.5, 1.0])
    ax.set_rlabel_position(-80)
    ax.annotate("", xy=(-theta_in, 1.0), xytext=(0, 0), arrowprops={"arrowstyle": "<-", "color": "k"})
    for angle, name, radius in ((-theta_in, "L", 1.12), (theta_in, "R", 1.12), (0, "N", 1.3)):
        ax.text(angle, radius, name, ha="center", fontsize=12, fontweight="bold")
    ax.set_title(title + "\nangle: direction of V from N; radius: lobe value", fontsize=10, pad=14)
    ax.legend(loc="upper center", fontsize=8, bbox_to_anchor=(0.5, 0.12), ncol=2)
fig.tight_layout()
plt.show()

# %% [markdown]
# Seed 002 also plots the lobe against the angle between R and V for n = 1, 10, 100, 500:
# "specular highlights become sharper as n grows (perfect mirror for n → ∞)".

# %%
alpha = np.linspace(-np.pi / 2, np.pi / 2, 721)
fig, ax = plt.subplots(figsize=(6, 3.2))
for n in (1, 10, 100, 500):
    # V at angle alpha from R: with N = L = (0, 0, 1), R = N and R.V = cos(alpha).
    lobe = phong_specular(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, np.sin(alpha), 0 * alpha, np.cos(alpha), 1.0, float(n))
    ax.plot(alpha, lobe, label=f"n = {n}")
ax.set_xticks([-np.pi / 2, -np.pi / 4, 0, np.pi / 4, np.pi / 2], ["−π/2", "−π/4", "0", "π/4", "π/2"])
ax.set_xlabel("angle α between R and V")
ax.set_ylabel("(R·V)ⁿ")
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Energy: directional albedo against the incidence angle (seed 002, "Lighting Models and BRDFs")
#
# The directional albedo $R(\omega_i) = \int_{\Omega^+} f(\omega_i, \omega_o)\cos\theta_o\,d\omega_o$ is
# the fraction of the light arriving from $\omega_i$ that is reflected at all; energy is
# conserved when it is at most 1. OpenGL's Phong term $k_s (R\cdot V)^n$ has no $\cos\theta_i$,
# so as a BRDF it is $f = k_s (R\cdot V)^n / \cos\theta_i$ (over π in the package's convention,
# where radiance is $\pi f L \cos\theta_i$ so that a white Lambertian keeps OpenGL's scale), and
# "for grazing angles … the reflectance approaches infinity! The surface would be too bright or
# glow". The normalized (modified) Phong BRDF $f = k_s \frac{n+2}{2\pi}(R\cdot V)^n$ peaks at exactly $k_s$ at normal
# incidence and falls off towards grazing; Blinn-Phong's $\frac{n+8}{8\pi}$ is an
# approximation (a few percent over at some angles).
#
# Integrated numerically over the hemisphere (midpoint rule), with $k_s = 1$, $n = 10$.

# %%
n_exp, ks = 10.0, 1.0
t = (np.arange(GRID[0]) + 0.5) * (np.pi / 2) / GRID[0]
p = (np.arange(GRID[1]) + 0.5) * (2 * np.pi) / GRID[1]
T, P = np.meshgrid(t, p, indexing="ij")
vx, vy, vz = np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)
d_omega = np.sin(T) * (np.pi / 2 / GRID[0]) * (2 * np.pi / GRID[1])


def albedo(brdf, theta_i):
    lx, ly, lz = np.sin(theta_i), 0.0, np.cos(theta_i)
    return float(np.sum(brdf(lx, ly, lz) * vz * d_omega))


def raw_phong(lx, ly, lz):  # OpenGL's term as a BRDF: radiance ks (R.V)^n = pi f L cos(theta_i)
    return ks * phong_specular(0.0, 0.0, 1.0, lx, ly, lz, vx, vy, vz, lz, n_exp) / (np.pi * lz)


def normalized_phong(lx, ly, lz):
    return phong_normalized_brdf(0.0, 0.0, 1.0, lx, ly, lz, vx, vy, vz, ks, n_exp)


def normalized_blinn(lx, ly, lz):
    return blinn_phong_normalized_brdf(0.0, 0.0, 1.0, lx, ly, lz, vx, vy, vz, ks, 4 * n_exp)


def cook_torrance(lx, ly, lz):  # GGX, roughness 0.3, F0 = 1 (no Fresnel loss): at most 1
    return cook_torrance_brdf(0.0, 0.0, 1.0, lx, ly, lz, vx, vy, vz, 1.0, 0.3, models.GGX)


# Denser towards grazing, where the raw lobe's albedo diverges (it is 1 / cos(theta_i) times a finite integral).
incidence = np.radians(90 - np.geomspace(90, 0.2, 24 if QUICK else 90))
fig, ax = plt.subplots(figsize=(7, 4))
for brdf, label, style in [(raw_phong, "raw Phong, ks (R·V)ⁿ (OpenGL)", "-"),
                           (normalized_phong, "normalized Phong, (n+2)/2π", "-"),
                           (normalized_blinn, "normalized Blinn-Phong, n' = 4n, (n'+8)/8π", "--"),
                           (cook_torrance, "Cook-Torrance GGX, α = 0.3, F0 = 1", ":")]:
    ax.plot(np.degrees(incidence), [albedo(brdf, a) for a in incidence], style, label=label)
ax.axhline(1.0, color="k", lw=0.8)
ax.text(40, 1.08, "above 1: more light reflected than arrived", fontsize=8, va="bottom")
ax.set_yscale("log")
ax.set_xlabel("incidence angle θᵢ (degrees from N)")
ax.set_ylabel("directional albedo R(θᵢ)  (ks = 1, n = 10)")
ax.set_title("Raw lobes glow at grazing angles; normalized ones do not")
ax.grid(alpha=0.3, which="both")
ax.legend(fontsize=8)
fig.tight_layout()
plt.show()

# %% [markdown]
# Seed 002's plot of the normalized Phong BRDF $\frac{n+2}{2\pi} k_s \cos^n\alpha$ for n = 1, 5,
# 10, 50: the peak grows with n as the lobe narrows, so the area under it (the reflected energy)
# stays the same.

# %%
alpha = np.linspace(-np.pi / 2, np.pi / 2, 721)
fig, ax = plt.subplots(figsize=(6, 3.2))
for n in (1, 5, 10, 50):
    # N = L = (0, 0, 1): R = N, and V at angle alpha from R.
    f = phong_normalized_brdf(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, np.sin(alpha), 0 * alpha, np.cos(alpha), 1.0, float(n))
    ax.plot(alpha, f, label=f"n = {n}")
ax.set_xticks([-np.pi / 2, -np.pi / 4, 0, np.pi / 4, np.pi / 2], ["−π/2", "−π/4", "0", "π/4", "π/2"])
ax.set_xlabel("angle α between R and V")
ax.set_ylabel("f = (n+2)/2π · ks · cosⁿα  (ks = 1)")
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()
plt.show()

# %% [markdown]
# Rendered, the normalization shows as a brighter, tighter highlight for large n (the factor
# (n+2)/2 grows with n) and a darker one for small n, where the raw lobe reflected more than
# arrived. Top: raw Phong; bottom: normalized Phong, with the same ks and n.

# %%
row = [2, 10, 50, 200]
tiles = [rasterizer.render(sphere({**plastic(n), "specular": [0.3] * 3}, "phong")) for n in row]
tiles += [rasterizer.render(sphere({**plastic(n), "specular": [0.3] * 3}, "phong-normalized")) for n in row]
show(tiles, [f"raw, n = {n}" for n in row] + [f"normalized, n = {n}" for n in row], columns=len(row),
     scale=2 if QUICK else 1)

# %% [markdown]
# ## Cook-Torrance: D, F and G (seed 002)
#
# $$f = \frac{D\,F\,G}{4\,(N\cdot L)(N\cdot V)}$$
#
# *D*, the microfacet distribution: how many facets face along H (GGX and Beckmann; lower
# roughness α, sharper highlight). *G*, the geometry term: facets shadowing and masking each
# other, strongest at grazing angles and for rough surfaces (Smith's $G = G_1(N\cdot L)G_1(N\cdot V)$).
# *F*, the Fresnel term: the reflected fraction, rising to 1 at grazing incidence (Schlick's
# approximation $F = F_0 + (1-F_0)(1-\cos\theta)^5$).

# %%
theta = np.linspace(0, np.pi / 2, 400)
cos_t = np.cos(theta)
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
for a in (0.1, 0.2, 0.4, 0.6, 0.8):
    axes[0].plot(np.degrees(theta), ggx_d(cos_t, a), label=f"GGX α = {a}")
axes[0].plot(np.degrees(theta), beckmann_d(cos_t, 0.4), "k--", label="Beckmann α = 0.4")
axes[0].set_yscale("log")
axes[0].set_ylim(1e-3, 50)
axes[0].set_xlabel("θₕ: angle between N and H (degrees)")
axes[0].set_ylabel("D(θₕ)")
axes[0].set_title("D: microfacet distribution")

for a in (0.1, 0.2, 0.4, 0.6, 0.8, 1.0):
    axes[1].plot(np.degrees(theta), ggx_g1(cos_t, a), label=f"GGX α = {a}")
axes[1].plot(np.degrees(theta), beckmann_g1(cos_t, 0.4), "k--", label="Beckmann α = 0.4")
axes[1].set_xlabel("θ: angle between N and L (or V) (degrees)")
axes[1].set_ylabel("G₁(θ)")
axes[1].set_title("G: Smith masking-shadowing (one direction)")

for f0, what in ((0.02, "water"), (0.04, "glass, plastic"), (0.5, ""), (0.95, "silver")):
    axes[2].plot(np.degrees(theta), schlick_fresnel(f0, cos_t), label=f"F0 = {f0} {what}".strip())
axes[2].set_xlabel("θ: angle between V and H (degrees)")
axes[2].set_ylabel("F(θ)")
axes[2].set_title("F: Fresnel (Schlick)")
for ax in axes:
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
fig.tight_layout()
plt.show()

# %% [markdown]
# The terms rendered. Top: a roughness sweep (D and G) of a dielectric (F0 = 0.04, white
# highlight over a red diffuse base). Bottom: Fresnel. With F0 = 0.04 the highlight is faint
# when the light is in front (V·H near 1, F = F0) and strong when it grazes from behind
# (V·H small, F rises toward 1); with F0 = 1 (F = 1 at every angle, "without Fresnel") the
# highlight is as strong from the front: the "somewhat metallic" look of seed 002's left sphere.

# %%
roughness = [0.1, 0.2, 0.35, 0.5, 0.8]
tiles = [rasterizer.render(sphere({"ambient": [0.05, 0.01, 0.01], "diffuse": [0.5, 0.08, 0.06], "roughness": r,
                                   "fresnel_f0": 0.04}, "cook-torrance")) for r in roughness]
show(tiles, [f"roughness {r}" for r in roughness], scale=2 if QUICK else 1)

front = (0.3, -0.3, -1)
behind = (-np.sin(np.radians(140)), 0, -np.cos(np.radians(140)))
tiles, titles = [], []
for f0 in (0.04, 1.0):
    for direction, where in ((front, "front light"), (behind, "grazing light")):
        tiles.append(rasterizer.render(sphere({"ambient": [0.02, 0.02, 0.05], "diffuse": [0.1, 0.15, 0.4],
                                               "roughness": 0.3, "fresnel_f0": f0}, "cook-torrance", direction,
                                              2 * SIZE)))
        titles.append(f"F0 = {f0}, {where}")
show(tiles, titles)
