"""Error of a render against a reference image (`render --reference`).

Measures, as the accuracy study does (docs/accuracy.md): RMSE and maximum
absolute error in linear RGB, and PSNR of the encoded 8-bit images.
A `.npy` or `.pfm` reference holds linear radiance; a `.png` reference is
decoded back to linear through the render's own output encoding (sRGB by
default), so both sides are compared the same way.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rasterizer.image.encode import apply_encoding, srgb_decode, to_display
from rasterizer.image.quantize import to_uint8
from rasterizer.scene.schema import OutputSettings


def load_reference(path: Path, output: OutputSettings) -> np.ndarray:
    """A reference image as (H, W, 3) linear radiance."""
    suffix = path.suffix.lower()
    if suffix == ".npy":
        return np.asarray(np.load(path), dtype=np.float64)[..., :3]
    if suffix == ".pfm":
        from rasterizer.image.pfm import read_pfm

        return np.asarray(read_pfm(path), dtype=np.float64)[..., :3]
    if suffix == ".png":
        from PIL import Image

        with Image.open(path) as im:
            pixels = np.asarray(im.convert("RGB"), dtype=np.float64) / 255.0
        if output.encoding == "srgb":
            return srgb_decode(pixels)
        if output.encoding == "gamma":
            return pixels ** output.gamma
        return pixels
    raise ValueError(f"unsupported reference format '{suffix}'; use .png, .npy or .pfm")


def image_errors(rgb: np.ndarray, reference: np.ndarray, output: OutputSettings | None = None,
                 display_referred: bool = False) -> dict:
    """RMSE and max error of linear RGB, PSNR (dB) of the 8-bit encodings.

    `display_referred`: the reference went through the display range
    already (a PNG), so the render is compared after the same range mapping
    (clamp or normalize) and exposure/tone, not as raw radiance."""
    output = output or OutputSettings()
    if rgb.shape != reference.shape:
        raise ValueError(f"reference is {reference.shape[1]}x{reference.shape[0]}, the render {rgb.shape[1]}x{rgb.shape[0]}")
    ours = np.asarray(rgb, dtype=np.float64)
    if display_referred:
        linear_output = OutputSettings(**{**output.__dict__, "encoding": "linear"})
        ours = to_display(ours, linear_output)
    diff = ours - reference
    a = to_uint8(to_display(rgb, output)).astype(np.float64)
    b = to_uint8(to_display(reference, output)).astype(np.float64)
    mse8 = float(np.mean((a - b) ** 2))
    return {
        "rmse": float(np.sqrt(np.mean(diff * diff))),
        "max_error": float(np.max(np.abs(diff))) if diff.size else 0.0,
        "psnr": math.inf if mse8 == 0 else 10.0 * math.log10(255.0**2 / mse8),
    }


__all__ = ["load_reference", "image_errors", "apply_encoding"]
