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
# # The scanline algorithm, step by step
#
# Follows **`003_86b2427b9f1716a8.txt`** (Eckmann, *CS 376*: "Scanline Algorithm", steps 1-5
# and the coherence properties). The algorithm renders one row of pixels (a *scanline*) at a time:
#
# 1. an **edge table** (ET) of every non-horizontal projected edge, sorted by its smaller y and
#    then by x there, each entry holding the x of that end, the y of the other end, the **x
#    increment** per scanline and the polygon id;
# 2. a **polygon table** (PT): each polygon's plane (for depth) and an in/out flag;
# 3. for each scanline an **active edge table** (AET): the edges crossing it, in increasing x.
#    Walking the AET left to right toggles the in/out flags; between two crossings is a **span**,
#    and depth is compared only where the set of polygons one is "in" changes.
#
# The package's engine (`rasterizer/visibility/edge_table.py`, `scanline.py`; `docs/scanline.md`)
# runs exactly this, in exact integer arithmetic, and `scanline_trace` returns its working as
# plain data: the ET, and for chosen rows the AET, the spans and how each span's polygon was
# decided. Everything drawn below comes from that trace.

# %%
# %matplotlib inline
import os

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Polygon

import rasterizer
from rasterizer.visibility.scanline import scanline_trace

QUICK = os.environ.get("RASTERIZER_NOTEBOOK_QUICK") == "1"
BACKEND = "numpy" if QUICK else "numba"
COLOURS = ["#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860"]

# %% [markdown]
# ## The polygons
#
# Three polygons on a 32 × 24 pixel screen, given in pixels (y down) with a window depth z per
# vertex (smaller is nearer): a far triangle (0), a nearer quadrilateral (1) that overlaps it,
# and a small triangle (2) in front of both.

# %%
W, H = 32, 24
polygons = [
    [(2, 2, 0.8), (22, 4, 0.8), (8, 21, 0.8)],                # 0: far
    [(12, 6, 0.5), (29, 8, 0.5), (27, 20, 0.5), (14, 17, 0.5)],  # 1: nearer, a planar quad
    [(17, 10, 0.2), (23, 12, 0.2), (19, 15, 0.2)],             # 2: nearest
]
ROWS = [3, 9, 13, 18]
trace = scanline_trace(polygons, ROWS, width=W, height=H)


def draw(trace, polygons, rows, title, ax, labels):
    """The engine's polygon id per pixel, the polygons' outlines (named at `labels`), and for
    each traced row its AET crossings (x of each active edge on the row's centre line) and its
    spans."""
    image = np.ma.masked_less(trace["image"], 0)
    cmap = ListedColormap(COLOURS[:max(len(polygons), 1)])
    ax.imshow(image, cmap=cmap, vmin=-0.5, vmax=len(cmap.colors) - 0.5, alpha=0.35, extent=(0, W, H, 0),
              interpolation="nearest")
    for p, poly in enumerate(polygons):
        ax.add_patch(Polygon([(x, y) for x, y, _ in poly], closed=True, fill=False, lw=1.5, ec=COLOURS[p]))
        cx, cy = labels[p]
        ax.text(cx, cy, f"P{p}", color=COLOURS[p], fontsize=11, fontweight="bold", ha="center", va="center")
    edges = {e["edge"]: e for e in trace["edge_table"]}
    for r in rows:
        y = r + 0.5  # the scanline passes through the pixel centres
        ax.axhline(y, color="k", lw=0.6, ls=":")
        for a in trace["rows"][r]["aet"]:
            e = edges[a["edge"]]
            x = e["x_top"] + (y - e["y_top"]) * e["dx_per_row"]
            ax.plot(x, y, "kx", ms=6)
        for s in trace["rows"][r]["spans"]:
            # A split span has no single polygon: draw each of its pixels in its winner's colour.
            cells = [(s["x0"], s["x1"], s["polygon"])] if s["decision"] != "split" else [
                (x, x + 1, int(trace["image"][r, x])) for x in range(s["x0"], s["x1"]) if trace["image"][r, x] >= 0]
            for x0, x1, p in cells:
                if p is not None:
                    ax.plot([x0, x1], [y - 0.25, y - 0.25], "-", lw=4, color=COLOURS[p], solid_capstyle="butt")
            if s["decision"] == "split":
                ax.text((s["x0"] + s["x1"]) / 2, y - 0.6, "split: per pixel", ha="center", fontsize=8)
        ax.text(W + 0.3, y, f"row {r}", va="center", fontsize=9)
    ax.set_xticks(range(0, W + 1, 4))
    ax.set_yticks(range(0, H + 1, 4))
    ax.set_xticks(range(W + 1), minor=True)
    ax.set_yticks(range(H + 1), minor=True)
    ax.grid(which="minor", color="0.85", lw=0.4)
    ax.set_xlim(0, W)
    ax.set_ylim(H, 0)
    ax.set_xlabel("x (pixels)")
    ax.set_ylabel("y (pixels, down)")
    ax.set_title(title)


fig, ax = plt.subplots(figsize=(9, 6.5))
draw(trace, polygons, ROWS, "Polygon ids per pixel; traced rows: AET crossings (x) and spans (bars)", ax,
     labels=[(7, 7), (25, 16), (20, 11.8)])
plt.show()

# %% [markdown]
# ## Step 1-3: the edge table
#
# One entry per non-horizontal edge, sorted by its first scanline (the row of its upper end,
# the seed's "lower y" on a y-up screen) and then by x there. `x increment` is the seed's
# "value to increment x when moving from one scanline to the next" (dx/dy). The engine keeps it
# exact: the column of an edge on a row is an integer ceiling of a fraction whose numerator
# grows by exactly 256 dx per row, so no rounding error accumulates down a long edge.

# %%
print(f"{'edge':>4} {'polygon':>7} {'first row':>9} {'last row':>8} {'x (upper end)':>13} {'y (upper)':>9} "
      f"{'y (other end)':>13} {'x increment':>11}")
for e in trace["edge_table"]:
    print(f"{e['edge']:>4} {e['polygon']:>7} {e['first_row']:>9} {e['last_row']:>8} {e['x_top']:>13.2f} "
          f"{e['y_top']:>9.2f} {e['y_bottom']:>13.2f} {e['dx_per_row']:>11.3f}")
print()
print("polygon table (plane a x + b y + c z + d = 0, depth range):")
for p in trace["polygons"]:
    a, b, c, d = p["plane"]
    print(f"  P{p['polygon']}: a={a:9.3f} b={b:9.3f} c={c:9.3f} d={d:9.3f}   z in [{p['z_min']:.2f}, {p['z_max']:.2f}]")

# %% [markdown]
# ## Step 5: the active edge table and the spans of chosen scanlines
#
# For each traced row: the AET in increasing x (edge, its polygon, and the first pixel column
# whose centre is right of the crossing), then the spans with the polygon drawn and *how* it
# was decided:
#
# - `single`: inside one polygon only, no depth needed;
# - `ends agree`: several polygons; their depths were compared at the span's two ends and the
#   same one is nearest at both, so (depth being linear along the row) it is nearest throughout;
# - `kept front`: one polygon lies wholly in front of every other active one (its farthest
#   depth is nearer than their nearest), so no depth is evaluated at all;
# - `reused`: the same edges are active in the same order as on the previous row, so the previous
#   row's decision is reused (the seed: "no depth computations are necessary");
# - `split`: the nearest polygon differs at the two ends (the polygons interpenetrate), so the
#   span is decided pixel by pixel.

# %%
for r in ROWS:
    row = trace["rows"][r]
    aet = ", ".join(f"e{a['edge']}(P{a['polygon']}) @ {a['column']}" for a in row["aet"])
    print(f"row {r:2d}  AET: {aet}")
    for s in row["spans"]:
        who = "background" if s["polygon"] is None else f"P{s['polygon']}"
        print(f"          span [{s['x0']:2d}, {s['x1']:2d}) -> {who:10s} {s['decision']:10s} "
              f"depth evaluations: {s['depth_evaluations']}")

# %% [markdown]
# ## Coherence statistics
#
# The seed's point: depth is needed only where spans start or end, and not even there when a
# row repeats the previous one's order. Over the whole screen, the engine counts its depth
# evaluations, spans and the rows that reused the previous row's order; a z-buffer instead
# tests depth once per polygon per covered pixel.

# %%
stats = trace["stats"]
for name in ("spans", "depth_evaluations", "reused_orders", "reused_spans", "kept_front_spans", "split_spans",
             "aet_max"):
    print(f"{name:>18}: {stats[name]}")

# The same comparison on a rendered scene: screen-filling squares stacked in depth, rendered by
# both engines (`result.stats`).
layer_counts = [1, 4, 16] if QUICK else [1, 4, 16, 64]
size = (96, 72) if QUICK else (320, 240)
rows = []
for layers in layer_counts:
    stack = rasterizer.scene_from_dict({
        "render": {"width": size[0], "height": size[1], "backend": BACKEND},
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40},
        "lights": [{"type": "directional", "direction": [0, 0, -1]}],
        "objects": [{"mesh": "plane", "size": 6, "transform": {"rotate": [90, 0, 0], "translate": [0, 0, -0.05 * i]}}
                    for i in range(layers)],
    })
    z = rasterizer.render(stack, visibility="zbuffer").stats
    s = rasterizer.render(stack, visibility="scanline").stats
    rows.append((layers, z["depth_tests"], s["depth_evaluations"], s["spans"], s["reused_orders"]))

fig, ax = plt.subplots(figsize=(9.5, 3.8))
x = np.arange(len(rows))
for k, (label, colour) in enumerate([("z-buffer depth tests", "C3"), ("scanline depth evaluations", "C0"),
                                     ("scanline spans", "C2"), ("rows reusing the previous order", "C1")]):
    bars = ax.bar(x + (k - 1.5) * 0.2, [max(r[k + 1], 0.8) for r in rows], 0.2, label=label, color=colour)
    ax.bar_label(bars, labels=[str(r[k + 1]) for r in rows], fontsize=7)
ax.set_yscale("log")
ax.set_xticks(x, [f"{r[0]} layer{'s' if r[0] > 1 else ''}" for r in rows])
ax.set_ylim(0.5, 20 * max(max(r[1:]) for r in rows))
ax.set_ylabel("count (log scale)")
ax.set_title(f"Depth work, {size[0]}x{size[1]}: per fragment (z-buffer) or per span change (scanline)")
ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1))
ax.grid(axis="y", alpha=0.3, which="both")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## Interpenetrating polygons
#
# The seed assumes "that no polygons penetrate each other". Here two polygons cross: P0 recedes
# from left to right, P1 comes nearer, so each is in front on one side of their intersection
# line. Comparing depths at a span's two ends finds different winners; the engine then splits
# the span and decides it pixel by pixel (`split`), which puts the change exactly where the
# z-buffer puts it.

# %%
crossing = [
    [(3, 4, 0.2), (28, 4, 0.8), (28, 18, 0.8), (3, 18, 0.2)],  # P0: near on the left, far on the right
    [(6, 8, 0.8), (30, 8, 0.2), (30, 21, 0.2), (6, 21, 0.8)],  # P1: far on the left, near on the right
]
cross_rows = [6, 10, 15, 19]
cross = scanline_trace(crossing, cross_rows, width=W, height=H)
fig, ax = plt.subplots(figsize=(9, 6.5))
draw(cross, crossing, cross_rows, "Interpenetrating polygons: the crossing is decided per pixel", ax,
     labels=[(5, 6), (27, 20)])
plt.show()
for r in cross_rows:
    print(f"row {r:2d}: " + "; ".join(f"[{s['x0']}, {s['x1']}) "
                                      f"{'per pixel' if s['polygon'] is None else 'P%d' % s['polygon']} {s['decision']}"
                                      for s in cross["rows"][r]["spans"]))
print("split spans over the screen:", cross["stats"]["split_spans"])
