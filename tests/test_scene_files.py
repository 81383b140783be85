"""A scene reads only its own tree, only regular files, only so much
(`rasterizer.scene.files`), and never quotes a refused file's content."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from rasterizer.cli import main
from rasterizer.scene import SceneError, load_scene, read_scene_dict, scene_from_dict
from rasterizer.scene import files

SECRET = "secret-token-do-not-echo"
TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


@pytest.fixture
def tree(tmp_path):
    """scene/ (the scene's tree) beside outside/ (a secret and an OBJ)."""
    (tmp_path / "scene").mkdir()
    (tmp_path / "outside").mkdir()
    (tmp_path / "outside" / "secret.obj").write_text(f"{SECRET}\n" + TRIANGLE)
    (tmp_path / "outside" / "lib.mtl").write_text(f"newmtl {SECRET}\nKd 1 0 0\n")
    return tmp_path


@pytest.fixture
def no_hang():
    """Fail instead of blocking forever (a FIFO opened for reading waits for a writer)."""
    signal.signal(signal.SIGALRM, lambda *a: pytest.fail("blocked reading a file"))
    signal.alarm(10)
    yield
    signal.alarm(0)


def _errors(d, base):
    with pytest.raises(SceneError) as info:
        scene_from_dict(d, source="s.toml", base_dir=base)
    text = "\n".join(info.value.errors)
    assert SECRET not in text
    return text


def test_a_mesh_file_outside_the_tree_is_refused_without_reading_it(tree):
    base = tree / "scene"
    for name in ("../outside/secret.obj", str(tree / "outside" / "secret.obj")):
        text = _errors({"objects": [{"file": name}]}, base)
        assert "objects[0].file" in text and "outside the scene's directory" in text and "--allow-outside" in text
    # A symlink inside the tree that points out is judged by where it leads.
    (base / "link.obj").symlink_to(tree / "outside" / "secret.obj")
    assert "resolves to" in _errors({"objects": [{"file": "link.obj"}]}, base)
    # Lifted on request: then the file is read (and its bad first line reported, briefly).
    with pytest.raises(SceneError) as info:
        scene_from_dict({"objects": [{"file": "../outside/secret.obj", "strict": True}]}, base_dir=base,
                        allow_outside=True)
    assert "unknown statement" in "\n".join(info.value.errors)
    scene = scene_from_dict({"objects": [{"file": "../outside/secret.obj"}]}, base_dir=base, allow_outside=True)
    assert "skipped 1 unknown statement" in scene.warnings[0]


def test_an_mtllib_outside_the_tree_is_refused(tree):
    base = tree / "scene"
    (base / "m.obj").write_text("mtllib ../outside/lib.mtl\nusemtl x\n" + TRIANGLE)
    text = _errors({"objects": [{"file": "m.obj"}]}, base)
    assert "mtllib '../outside/lib.mtl'" in text and "outside the scene's directory" in text


def test_a_scene_dict_without_base_dir_reads_only_below_the_current_directory(tree, monkeypatch):
    monkeypatch.chdir(tree / "scene")
    text = _errors({"objects": [{"file": str(tree / "outside" / "secret.obj")}]}, None)
    assert "outside the scene's directory" in text
    (tree / "scene" / "ok.obj").write_text(TRIANGLE)
    assert len(scene_from_dict({"objects": [{"file": "ok.obj"}]}).objects) == 1


def test_devices_and_fifos_are_refused_at_once(tree, no_hang):
    with pytest.raises(SceneError, match="is a device, not a regular scene file"):
        read_scene_dict("/dev/zero")
    fifo = tree / "scene" / "pipe.toml"
    os.mkfifo(fifo)
    with pytest.raises(SceneError, match="is a FIFO"):
        load_scene(fifo)
    os.mkfifo(tree / "scene" / "pipe.obj")
    assert "is a FIFO, not a regular OBJ file" in _errors({"objects": [{"file": "pipe.obj"}]}, tree / "scene")
    (tree / "scene" / "m.obj").write_text("mtllib pipe.mtl\nusemtl x\n" + TRIANGLE)
    os.mkfifo(tree / "scene" / "pipe.mtl")
    assert "is a FIFO, not a regular MTL file" in _errors({"objects": [{"file": "m.obj"}]}, tree / "scene")


def test_files_over_the_size_limit_are_refused_before_reading(tree, monkeypatch):
    monkeypatch.setitem(files.MAX_BYTES, "OBJ", 40)
    (tree / "scene" / "big.obj").write_text(TRIANGLE * 3)
    assert "over the 0.0 MiB limit for OBJ files" in _errors({"objects": [{"file": "big.obj"}]}, tree / "scene")
    monkeypatch.setitem(files.MAX_BYTES, "scene", 10)
    (tree / "scene" / "s.toml").write_text("[render]\nwidth = 64\n")
    with pytest.raises(SceneError, match="limit for scene files"):
        read_scene_dict(tree / "scene" / "s.toml")


def test_bad_lines_are_quoted_short_and_escaped(tree):
    long_token = "x" * 500 + "\x1b[2J"
    (tree / "scene" / "bad.obj").write_text(f"{long_token}\n" + TRIANGLE)
    with pytest.raises(SceneError) as info:
        scene_from_dict({"objects": [{"file": "bad.obj", "strict": True}]}, base_dir=tree / "scene")
    (line,) = info.value.errors
    assert "(504 characters)" in line and len(line) < 200 and "\x1b" not in line
    # Read leniently, the warning quotes it as briefly.
    (line,) = scene_from_dict({"objects": [{"file": "bad.obj"}]}, base_dir=tree / "scene").warnings
    assert "skipped 1 unknown statement" in line and "(504 characters)" in line
    assert len(line) < 200 and "\x1b" not in line


def test_the_command_line_refuses_and_allows(tree, capsys):
    scene = tree / "scene" / "s.toml"
    scene.write_text('[[objects]]\nfile = "../outside/secret.obj"\n')
    assert main(["check", str(scene)]) == 65
    err = capsys.readouterr().err
    assert "outside the scene's directory" in err and SECRET not in err
    (tree / "outside" / "secret.obj").write_text(TRIANGLE)
    assert main(["check", str(scene), "--allow-outside"]) == 0
    assert main(["check", "/dev/zero"]) == 65
    assert "is a device" in capsys.readouterr().err


def test_excerpt():
    assert files.excerpt("abc") == "'abc'"
    assert files.excerpt("a" * 100) == repr("a" * files.QUOTE_CHARS) + "... (100 characters)"
    assert Path(files.tree_root(None)) == Path.cwd()


def test_no_traceback_for_a_few_hostile_inputs(tmp_path):
    """Issue 20, item 3 (the cases fixed so far): a huge integer where a bound
    is printed, TOML nested 900 deep, render() of a path, a dict or None, and
    masked arrays as mesh data."""
    import rasterizer as rz

    with pytest.raises(SceneError, match="render.samples: .* got an integer of 16610 bits"):
        scene_from_dict({"render": {"samples": 10**5000}})
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 900 + "]" * 900 + "\n")
    with pytest.raises(SceneError, match="nested too deeply"):
        read_scene_dict(deep)
    scene = tmp_path / "s.toml"
    scene.write_text('[render]\nwidth = 16\nheight = 12\n[[objects]]\nmesh = "uv-sphere"\n')
    by_path = rz.render(str(scene)).to_uint8()
    by_dict = rz.render({"render": {"width": 16, "height": 12}, "objects": [{"mesh": "uv-sphere"}]}).to_uint8()
    assert (by_path == rz.render(load_scene(scene)).to_uint8()).all() and (by_dict == by_path).all()
    with pytest.raises(TypeError, match="render\\(\\) takes a Scene"):
        rz.render(None)
    import numpy as np

    masked = np.ma.masked_array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], mask=[[0, 0, 0], [0, 1, 0], [0, 0, 0]])
    with pytest.raises(SceneError, match="objects\\[0\\].mesh.positions: .*not a masked array"):
        scene_from_dict({"objects": [{"mesh": {"positions": masked, "faces": [[0, 1, 2]]}}]})
    with pytest.raises(SceneError, match="objects\\[0\\].mesh.faces: .*not a masked array"):
        scene_from_dict({"objects": [{"mesh": {"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
                                               "faces": np.ma.masked_array([[0, 1, 2]], mask=[[0, 1, 0]])}}]})
