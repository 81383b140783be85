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
# # What accuracy costs
#
# Every choice the earlier notebooks compared (flat, Gouraud or Phong shading from
# **`001_6545eaca3e1f0f5a.txt`** and **`004_e399e93550d2857a.txt`**; finer tessellation, seed
# 004's recursive subdivision; z-buffer, scanline (**`003_86b2427b9f1716a8.txt`**) or A-buffer
# (**`000_6513f72eb49251f1.txt`**); supersampling; the reflection model of
# **`002_ce0174ac965c650c.txt`**) trades render time for accuracy. The project measures that
# trade: `python -m benchmarks.accuracy` sweeps each knob on its own and places every setting by
# its render time and its error against a ground truth (an analytic ray cast for the spheres,
# a far finer mesh for the teapot). Its results are `docs/accuracy.csv`, its report
# `docs/accuracy.md`.
#
# This notebook draws the accuracy-versus-time chart from that CSV, shows the study's reading,
# then runs a small sweep live.

# %%
# %matplotlib inline
import csv
import os
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

import rasterizer
from rasterizer import show
from rasterizer.image.compare import image_errors

ROOT = next(p for p in [Path.cwd(), *Path.cwd().parents] if (p / "docs" / "accuracy.csv").exists())
sys.path.insert(0, str(ROOT))  # the study's own analysis (benchmarks/accuracy/analysis.py)
from benchmarks.accuracy.analysis import pareto_front, pareto_points, short_label  # noqa: E402
from benchmarks.accuracy.study import spheres_scene  # noqa: E402

QUICK = os.environ.get("RASTERIZER_NOTEBOOK_QUICK") == "1"
BACKEND = "numpy" if QUICK else "numba"

# %% [markdown]
# ## The accuracy-versus-time chart
#
# One point per setting (log-log), one marker per knob; the black steps join the **Pareto
# front**: the settings that no other setting beats in both time and error. A setting off the
# front is a waste: something else is both faster and more accurate.

# %%
NUMERIC = ("time_ms", "rmse", "max_error", "psnr", "compile_ms", "time_spread", "time_iqr_ms")
with open(ROOT / "docs" / "accuracy.csv", newline="") as f:
    rows = [{k: (float(v) if k in NUMERIC and v not in ("", "inf") else v) for k, v in r.items()}
            for r in csv.DictReader(f)]
print(f"{len(rows)} measured settings; knobs: {', '.join(dict.fromkeys(r['knob'] for r in rows))}")

MARKERS = {"shading": "o", "tessellation": ".", "supersampling": "s", "coverage": "^", "visibility": "D",
           "precision": "x", "backend": "P"}
scenes = list(dict.fromkeys(r["scene"] for r in rows))
fig, axes = plt.subplots(1, len(scenes), figsize=(7 * len(scenes), 5.5), squeeze=False)
for ax, name in zip(axes[0], scenes):
    points = pareto_points(rows, name)
    for knob, marker in MARKERS.items():
        for series in dict.fromkeys(r["series"] for r in points if r["knob"] == knob):
            ss = [r for r in points if r["knob"] == knob and r["series"] == series]
            ax.scatter([r["time_ms"] for r in ss], [r["rmse"] for r in ss], marker=marker, s=30, alpha=0.75,
                       label=f"{knob} ({series})" if series else knob)
    front = pareto_front(points)
    xs, ys = [front[0]["time_ms"]], [front[0]["rmse"]]
    for p in front[1:]:
        xs += [p["time_ms"], p["time_ms"]]
        ys += [ys[-1], p["rmse"]]
    ax.plot(xs, ys, "k-", lw=1.2, label="Pareto front")
    for p in front[:: max(1, len(front) // 8)]:
        ax.annotate(short_label(p), (p["time_ms"], p["rmse"]), fontsize=7, xytext=(4, 3), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("render time, ms (median, compile excluded)")
    ax.set_ylabel("RMSE against the ground truth (linear RGB)")
    ax.set_title(f"{name}: error against time (docs/accuracy.csv)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
fig.tight_layout()
plt.show()

# %% [markdown]
# ## The reading
#
# The study's own reading, from `docs/accuracy.md` (generated with the CSV, from the same rows):

# %%
report = (ROOT / "docs" / "accuracy.md").read_text()
section = report.split("## Reading", 1)[1].split("\n## ", 1)[0]
display(Markdown(section.strip()))

# %% [markdown]
# In short: shading mode and tessellation are the cheap knobs (Gouraud at a finer level often
# beats Phong at a coarser one); supersampling and the A-buffer's coverage masks buy the last few
# percent of error at many times the cost; the ray cast is the truth, not a fast path.
#
# ## A small live sweep
#
# The study's spheres scene (`benchmarks/accuracy/study.py`), small, against its ray-cast truth
# (exact spheres and plane, supersampled), sweeping the tessellation for Gouraud and Phong
# shading. Times here are this machine's, now (medians of a few interleaved runs on one thread;
# in quick mode on the NumPy reference path, whose times are not the Numba path's), so expect
# some noise.

# %%
size = (64, 48) if QUICK else (320, 240)
levels = [0, 1, 3] if QUICK else [0, 1, 2, 3, 4, 5]
repeats = 2 if QUICK else 9
reference = rasterizer.render(rasterizer.scene_from_dict(spheres_scene(*size)), visibility="raycast",
                              samples=3 if QUICK else 4, backend="numpy").rgb


def timed_render(scene, mode):
    result = rasterizer.render(scene, shading=mode, backend=BACKEND)
    return result, result.stats["time"]["render"] * 1e3


# As the study does: one Numba thread (the machine's other work does not stretch a parallel
# region), a warm-up run per setting, then the settings timed in turn (interleaved), so a drift
# of the machine falls on all of them alike; the median of each setting's runs.
import numba  # noqa: E402

threads = numba.get_num_threads()
numba.set_num_threads(1)
settings = [(mode, level) for mode in ("flat", "gouraud", "phong") for level in levels]
scenes_ = {(m, lv): rasterizer.scene_from_dict(spheres_scene(*size, level=lv)) for m, lv in settings}
results = {key: timed_render(scenes_[key], key[0])[0] for key in settings}  # warm-up, not timed
times = {key: [] for key in settings}
for _ in range(repeats):
    for key in settings:
        times[key].append(timed_render(scenes_[key], key[0])[1])
numba.set_num_threads(threads)
sweep = {mode: [(results[(mode, lv)], float(np.median(times[(mode, lv)])),
                 image_errors(results[(mode, lv)].rgb, reference)["rmse"]) for lv in levels]
         for mode in ("flat", "gouraud", "phong")}
fig, ax = plt.subplots(figsize=(7, 4.2))
for mode, points in sweep.items():
    ax.plot([p[1] for p in points], [p[2] for p in points], "o-", label=mode)
    for level, (_, t, e) in zip(levels, points):
        ax.annotate(f"{level}", (t, e), fontsize=8, xytext=(3, 3), textcoords="offset points")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel(f"render time, ms (median of {repeats}, {BACKEND} backend, 1 thread)")
ax.set_ylabel("RMSE against the ray-cast truth")
ax.set_title(f"Live: tessellation level (labels) x shading, {size[0]}x{size[1]}")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
plt.show()

show([sweep["gouraud"][0][0], sweep["gouraud"][-1][0], sweep["phong"][-1][0], reference],
     [f"Gouraud, level {levels[0]}", f"Gouraud, level {levels[-1]}", f"Phong, level {levels[-1]}",
      "ray-cast truth"], scale=3 if QUICK else 1)
