"""The same scene and options give the same bytes at any thread count."""

from pathlib import Path

import numba
import pytest

import rasterizer as rz


@pytest.mark.parametrize("visibility", ["zbuffer", "scanline", "abuffer"])
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_same_bytes_at_one_and_two_threads(visibility, shading, precision):
    scene = rz.load_scene(Path(__file__).resolve().parents[1] / "scenes" / "transparency.toml")
    before = numba.get_num_threads()
    images = []
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            r = rz.render(scene, visibility=visibility, shading=shading, width=120, height=80,
                          shading_precision=precision)
            images.append((r.rgb.tobytes(), r.depth.tobytes(), r.face.tobytes(), r.to_uint8().tobytes()))
    finally:
        numba.set_num_threads(before)
    assert images[0] == images[1]
