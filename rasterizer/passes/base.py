"""What a visibility pass is: the stages it runs, what it reads and writes on
the frame, and the kernels it will run.

A visibility pass turns the frame's packed scene (and, when it rasterizes,
its screen triangles) into the linear image, the depth and face-id maps and
any AOVs, in three timed stages:

  find_visible  which surface each sample sees (stage "visibility");
  shade         its radiance (stage "shade");
  resolve       depth, face ids and AOVs of the samples (stage "resolve";
                the pipeline then filters supersamples to pixels).

`kernels(...)` names the Numba kernels those stages will call for a shading
mode, kernel variant, fusion and precision, each with a function that
compiles (or loads) it on a tiny input: the warm-up runs them before the
timed stages, and `rasterizer plan` lists them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Kernel:
    """A Numba kernel (or a group that always runs together) a pass will call."""

    name: str
    load: Callable[[], object]  # compiles or loads it, on a tiny input of the real argument types


class VisibilityPass(ABC):
    """The interface every visibility pass implements (see the module docstring)."""

    #: The `[render] visibility` value that selects this pass.
    name: str = ""
    #: Frame fields the pass reads.
    needs: tuple[str, ...] = ()
    #: Frame fields the pass writes.
    produces: tuple[str, ...] = ("rgb", "depth", "face", "normal", "pass_stats", "shade_stats")
    #: Whether the front end must run before it (screen triangles from the scene's camera).
    needs_screen: bool = True

    def fuses(self, backend: str, aovs: tuple[str, ...]) -> bool:
        """Whether visibility hands shading ids only, to be resolved inside the shading pass."""
        return False

    def kernels(self, mode: str, variant: int, fused: bool, precision: str) -> tuple[Kernel, ...]:
        return ()

    @abstractmethod
    def find_visible(self, frame) -> None:
        """Stage "visibility": what each sample sees, into `frame.visible` and `frame.pass_stats`."""

    @abstractmethod
    def shade(self, frame) -> None:
        """Stage "shade": `frame.inputs`, `frame.rgb` and `frame.shade_stats`."""

    def resolve(self, frame) -> None:
        """Depth, face ids and AOVs, when `shade` did not already write them."""

    def summary(self, frame) -> dict:
        """The pass's entries in `Result.stats`, after the visibility and shading counts."""
        settings = frame.settings
        return {
            "visibility": self.name,
            "triangles_in": frame.packed.n_triangles,
            "triangles_rasterized": len(frame.screen),
            "pixels": settings.width * settings.height,
            "samples_per_pixel": settings.samples * settings.samples,
        }
