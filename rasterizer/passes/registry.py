"""The visibility passes by their `[render] visibility` name."""

from __future__ import annotations

from rasterizer.passes.abuffer_pass import ABufferPass
from rasterizer.passes.raycast_pass import RaycastPass
from rasterizer.passes.scanline_pass import ScanlinePass
from rasterizer.passes.zbuffer_pass import ZBufferPass

VISIBILITY_PASSES = {p.name: p for p in (ZBufferPass(), ScanlinePass(), ABufferPass(), RaycastPass())}
