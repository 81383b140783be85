"""The scanline pass: the scene-wide ET/AET engine of seed 003
(`visibility.scanline`), then the opaque shading of `passes.opaque_pass`.
With opacity maps, pixels whose kept polygon is cut out are decided again
(`scanline.redecide_cut_out`)."""

from __future__ import annotations

from rasterizer.passes.base import Kernel
from rasterizer.passes.opaque_pass import OpaqueRasterPass
from rasterizer.passes.zbuffer_pass import frame_cutouts
from rasterizer.shading.variants import CUTOUT
from rasterizer.visibility import scanline, zbuffer


class ScanlinePass(OpaqueRasterPass):
    name = "scanline"
    fill_kernel = Kernel("scanline ET/AET walk", scanline.load_fill_kernel)
    fragment_kernel = Kernel("scanline ET/AET walk and resolve", scanline.load_fragment_kernels)
    # Cut-outs: the pixels whose kept polygon is cut out take the z-buffer fill's answer
    # (`scanline.redecide_cut_out`).
    cutout_kernel = Kernel("z-buffer fill with cut-outs", zbuffer.load_cutout_fill_kernel)

    def kernels(self, mode: str, variant: int, fused: bool, precision: str) -> tuple[Kernel, ...]:
        base = super().kernels(mode, variant, fused, precision)
        return base + (self.cutout_kernel,) if variant & CUTOUT else base

    def find_visible(self, frame) -> None:
        # The base's two roads (`OpaqueRasterPass.find_visible`), with the frame's cut-outs.
        cutouts = frame_cutouts(frame)
        if self.fuses(frame.backend, frame.aovs):
            ids, frame.pass_stats = scanline.scanline_visible(frame.screen, "numba", cutouts)
            frame.visible = (ids, None)
        else:
            frame.visible = scanline.scanline(frame.screen, frame.backend, cutouts)
            frame.pass_stats = frame.visible.stats

    def count_fragments(self, pass_stats: dict, covered_pixels: int) -> None:
        # The walk decides spans, not fragments: a fragment is a covered sample.
        pass_stats["fragments"] = covered_pixels

    def fill(self, screen):
        ids, stats = scanline.scanline_visible(screen, "numba")
        return ids, None, stats

    def fragments(self, screen, backend: str):
        return scanline.scanline(screen, backend)
