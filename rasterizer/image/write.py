"""Write a rendered image to disk, atomically, in a format chosen by extension.

`.png` is the display image, run through the image pipeline of seed
000_6513f72eb49251f1.txt as the scene's output settings say (exposure, tone
curve, clamp or normalize per seed 003_86b2427b9f1716a8.txt, sRGB or gamma,
dither) and quantized to 8 bits per channel, or 16 with `bits = 16`. `.npy`
is the linear radiance itself as float32, and `.pfm` the same as a portable
float map (`rasterizer.image.pfm`), for tests, notebooks and HDR tools.
Text metadata (`metadata=`) goes into PNG tEXt/iTXt chunks; the float
formats have nowhere to put it and ignore it.

Every write goes to a temporary file in the target's own directory and is
then renamed over the target with `os.replace`, which is atomic on POSIX and
Windows when source and target share a file system. So a render that is
interrupted or fails while writing never leaves a truncated image behind and
never destroys a good image that was already there. `commit_together`
does the same for the several files of one render (the image, its AOVs,
a stats sidecar): all are renamed into place once all are complete, so a
failure or an interruption leaves either every new file or every old one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import BinaryIO, Callable, Mapping

import numpy as np

from rasterizer.image.encode import to_display
from rasterizer.image.quantize import to_uint8, to_uint16
from rasterizer.scene.schema import OutputSettings

SUPPORTED_EXTENSIONS = (".png", ".npy", ".pfm")


class OutputError(Exception):
    """The output file cannot be written: bad format, missing directory, permissions."""


def unsupported_format_message(path) -> str:
    shown = Path(path).suffix or "(no extension)"
    listed = ", ".join(SUPPORTED_EXTENSIONS[:-1]) + " or " + SUPPORTED_EXTENSIONS[-1]
    return f"unsupported output format '{shown}'; use {listed}"


def check_extension(path) -> str:
    """The lower-case extension of `path`; OutputError if it is not supported."""
    ext = Path(path).suffix.lower()
    if ext not in SUPPORTED_EXTENSIONS:
        raise OutputError(unsupported_format_message(path))
    return ext


def display_uint8(rgb_linear, output: OutputSettings) -> np.ndarray:
    """The (H, W, 3) uint8 pixels an 8-bit PNG of this radiance would hold.

    Without dither, tone curve or normalization, through the threshold
    table of `image.uint8_table` (the same bytes as the chain below, found
    from it)."""
    from rasterizer.image.uint8_table import display_bytes

    rgb = _check_image(rgb_linear)
    fast = display_bytes(rgb, output)
    if fast is not None:
        return fast
    return to_uint8(to_display(rgb, output), dither=output.dither, seed=output.dither_seed)


def display_uint16(rgb_linear, output: OutputSettings) -> np.ndarray:
    """The (H, W, 3) uint16 pixels a 16-bit PNG (`bits = 16`) of this radiance would hold."""
    return to_uint16(to_display(rgb_linear, output), dither=output.dither, seed=output.dither_seed)


def _check_image(rgb_linear) -> np.ndarray:
    rgb = np.asarray(rgb_linear)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.shape[0] < 1 or rgb.shape[1] < 1:
        raise ValueError(f"expected an (H, W, 3) image, got shape {rgb.shape}")
    return rgb


def _write_png(fileobj, rgb, output: OutputSettings, metadata: Mapping[str, str] | None) -> None:
    if output.bits == 16:
        # Pillow cannot write 16-bit RGB; our own encoder can.
        from rasterizer.image.png import encode_png

        fileobj.write(encode_png(display_uint16(rgb, output), {str(k): str(v) for k, v in (metadata or {}).items()}))
        return
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for key, value in (metadata or {}).items():
        # Pillow falls back to an iTXt chunk for text latin-1 cannot hold.
        info.add_text(str(key), str(value))
    img = Image.fromarray(np.ascontiguousarray(display_uint8(rgb, output)))
    img.save(fileobj, format="PNG", pnginfo=info)


def _write_npy(fileobj, rgb, output: OutputSettings, metadata) -> None:
    # Raw radiance, before any range mapping or encoding: the float output
    # exists precisely so nothing is lost to clipping.
    np.save(fileobj, np.ascontiguousarray(rgb, dtype=np.float32), allow_pickle=False)


def _write_pfm(fileobj, rgb, output: OutputSettings, metadata) -> None:
    # Like .npy: the raw linear radiance, as float32, bottom row first.
    from rasterizer.image.pfm import pfm_bytes

    fileobj.write(pfm_bytes(rgb))


_WRITERS = {".png": _write_png, ".npy": _write_npy, ".pfm": _write_pfm}


def _new_file_mode(target: Path) -> int:
    # mkstemp creates files 0600; a finished image should get the mode an
    # ordinary open() would have given it (or keep the one it replaces).
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _describe(exc: OSError, path: Path) -> str:
    parent = path.parent
    if isinstance(exc, FileNotFoundError) and not parent.is_dir():
        return f"cannot write '{path}': directory '{parent}' does not exist"
    if isinstance(exc, NotADirectoryError):
        return f"cannot write '{path}': '{parent}' is not a directory"
    if isinstance(exc, PermissionError):
        return f"cannot write '{path}': permission denied"
    if isinstance(exc, IsADirectoryError) or path.is_dir():
        return f"cannot write '{path}': it is a directory"
    reason = exc.strerror or str(exc)
    return f"cannot write '{path}': {reason}"


def image_writer(path, rgb_linear, output: OutputSettings | None = None,
                 metadata: Mapping[str, str] | None = None) -> tuple[Path, Callable[[BinaryIO], object]]:
    """(path, write) for `commit_together`: the image file `write_image` would write."""
    if output is None:
        output = OutputSettings()
    path = Path(path)
    writer = _WRITERS[check_extension(path)]
    rgb = _check_image(rgb_linear)
    return path, lambda f: writer(f, rgb, output, metadata)


def write_image(
    path,
    rgb_linear,
    output: OutputSettings | None = None,
    metadata: Mapping[str, str] | None = None,
) -> Path:
    """Write (H, W, 3) linear radiance to `path`; returns the path written.

    Raises OutputError for an unsupported extension or an unwritable path.
    """
    return atomic_write(*image_writer(path, rgb_linear, output, metadata))


def atomic_write(path, write: Callable[[BinaryIO], object]) -> Path:
    """Call `write(fileobj)` on a temporary file beside `path`, then rename it over `path`.

    The target is either the complete new file or untouched (and no
    temporary file is left behind), whatever happens in `write`. OSErrors
    become OutputError with a readable message.
    """
    return commit_together([(path, write)])[0]


def check_writable(path) -> None:
    """OutputError now, before any work, if `path` could not be written later:
    its directory is missing or not writable, or it is a directory. Probes
    by creating (and removing) a temporary file where the real one will go."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"cannot write '{path}': it is a directory")
    try:
        fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".probe")
    except OSError as exc:
        raise OutputError(_describe(exc, path)) from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(tmp_name)


def commit_together(items) -> list[Path]:
    """Write several files as one: every target ends up new, or every one as it was.

    `items` is a sequence of (path, write) pairs, `write(fileobj)` filling a
    file. Each is written to a temporary file beside its target and synced;
    only when all are complete are they renamed over their targets
    (`os.replace`, atomic per file), with signals held for that short step
    (`interrupts.deferred`). A failure while writing removes every temporary
    file and touches no target. A rename that fails half-way (rare: the
    files are already complete on the same file system) puts back what the
    earlier renames replaced, from hard links taken just before. No
    temporary file is left behind in any case. OSErrors become OutputError
    with a readable message naming the file.
    """
    from rasterizer import interrupts

    items = [(Path(p), w) for p, w in items]
    for path, _ in items:
        if path.is_dir():
            raise OutputError(f"cannot write '{path}': it is a directory")
    temps: list[str] = []
    # BaseException, not Exception: a Ctrl-C or SIGTERM mid-write must also
    # leave no temporary file behind.
    try:
        for path, write in items:
            temps.append(_write_temporary(path, write))
        with interrupts.deferred():
            _rename_all(items, temps)
    except BaseException:
        for tmp_name in temps:
            with contextlib.suppress(OSError):  # already renamed or gone: nothing to clean up
                os.unlink(tmp_name)
        raise
    return [path for path, _ in items]


def _write_temporary(path: Path, write) -> str:
    try:
        fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    except OSError as exc:
        raise OutputError(_describe(exc, path)) from None
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp_name, _new_file_mode(path))
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp_name)
        if isinstance(exc, OSError):
            raise OutputError(_describe(exc, path)) from exc
        raise
    return tmp_name


def _rename_all(items, temps) -> None:
    """Rename each finished temporary file over its target; on a failure,
    undo the renames already done."""
    done: list[tuple[Path, str | None, bool]] = []  # (target, link to what it replaced, existed before)
    current = items[0][0]
    try:
        for (path, _), tmp_name in zip(items, temps):
            current = path
            existed = path.exists()
            backup = _link_previous(path) if existed and len(items) > 1 else None
            try:
                os.replace(tmp_name, path)
            except BaseException:
                if backup is not None:
                    with contextlib.suppress(OSError):
                        os.unlink(backup)
                raise
            done.append((path, backup, existed))
    except BaseException as exc:
        for path, backup, existed in reversed(done):
            with contextlib.suppress(OSError):
                if backup is not None:
                    os.replace(backup, path)
                elif not existed:
                    os.unlink(path)
                # else: the old file could not be kept (no hard links); the new one stays whole.
        if isinstance(exc, OSError):
            raise OutputError(_describe(exc, current)) from exc
        raise
    for _, backup, _ in done:
        if backup is not None:
            with contextlib.suppress(OSError):
                os.unlink(backup)


def _link_previous(path: Path) -> str | None:
    """A hard link to the file at `path` (to restore it), or None if the file system has none."""
    backup = path.with_name(f".{path.name}.{os.getpid()}.previous")
    with contextlib.suppress(OSError):
        os.unlink(backup)
    try:
        os.link(path, backup)
    except OSError:
        return None  # no hard links here: that target cannot be restored, but is still replaced whole
    return str(backup)


__all__ = [
    "OutputError",
    "SUPPORTED_EXTENSIONS",
    "write_image",
    "image_writer",
    "atomic_write",
    "commit_together",
    "check_writable",
    "check_extension",
    "display_uint8",
    "display_uint16",
]
