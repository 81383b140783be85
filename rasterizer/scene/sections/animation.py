"""[animation]: linear keyframes of scene values, for `rasterizer sweep --frames`
(docs/scene-format.md, "Animation").

    [animation]
    frames = [1, 120]
    [animation.keyframes]
    "camera.position" = { 1 = [0, 1, 6], 120 = [6, 1, 0] }

Each keyframes entry names a value by its key path (as `-D` does) and gives
it at some frames: a number, or a list of numbers of one length. Whether the
path names something the scene has is checked when a frame is built (the
frame's scene is validated like any other, with the key path in the
message)."""

from __future__ import annotations

import math
from collections.abc import Mapping

from rasterizer.overrides import OverrideError, parse_key_path
from rasterizer.quoting import excerpt, safe_repr
from rasterizer.scene.checks import MISSING, Validator, as_row, is_int, is_number, to_float
from rasterizer.scene.schema import Animation, Track

ANIMATION_KEYS = ("frames", "keyframes")


def check_animation(v: Validator, value: object) -> Animation | None:
    """[animation] as a schema.Animation; None when absent or wrong."""
    if value is MISSING:
        return None
    path = ("animation",)
    t = v.table(value, path, ANIMATION_KEYS,
                "a table such as {frames = [1, 120], keyframes = {\"camera.position\" = {1 = [0, 1, 6], 120 = [6, 1, 0]}}}")
    if t is None:
        return None
    ok = True
    frames = None
    if "frames" in t:
        row = as_row(t["frames"])
        if row is None or len(row) != 2 or not all(is_int(x) and int(x) >= 0 for x in row) or int(row[0]) > int(row[1]):
            v.fail(path + ("frames",), "[first, last]: two integers >= 0, first <= last", t["frames"])
            ok = False
        else:
            frames = (int(row[0]), int(row[1]))
    tracks: list[Track] = []
    keyframes = t.get("keyframes", {})
    if not isinstance(keyframes, Mapping):
        v.fail(path + ("keyframes",), "a table of key path = {frame = value, ...}", keyframes)
        return None
    for key, frames_of in keyframes.items():
        track = _track(v, path + ("keyframes", key), key, frames_of)
        ok = ok and track is not None
        if track is not None:
            tracks.append(track)
    return Animation(frames=frames, tracks=tuple(tracks)) if ok else None


def _frame_number(frame: object) -> int | None:
    """A keyframe's frame as an int: an int key, or a string of digits (TOML's
    keys are strings); None otherwise, also for digits int() refuses (a
    superscript two, more than 4300 of them)."""
    if is_int(frame):
        return int(frame)  # type: ignore[arg-type]
    if isinstance(frame, str) and frame.isdigit():
        try:
            return int(frame)
        except ValueError:
            return None
    return None


def _track(v: Validator, path: tuple, key: object, frames_of: object) -> Track | None:
    if not isinstance(key, str):
        v.fail(path, "a key path such as \"camera.position\"", key)
        return None
    try:
        steps = parse_key_path(key)
    except OverrideError as exc:
        v.err.add(path, f"expected a key path such as \"camera.position\", got {excerpt(key)} ({exc})")
        return None
    if steps[0] == "animation":
        v.err.add(path, "an animation cannot animate itself; expected a key path outside [animation]")
        return None
    if not isinstance(frames_of, Mapping) or not frames_of:
        v.fail(path, "a table of frame = value, such as {1 = [0, 1, 6], 120 = [6, 1, 0]}", frames_of)
        return None
    pairs = []
    shape = None
    ok = True
    for frame, value in frames_of.items():
        here = path + (frame if isinstance(frame, str) else safe_repr(frame),)
        number = _frame_number(frame)
        if number is None or number < 0:
            got = excerpt(frame) if isinstance(frame, str) else safe_repr(frame)
            v.err.add(here, f"expected a frame number (an integer >= 0) as the key, got {got}")
            ok = False
            continue
        if is_number(value):
            parsed, this_shape = to_float(value), None
        else:
            row = as_row(value)
            if row is None or not row or not all(is_number(x) for x in row):
                v.fail(here, "a number or a list of numbers", value)
                ok = False
                continue
            parsed, this_shape = tuple(to_float(x) for x in row), len(row)
        if shape is None:
            shape = ("number" if this_shape is None else this_shape,)
        elif shape != ("number" if this_shape is None else this_shape,):
            v.fail(here, f"a value like the track's first ({_shape_text(shape[0])})", value)
            ok = False
            continue
        if not all(math.isfinite(x) for x in (parsed if isinstance(parsed, tuple) else (parsed,))):
            v.fail(here, "finite numbers", value)
            ok = False
            continue
        pairs.append((number, parsed))
    if not ok:
        return None
    pairs.sort(key=lambda p: p[0])
    return Track(key=key, frames=tuple(p[0] for p in pairs), values=tuple(p[1] for p in pairs))


def _shape_text(shape) -> str:
    return "a number" if shape == "number" else f"{shape} numbers"
