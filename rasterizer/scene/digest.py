"""A scene's identity: the sha256 of its canonical JSON.

`scene_hash(scene)` names what was rendered, so an image can say which scene
made it (the PNG's `rasterizer-scene-hash` text chunk, `stats["scene_hash"]`)
and two renders can be compared or cached by it. The same scene gives the
same hash on every load, run and machine; changing any value changes it.

Canonical JSON (`canonical_json`) serializes the frozen dataclasses of
`rasterizer.scene.schema` deterministically:

- a dataclass becomes an object {"@type": class name, field: value, ...};
- objects (dataclasses and mappings such as `Scene.materials`) are written
  with sorted keys, no whitespace, UTF-8 (`ensure_ascii=False`);
- tuples and lists become arrays; bools, ints and strings are themselves;
  floats use Python's shortest round-trip repr (so 0.1 and 0.1000000001
  differ, and -0.0 differs from 0.0), NaN and infinities as NaN/Infinity;
- a NumPy array becomes {"@ndarray": dtype (with byte order, e.g. "<f8"),
  "shape": [...], "sha256": digest of its C-order bytes}: arrays are named
  by their bytes, so a float64 and a float32 copy of a mesh differ;
- a mesh file (`MeshSpec.path`) becomes {"@file": the path relative to the
  scene's directory when it lies inside it, "sha256": the file's bytes}, so
  editing the OBJ changes the hash while moving the whole scene folder
  does not.

Left out: `Scene.source` and `Scene.base_dir`, which say where the scene
was read from, not what it is, and `Scene.warnings`, which are derived from
the rest (and may quote paths).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

#: Bumped when the canonical form changes, so old and new hashes never collide.
DIGEST_VERSION = 1

_EXCLUDED_FIELDS = {"Scene": ("source", "base_dir", "warnings")}


def _file_digest(path: Path) -> str | None:
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return None  # gone since validation; the path alone still names it
    return h.hexdigest()


def _canonical(value: Any, base_dir: Path | None) -> Any:
    """`value` as plain JSON data (dict, list, str, int, float, bool, None)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        name = type(value).__name__
        skip = _EXCLUDED_FIELDS.get(name, ())
        out: dict[str, Any] = {"@type": name}
        for f in dataclasses.fields(value):
            if f.name not in skip:
                out[f.name] = _canonical(getattr(value, f.name), base_dir)
        return out
    if isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        return {"@ndarray": a.dtype.str, "shape": list(a.shape), "sha256": hashlib.sha256(a.tobytes()).hexdigest()}
    if isinstance(value, Path):
        # Relative to the scene's folder when inside it, so a moved folder keeps its hash.
        inside = base_dir is not None and value.is_relative_to(base_dir)
        shown = value.relative_to(base_dir) if inside else value
        return {"@file": shown.as_posix(), "sha256": _file_digest(value)}
    if isinstance(value, Mapping):
        return {str(k): _canonical(v, base_dir) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v, base_dir) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f"cannot serialize {type(value).__name__} for the scene hash")


def canonical_json(scene) -> str:
    """The canonical JSON text of a scene (or of any schema dataclass)."""
    base_dir = getattr(scene, "base_dir", None)
    data = {"rasterizer-scene": DIGEST_VERSION, "scene": _canonical(scene, base_dir)}
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=True)


def scene_hash(scene) -> str:
    """sha256 hex digest of `canonical_json(scene)`."""
    return hashlib.sha256(canonical_json(scene).encode("utf-8")).hexdigest()


__all__ = ["DIGEST_VERSION", "canonical_json", "scene_hash"]

