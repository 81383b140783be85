"""Advisory locks on files, between processes that share a Numba cache.

The background compiler holds one per cache (`background_compile`), and
`warmup.warm_all(lock_dir=...)` one per step, so that processes warming the
same cache at once split the steps instead of compiling each of them twice.
"""

from __future__ import annotations

from pathlib import Path


def exclusive(path: Path, wait: bool = False):
    """An open file holding an exclusive lock on `path`, or None if another
    process holds it (with `wait`, once it lets go). Closing the file lets go."""
    import fcntl

    handle = open(path, "a+")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX if wait else fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return None
    return handle


__all__ = ["exclusive"]
