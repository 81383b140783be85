"""Display values in [0, 1] to integers: round to nearest, ordered or noise dither.

Seed 000_6513f72eb49251f1.txt puts "Dither" between tone reproduction and
the gamma box of the image pipeline; here it is the last step before the
integers, on the encoded values (so a step is one code value).

Without dithering a smooth gradient bands into steps one code value wide.
Both dithers add a threshold t in [0, 1) of amplitude one quantization step
before truncating, ``q = floor(x * levels + t)``, so the expected output
equals the unquantized value (mean-preserving), and both are deterministic:
the same input always gives the same bytes.

- "ordered" (also `dither = true`): t is the 8x8 Bayer matrix, a fixed,
  position-dependent pattern; the average over each 8x8 tile equals the
  value to within 1/128 step.
- "noise": t is uniform noise in [0, 1) from NumPy's PCG64 generator seeded
  with `dither_seed` (default 0), drawn once per pixel; over a flat field
  of N pixels the mean error has a standard deviation of at most
  0.5 / sqrt(N) steps. Same seed, same image size: same thresholds.

In both, all channels of a pixel share the threshold, so a grey stays grey
instead of picking up coloured dither noise.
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


DITHER_METHODS = ("none", "ordered", "noise")


def dither_method(dither) -> str:
    """`OutputSettings.dither` (False, True, "ordered", "noise") as a method name."""
    if dither is None or dither is False or dither == "none":
        return "none"
    if dither is True or dither == "ordered":
        return "ordered"
    if dither == "noise":
        return "noise"
    if isinstance(dither, (bool, np.bool_)):
        return "ordered" if dither else "none"
    raise ValueError(f"unknown dither {dither!r}; expected true, false, 'ordered' or 'noise'")


def _broadcast_channels(t: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    # Broadcast over the channel axis: all channels share a threshold.
    return t.reshape(shape[:2] + (1,) * (len(shape) - 2))


def _thresholds(shape: tuple[int, ...]) -> np.ndarray:
    h, w = shape[0], shape[1]
    reps = (-(-h // 8), -(-w // 8))
    return _broadcast_channels(np.tile(_BAYER8_THRESHOLDS, reps)[:h, :w], shape)


def noise_thresholds(shape: tuple[int, ...], seed: int = 0) -> np.ndarray:
    """Uniform [0, 1) thresholds, one per pixel, from PCG64 seeded with `seed`."""
    rng = np.random.default_rng(int(seed))
    return _broadcast_channels(rng.random((shape[0], shape[1])), shape)


def _quantize(display, levels: int, dither, dtype, seed: int = 0) -> np.ndarray:
    x = np.asarray(display, dtype=np.float64)
    if x.ndim < 2:
        raise ValueError(f"expected an image of shape (H, W[, C]), got shape {x.shape}")
    method = dither_method(dither)
    # Callers should hand us [0, 1] already; NaN or stray values are a bug
    # upstream, but must never become arbitrary bytes.
    # One new array (nan_to_num copies), then every step in place: the same
    # values as clip, scale, add threshold, floor, clip one temporary at a time.
    q = np.nan_to_num(x, nan=0.0, posinf=1.0, neginf=0.0)
    np.clip(q, 0.0, 1.0, out=q)
    np.multiply(q, levels, out=q)
    if method == "ordered":
        np.add(q, _thresholds(x.shape), out=q)
    elif method == "noise":
        np.add(q, noise_thresholds(x.shape, seed), out=q)
    else:
        np.add(q, 0.5, out=q)
    np.floor(q, out=q)
    return np.clip(q, 0, levels, out=q).astype(dtype)


def to_uint8(display, dither: bool | str = False, seed: int = 0) -> np.ndarray:
    """[0, 1] floats -> uint8: `floor(x * 255 + 0.5)`, or dithered ("ordered" /
    True: Bayer 8x8; "noise": uniform noise seeded with `seed`)."""
    return _quantize(display, 255, dither, np.uint8, seed)


def to_uint16(display, dither: bool | str = False, seed: int = 0) -> np.ndarray:
    """[0, 1] floats -> uint16: `floor(x * 65535 + 0.5)`, or dithered as `to_uint8`."""
    return _quantize(display, 65535, dither, np.uint16, seed)


__all__ = ["bayer_matrix", "dither_method", "noise_thresholds", "to_uint8", "to_uint16", "DITHER_METHODS"]
