"""The same scene and options give the same bytes at any thread count."""

from pathlib import Path

import pytest

import rasterizer as rz
from tests.threads import at_one_and_two_threads


@pytest.mark.parametrize("visibility", ["zbuffer", "scanline", "abuffer"])
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_same_bytes_at_one_and_two_threads(visibility, shading, precision):
    scene = rz.load_scene(Path(__file__).resolve().parents[1] / "scenes" / "transparency.toml")

    def run():
        r = rz.render(scene, visibility=visibility, shading=shading, width=120, height=80,
                      shading_precision=precision)
        return r.rgb.tobytes(), r.depth.tobytes(), r.face.tobytes(), r.to_uint8().tobytes()

    images = at_one_and_two_threads(run)
    assert images[0] == images[1]
