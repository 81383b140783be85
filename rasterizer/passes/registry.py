"""The visibility passes by their `[render] visibility` name."""

from __future__ import annotations

from rasterizer.passes.abuffer import ABufferPass
from rasterizer.passes.raycast import RaycastPass
from rasterizer.passes.scanline import ScanlinePass
from rasterizer.passes.zbuffer import ZBufferPass

VISIBILITY_PASSES = {p.name: p for p in (ZBufferPass(), ScanlinePass(), ABufferPass(), RaycastPass())}
