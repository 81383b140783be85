"""The memory budget (issue 20, item 2): estimated from the scene, checked before allocating."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import rasterizer as rz
from rasterizer import memory
from rasterizer.cli import main
from rasterizer.scene import SceneError

ROOT = Path(__file__).resolve().parents[1]


def _scene(**render):
    return rz.scene_from_dict({"render": render, "objects": [{"mesh": "sphere"}],
                               "lights": [{"type": "point", "position": [2, 2, 2]}]})


@pytest.mark.parametrize("index", [0, 2, 3, 4, 8, 9])
def test_the_estimate_bounds_the_measured_peak_without_being_far_above_it(index):
    # benchmarks/memory.py: one fresh process per case, the peak resident set
    # of render() + to_uint8() against the bound the render held itself to.
    out = subprocess.run([sys.executable, "-m", "benchmarks.memory", "--case", str(index)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300, check=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    bound, peak = row["estimate"], row["peak"]
    assert peak > 50 << 20, row  # the case is big enough for its buffers to dominate
    assert bound >= peak, row
    assert bound <= 2 * peak + (32 << 20), row


def test_parts_grow_with_what_the_scene_asks_for():
    small = memory.estimate(_scene(width=100, height=100))
    big = memory.estimate(_scene(width=200, height=200))
    parts_small, parts_big = dict(small.parts), dict(big.parts)
    assert parts_big["image and sample buffers"] == pytest.approx(4 * parts_small["image and sample buffers"], rel=1e-9)
    assert "A-buffer" not in parts_big and "normal AOV" not in parts_big
    ab = dict(memory.estimate(_scene(width=100, height=100, visibility="abuffer", layers=16)).parts)
    ab8 = dict(memory.estimate(_scene(width=100, height=100, visibility="abuffer", layers=8)).parts)
    assert ab["A-buffer"] - ab8["A-buffer"] == 100 * 100 * 8 * memory.ABUFFER_LAYER_BYTES
    assert "normal AOV" in dict(memory.estimate(_scene(width=100, height=100), aovs=("normal",)).parts)


def test_triangle_counts_match_the_packed_scene():
    from rasterizer.pack import packed_scene

    for mesh in ({"mesh": "sphere", "subdivisions": 5}, {"mesh": "uv-sphere", "segments": 13, "rings": 7},
                 {"mesh": "plane", "divisions": 9}, {"mesh": "cube"},
                 {"mesh": {"positions": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], "faces": [[0, 1, 2, 3]]}}):
        scene = rz.scene_from_dict({"objects": [mesh]})
        assert memory.triangle_count(scene.objects[0].mesh) == len(packed_scene(scene).triangles), mesh
    teapot = rz.scene_from_dict({"objects": [{"mesh": "teapot", "level": 6}]})
    assert memory.triangle_count(teapot.objects[0].mesh) >= len(packed_scene(teapot).triangles)


def test_a_render_over_the_budget_fails_before_allocating():
    scene = _scene(width=4000, height=4000)
    start = time.perf_counter()
    with pytest.raises(memory.MemoryBudgetError) as info:
        rz.render(scene, max_memory="100M")
    assert time.perf_counter() - start < 1.0
    message = str(info.value)
    assert "over the memory budget of 100.0 MiB" in message
    assert "image and sample buffers" in message and "--max-memory" in message
    assert isinstance(info.value, SceneError)


def test_stats_report_the_estimate_the_budget_and_the_allocations():
    r = rz.render(_scene(width=64, height=48), max_memory=1 << 30)
    m = r.stats["memory"]
    assert m["budget"] == 1 << 30
    assert m["estimate"] == memory.estimate(_scene(width=64, height=48)).total
    assert m["allocated"]["outputs"] == r.rgb.nbytes + r.depth.nbytes + r.face.nbytes
    assert m["allocated"]["screen triangles"] > 0


def test_the_a_buffer_fragments_are_checked_before_they_are_shaded():
    sheets = [{"mesh": "plane", "size": 4, "material": "glass",
               "transform": {"rotate": [90, 0, 0], "translate": [0, 0, -0.1 * i]}} for i in range(6)]
    d = {"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0]},
         "render": {"width": 200, "height": 200, "layers": 8},
         "materials": {"glass": {"opacity": 0.5}}, "objects": sheets}
    scene = rz.scene_from_dict(d)
    planned = memory.estimate(scene).total
    # Enough for the lists, not for shading 200 x 200 x 6 fragments.
    with pytest.raises(memory.MemoryBudgetError, match="stored A-buffer fragments"):
        rz.render(scene, max_memory=planned + 1000)
    r = rz.render(scene, max_memory=planned + 200 * 200 * 6 * memory.FRAGMENT_BYTES)
    assert r.stats["points_lit"] == 200 * 200 * 6


@pytest.mark.parametrize("text, limit", [("4G", 4 << 30), ("512MiB", 512 << 20), ("2.5g", int(2.5 * (1 << 30))),
                                         ("1000", 1000), ("64k", 64 << 10)])
def test_sizes_parse(text, limit):
    assert memory.parse_size(text).limit == limit


@pytest.mark.parametrize("text", ["", "-1G", "4X", "0", "150%", "lots"])
def test_bad_sizes_are_errors(text):
    with pytest.raises(ValueError):
        memory.parse_size(text)


def test_a_percentage_is_of_the_available_memory():
    available, _ = memory.available_memory()
    assert abs(memory.parse_size("50%").limit - available / 2) <= available * 0.05  # it moves a little


def test_the_default_budget_is_a_fraction_of_the_available_memory():
    available, _ = memory.available_memory()
    budget = memory.default_budget()
    assert 0 < budget.limit <= available
    assert "--max-memory" in budget.source


def test_check_plan_and_render_print_or_refuse_the_estimate(tmp_path, capsys):
    scene = tmp_path / "big.toml"
    scene.write_text('[render]\nwidth = 8192\nheight = 8192\n[[objects]]\nmesh = "sphere"\n')
    assert main(["check", str(scene)]) == 0
    out = capsys.readouterr().out
    assert "memory: about 3." in out and "within the budget" in out
    start = time.perf_counter()
    for command in ("check", "plan", "render"):
        assert main([command, str(scene), "--max-memory", "2G"]) == 65
        err = capsys.readouterr().err
        assert f"{scene}: the render needs about 3." in err and "over the memory budget of 2.0 GiB" in err
    assert time.perf_counter() - start < 3.0  # three refusals, none of them rendering
    assert not (tmp_path / "big.png").exists()
    assert main(["check", str(scene), "--max-memory", "lots"]) == 2


@pytest.mark.parametrize("mesh, key", [({"mesh": "uv-sphere", "segments": 2049}, "segments"),
                                       ({"mesh": "uv-sphere", "rings": 1025}, "rings"),
                                       ({"mesh": "plane", "divisions": 2049}, "divisions"),
                                       ({"mesh": "sphere", "subdivisions": 9}, "subdivisions"),
                                       ({"mesh": "teapot", "level": 65}, "level")])
def test_every_tessellation_parameter_has_a_maximum(mesh, key):
    with pytest.raises(SceneError, match=rf"objects\[0\]\.{key}"):
        rz.scene_from_dict({"objects": [mesh]})


def _limit_address_space(limit: int):
    def apply():
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return apply


def test_under_an_address_space_limit_the_default_budget_refuses_and_running_out_is_a_clean_error(tmp_path):
    scene = tmp_path / "big.toml"
    scene.write_text('[render]\nwidth = 8192\nheight = 8192\n[[objects]]\nmesh = "sphere"\n')
    limit = 3 << 30
    run = [sys.executable, "-m", "rasterizer", "render", str(scene), "-o", str(tmp_path / "big.png")]
    refused = subprocess.run(run, capture_output=True, text=True, timeout=120, preexec_fn=_limit_address_space(limit))
    assert refused.returncode == 65
    assert "over the memory budget" in refused.stderr and "address-space limit" in refused.stderr
    # Told to ignore the budget, the render runs out: one clean message, no traceback, no file.
    ran_out = subprocess.run(run + ["--max-memory", "unlimited"], capture_output=True, text=True, timeout=300,
                             preexec_fn=_limit_address_space(2 << 30))
    assert ran_out.returncode == 65, ran_out.stderr
    assert "ran out of memory while rendering" in ran_out.stderr
    assert "Traceback" not in ran_out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.toml"]
