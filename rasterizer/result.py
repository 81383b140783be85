"""What `render` returns: the linear image, its depth and face-id maps, and stats.

The float radiance is kept as is; encoding for display happens only when the
result is shown or saved (DESIGN section 3: colours are linear until output),
so the same Result can be saved as PNG and as .npy without loss.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from rasterizer.image.write import display_uint8, write_image
from rasterizer.scene.schema import OutputSettings


@dataclass
class Result:
    rgb: np.ndarray  # (H, W, 3) float linear radiance
    depth: np.ndarray  # (H, W) window depth in [0, 1], inf where empty
    face: np.ndarray  # (H, W) int face id, -1 where empty
    stats: dict[str, Any] = field(default_factory=dict)
    output: OutputSettings = field(default_factory=OutputSettings)

    @property
    def width(self) -> int:
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        return int(self.rgb.shape[0])

    def to_uint8(self) -> np.ndarray:
        """(H, W, 3) uint8: range-mapped, encoded and quantized per `output`."""
        return display_uint8(self.rgb, self.output)

    def save(self, path, metadata: Mapping[str, str] | None = None) -> Path:
        """Write the image; the format follows the extension (.png or .npy)."""
        return write_image(path, self.rgb, self.output, metadata)

    def _repr_png_(self) -> bytes:
        from PIL import Image

        buf = BytesIO()
        Image.fromarray(np.ascontiguousarray(self.to_uint8())).save(buf, format="PNG")
        return buf.getvalue()

    def __repr__(self) -> str:
        # The default dataclass repr would print three full arrays.
        return f"Result({self.width}x{self.height}, stats keys={sorted(self.stats)})"


__all__ = ["Result"]
