"""Every bundled scene renders and matches its committed golden PNG.

Tolerance: coverage is exact integer arithmetic, so edges cannot move; only
shading arithmetic may differ between machines' libm `pow`/`sqrt` in the
last bits, which can flip an 8-bit rounding. So each channel may differ by
at most 1 level, on at most 0.5% of the pixels. Goldens are regenerated
only by `python -m tests.golden.regenerate`, for a reason in the commit.
"""

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rasterizer as rz

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.toml"))


def test_there_are_scenes_and_goldens():
    names = {p.stem for p in SCENES}
    assert {"teapot", "spheres", "lights"} <= names
    for p in SCENES:
        assert (ROOT / "tests" / "golden" / f"{p.stem}.png").exists(), p.stem


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_scene_matches_golden(path):
    result = rz.render(rz.load_scene(path))
    ours = result.to_uint8().astype(int)
    golden = np.asarray(Image.open(ROOT / "tests" / "golden" / f"{path.stem}.png").convert("RGB")).astype(int)
    assert ours.shape == golden.shape
    diff = np.abs(ours - golden)
    assert diff.max() <= 1, f"max difference {diff.max()} levels"
    assert (diff > 0).any(axis=2).mean() <= 0.005
    # Not a blank image: the scene drew something other than background.
    assert (result.face >= 0).mean() > 0.05
    assert ours.std() > 10


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_numba_and_numpy_backends_agree(path, shading):
    scene = rz.load_scene(path)
    w, h = scene.render.width // 4, scene.render.height // 4
    a = rz.render(scene, backend="numba", shading=shading, width=w, height=h)
    b = rz.render(scene, backend="numpy", shading=shading, width=w, height=h)
    np.testing.assert_array_equal(a.face, b.face)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_allclose(a.rgb, b.rgb, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_scanline_and_zbuffer_give_the_same_image(path):
    scene = rz.load_scene(path)
    a = rz.render(scene, visibility="scanline")
    b = rz.render(scene, visibility="zbuffer")
    np.testing.assert_array_equal(a.face, b.face)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.rgb, b.rgb)
    assert a.stats["depth_evaluations"] < b.stats["depth_tests"]
