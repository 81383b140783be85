"""Vertex colours as files write them, to the linear RGB the renderer shades in.

OBJ exporters (MeshLab, CloudCompare, Blender, scanners) write `v x y z r g
b`: display colours, meant to be shown as they are on an sRGB screen, in
0..1 or, from some scanners and converters, 0..255. The renderer works in
linear RGB (docs/scene-format.md, "Colours"), so a file's colours are
brought to it here, in two steps (docs/scene-format.md, "Vertex colours"):

1. Scale: the file is in 0..255 when any component exceeds 1 (a colour in
   0..1 never does), and then every component is divided by 255; the
   reader warns once for the file (`COLOUR_SCALE_255`).
2. Decode: the sRGB transfer function inverted (IEC 61966-2-1, the curve
   `image.encode` encodes with, run backwards), so a file colour of 0.5
   is the linear 0.214 that encodes back to 0.5 in the PNG.

Components below 0 or above the scale's top are clamped into it first
(counted, for the reader's warning). Scene-file colours (inline meshes'
`colors`, arrays given to `scene_from_dict`) are linear already, like every
other colour of a scene file, and are not decoded.
"""

from __future__ import annotations

import numpy as np

__all__ = ["file_colors", "srgb_to_linear", "SRGB_LINEAR_THRESHOLD"]

#: Encoded values at or below this are on the sRGB curve's linear segment.
SRGB_LINEAR_THRESHOLD = 0.04045


def srgb_to_linear(encoded: np.ndarray) -> np.ndarray:
    """The sRGB decoding of values in [0, 1] (float64)."""
    c = np.asarray(encoded, dtype=np.float64)
    return np.where(c <= SRGB_LINEAR_THRESHOLD, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def file_colors(raw: np.ndarray) -> tuple[np.ndarray, bool, int]:
    """(linear colours (V, 3) float64, whether the file was read as 0..255,
    how many components were clamped into range) of a file's raw colours."""
    raw = np.asarray(raw, dtype=np.float64).reshape(-1, 3)
    scaled_255 = bool(raw.size and raw.max() > 1.0)
    top = 255.0 if scaled_255 else 1.0
    clamped = int(np.count_nonzero((raw < 0.0) | (raw > top)))
    unit = np.clip(raw, 0.0, top) / top
    return srgb_to_linear(unit), scaled_255, clamped
