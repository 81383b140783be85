"""Stage times of `render()` on a few benchmark cases, for A/B runs of two checkouts.

    PYTHONPATH=CHECKOUT [NUMBA_NUM_THREADS=N] python -m benchmarks.stages [--frames 31] [--normal]

Prints one JSON line: per case, the medians (ms) of `stats["time"]["render"]`
and of its visibility and shade stages, over `--frames` renders after two
warm-up renders. Run it once per checkout, alternating the order between
rounds: on a shared machine the process that runs second is often the
slower one, whichever code it runs. `--normal` asks for the normal AOV,
which takes the unfused path (resolve into Fragments, then shade).
"""

from __future__ import annotations

import argparse
import json
import statistics

from benchmarks import scenes as S

CASES = {
    "quads-4-n2f 512x512 gouraud": S.quads(4, "n2f", shading="gouraud", width=512, height=512),
    "quads-4-n2f 512x512 phong": S.quads(4, "n2f", shading="phong", width=512, height=512),
    "sphere-1k 512x512 gouraud": S.sphere(1000, shading="gouraud", width=512, height=512),
    "sphere-100k 1920x1080 phong": S.sphere(100_000, shading="phong", width=1920, height=1080),
    "sphere-100k 1920x1080 gouraud": S.sphere(100_000, shading="gouraud", width=1920, height=1080),
}


def stage_medians(scene, frames: int, aovs=()) -> dict[str, float]:
    import rasterizer as rz

    for _ in range(2):
        rz.render(scene, aovs=aovs)
    times: dict[str, list[float]] = {"render": [], "visibility": [], "shade": []}
    for _ in range(frames):
        stats = rz.render(scene, aovs=aovs).stats["time"]
        for key, values in times.items():
            values.append(stats[key])
    return {key: round(1e3 * statistics.median(values), 2) for key, values in times.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.stages", description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=31, help="timed renders per case (default 31)")
    ap.add_argument("--normal", action="store_true", help="render with the normal AOV (the unfused path)")
    args = ap.parse_args(argv)
    import rasterizer as rz

    aovs = ("normal",) if args.normal else ()
    out = {name: stage_medians(rz.scene_from_dict(S.scene_dict(case)), args.frames, aovs)
           for name, case in CASES.items()}
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
