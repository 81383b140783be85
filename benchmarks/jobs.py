"""What many small renders cost: jobs per second through `render_many`'s local pool and in one process.

    python -m benchmarks.jobs [--jobs 48] [--size 64] [--workers 2] [--repeats 3]

A sweep of tiny scenes (the benchmark set's 960-triangle sphere at 64x64,
Phong shading, its material's shininess swept so every job differs), each job
reading its TOML file and writing its PNG:

- in process: `run_job` on each job in turn, in this process, kernels loaded;
- local pool: `render_many(jobs, workers=N)` as a user calls it, the pool
  started, used and shut down inside the timing (spawned workers import
  NumPy, Numba and the package and load the cached kernels);
- pool start: `render_many` of a single job on a new pool of N workers,
  warm-up off (the fixed cost of a pool).

Medians over `--repeats` runs, interleaved. Prints a markdown table, the
pool's time per job after its start ((pool - pool start) / (jobs - 1): the
first job runs in the calling process, to warm the kernels) beside the
in-process time per job, and how many jobs pay for the pool's start.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

def main(argv=None) -> None:
    from benchmarks.common import markdown_table
    from rasterizer.jobs import Job, render_many, run_job, sweep_jobs

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=48, help="jobs per sweep (default 48)")
    ap.add_argument("--size", type=int, default=64, help="image width and height (default 64)")
    ap.add_argument("--workers", type=int, default=2, help="local pool workers (default 2)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each setting (default 3)")
    args = ap.parse_args(argv)
    import tomli_w

    from benchmarks import scenes as S

    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp) / "scene.toml"  # jobs read scene files, as the command line's do
        case = S.sphere(1000, width=args.size, height=args.size, shading="phong")
        scene.write_text(tomli_w.dumps(S.scene_dict(case)))
        values = [float(5 + i) for i in range(args.jobs)]
        run_job(Job(scene=scene, output=Path(tmp) / "warm.png"))  # kernels compiled or loaded here first
        times: dict[str, list[float]] = {"in process": [], "local pool": [], "pool start": []}
        for r in range(args.repeats):
            jobs = sweep_jobs(scene, {"materials.bench.shininess": values}, str(Path(tmp) / f"s{r}" / "{shininess}.png"))
            start = time.perf_counter()
            for job in jobs:
                assert run_job(job).ok
            times["in process"].append(time.perf_counter() - start)
            jobs = sweep_jobs(scene, {"materials.bench.shininess": values}, str(Path(tmp) / f"p{r}" / "{shininess}.png"))
            start = time.perf_counter()
            assert all(x.ok for x in render_many(jobs, workers=args.workers, progress=False))
            times["local pool"].append(time.perf_counter() - start)
            # The pool's fixed cost: one job on new workers (warm-up off, so the job runs in the pool).
            one = [Job(scene=scene, output=Path(tmp) / f"one{r}.png")]
            start = time.perf_counter()
            assert render_many(one, workers=args.workers, progress=False, warm=False)[0].ok
            times["pool start"].append(time.perf_counter() - start)
    med = {k: statistics.median(v) for k, v in times.items()}
    rows = [
        ["in process", f"{med['in process']:.2f}", f"{args.jobs / med['in process']:.1f}",
         f"{med['in process'] / args.jobs * 1e3:.1f}"],
        [f"local pool ({args.workers} workers)", f"{med['local pool']:.2f}", f"{args.jobs / med['local pool']:.1f}",
         f"{med['local pool'] / args.jobs * 1e3:.1f}"],
        [f"pool start ({args.workers} workers, 1 job)", f"{med['pool start']:.2f}", "", ""],
    ]
    print(f"{args.jobs} jobs of a {args.size}x{args.size} sphere (Phong, PNG written), medians of "
          f"{args.repeats} runs:\n")
    print(markdown_table(["how", "seconds", "jobs/s", "ms per job"], rows))
    after_start = (med["local pool"] - med["pool start"]) / (args.jobs - 1)
    inside = med["in process"] / args.jobs
    pays = (f"after about {med['pool start'] / (inside - after_start):.0f} jobs" if inside > after_start
            else "never, here")
    print(f"\nthe pool after its start: {after_start * 1e3:.1f} ms per job (each worker with its share of the "
          f"cores as Numba threads), against {inside * 1e3:.1f} ms in process (all cores' threads); the pool's "
          f"start pays off {pays}")


if __name__ == "__main__":
    main()
