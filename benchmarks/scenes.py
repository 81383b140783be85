"""The performance benchmark set, as data.

Every case is a plain `Case` record (geometry kind and its parameters,
shading mode, image size) and `scene_dict(case)` turns it into the scene
dict that `rasterizer.scene_from_dict` validates. Both renderers start from
that one validated scene: ours renders it with `rasterizer.render`, the
OpenGL peer (`benchmarks.peers.opengl`) takes the packed triangles
(`rasterizer.pack.pack_scene`), the camera matrices
(`rasterizer.geometry.transforms`), the light and the material from it, so
geometry, camera, light and material are the same by construction.

The set (DESIGN section 7's measurements, README's scenes):

  sphere-N     UV spheres of about 1k, 10k, 100k and 1M triangles filling
               most of the view (radius 1 seen from 3.2 at 45 degrees: the
               sphere is 81% of the image height).
  quads-K-f2n  K = 1, 4, 16, 64 screen-filling opaque quads (2 triangles
  quads-K-n2f  each) at distinct depths, submitted far to near (every layer
               overwrites the one behind: the depth test's worst case) and
               near to far (every later layer fails the depth test).
  teapot       Newell's teapot at level 16.

each at 512x512 and 1920x1080, shaded per pixel (`shading = "phong"`) and
per vertex (`"gouraud"`), with one point light (OpenGL attenuation
1 / (1 + 0.01 d^2)) and one Blinn-Phong material.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

SIZES = ((512, 512), (1920, 1080))
SHADINGS = ("phong", "gouraud")
SPHERE_TRIANGLES = (1_000, 10_000, 100_000, 1_000_000)
QUAD_LAYERS = (1, 4, 16, 64)
TEAPOT_LEVEL = 16

BACKGROUND = [0.05, 0.05, 0.08]
GLOBAL_AMBIENT = [0.1, 0.1, 0.1]
LIGHT = {
    "type": "point",
    "position": [3.0, 4.0, 5.0],
    "ambient": [0.05, 0.05, 0.05],
    "diffuse": [1.0, 0.97, 0.92],
    "specular": [1.0, 1.0, 1.0],
    "attenuation": [1.0, 0.0, 0.01],
}
MATERIAL = {
    "model": "blinn-phong",
    "ambient": [0.25, 0.1, 0.08],
    "diffuse": [0.7, 0.3, 0.2],
    "specular": [0.6, 0.6, 0.6],
    "shininess": 48,
    "emission": [0.02, 0.0, 0.0],
}
SPHERE_CAMERA = {"position": [0.0, 0.0, 3.2], "look_at": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov": 45,
                 "near": 0.1, "far": 100.0}
TEAPOT_CAMERA = {"position": [5.2, 4.2, 7.2], "look_at": [0.2, 1.3, 0.0], "up": [0.0, 1.0, 0.0], "fov": 38,
                 "near": 0.1, "far": 100.0}
#: Quads: the camera at the origin looking down -z; layers between these view depths.
QUAD_CAMERA = {"position": [0.0, 0.0, 0.0], "look_at": [0.0, 0.0, -1.0], "up": [0.0, 1.0, 0.0], "fov": 45,
               "near": 0.5, "far": 50.0}
QUAD_NEAR, QUAD_FAR = 2.0, 10.0


@dataclass(frozen=True)
class Case:
    kind: str  # "sphere" | "quads" | "teapot"
    params: tuple = ()  # sorted (key, value) pairs
    shading: str = "phong"
    width: int = 512
    height: int = 512
    tags: tuple = field(default=(), compare=False)

    @property
    def p(self) -> dict:
        return dict(self.params)

    @property
    def geometry(self) -> str:
        p = self.p
        if self.kind == "sphere":
            return f"sphere-{_short(p['triangles'])}"
        if self.kind == "quads":
            return f"quads-{p['layers']}-{p['order']}"
        return f"teapot-{p['level']}"

    @property
    def name(self) -> str:
        return f"{self.geometry} {self.width}x{self.height} {self.shading}"

    @property
    def pixels(self) -> int:
        return self.width * self.height

    def at(self, width: int, height: int, shading: str | None = None) -> "Case":
        return replace(self, width=width, height=height, shading=shading or self.shading)


def _short(n: int) -> str:
    return f"{n // 1_000_000}M" if n >= 1_000_000 else f"{n // 1000}k" if n >= 1000 else str(n)


def sphere(triangles: int, **kw) -> Case:
    return Case("sphere", (("triangles", triangles),), **kw)


def quads(layers: int, order: str, **kw) -> Case:
    assert order in ("f2n", "n2f")
    return Case("quads", (("layers", layers), ("order", order)), **kw)


def teapot(level: int = TEAPOT_LEVEL, **kw) -> Case:
    return Case("teapot", (("level", level),), **kw)


def geometries(quick: bool = False) -> list[Case]:
    """One case per geometry of the set (size and shading to be filled in)."""
    tris = SPHERE_TRIANGLES[:3] if quick else SPHERE_TRIANGLES
    layers = (1, 16) if quick else QUAD_LAYERS
    out = [sphere(t) for t in tris]
    out += [quads(k, o) for k in layers for o in ("f2n", "n2f")]
    out.append(teapot())
    return out


def benchmark_set(quick: bool = False, sizes=SIZES, shadings=SHADINGS) -> list[Case]:
    """The full cross product: geometry x size x shading."""
    return [g.at(w, h, s) for g in geometries(quick) for (w, h) in sizes for s in shadings]


def uv_sphere_params(triangles: int) -> tuple[int, int]:
    """(segments, rings) of a UV sphere with about `triangles` triangles:
    2 * segments * (rings - 1) of them, with segments = 2 * rings."""
    rings = max(2, round(math.sqrt(triangles / 4.0)))
    return 2 * rings, rings


def quad_layers_mesh(layers: int, order: str, aspect: float, fov: float = QUAD_CAMERA["fov"]) -> dict:
    """K quads (2 triangles each) facing the camera, each 10% larger than the
    view at its depth (so it fills the screen), evenly spaced in view depth
    between QUAD_NEAR and QUAD_FAR; submitted far to near or near to far."""
    depths = np.linspace(QUAD_FAR, QUAD_NEAR, layers) if layers > 1 else np.array([0.5 * (QUAD_NEAR + QUAD_FAR)])
    if order == "n2f":
        depths = depths[::-1]
    t = math.tan(math.radians(fov) / 2.0) * 1.1
    positions, faces = [], []
    for i, d in enumerate(depths):
        hy, hx = d * t, d * t * aspect
        positions += [[-hx, -hy, -d], [hx, -hy, -d], [hx, hy, -d], [-hx, hy, -d]]
        b = 4 * i
        faces += [[b, b + 1, b + 2], [b, b + 2, b + 3]]  # counter-clockwise seen from the camera
    n = len(positions)
    return {
        "positions": np.array(positions, dtype=np.float64),
        "faces": np.array(faces, dtype=np.int64),
        "normals": np.tile([0.0, 0.0, 1.0], (n, 1)),
    }


def scene_dict(case: Case) -> dict:
    """The scene dict of one case (deterministic: no randomness anywhere)."""
    p = case.p
    if case.kind == "sphere":
        segments, rings = uv_sphere_params(p["triangles"])
        obj = {"name": "sphere", "mesh": "uv-sphere", "segments": segments, "rings": rings, "material": "bench"}
        camera = SPHERE_CAMERA
    elif case.kind == "quads":
        obj = {"name": "quads", "mesh": quad_layers_mesh(p["layers"], p["order"], case.width / case.height),
               "material": "bench"}
        camera = QUAD_CAMERA
    elif case.kind == "teapot":
        obj = {"name": "teapot", "mesh": "teapot", "level": p["level"], "material": "bench"}
        camera = TEAPOT_CAMERA
    else:
        raise ValueError(f"unknown case kind {case.kind!r}")
    return {
        "render": {
            "width": case.width,
            "height": case.height,
            "background": list(BACKGROUND),
            "visibility": "auto",
            "shading": case.shading,
        },
        "camera": dict(camera),
        "ambient": {"color": list(GLOBAL_AMBIENT)},
        "lights": [dict(LIGHT)],
        "materials": {"bench": dict(MATERIAL)},
        "objects": [obj],
    }


def scene(case: Case):
    """The validated Scene of one case."""
    from rasterizer import scene_from_dict

    return scene_from_dict(scene_dict(case), source=f"benchmarks.scenes {case.name}")


def array_scene(case: Case):
    """The same scene with its geometry passed as NumPy arrays, as a Python
    user who builds meshes in NumPy does: one inline mesh of the packed
    world-space positions, triangles and normals (identity transform), so
    it renders the same triangles in the same order."""
    from rasterizer import scene_from_dict
    from rasterizer.pack import pack_scene

    packed = pack_scene(scene(case))
    d = scene_dict(case)
    obj = {"name": d["objects"][0]["name"], "material": "bench",
           "mesh": {"positions": packed.positions, "faces": packed.triangles, "normals": packed.normals}}
    return scene_from_dict({**d, "objects": [obj]}, source=f"benchmarks.scenes {case.name} (arrays)")
