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


def main(argv=None) -> None:
    import numba

    import rasterizer as rz
    from benchmarks.common import markdown_table

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="1920x1080", help="image size WxH (default 1920x1080)")
    ap.add_argument("--frames", type=int, default=9, help="timed frames per variant (default 9)")
    args = ap.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    scenes = {name: rz.scene_from_dict(d) for name, d in variants(size).items()}
    for scene in scenes.values():
        rz.render(scene)  # compile or load, and pack
    times = {name: [] for name in scenes}
    cpu = {name: [] for name in scenes}
    for _ in range(args.frames):  # interleaved, so a drift of the machine falls on every variant alike
        for name, scene in scenes.items():
            start = time.process_time()
            times[name].append(rz.render(scene).stats["time"]["shade"])
            cpu[name].append(time.process_time() - start)
    rows = []
    for name, scene in scenes.items():
        r = rz.render(scene)
        ms = statistics.median(times[name]) * 1e3
        rows.append([name, r.stats["plan"].get("variant"), f"{ms:.1f}", f"{size[0] * size[1] / ms / 1e3:.0f}",
                     f"{statistics.median(cpu[name]) * 1e3:.1f}"])
    print(f"Shade stage of a full-screen quad at {size[0]}x{size[1]}, {numba.get_num_threads()} Numba thread(s), "
          f"medians of {args.frames} interleaved frames:\n")
    print(markdown_table(["what runs", "variant bits", "shade ms", "Mpixel/s", "render() CPU ms"], rows))


if __name__ == "__main__":
    main()
