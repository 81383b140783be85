"""Reused frame buffers (`rasterizer.frame_buffers`): a result anyone still
holds is never written again, a dropped one's buffers serve a later frame,
and threads never share one."""

from __future__ import annotations

import gc
import threading

import numpy as np
import pytest

from rasterizer import frame_buffers, render
from rasterizer.scene.validate import scene_from_dict

SIZE = 640  # 640x640 float64 RGB is 9.8 MB: pooled (MIN_BYTES is 1 MiB)


def _scene(colour) -> object:
    return scene_from_dict({
        "camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 40},
        "render": {"width": SIZE, "height": SIZE, "shading": "gouraud", "background": [0.1, 0.2, 0.3]},
        "materials": {"m": {"diffuse": colour, "specular": [0.2, 0.2, 0.2], "shininess": 20}},
        "lights": [{"type": "point", "position": [2, 3, 4], "diffuse": [1, 1, 1]}],
        "objects": [{"mesh": "uv-sphere", "material": "m"}],
    })


@pytest.fixture(autouse=True)
def empty_pool():
    frame_buffers.clear()
    yield
    frame_buffers.clear()


def test_a_result_still_held_is_never_written_again():
    first = render(_scene([0.8, 0.1, 0.1]))
    kept = first.rgb.copy(), first.depth.copy(), first.face.copy(), first.to_uint8()
    kept_bytes = kept[3].copy()
    for _ in range(4):  # more frames than the pool keeps per shape
        other = render(_scene([0.1, 0.8, 0.1]))
        assert not np.shares_memory(other.rgb, first.rgb)
        assert not np.array_equal(other.rgb, first.rgb)
    np.testing.assert_array_equal(first.rgb, kept[0])
    np.testing.assert_array_equal(first.depth, kept[1])
    np.testing.assert_array_equal(first.face, kept[2])
    np.testing.assert_array_equal(kept[3], kept_bytes)


def test_a_view_keeps_its_buffer_from_reuse():
    first = render(_scene([0.8, 0.1, 0.1]))
    red = first.rgb[..., 0]
    before = red.copy()
    del first
    gc.collect()
    for _ in range(3):
        render(_scene([0.1, 0.1, 0.9]))
    np.testing.assert_array_equal(red, before)


def test_a_dropped_result_lends_its_buffers_to_a_later_frame():
    """The pool works: a loop that drops each result reuses buffers, with
    the same pixels as fresh ones."""
    scene = _scene([0.5, 0.5, 0.5])
    first = render(scene)
    reference = first.rgb.copy(), first.to_uint8().copy()
    address = first.rgb.__array_interface__["data"][0]
    del first
    gc.collect()
    again = render(scene)
    assert again.rgb.__array_interface__["data"][0] == address
    np.testing.assert_array_equal(again.rgb, reference[0])
    np.testing.assert_array_equal(again.to_uint8(), reference[1])


def test_threads_rendering_at_once_get_their_own_buffers():
    scenes = [_scene([0.9, 0.2, 0.1]), _scene([0.1, 0.9, 0.2])]
    expected = [render(s).to_uint8().copy() for s in scenes]
    got: dict[tuple[int, int], np.ndarray] = {}

    def worker(i: int) -> None:
        for j in range(4):
            got[i, j] = render(scenes[i]).to_uint8()

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for (i, _), image in got.items():
        np.testing.assert_array_equal(image, expected[i])


def test_the_pool_is_bounded(monkeypatch):
    monkeypatch.setattr(frame_buffers, "MAX_BYTES", 3 << 20)
    held = [frame_buffers.empty((1 << 20,), np.uint8) for _ in range(2)]  # one shape, two kept
    other = frame_buffers.empty((1 << 18,), np.float64)  # a second shape: over the bound
    assert frame_buffers.kept_bytes() <= 3 << 20
    assert all(a.shape == (1 << 20,) for a in held) and other.nbytes == 2 << 20
    small = frame_buffers.empty((10,), np.float64)
    assert frame_buffers.kept_bytes() <= 3 << 20 and small.shape == (10,)
