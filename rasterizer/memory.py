"""The memory budget: what a render will allocate, estimated from the scene before it allocates.

A render's memory grows with three things a scene file controls: the number
of samples (width x height x samples^2), the A-buffer's layers per sample,
and the number of triangles (tessellation parameters, inline meshes, mesh
files). `estimate(scene)` adds up, per part, a bound on what the pipeline
allocates for each, from the arrays it makes:

- **samples**: colour (3 float64), depth, face id and the fill's triangle id
  (one word each) and working space: `SAMPLE_BYTES` per sample; with
  supersampling the filter's temporaries and the per-pixel results
  (`FILTER_BYTES` per sample, `PIXEL_BYTES` per pixel); the normal AOV
  `NORMAL_AOV_BYTES` per sample; the 8-bit image 3 bytes per pixel; the
  lighting-term AOVs (`shading.terms`) `TERMS_SAMPLE_BYTES` per sample and
  `TERMS_CHUNK_BYTES` once for their evaluation, `TERM_AOV_BYTES` per
  sample and term for their images (with supersampling also
  `TERM_PIXEL_BYTES` per pixel and term), and with the A-buffer one term's
  compositing layers, `ABUFFER_TERM_LAYER_BYTES * (K + 1)` per sample, and
  `FRAGMENT_TERM_BYTES` per stored fragment and term (checked with the
  fragments, `check_more`).
- **A-buffer** (when the scene uses it): its fragment lists per sample, (K + 1)
  layers of depth, triangle id and coverage mask plus counts, and the
  compositing buffers (a colour and an opacity per layer):
  `ABUFFER_SAMPLE_BYTES + ABUFFER_LAYER_BYTES * K`. The stored fragments are
  shaded afterwards, `FRAGMENT_BYTES` each; their number is known only once
  the lists are filled, and the pass checks it against what is left of the
  budget then (`check_more`), before allocating.
- **geometry**: per triangle, the packed world-space arrays, the front end's
  clip and screen records and the setup's per-triangle data:
  `TRIANGLE_BYTES` per triangle; a primitive's triangle count follows from
  its parameters, an inline mesh's and an OBJ file's from its faces. A mesh
  whose normals are computed may split vertices at creases
  (`geometry.creases`), up to one vertex per face corner: `VERTEX_BYTES`
  for each vertex it may add (`split_vertex_bound`). A scene with vertex
  colours (docs/scene-format.md, "Vertex colours") holds a colour per vertex
  of every object (1 where an object has none) and per face:
  `COLOR_VERTEX_BYTES` and `COLOR_FACE_BYTES` (`vertex_color_bytes`).

The constants are bounds measured on peak resident memory
(`benchmarks/memory.py` prints estimate against measured peak for a set of
scenes; tests/test_memory.py checks the estimate is never below the peak and
not far above it).

The budget (`default_budget`) is a safe fraction, `DEFAULT_FRACTION`, of the
memory available now: the smaller of the kernel's MemAvailable, a cgroup's
limit less its usage, and an address-space limit (`ulimit -v`) less what
the process has mapped. A render over the budget fails before allocating,
with a `MemoryBudgetError` (a SceneError: the command line exits 65) that
gives the estimate, its largest parts and the limit.

Standard library and NumPy only: `rasterizer check` and `plan` use it.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

from rasterizer.scene.errors import SceneError
from rasterizer.scene.schema import Scene
from rasterizer.system_memory import available_memory

SAMPLE_BYTES = 56
FILTER_BYTES = 56
PIXEL_BYTES = 48
NORMAL_AOV_BYTES = 112
TERMS_SAMPLE_BYTES = 64
TERMS_CHUNK_BYTES = 40 << 20
TERM_AOV_BYTES = 32
TERM_PIXEL_BYTES = 32
ABUFFER_TERM_LAYER_BYTES = 24
FRAGMENT_TERM_BYTES = 24
IMAGE_BYTES = 3
ABUFFER_SAMPLE_BYTES = 160
ABUFFER_LAYER_BYTES = 64
FRAGMENT_BYTES = 320
TRIANGLE_BYTES = 800
#: Per vertex added by a crease split: the mesh's and the packed scene's copies of its
#: position, normal and material row that stay for the render (measured about 100 bytes
#: retained per split vertex on a 600k-triangle mesh at crease_angle 0; its peak was no
#: higher than the unsplit mesh's, `benchmarks/memory.py`).
VERTEX_BYTES = 128
#: Vertex colours: per vertex, the file's (or inline) array, the Mesh's, the packed
#: scene's and the shading inputs' float64 rows; per face, the packed mean and the
#: shading inputs' copy (counted from the arrays, 24 bytes a row).
COLOR_VERTEX_BYTES = 96
COLOR_FACE_BYTES = 48
#: Shadow maps (`passes.light_depth_pass`): per texel of every view, its float64
#: light depth and the shading inputs' copy; per texel of the one view being
#: filled, the z-buffer's depth and ids and the window-to-light-depth temporaries.
SHADOW_TEXEL_BYTES = 16
SHADOW_FILL_TEXEL_BYTES = 48
#: What any render holds besides (kernel scratch, small arrays).
BASE_BYTES = 16 << 20

#: The default budget, as a fraction of the memory available when the render starts.
DEFAULT_FRACTION = 0.8


class MemoryBudgetError(SceneError):
    """A render would need more memory than its budget allows."""


@dataclass(frozen=True)
class Estimate:
    """Bytes a render will allocate at most, in all and per part (largest first)."""

    total: int
    parts: tuple[tuple[str, int], ...] = ()
    triangles: int = 0
    samples: int = 0

    def describe(self, n: int = 3) -> str:
        shown = ", ".join(f"{name} {format_bytes(size)}" for name, size in self.parts[:n] if size > 0)
        return f"about {format_bytes(self.total)}" + (f" ({shown})" if shown else "")


@dataclass(frozen=True)
class Budget:
    """A memory limit in bytes and where it came from (for messages)."""

    limit: int
    source: str = field(default="")

    def describe(self) -> str:
        return format_bytes(self.limit) + (f" ({self.source})" if self.source else "")


def format_bytes(n: float) -> str:
    n = float(n)
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024.0 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024.0
    raise AssertionError("unreachable")


_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*(%|[kKmMgGtT]i?[bB]?|[bB])?\s*$")
_UNITS = {"": 1, "b": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}


def parse_size(text: str) -> Budget:
    """`--max-memory`: "4G", "512MiB", "2.5g", "1000000" (bytes) or "50%" (of
    the memory available now); "unlimited" turns the check off."""
    if text.strip().lower() in ("unlimited", "none", "off"):
        return Budget(limit=1 << 62, source="unlimited")
    m = _SIZE.match(text)
    if m is None:
        raise ValueError(f"expected a size such as 4G, 512M or 50% (of the available memory), or 'unlimited'; "
                         f"got {text[:40]!r}")
    number, unit = float(m.group(1)), (m.group(2) or "")
    if unit == "%":
        if not 0 < number <= 100:
            raise ValueError(f"a percentage of the available memory must be in (0, 100], got {number:g}%")
        available, where = available_memory()
        return Budget(int(available * number / 100.0), f"{number:g}% of the {format_bytes(available)} {where}")
    limit = int(number * _UNITS[unit[:1].lower()])
    if limit < 1:
        raise ValueError(f"the memory limit must be positive, got {text[:40]!r}")
    return Budget(limit, "--max-memory" if unit else "--max-memory, in bytes")


def default_budget() -> Budget:
    available, where = available_memory()
    return Budget(int(available * DEFAULT_FRACTION),
                  f"{DEFAULT_FRACTION:.0%} of the {format_bytes(available)} {where}; --max-memory changes it")


# --------------------------------------------------------------------------
# the estimate


def triangle_count(mesh) -> int:
    """Triangles a mesh spec becomes (an upper bound for primitives)."""
    if mesh.kind == "primitive":
        p = mesh.params
        if mesh.primitive == "sphere":
            return 4 * 4 ** int(p.get("subdivisions", 3))  # a tetrahedron, each face split in four per level
        if mesh.primitive == "uv-sphere":
            return 2 * int(p.get("segments", 32)) * (int(p.get("rings", 16)) - 1)
        if mesh.primitive == "plane":
            return 2 * int(p.get("divisions", 1)) ** 2
        if mesh.primitive == "teapot":
            return 2 * 32 * int(p.get("level", 8)) ** 2
        return 12  # cube
    if mesh.kind == "inline":
        return _faces_triangles(mesh.faces)
    if mesh.kind == "file" and mesh.path is not None:
        from rasterizer.scene.obj_scene import read_obj_cached

        try:
            return _faces_triangles(read_obj_cached(mesh.path).faces)
        except (SceneError, OSError):
            return 0  # reported by validation and the render itself
    return 0


def split_vertex_bound(mesh) -> int:
    """How many vertices splitting at creases may add to a mesh spec: its face
    corners less its vertices in use (every corner its own vertex, as with
    crease_angle = 0); 0 where normals are not computed (primitives, given
    per-vertex normals) or nothing creases (crease_angle = 180 on an inline mesh)."""
    import numpy as np

    if mesh.kind == "inline":
        if mesh.normals is not None or mesh.crease_angle == 180.0:
            return 0
        faces, n = mesh.faces, len(mesh.positions)
    elif mesh.kind == "file" and mesh.path is not None:
        from rasterizer.scene.obj_scene import read_obj_cached

        try:
            data = read_obj_cached(mesh.path)
        except (SceneError, OSError):
            return 0  # reported by validation and the render itself
        if data.normals is not None:
            return 0
        faces, n = data.faces, len(data.positions)
    else:
        return 0
    if isinstance(faces, np.ndarray):
        corners = faces.reshape(-1)
    else:
        from itertools import chain

        corners = np.fromiter(chain.from_iterable(faces), dtype=np.int64, count=sum(map(len, faces)))
    if len(corners) == 0:
        return 0
    in_use = int(np.count_nonzero(np.bincount(corners, minlength=n)))
    return len(corners) - in_use


def vertex_color_bytes(scene: Scene) -> int:
    """The vertex colour arrays' bytes: 0 when no object has colours, else
    COLOR_VERTEX_BYTES per vertex of every object (the mesh's own and the
    crease split's; 3 per triangle for a primitive, a bound) and
    COLOR_FACE_BYTES per face (at most one per triangle)."""
    from rasterizer.scene.obj_scene import read_obj_cached

    def obj_data(mesh):
        try:
            return read_obj_cached(mesh.path)
        except (SceneError, OSError):
            return None  # reported by validation and the render itself

    def colored(mesh) -> bool:
        if mesh.kind == "inline":
            return getattr(mesh, "colors", None) is not None
        if mesh.kind == "file" and mesh.path is not None:
            data = obj_data(mesh)
            return data is not None and data.colors is not None
        return False

    if not any(colored(o.mesh) for o in scene.objects):
        return 0
    total = 0
    for o in scene.objects:
        mesh = o.mesh
        triangles = triangle_count(mesh)
        if mesh.kind == "inline":
            vertices = len(mesh.positions)
        elif mesh.kind == "file" and mesh.path is not None:
            data = obj_data(mesh)
            vertices = 0 if data is None else len(data.positions)
        else:
            vertices = 3 * triangles
        total += (vertices + split_vertex_bound(mesh)) * COLOR_VERTEX_BYTES + triangles * COLOR_FACE_BYTES
    return total


#: Textures, per triangle of a scene that samples any (counted from the arrays, a bound):
#: its screen-space plane equations of the texture coordinates (9 float64) and their
#: temporaries, the texture coordinates of its (up to 3) vertices in the mesh, the packed
#: scene and the shading inputs, and the colour factors of 1 the texture multiplies.
TEXTURE_TRIANGLE_BYTES = 512
#: Normal maps, per triangle: the tangent frames of its (up to 3) vertices (4 float64, world and
#: view space) and `geometry.tangents`' per-triangle temporaries (about ten (T, 3) float64 arrays).
TANGENT_TRIANGLE_BYTES = 3 * 2 * 32 + 10 * 24
#: The surface maps' fields and how each is decoded (one pyramid per image and decoding).
SURFACE_MAP_DECODINGS = (("specular_map", "colour"), ("shininess_map", "grey"), ("ambient_map", "colour"),
                         ("normal_map", "vector"))
#: Cut-outs per screen triangle: its opacity map id and the texture coordinates at its corners.
CUTOUT_TRIANGLE_BYTES = 8 + 3 * 2 * 8


def texture_bytes(scene: Scene) -> int:
    """The texture arrays' bytes: 0 when no material an object uses has a
    map, else each distinct image's float32 RGBA mip pyramid
    (`scene.textures.texture_bytes`, its size read from the file's header)
    and TEXTURE_TRIANGLE_BYTES per triangle."""
    used = {o.material for o in scene.objects} | {getattr(o, "back_material", None) for o in scene.objects}
    # Colour maps, and each surface map once per decoding (`shading.texture_sample.SURFACE_FIELDS`).
    maps = {(m.diffuse_map, "colour") for name, m in scene.materials.items()
            if name in used and getattr(m, "diffuse_map", None) is not None}
    for field, decoding in SURFACE_MAP_DECODINGS:
        maps |= {(getattr(m, field), decoding) for name, m in scene.materials.items()
                 if name in used and getattr(m, field, None) is not None}
    normal_maps = any(getattr(m, "normal_map", None) is not None for name, m in scene.materials.items() if name in used)
    maps = [path for path, _ in maps]  # one pyramid per (image, decoding)
    # Opacity maps (cut-outs, `visibility.cutout`): one float32 per texel of the finest level.
    opacity = {m.opacity_map for name, m in scene.materials.items()
               if name in used and getattr(m, "opacity_map", None) is not None}
    if not maps and not opacity:
        return 0
    from rasterizer.scene import textures as tx

    total = 0
    for path, bytes_of in [(p, tx.texture_bytes) for p in maps] + [(p, lambda w, h: 4 * w * h) for p in opacity]:
        try:
            from PIL import Image

            with Image.open(path) as img:
                width, height = img.size
        except Exception:  # reported by validation; a file changed since is the render's error
            continue
        total += bytes_of(width, height)
    per_triangle = ((TEXTURE_TRIANGLE_BYTES if maps else 0) + (CUTOUT_TRIANGLE_BYTES if opacity else 0)
                    + (TANGENT_TRIANGLE_BYTES if normal_maps else 0))
    return total + sum(triangle_count(o.mesh) for o in scene.objects) * per_triangle


def _faces_triangles(faces) -> int:
    import numpy as np

    if faces is None:
        return 0
    if isinstance(faces, np.ndarray):
        return int(faces.shape[0]) * max(int(faces.shape[1]) - 2, 0) if faces.ndim == 2 else 0
    return sum(max(len(f) - 2, 0) for f in faces)


def uses_abuffer(scene: Scene) -> bool:
    """Whether the render will run the A-buffer: asked for, or chosen by
    "auto" for a translucent material in use (as `plan.plan` decides)."""
    visibility = scene.render.visibility
    if visibility != "auto":
        return visibility == "abuffer"
    from rasterizer.scene.schema import DEFAULT_MATERIAL

    names = {o.material for o in scene.objects} | {o.back_material for o in scene.objects if o.back_material}
    for name in names:
        m = scene.materials.get(name, DEFAULT_MATERIAL)
        if m.opacity < 1.0 or m.transparency is not None:
            return True
    return False


def shadow_map_texels(scene: Scene) -> tuple[int, int]:
    """(texels of every shadow map a render may fill, texels of the largest
    one): each casting light's views times its map's side squared (an area
    light's samples have their own, smaller, side: `scene.area_lights`)."""
    if not scene.objects:
        return 0, 0
    from rasterizer.plan import shadow_projection

    sizes = [(shadow_projection(light)[1], scene.render.shadow_map_size if light.shadow_map_size is None
              else light.shadow_map_size) for light in scene.lights
             if (scene.render.shadows if light.shadows is None else light.shadows)]
    return sum(views * size * size for views, size in sizes), max((size * size for _, size in sizes), default=0)


def estimate(scene: Scene, aovs=()) -> Estimate:
    """A bound on the bytes `render(scene, aovs=aovs)` allocates (module docstring)."""
    settings = scene.render
    s = settings.samples
    pixels = settings.width * settings.height
    samples = pixels * s * s
    names = {a.strip() for a in aovs.split(",")} if isinstance(aovs, str) else set(aovs or ())
    triangles = sum(triangle_count(o.mesh) for o in scene.objects)
    split_vertices = sum(split_vertex_bound(o.mesh) for o in scene.objects)
    parts = {
        "image and sample buffers": samples * SAMPLE_BYTES + pixels * IMAGE_BYTES
        + (samples * FILTER_BYTES + pixels * PIXEL_BYTES if s > 1 else 0),
        "geometry": triangles * TRIANGLE_BYTES + split_vertices * VERTEX_BYTES,
    }
    colors = vertex_color_bytes(scene)
    if colors:
        parts["vertex colours"] = colors
    textures = texture_bytes(scene)
    if textures:
        parts["textures"] = textures
    if "normal" in names:
        parts["normal AOV"] = samples * NORMAL_AOV_BYTES
    terms = term_count(names)
    if terms:
        parts["lighting-term AOVs"] = (samples * (TERMS_SAMPLE_BYTES + terms * TERM_AOV_BYTES) + TERMS_CHUNK_BYTES
                                       + (pixels * terms * TERM_PIXEL_BYTES if s > 1 else 0))
    if uses_abuffer(scene):
        parts["A-buffer"] = samples * (ABUFFER_SAMPLE_BYTES + ABUFFER_LAYER_BYTES * settings.layers
                                       + (ABUFFER_TERM_LAYER_BYTES * (settings.layers + 1) if terms else 0))
    shadow_texels, largest_map = shadow_map_texels(scene)
    if shadow_texels:
        # Every map is kept for shading; one fill's buffers at a time.
        parts["shadow maps"] = shadow_texels * SHADOW_TEXEL_BYTES + largest_map * SHADOW_FILL_TEXEL_BYTES
    ordered = tuple(sorted(parts.items(), key=lambda kv: -kv[1]))
    return Estimate(total=BASE_BYTES + sum(parts.values()), parts=ordered, triangles=triangles, samples=samples)


def term_count(names) -> int:
    """How many lighting-term AOVs (`shading.aov.TERM_NAMES`, "diffuse@0", ...) `names` asks for."""
    from rasterizer.shading.aov import term_names

    return len(term_names(names))


def check(scene: Scene, budget: Budget | None = None, aovs=(), source: str = "") -> Estimate:
    """The estimate; MemoryBudgetError if it is over `budget` (default: `default_budget()`)."""
    est = estimate(scene, aovs)
    budget = budget if budget is not None else default_budget()
    if est.total > budget.limit:
        where = f"{source}: " if source else ""
        raise MemoryBudgetError([
            f"{where}the render needs {est.describe()}, over the memory budget of {budget.describe()}; "
            "make the image, samples, A-buffer layers or meshes smaller, or raise --max-memory"])
    return est


def check_more(extra_bytes: int, planned: Estimate | None, budget: Budget | None, what: str) -> None:
    """Before allocating `extra_bytes` that the estimate could not foresee
    (the A-buffer's shaded fragments): MemoryBudgetError if the planned
    estimate plus them is over the budget."""
    if budget is None:
        return
    total = (planned.total if planned is not None else 0) + int(extra_bytes)
    if total > budget.limit:
        raise MemoryBudgetError([
            f"the render needs {format_bytes(total)} once {what} ({format_bytes(extra_bytes)}) "
            f"are counted, over the memory budget of {budget.describe()}; "
            "use fewer A-buffer layers or a smaller image, or raise --max-memory"])


__all__ = [
    "Budget",
    "Estimate",
    "MemoryBudgetError",
    "available_memory",
    "check",
    "check_more",
    "default_budget",
    "estimate",
    "format_bytes",
    "parse_size",
    "term_count",
    "split_vertex_bound",
    "triangle_count",
    "uses_abuffer",
]
