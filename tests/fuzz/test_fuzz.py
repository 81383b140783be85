"""The fuzzing suite (issue 20, item 7): hostile scenes, OBJ/MTL files and mesh
arrays give an image or a clean error, never a traceback, a hang or a
NumPy warning.

Allowed outcomes, for every case:
- a `SceneError` whose lines each name the source and say something, or
- a rendered image of the requested size with finite values, and its 8-bit
  encoding.
Anything else (another exception, a warning, a non-finite pixel) fails.
Warnings are errors here: none may reach the user. The seed corpus under
`corpus/` holds hand-written copies of inputs that once broke something.
The number of cases is printed at the end of the run (tests/fuzz/conftest.py).
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rasterizer as rz
from rasterizer.cli import main
from rasterizer.scene import SceneError
from tests.fuzz import counter
from tests.fuzz import strategies as fz

#: Tiny images: one Numba thread is faster than waking a team (tests/conftest.py).
pytestmark = pytest.mark.usefixtures("one_numba_thread")

CORPUS = Path(__file__).parent / "corpus"
FUZZ = settings(max_examples=counter.examples(), deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much])
#: Renders are tiny: the suite is about input, not pixels.
TINY = {"width": 8, "height": 6}


def outcome(build, kind: str, source: str = "fuzz.toml", files=()) -> str:
    """Validate with `build()` and render what validates; the case's outcome.
    Each error line names `source` or one of `files` (the OBJ or MTL at fault)."""
    named = tuple(f"{name}" for name in (source, *files))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            scene = build()
        except SceneError as exc:
            assert exc.errors, "a SceneError must say something"
            for line in exc.errors:
                assert line.startswith(named) and len(line) > len(source) + 2, line
            counter.record(kind, "clean error")
            return "clean error"
        try:
            result = rz.render(scene)
        except SceneError as exc:  # found only by the render (e.g. the memory budget)
            assert exc.errors and all(line.strip() for line in exc.errors)
            counter.record(kind, "clean error")
            return "clean error"
        height, width = scene.render.height, scene.render.width
        assert result.rgb.shape == (height, width, 3)
        assert np.isfinite(result.rgb).all()
        assert result.to_uint8().shape == (height, width, 3)
    counter.record(kind, "image")
    return "image"


def _shrink(d: dict) -> dict:
    """Keep fuzzed image sizes small whatever was drawn, unless the draw is invalid."""
    render = d.get("render")
    if isinstance(render, dict):
        for key in ("width", "height"):
            if isinstance(render.get(key), int) and 0 < render[key] <= 12:
                continue
            if isinstance(render.get(key), int) and render[key] > 12:
                render[key] = 12 if render[key] < 10 ** 6 else render[key]
    return d


@FUZZ
@given(fz.scene_dicts)
def test_fuzzed_scenes_give_an_image_or_a_clean_error(d):
    outcome(lambda: rz.scene_from_dict(_shrink(d), source="fuzz.toml"), "scenes")


@FUZZ
@given(obj=st.integers(0, 12).flatmap(fz.obj_lines), mtl=fz.mtl_lines, newline=fz.newlines,
       encoding=fz.encodings)
def test_fuzzed_obj_and_mtl_files_give_an_image_or_a_clean_error(obj, mtl, newline, encoding):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "scene"
        root.mkdir()
        (root / "m.obj").write_bytes(newline.join(obj).encode(encoding, errors="replace"))
        (root / "m.mtl").write_bytes(newline.join(mtl).encode(encoding, errors="replace"))
        (Path(tmp) / "outside.mtl").write_text("newmtl secret\nKd 1 0 0\n")
        d = {"render": dict(TINY), "camera": {"position": [0.5, 1.0, 4.0]},
             "lights": [{"type": "point", "position": [2, 3, 4]}], "objects": [{"file": "m.obj"}]}
        outcome(lambda: rz.scene_from_dict(d, source=str(root / "scene.toml"), base_dir=root), "OBJ/MTL",
                source=str(root / "scene.toml"), files=(str(root / "m.obj"), str(root / "m.mtl")))


@FUZZ
@given(fz.mesh_arrays(), st.sampled_from(["zbuffer", "scanline", "abuffer"]))
def test_fuzzed_mesh_arrays_give_an_image_or_a_clean_error(arrays, visibility):
    positions, faces = arrays
    d = {"render": {**TINY, "visibility": visibility}, "camera": {"position": [0.2, 0.3, 5.0]},
         "lights": [{"type": "point", "position": [2, 3, 4]}],
         "objects": [{"mesh": {"positions": positions, "faces": faces}}]}
    outcome(lambda: rz.scene_from_dict(d, source="arrays"), "mesh arrays", source="arrays")


SEEDS = sorted(p for p in CORPUS.iterdir() if p.suffix in (".toml", ".obj"))


@pytest.mark.parametrize("seed", SEEDS, ids=[p.name for p in SEEDS])
def test_every_seed_of_the_corpus_renders_or_fails_cleanly_from_the_command_line(seed, tmp_path, capsys):
    out = tmp_path / "out.png"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # none may reach the user
        code = main(["render", str(seed), "-o", str(out), "--size", "8x6", "-q"])
    err = capsys.readouterr().err
    assert code in (0, 65, 66), (code, err)
    if code == 0:
        assert out.is_file() and out.stat().st_size > 0
        counter.record("corpus", "image")
    else:
        assert err.strip() and "Traceback" not in err
        assert len(err) < 4000, "an error message quotes at most short excerpts"
        assert not out.exists()
        counter.record("corpus", "clean error")
    assert [p.name for p in tmp_path.iterdir()] == (["out.png"] if code == 0 else [])
