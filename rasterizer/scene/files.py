"""Which files a scene may read, and how much of them.

Scene files, meshes and material libraries come from students, exporters and
the internet, so every file a scene names passes one gate before a byte of
it is read (`checked_input`):

- **Inside the scene's tree.** A mesh or MTL path resolves relative to the
  file that names it and, symlinks resolved, must lie inside the scene's
  directory (the scene file's folder; for a scene dict, its `base_dir` or
  else the current directory). `mtllib ../../../../etc/passwd` or
  `file = "/proc/self/environ"` is a `SceneError` naming the path, never
  quoting its content. `--allow-outside` (`allow_outside=True`) lifts this
  for scenes one trusts.
- **A regular file under a size limit**, checked with `os.stat` before it is
  opened: a device (`/dev/zero`) or a FIFO is refused at once instead of
  read without end or waited on forever; a file over the limit for its kind
  (`MAX_BYTES`) is refused before it fills the memory.
- **Short, escaped quotes.** Messages that show a bad line or token quote at
  most `QUOTE_CHARS` characters of it, escaped (`excerpt`, from
  `rasterizer.quoting`, which the scene's key paths and the `-D` overrides
  use too).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Iterator

from rasterizer.quoting import QUOTE_CHARS, excerpt
from rasterizer.scene.errors import SceneError

#: The largest file of each kind a scene may read (bytes).
MAX_BYTES = {
    "scene": 64 << 20,
    "OBJ": 2 << 30,
    "MTL": 16 << 20,
    "texture": 256 << 20,
}


class InputRefused(SceneError):
    """A file the gate refuses; `reason` says why without naming the file
    (for messages that name it their own way, with a key path)."""

    def __init__(self, shown: str, reason: str):
        super().__init__(f"{shown}: {reason}")
        self.reason = reason


def tree_root(base_dir: Path | None) -> Path:
    """The directory a scene's files must lie in: its `base_dir`, else the current directory."""
    return Path(base_dir) if base_dir is not None else Path.cwd()


def _mib(n: int) -> str:
    return f"{n / (1 << 20):.1f} MiB"


def _unreadable(shown: str, exc: OSError) -> InputRefused:
    reason = "permission denied" if isinstance(exc, PermissionError) else exc.strerror or str(exc)
    return InputRefused(shown, f"cannot read: {reason}")


def checked_input(path: Path, kind: str, *, root: Path | None = None, allow_outside: bool = True,
                  shown: str | None = None) -> Path:
    """`path`, resolved, once it may be read as a `kind` file ("scene", "OBJ",
    "MTL"): inside `root` unless `allow_outside`, a regular file, at most
    MAX_BYTES[kind]. Raises FileNotFoundError for a missing file (the CLI's
    exit 66) and SceneError otherwise; `shown` is how messages name it
    (default: `path` as given)."""
    shown = str(path) if shown is None else shown
    try:
        resolved = Path(path).resolve()
    except (OSError, RuntimeError, ValueError) as exc:  # a symlink loop, an embedded NUL
        raise InputRefused(shown, f"cannot resolve this {kind} path: {exc}") from None
    if not allow_outside and root is not None:
        inside = Path(root).resolve()
        if not resolved.is_relative_to(inside):
            raise InputRefused(shown, f"this {kind} file lies outside the scene's directory {str(inside)!r} "
                                      f"(it resolves to {str(resolved)!r}); a scene reads only its own tree "
                                      "(--allow-outside, or allow_outside=True, lifts this)")
    try:
        st = os.stat(resolved)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise _unreadable(shown, exc) from None
    article = "an" if kind[0] in "AEIMO" else "a"
    if stat.S_ISDIR(st.st_mode):
        raise InputRefused(shown, f"is a directory, not {article} {kind} file")
    if not stat.S_ISREG(st.st_mode):
        what = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode)
                or stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise InputRefused(shown, f"is {what}, not a regular {kind} file")
    limit = MAX_BYTES[kind]
    if st.st_size > limit:
        raise InputRefused(shown, f"{_mib(st.st_size)}, over the {_mib(limit)} limit for {kind} files")
    return resolved


def read_input(path: Path, kind: str, **kw) -> bytes:
    """The bytes of a file that passed `checked_input` (no more than its limit,
    even if it grows while being read)."""
    resolved = checked_input(path, kind, **kw)
    shown = kw.get("shown") or str(path)
    limit = MAX_BYTES[kind]
    try:
        with open(resolved, "rb") as f:
            data = f.read(limit + 1)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise _unreadable(shown, exc) from None
    if len(data) > limit:
        raise InputRefused(shown, f"over the {_mib(limit)} limit for {kind} files")
    return data


def read_blocks(path: Path, kind: str, block: int = 1 << 20, **kw) -> Iterator[bytes]:
    """The bytes of a file that passed `checked_input`, `block` bytes at a
    time, for readers that must not hold a whole file (OBJ, MTL). Checks
    and opens the file before returning, so FileNotFoundError and refusals
    are raised here; stops with InputRefused past the size limit, even if
    the file grows while being read."""
    resolved = checked_input(path, kind, **kw)
    shown = kw.get("shown") or str(path)
    try:
        f = open(resolved, "rb")
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise _unreadable(shown, exc) from None
    return _blocks(f, shown, kind, block)


def _blocks(f, shown: str, kind: str, block: int) -> Iterator[bytes]:
    limit = MAX_BYTES[kind]
    total = 0
    with f:
        while True:
            try:
                data = f.read(block)
            except OSError as exc:
                raise _unreadable(shown, exc) from None
            if not data:
                return
            total += len(data)
            if total > limit:
                raise InputRefused(shown, f"over the {_mib(limit)} limit for {kind} files")
            yield data


__all__ = ["InputRefused", "MAX_BYTES", "QUOTE_CHARS", "checked_input", "excerpt", "read_blocks", "read_input",
           "tree_root"]
