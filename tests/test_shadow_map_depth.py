"""The shadow pass's window-to-light depth conversion (`passes.light_depth_pass.light_depth`)
runs in place; it must give the same bits as the plain whole-array formula, inf on empty texels,
for both projections, into a new array and into a given one (the map)."""

from __future__ import annotations

import numpy as np
import pytest

from rasterizer.passes import light_depth_pass as ldp
from rasterizer.scene.schema import Camera


def _whole_array(window: np.ndarray, camera: Camera) -> np.ndarray:
    """The obviously right formula: invert clip_from_view's depth row, one temporary per step."""
    n, f = float(camera.near), float(camera.far)
    ndc = 2.0 * window - 1.0
    if camera.projection == "perspective":
        depth = (2.0 * f * n / (n - f)) / (ndc + (f + n) / (n - f))
    else:
        depth = -(ndc + (f + n) / (f - n)) / (-2.0 / (f - n))
    return np.where(np.isinf(window), np.inf, depth)


CAMERAS = [
    Camera(projection="perspective", position=(0.0, 0.0, 0.0), look_at=(0.0, 0.0, -1.0), fov=71.0,
           near=0.0013, far=13.0),
    Camera(projection="orthographic", position=(0.0, 0.0, 0.0), look_at=(0.0, 0.0, -1.0), height=3.0,
           near=0.01, far=17.0),
]


@pytest.mark.parametrize("camera", CAMERAS, ids=lambda c: c.projection)
def test_in_place_conversion_gives_the_whole_array_bits(camera):
    rng = np.random.default_rng(19)
    window = rng.random((64, 48))
    window[rng.random(window.shape) < 0.25] = np.inf
    window[0, :3] = (0.0, 1.0, np.nextafter(1.0, 0.0))
    before = window.copy()
    expected = _whole_array(window, camera)
    assert np.isinf(expected).sum() == np.isinf(window).sum() > 0
    new = ldp.light_depth(window, camera)
    out = np.full_like(window, -7.0)
    into = ldp.light_depth(window, camera, out)
    assert into is out
    for got in (new, into):
        assert np.array_equal(got.view(np.int64), expected.view(np.int64))  # bit for bit, inf included
    assert np.array_equal(window, before)  # the z-buffer's window is left alone
    finite = np.isfinite(expected)
    assert (expected[finite] >= camera.near * (1 - 1e-9)).all() and (expected[finite] <= camera.far * (1 + 1e-9)).all()
