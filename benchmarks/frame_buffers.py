"""What reusing frame buffers saves: a render loop with `rasterizer.frame_buffers` on and off.

    python -m benchmarks.frame_buffers [--size 1920x1080] [--frames 15]

Renders the benchmark set's 1k-triangle sphere (Gouraud and Phong) and
one-layer quad (Gouraud) as a Python user does in a loop (`render()`, then
`to_uint8()`, the result dropped), once with the pool as shipped and once
with every buffer fresh from `np.empty` (`frame_buffers.MIN_BYTES` raised
past any frame), the two alternating frame by frame so a drift of the
machine falls on both alike. Prints a markdown table of medians. Run it
with NUMBA_NUM_THREADS=1 and 2: zeroing fresh pages is serial work per
thread that touches them.
"""

from __future__ import annotations

import argparse
import statistics
import time


def main(argv=None) -> None:
    import numba

    import rasterizer as rz
    from benchmarks import scenes as S
    from benchmarks.common import markdown_table
    from rasterizer import frame_buffers

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="1920x1080", help="image size WxH (default 1920x1080)")
    ap.add_argument("--frames", type=int, default=15, help="timed frames per setting (default 15)")
    args = ap.parse_args(argv)
    width, height = (int(v) for v in args.size.lower().split("x"))
    cases = {
        "sphere-1k gouraud": S.sphere(1000, width=width, height=height, shading="gouraud"),
        "sphere-1k phong": S.sphere(1000, width=width, height=height, shading="phong"),
        "quads-1-f2n gouraud": S.quads(1, "f2n", width=width, height=height, shading="gouraud"),
    }
    shipped = frame_buffers.MIN_BYTES
    rows = []
    for name, case in cases.items():
        scene = rz.scene_from_dict(S.scene_dict(case))
        rz.render(scene).to_uint8()  # compile or load, and pack
        times = {"reused": [], "fresh": []}
        for _ in range(args.frames):
            for setting in times:
                frame_buffers.MIN_BYTES = shipped if setting == "reused" else 1 << 62
                frame_buffers.clear()
                if setting == "reused":  # two frames to fill the pool, as a loop does
                    for _ in range(2):
                        rz.render(scene).to_uint8()
                start = time.perf_counter()
                rz.render(scene).to_uint8()
                times[setting].append(time.perf_counter() - start)
        frame_buffers.MIN_BYTES = shipped
        fresh, reused = (statistics.median(times[k]) * 1e3 for k in ("fresh", "reused"))
        rows.append([name, f"{fresh:.1f}", f"{reused:.1f}", f"{reused / fresh:.2f}"])
    print(f"render() + to_uint8() at {width}x{height}, {numba.get_num_threads()} Numba thread(s), "
          f"medians of {args.frames} alternating frames (ms):\n")
    print(markdown_table(["case", "fresh buffers", "reused buffers", "ratio"], rows))


if __name__ == "__main__":
    main()
