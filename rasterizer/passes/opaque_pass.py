"""The opaque rasterizing passes (z-buffer and scanline): the shared stages.

Both fill a screen-triangle id per sample, then shade. On the Numba backend
the fill hands over ids only (and the z-buffer its depths), and one pass per
pixel resolves the visible triangle's barycentrics and shades it
(`shading.shade.shade_visible`): no (H, W, 3) barycentric buffer is written
and read back. The NumPy backend, and the normal AOV (which needs the
barycentrics), resolve into `Fragments` first and shade those; a test keeps
the two bit for bit equal (tests/test_fused_shading.py).
"""

from __future__ import annotations

from abc import abstractmethod
from functools import partial

import numpy as np

from rasterizer.passes.base import Kernel, VisibilityPass
from rasterizer.passes.inputs import frame_shading_inputs, frame_terms
from rasterizer.shading import shade as shading


class OpaqueRasterPass(VisibilityPass):
    needs = ("packed", "screen", "plan", "matrices")

    fill_kernel: Kernel  # what `fill` runs
    fragment_kernel: Kernel  # what `fragments` runs

    @abstractmethod
    def fill(self, screen):
        """The Numba fill alone: (screen-triangle id per sample, fill depth or None, stats)."""

    @abstractmethod
    def fragments(self, screen, backend: str):
        """The fill, resolved into `Fragments` (with its stats)."""

    def fuses(self, backend: str, aovs: tuple[str, ...]) -> bool:
        from rasterizer.shading.aov import needs_fragments

        return backend == "numba" and not needs_fragments(aovs)

    def kernels(self, mode: str, variant: int, fused: bool, precision: str) -> tuple[Kernel, ...]:
        if fused:
            return (self.fill_kernel,
                    Kernel(f"fused resolve and {mode} shading", partial(shading.load_fused_kernels, mode, variant, precision)))
        return (self.fragment_kernel,
                Kernel(f"{mode} shading of fragments", partial(shading.load_fragment_kernels, mode, variant, precision)))

    def find_visible(self, frame) -> None:
        if self.fuses(frame.backend, frame.aovs):
            ids, fill_depth, frame.pass_stats = self.fill(frame.screen)
            frame.visible = (ids, fill_depth)
        else:
            frame.visible = self.fragments(frame.screen, frame.backend)
            frame.pass_stats = frame.visible.stats

    def shade(self, frame) -> None:
        frame.inputs = frame_shading_inputs(frame)
        mode = frame.settings.shading
        if self.fuses(frame.backend, frame.aovs):
            ids, fill_depth = frame.visible
            frame.rgb, frame.depth, frame.face, frame.shade_stats = shading.shade_visible(
                ids, frame.screen, frame.inputs, mode, fill_depth)
            self.count_fragments(frame.pass_stats, frame.shade_stats.pop("covered_pixels"))
        else:
            frame.rgb, frame.shade_stats = shading.shade(frame.visible, frame.inputs, mode, frame.backend)
            frame_terms(frame, frame.visible)

    def count_fragments(self, pass_stats: dict, covered_pixels: int) -> None:
        """Fill in the fill's fragment count where the fill does not know it."""

    def resolve(self, frame) -> None:
        if self.fuses(frame.backend, frame.aovs):
            return
        from rasterizer.shading.aov import fragment_normals

        frags = frame.visible
        frame.face = frame.packed.faces_of(np.where(frags.covered, frags.triangle, -1))
        frame.depth = frags.depth
        if "normal" in frame.aovs:
            frame.normal = fragment_normals(frags, frame.inputs)
