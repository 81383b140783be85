"""The A-buffer pass (seed 000): per-sample depth-sorted fragment lists with
coverage masks (`visibility.abuffer`), every stored fragment shaded once and
composited front to back (`shading.transparency`). The plan chooses it for
translucent scenes; opaque scenes never allocate one."""

from __future__ import annotations

from functools import partial

import numpy as np

from rasterizer.passes.base import Kernel, VisibilityPass
from rasterizer.passes.inputs import frame_shading_inputs
from rasterizer.passes.zbuffer_pass import frame_cutouts
from rasterizer.shading.variants import CUTOUT


class ABufferPass(VisibilityPass):
    name = "abuffer"
    needs = ("packed", "screen", "plan", "matrices")

    def kernels(self, mode: str, variant: int, fused: bool, precision: str) -> tuple[Kernel, ...]:
        from rasterizer.shading.shade import load_fragment_kernels
        from rasterizer.visibility.abuffer import load_kernels

        if variant & CUTOUT:
            fill = Kernel("A-buffer fill with cut-outs and compositing", partial(load_kernels, True))
        else:
            fill = Kernel("A-buffer fill and compositing", load_kernels)
        return (fill,
                Kernel(f"{mode} shading of fragments", partial(load_fragment_kernels, mode, variant, precision)))

    def find_visible(self, frame) -> None:
        from rasterizer.shading.transparency import is_opaque
        from rasterizer.visibility.abuffer import abuffer

        packed, screen, settings = frame.packed, frame.screen, frame.settings
        opaque_material = np.array([is_opaque(m) for m in packed.materials])
        opaque = opaque_material[packed.triangle_material[screen.source]]
        frame.visible = abuffer(screen, opaque, settings.layers, settings.coverage, settings.backend,
                                frame_cutouts(frame))
        frame.pass_stats = dict(frame.visible.stats)

    def shade(self, frame) -> None:
        from rasterizer import memory
        from rasterizer.shading.transparency import shade_lists

        lists = frame.visible
        frame.allocated["A-buffer lists"] = lists.nbytes
        # Only now is the number of fragments to shade known: check what
        # shading them will allocate before it does.
        fragments = int(lists.count.sum()) + int((lists.cut_tri >= 0).sum())
        per_fragment = memory.FRAGMENT_BYTES + memory.term_count(frame.aovs) * memory.FRAGMENT_TERM_BYTES
        memory.check_more(fragments * per_fragment, frame.memory_estimate, frame.memory_budget,
                          f"the {fragments} stored A-buffer fragments to shade")
        from rasterizer.shading.aov import term_names

        terms = term_names(frame.aovs)
        rows = None
        if terms:
            from rasterizer.shading.terms import light_rows

            rows = light_rows(frame.plan.kept_lights)
        frame.inputs = frame_shading_inputs(frame)
        frame.rgb, frame.depth, nearest, frame.shade_stats, frame.terms = shade_lists(
            frame.visible, frame.screen, frame.inputs, frame.packed.materials, frame.settings.shading, frame.backend,
            terms, rows, cutouts=frame_cutouts(frame))
        frame.face = frame.packed.faces_of(nearest)

    def resolve(self, frame) -> None:
        if "normal" in frame.aovs:
            from rasterizer.shading.aov import abuffer_normals

            frame.normal = abuffer_normals(frame.visible, frame.screen, frame.inputs)
