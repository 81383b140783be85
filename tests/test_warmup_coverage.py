"""The warm-up loads every kernel a render runs: nothing compiles (or loads
from the cache) inside the timed stages, so `stats["time"]` never hides a
compile. Checked in a fresh process, where no earlier test has loaded the
kernels: the Numba dispatchers' signature lists may grow only inside the
warm-up calls, never between them or after them."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = r"""
import json, sys
import rasterizer as rz
from rasterizer import warmup
import rasterizer.visibility.abuffer_kernels, rasterizer.visibility.raster_kernels, rasterizer.visibility.scanline_kernels
import rasterizer.frontend.setup_kernels, rasterizer.frontend.view_space, rasterizer.shading.shade_kernels
import rasterizer.shading.texture_sample, rasterizer.visibility.cutout_kernels, rasterizer.visibility.cutout
import rasterizer.shading.surface_maps
modules = [rasterizer.visibility.cutout_kernels, rasterizer.visibility.cutout, rasterizer.visibility.abuffer_kernels, rasterizer.visibility.raster_kernels, rasterizer.visibility.scanline_kernels,
           rasterizer.frontend.setup_kernels, rasterizer.frontend.view_space, rasterizer.shading.shade_kernels,
           rasterizer.shading.texture_sample, rasterizer.shading.surface_maps]

from rasterizer.shading import float32

def signatures():
    found = {f"{m.__name__}.{k}": len(v.signatures) for m in modules for k, v in vars(m).items()
             if hasattr(v, "signatures")}
    # The float32 twins (`shading.float32`), made on first use.
    found.update({f"{b.__module__}.{b.__qualname__}_float32": len(t.signatures)
                  for b, t in float32._twins.items() if hasattr(t, "signatures")})
    return found

leaks = []
state = {"snapshot": None, "where": "before the render", "depth": 0}

def check(where):
    now = signatures()
    if state["snapshot"] is not None:
        grew = sorted(k for k in now if now[k] != state["snapshot"].get(k, 0))
        if grew:
            leaks.append([case, state["where"], grew])
    state["snapshot"], state["where"] = now, where

def wrap(fn, label):
    def wrapped(*a, **k):
        # A warm-up call inside another (warm_up loads the front end) is part of it.
        if state["depth"] == 0:
            check("inside warm-up")  # what ran since the last warm-up call must not have compiled
        state["depth"] += 1
        try:
            out = fn(*a, **k)
        finally:
            state["depth"] -= 1
        if state["depth"] == 0:
            state["snapshot"], state["where"] = signatures(), f"the stages after {label}"
        return out
    return wrapped

warmup.warm_front_end = wrap(warmup.warm_front_end, "warm_front_end")
warmup.warm_up = wrap(warmup.warm_up, "warm_up")
warmup.warm_shadow_maps = wrap(warmup.warm_shadow_maps, "warm_shadow_maps")
for case in json.loads(sys.argv[1]):
    name, visibility, shading, precision = case
    scene = rz.load_scene(f"scenes/{name}.toml")
    state["snapshot"] = None
    rz.render(scene, visibility=visibility, shading=shading, width=24, height=16, shading_precision=precision)
    check("end")
print(json.dumps(leaks))
"""

CASES = [[name, vis, mode, precision] for precision in ("float64", "float32") for name in ("teapot", "two_sided")
         for vis in ("zbuffer", "scanline") for mode in ("phong", "gouraud", "flat")]
CASES += [["transparency", "abuffer", "phong", precision] for precision in ("float64", "float32")]
# Shadow maps (the z-buffer fill from each light, which the scanline path does not load otherwise).
CASES += [["shadows", vis, mode, "float64"] for vis in ("zbuffer", "scanline") for mode in ("phong", "gouraud")]
# Textures (the Gouraud and flat passes add the textured diffuse share per pixel, `shading.texture_sample`).
CASES += [["textured_plane", vis, mode, "float64"] for vis in ("zbuffer", "abuffer") for mode in ("phong", "gouraud", "flat")]
# Surface maps (Gouraud and flat shading add the specular and ambient maps' shares per pixel, as the diffuse map's).
CASES += [["textured_maps", vis, mode, "float64"] for vis in ("zbuffer", "scanline") for mode in ("phong", "gouraud", "flat")]
# Cut-outs (the fills with cut-outs, `visibility.cutout_kernels`, also in the shadow maps of every path).
CASES += [["cutout_leaves", vis, mode, "float64"] for vis, mode in (("zbuffer", "phong"), ("zbuffer", "gouraud"),
                                                                     ("abuffer", "phong"), ("scanline", "phong"))]


def test_no_kernel_is_loaded_or_compiled_inside_the_timed_stages():
    proc = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(CASES)], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    leaks = json.loads(proc.stdout.strip().splitlines()[-1])
    assert leaks == [], leaks
