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
"""

from __future__ import annotations

import copyreg
import hashlib
import json
import os
import pickle
import subprocess
import sys
import tempfile
import types
from pathlib import Path

#: Environment variable that turns the background compile off ("0").
ENV_SWITCH = "RASTERIZER_BACKGROUND_COMPILE"

# A validated scene keeps its tables read-only (mapping proxies), which
# pickle does not know; the child gets them back as proxies of a copy.
def _proxy(table: dict) -> types.MappingProxyType:
    return types.MappingProxyType(table)


copyreg.pickle(types.MappingProxyType, lambda proxy: (_proxy, (dict(proxy),)))


def enabled() -> bool:
    return os.environ.get(ENV_SWITCH, "1").strip() != "0"


def _cache_key() -> str:
    """What identifies one Numba cache: NUMBA_CACHE_DIR if set, else the
    package's own directory (Numba caches beside the sources)."""
    where = os.environ.get("NUMBA_CACHE_DIR") or str(Path(__file__).resolve().parent)
    return hashlib.sha256(where.encode()).hexdigest()[:16]


def lock_path() -> Path:
    uid = os.getuid() if hasattr(os, "getuid") else 0
    return Path(tempfile.gettempdir()) / f"rasterizer-compile-{uid}-{_cache_key()}.lock"


def log_path() -> Path:
    return lock_path().with_suffix(".log")


def _try_lock(path: Path):
    """An open file holding an exclusive lock on `path`, or None if another process holds it."""
    import fcntl

    handle = open(path, "a+")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return None
    return handle


def busy() -> bool:
    """Whether a background compile for this cache is running now."""
    handle = _try_lock(lock_path())
    if handle is None:
        return True
    handle.close()
    return False


def start(scene, aovs=(), prune: bool = True) -> str:
    """Start compiling `scene`'s kernels in a detached child; returns what
    the command line says about it ("started", "busy" or "off")."""
    if not enabled():
        return "off"
    if busy():
        return "busy"
    fd, path = tempfile.mkstemp(prefix="rasterizer-scene-", suffix=".pickle")
    with os.fdopen(fd, "wb") as f:
        pickle.dump({"scene": scene, "aovs": tuple(aovs), "prune": bool(prune)}, f, protocol=pickle.HIGHEST_PROTOCOL)
    log = open(log_path(), "ab")
    try:
        subprocess.Popen([sys.executable, "-m", "rasterizer.background_compile", path],
                         stdin=subprocess.DEVNULL, stdout=log, stderr=log, close_fds=True, start_new_session=True)
    except OSError:
        os.unlink(path)
        return "off"
    finally:
        log.close()
    return "started"


def compile_scene(job_path: str) -> int:
    """The child: take the lock, load the pickled job (and delete it),
    render it once with the Numba backend, compiling what is missing."""
    job = Path(job_path)
    lock = _try_lock(lock_path())
    if lock is None:  # another child got there first; it compiles the same kernels or others, later runs retry
        job.unlink(missing_ok=True)
        return 0
    try:
        with open(job, "rb") as f:
            spec = pickle.load(f)
        job.unlink(missing_ok=True)
        if hasattr(os, "nice"):
            os.nice(10)
        import dataclasses

        from rasterizer import warmup
        from rasterizer.pipeline import render

        scene = spec["scene"]
        scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, backend="numba"))
        result = render(scene, aovs=spec["aovs"], prune=spec["prune"], first_run="compile")
        warmup.warm_encode()
        print(json.dumps({"compiled": result.stats["time"].get("compile", 0.0)}), flush=True)
        return 0
    finally:
        job.unlink(missing_ok=True)
        lock.close()


if __name__ == "__main__":
    sys.exit(compile_scene(sys.argv[1]))
