"""Numerical stability properties over every visibility path and backend.

What the per-module tests check on one path (the z-buffer against the
brute-force reference, scanline against the z-buffer on Numba, closed forms
of shading), checked here on all of them -- z-buffer, scanline and A-buffer
(every surface opaque), each on Numba and NumPy -- against the exact
rational oracle (`tests/exact_oracle.py`), with inputs drawn to be hard
(`tests/strategies.py`: ties on pixel centres and scanlines, slivers,
degenerate triangles, fans, strips, convex and star-shaped polygons, whole
scenes). Heavy properties are marked `stability`; their example counts are
a fraction of the profile's (`HYPOTHESIS_PROFILE=thorough` scales them up).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.conventions import SUBPIXEL_SCALE
from tests import exact_oracle as eo
from tests import strategies as S
from tests.hard_cases.runner import COMBOS, render_fixed

P = SUBPIXEL_SCALE
W = H = 12


pytestmark = pytest.mark.usefixtures("one_numba_thread")


def scaled(fraction: float, minimum: int = 5):
    """A fraction of the active profile's example count."""
    return settings(max_examples=max(minimum, int(settings.default.max_examples * fraction)))


def combos(*paths):
    chosen = [(p, b) for p, b in COMBOS if not paths or p in paths]
    return pytest.mark.parametrize("path, backend", chosen, ids=[f"{p}-{b}" for p, b in chosen])


def oracle_fixed(tris, depths=None, width=W, height=H):
    return eo.rasterize([eo.from_fixed([v[0] for v in t], [v[1] for v in t]) for t in tris], width, height, depths)


# -- coverage: partitions, triangulations, invariances ----------------------------------


@pytest.mark.stability
@combos()
@scaled(0.5)
@given(mesh=st.one_of(S.fan(W), S.strip(W)))
def test_shared_edge_partition_on_fans_and_strips(path, backend, mesh):
    """Triangles of a fan or strip share edges (and, in a closed fan, a vertex):
    rendered one by one, no pixel is covered twice, and together they cover
    exactly the oracle's union."""
    count = np.zeros((H, W), dtype=np.int64)
    for t in mesh:
        ids, _ = render_fixed([t], None, W, H, path, backend)
        count += ids >= 0
    assert count.max() <= 1
    together, _ = render_fixed(mesh, None, W, H, path, backend)
    want = oracle_fixed(mesh)
    np.testing.assert_array_equal(together >= 0, want.ids_array() >= 0)
    np.testing.assert_array_equal(count, want.count_array())


@pytest.mark.stability
@combos()
@scaled(0.5)
@given(poly=S.convex_polygon(W))
def test_convex_polygon_coverage_is_the_same_for_every_triangulation(path, backend, poly):
    """A convex polygon fanned from each of its vertices in turn (every choice
    of diagonals a fan can make) covers the same pixels, and they are the
    exact oracle's."""
    want = oracle_fixed(S.fan_triangulation(poly, 0))
    assert want.count_array().max() <= 1
    for apex in range(len(poly)):
        ids, _ = render_fixed(S.fan_triangulation(poly, apex), None, W, H, path, backend)
        np.testing.assert_array_equal(ids >= 0, want.ids_array() >= 0, err_msg=f"fan from vertex {apex}")


@pytest.mark.stability
@combos()
@scaled(0.5)
@given(star=S.star_polygon(16))
def test_concave_polygon_through_the_pipeline_equals_the_oracle(path, backend, star):
    """A (usually concave) polygon as one n-gon face, triangulated by the
    renderer (ear clipping), drawn 1:1 orthographically: the pixels of the
    exact polygon -- computed as the oracle's fan around the kernel point,
    a different triangulation with an extra vertex."""
    verts, kernel = star
    size = 16
    positions = [[x / P, size - y / P, 0.0] for x, y in verts]
    scene = rz.scene_from_dict({
        "render": {"width": size, "height": size, "background": [0, 0, 0], "output": {"encoding": "linear"}},
        "camera": {"projection": "orthographic", "position": [size / 2, size / 2, 5], "look_at": [size / 2, size / 2, 0],
                   "height": size, "near": 1, "far": 10},
        "materials": {"w": {"model": "unlit", "diffuse": [1, 1, 1]}},
        "objects": [{"mesh": {"positions": positions, "faces": [list(range(len(verts)))]}, "material": "w"}],
    })
    n = len(verts)
    fan = [(kernel, verts[i], verts[(i + 1) % n]) for i in range(n)]
    want = oracle_fixed(fan, width=size, height=size)
    assume(want.count_array().max() <= 1)  # the kernel point sees every edge (no rounding fold)
    r = rz.render(scene, visibility=path, backend=backend)
    np.testing.assert_array_equal(r.face >= 0, want.ids_array() >= 0)


@combos("scanline", "abuffer")
@given(tri=S.hard_triangle(W), shift=st.integers(0, 2))
def test_vertex_order_invariance(path, backend, tri, shift):
    """Rotating or reversing the vertices changes nothing (the z-buffer's own
    test covers that path; here the scanline engine and the A-buffer)."""
    base, _ = render_fixed([tri], None, W, H, path, backend)
    for order in (tri[shift:] + tri[:shift], tri[::-1]):
        ids, _ = render_fixed([order], None, W, H, path, backend)
        np.testing.assert_array_equal(ids, base)


@combos("scanline", "abuffer")
@given(tri=S.hard_triangle(W), dx=st.integers(-3, 3), dy=st.integers(-3, 3))
def test_integer_translation_invariance(path, backend, tri, dx, dy):
    size, offset = W + 12, 6
    placed = [(x + offset * P, y + offset * P) for x, y in tri]
    moved = [(x + (dx + offset) * P, y + (dy + offset) * P) for x, y in tri]
    a, _ = render_fixed([placed], None, size, size, path, backend)
    b, _ = render_fixed([moved], None, size, size, path, backend)
    np.testing.assert_array_equal(np.roll(np.roll(a >= 0, dy, axis=0), dx, axis=1), b >= 0)


# -- visibility: every path == the exact oracle -------------------------------------------


@pytest.mark.stability
@combos()
@scaled(1.0)
@given(tris=st.lists(S.hard_triangle(W), min_size=1, max_size=6), data=st.data())
def test_every_path_equals_the_exact_oracle(path, backend, tris, data):
    """Per-vertex depths on few bits (triangles interpenetrate and overlap
    cyclically): scanline == z-buffer == A-buffer (opaque) == the exact
    oracle, id and depth, wherever the exact depth gap is resolvable."""
    z = [tuple(data.draw(S.dyadic_depth()) for _ in range(3)) for _ in tris]
    ids, depth = render_fixed(tris, z, W, H, path, backend)
    want = oracle_fixed(tris, z)
    clear = ~want.ambiguous_array(2.0**-44)
    np.testing.assert_array_equal(ids[clear], want.ids_array()[clear])
    cov = ids >= 0
    np.testing.assert_array_equal(cov, want.ids_array() >= 0)
    np.testing.assert_allclose(depth[cov], want.depth_array()[cov], rtol=0, atol=1e-12)


TALL = 70  # rows: crosses the z-buffer's 16-row and the scanline's 32-row bands
tall_point = st.tuples(S.fixed_coord(W), S.fixed_coord(TALL))


@pytest.mark.stability
@combos()
@scaled(0.5)
@given(tris=st.lists(st.tuples(tall_point, tall_point, tall_point), min_size=1, max_size=5), data=st.data())
def test_every_path_equals_the_exact_oracle_across_row_bands(path, backend, tris, data):
    """Tall triangles in a 12 x 70 image, vertices often on centre rows and
    pixel corners at band boundaries: each band starts its own active edge
    table and span walk, and must continue the edges of the band above exactly."""
    z = [tuple(data.draw(S.dyadic_depth()) for _ in range(3)) for _ in tris]
    ids, _ = render_fixed(tris, z, W, TALL, path, backend)
    want = oracle_fixed(tris, z, W, TALL)
    clear = ~want.ambiguous_array(2.0**-44)
    np.testing.assert_array_equal(ids[clear], want.ids_array()[clear])
    np.testing.assert_array_equal(ids >= 0, want.ids_array() >= 0)


@combos()
@scaled(1.0)
@given(tris=st.lists(S.hard_triangle(W), min_size=2, max_size=6), data=st.data())
def test_submission_order_does_not_matter_for_distinct_depths(path, backend, tris, data):
    n = len(tris)
    depths = [(k + 1) / (n + 1) for k in data.draw(st.permutations(range(n)))]
    perm = data.draw(st.permutations(range(n)))
    a, da = render_fixed(tris, depths, W, H, path, backend)
    b, db = render_fixed([tris[i] for i in perm], [depths[i] for i in perm], W, H, path, backend)
    mapped = np.where(b >= 0, np.asarray(perm)[np.maximum(b, 0)], -1)
    np.testing.assert_array_equal(mapped, a)
    np.testing.assert_array_equal(da, db)


# -- whole scenes ---------------------------------------------------------------------------


# Whole-scene properties render with the plan's pruning, as users do (one
# compiled shading kernel serves every variant); the plan's own tests check
# that pruning never changes the image.


def render_all(scene_dict, **kw):
    scene = rz.scene_from_dict(scene_dict)
    return {(p, b): rz.render(scene, visibility=p, backend=b, **kw) for p, b in COMBOS}


@pytest.mark.stability
@scaled(0.5)
@given(d=S.scene_dict(), shading=st.sampled_from(["flat", "gouraud", "phong"]))
def test_scenes_depth_in_unit_interval_finite_shading_and_paths_agree(d, shading):
    """Random valid scenes (primitives, inline triangles and polygons, every
    reflection model, point/spot/directional lights with edge-case
    parameters) on every path and backend: depth in [0, 1], radiance finite
    and non-negative; the A-buffer (all opaque) equals the z-buffer bit for
    bit, and the scanline engine equals it in depth (and in face wherever
    the depth does not tie)."""
    results = render_all(d, shading=shading)
    ref = results[("zbuffer", "numba")]
    for key, r in results.items():
        cov = r.face >= 0
        assert ((r.depth[cov] >= 0) & (r.depth[cov] <= 1)).all(), key
        assert np.isfinite(r.rgb).all() and (r.rgb >= 0).all(), key
        if key[0] == "abuffer" or key == ("zbuffer", "numpy"):
            np.testing.assert_array_equal(r.face, ref.face, err_msg=str(key))
            np.testing.assert_array_equal(r.depth, ref.depth, err_msg=str(key))
        else:
            np.testing.assert_array_equal(cov, ref.face >= 0, err_msg=str(key))
            np.testing.assert_allclose(r.depth[cov], ref.depth[cov], rtol=0, atol=1e-12, err_msg=str(key))
        np.testing.assert_allclose(r.rgb, results[(key[0], "numba")].rgb, rtol=1e-9, atol=1e-12, err_msg=str(key))


def _scaled_scene(d, s):
    d = {**d, "camera": dict(d["camera"]), "objects": [dict(o) for o in d["objects"]]}
    cam = d["camera"]
    for k in ("position", "look_at"):
        cam[k] = [s * v for v in cam[k]]
    cam["near"], cam["far"] = cam["near"] * s, cam["far"] * s
    if "height" in cam:
        cam["height"] = cam["height"] * s
    for o in d["objects"]:
        t = dict(o["transform"])
        t["translate"] = [s * v for v in t["translate"]]
        t["scale"] = t["scale"] * s
        o["transform"] = t
    lights = []
    for light in d.get("lights", []):
        light = dict(light)
        if "position" in light:
            light["position"] = [s * v for v in light["position"]]
            light["attenuation"] = [1, 0, 0]  # distance attenuation is not scale invariant
        lights.append(light)
    d["lights"] = lights
    return d


@pytest.mark.stability
@scaled(0.5)
@given(d=S.scene_dict(), k=st.integers(-3, 6), data=st.data())
def test_uniform_scale_invariance_of_the_projection(d, k, data):
    """Scaling the world, the camera distance (position, near, far, view
    height) and the lights together by 2^k gives the same image: the same
    faces and depths bit for bit, and the same radiance."""
    path, backend = data.draw(st.sampled_from(COMBOS))
    base = _scaled_scene(d, 1.0)
    a = rz.render(rz.scene_from_dict(base), visibility=path, backend=backend, prune=False)
    b = rz.render(rz.scene_from_dict(_scaled_scene(d, 2.0**k)), visibility=path, backend=backend, prune=False)
    np.testing.assert_array_equal(a.face, b.face)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-12, atol=1e-15)


def _fragments(scene, path, backend):
    """(Fragments-like (triangle, bary) per pixel, packed scene) through the pipeline's stages."""
    from rasterizer.geometry.clipping import clip_triangles
    from rasterizer.geometry.transforms import apply_homogeneous, clip_from_view, view_from_world
    from rasterizer.pack import pack_scene
    from rasterizer.frontend.setup import setup_triangles

    packed = pack_scene(scene)
    w, h = scene.render.width, scene.render.height
    m = clip_from_view(scene.camera, w / h) @ view_from_world(scene.camera)
    clipped = clip_triangles(apply_homogeneous(m, packed.positions), packed.triangles)
    screen = setup_triangles(clipped, w, h, packed.triangle_cull)
    if path == "abuffer":
        from rasterizer.visibility.abuffer import abuffer
        from rasterizer.visibility.zbuffer import resolve_points

        lists = abuffer(screen, np.ones(len(screen), dtype=bool), 1, 1, backend)
        rows, cols = np.nonzero(lists.cut_tri >= 0)
        tri = np.full((h, w), -1, dtype=np.int64)
        bary = np.zeros((h, w, 3))
        _, b, src = resolve_points(screen, lists.cut_tri[rows, cols], cols, rows)
        tri[rows, cols], bary[rows, cols] = src, b
        return tri, bary, packed
    from rasterizer.visibility.scanline import scanline
    from rasterizer.visibility.zbuffer import zbuffer

    f = (zbuffer if path == "zbuffer" else scanline)(screen, backend)
    return f.triangle, f.bary, packed


def _camera_rays(cam, w, h):
    """Per pixel centre: ray origin and unit direction, from the camera dict alone."""
    eye, at, up = (np.asarray(cam[k], float) for k in ("position", "look_at", "up"))
    f = (at - eye) / np.linalg.norm(at - eye)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    cols, rows = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    x, y = 2 * cols / w - 1, 1 - 2 * rows / h
    if cam["projection"] == "perspective":
        t = math.tan(math.radians(cam["fov"]) / 2)
        d = f + (x * t * w / h)[..., None] * r + (y * t)[..., None] * u
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        o = np.broadcast_to(eye, d.shape)
        footprint = 2 * t / h  # world units per pixel per unit of distance
    else:
        half = cam["height"] / 2
        o = eye + (x * half * w / h)[..., None] * r + (y * half)[..., None] * u
        d = np.broadcast_to(f, o.shape)
        footprint = None
    return o, d, footprint


@pytest.mark.stability
@combos()
@scaled(0.5)
@given(cam=S.camera(), normal=S.unit_vector(), data=st.data())
def test_perspective_correct_barycentrics_reproduce_the_ray_hit(path, backend, cam, normal, data):
    """A large triangle in a random plane through the look-at point: at every
    covered pixel, the fragment's barycentrics applied to the triangle's
    world vertices give the point where the pixel-centre ray meets the plane
    (to within the 1/256-pixel snapping, measured in world units)."""
    at = np.asarray(cam["look_at"], float)
    n = np.asarray(normal)
    view_dir = at - np.asarray(cam["position"], float)
    view_dir /= np.linalg.norm(view_dir)
    assume(abs(n @ view_dir) > 0.3)  # not grazing: a pixel stays a small patch of the plane
    a = np.cross(n, [0.3, 0.5, 0.8])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    size = data.draw(st.floats(1.0, 6.0))
    verts = [at + size * (np.cos(t) * a + np.sin(t) * b) for t in (0.3, 2.4, 4.4)]
    w = h = 16
    scene = rz.scene_from_dict({
        "render": {"width": w, "height": h}, "camera": cam,
        "materials": {"u": {"model": "unlit"}},
        "objects": [{"mesh": {"positions": [v.tolist() for v in verts], "faces": [[0, 1, 2]]}, "material": "u"}],
    })
    tri, bary, packed = _fragments(scene, path, backend)
    cov = tri >= 0
    assume(cov.sum() >= 3)
    np.testing.assert_allclose(bary[cov].sum(axis=1), 1.0, atol=1e-9)
    corners = packed.positions[packed.triangles[tri[cov]]]  # (N, 3 corners, 3)
    p = np.einsum("nk,nkc->nc", bary[cov], corners)
    o, d, footprint = _camera_rays(cam, w, h)
    o, d = o[cov], d[cov]
    t = ((at - o) @ n) / (d @ n)
    hit = o + t[:, None] * d
    cos = np.abs(d @ n)
    per_pixel = (t * footprint if footprint is not None else cam["height"] / h) / cos
    err = np.linalg.norm(p - hit, axis=1)
    assert (err <= 0.01 * per_pixel + 1e-9 * (1 + np.abs(t))).all(), (err / per_pixel).max()


# -- shading --------------------------------------------------------------------------------


def _tables(material, lights):
    from rasterizer.shading.tables import light_table, material_table

    scene = rz.scene_from_dict({"materials": {"m": material}, "lights": lights})
    return material_table([scene.materials["m"]]), light_table(scene.lights, np.eye(4))


special = st.sampled_from([(0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (1e-300, 0.0, 0.0), (1.0, 0.0, 0.0)])
vec = st.tuples(*[st.floats(-1e3, 1e3, allow_nan=False)] * 3)


@scaled(0.5)
@given(mat=S.material(), lights=st.lists(S.light(), min_size=1, max_size=3),
       pts=st.lists(st.tuples(st.one_of(vec, special), st.one_of(vec, special)), min_size=1, max_size=16))
def test_shading_is_finite_on_the_array_path(mat, lights, pts):
    """The NumPy path (the body on arrays), with zero vectors, the point at
    the eye or at a light, L = -V and every model and light kind mixed in
    one array: finite, non-negative, equal to the jitted scalar version."""
    from rasterizer.jit import python_function
    from rasterizer.shading.illumination import shade_point

    mats, table = _tables(mat, lights)
    p = np.array([a for a, _ in pts])
    n = np.array([b for _, b in pts])
    # Put some points exactly at a light's position (d = 0).
    pos = [l_["position"] for l_ in lights if "position" in l_]
    if pos:
        p[::3] = pos[0]
    out = np.stack(python_function(shade_point)(*p.T, *n.T, mats, 0, table, 0.1, 0.2, 0.3), axis=1)
    assert np.isfinite(out).all() and (out >= 0).all()
    one = np.array([shade_point(*p[i], *n[i], mats, 0, table, 0.1, 0.2, 0.3) for i in range(len(p))])
    np.testing.assert_allclose(out, one, rtol=1e-9, atol=1e-300)


@given(a=st.tuples(st.floats(0, 2), st.floats(0, 2), st.floats(0, 2)).filter(lambda a: sum(a) > 1e-3),
       kind=st.sampled_from(["point", "spot"]))
def test_attenuation_is_monotone_in_distance(a, kind):
    """A Lambertian surface facing a light moved away along the normal:
    radiance never increases with distance (1 / (a0 + a1 d + a2 d^2)),
    on the array path and jitted."""
    from rasterizer.jit import python_function
    from rasterizer.shading.illumination import shade_point

    light = {"type": kind, "position": [0, 0, 0], "attenuation": list(a)}
    if kind == "spot":
        light.update(direction=[0, 0, -1], cutoff=45, exponent=3)
    mats, table = _tables({"model": "lambert", "ambient": [0, 0, 0], "diffuse": [1, 1, 1]}, [light])
    d = np.concatenate([[0.0, 1e-12, 1e-6], np.geomspace(1e-3, 1e6, 200)])
    z = -d
    zeros = np.zeros_like(d)
    out = python_function(shade_point)(zeros, zeros, z, zeros, zeros, zeros + 1.0, mats, 0, table, 0.0, 0.0, 0.0)[0]
    assert np.isfinite(out).all()
    assert (np.diff(out[1:]) <= 1e-15 * out[1:-1]).all()  # d = 0 itself: L is undefined, the term is 0
    jitted = np.array([shade_point(0.0, 0.0, zi, 0.0, 0.0, 1.0, mats, 0, table, 0.0, 0.0, 0.0)[0] for zi in z])
    np.testing.assert_allclose(jitted, out, rtol=1e-12, atol=0)


@given(cutoff=st.floats(0, 90), exponent=st.floats(0, 128), dist=st.floats(0.1, 100))
def test_spot_falloff_is_monotone_in_angle_and_zero_outside(cutoff, exponent, dist):
    """Points on a circle around a spot, each facing the light: radiance
    never increases with the angle off the axis, is 0 past the cutoff, and
    follows cos^exponent inside."""
    from rasterizer.jit import python_function
    from rasterizer.shading.illumination import shade_point

    light = {"type": "spot", "position": [0, 0, 0], "direction": [0, 0, -1], "cutoff": cutoff, "exponent": exponent}
    mats, table = _tables({"model": "lambert", "ambient": [0, 0, 0], "diffuse": [1, 1, 1]}, [light])
    ang = np.linspace(0, math.radians(120), 400)
    p = np.stack([dist * np.sin(ang), np.zeros_like(ang), -dist * np.cos(ang)], axis=1)
    n = -p / dist
    out = python_function(shade_point)(*p.T, *n.T, mats, 0, table, 0.0, 0.0, 0.0)[0]
    assert np.isfinite(out).all()
    assert (np.diff(out) <= 1e-12).all()
    cos_cut = math.cos(math.radians(cutoff))
    outside = np.cos(ang) < cos_cut - 1e-12
    assert (out[outside] == 0).all()
    inside = np.cos(ang) > cos_cut + 1e-12
    np.testing.assert_allclose(out[inside], np.cos(ang[inside]) ** exponent, rtol=1e-9, atol=1e-300)


@pytest.mark.stability
@scaled(0.5)
@given(d=S.scene_dict(lights=False), la=S.light(), lb=S.light(), shading=st.sampled_from(["flat", "gouraud", "phong"]),
       data=st.data())
def test_superposition_of_lights_before_clamping(d, la, lb, shading, data):
    """Through the whole pipeline: the image lit by lights A and B equals the
    image lit by A plus the image lit by B minus the unlit one (which holds
    the background, emission and global ambient once), on any path and
    backend, translucent surfaces included (compositing is linear too)."""
    path, backend = data.draw(st.sampled_from(COMBOS))
    def img(lights):
        return rz.render(rz.scene_from_dict({**d, "lights": lights}), visibility=path, backend=backend,
                         shading=shading, prune=False).rgb
    both, a, b, none = img([la, lb]), img([la]), img([lb]), img([])
    np.testing.assert_allclose(both, a + b - none, rtol=1e-9, atol=1e-9 * (1 + np.abs(both).max()))


# Normalized-BRDF energy and reciprocity: tests/test_shading_models.py.

# -- transparency -----------------------------------------------------------------------------


@scaled(0.5)
@given(layers=st.lists(st.tuples(st.floats(0, 1), st.tuples(*[st.floats(0, 1)] * 3)), min_size=1, max_size=6),
       cut=st.one_of(st.none(), st.tuples(*[st.floats(0, 1)] * 3)),
       masks=st.lists(st.integers(1, 15), min_size=6, max_size=6), samples=st.sampled_from([1, 2]))
def test_compositing_kernels_equal_any_bracketing_of_over(layers, cut, masks, samples):
    """The A-buffer's compositing (Numba kernel and NumPy oracle) equals the
    over operator folded from the front and from the back (associativity),
    per coverage sample, then box-filtered."""
    from rasterizer.visibility.abuffer_kernels import composite
    from rasterizer.shading.transparency import composite_numpy, over
    from rasterizer.visibility.abuffer import empty_lists

    k = len(layers)
    n_s = samples * samples
    full = (1 << n_s) - 1
    lists = empty_lists(1, 1, 8, samples)
    lists.count[0, 0] = k
    mask = [(m & full) or full for m in masks[:k]] if samples > 1 else [1] * k
    lists.mask[0, 0, :k] = mask
    lists.tri[0, 0, :k] = np.arange(k)
    layer_rgb = np.zeros((1, 1, 8, 3))
    layer_alpha = np.zeros((1, 1, 8))
    for i, (a, c) in enumerate(layers):
        layer_rgb[0, 0, i], layer_alpha[0, 0, i] = c, a
    cut_rgb = np.zeros((1, 1, 3))
    background = np.array([0.2, 0.4, 0.6])
    if cut is not None:
        lists.cut_tri[0, 0] = 99
        cut_rgb[0, 0] = cut
    behind = np.array(cut if cut is not None else background, dtype=float)
    out = np.empty((1, 1, 3))
    composite(lists.count, lists.mask, layer_rgb, layer_alpha, lists.cut_tri, cut_rgb, background, n_s, out)
    oracle = composite_numpy(lists, layer_rgb, layer_alpha, cut_rgb, background)
    # Per sample: the layers covering it, premultiplied, over the opaque back.
    left = np.zeros(3)
    right = np.zeros(3)
    for s in range(n_s):
        stack = [(np.asarray(c, float) * a, a) for (a, c), m in zip(layers, mask) if (m >> s) & 1]
        stack.append((behind, 1.0))
        acc = stack[0]
        for item in stack[1:]:  # ((l0 over l1) over l2) ...
            acc = over(*acc, *item)
        left += acc[0]
        acc = stack[-1]
        for item in reversed(stack[:-1]):  # l0 over (l1 over (l2 ...))
            acc = over(*item, *acc)
        right += acc[0]
    left, right = left / n_s, right / n_s
    np.testing.assert_allclose(left, right, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out[0, 0], left, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(oracle[0, 0], left, rtol=1e-12, atol=1e-12)


# -- culling ------------------------------------------------------------------------------------


@pytest.mark.stability
@scaled(0.25)
@given(cam=S.camera(), kind=st.sampled_from(["sphere", "cube"]), rot=st.tuples(*[st.floats(-180, 180)] * 3),
       data=st.data())
def test_culling_a_closed_convex_mesh_seen_from_outside_changes_nothing(cam, kind, rot, data):
    """From outside a closed convex mesh, back faces are always hidden behind
    front faces: culling them leaves the faces and depths bit for bit the
    same, on every path and backend (front-face detection after the
    viewport's y flip, and the winding of packed triangles, must agree)."""
    path, backend = data.draw(st.sampled_from(COMBOS))
    obj = {"mesh": kind, "transform": {"rotate": list(rot), "scale": 1.5}}
    if kind == "sphere":
        obj["subdivisions"] = data.draw(st.integers(0, 2))
    eye = np.asarray(cam["position"], float)
    assume(np.linalg.norm(eye) > 1.5 + cam["near"])  # the mesh (radius <= 1.5) is in front of the near plane
    base = {"render": {"width": 16, "height": 16}, "camera": {**cam, "look_at": [0, 0, 0]}, "objects": [obj]}
    a = rz.render(rz.scene_from_dict(base), visibility=path, backend=backend)
    # A mesh smaller than a pixel may cover no pixel centre at all; then
    # there is nothing to cull and nothing to compare.
    assume((a.face >= 0).sum() >= 4)
    culled = {**base, "objects": [{**obj, "cull": True}]}
    b = rz.render(rz.scene_from_dict(culled), visibility=path, backend=backend)
    np.testing.assert_array_equal(a.face, b.face)
    np.testing.assert_array_equal(a.depth, b.depth)
    assert b.stats["triangles_rasterized"] <= a.stats["triangles_rasterized"]
