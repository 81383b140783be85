"""The `rasterizer` command line: subcommands, overrides, exit codes, no heavy imports."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import types

import numpy as np
import pytest
from PIL import Image

from rasterizer import cli
from rasterizer.cli import OverrideError, apply_override, main, parse_key_path, parse_value
from rasterizer.result import Result

CUBE = """\
[render]
width = 8
height = 8

[[objects]]
mesh = "cube"
"""

LIT = """\
[render]
width = 8
height = 8
background = [0, 0, 0]

[camera]
position = [2, 2, 3]
look_at = [0, 0, 0]

[[lights]]
type = "directional"
direction = [-1, -2, -3]

[materials.orange]
model = "unlit"
diffuse = [1.0, 0.5, 0.25]

[[objects]]
mesh = "cube"
material = "orange"
"""


def write_scene(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def run_python(code: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, cwd=cwd, timeout=120
    )


@pytest.fixture
def fake_render(monkeypatch):
    """Stand in for rasterizer.pipeline so these tests neither need nor compile it.

    Returns the list of scenes the fake was called with. The fake renders
    a flat grey image of the scene's size.
    """
    calls = []

    def render(scene, progress=None, **kwargs):
        calls.append(scene)
        if progress is not None:
            progress("visibility", 1, 2)
            progress("shade", 2, 2)
        h, w = scene.render.height, scene.render.width
        return Result(
            rgb=np.full((h, w, 3), 0.5),
            depth=np.full((h, w), np.inf),
            face=np.full((h, w), -1),
            stats={"time": {"render": 0.25, "compile": 1.5}},
            output=scene.render.output,
        )

    module = types.ModuleType("rasterizer.pipeline")
    module.render = render
    monkeypatch.setitem(sys.modules, "rasterizer.pipeline", module)
    # The 8-bit encode kernel is loaded before a PNG is written; it counts as compile time.
    from rasterizer import warmup

    monkeypatch.setattr(warmup, "warm_encode", lambda first_run="compile": 0.0)
    return calls


# --------------------------------------------------------------------------- help, imports


def test_help_exits_0(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "render" in out and "check" in out
    assert main(["render", "--help"]) == 0
    assert "--visibility" in capsys.readouterr().out


def test_help_does_not_import_numba():
    r = run_python(
        """
        import sys
        from rasterizer.cli import main
        assert main(["--help"]) == 0
        assert main(["render", "--help"]) == 0
        assert "numba" not in sys.modules, "numba imported by --help"
        assert "rasterizer.pipeline" not in sys.modules
        """
    )
    assert r.returncode == 0, r.stderr


def test_python_dash_m_help():
    r = subprocess.run([sys.executable, "-m", "rasterizer", "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "usage" in r.stdout


def test_a_command_started_from_another_folder_runs_this_checkout(tmp_path):
    """The children the tests start import the code under test, wherever they
    start (tests/conftest.py puts the checkout on PYTHONPATH), not a copy
    installed beside it with its own, cold Numba cache."""
    from pathlib import Path

    import rasterizer

    r = subprocess.run([sys.executable, "-c", "import rasterizer; print(rasterizer.__file__)"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert Path(r.stdout.strip()).resolve() == Path(rasterizer.__file__).resolve()


def test_no_command_is_usage_error(capsys):
    assert main([]) == 2
    assert main(["frobnicate"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_bad_flags_are_usage_errors(tmp_path, capsys):
    scene = write_scene(tmp_path, CUBE)
    assert main(["render", str(scene), "--size", "big"]) == 2
    assert main(["render", str(scene), "--size", "0x4"]) == 2
    assert main(["render", str(scene), "--shading", "toon"]) == 2
    assert main(["render", str(scene), "--samples", "0"]) == 2
    assert main(["check", str(scene), "-D", "no-equals-sign"]) == 2
    assert "WIDTHxHEIGHT" in capsys.readouterr().err


def test_cli_choices_match_schema():
    from rasterizer.scene import schema

    assert cli.SHADING_CHOICES == schema.SHADING_MODES
    assert cli.VISIBILITY_CHOICES == schema.VISIBILITY_METHODS
    assert cli.BACKEND_CHOICES == schema.BACKENDS
    assert cli.PRECISION_CHOICES == schema.SHADING_PRECISIONS


# --------------------------------------------------------------------------- check


def test_check_valid_scene(tmp_path, capsys):
    scene = write_scene(tmp_path, LIT)
    assert main(["check", str(scene)]) == 0
    out = capsys.readouterr().out
    first, memory_line = out.strip().splitlines()
    assert first == f"{scene}: ok (1 objects, 1 lights, 1 materials)"
    assert memory_line.startswith("memory: about ") and "within the budget of" in memory_line


def test_check_does_not_import_numba(tmp_path):
    scene = write_scene(tmp_path, CUBE)
    r = run_python(
        f"""
        import sys
        from rasterizer.cli import main
        rc = main(["check", {str(scene)!r}])
        assert rc == 0, rc
        assert "numba" not in sys.modules, "numba imported by check"
        """
    )
    assert r.returncode == 0, r.stderr
    assert "ok (1 objects, 0 lights, 0 materials)" in r.stdout


def test_check_invalid_scene_exits_65(tmp_path, capsys):
    scene = write_scene(tmp_path, "[render]\nwidth = -3\nheight = 8\n", name="broken.toml")
    assert main(["check", str(scene)]) == 65
    err = capsys.readouterr().err
    assert "broken.toml" in err
    assert "render.width" in err
    assert "Traceback" not in err


def test_check_toml_syntax_error_exits_65(tmp_path, capsys):
    scene = write_scene(tmp_path, "[render\nwidth = 8\n", name="syntax.toml")
    assert main(["check", str(scene)]) == 65
    err = capsys.readouterr().err
    assert "syntax.toml" in err and "Traceback" not in err


def test_check_invalid_scene_in_subprocess_has_no_traceback(tmp_path):
    scene = write_scene(tmp_path, "[render]\nwidth = -3\n", name="broken.toml")
    r = subprocess.run(
        [sys.executable, "-m", "rasterizer", "check", str(scene)], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 65
    assert "broken.toml" in r.stderr and "render.width" in r.stderr
    assert "Traceback" not in r.stderr


def test_missing_file_exits_66(tmp_path, capsys):
    missing = tmp_path / "x.toml"
    assert main(["check", str(missing)]) == 66
    err = capsys.readouterr().err
    assert f"rasterizer: cannot open '{missing}': no such file" in err
    assert "Traceback" not in err
    assert main(["render", str(missing)]) == 66


def test_check_applies_overrides(tmp_path, capsys):
    scene = write_scene(tmp_path, CUBE)
    assert main(["check", str(scene), "-D", "render.width=-1"]) == 65
    assert "render.width" in capsys.readouterr().err


# --------------------------------------------------------------------------- -D overrides


@pytest.mark.parametrize(
    "text, expected",
    [
        ("320", 320),
        ("1.5", 1.5),
        ("true", True),
        ("[0,1,5]", [0, 1, 5]),
        ("[0, 1.5, -5]", [0, 1.5, -5]),
        ('"quoted string"', "quoted string"),
        ("sphere", "sphere"),
        ("{ encoding = 'linear', dither = true }", {"encoding": "linear", "dither": True}),
        ("models/bunny.obj", "models/bunny.obj"),
        ("", ""),
        ("1\nw = 2", "1\nw = 2"),
    ],
)
def test_parse_value(text, expected):
    assert parse_value(text) == expected


def test_parse_key_path():
    assert parse_key_path("render.width") == ["render", "width"]
    assert parse_key_path("lights[0].color") == ["lights", 0, "color"]
    assert parse_key_path("objects[-1].mesh") == ["objects", -1, "mesh"]
    assert parse_key_path('materials."my.mat".diffuse') == ["materials", "my.mat", "diffuse"]
    assert parse_key_path("a[1][2]") == ["a", 1, 2]
    for bad in ("", "a..b", ".a", "a.", "a[x]", "a b", "a[1"):
        with pytest.raises(OverrideError):
            parse_key_path(bad)


def test_apply_override_sets_and_creates_tables():
    d = {"render": {"width": 8}}
    apply_override(d, "render.width", 320)
    apply_override(d, "render.output.encoding", "linear")
    apply_override(d, "camera.position", [0, 1, 5])
    assert d == {
        "render": {"width": 320, "output": {"encoding": "linear"}},
        "camera": {"position": [0, 1, 5]},
    }


def test_apply_override_list_indexing():
    d = {"lights": [{"type": "point"}, {"type": "spot"}], "objects": [{"mesh": "cube"}]}
    apply_override(d, "lights[0].color", [1, 0, 0])
    apply_override(d, "lights[-1].cutoff", 30)
    apply_override(d, "objects[0].transform.translate", [0, 1, 0])
    apply_override(d, "objects[0]", {"mesh": "sphere"})
    assert d["lights"] == [{"type": "point", "color": [1, 0, 0]}, {"type": "spot", "cutoff": 30}]
    assert d["objects"] == [{"mesh": "sphere"}]


def test_apply_override_errors_name_the_path():
    d = {"render": {"width": 8}, "lights": [{"type": "point"}], "materials": {"m": {}}}
    with pytest.raises(OverrideError, match=r"lights\[3\].*out of range"):
        apply_override(d, "lights[3].color", [1, 0, 0])
    with pytest.raises(OverrideError, match=r"objects\[0\]"):
        apply_override(d, "objects[0].mesh", "cube")
    with pytest.raises(OverrideError, match=r"'render\.width' is not a table"):
        apply_override(d, "render.width.x", 1)
    with pytest.raises(OverrideError, match=r"'materials' is not a list"):
        apply_override(d, "materials[0].diffuse", [1, 1, 1])
    with pytest.raises(OverrideError, match=r"'lights\[0\]\.type' is not a table"):
        apply_override(d, "lights[0].type.x", 1)
    with pytest.raises(OverrideError, match=r"a\.b\[0\]"):
        apply_override(d, "a.b[0].c", 1)
    # Nothing was changed by the failed overrides, not even the tables created on the way.
    assert d == {"render": {"width": 8}, "lights": [{"type": "point"}], "materials": {"m": {}}}


def test_bad_override_path_exits_65(tmp_path, capsys):
    scene = write_scene(tmp_path, CUBE)
    assert main(["check", str(scene), "-D", "lights[0].color=[1,0,0]"]) == 65
    err = capsys.readouterr().err
    assert "lights[0]" in err and "Traceback" not in err
    assert main(["render", str(scene), "-D", "render.width.x=1", "-o", str(tmp_path / "o.png")]) == 65
    assert "render.width" in capsys.readouterr().err
    assert not (tmp_path / "o.png").exists()


# --------------------------------------------------------------------------- render (fake pipeline)


def test_render_flags_and_overrides_reach_the_scene(tmp_path, fake_render, capsys):
    scene = write_scene(tmp_path, LIT)
    out = tmp_path / "out.png"
    argv = [
        "render", str(scene), "-o", str(out),
        "--size", "12x10", "--shading", "flat", "--visibility", "zbuffer",
        "--backend", "numpy", "--samples", "2",
        "-D", "camera.position=[0,1,5]", "-D", "lights[0].color=[1,0,0]",
        "-D", "render.output.encoding=linear",
    ]  # fmt: skip
    assert main(argv) == 0
    (s,) = fake_render
    assert (s.render.width, s.render.height) == (12, 10)
    assert (s.render.shading, s.render.visibility, s.render.backend, s.render.samples) == (
        "flat", "zbuffer", "numpy", 2,
    )  # fmt: skip
    assert s.camera.position == (0.0, 1.0, 5.0)
    assert s.lights[0].diffuse == (1.0, 0.0, 0.0)
    assert s.render.output.encoding == "linear"
    with Image.open(out) as img:
        assert img.size == (12, 10)
        assert np.all(np.asarray(img) == 128)  # linear 0.5, unencoded
    err = capsys.readouterr().err
    assert err.strip() == f"wrote {out} (12x10) in 0.25 s (compile 1.50 s)"


def test_override_wins_over_flag(tmp_path, fake_render):
    scene = write_scene(tmp_path, CUBE)
    assert main(["render", str(scene), "-q", "--size", "12x10", "-D", "render.width=7", "-o", str(tmp_path / "a.png")]) == 0
    assert fake_render[0].render.width == 7


def test_render_default_output_in_cwd(tmp_path, fake_render, monkeypatch, capsys):
    scene_dir = tmp_path / "scenes"
    scene_dir.mkdir()
    scene = write_scene(scene_dir, CUBE, name="teapot.toml")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["render", str(scene)]) == 0
    assert (work / "teapot.png").is_file()
    assert not (scene_dir / "teapot.png").exists()
    assert "wrote teapot.png (8x8)" in capsys.readouterr().err


def test_render_quiet_prints_nothing(tmp_path, fake_render, capsys):
    scene = write_scene(tmp_path, CUBE)
    assert main(["render", str(scene), "-q", "-o", str(tmp_path / "q.png")]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == ""


def test_render_npy_output(tmp_path, fake_render):
    scene = write_scene(tmp_path, CUBE)
    out = tmp_path / "r.npy"
    assert main(["render", str(scene), "-q", "-o", str(out)]) == 0
    arr = np.load(out)
    assert arr.shape == (8, 8, 3) and arr.dtype == np.float32


def test_unwritable_output_exits_73(tmp_path, fake_render, capsys):
    scene = write_scene(tmp_path, CUBE)
    target = tmp_path / "no" / "such" / "dir" / "out.png"
    assert main(["render", str(scene), "-o", str(target)]) == 73
    err = capsys.readouterr().err
    assert str(target) in err and "Traceback" not in err


def test_unsupported_output_extension_exits_73(tmp_path, fake_render, capsys):
    scene = write_scene(tmp_path, CUBE)
    assert main(["render", str(scene), "-o", str(tmp_path / "out.jpg")]) == 73
    assert "unsupported output format '.jpg'; use .png, .npy or .pfm" in capsys.readouterr().err
    assert not fake_render  # refused before rendering


def test_write_failure_at_save_exits_73(tmp_path, fake_render, monkeypatch, capsys):
    import rasterizer.image.write as write

    def no_permission(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(write.tempfile, "mkstemp", no_permission)
    scene = write_scene(tmp_path, CUBE)
    out = tmp_path / "out.png"
    assert main(["render", str(scene), "-o", str(out)]) == 73
    err = capsys.readouterr().err
    assert f"cannot write '{out}': permission denied" in err
    assert not out.exists()


def test_ctrl_c_exits_130(tmp_path, fake_render, monkeypatch, capsys):
    def interrupted(scene, progress=None, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sys.modules["rasterizer.pipeline"], "render", interrupted)
    scene = write_scene(tmp_path, CUBE)
    out = tmp_path / "out.png"
    assert main(["render", str(scene), "-o", str(out)]) == 130
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("warning: ")]
    assert err == ["rasterizer: interrupted by SIGINT; no output was written"]
    assert list(p.name for p in tmp_path.iterdir()) == ["scene.toml"]


def test_ctrl_c_during_save_leaves_no_file(tmp_path, fake_render, monkeypatch, capsys):
    def interrupted_save(self, fp, *args, **kwargs):
        fp.write(b"\x89PNG")
        raise KeyboardInterrupt

    monkeypatch.setattr(Image.Image, "save", interrupted_save)
    scene = write_scene(tmp_path, CUBE)
    assert main(["render", str(scene), "-o", str(tmp_path / "out.png")]) == 130
    assert list(p.name for p in tmp_path.iterdir()) == ["scene.toml"]


def test_progress_callback_is_silent_without_a_tty(tmp_path, fake_render, capsys):
    # stderr is captured (not a TTY), so no bar may appear: only the summary line.
    scene = write_scene(tmp_path, CUBE)
    assert main(["render", str(scene), "-o", str(tmp_path / "p.png")]) == 0
    # (The lightless test scene's warning comes first; it is about the scene, not progress.)
    err = "".join(line for line in capsys.readouterr().err.splitlines(keepends=True) if not line.startswith("warning: "))
    assert err.count("\n") == 1 and err.startswith("wrote ")


def test_progress_bar_respects_delay(monkeypatch):
    import io

    class FakeTTY(io.StringIO):
        def isatty(self):
            return True

    fake = FakeTTY()
    monkeypatch.setattr(sys, "stderr", fake)
    progress = cli._Progress(quiet=False)
    assert progress.enabled
    progress("visibility", 1, 3)
    progress("shade", 3, 3)
    progress.close()
    # Everything finished well inside tqdm's 1 s delay, so nothing was drawn.
    assert fake.getvalue() == ""
    assert not cli._Progress(quiet=True).enabled


# --------------------------------------------------------------------------- render (real pipeline)


@pytest.mark.parametrize("backend", ["numpy", pytest.param("numba", marks=pytest.mark.slow)])
def test_render_end_to_end(tmp_path, backend):
    scene = write_scene(tmp_path, LIT.replace("width = 8", "width = 16").replace("height = 8", "height = 16"))
    out = tmp_path / "cube.png"
    r = subprocess.run(
        [sys.executable, "-m", "rasterizer", "render", str(scene), "-o", str(out), "--backend", backend],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert f"wrote {out} (16x16)" in r.stderr
    with Image.open(out) as img:
        assert img.size == (16, 16) and img.mode == "RGB"
        px = np.asarray(img)
    background = np.array([0, 0, 0])
    covered = np.any(px != background, axis=-1)
    # The cube sits in the middle of the view: the centre is drawn, the
    # corners are background, and a fair share of pixels are covered.
    assert covered[8, 8]
    assert not covered[0, 0] and not covered[-1, -1]
    assert 10 < covered.sum() < 16 * 16
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


# --------------------------------------------------------------------------- --aov, --exposure, --tone


def test_cli_aov_and_tone_choices_match_the_library():
    from rasterizer.scene import schema
    from rasterizer.shading.aov import AOV_NAMES

    assert cli.TONE_CHOICES == schema.TONES
    assert cli.AOV_CHOICES == AOV_NAMES


def test_unknown_aov_is_a_usage_error(tmp_path, fake_render, capsys):
    scene = write_scene(tmp_path, CUBE)
    assert main(["render", str(scene), "-o", str(tmp_path / "o.png"), "--aov", "depth,dpeth"]) == 2
    err = capsys.readouterr().err
    assert "unknown AOV 'dpeth' (did you mean 'depth'?)" in err
    assert "depth, normal, face" in err and "Traceback" not in err
    assert main(["render", str(scene), "-o", str(tmp_path / "o.png"), "--aov", ","]) == 2
    assert main(["render", str(scene), "-o", str(tmp_path / "o.png"), "--aov", "albedo"]) == 2
    assert not fake_render
    assert not (tmp_path / "o.png").exists()


def test_exposure_and_tone_reach_the_scene(tmp_path, fake_render, capsys):
    scene = write_scene(tmp_path, CUBE)
    out = tmp_path / "e.png"
    assert main(["render", str(scene), "-q", "-o", str(out), "--exposure", "-1.5", "--tone", "reinhard"]) == 0
    (s,) = fake_render
    assert s.render.output.exposure == -1.5 and s.render.output.tone == "reinhard"
    with Image.open(out) as img:
        # Flat linear 0.5, exposed by -1.5 stops, Reinhard, then sRGB.
        x = 0.5 * 2**-1.5
        from rasterizer.image.encode import srgb_encode

        assert np.all(np.asarray(img) == int(np.floor(srgb_encode(x / (1 + x)) * 255 + 0.5)))
    assert main(["render", str(scene), "--exposure", "nan"]) == 2
    assert main(["render", str(scene), "--tone", "filmic"]) == 2
    # Out of the scene key's range: a data error, reported like any bad scene value.
    assert main(["render", str(scene), "-o", str(out), "--exposure", "100"]) == 65
    assert "render.output.exposure" in capsys.readouterr().err


def test_render_aovs_end_to_end(tmp_path, capsys):
    scene = write_scene(tmp_path, LIT.replace("width = 8", "width = 20").replace("height = 8", "height = 16"))
    out = tmp_path / "cube.png"
    assert main(["render", str(scene), "-o", str(out), "--backend", "numpy", "--aov", "depth,normal,face"]) == 0
    err = capsys.readouterr().err
    assert f"wrote {out} (20x16)" in err and "cube.depth.png" in err
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["cube.depth.png", "cube.face.png", "cube.normal.png", "cube.png", "scene.toml"]
    with Image.open(tmp_path / "cube.depth.png") as img:
        assert img.mode == "I;16" and img.size == (20, 16)
        depth = np.asarray(img)
    with Image.open(tmp_path / "cube.normal.png") as img:
        assert img.mode == "RGB" and img.size == (20, 16)
    with Image.open(tmp_path / "cube.face.png") as img:
        assert img.mode == "RGB" and img.size == (20, 16)
        face = np.asarray(img)
    with Image.open(out) as img:
        assert {"rasterizer-scene-hash", "rasterizer-options", "Software"} == set(img.text)
    covered = np.any(face != 0, axis=-1)
    assert covered[8, 10] and not covered[0, 0]
    assert np.all(depth[~covered] == 65535) and depth[covered].min() == 0


def test_render_aovs_as_npy(tmp_path):
    scene = write_scene(tmp_path, LIT)
    out = tmp_path / "r.npy"
    assert main(["render", str(scene), "-q", "-o", str(out), "--backend", "numpy", "--aov", "normal,face"]) == 0
    normal = np.load(tmp_path / "r.normal.npy")
    face = np.load(tmp_path / "r.face.npy")
    assert normal.shape == (8, 8, 3) and normal.dtype == np.float32
    assert face.shape == (8, 8) and face.dtype == np.int32
    assert not (tmp_path / "r.depth.npy").exists()
    covered = face >= 0
    assert np.allclose(np.linalg.norm(normal[covered], axis=-1), 1.0, atol=1e-6)


def test_render_gives_the_same_bytes_every_run_and_timings_only_on_request(tmp_path, capsys):
    """Issue 20: timings go to stats (and a JSON sidecar), not into the PNG,
    unless --metadata timings asks for them."""
    import json

    scene = write_scene(tmp_path, LIT)
    a, b, c = tmp_path / "a.png", tmp_path / "b.png", tmp_path / "c.png"
    assert main(["render", str(scene), "-q", "-o", str(a), "--stats", str(tmp_path / "a.json")]) == 0
    assert main(["render", str(scene), "-q", "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()
    stats = json.loads((tmp_path / "a.json").read_text())
    assert stats["time"]["render"] > 0 and stats["scene_hash"]
    assert main(["render", str(scene), "-q", "-o", str(c), "--metadata", "timings"]) == 0
    with Image.open(c) as img:
        assert json.loads(img.text["rasterizer-timings"])["render"] > 0
    # An unwritable sidecar fails before rendering.
    assert main(["render", str(scene), "-q", "-o", str(a), "--stats", str(tmp_path / "no" / "dir" / "s.json")]) == 73
