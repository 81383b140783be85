"""`rasterizer warmup` loads every kernel set; the first-run notice fires only on a slow load."""

from __future__ import annotations

import time

from rasterizer import cli, warmup
from rasterizer.passes.registry import VISIBILITY_PASSES
from rasterizer.scene.schema import SHADING_MODES, SHADING_PRECISIONS


def test_every_plan_covers_each_rasterizing_pass_mode_and_precision():
    plans = warmup.every_plan()
    assert len(plans) == len(set(plans))
    for method, chosen in VISIBILITY_PASSES.items():
        for mode in SHADING_MODES:
            for precision in SHADING_PRECISIONS:
                has_kernels = bool(chosen.kernels(mode, 0, False, precision))
                assert ((method, mode, False, precision) in plans) == has_kernels
    assert {p[0] for p in plans} == {m for m, c in VISIBILITY_PASSES.items() if c.kernels("phong", 0, False, "float64")}


def test_warmup_command_warms_every_plan_the_front_end_and_the_encode(monkeypatch):
    calls = []
    monkeypatch.setattr(warmup, "warm_front_end", lambda: calls.append("front end") or 0.0)
    monkeypatch.setattr(warmup, "warm_encode", lambda: calls.append("encode") or 0.0)
    monkeypatch.setattr(warmup, "warm_up", lambda m, s, v, fused, precision: calls.append((m, s, fused, precision)))
    assert cli.main(["warmup", "-q"]) == cli.EX_OK
    assert calls[0] == "front end" and calls[-1] == "encode"
    assert calls[1:-1] == warmup.every_plan()


def test_compile_notice_fires_once_on_a_slow_load_and_never_on_a_fast_one():
    said = []
    with warmup.compile_notice(lambda: said.append(1), after_s=0.05):
        with warmup._loading():
            pass  # a cache load
        time.sleep(0.15)
        assert said == []
        with warmup._loading():
            time.sleep(0.3)  # a compile
        with warmup._loading():
            time.sleep(0.3)
    assert said == [1]
    with warmup._loading():  # outside the block: no notice at all
        time.sleep(0.1)
    assert said == [1]
