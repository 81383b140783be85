"""A scene built once from NumPy arrays costs no per-frame Python work in
proportion to its size (issue 15, item 2).

Counted, not timed: the number of Python function calls `scene_from_dict`
and `render()` make, and the bytes the scene hash reads, are compared
between a 1k- and a 1M-triangle mesh. The render path may run kernels over
the mesh (that is the render); it may not walk it in Python or hash it
again.
"""

from __future__ import annotations

import gc
import hashlib
import sys

import numpy as np
import pytest

from rasterizer import render
from rasterizer.scene import digest
from rasterizer.scene.validate import scene_from_dict


def _grid(n_triangles: int) -> tuple[np.ndarray, np.ndarray]:
    """A wavy square of about `n_triangles` triangles, as arrays."""
    k = int((n_triangles / 2) ** 0.5)
    xs, ys = np.meshgrid(np.linspace(-1, 1, k + 1), np.linspace(-1, 1, k + 1))
    positions = np.stack([xs.ravel(), ys.ravel(), 0.1 * np.sin(5 * xs.ravel())], axis=1)
    i = (np.arange(k)[None, :] + (k + 1) * np.arange(k)[:, None]).ravel()
    faces = np.concatenate([np.stack([i, i + 1, i + k + 2], 1), np.stack([i, i + k + 2, i + k + 1], 1)])
    return positions, faces


def _scene_dict(n_triangles: int) -> dict:
    positions, faces = _grid(n_triangles)
    return {"render": {"width": 32, "height": 24}, "lights": [{"type": "point", "position": [1, 1, 3]}],
            "objects": [{"mesh": {"positions": positions, "faces": faces}}]}


def _python_calls(fn) -> int:
    """Python function calls made while `fn()` runs (with the cyclic garbage
    collector paused, whose timing would add callbacks of unrelated objects)."""
    count = 0

    def profile(frame, event, arg):
        nonlocal count
        if event == "call":
            count += 1

    gc.collect()
    gc.disable()
    sys.setprofile(profile)
    try:
        fn()
    finally:
        sys.setprofile(None)
        gc.enable()
    return count


@pytest.fixture(scope="module")
def dicts():
    return {n: _scene_dict(n) for n in (1_000, 1_000_000)}


@pytest.fixture(scope="module")
def scenes(dicts):
    built = {n: scene_from_dict(d) for n, d in dicts.items()}
    for scene in built.values():
        render(scene)  # packs the mesh and compiles (or loads) the kernels
    return built


class _CountingHashlib:
    """A stand-in for `hashlib` in `rasterizer.scene.digest` that counts the bytes hashed."""

    def __init__(self):
        self.bytes = 0

    def sha256(self, data: bytes = b""):
        counter, real = self, hashlib.sha256()

        class _Hash:
            def update(self, block):
                counter.bytes += len(block)
                real.update(block)

            def hexdigest(self):
                return real.hexdigest()

        h = _Hash()
        h.update(data)
        return h


def test_array_faces_stay_read_only_arrays(dicts):
    d = dicts[1_000_000]
    spec = scene_from_dict(d).objects[0].mesh
    faces = d["objects"][0]["mesh"]["faces"]
    assert len(faces) > 990_000
    assert isinstance(spec.faces, np.ndarray) and spec.faces.dtype == np.int64
    assert not spec.faces.flags.writeable and np.array_equal(spec.faces, faces)


def test_scene_from_dict_makes_no_python_call_per_face(dicts):
    counts = {}
    for n, d in dicts.items():
        scene_from_dict(d)  # imports and first-call work out of the way
        counts[n] = _python_calls(lambda: scene_from_dict(d))
    assert counts[1_000_000] == counts[1_000]


def _list_scene_dict(n_triangles: int, quads: bool) -> dict:
    """The wavy square as nested Python lists (what TOML gives); with `quads`,
    every other cell one quad instead of two triangles (ragged faces)."""
    positions, faces = _grid(n_triangles)
    if quads:
        k = int((n_triangles / 2) ** 0.5)
        i = (np.arange(k)[None, :] + (k + 1) * np.arange(k)[:, None]).ravel()
        even, odd = i[::2], i[1::2]
        faces = (np.stack([even, even + 1, even + k + 2, even + k + 1], 1).tolist()
                 + np.stack([odd, odd + 1, odd + k + 2], 1).tolist() + np.stack([odd, odd + k + 2, odd + k + 1], 1).tolist())
    else:
        faces = faces.tolist()
    return {"objects": [{"mesh": {"positions": positions.tolist(), "faces": faces}}]}


@pytest.mark.parametrize("quads", [False, True])
def test_scene_from_dict_of_nested_lists_makes_no_python_call_per_face(quads):
    """Lists of rows are checked by the types and lengths of all rows at
    once and converted with one np.array, not walked row by row. (Quads are
    also checked for self-crossings, vectorized over batches of
    `polygon_crossings._BATCH` faces: a few dozen calls per batch.)"""
    from rasterizer.geometry.polygon_crossings import _BATCH

    counts = {}
    for n in (1_000, 200_000):
        d = _list_scene_dict(n, quads)
        spec = scene_from_dict(d).objects[0].mesh  # imports and first-call work out of the way
        assert isinstance(spec.faces, tuple if quads else np.ndarray) and len(spec.faces) > 0.7 * n
        counts[n] = _python_calls(lambda: scene_from_dict(d))
    if quads:
        assert counts[200_000] - counts[1_000] < 200 * (200_000 // _BATCH)
    else:
        assert counts[200_000] == counts[1_000]


@pytest.mark.parametrize("overrides", [{}, {"width": 24}, {"shading": "gouraud"}])
def test_render_makes_no_python_call_per_triangle(scenes, overrides):
    counts = {}
    for n, scene in scenes.items():
        render(scene, **overrides)
        counts[n] = _python_calls(lambda: render(scene, **overrides))
    # The same calls but a few: the frame buffer pool (`frame_buffers.empty`)
    # takes its bookkeeping calls only for arrays above its MIN_BYTES, and the
    # 1M-triangle frame has more of those (its screen triangles and vertices).
    # Python work per triangle or vertex would add a million calls.
    assert 0 <= counts[1_000_000] - counts[1_000] < 100


def test_scene_hash_is_computed_once_per_scene(scenes, monkeypatch):
    scene = scenes[1_000_000]
    mesh_bytes = scene.objects[0].mesh.positions.nbytes + scene.objects[0].mesh.faces.nbytes
    counting = _CountingHashlib()
    monkeypatch.setattr(digest, "hashlib", counting)
    first = render(scene).stats["scene_hash"]
    assert counting.bytes == 0  # hashed by the first render, before the counter
    # Another render setting makes a new Scene that shares the objects: only
    # the small settings text is hashed again, never the mesh.
    other = render(scene, width=24).stats["scene_hash"]
    assert other != first
    assert 0 < counting.bytes < 64 * 1024 < mesh_bytes


def test_hash_memo_follows_the_scene_object():
    d = _scene_dict(1_000)
    a, b = scene_from_dict(d), scene_from_dict(d)
    assert a is not b and digest.scene_hash(a) == digest.scene_hash(b)
    moved = dict(d, objects=[{**d["objects"][0], "transform": {"translate": [0, 0, 1]}}])
    assert digest.scene_hash(scene_from_dict(moved)) != digest.scene_hash(a)


def test_hash_memo_of_a_scene_object_depends_on_the_scene_folder(tmp_path):
    # A mesh file's path is hashed relative to the scene's folder: the same
    # SceneObject in a Scene read from elsewhere must not reuse the memo.
    import dataclasses

    import rasterizer as rz

    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "a" / "m.toml").write_text('[[objects]]\nfile = "tri.obj"\n')
    scene = rz.load_scene(tmp_path / "a" / "m.toml")
    assert scene.objects[0].mesh.kind == "file"
    elsewhere = dataclasses.replace(scene, base_dir=tmp_path)
    first, second = digest.scene_hash(scene), digest.scene_hash(elsewhere)
    fresh = dataclasses.replace(elsewhere, objects=tuple(dataclasses.replace(o) for o in elsewhere.objects))
    assert first != second and second == digest.scene_hash(fresh)
    assert '"@file":"a/tri.obj"' in digest.canonical_json(elsewhere)
