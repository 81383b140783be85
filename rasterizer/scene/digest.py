"""A scene's identity: the sha256 of its canonical JSON.

`scene_hash(scene)` names what was rendered, so an image can say which scene
made it (the PNG's `rasterizer-scene-hash` text chunk, `stats["scene_hash"]`)
and two renders can be compared or cached by it. The same scene gives the
same hash on every load, run and machine; changing any value changes it.

Canonical JSON (`canonical_json`) serializes the frozen dataclasses of
`rasterizer.scene.schema` deterministically (the text `json.dumps` with
sorted keys would give for the same data, written directly so that parts
can be reused):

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
was read from, not what it is, `Scene.warnings`, which are derived from
the rest (and may quote paths), and `Scene.animation`, which changes no
pixel of the scene itself (each frame is the scene with its values set).

Scenes are immutable values, so the hash is computed once per scene object
and the canonical text of each scene object (its mesh's array digests, its
file's digest) once per `SceneObject`: rendering the same scene in a loop,
or copies of it with other render settings (`render(scene, width=...)`),
never walks a mesh again. Changing a scene means building a new one; a
mesh file edited on disk is read again by a newly loaded scene (as
`pack.packed_scene` does).

Version 2: inline faces of one corner count are an (F, k) int64 array, so
they hash by their bytes (version 1 wrote them as nested lists).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import weakref
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

#: Bumped when the canonical form changes, so old and new hashes never collide.
DIGEST_VERSION = 2

# `animation` is left out too: a frame is rendered as the scene with the
# animated values set, and those values are hashed; the tracks themselves
# make no pixel.
_EXCLUDED_FIELDS = {"Scene": ("source", "base_dir", "warnings", "animation")}


def _file_digest(path: Path) -> str | None:
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return None  # gone since validation; the path alone still names it
    return h.hexdigest()


class _IdentityMemo:
    """Values computed from immutable objects, keyed by the object's identity
    and forgotten when it is collected (schema dataclasses hold arrays, so
    they cannot be dict keys by value)."""

    def __init__(self) -> None:
        self._values: dict[int, tuple[weakref.ref, Any]] = {}

    def get(self, obj) -> Any:
        entry = self._values.get(id(obj))
        if entry is not None and entry[0]() is obj:
            return entry[1]
        return None

    def put(self, obj, value) -> None:
        key = id(obj)
        values = self._values
        values[key] = (weakref.ref(obj, lambda _ref, key=key: values.pop(key, None)), value)


_scene_hashes = _IdentityMemo()
#: The canonical text of each SceneObject (the part that holds meshes), per scene folder.
_object_texts = _IdentityMemo()


def _object(items) -> str:
    """A JSON object of (key, text) pairs, sorted by key as json's sort_keys does."""
    return "{" + ",".join(json.dumps(k, ensure_ascii=False) + ":" + t for k, t in sorted(items)) + "}"


def _text(value: Any, base_dir: Path | None) -> str:
    """`value` as canonical JSON text (sorted keys, no whitespace, UTF-8)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        name = type(value).__name__
        if name == "SceneObject":
            # Per scene folder: a mesh file's path is written relative to it.
            texts = _object_texts.get(value)
            if texts is not None and base_dir in texts:
                return texts[base_dir]
        skip = _EXCLUDED_FIELDS.get(name, ())
        items = [("@type", json.dumps(name, ensure_ascii=False))]
        items += [(f.name, _text(getattr(value, f.name), base_dir)) for f in dataclasses.fields(value)
                  if f.name not in skip]
        text = _object(items)
        if name == "SceneObject":
            if texts is None:
                texts = {}
                _object_texts.put(value, texts)
            texts[base_dir] = text
        return text
    if isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        return _object([("@ndarray", json.dumps(a.dtype.str)), ("shape", "[" + ",".join(str(n) for n in a.shape) + "]"),
                        ("sha256", json.dumps(hashlib.sha256(a.tobytes()).hexdigest()))])
    if isinstance(value, Path):
        # Relative to the scene's folder when inside it, so a moved folder keeps its hash.
        inside = base_dir is not None and value.is_relative_to(base_dir)
        shown = value.relative_to(base_dir) if inside else value
        return _object([("@file", json.dumps(shown.as_posix(), ensure_ascii=False)),
                        ("sha256", json.dumps(_file_digest(value)))])
    if isinstance(value, Mapping):
        return _object([(str(k), _text(v, base_dir)) for k, v in value.items()])
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_text(v, base_dir) for v in value) + "]"
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return json.dumps(float(value), allow_nan=True)  # shortest round-trip repr, NaN, Infinity
    if value is None or isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    raise TypeError(f"cannot serialize {type(value).__name__} for the scene hash")


def canonical_json(scene) -> str:
    """The canonical JSON text of a scene (or of any schema dataclass)."""
    body = _text(scene, getattr(scene, "base_dir", None))
    return '{"rasterizer-scene":' + str(DIGEST_VERSION) + ',"scene":' + body + "}"


def scene_hash(scene) -> str:
    """sha256 hex digest of `canonical_json(scene)`, once per scene object."""
    digest = _scene_hashes.get(scene)
    if digest is None:
        digest = hashlib.sha256(canonical_json(scene).encode("utf-8")).hexdigest()
        _scene_hashes.put(scene, digest)
    return digest


__all__ = ["DIGEST_VERSION", "canonical_json", "scene_hash"]
