"""Portable float map (PFM): linear float32 images, written and read back.

The format (Paul Debevec's, as read by HDR tools and most image libraries):

    PF\\n            "PF" three channels (RGB), "Pf" one (greyscale)
    W H\\n           width and height in decimal
    -1.0\\n          scale; its sign is the byte order: negative = little-endian
    data            W * H * channels float32 samples, rows from the BOTTOM of
                    the image to the top, left to right, channels interleaved

We always write little-endian ("-1.0") and store the float32 values as they
are: no range mapping, no encoding, NaN and infinities kept, so a PFM holds
the same linear radiance as the `.npy` output. Row order is the one trap:
PFM's first row is the image's last (bottom) row, while ours (DESIGN
section 3) is the top one; `write_pfm` flips on the way out, `read_pfm` on
the way in, so a round trip is bit-exact in our orientation.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import BinaryIO

import numpy as np

_HEADER = re.compile(rb"\A(PF|Pf)\s+(\d+)\s+(\d+)\s+([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s")


class PFMError(ValueError):
    """The bytes are not a PFM file this module can read."""


def pfm_bytes(image) -> bytes:
    """(H, W, 3) or (H, W) array (top row first) -> PFM file bytes, float32 little-endian."""
    a = np.asarray(image)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if not (a.ndim == 2 or (a.ndim == 3 and a.shape[2] == 3)) or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"expected an (H, W, 3) or (H, W) image, got shape {a.shape}")
    h, w = a.shape[:2]
    magic = b"PF" if a.ndim == 3 else b"Pf"
    header = magic + b"\n" + f"{w} {h}\n-1.0\n".encode("ascii")
    # Bottom row first; '<f4' fixes the byte order whatever the machine's.
    data = np.ascontiguousarray(a[::-1], dtype="<f4").tobytes()
    return header + data


def write_pfm(fileobj: BinaryIO | str | Path, image) -> None:
    """Write `image` (see `pfm_bytes`) to a binary file object or a path."""
    data = pfm_bytes(image)
    if isinstance(fileobj, (str, Path)):
        Path(fileobj).write_bytes(data)
    else:
        fileobj.write(data)


def parse_pfm(data: bytes) -> np.ndarray:
    """PFM bytes -> float32 array, (H, W, 3) for "PF", (H, W) for "Pf", top row first.

    Either byte order is accepted (the scale's sign); the scale's magnitude
    is informational and not applied.
    """
    m = _HEADER.match(data)
    if m is None:
        raise PFMError("not a PFM file (expected 'PF' or 'Pf', width, height and scale)")
    magic, w, h, scale = m.group(1), int(m.group(2)), int(m.group(3)), float(m.group(4))
    if w < 1 or h < 1:
        raise PFMError(f"bad PFM size {w}x{h}")
    if scale == 0.0:
        raise PFMError("PFM scale must be nonzero (its sign gives the byte order)")
    channels = 3 if magic == b"PF" else 1
    body = data[m.end() :]
    expected = w * h * channels * 4
    if len(body) != expected:
        raise PFMError(f"PFM data holds {len(body)} bytes, expected {expected} for {w}x{h}x{channels} float32")
    dtype = "<f4" if scale < 0 else ">f4"
    a = np.frombuffer(body, dtype=dtype).astype(np.float32).reshape((h, w, 3) if channels == 3 else (h, w))
    return np.ascontiguousarray(a[::-1])


def read_pfm(path: str | Path) -> np.ndarray:
    """`parse_pfm` of a file."""
    return parse_pfm(Path(path).read_bytes())


__all__ = ["PFMError", "pfm_bytes", "write_pfm", "parse_pfm", "read_pfm"]
