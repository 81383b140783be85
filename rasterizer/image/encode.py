"""Linear radiance to display values in [0, 1]: tone, range mapping, transfer curve.

The shader works in linear RGB and may produce values above 1 (several
bright lights) or, through a bug elsewhere, NaN. The image pipeline of seed
000_6513f72eb49251f1.txt is "tone reproduction -> dither -> gamma"; here,
in order: exposure and the tone curve (`rasterizer.image.tone`), then one of
the two ways seed 003_86b2427b9f1716a8.txt offers to bring intensities into
[0, 1]: clip them, or normalize the whole image by its maximum. After that
the values are encoded for display: the sRGB curve of IEC 61966-2-1, a plain
power-law gamma, or left linear. Dither and quantization follow in
`rasterizer.image.quantize`.

Note that with range = "normalize" and tone = "none", exposure cancels out
(the image is divided by its own maximum); with tone = "reinhard" it does
not, since the curve is not linear.
"""

from __future__ import annotations

import numpy as np

from rasterizer.image.tone import tone_reproduce
from rasterizer.scene.schema import OutputSettings

#: IEC 61966-2-1 constants. The linear-side knee is 0.0031308 and the encoded
#: side 0.04045; with these exact values the two pieces meet to within 1e-7,
#: which is why decode uses 0.04045 rather than 12.92 * 0.0031308.
SRGB_LINEAR_KNEE = 0.0031308
SRGB_ENCODED_KNEE = 0.04045
SRGB_SLOPE = 12.92
SRGB_A = 0.055
SRGB_EXPONENT = 2.4


def srgb_encode(x):
    """Linear [0, 1] -> sRGB-encoded [0, 1], the exact piecewise curve.

    Values below 0 are treated as 0 so the power never sees a negative base.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 0:
        return _srgb_encode_array(x.reshape(1)).reshape(())
    return _srgb_encode_array(x)


def _srgb_encode_array(x: np.ndarray) -> np.ndarray:
    # The same operations as ``np.where(x < knee, slope * x, (1 + a) *
    # max(x, knee) ** (1 / exponent) - a)``, in place in one new array (a
    # display image is millions of values; each temporary costs page faults).
    x = np.maximum(x, 0.0)
    out = np.maximum(x, SRGB_LINEAR_KNEE)  # the power is evaluated everywhere: keep its base finite
    np.power(out, 1.0 / SRGB_EXPONENT, out=out)
    np.multiply(1.0 + SRGB_A, out, out=out)
    np.subtract(out, SRGB_A, out=out)
    np.multiply(SRGB_SLOPE, x, out=out, where=x < SRGB_LINEAR_KNEE)
    return out


def srgb_decode(y):
    """sRGB-encoded [0, 1] -> linear [0, 1], the inverse of `srgb_encode`."""
    y = np.maximum(np.asarray(y, dtype=np.float64), 0.0)
    low = y / SRGB_SLOPE
    high = np.power((np.maximum(y, SRGB_ENCODED_KNEE) + SRGB_A) / (1.0 + SRGB_A), SRGB_EXPONENT)
    return np.where(y <= SRGB_ENCODED_KNEE, low, high)


def gamma_encode(x, gamma: float):
    """Linear [0, 1] -> x ** (1 / gamma)."""
    x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
    if isinstance(x, np.ndarray):
        return np.power(x, 1.0 / float(gamma), out=x)  # x is already a new array
    return np.power(x, 1.0 / float(gamma))


def map_range(rgb, mode: str) -> np.ndarray:
    """Bring linear radiance into [0, 1] by clipping or by normalizing (seed 003).

    NaN becomes 0 first: it means a bug upstream, but an image writer must
    never crash on it or let it reach the bytes as garbage. Infinities are
    clipped to the finite range before normalizing so that one bad pixel
    does not turn the whole image black.
    """
    rgb = np.array(rgb, dtype=np.float64, copy=True)
    rgb[np.isnan(rgb)] = 0.0
    if mode == "clamp":
        return np.clip(rgb, 0.0, 1.0, out=rgb)
    if mode == "normalize":
        np.maximum(rgb, 0.0, out=rgb)
        inf = np.isinf(rgb)
        if inf.any():
            # Show an infinite pixel as the brightest finite one (white after
            # the division) instead of letting it scale everything to 0.
            finite_peak = float(rgb[~inf].max(initial=0.0))
            rgb[inf] = finite_peak if finite_peak > 0.0 else 1.0
        peak = float(rgb.max(initial=0.0))
        if peak > 0.0:
            rgb /= peak
        return np.clip(rgb, 0.0, 1.0, out=rgb)
    raise ValueError(f"unknown output range {mode!r}; expected 'clamp' or 'normalize'")


def apply_encoding(x, encoding: str, gamma: float = 2.2) -> np.ndarray:
    """Apply the display transfer curve to values already in [0, 1]."""
    if encoding == "srgb":
        out = srgb_encode(x)
    elif encoding == "gamma":
        out = gamma_encode(x, gamma)
    elif encoding == "linear":
        # Possibly the caller's own array: clipped into a new one below.
        return np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    else:
        raise ValueError(f"unknown output encoding {encoding!r}; expected 'srgb', 'gamma' or 'linear'")
    # Curve round-off can step a hair outside [0, 1]; quantizers rely on it.
    if isinstance(out, np.ndarray) and out.ndim > 0:
        return np.clip(out, 0.0, 1.0, out=out)  # the curves return new arrays
    return np.clip(out, 0.0, 1.0)


def to_display(rgb_linear, output: OutputSettings | None = None) -> np.ndarray:
    """(H, W, 3) linear radiance -> (H, W, 3) float64 display values in [0, 1].

    exposure -> tone curve -> range (clamp | normalize) -> encoding; the
    input is never modified.
    """
    if output is None:
        output = OutputSettings()
    toned = tone_reproduce(rgb_linear, output.exposure, output.tone)
    mapped = map_range(toned, output.range)
    return apply_encoding(mapped, output.encoding, output.gamma)


__all__ = [
    "srgb_encode",
    "srgb_decode",
    "gamma_encode",
    "map_range",
    "apply_encoding",
    "to_display",
]
