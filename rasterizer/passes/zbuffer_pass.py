"""The z-buffer pass: nearest fragment per sample, ties to the earlier triangle
(`visibility.zbuffer`), then the opaque shading of `passes.opaque_pass`."""

from __future__ import annotations

from rasterizer.passes.base import Kernel
from rasterizer.passes.opaque_pass import OpaqueRasterPass
from rasterizer.visibility import zbuffer


class ZBufferPass(OpaqueRasterPass):
    name = "zbuffer"
    fill_kernel = Kernel("z-buffer fill", zbuffer.load_fill_kernel)
    fragment_kernel = Kernel("z-buffer fill and resolve", zbuffer.load_fragment_kernels)

    def fill(self, screen):
        return zbuffer.zbuffer_visible(screen, "numba")

    def fragments(self, screen, backend: str):
        return zbuffer.zbuffer(screen, backend)
