"""Scene files on disk: TOML syntax errors with positions, file problems, relative paths."""

from __future__ import annotations

import os
import textwrap

import numpy as np
import pytest

from rasterizer.scene import SceneError, load_scene, read_scene_dict

SCENE = textwrap.dedent(
    """\
    [render]
    width = 320
    height = 240
    output = { encoding = "gamma", gamma = 2.4 }

    [camera]
    position = [0, 1.5, 6]
    look_at = [0, 0.5, 0]

    [ambient]
    color = [0.1, 0.1, 0.1]

    [[lights]]
    type = "point"
    position = [4, 6, 4]
    color = [1, 1, 1]

    [materials.red_plastic]
    color = [1, 0, 0]
    ks = 0.5
    shininess = 64

    [[objects]]
    mesh = "sphere"
    subdivisions = 4
    material = "red_plastic"
    transform = { translate = [0, 1, 0], scale = 2 }

    [[objects]]
    file = "models/tri.obj"
    cull = true
    """
)


def make_scene_dir(tmp_path, text=SCENE):
    (tmp_path / "models").mkdir(exist_ok=True)
    (tmp_path / "models" / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    p = tmp_path / "scene.toml"
    p.write_text(text)
    return p


def test_load_scene(tmp_path):
    p = make_scene_dir(tmp_path)
    scene = load_scene(p)
    assert scene.source == str(p) and scene.base_dir == tmp_path
    assert (scene.render.width, scene.render.height) == (320, 240)
    assert scene.render.output.encoding == "gamma" and scene.render.output.gamma == 2.4
    assert scene.camera.position == (0.0, 1.5, 6.0)
    assert scene.lights[0].diffuse == (1.0, 1.0, 1.0)
    mat = scene.materials["red_plastic"]
    assert mat.diffuse == pytest.approx((0.8, 0.0, 0.0)) and mat.specular == (0.5, 0.5, 0.5)
    sphere, tri = scene.objects
    assert sphere.mesh.params["subdivisions"] == 4 and sphere.transform.scale == (2.0, 2.0, 2.0)
    assert tri.mesh.kind == "file" and tri.mesh.path == tmp_path / "models" / "tri.obj"
    assert tri.cull_backfaces is True


def test_relative_mesh_paths_resolve_against_the_scene_not_the_cwd(tmp_path, monkeypatch):
    sub = tmp_path / "sub"
    sub.mkdir()
    p = make_scene_dir(sub)
    monkeypatch.chdir(tmp_path)
    scene = load_scene(os.path.relpath(p, tmp_path))
    assert scene.objects[1].mesh.path.resolve() == (tmp_path / "sub" / "models" / "tri.obj").resolve()


def test_read_scene_dict_returns_the_raw_dict(tmp_path):
    p = make_scene_dir(tmp_path)
    d = read_scene_dict(p)
    assert d["render"] == {"width": 320, "height": 240, "output": {"encoding": "gamma", "gamma": 2.4}}
    assert d["objects"][1] == {"file": "models/tri.obj", "cull": True}


def test_validation_errors_name_the_file(tmp_path):
    p = make_scene_dir(tmp_path, "[camera]\nfvo = 30\n[[lights]]\ntype = 'point'\nposition = [0, 0, 0]\ncolor = [1, 1]\n")
    with pytest.raises(SceneError) as info:
        load_scene(p)
    assert info.value.errors == [
        f"{p}: camera.fvo: unknown key; did you mean 'fov'?",
        f"{p}: lights[0].color: expected 3 numbers >= 0, got 2",
    ]


def test_missing_mesh_file_is_reported_with_its_path(tmp_path):
    p = make_scene_dir(tmp_path, '[[objects]]\nfile = "models/bunny.obj"\n')
    with pytest.raises(SceneError) as info:
        load_scene(p)
    (line,) = info.value.errors
    assert line.startswith(f"{p}: objects[0].file: mesh file 'models/bunny.obj' does not exist")
    assert str(tmp_path / "models" / "bunny.obj") in line


@pytest.mark.parametrize(
    "text, line, column",
    [
        ("[render]\nwidth = \n", 2, 9),
        ("[render]\nwidth = 640\nwidth = 320\n", 3, 12),
        ("[render\n", 1, 8),
        ('[camera]\nfov = "45\n', 2, 10),
    ],
)
def test_toml_syntax_error_has_line_and_column(tmp_path, text, line, column):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(SceneError) as info:
        read_scene_dict(p)
    (msg,) = info.value.errors
    prefix = f"{p}: line {line}, column {column}: "
    assert msg.startswith(prefix), msg
    assert len(msg) > len(prefix) and "(at line" not in msg


def test_toml_error_at_end_of_document(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("a = [1, 2")
    with pytest.raises(SceneError) as info:
        read_scene_dict(p)
    assert info.value.errors[0].startswith(f"{p}: line 1, column ")


def test_missing_file_raises_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_scene_dict(tmp_path / "nope.toml")
    with pytest.raises(FileNotFoundError):
        load_scene(tmp_path / "nope.toml")


def test_directory_is_a_scene_error(tmp_path):
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path)
    assert info.value.errors == [f"{tmp_path}: is a directory, not a scene file"]


@pytest.mark.parametrize("exc", [PermissionError(13, "Permission denied"), OSError(5, "Input/output error")])
def test_unreadable_file_is_a_scene_error(tmp_path, monkeypatch, exc):
    p = tmp_path / "locked.toml"
    p.write_text("")

    def refuse(*args, **kwargs):
        raise exc

    # Simulated: permission bits do not stop root, and tests may run as root.
    # Every input file is read through `scene.files.read_input`'s open().
    from rasterizer.scene import files

    monkeypatch.setattr(files, "open", refuse, raising=False)
    with pytest.raises(SceneError) as info:
        read_scene_dict(p)
    (line,) = info.value.errors
    assert line.startswith(f"{p}: cannot read: ")


def test_non_utf8_is_a_scene_error(tmp_path):
    p = tmp_path / "latin1.toml"
    p.write_bytes(b'[render]\nvisibility = "z\xe9"\n')
    with pytest.raises(SceneError) as info:
        read_scene_dict(p)
    assert info.value.errors == [f"{p}: line 2, column 16: not UTF-8 text (TOML files are UTF-8)"]


def test_empty_file_is_the_default_scene(tmp_path):
    p = tmp_path / "empty.toml"
    p.write_text("")
    scene = load_scene(p)
    assert scene.objects == () and scene.render.width == 640 and scene.source == str(p)


def test_inline_mesh_from_toml_is_a_read_only_array(tmp_path):
    p = tmp_path / "inline.toml"
    p.write_text('[[objects]]\nmesh = { positions = [[0,0,0],[1,0,0],[0,1,0]], faces = [[0,1,2]] }\n')
    spec = load_scene(p).objects[0].mesh
    assert spec.positions.dtype == np.float64 and not spec.positions.flags.writeable
    assert spec.faces.dtype == np.int64 and spec.faces.tolist() == [[0, 1, 2]] and not spec.faces.flags.writeable
