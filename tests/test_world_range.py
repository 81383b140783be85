"""Finite in, finite out (issue 20, item 5): the world range `conventions.MAX_COORDINATE`.

Outside it a scene is rejected at validation with the key path; inside it,
even at its edges, a render is finite, sees what it should, and raises no
NumPy warning (warnings are errors here).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.conventions import MAX_COORDINATE
from rasterizer.scene import SceneError


def _scene(offset=(0.0, 0.0, 0.0), size=1.0, **extra):
    ox, oy, oz = offset
    d = {
        "camera": {"position": [ox, oy, oz + 5 * size], "look_at": [ox, oy, oz], "near": 0.1 * size,
                   "far": 100 * size},
        "render": {"width": 40, "height": 30},
        "lights": [{"type": "point", "position": [ox + 3 * size, oy + 4 * size, oz + 5 * size],
                    "attenuation": [1, 0, 0]}],
        "objects": [{"mesh": "sphere", "transform": {"translate": [ox, oy, oz], "scale": size}}],
    }
    d.update(extra)
    return d


@pytest.mark.parametrize("change, path", [
    ({"objects": [{"mesh": {"positions": [[1e308, 0, 0], [0, 1e308, 0], [0, 0, 1e308]], "faces": [[0, 1, 2]]}}]},
     "objects[0]: mesh coordinates reach 1e+308"),
    ({"camera": {"position": [0, 0, 0], "look_at": [0, 0, -1e300]}}, "camera.look_at: expected 3 numbers within"),
    ({"camera": {"position": [2e15, 0, 5], "look_at": [0, 0, 0]}}, "camera.position: expected 3 numbers within"),
    ({"lights": [{"type": "point", "position": [1e308, 0, 0]}]}, "lights[0].position: expected 3 numbers within"),
    ({"objects": [{"mesh": "sphere", "transform": {"scale": 1e300}}]}, "objects[0].transform.scale: expected"),
    ({"objects": [{"mesh": "sphere", "transform": {"scale": 1e-300}}]}, "objects[0].transform.scale: expected"),
    ({"objects": [{"mesh": "sphere", "transform": {"translate": [9e14, 0, 0], "scale": 2e14}}]},
     "objects[0]: the object reaches"),
    ({"objects": [{"mesh": "sphere", "transform": {"matrix": [[1e300, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0],
                                                              [0, 0, 0, 1]]}}]},
     "objects[0].transform.matrix: expected"),
])
def test_points_and_scales_outside_the_world_range_are_rejected_with_their_key_path(change, path):
    d = _scene()
    d.update(change)
    with pytest.raises(SceneError) as info:
        rz.scene_from_dict(d)
    assert path in str(info.value)
    assert "supported world range" in str(info.value) or "magnitudes in" in str(info.value)


def _coverage(d) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = rz.render(rz.scene_from_dict(d))
    assert np.isfinite(r.rgb).all()
    return r.face >= 0


def test_a_scene_at_the_edge_of_the_range_renders_like_one_at_the_origin():
    here = _coverage(_scene(size=1000.0))
    there = _coverage(_scene(offset=(MAX_COORDINATE - 1e4, -MAX_COORDINATE + 1e4, 0.0), size=1000.0))
    assert here.sum() > 100
    # float64 spacing at 1e15 is 0.125: the sphere of radius 1000 moves by a
    # fraction of a pixel at most.
    assert (here != there).mean() < 0.02


@settings(max_examples=25, deadline=None)
@given(offset=st.tuples(*[st.floats(-MAX_COORDINATE / 2, MAX_COORDINATE / 2) for _ in range(3)]),
       log_size=st.floats(-12, 12), up=st.tuples(*[st.floats(1e-300, 1e300) for _ in range(3)]))
def test_anywhere_in_the_range_a_render_is_finite_sees_its_object_and_warns_of_nothing(offset, log_size, up):
    size = 10.0 ** log_size
    # Where offsets dwarf the object, float64 cannot hold its shape: keep
    # the object at least 1e-9 of its distance from the origin in size.
    size = max(size, 1e-9 * max(abs(x) for x in offset), 1e-12)
    d = _scene(offset=offset, size=size)
    d["camera"]["up"] = [up[0], up[1] + 1e300, up[2]]  # huge, but not parallel to the view
    assert _coverage(d).sum() > 50
