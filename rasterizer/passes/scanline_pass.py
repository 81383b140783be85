"""The scanline pass: the scene-wide ET/AET engine of seed 003
(`visibility.scanline`), then the opaque shading of `passes.opaque_pass`."""

from __future__ import annotations

from rasterizer.passes.base import Kernel
from rasterizer.passes.opaque_pass import OpaqueRasterPass
from rasterizer.visibility import scanline


class ScanlinePass(OpaqueRasterPass):
    name = "scanline"
    fill_kernel = Kernel("scanline ET/AET walk", scanline.load_fill_kernel)
    fragment_kernel = Kernel("scanline ET/AET walk and resolve", scanline.load_fragment_kernels)

    def count_fragments(self, pass_stats: dict, covered_pixels: int) -> None:
        # The walk decides spans, not fragments: a fragment is a covered sample.
        pass_stats["fragments"] = covered_pixels

    def fill(self, screen):
        ids, stats = scanline.scanline_visible(screen, "numba")
        return ids, None, stats

    def fragments(self, screen, backend: str):
        return scanline.scanline(screen, backend)
