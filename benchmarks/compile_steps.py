"""What each kernel set costs to compile, and to load once compiled: the steps of `rasterizer warmup`.

    python -m benchmarks.compile_steps [--write]

Runs `warmup.warm_all` (what `rasterizer warmup` runs) in a new process on
an empty Numba cache (NUMBA_CACHE_DIR a new temporary directory), then in
a second new process on the cache the first one filled, and reports per
step (one kernel set: visibility, shading mode, fused or not, precision)
the seconds of each and the number of functions Numba compiled (top-level
and callees: a step that finds every function already compiled by an
earlier step compiles none). A step's time is what it adds after the steps
before it, so the first step that needs the lighting pays for compiling it.
With `--write` it replaces the "Compile time per kernel set" section of
docs/performance.md (`benchmarks.page_sections`).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SECTION = "## Compile time per kernel set"


def child() -> None:
    """Warm every step in this process, printing one JSON line per step: name, seconds, functions compiled."""
    import numba.core.event as numba_event

    from rasterizer import warmup

    compiled = [0]

    class _Count(numba_event.Listener):
        def on_start(self, event):
            """A compile is counted when it ends (`on_end`)."""

        def on_end(self, event):
            compiled[0] += 1

    numba_event.register("numba:compile", _Count())
    current = {}

    def progress(name, done, total):
        now = time.perf_counter()
        if current:
            print(json.dumps({"step": current["name"], "seconds": now - current["start"],
                              "functions": compiled[0] - current["functions"]}), flush=True)
        current.update(name=name, start=now, functions=compiled[0])

    warmup.warm_all(progress)


def run_steps(cache_dir: str) -> tuple[list[dict], float]:
    """The child's steps on `cache_dir`, and the process's wall time."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "benchmarks.compile_steps", "--child"], cwd=ROOT, env=env,
                          capture_output=True, text=True, check=True)
    wall = time.perf_counter() - start
    return [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")], wall


def table(cold: list[dict], warm: list[dict]) -> str:
    from benchmarks.common import markdown_table

    loads = {s["step"]: s["seconds"] for s in warm}
    rows = [[s["step"], f"{s['seconds']:.1f}", s["functions"], f"{loads.get(s['step'], float('nan')):.2f}"]
            for s in cold if s["seconds"] >= 0.05 or s["functions"]]
    return markdown_table(["step (kernel set)", "compile s, empty cache", "functions compiled", "load s, warm cache"],
                          rows)


def section(cold, warm, walls, loads_avg) -> str:
    from benchmarks.common import machine_line

    total = sum(s["seconds"] for s in cold)
    by_precision = {p: sum(s["seconds"] for s in cold if s["step"].endswith(p)) for p in ("float64", "float32")}
    heavy = sorted(cold, key=lambda s: -s["seconds"])[:3]
    lines = [
        SECTION, "",
        f"Measured by `python -m benchmarks.compile_steps --write` on {machine_line()}; load average "
        f"{loads_avg[0]:.2f} at start, {loads_avg[1]:.2f} at end. The steps of `rasterizer warmup` "
        "(`warmup.warm_all`), in its order, in a new process on an empty Numba cache, then in another on the "
        "cache it filled. A step's time is what it adds to the steps before it: the first step that needs a "
        "function compiles it (the lighting, `shading.lighting_kernels.light_points`, first comes with flat "
        "shading's per-face lighting), later steps load or reuse it. Steps that add under 0.05 s and "
        "compile nothing are left out (most scanline and A-buffer steps: they share the z-buffer's shading "
        "kernels).", "",
        table(cold, warm), "",
        f"In all: {total:.1f} s of compiling ({walls[0]:.1f} s for the process), {walls[1]:.1f} s for the "
        f"process that loads it all; the float64 kernel sets {by_precision['float64']:.1f} s, their float32 twins "
        f"{by_precision['float32']:.1f} s. The three dearest steps: "
        + ", ".join(f"{s['step']} ({s['seconds']:.1f} s)" for s in heavy) + ".", "",
        "What the specializations buy: the shading variant (which terms a scene has) is a run-time argument, so "
        "one compiled kernel per set serves every scene, and a term a scene lacks is skipped, never evaluated "
        "(docs/architecture.md). The fused sets (resolve and shade in one pass) are what the z-buffer and "
        "scanline paths run; the unfused ones shade resolved fragments (A-buffer layers, the normal AOV). The "
        "float32 twins serve `shading_precision = \"float32\"` (a scene key), which computes what a float32 shader "
        "computes; it buys no reliable speed (\"Float32 shading\" above), so a scene pays for them only when it "
        "asks for float32: a render compiles or loads only its own plan's kernels, and a cold first run renders "
        "with the NumPy path while they compile in the background (\"First run\").", ""]
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help=f"write the {SECTION[3:]!r} section of docs/performance.md")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child()
        return
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="rasterizer-compile-steps-") as cache:
        cold, cold_wall = run_steps(cache)
        warm, warm_wall = run_steps(cache)
    print(table(cold, warm))
    print(f"\ncompile {sum(s['seconds'] for s in cold):.1f} s (process {cold_wall:.1f} s), "
          f"load {sum(s['seconds'] for s in warm):.2f} s (process {warm_wall:.1f} s)")
    if args.write:
        from benchmarks.page_sections import replace_section

        out = ROOT / "docs" / "performance.md"
        replace_section(out, SECTION, section(cold, warm, (cold_wall, warm_wall), (load0, os.getloadavg()[0])))
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
