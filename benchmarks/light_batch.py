"""Where per-pixel lighting time goes: one batch of `lighting_kernels.light_points`, alone.

    python -m benchmarks.light_batch [--repeats 20000]

Lights one batch of view-space points of the benchmark set's quad
(`benchmarks.scenes`: one point light with attenuation, a Blinn-Phong
material with emission, ambient, diffuse and specular terms) over and over
from a Numba loop, for several kernel variants (the plan's pruning bits,
`shading.variants`), at two batch sizes: a full batch (`CHUNK` points) and
half of one (both long enough for the passes' vector loops to do nearly
all the work). The two sizes split each variant's cost into a fixed cost
per call (the passes' loop set-up, their run-time alias checks and scalar
remainders, the prologue's material and light loads) and a cost per point
(the passes' arithmetic, loads and stores). Times are CPU seconds of this one thread
(`time.process_time`, best of 5), so other work on a shared machine slows
them less than wall time; run it on a quiet machine anyway.

Prints a markdown table; docs/performance.md, "Where time goes", quotes it.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

#: (label, variant bits): every term, then terms taken away.
VARIANTS = (
    ("everything (emission, ambient, diffuse, Blinn-Phong specular, attenuation)", 0b11111),
    ("no attenuation", 0b01111),
    ("no specular lobe", 0b10111),
    ("diffuse only (no specular, no attenuation)", 0b00111),
    ("no light (emission and ambient)", 0b00011),
)


def lighting_of_the_benchmark_quad():
    """The quad scene's `shading.bundles.Lighting` (materials, lights, ambient, environment)."""
    from benchmarks import scenes as S
    from rasterizer.frontend.screen import camera_matrices
    from rasterizer.pack import packed_scene
    from rasterizer.passes.inputs import shading_inputs
    from rasterizer.plan import plan

    scene = S.scene(S.quads(1, "f2n", width=64, height=64, shading="phong"))
    view = camera_matrices(scene.camera, 1.0).view_from_world
    return shading_inputs(scene, packed_scene(scene), view, plan(scene)).lighting_bundle()


def measure(repeats: int) -> list[dict]:
    from rasterizer.jit import jit
    from rasterizer.shading import lighting_kernels as lk
    from rasterizer.shading import shade_kernels as sk

    @jit
    def light_again(repeats, n, batch, lighting, variant, scratch):
        total = 0.0
        for _ in range(repeats):
            lk.light_points(n, batch, 0, lighting, variant, scratch)
            total += batch[lk.B_R, 0]
        return total

    lighting = lighting_of_the_benchmark_quad()
    batch, _, scratch, _, _, _ = sk.batch_buffers()
    rng = np.random.default_rng(0)
    # Points on the quad's plane in view space, normals near the view axis.
    batch[lk.B_PX] = rng.uniform(-3.0, 3.0, lk.CHUNK)
    batch[lk.B_PY] = rng.uniform(-2.0, 2.0, lk.CHUNK)
    batch[lk.B_PZ] = -5.0
    batch[lk.B_NX] = rng.uniform(-0.2, 0.2, lk.CHUNK)
    batch[lk.B_NY] = 0.0
    batch[lk.B_NZ] = 1.0
    rows = []
    for label, variant in VARIANTS:
        per_call = {}
        half = lk.CHUNK // 2
        for n in (lk.CHUNK, half):
            light_again(10, n, batch, lighting, variant, scratch)  # compiled before timing
            best = np.inf
            for _ in range(5):
                start = time.process_time()
                light_again(repeats, n, batch, lighting, variant, scratch)
                best = min(best, (time.process_time() - start) / repeats)
            per_call[n] = best
        per_point = (per_call[lk.CHUNK] - per_call[half]) / (lk.CHUNK - half)
        rows.append({"variant": label, "bits": variant, "ns_per_point_full_batch": 1e9 * per_call[lk.CHUNK] / lk.CHUNK,
                     "ns_fixed_per_call": 1e9 * (per_call[half] - half * per_point), "ns_per_point": 1e9 * per_point})
    return rows


def batch_table(rows: list[dict]) -> str:
    from benchmarks.common import markdown_table
    from rasterizer.shading.lighting_kernels import CHUNK

    return markdown_table(["variant", "bits", f"ns per point, full batch ({CHUNK})", "fixed ns per call",
                           "ns per point beyond it"],
                          [[r["variant"], r["bits"], f"{r['ns_per_point_full_batch']:.1f}",
                            f"{r['ns_fixed_per_call']:.0f}", f"{r['ns_per_point']:.1f}"] for r in rows])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20000, help="batches lit per timing (default 20000)")
    args = parser.parse_args(argv)
    rows = measure(args.repeats)
    print(f"One batch of light_points, 1 thread, CPU time, best of 5 x {args.repeats} batches:\n")
    print(batch_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
