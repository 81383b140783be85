"""The frame record: everything one render knows, filled in pass by pass.

`render()` creates a `Frame` for a validated scene and hands it to each pass
in turn (`rasterizer.pipeline`). A pass reads the fields it declares it
needs and writes the ones it produces; no pass reaches into another's
locals. Every stage's wall time lands in `stats["time"]` through the
frame's clock, and the Numba compile (or cache load) in
`stats["time"]["compile"]`, apart from them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from rasterizer.scene.schema import Scene

Progress = Callable[[str, int, int], None]
#: The timed stages of a render, in order; their sum is `stats["time"]["render"]`.
STAGES = ("pack", "transform", "setup", "plan", "visibility", "shade", "resolve")


class StageClock:
    """Times named stages into `times` and reports each finished one to `progress`."""

    def __init__(self, times: dict, progress: Progress | None):
        self.times = times
        self.progress = progress
        self.done = 0

    def __call__(self, name: str):
        return _Stage(self, name)


class _Stage:
    """One stage's timing block: its wall time into the clock's `times` on exit."""

    def __init__(self, clock: StageClock, name: str):
        self.clock, self.name = clock, name

    def __enter__(self):
        self.start = time.perf_counter()

    def __exit__(self, *exc):
        clock = self.clock
        clock.times[self.name] = time.perf_counter() - self.start
        clock.done += 1
        if clock.progress is not None and exc[0] is None:
            clock.progress(self.name, clock.done, len(STAGES))
        return False


@dataclass(eq=False)
class Frame:
    """One render in progress. Fields are None until the pass that produces them has run."""

    scene: Scene  # validated, with the render() overrides applied
    aovs: tuple[str, ...]  # extra outputs asked for (`shading.aov`)
    prune: bool  # whether the plan may drop terms and lights
    stats: dict
    clock: StageClock
    # pack
    packed: Any = None  # rasterizer.pack.PackedScene, world space
    # front end
    matrices: Any = None  # frontend.screen.CameraMatrices of the scene's camera
    viewport: Any = None  # frontend.screen.Viewport, in samples
    projected: Any = None  # the front end's per-vertex output (ScreenVertices or ClippedTriangles)
    screen: Any = None  # frontend.setup.ScreenTriangles
    # plan
    plan: Any = None  # rasterizer.plan.RenderPlan
    visibility_pass: Any = None  # the pass the plan chose (`passes.VISIBILITY_PASSES`)
    # shadow passes (`passes.light_depth_pass`): one LightMaps per light that casts shadows
    shadow_maps: Any = None
    # visibility and shading
    visible: Any = None  # what the visibility pass hands its shading step (pass-specific)
    inputs: Any = None  # shading.shade.ShadingInputs
    pass_stats: dict = field(default_factory=dict)  # the visibility stage's counts
    shade_stats: dict = field(default_factory=dict)  # the shading stage's counts
    # the memory budget (`rasterizer.memory`): the estimate checked before
    # the render, the budget, and the bytes passes report they allocated
    memory_estimate: Any = None
    memory_budget: Any = None
    allocated: dict = field(default_factory=dict)
    # outputs, at the sample resolution until the resolve filters them
    rgb: np.ndarray | None = None
    depth: np.ndarray | None = None
    face: np.ndarray | None = None
    normal: np.ndarray | None = None
    # the lighting-term AOVs asked for (`shading.terms`), name -> (H, W, 3)
    terms: dict = field(default_factory=dict)

    @property
    def settings(self):
        return self.scene.render

    @property
    def backend(self) -> str:
        return self.scene.render.backend

    def release_intermediates(self) -> None:
        """Drop what only the passes needed (projected vertices, screen
        triangles, the visibility pass's buffers, shading inputs); the packed
        scene stays cached for the next render (`pack.packed_scene`)."""
        self.projected = self.screen = self.visible = self.inputs = None

    def stage(self, name: str):
        """A context manager timing stage `name`."""
        return self.clock(name)
