"""Interruptions and failed writes lose nothing (issue 20, item 4).

The outputs of one render (image, AOVs, stats sidecar) are committed
together or not at all; SIGINT, SIGTERM and SIGHUP leave the previous files
intact and no temporary file, exit 128 + the signal number with one line,
and are answered at once even while a kernel runs; an output that cannot be
written fails before the render starts.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from rasterizer import interrupts
from rasterizer.image.write import OutputError, commit_together
from rasterizer.result import Result

ROOT = Path(__file__).resolve().parents[1]


def _files(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def _result(value: float) -> Result:
    rgb = np.full((4, 5, 3), value)
    depth = np.full((4, 5), 0.5)
    face = np.zeros((4, 5), dtype=np.int64)
    return Result(rgb=rgb, depth=depth, face=face)


def test_a_failing_writer_leaves_every_target_as_it_was(tmp_path):
    _result(0.2).save(tmp_path / "out.png", aovs="depth,face")
    before = _files(tmp_path)

    def broken(f):
        f.write(b"half")
        raise OSError(28, "No space left on device")

    items = _result(0.8).writers(tmp_path / "out.png", "depth,face")
    items.insert(1, (tmp_path / "out.extra.png", broken))
    with pytest.raises(OutputError, match="No space left on device"):
        commit_together(items)
    assert _files(tmp_path) == before  # no target changed, no temporary file left


def test_a_rename_failing_half_way_puts_back_what_the_earlier_renames_replaced(tmp_path, monkeypatch):
    _result(0.2).save(tmp_path / "out.png", aovs="depth")
    before = _files(tmp_path)
    real_replace = os.replace
    calls = []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 2:  # the second target's rename fails
            raise PermissionError(13, "Permission denied")
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OutputError, match="permission denied"):
        _result(0.8).save(tmp_path / "out.png", aovs="depth,face")
    monkeypatch.setattr(os, "replace", real_replace)
    assert _files(tmp_path) == before
    assert len(calls) >= 3  # the failed rename, then the first one undone


def test_new_files_of_a_failed_commit_are_removed(tmp_path, monkeypatch):
    real_replace = os.replace
    calls = []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 3:
            raise OSError(5, "Input/output error")
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OutputError):
        _result(0.8).save(tmp_path / "out.png", aovs="depth,face")
    monkeypatch.setattr(os, "replace", real_replace)
    assert _files(tmp_path) == {}


def test_a_signal_inside_the_commit_is_held_until_every_file_is_in_place(tmp_path):
    # A writer cannot be interrupted mid-commit: the signal raised by the
    # second rename's moment is delivered after the last one.
    real_replace = os.replace
    seen = []

    def replace(src, dst):
        if not seen:
            signal.raise_signal(signal.SIGINT)
        seen.append(dst)
        return real_replace(src, dst)

    with interrupts.handling():
        os_replace, os.replace = os.replace, replace
        try:
            with pytest.raises(interrupts.Interrupted) as info:
                _result(0.8).save(tmp_path / "out.png", aovs="depth,face")
        finally:
            os.replace = os_replace
    assert info.value.signum == signal.SIGINT and info.value.exit_code == 130
    assert info.value.after_section
    assert sorted(_files(tmp_path)) == ["out.depth.png", "out.face.png", "out.png"]


def test_a_signal_while_writing_leaves_the_old_files_and_no_temporary(tmp_path):
    _result(0.2).save(tmp_path / "out.png")
    before = _files(tmp_path)

    def writer(f):
        f.write(b"partial")
        signal.raise_signal(signal.SIGTERM)
        f.write(b"never")

    with interrupts.handling():
        with pytest.raises(interrupts.Interrupted) as info:
            commit_together([(tmp_path / "out.png", writer)])
    assert info.value.exit_code == 143 and not info.value.after_section
    assert _files(tmp_path) == before


def _slow_scene() -> str:
    """A scene that spends seconds inside single kernel calls: 500 overlapping
    translucent planes through the A-buffer (its fill, then its shading)."""
    parts = ['[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\n',
             '[render]\nwidth = 500\nheight = 500\nvisibility = "abuffer"\nlayers = 24\ncoverage = 4\n',
             '[materials.glass]\ncolor = [0.5, 0.7, 0.9]\nopacity = 0.05\n',
             '[[lights]]\ntype = "point"\nposition = [3, 4, 5]\n']
    for i in range(500):
        parts.append(f'[[objects]]\nmesh = "plane"\nsize = 4\nmaterial = "glass"\n'
                     f'transform = {{ rotate = [90, 0, {i * 0.2}], translate = [0, 0, {-i * 0.006}] }}\n')
    return "\n".join(parts)


_SLOW_SCENE = _slow_scene()


def _compiled(tmp_path: Path, extra=()) -> None:
    """Compile (or load) the slow scene's kernels first, on a tiny image.

    These tests signal a render whose kernels are compiled, inside its long
    kernels (the cold-compile cases are below)."""
    scene = tmp_path / "warm.toml"
    scene.write_text(_SLOW_SCENE.replace("width = 500\nheight = 500", "width = 8\nheight = 8"))
    subprocess.run([sys.executable, "-m", "rasterizer", "render", str(scene), "-o", str(tmp_path / "warm.png"),
                    "-q", "--first-run", "compile", *extra], cwd=tmp_path, check=True, timeout=600)
    scene.unlink()
    (tmp_path / "warm.png").unlink()
    for aov in tmp_path.glob("warm.*.png"):
        aov.unlink()


def _start_render(tmp_path: Path, extra=()) -> subprocess.Popen:
    _compiled(tmp_path, extra)
    scene = tmp_path / "slow.toml"
    scene.write_text(_SLOW_SCENE)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "rasterizer", "render", str(scene), "-o", str(tmp_path / "out.png"), *extra],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_during_a_long_render_is_answered_at_once_and_changes_nothing(tmp_path, signum):
    (tmp_path / "out.png").write_bytes(b"the previous image")
    (tmp_path / "out.depth.png").write_bytes(b"its depth")
    before = _files(tmp_path)
    proc = _start_render(tmp_path, ["--aov", "depth"])
    # Long enough to be inside the render's kernels (loading and the first
    # stages take well under this once compiled; compiling, longer).
    time.sleep(3.0)
    assert proc.poll() is None, proc.communicate()
    sent = time.monotonic()
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    answered = time.monotonic() - sent
    assert proc.returncode == 128 + signum
    name = signal.Signals(signum).name
    assert err.strip().splitlines()[-1] == f"rasterizer: interrupted by {name}; no output was written"
    print(f"answered {name} in {answered:.3f} s")
    assert answered < 1.0, f"took {answered:.2f} s to answer {name}"
    after = _files(tmp_path)
    del after["slow.toml"]
    assert after == before


def _compiling(tmp_path: Path) -> bool:
    """The render said it is compiling (its kernels are not in the cache)."""
    return "compiling kernels" in (tmp_path / "stderr.txt").read_text()


def _cached_one(tmp_path: Path) -> bool:
    """The first kernel is compiled and cached: the compiler is at work on the next ones."""
    return any((tmp_path / "numba-cache").rglob("*.nbi"))


def _compiler_gone(tmp_path: Path) -> bool:
    """The compile child (`background_compile.run`) of the cache under tmp_path has let go of its lock."""
    from rasterizer import background_compile

    old = os.environ.get("NUMBA_CACHE_DIR")
    os.environ["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")
    try:
        deadline = time.monotonic() + 5
        while background_compile.busy():
            if time.monotonic() > deadline:
                return False
            time.sleep(0.05)
        return True
    finally:
        if old is None:
            del os.environ["NUMBA_CACHE_DIR"]
        else:
            os.environ["NUMBA_CACHE_DIR"] = old


def _signal_mid_compile(tmp_path: Path, argv: list[str], signum: int, after_ready_s: float, ready=_compiling):
    """Run `rasterizer ARGV` on an empty Numba cache of its own, wait until
    `ready(tmp_path)`, then `after_ready_s` more, and send `signum`. Returns
    (exit code, stderr lines, seconds from the signal to the exit)."""
    err_path = tmp_path / "stderr.txt"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache"), "PYTHONFAULTHANDLER": "1"}
    with open(err_path, "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "rasterizer", *argv], cwd=tmp_path, env=env,
                                stdout=subprocess.DEVNULL, stderr=err)
        try:
            deadline = time.monotonic() + 120
            while not ready(tmp_path):
                assert proc.poll() is None, err_path.read_text()
                assert time.monotonic() < deadline, "not compiling after 120 s"
                time.sleep(0.05)
            time.sleep(after_ready_s)
            assert proc.poll() is None, err_path.read_text()
            sent = time.monotonic()
            proc.send_signal(signum)
            proc.wait(timeout=60)
            answered = time.monotonic() - sent
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return proc.returncode, err_path.read_text().strip().splitlines(), answered


@pytest.mark.parametrize("signum, after_notice_s", [(signal.SIGINT, 0.0), (signal.SIGTERM, 1.5),
                                                    (signal.SIGHUP, 4.0)])
def test_a_signal_while_kernels_compile_on_a_cold_cache_exits_cleanly(tmp_path, signum, after_notice_s):
    """A signal while the kernels compile (an empty cache, --first-run compile)
    ends the process with the signal's code and its one line, and stops the
    compile (it runs in a child process, `background_compile.run`, so the
    command never has LLVM inside it: issue 20 saw SIGSEGV and SIGABRT when it did)."""
    scene = tmp_path / "slow.toml"
    scene.write_text(_SLOW_SCENE)
    (tmp_path / "out.png").write_bytes(b"the previous image")
    code, lines, answered = _signal_mid_compile(
        tmp_path, ["render", "slow.toml", "-o", "out.png", "--first-run", "compile"], signum, after_notice_s)
    name = signal.Signals(signum).name
    assert code == 128 + signum, lines
    assert lines[-1] == f"rasterizer: interrupted by {name}; no output was written"
    assert answered < 1.0, f"took {answered:.2f} s to answer {name}"
    assert (tmp_path / "out.png").read_bytes() == b"the previous image"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["numba-cache", "out.png", "slow.toml", "stderr.txt"]
    assert _compiler_gone(tmp_path)
    assert not list((tmp_path / "numba-cache").glob("rasterizer-compile-job-*"))  # the child's job file


def test_sigterm_while_warmup_compiles_exits_at_once(tmp_path):
    code, lines, answered = _signal_mid_compile(tmp_path, ["warmup"], signal.SIGTERM, 0.5, ready=_cached_one)
    assert code == 143, lines
    assert lines[-1] == "rasterizer: interrupted by SIGTERM; the kernels compiled so far are cached"
    assert answered < 1.0, f"took {answered:.2f} s to answer SIGTERM"
    assert _compiler_gone(tmp_path)
    assert not list((tmp_path / "numba-cache").glob("rasterizer-compile-job-*"))


def test_an_unwritable_output_fails_before_the_render(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):  # running as root: permissions do not bind
            target_dir = tmp_path / "not-a-dir"
            target_dir.write_text("a file where a directory should be")
            out = target_dir / "out.png"
        else:
            out = locked / "out.png"
        scene = tmp_path / "slow.toml"
        scene.write_text(_SLOW_SCENE)
        # -X importtime lists every module the process imports.
        proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "rasterizer", "render", str(scene),
                               "-o", str(out)], capture_output=True, text=True, timeout=120)
    finally:
        locked.chmod(0o700)
    assert proc.returncode == 73, proc.stderr
    assert "cannot write" in proc.stderr
    imported = {line.rsplit("|", 1)[-1].strip() for line in proc.stderr.splitlines() if line.startswith("import time:")}
    assert "rasterizer.cli" in imported  # the import log is there
    assert "numba" not in imported and "rasterizer.pipeline" not in imported  # the render never started


def test_an_aov_that_cannot_be_written_fails_before_the_render(tmp_path):
    scene = tmp_path / "slow.toml"
    scene.write_text(_SLOW_SCENE)
    (tmp_path / "out.depth.png").mkdir()  # a directory where the depth AOV should go
    proc = subprocess.run([sys.executable, "-m", "rasterizer", "render", str(scene), "-o",
                           str(tmp_path / "out.png"), "--aov", "depth"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 73, proc.stderr
    assert "out.depth.png" in proc.stderr and "is a directory" in proc.stderr
    assert not (tmp_path / "out.png").exists()


def test_the_signal_helpers_restore_the_previous_handlers():
    before = {s: signal.getsignal(s) for s in interrupts.SIGNALS}
    with interrupts.handling():
        assert all(signal.getsignal(s) is not before[s] for s in interrupts.SIGNALS)
        with interrupts.deferred():
            pass
    assert {s: signal.getsignal(s) for s in interrupts.SIGNALS} == before


def test_a_held_sigint_reaches_the_default_handler_as_keyboard_interrupt():
    code = textwrap.dedent("""
        import signal
        from rasterizer import interrupts
        try:
            with interrupts.deferred():
                signal.raise_signal(signal.SIGINT)
                print("section finished", flush=True)
        except KeyboardInterrupt:
            print("then KeyboardInterrupt", flush=True)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert out.stdout.split("\n")[:2] == ["section finished", "then KeyboardInterrupt"], out.stderr[-2000:]



def test_a_held_sigterm_with_the_default_action_ends_the_process_as_the_section_ends():
    code = textwrap.dedent("""
        import signal
        from rasterizer import interrupts
        with interrupts.deferred():
            signal.raise_signal(signal.SIGTERM)
            print("section finished", flush=True)
        print("after the section", flush=True)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert out.returncode == -signal.SIGTERM, (out.returncode, out.stderr[-2000:])
    assert out.stdout.split("\n") == ["section finished", ""]


def test_sigterm_stops_a_sweep_and_its_workers_without_a_half_written_file(tmp_path):
    _compiled(tmp_path)
    scene = tmp_path / "slow.toml"
    scene.write_text(_SLOW_SCENE.replace("width = 500\nheight = 500", "width = 200\nheight = 200"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "rasterizer", "sweep", str(scene), "-D", "render.layers=20,21,22,23,24,25",
         "-o", str(tmp_path / "sw_{layers}.png"), "--workers", "2", "-q"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(6.0)  # past the first job (run alone, to compile once), into the pool's
    assert proc.poll() is None, proc.communicate()
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    answered = time.monotonic() - sent
    assert proc.returncode == 143
    assert err.strip().splitlines() == [
        "rasterizer: interrupted by SIGTERM; the jobs written before it stay, none is left half-written"]
    assert answered < 1.5
    written = _files(tmp_path)
    time.sleep(3.0)  # the pool's workers are gone: nothing more appears
    assert _files(tmp_path) == written
    assert all(name == "slow.toml" or (name.startswith("sw_") and name.endswith(".png")) for name in written)
    assert len(written) - 1 < 6


_FAKE_CALLBACK = '''
import os, signal, sys, time
from rasterizer import interrupts

def _raw_object_cache_notify():
    """Stands in for llvmlite's hook (same name, same package path): a signal
    taken here must not raise, since native code called it."""
    os.kill(os.getpid(), signal.SIGTERM)
    deadline = time.monotonic() + 0.2
    while time.monotonic() < deadline:  # the handler runs here, inside the "callback"
        time.sleep(0.001)
    print("callback returned", flush=True)
'''


def test_a_signal_inside_a_native_callback_is_sent_again_after_it_not_raised_in_it(monkeypatch):
    """Raised inside llvmlite's object-cache hook, Interrupted would be
    printed as "Exception ignored on calling ctypes callback function" and
    lost, and the compile would go on; the handler sends it again instead."""
    from rasterizer import interrupts

    resent = []
    monkeypatch.setattr(interrupts, "_resend_later", resent.append)
    frames = []
    ns: dict = {"frames": frames}
    exec(compile("import sys\ndef _raw_object_cache_notify():\n    frames.append(sys._getframe())\n",
                 "/site-packages/llvmlite/binding/executionengine.py", "exec"), ns)
    ns["_raw_object_cache_notify"]()
    assert interrupts._raise(signal.SIGTERM, frames[0]) is None
    assert resent == [signal.SIGTERM]
    with pytest.raises(interrupts.Interrupted):  # anywhere else it raises at once
        interrupts._raise(signal.SIGTERM, sys._getframe())
    assert resent == [signal.SIGTERM]


def test_a_signal_taken_inside_a_native_callback_interrupts_right_after_it(tmp_path):
    """With real signals: the stand-in hook runs to its end, then the resent
    SIGTERM raises Interrupted in the code that called it, within a moment."""
    script = tmp_path / "child.py"
    script.write_text(
        "import time\n"
        "from rasterizer import interrupts\n"
        "interrupts.install()\n"
        "ns = {}\n"
        f"exec(compile({_FAKE_CALLBACK!r}, '/site-packages/llvmlite/binding/executionengine.py', 'exec'), ns)\n"
        "hook = ns['_raw_object_cache_notify']  # compiled as if it were llvmlite's own code\n"
        "try:\n"
        "    hook()\n"
        "    returned = time.monotonic()\n"
        "    time.sleep(5)\n"
        "    print('not interrupted', flush=True)\n"
        "except interrupts.Interrupted as exc:\n"
        "    print(f'interrupted by {exc.name} after {time.monotonic() - returned:.3f} s', flush=True)\n")
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60,
                         cwd=Path(__file__).resolve().parents[1])
    lines = run.stdout.splitlines()
    assert run.returncode == 0, run.stderr
    assert "Exception ignored" not in run.stderr and "Traceback" not in run.stderr
    assert lines[0] == "callback returned"
    assert lines[1].startswith("interrupted by SIGTERM after ")
    assert float(lines[1].split()[-2]) < 1.0
