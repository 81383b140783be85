"""Ray casting (seed 003, "Raycasting method"): the analytic ground truth.

For each pixel sample a ray leaves the eye (perspective) or the view plane
(orthographic) through the sample, in view space, and the nearest surface
it meets between the near and far planes is visible. Surfaces are exact
where the scene allows it -- the analytic shapes the primitives
approximate, in their object space, so any affine transform is handled by
moving the ray instead of the surface:

  sphere, uv-sphere   the exact sphere of that radius (normal: the radius)
  cube                the exact box (slab test), face normals
  plane               the exact square in y = 0, normal +y
  anything else       its triangles (Moller-Trumbore), normals interpolated
                      from the vertex normals like Phong shading

An object with `cull = true` shows only the outside of its surface, as when
rasterizing: a ray that would first meet the inside passes through.

Texture maps: a mesh hit carries the texture coordinates of its point (the
vertices' uvs mixed by the hit's barycentrics, which for a triangle are the
rasterizer's perspective-correct weights), an analytic shape (0, 0), as a
primitive's mesh has none. Cut-outs apply as in the fills: a hit whose
material's opacity map (`visibility.cutout.opacity_at`, level 0, nearest or
bilinear as the fills read it) is below the cutoff there is not a hit, for
camera and shadow rays alike; the shading pass reads the diffuse and the
surface maps at the hit (`passes.raycast_pass`, level 0: a ray has no
footprint here, so trilinear filtering reads bilinear on the full-size
image). For normal maps a mesh hit also carries its tangent frame: the
vertices' tangents (`geometry.tangents`, from the world-space mesh as the
pack computes them) mixed by the same barycentrics, turned into view space.

Everything is float64 NumPy; the cost is O(objects x pixels) for analytic
shapes and O(triangles x pixels) for meshes, fine for reference images.
Nearest hit ties go to the earlier object (and triangle), as in the
rasterizer paths.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rasterizer.geometry.transforms import normal_matrix, world_from_object
from rasterizer.jit import python_function
from rasterizer.scene.schema import Scene
from rasterizer.visibility.edges import mix3

_mix3 = python_function(mix3)

ANALYTIC = ("sphere", "uv-sphere", "cube", "plane")


@dataclass
class RayHits:
    t: np.ndarray  # (N,) ray parameter of the nearest hit, inf where none
    p_view: np.ndarray  # (N, 3) hit points in view space
    n_view: np.ndarray  # (N, 3) unit normals in view space
    obj: np.ndarray  # (N,) int64 object index, -1 where none
    z_view: np.ndarray  # (N,) view-space z of the hit
    uv: np.ndarray | None = None  # (N, 2) texture coordinates of the hit ((0, 0): none)
    # (N, 4) view-space tangent and handedness of the hit (`geometry.tangents`, interpolated as the
    # normal is; zero on primitives and meshes without uvs), when asked for (normal maps); else None.
    tangent: np.ndarray | None = None


def camera_rays(scene: Scene, width: int, height: int, samples: int = 1):
    """View-space ray origins and unit directions through the sample points,
    (H*s, W*s) samples in row-major order, with their pixel-centre layout."""
    cam = scene.camera
    aspect = scene.render.width / scene.render.height
    w, h = width * samples, height * samples
    xs = (np.arange(w) + 0.5) / w * 2.0 - 1.0
    ys = 1.0 - (np.arange(h) + 0.5) / h * 2.0
    x, y = np.meshgrid(xs, ys)
    if cam.projection == "perspective":
        half = math.tan(math.radians(cam.fov) / 2.0)
        d = np.stack([x * half * aspect, y * half, -np.ones_like(x)], axis=-1).reshape(-1, 3)
        o = np.zeros_like(d)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
    else:
        half_h = cam.height / 2.0
        o = np.stack([x * half_h * aspect, y * half_h, np.zeros_like(x)], axis=-1).reshape(-1, 3)
        d = np.tile([0.0, 0.0, -1.0], (len(o), 1))
    return o, d


def _to_object(m: np.ndarray, o: np.ndarray, d: np.ndarray):
    inv = np.linalg.inv(m)
    return o @ inv[:3, :3].T + inv[:3, 3], d @ inv[:3, :3].T


def _sphere(o, d, radius, cull=False):
    # |o + t d|^2 = r^2; d is not unit in object space. The entry t0 is where
    # the ray meets the outside (front) of the surface, the exit t1 its inside.
    a = np.einsum("ij,ij->i", d, d)
    b = np.einsum("ij,ij->i", o, d)
    c = np.einsum("ij,ij->i", o, o) - radius * radius
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    t0 = (-b - root) / a
    t1 = (-b + root) / a
    t = np.where(t0 > 0, t0, np.inf if cull else t1)
    t = np.where((disc >= 0) & (t > 0), t, np.inf)
    n = o + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    return t, n


def _box(o, d, half, cull=False):
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t_lo = (-half - o) * inv
        t_hi = (half - o) * inv
    t_min = np.minimum(t_lo, t_hi)
    t_max = np.maximum(t_lo, t_hi)
    t_min = np.where(np.isnan(t_min), -np.inf, t_min)
    t_max = np.where(np.isnan(t_max), np.inf, t_max)
    enter = t_min.max(axis=1)
    leave = t_max.min(axis=1)
    t = np.where(enter > 0, enter, np.inf if cull else leave)  # leaving: the inside (back) of a face
    hit = (enter <= leave) & (t > 0)
    t = np.where(hit, t, np.inf)
    axis = np.where(enter > 0, t_min.argmax(axis=1), t_max.argmin(axis=1))
    p = o + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    n = np.zeros_like(o)
    rows = np.arange(len(o))
    n[rows, axis] = np.sign(p[rows, axis])
    return t, n


def _plane(o, d, half, cull=False):
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -o[:, 1] / d[:, 1]
    p = o + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    inside = (np.abs(p[:, 0]) <= half) & (np.abs(p[:, 2]) <= half) & (t > 0) & np.isfinite(t)
    if cull:
        inside &= d[:, 1] < 0  # the +y side is the front
    t = np.where(inside, t, np.inf)
    n = np.tile([0.0, 1.0, 0.0], (len(o), 1))
    return t, n


def _mesh(o, d, mesh, cull=False, keep=None, tangent=None):
    """Moller-Trumbore over every triangle; the nearest hit per ray, its
    interpolated normal and texture coordinates ((0, 0) without uvs), and
    with `tangent` (V, 4) per vertex, its interpolated tangent (else None).
    `keep(uv)`: which candidate hits a cut-out keeps (None: all).

    det = e1 . (d x e2) = -d . (e1 x e2) is positive where the ray meets the
    counter-clockwise (front) side, so culling keeps det > 0 only."""
    best_t = np.full(len(o), np.inf)
    best_n = np.zeros_like(o)
    best_uv = np.zeros((len(o), 2))
    best_tangent = None if tangent is None else np.zeros((len(o), 4))
    p, nrm, uvs = mesh.positions, mesh.normals, mesh.uvs
    for tri in mesh.triangles:
        a, b, c = p[tri[0]], p[tri[1]], p[tri[2]]
        e1, e2 = b - a, c - a
        pv = np.cross(d, e2)
        det = pv @ e1
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            tv = o - a
            u = np.einsum("ij,ij->i", tv, pv) * inv
            qv = np.cross(tv, e1)
            v = np.einsum("ij,ij->i", d, qv) * inv
            t = (qv @ e2) * inv
        hit = ((det > 0) if cull else (det != 0)) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < best_t)
        if hit.any() and (uvs is not None or keep is not None):
            w1, w2 = u[hit][:, None], v[hit][:, None]
            uv = (_mix3(1.0 - w1 - w2, w1, w2, uvs[tri[0]], uvs[tri[1]], uvs[tri[2]]) if uvs is not None
                  else np.zeros((len(w1), 2)))
            if keep is not None:
                kept = keep(uv)
                hit[np.flatnonzero(hit)[~kept]] = False
                uv = uv[kept]
            best_uv[hit] = uv
        if hit.any():
            best_t[hit] = t[hit]
            # The rasterizer's interpolation (exact for equal corner normals).
            w1, w2 = u[hit][:, None], v[hit][:, None]
            best_n[hit] = _mix3(1.0 - w1 - w2, w1, w2, nrm[tri[0]], nrm[tri[1]], nrm[tri[2]])
            if tangent is not None:
                best_tangent[hit] = _mix3(1.0 - w1 - w2, w1, w2, tangent[tri[0]], tangent[tri[1]], tangent[tri[2]])
    return best_t, best_n, best_uv, best_tangent


def _world_tangents(obj, mesh) -> np.ndarray | None:
    """(V, 4) world-space tangent frames of a mesh's vertices, as the pack
    computes them for the rasterizer (`passes.inputs.view_tangents`: from
    the world-space positions, normals and uvs); None without uvs."""
    if mesh.uvs is None:
        return None
    from rasterizer.geometry.tangents import vertex_tangents
    from rasterizer.geometry.transforms import apply_directions, apply_points

    m = world_from_object(obj.transform)
    return vertex_tangents(apply_points(m, mesh.positions), mesh.triangles, mesh.uvs,
                           apply_directions(normal_matrix(m), mesh.normals))


def _object_hits(oo, dd, obj, cull: bool, keep, tangents: bool = False):
    """(t, object-space normal, uv, world-space tangent or None) of one
    object's nearest hits along rays (oo, dd) in its object space; the
    tangents only with `tangents` and for meshes with uvs."""
    from rasterizer.geometry.build import mesh_from_spec

    spec = obj.mesh
    kind = spec.primitive if spec.kind == "primitive" and spec.primitive in ANALYTIC else None
    if kind is None:
        mesh = mesh_from_spec(spec)
        return _mesh(oo, dd, mesh, cull, keep, _world_tangents(obj, mesh) if tangents else None)
    if kind in ("sphere", "uv-sphere"):
        t, n_obj = _sphere(oo, dd, float(spec.params.get("radius", 1.0)), cull)
    elif kind == "cube":
        t, n_obj = _box(oo, dd, float(spec.params.get("size", 1.0)) / 2.0, cull)
    else:
        t, n_obj = _plane(oo, dd, float(spec.params.get("size", 1.0)) / 2.0, cull)
    uv = np.zeros((len(oo), 2))
    if keep is not None and not keep(np.zeros((1, 2)))[0]:
        # A primitive has no texture coordinates: its map's texel at (0, 0) cuts all of it or none.
        t = np.full_like(t, np.inf)
    return t, n_obj, uv, None


def cut_out_tests(scene: Scene):
    """Per object, `keep(uv)` (which hits its material's opacity map keeps,
    `visibility.cutout.opacity_at` against its cutoff) or None without a map."""
    from rasterizer.scene.schema import DEFAULT_MATERIAL
    from rasterizer.visibility.cutout import Cutouts, opacity_at, opacity_tables

    materials = [scene.materials.get(obj.material, DEFAULT_MATERIAL) for obj in scene.objects]
    tables = opacity_tables(materials)
    if tables is None:
        return [None] * len(scene.objects)
    map_of_object, info, transform, cutoff, texels = tables
    cut = Cutouts(np.zeros(0, dtype=np.int64), np.zeros((0, 3, 2)), info, transform, cutoff, texels)
    opacity = python_function(opacity_at)

    def test(k):
        return lambda uv: opacity(cut, k, uv[:, 0], uv[:, 1]) >= cutoff[k]

    return [None if k < 0 else test(int(k)) for k in map_of_object]


def raycast(scene: Scene, view_from_world: np.ndarray, width: int, height: int, samples: int = 1,
            tangents: bool = False) -> RayHits:
    """Nearest analytic hit per sample ray, in view space; with `tangents`,
    each hit's tangent frame too (`RayHits.tangent`)."""
    from rasterizer.geometry.transforms import apply_directions

    o, d = camera_rays(scene, width, height, samples)
    n_rays = len(o)
    best_t = np.full(n_rays, np.inf)
    best_n = np.zeros((n_rays, 3))
    best_uv = np.zeros((n_rays, 2))
    best_tangent = np.zeros((n_rays, 4)) if tangents else None
    best_obj = np.full(n_rays, -1, dtype=np.int64)
    keeps = cut_out_tests(scene)
    for index, obj in enumerate(scene.objects):
        m = view_from_world @ world_from_object(obj.transform)
        oo, dd = _to_object(m, o, d)
        # Facing is decided in object space: pack keeps faces counter-clockwise
        # seen from outside under mirrors too, so the object-space side is the
        # side the rasterizer culls.
        t, n_obj, uv, tangent = _object_hits(oo, dd, obj, obj.cull_backfaces, keeps[index], tangents)
        # t is the same parameter in object and view space (the ray is mapped
        # linearly), so hits of different objects compare directly.
        nearer = t < best_t
        if nearer.any():
            nm = normal_matrix(m)
            n_view = n_obj[nearer] @ nm.T
            length = np.linalg.norm(n_view, axis=1, keepdims=True)
            best_n[nearer] = np.divide(n_view, length, out=np.zeros_like(n_view), where=length > 0)
            best_t[nearer] = t[nearer]
            best_uv[nearer] = uv[nearer]
            best_obj[nearer] = index
            if tangents:
                # A tangent is a direction along the surface: it moves with the view's rotation.
                frame = np.zeros((int(nearer.sum()), 4)) if tangent is None else tangent[nearer]
                best_tangent[nearer, :3] = apply_directions(view_from_world[:3, :3], frame[:, :3])
                best_tangent[nearer, 3] = frame[:, 3]
    p_view = o + np.where(np.isfinite(best_t), best_t, 0.0)[:, None] * d
    z = p_view[:, 2]
    cam = scene.camera
    # Only what lies between the near and far planes is visible, as when rasterizing.
    visible = np.isfinite(best_t) & (-z >= cam.near) & (-z <= cam.far)
    best_obj[~visible] = -1
    best_t[~visible] = np.inf
    return RayHits(best_t, p_view, best_n, best_obj, z, best_uv, best_tangent)


def window_depth(z_view: np.ndarray, scene: Scene) -> np.ndarray:
    """Window depth in [0, 1] of view-space z, through the scene's projection."""
    n, f = scene.camera.near, scene.camera.far
    if scene.camera.projection == "perspective":
        z_view = np.where(z_view < 0, z_view, -n)  # misses (z = 0) get the near plane's value
        z_ndc = (f + n) / (f - n) + 2.0 * f * n / ((f - n) * z_view)
    else:
        z_ndc = (-2.0 * z_view - (f + n)) / (f - n)
    return (z_ndc + 1.0) * 0.5


#: A shadow ray starts this far along its segment (point light: of the
#: distance to the light; directional: of the points' distance from the eye), so it does not
#: meet the surface it leaves; float64 rounding of a hit point is ~1e-16 of it.
SHADOW_RAY_OFFSET = 1e-7


def light_reaches(scene: Scene, view_from_world: np.ndarray, p_view: np.ndarray, light) -> np.ndarray:
    """Shadow rays (seed 001, "Shadows"; seed 003's ray casting): 1.0 where
    nothing lies between each view-space point and `light`, else 0.0.

    The ray leaves p toward the light's position (point and spot lights:
    only hits before the light count) or against a directional light's
    direction (every hit counts), and meets the same exact shapes as the
    camera rays, both sides of every surface (a shadow map draws back faces
    too). It starts SHADOW_RAY_OFFSET along its segment, so the surface it
    leaves does not shadow itself; a point whose ray first goes into its own
    object (it faces away from the light) is shadowed, which its N.L <= 0
    makes dark anyway. The ground truth the shadow maps are checked against."""

    p = np.ascontiguousarray(p_view, dtype=np.float64)
    if light.type == "directional":
        d_world = -np.asarray(light.direction, dtype=np.float64)
        d = np.tile(view_from_world[:3, :3] @ d_world, (len(p), 1))
        d = d * (1.0 + float(np.abs(p).max(initial=0.0)))  # t in units of the points' distance from the eye
        t_max = np.inf
    else:
        q = view_from_world[:3, :3] @ np.asarray(light.position, dtype=np.float64) + view_from_world[:3, 3]
        d = q - p  # t = 1 at the light
        t_max = 1.0
    o = p + SHADOW_RAY_OFFSET * d
    blocked = np.zeros(len(p), dtype=bool)
    keeps = cut_out_tests(scene)  # a cut-out casts the shadow of its shape, as in the shadow maps
    for index, obj in enumerate(scene.objects):
        m = view_from_world @ world_from_object(obj.transform)
        oo, dd = _to_object(m, o, d)
        t, _, _, _ = _object_hits(oo, dd, obj, False, keeps[index])
        blocked |= np.isfinite(t) & (t < t_max * (1.0 - SHADOW_RAY_OFFSET))
    return 1.0 - blocked
