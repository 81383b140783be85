"""Explain a pixel: which triangle covers it, why, and how its colour was lit.

`explain(scene, x, y)` follows one pixel through the render, the slow and
plainly written way: it runs the render's own front end and plan (pack,
screen triangles, the kernel variant, the shading inputs: the very tables
the kernels read), then, at that pixel only, evaluates

  * visibility (the z-buffer; the scanline engine of seed
    003_86b2427b9f1716a8.txt picks the same triangle; the A-buffer of seed
    000_6513f72eb49251f1.txt): for every raster sample of the pixel, every screen
    triangle whose bounding box holds it, its three edge functions in the
    fixed-point screen space (`frontend.setup`), the top-left fill rule's
    verdict on each edge, its window depth; the nearest covering triangle,
    ties to the earlier one. With the A-buffer, the pixel's fragments (their
    coverage masks, depths at the pixel centre, opacities), which is the
    opaque cut, which are stored, dropped or hidden behind the cut, and the
    front-to-back over compositing with each fragment's share of the pixel;
  * shading (seed 004_e399e93550d2857a.txt's Phong reflection model, seed
    003_86b2427b9f1716a8.txt's attenuation and spot factor, as
    `shading.illumination` evaluates them): the point lit (the pixel for
    Phong shading, the three vertices for Gouraud, the face centroid for
    flat), its normal, V, and per light L, H, the cosines, attenuation, spot
    factor and fog or cue factor, and each term's value (emission, ambient,
    diffuse, specular, fog);
  * the pixel's colour: the samples through the render's supersampling
    filter (`passes.prepare.downsample`), in linear RGB and in 8-bit.

No formula is copied: edge functions, depth and barycentrics are
`visibility.edges`' leaves (through `visibility.zbuffer`), the colours are
`illumination.illuminate` called as the NumPy backend calls it, and each term
is `illuminate` again with the other terms switched off (its variant bits,
`shading.variants`, and zeroed table entries: an exact zero in place of a
term). What is written out here is the algorithm being explained, step by
step at one pixel: the nearest covering triangle; the A-buffer's cut, list
and capacity, and its over compositing, sample by sample in the Numba
kernel's order. So the final colour is the render's own arithmetic; the
terms are the same products summed in another order (their sum equals the
colour to rounding). tests/test_explain.py checks, on many scenes, that the
face, depth and linear colour equal `render`'s at the pixel (docs/explain.md).

Pixel coordinates are the output image's: x the column from the left, y the
row from the top, (0, 0) the top-left pixel, `Result.rgb[y, x]`. A raster
sample (i, j) of pixel (x, y) with s x s supersampling is the raster pixel
(x s + i, y s + j) of the s-times larger viewport, sampled at its centre.
Fixed-point coordinates are in 1/256 pixel of that raster
(`conventions.SUBPIXEL_BITS`), edge function values in (1/256 pixel)^2.

The ray cast pass (`visibility = "raycast"`) is not a rasterizer and is not
explained here.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from rasterizer.conventions import DEPTH_EMPTY, NO_FACE, PIXEL_CENTER_FIXED, SUBPIXEL_BITS, SUBPIXEL_SCALE
from rasterizer.jit import python_function

Vec3 = tuple[float, float, float]

#: The term names of `terms` dictionaries, in the order they are printed.
TERMS = ("emission", "ambient", "diffuse", "specular", "fog", "background")


# --------------------------------------------------------------------------
# The structured explanation


@dataclass(frozen=True)
class EdgeTest:
    """One edge's verdict at a sample point (`frontend.setup`: edge k runs from
    corner k+1 to corner k+2 of the oriented screen triangle)."""

    edge: int
    value: int  # E_k at the sample, (1/256 px)^2; > 0 inside
    bias: int  # the top-left rule's integer bias: 0 for a top or left edge, -1 otherwise
    kind: str  # "top", "left", "right" or "bottom"
    inside: bool  # E_k + bias >= 0

    @property
    def decision(self) -> str:
        if self.value > 0:
            return "inside (E > 0)"
        if self.value < 0:
            return "outside (E < 0)"
        if self.inside:
            return f"on the edge: a {self.kind} edge owns it (top-left rule), inside"
        return f"on the edge: a {self.kind} edge does not own it (top-left rule), outside"


@dataclass(frozen=True)
class TriangleAtSample:
    """A screen triangle tested at one sample point."""

    screen_triangle: int  # index into the frame's ScreenTriangles
    triangle: int  # packed (source) triangle id
    face: int  # face id, as `Result.face` reports it
    object: str
    material: str
    front: bool  # a front face (counter-clockwise in NDC)
    x: tuple[int, int, int]  # fixed-point corners, oriented (doubled area > 0)
    y: tuple[int, int, int]
    z: Vec3  # window depth of the corners
    area: int  # doubled signed area, (1/256 px)^2
    edges: tuple[EdgeTest, EdgeTest, EdgeTest]
    depth: float  # window depth at the sample (A-buffer: at the pixel centre, clamped)

    @property
    def covers(self) -> bool:
        return all(e.inside for e in self.edges)

    def label(self) -> str:
        side = "front" if self.front else "back"
        return (f"triangle {self.triangle} (face {self.face}, object {self.object!r}, material {self.material!r}, "
                f"{side} face; screen triangle {self.screen_triangle})")


@dataclass(frozen=True)
class LightTerms:
    """One light's share of the lighting at a point (view space)."""

    index: int  # the light's index in the scene's [[lights]]
    kind: str  # point, directional, spot
    L: Vec3  # unit vector toward the light
    distance: float | None  # to a point or spot light
    H: Vec3  # unit halfway vector (L + V) / |L + V|
    n_dot_l: float
    n_dot_h: float
    r_dot_v: float  # R = 2 (N.L) N - L, Phong's mirror direction
    attenuation: float  # 1 / (a0 + a1 d + a2 d^2); 1 for directional lights
    spot: float  # Warn's spot factor (times the smooth edge); 1 outside spot lights
    ambient: Vec3  # att spot ka Ia_i
    diffuse: Vec3  # att spot cue kd Id_i max(N.L, 0) (or the model's diffuse)
    specular: Vec3  # att spot cue W Is_i spec_i
    # The share of the light that reaches the point, from its shadow map
    # (`shading.shadow_lookup`; it scales diffuse and specular, not ambient);
    # None where the light casts no shadows.
    shadow: float | None = None


@dataclass(frozen=True)
class ShadingPoint:
    """The lighting equation evaluated at one view-space point
    (`shading.illumination.illuminate`)."""

    where: str  # "pixel", "vertex 12", "face 3 centroid"
    position: Vec3  # view space (camera at the origin)
    normal: Vec3  # the normal lit with: interpolated or given, sign of the facing applied
    N: Vec3  # that normal, unit (zero stays zero)
    V: Vec3  # unit vector toward the eye
    n_dot_v: float
    material_row: int
    material: str
    model: str
    back: bool  # lit as a back face (two-sided lighting: negated normal, back material)
    emission: Vec3
    global_ambient: Vec3  # ka Ia_global
    lights: tuple[LightTerms, ...]
    eye_distance: float
    fog_factor: float  # f(d); 1 without fog
    fog_apply: str  # "none", "blend" (OpenGL fog) or "cue" (depth cueing)
    rgb: Vec3  # illuminate's radiance, the render's value

    @property
    def terms(self) -> dict[str, Vec3]:
        """The point's radiance by term, as it reaches the image: with
        `fog_apply = "blend"` every term is scaled by f and the fog colour
        adds (1 - f) fog_color; their sum is `rgb` to rounding."""
        em = np.array(self.emission)
        amb = np.array(self.global_ambient) + sum((np.array(li.ambient) for li in self.lights), np.zeros(3))
        dif = sum((np.array(li.diffuse) for li in self.lights), np.zeros(3))
        spe = sum((np.array(li.specular) for li in self.lights), np.zeros(3))
        if self.model == "unlit":
            dif = dif + np.array(self._unlit_colour)
        fog = np.zeros(3)
        if self.fog_apply == "blend":
            f = self.fog_factor
            em, amb, dif, spe = f * em, f * amb, f * dif, f * spe
            fog = (1.0 - f) * np.array(self._fog_colour)
        out = {"emission": _vec(em), "ambient": _vec(amb), "diffuse": _vec(dif), "specular": _vec(spe),
               "fog": _vec(fog), "background": (0.0, 0.0, 0.0)}
        # Per light, as `render(..., aovs=("diffuse@0", ...))` names them.
        scale = self.fog_factor if self.fog_apply == "blend" else 1.0
        for li in self.lights:
            for name in ("ambient", "diffuse", "specular"):
                out[f"{name}@{li.index}"] = _vec(scale * np.array(getattr(li, name)))
        return out

    _unlit_colour: Vec3 = (0.0, 0.0, 0.0)  # kd, the colour of an "unlit" material
    _fog_colour: Vec3 = (0.0, 0.0, 0.0)
    # The vertex colour that replaced the material's kd here (interpolated for
    # a pixel, the face's mean for a centroid); None where there is none.
    vertex_color: Vec3 | None = None


@dataclass(frozen=True)
class SurfaceShading:
    """How a visible surface point got its colour in the scene's shading mode."""

    mode: str  # "phong", "gouraud" or "flat"
    points: tuple[ShadingPoint, ...]  # phong: the pixel; gouraud: the 3 vertices; flat: the face centroid
    weights: Vec3  # perspective-correct barycentrics of the sample in the source triangle
    terms: dict[str, Vec3]  # per term, interpolated as the colours are (Gouraud)
    rgb: Vec3  # linear radiance of the sample


@dataclass(frozen=True)
class Fragment:
    """One A-buffer fragment of a raster pixel (seed 000_6513f72eb49251f1.txt)."""

    triangle: TriangleAtSample  # edges at the pixel centre, depth at the centre (clamped)
    mask: int  # coverage bits, sample (si, sj) of the n x n grid is bit sj n + si
    coverage_edges: tuple[tuple[int, int, int], ...]  # E_0, E_1, E_2 at each coverage sample
    clamped: bool  # the centre lies outside: depth clamped to the triangle's own range
    opaque: bool
    alpha: float  # opacity (the material's, or its non-linear transparency factor)
    role: str  # "layer k", "opaque cut", "dropped (over capacity)", "hidden behind the cut"
    weight: float  # share of the raster pixel in compositing (0 unless composited)
    shading: SurfaceShading

    @property
    def depth(self) -> float:
        return self.triangle.depth


@dataclass(frozen=True)
class SampleExplanation:
    """One raster sample (one of the pixel's s x s supersamples)."""

    index: tuple[int, int]  # (i, j) inside the pixel
    raster: tuple[int, int]  # (column, row) of the raster (the s-times viewport)
    point: tuple[int, int]  # sample centre, fixed point
    candidates: tuple[TriangleAtSample, ...]  # triangles whose boxes hold it, in submission order
    visible: TriangleAtSample | None  # what the sample shows (A-buffer: its nearest fragment)
    depth: float  # inf where empty
    shading: SurfaceShading | None  # z-buffer and scanline: the visible surface's
    fragments: tuple[Fragment, ...] = ()  # A-buffer: every fragment, in (depth, triangle) order
    background_weight: float = 0.0  # A-buffer: the share the cut or background takes
    terms: dict[str, Vec3] = field(default_factory=dict)
    rgb: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class PixelExplanation:
    """Everything `explain` found at one pixel; `str()` prints it for a reader."""

    x: int
    y: int
    width: int
    height: int
    visibility: str  # the pass the plan chose
    visibility_reason: str
    shading_mode: str
    precision: str
    supersampling: int  # per axis
    coverage_samples: int  # A-buffer coverage samples per axis
    kernel_variant: str
    samples: tuple[SampleExplanation, ...]  # row-major over the s x s block
    triangle: int | None  # packed triangle `Result.face` reads (sample (s//2, s//2)), None where empty
    face: int  # `Result.face[y, x]`
    depth: float  # `Result.depth[y, x]`: the nearest sample's
    # The pixel's radiance by term (`TERMS`: their sum is rgb_linear, to
    # rounding) and per light ("diffuse@0": light 0's diffuse part).
    terms: dict[str, Vec3]
    rgb_linear: Vec3  # `Result.rgb[y, x]`
    rgb8: tuple[int, int, int] | None  # the 8-bit pixel; None where it depends on the whole image
    pruned_lights: tuple[tuple[int, str], ...]  # (scene index, why) of lights the plan dropped
    notes: tuple[str, ...] = ()

    @property
    def covered(self) -> bool:
        return self.face != NO_FACE

    def __str__(self) -> str:
        return "\n".join(_text_lines(self))

    def _repr_markdown_(self) -> str:
        return "```text\n" + str(self) + "\n```"


# --------------------------------------------------------------------------
# Explaining


def explain(scene, x: int, y: int, *, prune: bool = True, **overrides) -> PixelExplanation:
    """Explain pixel (x, y) (column, row from the top-left, as `Result.rgb[y, x]`)
    of `render(scene, prune=prune, **overrides)`: a Scene, a scene file's path
    or a scene dict, and the same overrides as `render`.

    Raises ValueError for a pixel outside the image or a ray-cast scene."""
    from rasterizer.passes import light_depth_pass, prepare
    from rasterizer.passes.frame import Frame, StageClock
    from rasterizer.passes.inputs import frame_shading_inputs
    from rasterizer.pipeline import _with_overrides, as_scene
    from rasterizer.plan import fit_clip_planes

    scene = fit_clip_planes(_with_overrides(as_scene(scene), overrides))
    settings = scene.render
    for name, value, limit in (("x", x, settings.width), ("y", y, settings.height)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"pixel {name} must be an integer, got {value!r}")
        if not 0 <= value < limit:
            raise ValueError(f"pixel ({x}, {y}) is outside the {settings.width}x{settings.height} image "
                             f"(x in 0..{settings.width - 1}, y in 0..{settings.height - 1})")
    x, y = int(x), int(y)
    # The NumPy front end: the same screen triangles as the Numba one, bit
    # for bit (tests/test_front_end.py), without compiling anything.
    numpy_scene = dataclasses.replace(scene, render=dataclasses.replace(settings, backend="numpy"))
    stats: dict = {"time": {}}
    frame = Frame(scene=numpy_scene, aovs=(), prune=prune, stats=stats, clock=StageClock(stats["time"], None))
    prepare.pack(frame)
    prepare.front_end(frame)
    prepare.choose(frame)
    render_plan = frame.plan
    if render_plan.visibility == "raycast":
        raise ValueError("explain follows the rasterizing passes (zbuffer, scanline, abuffer); this scene renders "
                         "with visibility = 'raycast'")
    # The shadow maps, as the render makes them (with the NumPy fill), when a light casts shadows.
    light_depth_pass.run(frame)
    inputs = frame_shading_inputs(frame)
    context = _Context(frame, inputs)
    s = settings.samples
    samples = []
    for j in range(s):
        for i in range(s):
            col, row = x * s + i, y * s + j
            if render_plan.visibility == "abuffer":
                samples.append(context.abuffer_sample((i, j), col, row, settings.coverage))
            else:
                samples.append(context.zbuffer_sample((i, j), col, row))
    rgb, depth, face, terms = _filter(frame, samples)
    centre = samples[(s // 2) * s + s // 2]
    notes = []
    if render_plan.visibility == "scanline":
        notes.append("the scanline engine picks the z-buffer's triangle at every pixel (docs/architecture.md, "
                     "'Near-ties on the scanline engine'), so its visibility is explained as the z-buffer's")
    rgb8 = _uint8(rgb, settings.output)
    if rgb8 is None:
        notes.append("the 8-bit value depends on the whole image (normalize or dither): read it from the render")
    return PixelExplanation(
        x=x, y=y, width=settings.width, height=settings.height, visibility=render_plan.visibility,
        visibility_reason=render_plan.visibility_reason, shading_mode=settings.shading,
        precision=settings.shading_precision, supersampling=s, coverage_samples=settings.coverage,
        kernel_variant=render_plan.kernel_variant, samples=tuple(samples),
        triangle=None if centre.visible is None else centre.visible.triangle, face=face, depth=depth, terms=terms,
        rgb_linear=rgb, rgb8=rgb8,
        pruned_lights=tuple((lp.index, lp.why) for lp in render_plan.lights if not lp.kept), notes=tuple(notes))


def _filter(frame, samples):
    """The pixel from its samples, through the render's own supersampling
    filter (`prepare.downsample`): (rgb, depth, face, terms)."""
    from rasterizer.passes import prepare

    s = frame.settings.samples
    packed = frame.packed
    tri = np.array([-1 if smp.visible is None else smp.visible.triangle for smp in samples]).reshape(s, s)

    def filtered(values: np.ndarray):
        block = dataclasses.replace(frame, rgb=values.reshape(s, s, 3), depth=np.array([smp.depth for smp in samples])
                                    .reshape(s, s), face=packed.faces_of(tri), normal=None)
        prepare.downsample(block)
        return block

    out = filtered(np.array([smp.rgb for smp in samples], dtype=np.float64))
    rgb = _vec(out.rgb.reshape(3))
    terms = {name: _vec(filtered(np.array([_term(smp.terms, name) for smp in samples])).rgb.reshape(3))
             for name in _term_names(smp.terms for smp in samples)}
    return rgb, float(out.depth.reshape(())), int(out.face.reshape(())), terms


def _uint8(rgb: Vec3, output) -> tuple[int, int, int] | None:
    """The 8-bit pixel of linear `rgb`, where it does not depend on the rest of the image."""
    if output.dither or output.range != "clamp":
        return None
    from rasterizer.image.write import display_uint8

    return tuple(int(v) for v in display_uint8(np.array([[rgb]], dtype=np.float64), output)[0, 0])


def _vec(a) -> Vec3:
    a = np.asarray(a, dtype=np.float64).reshape(3)
    return (float(a[0]), float(a[1]), float(a[2]))


def _edge_kind(ax: int, ay: int, bx: int, by: int) -> str:
    """Which side of the (clockwise-on-screen, y-down) triangle the edge a -> b is."""
    dx, dy = bx - ax, by - ay
    if dy == 0:
        return "top" if dx > 0 else "bottom"
    return "left" if dy < 0 else "right"


@lru_cache(maxsize=None)
def _plain(fn, precision: str):
    """A jitted leaf as plain Python (the NumPy backend's way), in `precision`."""
    from rasterizer.shading.float32 import for_precision

    return python_function(for_precision(fn, precision))


class _Context:
    """The frame, its shading inputs and the lookups every sample needs."""

    def __init__(self, frame, inputs):
        from rasterizer.shading.transparency import is_opaque

        self.frame = frame
        self.screen = frame.screen
        self.packed = frame.packed
        self.inputs = inputs
        self.materials = frame.packed.materials
        self.opaque_material = np.array([is_opaque(m) for m in self.materials])
        self.light_index = frame.plan.kept_lights
        self.triangle_back = inputs.back_rows("triangle")
        self.two_sided = bool((self.triangle_back >= 0).any())

    # ---- visibility -------------------------------------------------------

    def _candidates(self, bbox: np.ndarray, col: int, row: int) -> np.ndarray:
        """Screen triangles whose pixel box holds raster pixel (col, row), in submission order."""
        return np.flatnonzero((bbox[:, 0] <= col) & (col <= bbox[:, 1]) & (bbox[:, 2] <= row) & (row <= bbox[:, 3]))

    def _tested(self, t: int, px: int, py: int, depth: float) -> TriangleAtSample:
        from rasterizer.visibility.edges import edge_function

        edge = _plain(edge_function, "float64")
        sc = self.screen
        xs = tuple(int(v) for v in sc.x[t])
        ys = tuple(int(v) for v in sc.y[t])
        tests = []
        for k in range(3):
            a, b = (k + 1) % 3, (k + 2) % 3
            value = int(edge(np.int64(xs[a]), np.int64(ys[a]), np.int64(xs[b]), np.int64(ys[b]), np.int64(px),
                             np.int64(py)))
            bias = int(sc.bias[t, k])
            tests.append(EdgeTest(k, value, bias, _edge_kind(xs[a], ys[a], xs[b], ys[b]), value + bias >= 0))
        source = int(sc.source[t])
        face = int(self.packed.triangle_face[source])
        return TriangleAtSample(
            screen_triangle=int(t), triangle=source, face=face,
            object=self.packed.object_names[int(self.packed.face_object[face])],
            material=self.materials[int(self.packed.triangle_material[source])].name, front=bool(sc.front[t]),
            x=xs, y=ys, z=_vec(sc.z[t]), area=int(sc.area[t]), edges=tuple(tests), depth=float(depth))

    def zbuffer_sample(self, index, col: int, row: int) -> SampleExplanation:
        """The z-buffer at one raster pixel centre: every candidate's
        edges and depth, the nearest covering one (ties: the earlier triangle)."""
        from rasterizer.visibility.zbuffer import resolve_points

        px = (col << SUBPIXEL_BITS) + PIXEL_CENTER_FIXED
        py = (row << SUBPIXEL_BITS) + PIXEL_CENTER_FIXED
        ids = self._candidates(self.screen.bbox, col, row)
        cols, rows = np.full(len(ids), col, np.int64), np.full(len(ids), row, np.int64)
        depth = resolve_points(self.screen, ids, cols, rows)[0] if len(ids) else np.zeros(0)
        candidates = tuple(self._tested(int(t), px, py, d) for t, d in zip(ids, depth))
        covering = [c for c in candidates if c.covers]
        if not covering:
            bg = _vec(self.inputs.background)
            return SampleExplanation(index, (col, row), (px, py), candidates, None, DEPTH_EMPTY, None,
                                     terms=_background_terms(bg), rgb=bg)
        # Nearest depth, then the lower screen-triangle id (earlier in submission order).
        visible = min(covering, key=lambda c: (c.depth, c.screen_triangle))
        shading = self.shade_surface(visible.screen_triangle, col, row)
        return SampleExplanation(index, (col, row), (px, py), candidates, visible, visible.depth, shading,
                                 terms=shading.terms, rgb=shading.rgb)

    def abuffer_sample(self, index, col: int, row: int, n: int) -> SampleExplanation:
        """Seed 000_6513f72eb49251f1.txt's A-buffer at one raster pixel: every fragment (coverage
        mask over n x n samples, depth at the centre), the opaque cut, the
        stored list of at most `layers`, and front-to-back compositing."""
        from rasterizer.shading.transparency import fragment_opacity
        from rasterizer.visibility.abuffer import coverage_bbox
        from rasterizer.visibility.edges import edge_function, screen_depth

        edge = _plain(edge_function, "float64")
        depth_of = _plain(screen_depth, "float64")
        sc = self.screen
        px = (col << SUBPIXEL_BITS) + PIXEL_CENTER_FIXED
        py = (row << SUBPIXEL_BITS) + PIXEL_CENTER_FIXED
        ids = self._candidates(coverage_bbox(sc, n), col, row)
        step = SUBPIXEL_SCALE // n
        found = []  # (depth, screen id, TriangleAtSample, mask, coverage edges, clamped)
        candidates = []
        for t in ids:
            t = int(t)
            x, y, b = [int(v) for v in sc.x[t]], [int(v) for v in sc.y[t]], [int(v) for v in sc.bias[t]]
            mask, cov_edges, bit = 0, [], 0
            for sj in range(n):
                sy = (row << SUBPIXEL_BITS) + sj * step + step // 2
                for si in range(n):
                    sx = (col << SUBPIXEL_BITS) + si * step + step // 2
                    es = tuple(int(edge(*map(np.int64, (x[(k + 1) % 3], y[(k + 1) % 3], x[(k + 2) % 3],
                                                         y[(k + 2) % 3], sx, sy)))) for k in range(3))
                    cov_edges.append(es)
                    if all(es[k] + b[k] >= 0 for k in range(3)):
                        mask |= 1 << bit
                    bit += 1
            centre = [int(edge(*map(np.int64, (x[(k + 1) % 3], y[(k + 1) % 3], x[(k + 2) % 3], y[(k + 2) % 3],
                                               px, py)))) for k in range(3)]
            d = float(depth_of(*[np.int64(v) for v in centre], *sc.z[t], np.int64(sc.area[t])))
            # Carpenter's A-buffer takes the depth at the pixel centre; a centre
            # outside the triangle extrapolates, clamped to its own depth range.
            clamped = min(centre) < 0
            if clamped:
                d = float(min(max(d, float(sc.z[t].min())), float(sc.z[t].max())))
            tested = self._tested(t, px, py, d)
            candidates.append(tested)
            if mask:
                found.append((d, t, tested, mask, tuple(cov_edges), clamped))
        found.sort(key=lambda f: (f[0], f[1]))
        full = (1 << (n * n)) - 1
        opaque = [bool(self.opaque_material[self.packed.triangle_material[f[2].triangle]]) for f in found]
        cut = next((k for k, f in enumerate(found) if opaque[k] and f[3] == full), None)
        layers = self.frame.settings.layers
        roles = []
        for k in range(len(found)):
            if cut is not None and k > cut:
                roles.append("hidden behind the cut")
            elif k == cut:
                roles.append("opaque cut")
            elif k < layers:
                roles.append(f"layer {k}")
            else:
                roles.append("dropped (over capacity)")
        shaded = [self.shade_surface(f[1], col, row) for f in found]
        alpha = [0.0] * len(found)
        if found:
            from rasterizer.visibility.zbuffer import resolve_points

            ts = np.array([f[1] for f in found])
            _, bary, source = resolve_points(sc, ts, np.full(len(ts), col), np.full(len(ts), row))
            alpha = [float(a) for a in fragment_opacity(source, bary, self.inputs, self.materials)]
        # Front-to-back over per coverage sample (seed 000_6513f72eb49251f1.txt): a fragment adds
        # T_s alpha c to every sample s it covers and leaves T_s (1 - alpha);
        # the cut (or the background) takes what is left; the pixel is the mean.
        n_samples = n * n
        trans = [1.0] * n_samples
        weights = [0.0] * len(found)
        rgb = np.zeros(3)
        names = _term_names([sh.terms for sh in shaded])
        terms = {name: np.zeros(3) for name in names}
        for k, f in enumerate(found):
            if not roles[k].startswith("layer"):
                continue
            c = shaded[k].rgb
            ct = shaded[k].terms
            for s_ in range(n_samples):
                if (f[3] >> s_) & 1:
                    w = trans[s_] * alpha[k]
                    for ch in range(3):
                        rgb[ch] += w * c[ch]
                    for name in names:
                        terms[name] += w * np.array(_term(ct, name))
                    trans[s_] -= w
                    weights[k] += w
        rest = 0.0
        for s_ in range(n_samples):
            rest += trans[s_]
        if cut is not None:
            behind, behind_terms = shaded[cut].rgb, shaded[cut].terms
            weights[cut] = rest
        else:
            behind = _vec(self.inputs.background)
            behind_terms = _background_terms(behind)
        for ch in range(3):
            rgb[ch] += rest * behind[ch]
        for name in names:
            terms[name] += rest * np.array(_term(behind_terms, name))
        rgb = rgb / n_samples
        fragments = tuple(
            Fragment(triangle=f[2], mask=f[3], coverage_edges=f[4], clamped=f[5], opaque=opaque[k], alpha=alpha[k],
                     role=roles[k], weight=weights[k] / n_samples, shading=shaded[k])
            for k, f in enumerate(found))
        stored = [fr for fr in fragments if fr.role.startswith("layer")]
        nearest = stored[0] if stored else (fragments[cut] if cut is not None else None)
        return SampleExplanation(
            index, (col, row), (px, py), tuple(candidates), None if nearest is None else nearest.triangle,
            DEPTH_EMPTY if nearest is None else nearest.depth, None, fragments=fragments,
            background_weight=rest / n_samples, terms={k: _vec(v / n_samples) for k, v in terms.items()},
            rgb=_vec(rgb))

    # ---- shading ----------------------------------------------------------

    def shade_surface(self, t: int, col: int, row: int) -> SurfaceShading:
        """The visible surface of screen triangle t at raster pixel (col, row),
        shaded as `shading.shade`'s NumPy path shades it."""
        from rasterizer.shading.illumination import facing
        from rasterizer.visibility.edges import mix3
        from rasterizer.visibility.zbuffer import resolve_points

        s = self.inputs
        _, bary, source = resolve_points(self.screen, np.array([t]), np.array([col]), np.array([row]))
        src = int(source[0])
        front = np.array([bool(self.screen.front[t])])
        back_row = self.triangle_back[src:src + 1]
        corners = s.triangles[src]
        mode = self.frame.settings.shading
        weights = _vec(bary[0])
        if mode == "phong":
            # Lighting starts here, in the shading precision (`shade_kernels.surface_point`).
            w = bary.astype(s.dtype)
            mix = _plain(mix3, "float64")
            w0, w1, w2 = w[:, 0:1], w[:, 1:2], w[:, 2:3]
            p, n = s.positions, s.normals
            pos = mix(w0, w1, w2, p[corners[0]][None], p[corners[1]][None], p[corners[2]][None])
            nrm = mix(w0, w1, w2, n[corners[0]][None], n[corners[1]][None], n[corners[2]][None])
            sign, mat = _plain(facing, s.precision)(front, s.triangle_material[src:src + 1], back_row)
            color = None
            if s.colored:
                # Interpolated as `shade_kernels.surface_color` does.
                c = s.colors_of("vertex")
                color = mix(w0, w1, w2, c[corners[0]][None], c[corners[1]][None], c[corners[2]][None])[0]
            if s.textured:
                # Times the material's diffuse map there, as the render's colour factors.
                from rasterizer.shading.shade import texture_factors

                color = texture_factors(bary, np.array([src]), corners[None], mat, s.textures, color[None])[0]
            nrm = nrm * sign[:, None]
            surface = None
            if s.surface_mapped:
                # The surface maps' factors and bent normal there (`shade.surface_inputs`).
                from rasterizer.shading.shade import surface_inputs

                factors, nrm = surface_inputs(bary, np.array([src]), corners[None], mat, sign, s.textures, nrm)
                surface = factors[0]
            point = self.light_point("pixel", pos[0], nrm[0], int(mat[0]), bool(sign[0] < 0), color, surface)
            return SurfaceShading(mode, (point,), weights, point.terms, point.rgb)
        sign, _ = _plain(facing, "float64")(front, 0, back_row)
        back = bool(sign[0] < 0)
        if mode == "gouraud":
            points = tuple(self._vertex_point(int(v), back) for v in corners)
            mix = _plain(mix3, "float64")
            w = bary
            rgb = mix(w[:, 0:1], w[:, 1:2], w[:, 2:3], *[np.array([pt.rgb]) for pt in points])
            terms = {name: _vec(mix(w[:, 0:1], w[:, 1:2], w[:, 2:3], *[np.array([_term(pt.terms, name)])
                                                                        for pt in points]))
                     for name in _term_names(pt.terms for pt in points)}
            return SurfaceShading(mode, points, weights, terms, _vec(rgb))
        if mode == "flat":
            f = int(s.triangle_face[src])
            point = self._face_point(f, back)
            return SurfaceShading(mode, (point,), weights, point.terms, point.rgb)
        raise ValueError(f"unknown shading mode {mode!r}")

    def _vertex_point(self, v: int, back: bool) -> ShadingPoint:
        """Gouraud's lit vertex (`shade._vertex_colours`): its back colour only
        when something is two-sided (else back faces take the front colours)."""
        s = self.inputs
        m = int(s.vertex_material[v])
        color = s.colors_of("vertex")[v] if s.colored else None
        if back and self.two_sided:
            rows = s.back_rows("vertex")
            m = int(rows[v]) if rows[v] >= 0 else m
            return self.light_point(f"vertex {v}", s.positions[v], -s.normals[v], m, True, color)
        return self.light_point(f"vertex {v}", s.positions[v], s.normals[v], m, False, color)

    def _face_point(self, f: int, back: bool) -> ShadingPoint:
        """Flat shading's lit face centroid (`shade._face_colours`)."""
        s = self.inputs
        m = int(s.face_material[f])
        color = s.colors_of("face")[f] if s.colored else None
        if back and self.two_sided:
            rows = s.back_rows("face")
            m = int(rows[f]) if rows[f] >= 0 else m
            return self.light_point(f"face {f} centroid", s.face_centroids[f], -s.face_normals[f], m, True, color)
        return self.light_point(f"face {f} centroid", s.face_centroids[f], s.face_normals[f], m, False, color)

    def light_point(self, where: str, p, n, m: int, back: bool, color=None, surface=None) -> ShadingPoint:
        """`illuminate` at view-space point p with normal n and material row m,
        and each of its terms alone (the others switched off); `color`: the
        point's kd factor (vertex colours, `pack`), or None; `surface`: its 7
        factors of ka, ks and the shininess (`shading.surface_maps`), or None."""
        from rasterizer.shading import fog as fg
        from rasterizer.shading import models as md
        from rasterizer.shading import tables as tb
        from rasterizer.shading import variants as vr
        from rasterizer.shading.illumination import illuminate

        s = self.inputs
        dtype, precision = s.dtype, s.precision
        illum = _plain(illuminate, precision)
        mats, lights, ga, env, variant = s.materials, s.lights, s.ambient(), s.env(), int(s.variant)
        pa = [np.array([v], dtype=dtype) for v in np.asarray(p, dtype=dtype)]
        na = [np.array([v], dtype=dtype) for v in np.asarray(n, dtype=dtype)]
        zero3 = np.zeros(3, dtype=dtype)
        ca = None if color is None else tuple(np.array([v], dtype=dtype) for v in np.asarray(color, dtype=dtype))
        # Every evaluation reads the vertex colour as the render did (the bit is no term's).
        colour_bit = variant & vr.VERTEX_COLOR if ca is not None else 0
        # And the surface maps' factors (no term's bit either).
        sa = None if surface is None else tuple(np.array([v], dtype=dtype) for v in np.asarray(surface, dtype=dtype))
        colour_bit |= variant & vr.SURFACE_MAPS if sa is not None else 0
        # Per light the share of it that reaches p (L, 1), from the render's
        # shadow maps; None where no light casts shadows. Every evaluation
        # with a light in it is shadowed as the render's was.
        shadow = s.shadow_factors(np.stack(pa, axis=1), np.stack(na, axis=1))
        shadow_bit = variant & vr.SHADOWS if shadow is not None else 0

        def lit(mat_table, light_table, ambient, bits, light_shadow=shadow) -> Vec3:
            r, g, b = illum(*pa, *na, mat_table, m, light_table, ambient[0], ambient[1], ambient[2], env,
                            bits | colour_bit | shadow_bit, light_shadow, ca, sa)
            return _vec([np.asarray(r).reshape(-1)[0], np.asarray(g).reshape(-1)[0], np.asarray(b).reshape(-1)[0]])

        def without(columns, table=mats, row=m, value=0.0):
            out = table.copy()
            for c in columns:
                out[row, c:c + 3] = value
            return out

        no_diffuse = without([tb.M_DIFFUSE])
        model = {tag: name for name, tag in md.MODEL_TAGS.items()}[int(mats[m, tb.M_MODEL])]
        fog_on = bool(variant & vr.FOG) and int(env[tb.E_FOG_MODE]) != fg.FOG_NONE
        apply = "none"
        if fog_on:
            apply = {tag: name for name, tag in fg.FOG_APPLY_TAGS.items()}[int(env[tb.E_FOG_APPLY])]
        cue_bits = vr.FOG if apply == "cue" else 0

        total = lit(mats, lights, ga, variant)
        # Each term alone: the variant's other bits off, and diffuse (which no
        # bit switches off) zeroed in a copy of the material row where it
        # must not add: exact zeros in place of the other terms.
        emission = lit(no_diffuse, lights, ga, variant & vr.EMISSION)
        unlit_colour = (0.0, 0.0, 0.0)
        global_ambient = (0.0, 0.0, 0.0)
        light_terms = []
        if model == "unlit":
            unlit_colour = lit(mats, lights, ga, 0)  # "unlit" is kd (+ emission)
        else:
            global_ambient = lit(mats, lights, ga, variant & vr.AMBIENT)
        # View-space vectors, for the reader (float64; the terms above are the render's).
        unit = _plain(md.unit, "float64")
        p64, n64 = np.asarray(p, dtype=np.float64), np.asarray(n, dtype=np.float64)
        N = np.array(unit(*[np.array([v]) for v in n64])[:3]).reshape(3)
        if env[tb.E_VIEWER] == tb.VIEWER_INFINITE:
            V = np.array([0.0, 0.0, 1.0])
        else:
            V = np.array(unit(*[np.array([-v]) for v in p64])[:3]).reshape(3)
        if model != "unlit" and variant & vr.LIGHTS:
            factor_bits = variant & (vr.ATTENUATION | vr.SPOT)
            for i in range(lights.shape[0]):
                one = lights[i:i + 1]
                one_shadow = None if shadow is None else shadow[i:i + 1]
                kind = {tag: name for name, tag in tb.LIGHT_TAGS.items()}[int(one[0, tb.L_TYPE])]
                # att and spot alone: a light of unit ambient only, on a material of unit ka only.
                probe_light = without([tb.L_AMBIENT], one, 0, 1.0)
                probe_light = without([tb.L_DIFFUSE, tb.L_SPECULAR], probe_light, 0, 0.0)
                probe_mat = without([tb.M_AMBIENT], no_diffuse, m, 1.0)
                att = lit(probe_mat, probe_light, zero3, vr.LIGHTS | vr.AMBIENT | (variant & vr.ATTENUATION))[0]
                spot = lit(probe_mat, probe_light, zero3, vr.LIGHTS | vr.AMBIENT | (variant & vr.SPOT))[0]
                ambient = lit(no_diffuse, one, zero3, vr.LIGHTS | factor_bits | (variant & vr.AMBIENT), one_shadow)
                diffuse = lit(mats, one, zero3, vr.LIGHTS | factor_bits | cue_bits, one_shadow)
                spec_bits = vr.SPECULAR | vr.COOK_TORRANCE | vr.NORMALIZED | vr.FRESNEL_WEIGHT
                specular = lit(no_diffuse, one, zero3, vr.LIGHTS | factor_bits | cue_bits | (variant & spec_bits),
                               one_shadow)
                casts = shadow is not None and one[0, tb.L_SHADOW_VIEWS] > 0
                if kind == "directional":
                    L, distance = -np.array(one[0, tb.L_DIRECTION:tb.L_DIRECTION + 3], dtype=np.float64), None
                else:
                    q = np.array(one[0, tb.L_POSITION:tb.L_POSITION + 3], dtype=np.float64) - p64
                    ux, uy, uz, length = unit(*[np.array([v]) for v in q])
                    L, distance = np.array([ux, uy, uz]).reshape(3), float(np.asarray(length).reshape(-1)[0])
                H = np.array(unit(*[np.array([v]) for v in L + V])[:3]).reshape(3)
                n_dot_l = float(N @ L)
                R = 2.0 * n_dot_l * N - L
                light_terms.append(LightTerms(
                    index=int(self.light_index[i]), kind=kind, L=_vec(L), distance=distance, H=_vec(H),
                    n_dot_l=n_dot_l, n_dot_h=float(N @ H), r_dot_v=float(R @ V), attenuation=att, spot=spot,
                    ambient=ambient, diffuse=diffuse, specular=specular,
                    shadow=float(np.asarray(shadow[i]).reshape(-1)[0]) if casts else None))
        dist = float(_plain(fg.eye_distance, "float64")(*p64))
        f = 1.0
        if fog_on:
            fog_factor = _plain(fg.fog_factor, "float64")
            f = float(fog_factor(np.array([dist]), int(env[tb.E_FOG_MODE]), float(env[tb.E_FOG_FRONT]),
                                 float(env[tb.E_FOG_BACK]), float(env[tb.E_FOG_DENSITY]))[0])
        return ShadingPoint(
            where=where, position=_vec(p64), normal=_vec(n64), N=_vec(N), V=_vec(V), n_dot_v=float(N @ V),
            material_row=m, material=self.materials[m].name, model=model, back=back, emission=emission,
            global_ambient=global_ambient, lights=tuple(light_terms), eye_distance=dist, fog_factor=f,
            fog_apply=apply, rgb=total, _unlit_colour=unlit_colour,
            _fog_colour=_vec(env[tb.E_FOG_COLOR:tb.E_FOG_COLOR + 3]),
            vertex_color=None if color is None else _vec(np.asarray(color, dtype=np.float64)))


def _term(terms: dict, name: str) -> Vec3:
    """A term's value; zero where the point has no such term (a light that lit
    another fragment but not this one's unlit material, say)."""
    return terms.get(name, (0.0, 0.0, 0.0))


def _term_names(dicts) -> list[str]:
    """`TERMS`, then every per-light term any of `dicts` has, by light and term."""
    extra = {name for d in dicts for name in d if name not in TERMS}
    return list(TERMS) + sorted(extra, key=lambda n: (int(n.split("@")[1]), n))


def _background_terms(bg: Vec3) -> dict[str, Vec3]:
    terms = {name: (0.0, 0.0, 0.0) for name in TERMS}
    terms["background"] = bg
    return terms


# --------------------------------------------------------------------------
# Text


def _f(v: float) -> str:
    return f"{v + 0.0:.6g}"  # + 0.0: no "-0"


def _v(v) -> str:
    return "(" + ", ".join(_f(float(c)) for c in v) + ")"


def _triangle_lines(tri: TriangleAtSample, indent: str) -> list[str]:
    lines = [f"{indent}{tri.label()}",
             f"{indent}  corners (1/256 px): " + ", ".join(f"({a}, {b})" for a, b in zip(tri.x, tri.y))
             + f"; doubled area {tri.area}"]
    for e in tri.edges:
        a, b = (e.edge + 1) % 3, (e.edge + 2) % 3
        lines.append(f"{indent}  edge {e.edge} (corner {a} -> {b}, {e.kind}): E = {e.value}, bias {e.bias}: "
                     f"{e.decision}")
    return lines


def _shading_lines(sh: SurfaceShading, indent: str) -> list[str]:
    where = {"phong": "lit at the pixel", "gouraud": "lit at the vertices, colours interpolated",
             "flat": "lit once per face, at its centroid"}[sh.mode]
    lines = [f"{indent}shading {sh.mode} ({where}); barycentrics {_v(sh.weights)}"]
    for pt in sh.points:
        side = ", back face: negated normal, back material" if pt.back else ""
        lines.append(f"{indent}  {pt.where}: p = {_v(pt.position)}, material {pt.material!r} ({pt.model}){side}")
        if pt.vertex_color is not None:
            lines.append(f"{indent}    vertex colour (linear) {_v(pt.vertex_color)} in place of the material's kd")
        lines.append(f"{indent}    N = {_v(pt.N)}, V = {_v(pt.V)}, N.V = {_f(pt.n_dot_v)}")
        lines.append(f"{indent}    emission {_v(pt.emission)}, ka Ia_global {_v(pt.global_ambient)}")
        for li in pt.lights:
            where_l = f", d = {_f(li.distance)}" if li.distance is not None else ""
            lines.append(f"{indent}    light {li.index} ({li.kind}): L = {_v(li.L)}{where_l}, H = {_v(li.H)}")
            lines.append(f"{indent}      N.L = {_f(li.n_dot_l)}, N.H = {_f(li.n_dot_h)}, R.V = {_f(li.r_dot_v)}, "
                         f"attenuation {_f(li.attenuation)}, spot {_f(li.spot)}")
            if li.shadow is not None:
                lines.append(f"{indent}      shadow map: {_f(li.shadow)} of the light reaches p "
                             "(scales its diffuse and specular)")
            lines.append(f"{indent}      ambient {_v(li.ambient)}, diffuse {_v(li.diffuse)}, "
                         f"specular {_v(li.specular)}")
        if pt.fog_apply != "none":
            lines.append(f"{indent}    eye distance {_f(pt.eye_distance)}, fog factor f = {_f(pt.fog_factor)} "
                         f"({pt.fog_apply})")
        lines.append(f"{indent}    radiance {_v(pt.rgb)}")
    return lines


def _text_lines(e: PixelExplanation) -> list[str]:
    s = e.supersampling
    head = (f"pixel ({e.x}, {e.y}) of {e.width}x{e.height} (x right, y down from the top-left pixel): "
            f"visibility {e.visibility} ({e.visibility_reason}), shading {e.shading_mode}, kernel {e.kernel_variant}")
    if e.precision != "float64":
        head += f", lit in {e.precision}"
    lines = [head]
    if s > 1:
        lines.append(f"{s}x{s} supersamples; the image keeps the box mean of their colours, the nearest depth and "
                     f"the face of sample ({s // 2}, {s // 2})")
    for smp in e.samples:
        px, py = smp.point
        lines.append(f"sample {smp.index} = raster pixel {smp.raster}, centre ({px}, {py}) in 1/256 px "
                     f"= ({px / SUBPIXEL_SCALE:g}, {py / SUBPIXEL_SCALE:g}) raster px")
        covering = [c for c in smp.candidates if c.covers]
        lines.append(f"  {len(smp.candidates)} triangle(s) have it in their box, {len(covering)} cover its centre")
        if smp.fragments:
            lines += _fragment_lines(smp, e.coverage_samples)
        elif smp.visible is None:
            for c in smp.candidates[:4]:
                lines += _triangle_lines(c, "  not covering: ")
            if len(smp.candidates) > 4:
                lines.append(f"  ... and {len(smp.candidates) - 4} more not covering")
            lines.append(f"  empty: background {_v(smp.rgb)}")
            continue
        if smp.shading is not None:
            lines.append(f"  visible (nearest covering, ties to the earlier triangle), depth {_f(smp.depth)}:")
            lines += _triangle_lines(smp.visible, "    ")
            for c in covering:
                if c.screen_triangle != smp.visible.screen_triangle:
                    lines.append(f"    hidden: triangle {c.triangle} ({c.object!r}) at depth {_f(c.depth)}")
            lines += _shading_lines(smp.shading, "  ")
        elif smp.visible is None and not smp.fragments:
            lines.append(f"  empty: background {_v(smp.rgb)}")
        lines.append(f"  sample colour {_v(smp.rgb)}")
    lines.append("terms (linear, their sum is the colour): "
                 + ", ".join(f"{k} {_v(e.terms[k])}" for k in TERMS if any(e.terms[k]) or k in ("ambient", "diffuse")))
    if e.pruned_lights:
        lines.append("lights the plan dropped: " + "; ".join(f"light {i}: {why}" for i, why in e.pruned_lights))
    tri = "nothing (background)" if e.triangle is None else f"triangle {e.triangle}, face {e.face}"
    lines.append(f"pixel: {tri}, depth {_f(e.depth)}")
    rgb8 = "" if e.rgb8 is None else f", 8-bit {e.rgb8}"
    lines.append(f"final colour: linear {_v(e.rgb_linear)}{rgb8}")
    for note in e.notes:
        lines.append(f"note: {note}")
    return lines


def _fragment_lines(smp: SampleExplanation, n: int) -> list[str]:
    lines = [f"  A-buffer fragments in (depth, triangle) order, coverage {n}x{n} samples:"]
    for k, fr in enumerate(smp.fragments):
        bits = "".join("#" if (fr.mask >> b) & 1 else "." for b in range(n * n))
        rows = "/".join(bits[r * n:(r + 1) * n] for r in range(n))
        kind = "opaque" if fr.opaque else f"alpha {_f(fr.alpha)}"
        clamp = " (centre outside: clamped)" if fr.clamped else ""
        lines.append(f"   {k}. {fr.role}: depth {_f(fr.depth)}{clamp}, mask {rows}, {kind}, colour "
                     f"{_v(fr.shading.rgb)}, share of the pixel {_f(fr.weight)}")
        lines += _triangle_lines(fr.triangle, "      ")
        if fr.role.startswith("layer") or fr.role == "opaque cut":
            lines += _shading_lines(fr.shading, "      ")
    has_cut = any(fr.role == "opaque cut" for fr in smp.fragments)
    if not has_cut:
        lines.append(f"  no opaque cut: the background takes {_f(smp.background_weight)} of the pixel")
    lines.append("  composited front to back with the over operator, per coverage sample")
    return lines


__all__ = ["explain", "PixelExplanation", "SampleExplanation", "TriangleAtSample", "EdgeTest", "Fragment",
           "SurfaceShading", "ShadingPoint", "LightTerms", "TERMS"]
