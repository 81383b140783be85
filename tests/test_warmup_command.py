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
    # The command compiles in a child process (`background_compile.run`); here the
    # child's job runs in this process, so the stand-ins above see its calls.
    from rasterizer import background_compile

    jobs = []

    def run_here(spec, progress=None):
        jobs.append(spec)
        warmup.warm_all(progress)
        return 0

    monkeypatch.setattr(background_compile, "run", run_here)
    assert cli.main(["warmup", "-q"]) == cli.EX_OK
    assert jobs == [{"kind": "all"}]
    assert calls[0] == "front end" and calls[-1] == "encode"
    assert calls[1:-1] == warmup.every_plan()


def test_warm_all_with_a_lock_dir_passes_over_a_step_another_process_holds_and_loads_it_last(monkeypatch,
                                                                                             tmp_path):
    """The test session's workers share `warm_all`'s steps: a step whose lock
    another process holds is not compiled beside it, but taken once that
    process lets go, after every free step."""
    import threading

    from rasterizer.file_locks import exclusive

    calls = []
    monkeypatch.setattr(warmup, "warm_front_end", lambda: calls.append("front end") or 0.0)
    monkeypatch.setattr(warmup, "warm_encode", lambda: calls.append("encode") or 0.0)
    monkeypatch.setattr(warmup, "warm_up", lambda m, s, v, fused, precision: calls.append((m, s, fused, precision)))
    from rasterizer.passes.base import Kernel

    shared = [Kernel(name, lambda name=name: calls.append(name)) for name in ("a fill", "a resolve")]
    monkeypatch.setattr(warmup, "shared_kernels", lambda: shared)
    plans = warmup.every_plan()
    # The first plan's step (after the front end and the shared kernels), as another worker would.
    held = exclusive(tmp_path / f"rasterizer-warm-step-{1 + len(shared)}.lock")
    assert held is not None
    worker = threading.Thread(target=warmup.warm_all, kwargs={"lock_dir": tmp_path})
    worker.start()
    deadline = time.monotonic() + 30
    while len(calls) < len(plans) + 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.05)
    assert calls == ["front end", "a fill", "a resolve", *plans[1:], "encode"]  # all but the held step, which waits
    assert worker.is_alive()
    held.close()
    worker.join(30)
    assert not worker.is_alive()
    assert calls == ["front end", "a fill", "a resolve", *plans[1:], "encode", plans[0]]


def test_the_warmup_child_warms_every_kernel_and_says_its_progress(monkeypatch, tmp_path, capsys):
    import pickle

    from rasterizer import background_compile

    monkeypatch.setattr(background_compile, "lock_path", lambda: tmp_path / "compile.lock")
    steps = []

    def warm_all(progress=None):
        for i, name in enumerate(("front end", "zbuffer phong", "done")):
            progress(name, i, 2)
            steps.append(name)
        return 1.5

    monkeypatch.setattr(warmup, "warm_all", warm_all)
    job = tmp_path / "job.pickle"
    job.write_bytes(pickle.dumps({"kind": "all"}))
    assert background_compile.compile_job(str(job), wait=True) == 0
    assert steps == ["front end", "zbuffer phong", "done"] and not job.exists()
    lines = capsys.readouterr().out.splitlines()
    assert lines == ['{"progress": ["front end", 0, 2]}', '{"progress": ["zbuffer phong", 1, 2]}',
                     '{"progress": ["done", 2, 2]}', '{"compiled": 1.5}']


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


def test_the_shared_steps_are_the_visibility_kernels_every_shading_mode_runs():
    """`warm_all` compiles the fills and resolves first, as steps of their own
    (`warmup.shared_kernels`): each is run by several shading modes or
    precisions, and no shading kernel (one per mode and precision) is among them."""
    from rasterizer.passes.registry import VISIBILITY_PASSES
    from rasterizer.shading.variants import ALL, CUTOUT, TEXTURE

    shared = warmup.shared_kernels()
    names = [k.name for k in shared]
    assert len(names) == len(set(names)), names
    assert not [n for n in names if "shading" in n], names
    for needed in ("z-buffer fill and resolve", "scanline ET/AET walk", "A-buffer fill with cut-outs and compositing"):
        assert needed in names, names
    for kernel in shared:
        users = {(mode, precision) for method, mode, fused, precision in warmup.every_plan()
                 for k in VISIBILITY_PASSES[method].kernels(mode, ALL | TEXTURE | CUTOUT, fused, precision)
                 if warmup._kernel_key(k) == warmup._kernel_key(kernel)}
        assert len(users) > 1, (kernel.name, users)
