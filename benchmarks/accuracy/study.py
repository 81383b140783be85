"""The accuracy study's measurements: the study scenes and their ground
truths, the settings each knob sweeps, and `run_study`, which renders every
setting and measures its time and its error against the truth; `export`
writes the study scenes (TOML, with tomli-w) and their references (.npy).

Rows are plain dicts (the CSV_COLUMNS keys and a few more); the analysis
(`benchmarks.accuracy.analysis`) and the report (`benchmarks.accuracy.report`)
read them. Nothing here imports matplotlib.
"""

from __future__ import annotations

import dataclasses
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

#: 720p: a render takes tens of milliseconds, so the differences the study
#: reads are larger than the machine's run-to-run noise (at 256x192 a render
#: took 1-4 ms and the spread was about 20%).
FULL_SIZE = (1280, 720)
QUICK_SIZE = (96, 72)
#: Timed runs per setting after the warm-up: at least this many, then more
#: until MIN_TIMED_S of timed renders have run (at most MAX_REPEATS).
FULL_REPEATS = 7
QUICK_REPEATS = 5
MIN_TIMED_S = 1.0
MAX_REPEATS = 31
#: Reference supersampling per axis: above every swept sample count, so no
#: swept setting samples the same points as its reference. 6x6 at 720p is
#: 33M rays for the ray-cast reference (memory, not time, is what bounds it).
FULL_REF_SAMPLES = 6
QUICK_REF_SAMPLES = 8

SHADINGS = ("flat", "gouraud", "phong")
SAMPLES = (1, 2, 4, 8)
COVERAGES = (1, 2, 4, 8)
VISIBILITIES = ("scanline", "zbuffer", "abuffer", "raycast")
MODELS = ("phong", "blinn-phong", "phong-normalized", "blinn-phong-normalized", "cook-torrance")
BACKENDS = ("numba", "numpy")
PRECISIONS = ("float64", "float32")  # [render] shading_precision
#: Hard shadows (issue 19): the light casts shadows and the truth is the ray cast's shadow rays
#: (`visibility.raycast.light_reaches`), so these knobs run on the analytic scenes only. "off" is
#: the unshadowed base render against the shadowed truth: what leaving shadows out costs in error.
SHADOW_MAPS = ("off", 128, 256, 512, 1024, 2048)  # [render] shadow_map_size (a point light: a cube map, 6 of them)
SHADOW_MAPS_QUICK = ("off", 32, 64, 128, 256)
SHADOW_PCF = (0, 1, 2, 3)  # [render] shadow_pcf, at the base map size
SHADOW_BASE_MAP = 1024  # the default [render] shadow_map_size
SHADOW_BASE_MAP_QUICK = 128  # a quick image is about 100 pixels wide
#: Texture filtering (issue 18): `[materials.x] texture_filter` on the textured scene (checker) only,
#: against its supersampled reference.
TEXTURE_FILTERS = ("nearest", "bilinear", "trilinear")
KNOBS = ("shading", "tessellation", "supersampling", "coverage", "visibility", "precision", "model", "backend",
         "shadow_map", "pcf", "texture_filter", "reference")
#: Area-light samples (issue 19, item 2): the analytic scenes' point light becomes a rectangular
#: area light at its place (`with_area_light`) casting soft shadows, N samples (each its own 512^2
#: map); the truth is the ray cast with AREA_REF_SAMPLES samples and one shadow ray per sample.
AREA_SAMPLES = (1, 4, 16, 64)
AREA_SAMPLES_QUICK = (1, 4, 16)
AREA_REF_SAMPLES = 256
AREA_LIGHT_SIZE = (1.5, 1.5)
KNOBS = KNOBS[:-1] + ("area_samples",) + KNOBS[-1:]  # before "reference"
#: Knobs whose rows are measured against the shadowed truth (their own reference).
SHADOW_KNOBS = ("shadow_map", "pcf")
#: Knobs whose rows share one reference per scene and so enter the Pareto front.
PARETO_KNOBS = ("shading", "tessellation", "supersampling", "coverage", "visibility", "precision", "backend",
                "texture_filter")
CSV_COLUMNS = ("knob", "value", "scene", "time_ms", "rmse", "max_error", "psnr", "series", "compile_ms", "runs",
               "dropped_fragments", "time_spread", "time_iqr_ms", "settings")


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


def checker_scene(width: int, height: int, level: int = 0, model: str = "blinn-phong") -> dict:
    """scenes/textured_plane.toml's checker receding to the horizon (`level`
    unused: one quad), its map filtered as `Config.texture_filter` says."""
    checker = Path(__file__).resolve().parents[2] / "scenes" / "checker.png"
    return {
        "render": {"width": width, "height": height, "background": [0.55, 0.7, 0.9]},
        "camera": {"position": [0.0, 1.6, 6.0], "look_at": [0.0, 0.6, -20.0], "fov": 50, "near": 0.5,
                   "far": 300.0},
        "ambient": {"color": [0.25, 0.25, 0.25]},
        "lights": [{"type": "directional", "direction": [0.3, -1.0, -0.5], "color": [0.9, 0.88, 0.8]}],
        "materials": {"checker": {"model": model, "diffuse": [1, 1, 1], "ambient": [1, 1, 1],
                                  "diffuse_map": str(checker)}},
        "objects": [{"name": "ground", "material": "checker", "mesh": {
            "positions": [[-50, 0, 50], [50, 0, 50], [50, 0, -200], [-50, 0, -200]], "faces": [[0, 1, 2, 3]],
            "uvs": [[0, 0], [25, 0], [25, 62.5], [0, 62.5]]}}],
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
    # The knobs measured on this scene (() for all); a textured scene's truth is supersampled.
    knobs: tuple[str, ...] = ()
    textured: bool = False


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
    "checker": StudyScene(
        "checker", checker_scene, False, "(one quad) level", 0, (0,), (0,),
        description="a checker texture (scenes/checker.png) on a plane receding to the horizon, one "
                    "directional light; truth: the same, supersampled (each sample trilinear-filtered over its "
                    "own footprint)",
        knobs=("supersampling", "texture_filter", "reference"), textured=True),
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
    shadows: bool = False  # the scene's lights cast shadows ([render] shadows)
    shadow_map: int = SHADOW_BASE_MAP
    pcf: int = 0
    area_samples: int = 0  # > 0: the point light becomes an area light of this many samples
    texture_filter: str = "trilinear"  # every diffuse map's [materials.x] texture_filter

    def label(self, sc: StudyScene) -> str:
        s = f"shading={self.shading} {sc.level_name.split()[-1]}={self.level} samples={self.samples} " \
            f"visibility={self.visibility}"
        if self.visibility == "abuffer":
            s += f" coverage={self.coverage}"
        s += f" backend={self.backend} model={self.model} precision={self.precision}"
        if self.shadows:
            s += " shadows=ray" if self.visibility == "raycast" else f" shadows=map{self.shadow_map} pcf={self.pcf}"
        if self.area_samples:
            from rasterizer.scene.area_lights import AREA_SHADOW_MAP_SIZE

            s += f" area_samples={self.area_samples} area_maps={AREA_SHADOW_MAP_SIZE}"
        if sc.textured:
            s += f" texture_filter={self.texture_filter}"
        return s


@dataclass
class Measured:
    rgb: np.ndarray
    time_s: float
    compile_s: float | None
    runs: int
    dropped: int | None = None  # A-buffer fragments dropped by full lists (layers)
    spread: float = 0.0  # interquartile range / median of the timed runs
    iqr_s: float = 0.0  # interquartile range of the timed runs, seconds
    stages: dict = field(default_factory=dict)  # per-stage median seconds of the timed runs


@dataclass
class Study:
    """Everything one `run_study` call measured: the rows, and (when asked)
    the images behind them, keyed by (scene, knob, value, series)."""
    rows: list[dict] = field(default_factory=list)
    images: dict = field(default_factory=dict)
    references: dict = field(default_factory=dict)  # (scene, model) -> rgb
    settings: dict = field(default_factory=dict)


def with_shadows(scene_dict: dict, cfg: Config) -> dict:
    """The scene dict with its lights casting shadows at `cfg`'s map size and
    PCF radius (unchanged when `cfg.shadows` is off)."""
    if any("diffuse_map" in m for m in scene_dict.get("materials", {}).values()):
        scene_dict = {**scene_dict, "materials": {
            n: {**m, "texture_filter": cfg.texture_filter} if "diffuse_map" in m else m
            for n, m in scene_dict["materials"].items()}}
    if not cfg.shadows:
        return scene_dict
    return with_area_light({**scene_dict, "render": {**scene_dict["render"], "shadows": True,
                                                     "shadow_map_size": cfg.shadow_map, "shadow_pcf": cfg.pcf}}, cfg)


def with_area_light(scene_dict: dict, cfg: Config) -> dict:
    """With `cfg.area_samples`, the scene's point lights as AREA_LIGHT_SIZE rectangles at their
    places, facing the scene's origin, `cfg.area_samples` samples each, lighting about as they did
    (radiance times area = the point's colour, the point's attenuation; the emitter's cosine is
    about 1 toward the objects); else the scene unchanged."""
    if not cfg.area_samples:
        return scene_dict
    w, h = AREA_LIGHT_SIZE
    lights = []
    for light in scene_dict["lights"]:
        if light.get("type") == "point":
            light = {"type": "area", "position": light["position"], "normal": [-x for x in light["position"]],
                     "size": [w, h], "color": light.get("color", [1.0, 1.0, 1.0]),
                     "intensity": light.get("intensity", 1.0) / (w * h), "samples": cfg.area_samples,
                     "attenuation": light.get("attenuation", [1.0, 0.0, 0.0])}
        lights.append(light)
    return {**scene_dict, "lights": lights}


def _render(scene_dict: dict, cfg: Config, width: int, height: int):
    import rasterizer as rz

    # The study's own scenes are trusted: the checker's texture lies in scenes/, wherever this runs from.
    scene = rz.scene_from_dict(with_shadows(scene_dict, cfg), source="benchmarks.accuracy", allow_outside=True)
    kw = dict(visibility=cfg.visibility, shading=cfg.shading, samples=cfg.samples, backend=cfg.backend,
              width=width, height=height, shading_precision=cfg.precision)  # width/height with samples: overrides are validated together
    if cfg.visibility == "abuffer":
        kw["coverage"] = cfg.coverage
    return rz.render(scene, **kw)


def measure(scene_dict: dict, cfg: Config, width: int, height: int, repeats: int, warmup: bool = True,
            min_timed_s: float = 0.0) -> Measured:
    """`measure_together` of one setting."""
    return measure_together([(scene_dict, cfg)], width, height, repeats, warmup, min_timed_s)[0]


def measure_together(jobs: list[tuple[dict, Config]], width: int, height: int, repeats: int, warmup: bool = True,
                     min_timed_s: float = 0.0) -> list[Measured]:
    """Time settings that are compared with each other, interleaved.

    One warm-up render each (its compile time and image kept), then rounds
    that render every setting once, until each has `repeats` runs and
    `min_timed_s` of timed renders (at most MAX_REPEATS). Interleaving puts
    the machine's slow drifts (other work on shared cores, over minutes) on
    all the compared settings alike, where timing one setting after another
    would put them on whichever ran at the time; what is left is each
    setting's interquartile range. The time of a setting is the median of
    its runs' stats["time"]["render"]."""
    first = [_render(d, cfg, width, height) for d, cfg in jobs]
    runs: list[list[dict]] = [[r.stats["time"]] if not warmup else [] for r in first]

    def wanted(k: int) -> bool:
        done = runs[k]
        return len(done) < repeats or (sum(t["render"] for t in done) < min_timed_s and len(done) < MAX_REPEATS)

    while any(wanted(k) for k in range(len(jobs))):
        for k, (d, cfg) in enumerate(jobs):
            if wanted(k):
                runs[k].append(_render(d, cfg, width, height).stats["time"])
    out = []
    for r, timed in zip(first, runs):
        times = [t["render"] for t in timed]
        med = statistics.median(times)
        iqr = _iqr(times)
        stages = {k: statistics.median(t.get(k, 0.0) for t in timed) for k in timed[0] if k not in ("render", "compile")}
        out.append(Measured(r.rgb, med, r.stats["time"].get("compile"), len(times), r.stats.get("dropped_fragments"),
                            iqr / med if med > 0 else 0.0, iqr, stages))
    return out


def _iqr(times: list[float]) -> float:
    """Interquartile range (0 for fewer than 2 runs): the spread of the middle
    half, which one run slowed by other work on the machine does not move."""
    if len(times) < 2:
        return 0.0
    q = statistics.quantiles(times, n=4, method="inclusive")
    return q[2] - q[0]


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
        ref = QUICK_REF_SAMPLES if quick else FULL_REF_SAMPLES
        return [(str(s), "", r(base, samples=s)) for s in SAMPLES if quick or s < ref]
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
    if knob == "shadow_map":
        if not sc.analytic:
            return []  # the truth for shadows is the ray cast: analytic scenes only
        return [(str(m), "", base if m == "off" else r(base, shadows=True, shadow_map=m))
                for m in (SHADOW_MAPS_QUICK if quick else SHADOW_MAPS)]
    if knob == "pcf":
        if not sc.analytic:
            return []
        size = SHADOW_BASE_MAP_QUICK if quick else SHADOW_BASE_MAP
        return [(str(k), "", r(base, shadows=True, shadow_map=size, pcf=k)) for k in SHADOW_PCF]
    if knob == "texture_filter":
        if not sc.textured:
            return []
        return [(f, "", r(base, texture_filter=f)) for f in TEXTURE_FILTERS]
    if knob == "area_samples":
        if not sc.analytic:
            return []  # the truth is the ray cast's shadow rays: analytic scenes only
        return [(str(n), "", r(base, shadows=True, area_samples=n))
                for n in (AREA_SAMPLES_QUICK if quick else AREA_SAMPLES)]
    if knob == "reference":
        return [("self", "", None)]
    raise ValueError(f"unknown knob '{knob}'; use one of {', '.join(KNOBS)}")


def _reference_config(sc: StudyScene, model: str, quick: bool, ref_samples: int,
                      shadows: bool = False, area_samples: int = 0) -> tuple[Config, int]:
    if sc.analytic:
        return Config(shading="phong", level=sc.base_level, samples=ref_samples, visibility="raycast",
                      model=model, shadows=shadows, area_samples=area_samples), sc.base_level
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
        images: dict[Config, Measured] = {}

        def reference(model: str, shadows: bool = False, area_samples: int = 0) -> np.ndarray:
            # The shadowed truth (ray-cast shadow rays) is its own reference, keyed "MODEL+shadows"
            # ("MODEL+shadows+areaN" under an area light of N samples).
            key = model + ("+shadows" if shadows else "") + (f"+area{area_samples}" if area_samples else "")
            if key not in refs:
                cfg, level = _reference_config(sc, model, quick, ref_samples, shadows, area_samples)
                t0 = time.perf_counter()
                refs[key] = _render(sc.build(width, height, level, model), cfg, width, height).rgb
                say(f"{sc.name}: reference ({key}) {time.perf_counter() - t0:.1f} s")
                study.references[sc.name, key] = refs[key]
            return refs[key]

        for knob in knobs:
            if sc.knobs and knob not in sc.knobs:
                continue
            settings = knob_settings(sc, knob, base, quick)
            # The settings a knob compares are timed together, interleaved; ray casting a mesh is
            # brute force (every triangle against every ray): seconds per frame, so it is timed once,
            # on its own, without a warm-up (no compile).
            timed: dict[Config, Measured] = {}
            if knob != "reference":
                slow = {cfg for _, _, cfg in settings if cfg.visibility == "raycast" and not sc.analytic}
                together = list(dict.fromkeys(cfg for _, _, cfg in settings if cfg not in slow))
                measured = measure_together([(sc.build(width, height, c.level, c.model), c) for c in together],
                                            width, height, repeats, min_timed_s=0.0 if quick else MIN_TIMED_S)
                timed.update(zip(together, measured))
                for cfg in slow:
                    timed[cfg] = measure(sc.build(width, height, cfg.level, cfg.model), cfg, width, height, 1,
                                         warmup=False)
                for cfg, m in timed.items():
                    images.setdefault(cfg, m)  # the first measurement's image stands for the setting
            for value, series, cfg in settings:
                if knob == "reference":
                    # The reference rendered once more (timed once): the truth's own cost, and error 0.
                    rcfg, level = _reference_config(sc, base.model, quick, ref_samples)
                    truth = reference(base.model)
                    m = measure(sc.build(width, height, level, base.model), rcfg, width, height, 1, warmup=False)
                    cfg = rcfg
                else:
                    area = AREA_REF_SAMPLES if knob == "area_samples" else 0
                    truth = reference(cfg.model, knob in SHADOW_KNOBS or area > 0, area)
                    m = timed[cfg]
                from rasterizer.image.compare import image_errors

                err = image_errors(m.rgb, truth)
                row = {
                    "knob": knob, "value": value, "scene": sc.name, "time_ms": m.time_s * 1e3,
                    "rmse": err["rmse"], "max_error": err["max_error"], "psnr": err["psnr"], "series": series,
                    "compile_ms": None if m.compile_s is None else m.compile_s * 1e3, "runs": m.runs,
                    "settings": cfg.label(sc), "dropped_fragments": m.dropped, "time_spread": m.spread,
                    "time_iqr_ms": m.iqr_s * 1e3,
                    "stages_ms": {k: v * 1e3 for k, v in m.stages.items()},
                    "base": cfg == base,
                }
                if knob == "precision":
                    # Against the float64 render of the same setting: what float32 lighting itself changes.
                    m64 = images.get(dataclasses.replace(cfg, precision="float64"))
                    if m64 is not None:
                        row.update(_precision_change(m.rgb, m64.rgb))
                study.rows.append(row)
                if keep_images:
                    study.images[sc.name, knob, value, series] = m.rgb
                say(f"{sc.name} {knob}={value}{' ' + series if series else ''}: {row['time_ms']:.1f} ms, "
                    f"RMSE {row['rmse']:.5f}, PSNR {row['psnr']:.2f} dB")
    return study.rows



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


# --------------------------------------------------------------------------
# export (scenes as TOML, references as .npy)


def export(directory: Path, quick: bool) -> None:
    """Write each study scene at its base setting as DIR/NAME.toml and its
    reference image (linear RGB, float64) as DIR/NAME-reference.npy."""
    import tomli_w

    directory.mkdir(parents=True, exist_ok=True)
    width, height = QUICK_SIZE if quick else FULL_SIZE
    ref_samples = QUICK_REF_SAMPLES if quick else FULL_REF_SAMPLES
    for sc in SCENES.values():
        d = sc.build(width, height, sc.base_level)
        (directory / f"{sc.name}.toml").write_text(
            f"# benchmarks.accuracy study scene '{sc.name}' (base setting): {sc.description}\n" + tomli_w.dumps(d))
        cfg, level = _reference_config(sc, "blinn-phong", quick, ref_samples)
        rgb = _render(sc.build(width, height, level), cfg, width, height).rgb
        np.save(directory / f"{sc.name}-reference.npy", rgb)
        print(f"wrote {directory / sc.name}.toml and {sc.name}-reference.npy ({cfg.label(sc)})", flush=True)
