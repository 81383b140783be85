"""A first run on a machine whose Numba cache lacks a kernel renders with the
NumPy path, the same pixels, and compiles nothing (`pipeline.render`,
first_run="numpy"; `rasterizer render` by default), and the background compile
(`rasterizer.background_compile`) is started once, or said to be off."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer import background_compile

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "spotlight.toml"

# Runs in a fresh process with an empty Numba cache: counts the compiles the
# first-run render starts (none may start) and compares its pixels with the
# NumPy backend's, asked for outright.
_COLD_PROBE = textwrap.dedent("""
    import json, sys
    import rasterizer as rz

    def compiled():  # with an empty cache, a kernel with a signature was compiled by this process
        return sorted(f"{name}.{attr}" for name, module in list(sys.modules.items()) if name.startswith("rasterizer")
                      for attr, value in list(vars(module).items()) if getattr(value, "signatures", None))

    scene = rz.load_scene(sys.argv[1])
    first = rz.render(scene, first_run="numpy", width=80, height=60)
    during_first_run = compiled()
    numpy_path = rz.render(scene, backend="numpy", width=80, height=60)
    print(json.dumps({
        "compiles": during_first_run,
        "first_run": first.stats.get("first_run"),
        "backend": first.stats["backend"],
        "asked": first.stats["settings"]["backend"],
        "same_rgb": bool((first.rgb == numpy_path.rgb).all()),
        "same_bytes": bool((first.to_uint8() == numpy_path.to_uint8()).all()),
        "compiled_after_encode": compiled(),
    }))
""")


def _cold_env(tmp_path) -> dict:
    env = dict(os.environ)
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")  # empty: every kernel is cold
    env[background_compile.ENV_SWITCH] = "0"
    return env


def test_a_cold_cache_renders_with_numpy_and_compiles_nothing(tmp_path):
    out = subprocess.run([sys.executable, "-c", _COLD_PROBE, str(SCENE)], capture_output=True, text=True,
                         env=_cold_env(tmp_path), cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr
    seen = json.loads(out.stdout.strip().splitlines()[-1])
    assert seen["compiles"] == []
    assert seen["compiled_after_encode"], "the probe would see a compile (Result.to_uint8 compiles the encode)"
    assert seen["first_run"]["cold"] is True and seen["first_run"]["ran"] == "numpy"
    assert seen["backend"] == "numpy" and seen["asked"] == "numba"
    assert seen["same_rgb"] and seen["same_bytes"]


def test_a_warm_process_renders_with_numba():
    scene = rz.load_scene(SCENE)
    compiled = rz.render(scene, width=80, height=60)  # compiles or loads the kernels now
    first = rz.render(scene, first_run="numpy", width=80, height=60)
    assert "first_run" not in first.stats
    assert first.stats["backend"] == compiled.stats["backend"] == "numba"
    np.testing.assert_array_equal(first.rgb, compiled.rgb)


def test_first_run_takes_only_its_two_values():
    with pytest.raises(TypeError, match="first_run must be one of"):
        rz.render(rz.load_scene(SCENE), first_run="later", width=8, height=6)


def test_the_command_line_says_what_a_cold_first_run_did(tmp_path):
    out_png = tmp_path / "out.png"
    run = subprocess.run([sys.executable, "-m", "rasterizer", "render", str(SCENE), "-o", str(out_png),
                          "--size", "80x60"], capture_output=True, text=True, env=_cold_env(tmp_path), cwd=tmp_path,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    assert "kernels not compiled yet: rendered with the NumPy path" in run.stderr
    assert f"{background_compile.ENV_SWITCH}=0" in run.stderr
    assert "compiling kernels, first run only" not in run.stderr
    from PIL import Image

    with Image.open(out_png) as image:
        pixels = np.asarray(image.convert("RGB"))
        options = json.loads(image.info["rasterizer-options"])
    expected = rz.render(rz.load_scene(SCENE), backend="numpy", width=80, height=60).to_uint8()
    np.testing.assert_array_equal(pixels, expected)
    assert options["backend"] == "numba"  # what the scene asked for, so a warm run writes the same bytes


def test_start_is_off_by_the_environment(monkeypatch):
    monkeypatch.setenv(background_compile.ENV_SWITCH, "0")
    monkeypatch.setattr(subprocess, "Popen", lambda *a, **k: pytest.fail("no child may start"))
    assert background_compile.start(rz.load_scene(SCENE)) == "off"


def test_start_does_not_start_a_second_compiler(monkeypatch, tmp_path):
    monkeypatch.delenv(background_compile.ENV_SWITCH, raising=False)
    monkeypatch.setattr(background_compile, "lock_path", lambda: tmp_path / "compile.lock")
    monkeypatch.setattr(subprocess, "Popen", lambda *a, **k: pytest.fail("no child may start"))
    held = background_compile.exclusive(tmp_path / "compile.lock")
    try:
        assert background_compile.start(rz.load_scene(SCENE)) == "busy"
    finally:
        held.close()


def test_start_hands_the_scene_to_one_detached_child(monkeypatch, tmp_path):
    monkeypatch.delenv(background_compile.ENV_SWITCH, raising=False)
    monkeypatch.setattr(background_compile, "lock_path", lambda: tmp_path / "compile.lock")
    started = []

    def popen(argv, **kw):
        started.append((argv, kw))

    monkeypatch.setattr(subprocess, "Popen", popen)
    scene = rz.load_scene(SCENE)
    assert background_compile.start(scene, aovs=("depth",), prune=False) == "started"
    (argv, kw), = started
    assert argv[:2] == [sys.executable, "-c"]
    # The child imports this same package first, whatever its working directory holds.
    assert repr(str(Path(rz.__file__).resolve().parents[1])) in argv[2]
    assert kw["start_new_session"] is True and kw["stdin"] == subprocess.DEVNULL
    job = Path(argv[3])
    try:
        with open(job, "rb") as f:
            spec = pickle.load(f)
    finally:
        job.unlink()
    assert spec["aovs"] == ("depth",) and spec["prune"] is False
    assert spec["scene"].render == scene.render and len(spec["scene"].objects) == len(scene.objects)


def test_the_child_renders_once_with_numba_and_removes_its_job(monkeypatch, tmp_path):
    monkeypatch.setattr(background_compile, "lock_path", lambda: tmp_path / "compile.lock")
    monkeypatch.setattr(os, "nice", lambda n: 0)  # not this test process's priority
    calls = []

    def fake_render(scene, **kw):
        calls.append((scene.render.backend, kw))
        return rz.Result(rgb=np.zeros((1, 1, 3)), depth=np.zeros((1, 1)), face=np.zeros((1, 1), np.int64),
                         stats={"time": {"compile": 0.0}})

    import rasterizer.pipeline

    monkeypatch.setattr(rasterizer.pipeline, "render", fake_render)
    scene = rz.load_scene(SCENE)
    job = tmp_path / "job.pickle"
    job.write_bytes(pickle.dumps(background_compile.scene_job(scene)))
    assert background_compile.compile_job(str(job)) == 0
    assert calls == [("numba", {"aovs": (), "prune": True, "first_run": "compile"})]
    assert not job.exists()


@pytest.mark.parametrize("flags, first_run, out", [
    ([], "numpy", "o.png"), (["--first-run", "compile"], "compile", "o.png"),
    (["--backend", "numba"], "compile", "o.png"), (["--backend", "numpy"], "numpy", "o.png"),
    (["--aov", "depth,normal"], "numpy", "o.png"),
    # Raw floats would show the last-bit differences that quantized PNG bytes do not.
    ([], "compile", "o.pfm"), ([], "compile", "o.npy"), (["--aov", "diffuse"], "compile", "o.png"),
    (["--aov", "specular@0"], "compile", "o.png")])
def test_the_command_line_asks_for_a_compile_only_when_told(monkeypatch, tmp_path, flags, first_run, out):
    import rasterizer.pipeline
    from rasterizer import warmup
    from rasterizer.cli import main

    seen = []

    def fake_render(scene, **kw):
        seen.append(kw["first_run"])
        h, w = scene.render.height, scene.render.width
        terms = {name: np.zeros((h, w, 3)) for name in kw["aovs"] if name not in ("depth", "normal", "face")}
        return rz.Result(rgb=np.zeros((h, w, 3)), depth=np.zeros((h, w)), face=np.full((h, w), -1),
                         stats={"time": {"render": 0.0}}, output=scene.render.output,
                         normal=np.zeros((h, w, 3)), terms=terms)

    monkeypatch.setattr(rasterizer.pipeline, "render", fake_render)
    monkeypatch.setattr(warmup, "warm_encode", lambda first_run="compile": seen.append(("encode", first_run)) or 0.0)
    assert main(["render", str(SCENE), "-q", "--size", "8x6", "-o", str(tmp_path / out), *flags]) == 0
    assert seen[0] == first_run
    assert seen[1:] == ([("encode", first_run)] if out.endswith(".png") else [])


def test_the_child_imports_this_package_whatever_its_working_directory_holds(tmp_path):
    # A checkout (or any `rasterizer/` directory) in the working directory must not shadow the
    # package whose Numba cache the next run reads: the child runs this one.
    decoy = tmp_path / "rasterizer"
    decoy.mkdir()
    (decoy / "__init__.py").write_text("raise SystemExit(42)\n")
    missing_job = tmp_path / "no-such-job.pickle"
    run = subprocess.run(background_compile._child_argv(str(missing_job), "--wait"), cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode not in (0, 42)
    assert "FileNotFoundError" in run.stderr and "no-such-job.pickle" in run.stderr
