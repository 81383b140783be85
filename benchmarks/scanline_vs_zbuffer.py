"""Scanline ET/AET engine vs z-buffer: time and depth work.

    python -m benchmarks.scanline_vs_zbuffer [--quick]

Two sweeps, each measured side by side in one process (median of 5 runs
after a warm-up, visibility plus the shared deferred resolve, compile time
excluded): depth complexity (1, 4, 16, 64 screen-filling quads drawn far to
near) and triangle count (UV spheres of about 1k to 1M triangles). Writes
the table to docs/scanline.md.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from benchmarks.common import machine_line, markdown_table, median_seconds
from rasterizer.conventions import SUBPIXEL_SCALE
from rasterizer.warmup import warm_up
from rasterizer.pipeline import screen_triangles
from rasterizer.scene import scene_from_dict
from rasterizer.visibility.scanline import scanline
from rasterizer.frontend.setup import setup_snapped
from rasterizer.visibility.zbuffer import zbuffer

ROOT = Path(__file__).resolve().parents[1]


def layers_screen(n: int, width: int, height: int):
    """n screen-filling quads (two triangles each), far to near."""
    w, h = width * SUBPIXEL_SCALE, height * SUBPIXEL_SCALE
    xs, ys, zs = [], [], []
    for i in range(n):
        depth = 0.9 - 0.8 * i / n
        xs += [[0, w, w], [0, w, 0]]
        ys += [[0, 0, h], [0, h, h]]
        zs += [[depth] * 3, [depth] * 3]
    return setup_snapped(np.array(xs), np.array(ys), np.array(zs), None, None, None, width, height)


def sphere_screen(triangles: int, width: int, height: int):
    # A UV sphere with segments = 2 rings has about 2 * segments * rings triangles.
    rings = max(2, int(math.sqrt(triangles / 4)))
    d = {
        "render": {"width": width, "height": height},
        "camera": {"position": [0, 0, 3.2], "look_at": [0, 0, 0], "fov": 45},
        "objects": [{"mesh": "uv-sphere", "segments": 2 * rings, "rings": rings}],
    }
    return screen_triangles(scene_from_dict(d))


def measure(screen, repeats: int):
    zb = zbuffer(screen)
    sl = scanline(screen)
    assert np.array_equal(zb.triangle, sl.triangle), "scanline and z-buffer disagree"
    t_zb = median_seconds(lambda: zbuffer(screen), repeats)
    t_sl = median_seconds(lambda: scanline(screen), repeats)
    return t_zb, t_sl, zb.stats["depth_tests"], sl.stats


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes, 3 runs (a smoke run)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "scanline.md")
    args = ap.parse_args(argv)
    repeats = 3 if args.quick else 5
    width, height = (320, 240) if args.quick else (1920, 1080)
    compile_s = warm_up()

    rows_layers = []
    for n in (1, 4, 16, 64):
        t_zb, t_sl, tests, st = measure(layers_screen(n, width, height), repeats)
        rows_layers.append([n, f"{t_zb * 1e3:.1f}", f"{t_sl * 1e3:.1f}", f"{t_sl / t_zb:.2f}", tests,
                            st["depth_evaluations"], st["spans"], st["reused_orders"]])
        print(rows_layers[-1], flush=True)

    rows_tris = []
    counts = (1_000, 10_000, 100_000) if args.quick else (1_000, 10_000, 100_000, 1_000_000)
    for count in counts:
        screen = sphere_screen(count, width, height)
        t_zb, t_sl, tests, st = measure(screen, repeats)
        rows_tris.append([len(screen), f"{t_zb * 1e3:.1f}", f"{t_sl * 1e3:.1f}", f"{t_sl / t_zb:.2f}", tests,
                          st["depth_evaluations"], st["spans"], st["split_spans"]])
        print(rows_tris[-1], flush=True)

    cmd = "python -m benchmarks.scanline_vs_zbuffer" + (" --quick" if args.quick else "")
    text = f"""# Scanline vs z-buffer

Measured by `{cmd}` on {machine_line()}, at {width}x{height}.
Times are medians of {repeats} runs after a warm-up, in milliseconds, for visibility plus the shared
deferred resolve (depth and barycentrics of the visible triangle); compile time is excluded
({compile_s:.2f} s for all kernels, cache load included). "Depth tests" counts the z-buffer's
per-fragment depth comparisons; "depth evaluations" counts the scanline engine's plane evaluations
(only where the set of polygons in a span changes, at the span's ends). Both paths produce the same
face-id image (checked in the run).

## Depth complexity (screen-filling quads, far to near)

{markdown_table(["layers", "z-buffer ms", "scanline ms", "ratio", "z-buffer depth tests", "scanline depth evaluations", "spans", "rows reusing the previous order"], rows_layers)}

## Triangle count (UV sphere filling most of the view)

{markdown_table(["triangles", "z-buffer ms", "scanline ms", "ratio", "z-buffer depth tests", "scanline depth evaluations", "spans", "split spans"], rows_tris)}

## Reading

With layers, the z-buffer's work grows with the number of fragments (layers x pixels) while the
scanline engine's depth work grows with the number of spans: most rows have the same edges in the
same order as the row above and reuse its decisions outright. With many small triangles every span is
short, the AET changes on every row, and the engine's per-span bookkeeping costs more than the
z-buffer's per-fragment test: there the z-buffer is the faster path.
"""
    args.out.write_text(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
