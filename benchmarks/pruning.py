"""What pruning saves: render time with the plan's pruning vs every term forced on.

    python -m benchmarks.pruning [--quick] [--against REV]

For scenes that call for little (unlit, Lambert only, no attenuation,
opaque), renders each with `prune=True` (the plan's kernel variant, dropped
lights, the z-buffer or scanline instead of an A-buffer) and `prune=False`
(every term compiled in and evaluated), alternating, median of repeated
runs after warm-up, compile time excluded. Both images are checked equal
in the run. Writes docs/pruning.md.

`--against REV` also renders the scenes with the rasterizer of git revision
REV (extracted with `git archive` into a temporary directory; its Numba
cache stays there for the next run): worker processes of this tree and of
REV alternate, each timing every scene (the plan's default, pruned) after
warm-up, so a slow drift of the shared machine falls on both. Each scene's
kernels and 8-bit image bytes are compared too: issue 19 asks that a scene
without shadows runs exactly the kernels it ran before shadows landed, at
the same cost within noise.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import rasterizer as rz
from benchmarks.common import machine_line, markdown_table, median_seconds
from rasterizer.pipeline import planned_kernels
from rasterizer.plan import plan

ROOT = Path(__file__).resolve().parents[1]


def _scene(model: str, lights: list, width: int, height: int, level: int = 5, **material) -> dict:
    return {
        "render": {"width": width, "height": height, "shading": "phong"},
        "camera": {"position": [0, 1.2, 5], "look_at": [0, 0.3, 0], "fov": 45},
        "materials": {"m": {"model": model, "diffuse": [0.7, 0.5, 0.3], **material}},
        "lights": lights,
        "objects": [
            {"mesh": "sphere", "subdivisions": level, "material": "m", "transform": {"translate": [-0.9, 0.5, 0]}},
            {"mesh": "teapot", "level": 8, "material": "m", "transform": {"translate": [0.9, 0, 0], "scale": 0.35}},
            {"mesh": "plane", "size": 6, "divisions": 8, "material": "m"},
        ],
    }


POINT = {"type": "point", "position": [3, 4, 4]}
SPOT_AWAY = {"type": "spot", "position": [0, 5, 0], "direction": [0, 1, 0], "cutoff": 20, "exponent": 4}


def cases(width: int, height: int):
    return [
        ("unlit", _scene("unlit", [POINT, POINT], width, height)),
        ("lambert, one point light, no attenuation", _scene("lambert", [POINT], width, height)),
        ("blinn-phong with black specular (ks = 0)", _scene("blinn-phong", [POINT], width, height,
                                                             specular=[0, 0, 0], shininess=30)),
        ("lambert + a spotlight that reaches nothing", _scene("lambert", [POINT, SPOT_AWAY], width, height)),
        ("lambert, one point light with shadows = false", _scene("lambert", [{**POINT, "shadows": False}], width,
                                                                height)),
        ("blinn-phong, everything called for (control)", _scene("blinn-phong", [
            {**POINT, "attenuation": [1, 0.05, 0.01]},
            {**SPOT_AWAY, "direction": [0, -1, 0], "cutoff": 40}], width, height,
            specular=[1, 1, 1], shininess=40, emission=[0.02, 0.02, 0.02])),
    ]


#: A worker: renders the scene dicts it reads (JSON on stdin) with the rasterizer of its working
#: directory and prints, per scene, the median wall ms and shade ms of `repeats` renders after two
#: warm-up renders, the kernels the plan loads and a hash of the 8-bit image.
WORKER = """
import hashlib, json, os, statistics, sys, time
sys.path.insert(0, os.getcwd())
import rasterizer as rz
from rasterizer.pipeline import planned_kernels
from rasterizer.plan import plan
assert os.path.abspath(rz.__file__).startswith(os.getcwd() + os.sep), rz.__file__  # this tree's, not another
cases, repeats = json.load(sys.stdin)
out = {}
for name, d in cases:
    scene = rz.scene_from_dict(d)
    r = rz.render(scene); r = rz.render(scene)
    walls, shades = [], []
    for _ in range(repeats):
        t = time.perf_counter(); r = rz.render(scene); walls.append(time.perf_counter() - t)
        shades.append(r.stats['time']['shade'])
    out[name] = {'wall_ms': statistics.median(walls) * 1e3, 'shade_ms': statistics.median(shades) * 1e3,
                 'kernels': list(planned_kernels(scene, plan(scene))),
                 'bytes': hashlib.sha256(r.to_uint8().tobytes()).hexdigest()}
print(json.dumps(out))
"""


def _tree(rev: str) -> tuple[Path, str]:
    """(a directory holding REV's files, REV's commit id), extracted once per commit."""
    sha = subprocess.run(["git", "rev-parse", "--verify", rev + "^{commit}"], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout.strip()
    path = Path(tempfile.gettempdir()) / f"rasterizer-rev-{sha[:12]}"
    if not (path / "rasterizer").is_dir():
        path.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "archive", sha], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(path)], input=archive, check=True)
    return path, sha


def against(rev: str, width: int, height: int, repeats: int, rounds: int):
    """Rows comparing this tree with REV (see the module doc), and REV's commit id."""
    other, sha = _tree(rev)
    # A scene key REV does not know would be a SceneError there: those rows are left out.
    jobs = [(n, d) for n, d in cases(width, height) if "shadows" not in json.dumps(d)]
    results = {"now": [], "rev": []}
    for k in range(rounds):
        for side, cwd in (("now", ROOT), ("rev", other)) if k % 2 == 0 else (("rev", other), ("now", ROOT)):
            env = {**os.environ, "PYTHONPATH": str(cwd)}
            done = subprocess.run([sys.executable, "-c", WORKER], cwd=cwd, env=env, capture_output=True, text=True,
                                  input=json.dumps([jobs, repeats]))
            if done.returncode:
                raise SystemExit(f"the {side} worker (in {cwd}) failed:\n{done.stderr}")
            results[side].append(json.loads(done.stdout.strip().splitlines()[-1]))
            print(side, k, flush=True)
    rows = []
    for name, _ in jobs:
        now = [r[name] for r in results["now"]]
        old = [r[name] for r in results["rev"]]
        ratios = sorted(a["wall_ms"] / b["wall_ms"] for a, b in zip(now, old))
        same_kernels = all(r["kernels"] == old[0]["kernels"] for r in now + old)
        same_bytes = all(r["bytes"] == old[0]["bytes"] for r in now + old)
        med = lambda rs, key: statistics.median(r[key] for r in rs)  # noqa: E731
        rows.append([name, f"{med(old, 'wall_ms'):.1f}", f"{med(now, 'wall_ms'):.1f}",
                     f"{med(now, 'wall_ms') / med(old, 'wall_ms'):.2f}", f"{ratios[0]:.2f} .. {ratios[-1]:.2f}",
                     f"{med(old, 'shade_ms'):.1f}", f"{med(now, 'shade_ms'):.1f}",
                     "same" if same_kernels else "DIFFERENT", "same" if same_bytes else "DIFFERENT"])
        print(rows[-1], flush=True)
    return rows, sha


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "pruning.md")
    ap.add_argument("--against", metavar="REV", help="also compare with git revision REV (see above)")
    ap.add_argument("--rounds", type=int, default=6, help="alternating worker rounds per side with --against")
    args = ap.parse_args(argv)
    load0 = os.getloadavg()[0]
    width, height = (240, 180) if args.quick else (1280, 720)
    repeats = 3 if args.quick else 7
    rows = []
    kernel_rows = []
    for name, d in cases(width, height):
        scene = rz.scene_from_dict(d)
        pruned = rz.render(scene)
        full = rz.render(scene, prune=False)
        assert np.array_equal(pruned.to_uint8(), full.to_uint8()), name
        assert "shadow_maps" not in pruned.stats["time"] and not pruned.stats.get("shadows"), name
        kernels = planned_kernels(scene, plan(scene))
        assert not any("shadow" in k for k in kernels), (name, kernels)
        kernel_rows.append([name, "; ".join(kernels)])
        t_pruned = median_seconds(lambda: rz.render(scene).stats, repeats)
        t_full = median_seconds(lambda: rz.render(scene, prune=False).stats, repeats)
        shade_p = np.median([rz.render(scene).stats["time"]["shade"] for _ in range(repeats)])
        shade_f = np.median([rz.render(scene, prune=False).stats["time"]["shade"] for _ in range(repeats)])
        rows.append([name, pruned.stats["plan"]["kernel_variant"], f"{t_full * 1e3:.1f}", f"{t_pruned * 1e3:.1f}",
                     f"{t_full / t_pruned:.2f}", f"{shade_f * 1e3:.1f}", f"{shade_p * 1e3:.1f}", f"{shade_f / shade_p:.2f}"])
        print(rows[-1], flush=True)
    against_text = ""
    if args.against:
        ab_rows, sha = against(args.against, width, height, repeats, args.rounds)
        against_text = f"""
## Against {args.against} ({sha[:12]})

The same scenes (the plan's default render, pruned) with this tree and with the rasterizer of
`{args.against}`, in worker processes that alternate, {args.rounds} rounds each, each timing every scene
{repeats} times after two warm-up renders; medians over the rounds of the per-round medians. The
ratio range is the spread of the per-round ratios (now / then): the comparison's noise. Kernels:
the plan's kernel list (`rasterizer.pipeline.planned_kernels`); bytes: the 8-bit image.

{markdown_table(["scene", f"{args.against} ms", "now ms", "ratio", "per-round ratios", f"shade, {args.against} ms",
                 "shade, now ms", "kernels", "image bytes"], ab_rows)}
"""
    load1 = os.getloadavg()[0]
    cmd = "python -m benchmarks.pruning" + (" --quick" if args.quick else "") + \
        (f" --against {args.against}" if args.against else "")
    text = f"""# What pruning saves

Measured by `{cmd}` on {machine_line()}, at {width}x{height}, Phong shading (per pixel); load
average {load0:.2f} at start, {load1:.2f} at end (the machine is shared: read the ratios).
Each scene renders with the plan's pruning and with `prune=False` (`--no-prune`: every lighting term
compiled in and evaluated, every light kept); medians of {repeats} renders after warm-up, compile
time excluded; the two images are checked byte-equal in the run. "Whole render" is wall time of
`rasterizer.render`; "shade" is the shading stage alone, where the pruned terms live.

{markdown_table(["scene", "kernel variant", "whole render, all terms (ms)", "whole render, pruned (ms)", "ratio",
                 "shade, all terms (ms)", "shade, pruned (ms)", "ratio"], rows)}

The control row calls for every term, so its two columns measure the noise of the comparison.

Shadows (issue 19) are off unless a scene asks: none of these scenes does (the "shadows = false"
row says so explicitly), and for each the run checks that no shadow pass ran (no
`stats["time"]["shadow_maps"]`, no `stats["shadows"]`) and that the plan loads no shadow kernel.
The kernels each pruned render loads (`rasterizer.pipeline.planned_kernels`, as `rasterizer plan`
lists them):

{markdown_table(["scene", "kernels"], kernel_rows)}
{against_text}"""
    args.out.write_text(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
