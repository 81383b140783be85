"""The shadow passes: the scene's depth seen from each light that casts shadows.

Seed 001_6545eaca3e1f0f5a.txt ("Shadows"): shadow algorithms determine which
surfaces can be seen from the light source. Here that visibility is the
renderer's own: for each light the plan marks (`plan.shadow_plans`), a
`scene.schema.Camera` at the light, the front end from that viewpoint
(`frontend.screen.screen_triangles`, no culling: back faces cast shadows
too) onto an N x N viewport, and the z-buffer fill
(`visibility.zbuffer.zbuffer_visible`) for the nearest surface per texel.
The window depths become light depths (the distance along the light's view
axis, `light_depth`), which is what the lookup compares
(`shading.shadow_lookup`).

Which view, per light:
  spot         one perspective view along its axis whose square field of
               view holds the cone (2 cutoff plus a degree), when the cutoff
               is at most `plan.SPOT_SINGLE_VIEW_MAX_CUTOFF`; else a cube map;
  point        a cube map: six 90-degree views along +-x, +-y, +-z;
  directional  one orthographic view along the light, fitted to the scene's
               bounds seen from the light (every packed vertex: the square
               that holds their projection, and their depth range), so
               every surface the camera can see is inside the map;
  area sample  (each of an area light's sample points, `scene.area_lights`)
               one perspective view holding the directions in which a point
               in front of the emitter can be shadowed (`_fitted`: where two
               objects' direction cones meet, and non-convex objects' own
               cones), at most 2 AREA_MAX_HALF_ANGLE wide: beyond that a point
               is unshadowed by this sample (along the normal, its light
               there is weighted by cos(theta_e) < cos(80) = 0.17).
               Seed 001 ("Shadows"): the N samples' hard shadows average to
               the umbra and penumbra.
The perspective views' clip planes hold every vertex (far: the farthest
vertex from the light; near: far / NEAR_RATIO, so nothing but what touches
the light is clipped; float64 depth keeps 1e-12 of relative precision there).

It runs only when the plan lists shadows and the visibility pass rasterizes
(the ray cast traces shadow rays instead, `passes.raycast_pass`), inside
the "visibility" stage (its share in `stats["time"]["shadow_maps"]`); a
scene without shadows never reaches this module's work.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from rasterizer.frontend.screen import Viewport, camera_matrices, screen_triangles
from rasterizer.passes.base import Kernel
from rasterizer.scene.schema import Camera, Light
from rasterizer.visibility import zbuffer

#: A perspective light view's near plane is its far plane over this.
NEAR_RATIO = 1e4
#: Degrees added to a spot's cone (2 cutoff) for its map's field of view.
SPOT_FOV_MARGIN = 1.0
#: An area sample's map holds the vertices up to this angle (degrees) off the emitter's normal.
AREA_MAX_HALF_ANGLE = 80.0
#: The six cube-map views: (direction, up) in world space.
CUBE_FACES = (
    ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ((-1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0)),
)


@dataclass(frozen=True)
class LightMaps:
    """The shadow maps of one light: its views' cameras and their light-depth maps."""

    light: int  # index in scene.lights
    cameras: tuple[Camera, ...]
    maps: np.ndarray  # (views, N, N) float64 light depth, inf where no surface


KERNELS = (Kernel("z-buffer fill (shadow maps)", zbuffer.load_fill_kernel),)
#: With opacity maps (the CUTOUT bit): the fill with cut-outs, so cut-out surfaces cast their shape.
CUTOUT_KERNELS = (Kernel("z-buffer fill with cut-outs (shadow maps)", zbuffer.load_cutout_fill_kernel),)


def kernels(render_plan, backend: str) -> tuple[Kernel, ...]:
    """The Numba kernels the shadow passes run (beside the front end, which
    every rasterizing render loads): listed so the warm-up loads them first."""
    if backend != "numba" or not render_plan.shadows or render_plan.visibility == "raycast":
        return ()
    from rasterizer.shading.variants import CUTOUT

    return KERNELS + CUTOUT_KERNELS if render_plan.variant & CUTOUT else KERNELS


def run(frame) -> None:
    """Depth from every light the plan marks, into `frame.shadow_maps` (a
    tuple of `LightMaps`; empty when none runs)."""
    render_plan = frame.plan
    if not render_plan.shadows or not frame.visibility_pass.needs_screen:
        frame.shadow_maps = ()
        return
    start = time.perf_counter()
    packed = frame.packed
    out, stats = [], []
    groups = object_vertex_groups(frame.scene, packed) if any(sp.area for sp in render_plan.shadows) else None
    cut = any(getattr(m, "opacity_map", None) is not None for m in packed.materials)
    for sp in render_plan.shadows:
        light = frame.scene.lights[sp.light]
        cameras = light_cameras(light, sp.projection, sp.size, packed.positions, groups)
        maps = np.empty((len(cameras), sp.size, sp.size))
        rasterized = 0
        for k, camera in enumerate(cameras):
            rasterized += depth_from(camera, packed.positions, packed.triangles, sp.size, frame.backend, maps[k],
                                     cutouts_of=packed if cut else None)[1]
        out.append(LightMaps(sp.light, tuple(cameras), maps))
        stats.append({"light": sp.light, "projection": sp.projection, "views": len(cameras), "size": sp.size,
                      "triangles_rasterized": rasterized})
    frame.shadow_maps = tuple(out)
    frame.allocated["shadow maps"] = int(sum(m.maps.nbytes for m in out))
    frame.stats["shadows"] = stats
    frame.stats["time"]["shadow_maps"] = time.perf_counter() - start


def depth_from(camera: Camera, positions: np.ndarray, triangles: np.ndarray, size: int, backend: str,
               out: np.ndarray | None = None, cutouts_of=None):
    """(light depth per texel (size, size), triangles rasterized) of the scene
    seen by `camera`; the depths are written into `out` when given.
    `cutouts_of`: the packed scene, when a material has an opacity map: its
    cut-outs are discarded from the light's view too (`visibility.cutout`),
    so a cut-out surface casts the shadow of its shape."""
    matrices = camera_matrices(camera, 1.0)
    screen = screen_triangles(positions, triangles, None, matrices.clip_from_world, Viewport(size, size), backend)
    cutouts = None
    if cutouts_of is not None:
        from rasterizer.visibility.cutout import screen_cutouts

        p = cutouts_of
        cutouts = screen_cutouts(p.materials, p.triangle_material, triangles, p.vertex_uvs, screen.source, screen.bary)
    _, window, _ = zbuffer.zbuffer_visible(screen, backend, cutouts)
    return light_depth(window, camera, out), len(screen)


def light_depth(window: np.ndarray, camera: Camera, out: np.ndarray | None = None) -> np.ndarray:
    """Window depth in [0, 1] (the z-buffer's) -> distance along the view axis
    (-z in the camera's view space), inverting `geometry.transforms.clip_from_view`;
    inf where no surface was drawn. Into `out` (a new array when None).

    The same IEEE operations, in the same order, as the whole-array formula
    (ndc = 2 w - 1, then the inverse), but each one in place in `out`: a 2048^2
    map is 32 MiB, and every temporary array of that size cost more than the
    arithmetic (the conversion took a third of the shadow stage)."""
    n, f = float(camera.near), float(camera.far)
    depth = np.multiply(window, 2.0, out=out)
    depth -= 1.0  # ndc
    if camera.projection == "perspective":
        # ndc = -m22 - m23 / z with m22 = (f + n) / (n - f), m23 = 2 f n / (n - f).
        depth += (f + n) / (n - f)
        np.divide(2.0 * f * n / (n - f), depth, out=depth)
    else:
        # ndc = m22 z + m23 with m22 = -2 / (f - n), m23 = -(f + n) / (f - n).
        depth += (f + n) / (f - n)
        np.negative(depth, out=depth)
        depth /= -2.0 / (f - n)
    # Empty texels: the window's inf became 0 (perspective) or -inf (orthographic) above.
    np.copyto(depth, np.inf, where=np.isinf(window))
    return depth


def _up_for(direction: np.ndarray) -> tuple[float, float, float]:
    """A world axis far from parallel to `direction` (the view's up)."""
    axis = np.zeros(3)
    axis[int(np.argmin(np.abs(direction)))] = 1.0
    return tuple(axis)


def _perspective(position, direction, up, fov: float, positions: np.ndarray) -> Camera:
    p = np.asarray(position, dtype=np.float64)
    far = float(np.sqrt(((positions - p) ** 2).sum(axis=1)).max(initial=0.0))
    far = max(far * (1.0 + 1e-3), 1e-12 * (1.0 + float(np.abs(p).max())))
    return Camera(projection="perspective", position=tuple(p), look_at=tuple(p + np.asarray(direction)), up=up,
                  fov=fov, near=far / NEAR_RATIO, far=far)


def light_cameras(light: Light, projection: str, size: int, positions: np.ndarray, groups=None) -> list[Camera]:
    """The cameras of a light's shadow views (see the module doc)."""
    if light.area_light is not None:
        return [_fitted(light.position, light.direction, positions, groups)]
    if projection == "cube":
        return [_perspective(light.position, d, up, 90.0, positions) for d, up in CUBE_FACES]
    direction = np.asarray(light.direction, dtype=np.float64)
    up = _up_for(direction)
    if projection == "perspective":
        return [_perspective(light.position, direction, up, 2.0 * light.cutoff + SPOT_FOV_MARGIN, positions)]
    return [_orthographic(direction, up, size, positions)]


#: Primitives that are convex: one cannot shadow itself where it faces the light (a line from
#: the light meets it in one front-facing point), so its own directions need no map.
CONVEX_PRIMITIVES = ("sphere", "uv-sphere", "cube", "plane")


def object_vertex_groups(scene, packed) -> list[tuple[np.ndarray, bool]]:
    """(packed vertex ids, convex) of each scene object with vertices."""
    vertex_object = np.full(len(packed.positions), -1, dtype=np.int64)
    triangle_object = packed.face_object[packed.triangle_face]
    for k in range(3):
        vertex_object[packed.triangles[:, k]] = triangle_object
    order = np.argsort(vertex_object, kind="stable")
    bounds = np.searchsorted(vertex_object[order], np.arange(len(scene.objects) + 1))
    groups = []
    for i, obj in enumerate(scene.objects):
        ids = order[bounds[i]:bounds[i + 1]]
        if len(ids):
            spec = obj.mesh
            groups.append((ids, spec.kind == "primitive" and spec.primitive in CONVEX_PRIMITIVES))
    return groups


def _cone(directions: np.ndarray, axis: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """(unit axis, half-angle) of a cone holding the unit `directions`: toward the centre of
    their bounds (or `axis`), half-angle their largest angle from it."""
    if axis is None:
        centre = 0.5 * (directions.min(axis=0) + directions.max(axis=0))
        axis = centre / max(float(np.sqrt(centre @ centre)), 1e-300)
    return axis, float(np.arccos(np.clip(directions @ axis, -1.0, 1.0)).max())


def _fitted(position, direction, positions: np.ndarray, groups=None) -> Camera:
    """An area sample's view: a square field of view (plus SPOT_FOV_MARGIN, at most
    2 AREA_MAX_HALF_ANGLE) holding the directions, from the sample, in which a lit point can
    be shadowed, in front of the emitter's plane (normal `direction`; nothing behind it is lit,
    and a segment from the sample to a point in front stays in front).

    A point P is shadowed when a surface Q lies between it and the sample, so P's direction is
    Q's: both objects' direction cones hold it. So the map covers, per object (`groups`: its
    vertex ids and whether it is convex), the cone of its front vertices when it is not convex
    (it may shadow itself), and where two objects' cones meet, the smaller of the two (which
    holds their common part). A floor under a teapot needs only the teapot's cone, not the
    floor's wide one: the map's texels go where shadows can fall. A cone is held by its
    vertices' directions (a triangle's farthest direction from an axis is at a corner); an
    object reaching behind the emitter's plane is given the widest cone. Without `groups`:
    every vertex in front as one object."""
    p = np.asarray(position, dtype=np.float64)
    normal = np.asarray(direction, dtype=np.float64)
    cap = math.radians(AREA_MAX_HALF_ANGLE)
    if groups is None:
        groups = [(np.arange(len(positions)), False)]
    cones = []  # (axis, half, convex, unit directions of its front vertices or None when it straddles)
    for ids, convex in groups:
        rel = positions[ids] - p
        ahead = rel @ normal > 0.0
        if not ahead.any():
            continue  # wholly behind the emitter: neither lit nor in the way
        d = rel[ahead] / np.sqrt((rel[ahead] ** 2).sum(axis=1))[:, None]
        if ahead.all():
            axis, half = _cone(d)
            cones.append((axis, half, convex, d))
        else:
            cones.append((normal, 0.5 * math.pi, convex, None))
    needed = {k for k, c in enumerate(cones) if not c[2]}
    for a in range(len(cones)):
        for b in range(a + 1, len(cones)):
            (xa, ha, _, _), (xb, hb, _, _) = cones[a], cones[b]
            if math.acos(max(-1.0, min(1.0, float(xa @ xb)))) <= ha + hb:
                needed.add(a if ha <= hb else b)
    if not needed and cones:
        needed = {min(range(len(cones)), key=lambda k: cones[k][1])}  # nothing can be shadowed: any map
    chosen = [cones[k] for k in sorted(needed)]
    if not chosen or any(c[3] is None for c in chosen):
        axis, half = normal, cap
    else:
        axis, half = _cone(np.concatenate([c[3] for c in chosen]))
        if axis @ normal < 0.5:  # more than 60 degrees off the normal: look along the normal
            axis, half = _cone(np.concatenate([c[3] for c in chosen]), normal)
    fov = min(2.0 * math.degrees(min(half, cap)) + SPOT_FOV_MARGIN, 2.0 * AREA_MAX_HALF_ANGLE)
    return _perspective(p, axis, _up_for(axis), fov, positions)


def _orthographic(direction: np.ndarray, up, size: int, positions: np.ndarray) -> Camera:
    """A directional light's view: looking along `direction`, the square
    that holds every vertex's projection (one texel spare at each side) and
    their depth range (with a margin), so nothing is clipped."""
    from rasterizer.geometry.transforms import view_from_world

    basis = view_from_world(Camera(position=(0.0, 0.0, 0.0), look_at=tuple(direction), up=up))[:3, :3]
    q = positions @ basis.T  # right, up, -forward coordinates
    lo, hi = q.min(axis=0), q.max(axis=0)
    extent = float(max((hi - lo).max(), 1e-12 * (1.0 + float(np.abs(q).max()))))
    half = 0.5 * float(max(hi[0] - lo[0], hi[1] - lo[1], extent * 1e-6)) * (1.0 + 2.0 / size)
    margin = 1e-3 * extent
    centre = 0.5 * (lo + hi)
    # The eye in front of the nearest vertex (largest view z), at the centre of the square.
    eye_q = np.array([centre[0], centre[1], hi[2] + margin])
    eye = basis.T @ eye_q
    depth = float(hi[2] - lo[2])
    return Camera(projection="orthographic", position=tuple(eye), look_at=tuple(eye + direction), up=up,
                  height=2.0 * half, near=0.5 * margin, far=depth + 2.0 * margin)


def view_rows(cameras, size: int, view_from_world: np.ndarray, bias: float, slope: float, pcf: int) -> np.ndarray:
    """The shadow-view table rows (`shading.shadow_lookup.S_*`) of one light's
    cameras, for shading in the camera view space of `view_from_world`."""
    from rasterizer.geometry.transforms import view_from_world as light_view
    from rasterizer.shading import shadow_lookup as sl

    world_from_view = np.linalg.inv(view_from_world)
    rows = np.zeros((len(cameras), sl.SHADOW_COLUMNS))
    for k, camera in enumerate(cameras):
        m = light_view(camera) @ world_from_view
        rows[k, sl.S_MATRIX:sl.S_MATRIX + 12] = m[:3, :4].ravel()
        if camera.projection == "perspective":
            tan_half = math.tan(math.radians(camera.fov) / 2.0)
            rows[k, sl.S_ORTHO], rows[k, sl.S_SCALE] = 0.0, 1.0 / tan_half
            rows[k, sl.S_TEXEL_A], rows[k, sl.S_TEXEL_B] = 2.0 * tan_half / size, 0.0
        else:
            half = float(camera.height) / 2.0
            rows[k, sl.S_ORTHO], rows[k, sl.S_SCALE] = 1.0, 1.0 / half
            rows[k, sl.S_TEXEL_A], rows[k, sl.S_TEXEL_B] = 0.0, 2.0 * half / size
        rows[k, sl.S_SIZE] = size
        rows[k, sl.S_BIAS], rows[k, sl.S_SLOPE], rows[k, sl.S_PCF] = bias, slope, pcf
    return rows


def with_shadows(inputs, frame):
    """The shading inputs with the frame's shadow maps: their view rows in
    the camera's view space, and each casting light's row of the light table
    naming its views (`tables.L_SHADOW`)."""
    light_maps = frame.shadow_maps
    if not light_maps:
        return inputs
    from rasterizer.shading import tables as tb

    settings = frame.settings
    kept = list(frame.plan.kept_lights)
    lights = np.array(inputs.lights, copy=True)
    rows, maps = [], []
    for lm in light_maps:
        size = lm.maps.shape[1]
        i = kept.index(lm.light)
        lights[i, tb.L_SHADOW], lights[i, tb.L_SHADOW_VIEWS] = sum(len(r) for r in rows), len(lm.cameras)
        rows.append(view_rows(lm.cameras, size, frame.matrices.view_from_world, settings.shadow_bias,
                              settings.shadow_slope_bias, settings.shadow_pcf))
        maps.append(lm.maps)
    dtype = inputs.dtype
    return dataclasses.replace(inputs, lights=lights,
                               shadow_views=np.ascontiguousarray(np.concatenate(rows), dtype=dtype),
                               shadow_maps=np.ascontiguousarray(maps[0] if len(maps) == 1 else np.concatenate(maps),
                                                                dtype=dtype))
