"""A scene with nothing to draw renders its background, on every path.

Valid scenes whose objects are absent, all culled, all behind the camera,
beyond the far plane or outside the view render the background colour at
every pixel, with empty depth (inf) and face (-1) and, for every AOV asked
for, its empty value -- on every visibility path, both backends, every
shading mode, any sample count and both shading precisions.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.scene.schema import SHADING_MODES, VISIBILITY_METHODS

TRIANGLE = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def _mesh(positions, faces=((0, 1, 2),)):
    return {"positions": positions, "faces": [list(f) for f in faces]}


def _shifted(dz: float, dx: float = 0.0):
    return [[x + dx, y, z + dz] for x, y, z in TRIANGLE]


#: Objects that draw nothing from the default camera at (0, 0, 5) looking at
#: the origin (near 0.1, far 100): by kind.
NOTHING = {
    "no objects": [],
    "culled back faces": [{"mesh": _mesh(TRIANGLE, [(0, 2, 1)]), "cull": True},
                          {"mesh": "cube", "cull": True, "transform": {"translate": [0, 0, 5]}}],
    "behind the camera": [{"mesh": _mesh(_shifted(8.0))}, {"mesh": "sphere", "transform": {"translate": [0, 0, 9]}}],
    "beyond the far plane": [{"mesh": _mesh(_shifted(-200.0))}],
    "outside the view": [{"mesh": _mesh(_shifted(0.0, dx=50.0))}],
    "closer than the near plane": [{"mesh": _mesh(_shifted(4.95, dx=-0.5))}],
    "translucent, behind the camera": [{"mesh": _mesh(_shifted(8.0)), "material": "glass"}],
}


def _scene(kind: str, width: int, height: int, background):
    return rz.scene_from_dict({
        "render": {"width": width, "height": height, "background": background},
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "up": [0, 1, 0], "near": 0.1, "far": 100.0},
        "lights": [{"type": "point", "position": [2, 2, 5]}],
        "materials": {"glass": {"color": [0.2, 0.6, 0.9], "opacity": 0.4}},
        "objects": NOTHING[kind],
    })


colour = st.floats(0.0, 1.0)


@pytest.mark.parametrize("mode", SHADING_MODES)
@pytest.mark.parametrize("backend", ["numba", "numpy"])
@pytest.mark.parametrize("visibility", VISIBILITY_METHODS)
@settings(max_examples=6)
@given(kind=st.sampled_from(sorted(NOTHING)), size=st.tuples(st.integers(1, 9), st.integers(1, 7)),
       samples=st.integers(1, 3), background=st.tuples(colour, colour, colour),
       aovs=st.sets(st.sampled_from(["depth", "normal", "face"])),
       precision=st.sampled_from(["float64", "float32"]))
def test_a_scene_with_nothing_to_draw_renders_its_background(visibility, backend, mode, kind, size, samples,
                                                            background, aovs, precision):
    width, height = size
    result = rz.render(_scene(kind, width, height, list(background)), visibility=visibility, backend=backend,
                       shading=mode, samples=samples, shading_precision=precision, aovs=tuple(sorted(aovs)))
    assert result.rgb.shape == (height, width, 3)
    np.testing.assert_array_equal(result.rgb, np.broadcast_to(np.array(background), result.rgb.shape))
    assert np.all(np.isinf(result.depth)) and np.all(result.face == -1)
    if "normal" in aovs:
        np.testing.assert_array_equal(result.normal, 0.0)
