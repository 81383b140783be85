"""What accuracy costs in time: error against ground truth vs render time, knob by knob.

    python -m benchmarks.accuracy [--quick] [--export DIR]

Two study scenes (`SCENES`), each with a ground truth:

  spheres   three Blinn-Phong spheres on a plane under a point light. Made of
            analytic shapes, so the truth is the ray-cast path
            (`visibility="raycast"`: exact spheres and plane, exact normals,
            float64), supersampled REF_SAMPLES x REF_SAMPLES per pixel.
  teapot    Newell's teapot alone (a mesh: there is no analytic surface to
            ray cast), so the truth is the teapot at the highest tessellation
            (REF_LEVEL), Phong-shaded, supersampled REF_SAMPLES per axis.

From one base setting (Phong shading, moderate tessellation, 1 sample,
z-buffer, Numba, the scene's Blinn-Phong material, float64) one knob at a
time is swept while the others stay fixed (`KNOBS`): shading mode,
tessellation (per shading mode), supersampling, A-buffer coverage masks,
visibility path, shading precision (float64, float32), reflection model
(each model against its own reference: the models differ in look, not in
accuracy), backend.

Every setting is measured by `result.stats["time"]["render"]` (the sum of
the pipeline's stages, Numba compile excluded; the compile or cache load of
the first call is reported apart), the median of `repeats` runs after one
warm-up run, and by its error against the reference
(`rasterizer.image.compare.image_errors`: RMSE and max error of linear RGB,
PSNR of the 8-bit sRGB encodings).

Writes docs/accuracy.csv, docs/img/accuracy_*.png (the Pareto plot, one
plot per knob, reference and error images) and docs/accuracy.md. The
study itself (`run_study`) needs no matplotlib; only the plots import it.
`--export DIR` writes the study scenes as TOML and their references as .npy
(for `rasterizer render SCENE --reference REF.npy`) and exits.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import math
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

FULL_SIZE = (256, 192)
QUICK_SIZE = (96, 72)
FULL_REPEATS = 5
QUICK_REPEATS = 5
#: Reference supersampling per axis. Full: twice the largest swept sample count,
#: so no swept setting samples the same points as its reference.
FULL_REF_SAMPLES = 16
QUICK_REF_SAMPLES = 8

SHADINGS = ("flat", "gouraud", "phong")
SAMPLES = (1, 2, 4, 8)
COVERAGES = (1, 2, 4, 8)
VISIBILITIES = ("scanline", "zbuffer", "abuffer", "raycast")
MODELS = ("phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized", "cook-torrance")
BACKENDS = ("numba", "numpy")
PRECISIONS = ("float64", "float32")  # [render] shading_precision
KNOBS = ("shading", "tessellation", "supersampling", "coverage", "visibility", "precision", "model", "backend",
         "reference")
#: Knobs whose rows share one reference per scene and so enter the Pareto front.
PARETO_KNOBS = ("shading", "tessellation", "supersampling", "coverage", "visibility", "precision", "backend")
CSV_COLUMNS = ("knob", "value", "scene", "time_ms", "rmse", "max_error", "psnr", "series", "compile_ms", "runs",
               "dropped_fragments", "time_spread", "settings")


# --------------------------------------------------------------------------
# study scenes


def spheres_scene(width: int, height: int, level: int = 4, model: str = "blinn-phong") -> dict:
    """Three spheres (tetrahedron subdivision `level`) with Blinn-Phong
    highlights on a plane, one attenuated point light, a perspective camera."""
    return {
        "render": {"width": width, "height": height, "background": [0.02, 0.02, 0.03]},
        "camera": {"position": [0.0, 1.7, 5.4], "look_at": [0.0, 0.45, 0.0], "fov": 38, "near": 0.5, "far": 50.0},
        "ambient": {"color": [0.08, 0.08, 0.08]},
        "lights": [{"type": "point", "position": [3.0, 5.0, 4.0], "color": [1.0, 0.97, 0.92],
                    "attenuation": [1.0, 0.0, 0.01]}],
        "materials": {
            "shiny": {"model": model, "ambient": [0.25, 0.06, 0.05], "diffuse": [0.7, 0.16, 0.1],
                      "specular": [0.8, 0.8, 0.8], "shininess": 64},
            "floor": {"model": "lambert", "ambient": [0.2, 0.2, 0.2], "diffuse": [0.45, 0.45, 0.45]},
        },
        "objects": [{"name": "floor", "mesh": "plane", "size": 8, "divisions": 8, "material": "floor"}] + [
            {"name": f"sphere{i}", "mesh": "sphere", "subdivisions": level, "radius": 0.6, "material": "shiny",
             "transform": {"translate": [x, 0.6, z]}}
            for i, (x, z) in enumerate(((-1.45, -0.3), (0.0, 0.2), (1.45, -0.3)))
        ],
    }


def teapot_scene(width: int, height: int, level: int = 8, model: str = "blinn-phong") -> dict:
    """Newell's teapot at `level` (quads per patch side), porcelain
    Blinn-Phong, a key point light and a cool directional fill."""
    return {
        "render": {"width": width, "height": height, "background": [0.05, 0.05, 0.08]},
        "camera": {"position": [5.5, 4.5, 7.5], "look_at": [0.2, 1.3, 0.0], "fov": 34, "near": 0.5, "far": 50.0},
        "ambient": {"color": [0.08, 0.08, 0.1]},
        "lights": [
            {"type": "point", "position": [6.0, 9.0, 6.0], "color": [1.0, 0.97, 0.92]},
            {"type": "directional", "direction": [1.0, -0.3, 0.6], "color": [0.25, 0.3, 0.4]},
        ],
        "materials": {"porcelain": {"model": model, "ambient": [0.6, 0.62, 0.68], "diffuse": [0.6, 0.62, 0.68],
                                    "specular": [0.9, 0.9, 0.9], "shininess": 80}},
        "objects": [{"name": "teapot", "mesh": "teapot", "level": level, "material": "porcelain"}],
    }


@dataclass(frozen=True)
class StudyScene:
    name: str
    build: Callable[..., dict]  # (width, height, level, model) -> scene dict
    analytic: bool  # True: the truth is the ray cast; False: the finest mesh
    level_name: str  # what the tessellation level is called in the scene
    base_level: int
    levels: tuple[int, ...]
    levels_quick: tuple[int, ...]
    ref_level: int = 0  # mesh scenes: the reference's tessellation
    ref_level_quick: int = 0
    description: str = ""


SCENES = {
    "spheres": StudyScene(
        "spheres", spheres_scene, True, "sphere subdivisions", 4, tuple(range(8)), tuple(range(6)),
        description="three Blinn-Phong spheres (shininess 64) on a plane, one point light; "
                    "truth: the analytic ray cast"),
    "teapot": StudyScene(
        "teapot", teapot_scene, False, "teapot level", 8, (1, 2, 3, 4, 6, 8, 12, 16, 24), (2, 4, 8, 16),
        ref_level=48, ref_level_quick=32,
        description="Newell's teapot, Blinn-Phong porcelain (shininess 80), point key light and directional "
                    "fill; truth: the finest teapot, Phong-shaded"),
}


# --------------------------------------------------------------------------
# settings and measurement


@dataclass(frozen=True)
class Config:
    shading: str = "phong"
    level: int = 4
    samples: int = 1
    visibility: str = "zbuffer"
    coverage: int = 1
    backend: str = "numba"
    model: str = "blinn-phong"
    precision: str = "float64"

    def label(self, sc: StudyScene) -> str:
        s = f"shading={self.shading} {sc.level_name.split()[-1]}={self.level} samples={self.samples} " \
            f"visibility={self.visibility}"
        if self.visibility == "abuffer":
            s += f" coverage={self.coverage}"
        return s + f" backend={self.backend} model={self.model} precision={self.precision}"


@dataclass
class Measured:
    rgb: np.ndarray
    time_s: float
    compile_s: float | None
    runs: int
    dropped: int | None = None  # A-buffer fragments dropped by full lists (layers)
    spread: float = 0.0  # (slowest - fastest) / median of the timed runs
    stages: dict = field(default_factory=dict)  # per-stage median seconds of the timed runs


@dataclass
class Study:
    """Everything one `run_study` call measured: the rows, and (when asked)
    the images behind them, keyed by (scene, knob, value, series)."""
    rows: list[dict] = field(default_factory=list)
    images: dict = field(default_factory=dict)
    references: dict = field(default_factory=dict)  # (scene, model) -> rgb
    settings: dict = field(default_factory=dict)


def _render(scene_dict: dict, cfg: Config, width: int, height: int):
    import rasterizer as rz

    scene = rz.scene_from_dict(scene_dict, source="benchmarks.accuracy")
    kw = dict(visibility=cfg.visibility, shading=cfg.shading, samples=cfg.samples, backend=cfg.backend,
              width=width, height=height, shading_precision=cfg.precision)  # width/height with samples: overrides are validated together
    if cfg.visibility == "abuffer":
        kw["coverage"] = cfg.coverage
    return rz.render(scene, **kw)


def measure(scene_dict: dict, cfg: Config, width: int, height: int, repeats: int, warmup: bool = True) -> Measured:
    """One warm-up render (its compile time kept), then the median of
    `repeats` renders' stats["time"]["render"]."""
    first = _render(scene_dict, cfg, width, height)
    compile_s = first.stats["time"].get("compile")
    runs = [first.stats["time"]] if not warmup else []
    for _ in range(repeats - len(runs)):
        runs.append(_render(scene_dict, cfg, width, height).stats["time"])
    times = [t["render"] for t in runs]
    med = statistics.median(times)
    stages = {k: statistics.median(t.get(k, 0.0) for t in runs) for k in runs[0] if k not in ("render", "compile")}
    return Measured(first.rgb, med, compile_s, len(times), first.stats.get("dropped_fragments"),
                    (max(times) - min(times)) / med if med > 0 else 0.0, stages)


def _precision_change(rgb: np.ndarray, rgb64: np.ndarray) -> dict:
    """How far an image is from the float64-shaded one: the largest absolute
    and relative (to max(|float64|, 1)) differences of linear RGB, and the
    fraction of pixels whose 8-bit sRGB encoding differs."""
    from rasterizer.image.encode import to_display
    from rasterizer.image.quantize import to_uint8

    diff = np.abs(rgb - rgb64)
    changed = (to_uint8(to_display(rgb)) != to_uint8(to_display(rgb64))).any(axis=-1)
    return {"vs_float64_max": float(diff.max()),
            "vs_float64_rel": float((diff / np.maximum(np.abs(rgb64), 1.0)).max()),
            "vs_float64_8bit": float(changed.mean())}


def knob_settings(sc: StudyScene, knob: str, base: Config, quick: bool) -> list[tuple[str, str, Config]]:
    """(value, series, config) of every setting a knob sweeps, the others at `base`."""
    r = dataclasses.replace
    if knob == "shading":
        return [(m, "", r(base, shading=m)) for m in SHADINGS]
    if knob == "tessellation":
        levels = sc.levels_quick if quick else sc.levels
        return [(str(k), m, r(base, shading=m, level=k)) for m in SHADINGS for k in levels]
    if knob == "supersampling":
        return [(str(s), "", r(base, samples=s)) for s in SAMPLES]
    if knob == "coverage":
        return [(str(c), "", r(base, visibility="abuffer", coverage=c)) for c in COVERAGES]
    if knob == "visibility":
        return [(v, "", r(base, visibility=v)) for v in VISIBILITIES]
    if knob == "precision":
        return [(p, "", r(base, precision=p)) for p in PRECISIONS]
    if knob == "model":
        return [(m, "", r(base, model=m)) for m in MODELS]
    if knob == "backend":
        return [(b, "", r(base, backend=b)) for b in BACKENDS]
    if knob == "reference":
        return [("self", "", None)]
    raise ValueError(f"unknown knob '{knob}'; use one of {', '.join(KNOBS)}")


def _reference_config(sc: StudyScene, model: str, quick: bool, ref_samples: int) -> tuple[Config, int]:
    if sc.analytic:
        return Config(shading="phong", level=sc.base_level, samples=ref_samples, visibility="raycast",
                      model=model), sc.base_level
    level = sc.ref_level_quick if quick else sc.ref_level
    return Config(shading="phong", level=level, samples=ref_samples, visibility="zbuffer", model=model), level


def run_study(scenes=None, knobs=None, quick: bool = False, size: tuple[int, int] | None = None,
              repeats: int | None = None, ref_samples: int | None = None, keep_images: bool = False,
              progress: Callable[[str], None] | None = None, study: Study | None = None) -> list[dict]:
    """Measure every knob of every scene; returns the rows (dicts with the
    CSV_COLUMNS keys; time_ms, compile_ms in milliseconds). `scenes`: names
    of SCENES or StudyScene objects (default all); `knobs`: names of KNOBS
    (default all). With `study` given, its images/references are filled too."""
    scenes = [SCENES[s] if isinstance(s, str) else s for s in (scenes or SCENES)]
    knobs = list(knobs or KNOBS)
    width, height = size or (QUICK_SIZE if quick else FULL_SIZE)
    repeats = repeats or (QUICK_REPEATS if quick else FULL_REPEATS)
    ref_samples = ref_samples or (QUICK_REF_SAMPLES if quick else FULL_REF_SAMPLES)
    study = study if study is not None else Study()
    study.settings.update({"size": (width, height), "repeats": repeats, "ref_samples": ref_samples, "quick": quick})
    say = progress or (lambda msg: None)

    for sc in scenes:
        base = Config(level=sc.base_level)
        refs: dict[str, np.ndarray] = {}
        cache: dict[Config, Measured] = {}

        def reference(model: str) -> np.ndarray:
            if model not in refs:
                cfg, level = _reference_config(sc, model, quick, ref_samples)
                t0 = time.perf_counter()
                refs[model] = _render(sc.build(width, height, level, model), cfg, width, height).rgb
                say(f"{sc.name}: reference ({model}) {time.perf_counter() - t0:.1f} s")
                study.references[sc.name, model] = refs[model]
            return refs[model]

        for knob in knobs:
            for value, series, cfg in knob_settings(sc, knob, base, quick):
                if knob == "reference":
                    # The reference rendered once more (timed once): the truth's own cost, and error 0.
                    rcfg, level = _reference_config(sc, base.model, quick, ref_samples)
                    truth = reference(base.model)
                    m = measure(sc.build(width, height, level, base.model), rcfg, width, height, 1, warmup=False)
                    cfg = rcfg
                else:
                    truth = reference(cfg.model)
                    if cfg not in cache:
                        # Ray casting a mesh is brute force (every triangle against every ray):
                        # seconds per frame, so it is timed once, without a warm-up (no compile).
                        slow = cfg.visibility == "raycast" and not sc.analytic
                        cache[cfg] = measure(sc.build(width, height, cfg.level, cfg.model), cfg, width, height,
                                             1 if slow else repeats, warmup=not slow)
                    m = cache[cfg]
                from rasterizer.image.compare import image_errors

                err = image_errors(m.rgb, truth)
                row = {
                    "knob": knob, "value": value, "scene": sc.name, "time_ms": m.time_s * 1e3,
                    "rmse": err["rmse"], "max_error": err["max_error"], "psnr": err["psnr"], "series": series,
                    "compile_ms": None if m.compile_s is None else m.compile_s * 1e3, "runs": m.runs,
                    "settings": cfg.label(sc), "dropped_fragments": m.dropped, "time_spread": m.spread,
                    "stages_ms": {k: v * 1e3 for k, v in m.stages.items()},
                    "base": cfg == base,
                }
                if knob == "precision":
                    # Against the float64 render of the same setting: what float32 lighting itself changes.
                    m64 = cache.get(dataclasses.replace(cfg, precision="float64"))
                    if m64 is not None:
                        row.update(_precision_change(m.rgb, m64.rgb))
                study.rows.append(row)
                if keep_images:
                    study.images[sc.name, knob, value, series] = m.rgb
                say(f"{sc.name} {knob}={value}{' ' + series if series else ''}: {row['time_ms']:.1f} ms, "
                    f"RMSE {row['rmse']:.5f}, PSNR {row['psnr']:.2f} dB")
    return study.rows


# --------------------------------------------------------------------------
# analysis (plain Python: no matplotlib)


def pick(rows, scene: str, knob: str, value, series: str = "") -> dict | None:
    for r in rows:
        if r["scene"] == scene and r["knob"] == knob and r["value"] == str(value) and r["series"] == series:
            return r
    return None


def pareto_points(rows, scene: str) -> list[dict]:
    """The rows of a scene that share its one reference, each setting once."""
    seen, out = set(), []
    for r in rows:
        if r["scene"] == scene and r["knob"] in PARETO_KNOBS and r["rmse"] > 0 and r["settings"] not in seen:
            seen.add(r["settings"])
            out.append(r)
    return out


def pareto_front(points: list[dict]) -> list[dict]:
    """The rows no other row beats in both time and RMSE, fastest first."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p["time_ms"], p["rmse"])):
        if p["rmse"] < best:
            front.append(p)
            best = p["rmse"]
    return front


def _pct(a: float, b: float) -> float:
    """How much more a is than b, in percent."""
    return 100.0 * (a / b - 1.0)


def _costs(t: float, t_ref: float) -> str:
    d = _pct(t, t_ref)
    return f"costs {d:.0f}% more time than" if d >= 0 else f"takes {-d:.0f}% less time than"


def _removed(err: float, base_err: float) -> float:
    """Percent of base_err that err removes."""
    return 100.0 * (1.0 - err / base_err)


def reading(rows: list[dict], settings: dict) -> list[str]:
    """Short findings computed from the rows (one bullet each)."""
    out = []
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    for name in scenes:
        sc = SCENES.get(name)
        lv = sc.levels_quick if settings.get("quick") else sc.levels if sc else ()
        low = 2 if 2 in lv else (lv[1] if len(lv) > 1 else None)
        base = sc.base_level if sc else None
        for level in dict.fromkeys(x for x in (low, base) if x is not None):
            g, p, f = (pick(rows, name, "tessellation", level, m) for m in ("gouraud", "phong", "flat"))
            if g and p:
                out.append(
                    f"**{name}, {sc.level_name} {level}**: Phong shading {_costs(p['time_ms'], g['time_ms'])} "
                    f"Gouraud ({p['time_ms']:.1f} vs {g['time_ms']:.1f} ms) and removes "
                    f"{_removed(p['rmse'], g['rmse']):.0f}% of its RMSE ({g['rmse']:.4f} -> {p['rmse']:.4f}); "
                    + (f"flat shading's RMSE is {f['rmse']:.4f} at {f['time_ms']:.1f} ms." if f else ""))
        tess = sorted((r for r in rows if r["scene"] == name and r["knob"] == "tessellation" and r["series"] == "phong"),
                      key=lambda r: int(r["value"]))
        if len(tess) >= 2:
            best = min(r["rmse"] for r in tess)
            knee = next(r for r in tess if r["rmse"] <= 1.1 * best)
            fin = tess[-1]
            pack = fin.get("stages_ms", {}).get("pack")
            txt = (f"**{name}, tessellation** (Phong shading): RMSE falls from {tess[0]['rmse']:.4f} at level "
                   f"{tess[0]['value']} to {fin['rmse']:.4f} at level {fin['value']}; it is within 10% of its "
                   f"minimum from level {knee['value']} on ({knee['time_ms']:.1f} ms), while the finest level costs "
                   f"{fin['time_ms']:.1f} ms ({fin['time_ms'] / knee['time_ms']:.1f}x"
                   + (f", {pack:.1f} ms of it building and packing the mesh" if pack is not None else "") + ")")
            rc, s4 = pick(rows, name, "visibility", "raycast"), pick(rows, name, "supersampling", 4)
            if sc and sc.analytic and rc:
                txt += (f". The ray cast at one sample (exact geometry) has RMSE {rc['rmse']:.4f}: the floor that "
                        f"aliasing leaves, which no tessellation lowers")
            elif s4:
                txt += (f". What is left is mostly aliasing: 4x4 supersampling at the base level reaches "
                        f"{s4['rmse']:.4f}")
            out.append(txt + ".")
        ss = [pick(rows, name, "supersampling", s) for s in SAMPLES]
        cov = [pick(rows, name, "coverage", c) for c in COVERAGES]
        if ss[0] and ss[2]:
            s1, s4 = ss[0], ss[2]
            txt = (f"**{name}, anti-aliasing**: 4x4 supersampling removes {_removed(s4['rmse'], s1['rmse']):.0f}% of the "
                   f"RMSE of one sample per pixel ({s1['rmse']:.4f} -> {s4['rmse']:.4f}) for "
                   f"{s4['time_ms'] / s1['time_ms']:.1f}x the time")
            if ss[3]:
                txt += f"; 8x8 reaches {ss[3]['rmse']:.4f} at {ss[3]['time_ms'] / s1['time_ms']:.1f}x"
            if cov[0] and all(cov):
                c1 = cov[0]
                txt += (". A-buffer coverage masks (shaded once per fragment) take the A-buffer's one-sample RMSE "
                        f"{c1['rmse']:.4f} ({c1['time_ms']:.1f} ms) to " + ", ".join(
                            f"{r['rmse']:.4f} at {c}x{c} ({r['time_ms'] / c1['time_ms']:.1f}x its time)"
                            for c, r in zip(COVERAGES[1:], cov[1:])))
                best_cov = min(cov[1:], key=lambda r: r["rmse"])
                txt += f" (4x4 supersampling: {s4['rmse']:.4f} at {s4['time_ms']:.1f} ms)"
                if _removed(best_cov["rmse"], c1["rmse"]) < 0.5 * _removed(s4["rmse"], s1["rmse"]):
                    txt += (f": far less than supersampling removes (at {best_cov['value']}x{best_cov['value']}: PSNR "
                            f"{c1['psnr']:.1f} -> {best_cov['psnr']:.1f} dB, max error {c1['max_error']:.3f} -> "
                            f"{best_cov['max_error']:.3f}). The silhouettes are smoothed, but new errors appear where "
                            f"two surfaces lie close together (see the coverage error image). Each fragment is ordered by one depth (its pixel centre's, clamped to the "
                            f"triangle), so there a farther fragment can be composited over a nearer one on some "
                            f"samples -- a likely cause, not yet isolated")
                drops = [(c, r["dropped_fragments"]) for c, r in zip(COVERAGES, cov) if r.get("dropped_fragments")]
                if drops:
                    txt += ("; the 8-layer fragment lists overflowed, dropping " +
                            ", ".join(f"{d} fragments at {c}x{c}" for c, d in drops) + " (reported by the A-buffer)")
            out.append(txt + ".")
        vis = {v: pick(rows, name, "visibility", v) for v in VISIBILITIES}
        if all(vis.values()):
            z, s, a, rc = vis["zbuffer"], vis["scanline"], vis["abuffer"], vis["raycast"]
            same = "the same error" if abs(z["rmse"] - s["rmse"]) <= 1e-12 * max(z["rmse"], 1e-300) else \
                f"RMSE {s['rmse']:.5f} vs {z['rmse']:.5f}"
            txt = (f"**{name}, visibility**: scanline and z-buffer give {same} ({s['time_ms']:.1f} vs "
                   f"{z['time_ms']:.1f} ms); the A-buffer (one coverage sample) costs {a['time_ms']:.1f} ms for RMSE "
                   f"{a['rmse']:.4f}; the ray cast costs {rc['time_ms']:.1f} ms "
                   f"({rc['time_ms'] / z['time_ms']:.1f}x the z-buffer) for RMSE {rc['rmse']:.4f}")
            if sc and sc.analytic:
                txt += (" -- exact geometry and normals, so what it leaves is aliasing alone, against "
                        f"{z['rmse']:.4f} for the z-buffer at {sc.level_name} {sc.base_level}")
            else:
                txt += f" (brute-force triangles, timed once) -- the same tessellated surface as the z-buffer's"
            out.append(txt + ".")
        p64, p32 = pick(rows, name, "precision", "float64"), pick(rows, name, "precision", "float32")
        if p64 and p32:
            d = p32["rmse"] - p64["rmse"]
            txt = (f"**{name}, precision**: float32 shading changes the RMSE against the reference by {d:+.2e} "
                   f"({p64['rmse']:.6f} -> {p32['rmse']:.6f}) and the PSNR by {p32['psnr'] - p64['psnr']:+.3f} dB")
            if "vs_float64_max" in p32:
                txt += (f"; against the float64-shaded image its largest difference is {p32['vs_float64_max']:.1e} "
                        f"(relative {p32['vs_float64_rel']:.1e}), and {100 * p32['vs_float64_8bit']:.3f}% of pixels "
                        "change their 8-bit sRGB value (by one step)")
            txt += (f". It takes {p32['time_ms']:.1f} ms against {p64['time_ms']:.1f} ms here (each setting timed on "
                    "its own; docs/performance.md, \"Float32 shading\", times the two alternating, at 1080p).")
            out.append(txt)
        mods = {m: pick(rows, name, "model", m) for m in MODELS}
        if all(mods.values()):
            fastest = min(mods.values(), key=lambda r: r["time_ms"])
            slowest = max(mods.values(), key=lambda r: r["time_ms"])
            worst = max(mods.values(), key=lambda r: r["rmse"])
            bestm = min(mods.values(), key=lambda r: r["rmse"])
            out.append(
                f"**{name}, reflection model** (each against its own reference): times range from "
                f"{fastest['time_ms']:.1f} ms ({fastest['value']}) to {slowest['time_ms']:.1f} ms ({slowest['value']}); "
                f"RMSE from {bestm['rmse']:.4f} ({bestm['value']}) to {worst['rmse']:.4f} ({worst['value']}), PSNR "
                f"from {min(r['psnr'] for r in mods.values()):.1f} to {max(r['psnr'] for r in mods.values()):.1f} dB. "
                f"The error follows the look: brighter, sharper highlights (the normalized lobes exceed 1) weigh "
                f"heavily in the linear RMSE, while the 8-bit encoding behind the PSNR clips them.")
        nb, npy = pick(rows, name, "backend", "numba"), pick(rows, name, "backend", "numpy")
        if nb and npy:
            same = abs(nb["rmse"] - npy["rmse"]) <= 1e-9 * max(nb["rmse"], 1e-300)
            out.append(
                f"**{name}, backend**: NumPy takes {npy['time_ms']:.1f} ms, Numba {nb['time_ms']:.1f} ms "
                f"({npy['time_ms'] / nb['time_ms']:.1f}x faster), " +
                ("with the same error." if same else f"RMSE {npy['rmse']:.6f} vs {nb['rmse']:.6f}."))
        ref = pick(rows, name, "reference", "self")
        if ref:
            out.append(f"**{name}, the reference itself** renders again to error {ref['rmse']:.1e} in "
                       f"{ref['time_ms'] / 1e3:.1f} s (timed once): {ref['settings']}.")
        front = pareto_front(pareto_points(rows, name))
        if front:
            out.append(f"**{name}, Pareto front** (fastest first): " + "; ".join(
                f"{_short(r)} ({r['time_ms']:.1f} ms, RMSE {r['rmse']:.4f})" for r in front) + ".")
    return out


def _threads_text(threads: dict | None) -> str:
    import numba

    n = numba.get_num_threads()
    txt = f"the study ran on {n} Numba thread{'s' if n > 1 else ''} (`--threads`)"
    if threads and len(threads) > 1:
        (one, t1), (many, tn) = sorted(threads.items())[0], sorted(threads.items())[-1]
        txt += (f". Measured side by side before the study (spheres base setting): {t1:.1f} ms on 1 thread, "
                f"{tn:.1f} ms on {many}. This machine's cores are shared with other work and a parallel region "
                f"waits for its slowest thread, so times on all threads depend on that other work (during "
                f"development the same setting took several times longer on 2 threads than on 1); one thread "
                f"measures the work itself")
    return txt + "."


def _short(r: dict) -> str:
    if r.get("base"):
        return "base setting"
    if r["knob"] == "shading":
        return f"{r['value']} shading"
    if r["knob"] == "tessellation":
        return f"{r['series']} at level {r['value']}"
    if r["knob"] == "supersampling":
        return f"{r['value']}x{r['value']} samples"
    if r["knob"] == "coverage":
        return f"A-buffer coverage {r['value']}x{r['value']}"
    return f"{r['knob']} {r['value']}"


# --------------------------------------------------------------------------
# outputs


def _fmt(x, spec):
    if x is None:
        return ""
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return format(x, spec)


def write_csv(rows: list[dict], path: Path) -> None:
    import csv

    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([r["knob"], r["value"], r["scene"], _fmt(r["time_ms"], ".3f"), _fmt(r["rmse"], ".6g"),
                        _fmt(r["max_error"], ".6g"), _fmt(r["psnr"], ".3f"), r["series"], _fmt(r["compile_ms"], ".1f"),
                        r["runs"], "" if r.get("dropped_fragments") is None else r["dropped_fragments"],
                        _fmt(r.get("time_spread"), ".3f"), r["settings"]])


def write_png(path: Path, rgb_linear: np.ndarray) -> None:
    """The linear image as the renderer would save it (sRGB, clamped)."""
    from rasterizer.image.encode import to_display
    from rasterizer.image.png import encode_png
    from rasterizer.image.quantize import to_uint8
    from rasterizer.scene.schema import OutputSettings

    path.write_bytes(encode_png(to_uint8(to_display(rgb_linear, OutputSettings()))))


def write_error_png(path: Path, rgb: np.ndarray, reference: np.ndarray, gain: float = 10.0) -> None:
    """|rgb - reference| x gain per channel, linear, clipped to [0, 1], no gamma (black = exact)."""
    from rasterizer.image.png import encode_png

    e = np.clip(np.abs(rgb - reference) * gain, 0.0, 1.0)
    path.write_bytes(encode_png(np.round(e * 255.0).astype(np.uint8)))


KNOB_TITLES = {
    "shading": "shading mode", "tessellation": "tessellation level (one line per shading mode)",
    "supersampling": "supersampling per axis", "coverage": "A-buffer coverage samples per axis",
    "visibility": "visibility path", "precision": "shading precision", "model": "reflection model (own reference)",
    "backend": "backend",
}
MARKERS = {"shading": "o", "tessellation": ".", "supersampling": "s", "coverage": "D", "visibility": "^",
           "precision": "x", "backend": "v"}


def _log_axes(ax) -> None:
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    for axis, scale in ((ax.xaxis, ax.set_xscale), (ax.yaxis, ax.set_yscale)):
        scale("log")
        axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FormatStrFormatter("%g"))
        axis.set_minor_formatter(NullFormatter())


def plot(rows: list[dict], img_dir: Path, settings: dict) -> list[Path]:
    """The Pareto plot and one plot per knob (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img_dir.mkdir(parents=True, exist_ok=True)
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    written = []

    fig, axes = plt.subplots(1, len(scenes), figsize=(6.2 * len(scenes), 4.8), squeeze=False)
    for ax, name in zip(axes[0], scenes):
        pts = pareto_points(rows, name)
        for knob in PARETO_KNOBS:
            ks = [r for r in pts if r["knob"] == knob]
            for series in dict.fromkeys(r["series"] for r in ks):
                ss = [r for r in ks if r["series"] == series]
                ax.scatter([r["time_ms"] for r in ss], [r["rmse"] for r in ss], marker=MARKERS[knob], s=28,
                           label=f"{knob} ({series})" if series else knob, alpha=0.75)
        front = pareto_front(pts)
        if front:
            xs, ys = [front[0]["time_ms"]], [front[0]["rmse"]]
            for p in front[1:]:
                xs += [p["time_ms"], p["time_ms"]]
                ys += [ys[-1], p["rmse"]]
            ax.plot(xs, ys, "k-", lw=1.2, label="Pareto front")
            for p in front:
                ax.annotate(_short(p), (p["time_ms"], p["rmse"]), fontsize=6, xytext=(4, 3),
                            textcoords="offset points")
        _log_axes(ax)
        ax.set_xlabel("render time, ms (median, compile excluded)")
        ax.set_ylabel("RMSE vs reference (linear RGB)")
        ax.set_title(f"{name}: error vs time")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    path = img_dir / "accuracy_pareto.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)

    for knob in KNOB_TITLES:
        ks_all = [r for r in rows if r["knob"] == knob]
        if not ks_all:
            continue
        fig, axes = plt.subplots(1, len(scenes), figsize=(5.6 * len(scenes), 4.2), squeeze=False)
        for ax, name in zip(axes[0], scenes):
            ks = [r for r in ks_all if r["scene"] == name and r["rmse"] > 0]
            for series in dict.fromkeys(r["series"] for r in ks):
                ss = [r for r in ks if r["series"] == series]
                ordered = knob in ("tessellation", "supersampling", "coverage")  # lines join ordered sweeps only
                ax.plot([r["time_ms"] for r in ss], [r["rmse"] for r in ss], "-o" if ordered else "o", ms=4,
                        label=series or None)
                for r in ss:
                    ax.annotate(r["value"], (r["time_ms"], r["rmse"]), fontsize=7, xytext=(4, 3),
                                textcoords="offset points")
            _log_axes(ax)
            ax.set_xlabel("render time, ms")
            ax.set_ylabel("RMSE vs reference")
            ax.set_title(f"{name}: {KNOB_TITLES[knob]}", fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
            if any(r["series"] for r in ks):
                ax.legend(fontsize=8)
        fig.tight_layout()
        path = img_dir / f"accuracy_{knob}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def error_images(study: Study, img_dir: Path) -> list[tuple[str, Path]]:
    """Reference images and a few |error| x 10 images: Gouraud vs Phong at a
    low tessellation, one sample vs 4x4 supersampling."""
    img_dir.mkdir(parents=True, exist_ok=True)
    out = []
    for (name, model), ref in study.references.items():
        if model == "blinn-phong":
            p = img_dir / f"accuracy_reference_{name}.png"
            write_png(p, ref)
            out.append((f"{name}: reference", p))
    quick = study.settings.get("quick")
    for name in dict.fromkeys(k[0] for k in study.images):
        sc = SCENES[name]
        ref = study.references.get((name, "blinn-phong"))
        lv = sc.levels_quick if quick else sc.levels
        low = 2 if 2 in lv else lv[0]
        for title, key, fname in (
            (f"Gouraud, level {low}", (name, "tessellation", str(low), "gouraud"), f"gouraud_level{low}"),
            (f"Phong, level {low}", (name, "tessellation", str(low), "phong"), f"phong_level{low}"),
            ("1 sample", (name, "supersampling", "1", ""), "samples1"),
            ("4x4 samples", (name, "supersampling", "4", ""), "samples4"),
            ("A-buffer coverage 4x4", (name, "coverage", "4", ""), "coverage4"),
        ):
            if key in study.images and ref is not None:
                p = img_dir / f"accuracy_error_{name}_{fname}.png"
                write_error_png(p, study.images[key], ref)
                out.append((f"{name}: {title}", p))
    return out


def table(rows: list[dict], scene: str, knob: str) -> str:
    from benchmarks.common import markdown_table

    ks = [r for r in rows if r["scene"] == scene and r["knob"] == knob]
    has_series = any(r["series"] for r in ks)
    header = (["shading"] if has_series else []) + [knob if knob != "tessellation" else "level", "time ms",
                                                    "RMSE", "max error", "PSNR dB"]
    body = []
    for r in ks:
        body.append(([r["series"]] if has_series else []) + [
            r["value"], f"{r['time_ms']:.1f}" + ("" if r["runs"] > 1 else " (1 run)"), f"{r['rmse']:.5f}",
            f"{r['max_error']:.4f}", "inf" if math.isinf(r["psnr"]) else f"{r['psnr']:.2f}"])
    return markdown_table(header, body)


def thread_check(size: tuple[int, int], repeats: int) -> dict[int, float]:
    """Render time (ms) of the spheres base setting on 1 and on all Numba
    threads, side by side: why the study runs on one thread by default."""
    import numba

    sc, before = SCENES["spheres"], numba.get_num_threads()
    out = {}
    try:
        for n in dict.fromkeys((1, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(n)
            out[n] = measure(sc.build(*size, sc.base_level), Config(level=sc.base_level), *size, repeats).time_s * 1e3
    finally:
        numba.set_num_threads(before)
    return out


def write_report(path: Path, rows: list[dict], study: Study, command: str, elapsed: float,
                 plots: list[Path], images: list[tuple[str, Path]], threads: dict | None = None) -> None:
    from benchmarks.common import machine_line

    st = study.settings
    w, h = st["size"]
    rel = lambda p: p.relative_to(path.parent).as_posix()  # noqa: E731
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    compiles = [r for r in rows if r.get("compile_ms") is not None]
    slowest_compile = max(compiles, key=lambda r: r["compile_ms"]) if compiles else None
    spreads = [r["time_spread"] for r in rows if r.get("runs", 1) > 1 and "time_spread" in r]
    lines = [
        "# Accuracy versus time",
        "",
        "What does accuracy cost? Every knob of the renderer is swept on its own, the others fixed, and each",
        "setting is placed by its render time and its error against a ground-truth image.",
        "",
        f"Measured by `{command}` on {machine_line()}, at {w}x{h} pixels; the study took "
        f"{elapsed / 60:.1f} minutes ({elapsed:.0f} s) of wall time"
        + (" (`--quick`: smaller images, fewer levels, a smaller reference -- a smoke run; the full study is "
           "`python -m benchmarks.accuracy`)." if st["quick"] else "."),
        "This file, `docs/accuracy.csv` and `docs/img/accuracy_*.png` are generated by that command; edit",
        "`benchmarks/accuracy.py`, not them.",
        "",
        "## Method",
        "",
        "- **Scenes** (built as dicts in `benchmarks/accuracy.py`): "
        + "; ".join(f"*{n}*: {SCENES[n].description}" for n in scenes if n in SCENES) + ".",
        f"- **Ground truth.** For *spheres* (analytic shapes only): the ray-cast path (`visibility=\"raycast\"`: "
        f"exact spheres and plane, exact normals, float64), supersampled {st['ref_samples']}x{st['ref_samples']} "
        "per pixel. For *teapot* (a mesh): the teapot at level "
        f"{SCENES['teapot'].ref_level_quick if st['quick'] else SCENES['teapot'].ref_level}, Phong-shaded, z-buffer, "
        f"{st['ref_samples']}x{st['ref_samples']} samples. The reflection-model rows are each measured against a "
        "reference rendered with that same model.",
        "- **Base setting** (what stays fixed while one knob moves): Phong shading, sphere subdivisions "
        f"{SCENES['spheres'].base_level} / teapot level {SCENES['teapot'].base_level}, 1 sample per pixel, "
        "z-buffer, Numba backend, the scene's Blinn-Phong material, float64.",
        f"- **Time**: `result.stats[\"time\"][\"render\"]` (the sum of the pipeline's stages, from packing the "
        f"scene -- which builds the meshes, so finer tessellation pays for its mesh -- to the box filter), the "
        f"median of {st['repeats']} runs after one warm-up run. The Numba compile (or cache load) of the first "
        "call is excluded and reported apart (`compile_ms` in the CSV; kernels compile or load from the cache "
        "once per process, so only the first setting to use a kernel shows it"
        + (f": at most {slowest_compile['compile_ms']:.0f} ms, for {slowest_compile['scene']} "
           f"{slowest_compile['knob']} = {slowest_compile['value']}" if slowest_compile else "") + "). Rows marked "
        "\"(1 run)\" were timed once: ray casting a mesh (every triangle against every ray) and the reference."
        + (f" Run-to-run spread of a setting (slowest minus fastest run, over the median; `time_spread` in the "
           f"CSV) has a median of {100 * statistics.median(spreads):.0f}% over the settings: time differences "
           f"smaller than that are noise." if spreads else ""),
        "- **Threads**: " + _threads_text(threads),
        "- **Error** (`rasterizer.image.compare.image_errors`): RMSE and maximum absolute error of linear RGB "
        "against the reference, and PSNR of the two images' 8-bit sRGB encodings. The maximum error is "
        "nearly always an edge pixel, so it moves little until edges are anti-aliased.",
        "- **Precision**: `[render] shading_precision`: float64 (the default) or float32 lighting "
        "(`rasterizer/kernels/float32.py`); geometry, coverage and depth stay int64 / float64, so only colours "
        "change.",
        "- **Knobs**: shading (flat, Gouraud, Phong); tessellation (sphere subdivisions / teapot level, swept "
        "for each shading mode); supersampling 1, 2, 4, 8 per axis (box filter); A-buffer coverage masks 1, 2, "
        "4, 8 per axis (`visibility=\"abuffer\"`: edge coverage only, one shade per fragment); visibility "
        "(scanline, z-buffer, A-buffer, ray cast); precision; reflection model (Phong, Blinn-Phong, their "
        "normalized forms, Cook-Torrance with the same colours and shininess); backend (Numba, NumPy).",
        "",
        "## Error against time",
        "",
        f"![Pareto plot]({rel(path.parent / 'img' / 'accuracy_pareto.png')})",
        "",
        "Every setting of every knob except the reflection model (whose rows have their own references); the",
        "black steps join the Pareto front: the settings no other setting beats in both time and error.",
        "",
        "## Reading",
        "",
    ]
    lines += [f"- {t}" for t in reading(rows, st)]
    lines += ["", "## Tables and plots per knob", ""]
    for knob in KNOBS:
        if not any(r["knob"] == knob for r in rows):
            continue
        lines += [f"### {knob}", ""]
        img = path.parent / "img" / f"accuracy_{knob}.png"
        if img in plots:
            lines += [f"![{knob}]({rel(img)})", ""]
        for name in scenes:
            if any(r["scene"] == name and r["knob"] == knob for r in rows):
                lines += [f"*{name}*", "", table(rows, name, knob), ""]
    if images:
        lines += ["## Images", "",
                  "The reference (sRGB), then absolute errors against it per channel, x10, in linear RGB without "
                  "gamma (black = exact, white = 0.1 or more):", ""]
        for name in scenes:
            mine = [(t.split(": ", 1)[1], p) for t, p in images if t.startswith(name + ": ")]
            if mine:
                lines += [f"*{name}*", "", "| " + " | ".join(t for t, _ in mine) + " |", "|" + "---|" * len(mine),
                          "| " + " | ".join(f"![{name} {t}]({rel(p)})" for t, p in mine) + " |", ""]
    lines += [
        "## Place your own settings on the chart",
        "",
        "`rasterizer render SCENE --reference REF.png|.npy|.pfm` prints the RMSE, max error and PSNR of a render",
        "against a reference (measured as here) and its render time (one run, compile excluded). To compare",
        "with the study's own references, export the scenes and their references (full size), then render",
        "with your settings:",
        "",
        "```sh",
        "python -m benchmarks.accuracy --export /tmp/accuracy   # spheres.toml, teapot.toml, *-reference.npy",
        "# the spheres are objects[1..3]; the base setting has subdivisions 4, 1 sample, Phong shading",
        "rasterizer render /tmp/accuracy/spheres.toml -o /tmp/mine.png --shading gouraud --samples 2 \\",
        "    -D 'objects[1].subdivisions=5' -D 'objects[2].subdivisions=5' -D 'objects[3].subdivisions=5' \\",
        "    --reference /tmp/accuracy/spheres-reference.npy",
        "rasterizer render /tmp/accuracy/teapot.toml -o /tmp/mine.png -D 'objects[0].level=12' \\",
        "    --reference /tmp/accuracy/teapot-reference.npy",
        "```",
        "",
        "It prints `reference REF: RMSE r, max error m, PSNR p dB, render t s`:",
        "read RMSE and time against the plot above (`--export --quick` writes the smaller quick-mode images;",
        "prefix `NUMBA_NUM_THREADS=1` to time on one thread, as the study does).",
        "",
        "For a scene of your own, make the reference with the ray cast (analytic spheres, cubes and planes) or",
        "the finest tessellation, supersampled: `rasterizer render my.toml -o ref.npy --visibility raycast",
        "--samples 8`.",
        "",
    ]
    path.write_text("\n".join(lines))


# --------------------------------------------------------------------------
# export (scenes as TOML, references as .npy)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def to_toml(d: dict) -> str:
    """A study scene dict as TOML (tables, arrays of tables, inline values)."""
    out = []
    for key, value in d.items():
        if isinstance(value, list) and value and all(isinstance(x, dict) for x in value):
            for item in value:
                out.append(f"[[{key}]]")
                out += [f"{k} = {_toml_value(x)}" for k, x in item.items()]
                out.append("")
        elif isinstance(value, dict) and key == "materials":
            for name, mat in value.items():
                out.append(f"[materials.{name}]")
                out += [f"{k} = {_toml_value(x)}" for k, x in mat.items()]
                out.append("")
        elif isinstance(value, dict):
            out.append(f"[{key}]")
            out += [f"{k} = {_toml_value(x)}" for k, x in value.items()]
            out.append("")
        else:
            out.insert(0, f"{key} = {_toml_value(value)}")
    return "\n".join(out)


def export(directory: Path, quick: bool) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    width, height = QUICK_SIZE if quick else FULL_SIZE
    ref_samples = QUICK_REF_SAMPLES if quick else FULL_REF_SAMPLES
    for sc in SCENES.values():
        d = sc.build(width, height, sc.base_level)
        (directory / f"{sc.name}.toml").write_text(
            f"# benchmarks.accuracy study scene '{sc.name}' (base setting): {sc.description}\n" + to_toml(d))
        cfg, level = _reference_config(sc, "blinn-phong", quick, ref_samples)
        rgb = _render(sc.build(width, height, level), cfg, width, height).rgb
        np.save(directory / f"{sc.name}-reference.npy", rgb)
        print(f"wrote {directory / sc.name}.toml and {sc.name}-reference.npy ({cfg.label(sc)})", flush=True)


# --------------------------------------------------------------------------


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help=f"{QUICK_SIZE[0]}x{QUICK_SIZE[1]}, fewer levels, "
                                                         f"{QUICK_REPEATS} runs (a smoke run, under two minutes)")
    ap.add_argument("--docs", type=Path, default=DOCS, help="where accuracy.md, accuracy.csv and img/ go")
    ap.add_argument("--scenes", nargs="+", choices=list(SCENES), help="only these scenes")
    ap.add_argument("--knobs", nargs="+", choices=list(KNOBS), help="only these knobs")
    ap.add_argument("--threads", type=int, default=1,
                    help="Numba threads (default 1: on a shared machine, parallel regions wait for busy cores)")
    ap.add_argument("--export", type=Path, metavar="DIR",
                    help="write the study scenes (TOML) and their references (.npy) to DIR, and exit")
    args = ap.parse_args(argv)
    import numba

    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    if args.export:
        export(args.export, args.quick)
        return
    t0 = time.perf_counter()
    size = QUICK_SIZE if args.quick else FULL_SIZE
    threads = thread_check(size, QUICK_REPEATS if args.quick else FULL_REPEATS)
    print(f"render ms by Numba threads: {threads}", flush=True)
    study = Study()
    run_study(args.scenes, args.knobs, quick=args.quick, keep_images=True,
              progress=lambda m: print(m, flush=True), study=study)
    rows = study.rows
    docs = args.docs
    img_dir = docs / "img"
    img_dir.mkdir(parents=True, exist_ok=True)
    write_csv(rows, docs / "accuracy.csv")
    images = error_images(study, img_dir)
    try:
        plots = plot(rows, img_dir, study.settings)
    except ImportError:
        print("matplotlib is missing (pip install matplotlib, or '.[bench]'): no plots", flush=True)
        plots = []
    elapsed = time.perf_counter() - t0
    command = "python -m benchmarks.accuracy" + (" --quick" if args.quick else "") + \
        (f" --threads {args.threads}" if args.threads != 1 else "")
    write_report(docs / "accuracy.md", rows, study, command, elapsed, plots, images, threads)
    print(f"wrote {docs / 'accuracy.md'}, {docs / 'accuracy.csv'} and {len(plots) + len(images)} images "
          f"in {elapsed:.0f} s", flush=True)


if __name__ == "__main__":
    main()
