"""`pack_scene` is fast, and bit for bit the straightforward formula.

`reference_pack` below is the plain version of the pack stage (one
`np.add.at` for the face centroids, `transforms.apply_directions` for the
normals, one `np.concatenate` per array). The fast `pack_scene` must give the
same bytes for every array, on scenes with polygon faces of every size
(including polygons larger than its vectorized face sizes), mirrored and
non-uniformly scaled transforms, several objects and signed zeros.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer.geometry.build import mesh_from_spec
from rasterizer.geometry.transforms import apply_directions, normal_matrix, world_from_object
from rasterizer.pack import PackedScene, face_centroids, material_rows, pack_scene
from rasterizer.scene.schema import DEFAULT_MATERIAL

ROOT = Path(__file__).resolve().parents[1]


def reference_pack(scene) -> dict:
    """The straightforward pack: what `pack_scene` computed before it was made fast."""
    names = sorted(scene.materials)
    materials = [DEFAULT_MATERIAL] + [scene.materials[n] for n in names]
    material_row = material_rows(scene)
    parts = {k: [] for k in ("p", "n", "tri", "tface", "tmat", "tcull", "fn", "fc", "fmat", "fobj", "vmat")}
    v_base = f_base = 0
    uvs = []  # per object: its texture coordinates, or zeros
    for obj_id, obj in enumerate(scene.objects):
        mesh = mesh_from_spec(obj.mesh)
        uvs.append((mesh.uvs is not None, mesh.uvs if mesh.uvs is not None else np.zeros((mesh.n_vertices, 2))))
        m = world_from_object(obj.transform)
        mat = material_row.get(obj.material, 0)
        nm = normal_matrix(m)
        tris = mesh.triangles
        if np.linalg.det(m[:3, :3]) < 0:
            tris = tris[:, [0, 2, 1]]
        counts = np.diff(mesh.face_offsets)
        face_of_index = np.repeat(np.arange(mesh.n_faces), counts)
        p_world = mesh.positions @ m[:3, :3].T + m[:3, 3]  # the straightforward apply_points
        centroids = np.zeros((mesh.n_faces, 3))
        np.add.at(centroids, face_of_index, p_world[mesh.face_indices])
        centroids /= np.maximum(counts, 1)[:, None]
        parts["p"].append(p_world)
        parts["n"].append(_apply_directions_reference(nm, mesh.normals))
        parts["tri"].append(tris + v_base)
        parts["tface"].append(mesh.triangle_face + f_base)
        parts["tmat"].append(np.full(len(tris), mat, dtype=np.int64))
        parts["tcull"].append(np.full(len(tris), obj.cull_backfaces, dtype=bool))
        parts["fn"].append(_apply_directions_reference(nm, mesh.face_normals))
        parts["fc"].append(centroids)
        parts["fmat"].append(np.full(mesh.n_faces, mat, dtype=np.int64))
        parts["fobj"].append(np.full(mesh.n_faces, obj_id, dtype=np.int64))
        parts["vmat"].append(np.full(mesh.n_vertices, mat, dtype=np.int64))
        v_base += mesh.n_vertices
        f_base += mesh.n_faces

    def cat(key, shape, dtype):
        if not parts[key]:
            return np.zeros(shape, dtype=dtype)
        return np.ascontiguousarray(np.concatenate(parts[key]).astype(dtype, copy=False))

    # A textured material in use packs colour factors of 1 (the texture multiplies them).
    textured_rows = [i for i, m in enumerate(materials) if m.diffuse_map is not None]
    textured = bool(np.isin(cat("tmat", (0,), np.int64), textured_rows).any())
    return dict(
        positions=cat("p", (0, 3), np.float64),
        normals=cat("n", (0, 3), np.float64),
        triangles=cat("tri", (0, 3), np.int64),
        triangle_face=cat("tface", (0,), np.int64),
        triangle_material=cat("tmat", (0,), np.int64),
        triangle_cull=cat("tcull", (0,), bool),
        face_normals=cat("fn", (0, 3), np.float64),
        face_centroids=cat("fc", (0, 3), np.float64),
        face_material=cat("fmat", (0,), np.int64),
        face_object=cat("fobj", (0,), np.int64),
        vertex_material=cat("vmat", (0,), np.int64),
        materials=tuple(materials),
        object_names=tuple(o.name for o in scene.objects),
        # No scene here has vertex colours (tests/test_vertex_colours.py packs and renders them).
        vertex_colors=np.ones((v_base, 3)) if textured else None,
        face_colors=np.ones((f_base, 3)) if textured else None,
        # Texture coordinates where an object has them, (0, 0) elsewhere; None when none has.
        vertex_uvs=np.concatenate([u for _, u in uvs]) if any(has for has, _ in uvs) else None,
        textured=textured,
    )


def assert_bitwise_equal(packed: PackedScene, ref: dict) -> None:
    for f in dataclasses.fields(PackedScene):
        got, want = getattr(packed, f.name), ref[f.name]
        if isinstance(want, np.ndarray):
            assert got.dtype == want.dtype and got.shape == want.shape, f.name
            assert np.array_equal(got, want), f.name
            # Bytes, not just values: signed zeros and NaN payloads too.
            assert got.tobytes() == want.tobytes(), f.name
            assert got.flags.c_contiguous and got.flags.writeable, f.name
        else:
            assert got == want, f.name


def _polygon_ring(n: int, radius: float, z: float) -> list[list[float]]:
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return [[float(radius * np.cos(t)), float(radius * np.sin(t)), z] for t in a]


def _polygon_mesh() -> dict:
    """Faces of 3 to 12 corners, in mixed order (no contiguous run per size),
    one large polygon (beyond the vectorized sizes), and vertices with signed
    zero coordinates whose centroid sum starts at -0.0."""
    positions: list[list[float]] = []
    faces: list[list[int]] = []
    for i, n in enumerate([4, 3, 5, 3, 12, 4, 6, 3, 8, 9, 4, 7, 3, 40, 4]):
        base = len(positions)
        positions += _polygon_ring(n, 0.3 + 0.05 * i, -0.1 * i)
        faces.append(list(range(base, base + n)))
    base = len(positions)
    positions += [[-0.0, -0.0, -0.0], [-0.0, 1.0, -0.0], [-0.0, 1.0, 1.0]]  # x = -0.0 everywhere
    faces.append([base, base + 1, base + 2])
    return {"positions": positions, "faces": faces}


def _scene(objects, materials=None):
    return rz.scene_from_dict({"materials": materials or {"red": {"diffuse": [0.8, 0.1, 0.1]}}, "objects": objects})


SCENES = {
    "uv-sphere (triangle caps, quad body)": lambda: _scene(
        [{"name": "s", "mesh": "uv-sphere", "segments": 64, "rings": 33, "material": "red"}]
    ),
    "polygons": lambda: _scene([{"name": "p", "mesh": _polygon_mesh(), "material": "red"}]),
    "polygons, mirrored and sheared": lambda: _scene(
        [
            {
                "name": "p",
                "mesh": _polygon_mesh(),
                "transform": {
                    "scale": [-1.5, 0.5, 2.0],
                    "rotate": [10.0, 20.0, 30.0],
                    "translate": [0.1, -0.2, 0.3],
                    "matrix": [[1, 0.3, 0, 0], [0, 1, 0, 0], [0.2, 0, 1, 0], [0, 0, 0, 1]],
                },
            }
        ]
    ),
    "several objects": lambda: _scene(
        [
            {"name": "a", "mesh": "sphere", "subdivisions": 2, "transform": {"translate": [-1, 0, -3]}},
            {"name": "b", "mesh": "cube", "material": "red", "transform": {"scale": [1, -1, 1]}, "cull": True},
            {"name": "c", "mesh": _polygon_mesh(), "transform": {"rotate": [0, 90, 0], "scale": [2, 2, 2]}},
            {"name": "d", "mesh": "plane", "divisions": 3, "transform": {"scale": [-1, 1, -1]}},
            {"name": "e", "mesh": "teapot", "level": 2, "material": "red"},
            {"name": "f", "mesh": "uv-sphere", "segments": 16, "rings": 8, "transform": {"scale": [1, 1, -1]}},
        ]
    ),
    "OBJ file": lambda: rz.load_scene(ROOT / "scenes" / "obj.toml"),
    "no objects": lambda: _scene([]),
}


@pytest.mark.parametrize("name", sorted(SCENES))
def test_pack_scene_equals_the_straightforward_formula(name):
    scene = SCENES[name]()
    assert_bitwise_equal(pack_scene(scene), reference_pack(scene))


@pytest.mark.parametrize("path", sorted((ROOT / "scenes").glob("*.toml")), ids=lambda p: p.stem)
def test_pack_scene_equals_the_straightforward_formula_on_the_example_scenes(path):
    scene = rz.load_scene(path)
    assert_bitwise_equal(pack_scene(scene), reference_pack(scene))


def test_face_centroids_sum_in_index_order_from_zero():
    """Random polygon soup: every face size 3..20 in random order, random
    signs (and signed zeros) and magnitudes, against `np.add.at`."""
    rng = np.random.default_rng(7)
    counts = rng.integers(3, 21, size=2000)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    points = rng.standard_normal((500, 3)) * 10.0 ** rng.integers(-8, 9, size=(500, 1))
    points[rng.random((500, 3)) < 0.1] = -0.0
    indices = rng.integers(0, len(points), size=int(offsets[-1])).astype(np.int64)
    want = np.zeros((len(counts), 3))
    np.add.at(want, np.repeat(np.arange(len(counts)), counts), points[indices])
    want /= counts[:, None]
    got = face_centroids(points, indices, offsets)
    assert got.tobytes() == want.tobytes()


def test_face_centroids_of_invalid_indices_behave_as_numpy_indexing():
    points = np.arange(15, dtype=np.float64).reshape(5, 3)
    offsets = np.array([0, 3, 7])
    negative = np.array([0, -1, 2, 1, 2, -3, 4])
    want = np.zeros((2, 3))
    np.add.at(want, np.repeat(np.arange(2), np.diff(offsets)), points[negative])
    want /= np.diff(offsets)[:, None]
    assert face_centroids(points, negative, offsets).tobytes() == want.tobytes()
    with pytest.raises(IndexError):
        face_centroids(points, np.array([0, 1, 5]), np.array([0, 3]))


def test_packed_arrays_never_alias_the_cached_primitive_meshes():
    """Primitives are cached, read-only and shared (geometry/build.py); the
    packed arrays are new, writeable arrays, so writing to them cannot change
    the cache or the next pack of the same scene."""
    scene = _scene([{"name": "s", "mesh": "uv-sphere", "segments": 8, "rings": 4}])
    mesh = mesh_from_spec(scene.objects[0].mesh)
    first = pack_scene(scene)
    before = pack_scene(scene)
    for f in dataclasses.fields(PackedScene):
        a = getattr(first, f.name)
        if isinstance(a, np.ndarray):
            assert a.flags.writeable, f.name
            for cached in (mesh.positions, mesh.normals, mesh.triangles, mesh.triangle_face, mesh.face_normals,
                           mesh.face_indices, mesh.face_offsets):
                assert not np.shares_memory(a, cached), f.name
            a[...] = 0
    assert_bitwise_equal(pack_scene(scene), {f.name: getattr(before, f.name) for f in dataclasses.fields(PackedScene)})


def _apply_directions_reference(m3, v):
    """The straightforward formula `transforms.apply_directions` replaced."""
    out = v @ m3.T
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.divide(out, length, out=np.zeros_like(out), where=length > 0)


def test_fast_apply_directions_equals_the_straightforward_formula():
    """Random matrices (mirrors, shears, huge and tiny scales) on random
    directions, zero vectors and signed zeros: `transforms.apply_directions`
    gives the same bytes as norm-and-divide (including zeros for zero lengths)."""

    rng = np.random.default_rng(11)
    v = rng.standard_normal((5000, 3)) * 10.0 ** rng.integers(-150, 150, size=(5000, 1))
    v[rng.random((5000, 3)) < 0.1] = -0.0
    v[:10] = 0.0
    for _ in range(20):
        m3 = rng.standard_normal((3, 3)) * 10.0 ** rng.integers(-3, 4)
        m = np.eye(4)
        m[:3, :3] = m3
        nm = normal_matrix(m)
        for mat in (m3, nm):
            assert apply_directions(mat, v).tobytes() == _apply_directions_reference(mat, v).tobytes()
    assert apply_directions(np.eye(3), v[:0]).shape == (0, 3)


# --------------------------------------------------------------------------- the display image, in place
#
# The PNG writer's steps (`image.encode`, `image.quantize`) work in place on
# one new array instead of a temporary per operation (start-up: every new
# multi-megabyte temporary is fresh pages to fault in). Same bytes as the
# straightforward formulas below, for every output setting.


def _reference_srgb(x):
    x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
    high = (1.0 + 0.055) * np.power(np.maximum(x, 0.0031308), 1.0 / 2.4) - 0.055
    return np.where(x < 0.0031308, 12.92 * x, high)


def _reference_display(rgb, output):
    from rasterizer.image.encode import map_range
    from rasterizer.image.tone import tone_reproduce

    x = map_range(tone_reproduce(rgb, output.exposure, output.tone), output.range)
    if output.encoding == "srgb":
        x = _reference_srgb(x)
    elif output.encoding == "gamma":
        x = np.power(np.maximum(x, 0.0), 1.0 / float(output.gamma))
    return np.clip(x, 0.0, 1.0)


def _reference_quantize(x, levels, dither, dtype, seed=0):
    from rasterizer.image.quantize import _thresholds, dither_method, noise_thresholds

    x = np.clip(np.nan_to_num(np.asarray(x, dtype=np.float64), nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    method = dither_method(dither)
    if method == "ordered":
        q = np.floor(x * levels + _thresholds(x.shape))
    elif method == "noise":
        q = np.floor(x * levels + noise_thresholds(x.shape, seed))
    else:
        q = np.floor(x * levels + 0.5)
    return np.clip(q, 0, levels).astype(dtype)


def _hard_image(rng, shape):
    a = rng.standard_normal(shape) * 10.0 ** rng.integers(-6, 3, size=shape)
    for value, count in ((np.nan, 40), (np.inf, 10), (-np.inf, 10), (-0.0, 10), (0.0031308, 100), (1.0, 50)):
        a.flat[rng.integers(0, a.size, count)] = value
    return a


@pytest.mark.parametrize("tone", ["none", "reinhard"])
@pytest.mark.parametrize("encoding", ["srgb", "gamma", "linear"])
@pytest.mark.parametrize("range_mode", ["clamp", "normalize"])
def test_display_pixels_equal_the_straightforward_formulas(tone, encoding, range_mode):
    from rasterizer.image.encode import to_display
    from rasterizer.image.quantize import to_uint8, to_uint16
    from rasterizer.scene.schema import OutputSettings

    rng = np.random.default_rng(5)
    rgb = _hard_image(rng, (41, 67, 3))
    before = rgb.tobytes()
    for exposure in (0.0, 1.5):
        for dither in (False, "ordered", "noise"):
            out = OutputSettings(tone=tone, encoding=encoding, range=range_mode, exposure=exposure, dither=dither)
            display = to_display(rgb, out)
            assert display.tobytes() == _reference_display(rgb, out).tobytes()
            for fn, levels, dtype in ((to_uint8, 255, np.uint8), (to_uint16, 65535, np.uint16)):
                got = fn(display, dither=dither, seed=3)
                assert got.tobytes() == _reference_quantize(display, levels, dither, dtype, seed=3).tobytes()
    assert rgb.tobytes() == before, "the input image was modified"


def test_srgb_encode_of_scalars_and_lists_is_unchanged():
    from rasterizer.image.encode import apply_encoding, srgb_encode

    for v in (0.0, -0.0, 1e-4, 0.0031308, 0.5, 1.0, 2.0, np.nan, np.inf):
        got, want = srgb_encode(v), _reference_srgb(v)
        assert type(got) is type(want) and got.shape == want.shape == () and got.tobytes() == want.tobytes()
        assert np.asarray(apply_encoding(v, "srgb")).tobytes() == np.clip(want, 0.0, 1.0).tobytes()
    assert srgb_encode([0.001, 0.2]).tobytes() == _reference_srgb([0.001, 0.2]).tobytes()
    x = np.linspace(0.0, 1.0, 11)
    assert apply_encoding(x, "linear") is not x and np.array_equal(apply_encoding(x, "linear"), x)
