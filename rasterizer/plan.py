"""Simulate only the effects a scene calls for: the render plan (DESIGN section 6).

`plan(scene)` decides, from the scene, which visibility path runs and, per
material and light, which lighting terms can contribute anything at all.
A term is dropped only when its contribution is exactly zero for every
pixel (a zero factor multiplies it), so pruning changes nothing but time:

  emission   dropped where the emission colour is black
  ambient    dropped where the material's ambient colour is black, or where
             no ambient light reaches it (global ambient and every kept
             light's ambient colour black)
  diffuse    dropped for unlit materials, black diffuse colours, or when no
             kept light has a diffuse colour
  specular   dropped for unlit and Lambert materials, black specular
             colours (ks = 0), or when no kept light has a specular colour
  lights     dropped when all three colours are black, or for a spotlight
             whose cone misses every object's bounding sphere
  attenuation  dropped for a light with coefficients (1, 0, 0)
  spot factor  only for spot lights with a cutoff below 180 degrees

Visibility ("auto"): the A-buffer only when some drawn material is
translucent (opaque scenes never allocate one); otherwise the scanline
engine when the scene is deep and made of large triangles -- depth
complexity (projected triangle area over image area) >= SCANLINE_MIN_DEPTH
and mean projected triangle area >= SCANLINE_MIN_AREA pixels: there span
coherence replaces many per-fragment depth tests by a few per span, as
measured in docs/scanline.md (0.17x the z-buffer's time at 64 layers) --
else the z-buffer, which the same measurements show faster for shallow
scenes and for many small triangles (one depth test per fragment is
cheaper than per-row edge bookkeeping).

The plan is plain data: `str(plan)` is the `--explain` text, and
`result.stats["plan"]` holds `plan.as_dict()`.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import asdict, dataclass, replace as dataclass_replace

import numpy as np

from rasterizer.scene.schema import DEFAULT_MATERIAL, Light, Material, Scene
from rasterizer.scene.world_range import unit_direction
from rasterizer.shading import variants as vr
from rasterizer.shading.variants import ALL as ALL_TERMS
from rasterizer.shading.variants import describe as describe_variant

#: "auto" picks the scanline engine from this depth complexity (fragments per pixel) ...
SCANLINE_MIN_DEPTH = 8.0
#: ... when the mean projected triangle area (pixels) is at least this.
SCANLINE_MIN_AREA = 64.0
TERMS = ("emission", "ambient", "diffuse", "specular")


@dataclass(frozen=True)
class MaterialPlan:
    name: str
    model: str
    terms: tuple[str, ...]  # the terms that run, in TERMS order
    skipped: tuple[tuple[str, str], ...]  # (term, why)
    translucent: bool
    # The texture maps it samples, e.g. "diffuse wood.png (trilinear, repeat)"; () runs no texture code.
    maps: tuple[str, ...] = ()


@dataclass(frozen=True)
class LightPlan:
    index: int
    type: str
    kept: bool
    why: str  # why dropped, or "" when kept
    attenuation: bool
    spot: bool
    # A sample of an area light (`scene.area_lights`): (its [[lights]] index, sample, samples).
    area: tuple[int, int, int] | None = None

    @property
    def label(self) -> str:
        """The light as `rasterizer plan` names it."""
        return self.type if self.area is None else area_label(self.area)


def area_label(area: tuple[int, int, int]) -> str:
    """'area light 0, sample 3 of 16': a sample light's name in the plan."""
    return f"area light {area[0]}, sample {area[1] + 1} of {area[2]}"


#: A spot whose cone is wider than this (half-angle, degrees) gets a cube map:
#: one perspective map would spend most of its texels near its edges.
SPOT_SINGLE_VIEW_MAX_CUTOFF = 60.0


@dataclass(frozen=True)
class ShadowPlan:
    """One light's shadow pass (`passes.light_depth_pass`): depth from the light."""

    light: int  # index in scene.lights
    type: str  # the light's type
    projection: str  # "perspective" (a spot), "orthographic" (directional) or "cube" (six views)
    views: int  # depth maps rendered: 1, or 6 for a cube map
    size: int  # texels per side of each map
    pcf: int  # percentage-closer filter radius in texels (0: hard)
    # A sample of an area light: (its [[lights]] index, sample, samples); its
    # map is one perspective view fitted to the scene seen from the sample.
    area: tuple[int, int, int] | None = None

    @property
    def texels(self) -> int:
        return self.views * self.size * self.size

    def describe(self) -> str:
        """`rasterizer plan`'s line: the maps and their estimated cost (the
        texels filled, and every triangle set up once per view: about one
        camera-sized visibility pass per Mtexel of a 1080p frame's 2 Mpixels)."""
        maps = f"{self.views} x {self.size}x{self.size}" if self.views > 1 else f"{self.size}x{self.size}"
        cost = f"{self.texels / 1e6:.2f} Mtexels, every triangle set up {self.views}x"
        taps = (2 * self.pcf + 1) ** 2
        lookup = f"{taps} taps per lit point (PCF radius {self.pcf})" if self.pcf else "1 tap per lit point"
        label = self.type if self.area is None else area_label(self.area)
        return f"shadow pass, light {self.light} ({label}): {self.projection} depth map {maps} ({cost}); {lookup}"


@dataclass(frozen=True)
class RenderPlan:
    visibility: str
    visibility_reason: str
    shading: str
    supersampling: int
    coverage_samples: int
    materials: tuple[MaterialPlan, ...]
    lights: tuple[LightPlan, ...]
    warnings: tuple[str, ...] = ()
    pruned: bool = True
    variant: int = ALL_TERMS  # shading kernel variant bits (`shading.variants`)
    options: tuple[str, ...] = ()  # scene-wide lighting options that run (fog, two-sided, viewer)
    shading_precision: str = "float64"  # the float type of the lighting kernels (`shading.float32`)
    shadows: tuple[ShadowPlan, ...] = ()  # the lights that cast shadows, kept ones only

    @property
    def kept_lights(self) -> tuple[int, ...]:
        return tuple(lp.index for lp in self.lights if lp.kept)

    def material_terms(self, name: str) -> tuple[str, ...]:
        for mp in self.materials:
            if mp.name == name:
                return mp.terms
        return TERMS

    @property
    def kernel_variant(self) -> str:
        """The shading kernel the plan selects, named by the terms it compiles in."""
        return f"{self.shading}:{describe_variant(self.variant)}"

    def _area_summaries(self) -> list[str]:
        """One line per area light: its sample lights and their shadow passes' total cost."""
        lines = []
        for a in sorted({lp.area[0] for lp in self.lights if lp.area is not None}):
            samples = [lp for lp in self.lights if lp.area is not None and lp.area[0] == a]
            kept = [lp for lp in samples if lp.kept]
            line = (f"area light {a}: {samples[0].area[2]} samples as spot lights {samples[0].index} to "
                    f"{samples[-1].index} ({len(kept)} kept), each weighted by its area share")
            passes = [sp for sp in self.shadows if sp.area is not None and sp.area[0] == a]
            if passes and self.visibility == "raycast":
                line += f"; soft shadows by {len(passes)} shadow rays per shaded sample"
            elif passes:
                texels = sum(sp.texels for sp in passes)
                line += (f"; soft shadows by {len(passes)} shadow passes of {passes[0].size}x{passes[0].size} "
                         f"({texels / 1e6:.2f} Mtexels, every triangle set up {len(passes)}x), "
                         f"{len(passes)} lookups per lit point")
            lines.append(line)
        return lines

    def as_dict(self) -> dict:
        d = asdict(self)
        d["kernel_variant"] = self.kernel_variant
        return d

    def __str__(self) -> str:
        lines = [f"visibility: {self.visibility} ({self.visibility_reason})"]
        precision = "" if self.shading_precision == "float64" else f", lit in {self.shading_precision}"
        lines.append(f"shading: {self.shading}, kernel {self.kernel_variant}{precision}")
        if self.options:
            lines.append("options: " + ", ".join(self.options))
        if self.supersampling > 1:
            lines.append(f"supersampling: {self.supersampling}x{self.supersampling} samples per pixel")
        if self.visibility == "abuffer" and self.coverage_samples > 1:
            lines.append(f"coverage masks: {self.coverage_samples}x{self.coverage_samples} samples per fragment")
        for mp in self.materials:
            runs = ", ".join(mp.terms) if mp.terms else "nothing (black)"
            lines.append(f"material {mp.name} ({mp.model}{', translucent' if mp.translucent else ''}): {runs}")
            for term, why in mp.skipped:
                lines.append(f"  skipped {term}: {why}")
            if mp.maps:
                lines.append(f"  texture maps: {', '.join(mp.maps)}")
        for lp in self.lights:
            if lp.kept:
                extras = [x for x, on in (("attenuation", lp.attenuation), ("spot factor", lp.spot)) if on]
                lines.append(f"light {lp.index} ({lp.label}): kept" + (f", with {' and '.join(extras)}" if extras else ""))
            else:
                lines.append(f"light {lp.index} ({lp.label}): dropped, {lp.why}")
        lines += self._area_summaries()
        for sp in self.shadows:
            if self.visibility == "raycast":
                label = sp.type if sp.area is None else area_label(sp.area)
                lines.append(f"shadow rays, light {sp.light} ({label}): one per shaded sample (ray cast, no map)")
            else:
                lines.append(sp.describe())
        if not self.pruned:
            lines.append("pruning off (--no-prune): every term and light runs")
        for w in self.warnings:
            lines.append(f"warning: {w}")
        return "\n".join(lines)


def _black(c) -> bool:
    return all(float(v) == 0.0 for v in c)


def _spot_reaches(light: Light, spheres) -> bool:
    """Does the spotlight's cone meet any bounding sphere (center, radius)?
    Conservative: True whenever it cannot rule the sphere out."""
    if light.cutoff >= 180.0:
        return True
    apex = np.asarray(light.position, dtype=np.float64)
    axis = np.asarray(light.direction, dtype=np.float64)
    half = math.radians(light.cutoff)
    for center, radius in spheres:
        v = center - apex
        dist = float(np.linalg.norm(v))
        if dist <= radius * (1 + 1e-9) + 1e-12:
            return True
        angle = math.acos(max(-1.0, min(1.0, float(v @ axis) / dist)))
        if angle <= half + math.asin(min(1.0, radius / dist)) + 1e-9:
            return True
    return False


def fit_clip_planes(scene: Scene) -> Scene:
    """The scene with the clip planes it left unset (`Camera.fit`) widened to
    contain every object's bounding sphere along the view: far at least
    the farthest point, near at most the nearest one in front of the eye.

    Widened from the defaults (0.1 and 100), never narrowed: a scene that
    fits in them renders as before, and float64 depth leaves precision to
    spare for wide ranges. Computed after the render's overrides, so a
    moved camera keeps the model."""
    import dataclasses

    cam = scene.camera
    if not cam.fit or not scene.objects:
        return scene
    depths = _view_depths(scene, _object_spheres_cached(scene))
    if not depths:
        return scene
    lo = min(d - r for d, r in depths)
    hi = max(d + r for d, r in depths)
    near, far = float(cam.near), float(cam.far)
    margin = 1e-3 * max(hi - lo, abs(hi), 1e-300)
    if "far" in cam.fit and hi + margin > far:
        far = hi + margin
    if "near" in cam.fit:
        if cam.projection != "perspective":
            near = min(near, lo - margin)
        elif lo > 0 and lo * (1 - 1e-3) < near:
            near = lo * (1 - 1e-3)  # a positive near keeps the perspective divide defined
    if (near, far) == (cam.near, cam.far):
        return scene
    return dataclasses.replace(scene, camera=dataclasses.replace(cam, near=near, far=far))


def _view_depths(scene: Scene, spheres) -> list[tuple[float, float]]:
    """(depth of the centre along the view, radius) of each object's sphere."""
    cam = scene.camera
    eye = np.asarray(cam.position, dtype=np.float64)
    forward = unit_direction(np.asarray(cam.look_at, dtype=np.float64) - eye)
    return [(float((c - eye) @ forward), r) for c, r in (sp for sp in spheres if sp is not None)]


def view_warnings(scene: Scene, spheres=None) -> list[str]:
    """What a user should know before looking at the image: objects the
    camera's near and far planes cut away (wholly or partly, and by how
    much along the view), and a scene with no lights.

    No lights is OpenGL's behaviour, kept: only the global ambient light
    and emission show, so every lit surface is flat. A reference renderer
    adds no light the scene did not ask for; the warning says how to add one.
    """
    warnings = []
    if not scene.lights:
        r, g, b = scene.ambient
        warnings.append(f"the scene has no lights: only the global ambient light ({r:g}, {g:g}, {b:g}) and "
                        "emission show, so surfaces look flat (as in OpenGL with no light enabled); add a "
                        "[[lights]] table, e.g. type = \"directional\", direction = [-1, -1, -1]")
    if spheres is None:
        spheres = _object_spheres_cached(scene)
    scene = fit_clip_planes(scene)  # only planes the scene set can cut
    cam = scene.camera
    near, far = float(cam.near), float(cam.far)
    objects = [obj for obj, sphere in zip(scene.objects, spheres) if sphere is not None]
    for obj, (depth, radius) in zip(objects, _view_depths(scene, spheres)):
        lo, hi = depth - radius, depth + radius  # along the view, as the clip planes measure it
        name = obj.name
        if hi < near or lo > far:
            side = f"camera.near = {near:g}" if hi < near else f"camera.far = {far:g}"
            warnings.append(f"{side} cuts {name} away entirely: it lies {max(lo, 0.0):.4g} to {hi:.4g} along the "
                            f"view; set camera.near and camera.far to contain it")
        elif lo > 0 and (lo < near or hi > far):
            beyond = [f"{near - lo:.4g} in front of camera.near = {near:g}" if lo < near else "",
                      f"{hi - far:.4g} beyond camera.far = {far:g}" if hi > far else ""]
            share = (max(near - lo, 0.0) + max(hi - far, 0.0)) / max(hi - lo, 1e-300)
            warnings.append(f"the clip planes may cut up to {share:.0%} of {name}'s depth: its bounds reach "
                            + " and ".join(b for b in beyond if b) + "; set camera.near and camera.far to contain it")
    return warnings + texture_warnings(scene)


def object_spheres(scene: Scene, packed=None, keep_empty: bool = False):
    """World-space bounding spheres (centre, radius) of the scene's objects;
    with `keep_empty`, None in place of an object without vertices (so the
    list runs beside `scene.objects`)."""
    from rasterizer.geometry.build import mesh_from_spec
    from rasterizer.geometry.transforms import apply_points, world_from_object

    spheres = []
    for obj in scene.objects:
        mesh = mesh_from_spec(obj.mesh)
        if mesh.n_vertices == 0:
            if keep_empty:
                spheres.append(None)
            continue
        p = apply_points(world_from_object(obj.transform), mesh.positions)
        lo, hi = p.min(axis=0), p.max(axis=0)
        center = (lo + hi) / 2
        spheres.append((center, float(np.linalg.norm(p - center, axis=1).max())))
    return spheres


#: The last few scenes' bounding spheres, keyed by the identity of their
#: objects tuple (a scene is immutable; a render loop passes the same one):
#: a render of an unchanged scene does no work per vertex here.
_SPHERES: OrderedDict = OrderedDict()


def _object_spheres_cached(scene: Scene):
    hit = _SPHERES.get(id(scene.objects))
    if hit is not None and hit[0] is scene.objects:
        return hit[1]
    spheres = object_spheres(scene, keep_empty=True)
    _SPHERES[id(scene.objects)] = (scene.objects, spheres)
    while len(_SPHERES) > 4:
        _SPHERES.popitem(last=False)
    return spheres


def plan(scene: Scene, *, prune: bool = True, screen=None, spheres=None) -> RenderPlan:
    """The render plan of a validated scene (with any overrides already applied).

    `screen` (the setup stage's ScreenTriangles) lets "auto" measure the
    projected triangle sizes; without it they are computed here (NumPy only)."""
    settings = scene.render
    used = {obj.material for obj in scene.objects} | {
        obj.back_material for obj in scene.objects if getattr(obj, "back_material", None)
    }
    materials = [scene.materials.get(n, DEFAULT_MATERIAL) for n in sorted(used)]
    warnings = list(scene.warnings)

    light_plans = []
    all_spheres = _object_spheres_cached(scene)
    warnings += view_warnings(scene, all_spheres)
    if spheres is None:
        spheres = [sp for sp in all_spheres if sp is not None]
    for i, light in enumerate(scene.lights):
        why = ""
        if _black(light.ambient) and _black(light.diffuse) and _black(light.specular):
            why = "all its colours are black"
        elif light.type == "spot" and not _spot_reaches(light, spheres or []):
            why = "its cone misses every object's bounding sphere"
        kept = (not prune) or why == ""
        light_plans.append(
            LightPlan(
                index=i,
                type=light.type,
                kept=kept,
                why="" if kept else why,
                attenuation=light.type != "directional" and (not prune or tuple(light.attenuation) != (1.0, 0.0, 0.0)),
                spot=light.type == "spot" and (not prune or light.cutoff < 180.0),
                area=_area(light),
            )
        )
    kept_lights = [scene.lights[lp.index] for lp in light_plans if lp.kept]

    from rasterizer.shading.transparency import is_opaque

    mat_plans = [_material_plan(m, scene, kept_lights, prune) for m in materials]
    translucent = any(not is_opaque(m) for m in materials)

    if settings.visibility != "auto":
        visibility, reason = settings.visibility, "requested"
    elif translucent:
        names = ", ".join(m.name for m in materials if not is_opaque(m))
        visibility, reason = "abuffer", f"translucent material(s): {names}"
    elif any(getattr(m, "opacity_map", None) is not None for m in materials):
        names = ", ".join(m.name for m in materials if getattr(m, "opacity_map", None) is not None)
        visibility, reason = "zbuffer", f"cut-out material(s): {names} (the z-buffer's fill discards their fragments)"
    else:
        if screen is None:
            from rasterizer.frontend.screen import scene_screen_triangles

            screen = scene_screen_triangles(scene)
        n = max(len(screen), 1)
        total = float(screen.area.sum()) / 2.0 / (256.0 * 256.0)
        mean_area = total / n
        depth = total / float(screen.width * screen.height)
        if len(screen) and depth >= SCANLINE_MIN_DEPTH and mean_area >= SCANLINE_MIN_AREA:
            visibility = "scanline"
            reason = (f"opaque; depth complexity {depth:.1f} >= {SCANLINE_MIN_DEPTH:.0f} with mean projected "
                      f"triangle area {mean_area:.0f} px >= {SCANLINE_MIN_AREA:.0f}: span coherence pays")
        else:
            visibility = "zbuffer"
            reason = (f"opaque; depth complexity {depth:.1f}, mean projected triangle area {mean_area:.1f} px: "
                      "one depth test per fragment is cheaper here")
    options = []
    if scene.fog is not None:
        options.append(f"fog ({scene.fog.mode}, {scene.fog.apply})")
    if settings.two_sided or any(m.two_sided for m in materials) or any(
        getattr(o, "back_material", None) for o in scene.objects
    ):
        options.append("two-sided lighting")
    if settings.viewer != "local":
        options.append(f"{settings.viewer} viewer")
    shadows = shadow_plans(scene, light_plans)
    plan = RenderPlan(
        visibility=visibility,
        visibility_reason=reason,
        shading=settings.shading,
        supersampling=settings.samples,
        coverage_samples=settings.coverage,
        materials=tuple(mat_plans),
        lights=tuple(light_plans),
        warnings=tuple(warnings),
        pruned=prune,
        variant=(_variant(mat_plans, materials, light_plans, scene) | (vr.SHADOWS if shadows else 0)
                 if prune else ALL_TERMS),
        options=tuple(options),
        shading_precision=settings.shading_precision,
        shadows=shadows,
    )
    if any(getattr(m, "diffuse_map", None) is not None for m in materials):
        # An input, not a term (`shading.variants`): set whether or not the plan prunes.
        plan = dataclass_replace(plan, variant=plan.variant | vr.TEXTURE)
    if any(getattr(m, "opacity_map", None) is not None for m in materials):
        plan = dataclass_replace(plan, variant=plan.variant | vr.CUTOUT)
    if any(surface_map_fields(m) for m in materials):
        # An input too: the Phong drivers read the maps' factors and bent normals.
        plan = dataclass_replace(plan, variant=plan.variant | vr.SURFACE_MAPS)
    return plan


#: The surface maps (`shading.surface_maps`), as `MaterialPlan.maps` and the warnings name them.
SURFACE_MAP_NAMES = {"specular_map": "specular", "shininess_map": "shininess", "ambient_map": "ambient",
                     "normal_map": "normal"}


def surface_map_fields(m: Material) -> tuple[str, ...]:
    """The surface-map fields `m` sets (specular_map, shininess_map, ambient_map, normal_map)."""
    return tuple(f for f in SURFACE_MAP_NAMES if getattr(m, f, None) is not None)


def shadow_projection(light: Light) -> tuple[str, int]:
    """(projection, views) of a light's shadow map (`shadow_plans`)."""
    if light.area_light is not None:
        return "perspective", 1  # fitted to the scene seen from the sample (`light_depth_pass`)
    if light.type == "directional":
        return "orthographic", 1
    if light.type == "spot" and light.cutoff <= SPOT_SINGLE_VIEW_MAX_CUTOFF:
        return "perspective", 1
    return "cube", 6


def shadow_plans(scene: Scene, light_plans) -> tuple[ShadowPlan, ...]:
    """The kept lights that cast shadows (a light's `shadows` key, else
    `[render] shadows`), each with its map: a spot with a cone of at most
    SPOT_SINGLE_VIEW_MAX_CUTOFF degrees one perspective view, a directional
    light one orthographic view, a point light (or a wider spot) a cube
    map of six 90-degree views. A light that lights nothing (the plan
    dropped it) renders no map: only what the scene asks for runs."""
    settings = scene.render
    out = []
    for lp in light_plans:
        light = scene.lights[lp.index]
        casts = settings.shadows if light.shadows is None else light.shadows
        if not (casts and lp.kept) or not scene.objects:
            continue
        projection, views = shadow_projection(light)
        size = settings.shadow_map_size if light.shadow_map_size is None else light.shadow_map_size
        out.append(ShadowPlan(lp.index, light.type, projection, views, size, settings.shadow_pcf, _area(light)))
    return tuple(out)


def _area(light: Light) -> tuple[int, int, int] | None:
    """(area light, sample, samples) of an area light's sample, None for other lights."""
    return None if light.area_light is None else (light.area_light, light.area_sample, light.area_samples)


def _variant(mat_plans, materials, light_plans, scene: Scene) -> int:
    """The kernel variant: a term is compiled in when any material or light needs it."""
    flags = 0
    terms = {t for mp in mat_plans for t in mp.terms}
    if "emission" in terms:
        flags |= vr.EMISSION
    if "ambient" in terms:
        flags |= vr.AMBIENT
    lit = [m for m in materials if m.model != "unlit"]
    if lit and any(lp.kept for lp in light_plans):
        flags |= vr.LIGHTS
    if "specular" in terms:
        flags |= vr.SPECULAR
    if any(lp.kept and lp.attenuation for lp in light_plans):
        flags |= vr.ATTENUATION
    if any(lp.kept and lp.spot for lp in light_plans):
        flags |= vr.SPOT
    if scene.fog is not None:
        flags |= vr.FOG
    if any(m.model == "cook-torrance" for m in lit):
        flags |= vr.COOK_TORRANCE
    if any(m.model in ("phong-normalized", "blinn-phong-normalized") for m in lit):
        flags |= vr.NORMALIZED
    if any(m.specular_weight == "fresnel" for m in lit):
        flags |= vr.FRESNEL_WEIGHT
    return flags


def _material_plan(m: Material, scene: Scene, lights: list[Light], prune: bool) -> MaterialPlan:
    from rasterizer.shading.transparency import is_opaque

    skipped = []
    terms = []
    if m.model == "unlit":
        # Unlit: the diffuse colour plus emission, no lights at all.
        candidates = {"emission": "" if not _black(m.emission) else "emission colour is black",
                      "diffuse": "" if not _black(m.diffuse) else "diffuse colour is black"}
        for t in ("ambient", "specular"):
            skipped.append((t, "unlit material"))
        for t, why in candidates.items():
            (skipped.append((t, why)) if why and prune else terms.append(t))
    else:
        ambient_light = not _black(scene.ambient) or any(not _black(l.ambient) for l in lights)
        checks = {
            "emission": "emission colour is black" if _black(m.emission) else "",
            "ambient": ("ambient colour is black" if _black(m.ambient)
                        else "" if ambient_light else "no ambient light reaches it"),
            "diffuse": ("diffuse colour is black" if _black(m.diffuse)
                        else "" if any(not _black(l.diffuse) for l in lights) else "no light has a diffuse colour"),
            "specular": ("Lambert material has no specular term" if m.model == "lambert"
                         # Cook-Torrance's Fresnel term and seed 003's W(theta) reach 1 at
                         # grazing angles whatever F0: black F0 / ks does not zero them.
                         else "specular colour is black (ks = 0)" if _black(m.specular)
                         and m.model != "cook-torrance" and m.specular_weight != "fresnel"
                         else "" if any(not _black(l.specular) for l in lights) else "no light has a specular colour"),
        }
        for t in TERMS:
            why = checks[t]
            if why and (prune or m.model == "lambert" and t == "specular"):
                skipped.append((t, why))
            else:
                terms.append(t)
    order = {t: i for i, t in enumerate(TERMS)}
    terms.sort(key=order.__getitem__)
    return MaterialPlan(m.name, m.model, tuple(terms), tuple(skipped), not is_opaque(m), _material_maps(m))


def texture_warnings(scene: Scene) -> list[str]:
    """Texture maps the image will not show as asked (part of `view_warnings`):
    the surface maps a shading mode or the ray cast cannot apply
    (`surface_map_warnings`), and one
    warning per object whose material has a map but whose mesh has no
    texture coordinates (the map is read at (0, 0) all over it)."""
    out = []

    def has_map(obj, field):
        return getattr(scene.materials.get(obj.material), field, None) is not None

    mapped = [obj for obj in scene.objects if has_map(obj, "diffuse_map") or has_map(obj, "opacity_map")
              or surface_map_fields(scene.materials.get(obj.material, Material(name="")))]
    # The ray cast applies diffuse and opacity maps (at level 0, `passes.raycast_pass`), not the surface maps.
    out.extend(surface_map_warnings(scene, sorted({obj.material for obj in mapped})))
    for obj in mapped:
        mesh = obj.mesh
        if mesh.kind == "inline":
            has_uvs = getattr(mesh, "uvs", None) is not None
        elif mesh.kind == "file" and mesh.path is not None:
            from rasterizer.scene.obj_scene import read_obj_cached

            try:
                has_uvs = read_obj_cached(mesh.path).corner_texcoords is not None
            except Exception:  # reported by validation
                has_uvs = True
        else:
            has_uvs = False  # primitives have no texture coordinates
        if not has_uvs:
            out.append(f"object {obj.name!r} has texture-mapped material {obj.material!r} but no texture "
                       "coordinates (uvs, or OBJ vt): its map is read at (0, 0), one colour all over")
    return out


def surface_map_warnings(scene: Scene, names) -> list[str]:
    """What the surface maps of the materials `names` (used by objects)
    cannot do here: shininess and normal maps need Phong shading (Gouraud and
    flat shading light vertices and faces), a shininess map does not change
    Cook-Torrance's roughness. One warning per kind, naming the materials."""
    out = []
    materials = [scene.materials[n] for n in names if n in scene.materials]

    def having(field, extra=lambda m: True):
        return [m.name for m in materials if getattr(m, field, None) is not None and extra(m)]

    def shown(found):
        return ", ".join(map(repr, found))

    # The ray cast lights every hit point, as Phong shading lights every pixel.
    if scene.render.shading != "phong" and scene.render.visibility != "raycast":
        for field, what in (("shininess_map", "shininess"), ("normal_map", "normal")):
            found = having(field)
            if found:
                out.append(f"{what} maps need Phong shading (shading = {scene.render.shading!r} lights vertices or "
                           f"faces, not pixels): the {what} maps of {shown(found)} are ignored")
    found = having("shininess_map", lambda m: m.model == "cook-torrance")
    if found:
        out.append(f"a shininess map does not change Cook-Torrance's roughness (materials {shown(found)}): "
                   "it is ignored there; set roughness instead")
    return out


def _material_maps(m: Material) -> tuple[str, ...]:
    """What `MaterialPlan.maps` lists: each texture map of `m` with its file, filter and wrap."""
    out = []
    if getattr(m, "diffuse_map", None) is not None:
        out.append(f"diffuse {m.diffuse_map.name} ({m.texture_filter}, {m.texture_wrap})")
    if getattr(m, "opacity_map", None) is not None:
        filt = "nearest" if m.texture_filter == "nearest" else "bilinear"
        out.append(f"opacity {m.opacity_map.name} (cut-out below {m.alpha_cutoff:g}; {filt}, {m.texture_wrap})")
    for field in surface_map_fields(m):
        name = SURFACE_MAP_NAMES[field]
        extra = f", x and y times {m.bump_scale:g}" if field == "normal_map" and m.bump_scale != 1.0 else ""
        if field == "normal_map" and _is_height_field(m.normal_map):
            name = "bump (a height field, as its normal map)"
            extra = f", heights times {m.bump_scale:g}" if m.bump_scale != 1.0 else ""
        out.append(f"{name} {getattr(m, field).name} ({m.texture_filter}, {m.texture_wrap}{extra})")
    return tuple(out)


def _is_height_field(path) -> bool:
    """Whether a normal map is grey (`scene.textures.is_grey`); False for a file validation reports as broken."""
    from rasterizer.scene.textures import TextureError, is_grey

    try:
        return is_grey(path)
    except TextureError:
        return False
