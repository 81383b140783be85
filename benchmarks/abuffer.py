"""A-buffer costs: vs the z-buffer over depth complexity and K, and coverage
masks vs supersampling at equal sample counts.

    python -m benchmarks.abuffer [--quick]

Medians of repeated renders after warm-up, compile excluded, side by side
in one process. Writes docs/abuffer.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import rasterizer as rz
from benchmarks.common import machine_line, markdown_table, median_seconds
from rasterizer.image.compare import image_errors

ROOT = Path(__file__).resolve().parents[1]


def layers_scene(n: int, width: int, height: int, opacity: float) -> dict:
    """n screen-filling unlit sheets, far to near, each `opacity`."""
    objects = [
        {
            "mesh": {"positions": [[-4, -3, 0], [4, -3, 0], [4, 3, 0], [-4, 3, 0]], "faces": [[0, 1, 2, 3]]},
            "material": f"m{i % 4}",
            "transform": {"translate": [0, 0, -1.0 - 4.0 * (n - i) / n]},
        }
        for i in range(n)
    ]
    colours = [[0.9, 0.2, 0.1], [0.1, 0.8, 0.2], [0.2, 0.3, 0.9], [0.8, 0.8, 0.1]]
    return {
        "render": {"width": width, "height": height, "shading": "flat"},
        "camera": {"projection": "orthographic", "position": [0, 0, 10], "look_at": [0, 0, 0], "height": 5},
        "materials": {f"m{k}": {"model": "unlit", "diffuse": c, "opacity": opacity} for k, c in enumerate(colours)},
        "objects": objects,
    }


def edges_scene(width: int, height: int) -> dict:
    return {
        "render": {"width": width, "height": height, "background": [1, 1, 1]},
        "camera": {"position": [0, 0.4, 5], "look_at": [0, 0, 0], "fov": 45},
        "lights": [{"type": "point", "position": [3, 4, 5]}],
        "materials": {"a": {"model": "blinn-phong", "diffuse": [0.8, 0.2, 0.1], "specular": [1, 1, 1], "shininess": 30}},
        "objects": [
            {"mesh": "sphere", "subdivisions": 4, "material": "a", "transform": {"translate": [-0.9, 0, 0]}},
            {"mesh": "cube", "material": "a", "transform": {"translate": [0.9, 0, 0], "rotate": [25, 35, 10]}},
        ],
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "abuffer.md")
    args = ap.parse_args(argv)
    width, height = (160, 120) if args.quick else (640, 480)
    repeats = 3 if args.quick else 5

    depth_rows = []
    for n in (1, 4, 16, 64):
        opaque = rz.scene_from_dict(layers_scene(n, width, height, 1.0))
        glass = rz.scene_from_dict(layers_scene(n, width, height, 0.5))
        row = [n]
        row.append(f"{median_seconds(lambda: rz.render(opaque, visibility='zbuffer'), repeats) * 1e3:.1f}")
        for k in (1, 4, 16):
            t = median_seconds(lambda: rz.render(glass, visibility="abuffer", layers=k), repeats)
            r = rz.render(glass, visibility="abuffer", layers=k)
            row.append(f"{t * 1e3:.1f} ({r.stats['overflow_pixels']} overflow px)")
        depth_rows.append(row)
        print(row, flush=True)

    scene = rz.scene_from_dict(edges_scene(width, height))
    reference = rz.render(scene, samples=8).rgb
    aa_rows = []
    for n in (1, 2, 4, 8):
        t_ss = median_seconds(lambda: rz.render(scene, samples=n), repeats)
        ss = rz.render(scene, samples=n)
        t_mask = median_seconds(lambda: rz.render(scene, visibility="abuffer", coverage=n), repeats)
        mask = rz.render(scene, visibility="abuffer", coverage=n)
        e_ss = image_errors(ss.rgb, reference)
        e_mask = image_errors(mask.rgb, reference)
        diff = np.abs(ss.rgb - mask.rgb).mean()
        aa_rows.append([f"{n}x{n}", f"{t_ss * 1e3:.1f}", f"{t_mask * 1e3:.1f}", f"{e_ss['rmse']:.5f}",
                        f"{e_mask['rmse']:.5f}", f"{diff:.5f}", ss.stats["points_lit"], mask.stats["points_lit"]])
        print(aa_rows[-1], flush=True)

    cmd = "python -m benchmarks.abuffer" + (" --quick" if args.quick else "")
    text = f"""# A-buffer costs

Measured by `{cmd}` on {machine_line()}, at {width}x{height}; medians of {repeats} renders after
warm-up (whole `render` call), compile time excluded.

## Against depth complexity and K

Screen-filling unlit sheets drawn far to near. The z-buffer column renders them opaque (the cost
of plain visibility); the A-buffer columns render them at 50% opacity with K layers per pixel
(fragments beyond K are dropped and counted: the overflowing pixels are shown).

{markdown_table(["layers", "z-buffer (opaque) ms", "A-buffer K=1 ms", "A-buffer K=4 ms", "A-buffer K=16 ms"], depth_rows)}

## Coverage masks vs supersampling, equal sample counts

A sphere and a cube on white; error against an 8x8-supersampled z-buffer render. Supersampling shades
every sample; the A-buffer's coverage masks shade once per fragment and weight by coverage
(Carpenter's A-buffer), so it lights far fewer points ("points lit").

{markdown_table(["samples", "supersampling ms", "coverage masks ms", "supersampling RMSE", "masks RMSE",
                 "mean |masks - supersampling|", "points lit (supersampling)", "points lit (masks)"], aa_rows)}
"""
    args.out.write_text(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
