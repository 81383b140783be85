"""Display values in [0, 1] to integers: round to nearest, or ordered dither.

Without dithering a smooth gradient bands into steps one code value wide.
An ordered (Bayer) dither adds a fixed, position-dependent threshold of
amplitude one quantization step before truncating, so the average over a
tile equals the unquantized value while the output stays deterministic: the
same input always gives the same bytes (no random noise, reproducible tests).
"""

from __future__ import annotations

import numpy as np


def bayer_matrix(n: int = 8) -> np.ndarray:
    """The n x n Bayer index matrix (n a power of two), entries 0 .. n*n - 1."""
    if n < 1 or n & (n - 1):
        raise ValueError(f"Bayer matrix size must be a power of two, got {n}")
    m = np.zeros((1, 1), dtype=np.int64)
    while m.shape[0] < n:
        m = np.block([[4 * m, 4 * m + 2], [4 * m + 3, 4 * m + 1]])
    return m


_BAYER8 = bayer_matrix(8)
#: Thresholds in (0, 1), evenly spaced, centred in their bins: truncating
#: x + threshold is rounding on average, with a mean error of zero.
_BAYER8_THRESHOLDS = (_BAYER8 + 0.5) / 64.0


def _thresholds(shape: tuple[int, ...]) -> np.ndarray:
    h, w = shape[0], shape[1]
    reps = (-(-h // 8), -(-w // 8))
    t = np.tile(_BAYER8_THRESHOLDS, reps)[:h, :w]
    # Broadcast over the channel axis: all channels share a threshold, so a
    # grey stays grey instead of picking up coloured dither noise.
    return t.reshape((h, w) + (1,) * (len(shape) - 2))


def _quantize(display, levels: int, dither: bool, dtype) -> np.ndarray:
    x = np.asarray(display, dtype=np.float64)
    if x.ndim < 2:
        raise ValueError(f"expected an image of shape (H, W[, C]), got shape {x.shape}")
    # Callers should hand us [0, 1] already; NaN or stray values are a bug
    # upstream, but must never become arbitrary bytes.
    x = np.clip(np.nan_to_num(x, nan=0.0, posinf=1.0, neginf=0.0), 0.0, 1.0)
    scaled = x * levels
    if dither:
        q = np.floor(scaled + _thresholds(x.shape))
    else:
        q = np.floor(scaled + 0.5)
    return np.clip(q, 0, levels).astype(dtype)


def to_uint8(display, dither: bool = False) -> np.ndarray:
    """[0, 1] floats -> uint8, `floor(x * 255 + 0.5)` or Bayer 8x8 dithered."""
    return _quantize(display, 255, dither, np.uint8)


def to_uint16(display, dither: bool = False) -> np.ndarray:
    """[0, 1] floats -> uint16, `floor(x * 65535 + 0.5)` or Bayer 8x8 dithered."""
    return _quantize(display, 65535, dither, np.uint16)


__all__ = ["bayer_matrix", "to_uint8", "to_uint16"]
