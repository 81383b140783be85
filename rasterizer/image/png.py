"""A small PNG encoder and decoder, for what Pillow cannot do: 16-bit RGB.

Pillow writes 8-bit RGB and 16-bit greyscale PNGs but not 16-bit RGB ones
(and reads those back truncated to 8 bits), so 16-bit output (`bits = 16`)
and the 16-bit depth AOV go through `encode_png` here. `decode_png` reads
back any non-interlaced, non-palette PNG of 8 or 16 bits per channel
(greyscale, grey+alpha, RGB, RGBA; all five row filters), with its text
chunks; it exists for tests and round trips, not as a general image reader.

The format (PNG specification, ISO/IEC 15948): an 8-byte signature, then
chunks of (length, type, data, CRC-32 of type + data): IHDR, any tEXt/iTXt,
IDAT (the zlib stream of filtered rows, each row prefixed by its filter
type), IEND. Samples are big-endian.
"""

from __future__ import annotations

import struct
import zlib
from typing import Mapping

import numpy as np

SIGNATURE = b"\x89PNG\r\n\x1a\n"

#: colour type -> channels (0 grey, 2 RGB, 4 grey + alpha, 6 RGBA).
_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}
_COLOR_TYPE = {1: 0, 3: 2, 2: 4, 4: 6}


class PNGError(ValueError):
    """The bytes are not a PNG this module can read."""


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def _text_chunk(key: str, value: str) -> bytes:
    try:
        k = key.encode("latin-1")
    except UnicodeEncodeError:
        raise ValueError(f"PNG text keyword {key!r} must be latin-1") from None
    if not 1 <= len(k) <= 79 or b"\x00" in k:
        raise ValueError(f"PNG text keyword {key!r} must be 1 to 79 latin-1 characters without NUL")
    try:
        return _chunk(b"tEXt", k + b"\x00" + value.encode("latin-1"))
    except UnicodeEncodeError:
        # iTXt: keyword, NUL, compression flag 0, method 0, empty language
        # tag, NUL, empty translated keyword, NUL, UTF-8 text.
        return _chunk(b"iTXt", k + b"\x00\x00\x00\x00\x00" + value.encode("utf-8"))


def encode_png(pixels, text: Mapping[str, str] | None = None, compress_level: int = 6) -> bytes:
    """An (H, W) or (H, W, C) uint8 / uint16 array (C in 1..4) as PNG bytes.

    Every row uses the Sub filter (each byte minus the same byte of the pixel
    to its left), which suits smooth renders. `text` becomes tEXt chunks
    (iTXt when a value is not latin-1), placed before the image data.
    """
    a = np.asarray(pixels)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[2] not in _COLOR_TYPE or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"expected an (H, W) or (H, W, 1..4) image, got shape {np.asarray(pixels).shape}")
    if a.dtype == np.uint8:
        depth = 8
    elif a.dtype == np.uint16:
        depth = 16
    else:
        raise ValueError(f"expected uint8 or uint16 pixels, got {a.dtype}")
    h, w, c = a.shape
    raw = np.ascontiguousarray(a, dtype=">u2" if depth == 16 else np.uint8).view(np.uint8).reshape(h, -1)
    bpp = c * depth // 8
    filtered = raw.copy()
    filtered[:, bpp:] -= raw[:, :-bpp]  # uint8 arithmetic wraps modulo 256, as the filter requires
    rows = np.empty((h, 1 + raw.shape[1]), dtype=np.uint8)
    rows[:, 0] = 1  # filter type 1: Sub
    rows[:, 1:] = filtered
    ihdr = struct.pack(">IIBBBBB", w, h, depth, _COLOR_TYPE[c], 0, 0, 0)
    out = [SIGNATURE, _chunk(b"IHDR", ihdr)]
    for key, value in (text or {}).items():
        out.append(_text_chunk(str(key), str(value)))
    out.append(_chunk(b"IDAT", zlib.compress(rows.tobytes(), compress_level)))
    out.append(_chunk(b"IEND", b""))
    return b"".join(out)


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def _unfilter(data: bytes, h: int, stride: int, bpp: int) -> np.ndarray:
    if len(data) != h * (stride + 1):
        raise PNGError(f"image data holds {len(data)} bytes, expected {h * (stride + 1)}")
    rows = np.frombuffer(data, dtype=np.uint8).reshape(h, stride + 1)
    out = np.zeros((h, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.uint8)
    for y in range(h):
        kind, f = int(rows[y, 0]), rows[y, 1:]
        if kind == 0:
            cur = f.copy()
        elif kind == 1:
            cur = np.empty(stride, dtype=np.uint8)
            for j in range(bpp):  # the recurrence cur[i] = f[i] + cur[i - bpp] is a strided running sum
                cur[j::bpp] = (np.cumsum(f[j::bpp], dtype=np.int64) & 0xFF).astype(np.uint8)
        elif kind == 2:
            cur = f + prev
        elif kind in (3, 4):
            cur = np.zeros(stride, dtype=np.int64)
            fp, pp = f.astype(np.int64), prev.astype(np.int64)
            for i in range(stride):
                left = int(cur[i - bpp]) if i >= bpp else 0
                if kind == 3:
                    pred = (left + int(pp[i])) // 2
                else:
                    pred = _paeth(left, int(pp[i]), int(pp[i - bpp]) if i >= bpp else 0)
                cur[i] = (int(fp[i]) + pred) & 0xFF
            cur = cur.astype(np.uint8)
        else:
            raise PNGError(f"row {y} has unknown filter type {kind}")
        out[y] = cur
        prev = cur
    return out


def decode_png(data: bytes) -> tuple[np.ndarray, dict[str, str]]:
    """PNG bytes -> ((H, W) or (H, W, C) uint8/uint16 array, {keyword: text})."""
    if not data.startswith(SIGNATURE):
        raise PNGError("not a PNG file (bad signature)")
    pos = len(SIGNATURE)
    header = None
    idat: list[bytes] = []
    text: dict[str, str] = {}
    while True:
        if pos + 8 > len(data):
            raise PNGError("truncated PNG (no IEND chunk)")
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        crc_bytes = data[pos + 8 + length : pos + 12 + length]
        if len(body) != length or len(crc_bytes) != 4:
            raise PNGError(f"truncated {kind!r} chunk")
        if struct.unpack(">I", crc_bytes)[0] != zlib.crc32(kind + body) & 0xFFFFFFFF:
            raise PNGError(f"CRC mismatch in {kind!r} chunk")
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"tEXt":
            key, _, value = body.partition(b"\x00")
            text[key.decode("latin-1")] = value.decode("latin-1")
        elif kind == b"zTXt":
            key, _, rest = body.partition(b"\x00")
            text[key.decode("latin-1")] = zlib.decompress(rest[1:]).decode("latin-1")
        elif kind == b"iTXt":
            key, _, rest = body.partition(b"\x00")
            compressed, rest = rest[0], rest[2:]
            _lang, _, rest = rest.partition(b"\x00")
            _translated, _, value = rest.partition(b"\x00")
            text[key.decode("latin-1")] = (zlib.decompress(value) if compressed else value).decode("utf-8")
        elif kind == b"IEND":
            break
    if header is None:
        raise PNGError("no IHDR chunk")
    w, h, depth, color, _compression, _filter, interlace = header
    if color not in _CHANNELS or depth not in (8, 16):
        raise PNGError(f"unsupported PNG: colour type {color}, bit depth {depth}")
    if interlace:
        raise PNGError("interlaced PNGs are not supported")
    c = _CHANNELS[color]
    bpp = c * depth // 8
    rows = _unfilter(zlib.decompress(b"".join(idat)), h, w * bpp, bpp)
    if depth == 16:
        pixels = rows.view(">u2").astype(np.uint16).reshape(h, w, c)
    else:
        pixels = rows.reshape(h, w, c)
    return (pixels[:, :, 0] if c == 1 else pixels), text


def read_png(path) -> tuple[np.ndarray, dict[str, str]]:
    """`decode_png` of a file."""
    with open(path, "rb") as f:
        return decode_png(f.read())


__all__ = ["PNGError", "encode_png", "decode_png", "read_png"]
