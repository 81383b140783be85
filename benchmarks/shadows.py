"""What hard shadows cost (issue 19, item 6): a 100k-triangle scene under one
spot at 1920x1080 with a 2048^2 shadow map, with and without the shadows.

    python -m benchmarks.shadows [--frames N] [--quick]
    python -m benchmarks.shadows --area 1 4 16 [--frames N] [--quick]

The scene is built the way users build it (`scene_from_dict`: a UV sphere of
about 100k triangles standing on a floor plane, one spotlight from above,
Blinn-Phong, per-pixel shading); the only difference between the two
configurations is the light's `shadows` key. Ours is timed as the wall time
of `rasterizer.render(scene)`, the two configurations alternating frame by
frame in one process, medians over the frames after one warm-up frame each;
Numba compile or cache load happens in the warm-up and is excluded
(`stats["time"]["compile"]`). Beside the wall times: the shadow-map stage
(`stats["time"]["shadow_maps"]`, inside the visibility stage), the camera's
own visibility pass (the frame without shadows: `visibility`, and its front
end `transform` + `setup` before it), and the shade stage of both (the
shadow lookups live there).

The target (issue 19): the shadows add at most one extra visibility pass
plus 20% of the frame without shadows. The shadow pass runs its own front
end from the light, so "one visibility pass" is counted as the camera's
transform + setup + visibility; the table also gives the verdict against
the visibility stage alone (the stricter reading).

Writes the "Shadows" section of docs/performance.md (replacing it, the rest
of the page untouched; `benchmarks.performance` carries it over when it
regenerates the page).

`--area N ...`: soft shadows instead (issue 19, item 2; seed 001,
"Shadows"): the spot becomes a 1 x 1 rectangular area light at its place,
facing its way, of N samples, with and without `shadows`; each sample
renders one 512^2 map (the area light's default), so the shadow stage is N
light passes and the shade stage N lookups per pixel. Writes the
"Area-light shadows" section.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np

import rasterizer as rz
from benchmarks.common import machine_line, markdown_table
from benchmarks.page_sections import replace_section
from benchmarks.scenes import MATERIAL, uv_sphere_params

ROOT = Path(__file__).resolve().parents[1]
SECTION = "## Shadows"
AREA_SECTION = "## Area-light shadows"
TRIANGLES = 100_000


def scene_dict(shadows: bool, width: int, height: int, map_size: int, triangles: int = TRIANGLES) -> dict:
    """A UV sphere of about `triangles` triangles on a floor under one spot;
    the spot casts shadows when `shadows`."""
    segments, rings = uv_sphere_params(triangles)
    return {
        "render": {"width": width, "height": height, "shading": "phong", "background": [0.05, 0.05, 0.08],
                   "shadow_map_size": map_size},
        "camera": {"position": [0.0, 2.2, 4.6], "look_at": [0.0, 0.7, 0.0], "fov": 45},
        "ambient": {"color": [0.1, 0.1, 0.1]},
        "lights": [{"type": "spot", "position": [1.8, 5.0, 1.5], "direction": [-0.35, -1.0, -0.3], "cutoff": 35,
                    "inner_cutoff": 28, "color": [1.0, 0.97, 0.92], "shadows": shadows}],
        "materials": {"bench": dict(MATERIAL),
                      "floor": {"model": "lambert", "ambient": [0.6, 0.6, 0.6], "diffuse": [0.7, 0.7, 0.68]}},
        "objects": [
            {"name": "sphere", "mesh": "uv-sphere", "segments": segments, "rings": rings, "material": "bench",
             "transform": {"translate": [0.0, 1.0, 0.0]}},
            {"name": "floor", "mesh": "plane", "size": 10, "material": "floor"},
        ],
    }


def area_scene_dict(shadows: bool, width: int, height: int, samples: int, triangles: int = TRIANGLES) -> dict:
    """`scene_dict` with its spot replaced by a 1 x 1 area light of `samples` samples at its place."""
    d = scene_dict(shadows, width, height, 1024, triangles)
    spot = d["lights"][0]
    d["lights"] = [{"type": "area", "position": spot["position"], "normal": spot["direction"], "size": [1.0, 1.0],
                    "samples": samples, "color": spot["color"], "intensity": 25.0, "shadows": shadows}]
    return d


def measure(frames: int, width: int, height: int, map_size: int, triangles: int = TRIANGLES,
            area_samples: int | None = None) -> dict:
    def build(s):
        if area_samples is not None:
            return area_scene_dict(s, width, height, area_samples, triangles)
        return scene_dict(s, width, height, map_size, triangles)

    scenes = {s: rz.scene_from_dict(build(s), source=f"benchmarks.shadows shadows={s}") for s in (False, True)}
    wall = {False: [], True: []}
    stats = {False: [], True: []}
    compile_s = {}
    for s in (False, True):  # warm-up: compile or cache load, and the first pack
        r = rz.render(scenes[s])
        compile_s[s] = r.stats["time"].get("compile", 0.0)
        if s:
            rz.render(scenes[s]).to_uint8()
    for _ in range(frames):
        for s in (False, True):  # alternate frame by frame
            start = time.perf_counter()
            r = rz.render(scenes[s])
            wall[s].append(time.perf_counter() - start)
            stats[s].append(r.stats)
    last = {s: stats[s][-1] for s in (False, True)}
    med = statistics.median

    def stage(s, key):
        return med(st["time"].get(key, 0.0) for st in stats[s]) * 1e3

    out = {
        "triangles": last[False].get("triangles_in"),
        "vis": last[False]["plan"]["visibility"],
        "without_ms": med(wall[False]) * 1e3, "with_ms": med(wall[True]) * 1e3,
        "shadow_maps_ms": stage(True, "shadow_maps"),
        "visibility_ms": stage(False, "visibility"),
        "front_end_ms": stage(False, "transform") + stage(False, "setup"),
        "shade_without_ms": stage(False, "shade"), "shade_with_ms": stage(True, "shade"),
        "visibility_with_ms": stage(True, "visibility"),
        "shadow_stats": last[True].get("shadows"),
        "compile_s": compile_s,
        "wall_without": [w * 1e3 for w in wall[False]], "wall_with": [w * 1e3 for w in wall[True]],
        "frames": frames,
    }
    out["added_ms"] = out["with_ms"] - out["without_ms"]
    return out


def verdict(m: dict) -> tuple[str, str]:
    """(with the front end, visibility stage alone): 'met' or 'not met' and the bound."""
    res = []
    for one_pass in (m["front_end_ms"] + m["visibility_ms"], m["visibility_ms"]):
        bound = one_pass + 0.2 * m["without_ms"]
        res.append(f"{'met' if m['added_ms'] <= bound else 'not met'} (added {m['added_ms']:.1f} ms, "
                   f"bound {one_pass:.1f} + 0.2 x {m['without_ms']:.1f} = {bound:.1f} ms)")
    return res[0], res[1]


def section(m: dict, cmd: str, width: int, height: int, map_size: int, load: tuple) -> str:
    with_fe, alone = verdict(m)
    f = lambda v: f"{v:.1f}"  # noqa: E731
    rows = [[f"{width}x{height}", f"{map_size}^2", m["vis"], f(m["without_ms"]), f(m["with_ms"]), f(m["added_ms"]),
             f(m["shadow_maps_ms"]), f(m["front_end_ms"]), f(m["visibility_ms"]), f(m["shade_without_ms"]),
             f(m["shade_with_ms"])]]
    tris = m["shadow_stats"][0]["triangles_rasterized"] if m["shadow_stats"] else "?"
    return f"""{SECTION}

Measured by `{cmd}` on {machine_line()}; load average {load[0]:.2f} at start, {load[1]:.2f} at end
(the machine is shared: the two configurations alternate frame by frame, so the noise falls on both).
Issue 19's cost target: hard shadows for a 100k-triangle scene with one spot at 1920x1080 and a
2048^2 map add at most one extra visibility pass plus 20% to the frame. The scene
(`benchmarks/shadows.py`, built with `scene_from_dict`): a UV sphere of about 100k triangles on a
floor plane under one spot (35 degree cone, so one perspective map), Blinn-Phong, per-pixel
shading; the two configurations differ only in the light's `shadows` key. Wall time of
`rasterizer.render(scene)`, medians of {m['frames']} frames each after one warm-up frame, compile
excluded. The scene has {m['triangles']} triangles; the shadow pass rasterized {tris} of them into the map.

{markdown_table(["image", "map", "vis", "frame without shadows ms", "frame with shadows ms", "added ms",
                 "shadow_maps ms", "camera front end ms (transform + setup)", "camera visibility ms",
                 "shade without ms", "shade with ms"], rows)}

- Counting one visibility pass as the camera's front end plus its visibility stage (the shadow
  pass runs both, from the light): **{with_fe}**.
- Counting the visibility stage alone: **{alone}**.

`shadow_maps` is the whole shadow stage (the light's camera, front end, z-buffer fill into the
2048^2 map, window depth to light depth); the rest of the added time is the lookup in the shade
stage (one projection and one tap per shaded pixel, `shading/shadow_lookup.py`).
"""


def area_section(ms: dict, cmd: str, width: int, height: int, load: tuple) -> str:
    f = lambda v: f"{v:.1f}"  # noqa: E731
    rows = [[str(n), f"{width}x{height}", f"{n} x 512^2", f(m["without_ms"]), f(m["with_ms"]), f(m["added_ms"]),
             f(m["shadow_maps_ms"]), f(m["shadow_maps_ms"] / n), f(m["shade_without_ms"]), f(m["shade_with_ms"])]
            for n, m in ms.items()]
    any_m = next(iter(ms.values()))
    return f"""{AREA_SECTION}

Measured by `{cmd}` on {machine_line()}; load average {load[0]:.2f} at start, {load[1]:.2f} at end.
Soft shadows (issue 19, item 2): the "Shadows" scene above ({any_m['triangles']} triangles) with its
spot replaced by a 1 x 1 rectangular area light at its place and facing its way, N samples; each
sample is a spot light of the light table and, with `shadows = true`, one 512^2 shadow map (the area
light's default `shadow_map_size`). Wall time of `rasterizer.render(scene)`, medians of
{any_m['frames']} frames each configuration after a warm-up frame, the two alternating, compile excluded.

{markdown_table(["samples", "image", "maps", "frame without shadows ms", "frame with shadows ms", "added ms",
                 "shadow_maps ms", "per sample ms", "shade without ms", "shade with ms"], rows)}

The cost is linear in N: the shadow stage is N light passes (each the front end of every triangle
and a 512^2 z-buffer fill, so a 100k-triangle scene pays its front end N times), and the shade stage
lights N spots with one map lookup each per pixel (without shadows the N spots cost the shade stage
alone). `rasterizer plan` prints an area light's total texels and passes before rendering.
"""


def write_section(path: Path, text: str, section_title: str = SECTION) -> None:
    """Replace the page's section `section_title` (up to the next "## " heading) or append it."""
    replace_section(path, section_title, text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=9)
    ap.add_argument("--quick", action="store_true", help="small image and map (a smoke run; writes nothing)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "performance.md")
    ap.add_argument("--area", type=int, nargs="+", metavar="N",
                    help="soft shadows: an area light of N samples in place of the spot (several N: one row each)")
    args = ap.parse_args(argv)
    width, height, map_size = (320, 180, 256) if args.quick else (1920, 1080, 2048)
    frames = 3 if args.quick else args.frames
    load0 = os.getloadavg()[0]
    if args.area:
        ms = {n: measure(frames, width, height, map_size, 10_000 if args.quick else TRIANGLES, area_samples=n)
              for n in args.area}
        load1 = os.getloadavg()[0]
        for n, m in ms.items():
            print(f"samples {n}: without {m['without_ms']:.1f} ms, with {m['with_ms']:.1f} ms, shadow maps "
                  f"{m['shadow_maps_ms']:.1f} ms, shade {m['shade_without_ms']:.1f} / {m['shade_with_ms']:.1f} ms")
        if args.quick:
            return
        cmd = "python -m benchmarks.shadows --area " + " ".join(map(str, args.area)) + \
            (f" --frames {args.frames}" if args.frames != 9 else "")
        write_section(args.out, area_section(ms, cmd, width, height, (load0, load1)), AREA_SECTION)
        print(f"wrote {args.out}")
        return
    m = measure(frames, width, height, map_size, 10_000 if args.quick else TRIANGLES)
    load1 = os.getloadavg()[0]
    for k in ("without_ms", "with_ms", "added_ms", "shadow_maps_ms", "front_end_ms", "visibility_ms",
              "shade_without_ms", "shade_with_ms", "visibility_with_ms"):
        print(f"{k}: {m[k]:.1f}")
    print("walls without:", " ".join(f"{w:.0f}" for w in m["wall_without"]))
    print("walls with:   ", " ".join(f"{w:.0f}" for w in m["wall_with"]))
    print("compile s:", m["compile_s"], "load", load0, load1)
    print(*verdict(m), sep="\n")
    if args.quick:
        return
    cmd = "python -m benchmarks.shadows" + (f" --frames {args.frames}" if args.frames != 9 else "")
    write_section(args.out, section(m, cmd, width, height, map_size, (load0, load1)))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
