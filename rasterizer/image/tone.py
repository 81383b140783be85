"""Tone reproduction: exposure and a tone curve, applied to linear radiance.

Seed 000_6513f72eb49251f1.txt draws the image pipeline as
"RGB -> Tone Reproduction -> Dither -> gamma": the shader's radiance is first
brought into the range a display can show, then encoded. This module is the
first box. Seed 003_86b2427b9f1716a8.txt offers the two crude ways of doing
it (clip at 1, or normalize by the maximum; `encode.map_range`); a tone curve
is the smooth alternative: it compresses highlights instead of cutting them.

The order, per channel, is fixed:

1. exposure: ``rgb * 2**exposure`` (exposure in photographic stops, so +1
   doubles every linear value and -1 halves it; 0, the default, is exact
   identity);
2. tone curve: ``"none"`` (identity, the default) or ``"reinhard"``,
   ``x / (1 + x)`` (Reinhard et al. 2002, the global operator without a
   white point). It maps [0, inf) monotonically onto [0, 1): 0 -> 0,
   1 -> 1/2, and it is close to the identity for small x (slope 1 at 0),
   so dim regions keep their values while highlights roll off instead of
   clipping. Negative inputs (meaningless as radiance) are treated as 0 and
   +inf maps to 1; NaN is left for `map_range`, which turns it into 0;
3. then range mapping (clamp / normalize), the transfer curve (sRGB or
   gamma) and quantization, in `encode` and `quantize`.

Both steps work on linear values, so they apply to the display image only:
`.npy` and `.pfm` outputs keep the raw radiance.
"""

from __future__ import annotations

import numpy as np

from rasterizer.scene.schema import TONES


def apply_exposure(rgb, stops: float) -> np.ndarray:
    """``rgb * 2**stops`` as a new float64 array (the input is not modified)."""
    x = np.array(rgb, dtype=np.float64, copy=True)
    stops = float(stops)
    if stops != 0.0:
        # For integer stops this is a power of two: exact, bar overflow.
        x *= 2.0**stops
    return x


def reinhard(x) -> np.ndarray:
    """The Reinhard curve ``x / (1 + x)`` per channel, for x >= 0.

    Negative values count as 0 and +inf gives exactly 1; NaN stays NaN
    (the range mapping after it makes it 0).
    """
    x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)  # NaN propagates through maximum
    with np.errstate(invalid="ignore"):
        return np.where(np.isposinf(x), 1.0, x / (1.0 + x))


def apply_tone(rgb, tone: str) -> np.ndarray:
    """Apply the named tone curve ("none" or "reinhard") to linear values."""
    if tone == "none":
        return np.array(rgb, dtype=np.float64, copy=True)
    if tone == "reinhard":
        return reinhard(rgb)
    raise ValueError(f"unknown tone curve {tone!r}; expected one of {', '.join(map(repr, TONES))}")


def tone_reproduce(rgb, exposure: float = 0.0, tone: str = "none") -> np.ndarray:
    """Exposure, then the tone curve: steps 1 and 2 of the module docstring.

    Never modifies `rgb`; when both steps are the identity (the defaults) it
    returns `rgb` itself as float64, without a copy.
    """
    if tone not in TONES:
        raise ValueError(f"unknown tone curve {tone!r}; expected one of {', '.join(map(repr, TONES))}")
    x = np.asarray(rgb, dtype=np.float64)
    if float(exposure) != 0.0:
        x = apply_exposure(x, exposure)
    if tone == "reinhard":
        x = reinhard(x)
    return x


__all__ = ["TONES", "apply_exposure", "reinhard", "apply_tone", "tone_reproduce"]
