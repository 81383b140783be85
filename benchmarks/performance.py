"""Our renderer against OpenGL on Mesa's llvmpipe, on the benchmark set of `benchmarks.scenes`.

    python -m benchmarks.performance [--quick] [--threads 1,2] [--frames N] [--out docs/performance.md]

For each thread count T, one worker process (`--worker T`, started with
NUMBA_NUM_THREADS=T and LP_NUM_THREADS=T in its environment, since both are
read when Numba and Mesa load) renders every case with both renderers, in
one process, alternating ours and the peer frame by frame after one
warm-up frame of each, and keeps the medians:

  ours  the wall time of `rasterizer.render(scene)` plus
        `Result.to_uint8()` (the 8-bit sRGB pixels a PNG holds), as a user
        times it, on a scene built once per case (`scene_from_dict`,
        outside the timing); the same for the mesh passed as NumPy arrays
        (`scenes.array_scene`). Beside it: the stage sum
        (`stats["time"]["render"]`), the encode, and the rest of the call
        (wall minus stages minus compile). Kernels are compiled (or loaded)
        once per process, before the cases.
  peer  clear + draw + ctx.finish() + fbo.read() into RGBA8, sRGB-encoded
        in the fragment shader, read as RGBA bytes: llvmpipe at its fastest
        for a PNG (`benchmarks.peers.opengl`); and, as a second column, the
        same into RGBA32F read as float RGB. Vertex and index buffers are
        uploaded once per case, outside the timing.

Then, in this process: the wall time of a process that renders
scenes/teapot.toml at 512x512 through the `rasterizer` command with a warm
and a cold Numba cache, the peak memory (ru_maxrss) of a process that renders
the 1M-triangle sphere at 1920x1080, log-log scaling plots (docs/img/) with
fitted slopes, and docs/performance.md. `--quick` (small sizes, 3 frames,
fewer cases) is a smoke run of the whole thing in under 2 minutes.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks import scenes as S

ROOT = Path(__file__).resolve().parents[1]
COLORS = {("ours", "phong"): "C0", ("ours", "gouraud"): "C9", ("peer", "phong"): "C3", ("peer", "gouraud"): "C1"}
CHEAP_CASE_S = 1.0
#: Issue 15's targets for ours / peer (wall + encode against RGBA8 llvmpipe).
TARGET_GEOMEAN = 0.6
TARGET_WORST = 1.25
STAGES = ("pack", "transform", "setup", "visibility", "shade", "resolve")

QUICK_SIZES = ((256, 256), (480, 270))
#: Pixel-count sweep: the 10k sphere, Phong shading, 16:9 sizes (the sphere covers the same fraction).
PIXEL_SWEEP = ((320, 180), (640, 360), (1280, 720), (1920, 1080), (2560, 1440))
QUICK_PIXEL_SWEEP = ((160, 90), (320, 180), (480, 270))
PIXEL_SWEEP_TRIANGLES = 10_000
#: "Where time goes" and the peak-memory case.
STAGE_CASE = S.sphere(100_000, shading="phong", width=1920, height=1080)
MEMORY_CASE = S.sphere(1_000_000, shading="phong", width=1920, height=1080)
#: Float32 against float64 shading (`[render] shading_precision`), side by side.
PRECISION_CASES = (
    S.sphere(100_000, shading="phong", width=1920, height=1080),
    S.sphere(1_000_000, shading="gouraud", width=1920, height=1080),
    S.quads(1, "f2n", shading="phong", width=1920, height=1080),
    S.teapot(shading="phong", width=1920, height=1080),
)


def plan_cases(quick: bool) -> list[S.Case]:
    sizes = QUICK_SIZES if quick else S.SIZES
    cases = S.benchmark_set(quick, sizes=sizes)
    sweep = QUICK_PIXEL_SWEEP if quick else PIXEL_SWEEP
    names = {c.name for c in cases}
    for w, h in sweep:
        c = S.sphere(PIXEL_SWEEP_TRIANGLES, shading="phong", width=w, height=h, tags=("pixel-sweep",))
        if c.name not in names:
            cases.append(c)
    assert any(c.name == stage_case(quick).name for c in cases)
    return cases


def stage_case(quick: bool) -> S.Case:
    if quick:
        w, h = QUICK_SIZES[-1]
        return STAGE_CASE.at(w, h)
    return STAGE_CASE


def precision_cases(quick: bool) -> list[S.Case]:
    if quick:
        w, h = QUICK_SIZES[-1]
        return [c.at(w, h) for c in PRECISION_CASES[::2]]
    return list(PRECISION_CASES)


def memory_case(quick: bool) -> S.Case:
    if quick:
        w, h = QUICK_SIZES[-1]
        return S.sphere(100_000, shading="phong", width=w, height=h)
    return MEMORY_CASE


# --------------------------------------------------------------------------
# worker: both renderers, one thread count, one process


def run_worker(threads: int, quick: bool, frames: int, json_path: Path, only: str | None) -> None:
    import numba

    import rasterizer as rz
    from benchmarks.common import machine_line
    from rasterizer.warmup import warm_up

    if numba.get_num_threads() != threads:
        raise SystemExit(f"worker: Numba has {numba.get_num_threads()} threads, expected {threads} "
                         "(start it with NUMBA_NUM_THREADS set)")
    out = {"threads": threads, "machine": machine_line(), "frames": frames, "quick": quick,
           "loadavg_start": os.getloadavg(), "cases": []}
    out["compile_s"] = warm_up(fused=True)

    peer = None
    try:
        from benchmarks.peers.opengl import OpenGLPeer

        peer = OpenGLPeer(threads=threads)
        out["peer"] = peer.describe()
    except Exception as exc:  # report exactly what failed, keep our side
        out["peer_error"] = f"OpenGLPeer(threads={threads}) with backend='egl': {type(exc).__name__}: {exc}"
        print(f"[{threads} threads] peer unavailable: {out['peer_error']}", flush=True)

    cases = plan_cases(quick)
    if only:
        cases = [c for c in cases if only in c.name]
    for i, case in enumerate(cases):
        rec = measure_case(rz, peer, case, frames)
        out["cases"].append(rec)
        peer_ms = f"{rec['peer_ms']:8.1f}" if rec.get("peer_ms") is not None else "     n/a"
        print(f"[{threads} threads {i + 1:2d}/{len(cases)}] {case.name:36s} ours {rec['ours_ms']:8.1f} ms"
              f" (stages {rec['ours_stages_ms']:.1f}, arrays {rec['arrays_ms']:.1f})  peer rgba8 {peer_ms} ms"
              f"  max byte diff {rec.get('max_byte_diff', 'n/a')}", flush=True)
        json_path.write_text(json.dumps(out))  # partial results survive a crash
        gc.collect()
    if not only:
        out["precision"] = []
        for case in precision_cases(quick):
            rec = measure_precision(rz, case, frames)
            out["precision"].append(rec)
            print(f"[{threads} threads] {case.name:36s} float64 {rec['float64_ms']:8.1f} ms  float32 "
                  f"{rec['float32_ms']:8.1f} ms  (shade {rec['float64_shade_ms']:.1f} / {rec['float32_shade_ms']:.1f})",
                  flush=True)
            json_path.write_text(json.dumps(out))
            gc.collect()
    out["loadavg_end"] = os.getloadavg()
    json_path.write_text(json.dumps(out))


def measure_precision(rz, case: S.Case, frames: int) -> dict:
    """Our render with float64 and float32 shading, alternating frame by
    frame after one warm-up frame of each: medians of render and shade time,
    and the largest difference between the two images."""
    scene = S.scene(case)
    rec = {"name": case.name, "shading": case.shading}
    images = {p: rz.render(scene, shading_precision=p).rgb for p in ("float64", "float32")}
    times = {p: [] for p in images}
    shade = {p: [] for p in images}
    for _ in range(frames):
        for p in images:
            r = rz.render(scene, shading_precision=p)
            times[p].append(r.stats["time"]["render"])
            shade[p].append(r.stats["time"]["shade"])
    for p in images:
        rec[f"{p}_ms"] = statistics.median(times[p]) * 1e3
        rec[f"{p}_shade_ms"] = statistics.median(shade[p]) * 1e3
    rec["max_diff"] = float(np.abs(images["float32"] - images["float64"]).max())
    return rec


def measure_case(rz, peer, case: S.Case, frames: int) -> dict:
    """One case, frame by frame alternating: ours on the primitive scene, ours
    on the same mesh as arrays, the peer into RGBA8 and into RGBA32F.

    Ours is timed as a user times it: the wall time of `render()` on a scene
    built once, plus `Result.to_uint8()` (the 8-bit sRGB pixels a PNG holds);
    the stage sum (`stats["time"]["render"]`) and the encode are kept apart."""
    scene = S.scene(case)
    arrays = S.array_scene(case)
    rec = {"name": case.name, "geometry": case.geometry, "kind": case.kind, "params": case.p,
           "width": case.width, "height": case.height, "shading": case.shading, "pixels": case.pixels,
           "tags": list(case.tags)}
    result = rz.render(scene)  # warm-up frames (also any per-shape first-call cost)
    result.to_uint8()
    rz.render(arrays).to_uint8()
    rec.update(triangles=int(result.stats["triangles_in"]), visibility=result.stats["visibility"],
               triangles_rasterized=int(result.stats["triangles_rasterized"]))
    frames_of = {}
    if peer is not None:
        for target in ("rgba8", "rgba32f"):
            try:
                t = time.perf_counter()
                frames_of[target] = peer.prepare(scene, target=target)
                rec[f"peer_{target}_prepare_ms"] = (time.perf_counter() - t) * 1e3
                frames_of[target].draw()  # warm-up frame (llvmpipe compiles its shaders here)
            except Exception as exc:
                rec["peer_error"] = f"{target}: {type(exc).__name__}: {exc}"
    series = {k: [] for k in ("ours", "ours_render_wall", "ours_stages", "ours_encode", "ours_overhead", "arrays",
                              "arrays_overhead", "peer", "peer_read", "peer32", "peer32_read")}
    stages = {k: [] for k in STAGES}
    case_start = time.perf_counter()
    n = 0
    # At least `frames` frame rounds; cheap cases get more (up to 3x, while the
    # case has taken under CHEAP_CASE_S), so one stray slow frame on the
    # shared machine does not move the median.
    while n < frames or (n < 3 * frames and time.perf_counter() - case_start < CHEAP_CASE_S):
        n += 1
        t0 = time.perf_counter()
        result = rz.render(scene)
        t1 = time.perf_counter()
        pixels = result.to_uint8()
        t2 = time.perf_counter()
        times = result.stats["time"]
        series["ours"].append(t2 - t0)
        series["ours_render_wall"].append(t1 - t0)
        series["ours_stages"].append(times["render"])
        series["ours_encode"].append(t2 - t1)
        series["ours_overhead"].append(t1 - t0 - times["render"] - times.get("compile", 0.0))
        for k in STAGES:
            stages[k].append(times[k])
        t0 = time.perf_counter()
        from_arrays = rz.render(arrays)
        t1 = time.perf_counter()
        from_arrays.to_uint8()
        series["arrays"].append(time.perf_counter() - t0)
        series["arrays_overhead"].append(t1 - t0 - from_arrays.stats["time"]["render"]
                                         - from_arrays.stats["time"].get("compile", 0.0))
        for target, key in (("rgba8", "peer"), ("rgba32f", "peer32")):
            if target in frames_of:
                series[key].append(frames_of[target].draw())
                series[f"{key}_read"].append(frames_of[target].read_seconds)
    med = statistics.median
    rec["frames"] = n
    for key, values in series.items():
        if values:
            rec[f"{key}_ms"] = med(values) * 1e3
    rec["ours_frames_ms"] = [t * 1e3 for t in series["ours"]]
    rec["stages_ms"] = {k: med(v) * 1e3 for k, v in stages.items()}
    if "rgba8" in frames_of:
        rec["peer_frames_ms"] = [t * 1e3 for t in series["peer"]]
        diff = np.abs(frames_of["rgba8"].pixels().astype(np.int16) - pixels.astype(np.int16))
        rec["max_byte_diff"] = int(diff.max())
        rec["bytes_differing"] = float((diff > 0).mean())
    if "rgba32f" in frames_of:
        diff = np.abs(frames_of["rgba32f"].image() - result.rgb)
        rec["mad"] = float(diff.mean())
        rec["max_diff"] = float(diff.max())
    for frame in frames_of.values():
        frame.release()
    return rec


# --------------------------------------------------------------------------
# process-level measurements


def _env(threads: int, **extra) -> dict:
    env = dict(os.environ)
    env["NUMBA_NUM_THREADS"] = str(threads)
    env["LP_NUM_THREADS"] = str(threads)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):  # NumPy's BLAS too
        env[var] = str(threads)
    env.update(extra)
    return env


def typical_kernels() -> list[str]:
    """The kernel groups a render of scenes/teapot.toml to a PNG loads (`pipeline.planned_kernels`)."""
    import rasterizer as rz
    from rasterizer.pipeline import planned_kernels
    from rasterizer.plan import plan

    scene = rz.load_scene(ROOT / "scenes" / "teapot.toml")
    return list(planned_kernels(scene, plan(scene))) + ["8-bit encode (`image.uint8_table`)"]


def teapot_process(threads: int, warm_runs: int, cold_runs: int) -> dict:
    """Wall time of `rasterizer render scenes/teapot.toml --size 512x512` as a new process."""
    exe = [sys.executable, "-m", "rasterizer", "render", str(ROOT / "scenes" / "teapot.toml"), "--size", "512x512",
           "--quiet"]
    out = {"threads": threads, "warm_s": [], "cold_s": [], "cold_compile_s": []}
    with tempfile.TemporaryDirectory(prefix="bench-teapot-") as tmp:
        png = str(Path(tmp) / "t.png")

        def run(env, *extra):
            # Python's bytecode cache on, as a pip-installed package has it
            # (pip byte-compiles at install; PYTHONDONTWRITEBYTECODE would make
            # every process compile the package's source again).
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            t = time.perf_counter()
            subprocess.run(exe + ["-o", png, *extra], env=env, check=True, capture_output=True)
            return time.perf_counter() - t

        run(_env(threads))  # make sure the Numba and bytecode caches are populated
        for _ in range(warm_runs):
            out["warm_s"].append(run(_env(threads)))
        for k in range(cold_runs):
            # The default first run: the NumPy path while nothing compiles (the
            # background compile is off, so it cannot slow the runs timed next).
            cache = Path(tmp) / f"numba-cache-{k}"
            cache.mkdir()
            out["cold_s"].append(run(_env(threads, NUMBA_CACHE_DIR=str(cache), RASTERIZER_BACKGROUND_COMPILE="0")))
            # What the background compile (or --first-run compile) waits for.
            cache = Path(tmp) / f"numba-cache-compile-{k}"
            cache.mkdir()
            out["cold_compile_s"].append(run(_env(threads, NUMBA_CACHE_DIR=str(cache)), "--first-run", "compile"))
    out["command"] = "rasterizer render scenes/teapot.toml --size 512x512 -o /tmp/t.png"
    return out


_MEMORY_SCRIPT = r"""
import json, resource, sys
from benchmarks import scenes as S
d = json.loads(sys.argv[2])
case = S.Case(d["kind"], tuple(tuple(p) for p in d["params"]), d["shading"], d["width"], d["height"])
scene = S.scene(case)
if sys.argv[1] == "ours":
    import rasterizer as rz
    from rasterizer.warmup import warm_up
    warm_up(fused=True)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    rz.render(scene)
else:
    from benchmarks.peers.opengl import OpenGLPeer
    peer = OpenGLPeer()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    frame = peer.prepare(scene)
    frame.draw()
print(json.dumps({"before_kb": before, "peak_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def peak_memory(case: S.Case, threads: int, who: str) -> dict:
    """ru_maxrss (KiB on Linux) of a new process that renders `case` once, with `who` = ours | peer."""
    spec = {"kind": case.kind, "params": [list(p) for p in case.params], "shading": case.shading,
            "width": case.width, "height": case.height}
    proc = subprocess.run([sys.executable, "-c", _MEMORY_SCRIPT, who, json.dumps(spec)], env=_env(threads),
                          cwd=ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        lines = proc.stderr.strip().splitlines()
        return {"error": lines[-1] if lines else f"exit {proc.returncode}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------
# report


def geomean(xs) -> float:
    xs = [x for x in xs if x and x > 0]
    return math.exp(sum(math.log(x) for x in xs) / len(xs)) if xs else float("nan")


def fit_slope(x, y) -> float:
    if len(x) < 2:
        return float("nan")
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def _f(x, fmt="{:.1f}") -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else fmt.format(x)


def _ratio(c, ours="ours_ms", peer="peer_ms"):
    """ours / peer for one case: by default our wall time with the 8-bit
    encode against llvmpipe into RGBA8."""
    return c[ours] / c[peer] if c.get(peer) and c.get(ours) else None


def plot_scaling(runs: list[dict], quick: bool, img_dir: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img_dir.mkdir(parents=True, exist_ok=True)
    big = (QUICK_SIZES if quick else S.SIZES)[-1]
    slopes = {"triangles": [], "pixels": []}
    styles = {1: ":", 2: "-"}

    # Triangle count: the spheres at the large size, both shadings.
    fig, ax = plt.subplots(figsize=(7, 4.8))
    for run in runs:
        t = run["threads"]
        for shading, marker in (("phong", "o"), ("gouraud", "s")):
            cs = sorted((c for c in run["cases"] if c["kind"] == "sphere" and c["shading"] == shading
                         and (c["width"], c["height"]) == big and "pixel-sweep" not in c["tags"]),
                        key=lambda c: c["triangles"])
            if len(cs) < 2:  # no line to fit (an --only run)
                continue
            x = [c["triangles"] for c in cs]
            for who in ("ours", "peer"):
                y = [c.get(f"{who}_ms") for c in cs]
                if any(v is None for v in y):
                    continue
                s_all = fit_slope(x, y)
                s_top = fit_slope(x[-2:], y[-2:])
                slopes["triangles"].append({"threads": t, "shading": shading, "who": who, "slope": s_all,
                                            "slope_top": s_top, "range": (x[0], x[-1]),
                                            "top": (x[-2], x[-1]) if len(x) > 1 else None})
                ax.loglog(x, y, styles.get(t, "--"), marker=marker, color=COLORS[who, shading],
                          label=f"{'ours' if who == 'ours' else 'llvmpipe'} {shading}, {t} thr (slope {s_all:.2f})")
    ax.set_xlabel("triangles")
    ax.set_ylabel("ms per frame")
    ax.set_title(f"Frame time vs triangle count (UV sphere, {big[0]}x{big[1]})")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    fig.tight_layout()
    tri_png = img_dir / "performance_triangles.png"
    fig.savefig(tri_png, dpi=110)
    plt.close(fig)

    # Pixel count: the 10k sphere, Phong shading, 16:9 sizes.
    fig, ax = plt.subplots(figsize=(7, 4.8))
    sweep = QUICK_PIXEL_SWEEP if quick else PIXEL_SWEEP
    for run in runs:
        t = run["threads"]
        cs = sorted((c for c in run["cases"] if c["kind"] == "sphere" and c["shading"] == "phong"
                     and c["params"]["triangles"] == PIXEL_SWEEP_TRIANGLES and (c["width"], c["height"]) in sweep),
                    key=lambda c: c["pixels"])
        if len(cs) < 2:  # no line to fit (an --only run)
            continue
        x = [c["pixels"] for c in cs]
        for who in ("ours", "peer"):
            y = [c.get(f"{who}_ms") for c in cs]
            if any(v is None for v in y):
                continue
            s_all = fit_slope(x, y)
            s_top = fit_slope(x[-2:], y[-2:])
            slopes["pixels"].append({"threads": t, "shading": "phong", "who": who, "slope": s_all,
                                     "slope_top": s_top, "range": (x[0], x[-1]), "top": (x[-2], x[-1])})
            ax.loglog(x, y, styles.get(t, "--"), marker="o", color=COLORS[who, "phong"],
                      label=f"{'ours' if who == 'ours' else 'llvmpipe'}, {t} thr (slope {s_all:.2f})")
    ax.set_xlabel("pixels")
    ax.set_ylabel("ms per frame")
    ax.set_title(f"Frame time vs pixel count (UV sphere {PIXEL_SWEEP_TRIANGLES // 1000}k, Phong shading)")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    px_png = img_dir / "performance_pixels.png"
    fig.savefig(px_png, dpi=110)
    plt.close(fig)
    return {"slopes": slopes, "images": [tri_png, px_png]}


def write_report(path: Path, runs, teapot, memory, scaling, quick, command, elapsed,
                 raw_process_command: str | None = None) -> None:
    from benchmarks.common import markdown_table

    sizes = QUICK_SIZES if quick else S.SIZES
    L = []
    L.append("# Performance: ours vs OpenGL on llvmpipe\n")
    L.append(f"Generated by `{command}` in {elapsed / 60:.1f} min. "
             + ("**This is a `--quick` smoke run (small sizes, fewer cases, 3 frames); the real numbers come from "
                "the full run.**\n" if quick else "\n"))
    L.append("Machines and peers, per worker process (one per thread count):\n")
    for run in runs:
        peer = run.get("peer") or f"**no peer**: {run.get('peer_error')}"
        L.append(f"- {run['threads']} thread(s): {run['machine']}; peer: {peer}; kernel compile/cache load "
                 f"{run['compile_s']:.2f} s (excluded); load average {run['loadavg_start'][0]:.2f} at start, "
                 f"{run.get('loadavg_end', [float('nan')])[0]:.2f} at end")
    busy = [r for r in runs if max(r["loadavg_start"][0], r.get("loadavg_end", [0])[0]) > (os.cpu_count() or 1) + 0.5]
    for r in busy:
        L.append(f"\n**Warning**: the machine was busy during the {r['threads']}-thread run (load average above "
                 f"{os.cpu_count()} cores + 0.5, our own worker included): its absolute times are inflated, and "
                 "ours more than the peer's where our parallel loops wait on a descheduled thread.")
    L.append("")
    L.append(
        "The machine is shared with other work (2 cores), so absolute times carry noise; the two renderers are "
        "measured side by side, frame by frame alternating, in one process, and the ratio is the number to read.\n"
    )
    L.append("## Method\n")
    L.append(
        "- **Scenes** (`benchmarks/scenes.py`, data only): UV spheres of about 1k, 10k, 100k, 1M triangles filling "
        "81% of the image height; 1, 4, 16, 64 opaque screen-filling quads (2 triangles each, distinct depths) "
        "submitted far to near (`f2n`: every layer passes the depth test) and near to far (`n2f`: every later layer "
        f"fails it); the teapot at level {S.TEAPOT_LEVEL}. Each at " + " and ".join(f"{w}x{h}" for w, h in sizes)
        + ", Phong shading (per-pixel Blinn-Phong) and Gouraud shading, one point light with attenuation "
        "1/(1 + 0.01 d^2), a Blinn-Phong material with emission, ambient, diffuse and specular terms, local viewer.")
    L.append(
        "- **Ours**, timed as a user times it: the wall time of `rasterizer.render(scene)` (with `visibility = "
        "\"auto\"`: the plan picks scanline or z-buffer, column *vis*) plus `result.to_uint8()`, the 8-bit sRGB "
        "pixels a PNG holds. The scene is built once per case (`scene_from_dict`, outside the timing), as a "
        "primitive (`mesh = \"uv-sphere\"`, `\"teapot\"`, an inline quad list) and again as one inline mesh of "
        "NumPy arrays (`benchmarks.scenes.array_scene`: the packed world-space positions, triangles and normals), "
        "the way a Python user who builds meshes in NumPy renders in a loop (*arrays* columns). Beside it: the "
        "stage sum `result.stats[\"time\"][\"render\"]` (pack, transform, setup, plan, visibility, shade, "
        "resolve), the encode, and the rest of the `render()` call (wall minus stages minus compile: scene hash, "
        "plan bookkeeping, the result). Kernels are compiled or loaded once per process before the cases "
        "(reported above, excluded). Pack runs on the warm-up frame; later frames of the same scene reuse its "
        "arrays (`pack.packed_scene`), as the peer uploads its vertex buffers once per case.")
    L.append(
        "- **Peer** (`benchmarks/peers/opengl.py`): moderngl on Mesa llvmpipe through EGL, GLSL 330 shaders with the "
        "same lighting formulas, the same packed world-space triangles and normals (float32), the same view and "
        "projection matrices; depth test on, culling off. Its configuration for a PNG, and the fastest we found: an "
        "RGBA8 colour target, the fragment shader clamping and applying the sRGB curve, read back as RGBA bytes "
        "(the layout llvmpipe stores, so the read is a copy; reading RGB converts every pixel). Second column: "
        "the same into an RGBA32F target read as float RGB, as this benchmark measured before. Frame time = "
        "clear + draw + `ctx.finish()` + `fbo.read()`; buffers uploaded once per case. `LP_NUM_THREADS` = our Numba "
        "thread count, set before Mesa loads. llvmpipe forward-shades every fragment that passes the depth test "
        "(far-to-near quads shade K times per pixel); our renderer resolves visibility first and shades each pixel "
        "once.")
    L.append(
        f"- Median of at least {runs[0]['frames'] if runs else '?'} frames after one warm-up frame each (cases "
        f"cheaper than {CHEAP_CASE_S:.0f} s for all their frames get up to 3x as many); ours and the peer alternate "
        "frame by frame. Each worker process runs with NUMBA_NUM_THREADS = LP_NUM_THREADS = OMP_NUM_THREADS = "
        "OPENBLAS_NUM_THREADS = the thread count, so \"1 thread\" also keeps NumPy's BLAS to one thread "
        "(llvmpipe's LP_NUM_THREADS counts its rasterizer threads; vertex processing and binning run on the "
        "calling thread). *ratio* = ours / peer (above 1: ours is slower). Mpixel/s = image pixels / frame time; "
        "Mtriangle/s = input triangles / frame time. *MAD* = mean absolute difference of our linear RGB image and "
        "the RGBA32F peer's (over all pixels and channels, values roughly 0..1), and *max byte diff* the largest "
        "difference of our 8-bit pixels and the RGBA8 peer's: checks that both drew the same scene.\n")

    # Summary
    L.append("## Summary\n")
    rows = []
    for run in runs:
        rs = [(c, _ratio(c)) for c in run["cases"] if _ratio(c) and "pixel-sweep" not in c["tags"]]
        if not rs:
            rows.append([run["threads"]] + ["n/a"] * 5)
            continue
        worst = max(rs, key=lambda x: x[1])
        best = min(rs, key=lambda x: x[1])
        arrays = [_ratio(c, "arrays_ms") for c, _ in rs]
        worst_arrays = max(arrays)
        stages = [_ratio(c, "ours_stages_ms") for c, _ in rs]
        vs32 = [_ratio(c, "ours_ms", "peer32_ms") for c, _ in rs if c.get("peer32_ms")]
        overhead = max(max(c["ours_overhead_ms"], c["arrays_overhead_ms"]) for c, _ in rs)
        sphere_mad = [c["mad"] for c, _ in rs if c["kind"] == "sphere" and "mad" in c]
        bytes_off = max((c.get("max_byte_diff", 0) for c, _ in rs), default=0)
        rows.append([run["threads"], f"{geomean([r for _, r in rs]):.2f}", f"{worst[1]:.2f} ({worst[0]['name']})",
                     f"{geomean(arrays):.2f} (worst {worst_arrays:.2f})", f"{geomean(stages):.2f}",
                     f"{geomean(vs32):.2f}" if vs32 else "n/a", f"{best[1]:.2f} ({best[0]['name']})",
                     f"{overhead:.1f}", f"{max(sphere_mad):.2g}" if sphere_mad else "n/a", bytes_off])
    L.append(markdown_table(["threads", "geomean ours/peer (wall + encode vs RGBA8)", "worst case",
                             "same, mesh as arrays", "stage sum vs RGBA8", "wall + encode vs RGBA32F", "best case",
                             "render() wall - stages - compile, max ms", "max MAD on spheres (linear, vs RGBA32F)",
                             "max byte difference (vs RGBA8)"], rows))
    L.append("")
    for run in runs:
        rs = [c for c in run["cases"] if _ratio(c) and "pixel-sweep" not in c["tags"]]
        if not rs:
            continue
        both = [max(_ratio(c), _ratio(c, "arrays_ms")) for c in rs]
        above = [c["name"] for c, r in zip(rs, both) if r > TARGET_WORST]
        g = geomean(both)
        verdict = "met" if g <= TARGET_GEOMEAN and not above else "**not met**"
        L.append(f"- {run['threads']} thread(s), the targets of issue 15 (geometric mean at most {TARGET_GEOMEAN}, no "
                 f"case above {TARGET_WORST}; each case's slower of primitive and arrays, wall + encode against RGBA8): "
                 f"{verdict}: geometric mean {g:.2f}, {len(above)} case(s) above {TARGET_WORST}"
                 + (f" ({', '.join(above)})" if above else "") + ".")
    L.append("")
    L.append("Geometric mean of the ratio by group:\n")
    groups = [("spheres", lambda c: c["kind"] == "sphere"), ("quads far to near", lambda c: c["geometry"].endswith("f2n")),
              ("quads near to far", lambda c: c["geometry"].endswith("n2f")), ("teapot", lambda c: c["kind"] == "teapot")]
    rows = []
    for run in runs:
        for shading in S.SHADINGS:
            row = [run["threads"], shading]
            for _, pick in groups:
                rs = [_ratio(c) for c in run["cases"] if pick(c) and c["shading"] == shading and _ratio(c)
                      and "pixel-sweep" not in c["tags"]]
                row.append(f"{geomean(rs):.2f}" if rs else "n/a")
            rows.append(row)
    L.append(markdown_table(["threads", "shading"] + [g for g, _ in groups], rows))
    L.append("")
    kernels = typical_kernels()
    L.append(f"**Kernels a typical scene loads**: `scenes/teapot.toml` loads {len(kernels)} kernel groups, compiled on "
             "the first run and loaded from Numba's cache after it: " + "; ".join(kernels) + ". With the shading "
             "variant a run-time argument, every scene with the same visibility path, shading mode and precision "
             "loads the same ones; `rasterizer warmup` compiles all of them ahead.\n")
    if teapot:
        w, c = teapot["warm_s"], teapot["cold_s"]
        L.append(
            f"**Process wall time**, `{teapot['command']}` (a new Python process: interpreter start, imports, scene "
            f"load, kernel cache load or compile, render, PNG write; NUMBA_NUM_THREADS={teapot['threads']}; Python's "
            f"bytecode cache on, as after `pip install`"
            + (f"; measured again by `{raw_process_command}`" if raw_process_command else "") + "): "
            f"warm Numba cache **{statistics.median(w):.2f} s** (median of {len(w)}: "
            + ", ".join(f"{x:.2f}" for x in w) + f"), cold cache (NUMBA_CACHE_DIR an empty temporary directory; "
            "the first run renders with the NumPy path and leaves the compile to the background) "
            f"**{statistics.median(c):.1f} s** (median of {len(c)}: " + ", ".join(f"{x:.1f}" for x in c) + ")"
            + (f", cold with `--first-run compile` (what the background compile takes) "
               f"**{statistics.median(teapot['cold_compile_s']):.1f} s** (median of {len(teapot['cold_compile_s'])}: "
               + ", ".join(f"{x:.1f}" for x in teapot["cold_compile_s"]) + ")" if teapot.get("cold_compile_s") else "")
            + ".\n")
    if memory:
        case = memory["case"]
        parts = []
        for who, label in (("ours", "ours"), ("peer", "llvmpipe peer")):
            m = memory.get(who) or {}
            if "peak_kb" in m:
                parts.append(f"{label} **{m['peak_kb'] / 1024:.0f} MiB** peak ({m['before_kb'] / 1024:.0f} MiB "
                             f"before the render{', kernels loaded' if who == 'ours' else ', context created'})")
            elif m:
                parts.append(f"{label}: failed ({m.get('error')})")
        L.append(f"**Peak memory** (ru_maxrss of a process that renders {case} once, threads "
                 f"{memory['threads']}): " + "; ".join(parts) + ".\n")

    # Full tables
    for run in runs:
        L.append(f"## All cases, {run['threads']} thread(s)\n")
        rows = []
        for c in run["cases"]:
            if "pixel-sweep" in c["tags"]:
                continue
            r = _ratio(c)
            peer = c.get("peer_ms")
            rows.append([
                c["name"], c["triangles"], c["visibility"], _f(c["ours_ms"]), _f(c["ours_stages_ms"]),
                _f(c["ours_encode_ms"]), _f(c["arrays_ms"]), _f(peer), _f(c.get("peer32_ms")), _f(r, "{:.2f}"),
                _f(_ratio(c, "arrays_ms"), "{:.2f}"), _f(_ratio(c, "ours_ms", "peer32_ms"), "{:.2f}"),
                _f(c["pixels"] / c["ours_ms"] / 1e3, "{:.1f}"), _f(c["pixels"] / peer / 1e3 if peer else None, "{:.1f}"),
                _f(c.get("mad"), "{:.1e}"), c.get("max_byte_diff", "n/a"),
            ])
        L.append(markdown_table(["case", "triangles", "vis", "ours ms", "of which stages", "of which encode",
                                 "ours, arrays ms", "peer RGBA8 ms", "peer RGBA32F ms", "ratio", "ratio, arrays",
                                 "ratio vs RGBA32F", "ours Mpix/s", "peer Mpix/s", "MAD", "max byte diff"], rows))
        errs = [c for c in run["cases"] if c.get("peer_error")]
        for c in errs:
            L.append(f"\nPeer failed on {c['name']}: {c['peer_error']}")
        L.append("")

    # Scaling
    L.append("## Scaling\n")
    big = sizes[-1]
    L.append(f"![frame time vs triangles](img/performance_triangles.png)\n")
    L.append(f"![frame time vs pixels](img/performance_pixels.png)\n")
    L.append("Fitted slopes of log(ms) against log(count), least squares over all points and over the last two "
             "points alone (where the swept quantity dominates):\n")
    rows = []
    for kind, label in (("triangles", f"triangles (UV spheres at {big[0]}x{big[1]})"),
                        ("pixels", f"pixels (the {PIXEL_SWEEP_TRIANGLES // 1000}k sphere, Phong shading, "
                                   + ", ".join(f"{w}x{h}" for w, h in (QUICK_PIXEL_SWEEP if quick else PIXEL_SWEEP)) + ")")):
        for s in scaling["slopes"][kind]:
            top = s.get("top")
            rows.append([label, "ours" if s["who"] == "ours" else "llvmpipe", s["shading"], s["threads"],
                         f"{s['slope']:.2f}", f"{s['slope_top']:.2f}" + (f" ({top[0]:,} to {top[1]:,})" if top else "")])
    L.append(markdown_table(["against", "renderer", "shading", "threads", "slope, all points", "slope, last two"], rows))
    L.append("\nA slope of 1 is linear cost; well below 1 means a fixed per-frame cost (or the other quantity) "
             "dominates over that range.\n")
    L.append("Pixel sweep data (ms per frame):\n")
    rows = []
    sweep = QUICK_PIXEL_SWEEP if quick else PIXEL_SWEEP
    for run in runs:
        for c in sorted((c for c in run["cases"] if c["kind"] == "sphere" and c["shading"] == "phong"
                         and c["params"]["triangles"] == PIXEL_SWEEP_TRIANGLES and (c["width"], c["height"]) in sweep),
                        key=lambda c: c["pixels"]):
            rows.append([run["threads"], f"{c['width']}x{c['height']}", c["pixels"], _f(c["ours_ms"]),
                         _f(c.get("peer_ms")), _f(_ratio(c), "{:.2f}"), _f(c.get("mad"), "{:.1e}")])
    L.append(markdown_table(["threads", "size", "pixels", "ours ms", "peer ms", "ratio", "MAD"], rows))
    L.append("")

    # Where time goes
    sc = stage_case(quick)
    L.append("## Where time goes\n")
    L.append(f"Our stages for {sc.name} (`result.stats[\"time\"]`, medians over the frames, ms):\n")
    rows = []
    for run in runs:
        c = next((c for c in run["cases"] if c["name"] == sc.name), None)
        if c is None:
            continue
        st = c["stages_ms"]
        total = sum(st.values())
        rows.append([run["threads"]] + [f"{st[k]:.1f} ({100 * st[k] / total:.0f}%)" for k in STAGES]
                    + [_f(c["ours_stages_ms"]), _f(c["ours_render_wall_ms"]), _f(c["ours_encode_ms"]),
                       _f(c.get("peer_ms")), _f(c.get("peer_read_ms"))])
    L.append(markdown_table(["threads"] + list(STAGES) + ["render (sum)", "render() wall", "to_uint8",
                             "peer RGBA8 frame", "of which peer fbo.read"], rows))
    L.append("")
    L.append(
        "pack: the meshes as world-space arrays, reused from the first frame (near zero); "
        "transform: one Numba pass per vertex (clip coordinates, outcodes against the clip planes, divide, "
        "viewport, 1/256 snapping); setup: one Numba pass per triangle (culling, orientation, bounds, top-left "
        "bias; the rare triangles crossing a clip plane are clipped and fanned); visibility: the z-buffer or "
        "scanline fill, which keeps only a screen-triangle id and depth per pixel; shade: the view-space "
        "attribute transform, per-vertex lighting for Gouraud, and one fused pass per pixel that resolves the "
        "barycentrics of the visible triangle, shades and writes colour and face id (runs of one triangle along "
        "a row share its loads and step its edge functions exactly); resolve: only what the fused pass does not "
        "do (supersample filter, AOVs), so near zero here.\n")
    L.append(
        "How the time went down (docs/architecture.md has the designs): the front end (transform, setup) moved "
        "from whole-array NumPy passes over every triangle corner to two Numba passes, per vertex then per "
        "triangle; shading resolves each pixel itself instead of reading an (H, W, 3) barycentric buffer; the "
        "lighting leaves lost divisions and a pow from their critical path (`shading.models.unit` takes one "
        "square root and one division for vectors of moderate size, whole specular exponents are raised by "
        "repeated squaring); the lighting runs in batches of 128 pixels (or vertices) per material, in "
        "passes LLVM vectorizes (`shading/lighting_kernels.py`, the same bits as lighting one pixel at a time); the "
        "view-space positions and normals are one parallel pass; the resolves step a run's edge functions in "
        "float64 where that is exact, so their loops vectorize on AVX2 (which has no int64 multiply or "
        "conversion vectors), and scan ids eight at a time; setup writes into pooled frame buffers instead of "
        "fresh pages." + _resolve_vs_lighting(runs) + "\n")
    _precision_section(L, runs)
    text = "\n".join(L) + "\n"
    # Sections other benchmarks write (benchmarks.first_run, benchmarks.shadows) are kept as they were.
    from benchmarks.page_sections import OWNED, replace_section, section_of

    old = path.read_text() if path.exists() else ""
    path.write_text(text)
    for heading in OWNED:
        kept = section_of(old, heading)
        if kept is not None:
            replace_section(path, heading, kept)


def _resolve_vs_lighting(runs) -> str:
    """What is left in the shade stage, from one full-screen quad at the
    largest size and one thread: Gouraud (the same resolve, colours
    interpolated) against Phong (the resolve plus per-pixel lighting)."""
    run = next((r for r in runs if r["threads"] == 1), None)
    if run is None:
        return ""
    quads = [c for c in run["cases"] if c["name"].startswith("quads-1-f2n")]
    if not quads:
        return ""
    biggest = max(c["pixels"] for c in quads)
    shade = {c["shading"]: c["stages_ms"]["shade"] for c in quads if c["pixels"] == biggest}
    if not {"phong", "gouraud"} <= set(shade):
        return ""
    size = next(c["name"].split()[1] for c in quads if c["pixels"] == biggest)
    return (f" What remains: on one full-screen quad at {size} and 1 thread, the shade stage takes "
            f"{shade['gouraud']:.1f} ms with Gouraud shading (the per-pixel resolve of edge functions, depth and "
            f"perspective-correct barycentrics in float64, then colours interpolated) and {shade['phong']:.1f} "
            f"ms with Phong shading (the same resolve plus per-pixel lighting): lighting is still "
            f"{100 * (1 - shade['gouraud'] / shade['phong']):.0f}% of it.")


def _precision_section(L: list, runs) -> None:
    """Float32 against float64 shading, from the workers' side-by-side runs."""
    from benchmarks.common import markdown_table

    rows = []
    for run in runs:
        peer = {c["name"]: c.get("peer_ms") for c in run["cases"]}
        for c in run.get("precision", []):
            p = peer.get(c["name"])
            rows.append([run["threads"], c["name"], _f(c["float64_ms"]), _f(c["float32_ms"]),
                         f"{c['float32_ms'] / c['float64_ms']:.2f}", _f(c["float64_shade_ms"]),
                         _f(c["float32_shade_ms"]), f"{c['float32_shade_ms'] / c['float64_shade_ms']:.2f}",
                         "n/a" if p is None else f"{c['float32_ms'] / p:.2f}", f"{c['max_diff']:.1e}"])
    if not rows:
        return
    L.append("## Float32 shading\n")
    L.append("`[render] shading_precision = \"float32\"` (`rasterizer/shading/float32.py`) lights in float32; "
             "geometry, coverage and depth stay int64 / float64. Measured in the same worker processes, our "
             "render with float64 and with float32 shading alternating frame by frame (medians, ms); the last "
             "column is the largest difference of linear RGB between the two images (its effect on accuracy: "
             "docs/accuracy.md, \"precision\").\n")
    L.append(markdown_table(["threads", "case", "float64 ms", "float32 ms", "ratio", "float64 shade", "float32 shade",
                             "shade ratio", "float32 / peer", "max diff"], rows))
    ratios = [float(r[7]) for r in rows]
    lo, hi = min(ratios), max(ratios)
    if hi < 0.9:
        verdict = f"Float32 shading is faster: the shade stage takes {lo:.2f} to {hi:.2f} of its float64 time."
    elif lo > 1.1:
        verdict = f"Float32 shading is slower: the shade stage takes {lo:.2f} to {hi:.2f} of its float64 time."
    else:
        verdict = (f"Float32 shading buys no reliable speed: the shade stage takes {lo:.2f} to {hi:.2f} of its "
                   "float64 time.")
    L.append("")
    L.append(verdict + " The lighting runs in vectorized batches (`shading/lighting_kernels.py`), where float32 fills 8 SIMD "
             "lanes to float64's 4; but the resolve before it (edge functions, depth and perspective-correct "
             "barycentrics, float64 on purpose), the batch gathering and the image writes do not change, and the "
             "lighting passes load and store their scratch rows as often in either type, so the frame gains much "
             "less than the arithmetic. Float32 shading computes what a float32 shader (the peer's) computes, with "
             "its error measured (docs/accuracy.md).\n")


# --------------------------------------------------------------------------


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes, fewer cases, 3 frames (under 2 minutes)")
    ap.add_argument("--threads", default="1,2", help="comma-separated thread counts (default 1,2)")
    ap.add_argument("--frames", type=int, default=None, help="timed frames per case (default 5, quick 3)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "performance.md")
    ap.add_argument("--only", default=None, help="only cases whose name contains this (development)")
    ap.add_argument("--no-process", action="store_true", help="skip the teapot process and peak memory runs")
    ap.add_argument("--process-only", type=Path, default=None, metavar="JSON",
                    help="measure only the teapot process and peak memory again, into a previous run's raw "
                         "results (docs/performance.json), and re-write the report")
    ap.add_argument("--report-from", type=Path, default=None,
                    help="re-write the report from a previous run's raw results (docs/performance.json)")
    ap.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--json", type=Path, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    frames = args.frames or (3 if args.quick else 5)

    if args.worker is not None:
        run_worker(args.worker, args.quick, frames, args.json, args.only)
        return

    if args.process_only is not None:
        raw = json.loads(args.process_only.read_text())
        tmax = max(r["threads"] for r in raw["runs"])
        raw["teapot"] = teapot_process(tmax, warm_runs=5, cold_runs=1 if raw["quick"] else 3)
        mc = memory_case(raw["quick"])
        raw["memory"] = {"case": mc.name, "threads": tmax, "ours": peak_memory(mc, tmax, "ours"),
                         "peer": peak_memory(mc, tmax, "peer")}
        raw["process_command"] = f"python -m benchmarks.performance --process-only {args.process_only}"
        args.process_only.write_text(json.dumps(raw, indent=1) + "\n")
        args.report_from = args.process_only
    if args.report_from is not None:
        raw = json.loads(args.report_from.read_text())
        scaling = plot_scaling(raw["runs"], raw["quick"], args.out.parent / "img")
        write_report(args.out, raw["runs"], raw["teapot"], raw["memory"], scaling, raw["quick"], raw["command"],
                     raw["elapsed_s"], raw.get("process_command"))
        print(f"re-wrote {args.out} from {args.report_from}")
        return

    start = time.perf_counter()
    threads = [int(t) for t in args.threads.split(",") if t.strip()]
    runs = []
    with tempfile.TemporaryDirectory(prefix="bench-perf-") as tmp:
        for t in threads:
            jp = Path(tmp) / f"threads-{t}.json"
            cmd = [sys.executable, "-m", "benchmarks.performance", "--worker", str(t), "--json", str(jp),
                   "--frames", str(frames)] + (["--quick"] if args.quick else []) + (
                ["--only", args.only] if args.only else [])
            proc = subprocess.run(cmd, env=_env(t), cwd=ROOT)
            if jp.exists():
                runs.append(json.loads(jp.read_text()))
            if proc.returncode != 0:
                print(f"worker for {t} thread(s) exited {proc.returncode}", file=sys.stderr)

    teapot = memory = None
    if not args.no_process:
        tmax = max(threads)
        print("teapot process, warm and cold Numba cache ...", flush=True)
        teapot = teapot_process(tmax, warm_runs=3, cold_runs=1 if args.quick else 3)
        print(f"  warm {teapot['warm_s']}  cold {teapot['cold_s']}", flush=True)
        mc = memory_case(args.quick)
        print(f"peak memory, {mc.name} ...", flush=True)
        memory = {"case": mc.name, "threads": tmax, "ours": peak_memory(mc, tmax, "ours"),
                  "peer": peak_memory(mc, tmax, "peer")}
        print(f"  {memory}", flush=True)

    command = "python -m benchmarks.performance" + (" --quick" if args.quick else "") + (
        f" --threads {args.threads}" if args.threads != "1,2" else "") + (f" --frames {args.frames}" if args.frames else "")
    elapsed = time.perf_counter() - start
    # The raw numbers, next to the report: `--report-from` re-writes it without measuring again.
    args.out.with_suffix(".json").write_text(json.dumps(
        {"runs": runs, "teapot": teapot, "memory": memory, "quick": args.quick, "command": command,
         "elapsed_s": elapsed}, indent=1) + "\n")
    scaling = plot_scaling(runs, args.quick, args.out.parent / "img")
    write_report(args.out, runs, teapot, memory, scaling, args.quick, command, elapsed)
    print(f"wrote {args.out} and {', '.join(str(p) for p in scaling['images'])} in "
          f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
