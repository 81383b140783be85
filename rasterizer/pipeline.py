"""render(scene) -> Result: one call per stage of DESIGN section 1.

load+validate (done by the caller) -> pack -> transform/clip -> setup ->
visibility -> shade -> (box filter) -> Result. Each stage's wall time goes
into `stats["time"]`; the first-call Numba compile (or cache load) is
measured apart, in `stats["time"]["compile"]`, by warming the kernels on
a tiny input before the timed stages.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Callable

import numpy as np

from rasterizer.geometry.clipping import clip_triangles
from rasterizer.geometry.transforms import apply_homogeneous, clip_from_view, view_from_world
from rasterizer.pack import material_rows, pack_scene, packed_scene
from rasterizer.plan import plan
from rasterizer.result import Result
from rasterizer.scene.errors import SceneError
from rasterizer.scene.digest import scene_hash
from rasterizer.scene.schema import Scene
from rasterizer.shading.aov import abuffer_normals, aov_names, fragment_normals
from rasterizer.shading.shade import ShadingInputs, shade
from rasterizer.shading.tables import back_material_rows, environment_table, light_table, material_table
from rasterizer.visibility.fragments import Fragments
from rasterizer.visibility.setup import setup_triangles, setup_vertices, transform_vertices

Progress = Callable[[str, int, int], None]
STAGES = ("pack", "transform", "setup", "plan", "visibility", "shade", "resolve")

_RENDER_OVERRIDES = {"visibility", "shading", "width", "height", "samples", "backend", "background", "layers", "coverage",
                     "two_sided", "viewer", "shading_precision"}


def render(scene: Scene, *, progress: Progress | None = None, aovs=(), prune: bool = True, **overrides) -> Result:
    """Render a validated scene. Keyword overrides replace `[render]` settings
    (visibility, shading, width, height, samples, backend, background).
    `aovs` names extra outputs to compute (shading/aov.py): "normal" fills
    `Result.normal`; "depth" and "face" are always there."""
    aovs = aov_names(aovs)
    scene = _with_overrides(scene, overrides)
    settings = scene.render
    stats: dict = {"time": {}, "settings": dataclasses.asdict(settings), "scene_hash": scene_hash(scene)}
    clock = _StageClock(stats["time"], progress)

    with clock("pack"):
        packed = packed_scene(scene)
    if settings.visibility == "raycast":
        return _render_raycast(scene, packed, stats, clock, prune)
    s = settings.samples
    width, height = settings.width * s, settings.height * s

    numba_backend = settings.backend == "numba"
    if numba_backend:
        from rasterizer.kernels.warmup import warm_front_end

        stats["time"]["compile"] = warm_front_end()
    with clock("transform"):
        view = view_from_world(scene.camera)
        if numba_backend:
            # Per vertex, once: clip coordinates, outcodes, snapped screen positions.
            vertices = transform_vertices(_clip_from_world(scene, view), packed.positions, width, height)
        else:
            clipped = _clip(scene, packed, view)

    with clock("setup"):
        if numba_backend:
            screen = setup_vertices(vertices, packed.triangles, packed.triangle_cull)
        else:
            screen = setup_triangles(clipped, width, height, packed.triangle_cull)

    with clock("plan"):
        _check_visibility(settings.visibility)
        render_plan = plan(scene, prune=prune, screen=screen)
        method = render_plan.visibility
    if settings.backend == "numba":
        # Compile (or load) just the kernels this plan runs, timed apart
        # from every stage.
        from rasterizer.kernels.warmup import warm_up

        t_compile = time.perf_counter()
        warm_up(method, settings.shading, render_plan.variant, fused=_fused(method, aovs),
                precision=settings.shading_precision)
        stats["time"]["compile"] += time.perf_counter() - t_compile

    fused = numba_backend and _fused(method, aovs)
    with clock("visibility"):
        if method == "abuffer":
            lists = _fragment_lists(screen, packed, settings)
            frags = Fragments.empty(0, 0)
            frags.stats.update(lists.stats)
        elif fused:
            ids, fill_depth, visibility_stats = _visible_ids(screen, method)
        else:
            frags = _visible(screen, method, settings.backend)

    with clock("shade"):
        inputs = _shading_inputs(scene, packed, view, render_plan)
        if method == "abuffer":
            from rasterizer.shading.transparency import shade_lists

            rgb, depth, nearest, shade_stats = shade_lists(
                lists, screen, inputs, packed.materials, settings.shading, settings.backend
            )
            frags = Fragments(nearest, depth, np.zeros(depth.shape + (3,)), frags.stats)
        elif fused:
            from rasterizer.shading.shade import shade_visible

            rgb, depth, face, shade_stats = shade_visible(ids, screen, inputs, settings.shading, fill_depth)
            if method == "scanline":
                visibility_stats["fragments"] = shade_stats["covered_pixels"]
            del shade_stats["covered_pixels"]
        else:
            rgb, shade_stats = shade(frags, inputs, settings.shading, settings.backend)

    with clock("resolve"):
        if not fused:
            face = np.where(frags.covered, packed.triangle_face[np.maximum(frags.triangle, 0)], -1)
            depth = frags.depth
        normal = None
        if "normal" in aovs:
            normal = abuffer_normals(lists, screen, inputs) if method == "abuffer" else fragment_normals(frags, inputs)
        if s > 1:
            rgb, depth, face = _box_filter(rgb, depth, face, s)
            normal = None if normal is None else normal[s // 2 :: s, s // 2 :: s]  # the sample `face` keeps

    stats.update(visibility_stats if fused else frags.stats)
    stats.update(shade_stats)
    stats["plan"] = render_plan.as_dict()
    stats.update(
        {
            "visibility": method,
            "triangles_in": packed.n_triangles,
            "triangles_rasterized": len(screen),
            "pixels": settings.width * settings.height,
            "samples_per_pixel": s * s,
        }
    )
    stats["time"]["render"] = sum(v for k, v in stats["time"].items() if k in STAGES)
    return Result(rgb=rgb, depth=depth, face=face, stats=stats, output=settings.output, normal=normal)


def _shading_inputs(scene: Scene, packed, view: np.ndarray, render_plan) -> ShadingInputs:
    """View-space geometry and the plan's tables, as the shading stage needs them."""
    settings = scene.render
    face_back, triangle_back, vertex_back = back_material_rows(scene, packed)  # two-sided lighting
    # Face centroids and plane normals are lit only by flat shading.
    face_rows = slice(None) if settings.shading == "flat" else slice(0, 0)
    dtype = np.float32 if settings.shading_precision == "float32" else np.float64
    positions, normals = _view_space(view, packed.positions, packed.normals, dtype, settings.backend)
    centroids, face_normals = _view_space(view, packed.face_centroids[face_rows], packed.face_normals[face_rows], dtype,
                                          settings.backend)
    inputs = ShadingInputs(
        triangles=packed.triangles,
        triangle_face=packed.triangle_face,
        triangle_material=packed.triangle_material,
        positions=positions,
        normals=normals,
        vertex_material=packed.vertex_material,
        face_centroids=centroids,
        face_normals=face_normals,
        face_material=packed.face_material,
        materials=material_table(_planned_materials(packed.materials, render_plan)),
        lights=light_table(tuple(scene.lights[i] for i in render_plan.kept_lights), view),
        global_ambient=np.asarray(scene.ambient, dtype=np.float64),
        background=np.asarray(settings.background, dtype=np.float64),
        environment=environment_table(settings, scene.fog),
        triangle_back_material=triangle_back,
        face_back_material=face_back,
        vertex_back_material=vertex_back,
        variant=render_plan.variant,
    )
    if settings.shading_precision != "float64":
        inputs = inputs.in_precision(settings.shading_precision)
    return inputs


def _view_space(view: np.ndarray, points: np.ndarray, directions: np.ndarray, dtype, backend: str):
    """View-space points and unit directions (the camera is rigid, so
    directions take its 3x3 part) in the shading dtype: one parallel Numba
    pass, or the same leaves (`kernels.setup.view_point`, `view_direction`)
    on columns, the same bits."""
    from rasterizer.kernels import setup as k
    from rasterizer.kernels.jit import python_function

    m = np.ascontiguousarray(view, dtype=np.float64)
    p_out = np.empty(points.shape, dtype=dtype)
    d_out = np.empty(directions.shape, dtype=dtype)
    if backend == "numba":
        k.view_attributes(m, np.ascontiguousarray(points, dtype=np.float64),
                          np.ascontiguousarray(directions, dtype=np.float64), p_out, d_out)
        return p_out, d_out
    p = python_function(k.view_point)(m, points[:, 0], points[:, 1], points[:, 2])
    a, b, c, length = python_function(k.view_direction)(m, directions[:, 0], directions[:, 1], directions[:, 2])
    positive = length > 0
    for col in range(3):
        p_out[:, col] = p[col]
        d_out[:, col] = np.divide((a, b, c)[col], length, out=np.zeros_like(length), where=positive)
    return p_out, d_out


def _render_raycast(scene: Scene, packed, stats: dict, clock, prune: bool) -> Result:
    """The analytic ground truth (seed 003's ray casting): exact surfaces and
    normals, lit per sample with the same lighting equation; `samples`
    supersamples it. Opaque surfaces only; faces are reported per object."""
    from rasterizer.shading.shade import shade_points
    from rasterizer.visibility.raycast import raycast, window_depth

    settings = scene.render
    s = settings.samples
    with clock("transform"):
        view = view_from_world(scene.camera)
    with clock("plan"):
        render_plan = plan(scene, prune=prune, screen=None)
    with clock("visibility"):
        hits = raycast(scene, view, settings.width, settings.height, s)
    with clock("shade"):
        inputs = _shading_inputs(scene, packed, view, render_plan)
        rows = np.array([material_rows(scene).get(o.material, 0) for o in scene.objects] or [0], dtype=np.int64)
        hit = hits.obj >= 0
        rgb = np.empty((len(hits.obj), 3))
        rgb[:] = inputs.background
        if hit.any():
            rgb[hit] = shade_points(
                np.ascontiguousarray(hits.p_view[hit]), np.ascontiguousarray(hits.n_view[hit]),
                np.ascontiguousarray(rows[hits.obj[hit]]), inputs, "numpy",
            )
    with clock("resolve"):
        h, w = settings.height * s, settings.width * s
        rgb = rgb.reshape(h, w, 3)
        depth = np.where(hit, window_depth(hits.z_view, scene), np.inf).reshape(h, w)
        first_face = np.r_[0, np.cumsum(np.bincount(packed.face_object, minlength=len(scene.objects)))]
        face = np.where(hit, first_face[np.maximum(hits.obj, 0)], -1).reshape(h, w)
        if s > 1:
            rgb, depth, face = _box_filter(rgb, depth, face, s)
    stats["plan"] = render_plan.as_dict()
    stats.update({"visibility": "raycast", "rays": int(len(hits.obj)), "points_lit": int(hit.sum()),
                  "pixels": settings.width * settings.height, "samples_per_pixel": s * s})
    stats["time"]["render"] = sum(v for k, v in stats["time"].items() if k in STAGES)
    return Result(rgb=rgb, depth=depth, face=face, stats=stats, output=settings.output, normal=None)


def _clip_from_world(scene: Scene, view: np.ndarray) -> np.ndarray:
    return clip_from_view(scene.camera, scene.render.width / scene.render.height) @ view


def _clip(scene: Scene, packed, view: np.ndarray):
    return clip_triangles(apply_homogeneous(_clip_from_world(scene, view), packed.positions), packed.triangles)


def screen_triangles(scene: Scene, **overrides):
    """The setup stage's output for a scene (for traces and notebooks)."""
    scene = _with_overrides(scene, overrides)
    packed = pack_scene(scene)
    s = scene.render.samples
    clipped = _clip(scene, packed, view_from_world(scene.camera))
    return setup_triangles(clipped, scene.render.width * s, scene.render.height * s, packed.triangle_cull)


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


AVAILABLE_VISIBILITY = ("zbuffer", "scanline", "abuffer", "raycast")


def _check_visibility(requested: str) -> None:
    if requested != "auto" and requested not in AVAILABLE_VISIBILITY:
        raise SceneError(
            [f"render.visibility: '{requested}' is not available in this version; use one of "
             + ", ".join(("auto",) + AVAILABLE_VISIBILITY)]
        )


def _planned_materials(materials, render_plan):
    """Materials as the kernels should see them: a specular term the plan
    dropped is compiled out by running the Lambert variant, which adds the
    same exact zero the dropped term would have."""
    out = []
    for m in materials:
        terms = render_plan.material_terms(m.name)
        # (A Fresnel-weighted W(theta) is not zero where ks is: it reaches 1 at grazing.)
        if m.model in ("phong", "blinn-phong") and "specular" not in terms and m.specular_weight == "constant":
            m = dataclasses.replace(m, model="lambert")
        out.append(m)
    return out


def _fragment_lists(screen, packed, settings):
    from rasterizer.shading.transparency import is_opaque
    from rasterizer.visibility.abuffer import abuffer

    opaque_material = np.array([is_opaque(m) for m in packed.materials])
    opaque = opaque_material[packed.triangle_material[screen.source]]
    return abuffer(screen, opaque, settings.layers, settings.coverage, settings.backend)


def _visible(screen, method: str, backend: str) -> Fragments:
    if method == "scanline":
        from rasterizer.visibility.scanline import scanline

        return scanline(screen, backend)
    from rasterizer.visibility.zbuffer import zbuffer

    return zbuffer(screen, backend)


def _fused(method: str, aovs) -> bool:
    """Whether the Numba backend resolves each pixel inside the shading pass
    (`shade_visible`): the opaque paths, unless the normal AOV needs the
    resolved barycentrics."""
    return method != "abuffer" and "normal" not in aovs


def _visible_ids(screen, method: str):
    """The Numba fill alone: (screen-triangle ids, fill depth or None, stats)."""
    if method == "scanline":
        from rasterizer.visibility.scanline import scanline_visible

        ids, stats = scanline_visible(screen, "numba")
        return ids, None, stats
    from rasterizer.visibility.zbuffer import zbuffer_visible

    return zbuffer_visible(screen, "numba")


def _box_filter(rgb: np.ndarray, depth: np.ndarray, face: np.ndarray, s: int):
    """Average s x s samples per pixel (supersampling); depth is the nearest
    sample, the face id that of the sample at the block's (s//2, s//2)."""
    h, w = rgb.shape[0] // s, rgb.shape[1] // s
    rgb = rgb.reshape(h, s, w, s, 3).mean(axis=(1, 3))
    depth = depth.reshape(h, s, w, s).min(axis=(1, 3))
    face = face.reshape(h, s, w, s)[:, s // 2, :, s // 2]
    return rgb, depth, face


class _StageClock:
    def __init__(self, times: dict, progress: Progress | None):
        self.times = times
        self.progress = progress
        self.done = 0

    def __call__(self, name: str):
        clock = self

        class _Stage:
            def __enter__(self):
                self.start = time.perf_counter()

            def __exit__(self, *exc):
                clock.times[name] = time.perf_counter() - self.start
                clock.done += 1
                if clock.progress is not None and exc[0] is None:
                    clock.progress(name, clock.done, len(STAGES))
                return False

        return _Stage()

