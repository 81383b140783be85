"""Many renders at once (`rasterizer.jobs`, `rasterizer sweep`): the same
bytes per job on every executor, failures reported without stopping the
rest, output names from the swept values, animation frames, contact sheets."""

from __future__ import annotations

import hashlib
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rasterizer import render
from rasterizer.cli import main
from rasterizer.image import sheet as sheet_module
from rasterizer.jobs import Job, fill_pattern, frame_jobs, render_many, sweep_jobs
from rasterizer.overrides import OverrideError, split_values
from rasterizer.scene import SceneError, load_scene, scene_from_dict

SIZE = 48

SCENE = f"""
[render]
width = {SIZE}
height = {SIZE}
shading = "phong"

[camera]
position = [0, 0, 4]
look_at = [0, 0, 0]
fov = 40

[materials.m]
diffuse = [0.8, 0.3, 0.2]
specular = [0.6, 0.6, 0.6]
shininess = 10

[[lights]]
type = "point"
position = [2, 3, 4]

[[objects]]
mesh = "uv-sphere"
material = "m"
"""

ANIMATION = """
[animation]
frames = [1, 3]
[animation.keyframes]
"camera.position" = { 1 = [0, 0, 4], 3 = [2, 0, 4] }
"""


@pytest.fixture
def scene_file(tmp_path) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    return path


def _sha(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


AXES = {"render.shading": ["flat", "phong"], "materials.m.shininess": [3, 50]}


def test_split_values_splits_only_at_top_level_commas():
    assert split_values("3,5, 10") == ["3", "5", "10"]
    assert split_values('[0,1,5],[1,1,5],"a,b"') == ["[0,1,5]", "[1,1,5]", '"a,b"']
    for bad in ("[0,1", "1,,2", "1]"):
        with pytest.raises(OverrideError):
            split_values(bad)


def test_output_names_come_from_the_swept_values():
    values = {"materials.m.shininess": 3, "render.shading": "flat", "camera.position": [0, 1.5, 5]}
    assert fill_pattern("out/{shading}_{shininess}.png", values) == "out/flat_3.png"
    assert fill_pattern("{materials.m.shininess}-{position}.png", values) == "3-0_1.5_5.png"
    assert fill_pattern("f_####.png", {}, frame=7) == "f_0007.png"
    with pytest.raises(OverrideError, match="names no swept value"):
        fill_pattern("{colour}.png", values)
    with pytest.raises(OverrideError, match="ambiguous"):
        fill_pattern("{shininess}.png", {"materials.a.shininess": 1, "materials.b.shininess": 2})


def test_a_pattern_that_names_two_jobs_alike_is_an_error(scene_file):
    with pytest.raises(OverrideError, match="gives"):
        sweep_jobs(scene_file, AXES, "{shading}.png")


def test_every_executor_gives_every_job_the_same_bytes(scene_file, tmp_path):
    """The default process pool and a thread pool write the same files, and
    each file is what rendering that job's scene alone gives."""
    runs = {}
    for name, executor in (("pool", None), ("threads", ThreadPoolExecutor(2))):
        jobs = sweep_jobs(scene_file, AXES, str(tmp_path / name / "{shading}_{shininess}.png"))
        results = render_many(jobs, executor, workers=2, progress=False)
        assert all(r.ok for r in results), [r.error for r in results]
        runs[name] = {Path(r.outputs[0]).name: _sha(r.outputs[0]) for r in results}
        for r in results:
            assert r.sha256 == _sha(r.outputs[0])
    assert runs["pool"] == runs["threads"]
    assert len(set(runs["pool"].values())) == 4  # four different images
    # One job by hand: its scene with the overrides, rendered and encoded here.
    text = scene_file.read_text().replace("shininess = 10", "shininess = 50")
    expected = render(scene_from_dict(tomllib.loads(text))).to_uint8()
    np.testing.assert_array_equal(np.asarray(Image.open(tmp_path / "pool" / "phong_50.png")), expected)


def test_dask_gives_the_same_bytes(scene_file, tmp_path):
    distributed = pytest.importorskip(
        "distributed", reason="Dask's distributed is the optional 'dist' extra: pip install '.[dist]' (CI installs it)")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            dask_jobs = sweep_jobs(scene_file, AXES, str(tmp_path / "dask" / "{shading}_{shininess}.png"))
            dask_results = render_many(dask_jobs, client.get_executor(), progress=False)
        # The command line, sent to the same cluster's scheduler by its address.
        code = main(["sweep", str(scene_file), "-D", "render.shading=flat,phong", "-D", "materials.m.shininess=3,50",
                     "-o", str(tmp_path / "cli" / "{shading}_{shininess}.png"), "--scheduler",
                     cluster.scheduler_address, "-q"])
        assert code == 0
    local_jobs = sweep_jobs(scene_file, AXES, str(tmp_path / "local" / "{shading}_{shininess}.png"))
    local_results = render_many(local_jobs, ThreadPoolExecutor(2), progress=False)
    assert all(r.ok for r in dask_results), [r.error for r in dask_results]
    assert [r.sha256 for r in dask_results] == [r.sha256 for r in local_results]
    assert [_sha(r.outputs[0]) for r in dask_results] == [r.sha256 for r in local_results]
    assert [_sha(tmp_path / "cli" / Path(r.outputs[0]).name) for r in local_results] == [r.sha256 for r in local_results]


def test_a_failing_job_is_reported_and_the_rest_finish(scene_file, tmp_path):
    jobs = sweep_jobs(scene_file, {"materials.m.shininess": [10, -5, 20]}, str(tmp_path / "s{shininess}.png"))
    seen = []
    results = render_many(jobs, ThreadPoolExecutor(2), progress=lambda done, failed, total: seen.append((done, failed)))
    assert [r.ok for r in results] == [True, False, True]
    assert "materials.m.shininess" in results[1].error and results[1].job.overrides == {"materials.m.shininess": -5}
    assert (tmp_path / "s10.png").exists() and (tmp_path / "s20.png").exists() and not (tmp_path / "s-5.png").exists()
    assert seen[-1] == (3, 1)


def test_jobs_without_a_file_return_their_pixels(scene_file):
    scene = load_scene(scene_file)
    results = render_many([Job(scene=scene, overrides={"render.shading": "gouraud"})], progress=False)
    assert results[0].ok
    np.testing.assert_array_equal(results[0].pixels, render(scene, shading="gouraud").to_uint8())
    bad = render_many([Job(scene=scene, overrides={"camera.fov": 30})], progress=False)[0]
    assert not bad.ok and "render.*" in bad.error


def test_cli_sweep_names_files_and_draws_a_contact_sheet(scene_file, tmp_path, capsys):
    code = main(["sweep", str(scene_file), "-D", "render.shading=flat,phong", "-D", "materials.m.shininess=3,50",
                 "-o", str(tmp_path / "out" / "{shading}_{shininess}.png"), "--sheet", str(tmp_path / "grid.png"),
                 "--workers", "2"])
    assert code == 0, capsys.readouterr().err
    names = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert names == ["flat_3.png", "flat_50.png", "phong_3.png", "phong_50.png"]
    grid = np.asarray(Image.open(tmp_path / "grid.png"))
    # At 48 pixels a tile's label ("shading=flat shininess=3") takes two lines.
    gap = sheet_module.GAP
    strip = sheet_module.MAX_LABEL_LINES * (sheet_module.LABEL_SIZE + sheet_module.LABEL_PAD) + sheet_module.LABEL_PAD
    assert grid.shape == (gap + 2 * (SIZE + strip + gap), gap + 2 * (SIZE + gap), 3)
    # The second tile of the first row is flat_50 (the last axis runs along a row).
    tile = grid[gap:gap + SIZE, gap + SIZE + gap:gap + 2 * SIZE + gap]
    np.testing.assert_array_equal(tile, np.asarray(Image.open(tmp_path / "out" / "flat_50.png")))
    label_strip = grid[gap + SIZE:gap + SIZE + strip, gap:gap + SIZE]
    assert (label_strip < 128).any()  # a label is drawn
    assert "4 job(s), 4 written, 0 failed" in capsys.readouterr().err


def test_cli_sweep_reports_a_failed_job_and_exits_1(scene_file, tmp_path, capsys):
    code = main(["sweep", str(scene_file), "-D", "materials.m.shininess=10,-5", "-o", str(tmp_path / "{shininess}.png"),
                 "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 1
    assert "failed: materials.m.shininess=-5" in err and "1 failed" in err
    assert (tmp_path / "10.png").exists()


def test_cli_sweep_frames_interpolate_the_animation(tmp_path, capsys):
    path = tmp_path / "anim.toml"
    path.write_text(SCENE + ANIMATION)
    code = main(["sweep", str(path), "--frames", "scene", "-o", str(tmp_path / "frame_##.png"), "--workers", "1", "-q"])
    assert code == 0, capsys.readouterr().err
    frames = [np.asarray(Image.open(tmp_path / f"frame_0{i}.png")) for i in (1, 2, 3)]
    # Frame 2 lies halfway: camera.position = [1, 0, 4], exactly.
    middle = render_many([Job(scene=path, overrides={"camera.position": [1.0, 0.0, 4.0]})], progress=False)[0]
    np.testing.assert_array_equal(frames[1], middle.pixels)
    assert not np.array_equal(frames[0], frames[1]) and not np.array_equal(frames[1], frames[2])
    # A scene without an animation cannot give frames.
    plain = tmp_path / "plain.toml"
    plain.write_text(SCENE)
    with pytest.raises(SceneError, match="animation"):
        frame_jobs(plain, [1], str(tmp_path / "f_#.png"))


def test_animation_tables_are_checked():
    base = {"objects": [{"mesh": "uv-sphere"}]}
    scene = scene_from_dict({**base, "animation": {"keyframes": {"lights[0].position": {"0": 1.0, "10": 3.0}}}})
    track = scene.animation.tracks[0]
    assert (track.at(0), track.at(5), track.at(10), track.at(99)) == (1.0, 2.0, 3.0, 3.0)
    bad = [({"frame": [1, 2]}, "did you mean 'frames'"),
           ({"frames": [3, 1]}, "first <= last"),
           ({"keyframes": {"camera.position": {"x": [1, 2, 3]}}}, "frame number"),
           ({"keyframes": {"camera.position": {"1": [1, 2, 3], "2": 4}}}, "like the track's first"),
           ({"keyframes": {"animation.frames": {"1": 1}}}, "cannot animate itself")]
    for table, message in bad:
        with pytest.raises(SceneError, match=message):
            scene_from_dict({**base, "animation": table})
    # The animation changes no pixel of the scene itself, so not its hash.
    from rasterizer.scene.digest import scene_hash

    assert scene_hash(scene) == scene_hash(scene_from_dict(base))
