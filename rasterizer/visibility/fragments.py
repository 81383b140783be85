"""The contract between visibility and shading.

Whatever decides visibility (scanline, z-buffer, A-buffer, ray cast), it
hands shading the same thing: per pixel, the packed triangle that is seen,
its window depth, and the perspective-correct barycentric coordinates of the
pixel centre with respect to that triangle's three (unclipped) vertices. So
shading never knows, or cares, which path ran.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rasterizer.conventions import DEPTH_EMPTY, NO_FACE


@dataclass
class Fragments:
    triangle: np.ndarray  # (H, W) int64 packed triangle id, NO_FACE where empty
    depth: np.ndarray  # (H, W) float64 window depth in [0, 1], DEPTH_EMPTY where empty
    bary: np.ndarray  # (H, W, 3) float64, perspective-correct, zero where empty
    stats: dict = field(default_factory=dict)
    # (H, W) bool: the seen triangle is a front face (counter-clockwise in
    # NDC, `ScreenTriangles.front`); True where empty. Two-sided lighting
    # reads it. None (a producer that does not know) means all front.
    front: np.ndarray | None = None

    def __post_init__(self):
        if self.front is None:
            self.front = np.ones(self.triangle.shape, dtype=bool)

    @classmethod
    def empty(cls, height: int, width: int) -> "Fragments":
        return cls(
            np.full((height, width), NO_FACE, dtype=np.int64),
            np.full((height, width), DEPTH_EMPTY, dtype=np.float64),
            np.zeros((height, width, 3), dtype=np.float64),
        )

    @property
    def covered(self) -> np.ndarray:
        return self.triangle != NO_FACE
