"""What `render` returns: the linear image, its depth, face-id and normal maps, and stats.

The float radiance is kept as is; encoding for display (the image pipeline
of seed 000_6513f72eb49251f1.txt: exposure, tone, clamp or normalize per
seed 003_86b2427b9f1716a8.txt, sRGB/gamma, dither) happens only when the
result is shown or saved (DESIGN section 3: colours are linear until
output), so the same Result can be saved as PNG, .npy and .pfm without loss.

A saved PNG carries text chunks saying what made it (`metadata()`):
`rasterizer-scene-hash` (sha256 of the scene's canonical JSON,
`rasterizer.scene.digest`), `rasterizer-options` (JSON of the render
settings) and `Software`; with `timings=True` also `rasterizer-timings`
(JSON of `stats["time"]`, seconds). Timings are left out by default, so the
same scene and options give the same file bytes on every run; they are in
`stats`, and the command line writes them into the PNG only with
`--metadata timings` (or beside it with `--stats FILE.json`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from rasterizer.image.write import display_uint8, display_uint16
from rasterizer.scene.schema import OutputSettings


@dataclass
class Result:
    rgb: np.ndarray  # (H, W, 3) float linear radiance
    depth: np.ndarray  # (H, W) window depth in [0, 1], inf where empty
    face: np.ndarray  # (H, W) int face id, -1 where empty
    stats: dict[str, Any] = field(default_factory=dict)
    output: OutputSettings = field(default_factory=OutputSettings)
    # (H, W, 3) float view-space unit normal of the visible surface, zeros
    # where empty; None unless rendered with aovs=("normal",).
    normal: np.ndarray | None = None
    # The lighting-term AOVs asked for (`shading.terms`): name -> (H, W, 3)
    # float64 linear RGB; read them through `aov`.
    terms: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def aov(self) -> Mapping[str, np.ndarray]:
        """Every AOV of this result by name: "depth", "face", "normal" (when
        rendered with it) and the lighting terms rendered with
        (`render(scene, aovs=("ambient", "diffuse", "specular", "emission"))`;
        per light "diffuse@0", ...). Their sum, with "fog" and "background",
        is `rgb` (docs/aovs.md)."""
        from types import MappingProxyType

        out: dict[str, np.ndarray] = {"depth": self.depth, "face": self.face}
        if self.normal is not None:
            out["normal"] = self.normal
        out.update(self.terms)
        return MappingProxyType(out)

    @property
    def width(self) -> int:
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        return int(self.rgb.shape[0])

    def to_uint8(self) -> np.ndarray:
        """(H, W, 3) uint8: range-mapped, encoded and quantized per `output`."""
        return display_uint8(self.rgb, self.output)

    def to_uint16(self) -> np.ndarray:
        """(H, W, 3) uint16: what a 16-bit PNG (`output.bits = 16`) holds."""
        return display_uint16(self.rgb, self.output)

    def metadata(self, timings: bool = False) -> dict[str, str]:
        """The text chunks a saved PNG gets: scene hash, options, Software, and
        with `timings` the stage timings.

        Keys whose source is missing from `stats` (a Result built by hand) are
        left out; `Software` is always there. Without timings the same scene
        gives the same file bytes on every run.
        """
        from rasterizer import __version__

        meta: dict[str, str] = {}
        stats = self.stats or {}
        if stats.get("scene_hash"):
            meta["rasterizer-scene-hash"] = str(stats["scene_hash"])
        if "settings" in stats:
            meta["rasterizer-options"] = json.dumps(stats["settings"], sort_keys=True, default=str)
        if timings and "time" in stats:
            meta["rasterizer-timings"] = json.dumps(stats["time"], sort_keys=True, default=str)
        meta["Software"] = f"rasterizer {__version__}"
        return meta

    def save(self, path, metadata: Mapping[str, str] | None = None, timings: bool = False,
             aovs=()) -> Path:
        """Write the image; the format follows the extension (.png, .npy or .pfm).

        A PNG gets `metadata(timings)` as text chunks, updated with `metadata`.
        With `aovs` ("depth,normal" or a list), the AOV files beside it
        (`save_aovs`) are committed together with it: all are written, or
        none is changed.
        """
        from rasterizer.image.write import commit_together

        return commit_together(self.writers(path, aovs, metadata, timings))[0]

    def writers(self, path, aovs=(), metadata: Mapping[str, str] | None = None,
                timings: bool = False) -> list[tuple[Path, object]]:
        """(path, write) pairs of the image at `path` and its AOVs, for
        `image.write.commit_together` (which a caller uses to commit more
        files with them, e.g. a stats sidecar)."""
        from rasterizer.image.write import image_writer

        meta = {**self.metadata(timings), **(metadata or {})}
        items = [image_writer(path, self.rgb, self.output, meta)]
        if aovs:
            from rasterizer.image.aovs import aov_writers

            items += aov_writers(path, aovs, self.depth, self.normal, self.face, meta, terms=self.terms)
        return items

    def save_aovs(self, base_path, names, metadata: Mapping[str, str] | None = None,
                  timings: bool = False) -> list[Path]:
        """Write AOVs beside `base_path`: `out.png` -> `out.depth.png`, `out.normal.png`, ...

        `names`: some of "depth", "normal", "face" (a list or "depth,face")
        and the lighting terms the result was rendered with. The format
        follows `base_path`'s extension (the terms are float files: `.npy`
        beside a `.npy`, else `.pfm`); the mappings are in
        `rasterizer.image.aovs`. "normal" needs a Result rendered with
        aovs=("normal",). Returns the paths written, committed together.
        """
        from rasterizer.image.aovs import write_aovs

        meta = {**self.metadata(timings), **(metadata or {})}
        return write_aovs(base_path, names, self.depth, self.normal, self.face, meta, terms=self.terms)

    def _repr_png_(self) -> bytes:
        from PIL import Image

        buf = BytesIO()
        Image.fromarray(np.ascontiguousarray(self.to_uint8())).save(buf, format="PNG")
        return buf.getvalue()

    def __repr__(self) -> str:
        # The default dataclass repr would print three full arrays.
        return f"Result({self.width}x{self.height}, stats keys={sorted(self.stats)})"


__all__ = ["Result"]
