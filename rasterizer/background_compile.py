"""Compile a scene's Numba kernels in a background process, for the runs after a first run.

A first `rasterizer render` on a machine whose Numba cache does not hold
the kernels it needs renders with the NumPy path (`pipeline.render`,
first_run="numpy": the same pixels in a second or two, where compiling
would take tens of seconds) and calls `start`, which hands the scene to a
detached child process. The child renders it once with the Numba backend,
at low priority, which compiles exactly the kernels that scene needs and
leaves them in Numba's on-disk cache; the next run loads them in well
under a second. Nothing the child does is seen by the user except the
cache: its output is thrown away, its errors go to a log file.

One child at a time per Numba cache (a lock file; a second first run
while one compiles does not start another: it renders with NumPy again).
RASTERIZER_BACKGROUND_COMPILE=0 turns it off (the first run then only says
how to compile: `rasterizer warmup`). docs/performance.md, "First run".

The command line's own compiles (`render --first-run compile`, `warmup`)
run in such a child too, in the foreground: `run` waits for it, passing its
progress on. So the command's own process never runs Numba's compiler: a
signal while kernels compile stops the child (SIGKILL; the cache keeps what
it finished, Numba writes each entry whole) and the command exits at once
with its message, where a compile inside the process could end in SIGSEGV
when the interpreter exited beside LLVM (issue 20; docs/reliability.md).
"""

from __future__ import annotations

import contextlib
import copyreg
import hashlib
import json
import os
import pickle
import subprocess
import sys
import tempfile
import threading
import types
from pathlib import Path

from rasterizer.file_locks import exclusive

#: Environment variable that turns the background compile off ("0").
ENV_SWITCH = "RASTERIZER_BACKGROUND_COMPILE"

# A validated scene keeps its tables read-only (mapping proxies), which
# pickle does not know; the child gets them back as proxies of a copy.
def _proxy(table: dict) -> types.MappingProxyType:
    return types.MappingProxyType(table)


copyreg.pickle(types.MappingProxyType, lambda proxy: (_proxy, (dict(proxy),)))


def enabled() -> bool:
    return os.environ.get(ENV_SWITCH, "1").strip() != "0"


def state_dir() -> Path:
    """Where the lock, the log and the job files live: beside the Numba cache
    they are about (NUMBA_CACHE_DIR if set, else the package's __pycache__,
    where Numba caches), so they go where the cache goes; the temporary
    directory only where that cannot be written."""
    where = os.environ.get("NUMBA_CACHE_DIR")
    folder = Path(where) if where else Path(__file__).resolve().parent / "__pycache__"
    # A folder that cannot be made or written: the temporary directory below.
    with contextlib.suppress(OSError):
        folder.mkdir(parents=True, exist_ok=True)
        if os.access(folder, os.W_OK):
            return folder
    key = hashlib.sha256(str(folder).encode()).hexdigest()[:16]
    uid = os.getuid() if hasattr(os, "getuid") else 0
    fallback = Path(tempfile.gettempdir()) / f"rasterizer-compile-{uid}-{key}"
    fallback.mkdir(mode=0o700, exist_ok=True)
    return fallback


def lock_path() -> Path:
    return state_dir() / "rasterizer-compile.lock"


def log_path() -> Path:
    return lock_path().with_suffix(".log")


def busy() -> bool:
    """Whether a background compile for this cache is running now."""
    handle = exclusive(lock_path())
    if handle is None:
        return True
    handle.close()
    return False


def _child_argv(job_path: str, *flags: str) -> list[str]:
    """The child's command: this interpreter, importing this same `rasterizer`
    (`python -m` would put the working directory first on the path, so a
    checkout there would shadow the installed package whose cache the next
    run reads)."""
    package_parent = str(Path(__file__).resolve().parents[1])
    code = (f"import sys; sys.path.insert(0, {package_parent!r}); "
            "from rasterizer.background_compile import main; sys.exit(main())")
    return [sys.executable, "-c", code, job_path, *flags]


def _write_job(spec: dict) -> str:
    fd, path = tempfile.mkstemp(prefix="rasterizer-compile-job-", suffix=".pickle", dir=lock_path().parent)
    with os.fdopen(fd, "wb") as f:
        pickle.dump(spec, f, protocol=pickle.HIGHEST_PROTOCOL)
    return path


def start(scene, aovs=(), prune: bool = True) -> str:
    """Start compiling `scene`'s kernels in a detached child; returns what
    the command line says about it ("started", "busy" or "off")."""
    if not enabled():
        return "off"
    if busy():
        return "busy"
    path = _write_job(scene_job(scene, aovs, prune))
    log = open(log_path(), "ab")
    try:
        subprocess.Popen(_child_argv(path),
                         stdin=subprocess.DEVNULL, stdout=log, stderr=log, close_fds=True, start_new_session=True)
    except OSError:
        os.unlink(path)
        return "off"
    finally:
        log.close()
    return "started"


def scene_job(scene, aovs=(), prune: bool = True) -> dict:
    """The job that compiles a scene's kernels (`start`, `run`)."""
    return {"kind": "scene", "scene": scene, "aovs": tuple(aovs), "prune": bool(prune)}


#: The foreground children running now (`run`), for `stop_running`.
_running: list = []
_stopped = [False]
#: Held while `run` registers a job and its child, and by `stop_running`
#: (re-entrant: a signal handler may run on the thread that holds it).
_guard = threading.RLock()


class Stopped(Exception):
    """`run`'s child was stopped by `stop_running` (the command was interrupted)."""


def run(spec: dict, progress=None) -> int:
    """Compile in a child and wait for it: `spec` is `scene_job(...)` or
    {"kind": "all"} (every kernel, `warmup.warm_all`). `progress(name,
    done, total)` gets the child's progress. Returns the child's exit code
    (0: the kernels are in the cache)."""
    # Under the guard, `stop_running` finds either no job file yet (and this
    # call then raises) or the job file and its child registered: a signal
    # between writing the file and starting the child left the file behind.
    with _guard:
        if _stopped[0]:
            raise Stopped()
        path = _write_job(spec)
        try:
            # Its own session: a Ctrl-C at the terminal reaches the command, which stops the child itself.
            child = subprocess.Popen(_child_argv(path, "--wait"),
                                     stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     close_fds=True, start_new_session=True, text=True)
        except OSError:
            os.unlink(path)
            return -1
        _running.append((child, path))
    try:
        if _stopped[0]:  # stopped between the check above and now: `stop_running` may have missed it
            child.kill()
        for line in child.stdout:
            message = json.loads(line) if line.startswith("{") else {}
            if progress is not None and "progress" in message:
                progress(*message["progress"])
        code = child.wait()
        if _stopped[0]:
            raise Stopped()
        return code
    finally:
        _running.remove((child, path))
        Path(path).unlink(missing_ok=True)


def stop_running() -> None:
    """SIGKILL the foreground children (the command was interrupted); called
    from the main thread while the waiting thread still blocks on them,
    which then raises `Stopped` instead of going on."""
    with _guard:
        _stopped[0] = True
        for child, job in list(_running):
            with contextlib.suppress(OSError):  # it has exited already
                child.kill()
            # The command may exit before the waiting thread's cleanup runs, and
            # a child killed before it read its job leaves the file: no temporary file may stay.
            Path(job).unlink(missing_ok=True)


def _say_progress(name: str, done: int, total: int) -> None:
    print(json.dumps({"progress": [name, done, total]}), flush=True)


def compile_job(job_path: str, wait: bool = False) -> int:
    """The child: take the lock (in the background: or give up if another
    child holds it; in the foreground: wait for it), load the pickled job
    (and delete it) and compile: render a scene once with the Numba backend,
    or warm every kernel."""
    job = Path(job_path)
    lock = exclusive(lock_path(), wait=wait)
    if lock is None:  # another child got there first; it compiles the same kernels or others, later runs retry
        job.unlink(missing_ok=True)
        return 0
    try:
        with open(job, "rb") as f:
            spec = pickle.load(f)
        job.unlink(missing_ok=True)
        if not wait and hasattr(os, "nice"):
            os.nice(10)
        from rasterizer import warmup

        if spec["kind"] == "all":
            seconds = warmup.warm_all(_say_progress)
        else:
            import dataclasses

            from rasterizer.pipeline import render

            scene = spec["scene"]
            scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, backend="numba"))
            result = render(scene, aovs=spec["aovs"], prune=spec["prune"], first_run="compile")
            seconds = result.stats["time"].get("compile", 0.0) + warmup.warm_encode()
        print(json.dumps({"compiled": seconds}), flush=True)
        return 0
    finally:
        job.unlink(missing_ok=True)
        lock.close()


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    return compile_job(argv[0], wait="--wait" in argv[1:])


if __name__ == "__main__":
    sys.exit(main())
