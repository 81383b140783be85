"""The validated scene: frozen dataclasses, every value already checked.

These are what `load_scene` and `scene_from_dict` return (DESIGN section 4).
Nothing here validates; `rasterizer.scene.validate` builds them from a dict
and guarantees the invariants stated in each docstring. Colours are linear
RGB; positions and directions are world space (right-handed, y up).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import numpy as np

Vec3 = tuple[float, float, float]

VISIBILITY_METHODS = ("auto", "scanline", "zbuffer", "abuffer", "raycast")
SHADING_MODES = ("flat", "gouraud", "phong")
REFLECTION_MODELS = (
    "unlit",
    "lambert",
    "phong",
    "blinn-phong",
    "phong-normalized",
    "blinn-phong-normalized",
    "cook-torrance",
)
LIGHT_TYPES = ("point", "directional", "spot")
ENCODINGS = ("srgb", "gamma", "linear")
RANGES = ("clamp", "normalize")
TONES = ("none", "reinhard")
DITHERS = ("ordered", "noise")  # dither = true means "ordered"; false means none
BITS = (8, 16)
BACKENDS = ("numba", "numpy")
#: The float type lighting is computed in (geometry, coverage and depth stay int64 / float64).
SHADING_PRECISIONS = ("float64", "float32")
PROJECTIONS = ("perspective", "orthographic")
PRIMITIVES = ("sphere", "uv-sphere", "cube", "plane", "teapot")
# Lighting options (docs/scene-format.md, "Lighting options").
VIEWERS = ("local", "infinite")  # OpenGL's GL_LIGHT_MODEL_LOCAL_VIEWER true / false
FOG_MODES = ("linear", "exp", "exp2")  # OpenGL's GL_FOG_MODE
FOG_APPLY = ("blend", "cue")  # OpenGL fog / seed 000 and 003 depth cueing
DISTRIBUTIONS = ("ggx", "beckmann")  # Cook-Torrance microfacet distribution D
SPECULAR_WEIGHTS = ("constant", "fresnel")  # seed 003's W(theta): ks, or Schlick with F0 = ks
#: Shadow-map sides a scene may ask for, and the largest percentage-closer filter radius.
SHADOW_MAP_MIN, SHADOW_MAP_MAX = 16, 8192
SHADOW_PCF_MAX = 4


@dataclass(frozen=True)
class OutputSettings:
    """How linear radiance becomes 8- or 16-bit pixels (seed 000's image pipeline).

    In order: exposure (rgb * 2**exposure), tone curve, range (clamp or
    normalize, seed 003), transfer curve (encoding), dither, quantization.
    """

    encoding: str = "srgb"  # one of ENCODINGS
    gamma: float = 2.2  # used when encoding == "gamma"; > 0
    dither: bool | str = False  # False, True (= "ordered"), or one of DITHERS
    range: str = "clamp"  # one of RANGES; normalize divides by the maximum (seed 003)
    exposure: float = 0.0  # stops: rgb * 2**exposure before the tone curve; finite, |exposure| <= 64
    tone: str = "none"  # one of TONES; reinhard is x / (1 + x) per channel
    bits: int = 8  # one of BITS: bits per channel of a PNG
    dither_seed: int = 0  # >= 0; seeds dither = "noise"


@dataclass(frozen=True)
class RenderSettings:
    width: int = 640  # 1 .. MAX_IMAGE_SIDE
    height: int = 480
    background: Vec3 = (0.0, 0.0, 0.0)
    visibility: str = "auto"  # one of VISIBILITY_METHODS
    shading: str = "phong"  # one of SHADING_MODES
    samples: int = 1  # supersampling per axis, >= 1
    backend: str = "numba"  # one of BACKENDS
    layers: int = 8  # A-buffer: fragments kept per pixel in front of the nearest opaque one
    coverage: int = 1  # A-buffer: coverage samples per axis (1, 2, 4 or 8), 1 = pixel centre
    output: OutputSettings = field(default_factory=OutputSettings)
    two_sided: bool = False  # OpenGL's GL_LIGHT_MODEL_TWO_SIDE: back faces lit with -N
    viewer: str = "local"  # one of VIEWERS; infinite: V = (0, 0, 1) in view space
    shading_precision: str = "float64"  # one of SHADING_PRECISIONS (`shading.float32`)
    # Shadows (docs/scene-format.md, "Shadows"; rasterizer/passes/light_depth_pass.py): whether every
    # light casts them (a light's own `shadows` key overrides), the depth map's side in texels, the
    # depth bias in texels (constant and times tan of the light's incidence angle), and the
    # percentage-closer filter's radius in texels (0: one tap, hard; r: (2r + 1)^2 taps).
    shadows: bool = False
    shadow_map_size: int = 1024  # SHADOW_MAP_MIN .. SHADOW_MAP_MAX
    shadow_bias: float = 1.0  # >= 0, texels
    shadow_slope_bias: float = 1.0  # >= 0, texels per unit of tan(incidence)
    shadow_pcf: int = 0  # 0 .. SHADOW_PCF_MAX


@dataclass(frozen=True)
class Camera:
    projection: str = "perspective"  # one of PROJECTIONS
    position: Vec3 = (0.0, 0.0, 5.0)
    look_at: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)  # not parallel to look_at - position
    fov: float = 45.0  # vertical field of view in degrees, 0 < fov < 180
    height: float = 2.0  # orthographic: world-space height of the view, > 0
    near: float = 0.1  # 0 < near < far (orthographic: near may be <= 0)
    far: float = 100.0
    # The clip planes a render may widen to contain the scene's bounds
    # (`plan.fit_clip_planes`): those a scene file leaves unset. A Camera
    # built in Python keeps the planes it is given unless it names them here.
    fit: tuple[str, ...] = ()


@dataclass(frozen=True)
class Light:
    """One light, with OpenGL's separate ambient, diffuse and specular colours.

    `color` in a scene file sets diffuse and specular (ambient stays 0, as
    OpenGL's GL_LIGHT0); the separate keys override it. `direction` is the way
    the light travels (from the light toward the scene), unit length.
    """

    type: str  # one of LIGHT_TYPES
    position: Vec3 | None = None  # point and spot lights
    direction: Vec3 | None = None  # directional and spot lights, normalized
    ambient: Vec3 = (0.0, 0.0, 0.0)
    diffuse: Vec3 = (1.0, 1.0, 1.0)
    specular: Vec3 = (1.0, 1.0, 1.0)
    attenuation: Vec3 = (1.0, 0.0, 0.0)  # a0 + a1 d + a2 d^2, each >= 0, not all 0
    cutoff: float = 180.0  # spot: cone half-angle in degrees, [0, 90] or 180
    exponent: float = 0.0  # spot: cos^exponent falloff, [0, 128]
    # Spot: an optional smooth edge; full strength inside inner_cutoff,
    # smoothstep to 0 at cutoff (degrees, inner_cutoff < cutoff <= 90).
    inner_cutoff: float | None = None
    # Whether it casts shadows; None: as `[render] shadows` says.
    shadows: bool | None = None
    # A sample of an area light (`scene.area_lights`: validation replaces an
    # area light by its samples, spots with these set): the [[lights]] index
    # of the area light, this sample's number and the light's sample count.
    area_light: int | None = None
    area_sample: int = 0
    area_samples: int = 0
    # The side of this light's shadow maps; None: `[render] shadow_map_size`.
    shadow_map_size: int | None = None


@dataclass(frozen=True)
class Material:
    """OpenGL-style material. Defaults are OpenGL's glMaterial defaults."""

    name: str
    model: str = "blinn-phong"  # one of REFLECTION_MODELS
    ambient: Vec3 = (0.2, 0.2, 0.2)
    diffuse: Vec3 = (0.8, 0.8, 0.8)
    specular: Vec3 = (0.0, 0.0, 0.0)
    shininess: float = 0.0  # >= 0
    emission: Vec3 = (0.0, 0.0, 0.0)
    opacity: float = 1.0  # [0, 1]; scene key `kt` sets 1 - kt (seed 000's transmission coefficient)
    # Seed 000's non-linear transparency factor (min, max, power): the
    # transparency is min + (max - min) (1 - (1 - |Nz|)^power), so a surface
    # seen face-on is `max` transparent and thickens toward `min` at its
    # silhouette; it replaces `opacity` when given.
    transparency: tuple[float, float, float] | None = None
    # Lighting options (docs/scene-format.md, "Lighting options"; shading/models.py).
    two_sided: bool = False  # back faces of objects with this material are lit with -N
    specular_weight: str = "constant"  # Phong family: one of SPECULAR_WEIGHTS (seed 003's W(theta))
    distribution: str = "ggx"  # cook-torrance: one of DISTRIBUTIONS
    roughness: float | None = None  # cook-torrance: alpha in (0, 1]; None: sqrt(2 / (shininess + 2))
    fresnel_f0: Vec3 | None = None  # cook-torrance: Schlick's F0, each in [0, 1]; None: `specular`
    # Textures (docs/scene-format.md, "Textures"; scene.textures): the diffuse colour map, a
    # resolved image path (scene key `diffuse_map`, MTL `map_Kd`) whose linear colour
    # multiplies kd; how texture coordinates outside [0, 1] read it and how it is filtered;
    # a scale and offset applied to the coordinates first (MTL `-s`, `-o`): u' = s u + o.
    diffuse_map: Path | None = None
    texture_wrap: str = "repeat"  # one of scene.textures.WRAPS
    texture_filter: str = "trilinear"  # one of scene.textures.FILTERS
    texture_scale: tuple[float, float] = (1.0, 1.0)
    texture_offset: tuple[float, float] = (0.0, 0.0)
    # Cut-outs (docs/scene-format.md, "Cut-outs"; visibility.cutout): an opacity map (scene key
    # `opacity_map`, MTL `map_d`), read with the same wrap, scale and offset; a fragment where
    # its opacity (the image's alpha, or its luminance when it has no alpha) is below
    # `alpha_cutoff` is discarded by the visibility pass, so what is behind shows through.
    opacity_map: Path | None = None
    alpha_cutoff: float = 0.5
    # Surface maps (docs/scene-format.md, "Specular, shininess, ambient and normal maps";
    # shading.surface_maps), read with the same wrap, filter, scale and offset: a colour map
    # (sRGB-decoded) whose colour multiplies ks (`specular_map`, MTL `map_Ks`) or ka
    # (`ambient_map`, `map_Ka`); a grey map (linear) whose value multiplies the shininess
    # (`shininess_map`, `map_Ns`); a tangent-space normal map (`normal_map`, MTL `norm`,
    # `map_Bump`, `bump`; linear RGB in [0, 1] -> [-1, 1]) whose x and y are scaled by
    # `bump_scale` (MTL `-bm`).
    specular_map: Path | None = None
    shininess_map: Path | None = None
    ambient_map: Path | None = None
    normal_map: Path | None = None
    bump_scale: float = 1.0


#: The material an object gets when it names none.
DEFAULT_MATERIAL = Material(name="default")


@dataclass(frozen=True)
class Transform:
    """Object to world: scale, then rotate (degrees about x, then y, then z), then translate.

    When `matrix` is given (a 4x4, row-major, acting on column vectors) it is
    applied after the scale/rotate/translate above.
    """

    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)
    scale: Vec3 = (1.0, 1.0, 1.0)
    matrix: tuple[tuple[float, ...], ...] | None = None


@dataclass(frozen=True)
class MeshSpec:
    """Where an object's geometry comes from.

    kind == "primitive": `primitive` is one of PRIMITIVES and `params` holds
    its parameters (already validated, defaults filled in):
      sphere:    subdivisions (int 0..8, default 3), radius (> 0, default 1)
      uv-sphere: segments (int 3..2048, default 32), rings (int 2..1024, default 16), radius
      cube:      size (> 0, default 1): edge length, centred on the origin
      plane:     size (> 0, default 1), divisions (int 1..2048, default 1): in the
                 xz plane, normal +y, centred on the origin
      teapot:    level (int 1..64, default 8): samples per patch side
    kind == "inline": `positions` (V, 3) float64 read-only array, `faces`
    (each >= 3 indices, all in range) a read-only (F, k) int64 array when all
    faces have k corners, else a tuple of index tuples, optional `normals`
    (V, 3) float64 read-only array, optional `colors` (V, 3) float64
    read-only array of linear RGB per vertex, each in [0, 1] (the diffuse
    colour there: docs/scene-format.md, "Vertex colours"), optional `uvs`
    (V, 2) float64 read-only array of texture coordinates per vertex
    (docs/scene-format.md, "Textures").
    kind == "file": `path` an existing file (resolved against the scene's
    directory).
    `crease_angle` (inline meshes without normals and files; scene key
    `crease_angle`): degrees in [0, 180]; faces whose normals are further
    apart do not share vertex normals (`geometry.creases`); None: unset
    (`creases.DEFAULT_CREASE_ANGLE`, and an OBJ's smoothing groups alone
    decide within themselves).
    """

    kind: str
    primitive: str | None = None
    params: Mapping[str, float | int] = field(default_factory=lambda: MappingProxyType({}))
    positions: np.ndarray | None = None
    faces: np.ndarray | tuple[tuple[int, ...], ...] | None = None
    normals: np.ndarray | None = None
    path: Path | None = None
    crease_angle: float | None = None
    colors: np.ndarray | None = None
    uvs: np.ndarray | None = None


@dataclass(frozen=True)
class SceneObject:
    mesh: MeshSpec
    material: str = "default"  # a key of Scene.materials, or "default"
    transform: Transform = field(default_factory=Transform)
    cull_backfaces: bool = False  # scene key: `cull = true`
    name: str = ""  # scene key `name`; defaults to "objects[i]"
    # Two-sided lighting: the material of back faces (a key of Scene.materials
    # or "default"); naming one makes the object two-sided.
    back_material: str | None = None


@dataclass(frozen=True)
class Fog:
    """Fog or depth cueing (seed 000 "Depth Cueing", seed 003; OpenGL's GL_FOG_*).

    The factor f in [0, 1] of the eye distance d = |p_view| (the radial
    distance from the eye, as OpenGL's specification defines it):
      linear  f = (back - d) / (back - front), clamped: 1 at or before
              `front`, 0 at or beyond `back` (GL_FOG_START, GL_FOG_END)
      exp     f = exp(-density d)
      exp2    f = exp(-(density d)^2)
    apply = "blend": c' = f c + (1 - f) color (OpenGL fog);
    apply = "cue": f multiplies the diffuse and specular terms only.
    Defaults are OpenGL's (GL_EXP, density 1, start 0, end 1, black).
    """

    mode: str = "exp"  # one of FOG_MODES
    front: float = 0.0  # linear: finite, < back
    back: float = 1.0  # linear: finite, > front
    density: float = 1.0  # exp, exp2: finite, >= 0
    color: Vec3 = (0.0, 0.0, 0.0)  # blend only
    apply: str = "blend"  # one of FOG_APPLY


@dataclass(frozen=True)
class Track:
    """One animated scene value ([animation.keyframes]): the key path it sets
    (`camera.position`, `lights[0].position`, as `-D` names it), keyframe
    numbers (increasing) and a value at each (a number, or a tuple of them).
    Between keyframes the value is linear in the frame number; before the
    first and after the last it holds."""

    key: str
    frames: tuple[int, ...]
    values: tuple

    def at(self, frame: int):
        """The value at `frame`: exactly the keyframe's value at a keyframe."""
        fs, vs = self.frames, self.values
        if frame <= fs[0]:
            return vs[0]
        if frame >= fs[-1]:
            return vs[-1]
        i = next(k for k in range(1, len(fs)) if frame <= fs[k])
        if frame == fs[i]:
            return vs[i]
        t = (frame - fs[i - 1]) / (fs[i] - fs[i - 1])
        a, b = vs[i - 1], vs[i]
        # (1 - t) a + t b: a at t = 0, b at t = 1, exactly.
        if isinstance(a, tuple):
            return tuple((1.0 - t) * x + t * y for x, y in zip(a, b))
        return (1.0 - t) * a + t * b


@dataclass(frozen=True)
class Animation:
    """[animation]: the frames `rasterizer sweep --frames` renders by default
    (first, last; None: only what --frames says) and the animated values.
    A frame is the scene with each track's value at that frame set as an
    override; rendering a scene by itself ignores its animation."""

    frames: tuple[int, int] | None = None
    tracks: tuple[Track, ...] = ()

    def overrides(self, frame: int) -> dict:
        """Key path -> value at `frame`, for every track."""
        return {t.key: (list(v) if isinstance(v := t.at(frame), tuple) else v) for t in self.tracks}


@dataclass(frozen=True)
class Scene:
    render: RenderSettings = field(default_factory=RenderSettings)
    # A scene file without [camera] (or Scene()): both clip planes fit the scene.
    camera: Camera = field(default_factory=lambda: Camera(fit=("near", "far")))
    ambient: Vec3 = (0.2, 0.2, 0.2)  # global ambient; OpenGL's default
    lights: tuple[Light, ...] = ()
    materials: Mapping[str, Material] = field(default_factory=lambda: MappingProxyType({}))
    objects: tuple[SceneObject, ...] = ()
    source: str = "<dict>"  # file name used in error messages
    base_dir: Path | None = None  # relative paths resolve against this
    warnings: tuple[str, ...] = ()  # things the scene asks for that render differently (e.g. OBJ/MTL import)
    fog: Fog | None = None  # the [fog] table; None: no fog (OpenGL's GL_FOG disabled)
    animation: Animation | None = None  # the [animation] table, for `rasterizer sweep --frames`

    def material_of(self, obj: SceneObject) -> Material:
        return self.materials.get(obj.material, DEFAULT_MATERIAL)
