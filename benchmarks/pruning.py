"""What pruning saves: render time with the plan's pruning vs every term forced on.

    python -m benchmarks.pruning [--quick]

For scenes that call for little (unlit, Lambert only, no attenuation,
opaque), renders each with `prune=True` (the plan's kernel variant, dropped
lights, the z-buffer or scanline instead of an A-buffer) and `prune=False`
(every term compiled in and evaluated), alternating, median of repeated
runs after warm-up, compile time excluded. Both images are checked equal
in the run. Writes docs/pruning.md.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import rasterizer as rz
from benchmarks.common import machine_line, markdown_table, median_seconds

ROOT = Path(__file__).resolve().parents[1]


def _scene(model: str, lights: list, width: int, height: int, level: int = 5, **material) -> dict:
    return {
        "render": {"width": width, "height": height, "shading": "phong"},
        "camera": {"position": [0, 1.2, 5], "look_at": [0, 0.3, 0], "fov": 45},
        "materials": {"m": {"model": model, "diffuse": [0.7, 0.5, 0.3], **material}},
        "lights": lights,
        "objects": [
            {"mesh": "sphere", "subdivisions": level, "material": "m", "transform": {"translate": [-0.9, 0.5, 0]}},
            {"mesh": "teapot", "level": 8, "material": "m", "transform": {"translate": [0.9, 0, 0], "scale": 0.35}},
            {"mesh": "plane", "size": 6, "divisions": 8, "material": "m"},
        ],
    }


POINT = {"type": "point", "position": [3, 4, 4]}
SPOT_AWAY = {"type": "spot", "position": [0, 5, 0], "direction": [0, 1, 0], "cutoff": 20, "exponent": 4}


def cases(width: int, height: int):
    return [
        ("unlit", _scene("unlit", [POINT, POINT], width, height)),
        ("lambert, one point light, no attenuation", _scene("lambert", [POINT], width, height)),
        ("blinn-phong with black specular (ks = 0)", _scene("blinn-phong", [POINT], width, height,
                                                             specular=[0, 0, 0], shininess=30)),
        ("lambert + a spotlight that reaches nothing", _scene("lambert", [POINT, SPOT_AWAY], width, height)),
        ("blinn-phong, everything called for (control)", _scene("blinn-phong", [
            {**POINT, "attenuation": [1, 0.05, 0.01]},
            {**SPOT_AWAY, "direction": [0, -1, 0], "cutoff": 40}], width, height,
            specular=[1, 1, 1], shininess=40, emission=[0.02, 0.02, 0.02])),
    ]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "pruning.md")
    args = ap.parse_args(argv)
    width, height = (240, 180) if args.quick else (1280, 720)
    repeats = 3 if args.quick else 7
    rows = []
    for name, d in cases(width, height):
        scene = rz.scene_from_dict(d)
        pruned = rz.render(scene)
        full = rz.render(scene, prune=False)
        assert np.array_equal(pruned.to_uint8(), full.to_uint8()), name
        t_pruned = median_seconds(lambda: rz.render(scene).stats, repeats)
        t_full = median_seconds(lambda: rz.render(scene, prune=False).stats, repeats)
        shade_p = np.median([rz.render(scene).stats["time"]["shade"] for _ in range(repeats)])
        shade_f = np.median([rz.render(scene, prune=False).stats["time"]["shade"] for _ in range(repeats)])
        rows.append([name, pruned.stats["plan"]["kernel_variant"], f"{t_full * 1e3:.1f}", f"{t_pruned * 1e3:.1f}",
                     f"{t_full / t_pruned:.2f}", f"{shade_f * 1e3:.1f}", f"{shade_p * 1e3:.1f}", f"{shade_f / shade_p:.2f}"])
        print(rows[-1], flush=True)
    cmd = "python -m benchmarks.pruning" + (" --quick" if args.quick else "")
    text = f"""# What pruning saves

Measured by `{cmd}` on {machine_line()}, at {width}x{height}, Phong shading (per pixel).
Each scene renders with the plan's pruning and with `prune=False` (`--no-prune`: every lighting term
compiled in and evaluated, every light kept); medians of {repeats} renders after warm-up, compile
time excluded; the two images are checked byte-equal in the run. "Whole render" is wall time of
`rasterizer.render`; "shade" is the shading stage alone, where the pruned terms live.

{markdown_table(["scene", "kernel variant", "whole render, all terms (ms)", "whole render, pruned (ms)", "ratio",
                 "shade, all terms (ms)", "shade, pruned (ms)", "ratio"], rows)}

The control row calls for every term, so its two columns measure the noise of the comparison.
"""
    args.out.write_text(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
