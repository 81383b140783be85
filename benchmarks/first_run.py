"""What a new user waits for: `rasterizer render` as a new process, cold and warm.

    python -m benchmarks.first_run [--runs N] [--scenes teapot,spheres] [--out docs/performance.md]

For each bundled scene, at its own size, the wall time of a new
`rasterizer render SCENE -o OUT.png` process (interpreter start, imports,
scene load, kernels, render, PNG write), with Python's bytecode cache on as
after `pip install`:

- cold, the default: an empty Numba cache (NUMBA_CACHE_DIR a new empty
  directory each run); the render runs on the NumPy path, the background
  compile switched off so that it cannot slow the runs timed after it;
- cold, `--first-run compile`: the same, compiling the kernels first (what
  the background compile takes, and what every first run took before);
- warm: the kernels in Numba's cache.

Medians over N runs (the compile runs: over max(1, N // 2)); the runs of the
three kinds alternate, so the machine's noise falls on all of them. It
also checks that the cold and warm runs wrote the same bytes. Writes the
"First run" section of docs/performance.md (`benchmarks.page_sections`).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SECTION = "## First run"


def _env(**extra) -> dict:
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env.update(extra)
    return env


def _run(scene: Path, out: Path, env: dict, *extra) -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "rasterizer", "render", str(scene), "-o", str(out), "-q", *extra],
                   env=env, check=True, capture_output=True)
    return time.perf_counter() - t


def measure(scene: Path, runs: int) -> dict:
    out = {"cold_s": [], "compile_s": [], "warm_s": [], "same_bytes": True}
    with tempfile.TemporaryDirectory(prefix="bench-first-run-") as tmp:
        tmp = Path(tmp)
        warm_png = tmp / "warm.png"
        _run(scene, warm_png, _env(), "--first-run", "compile")  # the warm cache and bytecode cache
        reference = warm_png.read_bytes()
        for k in range(runs):
            cold_png = tmp / f"cold-{k}.png"
            out["cold_s"].append(_run(scene, cold_png, _env(NUMBA_CACHE_DIR=str(tmp / f"cache-{k}"),
                                                            RASTERIZER_BACKGROUND_COMPILE="0")))
            out["same_bytes"] &= cold_png.read_bytes() == reference
            if k < max(1, runs // 2):
                out["compile_s"].append(_run(scene, tmp / f"compiled-{k}.png",
                                             _env(NUMBA_CACHE_DIR=str(tmp / f"cache-compile-{k}")),
                                             "--first-run", "compile"))
            out["warm_s"].append(_run(scene, warm_png, _env()))
            out["same_bytes"] &= warm_png.read_bytes() == reference
    return out


def section(results: dict, cmd: str, load: tuple) -> str:
    import numba
    import numpy

    L = [SECTION, ""]
    L.append(f"Measured by `{cmd}` on {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}, NumPy {numpy.__version__}, Numba {numba.__version__}; load average "
             f"{load[0]:.2f} at start, {load[1]:.2f} at end. Wall time of a new `rasterizer render SCENE -o OUT.png` "
             "process at the scene's own size (interpreter start, imports, scene load, kernels, render, PNG "
             "write), medians; the kinds of run alternate.")
    L.append("")
    L.append("A first run on a machine whose Numba cache lacks a kernel the render needs renders with the NumPy "
             "path (the same pixels: the backends agree to 1e-12 and the 8-bit files byte for byte, checked here "
             "and by tests/test_first_run.py) and starts one background process that compiles the kernels for "
             "later runs (`rasterizer.background_compile`; RASTERIZER_BACKGROUND_COMPILE=0 turns it off, "
             "`--first-run compile` waits for the compile instead, as every first run did before). Issue 15's "
             "targets: a cold first run under 10 s, a warm one under 1 s.")
    L.append("")
    L.append("| scene | cold first run s | cold, `--first-run compile` s | warm s | same bytes |")
    L.append("|---|---|---|---|---|")
    for name, m in results.items():
        L.append(f"| {name} | {statistics.median(m['cold_s']):.2f} | {statistics.median(m['compile_s']):.1f} | "
                 f"{statistics.median(m['warm_s']):.2f} | {'yes' if m['same_bytes'] else 'NO'} |")
    L.append("")
    L.append("Runs (s): " + "; ".join(
        f"{name}: cold " + ", ".join(f"{x:.2f}" for x in m["cold_s"]) + ", compile "
        + ", ".join(f"{x:.1f}" for x in m["compile_s"]) + ", warm " + ", ".join(f"{x:.2f}" for x in m["warm_s"])
        for name, m in results.items()) + ".")
    return "\n".join(L) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--scenes", default="teapot,spheres,transparency")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "performance.md")
    ap.add_argument("--no-write", action="store_true", help="print the section instead of writing it")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()[0]
    results = {}
    for name in args.scenes.split(","):
        results[name] = measure(ROOT / "scenes" / f"{name}.toml", args.runs)
        print(name, results[name], flush=True)
    load1 = os.getloadavg()[0]
    cmd = "python -m benchmarks.first_run" + (f" --runs {args.runs}" if args.runs != 3 else "") + (
        f" --scenes {args.scenes}" if args.scenes != "teapot,spheres,transparency" else "")
    text = section(results, cmd, (load0, load1))
    if args.no_write:
        print(text)
        return
    from benchmarks.page_sections import replace_section

    replace_section(args.out, SECTION, text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
