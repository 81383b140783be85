"""Where the per-pixel shading time goes: one full-screen quad, terms switched off one by one.

    python -m benchmarks.shade_breakdown [--size 1920x1080] [--frames 9]

Renders the benchmark set's one-layer quad (`benchmarks.scenes`, Phong
shading, one point light, a Blinn-Phong material) with the render plan's
pruning taking terms away: everything, without attenuation, without the
specular lobe, without any light (emission and ambient only), and with
Gouraud shading (the same resolve, colours interpolated). The differences
of the shade-stage medians split the stage into the resolve, the batching of
points and each lighting term. Run it with NUMBA_NUM_THREADS=1 to see the
work rather than the parallel speed-up: the table then also gives each
render() call's CPU time (`time.process_time`, all of this process's
threads), which other work on a shared machine disturbs less than the wall
time of a stage. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time


def variants(size: tuple[int, int]) -> dict[str, dict]:
    from benchmarks import scenes as S

    base = S.scene_dict(S.quads(1, "f2n", width=size[0], height=size[1], shading="phong"))
    out = {"everything": base}
    d = copy.deepcopy(base)
    d["lights"][0]["attenuation"] = [1.0, 0.0, 0.0]
    out["no attenuation"] = d
    d = copy.deepcopy(base)
    d["materials"]["bench"]["specular"] = [0.0, 0.0, 0.0]
    out["no specular lobe"] = d
    d = copy.deepcopy(base)
    d["lights"][0].update(ambient=[0.0] * 3, diffuse=[0.0] * 3, specular=[0.0] * 3)
    out["no light (emission and ambient only)"] = d
    d = copy.deepcopy(base)
    d["render"]["shading"] = "gouraud"
    out["Gouraud (resolve and interpolation)"] = d
    return out


SECTION = "## Per-pixel shading, term by term"


def measure(size: tuple[int, int], frames: int) -> list[dict]:
    """Shade-stage medians (wall) and render() CPU medians of each variant, interleaved frame by frame."""
    import rasterizer as rz

    scenes = {name: rz.scene_from_dict(d) for name, d in variants(size).items()}
    for scene in scenes.values():
        rz.render(scene)  # compile or load, and pack
    times = {name: [] for name in scenes}
    cpu = {name: [] for name in scenes}
    for _ in range(frames):  # interleaved, so a drift of the machine falls on every variant alike
        for name, scene in scenes.items():
            start = time.process_time()
            times[name].append(rz.render(scene).stats["time"]["shade"])
            cpu[name].append(time.process_time() - start)
    rows = []
    for name, scene in scenes.items():
        r = rz.render(scene)
        rows.append({"name": name, "variant": r.stats["plan"].get("variant"),
                     "shade_ms": statistics.median(times[name]) * 1e3, "cpu_ms": statistics.median(cpu[name]) * 1e3})
    return rows


def table(rows: list[dict], size: tuple[int, int]) -> str:
    from benchmarks.common import markdown_table

    return markdown_table(["what runs", "variant bits", "shade ms", "Mpixel/s", "render() CPU ms"],
                          [[r["name"], r["variant"], f"{r['shade_ms']:.1f}",
                            f"{size[0] * size[1] / r['shade_ms'] / 1e3:.0f}", f"{r['cpu_ms']:.1f}"] for r in rows])


def section(rows: list[dict], batch_rows: list[dict], size: tuple[int, int], frames: int, threads: int,
            load: tuple[float, float]) -> str:
    """The page section: both tables and what they say, computed from them."""
    import platform

    import numba

    from benchmarks.light_batch import batch_table
    from rasterizer.shading.lighting_kernels import CHUNK

    by = {r["name"]: r for r in rows}
    every, unlit = by["everything"]["cpu_ms"], by["no light (emission and ambient only)"]["cpu_ms"]
    gouraud = by["Gouraud (resolve and interpolation)"]["cpu_ms"]
    pixels = size[0] * size[1]
    L = [SECTION, "",
         f"Measured by `NUMBA_NUM_THREADS={threads} python -m benchmarks.shade_breakdown --write` on "
         f"{platform.machine()}, Numba {numba.__version__}, {threads} Numba thread(s); load average {load[0]:.2f} at "
         f"start, {load[1]:.2f} at end. The benchmark set's one-layer quad at {size[0]}x{size[1]} (Phong shading, "
         "one point light with attenuation, a Blinn-Phong material), the plan's pruning taking terms away; medians "
         f"of {frames} interleaved frames. CPU time is `time.process_time` of each `render()` call (every stage), "
         "which a shared machine disturbs less than wall time.", "",
         table(rows, size), "",
         f"Of a Phong frame's {every:.1f} ms of CPU, {every - unlit:.1f} ms ({100 * (every - unlit) / every:.0f}%) "
         f"are the lights' terms, {(every - unlit) * 1e6 / pixels:.1f} ns per pixel; {unlit - gouraud:.1f} ms "
         f"({(unlit - gouraud) * 1e6 / pixels:.1f} ns per pixel) are what Phong shading adds to Gouraud's resolve "
         "without them (each pixel's view-space point and normal into the lighting batch, the emission and ambient "
         "passes, the radiance written back); the rest, "
         f"{gouraud:.1f} ms, is the frame as Gouraud shading renders it (fill, resolve, interpolation).", "",
         f"One lighting batch alone (`python -m benchmarks.light_batch`: `light_points` on {CHUNK} points, over and "
         "over, 1 thread, CPU time, best of 5), split into a fixed cost per call and a cost per point by timing a "
         "full and a half batch:", "",
         batch_table(batch_rows), "",
         "Each variant's per-point cost is its passes' arithmetic and their loads and stores of the scratch rows "
         "(`shading/lighting_kernels.py`); the fixed cost is the passes' loop set-up, run-time alias checks and "
         "scalar remainders.", ""]
    return "\n".join(L)


def main(argv=None) -> None:
    import os
    from pathlib import Path

    import numba

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="1920x1080", help="image size WxH (default 1920x1080)")
    ap.add_argument("--frames", type=int, default=9, help="timed frames per variant (default 9)")
    ap.add_argument("--write", action="store_true",
                    help=f"also run benchmarks.light_batch and write the {SECTION[3:]!r} section of docs/performance.md")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    load0 = os.getloadavg()[0]
    rows = measure(size, args.frames)
    print(f"Shade stage of a full-screen quad at {size[0]}x{size[1]}, {numba.get_num_threads()} Numba thread(s), "
          f"medians of {args.frames} interleaved frames:\n")
    print(table(rows, size))
    if not args.write:
        return
    from benchmarks.light_batch import measure as measure_batch
    from benchmarks.page_sections import replace_section

    batch_rows = measure_batch(20000)
    text = section(rows, batch_rows, size, args.frames, numba.get_num_threads(), (load0, os.getloadavg()[0]))
    out = Path(__file__).resolve().parents[1] / "docs" / "performance.md"
    replace_section(out, SECTION, text)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
