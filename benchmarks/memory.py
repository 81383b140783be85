"""The memory estimate against the peak it bounds: `rasterizer.memory` on a set of scenes.

    python -m benchmarks.memory [--json]

For each scene, in one fresh process: the kernels are loaded on a tiny
scene of the same kind first, then the kernel's record of the peak resident
set (VmHWM) is reset (`/proc/self/clear_refs`, Linux) and the scene is
rendered (`render()` and `to_uint8()`, as a user saving a PNG); the growth of
the peak over the resident set before is the render's own peak. Printed
beside the bound the render held itself to: `memory.estimate(scene)`, plus
for the A-buffer its shaded fragments (`memory.check_more`), as a markdown
table or JSON lines.
tests/test_memory.py runs the same measurement and checks the estimate
bounds every peak without being far above it.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys

#: (name, scene dict changes, aovs): the parts of the estimate, each grown
#: large enough to dominate: samples, supersampling, the normal AOV, the
#: A-buffer's layers, and triangles from primitives and inline arrays.
TERM_AOVS = ("emission", "ambient", "diffuse", "specular", "fog", "background")
CASES = (
    ("zbuffer phong 1600x1600", {"render": {"width": 1600, "height": 1600, "visibility": "zbuffer"}}, ()),
    ("scanline gouraud 1600x1600", {"render": {"width": 1600, "height": 1600, "visibility": "scanline",
                                               "shading": "gouraud"}}, ()),
    ("zbuffer flat 800x800 samples 2", {"render": {"width": 800, "height": 800, "samples": 2,
                                                   "shading": "flat"}}, ()),
    ("zbuffer phong 1200x1200 normal AOV", {"render": {"width": 1200, "height": 1200}}, ("normal",)),
    ("abuffer 600x600 8 layers, 12 sheets", {"render": {"width": 600, "height": 600, "layers": 8},
                                             "sheets": 12}, ()),
    ("abuffer 500x500 24 layers coverage 4, 30 sheets", {"render": {"width": 500, "height": 500, "layers": 24,
                                                                    "coverage": 4}, "sheets": 30}, ()),
    ("uv-sphere 1000x500 at 200x200", {"render": {"width": 200, "height": 200},
                                       "mesh": {"mesh": "uv-sphere", "segments": 1000, "rings": 500}}, ()),
    ("plane 1000 divisions at 200x200", {"render": {"width": 200, "height": 200, "shading": "gouraud"},
                                         "mesh": {"mesh": "plane", "divisions": 1000, "size": 3}}, ()),
    ("inline 600k triangles at 300x300", {"render": {"width": 300, "height": 300}, "inline": 600_000}, ()),
    # crease_angle 0: every corner its own vertex (geometry.creases), 3 vertices per triangle.
    ("inline 600k triangles, crease_angle 0, at 300x300", {"render": {"width": 300, "height": 300},
                                                           "inline": 600_000, "crease_angle": 0}, ()),
    # The lighting-term AOVs (shading.terms) on a plane that fills the view, and through the A-buffer.
    ("zbuffer phong 1200x1200 six lighting-term AOVs",
     {"render": {"width": 1200, "height": 1200, "visibility": "zbuffer"},
      "mesh": {"mesh": "plane", "size": 40, "transform": {"rotate": [90, 0, 0]}}}, TERM_AOVS),
    ("abuffer 500x500 8 layers, 12 sheets, six lighting-term AOVs",
     {"render": {"width": 500, "height": 500, "layers": 8}, "sheets": 12}, TERM_AOVS),
)


def scene_dict(change: dict, width: int | None = None, height: int | None = None) -> dict:
    import numpy as np

    render = {"visibility": "auto", **change.get("render", {})}
    if width is not None:
        render.update(width=width, height=height, samples=1)
    d = {"camera": {"position": [0, 0.5, 4], "look_at": [0, 0, 0]}, "render": render,
         "materials": {"m": {"color": [0.8, 0.3, 0.2]}, "glass": {"color": [0.3, 0.5, 0.9], "opacity": 0.3}},
         "lights": [{"type": "point", "position": [3, 4, 5]}], "objects": []}
    if "sheets" in change:
        for i in range(change["sheets"] if width is None else 2):
            d["objects"].append({"mesh": "plane", "size": 4, "material": "glass",
                                 "transform": {"rotate": [90, 0, 7 * i], "translate": [0, 0, -0.05 * i]}})
    elif "inline" in change:
        n = change["inline"] // 2 if width is None else 8
        side = int(np.ceil(np.sqrt(n)))
        u, v = np.meshgrid(np.linspace(-1, 1, side + 1), np.linspace(-1, 1, side + 1))
        positions = np.stack([u.ravel(), v.ravel(), np.zeros(u.size)], axis=1)
        ids = np.arange((side + 1) * (side + 1)).reshape(side + 1, side + 1)
        a, b, c, e = ids[:-1, :-1].ravel(), ids[:-1, 1:].ravel(), ids[1:, 1:].ravel(), ids[1:, :-1].ravel()
        faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, e], 1)])
        d["objects"].append({"mesh": {"positions": positions, "faces": faces}, "material": "m",
                             **({"crease_angle": change["crease_angle"]} if "crease_angle" in change else {})})
    else:
        mesh = change.get("mesh", {"mesh": "sphere", "subdivisions": 4})
        d["objects"].append({**(mesh if width is None else {"mesh": "cube"}), "material": "m"})
    return d


def _resident() -> tuple[int, int]:
    """(VmRSS, VmHWM) of this process, bytes."""
    rss = hwm = 0
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                rss = int(line.split()[1]) * 1024
            elif line.startswith("VmHWM:"):
                hwm = int(line.split()[1]) * 1024
    return rss, hwm


def measure(change: dict, aovs=()) -> tuple[int, int]:
    """(bytes the render was bounded by, measured peak growth in bytes) of one render, in this process."""
    import rasterizer as rz
    from rasterizer import frame_buffers, memory

    rz.render(rz.scene_from_dict(scene_dict(change, 8, 8)), aovs=aovs)  # the kernels, loaded
    scene = rz.scene_from_dict(scene_dict(change))
    estimate = memory.estimate(scene, aovs).total
    frame_buffers.clear()
    gc.collect()
    before, _ = _resident()
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")  # reset VmHWM to the current resident set
    result = rz.render(scene, aovs=aovs)
    result.to_uint8()
    _, peak = _resident()
    # The A-buffer's shaded fragments are checked once counted (`memory.check_more`):
    # the bound the render held itself to is the estimate plus them.
    if result.stats["plan"]["visibility"] == "abuffer":
        estimate += result.stats["points_lit"] * (memory.FRAGMENT_BYTES
                                                  + memory.term_count(aovs) * memory.FRAGMENT_TERM_BYTES)
    return estimate, peak - before


def _one(index: int) -> None:
    name, change, aovs = CASES[index]
    estimate, peak = measure(change, aovs)
    print(json.dumps({"case": name, "estimate": estimate, "peak": peak}), flush=True)


def run_all(python: str = sys.executable) -> list[dict]:
    """Each case in its own fresh process (a peak is per process); JSON rows."""
    import subprocess

    rows = []
    for i in range(len(CASES)):
        out = subprocess.run([python, "-m", "benchmarks.memory", "--case", str(i)], capture_output=True, text=True,
                             check=True)
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="JSON lines instead of a markdown table")
    ap.add_argument("--case", type=int, help=argparse.SUPPRESS)  # one case, in this process
    args = ap.parse_args(argv)
    if args.case is not None:
        _one(args.case)
        return
    rows = run_all()
    if args.json:
        for row in rows:
            print(json.dumps(row))
        return
    from benchmarks.common import markdown_table
    from rasterizer.memory import format_bytes

    print(markdown_table(["case", "estimate", "measured peak", "estimate / peak"],
                         [[r["case"], format_bytes(r["estimate"]), format_bytes(r["peak"]),
                           f"{r['estimate'] / max(r['peak'], 1):.2f}"] for r in rows]))


if __name__ == "__main__":
    main()
