"""render(scene) -> Result: a short sequence of passes over one frame record.

    pack -> front end -> plan -> (kernels) -> visibility pass -> supersampling filter

The visibility pass is the one the plan chose (`passes.registry`): z-buffer,
scanline, A-buffer or ray cast, each a module of `rasterizer/passes/` that
says what it needs, what it produces and which kernels it runs. Each stage's
wall time goes into `stats["time"]`; the first-call Numba compile (or cache
load) is measured apart, in `stats["time"]["compile"]`, by warming the
kernels on a tiny input before the timed stages (`rasterizer.warmup`).
"""

from __future__ import annotations

import dataclasses

from rasterizer.frontend.screen import scene_screen_triangles
from rasterizer.passes import light_depth_pass, prepare
from rasterizer.passes.frame import STAGES, Frame, Progress, StageClock
from rasterizer.plan import fit_clip_planes
from rasterizer.result import Result
from rasterizer.scene.digest import scene_hash
from rasterizer.scene.schema import Scene
from rasterizer.shading.aov import aov_names, check_light_terms

_RENDER_OVERRIDES = {"visibility", "shading", "width", "height", "samples", "backend", "background", "layers", "coverage",
                     "two_sided", "viewer", "shading_precision", "shadows", "shadow_map_size", "shadow_bias",
                     "shadow_slope_bias", "shadow_pcf"}


def render(scene: Scene, *, progress: Progress | None = None, aovs=(), prune: bool = True, max_memory=None,
           first_run: str = "compile", **overrides) -> Result:
    """Render a validated scene (or a scene file's path, or a scene dict,
    validated first). Keyword overrides replace `[render]` settings
    (visibility, shading, width, height, samples, backend, background, ...).
    `aovs` names extra outputs to compute (shading/aov.py): "normal" fills
    `Result.normal`; "depth" and "face" are always there; the lighting
    terms ("ambient", "diffuse", "specular", "emission", "fog",
    "background", and per light "diffuse@0", ...; shading/terms.py) fill
    `Result.aov[name]`, linear RGB images that sum to `Result.rgb`.

    `max_memory` is the memory budget (`rasterizer.memory`): bytes, a size
    such as "4G" or "50%", a `memory.Budget`, or None for the default (a
    safe fraction of the memory available now). A render whose estimate is
    over it raises `memory.MemoryBudgetError` (a SceneError) before
    allocating anything.

    `first_run` says what a Numba render does when a kernel it needs is not
    compiled yet (an empty Numba cache, a new shading mode): "compile" (the
    default) compiles it now, which takes tens of seconds once per machine;
    "numpy" renders this frame with the NumPy path instead, the same pixels
    (tests/test_scenes_golden.py holds the backends to 1e-12, and the 8-bit
    images to the same bytes), and says so in `stats["first_run"]`, leaving
    the compile to someone else (the command line starts it in the
    background: `rasterizer.background_compile`). docs/performance.md,
    "First run"."""
    from rasterizer import memory

    # The clip planes the scene left unset fit its bounds, after the overrides moved the camera.
    scene = fit_clip_planes(_with_overrides(as_scene(scene), overrides))
    budget = _budget(max_memory)
    names = aov_names(aovs)
    check_light_terms(names, scene)
    planned = memory.check(scene, budget, names)
    frame = _begin(scene, names, prune, progress)
    frame.memory_estimate, frame.memory_budget = planned, budget
    prepare.pack(frame)
    _prepare(frame, first_run)
    visibility = frame.visibility_pass
    with frame.stage("visibility"):
        light_depth_pass.run(frame)  # depth from each light that casts shadows, when the plan lists any
        visibility.find_visible(frame)
    with frame.stage("shade"):
        visibility.shade(frame)
    with frame.stage("resolve"):
        visibility.resolve(frame)
        prepare.downsample(frame)
        summary = visibility.summary(frame)  # read before the buffers it counts are released
        # Freeing the per-frame buffers (screen triangles, fragments) takes
        # time in proportion to the scene; it belongs to a timed stage, not
        # to the untimed rest of render().
        frame.release_intermediates()
    return _finish(frame, summary)


FIRST_RUN_CHOICES = ("compile", "numpy")


def _prepare(frame: Frame, first_run: str) -> None:
    """Front end, plan and kernel loading; with first_run="numpy", a kernel
    that is not compiled yet turns the render over to the NumPy path
    (`render`), before any visibility work. stats["settings"] still says
    what was asked for (the file's metadata does not depend on the cache),
    stats["backend"] what ran."""
    if first_run not in FIRST_RUN_CHOICES:
        raise TypeError(f"first_run must be one of {', '.join(map(repr, FIRST_RUN_CHOICES))}; got {first_run!r}")
    if first_run == "compile" or frame.backend != "numba":
        _front_end_to_kernels(frame)
    else:
        from rasterizer import warmup

        try:
            with warmup.cache_only():
                _front_end_to_kernels(frame)
        except warmup.WouldCompile as cold:
            frame.stats["first_run"] = {"cold": True, "kernel": cold.kernel, "ran": "numpy"}
            frame.scene = dataclasses.replace(frame.scene, render=dataclasses.replace(frame.settings, backend="numpy"))
            _front_end_to_kernels(frame)
    frame.stats["backend"] = frame.backend


def _front_end_to_kernels(frame: Frame) -> None:
    prepare.front_end(frame)
    prepare.choose(frame)
    prepare.load_kernels(frame)


def _begin(scene: Scene, aovs: tuple[str, ...], prune: bool, progress: Progress | None) -> Frame:
    stats: dict = {"time": {}, "settings": dataclasses.asdict(scene.render), "scene_hash": scene_hash(scene)}
    return Frame(scene=scene, aovs=aovs, prune=prune, stats=stats, clock=StageClock(stats["time"], progress))


def _budget(max_memory):
    from rasterizer import memory

    if max_memory is None:
        return memory.default_budget()
    if isinstance(max_memory, memory.Budget):
        return max_memory
    if isinstance(max_memory, str):
        return memory.parse_size(max_memory)
    if isinstance(max_memory, (int, float)) and not isinstance(max_memory, bool) and max_memory > 0:
        return memory.Budget(int(max_memory), "max_memory")
    raise TypeError(f"max_memory must be a positive number of bytes, a size string such as '4G', or None; "
                    f"got {max_memory!r}")


def _memory_stats(frame: Frame) -> dict:
    """The estimate, the budget and the bytes of the buffers the render did
    allocate (its outputs, and what the passes counted)."""
    planned = frame.memory_estimate
    allocated = {"outputs": int(sum(a.nbytes for a in (frame.rgb, frame.depth, frame.face, frame.normal,
                                                       *frame.terms.values()) if a is not None))}
    allocated.update(frame.allocated)
    return {"estimate": planned.total, "estimate_parts": dict(planned.parts), "budget": frame.memory_budget.limit,
            "allocated": allocated}


def _finish(frame: Frame, summary: dict) -> Result:
    stats = frame.stats
    stats.update(frame.pass_stats)
    stats.update(frame.shade_stats)
    stats["memory"] = _memory_stats(frame)
    stats["plan"] = frame.plan.as_dict()
    stats.update(summary)
    stats["time"]["render"] = sum(v for k, v in stats["time"].items() if k in STAGES)
    return Result(rgb=frame.rgb, depth=frame.depth, face=frame.face, stats=stats, output=frame.settings.output,
                  normal=frame.normal, terms={name: frame.terms[name] for name in frame.aovs if name in frame.terms})


def planned_kernels(scene: Scene, render_plan, aovs=()) -> tuple[str, ...]:
    """The Numba kernels a render of `scene` under `render_plan` loads before
    its timed stages, by name (for `rasterizer plan` and `--explain`)."""
    from rasterizer.passes.registry import VISIBILITY_PASSES

    settings = scene.render
    chosen = VISIBILITY_PASSES[render_plan.visibility]
    fused = chosen.fuses(settings.backend, aov_names(aovs))
    kernels = chosen.kernels(settings.shading, render_plan.variant, fused, settings.shading_precision)
    kernels = light_depth_pass.kernels(render_plan, settings.backend) + kernels
    if settings.backend != "numba" or not kernels:
        return ()
    return ("front end (transform, setup, view space)",) + tuple(k.name for k in kernels)


def screen_triangles(scene: Scene, **overrides):
    """The front end's output for a scene, with render() overrides (for traces and notebooks)."""
    return scene_screen_triangles(fit_clip_planes(_with_overrides(scene, overrides)))


def as_scene(scene) -> Scene:
    """A `Scene` as it is; a path (str or os.PathLike) loaded as a scene file;
    a mapping validated as a scene dict. Anything else is a TypeError that
    says what `render` takes."""
    import os
    from collections.abc import Mapping

    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, os.PathLike)):
        from rasterizer.scene.loader import load_scene

        return load_scene(scene)
    if isinstance(scene, Mapping):
        from rasterizer.scene.validate import scene_from_dict

        return scene_from_dict(scene)
    raise TypeError("render() takes a Scene (from rasterizer.load_scene or rasterizer.scene_from_dict), a path to "
                    f"a scene file, or a scene dict; got {type(scene).__name__}")


def _with_overrides(scene: Scene, overrides: dict) -> Scene:
    unknown = set(overrides) - _RENDER_OVERRIDES
    if unknown:
        raise TypeError(f"render() got unknown keyword(s): {', '.join(sorted(unknown))}")
    if not overrides:
        return scene
    # Re-validate through the scene dict path so overrides get the same checks.
    from rasterizer.scene.validate import scene_from_dict

    # Checks that relate keys (samples against the image size) see the
    # scene's own size unless the overrides change it.
    table = {"width": scene.render.width, "height": scene.render.height, **overrides}
    checked = scene_from_dict({"render": table}, source="render() overrides")
    fields = {k: getattr(checked.render, k) for k in overrides}
    return dataclasses.replace(scene, render=dataclasses.replace(scene.render, **fields))
