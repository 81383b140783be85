"""[fog]: seed 000's depth cueing and OpenGL's fog (docs/scene-format.md, "Lighting options"):
mode with its range (front, back) or density, colour, and whether it blends or cues."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rasterizer.scene.checks import INVALID, MISSING, Validator, fmt_num
from rasterizer.scene.schema import FOG_APPLY, FOG_MODES, Fog

FOG_KEYS = ("mode", "front", "back", "density", "color", "apply")

#: OpenGL's names of front and back (GL_FOG_START, GL_FOG_END), pointed to by their error.
_OPENGL_NAMES = {"start": "front", "end": "back"}


def check_fog(v: Validator, value: object) -> Fog | None:
    """[fog] as a schema.Fog; None when absent or wrong. A key its mode or apply does not use is an error."""
    if value is MISSING:
        return None
    path = ("fog",)
    if not isinstance(value, Mapping):
        v.fail(path, "a table such as {mode = 'linear', front = 5, back = 20, color = [0.5, 0.5, 0.5]}", value)
        return None
    for key in value:
        if key in FOG_KEYS:
            continue
        if key in _OPENGL_NAMES:
            v.err.add(path + (key,), f"unknown key; did you mean {_OPENGL_NAMES[key]!r}? (OpenGL's GL_FOG_{key.upper()})")
        else:
            v.unknown_key(path + (key,), FOG_KEYS)
    t = value
    defaults = Fog()
    kw: dict[str, Any] = {}
    if "mode" in t:
        kw["mode"] = v.enum(t["mode"], path + ("mode",), FOG_MODES)
    for key in ("front", "back"):
        if key in t:
            kw[key] = v.number(t[key], path + (key,))
    if "density" in t:
        kw["density"] = v.number(t["density"], path + ("density",), lo=0)
    if "color" in t:
        kw["color"] = v.vec3(t["color"], path + ("color",), nonneg=True)
    if "apply" in t:
        kw["apply"] = v.enum(t["apply"], path + ("apply",), FOG_APPLY)
    mode = kw.get("mode", defaults.mode)
    apply = kw.get("apply", defaults.apply)
    if mode is not INVALID:
        if mode == "linear":
            front, back = kw.get("front", defaults.front), kw.get("back", defaults.back)
            if front is not INVALID and back is not INVALID and not front < back:
                if "back" in t or "front" not in t:
                    kw["back"] = v.fail(path + ("back",), f"a number > front ({fmt_num(front)})", t.get("back", back))
                else:
                    kw["front"] = v.fail(path + ("front",), f"a number < back ({fmt_num(back)})", t["front"])
            if "density" in t:
                v.err.add(path + ("density",), "only used with mode = 'exp' or 'exp2'; expected no density, got mode = 'linear'")
                kw["density"] = INVALID
        else:
            for key in ("front", "back"):
                if key in t:
                    v.err.add(path + (key,), f"only used with mode = 'linear'; expected no {key}, got mode = {mode!r}")
                    kw[key] = INVALID
    if apply == "cue" and "color" in t:
        # Depth cueing scales the lit terms; a fog colour it never uses is a mistake.
        v.err.add(path + ("color",), "only used with apply = 'blend'; expected no color, got apply = 'cue'")
        kw["color"] = INVALID
    if any(x is INVALID for x in kw.values()):
        return None
    return Fog(**kw)
