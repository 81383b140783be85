"""The z-buffer pass: nearest fragment per sample, ties to the earlier triangle
(`visibility.zbuffer`), then the opaque shading of `passes.opaque_pass`.
Materials with opacity maps cut fragments out in its fill (`visibility.cutout`)."""

from __future__ import annotations

from rasterizer.passes.base import Kernel
from rasterizer.passes.opaque_pass import OpaqueRasterPass
from rasterizer.shading.variants import CUTOUT
from rasterizer.visibility import zbuffer


def frame_cutouts(frame):
    """The frame's `visibility.cutout.Cutouts` for its screen triangles, or
    None when no material on screen has an opacity map."""
    packed = frame.packed
    if not any(getattr(m, "opacity_map", None) is not None for m in packed.materials):
        return None
    from rasterizer.visibility.cutout import screen_cutouts

    screen = frame.screen
    return screen_cutouts(packed.materials, packed.triangle_material, packed.triangles, packed.vertex_uvs,
                          screen.source, screen.bary)


class ZBufferPass(OpaqueRasterPass):
    name = "zbuffer"
    fill_kernel = Kernel("z-buffer fill", zbuffer.load_fill_kernel)
    fragment_kernel = Kernel("z-buffer fill and resolve", zbuffer.load_fragment_kernels)
    cutout_kernel = Kernel("z-buffer fill with cut-outs", zbuffer.load_cutout_fill_kernel)

    def kernels(self, mode: str, variant: int, fused: bool, precision: str) -> tuple[Kernel, ...]:
        base = super().kernels(mode, variant, fused, precision)
        if not variant & CUTOUT:
            return base
        # The fused road runs the cut-out fill instead of the plain one; the
        # Fragments road loads the resolve with the plain fill, then this fill.
        return (self.cutout_kernel,) + base[1:] if fused else base + (self.cutout_kernel,)

    def find_visible(self, frame) -> None:
        # The base's two roads (`OpaqueRasterPass.find_visible`), with the frame's cut-outs.
        cutouts = frame_cutouts(frame)
        if self.fuses(frame.backend, frame.aovs):
            ids, fill_depth, frame.pass_stats = zbuffer.zbuffer_visible(frame.screen, "numba", cutouts)
            frame.visible = (ids, fill_depth)
        else:
            frame.visible = zbuffer.zbuffer(frame.screen, frame.backend, cutouts)
            frame.pass_stats = frame.visible.stats

    def fill(self, screen):
        return zbuffer.zbuffer_visible(screen, "numba")

    def fragments(self, screen, backend: str):
        return zbuffer.zbuffer(screen, backend)
